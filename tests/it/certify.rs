//! Certificates end to end: `psg solve --certificate` writes one for every example,
//! `psg certify` accepts it from the model alone, rejects a corrupted one naming the
//! obligation, and the SMT-LIB obligations (`--certificate-smt`) get the answers they
//! need from a second, independent solver (Yices, installed by `scripts/setup.sh`), so
//! that a z3 bug cannot confirm a z3 bug.

use std::path::{Path, PathBuf};

use super::{files_under, psg, relative, root, text};

/// Too slow for the debug test profile (see `verdicts.rs`).
const SLOW: [&str; 4] = [
    "examples/paper/case1.psg",
    "examples/paper/case2.psg",
    "examples/sensors/case1_no_y.psg",
    "examples/sensors/case1_deadline.psg",
];

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("psg-certify-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|error| panic!("cannot create {}: {error}", dir.display()));
    dir
}

/// `psg solve FILE --certificate OUT`; returns the exit code.
fn solve_with_certificate(model: &str, certificate: &Path, smt: Option<&Path>) -> i32 {
    let certificate = certificate.display().to_string();
    let mut args = vec!["solve", model, "--certificate", &certificate];
    let smt = smt.map(|dir| dir.display().to_string());
    if let Some(dir) = &smt {
        args.extend(["--certificate-smt", dir]);
    }
    let output = psg(&args);
    output.status.code().unwrap_or(-1)
}

#[test]
fn every_example_gets_a_certificate_that_psg_certify_accepts() {
    let dir = scratch("examples");
    for path in files_under("examples", "psg") {
        let name = relative(&path);
        // The benchmarks have their own test, which certifies every verdict it gets
        // with a time limit (tests/it/benchmarks.rs); some of them psg does not decide.
        if SLOW.contains(&name.as_str()) || name.starts_with("examples/benchmarks/") {
            continue;
        }
        let certificate = dir.join(name.replace('/', "_") + ".json");
        let code = solve_with_certificate(&name, &certificate, None);
        assert!(code == 0 || code == 10, "{name}: psg solve exited {code}");
        let output = psg(&["certify", &name, &certificate.display().to_string()]);
        let said = text(&output.stdout);
        assert_eq!(output.status.code(), Some(0), "{name}: {said}{}", text(&output.stderr));
        let verdict = if code == 0 { "realizable" } else { "unrealizable" };
        assert!(said.contains(&format!("certificate accepted: {verdict}")), "{name}: {said}");
    }
}

#[test]
fn psg_certify_names_the_obligation_a_corrupted_certificate_breaks() {
    let dir = scratch("corrupted");
    let certificate = dir.join("example2.json");
    assert_eq!(solve_with_certificate("examples/paper/example2.psg", &certificate, None), 0);
    let original = std::fs::read_to_string(&certificate).expect("written");
    // Every successor of every memory state dropped: the first state's successors are
    // no longer covered.
    let mut document: serde_json::Value = serde_json::from_str(&original).expect("JSON");
    for state in document["controller"]["states"].as_array_mut().expect("states") {
        state["successors"] = serde_json::json!([]);
    }
    let corrupted = dir.join("corrupted.json");
    std::fs::write(&corrupted, serde_json::to_string_pretty(&document).expect("JSON")).expect("written");
    let output = psg(&["certify", "examples/paper/example2.psg", &corrupted.display().to_string()]);
    let said = text(&output.stdout);
    assert_eq!(output.status.code(), Some(3), "{said}");
    assert!(said.contains("certificate rejected: obligation \"successors of memory state 0 covered\" fails"), "{said}");
    assert!(said.contains("matches no key"), "{said}");

    // The certificate of one model does not certify another.
    let output = psg(&["certify", "examples/grid.psg", &certificate.display().to_string()]);
    assert_eq!(output.status.code(), Some(3), "{}", text(&output.stdout));
    assert!(text(&output.stdout).contains("\"well-formed\""), "{}", text(&output.stdout));

    // A file that is not a certificate.
    let output = psg(&["certify", "examples/paper/example2.psg", "examples/paper/example2.psg"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(text(&output.stderr).contains("is not a psg certificate"), "{}", text(&output.stderr));
}

/// The second solver: `PSG_SECOND_SOLVER`, or the Yices that `scripts/setup.sh`
/// unpacks into `.solvers/`, or `yices-smt2` on the PATH.
fn second_solver() -> PathBuf {
    if let Some(path) = std::env::var_os("PSG_SECOND_SOLVER") {
        return PathBuf::from(path);
    }
    let local = root().join(".solvers/yices/bin/yices-smt2");
    if local.exists() {
        return local;
    }
    let on_path = std::process::Command::new("yices-smt2").arg("--version").output();
    assert!(
        on_path.is_ok_and(|output| output.status.success()),
        "no second SMT solver: run `bash scripts/setup.sh` (it unpacks Yices into .solvers/), \
         or set PSG_SECOND_SOLVER to an SMT-LIB 2 solver"
    );
    PathBuf::from("yices-smt2")
}

/// Runs the second solver on every obligation file in `dir` and compares its answers
/// with the ones `expected.txt` lists; returns how many files it checked.
fn second_solver_agrees(dir: &Path) -> usize {
    let solver = second_solver();
    let expected = std::fs::read_to_string(dir.join("expected.txt")).expect("expected.txt");
    let mut checked = 0;
    for line in expected.lines() {
        let (file, answer) = line.split_once(' ').expect("`file answer` lines");
        let output = std::process::Command::new(&solver)
            .arg(dir.join(file))
            .output()
            .unwrap_or_else(|error| panic!("cannot run {}: {error}", solver.display()));
        let said = text(&output.stdout);
        assert_eq!(said.trim(), answer, "{}: the second solver says {said}{}", file, text(&output.stderr));
        checked += 1;
    }
    checked
}

#[test]
fn a_second_solver_confirms_the_smt_lib_obligations() {
    let dir = scratch("smt");
    for (model, code) in [
        ("examples/paper/example2.psg", 0),
        ("examples/guarded.psg", 0),
        ("examples/threshold_when.psg", 0),
        ("examples/sensors/band.psg", 10),
        ("examples/sensors/local.psg", 10),
    ] {
        let smt = dir.join(model.replace('/', "_"));
        let certificate = dir.join(model.replace('/', "_") + ".json");
        assert_eq!(solve_with_certificate(model, &certificate, Some(&smt)), code, "{model}");
        let checked = second_solver_agrees(&smt);
        assert!(checked > 0, "{model}: no obligation written");
    }
}

#[test]
fn the_second_solver_catches_a_broken_obligation() {
    // One obligation, negated in its meaning: the state formula replaced by one that
    // meets the unsafe states. The second solver must not confirm it.
    let dir = scratch("smt-broken");
    let certificate = dir.join("example2.json");
    let original = {
        assert_eq!(solve_with_certificate("examples/paper/example2.psg", &certificate, None), 0);
        std::fs::read_to_string(&certificate).expect("written")
    };
    let mut document: serde_json::Value = serde_json::from_str(&original).expect("JSON");
    document["controller"]["states"][0]["formula"] = serde_json::json!("turn == system && x >= 9");
    let broken = dir.join("broken.json");
    std::fs::write(&broken, serde_json::to_string_pretty(&document).expect("JSON")).expect("written");
    let smt = dir.join("obligations");
    let output = psg(&[
        "certify",
        "examples/paper/example2.psg",
        &broken.display().to_string(),
        "--smt",
        &smt.display().to_string(),
    ]);
    assert_eq!(output.status.code(), Some(3), "{}", text(&output.stdout));
    let solver = second_solver();
    let expected = std::fs::read_to_string(smt.join("expected.txt")).expect("expected.txt");
    let safe = expected.lines().find(|line| line.contains("memory-state-0-safe")).expect("the obligation file");
    let file = safe.split(' ').next().expect("a name");
    let output = std::process::Command::new(&solver).arg(smt.join(file)).output().expect("runs");
    assert_eq!(text(&output.stdout).trim(), "sat", "the broken obligation is satisfiable: it does not hold");
}

#[test]
fn an_unsatisfiable_init_is_reported_as_vacuous() {
    let dir = scratch("vacuous");
    let model = dir.join("empty.psg");
    std::fs::write(
        &model,
        "game empty\nenum M { a }\ninput x: int[0..3]\noutput u: M\nobserve x always\ninit x > 5\n\
         environment { when true: x' == x }\nalways not x == 2\n",
    )
    .expect("written");
    let path = model.display().to_string();
    let output = psg(&["solve", &path]);
    let said = text(&output.stdout);
    assert_eq!(output.status.code(), Some(0), "{said}");
    assert!(said.contains("realizable, vacuously: the model has no initial state"), "{said}");
    let output = psg(&["solve", &path, "--json"]);
    let document: serde_json::Value = serde_json::from_str(&text(&output.stdout)).expect("JSON");
    assert_eq!(document["vacuous"], serde_json::json!(true));
    let output = psg(&["check", &path]);
    assert!(text(&output.stderr).contains("W0107"), "{}", text(&output.stderr));
}
