//! The editor grammars in `editors/` reserve exactly the lexer's keywords
//! (`psg::syntax::KEYWORDS`). Each file keeps its keywords in one place that is
//! easy to extract:
//!
//! - `editors/vscode/syntaxes/psg.tmLanguage.json`: every pattern of
//!   `repository.keywords` is a `\b(a|b|...)\b` alternation;
//! - `editors/vim/syntax/psg.vim`: the `syn keyword GROUP word...` lines between
//!   the `BEGIN KEYWORDS` and `END KEYWORDS` comment lines;
//! - `editors/tree-sitter-psg/grammar.js`: the single-quoted words between the
//!   markers (the `KEYWORDS` array; the grammar's `kw()` refuses any other);
//! - `editors/tree-sitter-psg/queries/highlights.scm`: the double-quoted words
//!   between the markers.
//!
//! `editors/test/keywords.mjs` (run by `editors/ci.sh`) applies the same rules
//! against the Keywords line of `docs/language.md`.

use std::collections::BTreeSet;
use std::path::Path;

fn read(relative: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(relative);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// The lines strictly between the line containing `BEGIN KEYWORDS` and the line
/// containing `END KEYWORDS`.
fn marked_section<'a>(text: &'a str, file: &str) -> Vec<&'a str> {
    let lines: Vec<&str> = text.lines().collect();
    let begin = lines.iter().position(|l| l.contains("BEGIN KEYWORDS"));
    let end = lines.iter().position(|l| l.contains("END KEYWORDS"));
    match (begin, end) {
        (Some(b), Some(e)) if b < e => lines[b + 1..e].to_vec(),
        _ => panic!("{file}: no `BEGIN KEYWORDS` ... `END KEYWORDS` section"),
    }
}

fn set(words: &[&str]) -> BTreeSet<String> {
    words.iter().map(ToString::to_string).collect()
}

fn is_word(s: &str) -> bool {
    !s.is_empty() && s.bytes().all(|b| b.is_ascii_lowercase())
}

/// The words between `quote` characters, e.g. `'game'` or `"game"`.
fn quoted_words(lines: &[&str], quote: char) -> BTreeSet<String> {
    let mut words = BTreeSet::new();
    for line in lines {
        let mut parts = line.split(quote);
        // Every odd-numbered part is inside quotes.
        parts.next();
        while let Some(inside) = parts.next() {
            if is_word(inside) {
                words.insert(inside.to_string());
            }
            parts.next();
        }
    }
    words
}

fn tmlanguage_keywords() -> BTreeSet<String> {
    let file = "editors/vscode/syntaxes/psg.tmLanguage.json";
    tmlanguage_words(&read(file), file)
}

fn tmlanguage_words(text: &str, file: &str) -> BTreeSet<String> {
    let json: serde_json::Value = serde_json::from_str(text).unwrap_or_else(|e| panic!("{file} is not JSON: {e}"));
    let patterns = json["repository"]["keywords"]["patterns"]
        .as_array()
        .unwrap_or_else(|| panic!("{file}: no repository.keywords.patterns array"));
    let mut words = BTreeSet::new();
    for pattern in patterns {
        let regex =
            pattern["match"].as_str().unwrap_or_else(|| panic!("{file}: a keywords pattern has no `match`: {pattern}"));
        let alternation = regex
            .strip_prefix(r"\b(")
            .and_then(|r| r.strip_suffix(r")\b"))
            .unwrap_or_else(|| panic!(r"{file}: keywords pattern {regex:?} is not \b(a|b|...)\b"));
        for word in alternation.split('|') {
            assert!(is_word(word), "{file}: {word:?} in {regex:?} is not a plain word");
            words.insert(word.to_string());
        }
    }
    words
}

fn vim_keywords() -> BTreeSet<String> {
    let file = "editors/vim/syntax/psg.vim";
    vim_words(&read(file), file)
}

fn vim_words(text: &str, file: &str) -> BTreeSet<String> {
    const OPTIONS: &[&str] =
        &["contained", "skipwhite", "skipnl", "skipempty", "transparent", "display", "conceal", "extend", "fold"];
    let mut words = BTreeSet::new();
    for line in marked_section(text, file) {
        let mut fields = line.split_whitespace();
        let (Some(command), Some("keyword"), Some(_group)) = (fields.next(), fields.next(), fields.next()) else {
            continue;
        };
        if command != "syn" && command != "syntax" {
            continue;
        }
        for word in fields {
            if is_word(word) && !OPTIONS.contains(&word) {
                words.insert(word.to_string());
            }
        }
    }
    words
}

fn tree_sitter_grammar_keywords() -> BTreeSet<String> {
    let file = "editors/tree-sitter-psg/grammar.js";
    quoted_words(&marked_section(&read(file), file), '\'')
}

fn tree_sitter_highlights_keywords() -> BTreeSet<String> {
    let file = "editors/tree-sitter-psg/queries/highlights.scm";
    quoted_words(&marked_section(&read(file), file), '"')
}

/// Panics with the differences when `found` is not the lexer's keyword set.
fn assert_is_keyword_set(file: &str, found: &BTreeSet<String>) {
    let expected = set(psg::syntax::KEYWORDS);
    let missing: Vec<&String> = expected.difference(found).collect();
    let extra: Vec<&String> = found.difference(&expected).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "the keywords of {file} differ from psg::syntax::KEYWORDS\n  \
         missing from {file}: {missing:?}\n  \
         in {file} but not keywords: {extra:?}\n\
         (see the header of tests/it/editors.rs for where each file lists them)"
    );
}

#[test]
fn vscode_textmate_grammar_reserves_the_keywords() {
    assert_is_keyword_set("editors/vscode/syntaxes/psg.tmLanguage.json", &tmlanguage_keywords());
}

#[test]
fn vim_syntax_reserves_the_keywords() {
    assert_is_keyword_set("editors/vim/syntax/psg.vim", &vim_keywords());
}

#[test]
fn tree_sitter_grammar_reserves_the_keywords() {
    assert_is_keyword_set("editors/tree-sitter-psg/grammar.js", &tree_sitter_grammar_keywords());
}

#[test]
fn tree_sitter_highlights_cover_the_keywords() {
    assert_is_keyword_set("editors/tree-sitter-psg/queries/highlights.scm", &tree_sitter_highlights_keywords());
}

#[test]
fn keyword_extraction_sees_through_the_file_formats() {
    // The extractors themselves, on small inputs, so a green run above cannot
    // come from extracting nothing from both sides.
    let vim = "syn keyword psgZ before\n\" BEGIN KEYWORDS\n\
               syn keyword psgA game enum nextgroup=psgX skipwhite skipnl\n\
               syntax keyword psgB when contained\nsyn match psgC \"real\"\n\
               \" END KEYWORDS\nsyn keyword psgZ after\n";
    assert_eq!(vim_words(vim, "vim"), set(&["enum", "game", "when"]));
    let tm = r#"{"repository": {"keywords": {"patterns": [
        {"match": "\\b(game|enum)\\b", "name": "a"}, {"match": "\\b(when)\\b"}]}}}"#;
    assert_eq!(tmlanguage_words(tm, "tm"), set(&["enum", "game", "when"]));
    let js = ["  'game', 'enum', \"x\", 'Not', 'a b',", "'when'"];
    assert_eq!(quoted_words(&js, '\''), set(&["enum", "game", "when"]));
    let scm = ["[ \"always\" \"not\" ] @keyword", "(x) @y (#eq? @y \"turn\")"];
    assert_eq!(quoted_words(&scm, '"'), set(&["always", "not", "turn"]));
    assert!(psg::syntax::KEYWORDS.len() >= 20, "psg::syntax::KEYWORDS looks truncated");
}
