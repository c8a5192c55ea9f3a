//! Every model in `examples/` checks cleanly, formats to itself, and survives a
//! format round trip with the same IR.

use psg::check::check_source;
use psg::diagnostic::{render, Colour};
use psg::ir::print_game;
use psg::syntax::format::format_source;

use super::{files_under, relative};

#[test]
fn the_paper_examples_are_present() {
    let names: Vec<String> = files_under("examples", "psg").iter().map(|p| relative(p)).collect();
    for required in ["examples/paper/example2.psg", "examples/paper/case1.psg", "examples/paper/case2.psg"] {
        assert!(names.iter().any(|name| name == required), "{required} is missing; found {names:?}");
    }
    assert!(names.len() >= 7, "expected the paper's three models and at least four more, found {names:?}");
}

#[test]
fn every_example_checks_without_errors_or_warnings() {
    for path in files_under("examples", "psg") {
        let source = std::fs::read_to_string(&path).unwrap_or_default();
        let (_, checked) = check_source(&source);
        let name = relative(&path);
        assert!(
            checked.diagnostics.is_empty(),
            "{name}:\n{}",
            render(&checked.diagnostics, &name, &source, Colour::Plain)
        );
        assert!(checked.game.is_some(), "{name} produced no game");
    }
}

#[test]
fn every_example_is_formatted_and_formatting_keeps_the_ir() {
    for path in files_under("examples", "psg") {
        let name = relative(&path);
        let source = std::fs::read_to_string(&path).unwrap_or_default();
        let formatted = format_source(&source).unwrap_or_else(|errors| panic!("{name}: {errors:?}"));
        assert_eq!(format_source(&formatted).as_deref(), Ok(formatted.as_str()), "{name}: fmt is not idempotent");
        let before = check_source(&source).1.game.map(|game| print_game(&game));
        let after = check_source(&formatted).1.game.map(|game| print_game(&game));
        assert_eq!(before, after, "{name}: formatting changed the IR");
        if formatted != source {
            let line = formatted.lines().zip(source.lines()).position(|(a, b)| a != b).unwrap_or(0);
            panic!(
                "{name} is not in canonical layout (first difference at line {}: {:?}); run `psg fmt --write {name}`",
                line + 1,
                source.lines().nth(line).unwrap_or("")
            );
        }
    }
}

#[test]
fn example2_lowers_as_the_paper_says() {
    let source = std::fs::read_to_string(super::root().join("examples/paper/example2.psg")).unwrap_or_default();
    let game = check_source(&source).1.game.expect("example 2 checks");
    let ir = print_game(&game);
    assert_eq!(game.alphabet.len(), 4);
    assert!(ir.contains("input  x: real  observed always"), "{ir}");
    assert!(ir.contains("input  y: real  observed never"), "{ir}");
    assert!(ir.contains("init: x == 4 && y == 3 && u == right && turn == system"), "{ir}");
    // The frame rule: moving in x keeps y, moving in y keeps x.
    assert!(ir.contains("when u == right: x' == x + 2 && y' == y"), "{ir}");
    assert!(ir.contains("when u == up: y' >= y + 1 && y' <= y + 1.5 && x' == x"), "{ir}");
    assert!(ir.contains("x >= 9 || y >= 4 || x <= -1 || y <= -4"), "{ir}");
}
