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

/// A certificate found for the game as the checker lowers it (the engine told nothing
/// of the model as written): `psg certify` accepts it only if that game is the model
/// as written. Both models are unrealizable as written, so a realizable certificate is
/// the folded game's, and must be rejected.
#[test]
fn certify_rejects_a_certificate_of_a_game_that_is_not_the_model_as_written() {
    let dir = std::env::temp_dir().join(format!("psg-lowering-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|error| panic!("cannot create {}: {error}", dir.display()));
    for name in FOLDING_SENSITIVE {
        let source = std::fs::read_to_string(super::root().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let game = check_source(&source).1.game.expect("the model checks");
        let mut engine = psg::engine::Engine::new(game.clone(), psg::engine::Limits::default());
        let verdict = engine.run().name();
        let certificate =
            engine.certificate.as_ref().unwrap_or_else(|| panic!("{name}: {verdict} without a certificate"));
        let file = dir.join(format!("{}.json", verdict));
        std::fs::write(&file, psg::engine::certificate::written(&game, certificate).to_json())
            .unwrap_or_else(|error| panic!("cannot write {}: {error}", file.display()));
        let output = psg(&["certify", name, &file.display().to_string()]);
        let stdout = text(&output.stdout);
        if verdict == "realizable" {
            assert_eq!(output.status.code(), Some(3), "{name}: the folded game's certificate:\n{stdout}");
            assert!(stdout.contains("agrees with the model as written\" fails"), "{name}:\n{stdout}");
        } else {
            assert_eq!(output.status.code(), Some(0), "{name}: the model's own certificate:\n{stdout}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The REPL and `psg simulate` run the engine as `psg solve` does, so they too refuse
/// the folded game's verdict.
#[test]
fn the_repl_and_simulate_do_not_report_the_folded_games_verdict() {
    use psg::repl::{Options, Session, Timings};
    for name in FOLDING_SENSITIVE {
        let mut session = Session::new(Options { base: super::root(), timings: Timings::Hide, ..Options::default() });
        session.execute(&format!(":load {name}"));
        let run = session.execute(":run").text;
        let rejected = run.contains("agrees with the model as written\" fails");
        assert!(rejected || run.contains("verdict: unrealizable"), "{name}:\n{run}");
        let output = psg(&["simulate", name]);
        let stdout = text(&output.stdout);
        let simulated_unrealizable = output.status.code() == Some(0) && stdout.contains("unrealizable");
        assert!(output.status.code() == Some(20) || simulated_unrealizable, "{name}:\n{stdout}");
    }
}
