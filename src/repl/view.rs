//! Text, DOT and JSON views of the engine's artefacts for the REPL: predicates and
//! their origins, knowledge sets as formulas, the abstract game, the counterexample
//! tree, the controller. Everything here is a pure function of its arguments.

use std::fmt::Write as _;

use crate::abstraction::{AbstractGame, Predicates};
use crate::engine::{Engine, Iteration, Verdict};
use crate::game::{CounterexampleTree, LeafKind, Winner};
use crate::ir::eval::Value;
use crate::ir::{Formula, Game, Role, VarId};
use crate::refine::{Conjunct, RefinementKind, Source, TracePart, Witness};

pub use crate::abstraction::knowledge_formula;
pub use crate::engine::export::{game_dot, player_name, tree_dot};

/// Whether reports include times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timings {
    Show,
    Hide,
}

/// Formulas longer than this are cut in one-line views.
const LINE_FORMULA: usize = 120;
/// A line of a trace formula shows this many conjuncts and counts the rest.
const LINE_CONJUNCTS: usize = 20;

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
/// One iteration as text; `dead_ends` is what a realizable verdict rests on (the
/// session's search, `engine::dead_ends::report`).
pub fn iteration_text(
    engine: &Engine,
    iteration: &Iteration,
    timings: Timings,
    dead_ends: Option<&crate::engine::dead_ends::Report>,
) -> String {
    let mut out = if engine.method == crate::engine::Method::Symbolic {
        // A round of the fixpoint has no predicates or abstract game; its size is the
        // atoms of its regions.
        format!("round {}: regions of {} atoms", iteration.index, iteration.predicate_count)
    } else {
        format!(
            "iteration {}: {} predicates, {} abstract states, {} edges, winner {}",
            iteration.index,
            iteration.predicate_count,
            iteration.abstract_states,
            iteration.abstract_edges,
            iteration.winner.map_or("-", winner_name),
        )
    };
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
            let _ =
                writeln!(out, "  + {}. {}   ({})", index + 1, engine.game.show(&predicate.formula), predicate.origin);
        }
    }
    if let Some(verdict) = &iteration.verdict {
        out.push_str(&verdict_text(engine, verdict, dead_ends));
    }
    out
}

pub fn verdict_text(
    engine: &Engine,
    verdict: &Verdict,
    dead_ends: Option<&crate::engine::dead_ends::Report>,
) -> String {
    match verdict {
        Verdict::Realizable => match dead_ends.and_then(|report| report.qualification(&engine.game)) {
            Some(qualification) => format!("verdict: realizable (controller checked independently), {qualification}\n"),
            None => "verdict: realizable (controller checked independently)\n".to_string(),
        },
        Verdict::Unrealizable(witness) => {
            let knowledge = engine.certificate.as_ref().and_then(|certificate| match &certificate.evidence {
                crate::certify::Evidence::Unrealizable { knowledge_strategy: Some(strategy), .. } => {
                    Some(strategy.sets.len())
                }
                _ => None,
            });
            let mut out = match knowledge {
                Some(sets) => format!(
                    "verdict: unrealizable with these sensors (the environment's strategy over {sets} sets of what the system can know, checked independently); one run it wins:\n"
                ),
                None if engine
                    .certificate
                    .as_ref()
                    .is_some_and(|certificate| matches!(certificate.reach, Some(crate::certify::Reach::Trap { .. }))) =>
                {
                    "verdict: unrealizable (a trap the goal is not reached from, checked independently)\n".to_string()
                }
                None if engine.certificate.as_ref().is_some_and(|certificate| {
                    matches!(
                        certificate.reach,
                        Some(crate::certify::Reach::Avoidance { .. } | crate::certify::Reach::Departure { .. })
                    )
                }) =>
                {
                    "verdict: unrealizable (the environment's sets against the goal, checked independently)\n"
                        .to_string()
                }
                None => "verdict: unrealizable with these sensors (counterexample replayed)\n".to_string(),
            };
            out.push_str(&witness_text(&engine.game, witness));
            out
        }
        Verdict::Inconclusive(reason) => format!("verdict: inconclusive: {reason}\n"),
        Verdict::Interrupted => "verdict: none, the iteration was interrupted\n".to_string(),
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
            Some(LeafKind::Unsafe) => "  UNSAFE".to_string(),
            Some(LeafKind::NoMove) => "  NO MOVE".to_string(),
            Some(LeafKind::Loop(ancestor)) => format!("  LOOP to n{ancestor}"),
            None => String::new(),
        };
        let _ = writeln!(
            out,
            "{}{edge}n{node} {} set {}: {}{leaf}",
            "  ".repeat(level),
            player_name(set.player),
            tree_node.set,
            short(game.show(&knowledge_formula(predicates, set)).to_string()),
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

/// What a part of a trace formula says, as the label of its line.
pub fn source_text(game: &Game, tree: &CounterexampleTree, source: Source) -> String {
    match source {
        Source::Init => "init".to_string(),
        Source::Node(node) => format!("node {node}"),
        Source::Edge { from, to } => {
            format!("{} from node {from} to {to}", letter_text(game, tree.nodes.get(to).and_then(|n| n.letter)))
        }
    }
}

/// The conjuncts of one part of a trace formula in psg syntax over variable copies
/// (`x#4`), the first `LINE_CONJUNCTS` of them and how many more. A knowledge set is
/// printed as `:state` prints it, shorter than the disjunction of its bit vectors that
/// z3 is given but equivalent to it; the domains of enum and bounded variables, which
/// their types imply, and repeated conjuncts are left out.
pub fn trace_part_text(game: &Game, predicates: &Predicates, abstract_game: &AbstractGame, part: &TracePart) -> String {
    let mut conjuncts: Vec<String> = Vec::new();
    let mut push = |formula: &Formula, current: u32, next: u32| {
        let parts = match formula {
            Formula::And(parts) => parts.as_slice(),
            Formula::Const(true) => &[],
            other => std::slice::from_ref(other),
        };
        for part in parts {
            let text = game.show_copies(part, current, next).to_string();
            // Joined with `&&`, the looser operators need parentheses.
            let looser = matches!(part, Formula::Or(_) | Formula::Implies(..) | Formula::Iff(..) | Formula::Ite(..));
            let text = if looser { format!("({text})") } else { text };
            // The turn predicate of a knowledge set says what the node's turn says.
            if !conjuncts.contains(&text) {
                conjuncts.push(text);
            }
        }
    };
    for conjunct in &part.conjuncts {
        match conjunct {
            Conjunct::Formula { formula, current, next } => push(formula, *current, *next),
            Conjunct::Knowledge { set, formula, copy } => match abstract_game.sets.get(*set) {
                Some(set) => push(&knowledge_formula(predicates, set), *copy, *copy),
                None => push(formula, *copy, *copy),
            },
            Conjunct::Domain(_) => {}
        }
    }
    if conjuncts.is_empty() {
        return "true".to_string();
    }
    let more = conjuncts.len().saturating_sub(LINE_CONJUNCTS);
    conjuncts.truncate(LINE_CONJUNCTS);
    let mut text = conjuncts.join(" && ");
    if more > 0 {
        let _ = write!(text, " && … ({more} more)");
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{Comparison, Term, Time};

    #[test]
    fn trace_parts_print_over_copies_and_fold() {
        let (_, checked) = crate::check::check_source(include_str!("../../examples/paper/example2.psg"));
        let game = checked.game.expect("example 2 checks");
        let x = game.var_named("x").expect("x");
        let below = |bound: i64, time: Time| {
            Formula::Compare(Comparison::Lt, Term::Var(x, time), Term::Const(crate::ir::Rational::from_i64(bound)))
        };
        let predicates = Predicates::initial(&game);
        let abstract_game = AbstractGame::default();
        let either = Formula::or([below(1, Time::Current), below(2, Time::Next)]);
        let part = |count: i64| TracePart {
            source: Source::Node(0),
            conjuncts: vec![
                Conjunct::Domain(4),
                Conjunct::Formula {
                    formula: Formula::and((0..count).map(|k| below(k, Time::Current)).chain([either.clone()])),
                    current: 4,
                    next: 5,
                },
                // Said twice, shown once.
                Conjunct::Formula { formula: below(0, Time::Current), current: 4, next: 5 },
            ],
        };
        assert_eq!(
            trace_part_text(&game, &predicates, &abstract_game, &part(2)),
            "x#4 < 0 && x#4 < 1 && (x#4 < 1 || x#5 < 2)"
        );
        let long = trace_part_text(&game, &predicates, &abstract_game, &part(25));
        assert!(long.starts_with("x#4 < 0 && x#4 < 1 && "), "{long}");
        assert!(long.ends_with(" && x#4 < 19 && … (6 more)"), "{long}");
    }
}
