//! Abstraction refinement on a reach game (`eventually φ`) when the environment wins
//! the abstract game: its strategy unfolded as a tree of lassos
//! (`CounterexampleTree::build_lasso`), the tree's finite part decided by the tree
//! formula as for safety. Unsatisfiable: spurious, refined by node formulas or an
//! interpolant. Satisfiable with every branch unsafe (or stuck): a genuine safety
//! counterexample, certified as one. Satisfiable with a loop: each loop is gone round
//! [`UNROLLINGS`] more times, one branch at a time, and a branch that cannot is
//! refined (a loop that makes progress, a counter that rises, cannot be gone round
//! forever); if every loop can, a tree steered off the sets that meet the goal is
//! confirmed, where it can be, as concrete runs whose loops come back to the state
//! they left ([`Engine::confirm_lasso`]): a certified unrealizable verdict. Otherwise
//! the run ends inconclusive (`lasso-unconfirmed`): never a guessed unrealizable.
//!
//! A tree of more than [`LASSO_TREE_LIMIT`] nodes (a system that sees little branches
//! on every letter at every round) is not decided as a whole: its branches are
//! refined one by one (`CounterexampleTree::lasso_branches`, at most
//! [`BRANCHES_TRIED`], loops gone round too), or the run ends
//! `counterexample-too-large`.

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use crate::abstraction::{AbstractGame, Interpretation};
use crate::game::{CounterexampleTree, LeafKind, Solution};
use crate::refine::{Analyser, Analysis};
use crate::smt::{interrupted, solver_calls, Phase};

use crate::certify::{Certificate, Evidence};

use super::{certificate, Engine, Inconclusive, Iteration, PhaseCost, Verdict};

/// How many more times a loop of a feasible lasso is gone round before refinement
/// gives up on it: a loop that raises a counter by one over a range of this many values
/// shows as infeasible.
const UNROLLINGS: usize = 12;

/// Lasso trees with more nodes than this are refined along one branch.
pub const LASSO_TREE_LIMIT: usize = 2_000;

/// At most this many of a tree's loops are gone round in one iteration.
const LOOPS_TRIED: usize = 32;

/// At most this many branches of a tree too large to decide are refined one by one.
const BRANCHES_TRIED: usize = 64;

/// What the analysis of a lasso tree concluded, with the time its refinement took and
/// the path refined when that was one branch, or one loop gone round.
struct LassoAnalysis {
    analysis: Analysis,
    refinement_seconds: f64,
    path: Option<CounterexampleTree>,
}

impl Engine {
    /// After a feasible lasso tree ([`Engine::last_tree`]): the environment's strategy
    /// from its root once more, steered off the sets that meet the goal and back where
    /// it was (`CounterexampleTree::build_lasso_avoiding`), as a concrete strategy that
    /// keeps the play out of the goal (`Analyser::confirmed_lasso`: each loop back to a
    /// state it had, one state at every node a loop returns to). The unrealizable
    /// verdict once the checker accepts its counter-strategy with loops;
    /// `lasso-unconfirmed` when that tree has no such strategy.
    fn confirm_lasso(&mut self, mut iteration: Iteration, timeout: Option<Duration>) -> Iteration {
        let (Some(abstract_game), Some(tree), Some(solution)) =
            (self.last_game.as_ref(), self.last_tree.as_ref(), self.last_solution.as_ref())
        else {
            return self.finish(iteration, Verdict::Inconclusive(Inconclusive::Internal("no lasso tree".to_string())));
        };
        let loops = tree.nodes.iter().filter(|node| matches!(node.leaf, Some(LeafKind::Loop(_)))).count();
        let branches = tree.nodes.iter().filter(|node| node.children.is_empty()).count();
        let unconfirmed = Verdict::Inconclusive(Inconclusive::LassoUnconfirmed { loops, branches });
        let Some(goal) = self.game.reach_goal().cloned() else { return self.finish(iteration, unconfirmed) };
        let started = Instant::now();
        let calls = solver_calls(Phase::Analysis);
        let (game, predicates) = (&self.game, &self.predicates);
        let Ok(interpretation) = Interpretation::new(game, predicates) else {
            return self.finish(iteration, unconfirmed);
        };
        // The tree refined so far prefers the unsafe attractor; the one confirmed keeps
        // off sets that meet the goal and goes back where it was where it can.
        let Some(avoid) = predicates.translate(&goal).map(|goal| crate::game::goal_meeting_sets(abstract_game, &goal))
        else {
            return self.finish(iteration, unconfirmed);
        };
        let root = tree.nodes.first().map_or(0, |node| node.set);
        let Some(steered) =
            CounterexampleTree::build_lasso_avoiding(abstract_game, solution, root, LASSO_TREE_LIMIT, Some(&avoid))
        else {
            return self.finish(iteration, unconfirmed);
        };
        let tree = &steered;
        let index = iteration.index;
        static NO_STOP: AtomicBool = AtomicBool::new(false);
        let (confirmed, _) = crate::smt::interruptible(&NO_STOP, || {
            crate::smt::in_fresh_context(|| {
                Analyser::new(game, predicates, abstract_game, &interpretation, tree, index, timeout)
                    .confirmed_lasso(&goal)
            })
        });
        iteration.costs.analysis.seconds += started.elapsed().as_secs_f64();
        iteration.costs.analysis.solver_calls += solver_calls(Phase::Analysis) - calls;
        if interrupted() || matches!(confirmed, Some(Analysis::Interrupted)) {
            return Self::interrupted(iteration);
        }
        let witness = match confirmed {
            Some(Analysis::Genuine(witness)) => witness,
            Some(Analysis::Unknown(reason)) => {
                iteration.explanation.push(format!("whether a loop is a concrete one is undecided: {reason}"));
                return self.finish(iteration, unconfirmed);
            }
            _ => {
                iteration.explanation.push(format!(
                    "the tree formula is satisfiable; {loops} of its {branches} branch(es) end in a loop that avoids the goal abstractly, each loop tried can be gone round {UNROLLINGS} more times, and no concrete strategy of the tree repeats its states round the loops"
                ));
                return self.finish(iteration, unconfirmed);
            }
        };
        // Per trace: where its loop returns to (the ancestor's position), if it loops.
        let positions: Vec<Option<usize>> = witness
            .traces
            .iter()
            .map(|trace| {
                let leaf = trace.last()?.node;
                let Some(LeafKind::Loop(ancestor)) = tree.nodes[leaf].leaf else { return None };
                trace.iter().position(|state| state.node == ancestor)
            })
            .collect();
        let started = Instant::now();
        let counter_strategy = certificate::counter_strategy(&self.game, abstract_game, tree, &witness);
        let mut certificate = Certificate::new(
            &self.game,
            Evidence::Unrealizable { counter_strategy: Some(counter_strategy), knowledge_strategy: None },
        )
        .with_reach(crate::certify::Reach::Lasso { loops: positions })
        .reading(self.dead_ends);
        let checked = super::check_certificate(&self.reckoning, &self.game, &mut certificate, self.remaining());
        iteration.costs.verification.seconds += started.elapsed().as_secs_f64();
        iteration.explanation.push(format!(
            "the environment keeps the play out of the goal round {loops} loop(s) whose concrete states repeat"
        ));
        // The tree of the verdict is the one confirmed.
        self.last_tree = Some(steered);
        self.unrealizable(iteration, certificate, checked.map(|_| ()), witness)
    }

    /// Steps 3 and 4 of an iteration on a reach game the environment wins abstractly.
    pub(super) fn reach_counterexample(
        &mut self,
        mut iteration: Iteration,
        abstract_game: AbstractGame,
        interpretation: Interpretation,
        solution: Solution,
        timeout: Option<Duration>,
    ) -> Iteration {
        let index = iteration.index;
        let root = abstract_game.initial.iter().copied().find(|id| !solution.winning_for_system(*id)).unwrap_or(0);
        let whole = CounterexampleTree::build_lasso(&abstract_game, &solution, root, LASSO_TREE_LIMIT);
        let one_branch = whole.is_none();
        let (tree, branches) = match whole {
            Some(tree) => (tree, Vec::new()),
            None => {
                let branches = CounterexampleTree::lasso_branches(&abstract_game, &solution, root, BRANCHES_TRIED);
                (branches.first().cloned().unwrap_or(CounterexampleTree { nodes: Vec::new() }), branches)
            }
        };
        iteration.tree_size = Some(tree.len());
        let started = Instant::now();
        let analysis_calls = solver_calls(Phase::Analysis);
        let refinement_calls = solver_calls(Phase::Refinement);
        let (game, predicates) = (&self.game, &self.predicates);
        let deadline = timeout.map(|left| Instant::now() + left);
        // As for safety: the tree formula in one z3 context, each refinement (whose node
        // formulas follow z3's models) in a fresh one, inside an interruptible run whose
        // watcher stops a tactic past the time limit.
        static NO_STOP: AtomicBool = AtomicBool::new(false);
        macro_rules! analyser {
            ($tree:expr) => {
                Analyser::new(game, predicates, &abstract_game, &interpretation, $tree, index, timeout)
            };
        }
        // One path refined: `None` when it is feasible, or nothing new came of it.
        let refine_path = |path: CounterexampleTree| -> Option<LassoAnalysis> {
            let (analysis, refinement_seconds) = crate::smt::in_fresh_context(|| {
                let mut analyser = analyser!(&path);
                let analysis = analyser.refine_infeasible();
                (analysis, analyser.refinement_seconds)
            });
            // A path whose atoms are all predicates already says nothing new; another
            // may (a whole tree's refinement would end `no-new-predicate` on it).
            let new = |atom: &crate::ir::Formula| {
                predicates.key_of(atom).is_some_and(|(key, _)| predicates.index_of(&key).is_none())
            };
            match analysis? {
                Analysis::Spurious { found, .. } if !found.iter().any(|found| new(&found.formula)) => None,
                analysis => Some(LassoAnalysis { analysis, refinement_seconds, path: Some(path) }),
            }
        };
        // Each loop leaf's branch gone round more often, until one is infeasible.
        let go_round = |tree: &CounterexampleTree| -> Option<LassoAnalysis> {
            let leaves = (0..tree.len()).filter(|node| matches!(tree.nodes[*node].leaf, Some(LeafKind::Loop(_))));
            for leaf in leaves.take(LOOPS_TRIED) {
                if interrupted() || deadline.is_some_and(|deadline| Instant::now() >= deadline) {
                    break;
                }
                if let Some(found) = tree.unrolled(leaf, UNROLLINGS).and_then(refine_path) {
                    return Some(found);
                }
            }
            None
        };
        let (outcome, _) = crate::smt::interruptible(&NO_STOP, || {
            if one_branch {
                let too_large = || {
                    Analysis::Spurious {
                    kind: crate::refine::RefinementKind::Precondition,
                    found: Vec::new(),
                    explanation: vec![format!(
                        "the environment's strategy unfolds into more than {LASSO_TREE_LIMIT} nodes; the {} branch(es) of it tried are feasible, loops gone round {UNROLLINGS} more times too",
                        branches.len()
                    )],
                }
                };
                for branch in &branches {
                    if interrupted() || deadline.is_some_and(|deadline| Instant::now() >= deadline) {
                        break;
                    }
                    if let Some(found) = refine_path(branch.clone()).or_else(|| go_round(branch)) {
                        return found;
                    }
                }
                return LassoAnalysis { analysis: too_large(), refinement_seconds: 0.0, path: None };
            }
            match crate::smt::in_fresh_context(|| analyser!(&tree).genuine()) {
                Some(Analysis::Genuine(witness)) if tree.has_loop() => go_round(&tree).unwrap_or(LassoAnalysis {
                    analysis: Analysis::Genuine(witness),
                    refinement_seconds: 0.0,
                    path: None,
                }),
                Some(analysis) => LassoAnalysis { analysis, refinement_seconds: 0.0, path: None },
                None => crate::smt::in_fresh_context(|| {
                    let mut analyser = analyser!(&tree);
                    let analysis = analyser.refine();
                    LassoAnalysis { analysis, refinement_seconds: analyser.refinement_seconds, path: None }
                }),
            }
        });
        let LassoAnalysis { analysis, refinement_seconds, path } = outcome;
        iteration.costs.analysis = PhaseCost {
            seconds: started.elapsed().as_secs_f64() - refinement_seconds,
            solver_calls: solver_calls(Phase::Analysis) - analysis_calls,
        };
        iteration.costs.refinement =
            PhaseCost { seconds: refinement_seconds, solver_calls: solver_calls(Phase::Refinement) - refinement_calls };
        if interrupted() || matches!(analysis, Analysis::Interrupted) {
            return Self::interrupted(iteration);
        }
        let loops = tree.nodes.iter().filter(|node| matches!(node.leaf, Some(LeafKind::Loop(_)))).count();
        let branches = tree.nodes.iter().filter(|node| node.children.is_empty()).count();
        self.last_game = Some(abstract_game);
        self.last_solution = Some(solution);
        // The path refined, where that was one branch or a loop gone round.
        self.last_tree = Some(path.unwrap_or(tree));
        match analysis {
            Analysis::Genuine(_) if loops > 0 && !one_branch => self.confirm_lasso(iteration, timeout),
            Analysis::Genuine(_) if loops > 0 => {
                iteration.explanation.push(format!(
                    "the tree formula is satisfiable; {loops} of its {branches} branch(es) end in a loop that avoids the goal abstractly, and each loop tried can be gone round {UNROLLINGS} more times"
                ));
                self.finish(iteration, Verdict::Inconclusive(Inconclusive::LassoUnconfirmed { loops, branches }))
            }
            // One branch is no counterexample tree: it is never genuine, and when nothing
            // new comes of it the tree is too large to decide.
            analysis => self.analysed(iteration, analysis, one_branch.then_some(LASSO_TREE_LIMIT)),
        }
    }
}
