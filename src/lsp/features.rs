//! The language features, as functions from an [`Analysis`] (and a cursor) to the
//! protocol's types. Nothing here does I/O; `server.rs` routes requests to them.

use std::collections::HashMap;

use lsp_types::{
    CodeAction, CodeActionKind, CompletionItem, CompletionItemKind, CompletionTextEdit, Diagnostic as LspDiagnostic,
    DiagnosticRelatedInformation, DiagnosticSeverity, DocumentSymbol, Hover, HoverContents, Location, MarkupContent,
    MarkupKind, NumberOrString, Range, SemanticToken, SemanticTokenModifier, SemanticTokenType, SemanticTokensLegend,
    SymbolKind, TextEdit, Uri, WorkspaceEdit,
};

use crate::diagnostic::{Diagnostic, Severity};
use crate::syntax::ast::{EnvironmentBody, Expr, ExprKind, GoalKind, ItemKind, Observation};
use crate::syntax::format::{expr as format_expr, format_source};
use crate::syntax::lexer::{lex, Token};
use crate::syntax::{Span, KEYWORDS};

use super::analysis::{Analysis, DeclKind, Occurrence};
use super::complete::{self, CandidateKind};
use super::text::LineIndex;

/// An analysed document with its line index.
pub struct Document {
    pub version: i32,
    pub analysis: Analysis,
    pub lines: LineIndex,
}

impl Document {
    pub fn new(text: &str, version: i32) -> Document {
        Document { version, analysis: Analysis::new(text), lines: LineIndex::new(text) }
    }

    pub fn text(&self) -> &str {
        &self.analysis.text
    }

    pub fn range(&self, span: Span) -> Range {
        self.lines.range(self.text(), span)
    }

    pub fn offset(&self, position: lsp_types::Position) -> usize {
        self.lines.offset(self.text(), position)
    }
}

// ----- diagnostics ---------------------------------------------------------------

/// The protocol's form of a diagnostic: the primary span as the range, the code, the
/// notes and help after the message, the other labels as related information.
pub fn diagnostic(document: &Document, uri: &Uri, diagnostic: &Diagnostic) -> LspDiagnostic {
    let mut message = diagnostic.message.clone();
    if let Some(label) = diagnostic.labels.first().filter(|label| !label.message.is_empty()) {
        message.push_str(&format!(" ({})", label.message));
    }
    for note in &diagnostic.notes {
        message.push_str(&format!("\nnote: {note}"));
    }
    if let Some(help) = &diagnostic.help {
        message.push_str(&format!("\nhelp: {help}"));
    }
    let related: Vec<DiagnosticRelatedInformation> = diagnostic
        .labels
        .iter()
        .skip(1)
        .map(|label| DiagnosticRelatedInformation {
            location: Location::new(uri.clone(), document.range(label.span)),
            message: label.message.clone(),
        })
        .collect();
    LspDiagnostic {
        range: document.range(diagnostic.span()),
        severity: Some(match diagnostic.severity {
            Severity::Error => DiagnosticSeverity::ERROR,
            Severity::Warning => DiagnosticSeverity::WARNING,
        }),
        code: Some(NumberOrString::String(diagnostic.code.to_string())),
        source: Some("psg".to_string()),
        message,
        related_information: (!related.is_empty()).then_some(related),
        ..LspDiagnostic::default()
    }
}

pub fn diagnostics(document: &Document, uri: &Uri) -> Vec<LspDiagnostic> {
    document.analysis.diagnostics.iter().map(|d| diagnostic(document, uri, d)).collect()
}

// ----- quick fixes ---------------------------------------------------------------

/// The edit a diagnostic's help suggests, when it is a plain replacement: "did you
/// mean `x`?" on a misspelt name, "did you mean `x'`?" on an update that primes no
/// input, "write `&&` instead" on a bad character.
pub fn suggested_edit(analysis: &Analysis, diagnostic: &Diagnostic) -> Option<(Span, String)> {
    let help = diagnostic.help.as_deref()?;
    let span = diagnostic.span();
    let quoted = |prefix: &str, suffix: &str| -> Option<String> {
        let rest = help.strip_prefix(prefix)?;
        Some(rest.strip_suffix(suffix)?.to_string())
    };
    if let Some(replacement) = quoted("write `", "` instead") {
        return (diagnostic.code == "E0001").then_some((span, replacement));
    }
    let suggestion = quoted("did you mean `", "`?")?;
    let is_name = |text: &str| {
        text.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
            && text.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    };
    let written = analysis.slice(span);
    if is_name(&suggestion) {
        // The name itself, inside any parentheses around it.
        let trimmed = written.trim_matches(|c: char| c == '(' || c == ')' || c.is_whitespace());
        let start = span.start + written.find(trimmed)?;
        return is_name(trimmed).then_some((Span::new(start, start + trimmed.len()), suggestion));
    }
    let base = suggestion.strip_suffix('\'')?;
    if !is_name(base) {
        return None;
    }
    // Prime the first unprimed use of `base` in the span.
    let bytes = written.as_bytes();
    let mut from = 0;
    while let Some(found) = written[from..].find(base) {
        let at = from + found;
        let end = at + base.len();
        let before_ok = at == 0 || !(bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_');
        let after_ok =
            end == bytes.len() || !(bytes[end].is_ascii_alphanumeric() || bytes[end] == b'_' || bytes[end] == b'\'');
        if before_ok && after_ok {
            let point = span.start + end;
            return Some((Span::new(point, point), "'".to_string()));
        }
        from = end;
    }
    None
}

/// Quick fixes for the diagnostics that overlap `range`.
pub fn code_actions(document: &Document, uri: &Uri, range: Range) -> Vec<CodeAction> {
    let mut actions = Vec::new();
    for diagnostic in &document.analysis.diagnostics {
        let diagnostic_range = document.range(diagnostic.span());
        let overlaps = diagnostic_range.start <= range.end && range.start <= diagnostic_range.end;
        if !overlaps {
            continue;
        }
        let Some((span, replacement)) = suggested_edit(&document.analysis, diagnostic) else {
            continue;
        };
        let title = if span.start == span.end {
            format!("Insert `{replacement}`")
        } else {
            format!("Replace `{}` with `{replacement}`", document.analysis.slice(span))
        };
        let edit = TextEdit::new(document.range(span), replacement);
        actions.push(CodeAction {
            title,
            kind: Some(CodeActionKind::QUICKFIX),
            diagnostics: Some(vec![self::diagnostic(document, uri, diagnostic)]),
            edit: Some(WorkspaceEdit::new(HashMap::from([(uri.clone(), vec![edit])]))),
            is_preferred: Some(true),
            ..CodeAction::default()
        });
    }
    actions
}

// ----- hover -----------------------------------------------------------------------

fn code_block(text: &str) -> String {
    format!("```psg\n{}\n```", text.trim_end())
}

/// What a name is: its declaration (a definition's body, an enum's values), and for an
/// input the sensor lines that make it visible.
pub fn hover(document: &Document, offset: usize) -> Option<Hover> {
    let analysis = &document.analysis;
    let Some(occurrence) = analysis.occurrence_at(offset) else {
        return reach_hover(document, offset).or_else(|| function_hover(document, offset));
    };
    let decl = analysis.decls.get(occurrence.decl)?;
    let item = analysis.items().get(decl.item)?;
    let declaration = analysis.slice(item.span);
    let mut parts = Vec::new();
    if occurrence.primed {
        parts.push(format!("`{0}'`: the next value of `{0}`", decl.name));
    }
    match (&item.kind, decl.kind) {
        (_, DeclKind::EnumValue { owner }) => {
            let owner = &analysis.decls[owner].name;
            parts.push(format!("`{}`: value of enum `{owner}`", decl.name));
            parts.push(code_block(declaration));
        }
        (ItemKind::Define { name, body }, _) => {
            parts.push(code_block(&format!("define {} = {}", name.name, format_expr(body))));
            parts.push("A definition: its formula stands wherever its name is used.".to_string());
        }
        (ItemKind::Input { .. }, _) => {
            parts.push(code_block(declaration));
            parts.push(sensor_lines(analysis, &decl.name));
            if let Some(updates) = system_update_lines(analysis, &decl.name) {
                parts.push(updates);
            }
        }
        (ItemKind::Output { .. }, _) => {
            parts.push(code_block(declaration));
            if let Some(crate::syntax::ast::TypeExpr::Named(ty)) = analysis.type_of(occurrence.decl) {
                if let Some(owner) = analysis.lookup(&ty.name) {
                    let values: Vec<&str> = analysis.values_of(owner).map(|value| value.name.as_str()).collect();
                    parts.push(format!("values: {}", values.join(", ")));
                }
            }
            if let Some(crate::syntax::ast::TypeExpr::Range { lo, hi, .. }) = analysis.type_of(occurrence.decl) {
                parts.push(format!(
                    "values: the integers {} to {}, each a letter; a number in formulas",
                    format_expr(lo),
                    format_expr(hi)
                ));
            }
            parts.push("Written by the system; outputs are always observed.".to_string());
        }
        _ => {
            parts.push(code_block(declaration));
            parts.push(format!("A {}.", decl.kind.describe()));
        }
    }
    Some(Hover {
        contents: HoverContents::Markup(MarkupContent { kind: MarkupKind::Markdown, value: parts.join("\n\n") }),
        range: Some(document.range(occurrence.span)),
    })
}

/// On the keywords of a goal (`eventually`, `always eventually`, `eventually always`):
/// what it asks of the system (docs/semantics.md).
fn reach_hover(document: &Document, offset: usize) -> Option<Hover> {
    let (item, kind) = document.analysis.items().iter().find_map(|item| match item.kind {
        ItemKind::Goal { kind, .. } if (item.span.start..=item.span.start + kind.keyword().len()).contains(&offset) => {
            Some((item, kind))
        }
        _ => None,
    })?;
    let meaning = match kind {
        GoalKind::Reach => {
            "`eventually FORMULA`: a reach goal. Every play must reach a state where the formula holds, \
             while every `always not` holds in every state, also after the goal is reached."
        }
        GoalKind::Buchi => {
            "`always eventually FORMULA`: a recurrence (Büchi) goal. Every play must visit states where the formula \
             holds infinitely often, while every `always not` holds in every state."
        }
        GoalKind::CoBuchi => {
            "`eventually always FORMULA`: a persistence (co-Büchi) goal. Every play must from some point on stay \
             in states where the formula holds, while every `always not` holds in every state."
        }
    };
    Some(Hover {
        contents: HoverContents::Markup(MarkupContent {
            kind: MarkupKind::Markdown,
            value: format!(
                "{meaning} At most one goal per model; solved by the symbolic engine (every input observed always)."
            ),
        }),
        range: Some(document.range(crate::syntax::Span::new(item.span.start, item.span.start + kind.keyword().len()))),
    })
}

/// What a built-in function (`abs`, `min`, `max`) called at `offset` computes.
fn function_hover(document: &Document, offset: usize) -> Option<Hover> {
    let mut pending: Vec<&Expr> = document.analysis.items().iter().flat_map(|item| item.expressions()).collect();
    while let Some(expr) = pending.pop() {
        match &expr.kind {
            ExprKind::Call { function, .. } if function.span.contains(offset) || function.span.end == offset => {
                let (_, meaning) = crate::check::FUNCTIONS.iter().find(|(name, _)| *name == function.name)?;
                return Some(Hover {
                    contents: HoverContents::Markup(MarkupContent {
                        kind: MarkupKind::Markdown,
                        value: format!("{meaning}\n\nA built-in function, lowered to `if ... then ... else ...`."),
                    }),
                    range: Some(document.range(function.span)),
                });
            }
            ExprKind::Call { args, .. } => pending.extend(args),
            ExprKind::Paren(inner) | ExprKind::Unary { operand: inner, .. } => pending.push(inner),
            ExprKind::Binary { lhs, rhs, .. } => pending.extend([lhs.as_ref(), rhs.as_ref()]),
            ExprKind::Ite { cond, then, els } => pending.extend([cond.as_ref(), then.as_ref(), els.as_ref()]),
            _ => {}
        }
    }
    None
}

/// The `observe` line of an input and the predicate sensors that mention it.
fn sensor_lines(analysis: &Analysis, name: &str) -> String {
    let mut lines = Vec::new();
    for item in analysis.items() {
        match &item.kind {
            ItemKind::Observe { vars, .. } if vars.iter().any(|var| var.name == name) => {
                lines.push(analysis.slice(item.span).to_string())
            }
            ItemKind::Sensor { predicate, condition, .. }
                if mentions(predicate, name) || condition.as_ref().is_some_and(|c| mentions(c, name)) =>
            {
                lines.push(analysis.slice(item.span).to_string())
            }
            _ => {}
        }
    }
    let observed = analysis
        .items()
        .iter()
        .any(|item| matches!(&item.kind, ItemKind::Observe { vars, .. } if vars.iter().any(|var| var.name == name)));
    let mut text = String::from("Sensors:\n");
    if !observed {
        text.push_str(&format!("\n`{name}` has no `observe` line, so it is never observed (W0101)\n"));
    }
    if !lines.is_empty() {
        text.push_str(&code_block(&lines.join("\n")));
    }
    text
}

/// The `when` clauses of the system block that assign `name` (`name' == ...`), if any:
/// the system's own move changes that input (docs/semantics.md, "System updates").
fn system_update_lines(analysis: &Analysis, name: &str) -> Option<String> {
    let mut lines = Vec::new();
    for item in analysis.items() {
        let ItemKind::System { updates, .. } = &item.kind else { continue };
        for update in updates {
            if assigns(&update.update, name) {
                lines.push(analysis.slice(update.span).trim().to_string());
            }
        }
    }
    (!lines.is_empty()).then(|| format!("Set by the system's move:\n{}", code_block(&lines.join("\n"))))
}

/// Whether an update `a' == t && ...` assigns `name` (iteratively over the `&&` chain).
fn assigns(expr: &crate::syntax::ast::Expr, name: &str) -> bool {
    use crate::syntax::ast::{BinaryOp, ExprKind};
    let mut pending = vec![expr];
    while let Some(expr) = pending.pop() {
        match &expr.kind {
            ExprKind::Paren(inner) => pending.push(inner),
            ExprKind::Binary { op: BinaryOp::And, lhs, rhs } => {
                pending.push(lhs);
                pending.push(rhs);
            }
            ExprKind::Binary { op: BinaryOp::Eq | BinaryOp::Iff, lhs, .. } => {
                if matches!(&lhs.kind, ExprKind::Name { name: target, primed: true } if target.name == name) {
                    return true;
                }
            }
            _ => {}
        }
    }
    false
}

/// Whether `expr` names `name` (iteratively).
fn mentions(expr: &Expr, name: &str) -> bool {
    let mut pending = vec![expr];
    while let Some(expr) = pending.pop() {
        match &expr.kind {
            ExprKind::Name { name: ident, .. } | ExprKind::Free { var: ident } if ident.name == name => return true,
            ExprKind::Paren(inner) | ExprKind::Unary { operand: inner, .. } => pending.push(inner),
            ExprKind::Binary { lhs, rhs, .. } => pending.extend([lhs.as_ref(), rhs.as_ref()]),
            ExprKind::Ite { cond, then, els } => pending.extend([cond.as_ref(), then.as_ref(), els.as_ref()]),
            ExprKind::Call { args, .. } => pending.extend(args),
            _ => {}
        }
    }
    false
}

// ----- navigation and rename ---------------------------------------------------------

pub fn definition(document: &Document, uri: &Uri, offset: usize) -> Option<Location> {
    let occurrence = document.analysis.occurrence_at(offset)?;
    let decl = document.analysis.decls.get(occurrence.decl)?;
    Some(Location::new(uri.clone(), document.range(decl.span)))
}

pub fn references(document: &Document, uri: &Uri, offset: usize, include_declaration: bool) -> Vec<Location> {
    let Some(occurrence) = document.analysis.occurrence_at(offset) else {
        return Vec::new();
    };
    document
        .analysis
        .occurrences_of(occurrence.decl)
        .filter(|o| include_declaration || !o.declaration)
        .map(|o| Location::new(uri.clone(), document.range(o.span)))
        .collect()
}

/// The name under the cursor, if it can be renamed.
pub fn prepare_rename(document: &Document, offset: usize) -> Option<Occurrence> {
    document.analysis.occurrence_at(offset)
}

/// The edits that rename the name under the cursor, or why it cannot be.
pub fn rename(document: &Document, uri: &Uri, offset: usize, new_name: &str) -> Result<WorkspaceEdit, String> {
    let analysis = &document.analysis;
    let occurrence = analysis.occurrence_at(offset).ok_or("there is no name here to rename")?;
    let decl = &analysis.decls[occurrence.decl];
    let valid = new_name.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
        && new_name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !valid {
        return Err(format!(
            "`{new_name}` is not a name: names are letters, digits and `_`, not starting with a digit"
        ));
    }
    if KEYWORDS.contains(&new_name) {
        return Err(format!("`{new_name}` is a reserved word"));
    }
    let clash = analysis.decls.iter().find(|other| {
        other.name == new_name
            && !(matches!(decl.kind, DeclKind::EnumValue { .. })
                && matches!(other.kind, DeclKind::EnumValue { owner } if decl.kind != (DeclKind::EnumValue { owner })))
    });
    if let Some(other) = clash {
        return Err(format!("`{new_name}` is already declared (a {})", other.kind.describe()));
    }
    if let DeclKind::Reading { value } = decl.kind {
        let value = &analysis.decls[value].name;
        return Err(format!(
            "`{}` is the reading of `{value}`'s noisy sensor, named after it: rename `{value}`",
            decl.name
        ));
    }
    let mut edits: Vec<TextEdit> = analysis
        .occurrences_of(occurrence.decl)
        .map(|o| TextEdit::new(document.range(o.span), new_name.to_string()))
        .collect();
    // A noisy sensor's reading is named after its value: its uses follow the rename.
    let reading = format!("{new_name}_reading");
    for (index, other) in analysis.decls.iter().enumerate() {
        if other.kind == (DeclKind::Reading { value: occurrence.decl }) {
            if let Some(taken) = analysis.decls.iter().find(|d| d.name == reading) {
                return Err(format!(
                    "the reading of `{new_name}` would be `{reading}`, already declared (a {})",
                    taken.kind.describe()
                ));
            }
            edits
                .extend(analysis.occurrences_of(index).map(|o| TextEdit::new(document.range(o.span), reading.clone())));
        }
    }
    Ok(WorkspaceEdit::new(HashMap::from([(uri.clone(), edits)])))
}

// ----- outline -------------------------------------------------------------------------

fn one_line(text: &str) -> String {
    let line: String = text.split_whitespace().collect::<Vec<_>>().join(" ");
    if line.chars().count() > 60 {
        format!("{}…", line.chars().take(59).collect::<String>())
    } else {
        line
    }
}

#[allow(deprecated)] // `DocumentSymbol::deprecated` must be given, as `None`.
fn symbol(
    document: &Document,
    name: String,
    detail: Option<String>,
    kind: SymbolKind,
    span: Span,
    selection: Span,
    children: Vec<DocumentSymbol>,
) -> DocumentSymbol {
    DocumentSymbol {
        name,
        detail,
        kind,
        tags: None,
        deprecated: None,
        range: document.range(span),
        selection_range: document.range(selection),
        children: (!children.is_empty()).then_some(children),
    }
}

/// The outline: one symbol per declaration, enum values and environment branches
/// below their declaration.
pub fn document_symbols(document: &Document) -> Vec<DocumentSymbol> {
    let analysis = &document.analysis;
    let mut symbols = Vec::new();
    for item in analysis.items() {
        let text = |span: Span| one_line(analysis.slice(span));
        let symbol = match &item.kind {
            ItemKind::Game { name } => symbol(
                document,
                name.name.clone(),
                Some("game".into()),
                SymbolKind::NAMESPACE,
                item.span,
                name.span,
                vec![],
            ),
            ItemKind::Enum { name, values } => {
                let children = values
                    .iter()
                    .map(|v| symbol(document, v.name.clone(), None, SymbolKind::ENUM_MEMBER, v.span, v.span, vec![]))
                    .collect();
                symbol(document, name.name.clone(), None, SymbolKind::ENUM, item.span, name.span, children)
            }
            ItemKind::Const { name, value } => {
                let detail = Some(text(value.span));
                symbol(document, name.name.clone(), detail, SymbolKind::CONSTANT, item.span, name.span, vec![])
            }
            ItemKind::Input { name, ty } | ItemKind::Output { name, ty } => {
                let detail = Some(format!("{} {}", item.kind.keyword(), text(ty.span())));
                symbol(document, name.name.clone(), detail, SymbolKind::VARIABLE, item.span, name.span, vec![])
            }
            ItemKind::Observe { vars, observation } => {
                let detail = Some(match observation {
                    Observation::Always(_) => "always".to_string(),
                    Observation::Never(_) => "never".to_string(),
                    Observation::When(expr) => format!("when {}", text(expr.span)),
                    Observation::Within(expr) => format!("within {} (a reading for each)", text(expr.span)),
                });
                let names = vars.iter().map(|var| var.name.as_str()).collect::<Vec<_>>().join(", ");
                let selection = match (vars.first(), vars.last()) {
                    (Some(first), Some(last)) => crate::syntax::Span::new(first.span.start, last.span.end),
                    _ => item.span,
                };
                symbol(document, format!("observe {names}"), detail, SymbolKind::EVENT, item.span, selection, vec![])
            }
            ItemKind::Sensor { name, predicate, .. } => {
                let detail = Some(text(predicate.span));
                symbol(document, name.name.clone(), detail, SymbolKind::EVENT, item.span, name.span, vec![])
            }
            ItemKind::Define { name, body } => {
                let detail = Some(text(body.span));
                symbol(document, name.name.clone(), detail, SymbolKind::FUNCTION, item.span, name.span, vec![])
            }
            ItemKind::Init { formula } => symbol(
                document,
                "init".into(),
                Some(text(formula.span)),
                SymbolKind::OBJECT,
                item.span,
                item.span,
                vec![],
            ),
            ItemKind::Hint { formula } => symbol(
                document,
                "hint".into(),
                Some(text(formula.span)),
                SymbolKind::PROPERTY,
                item.span,
                item.span,
                vec![],
            ),
            ItemKind::Goal { kind, formula } => symbol(
                document,
                kind.keyword().into(),
                Some(text(formula.span)),
                SymbolKind::BOOLEAN,
                item.span,
                item.span,
                vec![],
            ),
            ItemKind::UnsupportedTemporal { operators, formula, .. } => symbol(
                document,
                (*operators).into(),
                Some(text(formula.span)),
                SymbolKind::BOOLEAN,
                item.span,
                item.span,
                vec![],
            ),
            ItemKind::Spec { formula } => symbol(
                document,
                "always not".into(),
                Some(text(formula.span)),
                SymbolKind::BOOLEAN,
                item.span,
                item.span,
                vec![],
            ),
            ItemKind::System { clauses, updates } => {
                let mut children: Vec<_> = clauses
                    .iter()
                    .map(|c| {
                        let name = format!("allow {}", text(c.choice.span));
                        symbol(
                            document,
                            name,
                            Some(format!("when {}", text(c.guard.span))),
                            SymbolKind::KEY,
                            c.span,
                            c.span,
                            vec![],
                        )
                    })
                    .collect();
                children.extend(updates.iter().map(|b| {
                    let name = format!("when {}", text(b.guard.span));
                    symbol(document, name, Some(text(b.update.span)), SymbolKind::KEY, b.span, b.span, vec![])
                }));
                children.sort_by_key(|child| (child.range.start.line, child.range.start.character));
                symbol(document, "system".into(), None, SymbolKind::MODULE, item.span, item.span, children)
            }
            ItemKind::Environment { body } => {
                let children = match body {
                    EnvironmentBody::Branches(branches) => branches
                        .iter()
                        .map(|b| {
                            let name = format!("when {}", text(b.guard.span));
                            symbol(document, name, Some(text(b.update.span)), SymbolKind::KEY, b.span, b.span, vec![])
                        })
                        .collect(),
                    EnvironmentBody::Formula(_) => Vec::new(),
                };
                symbol(document, "environment".into(), None, SymbolKind::MODULE, item.span, item.span, children)
            }
        };
        symbols.push(symbol);
    }
    symbols
}

// ----- formatting ----------------------------------------------------------------------

/// `psg fmt` as one edit of the whole text; `None` when the text has syntax errors
/// (the formatter never rewrites a file it cannot parse).
pub fn format(document: &Document) -> Option<Vec<TextEdit>> {
    let formatted = format_source(document.text()).ok()?;
    if formatted == document.text() {
        return Some(Vec::new());
    }
    let whole = Span::new(0, document.text().len());
    Some(vec![TextEdit::new(document.range(whole), formatted)])
}

// ----- semantic tokens -----------------------------------------------------------------

/// The token types, in the order of the legend.
const TOKEN_TYPES: &[SemanticTokenType] = &[
    SemanticTokenType::KEYWORD,
    SemanticTokenType::TYPE,
    SemanticTokenType::ENUM,
    SemanticTokenType::ENUM_MEMBER,
    SemanticTokenType::VARIABLE,
    SemanticTokenType::PROPERTY,
    SemanticTokenType::FUNCTION,
    SemanticTokenType::EVENT,
    SemanticTokenType::NAMESPACE,
    SemanticTokenType::NUMBER,
    SemanticTokenType::OPERATOR,
];

const TOKEN_MODIFIERS: &[SemanticTokenModifier] =
    &[SemanticTokenModifier::DECLARATION, SemanticTokenModifier::READONLY];

pub fn legend() -> SemanticTokensLegend {
    SemanticTokensLegend { token_types: TOKEN_TYPES.to_vec(), token_modifiers: TOKEN_MODIFIERS.to_vec() }
}

fn type_index(token_type: &SemanticTokenType) -> u32 {
    TOKEN_TYPES.iter().position(|t| t == token_type).unwrap_or(0) as u32
}

/// Keywords, types, numbers, primes, and every name classified by what it is declared
/// as: inputs are variables, outputs properties, constants read-only variables,
/// definitions functions, predicate sensors events, enum values enum members.
pub fn semantic_tokens(document: &Document) -> Vec<SemanticToken> {
    let analysis = &document.analysis;
    let lexed = lex(document.text());
    let mut classified = Vec::new();
    let mut occurrences = analysis.occurrences.iter().peekable();
    for (token, span) in &lexed.tokens {
        let class = match token {
            Token::Real | Token::Int | Token::Bool => Some((SemanticTokenType::TYPE, 0)),
            Token::Number(_) => Some((SemanticTokenType::NUMBER, 0)),
            Token::Prime => Some((SemanticTokenType::OPERATOR, 0)),
            Token::Ident(_) => {
                while occurrences.peek().is_some_and(|o| o.span.start < span.start) {
                    occurrences.next();
                }
                occurrences.peek().filter(|o| o.span == *span).map(|o| {
                    let kind = analysis.decls[o.decl].kind;
                    let token_type = match kind {
                        DeclKind::Game => SemanticTokenType::NAMESPACE,
                        DeclKind::Enum => SemanticTokenType::ENUM,
                        DeclKind::EnumValue { .. } => SemanticTokenType::ENUM_MEMBER,
                        DeclKind::Const | DeclKind::Input => SemanticTokenType::VARIABLE,
                        DeclKind::Output => SemanticTokenType::PROPERTY,
                        DeclKind::Define => SemanticTokenType::FUNCTION,
                        DeclKind::Sensor => SemanticTokenType::EVENT,
                        DeclKind::Reading { .. } => SemanticTokenType::VARIABLE,
                    };
                    let modifiers = u32::from(o.declaration) | (u32::from(kind == DeclKind::Const) << 1);
                    (token_type, modifiers)
                })
            }
            other if KEYWORDS.contains(&other.text()) => Some((SemanticTokenType::KEYWORD, 0)),
            _ => None,
        };
        if let Some((token_type, modifiers)) = class {
            classified.push((*span, type_index(&token_type), modifiers));
        }
    }
    let mut tokens = Vec::with_capacity(classified.len());
    let (mut line, mut column) = (0, 0);
    for (span, token_type, modifiers) in classified {
        let start = document.lines.position(document.text(), span.start);
        let end = document.lines.position(document.text(), span.end);
        let delta_line = start.line - line;
        let delta_start = if delta_line == 0 { start.character - column } else { start.character };
        tokens.push(SemanticToken {
            delta_line,
            delta_start,
            length: end.character.saturating_sub(start.character),
            token_type,
            token_modifiers_bitset: modifiers,
        });
        (line, column) = (start.line, start.character);
    }
    tokens
}

// ----- completion ----------------------------------------------------------------------

pub fn completion(document: &Document, offset: usize) -> Vec<CompletionItem> {
    let completions = complete::document(&document.analysis, offset);
    let range = document.range(Span::new(completions.start, offset.max(completions.start)));
    completions
        .candidates
        .iter()
        .enumerate()
        .map(|(index, candidate)| CompletionItem {
            label: candidate.label.clone(),
            kind: Some(match candidate.kind {
                CandidateKind::Keyword | CandidateKind::Command => CompletionItemKind::KEYWORD,
                CandidateKind::Input | CandidateKind::Output => CompletionItemKind::VARIABLE,
                CandidateKind::Enum => CompletionItemKind::ENUM,
                CandidateKind::EnumValue => CompletionItemKind::ENUM_MEMBER,
                CandidateKind::Const => CompletionItemKind::CONSTANT,
                CandidateKind::Define => CompletionItemKind::FUNCTION,
                CandidateKind::Sensor => CompletionItemKind::EVENT,
                CandidateKind::Type => CompletionItemKind::TYPE_PARAMETER,
                CandidateKind::Function => CompletionItemKind::FUNCTION,
            }),
            detail: Some(candidate.detail.clone()),
            sort_text: Some(format!("{}{index:05}", candidate.rank)),
            filter_text: Some(candidate.label.clone()),
            text_edit: Some(CompletionTextEdit::Edit(TextEdit::new(range, candidate.label.clone()))),
            ..CompletionItem::default()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const COUNTER: &str = "game counter\nenum Cmd { inc, hold }\ninput n: int[0..3]\noutput u: Cmd\nobserve n always\ninit n == 0\nsystem {\n  when u == inc: n' == n + 1\n}\nenvironment { when true: n' == n }\nalways not n == 3\n";

    fn hover_text(text: &str, marker: &str) -> String {
        let document = Document::new(text, 1);
        let offset = text.find(marker).expect("the marker is in the text");
        let hover = hover(&document, offset).expect("a hover");
        match hover.contents {
            HoverContents::Markup(markup) => markup.value,
            other => panic!("not markup: {other:?}"),
        }
    }

    #[test]
    fn hover_on_eventually_says_what_a_reach_goal_asks() {
        let text = COUNTER.replace("always not n == 3\n", "always not n == 3\neventually n == 2\n");
        let hover = hover_text(&text, "eventually n");
        assert!(hover.contains("a reach goal") && hover.contains("also after the goal is reached"), "{hover}");
    }

    #[test]
    fn hover_on_always_eventually_and_eventually_always_says_what_each_asks() {
        let text = COUNTER.replace("always not n == 3\n", "always not n == 3\nalways eventually n == 2\n");
        let hover = hover_text(&text, "always eventually n");
        assert!(hover.contains("recurrence (Büchi)") && hover.contains("infinitely often"), "{hover}");
        // On `eventually`, the second keyword, too.
        assert_eq!(hover_text(&text, "eventually n"), hover);
        let text = COUNTER.replace("always not n == 3\n", "always not n == 3\neventually always n == 2\n");
        let hover = hover_text(&text, "eventually always n");
        assert!(hover.contains("persistence (co-Büchi)") && hover.contains("stay"), "{hover}");
    }

    #[test]
    fn hover_on_an_integer_output_says_its_values() {
        let text = "game g\ninput x: int[0..9]\noutput speed: int[0..3]\nobserve x always\ninit x == 0\nenvironment x' == x + speed\nalways not x > 8\n";
        let hover = hover_text(text, "speed\nalways");
        assert!(hover.contains("values: the integers 0 to 3"), "{hover}");
    }

    #[test]
    fn hover_on_an_input_shows_the_system_updates_that_set_it() {
        let text = hover_text(COUNTER, "n == 0");
        assert!(text.contains("Set by the system's move"), "{text}");
        assert!(text.contains("when u == inc: n' == n + 1"), "{text}");
        let plain = COUNTER.replace("  when u == inc: n' == n + 1\n", "");
        assert!(!hover_text(&plain, "n == 0").contains("Set by the system's move"));
    }

    #[test]
    fn the_outline_lists_system_updates_beside_allow_clauses() {
        let text = COUNTER.replace("system {\n", "system {\n  allow u == inc when n <= 1\n");
        let document = Document::new(&text, 1);
        let symbols = document_symbols(&document);
        let system = symbols.iter().find(|symbol| symbol.name == "system").expect("the system block");
        let children: Vec<&str> =
            system.children.as_ref().expect("children").iter().map(|child| child.name.as_str()).collect();
        assert_eq!(children, ["allow u == inc", "when u == inc"]);
    }
}
