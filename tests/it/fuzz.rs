//! Fuzzing as a habit (issue 13), bounded so that `cargo test` (and so CI) runs it in
//! seconds: property tests over a corpus of every file in `examples/` and `tests/ui/`
//! (mutated, and with CRLF, tabs and a byte-order mark), over generated expressions that
//! are deep or long (near and past the nesting limit, chains of thousands of operands),
//! and over small generated games, mutated, through the whole engine, and over
//! certificate files psg wrote, damaged as text and as JSON (hostile formulas, values
//! and ids), through `psg certify`'s reading path and checker. Raise the case counts
//! to fuzz longer locally: `PSG_FUZZ_CASES=N` for the front end and the certificates
//! (200 by default), `PSG_FUZZ_GAMES=N` for the engine (12).

use std::sync::OnceLock;
use std::time::Duration;

use proptest::prelude::*;

use psg::check::check_source;
use psg::engine::{Engine, Limits, Verdict};
use psg::explicit::generate::random_game;

use super::files_under;
use super::robustness::exercise;

/// The corpus: every example and every bad-input model.
fn corpus() -> Vec<String> {
    let mut files = files_under("examples", "psg");
    files.extend(files_under("tests/ui", "psg"));
    files.iter().filter_map(|path| std::fs::read_to_string(path).ok()).collect()
}

/// Changes a source the way files arrive from other systems or from attackers.
#[derive(Debug, Clone)]
enum Damage {
    Crlf,
    Tabs,
    ByteOrderMark,
    /// Cut the file at a byte position (on a character boundary).
    Truncate(usize),
    /// Repeat a slice of the file many times at its position.
    Repeat(usize, usize, usize),
    /// Put a byte of a character somewhere (maybe an invalid boundary, fixed up below).
    Insert(usize, char),
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        Just(Damage::Crlf),
        Just(Damage::Tabs),
        Just(Damage::ByteOrderMark),
        any::<usize>().prop_map(Damage::Truncate),
        (any::<usize>(), 1usize..20, 1usize..200).prop_map(|(at, len, times)| Damage::Repeat(at, len, times)),
        (any::<usize>(), any::<char>()).prop_map(|(at, c)| Damage::Insert(at, c)),
    ]
}

fn boundary(source: &str, at: usize) -> usize {
    if source.is_empty() {
        return 0;
    }
    let mut at = at % (source.len() + 1);
    while !source.is_char_boundary(at) {
        at -= 1;
    }
    at
}

fn apply(source: &str, damage: &Damage) -> String {
    match damage {
        Damage::Crlf => source.replace('\n', "\r\n"),
        Damage::Tabs => source.replace("  ", "\t"),
        Damage::ByteOrderMark => format!("\u{feff}{source}"),
        Damage::Truncate(at) => source[..boundary(source, *at)].to_string(),
        Damage::Repeat(at, len, times) => {
            let start = boundary(source, *at);
            let end = boundary(source, start + len).max(start);
            let piece = &source[start..end];
            format!("{}{}{}", &source[..start], piece.repeat(*times), &source[start..])
        }
        Damage::Insert(at, c) => {
            let at = boundary(source, *at);
            format!("{}{c}{}", &source[..at], &source[at..])
        }
    }
}

/// A random expression tree over `x`, with chains of up to `width` operands and nesting
/// up to `depth` levels: deeper than the limit sometimes, so both sides are exercised.
fn expression(depth: u32) -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        (0i64..100).prop_map(|k| format!("x >= {k}")),
        (0i64..100).prop_map(|k| format!("x + {k} < 2 * x")),
        Just("true".to_string()),
    ];
    leaf.prop_recursive(depth, 4000, 64, |inner| {
        prop_oneof![
            inner.clone().prop_map(|e| format!("!({e})")),
            inner.clone().prop_map(|e| format!("(({e}))")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a}) => ({b})")),
            (prop::sample::select(vec![" && ", " || "]), prop::collection::vec(inner, 1..64))
                .prop_map(|(op, parts)| parts.join(op)),
        ]
    })
}

fn with_spec(spec: &str) -> String {
    format!(
        "game g\nenum M {{ a, b }}\ninput x: int\noutput u: M\nobserve x always\ninit x == 0 && u == a\n\
         environment {{\n  when u == a: x' == x + 1\n  when u == b: x' == x - 1\n}}\nalways not {spec}\n"
    )
}

fn cases(variable: &str, default: u32) -> u32 {
    std::env::var(variable).ok().and_then(|n| n.parse().ok()).unwrap_or(default)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases("PSG_FUZZ_CASES", 200), ..ProptestConfig::default() })]

    #[test]
    fn the_corpus_damaged_never_panics(index in any::<usize>(), damages in prop::collection::vec(damage(), 1..4)) {
        let corpus = corpus();
        let mut source = corpus[index % corpus.len()].clone();
        for damage in &damages {
            source = apply(&source, damage);
        }
        exercise(&source);
    }

    #[test]
    fn deep_and_long_expressions_never_panic(spec in expression(150)) {
        exercise(&with_spec(&spec));
    }
}

/// A chain thousands of operands long, mixed with nesting up to near the limit.
#[test]
fn long_chains_keep_the_invariants() {
    let chain = (0..5000).map(|k| format!("x >= {}", k % 97)).collect::<Vec<_>>().join(" && ");
    let nested = format!("{}{chain}{}", "!(".repeat(100), ")".repeat(100));
    exercise(&with_spec(&nested));
    let sum = (0..5000).map(|k| if k % 3 == 0 { "x" } else { "2" }).collect::<Vec<_>>().join(" - ");
    exercise(&with_spec(&format!("{sum} >= 0")));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases("PSG_FUZZ_GAMES", 12), ..ProptestConfig::default() })]

    /// Small generated games, damaged, through the whole engine with tight limits:
    /// whatever checks must solve to an answer, never a panic.
    #[test]
    fn generated_games_damaged_solve_without_panic(seed in 0u64..10_000, damages in prop::collection::vec(damage(), 0..2)) {
        let mut source = random_game(seed);
        for damage in &damages {
            source = apply(&source, damage);
        }
        exercise(&source);
        if let Some(game) = check_source(&source).1.game {
            let limits = Limits { max_iterations: 6, timeout: Some(Duration::from_secs(3)), max_states: 5_000 };
            let mut engine = Engine::new(game, limits);
            if let Verdict::Unrealizable(witness) = engine.run() {
                prop_assert!(!witness.traces.is_empty());
            }
        }
    }
}

/// Certificates psg wrote, with their models: a controller (example 2) and a
/// counter-strategy (a hopeless sensor design), made once per test run.
fn certificate_corpus() -> &'static [(String, String)] {
    static CORPUS: OnceLock<Vec<(String, String)>> = OnceLock::new();
    CORPUS.get_or_init(|| {
        ["examples/paper/example2.psg", "examples/sensors/hopeless.psg"]
            .iter()
            .map(|path| {
                let source = std::fs::read_to_string(super::root().join(path)).expect("the example");
                let game = check_source(&source).1.game.expect("the example checks");
                let mut engine = Engine::new(game.clone(), Limits::default());
                engine.run();
                let certificate = engine.certificate.expect("a verdict with a certificate");
                let text = psg::engine::certificate::written(&game, &certificate).to_json();
                (source, text)
            })
            .collect()
    })
}

/// What a hostile certificate puts where a string or number was: pasted-source
/// tricks, syntax fragments, names of the wrong kind, numbers past every limit.
fn hostile_value() -> impl Strategy<Value = serde_json::Value> {
    let strings = prop::sample::select(vec![
        "x >= 0\ninput y : real".to_string(),
        "x >= 0\n)\ninput zz: real\nalways not (zz > 0".to_string(),
        "x >= 0 /*".to_string(),
        "*/ x >= 0".to_string(),
        "x >= 0 // )".to_string(),
        String::new(),
        "(((".to_string(),
        "x' >= 0".to_string(),
        "turn".to_string(),
        "right".to_string(),
        "(right, left)".to_string(),
        "1/0".to_string(),
        "-0".to_string(),
        "0.5".to_string(),
        "1e9".to_string(),
        "\u{0}é≥".to_string(),
        "9".repeat(400),
        "9".repeat(20_000),
        format!("{}x >= 0{}", "(".repeat(300), ")".repeat(300)),
        format!("x >= {}", "1".repeat(2000)),
        "system".to_string(),
        "environment".to_string(),
    ])
    .prop_map(serde_json::Value::from);
    prop_oneof![
        strings,
        prop::sample::select(vec![0u64, 1, 2, 7, u64::from(u32::MAX), u64::MAX]).prop_map(serde_json::Value::from),
        Just(serde_json::Value::from(-1)),
        Just(serde_json::Value::from(1.5)),
        Just(serde_json::Value::Null),
        Just(serde_json::Value::from(true)),
        Just(serde_json::json!([])),
        Just(serde_json::json!({})),
    ]
}

/// A change to the JSON document: a leaf replaced, an entry removed, an array's
/// element repeated, or two consecutive formulas made into the seam of a pasted
/// declaration (the first opens a block comment that the second closes: pasted into
/// the model's source, as formulas once were, they declared an input and kept the
/// number of specifications, and `psg certify` panicked).
#[derive(Debug, Clone)]
enum JsonDamage {
    Replace(usize, serde_json::Value),
    Remove(usize),
    Duplicate(usize),
    Splice(usize),
}

fn json_damage() -> impl Strategy<Value = JsonDamage> {
    prop_oneof![
        (any::<usize>(), hostile_value()).prop_map(|(at, value)| JsonDamage::Replace(at, value)),
        any::<usize>().prop_map(JsonDamage::Remove),
        any::<usize>().prop_map(JsonDamage::Duplicate),
        any::<usize>().prop_map(JsonDamage::Splice),
    ]
}

/// Every position of a document as a JSON pointer, in document order.
fn pointers(value: &serde_json::Value, at: String, out: &mut Vec<String>) {
    match value {
        serde_json::Value::Object(map) => {
            map.iter().for_each(|(key, inner)| pointers(inner, format!("{at}/{key}"), out))
        }
        serde_json::Value::Array(items) => {
            items.iter().enumerate().for_each(|(index, inner)| pointers(inner, format!("{at}/{index}"), out))
        }
        _ => {}
    }
    out.push(at);
}

fn apply_json(document: &mut serde_json::Value, damage: &JsonDamage) {
    let mut all = Vec::new();
    pointers(document, String::new(), &mut all);
    let pick = |at: usize| all[at % all.len()].clone();
    match damage {
        JsonDamage::Splice(at) => {
            // Document order (keys sorted) is the order the formulas were pasted in.
            let formulas: Vec<&String> = all.iter().filter(|pointer| pointer.ends_with("/formula")).collect();
            if formulas.len() < 2 {
                return;
            }
            let first = at % (formulas.len() - 1);
            let (opener, closer) = (formulas[first].clone(), formulas[first + 1].clone());
            if let Some(slot) = document.pointer_mut(&opener) {
                *slot = "x >= 0\n)\ninput zz: real\nobserve zz always\nalways not (zz > 0 || /*".into();
            }
            if let Some(slot) = document.pointer_mut(&closer) {
                *slot = "*/ zz > 1".into();
            }
        }
        JsonDamage::Replace(at, value) => {
            if let Some(slot) = document.pointer_mut(&pick(*at)) {
                *slot = value.clone();
            }
        }
        JsonDamage::Remove(at) | JsonDamage::Duplicate(at) => {
            let pointer = pick(*at);
            let Some((parent, key)) = pointer.rsplit_once('/') else { return };
            match document.pointer_mut(parent) {
                Some(serde_json::Value::Object(map)) if matches!(damage, JsonDamage::Remove(_)) => {
                    map.remove(key);
                }
                Some(serde_json::Value::Array(items)) => {
                    if let Ok(index) = key.parse::<usize>() {
                        if matches!(damage, JsonDamage::Remove(_)) {
                            items.remove(index);
                        } else {
                            let copy = items[index].clone();
                            items.insert(index, copy);
                        }
                    }
                }
                _ => {}
            }
        }
    }
}

/// `psg certify`'s reading path (`certify::read` is these two steps) and checker on a
/// certificate text: whatever it is, an answer, never a panic. The controller's check
/// asks z3, with a short limit.
fn read_and_check(source: &str, text: &str) {
    let game = check_source(source).1.game.expect("the model checks");
    let Ok(certificate) = psg::certify::Certificate::from_json(text) else { return };
    if let Ok(lowered) = psg::certify::lower_certificate(source, &certificate) {
        let _ = psg::certify::check(&game, &lowered, Some(Duration::from_secs(2)));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases("PSG_FUZZ_CASES", 200), ..ProptestConfig::default() })]

    /// Certificates damaged as JSON: hostile formulas, values, ids and letters, entries
    /// dropped or repeated.
    #[test]
    fn damaged_certificates_are_read_without_panic(index in any::<usize>(), damages in prop::collection::vec(json_damage(), 1..4)) {
        let corpus = certificate_corpus();
        let (source, text) = &corpus[index % corpus.len()];
        let mut document: serde_json::Value = serde_json::from_str(text).expect("psg writes JSON");
        for damage in &damages {
            apply_json(&mut document, damage);
        }
        read_and_check(source, &serde_json::to_string(&document).expect("JSON"));
    }

    /// Certificates damaged as text: cut, repeated, with stray characters.
    #[test]
    fn certificates_damaged_as_text_are_read_without_panic(index in any::<usize>(), damages in prop::collection::vec(damage(), 1..4)) {
        let corpus = certificate_corpus();
        let (source, text) = &corpus[index % corpus.len()];
        let mut text = text.clone();
        for damage in &damages {
            text = apply(&text, damage);
        }
        read_and_check(source, &text);
    }
}
