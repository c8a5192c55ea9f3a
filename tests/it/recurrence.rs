//! Büchi (`always eventually φ`) and co-Büchi (`eventually always φ`) objectives beside
//! any `always not ψ` (issue 27): the language, the two lowerings, and that no engine
//! or checker gives a verdict on such a game that it cannot prove.

use std::time::Duration;

use psg::certify::{check, compare_lowerings, Certificate, Controller, Evidence};
use psg::check::check_source;
use psg::check::reference::lower_as_written;
use psg::engine::{Engine, EngineChoice, Limits, Method, Verdict};
use psg::ir::{Formula, Game, Objective};

/// A robot on a rail from x = 2 that must never touch the wall at x = 0; `goal` is the
/// goal line (or nothing).
fn rail(goal: &str) -> String {
    format!(
        "game patrol\nenum Move {{ left, right, stay }}\ninput x: int[0..8]\noutput u: Move\nobserve x always\n\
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
fn always_eventually_is_buchi_and_eventually_always_is_co_buchi() {
    let buchi = game(&rail("always eventually x == 6"));
    let Objective::Buchi { goal } = &buchi.objective else { panic!("no Büchi goal: {:?}", buchi.objective) };
    assert_eq!(buchi.show(goal).to_string(), "x == 6");
    assert_eq!(buchi.specs.len(), 1, "`always not` stays the safety part");
    let printed = psg::ir::print_game(&buchi);
    assert!(printed.contains("recurrence (always eventually):\n  x == 6"), "{printed}");
    let co_buchi = game(&rail("eventually always x >= 5"));
    let Objective::CoBuchi { goal } = &co_buchi.objective else {
        panic!("no co-Büchi goal: {:?}", co_buchi.objective)
    };
    assert_eq!(co_buchi.show(goal).to_string(), "x >= 5");
    assert!(psg::ir::print_game(&co_buchi).contains("persistence (eventually always):\n  x >= 5"));
    // Either alone is a specification.
    assert!(game(&rail("always eventually x == 6").replace("always not x == 0\n", "")).specs.is_empty());
    // `psg check` says which goal the game has.
    let path = crate::write_temp_model("recurrence", "patrol.psg", &rail("always eventually x == 6"));
    let output = crate::psg(&["check", &path.display().to_string()]);
    assert!(crate::text(&output.stdout).contains("and a Büchi goal"), "{output:?}");
}

#[test]
fn the_reference_lowering_has_the_same_objective_and_another_kind_is_caught() {
    for goal in ["always eventually x == 6 || turn == environment", "eventually always x >= 5"] {
        let source = rail(goal);
        let lowered = game(&source);
        let (parsed, _) = check_source(&source);
        let written = lower_as_written(&parsed.model).unwrap_or_else(|error| panic!("{error}"));
        assert_eq!(written.objective.name(), lowered.objective.name());
        assert!(compare_lowerings(&lowered, &written, None).is_ok());
        // The same goal under another objective, or another goal, is a difference.
        let goal = lowered.objective.goal().cloned().expect("a goal");
        let mut other_kind = lowered.clone();
        other_kind.objective = match lowered.objective {
            Objective::Buchi { .. } => Objective::CoBuchi { goal: goal.clone() },
            _ => Objective::Buchi { goal: goal.clone() },
        };
        let rejection = compare_lowerings(&other_kind, &written, None).expect_err("another objective");
        assert!(rejection.to_string().contains("objective"), "{rejection}");
        let mut reach = lowered.clone();
        reach.objective = Objective::Reach { goal };
        assert!(compare_lowerings(&reach, &written, None).is_err());
        let mut other_goal = lowered.clone();
        other_goal.objective = match lowered.objective {
            Objective::Buchi { .. } => Objective::Buchi { goal: Formula::Const(true) },
            _ => Objective::CoBuchi { goal: Formula::Const(true) },
        };
        let rejection = compare_lowerings(&other_goal, &written, None).expect_err("another goal");
        assert!(rejection.to_string().contains("goal"), "{rejection}");
    }
}

#[test]
fn fmt_prints_the_goals_back_and_keeps_the_game() {
    for (written, expected) in [
        ("always  eventually   (x == 6)", "\nalways eventually (x == 6)\n"),
        ("eventually   always x>=5", "\neventually always x >= 5\n"),
    ] {
        let source = rail(written);
        let formatted = psg::syntax::format::format_source(&source).unwrap_or_else(|e| panic!("{e:?}"));
        assert!(formatted.contains(expected), "{formatted}");
        assert_eq!(game(&formatted), game(&source));
        assert_eq!(psg::syntax::format::format_source(&formatted).ok().as_deref(), Some(formatted.as_str()));
    }
}

#[test]
fn abstraction_refinement_refuses_recurrence_and_persistence_with_a_typed_reason() {
    for goal in ["always eventually x == 6", "eventually always x >= 5"] {
        let mut engine = Engine::new(game(&rail(goal)), limits());
        assert_eq!(engine.choose(EngineChoice::Cegar), Ok(Method::Cegar));
        match engine.run() {
            Verdict::Inconclusive(reason) => {
                assert_eq!(reason.kind(), "unsupported-objective", "{reason}");
                assert!(reason.to_string().contains("Büchi"), "{reason}");
            }
            other => panic!("a verdict abstraction refinement cannot prove: {other:?}"),
        }
        assert!(engine.certificate.is_none());
        // auto picks the symbolic engine, without the safety probe.
        let mut engine = Engine::new(game(&rail(goal)), limits());
        assert_eq!(engine.choose(EngineChoice::Auto), Ok(Method::Symbolic));
        assert!(!engine.probe, "the probe is abstraction refinement, which ignores the goal");
        // With x hidden, auto falls back to abstraction refinement, which refuses.
        let hidden = rail(goal).replace("observe x always", "observe x never");
        let mut engine = Engine::new(game(&hidden), limits());
        assert_eq!(engine.choose(EngineChoice::Auto), Ok(Method::Cegar));
        assert!(matches!(engine.run(), Verdict::Inconclusive(reason) if reason.kind() == "unsupported-objective"));
    }
}

#[test]
fn a_safety_certificate_proves_nothing_about_a_recurrence_or_persistence_game() {
    // Staying put is safe, so the safety game is won by a controller that never patrols.
    let mut engine = Engine::new(game(&rail("")), limits());
    assert!(matches!(engine.run(), Verdict::Realizable));
    let certificate = engine.certificate.clone().expect("a certificate");
    for goal in ["always eventually x == 6", "eventually always x >= 5"] {
        let live = game(&rail(goal));
        let rejection = check(&live, &certificate, None).expect_err("safety is not Büchi");
        assert!(rejection.to_string().contains("safety verdict only"), "{rejection}");
        let empty = Certificate::new(
            &live,
            Evidence::Realizable { controller: Controller { initial: vec![], states: vec![] } },
        );
        assert!(check(&live, &empty, None).is_err());
    }
}

#[test]
fn no_controller_is_generated_for_a_recurrence_game() {
    let mut engine = Engine::new(game(&rail("")), limits());
    assert!(matches!(engine.run(), Verdict::Realizable));
    let Some(Certificate { evidence: Evidence::Realizable { controller }, .. }) = &engine.certificate else {
        panic!("no controller")
    };
    let live = game(&rail("always eventually x == 6"));
    let error = psg::codegen::generate(&live, controller, psg::codegen::Language::Rust).expect_err("refused");
    assert!(error.to_string().contains("Büchi goal"), "{error}");
}
