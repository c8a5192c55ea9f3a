//! Turning the engine's results into certificates (see `crate::certify`): a winning
//! abstract strategy becomes a controller over observations, a genuine counterexample
//! tree with its witness becomes a counter-strategy. This is the only place that reads
//! the abstraction's artefacts for a certificate; the checker reads none of them, so
//! what is written here is claimed, not trusted.

use std::collections::BTreeMap;

use crate::abstraction::{Interpretation, KnowledgeSet, Predicates};
use crate::certify::{
    Certificate, Child, ConcreteState, Controller, CounterStrategy, Edge, Evidence, Fact, KnowledgeNode,
    KnowledgeStrategy, MemoryState, ObservationKey, Trace, TreeNode, Turn,
};
use crate::game::{controller_region, CounterexampleTree, Solution};
use crate::ir::eval::Value;
use crate::ir::{Formula, Game, Player, Role, Sort};
use crate::refine::Witness;

use super::AbstractGame;

/// The controller of a system win: one memory state per knowledge set the controller
/// can reach. `None` when the predicates cannot express the sensor model (the
/// abstraction would have failed first).
pub fn controller(
    game: &Game,
    predicates: &Predicates,
    abstract_game: &AbstractGame,
    solution: &Solution,
) -> Option<Controller<Formula>> {
    let interpretation = Interpretation::new(game, predicates).ok()?;
    let region: Vec<usize> = controller_region(abstract_game, solution).into_iter().collect();
    let memory: BTreeMap<usize, usize> = region.iter().enumerate().map(|(index, id)| (*id, index)).collect();
    let edge = |set: usize| -> Option<Edge<Formula>> {
        let state = *memory.get(&set)?;
        Some(Edge { observation: key(game, predicates, &interpretation, &abstract_game.sets[set]), state })
    };
    let initial = abstract_game.initial.iter().filter_map(|set| edge(*set)).collect();
    let states = region
        .iter()
        .enumerate()
        .map(|(index, &id)| {
            let set = &abstract_game.sets[id];
            let (letter, successors): (Option<String>, Vec<usize>) = match set.player {
                Player::System => match solution.strategy[id] {
                    Some(choice) => {
                        let chosen = &abstract_game.moves[id][choice];
                        let letter = chosen.letter.map(|letter| game.letter_name(&game.alphabet[letter]));
                        (letter, chosen.successors.clone())
                    }
                    None => (None, Vec::new()),
                },
                Player::Environment => {
                    (None, abstract_game.moves[id].iter().flat_map(|m| m.successors.iter().copied()).collect())
                }
            };
            MemoryState {
                id: index,
                turn: Turn::from(set.player),
                formula: crate::abstraction::knowledge_formula(predicates, set),
                letter,
                successors: successors.into_iter().filter_map(edge).collect(),
            }
        })
        .collect();
    Some(Controller { initial, states })
}

/// In a reach game, the rank of each memory state of [`controller`] (in its order): the
/// set's rank in the system's attractor of the goal sets, `None` for a set outside it,
/// which the controller meets only after a goal set. `None` for a safety game.
pub fn memory_ranks(abstract_game: &AbstractGame, solution: &Solution) -> Option<Vec<Option<usize>>> {
    let goal_rank = solution.goal_rank.as_ref()?;
    Some(controller_region(abstract_game, solution).into_iter().map(|id| goal_rank[id]).collect())
}

/// The observation key of a knowledge set: which sensors report, what the predicate
/// sensors read, and the values of the predicates the system sees, as the abstraction
/// computes them for the set's bit vectors (all of which look the same).
fn key(
    game: &Game,
    predicates: &Predicates,
    interpretation: &Interpretation,
    set: &KnowledgeSet,
) -> ObservationKey<Formula> {
    let mut key = ObservationKey {
        observed: BTreeMap::new(),
        reporting: BTreeMap::new(),
        readings: BTreeMap::new(),
        facts: Vec::new(),
    };
    let Some(bits) = set.vectors.first() else { return key };
    let observation = interpretation.observation(game, predicates, bits);
    for (position, sensor) in game.sensors.iter().enumerate() {
        key.observed.insert(game.var(sensor.var).name.clone(), observation.active.get(position));
    }
    let offset = game.sensors.len();
    for (position, sensor) in game.predicate_sensors.iter().enumerate() {
        let reports = observation.active.get(offset + position);
        key.reporting.insert(sensor.name.clone(), reports);
        if reports {
            if let Some(translated) = predicates.translate(&sensor.predicate) {
                key.readings.insert(sensor.name.clone(), translated.eval(bits));
            }
        }
    }
    let observed = |var: &crate::ir::VarId| {
        game.var(*var).role == Role::Output || key.observed.get(&game.var(*var).name) == Some(&true)
    };
    for (index, predicate) in predicates.list.iter().enumerate().take(bits.len()) {
        // Predicates seen only through a predicate sensor are its reading, above.
        if observation.visible.get(index) && predicate.vars.iter().all(observed) {
            key.facts.push(Fact { formula: predicate.formula.clone(), value: bits.get(index) });
        }
    }
    key
}

/// The counter-strategy of a genuine counterexample: the tree, and the witness's run
/// for each of its paths.
pub fn counter_strategy(
    game: &Game,
    abstract_game: &AbstractGame,
    tree: &CounterexampleTree,
    witness: &Witness,
) -> CounterStrategy {
    let nodes = tree
        .nodes
        .iter()
        .enumerate()
        .map(|(index, node)| TreeNode {
            id: index,
            turn: Turn::from(abstract_game.sets[node.set].player),
            children: node
                .children
                .iter()
                .map(|child| Child {
                    letter: tree.nodes[*child].letter.map(|letter| game.letter_name(&game.alphabet[letter])),
                    node: *child,
                })
                .collect(),
        })
        .collect();
    let traces = witness
        .traces
        .iter()
        .map(|trace| Trace {
            nodes: trace.iter().map(|state| state.node).collect(),
            states: trace
                .iter()
                .map(|state| ConcreteState {
                    turn: Turn::from(state.turn),
                    values: written_values(game, &state.values),
                })
                .collect(),
        })
        .collect();
    CounterStrategy { nodes, traces }
}

/// Values by variable name, as the model writes them.
pub fn written_values(game: &Game, values: &[Value]) -> BTreeMap<String, String> {
    game.variables
        .iter()
        .zip(values)
        .map(|(var, value)| {
            let text = match (value, var.sort) {
                (Value::Bool(value), _) => value.to_string(),
                (Value::Num(value), _) => value.to_string(),
                (Value::Enum(index), Sort::Enum(id)) => {
                    game.enums[id.0].values.get(*index).cloned().unwrap_or_default()
                }
                (Value::Enum(index), _) => index.to_string(),
            };
            (var.name.clone(), text)
        })
        .collect()
}

/// A lowered certificate with its formulas written in psg syntax, for a file.
pub fn written(game: &Game, certificate: &Certificate<Formula>) -> Certificate {
    let show = |formula: &Formula| game.show(formula).to_string();
    let key = |key: &ObservationKey<Formula>| ObservationKey {
        observed: key.observed.clone(),
        reporting: key.reporting.clone(),
        readings: key.readings.clone(),
        facts: key.facts.iter().map(|fact| Fact { formula: show(&fact.formula), value: fact.value }).collect(),
    };
    let edges = |edges: &[Edge<Formula>]| -> Vec<Edge> {
        edges.iter().map(|edge| Edge { observation: key(&edge.observation), state: edge.state }).collect()
    };
    let evidence = match &certificate.evidence {
        Evidence::Realizable { controller } => Evidence::Realizable {
            controller: Controller {
                initial: edges(&controller.initial),
                states: controller
                    .states
                    .iter()
                    .map(|state| MemoryState {
                        id: state.id,
                        turn: state.turn,
                        formula: show(&state.formula),
                        letter: state.letter.clone(),
                        successors: edges(&state.successors),
                    })
                    .collect(),
            },
        },
        Evidence::Unrealizable { counter_strategy, knowledge_strategy } => Evidence::Unrealizable {
            counter_strategy: counter_strategy.clone(),
            knowledge_strategy: knowledge_strategy.as_ref().map(|strategy| KnowledgeStrategy {
                initial: strategy.initial,
                sets: strategy
                    .sets
                    .iter()
                    .map(|set| KnowledgeNode {
                        id: set.id,
                        turn: set.turn,
                        formula: show(&set.formula),
                        rank: set.rank,
                        successors: set.successors.clone(),
                    })
                    .collect(),
            }),
        },
    };
    Certificate {
        format: certificate.format.clone(),
        version: certificate.version,
        model: certificate.model.clone(),
        dead_ends: certificate.dead_ends,
        reckoned: certificate.reckoned.clone(),
        evidence,
        reach: certificate.reach.as_ref().map(|reach| {
            match reach.try_map(|_, formula| Ok::<_, std::convert::Infallible>(show(formula))) {
                Ok(reach) => reach,
                Err(never) => match never {},
            }
        }),
    }
}

/// The knowledge search's refutation (`refine::knowledge`) as a certificate's
/// knowledge strategy: the same sets, letters written as the model writes them.
pub fn knowledge_strategy(
    game: &Game,
    refutation: &crate::refine::knowledge::KnowledgeRefutation,
) -> KnowledgeStrategy<Formula> {
    KnowledgeStrategy {
        initial: refutation.initial,
        sets: refutation
            .sets
            .iter()
            .enumerate()
            .map(|(id, set)| KnowledgeNode {
                id,
                turn: set.player.into(),
                formula: set.formula.clone(),
                rank: set.rank,
                successors: set
                    .successors
                    .iter()
                    .map(|(letter, node)| Child {
                        letter: letter.map(|letter| game.letter_name(&game.alphabet[letter])),
                        node: *node,
                    })
                    .collect(),
            })
            .collect(),
    }
}
