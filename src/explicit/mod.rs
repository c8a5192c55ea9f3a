//! An explicit-state solver for FINITE games (every input bool, enum or `int[lo..hi]`):
//! it enumerates the concrete states, builds the knowledge-based subset construction
//! and solves the resulting safety game by a greatest fixpoint. It shares nothing with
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
use crate::ir::{Formula, Game, Player, Rational, Role, Sort, Time};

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
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct KnowledgeSet {
    pub turn: Player,
    pub states: Vec<Vec<Value>>,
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
    /// Whether the system wins from each knowledge set.
    pub winning: Vec<bool>,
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

struct Solver<'g> {
    game: &'g Game,
    space: Space,
    obs: Vec<u32>,
    unsafe_: Vec<bool>,
    env_transition: Formula,
    env_succ: Vec<Option<Vec<StateId>>>,
    /// The distinct input parts of combos, for enumerating environment successors.
    input_parts: Vec<usize>,
}

impl Solver<'_> {
    fn values(&self, state: StateId) -> &[Value] {
        &self.space.assignments[state as usize / 2]
    }

    fn env_successors(&mut self, state: StateId) -> &[StateId] {
        let index = state as usize;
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
    fn system_successor(&self, state: StateId, letter: usize) -> Option<StateId> {
        let mut combo = state as usize / 2;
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
    fn split(&self, states: impl IntoIterator<Item = StateId>) -> Vec<Vec<StateId>> {
        let mut classes: BTreeMap<u32, BTreeSet<StateId>> = BTreeMap::new();
        for state in states {
            classes.entry(self.obs[state as usize]).or_default().insert(state);
        }
        classes.into_values().map(|class| class.into_iter().collect()).collect()
    }
}

/// Solves a finite game explicitly. See the module comment.
pub fn solve(game: &Game, limits: Limits) -> Result<ExplicitResult, ExplicitError> {
    let space = Space::new(game, &limits)?;
    let states = space.combos * 2;

    // Observations, unsafety and initiality of every concrete state, eagerly: the
    // state space is bounded by `limits`, and each costs a few formula evaluations.
    let mut obs_ids: HashMap<Vec<u32>, u32> = HashMap::new();
    let mut obs = Vec::with_capacity(states);
    let mut unsafe_ = Vec::with_capacity(states);
    let mut initial_states = Vec::new();
    let unsafe_formula = game.unsafe_states();
    let init = Formula::and([game.init.clone(), game.invariant(Time::Current)]);
    for combo in 0..space.combos {
        for turn in [Player::System, Player::Environment] {
            let key = observation(game, &space, combo, turn);
            let next_id = obs_ids.len() as u32;
            obs.push(*obs_ids.entry(key).or_insert(next_id));
            let valuation = Valuation::current(&space.assignments[combo], turn);
            unsafe_.push(eval_formula(&unsafe_formula, &valuation));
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
        if set.iter().any(|&s| solver.unsafe_[s as usize]) {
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
                    let Some(post) =
                        set.iter().map(|&s| solver.system_successor(s, letter)).collect::<Option<Vec<StateId>>>()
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
                    post.extend(solver.env_successors(s).iter().copied());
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
    let realizable = initial.iter().all(|&id| winning[id]);
    let strategy = realizable.then(|| {
        edges
            .iter()
            .enumerate()
            .filter(|&(id, _)| winning[id])
            .filter_map(|(id, edge)| match edge {
                Edges::System(moves) => moves
                    .iter()
                    .find(|(_, targets)| targets.iter().all(|&t| winning[t]))
                    .map(|&(letter, _)| (id, letter)),
                _ => None,
            })
            .collect()
    });
    let knowledge_sets = sets
        .iter()
        .map(|set| KnowledgeSet {
            turn: set.first().map_or(Player::System, |&s| turn_of(s)),
            states: {
                // Sorted by value, so that equal sets built elsewhere compare equal.
                let mut states: Vec<Vec<Value>> = set.iter().map(|&s| solver.values(s).to_vec()).collect();
                states.sort();
                states
            },
        })
        .collect();
    Ok(ExplicitResult {
        verdict: if realizable { Verdict::Realizable } else { Verdict::Unrealizable },
        concrete_states: states,
        knowledge_sets,
        initial,
        winning,
        dead_ends,
        mixed_guard_sets,
        strategy,
    })
}

/// Checks a `Realizable` result's strategy from scratch: starting from the
/// observation classes of the initial states, following the chosen letter in system
/// sets and every successor class in environment sets, every reached knowledge set
/// must be safe and have a choice whose move exists from each of its states. Unlike
/// [`solve`], successors are found by evaluating `system_transition` and
/// `environment_transition` against every candidate next state.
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
    let classes = |turn: Player, states: BTreeSet<Vec<Value>>| -> Vec<KnowledgeSet> {
        let mut by_obs = BTreeMap::new();
        for values in states {
            let (_, seen, predicates) = observe(&values, turn);
            by_obs.entry((seen, predicates)).or_insert_with(Vec::new).push(values);
        }
        by_obs.into_values().map(|states| KnowledgeSet { turn, states }).collect()
    };
    let init = Formula::and([game.init.clone(), game.invariant(Time::Current)]);
    let unsafe_formula = game.unsafe_states();
    let mut todo = Vec::new();
    for turn in [Player::System, Player::Environment] {
        let initial: BTreeSet<Vec<Value>> = all
            .iter()
            .filter(|values| eval_formula(&init, &Valuation::current(values, turn)))
            .map(|values| (*values).clone())
            .collect();
        todo.extend(classes(turn, initial));
    }
    let env_transition = game.environment_transition();
    let mut seen: BTreeSet<(bool, Vec<Vec<Value>>)> = BTreeSet::new();
    while let Some(set) = todo.pop() {
        let key = (set.turn == Player::Environment, set.states.clone());
        if !seen.insert(key) {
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
        for values in &set.states {
            let successors: Vec<Vec<Value>> = all
                .iter()
                .filter(|next| eval_formula(&formula, &Valuation::new(values, next, set.turn)))
                .map(|next| (*next).clone())
                .collect();
            // A system move must exist from every state of the set (the guard holds).
            if set.turn == Player::System && successors.is_empty() {
                return Err(format!("the chosen letter is not allowed in state {values:?}"));
            }
            post.extend(successors);
        }
        todo.extend(classes(next_turn, post));
    }
    Ok(())
}

#[cfg(test)]
mod tests;
