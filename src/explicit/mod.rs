//! An explicit-state solver for FINITE games (every input bool, enum or `int[lo..hi]`):
//! it enumerates the concrete states, builds the knowledge-based subset construction
//! and solves the resulting safety game by a greatest fixpoint; with a reach goal
//! (`eventually φ`), each state of a knowledge set carries whether its play has reached
//! φ yet, and the system's attractor to the sets whose plays all have, computed inside
//! the safety fixpoint, is the winning region (reach-avoid: safe forever, also after
//! the goal). Büchi (`always eventually φ`) and co-Büchi (`eventually always φ`) games
//! are solved by the classic nested fixpoints over the sets, for games where every
//! input is observed always only ([`ExplicitError::PartialInformation`]): there every
//! knowledge set is one concrete state, so "the set is in φ" is "the play is in φ";
//! with larger sets the objective over the concrete play would need each state to
//! carry how its play has met φ since the last breakpoint, which this oracle does not
//! do. It shares nothing with
//! the abstraction-refinement engine except the IR and [`crate::ir::eval`], so it can
//! serve as the brute-force oracle in differential tests. [`check_strategy`] re-checks
//! a winning strategy with a second, formula-driven successor computation.
//!
//! The semantics are those of `docs/semantics.md` and `docs/language.md`.

pub mod generate;

use std::collections::{BTreeMap, BTreeSet, HashMap, VecDeque};
use std::fmt;

use num_bigint::BigInt;
use num_traits::ToPrimitive;

use crate::ir::eval::{eval_formula, Valuation, Value};
use crate::ir::{Formula, Game, Objective, Player, Rational, Role, Sort, Time};

/// Bounds that keep the oracle from running away on a model that is too big for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Concrete states (value combinations times the two turns).
    pub max_states: usize,
    /// Reachable knowledge sets (the subset construction can be exponential).
    pub max_knowledge_sets: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { max_states: 1_000_000, max_knowledge_sets: 100_000 }
    }
}

/// Why a game cannot be solved explicitly.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ExplicitError {
    /// A `real` or unbounded `int` variable.
    NotFinite { variable: String, sort: &'static str },
    /// The concrete state space is larger than `limit`.
    TooManyStates { states: BigInt, limit: usize },
    /// More than `limit` reachable knowledge sets.
    TooManyKnowledgeSets { limit: usize },
    /// A Büchi or co-Büchi game where some input is not observed always (see the module
    /// comment).
    PartialInformation { objective: &'static str, variable: String },
}

impl fmt::Display for ExplicitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExplicitError::NotFinite { variable, sort } => write!(
                f,
                "variable `{variable}` has the infinite sort {sort}; the explicit solver needs bool, enum or int[lo..hi]"
            ),
            ExplicitError::TooManyStates { states, limit } => write!(
                f,
                "the game has {states} concrete states, more than the limit of {limit}"
            ),
            ExplicitError::TooManyKnowledgeSets { limit } => {
                write!(f, "more than {limit} reachable knowledge sets")
            }
            ExplicitError::PartialInformation { objective, variable } => write!(
                f,
                "the explicit solver solves {objective} games only where every input is observed always, and `{variable}` is not"
            ),
        }
    }
}

impl std::error::Error for ExplicitError {}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Realizable,
    Unrealizable,
}

/// A knowledge set: concrete states (values indexed by `VarId`) of one player's turn
/// that the system cannot tell apart. `states` is sorted and free of repeats, so two
/// equal sets compare equal.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct KnowledgeSet {
    pub turn: Player,
    pub states: Vec<Vec<Value>>,
    /// For each state (same index): whether its play has reached the reach goal. All
    /// false in a game without one.
    pub reached: Vec<bool>,
}

#[derive(Debug, Clone)]
pub struct ExplicitResult {
    pub verdict: Verdict,
    /// The size of the enumerated concrete state space (both turns).
    pub concrete_states: usize,
    /// Every reachable knowledge set; ids below index this vector. Unsafe sets are
    /// not expanded (they lose whatever follows).
    pub knowledge_sets: Vec<KnowledgeSet>,
    /// The ids of the initial knowledge sets.
    pub initial: Vec<usize>,
    /// Whether the system wins from each knowledge set (with a reach goal: reach-avoid).
    pub winning: Vec<bool>,
    /// With a reach goal: each winning set's attractor layer (0 where every play of the
    /// set has reached the goal); with a Büchi goal its layer of the attractor to the
    /// goal sets that can move back into the region (0 for those); with a co-Büchi goal
    /// its level of the outer fixpoint (from 1; see [`solve`]); `None` for the others
    /// and in safety games.
    pub ranks: Vec<Option<usize>>,
    /// Reachable, safe environment knowledge sets with no successor: wins the system
    /// did not earn, usually a modelling mistake.
    pub dead_ends: usize,
    /// System knowledge sets in which some guard held in part of the set only. The
    /// checker's E0108 should make this 0; such a letter is treated as not allowed.
    pub mixed_guard_sets: usize,
    /// For `Realizable`: knowledge set id -> chosen letter index, for every winning
    /// system set.
    pub strategy: Option<BTreeMap<usize, usize>>,
}

impl ExplicitResult {
    pub fn knowledge_set_count(&self) -> usize {
        self.knowledge_sets.len()
    }
}

/// The finite domain of the game: every variable's values, and a mixed-radix encoding
/// of value combinations ("combos") as integers.
struct Space {
    domains: Vec<Vec<Value>>,
    strides: Vec<usize>,
    inputs: Vec<usize>,
    combos: usize,
    /// Every combo's values, materialised once (the state space is small by `Limits`).
    assignments: Vec<Vec<Value>>,
}

impl Space {
    fn new(game: &Game, limits: &Limits) -> Result<Space, ExplicitError> {
        let mut domains = Vec::new();
        for var in &game.variables {
            let domain = match (var.sort, &var.range) {
                (Sort::Bool, _) => vec![Value::Bool(false), Value::Bool(true)],
                (Sort::Enum(id), _) => {
                    let size = game.enums.get(id.0).map_or(0, |e| e.values.len());
                    (0..size).map(Value::Enum).collect()
                }
                (Sort::Int, Some((lo, hi))) => {
                    let (lo, hi) = (lo.ceil(), hi.floor());
                    let size = &hi - &lo + BigInt::from(1);
                    // Check before materialising: a range may be astronomically large.
                    if size > BigInt::from(limits.max_states) {
                        return Err(ExplicitError::TooManyStates { states: size * 2, limit: limits.max_states });
                    }
                    let size = size.to_usize().unwrap_or(0);
                    (0..size).map(|k| Value::Num(Rational::from_integer(&lo + BigInt::from(k)))).collect()
                }
                (Sort::Int, None) => return Err(ExplicitError::NotFinite { variable: var.name.clone(), sort: "int" }),
                (Sort::Real, _) => return Err(ExplicitError::NotFinite { variable: var.name.clone(), sort: "real" }),
            };
            domains.push(domain);
        }
        let mut total = BigInt::from(2);
        for domain in &domains {
            total *= domain.len();
        }
        // State ids are u32 (compact knowledge sets), so that bounds the limit too.
        let limit = limits.max_states.min(u32::MAX as usize);
        if total > BigInt::from(limit) {
            return Err(ExplicitError::TooManyStates { states: total, limit });
        }
        let mut strides = Vec::with_capacity(domains.len());
        let mut combos = 1usize;
        for domain in &domains {
            strides.push(combos);
            combos *= domain.len();
        }
        let assignments = (0..combos)
            .map(|combo| {
                domains
                    .iter()
                    .zip(&strides)
                    .map(|(domain, stride)| domain[(combo / stride) % domain.len()].clone())
                    .collect()
            })
            .collect();
        let inputs = game
            .variables
            .iter()
            .enumerate()
            .filter(|(_, var)| var.role == Role::Input)
            .map(|(index, _)| index)
            .collect();
        Ok(Space { domains, strides, inputs, combos, assignments })
    }

    fn digit(&self, combo: usize, var: usize) -> usize {
        (combo / self.strides[var]) % self.domains[var].len()
    }

    /// The part of a combo's code contributed by the inputs.
    fn input_part(&self, combo: usize) -> usize {
        self.inputs.iter().map(|&var| self.digit(combo, var) * self.strides[var]).sum()
    }
}

/// A concrete state id: `combo * 2 + turn`, turn 0 = system, 1 = environment.
type StateId = u32;

fn turn_of(state: StateId) -> Player {
    if state.is_multiple_of(2) {
        Player::System
    } else {
        Player::Environment
    }
}

fn state_id(combo: usize, turn: Player) -> StateId {
    // `Space::new` bounds 2 * combos by `max_states`, a usize; u32 is enough for any
    // state space the oracle can handle in memory.
    (combo * 2 + usize::from(turn == Player::Environment)) as StateId
}

/// What the system observes of a concrete state, as a hashable key: the turn, the
/// outputs, each input's value where its sensor holds, each predicate sensor's reading
/// where its condition holds.
fn observation(game: &Game, space: &Space, combo: usize, turn: Player) -> Vec<u32> {
    let values = &space.assignments[combo];
    let valuation = Valuation::current(values, turn);
    let mut key = vec![u32::from(turn == Player::Environment)];
    for (index, var) in game.variables.iter().enumerate() {
        if var.role == Role::Output {
            key.push(space.digit(combo, index) as u32);
        }
    }
    for sensor in &game.sensors {
        if eval_formula(&sensor.condition, &valuation) {
            key.push(space.digit(combo, sensor.var.0) as u32 + 1);
        } else {
            key.push(0);
        }
    }
    for sensor in &game.predicate_sensors {
        key.push(if !eval_formula(&sensor.condition, &valuation) {
            0
        } else if eval_formula(&sensor.predicate, &valuation) {
            2
        } else {
            1
        });
    }
    key
}

enum Edges {
    /// Per allowed letter: the successor knowledge sets.
    System(Vec<(usize, Vec<usize>)>),
    Environment(Vec<usize>),
    /// An unsafe set: not expanded.
    Unsafe,
}

/// A state of a knowledge set: a [`StateId`], plus `Solver::states` when the play has
/// reached the reach goal.
type Tagged = StateId;

struct Solver<'g> {
    game: &'g Game,
    space: Space,
    /// The number of concrete states (both turns): the offset of a reached tag.
    states: StateId,
    /// Whether each concrete state satisfies the goal (all false without one).
    goal: Vec<bool>,
    /// Whether states carry the reached tag (reach goals only).
    tagging: bool,
    obs: Vec<u32>,
    unsafe_: Vec<bool>,
    env_transition: Formula,
    env_succ: Vec<Option<Vec<StateId>>>,
    /// The distinct input parts of combos, for enumerating environment successors.
    input_parts: Vec<usize>,
}

impl Solver<'_> {
    fn base(&self, state: Tagged) -> StateId {
        state % self.states
    }

    fn reached(&self, state: Tagged) -> bool {
        state >= self.states
    }

    /// `next`, a successor of `from`, tagged: its play has reached the goal when that of
    /// `from` had or `next` is a goal state.
    fn tag(&self, from: Tagged, next: StateId) -> Tagged {
        if self.tagging && (self.reached(from) || self.goal[next as usize]) {
            next + self.states
        } else {
            next
        }
    }

    fn values(&self, state: Tagged) -> &[Value] {
        &self.space.assignments[self.base(state) as usize / 2]
    }

    fn env_successors(&mut self, state: Tagged) -> &[StateId] {
        let index = self.base(state) as usize;
        if self.env_succ[index].is_none() {
            let combo = index / 2;
            let output_part = combo - self.space.input_part(combo);
            let current = &self.space.assignments[combo];
            // Outputs keep their values (the frame in environment_transition would
            // reject anything else), so only the inputs are enumerated.
            let succ = self
                .input_parts
                .iter()
                .map(|part| output_part + part)
                .filter(|&next| {
                    let valuation = Valuation::new(current, &self.space.assignments[next], Player::Environment);
                    eval_formula(&self.env_transition, &valuation)
                })
                .map(|next| state_id(next, Player::System))
                .collect();
            self.env_succ[index] = Some(succ);
        }
        self.env_succ[index].as_deref().unwrap_or(&[])
    }

    /// The state a system move with `letter` leads to: the outputs set to the letter
    /// and the inputs it updates to their values (evaluated here); `None` when a new
    /// value is outside its variable's domain.
    fn system_successor(&self, state: Tagged, letter: usize) -> Option<StateId> {
        let mut combo = self.base(state) as usize / 2;
        let updates = self.game.updates_of(letter);
        if !updates.is_empty() {
            let valuation = Valuation::current(self.values(state), Player::System);
            let values: Vec<(usize, Value)> = updates
                .iter()
                .map(|update| (update.var.0, crate::ir::eval::eval_update(&update.value, &valuation)))
                .collect();
            for (var, value) in values {
                let index = self.space.domains[var].iter().position(|known| *known == value)?;
                combo -= self.space.digit(combo, var) * self.space.strides[var];
                combo += index * self.space.strides[var];
            }
        }
        for &(var, value) in &self.game.alphabet[letter].values {
            combo -= self.space.digit(combo, var.0) * self.space.strides[var.0];
            combo += value * self.space.strides[var.0];
        }
        Some(state_id(combo, Player::Environment))
    }

    /// Splits a set of states into observation classes, each sorted.
    fn split(&self, states: impl IntoIterator<Item = Tagged>) -> Vec<Vec<Tagged>> {
        let mut classes: BTreeMap<u32, BTreeSet<Tagged>> = BTreeMap::new();
        for state in states {
            classes.entry(self.obs[self.base(state) as usize]).or_default().insert(state);
        }
        classes.into_values().map(|class| class.into_iter().collect()).collect()
    }
}

/// Solves a finite game explicitly. See the module comment.
pub fn solve(game: &Game, limits: Limits) -> Result<ExplicitResult, ExplicitError> {
    full_information_for(game)?;
    let space = Space::new(game, &limits)?;
    let states = space.combos * 2;

    // Observations, unsafety and initiality of every concrete state, eagerly: the
    // state space is bounded by `limits`, and each costs a few formula evaluations.
    let mut obs_ids: HashMap<Vec<u32>, u32> = HashMap::new();
    let mut obs = Vec::with_capacity(states);
    let mut unsafe_ = Vec::with_capacity(states);
    let mut goal = Vec::with_capacity(states);
    let mut initial_states = Vec::new();
    let unsafe_formula = game.unsafe_states();
    let goal_formula = game.objective.goal().cloned().unwrap_or(Formula::Const(false));
    let init = Formula::and([game.init.clone(), game.invariant(Time::Current)]);
    for combo in 0..space.combos {
        for turn in [Player::System, Player::Environment] {
            let key = observation(game, &space, combo, turn);
            let next_id = obs_ids.len() as u32;
            obs.push(*obs_ids.entry(key).or_insert(next_id));
            let valuation = Valuation::current(&space.assignments[combo], turn);
            unsafe_.push(eval_formula(&unsafe_formula, &valuation));
            goal.push(eval_formula(&goal_formula, &valuation));
            if eval_formula(&init, &valuation) {
                initial_states.push(state_id(combo, turn));
            }
        }
    }
    let mut input_parts: Vec<usize> = (0..space.combos).map(|c| space.input_part(c)).collect();
    input_parts.sort_unstable();
    input_parts.dedup();
    let mut solver = Solver {
        game,
        space,
        states: states as StateId,
        goal,
        tagging: game.reach_goal().is_some(),
        obs,
        unsafe_,
        env_transition: game.environment_transition(),
        env_succ: vec![None; states],
        input_parts,
    };

    // Reachable knowledge sets, breadth first.
    let mut sets: Vec<Vec<StateId>> = Vec::new();
    let mut ids: HashMap<Vec<StateId>, usize> = HashMap::new();
    let mut queue = VecDeque::new();
    let mut intern = |set: Vec<StateId>,
                      sets: &mut Vec<Vec<StateId>>,
                      queue: &mut VecDeque<usize>|
     -> Result<usize, ExplicitError> {
        if let Some(&id) = ids.get(&set) {
            return Ok(id);
        }
        if sets.len() >= limits.max_knowledge_sets {
            return Err(ExplicitError::TooManyKnowledgeSets { limit: limits.max_knowledge_sets });
        }
        let id = sets.len();
        ids.insert(set.clone(), id);
        sets.push(set);
        queue.push_back(id);
        Ok(id)
    };
    let mut initial = Vec::new();
    // An initial state in the goal has reached it.
    let initial_states: Vec<Tagged> = initial_states
        .into_iter()
        .map(|s| if solver.tagging && solver.goal[s as usize] { s + solver.states } else { s })
        .collect();
    for class in solver.split(initial_states) {
        initial.push(intern(class, &mut sets, &mut queue)?);
    }
    let mut edges: Vec<Edges> = Vec::new();
    let mut dead_ends = 0;
    let mut mixed_guard_sets = 0;
    while let Some(id) = queue.pop_front() {
        debug_assert_eq!(id, edges.len());
        let set = sets[id].clone();
        let Some(&first) = set.first() else {
            edges.push(Edges::Environment(Vec::new()));
            continue;
        };
        if set.iter().any(|&s| solver.unsafe_[solver.base(s) as usize]) {
            edges.push(Edges::Unsafe);
            continue;
        }
        match turn_of(first) {
            Player::System => {
                let mut moves = Vec::new();
                let mut mixed = false;
                for (letter, guard) in game.system_guards.iter().enumerate() {
                    let holds = set
                        .iter()
                        .filter(|&&s| eval_formula(guard, &Valuation::current(solver.values(s), Player::System)))
                        .count();
                    if holds != set.len() {
                        mixed |= holds != 0;
                        continue;
                    }
                    let Some(post) = set
                        .iter()
                        .map(|&s| solver.system_successor(s, letter).map(|next| solver.tag(s, next)))
                        .collect::<Option<Vec<Tagged>>>()
                    else {
                        continue;
                    };
                    let mut targets = Vec::new();
                    for class in solver.split(post) {
                        targets.push(intern(class, &mut sets, &mut queue)?);
                    }
                    moves.push((letter, targets));
                }
                mixed_guard_sets += usize::from(mixed);
                edges.push(Edges::System(moves));
            }
            Player::Environment => {
                let mut post = BTreeSet::new();
                for &s in &set {
                    let successors = solver.env_successors(s).to_vec();
                    post.extend(successors.into_iter().map(|next| solver.tag(s, next)));
                }
                if post.is_empty() {
                    dead_ends += 1;
                }
                let mut targets = Vec::new();
                for class in solver.split(post) {
                    targets.push(intern(class, &mut sets, &mut queue)?);
                }
                edges.push(Edges::Environment(targets));
            }
        }
    }

    // Greatest fixpoint: start from "everything wins" and remove sets until stable.
    let mut winning = vec![true; sets.len()];
    let mut changed = true;
    while changed {
        changed = false;
        for id in 0..sets.len() {
            if !winning[id] {
                continue;
            }
            let wins = match &edges[id] {
                Edges::Unsafe => false,
                Edges::System(moves) => moves.iter().any(|(_, targets)| targets.iter().all(|&t| winning[t])),
                Edges::Environment(targets) => targets.iter().all(|&t| winning[t]),
            };
            if !wins {
                winning[id] = false;
                changed = true;
            }
        }
    }
    let mut ranks = vec![None; sets.len()];
    if game.reach_goal().is_some() {
        // Reach-avoid: the attractor to the sets whose plays have all reached the goal,
        // inside the safety region, layer by layer (each layer from the last one only,
        // so that a set's move leads to strictly lower layers).
        for (id, set) in sets.iter().enumerate() {
            if winning[id] && set.iter().all(|&s| solver.reached(s)) {
                ranks[id] = Some(0);
            }
        }
        let mut layer = 0;
        loop {
            layer += 1;
            let inside = |t: &usize, ranks: &[Option<usize>]| ranks[*t].is_some_and(|rank| rank < layer);
            let added: Vec<usize> = (0..sets.len())
                .filter(|&id| winning[id] && ranks[id].is_none())
                .filter(|&id| match &edges[id] {
                    Edges::Unsafe => false,
                    Edges::System(moves) => moves.iter().any(|(_, targets)| targets.iter().all(|t| inside(t, &ranks))),
                    // A dead end is lost by the environment, as for safety.
                    Edges::Environment(targets) => targets.iter().all(|t| inside(t, &ranks)),
                })
                .collect();
            if added.is_empty() {
                break;
            }
            for id in added {
                ranks[id] = Some(layer);
            }
        }
        for (id, rank) in ranks.iter().enumerate() {
            winning[id] = rank.is_some();
        }
    }
    // Whether every state of a set is in the goal (one state each, for Büchi and
    // co-Büchi: see `full_information_for`).
    let in_goal: Vec<bool> =
        sets.iter().map(|set| !set.is_empty() && set.iter().all(|&s| solver.goal[solver.base(s) as usize])).collect();
    // The controllable predecessor of `region`: a letter into it (system) or every move
    // into it (environment; a dead end is lost by the environment).
    let cpre = |id: usize, region: &dyn Fn(usize) -> bool| match &edges[id] {
        Edges::Unsafe => false,
        Edges::System(moves) => moves.iter().any(|(_, targets)| targets.iter().all(|&t| region(t))),
        Edges::Environment(targets) => targets.iter().all(|&t| region(t)),
    };
    match game.objective {
        Objective::Buchi { .. } => {
            // νZ. μY. (goal ∧ CPre(Z)) ∨ CPre(Y), from Z = the safety region: each round
            // the attractor to the goal sets that can move back into Z, until Z is stable.
            let mut region = winning.clone();
            loop {
                let mut layers: Vec<Option<usize>> = (0..sets.len())
                    .map(|id| (region[id] && in_goal[id] && cpre(id, &|t| region[t])).then_some(0))
                    .collect();
                let mut layer = 0;
                loop {
                    layer += 1;
                    let added: Vec<usize> = (0..sets.len())
                        .filter(|&id| region[id] && layers[id].is_none())
                        .filter(|&id| cpre(id, &|t| layers[t].is_some_and(|rank| rank < layer)))
                        .collect();
                    if added.is_empty() {
                        break;
                    }
                    for id in added {
                        layers[id] = Some(layer);
                    }
                }
                let next: Vec<bool> = layers.iter().map(Option::is_some).collect();
                ranks = layers;
                if next == region {
                    break;
                }
                region = next;
            }
            winning = region;
        }
        Objective::CoBuchi { .. } => {
            // μX. νY. (goal ∧ CPre(Y)) ∨ CPre(X): level i is X_i, the states that stay
            // in the goal inside X_i or move into X_{i-1}.
            let mut outer = vec![false; sets.len()];
            let mut level = 0;
            loop {
                level += 1;
                let mut inner = winning.clone();
                loop {
                    let next: Vec<bool> = (0..sets.len())
                        .map(|id| inner[id] && ((in_goal[id] && cpre(id, &|t| inner[t])) || cpre(id, &|t| outer[t])))
                        .collect();
                    if next == inner {
                        break;
                    }
                    inner = next;
                }
                if inner == outer {
                    break;
                }
                for id in 0..sets.len() {
                    if inner[id] && !outer[id] {
                        ranks[id] = Some(level);
                    }
                }
                outer = inner;
            }
            winning = outer;
        }
        Objective::Safety | Objective::Reach { .. } => {}
    }
    let realizable = initial.iter().all(|&id| winning[id]);
    // A winning letter: into winning sets, and with a reach goal into lower layers
    // (layer 0 stays in layer 0, whose plays have all reached the goal).
    let descends = |id: usize, targets: &[usize]| match game.objective {
        Objective::Safety => targets.iter().all(|&t| winning[t]),
        Objective::Reach { .. } => targets.iter().all(|&t| match (ranks[id], ranks[t]) {
            (Some(0), Some(0)) => true,
            (Some(rank), Some(target)) => target < rank,
            _ => false,
        }),
        // Büchi: down the layers, and from layer 0 (goal) anywhere in the region.
        Objective::Buchi { .. } => targets.iter().all(|&t| match (ranks[id], ranks[t]) {
            (Some(0), Some(_)) => true,
            (Some(rank), Some(target)) => target < rank,
            _ => false,
        }),
        // Co-Büchi: a lower level, or (in the goal) the same level.
        Objective::CoBuchi { .. } => {
            let Some(level) = ranks[id] else { return false };
            let below = targets.iter().all(|&t| ranks[t].is_some_and(|target| target < level));
            let stays = in_goal[id] && targets.iter().all(|&t| ranks[t].is_some_and(|target| target <= level));
            below || stays
        }
    };
    let strategy = realizable.then(|| {
        edges
            .iter()
            .enumerate()
            .filter(|&(id, _)| winning[id])
            .filter_map(|(id, edge)| match edge {
                Edges::System(moves) => {
                    moves.iter().find(|(_, targets)| descends(id, targets)).map(|&(letter, _)| (id, letter))
                }
                _ => None,
            })
            .collect()
    });
    let knowledge_sets = sets
        .iter()
        .map(|set| {
            // Sorted by value, so that equal sets built elsewhere compare equal.
            let states = set.iter().map(|&s| (solver.values(s).to_vec(), solver.reached(s))).collect();
            knowledge_set(set.first().map_or(Player::System, |&s| turn_of(s)), states)
        })
        .collect();
    Ok(ExplicitResult {
        verdict: if realizable { Verdict::Realizable } else { Verdict::Unrealizable },
        concrete_states: states,
        knowledge_sets,
        initial,
        winning,
        ranks,
        dead_ends,
        mixed_guard_sets,
        strategy,
    })
}

/// Büchi and co-Büchi games only where every input is observed always (see the module
/// comment).
fn full_information_for(game: &Game) -> Result<(), ExplicitError> {
    if !matches!(game.objective, Objective::Buchi { .. } | Objective::CoBuchi { .. }) {
        return Ok(());
    }
    match game.sensors.iter().find(|sensor| sensor.condition != Formula::Const(true)) {
        Some(sensor) => Err(ExplicitError::PartialInformation {
            objective: game.objective.name(),
            variable: game.var(sensor.var).name.clone(),
        }),
        None => Ok(()),
    }
}

/// A knowledge set of `turn` from its states and their reached tags, in one canonical
/// order.
fn knowledge_set(turn: Player, mut states: Vec<(Vec<Value>, bool)>) -> KnowledgeSet {
    states.sort();
    states.dedup();
    let (states, reached) = states.into_iter().unzip();
    KnowledgeSet { turn, states, reached }
}

/// Checks a `Realizable` result's strategy from scratch: starting from the
/// observation classes of the initial states, following the chosen letter in system
/// sets and every successor class in environment sets, every reached knowledge set
/// must be safe and have a choice whose move exists from each of its states. With a
/// reach goal, each state also carries whether its play has reached the goal, and no
/// cycle of the strategy's sets may pass only through sets with a play that has not:
/// by König's lemma such a cycle is a play that never reaches it. With a Büchi goal no
/// cycle may pass only through sets outside the goal, with a co-Büchi goal no set
/// outside the goal may lie on a cycle (sets are single states there). Unlike [`solve`],
/// successors are found by evaluating `system_transition` and `environment_transition`
/// against every candidate next state, and no rank is trusted.
pub fn check_strategy(game: &Game, result: &ExplicitResult) -> Result<(), String> {
    let strategy = result.strategy.as_ref().ok_or("the result has no strategy")?;
    let mut choice: HashMap<&KnowledgeSet, usize> = HashMap::new();
    for (&id, &letter) in strategy {
        let set = result.knowledge_sets.get(id).ok_or(format!("strategy names unknown knowledge set {id}"))?;
        choice.insert(set, letter);
    }
    let limits = Limits { max_states: result.concrete_states.max(2), max_knowledge_sets: usize::MAX };
    let space = Space::new(game, &limits).map_err(|e| e.to_string())?;
    let all: Vec<&Vec<Value>> = space.assignments.iter().collect();
    // An observation as values, computed directly from the sensor formulas.
    let observe = |values: &[Value], turn: Player| -> (Player, Vec<Option<Value>>, Vec<Option<bool>>) {
        let valuation = Valuation::current(values, turn);
        let mut seen: Vec<Option<Value>> = game
            .variables
            .iter()
            .enumerate()
            .filter(|(_, var)| var.role == Role::Output)
            .map(|(index, _)| Some(values[index].clone()))
            .collect();
        seen.extend(
            game.sensors
                .iter()
                .map(|sensor| eval_formula(&sensor.condition, &valuation).then(|| values[sensor.var.0].clone())),
        );
        let predicates = game
            .predicate_sensors
            .iter()
            .map(|sensor| {
                eval_formula(&sensor.condition, &valuation).then(|| eval_formula(&sensor.predicate, &valuation))
            })
            .collect();
        (turn, seen, predicates)
    };
    let classes = |turn: Player, states: BTreeSet<(Vec<Value>, bool)>| -> Vec<KnowledgeSet> {
        let mut by_obs = BTreeMap::new();
        for (values, reached) in states {
            let (_, seen, predicates) = observe(&values, turn);
            by_obs.entry((seen, predicates)).or_insert_with(Vec::new).push((values, reached));
        }
        by_obs.into_values().map(|states| knowledge_set(turn, states)).collect()
    };
    full_information_for(game).map_err(|error| error.to_string())?;
    let reach = game.reach_goal().is_some();
    let goal = game.objective.goal().cloned().unwrap_or(Formula::Const(false));
    let in_goal = |values: &[Value], turn: Player| reach && eval_formula(&goal, &Valuation::current(values, turn));
    let init = Formula::and([game.init.clone(), game.invariant(Time::Current)]);
    let unsafe_formula = game.unsafe_states();
    let mut todo = Vec::new();
    for turn in [Player::System, Player::Environment] {
        let initial: BTreeSet<(Vec<Value>, bool)> = all
            .iter()
            .filter(|values| eval_formula(&init, &Valuation::current(values, turn)))
            .map(|values| ((*values).clone(), in_goal(values, turn)))
            .collect();
        todo.extend(classes(turn, initial));
    }
    let env_transition = game.environment_transition();
    // The strategy's graph of knowledge sets, for the cycle check.
    let mut successors: BTreeMap<KnowledgeSet, Vec<KnowledgeSet>> = BTreeMap::new();
    while let Some(set) = todo.pop() {
        if successors.contains_key(&set) {
            continue;
        }
        for values in &set.states {
            if eval_formula(&unsafe_formula, &Valuation::current(values, set.turn)) {
                return Err(format!("reached an unsafe state {values:?} ({:?})", set.turn));
            }
        }
        let (next_turn, formula) = match set.turn {
            Player::System => {
                let letter =
                    *choice.get(&set).ok_or(format!("no choice for a reached knowledge set {:?}", set.states))?;
                if letter >= game.alphabet.len() {
                    return Err(format!("letter index {letter} out of range"));
                }
                (Player::Environment, game.system_transition(letter))
            }
            Player::Environment => (Player::System, env_transition.clone()),
        };
        let mut post = BTreeSet::new();
        for (values, &reached) in set.states.iter().zip(&set.reached) {
            let next: Vec<(Vec<Value>, bool)> = all
                .iter()
                .filter(|next| eval_formula(&formula, &Valuation::new(values, next, set.turn)))
                .map(|next| ((*next).clone(), reached || in_goal(next, next_turn)))
                .collect();
            // A system move must exist from every state of the set (the guard holds).
            if set.turn == Player::System && next.is_empty() {
                return Err(format!("the chosen letter is not allowed in state {values:?}"));
            }
            post.extend(next);
        }
        let next = classes(next_turn, post);
        todo.extend(next.iter().cloned());
        successors.insert(set, next);
    }
    let all_in_goal =
        |set: &KnowledgeSet| set.states.iter().all(|values| eval_formula(&goal, &Valuation::current(values, set.turn)));
    if let Objective::CoBuchi { .. } = game.objective {
        // No set outside the goal on a cycle: each such set must not reach itself again.
        for root in successors.keys().filter(|set| !all_in_goal(set)) {
            let mut seen: BTreeSet<&KnowledgeSet> = BTreeSet::new();
            let mut stack: Vec<&KnowledgeSet> = successors.get(root).map_or(Vec::new(), |next| next.iter().collect());
            while let Some(set) = stack.pop() {
                if set == root {
                    return Err(format!(
                        "a play can leave the goal infinitely often, through {:?} ({:?})",
                        root.states, root.turn
                    ));
                }
                if seen.insert(set) {
                    stack.extend(successors.get(set).map_or(&[][..], Vec::as_slice));
                }
            }
        }
    }
    let buchi = matches!(game.objective, Objective::Buchi { .. });
    if reach || buchi {
        // Depth-first over the sets with a play that has not reached the goal (Büchi:
        // the sets outside the goal).
        let pending = |set: &KnowledgeSet| {
            if buchi {
                !all_in_goal(set)
            } else {
                set.reached.iter().any(|reached| !reached)
            }
        };
        let mut finished: BTreeSet<&KnowledgeSet> = BTreeSet::new();
        for root in successors.keys().filter(|set| pending(set)) {
            if finished.contains(root) {
                continue;
            }
            let mut on_path: BTreeSet<&KnowledgeSet> = BTreeSet::from([root]);
            let mut stack: Vec<(&KnowledgeSet, usize)> = vec![(root, 0)];
            while let Some((set, next)) = stack.pop() {
                let children = successors.get(set).map_or(&[][..], Vec::as_slice);
                match children.get(next) {
                    None => {
                        on_path.remove(set);
                        finished.insert(set);
                    }
                    Some(child) => {
                        stack.push((set, next + 1));
                        if !pending(child) || finished.contains(child) {
                            continue;
                        }
                        if !on_path.insert(child) {
                            return Err(format!(
                                "a play can loop forever without {} the goal, through {:?} ({:?})",
                                if buchi { "visiting" } else { "reaching" },
                                child.states,
                                child.turn
                            ));
                        }
                        stack.push((child, 0));
                    }
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
