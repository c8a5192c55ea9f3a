//! No input makes the front end panic: random token sequences and mutated examples
//! always end in a game or in diagnostics, and whatever parses also formats to text
//! that parses back to the same IR.

use proptest::prelude::*;

use psg::check::check_source;
use psg::diagnostic::{render, Colour};
use psg::ir::print_game;
use psg::syntax::format::format_source;
use psg::syntax::KEYWORDS;

use super::files_under;

const PIECES: &[&str] = &[
    "x",
    "y",
    "u",
    "xo",
    "Move",
    "right",
    "left",
    "hit",
    "Move.right",
    "0",
    "1",
    "2.5",
    "3/2",
    "&&",
    "||",
    "!",
    "=>",
    "<=>",
    "==",
    "!=",
    "<",
    "<=",
    ">",
    ">=",
    "+",
    "-",
    "*",
    "/",
    "'",
    "(",
    ")",
    "{",
    "}",
    "[",
    "]",
    "..",
    ".",
    ":",
    ",",
    "=",
    "\n",
    "// c\n",
    "/* b */",
    "int[0..3]",
    "@",
    "≥",
    "/*",
];

/// Runs every front-end entry point on `source` and checks the invariants.
pub(super) fn exercise(source: &str) {
    let (parsed, checked) = check_source(source);
    // Rendering must work for every diagnostic, whatever its span.
    let _ = render(&checked.diagnostics, "input.psg", source, Colour::Plain);
    if checked.diagnostics.iter().any(|d| d.is_error()) {
        assert!(checked.game.is_none());
    }
    if parsed.diagnostics.is_empty() {
        let formatted = format_source(source).expect("a file that parses also formats");
        let again = format_source(&formatted).expect("formatted text parses");
        assert_eq!(again, formatted, "fmt is not idempotent on {source:?}");
        let before = checked.game.map(|game| print_game(&game));
        let after = check_source(&formatted).1.game.map(|game| print_game(&game));
        assert_eq!(before, after, "fmt changed the IR of {source:?}");
    }
}

fn pieces() -> impl Strategy<Value = String> {
    let piece = prop_oneof![
        prop::sample::select(PIECES.to_vec()).prop_map(str::to_string),
        prop::sample::select(KEYWORDS.to_vec()).prop_map(str::to_string),
    ];
    prop::collection::vec(piece, 0..40).prop_map(|pieces| pieces.join(" "))
}

fn examples() -> Vec<String> {
    files_under("examples", "psg").iter().filter_map(|path| std::fs::read_to_string(path).ok()).collect()
}

#[derive(Debug, Clone)]
enum Mutation {
    Delete(usize, usize),
    Insert(usize, &'static str),
    Swap(usize, usize),
}

fn apply(source: &str, mutation: &Mutation) -> String {
    let chars: Vec<char> = source.chars().collect();
    if chars.is_empty() {
        return String::new();
    }
    let at = |index: usize| index % chars.len();
    let mut out = chars.clone();
    match mutation {
        Mutation::Delete(start, length) => {
            let start = at(*start);
            let end = (start + length).min(out.len());
            out.drain(start..end);
        }
        Mutation::Insert(position, text) => {
            let position = at(*position);
            for (offset, c) in text.chars().enumerate() {
                out.insert(position + offset, c);
            }
        }
        Mutation::Swap(a, b) => out.swap(at(*a), at(*b)),
    }
    out.into_iter().collect()
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1usize..12).prop_map(|(s, l)| Mutation::Delete(s, l)),
        (any::<usize>(), prop::sample::select(PIECES.to_vec())).prop_map(|(p, t)| Mutation::Insert(p, t)),
        (any::<usize>(), prop::sample::select(KEYWORDS.to_vec())).prop_map(|(p, t)| Mutation::Insert(p, t)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::Swap(a, b)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn random_token_sequences_never_panic(source in pieces()) {
        exercise(&source);
    }

    #[test]
    fn mutated_examples_never_panic(index in any::<usize>(), mutations in prop::collection::vec(mutation(), 1..6)) {
        let examples = examples();
        prop_assume!(!examples.is_empty());
        let mut source = examples[index % examples.len()].clone();
        for mutation in &mutations {
            source = apply(&source, mutation);
        }
        exercise(&source);
    }
}

#[test]
fn every_example_survives_the_invariants() {
    for source in examples() {
        exercise(&source);
    }
}
