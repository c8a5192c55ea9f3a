//! The check of a reach game's realizable verdict under partial information
//! (`eventually φ` with hidden inputs, docs/certificates.md, "Reach goals"): the
//! controller itself is the ranking. From the model alone, trusting no rank:
//!
//! - the controller passes its own check (`controller`): by induction over a run the
//!   concrete state always lies in the formula of the memory state the controller is
//!   in, and every run is safe;
//! - each memory state has a natural rank or none (`null`: a state the controller
//!   meets only after the goal);
//! - every initial key selects a ranked memory state;
//! - the formula of a memory state of rank 0 implies the goal (a solver query);
//! - every successor key of a memory state of rank r > 0 selects a memory state of
//!   rank below r (read off the controller: which memory states follow which is part
//!   of the controller, whose successor obligations prove every concrete successor
//!   lands where its key says).
//!
//! Then along every run the memory states' ranks fall, one step at a time, until a
//! memory state of rank 0, whose concrete state is in the goal. The letters are the
//! controller's, chosen from observations, so the ranking needs no full information
//! (unlike `reach`'s layers of whole states).

use std::time::Duration;

use crate::ir::{Formula, Game};

use super::controller::{Expect, Obligations, Query};
use super::{Controller, Obligation, Rejection};

/// The solver queries of a ranked controller beside its controller's, after the
/// obligations that need no solver; with how many of those it discharged.
pub fn queries(
    game: &Game,
    controller: &Controller<Formula>,
    ranks: &[Option<usize>],
) -> Result<(Vec<Query>, usize), Rejection> {
    let goal = game
        .reach_goal()
        .cloned()
        .ok_or_else(|| Rejection::failed(Obligation::WellFormed, "the model has no reach goal"))?;
    if ranks.len() != controller.states.len() {
        return Err(Rejection::failed(
            Obligation::WellFormed,
            format!("{} memory-state ranks for {} memory states", ranks.len(), controller.states.len()),
        ));
    }
    let rank_of = |state: usize| ranks.get(state).copied().flatten();
    let mut discharged = 1;
    for (edge, selection) in controller.initial.iter().enumerate() {
        if rank_of(selection.state).is_none() {
            return Err(Rejection::failed(
                Obligation::MemoryRankInitial { edge },
                format!("initial key {edge} selects memory state {}, which has no rank", selection.state),
            ));
        }
        discharged += 1;
    }
    let mut queries = Vec::new();
    for (state, memory) in controller.states.iter().enumerate() {
        match rank_of(state) {
            None => {}
            Some(0) => queries.push(Query {
                obligation: Obligation::MemoryRankGoal { state },
                parts: vec![(memory.formula.clone(), 0, 0), (goal.clone().negate(), 0, 0)],
                expect: Expect::Unsat,
                keys: None,
            }),
            Some(rank) => {
                for (edge, selection) in memory.successors.iter().enumerate() {
                    match rank_of(selection.state) {
                        Some(next) if next < rank => discharged += 1,
                        next => {
                            let written = next.map_or("no rank".to_string(), |next| format!("rank {next}"));
                            return Err(Rejection::failed(
                                Obligation::MemoryRankFalls { state, edge },
                                format!(
                                    "memory state {state} has rank {rank}, and its successor key {edge} selects memory state {}, of {written}",
                                    selection.state
                                ),
                            ));
                        }
                    }
                }
            }
        }
    }
    Ok((queries, discharged))
}

/// Checks the ranks of a controller whose own check passed; returns how many
/// obligations it discharged.
pub fn check(
    game: &Game,
    controller: &Controller<Formula>,
    ranks: &[Option<usize>],
    timeout: Option<Duration>,
) -> Result<usize, Rejection> {
    let (queries, discharged) = queries(game, controller, ranks)?;
    crate::smt::in_fresh_context(|| {
        let mut obligations = Obligations::new(game, timeout);
        obligations.discharge_all(&queries)?;
        Ok(discharged + queries.len())
    })
}
