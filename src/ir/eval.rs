//! Exact evaluation of IR formulas and terms on one concrete valuation (current and
//! next values of every variable, plus the turn). It owns no search: the explicit-state
//! solver (`crate::explicit`) and tests use it to ask "does this formula hold here?"
//! with exact rational arithmetic, so the brute-force oracle never rounds.

use super::{EnumTerm, Formula, Player, Rational, Term, Time, VarId};

/// The value of one variable in one state.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Value {
    Bool(bool),
    /// Ints and reals alike: an int is a real whose value is an integer.
    Num(Rational),
    /// The index of the value in its enum's value list.
    Enum(usize),
}

/// Values for the current and next copies of each variable (indexed by [`VarId`]) and
/// the current turn. It borrows the value vectors because the solver evaluates many
/// formulas on the same states and should not copy big integers for each one. A
/// formula without primes may be given an empty (or any) `next`.
#[derive(Debug, Clone, Copy)]
pub struct Valuation<'a> {
    pub current: &'a [Value],
    pub next: &'a [Value],
    pub turn: Player,
}

impl<'a> Valuation<'a> {
    pub fn new(current: &'a [Value], next: &'a [Value], turn: Player) -> Self {
        Valuation { current, next, turn }
    }

    /// A valuation of the current state only.
    pub fn current(current: &'a [Value], turn: Player) -> Self {
        Valuation { current, next: &[], turn }
    }

    fn get(&self, var: VarId, time: Time) -> Option<&'a Value> {
        match time {
            Time::Current => self.current.get(var.0),
            Time::Next => self.next.get(var.0),
        }
    }
}

// The checker guarantees that the IR is well sorted, so a missing or ill-sorted value
// is a bug of the caller, not of the model. Debug builds stop on it; release builds
// fall back to `false` / 0 / the first enum value rather than crash a long run.
fn missing(var: VarId, time: Time) {
    debug_assert!(false, "valuation has no value of the right sort for variable {} ({time:?})", var.0);
}

/// Whether `formula` holds in `valuation`.
pub fn eval_formula(formula: &Formula, valuation: &Valuation) -> bool {
    match formula {
        Formula::Const(value) => *value,
        Formula::BoolVar(var, time) => match valuation.get(*var, *time) {
            Some(Value::Bool(value)) => *value,
            _ => {
                missing(*var, *time);
                false
            }
        },
        Formula::Turn(player) => valuation.turn == *player,
        Formula::Not(inner) => !eval_formula(inner, valuation),
        Formula::And(parts) => parts.iter().all(|part| eval_formula(part, valuation)),
        Formula::Or(parts) => parts.iter().any(|part| eval_formula(part, valuation)),
        Formula::Implies(a, b) => !eval_formula(a, valuation) || eval_formula(b, valuation),
        Formula::Iff(a, b) => eval_formula(a, valuation) == eval_formula(b, valuation),
        Formula::Compare(op, a, b) => {
            let (a, b) = (eval_term(a, valuation), eval_term(b, valuation));
            op.holds(&a, &b)
        }
        // The checker rejects comparisons across enums (E0130), so equal indices mean
        // equal values.
        Formula::EnumEq(a, b) => eval_enum_term(a, valuation) == eval_enum_term(b, valuation),
        Formula::Ite(c, a, b) => {
            if eval_formula(c, valuation) {
                eval_formula(a, valuation)
            } else {
                eval_formula(b, valuation)
            }
        }
    }
}

/// The exact value of a numeric term.
pub fn eval_term(term: &Term, valuation: &Valuation) -> Rational {
    match term {
        Term::Const(value) => value.clone(),
        Term::Var(var, time) => match valuation.get(*var, *time) {
            Some(Value::Num(value)) => value.clone(),
            _ => {
                missing(*var, *time);
                Rational::zero()
            }
        },
        Term::Add(parts) => parts.iter().fold(Rational::zero(), |sum, part| sum.add(&eval_term(part, valuation))),
        Term::Scale(factor, inner) => factor.mul(&eval_term(inner, valuation)),
        Term::Ite(c, a, b) => {
            if eval_formula(c, valuation) {
                eval_term(a, valuation)
            } else {
                eval_term(b, valuation)
            }
        }
    }
}

/// The index (in its enum) of the value of an enum term.
pub fn eval_enum_term(term: &EnumTerm, valuation: &Valuation) -> usize {
    match term {
        EnumTerm::Value(_, index) => *index,
        EnumTerm::Var(var, time) => match valuation.get(*var, *time) {
            Some(Value::Enum(index)) => *index,
            _ => {
                missing(*var, *time);
                0
            }
        },
        EnumTerm::Ite(c, a, b) => {
            if eval_formula(c, valuation) {
                eval_enum_term(a, valuation)
            } else {
                eval_enum_term(b, valuation)
            }
        }
    }
}

/// The value a system update gives its variable in `valuation`'s current state.
pub fn eval_update(value: &super::UpdateValue, valuation: &Valuation) -> Value {
    match value {
        super::UpdateValue::Bool(formula) => Value::Bool(eval_formula(formula, valuation)),
        super::UpdateValue::Num(term) => Value::Num(eval_term(term, valuation)),
        super::UpdateValue::Enum(term) => Value::Enum(eval_enum_term(term, valuation)),
    }
}

/// The state a system move with `letter` leads to from `current`: the outputs set to
/// the letter, the inputs it updates to their new values, the rest kept.
pub fn after_system_move(game: &super::Game, current: &[Value], letter: usize) -> Vec<Value> {
    let valuation = Valuation::current(current, super::Player::System);
    let mut next = current.to_vec();
    for update in game.updates_of(letter) {
        next[update.var.0] = eval_update(&update.value, &valuation);
    }
    for &(var, value) in &game.alphabet[letter].values {
        next[var.0] = Value::Enum(value);
    }
    next
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{Comparison, EnumId};

    fn num(n: i64) -> Value {
        Value::Num(Rational::from_i64(n))
    }

    fn rat(s: &str) -> Rational {
        match s.split_once('/') {
            Some((n, d)) => rat(n).div(&rat(d)).expect("non-zero denominator"),
            None => s.parse().expect("decimal literal"),
        }
    }

    const X: VarId = VarId(0);
    const B: VarId = VarId(1);
    const E: VarId = VarId(2);

    fn state(x: Value, b: bool, e: usize) -> Vec<Value> {
        vec![x, Value::Bool(b), Value::Enum(e)]
    }

    #[test]
    fn eval_exact_rationals() {
        // 0.1 + 0.2 == 0.3 exactly, unlike floats.
        let cur = state(Value::Num(rat("0.1")), true, 0);
        let v = Valuation::current(&cur, Player::System);
        let sum = Term::Add(vec![Term::Var(X, Time::Current), Term::Const(rat("0.2"))]);
        assert_eq!(eval_term(&sum, &v), rat("0.3"));
        let f = Formula::Compare(Comparison::Eq, sum, Term::Const(rat("3/10")));
        assert!(eval_formula(&f, &v));
        let scaled = Term::Scale(rat("-5/2"), Box::new(Term::Var(X, Time::Current)));
        assert_eq!(eval_term(&scaled, &v), rat("-1/4"));
    }

    #[test]
    fn eval_comparisons_and_connectives() {
        let cur = state(num(2), false, 1);
        let v = Valuation::current(&cur, Player::Environment);
        let x = || Term::Var(X, Time::Current);
        let c = |n| Term::Const(Rational::from_i64(n));
        let cases = [
            (Comparison::Eq, 2, true),
            (Comparison::Ne, 2, false),
            (Comparison::Lt, 3, true),
            (Comparison::Le, 2, true),
            (Comparison::Gt, 2, false),
            (Comparison::Ge, 2, true),
        ];
        for (op, n, expected) in cases {
            assert_eq!(eval_formula(&Formula::Compare(op, x(), c(n)), &v), expected);
        }
        let b = Formula::BoolVar(B, Time::Current);
        assert!(!eval_formula(&b, &v));
        assert!(eval_formula(&b.clone().negate(), &v));
        assert!(eval_formula(&Formula::Implies(Box::new(b.clone()), Box::new(Formula::Const(false))), &v));
        assert!(eval_formula(&Formula::Iff(Box::new(b.clone()), Box::new(Formula::Const(false))), &v));
        assert!(!eval_formula(&Formula::And(vec![Formula::Const(true), b.clone()]), &v));
        assert!(eval_formula(&Formula::Or(vec![b, Formula::Const(true)]), &v));
        assert!(eval_formula(&Formula::Turn(Player::Environment), &v));
        assert!(!eval_formula(&Formula::Turn(Player::System), &v));
    }

    #[test]
    fn eval_enums_ite_and_next_copies() {
        let cur = state(num(1), true, 2);
        let next = state(num(4), false, 0);
        let v = Valuation::new(&cur, &next, Player::System);
        let e_now = EnumTerm::Var(E, Time::Current);
        let e_next = EnumTerm::Var(E, Time::Next);
        assert!(eval_formula(&e_now.clone().eq(EnumTerm::Value(EnumId(0), 2)), &v));
        assert!(!eval_formula(&e_now.clone().eq(e_next.clone()), &v));
        let pick = EnumTerm::Ite(Box::new(Formula::BoolVar(B, Time::Next)), Box::new(e_now), Box::new(e_next));
        assert_eq!(eval_enum_term(&pick, &v), 0);
        // x' == (if b then x + 3 else x): b holds now, so x' = 4 = 1 + 3.
        let step = Term::Ite(
            Box::new(Formula::BoolVar(B, Time::Current)),
            Box::new(Term::Add(vec![Term::Var(X, Time::Current), Term::Const(Rational::from_i64(3))])),
            Box::new(Term::Var(X, Time::Current)),
        );
        assert!(eval_formula(&Formula::Compare(Comparison::Eq, Term::Var(X, Time::Next), step), &v));
        let ite = Formula::Ite(
            Box::new(Formula::BoolVar(B, Time::Next)),
            Box::new(Formula::Const(false)),
            Box::new(Formula::Const(true)),
        );
        assert!(eval_formula(&ite, &v));
    }
}
