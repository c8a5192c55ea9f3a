//! Differential test: the abstraction-refinement engine against the explicit-state
//! solver (`psg::explicit`) on small generated finite games with partial
//! information. The two share only the front end and the IR, so a game that one
//! calls realizable and the other unrealizable is a bug in one of them.
//!
//! The games come in families (generator variants), each reaching some part of the
//! language the others leave out: `turn` in `init`, several outputs, enum-to-enum
//! atoms, definitions, the plain environment formula, several `allow` clauses, wider
//! ranges, and all of them at once. Per family the test prints (to stdout, seen with
//! `cargo test --test it differential -- --nocapture`) how many games agree, disagree
//! or are inconclusive, and why. It fails on any disagreement that is not in
//! [`KNOWN_DISAGREEMENTS`], on any verdict that [`check_outcome`] rejects (its certificate,
//! read back as `psg certify` reads a file, must be accepted), and when a
//! family has more inconclusive games than its allowance (0 for the base games).
//! Games on which z3 aborts the process are listed in [`KNOWN_ABORTS`] and skipped.
//!
//! On a disagreement the generated source is shrunk by deleting single lines
//! (keeping only texts that still check and still disagree) before the test fails
//! with the seed, the shrunk source and both verdicts.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use psg::certify::compare_lowerings;
use psg::check::check_source;
use psg::check::reference::lower_as_written;
use psg::engine::{Engine, EngineChoice, Limits, Method, Verdict};
use psg::explicit::generate::{random_game_variant, Features, Variant};
use psg::explicit::{self, Verdict as Explicit};
use psg::ir::Game;

/// A family of generated games: a generator variant, the seeds drawn from it, and
/// how many of its games the engine may leave inconclusive.
struct Family {
    name: &'static str,
    variant: Variant,
    seeds: u64,
    /// Inconclusive engine runs tolerated. Each is reported with its reason; a
    /// non-zero allowance must say in a comment why it cannot be 0.
    inconclusive_allowance: usize,
    /// Which engine decides the family's games.
    engine: EngineChoice,
}

/// The families whose games are solved without reckoning (`Engine::plain`).
const PLAIN_FAMILIES: [&str; 2] = ["base_plain", "all_features_plain"];

/// Games per family, unless a family says otherwise.
const SEEDS: u64 = 90;

const fn with(features: Features) -> Variant {
    Variant { all_observed: false, extra_sensor: false, features }
}

const NONE: Features = Features {
    turn_in_init: false,
    more_outputs: false,
    enum_atoms: false,
    defines: false,
    plain_environment: false,
    several_allows: false,
    wide_ranges: false,
    folding: false,
    system_updates: false,
    reach: false,
    recurrence: false,
    persistence: false,
};

/// The families: the base generator and its two metamorphic variants, one family per
/// language feature, and all features together (with and without every input
/// observed, so that both verdicts are common).
const FAMILIES: [Family; 28] = [
    Family { name: "base", variant: with(NONE), seeds: 150, inconclusive_allowance: 0, engine: EngineChoice::Cegar },
    // The same games solved exactly as their sensors say (`Engine::plain`): most
    // generated hidden inputs are reckoned (a hidden input the environment keeps from a
    // known start), which would leave the knowledge sets of the plain engine little
    // compared.
    Family {
        name: "base_plain",
        variant: with(NONE),
        seeds: 150,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "all_observed",
        variant: Variant { all_observed: true, extra_sensor: false, features: NONE },
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "extra_sensor",
        variant: Variant { all_observed: false, extra_sensor: true, features: NONE },
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "turn_in_init",
        variant: with(Features { turn_in_init: true, ..NONE }),
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "more_outputs",
        variant: with(Features { more_outputs: true, ..NONE }),
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "enum_atoms",
        variant: with(Features { enum_atoms: true, ..NONE }),
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "defines",
        variant: with(Features { defines: true, ..NONE }),
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "plain_environment",
        variant: with(Features { plain_environment: true, ..NONE }),
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "several_allows",
        variant: with(Features { several_allows: true, ..NONE }),
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "wide_ranges",
        variant: with(Features { wide_ranges: true, ..NONE }),
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "all_features",
        variant: with(Features::ALL),
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "all_features_plain",
        variant: with(Features::ALL),
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "all_features_observed",
        variant: Variant { all_observed: true, extra_sensor: false, features: Features::ALL },
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    // Updates and inits whose meaning depends on deciding what they mention before
    // folding (issue 25). The explicit solver reads the same lowered game as the
    // engine, so only the engine's comparison with the model as written (a rejected
    // certificate, hence an inconclusive game) shows a lowering that folds first.
    Family {
        name: "folding",
        variant: with(Features { folding: true, ..NONE }),
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    // System updates (issue 29): a counter the system's own move steps, resets or sets,
    // with partial information (cegar) and with every input observed (auto, and the
    // symbolic engine alone).
    Family {
        name: "system_updates",
        variant: with(Features { system_updates: true, ..NONE }),
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "system_updates_observed",
        variant: Variant {
            all_observed: true,
            extra_sensor: false,
            features: Features { system_updates: true, ..NONE },
        },
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Auto,
    },
    Family {
        name: "system_updates_symbolic",
        variant: Variant {
            all_observed: true,
            extra_sensor: false,
            features: Features { system_updates: true, ..NONE },
        },
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Symbolic,
    },
    // The symbolic engine on the fully observed games: it must agree with the explicit
    // solver as the abstraction does, certificates included.
    Family {
        name: "all_observed_symbolic",
        variant: Variant { all_observed: true, extra_sensor: false, features: NONE },
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Symbolic,
    },
    Family {
        name: "all_features_observed_symbolic",
        variant: Variant { all_observed: true, extra_sensor: false, features: Features::ALL },
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Symbolic,
    },
    // Reach goals (issue 27), with every input observed: the symbolic engine's
    // attractor inside the safety region against the explicit solver's, rankings and
    // traps checked.
    Family {
        name: "reach_observed",
        variant: Variant { all_observed: true, extra_sensor: false, features: Features { reach: true, ..NONE } },
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Auto,
    },
    Family {
        name: "reach_all_features_observed",
        variant: Variant {
            all_observed: true,
            extra_sensor: false,
            features: Features { reach: true, ..Features::ALL },
        },
        seeds: SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Symbolic,
    },
    // Büchi and co-Büchi goals (issue 27), with every input observed (the explicit
    // solver refuses them with partial information, and abstraction refinement too):
    // the symbolic engine's nested fixpoints against the explicit solver's, the
    // system's and the environment's sets checked.
    Family {
        name: "recurrence_observed",
        variant: Variant { all_observed: true, extra_sensor: false, features: Features { recurrence: true, ..NONE } },
        seeds: LIVE_SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Auto,
    },
    Family {
        name: "recurrence_all_features_observed",
        variant: Variant {
            all_observed: true,
            extra_sensor: false,
            features: Features { recurrence: true, ..Features::ALL },
        },
        seeds: LIVE_SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Symbolic,
    },
    Family {
        name: "persistence_observed",
        variant: Variant { all_observed: true, extra_sensor: false, features: Features { persistence: true, ..NONE } },
        seeds: LIVE_SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Auto,
    },
    Family {
        name: "persistence_all_features_observed",
        variant: Variant {
            all_observed: true,
            extra_sensor: false,
            features: Features { persistence: true, ..Features::ALL },
        },
        seeds: LIVE_SEEDS,
        inconclusive_allowance: 0,
        engine: EngineChoice::Symbolic,
    },
    // Reach goals under partial information: abstraction refinement's ranked
    // controllers, safety counter-strategies and counter-strategies with loops against
    // the explicit solver's knowledge-set attractor. The abstraction counts a knowledge
    // set as in the goal only as a whole and confirms only loops whose concrete states
    // repeat, so inconclusive runs are expected (`lasso-unconfirmed`); they are
    // counted and printed, and a decided verdict that disagrees fails.
    Family {
        name: "reach_hidden",
        variant: with(Features { reach: true, ..NONE }),
        seeds: SEEDS,
        inconclusive_allowance: SEEDS as usize,
        engine: EngineChoice::Cegar,
    },
    Family {
        name: "reach_features_hidden",
        variant: with(Features { reach: true, ..Features::ALL }),
        seeds: SEEDS,
        inconclusive_allowance: SEEDS as usize,
        engine: EngineChoice::Cegar,
    },
];

/// Games per Büchi and co-Büchi family: 30. With 250 each in `recurrence_observed` and
/// `persistence_observed` (500 games) the engine agreed with the explicit solver on
/// the 498 it decided, but the two took 400 s of two workers' time on a loaded
/// machine, and two co-Büchi games reached the 10 s limit.
const LIVE_SEEDS: u64 = 30;

/// Disagreements known and reported but not yet fixed, as (family, seed). Each entry
/// is an engine bug (the explicit solver's verdict was checked by hand); the lead
/// removes it with the fix. A listed game that no longer disagrees fails the test, so
/// the list cannot go stale.
const KNOWN_DISAGREEMENTS: &[(&str, u64)] = &[];

/// Games on which the engine takes the whole test process down, as (family, seed): a
/// solver that fails an internal assertion and exits, which no `catch_unwind` can
/// stop; the engine is not run on them, and the table counts them as skipped. None
/// today. Until psg did its own model-based projection (src/smt/projection.rs), z3's
/// aborted on all_features 60 (and, beyond the seeds run here, on turn_in_init 127 and
/// 146, all_features 193 and all_features_observed 125): "ASSERTION VIOLATION
/// spacer_qe_project.cpp:495", exit 114. Those games are now
/// [`games_that_stopped_z3_get_verdicts_that_agree`]'s, and the game shrunk from
/// turn_in_init 127 is `tests/models/environment_first_projection.psg`.
const KNOWN_ABORTS: &[(&str, u64)] = &[];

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
    /// Environment dead ends the explicit solver reached (wins the system did not earn).
    dead_ends: usize,
    engine: Said,
    /// The engine's reason, when inconclusive.
    reason: String,
    /// What [`check_outcome`] found wrong with the engine's verdict, if anything.
    rejected: Option<String>,
    /// Whether the verdict's certificate is a knowledge strategy.
    by_knowledge: bool,
    /// Whether the engine reckoned some hidden input (solved the game with it observed).
    reckoned: bool,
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

/// The reason of an inconclusive run, as a short kind for the table.
fn reason_kind(reason: &str) -> &'static str {
    const KINDS: [(&str, &str); 13] = [
        ("abstract reach game", "lasso unconfirmed"),
        ("unrolls into more than", "counterexample too large"),
        ("refinement gave up", "refinement gave up"),
        ("agrees with the model as written", "lowering differs"),
        ("iteration limit", "iteration limit"),
        ("time limit", "time limit"),
        ("state limit", "state limit"),
        ("independent check", "controller check failed"),
        ("replay", "replay failed"),
        ("no new predicate", "no new predicate"),
        ("z3", "z3 unknown"),
        ("internal error", "internal error"),
        ("interrupted", "interrupted"),
    ];
    KINDS.iter().find(|(needle, _)| reason.contains(needle)).map_or("other", |&(_, kind)| kind)
}

fn game_of(source: &str) -> Option<Game> {
    check_source(source).1.game
}

fn explicit_verdict(game: &Game) -> Option<Explicit> {
    Some(explicit::solve(game, explicit::Limits::default()).ok()?.verdict)
}

/// The per-game check of the engine's verdict, after it is given: a verdict comes
/// with its certificate, which, written as a file and read back as `psg certify` reads
/// it (formulas lowered against the model's source), the checker accepts; an
/// inconclusive run has none. `Err` says what is wrong.
fn check_outcome(source: &str, game: &Game, engine: &Engine, verdict: &Verdict) -> Result<(), String> {
    let decided = matches!(verdict, Verdict::Realizable | Verdict::Unrealizable(_));
    if let Verdict::Unrealizable(witness) = verdict {
        if witness.traces.is_empty() {
            return Err("an Unrealizable verdict with an empty witness".to_string());
        }
    }
    let Some(certificate) = &engine.certificate else {
        return if decided { Err(format!("the {} verdict has no certificate", verdict.name())) } else { Ok(()) };
    };
    if !decided {
        return Err(format!("an {} run kept a certificate", verdict.name()));
    }
    let text = psg::engine::certificate::written(game, certificate).to_json();
    let read = psg::certify::Certificate::from_json(&text).map_err(|error| format!("the certificate file: {error}"))?;
    if read.verdict() != verdict.name() {
        return Err(format!("a {} certificate for a {} verdict", read.verdict(), verdict.name()));
    }
    let lowered = psg::certify::lower_certificate(source, &read).map_err(|error| error.to_string())?;
    psg::certify::check(game, &lowered, None).map(|_| ()).map_err(|rejection| format!("psg certify: {rejection}"))
}

/// Both verdicts for a checked game, or `None` when the explicit solver cannot
/// handle it (it never should for generated games).
fn outcome(source: &str, game: &Game, choice: EngineChoice) -> Option<Outcome> {
    outcome_with(source, game, choice, psg::engine::KNOWLEDGE_SEARCH_ABOVE, true)
}

/// [`outcome`], with counterexample trees of more than `knowledge_search_above` nodes
/// followed on the system's knowledge first, and hidden inputs reckoned when
/// `reckoning` says so (else the game is solved exactly as its sensors say).
fn outcome_with(
    source: &str,
    game: &Game,
    choice: EngineChoice,
    knowledge_search_above: usize,
    reckoning: bool,
) -> Option<Outcome> {
    let solved = explicit::solve(game, explicit::Limits::default()).ok()?;
    let (explicit, dead_ends) = (solved.verdict, solved.dead_ends);
    let mut engine = if reckoning {
        Engine::new(game.clone(), engine_limits())
    } else {
        Engine::plain(game.clone(), engine_limits())
    };
    engine.knowledge_search_above = knowledge_search_above;
    // As `psg solve` does: the verdict stands only if the game is the model as written.
    engine.as_written = Some(lower_as_written(&check_source(source).0.model).map_err(|error| error.to_string()));
    let method = engine.choose(choice).expect("the family's engine applies to its games");
    if choice == EngineChoice::Symbolic {
        assert_eq!(method, Method::Symbolic);
    }
    let verdict = engine.run().clone();
    let rejected = check_outcome(source, game, &engine, &verdict).err();
    let by_knowledge = matches!(
        engine.certificate.as_ref().map(|certificate| &certificate.evidence),
        Some(psg::certify::Evidence::Unrealizable { knowledge_strategy: Some(_), .. })
    );
    let reckoned = engine.reckoning.is_some();
    let (engine, reason) = match verdict {
        Verdict::Realizable => (Said::Realizable, String::new()),
        Verdict::Unrealizable(_) => (Said::Unrealizable, String::new()),
        Verdict::Inconclusive(reason) => (Said::Inconclusive, reason.to_string()),
        // Nothing interrupts these runs.
        Verdict::Interrupted => (Said::Inconclusive, "interrupted".to_string()),
    };
    Some(Outcome { explicit, dead_ends, engine, reason, rejected, by_knowledge, reckoned })
}

/// The outcome of a source text that checks without errors.
fn outcome_of(source: &str, choice: EngineChoice) -> Option<Outcome> {
    outcome(source, &game_of(source)?, choice)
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

/// Which sensors [`blind`] keeps.
#[derive(Clone, Copy)]
enum Keep {
    Nothing,
    /// `observe x always`, which system guards may read (E0108).
    AlwaysObserved,
}

/// The source with every predicate sensor deleted and every input unobserved, except
/// those `keep` says.
fn blind(source: &str, keep: Keep) -> String {
    source
        .lines()
        .filter(|line| !line.starts_with("sensor "))
        .map(|line| match line.strip_prefix("observe ") {
            Some(rest) if matches!(keep, Keep::Nothing) || !rest.ends_with(" always") => {
                format!("observe {} never", rest.split_whitespace().next().unwrap_or(""))
            }
            _ => line.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// One generated game.
struct Case {
    family: &'static str,
    engine: EngineChoice,
    /// Whether the engine reckons hidden inputs (all but [`PLAIN_FAMILIES`]).
    reckoning: bool,
    seed: u64,
    source: String,
}

impl Case {
    fn label(&self) -> String {
        format!("{} seed {}", self.family, self.seed)
    }

    fn known_bad(&self) -> bool {
        KNOWN_DISAGREEMENTS.contains(&(self.family, self.seed))
    }

    fn known_abort(&self) -> bool {
        KNOWN_ABORTS.contains(&(self.family, self.seed))
    }
}

/// The families to run: all of them, or those `PSG_DIFFERENTIAL_FAMILIES` names
/// (comma-separated), for a quick run of one; the assertions over all families are
/// then left out.
fn selected_families() -> Option<Vec<String>> {
    std::env::var("PSG_DIFFERENTIAL_FAMILIES").ok().map(|names| names.split(',').map(str::to_string).collect())
}

fn cases() -> Vec<Case> {
    let selected = selected_families();
    FAMILIES
        .iter()
        .filter(|family| selected.as_ref().is_none_or(|names| names.iter().any(|name| name == family.name)))
        .flat_map(|family| {
            (0..family.seeds).map(|seed| Case {
                family: family.name,
                engine: family.engine,
                reckoning: !PLAIN_FAMILIES.contains(&family.name),
                seed,
                source: random_game_variant(seed, family.variant),
            })
        })
        .collect()
}

/// One solved case.
struct Solved<'c> {
    case: &'c Case,
    outcome: Outcome,
    /// For games the explicit solver calls realizable: its verdict once every sensor
    /// is removed, or when that text does not check (guards may read observed inputs)
    /// every sensor but `observe x always`.
    blind: Option<Explicit>,
    seconds: f64,
}

fn solve_case(case: &Case) -> Solved<'_> {
    let started = Instant::now();
    let label = case.label();
    let source = &case.source;
    let game = game_of(source).unwrap_or_else(|| panic!("{label} does not check:\n{source}"));
    let outcome = outcome_with(source, &game, case.engine, psg::engine::KNOWLEDGE_SEARCH_ABOVE, case.reckoning)
        .unwrap_or_else(|| panic!("{label}: the explicit solver failed:\n{source}"));
    let blind = match outcome.explicit {
        Explicit::Realizable => game_of(&blind(source, Keep::Nothing))
            .or_else(|| game_of(&blind(source, Keep::AlwaysObserved)))
            .and_then(|game| explicit_verdict(&game)),
        Explicit::Unrealizable => None,
    };
    Solved { case, outcome, blind, seconds: started.elapsed().as_secs_f64() }
}

/// The counts of one family.
#[derive(Default)]
struct Tally {
    games: usize,
    explicit_realizable: usize,
    /// Realizable, but unrealizable with every sensor removed.
    sensor_essential: usize,
    /// Realizable, with an environment dead end reached (perhaps a win by default).
    dead_end: usize,
    agree: usize,
    disagree: usize,
    inconclusive: BTreeMap<&'static str, usize>,
    rejected: usize,
    /// Games the engine solved with a reckoned input observed.
    reckoned: usize,
    /// Not run: in [`KNOWN_ABORTS`].
    skipped: usize,
    seconds: f64,
}

impl Tally {
    fn inconclusive(&self) -> usize {
        self.inconclusive.values().sum()
    }
}

/// The per-family table: games, the explicit solver's realizable count, how many of
/// those need a sensor, how many reach an environment dead end and how many the engine solved with a
/// reckoned input, agree / disagree / inconclusive (by reason), verdicts
/// `check_outcome` rejected, games skipped as known aborts, and the time spent on the
/// family (summed over workers).
fn table(tallies: &BTreeMap<&'static str, Tally>) -> String {
    let mut text = format!(
        "{:<22} {:>5} {:>6} {:>6} {:>8} {:>8} {:>5} {:>8} {:>12} {:>8} {:>7} {:>7}  inconclusive by reason\n",
        "family",
        "games",
        "real.",
        "sensor",
        "dead end",
        "reckoned",
        "agree",
        "disagree",
        "inconclusive",
        "rejected",
        "skipped",
        "seconds"
    );
    let mut total = Tally::default();
    for family in &FAMILIES {
        let Some(t) = tallies.get(family.name) else { continue };
        let reasons: Vec<String> = t.inconclusive.iter().map(|(kind, n)| format!("{kind}: {n}")).collect();
        text += &format!(
            "{:<22} {:>5} {:>6} {:>6} {:>8} {:>8} {:>5} {:>8} {:>12} {:>8} {:>7} {:>7.1}  {}\n",
            family.name,
            t.games,
            t.explicit_realizable,
            t.sensor_essential,
            t.dead_end,
            t.reckoned,
            t.agree,
            t.disagree,
            t.inconclusive(),
            t.rejected,
            t.skipped,
            t.seconds,
            reasons.join(", ")
        );
        total.games += t.games;
        total.explicit_realizable += t.explicit_realizable;
        total.sensor_essential += t.sensor_essential;
        total.dead_end += t.dead_end;
        total.reckoned += t.reckoned;
        total.agree += t.agree;
        total.disagree += t.disagree;
        total.rejected += t.rejected;
        total.skipped += t.skipped;
        total.seconds += t.seconds;
        for (kind, n) in &t.inconclusive {
            *total.inconclusive.entry(kind).or_default() += n;
        }
    }
    text += &format!(
        "{:<22} {:>5} {:>6} {:>6} {:>8} {:>8} {:>5} {:>8} {:>12} {:>8} {:>7} {:>7.1}\n",
        "total",
        total.games,
        total.explicit_realizable,
        total.sensor_essential,
        total.dead_end,
        total.reckoned,
        total.agree,
        total.disagree,
        total.inconclusive(),
        total.rejected,
        total.skipped,
        total.seconds
    );
    text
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
                    let mine = cases.iter().filter(|case| !case.known_abort()).skip(worker).step_by(workers);
                    mine.map(solve_case).collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().flat_map(|handle| handle.join().expect("a worker panicked")).collect()
    });

    let mut tallies: BTreeMap<&'static str, Tally> = BTreeMap::new();
    for case in cases.iter().filter(|case| case.known_abort()) {
        tallies.entry(case.family).or_default().skipped += 1;
    }
    for s in &solved {
        let t = tallies.entry(s.case.family).or_default();
        t.games += 1;
        t.explicit_realizable += usize::from(s.outcome.explicit == Explicit::Realizable);
        t.sensor_essential += usize::from(s.blind == Some(Explicit::Unrealizable));
        t.dead_end += usize::from(s.outcome.explicit == Explicit::Realizable && s.outcome.dead_ends > 0);
        t.reckoned += usize::from(s.outcome.reckoned);
        t.agree += usize::from(s.outcome.agrees());
        t.disagree += usize::from(s.outcome.disagrees());
        t.rejected += usize::from(s.outcome.rejected.is_some());
        t.seconds += s.seconds;
        if s.outcome.engine == Said::Inconclusive {
            *t.inconclusive.entry(reason_kind(&s.outcome.reason)).or_default() += 1;
        }
    }
    let total = solved.len();
    let explicit_unrealizable = solved.iter().filter(|s| s.outcome.explicit == Explicit::Unrealizable).count();
    let sensor_essential = solved.iter().filter(|s| s.blind == Some(Explicit::Unrealizable)).count();
    println!(
        "differential: {total} games in {:.1?} on {workers} workers; {sensor_essential} realizable only because \
         of a sensor\n{}",
        started.elapsed(),
        table(&tallies)
    );
    for s in solved.iter().filter(|s| s.outcome.engine == Said::Inconclusive) {
        println!("  inconclusive: {} (explicit: {:?}): {}", s.case.label(), s.outcome.explicit, s.outcome.reason);
    }
    for s in solved.iter().filter(|s| s.case.known_bad()) {
        println!(
            "  known disagreement: {} (explicit {:?}, engine {:?})",
            s.case.label(),
            s.outcome.explicit,
            s.outcome.engine
        );
    }
    solved.sort_by(|a, b| b.seconds.total_cmp(&a.seconds));
    for s in solved.iter().take(3) {
        println!("  slowest: {} {:.2} s", s.case.label(), s.seconds);
    }

    let rejected: Vec<String> =
        solved.iter().filter_map(|s| Some(format!("{}: {}", s.case.label(), s.outcome.rejected.as_ref()?))).collect();
    assert!(rejected.is_empty(), "verdicts rejected by check_outcome: {rejected:#?}");
    let stale: Vec<String> =
        solved.iter().filter(|s| s.case.known_bad() && !s.outcome.disagrees()).map(|s| s.case.label()).collect();
    assert!(stale.is_empty(), "listed in KNOWN_DISAGREEMENTS but no longer disagreeing: {stale:?}");
    if let Some(first) = solved.iter().find(|s| s.outcome.disagrees() && !s.case.known_bad()) {
        let of = |text: &str| {
            let game = game_of(text)?;
            outcome_with(text, &game, first.case.engine, psg::engine::KNOWLEDGE_SEARCH_ABOVE, first.case.reckoning)
        };
        let shrunk = shrink(&first.case.source, |text| of(text).is_some_and(|o| o.disagrees()));
        let after = of(&shrunk).expect("the shrunk source still checks");
        let all: Vec<String> =
            solved.iter().filter(|s| s.outcome.disagrees() && !s.case.known_bad()).map(|s| s.case.label()).collect();
        panic!(
            "{} disagreement(s): {all:?}\nfirst: {} (explicit {:?}, engine {:?})\n\
             shrunk source (explicit {:?}, engine {:?}):\n{shrunk}\n\noriginal source:\n{}",
            all.len(),
            first.case.label(),
            first.outcome.explicit,
            first.outcome.engine,
            after.explicit,
            after.engine,
            first.case.source
        );
    }
    let selected = selected_families();
    for family in &FAMILIES {
        if selected.as_ref().is_some_and(|names| !names.iter().any(|name| name == family.name)) {
            continue;
        }
        let t = &tallies[family.name];
        assert!(
            t.inconclusive() <= family.inconclusive_allowance,
            "{}: {} of {} games inconclusive, more than the allowance of {}; see the list above",
            family.name,
            t.inconclusive(),
            t.games,
            family.inconclusive_allowance
        );
        // Both verdicts in every family, or the comparison is half vacuous.
        assert!(
            t.explicit_realizable > 0 && t.explicit_realizable < t.games,
            "{}: {} of {} games realizable",
            family.name,
            t.explicit_realizable,
            t.games
        );
    }
    if selected.is_some() {
        return;
    }
    assert!(total >= 1000, "only {total} games");
    assert!(explicit_unrealizable * 5 >= total, "fewer than 20% unrealizable games: {explicit_unrealizable}");
    assert!(sensor_essential > 0, "no game is realizable only because of a sensor");
    // Reckoning changes the game the engine solves: the comparison must cover it.
    let reckoned = solved.iter().filter(|s| s.outcome.reckoned).count();
    assert!(reckoned >= 10, "only {reckoned} games with a reckoned input: the reckoning is hardly compared");
}

/// The lowering of every generated game, against the model as written, lowered a
/// second time (`check::reference`); `folding` says whether the folding family's games
/// are the ones compared, or every other family's.
fn lowering_differences(folding: bool) -> Vec<String> {
    let mut differences = Vec::new();
    for case in cases().iter().filter(|case| (case.family == "folding") == folding) {
        let (parsed, checked) = check_source(&case.source);
        let game = checked.game.unwrap_or_else(|| panic!("{} does not check:\n{}", case.label(), case.source));
        let compared = lower_as_written(&parsed.model)
            .map_err(|error| error.to_string())
            .and_then(|reference| compare_lowerings(&game, &reference, None).map_err(|error| error.to_string()));
        if let Err(error) = compared {
            differences.push(format!("{}: {error}", case.label()));
        }
    }
    differences
}

#[test]
fn generated_games_are_lowered_as_written() {
    let differences = lowering_differences(false);
    assert!(differences.is_empty(), "{} games lowered differently: {differences:#?}", differences.len());
}

/// Fails until the checker decides the frame rule and the turn in `init` on the text as
/// written (issue 25, items 1 and 2).
#[test]
fn folding_sensitive_generated_games_are_lowered_as_written() {
    let differences = lowering_differences(true);
    assert!(differences.is_empty(), "{} games lowered differently: {differences:#?}", differences.len());
}

/// The folding family's games do contain what makes them folding-sensitive.
#[test]
fn the_folding_family_has_folding_sensitive_formulas() {
    let folding: Vec<String> =
        cases().into_iter().filter(|case| case.family == "folding").map(|case| case.source).collect();
    for needle in ["|| true)", "&& false)", "k * (", "0 * (", "(turn == environment || true)"] {
        assert!(folding.iter().any(|source| source.contains(needle)), "no folding game has `{needle}`");
    }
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

/// The generated games on which z3's own model-based projection exited the process,
/// and the model shrunk from one of them: with psg's projection the engine decides
/// them, and agrees with the explicit solver.
#[test]
fn games_that_stopped_z3_get_verdicts_that_agree() {
    let stopped = [
        ("turn_in_init", 127),
        ("turn_in_init", 146),
        ("all_features", 60),
        ("all_features", 193),
        ("all_features_observed", 125),
    ];
    let mut sources: Vec<(String, String)> = stopped
        .iter()
        .map(|(name, seed)| {
            let family = FAMILIES.iter().find(|family| family.name == *name).expect("a family");
            (format!("{name} seed {seed}"), random_game_variant(*seed, family.variant))
        })
        .collect();
    let shrunk = "tests/models/environment_first_projection.psg";
    sources.push((shrunk.to_string(), std::fs::read_to_string(super::root().join(shrunk)).expect("the model")));
    for (label, source) in sources {
        let outcome = outcome_of(&source, EngineChoice::Cegar)
            .unwrap_or_else(|| panic!("{label} does not check or solve:\n{source}"));
        assert!(
            outcome.agrees(),
            "{label}: explicit {:?}, engine {:?} ({})",
            outcome.explicit,
            outcome.engine,
            outcome.reason
        );
        assert!(outcome.rejected.is_none(), "{label}: {:?}", outcome.rejected);
    }
}

/// Every counterexample of the generated games followed on the system's knowledge
/// (`refine::knowledge`, trees of any size): the verdicts agree with the explicit
/// solver's, and the certificates (knowledge strategies where the search found one)
/// pass the checker as `psg certify` reads them. The games are the first seeds of the
/// abstraction-refinement families with every sensor removed (or all but the always
/// observed ones, where guards read them): hidden inputs, mostly unrealizable.
#[test]
fn knowledge_strategies_agree_with_the_explicit_solver() {
    let cases: Vec<Case> = cases()
        .into_iter()
        .filter(|case| case.engine == EngineChoice::Cegar && case.seed < 25 && !case.known_abort())
        .collect();
    let workers = 2;
    let outcomes: Vec<(String, String, Outcome)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|worker| {
                let cases = &cases;
                scope.spawn(move || {
                    let mut out = Vec::new();
                    for case in cases.iter().skip(worker).step_by(workers) {
                        let source = [Keep::Nothing, Keep::AlwaysObserved]
                            .into_iter()
                            .map(|keep| blind(&case.source, keep))
                            .find(|source| game_of(source).is_some());
                        let Some(source) = source else { continue };
                        let Some(game) = game_of(&source) else { continue };
                        let outcome = outcome_with(&source, &game, EngineChoice::Cegar, 0, true)
                            .unwrap_or_else(|| panic!("{}: the explicit solver failed", case.label()));
                        out.push((case.label(), source, outcome));
                    }
                    out
                })
            })
            .collect();
        handles.into_iter().flat_map(|handle| handle.join().expect("a worker panicked")).collect()
    });
    let by_knowledge = outcomes.iter().filter(|(_, _, outcome)| outcome.by_knowledge).count();
    let unrealizable = outcomes.iter().filter(|(_, _, outcome)| outcome.explicit == Explicit::Unrealizable).count();
    let agree = outcomes.iter().filter(|(_, _, outcome)| outcome.agrees()).count();
    println!(
        "knowledge: {} games, {unrealizable} unrealizable, {agree} agree, {by_knowledge} refuted by a knowledge strategy",
        outcomes.len()
    );
    for (label, source, outcome) in &outcomes {
        assert!(
            !outcome.disagrees(),
            "{label}: explicit {:?}, engine {:?}\n{source}",
            outcome.explicit,
            outcome.engine
        );
        assert!(outcome.rejected.is_none(), "{label}: {:?}\n{source}", outcome.rejected);
    }
    assert!(agree * 10 >= outcomes.len() * 9, "only {agree} of {} games decided", outcomes.len());
    assert!(by_knowledge * 2 >= unrealizable, "only {by_knowledge} of {unrealizable} unrealizable games by knowledge");
}

/// The README says how many games the differential test compares; the count is the
/// families' (a stale count told a new user of a smaller test than the one that runs).
#[test]
fn the_readme_states_the_differential_test_as_it_is() {
    let games = cases().len();
    let thousands = if games >= 1000 { format!("{},{:03}", games / 1000, games % 1000) } else { games.to_string() };
    let readme = std::fs::read_to_string(super::root().join("README.md")).unwrap_or_default().replace('\n', " ");
    let stated = format!("on {thousands} generated finite games in {} families", FAMILIES.len());
    assert!(readme.contains(&stated), "README.md should say `{stated}`");
}
