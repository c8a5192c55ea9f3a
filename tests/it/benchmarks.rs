//! The verdicts of the benchmarks in `examples/benchmarks/` (and its `partial/`
//! folder): the public games of infinite-state synthesis, written as psg models. Each
//! file has one line `// expect: realizable` or `// expect: unrealizable`; this test
//! runs the built `psg solve --json --timeout 60 FILE` on every file, one after the
//! other, asserts the verdict, and has `psg certify` accept the verdict's certificate
//! again from the model alone. Nothing is skipped: a file psg does not decide
//! within the time (inconclusive) counts as a failure, and the failure lists every
//! file with what it expected, what it got and how long it took, so one run shows
//! where the engines stand. `PSG_BENCHMARKS=SUBSTRING` runs only the files whose path
//! contains SUBSTRING.
//!
//! A file psg is known not to decide yet carries a second line `// open: WHY`. For it
//! the test runs with `OPEN_TIMEOUT` and asserts only that psg gives no *wrong*
//! verdict (inconclusive is what it expects); if psg decides it correctly the test
//! fails too, asking for the line to go, so the list of open games stays true.
//!
//! psg does not always stop at its `--timeout` (a z3 call or a certificate check can
//! run past it: Cinderella took up to 390 s with `--timeout 60` in the debug build), so
//! the test kills a run that is still going `GRACE` seconds after the timeout and
//! reports that too, to keep the test's time bounded.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use super::{files_under, relative, root, text};

/// Seconds `psg solve` gets per file.
const TIMEOUT: u64 = 120;

/// Seconds past `TIMEOUT` after which the run is killed.
const GRACE: u64 = 30;

/// Seconds `psg solve` gets on a file marked `// open:`: enough to catch a wrong verdict
/// that comes early, without spending CI's time on a run known not to finish.
const OPEN_TIMEOUT: u64 = 10;

/// Why the file is open (its `// open:` line), if it is.
fn open(source: &str) -> Option<String> {
    source
        .lines()
        .filter_map(|line| line.trim().strip_prefix("//"))
        .find_map(|comment| comment.trim().strip_prefix("open:").map(|why| why.trim().to_string()))
}

/// The verdict the file's `// expect:` line names.
fn expected(name: &str, source: &str) -> Result<&'static str, String> {
    let lines: Vec<&str> = source
        .lines()
        .filter_map(|line| line.trim().strip_prefix("//"))
        .filter_map(|comment| comment.trim().strip_prefix("expect:"))
        .collect();
    match lines.as_slice() {
        [word] => match word.trim() {
            "realizable" => Ok("realizable"),
            "unrealizable" => Ok("unrealizable"),
            other => Err(format!("{name}: `// expect: {other}` is neither realizable nor unrealizable")),
        },
        [] => Err(format!("{name}: no `// expect:` line")),
        _ => Err(format!("{name}: {} `// expect:` lines", lines.len())),
    }
}

/// What `psg solve --json` said: the verdict (with the reason when inconclusive), or
/// why there was none.
fn solve(path: &Path, timeout: u64, certificate: &Path) -> (String, f64) {
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_psg"))
        .args(["solve", "--json", "--timeout", &timeout.to_string()])
        .arg("--certificate")
        .arg(certificate)
        .arg(path)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|error| panic!("cannot run psg: {error}"));
    let reader = |mut pipe: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            let _ = pipe.read_to_end(&mut bytes);
            bytes
        })
    };
    let stdout = reader(Box::new(child.stdout.take().expect("piped stdout")));
    let stderr = reader(Box::new(child.stderr.take().expect("piped stderr")));
    let deadline = Duration::from_secs(timeout + GRACE);
    let mut killed = false;
    let status = loop {
        if let Some(status) = child.try_wait().expect("waits for psg") {
            break status;
        }
        if start.elapsed() > deadline {
            let _ = child.kill();
            killed = true;
            break child.wait().expect("waits for psg");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let seconds = start.elapsed().as_secs_f64();
    let stdout = stdout.join().unwrap_or_default();
    let stderr = stderr.join().unwrap_or_default();
    if killed {
        return (format!("no answer: killed {GRACE} s after its --timeout {timeout} had passed"), seconds);
    }
    let code = status.code();
    let said = match serde_json::from_slice::<serde_json::Value>(&stdout) {
        Ok(json) => {
            let verdict = json["verdict"].as_str().unwrap_or("no verdict").to_string();
            let expected_code = match verdict.as_str() {
                "realizable" => Some(0),
                "unrealizable" => Some(10),
                "inconclusive" => Some(20),
                _ => None,
            };
            if code != expected_code {
                format!("{verdict} but exit code {code:?}")
            } else if verdict == "inconclusive" {
                let kind = json["reason_kind"].as_str().unwrap_or("?");
                let reason = json["reason"].as_str().unwrap_or("");
                format!("inconclusive ({kind}: {})", reason.chars().take(100).collect::<String>())
            } else {
                verdict
            }
        }
        Err(_) => format!(
            "no JSON (exit code {code:?}): {}",
            text(&stderr).lines().next().unwrap_or("").chars().take(100).collect::<String>()
        ),
    };
    (said, seconds)
}

#[test]
fn benchmarks_get_the_verdicts_their_files_expect() {
    let mut files = files_under("examples/benchmarks", "psg");
    assert!(files.len() >= 17, "expected the benchmark suite in examples/benchmarks, found {files:?}");
    if let Ok(filter) = std::env::var("PSG_BENCHMARKS") {
        files.retain(|path| relative(path).contains(&filter));
    }
    let mut report = Vec::new();
    let mut failed = 0;
    let mut total = 0.0;
    for path in &files {
        let name = relative(path);
        let source = std::fs::read_to_string(path).unwrap_or_else(|error| panic!("{name}: {error}"));
        let open = open(&source);
        let timeout = if open.is_some() { OPEN_TIMEOUT } else { TIMEOUT };
        let (expect, said, seconds) = match expected(&name, &source) {
            Ok(expect) => {
                let certificate = std::env::temp_dir().join(format!(
                    "psg-benchmark-{}-{}.json",
                    std::process::id(),
                    name.replace('/', "_")
                ));
                let (mut said, seconds) = solve(path, timeout, &certificate);
                // A verdict's certificate, checked again from the model alone by `psg certify`.
                if said == "realizable" || said == "unrealizable" {
                    let output = Command::new(env!("CARGO_BIN_EXE_psg"))
                        .arg("certify")
                        .arg(path)
                        .arg(&certificate)
                        .current_dir(root())
                        .output()
                        .unwrap_or_else(|error| panic!("cannot run psg certify: {error}"));
                    if !text(&output.stdout).contains(&format!("certificate accepted: {said}")) {
                        said = format!("{said}, but psg certify says: {}", text(&output.stdout).trim());
                    }
                }
                let _ = std::fs::remove_file(&certificate);
                (expect.to_string(), said, seconds)
            }
            Err(problem) => ("?".to_string(), problem, 0.0),
        };
        total += seconds;
        let ok = match &open {
            // Not decided is what an open file expects; the right verdict means the
            // `// open:` line is out of date, a wrong one is a bug either way.
            Some(_) => said.starts_with("inconclusive") || said.starts_with("no answer"),
            None => said == expect,
        };
        let expect = match &open {
            Some(why) => format!("no verdict yet (open: {why}; {expect} when decided)"),
            None => expect,
        };
        if !ok {
            failed += 1;
        }
        let line =
            format!("{} {name}: expected {expect}, psg says {said}, {seconds:.2} s", if ok { "ok  " } else { "FAIL" });
        eprintln!("benchmarks: {line}");
        report.push(line);
    }
    assert!(
        failed == 0,
        "{failed} of {} benchmarks without the expected verdict ({total:.1} s in all):\n{}",
        files.len(),
        report.join("\n")
    );
}
