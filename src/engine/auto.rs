//! `--engine auto`'s schedule on games both engines can play (every input observed
//! always): which engine takes the next step, and when one hands over to the other.
//!
//! The symbolic fixpoint decides most such games in a few rounds (every benchmark of
//! `examples/benchmarks/` in at most 6), but without acceleration it never converges
//! where the environment wins from states arbitrarily far from unsafe ones (a
//! countdown of any length), even when those states are unreachable; abstraction
//! refinement explores only what is reachable and may decide such a game in two
//! iterations. Neither is better everywhere, so `auto` alternates: abstraction
//! refinement's first iteration on a small abstract game (the probe), then slices of
//! [`AUTO_SLICE`] steps of each engine in turn, each engine resuming where it stopped
//! (the fixpoint's regions, refinement's predicates). An engine that gives up (a
//! projection at its limit, no new predicate, its state bound) leaves the rest of the
//! run to the other. The slices count steps, not seconds, so which engine answers
//! depends only on the game. Every hand-over is recorded ([`HandOver`]) and reported.

use super::{Engine, Inconclusive, Iteration, Method, Verdict};

/// The most knowledge sets the `auto` probe's abstract game may have. A bound on work,
/// not time, so that which engine answers depends only on the game.
pub const PROBE_STATES: usize = 2_000;

/// The most knowledge sets of abstraction refinement's abstract games in its later
/// slices: ten times the probe's, a bound on work as the probe's is.
pub const AUTO_STATES: usize = 20_000;

/// How many steps (rounds of the fixpoint, iterations of refinement) one engine takes
/// before `auto` hands over to the other.
pub const AUTO_SLICE: usize = 16;

/// One change of engine in an `auto` run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HandOver {
    /// The first iteration the new engine runs.
    pub iteration: usize,
    pub from: Method,
    pub to: Method,
    /// Why, in words: "the first abstraction did not decide the game", ...
    pub why: String,
}

/// Where an `auto` run is in its schedule.
#[derive(Debug, Clone, Default)]
pub struct Schedule {
    /// The number of iterations recorded when the running engine's slice began.
    slice_start: usize,
    /// Engines that gave up in this run, which get no further slice.
    gave_up: Vec<Method>,
}

fn other(method: Method) -> Method {
    match method {
        Method::Cegar => Method::Symbolic,
        Method::Symbolic => Method::Cegar,
    }
}

impl Engine {
    /// [`Engine::step`] under `auto`'s schedule (the plain step without one).
    pub(super) fn step_scheduled(&mut self) -> Iteration {
        if self.schedule.is_none() || self.verdict.is_some() {
            return self.step_in_context();
        }
        let max_states = self.limits.max_states;
        let bound = match (self.probe, self.method) {
            (true, _) => PROBE_STATES,
            (false, Method::Cegar) => AUTO_STATES,
            (false, Method::Symbolic) => max_states,
        };
        self.limits.max_states = max_states.min(bound);
        let mut iteration = self.step_in_context();
        self.limits.max_states = max_states;
        let method = self.method;
        let why = match &iteration.verdict {
            // Taken again next time.
            Some(Verdict::Interrupted) => return iteration,
            Some(Verdict::Realizable | Verdict::Unrealizable(_)) => return iteration,
            // Out of time, memory or iterations: the run is over whichever engine runs.
            Some(Verdict::Inconclusive(
                Inconclusive::TimeLimit { .. } | Inconclusive::MemoryLimit { .. } | Inconclusive::IterationLimit(_),
            )) => return iteration,
            // The probe is a first look, not the engine's last word.
            Some(Verdict::Inconclusive(_)) | None if self.probe => {
                self.probe = false;
                "the first abstraction did not decide the game".to_string()
            }
            Some(Verdict::Inconclusive(reason)) => {
                let why = format!("{} gave up: {reason}", engine_words(method));
                if let Some(schedule) = &mut self.schedule {
                    schedule.gave_up.push(method);
                }
                why
            }
            None => {
                let steps = self.iterations.len() - self.schedule.as_ref().map_or(0, |s| s.slice_start);
                if steps < AUTO_SLICE {
                    return iteration;
                }
                match method {
                    Method::Symbolic => format!("{steps} rounds of the fixpoint did not converge"),
                    Method::Cegar => format!("{steps} iterations of abstraction refinement did not decide the game"),
                }
            }
        };
        let next = other(method);
        if self.schedule.as_ref().is_some_and(|schedule| schedule.gave_up.contains(&next)) {
            // The other engine gave up before: this one goes on, or its verdict stands.
            if let Some(schedule) = &mut self.schedule {
                schedule.slice_start = self.iterations.len();
            }
            return iteration;
        }
        let note = format!("auto: {why}; {} takes over", engine_words(next));
        iteration.verdict = None;
        iteration.explanation.push(note.clone());
        if let Some(recorded) = self.iterations.last_mut() {
            recorded.verdict = None;
            recorded.explanation.push(note);
        }
        self.verdict = None;
        self.certificate = None;
        self.method = next;
        // The abstract game and tree say nothing about the fixpoint's run; the
        // fixpoint's regions are kept for its next slice.
        self.last_game = None;
        self.last_solution = None;
        self.last_tree = None;
        self.hand_overs.push(HandOver { iteration: self.iterations.len() + 1, from: method, to: next, why });
        if let Some(schedule) = &mut self.schedule {
            schedule.slice_start = self.iterations.len();
        }
        iteration
    }
}

fn engine_words(method: Method) -> &'static str {
    match method {
        Method::Cegar => "abstraction refinement",
        Method::Symbolic => "the symbolic engine",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{EngineChoice, Limits};

    fn countdown() -> crate::ir::Game {
        let source = include_str!("../../examples/benchmarks/countdown-product.psg");
        let (_, checked) = crate::check::check_source(source);
        checked.game.expect("the countdown product checks")
    }

    /// With room for one knowledge set, every abstraction stops at the state bound:
    /// refinement gives up in its first slice after the probe, the fixpoint takes the
    /// rest of the run, and refinement gets no further slice.
    #[test]
    fn an_engine_that_gave_up_gets_no_further_slice() {
        let limits = Limits { max_iterations: 40, max_states: 1, ..Limits::default() };
        let mut engine = Engine::new(countdown(), limits);
        assert_eq!(engine.choose(EngineChoice::Auto), Ok(Method::Symbolic));
        let verdict = engine.run();
        assert!(matches!(verdict, Verdict::Inconclusive(Inconclusive::IterationLimit(40))), "{verdict:?}");
        let changes: Vec<(usize, Method, Method)> =
            engine.hand_overs.iter().map(|h| (h.iteration, h.from, h.to)).collect();
        assert_eq!(
            changes,
            vec![
                (2, Method::Cegar, Method::Symbolic),
                (18, Method::Symbolic, Method::Cegar),
                (19, Method::Cegar, Method::Symbolic)
            ]
        );
        assert!(engine.hand_overs[2].why.starts_with("abstraction refinement gave up"), "{:?}", engine.hand_overs[2]);
        let refined = engine.iterations.iter().filter(|i| i.method == Method::Cegar).count();
        assert_eq!(refined, 2, "the probe and the one iteration that gave up");
    }

    /// One engine throughout: no schedule, no hand-over.
    #[test]
    fn a_chosen_engine_is_never_handed_over() {
        let limits = Limits { max_iterations: 20, ..Limits::default() };
        let mut engine = Engine::new(countdown(), limits);
        assert_eq!(engine.choose(EngineChoice::Symbolic), Ok(Method::Symbolic));
        let verdict = engine.run();
        assert!(matches!(verdict, Verdict::Inconclusive(Inconclusive::IterationLimit(20))), "{verdict:?}");
        assert!(engine.hand_overs.is_empty());
        assert!(engine.iterations.iter().all(|i| i.method == Method::Symbolic));
    }
}
