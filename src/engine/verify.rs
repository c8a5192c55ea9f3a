//! The independent check of a controller: with fresh solvers and none of the
//! abstraction's code, it confirms that the knowledge sets the controller can reach
//! cover every initial state, never meet the unsafe states, allow the chosen letter,
//! and are closed under every concrete move (each concrete successor lies in a
//! successor knowledge set that the controller tracks to, and that set is winning).

use std::collections::BTreeSet;
use std::time::Duration;

use crate::abstraction::{knowledge_formula, AbstractGame, Predicates};
use crate::game::Solution;
use crate::ir::{Formula, Game, Player, Time};
use crate::smt::{Answer, Encoder, Phase, SmtSolver};

/// One solver for all the checks of a controller (fresh, and shared by no other
/// stage), with the domains and range invariants of copies 0 and 1 asserted once.
struct Checker<'g> {
    encoder: Encoder<'g>,
    solver: SmtSolver,
}

impl<'g> Checker<'g> {
    fn new(game: &'g Game, timeout: Option<Duration>) -> Self {
        let mut encoder = Encoder::new(game);
        let solver = SmtSolver::new(Phase::Verification, timeout);
        solver.assert(&encoder.domain(0));
        solver.assert(&encoder.domain(1));
        solver.assert(&encoder.formula(&game.invariant(Time::Current), 0, 0));
        solver.assert(&encoder.formula(&game.invariant(Time::Current), 1, 1));
        Checker { encoder, solver }
    }

    /// Whether the conjunction of `parts` is unsatisfiable with the turns of both
    /// copies fixed. Each part is a formula with the copies its current and next
    /// variables are read from.
    fn unsatisfiable(&mut self, parts: &[(&Formula, u32, u32)], turns: (bool, bool)) -> Result<bool, String> {
        self.solver.push();
        for (formula, current, next) in parts {
            self.solver.assert(&self.encoder.formula(formula, *current, *next));
        }
        let (now, next) = (self.encoder.turn(0), self.encoder.turn(1));
        self.solver.assert(&if turns.0 { now } else { now.not() });
        self.solver.assert(&if turns.1 { next } else { next.not() });
        let answer = self.solver.check();
        self.solver.pop();
        match answer {
            Answer::Unsat => Ok(true),
            Answer::Sat => Ok(false),
            Answer::Unknown(reason) => Err(format!("z3 answered unknown ({reason})")),
        }
    }
}

/// Checks the controller of a system win. Returns what failed.
pub fn check_strategy(
    game: &Game,
    predicates: &Predicates,
    abstract_game: &AbstractGame,
    solution: &Solution,
    timeout: Option<Duration>,
) -> Result<(), String> {
    let winning = |id: usize| solution.rank[id].is_none();
    // The sets the controller can reach.
    let mut reached: BTreeSet<usize> = BTreeSet::new();
    let mut stack: Vec<usize> = abstract_game.initial.clone();
    while let Some(id) = stack.pop() {
        if !reached.insert(id) {
            continue;
        }
        if !winning(id) {
            return Err(format!("knowledge set {id} is reachable but not winning"));
        }
        let successors: Vec<usize> = match abstract_game.sets[id].player {
            Player::System => {
                let choice = solution.strategy[id].ok_or(format!("knowledge set {id} has no chosen letter"))?;
                abstract_game.moves[id][choice].successors.clone()
            }
            Player::Environment => abstract_game.moves[id].iter().flat_map(|m| m.successors.clone()).collect(),
        };
        stack.extend(successors);
    }
    // Every initial state lies in an initial knowledge set.
    let initial =
        Formula::or(abstract_game.initial.iter().map(|id| knowledge_formula(predicates, &abstract_game.sets[*id])));
    let uncovered = Formula::and([game.init.clone(), initial.negate()]);
    let mut encoder = Encoder::new(game);
    let solver = SmtSolver::new(Phase::Verification, timeout);
    solver.assert(&encoder.formula(&uncovered, 0, 0));
    solver.assert(&encoder.domain(0));
    solver.assert(&encoder.formula(&game.invariant(Time::Current), 0, 0));
    match solver.check() {
        Answer::Unsat => {}
        Answer::Sat => return Err("an initial state lies in no initial knowledge set".to_string()),
        Answer::Unknown(reason) => return Err(format!("z3 answered unknown ({reason})")),
    }
    let unsafe_states = game.unsafe_states();
    let mut checker = Checker::new(game, timeout);
    for &id in &reached {
        let set = &abstract_game.sets[id];
        let here = knowledge_formula(predicates, set);
        let is_system = set.player == Player::System;
        if !checker.unsatisfiable(&[(&here, 0, 0), (&unsafe_states, 0, 0)], (is_system, !is_system))? {
            return Err(format!("knowledge set {id} meets the unsafe states"));
        }
        let (transition, successors) = match set.player {
            Player::System => {
                let choice = solution.strategy[id].ok_or(format!("knowledge set {id} has no chosen letter"))?;
                let chosen = &abstract_game.moves[id][choice];
                let letter = chosen.letter.ok_or("a system move without a letter")?;
                let guard = &game.system_guards[letter];
                let forbidden = guard.clone().negate();
                if !checker.unsatisfiable(&[(&here, 0, 0), (&forbidden, 0, 0)], (true, false))? {
                    return Err(format!("the letter chosen in knowledge set {id} is not always allowed there"));
                }
                (game.system_transition(letter), chosen.successors.clone())
            }
            Player::Environment => (
                game.environment_transition(),
                abstract_game.moves[id].iter().flat_map(|m| m.successors.clone()).collect(),
            ),
        };
        // Successor sets must be told apart by what the controller observes: they are
        // distinct knowledge sets, each a full observation class, so it suffices that
        // no bit vector is in two of them.
        let mut seen = BTreeSet::new();
        for successor in &successors {
            for bits in &abstract_game.sets[*successor].vectors {
                if !seen.insert(bits.clone()) {
                    return Err(format!("two successors of knowledge set {id} share a bit vector"));
                }
            }
        }
        let landing = Formula::or(successors.iter().map(|s| knowledge_formula(predicates, &abstract_game.sets[*s])));
        let elsewhere = landing.negate();
        if !checker.unsatisfiable(&[(&here, 0, 0), (&transition, 0, 1), (&elsewhere, 1, 1)], (is_system, !is_system))? {
            return Err(format!("a concrete move from knowledge set {id} leaves the sets the controller tracks"));
        }
    }
    Ok(())
}
