//! The engine's verdicts on the models in `examples/`: each file's header comment
//! predicts a verdict ("Expected verdict: REALIZABLE ...") and, for most files, a
//! small change that makes the model unrealizable (an input changed to `observe ...
//! never`, a sensor removed, a guard tightened). The variants are built here by text
//! substitution.
//!
//! The paper's case studies (`examples/paper/case1.psg`, `case2.psg`) and their
//! variants (`examples/sensors/case1_no_y.psg`, `case1_deadline.psg`) take 20 to 40 s
//! each in the debug profile, so each has a test of its own, which the harness runs
//! beside the others.

use std::time::Duration;

use psg::check::check_source;
use psg::engine::{Engine, Limits, Verdict};

use super::{files_under, relative, root};

/// Slow in the debug profile: each has its own test (see the module comment).
pub(super) const SKIPPED: [&str; 4] = [
    "examples/paper/case1.psg",
    "examples/paper/case2.psg",
    "examples/sensors/case1_no_y.psg",
    "examples/sensors/case1_deadline.psg",
];

/// Generous limits, so that a regression fails instead of hanging.
fn limits() -> Limits {
    Limits { max_iterations: 100, timeout: Some(Duration::from_secs(120)), max_states: 200_000 }
}

fn read(name: &str) -> String {
    std::fs::read_to_string(root().join(name)).unwrap_or_else(|error| panic!("{name}: {error}"))
}

fn engine_for(name: &str, source: &str) -> Engine {
    let game = check_source(source).1.game.unwrap_or_else(|| panic!("{name} does not check:\n{source}"));
    Engine::new(game, limits())
}

/// The verdict the header comment predicts: the word after "Expected verdict:" in
/// the leading `//` lines.
fn expected_verdict(name: &str, source: &str) -> &'static str {
    let header: String =
        source.lines().take_while(|line| line.starts_with("//")).collect::<Vec<_>>().join(" ").to_lowercase();
    let rest = header
        .split_once("expected verdict:")
        .unwrap_or_else(|| panic!("{name}: the header names no expected verdict"))
        .1;
    let word = rest.trim_start_matches(|c: char| c == '/' || c.is_whitespace());
    if word.starts_with("unrealizable") {
        "unrealizable"
    } else if word.starts_with("realizable") {
        "realizable"
    } else {
        panic!("{name}: cannot read the expected verdict from {:?}", &word[..word.len().min(40)])
    }
}

#[test]
fn verdicts_of_the_examples_match_their_headers() {
    let mut files: Vec<String> = files_under("examples", "psg").iter().map(|path| relative(path)).collect();
    assert!(files.iter().any(|name| name == "examples/paper/example2.psg"), "example 2 is missing: {files:?}");
    // The benchmarks say what they expect on a `// expect:` line, which
    // tests/it/benchmarks.rs checks.
    files.retain(|name| !SKIPPED.contains(&name.as_str()) && !name.starts_with("examples/benchmarks/"));
    assert!(files.len() >= 8, "expected at least eight examples besides the case studies: {files:?}");
    let mut wrong = Vec::new();
    for name in &files {
        let source = read(name);
        let expected = expected_verdict(name, &source);
        let mut engine = engine_for(name, &source);
        let verdict = engine.run();
        if let Verdict::Unrealizable(witness) = &verdict {
            assert!(!witness.traces.is_empty(), "{name}: an unrealizable verdict with no trace");
        }
        eprintln!("verdicts: {name}: expected {expected}, engine {}", verdict.name());
        if verdict.name() != expected {
            wrong.push(format!("{name}: expected {expected}, engine says {verdict:?}"));
        }
    }
    assert!(wrong.is_empty(), "verdicts differ from the headers:\n{}", wrong.join("\n"));
}

/// The verdict of one example matches its header, and the certificate the engine's
/// checker accepted is there.
fn assert_header_verdict(name: &str) {
    let source = read(name);
    let expected = expected_verdict(name, &source);
    let mut engine = engine_for(name, &source);
    let verdict = engine.run();
    assert_eq!(verdict.name(), expected, "{name}: {verdict:?}");
    assert!(engine.certificate.is_some(), "{name}: no certificate");
}

#[test]
fn verdict_of_case_study_1() {
    assert_header_verdict("examples/paper/case1.psg");
}

#[test]
fn verdict_of_case_study_2() {
    assert_header_verdict("examples/paper/case2.psg");
}

#[test]
fn verdict_of_case_study_1_without_a_y_sensor() {
    assert_header_verdict("examples/sensors/case1_no_y.psg");
}

#[test]
fn verdict_of_case_study_1_with_a_deadline() {
    assert_header_verdict("examples/sensors/case1_deadline.psg");
}

/// A variant a header describes as unrealizable: the model's line `from` replaced
/// by `to`.
struct Variant {
    file: &'static str,
    from: &'static str,
    to: &'static str,
}

const UNREALIZABLE_VARIANTS: [Variant; 8] = [
    // "With `init sp == 0 && t == 0 && !w && c == keep` it is UNREALIZABLE."
    Variant {
        file: "examples/setpoint.psg",
        from: "init sp == 2 && t == 2 && !w && c == keep",
        to: "init sp == 0 && t == 0 && !w && c == keep",
    },
    // "With `observe t never` it is UNREALIZABLE."
    Variant { file: "examples/grid.psg", from: "observe t when y >= 1", to: "observe t never" },
    // "Variant: change the first guard to `allow h == on when temp <= 13`. ... UNREALIZABLE."
    Variant {
        file: "examples/guarded.psg",
        from: "allow h == on when temp <= 20",
        to: "allow h == on when temp <= 13",
    },
    // "With `always not (t == 2 && x < 9)` it is UNREALIZABLE."
    Variant {
        file: "examples/deadline.psg",
        from: "always not (t == 2 && x < 6)  // be at the far end by the deadline",
        to: "always not (t == 2 && x < 9)",
    },
    // "With `observe light never` it is UNREALIZABLE."
    Variant { file: "examples/lights.psg", from: "observe light always", to: "observe light never" },
    // "With `observe xo never` it is UNREALIZABLE."
    Variant {
        file: "examples/proximity.psg",
        from: "observe xo when xo - x <= 2 && x - xo <= 2",
        to: "observe xo never",
    },
    // "With `input gust: real[0..3]` it is UNREALIZABLE."
    Variant { file: "examples/convoy.psg", from: "input gust: real[0..1]", to: "input gust: real[0..3]" },
    // "With `always not x == 0 || x == 5` it is UNREALIZABLE" (a reach goal's trap).
    Variant { file: "examples/reach_dock.psg", from: "always not x == 0", to: "always not x == 0 || x == 5" },
];

/// The file with its one line that is `from` (after indentation) changed to `to`.
fn variant_source(variant: &Variant) -> String {
    let source = read(variant.file);
    let lines = source.lines().filter(|line| line.trim_start() == variant.from).count();
    assert_eq!(lines, 1, "{}: no single line `{}`", variant.file, variant.from);
    let changed: Vec<String> = source
        .lines()
        .map(|line| {
            if line.trim_start() == variant.from {
                line.replacen(variant.from, variant.to, 1)
            } else {
                line.to_string()
            }
        })
        .collect();
    changed.join("\n") + "\n"
}

fn assert_unrealizable(name: &str, source: &str) {
    let mut engine = engine_for(name, source);
    match engine.run() {
        Verdict::Unrealizable(witness) => {
            assert!(!witness.traces.is_empty(), "{name}: the witness has no trace");
            assert!(witness.traces.iter().all(|trace| !trace.is_empty()), "{name}: a witness trace is empty");
        }
        other => panic!("{name}: expected unrealizable, the engine says {other:?}\n{source}"),
    }
}

#[test]
fn verdicts_of_the_unrealizable_variants_the_headers_describe() {
    for variant in &UNREALIZABLE_VARIANTS {
        let header = read(variant.file);
        assert!(header.contains(variant.to), "{}: the header does not describe `{}`", variant.file, variant.to);
        let name = format!("{} with `{}`", variant.file, variant.to);
        assert_unrealizable(&name, &variant_source(variant));
    }
}

/// threshold.psg: "Without the sensor (delete the `sensor` line) it is
/// UNREALIZABLE." A counterexample needs about 16 steps; refinement adds one threshold
/// of y (a grid of 0.5) per iteration, so this takes 21 iterations, about 60 s in the
/// release profile (the last trees have 450 to 550 nodes and their analysis most of
/// the time), and over the usual 120 s limit in the debug profile on a busy machine:
/// this test has a limit of its own. Before commits 5312967 and 6a0bb57 the engine
/// stopped at iteration 4 with "refinement found no new predicate".
#[test]
fn verdicts_of_threshold_without_its_sensor() {
    let name = "examples/threshold.psg";
    let source = read(name);
    let line = "sensor high: y >= 2.5";
    assert_eq!(source.lines().filter(|l| *l == line).count(), 1, "{name}: no single line `{line}`");
    let without: Vec<&str> = source.lines().filter(|l| *l != line).collect();
    let game = check_source(&without.join("\n")).1.game.unwrap_or_else(|| panic!("{name} without its sensor"));
    let limits = Limits { timeout: Some(Duration::from_secs(400)), ..limits() };
    match Engine::new(game, limits).run() {
        Verdict::Unrealizable(witness) => assert!(!witness.traces.is_empty(), "{name}: the witness has no trace"),
        other => panic!("{name} without its sensor: expected unrealizable, the engine says {other:?}"),
    }
}

#[test]
fn verdicts_are_deterministic_on_example2() {
    let run = |name: &str| {
        let source = read(name);
        let mut engine = engine_for(name, &source);
        let verdict = engine.run().name();
        let predicates: Vec<String> =
            engine.predicates.list.iter().map(|p| engine.game.show(&p.formula).to_string()).collect();
        (verdict, predicates, engine.iterations.len())
    };
    let name = "examples/paper/example2.psg";
    let first = run(name);
    let second = run(name);
    assert_eq!(first.0, "realizable", "{name}");
    assert_eq!(first, second, "{name}: two runs differ");
    // What z3 answers depends on what its context saw before; the engine gives each
    // iteration a fresh context, so other work in between changes nothing.
    let other = "examples/threshold_when.psg";
    let alone = run(other);
    let _ = run("examples/multi_output.psg");
    assert_eq!(run(other), alone, "{other}: a run after other runs differs");
    assert_eq!(run(name), first, "{name}: a run after other runs differs");
}

/// The symbolic engine's regions, as printed, are the same on every run: z3 orders a
/// simplified formula's arguments by term ids, which it recycles from the terms freed
/// before, so freeing z3 terms in a hash map's (random) order made the same game print
/// its regions differently from run to run.
#[test]
fn symbolic_regions_are_the_same_on_every_run() {
    let run = |name: &str| {
        let source = read(name);
        let mut engine = engine_for(name, &source);
        engine.choose(psg::engine::EngineChoice::Symbolic).expect("every input observed");
        let verdict = engine.run().name();
        let fixpoint = engine.fixpoint.as_ref().expect("the symbolic engine ran");
        let regions = fixpoint.last();
        let shown: Vec<String> =
            regions.system.iter().chain(&regions.environment).map(|r| engine.game.show(r).to_string()).collect();
        (verdict, shown)
    };
    for name in ["examples/deadline.psg", "examples/benchmarks/watertank.psg"] {
        let first = run(name);
        for _ in 0..4 {
            assert_eq!(run(name), first, "{name}: two runs print other regions");
        }
    }
}

/// The environment moves first (`turn == environment` in `init`), `u` keeps the value
/// `a`, and the system's first state is unsafe: unrealizable. psg used to label every
/// initial observation class a system set, so every check of it was vacuous and this
/// came out "realizable".
#[test]
fn an_environment_first_initial_state_belongs_to_the_environment() {
    let source = "\
game turn_init
enum Move { a, b }
input x: int[0..1]
output u: Move
observe x always
init u == a && x == 0 && turn == environment
environment { when true: x' == x }
always not (turn == system && u == a)
";
    assert_unrealizable("turn_init", source);
    // Starting from `u == b` instead, the environment's first move leads to a safe
    // system state, and the system keeps choosing `b`.
    let from_b = source.replace("init u == a", "init u == b");
    let mut engine = engine_for("turn_init from u == b", &from_b);
    assert!(matches!(engine.run(), Verdict::Realizable));
}
