//! Formulas typed at the prompt: parsed on their own and lowered against the loaded
//! model's scope (`check::ModelScope`, as a certificate's formulas are), so errors point
//! into what was typed; and the errors of an edited model (`:observe`) moved back onto
//! the typed part.

use crate::check::{as_formula, ModelScope};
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

/// Renders syntax errors of a typed formula, worded for a formula (the parser words
/// them for declarations).
pub fn render_typed(diagnostics: &[Diagnostic], typed: &str) -> String {
    let reworded: Vec<Diagnostic> = diagnostics.iter().cloned().map(as_formula).collect();
    render(&reworded, INPUT_NAME, typed, Colour::Plain)
}

/// Lowers a formula over the current state of the model whose source is `source`,
/// parsed on its own and lowered against the model's scope (as a certificate's
/// formulas are). On error, the rendered diagnostics.
pub fn lower(source: &str, typed: &str) -> Result<Formula, String> {
    let Some(scope) = ModelScope::new(source) else {
        return Err("error: the loaded model does not check, so no formula can be lowered over it\n".to_string());
    };
    scope.formula(typed).map_err(|diagnostics| render(&diagnostics, INPUT_NAME, typed, Colour::Plain))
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
