//! Counterexample selection: where the environment's abstract strategy may choose among
//! several successors of lower rank, prefer one that the initial states can reach
//! along the path so far. The abstraction's may moves let an environment set reach
//! successors that none of its concrete states reach from `init` (four buckets filled
//! above 0.9 by one pour of at most 1); a tree through such a successor is spurious,
//! and refining it splits the initial class with many predicates, while a successor of
//! the same node that is reachable may make the whole tree genuine at once.
//!
//! Any choice among the successors of lower rank is a winning strategy of the
//! environment in the abstract game (see `CounterexampleTree::build_with`), so the tree
//! is a counterexample tree as the paper defines it. A check is the trace formula of
//! one path from the root, with `init`, and is exact (no models are read), so the
//! choice depends only on the game, the predicates and the abstract game.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use crate::abstraction::{knowledge_formula, AbstractGame, Predicates};
use crate::game::CounterexampleTree;
use crate::ir::{Formula, Game, Time};
use crate::smt::{Answer, CopyId, Encoder, Phase, SmtFormula, SmtSolver};

/// Chooses the child of a counterexample-tree node among candidates (see the module).
pub struct FeasibleChoice<'a> {
    game: &'a Game,
    predicates: &'a Predicates,
    abstract_game: &'a AbstractGame,
    encoder: Encoder<'a>,
    deadline: Option<Instant>,
    /// Whether the path from the root to the child of a node (its id) on a letter is
    /// feasible with `init`: `false` when no candidate was, or the path above was not.
    feasible: BTreeMap<(usize, Option<usize>), bool>,
    /// How many satisfiability checks the choices made.
    pub checks: usize,
}

impl<'a> FeasibleChoice<'a> {
    pub fn new(
        game: &'a Game,
        predicates: &'a Predicates,
        abstract_game: &'a AbstractGame,
        timeout: Option<Duration>,
    ) -> Self {
        FeasibleChoice {
            game,
            predicates,
            abstract_game,
            encoder: Encoder::new(game),
            deadline: timeout.map(|left| Instant::now() + left),
            feasible: BTreeMap::new(),
            checks: 0,
        }
    }

    fn time_left(&self) -> Option<Duration> {
        self.deadline.map(|deadline| deadline.saturating_duration_since(Instant::now()).max(Duration::from_millis(1)))
    }

    /// The constraints of a node labelled `set` at copy `copy`: its knowledge set, the
    /// domains and range invariants, whose turn it is, and for an unsafe set the unsafe
    /// states (an unsafe set is a leaf).
    fn node(&mut self, set: usize, copy: CopyId) -> Vec<SmtFormula> {
        let knowledge = &self.abstract_game.sets[set];
        let mut out = vec![
            self.encoder.formula(&knowledge_formula(self.predicates, knowledge), copy, copy),
            self.encoder.domain(copy),
            self.encoder.formula(&self.game.invariant(Time::Current), copy, copy),
            self.encoder.formula(&Formula::Turn(knowledge.player), copy, copy),
        ];
        if self.abstract_game.unsafe_sets[set] {
            out.push(self.encoder.formula(&self.game.unsafe_states(), copy, copy));
        }
        out
    }

    /// The transition from a node labelled `set` (copy `from`) by `letter` to copy `to`.
    fn edge(&mut self, set: usize, letter: Option<usize>, from: CopyId, to: CopyId) -> SmtFormula {
        let transition = match (self.abstract_game.sets[set].player, letter) {
            (crate::ir::Player::System, Some(letter)) => self.game.system_transition(letter),
            _ => self.game.environment_transition(),
        };
        self.encoder.formula(&transition, from, to)
    }

    /// The child of `parent` on `letter`, as an index into `candidates` (ordered by
    /// rank, then id): the first candidate whose path from the root is feasible with
    /// `init`; the first candidate when none is, or when the path to `parent` is
    /// already infeasible (nothing below it can be reached then).
    pub fn choose(
        &mut self,
        tree: &CounterexampleTree,
        parent: usize,
        letter: Option<usize>,
        candidates: &[usize],
    ) -> usize {
        let mut path = vec![parent];
        while let Some(up) = path.last().and_then(|node| tree.nodes[*node].parent) {
            path.push(up);
        }
        path.reverse();
        // Past the time limit no check is started: the choice only orders the trees
        // tried, and the caller finds the time limit at its next check.
        if self.deadline.is_some_and(|deadline| Instant::now() >= deadline) || crate::smt::interrupted() {
            return 0;
        }
        let infeasible_above = path.iter().any(|node| {
            let edge = tree.nodes[*node].parent.map(|up| (up, tree.nodes[*node].letter));
            edge.is_some_and(|edge| self.feasible.get(&edge) == Some(&false))
        });
        if infeasible_above {
            self.feasible.insert((parent, letter), false);
            return 0;
        }
        // The path to `parent` with `init`, then the edge on `letter`; each candidate is
        // tried in a scope of its own.
        let solver = SmtSolver::new(Phase::Analysis, self.time_left());
        solver.assert(&self.encoder.formula(&self.game.init, 0, 0));
        for (depth, node) in path.iter().enumerate() {
            let copy = depth as CopyId;
            for constraint in self.node(tree.nodes[*node].set, copy) {
                solver.assert(&constraint);
            }
            if let Some(child) = path.get(depth + 1) {
                let edge = self.edge(tree.nodes[*node].set, tree.nodes[*child].letter, copy, copy + 1);
                solver.assert(&edge);
            }
        }
        let (from, to) = (path.len() as CopyId - 1, path.len() as CopyId);
        let edge = self.edge(tree.nodes[parent].set, letter, from, to);
        solver.assert(&edge);
        for (index, &candidate) in candidates.iter().enumerate() {
            solver.push();
            for constraint in self.node(candidate, to) {
                solver.assert(&constraint);
            }
            self.checks += 1;
            // Unknown (the time limit) counts as infeasible: the choice only decides
            // which tree is tried first, never a verdict.
            let answer = solver.check();
            solver.pop();
            if answer == Answer::Sat {
                self.feasible.insert((parent, letter), true);
                return index;
            }
        }
        self.feasible.insert((parent, letter), false);
        0
    }
}
