//! `psg solve`: runs the engine on a model and reports the verdict, the iterations and
//! where the time went, as text or as one JSON document; on request it writes the
//! controller as JSON (`--strategy`) and the last abstract game and counterexample tree
//! as Graphviz files (`--dot`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serde_json::json;

use psg::certify::DeadEnds;
use psg::check::check_source;
use psg::check::reference::lower_as_written;
use psg::engine::dead_ends::{Report, Search};
use psg::engine::export::{controller_json, game_dot, player_name, tree_dot};
use psg::engine::{Costs, Engine, Inconclusive, Iteration, Limits, Verdict};
use psg::game::Winner;
use psg::ir::eval::Value;
use psg::refine::RefinementKind;
use psg::{errln, outln};

use psg::failure::Failure;

use super::common::{
    fail, print_diagnostics, print_failure, read, refuse_inputs_as_outputs, EXIT_DIAGNOSTICS, EXIT_FAILURE,
};

/// Exit codes: distinct for each verdict.
const EXIT_REALIZABLE: u8 = 0;
const EXIT_UNREALIZABLE: u8 = 10;
const EXIT_INCONCLUSIVE: u8 = 20;
/// The model has errors.
const EXIT_ERROR: u8 = EXIT_DIAGNOSTICS;

/// What `psg solve` prints and writes besides the verdict.
#[derive(Debug, Clone, Default)]
pub struct Options {
    pub json: bool,
    pub verbose: bool,
    /// Where to write the controller (JSON) when the model is realizable.
    pub strategy: Option<PathBuf>,
    /// The directory for `game.dot` and `tree.dot`.
    pub dot: Option<PathBuf>,
    /// See `Engine::whole_game`.
    pub whole_game: bool,
    /// See `Engine::seed_from_full_observation`.
    pub seed_full_observation: bool,
    /// See `Engine::widening`.
    pub widening: bool,
    /// Look for reckoned inputs (`Engine::new`; off: `Engine::plain`).
    pub reckoning: bool,
    /// Where to write the verdict's certificate (JSON).
    pub certificate: Option<PathBuf>,
    /// The directory for the certificate's SMT-LIB obligations.
    pub certificate_smt: Option<PathBuf>,
    /// Where to write the controller as code, and in which language.
    pub emit_controller: Option<(psg::codegen::Language, PathBuf)>,
    /// Print every trace of a counterexample, not only the first.
    pub all_traces: bool,
    /// The memory cap in bytes (see `psg::memory`).
    pub max_memory: u64,
    /// Which engine to run (`--engine`).
    pub engine: psg::engine::EngineChoice,
    /// Look for a concrete dead end after a realizable verdict (off with
    /// `--no-dead-end-search`).
    pub dead_end_search: bool,
    /// How an environment state with no move reads (`--dead-ends`).
    pub dead_ends: DeadEnds,
}

use psg::engine::dead_ends::DEAD_END_SECONDS;

pub fn solve(path: &Path, limits: Limits, options: &Options) -> ExitCode {
    // Before any z3 context is made: z3's own cap backs up the watcher's below.
    psg::smt::limit_memory(options.max_memory);
    let source = match read(path) {
        Ok(source) => source,
        Err(code) => return code,
    };
    // Refused before the (possibly long) solve, so that nothing is overwritten later.
    let outputs = options
        .strategy
        .iter()
        .cloned()
        .chain(options.dot.iter().flat_map(|dir| [dir.join("game.dot"), dir.join("tree.dot")]))
        .chain(options.certificate.iter().cloned())
        .chain(options.emit_controller.iter().map(|(_, out)| out.clone()));
    if let Err(code) = refuse_inputs_as_outputs(outputs, &[path]) {
        return code;
    }
    // The files asked for are written even when nobody reads stdout (`| true`).
    if options.strategy.is_some()
        || options.dot.is_some()
        || options.certificate.is_some()
        || options.certificate_smt.is_some()
        || options.emit_controller.is_some()
    {
        psg::output::keep_going_when_stdout_fails();
    }
    let (parsed, mut checked) = check_source(&source);
    if let (Some(game), false) = (&checked.game, checked.has_errors()) {
        checked.diagnostics.extend(psg::certify::model_warnings(&parsed, game));
    }
    print_diagnostics(&checked.diagnostics, path, &source);
    let Some(game) = checked.game else { return ExitCode::from(EXIT_ERROR) };
    let started = Instant::now();
    let time_limit = limits.timeout;
    // The verdict's certificate is checked against the model as written too, lowered
    // a second time, so that a lowering mistake cannot vouch for itself.
    let mut as_written = lower_as_written(&parsed.model).map_err(|error| error.to_string());
    // The stricter reading is a game of its own: both lowerings get the dead-end spec,
    // each computed from its own transition, and their comparison proves them the same.
    let game = match options.dead_ends {
        DeadEnds::EnvironmentLoses => game,
        DeadEnds::SystemLoses => {
            let strict = psg::engine::dead_ends::system_loses(game, time_limit);
            as_written = as_written.and_then(|reference| psg::engine::dead_ends::system_loses(reference, time_limit));
            match strict {
                Ok(game) => game,
                Err(reason) => return no_dead_end_spec(path, &reason, options.json),
            }
        }
    };
    let mut engine = if options.reckoning { Engine::new(game, limits) } else { Engine::plain(game, limits) };
    engine.as_written = Some(as_written);
    engine.dead_ends = options.dead_ends;
    engine.whole_game = options.whole_game;
    engine.widening = options.widening;
    let method = match engine.choose(options.engine) {
        Ok(method) => method,
        Err(not_applicable) => {
            return fail(&Failure::EngineNotApplicable { path: path.to_path_buf(), reason: not_applicable.to_string() })
        }
    };
    let mut warnings = Vec::new();
    if let Some(reason) = &engine.reckoning_undecided {
        warnings.push(format!("no input was taken as reckoned: z3 could not finish the search ({reason})"));
    }
    if options.seed_full_observation {
        if method == psg::engine::Method::Symbolic {
            warnings.push(
                "--seed-full-observation does nothing here: every input is observed, and the symbolic engine needs no predicates"
                    .to_string(),
            );
        } else {
            match engine.seed_from_full_observation() {
                Ok(added) if options.verbose && !options.json => outln!(
                    "seeded with {added} atom{} of the winning region with every input observed",
                    if added == 1 { "" } else { "s" }
                ),
                Ok(_) => {}
                Err(reason) => warnings.push(format!("no seed from full observation: {reason}")),
            }
        }
    }
    // The memory cap interrupts the run (as Ctrl-C does in the REPL): the z3 call in
    // progress stops and the step ends as interrupted.
    let over_memory = std::sync::Arc::new(AtomicBool::new(false));
    let watch = psg::memory::Watch::start(options.max_memory, over_memory.clone());
    // A terminal user sees what is happening; nothing is drawn for a pipe or a log.
    let progress = super::progress::start("psg solve", options.json, options.verbose);
    engine.progress = progress.as_ref().map(|(reporter, _)| reporter.clone());
    psg::smt::interruptible(&over_memory, || {
        while engine.verdict.is_none() {
            let iteration = engine.step();
            // A step that was interrupted would be taken again forever.
            if matches!(iteration.verdict, Some(Verdict::Interrupted)) {
                break;
            }
            if options.verbose && !options.json {
                print_iteration(&engine, &iteration);
            }
        }
    });
    if let Some((_, line)) = progress {
        line.finish();
    }
    let peak = watch.finish();
    let elapsed = started.elapsed().as_secs_f64();
    let verdict = match engine.verdict.clone() {
        Some(verdict) => verdict,
        None if over_memory.load(Ordering::SeqCst) => Verdict::Inconclusive(Inconclusive::MemoryLimit {
            limit_mb: options.max_memory >> 20,
            resident_mb: peak >> 20,
            iterations: engine.iterations.len(),
        }),
        None => Verdict::Interrupted,
    };
    let predicates: Vec<String> =
        engine.predicates.list.iter().map(|p| engine.game.show(&p.formula).to_string()).collect();
    // The last abstract game that was built completely (a limit may stop the last
    // iteration before its abstraction is finished).
    let states = engine.iterations.iter().rev().map(|i| i.abstract_states).find(|states| *states > 0).unwrap_or(0);
    let costs = engine.total_costs();
    // Under `env-loses` a system win may rest on states where the environment cannot
    // move, and the verdict says so; the abstract dead-end count sees only sets with no
    // move at all, so one concrete search follows. Under `system-loses` those states
    // are unsafe: nothing rests on them.
    let report = match (&verdict, options.dead_ends) {
        (_, DeadEnds::SystemLoses) => None,
        (Verdict::Realizable, _) if options.dead_end_search => {
            // Worth little time: at most DEAD_END_SECONDS, never past --timeout (z3
            // 4.8's quantifier elimination can take long and then fail); each call with
            // the whole budget took a run decided in 0.2 s to 28.6 s.
            let budget = Duration::from_secs(DEAD_END_SECONDS);
            let budget = time_limit.map_or(budget, |limit| budget.min(limit.saturating_sub(started.elapsed())));
            // Inside an interruptible run, whose watcher stops the call at the deadline.
            let (report, _) = psg::smt::interruptible(&over_memory, || psg::engine::dead_ends::report(&engine, budget));
            Some(report)
        }
        _ => Some(Report {
            abstract_states: engine.last_game.as_ref().map_or(0, |game| game.dead_ends),
            search: Search::NotRun,
            place: "",
        }),
    };
    if let Some(report) = &report {
        if report.abstract_states > 0 {
            warnings.push(dead_end_warning(report.abstract_states));
        }
        match &report.search {
            Search::Found(state) => warnings.push(format!(
                "the environment has no move from {}, e.g. {}; the system wins there by the dead-end rule — often a modelling mistake (a guard or a range that leaves out a case)",
                report.place,
                psg::engine::dead_ends::state_text(&engine.game, state)
            )),
            // Said, not left out: the verdict line cannot say that the win does not rest
            // on dead ends.
            Search::Undecided if report.abstract_states == 0 => warnings.push(format!(
                "the search for a state where the environment has no move did not finish (at most {DEAD_END_SECONDS} s, never past --timeout), so whether the win rests on such states is not known; `--dead-ends system-loses` decides without them"
            )),
            _ => {}
        }
    }
    let qualification = match (&verdict, &report) {
        (Verdict::Realizable, Some(report)) => report.qualification(&engine.game),
        _ => None,
    };
    if options.json {
        let witness = match &verdict {
            Verdict::Unrealizable(witness) => witness_json(&engine, witness),
            _ => serde_json::Value::Null,
        };
        let (reason, reason_kind) = match &verdict {
            Verdict::Inconclusive(reason) => (json!(reason.to_string()), json!(reason.kind())),
            _ => (serde_json::Value::Null, serde_json::Value::Null),
        };
        let origins: Vec<String> = engine.predicates.list.iter().map(|p| p.origin.to_string()).collect();
        let document = json!({
            "file": path.display().to_string(),
            "verdict": verdict.name(),
            "engine": engine.method.name(),
            "vacuous": engine.vacuous,
            "reason": reason,
            "reason_kind": reason_kind,
            "iterations": engine.iterations.len(),
            "predicates": predicates,
            "predicate_origins": origins,
            "abstract_states": states,
            "dead_ends": dead_ends_json(&engine, options.dead_ends, &verdict, report.as_ref()),
            "warnings": warnings,
            "seconds": elapsed,
            "phases": costs_json(&costs),
            "witness": witness,
            "iterations_report": engine.iterations.iter().map(|i| iteration_json(&engine, i)).collect::<Vec<_>>(),
            "reckoned": engine.reckoning.as_ref().map_or_else(Vec::new, |reckoning| reckoning.names()),
            "hand_overs": engine.hand_overs.iter().map(|hand_over| json!({
                "iteration": hand_over.iteration,
                "from": hand_over.from.name(),
                "to": hand_over.to.name(),
                "why": hand_over.why,
            })).collect::<Vec<_>>(),
        });
        outln!("{}", serde_json::to_string_pretty(&document).unwrap_or_default());
    } else {
        match &verdict {
            Verdict::Realizable if engine.vacuous => outln!(
                "{}: realizable, vacuously: the model has no initial state (`init` is unsatisfiable)",
                path.display()
            ),
            Verdict::Realizable => match (&qualification, options.dead_ends) {
                (Some(qualification), _) => {
                    outln!("{}: realizable (controller checked independently), {qualification}", path.display())
                }
                (None, DeadEnds::SystemLoses) => outln!(
                    "{}: realizable (controller checked independently; dead ends count against the system, and the environment can move wherever the controller goes)",
                    path.display()
                ),
                (None, DeadEnds::EnvironmentLoses) => {
                    outln!("{}: realizable (controller checked independently)", path.display())
                }
            },
            Verdict::Unrealizable(_) if knowledge_sets(&engine).is_some() => outln!(
                "{}: unrealizable with these sensors (the environment's strategy over the system's knowledge checked independently{})",
                path.display(),
                strict_note(options.dead_ends)
            ),
            Verdict::Unrealizable(_) if environment_sets(&engine).is_some() => outln!(
                "{}: unrealizable ({}, checked independently{})",
                path.display(),
                environment_sets(&engine).unwrap_or_default(),
                strict_note(options.dead_ends)
            ),
            Verdict::Unrealizable(_) if has_trap(&engine) => outln!(
                "{}: unrealizable (a trap the goal is not reached from, checked independently{})",
                path.display(),
                strict_note(options.dead_ends)
            ),
            Verdict::Unrealizable(_) => outln!(
                "{}: unrealizable with these sensors (counterexample replayed{})",
                path.display(),
                strict_note(options.dead_ends)
            ),
            Verdict::Inconclusive(reason) => outln!("{}: inconclusive: {reason}", path.display()),
            Verdict::Interrupted => outln!("{}: interrupted", path.display()),
        }
        let plural = |n: usize| if n == 1 { "" } else { "s" };
        // Under `auto` both engines may have taken steps: each summary counts its own.
        let steps_of = |method| engine.iterations.iter().filter(|i| i.method == method).count();
        if engine.method == psg::engine::Method::Symbolic {
            let atoms = engine.iterations.last().map_or(0, |i| i.predicate_count);
            let rounds = engine.fixpoint.as_ref().map_or(0, |fixpoint| fixpoint.rounds());
            let refined = steps_of(psg::engine::Method::Cegar);
            let others = if refined > 0 {
                format!(" (and {refined} iteration{} of abstraction refinement)", plural(refined))
            } else {
                String::new()
            };
            outln!(
                "  symbolic engine (every input observed{}): {rounds} round{} of the fixpoint{others}, {atoms} atoms in the last regions, {:.3} s",
                if engine.reckoning.is_some() { " or reckoned" } else { "" },
                plural(rounds),
                elapsed
            );
        } else {
            let rounds = steps_of(psg::engine::Method::Symbolic);
            let iterations = engine.iterations.len() - rounds;
            let others = if rounds > 0 {
                format!(" (and {rounds} round{} of the symbolic fixpoint)", plural(rounds))
            } else {
                String::new()
            };
            outln!(
                "  {iterations} iteration{}{others}, {} predicates, {} abstract states, {:.3} s",
                plural(iterations),
                predicates.len(),
                states,
                elapsed
            );
        }
        if let Some(reckoning) = &engine.reckoning {
            outln!("  {}", reckoning_line(reckoning));
        }
        for hand_over in &engine.hand_overs {
            outln!("  auto: {}; {} took over at iteration {}", hand_over.why, hand_over.to.name(), hand_over.iteration);
        }
        print_costs(&costs);
        // The symbolic engine uses no predicates; its certificate holds its regions.
        if engine.method == psg::engine::Method::Cegar {
            outln!("  predicates:");
            for (index, (text, predicate)) in predicates.iter().zip(&engine.predicates.list).enumerate() {
                outln!("  {:>4}. {text}   ({})", index + 1, predicate.origin);
            }
        }
        if let Verdict::Unrealizable(witness) = &verdict {
            print_witness(&engine, witness, options.all_traces);
        }
        for warning in &warnings {
            errln!("warning: {warning}");
        }
    }
    let mut failed = false;
    if let Some(file) = &options.strategy {
        match (&verdict, &engine.last_game, &engine.last_solution) {
            (Verdict::Realizable, Some(abstract_game), Some(solution)) => {
                let document = controller_json(&engine.game, &engine.predicates, abstract_game, solution);
                let text = serde_json::to_string_pretty(&document).unwrap_or_default() + "\n";
                failed |= !write(file, &text);
            }
            _ => errln!("note: the model is {}; no controller written to {}", verdict.name(), file.display()),
        }
    }
    if let Some(dir) = &options.dot {
        failed |= !write_dots(&engine, dir);
    }
    if options.certificate.is_some() || options.certificate_smt.is_some() {
        match &engine.certificate {
            Some(certificate) => {
                if let Some(file) = &options.certificate {
                    let written = psg::engine::certificate::written(engine.model(), certificate);
                    failed |= !write(file, &written.to_json());
                }
                if let Some(dir) = &options.certificate_smt {
                    failed |= !super::certify::write_smt(engine.model(), certificate, dir);
                }
            }
            None => errln!("note: the model is {}; there is no certificate to write", verdict.name()),
        }
    }
    if let Some((language, file)) = &options.emit_controller {
        failed |= !super::emit::emit(&engine, *language, file);
    }
    if failed {
        return ExitCode::from(EXIT_FAILURE);
    }
    ExitCode::from(match verdict {
        Verdict::Realizable => EXIT_REALIZABLE,
        Verdict::Unrealizable(_) => EXIT_UNREALIZABLE,
        Verdict::Inconclusive(_) | Verdict::Interrupted => EXIT_INCONCLUSIVE,
    })
}

/// What an unrealizable verdict adds under `system-loses`.
fn strict_note(dead_ends: DeadEnds) -> &'static str {
    match dead_ends {
        DeadEnds::SystemLoses => "; dead ends count against the system",
        DeadEnds::EnvironmentLoses => "",
    }
}

/// The JSON's `dead_ends`: the reading, whether the verdict rests on dead ends
/// (`null` where that was not looked into), the abstract count, and the concrete
/// search's result (`found`: `null` when it was not run or could not tell).
fn dead_ends_json(engine: &Engine, rule: DeadEnds, verdict: &Verdict, report: Option<&Report>) -> serde_json::Value {
    let example = |state: &[Value]| -> serde_json::Value {
        let values: serde_json::Map<String, serde_json::Value> = state
            .iter()
            .enumerate()
            .map(|(var, value)| (engine.game.variables[var].name.clone(), json!(value_text(engine, var, value))))
            .collect();
        serde_json::Value::Object(values)
    };
    match report {
        None => json!({
            "rule": rule.name(),
            "verdict_rests_on_them": false,
            "abstract_states": serde_json::Value::Null,
            "found": serde_json::Value::Null,
            "example": serde_json::Value::Null,
        }),
        Some(report) => {
            let (found, state) = match &report.search {
                Search::Found(state) => (json!(true), example(state)),
                Search::None => (json!(false), serde_json::Value::Null),
                Search::Undecided | Search::NotRun => (serde_json::Value::Null, serde_json::Value::Null),
            };
            let rests = match verdict {
                Verdict::Realizable => json!(report.verdict_rests_on_them()),
                _ => json!(false),
            };
            json!({
                "rule": rule.name(),
                "verdict_rests_on_them": rests,
                "abstract_states": report.abstract_states,
                "found": found,
                "example": state,
            })
        }
    }
}

/// `--dead-ends system-loses` on a game whose environment move psg could not project:
/// inconclusive, a limit of psg's.
fn no_dead_end_spec(path: &Path, reason: &str, json: bool) -> ExitCode {
    let reason = format!(
        "--dead-ends system-loses needs the states where the environment can move, which psg could not compute ({reason})"
    );
    if json {
        let document = json!({
            "file": path.display().to_string(),
            "verdict": "inconclusive",
            "reason": reason,
            "reason_kind": "dead-end-spec",
        });
        outln!("{}", serde_json::to_string_pretty(&document).unwrap_or_default());
    } else {
        outln!("{}: inconclusive: {reason}", path.display());
    }
    ExitCode::from(EXIT_INCONCLUSIVE)
}

fn dead_end_warning(count: usize) -> String {
    let states = if count == 1 { "state" } else { "states" };
    format!(
        "the environment has no move in {count} abstract {states}; the system wins there — often a modelling mistake"
    )
}

/// Writes a file (atomically: a failure leaves the old one); reports a failure on
/// stderr.
fn write(path: &Path, text: &str) -> bool {
    match psg::output::write_atomically(path, text.as_bytes()) {
        Ok(()) => true,
        Err(error) => {
            print_failure(&Failure::unwritable(path, error));
            false
        }
    }
}

fn winner_name(winner: Winner) -> &'static str {
    match winner {
        Winner::System => "system",
        Winner::Environment => "environment",
    }
}

fn refinement_name(kind: &RefinementKind) -> &'static str {
    match kind {
        RefinementKind::Precondition => "precondition",
        RefinementKind::Interpolant => "interpolant",
    }
}

fn costs_json(costs: &Costs) -> serde_json::Value {
    let phase = |cost: &psg::engine::PhaseCost| json!({ "seconds": cost.seconds, "solver_calls": cost.solver_calls });
    json!({
        "abstraction": phase(&costs.abstraction),
        "solving": phase(&costs.solving),
        "analysis": phase(&costs.analysis),
        "refinement": phase(&costs.refinement),
        "verification": phase(&costs.verification),
    })
}

fn iteration_json(engine: &Engine, iteration: &Iteration) -> serde_json::Value {
    let added: Vec<String> = iteration
        .added
        .iter()
        .map(|index| engine.game.show(&engine.predicates.list[*index].formula).to_string())
        .collect();
    json!({
        "index": iteration.index,
        "engine": iteration.method.name(),
        "predicates": iteration.predicate_count,
        "abstract_states": iteration.abstract_states,
        "edges": iteration.abstract_edges,
        "winner": iteration.winner.map(winner_name),
        "tree_size": iteration.tree_size,
        "added": added,
        "refinement": iteration.refinement.as_ref().map(refinement_name),
        "explanation": iteration.explanation,
        "costs": costs_json(&iteration.costs),
        "verdict": iteration.verdict.as_ref().map(Verdict::name),
    })
}

fn print_costs(costs: &Costs) {
    for (name, cost) in [
        ("abstraction", &costs.abstraction),
        ("solving", &costs.solving),
        ("analysis", &costs.analysis),
        ("refinement", &costs.refinement),
        ("verification", &costs.verification),
    ] {
        outln!("  {name:<13} {:>9.3} s {:>8} solver calls", cost.seconds, cost.solver_calls);
    }
}

fn print_iteration(engine: &Engine, iteration: &Iteration) {
    if iteration.method == psg::engine::Method::Symbolic {
        // A round of the fixpoint has no predicates or abstract game (as in the REPL).
        outln!("round {}: regions of {} atoms", iteration.index, iteration.predicate_count);
    } else {
        outln!(
            "iteration {}: {} predicates, {} abstract states, {} edges, winner {}, tree {}",
            iteration.index,
            iteration.predicate_count,
            iteration.abstract_states,
            iteration.abstract_edges,
            iteration.winner.map_or("-", winner_name),
            iteration.tree_size.map_or("-".to_string(), |size| size.to_string()),
        );
    }
    for line in &iteration.explanation {
        outln!("  {line}");
    }
    for index in &iteration.added {
        let predicate = &engine.predicates.list[*index];
        outln!("  + {}   ({})", engine.game.show(&predicate.formula), predicate.origin);
    }
}

fn value_text(engine: &Engine, var: usize, value: &Value) -> String {
    match value {
        Value::Bool(b) => b.to_string(),
        Value::Num(n) => n.to_string(),
        Value::Enum(index) => match engine.game.variables[var].sort {
            psg::ir::Sort::Enum(id) => engine.game.enums[id.0].values[*index].clone(),
            _ => index.to_string(),
        },
    }
}

fn witness_json(engine: &Engine, witness: &psg::refine::Witness) -> serde_json::Value {
    let traces: Vec<serde_json::Value> = witness
        .traces
        .iter()
        .map(|trace| {
            let states: Vec<serde_json::Value> = trace
                .iter()
                .map(|state| {
                    let values: serde_json::Map<String, serde_json::Value> = state
                        .values
                        .iter()
                        .enumerate()
                        .map(|(var, value)| {
                            (engine.game.variables[var].name.clone(), json!(value_text(engine, var, value)))
                        })
                        .collect();
                    json!({ "node": state.node, "turn": player_name(state.turn), "values": values })
                })
                .collect();
            json!(states)
        })
        .collect();
    json!({ "traces": traces })
}

/// Whether the verdict's certificate is a reach game's trap (it has no runs to show).
fn has_trap(engine: &Engine) -> bool {
    engine
        .certificate
        .as_ref()
        .is_some_and(|certificate| matches!(certificate.reach, Some(psg::certify::Reach::Trap { .. })))
}

/// What a Büchi or co-Büchi game's refutation is, when the verdict's certificate is one
/// (it has no runs to show).
fn environment_sets(engine: &Engine) -> Option<&'static str> {
    match engine.certificate.as_ref()?.reach.as_ref()? {
        psg::certify::Reach::Avoidance { .. } => {
            Some("the environment keeps every play out of the goal from some point on, or forces an unsafe state")
        }
        psg::certify::Reach::Departure { .. } => {
            Some("the environment leaves the goal again and again, or forces an unsafe state")
        }
        _ => None,
    }
}

/// How many sets the verdict's knowledge strategy has, when its certificate is one.
fn knowledge_sets(engine: &Engine) -> Option<usize> {
    match &engine.certificate.as_ref()?.evidence {
        psg::certify::Evidence::Unrealizable { knowledge_strategy: Some(strategy), .. } => Some(strategy.sets.len()),
        _ => None,
    }
}

fn print_witness(engine: &Engine, witness: &psg::refine::Witness, all_traces: bool) {
    if has_trap(engine) {
        outln!("  counterexample: a trap region in the certificate (the environment keeps every play out of the goal, or forces an unsafe state)");
        return;
    }
    if environment_sets(engine).is_some() {
        outln!("  counterexample: the environment's sets in the certificate, from an initial state outside the system's winning region");
        return;
    }
    let shown = if all_traces { witness.traces.len() } else { witness.traces.len().min(1) };
    match knowledge_sets(engine) {
        Some(sets) => outln!(
            "  counterexample: the environment's strategy over what the system can know ({sets} knowledge sets, in the certificate); one run it wins:"
        ),
        None => outln!("  counterexample ({} trace(s), one per sequence of system choices):", witness.traces.len()),
    }
    for (index, trace) in witness.traces.iter().take(shown).enumerate() {
        outln!("  trace {}:", index + 1);
        for state in trace {
            let values: Vec<String> = state
                .values
                .iter()
                .enumerate()
                .map(|(var, value)| format!("{} = {}", engine.game.variables[var].name, value_text(engine, var, value)))
                .collect();
            outln!("    node {:>3} ({}): {}", state.node, player_name(state.turn), values.join(", "));
        }
        // A reach game's lasso: the trace goes back to a state it had, round again.
        let loops_to = match engine.certificate.as_ref().and_then(|certificate| certificate.reach.as_ref()) {
            Some(psg::certify::Reach::Lasso { loops }) => loops.get(index).copied().flatten(),
            _ => None,
        };
        match (trace.last(), loops_to.and_then(|position| trace.get(position))) {
            (Some(last), Some(back)) => outln!(
                "    the play is back in the state of node {} (node {}), and goes round again, never in the goal",
                back.node,
                last.node
            ),
            (Some(last), None) => outln!("    {}", loss_reason(engine, last)),
            (None, _) => {}
        }
    }
    let hidden = witness.traces.len() - shown;
    if hidden > 0 {
        outln!(
            "  ... and {hidden} more trace{} (--all-traces prints them; --json has all)",
            if hidden == 1 { "" } else { "s" }
        );
    }
}

/// Why the system loses at the last state of a trace: a spec holds there, or (the
/// only other way a replayed trace ends) the system has no allowed letter.
fn loss_reason(engine: &Engine, last: &psg::refine::WitnessState) -> String {
    let valuation = psg::ir::eval::Valuation::current(&last.values, last.turn);
    let holds = |formula: &&psg::ir::Formula| psg::ir::eval::eval_formula(formula, &valuation);
    match engine.game.specs.iter().find(holds) {
        Some(spec) => {
            // The disjunct that holds says more than the whole `always not` formula.
            let part = match spec {
                psg::ir::Formula::Or(parts) => parts.iter().find(holds).unwrap_or(spec),
                _ => spec,
            };
            format!("the system loses: node {} is unsafe (`{}`)", last.node, engine.game.show(part))
        }
        None => format!("the system loses: no letter is allowed at node {}", last.node),
    }
}

/// Writes `game.dot` and, when there is a counterexample tree, `tree.dot` into `dir`.
fn write_dots(engine: &Engine, dir: &Path) -> bool {
    if let Err(error) = std::fs::create_dir_all(dir) {
        print_failure(&Failure::unwritable(dir, error));
        return false;
    }
    let Some(abstract_game) = &engine.last_game else {
        errln!("note: no abstract game was built; nothing written to {}", dir.display());
        return true;
    };
    let mut ok = write(&dir.join("game.dot"), &game_dot(&engine.game, abstract_game, engine.last_solution.as_ref()));
    if let Some(tree) = &engine.last_tree {
        ok &= write(&dir.join("tree.dot"), &tree_dot(&engine.game, abstract_game, tree));
    }
    ok
}

/// What the system works out without a sensor, in words.
fn reckoning_line(reckoning: &psg::engine::Reckoning) -> String {
    let (them, they) = if reckoning.inputs.len() == 1 { ("it", "it is") } else { ("them", "they are") };
    format!(
        "reckoned: {} (not observed always, but the initial condition and the observations determine {them}: the controller works {them} out, so {they} solved as observed)",
        reckoning.listed()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use psg::abstraction::Origin;

    #[test]
    fn origins_read_as_words() {
        assert_eq!(Origin::Precondition { iteration: 2, node: 3 }.to_string(), "precondition at iteration 2 node 3");
        assert_eq!(Origin::Initial.to_string(), "initial");
    }

    #[test]
    fn the_dead_end_warning_counts_states() {
        assert!(dead_end_warning(1).contains("in 1 abstract state;"));
        assert!(dead_end_warning(3).contains("in 3 abstract states;"));
    }
}
