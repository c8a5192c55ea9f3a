//! The rules that depend on what a formula mentions (the frame rule, the turn in
//! `init`) are decided on the model as written, before constant folding
//! (docs/semantics.md, "Mentions is decided on the text as written"). Each case pairs
//! a folding-sensitive spelling with an algebraically identical one that folding cannot
//! touch: both must give the same verdict, and it must be the one the text means.

use std::time::Duration;

use psg::check::check_source;
use psg::engine::{Engine, Limits};

/// The verdict of a model that checks, with its certificate accepted by the checker.
fn verdict(source: &str) -> &'static str {
    let (_, checked) = check_source(source);
    let game = checked.game.unwrap_or_else(|| panic!("does not check:\n{source}"));
    let limits = Limits { max_iterations: 100, timeout: Some(Duration::from_secs(120)), max_states: 200_000 };
    let mut engine = Engine::new(game, limits);
    let verdict = engine.run();
    assert!(engine.certificate.is_some(), "no certificate for {verdict:?}:\n{source}");
    verdict.name()
}

fn warning_codes(source: &str) -> Vec<String> {
    check_source(source).1.diagnostics.iter().map(|diagnostic| diagnostic.code.to_string()).collect()
}

/// `y` is free in the environment's move exactly when the branch mentions `y'`; the spec
/// forbids `y` leaving 0, so a framed `y` is realizable and a free one is not.
fn frame_model(branch: &str) -> String {
    format!(
        "game frame\nenum Move {{ stay }}\noutput u: Move\nconst k = 0\ninput x: int\ninput y: int\n\
         observe x always\nobserve y always\ninit x == 0 && y == 0\n\
         environment {{\n  when true: {branch}\n}}\nalways not y != 0\n"
    )
}

#[test]
fn a_primed_input_multiplied_by_a_zero_constant_is_mentioned() {
    // Both spellings mention y', so y is not framed: the environment may move y.
    assert_eq!(verdict(&frame_model("x' == x + k * y' - k * y")), "unrealizable");
    assert_eq!(verdict(&frame_model("x' == x + k * (y' - y)")), "unrealizable");
    assert_eq!(verdict(&frame_model("x' == x + 0 * y'")), "unrealizable");
    // Without y' the frame keeps y at 0.
    assert_eq!(verdict(&frame_model("x' == x + 1")), "realizable");
}

#[test]
fn a_primed_input_in_a_disjunction_with_true_is_mentioned() {
    let model = |branch: &str| {
        format!(
            "game unconstrained\nenum Move {{ stay }}\noutput u: Move\ninput x: int\nobserve x always\ninit x == 0\n\
             environment {{\n  when true: {branch}\n}}\nalways not x < 0\n"
        )
    };
    // `x' >= 0 || true` and `x' >= 0 || x' < 0` both leave x free.
    assert_eq!(verdict(&model("x' >= 0 || true")), "unrealizable");
    assert_eq!(verdict(&model("x' >= 0 || x' < 0")), "unrealizable");
    assert_eq!(verdict(&model("x' >= 0 && (x' < 0 || true)")), "realizable");
    // W0105 ("primes no input") is about the text: this branch primes `x`.
    assert!(!warning_codes(&model("x' >= 0 || true")).iter().any(|code| code == "W0105"));
    assert!(warning_codes(&model("x >= 0 || true")).iter().any(|code| code == "W0105"));
}

#[test]
fn an_input_primed_only_inside_a_definition_is_mentioned() {
    let model = "game def\nenum Move { stay }\noutput u: Move\nconst k = 0\ninput x: int\ninput y: int\n\
                 observe x always\nobserve y always\ndefine drift = k * y'\ninit x == 0 && y == 0\n\
                 environment {\n  when true: x' == x + drift\n}\nalways not y != 0\n";
    assert_eq!(verdict(model), "unrealizable");
}

/// The environment may move first exactly when `init` mentions `turn`; it then meets
/// `u == bad` before the system chose anything.
fn turn_model(init: &str) -> String {
    format!(
        "game turns\nenum Choice {{ good, bad }}\noutput u: Choice\ninput x: int\nobserve x always\n\
         init x == 0 && {init}\nenvironment {{\n  when true: x' == x\n}}\n\
         always not turn == environment && u == bad\n"
    )
}

#[test]
fn a_turn_in_a_disjunction_with_true_is_mentioned() {
    assert_eq!(verdict(&turn_model("(turn == environment || true)")), "unrealizable");
    assert_eq!(verdict(&turn_model("(turn == environment || turn == system)")), "unrealizable");
    assert_eq!(verdict(&turn_model("(turn == environment && false || true)")), "unrealizable");
    // Not mentioning the turn means the system moves first.
    assert_eq!(verdict(&turn_model("true")), "realizable");
}

#[test]
fn a_turn_inside_a_definition_that_folds_away_is_mentioned() {
    let source = turn_model("anyone").replace("init x", "define anyone = turn == system || true\ninit x");
    assert_eq!(verdict(&source), "unrealizable");
}
