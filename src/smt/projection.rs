//! psg's own model-based projection for linear real arithmetic (Loos–Weispfenning at a
//! model), used by [`super::project`] instead of z3's `Z3_qe_model_project`. z3's
//! projection has failed inside z3 itself: 4.8.12 stops the whole process with exit code
//! 114 on an assertion in `spacer_qe_project.cpp` (a game over five real inputs, one of
//! them never observed), which psg cannot catch. Here the real variables are eliminated
//! on exact rationals, and so are integers with coefficient ±1; the variables left
//! (other integers, and atoms psg cannot read, such as `mod`, when they mention an
//! eliminated variable) go to z3's `qe` tactic or, where it fails, take the model's
//! values (not one of finitely many results, so the loop bounds how often), never to
//! z3's model-based projection.
//!
//! At a model M of a formula φ the projection takes the literals of φ that M makes true
//! (an implicant of φ containing M) and eliminates each real variable x from them: with
//! an equality `c·x + e = 0` it substitutes x := -e/c; otherwise it takes the greatest
//! lower bound l of x in M (strict before non-strict on a tie) and replaces the bounds on
//! x by `l' ≤ l` (`<` when only l' is strict) for every other lower bound l' and `l ≤ u`
//! (`<` when either is strict) for every upper bound u; with no lower or no upper bound x
//! is unconstrained and its literals go. The result implies ∃x. φ (x := l, or just above
//! l when l is strict) and is true in M, and there are finitely many results, so the
//! loop of [`super::project`] ends.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use z3::ast::{Ast, Bool, Dynamic, Int, Real};
use z3::{DeclKind, Model, SortKind};

use super::{constant_name, numeral_value, real_constant};
use crate::ir::Rational;

/// Whether `PSG_PROJECTION=z3` asks for z3's projection throughout, as psg did before
/// (for comparing the two; z3 4.8.12 may then stop the process, see above).
pub(super) fn z3_only() -> bool {
    static Z3_ONLY: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *Z3_ONLY.get_or_init(|| std::env::var("PSG_PROJECTION").is_ok_and(|value| value == "z3"))
}

/// `Σ coefficient·constant + constant`, over z3 constants named by their printing.
#[derive(Clone, Debug, Default)]
struct Linear {
    coefficients: BTreeMap<String, Rational>,
    constant: Rational,
}

impl Linear {
    fn scaled(&self, factor: &Rational) -> Linear {
        Linear {
            coefficients: self.coefficients.iter().map(|(name, value)| (name.clone(), value.mul(factor))).collect(),
            constant: self.constant.mul(factor),
        }
    }

    fn plus(&self, other: &Linear) -> Linear {
        let mut out = self.clone();
        for (name, value) in &other.coefficients {
            let entry = out.coefficients.entry(name.clone()).or_insert_with(Rational::zero);
            *entry = entry.add(value);
        }
        out.coefficients.retain(|_, value| !value.is_zero());
        out.constant = out.constant.add(&other.constant);
        out
    }

    fn minus(&self, other: &Linear) -> Linear {
        self.plus(&other.scaled(&Rational::one().neg()))
    }

    /// The linear term with `name` replaced by `by`.
    fn substitute(&self, name: &str, by: &Linear) -> Linear {
        match self.coefficients.get(name) {
            None => self.clone(),
            Some(coefficient) => {
                let mut rest = self.clone();
                rest.coefficients.remove(name);
                rest.plus(&by.scaled(coefficient))
            }
        }
    }
}

/// `term ⋈ 0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Relation {
    Le,
    Lt,
    Eq,
}

/// A literal of the implicant: a linear comparison with 0, or a literal psg does not
/// read (a Boolean constant, a comparison of terms that are not linear), kept as it is.
#[derive(Clone, Debug)]
enum Literal {
    Linear(Linear, Relation),
    Other(Bool),
}

/// What the projection works with: the model, the names of the variables to
/// eliminate, the constants met (by name) and their values in the model, which terms
/// mention a variable to eliminate, and the conditions of the arithmetic `ite`s resolved
/// by the model.
struct Projection<'m> {
    model: &'m Model,
    eliminated: BTreeSet<String>,
    constants: BTreeMap<String, Dynamic>,
    values: BTreeMap<String, Option<Rational>>,
    mentions: HashMap<Dynamic, bool>,
    conditions: Vec<Literal>,
}

/// Projects `body` (quantifier-free, true in `model`) at `model` onto the constants not
/// in `eliminate`: a conjunction that implies `∃ eliminate. body` and is true in
/// `model`. Real variables are eliminated here, and integers with coefficient ±1; any
/// other variable (an integer with another coefficient, or in a literal psg cannot
/// read) by z3's `qe` tactic on the conjunction that is left, never by z3's model-based
/// projection, whose failed assertions exit the process. Where that tactic fails, the
/// variables it was given take their values in the model: the result still implies
/// `∃ eliminate. body` and holds in the model, but it is not one of finitely many
/// results (an unbounded integer has infinitely many values), so [`AtModel::by_value`]
/// names them and the caller bounds how often that happens. `None` when a value cannot
/// be read either: the caller reports it, and psg lives on.
pub(super) fn project_at(model: &Model, eliminate: &[&Dynamic], body: &Bool) -> Option<AtModel> {
    let mut projection = Projection {
        model,
        eliminated: eliminate.iter().filter_map(|var| constant_name(var)).collect(),
        constants: BTreeMap::new(),
        values: BTreeMap::new(),
        mentions: HashMap::new(),
        conditions: Vec::new(),
    };
    let mut literals = Vec::new();
    projection.implicant(&Dynamic::from(body.clone()), true, &mut literals);
    let mut left: Vec<&Dynamic> = Vec::new();
    // Which literals mention each variable: a variable in none is eliminated as it is
    // (nothing changes), one in a single literal by dropping that literal (what the
    // elimination below gives then: one bound, or an equality to substitute nowhere),
    // both without a pass over all the literals. A model with 10,000 inputs nothing
    // reads has 10,000 frame equalities `x' == x`, and a pass per variable was
    // quadratic. (`None` marks a literal dropped since the index was made.)
    let mut index = LiteralIndex::new(std::mem::take(&mut literals));
    for var in eliminate {
        let Some(name) = constant_name(var) else {
            left.push(var);
            continue;
        };
        let mentioned_elsewhere = index.others.iter().any(|other| mentions(&Dynamic::from(other.clone()), &name));
        if !mentioned_elsewhere {
            match index.mentioning(&name) {
                [] => continue,
                [single] => {
                    let single = *single;
                    let droppable = match (var.sort_kind(), &index.literals[single]) {
                        (SortKind::Real, Some(_)) => true,
                        (SortKind::Int, Some(literal)) => {
                            projection.integer_literals(&name, std::slice::from_ref(literal)).is_some()
                        }
                        _ => false,
                    };
                    if droppable {
                        index.drop_literal(single);
                        continue;
                    }
                }
                _ => {}
            }
        }
        let literals = index.literals();
        let eliminated = match var.sort_kind() {
            _ if mentioned_elsewhere => None,
            SortKind::Real => projection.eliminate(&name, &literals),
            SortKind::Int => {
                projection.integer_literals(&name, &literals).and_then(|integer| projection.eliminate(&name, &integer))
            }
            _ => None,
        };
        match eliminated {
            Some(eliminated) => index = LiteralIndex::new(eliminated),
            None => left.push(var),
        }
    }
    let literals = index.literals();
    let cube = Bool::and(&literals.iter().map(|literal| projection.term(literal)).collect::<Vec<_>>());
    if left.is_empty() {
        return Some(AtModel { cube, by_value: Vec::new() });
    }
    // `∃ left. cube` exactly: it implies the quantified body and holds in the model,
    // which is all a projection needs (it may be a disjunction, not a cube).
    if let Some(cube) = super::quantifier::eliminate_quantifier(&left, &cube) {
        return Some(AtModel { cube, by_value: Vec::new() });
    }
    // Where the tactic cannot (mixed integer and real arithmetic), the model's values
    // of what is left: weaker, but it too implies the quantified body and holds in the
    // model; `project`'s loop covers the other values, and bounds how many it takes.
    let values: Vec<(Dynamic, Dynamic)> =
        left.iter().map(|var| Some(((*var).clone(), model.eval(*var, true)?))).collect::<Option<_>>()?;
    let pairs: Vec<(&Dynamic, &Dynamic)> = values.iter().map(|(a, b)| (a, b)).collect();
    let cube = Dynamic::from(cube.clone()).substitute(&pairs).as_bool()?;
    Some(AtModel { cube, by_value: left.iter().map(|var| var.to_string()).collect() })
}

/// A projection at a model: a formula that implies the quantified body and holds in
/// the model.
pub(super) struct AtModel {
    pub(super) cube: Bool,
    /// The variables neither psg nor z3's `qe` tactic could eliminate, which took their
    /// values in the model instead (printed as z3 prints them, `n#1`); empty when the
    /// projection is exact, one of finitely many results.
    pub(super) by_value: Vec<String>,
}

/// The literals of a projection in their order, with the linear ones that mention each
/// variable (see [`project_at`]).
struct LiteralIndex {
    literals: Vec<Option<Literal>>,
    /// The literals that are not linear (each is kept as it is).
    others: Vec<Bool>,
    mentioning: HashMap<String, Vec<usize>>,
}

impl LiteralIndex {
    fn new(literals: Vec<Literal>) -> Self {
        let mut others = Vec::new();
        let mut mentioning: HashMap<String, Vec<usize>> = HashMap::new();
        for (position, literal) in literals.iter().enumerate() {
            match literal {
                Literal::Linear(term, _) => {
                    for name in term.coefficients.keys() {
                        mentioning.entry(name.clone()).or_default().push(position);
                    }
                }
                Literal::Other(other) => others.push(other.clone()),
            }
        }
        LiteralIndex { literals: literals.into_iter().map(Some).collect(), others, mentioning }
    }

    /// The literals still there that mention `name` linearly, by position.
    fn mentioning(&self, name: &str) -> &[usize] {
        self.mentioning.get(name).map_or(&[], Vec::as_slice)
    }

    fn drop_literal(&mut self, position: usize) {
        if let Some(Literal::Linear(term, _)) = self.literals[position].take() {
            for name in term.coefficients.keys() {
                if let Some(positions) = self.mentioning.get_mut(name) {
                    positions.retain(|other| *other != position);
                }
            }
        }
    }

    /// The literals still there, in their order.
    fn literals(&self) -> Vec<Literal> {
        self.literals.iter().flatten().cloned().collect()
    }
}

impl Projection<'_> {
    /// The truth of a Boolean term in the model (completed).
    fn truth(&self, term: &Dynamic) -> Option<bool> {
        self.model.eval(&term.as_bool()?, true)?.as_bool()
    }

    /// Whether `term` mentions a variable to eliminate.
    fn mentions_eliminated(&mut self, term: &Dynamic) -> bool {
        if let Some(known) = self.mentions.get(term) {
            return *known;
        }
        let args = term.children();
        let answer = if args.is_empty() {
            constant_name(term).is_some_and(|name| self.eliminated.contains(&name))
        } else {
            args.iter().any(|arg| self.mentions_eliminated(arg))
        };
        self.mentions.insert(term.clone(), answer);
        answer
    }

    /// Adds the literals of `term` (taken positively or negated) that the model makes
    /// true and that together imply it. A part that mentions no variable to eliminate is
    /// kept whole: the projection need not split it, so there are fewer cubes.
    fn implicant(&mut self, term: &Dynamic, positive: bool, out: &mut Vec<Literal>) {
        if !self.mentions_eliminated(term) {
            return self.other(term, positive, out);
        }
        let Ok(decl) = term.safe_decl() else {
            return self.other(term, positive, out);
        };
        let args = term.children();
        let boolean_args = args.iter().all(|arg| arg.as_bool().is_some());
        match decl.kind() {
            DeclKind::TRUE | DeclKind::FALSE => {}
            DeclKind::NOT if args.len() == 1 => self.implicant(&args[0], !positive, out),
            DeclKind::AND if positive => args.iter().for_each(|arg| self.implicant(arg, true, out)),
            DeclKind::OR if !positive => args.iter().for_each(|arg| self.implicant(arg, false, out)),
            DeclKind::AND | DeclKind::OR => {
                // One argument with the wanted truth is enough.
                match args.iter().find(|arg| self.truth(arg) == Some(positive)) {
                    Some(arg) => self.implicant(arg, positive, out),
                    None => self.other(term, positive, out),
                }
            }
            DeclKind::IMPLIES if args.len() == 2 => {
                if positive {
                    if self.truth(&args[0]) == Some(false) {
                        self.implicant(&args[0], false, out);
                    } else {
                        self.implicant(&args[1], true, out);
                    }
                } else {
                    self.implicant(&args[0], true, out);
                    self.implicant(&args[1], false, out);
                }
            }
            DeclKind::ITE if args.len() == 3 && term.as_bool().is_some() => match self.truth(&args[0]) {
                Some(condition) => {
                    self.implicant(&args[0], condition, out);
                    self.implicant(&args[if condition { 1 } else { 2 }], positive, out);
                }
                None => self.other(term, positive, out),
            },
            DeclKind::IFF | DeclKind::XOR | DeclKind::EQ | DeclKind::DISTINCT if boolean_args && args.len() == 2 => {
                match (self.truth(&args[0]), self.truth(&args[1])) {
                    (Some(a), Some(b)) => {
                        self.implicant(&args[0], a, out);
                        self.implicant(&args[1], b, out);
                    }
                    _ => self.other(term, positive, out),
                }
            }
            kind @ (DeclKind::EQ | DeclKind::DISTINCT | DeclKind::LE | DeclKind::GE | DeclKind::LT | DeclKind::GT)
                if args.len() == 2 =>
            {
                let (a, b) = (self.linear(&args[0]), self.linear(&args[1]));
                out.append(&mut self.conditions);
                let (Some(a), Some(b)) = (a, b) else {
                    return self.other(term, positive, out);
                };
                // a ⋈ b as (a - b) ⋈ 0, or (b - a) for > and >=.
                let (term_, relation, equal) = match kind {
                    DeclKind::LE => (a.minus(&b), Relation::Le, positive),
                    DeclKind::LT => (a.minus(&b), Relation::Lt, positive),
                    DeclKind::GE => (b.minus(&a), Relation::Le, positive),
                    DeclKind::GT => (b.minus(&a), Relation::Lt, positive),
                    DeclKind::EQ => (a.minus(&b), Relation::Eq, positive),
                    _ => (a.minus(&b), Relation::Eq, !positive),
                };
                let literal = match (relation, equal) {
                    (_, true) => Literal::Linear(term_, relation),
                    // ¬(t ≤ 0) is -t < 0, ¬(t < 0) is -t ≤ 0.
                    (Relation::Le, false) => Literal::Linear(term_.scaled(&Rational::one().neg()), Relation::Lt),
                    (Relation::Lt, false) => Literal::Linear(term_.scaled(&Rational::one().neg()), Relation::Le),
                    // t ≠ 0: the side the model is on.
                    (Relation::Eq, false) => match self.value(&term_) {
                        Some(value) if value.is_negative() => Literal::Linear(term_, Relation::Lt),
                        Some(_) => Literal::Linear(term_.scaled(&Rational::one().neg()), Relation::Lt),
                        None => return self.other(term, positive, out),
                    },
                };
                out.push(literal);
            }
            _ => self.other(term, positive, out),
        }
    }

    /// A literal kept as it is.
    fn other(&self, term: &Dynamic, positive: bool, out: &mut Vec<Literal>) {
        if let Some(term) = term.as_bool() {
            out.push(Literal::Other(if positive { term } else { term.not() }));
        }
    }

    /// An arithmetic term as a linear term, `None` when it is not one.
    fn linear(&mut self, term: &Dynamic) -> Option<Linear> {
        let decl = term.safe_decl().ok()?;
        let args = term.children();
        match decl.kind() {
            DeclKind::ANUM => Some(Linear { coefficients: BTreeMap::new(), constant: numeral_value(term)? }),
            DeclKind::UNINTERPRETED if args.is_empty() => {
                let kind = term.sort_kind();
                if kind != SortKind::Real && kind != SortKind::Int {
                    return None;
                }
                let name = constant_name(term)?;
                self.constants.entry(name.clone()).or_insert_with(|| term.clone());
                Some(Linear { coefficients: BTreeMap::from([(name, Rational::one())]), constant: Rational::zero() })
            }
            DeclKind::TO_REAL if args.len() == 1 => self.linear(&args[0]),
            // The branch the model takes, with its condition as a literal.
            DeclKind::ITE if args.len() == 3 => {
                let condition = self.truth(&args[0])?;
                let mut literals = Vec::new();
                self.implicant(&args[0], condition, &mut literals);
                self.conditions.append(&mut literals);
                self.linear(&args[if condition { 1 } else { 2 }])
            }
            DeclKind::ADD => {
                let mut sum = Linear::default();
                for arg in &args {
                    sum = sum.plus(&self.linear(arg)?);
                }
                Some(sum)
            }
            DeclKind::SUB if !args.is_empty() => {
                let mut difference = self.linear(&args[0])?;
                for arg in &args[1..] {
                    difference = difference.minus(&self.linear(arg)?);
                }
                Some(difference)
            }
            DeclKind::UMINUS if args.len() == 1 => Some(self.linear(&args[0])?.scaled(&Rational::one().neg())),
            DeclKind::MUL => {
                let mut factor = Rational::one();
                let mut rest: Option<Linear> = None;
                for arg in &args {
                    let linear = self.linear(arg)?;
                    if linear.coefficients.is_empty() {
                        factor = factor.mul(&linear.constant);
                    } else if rest.is_none() {
                        rest = Some(linear);
                    } else {
                        return None;
                    }
                }
                let rest = rest.unwrap_or(Linear { coefficients: BTreeMap::new(), constant: Rational::one() });
                Some(rest.scaled(&factor))
            }
            DeclKind::DIV if args.len() == 2 => {
                let numerator = self.linear(&args[0])?;
                let divisor = self.linear(&args[1])?;
                if !divisor.coefficients.is_empty() {
                    return None;
                }
                Some(numerator.scaled(&Rational::one().div(&divisor.constant)?))
            }
            _ => None,
        }
    }

    /// The value of a linear term in the model.
    fn value(&mut self, linear: &Linear) -> Option<Rational> {
        let mut sum = linear.constant.clone();
        for (name, coefficient) in &linear.coefficients {
            if !self.values.contains_key(name) {
                let constant = self.constants.get(name)?;
                let value = self.model.eval(constant, true).and_then(|value| numeral_value(&value));
                self.values.insert(name.clone(), value);
            }
            sum = sum.add(&coefficient.mul(self.values.get(name)?.as_ref()?));
        }
        Some(sum)
    }

    /// The literals, prepared for eliminating the integer variable `name` as if it were
    /// real: that is exact when every literal with `name` is over integers and has
    /// `name` with coefficient ±1 (as psg's ranges, enums and frame equalities do) once
    /// strict comparisons are made non-strict (`t < 0` as `t + 1 ≤ 0`), for then every
    /// bound on `name` is an integer. `None` otherwise (z3 projects it).
    fn integer_literals(&self, name: &str, literals: &[Literal]) -> Option<Vec<Literal>> {
        let mut out = Vec::new();
        for literal in literals {
            match literal {
                Literal::Linear(term, relation) if term.coefficients.contains_key(name) => {
                    let all_integer = term.coefficients.keys().all(|other| {
                        self.constants.get(other).is_some_and(|constant| constant.sort_kind() == SortKind::Int)
                    });
                    if !all_integer {
                        return None;
                    }
                    let term = integral(term);
                    if !term.constant.is_integer() || !term.coefficients.get(name)?.abs().is_one() {
                        return None;
                    }
                    match relation {
                        Relation::Lt => {
                            let plus_one = Linear { coefficients: BTreeMap::new(), constant: Rational::one() };
                            out.push(Literal::Linear(term.plus(&plus_one), Relation::Le));
                        }
                        _ => out.push(Literal::Linear(term, *relation)),
                    }
                }
                _ => out.push(literal.clone()),
            }
        }
        Some(out)
    }

    /// The literals with the real variable `name` eliminated; `None` when a value in the
    /// model cannot be read (an algebraic number, say).
    fn eliminate(&mut self, name: &str, literals: &[Literal]) -> Option<Vec<Literal>> {
        let (with, mut without): (Vec<&Literal>, Vec<Literal>) = (
            literals
                .iter()
                .filter(|literal| matches!(literal, Literal::Linear(term, _) if term.coefficients.contains_key(name)))
                .collect(),
            literals
                .iter()
                .filter(|literal| !matches!(literal, Literal::Linear(term, _) if term.coefficients.contains_key(name)))
                .cloned()
                .collect(),
        );
        // c·x + e ⋈ 0 as x ⋈' t with t = -e/c: the bound t, whether it is strict, and
        // whether it is an equality, a lower or an upper bound.
        let mut lower: Vec<(Linear, bool)> = Vec::new();
        let mut upper: Vec<(Linear, bool)> = Vec::new();
        for literal in &with {
            let Literal::Linear(term, relation) = literal else { continue };
            let coefficient = term.coefficients.get(name)?.clone();
            let mut rest = term.clone();
            rest.coefficients.remove(name);
            let bound = rest.scaled(&Rational::one().neg().div(&coefficient)?);
            match relation {
                Relation::Eq => {
                    // x = bound: substitute it everywhere.
                    let substituted =
                        with.iter().filter(|other| !std::ptr::eq(**other, *literal)).map(|other| match other {
                            Literal::Linear(term, relation) => {
                                Literal::Linear(term.substitute(name, &bound), *relation)
                            }
                            Literal::Other(other) => Literal::Other(other.clone()),
                        });
                    without.extend(substituted);
                    return Some(without);
                }
                Relation::Le | Relation::Lt => {
                    let strict = *relation == Relation::Lt;
                    if coefficient.is_negative() {
                        lower.push((bound, strict));
                    } else {
                        upper.push((bound, strict));
                    }
                }
            }
        }
        if lower.is_empty() || upper.is_empty() {
            return Some(without);
        }
        // The greatest lower bound in the model; on a tie, a strict one.
        let mut best: Option<(usize, Rational, bool)> = None;
        for (index, (bound, strict)) in lower.iter().enumerate() {
            let value = self.value(bound)?;
            let better = match &best {
                None => true,
                Some((_, best_value, best_strict)) => {
                    value > *best_value || (value == *best_value && *strict && !best_strict)
                }
            };
            if better {
                best = Some((index, value, *strict));
            }
        }
        let (index, _, strict) = best?;
        let glb = &lower[index].0;
        for (other, (bound, other_strict)) in lower.iter().enumerate() {
            if other != index {
                // bound ≤ glb, or bound < glb when only the other is strict.
                let relation = if *other_strict && !strict { Relation::Lt } else { Relation::Le };
                without.push(Literal::Linear(bound.minus(glb), relation));
            }
        }
        for (bound, upper_strict) in &upper {
            let relation = if strict || *upper_strict { Relation::Lt } else { Relation::Le };
            without.push(Literal::Linear(glb.minus(bound), relation));
        }
        Some(without)
    }

    /// A literal as a z3 term, `Σ c·x ⋈ k` with integer coefficients (and no factor 1,
    /// which z3's own projection would replace by a term of value 1), over the integers
    /// when all its constants are integers.
    fn term(&self, literal: &Literal) -> Bool {
        let (linear, relation) = match literal {
            Literal::Other(other) => return other.clone(),
            Literal::Linear(linear, relation) => (integral(linear), *relation),
        };
        let bound = linear.constant.neg();
        let constants: Vec<(&Dynamic, &Rational)> =
            linear.coefficients.iter().filter_map(|(name, value)| Some((self.constants.get(name)?, value))).collect();
        if constants.is_empty() {
            // `0 ⋈ k`, after a substitution.
            let zero = Rational::zero();
            let truth = match relation {
                Relation::Le => zero <= bound,
                Relation::Lt => zero < bound,
                Relation::Eq => zero == bound,
            };
            return Bool::from_bool(truth);
        }
        if constants.iter().all(|(constant, _)| constant.sort_kind() == SortKind::Int) {
            let number = |value: &Rational| Int::from_big_int(&value.numer());
            let parts: Vec<Int> = constants
                .iter()
                .filter_map(|(constant, value)| {
                    let int = constant.as_int()?;
                    Some(if value.is_one() { int } else { Int::mul(&[number(value), int]) })
                })
                .collect();
            let sum = if parts.len() == 1 { parts[0].clone() } else { Int::add(&parts) };
            let bound = number(&bound);
            return match relation {
                Relation::Le => sum.le(&bound),
                Relation::Lt => sum.lt(&bound),
                Relation::Eq => sum.eq(&bound),
            };
        }
        let parts: Vec<Real> = constants
            .iter()
            .filter_map(|(constant, value)| {
                let real = constant.as_real().or_else(|| constant.as_int().map(|int| int.to_real()))?;
                Some(if value.is_one() { real } else { Real::mul(&[real_constant(value), real]) })
            })
            .collect();
        let sum = if parts.len() == 1 { parts[0].clone() } else { Real::add(&parts) };
        let bound = real_constant(&bound);
        match relation {
            Relation::Le => sum.le(&bound),
            Relation::Lt => sum.lt(&bound),
            Relation::Eq => sum.eq(&bound),
        }
    }
}

/// The linear term scaled by a positive factor to coprime integer coefficients and
/// constant.
fn integral(linear: &Linear) -> Linear {
    use num_integer::Integer;
    let mut denominators = num_bigint::BigInt::from(1);
    let mut numerators = num_bigint::BigInt::from(0);
    for value in linear.coefficients.values().chain(std::iter::once(&linear.constant)) {
        denominators = denominators.lcm(&value.denom());
        numerators = numerators.gcd(&value.numer());
    }
    if num_traits::Zero::is_zero(&numerators) {
        return linear.clone();
    }
    linear.scaled(
        &Rational::from_integer(denominators).div(&Rational::from_integer(numerators)).unwrap_or_else(Rational::one),
    )
}

/// Whether the constant printed `name` occurs in `term`.
fn mentions(term: &Dynamic, name: &str) -> bool {
    let args = term.children();
    if args.is_empty() {
        return constant_name(term).is_some_and(|constant| constant == name);
    }
    args.iter().any(|arg| mentions(arg, name))
}

#[cfg(test)]
mod tests {
    use super::super::{eliminate, project, Answer, Phase, SmtFormula, SmtSolver, SmtVariable};
    use super::*;

    fn number(value: i64) -> Real {
        real_constant(&Rational::from_i64(value))
    }

    /// Whether two formulas are equivalent, by z3.
    fn equivalent(a: &SmtFormula, b: &SmtFormula) -> bool {
        let solver = SmtSolver::new(Phase::Refinement, None);
        solver.assert(&a.iff(b).not());
        solver.check() == Answer::Unsat
    }

    fn variables(vars: &[&Real]) -> Vec<SmtVariable> {
        vars.iter().map(|var| SmtVariable(Dynamic::from((*var).clone()))).collect()
    }

    #[test]
    fn projection_of_a_disjunction_is_the_quantified_formula() {
        crate::smt::in_fresh_context(|| {
            let (x, y, z) = (Real::new_const("x"), Real::new_const("y"), Real::new_const("z"));
            // ∃y. (x <= y < z) ∨ (y = 2x ∧ y >= 3) ∨ (y != x ∧ y > 5 ∧ y < 4)  ≡  x < z ∨ x >= 1.5
            let body = Bool::or(&[
                Bool::and(&[x.le(&y), y.lt(&z)]),
                Bool::and(&[y.eq(Real::mul(&[number(2), x.clone()])), y.ge(number(3))]),
                Bool::and(&[y.eq(&x).not(), y.gt(number(5)), y.lt(number(4))]),
            ]);
            let projected = project(&variables(&[&y]), &SmtFormula(body), Phase::Refinement, None, 100)
                .unwrap_or_else(|| panic!("projection failed"));
            let expected = Bool::or(&[x.lt(&z), Real::mul(&[number(2), x.clone()]).ge(number(3))]);
            assert!(equivalent(&projected, &SmtFormula(expected)), "{projected}");
        })
    }

    /// Random linear formulas over four reals, two of them eliminated: the projection
    /// agrees with z3's `qe` tactic.
    #[test]
    fn projection_agrees_with_quantifier_elimination() {
        crate::smt::in_fresh_context(|| {
            let vars: Vec<Real> = ["a", "b", "c", "d"].iter().map(|name| Real::new_const(*name)).collect();
            let mut seed: u64 = 14;
            let mut next = |bound: u64| {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (seed >> 33) % bound
            };
            for _ in 0..40 {
                let mut disjuncts = Vec::new();
                for _ in 0..(1 + next(3)) {
                    let mut conjuncts = Vec::new();
                    for _ in 0..(1 + next(4)) {
                        let mut terms: Vec<Real> = Vec::new();
                        for var in &vars {
                            terms.push(Real::mul(&[number(next(5) as i64 - 2), var.clone()]));
                        }
                        terms.push(number(next(9) as i64 - 4));
                        let sum = Real::add(&terms);
                        conjuncts.push(match next(4) {
                            0 => sum.le(number(0)),
                            1 => sum.lt(number(0)),
                            2 => sum.eq(number(0)),
                            _ => sum.eq(number(0)).not(),
                        });
                    }
                    disjuncts.push(Bool::and(&conjuncts));
                }
                let body = SmtFormula(Bool::or(&disjuncts));
                let bound = variables(&[&vars[0], &vars[1]]);
                let projected = project(&bound, &body, Phase::Refinement, None, 1000)
                    .unwrap_or_else(|| panic!("projection failed on {body}"));
                let eliminated = eliminate(&bound, &body, None).unwrap_or_else(|| panic!("qe failed on {body}"));
                assert!(equivalent(&projected, &eliminated), "{body}\nprojected: {projected}\nqe: {eliminated}");
            }
        })
    }

    /// An integer in a literal psg does not read (inside `to_real`) is eliminated by
    /// z3's `qe` tactic or, where that fails, by its model values, never by z3's
    /// model-based projection.
    #[test]
    fn integer_variables_psg_cannot_read_are_eliminated_by_qe_or_by_the_model() {
        crate::smt::in_fresh_context(|| {
            let (x, y) = (Real::new_const("x"), Real::new_const("y"));
            let n = Int::new_const("n");
            // ∃y, n. y = x + n ∧ 0 <= n <= 2 ∧ y >= 10  ≡  x >= 8
            let body = Bool::and(&[
                y.eq(Real::add(&[x.clone(), n.to_real()])),
                n.ge(Int::from_i64(0)),
                n.le(Int::from_i64(2)),
                y.ge(number(10)),
            ]);
            let bound = vec![SmtVariable(Dynamic::from(y)), SmtVariable(Dynamic::from(n))];
            let projected = project(&bound, &SmtFormula(body), Phase::Refinement, None, 100)
                .unwrap_or_else(|| panic!("projection failed"));
            assert!(equivalent(&projected, &SmtFormula(x.ge(number(8)))), "{projected}");
        })
    }

    /// An integer with coefficient 2 is not psg's to eliminate: ∃n. 2n = x ∧ 0 <= n <= 3
    /// over an integer x is x ∈ {0, 2, 4, 6}.
    #[test]
    fn an_integer_with_another_coefficient_is_eliminated_without_z3_projection() {
        crate::smt::in_fresh_context(|| {
            let (x, n) = (Int::new_const("x"), Int::new_const("n"));
            let body = Bool::and(&[
                Int::mul(&[Int::from_i64(2), n.clone()]).eq(&x),
                n.ge(Int::from_i64(0)),
                n.le(Int::from_i64(3)),
            ]);
            let bound = vec![SmtVariable(Dynamic::from(n))];
            let projected = project(&bound, &SmtFormula(body), Phase::Refinement, None, 100)
                .unwrap_or_else(|| panic!("projection failed"));
            let expected = Bool::or(&[0, 2, 4, 6].map(|value| x.eq(Int::from_i64(value))));
            assert!(equivalent(&projected, &SmtFormula(expected)), "{projected}");
        })
    }
}
