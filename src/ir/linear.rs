//! Linear normal forms: turning comparisons into `Σ cᵢ·xᵢ + k ⋈ 0` with integer,
//! coprime coefficients and a positive leading coefficient, so that equal predicates
//! get equal keys and only one of each complementary pair (`x < 3` / `x >= 3`) is
//! kept. Also lifts `if-then-else` out of terms, so every atom is a plain comparison.

use std::collections::BTreeMap;

use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, Signed, Zero};

use super::{Comparison, EnumTerm, Formula, Rational, Term, Time, VarId};

/// `Σ coefficient·variable + constant`.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct LinearExpr {
    pub coefficients: BTreeMap<(VarId, Time), Rational>,
    pub constant: Rational,
}

impl LinearExpr {
    pub fn constant(value: Rational) -> Self {
        LinearExpr { coefficients: BTreeMap::new(), constant: value }
    }

    fn add_scaled(&mut self, other: &LinearExpr, factor: &Rational) {
        for (key, value) in &other.coefficients {
            let entry = self.coefficients.entry(*key).or_insert_with(Rational::zero);
            *entry = entry.add(&value.mul(factor));
        }
        self.coefficients.retain(|_, value| !value.is_zero());
        self.constant = self.constant.add(&other.constant.mul(factor));
    }

    /// The linear form of an ite-free term; `None` if the term contains an ite.
    pub fn of_term(term: &Term) -> Option<LinearExpr> {
        match term {
            Term::Const(value) => Some(LinearExpr::constant(value.clone())),
            Term::Var(var, time) => {
                let mut out = LinearExpr::default();
                out.coefficients.insert((*var, *time), Rational::one());
                Some(out)
            }
            Term::Add(parts) => {
                let mut out = LinearExpr::default();
                for part in parts {
                    out.add_scaled(&LinearExpr::of_term(part)?, &Rational::one());
                }
                Some(out)
            }
            Term::Scale(factor, inner) => {
                let mut out = LinearExpr::default();
                out.add_scaled(&LinearExpr::of_term(inner)?, factor);
                Some(out)
            }
            Term::Ite(..) => None,
        }
    }

    /// `a - b`.
    pub fn difference(a: &LinearExpr, b: &LinearExpr) -> LinearExpr {
        let mut out = a.clone();
        out.add_scaled(b, &Rational::one().neg());
        out
    }

    fn negated(&self) -> LinearExpr {
        let mut out = LinearExpr::default();
        out.add_scaled(self, &Rational::one().neg());
        out
    }

    /// Back to an IR term.
    pub fn to_term(&self) -> Term {
        let mut parts: Vec<Term> = self
            .coefficients
            .iter()
            .map(|(&(var, time), factor)| {
                if factor.is_one() {
                    Term::Var(var, time)
                } else {
                    Term::Scale(factor.clone(), Box::new(Term::Var(var, time)))
                }
            })
            .collect();
        if !self.constant.is_zero() || parts.is_empty() {
            parts.push(Term::Const(self.constant.clone()));
        }
        if parts.len() == 1 {
            parts.remove(0)
        } else {
            Term::Add(parts)
        }
    }
}

/// The relation of a normalised atom `expr ⋈ 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Relation {
    Eq,
    Lt,
    Le,
}

/// A numeric atom in normal form: `expr ⋈ 0` with integer coprime coefficients and a
/// positive first coefficient.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NormalAtom {
    pub expr: LinearExpr,
    pub relation: Relation,
}

impl NormalAtom {
    /// `expr ⋈ 0` as an IR formula, written with the variables on the left and the
    /// constant on the right (`x - y <= 2`).
    pub fn to_formula(&self) -> Formula {
        let mut lhs = self.expr.clone();
        // Divide by the gcd of the variables' (integer) coefficients: `y < 5.5` not
        // `2 * y < 11`, `x - y < 0.5` not `2 * x - 2 * y < 1`, so that the variables
        // carry the smallest coefficients and the constant says the threshold.
        let gcd = lhs
            .coefficients
            .values()
            .filter_map(Rational::to_integer)
            .fold(num_bigint::BigInt::from(0), |gcd, coefficient| gcd.gcd(&coefficient));
        if gcd > num_bigint::BigInt::from(1) {
            if let Some(factor) = Rational::one().div(&Rational::from_integer(gcd)) {
                let mut scaled = LinearExpr::default();
                scaled.add_scaled(&lhs, &factor);
                lhs = scaled;
            }
        }
        let rhs = Term::Const(lhs.constant.neg());
        lhs.constant = Rational::zero();
        let comparison = match self.relation {
            Relation::Eq => Comparison::Eq,
            Relation::Lt => Comparison::Lt,
            Relation::Le => Comparison::Le,
        };
        Formula::Compare(comparison, lhs.to_term(), rhs)
    }
}

/// What a literal of a normal atom says about its linear part `Σ cᵢ·xᵢ` (the
/// expression without its constant).
#[derive(Debug, Clone, PartialEq, Eq)]
enum Bound {
    Upper { value: Rational, strict: bool },
    Lower { value: Rational, strict: bool },
    Point(Rational),
    NotPoint(Rational),
}

impl Bound {
    fn contains(&self, point: &Rational) -> bool {
        match self {
            Bound::Upper { value, strict } => point < value || (!strict && point == value),
            Bound::Lower { value, strict } => point > value || (!strict && point == value),
            Bound::Point(value) => point == value,
            Bound::NotPoint(value) => point != value,
        }
    }

    /// Whether every value inside `self` is inside `other` (over the reals; for
    /// integer expressions this is sufficient, not necessary).
    fn within(&self, other: &Bound) -> bool {
        match (self, other) {
            (Bound::Point(point), _) => other.contains(point),
            (Bound::Upper { value: a, strict: sa }, Bound::Upper { value: b, strict: sb }) => {
                a < b || (a == b && (*sa || !*sb))
            }
            (Bound::Lower { value: a, strict: sa }, Bound::Lower { value: b, strict: sb }) => {
                a > b || (a == b && (*sa || !*sb))
            }
            (Bound::Upper { value, strict }, Bound::NotPoint(point)) => point > value || (*strict && point == value),
            (Bound::Lower { value, strict }, Bound::NotPoint(point)) => point < value || (*strict && point == value),
            (Bound::NotPoint(a), Bound::NotPoint(b)) => a == b,
            _ => false,
        }
    }
}

impl NormalAtom {
    /// The atom (`positive`) or its negation as a bound on its linear part.
    fn bound(&self, positive: bool) -> Bound {
        let value = self.expr.constant.neg();
        match (self.relation, positive) {
            (Relation::Lt, true) => Bound::Upper { value, strict: true },
            (Relation::Lt, false) => Bound::Lower { value, strict: false },
            (Relation::Le, true) => Bound::Upper { value, strict: false },
            (Relation::Le, false) => Bound::Lower { value, strict: true },
            (Relation::Eq, true) => Bound::Point(value),
            (Relation::Eq, false) => Bound::NotPoint(value),
        }
    }

    /// Whether the literal (this atom when `positive`, else its negation) implies the
    /// literal `other`/`other_positive`, decided on the atoms alone: both must compare
    /// the same linear part (`x < 3` implies `x <= 5`; `x < 3` and `y < 5` are not
    /// compared). `false` means "not shown", not "does not imply".
    pub fn implies(&self, positive: bool, other: &NormalAtom, other_positive: bool) -> bool {
        // Normal forms have integer coefficients, so `x <= 1.5` is `2x - 3 <= 0`: the
        // linear parts may differ by a positive factor k, and a bound on one is the
        // bound times k on the other.
        if !self.expr.coefficients.keys().eq(other.expr.coefficients.keys()) {
            return false;
        }
        let (Some(mine), Some(theirs)) =
            (self.expr.coefficients.values().next(), other.expr.coefficients.values().next())
        else {
            return false;
        };
        let Some(factor) = theirs.div(mine) else { return false };
        if self
            .expr
            .coefficients
            .iter()
            .any(|(key, value)| other.expr.coefficients.get(key) != Some(&value.mul(&factor)))
        {
            return false;
        }
        let scaled = match self.bound(positive) {
            Bound::Upper { value, strict } => Bound::Upper { value: value.mul(&factor), strict },
            Bound::Lower { value, strict } => Bound::Lower { value: value.mul(&factor), strict },
            Bound::Point(value) => Bound::Point(value.mul(&factor)),
            Bound::NotPoint(value) => Bound::NotPoint(value.mul(&factor)),
        };
        scaled.within(&other.bound(other_positive))
    }
}

/// What a comparison means once normalised: an atom (and whether the comparison is
/// its negation), or a constant truth value (`2*x == 3` over integers is false).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Normalised {
    Atom { atom: NormalAtom, negated: bool },
    Constant(bool),
}

/// Normalises `a ⋈ b` over the variables' sorts (`integer` says which variables are
/// `int`): one normal atom per meaning, and whether the comparison is its negation.
/// `None` when the comparison has no variables (it is constant) or contains an ite.
///
/// Over the reals (or where any variable is not an integer) the atom is the
/// comparison scaled to coprime integer coefficients with a positive first
/// coefficient, strictness kept. Where every variable is an integer, more atoms mean
/// the same thing, and they are made one (issue 26: `mx <= 0` and `mx < 1` were two
/// predicates, each doubling the abstract states): `e < 0` is `e + 1 <= 0`, the
/// coefficients are divided by their gcd with the bound rounded down (an equality
/// whose constant the gcd does not divide is false), and `e <= 0` with a negative
/// first coefficient is the negation of `-e + 1 <= 0`. So over integers every atom is
/// `e <= 0` or `e == 0`.
pub fn normalise(comparison: Comparison, a: &Term, b: &Term, integer: &dyn Fn(VarId) -> bool) -> Option<Normalised> {
    let a = LinearExpr::of_term(a)?;
    let b = LinearExpr::of_term(b)?;
    // Every comparison becomes `e ⋈ 0` with ⋈ ∈ {=, <, <=}, possibly negated.
    let (expr, relation, negated) = match comparison {
        Comparison::Eq => (LinearExpr::difference(&a, &b), Relation::Eq, false),
        Comparison::Ne => (LinearExpr::difference(&a, &b), Relation::Eq, true),
        Comparison::Lt => (LinearExpr::difference(&a, &b), Relation::Lt, false),
        Comparison::Le => (LinearExpr::difference(&a, &b), Relation::Le, false),
        Comparison::Gt => (LinearExpr::difference(&b, &a), Relation::Lt, false),
        Comparison::Ge => (LinearExpr::difference(&b, &a), Relation::Le, false),
    };
    if expr.coefficients.is_empty() {
        return None;
    }
    let expr = scale_to_coprime_integers(&expr);
    if expr.coefficients.keys().all(|(var, _)| integer(*var)) {
        return Some(normalise_integer(expr, relation, negated));
    }
    let leading_negative = expr.coefficients.values().next().is_some_and(Rational::is_negative);
    if !leading_negative {
        return Some(Normalised::Atom { atom: NormalAtom { expr, relation }, negated });
    }
    // -e < 0 is e > 0, the negation of e <= 0; -e <= 0 is the negation of e < 0.
    let flipped = expr.negated();
    let (relation, negated) = match relation {
        Relation::Eq => (Relation::Eq, negated),
        Relation::Lt => (Relation::Le, !negated),
        Relation::Le => (Relation::Lt, !negated),
    };
    Some(Normalised::Atom { atom: NormalAtom { expr: flipped, relation }, negated })
}

/// The integer rules of [`normalise`] on `expr ⋈ 0`, whose coefficients and constant
/// are integers and whose variables are all `int`.
fn normalise_integer(expr: LinearExpr, relation: Relation, negated: bool) -> Normalised {
    let one = Rational::one();
    // `e < 0` holds exactly when `e + 1 <= 0`, e being an integer.
    let (mut expr, relation) = match relation {
        Relation::Lt => {
            let mut tightened = expr;
            tightened.constant = tightened.constant.add(&one);
            (tightened, Relation::Le)
        }
        other => (expr, other),
    };
    let gcd = expr.coefficients.values().fold(BigInt::zero(), |acc, value| acc.gcd(&value.numer()));
    let gcd = Rational::from_integer(if gcd.is_zero() { BigInt::one() } else { gcd.abs() });
    if !gcd.is_one() {
        // `g·t + k ⋈ 0` with t integral: `t + k/g = 0` needs g to divide k, and
        // `t <= -k/g` is `t <= floor(-k/g)`, i.e. `t + ceil(k/g) <= 0`.
        let quotient = expr.constant.div(&gcd).unwrap_or_else(Rational::zero);
        let constant = match relation {
            Relation::Eq if !quotient.is_integer() => return Normalised::Constant(negated),
            _ => Rational::from_integer(quotient.ceil()),
        };
        for value in expr.coefficients.values_mut() {
            *value = value.div(&gcd).unwrap_or_else(Rational::zero);
        }
        expr.constant = constant;
    }
    let leading_negative = expr.coefficients.values().next().is_some_and(Rational::is_negative);
    if !leading_negative {
        return Normalised::Atom { atom: NormalAtom { expr, relation }, negated };
    }
    let mut flipped = expr.negated();
    match relation {
        Relation::Eq => Normalised::Atom { atom: NormalAtom { expr: flipped, relation }, negated },
        // `e <= 0` is not `e >= 1`, that is not `-e + 1 <= 0`.
        _ => {
            flipped.constant = flipped.constant.add(&one);
            Normalised::Atom { atom: NormalAtom { expr: flipped, relation: Relation::Le }, negated: !negated }
        }
    }
}

/// Normalises `a ⋈ b` treating every variable as real: exact over any sort (the
/// integer rules only merge more atoms), for callers that do not know the sorts.
pub fn normalise_as_real(comparison: Comparison, a: &Term, b: &Term) -> Option<(NormalAtom, bool)> {
    match normalise(comparison, a, b, &|_| false)? {
        Normalised::Atom { atom, negated } => Some((atom, negated)),
        Normalised::Constant(_) => None,
    }
}

fn scale_to_coprime_integers(expr: &LinearExpr) -> LinearExpr {
    let values = expr.coefficients.values().chain(std::iter::once(&expr.constant));
    let lcm = values.clone().fold(BigInt::one(), |acc, value| acc.lcm(&value.denom()));
    let integers: Vec<BigInt> = values.map(|value| (value.numer() * &lcm) / value.denom()).collect();
    let gcd = integers.iter().fold(BigInt::zero(), |acc, value| acc.gcd(value));
    let divisor = if gcd.is_zero() { BigInt::one() } else { gcd.abs() };
    let factor = Rational::from_integer(lcm).div(&Rational::from_integer(divisor)).unwrap_or_else(Rational::one);
    let mut out = LinearExpr::default();
    out.add_scaled(expr, &factor);
    out
}

/// The variables and coefficients of a linear expression, without its constant.
type LinearPart = BTreeMap<(VarId, Time), Rational>;

/// A bound `e + c ⋈ 0` (⋈ `<` or `<=`) as the linear part `e`, with coprime integer
/// coefficients, the constant `c` and whether it is strict; `None` for any other
/// formula.
fn bound(formula: &Formula) -> Option<(LinearPart, Rational, bool)> {
    let Formula::Compare(comparison, a, b) = formula else { return None };
    let (a, b) = (LinearExpr::of_term(a)?, LinearExpr::of_term(b)?);
    let (expr, strict) = match comparison {
        Comparison::Lt => (LinearExpr::difference(&a, &b), true),
        Comparison::Le => (LinearExpr::difference(&a, &b), false),
        Comparison::Gt => (LinearExpr::difference(&b, &a), true),
        Comparison::Ge => (LinearExpr::difference(&b, &a), false),
        Comparison::Eq | Comparison::Ne => return None,
    };
    if expr.coefficients.is_empty() {
        return None;
    }
    // Integer coefficients, then divided by their (positive) gcd: `2x <= 4` and
    // `x <= 3` bound the same term.
    let expr = scale_to_coprime_integers(&expr);
    let gcd = expr.coefficients.values().fold(BigInt::zero(), |acc, value| acc.gcd(&value.numer()));
    let divisor = Rational::from_integer(if gcd.is_zero() { BigInt::one() } else { gcd.abs() });
    let coefficients: Option<LinearPart> =
        expr.coefficients.iter().map(|(key, value)| Some((*key, value.div(&divisor)?))).collect();
    Some((coefficients?, expr.constant.div(&divisor)?, strict))
}

/// `formula` with each conjunction's bounds on one linear term reduced to the
/// strongest (`x >= 0 && x >= 1 && … && x >= 99999` is `x >= 99999`) and each
/// disjunction's to the weakest: the same states, in time linear in the formula. A
/// spec written as one conjunction of 10^5 such atoms gave 10^5 initial predicates, and
/// the first abstraction alone took half a minute and 2 GB; every kept atom is written
/// as it was, where it was.
pub fn without_redundant_bounds(formula: Formula) -> Formula {
    match formula {
        Formula::And(parts) => Formula::and(strongest_bounds(parts, true)),
        Formula::Or(parts) => Formula::or(strongest_bounds(parts, false)),
        Formula::Not(inner) => Formula::Not(Box::new(without_redundant_bounds(*inner))),
        other => other,
    }
}

/// The parts of a conjunction (`conjunction`) or disjunction, each reduced by
/// [`without_redundant_bounds`], with only the strongest (weakest) bound on each term.
fn strongest_bounds(parts: Vec<Formula>, conjunction: bool) -> Vec<Formula> {
    let parts: Vec<Formula> = parts.into_iter().map(without_redundant_bounds).collect();
    // For each term, the position of the bound kept so far with its constant and
    // strictness. `e + c ⋈ 0` is stronger the larger `c`, and strict at an equal `c`.
    let mut kept: BTreeMap<LinearPart, (usize, Rational, bool)> = BTreeMap::new();
    let mut is_bound = vec![false; parts.len()];
    for (position, part) in parts.iter().enumerate() {
        let Some((key, constant, strict)) = bound(part) else { continue };
        is_bound[position] = true;
        let replace = match kept.get(&key) {
            None => true,
            Some((_, best, best_strict)) => {
                let stronger = constant > *best || (constant == *best && strict && !best_strict);
                let weaker = constant < *best || (constant == *best && !strict && *best_strict);
                if conjunction {
                    stronger
                } else {
                    weaker
                }
            }
        };
        if replace {
            kept.insert(key, (position, constant, strict));
        }
    }
    let keep: std::collections::BTreeSet<usize> = kept.values().map(|(position, _, _)| *position).collect();
    parts
        .into_iter()
        .enumerate()
        .filter(|(position, _)| !is_bound[*position] || keep.contains(position))
        .map(|(_, part)| part)
        .collect()
}

/// Replaces every `if-then-else` inside terms and formulas by Boolean structure, so
/// that every comparison compares ite-free terms.
pub fn lift_ite(formula: &Formula) -> Formula {
    match formula {
        Formula::Const(_) | Formula::BoolVar(..) | Formula::Turn(_) => formula.clone(),
        Formula::Not(inner) => lift_ite(inner).negate(),
        Formula::And(parts) => Formula::and(parts.iter().map(lift_ite)),
        Formula::Or(parts) => Formula::or(parts.iter().map(lift_ite)),
        Formula::Implies(a, b) => Formula::or([lift_ite(a).negate(), lift_ite(b)]),
        Formula::Iff(a, b) => Formula::Iff(Box::new(lift_ite(a)), Box::new(lift_ite(b))),
        Formula::Ite(c, a, b) => {
            let c = lift_ite(c);
            Formula::or([Formula::and([c.clone(), lift_ite(a)]), Formula::and([c.negate(), lift_ite(b)])])
        }
        Formula::Compare(op, a, b) => {
            for (term, is_left) in [(a, true), (b, false)] {
                if let Some((condition, then, els)) = first_ite(term) {
                    let rebuild = |branch: Term| {
                        let replaced = replace_first_ite(term, &branch);
                        if is_left {
                            Formula::Compare(*op, replaced, b.clone())
                        } else {
                            Formula::Compare(*op, a.clone(), replaced)
                        }
                    };
                    let ite = Formula::Ite(Box::new(condition), Box::new(rebuild(then)), Box::new(rebuild(els)));
                    return lift_ite(&ite);
                }
            }
            formula.clone()
        }
        Formula::EnumEq(a, b) => {
            for (term, is_left) in [(a, true), (b, false)] {
                if let EnumTerm::Ite(condition, then, els) = term {
                    let rebuild = |branch: &EnumTerm| {
                        if is_left {
                            Formula::EnumEq(branch.clone(), b.clone())
                        } else {
                            Formula::EnumEq(a.clone(), branch.clone())
                        }
                    };
                    let ite = Formula::Ite(condition.clone(), Box::new(rebuild(then)), Box::new(rebuild(els)));
                    return lift_ite(&ite);
                }
            }
            formula.clone()
        }
    }
}

fn first_ite(term: &Term) -> Option<(Formula, Term, Term)> {
    match term {
        Term::Ite(c, a, b) => Some(((**c).clone(), (**a).clone(), (**b).clone())),
        Term::Const(_) | Term::Var(..) => None,
        Term::Add(parts) => parts.iter().find_map(first_ite),
        Term::Scale(_, inner) => first_ite(inner),
    }
}

/// `term` with its first ite (in the order [`first_ite`] finds it) replaced.
fn replace_first_ite(term: &Term, replacement: &Term) -> Term {
    fn go(term: &Term, replacement: &Term, done: &mut bool) -> Term {
        if *done {
            return term.clone();
        }
        match term {
            Term::Ite(..) => {
                *done = true;
                replacement.clone()
            }
            Term::Const(_) | Term::Var(..) => term.clone(),
            Term::Add(parts) => Term::Add(parts.iter().map(|part| go(part, replacement, done)).collect()),
            Term::Scale(factor, inner) => Term::Scale(factor.clone(), Box::new(go(inner, replacement, done))),
        }
    }
    go(term, replacement, &mut false)
}

/// An interval of integers: `lo <= v <= hi`, a side `None` where unbounded.
#[derive(Debug, Clone, PartialEq, Eq)]
struct IntegerInterval {
    lo: Option<BigInt>,
    hi: Option<BigInt>,
}

impl IntegerInterval {
    const ALL: IntegerInterval = IntegerInterval { lo: None, hi: None };

    fn meet(&self, other: &IntegerInterval) -> IntegerInterval {
        let lo = match (&self.lo, &other.lo) {
            (Some(a), Some(b)) => Some(a.max(b).clone()),
            (a, b) => a.clone().or_else(|| b.clone()),
        };
        let hi = match (&self.hi, &other.hi) {
            (Some(a), Some(b)) => Some(a.min(b).clone()),
            (a, b) => a.clone().or_else(|| b.clone()),
        };
        IntegerInterval { lo, hi }
    }

    fn is_empty(&self) -> bool {
        matches!((&self.lo, &self.hi), (Some(lo), Some(hi)) if lo > hi)
    }

    fn to_formula(&self, var: VarId, time: Time) -> Formula {
        let at = |value: &BigInt| Term::Const(Rational::from_integer(value.clone()));
        let v = Term::Var(var, time);
        match (&self.lo, &self.hi) {
            (Some(lo), Some(hi)) if lo == hi => Formula::Compare(Comparison::Eq, v, at(lo)),
            (lo, hi) => Formula::and(
                lo.iter()
                    .map(|lo| Formula::Compare(Comparison::Ge, v.clone(), at(lo)))
                    .chain(hi.iter().map(|hi| Formula::Compare(Comparison::Le, v.clone(), at(hi)))),
            ),
        }
    }
}

/// The literal as an interval of the one integer variable it bounds (`3 * x - 1 < 7`
/// is `x <= 2`); `None` for any other literal (`x != 3` too: no interval).
fn integer_interval(literal: &Formula, integer: &dyn Fn(VarId) -> bool) -> Option<((VarId, Time), IntegerInterval)> {
    let (comparison, a, b) = match literal {
        Formula::Compare(comparison, a, b) => (*comparison, a, b),
        Formula::Not(inner) => match inner.as_ref() {
            Formula::Compare(comparison, a, b) => (comparison.negated(), a, b),
            _ => return None,
        },
        _ => return None,
    };
    let expr = LinearExpr::difference(&LinearExpr::of_term(a)?, &LinearExpr::of_term(b)?);
    let mut coefficients = expr.coefficients.iter();
    let (Some((&key, factor)), None) = (coefficients.next(), coefficients.next()) else { return None };
    if !integer(key.0) {
        return None;
    }
    // `factor·v + constant ⋈ 0`, so `v ⋈' -constant / factor`, flipped for a negative factor.
    let bound = expr.constant.neg().div(factor)?;
    let comparison = if factor.is_negative() {
        match comparison {
            Comparison::Lt => Comparison::Gt,
            Comparison::Le => Comparison::Ge,
            Comparison::Gt => Comparison::Lt,
            Comparison::Ge => Comparison::Le,
            other => other,
        }
    } else {
        comparison
    };
    let one = BigInt::one();
    let interval = match comparison {
        Comparison::Le => IntegerInterval { lo: None, hi: Some(bound.floor()) },
        Comparison::Lt => IntegerInterval { lo: None, hi: Some(bound.ceil() - &one) },
        Comparison::Ge => IntegerInterval { lo: Some(bound.ceil()), hi: None },
        Comparison::Gt => IntegerInterval { lo: Some(bound.floor() + &one), hi: None },
        Comparison::Eq => match bound.to_integer() {
            Some(value) => IntegerInterval { lo: Some(value.clone()), hi: Some(value) },
            None => IntegerInterval { lo: Some(one), hi: Some(BigInt::zero()) },
        },
        Comparison::Ne => return None,
    };
    Some((key, interval))
}

/// The conjuncts of a formula, nested conjunctions flattened.
fn conjuncts(formula: &Formula, out: &mut Vec<Formula>) {
    match formula {
        Formula::And(parts) => parts.iter().for_each(|part| conjuncts(part, out)),
        other => out.push(other.clone()),
    }
}

/// The same states, with every disjunction whose disjuncts differ only in bounds on one
/// integer variable written as the fewest intervals of it: `(1 <= x <= 3 && b) || (3 <=
/// x <= 5 && b)` is `b && 1 <= x <= 5`. A post-image found by model-based projection is
/// a disjunction of such cubes, one per model (the box game's knowledge of the hidden
/// column, an interval, came as up to w/2 overlapping pieces in an order that depended on
/// the models), so knowledge reached along two paths was written differently and was not
/// recognised as the same, and every solver call on it was larger. Conjunctions are
/// merged part by part and their repeated conjuncts dropped; anything else is kept as
/// it is. `integer` says which variables are `int`.
pub fn merged_integer_intervals(formula: &Formula, integer: &dyn Fn(VarId) -> bool) -> Formula {
    match formula {
        Formula::And(parts) => {
            // Bounds on one integer variable become one interval where the first of
            // them was (`x - -1 >= 0 && x - -1 <= 6` is `x >= -1 && x <= 5`).
            let mut out: Vec<Formula> = Vec::new();
            let mut bounds: Vec<((VarId, Time), IntegerInterval, usize)> = Vec::new();
            for part in parts {
                let mut merged = Vec::new();
                conjuncts(&merged_integer_intervals(part, integer), &mut merged);
                for conjunct in merged {
                    if let Some((key, interval)) = integer_interval(&conjunct, integer) {
                        match bounds.iter_mut().find(|(other, _, _)| *other == key) {
                            Some((_, kept, _)) => *kept = kept.meet(&interval),
                            None => {
                                bounds.push((key, interval, out.len()));
                                out.push(Formula::Const(true));
                            }
                        }
                    } else if !out.contains(&conjunct) {
                        out.push(conjunct);
                    }
                }
            }
            for ((var, time), interval, position) in bounds {
                out[position] =
                    if interval.is_empty() { Formula::Const(false) } else { interval.to_formula(var, time) };
            }
            Formula::and(out)
        }
        Formula::Or(disjuncts) => merged_disjunction(disjuncts, integer).unwrap_or_else(|| {
            Formula::or(disjuncts.iter().map(|disjunct| merged_integer_intervals(disjunct, integer)))
        }),
        other => other.clone(),
    }
}

/// [`merged_integer_intervals`] of a disjunction, or `None` where its disjuncts do not
/// share their other conjuncts or bound more than one variable.
fn merged_disjunction(disjuncts: &[Formula], integer: &dyn Fn(VarId) -> bool) -> Option<Formula> {
    let mut variable: Option<(VarId, Time)> = None;
    let mut rest: Option<Vec<Formula>> = None;
    let mut intervals: Vec<IntegerInterval> = Vec::new();
    for disjunct in disjuncts {
        let mut literals = Vec::new();
        conjuncts(disjunct, &mut literals);
        let mut others: Vec<Formula> = Vec::new();
        let mut interval = IntegerInterval::ALL;
        for literal in literals {
            match integer_interval(&literal, integer) {
                Some((key, bound)) if variable.is_none_or(|var| var == key) => {
                    variable = Some(key);
                    interval = interval.meet(&bound);
                }
                _ if !others.contains(&literal) => others.push(literal),
                _ => {}
            }
        }
        let same_rest = match &rest {
            None => true,
            Some(first) => first.len() == others.len() && others.iter().all(|other| first.contains(other)),
        };
        if !same_rest {
            return None;
        }
        rest.get_or_insert(others);
        if !interval.is_empty() {
            intervals.push(interval);
        }
    }
    let (var, time) = variable?;
    // Sorted by lower end (unbounded first), then merged where they overlap or touch.
    intervals.sort_by(|a, b| match (&a.lo, &b.lo) {
        (None, None) => std::cmp::Ordering::Equal,
        (None, Some(_)) => std::cmp::Ordering::Less,
        (Some(_), None) => std::cmp::Ordering::Greater,
        (Some(x), Some(y)) => x.cmp(y),
    });
    let mut merged: Vec<IntegerInterval> = Vec::new();
    for interval in intervals {
        if let Some(last) = merged.last_mut() {
            let touches = match (&last.hi, &interval.lo) {
                (None, _) | (_, None) => true,
                (Some(hi), Some(lo)) => lo <= &(hi + BigInt::one()),
            };
            if touches {
                last.hi = match (&last.hi, &interval.hi) {
                    (Some(a), Some(b)) => Some(a.max(b).clone()),
                    _ => None,
                };
                continue;
            }
        }
        merged.push(interval);
    }
    let pieces = Formula::or(merged.iter().map(|interval| interval.to_formula(var, time)));
    Some(Formula::and(rest.unwrap_or_default().into_iter().chain(std::iter::once(pieces))))
}

#[cfg(test)]
mod tests {
    /// A conjunction keeps its strongest bound on each term, a disjunction its weakest,
    /// written as they were; other atoms, and bounds on other terms, stay in place.
    #[test]
    fn redundant_bounds_leave_conjunctions_and_disjunctions() {
        use crate::ir::{Comparison, Formula, Term, VarId};
        let x = || Term::Var(VarId(0), Time::Current);
        let y = || Term::Var(VarId(1), Time::Current);
        let c = |n: i64| Term::Const(Rational::from_i64(n));
        let twice = |term: Term| Term::Scale(Rational::from_i64(2), Box::new(term));
        let cmp = |comparison, a: Term, b: Term| Formula::Compare(comparison, a, b);
        let parts = vec![
            cmp(Comparison::Ge, x(), c(0)),
            cmp(Comparison::Le, y(), c(1)),
            cmp(Comparison::Gt, twice(x()), c(6)),
            cmp(Comparison::Ge, x(), c(3)),
            cmp(Comparison::Eq, x(), c(7)),
            cmp(Comparison::Le, x(), c(9)),
        ];
        // x >= 0, 2x > 6 (x > 3) and x >= 3: x > 3 is the strongest lower bound.
        let kept = without_redundant_bounds(Formula::And(parts.clone()));
        let expected = [1, 2, 4, 5].map(|index| parts[index].clone());
        assert_eq!(kept, Formula::And(expected.to_vec()));
        // In a disjunction x >= 0 is the weakest.
        let kept = without_redundant_bounds(Formula::Or(parts.clone()));
        let expected = [0, 1, 4, 5].map(|index| parts[index].clone());
        assert_eq!(kept, Formula::Or(expected.to_vec()));
    }

    #[test]
    fn literal_implication_compares_bounds_on_the_same_linear_part() {
        use crate::ir::{Comparison, Term, VarId};
        let x = || Term::Var(VarId(0), Time::Current);
        let y = || Term::Var(VarId(1), Time::Current);
        let c = |n: i64, d: i64| Term::Const(Rational::from_i64(n).div(&Rational::from_i64(d)).unwrap());
        let atom = |comparison, lhs: Term, rhs: Term| {
            let (atom, negated) = normalise_as_real(comparison, &lhs, &rhs).unwrap();
            (atom, !negated)
        };
        let implies = |a: &(NormalAtom, bool), b: &(NormalAtom, bool)| a.0.implies(a.1, &b.0, b.1);
        let x_le_m3 = atom(Comparison::Le, x(), c(-3, 1));
        let x_le_m1 = atom(Comparison::Le, x(), c(-1, 1));
        let x_lt_m1 = atom(Comparison::Lt, x(), c(-1, 1));
        let x_ge_9 = atom(Comparison::Ge, x(), c(9, 1));
        let x_ge_10 = atom(Comparison::Ge, x(), c(10, 1));
        let x_gt_9 = atom(Comparison::Gt, x(), c(9, 1));
        let x_eq_m2 = atom(Comparison::Eq, x(), c(-2, 1));
        let x_ne_0 = atom(Comparison::Ne, x(), c(0, 1));
        let y_le_m3 = atom(Comparison::Le, y(), c(-3, 1));
        let half = atom(Comparison::Le, x(), c(3, 2));
        assert!(implies(&x_le_m3, &x_le_m1));
        assert!(!implies(&x_le_m1, &x_le_m3));
        assert!(implies(&x_lt_m1, &x_le_m1));
        assert!(!implies(&x_le_m1, &x_lt_m1));
        assert!(implies(&x_ge_10, &x_ge_9));
        assert!(implies(&x_gt_9, &x_ge_9));
        assert!(!implies(&x_ge_9, &x_gt_9));
        assert!(!implies(&x_ge_9, &x_ge_10));
        assert!(implies(&x_eq_m2, &x_le_m1));
        assert!(!implies(&x_eq_m2, &x_le_m3));
        assert!(implies(&x_le_m1, &x_ne_0));
        assert!(implies(&x_ge_9, &x_ne_0));
        assert!(!implies(&x_le_m3, &y_le_m3));
        assert!(implies(&x_le_m1, &half));
        assert!(implies(&atom(Comparison::Le, x(), c(-11, 2)), &x_le_m1));
        assert!(implies(&atom(Comparison::Lt, x(), c(-3, 2)), &x_le_m1));
        // The negation: !(x <= -1) is x > -1, which implies !(x <= -3).
        assert!(x_le_m1.0.implies(!x_le_m1.1, &x_le_m3.0, !x_le_m3.1));
    }

    use super::*;

    fn x() -> Term {
        Term::Var(VarId(0), Time::Current)
    }

    fn c(value: i64) -> Term {
        Term::Const(Rational::from_i64(value))
    }

    #[test]
    fn complementary_comparisons_share_one_atom() {
        let (lt, lt_negated) = normalise_as_real(Comparison::Lt, &x(), &c(3)).unwrap_or_else(|| panic!());
        let (ge, ge_negated) = normalise_as_real(Comparison::Ge, &x(), &c(3)).unwrap_or_else(|| panic!());
        assert_eq!(lt, ge);
        assert_ne!(lt_negated, ge_negated);
    }

    #[test]
    fn coefficients_become_coprime_integers() {
        // 2x <= 3 and x <= 1.5 are the same predicate.
        let twice = Term::Scale(Rational::from_i64(2), Box::new(x()));
        let a = normalise_as_real(Comparison::Le, &twice, &c(3));
        let b =
            normalise_as_real(Comparison::Le, &x(), &Term::Const("1.5".parse().unwrap_or_else(|_| Rational::zero())));
        assert_eq!(a, b);
        let (atom, _) = a.unwrap_or_else(|| panic!());
        assert_eq!(atom.expr.coefficients.values().next(), Some(&Rational::from_i64(2)));
        assert_eq!(atom.expr.constant, Rational::from_i64(-3));
    }

    fn y() -> Term {
        Term::Var(VarId(1), Time::Current)
    }

    fn scaled(factor: i64, term: Term) -> Term {
        Term::Scale(Rational::from_i64(factor), Box::new(term))
    }

    fn q(numer: i64, denom: i64) -> Term {
        Term::Const(Rational::from_i64(numer).div(&Rational::from_i64(denom)).unwrap_or_else(Rational::zero))
    }

    /// Both variables are `int`.
    fn all_int(_: VarId) -> bool {
        true
    }

    /// `x` (variable 0) is `int`, `y` (variable 1) is `real`.
    fn x_int(var: VarId) -> bool {
        var == VarId(0)
    }

    fn over(integer: &dyn Fn(VarId) -> bool, comparison: Comparison, a: Term, b: Term) -> Normalised {
        normalise(comparison, &a, &b, integer).unwrap_or_else(|| panic!("{comparison:?} has variables"))
    }

    /// The atom's normal form in psg syntax, `not ` before it when the comparison is
    /// its negation (variables 0 and 1 print as `x` and `y`).
    fn printed(normalised: &Normalised) -> String {
        let variable = |name: &str| crate::ir::Variable {
            name: name.to_string(),
            sort: crate::ir::Sort::Int,
            role: crate::ir::Role::Input,
            range: None,
        };
        let game = crate::ir::Game {
            name: "printing".to_string(),
            enums: Vec::new(),
            variables: vec![variable("x"), variable("y")],
            alphabet: Vec::new(),
            init: Formula::Const(true),
            system_guards: Vec::new(),
            system_updates: Vec::new(),
            environment: Vec::new(),
            sensors: Vec::new(),
            predicate_sensors: Vec::new(),
            specs: Vec::new(),
            objective: crate::ir::Objective::Safety,
            hints: Vec::new(),
        };
        match normalised {
            Normalised::Atom { atom, negated } => {
                format!("{}{}", if *negated { "not " } else { "" }, game.show(&atom.to_formula()))
            }
            Normalised::Constant(value) => value.to_string(),
        }
    }

    #[test]
    fn over_integers_a_strict_bound_is_the_next_weak_one() {
        // x < 1 is x <= 0, and x > -1 is x >= 0, the negation of x <= -1.
        assert_eq!(over(&all_int, Comparison::Lt, x(), c(1)), over(&all_int, Comparison::Le, x(), c(0)));
        assert_eq!(printed(&over(&all_int, Comparison::Lt, x(), c(1))), "x <= 0");
        assert_eq!(over(&all_int, Comparison::Gt, x(), c(-1)), over(&all_int, Comparison::Ge, x(), c(0)));
        assert_eq!(printed(&over(&all_int, Comparison::Gt, x(), c(-1))), "not x <= -1");
        // A fractional bound: x < 1.5 is x <= 1.
        assert_eq!(over(&all_int, Comparison::Lt, x(), q(3, 2)), over(&all_int, Comparison::Le, x(), c(1)));
    }

    #[test]
    fn over_integers_the_gcd_is_divided_out_and_the_bound_rounded_down() {
        // The example: 2*x - 2*y < 1 is x - y <= 0.
        let two_x_minus_two_y = Term::Add(vec![scaled(2, x()), scaled(-2, y())]);
        let strict = over(&all_int, Comparison::Lt, two_x_minus_two_y.clone(), c(1));
        assert_eq!(printed(&strict), "x - y <= 0");
        assert_eq!(strict, over(&all_int, Comparison::Le, Term::Add(vec![x(), scaled(-1, y())]), c(0)));
        // 2*x - 2*y <= 3 is x - y <= 1 (floor of 3/2), and 3*x <= -4 is x <= -2.
        assert_eq!(printed(&over(&all_int, Comparison::Le, two_x_minus_two_y.clone(), c(3))), "x - y <= 1");
        assert_eq!(printed(&over(&all_int, Comparison::Le, scaled(3, x()), c(-4))), "x <= -2");
        // An equality the gcd divides is divided; one it does not divide is false,
        // and its negation true.
        assert_eq!(printed(&over(&all_int, Comparison::Eq, two_x_minus_two_y.clone(), c(4))), "x - y == 2");
        assert_eq!(over(&all_int, Comparison::Eq, two_x_minus_two_y.clone(), c(3)), Normalised::Constant(false));
        assert_eq!(over(&all_int, Comparison::Ne, scaled(2, x()), c(3)), Normalised::Constant(true));
        // With rational coefficients, denominators are cleared first: x/2 < 1 is x <= 1.
        let half_x =
            Term::Scale(Rational::one().div(&Rational::from_i64(2)).unwrap_or_else(Rational::one), Box::new(x()));
        assert_eq!(printed(&over(&all_int, Comparison::Lt, half_x, c(1))), "x <= 1");
    }

    #[test]
    fn over_integers_a_negative_first_coefficient_gives_the_negated_complement() {
        // x >= 3 is not (x <= 2), the same predicate as x < 3; 3 <= x too.
        let at_least = over(&all_int, Comparison::Ge, x(), c(3));
        assert_eq!(printed(&at_least), "not x <= 2");
        let Normalised::Atom { atom: below, negated: false } = over(&all_int, Comparison::Lt, x(), c(3)) else {
            panic!("x < 3 is an atom")
        };
        assert_eq!(at_least, Normalised::Atom { atom: below, negated: true });
        assert_eq!(over(&all_int, Comparison::Le, c(3), x()), at_least);
        // y - x <= 2 is not (x - y <= -3); the equality -x + y == 1 is x - y == -1.
        let y_minus_x = Term::Add(vec![y(), scaled(-1, x())]);
        assert_eq!(printed(&over(&all_int, Comparison::Le, y_minus_x.clone(), c(2))), "not x - y <= -3");
        assert_eq!(printed(&over(&all_int, Comparison::Eq, y_minus_x, c(1))), "x - y == -1");
    }

    #[test]
    fn over_the_reals_strictness_is_kept() {
        // x < 1 and x <= 0 differ over the reals; 2*x < 1 is x < 0.5, scaled to 2*x - 1 < 0.
        let real = |_: VarId| false;
        assert_ne!(over(&real, Comparison::Lt, x(), c(1)), over(&real, Comparison::Le, x(), c(0)));
        assert_eq!(printed(&over(&real, Comparison::Lt, scaled(2, x()), c(1))), "x < 0.5");
        assert_eq!(printed(&over(&real, Comparison::Ge, x(), c(3))), "not x < 3");
        assert_eq!(
            printed(&over(&real, Comparison::Lt, Term::Add(vec![scaled(2, x()), scaled(-2, y())]), c(1))),
            "x - y < 0.5"
        );
        // The two-tank design: the coefficients' gcd goes into the threshold.
        assert_eq!(
            printed(&over(
                &real,
                Comparison::Lt,
                Term::Add(vec![scaled(82_810_000, x()), scaled(17_190_000, y())]),
                c(60_259_741)
            )),
            "8281 * x + 1719 * y < 6025.9741"
        );
        // An equality with any constant is an atom.
        assert!(matches!(over(&real, Comparison::Eq, scaled(2, x()), c(3)), Normalised::Atom { .. }));
    }

    #[test]
    fn mixed_integer_and_real_atoms_are_normalised_as_over_the_reals() {
        // x int, y real: x - y < 1 is not x - y <= 0 (x = 0, y = -0.5), so it stays
        // strict, as it does over the reals; over x alone the integer rules apply.
        let mixed = Term::Add(vec![x(), scaled(-1, y())]);
        let real = |_: VarId| false;
        assert_eq!(over(&x_int, Comparison::Lt, mixed.clone(), c(1)), over(&real, Comparison::Lt, mixed.clone(), c(1)));
        assert_ne!(over(&x_int, Comparison::Lt, mixed.clone(), c(1)), over(&x_int, Comparison::Le, mixed, c(0)));
        assert_eq!(over(&x_int, Comparison::Lt, x(), c(1)), over(&x_int, Comparison::Le, x(), c(0)));
        assert_ne!(over(&x_int, Comparison::Lt, y(), c(1)), over(&x_int, Comparison::Le, y(), c(0)));
    }

    #[test]
    fn a_normal_form_printed_and_normalised_again_is_itself() {
        let two_x_minus_two_y = Term::Add(vec![scaled(2, x()), scaled(-2, y())]);
        for integer in [&all_int as &dyn Fn(VarId) -> bool, &x_int, &|_| false] {
            for comparison in [Comparison::Lt, Comparison::Le, Comparison::Ge, Comparison::Eq] {
                for (lhs, rhs) in [(x(), q(3, 2)), (two_x_minus_two_y.clone(), c(3)), (scaled(-3, x()), c(7))] {
                    let Normalised::Atom { atom, .. } = over(integer, comparison, lhs, rhs) else { continue };
                    let Formula::Compare(again, a, b) = atom.to_formula() else { panic!("a comparison") };
                    assert_eq!(over(integer, again, a, b), Normalised::Atom { atom, negated: false });
                }
            }
        }
    }

    #[test]
    fn constant_comparisons_are_not_atoms() {
        assert!(normalise_as_real(Comparison::Le, &c(1), &c(2)).is_none());
    }

    #[test]
    fn ite_is_lifted_out_of_comparisons() {
        let term = Term::Ite(Box::new(Formula::BoolVar(VarId(1), Time::Current)), Box::new(x()), Box::new(c(0)));
        let lifted = lift_ite(&Formula::Compare(Comparison::Ge, term, c(2)));
        let mut has_ite = false;
        fn scan(f: &Formula, found: &mut bool) {
            match f {
                Formula::Ite(..) => *found = true,
                Formula::Compare(_, a, b) => {
                    *found |= matches!(a, Term::Ite(..)) || matches!(b, Term::Ite(..));
                }
                Formula::And(parts) | Formula::Or(parts) => parts.iter().for_each(|p| scan(p, found)),
                Formula::Not(inner) => scan(inner, found),
                _ => {}
            }
        }
        scan(&lifted, &mut has_ite);
        assert!(!has_ite, "{lifted:?}");
    }

    /// `merged_integer_intervals` keeps exactly the states: checked by evaluation on
    /// every x in a range around the bounds, for random unions of intervals with a
    /// shared conjunct, and on the shapes of the box game's knowledge.
    #[test]
    fn merged_integer_intervals_are_the_same_states_in_fewer_pieces() {
        use crate::ir::eval::Value;
        use crate::ir::eval::{eval_formula, Valuation};
        let x = VarId(0);
        let b = Formula::BoolVar(VarId(1), Time::Current);
        let integer = |var: VarId| var == x;
        let num = |v: i64| Term::Const(Rational::from_i64(v));
        let var = Term::Var(x, Time::Current);
        let holds = |formula: &Formula, value: i64, flag: bool| {
            let state = vec![Value::Num(Rational::from_i64(value)), Value::Bool(flag)];
            eval_formula(formula, &Valuation::current(&state, crate::ir::Player::System))
        };
        let same_states = |a: &Formula, b: &Formula| {
            for value in -20..30 {
                for flag in [false, true] {
                    assert_eq!(holds(a, value, flag), holds(b, value, flag), "{a:?} vs {b:?} at {value}");
                }
            }
        };
        let mut seed: u64 = 7;
        let mut next = |bound: u64| {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 33) % bound) as i64
        };
        for round in 0..300 {
            let count = 1 + next(5) as usize;
            let mut disjuncts = Vec::new();
            for _ in 0..count {
                let lo = next(20) - 10;
                let width = next(6);
                // Written in the shapes projections give: `!(x < lo)`, `2 * x <= ...`, `x - c`.
                let lower = match next(3) {
                    0 => Formula::Not(Box::new(Formula::Compare(Comparison::Lt, var.clone(), num(lo)))),
                    1 => Formula::Compare(
                        Comparison::Ge,
                        Term::Scale(Rational::from_i64(2), Box::new(var.clone())),
                        num(2 * lo - 1),
                    ),
                    _ => Formula::Compare(Comparison::Gt, Term::Add(vec![var.clone(), num(-3)]), num(lo - 4)),
                };
                let upper = Formula::Compare(Comparison::Le, var.clone(), num(lo + width));
                let mut parts = vec![lower, upper];
                if round % 2 == 0 {
                    parts.push(b.clone());
                }
                disjuncts.push(Formula::and(parts));
            }
            let formula = Formula::or(disjuncts);
            let merged = merged_integer_intervals(&formula, &integer);
            same_states(&formula, &merged);
            let pieces = |f: &Formula| -> usize {
                let mut out = Vec::new();
                conjuncts(f, &mut out);
                out.iter().map(|part| if let Formula::Or(parts) = part { parts.len() } else { 0 }).max().unwrap_or(0)
            };
            assert!(pieces(&merged) <= count, "{merged:?}");
        }
        // The box game's knowledge: [1, 3] or [3, 5] or [5, 7], with b in each and outside.
        let piece = |lo, hi| {
            Formula::and([
                Formula::Not(Box::new(Formula::Compare(Comparison::Lt, var.clone(), num(lo)))),
                Formula::Compare(Comparison::Le, var.clone(), num(hi)),
                b.clone(),
            ])
        };
        // `b && lo <= x <= hi`, as the merge writes it.
        let b_between = |lo, hi| {
            Formula::and([
                b.clone(),
                Formula::Compare(Comparison::Ge, var.clone(), num(lo)),
                Formula::Compare(Comparison::Le, var.clone(), num(hi)),
            ])
        };
        let knowledge = Formula::and([Formula::or([piece(3, 5), piece(1, 3), piece(5, 7)]), b.clone()]);
        let merged = merged_integer_intervals(&knowledge, &integer);
        assert_eq!(merged, b_between(1, 7));
        // Disjuncts that differ in another conjunct are left as they are.
        let different = Formula::or([
            piece(1, 3),
            Formula::and([Formula::Compare(Comparison::Le, var.clone(), num(9)), b.clone().negate()]),
        ]);
        let kept = merged_integer_intervals(&different, &integer);
        assert!(matches!(&kept, Formula::Or(parts) if parts.len() == 2), "{kept:?}");
        same_states(&different, &kept);
        // A gap stays a gap; a point fills it.
        let gap = Formula::or([piece(1, 2), piece(4, 5)]);
        let kept = merged_integer_intervals(&gap, &integer);
        assert!(
            matches!(&kept, Formula::And(parts) if parts.iter().any(|p| matches!(p, Formula::Or(pieces) if pieces.len() == 2))),
            "{kept:?}"
        );
        same_states(&gap, &kept);
        let gap = Formula::or([
            piece(1, 2),
            piece(4, 5),
            Formula::and([Formula::Compare(Comparison::Eq, var.clone(), num(3)), b.clone()]),
        ]);
        let merged = merged_integer_intervals(&gap, &integer);
        assert_eq!(merged, b_between(1, 5));
    }
}
