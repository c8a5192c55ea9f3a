//! The checker's symbol table: every declared name, the enums and variables built so
//! far, and the "did you mean" help for names that are not declared.

use std::collections::{BTreeMap, BTreeSet};

use crate::diagnostic::{closest, Diagnostic};
use crate::ir::{EnumId, EnumType, Rational, Role, VarId, Variable};
use crate::syntax::ast::Ident;
use crate::syntax::Span;

use super::expr::{Typed, Use};

/// A `define`, lowered once where it is declared and re-checked where it is used.
#[derive(Debug, Clone)]
pub struct Definition {
    pub value: Typed,
    /// Every variable the body reads, for checking the places it is used in.
    pub uses: Vec<Use>,
    /// Whether the body names `turn` as written (before folding: `turn == system || true`
    /// mentions it), so that a use of the definition does too.
    pub mentions_turn: bool,
    pub span: Span,
    /// The number of IR nodes of `value`: each use adds this much to the expression
    /// it is used in, which is limited (E0132).
    pub size: usize,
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
