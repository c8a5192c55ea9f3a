//! The steppable abstraction-refinement loop (the paper's AbstractAndRefine): each
//! [`Engine::step`] builds the abstract game for the current predicates, solves it,
//! and either stops with a checked verdict or analyses the counterexample tree and
//! adds predicates. The CLI's `solve` and the REPL's `:step` share this loop.
//!
//! A step whose z3 calls are interrupted (`smt::interruptible`, Ctrl-C in the REPL)
//! changes nothing: it returns an iteration with [`Verdict::Interrupted`] and leaves
//! the engine as it was, so the same step can be taken again.

pub mod dead_ends;
pub mod export;
pub mod verify;

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use crate::abstraction::{AbstractGame, AbstractionError, AbstractionLimits, Abstractor, Origin, Predicates};
use crate::game::{solve, CounterexampleTree, Solution, Winner};
use crate::ir::Game;
use crate::refine::{replay, Analyser, Analysis, RefinementKind, Witness};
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
    /// No verdict: a limit, solver `unknown`, or a refinement that found nothing new.
    Inconclusive(String),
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
    /// Build the whole reachable abstract game when the environment wins, as the paper
    /// does, rather than only the part that shows it (see `game::demand`).
    pub whole_game: bool,
}

fn cost(started: Instant, phase: Phase, calls_before: u64) -> PhaseCost {
    PhaseCost { seconds: started.elapsed().as_secs_f64(), solver_calls: solver_calls(phase) - calls_before }
}

impl Engine {
    pub fn new(game: Game, limits: Limits) -> Self {
        let predicates = Predicates::initial(&game);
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
            whole_game: false,
        }
    }

    fn remaining(&self) -> Option<Duration> {
        self.limits.timeout.map(|timeout| timeout.saturating_sub(self.started.elapsed()))
    }

    /// An interrupted iteration: reported, not recorded.
    fn interrupted(mut iteration: Iteration) -> Iteration {
        iteration.verdict = Some(Verdict::Interrupted);
        iteration
    }

    fn finish(&mut self, mut iteration: Iteration, verdict: Verdict) -> Iteration {
        iteration.verdict = Some(verdict.clone());
        self.verdict = Some(verdict);
        self.iterations.push(iteration.clone());
        iteration
    }

    /// Runs one iteration. Once a verdict is reached, further calls return it again
    /// without work. Each iteration gets a fresh z3 context, so that what z3 answers
    /// (its models, hence the predicates found) depends only on the game and the
    /// predicates, not on what this process asked z3 before: a second run, a `:back`
    /// and `:step` again in the REPL, or a benchmark's fifth run finds the same.
    ///
    /// Every phase that calls z3 is followed by a look at [`interrupted`] before
    /// anything it computed is kept: after an interrupt z3 answers unknown, and a phase
    /// may have carried on without the answers.
    pub fn step(&mut self) -> Iteration {
        crate::smt::in_fresh_context(|| self.step_in_context())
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
            verdict: None,
        };
        if let Some(verdict) = &self.verdict {
            iteration.verdict = Some(verdict.clone());
            return iteration;
        }
        if index > self.limits.max_iterations {
            let reason = format!("the iteration limit ({}) was reached", self.limits.max_iterations);
            return self.finish(iteration, Verdict::Inconclusive(reason));
        }
        if self.remaining().is_some_and(|left| left.is_zero()) {
            return self.finish(iteration, Verdict::Inconclusive("the time limit was reached".to_string()));
        }
        let timeout = self.remaining();
        let deadline = timeout.map(|left| Instant::now() + left);

        // 1. Abstraction.
        let started = Instant::now();
        let calls = solver_calls(Phase::Abstraction);
        // Each phase has a z3 context of its own, so that how one phase talks to z3 (how
        // many solver calls the abstraction makes, in which order) cannot change what
        // another finds: the predicates depend only on the game, the predicates and the
        // abstract game.
        let (game, predicates, max_states, whole_game) =
            (&self.game, &self.predicates, self.limits.max_states, self.whole_game);
        let built = crate::smt::in_fresh_context(|| {
            let mut abstractor = Abstractor::new(game, predicates, timeout)?;
            // Built on demand: a controller found in part of the game is checked to
            // reach only built sets, and an environment win in part of it is real.
            let limits = AbstractionLimits { max_states, deadline };
            let built = abstractor.build_on_demand(limits, |partial| crate::game::demand(partial, whole_game))?;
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
                    AbstractionError::TooManyStates { limit } => {
                        format!("the abstract game exceeded the state limit ({limit} knowledge sets)")
                    }
                    AbstractionError::Timeout => {
                        "the time limit was reached while building the abstraction".to_string()
                    }
                    AbstractionError::SolverUnknown(reason) => format!("z3 answered unknown ({reason})"),
                    AbstractionError::NotOverPredicates(what) => {
                        format!("internal error: {what} is not over the predicates")
                    }
                };
                return self.finish(iteration, Verdict::Inconclusive(reason));
            }
        };
        iteration.abstract_states = abstract_game.sets.len();
        iteration.abstract_edges = abstract_game.edge_count();

        // 2. Solving the finite game.
        let started = Instant::now();
        let solution = solve(&abstract_game);
        // Solving the finite game makes no solver calls.
        iteration.costs.solving = PhaseCost { seconds: started.elapsed().as_secs_f64(), solver_calls: 0 };
        iteration.winner = Some(solution.winner);

        if solution.winner == Winner::System {
            let started = Instant::now();
            let calls = solver_calls(Phase::Verification);
            let check = crate::smt::in_fresh_context(|| {
                verify::check_strategy(game, predicates, &abstract_game, &solution, timeout)
            });
            iteration.costs.verification = cost(started, Phase::Verification, calls);
            if interrupted() {
                return Self::interrupted(iteration);
            }
            self.last_game = Some(abstract_game);
            self.last_solution = Some(solution);
            self.last_tree = None;
            return match check {
                Ok(()) => self.finish(iteration, Verdict::Realizable),
                Err(problem) => self.finish(
                    iteration,
                    Verdict::Inconclusive(format!("the controller failed its independent check: {problem}")),
                ),
            };
        }

        // 3. Analysis of the counterexample tree.
        let root = abstract_game.initial.iter().copied().find(|id| solution.rank[*id].is_some()).unwrap_or(0);
        let tree = CounterexampleTree::build(&abstract_game, &solution, root);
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
                let analysis = analyser.analyse();
                (analysis, analyser.refinement_seconds)
            })
        });
        let (analysis, refinement_seconds) = analysis;
        let elapsed = started.elapsed().as_secs_f64() - refinement_seconds;
        let refinement_share = solver_calls(Phase::Refinement) - refinement_calls;
        iteration.costs.analysis =
            PhaseCost { seconds: elapsed, solver_calls: solver_calls(Phase::Analysis) - analysis_calls };
        iteration.costs.refinement = PhaseCost { seconds: refinement_seconds, solver_calls: refinement_share };
        if interrupted() || matches!(analysis, Analysis::Interrupted) {
            return Self::interrupted(iteration);
        }
        self.last_game = Some(abstract_game);
        self.last_solution = Some(solution);
        let tree_for_replay = tree.clone();
        self.last_tree = Some(tree);
        match analysis {
            Analysis::Genuine(witness) => match replay(&self.game, &tree_for_replay, &witness) {
                Ok(()) => self.finish(iteration, Verdict::Unrealizable(witness)),
                Err(problem) => self.finish(
                    iteration,
                    Verdict::Inconclusive(format!("the counterexample failed its replay: {problem}")),
                ),
            },
            Analysis::Unknown(reason) if self.remaining().is_some_and(|left| left.is_zero()) => self.finish(
                iteration,
                Verdict::Inconclusive(format!(
                    "the time limit was reached while analysing the counterexample tree (z3: {reason})"
                )),
            ),
            Analysis::Unknown(reason) => self.finish(iteration, Verdict::Inconclusive(format!("z3: {reason}"))),
            Analysis::Interrupted => Self::interrupted(iteration),
            Analysis::Spurious { kind, found, explanation } => {
                iteration.refinement = Some(kind);
                iteration.explanation = explanation;
                for predicate in found {
                    if self.predicates.add_atom(&predicate.formula, predicate.origin) {
                        iteration.added.push(self.predicates.len() - 1);
                    }
                }
                if iteration.added.is_empty() {
                    return self
                        .finish(iteration, Verdict::Inconclusive("refinement found no new predicate".to_string()));
                }
                self.iterations.push(iteration.clone());
                iteration
            }
        }
    }

    /// Steps until a verdict, or until an iteration is interrupted.
    pub fn run(&mut self) -> &Verdict {
        static INTERRUPTED: Verdict = Verdict::Interrupted;
        while self.verdict.is_none() {
            if matches!(self.step().verdict, Some(Verdict::Interrupted)) {
                return &INTERRUPTED;
            }
        }
        self.verdict.as_ref().unwrap_or(&Verdict::Realizable)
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
}
