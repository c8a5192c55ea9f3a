//! The fixpoint on small games: verdicts, certificates accepted, and the formulas it
//! keeps.

use super::*;
use crate::check::check_source;

fn game(source: &str) -> Game {
    let (_, checked) = check_source(source);
    checked.game.unwrap_or_else(|| panic!("does not check:\n{source}"))
}

/// Buckets that start empty; the environment pours at most 1 in all; a bucket above
/// 0.9 is unsafe. The environment wins with its first pour (issue 17's minimal case,
/// with `n` buckets).
fn pour(n: usize) -> String {
    let names: Vec<String> = (1..=n).map(|i| format!("c{i}")).collect();
    let mut source = String::from("game pour\nenum E { go }\n");
    for name in &names {
        source.push_str(&format!("input {name}: real\n"));
    }
    source.push_str("output e: E\n");
    for name in &names {
        source.push_str(&format!("observe {name} always\n"));
    }
    let init: Vec<String> = names.iter().map(|name| format!("{name} == 0")).collect();
    let grow: Vec<String> = names.iter().map(|name| format!("{name}' >= {name}")).collect();
    let poured: Vec<String> = names.iter().map(|name| format!("({name}' - {name})")).collect();
    let unsafe_: Vec<String> = names.iter().map(|name| format!("{name} > 0.9")).collect();
    source.push_str(&format!("init {}\n", init.join(" && ")));
    source.push_str(&format!(
        "environment {{\n  when e == go: {} && {} <= 1\n}}\n",
        grow.join(" && "),
        poured.join(" + ")
    ));
    source.push_str(&format!("always not ({})\n", unsafe_.join(" || ")));
    source
}

/// A counter the environment raises by 1 or 2 and the system can reset; it must stay
/// below 5. Realizable: reset whenever the counter is 2 or more.
const COUNTER: &str = "game counter
enum M { wait, reset }
input x: int[0..9]
output u: M
observe x always
init x == 0 && u == wait
environment {
  when u == wait: x' >= x + 1 && x' <= x + 2
  when u == reset: x' == 0
}
always not (x >= 5)
";

/// Runs rounds to the end; the results of every round.
fn rounds(game: &Game) -> (Fixpoint, Vec<RoundResult>) {
    let mut fixpoint = Fixpoint::new(game);
    let mut results = Vec::new();
    loop {
        let result = fixpoint.round(game, None).unwrap_or_else(|failure| panic!("round failed: {failure:?}"));
        results.push(result.clone());
        if result != RoundResult::Continue || results.len() > 20 {
            return (fixpoint, results);
        }
    }
}

#[test]
fn pour_models_are_lost_in_the_first_round_and_the_losing_tree_ends_unsafe() {
    for n in [2, 4, 6] {
        let game = game(&pour(n));
        assert_eq!(applies(&game), Ok(()));
        let (fixpoint, results) = rounds(&game);
        assert_eq!(results.last(), Some(&RoundResult::Unrealizable), "{n} buckets: {results:?}");
        assert!(results.len() <= 2, "{n} buckets: {results:?}");
        let tree = fixpoint.losing_tree(&game, None).expect("a losing tree");
        // Every path ends in a lost node, and the root is an initial state.
        for path in tree.paths() {
            let leaf = &tree.nodes[*path.last().expect("a path has nodes")];
            assert!(leaf.lost, "{n} buckets: a path does not end lost");
        }
        let root = &tree.nodes[0];
        assert!(root.values.iter().take(n).all(|value| *value == Value::Num(crate::ir::Rational::zero())));
    }
}

#[test]
fn the_counter_is_realizable_and_its_region_says_where_reset_is_needed() {
    let game = game(COUNTER);
    let (fixpoint, results) = rounds(&game);
    assert_eq!(results.last(), Some(&RoundResult::Realizable), "{results:?}");
    assert!(fixpoint.finished);
    let regions = fixpoint.last();
    // The environment states with u == wait that stay safe whatever it adds: x <= 2.
    let wait = &regions.environment[0];
    let inside: Vec<i64> = (0..=9)
        .filter(|x| {
            let state = [Value::Num(crate::ir::Rational::from_i64(*x)), Value::Enum(0)];
            eval_formula(wait, &Valuation::current(&state, Player::Environment))
        })
        .collect();
    assert_eq!(inside, vec![0, 1, 2], "{}", game.show(wait));
    // The controller's memory states are the regions; it has states for both turns.
    let controller = fixpoint.controller(&game, None).expect("a controller");
    assert!(!controller.states.is_empty());
}

#[test]
fn a_hidden_input_rules_the_engine_out_and_the_message_names_it() {
    let source = COUNTER.replace("observe x always", "observe x when x >= 3");
    let game = game(&source);
    let refused = applies(&game).expect_err("x is not always observed");
    assert_eq!(refused.hidden, vec!["x".to_string()]);
    assert_eq!(
        refused.to_string(),
        "the symbolic engine needs every input observed always, and `x` is not (`observe x always` would make it so)"
    );
}

#[test]
fn an_initial_state_that_is_unsafe_is_lost_at_once() {
    let game = game(&COUNTER.replace("init x == 0", "init x == 6"));
    let (_, results) = rounds(&game);
    assert_eq!(results, vec![RoundResult::Unrealizable]);
}

#[test]
fn the_same_game_gives_the_same_regions() {
    let game = game(COUNTER);
    let (first, _) = rounds(&game);
    let (second, _) = rounds(&game);
    assert_eq!(first.last(), second.last());
}

/// Issue 25, item 8: a projection at its cube limit was reported as "z3 answered
/// unknown" (solver-unknown); it is the limit, named as such, and z3's own reason is
/// kept when it is z3 that answered unknown.
#[test]
fn a_projection_at_its_cube_limit_is_not_reported_as_z3_unknown() {
    use crate::smt::ProjectionFailure;
    let during = "eliminating the environment's move";
    let variables = vec!["n#1".to_string()];
    let limit = projection_failure(
        None,
        ProjectionFailure::ModelValues { limit: 20_000, variables: variables.clone() },
        during,
    );
    assert_eq!(limit, Failure::ProjectionLimit { limit: 20_000, variables, during });
    assert_eq!(
        limit.to_string(),
        "the projection could not eliminate n#1 exactly, and more than 20000 cubes took its values one by one, while eliminating the environment's move"
    );
    assert_eq!(
        projection_failure(None, ProjectionFailure::Unknown("canceled".to_string()), during),
        Failure::SolverUnknown("canceled, while eliminating the environment's move".to_string())
    );
    let past = Some(std::time::Instant::now() - std::time::Duration::from_secs(1));
    assert_eq!(
        projection_failure(past, ProjectionFailure::Unknown("timeout".to_string()), during),
        Failure::TimeLimit(during)
    );
}

/// A counter the system steps in its own move (docs/semantics.md, "System updates")
/// while the environment raises and lowers an alarm `d`; `n == 2` with the alarm is
/// unsafe. With `hold` the system stays below 2; with `inc` alone it must climb.
const STEPPED: &str = "game stepped
enum Cmd { inc, hold }
input n: int[0..3]
input d: int[0..1]
output u: Cmd
observe n always
observe d always
init n == 0 && d == 0 && u == hold
system {
  when u == inc: n' == n + 1
}
environment { when true: d' == 0 || d' == 1 }
always not n == 2 && d == 1
";

#[test]
fn a_system_update_is_applied_in_the_pre_image_of_the_system_move() {
    let stepped = game(STEPPED);
    let (fixpoint, results) = rounds(&stepped);
    assert_eq!(results.last(), Some(&RoundResult::Realizable), "{results:?}");
    // From n = 1 the system must not play `inc` (n' = 2 with d free): the system region
    // with u == hold holds there, and the controller's choice there is `hold`.
    let regions = fixpoint.last();
    let at = |n: i64| {
        [Value::Num(crate::ir::Rational::from_i64(n)), Value::Num(crate::ir::Rational::zero()), Value::Enum(1)]
    };
    assert!(eval_formula(&regions.system[1], &Valuation::current(&at(1), Player::System)));
    let controller = fixpoint.controller(&stepped, None).expect("a controller");
    assert!(!controller.states.is_empty());

    let climbing = STEPPED.replace("enum Cmd { inc, hold }", "enum Cmd { inc }").replace("u == hold", "u == inc");
    let climbing = game(&climbing);
    let (fixpoint, results) = rounds(&climbing);
    assert_eq!(results.last(), Some(&RoundResult::Unrealizable), "{results:?}");
    let tree = fixpoint.losing_tree(&climbing, None).expect("a losing tree");
    // The tree's system moves step the counter: some node has n == 2.
    let two = Value::Num(crate::ir::Rational::from_i64(2));
    assert!(tree.nodes.iter().any(|node| node.values[0] == two), "{tree:?}");
    for path in tree.paths() {
        assert!(tree.nodes[*path.last().expect("a path has nodes")].lost);
    }
}

/// The lamp the system may switch on only while it is off; while it waits the
/// environment sets it to `OFF`.
fn lamp(off: &str, goal: &str) -> String {
    format!(
        "game lamp\nenum Act {{ on, wait }}\ninput p: bool\noutput u: Act\nobserve p always\ninit !p && u == wait\n\
         system {{\n  allow u == on when !p\n}}\nenvironment {{\n  when u == on: p'\n  when u == wait: {off}\n}}\n{goal}\n"
    )
}

/// Rounds until the fixpoint decides, with the nested one's state.
fn run_nested(source: &str) -> (RoundResult, Fixpoint, usize) {
    let game = game(source);
    let mut fixpoint = Fixpoint::new(&game);
    for rounds in 1..=40 {
        match fixpoint.round(&game, None).expect("a round") {
            RoundResult::Continue => {}
            decided => return (decided, fixpoint, rounds),
        }
    }
    panic!("no verdict in 40 rounds:\n{source}");
}

#[test]
fn the_nested_fixpoints_decide_the_lamp_and_keep_their_sets() {
    // Büchi: relit after every time it goes out. The last attractor's layers start in
    // the goal and end in the whole region.
    let (result, fixpoint, _) = run_nested(&lamp("p' || !p'", "always eventually p"));
    assert_eq!(result, RoundResult::Realizable);
    let nested = fixpoint.recurrence.as_ref().expect("the nested fixpoint");
    assert_eq!(nested.kind, recurrence::Kind::Buchi);
    let game = game(&lamp("p' || !p'", "always eventually p"));
    assert!(nested.won(&game).len() >= 2);
    assert!(nested.lost(&game).is_empty());
    // co-Büchi: switched off whenever the system must wait, so it never stays lit; the
    // environment's layers are the complements of the last inner rounds.
    let (result, fixpoint, _) = run_nested(&lamp("p' || !p'", "eventually always p"));
    assert_eq!(result, RoundResult::Unrealizable);
    let nested = fixpoint.recurrence.as_ref().expect("the nested fixpoint");
    assert!(!nested.lost(&game).is_empty() && nested.won(&game).is_empty());
    // Kept lit: the levels are the lit states, the environment's move that lights
    // it, and the system's `on` before it; each outer step's first inner round is in
    // the round that computes its base, so three levels take few rounds.
    let (result, fixpoint, rounds) = run_nested(&lamp("p' == p", "eventually always p"));
    assert_eq!(result, RoundResult::Realizable);
    let nested = fixpoint.recurrence.as_ref().expect("the nested fixpoint");
    assert_eq!(nested.won(&game).len(), 3, "{:?}", nested.won(&game));
    assert!(rounds <= 9, "{rounds} rounds");
    // A decided fixpoint answers the same again.
    let mut again = fixpoint.clone();
    assert_eq!(again.round(&game, None).expect("a round"), RoundResult::Realizable);
}
