//! Reach-avoid objectives (`eventually φ` beside any `always not ψ`, issue 27): the
//! language, the two lowerings, and that no engine or checker gives a verdict on a reach
//! game that it cannot prove.

use std::time::Duration;

use psg::certify::{
    check, compare_lowerings, lower_certificate, Accelerated, Certificate, Controller, Evidence, Obligation, Reach,
};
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
fn abstraction_refinement_decides_a_reach_goal_with_a_ranked_controller() {
    let mut engine = Engine::new(game(&rail("eventually x == 6")), limits());
    assert_eq!(engine.choose(EngineChoice::Cegar), Ok(Method::Cegar));
    let verdict = engine.run();
    assert!(matches!(verdict, Verdict::Realizable), "{verdict:?}");
    // The controller's memory states carry the ranking, checked again here.
    let certificate = engine.certificate.as_ref().expect("a certificate");
    assert!(matches!(certificate.reach, Some(Reach::MemoryRanks { .. })), "{:?}", certificate.reach);
    assert!(check(engine.model(), certificate, None).is_ok());
}

#[test]
fn auto_picks_the_symbolic_engine_for_reach_without_the_safety_probe() {
    let mut engine = Engine::new(game(&rail("eventually x == 6")), limits());
    assert_eq!(engine.choose(EngineChoice::Auto), Ok(Method::Symbolic));
    assert!(!engine.probe, "the probe is abstraction refinement, which ignores the goal");
    assert_eq!(engine.method, Method::Symbolic);
    // With x hidden, auto picks abstraction refinement, which now solves reach games
    // (`tests/it/lasso.rs`); it is not refused.
    // (The robot's x starts known and only the system moves it, so x is reckoned:
    // `Engine::new` would solve the game as observed. `Engine::plain` keeps it hidden.)
    let hidden = rail("eventually x == 6").replace("observe x always", "observe x when x >= 5");
    assert_eq!(Engine::new(game(&hidden), limits()).choose(EngineChoice::Auto), Ok(Method::Symbolic));
    let mut engine = Engine::plain(game(&hidden), limits());
    assert_eq!(engine.choose(EngineChoice::Auto), Ok(Method::Cegar));
    match engine.run() {
        Verdict::Realizable => assert!(engine.certificate.is_some()),
        other => panic!("the robot moves right four times and stops at x = 6 once it sees x: {other:?}"),
    }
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

/// A rail with the gusts of `examples/reach_dock.psg`'s description left out: `spec` the
/// `always not` formula, `goal` the `eventually` one.
fn rail_with(spec: &str, goal: &str) -> String {
    rail(&format!("eventually {goal}")).replace("always not x == 0", &format!("always not {spec}"))
}

/// Solves with the engine `auto` picks, returning the verdict's name and the engine.
fn solved(source: &str) -> (&'static str, Engine) {
    let mut engine = Engine::new(game(source), limits());
    assert_eq!(engine.choose(EngineChoice::Auto), Ok(Method::Symbolic));
    let verdict = engine.run();
    (verdict.name(), engine)
}

#[test]
fn the_symbolic_engine_decides_reach_avoid_with_checked_certificates() {
    // Right four times: realizable, with a ranking beside the controller.
    let (verdict, engine) = solved(&rail_with("x == 0", "x == 6"));
    assert_eq!(verdict, "realizable");
    let certificate = engine.certificate.as_ref().expect("a certificate");
    let Some(Reach::Ranking { layers, accelerated }) = &certificate.reach else {
        panic!("no ranking: {:?}", certificate.reach)
    };
    // Four rounds of a system and an environment move: layers 0 to 8 at least, unless
    // a round was accelerated (the layers' bound on x grows by one a round).
    assert!(layers.len() >= 9 || !accelerated.is_empty(), "{} layers", layers.len());
    assert!(check(engine.model(), certificate, None).is_ok());
    // A wall at 4 cuts the way: a trap, checked.
    let (verdict, engine) = solved(&rail_with("x == 0 || x == 4", "x == 6"));
    assert_eq!(verdict, "unrealizable");
    let certificate = engine.certificate.as_ref().expect("a certificate");
    assert!(matches!(certificate.reach, Some(Reach::Trap { .. })), "{:?}", certificate.reach);
    // Left of the wall the goal is reachable again.
    assert_eq!(solved(&rail_with("x == 0 || x == 4", "x == 3")).0, "realizable");
    // A goal in the initial state: realizable at once.
    assert_eq!(solved(&rail_with("x == 0", "x == 2")).0, "realizable");
    // The safety part lost from the start (the wall is where the robot stands): the
    // losing tree of the safety game, as for safety.
    let (verdict, engine) = solved(&rail_with("x == 2", "x == 6"));
    assert_eq!(verdict, "unrealizable");
    assert!(engine.certificate.as_ref().is_some_and(|c| c.reach.is_none()));
}

#[test]
fn the_safety_part_holds_after_the_goal_in_the_symbolic_engine() {
    // x grows by one per environment move whatever the system does: the goal x == 3 is
    // reached, and then x == 5 is unsafe. Unrealizable (reach-then-stop would say
    // realizable); without the spec, realizable.
    let drift = "game drift\nenum Move { m }\ninput x: int[0..6]\noutput u: Move\nobserve x always\ninit x == 0\n\
                 environment { when true: x' == x + 1 }\nalways not x == 5\neventually x == 3\n";
    assert_eq!(solved(drift).0, "unrealizable");
    assert_eq!(solved(&drift.replace("always not x == 5\n", "")).0, "realizable");
}

#[test]
fn a_goal_the_environment_delays_forever_ends_at_the_iteration_limit_or_a_trap() {
    // Over the reals the robot moves by at most 1 and the environment may undo any
    // move: a trap, found when the attractor stops growing.
    let slow = "game slow\nenum Move { right, wait }\ninput x: real\noutput u: Move\nobserve x always\ninit x == 0\n\
                environment {\n  when u == right: x' == x + 1 || x' == x\n  when u == wait: x' == x\n}\neventually x >= 3\n";
    assert_eq!(solved(slow).0, "unrealizable");
    // An unbounded goal whose layers shift along x: acceleration adds every x below
    // them in one round (docs/symbolic.md, "Acceleration"), and the ranking is checked.
    let far = "game far\nenum Move { right, left }\ninput x: int\noutput u: Move\nobserve x always\ninit x <= 0\n\
               environment {\n  when u == right: x' == x + 1\n  when u == left: x' == x - 1\n}\neventually x >= 10\n";
    let (verdict, engine) = solved(far);
    assert_eq!(verdict, "realizable");
    let certificate = engine.certificate.as_ref().expect("a certificate");
    assert!(matches!(&certificate.reach, Some(Reach::Ranking { accelerated, .. }) if !accelerated.is_empty()));
    // Doubling a positive real: the layers x >= 10 / 2^k approach 0 and never shift by
    // a constant, so no lemma holds; every round adds one layer, and the iteration
    // limit says so, never a verdict.
    let doubling = "game doubling\nenum Move { double, wait }\ninput x: real\noutput u: Move\nobserve x always\n\
                    init x > 0\nenvironment {\n  when u == double: x' == 2 * x\n  when u == wait: x' == x\n}\n\
                    eventually x >= 10\n";
    let mut engine = Engine::new(game(doubling), Limits { max_iterations: 12, ..limits() });
    match engine.run() {
        Verdict::Inconclusive(reason) => assert_eq!(reason.kind(), "iteration-limit", "{reason}"),
        other => panic!("a verdict without a fixpoint: {other:?}"),
    }
}

/// The realizable rail's certificate, to break.
fn rail_certificate() -> (Game, Certificate<Formula>, Vec<Formula>) {
    let (verdict, engine) = solved(&rail_with("x == 0", "x == 6"));
    assert_eq!(verdict, "realizable");
    let certificate = engine.certificate.clone().expect("a certificate");
    let Some(Reach::Ranking { layers, .. }) = certificate.reach.clone() else { panic!("no ranking") };
    (engine.game, certificate, layers)
}

#[test]
fn the_checker_rejects_a_ranking_that_does_not_decrease() {
    let (game, certificate, layers) = rail_certificate();
    // The first and the last layer only: from x = 2 no move reaches the goal at once.
    let skipping = vec![layers[0].clone(), layers[layers.len() - 1].clone()];
    let broken = certificate.clone().with_reach(Reach::Ranking { layers: skipping, accelerated: Vec::new() });
    let rejection = check(&game, &broken, None).expect_err("layer 1 does not lead into layer 0");
    assert!(matches!(rejection.obligation(), Obligation::RankDecreases { layer: 1 }), "{rejection}");
    // Layer 1 left out: a system state of layer 2 must now move straight into the
    // goal, and its move only reaches an environment state of layer 1.
    let mut without_one = layers.clone();
    without_one.remove(1);
    let broken = certificate.clone().with_reach(Reach::Ranking { layers: without_one, accelerated: Vec::new() });
    let rejection = check(&game, &broken, None).expect_err("no letter leads into layer 0");
    assert!(matches!(rejection.obligation(), Obligation::RankDecreases { layer: 1 }), "{rejection}");
    assert!(rejection.to_string().contains("turn = system"), "{rejection}");
    // A first layer outside the goal.
    let mut wrong_goal = layers.clone();
    wrong_goal[0] = Formula::or([layers[0].clone(), layers[1].clone()]);
    let broken = certificate.clone().with_reach(Reach::Ranking { layers: wrong_goal, accelerated: Vec::new() });
    let rejection = check(&game, &broken, None).expect_err("layer 0 must be goal states");
    assert!(matches!(rejection.obligation(), Obligation::RankGoal), "{rejection}");
    // A ranking that stops short of the initial states.
    let short = layers[..layers.len() - 2].to_vec();
    let broken = certificate.with_reach(Reach::Ranking { layers: short, accelerated: Vec::new() });
    let rejection = check(&game, &broken, None).expect_err("x = 2 is not ranked");
    assert!(matches!(rejection.obligation(), Obligation::RankInitial), "{rejection}");
}

/// A trap written by hand, lowered against `game`'s model.
fn trap(source: &str, region: &str, unsafe_layers: &[&str]) -> (Game, Certificate<Formula>) {
    let game = game(source);
    let written = Certificate::new(&game, Evidence::Unrealizable { counter_strategy: None, knowledge_strategy: None })
        .with_reach(Reach::Trap {
            region: region.to_string(),
            unsafe_layers: unsafe_layers.iter().map(|layer| layer.to_string()).collect(),
        });
    let lowered = lower_certificate(source, &written).unwrap_or_else(|error| panic!("{error:?}"));
    (game, lowered)
}

#[test]
fn the_checker_accepts_a_trap_only_where_the_system_cannot_escape() {
    let wall = rail_with("x == 0 || x == 4", "x == 6");
    // Left of the wall, with the wall as the environment's layer to the unsafe states.
    let (game, certificate) = trap(&wall, "x <= 3", &["x == 0 || x == 4"]);
    check(&game, &certificate, None).unwrap_or_else(|rejection| panic!("{rejection}"));
    // Without the layer, the move right from x = 3 leaves the trap.
    let (game, certificate) = trap(&wall, "x <= 3", &[]);
    let rejection = check(&game, &certificate, None).expect_err("the robot gets to x = 4");
    assert!(matches!(rejection.obligation(), Obligation::TrapEnvironment), "{rejection}");
    // A trap without the environment states after `right`: the system escapes by it.
    let (game, certificate) = trap(&wall, "x <= 3 && (turn == system || u != right)", &["x == 0 || x == 4"]);
    let rejection = check(&game, &certificate, None).expect_err("the system escapes by `right`");
    assert!(matches!(rejection.obligation(), Obligation::TrapSystem { letter } if letter == "right"), "{rejection}");
    // Without the wall the same region lets the system out towards the dock.
    let (game, certificate) = trap(&rail_with("x == 0", "x == 6"), "x <= 3", &["x == 0"]);
    assert!(check(&game, &certificate, None).is_err());
    // A trap that holds the goal.
    let (game, certificate) = trap(&wall, "x <= 3 || x == 6", &["x == 0 || x == 4"]);
    let rejection = check(&game, &certificate, None).expect_err("x = 6 is the goal");
    assert!(matches!(rejection.obligation(), Obligation::TrapAvoidsGoal), "{rejection}");
    // An unsafe layer the environment cannot force: x == 3 is safe and the system may
    // wait there.
    let (game, certificate) = trap(&wall, "x <= 2", &["x == 0 || x == 4", "x == 3"]);
    let rejection = check(&game, &certificate, None).expect_err("x = 3 is not lost");
    assert!(matches!(rejection.obligation(), Obligation::UnsafeLayer { layer: 1 }), "{rejection}");
}

#[test]
fn the_reach_dock_example_is_solved_by_the_symbolic_engine() {
    let output = crate::psg(&["solve", "examples/reach_dock.psg", "--json"]);
    let report: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON");
    assert_eq!(report["verdict"], "realizable", "{report:#}");
    assert_eq!(report["engine"], "symbolic", "{report:#}");
}

#[test]
fn no_controller_is_generated_for_a_reach_game() {
    // The certificate's controller only keeps the play safe; generated alone it would
    // never be asked to dock.
    let (verdict, engine) = solved(&rail_with("x == 0", "x == 6"));
    assert_eq!(verdict, "realizable");
    let Some(Certificate { evidence: Evidence::Realizable { controller }, .. }) = &engine.certificate else {
        panic!("no controller")
    };
    let error = psg::codegen::generate(&engine.game, controller, psg::codegen::Language::Rust).expect_err("refused");
    assert!(error.to_string().contains("reach goal"), "{error}");
}

#[test]
fn a_saved_reach_certificate_is_checked_again_against_the_model() {
    let dir = std::env::temp_dir().join(format!("psg-reach-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    let certificate = dir.join("dock.json");
    let path = certificate.display().to_string();
    let solved = crate::psg(&["solve", "examples/reach_dock.psg", "--certificate", &path]);
    assert_eq!(solved.status.code(), Some(0));
    let written = std::fs::read_to_string(&certificate).expect("written");
    assert!(written.contains("\"ranking\""), "{written}");
    assert_eq!(crate::psg(&["certify", "examples/reach_dock.psg", &path]).status.code(), Some(0));
    // The same game with a second wall: the ranking runs through it.
    let walled = std::fs::read_to_string(crate::root().join("examples/reach_dock.psg"))
        .expect("the example")
        .replace("always not x == 0\n", "always not x == 0 || x == 5\n");
    let model = dir.join("walled.psg");
    std::fs::write(&model, walled).expect("written");
    let output = crate::psg(&["certify", &model.display().to_string(), &path]);
    assert_ne!(output.status.code(), Some(0), "{}", String::from_utf8_lossy(&output.stdout));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_reach_model_without_initial_states_is_realizable_vacuously() {
    let source = rail_with("x == 0", "x == 6").replace("init x == 2 && u == stay", "init x == 2 && x == 3");
    let (verdict, engine) = solved(&source);
    assert_eq!(verdict, "realizable");
    assert!(engine.vacuous);
    assert!(
        matches!(engine.certificate.as_ref().and_then(|c| c.reach.as_ref()), Some(Reach::Ranking { layers, .. }) if layers.is_empty())
    );
}

#[test]
fn a_ranking_proves_nothing_where_the_system_cannot_see_the_state() {
    // A blind controller that keeps the robot safe (it waits), with the full-information
    // layers beside it: each part holds alone, but no blind strategy docks.
    let hidden = game(&rail_with("x == 0", "x == 6").replace("observe x always", "observe x never"));
    let (_, certificate, layers) = rail_certificate();
    // Solved as its sensors say (x would be reckoned: it starts known).
    let mut blind = Engine::plain(game(&rail("").replace("observe x always", "observe x never")), limits());
    assert!(matches!(blind.run(), Verdict::Realizable));
    let blind = blind.certificate.expect("a controller").with_reach(Reach::Ranking { layers, accelerated: Vec::new() });
    let rejection = check(&hidden, &blind, None).expect_err("the layers need x");
    assert!(rejection.to_string().contains("does not always see x"), "{rejection}");
    // The full-information certificate, against the game with x hidden.
    let rejection = check(&hidden, &certificate, None).expect_err("a blind robot cannot follow the layers");
    assert!(rejection.to_string().contains("does not always see x"), "{rejection}");
}

/// examples/benchmarks/reach-countdown.psg: x must reach 0 from any x >= 0, and the
/// environment may take x down by as little as 1 a round, so the attractor grows by
/// one value of x per round, forever.
fn countdown() -> String {
    std::fs::read_to_string(crate::root().join("examples/benchmarks/reach-countdown.psg")).expect("the example")
}

/// The countdown's certificate, with its accelerated layer, to break.
fn countdown_certificate() -> (Game, Certificate<Formula>, Vec<Formula>, Vec<Accelerated<Formula>>) {
    let (verdict, engine) = solved(&countdown());
    assert_eq!(verdict, "realizable");
    let certificate = engine.certificate.clone().expect("a certificate");
    let Some(Reach::Ranking { layers, accelerated }) = certificate.reach.clone() else { panic!("no ranking") };
    (engine.game, certificate, layers, accelerated)
}

#[test]
fn an_unbounded_countdown_is_accelerated_into_a_checked_ranking() {
    let (_, engine) = solved(&countdown());
    let said: Vec<&String> = engine.iterations.iter().flat_map(|iteration| &iteration.explanation).collect();
    assert!(said.iter().any(|line| line.starts_with("accelerated along x: ")), "{said:?}");
    let (game, certificate, layers, accelerated) = countdown_certificate();
    // A handful of rounds, not the iteration limit: the lemma added every x above the
    // layers at once.
    assert!(layers.len() < 20, "{} layers", layers.len());
    let [layer] = accelerated.as_slice() else { panic!("one accelerated layer: {accelerated:?}") };
    assert_eq!(layer.layer, layers.len() - 1, "the last layer is the accelerated one");
    assert!(game.show(&layer.bound).to_string().starts_with("x >= "), "{}", game.show(&layer.bound));
    assert_eq!((layer.system_decrease.as_str(), layer.environment_decrease.as_str()), ("0", "1"));
    assert!(check(&game, &certificate, None).is_ok());
    // Read as a plain layer (every move into the layer below), it is refused: no
    // finite plain ranking holds every x >= 0.
    let broken = certificate.clone().with_reach(Reach::Ranking { layers: layers.clone(), accelerated: Vec::new() });
    let rejection = check(&game, &broken, None).expect_err("the accelerated layer read as a plain one");
    assert!(matches!(rejection.obligation(), Obligation::RankDecreases { .. }), "{rejection}");
}

#[test]
fn the_checker_rejects_an_accelerated_layer_whose_term_does_not_decrease() {
    let (game, certificate, layers, accelerated) = countdown_certificate();
    let model = countdown();
    let with = |bound: &str, system: &str, environment: &str| {
        let mut changed = accelerated.clone();
        let scope = psg::check::ModelScope::new(&model).expect("the model checks");
        changed[0].bound = scope.formula(bound).unwrap_or_else(|d| panic!("{bound}: {d:?}"));
        changed[0].system_decrease = system.to_string();
        changed[0].environment_decrease = environment.to_string();
        certificate.clone().with_reach(Reach::Ranking { layers: layers.clone(), accelerated: changed })
    };
    let bound = game.show(&accelerated[0].bound).to_string();
    // The same bound passes; a constant term never decreases.
    assert!(check(&game, &with(&bound, "0", "1"), None).is_ok());
    let rejection = check(&game, &with("x - x >= 0", "0", "1"), None).expect_err("x - x does not decrease");
    assert!(matches!(rejection.obligation(), Obligation::RankDecreases { .. }), "{rejection}");
    // A term that increases.
    let rejection = check(&game, &with("-x >= -1000000", "0", "1"), None).expect_err("-x increases");
    assert!(
        matches!(rejection.obligation(), Obligation::RankDecreases { .. } | Obligation::RankBounded { .. }),
        "{rejection}"
    );
    // A decrease the moves do not make: the environment may lower x by 1 only.
    let rejection = check(&game, &with(&bound, "0", "2"), None).expect_err("x falls by 1, not 2");
    assert!(matches!(rejection.obligation(), Obligation::RankDecreases { .. }), "{rejection}");
    // The system's move does not lower x at all.
    let rejection = check(&game, &with(&bound, "1", "0"), None).expect_err("the system's move keeps x");
    assert!(matches!(rejection.obligation(), Obligation::RankDecreases { .. }), "{rejection}");
    // A bound that does not hold where the layer adds states.
    let rejection = check(&game, &with("x >= 1000", "0", "1"), None).expect_err("x is unbounded above");
    assert!(matches!(rejection.obligation(), Obligation::RankBounded { .. }), "{rejection}");
    // No decrease at all, a negative one, or one that is not a number, is not a ranking.
    for (system, environment) in [("0", "0"), ("-1", "2"), ("one", "1")] {
        let rejection = check(&game, &with(&bound, system, environment), None).expect_err("not well-formed");
        assert!(matches!(rejection.obligation(), Obligation::WellFormed), "{system}, {environment}: {rejection}");
    }
    // A term that reads the turn: its successor's value would be read with the
    // state's turn, so it is refused.
    let rejection =
        check(&game, &with("(if turn == system then x else x + 1) >= 0", "0", "1"), None).expect_err("reads turn");
    assert!(matches!(rejection.obligation(), Obligation::WellFormed), "{rejection}");
    // A bound that is not a comparison, or a layer that does not exist.
    let rejection = check(&game, &with("x >= 3 && x >= 2", "0", "1"), None).expect_err("not a comparison");
    assert!(matches!(rejection.obligation(), Obligation::WellFormed), "{rejection}");
    let mut beyond = accelerated.clone();
    beyond[0].layer = layers.len();
    let broken = certificate.clone().with_reach(Reach::Ranking { layers: layers.clone(), accelerated: beyond });
    let rejection = check(&game, &broken, None).expect_err("no such layer");
    assert!(matches!(rejection.obligation(), Obligation::WellFormed), "{rejection}");
}

#[test]
fn a_growing_attractor_whose_lemma_fails_is_not_accelerated() {
    // From x >= 20 the environment may push x up instead: the layers grow as in the
    // countdown up to x <= 19 and stop, and a lemma over all x >= 0 must fail there.
    let source = countdown().replace(
        "when u == down && x > 0:  x' <= x - 1 && x' >= 0",
        "when u == down && x > 0:  x' <= x - 1 && x' >= 0 || x >= 20 && x' == x + 1",
    );
    assert_ne!(source, countdown(), "the environment's branch is in the example");
    let (verdict, engine) = solved(&source);
    assert_eq!(verdict, "unrealizable", "x = 20 never reaches 0");
    assert!(matches!(&engine.certificate.as_ref().and_then(|c| c.reach.clone()), Some(Reach::Trap { .. })));
    // From x <= 19 only, it is won, with acceleration or without.
    let (verdict, _) = solved(&source.replace("init x >= 0", "init x >= 0 && x <= 19"));
    assert_eq!(verdict, "realizable");
}

#[test]
fn verbose_rounds_of_a_reach_game_say_they_grow_the_attractor_and_count_its_atoms() {
    let path = super::write_temp_model("reach", "dock.psg", &rail("eventually x == 6"));
    let output = super::psg(&["solve", "-v", "--engine", "symbolic", &path.to_string_lossy()]);
    let stdout = super::text(&output.stdout);
    assert!(output.status.success(), "{stdout}");
    // A round of the fixpoint is not an iteration of abstraction refinement.
    assert!(stdout.contains("round 1: regions of ") && !stdout.contains("iteration 1:"), "{stdout}");
    // The safety region first, then the attractor's layers, each with its own atoms
    // (they were counted as the safety region's, which a goal round leaves as it is).
    assert!(stdout.contains("round 1: the environment's safe region and the system's next region computed"));
    let goal_rounds: Vec<&str> =
        stdout.lines().filter(|line| line.contains("the next layers of the system's attractor to the goal")).collect();
    assert!(!goal_rounds.is_empty(), "{stdout}");
    assert!(goal_rounds.iter().all(|line| !line.contains("(0 atoms in all")), "{stdout}");
}
