//! Formulas written outside a model (a certificate's) checked and lowered against a
//! checked model's scope. Each is parsed on its own as one expression, so it cannot
//! declare, close or comment out anything of the model, and lowered where a
//! specification would be (the current state: inputs, outputs, `turn`), with the
//! model's names, definitions and constants. Its diagnostics point into its own text.

use crate::diagnostic::Diagnostic;
use crate::ir::Formula;
use crate::syntax::{parse, parse_expr};

use super::expr::{Lowerer, Place};
use super::Checker;

/// The names of a model that checks without errors, for lowering formulas against it.
pub struct ModelScope {
    /// The checker after checking the model: its scope has every declaration.
    checker: Checker,
}

impl ModelScope {
    /// The scope of the model whose source is `source`; `None` when the model has
    /// errors (then no formula means anything over it).
    pub fn new(source: &str) -> Option<ModelScope> {
        let parsed = parse(source);
        if parsed.diagnostics.iter().any(Diagnostic::is_error) {
            return None;
        }
        let mut checker = Checker { failed: parsed.failed.clone(), keep_definitions: true, ..Checker::default() };
        checker.run(&parsed.model)?;
        if checker.diagnostics.iter().any(Diagnostic::is_error) {
            return None;
        }
        checker.diagnostics.clear();
        Some(ModelScope { checker })
    }

    /// Parses `text` as one expression and lowers it as a formula over the current
    /// state. The errors (syntax, names, types, the nesting limit E0006) have spans
    /// into `text`; warnings are dropped.
    pub fn formula(&self, text: &str) -> Result<Formula, Vec<Diagnostic>> {
        let expr =
            parse_expr(text).map_err(|diagnostics| diagnostics.into_iter().map(as_formula).collect::<Vec<_>>())?;
        let mut diagnostics = Vec::new();
        let mut lowerer = Lowerer::new(&self.checker.scope, Place::Spec, &mut diagnostics);
        let lowered = lowerer.lower(&expr).and_then(|typed| lowerer.expect_formula(typed, expr.span));
        diagnostics.retain(Diagnostic::is_error);
        match lowered {
            Some(formula) if diagnostics.is_empty() => Ok(formula),
            _ if !diagnostics.is_empty() => Err(diagnostics),
            // A lowering that fails says why; should one not, the formula is still refused.
            _ => Err(vec![Diagnostic::error(
                "E0103",
                "this is not a formula over the model",
                expr.span,
                "not a formula",
            )]),
        }
    }
}

/// A syntax diagnostic worded for a formula: the parser words its errors for
/// declarations ("unexpected `)` in this `x` declaration"), and here the formula is
/// the whole text (a certificate's, or one typed at the REPL's prompt).
pub fn as_formula(mut diagnostic: Diagnostic) -> Diagnostic {
    let reword = |text: &str| match text.find("this `").and_then(|start| {
        text[start + 6..].find("` declaration").map(|end| (start, start + 6 + end + "` declaration".len()))
    }) {
        Some((start, end)) => format!("{}this formula{}", &text[..start], &text[end..]),
        None => text.replace("the declaration", "the formula"),
    };
    diagnostic.message = reword(&diagnostic.message);
    for label in &mut diagnostic.labels {
        label.message = reword(&label.message);
    }
    diagnostic
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODEL: &str = "game g\nenum M { a, b }\nconst k = 3\ninput x: real\noutput u: M\nobserve x always\n\
                         define far = x >= k\ninit x == 0 && u == a\nenvironment x' == x + 1\nalways not x >= 9\n";

    fn scope() -> ModelScope {
        ModelScope::new(MODEL).expect("the model checks")
    }

    #[test]
    fn a_formula_uses_the_models_names_definitions_and_constants() {
        let scope = scope();
        assert!(scope.formula("far && u == b && turn == system").is_ok());
        assert!(scope.formula("x + k < 2 * x").is_ok());
    }

    #[test]
    fn declarations_and_pasted_tricks_do_not_parse_as_an_expression() {
        let scope = scope();
        for text in
            ["x >= 0\ninput y: real", "x >= 0\n)\ninput y: real\nalways not (y > 0", "x >= 0 /*", "*/ x >= 0", ""]
        {
            let errors = scope.formula(text).expect_err(text);
            assert!(errors.iter().all(|error| error.span().end <= text.len()), "{text}: {errors:?}");
            assert!(errors.iter().all(|error| !error.message.contains("declaration")), "{text}: {errors:?}");
        }
    }

    #[test]
    fn errors_point_into_the_formula() {
        let scope = scope();
        let errors = scope.formula("x >= 0 && z < 1").expect_err("z is undeclared");
        assert_eq!(errors[0].code, "E0102");
        assert_eq!(errors[0].span().start, 10);
        let errors = scope.formula("x' >= 0").expect_err("no primes over the current state");
        assert!(!errors.is_empty());
        let errors = scope.formula("x + 1").expect_err("a number is not a formula");
        assert_eq!(errors[0].code, "E0103");
    }

    #[test]
    fn a_comment_in_a_formula_is_only_a_comment() {
        assert!(scope().formula("x >= 0 // )").is_ok());
    }

    #[test]
    fn a_definition_whose_last_use_is_in_a_later_definition_is_still_there() {
        // The model check lets that last use take the value (linear chains); a scope
        // that lowers formulas afterwards must keep it.
        let model = MODEL.replace("define far = x >= k\n", "define far = x >= k\ndefine farther = far && x >= 5\n");
        let scope = ModelScope::new(&model).expect("the model checks");
        assert!(scope.formula("far || farther").is_ok());
    }

    #[test]
    fn a_model_with_errors_has_no_scope() {
        assert!(ModelScope::new("game g\ninput x: real\nalways not y > 0\n").is_none());
    }
}
