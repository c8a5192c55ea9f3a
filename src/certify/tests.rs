//! The checker must be able to fail: certificates the engine produced are accepted,
//! and each corruption of one (a successor dropped, a letter flipped, a memory state
//! shrunk, an observation changed, a branch or a trace removed, ...) is rejected with
//! the obligation it breaks named.

use super::*;
use crate::check::check_source;
use crate::engine::{Engine, Limits, Verdict};

const EXAMPLE2: &str = include_str!("../../examples/paper/example2.psg");
const THERMOSTAT: &str = include_str!("../../examples/guarded.psg");
const BAND: &str = include_str!("../../examples/sensors/band.psg");

/// The system picks `a` or `b`; the environment then loses unless the letter matches
/// x (a for x = 1, b for x = 0)... seen from the other side: a letter that does not
/// match x is unsafe. Realizable when x is observed, unrealizable when it is not.
const GUESS: &str = "\
game guess
enum Pick { a, b }
input x: int[0..1]
output u: Pick
observe x never
init u == a
environment { when true: x' == x }
always not (turn == environment && (u == a && x == 0 || u == b && x == 1))
";

fn game(source: &str) -> Game {
    check_source(source).1.game.expect("the model checks")
}

/// The engine's certificate for a model, which the checker accepted.
fn certified(source: &str) -> (Game, Certificate<Formula>) {
    let game = game(source);
    let mut engine = Engine::new(game.clone(), Limits::default());
    let verdict = engine.run();
    assert!(matches!(verdict, Verdict::Realizable | Verdict::Unrealizable(_)), "{verdict:?}");
    let certificate = engine.certificate.expect("a verdict has a certificate");
    assert!(check(&game, &certificate, None).is_ok());
    (game, certificate)
}

fn controller_of(certificate: &mut Certificate<Formula>) -> &mut Controller<Formula> {
    match &mut certificate.evidence {
        Evidence::Realizable { controller } => controller,
        Evidence::Unrealizable { .. } => panic!("expected a controller"),
    }
}

fn counter_strategy(certificate: &mut Certificate<Formula>) -> &mut CounterStrategy {
    match &mut certificate.evidence {
        Evidence::Unrealizable { counter_strategy: Some(counter_strategy), .. } => counter_strategy,
        _ => panic!("expected a counter-strategy"),
    }
}

/// The obligation the checker names when it rejects the certificate.
fn rejected(game: &Game, certificate: &Certificate<Formula>) -> Obligation {
    match check(game, certificate, None) {
        Ok(accepted) => panic!("the corrupted certificate was accepted ({accepted:?})"),
        Err(Rejection::Unknown { obligation, reason }) => panic!("undecided {obligation}: {reason}"),
        Err(rejection) => rejection.obligation().clone(),
    }
}

/// A formula in the model's syntax.
fn formula(source: &str, text: &str) -> Formula {
    crate::repl::formula::lower(source, text).expect("the formula checks")
}

/// The first memory state with successors, of the given turn.
fn state_with_successors(controller: &Controller<Formula>, turn: Turn) -> usize {
    controller
        .states
        .iter()
        .position(|state| state.turn == turn && !state.successors.is_empty())
        .expect("such a memory state")
}

#[test]
fn a_dropped_successor_leaves_a_successor_uncovered() {
    let (game, mut certificate) = certified(EXAMPLE2);
    let controller = controller_of(&mut certificate);
    let state = state_with_successors(controller, Turn::Environment);
    controller.states[state].successors.pop();
    assert_eq!(rejected(&game, &certificate), Obligation::SuccessorsCovered { state });
}

#[test]
fn a_flipped_letter_is_caught() {
    // Without guards every letter is allowed: the other letter's successors match none
    // of the keys, which say which letter was output.
    let (game, mut certificate) = certified(EXAMPLE2);
    let controller = controller_of(&mut certificate);
    let state = state_with_successors(controller, Turn::System);
    let letter = controller.states[state].letter.clone().expect("a letter");
    controller.states[state].letter = Some(if letter == "left" { "right" } else { "left" }.to_string());
    assert_eq!(rejected(&game, &certificate), Obligation::SuccessorsCovered { state });

    // With guards, a letter not allowed everywhere in the memory state is caught first;
    // where both letters are allowed, the successors give it away.
    let (game, certificate) = certified(THERMOSTAT);
    let mut not_allowed = 0;
    let mut certificate = certificate;
    let count = controller_of(&mut certificate).states.len();
    for state in 0..count {
        let mut flipped = certificate.clone();
        let controller = controller_of(&mut flipped);
        let Some(letter) = controller.states[state].letter.clone() else { continue };
        controller.states[state].letter = Some(if letter == "on" { "off" } else { "on" }.to_string());
        match rejected(&game, &flipped) {
            Obligation::LetterAllowed { state: named } if named == state => not_allowed += 1,
            Obligation::SuccessorsCovered { state: named } if named == state => {}
            other => panic!("flipping the letter of memory state {state} was rejected as {other:?}"),
        }
    }
    assert!(not_allowed > 0, "no flipped letter was caught as not allowed");
}

#[test]
fn a_shrunk_memory_state_misses_states_that_reach_it() {
    let (game, mut certificate) = certified(EXAMPLE2);
    let controller = controller_of(&mut certificate);
    // The initial memory state without the initial state x = 4.
    let initial = controller.initial[0].state;
    let shrunk = Formula::and([controller.states[initial].formula.clone(), formula(EXAMPLE2, "x != 4")]);
    controller.states[initial].formula = shrunk;
    assert_eq!(rejected(&game, &certificate), Obligation::InitialLands { edge: 0 });

    // A successor memory state cut down to y >= 3.9: still satisfiable, but the first
    // choice (in the checker's order) that leads there reaches states it left out.
    let (game, mut certificate) = certified(EXAMPLE2);
    let controller = controller_of(&mut certificate);
    let target = controller.states.iter().position(|state| state.turn == Turn::System && state.id != 0).expect("one");
    let shrunk = Formula::and([controller.states[target].formula.clone(), formula(EXAMPLE2, "y >= 3.9")]);
    controller.states[target].formula = shrunk;
    let expected = match controller.initial.iter().position(|edge| edge.state == target) {
        Some(edge) => Obligation::InitialLands { edge },
        None => controller
            .states
            .iter()
            .find_map(|state| {
                let edge = state.successors.iter().position(|edge| edge.state == target)?;
                Some(Obligation::SuccessorLands { state: state.id, edge })
            })
            .expect("a memory state leads to the target"),
    };
    assert_eq!(rejected(&game, &certificate), expected);
}

#[test]
fn memory_state_formulas_must_be_satisfiable_of_their_turn_and_safe() {
    let (game, mut certificate) = certified(EXAMPLE2);
    let controller = controller_of(&mut certificate);
    controller.states[1].formula = Formula::Const(false);
    assert_eq!(rejected(&game, &certificate), Obligation::StateSatisfiable { state: 1 });

    let (game, mut certificate) = certified(EXAMPLE2);
    let controller = controller_of(&mut certificate);
    let state = state_with_successors(controller, Turn::System);
    let widened = Formula::or([controller.states[state].formula.clone(), formula(EXAMPLE2, "turn == environment")]);
    controller.states[state].formula = widened;
    assert_eq!(rejected(&game, &certificate), Obligation::StateTurn { state });

    let (game, mut certificate) = certified(EXAMPLE2);
    let controller = controller_of(&mut certificate);
    let state = state_with_successors(controller, Turn::System);
    let widened =
        Formula::or([controller.states[state].formula.clone(), formula(EXAMPLE2, "turn == system && x >= 9")]);
    controller.states[state].formula = widened;
    assert_eq!(rejected(&game, &certificate), Obligation::StateSafe { state });
}

/// The unsatisfiable-expected queries are asked in batches before the others
/// (`controller::Obligations::discharge_all`); a rejection still names the first
/// failing query in order: here a memory state that is unsafe (an unsatisfiable-
/// expected query, batched) and a later one with no state at all (a satisfiable-
/// expected one), then the same with the order of the two states swapped.
#[test]
fn the_first_failing_obligation_is_named_whatever_the_batches() {
    let (game, certificate) = certified(EXAMPLE2);
    let mut certificate = certificate;
    let count = controller_of(&mut certificate).states.len();
    assert!(count >= 3, "example 2's controller has {count} memory states");
    let unsafe_state = |controller: &mut Controller<Formula>, state: usize| {
        let widened = Formula::or([
            controller.states[state].formula.clone(),
            formula(
                EXAMPLE2,
                if controller.states[state].turn == Turn::System {
                    "turn == system && x >= 9"
                } else {
                    "turn == environment && x >= 9"
                },
            ),
        ]);
        controller.states[state].formula = widened;
    };
    let (first, last) = (0, count - 1);
    let mut corrupted = certificate.clone();
    let controller = controller_of(&mut corrupted);
    unsafe_state(controller, first);
    controller.states[last].formula = Formula::Const(false);
    assert_eq!(rejected(&game, &corrupted), Obligation::StateSafe { state: first });

    let mut corrupted = certificate.clone();
    let controller = controller_of(&mut corrupted);
    controller.states[first].formula = Formula::Const(false);
    unsafe_state(controller, last);
    assert_eq!(rejected(&game, &corrupted), Obligation::StateSatisfiable { state: first });
}

#[test]
fn a_changed_observation_is_caught() {
    // A fact of a key with its value flipped: the real successors match no key.
    let (game, mut certificate) = certified(EXAMPLE2);
    let controller = controller_of(&mut certificate);
    let state = state_with_successors(controller, Turn::Environment);
    for edge in &mut controller.states[state].successors {
        let fact = edge.observation.facts.iter_mut().find(|fact| game.show(&fact.formula).to_string().contains('x'));
        if let Some(fact) = fact {
            fact.value = !fact.value;
        }
    }
    assert_eq!(rejected(&game, &certificate), Obligation::SuccessorsCovered { state });

    // A key that reads the hidden y.
    let (game, mut certificate) = certified(EXAMPLE2);
    let controller = controller_of(&mut certificate);
    let state = state_with_successors(controller, Turn::Environment);
    controller.states[state].successors[0]
        .observation
        .facts
        .push(Fact { formula: formula(EXAMPLE2, "y < 2"), value: true });
    assert_eq!(rejected(&game, &certificate), Obligation::KeyObservable { state: Some(state), edge: 0 });

    // A key that claims the hidden y is observed: no state matches it.
    let (game, mut certificate) = certified(EXAMPLE2);
    let controller = controller_of(&mut certificate);
    let state = state_with_successors(controller, Turn::Environment);
    for edge in &mut controller.states[state].successors {
        edge.observation.observed.insert("y".to_string(), true);
    }
    assert_eq!(rejected(&game, &certificate), Obligation::SuccessorsCovered { state });
}

#[test]
fn two_successors_with_one_observation_are_caught() {
    let (game, mut certificate) = certified(EXAMPLE2);
    let controller = controller_of(&mut certificate);
    let state = state_with_successors(controller, Turn::Environment);
    let first = controller.states[state].successors[0].clone();
    // The same key once more, selecting another memory state.
    let other = (first.state + 1) % controller.states.len();
    controller.states[state].successors.push(Edge { observation: first.observation, state: other });
    let count = controller.states[state].successors.len();
    assert_eq!(
        rejected(&game, &certificate),
        Obligation::KeysDisjoint { state: Some(state), first: 0, second: count - 1 }
    );
}

#[test]
fn unknown_names_are_not_well_formed() {
    let (game, mut certificate) = certified(EXAMPLE2);
    let controller = controller_of(&mut certificate);
    let state = state_with_successors(controller, Turn::System);
    controller.states[state].letter = Some("sideways".to_string());
    assert_eq!(rejected(&game, &certificate), Obligation::WellFormed);

    let (game, mut certificate) = certified(EXAMPLE2);
    certificate.model = "another".to_string();
    assert_eq!(rejected(&game, &certificate), Obligation::WellFormed);
}

/// The counter-strategy without the subtree below `node`'s child `child`, and without
/// the traces through it; nodes renumbered.
fn without_branch(strategy: &CounterStrategy, node: usize, child: usize) -> CounterStrategy {
    let removed_root = strategy.nodes[node].children[child].node;
    let mut removed = std::collections::BTreeSet::new();
    let mut stack = vec![removed_root];
    while let Some(next) = stack.pop() {
        removed.insert(next);
        stack.extend(strategy.nodes[next].children.iter().map(|child| child.node));
    }
    let kept: Vec<usize> = (0..strategy.nodes.len()).filter(|id| !removed.contains(id)).collect();
    let renumber = |id: usize| kept.iter().position(|kept| *kept == id).expect("kept");
    let nodes = kept
        .iter()
        .map(|&id| {
            let original = &strategy.nodes[id];
            TreeNode {
                id: renumber(id),
                turn: original.turn,
                children: original
                    .children
                    .iter()
                    .filter(|child| !removed.contains(&child.node))
                    .map(|child| Child { letter: child.letter.clone(), node: renumber(child.node) })
                    .collect(),
            }
        })
        .collect();
    let traces = strategy
        .traces
        .iter()
        .filter(|trace| !trace.nodes.contains(&removed_root))
        .map(|trace| Trace {
            nodes: trace.nodes.iter().map(|id| renumber(*id)).collect(),
            states: trace.states.clone(),
        })
        .collect();
    CounterStrategy { nodes, traces }
}

#[test]
fn a_dropped_branch_leaves_a_letter_unanswered() {
    let (game, mut certificate) = certified(BAND);
    let strategy = counter_strategy(&mut certificate);
    let pruned = without_branch(strategy, 0, 1);
    *strategy = pruned;
    assert_eq!(rejected(&game, &certificate), Obligation::AllLettersBranched { node: 0 });
}

#[test]
fn a_removed_trace_leaves_a_path_uncovered() {
    let (game, mut certificate) = certified(BAND);
    counter_strategy(&mut certificate).traces.pop();
    assert_eq!(rejected(&game, &certificate), Obligation::PathsCovered);
}

#[test]
fn a_changed_state_breaks_the_run() {
    let (game, mut certificate) = certified(BAND);
    let strategy = counter_strategy(&mut certificate);
    let state = &mut strategy.traces[0].states[0];
    let (name, value) = state.values.iter().find(|(_, value)| value.parse::<f64>().is_ok()).expect("a number");
    let (name, changed) = (name.clone(), format!("{value}1"));
    state.values.insert(name, changed);
    let obligation = rejected(&game, &certificate);
    assert!(
        matches!(obligation, Obligation::TraceInitial { trace: 0 } | Obligation::TraceStep { trace: 0, step: 0 }),
        "{obligation:?}"
    );

    let (game, mut certificate) = certified(BAND);
    let strategy = counter_strategy(&mut certificate);
    let last = strategy.traces[0].states.len() - 1;
    let state = &mut strategy.traces[0].states[last];
    let name = state.values.keys().next().cloned().expect("a variable");
    state.values.insert(name, "not a value".to_string());
    assert_eq!(rejected(&game, &certificate), Obligation::TraceStates { trace: 0 });
}

/// The environment may not choose its run by the system's letter where the system
/// would have seen the difference: accepted when x is hidden, rejected when observed.
#[test]
fn traces_through_a_node_must_look_alike() {
    let (game, certificate) = certified(GUESS);
    assert!(matches!(certificate.evidence, Evidence::Unrealizable { .. }));
    let observed = GUESS.replace("observe x never", "observe x always");
    let observed_game = check_source(&observed).1.game.expect("checks");
    let mut moved = certificate.clone();
    moved.model = observed_game.name.clone();
    assert!(check(&game, &certificate, None).is_ok());
    assert_eq!(rejected(&observed_game, &moved), Obligation::ObservationsAgree { node: 0 });
}

#[test]
fn certificates_survive_their_file_format() {
    for source in [EXAMPLE2, BAND, THERMOSTAT, GUESS] {
        let (game, certificate) = certified(source);
        let written = crate::engine::certificate::written(&game, &certificate);
        let read = Certificate::from_json(&written.to_json()).expect("reads back");
        assert_eq!(read, written);
        let lowered = lower_certificate(source, &read).expect("lowers");
        assert!(check(&game, &lowered, None).is_ok(), "{}", game.name);
    }
}

#[test]
fn a_formula_that_does_not_check_is_reported_with_its_place() {
    let (game, certificate) = certified(EXAMPLE2);
    let mut written = crate::engine::certificate::written(&game, &certificate);
    let Evidence::Realizable { controller } = &mut written.evidence else { panic!("a controller") };
    controller.states[2].formula = "x >= nowhere".to_string();
    let error = lower_certificate(EXAMPLE2, &written).expect_err("does not lower");
    assert_eq!(error.place, "controller.states[2].formula");
    assert!(error.diagnostics.contains("nowhere"), "{}", error.diagnostics);
}

#[test]
fn the_format_rejects_other_files() {
    assert!(Certificate::from_json("{}").is_err());
    let (game, certificate) = certified(EXAMPLE2);
    let text = crate::engine::certificate::written(&game, &certificate).to_json().replace("psg-certificate", "other");
    assert!(Certificate::from_json(&text).unwrap_err().contains("not a psg certificate"));
}

#[test]
fn numbers_read_as_psg_writes_them() {
    use counterexample::parse_number;
    assert_eq!(parse_number("-7/2"), Some(Rational::from_i64(-7).div(&Rational::from_i64(2)).expect("nonzero")));
    assert_eq!(parse_number("1.25").map(|r| r.to_string()), Some("1.25".to_string()));
    assert_eq!(parse_number("3"), Some(Rational::from_i64(3)));
    assert_eq!(parse_number("1/0"), None);
    assert_eq!(parse_number("x"), None);
    assert_eq!(parse_number(""), None);
}

use crate::ir::Rational;

#[test]
fn a_trace_that_ends_safe_is_not_lost() {
    // The run after letter `a` with x = 1 everywhere: a run of the game, but safe.
    let (game, mut certificate) = certified(GUESS);
    let strategy = counter_strategy(&mut certificate);
    let index = strategy
        .traces
        .iter()
        .position(|trace| trace.states.last().and_then(|state| state.values.get("u")) == Some(&"a".to_string()))
        .expect("a trace after letter a");
    for state in &mut strategy.traces[index].states {
        state.values.insert("x".to_string(), "1".to_string());
    }
    assert_eq!(rejected(&game, &certificate), Obligation::TraceLost { trace: index });
}

/// Two inputs, one branch updating `x` only (so the frame rule keeps `y`), a guard on
/// the letter `b`, a predicate sensor: every part the lowering comparison looks at.
const TWO_INPUTS: &str = "\
game two_inputs
enum Pick { a, b }
input x: int[0..3]
input y: int[0..3]
output u: Pick
observe x always
observe y when x >= 1
sensor high: y >= 2 when x <= 2
init x == 0 && y == 0
system { allow u == b when x >= 1 }
environment {
  when u == a: x' == x + 1
  when u == b: x' == x || y' == x
}
always not y >= 3
";

/// The checker's game and the reference lowering's, of a model that checks.
fn lowerings(source: &str) -> (Game, Game) {
    let (parsed, checked) = check_source(source);
    let game = checked.game.expect("the model checks");
    let reference = crate::check::reference::lower_as_written(&parsed.model).expect("the reference lowers it");
    (game, reference)
}

/// The part and the detail of a rejected comparison.
fn lowering_rejected(lowered: &Game, reference: &Game) -> (String, String) {
    match compare_lowerings(lowered, reference, None) {
        Ok(parts) => panic!("the corrupted lowering was accepted ({parts} parts)"),
        Err(Rejection::Failed { obligation: Obligation::LoweringAgrees { part }, detail }) => (part, detail),
        Err(other) => panic!("rejected for another reason: {other}"),
    }
}

fn keep_y(game: &Game) -> Formula {
    let y = game.var_named("y").expect("y is declared");
    Formula::Compare(
        crate::ir::Comparison::Eq,
        crate::ir::Term::Var(y, crate::ir::Time::Next),
        crate::ir::Term::Var(y, crate::ir::Time::Current),
    )
}

#[test]
fn the_lowerings_of_a_model_agree() {
    let (game, reference) = lowerings(TWO_INPUTS);
    let parts = compare_lowerings(&game, &reference, None).expect("the lowerings agree");
    // init, 2 × (guard, update), T₂, 2 letters, 2 sensors, 2 for the predicate sensor,
    // 1 spec and the unsafe states.
    assert_eq!(parts, 14);
}

#[test]
fn a_frame_conjunct_added_by_the_lowering_is_rejected() {
    let (mut game, reference) = lowerings(TWO_INPUTS);
    // Branch 2 mentions `y'`, so `y` is free there; a lowering that keeps it anyway
    // (as one that folds before deciding would) is caught.
    let keep = keep_y(&game);
    let update = &mut game.environment[1].update;
    *update = Formula::and([update.clone(), keep]);
    let (part, detail) = lowering_rejected(&game, &reference);
    assert_eq!(part, "environment branch 2");
    assert!(detail.contains("frames `y`"), "{detail}");
}

#[test]
fn a_frame_conjunct_dropped_by_the_lowering_is_rejected() {
    let (mut game, reference) = lowerings(TWO_INPUTS);
    // Branch 1 does not mention `y'`: the frame rule keeps `y`. Drop that conjunct.
    let keep = keep_y(&game);
    let Formula::And(parts) = &mut game.environment[0].update else { panic!("a framed update is a conjunction") };
    let before = parts.len();
    parts.retain(|part| *part != keep);
    assert_eq!(parts.len() + 1, before, "the frame conjunct is there");
    let (part, detail) = lowering_rejected(&game, &reference);
    assert_eq!(part, "environment branch 1");
    assert!(detail.contains("lets `y` change"), "{detail}");
}

#[test]
fn a_turn_added_to_init_by_the_lowering_is_rejected() {
    let source =
        TWO_INPUTS.replace("init x == 0 && y == 0", "init x == 0 && y == 0 && (turn == environment || u == a)");
    let (mut game, reference) = lowerings(&source);
    game.init = Formula::and([game.init.clone(), Formula::Turn(Player::System)]);
    let (part, detail) = lowering_rejected(&game, &reference);
    assert_eq!(part, "initial condition");
    assert!(detail.contains("turn = environment"), "{detail}");
}

#[test]
fn every_other_part_of_a_corrupted_lowering_is_named() {
    let (game, reference) = lowerings(TWO_INPUTS);
    fn not(formula: &Formula) -> Formula {
        Formula::Not(Box::new(formula.clone()))
    }
    type Corruption = fn(&mut Game);
    let corruptions: [(&str, Corruption); 6] = [
        ("guard of environment branch 1", |game| game.environment[0].guard = not(&game.environment[0].guard)),
        ("system guard of letter b", |game| game.system_guards[1] = not(&game.system_guards[1])),
        ("sensor condition of `y`", |game| game.sensors[1].condition = not(&game.sensors[1].condition)),
        ("predicate of sensor `high`", |game| {
            game.predicate_sensors[0].predicate = not(&game.predicate_sensors[0].predicate)
        }),
        ("condition of sensor `high`", |game| {
            game.predicate_sensors[0].condition = not(&game.predicate_sensors[0].condition)
        }),
        ("spec 1", |game| game.specs[0] = not(&game.specs[0])),
    ];
    for (expected, corrupt) in corruptions {
        let mut corrupted = game.clone();
        corrupt(&mut corrupted);
        assert_eq!(lowering_rejected(&corrupted, &reference).0, expected);
    }
    let mut renamed = game.clone();
    renamed.variables[1].range = None;
    assert_eq!(lowering_rejected(&renamed, &reference).0, "declarations");
}
#[test]
fn the_reader_refuses_formulas_and_files_over_its_limits() {
    use super::read::{read, ReadError, MAX_CERTIFICATE_BYTES, MAX_FORMULA_BYTES};
    let (game, certificate) = certified(EXAMPLE2);
    let written = crate::engine::certificate::written(&game, &certificate);
    let with_formula = |formula: String| {
        let mut changed = written.clone();
        let Evidence::Realizable { controller } = &mut changed.evidence else { panic!("a controller") };
        controller.states[1].formula = formula;
        changed.to_json()
    };
    let limit = |text: &str| match read(EXAMPLE2, text) {
        Err(ReadError::Limit(message)) => message,
        other => panic!("not refused by a limit: {other:?}"),
    };
    let long = vec!["x >= 0"; MAX_FORMULA_BYTES / 8].join(" && ");
    assert!(long.len() > MAX_FORMULA_BYTES);
    let message = limit(&with_formula(long));
    assert!(message.contains("controller.states[1].formula") && message.contains("bytes"), "{message}");
    let deep = format!("{}x >= 0{}", "!(".repeat(300), ")".repeat(300));
    let message = limit(&with_formula(deep));
    assert!(message.contains("controller.states[1].formula") && message.contains("nested"), "{message}");
    // Inside the limits (`!(` is two levels) such formulas read.
    let nested = format!("{}x >= 0{}", "!(".repeat(120), ")".repeat(120));
    assert!(read(EXAMPLE2, &with_formula(nested)).is_ok());
    let text = written.to_json();
    let padded = format!("{text}{}", " ".repeat(MAX_CERTIFICATE_BYTES + 1 - text.len()));
    assert!(limit(&padded).contains("bytes"));
    assert!(read(EXAMPLE2, &padded[..MAX_CERTIFICATE_BYTES]).is_ok());
}

#[test]
fn the_reader_refuses_a_value_longer_than_its_limit() {
    use super::read::{read, ReadError, MAX_VALUE_CHARS};
    let (game, certificate) = certified(GUESS);
    let written = crate::engine::certificate::written(&game, &certificate);
    let with_value = |value: String| {
        let mut changed = written.clone();
        let Evidence::Unrealizable { counter_strategy: Some(counter_strategy), .. } = &mut changed.evidence else {
            panic!("a counter-strategy")
        };
        counter_strategy.traces[0].states[0].values.insert("x".to_string(), value);
        changed.to_json()
    };
    match read(GUESS, &with_value("1".repeat(MAX_VALUE_CHARS + 1))) {
        Err(ReadError::Limit(message)) => {
            assert!(message.contains("counter_strategy.traces[0].states[0].values.x"), "{message}")
        }
        other => panic!("not refused by a limit: {other:?}"),
    }
    // At the limit the value is read, and the checker finds it outside x's range.
    let (_, lowered) = read(GUESS, &with_value("1".repeat(MAX_VALUE_CHARS))).expect("read");
    assert_eq!(
        check(&game, &lowered, None).expect_err("out of range").obligation(),
        &Obligation::TraceStates { trace: 0 }
    );
}

#[test]
fn a_formula_that_would_declare_an_input_is_not_well_formed_where_it_is() {
    use super::read::{read, ReadError};
    let (game, certificate) = certified(EXAMPLE2);
    let mut written = crate::engine::certificate::written(&game, &certificate);
    let Evidence::Realizable { controller } = &mut written.evidence else { panic!("a controller") };
    controller.states[0].formula = "x >= 0\n)\ninput zz: real\nobserve zz always\nalways not (zz > 0 || /*".to_string();
    controller.states[0].successors[0].observation.facts[0].formula = "*/ zz > 1".to_string();
    match read(EXAMPLE2, &written.to_json()) {
        Err(ReadError::Formula(error)) => {
            assert_eq!(error.place, "controller.states[0].formula");
            assert!(error.diagnostics.contains("controller.states[0].formula:5:23"), "{}", error.diagnostics);
        }
        other => panic!("not a formula error: {other:?}"),
    }
}

/// A blind walk: the environment moves x by at most 1 a round, the system sees only y
/// (which nobody changes) and must keep x below 2. Lost in two rounds.
const BLIND_WALK: &str = "\
game blind_walk
enum Step { stay, back }
input x: int
input y: int
output u: Step
observe x never
observe y always
init x == 0 && u == stay
environment { when true: x' - x >= -1 && x' - x <= 1 }
always not x >= 2
";

/// The engine's certificate for an unrealizable model with every counterexample
/// followed on the system's knowledge: a knowledge strategy, which the checker accepted.
fn certified_by_knowledge(source: &str) -> (Game, Certificate<Formula>) {
    let game = game(source);
    let mut engine = Engine::new(game.clone(), Limits::default());
    engine.knowledge_search_above = 0;
    let verdict = engine.run();
    assert!(matches!(verdict, Verdict::Unrealizable(_)), "{verdict:?}");
    let certificate = engine.certificate.expect("a verdict has a certificate");
    assert!(matches!(&certificate.evidence, Evidence::Unrealizable { knowledge_strategy: Some(_), .. }));
    assert!(check(&game, &certificate, None).is_ok());
    (game, certificate)
}

fn knowledge_of(certificate: &mut Certificate<Formula>) -> &mut KnowledgeStrategy<Formula> {
    match &mut certificate.evidence {
        Evidence::Unrealizable { knowledge_strategy: Some(strategy), .. } => strategy,
        _ => panic!("expected a knowledge strategy"),
    }
}

#[test]
fn the_engines_knowledge_strategies_are_accepted_and_written_and_read_back() {
    for source in [GUESS, BLIND_WALK] {
        let (game, certificate) = certified_by_knowledge(source);
        let written = crate::engine::certificate::written(&game, &certificate);
        let (_, lowered) = read(source, &written.to_json()).expect("the written certificate reads back");
        assert!(check(&game, &lowered, None).is_ok(), "{}", written.to_json());
    }
}

#[test]
fn a_knowledge_strategy_missing_a_letter_is_rejected() {
    let (game, mut certificate) = certified_by_knowledge(GUESS);
    let strategy = knowledge_of(&mut certificate);
    let set = strategy
        .sets
        .iter()
        .position(|set| set.turn == Turn::System && set.successors.len() > 1)
        .expect("a system set");
    let dropped = strategy.sets[set].successors.remove(0);
    let letter = dropped.letter.expect("a letter");
    assert_eq!(rejected(&game, &certificate), Obligation::KnowledgeLetters { set, letter });
}

#[test]
fn a_knowledge_set_of_rank_zero_that_is_safe_is_rejected() {
    let (game, mut certificate) = certified_by_knowledge(GUESS);
    let strategy = knowledge_of(&mut certificate);
    let set = strategy.sets.iter().position(|set| set.rank == 0).expect("a set of rank 0");
    // Only the states whose x matches the letter: none of them is unsafe.
    let letter_a = strategy.sets[set].formula.clone();
    let safe = formula(GUESS, "u == a && x == 1 || u == b && x == 0");
    strategy.sets[set].formula = Formula::and([letter_a, safe]);
    assert_eq!(rejected(&game, &certificate), Obligation::KnowledgeLost { set });
}

#[test]
fn a_knowledge_strategy_that_does_not_start_initial_is_rejected() {
    let (game, mut certificate) = certified_by_knowledge(GUESS);
    let strategy = knowledge_of(&mut certificate);
    let initial = strategy.initial;
    strategy.sets[initial].formula = formula(GUESS, "u == b");
    assert_eq!(rejected(&game, &certificate), Obligation::KnowledgeInitial);
}

#[test]
fn a_knowledge_strategy_whose_ranks_do_not_fall_is_rejected() {
    let (game, mut certificate) = certified_by_knowledge(GUESS);
    let strategy = knowledge_of(&mut certificate);
    let child = strategy.sets[strategy.initial].successors[0].node;
    strategy.sets[child].rank = strategy.sets[strategy.initial].rank;
    assert_eq!(rejected(&game, &certificate), Obligation::KnowledgeShape);
}

#[test]
fn a_knowledge_set_with_states_no_move_reaches_is_rejected() {
    let (game, mut certificate) = certified_by_knowledge(BLIND_WALK);
    let strategy = knowledge_of(&mut certificate);
    // The successor of an environment set, widened by states far away from it.
    let (set, edge) = strategy
        .sets
        .iter()
        .enumerate()
        .find_map(|(index, set)| (set.turn == Turn::Environment && !set.successors.is_empty()).then_some((index, 0)))
        .expect("an environment set with a successor");
    let child = strategy.sets[set].successors[edge].node;
    let far = Formula::and([formula(BLIND_WALK, "x == 40 && y == 0"), formula(BLIND_WALK, "u == stay")]);
    let widened = Formula::or([strategy.sets[child].formula.clone(), far]);
    // The widened set must still be about one observation for the right obligation
    // to fail: its other states pin y and u as well.
    strategy.sets[child].formula = widened;
    assert_eq!(rejected(&game, &certificate), Obligation::KnowledgeSuccessor { set, edge });
}

#[test]
fn a_knowledge_set_over_two_observations_is_rejected() {
    let (game, mut certificate) = certified_by_knowledge(BLIND_WALK);
    let strategy = knowledge_of(&mut certificate);
    let set = strategy.sets.iter().position(|set| set.rank > 0 && set.turn == Turn::System).expect("a system set");
    let other_y = formula(BLIND_WALK, "x == 0 && y == 7 && u == stay");
    strategy.sets[set].formula = Formula::or([strategy.sets[set].formula.clone(), other_y]);
    assert_eq!(rejected(&game, &certificate), Obligation::KnowledgeOneObservation { set });
}

#[test]
fn an_empty_knowledge_set_is_rejected() {
    let (game, mut certificate) = certified_by_knowledge(BLIND_WALK);
    let strategy = knowledge_of(&mut certificate);
    let set = strategy.sets.len() - 1;
    strategy.sets[set].formula = Formula::Const(false);
    assert_eq!(rejected(&game, &certificate), Obligation::KnowledgeSatisfiable { set });
}

#[test]
fn an_unrealizable_certificate_with_both_or_neither_refutation_is_rejected() {
    let (game, mut certificate) = certified_by_knowledge(GUESS);
    if let Evidence::Unrealizable { knowledge_strategy, .. } = &mut certificate.evidence {
        *knowledge_strategy = None;
    }
    assert_eq!(rejected(&game, &certificate), Obligation::WellFormed);
}

/// A counter the system steps in its own move (docs/semantics.md, "System updates").
const SYSTEM_UPDATES: &str = "\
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
  when u == dec || u == hold: n' == (if d == 1 then 0 else n - 1)
}
environment d' == 0 || d' == 1
always not n == 3 && d == 1
";

#[test]
fn the_lowerings_of_a_model_with_system_updates_agree() {
    let (game, reference) = lowerings(SYSTEM_UPDATES);
    let parts = compare_lowerings(&game, &reference, None).expect("the lowerings agree");
    // init, (guard, update) of the one branch, T₂, 3 guards, 3 system moves, 2
    // sensors, 1 spec and the unsafe states.
    assert_eq!(parts, 14);
}

#[test]
fn a_system_update_changed_by_the_lowering_is_rejected() {
    let (mut game, reference) = lowerings(SYSTEM_UPDATES);
    let inc = letter_index(&game, "inc").expect("a letter");
    let n = game.var_named("n").expect("n is declared");
    game.system_updates[inc] = vec![crate::ir::SystemUpdate {
        var: n,
        value: crate::ir::UpdateValue::Num(crate::ir::Term::Add(vec![
            crate::ir::Term::Var(n, crate::ir::Time::Current),
            crate::ir::Term::Const(Rational::from_integer(2.into())),
        ])),
    }];
    let (part, _) = lowering_rejected(&game, &reference);
    assert_eq!(part, "system move of letter inc");
}

#[test]
fn a_system_update_dropped_by_the_lowering_is_rejected() {
    let (mut game, reference) = lowerings(SYSTEM_UPDATES);
    let hold = letter_index(&game, "hold").expect("a letter");
    game.system_updates[hold].clear();
    let (part, _) = lowering_rejected(&game, &reference);
    assert_eq!(part, "system move of letter hold");
}

#[test]
fn a_range_guard_dropped_by_the_lowering_is_rejected() {
    let (mut game, reference) = lowerings(SYSTEM_UPDATES);
    let inc = letter_index(&game, "inc").expect("a letter");
    game.system_guards[inc] = Formula::Const(true);
    let (part, _) = lowering_rejected(&game, &reference);
    assert_eq!(part, "system guard of letter inc");
}

/// The lamp the system may switch on only while it is off (`allow u == on when
/// SWITCH`); while it waits the environment switches it as it likes.
const LAMP: &str = "game lamp\nenum Act { on, wait }\ninput p: bool\noutput u: Act\nobserve p always\n\
                    init !p && u == wait\nsystem {\n  allow u == on when SWITCH\n}\n\
                    environment {\n  when u == on: p'\n  when u == wait: p' || !p'\n}\nalways eventually p\n";

#[test]
fn hand_written_recurrence_layers_are_proved_and_a_layer_outside_the_goal_is_not() {
    let source = LAMP.replace("SWITCH", "!p");
    let (game, certificate) = certified(&source);
    let layers: Vec<Formula> =
        ["p", "p || turn == environment && u == on", "p || turn == environment && u == on || turn == system && !p"]
            .iter()
            .map(|text| formula(&source, text))
            .collect();
    let written = certificate.clone().with_reach(Reach::Recurrence { layers: layers.clone() });
    check(&game, &written, None).unwrap_or_else(|rejection| panic!("{rejection}"));
    // Everything in the first layer: a dark system state is no goal state and has no
    // layer below.
    let mut wrong = layers.clone();
    wrong[0] = Formula::Const(true);
    let broken = certificate.clone().with_reach(Reach::Recurrence { layers: wrong });
    assert_eq!(rejected(&game, &broken), Obligation::Recurs { layer: 0 });
    // The middle layer left out: `on` from the dark does not light the lamp at once.
    let broken = certificate.with_reach(Reach::Recurrence { layers: vec![layers[0].clone(), layers[2].clone()] });
    assert_eq!(rejected(&game, &broken), Obligation::Recurs { layer: 1 });
}

#[test]
fn hand_written_avoidance_levels_refute_recurrence_only_where_the_system_cannot_leave() {
    let never = LAMP.replace("SWITCH", "false");
    let level = "!p && (turn == system || u == wait)";
    let written = |source: &str| {
        Certificate::<Formula>::new(
            &game(source),
            Evidence::Unrealizable { counter_strategy: None, knowledge_strategy: None },
        )
        .with_reach(Reach::Avoidance { unsafe_layers: vec![], levels: vec![formula(source, level)] })
    };
    let game_never = game(&never);
    check(&game_never, &written(&never), None).unwrap_or_else(|rejection| panic!("{rejection}"));
    // Where the system may switch the lamp on, its `on` leaves the level.
    let switchable = LAMP.replace("SWITCH", "!p");
    assert_eq!(rejected(&game(&switchable), &written(&switchable)), Obligation::EnvironmentKeeps { level: 0 });
    // The level with the environment states after `on` too: the environment cannot
    // keep those dark.
    let wide =
        written(&never).with_reach(Reach::Avoidance { unsafe_layers: vec![], levels: vec![formula(&never, "!p")] });
    assert_eq!(rejected(&game_never, &wide), Obligation::EnvironmentKeeps { level: 0 });
}

/// The certificate of a game with reckoned inputs names them, and the checker proves
/// them reckoned before it reads the evidence with them observed: a certificate that
/// names an input the system cannot work out is rejected, and so is one whose keys
/// read a reckoned input without naming it.
#[test]
fn reckoned_inputs_are_proved_before_the_evidence_reads_them() {
    // x is fixed by `init` and kept: the system knows it without a sensor.
    let known = GUESS.replace("init u == a", "init u == a && x == 1");
    let (model, certificate) = certified(&known);
    assert_eq!(certificate.reckoned, ["x"]);
    let mut unnamed = certificate.clone();
    unnamed.reckoned.clear();
    // Its keys read x: without the name, a key is no observation of the model's.
    let why = rejected(&model, &unnamed);
    assert!(matches!(why, Obligation::KeyObservable { .. } | Obligation::InitialCovered), "{why:?}");

    // x unknown at the start: the controller that reads it (found with x observed) is
    // no controller of the model, however the certificate names x.
    let unknown = game(GUESS);
    let x = unknown.var_named("x").expect("x");
    let mut engine = Engine::plain(unknown.with_observed(&[x]), Limits::default());
    assert!(matches!(engine.run(), Verdict::Realizable));
    let mut reading_x = engine.certificate.clone().expect("a certificate");
    assert!(check(&unknown.with_observed(&[x]), &reading_x, None).is_ok());
    let why = rejected(&unknown, &reading_x);
    assert!(matches!(why, Obligation::KeyObservable { .. } | Obligation::InitialCovered), "{why:?}");
    reading_x.reckoned = vec!["x".to_string()];
    assert_eq!(rejected(&unknown, &reading_x), Obligation::Reckoned { after: "initially" });
}
