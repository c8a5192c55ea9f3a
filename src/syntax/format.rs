//! The canonical printer behind `psg fmt`: one declaration per line (long `&&`/`||`
//! chains broken before the operator), one space around binary operators, environment
//! updates aligned, at most one blank line in a row, and every comment kept.
//!
//! Comments between declarations (or between branches of a block) stay where they
//! are; a comment at the end of a line stays at the end of that line; a comment in the
//! middle of a formula moves to the line before its declaration, since a formula is
//! printed on one line. Printing parses back to the same syntax tree, so the IR does
//! not change, and formatting formatted text changes nothing.

use super::ast::{
    AllowClause, Branch, EnvironmentBody, Expr, ExprKind, Item, ItemKind, Observation, PlayerName, TypeExpr, UnaryOp,
};
use super::lexer::Comment;
use super::{parse, Span};
use crate::diagnostic::Diagnostic;

/// Lines longer than this are broken at their top-level `&&` or `||`.
const WIDTH: usize = 100;
/// Guards up to this width are padded so that environment updates line up.
const ALIGN_LIMIT: usize = 40;

/// Formats a source text, or returns its syntax errors (a file that does not parse is
/// never reformatted, since that could lose text).
pub fn format_source(source: &str) -> Result<String, Vec<Diagnostic>> {
    let parsed = parse(source);
    if !parsed.diagnostics.is_empty() {
        return Err(parsed.diagnostics);
    }
    let mut printer =
        Printer { source, comments: parsed.comments, next_comment: 0, out: String::new(), last_end: None };
    for item in &parsed.model.items {
        printer.item(item);
    }
    printer.remaining_comments("", usize::MAX);
    let mut out = printer.out;
    while out.ends_with("\n\n") {
        out.pop();
    }
    if !out.ends_with('\n') {
        out.push('\n');
    }
    Ok(out)
}

struct Printer<'a> {
    source: &'a str,
    comments: Vec<Comment>,
    next_comment: usize,
    out: String,
    /// Where the previously printed element ended in the source.
    last_end: Option<usize>,
}

impl Printer<'_> {
    /// Emits a blank line when the source had one between the previous element and
    /// the one starting at `start`.
    fn gap(&mut self, start: usize) {
        if let Some(end) = self.last_end {
            let between = self.source.get(end..start).unwrap_or("");
            if between.matches('\n').count() >= 2 && !self.out.ends_with("\n\n") && !self.out.ends_with("{\n") {
                self.out.push('\n');
            }
        }
    }

    /// Prints the comments that start before `before`, each on its own line.
    fn remaining_comments(&mut self, indent: &str, before: usize) {
        while let Some(comment) = self.comments.get(self.next_comment) {
            if comment.span.start >= before {
                break;
            }
            let comment = comment.clone();
            self.gap(comment.span.start);
            self.out.push_str(indent);
            self.out.push_str(&comment.text);
            self.out.push('\n');
            self.last_end = Some(comment.span.end);
            self.next_comment += 1;
        }
    }

    /// A comment that starts on the same line right after `end`, if any: it stays at
    /// the end of that line.
    fn trailing_comment(&mut self, end: usize) -> Option<String> {
        let comment = self.comments.get(self.next_comment)?;
        let between = self.source.get(end..comment.span.start)?;
        if between.contains('\n') || !between.trim().is_empty() || comment.text.contains('\n') {
            return None;
        }
        let text = comment.text.clone();
        self.last_end = Some(comment.span.end);
        self.next_comment += 1;
        Some(text)
    }

    /// Comments strictly inside `span` that no inner element claims: printed before
    /// the element.
    fn inner_comments(&mut self, indent: &str, span: Span) {
        let mut moved = Vec::new();
        while let Some(comment) = self.comments.get(self.next_comment) {
            if comment.span.start >= span.end {
                break;
            }
            moved.push(comment.text.clone());
            self.next_comment += 1;
        }
        for text in moved {
            self.out.push_str(indent);
            self.out.push_str(&text);
            self.out.push('\n');
        }
    }

    fn finish_line(&mut self, end: usize) {
        self.last_end = Some(end);
        if let Some(comment) = self.trailing_comment(end) {
            self.out.push_str("  ");
            self.out.push_str(&comment);
        }
        self.out.push('\n');
    }

    fn item(&mut self, item: &Item) {
        self.remaining_comments("", item.span.start);
        self.gap(item.span.start);
        match &item.kind {
            ItemKind::System { clauses, updates } => self.system(item, clauses, updates),
            ItemKind::Environment { body: EnvironmentBody::Branches(branches) } => self.environment(item, branches),
            _ => {
                self.inner_comments("", item.span);
                let line = single_line_item(&item.kind);
                let text = if line.chars().count() > WIDTH { wrapped_item(&item.kind).unwrap_or(line) } else { line };
                self.out.push_str(&text);
                self.finish_line(item.span.end);
            }
        }
    }

    fn block_header(&mut self, item: &Item, keyword: &str) {
        self.out.push_str(keyword);
        self.out.push_str(" {");
        let open = self.source.get(item.span.start..item.span.end).and_then(|text| text.find('{'));
        let open_end = item.span.start + open.map_or(0, |offset| offset + 1);
        self.finish_line(open_end);
    }

    fn block_footer(&mut self, item: &Item) {
        let close = item.span.end.saturating_sub(1);
        self.remaining_comments("  ", close);
        self.out.push('}');
        self.finish_line(item.span.end);
    }

    /// The `allow` clauses and the updates in source order, so that comments stay
    /// where they were; updates are aligned like environment branches.
    fn system(&mut self, item: &Item, clauses: &[AllowClause], updates: &[Branch]) {
        self.block_header(item, "system");
        let guards: Vec<String> = updates.iter().map(|update| expr(&update.guard)).collect();
        let widest = guards.iter().map(|guard| guard.chars().count()).max().unwrap_or(0);
        let align = widest <= ALIGN_LIMIT;
        let mut parts: Vec<SystemLine> =
            clauses.iter().map(|clause| SystemLine { span: clause.span, allow: Some(clause), update: None }).collect();
        parts.extend(updates.iter().zip(&guards).map(|(update, guard)| SystemLine {
            span: update.span,
            allow: None,
            update: Some((update, guard)),
        }));
        parts.sort_by_key(|line| line.span.start);
        for SystemLine { span, allow: clause, update } in parts {
            self.remaining_comments("  ", span.start);
            self.gap(span.start);
            self.inner_comments("  ", span);
            if let Some(clause) = clause {
                self.out.push_str(&format!("  allow {} when {}", expr(&clause.choice), expr(&clause.guard)));
            }
            if let Some((update, guard)) = update {
                let padding = if align { widest - guard.chars().count() } else { 0 };
                self.branch_line(update, guard, padding);
            }
            self.finish_line(span.end);
        }
        self.block_footer(item);
    }

    /// `  when GUARD: UPDATE`, the update wrapped when the line is too long.
    fn branch_line(&mut self, branch: &Branch, guard: &str, padding: usize) {
        let head = format!("  when {guard}:{} ", " ".repeat(padding));
        let update = expr(&branch.update);
        let line = format!("{head}{update}");
        if line.chars().count() > WIDTH {
            let continuation = " ".repeat(head.chars().count());
            self.out.push_str(&head);
            self.out.push_str(&wrap(&branch.update, &continuation).unwrap_or(update));
        } else {
            self.out.push_str(&line);
        }
    }

    fn environment(&mut self, item: &Item, branches: &[Branch]) {
        self.block_header(item, "environment");
        let guards: Vec<String> = branches.iter().map(|branch| expr(&branch.guard)).collect();
        let widest = guards.iter().map(|guard| guard.chars().count()).max().unwrap_or(0);
        let align = widest <= ALIGN_LIMIT;
        for (branch, guard) in branches.iter().zip(&guards) {
            self.remaining_comments("  ", branch.span.start);
            self.gap(branch.span.start);
            self.inner_comments("  ", branch.span);
            let padding = if align { widest - guard.chars().count() } else { 0 };
            self.branch_line(branch, guard, padding);
            self.finish_line(branch.span.end);
        }
        self.block_footer(item);
    }
}

/// One line of the `system` block: an `allow` clause or an update with its guard's text.
struct SystemLine<'a> {
    span: Span,
    allow: Option<&'a AllowClause>,
    update: Option<(&'a Branch, &'a String)>,
}

fn single_line_item(kind: &ItemKind) -> String {
    let (head, body) = item_parts(kind);
    match body {
        Some(body) => format!("{head}{}", expr(body)),
        None => head,
    }
}

/// The item with its formula broken before each top-level `&&`/`||`.
fn wrapped_item(kind: &ItemKind) -> Option<String> {
    let (head, body) = item_parts(kind);
    let body = body?;
    let tail = match kind {
        ItemKind::Sensor { condition: Some(condition), .. } => format!(" when {}", expr(condition)),
        _ => String::new(),
    };
    Some(format!("{head}{}{tail}", wrap(body, "    ")?))
}

/// The text before an item's main formula, and the formula (if the item has one that
/// can be broken across lines).
fn item_parts(kind: &ItemKind) -> (String, Option<&Expr>) {
    match kind {
        ItemKind::Game { name } => (format!("game {}", name.name), None),
        ItemKind::Enum { name, values } => {
            let values: Vec<&str> = values.iter().map(|value| value.name.as_str()).collect();
            (format!("enum {} {{ {} }}", name.name, values.join(", ")), None)
        }
        ItemKind::Const { name, value } => (format!("const {} = ", name.name), Some(value)),
        ItemKind::Input { name, ty } => (format!("input {}: {}", name.name, type_expr(ty)), None),
        ItemKind::Output { name, ty } => (format!("output {}: {}", name.name, type_expr(ty)), None),
        ItemKind::Observe { vars, observation } => {
            let vars = vars.iter().map(|var| var.name.as_str()).collect::<Vec<_>>().join(", ");
            match observation {
                Observation::Always(_) => (format!("observe {vars} always"), None),
                Observation::Never(_) => (format!("observe {vars} never"), None),
                Observation::When(formula) => (format!("observe {vars} when "), Some(formula)),
                Observation::Within(delta) => (format!("observe {vars} within {}", expr(delta)), None),
            }
        }
        ItemKind::Sensor { name, predicate, condition } => match condition {
            Some(condition) => (format!("sensor {}: {} when {}", name.name, expr(predicate), expr(condition)), None),
            None => (format!("sensor {}: ", name.name), Some(predicate)),
        },
        ItemKind::Define { name, body } => (format!("define {} = ", name.name), Some(body)),
        ItemKind::Init { formula } => ("init ".to_string(), Some(formula)),
        ItemKind::Hint { formula } => ("hint ".to_string(), Some(formula)),
        ItemKind::Environment { body: EnvironmentBody::Formula(formula) } => {
            ("environment ".to_string(), Some(formula))
        }
        ItemKind::Spec { formula } => ("always not ".to_string(), Some(formula)),
        ItemKind::Goal { kind, formula } => (format!("{} ", kind.keyword()), Some(formula)),
        ItemKind::UnsupportedTemporal { operators, formula, .. } => (format!("{operators} "), Some(formula)),
        ItemKind::System { .. } | ItemKind::Environment { .. } => (String::new(), None),
    }
}

/// Breaks a top-level chain of one operator (`a && b && c`, or the same inside one
/// pair of parentheses) before each operator, continuing lines with `indent`.
fn wrap(formula: &Expr, indent: &str) -> Option<String> {
    let (inner, parens) = match &formula.kind {
        ExprKind::Paren(inner) => (inner.as_ref(), true),
        _ => (formula, false),
    };
    let ExprKind::Binary { op, .. } = &inner.kind else {
        return None;
    };
    if !matches!(op, super::ast::BinaryOp::And | super::ast::BinaryOp::Or) {
        return None;
    }
    let mut operands = Vec::new();
    collect_chain(inner, *op, &mut operands);
    let separator = format!("\n{indent}{} ", op.symbol());
    let body = operands.iter().map(|operand| expr(operand)).collect::<Vec<_>>().join(&separator);
    Some(if parens { format!("({body})") } else { body })
}

/// The operands of a left-deep chain of `op`, in a loop: a chain is as deep as it is
/// long.
fn collect_chain<'e>(formula: &'e Expr, op: super::ast::BinaryOp, out: &mut Vec<&'e Expr>) {
    let mut rights = Vec::new();
    let mut current = formula;
    while let ExprKind::Binary { op: this, lhs, rhs } = &current.kind {
        if *this != op {
            break;
        }
        rights.push(rhs.as_ref());
        current = lhs;
    }
    out.push(current);
    out.extend(rights.into_iter().rev());
}

fn type_expr(ty: &TypeExpr) -> String {
    match ty {
        TypeExpr::Real(_) => "real".to_string(),
        TypeExpr::Int(_) => "int".to_string(),
        TypeExpr::Bool(_) => "bool".to_string(),
        TypeExpr::Range { lo, hi, .. } => format!("int[{}..{}]", expr(lo), expr(hi)),
        TypeExpr::RealRange { lo, hi, .. } => format!("real[{}..{}]", expr(lo), expr(hi)),
        TypeExpr::Named(name) => name.name.clone(),
    }
}

/// An expression on one line, with exactly the parentheses the user wrote.
pub fn expr(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Number(text) => text.clone(),
        ExprKind::Bool(value) => value.to_string(),
        ExprKind::Name { name, primed } => {
            format!("{}{}", name.name, if *primed { "'" } else { "" })
        }
        ExprKind::Qualified { ty, value } => format!("{}.{}", ty.name, value.name),
        ExprKind::Turn => "turn".to_string(),
        ExprKind::Player(PlayerName::System) => "system".to_string(),
        ExprKind::Player(PlayerName::Environment) => "environment".to_string(),
        ExprKind::Unary { op: UnaryOp::Not, operand } => format!("!{}", expr(operand)),
        ExprKind::Unary { op: UnaryOp::Neg, operand } => format!("-{}", expr(operand)),
        ExprKind::Binary { .. } => {
            // The left spine of binary operators in a loop, however long (a chain
            // of 10⁵ operands is 10⁵ deep); the printer adds no parentheses, so
            // this prints the same as recursing.
            let mut rights = Vec::new();
            let mut current = e;
            while let ExprKind::Binary { op, lhs, rhs } = &current.kind {
                rights.push((*op, rhs.as_ref()));
                current = lhs;
            }
            let mut out = expr(current);
            for (op, rhs) in rights.into_iter().rev() {
                out.push(' ');
                out.push_str(op.symbol());
                out.push(' ');
                out.push_str(&expr(rhs));
            }
            out
        }
        ExprKind::Ite { cond, then, els } => {
            format!("if {} then {} else {}", expr(cond), expr(then), expr(els))
        }
        ExprKind::Paren(inner) => format!("({})", expr(inner)),
        ExprKind::Free { var } => format!("free {}", var.name),
        ExprKind::Call { function, args } => {
            format!("{}({})", function.name, args.iter().map(expr).collect::<Vec<_>>().join(", "))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fmt(source: &str) -> String {
        format_source(source).unwrap_or_else(|errors| panic!("{errors:?}"))
    }

    #[test]
    fn canonical_spacing_and_alignment() {
        let source = "game g\ninput x:real\nenvironment{when u==right:x'==x+2\nwhen u==left: x'==x-2}\n";
        assert_eq!(
            fmt(source),
            "game g\ninput x: real\nenvironment {\n  when u == right: x' == x + 2\n  when u == left:  x' == x - 2\n}\n"
        );
    }

    #[test]
    fn comments_are_kept() {
        let source = "// header\n\ngame g // the name\n\n\n/* block */\ninput x: real\nenvironment {\n  // first\n  when true: x' == x // stay\n  // closing\n}\n";
        let formatted = fmt(source);
        assert_eq!(
            formatted,
            "// header\n\ngame g  // the name\n\n/* block */\ninput x: real\nenvironment {\n  // first\n  when true: x' == x  // stay\n  // closing\n}\n"
        );
        assert_eq!(fmt(&formatted), formatted);
    }

    #[test]
    fn system_updates_stay_where_they_are_among_allow_clauses() {
        let source =
            "system {\n// first\nwhen u==inc:n'==n+1 // step\nallow u==dec when n>=1\n  when u == reset: n' == 0\n}\n";
        let formatted = fmt(source);
        assert_eq!(
            formatted,
            "system {\n  // first\n  when u == inc:   n' == n + 1  // step\n  allow u == dec when n >= 1\n  when u == reset: n' == 0\n}\n"
        );
        assert_eq!(fmt(&formatted), formatted);
    }

    #[test]
    fn comments_inside_formulas_move_before_the_declaration() {
        let formatted = fmt("init x == 1 && // why\n  y == 2\n");
        assert_eq!(formatted, "// why\ninit x == 1 && y == 2\n");
        assert_eq!(fmt(&formatted), formatted);
    }

    #[test]
    fn long_chains_are_broken() {
        let long = (0..12).map(|i| format!("x{i} >= {i}")).collect::<Vec<_>>().join(" || ");
        let formatted = fmt(&format!("always not ({long})\n"));
        assert!(formatted.lines().count() > 1, "{formatted}");
        assert!(formatted.lines().all(|line| line.len() <= WIDTH), "{formatted}");
        assert_eq!(fmt(&formatted), formatted);
    }

    #[test]
    fn refuses_files_with_syntax_errors() {
        assert!(format_source("input x real").is_err());
    }
}
