//! The checker's symbol table: every declared name, the enums and variables built so
//! far, and the "did you mean" help for names that are not declared.

use std::collections::{BTreeMap, BTreeSet};

use crate::diagnostic::{closest, Diagnostic};
use crate::ir::{EnumId, EnumType, Rational, Role, VarId, Variable};
use crate::syntax::ast::Ident;
use crate::syntax::Span;

use super::expr::{Typed, Use};

/// A `define`, lowered once where it is declared and re-checked where it is used.
///
/// Each use is a copy of the value, except the last use of the file when it is in a
/// later definition's body: that one takes the value. So a chain `define d_k = d_(k-1)
/// && x <= k` builds each conjunction once, extending the last (`Formula::and` reuses
/// its first operand's vector), in time and memory linear in the file; copying at
/// every level kept all 8,000 prefixes of an 8,000-definition chain (4.9 GB).
#[derive(Debug)]
pub struct Definition {
    value: std::sync::Mutex<Option<Typed>>,
    /// Every variable the body reads, for checking the places it is used in.
    pub uses: Vec<Use>,
    /// Whether the body names `turn` as written (before folding: `turn == system || true`
    /// mentions it), so that a use of the definition does too.
    pub mentions_turn: bool,
    pub span: Span,
    /// The number of IR nodes of the value: each use adds this much to the expression
    /// it is used in, which is limited (E0132).
    pub size: usize,
    /// The uses of the name in the file not lowered yet (counted on the syntax, see
    /// [`name_references`]; a count too high only costs a copy).
    references_left: std::sync::atomic::AtomicUsize,
}

impl Definition {
    pub fn new(
        value: Typed,
        uses: Vec<Use>,
        mentions_turn: bool,
        span: Span,
        size: usize,
        references: usize,
    ) -> Definition {
        Definition {
            value: std::sync::Mutex::new(Some(value)),
            uses,
            span,
            size,
            mentions_turn,
            references_left: std::sync::atomic::AtomicUsize::new(references),
        }
    }

    /// The value for one use: taken when `may_take` (the use is in a definition's
    /// body) and no use of the name is left in the file, else copied. `None` only if
    /// the value was taken already, which the count of uses rules out.
    pub fn expand(&self, may_take: bool) -> Option<Typed> {
        use std::sync::atomic::Ordering;
        let left = self.references_left.load(Ordering::SeqCst).saturating_sub(1);
        self.references_left.store(left, Ordering::SeqCst);
        let mut value = self.value.lock().ok()?;
        if may_take && left == 0 {
            value.take()
        } else {
            #[cfg(test)]
            COPIED.with(|copied| copied.set(copied.get() + self.size));
            value.clone()
        }
    }

    /// Nodes copied by [`Definition::expand`] so far in this thread (for tests).
    #[cfg(test)]
    pub fn copied() -> usize {
        COPIED.with(|copied| copied.get())
    }
}

#[cfg(test)]
thread_local! {
    static COPIED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// How often each name is used in the model's expressions (`x` and `x'` alike), for
/// [`Definition`]'s last use. Walks every expression of every declaration with a
/// stack (chains are long); a kind of declaration added later must be added here,
/// which the exhaustive match enforces.
pub fn name_references(model: &crate::syntax::ast::Model) -> BTreeMap<String, usize> {
    use crate::syntax::ast::{EnvironmentBody, Expr, ExprKind, ItemKind, Observation, TypeExpr};
    let mut stack: Vec<&Expr> = Vec::new();
    fn range(ty: &TypeExpr) -> Vec<&Expr> {
        match ty {
            TypeExpr::Range { lo, hi, .. } | TypeExpr::RealRange { lo, hi, .. } => vec![lo, hi],
            TypeExpr::Real(_) | TypeExpr::Int(_) | TypeExpr::Bool(_) | TypeExpr::Named(_) => Vec::new(),
        }
    }
    for item in &model.items {
        match &item.kind {
            ItemKind::Game { .. } | ItemKind::Enum { .. } => {}
            ItemKind::Const { value, .. } => stack.push(value),
            ItemKind::Input { ty, .. } | ItemKind::Output { ty, .. } => stack.extend(range(ty)),
            ItemKind::Observe { observation, .. } => match observation {
                Observation::When(formula) | Observation::Within(formula) => stack.push(formula),
                Observation::Always(_) | Observation::Never(_) => {}
            },
            ItemKind::Sensor { predicate, condition, .. } => {
                stack.push(predicate);
                stack.extend(condition);
            }
            ItemKind::Define { body, .. } => stack.push(body),
            ItemKind::Init { formula }
            | ItemKind::Spec { formula }
            | ItemKind::Goal { formula, .. }
            | ItemKind::UnsupportedTemporal { formula, .. }
            | ItemKind::Hint { formula } => stack.push(formula),
            ItemKind::System { clauses, updates } => {
                for clause in clauses {
                    stack.push(&clause.choice);
                    stack.push(&clause.guard);
                }
                for update in updates {
                    stack.push(&update.guard);
                    stack.push(&update.update);
                }
            }
            ItemKind::Environment { body } => match body {
                EnvironmentBody::Branches(branches) => {
                    for branch in branches {
                        stack.push(&branch.guard);
                        stack.push(&branch.update);
                    }
                }
                EnvironmentBody::Formula(formula) => stack.push(formula),
            },
        }
    }
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    while let Some(expr) = stack.pop() {
        match &expr.kind {
            ExprKind::Name { name, .. } => *counts.entry(name.name.clone()).or_default() += 1,
            ExprKind::Number(_)
            | ExprKind::Bool(_)
            | ExprKind::Qualified { .. }
            | ExprKind::Turn
            | ExprKind::Free { .. }
            | ExprKind::Player(_) => {}
            ExprKind::Unary { operand, .. } | ExprKind::Paren(operand) => stack.push(operand),
            ExprKind::Binary { lhs, rhs, .. } => {
                stack.push(lhs);
                stack.push(rhs);
            }
            ExprKind::Ite { cond, then, els } => {
                stack.push(cond);
                stack.push(then);
                stack.push(els);
            }
            ExprKind::Call { args, .. } => stack.extend(args),
        }
    }
    counts
}

/// What a name stands for.
#[derive(Debug, Clone)]
pub enum Symbol {
    Enum(EnumId),
    Const(Rational),
    Var(VarId),
    /// Shared, not copied: [`Scope::lookup`] clones symbols, and a definition's value
    /// may be large.
    Define(std::sync::Arc<Definition>),
    /// The name of a predicate sensor (used only in reports), with its predicate as
    /// written.
    SensorName(String),
    /// A declaration with errors: uses of it are not reported again.
    Broken,
}

#[derive(Debug, Default)]
pub struct Scope {
    names: BTreeMap<String, (Symbol, Span)>,
    enum_values: BTreeMap<String, Vec<(EnumId, usize, Span)>>,
    /// Every name declared anywhere in the file, for "used before its declaration".
    pub declared_later: BTreeMap<String, Span>,
    /// The names of every input and output in the file, known before their types.
    pub variable_names: BTreeSet<String>,
    pub enums: Vec<EnumType>,
    pub variables: Vec<Variable>,
    /// Variables whose type had errors.
    pub broken: BTreeSet<VarId>,
    /// The readings of noisy sensors (`observe x within δ`): each value's reading,
    /// an input `x_reading` declared after the model's own variables.
    pub readings: BTreeMap<VarId, VarId>,
}

impl Scope {
    pub fn lookup(&self, name: &str) -> Option<Symbol> {
        self.names.get(name).map(|(symbol, _)| symbol.clone())
    }

    /// Where `name` was declared, as a declaration or an enum value.
    pub fn declared_at(&self, name: &str) -> Option<Span> {
        self.non_value_declared_at(name)
            .or_else(|| self.enum_values.get(name).and_then(|values| values.first()).map(|(_, _, span)| *span))
    }

    pub fn non_value_declared_at(&self, name: &str) -> Option<Span> {
        self.names.get(name).map(|(_, span)| *span)
    }

    pub fn insert(&mut self, ident: &Ident, symbol: Symbol) {
        self.names.insert(ident.name.clone(), (symbol, ident.span));
    }

    pub fn add_enum_value(&mut self, name: &str, id: EnumId, index: usize, span: Span) {
        self.enum_values.entry(name.to_string()).or_default().push((id, index, span));
    }

    /// The enums (and value indices) that have a value called `name`.
    pub fn enum_value(&self, name: &str) -> Option<Vec<(EnumId, usize)>> {
        self.enum_values.get(name).map(|values| values.iter().map(|(id, index, _)| (*id, *index)).collect())
    }

    fn names_of(&self, role: Role) -> Vec<&str> {
        self.variables.iter().filter(|var| var.role == role).map(|var| var.name.as_str()).collect()
    }

    /// E0102 for a name that should be an input, suggesting only inputs.
    pub fn undeclared_input(&self, ident: &Ident) -> Diagnostic {
        let inputs = self.names_of(Role::Input);
        let mut diagnostic =
            Diagnostic::error("E0102", format!("`{}` is not declared", ident.name), ident.span, "expected an input");
        if let Some(best) = closest(&ident.name, inputs.iter().copied()) {
            diagnostic = diagnostic.with_help(format!("did you mean `{best}`?"));
        }
        let note = if inputs.is_empty() {
            "no inputs are declared".to_string()
        } else {
            format!("inputs are {}", inputs.join(", "))
        };
        diagnostic.with_note(note)
    }

    /// E0102 (or E0128 when the name is declared further down), with the closest
    /// declared name and the list of inputs.
    pub fn undeclared(&self, ident: &Ident, wanted: &str) -> Diagnostic {
        if let Some(later) = self.declared_later.get(&ident.name) {
            if later.start > ident.span.start {
                return Diagnostic::error(
                    "E0128",
                    format!("`{}` is used before its declaration", ident.name),
                    ident.span,
                    "used here",
                )
                .with_label(*later, "declared here")
                .with_help("constants and definitions must be declared before they are used; move the declaration up");
            }
        }
        let candidates = self.names.keys().map(String::as_str).chain(self.enum_values.keys().map(String::as_str));
        let mut diagnostic = Diagnostic::error(
            "E0102",
            format!("`{}` is not declared", ident.name),
            ident.span,
            format!("expected {wanted}"),
        );
        if let Some(best) = closest(&ident.name, candidates) {
            diagnostic = diagnostic.with_help(format!("did you mean `{best}`?"));
        }
        let inputs = self.names_of(Role::Input);
        let outputs = self.names_of(Role::Output);
        let mut note = if inputs.is_empty() {
            "no inputs are declared".to_string()
        } else {
            format!("inputs are {}", inputs.join(", "))
        };
        if !outputs.is_empty() {
            note.push_str(&format!("; outputs are {}", outputs.join(", ")));
        }
        diagnostic.with_note(note)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "game g\nenum M { a, b }\ninput x: int\noutput u: M\nobserve x always\ninit x == 0 && u == a\nenvironment {\n  when u == a: x' == x + 1\n  when u == b: x' == x - 1\n}\n";

    fn chain(n: usize, spec: &str) -> String {
        let mut text = format!("{HEAD}define d_0 = x >= 0\n");
        for k in 1..=n {
            text.push_str(&format!("define d_{k} = d_{} && x <= {k}\n", k - 1));
        }
        text.push_str(spec);
        text
    }

    #[test]
    fn a_chain_of_definitions_is_built_without_copying_its_prefixes() {
        let n = 3000;
        let before = Definition::copied();
        let (_, checked) = crate::check::check_source(&chain(n, &format!("always not !d_{n}\n")));
        let copied = Definition::copied() - before;
        assert!(checked.diagnostics.iter().all(|d| !d.is_error()), "{:?}", checked.diagnostics);
        let game = checked.game.unwrap_or_else(|| panic!("no game"));
        // Only the spec's use copies (about 3n nodes); copying at every level was n²/... .
        assert!(copied <= 4 * n, "{copied} nodes copied for a chain of {n}");
        // The chain means `x >= 0 && x <= 1` (the spec keeps the strongest bound of a
        // conjunction on one term).
        let printed = crate::ir::print_game(&game);
        assert!(printed.contains("!(x >= 0 && x <= 1)"), "{printed}");
    }

    #[test]
    fn a_definition_used_again_after_a_later_definition_is_still_whole() {
        let text = format!("{HEAD}define near = x >= 1 && x <= 2\ndefine both = near || near\ndefine more = near && x != 3\nalways not more || both || near\n");
        let (_, checked) = crate::check::check_source(&text);
        let game = checked.game.unwrap_or_else(|| panic!("{:?}", checked.diagnostics));
        let spec = crate::ir::print_game(&game);
        // `near` appears whole five times: twice in `both`, once in `more`, once alone.
        assert_eq!(spec.matches("x >= 1").count(), spec.matches("x <= 2").count(), "{spec}");
        let (_, alone) = crate::check::check_source(&format!("{HEAD}always not (x >= 1 && x <= 2 && x != 3) || (x >= 1 && x <= 2 || x >= 1 && x <= 2) || x >= 1 && x <= 2\n"));
        let expected = crate::ir::print_game(&alone.game.unwrap_or_else(|| panic!("{:?}", alone.diagnostics)));
        assert_eq!(spec, expected);
    }

    #[test]
    fn every_expression_of_a_model_counts_its_names() {
        let text = "game g\nconst c = 2\nenum M { a, b }\ninput x: int[0..c]\ninput y: int\noutput u: M\nobserve x always\nobserve y when x >= c\nsensor s: y >= x\ndefine d = x' >= y\ninit x == 0 && u == a\nsystem {\n  allow u == a when x >= 0\n}\nenvironment {\n  when u == a: d\n  when u == b: x' == (if y > 0 then x else -x)\n}\nalways not x >= c\n";
        let parsed = crate::syntax::parser::parse(text);
        assert!(parsed.diagnostics.is_empty(), "{:?}", parsed.diagnostics);
        let counts = name_references(&parsed.model);
        assert_eq!(counts.get("c"), Some(&3));
        assert_eq!(counts.get("x"), Some(&9));
        assert_eq!(counts.get("y"), Some(&3));
        assert_eq!(counts.get("d"), Some(&1));
        assert_eq!(counts.get("u"), Some(&4));
    }
}
