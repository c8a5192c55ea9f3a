//! `psg import`: the small `.rpg` games of `tests/import/` imported in both encodings,
//! checked and solved to the verdict each file argues in its `; expect:` comment; the
//! bad files of `tests/import/errors/` rendered and compared with their `.stderr`
//! (`UPDATE_EXPECT=1` rewrites them, as for `tests/ui/`); every import code has such a
//! file and a row in docs/import.md; and the command's output files and exit codes.

use std::collections::BTreeSet;

use psg::diagnostic::{render, Colour};
use psg::import::{import, Encoding};

use super::{files_under, psg, relative, root, text, write_temp_model};

const ENCODINGS: [&str; 2] = ["fused", "update"];

fn expected_verdict(source: &str) -> &str {
    source
        .lines()
        .find_map(|line| line.trim_start_matches(';').trim().strip_prefix("expect: "))
        .unwrap_or_else(|| panic!("no `; expect:` line"))
}

#[test]
fn imported_games_check_and_solve_to_the_argued_verdicts() {
    let games = files_under("tests/import", "rpg");
    let games: Vec<_> = games.iter().filter(|path| !relative(path).contains("/errors/")).collect();
    assert!(games.len() >= 4, "expected at least 4 games in tests/import, found {}", games.len());
    for path in games {
        let source = std::fs::read_to_string(path).unwrap_or_else(|error| panic!("{error}"));
        let expected = expected_verdict(&source);
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("game.rpg");
        for encoding in ENCODINGS {
            let out = std::env::temp_dir().join(format!("psg-import-{}-{encoding}-{name}.psg", std::process::id()));
            let out_arg = out.to_string_lossy().into_owned();
            let imported = psg(&["import", "--encoding", encoding, &relative(path), "-o", &out_arg]);
            assert!(imported.status.success(), "{name} ({encoding}): {}", text(&imported.stderr));
            let checked = psg(&["check", &out_arg]);
            assert!(checked.status.success(), "{name} ({encoding}) does not check: {}", text(&checked.stderr));
            let formatted = psg(&["fmt", "--check", &out_arg]);
            assert!(formatted.status.success(), "{name} ({encoding}) is not formatted as psg fmt formats it");
            let solved = psg(&["solve", "--json", "--no-dead-end-search", "--timeout", "120", &out_arg]);
            let report: serde_json::Value = serde_json::from_slice(&solved.stdout)
                .unwrap_or_else(|error| panic!("{name}: {error}: {}", text(&solved.stdout)));
            assert_eq!(report["verdict"], expected, "{name} ({encoding}): {report}");
            let _ = std::fs::remove_file(&out);
        }
    }
}

#[test]
fn the_model_names_its_source_and_is_the_same_every_time() {
    let path = root().join("tests/import/counter.rpg");
    let source = std::fs::read_to_string(&path).unwrap_or_else(|error| panic!("{error}"));
    let first = import(&source, "counter.rpg", Encoding::default()).unwrap_or_else(|d| panic!("{d:?}"));
    assert!(first.starts_with("// Imported by `psg import` from counter.rpg, "), "{first}");
    assert!(first.contains("game counter\n"), "{first}");
    assert_eq!(import(&source, "counter.rpg", Encoding::default()).ok().as_deref(), Some(first.as_str()));
    // From another directory, the same model: the header names the file alone.
    let printed = psg(&["import", "tests/import/counter.rpg"]);
    assert_eq!(text(&printed.stdout), first);
}

fn rendered(path: &std::path::Path) -> String {
    let source = std::fs::read_to_string(path).unwrap_or_default();
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    match import(&source, name, Encoding::Update) {
        Ok(model) => format!("imported without an error:\n{model}"),
        Err(diagnostics) => render(&diagnostics, &relative(path), &source, Colour::Plain),
    }
}

#[test]
fn every_bad_rpg_file_renders_its_expected_diagnostics() {
    let files = files_under("tests/import/errors", "rpg");
    assert!(files.len() >= 12, "expected a bad file per import code, found {}", files.len());
    super::matches_golden_files(files, rendered);
}

/// Every `I00xx` code of `src/import/` is triggered by a file of `tests/import/errors/`
/// (its name starting with the code) and has a row in docs/import.md's table.
#[test]
fn every_import_code_has_a_bad_file_and_a_documented_row() {
    let mut codes = BTreeSet::new();
    for path in files_under("src/import", "rs") {
        let source = std::fs::read_to_string(&path).unwrap_or_default();
        for (index, _) in source.match_indices("\"I00") {
            let code = &source[index + 1..(index + 6).min(source.len())];
            if source[index + 6..].starts_with('"') && code[1..].bytes().all(|b| b.is_ascii_digit()) {
                codes.insert(code.to_string());
            }
        }
    }
    assert!(codes.len() >= 12, "found only {codes:?}");
    let docs = std::fs::read_to_string(root().join("docs/import.md")).unwrap_or_default();
    for code in &codes {
        let triggering: Vec<_> = files_under("tests/import/errors", "stderr")
            .into_iter()
            .filter(|path| path.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with(code.as_str())))
            .collect();
        assert!(
            triggering
                .iter()
                .any(|path| std::fs::read_to_string(path).unwrap_or_default().contains(&format!("[{code}]"))),
            "{code} has no file in tests/import/errors that triggers it"
        );
        assert!(docs.contains(&format!("| {code} |")), "docs/import.md has no row for {code}");
    }
}

#[test]
fn parity_is_refused_with_exit_1_and_the_objective_named() {
    let path = write_temp_model("import", "other.rpg", "type Parity\nloc l 1\ninit l\ntrans l l\n");
    let output = psg(&["import", &path.to_string_lossy()]);
    assert_eq!(output.status.code(), Some(1));
    let stderr = text(&output.stderr);
    assert!(stderr.contains("[I0010]") && stderr.contains("`Parity` is not supported yet"), "{stderr}");
    assert!(output.stdout.is_empty());
    // Reach, Büchi and co-Büchi games import.
    for (objective, goal) in
        [("Reach", "eventually"), ("Buechi", "always eventually"), ("coBuechi", "eventually always")]
    {
        let path = write_temp_model("import", "other.rpg", &format!("type {objective}\nloc l 1\ninit l\ntrans l l\n"));
        let output = psg(&["import", &path.to_string_lossy()]);
        assert!(output.status.success(), "{}", text(&output.stderr));
        assert!(text(&output.stdout).contains(&format!("\n{goal} loc == l\n")), "{}", text(&output.stdout));
    }
}

#[test]
fn an_unreadable_file_or_the_input_as_output_fails_with_exit_2() {
    let missing = psg(&["import", "tests/import/no-such-file.rpg"]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(text(&missing.stderr).contains("psg::unreadable-input"));
    let path = write_temp_model("import", "keep.rpg", "type Safety\nloc l 1\ninit l\ntrans l l\n");
    let path = path.to_string_lossy().into_owned();
    let overwrite = psg(&["import", &path, "-o", &path]);
    assert_eq!(overwrite.status.code(), Some(2));
    assert!(text(&overwrite.stderr).contains("psg::input-as-output"));
    assert_eq!(std::fs::read_to_string(&path).ok().as_deref(), Some("type Safety\nloc l 1\ninit l\ntrans l l\n"));
}

/// Every prefix of every test game, and each game with one token dropped, imports or
/// is refused with diagnostics: the importer never panics on a broken file.
#[test]
fn cut_and_mutilated_files_never_panic() {
    let mut tried = 0;
    for path in files_under("tests/import", "rpg") {
        let source = std::fs::read_to_string(&path).unwrap_or_default();
        for (end, _) in source.char_indices() {
            let _ = import(&source[..end], "cut.rpg", Encoding::default());
            tried += 1;
        }
        let tokens: Vec<&str> = source.split_whitespace().collect();
        for dropped in 0..tokens.len() {
            let mutilated: Vec<&str> =
                tokens.iter().enumerate().filter(|(i, _)| *i != dropped).map(|(_, token)| *token).collect();
            let _ = import(&mutilated.join(" "), "dropped.rpg", Encoding::default());
            tried += 1;
        }
    }
    assert!(tried > 1000, "only {tried} variants tried");
}

/// Generated files are large: a condition of 20,000 conjuncts imports whole (one
/// chain, which psg counts as one level of nesting), and more choices than psg's
/// alphabet allows are refused with psg's reason, not a crash.
#[test]
fn long_conditions_import_and_too_many_choices_are_refused() {
    let conjuncts: Vec<String> = (0..20_000).map(|k| format!("(>= a {k})")).collect();
    let chain = format!(
        "type Safety\ninput a Int\nloc l 1\nloc bad 0\ninit l\ntrans l if (and {}) then bad else l\ntrans bad bad\n",
        conjuncts.join(" ")
    );
    let model = import(&chain, "chain.rpg", Encoding::default()).unwrap_or_else(|d| panic!("{d:?}"));
    // (The system has no choice where `a` is read, so the environment picks it there:
    // primed.)
    assert!(model.contains("a' >= 0 && a' >= 1") && model.contains("&& a' >= 19999"), "the chain is cut");
    let choices: Vec<String> = (0..5_000).map(|k| format!("((x {k})) l")).collect();
    let many = format!("type Safety\noutput x Int\nloc l 1\ninit l\ntrans l sys ({})\n", choices.join(" "));
    let refused = import(&many, "many.rpg", Encoding::default()).err().unwrap_or_default();
    assert_eq!(refused.iter().map(|d| d.code).collect::<Vec<_>>(), ["I0099"]);
    assert!(refused[0].notes.iter().any(|note| note.contains("E0136")), "{:?}", refused[0].notes);
}
