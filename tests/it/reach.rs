//! Reach-avoid objectives (`eventually φ` beside any `always not ψ`, issue 27): the
//! language, the two lowerings, and that no engine or checker gives a verdict on a reach
//! game that it cannot prove.

use std::time::Duration;

use psg::certify::{check, compare_lowerings, Certificate, Controller, Evidence};
use psg::check::check_source;
use psg::check::reference::lower_as_written;
use psg::engine::{Engine, EngineChoice, Limits, Method, Verdict};
use psg::ir::{Formula, Game, Objective};

/// A robot on a rail from x = 2 must reach the dock at x = 6 and never touch the wall at
/// x = 0; `goal` is the `eventually` line (or nothing).
fn rail(goal: &str) -> String {
    format!(
        "game dock\nenum Move {{ left, right, stay }}\ninput x: int[0..8]\noutput u: Move\nobserve x always\n\
         init x == 2 && u == stay\nenvironment {{\n  when u == left: x' == x - 1\n  when u == right: x' == x + 1\n\
         \x20 when u == stay: x' == x\n}}\nalways not x == 0\n{goal}\n"
    )
}

fn game(source: &str) -> Game {
    let (_, checked) = check_source(source);
    let codes: Vec<String> = checked.diagnostics.iter().map(|d| d.code.to_string()).collect();
    checked.game.unwrap_or_else(|| panic!("does not check ({codes:?}):\n{source}"))
}

fn limits() -> Limits {
    Limits { max_iterations: 50, timeout: Some(Duration::from_secs(60)), max_states: 100_000 }
}

#[test]
fn eventually_is_the_objective_and_always_not_stays_the_safety_part() {
    let game = game(&rail("eventually x == 6"));
    assert_eq!(game.specs.len(), 1);
    let Objective::Reach { goal } = &game.objective else { panic!("no reach goal: {:?}", game.objective) };
    assert_eq!(game.show(goal).to_string(), "x == 6");
    assert!(psg::ir::print_game(&game).contains("reach:\n  x == 6"), "{}", psg::ir::print_game(&game));
    // Without `eventually`, the objective is safety.
    assert_eq!(self::game(&rail("")).objective, Objective::Safety);
}

#[test]
fn a_reach_goal_alone_is_a_specification() {
    let source = rail("eventually x == 6").replace("always not x == 0\n", "");
    assert!(self::game(&source).specs.is_empty());
    // With neither, E0113 still says the model has nothing to check.
    let (_, checked) = check_source(&rail("").replace("always not x == 0\n", ""));
    assert!(checked.diagnostics.iter().any(|d| d.code == "E0113"));
}

#[test]
fn the_reference_lowering_has_the_same_goal_and_a_different_one_is_caught() {
    let source = rail("eventually x == 6 || turn == environment && x >= 7");
    let lowered = game(&source);
    let (parsed, _) = check_source(&source);
    let written = lower_as_written(&parsed.model).unwrap_or_else(|error| panic!("{error}"));
    assert!(written.reach_goal().is_some());
    assert!(compare_lowerings(&lowered, &written, None).is_ok());
    // A lowering that lost or changed the goal is a difference.
    let mut changed = lowered.clone();
    changed.objective = Objective::Reach { goal: Formula::Const(true) };
    let rejection = compare_lowerings(&changed, &written, None).expect_err("a different goal");
    assert!(rejection.to_string().contains("reach goal"), "{rejection}");
    let mut lost = lowered;
    lost.objective = Objective::Safety;
    assert!(compare_lowerings(&lost, &written, None).is_err());
}

#[test]
fn fmt_prints_eventually_back_and_keeps_the_game() {
    let source = rail("eventually   (x == 6)");
    let formatted = psg::syntax::format::format_source(&source).unwrap_or_else(|e| panic!("{e:?}"));
    assert!(formatted.contains("\neventually (x == 6)\n"), "{formatted}");
    assert_eq!(game(&formatted), game(&source));
    assert_eq!(psg::syntax::format::format_source(&formatted).ok().as_deref(), Some(formatted.as_str()));
}

#[test]
fn abstraction_refinement_refuses_a_reach_goal_with_a_typed_reason() {
    let mut engine = Engine::new(game(&rail("eventually x == 6")), limits());
    assert_eq!(engine.choose(EngineChoice::Cegar), Ok(Method::Cegar));
    match engine.run() {
        Verdict::Inconclusive(reason) => assert_eq!(reason.kind(), "unsupported-objective", "{reason}"),
        other => panic!("a verdict abstraction refinement cannot prove: {other:?}"),
    }
    assert!(engine.certificate.is_none());
}

#[test]
fn auto_picks_the_symbolic_engine_for_reach_without_the_safety_probe() {
    let mut engine = Engine::new(game(&rail("eventually x == 6")), limits());
    assert_eq!(engine.choose(EngineChoice::Auto), Ok(Method::Symbolic));
    assert!(!engine.probe, "the probe is abstraction refinement, which ignores the goal");
    assert_eq!(engine.method, Method::Symbolic);
    // With x hidden, auto falls back to abstraction refinement, which refuses.
    let hidden = rail("eventually x == 6").replace("observe x always", "observe x never");
    let mut engine = Engine::new(game(&hidden), limits());
    assert_eq!(engine.choose(EngineChoice::Auto), Ok(Method::Cegar));
    assert!(matches!(engine.run(), Verdict::Inconclusive(reason) if reason.kind() == "unsupported-objective"));
}

#[test]
fn a_safety_certificate_proves_nothing_about_a_reach_game() {
    // Staying put is safe, so the safety game is won by a controller that never docks.
    let safety = game(&rail(""));
    let mut engine = Engine::new(safety, limits());
    assert!(matches!(engine.run(), Verdict::Realizable));
    let certificate = engine.certificate.clone().expect("a certificate");
    let reach = game(&rail("eventually x == 6"));
    let rejection = check(&reach, &certificate, None).expect_err("safety is not reach-avoid");
    assert!(rejection.to_string().contains("reach goal"), "{rejection}");
    // Nor does the controller with no memory state, on a reach game with initial states.
    let empty =
        Certificate::new(&reach, Evidence::Realizable { controller: Controller { initial: vec![], states: vec![] } });
    assert!(check(&reach, &empty, None).is_err());
}
