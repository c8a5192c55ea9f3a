//! The neighbour search must not change the abstract game: it only finds some
//! successors without the solver. Nor may the helper threads: a post-image is a set,
//! whichever thread enumerates it. These tests build each game three times, without
//! the search, with it, and with it and two helper threads, and require the same
//! knowledge sets, moves and initial sets.

use super::*;
use crate::check::check_source;
use crate::explicit::generate::random_game;

fn game(source: &str) -> Game {
    let (_, checked) = check_source(source);
    assert!(!checked.has_errors(), "model does not check:\n{source}");
    checked.game.expect("a checked game")
}

fn build(game: &Game, predicates: &Predicates, neighbours: bool, helpers: usize) -> (AbstractGame, u64) {
    crate::smt::in_fresh_context(|| {
        let mut abstractor = Abstractor::new(game, predicates, None).expect("predicates cover the game");
        abstractor.set_neighbour_search(neighbours);
        abstractor.set_helpers(helpers);
        let before = crate::smt::solver_calls(Phase::Abstraction);
        let built = abstractor.build(AbstractionLimits { max_states: 20_000, deadline: None }).expect("abstraction");
        (built, crate::smt::solver_calls(Phase::Abstraction) - before)
    })
}

/// Builds both ways, compares, and returns the solver calls (without, with).
fn same_game(game: &Game, predicates: &Predicates) -> (u64, u64) {
    let (plain, plain_calls) = build(game, predicates, false, 0);
    let (searched, searched_calls) = build(game, predicates, true, 0);
    let (shared, _) = build(game, predicates, true, 2);
    for (other, what) in [(&searched, "with the search"), (&shared, "with helper threads")] {
        assert_eq!(plain.sets, other.sets, "knowledge sets differ {what}");
        assert_eq!(plain.moves, other.moves, "moves differ {what}");
        assert_eq!(plain.initial, other.initial, "initial sets differ {what}");
        assert_eq!(plain.unsafe_sets, other.unsafe_sets, "unsafe sets differ {what}");
        assert_eq!(plain.dead_ends, other.dead_ends, "dead ends differ {what}");
    }
    (plain_calls, searched_calls)
}

fn example(path: &str) -> String {
    std::fs::read_to_string(format!("{}/examples/{path}", env!("CARGO_MANIFEST_DIR"))).expect("example exists")
}

/// The initial predicates of `source` and the extra atoms, lowered by appending each
/// as a specification (the last spec of the checked copy is the atom).
fn with_atoms(source: &str, atoms: &[&str]) -> (Game, Predicates) {
    let g = game(source);
    let mut predicates = Predicates::initial(&g);
    for atom in atoms {
        let extended = game(&format!("{source}\nalways not {atom}\n"));
        let formula = extended.specs.last().expect("the appended spec").clone();
        assert!(predicates.add_atom(&formula, Origin::User), "{atom} is new");
    }
    (g, predicates)
}

#[test]
fn examples_give_the_same_game_with_and_without_the_search() {
    for path in ["paper/example2.psg", "grid.psg", "guarded.psg", "lights.psg", "proximity.psg", "threshold_when.psg"] {
        let g = game(&example(path));
        same_game(&g, &Predicates::initial(&g));
    }
}

#[test]
fn refined_example2_gives_the_same_game_with_fewer_solver_calls() {
    // The predicates of the paper's second iteration, and some relative ones.
    let (g, predicates) =
        with_atoms(&example("paper/example2.psg"), &["x < 7", "x <= -3", "x - y < 2", "y <= 0.5", "x + y >= 3"]);
    let (plain, searched) = same_game(&g, &predicates);
    assert!(searched < plain, "the search saves solver calls: {searched} vs {plain}");
}

#[test]
fn random_finite_games_give_the_same_game_with_and_without_the_search() {
    for seed in 0..40 {
        let g = game(&random_game(seed));
        same_game(&g, &Predicates::initial(&g));
    }
}

#[test]
fn case_study_1_initial_predicates_give_the_same_game() {
    // Real-valued, with hidden y and obstacles that move freely: the search finds
    // most successors here, so this is where a wrong one would show.
    let g = game(&example("paper/case1.psg"));
    let (plain, searched) = same_game(&g, &Predicates::initial(&g));
    assert!(searched * 4 < plain, "the search saves most solver calls: {searched} vs {plain}");
}

/// A demand that asks for a few unbuilt sets at a time (`rounds` times), then for
/// everything: the completed game must be the one built in one go, numbered alike.
fn built_in_rounds(game: &Game, predicates: &Predicates, rounds: usize, helpers: usize) -> AbstractGame {
    crate::smt::in_fresh_context(|| {
        let mut abstractor = Abstractor::new(game, predicates, None).expect("predicates cover the game");
        abstractor.set_helpers(helpers);
        let mut asked = 0;
        abstractor
            .build_on_demand(AbstractionLimits { max_states: 20_000, deadline: None }, |partial| {
                asked += 1;
                let unbuilt: Vec<usize> = (0..partial.sets.len()).filter(|id| !partial.explored[*id]).collect();
                if asked > rounds || unbuilt.is_empty() {
                    return Demand::Everything;
                }
                // The last unbuilt sets first: the order of building differs from the
                // breadth-first one as much as it can.
                Demand::Sets(unbuilt.into_iter().rev().take(asked).collect())
            })
            .expect("abstraction")
    })
}

#[test]
fn a_game_built_on_demand_and_completed_is_the_whole_game() {
    let mut games: Vec<Game> = ["paper/example2.psg", "grid.psg", "lights.psg", "multi_output.psg", "deadline.psg"]
        .iter()
        .map(|path| game(&example(path)))
        .collect();
    games.extend((0..20).map(|seed| game(&random_game(seed))));
    for g in &games {
        let predicates = Predicates::initial(g);
        let (whole, _) = build(g, &predicates, true, 0);
        assert!(whole.is_complete());
        for (rounds, helpers) in [(1, 0), (4, 0), (4, 2)] {
            let completed = built_in_rounds(g, &predicates, rounds, helpers);
            assert!(completed.is_complete());
            assert_eq!(whole.sets, completed.sets, "knowledge sets differ after {rounds} rounds");
            assert_eq!(whole.moves, completed.moves, "moves differ after {rounds} rounds");
            assert_eq!(whole.initial, completed.initial, "initial sets differ after {rounds} rounds");
            assert_eq!(whole.unsafe_sets, completed.unsafe_sets, "unsafe sets differ after {rounds} rounds");
            assert_eq!(whole.dead_ends, completed.dead_ends, "dead ends differ after {rounds} rounds");
        }
    }
}

#[test]
fn a_demand_that_asks_for_nothing_builds_only_system_sets() {
    crate::smt::in_fresh_context(|| {
        let g = game(&example("paper/example2.psg"));
        let predicates = Predicates::initial(&g);
        let mut abstractor = Abstractor::new(&g, &predicates, None).expect("predicates cover the game");
        let partial = abstractor
            .build_on_demand(AbstractionLimits { max_states: 20_000, deadline: None }, |_| Demand::Done)
            .expect("abstraction");
        assert!(!partial.is_complete());
        for (id, set) in partial.sets.iter().enumerate() {
            // The initial sets and the environment sets their letters lead to.
            assert_eq!(partial.explored[id], set.player == Player::System || partial.unsafe_sets[id], "set {id}");
            if set.player == Player::Environment {
                assert!(partial.moves[id].is_empty());
            }
        }
        assert_eq!(partial.dead_ends, 0);
    })
}

/// A `sat` answer without a model is an unknown, never the end of an enumeration
/// (which would leave the post-image smaller than it is).
#[test]
fn sat_without_a_model_is_unknown() {
    let error = model_of_sat(None).expect_err("no model");
    assert!(matches!(&error, AbstractionError::SolverUnknown(reason) if reason.contains("no model")), "{error:?}");
}

/// A system move's post-image found by evaluating the predicates after the update
/// (`Interpretation::update_posts`) is the one the solver enumerates: the same game,
/// with fewer solver calls. Cinderella's blind update model, at 1 and 2 predicates past
/// the initial ones, and the counter-free follow game, whose `x0 + 1`-style atoms are
/// not predicates (solver) for some letters.
#[test]
fn system_posts_by_evaluation_are_the_solvers() {
    let cinderella = example("benchmarks/partial/cinderella-update-2.5-blind.psg");
    let follow = example("benchmarks/neider-follow-update.psg");
    for (source, atoms) in [
        (cinderella.as_str(), vec!["b1 <= 1.5"]),
        (cinderella.as_str(), vec!["b1 <= 1.5", "b2 + b3 <= 1"]),
        (follow.as_str(), vec!["x0 - x1 <= 1", "y0 <= y1"]),
    ] {
        let (game, predicates) = with_atoms(source, &atoms);
        let evaluated = build(&game, &predicates, false, 0);
        let solved = crate::smt::in_fresh_context(|| {
            let mut abstractor = Abstractor::new(&game, &predicates, None).expect("predicates cover the game");
            abstractor.interpretation.update_posts.clear();
            abstractor.set_neighbour_search(false);
            abstractor.set_helpers(0);
            let before = crate::smt::solver_calls(Phase::Abstraction);
            let built = abstractor.build(AbstractionLimits { max_states: 20_000, deadline: None }).expect("built");
            (built, crate::smt::solver_calls(Phase::Abstraction) - before)
        });
        assert_eq!(evaluated.0.sets, solved.0.sets, "{atoms:?}");
        assert_eq!(evaluated.0.moves, solved.0.moves, "{atoms:?}");
        assert_eq!(evaluated.0.initial, solved.0.initial, "{atoms:?}");
        assert!(evaluated.1 <= solved.1, "{atoms:?}: {} solver calls, {} without evaluation", evaluated.1, solved.1);
    }
    let (game, predicates) = with_atoms(&cinderella, &["b1 <= 1.5"]);
    let interpretation = Interpretation::new(&game, &predicates).expect("covers");
    assert!(interpretation.update_posts.iter().all(Option::is_some), "every pair empties to 0: all by evaluation");
}
