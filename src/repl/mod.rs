//! The REPL's backend: a [`Session`] holds the loaded model, its sensor-model edits, the
//! engine and a history of engine snapshots, and turns each typed line into text
//! ([`Session::execute`]). It has no terminal code; `terminal` is the rustyline
//! frontend on top of it, and the transcript tests drive it directly.
//!
//! Interrupts: with a flag set by [`Session::set_interrupt`], every command runs under
//! `smt::interruptible`, so setting the flag (Ctrl-C) stops the z3 call in progress.
//! An interrupted iteration is undone as `:back` would undo it, and the other commands
//! that call z3 (`:sat`, `:node`, `:design`) say that they were interrupted instead of
//! reporting z3's unknown answers.

pub mod command;
pub mod formula;
pub mod terminal;
pub mod view;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crate::abstraction::{AbstractGame, Origin, Predicates};
use crate::check::check_source;
use crate::diagnostic::{render, Colour};
use crate::engine::{Engine, EngineChoice, Iteration, Limits, Method, Verdict};
use crate::failure::Failure;
use crate::game::{CounterexampleTree, LeafKind, Solution, Winner};
use crate::ir::{Game, Player, Role, Time};
use crate::refine::{Source, TraceFormulas, TracePart};
use crate::smt::{interrupted, Answer, Encoder, ModelValue, Phase, SmtSolver};
use crate::syntax::ast::ItemKind;

pub use command::{Command, CommandError, Edits, ExportKind, ObserveEdit, COMMANDS};
pub use view::Timings;

/// How long `:sat` and `:node` let z3 think about one formula.
const SOLVER_TIMEOUT: Duration = Duration::from_secs(10);
/// The default depth of `:tree`.
const TREE_DEPTH: usize = 8;

/// What a command did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    /// The command failed; the session is unchanged.
    Error,
    /// `:quit`.
    Quit,
}

/// The text a command printed and how it ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Output {
    pub text: String,
    pub status: Status,
}

impl Output {
    fn ok(text: impl Into<String>) -> Output {
        Output { text: text.into(), status: Status::Ok }
    }

    fn error(text: impl Into<String>) -> Output {
        let text = text.into();
        let text = if text.ends_with('\n') { text } else { text + "\n" };
        Output { text, status: Status::Error }
    }
}

/// How a session is set up.
#[derive(Debug, Clone)]
pub struct Options {
    /// Relative paths in `:load` and `:export` are taken from here.
    pub base: PathBuf,
    pub timings: Timings,
    pub limits: Limits,
    /// See `Engine::whole_game`.
    pub whole_game: bool,
    /// The engine `:step` runs; `:engine` changes it.
    pub engine: EngineChoice,
    /// See `Engine::widening`; `:widening` changes it.
    pub widening: bool,
    /// Reckon hidden inputs (`Engine::new`) or not (`Engine::plain`); `:reckoning`
    /// changes it.
    pub reckoning: bool,
}

impl Default for Options {
    fn default() -> Self {
        // Abstraction refinement by default: the REPL is for stepping through it.
        Options {
            base: PathBuf::from("."),
            timings: Timings::Show,
            limits: Limits::default(),
            whole_game: false,
            engine: EngineChoice::Cegar,
            widening: true,
            reckoning: true,
        }
    }
}

/// A fresh engine with the session's options, and a note when the engine asked for
/// does not apply to the game (it then refines abstractions, as `auto` would).
/// `source` is the model the game was checked from: verdicts are checked against it as
/// written, lowered a second time, as `psg solve` checks them.
fn new_engine(options: &Options, game: crate::ir::Game, source: &str) -> (Engine, Option<String>) {
    let mut engine =
        if options.reckoning { Engine::new(game, options.limits) } else { Engine::plain(game, options.limits) };
    let model = crate::syntax::parse(source).model;
    engine.as_written = Some(crate::check::reference::lower_as_written(&model).map_err(|error| error.to_string()));
    engine.whole_game = options.whole_game;
    engine.widening = options.widening;
    let note = engine
        .choose(options.engine)
        .err()
        .map(|not_applicable| format!("note: {not_applicable}; :step refines abstractions instead\n"));
    (engine, note)
}

/// The inputs the engine reckons, in words, for `:load`, `:observe` and `:reckoning`.
fn reckoned_line(reckoning: &crate::engine::Reckoning) -> String {
    format!(
        "reckoned: {} (not observed always, but the initial condition and the observations determine {}: solved as observed; :reckoning off solves the game as its sensors say)\n",
        reckoning.listed(),
        if reckoning.inputs.len() == 1 { "it" } else { "them" }
    )
}

/// What the engine of a session is, for `:load` and `:engine`.
fn engine_text(engine: &Engine) -> &'static str {
    match engine.method {
        Method::Cegar => "engine cegar: each :step is one abstraction-refinement iteration",
        Method::Symbolic => {
            "engine symbolic: each :step is one round of the greatest fixpoint over concrete states (:game shows its regions)"
        }
    }
}

/// The engine state `:back` returns to.
#[derive(Clone)]
struct Snapshot {
    predicates: Predicates,
    iterations: Vec<Iteration>,
    last_game: Option<AbstractGame>,
    last_solution: Option<Solution>,
    last_tree: Option<CounterexampleTree>,
    verdict: Option<Verdict>,
    certificate: Option<crate::certify::Certificate<crate::ir::Formula>>,
    fixpoint: Option<crate::symbolic::Fixpoint>,
    /// Which engine steps and where `auto`'s schedule is: a step under `auto` may
    /// have handed over to the other engine, and `:back` undoes that too.
    method: Method,
    probe: bool,
    schedule: Option<crate::engine::Schedule>,
    hand_overs: Vec<crate::engine::HandOver>,
}

impl Snapshot {
    fn of(engine: &Engine) -> Snapshot {
        Snapshot {
            predicates: engine.predicates.clone(),
            iterations: engine.iterations.clone(),
            last_game: engine.last_game.clone(),
            last_solution: engine.last_solution.clone(),
            last_tree: engine.last_tree.clone(),
            verdict: engine.verdict.clone(),
            certificate: engine.certificate.clone(),
            fixpoint: engine.fixpoint.clone(),
            method: engine.method,
            probe: engine.probe,
            schedule: engine.schedule.clone(),
            hand_overs: engine.hand_overs.clone(),
        }
    }

    fn restore(self, engine: &mut Engine) {
        engine.predicates = self.predicates;
        engine.iterations = self.iterations;
        engine.last_game = self.last_game;
        engine.last_solution = self.last_solution;
        engine.last_tree = self.last_tree;
        engine.verdict = self.verdict;
        engine.certificate = self.certificate;
        engine.fixpoint = self.fixpoint;
        engine.method = self.method;
        engine.probe = self.probe;
        engine.schedule = self.schedule;
        engine.hand_overs = self.hand_overs;
    }
}

/// The loaded model.
struct Loaded {
    /// As typed, for messages.
    path: String,
    /// The file's text.
    file_source: String,
    /// `:observe` edits, in the order they were made (one per input).
    edits: Vec<(String, ObserveEdit)>,
    /// The file's text with the edits applied: what the engine runs on.
    source: String,
    engine: Engine,
    /// Why the engine asked for is not the one that runs, if it is not.
    engine_note: Option<String>,
    history: Vec<Snapshot>,
}

/// One REPL session.
pub struct Session {
    options: Options,
    loaded: Option<Loaded>,
    interrupt: Option<&'static AtomicBool>,
    /// Every file the session has read a model from (resolved): no export may
    /// overwrite one, as `psg solve` refuses its model as an output.
    inputs: Vec<PathBuf>,
}

fn observe_text(var: &str, edit: &ObserveEdit) -> String {
    match edit {
        ObserveEdit::Always => format!("observe {var} always"),
        ObserveEdit::Never => format!("observe {var} never"),
        ObserveEdit::When(formula) => format!("observe {var} when {formula}"),
    }
}

/// The source with the `observe` lines of `edits` replaced (or appended), and for each
/// edit the offset of its `observe` text in the result. A line that lists several
/// inputs (`observe x, y always`) is split: the edited inputs get lines of their own,
/// and the others keep the line's observation.
fn apply_edits(source: &str, edits: &[(String, ObserveEdit)]) -> (String, Vec<usize>) {
    let parsed = crate::syntax::parse(source);
    // For each `observe` line that an edit names: its item and the edits, in order.
    let mut touched: std::collections::BTreeMap<usize, Vec<usize>> = std::collections::BTreeMap::new();
    let mut appended = Vec::new();
    for (index, (var, _)) in edits.iter().enumerate() {
        let item = parsed.model.items.iter().position(
            |item| matches!(&item.kind, ItemKind::Observe { vars, .. } if vars.iter().any(|v| v.name == *var)),
        );
        match item {
            Some(item) => touched.entry(item).or_default().push(index),
            None => appended.push(index),
        }
    }
    let mut replacements: Vec<(usize, usize, Vec<usize>, String)> = Vec::new(); // (start, end, edits, rest)
    for (item, indices) in touched {
        let item = &parsed.model.items[item];
        let ItemKind::Observe { vars, .. } = &item.kind else { continue };
        let kept: Vec<&str> = vars
            .iter()
            .map(|var| var.name.as_str())
            .filter(|name| !indices.iter().any(|&index| edits[index].0 == *name))
            .collect();
        let observation_start = vars.last().map_or(item.span.end, |var| var.span.end);
        let rest = if kept.is_empty() {
            String::new()
        } else {
            format!("observe {} {}", kept.join(", "), source[observation_start..item.span.end].trim_start())
        };
        replacements.push((item.span.start, item.span.end, indices, rest));
    }
    let mut out = String::new();
    let mut offsets = vec![0; edits.len()];
    let mut at = 0;
    for (start, end, indices, rest) in replacements {
        out.push_str(&source[at..start]);
        for (position, &index) in indices.iter().enumerate() {
            if position > 0 {
                out.push('\n');
            }
            offsets[index] = out.len();
            let (var, edit) = &edits[index];
            out.push_str(&observe_text(var, edit));
        }
        if !rest.is_empty() {
            out.push('\n');
            out.push_str(&rest);
        }
        at = end;
    }
    out.push_str(&source[at..]);
    for index in appended {
        if !out.ends_with('\n') {
            out.push('\n');
        }
        offsets[index] = out.len();
        let (var, edit) = &edits[index];
        out.push_str(&observe_text(var, edit));
        out.push('\n');
    }
    (out, offsets)
}

/// The predicates from number `before` on, one a line with where they came from.
fn added_since(engine: &Engine, before: usize) -> String {
    let mut text = String::new();
    for (index, predicate) in engine.predicates.list.iter().enumerate().skip(before) {
        let _ = writeln!(text, "  + {}. {}   ({})", index + 1, engine.game.show(&predicate.formula), predicate.origin);
    }
    text
}

fn plural(n: usize, word: &str) -> String {
    format!("{n} {word}{}", if n == 1 { "" } else { "s" })
}

impl Session {
    pub fn new(options: Options) -> Session {
        Session { options, loaded: None, interrupt: None, inputs: Vec::new() }
    }

    /// A flag that, once set (by a Ctrl-C handler, or any other thread), stops the
    /// command that runs: the z3 call in progress is interrupted, an interrupted
    /// iteration is undone, and `:step N` and `:run` do not start another. The session
    /// clears it when the command ends.
    pub fn set_interrupt(&mut self, flag: &'static AtomicBool) {
        self.interrupt = Some(flag);
    }

    /// The loaded game, for completion.
    pub fn game(&self) -> Option<&Game> {
        self.loaded.as_ref().map(|loaded| &loaded.engine.game)
    }

    fn resolve(&self, file: &str) -> PathBuf {
        let path = Path::new(file);
        if path.is_absolute() {
            path.to_path_buf()
        } else {
            self.options.base.join(path)
        }
    }

    /// Runs one line. Empty lines and `//` comments do nothing.
    pub fn execute(&mut self, line: &str) -> Output {
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with("//") {
            return Output::ok("");
        }
        let command = match trimmed.parse::<Command>() {
            Ok(command) => command,
            Err(error) => return Output::error(format!("error: {error}")),
        };
        match self.interrupt {
            Some(flag) => {
                let (output, _) = crate::smt::interruptible(flag, || self.run(command));
                flag.store(false, Ordering::SeqCst);
                output
            }
            None => self.run(command),
        }
    }

    fn run(&mut self, command: Command) -> Output {
        match command {
            Command::Load(file) => self.load(&file),
            Command::Help(topic) => help(topic.as_deref()),
            Command::Quit => Output { text: String::new(), status: Status::Quit },
            Command::Design => self.design(),
            Command::Engine(choice) => self.engine(choice),
            Command::Widening(setting) => self.widening(setting),
            Command::Reckoning(setting) => self.reckoning(setting),
            other => match self.loaded.as_mut() {
                None => Output::error("error: no model loaded; use :load FILE"),
                Some(_) => self.with_model(other),
            },
        }
    }

    fn with_model(&mut self, command: Command) -> Output {
        // `:sat`, `:node` and the others that ask z3 directly get a context of their
        // own (the engine's phases make theirs), so that none of them runs in the
        // thread's default one.
        crate::smt::in_fresh_context(|| self.dispatch(command))
    }

    fn dispatch(&mut self, command: Command) -> Output {
        match command {
            Command::Reload(edits) => self.reload(edits),
            Command::Reset => self.reset(),
            Command::Engine(choice) => self.engine(choice),
            Command::Step(count) => self.step(Some(count)),
            Command::Run => self.step(None),
            Command::Back => self.back(),
            Command::Preds => self.preds(),
            Command::Game => self.game_summary(),
            Command::State(id) => self.state(id),
            Command::Strategy => self.strategy(),
            Command::Tree(depth) => self.tree(depth.unwrap_or(TREE_DEPTH)),
            Command::Node(id) => self.node(id),
            Command::Why => self.why(),
            Command::Simulate(steps) => self.simulate(steps),
            Command::Plot { file, plane } => self.plot(&file, plane.as_ref()),
            Command::Sensors => self.sensors(),
            Command::Observe { var, edit } => self.observe(&var, edit),
            Command::Pred(text) => self.pred(&text),
            Command::Seed => self.seed(),
            Command::Sat(text) => self.sat(&text),
            Command::Export { kind, file } => self.export(kind, &file),
            // `run` takes these before a model is needed.
            Command::Load(_)
            | Command::Help(_)
            | Command::Quit
            | Command::Design
            | Command::Widening(_)
            | Command::Reckoning(_) => Output::ok(""),
        }
    }

    fn loaded(&self) -> Result<&Loaded, Output> {
        self.loaded.as_ref().ok_or_else(|| Output::error("error: no model loaded; use :load FILE"))
    }

    /// Checks `source` and builds a fresh engine, or renders the errors.
    fn build(&self, path: &str, file_source: String, edits: Vec<(String, ObserveEdit)>) -> Result<Loaded, String> {
        let (source, _) = apply_edits(&file_source, &edits);
        let (_, checked) = check_source(&source);
        let Some(game) = checked.game else {
            return Err(render(&checked.diagnostics, path, &source, Colour::Plain) + &format!("{path}: not loaded\n"));
        };
        let (engine, engine_note) = new_engine(&self.options, game, &source);
        Ok(Loaded { path: path.to_string(), file_source, edits, source, engine, engine_note, history: Vec::new() })
    }

    fn loaded_text(loaded: &Loaded) -> String {
        let game = &loaded.engine.game;
        format!(
            "loaded game {} from {}: {}, {}, {}; {}\n",
            game.name,
            loaded.path,
            plural(game.inputs().count(), "input"),
            plural(game.outputs().count(), "output"),
            plural(game.alphabet.len(), "letter"),
            plural(loaded.engine.predicates.len(), "initial predicate"),
        ) + &Self::engine_lines(loaded)
    }

    /// Which engine runs, when it is not abstraction refinement or not the one asked
    /// for (a session that never asks for another engine sees no such line).
    fn engine_lines(loaded: &Loaded) -> String {
        let mut text = loaded.engine_note.clone().unwrap_or_default();
        if let Some(reckoning) = &loaded.engine.reckoning {
            text.push_str(&reckoned_line(reckoning));
        }
        if loaded.engine.method == Method::Symbolic {
            text.push_str(engine_text(&loaded.engine));
            text.push('\n');
        }
        text
    }

    fn load(&mut self, file: &str) -> Output {
        let path = self.resolve(file);
        let text = match crate::input::read_text(&path) {
            Ok(text) => text,
            Err(error) => return Output::error(format!("error: cannot read {file}: {error}")),
        };
        if !self.inputs.contains(&path) {
            self.inputs.push(path);
        }
        match self.build(file, text, Vec::new()) {
            Ok(loaded) => {
                let text = Self::loaded_text(&loaded);
                self.loaded = Some(loaded);
                Output::ok(text)
            }
            Err(text) => Output::error(text),
        }
    }

    fn reload(&mut self, keep: Edits) -> Output {
        let Ok(loaded) = self.loaded() else { return Output::error("error: no model loaded") };
        let path = loaded.path.clone();
        let edits = if keep == Edits::Keep { loaded.edits.clone() } else { Vec::new() };
        let text = match crate::input::read_text(&self.resolve(&path)) {
            Ok(text) => text,
            Err(error) => return Output::error(format!("error: cannot read {path}: {error}")),
        };
        let count = edits.len();
        match self.build(&path, text, edits) {
            Ok(loaded) => {
                let mut text = Self::loaded_text(&loaded);
                if count > 0 {
                    let _ = writeln!(text, "kept {}", plural(count, "sensor-model edit"));
                }
                self.loaded = Some(loaded);
                Output::ok(text)
            }
            Err(text) => Output::error(text),
        }
    }

    fn reset(&mut self) -> Output {
        let Some(loaded) = self.loaded.as_mut() else { return Output::error("error: no model loaded") };
        // The model as loaded, not the game with reckoned inputs observed.
        let game = loaded.engine.model().clone();
        (loaded.engine, loaded.engine_note) = new_engine(&self.options, game, &loaded.source);
        loaded.history.clear();
        let text = if loaded.engine.method == Method::Symbolic {
            "restarted: the fixpoint from the safe states\n".to_string()
        } else {
            format!("restarted from {}\n", plural(loaded.engine.predicates.len(), "initial predicate"))
        };
        Output::ok(text + loaded.engine_note.as_deref().unwrap_or_default())
    }

    /// `:widening [on|off]`: for this session, the model loaded and those loaded later.
    fn widening(&mut self, setting: Option<bool>) -> Output {
        if let Some(on) = setting {
            self.options.widening = on;
            if let Some(loaded) = self.loaded.as_mut() {
                loaded.engine.widening = on;
            }
        }
        Output::ok(if self.options.widening {
            "widening on: a family of bounds that refinement walks one step per iteration is added up to the bound that ends the walk\n"
        } else {
            "widening off: each iteration adds only the predicates its counterexample gives, as in the paper\n"
        })
    }

    /// `:reckoning [on|off]`: for this session; a change restarts the model loaded, whose
    /// game it changes.
    fn reckoning(&mut self, setting: Option<bool>) -> Output {
        let changed = setting.is_some_and(|on| on != self.options.reckoning);
        if let Some(on) = setting {
            self.options.reckoning = on;
        }
        let mut text = if self.options.reckoning {
            "reckoning on: inputs the system does not see but can work out from what it has seen are solved as observed\n"
        } else {
            "reckoning off: the game is solved as its sensors say\n"
        }
        .to_string();
        if changed && self.loaded.is_some() {
            let restarted = self.with_model(Command::Reset);
            text.push_str(&restarted.text);
            if let Some(loaded) = self.loaded.as_ref() {
                if let Some(reckoning) = &loaded.engine.reckoning {
                    text.push_str(&reckoned_line(reckoning));
                }
            }
        }
        Output::ok(text)
    }

    /// `:engine`: which engine steps, or another one chosen (a restart, as `:reset`).
    fn engine(&mut self, choice: Option<EngineChoice>) -> Output {
        let Some(choice) = choice else {
            let asked = match self.options.engine {
                EngineChoice::Auto => "auto",
                EngineChoice::Cegar => "cegar",
                EngineChoice::Symbolic => "symbolic",
            };
            let Some(loaded) = self.loaded.as_ref() else {
                return Output::ok(format!("engine {asked} (no model loaded)\n"));
            };
            let applies = match crate::symbolic::applies(&loaded.engine.game) {
                Ok(()) => "the symbolic engine applies to this game (every input is observed always)".to_string(),
                Err(reason) => reason.to_string(),
            };
            return Output::ok(format!("asked for {asked}; {}\n{applies}\n", engine_text(&loaded.engine)));
        };
        if let Some(loaded) = self.loaded.as_ref() {
            if choice == EngineChoice::Symbolic {
                if let Err(reason) = crate::symbolic::applies(&loaded.engine.game) {
                    return Output::error(format!(
                        "error: {reason}\nhelp: :engine cegar or :engine auto decides any game\n"
                    ));
                }
            }
        }
        self.options.engine = choice;
        let Some(loaded) = self.loaded.as_ref() else {
            return Output::ok("the next :load uses it\n");
        };
        // Only a change of the engine that runs starts the run over: `auto` on a game
        // where symbolic does not apply is the cegar engine already running.
        let applies = crate::symbolic::applies(&loaded.engine.game).is_ok();
        let method = match choice {
            EngineChoice::Symbolic => Method::Symbolic,
            EngineChoice::Auto if applies => Method::Symbolic,
            _ => Method::Cegar,
        };
        if method == loaded.engine.method {
            return Output::ok(format!("{} (unchanged, the run goes on)\n", engine_text(&loaded.engine)));
        }
        let restarted = self.reset();
        let Some(loaded) = self.loaded.as_ref() else { return restarted };
        Output::ok(format!("{}\n{}", engine_text(&loaded.engine), restarted.text))
    }

    /// Runs sensor design (`psg sensors`) on the loaded model with its `:observe` edits.
    fn design(&mut self) -> Output {
        let Some(loaded) = self.loaded.as_ref() else { return Output::error("error: no model loaded") };
        let options = crate::sensors::DesignOptions { limits: self.options.limits, ..Default::default() };
        let designed = crate::sensors::design(&loaded.source, &options);
        if interrupted() {
            // Its solves stopped at the interrupt: what it would report is not a design.
            return Output::ok("interrupted: sensor design stopped; the session is unchanged\n");
        }
        match designed {
            Ok(report) => {
                let text = report.text(&loaded.path);
                Output::ok(if self.options.timings == Timings::Show { text } else { without_seconds(&text) })
            }
            Err(error) => Output::error(format!("error: {error}")),
        }
    }

    fn step(&mut self, count: Option<usize>) -> Output {
        let timings = self.options.timings;
        let interrupt = self.interrupt;
        let Some(loaded) = self.loaded.as_mut() else { return Output::error("error: no model loaded") };
        if let Some(verdict) = &loaded.engine.verdict {
            return Output::error(format!(
                "error: the run is over ({}); use :back, :reset, :pred or :observe to go on",
                verdict.name()
            ));
        }
        let mut text = String::new();
        let mut done = 0;
        while count.is_none_or(|count| done < count) && loaded.engine.verdict.is_none() {
            if interrupt.is_some_and(|flag| flag.swap(false, Ordering::SeqCst)) {
                let _ = writeln!(text, "interrupted after {}", plural(done, "iteration"));
                break;
            }
            loaded.history.push(Snapshot::of(&loaded.engine));
            let iteration = loaded.engine.step();
            if matches!(iteration.verdict, Some(Verdict::Interrupted)) {
                // The engine keeps nothing of an interrupted step; restoring the
                // snapshot makes the session exactly what `:back` would leave.
                if let Some(snapshot) = loaded.history.pop() {
                    snapshot.restore(&mut loaded.engine);
                }
                let _ = writeln!(
                    text,
                    "interrupted during iteration {}; the session is as it was {}",
                    iteration.index,
                    match iteration.index - 1 {
                        0 => "at the start".to_string(),
                        n => format!("after iteration {n}"),
                    }
                );
                if let Some(flag) = interrupt {
                    flag.store(false, Ordering::SeqCst);
                }
                break;
            }
            // A win may rest on states where the environment cannot move: the verdict
            // says so, as `psg solve`'s does (a search of at most DEAD_END_SECONDS,
            // stopped by Ctrl-C like the step).
            let dead_ends = match iteration.verdict {
                Some(Verdict::Realizable) => Some(crate::engine::dead_ends::report(
                    &loaded.engine,
                    std::time::Duration::from_secs(crate::engine::dead_ends::DEAD_END_SECONDS),
                )),
                _ => None,
            };
            text.push_str(&view::iteration_text(&loaded.engine, &iteration, timings, dead_ends.as_ref()));
            done += 1;
        }
        Output::ok(text)
    }

    fn back(&mut self) -> Output {
        let Some(loaded) = self.loaded.as_mut() else { return Output::error("error: no model loaded") };
        let Some(snapshot) = loaded.history.pop() else { return Output::error("error: nothing to undo") };
        snapshot.restore(&mut loaded.engine);
        if loaded.engine.method == Method::Symbolic {
            let rounds = loaded.engine.fixpoint.as_ref().map_or(0, |fixpoint| fixpoint.rounds());
            return Output::ok(match rounds {
                0 => "back to the start: the safe states\n".to_string(),
                n => format!("back to after round {n} of the fixpoint\n"),
            });
        }
        Output::ok(format!(
            "back to {} with {}\n",
            match loaded.engine.iterations.len() {
                0 => "the start".to_string(),
                n => format!("after iteration {n}"),
            },
            plural(loaded.engine.predicates.len(), "predicate")
        ))
    }

    fn preds(&self) -> Output {
        let Ok(loaded) = self.loaded() else { return Output::error("error: no model loaded") };
        let engine = &loaded.engine;
        if engine.method == Method::Symbolic {
            return Output::ok(
                "the symbolic engine uses no predicates; :game shows its regions (:engine cegar for abstraction refinement)\n",
            );
        }
        let mut text = String::new();
        let width = engine
            .predicates
            .list
            .iter()
            .map(|p| engine.game.show(&p.formula).to_string().chars().count())
            .max()
            .unwrap_or(0);
        for (index, predicate) in engine.predicates.list.iter().enumerate() {
            let formula = engine.game.show(&predicate.formula).to_string();
            let _ = writeln!(
                text,
                "{:>4}. {formula:<width$}   {:<10}   {}",
                index + 1,
                view::predicate_visibility(&engine.game, &predicate.vars),
                predicate.origin,
            );
        }
        Output::ok(text)
    }

    fn last_game(&self) -> Result<(&Engine, &AbstractGame), Output> {
        let loaded = self.loaded()?;
        match &loaded.engine.last_game {
            Some(game) => Ok((&loaded.engine, game)),
            None if loaded.engine.method == Method::Symbolic => Err(Output::error(
                "error: the symbolic engine builds no abstract game; :game shows its regions, :simulate and :export certificate its verdict (:engine cegar for abstraction refinement)",
            )),
            None => Err(Output::error("error: no abstract game yet; use :step")),
        }
    }

    /// The symbolic engine's regions of its last round, per letter.
    fn regions(engine: &Engine, fixpoint: &crate::symbolic::Fixpoint) -> Output {
        let regions = match fixpoint.readable_last(&engine.game, None) {
            Ok(regions) => regions,
            Err(failure) => return Output::error(format!("error: the regions could not be simplified: {failure}")),
        };
        let mut text = format!(
            "fixpoint after {}{}\n",
            plural(fixpoint.rounds(), "round"),
            if fixpoint.finished { " (finished)" } else { "" }
        );
        let mut section = |title: &str, formulas: &[crate::ir::Formula]| {
            for (letter, formula) in formulas.iter().enumerate() {
                let _ = writeln!(
                    text,
                    "  {title} where the last output was {}: {}",
                    view::letter_text(&engine.game, Some(letter)),
                    engine.game.show(formula)
                );
            }
        };
        section("winning system states", &regions.system);
        section("winning environment states", &regions.environment);
        let letters = engine.game.alphabet.len();
        if regions.system.len() < letters || (fixpoint.rounds() > 0 && regions.environment.len() < letters) {
            text.push_str(
                "  (the other outputs' regions were not computed: the round stopped at the first whose initial states lie outside)\n",
            );
        }
        Output::ok(text)
    }

    fn game_summary(&self) -> Output {
        if let Some(loaded) = self.loaded.as_ref() {
            if loaded.engine.method == Method::Symbolic {
                return match &loaded.engine.fixpoint {
                    Some(fixpoint) => Self::regions(&loaded.engine, fixpoint),
                    None => Output::error("error: no round yet; use :step"),
                };
            }
        }
        let (engine, abstract_game) = match self.last_game() {
            Ok(found) => found,
            Err(output) => return output,
        };
        let system = abstract_game.sets.iter().filter(|set| set.player == Player::System).count();
        let unsafe_count = abstract_game.unsafe_sets.iter().filter(|u| **u).count();
        let mut text = format!(
            "abstract game of iteration {}: {} ({system} system, {} environment), {}, {} initial, {} unsafe, {}",
            engine.iterations.len(),
            plural(abstract_game.sets.len(), "knowledge set"),
            abstract_game.sets.len() - system,
            plural(abstract_game.edge_count(), "edge"),
            abstract_game.initial.len(),
            unsafe_count,
            plural(abstract_game.dead_ends, "dead end"),
        );
        let unbuilt = abstract_game.explored.iter().filter(|built| !**built).count();
        if unbuilt > 0 {
            let _ = write!(text, ", {unbuilt} not built (the controller found does not reach them)");
        }
        if let Some(solution) = &engine.last_solution {
            let _ = write!(text, "; winner {}", view::winner_name(solution.winner));
        }
        text.push('\n');
        for (id, set) in abstract_game.sets.iter().enumerate() {
            let mut flags = Vec::new();
            if abstract_game.initial.contains(&id) {
                flags.push("initial".to_string());
            }
            if abstract_game.unsafe_sets[id] {
                flags.push("unsafe".to_string());
            }
            if let Some(Some(rank)) = engine.last_solution.as_ref().and_then(|s| s.rank.get(id)) {
                flags.push(format!("environment wins in {rank}"));
            }
            let successors: Vec<String> = abstract_game.moves[id]
                .iter()
                .map(|m| {
                    let to: Vec<String> = m.successors.iter().map(|s| s.to_string()).collect();
                    format!("{} → {}", view::letter_text(&engine.game, m.letter), to.join(","))
                })
                .collect();
            let _ = writeln!(
                text,
                "  set {id:>3} {:<11} {:<10} {}{}",
                view::player_name(set.player),
                plural(set.vectors.len(), "vector"),
                match (abstract_game.explored[id], successors.is_empty()) {
                    (false, _) => "not built".to_string(),
                    (true, true) => "no moves".to_string(),
                    (true, false) => successors.join("; "),
                },
                if flags.is_empty() { String::new() } else { format!("  ({})", flags.join(", ")) },
            );
        }
        Output::ok(text)
    }

    fn state(&self, id: usize) -> Output {
        let (engine, abstract_game) = match self.last_game() {
            Ok(found) => found,
            Err(output) => return output,
        };
        let Some(set) = abstract_game.sets.get(id) else {
            return Output::error(format!(
                "error: there is no knowledge set {id}; the last abstract game has sets 0 to {}",
                abstract_game.sets.len().saturating_sub(1)
            ));
        };
        let game = &engine.game;
        let mut text = format!(
            "set {id} ({}{}{})\n  formula: {}\n  bit vectors (one bit per predicate 1..{}):\n",
            view::player_name(set.player),
            if abstract_game.initial.contains(&id) { ", initial" } else { "" },
            if abstract_game.unsafe_sets[id] { ", unsafe" } else { "" },
            game.show(&view::knowledge_formula(&engine.predicates, set)),
            set.vectors.first().map_or(0, |bits| bits.len()),
        );
        for bits in &set.vectors {
            let _ = writeln!(text, "    {}", bits.to_text());
        }
        for m in &abstract_game.moves[id] {
            let to: Vec<String> = m.successors.iter().map(|s| s.to_string()).collect();
            let _ = writeln!(text, "  move {} → {}", view::letter_text(game, m.letter), to.join(", "));
        }
        if !abstract_game.explored[id] {
            text.push_str("  moves not built: the controller found does not reach this set\n");
        }
        Output::ok(text)
    }

    fn strategy(&self) -> Output {
        let (engine, abstract_game) = match self.last_game() {
            Ok(found) => found,
            Err(output) => return output,
        };
        let Some(solution) = engine.last_solution.as_ref().filter(|s| s.winner == Winner::System) else {
            return Output::error("error: the system does not win the last abstract game; there is no controller");
        };
        let mut text = format!(
            "controller over {} (initial {:?}):\n",
            plural(engine.predicates.len(), "predicate"),
            abstract_game.initial
        );
        for id in crate::game::controller_region(abstract_game, solution) {
            let set = &abstract_game.sets[id];
            if set.player != Player::System {
                continue;
            }
            let Some(choice) = solution.strategy[id] else { continue };
            let chosen = &abstract_game.moves[id][choice];
            let to: Vec<String> = chosen.successors.iter().map(|s| s.to_string()).collect();
            let _ = writeln!(
                text,
                "  in set {id:>3} play {:<8} → {}   [{}]",
                view::letter_text(&engine.game, chosen.letter),
                to.join(", "),
                view::short(engine.game.show(&view::knowledge_formula(&engine.predicates, set)).to_string()),
            );
        }
        Output::ok(text)
    }

    fn last_tree(&self) -> Result<(&Engine, &AbstractGame, &CounterexampleTree), Output> {
        let (engine, abstract_game) = self.last_game()?;
        match &engine.last_tree {
            Some(tree) => Ok((engine, abstract_game, tree)),
            None => Err(Output::error("error: the last iteration has no counterexample tree (the system won it)")),
        }
    }

    fn tree(&self, depth: usize) -> Output {
        match self.last_tree() {
            Ok((engine, abstract_game, tree)) => {
                Output::ok(view::tree_text(&engine.game, &engine.predicates, abstract_game, tree, depth))
            }
            Err(output) => output,
        }
    }

    fn node(&self, id: usize) -> Output {
        let (engine, abstract_game, tree) = match self.last_tree() {
            Ok(found) => found,
            Err(output) => return output,
        };
        let Some(node) = tree.nodes.get(id) else {
            return Output::error(format!(
                "error: there is no node {id}; the tree has nodes 0 to {}",
                tree.len().saturating_sub(1)
            ));
        };
        let game = &engine.game;
        let set = &abstract_game.sets[node.set];
        let mut text = format!("node {id}: {} set {}", view::player_name(set.player), node.set);
        if let Some(parent) = node.parent {
            let _ = write!(text, ", reached from node {parent} by {}", view::letter_text(game, node.letter));
        }
        match node.leaf {
            Some(LeafKind::Unsafe) => text.push_str(", leaf: unsafe"),
            Some(LeafKind::NoMove) => text.push_str(", leaf: no move for the system"),
            Some(LeafKind::Loop(ancestor)) => {
                let _ = write!(text, ", leaf: repeats the set of node {ancestor} (a loop without the goal)");
            }
            None => {
                let children: Vec<String> = node.children.iter().map(|c| c.to_string()).collect();
                let _ = write!(text, ", children {}", children.join(", "));
            }
        }
        let _ = writeln!(text, "\n  knowledge set: {}", game.show(&view::knowledge_formula(&engine.predicates, set)));
        for bits in &set.vectors {
            let _ = writeln!(text, "    {}", bits.to_text());
        }
        let traces = TraceFormulas::new(game, &engine.predicates, abstract_game, tree);
        let names: Vec<&str> = game.variables.iter().map(|v| v.name.as_str()).chain(["turn"]).collect();
        let _ = writeln!(text, "  shared copy of the observable variables: #{}", traces.shared(id));
        let witness = match &engine.verdict {
            Some(Verdict::Unrealizable(witness)) => Some(witness),
            _ => None,
        };
        let answer = |parts: &[TracePart]| match traces.check(parts, Some(SOLVER_TIMEOUT)) {
            Answer::Sat => "satisfiable".to_string(),
            Answer::Unsat => "unsatisfiable".to_string(),
            Answer::Unknown(_) if interrupted() => "not decided (interrupted)".to_string(),
            Answer::Unknown(reason) => format!("unknown ({reason})"),
        };
        for (index, path) in traces.paths().iter().enumerate() {
            let Some(position) = path.iter().position(|n| *n == id) else { continue };
            let copy = traces.copy(id, index);
            let vars: Vec<String> = names.iter().map(|v| format!("{v}#{copy}")).collect();
            let _ = writeln!(text, "  trace {}: copy {}", traces.name(index), vars.join(", "));
            let whole = traces.trace(index, 0, path.len(), true);
            let _ = writeln!(
                text,
                "    from the initial states to this node: {}",
                answer(&traces.trace(index, 0, position + 1, true))
            );
            let _ = writeln!(
                text,
                "    from this node to the leaf: {}",
                answer(&traces.trace(index, position, path.len(), false))
            );
            let _ = writeln!(text, "    the whole trace, from the initial states to the leaf: {}", answer(&whole));
            // The whole trace formula, as the analyser encodes it, with init first.
            let _ = writeln!(text, "    the trace formula, the conjunction of:");
            let mut parts: Vec<&TracePart> = whole.iter().collect();
            parts.sort_by_key(|part| part.source != Source::Init);
            let labels: Vec<String> =
                parts.iter().map(|part| view::source_text(game, tree, part.source) + ":").collect();
            let width = labels.iter().map(|label| label.chars().count()).max().unwrap_or(0);
            for (label, part) in labels.iter().zip(parts) {
                let formula = view::trace_part_text(game, &engine.predicates, abstract_game, part);
                let _ = writeln!(text, "      {label:<width$} {formula}");
            }
            let state = witness.and_then(|w| w.traces.get(index)).and_then(|t| t.iter().find(|s| s.node == id));
            if let Some(state) = state {
                let values: Vec<String> = state
                    .values
                    .iter()
                    .enumerate()
                    .map(|(var, value)| format!("{}#{copy} = {}", names[var], view::value_text(game, var, value)))
                    .chain([format!("turn#{copy} = {}", view::player_name(state.turn))])
                    .collect();
                let _ = writeln!(text, "    concrete state (genuine counterexample): {}", values.join(", "));
            }
        }
        if interrupted() {
            text.push_str("interrupted: z3 was stopped, and the formulas marked so were not decided\n");
        }
        Output::ok(text)
    }

    fn simulate(&self, steps: usize) -> Output {
        let Ok(loaded) = self.loaded() else { return Output::error("error: no model loaded") };
        let engine = &loaded.engine;
        let Some(certificate) = &engine.certificate else {
            return Output::error("error: no verdict with a certificate yet; use :run");
        };
        let options = crate::simulate::Options { steps, ..crate::simulate::Options::default() };
        let run = crate::simulate::simulate(&engine.game, certificate, &options);
        let header = match run.trace {
            Some(trace) => format!("replaying run {trace} of the counterexample\n"),
            None => "the certificate's controller against the game\n".to_string(),
        };
        let text = header + &crate::simulate::run_text(&engine.game, &run);
        if run.outcome.agrees_with_verdict() {
            Output::ok(text)
        } else {
            Output::error(text)
        }
    }

    fn plot(&self, file: &str, plane: Option<&(String, String)>) -> Output {
        let Ok(loaded) = self.loaded() else { return Output::error("error: no model loaded") };
        if let Err(output) = self.output_path(file) {
            return output;
        }
        let engine = &loaded.engine;
        let Some(certificate) = &engine.certificate else {
            return Output::error("error: no verdict with a certificate yet; use :run");
        };
        let game = &engine.game;
        let run = crate::simulate::simulate(game, certificate, &crate::simulate::Options::default());
        let title = format!("{}: {}", game.name, crate::simulate::outcome_text(&run.outcome));
        let drawn = match plane {
            Some((x, y)) => match (game.var_named(x), game.var_named(y)) {
                (Some(x), Some(y)) => crate::simulate::picture::trajectory(game, &run, x, y, &title),
                _ => return Output::error(format!("error: `{x}` and `{y}` must be variables of the model")),
            },
            None => crate::simulate::picture::time_series(game, &run, &[], &title),
        };
        let svg = match drawn {
            Ok(svg) => svg,
            Err(message) => return Output::error(format!("error: {message}")),
        };
        match self.write_output(file, &svg) {
            Ok(()) => Output::ok(format!(
                "wrote {file} ({} steps, {})\n",
                run.steps.len(),
                crate::simulate::outcome_text(&run.outcome)
            )),
            Err(output) => output,
        }
    }

    fn why(&self) -> Output {
        let Ok(loaded) = self.loaded() else { return Output::error("error: no model loaded") };
        let engine = &loaded.engine;
        let Some(iteration) = engine.iterations.last() else {
            return Output::ok("no iteration yet; use :step\n");
        };
        let mut text = format!("iteration {}: ", iteration.index);
        match (&iteration.verdict, iteration.winner) {
            (Some(Verdict::Realizable), _) => text.push_str(
                "the system wins the abstract game, and its controller passed the independent check on the concrete game: the predicates are precise enough\n",
            ),
            (Some(Verdict::Unrealizable(_)), _) => text.push_str(
                "the environment wins the abstract game and the tree formula of its counterexample tree is satisfiable: the counterexample is genuine (:node N shows the concrete states)\n",
            ),
            // Never recorded: an interrupted iteration is undone.
            (Some(Verdict::Interrupted), _) => text.push_str("interrupted\n"),
            (Some(Verdict::Inconclusive(reason)), _) => {
                let _ = writeln!(text, "no verdict: {reason}");
                for line in &iteration.explanation {
                    let _ = writeln!(text, "  {line}");
                }
            }
            (None, _) => {
                text.push_str("the environment wins the abstract game, but its counterexample tree is spurious:\n");
                for line in &iteration.explanation {
                    let _ = writeln!(text, "  {line}");
                }
                for index in &iteration.added {
                    let predicate = &engine.predicates.list[*index];
                    let source = match &predicate.origin {
                        Origin::Precondition { node, .. } => format!("the node formula (precondition) of node {node}"),
                        Origin::Interpolant { node, .. } => format!("the interpolant at node {node}"),
                        Origin::ObservableBound { node, .. } => {
                            format!("what the observed inputs say of node {node}'s node formula")
                        }
                        Origin::Widened { .. } => "widening of the family of bounds refinement steps along".to_string(),
                        Origin::Initial | Origin::User | Origin::Hint | Origin::WinningRegion { .. } => {
                            predicate.origin.to_string()
                        }
                    };
                    let _ = writeln!(text, "  {source} gave predicate {}: {}", index + 1, engine.game.show(&predicate.formula));
                }
            }
        }
        Output::ok(text)
    }

    fn sensors(&self) -> Output {
        let Ok(loaded) = self.loaded() else { return Output::error("error: no model loaded") };
        let engine = &loaded.engine;
        let game = &engine.game;
        let mut text = String::new();
        for (index, predicate) in engine.predicates.list.iter().enumerate() {
            let hidden = view::hidden_inputs(game, &predicate.vars);
            if hidden.is_empty() {
                continue;
            }
            let reads: Vec<String> = hidden
                .iter()
                .map(|var| {
                    let how = match view::visibility(game, *var) {
                        view::Visibility::Never => "never observed".to_string(),
                        view::Visibility::When(condition) => format!("observed only when {condition}"),
                        view::Visibility::Always => "observed".to_string(),
                    };
                    format!("{} ({how})", game.var(*var).name)
                })
                .collect();
            let _ = writeln!(
                text,
                "{:>4}. {}   reads {}; {}",
                index + 1,
                game.show(&predicate.formula),
                reads.join(", "),
                predicate.origin
            );
        }
        if text.is_empty() {
            text.push_str("every predicate is over observed inputs and outputs: no new sensor is needed\n");
        } else {
            text.insert_str(0, "predicates over inputs that are not always observed (candidate sensors):\n");
        }
        Output::ok(text)
    }

    fn observe(&mut self, var: &str, edit: ObserveEdit) -> Output {
        let Ok(loaded) = self.loaded() else { return Output::error("error: no model loaded") };
        let game = &loaded.engine.game;
        match game.var_named(var) {
            Some(id) if game.var(id).role == Role::Input => {}
            _ => {
                let inputs: Vec<String> = game.inputs().map(|id| game.var(id).name.clone()).collect();
                return Output::error(format!("error: `{var}` is not an input; the inputs are {}", inputs.join(", ")));
            }
        }
        if let ObserveEdit::When(formula) = &edit {
            if let Err(diagnostics) = crate::syntax::parse_expr(formula) {
                return Output::error(formula::render_typed(&diagnostics, formula));
            }
        }
        let mut edits: Vec<(String, ObserveEdit)> = loaded.edits.iter().filter(|(v, _)| v != var).cloned().collect();
        edits.push((var.to_string(), edit.clone()));
        let (source, offsets) = apply_edits(&loaded.file_source, &edits);
        let (_, checked) = check_source(&source);
        let Some(new_game) = checked.game else {
            let line = observe_text(var, &edit);
            let offset = offsets.last().copied().unwrap_or(0);
            let typed = match &edit {
                ObserveEdit::When(formula) => formula.clone(),
                _ => line.clone(),
            };
            let start = offset + line.len() - typed.len();
            return Output::error(formula::render_inserted(&checked.diagnostics, &source, start, &typed));
        };
        let (engine, engine_note) = new_engine(&self.options, new_game, &source);
        let Some(loaded) = self.loaded.as_mut() else { return Output::error("error: no model loaded") };
        loaded.edits = edits;
        loaded.source = source;
        loaded.engine = engine;
        loaded.engine_note = engine_note;
        loaded.history.clear();
        // A new sensor model may change which engine `auto` (or `symbolic`) gets.
        Output::ok(format!(
            "sensor model: {}; restarted from {}\n{}",
            observe_text(var, &edit),
            plural(loaded.engine.predicates.len(), "initial predicate"),
            Self::engine_lines(loaded)
        ))
    }

    fn pred(&mut self, typed: &str) -> Output {
        let Ok(loaded) = self.loaded() else { return Output::error("error: no model loaded") };
        let formula = match formula::lower(&loaded.source, typed) {
            Ok(formula) => formula,
            Err(text) => return Output::error(text),
        };
        let Some(loaded) = self.loaded.as_mut() else { return Output::error("error: no model loaded") };
        let snapshot = Snapshot::of(&loaded.engine);
        let before = loaded.engine.predicates.len();
        let added = loaded.engine.add_predicate(&formula);
        if added == 0 {
            return Output::ok("no new predicate: every atom is already one\n");
        }
        loaded.history.push(snapshot);
        // A verdict was for the old predicates; the next :step decides again.
        loaded.engine.verdict = None;
        Output::ok(added_since(&loaded.engine, before))
    }

    /// `:seed`: the predicates `psg solve --seed-full-observation` starts from, added
    /// now, like `:pred` (`:back` takes them away).
    fn seed(&mut self) -> Output {
        let Some(loaded) = self.loaded.as_mut() else { return Output::error("error: no model loaded") };
        // As `psg solve --seed-full-observation`: where the symbolic engine answers
        // (auto's first abstraction hands over to it), predicates change nothing.
        if loaded.engine.method == Method::Symbolic || loaded.engine.probe {
            return Output::error(
                "error: every input is observed, and the symbolic engine needs no predicates (:engine cegar and :load again to refine from a seed)",
            );
        }
        let snapshot = Snapshot::of(&loaded.engine);
        let before = loaded.engine.predicates.len();
        let added = match loaded.engine.seed_from_full_observation() {
            Ok(added) => added,
            Err(_) if interrupted() => return Output::ok("interrupted: no predicate added\n"),
            Err(reason) => return Output::error(format!("error: no seed from full observation: {reason}")),
        };
        if added == 0 {
            return Output::ok("no new predicate: every atom of the winning region is already one\n");
        }
        loaded.history.push(snapshot);
        loaded.engine.verdict = None;
        Output::ok(added_since(&loaded.engine, before))
    }

    fn sat(&self, typed: &str) -> Output {
        let Ok(loaded) = self.loaded() else { return Output::error("error: no model loaded") };
        let formula = match formula::lower(&loaded.source, typed) {
            Ok(formula) => formula,
            Err(text) => return Output::error(text),
        };
        let game = &loaded.engine.game;
        let mut encoder = Encoder::new(game);
        let solver = SmtSolver::new(Phase::Analysis, Some(SOLVER_TIMEOUT));
        solver.assert(&encoder.formula(&formula, 0, 0));
        solver.assert(&encoder.domain(0));
        solver.assert(&encoder.formula(&game.invariant(Time::Current), 0, 0));
        match solver.check() {
            Answer::Unsat => Output::ok("unsat\n"),
            Answer::Unknown(_) if interrupted() => Output::ok("interrupted: z3 was stopped before it answered\n"),
            Answer::Unknown(reason) => Output::ok(format!("unknown ({reason})\n")),
            Answer::Sat => {
                let Some(model) = solver.model() else { return Output::ok("sat\n") };
                let mut vars: Vec<usize> = formula.variables().into_iter().map(|(var, _)| var.0).collect();
                vars.sort_unstable();
                vars.dedup();
                let mut parts: Vec<String> = vars
                    .iter()
                    .map(|&var| {
                        let value = match encoder.value(&model, crate::ir::VarId(var), 0) {
                            ModelValue::Bool(b) => b.to_string(),
                            ModelValue::Num(n) => n.to_string(),
                            ModelValue::Enum(index) => {
                                view::value_text(game, var, &crate::ir::eval::Value::Enum(index))
                            }
                        };
                        format!("{} = {value}", game.variables[var].name)
                    })
                    .collect();
                if formula.mentions_turn() {
                    let turn = Encoder::truth(&model, &encoder.turn(0));
                    parts.push(format!("turn = {}", if turn { "system" } else { "environment" }));
                }
                if parts.is_empty() {
                    Output::ok("sat\n")
                } else {
                    Output::ok(format!("sat: {}\n", parts.join(", ")))
                }
            }
        }
    }

    fn export(&self, kind: ExportKind, file: &str) -> Output {
        if let Err(output) = self.output_path(file) {
            return output;
        }
        let (engine, abstract_game) = match self.last_game() {
            Ok(found) => found,
            Err(output) => return output,
        };
        let text = match kind {
            ExportKind::Certificate => match &engine.certificate {
                Some(certificate) => crate::engine::certificate::written(&engine.game, certificate).to_json(),
                None => {
                    return Output::error(
                        "error: there is no verdict yet, so no certificate; `:run` or `:step` until there is one",
                    )
                }
            },
            ExportKind::Game => view::game_dot(&engine.game, abstract_game, engine.last_solution.as_ref()),
            ExportKind::Tree => match &engine.last_tree {
                Some(tree) => view::tree_dot(&engine.game, abstract_game, tree),
                None => return Output::error("error: the last iteration has no counterexample tree"),
            },
            ExportKind::Strategy => match engine.last_solution.as_ref().filter(|s| s.winner == Winner::System) {
                Some(solution) => {
                    let document = crate::engine::export::controller_json(
                        &engine.game,
                        &engine.predicates,
                        abstract_game,
                        solution,
                    );
                    serde_json::to_string_pretty(&document).unwrap_or_default() + "\n"
                }
                None => {
                    return Output::error(
                        "error: the system does not win the last abstract game; there is no controller",
                    )
                }
            },
        };
        match self.write_output(file, &text) {
            Ok(()) => Output::ok(format!("wrote {file} ({} lines)\n", text.lines().count())),
            Err(output) => output,
        }
    }

    /// Where an export to `file` goes: refused, with the failure `psg solve` gives,
    /// when it is a file the session read a model from (`:export tree m.psg` would
    /// replace the model) or when its directory does not exist (a typo should not make
    /// directories).
    fn output_path(&self, file: &str) -> Result<PathBuf, Output> {
        let path = self.resolve(file);
        let inputs: Vec<&Path> = self.inputs.iter().map(PathBuf::as_path).collect();
        if let Err(message) = crate::output::refuse_input_as_output(&path, &inputs) {
            return Err(Output::error(Failure::InputAsOutput(message).report()));
        }
        if let Some(parent) = path.parent().filter(|parent| !parent.as_os_str().is_empty()) {
            if !parent.is_dir() {
                let error = format!("the directory {} does not exist", parent.display());
                return Err(Output::error(Failure::unwritable(file, error).report()));
            }
        }
        Ok(path)
    }

    /// Writes an export (see [`Session::output_path`]) as `psg solve` writes its files.
    fn write_output(&self, file: &str, text: &str) -> Result<(), Output> {
        let path = self.output_path(file)?;
        crate::output::write_atomically(&path, text.as_bytes())
            .map_err(|error| Output::error(Failure::unwritable(file, error).report()))
    }
}

/// `:help` and `:help CMD`.
pub fn help(topic: Option<&str>) -> Output {
    match topic {
        None => {
            let mut text = String::from("commands (aliases in brackets):\n");
            for info in COMMANDS {
                let aliases: Vec<String> = info.aliases.iter().map(|a| format!(":{a}")).collect();
                let aliases = if aliases.is_empty() { String::new() } else { format!(" [{}]", aliases.join(" ")) };
                let _ = writeln!(text, "  {:<48} {}", format!("{}{aliases}", info.usage), info.summary);
            }
            text.push_str("formulas use the syntax of .psg files (docs/language.md); :help CMD explains one command\n");
            Output::ok(text)
        }
        Some(name) => match command::lookup(name) {
            Some(info) => {
                let aliases: Vec<String> = info.aliases.iter().map(|a| format!(":{a}")).collect();
                let mut text = format!("{}\n  {}\n", info.usage, info.summary);
                if !aliases.is_empty() {
                    let _ = writeln!(text, "  aliases: {}", aliases.join(", "));
                }
                let _ = writeln!(text, "  example: {}", info.example);
                Output::ok(text)
            }
            None => Output::error(format!("error: no command `{name}`; type :help for the list")),
        },
    }
}

/// The text with every ", 1.234 s" duration and every "1.234 s in all" line removed,
/// for transcripts that must not depend on how fast the machine is.
fn without_seconds(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        if line.ends_with(" s in all") {
            continue;
        }
        let mut rest = line;
        while let Some(at) = rest.find(", ") {
            let (before, after) = rest.split_at(at);
            out.push_str(before);
            let tail = &after[2..];
            let digits = tail.chars().take_while(|c| c.is_ascii_digit() || *c == '.').count();
            if digits > 0 && tail[digits..].starts_with(" s") {
                rest = &tail[digits + 2..];
            } else {
                out.push_str(", ");
                rest = tail;
            }
        }
        out.push_str(rest);
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_edit_splits_an_observe_line_that_lists_several_inputs() {
        let source = "input a: real\ninput b: real\ninput c: real\nobserve a, b, c when a >= 1\ninit a == 0\n";
        let edits = vec![("b".to_string(), ObserveEdit::Never)];
        let (edited, offsets) = apply_edits(source, &edits);
        assert_eq!(
            edited,
            "input a: real\ninput b: real\ninput c: real\nobserve b never\nobserve a, c when a >= 1\ninit a == 0\n"
        );
        assert!(edited[offsets[0]..].starts_with("observe b never"));
        let edits = vec![("c".to_string(), ObserveEdit::Always), ("a".to_string(), ObserveEdit::Always)];
        let (edited, offsets) = apply_edits(source, &edits);
        assert_eq!(
            edited,
            "input a: real\ninput b: real\ninput c: real\nobserve c always\nobserve a always\nobserve b when a >= 1\ninit a == 0\n"
        );
        assert!(edited[offsets[1]..].starts_with("observe a always"));
    }
}
