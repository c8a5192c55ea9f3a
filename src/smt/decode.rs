//! Reading a quantifier-free z3 formula over one copy of the state variables back into
//! an IR [`Formula`], Boolean structure and all (not only its atoms, as
//! [`Encoder::atoms`] does). The symbolic engine keeps its winning regions as IR between
//! rounds (each round runs in a fresh z3 context) and writes them into certificates, so
//! every formula z3 gives back must become IR again, exactly.
//!
//! Numeric atoms are normalised as over the reals
//! ([`crate::ir::linear::normalise_as_real`]: exact for every sort; an atom that becomes
//! a predicate is keyed again with the integer rules); an atom over one enum variable
//! (enums are integers to z3) becomes the disjunction of the values that satisfy it.
//! An atom with a numeric `if` inside its arithmetic (from `abs`, `min`, `max`) is read
//! as the `if` of the atom on each branch.
//! What psg cannot represent (`mod`, `div`, non-linear terms, another copy) makes the
//! whole reading fail with the offending term, never a guess.
//!
//! z3 hands back formulas whose nesting follows the formulas psg gave it (and its
//! simplifier flattens `and`/`or`), so the walk is recursive over a bounded depth.

use std::collections::BTreeMap;

use z3::ast::{Ast, Dynamic};
use z3::DeclKind;

use super::{constant_name, linear, CopyId, Encoder, NameRef, SmtFormula};
use crate::ir::linear::normalise_as_real;
use crate::ir::{Comparison, EnumTerm, Formula, Player, Rational, Sort, Term, Time, VarId};

impl Encoder<'_> {
    /// `formula` as IR over `Time::Current`, when every variable in it is of copy
    /// `copy`; `Err` with the first term psg cannot read back.
    pub fn decode(&self, formula: &SmtFormula, copy: CopyId) -> Result<Formula, String> {
        let names = self.name_table();
        let reader = Reader { encoder: self, names: &names, copy };
        reader.formula(&Dynamic::from(formula.0.clone()))
    }
}

struct Reader<'a, 'g> {
    encoder: &'a Encoder<'g>,
    names: &'a BTreeMap<String, NameRef>,
    copy: CopyId,
}

/// The first numeric `if` in an arithmetic term (not inside a condition), outermost
/// first.
fn numeric_ite(term: &Dynamic) -> Option<Dynamic> {
    if term.as_bool().is_some() {
        return None;
    }
    let decl = term.safe_decl().ok()?;
    if decl.kind() == DeclKind::ITE && term.children().len() == 3 {
        return Some(term.clone());
    }
    term.children().iter().find_map(numeric_ite)
}

impl Reader<'_, '_> {
    fn formula(&self, ast: &Dynamic) -> Result<Formula, String> {
        let unreadable = || format!("psg cannot read back z3's term {ast}");
        let decl = ast.safe_decl().map_err(|_| unreadable())?;
        let args = ast.children();
        let parts = |args: &[Dynamic]| args.iter().map(|arg| self.formula(arg)).collect::<Result<Vec<_>, _>>();
        Ok(match decl.kind() {
            DeclKind::TRUE => Formula::Const(true),
            DeclKind::FALSE => Formula::Const(false),
            DeclKind::AND => Formula::and(parts(&args)?),
            DeclKind::OR => Formula::or(parts(&args)?),
            DeclKind::NOT if args.len() == 1 => self.formula(&args[0])?.negate(),
            DeclKind::IMPLIES if args.len() == 2 => {
                Formula::Implies(Box::new(self.formula(&args[0])?), Box::new(self.formula(&args[1])?))
            }
            DeclKind::XOR if args.len() == 2 => {
                Formula::Iff(Box::new(self.formula(&args[0])?), Box::new(self.formula(&args[1])?)).negate()
            }
            DeclKind::IFF if args.len() == 2 => {
                Formula::Iff(Box::new(self.formula(&args[0])?), Box::new(self.formula(&args[1])?))
            }
            DeclKind::ITE if args.len() == 3 && ast.as_bool().is_some() => Formula::Ite(
                Box::new(self.formula(&args[0])?),
                Box::new(self.formula(&args[1])?),
                Box::new(self.formula(&args[2])?),
            ),
            DeclKind::UNINTERPRETED if args.is_empty() => {
                match constant_name(ast).and_then(|name| self.names.get(&name)) {
                    Some(NameRef::Var(var, copy)) if *copy == self.copy => Formula::BoolVar(*var, Time::Current),
                    Some(NameRef::Turn(copy)) if *copy == self.copy => Formula::Turn(Player::System),
                    _ => return Err(unreadable()),
                }
            }
            DeclKind::EQ if args.len() == 2 && args[0].as_bool().is_some() => {
                Formula::Iff(Box::new(self.formula(&args[0])?), Box::new(self.formula(&args[1])?))
            }
            DeclKind::DISTINCT if args.len() == 2 && args[0].as_bool().is_some() => {
                Formula::Iff(Box::new(self.formula(&args[0])?), Box::new(self.formula(&args[1])?)).negate()
            }
            kind @ (DeclKind::EQ | DeclKind::DISTINCT | DeclKind::LE | DeclKind::GE | DeclKind::LT | DeclKind::GT)
                if args.len() == 2 =>
            {
                // z3 keeps an `if` inside arithmetic (`abs`, `min`, `max` are such
                // terms): the atom is the `if` of the atom on each branch.
                if let Some(choice) = args.iter().find_map(numeric_ite) {
                    let branches = choice.children();
                    let on = |branch: &Dynamic| self.formula(&ast.substitute(&[(&choice, branch)]));
                    return Ok(Formula::Ite(
                        Box::new(self.formula(&branches[0])?),
                        Box::new(on(&branches[1])?),
                        Box::new(on(&branches[2])?),
                    ));
                }
                let comparison = match kind {
                    DeclKind::EQ => Comparison::Eq,
                    DeclKind::DISTINCT => Comparison::Ne,
                    DeclKind::LE => Comparison::Le,
                    DeclKind::GE => Comparison::Ge,
                    DeclKind::LT => Comparison::Lt,
                    _ => Comparison::Gt,
                };
                self.comparison(comparison, &args[0], &args[1]).ok_or_else(unreadable)?
            }
            _ => return Err(unreadable()),
        })
    }

    /// `a ⋈ b` over numbers (ints, reals, enums as integers). An `ite` inside a term
    /// (a system update's value, `c' == ite(c >= 1, 0, c)`, substituted into a region)
    /// is lifted out: `(g ∧ a[t] ⋈ b[t]) ∨ (¬g ∧ a[e] ⋈ b[e])`, exactly.
    fn comparison(&self, comparison: Comparison, a: &Dynamic, b: &Dynamic) -> Option<Formula> {
        if let Some(ite) = first_numeric_ite(a).or_else(|| first_numeric_ite(b)) {
            let children = ite.children();
            let [condition, then, els] = children.as_slice() else { return None };
            let condition = self.formula(condition).ok()?;
            let branch = |value: &Dynamic| {
                let a = a.substitute(&[(&ite, value)]);
                let b = b.substitute(&[(&ite, value)]);
                self.comparison(comparison, &a, &b)
            };
            let (then, els) = (branch(then)?, branch(els)?);
            return Some(Formula::or([
                Formula::and([condition.clone(), then]),
                Formula::and([condition.negate(), els]),
            ]));
        }
        let (a_coefficients, a_constant) = linear(a, self.names)?;
        let (b_coefficients, b_constant) = linear(b, self.names)?;
        let mut coefficients: BTreeMap<VarId, Rational> = BTreeMap::new();
        for ((var, copy), value) in a_coefficients {
            (copy == self.copy).then_some(())?;
            let entry = coefficients.entry(var).or_insert_with(Rational::zero);
            *entry = entry.add(&value);
        }
        for ((var, copy), value) in b_coefficients {
            (copy == self.copy).then_some(())?;
            let entry = coefficients.entry(var).or_insert_with(Rational::zero);
            *entry = entry.sub(&value);
        }
        coefficients.retain(|_, value| !value.is_zero());
        // Σ c·x + (a_k - b_k) ⋈ 0.
        let constant = a_constant.sub(&b_constant);
        if coefficients.is_empty() {
            let zero = Rational::zero();
            return Some(Formula::Const(comparison.holds(&constant, &zero)));
        }
        let enums: Vec<VarId> = coefficients
            .keys()
            .copied()
            .filter(|var| matches!(self.encoder.game.var(*var).sort, Sort::Enum(_)))
            .collect();
        if !enums.is_empty() {
            return self.over_enums(comparison, coefficients, constant, &enums);
        }
        Some(numeric_atom(comparison, coefficients, constant))
    }

    /// An atom over enum variables (integers to z3), perhaps with numbers: the
    /// disjunction, over the enum values that can satisfy it, of those values and what
    /// the atom says of the numbers then. z3's simplifier writes `e₁ - e₂ <= -1` for
    /// enum variables; psg's IR compares enums only for equality.
    fn over_enums(
        &self,
        comparison: Comparison,
        coefficients: BTreeMap<VarId, Rational>,
        constant: Rational,
        enums: &[VarId],
    ) -> Option<Formula> {
        const MAX_COMBINATIONS: usize = 4096;
        let game = self.encoder.game;
        let domains: Vec<(VarId, crate::ir::EnumId, usize)> = enums
            .iter()
            .map(|&var| match game.var(var).sort {
                Sort::Enum(id) => Some((var, id, game.enums[id.0].values.len())),
                _ => None,
            })
            .collect::<Option<_>>()?;
        let combinations = domains.iter().try_fold(1usize, |acc, (_, _, size)| acc.checked_mul(*size))?;
        if combinations > MAX_COMBINATIONS {
            return None;
        }
        let numbers: BTreeMap<VarId, Rational> =
            coefficients.iter().filter(|(var, _)| !enums.contains(var)).map(|(v, c)| (*v, c.clone())).collect();
        let mut disjuncts = Vec::new();
        for mut index in 0..combinations {
            let mut shifted = constant.clone();
            let mut values = Vec::new();
            for (var, id, size) in &domains {
                let value = index % size;
                index /= size;
                shifted = shifted.add(&coefficients[var].mul(&Rational::from_i64(value as i64)));
                values.push(EnumTerm::Var(*var, Time::Current).eq(EnumTerm::Value(*id, value)));
            }
            let rest = if numbers.is_empty() {
                Formula::Const(comparison.holds(&shifted, &Rational::zero()))
            } else {
                numeric_atom(comparison, numbers.clone(), shifted)
            };
            if rest != Formula::Const(false) {
                disjuncts.push(Formula::and(values.into_iter().chain([rest])));
            }
        }
        Some(Formula::or(disjuncts))
    }
}

/// `Σ c·x + k ⋈ 0` over numeric variables, normalised.
fn numeric_atom(comparison: Comparison, coefficients: BTreeMap<VarId, Rational>, constant: Rational) -> Formula {
    let lhs = Term::Add(
        coefficients
            .into_iter()
            .map(|(var, factor)| Term::Scale(factor, Box::new(Term::Var(var, Time::Current))))
            .collect(),
    );
    let rhs = Term::Const(constant.neg());
    match normalise_as_real(comparison, &lhs, &rhs) {
        Some((atom, negated)) => {
            let formula = atom.to_formula();
            if negated {
                formula.negate()
            } else {
                formula
            }
        }
        None => Formula::Compare(comparison, lhs, rhs),
    }
}

/// The first numeric `ite` in a numeric term (outside Boolean subterms), depth first.
fn first_numeric_ite(ast: &Dynamic) -> Option<Dynamic> {
    if ast.as_bool().is_some() {
        return None;
    }
    let kind = ast.safe_decl().ok()?.kind();
    if kind == DeclKind::ITE {
        return Some(ast.clone());
    }
    ast.children().iter().find_map(first_numeric_ite)
}

#[cfg(test)]
mod tests {
    use crate::check::check_source;
    use crate::ir::eval::{eval_formula, Valuation, Value};
    use crate::ir::{Comparison, Formula, Player, Rational, Term, Time, VarId};
    use crate::smt::{in_fresh_context, Encoder};

    /// A system update's value substituted into a region puts an `ite` inside a
    /// comparison; z3 keeps it there, and the reading lifts it out, exactly.
    #[test]
    fn an_ite_inside_a_comparison_is_read_back_lifted() {
        let source = "game g\nenum E { go }\ninput c: int[0..3]\noutput u: E\nobserve c always\ninit c == 0\n\
                      environment { when true: c' == c }\nalways not c == 3\n";
        let game = check_source(source).1.game.expect("checks");
        let c = Term::Var(VarId(0), Time::Current);
        let one = Term::Const(Rational::from_i64(1));
        let value = Term::Ite(
            Box::new(Formula::Compare(Comparison::Ge, c.clone(), one.clone())),
            Box::new(Term::Add(vec![c.clone(), one.clone()])),
            Box::new(c.clone()),
        );
        let formula = Formula::Compare(Comparison::Le, Term::Const(Rational::from_i64(2)), value);
        let decoded = in_fresh_context(|| {
            let mut encoder = Encoder::new(&game);
            let encoded = encoder.formula(&formula, 0, 0);
            encoder.decode(&encoded, 0)
        })
        .expect("read back");
        for n in 0..=3 {
            let state = [Value::Num(Rational::from_i64(n)), Value::Enum(0)];
            let valuation = Valuation::current(&state, Player::System);
            assert_eq!(eval_formula(&decoded, &valuation), eval_formula(&formula, &valuation), "c = {n}");
        }
    }
}
