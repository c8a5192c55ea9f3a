//! Rewriting IR formulas: variables renamed or replaced by values (the symbolic
//! engine's specialisation to a letter, the knowledge search's pinned readings), the
//! turn decided, a state pinned as a formula. One implementation for the stages that
//! rebuild formulas, so that each folds constants the same way.

use super::eval::Value;
use super::linear::LinearExpr;
use super::{EnumId, EnumTerm, Formula, Game, Player, Rational, Sort, Term, Time, VarId};

/// `var == value` over current variables.
pub fn value_formula(game: &Game, var: VarId, value: &Value) -> Formula {
    match (value, game.var(var).sort) {
        (Value::Bool(true), _) => Formula::BoolVar(var, Time::Current),
        (Value::Bool(false), _) => Formula::BoolVar(var, Time::Current).negate(),
        (Value::Num(number), _) => {
            Formula::Compare(super::Comparison::Eq, Term::Var(var, Time::Current), Term::Const(number.clone()))
        }
        (Value::Enum(index), Sort::Enum(id)) => EnumTerm::Var(var, Time::Current).eq(EnumTerm::Value(id, *index)),
        (Value::Enum(_), _) => Formula::Const(false),
    }
}

/// The current inputs pinned to `values` (one value per variable, in order).
pub fn pin_inputs(game: &Game, values: &[Value]) -> Formula {
    Formula::and(game.inputs().map(|var| value_formula(game, var, &values[var.0])))
}

/// Every current variable pinned to `values`.
pub fn pin_state(game: &Game, values: &[Value]) -> Formula {
    Formula::and(
        game.variables
            .iter()
            .enumerate()
            .zip(values)
            .map(|((index, _), value)| value_formula(game, VarId(index), value)),
    )
}

/// `formula` over current variables, read over the next copy instead.
pub fn shift_to_next(formula: &Formula) -> Formula {
    map_formula(
        formula,
        &Rewrite {
            rename: &|var, _| Some((var, Time::Next)),
            enum_value: &|_| None,
            number: &|_, _| None,
            truth: &|_, _| None,
        },
    )
}

/// `term` over current variables, read over the next copy instead.
pub fn shift_term_to_next(term: &Term) -> Term {
    map_term(
        term,
        &Rewrite {
            rename: &|var, _| Some((var, Time::Next)),
            enum_value: &|_| None,
            number: &|_, _| None,
            truth: &|_, _| None,
        },
    )
}

/// How [`map_formula`] rewrites variables: `rename` gives a variable (and time) its
/// new name, `enum_value` the value an enum variable is replaced by, `number` the
/// constant a numeric variable is replaced by, `truth` the one a Boolean variable is
/// replaced by (`None`: kept).
pub struct Rewrite<'a> {
    pub rename: &'a dyn Fn(VarId, Time) -> Option<(VarId, Time)>,
    pub enum_value: &'a dyn Fn(VarId) -> Option<(EnumId, usize)>,
    pub number: &'a dyn Fn(VarId, Time) -> Option<Rational>,
    pub truth: &'a dyn Fn(VarId, Time) -> Option<bool>,
}

/// Rebuilds `formula` with its variables rewritten; enum comparisons between values,
/// and comparisons between constants, folded.
pub fn map_formula(formula: &Formula, rewrite: &Rewrite) -> Formula {
    let recurse = |inner: &Formula| map_formula(inner, rewrite);
    match formula {
        Formula::Const(_) | Formula::Turn(_) => formula.clone(),
        Formula::BoolVar(var, time) => match (rewrite.truth)(*var, *time) {
            Some(value) => Formula::Const(value),
            None => {
                let (var, time) = (rewrite.rename)(*var, *time).unwrap_or((*var, *time));
                Formula::BoolVar(var, time)
            }
        },
        Formula::Not(inner) => recurse(inner).negate(),
        Formula::And(parts) => Formula::and(parts.iter().map(recurse)),
        Formula::Or(parts) => Formula::or(parts.iter().map(recurse)),
        Formula::Implies(a, b) => Formula::Implies(Box::new(recurse(a)), Box::new(recurse(b))),
        Formula::Iff(a, b) => Formula::Iff(Box::new(recurse(a)), Box::new(recurse(b))),
        // A condition that became constant picks its branch (an integer output's term,
        // `if k == 0 then 0 else ...`, at a letter is its number).
        Formula::Ite(c, a, b) => match recurse(c) {
            Formula::Const(true) => recurse(a),
            Formula::Const(false) => recurse(b),
            c => Formula::Ite(Box::new(c), Box::new(recurse(a)), Box::new(recurse(b))),
        },
        Formula::Compare(op, a, b) => {
            let (a, b) = (map_term(a, rewrite), map_term(b, rewrite));
            let constant = |term: &Term| {
                LinearExpr::of_term(term).filter(|linear| linear.coefficients.is_empty()).map(|linear| linear.constant)
            };
            match (constant(&a), constant(&b)) {
                (Some(x), Some(y)) => Formula::Const(op.holds(&x, &y)),
                _ => Formula::Compare(*op, a, b),
            }
        }
        Formula::EnumEq(a, b) => {
            let a = map_enum(a, rewrite);
            let b = map_enum(b, rewrite);
            match (&a, &b) {
                (EnumTerm::Value(_, x), EnumTerm::Value(_, y)) => Formula::Const(x == y),
                _ => Formula::EnumEq(a, b),
            }
        }
    }
}

/// [`map_formula`] for a numeric term.
pub fn map_term(term: &Term, rewrite: &Rewrite) -> Term {
    match term {
        Term::Const(_) => term.clone(),
        Term::Var(var, time) => match (rewrite.number)(*var, *time) {
            Some(value) => Term::Const(value),
            None => {
                let (var, time) = (rewrite.rename)(*var, *time).unwrap_or((*var, *time));
                Term::Var(var, time)
            }
        },
        Term::Add(parts) => Term::Add(parts.iter().map(|part| map_term(part, rewrite)).collect()),
        Term::Scale(factor, inner) => Term::Scale(factor.clone(), Box::new(map_term(inner, rewrite))),
        Term::Ite(c, a, b) => match map_formula(c, rewrite) {
            Formula::Const(true) => map_term(a, rewrite),
            Formula::Const(false) => map_term(b, rewrite),
            c => Term::Ite(Box::new(c), Box::new(map_term(a, rewrite)), Box::new(map_term(b, rewrite))),
        },
    }
}

/// [`map_formula`] for an enum term.
pub fn map_enum(term: &EnumTerm, rewrite: &Rewrite) -> EnumTerm {
    match term {
        EnumTerm::Value(..) => term.clone(),
        EnumTerm::Var(var, time) => match (rewrite.enum_value)(*var) {
            Some((id, index)) => EnumTerm::Value(id, index),
            None => {
                let (var, time) = (rewrite.rename)(*var, *time).unwrap_or((*var, *time));
                EnumTerm::Var(var, time)
            }
        },
        EnumTerm::Ite(c, a, b) => match map_formula(c, rewrite) {
            Formula::Const(true) => map_enum(a, rewrite),
            Formula::Const(false) => map_enum(b, rewrite),
            c => EnumTerm::Ite(Box::new(c), Box::new(map_enum(a, rewrite)), Box::new(map_enum(b, rewrite))),
        },
    }
}

/// `formula` over the state a system move with `updates` leads to, read over the
/// state before it: each updated variable's current occurrence replaced by its new
/// value (a term over the current state). Pre-images of system moves are this
/// substitution, as a system move is deterministic.
pub fn after_updates(formula: &Formula, updates: &[super::SystemUpdate]) -> Formula {
    if updates.is_empty() {
        return formula.clone();
    }
    substitute(formula, updates)
}

fn value_of(updates: &[super::SystemUpdate], var: VarId) -> Option<&super::UpdateValue> {
    updates.iter().find(|update| update.var == var).map(|update| &update.value)
}

fn substitute(formula: &Formula, updates: &[super::SystemUpdate]) -> Formula {
    let recurse = |inner: &Formula| substitute(inner, updates);
    match formula {
        Formula::Const(_) | Formula::Turn(_) => formula.clone(),
        Formula::BoolVar(var, Time::Current) => match value_of(updates, *var) {
            Some(super::UpdateValue::Bool(value)) => value.clone(),
            _ => formula.clone(),
        },
        Formula::BoolVar(..) => formula.clone(),
        Formula::Not(inner) => recurse(inner).negate(),
        Formula::And(parts) => Formula::and(parts.iter().map(recurse)),
        Formula::Or(parts) => Formula::or(parts.iter().map(recurse)),
        Formula::Implies(a, b) => Formula::Implies(Box::new(recurse(a)), Box::new(recurse(b))),
        Formula::Iff(a, b) => Formula::Iff(Box::new(recurse(a)), Box::new(recurse(b))),
        Formula::Ite(c, a, b) => Formula::Ite(Box::new(recurse(c)), Box::new(recurse(a)), Box::new(recurse(b))),
        Formula::Compare(op, a, b) => Formula::Compare(*op, substitute_term(a, updates), substitute_term(b, updates)),
        Formula::EnumEq(a, b) => Formula::EnumEq(substitute_enum(a, updates), substitute_enum(b, updates)),
    }
}

fn substitute_term(term: &Term, updates: &[super::SystemUpdate]) -> Term {
    match term {
        Term::Const(_) => term.clone(),
        Term::Var(var, Time::Current) => match value_of(updates, *var) {
            Some(super::UpdateValue::Num(value)) => value.clone(),
            _ => term.clone(),
        },
        Term::Var(..) => term.clone(),
        Term::Add(parts) => Term::Add(parts.iter().map(|part| substitute_term(part, updates)).collect()),
        Term::Scale(factor, inner) => Term::Scale(factor.clone(), Box::new(substitute_term(inner, updates))),
        Term::Ite(c, a, b) => Term::Ite(
            Box::new(substitute(c, updates)),
            Box::new(substitute_term(a, updates)),
            Box::new(substitute_term(b, updates)),
        ),
    }
}

fn substitute_enum(term: &EnumTerm, updates: &[super::SystemUpdate]) -> EnumTerm {
    match term {
        EnumTerm::Value(..) => term.clone(),
        EnumTerm::Var(var, Time::Current) => match value_of(updates, *var) {
            Some(super::UpdateValue::Enum(value)) => value.clone(),
            _ => term.clone(),
        },
        EnumTerm::Var(..) => term.clone(),
        EnumTerm::Ite(c, a, b) => EnumTerm::Ite(
            Box::new(substitute(c, updates)),
            Box::new(substitute_enum(a, updates)),
            Box::new(substitute_enum(b, updates)),
        ),
    }
}

/// `turn == p` replaced by whether `p` is `turn`, constants folded.
pub fn fold_turn(formula: &Formula, turn: Player) -> Formula {
    let recurse = |inner: &Formula| fold_turn(inner, turn);
    match formula {
        Formula::Turn(player) => Formula::Const(*player == turn),
        Formula::Const(_) | Formula::BoolVar(..) | Formula::Compare(..) | Formula::EnumEq(..) => formula.clone(),
        Formula::Not(inner) => recurse(inner).negate(),
        Formula::And(parts) => Formula::and(parts.iter().map(recurse)),
        Formula::Or(parts) => Formula::or(parts.iter().map(recurse)),
        Formula::Implies(a, b) => match (recurse(a), recurse(b)) {
            (Formula::Const(false), _) | (_, Formula::Const(true)) => Formula::Const(true),
            (Formula::Const(true), b) => b,
            (a, Formula::Const(false)) => a.negate(),
            (a, b) => Formula::Implies(Box::new(a), Box::new(b)),
        },
        Formula::Iff(a, b) => match (recurse(a), recurse(b)) {
            (Formula::Const(x), Formula::Const(y)) => Formula::Const(x == y),
            (Formula::Const(true), other) | (other, Formula::Const(true)) => other,
            (Formula::Const(false), other) | (other, Formula::Const(false)) => other.negate(),
            (a, b) => Formula::Iff(Box::new(a), Box::new(b)),
        },
        Formula::Ite(c, a, b) => match recurse(c) {
            Formula::Const(true) => recurse(a),
            Formula::Const(false) => recurse(b),
            c => Formula::Ite(Box::new(c), Box::new(recurse(a)), Box::new(recurse(b))),
        },
    }
}
