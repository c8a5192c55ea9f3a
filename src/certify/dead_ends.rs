//! The two readings of an environment state with no move (a dead end): psg's default
//! `env-loses` (no move is no transition, so the environment loses there: a robot that
//! pushes against the end of its `int[0..10]` range wins), and the stricter
//! `system-loses` (a dead end counts as a loss for the system). Under `system-loses` a
//! controller certificate has one more obligation: every state of every environment
//! memory state has a successor, `ψ(s) ∧ ¬∃s'. T₂(s, s')` unsatisfiable, asked of z3's
//! quantifier reasoning (its `qe` tactic where instantiation is incomplete), never of
//! psg's projection.

use std::fmt;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::ir::{Formula, Game, Player, Time};
use crate::smt::{Answer, Encoder, Phase, SmtFormula, SmtSolver};

use super::{Controller, Obligation, Rejection, Turn};

/// How a verdict reads an environment state with no move.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum DeadEnds {
    /// The environment loses where it cannot move (psg's reading of T₂).
    #[default]
    #[serde(rename = "env-loses")]
    EnvironmentLoses,
    /// A reachable environment state without a move is a loss for the system.
    #[serde(rename = "system-loses")]
    SystemLoses,
}

impl DeadEnds {
    pub fn is_default(&self) -> bool {
        *self == DeadEnds::default()
    }

    /// The name the command line, the JSON and the certificate use.
    pub fn name(self) -> &'static str {
        match self {
            DeadEnds::EnvironmentLoses => "env-loses",
            DeadEnds::SystemLoses => "system-loses",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "env-loses" => Some(DeadEnds::EnvironmentLoses),
            "system-loses" => Some(DeadEnds::SystemLoses),
            _ => None,
        }
    }
}

impl fmt::Display for DeadEnds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The obligation `EnvironmentMoves` of every environment memory state of a controller;
/// how many were discharged.
pub fn environment_moves(
    game: &Game,
    controller: &Controller<Formula>,
    timeout: Option<Duration>,
) -> Result<usize, Rejection> {
    crate::smt::in_fresh_context(|| {
        let mut encoder = Encoder::new(game);
        let (current, next) = (0, 1);
        let mut after = encoder.variables(next);
        after.push(encoder.turn_variable(next));
        let moves =
            SmtFormula::and(&[encoder.formula(&game.environment_transition(), current, next), encoder.domain(next)]);
        let can_move = SmtFormula::exists(&after, &moves);
        let mut discharged = 0;
        for (index, state) in controller.states.iter().enumerate() {
            if state.turn != Turn::Environment {
                continue;
            }
            let obligation = Obligation::EnvironmentMoves { state: index };
            if crate::smt::past_deadline() {
                return Err(Rejection::Unknown { obligation, reason: "timeout".to_string() });
            }
            let here = SmtFormula::and(&[
                encoder.domain(current),
                encoder.formula(&game.invariant(Time::Current), current, current),
                encoder.formula(&state.formula, current, current),
                encoder.formula(&Formula::Turn(Player::Environment), current, current),
            ]);
            let solver = SmtSolver::new(Phase::Verification, timeout);
            solver.assert(&here);
            solver.assert(&can_move.not());
            let mut answer = solver.check();
            // As for the knowledge strategy's successors: where z3's instantiation is
            // incomplete (reals beside enums and Booleans), its `qe` tactic removes the
            // quantifier, still z3's own procedure.
            if matches!(&answer, Answer::Unknown(reason) if reason.contains("incomplete")) {
                if let Some(eliminated) = crate::smt::eliminate(&after, &moves, timeout) {
                    let solver = SmtSolver::new(Phase::Verification, timeout);
                    solver.assert(&here);
                    solver.assert(&eliminated.not());
                    answer = solver.check();
                    if let Answer::Sat = answer {
                        return Err(dead_end(game, &mut encoder, &solver, obligation));
                    }
                }
            }
            match answer {
                Answer::Unsat => discharged += 1,
                Answer::Unknown(reason) => return Err(Rejection::Unknown { obligation, reason }),
                Answer::Sat => return Err(dead_end(game, &mut encoder, &solver, obligation)),
            }
        }
        Ok(discharged)
    })
}

fn dead_end(game: &Game, encoder: &mut Encoder, solver: &SmtSolver, obligation: Obligation) -> Rejection {
    let state = solver
        .model()
        .map(|model| super::controller::describe(game, encoder, &model, 0))
        .unwrap_or_else(|| "z3 gave no model".to_string());
    Rejection::failed(
        obligation,
        format!("the environment has no move from {state} (a dead end, and the system loses there)"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_reading_has_one_name_on_the_command_line_in_json_and_in_certificates() {
        for rule in [DeadEnds::EnvironmentLoses, DeadEnds::SystemLoses] {
            assert_eq!(DeadEnds::from_name(rule.name()), Some(rule));
            assert_eq!(serde_json::to_string(&rule).ok(), Some(format!("\"{}\"", rule.name())));
            assert_eq!(rule.to_string(), rule.name());
        }
        assert_eq!(DeadEnds::from_name("system-wins"), None);
        // A certificate without the field is psg's default reading.
        assert!(DeadEnds::default().is_default());
        assert_eq!(DeadEnds::default(), DeadEnds::EnvironmentLoses);
    }
}
