//! Text, DOT and JSON views of the engine's artefacts for the REPL: predicates and
//! their origins, knowledge sets as formulas, the abstract game, the counterexample
//! tree, the controller. Everything here is a pure function of its arguments.

use std::collections::BTreeSet;
use std::fmt::Write as _;

use serde_json::json;

use crate::abstraction::{AbstractGame, KnowledgeSet, Origin, Predicates};
use crate::engine::{Engine, Iteration, Verdict};
use crate::game::{CounterexampleTree, LeafKind, Solution, Winner};
use crate::ir::eval::Value;
use crate::ir::{Formula, Game, Player, Role, VarId};
use crate::refine::{RefinementKind, Witness};

/// Whether reports include times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timings {
    Show,
    Hide,
}

/// Formulas longer than this are cut in one-line views.
const LINE_FORMULA: usize = 120;

pub fn origin_text(origin: &Origin) -> String {
    match origin {
        Origin::Initial => "initial".to_string(),
        Origin::Precondition { iteration, node } => format!("precondition at iteration {iteration} node {node}"),
        Origin::Interpolant { iteration, node } => format!("interpolant at iteration {iteration} node {node}"),
        Origin::User => "added by hand".to_string(),
    }
}

pub fn player_name(player: Player) -> &'static str {
    match player {
        Player::System => "system",
        Player::Environment => "environment",
    }
}

pub fn winner_name(winner: Winner) -> &'static str {
    match winner {
        Winner::System => "system",
        Winner::Environment => "environment",
    }
}

/// A formula cut to one line of reasonable length.
pub fn short(text: String) -> String {
    if text.chars().count() <= LINE_FORMULA {
        text
    } else {
        let cut: String = text.chars().take(LINE_FORMULA).collect();
        format!("{cut} …")
    }
}

/// How an input is observed: `always`, `never`, or `when φ`.
pub enum Visibility {
    Always,
    Never,
    When(String),
}

pub fn visibility(game: &Game, var: VarId) -> Visibility {
    match game.sensors.iter().find(|sensor| sensor.var == var).map(|sensor| &sensor.condition) {
        None | Some(Formula::Const(false)) => Visibility::Never,
        Some(Formula::Const(true)) => Visibility::Always,
        Some(condition) => Visibility::When(game.show(condition).to_string()),
    }
}

/// The inputs a predicate reads that are not always observed.
pub fn hidden_inputs(game: &Game, vars: &[VarId]) -> Vec<VarId> {
    vars.iter()
        .copied()
        .filter(|var| game.var(*var).role == Role::Input && !matches!(visibility(game, *var), Visibility::Always))
        .collect()
}

/// `observable`, `hidden` or `observable when …` for a predicate.
pub fn predicate_visibility(game: &Game, vars: &[VarId]) -> String {
    let hidden = hidden_inputs(game, vars);
    if hidden.is_empty() {
        return "observable".to_string();
    }
    if hidden.iter().any(|var| matches!(visibility(game, *var), Visibility::Never)) {
        return "hidden".to_string();
    }
    let conditions: Vec<String> = hidden
        .iter()
        .filter_map(|var| match visibility(game, *var) {
            Visibility::When(text) => Some(text),
            _ => None,
        })
        .collect();
    format!("observable when {}", conditions.join(" and "))
}

/// `[s^a]` over the predicates the set was built with (the first `bits.len()`; later
/// iterations append predicates, so the engine's list may be longer).
pub fn knowledge_formula(predicates: &Predicates, set: &KnowledgeSet) -> Formula {
    Formula::or(set.vectors.iter().map(|bits| {
        Formula::and(predicates.list.iter().take(bits.len()).enumerate().map(|(index, predicate)| {
            if bits.get(index) {
                predicate.formula.clone()
            } else {
                predicate.formula.clone().negate()
            }
        }))
    }))
}

/// A knowledge set as a formula: the literals all its vectors share, then the
/// disjunction of what remains of each vector.
pub fn set_formula(predicates: &Predicates, set: &KnowledgeSet) -> Formula {
    let literal = |index: usize, value: bool| {
        let formula = predicates.list[index].formula.clone();
        if value {
            formula
        } else {
            formula.negate()
        }
    };
    let Some(first) = set.vectors.first() else { return Formula::Const(false) };
    let common: Vec<usize> =
        (0..first.len()).filter(|index| set.vectors.iter().all(|bits| bits.get(*index) == first.get(*index))).collect();
    let shared = Formula::and(common.iter().map(|index| literal(*index, first.get(*index))));
    let rest = Formula::or(set.vectors.iter().map(|bits| {
        Formula::and(
            (0..bits.len()).filter(|index| !common.contains(index)).map(|index| literal(index, bits.get(index))),
        )
    }));
    Formula::and([shared, rest])
}

pub fn letter_text(game: &Game, letter: Option<usize>) -> String {
    letter.map_or("ε".to_string(), |letter| game.letter_name(&game.alphabet[letter]))
}

pub fn value_text(game: &Game, var: usize, value: &Value) -> String {
    match value {
        Value::Bool(b) => b.to_string(),
        Value::Num(n) => n.to_string(),
        Value::Enum(index) => match game.variables[var].sort {
            crate::ir::Sort::Enum(id) => game.enums[id.0].values.get(*index).cloned().unwrap_or_default(),
            _ => index.to_string(),
        },
    }
}

pub fn values_text(game: &Game, values: &[Value]) -> String {
    let parts: Vec<String> = values
        .iter()
        .enumerate()
        .map(|(var, value)| format!("{} = {}", game.variables[var].name, value_text(game, var, value)))
        .collect();
    parts.join(", ")
}

/// The report of one iteration, as `:step` prints it.
pub fn iteration_text(engine: &Engine, iteration: &Iteration, timings: Timings) -> String {
    let mut out = format!(
        "iteration {}: {} predicates, {} abstract states, {} edges, winner {}",
        iteration.index,
        iteration.predicate_count,
        iteration.abstract_states,
        iteration.abstract_edges,
        iteration.winner.map_or("-", winner_name),
    );
    if let Some(size) = iteration.tree_size {
        let _ = write!(out, ", counterexample tree of {size} node{}", if size == 1 { "" } else { "s" });
    }
    if timings == Timings::Show {
        let costs = &iteration.costs;
        let seconds = costs.abstraction.seconds
            + costs.solving.seconds
            + costs.analysis.seconds
            + costs.refinement.seconds
            + costs.verification.seconds;
        let _ = write!(out, ", {seconds:.3} s");
    }
    out.push('\n');
    if let Some(kind) = &iteration.refinement {
        let kind = match kind {
            RefinementKind::Precondition => "preconditions (a trace is infeasible)",
            RefinementKind::Interpolant => "an interpolant (the traces are feasible but not together)",
        };
        let _ = writeln!(out, "  refined with {kind}");
    }
    for line in &iteration.explanation {
        let _ = writeln!(out, "  {line}");
    }
    for index in &iteration.added {
        if let Some(predicate) = engine.predicates.list.get(*index) {
            let _ = writeln!(
                out,
                "  + {}. {}   ({})",
                index + 1,
                engine.game.show(&predicate.formula),
                origin_text(&predicate.origin)
            );
        }
    }
    if let Some(verdict) = &iteration.verdict {
        out.push_str(&verdict_text(&engine.game, verdict));
    }
    out
}

pub fn verdict_text(game: &Game, verdict: &Verdict) -> String {
    match verdict {
        Verdict::Realizable => "verdict: realizable (controller checked independently)\n".to_string(),
        Verdict::Unrealizable(witness) => {
            let mut out = "verdict: unrealizable with these sensors (counterexample replayed)\n".to_string();
            out.push_str(&witness_text(game, witness));
            out
        }
        Verdict::Inconclusive(reason) => format!("verdict: inconclusive: {reason}\n"),
    }
}

pub fn witness_text(game: &Game, witness: &Witness) -> String {
    let mut out = String::new();
    for (index, trace) in witness.traces.iter().enumerate() {
        let _ = writeln!(out, "  trace {}:", index + 1);
        for state in trace {
            let _ = writeln!(
                out,
                "    node {:>3} ({}): {}",
                state.node,
                player_name(state.turn),
                values_text(game, &state.values)
            );
        }
    }
    out
}

/// `:tree`: the counterexample tree, indented, folded below `depth`.
pub fn tree_text(
    game: &Game,
    predicates: &Predicates,
    abstract_game: &AbstractGame,
    tree: &CounterexampleTree,
    depth: usize,
) -> String {
    let mut out = String::new();
    let mut folded = 0usize;
    let mut stack = vec![(0usize, 0usize)];
    while let Some((node, level)) = stack.pop() {
        let Some(tree_node) = tree.nodes.get(node) else { continue };
        if level > depth {
            folded += 1;
            stack.extend(tree_node.children.iter().rev().map(|child| (*child, level + 1)));
            continue;
        }
        let Some(set) = abstract_game.sets.get(tree_node.set) else { continue };
        let edge = if tree_node.parent.is_some() {
            format!("{} → ", letter_text(game, tree_node.letter))
        } else {
            String::new()
        };
        let leaf = match tree_node.leaf {
            Some(LeafKind::Unsafe) => "  UNSAFE",
            Some(LeafKind::NoMove) => "  NO MOVE",
            None => "",
        };
        let _ = writeln!(
            out,
            "{}{edge}n{node} {} set {}: {}{leaf}",
            "  ".repeat(level),
            player_name(set.player),
            tree_node.set,
            short(game.show(&set_formula(predicates, set)).to_string()),
        );
        stack.extend(tree_node.children.iter().rev().map(|child| (*child, level + 1)));
    }
    if folded > 0 {
        let _ = writeln!(
            out,
            "… {folded} node{} below depth {depth} folded; :tree N shows more",
            if folded == 1 { "" } else { "s" }
        );
    }
    out
}

/// The sets the controller can reach from the initial sets.
pub fn reachable(abstract_game: &AbstractGame, solution: &Solution) -> BTreeSet<usize> {
    let mut reached = BTreeSet::new();
    let mut stack = abstract_game.initial.clone();
    while let Some(id) = stack.pop() {
        if !reached.insert(id) {
            continue;
        }
        match abstract_game.sets[id].player {
            Player::System => {
                if let Some(choice) = solution.strategy[id] {
                    stack.extend(abstract_game.moves[id][choice].successors.iter().copied());
                }
            }
            Player::Environment => {
                stack.extend(abstract_game.moves[id].iter().flat_map(|m| m.successors.iter().copied()))
            }
        }
    }
    reached
}

fn dot_string(text: &str) -> String {
    let mut out = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            other => out.push(other),
        }
    }
    out.push('"');
    out
}

/// The abstract game as DOT: boxes for system sets, ellipses for the environment,
/// unsafe sets red, initial sets doubled, the controller's choices bold.
pub fn game_dot(game: &Game, abstract_game: &AbstractGame, solution: Option<&Solution>) -> String {
    let mut out = String::from("digraph game {\n  node [fontname=\"monospace\"];\n");
    for (id, set) in abstract_game.sets.iter().enumerate() {
        let mut label = format!("{id} ({})", player_name(set.player));
        for bits in &set.vectors {
            label.push('\n');
            label.push_str(&bits.to_text());
        }
        let shape = if set.player == Player::System { "box" } else { "ellipse" };
        let mut attributes = format!("label={}, shape={shape}", dot_string(&label));
        if abstract_game.unsafe_sets[id] {
            attributes.push_str(", color=red");
        }
        if abstract_game.initial.contains(&id) {
            attributes.push_str(", peripheries=2");
        }
        let _ = writeln!(out, "  s{id} [{attributes}];");
    }
    for (id, moves) in abstract_game.moves.iter().enumerate() {
        let chosen = solution.and_then(|s| s.strategy.get(id).copied().flatten());
        for (index, abstract_move) in moves.iter().enumerate() {
            let bold = if chosen == Some(index) { ", style=bold" } else { "" };
            for successor in &abstract_move.successors {
                let label = dot_string(&letter_text(game, abstract_move.letter));
                let _ = writeln!(out, "  s{id} -> s{successor} [label={label}{bold}];");
            }
        }
    }
    out.push_str("}\n");
    out
}

/// The counterexample tree as DOT.
pub fn tree_dot(game: &Game, abstract_game: &AbstractGame, tree: &CounterexampleTree) -> String {
    let mut out = String::from("digraph tree {\n  node [fontname=\"monospace\"];\n");
    for (id, node) in tree.nodes.iter().enumerate() {
        let player = abstract_game.sets.get(node.set).map_or(Player::System, |set| set.player);
        let mut label = format!("n{id}: set {}", node.set);
        let mut attributes = String::new();
        if let Some(kind) = node.leaf {
            label.push_str(if kind == LeafKind::Unsafe { "\nunsafe" } else { "\nno move" });
            attributes.push_str(", color=red");
        }
        let shape = if player == Player::System { "box" } else { "ellipse" };
        let _ = writeln!(out, "  n{id} [label={}, shape={shape}{attributes}];", dot_string(&label));
    }
    for (id, node) in tree.nodes.iter().enumerate() {
        for child in &node.children {
            let label = dot_string(&letter_text(game, tree.nodes[*child].letter));
            let _ = writeln!(out, "  n{id} -> n{child} [label={label}];");
        }
    }
    out.push_str("}\n");
    out
}

/// The controller as JSON: the predicates, the initial sets, and for every reachable
/// set its vectors, formula, and the chosen letter (system) or successors.
pub fn strategy_json(
    game: &Game,
    predicates: &Predicates,
    abstract_game: &AbstractGame,
    solution: &Solution,
) -> String {
    let sets: Vec<serde_json::Value> = reachable(abstract_game, solution)
        .into_iter()
        .map(|id| {
            let set = &abstract_game.sets[id];
            let (letter, successors) = match set.player {
                Player::System => {
                    let chosen = solution.strategy[id].map(|choice| &abstract_game.moves[id][choice]);
                    (
                        chosen.map(|m| letter_text(game, m.letter)),
                        chosen.map(|m| m.successors.clone()).unwrap_or_default(),
                    )
                }
                Player::Environment => {
                    (None, abstract_game.moves[id].iter().flat_map(|m| m.successors.iter().copied()).collect())
                }
            };
            json!({
                "id": id,
                "player": player_name(set.player),
                "vectors": set.vectors.iter().map(|bits| bits.to_text()).collect::<Vec<_>>(),
                "formula": game.show(&set_formula(predicates, set)).to_string(),
                "letter": letter,
                "successors": successors,
            })
        })
        .collect();
    let document = json!({
        "game": game.name,
        "predicates": predicates.list.iter().map(|p| game.show(&p.formula).to_string()).collect::<Vec<_>>(),
        "initial": abstract_game.initial,
        "sets": sets,
    });
    serde_json::to_string_pretty(&document).unwrap_or_default() + "\n"
}
