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
        // System updates: the successor obligations say `sp@1 = sp@0 + 1`.
        ("examples/setpoint.psg", 0),
        // A reach goal: the ranking's obligations beside the controller's, one
        // successor copy per letter.
        ("examples/reach_dock.psg", 0),
        // A Büchi goal: the recurrence layers' obligations beside the controller's; a
        // co-Büchi goal: the persistence levels', two environment successors in one.
        ("examples/patrol.psg", 0),
        ("examples/settle.psg", 0),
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

/// `psg certify MODEL FILE` with a bound on how long it may take (a hang fails the
/// test instead of stalling it): the exit code, stdout, stderr.
fn certify_within(model: &str, file: &Path, bound: std::time::Duration) -> (Option<i32>, String, String) {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_psg"))
        .args(["certify", model, &file.display().to_string()])
        .current_dir(root())
        .env("NO_COLOR", "1")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("runs");
    let started = std::time::Instant::now();
    while child.try_wait().expect("waits").is_none() {
        if started.elapsed() > bound {
            let _ = child.kill();
            panic!("psg certify {model} {} ran longer than {bound:?}", file.display());
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let output = child.wait_with_output().expect("output");
    (output.status.code(), text(&output.stdout), text(&output.stderr))
}

/// Issue 25, item 9: certificate formulas used to be pasted into the model's source,
/// so a formula could close its expression and declare an input; the checker then
/// lowered a formula over a variable the game does not have, and `psg certify`
/// panicked (exit 101). Each formula is now parsed as one expression: a declaration
/// is a syntax error in that formula, named by its place in the file.
#[test]
fn a_certificate_formula_cannot_declare_an_input() {
    let dir = scratch("injection");
    let certificate = dir.join("example2.json");
    assert_eq!(solve_with_certificate("examples/paper/example2.psg", &certificate, None), 0);
    let original: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&certificate).expect("written")).expect("JSON");
    // The second pair kept the number of pasted specifications (a block comment
    // swallows the seam between two formulas), which is what made the old checker
    // accept the declaration and panic.
    let attempts = [
        ("x >= 0\ninput y : real", None),
        ("x >= 0\n)\ninput zz: real\nobserve zz always\nalways not (zz > 0 || /*", Some("*/ zz > 1")),
    ];
    for (index, (formula, fact)) in attempts.into_iter().enumerate() {
        let mut document = original.clone();
        document["controller"]["states"][0]["formula"] = serde_json::json!(formula);
        if let Some(fact) = fact {
            document["controller"]["states"][0]["successors"][0]["observation"]["facts"][0]["formula"] =
                serde_json::json!(fact);
        }
        let injected = dir.join(format!("injected-{index}.json"));
        std::fs::write(&injected, serde_json::to_string_pretty(&document).expect("JSON")).expect("written");
        let (code, said, errors) =
            certify_within("examples/paper/example2.psg", &injected, std::time::Duration::from_secs(120));
        assert_eq!(code, Some(3), "{formula:?}: {said}{errors}");
        assert!(said.contains("obligation \"well-formed\" fails"), "{said}");
        assert!(said.contains("controller.states[0].formula"), "the formula's place is named: {said}");
        assert!(!said.contains("declaration"), "the error is worded for a formula: {said}");
        assert!(!errors.contains("panicked"), "{errors}");
    }
}

/// Issue 25, item 7: a trace value of a million digits took minutes to reject (its
/// exact rational was built and computed with first). The reader refuses it by its
/// length, as a file psg does not read (exit 2), naming where it is.
#[test]
fn a_value_of_a_million_digits_is_refused_by_its_length() {
    let dir = scratch("million");
    let certificate = dir.join("hopeless.json");
    assert_eq!(solve_with_certificate("examples/sensors/hopeless.psg", &certificate, None), 10);
    let mut document: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&certificate).expect("written")).expect("JSON");
    let values = document["counter_strategy"]["traces"][0]["states"][0]["values"].as_object_mut().expect("values");
    let (name, value) = values
        .iter_mut()
        .find(|(_, value)| value.as_str().is_some_and(|text| text.parse::<i64>().is_ok()))
        .expect("a numeric value");
    *value = serde_json::json!("7".repeat(1_000_000));
    let name = name.clone();
    let huge = dir.join("huge.json");
    std::fs::write(&huge, serde_json::to_string(&document).expect("JSON")).expect("written");
    let (code, said, errors) =
        certify_within("examples/sensors/hopeless.psg", &huge, std::time::Duration::from_secs(60));
    assert_eq!(code, Some(2), "{said}{errors}");
    assert!(errors.contains("psg::certificate-limit"), "{errors}");
    assert!(
        errors.contains(&format!("counter_strategy.traces[0].states[0].values.{name} has 1000000 characters")),
        "{errors}"
    );
}

/// The other limits of the reader, end to end: a file over the size limit is refused
/// before it is read (a sparse file of 65 MiB), and a formula nested past the limit
/// or over the size limit is refused by its place, all as exit 2.
#[test]
fn files_and_formulas_over_the_readers_limits_are_refused() {
    let dir = scratch("limits");
    let large = dir.join("large.json");
    let file = std::fs::File::create(&large).expect("created");
    file.set_len(65 << 20).expect("sized");
    let (code, _, errors) = certify_within("examples/paper/example2.psg", &large, std::time::Duration::from_secs(60));
    assert_eq!(code, Some(2), "{errors}");
    assert!(
        errors.contains("psg::certificate-limit") && errors.contains("more than the limit of 67108864"),
        "{errors}"
    );

    let certificate = dir.join("example2.json");
    assert_eq!(solve_with_certificate("examples/paper/example2.psg", &certificate, None), 0);
    let original: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&certificate).expect("written")).expect("JSON");
    let deep = format!("{}x >= 0{}", "(".repeat(300), ")".repeat(300));
    let long = vec!["x >= 0"; 200_000].join(" && ");
    for (formula, says) in [(deep, "nested more than 256 levels"), (long, "more than the limit of 1048576")] {
        let mut document = original.clone();
        document["controller"]["states"][1]["formula"] = serde_json::json!(formula);
        let over = dir.join("over.json");
        std::fs::write(&over, serde_json::to_string(&document).expect("JSON")).expect("written");
        let (code, _, errors) =
            certify_within("examples/paper/example2.psg", &over, std::time::Duration::from_secs(60));
        assert_eq!(code, Some(2), "{errors}");
        assert!(errors.contains("controller.states[1].formula") && errors.contains(says), "{errors}");
    }
}
