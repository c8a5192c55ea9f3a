//! Sensor design (the paper's Algorithm 2, SensorReconfigure, and further): from a
//! model whose sensors do not suffice to a verified, minimal set of predicate sensors
//! that does, written back into the model's source text.
//!
//! The procedure, [`design`]:
//! 1. Solve the model as it is. Realizable: the sensors suffice
//!    ([`DesignVerdict::Sufficient`]); for up to [`DesignOptions::max_necessity_inputs`]
//!    observed inputs psg also drops each `observe` in turn (to `never`) and re-solves,
//!    to say which of them the controller does not need.
//! 2. Unrealizable (a genuine, replayed counterexample): solve again with every input
//!    observed everywhere (every sensor condition `true`). Still unrealizable: no
//!    sensor can help ([`DesignVerdict::Impossible`]), and the full-observation
//!    counterexample says why.
//! 3. Otherwise the final predicates of the full-observation run that mention an input
//!    not always observed in the model are the candidate sensors. Each is grouped under
//!    every such input it mentions (and marked relational when it mentions more than
//!    one variable); its constants give the precision a sensor needs. Inputs not
//!    always observed that no candidate mentions need no sensing. Candidates are
//!    numbered (`s1`, `s2`, ...) in the candidate order of [`order`]: fewer variables,
//!    smaller coefficients, rounder thresholds first.
//! 4. Local sensors: when a candidate reads inputs observed only `when φ`, it is
//!    already observable where all their conditions hold, so the proposed sensor
//!    carries the condition `!(φ₁ && ...)`: it is needed only where the inputs are not
//!    already seen. (The system knows whether φ holds, so the two are equivalent in
//!    information; the condition says where the new sensor has to work.) An input
//!    observed `never` contributes no condition.
//! 5. Verify: the candidates are added to the original source as `sensor sN: p` lines
//!    and the model is checked and solved; only a realizable run (whose controller the
//!    engine checks independently) makes a design ([`DesignVerdict::Designed`]). When
//!    there are candidates over one variable and relational ones, the single-variable
//!    ones are tried alone first (bounded by the work of the first two runs,
//!    [`DesignOptions::attempt`]); if they suffice, the design is made of them (it comes first in the design
//!    order) and the relational ones are never solved.
//! 6. Minimise: drop sensors, the least simple first, while the model stays
//!    realizable, until no single sensor can be dropped (each such claim is a solve
//!    of its own). For up to [`DesignOptions::max_minimum_candidates`] candidates, the
//!    subsets smaller than the minimal set are also searched by increasing size, in
//!    the design order, for an exact minimum; a subset of a set with a genuine
//!    counterexample is skipped, since fewer sensors cannot help the system. When the
//!    minimal set is a minimum, the sets of its size before it in the design order
//!    are solved too (when there are at most 64), and the first realizable one is the
//!    design: the simplest minimum.
//! 7. Round: each chosen threshold that is not a whole number is tried rounder
//!    ([`rounding`]: whole units, halves, tenths, the nearest first), each attempt a
//!    solve of the whole design with that threshold, bounded by the work verifying
//!    the chosen set took ([`DesignOptions::attempt`]) and never past the deadline; a rounded
//!    threshold is kept only when that solve is realizable, and undecided attempts
//!    are reported as such. The minimality checks are those of the design before
//!    rounding.
//! 8. Noisy alternatives: for each numeric input the chosen sensors read that the model
//!    never observes, `observe x within δ` (with the chosen sensors over other inputs)
//!    for δ down a short ladder of the chosen sensors' precision (after rounding); the
//!    first δ that verifies is
//!    reported beside the design ([`NoisyAlternative`]).
//!
//! Every solve has the per-run [`Limits`] and the whole design an optional budget. A
//! limit in steps 1–5 makes the verdict [`DesignVerdict::Inconclusive`] with the
//! reason; psg never claims a design it has not verified.

pub mod order;
pub mod report;
pub mod rounding;

use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::check::check_source;
use crate::diagnostic::Diagnostic;
use crate::engine::{Engine, EngineChoice, Limits, Method, Verdict};
use crate::ir::eval::Value;
use crate::ir::{Formula, Game, Player, Rational, Sort, Term, VarId};
use crate::syntax::format::format_source;

/// Limits of a design.
#[derive(Debug, Clone)]
pub struct DesignOptions {
    /// The limits of each solve.
    pub limits: Limits,
    /// The time for the whole design; solves that would start after it are inconclusive.
    pub budget: Option<Duration>,
    /// With a realizable model, test each observed input's necessity only when there are
    /// at most this many observed inputs.
    pub max_necessity_inputs: usize,
    /// Search a minimum-size set exactly only with at most this many candidates.
    pub max_minimum_candidates: usize,
    /// Where each solve says what it is doing (`psg::progress`).
    pub progress: Option<crate::progress::Reporter>,
    /// The least time a bounded attempt gets (the single-variable try, each rounding,
    /// each noisy bound) as its safety net, whatever the runs it is measured against
    /// took: 10 s. The attempt's bound is its work ([`DesignOptions::attempt`]), so that
    /// what it answers does not depend on the machine's speed or load.
    pub least_attempt: Duration,
}

/// The fewest iterations a bounded attempt may take, whatever its reference runs took.
const ATTEMPT_ITERATIONS: usize = 8;

/// A bounded attempt's time net, in multiples of its reference runs' time (at least
/// [`DesignOptions::least_attempt`]): only a run far slower than its references meets it.
const ATTEMPT_TIME_FACTOR: f64 = 10.0;

impl DesignOptions {
    /// The limits of a bounded attempt (the single-variable try, each rounding, each
    /// noisy bound) measured against runs that took `iterations` iterations in
    /// `seconds`: twice their iterations (at least [`ATTEMPT_ITERATIONS`]), a bound on
    /// work, so that the design is the same on every run and machine; and a time net
    /// of [`ATTEMPT_TIME_FACTOR`] times their time (at least `least_attempt`), within
    /// the per-solve limit. These attempts were bounded by time alone (what the
    /// references took, at least 5 s), and under load the band example's noisy ladder
    /// stopped at its first bound, undecided, where it verifies `within 0.5` unloaded.
    fn attempt(&self, iterations: usize, seconds: f64) -> Limits {
        let max_iterations = (2 * iterations).max(ATTEMPT_ITERATIONS).min(self.limits.max_iterations);
        let net = Duration::from_secs_f64(seconds * ATTEMPT_TIME_FACTOR).max(self.least_attempt);
        Limits { max_iterations, timeout: Some(self.limits.timeout.map_or(net, |limit| limit.min(net))), ..self.limits }
    }
}

impl Default for DesignOptions {
    fn default() -> Self {
        DesignOptions {
            limits: Limits::default(),
            budget: None,
            max_necessity_inputs: 6,
            max_minimum_candidates: 12,
            progress: None,
            least_attempt: Duration::from_secs(10),
        }
    }
}

/// The outcome of a design, with stable names for JSON (`sufficient`, `designed`,
/// `impossible`, `inconclusive`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignVerdict {
    /// The model is realizable with its own sensors.
    Sufficient,
    /// Unrealizable as it is; realizable (verified) with the reported sensors.
    Designed,
    /// Unrealizable even when every input is observed: no sensor can help.
    Impossible,
    /// No claim: a limit, z3 `unknown`, or candidates that did not verify.
    Inconclusive,
}

impl DesignVerdict {
    /// The stable name used in JSON.
    pub fn code(self) -> &'static str {
        match self {
            DesignVerdict::Sufficient => "sufficient",
            DesignVerdict::Designed => "designed",
            DesignVerdict::Impossible => "impossible",
            DesignVerdict::Inconclusive => "inconclusive",
        }
    }

    /// The verdict in words.
    pub fn describe(self) -> &'static str {
        match self {
            DesignVerdict::Sufficient => "sensors suffice",
            DesignVerdict::Designed => "design found",
            DesignVerdict::Impossible => "no sensor can help",
            DesignVerdict::Inconclusive => "inconclusive",
        }
    }
}

/// A short record of one engine run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// `realizable`, `unrealizable` or `inconclusive`.
    pub verdict: String,
    pub reason: Option<String>,
    /// The kind of the reason (`Inconclusive::kind`, e.g. `time-limit`).
    pub reason_kind: Option<&'static str>,
    /// The engine that ran: `cegar` or `symbolic` (whose iterations are fixpoint rounds).
    pub engine: &'static str,
    pub iterations: usize,
    pub predicates: usize,
    pub seconds: f64,
    /// The inputs the run reckoned (`certify::reckoning`): not observed always, but
    /// worked out from the observations, so solved as observed.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub reckoned: Vec<String>,
}

/// How an input is observed in the model: `always`, `never` or `when φ`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurrentSensor {
    pub input: String,
    pub observation: String,
}

/// Whether the controller needs an observed input (the model being realizable).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Necessity {
    pub input: String,
    /// `needed` (unrealizable without it), `not needed` (realizable with `observe x
    /// never`) or `unknown` (that solve was inconclusive).
    pub status: String,
    pub reason: Option<String>,
}

/// The precision a sensor needs: the decimal places of the constants it compares with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Precision {
    /// The largest number of decimal places among the constants; `None` when a constant
    /// has no finite decimal expansion (such as 1/3).
    pub decimal_places: Option<usize>,
    pub constants: Vec<String>,
}

impl Precision {
    /// In words: "whole units", "one decimal place", "3 decimal places", ...
    pub fn describe(&self) -> String {
        match self.decimal_places {
            None => "exact rational constants (no finite decimal expansion)".to_string(),
            Some(0) => "whole units".to_string(),
            Some(1) => "one decimal place".to_string(),
            Some(2) => "two decimal places".to_string(),
            Some(n) => format!("{n} decimal places"),
        }
    }
}

/// A candidate sensor: a predicate of the full-observation run over an input that is
/// not always observed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    /// The sensor's name in the written-back model (`s1`, `s2`, ...).
    pub name: String,
    /// The predicate in psg syntax.
    pub predicate: String,
    /// Where the sensor must report (inputs with local sensors); `None`: everywhere.
    pub condition: Option<String>,
    /// The declaration to add: `sensor s1: y >= 2.5 [when ...]`.
    pub line: String,
    /// The inputs it reads that are not always observed.
    pub hidden: Vec<String>,
    /// Every variable it reads.
    pub variables: Vec<String>,
    /// It relates several variables (such as `y <= y_o`).
    pub relational: bool,
    pub precision: Precision,
    /// Where the predicate came from in the full-observation run.
    pub origin: String,
}

/// The candidates that read one hidden input (indices into [`SensorReport::candidates`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Group {
    pub variable: String,
    pub candidates: Vec<usize>,
    /// The precision of the group: the most decimal places any of its constants needs.
    pub precision: Precision,
}

/// The result of trying to drop one sensor from the minimal set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DropCheck {
    pub sensor: String,
    /// `realizable`, `unrealizable` or `inconclusive` without that sensor.
    pub verdict: String,
}

/// What the exact minimum search found.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MinimumStatus {
    /// No smaller subset of the candidates is realizable: the minimal set is a minimum.
    MinimalIsMinimum,
    /// A smaller set than the minimal one (in [`SensorReport::minimum`]).
    Smaller,
    /// No smaller set suffices, and a set as small as the minimal one that comes first
    /// in the design order does (in [`SensorReport::minimum`]).
    Simpler,
    /// Not searched (too many candidates, or no design to minimise).
    NotSearched,
    /// The search met inconclusive solves or ran out of budget; no claim.
    Incomplete,
}

/// The whole report of a design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorReport {
    pub verdict: DesignVerdict,
    /// The chosen sensors as psg declarations (the minimum when known, else the minimal
    /// set); empty unless the verdict is `designed`.
    pub sensors: Vec<String>,
    /// Why the design is inconclusive or impossible, in words.
    pub reason: Option<String>,
    pub current_sensors: Vec<CurrentSensor>,
    /// The predicate sensors the model already has.
    pub current_predicate_sensors: Vec<String>,
    /// The run on the model as it is.
    pub original: RunSummary,
    /// With a realizable model: which observed inputs the controller needs.
    pub necessity: Vec<Necessity>,
    /// Why that check was not made.
    pub necessity_note: Option<String>,
    /// The run with every input observed.
    pub full_observation: Option<RunSummary>,
    /// The counterexample of the full-observation run (no sensor can help), or else of
    /// the original run: one list of states per trace, as text.
    pub counterexample: Vec<Vec<String>>,
    pub candidates: Vec<Candidate>,
    pub groups: Vec<Group>,
    /// Inputs not always observed that no candidate reads.
    pub needs_no_sensing: Vec<String>,
    /// How many candidates the verification added: all of them, or only those over one
    /// variable (the first ones in candidate order) when those alone verify; relational
    /// candidates are then left out, since a design of single-variable sensors comes
    /// first in the design order ([`order`]).
    pub verified_candidates: usize,
    /// The run with the candidates added (`verified_candidates` of them).
    pub verification: Option<RunSummary>,
    /// The run with only the single-variable candidates added, when there were
    /// relational ones too and that run did not verify (so all were tried).
    pub single_variable_verification: Option<RunSummary>,
    /// The minimal set (indices into `candidates`).
    pub minimal: Vec<usize>,
    /// Dropping each sensor of the minimal set: every one must be unrealizable for the
    /// set to be minimal.
    pub minimality_checks: Vec<DropCheck>,
    /// Every drop check answered unrealizable.
    pub minimality_verified: bool,
    pub minimum_status: MinimumStatus,
    pub minimum: Vec<usize>,
    /// Why the minimum search was not done or not finished.
    pub minimum_note: Option<String>,
    /// The chosen sets' precision, one per line of `sensors` (after rounding).
    pub sensor_precision: Vec<Precision>,
    /// For each chosen threshold sensor whose threshold is not a whole number: the
    /// rounder thresholds tried and whether the design with each verified.
    pub rounding: Vec<Rounding>,
    /// How many sensor sets were solved while verifying and minimising.
    pub solves: usize,
    pub seconds: f64,
    /// The original model with the chosen sensors added, formatted (also the formatted
    /// original when the sensors suffice); `None` otherwise.
    pub model: Option<String>,
    /// For each numeric input the chosen sensors read that the model never observes:
    /// the largest error bound δ (of a short ladder) for which a noisy sensor
    /// `observe x within δ`, with the chosen sensors over other inputs, also makes the
    /// model realizable (verified by a solve like every design).
    pub noisy: Vec<NoisyAlternative>,
    /// Atoms of the full-observation run over inputs that no move changes, which have
    /// one truth value in every play (`init` decides them): no sensor of them can tell
    /// the system anything, so they are not candidates. (A winning region over all
    /// states has such atoms: a box in `[4, 8]` gave `box < -6.5`, `box < -4.5`, ...,
    /// 90 candidates whose verification ran out of time.)
    pub constant_candidates: Vec<String>,
}

/// The rounding of one chosen sensor's threshold ([`rounding`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rounding {
    pub sensor: String,
    /// The predicate as verified.
    pub original: String,
    /// The predicate with the roundest threshold that verified; `None`: kept as it was.
    pub rounded: Option<String>,
    /// Each threshold tried, in order, with the verdict of the design with it
    /// (`realizable`, `unrealizable` or `inconclusive`: undecided within the attempt's
    /// time, which is never kept).
    pub tried: Vec<(String, String)>,
}

/// A noisy sensor that would do instead of the chosen predicate sensors over one input.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoisyAlternative {
    pub input: String,
    /// `observe x within δ` with the largest δ that verified; `None` when none did.
    pub line: Option<String>,
    /// Each bound tried, largest first, with the verdict (`realizable`, `unrealizable`
    /// or `inconclusive`).
    pub tried: Vec<(String, String)>,
}

/// Why a design could not start.
#[derive(Debug, Clone)]
pub enum DesignError {
    /// The model has errors.
    Model(Vec<Diagnostic>),
}

impl std::fmt::Display for DesignError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DesignError::Model(diagnostics) => {
                let errors: Vec<&str> =
                    diagnostics.iter().filter(|d| d.is_error()).map(|d| d.message.as_str()).collect();
                write!(f, "the model has errors: {}", errors.join("; "))
            }
        }
    }
}

impl std::error::Error for DesignError {}

/// The outcome of one solve, without the engine.
#[derive(Debug, Clone, PartialEq)]
enum Outcome {
    Realizable,
    Unrealizable,
    Inconclusive(String),
}

impl Outcome {
    fn name(&self) -> &'static str {
        match self {
            Outcome::Realizable => "realizable",
            Outcome::Unrealizable => "unrealizable",
            Outcome::Inconclusive(_) => "inconclusive",
        }
    }
}

struct Designer {
    options: DesignOptions,
    deadline: Option<Instant>,
}

impl Designer {
    /// Says which solve of the design runs next, for the progress line.
    fn stage(&self, stage: impl Into<String>) {
        if let Some(progress) = &self.options.progress {
            progress.stage(stage);
        }
    }

    /// Per-solve limits, cut to what is left of the budget; `None` when it is spent.
    fn limits(&self) -> Option<Limits> {
        let mut limits = self.options.limits;
        if let Some(deadline) = self.deadline {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return None;
            }
            limits.timeout = Some(limits.timeout.map_or(left, |timeout| timeout.min(left)));
        }
        Some(limits)
    }

    /// Solves a game with the CEGAR engine; the engine is returned for its predicates and
    /// counterexample.
    fn solve(&self, game: Game) -> (RunSummary, Option<Engine>) {
        self.solve_with(game, EngineChoice::Cegar)
    }

    /// Solves a game with the engine `choice` picks (the CEGAR engine where the symbolic
    /// one does not apply).
    fn solve_with(&self, game: Game, choice: EngineChoice) -> (RunSummary, Option<Engine>) {
        let Some(limits) = self.limits() else {
            return (
                RunSummary {
                    verdict: "inconclusive".to_string(),
                    reason: Some("the design's time budget was spent".to_string()),
                    reason_kind: Some("time-limit"),
                    engine: "cegar",
                    iterations: 0,
                    predicates: 0,
                    seconds: 0.0,
                    reckoned: Vec::new(),
                },
                None,
            );
        };
        let started = Instant::now();
        let mut engine = Engine::new(game, limits);
        engine.progress = self.options.progress.clone();
        // Not applicable leaves the CEGAR engine in place, which decides every game.
        let _ = engine.choose(choice);
        let verdict = engine.run().clone();
        let summary = RunSummary {
            verdict: verdict.name().to_string(),
            reason: match &verdict {
                Verdict::Inconclusive(reason) => Some(reason.to_string()),
                _ => None,
            },
            reason_kind: match &verdict {
                Verdict::Inconclusive(reason) => Some(reason.kind()),
                _ => None,
            },
            engine: match engine.method {
                Method::Cegar => "cegar",
                Method::Symbolic => "symbolic",
            },
            // A symbolic run counts its fixpoint rounds (not `auto`'s probe before them).
            iterations: match (&engine.method, &engine.fixpoint) {
                (Method::Symbolic, Some(fixpoint)) => fixpoint.rounds(),
                _ => engine.iterations.len(),
            },
            predicates: engine.predicates.len(),
            seconds: started.elapsed().as_secs_f64(),
            reckoned: engine.reckoning.as_ref().map_or_else(Vec::new, |reckoning| reckoning.names()),
        };
        (summary, Some(engine))
    }
}

/// Where the candidate sensors come from: the atoms of the winning region when the
/// symbolic engine answered (in order of occurrence, one per predicate key), else the
/// CEGAR run's final predicates.
fn candidate_predicates(engine: &Engine) -> crate::abstraction::Predicates {
    match (&engine.method, &engine.fixpoint) {
        (Method::Symbolic, Some(fixpoint)) => {
            let mut predicates = crate::abstraction::Predicates::over(&engine.game);
            let origin = crate::abstraction::Origin::WinningRegion { rounds: fixpoint.rounds() };
            let regions = fixpoint.last();
            // In the order of their keys (variables, coefficients, bound), not the order
            // the regions happen to mention them: the regions are simplified by z3,
            // whose output order follows its term table, and the minimal set found
            // depends on the candidates' order.
            let mut atoms: Vec<(crate::abstraction::PredicateKey, crate::ir::Formula)> = regions
                .system
                .iter()
                .chain(&regions.environment)
                .flat_map(crate::abstraction::predicates::atoms_of)
                .filter_map(|atom| predicates.key_of(&atom).map(|(key, _)| (key, atom)))
                .collect();
            atoms.sort_by(|a, b| a.0.cmp(&b.0));
            for (_, atom) in atoms {
                predicates.add_atom(&atom, origin.clone());
            }
            predicates
        }
        _ => engine.predicates.clone(),
    }
}

fn outcome_of(summary: &RunSummary) -> Outcome {
    match summary.verdict.as_str() {
        "realizable" => Outcome::Realizable,
        "unrealizable" => Outcome::Unrealizable,
        _ => Outcome::Inconclusive(summary.reason.clone().unwrap_or_else(|| "no verdict".to_string())),
    }
}

fn value_text(game: &Game, var: usize, value: &Value) -> String {
    match value {
        Value::Bool(b) => b.to_string(),
        Value::Num(n) => n.to_string(),
        Value::Enum(index) => match game.variables.get(var).map(|v| v.sort) {
            Some(Sort::Enum(id)) => {
                game.enums.get(id.0).and_then(|e| e.values.get(*index)).cloned().unwrap_or_else(|| index.to_string())
            }
            _ => index.to_string(),
        },
    }
}

fn counterexample_text(engine: &Engine) -> Vec<Vec<String>> {
    let Some(Verdict::Unrealizable(witness)) = &engine.verdict else { return Vec::new() };
    witness
        .traces
        .iter()
        .map(|trace| {
            trace
                .iter()
                .map(|state| {
                    let values: Vec<String> = state
                        .values
                        .iter()
                        .enumerate()
                        .map(|(var, value)| {
                            let name = engine.game.variables.get(var).map_or("?", |v| v.name.as_str());
                            format!("{name} = {}", value_text(&engine.game, var, value))
                        })
                        .collect();
                    let player = match state.turn {
                        Player::System => "system",
                        Player::Environment => "environment",
                    };
                    format!("node {} ({player}): {}", state.node, values.join(", "))
                })
                .collect()
        })
        .collect()
}

fn term_constants(term: &Term, out: &mut Vec<Rational>) {
    match term {
        Term::Const(value) => out.push(value.clone()),
        Term::Var(..) => {}
        Term::Add(parts) => parts.iter().for_each(|part| term_constants(part, out)),
        Term::Scale(_, inner) => term_constants(inner, out),
        Term::Ite(c, a, b) => {
            formula_constants(c, out);
            term_constants(a, out);
            term_constants(b, out);
        }
    }
}

fn formula_constants(formula: &Formula, out: &mut Vec<Rational>) {
    match formula {
        Formula::Const(_) | Formula::BoolVar(..) | Formula::Turn(_) | Formula::EnumEq(..) => {}
        Formula::Not(inner) => formula_constants(inner, out),
        Formula::And(parts) | Formula::Or(parts) => parts.iter().for_each(|part| formula_constants(part, out)),
        Formula::Implies(a, b) | Formula::Iff(a, b) => {
            formula_constants(a, out);
            formula_constants(b, out);
        }
        Formula::Compare(_, a, b) => {
            term_constants(a, out);
            term_constants(b, out);
        }
        Formula::Ite(c, a, b) => {
            formula_constants(c, out);
            formula_constants(a, out);
            formula_constants(b, out);
        }
    }
}

fn precision_of(constants: &[Rational]) -> Precision {
    let mut places = Some(0);
    for constant in constants {
        places = match (places, constant.decimal_places()) {
            (Some(a), Some(b)) => Some(a.max(b)),
            _ => None,
        };
    }
    let mut texts: Vec<String> = constants.iter().map(Rational::to_string).collect();
    texts.dedup();
    Precision { decimal_places: places, constants: texts }
}

fn merge_precision(precisions: &[&Precision]) -> Precision {
    let mut places = Some(0);
    let mut constants = Vec::new();
    for precision in precisions {
        places = match (places, precision.decimal_places) {
            (Some(a), Some(b)) => Some(a.max(b)),
            _ => None,
        };
        for constant in &precision.constants {
            if !constants.contains(constant) {
                constants.push(constant.clone());
            }
        }
    }
    Precision { decimal_places: places, constants }
}

/// The identifier-like words of a source text, to keep new sensor names unique.
fn words(source: &str) -> BTreeSet<String> {
    source
        .split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .filter(|word| !word.is_empty())
        .map(str::to_string)
        .collect()
}

/// The original source with the given sensor declarations appended.
pub fn with_sensors(source: &str, lines: &[&str]) -> String {
    let mut text = source.to_string();
    if !text.ends_with('\n') {
        text.push('\n');
    }
    if !lines.is_empty() {
        text.push_str("\n// Sensors proposed by `psg sensors`.\n");
        for line in lines {
            text.push_str(line);
            text.push('\n');
        }
    }
    text
}

fn is_true(formula: &Formula) -> bool {
    matches!(formula, Formula::Const(true))
}

fn is_false(formula: &Formula) -> bool {
    matches!(formula, Formula::Const(false))
}

/// The observation of an input, in psg syntax.
fn observation_text(game: &Game, condition: &Formula) -> String {
    if is_true(condition) {
        "always".to_string()
    } else if is_false(condition) {
        "never".to_string()
    } else {
        format!("when {}", game.show(condition))
    }
}

/// The declaration of a predicate sensor.
fn sensor_line(name: &str, predicate: &str, condition: Option<&str>) -> String {
    match condition {
        Some(condition) => format!("sensor {name}: {predicate} when {condition}"),
        None => format!("sensor {name}: {predicate}"),
    }
}

/// Runs the sensor design on a model's source text.
pub fn design(source: &str, options: &DesignOptions) -> Result<SensorReport, DesignError> {
    let started = Instant::now();
    let (_, checked) = check_source(source);
    let Some(game) = checked.game else { return Err(DesignError::Model(checked.diagnostics)) };
    let designer = Designer { options: options.clone(), deadline: options.budget.map(|budget| started + budget) };

    let sensor_of = |game: &Game, var: VarId| -> Formula {
        game.sensors.iter().find(|s| s.var == var).map_or(Formula::Const(false), |s| s.condition.clone())
    };
    let current_sensors: Vec<CurrentSensor> = game
        .inputs()
        .map(|var| CurrentSensor {
            input: game.var(var).name.clone(),
            observation: observation_text(&game, &sensor_of(&game, var)),
        })
        .collect();
    let current_predicate_sensors: Vec<String> = game
        .predicate_sensors
        .iter()
        .map(|sensor| {
            let mut line = format!("sensor {}: {}", sensor.name, game.show(&sensor.predicate));
            if !is_true(&sensor.condition) {
                line.push_str(&format!(" when {}", game.show(&sensor.condition)));
            }
            line
        })
        .collect();

    designer.stage("the model as it is");
    let (original, engine) = designer.solve(game.clone());
    let mut report = SensorReport {
        verdict: DesignVerdict::Inconclusive,
        sensors: Vec::new(),
        reason: None,
        current_sensors,
        current_predicate_sensors,
        original: original.clone(),
        necessity: Vec::new(),
        necessity_note: None,
        full_observation: None,
        counterexample: engine.as_ref().map(counterexample_text).unwrap_or_default(),
        candidates: Vec::new(),
        groups: Vec::new(),
        needs_no_sensing: Vec::new(),
        verified_candidates: 0,
        verification: None,
        single_variable_verification: None,
        minimal: Vec::new(),
        minimality_checks: Vec::new(),
        minimality_verified: false,
        minimum_status: MinimumStatus::NotSearched,
        minimum: Vec::new(),
        minimum_note: None,
        sensor_precision: Vec::new(),
        rounding: Vec::new(),
        solves: 0,
        seconds: 0.0,
        model: None,
        noisy: Vec::new(),
        constant_candidates: Vec::new(),
    };
    let finish = |mut report: SensorReport| {
        report.seconds = started.elapsed().as_secs_f64();
        Ok(report)
    };

    match outcome_of(&original) {
        Outcome::Inconclusive(reason) => {
            report.reason = Some(format!("solving the model as it is was inconclusive: {reason}"));
            return finish(report);
        }
        Outcome::Realizable => {
            report.verdict = DesignVerdict::Sufficient;
            report.model = format_source(source).ok();
            let observed: Vec<VarId> = game.inputs().filter(|var| !is_false(&sensor_of(&game, *var))).collect();
            if observed.len() > options.max_necessity_inputs {
                report.necessity_note = Some(format!(
                    "not checked: {} observed inputs, the check runs with at most {} (--necessity-inputs N)",
                    observed.len(),
                    options.max_necessity_inputs
                ));
            } else {
                for var in observed {
                    let mut blind = game.clone();
                    for sensor in blind.sensors.iter_mut().filter(|s| s.var == var) {
                        sensor.condition = Formula::Const(false);
                    }
                    designer.stage(format!("without observing {}", game.var(var).name));
                    let (run, _) = designer.solve(blind);
                    let (status, reason) = match outcome_of(&run) {
                        Outcome::Realizable => ("not needed", None),
                        Outcome::Unrealizable => ("needed", None),
                        Outcome::Inconclusive(reason) => ("unknown", Some(reason)),
                    };
                    report.necessity.push(Necessity {
                        input: game.var(var).name.clone(),
                        status: status.to_string(),
                        reason,
                    });
                }
            }
            return finish(report);
        }
        Outcome::Unrealizable => {}
    }

    // Full observation.
    let full = game.with_every_input_observed();
    // Every input observed, the symbolic engine applies unless a predicate sensor or the
    // game rules it out; its winning region's atoms are exact where CEGAR's predicates
    // are whatever refinement happened to need.
    designer.stage("with every input observed");
    let (full_run, full_engine) = designer.solve_with(full, EngineChoice::Auto);
    report.full_observation = Some(full_run.clone());
    match outcome_of(&full_run) {
        Outcome::Inconclusive(reason) => {
            report.reason = Some(format!("solving with every input observed was inconclusive: {reason}"));
            return finish(report);
        }
        Outcome::Unrealizable => {
            report.verdict = DesignVerdict::Impossible;
            report.counterexample = full_engine.as_ref().map(counterexample_text).unwrap_or_default();
            report.reason = Some(
                "the model is unrealizable even when every input is observed (counterexample replayed)".to_string(),
            );
            return finish(report);
        }
        Outcome::Realizable => {}
    }
    let Some(full_engine) = full_engine else {
        report.reason = Some("internal error: no engine for the full-observation run".to_string());
        return finish(report);
    };

    // Candidates.
    let not_always: Vec<VarId> = game.inputs().filter(|var| !is_true(&sensor_of(&game, *var))).collect();
    let existing: BTreeSet<String> = game
        .predicate_sensors
        .iter()
        .filter(|s| is_true(&s.condition))
        .map(|s| game.show(&s.predicate).to_string())
        .collect();
    let taken = words(source);
    let mut next_name = 1usize;
    let mut fresh_name = || loop {
        let name = format!("s{next_name}");
        next_name += 1;
        if !taken.contains(&name) {
            return name;
        }
    };
    let mut seen = BTreeSet::new();
    let fixed = fixed_inputs(&game);
    // Collected first and then numbered in the candidate order (`order`), so that
    // names, minimisation and the minimum search follow it, not the order in which
    // the full-observation run produced the predicates.
    let mut found: Vec<(order::Simplicity, Candidate, Formula)> = Vec::new();
    for predicate in &candidate_predicates(&full_engine).list {
        let hidden: Vec<VarId> = predicate.vars.iter().copied().filter(|var| not_always.contains(var)).collect();
        if hidden.is_empty() {
            continue;
        }
        let text = game.show(&predicate.formula).to_string();
        if existing.contains(&text) || !seen.insert(text.clone()) {
            continue;
        }
        if predicate.vars.iter().all(|var| fixed.contains(var)) && keeps_one_value(&game, &predicate.formula) {
            report.constant_candidates.push(text);
            continue;
        }
        // Already observable where every hidden input it reads is observed.
        let seen_where = Formula::and(hidden.iter().map(|var| sensor_of(&game, *var)));
        let condition = match seen_where.negate() {
            Formula::Const(true) => None,
            other => Some(game.show(&other).to_string()),
        };
        let mut constants = Vec::new();
        formula_constants(&predicate.formula, &mut constants);
        let variables: Vec<String> = predicate.vars.iter().map(|var| game.var(*var).name.clone()).collect();
        let key = order::simplicity(&predicate.formula, variables.len(), &text);
        let candidate = Candidate {
            name: String::new(),
            predicate: text,
            condition,
            line: String::new(),
            hidden: hidden.iter().map(|var| game.var(*var).name.clone()).collect(),
            relational: variables.len() > 1,
            variables,
            precision: precision_of(&constants),
            origin: predicate.origin.to_string(),
        };
        found.push((key, candidate, predicate.formula.clone()));
    }
    found.sort_by(|a, b| a.0.cmp(&b.0));
    let mut formulas: Vec<Formula> = Vec::new();
    for (_, mut candidate, formula) in found {
        candidate.name = fresh_name();
        candidate.line = sensor_line(&candidate.name, &candidate.predicate, candidate.condition.as_deref());
        report.candidates.push(candidate);
        formulas.push(formula);
    }
    for var in &not_always {
        let name = &game.var(*var).name;
        let members: Vec<usize> =
            (0..report.candidates.len()).filter(|index| report.candidates[*index].hidden.contains(name)).collect();
        if members.is_empty() {
            report.needs_no_sensing.push(name.clone());
        } else {
            let precisions: Vec<&Precision> =
                members.iter().map(|index| &report.candidates[*index].precision).collect();
            let precision = merge_precision(&precisions);
            report.groups.push(Group { variable: name.clone(), candidates: members, precision });
        }
    }
    if report.candidates.is_empty() {
        report.reason =
            Some("the full-observation run found no predicate over an input that is not always observed".to_string());
        return finish(report);
    }

    // Verification. Candidates over one variable come first in the candidate order;
    // when there are relational ones too, the single-variable ones are tried alone
    // first: if they verify, a design of them comes first in the design order, and the
    // relational ones (often dozens, which made verification run out of time) are
    // never solved.
    let mut sets = SetSolver { designer: &designer, source, candidates: &report.candidates, cache: BTreeMap::new() };
    let n_all = report.candidates.len();
    let single = report.candidates.iter().take_while(|candidate| candidate.variables.len() == 1).count();
    let mut pool = n_all;
    if single > 0 && single < n_all {
        // A try, not the verification: it is bounded by the work of solving the model as
        // it is and with every input observed (`DesignOptions::attempt`), so that an undecided try
        // leaves the budget to verifying all the candidates (on cinderella-2.5-blind
        // the single-variable ones alone ran 90 s of a 120 s budget undecided, where
        // all 15 verify in 10 s).
        let try_designer = Designer {
            options: DesignOptions {
                limits: options.attempt(original.iterations + full_run.iterations, original.seconds + full_run.seconds),
                ..options.clone()
            },
            deadline: designer.deadline,
        };
        let prefix: Vec<usize> = (0..single).collect();
        let mut single_sets =
            SetSolver { designer: &try_designer, source, candidates: &report.candidates, cache: BTreeMap::new() };
        let (run, outcome) = single_sets.solve(&prefix);
        // Decided answers are facts about the set whatever the limit.
        if !matches!(outcome, Outcome::Inconclusive(_)) {
            sets.cache.insert(prefix.clone(), (run.clone(), outcome.clone()));
        }
        if outcome == Outcome::Realizable {
            pool = single;
            report.verification = Some(run);
        } else {
            report.single_variable_verification = Some(run);
        }
    }
    report.verified_candidates = pool;
    let all: Vec<usize> = (0..pool).collect();
    if report.verification.is_none() {
        let (verification, outcome) = sets.solve(&all);
        report.verification = Some(verification);
        match outcome {
            Outcome::Realizable => {}
            Outcome::Unrealizable => {
                report.solves = sets.cache.len();
                report.reason = Some(
                    "the model with every candidate sensor added is still unrealizable; no design is claimed"
                        .to_string(),
                );
                return finish(report);
            }
            Outcome::Inconclusive(reason) => {
                report.solves = sets.cache.len();
                report.reason = Some(format!("verifying the candidate sensors was inconclusive: {reason}"));
                return finish(report);
            }
        }
    }

    // Without any candidate the model is the original, whose counterexample is genuine.
    sets.cache.insert(Vec::new(), (original.clone(), Outcome::Unrealizable));
    // Minimisation drops the least simple candidates first (the last in candidate
    // order), so that the simple ones are what remains.
    let mut current = sets.minimise(all.iter().rev().copied().collect());
    current.sort_unstable();
    // The last pass tried every drop from `current` (cached, or ruled out by a larger
    // set's genuine counterexample): these are the checks.
    report.minimality_checks = current
        .iter()
        .map(|index| {
            let trial: Vec<usize> = current.iter().copied().filter(|i| i != index).collect();
            let verdict = if sets.known_unrealizable(&trial) { Outcome::Unrealizable } else { sets.solve(&trial).1 };
            DropCheck { sensor: report.candidates[*index].name.clone(), verdict: verdict.name().to_string() }
        })
        .collect();
    report.minimality_verified = report.minimality_checks.iter().all(|check| check.verdict == "unrealizable");
    report.minimal = current.clone();

    // The exact minimum: every smaller subset, smallest first and in the design order
    // within a size, so the first realizable one is the simplest minimum. With many
    // candidates only when that is few solves (a minimal set of one sensor is a
    // minimum at once: the model without sensors is unrealizable).
    let n = pool;
    let smaller_subsets: usize = (1..current.len()).map(|size| binomial(n, size)).sum();
    if n > options.max_minimum_candidates && smaller_subsets > MAX_MINIMUM_SUBSETS {
        report.minimum_note = Some(format!(
            "{n} candidates and {smaller_subsets} smaller subsets; the exact search runs with at most {} candidates or \
             {MAX_MINIMUM_SUBSETS} subsets",
            options.max_minimum_candidates
        ));
    } else {
        let mut incomplete = None;
        let mut found = None;
        'sizes: for size in 1..current.len() {
            for subset in combinations(n, size) {
                if sets.known_unrealizable(&subset) {
                    continue;
                }
                match sets.solve(&subset).1 {
                    Outcome::Realizable => {
                        found = Some(subset);
                        break 'sizes;
                    }
                    Outcome::Unrealizable => {}
                    Outcome::Inconclusive(reason) => {
                        incomplete.get_or_insert(reason);
                    }
                }
            }
            if incomplete.is_some() {
                break;
            }
        }
        match (found, incomplete) {
            (Some(subset), _) => {
                report.minimum_status = MinimumStatus::Smaller;
                report.minimum = subset;
            }
            (None, Some(reason)) => {
                report.minimum_status = MinimumStatus::Incomplete;
                report.minimum_note = Some(format!("a solve of the search was inconclusive: {reason}"));
            }
            (None, None) => {
                report.minimum_status = MinimumStatus::MinimalIsMinimum;
                report.minimum = current.clone();
            }
        }
    }
    // The minimal set is a minimum: a set of its size before it in the design order
    // would be simpler. Searched when they are few.
    if report.minimum_status == MinimumStatus::MinimalIsMinimum {
        let before: Vec<Vec<usize>> =
            combinations(n, current.len()).into_iter().take_while(|subset| *subset != current).collect();
        if before.len() <= MAX_MINIMUM_SUBSETS {
            for subset in before {
                if sets.known_unrealizable(&subset) {
                    continue;
                }
                match sets.solve(&subset).1 {
                    Outcome::Realizable => {
                        report.minimum_status = MinimumStatus::Simpler;
                        report.minimum = subset;
                        break;
                    }
                    Outcome::Unrealizable => {}
                    Outcome::Inconclusive(reason) => {
                        report.minimum_note.get_or_insert(format!(
                            "the search for a simpler set of the minimal set's size met an inconclusive solve: {reason}"
                        ));
                    }
                }
            }
        } else {
            report.minimum_note = Some(format!(
                "{} sets of {} sensor(s) come before the minimal set in the design order; the search for a simpler one \
                 runs with at most {MAX_MINIMUM_SUBSETS}",
                before.len(),
                current.len()
            ));
        }
    }
    report.solves = sets.cache.len();

    // The first in the design order of the minimal set and a minimum found.
    let chosen: Vec<usize> = if matches!(report.minimum_status, MinimumStatus::Smaller | MinimumStatus::Simpler)
        && order::compare_designs(&report.minimum, &report.minimal, single).is_lt()
    {
        report.minimum.clone()
    } else {
        report.minimal.clone()
    };
    let (chosen_iterations, chosen_seconds) =
        sets.cache.get(&chosen).map_or((0, 0.0), |(run, _)| (run.iterations, run.seconds));
    let mut lines: Vec<String> = chosen.iter().map(|index| report.candidates[*index].line.clone()).collect();
    let mut precision: Vec<Precision> =
        chosen.iter().map(|index| report.candidates[*index].precision.clone()).collect();

    // Rounding: each attempt is bounded by the work verifying the chosen set took
    // (`DesignOptions::attempt`), within the per-solve limit and the design's deadline.
    let rounding_designer = Designer {
        options: DesignOptions { limits: options.attempt(chosen_iterations, chosen_seconds), ..options.clone() },
        deadline: designer.deadline,
    };
    for (place, index) in chosen.iter().enumerate() {
        let candidate = &report.candidates[*index];
        let Some((comparison, lhs, threshold)) = order::threshold_parts(&formulas[*index]) else { continue };
        if threshold.is_integer() {
            continue;
        }
        let rounded_formula = |value: &Rational| Formula::Compare(comparison, lhs.clone(), Term::Const(value.clone()));
        let rounded_line = |value: &Rational| {
            let text = game.show(&rounded_formula(value)).to_string();
            (sensor_line(&candidate.name, &text, candidate.condition.as_deref()), text)
        };
        let (kept, tried) = rounding::round(
            threshold,
            |value| {
                let mut trial = lines.clone();
                trial[place] = rounded_line(value).0;
                let refs: Vec<&str> = trial.iter().map(String::as_str).collect();
                let (_, checked) = check_source(&with_sensors(source, &refs));
                let Some(game) = checked.game else { return rounding::Attempt::Undecided };
                rounding_designer.stage(format!("rounding {}", candidate.name));
                match outcome_of(&rounding_designer.solve(game).0) {
                    Outcome::Realizable => rounding::Attempt::Verified,
                    Outcome::Unrealizable => rounding::Attempt::Refuted,
                    Outcome::Inconclusive(_) => rounding::Attempt::Undecided,
                }
            },
            || designer.deadline.is_some_and(|deadline| Instant::now() >= deadline),
        );
        let rounded = kept.map(|value| {
            let (line, text) = rounded_line(&value);
            lines[place] = line;
            let mut constants = Vec::new();
            formula_constants(&rounded_formula(&value), &mut constants);
            precision[place] = precision_of(&constants);
            text
        });
        report.rounding.push(Rounding {
            sensor: candidate.name.clone(),
            original: candidate.predicate.clone(),
            rounded,
            tried: tried.iter().map(|(value, answer)| (value.to_string(), answer.name().to_string())).collect(),
        });
    }

    report.sensors = lines;
    report.sensor_precision = precision;
    let refs: Vec<&str> = report.sensors.iter().map(String::as_str).collect();
    let text = with_sensors(source, &refs);
    report.model = Some(format_source(&text).unwrap_or(text));
    report.verdict = DesignVerdict::Designed;
    // Each noisy solve is bounded by the work verifying all the candidates took
    // (`DesignOptions::attempt`): an alternative is a suggestion beside a verified design, and must not make
    // the design many times slower (the paper's first case study with a deadline).
    let (verified_iterations, verified_in) =
        report.verification.as_ref().map_or((0, 0.0), |run| (run.iterations, run.seconds));
    let noisy_designer = Designer {
        options: DesignOptions { limits: options.attempt(verified_iterations, verified_in), ..options.clone() },
        deadline: designer.deadline,
    };
    let chosen_sensors: Vec<(String, Vec<String>, Precision)> = chosen
        .iter()
        .zip(&report.sensors)
        .zip(&report.sensor_precision)
        .map(|((index, line), precision)| (line.clone(), report.candidates[*index].hidden.clone(), precision.clone()))
        .collect();
    report.noisy = noisy_alternatives(&noisy_designer, source, &game, &report, &chosen_sensors);
    finish(report)
}

/// The inputs no move changes: every environment branch keeps them (the frame rule's
/// `x' == x` among its conjuncts) and no system update sets them.
fn fixed_inputs(game: &Game) -> BTreeSet<VarId> {
    fn conjuncts<'f>(formula: &'f Formula, out: &mut Vec<&'f Formula>) {
        match formula {
            Formula::And(parts) => parts.iter().for_each(|part| conjuncts(part, out)),
            other => out.push(other),
        }
    }
    let keeps = |update: &Formula, var: VarId| {
        let mut parts = Vec::new();
        conjuncts(update, &mut parts);
        parts.iter().any(|part| match part {
            Formula::Compare(
                crate::ir::Comparison::Eq,
                Term::Var(a, crate::ir::Time::Next),
                Term::Var(b, crate::ir::Time::Current),
            ) => *a == var && *b == var,
            _ => false,
        })
    };
    game.inputs()
        .filter(|var| matches!(game.var(*var).sort, Sort::Real | Sort::Int))
        .filter(|var| game.environment.iter().all(|branch| keeps(&branch.update, *var)))
        .filter(|var| game.system_updates.iter().flatten().all(|update| update.var != *var))
        .collect()
}

/// Whether `atom` (over inputs no move changes) has one truth value in every initial
/// state, and so in every state of every play. `false` when z3 cannot tell.
fn keeps_one_value(game: &Game, atom: &Formula) -> bool {
    crate::smt::in_fresh_context(|| {
        let mut encoder = crate::smt::Encoder::new(game);
        let solver = crate::smt::SmtSolver::new(crate::smt::Phase::Verification, Some(Duration::from_secs(2)));
        solver.assert(&encoder.domain(0));
        solver.assert(&encoder.formula(&game.invariant(crate::ir::Time::Current), 0, 0));
        solver.assert(&encoder.formula(&game.init, 0, 0));
        let atom = encoder.formula(atom, 0, 0);
        [atom.clone(), atom.not()].iter().any(|side| {
            solver.push();
            solver.assert(side);
            let never = solver.check() == crate::smt::Answer::Unsat;
            solver.pop();
            never
        })
    })
}

/// The error bounds tried for a noisy sensor, as multiples of the chosen sensors' precision
/// (whole units: 2, 1, 0.5, 0.25, 0.1; one decimal place: a tenth of those; ...).
const NOISE_LADDER: [(i64, i64); 5] = [(2, 1), (1, 1), (1, 2), (1, 4), (1, 10)];

/// For each input that the chosen sensors read, that is numeric and that the model
/// never observes through a line of its own (`observe x never`, or no line): the
/// largest bound of [`NOISE_LADDER`] for which `observe x within δ`, with the chosen
/// sensors that do not read `x`, verifies. Stops at the first bound that verifies
/// (a smaller error can only help the system) and at the design's deadline.
fn noisy_alternatives(
    designer: &Designer,
    source: &str,
    game: &Game,
    report: &SensorReport,
    chosen: &[(String, Vec<String>, Precision)],
) -> Vec<NoisyAlternative> {
    let mut out = Vec::new();
    for group in &report.groups {
        let Some(var) = game.var_named(&group.variable) else { continue };
        if !matches!(game.var(var).sort, Sort::Real | Sort::Int) {
            continue;
        }
        let reading: Vec<&Precision> = chosen
            .iter()
            .filter(|(_, hidden, _)| hidden.contains(&group.variable))
            .map(|(_, _, precision)| precision)
            .collect();
        if reading.is_empty() {
            continue;
        }
        let never = game.sensors.iter().any(|sensor| sensor.var == var && is_false(&sensor.condition));
        let Some(without_line) = never.then(|| without_observe_line(source, &group.variable)).flatten() else {
            continue;
        };
        let others: Vec<&str> = chosen
            .iter()
            .filter(|(_, hidden, _)| !hidden.contains(&group.variable))
            .map(|(line, _, _)| line.as_str())
            .collect();
        // One unit of the precision of the chosen sensors that read the input (after
        // rounding, which may have made them coarser than the group's): 1, 0.1, ...
        let places = merge_precision(&reading).decimal_places.unwrap_or(0).min(12);
        let scale = Rational::from_parts(1.into(), num_bigint::BigInt::from(10).pow(places as u32))
            .unwrap_or_else(Rational::one);
        let mut alternative = NoisyAlternative { input: group.variable.clone(), line: None, tried: Vec::new() };
        for (numerator, denominator) in NOISE_LADDER {
            if designer.deadline.is_some_and(|deadline| Instant::now() >= deadline) {
                break;
            }
            let bound =
                Rational::from_parts(numerator.into(), denominator.into()).unwrap_or_else(Rational::one).mul(&scale);
            let line = format!("observe {} within {bound}", group.variable);
            let mut lines = others.clone();
            lines.push(&line);
            let (_, checked) = check_source(&with_sensors(&without_line, &lines));
            let verdict = match checked.game {
                Some(game) => outcome_of(&designer.solve(game).0),
                None => Outcome::Inconclusive("the model with the noisy sensor has errors".to_string()),
            };
            alternative.tried.push((bound.to_string(), verdict.name().to_string()));
            match verdict {
                Outcome::Realizable => {
                    alternative.line = Some(line);
                    break;
                }
                // A smaller bound would take longer still.
                Outcome::Inconclusive(_) => break,
                Outcome::Unrealizable => {}
            }
        }
        out.push(alternative);
    }
    out
}

/// The source without the line `observe NAME never` (with or without a trailing
/// comment), or the source itself when `NAME` has no `observe` line; `None` when its
/// line is another one (a list, `when`), which a noisy sensor does not replace here.
fn without_observe_line(source: &str, name: &str) -> Option<String> {
    let mut found = false;
    let mut kept = Vec::new();
    for line in source.lines() {
        let code = line.split("//").next().unwrap_or("");
        let words: Vec<&str> = code.split_whitespace().collect();
        if words.first() == Some(&"observe") && words.get(1).map(|w| w.trim_end_matches(',')) == Some(name) {
            if words.len() == 3 && words[2] == "never" && !found {
                found = true;
                continue;
            }
            return None;
        }
        kept.push(line);
    }
    Some(kept.join("\n") + "\n")
}

/// Solves the original model with subsets of the candidates added, with a cache.
struct SetSolver<'a> {
    designer: &'a Designer,
    source: &'a str,
    candidates: &'a [Candidate],
    cache: BTreeMap<Vec<usize>, (RunSummary, Outcome)>,
}

impl SetSolver<'_> {
    fn solve(&mut self, set: &[usize]) -> (RunSummary, Outcome) {
        if let Some(done) = self.cache.get(set) {
            return done.clone();
        }
        let lines: Vec<&str> =
            set.iter().filter_map(|index| self.candidates.get(*index)).map(|c| c.line.as_str()).collect();
        let text = with_sensors(self.source, &lines);
        let (_, checked) = check_source(&text);
        let done = match checked.game {
            Some(game) => {
                let plural = if set.len() == 1 { "" } else { "s" };
                self.designer.stage(format!("with {} candidate sensor{plural}", set.len()));
                let (summary, _) = self.designer.solve(game);
                let outcome = outcome_of(&summary);
                (summary, outcome)
            }
            None => {
                let errors: Vec<String> =
                    checked.diagnostics.iter().filter(|d| d.is_error()).map(|d| d.message.clone()).collect();
                let reason = format!("the model with the sensors added has errors: {}", errors.join("; "));
                let summary = RunSummary {
                    verdict: "inconclusive".to_string(),
                    reason: Some(reason.clone()),
                    reason_kind: Some("model-errors"),
                    engine: "cegar",
                    iterations: 0,
                    predicates: 0,
                    seconds: 0.0,
                    reckoned: Vec::new(),
                };
                (summary, Outcome::Inconclusive(reason))
            }
        };
        // A spent budget is not a fact about the set: do not remember it.
        if done.0.reason_kind != Some("time-limit") {
            self.cache.insert(set.to_vec(), done.clone());
        }
        done
    }

    /// See [`minimise`]; a drop is not solved when a larger set without it is already
    /// known to be unrealizable.
    fn minimise(&mut self, current: Vec<usize>) -> Vec<usize> {
        minimise(current, |trial| !self.known_unrealizable(trial) && self.solve(trial).1 == Outcome::Realizable)
    }

    /// A subset of a set with a genuine counterexample has one too (fewer sensors never
    /// help the system).
    fn known_unrealizable(&self, set: &[usize]) -> bool {
        self.cache.iter().any(|(known, (_, outcome))| {
            *outcome == Outcome::Unrealizable && set.iter().all(|index| known.contains(index))
        })
    }
}

/// Drops sensors from a realizable set while it stays realizable (`realizable` says
/// whether a subset is), until no single one can be dropped. Halves first (a design
/// often needs few of many candidates), then smaller runs, then one at a time. One
/// pass at each run length suffices: a drop that failed fails again from a smaller set
/// (fewer sensors never help the system), unless a solve was inconclusive.
fn minimise(mut current: Vec<usize>, mut realizable: impl FnMut(&[usize]) -> bool) -> Vec<usize> {
    let mut run = current.len().div_ceil(2).max(1);
    loop {
        let mut start = 0;
        while start < current.len() {
            let end = (start + run).min(current.len());
            let trial: Vec<usize> = current[..start].iter().chain(&current[end..]).copied().collect();
            if realizable(&trial) {
                current = trial;
            } else {
                start = end;
            }
        }
        if run == 1 {
            return current;
        }
        run = run.div_ceil(2);
    }
}

/// With more candidates than `max_minimum_candidates`, the exact minimum is still
/// searched when there are at most this many smaller subsets to solve.
const MAX_MINIMUM_SUBSETS: usize = 64;

/// n choose k, saturating.
fn binomial(n: usize, k: usize) -> usize {
    if k > n {
        return 0;
    }
    (0..k).fold(1usize, |acc, i| acc.saturating_mul(n - i) / (i + 1))
}

/// The `size`-element subsets of 0..n in lexicographic order.
fn combinations(n: usize, size: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut current = Vec::with_capacity(size);
    fn go(start: usize, n: usize, size: usize, current: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if current.len() == size {
            out.push(current.clone());
            return;
        }
        for next in start..n {
            if n - next < size - current.len() {
                break;
            }
            current.push(next);
            go(next + 1, n, size, current, out);
            current.pop();
        }
    }
    go(0, n, size, &mut current, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bounded attempt's bound is work: twice its references' iterations (at least
    /// 8, at most the run's own limit), with a time net of ten times their time.
    #[test]
    fn a_bounded_attempt_is_bounded_by_work() {
        let options = DesignOptions::default();
        let limits = options.attempt(6, 2.0);
        assert_eq!(limits.max_iterations, 12);
        assert_eq!(limits.timeout, Some(Duration::from_secs(20)));
        let quick = options.attempt(1, 0.1);
        assert_eq!((quick.max_iterations, quick.timeout), (8, Some(Duration::from_secs(10))));
        let capped = DesignOptions {
            limits: Limits { max_iterations: 5, timeout: Some(Duration::from_secs(3)), ..Limits::default() },
            ..DesignOptions::default()
        };
        let limits = capped.attempt(6, 2.0);
        assert_eq!((limits.max_iterations, limits.timeout), (5, Some(Duration::from_secs(3))));
    }

    #[test]
    fn minimisation_finds_one_needed_sensor_among_many_in_few_solves() {
        let mut solves = 0;
        let minimal = minimise((0..18).collect(), |set| {
            solves += 1;
            set.contains(&13)
        });
        assert_eq!(minimal, vec![13]);
        // Dropping one at a time would take 18.
        assert!(solves <= 12, "{solves} solves");
    }

    #[test]
    fn minimisation_leaves_a_set_from_which_no_sensor_can_be_dropped() {
        // Realizable with {2, 5}, or with {7, 11, 12}.
        let realizable = |set: &[usize]| {
            (set.contains(&2) && set.contains(&5)) || [7, 11, 12].iter().all(|index| set.contains(index))
        };
        for size in [6, 13, 20] {
            let minimal = minimise((0..size).collect(), realizable);
            assert!(realizable(&minimal), "{minimal:?}");
            for index in 0..minimal.len() {
                let mut smaller = minimal.clone();
                smaller.remove(index);
                assert!(!realizable(&smaller), "{minimal:?} is not minimal");
            }
        }
    }

    #[test]
    fn binomials_count_subsets() {
        assert_eq!(binomial(12, 4), 495);
        assert_eq!(binomial(18, 1), 18);
        assert_eq!(binomial(5, 0), 1);
        assert_eq!(binomial(3, 5), 0);
        assert_eq!((1..3).map(|size| binomial(14, size)).sum::<usize>(), 14 + 91);
    }

    #[test]
    fn combinations_are_lexicographic_and_complete() {
        assert_eq!(combinations(4, 2), vec![vec![0, 1], vec![0, 2], vec![0, 3], vec![1, 2], vec![1, 3], vec![2, 3]]);
        assert_eq!(combinations(3, 0), vec![Vec::<usize>::new()]);
        assert_eq!(combinations(12, 4).len(), 495);
    }

    #[test]
    fn precision_counts_decimal_places() {
        let parse = |text: &str| text.parse::<Rational>().unwrap_or_else(|error| panic!("{error}"));
        assert_eq!(precision_of(&[parse("2.5"), parse("4")]).describe(), "one decimal place");
        assert_eq!(precision_of(&[parse("3")]).describe(), "whole units");
        assert_eq!(precision_of(&[parse("1.25")]).decimal_places, Some(2));
    }

    #[test]
    fn sensor_lines_are_appended() {
        let text = with_sensors("game g", &["sensor s1: y >= 0"]);
        assert!(text.starts_with("game g\n"));
        assert!(text.ends_with("sensor s1: y >= 0\n"));
    }
}

#[cfg(test)]
mod constant_tests {
    use super::*;

    const MODEL: &str = "\
game corridor
enum Drive { stay, go }
input x: real
input wall: real
output d: Drive
observe x always
observe wall never
init x == 0 && 4 <= wall && wall <= 6 && d == stay
environment {
  when d == go: x' == x + 1
  when d == stay: x' == x
}
always not x >= wall
";

    fn atom(text: &str) -> Formula {
        crate::check::ModelScope::new(MODEL).expect("the model checks").formula(text).expect("an atom")
    }

    /// The hidden wall never moves, so `init` decides `wall < 3` (false in every play)
    /// and `wall < 7` (true): neither is a candidate sensor; `wall < 5` is one.
    #[test]
    fn atoms_that_init_decides_over_inputs_nothing_changes_are_no_candidates() {
        let game = check_source(MODEL).1.game.expect("the model checks");
        let fixed = fixed_inputs(&game);
        let wall = game.var_named("wall").expect("wall");
        assert!(fixed.contains(&wall), "{fixed:?}");
        assert!(!fixed.contains(&game.var_named("x").expect("x")), "x moves");
        assert!(keeps_one_value(&game, &atom("wall < 3")));
        assert!(keeps_one_value(&game, &atom("wall < 7")));
        assert!(!keeps_one_value(&game, &atom("wall < 5")));
    }
}
