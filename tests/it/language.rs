//! The language ergonomics of issue 29: each construct checked against the longer
//! form it abbreviates (the same game), against the reference lowering (z3 proves the
//! two lowerings equivalent), and through `psg fmt` (round-trip stable).

use psg::certify::compare_lowerings;
use psg::check::check_source;
use psg::check::reference::lower_as_written;
use psg::ir::Game;
use psg::syntax::format::format_source;

/// The checker's game of a model that must check, after proving it equal to the
/// reference lowering's and checking that `psg fmt` is stable on it.
fn game(source: &str) -> Game {
    let (parsed, checked) = check_source(source);
    let errors: Vec<String> = checked.diagnostics.iter().map(|d| format!("{}: {}", d.code, d.message)).collect();
    let game = checked.game.unwrap_or_else(|| panic!("the model does not check: {errors:?}\n{source}"));
    let reference = lower_as_written(&parsed.model).unwrap_or_else(|error| panic!("the reference lowering: {error}"));
    if let Err(rejection) = compare_lowerings(&game, &reference, None) {
        panic!("the lowerings differ: {rejection}\n{source}");
    }
    let formatted = format_source(source).unwrap_or_else(|errors| panic!("psg fmt: {errors:?}"));
    assert_eq!(format_source(&formatted).ok().as_deref(), Some(formatted.as_str()), "fmt is not stable");
    let reformatted = check_source(&formatted).1.game.unwrap_or_else(|| panic!("the formatted model: {formatted}"));
    assert_eq!(reformatted, game, "psg fmt changed the game:\n{formatted}");
    game
}

/// The diagnostic codes of a model.
fn codes(source: &str) -> Vec<&'static str> {
    check_source(source).1.diagnostics.iter().map(|d| d.code).collect()
}

const BASE: &str = "\
game g
enum Move { stay, go }
input a: int[0..5]
input b: int[0..5]
input c: real
output u: Move
SENSORS
init a == 0 && b == 0 && c == 0
environment {
  when u == go: a' == a + 1
  when u == stay: a' == a
}
always not SPEC
";

fn model(sensors: &str, spec: &str) -> String {
    BASE.replace("SENSORS", sensors).replace("SPEC", spec)
}

#[test]
fn an_observe_line_may_list_several_inputs() {
    let listed = game(&model("observe a, b always\nobserve c when a >= 2", "a >= 5"));
    let separate = game(&model("observe a always\nobserve b always\nobserve c when a >= 2", "a >= 5"));
    assert_eq!(listed, separate);
    let when = game(&model("observe a, c when b >= 1\nobserve b never", "a >= 5"));
    let separate = game(&model("observe a when b >= 1\nobserve c when b >= 1\nobserve b never", "a >= 5"));
    assert_eq!(when, separate);
    // `always` after the list is part of the line, and the next `always not` starts
    // a declaration.
    let source = model("observe a, b, c always", "a >= 5");
    assert!(check_source(&source).1.diagnostics.is_empty(), "{:?}", codes(&source));
}

#[test]
fn an_input_listed_twice_or_in_two_lines_is_an_error() {
    assert_eq!(codes(&model("observe a, b, a always\nobserve c never", "a >= 5")), ["E0114"]);
    assert_eq!(codes(&model("observe a, b always\nobserve b, c never", "a >= 5")), ["E0114"]);
    assert_eq!(codes(&model("observe a, u always\nobserve b, c never", "a >= 5")), ["E0115"]);
}

#[test]
fn a_chained_comparison_is_the_conjunction_of_its_neighbours() {
    let chained = game(&model("observe a, b, c always", "0 < a <= b < 5 || c == a == b"));
    let spelled = game(&model("observe a, b, c always", "(0 < a && a <= b && b < 5) || (c == a && a == b)"));
    assert_eq!(chained, spelled);
    // Parenthesised, the left comparison is a formula compared with a formula.
    let compared = game(&model("observe a, b, c always", "(a < b) == (b < c)"));
    let iff = game(&model("observe a, b, c always", "(a < b) <=> (b < c)"));
    assert_eq!(compared, iff);
    // A chain over a formula is a type error, as the conjunction would be.
    let source =
        BASE.replace("input c: real", "input c: real\ninput p: bool").replace("SENSORS", "observe a, b, c, p always");
    assert_eq!(codes(&source.replace("SPEC", "0 <= p <= 1")), ["E0103"], "reported once");
    assert_eq!(codes(&source.replace("SPEC", "(0 <= a) <= 1")), ["E0103"]);
}

#[test]
fn abs_min_and_max_are_if_then_else_terms() {
    let sensors = "observe a, b, c always";
    let abs = game(&model(sensors, "abs(a - b) < 1"));
    let spelled = game(&model(sensors, "(if a - b >= 0 then a - b else -(a - b)) < 1"));
    assert_eq!(abs, spelled);
    let min = game(&model(sensors, "min(a, c) >= 3"));
    let spelled = game(&model(sensors, "(if a <= c then a else c) >= 3"));
    assert_eq!(min, spelled);
    let max = game(&model(sensors, "max(a, b, c) <= 2 * c"));
    let spelled = game(&model(sensors, "(if a >= b && a >= c then a else (if b >= c then b else c)) <= 2 * c"));
    assert_eq!(max, spelled);
    // Constant arguments fold, so the functions may stand in constants and ranges.
    let folded = game(&model(sensors, "a >= K").replace("game g", "game g\nconst K = max(1, abs(-4), min(3, 2))"));
    let plain = game(&model(sensors, "a >= 4").replace("game g", "game g\nconst K = 4"));
    assert_eq!(folded.specs, plain.specs);
}

#[test]
fn a_function_that_does_not_exist_or_takes_other_arguments_is_an_error() {
    let sensors = "observe a, b, c always";
    assert_eq!(codes(&model(sensors, "mni(a, b) < 1")), ["E0141"]);
    assert_eq!(codes(&model(sensors, "a(b) < 1")), ["E0141"]);
    assert_eq!(codes(&model(sensors, "abs(a, b) < 1")), ["E0142"]);
    assert_eq!(codes(&model(sensors, "max(a) < 1")), ["E0142"]);
    assert_eq!(codes(&model(sensors, "min() < 1")), ["E0142"]);
    assert_eq!(codes(&model(sensors, "abs(u) < 1")), ["E0103"]);
    assert_eq!(codes(&model(sensors, "max(a, b >= 1) < 1")), ["E0103"]);
}

/// Two robots on a rail, both seen: the system moves them apart or together by 1 each
/// (the distance changes by 2), and they must keep a distance above 1 and at most 8.
/// From 4 the system alternates, so it is realizable. The symbolic engine runs (every
/// input is observed), and its regions come back from z3 with the `if` of `abs` inside
/// the arithmetic, which psg now reads back.
const DISTANCE: &str = "\
game distance
enum Move { apart, together }
input x1: real
input x2: real
output u: Move
observe x1, x2 always
init x1 == 0 && x2 == 4 && u == apart
environment {
  when u == apart:    x1' == x1 - 1 && x2' == x2 + 1
  when u == together: x1' == x1 + 1 && x2' == x2 - 1
}
always not abs(x1 - x2) < 1 || abs(x1 - x2) > 8
";

#[test]
fn a_model_with_abs_is_solved_by_the_symbolic_engine() {
    let path = super::write_temp_model("language", "distance.psg", DISTANCE);
    let path = path.to_string_lossy().to_string();
    let output = super::psg(&["solve", &path]);
    let stdout = super::text(&output.stdout);
    assert!(
        stdout.contains("realizable (controller checked independently)"),
        "{stdout}{}",
        super::text(&output.stderr)
    );
    assert!(stdout.contains("symbolic engine"), "{stdout}");
}

#[test]
fn a_bounded_real_has_its_range_as_an_invariant() {
    use psg::ir::{Rational, Time};
    let source = model("observe a, b, c always", "c >= 9").replace("input c: real", "input c: real[-1/2..10]");
    let bounded = game(&source);
    let c = bounded.variables.iter().find(|var| var.name == "c").unwrap_or_else(|| panic!("no c"));
    assert_eq!(c.sort, psg::ir::Sort::Real);
    let half: Rational = "0.5".parse().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(c.range, Some((half.neg(), Rational::from_integer(10.into()))));
    let invariant = bounded.show(&bounded.invariant(Time::Next)).to_string();
    assert!(invariant.contains("c' >= -0.5") && invariant.contains("c' <= 10"), "{invariant}");
    let printed = psg::ir::print_game(&bounded);
    assert!(printed.contains("real[-0.5..10]"), "{printed}");
    // An empty range is refused, as for ints.
    assert_eq!(codes(&source.replace("real[-1/2..10]", "real[3..2.5]")), ["E0116"]);
    assert_eq!(codes(&source.replace("real[-1/2..10]", "real[0..a]")), ["E0126"]);
}

/// A hidden temperature that drifts by at most 1 a step; only its declared range keeps
/// it below 10.5, so the model is realizable with `real[0..10]` (the range is an
/// invariant of every state, the environment's moves included) and unrealizable with
/// `real`, where the drift reaches 10.5 after six steps.
const DRIFT: &str = "\
game drift
enum Heat { off }
input t: TYPE
output h: Heat
observe t never
init t == 5
environment { when true: t' >= t - 1 && t' <= t + 1 }
always not t >= 10.5
";

#[test]
fn the_range_of_a_bounded_real_decides_the_verdict() {
    for (ty, verdict) in [("real[0..10]", "realizable"), ("real", "unrealizable")] {
        let path = super::write_temp_model("language", "drift.psg", &DRIFT.replace("TYPE", ty));
        let output = super::psg(&["solve", &path.to_string_lossy()]);
        let stdout = super::text(&output.stdout);
        assert!(stdout.contains(&format!(": {verdict} ")), "{ty}: {stdout}{}", super::text(&output.stderr));
    }
}

#[test]
fn free_leaves_an_input_out_of_the_frame_rule_in_one_branch() {
    let source = model("observe a, b, c always", "a >= 5")
        .replace("when u == go: a' == a + 1", "when u == go: (a' == a + 1 && free b) && free c");
    let free = game(&source);
    let go = free.show(&free.environment[0].update).to_string();
    let stay = free.show(&free.environment[1].update).to_string();
    assert!(!go.contains("b'") && !go.contains("c'"), "b and c are free when going: {go}");
    assert!(stay.contains("b' == b") && stay.contains("c' == c"), "kept when staying: {stay}");
}

#[test]
fn free_of_an_output_or_outside_a_branch_conjunct_is_an_error() {
    let with = |update: &str| model("observe a, b, c always", "a >= 5").replace("a' == a + 1", update);
    assert_eq!(codes(&with("a' == a + 1 && free u")), ["E0106"]);
    assert_eq!(codes(&with("a' == a + 1 || free b")), ["E0143"]);
    assert_eq!(codes(&with("a' == a + 1 && !free b")), ["E0143"]);
    assert_eq!(codes(&with("a' == a + 1 && free K").replace("game g", "game g\nconst K = 1")), ["E0143"]);
    assert_eq!(codes(&with("a' == a + 1 && free zz")), ["E0102"]);
    assert_eq!(codes(&model("observe a, b, c always", "free a")), ["E0143"]);
    let plain = model("observe a, b, c always", "a >= 5").replace(
        "environment {\n  when u == go: a' == a + 1\n  when u == stay: a' == a\n}",
        "environment a' == a && free b",
    );
    assert_eq!(codes(&plain), ["E0143"]);
    let defined = with("a' == a + 1 && d").replace("game g", "game g\ndefine d = free b");
    assert_eq!(codes(&defined), ["E0143"]);
}

#[test]
fn remainder_by_a_constant_is_exact_on_the_whole_range() {
    use psg::ir::eval::{eval_formula, Valuation, Value};
    use psg::ir::{Player, Rational};
    for (lo, hi, divisor) in [(0i64, 5i64, 2i64), (-7, 8, 3), (-4, -1, 5)] {
        let source = model("observe a, b, c always", &format!("a % {divisor} == 1 && (b + 2 * a) % 4 == 3"))
            .replace("input a: int[0..5]", &format!("input a: int[{lo}..{hi}]"));
        game(&source);
        // `a % k == r` read by the checker against the model, evaluated exactly.
        let scope = psg::check::ModelScope::new(&source).unwrap_or_else(|| panic!("a scope"));
        for value in lo..=hi {
            let state = vec![
                Value::Num(Rational::from_integer(value.into())),
                Value::Num(Rational::zero()),
                Value::Num(Rational::zero()),
                Value::Enum(0),
            ];
            for remainder in 0..divisor {
                let formula =
                    scope.formula(&format!("a % {divisor} == {remainder}")).unwrap_or_else(|e| panic!("{e:?}"));
                let holds = eval_formula(&formula, &Valuation::current(&state, Player::System));
                assert_eq!(holds, value.rem_euclid(divisor) == remainder, "{value} % {divisor} == {remainder}");
            }
        }
    }
}

#[test]
fn remainder_of_a_real_an_unbounded_int_or_by_a_variable_is_an_error() {
    let sensors = "observe a, b, c always";
    assert_eq!(codes(&model(sensors, "a % b == 0")), ["E0144"]);
    assert_eq!(codes(&model(sensors, "a % 0 == 0")), ["E0144"]);
    assert_eq!(codes(&model(sensors, "a % 1.5 == 0")), ["E0144"]);
    assert_eq!(codes(&model(sensors, "a % -2 == 0")), ["E0144"]);
    assert_eq!(codes(&model(sensors, "c % 2 == 0")), ["E0145"]);
    assert_eq!(codes(&model(sensors, "a / 2 % 2 == 0")), ["E0145"]);
    assert_eq!(codes(&model(sensors, "a % 2 == 0").replace("input a: int[0..5]", "input a: int")), ["E0145"]);
    let wide = model(sensors, "a % 2 == 0").replace("input a: int[0..5]", "input a: int[0..100000]");
    assert_eq!(codes(&wide), ["E0145"]);
}

/// A counter that wraps at 8 and a lamp that must be on exactly at the multiples of
/// 3: the counter runs the same way whatever the system does, so even blind the
/// system wins by playing the sequence on, off, off, on, ... (realizable either way).
const BEAT: &str = "\
game beat
enum Lamp { on, off }
input n: int[0..8]
output lamp: Lamp
observe n SENSOR
init n == 0 && lamp == on
environment {
  when n < 8:  n' == n + 1
  when n == 8: n' == 0
}
always not turn == system && (n % 3 == 0) != (lamp == on)
";

#[test]
fn a_model_with_a_remainder_is_solved_by_both_engines() {
    for (sensor, engine) in [("always", "symbolic engine"), ("never", "iteration")] {
        let path = super::write_temp_model("language", "beat.psg", &BEAT.replace("SENSOR", sensor));
        let output = super::psg(&["solve", &path.to_string_lossy()]);
        let stdout = super::text(&output.stdout);
        assert!(stdout.contains(": realizable (controller checked independently)"), "{sensor}: {stdout}");
        assert!(stdout.contains(engine), "{sensor}: {stdout}");
    }
}

#[test]
fn functions_and_remainders_that_would_write_out_too_large_a_term_are_refused() {
    let sensors = "observe a, b, c always";
    // Each `abs` copies its argument three times: 3^20 nodes if built.
    let nested = (0..20).fold("a".to_string(), |inner, _| format!("abs({inner} - 1)"));
    assert_eq!(codes(&model(sensors, &format!("{nested} > 1"))), ["E0146"]);
    // `min` of n arguments compares each with the others.
    let many = (0..2000).map(|k| format!("a + {k}")).collect::<Vec<_>>().join(", ");
    assert_eq!(codes(&model(sensors, &format!("min({many}) > 1"))), ["E0146"]);
    // A short nesting is fine.
    let short = (0..3).fold("a".to_string(), |inner, _| format!("abs({inner} - 1)"));
    game(&model(sensors, &format!("{short} > 1")));
}

/// A robot choosing an integer speed: fast speeds are allowed only below 10, and the
/// speed is a number in the environment's move and in a specification.
const SPEED: &str = "\
game robot
input x: int[0..20]
output speed: int[LO..HI]
observe x always
init x == 0
system { allow speed >= 2 when x <= 9 }
environment x' == min(max(x + speed, 0), 20) || x' == max(x - 1, 0)
always not x > 15
always not speed > 2 && x > 5
";

fn speed(range: &str) -> String {
    let (lo, hi) = range.split_once("..").unwrap_or_else(|| panic!("{range}"));
    SPEED.replace("LO", lo).replace("HI", hi)
}

#[test]
fn an_integer_output_has_its_integers_as_letters_and_is_a_number_in_formulas() {
    // `game` proves the checker's lowering equal to the reference lowering's.
    let speeds = game(&speed("0..3"));
    let letters: Vec<String> = speeds.alphabet.iter().map(|letter| speeds.letter_name(letter)).collect();
    assert_eq!(letters, ["0", "1", "2", "3"]);
    let printed = psg::ir::print_game(&speeds);
    assert!(printed.contains("output speed: int[0..3]"), "{printed}");
    // `speed >= 2` holds for the letters 2 and 3 only: they alone are guarded.
    let guards: Vec<String> = speeds.system_guards.iter().map(|guard| speeds.show(guard).to_string()).collect();
    assert_eq!(guards[0], "true", "{guards:?}");
    assert_eq!(guards[1], "true", "{guards:?}");
    assert!(guards[2].contains("x <= 9") && guards[3].contains("x <= 9"), "{guards:?}");
    // A range below zero: the letters are its integers, in order.
    let negative = game(&speed("-2..1"));
    let letters: Vec<String> = negative.alphabet.iter().map(|letter| negative.letter_name(letter)).collect();
    assert_eq!(letters, ["-2", "-1", "0", "1"]);
}

#[test]
fn an_integer_output_decides_the_verdict_as_a_number() {
    use psg::engine::{Engine, Limits, Verdict};
    let verdict = |source: &str| {
        let game = game(source);
        let mut engine = Engine::new(game, Limits::default());
        engine.run()
    };
    // Speed 0 or 1 near the wall keeps x <= 15 (the environment may also push back).
    assert!(matches!(verdict(&speed("0..3")), Verdict::Realizable), "0..3");
    // With at least speed 1 every round and the environment free to add nothing
    // back, x passes 15: `speed` is a number in `x + speed`.
    let always_moving = speed("1..3").replace("|| x' == max(x - 1, 0)", "");
    assert!(matches!(verdict(&always_moving), Verdict::Unrealizable(..)), "1..3");
}

#[test]
fn an_integer_output_round_trips_through_certificates_and_simulation() {
    let path = super::write_temp_model("language", "speed.psg", &speed("0..3"));
    let path = path.to_string_lossy().to_string();
    let certificate = format!("{path}.certificate.json");
    let output = super::psg(&["solve", &path, "--certificate", &certificate]);
    let stdout = super::text(&output.stdout);
    assert!(stdout.contains("realizable (controller checked independently)"), "{stdout}");
    let written = std::fs::read_to_string(&certificate).unwrap_or_else(|error| panic!("{certificate}: {error}"));
    assert!(written.contains("\"letter\": \"0\"") || written.contains("\"letter\": \"1\""), "{written}");
    let output = super::psg(&["certify", &path, &certificate]);
    assert!(super::text(&output.stdout).contains("certificate accepted"), "{}", super::text(&output.stderr));
    let output = super::psg(&["simulate", &path, "--steps", "4"]);
    let stdout = super::text(&output.stdout);
    assert!(stdout.contains("step 0 (system): x=0 speed="), "{stdout}");
    assert!(stdout.contains("every state safe"), "{stdout}");
}

/// Two integer outputs share value names (`0`, `1`): their values print as numbers,
/// never qualified by a type (`int[0..1].1` is no psg syntax), so certificates read back.
#[test]
fn integer_outputs_that_share_values_print_as_numbers() {
    let source = "\
game lane
input x: int[-5..5]
output dx: int[-1..1]
output boost: int[0..1]
observe x always
init x == 0
environment x' == max(min(x + dx + boost + 1, 5), -5) || x' == max(min(x + dx - 1, 5), -5)
always not x >= 4 || x <= -4
always not boost == 1 && x > 0
";
    let lane = game(source);
    let printed = psg::ir::print_game(&lane);
    assert!(!printed.contains("]."), "{printed}");
    assert!(printed.contains("alphabet (6 letters): (-1, 0), (-1, 1), (0, 0)"), "{printed}");
    let path = super::write_temp_model("language", "lane.psg", source);
    let path = path.to_string_lossy().to_string();
    let certificate = format!("{path}.certificate.json");
    let output = super::psg(&["solve", &path, "--certificate", &certificate]);
    assert!(super::text(&output.stdout).contains("realizable (controller checked independently)"));
    let output = super::psg(&["certify", &path, &certificate]);
    assert!(super::text(&output.stdout).contains("certificate accepted"), "{}", super::text(&output.stderr));
}
