//! End-to-end tests of the `psg` program: exit codes, output streams and formats.

use super::{psg, root, text};

#[test]
fn check_prints_one_summary_line_per_good_file() {
    let output = psg(&["check", "examples/paper/example2.psg", "examples/paper/case1.psg"]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let stdout = text(&output.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 2, "{stdout}");
    assert!(
        lines[0].starts_with("examples/paper/example2.psg: ok (game room: 2 inputs, 1 output, 4 letters"),
        "{stdout}"
    );
}

#[test]
fn check_reports_every_diagnostic_and_exits_1() {
    let output = psg(&["check", "tests/ui/E0102_undeclared_name.psg", "examples/paper/example2.psg"]);
    assert_eq!(output.status.code(), Some(1));
    let stderr = text(&output.stderr);
    assert!(stderr.contains("[E0102] Error"), "{stderr}");
    assert!(stderr.contains("tests/ui/E0102_undeclared_name.psg:"), "{stderr}");
    // The good file is still checked and summarised.
    assert!(text(&output.stdout).contains("examples/paper/example2.psg: ok"));
}

#[test]
fn check_json_prints_one_object_per_diagnostic() {
    let output = psg(&["check", "--format", "json", "tests/ui/E0102_undeclared_name.psg"]);
    assert_eq!(output.status.code(), Some(1));
    let stdout = text(&output.stdout);
    let first = stdout.lines().next().unwrap_or_default();
    let value: serde_json::Value = serde_json::from_str(first).unwrap_or_else(|error| panic!("{error}: {first}"));
    assert_eq!(value["code"], "E0102");
    assert_eq!(value["severity"], "error");
    assert!(value["labels"][0]["start"]["line"].as_u64().unwrap_or(0) >= 1);
    assert_eq!(value["file"], "tests/ui/E0102_undeclared_name.psg");
}

#[test]
fn unreadable_files_exit_2() {
    let output = psg(&["check", "no/such/file.psg"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(text(&output.stderr).contains("cannot read no/such/file.psg"));
}

#[test]
fn ir_of_example2_matches_the_expected_dump() {
    let output = psg(&["ir", "examples/paper/example2.psg"]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let expected_path = root().join("tests/expected/example2.ir");
    let actual = text(&output.stdout);
    if std::env::var_os("UPDATE_EXPECT").is_some() && std::env::var_os("CI").is_none() {
        std::fs::write(&expected_path, &actual).unwrap_or_else(|error| panic!("{error}"));
    }
    let expected = std::fs::read_to_string(&expected_path).unwrap_or_default();
    assert_eq!(actual, expected);
}

#[test]
fn fmt_check_tells_formatted_from_unformatted() {
    assert_eq!(psg(&["fmt", "--check", "examples/paper/example2.psg"]).status.code(), Some(0));
    let dir = std::env::temp_dir().join(format!("psg-fmt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|error| panic!("{error}"));
    let messy = dir.join("messy.psg");
    std::fs::write(&messy, "enum M{a,b}\noutput u:M\ninput x:real\nobserve x always\ninit x==0\nenvironment{when u==a:x'==x+1}\nalways not x>=3 // bad\n")
        .unwrap_or_else(|error| panic!("{error}"));
    let path = messy.to_string_lossy().to_string();
    assert_eq!(psg(&["fmt", "--check", &path]).status.code(), Some(1));
    let printed = text(&psg(&["fmt", &path]).stdout);
    assert!(printed.contains("environment {\n  when u == a: x' == x + 1\n}\n"), "{printed}");
    assert!(printed.contains("always not x >= 3  // bad\n"), "{printed}");
    assert_eq!(psg(&["fmt", "--write", &path]).status.code(), Some(0));
    assert_eq!(psg(&["fmt", "--check", &path]).status.code(), Some(0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fmt_refuses_files_with_syntax_errors() {
    let output = psg(&["fmt", "tests/ui/E0002_single_equals_in_init.psg"]);
    assert_eq!(output.status.code(), Some(1));
    assert!(text(&output.stderr).contains("[E0002]"));
    assert!(output.stdout.is_empty());
}

#[test]
fn version_names_the_z3_release_psg_runs_with() {
    let output = psg(&["--version"]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let stdout = text(&output.stdout);
    let z3_line = stdout.lines().find_map(|line| line.strip_prefix("z3 ")).unwrap_or_else(|| panic!("{stdout}"));
    let release: Vec<u32> =
        z3_line.split('.').map(|part| part.parse().unwrap_or_else(|_| panic!("{stdout}"))).collect();
    assert_eq!(release.len(), 3, "{stdout}");
    // scripts/setup.sh installs Z3 4.15 into .z3/ when the system's is too old for psg
    // (4.13.3); the build then links it.
    let minimum = if root().join(".z3/z3/lib").is_dir() { [4, 15, 0] } else { [4, 13, 3] };
    assert!(
        release.as_slice() >= minimum.as_slice(),
        "psg runs with z3 {z3_line}, older than {minimum:?}: run scripts/setup.sh"
    );
}
