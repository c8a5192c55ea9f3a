//! The terminal frontend of the REPL: rustyline reads lines (with history in the
//! user's cache directory, completion, hints, highlighting and a validator that asks
//! for more input while a formula is unfinished) and prints what the [`Session`]
//! returns. When stdin is not a terminal it reads commands plainly, without prompt or
//! colour, so `psg repl FILE < script` can be scripted.

use std::borrow::Cow;
use std::io::{BufRead, IsTerminal};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use rustyline::completion::{Completer, FilenameCompleter, Pair};
use rustyline::error::ReadlineError;
use rustyline::highlight::Highlighter;
use rustyline::hint::{Hinter, HistoryHinter};
use rustyline::validate::{ValidationContext, ValidationResult, Validator};
use rustyline::{Context, Editor, Helper};

use super::command::{formula_start, lookup, COMMANDS};
use super::formula::is_unfinished;
use super::{Options, Session, Status, Timings};
use crate::ir::Game;
use crate::lsp::complete::{self, NameKind, Place, Vocabulary};
use crate::{err, errln, out, outln};

/// Set by the SIGINT handler while a command runs. The session's watcher thread sees it
/// and interrupts z3 (a signal handler must not call z3 itself: `Z3_interrupt` is not
/// async-signal-safe), and `:step N`/`:run` start no further iteration.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Also set by the handler, and only read here: the session clears [`INTERRUPTED`].
static SIGNALLED: AtomicBool = AtomicBool::new(false);

#[cfg(unix)]
extern "C" fn on_interrupt(_: libc::c_int) {
    INTERRUPTED.store(true, Ordering::SeqCst);
    SIGNALLED.store(true, Ordering::SeqCst);
}

fn install_interrupt_handler() {
    #[cfg(unix)]
    // SAFETY: the handler only stores into an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_interrupt as extern "C" fn(libc::c_int) as libc::sighandler_t);
    }
}

/// `$XDG_CACHE_HOME/psg/history`, else `~/.cache/psg/history`.
pub fn history_path() -> Option<PathBuf> {
    let cache = match std::env::var_os("XDG_CACHE_HOME").filter(|v| !v.is_empty()) {
        Some(dir) => PathBuf::from(dir),
        None => PathBuf::from(std::env::var_os("HOME")?).join(".cache"),
    };
    Some(cache.join("psg").join("history"))
}

/// Completion, hints, highlighting and validation for the prompt.
pub struct ReplHelper {
    /// The loaded game's names, for the completion engine the language server uses
    /// ([`crate::lsp::complete`]).
    vocabulary: Vocabulary,
    files: FilenameCompleter,
    history: HistoryHinter,
}

impl ReplHelper {
    pub fn new(game: Option<&Game>) -> Self {
        let vocabulary = game.map(Vocabulary::from_game).unwrap_or_default();
        ReplHelper { vocabulary, files: FilenameCompleter::new(), history: HistoryHinter::new() }
    }

    /// Completions of `line[..pos]`: command names at the start and after `:help`, the
    /// kinds after `:export`, input names after `:observe`, then `always`, `never`,
    /// `when`; in a formula (`:sat`, `:pred`, `:observe x when`) what the language
    /// server offers there (after `u ==` the values of `u`'s enum first); otherwise
    /// names of the game and keywords.
    pub fn candidates(&self, line: &str, pos: usize) -> (usize, Vec<String>) {
        let before = &line[..pos];
        let start = before.rfind(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':')).map_or(0, |i| i + 1);
        let word = &before[start..];
        let command_names = |prefix: &str, colon: &str| {
            let mut names: Vec<String> = COMMANDS
                .iter()
                .flat_map(|info| std::iter::once(info.name).chain(info.aliases.iter().copied()))
                .map(|name| format!("{colon}{name}"))
                .filter(|name| name.starts_with(prefix))
                .collect();
            names.sort();
            names.dedup();
            names
        };
        if start == 0 && word.starts_with(':') {
            return (0, command_names(word, ":"));
        }
        let words: Vec<&str> = before.split_whitespace().collect();
        // Which word the cursor is in (0 is the command).
        let index = if before.ends_with(char::is_whitespace) { words.len() } else { words.len().saturating_sub(1) };
        let command = words.first().and_then(|first| lookup(first)).map(|info| info.name);
        let inputs = || {
            self.vocabulary
                .entries
                .iter()
                .filter(|entry| entry.kind == NameKind::Input && entry.name.starts_with(word))
                .map(|entry| entry.name.clone())
                .collect()
        };
        let fixed = |options: &[&str]| options.iter().filter(|o| o.starts_with(word)).map(|o| o.to_string()).collect();
        match (command, index) {
            (Some("help"), 1) => {
                let prefix = word.trim_start_matches(':');
                return (pos - prefix.len(), command_names(prefix, ""));
            }
            (Some("export"), 1) => return (start, fixed(&["tree", "game", "strategy", "certificate"])),
            (Some("observe"), 1) => return (start, inputs()),
            (Some("observe"), 2) => return (start, fixed(&["always", "never", "when"])),
            _ => {}
        }
        if let Some(from) = formula_start(line).filter(|&from| from <= pos) {
            let place = if command == Some("observe") { Place::SENSOR } else { Place::STATE };
            let completions = complete::formula(&self.vocabulary, &line[from..pos], place);
            let names = completions.matching().iter().map(|candidate| candidate.label.clone()).collect();
            return (from + completions.start, names);
        }
        if word.is_empty() {
            return (start, Vec::new());
        }
        let mut names: Vec<String> = crate::syntax::KEYWORDS.iter().map(|k| k.to_string()).collect();
        names.extend(self.vocabulary.entries.iter().map(|entry| entry.name.clone()));
        names.retain(|name| name.starts_with(word));
        names.sort();
        names.dedup();
        (start, names)
    }
}

impl Completer for ReplHelper {
    type Candidate = Pair;

    fn complete(&self, line: &str, pos: usize, ctx: &Context<'_>) -> rustyline::Result<(usize, Vec<Pair>)> {
        let command = line.split_whitespace().next().and_then(lookup).map(|info| info.name);
        let words = line[..pos].split_whitespace().count() + usize::from(line[..pos].ends_with(' '));
        if matches!((command, words), (Some("load"), 2) | (Some("export"), 3)) {
            return self.files.complete(line, pos, ctx);
        }
        let (start, names) = self.candidates(line, pos);
        Ok((start, names.into_iter().map(|name| Pair { display: name.clone(), replacement: name }).collect()))
    }
}

impl Hinter for ReplHelper {
    type Hint = String;

    fn hint(&self, line: &str, pos: usize, ctx: &Context<'_>) -> Option<String> {
        if pos == line.len() && line.starts_with(':') && !line.contains(' ') {
            // The rest of the one command this prefix names, and its arguments.
            let matching: Vec<_> = COMMANDS.iter().filter(|info| format!(":{}", info.name).starts_with(line)).collect();
            if let [info] = matching.as_slice() {
                let rest = info.usage.get(line.len()..).unwrap_or("");
                if !rest.is_empty() {
                    return Some(rest.to_string());
                }
            }
        }
        self.history.hint(line, pos, ctx)
    }
}

/// ANSI colours of the highlighter.
const COMMAND: &str = "\x1b[1;32m";
const KEYWORD: &str = "\x1b[1;34m";
const OPERATOR: &str = "\x1b[33m";
const NUMBER: &str = "\x1b[36m";
const HINT: &str = "\x1b[2m";
const RESET: &str = "\x1b[0m";

/// The line with the command name, and in formulas keywords, operators and numbers,
/// coloured.
pub fn highlight_line(line: &str) -> String {
    let mut out = String::with_capacity(line.len() * 2);
    let formula_from = formula_start(line).unwrap_or(line.len());
    let mut chars = line.char_indices().peekable();
    let mut first_word = true;
    while let Some((at, c)) = chars.next() {
        if c.is_alphanumeric() || c == '_' || c == ':' || c == '.' {
            let mut end = at + c.len_utf8();
            while let Some(&(next, d)) = chars.peek() {
                if d.is_alphanumeric() || d == '_' || d == '.' {
                    end = next + d.len_utf8();
                    chars.next();
                } else {
                    break;
                }
            }
            let word = &line[at..end];
            let colour = if first_word && word.starts_with(':') {
                Some(COMMAND)
            } else if at >= formula_from && crate::syntax::KEYWORDS.contains(&word) {
                Some(KEYWORD)
            } else if at >= formula_from && word.starts_with(|c: char| c.is_ascii_digit()) {
                Some(NUMBER)
            } else {
                None
            };
            first_word = false;
            match colour {
                Some(colour) => {
                    out.push_str(colour);
                    out.push_str(word);
                    out.push_str(RESET);
                }
                None => out.push_str(word),
            }
        } else if at >= formula_from && "&|!=<>+-*/'?".contains(c) {
            out.push_str(OPERATOR);
            out.push(c);
            out.push_str(RESET);
        } else {
            if !c.is_whitespace() {
                first_word = false;
            }
            out.push(c);
        }
    }
    out
}

impl Highlighter for ReplHelper {
    fn highlight<'l>(&self, line: &'l str, _pos: usize) -> Cow<'l, str> {
        Cow::Owned(highlight_line(line))
    }

    fn highlight_hint<'h>(&self, hint: &'h str) -> Cow<'h, str> {
        Cow::Owned(format!("{HINT}{hint}{RESET}"))
    }

    fn highlight_char(&self, _line: &str, _pos: usize, _forced: bool) -> bool {
        true
    }
}

/// Whether a line needs more input: a formula argument that ends too early.
pub fn needs_more(input: &str) -> bool {
    formula_start(input).is_some_and(|start| is_unfinished(&input[start..]))
}

impl Validator for ReplHelper {
    fn validate(&self, ctx: &mut ValidationContext<'_>) -> rustyline::Result<ValidationResult> {
        if needs_more(ctx.input()) {
            Ok(ValidationResult::Incomplete)
        } else {
            Ok(ValidationResult::Valid(None))
        }
    }
}

impl Helper for ReplHelper {}

/// `psg repl [FILE]`.
pub fn main(file: Option<&Path>, whole_game: bool) -> ExitCode {
    let interactive = std::io::stdin().is_terminal();
    let options = Options {
        base: PathBuf::from("."),
        timings: if interactive { Timings::Show } else { Timings::Hide },
        whole_game,
        ..Options::default()
    };
    let mut session = Session::new(options);
    let mut failed = false;
    if let Some(file) = file {
        let output = session.execute(&format!(":load {}", file.display()));
        out!("{}", output.text);
        failed |= output.status == Status::Error;
    }
    if interactive {
        interactive_loop(&mut session)
    } else {
        failed |= plain_loop(&mut session);
        if failed {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        }
    }
}

/// Reads commands from a non-terminal stdin; returns whether any command failed.
fn plain_loop(session: &mut Session) -> bool {
    let mut failed = false;
    let stdin = std::io::stdin();
    let mut pending = String::new();
    // Bytes, not `lines()`: a line that is not UTF-8 is reported by number and
    // skipped (the exit status says so) instead of silently ending the script.
    for (index, line) in stdin.lock().split(b'\n').enumerate() {
        let Ok(mut bytes) = line else {
            errln!("error: cannot read line {} of the script", index + 1);
            failed = true;
            break;
        };
        if bytes.last() == Some(&b'\r') {
            bytes.pop();
        }
        let line = match String::from_utf8(bytes) {
            Ok(line) => line,
            Err(error) => {
                errln!(
                    "error: line {} of the script is not valid UTF-8 (byte {} of the line); the line is skipped",
                    index + 1,
                    error.utf8_error().valid_up_to() + 1
                );
                failed = true;
                continue;
            }
        };
        if !pending.is_empty() {
            pending.push('\n');
        }
        pending.push_str(&line);
        if needs_more(&pending) {
            continue;
        }
        let output = session.execute(&pending);
        pending.clear();
        out!("{}", output.text);
        crate::output::flush_stdout();
        match output.status {
            Status::Quit => return failed,
            Status::Error => failed = true,
            Status::Ok => {}
        }
    }
    if !pending.is_empty() {
        let output = session.execute(&pending);
        out!("{}", output.text);
        failed |= output.status == Status::Error;
    }
    failed
}

fn interactive_loop(session: &mut Session) -> ExitCode {
    install_interrupt_handler();
    session.set_interrupt(&INTERRUPTED);
    let mut editor: Editor<ReplHelper, rustyline::history::DefaultHistory> = match Editor::new() {
        Ok(editor) => editor,
        Err(error) => {
            errln!("error: cannot start the line editor: {error}");
            return ExitCode::from(2);
        }
    };
    editor.set_helper(Some(ReplHelper::new(session.game())));
    let history = history_path();
    if let Some(path) = &history {
        let _ = editor.load_history(path);
    }
    outln!("psg repl: :help lists the commands, Ctrl-D quits");
    loop {
        match editor.readline("psg> ") {
            Ok(line) => {
                let _ = editor.add_history_entry(line.as_str());
                INTERRUPTED.store(false, Ordering::SeqCst);
                SIGNALLED.store(false, Ordering::SeqCst);
                let output = session.execute(&line);
                INTERRUPTED.store(false, Ordering::SeqCst);
                if SIGNALLED.swap(false, Ordering::SeqCst) {
                    // The terminal echoed `^C` where the output was going to start.
                    outln!();
                }
                if output.status == Status::Error {
                    err!("{}", output.text);
                } else {
                    out!("{}", output.text);
                }
                if output.status == Status::Quit {
                    break;
                }
                if let Some(helper) = editor.helper_mut() {
                    *helper = ReplHelper::new(session.game());
                }
            }
            Err(ReadlineError::Interrupted) => outln!("(Ctrl-C: the line is dropped; Ctrl-D or :quit leaves)"),
            Err(ReadlineError::Eof) => break,
            Err(error) => {
                errln!("error: {error}");
                break;
            }
        }
    }
    if let Some(path) = &history {
        if let Some(dir) = path.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        let _ = editor.save_history(path);
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_complete_at_the_start() {
        let helper = ReplHelper::new(None);
        let (start, names) = helper.candidates(":st", 3);
        assert_eq!(start, 0);
        assert_eq!(names, vec![":state", ":step", ":strategy"]);
        assert_eq!(helper.candidates(":help st", 8), (6, vec!["state".into(), "step".into(), "strategy".into()]));
    }

    #[test]
    fn completion_knows_the_command_and_the_formula() {
        let source =
            "enum Move { right, left }\nenum Lamp { off, on }\ninput x: real\ninput lamp: Lamp\noutput u: Move\n\
                      observe x always\ninit x == 0\nenvironment { when u == right: x' == x + 1 }\nalways not x >= 9\n";
        let (_, checked) = crate::check::check_source(source);
        let helper = ReplHelper::new(checked.game.as_ref());
        assert_eq!(helper.candidates(":observe ", 9), (9, vec!["x".into(), "lamp".into()]));
        assert_eq!(helper.candidates(":observe x ", 11).1, ["always", "never", "when"]);
        let line = ":sat u == r";
        assert_eq!(helper.candidates(line, line.len()), (10, vec!["right".into()]));
        let line = ":sat lamp == ";
        assert_eq!(helper.candidates(line, line.len()).1[..2], ["off".to_string(), "on".to_string()]);
        let line = ":observe x when u";
        assert!(helper.candidates(line, line.len()).1.is_empty(), "outputs are not sensor formulas");
        let line = ":sat x";
        assert!(!helper.candidates(line, line.len()).1.contains(&"x'".to_string()), "no primes at the prompt");
    }

    #[test]
    fn formulas_are_highlighted() {
        let line = highlight_line(":sat x >= 1 && true");
        assert!(line.contains(&format!("{COMMAND}:sat{RESET}")), "{line:?}");
        assert!(line.contains(&format!("{KEYWORD}true{RESET}")), "{line:?}");
        assert!(line.contains(&format!("{OPERATOR}&{RESET}")), "{line:?}");
    }

    #[test]
    fn unfinished_formulas_ask_for_more() {
        assert!(needs_more(":sat (x >= 1 &&"));
        assert!(!needs_more(":sat x >= 1"));
        assert!(!needs_more(":step"));
    }
}
