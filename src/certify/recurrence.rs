//! The check of a Büchi (`always eventually φ`) or co-Büchi (`eventually always φ`)
//! game's certificate (docs/certificates.md, "Recurrence and persistence goals"), from
//! the model alone: the engine's regions are read as formulas and proved, never
//! trusted. Two shapes of sets, each for either player; `Pre(X)` is "the player moves
//! into X": for the system an allowed letter (system state) or every move (environment
//! state), for the environment every allowed letter or some move.
//!
//! - *Recurrence* sets R₀ … Rₙ (R₋₁ empty): from every state of Rⱼ not in Rⱼ₋₁,
//!   `Pre(Rₙ)`, and `Pre(Rⱼ₋₁)` unless it is in the player's goal. Following them, the
//!   player moves down while outside its goal and back into Rₙ from it, so it cannot
//!   stay outside its goal forever: its goal recurs.
//! - *Persistence* sets P₀ … Pₙ (P₋₁ empty): from every state of Pᵢ not in Pᵢ₋₁,
//!   `Pre(Pᵢ₋₁)`, or it is in the player's goal and `Pre(Pᵢ)`. Following them, the level
//!   never rises, and a play that stays on one level forever is in the goal there: the
//!   goal persists.
//!
//! The system's goal is φ, within the controller's invariant W (checked as for safety,
//! so every set is safe): a realizable Büchi certificate is recurrence layers, a
//! co-Büchi one persistence levels, each inside W with the initial states in the last.
//! All of these are quantifier-free (the letters each have a copy of their successor,
//! as in a reach ranking), so they are also written as SMT-LIB.
//!
//! The environment's goal is ¬φ, or an unsafe state: its sets are obliged in their
//! safe states only, and beside them come its layers B₀ … Bₘ to the unsafe states
//! (checked as for a reach trap), which every set's target includes. A refuted Büchi
//! game is the environment's persistence outside φ, a refuted co-Büchi game its
//! recurrence outside φ; an initial state lies in the last set or in Bₘ. "Some move"
//! quantifies over the next state; z3 decides it (`smt/exists.rs`), not psg's
//! projection.

use std::time::Duration;

use crate::ir::rewrite::{fold_turn, shift_to_next};
use crate::ir::{Formula, Game, Player, Time};

use super::controller::{Expect, Obligations, Query};
use super::reach::{check_unsafe_layers, full_information, Trap};
use super::{Controller, Obligation, Rejection};

/// Which shape of sets (see the module comment).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    Recurrence,
    Persistence,
}

fn next(region: &Formula, turn: Player) -> Formula {
    shift_to_next(&fold_turn(region, turn))
}

/// The copy of letter `letter`'s successor (copy 1 and 2 are environment successors).
fn letter_copy(letter: usize) -> u32 {
    3 + letter as u32
}

fn goal(game: &Game) -> Result<Formula, Rejection> {
    game.objective.goal().cloned().ok_or_else(|| Rejection::failed(Obligation::WellFormed, "the model has no goal"))
}

/// The system's queries for `sets` of `shape` beside its controller's (see the module
/// comment).
pub fn system_queries(
    game: &Game,
    controller: &Controller<Formula>,
    shape: Shape,
    sets: &[Formula],
) -> Result<Vec<Query>, Rejection> {
    let goal = goal(game)?;
    full_information(game)?;
    let query =
        |obligation, parts: Vec<(Formula, u32, u32)>| Query { obligation, parts, expect: Expect::Unsat, keys: None };
    let invariant = Formula::or(controller.states.iter().map(|state| state.formula.clone()));
    let last = sets.last().cloned().unwrap_or(Formula::Const(false));
    let mut queries =
        vec![query(Obligation::RankInitial, vec![(game.init.clone(), 0, 0), (last.clone().negate(), 0, 0)])];
    // Every letter allowed in the state misses `targets` (each its own copy).
    let letters_miss = |targets: &[&Formula]| -> Vec<(Formula, u32, u32)> {
        (0..game.alphabet.len())
            .map(|letter| {
                let misses = Formula::and(
                    [game.system_transition(letter), game.invariant(Time::Next)]
                        .into_iter()
                        .chain(targets.iter().map(|target| next(target, Player::Environment).negate())),
                );
                (Formula::or([game.system_guards[letter].clone().negate(), misses]), 0, letter_copy(letter))
            })
            .collect()
    };
    // Some environment move (into copy `copy`) misses `target`.
    let move_misses = |target: &Formula, copy: u32| {
        vec![(game.environment_transition(), 0, copy), (next(target, Player::System).negate(), 0, copy)]
    };
    let not_goal = (goal.negate(), 0, 0);
    for (index, set) in sets.iter().enumerate() {
        queries.push(query(
            Obligation::RankInside { layer: index },
            vec![(set.clone(), 0, 0), (invariant.clone().negate(), 0, 0)],
        ));
        let below = if index == 0 { Formula::Const(false) } else { sets[index - 1].clone() };
        let fresh = [(set.clone(), 0, 0), (below.clone().negate(), 0, 0)];
        let system = |mut parts: Vec<(Formula, u32, u32)>| {
            parts.extend(fresh.iter().cloned());
            parts.push((Formula::Turn(Player::System), 0, 0));
            parts
        };
        let environment = |mut parts: Vec<(Formula, u32, u32)>| {
            parts.extend(fresh.iter().cloned());
            parts.push((Formula::Turn(Player::Environment), 0, 0));
            parts
        };
        let obligation = match shape {
            Shape::Recurrence => Obligation::Recurs { layer: index },
            Shape::Persistence => Obligation::Persists { level: index },
        };
        let mut parts: Vec<Vec<(Formula, u32, u32)>> = Vec::new();
        match shape {
            // Negated: ¬Pre(Rₙ), or outside the goal and ¬Pre(Rⱼ₋₁).
            Shape::Recurrence => {
                parts.push(system(letters_miss(&[&last])));
                parts.push(system([vec![not_goal.clone()], letters_miss(&[&below])].concat()));
                parts.push(environment(move_misses(&last, 1)));
                parts.push(environment([vec![not_goal.clone()], move_misses(&below, 1)].concat()));
            }
            // Negated: ¬Pre(Pᵢ₋₁), and outside the goal or ¬Pre(Pᵢ).
            Shape::Persistence => {
                parts.push(system([vec![not_goal.clone()], letters_miss(&[&below])].concat()));
                parts.push(system(letters_miss(&[&below, set])));
                parts.push(environment([vec![not_goal.clone()], move_misses(&below, 1)].concat()));
                parts.push(environment([move_misses(&below, 1), move_misses(set, 2)].concat()));
            }
        }
        queries.extend(parts.into_iter().map(|parts| query(obligation.clone(), parts)));
    }
    Ok(queries)
}

/// Checks the system's sets; returns how many obligations it discharged (the
/// controller's are counted by its own check).
pub fn check_system(
    game: &Game,
    controller: &Controller<Formula>,
    shape: Shape,
    sets: &[Formula],
    timeout: Option<Duration>,
) -> Result<usize, Rejection> {
    let queries = system_queries(game, controller, shape, sets)?;
    crate::smt::in_fresh_context(|| {
        let mut obligations = Obligations::new(game, timeout);
        obligations.discharge_all(&queries)?;
        Ok(queries.len())
    })
}

/// Checks the environment's sets of `shape` (its goal ¬φ) with its layers to the
/// unsafe states; returns how many obligations it discharged.
pub fn check_environment(
    game: &Game,
    shape: Shape,
    sets: &[Formula],
    unsafe_layers: &[Formula],
    timeout: Option<Duration>,
) -> Result<usize, Rejection> {
    let goal = goal(game)?;
    let unsafe_states = game.unsafe_states();
    let escape = unsafe_layers.last().cloned().unwrap_or(Formula::Const(false));
    // Each target with the last unsafe layer, from which the environment wins anyway.
    let with_escape = |set: &Formula| Formula::or([set.clone(), escape.clone()]);
    let last = with_escape(&sets.last().cloned().unwrap_or(Formula::Const(false)));
    crate::smt::in_fresh_context(|| {
        let mut trap = Trap::new(game, timeout);
        trap.expect(
            Obligation::EnvironmentInitial,
            &[(game.init.clone(), 0, 0), (last.clone(), 0, 0)],
            None,
            Expect::Sat,
        )?;
        check_unsafe_layers(&mut trap, unsafe_layers)?;
        for (index, set) in sets.iter().enumerate() {
            let below = if index == 0 { escape.clone() } else { with_escape(&sets[index - 1]) };
            let here = with_escape(set);
            let obligation = Obligation::EnvironmentKeeps { level: index };
            let fresh =
                vec![(set.clone(), 0, 0), (below.clone().negate(), 0, 0), (unsafe_states.clone().negate(), 0, 0)];
            let system = [fresh.clone(), vec![(Formula::Turn(Player::System), 0, 0)]].concat();
            let environment = [fresh, vec![(Formula::Turn(Player::Environment), 0, 0)]].concat();
            // Some allowed letter misses `target` (into copy `copy`).
            let letter_misses = |letter: usize, target: &Formula, copy: u32| {
                vec![(game.system_transition(letter), 0, copy), (next(target, Player::Environment).negate(), 0, copy)]
            };
            let in_goal = (goal.clone(), 0, 0);
            let letters = game.alphabet.len();
            match shape {
                // Negated: ¬Pre(top), or in φ and ¬Pre(below).
                Shape::Recurrence => {
                    for letter in 0..letters {
                        trap.expect(
                            obligation.clone(),
                            &[system.clone(), letter_misses(letter, &last, 1)].concat(),
                            None,
                            Expect::Unsat,
                        )?;
                        trap.expect(
                            obligation.clone(),
                            &[system.clone(), vec![in_goal.clone()], letter_misses(letter, &below, 1)].concat(),
                            None,
                            Expect::Unsat,
                        )?;
                    }
                    let into =
                        |target: &Formula| Formula::and([game.environment_transition(), next(target, Player::System)]);
                    trap.expect(obligation.clone(), &environment, Some(&into(&last)), Expect::Unsat)?;
                    trap.expect(
                        obligation.clone(),
                        &[environment.clone(), vec![in_goal.clone()]].concat(),
                        Some(&into(&below)),
                        Expect::Unsat,
                    )?;
                }
                // Negated: ¬Pre(below), and in φ or ¬Pre(here).
                Shape::Persistence => {
                    for letter in 0..letters {
                        trap.expect(
                            obligation.clone(),
                            &[system.clone(), vec![in_goal.clone()], letter_misses(letter, &below, 1)].concat(),
                            None,
                            Expect::Unsat,
                        )?;
                        for other in 0..letters {
                            trap.expect(
                                obligation.clone(),
                                &[system.clone(), letter_misses(letter, &below, 1), letter_misses(other, &here, 2)]
                                    .concat(),
                                None,
                                Expect::Unsat,
                            )?;
                        }
                    }
                    let into =
                        |target: &Formula| Formula::and([game.environment_transition(), next(target, Player::System)]);
                    trap.expect(
                        obligation.clone(),
                        &[environment.clone(), vec![in_goal.clone()]].concat(),
                        Some(&into(&below)),
                        Expect::Unsat,
                    )?;
                    let either = Formula::or([into(&below), into(&here)]);
                    trap.expect(obligation.clone(), &environment, Some(&either), Expect::Unsat)?;
                }
            }
        }
        Ok(trap.count)
    })
}
