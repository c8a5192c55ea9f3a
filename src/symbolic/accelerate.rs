//! Acceleration of the reach attractor (docs/symbolic.md, "Acceleration"): where the
//! attractor's layers grow by a shift along a term (each round adds `x == k + 1` to
//! `0 <= x <= k`), one lemma adds all further shifts in one round, instead of one
//! layer per round forever. The idea is Heim and Dimitrova's ("Solving Infinite-State
//! Games via Acceleration", POPL 2024); this is psg's own, smaller form of it.
//!
//! - **Candidate.** A direction `t` (a linear term over the inputs) whose upper bounds
//!   `t <= c` in the system layers took three or more values, growing, over the last
//!   rounds. The candidate region generalises the last layers along it: each bound on
//!   `t` read as `true` (the layer with `t` unbounded above), cut to `t >= c₀` (`c₀`
//!   the least bound on `t` in the last layers, so that `t` is bounded below where it
//!   adds states) and to the safety region.
//! - **Lemma.** From every non-goal state the candidate adds (outside the attractor
//!   A), the system has an allowed letter whose move lands in A or in the candidate
//!   with `t` lowered by at least its decrease δₛ, and every environment move lands in
//!   A or in the candidate with `t` lowered by δₑ, with δₛ + δₑ = δ > 0 (δ the
//!   layers' shift per round, tried as (0, δ) and (δ, 0)): then every play the system
//!   plays so leaves the candidate's new states for A (or the goal) within finitely many
//!   moves, as `t >= c₀` there. Letters for which it fails keep their A-region (the
//!   candidate shrinks to the letters where it holds, until it holds everywhere or
//!   adds nothing). Each obligation is one z3 query over a state and one successor;
//!   the system's move is a substitution, as in the attractor.
//!
//! Nothing here is trusted: the accelerated layer goes into the certificate as a
//! ranking layer with the term, its bound and the decreases
//! ([`crate::certify::Accelerated`]), and the checker proves the same obligations
//! over whole states from the model alone.

use std::collections::BTreeMap;
use std::time::Instant;

use crate::ir::linear::LinearExpr;
use crate::ir::rewrite::{after_updates, shift_term_to_next, shift_to_next};
use crate::ir::{Comparison, Formula, Game, Rational, Term, Time, VarId};
use crate::smt::{Answer, Encoder, SmtFormula, SmtSolver};

use super::{past, time_left, Failure, Pieces, PHASE};

/// Layers looked back over for a growing bound.
const WINDOW: usize = 6;

/// Distinct values a bound must have taken in the window to count as growing.
const GROWTH_VALUES: usize = 3;

/// A linear term over current inputs, scaled so that its first coefficient is ±1:
/// `t <= c` and `2·t <= 2·c` are one direction.
type Direction = BTreeMap<VarId, Rational>;

/// An accelerated round: the attractor's new regions (per letter, the old ones
/// included) and the ranking that proves them.
#[derive(Debug, Clone, PartialEq)]
pub struct Lemma {
    /// The system's region per letter: `A ∨ candidate` where the lemma held.
    pub system: Vec<Formula>,
    /// The environment's region per letter.
    pub environment: Vec<Formula>,
    pub ranking: Acceleration,
}

/// How the states an accelerated round added reach the layers below: a ranking term,
/// bounded below there, that every move staying among them lowers.
#[derive(Debug, Clone, PartialEq)]
pub struct Acceleration {
    /// The ranking term `t`.
    pub term: Term,
    /// `t >= bound` on the states the lemma added.
    pub bound: Rational,
    /// How much `t` falls at least on a system (environment) move that stays in the
    /// new states.
    pub system_decrease: Rational,
    pub environment_decrease: Rational,
}

impl Acceleration {
    /// The bound as a formula, `t >= c`: the certificate's form.
    pub fn bound_formula(&self) -> Formula {
        Formula::Compare(Comparison::Ge, self.term.clone(), Term::Const(self.bound.clone()))
    }
}

/// The comparison `a op b`, where it holds (`positive`) or fails, as an upper bound
/// `t <= c` or `t < c` on a direction `t`: `None` for an equation, a disequation, a
/// constant, or a term with next-state variables or an `if`.
fn upper_bound(op: Comparison, a: &Term, b: &Term, positive: bool) -> Option<(Direction, Rational)> {
    let op = if positive { op } else { op.negated() };
    let linear = LinearExpr::difference(&LinearExpr::of_term(a)?, &LinearExpr::of_term(b)?);
    if linear.coefficients.is_empty() || linear.coefficients.keys().any(|(_, time)| *time != Time::Current) {
        return None;
    }
    // `L + k < 0` is `L < -k`; `L + k > 0` is `-L < k`.
    let sign = match op {
        Comparison::Lt | Comparison::Le => Rational::one(),
        Comparison::Gt | Comparison::Ge => Rational::one().neg(),
        Comparison::Eq | Comparison::Ne => return None,
    };
    let scale = linear.coefficients.values().next()?.abs();
    let direction: Direction = linear
        .coefficients
        .iter()
        .map(|(&(var, _), factor)| Some((var, factor.mul(&sign).div(&scale)?)))
        .collect::<Option<_>>()?;
    let bound = linear.constant.mul(&sign).neg().div(&scale)?;
    Some((direction, bound))
}

/// Calls `visit` on every comparison of `formula` with its polarity (true: it occurs
/// unnegated); comparisons under `<=>` and in the condition of an `if` have both and
/// are not visited (the branches of an `if` have the polarity of the `if`: a system
/// update's substitution leaves such `if`s in the layers).
fn comparisons(formula: &Formula, positive: bool, visit: &mut dyn FnMut(Comparison, &Term, &Term, bool)) {
    match formula {
        Formula::Not(inner) => comparisons(inner, !positive, visit),
        Formula::Ite(_, then, otherwise) => {
            comparisons(then, positive, visit);
            comparisons(otherwise, positive, visit);
        }
        Formula::And(parts) | Formula::Or(parts) => {
            for part in parts {
                comparisons(part, positive, visit);
            }
        }
        Formula::Implies(a, b) => {
            comparisons(a, !positive, visit);
            comparisons(b, positive, visit);
        }
        Formula::Compare(op, a, b) => visit(*op, a, b, positive),
        Formula::Const(_) | Formula::BoolVar(..) | Formula::Turn(_) | Formula::Iff(..) | Formula::EnumEq(..) => {}
    }
}

/// The largest bound on each direction in `regions` (one layer, all letters).
fn largest_bounds(regions: &[Formula]) -> BTreeMap<Direction, Rational> {
    let mut out: BTreeMap<Direction, Rational> = BTreeMap::new();
    for region in regions {
        comparisons(region, true, &mut |op, a, b, positive| {
            if let Some((direction, bound)) = upper_bound(op, a, b, positive) {
                let entry = out.entry(direction).or_insert_with(|| bound.clone());
                if bound > *entry {
                    *entry = bound;
                }
            }
        });
    }
    out
}

/// The least bound on `direction` in `regions`.
fn least_bound(regions: &[&[Formula]], direction: &Direction) -> Option<Rational> {
    let mut least: Option<Rational> = None;
    for region in regions.iter().flat_map(|regions| regions.iter()) {
        comparisons(region, true, &mut |op, a, b, positive| {
            if let Some((found, bound)) = upper_bound(op, a, b, positive) {
                if &found == direction && least.as_ref().is_none_or(|least| bound < *least) {
                    least = Some(bound);
                }
            }
        });
    }
    least
}

/// The directions whose largest bound grew over the last [`WINDOW`] system layers,
/// each with its smallest step (the shift per growth), in the directions' order.
fn growing(layers: &[Vec<Formula>]) -> Vec<(Direction, Rational)> {
    let window = &layers[layers.len().saturating_sub(WINDOW)..];
    let bounds: Vec<BTreeMap<Direction, Rational>> = window.iter().map(|layer| largest_bounds(layer)).collect();
    let Some(last) = bounds.last() else { return Vec::new() };
    let mut out = Vec::new();
    for (direction, latest) in last {
        let values: Vec<&Rational> = bounds.iter().filter_map(|layer| layer.get(direction)).collect();
        if values.windows(2).any(|pair| pair[1] < pair[0]) {
            continue;
        }
        let mut distinct: Vec<&Rational> = values.clone();
        distinct.dedup();
        if distinct.len() < GROWTH_VALUES || distinct.last() != Some(&latest) {
            continue;
        }
        let step = distinct.windows(2).map(|pair| pair[1].sub(pair[0])).min();
        if let Some(step) = step {
            out.push((direction.clone(), step));
        }
    }
    out
}

/// `formula` with every occurrence of a bound on `direction` made true (the bound
/// dropped): the region unbounded along it.
fn unbounded_along(formula: &Formula, direction: &Direction, positive: bool) -> Formula {
    let recurse = |inner: &Formula, positive: bool| unbounded_along(inner, direction, positive);
    match formula {
        Formula::Not(inner) => recurse(inner, !positive).negate(),
        Formula::And(parts) => Formula::and(parts.iter().map(|part| recurse(part, positive))),
        Formula::Or(parts) => Formula::or(parts.iter().map(|part| recurse(part, positive))),
        Formula::Implies(a, b) => Formula::Implies(Box::new(recurse(a, !positive)), Box::new(recurse(b, positive))),
        Formula::Ite(condition, then, otherwise) => {
            Formula::Ite(condition.clone(), Box::new(recurse(then, positive)), Box::new(recurse(otherwise, positive)))
        }
        Formula::Compare(op, a, b) => match upper_bound(*op, a, b, positive) {
            Some((found, _)) if &found == direction => Formula::Const(positive),
            _ => formula.clone(),
        },
        _ => formula.clone(),
    }
}

fn term_of(direction: &Direction) -> Term {
    Term::Add(
        direction
            .iter()
            .map(|(var, factor)| Term::Scale(factor.clone(), Box::new(Term::Var(*var, Time::Current))))
            .collect(),
    )
}

/// What the lemma is checked against: the game's pieces, the safety region W and the
/// attractor so far.
pub(super) struct Attracted<'a> {
    pub game: &'a Game,
    pub pieces: &'a Pieces,
    pub goal_system: &'a [Formula],
    pub goal_environment: &'a [Formula],
    pub safe_system: &'a [Formula],
    pub safe_environment: &'a [Formula],
    /// The attractor's last system layer and last environment layer, per letter.
    pub system: &'a [Formula],
    pub environment: &'a [Formula],
}

/// The directions a lemma failed for, with the number of system layers then: one is
/// tried again only once the layers have doubled, so that a direction whose lemma
/// never holds costs a logarithmic number of attempts, not one per round.
#[derive(Debug, Clone, Default)]
pub struct Tried {
    failed: BTreeMap<Direction, usize>,
}

/// A lemma for the attractor whose system layers so far are `layers`, if a growing
/// direction gives one; `None` when none does. In a fresh z3 context.
pub(super) fn lemma(
    attracted: &Attracted,
    layers: &[Vec<Formula>],
    tried: &mut Tried,
    deadline: Option<Instant>,
) -> Result<Option<Lemma>, Failure> {
    let candidates: Vec<(Direction, Rational)> = growing(layers)
        .into_iter()
        .filter(|(direction, _)| tried.failed.get(direction).is_none_or(|&then| layers.len() >= 2 * then))
        .collect();
    if candidates.is_empty() {
        return Ok(None);
    }
    crate::smt::in_fresh_context(|| {
        let mut encoder = Encoder::new(attracted.game);
        for (direction, step) in candidates {
            let Some(bound) = least_bound(&[attracted.system, attracted.environment], &direction) else { continue };
            let term = term_of(&direction);
            let from = Formula::Compare(Comparison::Ge, term.clone(), Term::Const(bound.clone()));
            let widen = |regions: &[Formula], safe: &[Formula]| -> Vec<Formula> {
                regions
                    .iter()
                    .zip(safe)
                    .map(|(region, safe)| {
                        let wider = Formula::and([unbounded_along(region, &direction, true), from.clone()]);
                        Formula::or([region.clone(), Formula::and([safe.clone(), wider])])
                    })
                    .collect()
            };
            let system = widen(attracted.system, attracted.safe_system);
            let environment = widen(attracted.environment, attracted.safe_environment);
            for (system_decrease, environment_decrease) in
                [(Rational::zero(), step.clone()), (step.clone(), Rational::zero())]
            {
                let mut lemma = Lemma {
                    system: system.clone(),
                    environment: environment.clone(),
                    ranking: Acceleration {
                        term: term.clone(),
                        bound: bound.clone(),
                        system_decrease,
                        environment_decrease,
                    },
                };
                if holds(attracted, &mut encoder, &mut lemma, deadline)? {
                    return Ok(Some(lemma));
                }
            }
            tried.failed.insert(direction, layers.len());
        }
        Ok(None)
    })
}

/// `t(after) <= t(before) - by`, where `before` is read from the next copy's name and
/// `after` from the current one: a system move's substitution then rewrites only the
/// successor's `t`, and encoding both copies as one reads `before` as the state.
fn lowered_after(term: &Term, by: &Rational) -> Formula {
    Formula::Compare(Comparison::Le, term.clone(), Term::Add(vec![shift_term_to_next(term), Term::Const(by.neg())]))
}

/// `t' <= t - by` over a state (current) and its successor (next).
fn lowered_next(term: &Term, by: &Rational) -> Formula {
    Formula::Compare(Comparison::Le, shift_term_to_next(term), Term::Add(vec![term.clone(), Term::Const(by.neg())]))
}

/// Whether the lemma holds, after shrinking it to the letters where it does: a
/// letter whose new states fail an obligation keeps the attractor's region, and the
/// others are checked again, until nothing changes. False when it then adds nothing.
fn holds(
    attracted: &Attracted,
    encoder: &mut Encoder,
    lemma: &mut Lemma,
    deadline: Option<Instant>,
) -> Result<bool, Failure> {
    let Attracted { game, pieces, goal_system, goal_environment, .. } = attracted;
    let letters = game.alphabet.len();
    let fresh = |region: &Formula, old: &Formula, goal: &Formula| {
        Formula::and([region.clone(), old.clone().negate(), goal.clone().negate()])
    };
    let satisfiable = |parts: &[SmtFormula]| -> Result<bool, Failure> {
        let solver = SmtSolver::new(PHASE, time_left(deadline));
        for part in parts {
            solver.assert(part);
        }
        // An obligation z3 cannot decide is not proved: the letter keeps its region
        // (only the deadline ends the round).
        match solver.check() {
            Answer::Unsat => Ok(false),
            Answer::Sat => Ok(true),
            Answer::Unknown(_) if past(deadline) => Err(Failure::TimeLimit("checking an acceleration lemma")),
            Answer::Unknown(_) => Ok(true),
        }
    };
    loop {
        let mut changed = false;
        // Environment states: every move into A, or into the new states with t lowered.
        for letter in 0..letters {
            if lemma.environment[letter] == attracted.environment[letter] {
                continue;
            }
            // The move keeps the output, so the successor is a system state of `letter`.
            let escape = Formula::and([
                pieces.moves[letter].clone(),
                Formula::or([
                    shift_to_next(&attracted.system[letter]),
                    Formula::and([
                        shift_to_next(&lemma.system[letter]),
                        lowered_next(&lemma.ranking.term, &lemma.ranking.environment_decrease),
                    ]),
                ])
                .negate(),
            ]);
            let state = fresh(&lemma.environment[letter], &attracted.environment[letter], &goal_environment[letter]);
            let parts =
                [encoder.domain(0), encoder.domain(1), encoder.formula(&state, 0, 0), encoder.formula(&escape, 0, 1)];
            if satisfiable(&parts)? {
                lemma.environment[letter] = attracted.environment[letter].clone();
                changed = true;
            }
        }
        // System states: some allowed letter into A, or into the new states with t lowered.
        for from in 0..letters {
            if lemma.system[from] == attracted.system[from] {
                continue;
            }
            let good = Formula::or((0..letters).map(|to| {
                let lands = Formula::or([
                    attracted.environment[to].clone(),
                    Formula::and([
                        lemma.environment[to].clone(),
                        lowered_after(&lemma.ranking.term, &lemma.ranking.system_decrease),
                    ]),
                ]);
                Formula::and([pieces.guards[from][to].clone(), after_updates(&lands, game.updates_of(to))])
            }));
            let state = fresh(&lemma.system[from], &attracted.system[from], &goal_system[from]);
            let parts = [encoder.domain(0), encoder.formula(&Formula::and([state, good.negate()]), 0, 0)];
            if satisfiable(&parts)? {
                lemma.system[from] = attracted.system[from].clone();
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    // The bound holds on the new states by construction (they are cut to `t >= c`);
    // the certificate checks it all the same.
    let mut adds = false;
    for letter in 0..letters {
        if lemma.system[letter] == attracted.system[letter] {
            continue;
        }
        let state = fresh(&lemma.system[letter], &attracted.system[letter], &Formula::Const(false));
        let parts = [encoder.domain(0), encoder.formula(&state, 0, 0)];
        if satisfiable(&parts)? {
            adds = true;
            break;
        }
    }
    Ok(adds)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x() -> Term {
        Term::Var(VarId(0), Time::Current)
    }

    fn constant(value: i64) -> Term {
        Term::Const(Rational::from_i64(value))
    }

    fn at_most(value: i64) -> Formula {
        Formula::Compare(Comparison::Le, x(), constant(value))
    }

    fn above(value: i64) -> Formula {
        Formula::Compare(Comparison::Gt, x(), constant(value))
    }

    #[test]
    fn bounds_are_read_as_upper_bounds_on_a_direction_with_their_polarity() {
        let (direction, bound) = upper_bound(Comparison::Le, &x(), &constant(3), true).expect("a bound");
        assert_eq!(direction, BTreeMap::from([(VarId(0), Rational::one())]));
        assert_eq!(bound, Rational::from_i64(3));
        // x > -2 is -x < 2; negated, x <= 3 is x > 3, that is -x < -3.
        let (direction, bound) = upper_bound(Comparison::Gt, &x(), &constant(-2), true).expect("a bound");
        assert_eq!(direction, BTreeMap::from([(VarId(0), Rational::one().neg())]));
        assert_eq!(bound, Rational::from_i64(2));
        let (_, bound) = upper_bound(Comparison::Le, &x(), &constant(3), false).expect("a bound");
        assert_eq!(bound, Rational::from_i64(-3));
        // 2x <= 6 is the direction x with bound 3.
        let doubled = Term::Scale(Rational::from_i64(2), Box::new(x()));
        assert_eq!(
            upper_bound(Comparison::Le, &doubled, &constant(6), true),
            upper_bound(Comparison::Le, &x(), &constant(3), true)
        );
        assert_eq!(upper_bound(Comparison::Eq, &x(), &constant(3), true), None);
    }

    #[test]
    fn a_bound_that_grows_over_the_layers_is_found_and_a_steady_one_is_not() {
        let layer = |k: i64| vec![Formula::and([above(-1), at_most(k)])];
        let layers: Vec<Vec<Formula>> = (0..5).map(layer).collect();
        let found = growing(&layers);
        assert_eq!(found, vec![(BTreeMap::from([(VarId(0), Rational::one())]), Rational::one())]);
        // Two values only, or a bound that shrank, are not growth.
        assert!(growing(&layers[..2]).is_empty());
        let shrinking: Vec<Vec<Formula>> = (0..5).rev().map(layer).collect();
        assert!(growing(&shrinking).is_empty());
    }

    #[test]
    fn dropping_the_bounds_on_a_direction_keeps_the_others() {
        let direction = BTreeMap::from([(VarId(0), Rational::one())]);
        let region = Formula::and([above(-1), at_most(4)]);
        assert_eq!(unbounded_along(&region, &direction, true), above(-1));
        // Under a negation the polarity turns: !(x <= 4) is x > 4, a bound on -x, which
        // stays; !(x > 4) is x <= 4, a bound on x, which goes.
        assert_eq!(unbounded_along(&at_most(4).negate(), &direction, true), at_most(4).negate());
        assert_eq!(unbounded_along(&above(4).negate(), &direction, true), Formula::Const(true));
        // The branches of an `if` (a system update's substitution) have its polarity;
        // its condition has both and stays.
        let flag = Formula::BoolVar(VarId(1), Time::Current);
        let branched = Formula::Ite(Box::new(at_most(0)), Box::new(at_most(3)), Box::new(flag.clone()));
        let dropped = Formula::Ite(Box::new(at_most(0)), Box::new(Formula::Const(true)), Box::new(flag));
        assert_eq!(unbounded_along(&branched, &direction, true), dropped);
        assert_eq!(largest_bounds(&[branched]).get(&direction), Some(&Rational::from_i64(3)));
    }
}
