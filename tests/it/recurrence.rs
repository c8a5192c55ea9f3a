//! Büchi (`always eventually φ`) and co-Büchi (`eventually always φ`) objectives beside
//! any `always not ψ` (issue 27): the language, the two lowerings, and that no engine
//! or checker gives a verdict on such a game that it cannot prove.

use std::time::Duration;

use psg::certify::{check, compare_lowerings, lower_certificate, Certificate, Controller, Evidence, Obligation, Reach};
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
        // (Solved as its sensors say: x starts known and only the system moves it, so
        // `Engine::new` would reckon it.)
        let hidden = rail(goal).replace("observe x always", "observe x never");
        let mut engine = Engine::plain(game(&hidden), limits());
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

/// The lamp of the explicit solver's tests: the system may switch it on only while it
/// is off; while the system waits the environment sets it to `OFF` (`p' || !p'`: as it
/// likes; `p' == p`: it stays). `GOAL` is the goal line.
fn lamp(off: &str, goal: &str) -> String {
    format!(
        "game lamp\nenum Act {{ on, wait }}\ninput p: bool\noutput u: Act\nobserve p always\ninit !p && u == wait\n\
         system {{\n  allow u == on when !p\n}}\nenvironment {{\n  when u == on: p'\n  when u == wait: {off}\n}}\n{goal}\n"
    )
}

/// Solves with the engine `auto` picks (the symbolic one), returning the verdict's name.
fn solved(source: &str) -> (&'static str, Engine) {
    let mut engine = Engine::new(game(source), limits());
    assert_eq!(engine.choose(EngineChoice::Auto), Ok(Method::Symbolic));
    let verdict = engine.run();
    (verdict.name(), engine)
}

#[test]
fn the_symbolic_engine_decides_recurrence_and_persistence_with_checked_certificates() {
    let free = "p' || !p'";
    // The lamp is lit again after every time it goes out, but never for good.
    let (verdict, engine) = solved(&lamp(free, "always eventually p"));
    assert_eq!(verdict, "realizable");
    let certificate = engine.certificate.as_ref().expect("a certificate");
    assert!(matches!(&certificate.reach, Some(Reach::Recurrence { layers }) if !layers.is_empty()), "{certificate:?}");
    let (verdict, engine) = solved(&lamp(free, "eventually always p"));
    assert_eq!(verdict, "unrealizable");
    assert!(matches!(engine.certificate.as_ref().and_then(|c| c.reach.as_ref()), Some(Reach::Departure { .. })));
    // With the environment unable to switch it off, it stays lit.
    let (verdict, engine) = solved(&lamp("p' == p", "eventually always p"));
    assert_eq!(verdict, "realizable");
    assert!(matches!(engine.certificate.as_ref().and_then(|c| c.reach.as_ref()), Some(Reach::Persistence { .. })));
    // Never switched on: no recurrence either, refuted by the environment's levels.
    let never = lamp(free, "always eventually p").replace("when !p", "when false");
    let (verdict, engine) = solved(&never);
    assert_eq!(verdict, "unrealizable");
    assert!(matches!(engine.certificate.as_ref().and_then(|c| c.reach.as_ref()), Some(Reach::Avoidance { .. })));
    // The rail: patrolling x == 6 is parking there; the safety part lost is the losing
    // tree as for safety.
    assert_eq!(solved(&rail("always eventually x == 6")).0, "realizable");
    assert_eq!(solved(&rail("eventually always x >= 5 && x <= 7")).0, "realizable");
    let walled = rail("always eventually x == 6").replace("always not x == 0", "always not x == 0 || x == 4");
    assert_eq!(solved(&walled).0, "unrealizable");
}

fn certificate_of(source: &str) -> (Game, Certificate<Formula>) {
    let (_, engine) = solved(source);
    let certificate = engine.certificate.clone().expect("a certificate");
    (engine.game, certificate)
}

#[test]
fn the_checker_rejects_recurrence_layers_that_do_not_lead_back_to_the_goal() {
    let (game, certificate) = certificate_of(&rail("always eventually x == 6"));
    let Some(Reach::Recurrence { layers }) = certificate.reach.clone() else { panic!("no layers") };
    assert!(layers.len() > 3, "{layers:?}");
    check(&game, &certificate, None).unwrap_or_else(|rejection| panic!("{rejection}"));
    // The first and the last layer only: from x = 2 no move reaches the goal at once.
    let skipping = vec![layers[0].clone(), layers[layers.len() - 1].clone()];
    let broken = certificate.clone().with_reach(Reach::Recurrence { layers: skipping });
    let rejection = check(&game, &broken, None).expect_err("layer 1 does not lead into layer 0");
    assert!(matches!(rejection.obligation(), Obligation::Recurs { layer: 1 }), "{rejection}");
    // A first layer with a state outside the goal (x == 5) that cannot stay there.
    let mut wrong_goal = layers.clone();
    wrong_goal[0] = Formula::or([layers[0].clone(), game_formula(&game, "x == 5 && turn == system")]);
    let broken = certificate.clone().with_reach(Reach::Recurrence { layers: wrong_goal });
    let rejection = check(&game, &broken, None).expect_err("x = 5 is no goal state");
    assert!(matches!(rejection.obligation(), Obligation::Recurs { layer: 0 }), "{rejection}");
    // A goal layer that escapes the controller's invariant W: the unsafe x == 0.
    let mut escaping = layers.clone();
    escaping[0] = Formula::or([layers[0].clone(), game_formula(&game, "x == 0")]);
    let broken = certificate.clone().with_reach(Reach::Recurrence { layers: escaping });
    let rejection = check(&game, &broken, None).expect_err("x = 0 is outside W");
    assert!(matches!(rejection.obligation(), Obligation::RankInside { layer: 0 }), "{rejection}");
    // Layers that stop short of the initial states (the goal layer alone).
    let short = layers[..1].to_vec();
    let broken = certificate.clone().with_reach(Reach::Recurrence { layers: short });
    let rejection = check(&game, &broken, None).expect_err("x = 2 is not ranked");
    assert!(matches!(rejection.obligation(), Obligation::RankInitial), "{rejection}");
    // A reach ranking is no recurrence, nor persistence levels.
    let broken = certificate.clone().with_reach(Reach::Ranking { layers: layers.clone(), accelerated: Vec::new() });
    assert!(matches!(check(&game, &broken, None).map_err(|r| r.obligation().clone()), Err(Obligation::WellFormed)));
    let broken = certificate.with_reach(Reach::Persistence { levels: layers });
    assert!(matches!(check(&game, &broken, None).map_err(|r| r.obligation().clone()), Err(Obligation::WellFormed)));
}

/// A formula of `game`'s model, lowered as a certificate's formulas are.
fn game_formula(game: &Game, formula: &str) -> Formula {
    let source = rail("");
    let written =
        Certificate::new(game, Evidence::Realizable { controller: Controller { initial: vec![], states: vec![] } })
            .with_reach(Reach::Ranking { layers: vec![formula.to_string()], accelerated: Vec::new() });
    let lowered = lower_certificate(&source, &written).unwrap_or_else(|error| panic!("{error:?}"));
    match lowered.reach {
        Some(Reach::Ranking { mut layers, .. }) => layers.remove(0),
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_checker_rejects_persistence_levels_that_leave_the_goal() {
    let source = rail("eventually always x >= 5 && x <= 7");
    let (game, certificate) = certificate_of(&source);
    let Some(Reach::Persistence { levels }) = certificate.reach.clone() else { panic!("no levels") };
    assert!(levels.len() > 2, "{levels:?}");
    check(&game, &certificate, None).unwrap_or_else(|rejection| panic!("{rejection}"));
    // Without the first level (the states that stay in the band), the next one must
    // now stay in the goal on its own level or fall into nothing.
    let broken = certificate.clone().with_reach(Reach::Persistence { levels: levels[1..].to_vec() });
    let rejection = check(&game, &broken, None).expect_err("level 1 needs level 0");
    assert!(matches!(rejection.obligation(), Obligation::Persists { level: 0 }), "{rejection}");
    // A first level that takes in x == 8 after `right`: that environment state has no
    // move, a dead end the environment loses, so it is fine; x == 4 is not.
    let mut wider = levels.clone();
    wider[0] = Formula::or([levels[0].clone(), game_formula(&game, "x == 4")]);
    let broken = certificate.with_reach(Reach::Persistence { levels: wider });
    let rejection = check(&game, &broken, None).expect_err("x = 4 is outside the band");
    assert!(matches!(rejection.obligation(), Obligation::Persists { level: 0 }), "{rejection}");
}

#[test]
fn the_checker_rejects_environment_sets_the_system_can_leave() {
    let free = "p' || !p'";
    // The never-lit lamp's refutation, against the lamp the system may switch on.
    let (never, refutation) = certificate_of(&lamp(free, "always eventually p").replace("when !p", "when false"));
    check(&never, &refutation, None).unwrap_or_else(|rejection| panic!("{rejection}"));
    let switchable = game(&lamp(free, "always eventually p"));
    let rejection = check(&switchable, &refutation, None).expect_err("the system switches it on");
    assert!(matches!(rejection.obligation(), Obligation::EnvironmentKeeps { .. }), "{rejection}");
    // The flickering lamp's refutation of persistence, against the lamp that stays lit.
    let (flicker, refutation) = certificate_of(&lamp(free, "eventually always p"));
    check(&flicker, &refutation, None).unwrap_or_else(|rejection| panic!("{rejection}"));
    let kept = game(&lamp("p' == p", "eventually always p"));
    let rejection = check(&kept, &refutation, None).expect_err("the environment cannot switch it off");
    assert!(matches!(rejection.obligation(), Obligation::EnvironmentKeeps { .. }), "{rejection}");
    // Sets without an initial state refute nothing.
    let Some(Reach::Departure { unsafe_layers, .. }) = refutation.reach.clone() else { panic!("no layers") };
    let empty = refutation.with_reach(Reach::Departure { unsafe_layers, layers: vec![] });
    let rejection = check(&flicker, &empty, None).expect_err("no initial state");
    assert!(matches!(rejection.obligation(), Obligation::EnvironmentInitial), "{rejection}");
}

#[test]
fn a_saved_recurrence_certificate_is_checked_again_and_its_obligations_are_smt_lib() {
    let path = crate::write_temp_model("recurrence", "lamp.psg", &lamp("p' || !p'", "always eventually p"));
    let model = path.display().to_string();
    let certificate = path.with_extension("json").display().to_string();
    let solved = crate::psg(&["solve", &model, "--certificate", &certificate]);
    assert_eq!(solved.status.code(), Some(0), "{}", crate::text(&solved.stdout));
    let written = std::fs::read_to_string(&certificate).expect("written");
    assert!(written.contains("\"recurrence\""), "{written}");
    assert_eq!(crate::psg(&["certify", &model, &certificate]).status.code(), Some(0));
    // The same certificate against the co-Büchi model.
    let other = crate::write_temp_model("recurrence", "lamp_co.psg", &lamp("p' || !p'", "eventually always p"));
    let output = crate::psg(&["certify", &other.display().to_string(), &certificate]);
    assert_ne!(output.status.code(), Some(0), "{}", crate::text(&output.stdout));
    // The system's obligations are quantifier-free queries, written as SMT-LIB too.
    let (game, certificate) = certificate_of(&lamp("p' || !p'", "always eventually p"));
    let queries = psg::certify::queries(&game, &certificate).expect("queries");
    assert!(queries.iter().any(|query| matches!(query.obligation, Obligation::Recurs { .. })));
}

#[test]
fn a_recurrence_model_without_initial_states_is_realizable_vacuously() {
    let source = rail("always eventually x == 6").replace("init x == 2 && u == stay", "init x == 2 && x == 3");
    let (verdict, engine) = solved(&source);
    assert_eq!(verdict, "realizable");
    assert!(engine.vacuous);
}

#[test]
fn the_patrol_and_settle_examples_and_their_variants_get_the_verdicts_their_headers_say() {
    let read = |name: &str| std::fs::read_to_string(crate::root().join(name)).expect("the example");
    let patrol = read("examples/patrol.psg");
    let (verdict, engine) = solved(&patrol);
    assert_eq!(verdict, "realizable");
    assert!(matches!(engine.certificate.as_ref().and_then(|c| c.reach.as_ref()), Some(Reach::Recurrence { .. })));
    let gusty = patrol.replace("(x' == x - 1 || x' == x - 2)", "(x' == x - 1 || x' == x - 2 || x' == x - 3)");
    assert_ne!(gusty, patrol);
    let (verdict, engine) = solved(&gusty);
    assert_eq!(verdict, "unrealizable");
    assert!(matches!(engine.certificate.as_ref().and_then(|c| c.reach.as_ref()), Some(Reach::Avoidance { .. })));
    let settle = read("examples/settle.psg");
    let (verdict, engine) = solved(&settle);
    assert_eq!(verdict, "realizable");
    assert!(matches!(engine.certificate.as_ref().and_then(|c| c.reach.as_ref()), Some(Reach::Persistence { .. })));
    let drafty = settle.replace("|| !door && door'", "|| door'");
    assert_ne!(drafty, settle);
    let (verdict, engine) = solved(&drafty);
    assert_eq!(verdict, "unrealizable");
    assert!(matches!(engine.certificate.as_ref().and_then(|c| c.reach.as_ref()), Some(Reach::Departure { .. })));
}

// A persistence goal no closed region of the goal with a ranking into it proves: at
// `a` the environment may stay forever or step once to `b`, outside the goal, from
// where the system's `go` leads to `c` for good. `a` can be left, so it is in no
// closed goal region, and kept, so it is in no ranking into one; the nested fixpoint
// puts it on the level above `b`. REALIZABLE, as the explicit solver says too.
#[test]
fn persistence_levels_prove_a_goal_the_play_may_leave_once() {
    let source = "game once\nenum S { a, b, c }\nenum Act { go, idle }\ninput s: S\noutput u: Act\nobserve s always\n\
                  init s == a && u == idle\nenvironment {\n  when u == go: s == a && (s' == a || s' == b) || s == b && s' == c || s == c && s' == c\n\
                  \x20 when u == idle: s == a && (s' == a || s' == b) || s == b && s' == b || s == c && s' == c\n}\n\
                  eventually always s != b\n";
    let (verdict, engine) = solved(source);
    assert_eq!(verdict, "realizable");
    let Some(Reach::Persistence { levels }) = engine.certificate.as_ref().and_then(|c| c.reach.clone()) else {
        panic!("no levels")
    };
    assert!(levels.len() >= 3, "{levels:?}");
    let explicit = psg::explicit::solve(&game(source), psg::explicit::Limits::default()).expect("finite");
    assert_eq!(explicit.verdict, psg::explicit::Verdict::Realizable);
    // The first level alone (what stays in the goal for good) misses `a`.
    let (game, certificate) = certificate_of(source);
    let broken = certificate.with_reach(Reach::Persistence { levels: levels[..1].to_vec() });
    let rejection = check(&game, &broken, None).expect_err("a is not on the first level");
    assert!(matches!(rejection.obligation(), Obligation::RankInitial), "{rejection}");
}

#[test]
fn psg_simulate_says_it_runs_the_safety_controller_of_a_recurrence_game() {
    // The certificate's controller keeps the play in W; the layers' strategy that
    // recharges is not what it runs, and the output says so instead of counting visits.
    let output = crate::psg(&["simulate", "examples/patrol.psg", "--steps", "4"]);
    assert_eq!(output.status.code(), Some(0), "{}", crate::text(&output.stderr));
    let text = crate::text(&output.stdout);
    assert!(text.contains("which meets the Büchi goal, is not simulated"), "{text}");
}
