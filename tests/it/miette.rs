//! psg's diagnostics through miette: every checker diagnostic, as a
//! `miette::Diagnostic`, renders with miette's graphical handler with its code, its
//! labels and its help, as ariadne renders it for `psg check`. Three UI cases are
//! rendered both ways (`cargo test --test it miette -- --nocapture` prints them side by
//! side, for comparing the two renderers).

use miette::{Diagnostic as _, GraphicalReportHandler, GraphicalTheme};

use super::{relative, root};

fn miette_render(diagnostic: &psg::diagnostic::SourceDiagnostic) -> String {
    let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor()).with_width(100);
    let mut out = String::new();
    handler.render_report(&mut out, diagnostic).unwrap_or_else(|e| panic!("{e}"));
    out
}

#[test]
fn miette_renders_checker_diagnostics_with_codes_labels_and_help() {
    for case in ["E0102_undeclared_name", "E0130_compare_different_enums", "E0105_prime_in_guard"] {
        let path = root().join("tests/ui").join(format!("{case}.psg"));
        let Ok(source) = std::fs::read_to_string(&path) else {
            // The case list names existing UI tests; a renamed one is a failure.
            panic!("no {}", relative(&path));
        };
        let (_, checked) = psg::check::check_source(&source);
        let name = relative(&path);
        let ariadne = psg::diagnostic::render(&checked.diagnostics, &name, &source, psg::diagnostic::Colour::Plain);
        println!("==== {case}: ariadne (psg check)\n{ariadne}");
        assert!(!checked.diagnostics.is_empty(), "{case}");
        for diagnostic in &checked.diagnostics {
            let with_source = diagnostic.clone().with_source(&name, source.clone());
            let rendered = miette_render(&with_source);
            println!("==== {case}: miette\n{rendered}");
            assert!(rendered.contains(diagnostic.code), "{rendered}");
            assert!(rendered.contains(&diagnostic.message), "{rendered}");
            for label in &diagnostic.labels {
                assert!(rendered.contains(&label.message), "label {:?} missing:\n{rendered}", label.message);
            }
            if let Some(help) = &diagnostic.help {
                assert!(rendered.contains(help.as_str()), "{rendered}");
            }
            assert_eq!(with_source.code().map(|c| c.to_string()).as_deref(), Some(diagnostic.code));
        }
    }
}

#[test]
fn failures_without_a_source_have_codes_and_hints() {
    let failure = psg::failure::Failure::unreadable("missing.psg", "No such file or directory (os error 2)");
    let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor());
    let mut out = String::new();
    handler.render_report(&mut out, &failure).unwrap_or_else(|e| panic!("{e}"));
    assert!(out.contains("psg::unreadable-input") && out.contains("cannot read missing.psg"), "{out}");
    // The command prints the same code and hint.
    let output = super::psg(&["check", "missing-file-for-the-test.psg"]);
    let stderr = super::text(&output.stderr);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr.starts_with("error[psg::unreadable-input]: cannot read missing-file-for-the-test.psg"), "{stderr}");
    assert!(stderr.contains("= help:"), "{stderr}");
}
