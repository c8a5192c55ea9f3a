//! Limits that hold (issue 25): `--timeout` ends every run with the typed time limit or
//! a verdict, on models built to be slow in one place each (a spec of 10^5 bounds on one
//! real, 10,000 inputs nothing reads); the symbolic engine answers vacuity first; the
//! dead-end search can be turned off. Runs are bounded by a generous wall-clock limit,
//! a hang detector, never a measurement.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

use super::{root, text};

/// The counter on `x0` with two letters, `extra` declared after its input, and `spec`.
fn counter(extra: &str, spec: &str) -> String {
    format!(
        "game g\nenum M {{ a, b }}\ninput x0: real\n{extra}output u: M\nobserve x0 always\ninit x0 == 0 && u == a\n\
         environment {{\n  when u == a: x0' == x0 + 1\n  when u == b: x0' == x0 - 1\n}}\nalways not {spec}\n"
    )
}

fn write_model(name: &str, source: &str) -> PathBuf {
    super::write_temp_model("limits", name, source)
}

/// Runs psg on `path` after `args`, killed at `bound` (the test then fails: a hang).
/// Its output is read while it runs, so that a full pipe never stops it.
fn run_bounded(args: &[&str], path: &std::path::Path, bound: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_psg"))
        .args(args)
        .arg(path)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|error| panic!("cannot run psg: {error}"));
    fn drain(mut stream: impl std::io::Read + Send + 'static) -> std::thread::JoinHandle<Vec<u8>> {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            let _ = stream.read_to_end(&mut bytes);
            bytes
        })
    }
    let stdout = drain(child.stdout.take().unwrap_or_else(|| panic!("no stdout")));
    let stderr = drain(child.stderr.take().unwrap_or_else(|| panic!("no stderr")));
    let started = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if started.elapsed() > bound => {
                let _ = child.kill();
                let _ = child.wait();
                panic!("psg {args:?} {} ran past {bound:?}", path.display());
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(50)),
            Err(error) => panic!("{error}"),
        }
    };
    let joined = |handle: std::thread::JoinHandle<Vec<u8>>| handle.join().unwrap_or_default();
    Output { status, stdout: joined(stdout), stderr: joined(stderr) }
}

fn json_of(output: &Output) -> Value {
    let stdout = text(&output.stdout);
    serde_json::from_str(&stdout).unwrap_or_else(|error| panic!("{error}: {stdout}\n{}", text(&output.stderr)))
}

/// A verdict, or the time limit as its typed reason: never another reason, never a
/// crash.
fn assert_verdict_or_time_limit(output: &Output, what: &str) {
    let report = json_of(output);
    let verdict = report["verdict"].as_str().unwrap_or("none");
    let fine = matches!(verdict, "realizable" | "unrealizable")
        || (verdict == "inconclusive" && report["reason_kind"] == "time-limit");
    assert!(
        fine,
        "{what}: {verdict} ({}) {}",
        report["reason"],
        text(&output.stderr).chars().take(500).collect::<String>()
    );
}

/// Before, z3 took over a minute and 8 GB to take in the environment's two branches,
/// each with the frame rule of all 10,000 inputs, and rendering the 10,000 warnings
/// (no sensor) was quadratic: past `--timeout 10` until killed.
#[test]
fn ten_thousand_inputs_nothing_reads_end_on_time() {
    let inputs: String = (1..=10_000).map(|k| format!("input x{k}: real\n")).collect();
    let path = write_model("unused.psg", &counter(&inputs, "(x0 >= 3 || x0 <= -3)"));
    for engine in ["auto", "cegar"] {
        let output = run_bounded(
            &["solve", "--json", "--engine", engine, "--timeout", "2", "--max-memory", "2000"],
            &path,
            Duration::from_secs(60),
        );
        assert_verdict_or_time_limit(&output, engine);
    }
}

/// Before, the spec's 10^5 atoms were 10^5 initial predicates: half a minute and 2 GB
/// before the first check. Its bounds reduce to `x0 >= 99999`, and the game is decided.
#[test]
fn a_spec_of_100000_bounds_on_one_real_is_decided() {
    let spec = (0..100_000).map(|k| format!("x0 >= {k}")).collect::<Vec<_>>().join(" && ");
    let path = write_model("chain.psg", &counter("", &spec));
    for engine in ["auto", "cegar", "symbolic"] {
        let output = run_bounded(
            &["solve", "--json", "--engine", engine, "--timeout", "20", "--max-memory", "2000"],
            &path,
            Duration::from_secs(60),
        );
        let report = json_of(&output);
        assert_eq!(report["verdict"], "realizable", "{engine}: {}", report["reason"]);
        assert_eq!(report["predicates"].as_array().map(Vec::len), Some(4), "{engine}: {report}");
    }
}

/// An unsatisfiable `init` over an enum with a counter the fixpoint never finishes:
/// abstraction refinement found it vacuous at once, the symbolic engine ran into the
/// iteration limit.
#[test]
fn every_engine_answers_vacuity_first() {
    let path = write_model(
        "vacuous.psg",
        "game v\nenum M { a, b }\nenum E { p, q }\ninput x: int\ninput e: E\noutput u: M\nobserve x always\n\
         observe e always\ninit e == p && e == q\nenvironment {\n  when u == a: x' == x + 1\n  when u == b: x' == x + 2\n}\n\
         always not x >= 100\n",
    );
    for engine in ["auto", "cegar", "symbolic"] {
        let output = run_bounded(&["solve", "--json", "--engine", engine], &path, Duration::from_secs(60));
        let report = json_of(&output);
        assert_eq!(
            (report["verdict"].as_str(), report["vacuous"].as_bool()),
            (Some("realizable"), Some(true)),
            "{engine}: {report}"
        );
        assert_eq!(report["iterations_report"].as_array().map(Vec::len), Some(1), "{engine}: {report}");
    }
}

/// The dead-end search is a warning's worth of time, and batch runs can do without it.
#[test]
fn no_dead_end_search_leaves_the_search_out() {
    let path = write_model(
        "dead_range.psg",
        "game range\nenum A { go }\ninput x: int[0..3]\noutput a: A\nobserve x always\ninit x == 0\n\
         environment {\n  when a == go: x' == x + 1\n}\nalways not x <= -1\n",
    );
    let warning = "the environment has no move from";
    let with = run_bounded(&["solve"], &path, Duration::from_secs(60));
    assert_eq!(with.status.code(), Some(0), "{}", text(&with.stderr));
    assert!(text(&with.stderr).contains(warning), "{}", text(&with.stderr));
    let without = run_bounded(&["solve", "--no-dead-end-search"], &path, Duration::from_secs(60));
    assert_eq!(without.status.code(), Some(0), "{}", text(&without.stderr));
    assert!(!text(&without.stderr).contains(warning), "{}", text(&without.stderr));
}
