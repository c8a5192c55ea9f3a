//! What the server knows about one document: the parse, the checker's diagnostics, every
//! declaration, and every occurrence of a name with the declaration it stands for.
//!
//! Names are resolved here from the syntax tree, by the language's rules
//! (docs/language.md): all names share one namespace, a declared name wins over an enum
//! value of the same spelling (as in the checker's lookup), and a bare enum value that
//! several enums have is the one of the enum on the other side of its `==`/`!=` (or of
//! the enclosing comparison, through parentheses and `if`). This works on a file with
//! errors too: the parser keeps every declaration that parsed, so hover, go to
//! definition and rename keep working while one line is broken.

use std::collections::BTreeMap;

use crate::check::check_source;
use crate::diagnostic::Diagnostic;
use crate::syntax::ast::{BinaryOp, Expr, ExprKind, Ident, Item, ItemKind, Observation, TypeExpr};
use crate::syntax::{ParsedFile, Span};

/// What a declared name is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeclKind {
    Game,
    Enum,
    /// A value of the enum declared by `decls[owner]`.
    EnumValue {
        owner: usize,
    },
    Const,
    Input,
    Output,
    Define,
    Sensor,
    /// The reading `x_reading` of a noisy sensor, `observe x within δ`, declared by
    /// that line (it has no name of its own in the text: the declaration's span is
    /// the `x` of the line, and renaming `x` renames it).
    Reading {
        value: usize,
    },
}

impl DeclKind {
    pub fn describe(self) -> &'static str {
        match self {
            DeclKind::Game => "game",
            DeclKind::Enum => "enum",
            DeclKind::EnumValue { .. } => "enum value",
            DeclKind::Const => "constant",
            DeclKind::Input => "input",
            DeclKind::Output => "output",
            DeclKind::Define => "definition",
            DeclKind::Sensor => "predicate sensor",
            DeclKind::Reading { .. } => "noisy sensor's reading",
        }
    }
}

/// One declared name.
#[derive(Debug, Clone)]
pub struct Decl {
    pub name: String,
    pub kind: DeclKind,
    /// The span of the name where it is declared.
    pub span: Span,
    /// The declaration it is part of: an index into the model's items.
    pub item: usize,
}

/// A name written in the file, declaring or using a declaration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Occurrence {
    /// The name alone (without a prime or an enum qualifier).
    pub span: Span,
    /// An index into [`Analysis::decls`].
    pub decl: usize,
    /// Whether this is the declaration itself.
    pub declaration: bool,
    /// Whether the name is primed (`x'`).
    pub primed: bool,
}

/// Everything known about one version of a document.
pub struct Analysis {
    pub text: String,
    pub parsed: ParsedFile,
    /// The parser's and the checker's diagnostics, in source order.
    pub diagnostics: Vec<Diagnostic>,
    pub decls: Vec<Decl>,
    /// Sorted by position.
    pub occurrences: Vec<Occurrence>,
}

impl Analysis {
    /// Parses and checks `text` (never the solver: this is fast and cannot block).
    pub fn new(text: &str) -> Analysis {
        let (parsed, checked) = check_source(text);
        let mut resolver = Resolver::default();
        resolver.declare(&parsed.model.items);
        resolver.resolve(&parsed.model.items);
        let Resolver { decls, mut occurrences, .. } = resolver;
        occurrences.sort_by_key(|occurrence| (occurrence.span.start, occurrence.span.end));
        occurrences.dedup();
        Analysis { text: text.to_string(), parsed, diagnostics: checked.diagnostics, decls, occurrences }
    }

    pub fn items(&self) -> &[Item] {
        &self.parsed.model.items
    }

    /// The occurrence of a name at `offset`: the one containing it, else one that ends
    /// exactly there (the cursor just after a name).
    pub fn occurrence_at(&self, offset: usize) -> Option<Occurrence> {
        let containing = self.occurrences.iter().find(|occurrence| occurrence.span.contains(offset));
        containing.or_else(|| self.occurrences.iter().find(|occurrence| occurrence.span.end == offset)).copied()
    }

    /// Every occurrence of declaration `decl`, its declaration included.
    pub fn occurrences_of(&self, decl: usize) -> impl Iterator<Item = &Occurrence> {
        self.occurrences.iter().filter(move |occurrence| occurrence.decl == decl)
    }

    /// The source text of a span.
    pub fn slice(&self, span: Span) -> &str {
        self.text.get(span.start..span.end).unwrap_or("")
    }

    /// The first declaration (not an enum value) called `name`.
    pub fn lookup(&self, name: &str) -> Option<usize> {
        self.decls.iter().position(|decl| decl.name == name && !matches!(decl.kind, DeclKind::EnumValue { .. }))
    }

    /// The values of the enum declared by `decls[owner]`.
    pub fn values_of(&self, owner: usize) -> impl Iterator<Item = &Decl> {
        self.decls.iter().filter(move |decl| decl.kind == DeclKind::EnumValue { owner })
    }

    /// The declared type of an input or output, as written.
    pub fn type_of(&self, decl: usize) -> Option<&TypeExpr> {
        match &self.items().get(self.decls.get(decl)?.item)?.kind {
            ItemKind::Input { ty, .. } | ItemKind::Output { ty, .. } => Some(ty),
            _ => None,
        }
    }
}

#[derive(Default)]
struct Resolver {
    decls: Vec<Decl>,
    occurrences: Vec<Occurrence>,
    /// The first declaration of each name that is not an enum value.
    names: BTreeMap<String, usize>,
    /// The declarations of the enum values of each spelling.
    values: BTreeMap<String, Vec<usize>>,
    /// The enum type (a declaration index) of each enum-typed variable, by name.
    variable_enums: BTreeMap<String, usize>,
    /// The body of each definition, by name, for the enum a definition stands for.
    definitions: BTreeMap<String, usize>,
}

/// How deep [`Resolver::enum_of`] looks through parentheses, `if` and definitions.
const ENUM_OF_DEPTH: usize = 16;

impl Resolver {
    fn add(&mut self, ident: &Ident, kind: DeclKind, item: usize) -> usize {
        let index = self.decls.len();
        self.decls.push(Decl { name: ident.name.clone(), kind, span: ident.span, item });
        self.occurrences.push(Occurrence { span: ident.span, decl: index, declaration: true, primed: false });
        match kind {
            DeclKind::EnumValue { .. } => self.values.entry(ident.name.clone()).or_default().push(index),
            DeclKind::Game => {}
            _ => {
                self.names.entry(ident.name.clone()).or_insert(index);
            }
        }
        index
    }

    fn declare(&mut self, items: &[Item]) {
        for (index, item) in items.iter().enumerate() {
            match &item.kind {
                ItemKind::Game { name } => {
                    self.add(name, DeclKind::Game, index);
                }
                ItemKind::Enum { name, values } => {
                    let owner = self.add(name, DeclKind::Enum, index);
                    for value in values {
                        self.add(value, DeclKind::EnumValue { owner }, index);
                    }
                }
                ItemKind::Const { name, .. } => {
                    self.add(name, DeclKind::Const, index);
                }
                ItemKind::Input { name, .. } => {
                    self.add(name, DeclKind::Input, index);
                }
                ItemKind::Output { name, .. } => {
                    self.add(name, DeclKind::Output, index);
                }
                ItemKind::Define { name, .. } => {
                    self.add(name, DeclKind::Define, index);
                    self.definitions.entry(name.name.clone()).or_insert(index);
                }
                ItemKind::Sensor { name, .. } => {
                    self.add(name, DeclKind::Sensor, index);
                }
                _ => {}
            }
        }
        // Readings after every declaration, as the checker declares them.
        for (index, item) in items.iter().enumerate() {
            let ItemKind::Observe { vars, observation: Observation::Within(_) } = &item.kind else { continue };
            for var in vars {
                let reading = format!("{}_reading", var.name);
                let Some(&value) = self.names.get(&var.name) else { continue };
                if self.decls[value].kind != DeclKind::Input || self.names.contains_key(&reading) {
                    continue;
                }
                // No declaring occurrence: the text has no `x_reading` to rename.
                let decl = self.decls.len();
                self.decls.push(Decl {
                    name: reading.clone(),
                    kind: DeclKind::Reading { value },
                    span: var.span,
                    item: index,
                });
                self.names.insert(reading, decl);
            }
        }
        for item in items {
            if let ItemKind::Input { name, ty: TypeExpr::Named(ty) }
            | ItemKind::Output { name, ty: TypeExpr::Named(ty) } = &item.kind
            {
                if let Some(&decl) = self.names.get(&ty.name).filter(|&&d| self.decls[d].kind == DeclKind::Enum) {
                    self.variable_enums.entry(name.name.clone()).or_insert(decl);
                }
            }
        }
    }

    fn use_name(&mut self, ident: &Ident, decl: usize, primed: bool) {
        self.occurrences.push(Occurrence { span: ident.span, decl, declaration: false, primed });
    }

    /// The enum declaration named `name`, if it is one.
    fn enum_named(&self, name: &str) -> Option<usize> {
        self.names.get(name).copied().filter(|&decl| self.decls[decl].kind == DeclKind::Enum)
    }

    fn resolve(&mut self, items: &[Item]) {
        for item in items {
            match &item.kind {
                ItemKind::Input { ty, .. } | ItemKind::Output { ty, .. } => match ty {
                    TypeExpr::Named(ty) => {
                        if let Some(&decl) = self.names.get(&ty.name) {
                            self.use_name(ty, decl, false);
                        }
                    }
                    TypeExpr::Range { lo, hi, .. } | TypeExpr::RealRange { lo, hi, .. } => {
                        self.expr(lo);
                        self.expr(hi);
                    }
                    _ => {}
                },
                ItemKind::Observe { vars, observation } => {
                    for var in vars {
                        if let Some(&decl) = self.names.get(&var.name) {
                            self.use_name(var, decl, false);
                        }
                    }
                    if let Observation::When(expr) | Observation::Within(expr) = observation {
                        self.expr(expr);
                    }
                }
                _ => {
                    for expr in item.expressions() {
                        self.expr(expr);
                    }
                }
            }
        }
    }

    /// Resolves every name in `root`, walking it with an explicit stack (a chain of
    /// 10⁵ `&&` is as deep as it is long). Each entry carries the enum a bare value
    /// there is expected to belong to.
    fn expr(&mut self, root: &Expr) {
        let mut pending: Vec<(&Expr, Option<usize>)> = vec![(root, None)];
        while let Some((expr, expected)) = pending.pop() {
            match &expr.kind {
                ExprKind::Name { name, primed } => self.bare_name(name, *primed, expected),
                ExprKind::Qualified { ty, value } => {
                    if let Some(&decl) = self.names.get(&ty.name) {
                        self.use_name(ty, decl, false);
                    }
                    if let Some(owner) = self.enum_named(&ty.name) {
                        let found = self.values.get(&value.name).and_then(|candidates| {
                            candidates.iter().copied().find(|&d| self.decls[d].kind == DeclKind::EnumValue { owner })
                        });
                        if let Some(decl) = found {
                            self.use_name(value, decl, false);
                        }
                    }
                }
                ExprKind::Paren(inner) => pending.push((inner, expected)),
                ExprKind::Unary { operand, .. } => pending.push((operand, None)),
                ExprKind::Binary { op: BinaryOp::Eq | BinaryOp::Ne, lhs, rhs } => {
                    let (left, right) = (self.enum_of(lhs, 0), self.enum_of(rhs, 0));
                    pending.push((rhs, left));
                    pending.push((lhs, right));
                }
                ExprKind::Binary { lhs, rhs, .. } => {
                    pending.push((rhs, None));
                    pending.push((lhs, None));
                }
                ExprKind::Ite { cond, then, els } => {
                    pending.push((els, expected));
                    pending.push((then, expected));
                    pending.push((cond, None));
                }
                ExprKind::Call { args, .. } => pending.extend(args.iter().rev().map(|arg| (arg, None))),
                ExprKind::Free { var } => {
                    if let Some(&decl) = self.names.get(&var.name) {
                        self.use_name(var, decl, true);
                    }
                }
                ExprKind::Number(_) | ExprKind::Bool(_) | ExprKind::Turn | ExprKind::Player(_) => {}
            }
        }
    }

    fn bare_name(&mut self, name: &Ident, primed: bool, expected: Option<usize>) {
        if let Some(&decl) = self.names.get(&name.name) {
            self.use_name(name, decl, primed);
            return;
        }
        let Some(candidates) = self.values.get(&name.name) else {
            return;
        };
        let fitting = expected.and_then(|owner| {
            candidates.iter().copied().find(|&d| self.decls[d].kind == DeclKind::EnumValue { owner })
        });
        if let Some(decl) = fitting.or(candidates.first().copied()) {
            self.use_name(name, decl, primed);
        }
    }

    /// The enum (a declaration index) an expression's value belongs to, when it can be
    /// told from the syntax.
    fn enum_of(&self, expr: &Expr, depth: usize) -> Option<usize> {
        if depth > ENUM_OF_DEPTH {
            return None;
        }
        match &expr.kind {
            ExprKind::Paren(inner) => self.enum_of(inner, depth + 1),
            ExprKind::Ite { then, els, .. } => self.enum_of(then, depth + 1).or_else(|| self.enum_of(els, depth + 1)),
            ExprKind::Qualified { ty, .. } => self.enum_named(&ty.name),
            ExprKind::Name { name, .. } => {
                if let Some(&decl) = self.variable_enums.get(&name.name) {
                    return Some(decl);
                }
                if self.names.contains_key(&name.name) {
                    return None;
                }
                match self.values.get(&name.name).map(Vec::as_slice) {
                    Some([only]) => match self.decls[*only].kind {
                        DeclKind::EnumValue { owner } => Some(owner),
                        _ => None,
                    },
                    _ => None,
                }
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODEL: &str = "game g\nenum Move { right, left }\nenum Lamp { off, right }\ninput x: real\noutput u: Move\noutput l: Lamp\nobserve x always\ndefine far = x >= 9\ninit x == 0 && u == right && l == right\nenvironment { when u == right: x' == x + 1 }\nalways not far || Lamp.right == l\n";

    fn decl_named(analysis: &Analysis, name: &str, kind: DeclKind) -> usize {
        analysis.decls.iter().position(|decl| decl.name == name && decl.kind == kind).unwrap_or(usize::MAX)
    }

    #[test]
    fn shared_enum_values_resolve_by_the_other_side() {
        let analysis = Analysis::new(MODEL);
        let move_enum = decl_named(&analysis, "Move", DeclKind::Enum);
        let lamp_enum = decl_named(&analysis, "Lamp", DeclKind::Enum);
        let move_right = decl_named(&analysis, "right", DeclKind::EnumValue { owner: move_enum });
        let lamp_right = decl_named(&analysis, "right", DeclKind::EnumValue { owner: lamp_enum });
        assert_eq!(analysis.occurrences_of(move_right).count(), 3, "declaration, init, environment");
        assert_eq!(analysis.occurrences_of(lamp_right).count(), 3, "declaration, init, qualified in the spec");
    }

    #[test]
    fn primes_and_observe_lines_are_uses() {
        let analysis = Analysis::new(MODEL);
        let x = decl_named(&analysis, "x", DeclKind::Input);
        let uses: Vec<_> = analysis.occurrences_of(x).collect();
        assert_eq!(uses.len(), 6);
        assert!(uses.iter().any(|occurrence| occurrence.primed));
        let observe = MODEL.find("observe x").unwrap_or(0) + "observe ".len();
        assert_eq!(analysis.occurrence_at(observe).map(|o| o.decl), Some(x));
    }
}
