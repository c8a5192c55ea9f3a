//! Counterexample selection (`refine::select`, issue 17) on the pouring models of
//! `tests/models/pour*.psg`: buckets start empty, the environment pours at most 1 in
//! all, and a bucket above 0.9 is unsafe. In the first abstract game the environment's
//! least-rank choice is an unsafe class no pour reaches (several buckets above 0.9 at
//! once); refining it split the initial class with ever more atoms (6, 21, 86, ...)
//! and the engine never finished. A reachable unsafe successor of the same node makes
//! the tree genuine in the first iteration, and its certificate must be checked like
//! any other.

use std::path::PathBuf;
use std::time::Duration;

use psg::abstraction::{AbstractionLimits, Abstractor, Predicates};
use psg::check::check_source;
use psg::engine::{Engine, Limits, Method, Verdict};
use psg::game::{solve, CounterexampleTree, Winner};
use psg::ir::Game;
use psg::refine::{Analyser, Analysis, FeasibleChoice};

use super::{psg, root, text};

/// The models the selection decides, all unrealizable.
const POUR: [&str; 6] = [
    "tests/models/pour4.psg",
    "tests/models/pour5.psg",
    "tests/models/pour4_hidden.psg",
    "tests/models/pour5_hidden.psg",
    "tests/models/pour4_when.psg",
    "tests/models/pour5_when.psg",
];

fn game(name: &str) -> Game {
    let source = std::fs::read_to_string(root().join(name)).unwrap_or_else(|error| panic!("{name}: {error}"));
    check_source(&source).1.game.unwrap_or_else(|| panic!("{name} does not check"))
}

/// Limits a regression reaches instead of hanging: without the selection the engine
/// is past 80 predicates by the third iteration.
fn limits() -> Limits {
    Limits { max_iterations: 5, timeout: Some(Duration::from_secs(60)), max_states: 20_000 }
}

#[test]
fn the_engine_finds_the_pour_models_unrealizable_in_one_iteration_with_a_checked_certificate() {
    for name in POUR {
        let mut engine = Engine::new(game(name), limits());
        assert_eq!(engine.method, Method::Cegar, "Engine::new runs abstraction refinement");
        let verdict = engine.run();
        assert!(matches!(verdict, Verdict::Unrealizable(_)), "{name}: {verdict:?}");
        assert_eq!(engine.iterations.len(), 1, "{name}");
        assert!(engine.predicates.len() <= 8, "{name}: {} predicates", engine.predicates.len());
        // The certificate is the selected tree's counter-strategy; the checker accepts
        // it again from the model alone.
        let certificate = engine.certificate.clone().unwrap_or_else(|| panic!("{name}: no certificate"));
        let checked = psg::certify::check(engine.model(), &certificate, Some(Duration::from_secs(60)));
        assert!(checked.is_ok(), "{name}: {checked:?}");
    }
}

#[test]
fn psg_certify_accepts_the_counter_strategies_of_pour4_and_pour5() {
    let dir = std::env::temp_dir().join(format!("psg-lean-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|error| panic!("cannot create {}: {error}", dir.display()));
    for name in ["tests/models/pour4.psg", "tests/models/pour5.psg", "tests/models/pour4_hidden.psg"] {
        let certificate: PathBuf = dir.join(name.replace('/', "_") + ".json");
        let certificate = certificate.display().to_string();
        // `--engine auto` would solve the fully observed models with the symbolic
        // engine; the selection is abstraction refinement's.
        let output = psg(&["solve", name, "--engine", "cegar", "--timeout", "60", "--certificate", &certificate]);
        assert_eq!(output.status.code(), Some(10), "{name}: {}{}", text(&output.stdout), text(&output.stderr));
        let output = psg(&["certify", name, &certificate]);
        let said = text(&output.stdout);
        assert_eq!(output.status.code(), Some(0), "{name}: {said}{}", text(&output.stderr));
        assert!(said.contains("certificate accepted: unrealizable"), "{name}: {said}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The mechanism on pour4's first abstract game: the tree of least ranks is spurious,
/// the one `FeasibleChoice` selects differs from it only in the environment's choice,
/// and is genuine.
#[test]
fn feasible_choice_replaces_an_unreachable_unsafe_successor_by_a_reachable_one() {
    psg::smt::in_fresh_context(|| {
        let game = game("tests/models/pour4.psg");
        let predicates = Predicates::initial(&game);
        let mut abstractor = Abstractor::new(&game, &predicates, None).expect("an abstractor");
        let limits = AbstractionLimits { max_states: 20_000, deadline: None };
        let abstract_game = abstractor.build(limits).expect("the abstract game");
        let interpretation = abstractor.interpretation().clone();
        let solution = solve(&abstract_game);
        assert_eq!(solution.winner, Winner::Environment);
        let root =
            abstract_game.initial.iter().copied().find(|id| solution.rank[*id].is_some()).expect("a losing root");

        let least = CounterexampleTree::build(&abstract_game, &solution, root);
        let mut choice = FeasibleChoice::new(&game, &predicates, &abstract_game, None);
        let selected =
            CounterexampleTree::build_with(&abstract_game, &solution, root, |tree, parent, letter, candidates| {
                choice.choose(tree, parent, letter, candidates)
            });
        assert!(choice.checks > 0);
        assert_eq!(least.len(), selected.len());
        let sets = |tree: &CounterexampleTree| tree.nodes.iter().map(|node| node.set).collect::<Vec<_>>();
        assert_ne!(sets(&least), sets(&selected));
        for (a, b) in least.nodes.iter().zip(&selected.nodes) {
            assert_eq!((a.parent, a.letter, a.leaf), (b.parent, b.letter, b.leaf));
            // Both are rank-decreasing strategies.
            if let Some(parent) = b.parent {
                assert!(solution.rank[b.set] < solution.rank[selected.nodes[parent].set]);
            }
        }

        let analyse = |tree: &CounterexampleTree| {
            Analyser::new(&game, &predicates, &abstract_game, &interpretation, tree, 1, None).genuine()
        };
        assert!(analyse(&least).is_none(), "the least-rank tree is spurious");
        assert!(matches!(analyse(&selected), Some(Analysis::Genuine(_))), "the selected tree is genuine");
    })
}

/// Refinement adds the atoms a node formula needs, not all of them (issue 17): on the
/// blind Cinderella game (C = 2.5, no bucket observed) each of the first refinements
/// keeps a few of the hundreds of atoms its node formula has, and each one cuts a
/// different spurious trace. Adding every atom made 134 predicates after four
/// iterations, and the abstraction never finished.
#[test]
fn refinement_keeps_only_the_atoms_that_suffice() {
    let mut engine = Engine::new(
        game("examples/benchmarks/partial/cinderella-2.5-blind.psg"),
        Limits { max_iterations: 4, ..limits() },
    );
    let mut refined = Vec::new();
    for _ in 0..4 {
        let iteration = engine.step();
        assert!(iteration.verdict.is_none(), "{:?}", iteration.verdict);
        let line = iteration
            .explanation
            .iter()
            .find(|line| line.contains("is infeasible from node"))
            .unwrap_or_else(|| panic!("no precondition refinement: {:?}", iteration.explanation))
            .clone();
        // Either the refinement picked some of the new atoms, or there were only a
        // few new ones (one predicate per meaning leaves fewer candidates): lean both.
        assert!(line.contains("suffice") || iteration.added.len() <= 3, "{line}: {} added", iteration.added.len());
        let trace = line.split(';').next().unwrap_or_default().to_string();
        assert!(!refined.contains(&trace), "the same spurious trace twice: {trace}");
        refined.push(trace);
    }
    assert!(engine.predicates.len() <= 20, "{} predicates after 4 refinements", engine.predicates.len());
}
