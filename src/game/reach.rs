//! The finite abstract game with a reach objective (`eventually φ`, issue 27): the
//! system's attractor to the knowledge sets that lie surely in the goal (every cell of
//! the set implies it), inside the abstract safety winning region, with its layers as
//! ranks; the controller that follows the ranks down and the safety strategy after;
//! what a game built on demand needs next; and, when the environment wins, its
//! strategy unfolded as a tree until every branch is unsafe or repeats a knowledge set
//! of its own branch (a lasso).
//!
//! A set only partly in the goal does not count: the abstraction cannot tell which of
//! its plays have reached the goal, so this is sound for the system and may lose games
//! the system wins (the run then ends inconclusive, never unrealizable, unless the
//! environment's tree reaches unsafe states on every branch).

use crate::abstraction::{AbstractGame, Demand, PredicateFormula};
use crate::ir::Player;

use super::{controller_region, solve, CounterexampleTree, LeafKind, Solution, TreeNode, Winner};

/// Per knowledge set: whether it has states and every one of its cells implies the goal
/// (`goal` is the goal over the predicates: the goal's atoms are initial predicates).
pub fn goal_sets(game: &AbstractGame, goal: &PredicateFormula) -> Vec<bool> {
    game.sets.iter().map(|set| !set.vectors.is_empty() && set.vectors.iter().all(|bits| goal.eval(bits))).collect()
}

/// Per knowledge set: whether some cell of it meets the goal (over the predicates).
pub fn goal_meeting_sets(game: &AbstractGame, goal: &PredicateFormula) -> Vec<bool> {
    game.sets.iter().map(|set| set.vectors.iter().any(|bits| goal.eval(bits))).collect()
}

/// Solves the reach-avoid game: the safety solution (the environment's attractor of
/// the unsafe sets), then the system's attractor of the goal sets inside the safety
/// winning region. `goal[id]` says whether set `id` lies surely in the goal.
///
/// A set gets goal rank `k` when the system forces a goal set within k rounds while
/// staying out of the environment's attractor: goal sets have rank 0; a system set the
/// least k for which one of its letters has every successor of rank below k; an
/// environment set the least k above every successor's rank (one without moves, a dead
/// end or a set not built yet, has rank 1: a dead end is the environment's loss, and
/// an unbuilt set is counted as a win until built, as in the safety game).
pub fn solve_reach(game: &AbstractGame, goal: &[bool]) -> Solution {
    let safety = solve(game);
    let count = game.sets.len();
    let mut goal_rank: Vec<Option<usize>> = (0..count)
        .map(|id| (goal.get(id).copied().unwrap_or(false) && safety.rank[id].is_none()).then_some(0))
        .collect();
    let mut layer = 0;
    loop {
        layer += 1;
        let below = |successor: &usize, ranks: &[Option<usize>]| ranks[*successor].is_some_and(|r| r < layer);
        let mut added = Vec::new();
        for id in 0..count {
            if goal_rank[id].is_some() || safety.rank[id].is_some() {
                continue;
            }
            let moves = &game.moves[id];
            let forced = match game.sets[id].player {
                Player::System => moves.iter().any(|m| m.successors.iter().all(|s| below(s, &goal_rank))),
                Player::Environment => moves.iter().all(|m| m.successors.iter().all(|s| below(s, &goal_rank))),
            };
            if forced {
                added.push(id);
            }
        }
        if added.is_empty() {
            break;
        }
        for id in added {
            goal_rank[id] = Some(layer);
        }
    }
    // Above rank 0 the letter goes down the ranks (a move into built sets first, as in
    // the safety game); at a goal set, and at a set the controller meets only after the
    // goal, the safety strategy keeps the play safe.
    let strategy = (0..count)
        .map(|id| {
            if game.sets[id].player != Player::System || safety.rank[id].is_some() {
                return None;
            }
            let Some(rank) = goal_rank[id].filter(|rank| *rank > 0) else { return safety.strategy[id] };
            let down = |m: &&crate::abstraction::AbstractMove| {
                m.successors.iter().all(|s| goal_rank[*s].is_some_and(|r| r < rank))
            };
            let built = |m: &&crate::abstraction::AbstractMove| m.successors.iter().all(|s| game.explored[*s]);
            let moves = &game.moves[id];
            moves.iter().position(|m| down(&m) && built(&m)).or_else(|| moves.iter().position(|m| down(&m)))
        })
        .collect();
    let winner =
        if game.initial.iter().all(|id| goal_rank[*id].is_some()) { Winner::System } else { Winner::Environment };
    Solution { rank: safety.rank, winner, strategy, goal_rank: Some(goal_rank) }
}

/// [`super::demand`] for the reach game: an environment win is real at once (building
/// more only adds environment choices, which can only lower the system's attractor),
/// a system win once its controller reaches built sets only.
pub fn demand_reach(game: &AbstractGame, goal: &[bool], whole_game: bool) -> Demand {
    let solution = solve_reach(game, goal);
    if solution.winner == Winner::Environment {
        return if whole_game { Demand::Everything } else { Demand::Done };
    }
    let unbuilt: Vec<usize> = controller_region(game, &solution).into_iter().filter(|id| !game.explored[*id]).collect();
    if unbuilt.is_empty() {
        Demand::Done
    } else {
        Demand::Sets(unbuilt)
    }
}

/// The children of a node of set `set` in the environment's strategy of the reach game
/// (see [`CounterexampleTree::build_lasso`]): (letter, child set), one per letter at a
/// system set, one at an environment set. Outside the unsafe attractor a set on the
/// node's branch (`on_branch`) comes first: going back where it was is the simplest
/// way for the environment to avoid the goal forever, and a loop whose concrete
/// states repeat is one psg can confirm (`Analyser::confirmed_lasso`).
///
/// With `avoid` (the sets that meet the goal, [`goal_meeting_sets`]), a successor
/// outside them comes first, then one on the branch, whatever the ranks: the tree
/// psg tries to confirm as a concrete strategy that never reaches the goal.
fn lasso_children(
    game: &AbstractGame,
    solution: &Solution,
    set: usize,
    on_branch: impl Fn(usize) -> bool,
    avoid: Option<&[bool]>,
) -> Vec<(Option<usize>, usize)> {
    let own = solution.rank[set];
    let mut children = Vec::new();
    for abstract_move in &game.moves[set] {
        // Inside the unsafe attractor only successors of lower rank (the safety game's
        // strategy); outside it any successor the system does not win.
        let mut candidates: Vec<usize> = abstract_move
            .successors
            .iter()
            .copied()
            .filter(|s| !solution.winning_for_system(*s))
            .filter(|s| own.is_none_or(|own| solution.rank[*s].is_some_and(|r| r < own)))
            .collect();
        candidates.sort_by_key(|s| {
            let meets = avoid.map(|avoid| avoid.get(*s).copied().unwrap_or(true));
            let looping_first = meets.map(|_| !on_branch(*s));
            (meets, looping_first, solution.rank[*s].is_none(), solution.rank[*s], !on_branch(*s), *s)
        });
        if let Some(&child) = candidates.first() {
            children.push((abstract_move.letter, child));
            if game.sets[set].player == Player::Environment {
                break;
            }
        }
    }
    children
}

/// Why a node of set `set` whose branch holds `ancestors` (their sets and node ids) is
/// a leaf, if it is one.
fn lasso_leaf(
    game: &AbstractGame,
    set: usize,
    mut ancestors: impl Iterator<Item = (usize, usize)>,
) -> Option<LeafKind> {
    if game.unsafe_sets[set] {
        return Some(LeafKind::Unsafe);
    }
    if game.sets[set].player == Player::System && game.moves[set].is_empty() {
        return Some(LeafKind::NoMove);
    }
    ancestors.find(|(ancestor, _)| *ancestor == set).map(|(_, node)| LeafKind::Loop(node))
}

impl CounterexampleTree {
    /// The environment's strategy in the reach game unfolded from `root` (a set the
    /// system does not win): at a system node one child per letter, at an environment
    /// node one child, each a successor the system does not win either, those in the
    /// environment's attractor of the unsafe sets first (least rank, then id; inside
    /// it the ranks fall, so those branches end unsafe), then by id. A branch ends at
    /// an unsafe set, a system set without letters, or a set that an ancestor on the
    /// branch has already ([`LeafKind::Loop`]): every branch ends, as the sets are
    /// finitely many. `None` when the tree would have more than `limit` nodes.
    pub fn build_lasso(game: &AbstractGame, solution: &Solution, root: usize, limit: usize) -> Option<Self> {
        Self::build_lasso_avoiding(game, solution, root, limit, None)
    }

    /// [`CounterexampleTree::build_lasso`] with the environment's choices steered off
    /// the sets `avoid` says meet the goal and back onto its branch (see
    /// `lasso_children`): the tree to confirm as a concrete strategy.
    pub fn build_lasso_avoiding(
        game: &AbstractGame,
        solution: &Solution,
        root: usize,
        limit: usize,
        avoid: Option<&[bool]>,
    ) -> Option<Self> {
        let mut tree = CounterexampleTree { nodes: Vec::new() };
        tree.nodes.push(TreeNode { set: root, parent: None, letter: None, children: Vec::new(), leaf: None });
        let mut stack = vec![0usize];
        while let Some(node) = stack.pop() {
            let set = tree.nodes[node].set;
            let mut up = tree.nodes[node].parent;
            let ancestors = std::iter::from_fn(|| {
                let at = up?;
                up = tree.nodes[at].parent;
                Some((tree.nodes[at].set, at))
            });
            let leaf = lasso_leaf(game, set, ancestors);
            if leaf.is_some() {
                tree.nodes[node].leaf = leaf;
                continue;
            }
            let mut up = Some(node);
            let mut branch = std::collections::BTreeSet::new();
            while let Some(at) = up {
                branch.insert(tree.nodes[at].set);
                up = tree.nodes[at].parent;
            }
            for (letter, child_set) in lasso_children(game, solution, set, |s| branch.contains(&s), avoid) {
                let id = tree.nodes.len();
                if id >= limit {
                    return None;
                }
                tree.nodes.push(TreeNode {
                    set: child_set,
                    parent: Some(node),
                    letter,
                    children: Vec::new(),
                    leaf: None,
                });
                tree.nodes[node].children.push(id);
                stack.push(id);
            }
        }
        Some(tree)
    }

    /// The branches of the tree [`CounterexampleTree::build_lasso`] would make, each
    /// as a tree of its own (a path), at most `limit` of them, without making the
    /// tree: what refinement looks at when the tree is too large to decide. At a
    /// system node the letters whose child keeps out of the unsafe attractor come
    /// first (the system's tries; the goal is what they miss). A path is no
    /// counterexample tree (its system nodes lack letters): it can be refined, never
    /// found genuine.
    pub fn lasso_branches(game: &AbstractGame, solution: &Solution, root: usize, limit: usize) -> Vec<Self> {
        let mut branches = Vec::new();
        // Partial branches: (set, letter on the edge into it) from the root.
        let mut stack: Vec<Vec<(usize, Option<usize>)>> = vec![vec![(root, None)]];
        while let Some(branch) = stack.pop() {
            if branches.len() >= limit {
                break;
            }
            let Some(&(set, _)) = branch.last() else { continue };
            let ancestors = branch[..branch.len() - 1].iter().enumerate().rev().map(|(node, (set, _))| (*set, node));
            if let Some(leaf) = lasso_leaf(game, set, ancestors) {
                let mut path = CounterexampleTree { nodes: Vec::new() };
                for (node, &(set, letter)) in branch.iter().enumerate() {
                    let parent = node.checked_sub(1);
                    path.nodes.push(TreeNode { set, parent, letter, children: Vec::new(), leaf: None });
                    if let Some(parent) = parent {
                        path.nodes[parent].children.push(node);
                    }
                }
                if let Some(last) = path.nodes.last_mut() {
                    last.leaf = Some(leaf);
                }
                branches.push(path);
                continue;
            }
            let mut children = lasso_children(game, solution, set, |s| branch.iter().any(|(on, _)| *on == s), None);
            // Popped last first: the system's tries on top.
            children.sort_by_key(|(_, child)| std::cmp::Reverse(solution.rank[*child].is_none()));
            for (letter, child) in children.into_iter().rev() {
                let mut longer = branch.clone();
                longer.push((child, letter));
                stack.push(longer);
            }
        }
        branches
    }

    /// The branch of this tree that ends at `leaf`, a [`LeafKind::Loop`] node, as a tree
    /// of its own, with the loop (from the node after the ancestor it repeats down to
    /// the leaf) gone round `times` more times: the same sets and letters, each step an
    /// edge of the abstract game, as the loop starts and ends in the same set. What
    /// refinement looks at when the tree's finite part is feasible: a loop that makes
    /// progress (a counter that rises) cannot be gone round many times, and the path
    /// that goes round it too often is infeasible. A path is no counterexample tree
    /// (system nodes lack letters): it can be refined, never found genuine. `None` when
    /// `leaf` is not a loop leaf.
    pub fn unrolled(&self, leaf: usize, times: usize) -> Option<CounterexampleTree> {
        let Some(LeafKind::Loop(ancestor)) = self.nodes.get(leaf)?.leaf else { return None };
        let mut branch = vec![leaf];
        while let Some(parent) = self.nodes[*branch.last()?].parent {
            branch.push(parent);
        }
        branch.reverse();
        let start = branch.iter().position(|node| *node == ancestor)?;
        let segment: Vec<usize> = branch[start + 1..].to_vec();
        let mut path = CounterexampleTree { nodes: Vec::new() };
        let steps = branch.iter().copied().chain((0..times).flat_map(|_| segment.iter().copied()));
        for (position, node) in steps.enumerate() {
            let original = &self.nodes[node];
            let parent = position.checked_sub(1);
            path.nodes.push(TreeNode {
                set: original.set,
                parent,
                letter: original.letter,
                children: Vec::new(),
                leaf: None,
            });
            if let Some(parent) = parent {
                path.nodes[parent].children.push(position);
            }
        }
        let last = path.nodes.len() - 1;
        let loop_start = path.nodes.len() - 1 - segment.len();
        path.nodes[last].leaf = Some(LeafKind::Loop(loop_start));
        Some(path)
    }

    /// Whether some branch ends in a repeated set rather than an unsafe or stuck one.
    pub fn has_loop(&self) -> bool {
        self.nodes.iter().any(|node| matches!(node.leaf, Some(LeafKind::Loop(_))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::abstraction::{AbstractMove, BitVector, KnowledgeSet};

    fn set(player: Player) -> KnowledgeSet {
        KnowledgeSet { player, vectors: vec![BitVector::new(1)] }
    }

    /// A node as (set, letter into it, leaf).
    type Shape = (usize, Option<usize>, Option<LeafKind>);

    fn step(letter: Option<usize>, successors: Vec<usize>) -> AbstractMove {
        AbstractMove { letter, successors }
    }

    /// 0 (system) -a-> 1 (env) -> 2 (system, goal) -a-> 1; 0 -b-> 3 (env) -> 0.
    /// The environment set 1 may also go to 4 (system), which loops back to 1 by a.
    fn reach_game() -> AbstractGame {
        AbstractGame {
            sets: vec![
                set(Player::System),
                set(Player::Environment),
                set(Player::System),
                set(Player::Environment),
                set(Player::System),
            ],
            moves: vec![
                vec![step(Some(0), vec![1]), step(Some(1), vec![3])],
                vec![step(None, vec![2])],
                vec![step(Some(0), vec![1])],
                vec![step(None, vec![0])],
                vec![step(Some(0), vec![1])],
            ],
            unsafe_sets: vec![false; 5],
            explored: vec![true; 5],
            initial: vec![0],
            dead_ends: 0,
        }
    }

    #[test]
    fn the_system_goes_down_the_ranks_to_a_goal_set_and_stays_safe_after() {
        let game = reach_game();
        let goal = vec![false, false, true, false, false];
        let solution = solve_reach(&game, &goal);
        assert_eq!(solution.winner, Winner::System);
        assert_eq!(solution.goal_rank, Some(vec![Some(2), Some(1), Some(0), Some(3), Some(2)]));
        // Letter a goes down; b would go up to 3.
        assert_eq!(solution.strategy[0], Some(0));
        assert!((0..5).all(|id| solution.winning_for_system(id)));
        // Without a goal set the safety game alone is won, the reach game is not.
        let solution = solve_reach(&game, &[false; 5]);
        assert_eq!((solution.winner, solve(&game).winner), (Winner::Environment, Winner::System));
    }

    #[test]
    fn an_environment_choice_that_avoids_the_goal_loses_it_and_unfolds_into_a_lasso() {
        let mut game = reach_game();
        game.moves[1] = vec![step(None, vec![2, 4])];
        let goal = vec![false, false, true, false, false];
        let solution = solve_reach(&game, &goal);
        assert_eq!(solution.winner, Winner::Environment);
        assert_eq!(solution.goal_rank, Some(vec![None, None, Some(0), None, None]));
        let tree = CounterexampleTree::build_lasso(&game, &solution, 0, 100).expect("a small tree");
        // 0 -a-> 1 -> 4 -a-> 1 (repeats node 1), and 0 -b-> 3 -> 0 (repeats the root).
        let shape: Vec<(usize, Option<LeafKind>)> = tree.nodes.iter().map(|n| (n.set, n.leaf)).collect();
        assert_eq!(
            shape,
            vec![
                (0, None),
                (1, None),
                (3, None),
                (0, Some(LeafKind::Loop(0))),
                (4, None),
                (1, Some(LeafKind::Loop(1))),
            ]
        );
        assert!(tree.has_loop());
        assert!(CounterexampleTree::build_lasso(&game, &solution, 0, 3).is_none());
        // The same branches one by one, without the tree: a's, then b's.
        let branches = CounterexampleTree::lasso_branches(&game, &solution, 0, 100);
        let shapes: Vec<Vec<Shape>> =
            branches.iter().map(|branch| branch.nodes.iter().map(|n| (n.set, n.letter, n.leaf)).collect()).collect();
        assert_eq!(
            shapes,
            vec![
                vec![(0, None, None), (1, Some(0), None), (4, None, None), (1, Some(0), Some(LeafKind::Loop(1)))],
                vec![(0, None, None), (3, Some(1), None), (0, None, Some(LeafKind::Loop(0)))],
            ]
        );
        assert_eq!(branches[0].paths(), vec![vec![0, 1, 2, 3]]);
        assert_eq!(CounterexampleTree::lasso_branches(&game, &solution, 0, 1).len(), 1);
        // The loop 1 -> 4 -> 1 gone round twice more: 0 1 4 1 4 1 4 1.
        let path = tree.unrolled(5, 2).expect("a loop leaf");
        let sets: Vec<usize> = path.nodes.iter().map(|n| n.set).collect();
        assert_eq!(sets, vec![0, 1, 4, 1, 4, 1, 4, 1]);
        let letters: Vec<Option<usize>> = path.nodes.iter().map(|n| n.letter).collect();
        assert_eq!(letters, vec![None, Some(0), None, Some(0), None, Some(0), None, Some(0)]);
        assert_eq!(path.paths(), vec![(0..8).collect::<Vec<_>>()]);
        assert_eq!(path.nodes[7].leaf, Some(LeafKind::Loop(5)));
        // The loop back to the root, and a node that is no loop leaf.
        let sets: Vec<usize> = tree.unrolled(3, 1).expect("a loop").nodes.iter().map(|n| n.set).collect();
        assert_eq!(sets, vec![0, 3, 0, 3, 0]);
        assert!(tree.unrolled(4, 1).is_none());
    }

    #[test]
    fn a_goal_set_in_the_unsafe_attractor_does_not_count_and_unsafe_branches_come_first() {
        let mut game = reach_game();
        // Set 2 (the goal) is now unsafe; set 1 may go there or to 4.
        game.unsafe_sets[2] = true;
        game.moves[1] = vec![step(None, vec![4, 2])];
        let goal = vec![false, false, true, false, false];
        let solution = solve_reach(&game, &goal);
        assert_eq!(solution.goal_rank.as_ref().map(|ranks| ranks[2]), Some(None));
        assert_eq!(solution.winner, Winner::Environment);
        let tree = CounterexampleTree::build_lasso(&game, &solution, 0, 100).expect("a small tree");
        // At set 1 the unsafe set is taken rather than 4.
        assert!(tree.nodes.iter().any(|n| n.set == 2 && n.leaf == Some(LeafKind::Unsafe)));
        assert!(tree.nodes.iter().all(|n| n.set != 4));
    }

    #[test]
    fn an_unbuilt_set_counts_as_won_until_built_and_demand_asks_for_it() {
        let mut game = reach_game();
        game.moves[1].clear();
        game.explored[1] = false;
        let goal = vec![false; 5];
        assert_eq!(solve_reach(&game, &goal).winner, Winner::System);
        assert_eq!(demand_reach(&game, &goal, false), Demand::Sets(vec![1]));
        game.moves[1] = vec![step(None, vec![2])];
        game.explored[1] = true;
        assert_eq!(demand_reach(&game, &goal, false), Demand::Done);
        assert_eq!(demand_reach(&game, &goal, true), Demand::Everything);
    }
}
