//! The trace formulas of a counterexample tree as IR formulas over numbered variable
//! copies, before any solver encoding (the parent module encodes them with
//! `smt::Encoder`): the analyser encodes exactly these conjuncts, and the REPL's `:node`
//! prints and checks them, so what it shows is what was decided.
//!
//! Copies: the first [`FIRST_TREE_COPY`] numbers are left to the preconditions; then
//! every (path, node) pair has its own copy, path after path, and after those every
//! node has one shared copy of the variables the system observes there.

use std::collections::BTreeMap;

use crate::abstraction::{AbstractGame, BitVector, Predicates};
use crate::game::{CounterexampleTree, LeafKind};
use crate::ir::{Formula, Game, Player, Time};
use crate::smt::CopyId;

/// Copies 0..3 are kept free for preconditions.
pub const FIRST_TREE_COPY: CopyId = 4;

/// One conjunct of a trace formula.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Conjunct {
    /// An IR formula that reads `Time::Current` from copy `current` and `Time::Next`
    /// from copy `next`.
    Formula { formula: Formula, current: CopyId, next: CopyId },
    /// A node's knowledge set `[s^a]` (the disjunction of its bit vectors' formulas) over
    /// one copy; `set` is its index in the abstract game, for printing it shorter.
    Knowledge { set: usize, formula: Formula, copy: CopyId },
    /// The domains of the enum and bounded-int variables of one copy: what their types
    /// say, asserted because z3 sees them as unbounded integers.
    Domain(CopyId),
}

impl Conjunct {
    fn at(formula: Formula, current: CopyId, next: CopyId) -> Conjunct {
        Conjunct::Formula { formula, current, next }
    }
}

/// Where a group of conjuncts of a trace formula comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The initial condition, at the copy of the trace's first node.
    Init,
    /// A node: its knowledge set, the range invariants, whose turn it is, and for an
    /// unsafe leaf the unsafe states.
    Node(usize),
    /// The transition from a node to its child (the child's letter, or ε).
    Edge { from: usize, to: usize },
}

/// The conjuncts of a trace formula that come from one source.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TracePart {
    pub source: Source,
    pub conjuncts: Vec<Conjunct>,
}

/// The paths of a counterexample tree with their copies and trace formulas.
pub struct TraceFormulas<'a> {
    pub(super) game: &'a Game,
    predicates: &'a Predicates,
    abstract_game: &'a AbstractGame,
    tree: &'a CounterexampleTree,
    paths: Vec<Vec<usize>>,
    /// The copy of the variables at (node, path).
    copies: BTreeMap<(usize, usize), CopyId>,
    /// The shared copy of the observable variables at a node.
    shared: BTreeMap<usize, CopyId>,
    /// Whether knowledge sets are written factored (see [`TraceFormulas::factor_knowledge`]).
    factored: bool,
}

impl<'a> TraceFormulas<'a> {
    /// The trace formulas of `tree`. `predicates` may have grown since the abstract
    /// game was built (the REPL keeps the predicates the tree's iteration added): a
    /// knowledge set reads only the predicates its bit vectors have bits for.
    pub fn new(
        game: &'a Game,
        predicates: &'a Predicates,
        abstract_game: &'a AbstractGame,
        tree: &'a CounterexampleTree,
    ) -> Self {
        let paths = tree.paths();
        let mut copies = BTreeMap::new();
        let mut shared = BTreeMap::new();
        let mut next = FIRST_TREE_COPY;
        for (index, path) in paths.iter().enumerate() {
            for &node in path {
                copies.insert((node, index), next);
                next += 1;
            }
        }
        for node in 0..tree.len() {
            shared.insert(node, next);
            next += 1;
        }
        TraceFormulas { game, predicates, abstract_game, tree, paths, copies, shared, factored: false }
    }

    /// Every path from the root to a leaf: one trace per sequence of system choices.
    pub fn paths(&self) -> &[Vec<usize>] {
        &self.paths
    }

    /// The copy of the variables at `node` on path `path`.
    pub fn copy(&self, node: usize, path: usize) -> CopyId {
        self.copies[&(node, path)]
    }

    /// The copy of the observable variables at `node` that every path through it shares.
    pub fn shared(&self, node: usize) -> CopyId {
        self.shared[&node]
    }

    /// A trace named by the letters on its edges.
    pub fn name(&self, path: usize) -> String {
        let letters: Vec<String> = self.paths[path]
            .iter()
            .filter_map(|node| self.tree.nodes[*node].letter)
            .map(|letter| self.game.letter_name(&self.game.alphabet[letter]))
            .collect();
        if letters.is_empty() {
            "ε".to_string()
        } else {
            letters.join(" ")
        }
    }

    /// Whether `[s^a]` is written factored (`abstraction::knowledge_formula`) rather
    /// than as the disjunction of its bit vectors' conjunctions. Both are the same
    /// set; the factored one is smaller.
    pub fn factor_knowledge(&mut self, on: bool) {
        self.factored = on;
    }

    /// How many literals the knowledge sets of every node on every path have, written
    /// out vector by vector: the size of the tree formula's knowledge conjuncts.
    pub fn knowledge_literals(&self) -> usize {
        self.paths
            .iter()
            .flatten()
            .map(|node| {
                let set = &self.abstract_game.sets[self.tree.nodes[*node].set];
                set.vectors.iter().map(BitVector::len).sum::<usize>()
            })
            .sum()
    }

    /// `[s^a]` of a node's knowledge set: the disjunction of its bit vectors, factored
    /// or not (see [`TraceFormulas::factor_knowledge`]).
    pub fn knowledge(&self, node: usize) -> Formula {
        let set = &self.abstract_game.sets[self.tree.nodes[node].set];
        if self.factored {
            crate::abstraction::knowledge_formula(self.predicates, set)
        } else {
            Formula::or(set.vectors.iter().map(|bits| crate::abstraction::vector_formula(self.predicates, bits)))
        }
    }

    pub fn player(&self, node: usize) -> Player {
        self.abstract_game.sets[self.tree.nodes[node].set].player
    }

    /// The constraints of the node at `position` of path `path`.
    pub fn node_part(&self, path: usize, position: usize) -> TracePart {
        let node = self.paths[path][position];
        let copy = self.copy(node, path);
        let mut conjuncts = vec![
            Conjunct::Knowledge { set: self.tree.nodes[node].set, formula: self.knowledge(node), copy },
            Conjunct::Domain(copy),
            Conjunct::at(self.game.invariant(Time::Current), copy, copy),
            Conjunct::at(Formula::Turn(self.player(node)), copy, copy),
        ];
        if self.tree.nodes[node].leaf == Some(LeafKind::Unsafe) {
            conjuncts.push(Conjunct::at(self.game.unsafe_states(), copy, copy));
        }
        TracePart { source: Source::Node(node), conjuncts }
    }

    /// The transition from the node at `position` of path `path` to the next one.
    pub fn edge_part(&self, path: usize, position: usize) -> TracePart {
        let (from, to) = (self.paths[path][position], self.paths[path][position + 1]);
        let transition = match (self.player(from), self.tree.nodes[to].letter) {
            (Player::System, Some(letter)) => self.game.system_transition(letter),
            _ => self.game.environment_transition(),
        };
        let conjuncts = vec![Conjunct::at(transition, self.copy(from, path), self.copy(to, path))];
        TracePart { source: Source::Edge { from, to }, conjuncts }
    }

    /// The initial condition at the node at `position` of path `path`.
    pub fn init_part(&self, path: usize, position: usize) -> TracePart {
        let copy = self.copy(self.paths[path][position], path);
        TracePart { source: Source::Init, conjuncts: vec![Conjunct::at(self.game.init.clone(), copy, copy)] }
    }

    /// The trace formula of positions `from..to` of path `path`: each node's
    /// constraints and the transition to the next node, then, with `with_init`, that the
    /// first of them is initial. `from = 0`, `to = len` and `with_init` give the whole
    /// trace formula Φ_w (without the sharing of observable copies, which ties traces
    /// together in the tree formula).
    pub fn trace(&self, path: usize, from: usize, to: usize, with_init: bool) -> Vec<TracePart> {
        let mut parts = Vec::new();
        for position in from..to {
            parts.push(self.node_part(path, position));
            if position + 1 < to {
                parts.push(self.edge_part(path, position));
            }
        }
        if with_init && from < to {
            parts.push(self.init_part(path, from));
        }
        parts
    }
}
