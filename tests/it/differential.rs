//! Differential test: the abstraction-refinement engine against the explicit-state
//! solver (`psg::explicit`) on small generated finite games with partial
//! information. The two share only the front end and the IR, so a game that one
//! calls realizable and the other unrealizable is a bug in one of them. The engine
//! may give up (`Inconclusive`); those are counted and must stay rare (at most 10%).
//!
//! On a disagreement the generated source is shrunk by deleting single lines
//! (keeping only texts that still check and still disagree) before the test fails
//! with the seed, the shrunk source and both verdicts.

use std::time::{Duration, Instant};

use psg::check::check_source;
use psg::engine::{Engine, Limits, Verdict};
use psg::explicit::generate::{random_game_variant, Variant};
use psg::explicit::{self, Verdict as Explicit};
use psg::ir::Game;

/// Seeds per generator variant; three variants give 330 games.
const SEEDS: u64 = 110;

/// Per-game engine limits: nothing may hang; a timeout is `Inconclusive`.
fn engine_limits() -> Limits {
    Limits { max_iterations: 30, timeout: Some(Duration::from_secs(10)), max_states: 20_000 }
}

/// The engine's verdict, without the witness.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Said {
    Realizable,
    Unrealizable,
    Inconclusive,
}

/// What both sides said about one game.
struct Outcome {
    explicit: Explicit,
    engine: Said,
    /// The engine's reason, when inconclusive.
    reason: String,
}

impl Outcome {
    fn disagrees(&self) -> bool {
        matches!(
            (self.explicit, self.engine),
            (Explicit::Realizable, Said::Unrealizable) | (Explicit::Unrealizable, Said::Realizable)
        )
    }

    fn agrees(&self) -> bool {
        matches!(
            (self.explicit, self.engine),
            (Explicit::Realizable, Said::Realizable) | (Explicit::Unrealizable, Said::Unrealizable)
        )
    }
}

fn game_of(source: &str) -> Option<Game> {
    check_source(source).1.game
}

fn explicit_verdict(game: &Game) -> Option<Explicit> {
    Some(explicit::solve(game, explicit::Limits::default()).ok()?.verdict)
}

/// Both verdicts for a checked game, or `None` when the explicit solver cannot
/// handle it (it never should for generated games).
fn outcome(game: &Game) -> Option<Outcome> {
    let explicit = explicit_verdict(game)?;
    let mut engine = Engine::new(game.clone(), engine_limits());
    let (engine, reason) = match engine.run() {
        Verdict::Realizable => (Said::Realizable, String::new()),
        Verdict::Unrealizable(witness) => {
            assert!(!witness.traces.is_empty(), "an Unrealizable verdict with an empty witness");
            (Said::Unrealizable, String::new())
        }
        Verdict::Inconclusive(reason) => (Said::Inconclusive, reason.to_string()),
        // Nothing interrupts these runs.
        Verdict::Interrupted => (Said::Inconclusive, "interrupted".to_string()),
    };
    Some(Outcome { explicit, engine, reason })
}

/// The outcome of a source text that checks without errors.
fn outcome_of(source: &str) -> Option<Outcome> {
    outcome(&game_of(source)?)
}

/// Deletes single lines of `source` as long as `keep` holds for the result, until
/// no single-line deletion keeps it. `keep(source)` should hold.
fn shrink(source: &str, keep: impl Fn(&str) -> bool) -> String {
    let mut lines: Vec<&str> = source.lines().collect();
    'smaller: loop {
        for index in 0..lines.len() {
            let mut candidate = lines.clone();
            candidate.remove(index);
            if keep(&candidate.join("\n")) {
                lines = candidate;
                continue 'smaller;
            }
        }
        return lines.join("\n");
    }
}

/// The source with every input unobserved and every predicate sensor deleted.
fn blind(source: &str) -> String {
    source
        .lines()
        .filter(|line| !line.starts_with("sensor "))
        .map(|line| match line.strip_prefix("observe ") {
            Some(rest) => format!("observe {} never", rest.split_whitespace().next().unwrap_or("")),
            None => line.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The generated games: several variants of the generator, so that both verdicts
/// and both hidden and observed inputs occur.
fn cases() -> Vec<(String, String)> {
    let variants = [
        ("base", Variant::default()),
        ("all_observed", Variant { all_observed: true, extra_sensor: false }),
        ("extra_sensor", Variant { all_observed: false, extra_sensor: true }),
    ];
    let mut cases = Vec::new();
    for (name, variant) in variants {
        for seed in 0..SEEDS {
            cases.push((format!("{name} seed {seed}"), random_game_variant(seed, variant)));
        }
    }
    cases
}

/// One solved case.
struct Solved {
    label: String,
    source: String,
    outcome: Outcome,
    /// For games the explicit solver calls realizable: its verdict once every sensor
    /// is removed, when that text still checks (guards may read observed inputs).
    blind: Option<Explicit>,
    seconds: f64,
}

fn solve_case(label: &str, source: &str) -> Solved {
    let started = Instant::now();
    let game = game_of(source).unwrap_or_else(|| panic!("{label} does not check:\n{source}"));
    let outcome = outcome(&game).unwrap_or_else(|| panic!("{label}: the explicit solver failed:\n{source}"));
    let blind = match outcome.explicit {
        Explicit::Realizable => game_of(&blind(source)).and_then(|game| explicit_verdict(&game)),
        Explicit::Unrealizable => None,
    };
    Solved {
        label: label.to_string(),
        source: source.to_string(),
        outcome,
        blind,
        seconds: started.elapsed().as_secs_f64(),
    }
}

#[test]
fn differential_engine_agrees_with_the_explicit_solver() {
    let started = Instant::now();
    let cases = cases();
    // Two workers: the machine has two cores, and every engine has its own z3 context.
    let workers = 2;
    let mut solved: Vec<Solved> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|worker| {
                let cases = &cases;
                scope.spawn(move || {
                    cases
                        .iter()
                        .skip(worker)
                        .step_by(workers)
                        .map(|(label, source)| solve_case(label, source))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().flat_map(|handle| handle.join().expect("a worker panicked")).collect()
    });

    let count = |f: &dyn Fn(&Solved) -> bool| solved.iter().filter(|s| f(s)).count();
    let total = solved.len();
    let explicit_realizable = count(&|s| s.outcome.explicit == Explicit::Realizable);
    let explicit_unrealizable = count(&|s| s.outcome.explicit == Explicit::Unrealizable);
    let sensor_essential = count(&|s| s.blind == Some(Explicit::Unrealizable));
    let engine_realizable = count(&|s| s.outcome.engine == Said::Realizable);
    let engine_unrealizable = count(&|s| s.outcome.engine == Said::Unrealizable);
    let inconclusive = count(&|s| s.outcome.engine == Said::Inconclusive);
    let agree = count(&|s| s.outcome.agrees());
    let disagree = count(&|s| s.outcome.disagrees());
    eprintln!(
        "differential: {total} games in {:.1?}; explicit solver: {explicit_realizable} realizable \
         ({sensor_essential} of them only because of a sensor), {explicit_unrealizable} unrealizable; \
         engine: {engine_realizable} realizable, {engine_unrealizable} unrealizable, {inconclusive} inconclusive; \
         {agree} agree, {disagree} disagree",
        started.elapsed()
    );
    for s in solved.iter().filter(|s| s.outcome.engine == Said::Inconclusive) {
        eprintln!("  inconclusive: {} (explicit: {:?}): {}", s.label, s.outcome.explicit, s.outcome.reason);
    }
    solved.sort_by(|a, b| b.seconds.total_cmp(&a.seconds));
    for s in solved.iter().take(3) {
        eprintln!("  slowest: {} {:.2} s", s.label, s.seconds);
    }

    if let Some(first) = solved.iter().find(|s| s.outcome.disagrees()) {
        let shrunk = shrink(&first.source, |text| outcome_of(text).is_some_and(|o| o.disagrees()));
        let after = outcome_of(&shrunk).expect("the shrunk source still checks");
        let all: Vec<&str> = solved.iter().filter(|s| s.outcome.disagrees()).map(|s| s.label.as_str()).collect();
        panic!(
            "{disagree} disagreement(s): {all:?}\nfirst: {} (explicit {:?}, engine {:?})\n\
             shrunk source (explicit {:?}, engine {:?}):\n{shrunk}\n\noriginal source:\n{}",
            first.label, first.outcome.explicit, first.outcome.engine, after.explicit, after.engine, first.source
        );
    }
    assert!(total >= 300, "only {total} games");
    assert!(explicit_unrealizable * 5 >= total, "fewer than 20% unrealizable games: {explicit_unrealizable}");
    assert!(sensor_essential > 0, "no game is realizable only because of a sensor");
    assert!(
        inconclusive * 10 <= total,
        "{inconclusive} of {total} games inconclusive (more than 10%); see the list above"
    );
}

/// The shrinker ends in a text that keeps the property and from which no single
/// line can be deleted without losing it (checked with the cheap explicit solver).
#[test]
fn differential_shrinker_is_one_line_minimal() {
    let unrealizable =
        |text: &str| game_of(text).and_then(|game| explicit_verdict(&game)) == Some(Explicit::Unrealizable);
    let source = (0..SEEDS)
        .map(|seed| random_game_variant(seed, Variant::default()))
        .find(|source| unrealizable(source))
        .expect("some generated game is unrealizable");
    let shrunk = shrink(&source, unrealizable);
    assert!(unrealizable(&shrunk), "{shrunk}");
    assert!(shrunk.lines().count() < source.lines().count(), "nothing was deleted from\n{source}");
    let lines: Vec<&str> = shrunk.lines().collect();
    for index in 0..lines.len() {
        let mut fewer = lines.clone();
        fewer.remove(index);
        assert!(!unrealizable(&fewer.join("\n")), "line {index} of the shrunk text could go:\n{shrunk}");
    }
}
