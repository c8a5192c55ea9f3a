//! The steppable abstraction-refinement loop (the paper's AbstractAndRefine): each
//! [`Engine::step`] builds the abstract game for the current predicates, solves it,
//! and either stops with a checked verdict or analyses the counterexample tree and
//! adds predicates. The CLI's `solve` and the REPL's `:step` share this loop.
//!
//! A step whose z3 calls are interrupted (`smt::interruptible`, Ctrl-C in the REPL)
//! changes nothing: it returns an iteration with [`Verdict::Interrupted`] and leaves
//! the engine as it was, so the same step can be taken again.

mod auto;
pub mod certificate;
pub mod dead_ends;
pub mod export;
mod reach;
mod symbolic;

pub use auto::{HandOver, Schedule, AUTO_SLICE, AUTO_STATES, PROBE_STATES};
pub use symbolic::{method_for, EngineChoice, Method};

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use crate::abstraction::{AbstractGame, AbstractionError, AbstractionLimits, Abstractor, Origin, Predicates};
use crate::certify::{Certificate, Evidence};
use crate::game::{solve, CounterexampleTree, Solution, Winner};
use crate::ir::Formula;
use crate::ir::Game;
use crate::refine::{Analyser, Analysis, FeasibleChoice, GiveUpCause, RefinementKind, Witness};
use crate::smt::{interrupted, solver_calls, Phase};

/// Limits of a run.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    pub max_iterations: usize,
    pub timeout: Option<Duration>,
    pub max_states: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { max_iterations: 100, timeout: None, max_states: 200_000 }
    }
}

/// Time and solver calls of one phase.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseCost {
    pub seconds: f64,
    pub solver_calls: u64,
}

/// Where one iteration spent its effort.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Costs {
    pub abstraction: PhaseCost,
    pub solving: PhaseCost,
    pub analysis: PhaseCost,
    pub refinement: PhaseCost,
    pub verification: PhaseCost,
}

impl Costs {
    pub fn add(&mut self, other: &Costs) {
        for (a, b) in [
            (&mut self.abstraction, &other.abstraction),
            (&mut self.solving, &other.solving),
            (&mut self.analysis, &other.analysis),
            (&mut self.refinement, &other.refinement),
            (&mut self.verification, &other.verification),
        ] {
            a.seconds += b.seconds;
            a.solver_calls += b.solver_calls;
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone)]
pub enum Verdict {
    /// The system wins; the controller passed the independent check.
    Realizable,
    /// A genuine counterexample, replayed against the concrete game.
    Unrealizable(Witness),
    /// No verdict: a limit, solver `unknown`, a refinement that found nothing new, or
    /// a certificate the checker rejected.
    Inconclusive(Inconclusive),
    /// z3 was interrupted during the iteration, and the engine is as it was before it.
    /// Only what [`Engine::step`] and [`Engine::run`] return has it, never
    /// [`Engine::verdict`].
    Interrupted,
}

impl Verdict {
    pub fn name(&self) -> &'static str {
        match self {
            Verdict::Realizable => "realizable",
            Verdict::Unrealizable(_) => "unrealizable",
            Verdict::Inconclusive(_) => "inconclusive",
            Verdict::Interrupted => "interrupted",
        }
    }
}

/// Counterexample trees with more nodes than this are first followed on the system's
/// knowledge (`refine::knowledge`): below it, the tree formula decides in milliseconds.
pub const KNOWLEDGE_SEARCH_ABOVE: usize = 2_000;

/// At most this many knowledge sets in that search.
const MAX_KNOWLEDGE_SETS: usize = 50_000;

/// Counterexample trees with more nodes than this are not built: one path is refined.
const TREE_LIMIT: usize = 20_000;

/// Why a run ended without a verdict.
#[derive(Debug, Clone, PartialEq)]
pub enum Inconclusive {
    /// `Limits::max_iterations` iterations were run.
    IterationLimit(usize),
    /// `Limits::timeout` ran out, in the phase named (or between iterations), with
    /// z3's last word where it had one.
    TimeLimit { during: Option<&'static str>, solver: Option<String> },
    /// An abstract game had more knowledge sets than `Limits::max_states`.
    StateLimit(usize),
    /// The process reached the memory cap (`psg solve --max-memory`), with the
    /// iterations finished before it.
    MemoryLimit { limit_mb: u64, resident_mb: u64, iterations: usize },
    /// z3 answered unknown, with its reason.
    SolverUnknown(String),
    /// The counterexample was spurious, its refinement ran to the end, and every atom
    /// it found is a predicate already.
    NoNewPredicate,
    /// The counterexample was spurious, but a step of its refinement gave up (a
    /// projection at its limit, z3 unknown, the time limit) and nothing new was found:
    /// the method did not finish, which says nothing of the game.
    RefinementGaveUp(crate::refine::GiveUp),
    /// The symbolic engine's projection (∃ of the environment's move) could not
    /// eliminate `variables` exactly, and more than `limit` cubes took their model
    /// values: a limit of psg's, not a property of the game.
    ProjectionLimit { limit: usize, variables: Vec<String>, during: &'static str },
    /// The certificate of the verdict the engine reached was rejected: the verdict is
    /// not reported.
    CertificateRejected { verdict: &'static str, rejection: crate::certify::Rejection },
    /// The environment's winning strategy is too large to write as a counter-strategy
    /// (more nodes than this).
    CounterexampleTooLarge(usize),
    /// The engine that ran cannot solve the game's objective (abstraction refinement and
    /// a reach goal): a limit of psg's, never a property of the game.
    UnsupportedObjective { engine: &'static str, objective: &'static str },
    /// In a reach game, the environment's abstract strategy keeps the play out of the
    /// goal along loops of knowledge sets (`loops` of the tree's `branches` end in one),
    /// and the tree's finite part is feasible: whether a loop is a concrete play that
    /// never reaches the goal is not decided, so there is no verdict.
    LassoUnconfirmed { loops: usize, branches: usize },
    /// A bug of psg's, in words.
    Internal(String),
}

impl Inconclusive {
    /// A stable name for the kind of reason (the JSON `reason_kind`).
    pub fn kind(&self) -> &'static str {
        match self {
            Inconclusive::IterationLimit(_) => "iteration-limit",
            Inconclusive::TimeLimit { .. } => "time-limit",
            Inconclusive::StateLimit(_) => "state-limit",
            Inconclusive::MemoryLimit { .. } => "memory-limit",
            Inconclusive::SolverUnknown(_) => "solver-unknown",
            Inconclusive::NoNewPredicate => "no-new-predicate",
            Inconclusive::RefinementGaveUp(give_up) => match give_up.cause {
                GiveUpCause::ProjectionLimit { .. } => "projection-limit",
                GiveUpCause::SolverUnknown(_) => "solver-unknown",
                GiveUpCause::TimeLimit => "time-limit",
                GiveUpCause::Failed(_) => "refinement-failed",
            },
            Inconclusive::ProjectionLimit { .. } => "projection-limit",
            Inconclusive::CertificateRejected { .. } => "certificate-rejected",
            Inconclusive::CounterexampleTooLarge(_) => "counterexample-too-large",
            Inconclusive::UnsupportedObjective { .. } => "unsupported-objective",
            Inconclusive::LassoUnconfirmed { .. } => "lasso-unconfirmed",
            Inconclusive::Internal(_) => "internal-error",
        }
    }

    /// Whether the reason is the time limit: then it says nothing about the model, and
    /// more time may give a verdict.
    pub fn is_time_limit(&self) -> bool {
        matches!(
            self,
            Inconclusive::TimeLimit { .. }
                | Inconclusive::RefinementGaveUp(crate::refine::GiveUp { cause: GiveUpCause::TimeLimit, .. })
        )
    }
}

impl std::fmt::Display for Inconclusive {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Inconclusive::IterationLimit(limit) => write!(f, "the iteration limit ({limit}) was reached"),
            Inconclusive::TimeLimit { during: None, .. } => write!(f, "the time limit was reached"),
            Inconclusive::TimeLimit { during: Some(during), solver: None } => {
                write!(f, "the time limit was reached while {during}")
            }
            Inconclusive::TimeLimit { during: Some(during), solver: Some(reason) } => {
                write!(f, "the time limit was reached while {during} (z3: {reason})")
            }
            Inconclusive::StateLimit(limit) => {
                write!(f, "the abstract game exceeded the state limit ({limit} knowledge sets)")
            }
            Inconclusive::MemoryLimit { limit_mb, resident_mb, iterations } => write!(
                f,
                "the memory limit ({limit_mb} MB) was reached (resident {resident_mb} MB); {iterations} iteration(s) finished"
            ),
            Inconclusive::SolverUnknown(reason) => write!(f, "z3 answered unknown ({reason})"),
            Inconclusive::NoNewPredicate => write!(f, "refinement found no new predicate"),
            Inconclusive::RefinementGaveUp(give_up) => write!(f, "refinement gave up {give_up}"),
            Inconclusive::ProjectionLimit { limit, variables, during } => write!(
                f,
                "the projection could not eliminate {} exactly, and more than {limit} cubes took its values one by one, while {during}",
                variables.join(", ")
            ),
            Inconclusive::CertificateRejected { verdict, rejection } => {
                write!(f, "the certificate of the {verdict} verdict was rejected: {rejection}")
            }
            Inconclusive::CounterexampleTooLarge(nodes) => write!(
                f,
                "the environment wins, but its strategy unrolls into more than {nodes} nodes, too many to write and check"
            ),
            Inconclusive::UnsupportedObjective { engine, objective } => {
                write!(f, "the {engine} engine does not solve {objective} objectives yet")?;
                if *engine == "cegar" {
                    write!(f, "; the symbolic engine does, where every input is observed always (`--engine auto` picks it)")?;
                }
                Ok(())
            }
            Inconclusive::LassoUnconfirmed { loops, branches } => write!(
                f,
                "the environment wins the abstract reach game by keeping the play out of the goal: {loops} of its tree's {branches} branch(es) go round a loop of knowledge sets, the tree's finite part is feasible, and whether a loop is a concrete play that never reaches the goal is not confirmed"
            ),
            Inconclusive::Internal(what) => write!(f, "internal error: {what}"),
        }
    }
}

/// The report of one iteration.
#[derive(Debug, Clone)]
pub struct Iteration {
    pub index: usize,
    /// Predicates the abstraction of this iteration used.
    pub predicate_count: usize,
    pub abstract_states: usize,
    pub abstract_edges: usize,
    pub winner: Option<Winner>,
    pub tree_size: Option<usize>,
    /// The predicates this iteration added (indices into the predicate list).
    pub added: Vec<usize>,
    pub refinement: Option<RefinementKind>,
    /// What the analysis found, in words.
    pub explanation: Vec<String>,
    pub costs: Costs,
    /// The engine that ran it: a round of the fixpoint or an iteration of refinement.
    pub method: Method,
    /// Set when the run ends with this iteration, or to [`Verdict::Interrupted`] when
    /// the iteration was interrupted (and is not recorded).
    pub verdict: Option<Verdict>,
}

/// The abstraction-refinement engine for one game.
pub struct Engine {
    pub game: Game,
    pub predicates: Predicates,
    pub limits: Limits,
    pub iterations: Vec<Iteration>,
    started: Instant,
    /// The artefacts of the last iteration, for export and inspection.
    pub last_game: Option<AbstractGame>,
    pub last_solution: Option<Solution>,
    pub last_tree: Option<CounterexampleTree>,
    pub verdict: Option<Verdict>,
    /// The certificate the checker accepted for the verdict (realizable or unrealizable).
    pub certificate: Option<Certificate<Formula>>,
    /// Whether the verdict holds vacuously: the model has no initial state.
    pub vacuous: bool,
    /// Build the whole reachable abstract game when the environment wins, as the paper
    /// does, rather than only the part that shows it (see `game::demand`).
    pub whole_game: bool,
    /// Counterexample trees with more nodes than this are first followed on the
    /// system's knowledge ([`KNOWLEDGE_SEARCH_ABOVE`]; tests lower it to make every
    /// counterexample go that way).
    pub knowledge_search_above: usize,
    /// Widen the families of bounds refinement steps along ([`Predicates::widened`]);
    /// off, each iteration adds only what its counterexample tree gave, as in the paper.
    pub widening: bool,
    /// Which engine the steps run ([`Engine::choose`]); abstraction refinement unless
    /// chosen otherwise.
    pub method: Method,
    /// The symbolic engine's rounds so far.
    pub fixpoint: Option<crate::symbolic::Fixpoint>,
    /// `auto` on a game the symbolic engine decides: the first step is abstraction
    /// refinement's first iteration, on an abstract game of at most [`PROBE_STATES`]
    /// knowledge sets; if it reaches a verdict, that stands, otherwise the symbolic
    /// engine takes over (see [`Engine::choose`]).
    pub probe: bool,
    /// `auto`'s alternation between the engines after the probe (`engine::auto`);
    /// `None` when one engine runs throughout.
    pub schedule: Option<auto::Schedule>,
    /// Every change of engine so far, in order.
    pub hand_overs: Vec<HandOver>,
    /// The model as written, lowered a second time (`check::reference`), or why that
    /// failed. When set, a verdict stands only once `certify::compare_lowerings` has
    /// proved `game` to be this game: a lowering mistake is then a rejected
    /// certificate, not a wrong verdict. The caller sets it (the engine has no source);
    /// games the engine is given after changing them (sensor design's) have none.
    pub as_written: Option<Result<Game, String>>,
    /// The outcome of that comparison, made once: neither game changes.
    lowering_checked: Option<Result<usize, crate::certify::Rejection>>,
    /// How the game reads an environment state with no move. Under `SystemLoses` the
    /// caller has given the engine the game with the dead-end spec
    /// ([`dead_ends::system_loses`]); the engine marks its certificates so, and the
    /// checker then also proves, with z3's quantifiers, that the environment can move
    /// from every environment memory state of a controller.
    pub dead_ends: crate::certify::DeadEnds,
    /// Where the steps say what they are doing, for a progress line (`psg::progress`).
    pub progress: Option<crate::progress::Reporter>,
    /// The inputs the system reckons (`certify::reckoning`), when there are any: `game`
    /// is then the model with them observed always, and this keeps the model as given,
    /// which certificates are checked against and the lowering is compared with.
    pub reckoning: Option<Reckoning>,
    /// Why the search for reckoned inputs did not finish (z3 unknown, the time limit):
    /// the game is then solved as given.
    pub reckoning_undecided: Option<String>,
}

/// Inputs the system can work out from its observations, and the model as given.
#[derive(Debug, Clone)]
pub struct Reckoning {
    pub inputs: Vec<crate::ir::VarId>,
    pub model: Game,
}

impl Reckoning {
    /// The inputs' names, in declaration order.
    pub fn names(&self) -> Vec<String> {
        self.inputs.iter().map(|&var| self.model.var(var).name.clone()).collect()
    }

    /// The names quoted and listed (`` `y0`, `k` ``), for messages.
    pub fn listed(&self) -> String {
        self.names().iter().map(|name| format!("`{name}`")).collect::<Vec<_>>().join(", ")
    }
}

/// Checks a certificate for the game `game` the engine solves: against the model as
/// given, with the reckoned inputs named, when some are reckoned.
fn check_certificate(
    reckoning: &Option<Reckoning>,
    game: &Game,
    certificate: &mut Certificate<Formula>,
    timeout: Option<Duration>,
) -> Result<crate::certify::Accepted, crate::certify::Rejection> {
    match reckoning {
        None => crate::certify::check(game, certificate, timeout),
        Some(reckoning) => {
            certificate.reckoned = reckoning.names();
            crate::certify::check(&reckoning.model, certificate, timeout)
        }
    }
}

fn cost(started: Instant, phase: Phase, calls_before: u64) -> PhaseCost {
    PhaseCost { seconds: started.elapsed().as_secs_f64(), solver_calls: solver_calls(phase) - calls_before }
}

impl Engine {
    /// The engine for `game`, with the inputs the system reckons observed (see
    /// [`Engine::plain`] for the game exactly as given).
    pub fn new(game: Game, limits: Limits) -> Self {
        // The search counts towards the run's time.
        let started = Instant::now();
        let mut engine = match crate::certify::reckoning::largest(&game, limits.timeout) {
            Ok(inputs) if inputs.is_empty() => Engine::plain(game, limits),
            Ok(inputs) => {
                let mut engine = Engine::plain(game.with_observed(&inputs), limits);
                engine.reckoning = Some(Reckoning { inputs, model: game });
                engine
            }
            Err(crate::certify::reckoning::Undecided(reason)) => {
                let mut engine = Engine::plain(game, limits);
                engine.reckoning_undecided = Some(reason);
                engine
            }
        };
        engine.started = started;
        engine
    }

    /// The engine for `game` as given, every sensor as the model states it: no input is
    /// reckoned (`--no-reckoning`).
    pub fn plain(game: Game, limits: Limits) -> Self {
        let predicates = Predicates::initial(&game);
        // Abstraction refinement solves safety games only: a game with a goal starts on the
        // symbolic engine where that applies (and `choose` may still ask for either).
        let method =
            if !game.is_safety() && crate::symbolic::applies(&game).is_ok() { Method::Symbolic } else { Method::Cegar };
        Engine {
            game,
            predicates,
            limits,
            iterations: Vec::new(),
            started: Instant::now(),
            last_game: None,
            last_solution: None,
            last_tree: None,
            verdict: None,
            certificate: None,
            vacuous: false,
            whole_game: false,
            knowledge_search_above: KNOWLEDGE_SEARCH_ABOVE,
            widening: true,
            method,
            fixpoint: None,
            probe: false,
            schedule: None,
            hand_overs: Vec::new(),
            as_written: None,
            lowering_checked: None,
            dead_ends: crate::certify::DeadEnds::default(),
            progress: None,
            reckoning: None,
            reckoning_undecided: None,
        }
    }

    /// The model as given: `game`, unless some inputs are reckoned.
    pub fn model(&self) -> &Game {
        self.reckoning.as_ref().map_or(&self.game, |reckoning| &reckoning.model)
    }

    fn remaining(&self) -> Option<Duration> {
        self.limits.timeout.map(|timeout| timeout.saturating_sub(self.started.elapsed()))
    }

    /// Whether the time limit has been reached, for telling a solver's unknown apart from
    /// the limit: z3's own timer, set to the time left, can fire a little before psg's
    /// clock reaches the deadline, so the last tenth of a second counts as reached.
    fn time_is_up(&self) -> bool {
        self.remaining().is_some_and(|left| left <= crate::smt::TIMER_SLACK)
    }

    /// An interrupted iteration: reported, not recorded.
    fn interrupted(mut iteration: Iteration) -> Iteration {
        iteration.verdict = Some(Verdict::Interrupted);
        iteration
    }

    fn finish(&mut self, mut iteration: Iteration, verdict: Verdict) -> Iteration {
        let verdict = self.compared_with_model_as_written(verdict, &mut iteration);
        if matches!(verdict, Verdict::Interrupted) {
            self.certificate = None;
            return Self::interrupted(iteration);
        }
        let verdict = self.time_limit_as_such(verdict);
        iteration.verdict = Some(verdict.clone());
        self.verdict = Some(verdict);
        self.iterations.push(iteration.clone());
        iteration
    }

    /// A verdict, unless [`Engine::as_written`] is set and differs from the game the
    /// verdict was found for: then the verdict's certificate is rejected. Every verdict
    /// of both engines passes here (through [`Engine::finish`]).
    fn compared_with_model_as_written(&mut self, verdict: Verdict, iteration: &mut Iteration) -> Verdict {
        let name = match verdict {
            Verdict::Realizable => "realizable",
            Verdict::Unrealizable(_) => "unrealizable",
            _ => return verdict,
        };
        let Some(as_written) = &self.as_written else { return verdict };
        if self.lowering_checked.is_none() {
            let started = Instant::now();
            let calls = solver_calls(Phase::Verification);
            let reference = as_written.as_ref().map_err(String::as_str);
            let compared = crate::certify::compare_with_reference(self.model(), reference, self.remaining());
            let spent = cost(started, Phase::Verification, calls);
            iteration.costs.verification.seconds += spent.seconds;
            iteration.costs.verification.solver_calls += spent.solver_calls;
            // After an interrupt z3 answers unknown: that says nothing about the game,
            // and the same step is taken again.
            if interrupted() {
                return Verdict::Interrupted;
            }
            self.lowering_checked = Some(compared);
        }
        match &self.lowering_checked {
            Some(Err(rejection)) => {
                self.certificate = None;
                Verdict::Inconclusive(Inconclusive::CertificateRejected { verdict: name, rejection: rejection.clone() })
            }
            _ => verdict,
        }
    }

    /// A solver that gave up, or a certificate left undecided, once the time limit has
    /// passed is the time limit (z3 says `timeout` or `canceled` for it, from wherever
    /// the deadline stopped it), never an answer about the model.
    fn time_limit_as_such(&self, verdict: Verdict) -> Verdict {
        if !self.time_is_up() {
            return verdict;
        }
        match verdict {
            Verdict::Inconclusive(Inconclusive::SolverUnknown(reason)) => {
                Verdict::Inconclusive(Inconclusive::TimeLimit { during: None, solver: Some(reason) })
            }
            Verdict::Inconclusive(Inconclusive::RefinementGaveUp(mut give_up))
                if matches!(give_up.cause, GiveUpCause::SolverUnknown(_)) =>
            {
                give_up.cause = GiveUpCause::TimeLimit;
                Verdict::Inconclusive(Inconclusive::RefinementGaveUp(give_up))
            }
            Verdict::Inconclusive(Inconclusive::CertificateRejected {
                rejection: crate::certify::Rejection::Unknown { reason, .. },
                ..
            }) => Verdict::Inconclusive(Inconclusive::TimeLimit {
                during: Some("checking the certificate"),
                solver: Some(reason),
            }),
            verdict => verdict,
        }
    }

    /// Runs one iteration. Once a verdict is reached, further calls return it again
    /// without work. Each phase of an iteration gets a fresh z3 context, so that what
    /// z3 answers (its models, hence the predicates found) depends only on the game and
    /// the predicates, not on what this process asked z3 before: a second run, a
    /// `:back` and `:step` again in the REPL, or a benchmark's fifth run finds the same.
    /// The iteration itself has none: an enclosing context would only be set aside by
    /// the phases' own, and each context z3 makes while another lives costs new memory.
    ///
    /// Every phase that calls z3 is followed by a look at [`interrupted`] before
    /// anything it computed is kept: after an interrupt z3 answers unknown, and a phase
    /// may have carried on without the answers.
    pub fn step(&mut self) -> Iteration {
        if let Some(progress) = &self.progress {
            let (iteration, predicates) = (self.iterations.len() + 1, self.predicates.len());
            progress.update(|status| {
                status.iteration = iteration;
                status.predicates = predicates;
                status.knowledge_sets = None;
            });
        }
        let iteration = self.step_scheduled();
        if let (Some(progress), true) = (&self.progress, iteration.abstract_states > 0) {
            progress.update(|status| status.knowledge_sets = Some(iteration.abstract_states));
        }
        iteration
    }

    fn step_in_context(&mut self) -> Iteration {
        let index = self.iterations.len() + 1;
        let mut iteration = Iteration {
            index,
            predicate_count: self.predicates.len(),
            abstract_states: 0,
            abstract_edges: 0,
            winner: None,
            tree_size: None,
            added: Vec::new(),
            refinement: None,
            explanation: Vec::new(),
            costs: Costs::default(),
            method: self.method,
            verdict: None,
        };
        if let Some(verdict) = &self.verdict {
            iteration.verdict = Some(verdict.clone());
            return iteration;
        }
        if index > self.limits.max_iterations {
            let reason = Inconclusive::IterationLimit(self.limits.max_iterations);
            return self.finish(iteration, Verdict::Inconclusive(reason));
        }
        if self.remaining().is_some_and(|left| left.is_zero()) {
            let reason = Inconclusive::TimeLimit { during: None, solver: None };
            return self.finish(iteration, Verdict::Inconclusive(reason));
        }
        let timeout = self.remaining();
        let deadline = timeout.map(|left| Instant::now() + left);
        // The deadline holds for every z3 call of the step, however many a loop makes
        // (`smt::until`); `timeout` only bounds each call besides.
        crate::smt::until(deadline, || self.step_until(iteration, timeout, deadline))
    }

    /// The work of one step, under the run's deadline.
    fn step_until(
        &mut self,
        mut iteration: Iteration,
        timeout: Option<Duration>,
        deadline: Option<Instant>,
    ) -> Iteration {
        let index = iteration.index;
        if self.method == Method::Symbolic {
            return self.symbolic_step(iteration, deadline);
        }
        // The abstraction's game is a safety or reach game: a Büchi or co-Büchi goal it
        // would read as safety alone.
        if matches!(self.game.objective, crate::ir::Objective::Buchi { .. } | crate::ir::Objective::CoBuchi { .. }) {
            let reason = Inconclusive::UnsupportedObjective { engine: "cegar", objective: self.game.objective.name() };
            return self.finish(iteration, Verdict::Inconclusive(reason));
        }
        // A reach goal over the predicates (its atoms are initial predicates): whether a
        // knowledge set lies surely in it is then read off its bit vectors.
        let goal = match self.game.reach_goal().map(|goal| self.predicates.translate(goal)) {
            None => None,
            Some(Some(goal)) => Some(goal),
            Some(None) => {
                let reason = Inconclusive::Internal("the reach goal is not over the predicates".to_string());
                return self.finish(iteration, Verdict::Inconclusive(reason));
            }
        };

        // 1. Abstraction.
        let started = Instant::now();
        let calls = solver_calls(Phase::Abstraction);
        // Each phase has a z3 context of its own, so that how one phase talks to z3 (how
        // many solver calls the abstraction makes, in which order) cannot change what
        // another finds: the predicates depend only on the game, the predicates and the
        // abstract game.
        let (game, predicates, max_states, whole_game, dead_ends, progress, reckoning) = (
            &self.game,
            &self.predicates,
            self.limits.max_states,
            self.whole_game,
            self.dead_ends,
            &self.progress,
            &self.reckoning,
        );
        let built = crate::smt::in_fresh_context(|| {
            let mut abstractor = Abstractor::new(game, predicates, timeout)?;
            // Built on demand: a controller found in part of the game is checked to
            // reach only built sets, and an environment win in part of it is real.
            let limits = AbstractionLimits { max_states, deadline };
            let built = abstractor.build_on_demand(limits, |partial| {
                // Asked after every batch of sets built: the progress line's live count.
                if let Some(progress) = progress {
                    progress.update(|status| status.knowledge_sets = Some(partial.sets.len()));
                }
                match &goal {
                    Some(goal) => {
                        crate::game::demand_reach(partial, &crate::game::goal_sets(partial, goal), whole_game)
                    }
                    None => crate::game::demand(partial, whole_game),
                }
            })?;
            Ok::<_, AbstractionError>((built, abstractor.interpretation().clone()))
        });
        iteration.costs.abstraction = cost(started, Phase::Abstraction, calls);
        if interrupted() {
            return Self::interrupted(iteration);
        }
        let (abstract_game, interpretation) = match built {
            Ok(built) => built,
            Err(error) => {
                let reason = match error {
                    AbstractionError::TooManyStates { limit } => Inconclusive::StateLimit(limit),
                    AbstractionError::Timeout => {
                        Inconclusive::TimeLimit { during: Some("building the abstraction"), solver: None }
                    }
                    AbstractionError::SolverUnknown(reason) => Inconclusive::SolverUnknown(reason),
                    AbstractionError::NotOverPredicates(what) => {
                        Inconclusive::Internal(format!("{what} is not over the predicates"))
                    }
                };
                return self.finish(iteration, Verdict::Inconclusive(reason));
            }
        };
        iteration.abstract_states = abstract_game.sets.len();
        iteration.abstract_edges = abstract_game.edge_count();

        // 2. Solving the finite game.
        let started = Instant::now();
        let solution = match &goal {
            Some(goal) => crate::game::solve_reach(&abstract_game, &crate::game::goal_sets(&abstract_game, goal)),
            None => solve(&abstract_game),
        };
        // Solving the finite game makes no solver calls.
        iteration.costs.solving = PhaseCost { seconds: started.elapsed().as_secs_f64(), solver_calls: 0 };
        iteration.winner = Some(solution.winner);

        if solution.winner == Winner::System {
            let started = Instant::now();
            let calls = solver_calls(Phase::Verification);
            let controller = certificate::controller(game, predicates, &abstract_game, &solution);
            let ranks = certificate::memory_ranks(&abstract_game, &solution);
            let certified = controller.map(|controller| {
                let mut certificate = Certificate::new(game, Evidence::Realizable { controller }).reading(dead_ends);
                // A reach game's controller carries its memory states' ranks.
                if let Some(ranks) = ranks {
                    certificate = certificate.with_reach(crate::certify::Reach::MemoryRanks { ranks });
                }
                let checked = check_certificate(reckoning, game, &mut certificate, timeout);
                (certificate, checked)
            });
            iteration.costs.verification = cost(started, Phase::Verification, calls);
            if interrupted() {
                return Self::interrupted(iteration);
            }
            self.last_game = Some(abstract_game);
            self.last_solution = Some(solution);
            self.last_tree = None;
            return match certified {
                Some((certificate, Ok(accepted))) => {
                    self.certificate = Some(certificate);
                    self.vacuous = accepted.vacuous;
                    self.finish(iteration, Verdict::Realizable)
                }
                Some((_, Err(rejection))) => self.finish(
                    iteration,
                    Verdict::Inconclusive(Inconclusive::CertificateRejected { verdict: "realizable", rejection }),
                ),
                None => self.finish(
                    iteration,
                    Verdict::Inconclusive(Inconclusive::Internal(
                        "the controller cannot be written as a certificate".to_string(),
                    )),
                ),
            };
        }

        // The probe ends where the environment wins the abstract game: the symbolic
        // engine decides such a game in a round or two, and analysing and refining the
        // tree first cost Cinderella a fifth of its time for nothing.
        if self.probe {
            self.last_game = Some(abstract_game);
            self.last_solution = Some(solution);
            self.iterations.push(iteration.clone());
            return iteration;
        }

        // 3. Analysis of the counterexample tree; a reach game's is a tree of lassos.
        if goal.is_some() {
            return self.reach_counterexample(iteration, abstract_game, interpretation, solution, timeout);
        }
        let root = abstract_game.initial.iter().copied().find(|id| solution.rank[*id].is_some()).unwrap_or(0);
        let size = CounterexampleTree::size_of(&abstract_game, &solution, root);
        let mut search_cost = PhaseCost::default();
        let mut failed_path = vec![root];
        let knowledge_search_above = self.knowledge_search_above;
        if size > knowledge_search_above {
            // A tree this large is checked on the system's knowledge instead, where it
            // is a DAG of what the system can know (`refine::knowledge`).
            let started = Instant::now();
            let calls = solver_calls(Phase::Analysis);
            let found = crate::smt::in_fresh_context(|| {
                crate::refine::knowledge::search(
                    game,
                    predicates,
                    &abstract_game,
                    &solution,
                    root,
                    MAX_KNOWLEDGE_SETS,
                    deadline,
                )
            });
            search_cost = cost(started, Phase::Analysis, calls);
            iteration.costs.analysis = search_cost;
            if interrupted() {
                return Self::interrupted(iteration);
            }
            match found {
                Ok(refutation) => {
                    iteration.tree_size = Some(refutation.sets.len());
                    return self.knowledge_verdict(iteration, abstract_game, solution, &refutation);
                }
                Err(path) => failed_path = path,
            }
        }
        // Above the limit only one path is built and refined: the whole tree would not
        // fit in memory (the box game with x hidden: 7 GB at width 9).
        let partial_tree = size > TREE_LIMIT;
        let tree = if partial_tree {
            // Where following the strategy on knowledge failed: likely a spurious step.
            CounterexampleTree::along(&abstract_game, &solution, &failed_path)
        } else {
            CounterexampleTree::build(&abstract_game, &solution, root)
        };
        iteration.tree_size = Some(tree.len());
        let started = Instant::now();
        let analysis_calls = solver_calls(Phase::Analysis);
        let refinement_calls = solver_calls(Phase::Refinement);
        // Inside an interruptible run (one of its own if the caller has none), whose
        // watcher stops a tactic that runs past the time limit.
        static NO_STOP: AtomicBool = AtomicBool::new(false);
        let (analysis, _) = crate::smt::interruptible(&NO_STOP, || {
            crate::smt::in_fresh_context(|| {
                let mut analyser =
                    Analyser::new(game, predicates, &abstract_game, &interpretation, &tree, index, timeout);
                if partial_tree {
                    // One path only: it can be cut if infeasible, never shown genuine.
                    let analysis = analyser.refine_infeasible().unwrap_or(Analysis::Spurious {
                        kind: RefinementKind::Precondition,
                        found: Vec::new(),
                        explanation: vec![format!(
                            "the path where the strategy on knowledge failed is feasible; the whole tree has {size} nodes"
                        )],
                    });
                    return (analysis, analyser.refinement_seconds, None);
                }
                // A large tree the knowledge search did not find genuine: an infeasible
                // trace first (one trace formula), the whole tree formula only if none.
                if size > knowledge_search_above {
                    if let Some(analysis) = analyser.refine_infeasible() {
                        return (analysis, analyser.refinement_seconds, None);
                    }
                }
                if let Some(analysis) = analyser.genuine() {
                    return (analysis, 0.0, None);
                }
                // Spurious. A tree whose environment choices the initial states can
                // reach may be genuine where this one is not (`refine::select`); if it
                // is, it is the verdict, and its witness and tree make the certificate.
                let selected = Self::selected_tree(game, predicates, &abstract_game, &solution, root, &tree, timeout);
                if let Some(selected) = selected {
                    let genuine = crate::smt::in_fresh_context(|| {
                        Analyser::new(game, predicates, &abstract_game, &interpretation, &selected, index, timeout)
                            .genuine()
                    });
                    if let Some(Analysis::Genuine(witness)) = genuine {
                        return (Analysis::Genuine(witness), 0.0, Some(selected));
                    }
                }
                if interrupted() {
                    return (Analysis::Interrupted, 0.0, None);
                }
                // Otherwise the tree of least ranks is refined, as without the selection,
                // in a z3 context of its own: the node formulas follow z3's models, and
                // those depend on everything the context (and z3's memory) went through.
                // Refining where the tree check and the selection ran made the predicates
                // depend on how those were written: the paper's second case study took
                // 26 or 171 abstract states with the same code of refinement. Now they
                // depend on the game, the predicates and the tree alone.
                drop(analyser);
                crate::smt::in_fresh_context(|| {
                    let mut analyser =
                        Analyser::new(game, predicates, &abstract_game, &interpretation, &tree, index, timeout);
                    let analysis = analyser.refine();
                    (analysis, analyser.refinement_seconds, None)
                })
            })
        });
        let (analysis, refinement_seconds, selected) = analysis;
        let tree = match selected {
            Some(selected) => {
                iteration.tree_size = Some(selected.len());
                selected
            }
            None => tree,
        };
        let elapsed = started.elapsed().as_secs_f64() - refinement_seconds;
        let refinement_share = solver_calls(Phase::Refinement) - refinement_calls;
        iteration.costs.analysis = PhaseCost {
            seconds: elapsed + search_cost.seconds,
            solver_calls: solver_calls(Phase::Analysis) - analysis_calls + search_cost.solver_calls,
        };
        iteration.costs.refinement = PhaseCost { seconds: refinement_seconds, solver_calls: refinement_share };
        if interrupted() || matches!(analysis, Analysis::Interrupted) {
            return Self::interrupted(iteration);
        }
        self.last_game = Some(abstract_game);
        self.last_solution = Some(solution);
        self.last_tree = Some(tree);
        self.analysed(iteration, analysis, partial_tree.then_some(size))
    }

    /// The end of an iteration whose counterexample tree ([`Engine::last_tree`], in
    /// [`Engine::last_game`]) was analysed: the unrealizable verdict with its
    /// certificate, new predicates, or why neither. `too_large` is the size of the
    /// whole tree when only a path of it was analysed.
    fn analysed(&mut self, mut iteration: Iteration, analysis: Analysis, too_large: Option<usize>) -> Iteration {
        let tree_for_certificate = self.last_tree.clone().unwrap_or(CounterexampleTree { nodes: Vec::new() });
        match analysis {
            Analysis::Genuine(witness) => {
                let started = Instant::now();
                let counter_strategy = certificate::counter_strategy(
                    &self.game,
                    self.last_game.as_ref().unwrap_or(&AbstractGame::default()),
                    &tree_for_certificate,
                    &witness,
                );
                let mut certificate = Certificate::new(
                    &self.game,
                    Evidence::Unrealizable { counter_strategy: Some(counter_strategy), knowledge_strategy: None },
                )
                .reading(self.dead_ends);
                let checked = check_certificate(&self.reckoning, &self.game, &mut certificate, self.remaining());
                iteration.costs.verification.seconds += started.elapsed().as_secs_f64();
                self.unrealizable(iteration, certificate, checked.map(|_| ()), witness)
            }
            Analysis::Unknown(reason) if self.time_is_up() => self.finish(
                iteration,
                Verdict::Inconclusive(Inconclusive::TimeLimit {
                    during: Some("analysing the counterexample tree"),
                    solver: Some(reason),
                }),
            ),
            Analysis::Unknown(reason) => {
                self.finish(iteration, Verdict::Inconclusive(Inconclusive::SolverUnknown(reason)))
            }
            Analysis::Interrupted => Self::interrupted(iteration),
            Analysis::GaveUp { give_up, explanation } => {
                iteration.explanation = explanation;
                self.finish(iteration, Verdict::Inconclusive(Inconclusive::RefinementGaveUp(give_up)))
            }
            Analysis::Spurious { kind, found, explanation } => {
                iteration.refinement = Some(kind);
                iteration.explanation = explanation;
                for predicate in found {
                    if self.predicates.add_atom(&predicate.formula, predicate.origin) {
                        iteration.added.push(self.predicates.len() - 1);
                    }
                }
                if self.widening {
                    let widened = self.predicates.widened(&iteration.added, iteration.index);
                    let mut count = 0;
                    for atom in widened {
                        if self.predicates.add_atom(&atom, Origin::Widened { iteration: iteration.index }) {
                            iteration.added.push(self.predicates.len() - 1);
                            count += 1;
                        }
                    }
                    if count > 0 {
                        iteration.explanation.push(format!(
                            "refinement was stepping along a family of bounds: {count} more of its bounds added at once (widening; `--no-widening`, or `:widening off` in the REPL, leaves it out)"
                        ));
                    }
                }
                if let (true, Some(size)) = (iteration.added.is_empty(), too_large) {
                    return self.finish(iteration, Verdict::Inconclusive(Inconclusive::CounterexampleTooLarge(size)));
                }
                if iteration.added.is_empty() {
                    return self.finish(iteration, Verdict::Inconclusive(Inconclusive::NoNewPredicate));
                }
                self.iterations.push(iteration.clone());
                iteration
            }
        }
    }

    /// The verdict of a counterexample found genuine on the system's knowledge: its
    /// certificate checked, and one losing run as the witness printed.
    fn knowledge_verdict(
        &mut self,
        mut iteration: Iteration,
        abstract_game: AbstractGame,
        solution: Solution,
        refutation: &crate::refine::knowledge::KnowledgeRefutation,
    ) -> Iteration {
        let started = Instant::now();
        let calls = solver_calls(Phase::Verification);
        let strategy = certificate::knowledge_strategy(&self.game, refutation);
        let run = crate::certify::knowledge::losing_run(&self.game, &strategy, |_| 0, self.remaining());
        let mut certificate = Certificate::new(
            &self.game,
            Evidence::Unrealizable { counter_strategy: None, knowledge_strategy: Some(strategy) },
        )
        .reading(self.dead_ends);
        let checked = check_certificate(&self.reckoning, &self.game, &mut certificate, self.remaining());
        iteration.costs.verification = cost(started, Phase::Verification, calls);
        if interrupted() {
            return Self::interrupted(iteration);
        }
        self.last_game = Some(abstract_game);
        self.last_solution = Some(solution);
        self.last_tree = None;
        let witness = Witness {
            traces: vec![run
                .unwrap_or_default()
                .into_iter()
                .map(|(node, values, turn)| crate::refine::WitnessState { node, values, turn })
                .collect()],
        };
        self.unrealizable(iteration, certificate, checked.map(|_| ()), witness)
    }

    /// The unrealizable verdict with its certificate, once the checker accepted it;
    /// inconclusive, naming the obligation, when it did not.
    fn unrealizable(
        &mut self,
        iteration: Iteration,
        certificate: Certificate<Formula>,
        checked: Result<(), crate::certify::Rejection>,
        witness: Witness,
    ) -> Iteration {
        match checked {
            Ok(()) => {
                self.certificate = Some(certificate);
                self.finish(iteration, Verdict::Unrealizable(witness))
            }
            Err(rejection) => self.finish(
                iteration,
                Verdict::Inconclusive(Inconclusive::CertificateRejected { verdict: "unrealizable", rejection }),
            ),
        }
    }

    /// The counterexample tree that prefers, where the environment's strategy may pick
    /// among several successors of lower rank, one the initial states reach along the
    /// path (`refine::FeasibleChoice`), when it differs from `tree`, the tree of least
    /// ranks. In a fresh z3 context; its checks count as analysis.
    fn selected_tree(
        game: &Game,
        predicates: &Predicates,
        abstract_game: &AbstractGame,
        solution: &Solution,
        root: usize,
        tree: &CounterexampleTree,
        timeout: Option<Duration>,
    ) -> Option<CounterexampleTree> {
        let selected = crate::smt::in_fresh_context(|| {
            let mut choice = FeasibleChoice::new(game, predicates, abstract_game, timeout);
            CounterexampleTree::build_with(abstract_game, solution, root, |tree, parent, letter, candidates| {
                choice.choose(tree, parent, letter, candidates)
            })
        });
        let shape = |tree: &CounterexampleTree| {
            tree.nodes.iter().map(|node| (node.set, node.parent, node.letter)).collect::<Vec<_>>()
        };
        if shape(&selected) == shape(tree) || interrupted() {
            return None;
        }
        Some(selected)
    }

    /// Steps until a verdict, or until an iteration is interrupted. No verdict is
    /// assumed: what is returned is what a step concluded.
    pub fn run(&mut self) -> Verdict {
        loop {
            if let Some(verdict) = &self.verdict {
                return verdict.clone();
            }
            if matches!(self.step().verdict, Some(Verdict::Interrupted)) {
                return Verdict::Interrupted;
            }
        }
    }

    /// The total costs of every iteration so far.
    pub fn total_costs(&self) -> Costs {
        let mut total = Costs::default();
        for iteration in &self.iterations {
            total.add(&iteration.costs);
        }
        total
    }

    /// Adds a predicate by hand (the REPL's `:pred`).
    pub fn add_predicate(&mut self, formula: &crate::ir::Formula) -> usize {
        self.predicates.add_atoms_of(formula, Origin::User)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::AtomicBool;

    use super::*;
    use crate::smt::interruptible;

    fn example2() -> Game {
        let (_, checked) = crate::check::check_source(include_str!("../../examples/paper/example2.psg"));
        checked.game.expect("example 2 checks")
    }

    /// A refinement that gave up is reported by its cause, with the step and node:
    /// never as "no new predicate", and a time limit counts as one.
    #[test]
    fn a_refinement_give_up_has_a_reason_kind_of_its_own() {
        use crate::refine::GiveUp;
        let give_up = |cause| Inconclusive::RefinementGaveUp(GiveUp { step: "the node formula", node: 4, cause });
        let limit = give_up(GiveUpCause::ProjectionLimit { limit: 500, variables: vec!["n#1".to_string()] });
        assert_eq!(limit.kind(), "projection-limit");
        assert_eq!(
            limit.to_string(),
            "refinement gave up computing the node formula at node 4: the projection that eliminates the quantifier could not eliminate n#1 exactly, and more than 500 cubes took its values one by one"
        );
        assert_eq!(give_up(GiveUpCause::SolverUnknown("incomplete".to_string())).kind(), "solver-unknown");
        assert_eq!(give_up(GiveUpCause::Failed("no model".to_string())).kind(), "refinement-failed");
        let timed_out = give_up(GiveUpCause::TimeLimit);
        assert_eq!(timed_out.kind(), "time-limit");
        assert!(timed_out.is_time_limit() && !limit.is_time_limit());
        let symbolic = Inconclusive::ProjectionLimit {
            limit: 20_000,
            variables: vec!["n#1".to_string()],
            during: "eliminating the environment's move",
        };
        assert_eq!(symbolic.kind(), "projection-limit");
    }

    /// z3's timer, set to the time left, can fire just before psg's clock reaches the
    /// deadline; a refinement that gave up on that unknown is the time limit (CI once saw
    /// "z3 answered unknown (timeout)" at 20.004 s of a 20 s limit), but far from the
    /// deadline an unknown stays one.
    #[test]
    fn an_unknown_at_the_deadline_is_the_time_limit() {
        use crate::refine::GiveUp;
        let gave_up = || {
            Verdict::Inconclusive(Inconclusive::RefinementGaveUp(GiveUp {
                step: "the node formula",
                node: 19,
                cause: GiveUpCause::SolverUnknown("timeout".to_string()),
            }))
        };
        let kind = |verdict: Verdict| match verdict {
            Verdict::Inconclusive(reason) => reason.kind(),
            other => panic!("{other:?}"),
        };
        let at_the_deadline = Limits { timeout: Some(Duration::from_millis(50)), ..Limits::default() };
        let engine = Engine::new(example2(), at_the_deadline);
        assert_eq!(kind(engine.time_limit_as_such(gave_up())), "time-limit");
        let far_from_it = Limits { timeout: Some(Duration::from_secs(3600)), ..Limits::default() };
        let engine = Engine::new(example2(), far_from_it);
        assert_eq!(kind(engine.time_limit_as_such(gave_up())), "solver-unknown");
    }

    fn formulas(engine: &Engine) -> Vec<String> {
        engine.predicates.list.iter().map(|p| engine.game.show(&p.formula).to_string()).collect()
    }

    /// With the interrupt asked for before the step, every z3 call answers unknown at
    /// once; the step says so and keeps nothing, and the same step can be taken again.
    #[test]
    fn an_interrupted_step_changes_nothing() {
        static STOP: AtomicBool = AtomicBool::new(true);
        let mut engine = Engine::new(example2(), Limits::default());
        let before = formulas(&engine);
        let (iteration, interrupted) = interruptible(&STOP, || engine.step());
        assert!(interrupted);
        assert!(matches!(iteration.verdict, Some(Verdict::Interrupted)), "{:?}", iteration.verdict);
        assert_eq!(iteration.index, 1);
        assert!(engine.iterations.is_empty() && engine.verdict.is_none() && engine.last_game.is_none());
        assert_eq!(formulas(&engine), before);
        // `run` stops at the interrupted step rather than taking it forever.
        let (verdict, _) = interruptible(&STOP, || engine.run().clone());
        assert!(matches!(verdict, Verdict::Interrupted), "{verdict:?}");
        assert!(engine.iterations.is_empty());
        // Afterwards the step is the one a fresh engine takes.
        let mut fresh = Engine::new(example2(), Limits::default());
        let expected = fresh.step();
        let again = engine.step();
        assert_eq!((again.index, again.added.clone()), (expected.index, expected.added.clone()));
        assert_eq!(formulas(&engine), formulas(&fresh));
        assert!(matches!(engine.run(), Verdict::Realizable));
    }

    /// The symbolic engine's certificates go through the same checker, and the checker
    /// is not taking the fixpoint's word: with a memory state widened to every state,
    /// the controller's invariant no longer excludes the unsafe states.
    #[test]
    fn the_symbolic_engines_controller_is_checked_and_a_widened_one_rejected() {
        let source = include_str!("../../examples/deadline.psg");
        let game = crate::check::check_source(source).1.game.expect("deadline checks");
        let mut engine = Engine::new(game, Limits::default());
        assert_eq!(engine.choose(EngineChoice::Symbolic), Ok(Method::Symbolic));
        assert!(matches!(engine.run(), Verdict::Realizable));
        let certificate = engine.certificate.clone().expect("a certificate");
        assert!(crate::certify::check(&engine.game, &certificate, None).is_ok());
        let mut widened = certificate.clone();
        let crate::certify::Evidence::Realizable { controller } = &mut widened.evidence else {
            panic!("a realizable certificate holds a controller")
        };
        for state in &mut controller.states {
            state.formula = Formula::Const(true);
        }
        assert!(crate::certify::check(&engine.game, &widened, None).is_err());
    }

    /// `run` returns what a step concluded; no verdict is taken for granted, and the
    /// certificate the checker accepted is kept with it.
    #[test]
    fn run_returns_the_verdict_a_step_reached() {
        let mut engine = Engine::new(example2(), Limits::default());
        let verdict = engine.run();
        assert_eq!(verdict.name(), engine.verdict.as_ref().map_or("none", Verdict::name));
        assert!(matches!(verdict, Verdict::Realizable));
        assert!(engine.certificate.is_some() && !engine.vacuous);
        // With no iteration allowed, the answer is inconclusive, not realizable.
        let mut limited = Engine::new(example2(), Limits { max_iterations: 0, ..Limits::default() });
        let verdict = limited.run();
        assert!(matches!(&verdict, Verdict::Inconclusive(Inconclusive::IterationLimit(0))), "{verdict:?}");
        let Verdict::Inconclusive(reason) = verdict else { unreachable!() };
        assert_eq!(
            (reason.kind(), reason.to_string().as_str()),
            ("iteration-limit", "the iteration limit (0) was reached")
        );
        assert!(limited.certificate.is_none());
    }
}
