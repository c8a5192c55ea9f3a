//! Bad-input tests: every `tests/ui/NAME.psg` is checked and its rendered diagnostics
//! are compared with `tests/ui/NAME.stderr`. `UPDATE_EXPECT=1 cargo test` rewrites the
//! expected files (never in CI, where a missing file is a failure).

use std::collections::BTreeSet;

use psg::check::check_source;
use psg::diagnostic::{render, Colour};

use super::{files_under, relative, root};

fn rendered(path: &std::path::Path) -> String {
    let source = std::fs::read_to_string(path).unwrap_or_default();
    let (parsed, mut checked) = check_source(&source);
    // The warnings `psg check` adds with the solver's help (an unsatisfiable `init`).
    if let (Some(game), false) = (&checked.game, checked.has_errors()) {
        checked.diagnostics.extend(psg::certify::model_warnings(&parsed, game));
    }
    render(&checked.diagnostics, &relative(path), &source, Colour::Plain)
}

#[test]
fn every_bad_model_renders_its_expected_diagnostics() {
    let files = files_under("tests/ui", "psg");
    assert!(files.len() >= 25, "expected at least 25 bad models in tests/ui, found {}", files.len());
    super::matches_golden_files(files, rendered);
}

#[test]
fn every_bad_model_has_an_error_or_warning() {
    for path in files_under("tests/ui", "psg") {
        assert!(!rendered(&path).is_empty(), "{} produces no diagnostic", relative(&path));
    }
}

/// Every diagnostic code that occurs in the source has a UI test that triggers it.
#[test]
fn every_diagnostic_code_has_a_ui_test() {
    let mut codes = BTreeSet::new();
    for path in files_under("src", "rs") {
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        for (index, _) in text.match_indices('"') {
            let rest = &text[index + 1..];
            let code: String = rest.chars().take(5).collect();
            let bytes = code.as_bytes();
            if code.len() == 5
                && (bytes[0] == b'E' || bytes[0] == b'W')
                && bytes[1..].iter().all(u8::is_ascii_digit)
                && rest[5..].starts_with('"')
            {
                codes.insert(code);
            }
        }
    }
    assert!(codes.len() >= 25, "found only {} codes: {codes:?}", codes.len());
    let mut triggered = BTreeSet::new();
    for path in files_under("tests/ui", "stderr") {
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        for code in &codes {
            if text.contains(&format!("[{code}]")) {
                triggered.insert(code.clone());
            }
        }
    }
    let missing: Vec<_> = codes.difference(&triggered).collect();
    assert!(missing.is_empty(), "codes with no UI test in {}: {missing:?}", relative(&root().join("tests/ui")));
}
