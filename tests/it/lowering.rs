//! The second lowering (`check::reference`) against the checker's, through the
//! certificate checker's comparison (`certify::compare_lowerings`): they agree on
//! every model of the repository that checks, and where the checker's lowering folds
//! before it decides what a formula mentions (issue 25, items 1 and 2), `psg solve`
//! and `psg certify` refuse the verdict rather than give the folded game's.

use super::{files_under, psg, relative, text};

use psg::certify::compare_lowerings;
use psg::check::check_source;
use psg::check::reference::lower_as_written;

/// Models whose lowering depends on deciding "mentions" on the text as written, before
/// any folding: `k * (y' - y)` with `const k = 0` mentions `y'`, and
/// `(turn == environment || true)` mentions `turn`. Both are unrealizable as written.
const FOLDING_SENSITIVE: [&str; 2] = ["tests/models/folding_frame.psg", "tests/models/folding_turn.psg"];

/// Compares the two lowerings of a source text that checks; `Err` says how they differ.
fn compare(source: &str) -> Result<usize, String> {
    let (parsed, checked) = check_source(source);
    let game = checked.game.ok_or("the model does not check")?;
    let reference = lower_as_written(&parsed.model).map_err(|error| format!("the reference lowering: {error}"))?;
    compare_lowerings(&game, &reference, None).map_err(|rejection| rejection.to_string())
}

#[test]
fn the_two_lowerings_agree_on_every_model_that_checks() {
    let mut compared = 0;
    let mut failures = Vec::new();
    for path in files_under("examples", "psg").into_iter().chain(files_under("tests", "psg")) {
        let name = relative(&path);
        if FOLDING_SENSITIVE.contains(&name.as_str()) {
            continue;
        }
        let source = std::fs::read_to_string(&path).unwrap_or_else(|error| panic!("{name}: {error}"));
        if check_source(&source).1.game.is_none() {
            continue;
        }
        compared += 1;
        if let Err(error) = compare(&source) {
            failures.push(format!("{name}: {error}"));
        }
    }
    assert!(compared >= 40, "only {compared} models check");
    assert!(failures.is_empty(), "the lowerings differ:\n{}", failures.join("\n"));
}

/// Fails until the checker decides the frame rule and the turn in `init` on the text as
/// written (issue 25, items 1 and 2).
#[test]
fn the_two_lowerings_agree_on_the_folding_sensitive_models() {
    let failures: Vec<String> = FOLDING_SENSITIVE
        .iter()
        .filter_map(|name| {
            let source = std::fs::read_to_string(super::root().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
            compare(&source).err().map(|error| format!("{name}: {error}"))
        })
        .collect();
    assert!(failures.is_empty(), "the lowerings differ:\n{}", failures.join("\n"));
}

/// Whichever lowering is right, `psg solve` never reports the verdict of the folded
/// game: realizable. (Unrealizable once the checker's lowering is fixed; until then
/// the certificate is rejected and the run inconclusive.)
#[test]
fn solve_does_not_report_the_folded_games_verdict() {
    for name in FOLDING_SENSITIVE {
        let output = psg(&["solve", name]);
        let stdout = text(&output.stdout);
        assert_ne!(output.status.code(), Some(0), "{name} reported realizable:\n{stdout}");
        let rejected = stdout.contains("agrees with the model as written\" fails");
        assert!(rejected || stdout.contains(": unrealizable"), "{name}:\n{stdout}{}", text(&output.stderr));
    }
}
