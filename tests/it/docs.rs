//! The docs stand on their own and say what the program does: every `$ psg ...`
//! session quoted in a ```text block of README.md and docs/*.md is run and its quoted
//! lines must appear in the output, in order (`...` stands for lines left out); every
//! ```psg block must check without errors; and no doc points outside the repository
//! (`../shared`). The tutorial's REPL sessions are tested in `repl.rs`.

use super::{files_under, psg, root, text};

fn documents() -> Vec<(String, String)> {
    let mut paths = files_under("docs", "md");
    paths.push(root().join("README.md"));
    paths.push(root().join("ARCHITECTURE.md"));
    paths.iter().map(|path| (super::relative(path), std::fs::read_to_string(path).unwrap_or_default())).collect()
}

/// The fenced blocks of `language` in a markdown text.
fn blocks<'a>(doc: &'a str, language: &str) -> Vec<Vec<&'a str>> {
    let mut out = Vec::new();
    let mut current: Option<Vec<&str>> = None;
    for line in doc.lines() {
        match &mut current {
            Some(block) if line.trim_start().starts_with("```") => {
                out.push(std::mem::take(block));
                current = None;
            }
            Some(block) => block.push(line),
            None if line.trim_start() == format!("```{language}") => current = Some(Vec::new()),
            None => {}
        }
    }
    out
}

#[test]
fn quoted_sessions_match_the_program() {
    let scratch = std::env::temp_dir().join(format!("psg-docs-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap_or_else(|error| panic!("{error}"));
    let mut sessions = 0;
    for (name, doc) in documents() {
        for block in blocks(&doc, "text") {
            let Some(command) = block.first().and_then(|line| line.strip_prefix("$ psg ")) else { continue };
            sessions += 1;
            // Files the session writes go to a scratch directory, not the repository.
            let mut args: Vec<String> = command.split_whitespace().map(str::to_string).collect();
            for index in 1..args.len() {
                if matches!(args[index - 1].as_str(), "--emit-model" | "--strategy" | "--dot") {
                    args[index] = scratch.join(&args[index]).to_string_lossy().into_owned();
                }
            }
            let refs: Vec<&str> = args.iter().map(String::as_str).collect();
            let output = psg(&refs);
            let actual = format!("{}{}", text(&output.stdout), text(&output.stderr));
            let mut rest = actual.lines();
            for expected in block.iter().skip(1).filter(|line| line.trim() != "...") {
                assert!(
                    rest.any(|line| line.trim_end() == expected.trim_end()),
                    "{name}: `psg {command}` does not print, in this order, the line\n{expected}\n--- it printed\n{actual}"
                );
            }
        }
    }
    assert!(sessions >= 1, "no quoted session found");
}

#[test]
fn quoted_models_check() {
    for (name, doc) in documents() {
        for block in blocks(&doc, "psg") {
            let source = block.join("\n");
            // Fragments (a single declaration to add) are not whole models.
            if !source.contains("always not") || !source.contains("game ") {
                continue;
            }
            let (_, checked) = psg::check::check_source(&source);
            let errors: Vec<_> = checked.diagnostics.iter().filter(|d| d.is_error()).collect();
            assert!(errors.is_empty(), "{name}: a quoted model has errors: {errors:?}\n{source}");
        }
    }
}

#[test]
fn the_docs_point_nowhere_outside_the_repository() {
    for (name, doc) in documents() {
        assert!(!doc.contains("../shared") && !doc.contains("shared/SEMANTICS"), "{name} refers to ../shared");
    }
    assert!(root().join("docs/semantics.md").is_file());
}

/// Every REPL command the docs name (`:name` in backquotes, or at the start of a
/// quoted `psg>` line) is one the REPL knows: a tutorial that mentions a command the
/// program does not have sends a new user nowhere.
#[test]
fn every_repl_command_the_docs_name_exists() {
    let mut named = 0;
    for (name, doc) in documents() {
        let mut mentions: Vec<String> = Vec::new();
        for quoted in doc.split('`').skip(1).step_by(2) {
            if let Some(rest) = quoted.strip_prefix(':') {
                mentions.push(rest.to_string());
            }
        }
        for line in doc.lines() {
            if let Some(rest) = line.trim_start().strip_prefix("psg> :") {
                mentions.push(rest.to_string());
            }
        }
        for mention in mentions {
            let command: String = mention.chars().take_while(|c| c.is_ascii_alphabetic()).collect();
            // `:` alone, or `:=`-like punctuation in prose, names no command.
            if command.is_empty() {
                continue;
            }
            named += 1;
            assert!(
                psg::repl::command::lookup(&command).is_some(),
                "{name}: the docs name the REPL command `:{command}`, which the REPL does not have"
            );
        }
    }
    assert!(named >= 10, "only {named} REPL commands named in the docs: is the scan broken?");
}

/// The diagnostics table of docs/language.md lists every code that has a UI test
/// (every code has one, `ui::every_diagnostic_code_has_a_ui_test`), so a user who
/// meets a code can look it up.
#[test]
fn the_diagnostics_table_lists_every_code() {
    let language = std::fs::read_to_string(root().join("docs/language.md")).unwrap_or_default();
    let table = language.split("## Diagnostics").nth(1).unwrap_or_default();
    let mut codes: Vec<String> = files_under("tests/ui", "psg")
        .iter()
        .filter_map(|path| path.file_name()?.to_str()?.get(..5).map(str::to_string))
        .filter(|code| code.starts_with('E') || code.starts_with('W'))
        .collect();
    codes.sort();
    codes.dedup();
    assert!(codes.len() > 30, "found only {} codes under tests/ui", codes.len());
    for code in codes {
        assert!(table.contains(&format!("| {code} |")), "docs/language.md's diagnostics table has no row for {code}");
    }
}

/// A paragraph that names a `psg simulate FILE` run and quotes what it `knows …`
/// (a knowledge interval) quotes intervals that run prints: the tutorial once said
/// `(-3, 2.5)` where the program prints `(-4, 2.5)`.
#[test]
fn quoted_knowledge_intervals_are_printed_by_the_run_they_name() {
    let mut checked = 0;
    for (name, doc) in documents() {
        for paragraph in doc.split("\n\n") {
            let quoted: Vec<&str> = paragraph.split('`').skip(1).step_by(2).collect();
            let Some(run) = quoted.iter().find_map(|q| q.strip_prefix("psg simulate ")) else { continue };
            let intervals: Vec<&&str> = quoted.iter().filter(|q| q.starts_with("knows ")).collect();
            if intervals.is_empty() {
                continue;
            }
            let args: Vec<&str> = std::iter::once("simulate").chain(run.split_whitespace()).collect();
            let output = text(&psg(&args).stdout);
            for interval in intervals {
                checked += 1;
                assert!(
                    output.lines().any(|line| line.trim() == *interval),
                    "{name}: the docs say `psg {}` shows `{interval}`, but it does not:\n{output}",
                    args.join(" ")
                );
            }
        }
    }
    assert!(checked >= 2, "only {checked} quoted intervals found: is the scan broken?");
}
