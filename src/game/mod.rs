//! Solving the finite abstract safety game: the environment's attractor of the unsafe
//! knowledge sets with ranks, the system's memoryless strategy on the rest, and, when
//! the environment wins, its rank-decreasing strategy unfolded into the abstract
//! counterexample tree (ACT) of the paper. The reach game (`eventually φ`) is in
//! `reach`.

mod reach;

pub use reach::{demand_reach, goal_meeting_sets, goal_sets, solve_reach};

use crate::abstraction::AbstractGame;
use crate::ir::Player;

/// Who wins the abstract game from its initial states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Winner {
    System,
    Environment,
}

/// The solution of an abstract game.
#[derive(Debug, Clone)]
pub struct Solution {
    /// The environment's rank of each knowledge set: `Some(r)` when the environment
    /// can force an unsafe set (or a system set without moves) within r rounds.
    pub rank: Vec<Option<usize>>,
    pub winner: Winner,
    /// For system sets outside the attractor: the index (into the set's moves) of the
    /// move the controller takes, the first whose successors all stay outside.
    pub strategy: Vec<Option<usize>>,
    /// In a reach game (`game::solve_reach`): the system's rank of each set, `Some(k)`
    /// when it forces a set surely in the goal within k rounds, staying safe. `None`
    /// for a safety game.
    pub goal_rank: Option<Vec<Option<usize>>>,
}

impl Solution {
    /// Whether the system wins from set `id`: outside the environment's attractor in a
    /// safety game, inside its own attractor of the goal in a reach game.
    pub fn winning_for_system(&self, id: usize) -> bool {
        match &self.goal_rank {
            Some(goal_rank) => goal_rank[id].is_some(),
            None => self.rank[id].is_none(),
        }
    }
}

/// Solves the safety game by a layered attractor computation.
pub fn solve(game: &AbstractGame) -> Solution {
    let count = game.sets.len();
    let mut rank: Vec<Option<usize>> = vec![None; count];
    for (id, slot) in rank.iter_mut().enumerate() {
        let stuck = game.sets[id].player == Player::System && game.moves[id].is_empty();
        if game.unsafe_sets[id] || stuck {
            *slot = Some(0);
        }
    }
    let mut layer = 0;
    loop {
        layer += 1;
        let mut added = Vec::new();
        for id in 0..count {
            if rank[id].is_some() {
                continue;
            }
            let in_attractor = |successor: &usize| rank[*successor].is_some_and(|r| r < layer);
            let forced = match game.sets[id].player {
                // The environment picks one successor class.
                Player::Environment => game.moves[id].iter().any(|m| m.successors.iter().any(in_attractor)),
                // Every letter leads (through some observation class) into the attractor.
                Player::System => {
                    !game.moves[id].is_empty() && game.moves[id].iter().all(|m| m.successors.iter().any(in_attractor))
                }
            };
            if forced {
                added.push(id);
            }
        }
        if added.is_empty() {
            break;
        }
        for id in added {
            rank[id] = Some(layer);
        }
    }
    // In a game built on demand, a move into sets whose moves are built is preferred:
    // it closes the controller's region sooner (in a complete game every set is built,
    // and this is the first safe move).
    let strategy = (0..count)
        .map(|id| {
            if rank[id].is_some() || game.sets[id].player != Player::System {
                return None;
            }
            let safe = |m: &&crate::abstraction::AbstractMove| m.successors.iter().all(|s| rank[*s].is_none());
            let built = |m: &&crate::abstraction::AbstractMove| m.successors.iter().all(|s| game.explored[*s]);
            let moves = &game.moves[id];
            moves.iter().position(|m| safe(&m) && built(&m)).or_else(|| moves.iter().position(|m| safe(&m)))
        })
        .collect();
    let winner = if game.initial.iter().all(|id| rank[*id].is_none()) { Winner::System } else { Winner::Environment };
    Solution { rank, winner, strategy, goal_rank: None }
}

/// The sets the controller can reach: from the initial sets, the chosen move at system
/// sets and every move at environment sets. In ascending order.
pub fn controller_region(game: &AbstractGame, solution: &Solution) -> std::collections::BTreeSet<usize> {
    let mut reached = std::collections::BTreeSet::new();
    let mut stack = game.initial.clone();
    while let Some(id) = stack.pop() {
        if !reached.insert(id) {
            continue;
        }
        match game.sets[id].player {
            Player::System => {
                if let Some(choice) = solution.strategy[id] {
                    stack.extend(game.moves[id][choice].successors.iter().copied());
                }
            }
            Player::Environment => {
                stack.extend(game.moves[id].iter().flat_map(|m| m.successors.iter().copied()));
            }
        }
    }
    reached
}

/// What a game built on demand needs next (see `abstraction::Demand`), as the part
/// built so far shows with an unbuilt set counted as a win for the system:
/// - the system wins, and its controller reaches built sets only: done, and the win is
///   real (a closed winning region of real moves);
/// - the system wins, but its controller reaches unbuilt sets: those, where the
///   optimistic answer may be wrong;
/// - the environment wins: that is real already, as building more only adds choices
///   for the environment, and every set of its counterexample tree is built (the
///   system's sets with every letter). Done, unless `whole_game` asks for the rest of
///   the game, so that the tree is the one of the whole game.
pub fn demand(game: &AbstractGame, whole_game: bool) -> crate::abstraction::Demand {
    use crate::abstraction::Demand;
    let solution = solve(game);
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

/// One node of the abstract counterexample tree.
#[derive(Debug, Clone)]
pub struct TreeNode {
    /// The knowledge set labelling the node.
    pub set: usize,
    pub parent: Option<usize>,
    /// The letter on the edge from the parent (for children of system nodes).
    pub letter: Option<usize>,
    pub children: Vec<usize>,
    /// Why the node is a leaf, when it is one.
    pub leaf: Option<LeafKind>,
}

/// Why a counterexample-tree node is a leaf.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LeafKind {
    /// Its knowledge set meets the unsafe states.
    Unsafe,
    /// A system set where no letter is allowed.
    NoMove,
    /// In a reach game's tree (`CounterexampleTree::build_lasso`): the set of the
    /// ancestor node given, so the branch can go round forever without the goal; the
    /// abstraction alone cannot say whether a concrete play does.
    Loop(usize),
}

/// The abstract counterexample tree: the environment's strategy from one losing
/// initial knowledge set against every system choice.
#[derive(Debug, Clone)]
pub struct CounterexampleTree {
    pub nodes: Vec<TreeNode>,
}

impl CounterexampleTree {
    /// Unfolds the rank-decreasing environment strategy from `root`. At a system node
    /// every allowed letter gets one child: the successor class of least rank (ties:
    /// the smallest id); at an environment node the single child is the successor of
    /// least rank.
    pub fn build(game: &AbstractGame, solution: &Solution, root: usize) -> CounterexampleTree {
        Self::build_with(game, solution, root, |_, _, _, _| 0)
    }

    /// Unfolds a rank-decreasing environment strategy from `root`, with `choose`
    /// picking a node's child where there is a choice. The candidates for the child on
    /// one move are the move's successors of lower rank than the node, least rank
    /// first, then by id; where there are two or more, `choose(tree, parent, letter,
    /// candidates)` is called with the tree built so far, the parent's node id and the
    /// move's letter, and returns the index of its pick in `candidates` (an index out
    /// of range counts as 0). Every such choice decreases the rank, so it is a winning
    /// strategy of the environment in the abstract game and the tree is a
    /// counterexample tree; `build` always takes the first candidate.
    pub fn build_with(
        game: &AbstractGame,
        solution: &Solution,
        root: usize,
        mut choose: impl FnMut(&CounterexampleTree, usize, Option<usize>, &[usize]) -> usize,
    ) -> CounterexampleTree {
        let mut tree = CounterexampleTree { nodes: Vec::new() };
        tree.nodes.push(TreeNode { set: root, parent: None, letter: None, children: Vec::new(), leaf: None });
        let mut stack = vec![0usize];
        while let Some(node) = stack.pop() {
            let set = tree.nodes[node].set;
            let player = game.sets[set].player;
            if game.unsafe_sets[set] {
                tree.nodes[node].leaf = Some(LeafKind::Unsafe);
                continue;
            }
            if player == Player::System && game.moves[set].is_empty() {
                tree.nodes[node].leaf = Some(LeafKind::NoMove);
                continue;
            }
            // Every set in the tree is in the attractor (the root is, and each child has
            // a lower rank than its parent), and by the definition of the rank every
            // letter of a system set, and the move of an environment set, has a
            // successor of lower rank; the least of them is what `build` takes.
            let rank = solution.rank[set];
            let lower = |successors: &[usize]| {
                let mut lower: Vec<usize> = successors
                    .iter()
                    .copied()
                    .filter(|s| solution.rank[*s].is_some_and(|r| rank.is_none_or(|own| r < own)))
                    .collect();
                lower.sort_by_key(|s| (solution.rank[*s], *s));
                lower.dedup();
                lower
            };
            let mut children = Vec::new();
            for abstract_move in &game.moves[set] {
                let candidates = lower(&abstract_move.successors);
                let pick = match candidates.len() {
                    0 => None,
                    1 => Some(0),
                    _ => Some(choose(&tree, node, abstract_move.letter, &candidates)),
                };
                if let Some(pick) = pick {
                    children.push((abstract_move.letter, candidates.get(pick).copied().unwrap_or(candidates[0])));
                }
                if player == Player::Environment {
                    break;
                }
            }
            for (letter, child_set) in children {
                let id = tree.nodes.len();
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
        // Children were pushed in stack order; keep them in letter order for output.
        tree
    }

    /// How many nodes [`CounterexampleTree::build`] would make from `root`, without
    /// making them (saturating): the tree of a system that sees little branches on
    /// every letter at every round, and is built only when it is small enough.
    pub fn size_of(game: &AbstractGame, solution: &Solution, root: usize) -> usize {
        // A set's subtree is the same wherever it occurs (`build` picks children by the
        // set alone), and children have lower ranks: sizes by increasing rank.
        let mut order: Vec<usize> = (0..game.sets.len()).filter(|id| solution.rank[*id].is_some()).collect();
        order.sort_by_key(|id| solution.rank[*id]);
        let mut size = vec![1usize; game.sets.len()];
        for &set in &order {
            if game.unsafe_sets[set] || (game.sets[set].player == Player::System && game.moves[set].is_empty()) {
                continue;
            }
            let mut total = 1usize;
            for (_, child) in Self::children(game, solution, set) {
                total = total.saturating_add(size[child]);
            }
            size[set] = total;
        }
        size.get(root).copied().unwrap_or(1)
    }

    /// The children `build` gives a node of set `set`: (letter, child set).
    fn children(game: &AbstractGame, solution: &Solution, set: usize) -> Vec<(Option<usize>, usize)> {
        let rank = solution.rank[set];
        let mut out = Vec::new();
        for abstract_move in &game.moves[set] {
            let least = abstract_move
                .successors
                .iter()
                .copied()
                .filter(|s| solution.rank[*s].is_some_and(|r| rank.is_none_or(|own| r < own)))
                .min_by_key(|s| (solution.rank[*s], *s));
            if let Some(child) = least {
                out.push((abstract_move.letter, child));
            }
            if game.sets[set].player == Player::Environment {
                break;
            }
        }
        out
    }

    /// One root-to-leaf path of the tree `build` would make, as a tree of its own: the
    /// one through the sets `sets` (from the root, each a child of the one before), and
    /// on from the last of them (or from where one is not a child of the one before)
    /// along the first letter's child. What refinement looks at when the whole tree is
    /// too large to build. It is not a counterexample tree (system nodes lack letters),
    /// so it can only be refined, never found genuine.
    pub fn along(game: &AbstractGame, solution: &Solution, sets: &[usize]) -> CounterexampleTree {
        let root = sets.first().copied().unwrap_or(0);
        let mut tree = CounterexampleTree { nodes: Vec::new() };
        tree.nodes.push(TreeNode { set: root, parent: None, letter: None, children: Vec::new(), leaf: None });
        let mut node = 0;
        let mut position = 1;
        loop {
            let set = tree.nodes[node].set;
            if game.unsafe_sets[set] {
                tree.nodes[node].leaf = Some(LeafKind::Unsafe);
                break;
            }
            if game.sets[set].player == Player::System && game.moves[set].is_empty() {
                tree.nodes[node].leaf = Some(LeafKind::NoMove);
                break;
            }
            let children = Self::children(game, solution, set);
            let wanted = sets.get(position).and_then(|next| children.iter().find(|(_, child)| child == next));
            position += 1;
            let Some(&(letter, child)) = wanted.or(children.first()) else { break };
            let id = tree.nodes.len();
            tree.nodes.push(TreeNode { set: child, parent: Some(node), letter, children: Vec::new(), leaf: None });
            tree.nodes[node].children.push(id);
            node = id;
        }
        tree
    }

    /// The root-to-leaf paths (the traces of the root), each as a list of node ids.
    pub fn paths(&self) -> Vec<Vec<usize>> {
        let mut out = Vec::new();
        let mut stack = vec![vec![0usize]];
        while let Some(path) = stack.pop() {
            let last = *path.last().unwrap_or(&0);
            if self.nodes[last].children.is_empty() {
                out.push(path);
                continue;
            }
            for child in self.nodes[last].children.iter().rev() {
                let mut next = path.clone();
                next.push(*child);
                stack.push(next);
            }
        }
        out
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::abstraction::{AbstractMove, BitVector, KnowledgeSet};

    fn set(player: Player) -> KnowledgeSet {
        KnowledgeSet { player, vectors: vec![BitVector::new(1)] }
    }

    /// 0 (system) -a-> 1 (env) -> 0 ; 0 -b-> 2 (env) -> 3 (system, unsafe)
    fn small_game() -> AbstractGame {
        AbstractGame {
            sets: vec![set(Player::System), set(Player::Environment), set(Player::Environment), set(Player::System)],
            moves: vec![
                vec![
                    AbstractMove { letter: Some(0), successors: vec![1] },
                    AbstractMove { letter: Some(1), successors: vec![2] },
                ],
                vec![AbstractMove { letter: None, successors: vec![0] }],
                vec![AbstractMove { letter: None, successors: vec![3] }],
                vec![],
            ],
            unsafe_sets: vec![false, false, false, true],
            explored: vec![true; 4],
            initial: vec![0],
            dead_ends: 0,
        }
    }

    #[test]
    fn the_system_avoids_the_bad_letter() {
        let solution = solve(&small_game());
        assert_eq!(solution.winner, Winner::System);
        assert_eq!(solution.strategy[0], Some(0));
        assert_eq!(solution.rank[2], Some(1));
        assert_eq!(solution.rank[0], None);
    }

    #[test]
    fn the_environment_wins_when_every_letter_loses() {
        let mut game = small_game();
        game.moves[1] = vec![AbstractMove { letter: None, successors: vec![3] }];
        let solution = solve(&game);
        assert_eq!(solution.winner, Winner::Environment);
        assert_eq!(solution.rank[0], Some(2));
        let tree = CounterexampleTree::build(&game, &solution, 0);
        // root, two env children, two unsafe leaves
        assert_eq!(tree.len(), 5);
        assert_eq!(tree.paths().len(), 2);
        assert!(tree.nodes.iter().filter(|n| n.children.is_empty()).all(|n| n.leaf == Some(LeafKind::Unsafe)));
    }

    /// 0 (system) -a-> 1 (env) -> 2, 3 (unsafe) or 4 (system) -a-> 1.
    fn game_with_a_choice() -> AbstractGame {
        AbstractGame {
            sets: vec![
                set(Player::System),
                set(Player::Environment),
                set(Player::System),
                set(Player::System),
                set(Player::System),
            ],
            moves: vec![
                vec![AbstractMove { letter: Some(0), successors: vec![1] }],
                vec![AbstractMove { letter: None, successors: vec![4, 3, 2] }],
                vec![],
                vec![],
                vec![AbstractMove { letter: Some(0), successors: vec![1] }],
            ],
            unsafe_sets: vec![false, false, true, true, false],
            explored: vec![true; 5],
            initial: vec![0],
            dead_ends: 0,
        }
    }

    #[test]
    fn build_with_offers_the_successors_of_lower_rank_and_takes_the_pick() {
        let game = game_with_a_choice();
        let solution = solve(&game);
        assert_eq!(solution.rank, vec![Some(2), Some(1), Some(0), Some(0), Some(2)]);
        let leaf = |tree: &CounterexampleTree| tree.nodes.last().map(|node| node.set);
        // Only where there are two candidates is the chooser asked, and set 4 (rank 2)
        // is never one: it would not decrease the rank.
        let mut asked = Vec::new();
        let tree = CounterexampleTree::build_with(&game, &solution, 0, |tree, parent, letter, candidates| {
            asked.push((tree.nodes[parent].set, letter, candidates.to_vec()));
            1
        });
        assert_eq!(asked, vec![(1, None, vec![2, 3])]);
        assert_eq!((tree.len(), leaf(&tree)), (3, Some(3)));
        assert_eq!(tree.nodes[2].leaf, Some(LeafKind::Unsafe));
        // `build` takes the first, and so does a pick out of range.
        assert_eq!(leaf(&CounterexampleTree::build(&game, &solution, 0)), Some(2));
        assert_eq!(leaf(&CounterexampleTree::build_with(&game, &solution, 0, |_, _, _, _| 7)), Some(2));
    }

    #[test]
    fn demand_names_the_unbuilt_sets_the_controller_reaches() {
        use crate::abstraction::Demand;
        let mut game = small_game();
        assert_eq!(demand(&game, false), Demand::Done);
        game.moves[1].clear();
        game.explored[1] = false;
        // Optimistically set 1 wins; the controller goes there, so it is needed.
        assert_eq!(demand(&game, false), Demand::Sets(vec![1]));
        game.explored[2] = false;
        game.moves[2].clear();
        // With both unbuilt, the first letter is still the choice.
        assert_eq!(demand(&game, false), Demand::Sets(vec![1]));
        // A built safe move is preferred to an unbuilt one.
        let mut game = small_game();
        game.moves[2] = vec![AbstractMove { letter: None, successors: vec![0] }];
        game.unsafe_sets[3] = false;
        game.moves[1].clear();
        game.explored[1] = false;
        assert_eq!(solve(&game).strategy[0], Some(1));
        assert_eq!(demand(&game, false), Demand::Done);
        // When the environment wins, that is the answer, or the whole game is asked for.
        let mut game = small_game();
        game.moves[1] = vec![AbstractMove { letter: None, successors: vec![3] }];
        assert_eq!(demand(&game, false), Demand::Done);
        assert_eq!(demand(&game, true), Demand::Everything);
    }

    /// The game built in one go, on demand, and on demand with the whole game asked
    /// for when the environment wins.
    fn built_three_ways(source: &str) -> (AbstractGame, AbstractGame, AbstractGame) {
        use crate::abstraction::{AbstractionLimits, Abstractor, Predicates};
        let (_, checked) = crate::check::check_source(source);
        let game = checked.game.expect("a checked game");
        let predicates = Predicates::initial(&game);
        let limits = || AbstractionLimits { max_states: 20_000, deadline: None };
        let whole = Abstractor::new(&game, &predicates, None).and_then(|mut a| a.build(limits())).expect("whole");
        let on_demand = |whole_game: bool| {
            Abstractor::new(&game, &predicates, None)
                .and_then(|mut a| a.build_on_demand(limits(), |g| demand(g, whole_game)))
                .expect("part")
        };
        (whole, on_demand(false), on_demand(true))
    }

    #[test]
    fn a_game_built_on_demand_has_the_whole_games_winner_and_is_part_of_it() {
        crate::smt::in_fresh_context(|| {
            let mut sources: Vec<String> =
                ["paper/example2.psg", "grid.psg", "lights.psg", "threshold_when.psg", "sensors/local.psg"]
                    .iter()
                    .map(|path| {
                        std::fs::read_to_string(format!("{}/examples/{path}", env!("CARGO_MANIFEST_DIR")))
                            .expect("example")
                    })
                    .collect();
            sources.extend((0..40).map(crate::explicit::generate::random_game));
            let (mut partial_wins, mut partial_losses) = (0, 0);
            for source in &sources {
                let (whole, partial, completed) = built_three_ways(source);
                let (whole_solution, partial_solution) = (solve(&whole), solve(&partial));
                assert_eq!(whole_solution.winner, partial_solution.winner, "{source}");
                assert_eq!(demand(&partial, false), crate::abstraction::Demand::Done);
                // Every built set is a set of the whole game with the same successors.
                let id_in_whole =
                    |id: usize| whole.sets.iter().position(|set| *set == partial.sets[id]).expect("a set");
                for id in (0..partial.sets.len()).filter(|id| partial.explored[*id]) {
                    let successors = |game: &AbstractGame, moves: &[AbstractMove]| {
                        moves
                            .iter()
                            .map(|m| (m.letter, m.successors.iter().map(|s| game.sets[*s].clone()).collect::<Vec<_>>()))
                            .collect::<Vec<_>>()
                    };
                    assert_eq!(
                        successors(&partial, &partial.moves[id]),
                        successors(&whole, &whole.moves[id_in_whole(id)]),
                        "set {id}"
                    );
                }
                if whole_solution.winner == Winner::Environment {
                    partial_losses += usize::from(!partial.is_complete());
                    // Asked for, the whole game is built, and numbered as in one go.
                    assert_eq!(whole.sets, completed.sets);
                    assert_eq!(whole.moves, completed.moves);
                    // The partial game's counterexample tree is one of the whole game: its
                    // sets are built, and losing there too.
                    let root = partial.initial.iter().copied().find(|id| partial_solution.rank[*id].is_some());
                    let tree =
                        CounterexampleTree::build(&partial, &partial_solution, root.expect("a losing initial set"));
                    for node in &tree.nodes {
                        assert!(partial.explored[node.set], "{source}");
                        assert!(!whole_solution.winning_for_system(id_in_whole(node.set)), "{source}");
                    }
                    continue;
                }
                partial_wins += usize::from(!partial.is_complete());
                // The controller reaches built sets only, and they win in the whole game.
                for id in controller_region(&partial, &partial_solution) {
                    assert!(partial.explored[id]);
                    assert!(whole_solution.winning_for_system(id_in_whole(id)));
                }
            }
            assert!(
                partial_wins > 0 && partial_losses > 0,
                "some games are left partly unbuilt: {partial_wins} {partial_losses}"
            );
        })
    }
}
