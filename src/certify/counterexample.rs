//! The check of an unrealizable verdict's counter-strategy, by exact evaluation on the
//! concrete states it gives (no solver): the tree's system nodes branch on every
//! letter allowed there, environment nodes have one child, every root-to-leaf path has
//! a trace, every trace is a run of the game from an initial state that ends unsafe or
//! in a system state without an allowed letter, and all traces through a node show
//! the system the same observation there.
//!
//! On a reach game a trace may instead end in a loop back to a state it had
//! ([`check_with_loops`]).
//!
//! Why that refutes every controller: take any observation-based controller and
//! descend the tree from the root, at a system node along the letter the controller
//! picks (its input so far, the observations along the path, is the same on every trace
//! through the node, and every letter it may pick has a child). The leaf reached has a
//! trace; along it the controller picks exactly the path's letters, so the trace is a
//! run of the controller against some environment, and it is lost.

use std::collections::{BTreeMap, BTreeSet};

use crate::ir::eval::{eval_formula, Valuation, Value};
use crate::ir::{Formula, Game, Player, Rational, Sort, Time};

use super::controller::{Expect, Query};
use super::{letter_index, ConcreteState, CounterStrategy, Obligation, Rejection, Turn};

/// Checks the counter-strategy; returns how many obligations it discharged.
pub fn check(game: &Game, strategy: &CounterStrategy) -> Result<usize, Rejection> {
    check_traces(game, strategy, None)
}

/// Checks a counter-strategy of a reach game whose traces may end in a loop instead of
/// lost: `loops[t]` is the position of trace t whose state its last state repeats
/// (`None`: trace t ends lost). Beside [`check`]'s obligations (but "ends lost" for
/// these traces): the repeated state is the last one's, values and turn; no state of
/// a trace that loops is in the goal; and all traces through a node that a loop
/// returns to have one state there.
///
/// Why that refutes every controller: descend the tree along the controller's letters
/// as for [`check`]; at a loop leaf the play is in the state it had at the node looped
/// to, which every trace through that node shares, so the descent starts again there
/// (with the controller's longer history, which the tree's branches all cover). The
/// play is lost at a lost leaf, or goes round loops forever in states outside the goal.
pub fn check_with_loops(game: &Game, strategy: &CounterStrategy, loops: &[Option<usize>]) -> Result<usize, Rejection> {
    if loops.len() != strategy.traces.len() {
        return Err(Rejection::failed(
            Obligation::WellFormed,
            format!("{} loop entries for {} traces", loops.len(), strategy.traces.len()),
        ));
    }
    check_traces(game, strategy, Some(loops))
}

fn check_traces(game: &Game, strategy: &CounterStrategy, loops: Option<&[Option<usize>]>) -> Result<usize, Rejection> {
    let letters = tree_shape(game, strategy)?;
    let mut discharged = 1;
    // Sets, not lists: a tree of a few thousand leaves would make the two inclusions
    // below quadratic (seconds on Cinderella's losing trees).
    let paths: BTreeSet<Vec<usize>> = paths(strategy).into_iter().collect();
    let traced: BTreeSet<&[usize]> = strategy.traces.iter().map(|trace| trace.nodes.as_slice()).collect();
    for (index, trace) in strategy.traces.iter().enumerate() {
        if !paths.contains(&trace.nodes) {
            return Err(Rejection::failed(
                Obligation::PathsCovered,
                format!("trace {index} does not follow a path of the tree from the root to a leaf"),
            ));
        }
    }
    for path in &paths {
        if !traced.contains(path.as_slice()) {
            return Err(Rejection::failed(
                Obligation::PathsCovered,
                format!("the path {} has no trace", path.iter().map(usize::to_string).collect::<Vec<_>>().join(" → ")),
            ));
        }
    }
    discharged += 1;

    // The states of every trace, resolved against the game's variables.
    let mut runs: Vec<Vec<(Vec<Value>, Player)>> = Vec::new();
    for (index, trace) in strategy.traces.iter().enumerate() {
        let obligation = Obligation::TraceStates { trace: index };
        if trace.states.len() != trace.nodes.len() {
            return Err(Rejection::failed(
                obligation,
                format!("it has {} states for {} nodes", trace.states.len(), trace.nodes.len()),
            ));
        }
        let mut run = Vec::new();
        for (position, (state, node)) in trace.states.iter().zip(&trace.nodes).enumerate() {
            let values = values_of(game, state).map_err(|detail| {
                Rejection::failed(obligation.clone(), format!("the state at position {position}: {detail}"))
            })?;
            if state.turn != strategy.nodes[*node].turn {
                return Err(Rejection::failed(
                    obligation,
                    format!(
                        "the state at position {position} has turn {}, node {node} {}",
                        state.turn, strategy.nodes[*node].turn
                    ),
                ));
            }
            run.push((values, Player::from(state.turn)));
        }
        discharged += 1;
        runs.push(run);
    }

    let init = Formula::and([game.init.clone(), game.invariant(Time::Current)]);
    let unsafe_states = game.unsafe_states();
    let system_transitions: Vec<Formula> =
        (0..game.alphabet.len()).map(|letter| game.system_transition(letter)).collect();
    let environment_transition = game.environment_transition();
    for (index, (trace, run)) in strategy.traces.iter().zip(&runs).enumerate() {
        let (first, turn) = &run[0];
        if !eval_formula(&init, &Valuation::current(first, *turn)) {
            return Err(Rejection::failed(Obligation::TraceInitial { trace: index }, "its first state is not initial"));
        }
        for step in 0..run.len().saturating_sub(1) {
            let (from, from_turn) = &run[step];
            let (to, to_turn) = &run[step + 1];
            let obligation = Obligation::TraceStep { trace: index, step };
            let transition = match (from_turn, letters.get(&(trace.nodes[step], trace.nodes[step + 1]))) {
                (Player::System, Some(Some(letter))) => &system_transitions[*letter],
                (Player::Environment, Some(None)) => &environment_transition,
                _ => return Err(Rejection::failed(obligation, "the edge's letter does not fit the node's turn")),
            };
            if from_turn == to_turn {
                return Err(Rejection::failed(obligation, "the turn does not pass to the other player"));
            }
            if !eval_formula(transition, &Valuation::new(from, to, *from_turn)) {
                return Err(Rejection::failed(
                    obligation,
                    format!(
                        "no move of the game leads from {} to {}",
                        describe(game, from, *from_turn),
                        describe(game, to, *to_turn)
                    ),
                ));
            }
            discharged += 1;
        }
        let (last, turn) = &run[run.len() - 1];
        if let Some(position) = loops.and_then(|loops| loops.get(index).copied().flatten()) {
            if position + 1 >= run.len() || run[position] != run[run.len() - 1] {
                return Err(Rejection::failed(
                    Obligation::LoopRepeats { trace: index },
                    format!("its last state {} is not its state at position {position}", describe(game, last, *turn)),
                ));
            }
            let goal = game
                .reach_goal()
                .ok_or_else(|| Rejection::failed(Obligation::WellFormed, "the model has no reach goal"))?;
            if let Some((values, turn)) =
                run.iter().find(|(values, turn)| eval_formula(goal, &Valuation::current(values, *turn)))
            {
                return Err(Rejection::failed(
                    Obligation::LoopAvoidsGoal { trace: index },
                    format!("its state {} is in the goal", describe(game, values, *turn)),
                ));
            }
            discharged += 2;
            continue;
        }
        let valuation = Valuation::current(last, *turn);
        let stuck = *turn == Player::System && game.system_guards.iter().all(|guard| !eval_formula(guard, &valuation));
        if !eval_formula(&unsafe_states, &valuation) && !stuck {
            return Err(Rejection::failed(
                Obligation::TraceLost { trace: index },
                format!("its last state {} is safe and not stuck", describe(game, last, *turn)),
            ));
        }
        discharged += 2;
    }

    // A node a loop returns to has one state, whichever trace passes it.
    if let Some(loops) = loops {
        let targets: BTreeSet<usize> = strategy
            .traces
            .iter()
            .zip(loops)
            .filter_map(|(trace, position)| position.and_then(|position| trace.nodes.get(position).copied()))
            .collect();
        let mut states: BTreeMap<usize, (usize, &(Vec<Value>, Player))> = BTreeMap::new();
        for (index, (trace, run)) in strategy.traces.iter().zip(&runs).enumerate() {
            for (node, state) in trace.nodes.iter().zip(run).filter(|(node, _)| targets.contains(node)) {
                match states.get(node) {
                    Some((other, first)) if *first != state => {
                        return Err(Rejection::failed(
                            Obligation::LoopTargetShared { node: *node },
                            format!(
                                "trace {other} has {} there and trace {index} {}",
                                describe(game, &first.0, first.1),
                                describe(game, &state.0, state.1)
                            ),
                        ));
                    }
                    Some(_) => {}
                    None => {
                        states.insert(*node, (index, state));
                    }
                }
            }
        }
        discharged += targets.len();
    }

    // Every allowed letter is branched, and traces through a node look alike there.
    let mut seen: BTreeMap<usize, (usize, Observation)> = BTreeMap::new();
    for (index, (trace, run)) in strategy.traces.iter().zip(&runs).enumerate() {
        for (position, node) in trace.nodes.iter().enumerate() {
            let (values, turn) = &run[position];
            let valuation = Valuation::current(values, *turn);
            let is_leaf = strategy.nodes[*node].children.is_empty();
            if *turn == Player::System && !is_leaf {
                for (letter, guard) in game.system_guards.iter().enumerate() {
                    let branched = strategy.nodes[*node]
                        .children
                        .iter()
                        .any(|child| child.letter.as_deref().and_then(|name| letter_index(game, name)) == Some(letter));
                    if eval_formula(guard, &valuation) && !branched {
                        return Err(Rejection::failed(
                            Obligation::AllLettersBranched { node: *node },
                            format!(
                                "the letter {} is allowed there (trace {index}) but has no child",
                                game.letter_name(&game.alphabet[letter])
                            ),
                        ));
                    }
                }
            }
            let observation = observe(game, values, *turn);
            match seen.get(node) {
                Some((other, previous)) if *previous != observation => {
                    return Err(Rejection::failed(
                        Obligation::ObservationsAgree { node: *node },
                        format!(
                            "trace {other} shows {} and trace {index} shows {}",
                            previous.describe(game),
                            observation.describe(game)
                        ),
                    ));
                }
                Some(_) => {}
                None => {
                    seen.insert(*node, (index, observation));
                }
            }
        }
    }
    Ok(discharged + seen.len() * 2)
}

/// One query per trace, for a second solver: the trace's states pinned to their
/// values, the first initial, each step a move of the game, the last unsafe or stuck.
/// The tree's shape and the observations are checked by [`check`] alone.
pub fn queries(game: &Game, strategy: &CounterStrategy) -> Result<Vec<Query>, Rejection> {
    let letters = tree_shape(game, strategy)?;
    let mut out = Vec::new();
    for (index, trace) in strategy.traces.iter().enumerate() {
        let mut parts = Vec::new();
        for (position, state) in trace.states.iter().enumerate() {
            let copy = position as u32;
            let values = values_of(game, state).map_err(|detail| {
                Rejection::failed(Obligation::TraceStates { trace: index }, format!("position {position}: {detail}"))
            })?;
            parts.push((crate::ir::rewrite::pin_state(game, &values), copy, copy));
            parts.push((Formula::Turn(Player::from(state.turn)), copy, copy));
            if position == 0 {
                parts.push((game.init.clone(), copy, copy));
            }
            if let (Some(node), Some(next)) = (trace.nodes.get(position), trace.nodes.get(position + 1)) {
                let transition = match letters.get(&(*node, *next)) {
                    Some(Some(letter)) => game.system_transition(*letter),
                    _ => game.environment_transition(),
                };
                parts.push((transition, copy, copy + 1));
            }
        }
        let last = trace.states.len().saturating_sub(1) as u32;
        let stuck = Formula::and(
            std::iter::once(Formula::Turn(Player::System))
                .chain(game.system_guards.iter().map(|guard| guard.clone().negate())),
        );
        parts.push((Formula::or([game.unsafe_states(), stuck]), last, last));
        out.push(Query { obligation: Obligation::TraceLost { trace: index }, parts, expect: Expect::Sat, keys: None });
    }
    Ok(out)
}

/// Checks that the nodes form a tree rooted at 0, with one child at environment nodes
/// and distinct letters at system nodes; returns the letter of every edge.
fn tree_shape(game: &Game, strategy: &CounterStrategy) -> Result<BTreeMap<(usize, usize), Option<usize>>, Rejection> {
    let fail = |detail: String| Rejection::failed(Obligation::TreeShape, detail);
    if strategy.nodes.is_empty() {
        return Err(fail("the tree has no node".to_string()));
    }
    let mut parents = vec![0usize; strategy.nodes.len()];
    let mut letters = BTreeMap::new();
    for (index, node) in strategy.nodes.iter().enumerate() {
        if node.id != index {
            return Err(fail(format!("node {index} is written with id {}", node.id)));
        }
        if node.turn == Turn::Environment && node.children.len() > 1 {
            return Err(fail(format!("environment node {index} has {} children", node.children.len())));
        }
        let mut used = Vec::new();
        for child in &node.children {
            if child.node >= strategy.nodes.len() || child.node == 0 {
                return Err(fail(format!("node {index} has a child {} that is not a node below the root", child.node)));
            }
            parents[child.node] += 1;
            let letter = match (node.turn, &child.letter) {
                (Turn::System, Some(name)) => {
                    Some(letter_index(game, name).ok_or_else(|| fail(format!("the letter `{name}` of node {index}")))?)
                }
                (Turn::Environment, None) => None,
                (Turn::System, None) => return Err(fail(format!("an edge from system node {index} has no letter"))),
                (Turn::Environment, Some(_)) => {
                    return Err(fail(format!("an edge from environment node {index} has a letter")))
                }
            };
            if letter.is_some() && used.contains(&letter) {
                return Err(fail(format!("system node {index} has two children for one letter")));
            }
            used.push(letter);
            letters.insert((index, child.node), letter);
        }
    }
    if let Some(node) = (1..strategy.nodes.len()).find(|node| parents[*node] != 1) {
        return Err(fail(format!("node {node} has {} parents", parents[node])));
    }
    // One parent each and the root none: the nodes reachable from the root form a
    // tree; a node that is not reachable would sit on a cycle.
    let reachable = paths(strategy).iter().flatten().copied().collect::<std::collections::BTreeSet<_>>();
    if reachable.len() != strategy.nodes.len() {
        return Err(fail("some nodes are not below the root".to_string()));
    }
    Ok(letters)
}

/// Every path from the root to a leaf, children in order. Only called on a shape where
/// every node but the root has one parent, so it terminates (cycles not through the
/// root are never entered).
fn paths(strategy: &CounterStrategy) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut stack = vec![vec![0usize]];
    let limit = strategy.nodes.len();
    while let Some(path) = stack.pop() {
        let Some(&last) = path.last() else { continue };
        let Some(node) = strategy.nodes.get(last) else { continue };
        if node.children.is_empty() || path.len() > limit {
            out.push(path);
            continue;
        }
        for child in node.children.iter().rev() {
            let mut longer = path.clone();
            longer.push(child.node);
            stack.push(longer);
        }
    }
    out
}

/// The values of a written state, in variable order, checked against the types.
fn values_of(game: &Game, state: &ConcreteState) -> Result<Vec<Value>, String> {
    if let Some(name) = state.values.keys().find(|name| game.var_named(name).is_none()) {
        return Err(format!("`{name}` is not a variable of the model"));
    }
    game.variables
        .iter()
        .map(|var| {
            let text = state.values.get(&var.name).ok_or_else(|| format!("`{}` has no value", var.name))?;
            let value = match var.sort {
                Sort::Bool => match text.as_str() {
                    "true" => Value::Bool(true),
                    "false" => Value::Bool(false),
                    _ => return Err(format!("`{}` is a bool, not `{text}`", var.name)),
                },
                Sort::Enum(id) => Value::Enum(
                    game.enums[id.0]
                        .values
                        .iter()
                        .position(|value| value == text)
                        .ok_or_else(|| format!("`{text}` is not a value of `{}`", game.enums[id.0].name))?,
                ),
                Sort::Int | Sort::Real => {
                    let number = parse_number(text).ok_or_else(|| format!("`{text}` is not a number"))?;
                    if var.sort == Sort::Int && !number.is_integer() {
                        return Err(format!("`{}` is an int, not `{text}`", var.name));
                    }
                    if let Some((lo, hi)) = &var.range {
                        if number < *lo || number > *hi {
                            return Err(format!("`{}` = {text} is outside its range", var.name));
                        }
                    }
                    Value::Num(number)
                }
            };
            Ok(value)
        })
        .collect()
}

/// A number as psg writes values: `3`, `-1.5`, `-7/3`.
pub fn parse_number(text: &str) -> Option<Rational> {
    let text = text.trim();
    let (negative, magnitude) = match text.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, text),
    };
    if magnitude.is_empty() || !magnitude.chars().all(|c| c.is_ascii_digit() || c == '.' || c == '/') {
        return None;
    }
    let value = match magnitude.split_once('/') {
        Some((numer, denom)) => numer.parse::<Rational>().ok()?.div(&denom.parse::<Rational>().ok()?)?,
        None => magnitude.parse::<Rational>().ok()?,
    };
    Some(if negative { value.neg() } else { value })
}

/// What the system observes of a concrete state: the turn, the outputs, which sensors
/// report and what they read (predicate sensors by name). Compared as values, printed
/// only for a rejection.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Observation<'g> {
    turn: Player,
    entries: Vec<(&'g crate::ir::Variable, Reading)>,
    predicate_sensors: Vec<(&'g str, Option<bool>)>,
}

/// What one input's sensor, or one output, shows.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Reading {
    Value(Value),
    NotObserved,
}

impl Observation<'_> {
    fn describe(&self, game: &Game) -> String {
        let mut parts = vec![format!("turn = {}", Turn::from(self.turn))];
        for (variable, reading) in &self.entries {
            let shown = match reading {
                Reading::Value(value) => super::controller::show(game, variable, value),
                Reading::NotObserved => "(not observed)".to_string(),
            };
            parts.push(format!("{} = {shown}", variable.name));
        }
        for (name, reading) in &self.predicate_sensors {
            let shown = reading.map_or_else(|| "(no reading)".to_string(), |value| value.to_string());
            parts.push(format!("sensor {name} = {shown}"));
        }
        parts.join(", ")
    }
}

fn observe<'g>(game: &'g Game, values: &[Value], turn: Player) -> Observation<'g> {
    let valuation = Valuation::current(values, turn);
    let mut entries = Vec::new();
    for var in game.outputs() {
        entries.push((game.var(var), Reading::Value(values[var.0].clone())));
    }
    for sensor in &game.sensors {
        let reading = if eval_formula(&sensor.condition, &valuation) {
            Reading::Value(values[sensor.var.0].clone())
        } else {
            Reading::NotObserved
        };
        entries.push((game.var(sensor.var), reading));
    }
    let predicate_sensors = game
        .predicate_sensors
        .iter()
        .map(|sensor| {
            let reading =
                eval_formula(&sensor.condition, &valuation).then(|| eval_formula(&sensor.predicate, &valuation));
            (sensor.name.as_str(), reading)
        })
        .collect();
    Observation { turn, entries, predicate_sensors }
}

fn describe(game: &Game, values: &[Value], turn: Player) -> String {
    let mut parts: Vec<String> = game
        .variables
        .iter()
        .zip(values)
        .map(|(var, value)| format!("{} = {}", var.name, super::controller::show(game, var, value)))
        .collect();
    parts.push(format!("turn = {}", Turn::from(turn)));
    parts.join(", ")
}
