//! The reference lowering: a second, independent way from a checked model's syntax tree
//! to its game, which the certificate checker compares with the checker's lowering
//! (`certify::compare_lowerings`). It exists because the lowering makes semantic
//! choices (the frame rule, `turn == system` in `init`, definitions, enum values,
//! the guards per letter) that the engine and the checker would otherwise both take
//! from one `Game`, so that a lowering mistake could never be seen.
//!
//! It is written to be obviously right rather than small or fast: it builds IR with
//! the raw constructors (no constant folding, no flattening beyond one chain), expands
//! each definition from its body as written, and decides what a formula mentions by a
//! walk over the text as written (names resolved, definitions expanded), never over a
//! lowered formula. It shares only the symbol table with the checker (which enums,
//! values, constants and variables exist, and the constants' values). It runs only on
//! models the checker accepted, so it reports nothing to the user: something it does
//! not expect is a [`ReferenceError`], never a panic.

use std::collections::{BTreeMap, BTreeSet};

use crate::ir::eval::{eval_formula, eval_term, Valuation, Value};
use crate::ir::{
    Comparison, EnumId, EnumTerm, EnvironmentBranch, Formula, Game, InputSensor, Letter, Objective, Player,
    PredicateSensor, Rational, Role, Sort, SystemUpdate, Term, Time, UpdateValue, VarId,
};
use crate::syntax::ast::{
    BinaryOp, EnvironmentBody, Expr, ExprKind, GoalKind, Ident, ItemKind, Model, Observation, PlayerName, UnaryOp,
};

use super::scope::{Scope, Symbol};

/// Why the reference lowering could not lower a model the checker accepted: a
/// construct it did not expect, in words.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReferenceError(pub String);

impl std::fmt::Display for ReferenceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

fn unexpected<T>(what: impl Into<String>) -> Result<T, ReferenceError> {
    Err(ReferenceError(what.into()))
}

/// The game of a model as written, lowered by this module's own code. `model` must be
/// one that [`super::check`] accepts.
pub fn lower_as_written(model: &Model) -> Result<Game, ReferenceError> {
    let scope = super::declarations(model);
    let definitions: BTreeMap<&str, &Expr> = model
        .items
        .iter()
        .filter_map(|item| match &item.kind {
            ItemKind::Define { name, body } => Some((name.name.as_str(), body)),
            _ => None,
        })
        .collect();
    let lowering = Reference { scope: &scope, definitions };
    lowering.game(model)
}

/// The lowered value of an expression, with its type.
enum Lowered {
    Formula(Formula),
    Num(Term),
    Enum(EnumTerm, EnumId),
    /// A bare enum value (`left`), resolved against the other side of a comparison.
    Bare(String),
    Turn,
    Player(Player),
}

struct Reference<'s> {
    scope: &'s Scope,
    definitions: BTreeMap<&'s str, &'s Expr>,
}

/// What an expression mentions as written: variables with their time, and `turn`.
#[derive(Default)]
struct Mentions {
    variables: BTreeSet<(VarId, Time)>,
    turn: bool,
}

impl Reference<'_> {
    fn game(&self, model: &Model) -> Result<Game, ReferenceError> {
        let scope = self.scope;
        let name = model
            .items
            .iter()
            .find_map(|item| match &item.kind {
                ItemKind::Game { name } => Some(name.name.clone()),
                _ => None,
            })
            .unwrap_or_else(|| "game".to_string());
        let alphabet = self.alphabet();
        let mut inits = Vec::new();
        let mut init_mentions_turn = false;
        let mut system_clauses = Vec::new();
        let mut update_clauses: Vec<(Formula, Vec<(VarId, UpdateValue)>)> = Vec::new();
        let mut environment_body = None;
        let mut observations: BTreeMap<VarId, Formula> = BTreeMap::new();
        let mut predicate_sensors = Vec::new();
        let mut specs = Vec::new();
        let mut goal: Option<(GoalKind, Formula)> = None;
        // docs/language.md: `observe x within δ` means the system sees `x_reading`,
        // never `x`, and `x_reading` is within δ of `x` in every initial state and after
        // every environment move (no frame rule for it). Written here as
        // `x_reading <= x + δ && x <= x_reading + δ`.
        let mut noisy: Vec<(VarId, VarId, Term)> = Vec::new();
        for (_, var, delta) in model.noisy_sensors() {
            let value = self.variable(var)?;
            let reading = self.variable(&Ident { name: format!("{}_reading", var.name), span: var.span })?;
            let Lowered::Num(delta) = self.lower(delta, false, None)? else {
                return unexpected("a sensor's bound that is not a number");
            };
            noisy.push((value, reading, delta));
        }
        let within = |time: Time| -> Vec<Formula> {
            noisy
                .iter()
                .flat_map(|(value, reading, delta)| {
                    let plus = |a: VarId| Term::Add(vec![Term::Var(a, time), delta.clone()]);
                    [
                        Formula::Compare(Comparison::Le, Term::Var(*reading, time), plus(*value)),
                        Formula::Compare(Comparison::Le, Term::Var(*value, time), plus(*reading)),
                    ]
                })
                .collect()
        };
        let readings: BTreeSet<VarId> = noisy.iter().map(|(_, reading, _)| *reading).collect();
        for item in &model.items {
            match &item.kind {
                ItemKind::Init { formula } => {
                    init_mentions_turn |= self.mentions(formula)?.turn;
                    inits.push(self.formula(formula)?);
                }
                ItemKind::System { clauses, updates } => {
                    for clause in clauses {
                        system_clauses.push((self.formula(&clause.choice)?, self.formula(&clause.guard)?));
                    }
                    for update in updates {
                        update_clauses.push((self.formula(&update.guard)?, self.assignments(&update.update)?));
                    }
                }
                ItemKind::Environment { body } => environment_body = Some(body),
                // semantics.md: `observe x, y C` is `observe x C` and `observe y C`.
                ItemKind::Observe { vars, observation } => {
                    for var in vars {
                        let condition = match observation {
                            Observation::Always(_) => Formula::Const(true),
                            Observation::Never(_) => Formula::Const(false),
                            Observation::When(formula) => self.formula(formula)?,
                            Observation::Within(_) => {
                                let reading =
                                    self.variable(&Ident { name: format!("{}_reading", var.name), span: var.span })?;
                                observations.insert(reading, Formula::Const(true));
                                Formula::Const(false)
                            }
                        };
                        observations.insert(self.variable(var)?, condition);
                    }
                }
                ItemKind::Sensor { name, predicate, condition } => predicate_sensors.push(PredicateSensor {
                    name: name.name.clone(),
                    predicate: self.formula(predicate)?,
                    condition: match condition {
                        Some(condition) => self.formula(condition)?,
                        None => Formula::Const(true),
                    },
                }),
                ItemKind::Spec { formula } => specs.push(self.formula(formula)?),
                // semantics.md: one objective beyond safety at most (the checker refuses a
                // second).
                ItemKind::Goal { kind, formula } => {
                    if goal.is_some() {
                        return unexpected("a second goal");
                    }
                    goal = Some((*kind, self.formula(formula)?));
                }
                ItemKind::UnsupportedTemporal { operators, .. } => return unexpected(format!("`{operators}`")),
                _ => {}
            }
        }
        // semantics.md: "When no `init` mentions `turn`, `turn == system` is added."
        if !init_mentions_turn {
            inits.push(Formula::Turn(Player::System));
        }
        inits.extend(within(Time::Current));
        // semantics.md: a letter is allowed unless `allow` clauses restrict it; the
        // clauses whose output formula holds for the letter all apply.
        let mut system_guards = Vec::new();
        for letter in &alphabet {
            let mut guards = Vec::new();
            for (choice, guard) in &system_clauses {
                if self.holds_on_letter(choice, letter) {
                    guards.push(guard.clone());
                }
            }
            system_guards.push(Formula::And(guards));
        }
        // semantics.md, "System updates": in a letter's move an assigned input takes the
        // value of the first clause whose condition holds (the outputs read as the
        // letter), else keeps its value; a letter whose new value leaves a range is not
        // allowed there.
        let mut targets: Vec<VarId> = Vec::new();
        for (_, assignments) in &update_clauses {
            for (var, _) in assignments {
                if !targets.contains(var) {
                    targets.push(*var);
                }
            }
        }
        targets.sort();
        let mut system_updates = Vec::new();
        for (letter, guard) in alphabet.iter().zip(system_guards.iter_mut()) {
            let fixed: Vec<(VarId, EnumId, usize)> = letter
                .values
                .iter()
                .filter_map(|&(var, value)| match scope.variables[var.0].sort {
                    Sort::Enum(id) => Some((var, id, value)),
                    _ => None,
                })
                .collect();
            let mut updates = Vec::new();
            let mut ranges = vec![guard.clone()];
            for &var in &targets {
                let variable = &scope.variables[var.0];
                let mut value = match variable.sort {
                    Sort::Bool => UpdateValue::Bool(Formula::BoolVar(var, Time::Current)),
                    Sort::Int | Sort::Real => UpdateValue::Num(Term::Var(var, Time::Current)),
                    Sort::Enum(_) => UpdateValue::Enum(EnumTerm::Var(var, Time::Current)),
                };
                for (condition, assignments) in update_clauses.iter().rev() {
                    let Some((_, then)) = assignments.iter().find(|(target, _)| *target == var) else { continue };
                    let condition = Box::new(at_letter(condition, &fixed));
                    value = match (at_letter_value(then, &fixed), value) {
                        (UpdateValue::Bool(a), UpdateValue::Bool(b)) => {
                            UpdateValue::Bool(Formula::Ite(condition, Box::new(a), Box::new(b)))
                        }
                        (UpdateValue::Num(a), UpdateValue::Num(b)) => {
                            UpdateValue::Num(Term::Ite(condition, Box::new(a), Box::new(b)))
                        }
                        (UpdateValue::Enum(a), UpdateValue::Enum(b)) => {
                            UpdateValue::Enum(EnumTerm::Ite(condition, Box::new(a), Box::new(b)))
                        }
                        _ => return unexpected(format!("values of `{}` of different sorts", variable.name)),
                    };
                }
                if let (Some((lo, hi)), UpdateValue::Num(term)) = (&variable.range, &value) {
                    ranges.push(Formula::Compare(Comparison::Le, Term::Const(lo.clone()), term.clone()));
                    ranges.push(Formula::Compare(Comparison::Le, term.clone(), Term::Const(hi.clone())));
                }
                updates.push(SystemUpdate { var, value });
            }
            *guard = Formula::And(ranges);
            system_updates.push(updates);
        }
        let Some(body) = environment_body else {
            return unexpected("the model has no `environment`");
        };
        let environment = self
            .environment(body, &readings)?
            .into_iter()
            .map(|branch| {
                let bounds = within(Time::Next);
                if bounds.is_empty() {
                    return branch;
                }
                let mut update = vec![branch.update];
                update.extend(bounds);
                EnvironmentBranch { guard: branch.guard, update: Formula::And(update) }
            })
            .collect();
        // semantics.md: an input with no `observe` line is never observed.
        let sensors = (0..scope.variables.len())
            .map(VarId)
            .filter(|var| scope.variables[var.0].role == Role::Input)
            .map(|var| InputSensor { var, condition: observations.remove(&var).unwrap_or(Formula::Const(false)) })
            .collect();
        Ok(Game {
            name,
            enums: scope.enums.clone(),
            variables: scope.variables.clone(),
            alphabet,
            init: Formula::And(inits),
            system_guards,
            system_updates,
            environment,
            sensors,
            predicate_sensors,
            specs,
            objective: match goal {
                None => Objective::Safety,
                Some((GoalKind::Reach, goal)) => Objective::Reach { goal },
                Some((GoalKind::Buchi, goal)) => Objective::Buchi { goal },
                Some((GoalKind::CoBuchi, goal)) => Objective::CoBuchi { goal },
            },
            // Hints are advice to the abstraction, not part of the game (see `Game::hints`).
            hints: Vec::new(),
        })
    }

    /// Σ: every combination of output values, the first output varying slowest.
    fn alphabet(&self) -> Vec<Letter> {
        let mut letters = vec![Letter { values: Vec::new() }];
        for (index, variable) in self.scope.variables.iter().enumerate() {
            let (Role::Output, Sort::Enum(id)) = (variable.role, variable.sort) else { continue };
            let count = self.scope.enums[id.0].values.len();
            let mut longer = Vec::new();
            for letter in &letters {
                for value in 0..count {
                    let mut values = letter.values.clone();
                    values.push((VarId(index), value));
                    longer.push(Letter { values });
                }
            }
            letters = longer;
        }
        letters
    }

    /// Whether an `allow` clause's output formula holds for a letter (it reads only
    /// outputs, so the inputs' values here are never read).
    fn holds_on_letter(&self, choice: &Formula, letter: &Letter) -> bool {
        let mut state: Vec<Value> = self
            .scope
            .variables
            .iter()
            .map(|variable| match variable.sort {
                Sort::Bool => Value::Bool(false),
                Sort::Int | Sort::Real => Value::Num(Rational::zero()),
                Sort::Enum(_) => Value::Enum(0),
            })
            .collect();
        for &(var, value) in &letter.values {
            state[var.0] = Value::Enum(value);
        }
        eval_formula(choice, &Valuation::current(&state, Player::System))
    }

    /// The environment's branches. semantics.md: in a guarded branch an input whose
    /// primed name the branch does not mention (directly or through a `define`)
    /// keeps its value; the plain form has no frame rule.
    /// The environment's branches with the frame rule, which keeps every unmentioned
    /// input except the noisy sensors' `readings` (their bound is added by the caller).
    fn environment(
        &self,
        body: &EnvironmentBody,
        readings: &BTreeSet<VarId>,
    ) -> Result<Vec<EnvironmentBranch>, ReferenceError> {
        match body {
            EnvironmentBody::Formula(formula) => {
                Ok(vec![EnvironmentBranch { guard: Formula::Const(true), update: self.formula(formula)? }])
            }
            EnvironmentBody::Branches(branches) => {
                let mut lowered = Vec::new();
                for branch in branches {
                    let mentioned = self.mentions(&branch.update)?.variables;
                    let mut update = vec![self.formula(&branch.update)?];
                    for (index, variable) in self.scope.variables.iter().enumerate() {
                        let var = VarId(index);
                        if variable.role == Role::Input
                            && !mentioned.contains(&(var, Time::Next))
                            && !readings.contains(&var)
                        {
                            update.push(keep(var, variable.sort));
                        }
                    }
                    lowered
                        .push(EnvironmentBranch { guard: self.formula(&branch.guard)?, update: Formula::And(update) });
                }
                Ok(lowered)
            }
        }
    }

    /// The assignments `x' == TERM && ...` of a system update, each value lowered over
    /// the current state (the outputs are replaced by the letter later).
    fn assignments(&self, expr: &Expr) -> Result<Vec<(VarId, UpdateValue)>, ReferenceError> {
        let mut out = Vec::new();
        let mut pending = vec![expr];
        while let Some(expr) = pending.pop() {
            let ExprKind::Binary { op, lhs, rhs } = &expr.kind else {
                match &expr.kind {
                    ExprKind::Paren(inner) => pending.push(inner),
                    _ => return unexpected("a system update that is not an assignment"),
                }
                continue;
            };
            match op {
                BinaryOp::And => {
                    pending.push(rhs);
                    pending.push(lhs);
                }
                BinaryOp::Eq | BinaryOp::Iff => {
                    let mut target = lhs.as_ref();
                    while let ExprKind::Paren(inner) = &target.kind {
                        target = inner;
                    }
                    let ExprKind::Name { name, primed: true } = &target.kind else {
                        return unexpected("a system update whose left side is not a primed input");
                    };
                    let var = self.variable(name)?;
                    let value = match self.scope.variables[var.0].sort {
                        Sort::Bool => UpdateValue::Bool(self.formula(rhs)?),
                        Sort::Int | Sort::Real => UpdateValue::Num(self.num(rhs, false)?),
                        Sort::Enum(id) => match self.lower(rhs, false, Some(id))? {
                            Lowered::Enum(term, _) => UpdateValue::Enum(term),
                            Lowered::Bare(value) => UpdateValue::Enum(self.bare(&value, Some(id))?.0),
                            _ => return unexpected("an enum input assigned something else"),
                        },
                    };
                    out.push((var, value));
                }
                _ => return unexpected("a system update that is not an assignment"),
            }
        }
        Ok(out)
    }

    fn variable(&self, ident: &Ident) -> Result<VarId, ReferenceError> {
        match self.scope.lookup(&ident.name) {
            Some(Symbol::Var(var)) => Ok(var),
            _ => unexpected(format!("`{}` is not a variable", ident.name)),
        }
    }

    /// What `expr` mentions as written: every name resolved, every definition
    /// expanded (primed as a whole when written `d'`). An explicit stack, so chains of
    /// any length are walked without recursion.
    fn mentions(&self, expr: &Expr) -> Result<Mentions, ReferenceError> {
        let mut found = Mentions::default();
        let mut pending: Vec<(&Expr, bool)> = vec![(expr, false)];
        while let Some((expr, next)) = pending.pop() {
            match &expr.kind {
                ExprKind::Number(_) | ExprKind::Bool(_) | ExprKind::Qualified { .. } | ExprKind::Player(_) => {}
                ExprKind::Turn => found.turn = true,
                ExprKind::Name { name, primed } => match self.scope.lookup(&name.name) {
                    Some(Symbol::Var(var)) => {
                        let time = if next || *primed { Time::Next } else { Time::Current };
                        found.variables.insert((var, time));
                    }
                    Some(Symbol::Define(_)) => pending.push((self.definition(name)?, next || *primed)),
                    _ => {}
                },
                ExprKind::Paren(inner) | ExprKind::Unary { operand: inner, .. } => pending.push((inner, next)),
                ExprKind::Binary { lhs, rhs, .. } => {
                    pending.push((lhs, next));
                    pending.push((rhs, next));
                }
                ExprKind::Ite { cond, then, els } => {
                    pending.push((cond, next));
                    pending.push((then, next));
                    pending.push((els, next));
                }
                ExprKind::Call { args, .. } => pending.extend(args.iter().map(|arg| (arg, next))),
                // semantics.md: `free x` mentions `x'`, so the frame rule leaves it.
                ExprKind::Free { var } => {
                    found.variables.insert((self.variable(var)?, Time::Next));
                }
            }
        }
        Ok(found)
    }

    fn definition(&self, name: &Ident) -> Result<&Expr, ReferenceError> {
        match self.definitions.get(name.name.as_str()) {
            Some(body) => Ok(body),
            None => unexpected(format!("the definition `{}` has no body", name.name)),
        }
    }

    fn formula(&self, expr: &Expr) -> Result<Formula, ReferenceError> {
        match self.lower(expr, false, None)? {
            Lowered::Formula(formula) => Ok(formula),
            _ => unexpected(format!("`{}` is not a formula", crate::syntax::format::expr(expr))),
        }
    }

    fn num(&self, expr: &Expr, next: bool) -> Result<Term, ReferenceError> {
        match self.lower(expr, next, None)? {
            Lowered::Num(term) => Ok(term),
            _ => unexpected(format!("`{}` is not a number", crate::syntax::format::expr(expr))),
        }
    }

    /// Lowers an expression; `next` reads every variable's next value (inside `d'`),
    /// `expected` is the enum a bare value belongs to if the context says so.
    fn lower(&self, expr: &Expr, next: bool, expected: Option<EnumId>) -> Result<Lowered, ReferenceError> {
        match &expr.kind {
            ExprKind::Number(text) => match text.parse::<Rational>() {
                Ok(value) => Ok(Lowered::Num(Term::Const(value))),
                Err(error) => unexpected(error),
            },
            ExprKind::Bool(value) => Ok(Lowered::Formula(Formula::Const(*value))),
            ExprKind::Name { name, primed } => self.name(name, next || *primed),
            ExprKind::Qualified { ty, value } => {
                let Some(Symbol::Enum(id)) = self.scope.lookup(&ty.name) else {
                    return unexpected(format!("`{}` is not an enum", ty.name));
                };
                match self.scope.enums[id.0].values.iter().position(|v| *v == value.name) {
                    Some(index) => Ok(Lowered::Enum(EnumTerm::Value(id, index), id)),
                    None => unexpected(format!("`{}` is not a value of `{}`", value.name, ty.name)),
                }
            }
            ExprKind::Turn => Ok(Lowered::Turn),
            ExprKind::Player(PlayerName::System) => Ok(Lowered::Player(Player::System)),
            ExprKind::Player(PlayerName::Environment) => Ok(Lowered::Player(Player::Environment)),
            ExprKind::Paren(inner) => self.lower(inner, next, expected),
            ExprKind::Unary { op: UnaryOp::Not, operand } => match self.lower(operand, next, None)? {
                Lowered::Formula(formula) => Ok(Lowered::Formula(Formula::Not(Box::new(formula)))),
                _ => unexpected("`!` of something that is not a formula"),
            },
            ExprKind::Unary { op: UnaryOp::Neg, operand } => {
                Ok(Lowered::Num(Term::Scale(Rational::one().neg(), Box::new(self.num(operand, next)?))))
            }
            ExprKind::Ite { cond, then, els } => {
                let Lowered::Formula(condition) = self.lower(cond, next, None)? else {
                    return unexpected("an `if` whose condition is not a formula");
                };
                let condition = Box::new(condition);
                match (self.lower(then, next, expected)?, self.lower(els, next, expected)?) {
                    (Lowered::Formula(a), Lowered::Formula(b)) => {
                        Ok(Lowered::Formula(Formula::Ite(condition, Box::new(a), Box::new(b))))
                    }
                    (Lowered::Num(a), Lowered::Num(b)) => {
                        Ok(Lowered::Num(Term::Ite(condition, Box::new(a), Box::new(b))))
                    }
                    (a, b) => {
                        let (a, b, id) = self.enum_pair(a, b, expected)?;
                        Ok(Lowered::Enum(EnumTerm::Ite(condition, Box::new(a), Box::new(b)), id))
                    }
                }
            }
            ExprKind::Binary { op, lhs, rhs } => match op.chain_level() {
                Some(_) => self.chain(expr, next),
                None => self.binary(*op, lhs, rhs, next),
            },
            ExprKind::Call { function, args } => self.call(&function.name, args, next),
            // A conjunct that constrains nothing (its effect is on the frame rule).
            ExprKind::Free { .. } => Ok(Lowered::Formula(Formula::Const(true))),
        }
    }

    /// language.md: `abs(t)` is `-t` where `t < 0` and `t` elsewhere; `min` (`max`)
    /// is the argument that is `<=` (`>=`) every other one, the first such if several
    /// are (they are then equal).
    fn call(&self, function: &str, args: &[Expr], next: bool) -> Result<Lowered, ReferenceError> {
        let mut terms = Vec::new();
        for arg in args {
            terms.push(self.num(arg, next)?);
        }
        let order = match (function, terms.len()) {
            ("abs", 1) => {
                let term = terms.remove(0);
                let negative = Formula::Compare(Comparison::Lt, term.clone(), Term::Const(Rational::zero()));
                let negated = Term::Scale(Rational::one().neg(), Box::new(term.clone()));
                return Ok(Lowered::Num(Term::Ite(Box::new(negative), Box::new(negated), Box::new(term))));
            }
            ("min", 2..) => Comparison::Le,
            ("max", 2..) => Comparison::Ge,
            _ => return unexpected(format!("`{function}` of {} arguments", terms.len())),
        };
        let Some(last) = terms.last() else {
            return unexpected("a function of no arguments");
        };
        let mut value = last.clone();
        for index in (0..terms.len() - 1).rev() {
            let mut beats_others = Vec::new();
            for (other, term) in terms.iter().enumerate() {
                if other != index {
                    beats_others.push(Formula::Compare(order, terms[index].clone(), term.clone()));
                }
            }
            value = Term::Ite(Box::new(Formula::And(beats_others)), Box::new(terms[index].clone()), Box::new(value));
        }
        Ok(Lowered::Num(value))
    }

    fn name(&self, name: &Ident, next: bool) -> Result<Lowered, ReferenceError> {
        let time = if next { Time::Next } else { Time::Current };
        match self.scope.lookup(&name.name) {
            Some(Symbol::Var(var)) => Ok(match self.scope.variables[var.0].sort {
                Sort::Bool => Lowered::Formula(Formula::BoolVar(var, time)),
                Sort::Int | Sort::Real => Lowered::Num(Term::Var(var, time)),
                Sort::Enum(id) => match self.scope.enums[id.0].first_integer {
                    // language.md: an integer output is a number. Its value, as the sum
                    // over its values `v` of `(if output == v then v else 0)`.
                    Some(lo) => {
                        let mut sum = Vec::new();
                        for (index, _) in self.scope.enums[id.0].values.iter().enumerate() {
                            let Some(number) = i64::try_from(index).ok().and_then(|index| lo.checked_add(index)) else {
                                return unexpected(format!("the values of `{}` beyond 64 bits", name.name));
                            };
                            let is_value = Formula::EnumEq(EnumTerm::Var(var, time), EnumTerm::Value(id, index));
                            sum.push(Term::Ite(
                                Box::new(is_value),
                                Box::new(Term::Const(Rational::from_i64(number))),
                                Box::new(Term::Const(Rational::zero())),
                            ));
                        }
                        Lowered::Num(Term::Add(sum))
                    }
                    None => Lowered::Enum(EnumTerm::Var(var, time), id),
                },
            }),
            Some(Symbol::Const(value)) => Ok(Lowered::Num(Term::Const(value))),
            Some(Symbol::Define(_)) => self.lower(self.definition(name)?, next, None),
            None if self.scope.enum_value(&name.name).is_some() => Ok(Lowered::Bare(name.name.clone())),
            _ => unexpected(format!("`{}` is not a value", name.name)),
        }
    }

    /// The enum value called `name`, of enum `wanted` if it has one, else the only one.
    fn bare(&self, name: &str, wanted: Option<EnumId>) -> Result<(EnumTerm, EnumId), ReferenceError> {
        let candidates = self.scope.enum_value(name).unwrap_or_default();
        let found = match wanted {
            Some(wanted) => candidates.iter().find(|(id, _)| *id == wanted).copied(),
            None if candidates.len() == 1 => Some(candidates[0]),
            None => None,
        };
        match found {
            Some((id, index)) => Ok((EnumTerm::Value(id, index), id)),
            None => unexpected(format!("which enum's `{name}` is meant is not clear")),
        }
    }

    /// Two enum operands of one enum, bare values resolved against the other side.
    fn enum_pair(
        &self,
        a: Lowered,
        b: Lowered,
        expected: Option<EnumId>,
    ) -> Result<(EnumTerm, EnumTerm, EnumId), ReferenceError> {
        match (a, b) {
            (Lowered::Enum(a, ida), Lowered::Enum(b, idb)) if ida == idb => Ok((a, b, ida)),
            (Lowered::Enum(a, id), Lowered::Bare(b)) => Ok((a, self.bare(&b, Some(id))?.0, id)),
            (Lowered::Bare(a), Lowered::Enum(b, id)) => Ok((self.bare(&a, Some(id))?.0, b, id)),
            (Lowered::Bare(a), Lowered::Bare(b)) => {
                let (a, id) = self.bare(&a, expected)?;
                Ok((a, self.bare(&b, Some(id))?.0, id))
            }
            _ => unexpected("operands of different types"),
        }
    }

    /// A left-deep chain of one level (`a && b && c`, `a - b + c`, `a * 2 / 3`), as one
    /// node over all its operands, in a loop (chains are as deep as they are long).
    fn chain(&self, expr: &Expr, next: bool) -> Result<Lowered, ReferenceError> {
        let (first, rest) = expr.chain();
        let Some(&(op, _)) = rest.first() else {
            return unexpected("an empty chain");
        };
        match op {
            BinaryOp::And | BinaryOp::Or => {
                let mut parts = vec![self.formula_in(first, next)?];
                for (_, operand) in rest {
                    parts.push(self.formula_in(operand, next)?);
                }
                Ok(Lowered::Formula(if op == BinaryOp::And { Formula::And(parts) } else { Formula::Or(parts) }))
            }
            BinaryOp::Add | BinaryOp::Sub => {
                let mut parts = vec![self.num(first, next)?];
                for (op, operand) in rest {
                    let term = self.num(operand, next)?;
                    parts.push(if op == BinaryOp::Sub {
                        Term::Scale(Rational::one().neg(), Box::new(term))
                    } else {
                        term
                    });
                }
                Ok(Lowered::Num(Term::Add(parts)))
            }
            _ => {
                let mut product = self.num(first, next)?;
                for (op, operand) in rest {
                    let term = self.num(operand, next)?;
                    product = match (op, constant(&product), constant(&term)) {
                        (BinaryOp::Mul, Some(factor), _) => Term::Scale(factor, Box::new(term)),
                        (BinaryOp::Mul, None, Some(factor)) => Term::Scale(factor, Box::new(product)),
                        (BinaryOp::Div, _, Some(divisor)) => match Rational::one().div(&divisor) {
                            Some(reciprocal) => Term::Scale(reciprocal, Box::new(product)),
                            None => return unexpected("a division by zero"),
                        },
                        (BinaryOp::Mod, _, Some(divisor)) => self.remainder(product, &divisor)?,
                        _ => return unexpected("a product of two variables"),
                    };
                }
                Ok(Lowered::Num(product))
            }
        }
    }

    /// language.md: `a % k` is the `r` in `0 <= r < k` with `a == k·q + r` for an
    /// integer q. Over the values `a` can take (its variables' ranges), that is
    /// `a - k·q` for the greatest q with `k·q <= a`, tried from the greatest multiple
    /// down.
    fn remainder(&self, dividend: Term, divisor: &Rational) -> Result<Term, ReferenceError> {
        let Some((least, greatest)) = self.values(&dividend) else {
            return unexpected("a `%` of a term without integer bounds");
        };
        let quotients = |value: &Rational| value.div(divisor).map(|q| q.floor());
        let (Some(low), Some(high)) = (quotients(&least), quotients(&greatest)) else {
            return unexpected("a `%` by zero");
        };
        let minus = |q: &num_bigint::BigInt| {
            let multiple = divisor.mul(&Rational::from_integer(q.clone()));
            Term::Add(vec![dividend.clone(), Term::Scale(Rational::one().neg(), Box::new(Term::Const(multiple)))])
        };
        let mut value = minus(&low);
        let mut q = low.clone();
        while q < high {
            q += 1;
            let multiple = Term::Const(divisor.mul(&Rational::from_integer(q.clone())));
            let reaches = Formula::Compare(Comparison::Ge, dividend.clone(), multiple);
            value = Term::Ite(Box::new(reaches), Box::new(minus(&q)), Box::new(value));
        }
        Ok(value)
    }

    /// The least and greatest value a term can take in the variables' ranges, if
    /// every variable in it has one (an interval walk, exact for each piece).
    fn values(&self, term: &Term) -> Option<(Rational, Rational)> {
        match term {
            Term::Const(value) => Some((value.clone(), value.clone())),
            Term::Var(var, _) => self.scope.variables[var.0].range.clone(),
            Term::Add(parts) => {
                let mut sum = (Rational::zero(), Rational::zero());
                for part in parts {
                    let (low, high) = self.values(part)?;
                    sum = (sum.0.add(&low), sum.1.add(&high));
                }
                Some(sum)
            }
            Term::Scale(factor, inner) => {
                let (low, high) = self.values(inner)?;
                let (a, b) = (factor.mul(&low), factor.mul(&high));
                Some(if a <= b { (a, b) } else { (b, a) })
            }
            Term::Ite(_, then, els) => {
                let (a, b) = (self.values(then)?, self.values(els)?);
                Some((a.0.min(b.0), a.1.max(b.1)))
            }
        }
    }

    fn formula_in(&self, expr: &Expr, next: bool) -> Result<Formula, ReferenceError> {
        match self.lower(expr, next, None)? {
            Lowered::Formula(formula) => Ok(formula),
            _ => unexpected(format!("`{}` is not a formula", crate::syntax::format::expr(expr))),
        }
    }

    /// `=>`, `<=>` and the comparisons.
    fn binary(&self, op: BinaryOp, lhs: &Expr, rhs: &Expr, next: bool) -> Result<Lowered, ReferenceError> {
        // language.md: `a <= b < c` (no parentheses around `a <= b`) is
        // `a <= b && b < c`: the left comparison, and its right side compared on.
        if let ExprKind::Binary { op: inner, rhs: middle, .. } = &lhs.kind {
            if op.is_comparison() && inner.is_comparison() {
                let Lowered::Formula(left) = self.lower(lhs, next, None)? else {
                    return unexpected("a chained comparison that is not a formula");
                };
                let Lowered::Formula(right) = self.binary(op, middle, rhs, next)? else {
                    return unexpected("a chained comparison that is not a formula");
                };
                return Ok(Lowered::Formula(Formula::And(vec![left, right])));
            }
        }
        let left = self.lower(lhs, next, None)?;
        let expected = match &left {
            Lowered::Enum(_, id) => Some(*id),
            _ => None,
        };
        let right = self.lower(rhs, next, expected)?;
        let comparison = match op {
            BinaryOp::Eq => Comparison::Eq,
            BinaryOp::Ne => Comparison::Ne,
            BinaryOp::Lt => Comparison::Lt,
            BinaryOp::Le => Comparison::Le,
            BinaryOp::Gt => Comparison::Gt,
            BinaryOp::Ge => Comparison::Ge,
            BinaryOp::Implies | BinaryOp::Iff => {
                let (Lowered::Formula(a), Lowered::Formula(b)) = (left, right) else {
                    return unexpected("`=>` or `<=>` of something that is not a formula");
                };
                let (a, b) = (Box::new(a), Box::new(b));
                return Ok(Lowered::Formula(if op == BinaryOp::Implies {
                    Formula::Implies(a, b)
                } else {
                    Formula::Iff(a, b)
                }));
            }
            _ => return unexpected("a chain operator outside a chain"),
        };
        let negated = comparison == Comparison::Ne;
        let equality = matches!(comparison, Comparison::Eq | Comparison::Ne);
        let not = |formula: Formula| if negated { Formula::Not(Box::new(formula)) } else { formula };
        Ok(Lowered::Formula(match (left, right) {
            (Lowered::Num(a), Lowered::Num(b)) => Formula::Compare(comparison, a, b),
            (Lowered::Formula(a), Lowered::Formula(b)) if equality => not(Formula::Iff(Box::new(a), Box::new(b))),
            (Lowered::Turn, Lowered::Player(player)) | (Lowered::Player(player), Lowered::Turn) if equality => {
                not(Formula::Turn(player))
            }
            (a, b) if equality => {
                let (a, b, _) = self.enum_pair(a, b, None)?;
                not(Formula::EnumEq(a, b))
            }
            _ => return unexpected("a comparison of operands of different types"),
        }))
    }
}

/// The value of a term without variables, evaluated exactly.
fn constant(term: &Term) -> Option<Rational> {
    let mut has_variable = false;
    term.for_each_var(&mut |_, _| has_variable = true);
    (!has_variable).then(|| eval_term(term, &Valuation::current(&[], Player::System)))
}

/// `formula` with every current output replaced by the letter's value (output, its
/// enum, the value's index), nothing folded.
fn at_letter(formula: &Formula, letter: &[(VarId, EnumId, usize)]) -> Formula {
    let recurse = |inner: &Formula| Box::new(at_letter(inner, letter));
    match formula {
        Formula::Const(_) | Formula::BoolVar(..) | Formula::Turn(_) => formula.clone(),
        Formula::Not(inner) => Formula::Not(recurse(inner)),
        Formula::And(parts) => Formula::And(parts.iter().map(|part| at_letter(part, letter)).collect()),
        Formula::Or(parts) => Formula::Or(parts.iter().map(|part| at_letter(part, letter)).collect()),
        Formula::Implies(a, b) => Formula::Implies(recurse(a), recurse(b)),
        Formula::Iff(a, b) => Formula::Iff(recurse(a), recurse(b)),
        Formula::Ite(c, a, b) => Formula::Ite(recurse(c), recurse(a), recurse(b)),
        Formula::Compare(op, a, b) => Formula::Compare(*op, term_at_letter(a, letter), term_at_letter(b, letter)),
        Formula::EnumEq(a, b) => Formula::EnumEq(enum_at_letter(a, letter), enum_at_letter(b, letter)),
    }
}

fn term_at_letter(term: &Term, letter: &[(VarId, EnumId, usize)]) -> Term {
    match term {
        Term::Const(_) | Term::Var(..) => term.clone(),
        Term::Add(parts) => Term::Add(parts.iter().map(|part| term_at_letter(part, letter)).collect()),
        Term::Scale(factor, inner) => Term::Scale(factor.clone(), Box::new(term_at_letter(inner, letter))),
        Term::Ite(c, a, b) => Term::Ite(
            Box::new(at_letter(c, letter)),
            Box::new(term_at_letter(a, letter)),
            Box::new(term_at_letter(b, letter)),
        ),
    }
}

fn enum_at_letter(term: &EnumTerm, letter: &[(VarId, EnumId, usize)]) -> EnumTerm {
    match term {
        EnumTerm::Var(var, Time::Current) => match letter.iter().find(|(output, ..)| output == var) {
            Some(&(_, id, value)) => EnumTerm::Value(id, value),
            None => term.clone(),
        },
        EnumTerm::Value(..) | EnumTerm::Var(..) => term.clone(),
        EnumTerm::Ite(c, a, b) => EnumTerm::Ite(
            Box::new(at_letter(c, letter)),
            Box::new(enum_at_letter(a, letter)),
            Box::new(enum_at_letter(b, letter)),
        ),
    }
}

fn at_letter_value(value: &UpdateValue, letter: &[(VarId, EnumId, usize)]) -> UpdateValue {
    match value {
        UpdateValue::Bool(formula) => UpdateValue::Bool(at_letter(formula, letter)),
        UpdateValue::Num(term) => UpdateValue::Num(term_at_letter(term, letter)),
        UpdateValue::Enum(term) => UpdateValue::Enum(enum_at_letter(term, letter)),
    }
}

/// `x' == x` (`<=>` for bools).
fn keep(var: VarId, sort: Sort) -> Formula {
    match sort {
        Sort::Bool => {
            Formula::Iff(Box::new(Formula::BoolVar(var, Time::Next)), Box::new(Formula::BoolVar(var, Time::Current)))
        }
        Sort::Enum(_) => Formula::EnumEq(EnumTerm::Var(var, Time::Next), EnumTerm::Var(var, Time::Current)),
        Sort::Int | Sort::Real => {
            Formula::Compare(Comparison::Eq, Term::Var(var, Time::Next), Term::Var(var, Time::Current))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn both(source: &str) -> (Game, Game) {
        let (parsed, checked) = super::super::check_source(source);
        let game = checked.game.expect("the model checks");
        (game, lower_as_written(&parsed.model).expect("the reference lowers it"))
    }

    const FRAME: &str = "\
game frame
const k = 0
enum Move { stay }
input x: int[0..3]
input y: int[0..3]
output u: Move
observe x always
observe y always
init x == 0 && y == 0
environment { when true: x' == x + k * (y' - y) }
always not y >= 2
";

    /// `observe t within 1/2`: both lowerings see only the reading, bound it in `init`
    /// and after every move, and do not keep it by the frame rule.
    #[test]
    fn a_noisy_sensor_is_a_reading_within_its_bound() {
        let source = "\
game noisy
enum Heat { off, on }
input t: real
output h: Heat
observe t within 1/2
init t == 20 && h == off
environment { when h == on: t' == t + 1 when h == off: t' == t - 1 }
always not t > 24
";
        let (game, reference) = both(source);
        for lowered in [&game, &reference] {
            let t = lowered.var_named("t").expect("t");
            let reading = lowered.var_named("t_reading").expect("the reading is a variable");
            assert_eq!(lowered.var(reading).role, Role::Input);
            let seen =
                |var: VarId| lowered.sensors.iter().find(|sensor| sensor.var == var).map(|s| s.condition.clone());
            assert_eq!(seen(t), Some(Formula::Const(false)), "t itself is not seen");
            assert_eq!(seen(reading), Some(Formula::Const(true)), "its reading is");
            let state = |value: i64, read: &str| {
                let mut values = vec![Value::Num(Rational::zero()); lowered.variables.len()];
                values[t.0] = Value::Num(Rational::from_integer(value.into()));
                values[reading.0] = Value::Num(read.parse::<Rational>().expect("a number"));
                values[lowered.var_named("h").expect("h").0] = Value::Enum(0);
                values
            };
            let initial =
                |values: &[Value]| eval_formula(&lowered.init, &Valuation::new(values, values, Player::System));
            assert!(initial(&state(20, "20.5")), "a reading 0.5 off is possible initially");
            assert!(!initial(&state(20, "20.6")), "a reading 0.6 off is not");
            let moves = |from: &[Value], to: &[Value]| {
                lowered.environment.iter().any(|branch| {
                    let valuation = Valuation::new(from, to, Player::Environment);
                    eval_formula(&branch.guard, &valuation) && eval_formula(&branch.update, &valuation)
                })
            };
            // With the heater off t falls to 19; the reading is new (not kept at 20).
            assert!(moves(&state(20, "20"), &state(19, "18.5")), "a new reading within the bound");
            assert!(!moves(&state(20, "20"), &state(19, "20")), "the old reading is not kept when it is 1 off");
        }
    }

    #[test]
    fn a_cancelled_prime_still_counts_as_mentioned() {
        let (_, reference) = both(FRAME);
        // Only the update as written: `k * (y' - y)` mentions `y'`, so nothing is kept.
        let Formula::And(parts) = &reference.environment[0].update else { panic!("an update is a conjunction") };
        assert_eq!(parts.len(), 1, "{parts:?}");
    }

    #[test]
    fn turn_in_a_disjunction_counts_as_mentioned() {
        let source = FRAME.replace("init x == 0 && y == 0", "init x == 0 && (turn == environment || true)");
        let (_, reference) = both(&source);
        let Formula::And(parts) = &reference.init else { panic!("init is a conjunction") };
        assert!(!parts.contains(&Formula::Turn(Player::System)), "{parts:?}");
        let plain = FRAME.replace("init x == 0 && y == 0", "init x == 0");
        let (_, reference) = both(&plain);
        let Formula::And(parts) = &reference.init else { panic!("init is a conjunction") };
        assert!(parts.contains(&Formula::Turn(Player::System)), "{parts:?}");
    }

    #[test]
    fn a_primed_definition_mentions_what_its_body_mentions() {
        let source = FRAME
            .replace("const k = 0\n", "define moved = y > x\n")
            .replace("x' == x + k * (y' - y)", "x' == x || moved'");
        let (_, reference) = both(&source);
        let Formula::And(parts) = &reference.environment[0].update else { panic!("an update is a conjunction") };
        assert_eq!(parts.len(), 1, "x and y are primed through `moved'`: {parts:?}");
        let unprimed = source.replace("moved'", "moved");
        let (_, reference) = both(&unprimed);
        let Formula::And(parts) = &reference.environment[0].update else { panic!("an update is a conjunction") };
        assert_eq!(parts.len(), 2, "y is kept: {parts:?}");
    }

    #[test]
    fn the_alphabet_and_guards_follow_the_checker_on_an_example() {
        let (game, reference) = both(include_str!("../../examples/multi_output.psg"));
        assert_eq!(game.alphabet, reference.alphabet);
        assert_eq!(game.system_guards.len(), reference.system_guards.len());
        assert_eq!(game.variables, reference.variables);
    }
}
