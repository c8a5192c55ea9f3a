//! The REPL: scripted transcripts (`tests/repl/NAME.psgr`, one command a line, with
//! the expected output in `NAME.out`) run through `psg::repl::Session`; the binary
//! reading commands from a non-terminal stdin; the tutorial's sessions. Set
//! `UPDATE_EXPECT=1` (never under CI) to rewrite the expected files.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use psg::repl::{Options, Session, Timings, COMMANDS};

use crate::{files_under, relative, root};

fn update() -> bool {
    std::env::var_os("UPDATE_EXPECT").is_some() && std::env::var_os("CI").is_none()
}

/// Runs a script through a fresh session on a fresh thread (z3's context is per
/// thread, and what it answers can depend on the terms created before): each command
/// echoed after `> `, then what it printed.
fn transcript(script: &str) -> String {
    let script = script.to_string();
    std::thread::spawn(move || transcript_here(&script)).join().expect("the transcript thread panicked")
}

fn transcript_here(script: &str) -> String {
    let mut session = Session::new(Options { base: root(), timings: Timings::Hide, ..Options::default() });
    let mut out = String::new();
    for line in script.lines() {
        out.push_str("> ");
        out.push_str(line);
        out.push('\n');
        out.push_str(&session.execute(line).text);
    }
    out
}

fn compare(expected_path: &Path, actual: &str) {
    if update() {
        std::fs::write(expected_path, actual).expect("write the expected file");
        return;
    }
    let expected = std::fs::read_to_string(expected_path).unwrap_or_default();
    if expected != actual {
        let line = expected.lines().zip(actual.lines()).position(|(a, b)| a != b).unwrap_or(0) + 1;
        panic!(
            "{} differs from the transcript at line {line} (UPDATE_EXPECT=1 rewrites it):\n--- actual\n{actual}",
            relative(expected_path)
        );
    }
}

#[test]
fn transcripts_match() {
    // The scripts export into this directory, and `:export` makes no directories.
    std::fs::create_dir_all(root().join("target/repl-transcripts")).expect("the transcripts' output directory");
    let scripts = files_under("tests/repl", "psgr");
    assert!(scripts.len() >= 3, "{scripts:?}");
    for script in scripts {
        let text = std::fs::read_to_string(&script).expect("read the script");
        compare(&script.with_extension("out"), &transcript(&text));
    }
}

#[test]
fn every_command_has_a_transcript() {
    let mut all = String::new();
    for script in files_under("tests/repl", "psgr") {
        all.push_str(&std::fs::read_to_string(script).expect("read the script"));
    }
    for info in COMMANDS {
        let name = format!(":{}", info.name);
        assert!(
            all.lines().any(|line| line == name || line.starts_with(&format!("{name} "))),
            "no transcript uses {name}"
        );
    }
}

#[test]
fn back_restores_the_iteration_reports_exactly() {
    let mut session = Session::new(Options { base: root(), timings: Timings::Hide, ..Options::default() });
    session.execute(":load examples/paper/example2.psg");
    let before = session.execute(":preds").text;
    let first = session.execute(":step").text;
    let after_first = session.execute(":preds").text;
    let second = session.execute(":step").text;
    assert!(second.contains("verdict: realizable"), "{second}");
    session.execute(":back");
    assert_eq!(session.execute(":preds").text, after_first);
    assert_eq!(session.execute(":step").text, second);
    session.execute(":back");
    session.execute(":back");
    assert_eq!(session.execute(":preds").text, before);
    assert_eq!(session.execute(":step").text, first);
    assert_eq!(session.execute(":back").status, psg::repl::Status::Ok);
    assert_eq!(session.execute(":back").status, psg::repl::Status::Error);
}

/// Runs the psg binary with `args` from the root, `script` on its standard input.
fn repl_on_stdin(args: &[&str], script: &str) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_psg"))
        .args(args)
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start psg repl");
    child.stdin.take().expect("stdin").write_all(script.as_bytes()).expect("write the script");
    child.wait_with_output().expect("run psg repl")
}

#[test]
fn the_binary_reads_commands_from_stdin() {
    let script = ":run\n:sat (x >= 1 &&\n  x < 2)\n:quit\n:preds\n";
    let output = repl_on_stdin(&["repl", "tests/repl/blind.psg"], script);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.starts_with("loaded game blind from tests/repl/blind.psg"), "{stdout}");
    assert!(stdout.contains("verdict: unrealizable"), "{stdout}");
    // The unfinished formula continued on the next line.
    assert!(stdout.contains("sat: x = 1"), "{stdout}");
    // No prompt, no colour, nothing after :quit.
    assert!(!stdout.contains("psg>") && !stdout.contains('\x1b'), "{stdout}");
    assert!(!stdout.contains("initial\n"), "{stdout}");
    assert!(output.status.success(), "{output:?}");
}

#[test]
fn the_binary_exits_1_when_a_command_failed() {
    let output = repl_on_stdin(&["repl"], ":step\n");
    assert!(String::from_utf8_lossy(&output.stdout).contains("no model loaded"), "{output:?}");
    assert_eq!(output.status.code(), Some(1));
}

/// The tutorial's ```repl blocks, joined, are the tutorial transcript. With
/// `UPDATE_EXPECT=1` the blocks are rewritten from the transcript, each keeping its
/// number of commands.
#[test]
fn the_tutorial_is_a_tested_transcript() {
    let path = root().join("docs/tutorial.md");
    let doc = std::fs::read_to_string(&path).expect("read docs/tutorial.md");
    let script = std::fs::read_to_string(root().join("tests/repl/tutorial.psgr")).expect("read tutorial.psgr");
    let expected = transcript(&script);
    // The transcript cut into one piece per command.
    let mut pieces: Vec<String> = Vec::new();
    for line in expected.lines() {
        match pieces.last_mut() {
            Some(piece) if !line.starts_with("> ") => piece.push_str(&format!("{line}\n")),
            _ => pieces.push(format!("{line}\n")),
        }
    }
    let mut pieces = pieces.into_iter();
    let mut blocks = String::new();
    let mut rewritten = String::new();
    let mut block: Option<String> = None;
    for line in doc.lines() {
        match &mut block {
            Some(text) if line == "```" => {
                let commands = text.lines().filter(|l| l.starts_with("> ")).count();
                let fresh: String = pieces.by_ref().take(commands).collect();
                blocks.push_str(text);
                rewritten.push_str(&fresh);
                rewritten.push_str("```\n");
                block = None;
            }
            Some(text) => {
                text.push_str(line);
                text.push('\n');
            }
            None => {
                rewritten.push_str(line);
                rewritten.push('\n');
                if line == "```repl" {
                    block = Some(String::new());
                }
            }
        }
    }
    if update() {
        std::fs::write(&path, rewritten).expect("rewrite docs/tutorial.md");
        return;
    }
    assert_eq!(blocks, expected, "docs/tutorial.md's repl blocks must be the transcript of tests/repl/tutorial.psgr");
    assert_eq!(std::fs::read_to_string(root().join("tests/repl/tutorial.out")).expect("read tutorial.out"), expected);
}

/// Ctrl-C during `:run` sets the flag the terminal frontend installs; the session stops
/// before the next iteration and keeps everything done so far.
#[test]
fn an_interrupt_stops_a_run_between_iterations() {
    static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    let mut session = psg::repl::Session::new(Default::default());
    session.set_interrupt(&INTERRUPTED);
    let loaded = session.execute(":load examples/paper/example2.psg");
    assert!(loaded.text.contains("loaded game room"), "{}", loaded.text);
    INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst);
    let stopped = session.execute(":run");
    assert!(stopped.text.contains("interrupted after 0 iterations"), "{}", stopped.text);
    // The flag is consumed: the next run goes to the verdict.
    let finished = session.execute(":run");
    assert!(finished.text.contains("realizable"), "{}", finished.text);
}

/// Ctrl-C in the middle of an iteration stops z3 there (one `:step` on case 1 takes
/// seconds, seven in a debug build): the step comes back interrupted, sooner than a
/// whole step takes, with the session as it was before it, and the next commands work.
#[test]
fn an_interrupt_stops_an_iteration_in_the_middle() {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::time::{Duration, Instant};
    static INTERRUPTED: AtomicBool = AtomicBool::new(false);
    let mut session = Session::new(Options { base: root(), timings: Timings::Hide, ..Options::default() });
    session.set_interrupt(&INTERRUPTED);
    let loaded = session.execute(":load examples/paper/case1.psg");
    assert!(loaded.text.contains("loaded game case1"), "{}", loaded.text);
    let before = session.execute(":preds").text;
    let setter = std::thread::spawn(|| {
        std::thread::sleep(Duration::from_millis(300));
        INTERRUPTED.store(true, Ordering::SeqCst);
    });
    let started = Instant::now();
    let stopped = session.execute(":step");
    let interrupted_after = started.elapsed();
    setter.join().expect("the thread that interrupts");
    assert_eq!(stopped.status, psg::repl::Status::Ok);
    assert_eq!(
        stopped.text, "interrupted during iteration 1; the session is as it was at the start\n",
        "the step was not interrupted"
    );
    assert!(!INTERRUPTED.load(Ordering::SeqCst), "the session clears the flag");
    assert_eq!(session.execute(":preds").text, before);
    assert_eq!(session.execute(":game").text, "error: no abstract game yet; use :step\n");
    assert_eq!(session.execute(":back").text, "error: nothing to undo\n");
    // z3 answers again, and the same step runs to its end.
    assert_eq!(session.execute(":sat x >= 1 && x < 2").text, "sat: x = 1\n");
    let started = Instant::now();
    let step = session.execute(":step");
    let whole_step = started.elapsed();
    assert!(step.text.starts_with("iteration 1: 21 predicates"), "{}", step.text);
    assert!(!step.text.contains("interrupted"), "{}", step.text);
    assert!(
        interrupted_after < whole_step,
        "interrupted after {interrupted_after:?}, a whole step takes {whole_step:?}"
    );
    assert_ne!(session.execute(":preds").text, before);
    assert_eq!(session.execute(":back").text, "back to the start with 21 predicates\n");
    assert_eq!(session.execute(":preds").text, before);
}

#[test]
fn the_exported_controller_is_the_one_psg_solve_writes() {
    let dir = std::env::temp_dir().join(format!("psg-repl-controller-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    let (from_repl, from_solve) = (dir.join("repl.json"), dir.join("solve.json"));
    let script = format!(":load examples/paper/example2.psg\n:run\n:export strategy {}\n", from_repl.display());
    let out = transcript(&script);
    assert!(out.contains("realizable"), "{out}");
    let solved = Command::new(env!("CARGO_BIN_EXE_psg"))
        .current_dir(root())
        .args(["solve", "examples/paper/example2.psg", "--strategy"])
        .arg(&from_solve)
        .output()
        .expect("run psg solve");
    assert_eq!(solved.status.code(), Some(0));
    let read = |path: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(path).expect("the controller file")).expect("JSON")
    };
    let controller = read(&from_repl);
    assert!(controller["sets"].as_array().is_some_and(|sets| !sets.is_empty()), "{controller:#}");
    assert_eq!(controller, read(&from_solve));
}

#[test]
fn the_exported_certificate_is_the_one_psg_solve_writes_and_psg_certify_accepts() {
    let dir = std::env::temp_dir().join(format!("psg-repl-certificate-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    let (from_repl, from_solve) = (dir.join("repl.json"), dir.join("solve.json"));
    let script = format!(":load examples/sensors/band.psg\n:run\n:export certificate {}\n", from_repl.display());
    let out = transcript(&script);
    assert!(out.contains("unrealizable"), "{out}");
    let solved = Command::new(env!("CARGO_BIN_EXE_psg"))
        .current_dir(root())
        .args(["solve", "examples/sensors/band.psg", "--certificate"])
        .arg(&from_solve)
        .output()
        .expect("run psg solve");
    assert_eq!(solved.status.code(), Some(10));
    let repl_text = std::fs::read_to_string(&from_repl).expect("the REPL's certificate");
    assert_eq!(repl_text, std::fs::read_to_string(&from_solve).expect("psg solve's certificate"));
    let certified = Command::new(env!("CARGO_BIN_EXE_psg"))
        .current_dir(root())
        .arg("certify")
        .arg("examples/sensors/band.psg")
        .arg(&from_repl)
        .output()
        .expect("run psg certify");
    assert_eq!(certified.status.code(), Some(0), "{}", String::from_utf8_lossy(&certified.stdout));
}

#[test]
fn a_session_can_build_the_whole_game() {
    let run = |whole_game: bool| {
        std::thread::spawn(move || {
            let mut session =
                Session::new(Options { base: root(), timings: Timings::Hide, whole_game, ..Options::default() });
            session.execute(":load examples/sensors/local.psg");
            let run = session.execute(":run").text;
            (run, session.execute(":game").text)
        })
        .join()
        .expect("the session thread panicked")
    };
    let (part, part_game) = run(false);
    let (whole, whole_game) = run(true);
    assert!(part.contains("iteration 6: 20 predicates, 65 abstract states"), "{part}");
    assert!(part_game.contains("not built"), "{part_game}");
    // The whole game has more knowledge sets for the same predicates.
    assert!(whole.contains("iteration 6: 20 predicates, 175 abstract states"), "{whole}");
    assert!(whole.contains("verdict: unrealizable"), "{whole}");
    assert!(!whole_game.contains("not built"), "{whole_game}");
}

/// Issue 25, item 11: no export overwrites a file the session read a model from
/// (`:export tree m.psg` turned the model into a DOT file), with the failure `psg solve`
/// gives, and none makes a missing directory.
#[test]
fn exports_refuse_the_sessions_models_and_make_no_directories() {
    let dir = std::env::temp_dir().join(format!("psg-repl-exports-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    let model = dir.join("m.psg");
    let original = std::fs::read_to_string(root().join("examples/paper/example2.psg")).expect("example 2");
    std::fs::write(&model, &original).expect("the model");
    let other = dir.join("other.psg");
    std::fs::write(&other, crate::BLIND).expect("another model");
    let session_dir = dir.clone();
    std::thread::spawn(move || {
        let mut session = Session::new(Options { base: session_dir, timings: Timings::Hide, ..Options::default() });
        assert!(session.execute(":load other.psg").text.contains("loaded game blind"));
        assert!(session.execute(":load m.psg").text.contains("loaded game"));
        let refused = |session: &mut Session, command: &str| {
            let output = session.execute(command);
            assert_eq!(output.status, psg::repl::Status::Error, "{command}: {}", output.text);
            let said = &output.text;
            assert!(said.starts_with("error[psg::input-as-output]: the output file "), "{command}: {said}");
            assert!(said.contains("  = help: choose another output path"), "{command}: {said}");
            assert_eq!(std::fs::read_to_string(&model).unwrap_or_default(), original, "{command}: the model is intact");
        };
        // After the first iteration there is a counterexample tree (the issue's case).
        assert!(session.execute(":step").text.contains("iteration"));
        assert_eq!(session.execute(":export tree tree.dot").status, psg::repl::Status::Ok, "a tree to export");
        refused(&mut session, ":export tree m.psg");
        refused(&mut session, ":export game m.psg");
        let run = session.execute(":run");
        assert!(run.text.contains("realizable"), "{}", run.text);
        let spelled_otherwise = format!(":export game {}/./m.psg", dir.display());
        for command in [
            ":export certificate m.psg",
            ":export strategy ./m.psg",
            ":plot m.psg",
            &spelled_otherwise,
            // A model loaded earlier in the session is an input too.
            ":export certificate other.psg",
        ] {
            refused(&mut session, command);
        }
        for command in [":export game no-such-dir/game.dot", ":plot no-such-dir/run.svg"] {
            let output = session.execute(command);
            assert_eq!(output.status, psg::repl::Status::Error, "{command}: {}", output.text);
            assert!(
                output.text.starts_with("error[psg::unwritable-output]: cannot write no-such-dir/"),
                "{}",
                output.text
            );
            assert!(output.text.contains("does not exist"), "{command}: {}", output.text);
        }
        assert!(!dir.join("no-such-dir").exists(), "no directory is made");
        let output = session.execute(":export certificate c.json");
        assert_eq!(output.status, psg::repl::Status::Ok, "{}", output.text);
        assert_eq!(std::fs::read_to_string(&model).unwrap_or_default(), original, "the model is intact");
        assert_eq!(std::fs::read_to_string(&other).unwrap_or_default(), crate::BLIND, "the other model too");
    })
    .join()
    .expect("the session thread panicked");
}

/// Under `auto` a step may hand over to the other engine; `:back` undoes that too, and
/// the step taken again is the one taken before (on the countdown product, the 17th
/// step ends the fixpoint's slice and hands over to abstraction refinement).
#[test]
fn back_undoes_an_auto_hand_over() {
    std::thread::spawn(|| {
        let options = Options {
            base: root(),
            timings: Timings::Hide,
            engine: psg::engine::EngineChoice::Auto,
            ..Options::default()
        };
        let mut session = Session::new(options);
        let loaded = session.execute(":load examples/benchmarks/countdown-product.psg").text;
        assert!(!loaded.starts_with("error"), "{loaded}");
        session.execute(":step 16");
        let handing_over = session.execute(":step").text;
        assert!(handing_over.contains("abstraction refinement takes over"), "{handing_over}");
        let after = session.execute(":step").text;
        session.execute(":back");
        session.execute(":back");
        assert_eq!(session.execute(":step").text, handing_over);
        assert_eq!(session.execute(":step").text, after);
    })
    .join()
    .expect("the session thread panicked");
}
