//! The real terminal program under tmux: tab completion of commands at the prompt,
//! Ctrl-C dropping the line being typed with the session intact, Ctrl-C during a long
//! `:step` stopping z3 in the middle of the iteration (the signal handler, the watcher
//! thread and z3's interrupt together), and Ctrl-D leaving. (The finer points of
//! interrupts are tested on the session in `repl.rs`.) tmux is installed by
//! `scripts/setup.sh`.

use std::process::Command;
use std::time::{Duration, Instant};

use super::root;

struct Tmux {
    socket: String,
}

impl Tmux {
    fn run(&self, args: &[&str]) -> String {
        let output = Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .unwrap_or_else(|error| panic!("tmux is needed for this test (run scripts/setup.sh): {error}"));
        String::from_utf8_lossy(&output.stdout).into_owned()
    }

    fn screen(&self) -> String {
        self.run(&["capture-pane", "-p", "-t", "repl", "-S", "-200"])
    }

    fn keys(&self, keys: &[&str]) {
        let mut args = vec!["send-keys", "-t", "repl"];
        args.extend(keys);
        self.run(&args);
    }

    /// Waits until the screen satisfies `done`, or fails with what it shows.
    fn wait_for(&self, what: &str, done: impl Fn(&str) -> bool) -> String {
        let started = Instant::now();
        loop {
            let screen = self.screen();
            if done(&screen) {
                return screen;
            }
            assert!(started.elapsed() < Duration::from_secs(60), "waited 60 s for {what}; the screen shows:\n{screen}");
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = Command::new("tmux").arg("-L").arg(&self.socket).arg("kill-server").output();
    }
}

#[test]
fn completion_and_ctrl_c_in_the_real_terminal() {
    let home = std::env::temp_dir().join(format!("psg-tmux-{}", std::process::id()));
    std::fs::create_dir_all(&home).unwrap_or_else(|error| panic!("{error}"));
    let model = root().join("examples/paper/example2.psg");
    let command = format!(
        "env HOME={home} XDG_CACHE_HOME={home} NO_COLOR=1 {bin} repl {model}",
        home = home.display(),
        bin = env!("CARGO_BIN_EXE_psg"),
        model = model.display()
    );
    let tmux = Tmux { socket: format!("psg-test-{}", std::process::id()) };
    tmux.run(&["new-session", "-d", "-s", "repl", "-x", "150", "-y", "50", &command]);
    tmux.wait_for("the prompt", |screen| screen.contains("psg>"));

    // Tab completes a command name.
    tmux.keys(&[":ru", "Tab"]);
    tmux.wait_for("the completion of :ru", |screen| screen.lines().any(|line| line.trim_end().ends_with("psg> :run")));

    // Ctrl-C drops the half-typed line, and the session goes on.
    tmux.keys(&["C-u", ":pre", "C-c"]);
    let screen = tmux.wait_for("the Ctrl-C message", |screen| screen.contains("the line is dropped"));
    let prompts_before = screen.matches("psg>").count();
    tmux.keys(&[":step", "Enter"]);
    let screen = tmux.wait_for("the first iteration", |screen| {
        screen.contains("iteration 1:") && screen.matches("psg>").count() > prompts_before
    });
    assert!(screen.contains("x < 7"), "{screen}");
    let prompts_before = screen.matches("psg>").count();
    tmux.keys(&[":preds", "Enter"]);
    let screen = tmux.wait_for("the predicate list", |screen| {
        screen.matches("psg>").count() > prompts_before && screen.contains("turn == system")
    });
    assert!(screen.contains("precondition at iteration 1"), "{screen}");

    // Ctrl-C while a `:step` runs stops it in the middle; the predicates are those
    // before it. Case 1's second iteration builds most of its game (a second in a
    // release build, many in a debug one).
    let case1 = root().join("examples/paper/case1.psg");
    let prompts_before = screen.matches("psg>").count();
    tmux.keys(&[&format!(":load {}", case1.display()), "Enter"]);
    let screen = tmux.wait_for("case 1 loaded", |screen| {
        screen.contains("loaded game case1") && screen.matches("psg>").count() > prompts_before
    });
    let prompts_before = screen.matches("psg>").count();
    tmux.keys(&[":step", "Enter"]);
    let screen = tmux.wait_for("case 1's first iteration", |screen| {
        screen.contains("iteration 1: 21 predicates") && screen.matches("psg>").count() > prompts_before
    });
    let prompts_before = screen.matches("psg>").count();
    tmux.keys(&[":step", "Enter"]);
    std::thread::sleep(Duration::from_millis(300));
    tmux.keys(&["C-c"]);
    let screen = tmux.wait_for("the interrupted step", |screen| {
        screen.contains("interrupted during iteration 2; the session is as it was after iteration 1")
            && screen.matches("psg>").count() > prompts_before
    });
    // The Ctrl-C reached the running command, not the line editor.
    assert_eq!(screen.matches("the line is dropped").count(), 1, "{screen}");
    let prompts_before = screen.matches("psg>").count();
    tmux.keys(&[":preds", "Enter"]);
    let screen = tmux.wait_for("the predicates of case 1", |screen| {
        screen.matches("psg>").count() > prompts_before
            && screen.rsplit("psg> :preds").next().is_some_and(|listed| listed.contains("psg>"))
    });
    // The first refinement's predicates are there, and nothing of the interrupted one.
    let listed = screen.rsplit("psg> :preds").next().unwrap_or_default();
    assert!(listed.contains("precondition at iteration 1") && !listed.contains("at iteration 2"), "{screen}");
    // Ctrl-D quits: the tmux session ends with the program.
    tmux.keys(&["C-d"]);
    let started = Instant::now();
    while tmux.run(&["list-sessions"]).contains("repl") {
        assert!(started.elapsed() < Duration::from_secs(20), "psg repl did not quit on Ctrl-D");
        std::thread::sleep(Duration::from_millis(100));
    }
    let _ = std::fs::remove_dir_all(&home);
}
