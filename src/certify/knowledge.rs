//! The check of an unrealizable verdict's knowledge strategy: the environment's winning
//! strategy in the game of the system's knowledge, given as sets of concrete states
//! with ranks. It is the certificate for games where the tree of a counter-strategy
//! would be too large to write: a system that never sees a hidden input has one
//! branch per sequence of letters, but only a few distinct things it can know.
//!
//! With K(n) the formula of set n and r(n) its rank:
//! - the initial set's states are initial;
//! - a set's states are those of its formula with its turn; every set has one, and all
//!   look the same to the system (one observation: the same outputs, the same readings of every sensor);
//! - a set of rank 0 meets the unsafe states, or is a system set where no letter is
//!   allowed; a set of rank r > 0 has successors, each of rank < r;
//! - a system set has a successor for every letter allowed in its states (the guards
//!   read only what the system observes, so a letter is allowed in all of them or in
//!   none), and every state of that successor is the move by that letter from a state
//!   of the set; an environment set has one successor, every state of which is an
//!   environment move from a state of the set.
//!
//! Why that refutes every controller: along any run of a controller, the set of states
//! the system cannot tell from the real one, given what it has observed (its
//! knowledge), includes the certificate's set reached by the controller's letters and
//! the observations of the sets chosen: at the start, as the initial set's states are
//! initial and look alike; after a letter or an environment move, as the successor lies
//! in the moves from the set and looks alike. Ranks fall on every step, so a set of rank
//! 0 is reached, and each of its states is one the controller may really be in: a run
//! of the controller reaches an unsafe state (or a state without an allowed letter).
//!
//! The successor obligations quantify over the predecessor (`∃` a state of the set
//! with a move to this one), which z3 decides for linear arithmetic; the checker asks
//! z3 directly rather than use psg's own projection.

use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::ir::rewrite::shift_to_next;
use crate::ir::{Comparison, EnumTerm, Formula, Game, Player, Sort, Term, Time, VarId};
use crate::smt::{Answer, Encoder, Phase, SmtFormula, SmtSolver};

use super::controller::{Expect, Query};
use super::{letter_index, Child, Obligation, Rejection, Turn};

/// The environment's winning strategy in the knowledge game, as sets of concrete
/// states (what the system may know, or less) with ranks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KnowledgeStrategy<F = String> {
    /// The id of the set the game starts in.
    pub initial: usize,
    pub sets: Vec<KnowledgeNode<F>>,
}

/// One set of a [`KnowledgeStrategy`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KnowledgeNode<F = String> {
    /// Its index in [`KnowledgeStrategy::sets`].
    pub id: usize,
    pub turn: Turn,
    /// With `turn`: states the system cannot tell apart here (a part of its knowledge).
    pub formula: F,
    /// At most how many more moves the environment needs to win from here.
    pub rank: usize,
    /// System sets: one per allowed letter; environment sets: one, without a letter.
    pub successors: Vec<Child>,
}

/// Checks the knowledge strategy; returns how many obligations it discharged.
pub fn check(
    game: &Game,
    strategy: &KnowledgeStrategy<Formula>,
    timeout: Option<Duration>,
) -> Result<usize, Rejection> {
    let letters = shape(game, strategy)?;
    let queries = queries(game, strategy, &letters);
    crate::smt::in_fresh_context(|| {
        let mut obligations = super::controller::Obligations::new(game, timeout);
        obligations.discharge_all(&queries)?;
        let mut discharged = 1 + queries.len();
        // One solver for the successor obligations, each in a scope of its own: making
        // a solver costs z3 more than one of these checks.
        let mut encoder = Encoder::new(game);
        let solver = SmtSolver::new(Phase::Verification, timeout);
        solver.assert(&encoder.domain(1));
        solver.assert(&encoder.formula(&game.invariant(Time::Current), 1, 1));
        for (index, set) in strategy.sets.iter().enumerate() {
            for (edge, child) in set.successors.iter().enumerate() {
                let successor = Successor { set: index, edge, child: child.node, letter: letters[index][edge] };
                successor_lands(game, strategy, &successor, &mut encoder, &solver)?;
                discharged += 1;
            }
        }
        Ok(discharged)
    })
}

/// Checks ids, references, turns, letters and ranks; returns the letter index of every
/// successor (`None` at environment sets).
fn shape(game: &Game, strategy: &KnowledgeStrategy<Formula>) -> Result<Vec<Vec<Option<usize>>>, Rejection> {
    let malformed = |detail: String| Rejection::failed(Obligation::KnowledgeShape, detail);
    let count = strategy.sets.len();
    if strategy.initial >= count {
        return Err(malformed(format!("the initial set is {}, but there are {count}", strategy.initial)));
    }
    let mut letters = Vec::with_capacity(count);
    for (index, set) in strategy.sets.iter().enumerate() {
        if set.id != index {
            return Err(malformed(format!("set {index} is written with id {}", set.id)));
        }
        let mut own = Vec::with_capacity(set.successors.len());
        for child in &set.successors {
            let Some(target) = strategy.sets.get(child.node) else {
                return Err(malformed(format!("set {index} has successor {}, but there are {count}", child.node)));
            };
            if target.turn == set.turn {
                return Err(malformed(format!(
                    "set {index} ({}) has successor {} of the same turn",
                    set.turn, child.node
                )));
            }
            if target.rank >= set.rank {
                return Err(malformed(format!(
                    "set {index} of rank {} has successor {} of rank {}: ranks must fall",
                    set.rank, child.node, target.rank
                )));
            }
            let letter = match (set.turn, &child.letter) {
                (Turn::System, Some(name)) => Some(
                    letter_index(game, name)
                        .ok_or_else(|| malformed(format!("set {index} has a successor by `{name}`, not a letter")))?,
                ),
                (Turn::System, None) => {
                    return Err(malformed(format!("system set {index} has a successor without a letter")))
                }
                (Turn::Environment, Some(_)) => {
                    return Err(malformed(format!("environment set {index} has a successor with a letter")))
                }
                (Turn::Environment, None) => None,
            };
            if letter.is_some() && own.contains(&letter) {
                return Err(malformed(format!("system set {index} has two successors by one letter")));
            }
            own.push(letter);
        }
        match set.turn {
            Turn::Environment if set.rank > 0 && set.successors.len() != 1 => {
                return Err(malformed(format!(
                    "environment set {index} of rank {} has {} successors, not one",
                    set.rank,
                    set.successors.len()
                )))
            }
            _ if set.rank == 0 && !set.successors.is_empty() => {
                return Err(malformed(format!("set {index} has rank 0 and successors")))
            }
            _ => {}
        }
        letters.push(own);
    }
    Ok(letters)
}

/// The quantifier-free queries, set by set.
fn queries(game: &Game, strategy: &KnowledgeStrategy<Formula>, letters: &[Vec<Option<usize>>]) -> Vec<Query> {
    let query = |obligation, parts: Vec<(Formula, u32, u32)>, expect| Query { obligation, parts, expect, keys: None };
    let mut out = Vec::new();
    let root = &strategy.sets[strategy.initial];
    out.push(query(
        Obligation::KnowledgeInitial,
        vec![(root.formula.clone(), 0, 0), (Formula::Turn(root.turn.into()), 0, 0), (game.init.clone().negate(), 0, 0)],
        Expect::Unsat,
    ));
    let same = same_observation(game);
    for (index, set) in strategy.sets.iter().enumerate() {
        let player = Player::from(set.turn);
        let here = (set.formula.clone(), 0, 0);
        let own_turn = (Formula::Turn(player), 0, 0);
        out.push(query(
            Obligation::KnowledgeSatisfiable { set: index },
            vec![here.clone(), own_turn.clone()],
            Expect::Sat,
        ));
        // Copy 1 is a second state of the set: it must look like copy 0.
        out.push(query(
            Obligation::KnowledgeOneObservation { set: index },
            vec![
                here.clone(),
                own_turn.clone(),
                (set.formula.clone(), 1, 1),
                (Formula::Turn(player), 1, 1),
                (same.clone().negate(), 0, 1),
            ],
            Expect::Unsat,
        ));
        if set.rank == 0 {
            let stuck = match player {
                Player::System => Formula::and(game.system_guards.iter().map(|guard| guard.clone().negate())),
                Player::Environment => Formula::Const(false),
            };
            out.push(query(
                Obligation::KnowledgeLost { set: index },
                vec![here.clone(), own_turn.clone(), (Formula::or([game.unsafe_states(), stuck]), 0, 0)],
                Expect::Sat,
            ));
        } else if player == Player::System {
            for (letter, guard) in game.system_guards.iter().enumerate() {
                if letters[index].contains(&Some(letter)) {
                    continue;
                }
                out.push(query(
                    Obligation::KnowledgeLetters { set: index, letter: game.letter_name(&game.alphabet[letter]) },
                    vec![here.clone(), own_turn.clone(), (guard.clone(), 0, 0)],
                    Expect::Unsat,
                ));
            }
        }
    }
    out
}

/// Copy 0 (`Time::Current`) and copy 1 (`Time::Next`) look the same to the system:
/// the same outputs and turn, and every sensor reports in both or in neither, with the
/// same reading.
pub(super) fn same_observation(game: &Game) -> Formula {
    let equal = |var: VarId| same_value(game, var);
    let mut parts: Vec<Formula> = game.outputs().map(equal).collect();
    let same_truth = |formula: &Formula| Formula::Iff(Box::new(formula.clone()), Box::new(shift_to_next(formula)));
    for sensor in &game.sensors {
        match &sensor.condition {
            Formula::Const(false) => {}
            Formula::Const(true) => parts.push(equal(sensor.var)),
            condition => {
                parts.push(same_truth(condition));
                parts.push(Formula::Implies(Box::new(condition.clone()), Box::new(equal(sensor.var))));
            }
        }
    }
    for sensor in &game.predicate_sensors {
        parts.push(same_truth(&sensor.condition));
        parts.push(Formula::Implies(Box::new(sensor.condition.clone()), Box::new(same_truth(&sensor.predicate))));
    }
    Formula::and(parts)
}

/// `var` has the same value in the copy `Time::Current` reads and in the one
/// `Time::Next` reads.
pub(super) fn same_value(game: &Game, var: VarId) -> Formula {
    match game.var(var).sort {
        Sort::Bool => {
            Formula::Iff(Box::new(Formula::BoolVar(var, Time::Current)), Box::new(Formula::BoolVar(var, Time::Next)))
        }
        Sort::Enum(_) => EnumTerm::Var(var, Time::Current).eq(EnumTerm::Var(var, Time::Next)),
        Sort::Int | Sort::Real => {
            Formula::Compare(Comparison::Eq, Term::Var(var, Time::Current), Term::Var(var, Time::Next))
        }
    }
}

/// Successor `edge` of set `set`: the set `child`, by `letter` from a system set.
struct Successor {
    set: usize,
    edge: usize,
    child: usize,
    letter: Option<usize>,
}

/// Every state of the successor is a move (by its letter from a system set) from some
/// state of the set: `K(child)(s') ∧ ¬∃s. K(set)(s) ∧ T(s, s')` has no model. Asked in
/// a scope of `solver`, which has copy 1's domains and ranges.
fn successor_lands(
    game: &Game,
    strategy: &KnowledgeStrategy<Formula>,
    successor: &Successor,
    encoder: &mut Encoder,
    solver: &SmtSolver,
) -> Result<(), Rejection> {
    let obligation = Obligation::KnowledgeSuccessor { set: successor.set, edge: successor.edge };
    if crate::smt::past_deadline() {
        return Err(Rejection::Unknown { obligation, reason: "timeout".to_string() });
    }
    let set = &strategy.sets[successor.set];
    let target = &strategy.sets[successor.child];
    let player = Player::from(set.turn);
    let transition = match successor.letter {
        Some(letter) => game.system_transition(letter),
        None => game.environment_transition(),
    };
    let mut before = encoder.variables(0);
    before.push(encoder.turn_variable(0));
    let source = SmtFormula::and(&[
        encoder.domain(0),
        encoder.formula(&game.invariant(Time::Current), 0, 0),
        encoder.formula(&set.formula, 0, 0),
        encoder.formula(&Formula::Turn(player), 0, 0),
        encoder.formula(&transition, 0, 1),
    ]);
    let target_formula = encoder.formula(&target.formula, 1, 1);
    let target_turn = encoder.formula(&Formula::Turn(player).negate(), 1, 1);
    solver.push();
    solver.assert(&target_formula);
    solver.assert(&target_turn);
    solver.assert(&SmtFormula::exists(&before, &source).not());
    let mut answer = solver.check();
    // z3's quantifier instantiation gives up on some mixed formulas (reals with enum
    // outputs and Booleans: "incomplete quantifiers"); then z3's `qe` tactic removes
    // the quantifier, still z3's own procedure and not psg's projection.
    if matches!(&answer, Answer::Unknown(reason) if reason.contains("incomplete")) {
        if let Some(post) = crate::smt::eliminate(&before, &source, None) {
            solver.pop();
            solver.push();
            solver.assert(&target_formula);
            solver.assert(&target_turn);
            solver.assert(&post.not());
            answer = solver.check();
        }
    }
    let outcome = match answer {
        Answer::Unsat => Ok(()),
        Answer::Unknown(reason) => Err(Rejection::Unknown { obligation, reason }),
        Answer::Sat => {
            let state = solver
                .model()
                .map(|model| super::controller::describe(game, encoder, &model, 1))
                .unwrap_or_else(|| "z3 gave no model".to_string());
            Err(Rejection::failed(
                obligation,
                format!(
                    "the state {state} of set {} is no move from a state of set {}",
                    successor.child, successor.set
                ),
            ))
        }
    };
    solver.pop();
    outcome
}

/// One concrete run that the strategy shows lost, as (set, state, turn) from the start:
/// down the sets from the initial one (at a system set along the successor `pick`
/// chooses among its count), to a set of rank 0; then a lost state of that set and,
/// back up, a state of each set before with a move to the state after it. The
/// certificate's obligations say such states exist; `None` when z3 does not find one
/// (or the strategy is malformed). What `psg simulate` replays, and the example the
/// verdict prints.
pub fn losing_run(
    game: &Game,
    strategy: &KnowledgeStrategy<Formula>,
    mut pick: impl FnMut(usize) -> usize,
    timeout: Option<Duration>,
) -> Option<Vec<(usize, Vec<crate::ir::eval::Value>, Player)>> {
    let mut path = vec![strategy.initial];
    let mut letters = Vec::new();
    loop {
        let set = strategy.sets.get(*path.last()?)?;
        if set.rank == 0 {
            break;
        }
        let child = set.successors.get(pick(set.successors.len()).min(set.successors.len().checked_sub(1)?))?;
        letters.push(match &child.letter {
            Some(name) => Some(letter_index(game, name)?),
            None => None,
        });
        path.push(child.node);
        if path.len() > strategy.sets.len() + 1 {
            return None;
        }
    }
    crate::smt::in_fresh_context(|| {
        let mut encoder = Encoder::new(game);
        let state_in = |encoder: &mut Encoder, set: &KnowledgeNode<Formula>, extra: &[(Formula, u32, u32)]| {
            let solver = SmtSolver::new(Phase::Verification, timeout);
            let player = Player::from(set.turn);
            for copy in [0, 1] {
                solver.assert(&encoder.domain(copy));
                solver.assert(&encoder.formula(&game.invariant(Time::Current), copy, copy));
            }
            solver.assert(&encoder.formula(&set.formula, 0, 0));
            solver.assert(&encoder.formula(&Formula::Turn(player), 0, 0));
            for (formula, current, next) in extra {
                solver.assert(&encoder.formula(formula, *current, *next));
            }
            match solver.check() {
                Answer::Sat => solver.model().map(|model| encoder.state(&model, 0)),
                _ => None,
            }
        };
        let last = &strategy.sets[*path.last()?];
        let stuck = match Player::from(last.turn) {
            Player::System => Formula::and(game.system_guards.iter().map(|guard| guard.clone().negate())),
            Player::Environment => Formula::Const(false),
        };
        let mut state = state_in(&mut encoder, last, &[(Formula::or([game.unsafe_states(), stuck]), 0, 0)])?;
        let mut run = vec![(*path.last()?, state.clone(), Player::from(last.turn))];
        for position in (0..path.len() - 1).rev() {
            let set = &strategy.sets[path[position]];
            let transition = match letters[position] {
                Some(letter) => game.system_transition(letter),
                None => game.environment_transition(),
            };
            let after = crate::ir::rewrite::pin_state(game, &state);
            let mut extra = vec![(transition, 0, 1), (after, 1, 1)];
            if position == 0 {
                extra.push((game.init.clone(), 0, 0));
            }
            state = state_in(&mut encoder, set, &extra)?;
            run.push((path[position], state.clone(), Player::from(set.turn)));
        }
        run.reverse();
        Some(run)
    })
}
