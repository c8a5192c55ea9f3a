//! The check of a realizable verdict's controller, with a fresh solver: the memory
//! states' formulas are an inductive invariant of the closed loop that avoids the
//! unsafe states, and the controller's choices depend only on what it observes.
//!
//! With M(m) the formula of memory state m and k the keys of its successors:
//! - every initial state matches one initial key, which selects a memory state the
//!   state lies in; no initial state matches two keys;
//! - M(m) is satisfiable, has m's turn, and meets no unsafe state;
//! - a system memory state's letter is allowed in all of M(m);
//! - every concrete successor (by the letter, or by any environment move) matches one
//!   of m's keys and lies in the memory state it selects; no successor matches two;
//! - every key reads only what the system observes (see `observation`).
//!
//! Then, by induction over a run, the concrete state always lies in the formula of the
//! memory state the controller is in, so no run meets the unsafe states; an
//! environment state without successor ends the run, a win for the system.

use std::time::Duration;

use crate::ir::eval::Value;
use crate::ir::{Formula, Game, Player, Time};
use crate::smt::{Answer, Encoder, Phase, SmtFormula, SmtModel, SmtSolver};

use super::observation::{key_formula, key_is_observable, keys_clash};
use super::{letter_index, Controller, Edge, Obligation, ObservationKey, Rejection, Turn};

/// A lowered edge: its key as a formula.
struct Selection {
    key: Formula,
    state: usize,
    observation: ObservationKey<Formula>,
}

/// Checks the controller; returns how many obligations it discharged.
pub fn check(game: &Game, controller: &Controller<Formula>, timeout: Option<Duration>) -> Result<usize, Rejection> {
    let plan = queries(game, controller)?;
    crate::smt::in_fresh_context(|| {
        let mut solver = Obligations::new(game, timeout);
        solver.discharge_all(&plan.queries)?;
        Ok(plan.discharged + plan.queries.len())
    })
}

/// What a solver query must answer for its obligation to hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expect {
    Sat,
    Unsat,
}

/// One solver query of a certificate: the conjunction of `parts`, each an IR formula
/// that reads `Time::Current` from one copy of the variables and `Time::Next` from
/// another (copy 0 is a state, copy 1 its successor), besides the domains and range
/// invariants of both copies.
#[derive(Debug, Clone)]
pub struct Query {
    pub obligation: Obligation,
    pub parts: Vec<(Formula, u32, u32)>,
    pub expect: Expect,
    /// For the query that a choice's states all land: the copy its keys read and each
    /// key with the memory state it selects, to say which part failed.
    pub keys: Option<(u32, Vec<(Formula, usize)>)>,
}

/// The queries of a controller, after the obligations that need no solver.
pub struct Plan {
    pub queries: Vec<Query>,
    /// Obligations discharged without a solver (names, ids, observability, keys that
    /// visibly clash).
    pub discharged: usize,
}

/// Checks what needs no solver and lists the solver queries of the rest, in order.
pub fn queries(game: &Game, controller: &Controller<Formula>) -> Result<Plan, Rejection> {
    let malformed = |detail: String| Rejection::failed(Obligation::WellFormed, detail);
    let count = controller.states.len();
    let mut discharged = 1;
    let select = |edges: &[Edge<Formula>], at: Option<usize>, discharged: &mut usize| {
        edges
            .iter()
            .enumerate()
            .map(|(index, edge)| {
                if edge.state >= count {
                    return Err(malformed(format!(
                        "key {index} {} selects memory state {}, but there are {count}",
                        place(at),
                        edge.state
                    )));
                }
                let key = key_formula(game, &edge.observation).map_err(malformed)?;
                key_is_observable(game, &edge.observation).map_err(|detail| {
                    Rejection::failed(Obligation::KeyObservable { state: at, edge: index }, detail)
                })?;
                *discharged += 1;
                Ok(Selection { key, state: edge.state, observation: edge.observation.clone() })
            })
            .collect::<Result<Vec<_>, Rejection>>()
    };
    let initial = select(&controller.initial, None, &mut discharged)?;
    let mut successors = Vec::with_capacity(count);
    let mut letters = Vec::with_capacity(count);
    for (index, state) in controller.states.iter().enumerate() {
        if state.id != index {
            return Err(malformed(format!("memory state {index} is written with id {}", state.id)));
        }
        let letter = match (state.turn, &state.letter) {
            (Turn::System, Some(name)) => Some(
                letter_index(game, name)
                    .ok_or_else(|| malformed(format!("memory state {index} outputs `{name}`, not a letter")))?,
            ),
            (Turn::System, None) => return Err(malformed(format!("system memory state {index} has no letter"))),
            (Turn::Environment, Some(_)) => {
                return Err(malformed(format!("environment memory state {index} has a letter")))
            }
            (Turn::Environment, None) => None,
        };
        letters.push(letter);
        successors.push(select(&state.successors, Some(index), &mut discharged)?);
    }

    let formulas: Vec<&Formula> = controller.states.iter().map(|state| &state.formula).collect();
    // First what each memory state claims on its own, then the choices: a formula that
    // is wrong by itself is named as such, not as a successor that misses it.
    let mut queries = Vec::new();
    let mut transitions = Vec::new();
    for (index, state) in controller.states.iter().enumerate() {
        let here = (state.formula.clone(), 0, 0);
        let player = Player::from(state.turn);
        let own_turn = (Formula::Turn(player), 0, 0);
        let query =
            |obligation, parts: Vec<(Formula, u32, u32)>, expect| Query { obligation, parts, expect, keys: None };
        queries.push(query(
            Obligation::StateSatisfiable { state: index },
            vec![here.clone(), own_turn.clone()],
            Expect::Sat,
        ));
        queries.push(query(
            Obligation::StateTurn { state: index },
            vec![here.clone(), (Formula::Turn(player).negate(), 0, 0)],
            Expect::Unsat,
        ));
        queries.push(query(
            Obligation::StateSafe { state: index },
            vec![here.clone(), own_turn.clone(), (game.unsafe_states(), 0, 0)],
            Expect::Unsat,
        ));
        let transition = match letters[index] {
            Some(letter) => {
                let forbidden = game.system_guards[letter].clone().negate();
                queries.push(query(
                    Obligation::LetterAllowed { state: index },
                    vec![here.clone(), own_turn.clone(), (forbidden, 0, 0)],
                    Expect::Unsat,
                ));
                game.system_transition(letter)
            }
            None => game.environment_transition(),
        };
        let next_turn = (Formula::Turn(player).negate(), 1, 1);
        transitions.push([here, own_turn, next_turn, (transition, 0, 1)]);
    }
    discharged += choice(None, &[(game.init.clone(), 0, 0)], &initial, &formulas, &mut queries);
    for (index, source) in transitions.iter().enumerate() {
        discharged += choice(Some(index), source, &successors[index], &formulas, &mut queries);
    }
    Ok(Plan { queries, discharged })
}

/// The queries of one choice of the controller (the initial one, `at = None`, or
/// memory state `at`'s): every state `source` reaches in the copy the keys read (0
/// for the initial choice, 1 for successors) matches a key and lies in the memory
/// state that key selects (one query for both), and matches no two keys. Returns how
/// many disjointness obligations held without a query (keys that visibly clash).
fn choice(
    at: Option<usize>,
    source: &[(Formula, u32, u32)],
    selections: &[Selection],
    formulas: &[&Formula],
    queries: &mut Vec<Query>,
) -> usize {
    let copy = if at.is_some() { 1 } else { 0 };
    let landed = Formula::or(
        selections.iter().map(|selection| Formula::and([selection.key.clone(), formulas[selection.state].clone()])),
    );
    let mut parts = source.to_vec();
    parts.push((landed.negate(), copy, copy));
    queries.push(Query {
        obligation: match at {
            Some(state) => Obligation::SuccessorsCovered { state },
            None => Obligation::InitialCovered,
        },
        parts,
        expect: Expect::Unsat,
        keys: Some((copy, selections.iter().map(|selection| (selection.key.clone(), selection.state)).collect())),
    });
    let mut clashing = 0;
    for first in 0..selections.len() {
        for second in first + 1..selections.len() {
            if keys_clash(&selections[first].observation, &selections[second].observation) {
                clashing += 1;
                continue;
            }
            let mut parts = source.to_vec();
            parts.push((Formula::and([selections[first].key.clone(), selections[second].key.clone()]), copy, copy));
            queries.push(Query {
                obligation: Obligation::KeysDisjoint { state: at, first, second },
                parts,
                expect: Expect::Unsat,
                keys: None,
            });
        }
    }
    clashing
}

fn place(at: Option<usize>) -> String {
    match at {
        Some(state) => format!("of memory state {state}"),
        None => "of the initial choice".to_string(),
    }
}

/// At most this many unsatisfiable-expected queries in one disjunction
/// ([`Obligations::discharge_all`]).
const TOGETHER: usize = 32;

/// One solver for all obligations, with the domains and range invariants of copies 0
/// (a state) and 1 (its successor) asserted once.
pub(super) struct Obligations<'g> {
    game: &'g Game,
    encoder: Encoder<'g>,
    solver: SmtSolver,
    /// The copies whose domains and range invariants are asserted: 0 and 1, and those a
    /// query reads beyond them (a reach ranking's successor per letter), once each.
    declared: std::collections::BTreeSet<u32>,
}

impl<'g> Obligations<'g> {
    pub(super) fn new(game: &'g Game, timeout: Option<Duration>) -> Self {
        let mut encoder = Encoder::new(game);
        let solver = SmtSolver::new(Phase::Verification, timeout);
        for copy in [0, 1] {
            solver.assert(&encoder.domain(copy));
            solver.assert(&encoder.formula(&game.invariant(Time::Current), copy, copy));
        }
        Obligations { game, encoder, solver, declared: [0, 1].into_iter().collect() }
    }

    /// Asserts the domain and range invariant of every copy `queries` read that has
    /// none yet (outside any scope, so they stay).
    fn declare(&mut self, queries: &[&Query]) {
        for query in queries {
            for &(_, current, next) in &query.parts {
                for copy in [current, next] {
                    if self.declared.insert(copy) {
                        self.solver.assert(&self.encoder.domain(copy));
                        self.solver.assert(&self.encoder.formula(&self.game.invariant(Time::Current), copy, copy));
                    }
                }
            }
        }
    }

    /// Asks the queries; the first one, in order, answered other than expected rejects
    /// the certificate. The unsatisfiable-expected queries are asked together first, up
    /// to [`TOGETHER`] at a time, as their disjunction (unsatisfiable exactly when each
    /// one is), and the satisfiable-expected ones alone: a check costs z3 more than the
    /// formulas in it, and the Neider "follow" game's controller has 352 of the former
    /// among 442. Only where that finds a failure are the queries asked again one by
    /// one, in order, so a rejection names the first failing query and its state as
    /// without the batches.
    pub(super) fn discharge_all(&mut self, queries: &[Query]) -> Result<(), Rejection> {
        let (unsat, sat): (Vec<&Query>, Vec<&Query>) = queries.iter().partition(|query| query.expect == Expect::Unsat);
        let mut passed = unsat.chunks(TOGETHER).all(|batch| self.none_satisfiable(batch));
        passed = passed && sat.iter().all(|query| self.discharge(query).is_ok());
        if passed {
            return Ok(());
        }
        for query in queries {
            self.discharge(query)?;
        }
        // Every query held alone (a batch z3 could not decide in the time left, say):
        // the certificate stands.
        Ok(())
    }

    /// The query's parts, encoded.
    fn encoded(&mut self, query: &Query) -> Vec<SmtFormula> {
        query.parts.iter().map(|(formula, current, next)| self.encoder.formula(formula, *current, *next)).collect()
    }

    /// Whether no query of `batch` is satisfiable: `false` also when z3 could not
    /// tell (the queries alone then say why).
    fn none_satisfiable(&mut self, batch: &[&Query]) -> bool {
        // Past the run's deadline every check answers timeout: the queries are not
        // encoded for nothing (a second, over 10,000 unread inputs).
        if crate::smt::past_deadline() {
            return false;
        }
        self.declare(batch);
        let disjuncts: Vec<SmtFormula> = batch.iter().map(|query| SmtFormula::and(&self.encoded(query))).collect();
        self.solver.push();
        self.solver.assert(&SmtFormula::or(&disjuncts));
        let answer = self.solver.check();
        self.solver.pop();
        answer == Answer::Unsat
    }

    /// Asks one query; an answer other than the expected one rejects the certificate,
    /// with a state that breaks the obligation where there is one.
    fn discharge(&mut self, query: &Query) -> Result<(), Rejection> {
        if crate::smt::past_deadline() {
            return Err(Rejection::Unknown { obligation: query.obligation.clone(), reason: "timeout".to_string() });
        }
        self.declare(&[query]);
        self.solver.push();
        for part in self.encoded(query) {
            self.solver.assert(&part);
        }
        let answer = self.solver.check();
        let outcome = match (answer, query.expect) {
            (Answer::Unsat, Expect::Unsat) | (Answer::Sat, Expect::Sat) => Ok(()),
            (Answer::Unknown(reason), _) => Err(Rejection::Unknown { obligation: query.obligation.clone(), reason }),
            (Answer::Unsat, Expect::Sat) => Err(Rejection::failed(query.obligation.clone(), "it has no state")),
            (Answer::Sat, Expect::Unsat) => Err(self.explain(query)),
        };
        self.solver.pop();
        outcome
    }

    /// The rejection of an unsatisfiable-expected query that is satisfiable, from the
    /// solver's model.
    fn explain(&mut self, query: &Query) -> Rejection {
        let Some(model) = self.solver.model() else {
            return Rejection::failed(query.obligation.clone(), "z3 found a state but gave no model");
        };
        let Some((copy, keys)) = &query.keys else {
            let state = describe(self.game, &mut self.encoder, &model, 0);
            return Rejection::failed(query.obligation.clone(), format!("for example in the state {state}"));
        };
        let state = describe(self.game, &mut self.encoder, &model, *copy);
        let matched = keys.iter().position(|(key, _)| {
            let key = self.encoder.formula(key, *copy, *copy);
            Encoder::truth(&model, &key)
        });
        let at = match query.obligation {
            Obligation::SuccessorsCovered { state } => Some(state),
            _ => None,
        };
        match matched {
            None => Rejection::failed(query.obligation.clone(), format!("the state {state} matches no key")),
            Some(edge) => Rejection::failed(
                match at {
                    Some(state) => Obligation::SuccessorLands { state, edge },
                    None => Obligation::InitialLands { edge },
                },
                format!("the state {state} matches key {edge} but is not in memory state {}", keys[edge].1),
            ),
        }
    }
}

/// A state of a model, as `x = 4, u = right, turn = system`.
pub(super) fn describe(game: &Game, encoder: &mut Encoder, model: &SmtModel, copy: u32) -> String {
    let values = encoder.state(model, copy);
    let turn = if Encoder::truth(model, &encoder.turn(copy)) { "system" } else { "environment" };
    let mut parts: Vec<String> = game
        .variables
        .iter()
        .zip(&values)
        .map(|(var, value)| format!("{} = {}", var.name, show(game, var, value)))
        .collect();
    parts.push(format!("turn = {turn}"));
    parts.join(", ")
}

pub(super) fn show(game: &Game, var: &crate::ir::Variable, value: &Value) -> String {
    match (value, var.sort) {
        (Value::Bool(value), _) => value.to_string(),
        (Value::Num(value), _) => value.to_string(),
        (Value::Enum(index), crate::ir::Sort::Enum(id)) => {
            game.enums[id.0].values.get(*index).cloned().unwrap_or_else(|| format!("#{index}"))
        }
        (Value::Enum(index), _) => format!("#{index}"),
    }
}
