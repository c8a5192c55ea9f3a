//! Reach-avoid (`eventually φ`) under partial information, decided by abstraction
//! refinement (issue 27): a realizable verdict's certificate is the controller with a
//! rank per memory state, checked from the model alone and rejected when corrupted;
//! an environment win is a tree of lassos that ends inconclusive (`lasso-unconfirmed`)
//! when its loops are feasible, never a guessed unrealizable.

use std::time::Duration;

use psg::certify::{check, Certificate, Evidence, Obligation, Reach};
use psg::check::check_source;
use psg::engine::{Engine, EngineChoice, Limits, Method, Verdict};
use psg::ir::{Formula, Game};

use super::{psg, root, text, write_temp_model};

fn game(source: &str) -> Game {
    check_source(source).1.game.unwrap_or_else(|| panic!("does not check:\n{source}"))
}

fn limits() -> Limits {
    Limits { max_iterations: 60, timeout: Some(Duration::from_secs(120)), max_states: 100_000 }
}

fn example() -> String {
    std::fs::read_to_string(root().join("examples/reach_hidden.psg")).expect("the example")
}

/// The example solved by the engine `auto` picks (abstraction refinement: x is hidden
/// far from the dock), with its certificate and memory ranks.
fn solved_example() -> (Game, Certificate<Formula>, Vec<Option<usize>>) {
    let mut engine = Engine::new(game(&example()), limits());
    assert_eq!(engine.choose(EngineChoice::Auto), Ok(Method::Cegar));
    let verdict = engine.run();
    assert!(matches!(verdict, Verdict::Realizable), "{verdict:?}");
    let certificate = engine.certificate.clone().expect("a certificate");
    let Some(Reach::MemoryRanks { ranks }) = certificate.reach.clone() else {
        panic!("no memory ranks: {:?}", certificate.reach)
    };
    (engine.game, certificate, ranks)
}

#[test]
fn the_hidden_dock_is_reached_with_a_ranked_controller_the_checker_accepts() {
    let (game, certificate, ranks) = solved_example();
    let accepted = check(&game, &certificate, None).unwrap_or_else(|rejection| panic!("{rejection}"));
    assert!(!accepted.vacuous);
    // Some memory state is past the goal or in it, and the initial one has the most.
    assert!(ranks.contains(&Some(0)), "{ranks:?}");
    assert!(ranks.iter().flatten().max() > Some(&4), "the dock is five cells away: {ranks:?}");
}

/// The memory state of `ranks` with the highest rank, and one of its successors.
fn highest(certificate: &Certificate<Formula>, ranks: &[Option<usize>]) -> (usize, usize) {
    let Evidence::Realizable { controller } = &certificate.evidence else { panic!("no controller") };
    let (state, _) = ranks.iter().enumerate().max_by_key(|(_, rank)| **rank).expect("a rank");
    (state, controller.states[state].successors[0].state)
}

#[test]
fn the_checker_rejects_a_rank_that_does_not_fall_and_a_rank_0_state_outside_the_goal() {
    let (game, certificate, ranks) = solved_example();
    let with = |ranks: Vec<Option<usize>>| certificate.clone().with_reach(Reach::MemoryRanks { ranks });
    // The successor of the highest state gets its rank: no longer below it.
    let (state, successor) = highest(&certificate, &ranks);
    let mut flat = ranks.clone();
    flat[successor] = flat[state];
    let rejection = check(&game, &with(flat), None).expect_err("the rank does not fall");
    assert!(
        matches!(rejection.obligation(), Obligation::MemoryRankFalls { state: s, .. } if *s == state),
        "{rejection}"
    );
    // A memory state far from the dock claimed to be in the goal.
    let mut early = ranks.clone();
    early[state] = Some(0);
    let rejection = check(&game, &with(early), None).expect_err("x = 2 is not the dock");
    assert!(matches!(rejection.obligation(), Obligation::MemoryRankGoal { state: s } if *s == state), "{rejection}");
    assert!(rejection.to_string().contains("x = "), "a state is named: {rejection}");
    // The initial memory state without a rank.
    let Evidence::Realizable { controller } = &certificate.evidence else { panic!("no controller") };
    let mut unranked = ranks.clone();
    unranked[controller.initial[0].state] = None;
    let rejection = check(&game, &with(unranked), None).expect_err("the start must be ranked");
    assert!(matches!(rejection.obligation(), Obligation::MemoryRankInitial { edge: 0 }), "{rejection}");
    // One rank short, and no ranks at all (a safety controller).
    let rejection = check(&game, &with(ranks[1..].to_vec()), None).expect_err("a rank per memory state");
    assert!(matches!(rejection.obligation(), Obligation::WellFormed), "{rejection}");
    let mut safety_only = certificate.clone();
    safety_only.reach = None;
    assert!(check(&game, &safety_only, None).is_err());
    // The ranks as found are accepted: the corruptions above are what was rejected.
    assert!(check(&game, &with(ranks), None).is_ok());
}

#[test]
fn a_saved_ranked_certificate_is_checked_again_and_written_as_smt_lib() {
    let dir = std::env::temp_dir().join(format!("psg-lasso-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    let (certificate, smt) = (dir.join("dock.json"), dir.join("smt"));
    let (path, smt_path) = (certificate.display().to_string(), smt.display().to_string());
    let solved =
        psg(&["solve", "examples/reach_hidden.psg", "--json", "--certificate", &path, "--certificate-smt", &smt_path]);
    let report: serde_json::Value = serde_json::from_slice(&solved.stdout).expect("JSON");
    assert_eq!(
        (report["verdict"].as_str(), report["engine"].as_str()),
        (Some("realizable"), Some("cegar")),
        "{report:#}"
    );
    let written = std::fs::read_to_string(&certificate).expect("written");
    assert!(written.contains("\"memory_ranks\""), "{written}");
    let certified = psg(&["certify", "examples/reach_hidden.psg", &path]);
    assert_eq!(certified.status.code(), Some(0), "{}", text(&certified.stdout));
    let files: Vec<String> = std::fs::read_dir(&smt)
        .expect("SMT-LIB files")
        .filter_map(|entry| entry.ok().map(|entry| entry.file_name().to_string_lossy().into_owned()))
        .collect();
    assert!(files.iter().any(|name| name.contains("of-rank-0-in-the-goal")), "{files:?}");
    // Against the dock moved one cell, the ranks' rank-0 states are outside the goal.
    let moved = write_temp_model("lasso", "moved.psg", &example().replace("eventually x == 7", "eventually x == 6"));
    let output = psg(&["certify", &moved.display().to_string(), &path]);
    assert_ne!(output.status.code(), Some(0), "{}", text(&output.stdout));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The example with gusts that may hold the robot forever (`g` no longer bounds them):
/// the environment keeps it from the dock, but only by going round a loop.
fn windy() -> String {
    example().replace("x' == x + 1 && !g' || !g && x' == x && g'", "x' == x + 1 && !g' || x' == x && g'")
}

#[test]
fn a_loop_the_abstraction_cannot_confirm_is_inconclusive_with_its_own_reason() {
    assert_ne!(windy(), example());
    let mut engine = Engine::new(game(&windy()), limits());
    match engine.run() {
        Verdict::Inconclusive(reason) => {
            assert_eq!(reason.kind(), "lasso-unconfirmed", "{reason}");
            assert!(reason.to_string().contains("loop"), "{reason}");
        }
        other => panic!("the environment's win is a loop, which nothing confirms: {other:?}"),
    }
    assert!(engine.certificate.is_none());
    // The same in the JSON report and the text.
    let model = write_temp_model("lasso", "windy.psg", &windy());
    let output = psg(&["solve", &model.display().to_string(), "--json"]);
    let report: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON");
    assert_eq!(report["reason_kind"], "lasso-unconfirmed", "{report:#}");
    let output = psg(&["solve", &model.display().to_string()]);
    let shown = text(&output.stdout);
    assert!(shown.contains("inconclusive: the environment wins the abstract reach game"), "{shown}");
    // And in the REPL.
    let mut session = psg::repl::Session::new(psg::repl::Options { base: root(), ..psg::repl::Options::default() });
    session.execute(&format!(":load {}", model.display()));
    let ran = session.execute(":run").text;
    assert!(ran.contains("inconclusive") && ran.contains("go round a loop"), "{ran}");
}

#[test]
fn a_safety_loss_inside_a_reach_game_is_a_certified_counterexample() {
    // x rises by one per environment move whatever the system does, unseen: the goal
    // x == 3 is passed, and x == 5 is unsafe. Every branch of the environment's
    // strategy ends unsafe, so the tree is the safety game's counter-strategy.
    let drift = "game drift\nenum Move { m, n }\ninput x: int[0..6]\noutput u: Move\nobserve x never\ninit x == 0\n\
                 environment { when true: x' == x + 1 }\nalways not x == 5\neventually x == 3\n";
    // (x is reckoned: known from the start and moved as the system sees. Solved as
    // written, the abstraction's tree is what this test is about.)
    let mut engine = Engine::plain(game(drift), limits());
    let verdict = engine.run();
    assert!(matches!(verdict, Verdict::Unrealizable(_)), "{verdict:?}");
    let certificate = engine.certificate.as_ref().expect("a certificate");
    assert!(certificate.reach.is_none(), "a refutation of the safety part");
    assert!(check(&engine.game, certificate, None).is_ok());
    // Reckoned, it is a full-information game, lost as well, with its certificate.
    let mut reckoned = Engine::new(game(drift), limits());
    assert!(matches!(reckoned.run(), Verdict::Unrealizable(_)));
    let certificate = reckoned.certificate.as_ref().expect("a certificate");
    assert_eq!(certificate.reckoned, ["x"]);
    assert!(check(reckoned.model(), certificate, None).is_ok());
    // A wall at 3 between the robot and the dock: the robot cannot dock. Whatever the
    // engine concludes, it is not realizable, and a refutation is certified.
    let blocked = example().replace("always not x == 0 || x == 9", "always not x == 0 || x == 9 || x == 3");
    let mut engine = Engine::new(game(&blocked), limits());
    let verdict = engine.run();
    assert!(!matches!(verdict, Verdict::Realizable), "{verdict:?}");
    if let Verdict::Unrealizable(_) = verdict {
        assert!(engine.certificate.as_ref().is_some_and(|c| check(engine.model(), c, None).is_ok()));
    }
}

/// A robot between walls at 0 and 6 that the environment may push by one cell when it
/// waits (and may hold when it moves), blind to its position: it must stay off the
/// walls until the clock `t` reaches 4, and after. Blind it loses the safety part;
/// with every input observed it wins.
const PUSHED: &str =
    "game pushed\nenum Move { left, right, wait }\ninput x: int[0..6]\ninput t: int[0..4]\noutput u: Move\n\
    observe x never\nobserve t always\ninit x == 3 && t == 0 && u == wait\nenvironment {\n\
    \x20 when u == left: (x' == x - 1 || x' == x) && t' == (if t < 4 then t + 1 else t)\n\
    \x20 when u == right: (x' == x + 1 || x' == x) && t' == (if t < 4 then t + 1 else t)\n\
    \x20 when u == wait: (x' == x - 1 || x' == x + 1) && t' == (if t < 4 then t + 1 else t)\n}\n\
    always not x == 0 || x == 6\neventually t == 4\n";

#[test]
fn sensor_design_works_on_a_reach_game() {
    // The full-observation run is the symbolic engine's (every input observed), the
    // designed sensors are verified by abstraction refinement on the reach game.
    let model = write_temp_model("lasso", "pushed.psg", PUSHED);
    let output = psg(&["sensors", &model.display().to_string(), "--json", "--timeout", "60"]);
    let report: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON");
    assert_eq!(report["original"]["verdict"], "unrealizable", "{report:#}");
    assert_eq!(report["full_observation"]["engine"], "symbolic", "{report:#}");
    assert_eq!(report["full_observation"]["verdict"], "realizable", "{report:#}");
    assert_eq!(report["verdict"], "designed", "{report:#}");
    assert_eq!(report["verification"]["engine"], "cegar", "{report:#}");
    assert_eq!(report["verification"]["verdict"], "realizable", "{report:#}");
    assert!(report["sensors"].as_array().is_some_and(|sensors| !sensors.is_empty()), "{report:#}");
}

#[test]
fn a_loop_that_makes_progress_is_refined_away() {
    // `examples/reach_dock.psg` with abstraction refinement: the first abstractions
    // let the robot loop between the start and the dock (x <= 7 and x > 2 is one set),
    // a loop whose tree prefix is feasible. Gone round more often it is not (x rises),
    // and its node formulas split the set until the ranks reach the start.
    let source = std::fs::read_to_string(root().join("examples/reach_dock.psg")).expect("the example");
    let mut engine = Engine::new(game(&source), limits());
    assert_eq!(engine.choose(EngineChoice::Cegar), Ok(Method::Cegar));
    let verdict = engine.run();
    assert!(matches!(verdict, Verdict::Realizable), "{verdict:?}");
    assert!(engine.iterations.len() > 3, "{} iterations", engine.iterations.len());
    let certificate = engine.certificate.as_ref().expect("a certificate");
    assert!(matches!(certificate.reach, Some(Reach::MemoryRanks { .. })));
}

#[test]
fn the_ranked_controller_simulated_reaches_the_dock() {
    let output = psg(&["simulate", "examples/reach_hidden.psg", "--steps", "40"]);
    let shown = text(&output.stdout);
    assert!(shown.contains("its ranked memory states lead it to the goal"), "{shown}");
    assert!(shown.contains("x=7 "), "the robot docks within 40 steps:\n{shown}");
    assert!(shown.contains("every state safe"), "{shown}");
}

/// A robot that cannot see `x`, which the environment may hold at 0 forever whatever
/// the robot plays: the goal x == 2 is never reached, and nothing is unsafe.
const HELD: &str = "game held\nenum Move { a, b }\ninput x: int[0..2]\noutput u: Move\nobserve x never\n\
    init x == 0 && u == a\nenvironment {\n  when u == a: x' == x\n  when u == b: x' == x || x' == x + 1\n}\n\
    eventually x == 2\n";

/// The held robot's unrealizable certificate: a counter-strategy whose traces loop.
fn held_certificate() -> (Game, Certificate<Formula>, Vec<Option<usize>>) {
    let mut engine = Engine::new(game(HELD), limits());
    let verdict = engine.run();
    assert!(matches!(verdict, Verdict::Unrealizable(_)), "{verdict:?}");
    let certificate = engine.certificate.clone().expect("a certificate");
    let Some(Reach::Lasso { loops }) = certificate.reach.clone() else { panic!("no lasso: {:?}", certificate.reach) };
    (engine.game, certificate, loops)
}

#[test]
fn a_loop_whose_concrete_states_repeat_is_a_certified_unrealizable_verdict() {
    let (game, certificate, loops) = held_certificate();
    check(&game, &certificate, None).unwrap_or_else(|rejection| panic!("{rejection}"));
    assert!(loops.iter().any(Option::is_some), "{loops:?}");
    // Saved and read back as `psg certify` reads it.
    let written = psg::engine::certificate::written(&game, &certificate).to_json();
    assert!(written.contains("\"lasso\""), "{written}");
    let read = Certificate::from_json(&written).expect("the file");
    let lowered = psg::certify::lower_certificate(HELD, &read).expect("lowered");
    assert!(check(&game, &lowered, None).is_ok());
    // The text says a looping trace goes round, not that it is lost; so does a replay.
    let model = write_temp_model("lasso", "held.psg", HELD);
    let shown = text(&psg(&["solve", &model.display().to_string(), "--all-traces"]).stdout);
    assert!(shown.contains("goes round again, never in the goal"), "{shown}");
    assert!(!shown.contains("no letter is allowed"), "{shown}");
    let replayed = text(&psg(&["simulate", &model.display().to_string()]).stdout);
    assert!(replayed.contains("goes round again, never in the goal") || replayed.contains("ends lost"), "{replayed}");
    assert!(!replayed.contains("FAILURE"), "{replayed}");
}

#[test]
fn the_checker_rejects_a_loop_that_does_not_repeat_or_meets_the_goal() {
    let (game, certificate, loops) = held_certificate();
    let with = |loops: Vec<Option<usize>>| certificate.clone().with_reach(Reach::Lasso { loops });
    let (trace, position) =
        loops.iter().enumerate().find_map(|(trace, at)| at.map(|at| (trace, at))).expect("a looping trace");
    // The loop pointed one state later: the turn differs there, so it is no repeat.
    let mut shifted = loops.clone();
    shifted[trace] = Some(position + 1);
    let rejection = check(&game, &with(shifted), None).expect_err("the state does not repeat");
    assert!(matches!(rejection.obligation(), Obligation::LoopRepeats { trace: t } if *t == trace), "{rejection}");
    // Without its loop the trace must end lost, and it does not.
    let mut unlooped = loops.clone();
    unlooped[trace] = None;
    let rejection = check(&game, &with(unlooped), None).expect_err("a safe last state");
    assert!(matches!(rejection.obligation(), Obligation::TraceLost { trace: t } if *t == trace), "{rejection}");
    // The same loops against a goal they meet (x == 0 is where the robot is held).
    let other_goal = game_of_goal("x == 0");
    let rejection = check(&other_goal, &certificate, None).expect_err("the loop is in the goal");
    assert!(matches!(rejection.obligation(), Obligation::LoopAvoidsGoal { .. }), "{rejection}");
    // One entry per trace.
    let rejection = check(&game, &with(loops[1..].to_vec()), None).expect_err("an entry missing");
    assert!(matches!(rejection.obligation(), Obligation::WellFormed), "{rejection}");
    // A lasso is no SMT-LIB certificate, and the loops as found are accepted.
    assert!(psg::certify::queries(&game, &certificate).is_err());
    assert!(check(&game, &with(loops), None).is_ok());
}

fn game_of_goal(goal: &str) -> Game {
    game(&HELD.replace("eventually x == 2", &format!("eventually {goal}")))
}

/// A lasso written by hand on a robot that never sees `x` or `h`: the environment
/// holds x at 0 whatever the robot plays. Root 0 -a-> 1 -> 2 (back to 0), 0 -b-> 3 ->
/// 4, 4 -a-> 5 -> 6 (back to 0), 4 -b-> 7 -> 8 (back to 4). `h_first` is h on the
/// first trace, `h_rest` on the others: the root is a loop target, so they must agree.
fn tiny_lasso(h_first: bool, h_rest: bool) -> (Game, Certificate<Formula>) {
    use psg::certify::{Child, ConcreteState, CounterStrategy, Trace, TreeNode, Turn};
    let source = "game tiny\nenum Move { a, b }\ninput x: int[0..2]\ninput h: bool\noutput u: Move\n\
                  observe x never\nobserve h never\ninit x == 0 && u == a\nenvironment { when true: x' == x }\n\
                  eventually x == 2\n";
    let game = game(source);
    let state = |turn: Turn, h: bool, u: &str| ConcreteState {
        turn,
        values: [("x", "0".to_string()), ("h", h.to_string()), ("u", u.to_string())]
            .into_iter()
            .map(|(name, value)| (name.to_string(), value))
            .collect(),
    };
    let child = |letter: Option<&str>, node: usize| Child { letter: letter.map(str::to_string), node };
    let node = |id: usize, turn: Turn, children: Vec<Child>| TreeNode { id, turn, children };
    let (s, e) = (Turn::System, Turn::Environment);
    let nodes = vec![
        node(0, s, vec![child(Some("a"), 1), child(Some("b"), 3)]),
        node(1, e, vec![child(None, 2)]),
        node(2, s, vec![]),
        node(3, e, vec![child(None, 4)]),
        node(4, s, vec![child(Some("a"), 5), child(Some("b"), 7)]),
        node(5, e, vec![child(None, 6)]),
        node(6, s, vec![]),
        node(7, e, vec![child(None, 8)]),
        node(8, s, vec![]),
    ];
    let h = h_rest;
    let traces = vec![
        Trace {
            nodes: vec![0, 1, 2],
            states: vec![state(s, h_first, "a"), state(e, h_first, "a"), state(s, h_first, "a")],
        },
        Trace {
            nodes: vec![0, 3, 4, 5, 6],
            states: vec![state(s, h, "a"), state(e, h, "b"), state(s, h, "b"), state(e, h, "a"), state(s, h, "a")],
        },
        Trace {
            nodes: vec![0, 3, 4, 7, 8],
            states: vec![state(s, h, "a"), state(e, h, "b"), state(s, h, "b"), state(e, h, "b"), state(s, h, "b")],
        },
    ];
    let certificate = Certificate::new(
        &game,
        Evidence::Unrealizable { counter_strategy: Some(CounterStrategy { nodes, traces }), knowledge_strategy: None },
    )
    .with_reach(Reach::Lasso { loops: vec![Some(0), Some(0), Some(2)] });
    (game, certificate)
}

#[test]
fn the_checker_rejects_a_loop_target_whose_traces_have_different_states() {
    let (game, certificate) = tiny_lasso(false, false);
    check(&game, &certificate, None).unwrap_or_else(|rejection| panic!("{rejection}"));
    // h is hidden, so every node still shows one observation, and each trace alone is
    // a run that loops; but the root, where two loops return, has two states.
    let (game, certificate) = tiny_lasso(false, true);
    let rejection = check(&game, &certificate, None).expect_err("two states at the root");
    assert!(matches!(rejection.obligation(), Obligation::LoopTargetShared { node: 0 }), "{rejection}");
}
