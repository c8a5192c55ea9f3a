//! The checker: resolves names, infers and checks types, enforces where each kind of
//! variable may appear (primes only in environment updates and on the left of system
//! updates, sensor formulas over inputs only, system guards over always-observable
//! inputs only, linear arithmetic only), and lowers the AST into the IR
//! ([`crate::ir::Game`]), system updates per letter.
//!
//! Every problem is a [`Diagnostic`]; the checker reports as many as it can in one run
//! and never panics on any input.

mod expr;
mod formula;
mod mentions;
pub mod reference;
mod scope;

pub use expr::FUNCTIONS;
pub use formula::{as_formula, ModelScope};

use std::collections::BTreeMap;

use crate::diagnostic::Diagnostic;
use crate::ir::{
    Comparison, EnumId, EnumTerm, EnumType, EnvironmentBranch, Formula, Game, InputSensor, Letter, Objective,
    PredicateSensor, Rational, Role, Sort, SystemUpdate, Term, Time, UpdateValue, VarId, Variable,
};
use crate::syntax::ast::{
    AllowClause, BinaryOp, EnvironmentBody, Expr, ExprKind, GoalKind, Ident, ItemKind, Model, Observation, TypeExpr,
};
use crate::syntax::{parse, FailedDeclaration, ParsedFile, Span};

use expr::{Lowerer, Place, Typed, Use, MAX_DEFINITION_DEPTH, MAX_EXPANSION};

/// The most values one enum may have (E0135).
pub const MAX_ENUM_VALUES: usize = 10_000;

/// The most letters the system's alphabet (the product of the output enums) may have
/// (E0136).
pub const MAX_LETTERS: usize = 4096;
use scope::{Scope, Symbol};

/// The result of checking a model: the game when there were no errors, and every
/// diagnostic (errors and warnings) in source order.
#[derive(Debug)]
pub struct Checked {
    pub game: Option<Game>,
    pub diagnostics: Vec<Diagnostic>,
}

impl Checked {
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }
}

/// Parses and checks a source text: the usual entry point.
pub fn check_source(source: &str) -> (ParsedFile, Checked) {
    let parsed = parse(source);
    let mut checked = check_with(&parsed.model, &parsed.failed);
    let mut diagnostics = parsed.diagnostics.clone();
    diagnostics.append(&mut checked.diagnostics);
    diagnostics.sort_by_key(|diagnostic| (diagnostic.span().start, diagnostic.code));
    let has_errors = diagnostics.iter().any(Diagnostic::is_error);
    let game = if has_errors { None } else { checked.game };
    (parsed, Checked { game, diagnostics })
}

/// Checks a parsed model and lowers it to the IR.
pub fn check(model: &Model) -> Checked {
    check_with(model, &[])
}

/// Checks a model some of whose declarations did not parse: problems those
/// declarations would have settled (a missing `init`, an undeclared name) are not
/// reported again.
pub fn check_with(model: &Model, failed: &[FailedDeclaration]) -> Checked {
    let mut checker = Checker { failed: failed.to_vec(), ..Checker::default() };
    let game = checker.run(model);
    let mut diagnostics = checker.diagnostics;
    diagnostics.sort_by_key(|diagnostic| (diagnostic.span().start, diagnostic.code));
    let has_errors = diagnostics.iter().any(Diagnostic::is_error);
    Checked { game: if has_errors { None } else { game }, diagnostics }
}

/// The symbol table of a model (its enums, constants, variables and definitions) as
/// the checker declares them: all that the reference lowering ([`reference`]) shares
/// with the checker. Diagnostics are dropped: it is only asked about accepted models.
fn declarations(model: &Model) -> Scope {
    let mut checker = Checker::default();
    checker.declare_enums(model);
    checker.declare_consts(model);
    checker.declare_variables(model);
    checker.declare_defines(model);
    checker.scope
}

#[derive(Default)]
struct Checker {
    /// Where "the model has no ..." errors point: the `game` line, or the start.
    anchor: Span,
    scope: Scope,
    diagnostics: Vec<Diagnostic>,
    failed: Vec<FailedDeclaration>,
    /// Keep every definition's value after checking (a scope that lowers more formulas
    /// later, `ModelScope`); otherwise the last use of a definition in a later
    /// definition's body takes its value (see `scope::Definition`).
    keep_definitions: bool,
}

/// The system updates of a model, lowered per letter.
struct LoweredUpdates {
    /// Per letter: the inputs its move changes, with their new values.
    per_letter: Vec<Vec<SystemUpdate>>,
    /// Per letter: that the new values of bounded ints are in range.
    in_range: Vec<Formula>,
}

/// An update clause lowered but not yet specialised to a letter: its condition and its
/// assignments, whose outputs still stand for the letter being chosen.
struct UpdateClause {
    condition: Formula,
    assignments: Vec<(VarId, UpdateValue)>,
}

/// A system guard's use of an input, checked once every `observe` line is known.
struct GuardUse {
    var: VarId,
    span: Span,
}

impl Checker {
    fn error(&mut self, diagnostic: Diagnostic) {
        self.diagnostics.push(diagnostic);
    }

    /// The first output and its values (for examples in help texts).
    fn example_output(&self) -> Option<(&str, &[String])> {
        self.scope.variables.iter().filter(|var| var.role == Role::Output).find_map(|var| match var.sort {
            Sort::Enum(id) => {
                self.scope.enums.get(id.0).filter(|e| !e.values.is_empty()).map(|e| (var.name.as_str(), &e.values[..]))
            }
            _ => None,
        })
    }

    /// The first input, preferring a numeric one (for examples in help texts).
    fn example_input(&self) -> Option<&Variable> {
        let mut inputs = self.scope.variables.iter().filter(|var| var.role == Role::Input);
        let numeric = inputs.clone().find(|var| matches!(var.sort, Sort::Int | Sort::Real));
        numeric.or_else(|| inputs.next())
    }

    /// A formula over the example input `var` and `time`, such as `x' == x + 1`: `kind`
    /// is "update", "spec" or "init".
    fn example_formula(&self, var: &Variable, kind: &str) -> String {
        let name = &var.name;
        let first_value = |var: &Variable| match var.sort {
            Sort::Enum(id) => self.scope.enums.get(id.0).and_then(|e| e.values.first()).cloned(),
            _ => None,
        };
        match (var.sort, kind) {
            (Sort::Int | Sort::Real, "update") => format!("{name}' == {name} + 1"),
            (Sort::Int | Sort::Real, "spec") => format!("{name} <= 0"),
            (Sort::Int | Sort::Real, _) => format!("{name} == 1"),
            (Sort::Bool, "update") => format!("{name}' == !{name}"),
            (Sort::Bool, _) => name.clone(),
            (Sort::Enum(_), "update") => match first_value(var) {
                Some(value) => format!("{name}' == {value}"),
                None => format!("{name}' == {name}"),
            },
            (Sort::Enum(_), _) => match first_value(var) {
                Some(value) => format!("{name} == {value}"),
                None => "true".to_string(),
            },
        }
    }

    /// Whether a declaration starting with `keyword` failed to parse.
    fn failed(&self, keyword: &str) -> bool {
        self.failed.iter().any(|failure| failure.keyword == keyword || failure.keyword == "*")
    }

    fn lowerer(&mut self, place: Place) -> Lowerer<'_> {
        Lowerer::new(&self.scope, place, &mut self.diagnostics)
    }

    /// Lowers a formula in `place`, or reports why it is not one.
    fn formula(&mut self, expr: &Expr, place: Place) -> Option<Formula> {
        let mut lowerer = self.lowerer(place);
        let typed = lowerer.lower(expr)?;
        lowerer.expect_formula(typed, expr.span)
    }

    fn run(&mut self, model: &Model) -> Option<Game> {
        for item in &model.items {
            let name = match &item.kind {
                ItemKind::Enum { name, .. }
                | ItemKind::Const { name, .. }
                | ItemKind::Input { name, .. }
                | ItemKind::Output { name, .. }
                | ItemKind::Define { name, .. }
                | ItemKind::Sensor { name, .. } => name,
                _ => continue,
            };
            self.scope.declared_later.entry(name.name.clone()).or_insert(name.span);
            if matches!(item.kind, ItemKind::Input { .. } | ItemKind::Output { .. }) {
                self.scope.variable_names.insert(name.name.clone());
            }
        }
        for failure in self.failed.clone() {
            if failure.keyword == "enum" {
                for value in &failure.names {
                    self.scope.insert(&Ident { name: value.clone(), span: Span::default() }, Symbol::Broken);
                }
            }
            if let Some(name) = failure.name {
                if matches!(failure.keyword.as_str(), "enum" | "const" | "input" | "output" | "sensor" | "define") {
                    self.scope.insert(&Ident { name, span: Span::default() }, Symbol::Broken);
                }
            }
        }
        self.anchor = model
            .items
            .iter()
            .find(|item| matches!(item.kind, ItemKind::Game { .. }))
            .map_or(Span::default(), |item| item.span);
        let name = self.game_name(model);
        self.declare_enums(model);
        self.declare_consts(model);
        self.declare_variables(model);
        self.declare_defines(model);

        let sensors = self.sensor_model(model);
        let predicate_sensors = self.predicate_sensors(model);
        let init = self.init(model);
        let alphabet = self.alphabet(model);
        let (system_guards, guard_uses) = self.system_guards(model, alphabet.as_deref().unwrap_or(&[]));
        self.check_guard_observability(&guard_uses, &sensors);
        let updates = self.system_updates(model, alphabet.as_deref().unwrap_or(&[]), &sensors);
        // A letter whose update leaves a range is not allowed where it would.
        let system_guards = system_guards
            .into_iter()
            .zip(&updates.in_range)
            .map(|(guard, in_range)| Formula::and([guard, in_range.clone()]))
            .collect();
        let environment = self.environment(model);
        let objective = self.objective(model);
        // A model with a goal (even one that did not check) has a specification.
        let has_goal = model
            .items
            .iter()
            .any(|item| matches!(item.kind, ItemKind::Goal { .. } | ItemKind::UnsupportedTemporal { .. }));
        let specs = self.specs(model, has_goal);
        let hints = self.hints(model);

        let (init, environment) = self.noise(model, init, environment);
        let alphabet = alphabet?;
        Some(Game {
            name,
            enums: self.scope.enums.clone(),
            variables: self.scope.variables.clone(),
            alphabet,
            init: init?,
            system_guards,
            system_updates: updates.per_letter,
            environment: environment?,
            sensors,
            predicate_sensors,
            specs: specs?,
            objective: objective?,
            hints,
        })
    }

    fn game_name(&mut self, model: &Model) -> String {
        let mut name: Option<&Ident> = None;
        for (index, item) in model.items.iter().enumerate() {
            let ItemKind::Game { name: this } = &item.kind else {
                continue;
            };
            if let Some(first) = name {
                self.error(
                    Diagnostic::error("E0124", "the game is named twice", this.span, "second `game` declaration")
                        .with_label(first.span, "first named here")
                        .with_help("keep one `game NAME` line"),
                );
            } else if index != 0 {
                self.error(
                    Diagnostic::error(
                        "E0124",
                        "`game NAME` must be the first declaration",
                        item.span,
                        "this names the game after other declarations",
                    )
                    .with_help("move this line to the top of the file"),
                );
                name = Some(this);
            } else {
                name = Some(this);
            }
        }
        name.map_or_else(|| "game".to_string(), |ident| ident.name.clone())
    }

    fn declare(&mut self, ident: &Ident, symbol: Symbol) -> bool {
        if self.scope.non_value_declared_at(&ident.name).is_none() {
            if let Some(values) = self.scope.enum_value(&ident.name) {
                let enumeration = &self.scope.enums[values[0].0 .0];
                let previous = self.scope.declared_at(&ident.name).unwrap_or_default();
                self.diagnostics.push(
                    Diagnostic::error(
                        "E0101",
                        format!("`{}` has the same name as a value of enum `{}`", ident.name, enumeration.name),
                        ident.span,
                        "declared here",
                    )
                    .with_label(previous, "the enum value")
                    .with_help("rename one of them: enum values and other names share one namespace"),
                );
                // Uses of the name are ambiguous now; report nothing more about them.
                self.scope.insert(ident, Symbol::Broken);
                return false;
            }
        }
        if let Some(previous) = self.scope.declared_at(&ident.name) {
            self.error(
                Diagnostic::error(
                    "E0101",
                    format!("`{}` is declared twice", ident.name),
                    ident.span,
                    "declared again here",
                )
                .with_label(previous, "first declared here")
                .with_help("every name (variable, enum, value, constant, definition) must be unique"),
            );
            return false;
        }
        self.scope.insert(ident, symbol);
        true
    }

    fn declare_enums(&mut self, model: &Model) {
        for item in &model.items {
            let ItemKind::Enum { name, values } = &item.kind else {
                continue;
            };
            if values.is_empty() {
                self.error(
                    Diagnostic::error("E0125", format!("enum `{}` has no values", name.name), item.span, "empty enum")
                        .with_help(format!(
                            "list at least one value: `enum {} {{ {1}_1, {1}_2 }}`",
                            name.name,
                            name.name.to_lowercase()
                        )),
                );
                continue;
            }
            if let Some(first_over) = values.get(MAX_ENUM_VALUES) {
                // Declared anyway: the model has an error and no game is built, so the
                // size costs nothing more, and its values are not also "undeclared".
                self.error(
                    Diagnostic::error(
                        "E0135",
                        format!(
                            "enum `{}` has {} values, more than the limit of {MAX_ENUM_VALUES}",
                            name.name,
                            values.len()
                        ),
                        first_over.span,
                        format!("value {} of {}", MAX_ENUM_VALUES + 1, values.len()),
                    )
                    .with_note("each value of an enum input or output is a predicate or a letter of the game")
                    .with_help("use an `int[lo..hi]` range for a large finite domain"),
                );
            }
            let id = EnumId(self.scope.enums.len());
            if !self.declare(name, Symbol::Enum(id)) {
                continue;
            }
            let mut seen: BTreeMap<&str, Span> = BTreeMap::new();
            let mut names = Vec::new();
            for value in values {
                if let Some(first) = seen.get(value.name.as_str()) {
                    self.error(
                        Diagnostic::error(
                            "E0122",
                            format!("`{}` appears twice in enum `{}`", value.name, name.name),
                            value.span,
                            "repeated value",
                        )
                        .with_label(*first, "first listed here"),
                    );
                    continue;
                }
                if let Some(previous) = self.scope.non_value_declared_at(&value.name) {
                    self.error(
                        Diagnostic::error(
                            "E0101",
                            format!("enum value `{}` has the name of another declaration", value.name),
                            value.span,
                            "this value",
                        )
                        .with_label(previous, "declared here"),
                    );
                    continue;
                }
                seen.insert(&value.name, value.span);
                self.scope.add_enum_value(&value.name, id, names.len(), value.span);
                names.push(value.name.clone());
            }
            self.scope.enums.push(EnumType { name: name.name.clone(), values: names, first_integer: None });
        }
    }

    fn declare_consts(&mut self, model: &Model) {
        for item in &model.items {
            let ItemKind::Const { name, value } = &item.kind else {
                continue;
            };
            let constant = self.constant(value);
            // A bad constant is still declared, so that its uses do not also report
            // "not declared".
            self.declare(name, Symbol::Const(constant.unwrap_or_else(Rational::zero)));
        }
    }

    /// Evaluates a constant expression.
    fn constant(&mut self, expr: &Expr) -> Option<Rational> {
        let mut lowerer = self.lowerer(Place::Constant);
        let typed = lowerer.lower(expr)?;
        match typed {
            Typed::Num(Term::Const(value)) => Some(value),
            other => {
                let found = other.describe();
                self.error(Diagnostic::error(
                    "E0103",
                    format!("expected a number, found {found}"),
                    expr.span,
                    "this must be a constant number",
                ));
                None
            }
        }
    }

    fn declare_variables(&mut self, model: &Model) {
        for item in &model.items {
            let (name, ty, role) = match &item.kind {
                ItemKind::Input { name, ty } => (name, ty, Role::Input),
                ItemKind::Output { name, ty } => (name, ty, Role::Output),
                _ => continue,
            };
            let Some((sort, range)) = self.resolve_type(ty, role, name) else {
                // Declared anyway (as a real) so that later uses are not "undeclared".
                let id = VarId(self.scope.variables.len());
                if self.declare(name, Symbol::Var(id)) {
                    self.scope.variables.push(Variable {
                        name: name.name.clone(),
                        sort: Sort::Real,
                        role,
                        range: None,
                    });
                    self.scope.broken.insert(id);
                }
                continue;
            };
            let id = VarId(self.scope.variables.len());
            if self.declare(name, Symbol::Var(id)) {
                self.scope.variables.push(Variable { name: name.name.clone(), sort, role, range });
            }
        }
        self.declare_readings(model);
        if !self.scope.variables.iter().any(|var| var.role == Role::Output)
            && !self.failed("output")
            && !model.items.iter().any(|item| matches!(item.kind, ItemKind::Output { .. }))
        {
            let input_enum = model.items.iter().find_map(|item| match &item.kind {
                ItemKind::Input { name, ty: TypeExpr::Named(ty) } => {
                    Some((name.name.clone(), ty.name.clone(), item.span))
                }
                _ => None,
            });
            let (span, help) = match input_enum {
                Some((name, ty, span)) => (
                    span,
                    format!("did you mean `output {name}: {ty}`? inputs are written by the environment, outputs by the system"),
                ),
                None => (
                    self.anchor,
                    "declare the system's choice, e.g. `enum Move { left, right }` and `output u: Move`".to_string(),
                ),
            };
            self.error(
                Diagnostic::error("E0110", "the model declares no output", span, "the system has nothing to choose")
                    .with_help(help),
            );
        }
    }

    /// The reading of each noisy sensor, `observe x within δ`: a real input named
    /// `x_reading`, declared after the model's own variables in the order of the
    /// `observe` lines (the reference lowering shares these declarations). Only a
    /// numeric input can be read (E0161), and the reading's name must be free (E0160).
    fn declare_readings(&mut self, model: &Model) {
        for (item, var, _) in model.noisy_sensors() {
            let Some(Symbol::Var(id)) = self.scope.lookup(&var.name) else { continue };
            let value = &self.scope.variables[id.0];
            if value.role != Role::Input || self.scope.readings.contains_key(&id) {
                continue;
            }
            if !matches!(value.sort, Sort::Real | Sort::Int) {
                let sort = match value.sort {
                    Sort::Bool => "a bool".to_string(),
                    _ => "an enum".to_string(),
                };
                self.error(
                    Diagnostic::error(
                        "E0161",
                        format!("`{}` is {sort}; only a number can be read within a bound", var.name),
                        item.span,
                        "a noisy sensor of a value that is not a number",
                    )
                    .with_help(format!("write `observe {0} always`, `never` or `when ...` for `{0}`", var.name)),
                );
                continue;
            }
            let reading = format!("{}_reading", var.name);
            if let Some(taken) = self.scope.declared_at(&reading) {
                self.error(
                    Diagnostic::error(
                        "E0160",
                        format!("the reading of `{}` would be named `{reading}`, which is declared already", var.name),
                        item.span,
                        format!("this sensor's reading is the input `{reading}`"),
                    )
                    .with_label(taken, "declared here")
                    .with_help(format!("rename `{reading}`, or model the reading yourself: an input `observe ... always` that every environment move keeps within the bound of `{}`", var.name)),
                );
                continue;
            }
            let reading_id = VarId(self.scope.variables.len());
            self.scope.insert(&Ident { name: reading.clone(), span: item.span }, Symbol::Var(reading_id));
            self.scope.variable_names.insert(reading.clone());
            self.scope.variables.push(Variable { name: reading, sort: Sort::Real, role: Role::Input, range: None });
            self.scope.readings.insert(id, reading_id);
        }
    }

    fn resolve_type(
        &mut self,
        ty: &TypeExpr,
        role: Role,
        name: &Ident,
    ) -> Option<(Sort, Option<(Rational, Rational)>)> {
        let resolved = match ty {
            TypeExpr::Real(_) => (Sort::Real, None),
            TypeExpr::Int(_) => (Sort::Int, None),
            TypeExpr::Bool(_) => (Sort::Bool, None),
            TypeExpr::Range { lo, hi, span } => {
                let lo_value = self.constant(lo);
                let hi_value = self.constant(hi);
                let (lo_value, hi_value) = (lo_value?, hi_value?);
                let (Some(lo_int), Some(hi_int)) = (lo_value.to_integer(), hi_value.to_integer()) else {
                    // The integers inside the range: round the lower bound up, the upper down.
                    let lo_fixed = lo_value.ceil();
                    let hi_fixed = hi_value.floor();
                    let mut diagnostic: Option<Diagnostic> = None;
                    for (bound, value, fixed, rounded) in
                        [(lo, &lo_value, &lo_fixed, "up"), (hi, &hi_value, &hi_fixed, "down")]
                    {
                        if value.is_integer() {
                            continue;
                        }
                        let text = crate::syntax::format::expr(bound);
                        let label = if text == value.to_string() {
                            format!("not an integer (rounded {rounded}: {fixed})")
                        } else {
                            format!("`{text}` is {value} (rounded {rounded}: {fixed})")
                        };
                        diagnostic = Some(match diagnostic {
                            None => Diagnostic::error(
                                "E0116",
                                "the bounds of an `int` range must be integers",
                                bound.span,
                                label,
                            ),
                            Some(diagnostic) => diagnostic.with_label(bound.span, label),
                        });
                    }
                    if let Some(diagnostic) = diagnostic {
                        let help = if lo_fixed <= hi_fixed {
                            format!("the integers in this range are `int[{lo_fixed}..{hi_fixed}]`")
                        } else {
                            "no integer lies between the bounds; use `real` or widen the range".to_string()
                        };
                        self.error(diagnostic.with_help(help));
                    }
                    return None;
                };
                if lo_int > hi_int {
                    self.error(
                        Diagnostic::error(
                            "E0116",
                            format!("the range int[{lo_int}..{hi_int}] is empty"),
                            *span,
                            "lower bound above upper bound",
                        )
                        .with_help(format!("write `int[{hi_int}..{lo_int}]`")),
                    );
                    return None;
                }
                (Sort::Int, Some((Rational::from_integer(lo_int), Rational::from_integer(hi_int))))
            }
            TypeExpr::RealRange { lo, hi, span } => {
                let lo_value = self.constant(lo);
                let hi_value = self.constant(hi);
                let (lo_value, hi_value) = (lo_value?, hi_value?);
                if lo_value > hi_value {
                    self.error(
                        Diagnostic::error(
                            "E0116",
                            format!("the range real[{lo_value}..{hi_value}] is empty"),
                            *span,
                            "lower bound above upper bound",
                        )
                        .with_help(format!("write `real[{hi_value}..{lo_value}]`")),
                    );
                    return None;
                }
                (Sort::Real, Some((lo_value, hi_value)))
            }
            TypeExpr::Named(name) => match self.scope.lookup(&name.name) {
                Some(Symbol::Enum(id)) => (Sort::Enum(id), None),
                // The enum did not parse; that error is enough.
                Some(Symbol::Broken) => return None,
                _ => {
                    let candidates: Vec<String> = self.scope.enums.iter().map(|e| e.name.clone()).collect();
                    let mut diagnostic =
                        Diagnostic::error("E0123", format!("unknown type `{}`", name.name), name.span, "not a type");
                    let builtin = ["real", "int", "bool"];
                    let suggestion =
                        crate::diagnostic::closest(&name.name, candidates.iter().map(String::as_str).chain(builtin));
                    diagnostic = match suggestion {
                        Some(best) => diagnostic.with_help(format!("did you mean `{best}`?")),
                        None => {
                            diagnostic.with_help("types are `real`, `int`, `int[LO..HI]`, `bool` and declared enums")
                        }
                    };
                    self.error(diagnostic);
                    return None;
                }
            },
        };
        if let (Role::Output, Sort::Int, Some((lo, hi))) = (role, resolved.0, &resolved.1) {
            return self.integer_output(lo, hi, ty, name);
        }
        if role == Role::Output && !matches!(resolved.0, Sort::Enum(_)) {
            let output = &name.name;
            let mut enum_name: String = output
                .chars()
                .enumerate()
                .map(|(index, c)| if index == 0 { c.to_ascii_uppercase() } else { c })
                .collect();
            if enum_name == *output || self.scope.declared_at(&enum_name).is_some() {
                enum_name.push_str("Choice");
            }
            let values = match resolved.0 {
                Sort::Bool => "on, off",
                _ => "low, high",
            };
            let help = match resolved.0 {
                Sort::Int => format!("give the integers a range, e.g. `output {output}: int[0..3]`"),
                Sort::Real => format!(
                    "use integers in a range, e.g. `output {output}: int[0..3]`, or declare the values, e.g. `enum {enum_name} {{ {values} }}`, and use `output {output}: {enum_name}`"
                ),
                _ => format!(
                    "declare the values, e.g. `enum {enum_name} {{ {values} }}`, and use `output {output}: {enum_name}`"
                ),
            };
            self.error(
                Diagnostic::error(
                    "E0111",
                    "an output must have an enum type or a bounded integer type",
                    ty.span(),
                    "neither an enum nor an `int[LO..HI]`",
                )
                .with_note("the system chooses among finitely many values (the paper's alphabet Σ)")
                .with_help(help),
            );
            return None;
        }
        Some(resolved)
    }

    /// An integer output `int[lo..hi]`: its values are an enum of its own (not declared
    /// as a name, its values named by the integers; see `EnumType::first_integer`), so
    /// that letters, the abstraction and certificates treat it as any other output.
    /// Its numeric uses are lowered to a term over the values (`Lowerer::name`).
    fn integer_output(
        &mut self,
        lo: &Rational,
        hi: &Rational,
        ty: &TypeExpr,
        name: &Ident,
    ) -> Option<(Sort, Option<(Rational, Rational)>)> {
        let (Some(lo), Some(hi)) = (lo.to_integer(), hi.to_integer()) else {
            return None;
        };
        let count = &hi - &lo + 1;
        if count > num_bigint::BigInt::from(MAX_LETTERS) {
            self.error(
                Diagnostic::error(
                    "E0136",
                    format!("the system's alphabet has more than {MAX_LETTERS} letters"),
                    ty.span(),
                    format!("`{}` alone has {count} values", name.name),
                )
                .with_note("a letter is one value of every output; each integer of an output's range is a value")
                .with_help("use a smaller range, or make a numeric choice an input the system cannot pick"),
            );
            return None;
        }
        let (Ok(lo), Ok(hi)) = (i64::try_from(&lo), i64::try_from(&hi)) else {
            self.error(
                Diagnostic::error(
                    "E0111",
                    "the values of an integer output must fit in 64 bits",
                    ty.span(),
                    "beyond 64-bit integers",
                )
                .with_note("generated controllers write an integer output as a 64-bit integer")
                .with_help("shift the range towards zero and add the offset where the output is used"),
            );
            return None;
        };
        let id = EnumId(self.scope.enums.len());
        self.scope.enums.push(EnumType::integers(lo, hi));
        Some((Sort::Enum(id), None))
    }

    fn declare_defines(&mut self, model: &Model) {
        let references = scope::name_references(model);
        for item in &model.items {
            let ItemKind::Define { name, body } = &item.kind else {
                continue;
            };
            let mut lowerer = self.lowerer(Place::Definition);
            let lowered = lowerer.lower(body);
            let mentions = lowerer.take_mentions();
            let mentions_turn = mentions.turn;
            let uses = dedup_uses(mentions.reads);
            if let Some(value) = lowered {
                if let Some(value) = self.lowerer(Place::Definition).settle(value, body.span) {
                    let measure = value.measure(MAX_EXPANSION);
                    if measure.depth > MAX_DEFINITION_DEPTH {
                        self.error(
                            Diagnostic::error(
                                "E0133",
                                format!("`{}` nests more than {MAX_DEFINITION_DEPTH} levels deep once its definitions are expanded", name.name),
                                body.span,
                                format!("{} levels deep with the definitions it uses expanded", measure.depth),
                            )
                            .with_note("definitions are expanded where they are used, and the later stages are recursive over the depth of a formula")
                            .with_help("flatten the definitions: use a chain of `&&` or `||` over smaller definitions rather than definitions nested in each other"),
                        );
                    } else {
                        // A scope kept for lowering formulas later (certificates) keeps
                        // every definition's value: a later use must find it.
                        let count = if self.keep_definitions {
                            usize::MAX
                        } else {
                            references.get(&name.name).copied().unwrap_or(0)
                        };
                        let definition =
                            scope::Definition::new(value, uses, mentions_turn, body.span, measure.size, count);
                        self.declare(name, Symbol::Define(std::sync::Arc::new(definition)));
                        continue;
                    }
                }
            }
            self.declare(name, Symbol::Broken);
        }
    }

    fn sensor_model(&mut self, model: &Model) -> Vec<InputSensor> {
        let mut conditions: BTreeMap<VarId, (Formula, Span)> = BTreeMap::new();
        // The first `observe` line of each input, for E0114's help.
        let mut first_lines: BTreeMap<VarId, &Observation> = BTreeMap::new();
        let mut has_line: Vec<String> = self
            .failed
            .iter()
            .filter(|failure| failure.keyword == "observe")
            // `observe x, y when ...` lists more names than the first.
            .flat_map(|failure| failure.name.iter().chain(&failure.names).cloned())
            .collect();
        // One line may list several inputs; each gets the line's observation (its
        // condition lowered once, for one set of diagnostics).
        let lines = model.items.iter().filter_map(|item| match &item.kind {
            ItemKind::Observe { vars, observation } => Some((item, vars, observation)),
            _ => None,
        });
        for (item, vars, observation) in lines {
            let condition = match observation {
                Observation::Always(_) => Some(Formula::Const(true)),
                Observation::Never(_) => Some(Formula::Const(false)),
                Observation::When(formula) => self.formula(formula, Place::SensorCondition),
                // The value itself is not seen; its reading is, always (`noise`).
                Observation::Within(delta) => {
                    if let Some(bound) = self.constant(delta) {
                        if bound.is_negative() {
                            let names: Vec<&str> = vars.iter().map(|var| var.name.as_str()).collect();
                            self.error(
                                Diagnostic::error(
                                    "E0162",
                                    format!("a sensor's error bound must not be negative, found {bound}"),
                                    delta.span,
                                    "a negative bound",
                                )
                                .with_help(format!(
                                    "write `observe {} within {}`",
                                    names.join(", "),
                                    bound.neg()
                                )),
                            );
                        }
                    }
                    for var in vars.iter() {
                        let Some(Symbol::Var(id)) = self.scope.lookup(&var.name) else { continue };
                        if let Some(&reading) = self.scope.readings.get(&id) {
                            conditions.insert(reading, (Formula::Const(true), item.span));
                        }
                    }
                    Some(Formula::Const(false))
                }
            };
            let mut listed: BTreeMap<&str, Span> = BTreeMap::new();
            for var in vars {
                if let Some(first) = listed.insert(&var.name, var.span) {
                    self.error(
                        Diagnostic::error(
                            "E0114",
                            format!("`{}` is listed twice in one `observe` line", var.name),
                            var.span,
                            "listed again",
                        )
                        .with_label(first, "first listed here")
                        .with_help("list each input once"),
                    );
                    continue;
                }
                has_line.push(var.name.clone());
                let id = match self.scope.lookup(&var.name) {
                    Some(Symbol::Var(id)) if self.scope.variables[id.0].role == Role::Input => id,
                    Some(Symbol::Var(id)) => {
                        let name = &self.scope.variables[id.0].name;
                        self.error(
                            Diagnostic::error(
                                "E0115",
                                format!("`{name}` is an output; only inputs have sensors"),
                                var.span,
                                "an output",
                            )
                            .with_note("outputs and the turn are always observable")
                            .with_help("remove this line"),
                        );
                        continue;
                    }
                    Some(Symbol::Broken) => continue,
                    _ => {
                        let diagnostic = self.scope.undeclared_input(var);
                        self.error(diagnostic);
                        continue;
                    }
                };
                if let Some((_, first)) = conditions.get(&id) {
                    let first = *first;
                    let name = &var.name;
                    let help = match (first_lines.get(&id), observation) {
                        (Some(Observation::When(a)), Observation::When(b)) => format!(
                            "combine the conditions into one line: `observe {name} when {} || {}`",
                            disjunct(a),
                            disjunct(b)
                        ),
                        (Some(Observation::Always(_)), _) | (_, Observation::Always(_)) => {
                            format!("keep one line: `observe {name} always` already covers every state")
                        }
                        _ => format!("keep one `observe {name} ...` line, with every condition joined by `||`"),
                    };
                    self.error(
                        Diagnostic::error(
                            "E0114",
                            format!("`{name}` has two `observe` lines"),
                            item.span,
                            "second sensor for this input",
                        )
                        .with_label(first, "first here")
                        .with_help(help),
                    );
                    continue;
                }
                first_lines.entry(id).or_insert(observation);
                if let Some(condition) = condition.clone() {
                    conditions.insert(id, (condition, item.span));
                }
            }
        }
        let mut sensors = Vec::new();
        for (index, var) in self.scope.variables.clone().iter().enumerate() {
            if var.role != Role::Input {
                continue;
            }
            let id = VarId(index);
            let condition = match conditions.remove(&id) {
                Some((condition, _)) => condition,
                None => {
                    let span = self.scope.declared_at(&var.name);
                    if let (false, Some(span)) = (has_line.contains(&var.name), span) {
                        self.error(
                            Diagnostic::warning(
                                "W0101",
                                format!("input `{}` has no `observe` line, so it is never observed", var.name),
                                span,
                                "no sensor",
                            )
                            .with_help(format!(
                                "write `observe {0} never` to say so, or `observe {0} always`",
                                var.name
                            )),
                        );
                    }
                    Formula::Const(false)
                }
            };
            sensors.push(InputSensor { var: id, condition });
        }
        sensors
    }

    fn predicate_sensors(&mut self, model: &Model) -> Vec<PredicateSensor> {
        let mut out = Vec::new();
        for item in &model.items {
            let ItemKind::Sensor { name, predicate, condition } = &item.kind else {
                continue;
            };
            let condition_expr = condition.as_ref();
            let lowered = self.formula(predicate, Place::SensorCondition);
            let condition = match condition {
                Some(condition) => self.formula(condition, Place::SensorCondition),
                None => Some(Formula::Const(true)),
            };
            if !self.declare(name, Symbol::SensorName(crate::syntax::format::expr(predicate))) {
                continue;
            }
            let Some(lowered) = lowered else { continue };
            let atom = match &lowered {
                Formula::Not(inner) => inner.as_ref(),
                other => other,
            };
            if !matches!(atom, Formula::Compare(..) | Formula::EnumEq(..) | Formula::BoolVar(..)) {
                self.error(
                    Diagnostic::error(
                        "E0119",
                        "a predicate sensor reports one predicate",
                        predicate.span,
                        "not a single comparison",
                    )
                    .with_help(split_sensor_help(&name.name, predicate, condition_expr)),
                );
                continue;
            }
            if let Some(condition) = condition {
                out.push(PredicateSensor { name: name.name.clone(), predicate: lowered, condition });
            }
        }
        out
    }

    fn init(&mut self, model: &Model) -> Option<Formula> {
        let mut parts = Vec::new();
        // Decided on `init` as written (docs/semantics.md): `turn == environment || true`
        // mentions the turn although it folds to `true`.
        let mut mentions_turn = false;
        let mut ok = true;
        let mut any = false;
        for item in &model.items {
            let ItemKind::Init { formula } = &item.kind else {
                continue;
            };
            any = true;
            let mut lowerer = self.lowerer(Place::Init);
            let lowered = lowerer.lower(formula).and_then(|typed| lowerer.expect_formula(typed, formula.span));
            mentions_turn |= lowerer.take_mentions().turn;
            match lowered {
                Some(lowered) => parts.push(lowered),
                None => ok = false,
            }
        }
        if !any && !self.failed("init") {
            self.error(
                Diagnostic::error(
                    "E0131",
                    "the model has no `init`",
                    self.anchor,
                    "this model has no initial condition",
                )
                .with_help({
                    let mut parts: Vec<String> =
                        self.example_input().map(|var| self.example_formula(var, "init")).into_iter().collect();
                    if let Some((name, values)) = self.example_output() {
                        parts.push(format!("{name} == {}", values[0]));
                    }
                    let example = if parts.is_empty() { "x == 0".to_string() } else { parts.join(" && ") };
                    format!("add an initial condition such as `init {example}`, or `init true` if every state may be initial")
                }),
            );
            return None;
        }
        let init = Formula::and(parts);
        let init = if mentions_turn { init } else { Formula::and([init, Formula::Turn(crate::ir::Player::System)]) };
        ok.then_some(init)
    }

    fn alphabet(&mut self, _model: &Model) -> Option<Vec<Letter>> {
        let outputs: Vec<(VarId, usize)> = self
            .scope
            .variables
            .iter()
            .enumerate()
            .filter(|(_, var)| var.role == Role::Output)
            .filter_map(|(index, var)| match var.sort {
                Sort::Enum(id) => Some((VarId(index), self.scope.enums[id.0].values.len())),
                _ => None,
            })
            .collect();
        if outputs.is_empty() {
            return None;
        }
        // The alphabet is the product of the output enums: check its size before
        // building it.
        let mut size: usize = 1;
        for &(var, count) in &outputs {
            size = size.saturating_mul(count);
            if size > MAX_LETTERS {
                let name = &self.scope.variables[var.0].name;
                let span = self.scope.declared_at(name).unwrap_or(self.anchor);
                self.error(
                    Diagnostic::error(
                        "E0136",
                        format!("the system's alphabet has more than {MAX_LETTERS} letters"),
                        span,
                        format!("with `{name}`, the outputs have {} combinations", describe_product(&outputs)),
                    )
                    .with_note("a letter is one value of every output; the game has a move for each, and the system's guards are computed per letter")
                    .with_help("use fewer outputs or fewer values, or make a numeric choice an input the system cannot pick"),
                );
                return None;
            }
        }
        let mut letters = vec![Letter { values: Vec::new() }];
        for (var, count) in outputs {
            letters = letters
                .into_iter()
                .flat_map(|letter| {
                    (0..count).map(move |value| {
                        let mut values = letter.values.clone();
                        values.push((var, value));
                        Letter { values }
                    })
                })
                .collect();
        }
        Some(letters)
    }

    fn system_guards(&mut self, model: &Model, alphabet: &[Letter]) -> (Vec<Formula>, Vec<GuardUse>) {
        let mut guards: Vec<Vec<Formula>> = vec![Vec::new(); alphabet.len()];
        let mut uses = Vec::new();
        let mut seen: Option<Span> = None;
        for item in &model.items {
            let ItemKind::System { clauses, .. } = &item.kind else {
                continue;
            };
            if let Some(first) = seen {
                self.error(
                    Diagnostic::error(
                        "E0127",
                        "the model has two `system` blocks",
                        keyword_span(item.span, "system"),
                        "second block",
                    )
                    .with_label(keyword_span(first, "system"), "first here")
                    .with_help("put every `allow` clause into one `system` block"),
                );
                continue;
            }
            seen = Some(item.span);
            for AllowClause { choice, guard, .. } in clauses {
                let choice = self.formula(choice, Place::SystemChoice);
                let mut lowerer = self.lowerer(Place::SystemGuard);
                let lowered_guard = lowerer.lower(guard).and_then(|typed| lowerer.expect_formula(typed, guard.span));
                for read in lowerer.take_uses() {
                    uses.push(GuardUse { var: read.var, span: read.span });
                }
                let (Some(choice), Some(lowered_guard)) = (choice, lowered_guard) else {
                    continue;
                };
                let mut allowed_any = false;
                for (letter, letter_guards) in alphabet.iter().zip(guards.iter_mut()) {
                    if evaluate_on_letter(&choice, letter) {
                        letter_guards.push(lowered_guard.clone());
                        allowed_any = true;
                    }
                }
                if !allowed_any {
                    self.error(
                        Diagnostic::warning(
                            "W0106",
                            "this `allow` clause matches no output value",
                            clauses.iter().find(|c| c.guard.span == guard.span).map_or(guard.span, |c| c.span),
                            "it restricts nothing",
                        )
                        .with_note("its output formula is false for every letter of the alphabet")
                        .with_help("to restrict several values, use `||`: `allow u == up || u == down when ...`"),
                    );
                }
            }
        }
        (guards.into_iter().map(Formula::and).collect(), uses)
    }

    fn check_guard_observability(&mut self, uses: &[GuardUse], sensors: &[InputSensor]) {
        let mut reported = Vec::new();
        for guard_use in uses {
            let var = &self.scope.variables[guard_use.var.0];
            if var.role != Role::Input {
                continue;
            }
            let always =
                sensors.iter().any(|sensor| sensor.var == guard_use.var && sensor.condition == Formula::Const(true));
            if always || reported.contains(&guard_use.span) {
                continue;
            }
            reported.push(guard_use.span);
            let always_observed: Vec<String> = sensors
                .iter()
                .filter(|sensor| sensor.condition == Formula::Const(true))
                .map(|sensor| format!("`{}`", self.scope.variables[sensor.var.0].name))
                .collect();
            let note = if always_observed.is_empty() {
                "no input is observed always".to_string()
            } else {
                format!("always-observed inputs: {}", always_observed.join(", "))
            };
            self.error(
                Diagnostic::error(
                    "E0108",
                    format!("a system guard may only mention inputs that are always observed, and `{}` is not", var.name),
                    guard_use.span,
                    "not always observable",
                )
                .with_note(note)
                .with_help("the system must always know which outputs it may choose; use `observe NAME always`, or a predicate sensor and a guard over observed inputs"),
            );
        }
    }

    /// The `when COND: x' == TERM` clauses of the system block (docs/semantics.md,
    /// "System updates"): each conjunct assigns one always-observed input a value over
    /// the outputs (the letter being chosen) and always-observed current inputs. Per
    /// letter, a variable takes the value of the first clause whose condition holds,
    /// and keeps its value when none does.
    fn system_updates(&mut self, model: &Model, alphabet: &[Letter], sensors: &[InputSensor]) -> LoweredUpdates {
        let always =
            |var: VarId| sensors.iter().any(|sensor| sensor.var == var && sensor.condition == Formula::Const(true));
        let mut clauses = Vec::new();
        let mut targets: Vec<VarId> = Vec::new();
        // A second `system` block is an error (E0127, see `system_guards`): only the first counts.
        let first = model.items.iter().find_map(|item| match &item.kind {
            ItemKind::System { updates, .. } => Some(updates),
            _ => None,
        });
        for branch in first.into_iter().flatten() {
            let mut lowerer = self.lowerer(Place::SystemUpdate);
            let condition = lowerer.lower(&branch.guard).and_then(|t| lowerer.expect_formula(t, branch.guard.span));
            let condition_reads = lowerer.take_uses();
            let mut assignments: Vec<(VarId, UpdateValue)> = Vec::new();
            // The reads that the letter's guard will make: a bounded int's new value is
            // checked against its range there, so its target, value and the condition
            // are guard material, which must be always observed (as for E0108).
            let mut guard_reads: Vec<(Use, Ident)> = Vec::new();
            let mut ok = condition.is_some();
            for conjunct in conjuncts(&branch.update) {
                let Some((target, value)) = assignment(conjunct) else {
                    self.error(
                        Diagnostic::error(
                            "E0150",
                            "a system update must assign inputs: `x' == TERM`, joined by `&&`",
                            conjunct.span,
                            "not an assignment",
                        )
                        .with_note("a system move is deterministic: each updated input gets one value computed from the current state and the letter chosen")
                        .with_help("write `n' == n + 1`; conditions go before the `:`, alternatives into separate `when` clauses"),
                    );
                    ok = false;
                    continue;
                };
                let Some(var) = self.update_target(target) else {
                    ok = false;
                    continue;
                };
                if assignments.iter().any(|(other, _)| *other == var) {
                    let name = &self.scope.variables[var.0].name;
                    self.error(
                        Diagnostic::error(
                            "E0154",
                            format!("this update assigns `{name}` twice"),
                            conjunct.span,
                            "second assignment",
                        )
                        .with_help("a system update gives each input one value; use `if ... then ... else` or separate `when` clauses"),
                    );
                    ok = false;
                    continue;
                }
                let mut lowerer = self.lowerer(Place::SystemUpdate);
                let typed = lowerer.lower(value);
                let value_reads = lowerer.take_uses();
                if self.scope.variables[var.0].range.is_some() {
                    let target_use = Use { var, time: Time::Current, span: target.span };
                    for read in std::iter::once(target_use).chain(value_reads).chain(condition_reads.iter().copied()) {
                        guard_reads.push((read, target.clone()));
                    }
                }
                match typed.and_then(|typed| self.update_value(var, typed, value.span)) {
                    Some(lowered) => assignments.push((var, lowered)),
                    None => ok = false,
                }
                if !targets.contains(&var) {
                    targets.push(var);
                }
            }
            let mut reported = Vec::new();
            for (read, target) in guard_reads {
                let variable = &self.scope.variables[read.var.0];
                if variable.role != Role::Input || always(read.var) || reported.contains(&read.var) {
                    continue;
                }
                reported.push(read.var);
                let name = variable.name.clone();
                let message = if name == target.name {
                    format!("the system updates the bounded `{name}`, which is not always observed")
                } else {
                    format!(
                        "the new value of the bounded `{}` reads `{name}`, which is not always observed",
                        target.name
                    )
                };
                self.error(
                    Diagnostic::error("E0152", message, read.span, "not always observable")
                        .with_note(format!(
                            "a letter is allowed only where the new value of `{}` stays in its range, and the system must always know which letters it may choose (as for guards, E0108)",
                            target.name
                        ))
                        .with_help(format!(
                            "add `observe {name} always`, or declare `{}` without a range (`int`, `real`)",
                            target.name
                        )),
                );
                ok = false;
            }
            if let (true, Some(condition)) = (ok, condition) {
                clauses.push(UpdateClause { condition, assignments });
            }
        }
        targets.sort();
        let mut per_letter = Vec::new();
        let mut in_range = Vec::new();
        for letter in alphabet {
            let (updates, range) = self.updates_for_letter(&clauses, &targets, letter);
            per_letter.push(updates);
            in_range.push(range);
        }
        LoweredUpdates { per_letter, in_range }
    }

    /// The variable on the left of `x' == ...`: an input, named directly.
    fn update_target(&mut self, target: &Ident) -> Option<VarId> {
        let symbol = self.scope.lookup(&target.name);
        match symbol {
            Some(Symbol::Var(var)) if self.scope.variables[var.0].role == Role::Input => Some(var),
            Some(Symbol::Broken) => None,
            None => {
                let diagnostic = self.scope.undeclared(target, "an input");
                self.error(diagnostic);
                None
            }
            Some(other) => {
                let what = match other {
                    Symbol::Var(_) => "an output: the letter itself, which `allow` clauses restrict",
                    Symbol::Define(_) => "a definition",
                    Symbol::Const(_) => "a constant",
                    _ => "not a variable",
                };
                self.error(
                    Diagnostic::error(
                        "E0151",
                        format!("a system update can only assign inputs, and `{}` is {what}", target.name),
                        target.span,
                        "not an input",
                    )
                    .with_help(
                        "declare the variable the system's move changes as an `input` with `observe NAME always`",
                    ),
                );
                None
            }
        }
    }

    /// The lowered value assigned to `var`, if it has `var`'s sort.
    fn update_value(&mut self, var: VarId, typed: Typed, span: Span) -> Option<UpdateValue> {
        let variable = self.scope.variables[var.0].clone();
        let value = match (variable.sort, typed) {
            (Sort::Bool, Typed::Formula(formula)) => Some(UpdateValue::Bool(formula)),
            (Sort::Int | Sort::Real, Typed::Num(term)) => Some(UpdateValue::Num(term)),
            (Sort::Enum(id), Typed::Enum(term, other)) if other == id => Some(UpdateValue::Enum(term)),
            (Sort::Enum(id), Typed::Value(candidates, _)) => candidates
                .iter()
                .find(|(other, _)| *other == id)
                .map(|&(_, index)| UpdateValue::Enum(EnumTerm::Value(id, index))),
            _ => None,
        };
        let Some(value) = value else {
            let sort = match variable.sort {
                Sort::Bool => "a formula".to_string(),
                Sort::Int | Sort::Real => "a number".to_string(),
                Sort::Enum(id) => format!("a value of `{}`", self.scope.enums[id.0].name),
            };
            self.error(
                Diagnostic::error(
                    "E0103",
                    format!("`{}` is assigned a value that is not {sort}", variable.name),
                    span,
                    "wrong type",
                )
                .with_note(format!("`{}'` must be {sort}", variable.name)),
            );
            return None;
        };
        if let (Sort::Int, UpdateValue::Num(term)) = (variable.sort, &value) {
            if !integral(term, &self.scope.variables) {
                self.error(
                    Diagnostic::error(
                        "E0155",
                        format!("`{}` is an int, and this value may not be an integer", variable.name),
                        span,
                        "may be fractional",
                    )
                    .with_note("an int input's new value is computed from int variables, integer constants and integer factors")
                    .with_help(format!("declare `{}` as `real`, or keep the value integral", variable.name)),
                );
                return None;
            }
        }
        Some(value)
    }

    /// One letter's updates: each target's value is the first clause's whose condition
    /// holds (the letter's outputs substituted), else its current value; and that the
    /// new values of bounded ints are in range.
    fn updates_for_letter(
        &self,
        clauses: &[UpdateClause],
        targets: &[VarId],
        letter: &Letter,
    ) -> (Vec<SystemUpdate>, Formula) {
        let fixed = LetterValues::new(&self.scope, letter);
        let mut updates = Vec::new();
        let mut in_range = Vec::new();
        for &var in targets {
            // The chain of (condition, value) for this letter, last clause innermost.
            let mut chain: Vec<(Formula, UpdateValue)> = Vec::new();
            for clause in clauses {
                let Some((_, value)) = clause.assignments.iter().find(|(target, _)| *target == var) else { continue };
                let condition = fixed.formula(&clause.condition);
                if condition == Formula::Const(false) {
                    continue;
                }
                let done = condition == Formula::Const(true);
                chain.push((condition, fixed.value(value)));
                if done {
                    break;
                }
            }
            if chain.is_empty() {
                continue;
            }
            let sort = self.scope.variables[var.0].sort;
            let mut value = match chain.last() {
                Some((Formula::Const(true), _)) => chain.pop().map(|(_, value)| value),
                _ => None,
            }
            .unwrap_or_else(|| current_value(var, sort));
            for (condition, then) in chain.into_iter().rev() {
                value = ite_value(condition, then, value);
            }
            if let (Some((lo, hi)), UpdateValue::Num(term)) = (&self.scope.variables[var.0].range, &value) {
                in_range.push(Formula::and([
                    Formula::Compare(Comparison::Ge, term.clone(), Term::Const(lo.clone())),
                    Formula::Compare(Comparison::Le, term.clone(), Term::Const(hi.clone())),
                ]));
            }
            updates.push(SystemUpdate { var, value });
        }
        (updates, Formula::and(in_range))
    }

    fn environment(&mut self, model: &Model) -> Option<Vec<EnvironmentBranch>> {
        let mut found: Option<(Vec<EnvironmentBranch>, Span)> = None;
        let mut ok = true;
        for item in &model.items {
            let ItemKind::Environment { body } = &item.kind else {
                continue;
            };
            if let Some((_, first)) = &found {
                let first = *first;
                self.error(
                    Diagnostic::error(
                        "E0127",
                        "the model has two `environment` declarations",
                        keyword_span(item.span, "environment"),
                        "second one",
                    )
                    .with_label(keyword_span(first, "environment"), "first here")
                    .with_help("put every branch into one `environment { ... }` block"),
                );
                continue;
            }
            let branches = match body {
                EnvironmentBody::Branches(branches) => {
                    let mut lowered = Vec::new();
                    for branch in branches {
                        let guard = self.formula(&branch.guard, Place::EnvironmentGuard);
                        let mut lowerer = self.lowerer(Place::EnvironmentUpdate);
                        lowerer.allow_free(free_conjuncts(&branch.update));
                        let update =
                            lowerer.lower(&branch.update).and_then(|t| lowerer.expect_formula(t, branch.update.span));
                        // The frame rule reads the branch as written, not as folded.
                        let primed = lowerer.take_mentions().primed();
                        let (Some(guard), Some(update)) = (guard, update) else {
                            ok = false;
                            continue;
                        };
                        if primed.is_empty() {
                            let suggestion = first_unprimed_input(&branch.update, &self.scope);
                            let mut diagnostic = Diagnostic::warning(
                                "W0105",
                                "this branch primes no input: it only tests the current state",
                                branch.update.span,
                                "no primed variable",
                            )
                            .with_note("by the frame rule every input keeps its value in this branch; if the formula is false, the branch never applies");
                            if let Some(name) = suggestion {
                                diagnostic = diagnostic.with_help(format!("did you mean `{name}'`?"));
                            }
                            self.error(diagnostic);
                        }
                        let frame = self.frame(&primed);
                        lowered
                            .push(EnvironmentBranch { guard, update: Formula::and([update].into_iter().chain(frame)) });
                    }
                    let blocks = model.items.iter().filter(|i| matches!(i.kind, ItemKind::Environment { .. })).count();
                    if blocks == 1 {
                        self.check_enum_cover(branches.iter().map(|b| &b.guard).collect(), item.span);
                    }
                    lowered
                }
                EnvironmentBody::Formula(formula) => {
                    let mut lowerer = self.lowerer(Place::EnvironmentUpdate);
                    let update = lowerer.lower(formula).and_then(|t| lowerer.expect_formula(t, formula.span));
                    let primed = lowerer.take_mentions().primed();
                    let Some(update) = update else {
                        ok = false;
                        found = Some((Vec::new(), item.span));
                        continue;
                    };
                    for (index, var) in self.scope.variables.iter().enumerate() {
                        let reading = self.scope.readings.values().any(|reading| reading.0 == index);
                        if var.role == Role::Input && !primed.contains(&VarId(index)) && !reading {
                            self.diagnostics.push(
                                Diagnostic::warning(
                                    "W0102",
                                    format!("`{0}'` does not occur in the environment formula, so the environment may set `{0}` to any value", var.name),
                                    formula.span,
                                    format!("`{}'` is unconstrained", var.name),
                                )
                                .with_help(format!("add `{0}' == {0}` to keep it, or use `environment {{ when ...: ... }}`, whose branches keep unmentioned inputs", var.name)),
                            );
                        }
                    }
                    vec![EnvironmentBranch { guard: Formula::Const(true), update }]
                }
            };
            found = Some((branches, item.span));
        }
        match found {
            None if self.failed("environment") => None,
            None => {
                self.error(
                    Diagnostic::error(
                        "E0112",
                        "the model has no `environment`",
                        self.anchor,
                        "this model does not say how the environment moves",
                    )
                    .with_help(self.environment_example()),
                );
                None
            }
            Some((branches, span)) => {
                if ok && branches.is_empty() {
                    self.error(
                        Diagnostic::error("E0112", "the `environment` block has no branches", span, "empty")
                            .with_help("add at least one `when GUARD: UPDATE` branch"),
                    );
                    return None;
                }
                ok.then_some(branches)
            }
        }
    }

    /// "describe the environment's moves: `environment { when u == left: x' == x - 1 }`",
    /// with the model's own output and input.
    fn environment_example(&self) -> String {
        if self.example_output().is_none() && self.example_input().is_none() {
            return "describe the environment's moves: `environment { when u == left: x' == x - 1 }`".to_string();
        }
        let guard = match self.example_output() {
            Some((name, values)) => format!("{name} == {}", values[0]),
            None => "true".to_string(),
        };
        let update = match self.example_input() {
            Some(var) => self.example_formula(var, "update"),
            None => "true".to_string(),
        };
        format!("describe the environment's moves, e.g. `environment {{ when {guard}: {update} }}`")
    }

    /// `x' == x` for every input the update does not prime.
    fn frame(&self, primed: &[VarId]) -> Vec<Formula> {
        self.scope
            .variables
            .iter()
            .enumerate()
            .filter(|(index, var)| var.role == Role::Input && !primed.contains(&VarId(*index)))
            // A reading is set by its sensor's bound in every move (`noise`), not kept.
            .filter(|(index, _)| !self.scope.readings.values().any(|reading| reading.0 == *index))
            .map(|(index, var)| keep(VarId(index), var.sort))
            .collect()
    }

    /// Warns when branch guards are equalities on one enum variable that miss a value
    /// (W0103) or name a value twice (W0104).
    fn check_enum_cover(&mut self, guards: Vec<&Expr>, block: Span) {
        let mut var_name: Option<String> = None;
        let mut covered: Vec<(String, Span)> = Vec::new();
        for guard in &guards {
            let mut values = Vec::new();
            if !enum_guard_values(guard, &mut var_name, &mut values) {
                return;
            }
            covered.extend(values);
        }
        let Some(name) = var_name else { return };
        let Some(Symbol::Var(id)) = self.scope.lookup(&name) else {
            return;
        };
        let Sort::Enum(enum_id) = self.scope.variables[id.0].sort else {
            return;
        };
        let values = self.scope.enums[enum_id.0].values.clone();
        if covered.iter().any(|(value, _)| !values.contains(value)) {
            return;
        }
        for value in &values {
            let hits: Vec<Span> = covered.iter().filter(|(v, _)| v == value).map(|(_, span)| *span).collect();
            if hits.is_empty() {
                let guard_span = Span::new(block.start, block.start + "environment".len());
                self.diagnostics.push(
                    Diagnostic::warning(
                        "W0103",
                        format!("no environment branch applies when `{name} == {value}`"),
                        guard_span,
                        format!("`{value}` is not covered"),
                    )
                    .with_note("in such states the environment has no move, which counts as a loss for the environment: the system wins by choosing it")
                    .with_help(format!("add `when {name} == {value}: ...` (an empty update is written `true`)")),
                );
            } else if hits.len() > 1 {
                self.diagnostics.push(
                    Diagnostic::warning(
                        "W0104",
                        format!("two environment branches apply when `{name} == {value}`"),
                        hits[1],
                        "second branch for this value",
                    )
                    .with_label(hits[0], "first branch")
                    .with_note("branches are alternatives: the environment may take either"),
                );
            }
        }
    }

    /// The bounds of the noisy sensors (`observe x within δ`): every initial state and
    /// every environment move's successor has each reading within δ of its value,
    /// `x_reading - x <= δ && x - x_reading <= δ`; the environment picks the error.
    fn noise(
        &mut self,
        model: &Model,
        init: Option<Formula>,
        environment: Option<Vec<EnvironmentBranch>>,
    ) -> (Option<Formula>, Option<Vec<EnvironmentBranch>>) {
        let mut bounds: Vec<(VarId, VarId, Rational)> = Vec::new();
        for (_, var, delta) in model.noisy_sensors() {
            let Some(Symbol::Var(id)) = self.scope.lookup(&var.name) else { continue };
            let Some(&reading) = self.scope.readings.get(&id) else { continue };
            // Reported by `sensor_model` when it is not a constant.
            let mut quiet = Vec::new();
            let mut lowerer = Lowerer::new(&self.scope, Place::Constant, &mut quiet);
            if let Some(Typed::Num(Term::Const(bound))) = lowerer.lower(delta) {
                bounds.push((id, reading, bound));
            }
        }
        if bounds.is_empty() {
            return (init, environment);
        }
        let within = |time: Time| {
            Formula::and(bounds.iter().flat_map(|(value, reading, bound)| {
                let difference = |a: VarId, b: VarId| Term::Var(a, time).minus(Term::Var(b, time));
                [
                    Formula::Compare(Comparison::Le, difference(*reading, *value), Term::Const(bound.clone())),
                    Formula::Compare(Comparison::Le, difference(*value, *reading), Term::Const(bound.clone())),
                ]
            }))
        };
        let init = init.map(|init| Formula::and([init, within(Time::Current)]));
        let environment = environment.map(|branches| {
            branches
                .into_iter()
                .map(|branch| EnvironmentBranch {
                    guard: branch.guard,
                    update: Formula::and([branch.update, within(Time::Next)]),
                })
                .collect()
        });
        (init, environment)
    }

    /// The `hint` lines: state formulas, like specifications (a hint that does not
    /// check is reported and left out; the game does not depend on it).
    fn hints(&mut self, model: &Model) -> Vec<Formula> {
        let mut hints = Vec::new();
        for item in &model.items {
            let ItemKind::Hint { formula } = &item.kind else {
                continue;
            };
            hints.extend(self.formula(formula, Place::Hint));
        }
        hints
    }

    /// The objective beyond safety: the one `eventually φ`, `always eventually φ` or
    /// `eventually always φ` (a state formula, like a specification), or safety alone. A
    /// second goal and the temporal combinations psg does not support are errors that
    /// say what is supported.
    fn objective(&mut self, model: &Model) -> Option<Objective> {
        let mut goal: Option<(GoalKind, Formula)> = None;
        let mut first: Option<(Span, GoalKind, &Expr)> = None;
        let mut ok = true;
        for item in &model.items {
            match &item.kind {
                ItemKind::Goal { kind, formula } => {
                    if let Some((first, first_kind, first_formula)) = first {
                        let help = if first_kind == *kind && *kind == GoalKind::Reach {
                            format!(
                                "if reaching either goal will do, write one goal: `eventually {} || {}`",
                                disjunct(first_formula),
                                disjunct(formula)
                            )
                        } else if first_kind == *kind {
                            format!(
                                "two goals of one kind at once (a generalized objective) are not supported; if either will do, write one goal: `{} {} || {}`",
                                kind.keyword(),
                                disjunct(first_formula),
                                disjunct(formula)
                            )
                        } else {
                            "objectives of two kinds at once are not supported; keep one of them".to_string()
                        };
                        self.error(
                            Diagnostic::error(
                                "E0163",
                                "a model may have at most one goal (`eventually`, `always eventually` or `eventually always`)",
                                item.span,
                                "second goal",
                            )
                            .with_label(first, "first goal")
                            .with_note(
                                "psg supports one `eventually φ`, `always eventually φ` or `eventually always φ` with any number of `always not ψ`",
                            )
                            .with_help(help),
                        );
                        ok = false;
                        continue;
                    }
                    first = Some((item.span, *kind, formula));
                    match self.formula(formula, Place::Reach) {
                        Some(lowered) => goal = Some((*kind, lowered)),
                        None => ok = false,
                    }
                }
                ItemKind::UnsupportedTemporal { operators, span, formula } => {
                    let formula = crate::syntax::format::expr(formula);
                    let help = match *operators {
                        "always eventually always" => format!(
                            "from some point on always is the same as `eventually always {formula}` (a persistence goal)"
                        ),
                        "eventually always eventually" => format!(
                            "infinitely often from some point on is the same as `always eventually {formula}` (a recurrence goal)"
                        ),
                        _ => format!("never reaching φ is the safety specification `always not {formula}`"),
                    };
                    self.error(
                        Diagnostic::error(
                            "E0164",
                            format!("`{operators}` is not supported"),
                            *span,
                            "a nested temporal operator; not supported",
                        )
                        .with_note(
                            "psg supports `always not ψ`, `eventually φ`, `always eventually φ` and `eventually always φ` over state formulas; temporal operators nest no deeper",
                        )
                        .with_help(help),
                    );
                    ok = false;
                }
                _ => {}
            }
        }
        ok.then_some(match goal {
            None => Objective::Safety,
            Some((GoalKind::Reach, goal)) => Objective::Reach { goal },
            Some((GoalKind::Buchi, goal)) => Objective::Buchi { goal },
            Some((GoalKind::CoBuchi, goal)) => Objective::CoBuchi { goal },
        })
    }

    /// The `always not` lines. `has_goal`: the model has an objective beyond safety,
    /// so it needs none of them.
    fn specs(&mut self, model: &Model, has_goal: bool) -> Option<Vec<Formula>> {
        let mut specs = Vec::new();
        let mut ok = true;
        for item in &model.items {
            let ItemKind::Spec { formula } = &item.kind else {
                continue;
            };
            match self.formula(formula, Place::Spec) {
                // Bounds another one implies say nothing (see `without_redundant_bounds`).
                Some(lowered) => specs.push(crate::ir::linear::without_redundant_bounds(lowered)),
                None => ok = false,
            }
        }
        if specs.is_empty() && ok && !has_goal && !self.failed("always") && !self.failed("eventually") {
            self.error(
                Diagnostic::error(
                    "E0113",
                    "the model has no specification",
                    self.anchor,
                    "this model has nothing to check",
                )
                .with_help(match self.example_input() {
                    Some(var) => format!(
                        "add a safety specification: the states to avoid, e.g. `always not {}`",
                        self.example_formula(var, "spec")
                    ),
                    None => match self.example_output() {
                        Some((name, values)) => format!(
                            "add a safety specification: the states to avoid, e.g. `always not {name} == {}`",
                            values[0]
                        ),
                        None => "add a safety specification, e.g. `always not (x >= 9 || x <= -1)`".to_string(),
                    },
                }),
            );
            return None;
        }
        ok.then_some(specs)
    }
}

/// A formula as written, parenthesised when it would not parse as one side of `||`.
fn disjunct(expr: &Expr) -> String {
    let text = crate::syntax::format::expr(expr);
    match &expr.kind {
        ExprKind::Binary { op: BinaryOp::Implies | BinaryOp::Iff, .. } | ExprKind::Ite { .. } => format!("({text})"),
        _ => text,
    }
}

/// E0119's help: one `sensor` line per operand of the top-level `&&` or `||`.
fn split_sensor_help(name: &str, predicate: &Expr, condition: Option<&Expr>) -> String {
    // An explicit stack, left operands first: chains are as deep as they are long.
    fn operands<'e>(expr: &'e Expr, op: BinaryOp, out: &mut Vec<&'e Expr>) {
        let mut pending = vec![expr];
        while let Some(expr) = pending.pop() {
            match &expr.strip_parens().kind {
                ExprKind::Binary { op: this, lhs, rhs } if *this == op => {
                    pending.push(rhs);
                    pending.push(lhs);
                }
                _ => out.push(expr.strip_parens()),
            }
        }
    }
    let generic = "split it into one `sensor` per comparison, e.g. `sensor low: y <= 1` and `sensor high: y >= 3`";
    let op = match &predicate.strip_parens().kind {
        ExprKind::Binary { op: op @ (BinaryOp::And | BinaryOp::Or), .. } => *op,
        _ => return generic.to_string(),
    };
    let mut parts = Vec::new();
    operands(predicate, op, &mut parts);
    let bound = |part: &Expr| match &part.kind {
        ExprKind::Binary { op: BinaryOp::Gt | BinaryOp::Ge, .. } => Some("lo"),
        ExprKind::Binary { op: BinaryOp::Lt | BinaryOp::Le, .. } => Some("hi"),
        _ => None,
    };
    let suffixes: Vec<String> = match parts.as_slice() {
        [a, b] if bound(a).is_some() && bound(b).is_some() && bound(a) != bound(b) => {
            [bound(a), bound(b)].iter().map(|s| s.unwrap_or_default().to_string()).collect()
        }
        _ => (1..=parts.len()).map(|index| index.to_string()).collect(),
    };
    let when = condition.map(|c| format!(" when {}", crate::syntax::format::expr(c))).unwrap_or_default();
    let lines: Vec<String> = parts
        .iter()
        .zip(&suffixes)
        .map(|(part, suffix)| format!("`sensor {name}_{suffix}: {}{when}`", crate::syntax::format::expr(part)))
        .collect();
    let listed = match lines.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
        None => return generic.to_string(),
    };
    format!("split it into one `sensor` per predicate: {listed}")
}

/// The product of the output enums' sizes as written, `4 × 100 × 100`.
fn describe_product(outputs: &[(VarId, usize)]) -> String {
    let factors: Vec<String> = outputs.iter().map(|(_, count)| count.to_string()).collect();
    let total = outputs.iter().fold(1u128, |acc, (_, count)| acc.saturating_mul(*count as u128));
    format!("{} = {total}", factors.join(" × "))
}

/// The variable reads of a definition body without repeats (each read through a
/// definition used twice is recorded twice, which doubles with every level of
/// `define d2 = d1 || d1`), in first-read order.
fn dedup_uses(uses: Vec<Use>) -> Vec<Use> {
    let mut seen = std::collections::HashSet::new();
    uses.into_iter().filter(|read| seen.insert(*read)).collect()
}

/// The spans of the `free x` among the top-level conjuncts of a branch's update (the
/// `&&` chain, through parentheses): where `free` may stand.
fn free_conjuncts(update: &Expr) -> Vec<Span> {
    let mut spans = Vec::new();
    let mut pending = vec![update];
    while let Some(expr) = pending.pop() {
        match &expr.kind {
            ExprKind::Paren(inner) => pending.push(inner),
            ExprKind::Binary { op: BinaryOp::And, lhs, rhs } => pending.extend([lhs.as_ref(), rhs.as_ref()]),
            ExprKind::Free { .. } => spans.push(expr.span),
            _ => {}
        }
    }
    spans
}

/// The span of the keyword that starts a declaration.
fn keyword_span(item: Span, keyword: &str) -> Span {
    Span::new(item.start, item.end.min(item.start + keyword.len()))
}

/// `x' == x` (or `<=>` for bools).
fn keep(var: VarId, sort: Sort) -> Formula {
    match sort {
        Sort::Bool => {
            Formula::Iff(Box::new(Formula::BoolVar(var, Time::Next)), Box::new(Formula::BoolVar(var, Time::Current)))
        }
        Sort::Enum(_) => EnumTerm::Var(var, Time::Next).eq(EnumTerm::Var(var, Time::Current)),
        Sort::Int | Sort::Real => {
            Formula::Compare(Comparison::Eq, Term::Var(var, Time::Next), Term::Var(var, Time::Current))
        }
    }
}

/// The conjuncts of `a && (b && c)` as written, parentheses dropped; iterative, so
/// a chain is as deep as it is long.
fn conjuncts(expr: &Expr) -> Vec<&Expr> {
    let mut out = Vec::new();
    let mut pending = vec![expr];
    while let Some(expr) = pending.pop() {
        match &expr.kind {
            ExprKind::Paren(inner) => pending.push(inner),
            ExprKind::Binary { op: BinaryOp::And, lhs, rhs } => {
                pending.push(rhs);
                pending.push(lhs);
            }
            _ => out.push(expr),
        }
    }
    out
}

/// `x' == TERM` (or `x' <=> F`): the name on the left and the value.
fn assignment(expr: &Expr) -> Option<(&Ident, &Expr)> {
    let ExprKind::Binary { op: BinaryOp::Eq | BinaryOp::Iff, lhs, rhs } = &expr.kind else {
        return None;
    };
    let mut lhs = lhs.as_ref();
    while let ExprKind::Paren(inner) = &lhs.kind {
        lhs = inner;
    }
    match &lhs.kind {
        ExprKind::Name { name, primed: true } => Some((name, rhs)),
        _ => None,
    }
}

/// Whether a term's value is an integer whenever its variables' values are: int
/// variables, integer constants and factors.
fn integral(term: &Term, variables: &[Variable]) -> bool {
    match term {
        Term::Const(value) => value.is_integer(),
        Term::Var(var, _) => variables[var.0].sort == Sort::Int,
        Term::Add(parts) => parts.iter().all(|part| integral(part, variables)),
        Term::Scale(factor, inner) => factor.is_integer() && integral(inner, variables),
        Term::Ite(_, a, b) => integral(a, variables) && integral(b, variables),
    }
}

/// A letter's output values, substituted into an update's condition and value.
struct LetterValues {
    values: BTreeMap<VarId, (EnumId, usize)>,
}

impl LetterValues {
    fn new(scope: &Scope, letter: &Letter) -> Self {
        let values = letter
            .values
            .iter()
            .filter_map(|&(var, value)| match scope.variables[var.0].sort {
                Sort::Enum(id) => Some((var, (id, value))),
                _ => None,
            })
            .collect();
        LetterValues { values }
    }

    fn rewrite<T>(&self, apply: impl FnOnce(&crate::ir::rewrite::Rewrite) -> T) -> T {
        let enum_value = |var: VarId| self.values.get(&var).copied();
        apply(&crate::ir::rewrite::Rewrite {
            rename: &|var, time| Some((var, time)),
            enum_value: &enum_value,
            number: &|_, _| None,
            truth: &|_, _| None,
        })
    }

    fn formula(&self, formula: &Formula) -> Formula {
        self.rewrite(|rewrite| crate::ir::rewrite::map_formula(formula, rewrite))
    }

    fn value(&self, value: &UpdateValue) -> UpdateValue {
        self.rewrite(|rewrite| match value {
            UpdateValue::Bool(formula) => UpdateValue::Bool(crate::ir::rewrite::map_formula(formula, rewrite)),
            UpdateValue::Num(term) => UpdateValue::Num(crate::ir::rewrite::map_term(term, rewrite)),
            UpdateValue::Enum(term) => UpdateValue::Enum(crate::ir::rewrite::map_enum(term, rewrite)),
        })
    }
}

/// The value that keeps `var` as it is.
fn current_value(var: VarId, sort: Sort) -> UpdateValue {
    match sort {
        Sort::Bool => UpdateValue::Bool(Formula::BoolVar(var, Time::Current)),
        Sort::Int | Sort::Real => UpdateValue::Num(Term::Var(var, Time::Current)),
        Sort::Enum(_) => UpdateValue::Enum(EnumTerm::Var(var, Time::Current)),
    }
}

/// `if condition then then else otherwise`, for values of one sort.
fn ite_value(condition: Formula, then: UpdateValue, otherwise: UpdateValue) -> UpdateValue {
    let condition = Box::new(condition);
    match (then, otherwise) {
        (UpdateValue::Bool(a), UpdateValue::Bool(b)) => {
            UpdateValue::Bool(Formula::Ite(condition, Box::new(a), Box::new(b)))
        }
        (UpdateValue::Num(a), UpdateValue::Num(b)) => UpdateValue::Num(Term::Ite(condition, Box::new(a), Box::new(b))),
        (UpdateValue::Enum(a), UpdateValue::Enum(b)) => {
            UpdateValue::Enum(EnumTerm::Ite(condition, Box::new(a), Box::new(b)))
        }
        // The values of one variable have its sort (`update_value`).
        (then, _) => then,
    }
}

/// The first input named (unprimed) on the left of a comparison, for "did you mean
/// `x'`?".
fn first_unprimed_input(expr: &Expr, scope: &Scope) -> Option<String> {
    // Depth first, left before right, with an explicit stack: chains are as deep as
    // they are long.
    let mut pending = vec![expr];
    while let Some(expr) = pending.pop() {
        match &expr.kind {
            ExprKind::Binary { op, lhs, rhs } => {
                if op.is_comparison() {
                    if let ExprKind::Name { name, primed: false } = &lhs.strip_parens().kind {
                        if let Some(Symbol::Var(id)) = scope.lookup(&name.name) {
                            if scope.variables[id.0].role == Role::Input {
                                return Some(name.name.clone());
                            }
                        }
                    }
                }
                pending.push(rhs);
                pending.push(lhs);
            }
            ExprKind::Paren(inner) | ExprKind::Unary { operand: inner, .. } => pending.push(inner),
            _ => {}
        }
    }
    None
}

/// Collects the values of a guard of the form `v == a || v == b` (on one variable);
/// false when the guard has another shape.
fn enum_guard_values(expr: &Expr, var: &mut Option<String>, values: &mut Vec<(String, Span)>) -> bool {
    // The disjuncts left to right with an explicit stack: a chain of `||` is as deep
    // as it is long.
    let mut pending = vec![expr];
    while let Some(expr) = pending.pop() {
        match &expr.strip_parens().kind {
            ExprKind::Binary { op: BinaryOp::Or, lhs, rhs } => {
                pending.push(rhs);
                pending.push(lhs);
            }
            ExprKind::Binary { op: BinaryOp::Eq, lhs, rhs } => {
                let name_of = |e: &Expr| match &e.strip_parens().kind {
                    ExprKind::Name { name, primed: false } => Some(name.name.clone()),
                    _ => None,
                };
                let value_of = |e: &Expr| match &e.strip_parens().kind {
                    ExprKind::Name { name, primed: false } => Some(name.name.clone()),
                    ExprKind::Qualified { value, .. } => Some(value.name.clone()),
                    _ => None,
                };
                let (Some(left), Some(right)) = (name_of(lhs), value_of(rhs)) else {
                    return false;
                };
                match var {
                    Some(existing) if *existing != left => return false,
                    _ => {
                        *var = Some(left);
                        values.push((right, expr.span));
                    }
                }
            }
            _ => return false,
        }
    }
    true
}

/// Evaluates a formula over outputs only on one letter.
fn evaluate_on_letter(formula: &Formula, letter: &Letter) -> bool {
    fn value(term: &EnumTerm, letter: &Letter) -> Option<(usize, bool)> {
        match term {
            EnumTerm::Value(_, index) => Some((*index, true)),
            EnumTerm::Var(var, _) => letter.values.iter().find(|(v, _)| v == var).map(|(_, index)| (*index, true)),
            EnumTerm::Ite(c, a, b) => {
                if evaluate_on_letter(c, letter) {
                    value(a, letter)
                } else {
                    value(b, letter)
                }
            }
        }
    }
    match formula {
        Formula::Const(value) => *value,
        Formula::Not(inner) => !evaluate_on_letter(inner, letter),
        Formula::And(parts) => parts.iter().all(|part| evaluate_on_letter(part, letter)),
        Formula::Or(parts) => parts.iter().any(|part| evaluate_on_letter(part, letter)),
        Formula::Implies(a, b) => !evaluate_on_letter(a, letter) || evaluate_on_letter(b, letter),
        Formula::Iff(a, b) => evaluate_on_letter(a, letter) == evaluate_on_letter(b, letter),
        Formula::Ite(c, a, b) => {
            if evaluate_on_letter(c, letter) {
                evaluate_on_letter(a, letter)
            } else {
                evaluate_on_letter(b, letter)
            }
        }
        Formula::EnumEq(a, b) => match (value(a, letter), value(b, letter)) {
            (Some((x, _)), Some((y, _))) => x == y,
            _ => false,
        },
        // Integer outputs are numbers: `speed <= 1` compares terms over the letter.
        Formula::Compare(op, a, b) => match (number_on_letter(a, letter), number_on_letter(b, letter)) {
            (Some(x), Some(y)) => op.holds(&x, &y),
            _ => false,
        },
        // The checker only lets outputs into a choice formula, so nothing else occurs.
        Formula::BoolVar(..) | Formula::Turn(_) => false,
    }
}

/// The value of a numeric term of a choice formula on a letter: constants and the
/// terms of integer outputs (`if speed == 0 then 0 else ...`); `None` for anything
/// else (a numeric variable, which a choice formula cannot read).
fn number_on_letter(term: &Term, letter: &Letter) -> Option<Rational> {
    match term {
        Term::Const(value) => Some(value.clone()),
        Term::Var(..) => None,
        Term::Add(parts) => {
            let mut sum = Rational::zero();
            for part in parts {
                sum = sum.add(&number_on_letter(part, letter)?);
            }
            Some(sum)
        }
        Term::Scale(factor, inner) => Some(factor.mul(&number_on_letter(inner, letter)?)),
        Term::Ite(c, a, b) => {
            if evaluate_on_letter(c, letter) {
                number_on_letter(a, letter)
            } else {
                number_on_letter(b, letter)
            }
        }
    }
}

#[cfg(test)]
mod tests;
