//! Exporting the engine's artefacts for people and tools: the abstract game and the
//! counterexample tree as Graphviz DOT, the controller as JSON, and a knowledge set as
//! a short formula. Used by `psg solve` and the REPL alike.

use std::fmt::Write as _;

use serde_json::json;

use crate::abstraction::{AbstractGame, BitVector, Interpretation, KnowledgeSet, Predicates};
use crate::game::{CounterexampleTree, LeafKind, Solution};
use crate::ir::{Game, Player};

/// A knowledge-set formula longer than this is left out of the controller's JSON.
const SMALL_FORMULA: usize = 240;

/// At most this many bit vectors are written into a node label of `game.dot`.
const DOT_VECTORS: usize = 8;

/// `system` or `environment`.
pub fn player_name(player: Player) -> &'static str {
    match player {
        Player::System => "system",
        Player::Environment => "environment",
    }
}

/// A string as a double-quoted DOT identifier.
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

/// `game.dot`: one node per knowledge set (boxes for the system, ellipses for the
/// environment, unsafe sets red, initial sets doubled, sets whose moves were not built
/// dashed), edges labelled with the letter;
/// the controller's chosen moves are bold when the system wins.
pub fn game_dot(game: &Game, abstract_game: &AbstractGame, solution: Option<&Solution>) -> String {
    let mut out = String::from("digraph game {\n  node [fontname=\"monospace\"];\n");
    for (id, set) in abstract_game.sets.iter().enumerate() {
        let mut label = format!("{id} ({})", player_name(set.player));
        for bits in set.vectors.iter().take(DOT_VECTORS) {
            label.push('\n');
            label.push_str(&bits.to_text());
        }
        if set.vectors.len() > DOT_VECTORS {
            let _ = write!(label, "\n… {} more", set.vectors.len() - DOT_VECTORS);
        }
        let shape = match set.player {
            Player::System => "box",
            Player::Environment => "ellipse",
        };
        let mut attributes = format!("label={}, shape={shape}", dot_string(&label));
        if abstract_game.unsafe_sets[id] {
            attributes.push_str(", color=red, fontcolor=red");
        }
        if abstract_game.initial.contains(&id) {
            attributes.push_str(", peripheries=2");
        }
        if !abstract_game.explored[id] {
            attributes.push_str(", style=dashed");
        }
        let _ = writeln!(out, "  s{id} [{attributes}];");
    }
    for (id, moves) in abstract_game.moves.iter().enumerate() {
        let chosen = solution.and_then(|s| s.strategy[id]);
        for (index, abstract_move) in moves.iter().enumerate() {
            let label =
                abstract_move.letter.map_or("ε".to_string(), |letter| game.letter_name(&game.alphabet[letter]));
            let bold = if chosen == Some(index) { ", style=bold" } else { "" };
            for successor in &abstract_move.successors {
                let _ = writeln!(out, "  s{id} -> s{successor} [label={}{bold}];", dot_string(&label));
            }
        }
    }
    out.push_str("}\n");
    out
}

/// `tree.dot`: the counterexample tree; each node shows its id and knowledge set, leaves
/// their kind; edges carry the letter (σ) or ε for environment moves.
pub fn tree_dot(game: &Game, abstract_game: &AbstractGame, tree: &CounterexampleTree) -> String {
    let mut out = String::from("digraph tree {\n  node [fontname=\"monospace\"];\n");
    for (id, node) in tree.nodes.iter().enumerate() {
        let player = abstract_game.sets.get(node.set).map_or(Player::System, |set| set.player);
        let mut label = format!("n{id}: set {}", node.set);
        let mut attributes = String::new();
        match node.leaf {
            Some(LeafKind::Unsafe) => {
                label.push_str("\nunsafe");
                attributes.push_str(", color=red, fontcolor=red");
            }
            Some(LeafKind::NoMove) => {
                label.push_str("\nno move");
                attributes.push_str(", color=red, fontcolor=red");
            }
            Some(LeafKind::Loop(ancestor)) => {
                label.push_str(&format!("\nloop to n{ancestor}"));
                attributes.push_str(", color=orange, fontcolor=orange");
            }
            None => {}
        }
        let shape = match player {
            Player::System => "box",
            Player::Environment => "ellipse",
        };
        let _ = writeln!(out, "  n{id} [label={}, shape={shape}{attributes}];", dot_string(&label));
    }
    for (id, node) in tree.nodes.iter().enumerate() {
        for child in &node.children {
            let label =
                tree.nodes[*child].letter.map_or("ε".to_string(), |letter| game.letter_name(&game.alphabet[letter]));
            let _ = writeln!(out, "  n{id} -> n{child} [label={}];", dot_string(&label));
        }
    }
    out.push_str("}\n");
    out
}

/// What the controller observes on entering a knowledge set: each visible predicate
/// and its value. With the interpretation, the visible predicates are those the sensor
/// model shows; without it (it could not be built), the predicates equal across the set.
fn observation_json(
    game: &Game,
    predicates: &Predicates,
    interpretation: Option<&Interpretation>,
    set: &KnowledgeSet,
) -> serde_json::Value {
    let mut out = serde_json::Map::new();
    let Some(first) = set.vectors.first() else { return json!(out) };
    let observation = interpretation.map(|interpretation| interpretation.observation(game, predicates, first));
    for (index, predicate) in predicates.list.iter().enumerate() {
        let equal = set.vectors.iter().all(|bits| bits.get(index) == first.get(index));
        let visible = observation.as_ref().is_none_or(|o| o.visible.get(index));
        if equal && visible {
            out.insert(game.show(&predicate.formula).to_string(), json!(first.get(index)));
        }
    }
    json!(out)
}

/// The controller, as `psg solve --strategy` and the REPL's `:export strategy` write it:
/// the sets it can reach, the letter it plays in each system set, and
/// how it tracks the environment's moves by observation.
pub fn controller_json(
    game: &Game,
    predicates: &Predicates,
    abstract_game: &AbstractGame,
    solution: &Solution,
) -> serde_json::Value {
    let interpretation = Interpretation::new(game, predicates).ok();
    let successor = |id: usize| {
        json!({
            "set": id,
            "observation": observation_json(game, predicates, interpretation.as_ref(), &abstract_game.sets[id]),
        })
    };
    let sets: Vec<serde_json::Value> = crate::game::controller_region(abstract_game, solution)
        .into_iter()
        .map(|id| {
            let set = &abstract_game.sets[id];
            let formula = game.show(&crate::abstraction::knowledge_formula(predicates, set)).to_string();
            let mut entry = serde_json::Map::new();
            entry.insert("id".to_string(), json!(id));
            entry.insert("player".to_string(), json!(player_name(set.player)));
            entry.insert("vectors".to_string(), json!(set.vectors.iter().map(BitVector::to_text).collect::<Vec<_>>()));
            entry.insert(
                "formula".to_string(),
                if formula.chars().count() <= SMALL_FORMULA { json!(formula) } else { serde_json::Value::Null },
            );
            match set.player {
                Player::System => {
                    let chosen = solution.strategy[id].map(|choice| &abstract_game.moves[id][choice]);
                    let letter = chosen.and_then(|m| m.letter).map(|letter| game.letter_name(&game.alphabet[letter]));
                    let successors: Vec<usize> = chosen.map(|m| m.successors.clone()).unwrap_or_default();
                    entry.insert("letter".to_string(), json!(letter));
                    entry.insert(
                        "successor".to_string(),
                        if successors.len() == 1 { json!(successors[0]) } else { serde_json::Value::Null },
                    );
                    entry.insert(
                        "successors".to_string(),
                        json!(successors.iter().map(|s| successor(*s)).collect::<Vec<_>>()),
                    );
                }
                Player::Environment => {
                    let successors: Vec<serde_json::Value> = abstract_game.moves[id]
                        .iter()
                        .flat_map(|m| m.successors.iter().map(|s| successor(*s)))
                        .collect();
                    entry.insert("successors".to_string(), json!(successors));
                }
            }
            serde_json::Value::Object(entry)
        })
        .collect();
    json!({
        "game": game.name,
        "predicates": predicates.list.iter().map(|p| game.show(&p.formula).to_string()).collect::<Vec<_>>(),
        "initial": abstract_game.initial,
        "sets": sets,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dot_strings_are_escaped() {
        assert_eq!(dot_string("a \"b\"\nc\\"), "\"a \\\"b\\\"\\nc\\\\\"");
    }
}
