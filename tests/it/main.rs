//! The integration tests: one binary, driven by the files in `examples/` and
//! `tests/ui/`.

mod as_written;
mod benchmarks;
mod certify;
mod cli;
mod codegen;
mod differential;
mod docs;
mod editors;
mod examples;
mod fuzz;
mod hostile;
mod import;
mod knowledge;
mod language;
mod lasso;
mod lean;
mod limits;
mod lowering;
mod lsp;
mod miette;
mod reach;
mod recurrence;
mod repl;
mod repl_terminal;
mod robustness;
mod sensors;
mod simulate;
mod solve;
mod ui;
mod verdicts;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Example 2 with `x` hidden and a robot that moves x by +1 or +2 (right) or by -1 or
/// -2 (left), the environment choosing how much. Safe is 1 < x < 7, starting at 4.
/// Blind, the controller plays a fixed sequence of letters; after k moves the possible
/// values of x form an interval of k + 1 integers, and every sequence of three letters
/// reaches 7 or 1: right gives {5, 6}; right again reaches 7; left gives {3, 4, 5},
/// then right reaches 7 and left reaches 1; a first left is symmetric. Unrealizable.
/// (With `observe x always` it is realizable: go right below 4, left above.)
pub const BLIND: &str = "\
game blind

enum Move { right, left }

input x: real
output u: Move

observe x never

init x == 4 && u == right

environment {
  when u == right: x' == x + 1 || x' == x + 2
  when u == left:  x' == x - 1 || x' == x - 2
}

always not (x >= 7 || x <= 1)
";

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every file with `extension` under `dir` (relative to the root), sorted.
pub fn files_under(dir: &str, extension: &str) -> Vec<PathBuf> {
    fn walk(dir: &Path, extension: &str, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(&path, extension, out);
            } else if path.extension().is_some_and(|e| e == extension) {
                out.push(path);
            }
        }
    }
    let mut out = Vec::new();
    walk(&root().join(dir), extension, &mut out);
    out.sort();
    out
}

/// The path relative to the root, with forward slashes, for messages and snapshots.
/// Compares what `render` makes of each file with the golden file beside it (same
/// name, `.stderr`), or rewrites the golden files under `UPDATE_EXPECT=1` (never on CI).
/// Panics with every difference at once.
pub fn matches_golden_files(files: Vec<PathBuf>, render: impl Fn(&Path) -> String) {
    let update = std::env::var_os("UPDATE_EXPECT").is_some() && std::env::var_os("CI").is_none();
    let mut failures = Vec::new();
    for path in files {
        let actual = render(&path);
        let expected_path = path.with_extension("stderr");
        if update {
            std::fs::write(&expected_path, &actual).unwrap_or_else(|error| panic!("{error}"));
            continue;
        }
        match std::fs::read_to_string(&expected_path) {
            Ok(expected) if expected == actual => {}
            Ok(expected) => failures.push(format!(
                "{}: diagnostics differ\n--- expected\n{expected}\n--- actual\n{actual}",
                relative(&path)
            )),
            Err(_) => failures.push(format!("{}: no expected output; run UPDATE_EXPECT=1 cargo test", relative(&path))),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

pub fn relative(path: &Path) -> String {
    path.strip_prefix(root()).unwrap_or(path).to_string_lossy().replace('\\', "/")
}

/// Writes `source` as `name` in a temporary directory of this test process, named
/// after `suite`, and returns its path.
pub fn write_temp_model(suite: &str, name: &str, source: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("psg-{suite}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|error| panic!("{error}"));
    let path = dir.join(name);
    std::fs::write(&path, source).unwrap_or_else(|error| panic!("{error}"));
    path
}

/// Runs the `psg` program from the repository root, without colours.
pub fn psg(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_psg"))
        .args(args)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .output()
        .unwrap_or_else(|error| panic!("cannot run psg: {error}"))
}

/// Program output as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}
