//! Certificates: what a verdict must come with, and the checker that accepts or rejects
//! it from the model alone. The checker reads the IR (`ir`, `ir::eval`) and asks the
//! solver (`smt`); it never looks at what the abstraction computed (knowledge sets,
//! labels, observation classes, ranks), so a bug there cannot vouch for itself.
//!
//! - *Realizable*: a [`Controller`], a finite-state machine over observations. Each
//!   memory state has a formula over concrete states, whose turn it is, the letter it
//!   outputs (system states) and its successors, each selected by an
//!   [`ObservationKey`]: a conjunction of facts the system observes (which sensors
//!   report, what they read, formulas over observed variables), checked to be a
//!   function of the observation the model's sensor model gives a concrete state.
//!   The memory-state formulas form an inductive invariant that avoids the unsafe
//!   states ([`controller`]).
//! - *Unrealizable*: a [`CounterStrategy`], a tree whose system nodes branch on every
//!   allowed letter, with one concrete run per root-to-leaf path, in exact arithmetic,
//!   each ending unsafe or stuck; runs through one node look the same to the system
//!   ([`counterexample`]).
//!
//! The format (JSON, see docs/certificates.md) names variables, letters, sensors and
//! values as the model does, and writes formulas in psg syntax, so a certificate can be
//! read, saved and checked again with `psg certify MODEL FILE`. The obligations can also
//! be written as SMT-LIB 2 files for a second solver ([`smtlib`]).

pub mod controller;
pub mod counterexample;
mod dead_ends;
pub mod knowledge;
mod lower;
mod lowering;
mod observation;
pub mod ranked;
pub mod reach;
pub mod read;
pub mod reckoning;
pub mod recurrence;
pub mod smtlib;

use std::collections::BTreeMap;
use std::fmt;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::ir::{Formula, Game, Objective, Player};

pub use dead_ends::{environment_moves, DeadEnds};
pub use knowledge::{KnowledgeNode, KnowledgeStrategy};
pub use lower::{lower_certificate, LoweringError};
pub use lowering::{compare_lowerings, compare_with_reference};
pub use observation::key_formula;
pub use read::{read, ReadError};

/// The format's name and version, written into every certificate.
pub const FORMAT: &str = "psg-certificate";
pub const VERSION: u32 = 1;

/// A verdict with the evidence for it, over formulas of type `F`: `String` (psg syntax,
/// as in a file) or [`Formula`] (lowered against the model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Certificate<F = String> {
    pub format: String,
    pub version: u32,
    /// The model's `game` name.
    pub model: String,
    /// How the verdict reads a state where the environment has no move (absent in a
    /// file: `env-loses`, psg's default).
    #[serde(default, skip_serializing_if = "DeadEnds::is_default")]
    pub dead_ends: DeadEnds,
    /// Inputs the system reckons (dead reckoning, [`reckoning`]): hidden or observed only
    /// sometimes, yet determined by the initial condition and the observations so far.
    /// The evidence is for the game with them observed always; the checker first proves
    /// that they are reckoned (absent in a file: none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reckoned: Vec<String>,
    #[serde(flatten)]
    pub evidence: Evidence<F>,
    /// For a model with `eventually φ`: the ranking into the goal (realizable) or the
    /// trap (unrealizable) beside the evidence (see [`reach`]).
    #[serde(default, skip_serializing_if = "Option::is_none", bound(deserialize = "F: Deserialize<'de>"))]
    pub reach: Option<Reach<F>>,
}

/// The reach part of a certificate (docs/certificates.md, "Reach goals").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", bound(deserialize = "F: Deserialize<'de>"))]
pub enum Reach<F = String> {
    /// Realizable, with the controller as the safety invariant W: layers L₀ ⊆ … ⊆ Lₖ
    /// of whole states, L₀ in the goal, each in W, the initial states in Lₖ, and from
    /// a non-goal state of Lᵢ outside Lᵢ₋₁ an allowed letter (system) or every move
    /// (environment) into Lᵢ₋₁, or, for an accelerated layer, into Lᵢ with its
    /// ranking term lowered (see [`Accelerated`]).
    Ranking {
        layers: Vec<F>,
        /// The layers that the symbolic engine's acceleration added in one step
        /// (absent in a file: none).
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        accelerated: Vec<Accelerated<F>>,
    },
    /// Unrealizable: the environment's layers B₀ ⊆ … ⊆ Bₘ to the unsafe states (from a
    /// safe state of Bᵢ outside Bᵢ₋₁ every allowed letter, or some environment move,
    /// leads into Bᵢ₋₁), and a trap T that meets the initial states (or Bₘ does),
    /// has no safe goal state, and that the system leaves only into Bₘ while the
    /// environment can always stay in T or Bₘ.
    Trap { region: F, unsafe_layers: Vec<F> },
    /// Büchi (`always eventually φ`), realizable, with the controller as W: recurrence
    /// layers R₀ ⊆ … ⊆ Rₙ in W, the initial states in Rₙ; from every state of Rⱼ not in
    /// Rⱼ₋₁ the system moves into Rₙ, and into Rⱼ₋₁ unless it is a goal state
    /// ([`recurrence`]).
    Recurrence { layers: Vec<F> },
    /// co-Büchi (`eventually always φ`), realizable, with the controller as W:
    /// persistence levels P₀ ⊆ … ⊆ Pₙ in W, the initial states in Pₙ; from every state
    /// of Pᵢ not in Pᵢ₋₁ the system moves into Pᵢ₋₁, or it is a goal state and moves
    /// into Pᵢ.
    Persistence { levels: Vec<F> },
    /// Büchi, unrealizable: the environment's layers B₀ … Bₘ to the unsafe states and
    /// its persistence levels outside the goal (its goal ¬φ, its moves "every allowed
    /// letter" and "some move", each target with Bₘ), an initial state in the last or
    /// in Bₘ.
    Avoidance { unsafe_layers: Vec<F>, levels: Vec<F> },
    /// co-Büchi, unrealizable: the environment's layers to the unsafe states and its
    /// recurrence layers outside the goal, an initial state in the last or in Bₘ.
    Departure { unsafe_layers: Vec<F>, layers: Vec<F> },
    /// Realizable under partial information: a rank per memory state of the
    /// controller (`null` for a state met only after the goal), the initial keys
    /// selecting ranked states, rank-0 states inside the goal, and every successor of
    /// a state of rank r > 0 of rank below r ([`ranked`]).
    MemoryRanks { ranks: Vec<Option<usize>> },
    /// Unrealizable under partial information, beside a counter-strategy: per trace,
    /// `null` for one that ends lost, or the position of the trace whose state its last
    /// state repeats (a loop the environment keeps the play in, never in the goal;
    /// [`counterexample::check_with_loops`]).
    Lasso { loops: Vec<Option<usize>> },
}

impl<F> Reach<F> {
    /// Every formula mapped by `map`, which is given its path in the file
    /// (`reach.ranking.layers[2]`).
    pub fn try_map<G, E>(&self, mut map: impl FnMut(String, &F) -> Result<G, E>) -> Result<Reach<G>, E> {
        let mut all = |name: &str, formulas: &[F]| -> Result<Vec<G>, E> {
            formulas.iter().enumerate().map(|(index, formula)| map(format!("reach.{name}[{index}]"), formula)).collect()
        };
        Ok(match self {
            Reach::Ranking { layers, accelerated } => {
                let layers = all("ranking.layers", layers)?;
                let accelerated = accelerated
                    .iter()
                    .enumerate()
                    .map(|(index, layer)| {
                        Ok(Accelerated {
                            layer: layer.layer,
                            bound: map(format!("reach.ranking.accelerated[{index}].bound"), &layer.bound)?,
                            system_decrease: layer.system_decrease.clone(),
                            environment_decrease: layer.environment_decrease.clone(),
                        })
                    })
                    .collect::<Result<_, E>>()?;
                Reach::Ranking { layers, accelerated }
            }
            Reach::Trap { region, unsafe_layers } => {
                let unsafe_layers = all("trap.unsafe_layers", unsafe_layers)?;
                Reach::Trap { region: map("reach.trap.region".to_string(), region)?, unsafe_layers }
            }
            Reach::Recurrence { layers } => Reach::Recurrence { layers: all("recurrence.layers", layers)? },
            Reach::Persistence { levels } => Reach::Persistence { levels: all("persistence.levels", levels)? },
            Reach::Avoidance { unsafe_layers, levels } => Reach::Avoidance {
                unsafe_layers: all("avoidance.unsafe_layers", unsafe_layers)?,
                levels: all("avoidance.levels", levels)?,
            },
            Reach::Departure { unsafe_layers, layers } => Reach::Departure {
                unsafe_layers: all("departure.unsafe_layers", unsafe_layers)?,
                layers: all("departure.layers", layers)?,
            },
            Reach::MemoryRanks { ranks } => Reach::MemoryRanks { ranks: ranks.clone() },
            Reach::Lasso { loops } => Reach::Lasso { loops: loops.clone() },
        })
    }
}

/// A ranking layer Lᵢ whose states need not reach Lᵢ₋₁ in one move: from a non-goal
/// state of Lᵢ outside Lᵢ₋₁, an allowed letter (system) or every move (environment)
/// leads into Lᵢ₋₁ or stays in Lᵢ with the ranking term `t` lowered by at least the
/// player's decrease, and `t` is bounded below there (`bound`). Turns alternate and
/// the two decreases add up to more than 0, so a play leaves Lᵢ ∖ Lᵢ₋₁ for Lᵢ₋₁ (or
/// the goal) after finitely many moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound(deserialize = "F: Deserialize<'de>"))]
pub struct Accelerated<F = String> {
    /// The layer's index in `layers`.
    pub layer: usize,
    /// `t >= c` (or `t > c`): the ranking term `t` is its left side minus its right
    /// one, and the formula holds in every non-goal state of the layer outside the one
    /// below.
    pub bound: F,
    /// The least amount by which a system move that stays in the layer lowers `t`, a
    /// rational (`0`, `1`, `0.5`, `1/3`).
    pub system_decrease: String,
    /// The same for an environment move.
    pub environment_decrease: String,
}

/// The evidence for one of the two verdicts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "verdict", rename_all = "lowercase", bound(deserialize = "F: Deserialize<'de>"))]
pub enum Evidence<F = String> {
    Realizable {
        controller: Controller<F>,
    },
    /// One of the two refutations: a tree with concrete runs, or (for games where that
    /// tree would be too large) the environment's strategy over the system's knowledge.
    Unrealizable {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        counter_strategy: Option<CounterStrategy>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        knowledge_strategy: Option<KnowledgeStrategy<F>>,
    },
}

/// Whose turn it is, as the format writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Turn {
    System,
    Environment,
}

impl From<Player> for Turn {
    fn from(player: Player) -> Self {
        match player {
            Player::System => Turn::System,
            Player::Environment => Turn::Environment,
        }
    }
}

impl From<Turn> for Player {
    fn from(turn: Turn) -> Self {
        match turn {
            Turn::System => Player::System,
            Turn::Environment => Player::Environment,
        }
    }
}

impl fmt::Display for Turn {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Turn::System => "system",
            Turn::Environment => "environment",
        })
    }
}

/// A controller as a finite-state machine over observations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Controller<F = String> {
    /// Where the controller starts: the first observation selects a memory state.
    pub initial: Vec<Edge<F>>,
    pub states: Vec<MemoryState<F>>,
}

/// One memory state of a [`Controller`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MemoryState<F = String> {
    /// Its index in [`Controller::states`] (written for people reading the file).
    pub id: usize,
    pub turn: Turn,
    /// The concrete states the controller may be in when in this memory state.
    pub formula: F,
    /// For a system memory state: the letter it outputs, as the model writes it
    /// (`right`, or `(right, on)` with several outputs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub letter: Option<String>,
    /// The next memory state, selected by what the system observes of the next state.
    pub successors: Vec<Edge<F>>,
}

/// A move of the controller's memory: to `state` when the observation matches `key`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Edge<F = String> {
    pub observation: ObservationKey<F>,
    pub state: usize,
}

/// A test on what the system observes of one concrete state. It holds when every
/// entry holds. The checker confirms that it depends only on the observation: a fact
/// may read outputs, the turn and the inputs this key says are observed; a reading
/// needs its sensor to report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound(deserialize = "F: Deserialize<'de>"))]
pub struct ObservationKey<F = String> {
    /// Per input: whether its sensor reports (its `observe` condition holds).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub observed: BTreeMap<String, bool>,
    /// Per predicate sensor: whether it reports (its `when` condition holds).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub reporting: BTreeMap<String, bool>,
    /// Per predicate sensor: what it reads (whether its predicate holds).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub readings: BTreeMap<String, bool>,
    /// Formulas over observed variables, with their values.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub facts: Vec<Fact<F>>,
}

/// A formula and its value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fact<F = String> {
    pub formula: F,
    pub value: bool,
}

/// A counter-strategy of the environment: a tree and one concrete run per path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CounterStrategy {
    /// Node 0 is the root.
    pub nodes: Vec<TreeNode>,
    pub traces: Vec<Trace>,
}

/// A node of a [`CounterStrategy`]'s tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TreeNode {
    pub id: usize,
    pub turn: Turn,
    /// System nodes: one child per letter; environment nodes: one child; leaves: none.
    pub children: Vec<Child>,
}

/// An edge of the tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Child {
    /// The system's letter on an edge from a system node.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub letter: Option<String>,
    pub node: usize,
}

/// One concrete run along a root-to-leaf path of the tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// The path: node ids from the root to a leaf.
    pub nodes: Vec<usize>,
    /// The concrete state at each node of the path.
    pub states: Vec<ConcreteState>,
}

/// A concrete state: the turn and every variable's value, as the model writes values
/// (`true`, `right`, `3`, `-7/2`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConcreteState {
    pub turn: Turn,
    pub values: BTreeMap<String, String>,
}

impl<F> Certificate<F> {
    pub fn new(game: &Game, evidence: Evidence<F>) -> Self {
        Certificate {
            format: FORMAT.to_string(),
            version: VERSION,
            model: game.name.clone(),
            dead_ends: DeadEnds::default(),
            reckoned: Vec::new(),
            evidence,
            reach: None,
        }
    }

    /// The certificate with its reach part.
    pub fn with_reach(mut self, reach: Reach<F>) -> Self {
        self.reach = Some(reach);
        self
    }

    /// The certificate for a verdict under the reading `dead_ends`.
    pub fn reading(mut self, dead_ends: DeadEnds) -> Self {
        self.dead_ends = dead_ends;
        self
    }

    pub fn verdict(&self) -> &'static str {
        match self.evidence {
            Evidence::Realizable { .. } => "realizable",
            Evidence::Unrealizable { .. } => "unrealizable",
        }
    }
}

impl Certificate<String> {
    pub fn to_json(&self) -> String {
        let mut text = serde_json::to_string_pretty(self).unwrap_or_default();
        text.push('\n');
        text
    }

    /// Reads a certificate file's text, within the reader's limits ([`read::parse`]);
    /// the error says what is wrong with it.
    pub fn from_json(text: &str) -> Result<Self, String> {
        read::parse(text).map_err(|error| error.to_string())
    }
}

/// A proof obligation of a certificate: what the checker confirms, one by one.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Obligation {
    /// The certificate is about this model, and its names and ids resolve.
    WellFormed,
    /// Realizable: every initial state matches an initial observation key.
    InitialCovered,
    /// Realizable: an initial state that matches initial key `edge` lies in the memory
    /// state that key selects.
    InitialLands { edge: usize },
    /// Realizable: no concrete state matches two keys of one choice (`state` is `None`
    /// for the initial choice).
    KeysDisjoint { state: Option<usize>, first: usize, second: usize },
    /// Realizable: a key reads only what the system observes.
    KeyObservable { state: Option<usize>, edge: usize },
    /// Realizable: a memory state's formula has a state.
    StateSatisfiable { state: usize },
    /// Realizable: every state of a memory state has the turn it claims.
    StateTurn { state: usize },
    /// Realizable: no state of a memory state is unsafe.
    StateSafe { state: usize },
    /// Realizable: a system memory state's letter is allowed in every one of its states.
    LetterAllowed { state: usize },
    /// Realizable: every concrete successor of a memory state matches one of its keys.
    SuccessorsCovered { state: usize },
    /// Realizable: a concrete successor that matches key `edge` of memory state
    /// `state` lies in the memory state that key selects.
    SuccessorLands { state: usize, edge: usize },
    /// Unrealizable: the tree is a tree (one root, one parent per node, ids in order,
    /// one child at environment nodes, distinct letters at system nodes).
    TreeShape,
    /// Unrealizable: every root-to-leaf path has a trace, and every trace follows one.
    PathsCovered,
    /// Unrealizable: a trace's values fit the variables' types and its turns the nodes'.
    TraceStates { trace: usize },
    /// Unrealizable: a trace starts in an initial state.
    TraceInitial { trace: usize },
    /// Unrealizable: a trace's step from position `step` is a move of the game.
    TraceStep { trace: usize, step: usize },
    /// Unrealizable: a trace ends in an unsafe state or a system state without moves.
    TraceLost { trace: usize },
    /// Unrealizable: a system node has a child for every letter allowed in its states.
    AllLettersBranched { node: usize },
    /// Unrealizable: all traces through a node show the system the same observation.
    ObservationsAgree { node: usize },
    /// Unrealizable (knowledge strategy): ids, references, turns, letters and ranks are
    /// well-formed and ranks fall along every successor.
    KnowledgeShape,
    /// Unrealizable (knowledge strategy): the initial set's states are initial.
    KnowledgeInitial,
    /// Unrealizable (knowledge strategy): a set has a state of its turn.
    KnowledgeSatisfiable { set: usize },
    /// Unrealizable (knowledge strategy): all states of a set look the same to the system.
    KnowledgeOneObservation { set: usize },
    /// Unrealizable (knowledge strategy): a set of rank 0 meets the unsafe states (or
    /// the states without an allowed letter).
    KnowledgeLost { set: usize },
    /// Unrealizable (knowledge strategy): a letter without a successor is allowed in no
    /// state of the system set.
    KnowledgeLetters { set: usize, letter: String },
    /// Unrealizable (knowledge strategy): every state of successor `edge` of a set is a
    /// move from one of the set's states.
    KnowledgeSuccessor { set: usize, edge: usize },
    /// Realizable under `--dead-ends system-loses`: the environment has a move from
    /// every state of an environment memory state.
    EnvironmentMoves { state: usize },
    /// Reach, realizable: the initial states lie in the ranking's last layer.
    RankInitial,
    /// Reach, realizable: the first layer lies in the goal.
    RankGoal,
    /// Reach, realizable: a layer lies in the controller's invariant (its memory states).
    RankInside { layer: usize },
    /// Reach, realizable: from a non-goal state of a layer outside the one below, an
    /// allowed letter (system) or every move (environment) leads into the one below
    /// (or, in an accelerated layer, stays in it with its ranking term lowered).
    RankDecreases { layer: usize },
    /// Reach, realizable: an accelerated layer's ranking term is bounded below (its
    /// `bound` holds) in its non-goal states outside the layer below.
    RankBounded { layer: usize },
    /// Reach, unrealizable: the trap or the last unsafe layer has an initial state.
    TrapInitial,
    /// Reach, unrealizable: no safe state of the trap is in the goal.
    TrapAvoidsGoal,
    /// Reach, unrealizable: from a safe system state of the trap, every allowed letter
    /// leads into the trap or the last unsafe layer.
    TrapSystem { letter: String },
    /// Reach, unrealizable: from a safe environment state of the trap, some move leads
    /// into the trap or the last unsafe layer.
    TrapEnvironment,
    /// Reach, unrealizable: from a safe state of an unsafe layer outside the one below,
    /// every allowed letter (system) or some move (environment) leads into the one below.
    UnsafeLayer { layer: usize },
    /// Büchi, realizable: from a state of recurrence layer `layer` outside the one
    /// below, the system moves into the last layer, and into the one below unless it
    /// is a goal state.
    Recurs { layer: usize },
    /// co-Büchi, realizable: from a state of persistence level `level` outside the one
    /// below, the system moves into the one below, or it is a goal state and stays in
    /// its level.
    Persists { level: usize },
    /// Büchi or co-Büchi, unrealizable: the environment's last set (or its last unsafe
    /// layer) has an initial state.
    EnvironmentInitial,
    /// Büchi or co-Büchi, unrealizable: from a safe state of the environment's set
    /// `level` outside the one below, the environment keeps to its shape (docs).
    EnvironmentKeeps { level: usize },
    /// Reach, realizable (memory ranks): an initial key selects a ranked memory state.
    MemoryRankInitial { edge: usize },
    /// Reach, realizable (memory ranks): a memory state of rank 0 lies in the goal.
    MemoryRankGoal { state: usize },
    /// Reach, realizable (memory ranks): successor key `edge` of a memory state of rank
    /// r > 0 selects a memory state of rank below r.
    MemoryRankFalls { state: usize, edge: usize },
    /// Reach, unrealizable (lasso): a trace that loops ends in the state it had at the
    /// position it loops to.
    LoopRepeats { trace: usize },
    /// Reach, unrealizable (lasso): no state of a trace that loops is in the goal.
    LoopAvoidsGoal { trace: usize },
    /// Reach, unrealizable (lasso): every trace through a node a loop returns to has one
    /// state there.
    LoopTargetShared { node: usize },
    /// Either verdict: the inputs the certificate says the system reckons are determined
    /// by the initial condition and the observations (`after` says at which step).
    Reckoned { after: &'static str },
    /// Either verdict: the game the certificate was found for is the model as written:
    /// this part of it is the same in the checker's lowering and in the reference
    /// lowering ([`compare_lowerings`]).
    LoweringAgrees { part: String },
}

impl fmt::Display for Obligation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let at = |state: &Option<usize>| match state {
            Some(state) => format!("of memory state {state}"),
            None => "of the initial choice".to_string(),
        };
        match self {
            Obligation::WellFormed => write!(f, "well-formed"),
            Obligation::InitialCovered => write!(f, "initial states covered"),
            Obligation::InitialLands { edge } => write!(f, "initial key {edge} lands in its memory state"),
            Obligation::KeysDisjoint { state, first, second } => {
                write!(f, "keys {first} and {second} {} disjoint", at(state))
            }
            Obligation::KeyObservable { state, edge } => write!(f, "key {edge} {} observable", at(state)),
            Obligation::StateSatisfiable { state } => write!(f, "memory state {state} satisfiable"),
            Obligation::StateTurn { state } => write!(f, "memory state {state} has its turn"),
            Obligation::StateSafe { state } => write!(f, "memory state {state} safe"),
            Obligation::EnvironmentMoves { state } => {
                write!(f, "the environment can move from every state of memory state {state}")
            }
            Obligation::LetterAllowed { state } => write!(f, "letter of memory state {state} allowed"),
            Obligation::SuccessorsCovered { state } => write!(f, "successors of memory state {state} covered"),
            Obligation::SuccessorLands { state, edge } => {
                write!(f, "successor key {edge} of memory state {state} lands in its memory state")
            }
            Obligation::TreeShape => write!(f, "tree shape"),
            Obligation::PathsCovered => write!(f, "paths covered by traces"),
            Obligation::TraceStates { trace } => write!(f, "states of trace {trace}"),
            Obligation::TraceInitial { trace } => write!(f, "trace {trace} starts initial"),
            Obligation::TraceStep { trace, step } => write!(f, "step {step} of trace {trace} is a move"),
            Obligation::TraceLost { trace } => write!(f, "trace {trace} ends lost"),
            Obligation::AllLettersBranched { node } => write!(f, "every allowed letter branched at node {node}"),
            Obligation::ObservationsAgree { node } => write!(f, "observations agree at node {node}"),
            Obligation::RankInitial => write!(f, "initial states in the ranking's last layer"),
            Obligation::RankGoal => write!(f, "ranking's first layer in the goal"),
            Obligation::RankInside { layer } => write!(f, "ranking layer {layer} inside the controller's invariant"),
            Obligation::RankDecreases { layer } => {
                write!(f, "ranking layer {layer} leads into layer {}", layer.saturating_sub(1))
            }
            Obligation::RankBounded { layer } => write!(f, "ranking layer {layer}'s term bounded below"),
            Obligation::MemoryRankInitial { edge } => write!(f, "initial key {edge} selects a ranked memory state"),
            Obligation::MemoryRankGoal { state } => write!(f, "memory state {state} of rank 0 in the goal"),
            Obligation::MemoryRankFalls { state, edge } => {
                write!(f, "successor key {edge} of memory state {state} selects a lower rank")
            }
            Obligation::LoopRepeats { trace } => write!(f, "trace {trace} ends in the state it loops to"),
            Obligation::LoopAvoidsGoal { trace } => write!(f, "looping trace {trace} avoids the goal"),
            Obligation::LoopTargetShared { node } => write!(f, "one state at loop target node {node}"),
            Obligation::TrapInitial => write!(f, "trap meets the initial states"),
            Obligation::TrapAvoidsGoal => write!(f, "trap avoids the goal"),
            Obligation::TrapSystem { letter } => write!(f, "letter {letter} stays in the trap"),
            Obligation::TrapEnvironment => write!(f, "environment can stay in the trap"),
            Obligation::UnsafeLayer { layer } => {
                write!(f, "unsafe layer {layer} leads into layer {}", layer.saturating_sub(1))
            }
            Obligation::Recurs { layer } => write!(
                f,
                "from recurrence layer {layer} the system moves into the last layer, and into layer {} unless in the goal",
                layer.saturating_sub(1)
            ),
            Obligation::Persists { level } => write!(
                f,
                "from persistence level {level} the system moves into level {}, or stays in the goal and its level",
                level.saturating_sub(1)
            ),
            Obligation::EnvironmentInitial => write!(f, "the environment's last set meets the initial states"),
            Obligation::EnvironmentKeeps { level } => write!(f, "the environment keeps to its set {level}"),
            Obligation::KnowledgeShape => write!(f, "knowledge strategy's shape"),
            Obligation::KnowledgeInitial => write!(f, "initial set's states initial"),
            Obligation::KnowledgeSatisfiable { set } => write!(f, "set {set} satisfiable"),
            Obligation::KnowledgeOneObservation { set } => write!(f, "set {set} shows one observation"),
            Obligation::KnowledgeLost { set } => write!(f, "set {set} of rank 0 lost"),
            Obligation::KnowledgeLetters { set, letter } => write!(f, "letter {letter} not allowed in set {set}"),
            Obligation::KnowledgeSuccessor { set, edge } => {
                write!(f, "successor {edge} of set {set} made of moves from it")
            }
            Obligation::Reckoned { after } => write!(f, "the reckoned inputs are determined {after}"),
            Obligation::LoweringAgrees { part } => write!(f, "the lowered {part} agrees with the model as written"),
        }
    }
}

/// Why a certificate was not accepted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Rejection {
    /// The obligation does not hold; `detail` says how (a counterexample state, names).
    Failed { obligation: Obligation, detail: String },
    /// The solver could not decide the obligation.
    Unknown { obligation: Obligation, reason: String },
}

impl Rejection {
    pub fn failed(obligation: Obligation, detail: impl Into<String>) -> Self {
        Rejection::Failed { obligation, detail: detail.into() }
    }

    pub fn obligation(&self) -> &Obligation {
        match self {
            Rejection::Failed { obligation, .. } | Rejection::Unknown { obligation, .. } => obligation,
        }
    }
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Rejection::Failed { obligation, detail } => write!(f, "obligation \"{obligation}\" fails: {detail}"),
            Rejection::Unknown { obligation, reason } => {
                write!(f, "obligation \"{obligation}\" is undecided: z3 answered unknown ({reason})")
            }
        }
    }
}

/// What the checker found when it accepted a certificate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Accepted {
    /// How many obligations were discharged.
    pub obligations: usize,
    /// Whether the model has no initial state, so that every verdict holds vacuously.
    pub vacuous: bool,
}

/// Checks a lowered certificate against the game. `timeout` bounds each solver call.
pub fn check(
    game: &Game,
    certificate: &Certificate<Formula>,
    timeout: Option<Duration>,
) -> Result<Accepted, Rejection> {
    if certificate.model != game.name {
        return Err(Rejection::failed(
            Obligation::WellFormed,
            format!("the certificate is for model `{}`, not `{}`", certificate.model, game.name),
        ));
    }
    if certificate.reckoned.is_empty() {
        return check_observed(game, certificate, timeout);
    }
    // The evidence is for the game with the reckoned inputs observed: sound once they
    // are shown to be reckoned in the model as it is (see `reckoning`).
    let reckoned = reckoning::resolve(game, &certificate.reckoned)?;
    let proved = reckoning::check(game, &reckoned, timeout)?;
    let mut accepted = check_observed(&game.with_observed(&reckoned), certificate, timeout)?;
    accepted.obligations += proved;
    Ok(accepted)
}

/// [`check`] for the game whose sensors the evidence reads.
fn check_observed(
    game: &Game,
    certificate: &Certificate<Formula>,
    timeout: Option<Duration>,
) -> Result<Accepted, Rejection> {
    if certificate.model != game.name {
        return Err(Rejection::failed(
            Obligation::WellFormed,
            format!("the certificate is for model `{}`, not `{}`", certificate.model, game.name),
        ));
    }
    // A controller that keeps the play safe need not reach the goal: a realizable
    // verdict on a reach game needs the ranking too. A refutation of the safety part
    // (a counter-strategy or a knowledge strategy) refutes reach-avoid as it stands.
    // Büchi and co-Büchi: a controller that keeps the play safe need not meet the goal,
    // and no certificate part proves that it does yet; a refutation of the safety part
    // refutes them as it stands.
    if matches!(game.objective, Objective::Buchi { .. } | Objective::CoBuchi { .. }) {
        let buchi = matches!(game.objective, Objective::Buchi { .. });
        match (&certificate.reach, &certificate.evidence) {
            (None, Evidence::Unrealizable { .. }) => {}
            (Some(Reach::Recurrence { layers: sets }), Evidence::Realizable { controller }) if buchi => {
                return live_system(game, certificate, controller, recurrence::Shape::Recurrence, sets, timeout)
            }
            (Some(Reach::Persistence { levels: sets }), Evidence::Realizable { controller }) if !buchi => {
                return live_system(game, certificate, controller, recurrence::Shape::Persistence, sets, timeout)
            }
            (
                Some(Reach::Avoidance { unsafe_layers, levels: sets }),
                Evidence::Unrealizable { counter_strategy: None, knowledge_strategy: None },
            ) if buchi => {
                let obligations =
                    recurrence::check_environment(game, recurrence::Shape::Persistence, sets, unsafe_layers, timeout)?;
                return Ok(Accepted { obligations, vacuous: false });
            }
            (
                Some(Reach::Departure { unsafe_layers, layers: sets }),
                Evidence::Unrealizable { counter_strategy: None, knowledge_strategy: None },
            ) if !buchi => {
                let obligations =
                    recurrence::check_environment(game, recurrence::Shape::Recurrence, sets, unsafe_layers, timeout)?;
                return Ok(Accepted { obligations, vacuous: false });
            }
            (Some(_), _) => {
                return Err(Rejection::failed(
                    Obligation::WellFormed,
                    format!(
                        "this certificate part does not prove a verdict on a {} goal (`{}`): that takes {}",
                        game.objective.name(),
                        game.objective.keyword(),
                        if buchi {
                            "recurrence layers beside a controller, or the environment's avoidance levels"
                        } else {
                            "persistence levels beside a controller, or the environment's departure layers"
                        }
                    ),
                ))
            }
            (None, Evidence::Realizable { .. }) => {
                return Err(Rejection::failed(
                    Obligation::WellFormed,
                    format!(
                        "the model has a {} goal (`{}`), and this certificate proves a safety verdict only",
                        game.objective.name(),
                        game.objective.keyword()
                    ),
                ))
            }
        }
    }
    match (game.reach_goal(), &certificate.reach, &certificate.evidence) {
        (None, None, _) | (Some(_), None, Evidence::Unrealizable { .. }) => {}
        (None, Some(_), _) => {
            return Err(Rejection::failed(
                Obligation::WellFormed,
                "the certificate has a reach part, and the model has no `eventually`",
            ))
        }
        (Some(_), None, Evidence::Realizable { .. }) => {
            return Err(Rejection::failed(
                Obligation::WellFormed,
                "the model has a reach goal (`eventually`), and this certificate proves a safety verdict only (it has no ranking)",
            ))
        }
        (Some(_), Some(Reach::Ranking { layers, accelerated }), Evidence::Realizable { controller }) => {
            reach::full_information(game)?;
            let mut obligations = controller::check(game, controller, timeout)?;
            if certificate.dead_ends == DeadEnds::SystemLoses {
                obligations += environment_moves(game, controller, timeout)?;
            }
            obligations += reach::check_ranking(game, controller, layers, accelerated, timeout)?;
            let vacuous = initial_states_exist(game, timeout) == Some(false);
            return Ok(Accepted { obligations, vacuous });
        }
        // Partial information: the controller's memory states are the ranking.
        (Some(_), Some(Reach::MemoryRanks { ranks }), Evidence::Realizable { controller }) => {
            let mut obligations = controller::check(game, controller, timeout)?;
            if certificate.dead_ends == DeadEnds::SystemLoses {
                obligations += environment_moves(game, controller, timeout)?;
            }
            obligations += ranked::check(game, controller, ranks, timeout)?;
            let vacuous = initial_states_exist(game, timeout) == Some(false);
            return Ok(Accepted { obligations, vacuous });
        }
        // Partial information: a counter-strategy whose traces end lost or loop.
        (
            Some(_),
            Some(Reach::Lasso { loops }),
            Evidence::Unrealizable { counter_strategy: Some(counter_strategy), knowledge_strategy: None },
        ) => {
            let obligations = counterexample::check_with_loops(game, counter_strategy, loops)?;
            return Ok(Accepted { obligations, vacuous: false });
        }
        (
            Some(_),
            Some(Reach::Trap { region, unsafe_layers }),
            Evidence::Unrealizable { counter_strategy: None, knowledge_strategy: None },
        ) => {
            let obligations = reach::check_trap(game, region, unsafe_layers, timeout)?;
            return Ok(Accepted { obligations, vacuous: false });
        }
        (Some(_), Some(_), _) => {
            return Err(Rejection::failed(
                Obligation::WellFormed,
                "a ranking goes with a controller, a trap with an unrealizable verdict and no other refutation",
            ))
        }
    }
    let obligations = match &certificate.evidence {
        // Under `system-loses` a controller must also keep the environment able to
        // move: shown with z3's own quantifier, not with the dead-end spec that psg's
        // projection computed (`engine::dead_ends::system_loses`), so that it cannot vouch
        // for itself.
        Evidence::Realizable { controller } if certificate.dead_ends == DeadEnds::SystemLoses => {
            controller::check(game, controller, timeout)? + environment_moves(game, controller, timeout)?
        }
        Evidence::Realizable { controller } => controller::check(game, controller, timeout)?,
        Evidence::Unrealizable { counter_strategy, knowledge_strategy } => match (counter_strategy, knowledge_strategy)
        {
            (Some(counter_strategy), None) => counterexample::check(game, counter_strategy)?,
            (None, Some(knowledge_strategy)) => knowledge::check(game, knowledge_strategy, timeout)?,
            _ => return Err(Rejection::failed(Obligation::WellFormed, ONE_REFUTATION)),
        },
    };
    let vacuous = match initial_states_exist(game, timeout) {
        Some(exist) => !exist,
        None => false,
    };
    Ok(Accepted { obligations, vacuous })
}

/// A Büchi or co-Büchi game's realizable certificate: the controller as for safety,
/// then the system's sets ([`recurrence`]).
fn live_system(
    game: &Game,
    certificate: &Certificate<Formula>,
    controller: &Controller<Formula>,
    shape: recurrence::Shape,
    sets: &[Formula],
    timeout: Option<Duration>,
) -> Result<Accepted, Rejection> {
    reach::full_information(game)?;
    let mut obligations = controller::check(game, controller, timeout)?;
    if certificate.dead_ends == DeadEnds::SystemLoses {
        obligations += environment_moves(game, controller, timeout)?;
    }
    obligations += recurrence::check_system(game, controller, shape, sets, timeout)?;
    let vacuous = initial_states_exist(game, timeout) == Some(false);
    Ok(Accepted { obligations, vacuous })
}

/// Whether the model has an initial state (`init` and the types' ranges together are
/// satisfiable); `None` when z3 cannot tell.
pub fn initial_states_exist(game: &Game, timeout: Option<Duration>) -> Option<bool> {
    crate::smt::in_fresh_context(|| {
        let mut encoder = crate::smt::Encoder::new(game);
        let solver = crate::smt::SmtSolver::new(crate::smt::Phase::Verification, timeout);
        solver.assert(&encoder.domain(0));
        solver.assert(&encoder.formula(&game.invariant(crate::ir::Time::Current), 0, 0));
        solver.assert(&encoder.formula(&game.init, 0, 0));
        match solver.check() {
            crate::smt::Answer::Sat => Some(true),
            crate::smt::Answer::Unsat => Some(false),
            crate::smt::Answer::Unknown(_) => None,
        }
    })
}

/// The solver queries of a certificate, for SMT-LIB files ([`smtlib::files`]): for a
/// controller, the queries its check asks; for a counter-strategy (checked by exact
/// evaluation), one satisfiable-expected query per trace that pins its states and
/// asserts that they start initial, follow the game's moves and end lost.
pub fn queries(game: &Game, certificate: &Certificate<Formula>) -> Result<Vec<controller::Query>, Rejection> {
    if certificate.reckoned.is_empty() {
        return observed_queries(game, certificate);
    }
    let reckoned = reckoning::resolve(game, &certificate.reckoned)?;
    let mut queries = reckoning::queries(game, &reckoned);
    queries.extend(observed_queries(&game.with_observed(&reckoned), certificate)?);
    Ok(queries)
}

/// [`queries`] for the game whose sensors the evidence reads.
fn observed_queries(game: &Game, certificate: &Certificate<Formula>) -> Result<Vec<controller::Query>, Rejection> {
    match (&certificate.reach, &certificate.evidence) {
        (Some(Reach::Ranking { layers, accelerated }), Evidence::Realizable { controller }) => {
            let mut queries = controller::queries(game, controller)?.queries;
            queries.extend(reach::ranking_queries(game, controller, layers, accelerated)?);
            return Ok(queries);
        }
        (Some(Reach::Recurrence { layers: sets }), Evidence::Realizable { controller }) => {
            let mut queries = controller::queries(game, controller)?.queries;
            queries.extend(recurrence::system_queries(game, controller, recurrence::Shape::Recurrence, sets)?);
            return Ok(queries);
        }
        (Some(Reach::Persistence { levels: sets }), Evidence::Realizable { controller }) => {
            let mut queries = controller::queries(game, controller)?.queries;
            queries.extend(recurrence::system_queries(game, controller, recurrence::Shape::Persistence, sets)?);
            return Ok(queries);
        }
        (Some(Reach::MemoryRanks { ranks }), Evidence::Realizable { controller }) => {
            let mut queries = controller::queries(game, controller)?.queries;
            queries.extend(ranked::queries(game, controller, ranks)?.0);
            return Ok(queries);
        }
        (Some(Reach::Lasso { .. }), _) => {
            return Err(Rejection::failed(
                Obligation::WellFormed,
                "a lasso's loops are checked by exact evaluation; they are not written as SMT-LIB files (`psg certify` checks them)",
            ))
        }
        (Some(Reach::Trap { .. } | Reach::Avoidance { .. } | Reach::Departure { .. }), _) => {
            return Err(Rejection::failed(
                Obligation::WellFormed,
                "a trap's (an environment's set's) obligations quantify over the environment's moves; they are not written as SMT-LIB files (`psg certify` checks them with z3)",
            ))
        }
        _ => {}
    }
    match &certificate.evidence {
        Evidence::Realizable { controller } => Ok(controller::queries(game, controller)?.queries),
        Evidence::Unrealizable { counter_strategy, knowledge_strategy } => match (counter_strategy, knowledge_strategy) {
            (Some(counter_strategy), None) => counterexample::queries(game, counter_strategy),
            (None, Some(_)) => Err(Rejection::failed(
                Obligation::WellFormed,
                "a knowledge strategy's obligations quantify over states; they are not written as SMT-LIB files (`psg certify` checks them with z3)",
            )),
            _ => Err(Rejection::failed(Obligation::WellFormed, ONE_REFUTATION)),
        },
    }
}

/// Why an unrealizable certificate with neither or both refutations is rejected.
const ONE_REFUTATION: &str =
    "an unrealizable certificate has either a `counter_strategy` or a `knowledge_strategy`, one of them";

/// Warnings about a checked model that need the solver: an `init` with no state
/// (W0107), which makes every verdict vacuous. `None` from z3 gives no warning.
pub fn model_warnings(parsed: &crate::syntax::ParsedFile, game: &Game) -> Vec<crate::diagnostic::Diagnostic> {
    let mut warnings = Vec::new();
    if initial_states_exist(game, Some(Duration::from_secs(10))) == Some(false) {
        let span = parsed
            .model
            .items
            .iter()
            .find(|item| matches!(item.kind, crate::syntax::ast::ItemKind::Init { .. }))
            .map_or(crate::syntax::Span::new(0, 0), |item| item.span);
        warnings.push(
            crate::diagnostic::Diagnostic::warning(
                "W0107",
                "no state satisfies `init`",
                span,
                "this initial condition is unsatisfiable (with the variables' ranges)",
            )
            .with_help("every verdict would hold vacuously: `psg solve` reports such a model as realizable, vacuously")
            .with_note("check the initial condition against the types: a bounded int outside its range, or contradicting conjuncts"),
        );
    }
    warnings
}

/// Resolves a letter written as the model writes it.
pub(crate) fn letter_index(game: &Game, name: &str) -> Option<usize> {
    let wanted: String = name.chars().filter(|c| !c.is_whitespace()).collect();
    game.alphabet.iter().position(|letter| {
        let written: String = game.letter_name(letter).chars().filter(|c| !c.is_whitespace()).collect();
        written == wanted
    })
}

#[cfg(test)]
mod tests;
