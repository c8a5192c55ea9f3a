//! End-to-end tests of `psg solve`: verdicts and their exit codes, the JSON report, the
//! controller file (`--strategy`) and the Graphviz files (`--dot`).

use std::collections::BTreeSet;
use std::path::PathBuf;

use serde_json::Value;

use std::process::Output;

use super::{psg, text, BLIND};

/// A fresh, empty scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("psg-solve-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|error| panic!("cannot create {}: {error}", dir.display()));
    dir
}

/// Writes the blind model into `dir` and returns its path as a string.
fn blind_model(dir: &std::path::Path) -> String {
    let path = dir.join("blind.psg");
    std::fs::write(&path, BLIND).unwrap_or_else(|error| panic!("cannot write {}: {error}", path.display()));
    path.to_string_lossy().into_owned()
}

fn json_of(output: &Output) -> Value {
    let stdout = text(&output.stdout);
    serde_json::from_str(&stdout).unwrap_or_else(|error| panic!("{error}: {stdout}\n{}", text(&output.stderr)))
}

fn read_json(path: &std::path::Path) -> Value {
    let contents = std::fs::read_to_string(path).unwrap_or_else(|error| panic!("{}: {error}", path.display()));
    serde_json::from_str(&contents).unwrap_or_else(|error| panic!("{error}: {contents}"))
}

#[test]
fn example2_is_realizable_and_starts_from_the_nine_initial_predicates() {
    let output = psg(&["solve", "--json", "examples/paper/example2.psg"]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let report = json_of(&output);
    assert_eq!(report["verdict"], "realizable");
    assert_eq!(report["iterations_report"][0]["predicates"], 9, "{report:#}");
    assert_eq!(report["iterations_report"][0]["winner"], "environment");
    let predicates: Vec<&str> =
        report["predicates"].as_array().map(|a| a.iter().filter_map(Value::as_str).collect()).unwrap_or_default();
    assert!(predicates.len() > 9, "refinement should have added predicates: {predicates:?}");
    let initial = &predicates[..9];
    for required in ["u == right", "u == left", "u == up", "u == down", "turn == system"] {
        assert!(initial.contains(&required), "{required} is not among the initial predicates {initial:?}");
    }
    // The four walls, in whatever orientation the normal form chose.
    for (var, bound) in [("x", "9"), ("y", "4"), ("x", "-1"), ("y", "-4")] {
        let found = initial.iter().any(|p| {
            let tokens: Vec<&str> = p.split_whitespace().collect();
            tokens.contains(&var) && tokens.contains(&bound)
        });
        assert!(found, "no initial predicate compares {var} with {bound}: {initial:?}");
    }
    // Every iteration is reported, and the added predicates are the tail of the list.
    let iterations = report["iterations_report"].as_array().cloned().unwrap_or_default();
    assert_eq!(iterations.len() as u64, report["iterations"].as_u64().unwrap_or(0));
    let added: Vec<&str> = iterations
        .iter()
        .flat_map(|i| i["added"].as_array().cloned().unwrap_or_default())
        .filter_map(|p| p.as_str().map(str::to_string))
        .map(|p| predicates.iter().copied().find(|q| *q == p).unwrap_or_else(|| panic!("{p} not in {predicates:?}")))
        .collect();
    assert_eq!(added, predicates[9..].to_vec());
    assert_eq!(iterations[0]["refinement"], "precondition");
    assert!(iterations[0]["costs"]["abstraction"]["solver_calls"].as_u64().unwrap_or(0) > 0);
    assert_eq!(iterations.last().map(|i| i["verdict"].clone()), Some(Value::from("realizable")));
}

/// Issue 26: over `int`, the gap after the system's move (`x1 - (x0 + 1) < 2`) and the
/// sensor range (`x1 - x0 <= 2`) are one predicate, printed in one normal form; the
/// four such pairs of the evasion model were eight predicates.
#[test]
fn atoms_with_one_meaning_over_integers_are_one_predicate_in_normal_form() {
    let output = psg(&["solve", "--json", "examples/benchmarks/partial/neider-evasion-gap.psg"]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let report = json_of(&output);
    assert_eq!(report["verdict"], "realizable");
    let predicates: Vec<&str> =
        report["predicates"].as_array().map(|a| a.iter().filter_map(Value::as_str).collect()).unwrap_or_default();
    for difference in ["x0 - x1", "y0 - y1"] {
        for bound in ["-3", "-2", "-1", "0", "1", "2"] {
            let normal = format!("{difference} <= {bound}");
            let count = predicates.iter().filter(|p| **p == normal).count();
            assert_eq!(count, 1, "{normal} in {predicates:?}");
        }
    }
    // Every variable is an integer: no strict bound is left, and each predicate over
    // the positions reads as `x0 - x1 ⋈ c` (first coefficient positive, constant right).
    assert!(predicates.iter().all(|p| !p.contains(" < ") && !p.contains(" > ")), "{predicates:?}");
    let positions: Vec<&&str> = predicates.iter().filter(|p| p.contains('0')).collect();
    assert!(positions.iter().all(|p| p.starts_with("x0 - x1 <= ") || p.starts_with("y0 - y1 <= ")), "{positions:?}");
    assert_eq!(predicates.len(), 19, "{predicates:?}");
}

#[test]
fn example2_text_lists_the_predicates_with_their_origins() {
    let output = psg(&["solve", "-v", "examples/paper/example2.psg"]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let stdout = text(&output.stdout);
    assert!(stdout.contains("iteration 1: 9 predicates"), "{stdout}");
    assert!(stdout.contains("examples/paper/example2.psg: realizable"), "{stdout}");
    assert!(stdout.contains("     1. "), "{stdout}");
    assert!(stdout.contains("   (initial)"), "{stdout}");
    assert!(stdout.contains("(precondition at iteration 1 node "), "{stdout}");
}

#[test]
fn a_blind_robot_is_unrealizable_with_a_witness() {
    let dir = scratch("blind");
    let model = blind_model(&dir);
    let output = psg(&["solve", "--json", &model]);
    assert_eq!(output.status.code(), Some(10), "{}\n{}", text(&output.stdout), text(&output.stderr));
    let report = json_of(&output);
    assert_eq!(report["verdict"], "unrealizable");
    let traces = report["witness"]["traces"].as_array().cloned().unwrap_or_default();
    assert!(!traces.is_empty(), "{report:#}");
    for trace in &traces {
        let states = trace.as_array().cloned().unwrap_or_default();
        assert_eq!(states.first().map(|s| s["values"]["x"].clone()), Some(Value::from("4")), "{trace}");
        // Every trace ends on a wall.
        let last = states.last().and_then(|s| s["values"]["x"].as_str()).unwrap_or_default().to_string();
        assert!(last == "7" || last == "1" || last.parse::<f64>().is_ok_and(|x| !(1.0 < x && x < 7.0)), "{trace}");
    }
    // Text output prints the counterexample too.
    let output = psg(&["solve", &model]);
    assert_eq!(output.status.code(), Some(10));
    let stdout = text(&output.stdout);
    assert!(stdout.contains("unrealizable with these sensors"), "{stdout}");
    assert!(stdout.contains("counterexample ("), "{stdout}");
}

#[test]
fn the_blind_robot_becomes_realizable_when_it_sees_x() {
    let dir = scratch("seen");
    let path = dir.join("seen.psg");
    std::fs::write(&path, BLIND.replace("observe x never", "observe x always")).unwrap_or_default();
    let output = psg(&["solve", "--json", &path.to_string_lossy()]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stdout));
    assert_eq!(json_of(&output)["verdict"], "realizable");
}

#[test]
fn an_iteration_limit_gives_inconclusive_with_a_reason() {
    let output = psg(&["solve", "--json", "--max-iterations", "1", "examples/paper/example2.psg"]);
    assert_eq!(output.status.code(), Some(20), "{}", text(&output.stdout));
    let report = json_of(&output);
    assert_eq!(report["verdict"], "inconclusive");
    let reason = report["reason"].as_str().unwrap_or_default();
    assert!(reason.contains("iteration limit (1)"), "{reason}");
    let output = psg(&["solve", "--max-iterations", "1", "examples/paper/example2.psg"]);
    assert_eq!(output.status.code(), Some(20));
    assert!(text(&output.stdout).contains("inconclusive: the iteration limit (1) was reached"));
}

#[test]
fn strategy_writes_the_controller_as_json() {
    let dir = scratch("strategy");
    let file = dir.join("controller.json");
    let output = psg(&["solve", "examples/paper/example2.psg", "--strategy", &file.to_string_lossy()]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let controller = read_json(&file);
    assert_eq!(controller["game"], "room");
    assert_eq!(controller["predicates"][8], "turn == system");
    let sets = controller["sets"].as_array().cloned().unwrap_or_default();
    let ids: BTreeSet<u64> = sets.iter().filter_map(|s| s["id"].as_u64()).collect();
    let initial: Vec<u64> =
        controller["initial"].as_array().map(|a| a.iter().filter_map(Value::as_u64).collect()).unwrap_or_default();
    assert!(!initial.is_empty() && initial.iter().all(|id| ids.contains(id)), "{controller:#}");
    let predicate_count = controller["predicates"].as_array().map_or(0, Vec::len);
    let mut letters = BTreeSet::new();
    for set in &sets {
        let vectors = set["vectors"].as_array().cloned().unwrap_or_default();
        assert!(!vectors.is_empty(), "{set}");
        for bits in &vectors {
            let bits = bits.as_str().unwrap_or_default();
            assert_eq!(bits.len(), predicate_count, "{set}");
            assert!(bits.chars().all(|c| c == '0' || c == '1'), "{set}");
        }
        let successors = set["successors"].as_array().cloned().unwrap_or_default();
        assert!(!successors.is_empty(), "{set}");
        for successor in &successors {
            // The controller is closed: every successor is itself described.
            assert!(ids.contains(&successor["set"].as_u64().unwrap_or(u64::MAX)), "{set}");
            assert!(successor["observation"].is_object(), "{set}");
        }
        match set["player"].as_str() {
            Some("system") => {
                let letter = set["letter"].as_str().unwrap_or_default().to_string();
                assert!(["right", "left", "up", "down"].contains(&letter.as_str()), "{set}");
                assert!(ids.contains(&set["successor"].as_u64().unwrap_or(u64::MAX)), "{set}");
                letters.insert(letter);
            }
            Some("environment") => assert!(set.get("letter").is_none(), "{set}"),
            other => panic!("unexpected player {other:?} in {set}"),
        }
    }
    // The controller the paper describes: alternate right and left.
    assert!(letters.contains("right") && letters.contains("left"), "{letters:?}");
}

#[test]
fn strategy_writes_nothing_when_not_realizable() {
    let dir = scratch("no-strategy");
    let model = blind_model(&dir);
    let file = dir.join("controller.json");
    let output = psg(&["solve", &model, "--strategy", &file.to_string_lossy()]);
    assert_eq!(output.status.code(), Some(10));
    assert!(text(&output.stderr).contains("no controller written"), "{}", text(&output.stderr));
    assert!(!file.exists());
}

#[test]
fn dot_writes_the_game_and_the_counterexample_tree() {
    let dir = scratch("dot");
    let model = blind_model(&dir);
    let out = dir.join("graphs");
    let output = psg(&["solve", &model, "--dot", &out.to_string_lossy()]);
    assert_eq!(output.status.code(), Some(10), "{}", text(&output.stderr));
    let game = std::fs::read_to_string(out.join("game.dot")).unwrap_or_default();
    let tree = std::fs::read_to_string(out.join("tree.dot")).unwrap_or_default();
    assert!(game.starts_with("digraph"), "{game}");
    assert!(game.contains("color=red"), "unsafe sets are red: {game}");
    assert!(game.contains("shape=box") && game.contains("shape=ellipse"), "{game}");
    assert!(game.contains("label=\"right\""), "{game}");
    assert!(tree.starts_with("digraph"), "{tree}");
    assert!(tree.contains("unsafe"), "{tree}");
    assert!(tree.contains("label=\"ε\""), "{tree}");
    // A realizable run has no counterexample tree: only the game.
    let out = dir.join("realizable");
    let output = psg(&["solve", "examples/paper/example2.psg", "--dot", &out.to_string_lossy()]);
    assert_eq!(output.status.code(), Some(0));
    assert!(std::fs::read_to_string(out.join("game.dot")).unwrap_or_default().starts_with("digraph"));
    assert!(!out.join("tree.dot").exists());
}

#[test]
fn environment_dead_ends_are_warned_about() {
    let dir = scratch("dead-end");
    let path = dir.join("dead.psg");
    std::fs::write(&path, BLIND.replace("  when u == left:  x' == x - 1 || x' == x - 2\n", "")).unwrap_or_default();
    let output = psg(&["solve", &path.to_string_lossy()]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let stderr = text(&output.stderr);
    assert!(stderr.contains("warning: the environment has no move in 1 abstract state;"), "{stderr}");
    let report = json_of(&psg(&["solve", "--json", &path.to_string_lossy()]));
    assert_eq!(report["dead_ends"]["abstract_states"], 1);
    assert_eq!(report["dead_ends"]["verdict_rests_on_them"], true);
}

#[test]
fn solve_exit_codes_for_bad_input_and_help() {
    assert_eq!(psg(&["solve", "no/such/file.psg"]).status.code(), Some(2));
    assert_eq!(psg(&["solve", "tests/ui/E0102_undeclared_name.psg"]).status.code(), Some(1));
    let help = text(&psg(&["solve", "--help"]).stdout);
    for line in ["0  realizable", "10  unrealizable", "20  inconclusive", "1  the model has errors", "2  the file"] {
        assert!(help.contains(line), "{line:?} missing from:\n{help}");
    }
    assert!(help.contains("--strategy") && help.contains("--dot"), "{help}");
}

/// Example 2 with x hidden and imprecise moves: unrealizable only over long plays, so
/// its counterexample trees, and the simplification of their node formulas, grow
/// fast (iteration 6 alone takes minutes).
const SLOW_TO_REFUTE: &str = "\
game room
enum Move { right, left, up, down }
input x: real
input y: real
output u: Move
observe x never
observe y never
init x == 4 && y == 3 && u == right
environment {
  when u == right: x' >= x + 1.5 && x' <= x + 2.5
  when u == left:  x' <= x - 1.5 && x' >= x - 2.5
  when u == up:    y' >= y + 1 && y' <= y + 1.5
  when u == down:  y' <= y - 1 && y' >= y - 1.5
}
always not (x >= 9 || y >= 4 || x <= -1 || y <= -4)
";

#[test]
fn the_time_limit_stops_a_long_refinement_and_says_so() {
    let dir = scratch("timeout");
    let model = dir.join("slow.psg");
    std::fs::write(&model, SLOW_TO_REFUTE).expect("write the model");
    let started = std::time::Instant::now();
    // 20 s reaches iteration 6, whose refinement alone takes minutes: psg used to give
    // its simplification all the time it wanted and finish after 57 s.
    let output = psg(&["solve", "--json", "--timeout", "20", &model.to_string_lossy()]);
    let elapsed = started.elapsed();
    assert_eq!(output.status.code(), Some(20), "{}", text(&output.stderr));
    let report = json_of(&output);
    assert_eq!(report["verdict"], "inconclusive");
    assert!(report["reason"].as_str().is_some_and(|reason| reason.contains("time limit")), "{report:#}");
    assert_eq!(report["reason_kind"], serde_json::json!("time-limit"), "{report:#}");
    // What was finished is kept: the iterations before the limit and their predicates.
    assert!(report["iterations"].as_u64().is_some_and(|n| n >= 2), "{report:#}");
    assert!(report["predicates"].as_array().is_some_and(|p| p.len() > 9), "{report:#}");
    // Not a performance bound: the limit is kept within twice its length.
    assert!(elapsed < std::time::Duration::from_secs(40), "{elapsed:?}");
}

#[test]
fn whole_game_builds_the_rest_of_a_game_the_environment_wins() {
    let states = |args: &[&str]| {
        let output = psg(args);
        assert_eq!(output.status.code(), Some(10), "{}", text(&output.stderr));
        let report = json_of(&output);
        (report["abstract_states"].as_u64().unwrap_or(0), report["predicates"].clone())
    };
    let (part, part_predicates) = states(&["solve", "--json", "examples/sensors/local.psg"]);
    let (whole, whole_predicates) = states(&["solve", "--json", "--whole-game", "examples/sensors/local.psg"]);
    // The part of the game that shows the environment's win is smaller, and here it
    // leads to the same refinements; in the whole game the counterexample selection
    // (refine::select) finds a genuine tree one iteration sooner, so its predicates are
    // the first of the part's.
    assert!(0 < part && part < whole, "{part} {whole}");
    let (part_predicates, whole_predicates) = (
        part_predicates.as_array().cloned().unwrap_or_default(),
        whole_predicates.as_array().cloned().unwrap_or_default(),
    );
    assert!(
        !whole_predicates.is_empty() && part_predicates.starts_with(&whole_predicates),
        "{part_predicates:?} {whole_predicates:?}"
    );
}

#[test]
fn a_game_whose_projections_stopped_z3_gets_its_verdict() {
    let output = psg(&["solve", "tests/models/five_reals_hidden.psg"]);
    let stdout = text(&output.stdout);
    assert_eq!(output.status.code(), Some(0), "{stdout}\n{}", text(&output.stderr));
    assert!(stdout.starts_with("tests/models/five_reals_hidden.psg: realizable"), "{stdout}");
}

/// `--engine`: `auto` picks the symbolic engine for a fully observed model and says so in
/// the JSON; `cegar` on the same model agrees; `symbolic` on a model with a hidden input
/// is refused with its own code and a hint (exit 2), and `auto` falls back to cegar.
#[test]
fn engine_choice_is_reported_and_symbolic_refuses_hidden_inputs() {
    let mut verdicts = Vec::new();
    for (engine, expected) in [("auto", "symbolic"), ("symbolic", "symbolic"), ("cegar", "cegar")] {
        let output = psg(&["solve", "--json", "--engine", engine, "examples/deadline.psg"]);
        assert_eq!(output.status.code(), Some(0), "{engine}: {}", text(&output.stderr));
        let report = json_of(&output);
        assert_eq!(report["engine"], expected, "{engine}");
        verdicts.push(report["verdict"].clone());
    }
    assert!(verdicts.iter().all(|verdict| verdict == "realizable"), "{verdicts:?}");

    let output = psg(&["solve", "--engine", "symbolic", "examples/paper/example2.psg"]);
    assert_eq!(output.status.code(), Some(2));
    let said = text(&output.stderr);
    assert!(said.contains("psg::engine-not-applicable"), "{said}");
    assert!(said.contains("`y` is not"), "{said}");
    assert!(said.contains("--engine cegar"), "{said}");
    let output = psg(&["solve", "--json", "examples/paper/example2.psg"]);
    assert_eq!(json_of(&output)["engine"], "cegar");
}

/// `--seed-full-observation` starts abstraction refinement from the atoms of the winning
/// region with every input observed: band.psg is then refuted in the first iteration
/// (3 without), the verdict is the same and its certificate is checked as always; on a
/// game whose inputs are all observed it does nothing, and says so.
#[test]
fn seeding_from_full_observation_saves_iterations_and_keeps_the_verdict() {
    let plain = json_of(&psg(&["solve", "--json", "examples/sensors/band.psg"]));
    let output = psg(&["solve", "--json", "--seed-full-observation", "examples/sensors/band.psg"]);
    assert_eq!(output.status.code(), Some(10), "{}", text(&output.stderr));
    let seeded = json_of(&output);
    assert_eq!(seeded["verdict"], plain["verdict"]);
    assert_eq!(plain["iterations"], 3, "{plain}");
    assert_eq!(seeded["iterations"], 1, "{seeded}");
    let origins: Vec<String> = seeded["predicate_origins"]
        .as_array()
        .map(|origins| origins.iter().map(|origin| origin.as_str().unwrap_or_default().to_string()).collect())
        .unwrap_or_default();
    assert!(origins.iter().any(|origin| origin.starts_with("winning region with every input observed")), "{origins:?}");

    let output = psg(&["solve", "--seed-full-observation", "examples/deadline.psg"]);
    assert_eq!(output.status.code(), Some(0));
    assert!(text(&output.stderr).contains("--seed-full-observation does nothing here"), "{}", text(&output.stderr));
}

/// A hidden temperature read by an observed thermometer: refinement's thresholds of
/// the hidden `t` come with what the reading says of them (`refine::observable`),
/// and those make the model realizable in a few iterations. Without them,
/// refinement added thresholds of `t` alone and was still going after 120 s.
#[test]
fn a_hidden_value_with_an_observed_reading_is_refined_over_the_reading() {
    let output = psg(&["solve", "examples/thermostat.psg", "--max-iterations", "6", "-v"]);
    let stdout = text(&output.stdout);
    assert_eq!(output.status.code(), Some(0), "{stdout}{}", text(&output.stderr));
    assert!(stdout.contains("realizable"), "{stdout}");
    assert!(
        stdout.lines().any(|line| line.contains("tm ") && line.contains("(observable bound of a precondition")),
        "no predicate over the reading:\n{stdout}"
    );
}

/// `hint φ` starts refinement with φ's atoms, listed with origin `hint`.
#[test]
fn a_hint_line_gives_initial_predicates() {
    let source = std::fs::read_to_string(super::root().join("examples/thermostat.psg")).unwrap_or_default();
    let hinted = source.replace("always not", "hint tm <= 21 && h == on\n\nalways not");
    let dir = std::env::temp_dir().join(format!("psg-hint-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|error| panic!("{error}"));
    let file = dir.join("hinted.psg");
    std::fs::write(&file, hinted).unwrap_or_else(|error| panic!("{error}"));
    let output = psg(&["solve", &file.display().to_string(), "-v"]);
    let stdout = text(&output.stdout);
    assert_eq!(output.status.code(), Some(0), "{stdout}{}", text(&output.stderr));
    assert!(stdout.lines().any(|line| line.trim_end().ends_with("tm <= 21   (hint)")), "{stdout}");
    // `h == on` is an initial predicate already: a hint adds each meaning once.
    assert!(!stdout.lines().any(|line| line.contains("h == on   (hint)")), "{stdout}");
    let ir = text(&psg(&["ir", &file.display().to_string()]).stdout);
    assert!(ir.contains("hints:"), "psg ir does not show the hints:\n{ir}");
}

/// The `// expect:` lines of the blind robot: the verdict by the default reading and
/// by `--dead-ends system-loses`.
fn blind_robot_expects() -> (String, String) {
    let source = std::fs::read_to_string(super::root().join("examples/blind_robot.psg")).unwrap_or_default();
    let expect = |prefix: &str| {
        source
            .lines()
            .find_map(|line| line.strip_prefix(prefix))
            .map(|verdict| verdict.trim().to_string())
            .unwrap_or_else(|| panic!("examples/blind_robot.psg has no `{prefix}` line"))
    };
    (expect("// expect:"), expect("// expect (--dead-ends system-loses):"))
}

/// A blind robot that wins only by pushing against the end of its range: the verdict
/// line and the JSON say that the win rests on environment dead ends, with the state.
#[test]
fn a_realizable_verdict_that_rests_on_dead_ends_says_so() {
    let (expected, _) = blind_robot_expects();
    let output = psg(&["solve", "examples/blind_robot.psg"]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let stdout = text(&output.stdout);
    let verdict = stdout.lines().next().unwrap_or_default();
    assert!(
        verdict.contains(&format!(": {expected} (controller checked independently), by environment dead ends")),
        "{verdict}"
    );
    assert!(verdict.contains("x = 4, u = right") && verdict.contains("--dead-ends system-loses"), "{verdict}");
    let report = json_of(&psg(&["solve", "--json", "examples/blind_robot.psg"]));
    assert_eq!(report["verdict"], expected.as_str());
    let dead_ends = &report["dead_ends"];
    assert_eq!(dead_ends["rule"], "env-loses");
    assert_eq!(dead_ends["verdict_rests_on_them"], true);
    assert_eq!(dead_ends["found"], true);
    assert_eq!(dead_ends["example"]["x"], "4");
    // A win that does not use dead ends says nothing of them.
    let output = psg(&["solve", "examples/paper/example2.psg"]);
    let verdict = text(&output.stdout).lines().next().unwrap_or_default().to_string();
    assert!(verdict.ends_with(": realizable (controller checked independently)"), "{verdict}");
    let report = json_of(&psg(&["solve", "--json", "examples/paper/example2.psg"]));
    assert_eq!(report["dead_ends"]["verdict_rests_on_them"], false);
    assert_eq!(report["dead_ends"]["found"], false);
}

/// `--dead-ends system-loses`: the blind robot is unrealizable, the certificate says
/// which reading it is for, and `psg certify` checks that reading (without the field,
/// the environment's run that ends in a dead end is not lost).
#[test]
fn dead_ends_system_loses_reads_a_dead_end_as_a_loss_of_the_system() {
    let (_, strict) = blind_robot_expects();
    let dir = scratch("system-loses");
    let certificate = dir.join("robot.json");
    let output = psg(&[
        "solve",
        "examples/blind_robot.psg",
        "--dead-ends",
        "system-loses",
        "--certificate",
        &certificate.to_string_lossy(),
    ]);
    assert_eq!(output.status.code(), Some(10), "{}", text(&output.stderr));
    let stdout = text(&output.stdout);
    let verdict = stdout.lines().next().unwrap_or_default();
    assert!(verdict.contains(&format!(": {strict} with these sensors")), "{verdict}");
    assert!(verdict.contains("dead ends count against the system"), "{verdict}");
    assert!(!text(&output.stderr).contains("the system wins there"), "no dead-end warning under system-loses");
    let written = std::fs::read_to_string(&certificate).unwrap_or_default();
    assert!(written.contains("\"dead_ends\": \"system-loses\""), "{written}");
    let checked = psg(&["certify", "examples/blind_robot.psg", &certificate.to_string_lossy()]);
    assert_eq!(checked.status.code(), Some(0), "{}", text(&checked.stdout));
    let lax = dir.join("lax.json");
    std::fs::write(&lax, written.replace("\"dead_ends\": \"system-loses\",", "")).unwrap_or_default();
    let checked = psg(&["certify", "examples/blind_robot.psg", &lax.to_string_lossy()]);
    assert_eq!(checked.status.code(), Some(3), "{}", text(&checked.stdout));
    assert!(text(&checked.stdout).contains("is safe and not stuck"), "{}", text(&checked.stdout));
    // A game without reachable dead ends keeps its verdict under the stricter reading,
    // and its controller's certificate passes the extra obligation.
    let certificate = dir.join("room.json");
    let output = psg(&[
        "solve",
        "examples/paper/example2.psg",
        "--dead-ends",
        "system-loses",
        "--certificate",
        &certificate.to_string_lossy(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stdout));
    let report = json_of(&psg(&["solve", "--json", "--dead-ends", "system-loses", "examples/paper/example2.psg"]));
    assert_eq!(report["dead_ends"]["rule"], "system-loses");
    let checked = psg(&["certify", "examples/paper/example2.psg", &certificate.to_string_lossy()]);
    assert_eq!(checked.status.code(), Some(0), "{}", text(&checked.stdout));
}

/// The checker itself checks the stricter reading: the blind robot's controller (push
/// right forever), certified by the default reading, is rejected once its certificate
/// says `system-loses`, naming the dead end.
#[test]
fn a_controller_that_pushes_into_a_dead_end_is_rejected_under_system_loses() {
    let dir = scratch("pushes");
    let certificate = dir.join("robot.json");
    let output = psg(&["solve", "examples/blind_robot.psg", "--certificate", &certificate.to_string_lossy()]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let written = std::fs::read_to_string(&certificate).unwrap_or_default();
    let strict = dir.join("strict.json");
    std::fs::write(&strict, written.replacen("\"model\":", "\"dead_ends\": \"system-loses\",\n  \"model\":", 1))
        .unwrap_or_default();
    let checked = psg(&["certify", "examples/blind_robot.psg", &strict.to_string_lossy()]);
    let stdout = text(&checked.stdout);
    assert_eq!(checked.status.code(), Some(3), "{stdout}");
    assert!(stdout.contains("the environment can move from every state of memory state"), "{stdout}");
    assert!(stdout.contains("x = 4"), "{stdout}");
    let checked = psg(&["certify", "examples/blind_robot.psg", &certificate.to_string_lossy()]);
    assert_eq!(checked.status.code(), Some(0), "{}", text(&checked.stdout));
}

/// Runs psg with stdout and stderr on a pseudo-terminal (`script` from util-linux), as a
/// user at a terminal would: what the terminal showed.
#[cfg(target_os = "linux")]
fn at_a_terminal(args: &[&str]) -> String {
    let command = std::iter::once(env!("CARGO_BIN_EXE_psg"))
        .chain(args.iter().copied())
        .map(|word| format!("'{word}'"))
        .collect::<Vec<_>>()
        .join(" ");
    let output = std::process::Command::new("script")
        .args(["-qec", &command, "/dev/null"])
        .current_dir(super::root())
        .env("NO_COLOR", "1")
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap_or_else(|error| panic!("cannot run `script` (util-linux) for a pseudo-terminal: {error}"));
    text(&output.stdout)
}

/// At a terminal, `psg solve` and `psg sensors` show one progress line on stderr,
/// rewritten in place and erased before the verdict; never with `--json`.
#[cfg(target_os = "linux")]
#[test]
fn a_terminal_user_sees_a_progress_line_that_is_erased_before_the_verdict() {
    let shown = at_a_terminal(&["solve", "examples/blind_robot.psg", "--dead-ends", "system-loses"]);
    let first = shown.find("\rpsg solve: ").unwrap_or_else(|| panic!("no progress line: {shown:?}"));
    let verdict = shown.find("examples/blind_robot.psg: unrealizable").unwrap_or_else(|| panic!("{shown:?}"));
    assert!(first < verdict, "{shown:?}");
    assert!(shown[..verdict].ends_with("\r\x1b[K"), "the line is erased before the verdict: {shown:?}");
    assert!(!shown[..verdict].contains('\n'), "one line, rewritten in place: {shown:?}");
    // What the line says depends on when it is drawn (the first frame comes at once,
    // before the design names its first solve); `progress::tests` test the words.
    let shown = at_a_terminal(&["sensors", "examples/sensors/hopeless.psg"]);
    let first = shown.find("\rpsg sensors: ").unwrap_or_else(|| panic!("no progress line: {shown:?}"));
    let report = shown.find("\r\x1b[K").unwrap_or_else(|| panic!("the line is not erased: {shown:?}"));
    assert!(first < report, "{shown:?}");
    let shown = at_a_terminal(&["solve", "--json", "examples/blind_robot.psg"]);
    assert!(!shown.contains("psg solve:") && !shown.contains("\x1b[K"), "{shown:?}");
}

/// When stderr is not a terminal (a pipe, a log), nothing is added to it: `psg solve`
/// of a model without warnings writes nothing on stderr, and `psg sensors` only what
/// it wrote before there was a progress line.
#[test]
fn no_progress_line_when_stderr_is_not_a_terminal() {
    let output = psg(&["solve", "examples/paper/example2.psg"]);
    assert_eq!(output.status.code(), Some(0));
    assert_eq!(text(&output.stderr), "", "psg solve's stderr");
    let output = psg(&["sensors", "examples/sensors/hopeless.psg"]);
    let stderr = text(&output.stderr);
    assert!(!stderr.contains("psg sensors:") && !stderr.contains('\r'), "{stderr:?}");
    let output = psg(&["solve", "--json", "examples/blind_robot.psg"]);
    let stderr = text(&output.stderr);
    assert!(!stderr.contains("psg solve:") && !stderr.contains('\r'), "{stderr:?}");
    json_of(&output);
}

/// Observed inputs that only the moves' guards relate to a hidden one (the paper's
/// first case study with the robot's x hidden: obstacles that the robot's position
/// bounds) are no reading of it, and give no observable bounds: they took that model
/// from 3 s to over 100 s.
#[test]
fn observed_inputs_that_do_not_track_a_hidden_one_give_no_bounds() {
    let source = std::fs::read_to_string(super::root().join("examples/sensors/case1_no_y.psg")).unwrap_or_default();
    assert!(source.contains("observe x always"), "the model changed");
    let dir = std::env::temp_dir().join(format!("psg-tracking-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|error| panic!("{error}"));
    let file = dir.join("x_hidden.psg");
    std::fs::write(&file, source.replace("observe x always", "observe x never")).unwrap_or_else(|e| panic!("{e}"));
    let output = psg(&["solve", &file.display().to_string(), "--max-iterations", "3", "-v"]);
    let stdout = text(&output.stdout);
    assert!(!stdout.contains("(observable bound of a precondition"), "{stdout}");
}

/// The symbolic fixpoint never converges on the countdown product (one timer value per
/// round); under `auto` it hands over to abstraction refinement after a slice of 16
/// rounds, which decides the game, and the report says so.
#[test]
fn auto_hands_over_when_the_fixpoint_does_not_converge() {
    let model = "examples/benchmarks/countdown-product.psg";
    let output = psg(&["solve", "--json", model]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let report = json_of(&output);
    assert_eq!(report["verdict"], "realizable", "{report:#}");
    assert_eq!(report["engine"], "cegar", "{report:#}");
    let hand_overs: Vec<(u64, String, String)> = report["hand_overs"]
        .as_array()
        .map(|list| {
            list.iter()
                .map(|h| {
                    let name = |key: &str| h[key].as_str().unwrap_or("").to_string();
                    (h["iteration"].as_u64().unwrap_or(0), name("from"), name("to"))
                })
                .collect()
        })
        .unwrap_or_default();
    let pair = |iteration: u64, from: &str, to: &str| (iteration, from.to_string(), to.to_string());
    assert_eq!(hand_overs, vec![pair(2, "cegar", "symbolic"), pair(18, "symbolic", "cegar")], "{report:#}");
    let engines: Vec<&str> =
        report["iterations_report"].as_array().into_iter().flatten().filter_map(|i| i["engine"].as_str()).collect();
    assert_eq!(engines.iter().filter(|engine| **engine == "symbolic").count(), 16, "{engines:?}");
    // The text names the hand-over.
    let output = psg(&["solve", model]);
    let printed = text(&output.stdout);
    assert!(
        printed.contains("auto: 16 rounds of the fixpoint did not converge; cegar took over at iteration 18"),
        "{printed}"
    );
    // The fixpoint alone does not decide it.
    let output = psg(&["solve", "--json", "--engine", "symbolic", "--max-iterations", "30", model]);
    let report = json_of(&output);
    assert_eq!(report["reason_kind"], "iteration-limit", "{report:#}");
}

/// Widening (`Predicates::widened`): on the box game with the robot's column hidden,
/// refinement walks the bounds `x <= k` in from both walls one step per iteration; the
/// engine adds the rest of the walk at once, which the report names as widening, and
/// ends with the predicates refinement alone finds one iteration at a time.
#[test]
fn widening_adds_the_bounds_refinement_walks_and_no_widening_leaves_them_to_iterations() {
    let model = "examples/benchmarks/partial/neider-box-hidden-x-9.psg";
    let widened = json_of(&psg(&["solve", "--json", "--no-dead-end-search", model]));
    let plain = json_of(&psg(&["solve", "--json", "--no-dead-end-search", "--no-widening", model]));
    for report in [&widened, &plain] {
        assert_eq!(report["verdict"], "unrealizable", "{report}");
    }
    // The strings of one of the report's lists.
    let strings = |report: &Value, key: &str| -> BTreeSet<String> {
        let list = report[key].as_array().unwrap_or_else(|| panic!("{key} in {report}"));
        list.iter().map(|item| item.as_str().unwrap_or("").to_string()).collect()
    };
    let origins = |report: &Value| strings(report, "predicate_origins");
    let predicates = |report: &Value| strings(report, "predicates");
    assert!(origins(&widened).iter().any(|o| o.starts_with("widening of a family of bounds")), "{widened}");
    assert!(!origins(&plain).iter().any(|o| o.starts_with("widening")), "{plain}");
    assert_eq!(predicates(&widened), predicates(&plain));
    let iterations = |report: &Value| report["iterations"].as_u64().expect("iterations");
    assert!(iterations(&widened) < iterations(&plain), "{} vs {}", iterations(&widened), iterations(&plain));
}

/// The follower's own `y0` is hidden but determined (it starts at 0 and moves only as
/// the follower says): psg reckons it, says so, and writes a certificate naming it that
/// `psg certify` accepts from the model alone; `--no-reckoning` solves the game as its
/// sensors say, and generated code is refused rather than made to read `y0`.
#[test]
fn a_hidden_input_the_system_can_work_out_is_reckoned_and_named_in_the_certificate() {
    let model = "examples/benchmarks/partial/neider-follow-update-hidden-y0.psg";
    let dir = std::env::temp_dir().join(format!("psg-reckoning-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let certificate = dir.join("certificate.json");
    let certificate = certificate.to_str().expect("a UTF-8 path");
    let report = json_of(&psg(&["solve", "--json", "--no-dead-end-search", "--certificate", certificate, model]));
    assert_eq!(report["verdict"], "realizable", "{report}");
    assert_eq!(report["reckoned"], serde_json::json!(["y0"]), "{report}");
    let written: Value = serde_json::from_str(&std::fs::read_to_string(certificate).expect("the certificate"))
        .expect("the certificate is JSON");
    assert_eq!(written["reckoned"], serde_json::json!(["y0"]));
    let certified = psg(&["certify", model, certificate]);
    assert!(text(&certified.stdout).contains("certificate accepted: realizable"), "{}", text(&certified.stdout));

    let said = psg(&["solve", "--no-dead-end-search", model]);
    assert!(text(&said.stdout).contains("reckoned: `y0`"), "{}", text(&said.stdout));
    let plain = json_of(&psg(&["solve", "--json", "--no-dead-end-search", "--no-reckoning", "--timeout", "2", model]));
    assert_eq!(plain["reckoned"], serde_json::json!([]), "{plain}");
    assert_ne!(plain["verdict"], "unrealizable", "{plain}");

    let code = dir.join("controller.c");
    let emitted =
        psg(&["solve", "--no-dead-end-search", "--emit-controller", "c", code.to_str().expect("UTF-8"), model]);
    assert!(!emitted.status.success());
    assert!(text(&emitted.stderr).contains("which the system reckons"), "{}", text(&emitted.stderr));
    assert!(!code.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
