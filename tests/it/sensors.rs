//! Sensor design (`psg::sensors::design` and `psg sensors`): one test per outcome
//! (sensors suffice, design found, no sensor can help, inconclusive), the local-sensor
//! condition, the minimality claim re-checked by solving, and the emitted model solving
//! as realizable.

use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use psg::check::check_source;
use psg::engine::{Engine, Limits, Verdict};
use psg::sensors::{design, with_sensors, DesignOptions, DesignVerdict, MinimumStatus, SensorReport};

use super::{root, BLIND};

fn read(path: &str) -> String {
    std::fs::read_to_string(root().join(path)).unwrap_or_else(|error| panic!("cannot read {path}: {error}"))
}

fn options() -> DesignOptions {
    DesignOptions {
        limits: Limits { max_iterations: 30, timeout: Some(Duration::from_secs(60)), max_states: 50_000 },
        budget: Some(Duration::from_secs(120)),
        // A noisy bound or a rounding undecided in 5 s of an unoptimised build on a
        // loaded machine (band's `within 2` took 11 s at a load of 7 on 2 cores) is
        // the machine, not the design.
        least_attempt: Duration::from_secs(60),
        ..DesignOptions::default()
    }
}

fn run(path: &str) -> SensorReport {
    design(&read(path), &options()).unwrap_or_else(|error| panic!("{path}: {error}"))
}

/// Solves a source text with the engine directly.
fn solve(source: &str) -> Verdict {
    let (_, checked) = check_source(source);
    let game = checked.game.unwrap_or_else(|| panic!("the model has errors: {:?}", checked.diagnostics));
    let mut engine = Engine::new(game, options().limits);
    engine.run().clone()
}

#[test]
fn example2_sensors_suffice_and_x_is_not_needed() {
    let report = run("examples/paper/example2.psg");
    assert_eq!(report.verdict, DesignVerdict::Sufficient, "{report:?}");
    assert!(report.sensors.is_empty());
    assert!(report.candidates.is_empty());
    // Dead reckoning: x moves by exactly 2, so the controller never needs to see it.
    assert_eq!(report.necessity.len(), 1);
    assert_eq!(report.necessity[0].input, "x");
    assert_eq!(report.necessity[0].status, "not needed");
    assert_eq!(report.to_json()["verdict"], "sufficient");
}

#[test]
fn the_necessity_check_says_when_it_is_skipped() {
    let skipping = DesignOptions { max_necessity_inputs: 0, ..options() };
    let report = design(&read("examples/paper/example2.psg"), &skipping).unwrap_or_else(|error| panic!("{error}"));
    assert_eq!(report.verdict, DesignVerdict::Sufficient, "{report:?}");
    assert!(report.necessity.is_empty());
    let note = report.necessity_note.as_deref().expect("a note that the check was skipped");
    assert!(note.contains("1 observed inputs") && note.contains("--necessity-inputs"), "{note}");
    assert!(report.text("example2.psg").contains("which observed inputs the controller needs: not checked"));
}

#[test]
fn example2_with_x_hidden_is_still_realizable() {
    let source = read("examples/paper/example2.psg").replace("observe x always", "observe x never");
    let report = design(&source, &options()).unwrap_or_else(|error| panic!("{error}"));
    assert_eq!(report.verdict, DesignVerdict::Sufficient, "{report:?}");
    assert!(report.necessity.is_empty(), "no observed input to test");
}

#[test]
fn band_design_is_found_verified_and_minimal() {
    let source = read("examples/sensors/band.psg");
    let report = design(&source, &options()).unwrap_or_else(|error| panic!("{error}"));
    assert_eq!(report.verdict, DesignVerdict::Designed, "{}", report.text("band.psg"));
    assert_eq!(report.original.verdict, "unrealizable");
    assert_eq!(report.full_observation.as_ref().map(|run| run.verdict.as_str()), Some("realizable"));
    assert_eq!(report.verification.as_ref().map(|run| run.verdict.as_str()), Some("realizable"));
    // Every candidate reads y, the one hidden input, and is grouped under it.
    assert!(!report.candidates.is_empty());
    assert!(report.candidates.iter().all(|c| c.hidden == ["y"] && c.condition.is_none()));
    assert_eq!(report.groups.len(), 1);
    assert_eq!(report.groups[0].variable, "y");
    assert_eq!(report.groups[0].candidates.len(), report.candidates.len());
    assert!(report.needs_no_sensing.is_empty());
    // One threshold sensor suffices, and it is a minimum.
    assert_eq!(report.minimal.len(), 1, "{}", report.text("band.psg"));
    assert!(report.minimality_verified);
    assert_eq!(report.minimum_status, MinimumStatus::MinimalIsMinimum);
    assert_eq!(report.sensors.len(), 1);
    assert!(report.sensors[0].starts_with("sensor s"), "{:?}", report.sensors);

    // The minimality claim, checked independently: the chosen sensors make the model
    // realizable, and dropping any one of them makes it unrealizable.
    let chosen: Vec<&str> = report.sensors.iter().map(String::as_str).collect();
    assert!(matches!(solve(&with_sensors(&source, &chosen)), Verdict::Realizable));
    for dropped in 0..chosen.len() {
        let rest: Vec<&str> = chosen.iter().enumerate().filter(|(i, _)| *i != dropped).map(|(_, line)| *line).collect();
        assert!(matches!(solve(&with_sensors(&source, &rest)), Verdict::Unrealizable(_)), "{rest:?}");
    }

    let json = report.to_json();
    assert_eq!(json["verdict"], "designed");
    assert_eq!(json["sensors"].as_array().map(Vec::len), Some(1));
    assert_eq!(json["minimum_status"], "minimal_is_minimum");

    // A noisy sensor of y would do instead: the largest bound of the ladder that
    // verifies is 0.5 (a reading within 1 leaves the band too wide), checked here
    // independently in both directions.
    assert_eq!(report.noisy.len(), 1, "{}", report.text("band.psg"));
    assert_eq!(report.noisy[0].line.as_deref(), Some("observe y within 0.5"), "{:?}", report.noisy);
    let noisy = |bound: &str| source.replace("observe y never", &format!("observe y within {bound}"));
    assert!(matches!(solve(&noisy("0.5")), Verdict::Realizable));
    assert!(matches!(solve(&noisy("1")), Verdict::Unrealizable(_)));
    assert_eq!(json["noisy"][0]["line"], "observe y within 0.5");
    assert!(report.text("band.psg").contains("or a noisy sensor instead"));
}

#[test]
fn blind_design_precision_and_emitted_model() {
    // BLIND: x hidden, moves by 1 or 2, must stay in (1, 7).
    let source = BLIND;
    let report = design(source, &options()).unwrap_or_else(|error| panic!("{error}"));
    assert_eq!(report.verdict, DesignVerdict::Designed, "{}", report.text("blind"));
    assert!(report.candidates.iter().all(|c| c.precision.decimal_places == Some(0)));
    assert_eq!(report.groups[0].precision.describe(), "whole units");
    let model = report.model.clone().unwrap_or_else(|| panic!("no model"));
    assert_eq!(psg::syntax::format::format_source(&model).ok().as_deref(), Some(model.as_str()), "not formatted");
    assert!(matches!(solve(&model), Verdict::Realizable));
    // Minimality, again by solving: each single drop from the minimal set is unrealizable.
    assert!(report.minimality_verified);
    assert!(report.minimality_checks.iter().all(|check| check.verdict == "unrealizable"));
    assert_eq!(report.minimality_checks.len(), report.minimal.len());
}

#[test]
fn local_sensor_candidates_carry_the_complement_condition() {
    let report = run("examples/sensors/local.psg");
    assert_eq!(report.verdict, DesignVerdict::Designed, "{}", report.text("local.psg"));
    assert!(!report.candidates.is_empty());
    for candidate in &report.candidates {
        assert_eq!(candidate.hidden, ["y"]);
        assert_eq!(candidate.condition.as_deref(), Some("!(x <= 4)"), "{candidate:?}");
        assert!(candidate.line.ends_with(" when !(x <= 4)"), "{}", candidate.line);
    }
    let model = report.model.clone().unwrap_or_else(|| panic!("no model"));
    assert!(matches!(solve(&model), Verdict::Realizable));
}

#[test]
fn hopeless_no_sensor_can_help() {
    let report = run("examples/sensors/hopeless.psg");
    assert_eq!(report.verdict, DesignVerdict::Impossible, "{report:?}");
    assert_eq!(report.full_observation.as_ref().map(|run| run.verdict.as_str()), Some("unrealizable"));
    assert!(!report.counterexample.is_empty(), "the full-observation counterexample is shown");
    assert!(report.sensors.is_empty());
    assert!(report.model.is_none());
    assert_eq!(report.to_json()["verdict"], "impossible");
}

#[test]
fn a_limit_makes_the_design_inconclusive() {
    let limited = DesignOptions {
        limits: Limits { max_iterations: 1, timeout: None, max_states: 50_000 },
        ..DesignOptions::default()
    };
    let report = design(&read("examples/sensors/band.psg"), &limited).unwrap_or_else(|error| panic!("{error}"));
    assert_eq!(report.verdict, DesignVerdict::Inconclusive, "{report:?}");
    assert!(report.reason.as_deref().is_some_and(|reason| reason.contains("iteration limit")), "{report:?}");
    assert!(report.sensors.is_empty());
    assert!(report.model.is_none());
}

#[test]
fn a_model_with_errors_is_an_error() {
    assert!(design("game g\ninput x: real\n", &options()).is_err());
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("psg-sensors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|error| panic!("{error}"));
    dir.join(name)
}

#[test]
fn cli_emits_a_model_that_psg_solve_finds_realizable() {
    let out = temp("band_designed.psg");
    let band = root().join("examples/sensors/band.psg");
    let output = Command::new(env!("CARGO_BIN_EXE_psg"))
        .args(["sensors", "--json", "--emit-model"])
        .arg(&out)
        .arg(&band)
        .output()
        .unwrap_or_else(|error| panic!("{error}"));
    assert_eq!(output.status.code(), Some(0), "{}", String::from_utf8_lossy(&output.stderr));
    let json: serde_json::Value =
        serde_json::from_slice(&output.stdout).unwrap_or_else(|error| panic!("not JSON: {error}"));
    assert_eq!(json["verdict"], "designed");
    let emitted = std::fs::read_to_string(&out).unwrap_or_else(|error| panic!("{error}"));
    for sensor in json["sensors"].as_array().unwrap_or_else(|| panic!("no sensors")) {
        let line = sensor.as_str().unwrap_or_else(|| panic!("not a string"));
        assert!(emitted.contains(line), "{line} not in the emitted model");
    }
    let solved = Command::new(env!("CARGO_BIN_EXE_psg"))
        .arg("solve")
        .arg(&out)
        .output()
        .unwrap_or_else(|error| panic!("{error}"));
    assert_eq!(solved.status.code(), Some(0), "{}", String::from_utf8_lossy(&solved.stdout));
    assert!(String::from_utf8_lossy(&solved.stdout).contains("realizable"));
    let formatted = Command::new(env!("CARGO_BIN_EXE_psg"))
        .args(["fmt", "--check"])
        .arg(&out)
        .output()
        .unwrap_or_else(|error| panic!("{error}"));
    assert_eq!(formatted.status.code(), Some(0), "the emitted model is not formatted");
}

#[test]
fn cli_exit_codes_and_text_sections() {
    let psg = |file: &str| {
        Command::new(env!("CARGO_BIN_EXE_psg"))
            .arg("sensors")
            .arg(root().join(file))
            .output()
            .unwrap_or_else(|error| panic!("{error}"))
    };
    let hopeless = psg("examples/sensors/hopeless.psg");
    assert_eq!(hopeless.status.code(), Some(10));
    assert!(String::from_utf8_lossy(&hopeless.stdout).contains("no sensor can help"));
    let band = psg("examples/sensors/band.psg");
    assert_eq!(band.status.code(), Some(0));
    let text = String::from_utf8_lossy(&band.stdout);
    for section in ["design found", "current sensors:", "candidate sensors", "minimal set", "minimum set", "chosen"] {
        assert!(text.contains(section), "no {section:?} in\n{text}");
    }
    let sufficient = psg("examples/paper/example2.psg");
    assert_eq!(sufficient.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&sufficient.stdout).contains("sensors suffice"));
}

/// The chosen sensors as `psg sensors FILE` prints them.
fn printed_design(file: &str) -> Vec<String> {
    let output = Command::new(env!("CARGO_BIN_EXE_psg"))
        .args(["sensors", "--timeout", "60", "--budget", "240"])
        .arg(root().join(file))
        .output()
        .unwrap_or_else(|error| panic!("{error}"));
    let text = String::from_utf8_lossy(&output.stdout).to_string();
    assert_eq!(output.status.code(), Some(0), "{text}");
    text.split("\nchosen sensors:\n")
        .nth(1)
        .unwrap_or_else(|| panic!("no chosen sensors in\n{text}"))
        .lines()
        .take_while(|line| line.starts_with("  "))
        .map(|line| line.trim().to_string())
        .collect()
}

/// Issue 29: the narrow band's winning region has thresholds ±0.75, ±1.75, ±2.75; the
/// design `y < 0.75` verifies, and rounding prints `y < 0` (whole units). `y < 1`, the
/// nearer whole number, is tried first and does not verify, so it is not kept; both
/// claims are checked here by solving.
#[test]
fn narrow_design_is_rounded_to_a_whole_threshold_that_verifies() {
    let source = read("examples/sensors/narrow.psg");
    let report = design(&source, &options()).unwrap_or_else(|error| panic!("{error}"));
    assert_eq!(report.verdict, DesignVerdict::Designed, "{}", report.text("narrow.psg"));
    // Candidates are numbered in the candidate order: the roundest threshold first.
    let predicates: Vec<&str> = report.candidates.iter().map(|c| c.predicate.as_str()).collect();
    assert_eq!(predicates[..2], ["y < 0.75", "y <= -0.75"], "{predicates:?}");
    assert_eq!(report.sensors, ["sensor s1: y < 0"], "{}", report.text("narrow.psg"));
    assert_eq!(report.sensor_precision[0].describe(), "whole units");
    assert_eq!(report.rounding.len(), 1);
    let rounding = &report.rounding[0];
    assert_eq!(rounding.original, "y < 0.75");
    assert_eq!(rounding.rounded.as_deref(), Some("y < 0"));
    assert_eq!(
        rounding.tried,
        [("1".to_string(), "unrealizable".to_string()), ("0".to_string(), "realizable".to_string())]
    );
    assert!(matches!(solve(&with_sensors(&source, &["sensor s1: y < 1"])), Verdict::Unrealizable(_)));
    assert!(matches!(solve(&with_sensors(&source, &["sensor s1: y < 0"])), Verdict::Realizable));
    let model = report.model.clone().unwrap_or_else(|| panic!("no model"));
    assert!(model.contains("sensor s1: y < 0\n"), "{model}");
    assert!(matches!(solve(&model), Verdict::Realizable));
    assert_eq!(printed_design("examples/sensors/narrow.psg"), ["sensor s1: y < 0   (precision: whole units)"]);
}

/// Issue 29: the corridor robot that cannot see the box. Every candidate is a
/// distance `x - box < c`; the simplest that suffices on its own is `x - box < -1`
/// ("the box is more than 1 ahead"), not the first one minimisation happened to keep
/// (`x - box < -4` before): `x - box < 0` alone does not suffice, checked by solving.
#[test]
fn obstacle_design_is_the_simplest_distance_sensor() {
    let source = read("examples/sensors/obstacle.psg");
    let report = design(&source, &options()).unwrap_or_else(|error| panic!("{error}"));
    assert_eq!(report.verdict, DesignVerdict::Designed, "{}", report.text("obstacle.psg"));
    assert!(report.candidates.iter().all(|c| c.relational && c.hidden == ["box"]), "{:?}", report.candidates);
    assert_eq!(report.candidates[0].predicate, "x - box < 0");
    assert_eq!(report.candidates[1].predicate, "x - box < -1");
    assert_eq!(report.sensors, ["sensor s2: x - box < -1"], "{}", report.text("obstacle.psg"));
    assert_eq!(report.minimum_status, MinimumStatus::MinimalIsMinimum);
    assert!(matches!(solve(&with_sensors(&source, &["sensor s1: x - box < 0"])), Verdict::Unrealizable(_)));
    assert!(matches!(solve(&with_sensors(&source, &["sensor s2: x - box < -1"])), Verdict::Realizable));
    assert_eq!(printed_design("examples/sensors/obstacle.psg"), ["sensor s2: x - box < -1   (precision: whole units)"]);
}
