//! Concrete dead ends: a state of a reachable environment knowledge set from which the
//! environment has no move. The system wins there (an environment with no move loses),
//! which is rarely what a modeller means, and the abstract game shows it only when a
//! whole knowledge set has no move: a set with one concrete dead end among states that
//! can move looks normal. This asks z3 for one such state, with "the environment can
//! move" computed once per game as ∃ next state. T₂ (quantifier elimination).

use std::time::Duration;

use crate::abstraction::{AbstractGame, Predicates};
use crate::ir::eval::Value;
use crate::ir::{Formula, Game, Player, Time};
use crate::smt::{self, Answer, Encoder, Phase, SmtFormula, SmtSolver};

/// Cubes of the projection of the environment's move that may fix variables psg cannot
/// eliminate exactly to their model values before z3's `qe` is asked instead.
const MODEL_VALUE_CUBES: usize = 2_000;

/// One concrete environment state with no move, in some environment knowledge set of
/// `abstract_game` (an unsafe set counts by its unsafe vectors only, as it is kept);
/// `None` when there is none, or when z3 cannot tell within `timeout` (a warning is
/// then not given, which is no worse than before).
pub fn find(
    game: &Game,
    predicates: &Predicates,
    abstract_game: &AbstractGame,
    timeout: Option<Duration>,
) -> Option<Vec<Value>> {
    let reachable = Formula::or(
        abstract_game
            .sets
            .iter()
            .filter(|set| set.player == Player::Environment)
            .flat_map(|set| &set.vectors)
            .map(|bits| crate::abstraction::vector_formula(predicates, bits)),
    );
    find_in(game, &reachable, timeout)
}

/// The same for a controller (the symbolic engine's): a state of one of its
/// environment memory states with no environment move.
pub fn find_in_controller(
    game: &Game,
    controller: &crate::certify::Controller<Formula>,
    timeout: Option<Duration>,
) -> Option<Vec<Value>> {
    let reachable = Formula::or(
        controller
            .states
            .iter()
            .filter(|state| state.turn == crate::certify::Turn::Environment)
            .map(|state| state.formula.clone()),
    );
    find_in(game, &reachable, timeout)
}

/// An environment state in `reachable` with no move.
fn find_in(game: &Game, reachable: &Formula, timeout: Option<Duration>) -> Option<Vec<Value>> {
    if *reachable == Formula::Const(false) {
        return None;
    }
    smt::in_fresh_context(|| {
        let mut encoder = Encoder::new(game);
        let (current, next) = (0, 1);
        let transition = encoder.formula(&game.environment_transition(), current, next);
        let moves = SmtFormula::and(&[transition, encoder.domain(next)]);
        // psg's own model-based projection first (exact, and fast on linear real
        // arithmetic: Cinderella's move took z3's `qe` past the 2 s budget), z3's
        // quantifier elimination where it gives up.
        let next_vars = encoder.variables(next);
        let can_move = smt::project(&next_vars, &moves, Phase::Verification, timeout, MODEL_VALUE_CUBES)
            .or_else(|| smt::eliminate(&next_vars, &moves, timeout))?;
        let solver = SmtSolver::new(Phase::Verification, timeout);
        solver.assert(&encoder.formula(reachable, current, current));
        solver.assert(&encoder.formula(&game.invariant(Time::Current), current, current));
        solver.assert(&encoder.domain(current));
        solver.assert(&can_move.not());
        match solver.check() {
            Answer::Sat => {
                let model = solver.model()?;
                Some(encoder.state(&model, current))
            }
            Answer::Unsat | Answer::Unknown(_) => None,
        }
    })
}
