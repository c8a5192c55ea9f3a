//! Successors found without the solver. Building the abstract game spends almost all
//! of its time enumerating post-images one bit vector per solver call, and a solver
//! call with its model costs far more than evaluating a transition. So from each
//! concrete transition the solver returns, this module tries nearby transitions: it
//! moves one group of numeric variables (those the transition ties together by
//! `a' == b + c` equalities) to the other side of each predicate or transition
//! boundary, and keeps a move when exact rational evaluation confirms it is a
//! transition from the source set. Every successor found this way is witnessed by a
//! concrete transition, so it is genuine; the solver enumeration, which goes on with
//! all of them blocked, remains the proof that none is missing.
//!
//! Candidates are screened in floating point and confirmed exactly, so rounding can
//! only make the search miss a successor (the solver then finds it), never invent one.

use std::collections::{BTreeMap, VecDeque};

use num_bigint::BigInt;
use num_traits::{ToPrimitive, Zero};

use super::{BitVector, FastSet, Predicates};
use crate::ir::eval::{eval_formula, Valuation, Value};
use crate::ir::linear::{lift_ite, LinearExpr};
use crate::ir::{Comparison, EnumTerm, Formula, Game, Player, Rational, Sort, Time, VarId};

/// A formula compiled for fast floating-point screening: every comparison is a linear
/// form over slots (`2·var + time`), constants are already floats.
#[derive(Debug, Clone)]
enum Screen {
    Const(bool),
    Bool(usize),
    Turn(Player),
    Not(Box<Screen>),
    And(Vec<Screen>),
    Or(Vec<Screen>),
    Iff(Box<Screen>, Box<Screen>),
    Compare(Comparison, Vec<(usize, f64)>, f64),
    /// Enum equality: each side a slot or a constant index.
    EnumEq(Result<usize, usize>, Result<usize, usize>),
}

fn slot(var: VarId, time: Time) -> usize {
    2 * var.0 + usize::from(time == Time::Next)
}

const TOLERANCE: f64 = 1e-9;

impl Screen {
    /// `None` when the formula has a shape the screen does not handle (then the
    /// search is off for this game).
    fn compile(formula: &Formula) -> Option<Screen> {
        Some(match formula {
            Formula::Const(value) => Screen::Const(*value),
            Formula::BoolVar(var, time) => Screen::Bool(slot(*var, *time)),
            Formula::Turn(player) => Screen::Turn(*player),
            Formula::Not(inner) => Screen::Not(Box::new(Screen::compile(inner)?)),
            Formula::And(parts) => Screen::And(parts.iter().map(Screen::compile).collect::<Option<_>>()?),
            Formula::Or(parts) => Screen::Or(parts.iter().map(Screen::compile).collect::<Option<_>>()?),
            Formula::Implies(a, b) => Screen::Or(vec![Screen::Not(Box::new(Screen::compile(a)?)), Screen::compile(b)?]),
            Formula::Iff(a, b) => Screen::Iff(Box::new(Screen::compile(a)?), Box::new(Screen::compile(b)?)),
            Formula::Compare(op, a, b) => {
                let expr = LinearExpr::difference(&LinearExpr::of_term(a)?, &LinearExpr::of_term(b)?);
                let coefficients: Option<Vec<(usize, f64)>> =
                    expr.coefficients.iter().map(|((var, time), c)| Some((slot(*var, *time), to_f64(c)?))).collect();
                Screen::Compare(*op, coefficients?, to_f64(&expr.constant)?)
            }
            Formula::EnumEq(a, b) => {
                let side = |term: &EnumTerm| match term {
                    EnumTerm::Value(_, index) => Some(Err(*index)),
                    EnumTerm::Var(var, time) => Some(Ok(slot(*var, *time))),
                    EnumTerm::Ite(..) => None,
                };
                Screen::EnumEq(side(a)?, side(b)?)
            }
            Formula::Ite(c, a, b) => {
                let c = Screen::compile(c)?;
                Screen::Or(vec![
                    Screen::And(vec![c.clone(), Screen::compile(a)?]),
                    Screen::And(vec![Screen::Not(Box::new(c)), Screen::compile(b)?]),
                ])
            }
        })
    }

    /// The value with slots read from `point` shifted by `shift` time steps (a
    /// predicate over the current state is read on the next state with shift 1).
    fn eval(&self, point: &[f64], shift: usize, turn: Player) -> bool {
        let read = |slot: usize| point.get(slot + shift).copied().unwrap_or(0.0);
        match self {
            Screen::Const(value) => *value,
            Screen::Bool(slot) => read(*slot) != 0.0,
            Screen::Turn(player) => *player == turn,
            Screen::Not(inner) => !inner.eval(point, shift, turn),
            Screen::And(parts) => parts.iter().all(|part| part.eval(point, shift, turn)),
            Screen::Or(parts) => parts.iter().any(|part| part.eval(point, shift, turn)),
            Screen::Iff(a, b) => a.eval(point, shift, turn) == b.eval(point, shift, turn),
            Screen::Compare(op, coefficients, constant) => {
                let value = coefficients.iter().fold(*constant, |sum, (slot, c)| sum + c * read(*slot));
                let value = if value.abs() < TOLERANCE { 0.0 } else { value };
                match op {
                    Comparison::Eq => value == 0.0,
                    Comparison::Ne => value != 0.0,
                    Comparison::Lt => value < 0.0,
                    Comparison::Le => value <= 0.0,
                    Comparison::Gt => value > 0.0,
                    Comparison::Ge => value >= 0.0,
                }
            }
            Screen::EnumEq(a, b) => {
                let side = |side: &Result<usize, usize>| match side {
                    Ok(slot) => read(*slot),
                    Err(index) => *index as f64,
                };
                side(a) == side(b)
            }
        }
    }
}

fn to_f64(value: &Rational) -> Option<f64> {
    let out = value.numer().to_f64()? / value.denom().to_f64()?;
    out.is_finite().then_some(out)
}

/// The closest rational with a small denominator (continued fractions), so that a
/// boundary computed in floating point lands exactly on `x = 7/2` rather than next to it.
fn rationalise(value: f64) -> Option<Rational> {
    if !value.is_finite() || value.abs() > 1e12 {
        return None;
    }
    let (mut h0, mut h1) = (BigInt::zero(), BigInt::from(1));
    let (mut k0, mut k1) = (BigInt::from(1), BigInt::zero());
    let mut rest = value;
    for _ in 0..24 {
        let whole = rest.floor();
        let a = BigInt::from(whole as i64);
        let h2 = &a * &h1 + &h0;
        let k2 = &a * &k1 + &k0;
        (h0, h1, k0, k1) = (h1, h2, k1, k2);
        let approx = h1.to_f64()? / k1.to_f64()?;
        if (approx - value).abs() <= TOLERANCE * value.abs().max(1.0) || k1 > BigInt::from(1_000_000) {
            break;
        }
        let fraction = rest - whole;
        if fraction.abs() < 1e-12 {
            break;
        }
        rest = 1.0 / fraction;
    }
    Rational::from_integer(h1).div(&Rational::from_integer(k1))
}

/// A concrete transition: current and next values of every variable.
#[derive(Debug, Clone)]
pub struct ConcreteTransition {
    pub current: Vec<Value>,
    pub next: Vec<Value>,
}

/// What the search knows about one game and predicate set.
pub struct NeighbourSearch {
    transition: Formula,
    /// The range invariants of the current state (the transition has those of the next).
    current_invariant: Formula,
    transition_screen: Screen,
    predicate_screens: Vec<Screen>,
    /// The comparisons of the transition and of the predicates (over both copies), as
    /// linear forms: their zeros are the boundaries worth crossing.
    boundaries: Vec<Vec<(usize, f64)>>,
    boundary_constants: Vec<f64>,
    /// Equalities `c·a - c·b + k == 0` of the transition: when one holds, moving `a`
    /// and `b` by the same amount keeps it.
    links: Vec<(usize, usize, Screen)>,
    /// Numeric slots, and whether each must stay an integer.
    numeric: Vec<(usize, bool)>,
    /// For each slot, whether it is an integer variable's.
    integer: Vec<bool>,
    /// For each variable, the predicates that read it.
    readers: Vec<Vec<usize>>,
    /// For each slot, the boundaries whose linear form reads it.
    crossing: Vec<Vec<usize>>,
    variables: usize,
}

impl NeighbourSearch {
    /// `None` when the game has constructs the screen does not compile.
    pub fn new(game: &Game, predicates: &Predicates) -> Option<Self> {
        let transition = lift_ite(&game.environment_transition());
        let transition_screen = Screen::compile(&transition)?;
        let predicate_screens: Vec<Screen> =
            predicates.list.iter().map(|p| Screen::compile(&lift_ite(&p.formula))).collect::<Option<_>>()?;
        let mut boundaries = Vec::new();
        let mut boundary_constants = Vec::new();
        let mut links = Vec::new();
        let mut add = |expr: &LinearExpr, shift: usize, op: Comparison| {
            let mut coefficients = Vec::new();
            for ((var, time), c) in &expr.coefficients {
                coefficients.push((slot(*var, *time) + shift, to_f64(c)?));
            }
            if op == Comparison::Eq && shift == 0 {
                if let [(a, ca), (b, cb)] = coefficients[..] {
                    if ca == -cb {
                        let screen = Screen::Compare(Comparison::Eq, coefficients.clone(), to_f64(&expr.constant)?);
                        links.push((a, b, screen));
                    }
                }
            }
            boundary_constants.push(to_f64(&expr.constant)?);
            boundaries.push(coefficients);
            Some(())
        };
        for atom in super::predicates::atoms_of(&transition) {
            if let Formula::Compare(op, a, b) = &atom {
                add(&LinearExpr::difference(&LinearExpr::of_term(a)?, &LinearExpr::of_term(b)?), 0, *op)?;
            }
        }
        for predicate in &predicates.list {
            for atom in super::predicates::atoms_of(&predicate.formula) {
                if let Formula::Compare(op, a, b) = &atom {
                    let expr = LinearExpr::difference(&LinearExpr::of_term(a)?, &LinearExpr::of_term(b)?);
                    add(&expr, 0, *op)?;
                    add(&expr, 1, *op)?;
                }
            }
        }
        let mut numeric = Vec::new();
        for (index, variable) in game.variables.iter().enumerate() {
            let integer = match variable.sort {
                Sort::Real => false,
                Sort::Int => true,
                Sort::Bool | Sort::Enum(_) => continue,
            };
            numeric.push((slot(VarId(index), Time::Current), integer));
            numeric.push((slot(VarId(index), Time::Next), integer));
        }
        let mut integer = vec![false; 2 * game.variables.len()];
        for (slot, is_integer) in &numeric {
            integer[*slot] = *is_integer;
        }
        let mut readers = vec![Vec::new(); game.variables.len()];
        for (index, predicate) in predicates.list.iter().enumerate() {
            for var in &predicate.vars {
                readers[var.0].push(index);
            }
        }
        let mut crossing = vec![Vec::new(); 2 * game.variables.len()];
        for (index, coefficients) in boundaries.iter().enumerate() {
            for (slot, _) in coefficients {
                crossing[*slot].push(index);
            }
        }
        Some(NeighbourSearch {
            integer,
            readers,
            crossing,
            transition,
            current_invariant: game.invariant(Time::Current),
            transition_screen,
            predicate_screens,
            boundaries,
            boundary_constants,
            links,
            numeric,
            variables: game.variables.len(),
        })
    }

    fn point(&self, transition: &ConcreteTransition) -> Option<Vec<f64>> {
        let mut out = vec![0.0; 2 * self.variables];
        for (time, values) in [transition.current.iter(), transition.next.iter()].into_iter().enumerate() {
            for (var, value) in values.enumerate() {
                out[2 * var + time] = match value {
                    Value::Bool(b) => f64::from(u8::from(*b)),
                    Value::Enum(index) => *index as f64,
                    Value::Num(n) => to_f64(n)?,
                };
            }
        }
        Some(out)
    }

    /// `bits` (the predicates on one copy of `point`'s state) updated for a move of
    /// `group`: only the predicates that read a moved variable are evaluated again.
    fn screen_bits(&self, bits: &BitVector, point: &[f64], group: &[usize], shift: usize, out: &mut BitVector) {
        let turn = if shift == 0 { Player::Environment } else { Player::System };
        out.clone_from(bits);
        for slot in group.iter().filter(|slot| *slot % 2 == shift) {
            for &index in &self.readers[slot / 2] {
                out.set(index, self.predicate_screens[index].eval(point, shift, turn));
            }
        }
    }

    fn exact_bits(predicates: &Predicates, state: &[Value], turn: Player) -> BitVector {
        let valuation = Valuation::current(state, turn);
        let bits: Vec<bool> = predicates.list.iter().map(|p| eval_formula(&p.formula, &valuation)).collect();
        BitVector::from_bits(&bits)
    }

    /// Groups of numeric slots that must move together at `point`.
    fn groups(&self, point: &[f64]) -> Vec<Vec<usize>> {
        let mut parent: Vec<usize> = (0..point.len()).collect();
        fn find(parent: &mut [usize], slot: usize) -> usize {
            let mut root = slot;
            while parent[root] != root {
                root = parent[root];
            }
            parent[slot] = root;
            root
        }
        for (a, b, screen) in &self.links {
            if screen.eval(point, 0, Player::Environment) {
                let (ra, rb) = (find(&mut parent, *a), find(&mut parent, *b));
                parent[ra.max(rb)] = ra.min(rb);
            }
        }
        let mut groups: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        for (slot, _) in &self.numeric {
            let root = find(&mut parent, *slot);
            groups.entry(root).or_default().push(*slot);
        }
        // Also a variable's current and next value together, with their groups: a
        // move `y' in [y + 1, y + 1.5]` is kept by shifting both, which reaches the
        // successors of the other source bit vectors of a knowledge set.
        let mut out: Vec<Vec<usize>> = groups.values().cloned().collect();
        for (slot, _) in self.numeric.iter().filter(|(slot, _)| slot % 2 == 0) {
            let (now, next) = (find(&mut parent, *slot), find(&mut parent, slot + 1));
            if now != next {
                let mut both: Vec<usize> = groups[&now].iter().chain(&groups[&next]).copied().collect();
                both.sort_unstable();
                if !out.contains(&both) {
                    out.push(both);
                }
            }
        }
        out
    }

    /// The shifts of a group that put some boundary at zero, with the points between
    /// and beyond them: one candidate in each region along the group's line.
    fn shifts(&self, point: &[f64], group: &[usize], integer: bool) -> Vec<f64> {
        let mut boundaries: Vec<usize> = group.iter().flat_map(|slot| self.crossing[*slot].iter().copied()).collect();
        boundaries.sort_unstable();
        boundaries.dedup();
        let mut zeros = Vec::new();
        for index in boundaries {
            let coefficients = &self.boundaries[index];
            let rate: f64 = coefficients.iter().filter(|(slot, _)| group.contains(slot)).map(|(_, c)| c).sum();
            if rate.abs() < TOLERANCE {
                continue;
            }
            let value =
                coefficients.iter().fold(self.boundary_constants[index], |sum, (slot, c)| sum + c * point[*slot]);
            zeros.push(-value / rate);
        }
        zeros.sort_by(f64::total_cmp);
        zeros.dedup_by(|a, b| (*a - *b).abs() < TOLERANCE);
        let mut out = Vec::new();
        if let (Some(first), Some(last)) = (zeros.first(), zeros.last()) {
            out.push(first - 1.0);
            out.push(last + 1.0);
        }
        for pair in zeros.windows(2) {
            out.push((pair[0] + pair[1]) / 2.0);
        }
        out.extend(zeros.iter().copied());
        if integer {
            let rounded: Vec<f64> = out.iter().flat_map(|shift| [shift.floor(), shift.ceil()]).collect();
            out = rounded;
        }
        out.retain(|shift| shift.abs() > TOLERANCE);
        out.sort_by(f64::total_cmp);
        out.dedup_by(|a, b| (*a - *b).abs() < TOLERANCE);
        out
    }

    /// Successor bit vectors (not yet in `known`) of transitions near `seed` whose
    /// source bit vector is in `sources`. Each returned vector is added to `known`;
    /// `tried` remembers which candidates were already checked exactly, and `budget`
    /// bounds how many exact checks this call makes.
    pub fn search(
        &self,
        predicates: &Predicates,
        seed: ConcreteTransition,
        sources: &FastSet<BitVector>,
        known: &mut FastSet<BitVector>,
        tried: &mut FastSet<BitVector>,
        budget: usize,
    ) -> Vec<BitVector> {
        let mut found = Vec::new();
        let mut queue = VecDeque::new();
        if let Some(point) = self.point(&seed) {
            let current_bits = Self::exact_bits(predicates, &seed.current, Player::Environment);
            let next_bits = Self::exact_bits(predicates, &seed.next, Player::System);
            queue.push_back((seed, point, current_bits, next_bits));
        }
        let mut exact_checks = 0;
        let mut moved_next = BitVector::new(0);
        let mut moved_current = BitVector::new(0);
        while let Some((transition, mut point, current_bits, next_bits)) = queue.pop_front() {
            for group in self.groups(&point) {
                // Only next-state variables decide the successor's bit vector, and only
                // those some predicate reads: moving an input nothing reads changes no
                // bit (10,000 of them made each search quadratic).
                if group.iter().all(|slot| slot % 2 == 0 || self.readers[slot / 2].is_empty()) {
                    continue;
                }
                let integer = group.iter().any(|slot| self.integer[*slot]);
                let moves_current = group.iter().any(|slot| slot % 2 == 0);
                for shift in self.shifts(&point, &group, integer) {
                    if exact_checks >= budget {
                        return found;
                    }
                    let original: Vec<f64> = group.iter().map(|slot| point[*slot]).collect();
                    for slot in &group {
                        point[*slot] += shift;
                    }
                    self.screen_bits(&next_bits, &point, &group, 1, &mut moved_next);
                    let promising = !known.contains(&moved_next)
                        && !tried.contains(&moved_next)
                        && (!moves_current || {
                            self.screen_bits(&current_bits, &point, &group, 0, &mut moved_current);
                            sources.contains(&moved_current)
                        })
                        && self.transition_screen.eval(&point, 0, Player::Environment);
                    for (slot, value) in group.iter().zip(original) {
                        point[*slot] = value;
                    }
                    if !promising {
                        continue;
                    }
                    exact_checks += 1;
                    tried.insert(moved_next.clone());
                    let Some(exact) = self.shifted(&transition, &group, shift) else { continue };
                    let valuation = Valuation::new(&exact.current, &exact.next, Player::Environment);
                    if !eval_formula(&self.transition, &valuation)
                        || (moves_current && !eval_formula(&self.current_invariant, &valuation))
                    {
                        continue;
                    }
                    let exact_current = Self::exact_bits(predicates, &exact.current, Player::Environment);
                    if moves_current && !sources.contains(&exact_current) {
                        continue;
                    }
                    let bits = Self::exact_bits(predicates, &exact.next, Player::System);
                    if known.insert(bits.clone()) {
                        found.push(bits.clone());
                        if let Some(point) = self.point(&exact) {
                            queue.push_back((exact, point, exact_current, bits));
                        }
                    }
                }
            }
        }
        found
    }

    fn shifted(&self, transition: &ConcreteTransition, group: &[usize], shift: f64) -> Option<ConcreteTransition> {
        let shift = rationalise(shift)?;
        let mut out = transition.clone();
        for slot in group {
            let values = if slot % 2 == 0 { &mut out.current } else { &mut out.next };
            if let Some(Value::Num(value)) = values.get_mut(slot / 2) {
                *value = value.add(&shift);
            }
        }
        Some(out)
    }
}
