//! Formulas typed at the prompt: parsed on their own (so syntax errors point into what
//! was typed), then checked and lowered against the loaded model by appending them to
//! its source as a specification and reading the lowered spec back. Diagnostics in the
//! appended part are moved back onto the typed text.

use crate::check::check_source;
use crate::diagnostic::{render, Colour, Diagnostic, Severity};
use crate::ir::Formula;
use crate::syntax::{parse_expr, Span};

/// The name diagnostics give to what was typed.
pub const INPUT_NAME: &str = "<input>";

/// Moves every label of a diagnostic by `-offset`, clamped into `0..=len`.
pub(crate) fn shift(diagnostic: &Diagnostic, offset: usize, len: usize) -> Diagnostic {
    let mut out = diagnostic.clone();
    for label in &mut out.labels {
        let start = label.span.start.saturating_sub(offset).min(len);
        let end = label.span.end.saturating_sub(offset).clamp(start, len);
        label.span = Span::new(start, end);
    }
    out
}

/// Renders the errors of a source that has `typed` inserted at `offset`: those inside
/// the inserted text against `typed`, the others against the whole source.
pub(crate) fn render_inserted(diagnostics: &[Diagnostic], source: &str, offset: usize, typed: &str) -> String {
    let errors: Vec<&Diagnostic> = diagnostics.iter().filter(|d| d.severity == Severity::Error).collect();
    let inside = |d: &Diagnostic| d.span().start >= offset && d.span().start <= offset + typed.len();
    let typed_errors: Vec<Diagnostic> =
        errors.iter().filter(|d| inside(d)).map(|d| shift(d, offset, typed.len())).collect();
    let other: Vec<Diagnostic> = errors.iter().filter(|d| !inside(d)).map(|d| (*d).clone()).collect();
    let mut out = render(&typed_errors, INPUT_NAME, typed, Colour::Plain);
    out.push_str(&render(&other, "<edited model>", source, Colour::Plain));
    out
}

/// Renders syntax errors of a typed formula. The parser words them for declarations
/// ("this `x` declaration ends too early"); at the prompt the formula is the whole.
pub fn render_typed(diagnostics: &[Diagnostic], typed: &str) -> String {
    let reword = |text: &str| {
        let Some(start) = text.find("this `") else { return text.replace("the declaration", "the formula") };
        match text[start + 6..].find("` declaration") {
            Some(end) => format!("{}this formula{}", &text[..start], &text[start + 6 + end + 13..]),
            None => text.to_string(),
        }
    };
    let reworded: Vec<Diagnostic> = diagnostics
        .iter()
        .map(|d| {
            let mut d = d.clone();
            d.message = reword(&d.message);
            for label in &mut d.labels {
                label.message = reword(&label.message);
            }
            d
        })
        .collect();
    render(&reworded, INPUT_NAME, typed, Colour::Plain)
}

/// Lowers a formula over the current state of the model whose source is `source`.
/// On error, the rendered diagnostics.
pub fn lower(source: &str, typed: &str) -> Result<Formula, String> {
    if let Err(diagnostics) = parse_expr(typed) {
        return Err(render_typed(&diagnostics, typed));
    }
    let prefix = format!("{source}\nalways not (");
    let offset = prefix.len();
    let wrapped = format!("{prefix}{typed}\n)\n");
    let (_, checked) = check_source(&wrapped);
    if checked.has_errors() {
        return Err(render_inserted(&checked.diagnostics, &wrapped, offset, typed));
    }
    match checked.game.and_then(|game| game.specs.last().cloned()) {
        Some(formula) => Ok(formula),
        None => Err("error: the formula could not be lowered\n".to_string()),
    }
}

/// Whether a formula is unfinished: it fails to parse only because the input ended
/// (an open parenthesis, a trailing operator), so the frontend should ask for more.
pub fn is_unfinished(typed: &str) -> bool {
    if typed.trim().is_empty() {
        return false;
    }
    match parse_expr(typed) {
        Ok(_) => false,
        Err(diagnostics) => diagnostics.iter().any(|d| d.code == "E0003"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODEL: &str = "game g\nenum M { a, b }\ninput x: real\noutput u: M\nobserve x always\n\
                         init x == 0 && u == a\nenvironment x' == x + 1\nalways not x >= 3\n";

    #[test]
    fn a_formula_over_the_game_lowers() {
        assert!(lower(MODEL, "x >= 1 && x < 2").is_ok());
    }

    #[test]
    fn errors_point_into_what_was_typed() {
        let error = lower(MODEL, "z >= 1").err().unwrap_or_default();
        assert!(error.contains(INPUT_NAME), "{error}");
        assert!(error.contains("E0102"), "{error}");
        let error = lower(MODEL, "x >= (1").err().unwrap_or_default();
        assert!(error.contains("E0003"), "{error}");
    }

    #[test]
    fn open_parentheses_ask_for_more() {
        assert!(is_unfinished("x >= (1 +"));
        assert!(!is_unfinished("x >= 1"));
        assert!(!is_unfinished("x >= 1)"));
    }
}
