//! Tests of the explicit solver: hand-analysed toy games (the verdict is derived in a
//! comment above each), the finite examples, and metamorphic properties over the
//! seeded generator.

use super::generate::{random_game, random_game_variant, Features, Variant};
use super::*;
use crate::check::check_source;

fn game(source: &str) -> Game {
    let (_, checked) = check_source(source);
    let errors: Vec<String> = checked.diagnostics.iter().filter(|d| d.is_error()).map(|d| format!("{d:?}")).collect();
    assert!(errors.is_empty(), "model does not check:\n{source}\n{errors:#?}");
    checked.game.expect("a checked game")
}

fn run(source: &str) -> ExplicitResult {
    let g = game(source);
    let result = solve(&g, Limits::default()).expect("finite game");
    if result.verdict == Verdict::Realizable {
        check_strategy(&g, &result).expect("strategy checks");
    }
    result
}

fn verdict(source: &str) -> Verdict {
    run(source).verdict
}

// The system must echo a hidden coin b: unsafe right after its move (turn ==
// environment) when u == a1 differs from b. The coin is free initially and re-tossed
// by every environment move.
// - observe b always: choose a1 iff b: REALIZABLE.
// - observe b never: the initial knowledge set holds b and !b with the same u, and
//   whichever letter the system picks, one of the two successors is unsafe:
//   UNREALIZABLE.
const ECHO: &str = "
game echo
enum Act { a0, a1 }
input b: bool
output u: Act
observe b SENSOR
init u == a0
environment { when true: b' || !b' }
always not (turn == environment && !(u == a1 <=> b))
";

#[test]
fn explicit_hidden_input_breaks_full_observation_win() {
    let full = run(&ECHO.replace("SENSOR", "always"));
    assert_eq!(full.verdict, Verdict::Realizable);
    // Two initial sets (b seen true / false), each a single state.
    assert_eq!(full.initial.len(), 2);
    assert_eq!(full.concrete_states, 2 * 2 * 2);
    assert_eq!(verdict(&ECHO.replace("SENSOR", "never")), Verdict::Unrealizable);
}

// The same echo game on x: int[0..3]: the system must play a1 iff x >= 2, and x is
// never observed. Without a sensor the four values share one knowledge set:
// UNREALIZABLE. The predicate sensor `high: x >= 2` splits it into {0,1} and {2,3},
// and each class has one safe letter: REALIZABLE.
const THRESHOLD: &str = "
game threshold
enum Act { a0, a1 }
input x: int[0..3]
output u: Act
observe x never
SENSOR
init u == a0
environment { when true: x' >= 0 }
always not (turn == environment && !(u == a1 <=> x >= 2))
";

#[test]
fn explicit_predicate_sensor_makes_it_realizable() {
    assert_eq!(verdict(&THRESHOLD.replace("SENSOR", "")), Verdict::Unrealizable);
    let with = run(&THRESHOLD.replace("SENSOR", "sensor high: x >= 2"));
    assert_eq!(with.verdict, Verdict::Realizable);
    // A sensor that works only at x <= 1 reports false there and is silent at
    // x >= 2; the silence itself tells the system x >= 2: still REALIZABLE.
    let when = THRESHOLD.replace("SENSOR", "sensor high: x >= 2 when x <= 1");
    assert_eq!(verdict(&when), Verdict::Realizable);
    // A useless sensor (x >= 1) cannot separate 1 from 2: UNREALIZABLE.
    let useless = THRESHOLD.replace("SENSOR", "sensor low: x >= 1");
    assert_eq!(verdict(&useless), Verdict::Unrealizable);
}

// ECHO with b observed, but a1 may be chosen only when !b. When b holds, a0 is unsafe
// and a1 is not allowed: the guard removes the only safe choice. b is free initially,
// so the initial set with b true is losing: UNREALIZABLE.
#[test]
fn explicit_guard_removes_only_safe_choice() {
    let src =
        ECHO.replace("SENSOR", "always").replace("init u == a0", "init u == a0\nsystem { allow u == a1 when !b }");
    let result = run(&src);
    assert_eq!(result.verdict, Verdict::Unrealizable);
    assert_eq!(result.mixed_guard_sets, 0);
    // Starting from !b only, the environment can still toss b to true: UNREALIZABLE.
    let from_false = src.replace("init u == a0\n", "init u == a0 && !b\n");
    assert_eq!(verdict(&from_false), Verdict::Unrealizable);
}

// From (!b, a0) at the system's turn: a0 leads to the only environment branch, which
// flips b, and b is unsafe at the system's turn. a1 leads to an environment state
// with no branch: a dead end, which the system wins. REALIZABLE only through the dead
// end. Knowledge sets: the initial one, the two environment sets, and the unsafe
// (b, a0) system set: 4.
#[test]
fn explicit_environment_dead_end_is_a_system_win() {
    let src = "
game dead
enum Act { a0, a1 }
input b: bool
output u: Act
observe b always
init !b && u == a0
environment { when u == a0: (b' <=> !b) }
always not (turn == system && b)
";
    let result = run(src);
    assert_eq!(result.verdict, Verdict::Realizable);
    assert_eq!(result.dead_ends, 1);
    assert_eq!(result.knowledge_set_count(), 4);
    let strategy = result.strategy.as_ref().expect("strategy");
    assert_eq!(strategy.get(&result.initial[0]), Some(&1));
}

// The initial state already satisfies the spec's φ: UNREALIZABLE before anyone moves.
#[test]
fn explicit_unsafe_initial_state() {
    let src = "
game bad_start
enum Act { a0, a1 }
input b: bool
output u: Act
observe b always
init b && u == a0
environment { when true: !b' }
always not b
";
    let result = run(src);
    assert_eq!(result.verdict, Verdict::Unrealizable);
    assert_eq!(result.knowledge_set_count(), 1);
    // An empty initial condition: the system wins from every one of zero initial sets.
    let empty = src.replace("init b && u == a0", "init b && !b");
    assert_eq!(verdict(&empty), Verdict::Realizable);
}

// x starts at 3 and the environment may either step x up while setting b, or keep x
// and clear b; b is unsafe. With x: int[0..3] the step to 4 leaves the range, so it is
// not a transition: the only move keeps x = 3 with !b, forever: REALIZABLE (and no
// dead end, since the other disjunct remains). With int[0..4] the environment steps to
// (4, b): UNREALIZABLE.
#[test]
fn explicit_range_invariant_blocks_a_transition() {
    let src = "
game ranged
enum Act { a0, a1 }
input x: int[0..HI]
input b: bool
output u: Act
observe x always
observe b always
init x == 3 && !b && u == a0
environment { when true: (x' == x + 1 && b') || (x' == x && !b') }
always not b
";
    let blocked = run(&src.replace("HI", "3"));
    assert_eq!(blocked.verdict, Verdict::Realizable);
    assert_eq!(blocked.dead_ends, 0);
    assert_eq!(verdict(&src.replace("HI", "4")), Verdict::Unrealizable);
}

// Two outputs: the alphabet is H x V = (e,n), (e,s), (w,n), (w,s), indices 0..3. Right
// after its move the system must have h == e iff b and v == n iff !b, b a fresh coin
// each environment move. Observed: play (e,s) = 1 on b, (w,n) = 2 on !b: REALIZABLE.
// Hidden: no single letter is right for both values of b: UNREALIZABLE.
#[test]
fn explicit_two_outputs_product_alphabet() {
    let src = "
game two
enum H { e, w }
enum V { n, s }
input b: bool
output h: H
output v: V
observe b SENSOR
init h == e && v == n
environment { when true: b' || !b' }
always not (turn == environment && (!(h == e <=> b) || !(v == n <=> !b)))
";
    let full = run(&src.replace("SENSOR", "always"));
    assert_eq!(full.verdict, Verdict::Realizable);
    let strategy = full.strategy.as_ref().expect("strategy");
    for (&id, &letter) in strategy {
        let set = &full.knowledge_sets[id];
        let b = set.states[0][0] == Value::Bool(true);
        assert_eq!(letter, if b { 1 } else { 2 }, "set {set:?}");
    }
    assert_eq!(verdict(&src.replace("SENSOR", "never")), Verdict::Unrealizable);
}

// Memory through knowledge sets: a hidden x in int[0..1] is chosen initially and
// never changes (the frame rule keeps it). A flag b, observed, is set by the first
// environment move together with a sensor that shows x once (observe x when b, b
// true only on the first move, then false forever). From then on the system must
// play a1 iff x == 1. Its knowledge set remembers x after the sensor goes silent,
// so a memoryless strategy on knowledge sets wins: REALIZABLE. Without the glimpse
// (observe x never): UNREALIZABLE. The first move happens before the glimpse, so
// the spec is only checked once c (set with b) holds.
#[test]
fn explicit_knowledge_remembers_a_glimpse() {
    let src = "
game glimpse
enum Act { a0, a1 }
input x: int[0..1]
input b: bool
input c: bool
output u: Act
observe x SENSOR
observe b always
observe c always
init !b && !c && u == a0
environment {
  when !c: b' && c'
  when c: !b'
}
always not (turn == environment && c && !b && !(u == a1 <=> x == 1))
";
    assert_eq!(verdict(&src.replace("SENSOR", "when b")), Verdict::Realizable);
    assert_eq!(verdict(&src.replace("SENSOR", "never")), Verdict::Unrealizable);
}

#[test]
fn explicit_errors_name_the_problem() {
    let real = game(
        "
game r
enum Act { a0, a1 }
input y: real
output u: Act
observe y always
init y == 0 && u == a0
environment { when true: y' == y }
always not y > 1
",
    );
    assert_eq!(
        solve(&real, Limits::default()).err(),
        Some(ExplicitError::NotFinite { variable: "y".into(), sort: "real" })
    );
    let big = game(&THRESHOLD.replace("int[0..3]", "int[0..999999]").replace("SENSOR", ""));
    let limits = Limits { max_states: 1000, ..Limits::default() };
    match solve(&big, limits) {
        Err(ExplicitError::TooManyStates { states, limit }) => {
            assert_eq!(limit, 1000);
            assert!(states > BigInt::from(1000));
        }
        other => panic!("expected TooManyStates, got {other:?}"),
    }
    // 4 values * 2 letters * 2 turns = 16 states: a limit of 15 is exceeded.
    let small = game(&THRESHOLD.replace("SENSOR", ""));
    let tight = Limits { max_states: 15, ..Limits::default() };
    assert_eq!(solve(&small, tight).err(), Some(ExplicitError::TooManyStates { states: BigInt::from(16), limit: 15 }));
}

// The model of issue 12. The environment moves first (x stays 0, u stays a), and the
// first system state has u == a and is unsafe: UNREALIZABLE. With `turn == system`
// the system moves first, picks b, and keeps picking it: REALIZABLE. With `turn ==
// system || x == 1` both players start: the environment's initial state (x == 1) leads
// to the unsafe system state, so UNREALIZABLE, and there are initial sets of both
// players.
const TURN_INIT: &str = "
game turn_init
enum Move { a, b }
input x: int[0..1]
output u: Move
observe x always
init u == a && FIRST
environment { when true: x' == x }
always not (turn == system && u == a)
";

#[test]
fn explicit_initial_turn_comes_from_init() {
    let env_first = run(&TURN_INIT.replace("FIRST", "x == 0 && turn == environment"));
    assert_eq!(env_first.verdict, Verdict::Unrealizable);
    let turns: Vec<Player> = env_first.initial.iter().map(|&id| env_first.knowledge_sets[id].turn).collect();
    assert_eq!(turns, [Player::Environment]);
    // Unsafe at once when the system starts with u == a; the system must not start.
    let system_first = TURN_INIT.replace("FIRST", "x == 0 && turn == system");
    assert_eq!(verdict(&system_first), Verdict::Unrealizable);
    let safe_start =
        TURN_INIT.replace("always not (turn == system && u == a)", "always not (turn == system && u == a && x == 1)");
    assert_eq!(verdict(&safe_start.replace("FIRST", "x == 0 && turn == system")), Verdict::Realizable);
    assert_eq!(verdict(&safe_start.replace("FIRST", "x == 1 && turn == environment")), Verdict::Unrealizable);
    let both = run(&safe_start.replace("FIRST", "(turn == system || x == 1)"));
    assert_eq!(both.verdict, Verdict::Unrealizable);
    let turns: BTreeSet<bool> =
        both.initial.iter().map(|&id| both.knowledge_sets[id].turn == Player::Environment).collect();
    assert_eq!(turns.len(), 2, "initial sets of both players");
    // Without the environment's x == 1 start, both-players-first is REALIZABLE.
    let both_safe = run(&safe_start.replace("FIRST", "x == 0 && (turn == system || turn == environment)"));
    assert_eq!(both_safe.verdict, Verdict::Realizable);
    assert_eq!(both_safe.initial.len(), 2);
}

// The environment moves first and has no move at all in the initial state (its only
// branch needs x == 1): a dead end, which the system wins without moving. REALIZABLE,
// one dead end, and the initial set is the only knowledge set.
#[test]
fn explicit_environment_first_dead_end_is_a_system_win() {
    let src = TURN_INIT
        .replace("FIRST", "x == 0 && turn == environment")
        .replace("when true: x' == x", "when x == 1: x' == x");
    let result = run(&src);
    assert_eq!(result.verdict, Verdict::Realizable);
    assert_eq!(result.dead_ends, 1);
    assert_eq!(result.knowledge_set_count(), 1);
}

// Both letters need !x, the environment may set x at will, and nothing is ever
// unsafe. After the environment sets x, the system has no allowed letter: a loss
// for the system, though no state is unsafe: UNREALIZABLE. With a allowed always:
// REALIZABLE. Several clauses for one letter are conjoined: `allow u == a when !x`
// with `allow u == a when u == b` allows a only where both hold, so from (x, a) no
// letter is allowed again: UNREALIZABLE.
const STUCK: &str = "
game stuck
enum Move { a, b }
input x: bool
output u: Move
observe x always
init !x && u == a
system {
ALLOW
}
environment { when true: x' || !x' }
always not (turn == environment && u == b && x)
";

#[test]
fn explicit_system_state_without_an_allowed_letter_is_a_loss() {
    let both = run(&STUCK.replace("ALLOW", "  allow u == a when !x\n  allow u == b when !x"));
    assert_eq!(both.verdict, Verdict::Unrealizable);
    assert_eq!(both.mixed_guard_sets, 0);
    assert_eq!(verdict(&STUCK.replace("ALLOW", "  allow u == b when !x")), Verdict::Realizable);
    let conjoined =
        STUCK.replace("ALLOW", "  allow u == a when !x\n  allow u == a when u == b\n  allow u == b when !x");
    assert_eq!(verdict(&conjoined), Verdict::Unrealizable);
}

// The system must echo a hidden c after its move (u == a1 iff c). The environment
// flips an observed b. In the block form the frame rule keeps c false: play a0
// forever, REALIZABLE. In the plain form `environment F` there is no frame rule, so
// c is free and hidden: UNREALIZABLE; unless F keeps it (`c' <=> c`): REALIZABLE.
// Priming a definition over c in a block branch primes c, so the frame rule no longer
// keeps it: `(d' || !d')` constrains nothing, yet makes c free: UNREALIZABLE.
const FRAME: &str = "
game frame
enum Act { a0, a1 }
input b: bool
input c: bool
output u: Act
observe b always
observe c never
define d = c && b
init !b && !c && u == a0
ENVIRONMENT
always not (turn == environment && !(u == a1 <=> c))
";

#[test]
fn explicit_plain_environment_has_no_frame_rule() {
    let env = |text: &str| FRAME.replace("ENVIRONMENT", text);
    assert_eq!(verdict(&env("environment { when true: (b' <=> !b) }")), Verdict::Realizable);
    assert_eq!(verdict(&env("environment (b' <=> !b)")), Verdict::Unrealizable);
    assert_eq!(verdict(&env("environment (b' <=> !b) && (c' <=> c)")), Verdict::Realizable);
    assert_eq!(verdict(&env("environment { when true: (b' <=> !b) && (d' || !d') }")), Verdict::Unrealizable);
}

// Enum-to-enum atoms: the environment copies the observed a into the hidden b and
// draws a fresh a. The system must play a1 right after its move iff a == b. It saw
// the a that b now holds, so its knowledge set tells b: REALIZABLE. With a hidden
// too, b is known only at the start: UNREALIZABLE.
#[test]
fn explicit_enum_to_enum_atoms() {
    let src = "
game copy
enum C { r, g }
enum Act { a0, a1 }
input a: C
input b: C
output u: Act
observe a SENSOR
observe b never
init a == r && b == g && u == a0
environment { when true: b' == a && (a' == r || a' == g) }
always not (turn == environment && !(u == a1 <=> a == b))
";
    assert_eq!(verdict(&src.replace("SENSOR", "always")), Verdict::Realizable);
    assert_eq!(verdict(&src.replace("SENSOR", "never")), Verdict::Unrealizable);
}

fn example(name: &str) -> String {
    let path = format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

// grid.psg predicts REALIZABLE, and UNREALIZABLE with `observe t never`. It is the
// only example whose inputs are all finite; the others must be rejected by name.
#[test]
fn explicit_examples_match_their_headers() {
    let grid = example("grid.psg");
    let result = run(&grid);
    assert_eq!(result.verdict, Verdict::Realizable);
    assert_eq!(result.concrete_states, 750);
    assert_eq!(result.dead_ends, 0);
    let blind = grid.replace("observe t when y >= 1", "observe t never");
    assert_ne!(blind, grid);
    assert_eq!(verdict(&blind), Verdict::Unrealizable);
    for name in
        ["guarded.psg", "lights.psg", "multi_output.psg", "proximity.psg", "threshold.psg", "threshold_when.psg"]
    {
        let g = game(&example(name));
        assert!(
            matches!(solve(&g, Limits::default()), Err(ExplicitError::NotFinite { sort: "real", .. })),
            "{name} should be rejected as not finite"
        );
    }
}

fn solve_source(source: &str) -> (Game, ExplicitResult) {
    let g = game(source);
    let result = solve(&g, Limits::default()).expect("generated games are finite and small");
    (g, result)
}

#[test]
fn explicit_generated_games_check() {
    for seed in 0..100 {
        for features in [Features::default(), Features::ALL] {
            for variant in [
                Variant { features, ..Variant::default() },
                Variant { all_observed: true, extra_sensor: true, features },
            ] {
                let _ = game(&random_game_variant(seed, variant));
            }
        }
    }
    assert_eq!(random_game(7), random_game(7));
    assert_ne!(random_game(7), random_game(8));
}

// (a) Observing every input never hurts the system; (c) every strategy checks.
#[test]
fn explicit_metamorphic_full_observation() {
    let mut realizable = 0;
    for seed in 0..200 {
        let (g, base) = solve_source(&random_game(seed));
        let full_src = random_game_variant(seed, Variant { all_observed: true, ..Variant::default() });
        let (full_game, full) = solve_source(&full_src);
        if base.verdict == Verdict::Realizable {
            realizable += 1;
            check_strategy(&g, &base).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            assert_eq!(full.verdict, Verdict::Realizable, "seed {seed}:\n{full_src}");
        }
        if full.verdict == Verdict::Realizable {
            check_strategy(&full_game, &full).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        }
        assert_eq!(base.mixed_guard_sets, 0, "seed {seed}");
    }
    // The generator should produce both verdicts, or the property is vacuous.
    assert!(realizable > 20 && realizable < 180, "{realizable} of 200 realizable");
}

// (b) Adding a predicate sensor never hurts the system; (c) every strategy checks.
#[test]
fn explicit_metamorphic_extra_sensor() {
    for seed in 200..400 {
        let (g, base) = solve_source(&random_game(seed));
        let more_src = random_game_variant(seed, Variant { extra_sensor: true, ..Variant::default() });
        let (more_game, more) = solve_source(&more_src);
        if base.verdict == Verdict::Realizable {
            check_strategy(&g, &base).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            assert_eq!(more.verdict, Verdict::Realizable, "seed {seed}:\n{more_src}");
        }
        if more.verdict == Verdict::Realizable {
            check_strategy(&more_game, &more).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        }
    }
}

// check_strategy must reject a wrong strategy, or (c) proves nothing: in ECHO with b
// observed, swapping every choice makes the system lose at its first move.
#[test]
fn explicit_check_strategy_rejects_a_wrong_strategy() {
    let g = game(&ECHO.replace("SENSOR", "always"));
    let mut result = solve(&g, Limits::default()).expect("finite");
    check_strategy(&g, &result).expect("the solver's strategy is right");
    let strategy = result.strategy.as_mut().expect("strategy");
    for letter in strategy.values_mut() {
        *letter = 1 - *letter;
    }
    assert!(check_strategy(&g, &result).is_err());
    // A strategy with a reached set left out is rejected too.
    let mut partial = solve(&g, Limits::default()).expect("finite");
    let first = partial.initial[0];
    partial.strategy.as_mut().expect("strategy").remove(&first);
    assert!(check_strategy(&g, &partial).is_err());
}

// How often the metamorphic variants change the verdict: if never, the properties
// would hold vacuously. Across 200 seeds, observing everything must turn at least a
// few unrealizable games realizable (5 of 200 when this was written).
#[test]
fn explicit_metamorphic_variants_matter() {
    let mut flips = 0;
    for seed in 400..600 {
        let (_, base) = solve_source(&random_game(seed));
        let full = random_game_variant(seed, Variant { all_observed: true, ..Variant::default() });
        let (_, full) = solve_source(&full);
        flips += usize::from(base.verdict != full.verdict);
    }
    assert!(flips >= 3, "only {flips} verdicts changed");
}

// The metamorphic properties on games with every feature of the generator: observing
// every input or adding a sensor never hurts the system, every strategy checks, no
// guard holds in part of a knowledge set only, and both verdicts occur.
#[test]
fn explicit_metamorphic_with_every_feature() {
    let features = Features::ALL;
    let mut realizable = 0;
    for seed in 0..150 {
        let (g, base) = solve_source(&random_game_variant(seed, Variant { features, ..Variant::default() }));
        assert_eq!(base.mixed_guard_sets, 0, "seed {seed}");
        for changed in [
            Variant { all_observed: true, features, ..Variant::default() },
            Variant { extra_sensor: true, features, ..Variant::default() },
        ] {
            let src = random_game_variant(seed, changed);
            let (changed_game, more) = solve_source(&src);
            if base.verdict == Verdict::Realizable {
                assert_eq!(more.verdict, Verdict::Realizable, "seed {seed}:\n{src}");
            }
            if more.verdict == Verdict::Realizable {
                check_strategy(&changed_game, &more).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            }
        }
        if base.verdict == Verdict::Realizable {
            realizable += 1;
            check_strategy(&g, &base).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        }
    }
    assert!(realizable > 15 && realizable < 135, "{realizable} of 150 realizable");
}

/// The counter of docs/semantics.md, "System updates": `inc` steps it in the system's
/// own move, and the environment's `d` makes `n == 3` unsafe. The system must stop
/// below 3; with `hold` gone it cannot (a step past 3 is not allowed, so at 3 it has
/// only `dec`, which it must reach 3 to need).
const COUNTER: &str = "\
game counter
enum Cmd { inc, dec, hold }
input n: int[0..3]
input d: int[0..1]
output u: Cmd
observe n always
observe d always
init n == 0 && d == 0 && u == hold
system {
  allow u == dec when n >= 1
  when u == inc: n' == n + 1
  when u == dec: n' == n - 1
}
environment { when true: d' == 0 || d' == 1 }
always not n == 2 && d == 1
";

#[test]
fn explicit_system_updates_step_the_counter_in_the_system_move() {
    assert_eq!(verdict(COUNTER), Verdict::Realizable, "hold or dec keep n below 2");
    // Only `inc`: from 0 the counter reaches 2 on the second move, where `d` may be 1.
    let only_inc = COUNTER
        .replace("enum Cmd { inc, dec, hold }", "enum Cmd { inc, dec }")
        .replace("allow u == dec when n >= 1", "allow u == dec when n >= 5");
    let only_inc = only_inc.replace("u == hold", "u == inc");
    assert_eq!(verdict(&only_inc), Verdict::Unrealizable);
    // Without the update the counter never moves: the same model is realizable.
    let no_update = only_inc.replace("  when u == inc: n' == n + 1\n", "");
    assert_eq!(verdict(&no_update), Verdict::Realizable);
}

#[test]
fn explicit_system_update_strategies_pass_the_formula_driven_check() {
    let result = run(COUNTER);
    check_strategy(&game(COUNTER), &result).expect("the strategy is winning by T₁ and T₂ evaluated");
}

#[test]
fn generated_games_with_system_updates_check_and_have_both_verdicts() {
    let variant = Variant { features: Features { system_updates: true, ..Features::default() }, ..Variant::default() };
    let mut realizable = 0;
    for seed in 0..40 {
        let source = random_game_variant(seed, variant);
        assert!(source.contains("c' =="), "seed {seed} has no update:\n{source}");
        let game = game(&source);
        assert!(game.has_system_updates(), "seed {seed}");
        let result = solve(&game, Limits::default()).expect("small");
        realizable += usize::from(result.verdict == Verdict::Realizable);
    }
    assert!(realizable > 0 && realizable < 40, "{realizable} of 40 realizable");
}

// Reach-avoid on a rail x: int[0..8] from x = 2, one step left or right or none per
// round (the environment applies the letter). `always not x == 0`, `eventually x == 6`:
// go right four times: REALIZABLE, and safety alone is realizable by staying put too.
// A wall at x = 4 (`always not x == 0 || x == 4`) cuts the way: UNREALIZABLE, though
// its safety part alone is realizable.
const RAIL: &str = "
game rail
enum Move { left, right, stay }
input x: int[0..8]
output u: Move
observe x always
init x == 2 && u == stay
environment {
  when u == left: x' == x - 1
  when u == right: x' == x + 1
  when u == stay: x' == x
}
always not SPEC
GOAL
";

fn rail(spec: &str, goal: &str) -> String {
    RAIL.replace("SPEC", spec).replace("GOAL", goal)
}

#[test]
fn explicit_reach_avoid_needs_the_goal_and_a_safe_way_there() {
    let reach = run(&rail("x == 0", "eventually x == 6"));
    assert_eq!(reach.verdict, Verdict::Realizable);
    // Four rounds of a system and an environment move from x = 2 to x = 6: layer 8.
    assert_eq!(reach.ranks[reach.initial[0]], Some(8));
    assert_eq!(verdict(&rail("x == 0 || x == 4", "")), Verdict::Realizable);
    assert_eq!(verdict(&rail("x == 0 || x == 4", "eventually x == 6")), Verdict::Unrealizable);
    // Left of the wall the goal is reachable again.
    assert_eq!(verdict(&rail("x == 0 || x == 4", "eventually x == 3")), Verdict::Realizable);
    // An initial state in the goal has reached it.
    let at_start = run(&rail("x == 0", "eventually x == 2"));
    assert_eq!(at_start.ranks[at_start.initial[0]], Some(0));
}

// Safety holds after the goal too: x only grows by one per environment move whatever
// the system does, the goal x == 3 is reached, and x == 5 is then unsafe:
// UNREALIZABLE (a reach-then-stop reading would call it realizable). With the unsafe
// state out of reach of the range (x: int[0..4] has no successor at x = 4, a dead end
// lost by the environment) it is REALIZABLE.
#[test]
fn explicit_reach_avoid_keeps_the_safety_part_after_the_goal() {
    let drift = "
game drift
enum Move { m }
input x: int[0..6]
output u: Move
observe x always
init x == 0
environment { when true: x' == x + 1 }
always not x == 5
eventually x == 3
";
    assert_eq!(verdict(drift), Verdict::Unrealizable);
    assert_eq!(verdict(&drift.replace("always not x == 5\n", "")), Verdict::Realizable);
    let dead_end = drift.replace("int[0..6]", "int[0..4]");
    let result = run(&dead_end);
    assert_eq!(result.verdict, Verdict::Realizable);
    assert_eq!(result.dead_ends, 1);
}

// A reach goal that needs knowledge: after the system's move, u == a1 exactly when a
// coin b, fixed at the start, is up. Seeing b: REALIZABLE in one move (layer 1). Blind,
// the initial set holds both coins, and a1 then a0 reaches the goal on each play at one
// of the two moves: REALIZABLE in layer 3, because the knowledge set tracks which of
// its plays have reached the goal (a set whose states merely each satisfied it once
// would not tell). With the coin re-tossed by every environment move, blind play can
// miss forever: UNREALIZABLE.
#[test]
fn explicit_reach_goal_is_tracked_per_play_in_a_knowledge_set() {
    let coin = "
game coin
enum Act { a0, a1 }
input b: bool
output u: Act
observe b SENSOR
init u == a0
environment { when true: b' == b }
eventually turn == environment && (u == a1 <=> b)
";
    let seen = run(&coin.replace("SENSOR", "always"));
    assert_eq!(seen.verdict, Verdict::Realizable);
    assert!(seen.initial.iter().all(|&id| seen.ranks[id] == Some(1)), "{:?}", seen.ranks);
    let blind = run(&coin.replace("SENSOR", "never"));
    assert_eq!(blind.verdict, Verdict::Realizable);
    assert_eq!(blind.initial.len(), 1);
    assert_eq!(blind.ranks[blind.initial[0]], Some(3));
    let tossed = coin.replace("b' == b", "b' || !b'");
    assert_eq!(verdict(&tossed.replace("SENSOR", "never")), Verdict::Unrealizable);
    assert_eq!(verdict(&tossed.replace("SENSOR", "always")), Verdict::Realizable);
}

// check_strategy must reject a strategy that stays safe but never reaches the goal:
// on the rail, `stay` everywhere is safe and loops at x = 2.
#[test]
fn explicit_check_strategy_rejects_a_safe_strategy_that_never_reaches() {
    let g = game(&rail("x == 0", "eventually x == 6"));
    let mut result = solve(&g, Limits::default()).expect("finite");
    check_strategy(&g, &result).expect("the solver's strategy is right");
    let stay = g.alphabet.iter().position(|letter| g.letter_name(letter).contains("stay")).expect("stay");
    for letter in result.strategy.as_mut().expect("strategy").values_mut() {
        *letter = stay;
    }
    let error = check_strategy(&g, &result).expect_err("stay never docks");
    assert!(error.contains("without reaching the goal"), "{error}");
    // The same strategy is fine for the safety game.
    let safety = game(&rail("x == 0", ""));
    let mut safe = solve(&safety, Limits::default()).expect("finite");
    for letter in safe.strategy.as_mut().expect("strategy").values_mut() {
        *letter = stay;
    }
    check_strategy(&safety, &safe).expect("staying put is safe");
}

// The generator's reach games: every strategy checks, observing every input never
// hurts, a goal never helps the system (reach-avoid wins imply safety wins), and both
// verdicts occur.
#[test]
fn explicit_metamorphic_reach_games() {
    let mut realizable = 0;
    let mut flips = 0;
    for seed in 0..150 {
        for features in [Features { reach: true, ..Features::default() }, Features { reach: true, ..Features::ALL }] {
            let source = random_game_variant(seed, Variant { features, ..Variant::default() });
            assert!(source.contains("\neventually "), "{source}");
            let (g, base) = solve_source(&source);
            let full_src = random_game_variant(seed, Variant { all_observed: true, features, ..Variant::default() });
            let (full_game, full) = solve_source(&full_src);
            let safety_src: String = source
                .lines()
                .filter(|line| !line.starts_with("eventually "))
                .map(|line| format!("{line}\n"))
                .collect();
            let (_, safety) = solve_source(&safety_src);
            if base.verdict == Verdict::Realizable {
                realizable += 1;
                check_strategy(&g, &base).unwrap_or_else(|e| panic!("seed {seed}: {e}\n{source}"));
                assert_eq!(full.verdict, Verdict::Realizable, "seed {seed}:\n{full_src}");
                assert_eq!(safety.verdict, Verdict::Realizable, "seed {seed}:\n{source}");
            }
            if full.verdict == Verdict::Realizable {
                check_strategy(&full_game, &full).unwrap_or_else(|e| panic!("seed {seed}: {e}\n{full_src}"));
            }
            flips += usize::from(base.verdict != safety.verdict);
        }
    }
    assert!(realizable > 20 && realizable < 280, "{realizable} of 300 realizable");
    assert!(flips >= 10, "the goal changed only {flips} verdicts");
}

// Büchi against co-Büchi: a lamp p that the system may switch on (`on`) only while it
// is off; while the system waits the environment may switch it off or leave it. The
// lamp is lit infinitely often (switched on again after every time it goes out):
// `always eventually p` is REALIZABLE. The environment switches it off every time the
// system must wait, so it is never lit for good: `eventually always p` is
// UNREALIZABLE, and with the environment unable to switch it off (p' == p while the
// system waits) REALIZABLE, from a dark start in level 3 (the lit states are level 1,
// the environment's move that lights it level 2, the system's `on` before it level 3).
const LAMP: &str = "
game lamp
enum Act { on, wait }
input p: bool
output u: Act
observe p always
init !p && u == wait
system {
  allow u == on when !p
}
environment {
  when u == on: p'
  when u == wait: OFF
}
GOAL
";

fn lamp(off: &str, goal: &str) -> String {
    LAMP.replace("OFF", off).replace("GOAL", goal)
}

#[test]
fn explicit_buchi_revisits_what_co_buchi_cannot_keep() {
    let buchi = run(&lamp("p' || !p'", "always eventually p"));
    assert_eq!(buchi.verdict, Verdict::Realizable);
    check_strategy(&game(&lamp("p' || !p'", "always eventually p")), &buchi).expect("the strategy visits p");
    assert_eq!(verdict(&lamp("p' || !p'", "eventually always p")), Verdict::Unrealizable);
    let kept = run(&lamp("p' == p", "eventually always p"));
    assert_eq!(kept.verdict, Verdict::Realizable);
    check_strategy(&game(&lamp("p' == p", "eventually always p")), &kept).expect("the strategy settles");
    assert!(kept.initial.iter().all(|&id| kept.ranks[id] == Some(3)), "{:?}", kept.ranks);
    // A lamp the system can never switch on: neither goal.
    let never = lamp("p' || !p'", "always eventually p").replace("allow u == on when !p", "allow u == on when false");
    assert_eq!(verdict(&never), Verdict::Unrealizable);
    assert_eq!(verdict(&never.replace("always eventually", "eventually always")), Verdict::Unrealizable);
}

// A goal visited once is not visited infinitely often: x grows by one per environment
// move around a ring of 7 cells whatever the system does, so x == 3 recurs: Büchi
// REALIZABLE, co-Büchi UNREALIZABLE; with `always not x == 5` the ring is unsafe and
// both are UNREALIZABLE (the safety part holds throughout). With no way round (x stops
// at 6, a dead end lost by the environment) the finite play is won whatever the goal.
#[test]
fn explicit_recurrence_needs_a_return_and_keeps_the_safety_part() {
    let ring = "
game ring
enum Move { m }
input x: int[0..6]
output u: Move
observe x always
init x == 0
environment { when true: x' == (if x == 6 then 0 else x + 1) }
GOAL
";
    assert_eq!(verdict(&ring.replace("GOAL", "always eventually x == 3")), Verdict::Realizable);
    assert_eq!(verdict(&ring.replace("GOAL", "eventually always x == 3")), Verdict::Unrealizable);
    assert_eq!(verdict(&ring.replace("GOAL", "eventually always x <= 6")), Verdict::Realizable);
    let unsafe_ring = ring.replace("GOAL", "always not x == 5\nalways eventually x == 3");
    assert_eq!(verdict(&unsafe_ring), Verdict::Unrealizable);
    let line = ring.replace("(if x == 6 then 0 else x + 1)", "x + 1");
    assert_eq!(verdict(&line.replace("GOAL", "always eventually x == 3")), Verdict::Realizable);
    assert_eq!(verdict(&line.replace("GOAL", "eventually always x == 3")), Verdict::Realizable);
}

// check_strategy rejects a Büchi strategy that loops outside the goal and a co-Büchi
// strategy whose loop leaves it: on the rail, `stay` everywhere is safe, loops at
// x = 2 and never visits x == 6.
#[test]
fn explicit_check_strategy_rejects_loops_outside_the_goal() {
    for (goal, expected) in
        [("always eventually x == 6", "without visiting the goal"), ("eventually always x >= 5", "leave the goal")]
    {
        let g = game(&rail("x == 0", goal));
        let mut result = solve(&g, Limits::default()).expect("finite");
        assert_eq!(result.verdict, Verdict::Realizable, "{goal}");
        check_strategy(&g, &result).expect("the solver's strategy is right");
        let stay = g.alphabet.iter().position(|letter| g.letter_name(letter).contains("stay")).expect("stay");
        for letter in result.strategy.as_mut().expect("strategy").values_mut() {
            *letter = stay;
        }
        let error = check_strategy(&g, &result).expect_err("stay never gets there");
        assert!(error.contains(expected), "{goal}: {error}");
    }
}

// The oracle refuses Büchi and co-Büchi games with partial information (see the module
// comment) instead of answering over knowledge sets.
#[test]
fn explicit_buchi_needs_every_input_observed() {
    let blind = game(&rail("x == 0", "always eventually x == 6").replace("observe x always", "observe x never"));
    assert!(matches!(solve(&blind, Limits::default()), Err(ExplicitError::PartialInformation { .. })));
}

// The generator's games with every input observed, under the four objectives over one
// goal: every strategy checks, and each objective implies the next weaker one
// (eventually always φ ⇒ always eventually φ ⇒ eventually φ ⇒ safety alone), so a win
// of the stronger is a win of the weaker; both verdicts occur for the new two, and
// the objectives tell some games apart.
#[test]
fn explicit_metamorphic_recurrence_and_persistence_games() {
    let mut wins = [0usize; 2];
    let mut apart = 0;
    for seed in 0..120 {
        for base in [Features::default(), Features::ALL] {
            let source = |features: Features| {
                random_game_variant(seed, Variant { all_observed: true, features, ..Variant::default() })
            };
            let co_buchi = source(Features { persistence: true, ..base });
            let buchi = source(Features { recurrence: true, ..base });
            let reach = source(Features { reach: true, ..base });
            assert!(co_buchi.contains("\neventually always ") && buchi.contains("\nalways eventually "), "{buchi}");
            // The goal is drawn last, so the game without it is the safety part (a
            // variant without the feature would draw other numbers).
            let safety: String =
                reach.lines().filter(|line| !line.starts_with("eventually ")).map(|line| format!("{line}\n")).collect();
            let verdicts: Vec<Verdict> = [&co_buchi, &buchi, &reach, &safety]
                .into_iter()
                .map(|source| {
                    let (g, result) = solve_source(source);
                    if result.verdict == Verdict::Realizable {
                        check_strategy(&g, &result).unwrap_or_else(|e| panic!("seed {seed}: {e}\n{source}"));
                    }
                    result.verdict
                })
                .collect();
            for pair in verdicts.windows(2) {
                if pair[0] == Verdict::Realizable {
                    assert_eq!(pair[1], Verdict::Realizable, "seed {seed}: {verdicts:?}\n{co_buchi}");
                }
            }
            wins[0] += usize::from(verdicts[0] == Verdict::Realizable);
            wins[1] += usize::from(verdicts[1] == Verdict::Realizable);
            apart += usize::from(verdicts[0] != verdicts[1] || verdicts[1] != verdicts[2]);
        }
    }
    assert!(wins.iter().all(|&w| w > 10 && w < 230), "{wins:?} of 240 realizable");
    assert!(apart >= 5, "the objectives told only {apart} games apart");
}
