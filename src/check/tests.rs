//! tests

use super::check_source;
use crate::ir::eval::{after_system_move, eval_formula, Valuation, Value};
use crate::ir::{Game, Player, Rational};

/// A counter the system steps in its own move: `inc` adds one, `dec` is allowed from 1
/// on, every other letter resets it (the second clause, which `inc` and `dec` never
/// reach because the first clause that holds decides), and `d` is the environment's.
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
  when true: n' == 0
}
environment d' == 0 || d' == 1
always not n == 3 && d == 1
";

fn int(value: i64) -> Rational {
    Rational::from_i64(value)
}

fn game(source: &str) -> Game {
    let (_, checked) = check_source(source);
    checked.game.unwrap_or_else(|| panic!("the model checks: {:?}", checked.diagnostics))
}

fn letter(game: &Game, name: &str) -> usize {
    (0..game.alphabet.len()).find(|&index| game.letter_name(&game.alphabet[index]) == name).expect("a letter")
}

/// `n = value, d = 0, u = hold`, in variable order.
fn state(n: i64) -> Vec<Value> {
    vec![
        Value::Num(Rational::from_integer(num_bigint::BigInt::from(n))),
        Value::Num(Rational::from_integer(num_bigint::BigInt::from(0))),
        Value::Enum(2),
    ]
}

#[test]
fn a_letter_takes_the_value_of_the_first_update_whose_condition_holds() {
    let game = game(COUNTER);
    let after = |name: &str, n: i64| after_system_move(&game, &state(n), letter(&game, name))[0].clone();
    assert_eq!(after("inc", 1), Value::Num(Rational::from_integer(num_bigint::BigInt::from(2))));
    assert_eq!(after("dec", 2), Value::Num(Rational::from_integer(num_bigint::BigInt::from(1))));
    assert_eq!(after("hold", 2), Value::Num(Rational::from_integer(num_bigint::BigInt::from(0))));
    // The outputs of the state after the move are the letter's.
    assert_eq!(after_system_move(&game, &state(1), letter(&game, "inc"))[2], Value::Enum(0));
}

#[test]
fn a_letter_whose_update_leaves_the_range_is_not_allowed_there() {
    let game = game(COUNTER);
    let allowed = |name: &str, n: i64| {
        eval_formula(&game.system_guards[letter(&game, name)], &Valuation::current(&state(n), Player::System))
    };
    assert!(allowed("inc", 2));
    assert!(!allowed("inc", 3), "n' == 4 leaves int[0..3]");
    assert!(!allowed("dec", 0), "the allow clause");
    assert!(allowed("hold", 3));
}

#[test]
fn the_system_transition_applies_the_update_and_keeps_the_other_inputs() {
    let game = game(COUNTER);
    let transition = game.system_transition(letter(&game, "inc"));
    let holds = |n: i64, next_n: i64, next_d: i64| {
        let next = vec![
            Value::Num(Rational::from_integer(num_bigint::BigInt::from(next_n))),
            Value::Num(Rational::from_integer(num_bigint::BigInt::from(next_d))),
            Value::Enum(0),
        ];
        eval_formula(&transition, &Valuation::new(&state(n), &next, Player::System))
    };
    assert!(holds(1, 2, 0));
    assert!(!holds(1, 1, 0), "n is updated, not kept");
    assert!(!holds(1, 2, 1), "d is kept");
}

#[test]
fn the_environment_may_change_an_input_the_system_updates_too() {
    // The plain form has no frame rule, for updated inputs as for the others: `n'` is
    // free there; a branch that does not mention `n'` keeps it.
    let game = game(COUNTER);
    let moves = |game: &Game, next_n: i64| {
        let next = vec![Value::Num(int(next_n)), Value::Num(int(1)), Value::Enum(2)];
        eval_formula(&game.environment_transition(), &Valuation::new(&state(1), &next, Player::Environment))
    };
    assert!(moves(&game, 1) && moves(&game, 2));
    let branches = COUNTER.replace(
        "environment d' == 0 || d' == 1",
        "environment {\n  when true: d' == 0 || d' == 1\n  when d == 1: n' == 0\n}",
    );
    let branches = super::check_source(&branches).1.game.expect("checks");
    assert!(moves(&branches, 1) && !moves(&branches, 2), "the first branch keeps n");
    let reset = vec![Value::Num(int(0)), Value::Num(int(1)), Value::Enum(2)];
    let from = vec![Value::Num(int(1)), Value::Num(int(1)), Value::Enum(2)];
    assert!(eval_formula(&branches.environment_transition(), &Valuation::new(&from, &reset, Player::Environment)));
}

#[test]
fn an_unbounded_input_the_system_updates_may_be_hidden() {
    let source = COUNTER
        .replace("input n: int[0..3]", "input n: int")
        .replace("observe n always", "observe n never")
        .replace("  allow u == dec when n >= 1\n", "");
    let game = game(&source);
    assert!(game.has_system_updates());
    assert!(!game.always_observed(game.var_named("n").expect("n")));
}

#[test]
fn outputs_in_an_update_are_the_letter_being_chosen() {
    // `u == inc` is the letter of this move, not the previous one: from a state whose
    // output is `hold`, playing `inc` increments.
    let game = game(COUNTER);
    let from_hold = state(0);
    assert_eq!(
        after_system_move(&game, &from_hold, letter(&game, "inc"))[0],
        Value::Num(Rational::from_integer(num_bigint::BigInt::from(1)))
    );
}

#[test]
fn a_model_without_system_updates_has_none() {
    let game = game(
        &COUNTER.replace("  when u == inc: n' == n + 1\n  when u == dec: n' == n - 1\n  when true: n' == 0\n", ""),
    );
    assert!(!game.has_system_updates());
    assert!(game.system_updates.iter().all(Vec::is_empty));
}

/// An integer output in a system update means the number of the letter being chosen,
/// and a letter whose number would leave the input's range is not allowed there.
#[test]
fn a_system_update_adds_the_number_of_an_integer_output() {
    let source = "\
game steps
input n: int[0..5]
output k: int[-1..2]
observe n always
init n == 1
system {
  when true: n' == n + k
}
environment n' == n
always not n == 5
";
    let game = game(source);
    let state = |n: i64| vec![Value::Num(int(n)), Value::Enum(0)];
    for (name, expected) in [("-1", 1), ("0", 2), ("1", 3), ("2", 4)] {
        let after = after_system_move(&game, &state(2), letter(&game, name));
        assert_eq!(after[0], Value::Num(int(expected)), "letter {name}");
    }
    let allowed = |name: &str, n: i64| {
        eval_formula(&game.system_guards[letter(&game, name)], &Valuation::current(&state(n), Player::System))
    };
    assert!(allowed("-1", 1) && !allowed("-1", 0), "n' == -1 leaves int[0..5]");
    assert!(allowed("2", 3) && !allowed("2", 4), "n' == 6 leaves int[0..5]");
    // At a letter the output's term is its number: nothing of `if k == -1 then ...` is
    // left in the update (`ir::rewrite` picks the branch of a decided condition).
    let updates = game.updates_of(letter(&game, "1"));
    let printed: Vec<String> = updates.iter().map(|update| game.show(&update.formula()).to_string()).collect();
    assert_eq!(printed, ["n' == n + 1"]);
}

/// `speed.fast` of an integer output: the help says it is a number.
#[test]
fn a_qualified_value_of_an_integer_output_is_refused_with_a_number_as_help() {
    let source = "\
game g
input x: int[0..9]
output speed: int[1..3]
observe x always
init x == 0
environment x' == x
always not speed.fast && x > 8
";
    let (_, checked) = check_source(source);
    let diagnostic = checked.diagnostics.iter().find(|d| d.code == "E0123").expect("E0123");
    let help = diagnostic.help.clone().unwrap_or_default();
    assert!(help.contains("`speed == 1`"), "{help}");
}

/// An integer output compared with a constant is the disjunction of its values that
/// satisfy the comparison, either way round; compared with anything else it is its
/// term, `if k == 0 then 0 else ...`.
#[test]
fn an_integer_output_compared_with_a_constant_is_a_disjunction_of_its_values() {
    let source = "\
game g
input x: int[0..9]
output k: int[0..3]
observe x always
init x == 0
environment x' == x
always not k > 1
always not 2 >= k && x > 7
always not k == 7
always not k == x
";
    let game = game(source);
    let specs: Vec<String> = game.specs.iter().map(|spec| game.show(spec).to_string()).collect();
    assert_eq!(specs[0], "k == 2 || k == 3");
    assert_eq!(specs[1], "(k == 0 || k == 1 || k == 2) && x > 7");
    assert_eq!(specs[2], "false");
    assert!(specs[3].contains("if k == 0 then 0"), "{specs:?}");
}
