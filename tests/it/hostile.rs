//! Hostile input and faults (issue 13): deep nesting and long chains, huge constants,
//! definition blow-up, closed and full output streams, bad numeric flags, outputs that
//! would overwrite an input. Nothing may crash, hang or lose a file.

use std::path::PathBuf;

use super::{psg, text};

/// A model whose specification is `spec`, written to a fresh file.
fn model_with_spec(name: &str, spec: &str) -> PathBuf {
    write_model(
        name,
        &format!(
            "game g\nenum M {{ a, b }}\ninput x: int\noutput u: M\nobserve x always\ninit x == 0 && u == a\n\
             environment {{\n  when u == a: x' == x + 1\n  when u == b: x' == x - 1\n}}\nalways not {spec}\n"
        ),
    )
}

fn write_model(name: &str, source: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("psg-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|error| panic!("{error}"));
    let path = dir.join(name);
    std::fs::write(&path, source).unwrap_or_else(|error| panic!("{error}"));
    path
}

fn run(args: &[&str], path: &std::path::Path) -> std::process::Output {
    let mut all: Vec<&str> = args.to_vec();
    let path = path.to_string_lossy().into_owned();
    all.push(&path);
    psg(&all)
}

/// The program ended by itself with one of `codes`: no panic (101), no abort (134),
/// no stack overflow (a signal).
fn assert_ended(output: &std::process::Output, codes: &[i32], what: &str) {
    let stderr = text(&output.stderr);
    assert!(
        output.status.code().is_some_and(|code| codes.contains(&code)),
        "{what}: status {:?}\n{}",
        output.status,
        stderr.chars().take(2000).collect::<String>()
    );
    assert!(!stderr.contains("panicked") && !stderr.contains("overflow"), "{what}: {stderr}");
}

#[test]
fn a_chain_of_100000_conjuncts_is_checked_printed_and_formatted() {
    let spec = (0..100_000).map(|k| format!("x >= {k}")).collect::<Vec<_>>().join(" && ");
    let path = model_with_spec("chain.psg", &spec);
    for command in ["check", "ir", "fmt"] {
        let output = run(&[command], &path);
        assert_ended(&output, &[0], command);
    }
    let formatted = text(&run(&["fmt"], &path).stdout);
    assert!(formatted.contains("&& x >= 99999"), "the whole chain is printed");
    let ir = text(&run(&["ir"], &path).stdout);
    assert!(ir.contains("x >= 99999"), "the whole chain is lowered");
}

#[test]
fn long_disjunctions_and_sums_work() {
    let spec = (0..100_000).map(|k| format!("x >= {}", k + 5)).collect::<Vec<_>>().join(" || ");
    let path = model_with_spec("or_chain.psg", &spec);
    assert_ended(&run(&["check"], &path), &[0], "|| chain");
    let sum = (0..100_000).map(|k| if k % 2 == 0 { "1" } else { "x" }).collect::<Vec<_>>().join(" + ");
    let path = model_with_spec("sum.psg", &format!("{sum} - x - 2 >= 3"));
    assert_ended(&run(&["check"], &path), &[0], "+ chain");
    let ir = text(&run(&["ir"], &path).stdout);
    // The whole sum is one flat term, printed to its end.
    assert!(ir.trim_end().ends_with("1 + x - x - 2 >= 3"), "{}", ir.chars().rev().take(200).collect::<String>());
}

#[test]
fn a_long_chain_is_solved() {
    // A chain the size a generated model reaches, through the whole engine.
    let spec = (0..20_000).map(|_| "x >= 5").collect::<Vec<_>>().join(" && ");
    let path = model_with_spec("solve_chain.psg", &spec);
    let output = run(&["solve", "--timeout", "120"], &path);
    assert_ended(&output, &[0], "solve");
    assert!(text(&output.stdout).contains("realizable"), "{}", text(&output.stdout));
}

#[test]
fn deep_nesting_is_refused_with_a_diagnostic_not_a_crash() {
    let nots = model_with_spec("nots.psg", &format!("{}x >= 0", "!".repeat(100_000)));
    let parens = model_with_spec("parens.psg", &format!("{}x >= 0{}", "(".repeat(100_000), ")".repeat(100_000)));
    for path in [&nots, &parens] {
        for command in ["check", "ir", "fmt", "solve"] {
            let output = run(&[command], path);
            assert_ended(&output, &[1], command);
            assert!(text(&output.stderr).contains("[E0006]"), "{command}: {}", text(&output.stderr));
        }
    }
    // Just inside the limit everything still works.
    let inside = model_with_spec("inside.psg", &format!("{}x >= 4{}", "(".repeat(250), ")".repeat(250)));
    for command in ["check", "ir", "fmt"] {
        assert_ended(&run(&[command], &inside), &[0], command);
    }
    assert_ended(&run(&["solve"], &inside), &[0], "solve");
}

#[test]
fn deep_nesting_in_the_repl_is_a_diagnostic() {
    let formula = format!("{}x >= 0{}", "(".repeat(100_000), ")".repeat(100_000));
    let error = psg::syntax::parse_expr(&formula).err().unwrap_or_default();
    assert_eq!(error.first().map(|d| d.code), Some("E0006"));
}

#[test]
fn resource_limits_are_diagnosed_quickly() {
    // Before the limits these never returned (squaring), or ran out of memory
    // (doubling definitions); now each is one coded diagnostic, fast even unoptimised.
    for (file, code) in [
        ("tests/ui/E0132_definition_expansion_too_large.psg", "E0132"),
        ("tests/ui/E0133_definitions_nested_too_deep.psg", "E0133"),
        ("tests/ui/E0134_constant_too_large.psg", "E0134"),
        ("tests/ui/E0135_enum_too_large.psg", "E0135"),
        ("tests/ui/E0136_alphabet_too_large.psg", "E0136"),
    ] {
        let started = std::time::Instant::now();
        let output = psg(&["check", file]);
        assert_ended(&output, &[1], file);
        assert!(text(&output.stderr).contains(&format!("[{code}]")), "{file}: {}", text(&output.stderr));
        assert!(started.elapsed().as_secs() < 10, "{file} took {:?}", started.elapsed());
    }
    // A long literal is refused before it is parsed into a number.
    let path = model_with_spec("literal.psg", &format!("x >= {}", "9".repeat(200_000)));
    let output = run(&["check"], &path);
    assert_ended(&output, &[1], "literal");
    assert!(text(&output.stderr).contains("[E0134]"));
}
