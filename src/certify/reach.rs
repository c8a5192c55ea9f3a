//! The check of a reach game's certificate (`eventually φ`, docs/certificates.md,
//! "Reach goals"), from the model alone: the engine's attractor layers are read as
//! formulas and proved, never trusted.
//!
//! - *Ranking* (realizable): the controller is checked as for safety (its memory
//!   states are an inductive, safe invariant W containing the initial states); then
//!   layers L₀ … Lₖ with the initial states in Lₖ, L₀ in the goal, every layer in W,
//!   and from each non-goal state of Lᵢ not in Lᵢ₋₁ an allowed letter whose move lands
//!   in Lᵢ₋₁ (system turn) or every environment move landing there (environment turn).
//!   The system then wins: it follows the layers down to the goal (every state on the
//!   way in W, so safe), and from there the controller keeps it safe forever, as the
//!   controller may start in any of its memory states. Only for games where every
//!   input is observed always: the letter down the layers is chosen from the whole
//!   state. An *accelerated* layer (the symbolic engine's acceleration) may also be
//!   left into itself, with its ranking term lowered by the mover's decrease, the term
//!   bounded below on the layer's new states: the decreases add up to more than 0 over
//!   two moves, so a play leaves it after finitely many. All of these are
//!   quantifier-free queries ([`ranking_queries`]), so they are written as SMT-LIB too.
//! - *Trap* (unrealizable): layers B₀ … Bₘ from which the environment forces an unsafe
//!   state (from a safe state of Bᵢ not in Bᵢ₋₁: every allowed letter into Bᵢ₋₁, or
//!   some environment move into it), and a region T with an initial state in T or Bₘ,
//!   no safe goal state in T, every allowed letter from a safe system state of T into
//!   T or Bₘ, and some move from a safe environment state of T into T or Bₘ. The
//!   environment then wins: it keeps the play in T, which never meets the goal, unless
//!   the system escapes into Bₘ, from which it forces an unsafe state. "Some move"
//!   quantifies over the next state; z3 decides it (`smt/exists.rs`), not psg's
//!   projection.

use std::collections::BTreeMap;
use std::time::Duration;

use crate::ir::rewrite::{fold_turn, shift_term_to_next, shift_to_next};
use crate::ir::{Comparison, EnumTerm, Formula, Game, Player, Rational, Term, Time};
use crate::smt::{Answer, Encoder, Phase, SmtFormula, SmtSolver};

use super::controller::{describe, Expect, Obligations, Query};
use super::{Accelerated, Controller, Obligation, Rejection};

/// `region` read over the next copy, in a state of `turn` (whose turn the successor
/// has is known from the move).
fn next(region: &Formula, turn: Player) -> Formula {
    shift_to_next(&fold_turn(region, turn))
}

/// The copy of the successor by letter `letter` in a ranking's system query: copy 0 is
/// the state, 1 an environment successor, 2 + letter each letter's.
fn letter_copy(letter: usize) -> u32 {
    2 + letter as u32
}

/// The controller's invariant: the union of its memory states.
fn invariant(controller: &Controller<Formula>) -> Formula {
    Formula::or(controller.states.iter().map(|state| state.formula.clone()))
}

/// A ranking's letters are chosen from the whole state: it is a strategy only where
/// the system sees every input always (a hidden one would make it guess).
pub fn full_information(game: &Game) -> Result<(), Rejection> {
    let hidden: Vec<&str> = game
        .sensors
        .iter()
        .filter(|sensor| sensor.condition != Formula::Const(true))
        .map(|sensor| game.var(sensor.var).name.as_str())
        .collect();
    if hidden.is_empty() {
        return Ok(());
    }
    Err(Rejection::failed(
        Obligation::WellFormed,
        format!(
            "a ranking chooses letters from the whole state, and the system does not always see {}",
            hidden.join(", ")
        ),
    ))
}

/// An accelerated layer as the checker uses it: the ranking term, read from the
/// bound's comparison, and the two decreases.
struct Decrease<'a> {
    bound: &'a Formula,
    term: Term,
    system: Rational,
    environment: Rational,
}

/// A decrease as written in a certificate: a decimal (`1`, `0.5`) or a fraction (`1/3`).
fn rational(text: &str) -> Option<Rational> {
    match text.split_once('/') {
        Some((numer, denom)) => {
            let numer: Rational = numer.trim().parse().ok()?;
            let denom: Rational = denom.trim().parse().ok()?;
            numer.div(&denom)
        }
        None => text.trim().parse().ok(),
    }
}

/// Reads the accelerated layers, one per layer at most, each a layer above the first,
/// with a bound `a >= b` or `a > b` (the term `a - b`; `b <= a` and `b < a` alike) and
/// decreases that are not negative and not both zero: otherwise a play could stay in
/// the layer forever.
fn decreases<'a>(
    layers: &[Formula],
    accelerated: &'a [Accelerated<Formula>],
) -> Result<BTreeMap<usize, Decrease<'a>>, Rejection> {
    let mut out = BTreeMap::new();
    for (index, layer) in accelerated.iter().enumerate() {
        let refuse = |why: String| {
            Rejection::failed(
                Obligation::WellFormed,
                format!("accelerated layer {index} (layer {}): {why}", layer.layer),
            )
        };
        if layer.layer == 0 || layer.layer >= layers.len() {
            return Err(refuse(format!("there is no layer {} above the first ({} layers)", layer.layer, layers.len())));
        }
        let term = match &layer.bound {
            Formula::Compare(Comparison::Ge | Comparison::Gt, a, b)
            | Formula::Compare(Comparison::Le | Comparison::Lt, b, a) => {
                Term::Add(vec![a.clone(), Term::Scale(Rational::one().neg(), Box::new(b.clone()))])
            }
            _ => return Err(refuse("the bound is not a comparison `t >= c` or `t > c`".to_string())),
        };
        if reads_more_than_the_state(&layer.bound) {
            return Err(refuse(
                "the bound reads `turn` or a next state: its term must be over the state's variables".to_string(),
            ));
        }
        let (Some(system), Some(environment)) =
            (rational(&layer.system_decrease), rational(&layer.environment_decrease))
        else {
            return Err(refuse("a decrease is not a number".to_string()));
        };
        if system.is_negative() || environment.is_negative() || (system.is_zero() && environment.is_zero()) {
            return Err(refuse(format!(
                "the decreases ({system} for the system, {environment} for the environment) must not be negative, and not both 0"
            )));
        }
        if out.insert(layer.layer, Decrease { bound: &layer.bound, term, system, environment }).is_some() {
            return Err(refuse("the layer is accelerated twice".to_string()));
        }
    }
    Ok(out)
}

/// `t' <= t - by` over the state (current) and its successor (next).
fn lowered(term: &Term, by: &Rational) -> Formula {
    Formula::Compare(Comparison::Le, shift_term_to_next(term), Term::Add(vec![term.clone(), Term::Const(by.neg())]))
}

/// Whether `formula` reads `turn` or a next-state variable: a ranking term must be a
/// function of the state's variables, as its successor's is read by renaming them
/// (a `turn` in it would still read the state's turn).
fn reads_more_than_the_state(formula: &Formula) -> bool {
    let mut next = false;
    formula.for_each_var(&mut |_, time| next |= time == Time::Next);
    next || mentions_turn(formula)
}

fn mentions_turn(formula: &Formula) -> bool {
    match formula {
        Formula::Turn(_) => true,
        Formula::Const(_) | Formula::BoolVar(..) => false,
        Formula::Not(inner) => mentions_turn(inner),
        Formula::And(parts) | Formula::Or(parts) => parts.iter().any(mentions_turn),
        Formula::Implies(a, b) | Formula::Iff(a, b) => mentions_turn(a) || mentions_turn(b),
        Formula::Ite(c, a, b) => mentions_turn(c) || mentions_turn(a) || mentions_turn(b),
        Formula::Compare(_, a, b) => term_mentions_turn(a) || term_mentions_turn(b),
        Formula::EnumEq(a, b) => enum_mentions_turn(a) || enum_mentions_turn(b),
    }
}

fn term_mentions_turn(term: &Term) -> bool {
    match term {
        Term::Const(_) | Term::Var(..) => false,
        Term::Add(parts) => parts.iter().any(term_mentions_turn),
        Term::Scale(_, inner) => term_mentions_turn(inner),
        Term::Ite(c, a, b) => mentions_turn(c) || term_mentions_turn(a) || term_mentions_turn(b),
    }
}

fn enum_mentions_turn(term: &EnumTerm) -> bool {
    match term {
        EnumTerm::Value(..) | EnumTerm::Var(..) => false,
        EnumTerm::Ite(c, a, b) => mentions_turn(c) || enum_mentions_turn(a) || enum_mentions_turn(b),
    }
}

/// The queries of a ranking beside its controller's (see the module comment).
pub fn ranking_queries(
    game: &Game,
    controller: &Controller<Formula>,
    layers: &[Formula],
    accelerated: &[Accelerated<Formula>],
) -> Result<Vec<Query>, Rejection> {
    let goal = game
        .reach_goal()
        .cloned()
        .ok_or_else(|| Rejection::failed(Obligation::WellFormed, "the model has no reach goal"))?;
    full_information(game)?;
    let decreases = decreases(layers, accelerated)?;
    let query =
        |obligation, parts: Vec<(Formula, u32, u32)>| Query { obligation, parts, expect: Expect::Unsat, keys: None };
    let invariant = invariant(controller);
    let last = layers.last().cloned().unwrap_or(Formula::Const(false));
    let mut queries = vec![query(Obligation::RankInitial, vec![(game.init.clone(), 0, 0), (last.negate(), 0, 0)])];
    if let Some(first) = layers.first() {
        queries.push(query(Obligation::RankGoal, vec![(first.clone(), 0, 0), (goal.clone().negate(), 0, 0)]));
    }
    for (layer, region) in layers.iter().enumerate() {
        queries.push(query(
            Obligation::RankInside { layer },
            vec![(region.clone(), 0, 0), (invariant.clone().negate(), 0, 0)],
        ));
        if layer == 0 {
            continue;
        }
        let below = &layers[layer - 1];
        let fresh = [(region.clone(), 0, 0), (below.clone().negate(), 0, 0), (goal.clone().negate(), 0, 0)];
        let decrease = decreases.get(&layer);
        // Where a move must go from the layer's new states (the successor's turn
        // given): the layer below, or in an accelerated layer the layer itself with
        // the term lowered by the mover's decrease.
        let target = |turn: Player, by: &dyn Fn(&Decrease) -> Rational| match decrease {
            None => next(below, turn),
            Some(decrease) => Formula::or([
                next(below, turn),
                Formula::and([next(region, turn), lowered(&decrease.term, &by(decrease))]),
            ]),
        };
        if let Some(decrease) = decrease {
            let mut bounded = fresh.to_vec();
            bounded.push((decrease.bound.clone().negate(), 0, 0));
            queries.push(query(Obligation::RankBounded { layer }, bounded));
        }
        // Environment turn: a move that misses the layer below.
        let mut environment = fresh.to_vec();
        environment.push((Formula::Turn(Player::Environment), 0, 0));
        environment.push((game.environment_transition(), 0, 1));
        environment.push((target(Player::System, &|d| d.environment.clone()).negate(), 0, 1));
        queries.push(query(Obligation::RankDecreases { layer }, environment));
        // System turn: every letter either not allowed or its move missing the layer
        // below (each letter's successor in a copy of its own; the move is a function
        // of the state, so "some successor misses" is "the successor misses").
        let mut system = fresh.to_vec();
        system.push((Formula::Turn(Player::System), 0, 0));
        for letter in 0..game.alphabet.len() {
            let misses = Formula::and([
                game.system_transition(letter),
                game.invariant(Time::Next),
                target(Player::Environment, &|d| d.system.clone()).negate(),
            ]);
            system.push((Formula::or([game.system_guards[letter].clone().negate(), misses]), 0, letter_copy(letter)));
        }
        queries.push(query(Obligation::RankDecreases { layer }, system));
    }
    Ok(queries)
}

/// Checks a ranking; returns how many obligations it discharged (the controller's are
/// counted by its own check).
pub fn check_ranking(
    game: &Game,
    controller: &Controller<Formula>,
    layers: &[Formula],
    accelerated: &[Accelerated<Formula>],
    timeout: Option<Duration>,
) -> Result<usize, Rejection> {
    let queries = ranking_queries(game, controller, layers, accelerated)?;
    crate::smt::in_fresh_context(|| {
        let mut obligations = Obligations::new(game, timeout);
        obligations.discharge_all(&queries)?;
        Ok(queries.len())
    })
}

/// Checks a trap with its unsafe layers; returns how many obligations it discharged.
pub fn check_trap(
    game: &Game,
    region: &Formula,
    unsafe_layers: &[Formula],
    timeout: Option<Duration>,
) -> Result<usize, Rejection> {
    let goal = game
        .reach_goal()
        .cloned()
        .ok_or_else(|| Rejection::failed(Obligation::WellFormed, "the model has no reach goal"))?;
    let unsafe_states = game.unsafe_states();
    let escape = unsafe_layers.last().cloned().unwrap_or(Formula::Const(false));
    let kept = Formula::or([region.clone(), escape.clone()]);
    crate::smt::in_fresh_context(|| {
        let mut trap = Trap::new(game, timeout);
        trap.expect(Obligation::TrapInitial, &[(game.init.clone(), 0, 0), (kept.clone(), 0, 0)], None, Expect::Sat)?;
        let safe_in = |inside: &Formula, outside: &Formula| {
            vec![(inside.clone(), 0, 0), (outside.clone().negate(), 0, 0), (unsafe_states.clone().negate(), 0, 0)]
        };
        let mut avoids = vec![(region.clone(), 0, 0), (unsafe_states.clone().negate(), 0, 0)];
        avoids.push((goal.clone(), 0, 0));
        trap.expect(Obligation::TrapAvoidsGoal, &avoids, None, Expect::Unsat)?;
        check_unsafe_layers(&mut trap, unsafe_layers)?;
        // The trap, which may fall into the last unsafe layer.
        let mut system = safe_in(region, &escape);
        system.push((Formula::Turn(Player::System), 0, 0));
        for letter in 0..game.alphabet.len() {
            let mut leaves = system.clone();
            leaves.push((game.system_transition(letter), 0, 1));
            leaves.push((next(&kept, Player::Environment).negate(), 0, 1));
            let obligation = Obligation::TrapSystem { letter: game.letter_name(&game.alphabet[letter]) };
            trap.expect(obligation, &leaves, None, Expect::Unsat)?;
        }
        let mut environment = safe_in(region, &escape);
        environment.push((Formula::Turn(Player::Environment), 0, 0));
        let stays = Formula::and([game.environment_transition(), next(&kept, Player::System)]);
        trap.expect(Obligation::TrapEnvironment, &environment, Some(&stays), Expect::Unsat)?;
        Ok(trap.count)
    })
}

/// The environment's layers to the unsafe states, B₀ … Bₘ (B₋₁ is empty): from a safe
/// state of Bᵢ not in Bᵢ₋₁, every allowed letter (system) or some move (environment)
/// leads into Bᵢ₋₁. Shared by the reach trap and the Büchi and co-Büchi refutations.
pub(super) fn check_unsafe_layers(trap: &mut Trap<'_>, unsafe_layers: &[Formula]) -> Result<(), Rejection> {
    let game = trap.game;
    let unsafe_states = game.unsafe_states();
    for (layer, inside) in unsafe_layers.iter().enumerate() {
        let below = if layer == 0 { Formula::Const(false) } else { unsafe_layers[layer - 1].clone() };
        let safe_in =
            vec![(inside.clone(), 0, 0), (below.clone().negate(), 0, 0), (unsafe_states.clone().negate(), 0, 0)];
        let mut system = safe_in.clone();
        system.push((Formula::Turn(Player::System), 0, 0));
        for letter in 0..game.alphabet.len() {
            let mut leaves = system.clone();
            leaves.push((game.system_transition(letter), 0, 1));
            leaves.push((next(&below, Player::Environment).negate(), 0, 1));
            trap.expect(Obligation::UnsafeLayer { layer }, &leaves, None, Expect::Unsat)?;
        }
        let mut environment = safe_in;
        environment.push((Formula::Turn(Player::Environment), 0, 0));
        let stays = Formula::and([game.environment_transition(), next(&below, Player::System)]);
        trap.expect(Obligation::UnsafeLayer { layer }, &environment, Some(&stays), Expect::Unsat)?;
    }
    Ok(())
}

/// The trap's solver queries: each in a fresh solver, with the domains and range
/// invariants of copy 0 and of every copy the parts name.
pub(super) struct Trap<'g> {
    pub(super) game: &'g Game,
    encoder: Encoder<'g>,
    timeout: Option<Duration>,
    pub(super) count: usize,
}

impl<'g> Trap<'g> {
    pub(super) fn new(game: &'g Game, timeout: Option<Duration>) -> Self {
        Trap { game, encoder: Encoder::new(game), timeout, count: 0 }
    }

    /// Asks `parts` (and, when `no_move` is given, that no next state satisfies it
    /// with the state: `¬∃x'. no_move`, over copy 1), expecting `expect`.
    pub(super) fn expect(
        &mut self,
        obligation: Obligation,
        parts: &[(Formula, u32, u32)],
        no_move: Option<&Formula>,
        expect: Expect,
    ) -> Result<(), Rejection> {
        let solver = SmtSolver::new(Phase::Verification, self.timeout);
        let mut copies: Vec<u32> = parts.iter().flat_map(|(_, current, next)| [*current, *next]).collect();
        copies.push(0);
        if no_move.is_none() {
            copies.push(1);
        }
        copies.sort_unstable();
        copies.dedup();
        for copy in copies {
            solver.assert(&self.encoder.domain(copy));
            solver.assert(&self.encoder.formula(&self.game.invariant(Time::Current), copy, copy));
        }
        for (formula, current, next) in parts {
            solver.assert(&self.encoder.formula(formula, *current, *next));
        }
        if let Some(body) = no_move {
            let body = SmtFormula::and(&[self.encoder.domain(1), self.encoder.formula(body, 0, 1)]);
            let variables = self.encoder.variables(1);
            solver.assert(&SmtFormula::exists(&variables, &body).not());
        }
        self.count += 1;
        match (solver.check(), expect) {
            (Answer::Unsat, Expect::Unsat) | (Answer::Sat, Expect::Sat) => Ok(()),
            (Answer::Unknown(reason), _) => Err(Rejection::Unknown { obligation, reason }),
            (Answer::Unsat, Expect::Sat) => Err(Rejection::failed(obligation, "it has no state")),
            (Answer::Sat, Expect::Unsat) => {
                let state = match solver.model() {
                    Some(model) => describe(self.game, &mut self.encoder, &model, 0),
                    None => "a state z3 gave no model for".to_string(),
                };
                Err(Rejection::failed(obligation, format!("for example in the state {state}")))
            }
        }
    }
}
