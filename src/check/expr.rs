//! Lowering of expressions: name resolution, type inference, linearity and the rules
//! of where each kind of variable may appear ([`Place`]).

use crate::diagnostic::Diagnostic;
use crate::ir::measure::{measure, Measure, Node};
use crate::ir::{Comparison, EnumId, EnumTerm, EnumType, Formula, Player, Rational, Role, Sort, Term, Time, VarId};
use crate::syntax::ast::{BinaryOp, Expr, ExprKind, Ident, PlayerName, UnaryOp};

/// The most IR nodes one expression may copy in from definitions (E0132); a chain of
/// 10⁵ comparisons has about 3·10⁵.
pub const MAX_EXPANSION: usize = 1_000_000;

/// The most bits an exact constant (or constant factor) may have (E0134): about 308
/// decimal digits.
pub const MAX_CONSTANT_BITS: u64 = 1024;

/// The deepest a definition's formula may be with the definitions it uses expanded
/// (E0133). One expression is at most [`crate::syntax::ast::MAX_NESTING`] deep, so
/// every formula stays within a few times this, well inside the stack of the
/// recursive stages.
pub const MAX_DEFINITION_DEPTH: usize = 512;
use crate::syntax::Span;

use super::mentions::Mentions;
use super::scope::{Definition, Scope, Symbol};

/// Where an expression stands; decides which variables, primes and `turn` it may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// `const`, range bounds: numbers only.
    Constant,
    /// A `define` body: anything; checked again where the definition is used.
    Definition,
    /// `observe ... when`, predicate sensors: current inputs.
    SensorCondition,
    /// `init`: current inputs, outputs, `turn`.
    Init,
    /// The formula of an `allow` clause: the outputs (the chosen value).
    SystemChoice,
    /// The `when` of an `allow` clause: outputs and always-observed inputs.
    SystemGuard,
    /// The condition and the values of a system update (`when u == inc: n' == n + 1`):
    /// the outputs (the letter being chosen) and current inputs, no primes.
    SystemUpdate,
    /// The guard of an environment branch: current inputs and outputs.
    EnvironmentGuard,
    /// The body of an environment branch: current and primed inputs, current outputs.
    EnvironmentUpdate,
    /// `always not`: current inputs, outputs, `turn`.
    Spec,
    /// `hint`: current inputs, outputs, `turn`, as a specification.
    Hint,
    /// `eventually`, `always eventually`, `eventually always`: current inputs, outputs,
    /// `turn`, as a specification.
    Reach,
}

impl Place {
    fn description(self) -> &'static str {
        match self {
            Place::Constant => "a constant expression",
            Place::Definition => "a definition",
            Place::SensorCondition => "a sensor formula",
            Place::Init => "the initial condition",
            Place::SystemChoice => "the output formula of an `allow` clause",
            Place::SystemGuard => "a system guard",
            Place::SystemUpdate => "a system update's condition or value",
            Place::EnvironmentGuard => "an environment guard",
            Place::EnvironmentUpdate => "an environment update",
            Place::Spec => "a specification",
            Place::Hint => "a hint",
            Place::Reach => "a goal",
        }
    }

    fn allows_turn(self) -> bool {
        matches!(self, Place::Definition | Place::Init | Place::Spec | Place::Hint | Place::Reach)
    }

    /// Why a variable may not be read here, if it may not.
    fn forbids(self, role: Role, time: Time) -> Option<Forbidden> {
        match (self, role, time) {
            (Place::Definition, _, _) => None,
            (Place::Constant, _, _) => Some(Forbidden::NotConstant),
            (Place::EnvironmentUpdate, Role::Input, _) => None,
            (Place::EnvironmentUpdate, Role::Output, Time::Next) => Some(Forbidden::PrimedOutput),
            (_, _, Time::Next) => Some(Forbidden::Prime),
            (Place::SensorCondition, Role::Output, _) => Some(Forbidden::Role),
            (Place::SystemChoice, Role::Input, _) => Some(Forbidden::Role),
            _ => None,
        }
    }
}

enum Forbidden {
    NotConstant,
    Prime,
    PrimedOutput,
    Role,
}

/// A variable read, with where it was read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Use {
    pub var: VarId,
    pub time: Time,
    pub span: Span,
}

/// A lowered expression with its type.
#[derive(Debug, Clone)]
pub enum Typed {
    Formula(Formula),
    Num(Term),
    Enum(EnumTerm, EnumId),
    /// A bare enum value whose enum is not known yet: the candidates.
    Value(Vec<(EnumId, usize)>, String),
    /// `turn`, which only makes sense compared with a player.
    Turn,
    Player(Player),
}

impl Typed {
    /// The size and depth of the IR this stands for (see [`crate::ir::measure`]).
    pub fn measure(&self, cap: usize) -> Measure {
        match self {
            Typed::Formula(formula) => measure(Node::Formula(formula), cap),
            Typed::Num(term) => measure(Node::Term(term), cap),
            Typed::Enum(term, _) => measure(Node::Enum(term), cap),
            Typed::Value(..) | Typed::Turn | Typed::Player(_) => Measure { size: 1, depth: 1 },
        }
    }

    pub fn describe(&self) -> String {
        match self {
            Typed::Formula(_) => "a formula".to_string(),
            Typed::Num(_) => "a number".to_string(),
            Typed::Enum(..) => "an enum value".to_string(),
            Typed::Value(_, name) => format!("the enum value `{name}`"),
            Typed::Turn => "`turn`".to_string(),
            Typed::Player(_) => "a player".to_string(),
        }
    }

    fn shift_to_next(self) -> Typed {
        match self {
            Typed::Formula(f) => Typed::Formula(shift_formula(f)),
            Typed::Num(t) => Typed::Num(shift_term(t)),
            Typed::Enum(t, id) => Typed::Enum(shift_enum(t), id),
            other => other,
        }
    }
}

fn shift_formula(formula: Formula) -> Formula {
    match formula {
        Formula::BoolVar(var, _) => Formula::BoolVar(var, Time::Next),
        Formula::Not(inner) => Formula::Not(Box::new(shift_formula(*inner))),
        Formula::And(parts) => Formula::And(parts.into_iter().map(shift_formula).collect()),
        Formula::Or(parts) => Formula::Or(parts.into_iter().map(shift_formula).collect()),
        Formula::Implies(a, b) => Formula::Implies(Box::new(shift_formula(*a)), Box::new(shift_formula(*b))),
        Formula::Iff(a, b) => Formula::Iff(Box::new(shift_formula(*a)), Box::new(shift_formula(*b))),
        Formula::Compare(op, a, b) => Formula::Compare(op, shift_term(a), shift_term(b)),
        Formula::EnumEq(a, b) => Formula::EnumEq(shift_enum(a), shift_enum(b)),
        Formula::Ite(c, a, b) => {
            Formula::Ite(Box::new(shift_formula(*c)), Box::new(shift_formula(*a)), Box::new(shift_formula(*b)))
        }
        other @ (Formula::Const(_) | Formula::Turn(_)) => other,
    }
}

fn shift_term(term: Term) -> Term {
    match term {
        Term::Var(var, _) => Term::Var(var, Time::Next),
        Term::Add(parts) => Term::Add(parts.into_iter().map(shift_term).collect()),
        Term::Scale(factor, inner) => Term::Scale(factor, Box::new(shift_term(*inner))),
        Term::Ite(c, a, b) => {
            Term::Ite(Box::new(shift_formula(*c)), Box::new(shift_term(*a)), Box::new(shift_term(*b)))
        }
        other @ Term::Const(_) => other,
    }
}

fn shift_enum(term: EnumTerm) -> EnumTerm {
    match term {
        EnumTerm::Var(var, _) => EnumTerm::Var(var, Time::Next),
        EnumTerm::Ite(c, a, b) => {
            EnumTerm::Ite(Box::new(shift_formula(*c)), Box::new(shift_enum(*a)), Box::new(shift_enum(*b)))
        }
        other @ EnumTerm::Value(..) => other,
    }
}

/// Lowers expressions in one place, collecting diagnostics and variable uses.
pub struct Lowerer<'a> {
    scope: &'a Scope,
    place: Place,
    diagnostics: &'a mut Vec<Diagnostic>,
    uses: Vec<Use>,
    /// The enum a bare value is expected to belong to, from the other side of `==`.
    expected_enum: Option<EnumId>,
    /// Where a variable was named directly (not through a definition), for messages
    /// that can name it.
    direct: Vec<(Span, VarId, Time)>,
    /// IR nodes copied in from definitions so far, limited by [`MAX_EXPANSION`].
    inlined: usize,
    /// Whether `turn` was named, directly or through a definition, as written (see
    /// [`super::mentions`]).
    turn: bool,
    /// Where `free x` may stand: the conjuncts of the environment branch being lowered.
    free_allowed: Vec<Span>,
}

impl<'a> Lowerer<'a> {
    pub fn new(scope: &'a Scope, place: Place, diagnostics: &'a mut Vec<Diagnostic>) -> Self {
        Lowerer {
            scope,
            place,
            diagnostics,
            uses: Vec::new(),
            expected_enum: None,
            direct: Vec::new(),
            inlined: 0,
            turn: false,
            free_allowed: Vec::new(),
        }
    }

    /// Lets `free x` stand at these spans (the top-level conjuncts of an environment
    /// branch's update).
    pub fn allow_free(&mut self, spans: Vec<Span>) {
        self.free_allowed = spans;
    }

    /// What the expressions lowered so far mention as written, before folding: the rules
    /// that depend on mentions (frame rule, turn in `init`) read only this.
    pub fn take_mentions(&mut self) -> Mentions {
        Mentions { reads: std::mem::take(&mut self.uses), turn: std::mem::take(&mut self.turn) }
    }

    /// The variables read so far (with their spans), in order.
    pub fn take_uses(&mut self) -> Vec<Use> {
        std::mem::take(&mut self.uses)
    }

    fn error(&mut self, diagnostic: Diagnostic) -> Option<Typed> {
        self.diagnostics.push(diagnostic);
        None
    }

    /// The variable named directly at `span`, with how it is written (`x` or `x'`).
    fn direct_variable(&self, span: Span) -> Option<(&crate::ir::Variable, String)> {
        let &(_, var, time) = self.direct.iter().find(|(at, _, _)| *at == span)?;
        let variable = self.scope.variables.get(var.0)?;
        let written = if time == Time::Next { format!("{}'", variable.name) } else { variable.name.clone() };
        Some((variable, written))
    }

    /// "`x` is a real input" for a variable named at `span`, else "this is a number".
    fn what_is(&self, typed: &Typed, span: Span) -> String {
        match typed {
            Typed::Num(Term::Var(..)) | Typed::Formula(Formula::BoolVar(..)) | Typed::Enum(EnumTerm::Var(..), _) => {
                self.direct_variable(span)
                    .map(|(variable, written)| format!("`{written}` is {}", describe_variable(self.scope, variable)))
            }
            _ => None,
        }
        .unwrap_or_else(|| format!("this is {}", typed.describe()))
    }

    fn mismatch(&mut self, wanted: &str, found: &Typed, span: Span, context: &str) -> Option<Typed> {
        let named = match found {
            Typed::Num(Term::Var(..)) | Typed::Formula(Formula::BoolVar(..)) | Typed::Enum(EnumTerm::Var(..), _) => {
                self.direct_variable(span).map(|(variable, written)| (describe_variable(self.scope, variable), written))
            }
            _ => None,
        };
        let label = self.what_is(found, span);
        let diagnostic =
            Diagnostic::error("E0103", format!("expected {wanted}, found {}", found.describe()), span, label)
                .with_note(context.to_string());
        let diagnostic = match found {
            Typed::Num(_) if wanted == "a formula" => {
                let example = named.as_ref().map_or("x", |(_, written)| written.as_str());
                diagnostic.with_help(format!("compare it with something, e.g. `{example} <= 0`"))
            }
            Typed::Turn => diagnostic.with_help("compare the turn with a player: `turn == system`"),
            _ => diagnostic,
        };
        self.error(diagnostic)
    }

    pub fn expect_formula(&mut self, typed: Typed, span: Span) -> Option<Formula> {
        match typed {
            Typed::Formula(formula) => Some(formula),
            other => {
                self.mismatch(
                    "a formula",
                    &other,
                    span,
                    "a formula is a comparison, a bool variable, or formulas joined by && || ! => <=>",
                );
                None
            }
        }
    }

    fn expect_num(&mut self, typed: Typed, span: Span) -> Option<Term> {
        match typed {
            Typed::Num(term) => Some(term),
            other => {
                self.mismatch("a number", &other, span, "arithmetic works on `real` and `int` variables and constants");
                None
            }
        }
    }

    /// Resolves what is left open after lowering a whole definition body.
    pub fn settle(&mut self, typed: Typed, span: Span) -> Option<Typed> {
        match typed {
            Typed::Value(candidates, name) => self
                .single_value(&candidates, &name, span)
                .map(|(id, index)| Typed::Enum(EnumTerm::Value(id, index), id)),
            Typed::Turn | Typed::Player(_) => self.error(
                Diagnostic::error("E0121", "a definition cannot be `turn` or a player alone", span, "incomplete")
                    .with_help("define the whole comparison: `define mine = turn == system`"),
            ),
            other => Some(other),
        }
    }

    fn single_value(&mut self, candidates: &[(EnumId, usize)], name: &str, span: Span) -> Option<(EnumId, usize)> {
        if candidates.len() == 1 {
            return Some(candidates[0]);
        }
        let enums: Vec<String> =
            candidates.iter().map(|(id, _)| format!("`{}.{name}`", self.scope.enums[id.0].name)).collect();
        self.error(
            Diagnostic::error("E0118", format!("`{name}` is a value of several enums"), span, "which enum is meant?")
                .with_help(format!("write {}", enums.join(" or "))),
        );
        None
    }

    /// Lowers an expression, or reports why it is ill-formed.
    ///
    /// This is the recursive step of lowering, so it is kept small: every arm that
    /// builds a diagnostic or a compound result is a function of its own, so that an
    /// unoptimised build's frame (where every temporary of every arm gets a slot) stays
    /// small and [`crate::syntax::ast::MAX_NESTING`] levels fit in a 2 MiB thread.
    pub fn lower(&mut self, expr: &Expr) -> Option<Typed> {
        match &expr.kind {
            ExprKind::Paren(inner) => self.lower(inner),
            ExprKind::Unary { op, operand } => self.unary(*op, operand),
            ExprKind::Binary { op, lhs, rhs } => self.binary(*op, lhs, rhs, expr.span),
            ExprKind::Ite { cond, then, els } => self.ite(cond, then, els),
            ExprKind::Call { function, args } => self.call(function, args, expr.span),
            _ => self.leaf(expr),
        }
    }

    #[inline(never)]
    fn unary(&mut self, op: UnaryOp, operand: &Expr) -> Option<Typed> {
        let inner = self.lower(operand)?;
        match op {
            UnaryOp::Not => {
                let formula = self.expect_formula(inner, operand.span)?;
                Some(Typed::Formula(formula.negate()))
            }
            UnaryOp::Neg => {
                let term = self.expect_num(inner, operand.span)?;
                Some(Typed::Num(scale(Rational::one().neg(), term)))
            }
        }
    }

    #[inline(never)]
    fn ite(&mut self, cond: &Expr, then: &Expr, els: &Expr) -> Option<Typed> {
        let condition = self.lower(cond).and_then(|c| self.expect_formula(c, cond.span));
        let a = self.lower(then);
        let b = self.lower(els);
        let (condition, a, b) = (condition?, a?, b?);
        let condition = Box::new(condition);
        match (a, b) {
            (Typed::Formula(a), Typed::Formula(b)) => {
                Some(Typed::Formula(Formula::Ite(condition, Box::new(a), Box::new(b))))
            }
            (Typed::Num(a), Typed::Num(b)) => Some(Typed::Num(Term::Ite(condition, Box::new(a), Box::new(b)))),
            (a, b) => {
                let (a, ida) = self.enum_operand(a, self.expected_enum, then.span)?;
                let (b, idb) = self.enum_operand(b, Some(ida), els.span)?;
                if ida != idb {
                    return self.enum_mismatch((ida, then.span), (idb, els.span));
                }
                Some(Typed::Enum(EnumTerm::Ite(condition, Box::new(a), Box::new(b)), ida))
            }
        }
    }

    /// `abs(t)`, `min(a, b, ...)` and `max(a, b, ...)` over numbers, lowered to
    /// `if ... then ... else ...` terms (folded when every argument is a constant, so
    /// that they may stand in `const` and range bounds).
    #[inline(never)]
    fn call(&mut self, function: &Ident, args: &[Expr], span: Span) -> Option<Typed> {
        let Some(builtin) = Builtin::named(&function.name) else {
            let mut diagnostic = Diagnostic::error(
                "E0141",
                format!("`{}` is not a function", function.name),
                function.span,
                "unknown function",
            )
            .with_note("the functions are `abs(t)`, `min(a, b, ...)` and `max(a, b, ...)`, over numbers");
            if let Some(best) = crate::diagnostic::closest(&function.name, BUILTINS.iter().map(|(name, _)| *name)) {
                diagnostic = diagnostic.with_help(format!("did you mean `{best}`?"));
            }
            return self.error(diagnostic);
        };
        if !builtin.takes(args.len()) {
            return self.error(
                Diagnostic::error(
                    "E0142",
                    format!("`{}` takes {}, not {}", function.name, builtin.arity(), args.len()),
                    span,
                    "wrong number of arguments",
                )
                .with_help(builtin.example()),
            );
        }
        let mut terms = Vec::new();
        for arg in args {
            let term = self.lower(arg).and_then(|typed| self.expect_num(typed, arg.span));
            terms.push(term);
        }
        let mut terms: Vec<Term> = terms.into_iter().collect::<Option<_>>()?;
        // `abs` copies its argument three times and `min`/`max` each argument once
        // per other one: refuse a result past the limit before building it (nested
        // `abs(abs(...))` would grow by a factor of three a level).
        let sizes: usize =
            terms.iter().map(|term| measure(Node::Term(term), MAX_EXPANSION).size).fold(0, usize::saturating_add);
        let copies = if builtin == Builtin::Abs { 3 } else { terms.len() };
        if sizes.saturating_mul(copies) > MAX_EXPANSION {
            return self.error(too_large_to_write_out(span, &function.name));
        }
        let constants: Option<Vec<&Rational>> = terms
            .iter()
            .map(|term| match term {
                Term::Const(value) => Some(value),
                _ => None,
            })
            .collect();
        if let Some(values) = constants {
            let value = match builtin {
                Builtin::Abs => values[0].abs(),
                Builtin::Min => values.iter().copied().min().cloned().unwrap_or_else(Rational::zero),
                Builtin::Max => values.iter().copied().max().cloned().unwrap_or_else(Rational::zero),
            };
            return Some(Typed::Num(Term::Const(value)));
        }
        Some(Typed::Num(match builtin {
            Builtin::Abs => {
                let term = terms.swap_remove(0);
                let negative = scale(Rational::one().neg(), term.clone());
                let positive = Formula::Compare(Comparison::Ge, term.clone(), Term::Const(Rational::zero()));
                Term::Ite(Box::new(positive), Box::new(term), Box::new(negative))
            }
            Builtin::Min => extremum(terms, Comparison::Le),
            Builtin::Max => extremum(terms, Comparison::Ge),
        }))
    }

    /// The expressions without sub-expressions.
    #[inline(never)]
    fn leaf(&mut self, expr: &Expr) -> Option<Typed> {
        let span = expr.span;
        match &expr.kind {
            // More digits than the limit allows in bits cannot be within it (a digit
            // is more than 3 bits); checked before the parse, which is not linear.
            ExprKind::Number(text) if text.len() as u64 > MAX_CONSTANT_BITS / 3 => {
                self.error(constant_too_large(span, text.len() as u64 * 10 / 3))
            }
            ExprKind::Number(text) => match text.parse::<Rational>() {
                Ok(value) => Some(Typed::Num(Term::Const(value))),
                Err(message) => self.error(Diagnostic::error("E0103", message, span, "not a number")),
            },
            ExprKind::Bool(value) => Some(Typed::Formula(Formula::Const(*value))),
            ExprKind::Name { name, primed } => self.name(name, *primed),
            ExprKind::Qualified { ty, value } => self.qualified(ty, value),
            ExprKind::Free { var } => self.free(var, span),
            ExprKind::Turn => {
                if self.place.allows_turn() {
                    self.turn = true;
                    Some(Typed::Turn)
                } else {
                    self.error(
                        Diagnostic::error(
                            "E0121",
                            format!("`turn` cannot be used in {}", self.place.description()),
                            span,
                            "not allowed here",
                        )
                        .with_note("here the turn is already known: system guards apply on the system's turn and environment branches on the environment's, so a test of `turn` would be constant")
                        .with_help("`turn` may appear in `init`, `always not` and `define`"),
                    )
                }
            }
            ExprKind::Player(player) => Some(Typed::Player(match player {
                PlayerName::System => Player::System,
                PlayerName::Environment => Player::Environment,
            })),
            ExprKind::Paren(_)
            | ExprKind::Unary { .. }
            | ExprKind::Binary { .. }
            | ExprKind::Ite { .. }
            | ExprKind::Call { .. } => self.lower(expr),
        }
    }

    /// `free x` in an environment branch: true, and `x'` counts as mentioned, so the
    /// frame rule does not keep `x` (semantics.md): `x` takes any value its type and
    /// range allow.
    #[inline(never)]
    fn free(&mut self, var: &Ident, span: Span) -> Option<Typed> {
        if !self.free_allowed.contains(&span) {
            let diagnostic = Diagnostic::error(
                "E0143",
                format!("`free {}` can only be a conjunct of an environment branch", var.name),
                span,
                format!("not allowed in {}", self.place.description()),
            )
            .with_help(format!(
                "write it after the `:` of a `when` branch, joined by `&&`: `when G: ... && free {}`",
                var.name
            ));
            return self.error(if self.place == Place::EnvironmentUpdate {
                diagnostic.with_note(
                    "a `free` under `!`, `||`, `=>` or `if` would not say which moves keep the input; \
                     the plain `environment FORMULA` form has no frame rule, so an input it does not prime is free already",
                )
            } else {
                diagnostic
            });
        }
        match self.scope.lookup(&var.name) {
            Some(Symbol::Var(id)) if self.scope.broken.contains(&id) => None,
            Some(Symbol::Var(id)) if self.scope.variables[id.0].role == Role::Input => {
                self.uses.push(Use { var: id, time: Time::Next, span });
                Some(Typed::Formula(Formula::Const(true)))
            }
            Some(Symbol::Var(_)) => self.error(
                Diagnostic::error(
                    "E0106",
                    format!("the environment cannot change the output `{}`", var.name),
                    var.span,
                    "outputs are written by the system",
                )
                .with_note("outputs keep their value during the environment's move; only inputs can be `free`"),
            ),
            Some(Symbol::Broken) => None,
            None if self.scope.enum_value(&var.name).is_none() => {
                let diagnostic = self.scope.undeclared_input(var);
                self.error(diagnostic)
            }
            _ => self.error(
                Diagnostic::error("E0143", format!("`{}` is not an input", var.name), var.span, "not an input")
                    .with_help("`free` names an input whose next value the branch leaves open"),
            ),
        }
    }

    /// E0130, with each side labelled with its enum.
    fn enum_mismatch(&mut self, (a, aspan): (EnumId, Span), (b, bspan): (EnumId, Span)) -> Option<Typed> {
        let (Some(first), Some(second)) = (self.scope.enums.get(a.0), self.scope.enums.get(b.0)) else {
            return None;
        };
        let shared: Vec<&str> =
            first.values.iter().filter(|value| second.values.contains(value)).map(String::as_str).collect();
        let mut diagnostic = Diagnostic::error(
            "E0130",
            format!("cannot compare a `{}` with a `{}`", first.name, second.name),
            aspan,
            format!("a `{}`", first.name),
        )
        .with_label(bspan, format!("a `{}`", second.name));
        diagnostic = if shared.is_empty() {
            diagnostic.with_note("values of different enums are never equal, so psg rejects the comparison")
        } else {
            let values = shared.iter().map(|value| format!("`{value}`")).collect::<Vec<_>>().join(", ");
            diagnostic.with_note(format!(
                "`{}` and `{}` both have {values}, but enums that share value names are still different types",
                first.name, second.name
            ))
        };
        self.error(diagnostic)
    }

    /// Turns an operand into an enum term, resolving a bare value against `expected`.
    fn enum_operand(&mut self, typed: Typed, expected: Option<EnumId>, span: Span) -> Option<(EnumTerm, EnumId)> {
        match typed {
            Typed::Enum(term, id) => Some((term, id)),
            Typed::Value(candidates, name) => {
                if let Some(expected) = expected {
                    if let Some(&(id, index)) = candidates.iter().find(|(id, _)| *id == expected) {
                        return Some((EnumTerm::Value(id, index), id));
                    }
                    let enumeration = &self.scope.enums[expected.0];
                    let owners: Vec<String> = candidates
                        .iter()
                        .filter_map(|(id, _)| self.scope.enums.get(id.0))
                        .map(|owner| format!("`{}`", owner.name))
                        .collect();
                    let mut diagnostic = Diagnostic::error(
                        "E0104",
                        format!("`{name}` is not a value of enum `{}`", enumeration.name),
                        span,
                        format!("not a `{}`", enumeration.name),
                    );
                    if !owners.is_empty() {
                        diagnostic = diagnostic.with_note(format!("`{name}` is a value of {}", owners.join(" and ")));
                    }
                    diagnostic = diagnostic.with_note(format!(
                        "the values of `{}` are {}",
                        enumeration.name,
                        enumeration.values.join(", ")
                    ));
                    if let Some(best) = crate::diagnostic::closest(&name, enumeration.values.iter().map(String::as_str))
                    {
                        diagnostic = diagnostic.with_help(format!("did you mean `{best}`?"));
                    }
                    self.error(diagnostic);
                    return None;
                }
                let (id, index) = self.single_value(&candidates, &name, span)?;
                Some((EnumTerm::Value(id, index), id))
            }
            other => {
                self.mismatch("an enum value", &other, span, "both sides must have the same type");
                None
            }
        }
    }

    fn qualified(&mut self, ty: &Ident, value: &Ident) -> Option<Typed> {
        let symbol = self.scope.lookup(&ty.name);
        if let Some(Symbol::Var(var)) = symbol {
            if let Some(Sort::Enum(id)) = self.scope.variables.get(var.0).map(|variable| variable.sort) {
                let enum_name = self.scope.enums.get(id.0).map_or("", |e| e.name.as_str());
                let known = self.scope.enums.get(id.0).is_some_and(|e| e.values.contains(&value.name));
                let unambiguous = self.scope.enum_value(&value.name).is_some_and(|owners| owners.len() == 1);
                // An integer output's values are numbers, written as such.
                let lowest =
                    self.scope.enums.get(id.0).filter(|e| e.first_integer.is_some()).and_then(|e| e.integer(0));
                let help = match (lowest, known, unambiguous) {
                    (Some(lowest), _, _) => {
                        format!("`{0}` is a number; compare it with one, e.g. `{0} == {lowest}`", ty.name)
                    }
                    (None, true, true) => format!("write `{enum_name}.{0}` or `{0}`", value.name),
                    (None, true, false) => format!("write `{enum_name}.{}`", value.name),
                    (None, false, _) => format!("write `{enum_name}.VALUE`"),
                };
                return self.error(
                    Diagnostic::error(
                        "E0123",
                        format!("`{}` is not an enum", ty.name),
                        ty.span,
                        "a variable, not an enum",
                    )
                    .with_note(format!("`{}` is a variable of type `{enum_name}`", ty.name))
                    .with_help(help),
                );
            }
        }
        let Some(Symbol::Enum(id)) = symbol else {
            return self.error(
                Diagnostic::error("E0123", format!("`{}` is not an enum", ty.name), ty.span, "expected an enum name")
                    .with_help("a qualified value is written `Enum.value`"),
            );
        };
        let enumeration = &self.scope.enums[id.0];
        match enumeration.values.iter().position(|v| *v == value.name) {
            Some(index) => Some(Typed::Enum(EnumTerm::Value(id, index), id)),
            None => {
                let suggestion = crate::diagnostic::closest(&value.name, enumeration.values.iter().map(String::as_str));
                let mut diagnostic = Diagnostic::error(
                    "E0104",
                    format!("`{}` is not a value of enum `{}`", value.name, enumeration.name),
                    value.span,
                    "unknown value",
                )
                .with_note(format!(
                    "the values of `{}` are {}",
                    enumeration.name,
                    enumeration.values.join(", ")
                ));
                if let Some(best) = suggestion {
                    diagnostic = diagnostic.with_help(format!("did you mean `{best}`?"));
                }
                self.error(diagnostic)
            }
        }
    }

    fn name(&mut self, ident: &Ident, primed: bool) -> Option<Typed> {
        let time = if primed { Time::Next } else { Time::Current };
        let span = ident.span;
        let full_span = if primed { Span::new(span.start, span.end + 1) } else { span };
        match self.scope.lookup(&ident.name) {
            Some(Symbol::Var(var)) => {
                if self.scope.broken.contains(&var) {
                    return None;
                }
                self.check_use(Use { var, time, span: full_span }, None)?;
                self.uses.push(Use { var, time, span: full_span });
                self.direct.push((full_span, var, time));
                let variable = &self.scope.variables[var.0];
                Some(match variable.sort {
                    Sort::Bool => Typed::Formula(Formula::BoolVar(var, time)),
                    Sort::Int | Sort::Real => Typed::Num(Term::Var(var, time)),
                    Sort::Enum(id) => match self.scope.enums.get(id.0) {
                        Some(values) if values.first_integer.is_some() => {
                            Typed::Num(integer_output_term(var, time, id, values))
                        }
                        _ => Typed::Enum(EnumTerm::Var(var, time), id),
                    },
                })
            }
            Some(Symbol::Const(value)) => {
                if primed {
                    return self.error(cannot_prime(ident, "a constant", full_span));
                }
                Some(Typed::Num(Term::Const(value)))
            }
            Some(Symbol::Define(definition)) => self.definition(ident, &definition, primed, full_span),
            Some(Symbol::Enum(_)) => self.error(
                Diagnostic::error("E0129", format!("`{}` is an enum type, not a value", ident.name), span, "a type")
                    .with_help(format!("write one of its values, e.g. `{}.VALUE`", ident.name)),
            ),
            Some(Symbol::SensorName(predicate)) => {
                let diagnostic = Diagnostic::error(
                    "E0129",
                    format!("`{}` is the name of a predicate sensor, not a value", ident.name),
                    span,
                    "a sensor name",
                )
                .with_note(format!(
                    "a predicate sensor reports `{predicate}` to the controller, but its name is not a value in formulas"
                ));
                self.error(if self.place == Place::SystemGuard {
                    diagnostic.with_help(
                        "a system guard may only use always-observed inputs (`observe NAME always`); \
                         what predicate sensors report is not available to guards",
                    )
                } else {
                    diagnostic.with_help(format!("write the predicate itself: `{predicate}`"))
                })
            }
            Some(Symbol::Broken) => None,
            None => match self.scope.enum_value(&ident.name) {
                Some(candidates) => {
                    if primed {
                        return self.error(cannot_prime(ident, "an enum value", full_span));
                    }
                    Some(Typed::Value(candidates, ident.name.clone()))
                }
                None if self.place == Place::Constant && self.scope.variable_names.contains(&ident.name) => self.error(
                    Diagnostic::error(
                        "E0126",
                        format!("a constant expression cannot mention the variable `{}`", ident.name),
                        span,
                        "a variable",
                    )
                    .with_help("constants and range bounds are computed from numbers and other constants"),
                ),
                None => {
                    let wanted =
                        if self.place == Place::Constant { "a constant" } else { "a variable, constant or definition" };
                    let diagnostic = self.scope.undeclared(ident, wanted);
                    self.error(diagnostic)
                }
            },
        }
    }

    /// Checks that a variable may be read here; `through` names the definition it was
    /// read through, if any.
    fn check_use(&mut self, read: Use, through: Option<(&Ident, &Definition)>) -> Option<()> {
        let variable = &self.scope.variables[read.var.0];
        let Some(forbidden) = self.place.forbids(variable.role, read.time) else {
            return Some(());
        };
        let name = &variable.name;
        let role = match variable.role {
            Role::Input => "an input",
            Role::Output => "an output",
        };
        let place = self.place.description();
        let span = through.map_or(read.span, |(ident, _)| ident.span);
        let mut diagnostic = match forbidden {
            Forbidden::NotConstant => {
                Diagnostic::error("E0126", format!("{place} cannot mention the variable `{name}`"), span, "a variable")
                    .with_help("constants and range bounds are computed from numbers and other constants")
            }
            Forbidden::Prime => Diagnostic::error(
                "E0105",
                format!("primed variables cannot be used in {place}"),
                span,
                format!("`{name}'` is the next value of `{name}`"),
            )
            .with_help(match self.place {
                Place::EnvironmentGuard => format!(
                    "the guard is about the current state: write `{name}`; put conditions on `{name}'` after the `:`"
                ),
                Place::SystemUpdate => format!(
                    "a system update computes the new value from the current state: write `{name}`, and prime only the updated input on the left of `==`"
                ),
                Place::Reach => format!(
                    "a goal is a set of states, a state formula over inputs, outputs and `turn`: write `{name}`"
                ),
                _ => format!("primes are only allowed in the body of an environment branch; write `{name}`"),
            }),
            Forbidden::PrimedOutput => Diagnostic::error(
                "E0106",
                format!("the environment cannot change the output `{name}`"),
                span,
                "outputs are written by the system",
            )
            .with_note(
                "outputs keep their value during the environment's move; the system chooses them in its own move",
            ),
            Forbidden::Role => Diagnostic::error(
                "E0107",
                format!("`{name}` is {role} and cannot be used in {place}"),
                span,
                role.to_string(),
            )
            .with_help(match self.place {
                Place::SensorCondition => {
                    "sensor formulas are about the inputs: they say when an input can be seen".to_string()
                }
                Place::SystemChoice => {
                    "the formula after `allow` names output values; put conditions on inputs after `when`".to_string()
                }
                _ => String::new(),
            }),
        };
        if let Some((ident, definition)) = through {
            diagnostic = diagnostic
                .with_label(read.span, format!("`{}` reads `{name}` here", ident.name))
                .with_note(format!("`{}` is a definition; its body is checked where it is used", ident.name));
            let _ = definition;
        }
        self.diagnostics.push(diagnostic);
        None
    }

    fn definition(&mut self, ident: &Ident, definition: &Definition, primed: bool, span: Span) -> Option<Typed> {
        if primed {
            if let Some(primed_use) = definition.uses.iter().find(|u| u.time == Time::Next) {
                return self.error(
                    Diagnostic::error(
                        "E0120",
                        format!("`{}` already mentions primed variables and cannot be primed again", ident.name),
                        span,
                        "primed definition",
                    )
                    .with_label(primed_use.span, "primed here")
                    .with_help(format!("`{}` already describes the next state; write it without `'`", ident.name)),
                );
            }
            if definition.mentions_turn {
                return self.error(cannot_prime(ident, "a definition that mentions `turn`", span));
            }
        } else if definition.mentions_turn && !self.place.allows_turn() {
            return self.error(
                Diagnostic::error(
                    "E0121",
                    format!("`{}` mentions `turn`, which cannot be used in {}", ident.name, self.place.description()),
                    ident.span,
                    "mentions `turn`",
                )
                .with_label(definition.span, "defined here"),
            );
        }
        // Checked before the value is copied, so that `define d2 = d1 || d1`, ... is
        // refused at the use that would exceed the limit, in time linear in the limit.
        self.inlined = self.inlined.saturating_add(definition.size);
        if self.inlined > MAX_EXPANSION {
            return self.error(
                Diagnostic::error(
                    "E0132",
                    format!("expanding the definitions used here gives a formula of more than {MAX_EXPANSION} nodes"),
                    span,
                    if definition.size > MAX_EXPANSION {
                        format!("`{}` alone has more than {MAX_EXPANSION} nodes", ident.name)
                    } else {
                        format!("`{}` alone has {} nodes", ident.name, definition.size)
                    },
                )
                .with_label(definition.span, "defined here")
                .with_note("each use of a definition is a copy of its formula, so `define d2 = d1 || d1` doubles the size at every level")
                .with_help("introduce an input or output for the shared part, or simplify the definitions"),
            );
        }
        let time = if primed { Time::Next } else { Time::Current };
        for read in &definition.uses {
            let read = Use { time: if primed { time } else { read.time }, ..*read };
            self.check_use(read, Some((ident, definition)))?;
            self.uses.push(Use { span: ident.span, ..read });
        }
        self.turn |= definition.mentions_turn;
        // In a definition's body the last use of the file takes the value (see
        // `scope::Definition`).
        let Some(value) = definition.expand(self.place == Place::Definition) else {
            // Only if the count of uses were wrong: an error, never a formula missing
            // from the game.
            return self.error(Diagnostic::error(
                "E0132",
                format!("`{}` cannot be expanded here: psg lost count of its uses (please report this)", ident.name),
                span,
                "used here",
            ));
        };
        Some(if primed { value.shift_to_next() } else { value })
    }

    fn binary(&mut self, op: BinaryOp, lhs: &Expr, rhs: &Expr, span: Span) -> Option<Typed> {
        if op.chain_level().is_some() {
            return self.chain(lhs, op, rhs, span);
        }
        if op.is_comparison() && matches!(&lhs.kind, ExprKind::Binary { op: inner, .. } if inner.is_comparison()) {
            return self.comparison_chain(lhs, op, rhs);
        }
        let left = self.lower(lhs);
        // In `lamp == (if dark then off else dim)` the left side fixes the enum of
        // the bare values on the right.
        let saved = self.expected_enum;
        if let (BinaryOp::Eq | BinaryOp::Ne, Some(Typed::Enum(_, id))) = (op, &left) {
            self.expected_enum = Some(*id);
        }
        let right = self.lower(rhs);
        self.expected_enum = saved;
        self.combine(op, left, right, (lhs.span, rhs.span, span))
    }

    /// A chained comparison `a <= b < c`, a comparison whose left side is a comparison
    /// written without parentheses (`(a <= b) == p` compares a formula): the
    /// conjunction of each comparison of neighbours, `a <= b && b < c`. Each operand
    /// is lowered once (a definition's uses are counted as written) and the inner ones
    /// are used twice.
    #[inline(never)]
    fn comparison_chain(&mut self, lhs: &Expr, op: BinaryOp, rhs: &Expr) -> Option<Typed> {
        let mut rest = vec![(op, rhs)];
        let mut first = lhs;
        while let ExprKind::Binary { op: inner, lhs: left, rhs: right } = &first.kind {
            if !inner.is_comparison() {
                break;
            }
            rest.push((*inner, right.as_ref()));
            first = left;
        }
        rest.reverse();
        let reported = self.diagnostics.len();
        let mut left = (self.lower(first), first.span);
        let mut parts = Vec::new();
        let mut failed = false;
        for (op, operand) in rest {
            let saved = self.expected_enum;
            if let Some(Typed::Enum(_, id)) = &left.0 {
                self.expected_enum = Some(*id);
            }
            let right = (self.lower(operand), operand.span);
            self.expected_enum = saved;
            let whole = Span::new(left.1.start, right.1.end);
            match self.combine(op, left.0.clone(), right.0.clone(), (left.1, right.1, whole)) {
                Some(Typed::Formula(formula)) => parts.push(formula),
                _ => failed = true,
            }
            left = right;
        }
        // An inner operand of the wrong type is compared twice; say so once, with a
        // note on what the chain means.
        let mut seen: Vec<Diagnostic> = Vec::new();
        for diagnostic in self.diagnostics.drain(reported..).collect::<Vec<_>>() {
            if !seen.contains(&diagnostic) {
                seen.push(diagnostic);
            }
        }
        for diagnostic in seen {
            self.diagnostics.push(if diagnostic.code == "E0103" {
                diagnostic.with_note("a chained comparison `a <= b <= c` means `a <= b && b <= c`")
            } else {
                diagnostic
            });
        }
        (!failed).then(|| Typed::Formula(Formula::and(parts)))
    }

    /// A left-deep chain of one level (`a && b && c`, `a - b + c`), folded from the
    /// left in a loop: recursing on the left operand would go as deep as the chain is
    /// long. The result is the one the recursive fold gives (`Formula::and` and `add`
    /// extend their first operand in place, so the fold is linear).
    fn chain(&mut self, lhs: &Expr, op: BinaryOp, rhs: &Expr, span: Span) -> Option<Typed> {
        let mut rest = Vec::new();
        let mut first = lhs;
        while let ExprKind::Binary { op: inner, lhs: left, rhs: right } = &first.kind {
            if inner.chain_level() != op.chain_level() {
                break;
            }
            rest.push((*inner, right.as_ref(), first.span));
            first = left;
        }
        rest.reverse();
        rest.push((op, rhs, span));
        let mut left_span = first.span;
        let mut acc = self.lower(first);
        for (op, right, span) in rest {
            let value = self.lower(right);
            acc = self.combine(op, acc, value, (left_span, right.span, span));
            left_span = span;
        }
        acc
    }

    /// Applies a binary operator to lowered operands; the spans are the left
    /// operand's, the right operand's and the whole expression's.
    fn combine(
        &mut self,
        op: BinaryOp,
        left: Option<Typed>,
        right: Option<Typed>,
        spans: (Span, Span, Span),
    ) -> Option<Typed> {
        let result = self.combine_unchecked(op, left, right, spans)?;
        // Constants are folded exactly, so `c * c` squares the size of c: refuse one
        // past the limit here, before the next step squares it again.
        let factor = match &result {
            Typed::Num(Term::Const(value) | Term::Scale(value, _)) => Some(value),
            _ => None,
        };
        match factor {
            Some(value) if value.bits() > MAX_CONSTANT_BITS => self.error(constant_too_large(spans.2, value.bits())),
            _ => Some(result),
        }
    }

    fn combine_unchecked(
        &mut self,
        op: BinaryOp,
        left: Option<Typed>,
        right: Option<Typed>,
        (lspan, rspan, span): (Span, Span, Span),
    ) -> Option<Typed> {
        let (left, right) = (left?, right?);
        match op {
            BinaryOp::And | BinaryOp::Or | BinaryOp::Implies | BinaryOp::Iff => {
                let a = self.expect_formula(left, lspan);
                let b = self.expect_formula(right, rspan);
                let (a, b) = (a?, b?);
                Some(Typed::Formula(match op {
                    BinaryOp::And => Formula::and([a, b]),
                    BinaryOp::Or => Formula::or([a, b]),
                    BinaryOp::Implies => Formula::Implies(Box::new(a), Box::new(b)),
                    _ => Formula::Iff(Box::new(a), Box::new(b)),
                }))
            }
            BinaryOp::Eq | BinaryOp::Ne => {
                let equal = self.equality(left, right, lspan, rspan, span)?;
                Some(Typed::Formula(if op == BinaryOp::Ne { equal.negate() } else { equal }))
            }
            BinaryOp::Lt | BinaryOp::Le | BinaryOp::Gt | BinaryOp::Ge => {
                let a = self.expect_num(left, lspan);
                let b = self.expect_num(right, rspan);
                let comparison = match op {
                    BinaryOp::Lt => Comparison::Lt,
                    BinaryOp::Le => Comparison::Le,
                    BinaryOp::Gt => Comparison::Gt,
                    _ => Comparison::Ge,
                };
                Some(Typed::Formula(self.numeric_comparison(comparison, a?, b?)))
            }
            BinaryOp::Add | BinaryOp::Sub => {
                let a = self.expect_num(left, lspan);
                let b = self.expect_num(right, rspan);
                let (a, mut b) = (a?, b?);
                if op == BinaryOp::Sub {
                    b = scale(Rational::one().neg(), b);
                }
                Some(Typed::Num(add(a, b)))
            }
            BinaryOp::Mul => {
                let a = self.expect_num(left, lspan);
                let b = self.expect_num(right, rspan);
                let (a, b) = (a?, b?);
                match (&a, &b) {
                    (Term::Const(c), _) => Some(Typed::Num(scale(c.clone(), b))),
                    (_, Term::Const(c)) => Some(Typed::Num(scale(c.clone(), a))),
                    _ => self.error(
                        Diagnostic::error(
                            "E0109",
                            "non-linear term: a product of two variables",
                            span,
                            "both sides mention variables",
                        )
                        .with_note("psg works in linear arithmetic: one side of `*` must be a constant")
                        .with_help("introduce a new input for the product, or bound it with linear constraints"),
                    ),
                }
            }
            BinaryOp::Mod => {
                let a = self.expect_num(left, lspan);
                let b = self.expect_num(right, rspan);
                let (a, b) = (a?, b?);
                self.modulo(a, b, lspan, rspan)
            }
            BinaryOp::Div => {
                let a = self.expect_num(left, lspan);
                let b = self.expect_num(right, rspan);
                let (a, b) = (a?, b?);
                match b {
                    Term::Const(divisor) => match Rational::one().div(&divisor) {
                        Some(reciprocal) => Some(Typed::Num(scale(reciprocal, a))),
                        None => self.error(Diagnostic::error("E0117", "division by zero", rspan, "this is zero")),
                    },
                    _ => self.error(
                        Diagnostic::error("E0109", "non-linear term: division by a variable", rspan, "not a constant")
                            .with_note("psg works in linear arithmetic: the divisor must be a constant"),
                    ),
                }
            }
        }
    }

    /// `a % k` for an integer term `a` with known bounds and a positive integer
    /// constant `k`: `a - k·q` with the quotient `q` chosen by comparisons of `a` with
    /// the multiples of `k` in `a`'s range (the IR has no `mod`, and this keeps the
    /// term linear for every engine). Exact in every state, where ranges are
    /// invariants.
    fn modulo(&mut self, a: Term, b: Term, lspan: Span, rspan: Span) -> Option<Typed> {
        let divisor = match &b {
            Term::Const(value) => value.to_integer().filter(|k| k.sign() == num_bigint::Sign::Plus),
            _ => None,
        };
        let Some(divisor) = divisor else {
            let label = match &b {
                Term::Const(value) => format!("this is {value}"),
                _ => "not a constant".to_string(),
            };
            return self.error(
                Diagnostic::error("E0144", "the divisor of `%` must be a positive integer constant", rspan, label)
                    .with_note("`a % k` is the remainder of the integer `a` by `k`, between 0 and k - 1"),
            );
        };
        let (lo, hi) = match integer_bounds(self.scope, &a) {
            Ok(bounds) => bounds,
            Err(why) => {
                return self.error(
                    Diagnostic::error("E0145", "`%` needs an integer with a bounded range on its left", lspan, why)
                        .with_note("psg writes `a % k` as `a - k * q` with the quotient q found among the multiples of k in the range of `a`")
                        .with_help("declare the variables `int[LO..HI]`"),
                );
            }
        };
        let k = Rational::from_integer(divisor.clone());
        let quotient = |value: &num_bigint::BigInt| {
            Rational::from_integer(value.clone()).div(&k).map_or_else(num_bigint::BigInt::default, |q| q.floor())
        };
        let (first, last) = (quotient(&lo), quotient(&hi));
        let count: num_bigint::BigInt = &last - &first + 1;
        if count > num_bigint::BigInt::from(MAX_MOD_QUOTIENTS) {
            return self.error(
                Diagnostic::error(
                    "E0145",
                    format!("the left side of `%` spans {count} multiples of {divisor}, more than {MAX_MOD_QUOTIENTS}"),
                    lspan,
                    format!("between {lo} and {hi}"),
                )
                .with_note("psg writes `a % k` as `a - k * q`, with one comparison for each possible quotient q")
                .with_help("narrow the ranges of the variables, or use a larger divisor"),
            );
        }
        // Each quotient copies `a` twice; refuse a result past the limit before
        // building it.
        let copies = num_traits::ToPrimitive::to_usize(&count).unwrap_or(usize::MAX).saturating_mul(2);
        if measure(Node::Term(&a), MAX_EXPANSION).size.saturating_mul(copies) > MAX_EXPANSION {
            return self.error(too_large_to_write_out(Span::new(lspan.start, rspan.end), "%"));
        }
        let minus_multiple =
            |q: &num_bigint::BigInt| add(a.clone(), Term::Const(k.mul(&Rational::from_integer(q.clone())).neg()));
        let mut result = minus_multiple(&last);
        let mut q = last.clone();
        while q > first {
            q -= 1;
            let below_next =
                Formula::Compare(Comparison::Lt, a.clone(), Term::Const(k.mul(&Rational::from_integer(q.clone() + 1))));
            result = Term::Ite(Box::new(below_next), Box::new(minus_multiple(&q)), Box::new(result));
        }
        Some(Typed::Num(result))
    }

    /// `a op b`; an integer output compared with a constant is the disjunction of its
    /// values that satisfy it (`speed > 1` over `int[0..3]`: `speed == 2 || speed ==
    /// 3`), which is what the abstraction makes of it anyway, and keeps certificates'
    /// `speed == 2` as small as an enum's.
    fn numeric_comparison(&self, op: Comparison, a: Term, b: Term) -> Formula {
        let (output, constant, flipped) = match (&a, &b) {
            (_, Term::Const(c)) => match self.integer_output_of(&a) {
                Some(output) => (output, c, false),
                None => return Formula::Compare(op, a, b),
            },
            (Term::Const(c), _) => match self.integer_output_of(&b) {
                Some(output) => (output, c, true),
                None => return Formula::Compare(op, a, b),
            },
            _ => return Formula::Compare(op, a, b),
        };
        let (var, time, id) = output;
        let Some(values) = self.scope.enums.get(id.0) else { return Formula::Compare(op, a, b) };
        let mut holding = Vec::new();
        for index in 0..values.values.len() {
            let Some(number) = values.integer(index) else { return Formula::Compare(op, a, b) };
            let number = Rational::from_i64(number);
            let holds = if flipped { op.holds(constant, &number) } else { op.holds(&number, constant) };
            if holds {
                holding.push(EnumTerm::Var(var, time).eq(EnumTerm::Value(id, index)));
            }
        }
        Formula::or(holding)
    }

    /// The integer output (and its time) whose term `term` is, as `name` lowers it.
    fn integer_output_of(&self, term: &Term) -> Option<(VarId, Time, EnumId)> {
        let Term::Ite(condition, _, _) = term else { return None };
        let Formula::EnumEq(EnumTerm::Var(var, time), EnumTerm::Value(id, 0)) = condition.as_ref() else {
            return None;
        };
        let values = self.scope.enums.get(id.0).filter(|values| values.first_integer.is_some())?;
        (integer_output_term(*var, *time, *id, values) == *term).then_some((*var, *time, *id))
    }

    fn equality(&mut self, left: Typed, right: Typed, lspan: Span, rspan: Span, span: Span) -> Option<Formula> {
        match (left, right) {
            (Typed::Num(a), Typed::Num(b)) => Some(self.numeric_comparison(Comparison::Eq, a, b)),
            (Typed::Formula(a), Typed::Formula(b)) => Some(Formula::Iff(Box::new(a), Box::new(b))),
            (Typed::Turn, Typed::Player(player)) | (Typed::Player(player), Typed::Turn) => Some(Formula::Turn(player)),
            (Typed::Turn, other) | (other, Typed::Turn) => {
                self.error(
                    Diagnostic::error(
                        "E0121",
                        format!("`turn` can only be compared with `system` or `environment`, not {}", other.describe()),
                        span,
                        "bad comparison",
                    )
                    .with_help("write `turn == system` or `turn == environment`"),
                );
                None
            }
            (Typed::Player(_), _) | (_, Typed::Player(_)) => {
                self.error(
                    Diagnostic::error(
                        "E0121",
                        "`system` and `environment` are values of `turn`",
                        span,
                        "compared with something else",
                    )
                    .with_help("write `turn == system` or `turn == environment`"),
                );
                None
            }
            (Typed::Value(ca, na), Typed::Value(cb, nb)) => {
                let (ida, ia) = self.single_value(&ca, &na, lspan)?;
                let (idb, ib) = self.single_value(&cb, &nb, rspan)?;
                if ida != idb {
                    self.enum_mismatch((ida, lspan), (idb, rspan));
                    return None;
                }
                Some(EnumTerm::Value(ida, ia).eq(EnumTerm::Value(idb, ib)))
            }
            (left, right) if is_enum_like(&left) || is_enum_like(&right) => {
                // Put the side whose enum is known first, so a bare value can resolve
                // against it.
                let left_first =
                    matches!(left, Typed::Enum(..)) || (!matches!(right, Typed::Enum(..)) && is_enum_like(&left));
                let (known, known_span, other, other_span) =
                    if left_first { (left, lspan, right, rspan) } else { (right, rspan, left, lspan) };
                if !is_enum_like(&other) {
                    self.error(
                        Diagnostic::error(
                            "E0103",
                            format!("cannot compare {} with {}", other.describe(), known.describe()),
                            other_span,
                            self.what_is(&other, other_span),
                        )
                        .with_label(known_span, self.what_is(&known, known_span)),
                    );
                    return None;
                }
                let (a, ida) = self.enum_operand(known, None, known_span)?;
                let (b, idb) = self.enum_operand(other, Some(ida), other_span)?;
                if ida != idb {
                    let (first, second) = if left_first {
                        ((ida, known_span), (idb, other_span))
                    } else {
                        ((idb, other_span), (ida, known_span))
                    };
                    self.enum_mismatch(first, second);
                    return None;
                }
                Some(a.eq(b))
            }
            (left, right) => {
                // A formula compared with a number: the formula side is the odd one out.
                let formula_side = match (&left, &right) {
                    (Typed::Formula(_), Typed::Num(_)) => Some(lspan),
                    (Typed::Num(_), Typed::Formula(_)) => Some(rspan),
                    _ => None,
                };
                let diagnostic = match formula_side {
                    Some(side) => match self.direct_variable(side) {
                        Some((variable, written)) if variable.sort == Sort::Bool => {
                            let what = describe_variable(self.scope, variable);
                            Diagnostic::error(
                                "E0103",
                                format!("`{written}` is a bool and cannot be compared with a number"),
                                side,
                                format!("`{written}` is {what}"),
                            )
                            .with_help(format!("write `{written}` or `!{written}`"))
                        }
                        _ => Diagnostic::error(
                            "E0103",
                            "cannot compare a formula with a number",
                            side,
                            "this is a formula, true or false",
                        )
                        .with_help("a formula is compared with another formula: `A == B` means `A <=> B`"),
                    },
                    None => Diagnostic::error(
                        "E0103",
                        format!("cannot compare {} with {}", left.describe(), right.describe()),
                        lspan,
                        self.what_is(&left, lspan),
                    )
                    .with_label(rspan, self.what_is(&right, rspan)),
                };
                self.error(diagnostic);
                None
            }
        }
    }
}

/// E0146: `abs`, `min`, `max` or `%` written out as `if`s past [`MAX_EXPANSION`] nodes.
fn too_large_to_write_out(span: Span, what: &str) -> Diagnostic {
    Diagnostic::error(
        "E0146",
        format!("`{what}` here would be more than {MAX_EXPANSION} IR nodes once written out"),
        span,
        "too large",
    )
    .with_note("`abs(t)` copies `t` three times, `min`/`max` each argument once per other argument, `a % k` the term `a` twice per possible quotient")
    .with_help("introduce an input for the inner part, or bound it with linear constraints")
}

/// The most quotients one `a % k` may choose among (E0145): the term has one
/// comparison for each.
pub const MAX_MOD_QUOTIENTS: usize = 1024;

/// The least and greatest value of an integer term, from the ranges of its variables;
/// `Err` says why it has none (a real, a fraction, an unbounded int).
fn integer_bounds(scope: &Scope, term: &Term) -> Result<(num_bigint::BigInt, num_bigint::BigInt), String> {
    match term {
        Term::Const(value) => match value.to_integer() {
            Some(value) => Ok((value.clone(), value)),
            None => Err(format!("{value} is not an integer")),
        },
        Term::Var(var, _) => {
            let variable = &scope.variables[var.0];
            match (variable.sort, &variable.range) {
                (Sort::Int, Some((lo, hi))) => Ok((lo.ceil(), hi.floor())),
                (Sort::Int, None) => Err(format!("`{}` is an int without a range", variable.name)),
                _ => Err(format!("`{}` is not an int", variable.name)),
            }
        }
        Term::Add(parts) => {
            let mut total = (num_bigint::BigInt::default(), num_bigint::BigInt::default());
            for part in parts {
                let (lo, hi) = integer_bounds(scope, part)?;
                total = (total.0 + lo, total.1 + hi);
            }
            Ok(total)
        }
        Term::Scale(factor, inner) => {
            let Some(factor) = factor.to_integer() else {
                return Err(format!("a multiple by {factor}, not an integer"));
            };
            let (lo, hi) = integer_bounds(scope, inner)?;
            let (a, b) = (&factor * &lo, &factor * &hi);
            Ok(if a <= b { (a, b) } else { (b, a) })
        }
        Term::Ite(_, then, els) => {
            let (a, b) = (integer_bounds(scope, then)?, integer_bounds(scope, els)?);
            Ok((a.0.min(b.0), a.1.max(b.1)))
        }
    }
}

/// The built-in functions of formulas (language.md, "Formulas and terms").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Builtin {
    Abs,
    Min,
    Max,
}

/// The functions by name, for E0141's suggestion.
const BUILTINS: [(&str, Builtin); 3] = [("abs", Builtin::Abs), ("min", Builtin::Min), ("max", Builtin::Max)];

/// The built-in functions with what each means, for the language server's hover and
/// completion.
pub const FUNCTIONS: [(&str, &str); 3] = [
    ("abs", "`abs(t)`: the absolute value of a number, `if t >= 0 then t else -t`"),
    ("min", "`min(a, b, ...)`: the least of two or more numbers"),
    ("max", "`max(a, b, ...)`: the greatest of two or more numbers"),
];

impl Builtin {
    fn named(name: &str) -> Option<Builtin> {
        BUILTINS.iter().find(|(known, _)| *known == name).map(|(_, builtin)| *builtin)
    }

    fn takes(self, count: usize) -> bool {
        match self {
            Builtin::Abs => count == 1,
            Builtin::Min | Builtin::Max => count >= 2,
        }
    }

    fn arity(self) -> &'static str {
        match self {
            Builtin::Abs => "one argument",
            Builtin::Min | Builtin::Max => "two or more arguments",
        }
    }

    fn example(self) -> &'static str {
        match self {
            Builtin::Abs => "write `abs(x - y)` for the distance of `x` and `y`",
            Builtin::Min => "write `min(x, y)` or `min(x, y, z)`",
            Builtin::Max => "write `max(x, y)` or `max(x, y, z)`",
        }
    }
}

/// The least (`Le`) or greatest (`Ge`) of `terms`: the first term that is `<=` (or
/// `>=`) every later one. That term's value is the extremum: the last term with the
/// extreme value qualifies, and an earlier one qualifies only with the same value.
/// Each term is compared with the later ones only, so the size is quadratic in the
/// number of arguments, not exponential as a fold of two-argument `if`s would be.
fn extremum(terms: Vec<Term>, order: Comparison) -> Term {
    let mut result = match terms.last() {
        Some(last) => last.clone(),
        None => return Term::Const(Rational::zero()),
    };
    for (index, candidate) in terms.iter().enumerate().rev().skip(1) {
        let beats_later = Formula::and(
            terms[index + 1..].iter().map(|later| Formula::Compare(order, candidate.clone(), later.clone())),
        );
        result = Term::Ite(Box::new(beats_later), Box::new(candidate.clone()), Box::new(result));
    }
    result
}

/// "a real input", "a bool input", "an input of type `Move`".
fn describe_variable(scope: &Scope, variable: &crate::ir::Variable) -> String {
    let role = match variable.role {
        Role::Input => "input",
        Role::Output => "output",
    };
    match variable.sort {
        Sort::Bool => format!("a bool {role}"),
        Sort::Int => format!("an int {role}"),
        Sort::Real => format!("a real {role}"),
        Sort::Enum(id) => match scope.enums.get(id.0) {
            Some(enumeration) => format!("an {role} of type `{}`", enumeration.name),
            None => format!("an enum {role}"),
        },
    }
}

fn is_enum_like(typed: &Typed) -> bool {
    matches!(typed, Typed::Enum(..) | Typed::Value(..))
}

fn cannot_prime(ident: &Ident, what: &str, span: Span) -> Diagnostic {
    Diagnostic::error("E0106", format!("`{}` is {what} and cannot be primed", ident.name), span, "primed here")
        .with_help("only inputs (and definitions over them) have a next value")
}

/// E0134: a constant, or a constant factor of a term, of more than
/// [`MAX_CONSTANT_BITS`] bits (`bits` is its size, or an estimate from its digits).
fn constant_too_large(span: Span, bits: u64) -> Diagnostic {
    Diagnostic::error(
        "E0134",
        format!("this constant is too large: its exact value needs more than {MAX_CONSTANT_BITS} bits"),
        span,
        format!("about {bits} bits"),
    )
    .with_note("psg computes with exact rationals; numbers this large make every solver call slow, and repeated squaring would never finish")
    .with_help("scale the model so that its constants have at most about 300 digits")
}

/// `factor * term`, folding constants.
fn scale(factor: Rational, term: Term) -> Term {
    match term {
        Term::Const(value) => Term::Const(factor.mul(&value)),
        Term::Scale(inner_factor, inner) => scale(factor.mul(&inner_factor), *inner),
        _ if factor.is_one() => term,
        Term::Add(parts) if factor.is_zero() => {
            drop(parts);
            Term::Const(Rational::zero())
        }
        other => Term::Scale(factor, Box::new(other)),
    }
}

/// `a + b`, flattening sums and folding constants. A sum on the left is extended in
/// place, so a chain of n terms is folded in linear time.
fn add(a: Term, b: Term) -> Term {
    if let (Term::Const(x), Term::Const(y)) = (&a, &b) {
        return Term::Const(x.add(y));
    }
    let mut parts = match a {
        Term::Add(inner) => inner,
        other => vec![other],
    };
    match b {
        Term::Add(inner) => parts.extend(inner),
        other => parts.push(other),
    }
    Term::Add(parts)
}

/// The number an integer output `int[lo..hi]` stands for, as a linear term over its
/// values: `if v == lo then lo else if ... else hi` (see `EnumType::first_integer`).
pub(super) fn integer_output_term(var: VarId, time: Time, id: EnumId, values: &EnumType) -> Term {
    let count = values.values.len();
    let number = |index: usize| Term::Const(Rational::from_i64(values.integer(index).unwrap_or(0)));
    let mut term = number(count.saturating_sub(1));
    for index in (0..count.saturating_sub(1)).rev() {
        let is_value = EnumTerm::Var(var, time).eq(EnumTerm::Value(id, index));
        term = Term::Ite(Box::new(is_value), Box::new(number(index)), Box::new(term));
    }
    term
}
