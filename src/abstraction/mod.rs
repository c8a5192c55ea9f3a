//! Predicate abstraction with knowledge-based subset construction: from the predicates
//! 𝒫, the reachable part of the finite abstract game whose states are knowledge sets
//! (non-empty sets of pairwise observation-equivalent bit vectors, one player's turn).
//! System moves are *must* moves (a letter is available in a knowledge set only if its
//! guard holds in all of it); environment moves are *may* moves (every observation
//! class of the post-image is a successor).

pub mod factor;
pub mod neighbours;
pub mod predicates;
#[cfg(test)]
mod tests;

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::ir::{Game, Player, Time};
use crate::smt::{Answer, Encoder, Phase, SmtFormula, SmtModel, SmtSolver};

pub use predicates::{Origin, Predicate, PredicateFormula, PredicateKey, Predicates};

/// A hasher for bit vectors and knowledge sets (words of bits, hashed by the million
/// in the abstraction): the multiply-rotate step of rustc's FxHash. Not resistant to
/// chosen collisions, which no input here can choose.
#[derive(Default, Clone, Copy)]
pub struct WordHasher(u64);

impl WordHasher {
    const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;

    fn add(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(Self::SEED);
    }
}

impl std::hash::Hasher for WordHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for chunk in &mut chunks {
            let mut word = [0u8; 8];
            word.copy_from_slice(chunk);
            self.add(u64::from_le_bytes(word));
        }
        for byte in chunks.remainder() {
            self.add(u64::from(*byte));
        }
    }

    fn write_u64(&mut self, word: u64) {
        self.add(word);
    }

    fn write_usize(&mut self, word: usize) {
        self.add(word as u64);
    }
}

/// Hash sets and maps with [`WordHasher`].
pub type FastSet<T> = HashSet<T, std::hash::BuildHasherDefault<WordHasher>>;
pub type FastMap<K, V> = HashMap<K, V, std::hash::BuildHasherDefault<WordHasher>>;

/// The truth values of every predicate in one abstract state: the paper's binary
/// vector s ∈ {0,1}^|𝒫|.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct BitVector {
    words: Vec<u64>,
    len: usize,
}

impl BitVector {
    pub fn new(len: usize) -> Self {
        BitVector { words: vec![0; len.div_ceil(64)], len }
    }

    pub fn from_bits(bits: &[bool]) -> Self {
        let mut out = BitVector::new(bits.len());
        for (index, bit) in bits.iter().enumerate() {
            out.set(index, *bit);
        }
        out
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn get(&self, index: usize) -> bool {
        self.words[index / 64] >> (index % 64) & 1 == 1
    }

    pub fn set(&mut self, index: usize, value: bool) {
        let mask = 1u64 << (index % 64);
        if value {
            self.words[index / 64] |= mask;
        } else {
            self.words[index / 64] &= !mask;
        }
    }

    /// `0`/`1` per predicate, in predicate order, as the paper writes them.
    /// The bits set in both.
    pub fn and(&self, other: &BitVector) -> BitVector {
        let words = self.words.iter().zip(&other.words).map(|(a, b)| a & b).collect();
        BitVector { words, len: self.len }
    }

    pub fn to_text(&self) -> String {
        (0..self.len).map(|index| if self.get(index) { '1' } else { '0' }).collect()
    }
}

/// An abstract state: a set of observation-equivalent bit vectors, and whose turn it is.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct KnowledgeSet {
    pub player: Player,
    /// Sorted, without repeats.
    pub vectors: Vec<BitVector>,
}

/// What the system observes of a bit vector: which predicates it sees and their values.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Observation {
    pub visible: BitVector,
    pub values: BitVector,
    /// Which sensors report in this state: one bit per input sensor, then one per
    /// predicate sensor. Getting a reading or not is itself information (the paper's
    /// observation is a projection onto the observed variables, so which variables
    /// are observed is part of it).
    pub active: BitVector,
}

/// An outgoing move of an abstract state.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AbstractMove {
    /// The letter for system moves; `None` for the environment.
    pub letter: Option<usize>,
    /// The successor knowledge sets (ids): for a system move normally one; for the
    /// environment, one per observation class of the post-image.
    pub successors: Vec<usize>,
}

/// The reachable abstract game.
#[derive(Debug, Clone, Default)]
pub struct AbstractGame {
    pub sets: Vec<KnowledgeSet>,
    pub moves: Vec<Vec<AbstractMove>>,
    pub unsafe_sets: Vec<bool>,
    /// Whether a set's moves are built (an unsafe set needs none). Only a game built on
    /// demand has unbuilt sets: environment sets that no controller needed yet.
    pub explored: Vec<bool>,
    pub initial: Vec<usize>,
    /// Environment knowledge sets with no successor (a loss for the environment).
    pub dead_ends: usize,
}

impl AbstractGame {
    pub fn edge_count(&self) -> usize {
        self.moves.iter().flatten().map(|m| m.successors.len()).sum()
    }

    /// Whether every set's moves are built.
    pub fn is_complete(&self) -> bool {
        self.explored.iter().all(|built| *built)
    }

    /// The same game with its sets numbered in breadth-first order from the initial
    /// sets (moves in order, successors in order). That is the order a complete build
    /// meets them in, so a game built on demand and then completed is numbered as if it
    /// had been built in one go.
    fn numbered_breadth_first(self) -> AbstractGame {
        let mut order: Vec<usize> = Vec::with_capacity(self.sets.len());
        let mut new_id: Vec<Option<usize>> = vec![None; self.sets.len()];
        let mut visit = |id: usize, order: &mut Vec<usize>| {
            if new_id[id].is_none() {
                new_id[id] = Some(order.len());
                order.push(id);
            }
        };
        for &id in &self.initial {
            visit(id, &mut order);
        }
        let mut next = 0;
        while next < order.len() {
            let id = order[next];
            next += 1;
            for successor in self.moves[id].iter().flat_map(|m| m.successors.iter()) {
                visit(*successor, &mut order);
            }
        }
        // Every set was met as a successor of a built set, so all are numbered; a set
        // that was not (none should be) keeps its place after the others.
        for id in 0..self.sets.len() {
            visit(id, &mut order);
        }
        let renumber = |id: &usize| new_id[*id].unwrap_or(*id);
        let mut numbered: Vec<(usize, KnowledgeSet, Vec<AbstractMove>, bool, bool)> = self
            .sets
            .into_iter()
            .zip(self.moves)
            .zip(self.unsafe_sets.into_iter().zip(self.explored))
            .enumerate()
            .map(|(id, ((set, mut moves), (unsafe_set, explored)))| {
                for m in &mut moves {
                    m.successors = m.successors.iter().map(renumber).collect();
                }
                (renumber(&id), set, moves, unsafe_set, explored)
            })
            .collect();
        numbered.sort_by_key(|entry| entry.0);
        let mut game = AbstractGame {
            initial: self.initial.iter().map(renumber).collect(),
            dead_ends: self.dead_ends,
            ..AbstractGame::default()
        };
        for (_, set, moves, unsafe_set, explored) in numbered {
            game.sets.push(set);
            game.moves.push(moves);
            game.unsafe_sets.push(unsafe_set);
            game.explored.push(explored);
        }
        game
    }
}

/// What a game built on demand needs next, as the game solver judges the part built so
/// far (see `Abstractor::build_on_demand`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Demand {
    /// The game answers the question: stop building.
    Done,
    /// Build these environment sets' moves.
    Sets(Vec<usize>),
    /// Build the rest of the reachable game.
    Everything,
}

/// Why building the abstract game stopped early.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AbstractionError {
    /// More knowledge sets than the limit.
    TooManyStates { limit: usize },
    /// The time budget ran out.
    Timeout,
    /// z3 answered unknown.
    SolverUnknown(String),
    /// A formula that should be a Boolean combination of predicates is not.
    NotOverPredicates(&'static str),
}

/// The facts about the game that the abstraction reads as Boolean functions of bit
/// vectors (their atoms are predicates by construction of the initial set).
#[derive(Debug, Clone)]
pub struct Interpretation {
    pub unsafe_states: PredicateFormula,
    /// One per input, in input order: when it is observed.
    pub sensors: Vec<(crate::ir::VarId, PredicateFormula)>,
    /// Predicate sensors: the observed predicate's index (none when the predicate is
    /// constant over the variables' sorts) and its condition.
    pub predicate_sensors: Vec<(Option<usize>, PredicateFormula)>,
    /// Per letter: its guard.
    pub guards: Vec<PredicateFormula>,
    /// Per letter: the output predicate values it sets (index, value), and the turn
    /// predicate's index.
    pub letter_bits: Vec<Vec<(usize, bool)>>,
    pub turn: usize,
    /// Whether each predicate reads only outputs (then a system move sets it from the
    /// letter) or only inputs (then a system move keeps it, unless it updates one).
    pub output_only: Vec<bool>,
    /// Whether some predicate reads outputs and inputs, or an input a system move
    /// updates: then system post-images are computed by the solver.
    pub mixed: bool,
    /// In a game with system updates, per letter: every predicate's value after the
    /// letter's move as a formula over the predicates before it, when each one is such
    /// a formula (`b1 <= 1.5` after `b1' == 0` is true; `x <= 2` after `x' == x + 1` is
    /// `x <= 1`, if that is a predicate). The move is deterministic, so such a letter's
    /// post-image of a bit vector is one bit vector, found by evaluation; a letter
    /// with a predicate that is none needs the solver.
    pub update_posts: Vec<Option<Vec<PredicateFormula>>>,
}

impl Interpretation {
    pub fn new(game: &Game, predicates: &Predicates) -> Result<Self, AbstractionError> {
        let over = |formula: &crate::ir::Formula, what| {
            predicates.translate(formula).ok_or(AbstractionError::NotOverPredicates(what))
        };
        let unsafe_formula = game.unsafe_states();
        let unsafe_states = over(&unsafe_formula, "the specification")?;
        let sensors = game
            .sensors
            .iter()
            .map(|sensor| Ok((sensor.var, over(&sensor.condition, "a sensor condition")?)))
            .collect::<Result<_, AbstractionError>>()?;
        let predicate_sensors = game
            .predicate_sensors
            .iter()
            .map(|sensor| {
                // A sensor for `x != c` reports the same as one for `x == c`.
                let atom = match &sensor.predicate {
                    crate::ir::Formula::Not(inner) => inner.as_ref(),
                    other => other,
                };
                // A predicate that is constant over the sorts (`2*x == 3` over an
                // integer `x`) is no bit: its reading tells nothing.
                let index = match predicates.key_of(atom) {
                    Some((key, _)) => Some(
                        predicates.index_of(&key).ok_or(AbstractionError::NotOverPredicates("a predicate sensor"))?,
                    ),
                    None => match over(atom, "a predicate sensor")? {
                        PredicateFormula::Const(_) => None,
                        _ => return Err(AbstractionError::NotOverPredicates("a predicate sensor")),
                    },
                };
                Ok((index, over(&sensor.condition, "a predicate sensor's condition")?))
            })
            .collect::<Result<_, AbstractionError>>()?;
        let guards = game.system_guards.iter().map(|guard| over(guard, "a system guard")).collect::<Result<_, _>>()?;
        let output_only: Vec<bool> = predicates
            .list
            .iter()
            .map(|p| !p.vars.is_empty() && p.vars.iter().all(|var| game.var(*var).role == crate::ir::Role::Output))
            .collect();
        // A predicate over an input some letter updates changes in a system move too:
        // such a post-image is computed by the solver, like one of a mixed predicate.
        let mixed = predicates.list.iter().any(|p| {
            let outputs = p.vars.iter().filter(|var| game.var(**var).role == crate::ir::Role::Output).count();
            (outputs > 0 && outputs < p.vars.len()) || p.vars.iter().any(|var| game.system_updates_var(*var))
        });
        let turn = predicates.index_of(&PredicateKey::Turn).ok_or(AbstractionError::NotOverPredicates("the turn"))?;
        let letter_bits = game
            .alphabet
            .iter()
            .map(|letter| {
                predicates
                    .list
                    .iter()
                    .enumerate()
                    .filter(|(index, _)| output_only[*index])
                    .map(|(index, p)| (index, letter_satisfies(game, &p.formula, letter)))
                    .collect()
            })
            .collect();
        let update_posts = if game.has_system_updates() {
            (0..game.alphabet.len()).map(|letter| update_posts(game, predicates, letter)).collect()
        } else {
            Vec::new()
        };
        Ok(Interpretation {
            unsafe_states,
            sensors,
            predicate_sensors,
            guards,
            letter_bits,
            turn,
            output_only,
            mixed,
            update_posts,
        })
    }

    /// What the system sees of a bit vector: a predicate is visible when every input
    /// it reads is observed there, or when it is a predicate sensor whose condition
    /// holds there. Outputs and the turn are always visible.
    pub fn observation(&self, game: &Game, predicates: &Predicates, bits: &BitVector) -> Observation {
        let observed: BTreeSet<crate::ir::VarId> =
            self.sensors.iter().filter(|(_, condition)| condition.eval(bits)).map(|(var, _)| *var).collect();
        let mut visible = BitVector::new(bits.len());
        for (index, predicate) in predicates.list.iter().enumerate() {
            let all_seen = predicate
                .vars
                .iter()
                .all(|var| game.var(*var).role == crate::ir::Role::Output || observed.contains(var));
            if all_seen {
                visible.set(index, true);
            }
        }
        for (index, condition) in &self.predicate_sensors {
            if let Some(index) = index.filter(|_| condition.eval(bits)) {
                visible.set(index, true);
            }
        }
        let mut values = BitVector::new(bits.len());
        for index in 0..bits.len() {
            if visible.get(index) {
                values.set(index, bits.get(index));
            }
        }
        let conditions = self
            .sensors
            .iter()
            .map(|(_, condition)| condition)
            .chain(self.predicate_sensors.iter().map(|(_, condition)| condition));
        let active: Vec<bool> = conditions.map(|condition| condition.eval(bits)).collect();
        Observation { visible, values, active: BitVector::from_bits(&active) }
    }

    /// The predicates visible in every state, when that does not depend on the state
    /// (every sensor condition is constant): an observation class is then the cube of
    /// their values.
    pub fn fixed_visibility(&self, game: &Game, predicates: &Predicates) -> Option<Vec<usize>> {
        let mut conditions = self.sensors.iter().map(|(_, c)| c).chain(self.predicate_sensors.iter().map(|(_, c)| c));
        if !conditions.all(|condition| matches!(condition, PredicateFormula::Const(_))) {
            return None;
        }
        // With constant conditions any bit vector shows which predicates are visible.
        let visible = self.observation(game, predicates, &BitVector::new(predicates.len())).visible;
        Some((0..predicates.len()).filter(|index| visible.get(*index)).collect())
    }

    /// Which inputs are observed in a bit vector.
    pub fn observed_inputs(&self, bits: &BitVector) -> Vec<crate::ir::VarId> {
        self.sensors.iter().filter(|(_, condition)| condition.eval(bits)).map(|(var, _)| *var).collect()
    }
}

/// Every predicate after `letter`'s move, over the predicates before it (see
/// `Interpretation::update_posts`): the predicate with the letter's outputs and the new
/// values of the inputs it updates substituted, translated back; `None` when one is
/// not a Boolean combination of predicates.
fn update_posts(game: &Game, predicates: &Predicates, letter: usize) -> Option<Vec<PredicateFormula>> {
    let values: BTreeMap<crate::ir::VarId, (crate::ir::EnumId, usize)> = game.alphabet[letter]
        .values
        .iter()
        .filter_map(|&(var, value)| match game.var(var).sort {
            crate::ir::Sort::Enum(id) => Some((var, (id, value))),
            _ => None,
        })
        .collect();
    let enum_value = |var| values.get(&var).copied();
    let rewrite = crate::ir::rewrite::Rewrite {
        rename: &|var, time| Some((var, time)),
        enum_value: &enum_value,
        number: &|_, _| None,
        truth: &|_, _| None,
    };
    let updates = game.updates_of(letter);
    predicates
        .list
        .iter()
        .map(|predicate| {
            if matches!(predicate.formula, crate::ir::Formula::Turn(_)) {
                // The turn passes to the environment.
                return Some(PredicateFormula::Const(false));
            }
            let moved = crate::ir::rewrite::after_updates(&predicate.formula, updates);
            predicates.translate(&crate::ir::rewrite::map_formula(&moved, &rewrite))
        })
        .collect()
}

/// Whether a formula over outputs holds when the outputs take the letter's values.
fn letter_satisfies(game: &Game, formula: &crate::ir::Formula, letter: &crate::ir::Letter) -> bool {
    use crate::ir::eval::{eval_formula, Valuation, Value};
    let mut values: Vec<Value> = game
        .variables
        .iter()
        .map(|var| match var.sort {
            crate::ir::Sort::Bool => Value::Bool(false),
            crate::ir::Sort::Enum(_) => Value::Enum(0),
            _ => Value::Num(crate::ir::Rational::zero()),
        })
        .collect();
    for &(var, value) in &letter.values {
        values[var.0] = Value::Enum(value);
    }
    eval_formula(formula, &Valuation::current(&values, Player::System))
}

/// How many candidate transitions the neighbour search checks exactly per solver model.
const NEIGHBOUR_BUDGET: usize = 256;

/// Limits on building the abstract game.
#[derive(Debug, Clone, Copy)]
pub struct AbstractionLimits {
    pub max_states: usize,
    pub deadline: Option<Instant>,
}

/// Builds the reachable abstract game for the current predicates.
pub struct Abstractor<'g> {
    game: &'g Game,
    predicates: &'g Predicates,
    interpretation: Interpretation,
    encoder: Encoder<'g>,
    /// Current and next atoms of every predicate.
    current: Vec<SmtFormula>,
    next: Vec<SmtFormula>,
    /// Boolean names of the current and next atoms in the environment solver, defined
    /// there once at the base level: cubes and blocking clauses are then over plain
    /// Boolean constants, so z3 internalises each arithmetic atom once, not once per
    /// enumeration.
    current_names: Vec<SmtFormula>,
    next_names: Vec<SmtFormula>,
    environment: SmtSolver,
    /// Finds successors by evaluation near each solver model (`None`: not for this game).
    neighbours: Option<neighbours::NeighbourSearch>,
    /// The environment post-image of each bit vector.
    post_cache: FastMap<BitVector, Vec<BitVector>>,
    /// Per letter, the solver of its system move once one was needed (a letter whose
    /// updates the predicates cannot follow by evaluation): the move and the domains
    /// asserted once, each bit vector's post-image enumerated in a scope of its own.
    /// A solver made afresh for every post-image cost the box game with system
    /// updates 4 ms per call.
    system_solvers: Vec<Option<SmtSolver>>,
    /// The system post-image of each bit vector under each letter, when computed by a
    /// solver (the same vector recurs in many knowledge sets).
    system_post_cache: FastMap<(BitVector, usize), Vec<BitVector>>,
    timeout: Option<Duration>,
    /// Helper threads that compute environment post-images beside this one.
    helpers: usize,
    /// When observation classes are cubes over fixed predicates (no sensor has a
    /// condition): those predicates, and the unsafe states over the next atoms' names.
    /// A class found unsafe then needs only its unsafe bit vectors enumerated.
    unsafe_class_cut: Option<UnsafeClassCut>,
}

/// See `Abstractor::enumerate_with_neighbours`.
struct UnsafeClassCut {
    /// The predicates visible in every state, as indices and as a mask.
    visible: Vec<usize>,
    mask: BitVector,
    /// The unsafe states over the next atoms' names.
    unsafe_next: SmtFormula,
}

impl<'g> Abstractor<'g> {
    pub fn new(
        game: &'g Game,
        predicates: &'g Predicates,
        timeout: Option<Duration>,
    ) -> Result<Self, AbstractionError> {
        let interpretation = Interpretation::new(game, predicates)?;
        let mut encoder = Encoder::new(game);
        let current: Vec<SmtFormula> = predicates.list.iter().map(|p| encoder.formula(&p.formula, 0, 1)).collect();
        let next: Vec<SmtFormula> = predicates.list.iter().map(|p| encoder.formula(&p.formula, 1, 2)).collect();
        let environment = SmtSolver::new(Phase::Abstraction, timeout);
        let transition = encoder.formula(&game.environment_transition(), 0, 1);
        environment.assert(&transition);
        environment.assert(&encoder.domain(0));
        environment.assert(&encoder.domain(1));
        environment.assert(&encoder.turn(0).not());
        environment.assert(&encoder.turn(1));
        let name = |index: usize, copy: u32| SmtFormula::named(&format!("pred{index}@{copy}"));
        let current_names: Vec<SmtFormula> = (0..current.len()).map(|index| name(index, 0)).collect();
        let next_names: Vec<SmtFormula> = (0..next.len()).map(|index| name(index, 1)).collect();
        for (named, atom) in current_names.iter().zip(&current).chain(next_names.iter().zip(&next)) {
            environment.assert(&named.iff(atom));
        }
        let unsafe_class_cut = interpretation.fixed_visibility(game, predicates).map(|visible| {
            let mut mask = BitVector::new(predicates.len());
            for &index in &visible {
                mask.set(index, true);
            }
            UnsafeClassCut {
                visible,
                mask,
                unsafe_next: predicate_formula_over(&interpretation.unsafe_states, &next_names),
            }
        });
        Ok(Abstractor {
            game,
            predicates,
            interpretation,
            encoder,
            current,
            next,
            current_names,
            next_names,
            environment,
            neighbours: neighbours::NeighbourSearch::new(game, predicates),
            post_cache: FastMap::default(),
            system_solvers: (0..game.alphabet.len()).map(|_| None).collect(),
            system_post_cache: FastMap::default(),
            timeout,
            helpers: default_helpers(),
            unsafe_class_cut,
        })
    }

    /// How many helper threads compute environment post-images beside this one
    /// (0: none). The game built is the same for any number: a post-image is a set,
    /// and the knowledge sets are still numbered in the order this thread meets them.
    pub fn set_helpers(&mut self, helpers: usize) {
        self.helpers = helpers;
    }

    /// Turns the neighbour search off (or on again): the game built is the same either
    /// way, only the number of solver calls differs.
    pub fn set_neighbour_search(&mut self, on: bool) {
        self.neighbours = if on { neighbours::NeighbourSearch::new(self.game, self.predicates) } else { None };
    }

    pub fn interpretation(&self) -> &Interpretation {
        &self.interpretation
    }

    /// Every bit vector (over `indicators`) of the models of what `solver` holds,
    /// by enumeration with blocking clauses.
    fn enumerate(solver: &SmtSolver, indicators: &[SmtFormula]) -> Result<Vec<BitVector>, AbstractionError> {
        let mut out = Vec::new();
        loop {
            match solver.check() {
                Answer::Unsat => break,
                Answer::Unknown(reason) => return Err(AbstractionError::SolverUnknown(reason)),
                Answer::Sat => {}
            }
            let model = model_of_sat(solver.model())?;
            let bits: Vec<bool> = indicators.iter().map(|indicator| Encoder::truth(&model, indicator)).collect();
            let blocking: Vec<SmtFormula> = indicators
                .iter()
                .zip(&bits)
                .map(|(indicator, bit)| if *bit { indicator.not() } else { indicator.clone() })
                .collect();
            solver.assert(&SmtFormula::or(&blocking));
            out.push(BitVector::from_bits(&bits));
        }
        out.sort();
        Ok(out)
    }

    fn literals(indicators: &[SmtFormula], bits: &BitVector) -> Vec<SmtFormula> {
        indicators.iter().enumerate().map(|(index, p)| if bits.get(index) { p.clone() } else { p.not() }).collect()
    }

    /// The bit vectors of the initial states.
    pub fn initial_vectors(&mut self) -> Result<Vec<BitVector>, AbstractionError> {
        let solver = SmtSolver::new(Phase::Abstraction, self.timeout);
        solver.assert(&self.encoder.formula(&self.game.init, 0, 1));
        solver.assert(&self.encoder.formula(&self.game.invariant(Time::Current), 0, 1));
        solver.assert(&self.encoder.domain(0));
        Self::enumerate(&solver, &self.current)
    }

    /// The environment's post-image of one bit vector.
    fn environment_post(&mut self, bits: &BitVector) -> Result<Vec<BitVector>, AbstractionError> {
        if let Some(cached) = self.post_cache.get(bits) {
            return Ok(cached.clone());
        }
        let cube = Self::literals(&self.current_names, bits);
        let result = self.enumerate_environment(cube, std::slice::from_ref(bits))?;
        self.post_cache.insert(bits.clone(), result.clone());
        Ok(result)
    }

    /// The environment's post-image of a whole knowledge set in one enumeration: when
    /// its bit vectors share most successors (they differ only in hidden predicates),
    /// this finds each successor once instead of once per bit vector.
    fn environment_post_of_set(&mut self, vectors: &[BitVector]) -> Result<Vec<BitVector>, AbstractionError> {
        let cubes: Vec<SmtFormula> =
            vectors.iter().map(|bits| SmtFormula::and(&Self::literals(&self.current_names, bits))).collect();
        self.enumerate_environment(vec![SmtFormula::or(&cubes)], vectors)
    }

    /// The environment's post-image of a knowledge set's bit vectors. A single bit
    /// vector's post-image is cached (it recurs in many sets); a larger set is
    /// enumerated as a whole, so that successors its vectors share are found once.
    fn environment_post_of(&mut self, vectors: &[BitVector]) -> Result<Vec<BitVector>, AbstractionError> {
        match vectors {
            [bits] => self.environment_post(bits),
            vectors => self.environment_post_of_set(vectors),
        }
    }

    /// Whether the post-image of these bit vectors is in the single-vector cache.
    fn post_cached(&self, vectors: &[BitVector]) -> bool {
        matches!(vectors, [bits] if self.post_cache.contains_key(bits))
    }

    /// Whether set `id`'s post-image is known: computed ahead, or cached.
    fn post_known(&self, id: usize, game: &AbstractGame, ahead: &HashMap<usize, Vec<BitVector>>) -> bool {
        ahead.contains_key(&id) || self.post_cached(&game.sets[id].vectors)
    }

    /// Every successor bit vector of the states satisfying `source` (the states of the
    /// bit vectors `sources`), enumerated in the environment solver with blocking
    /// clauses in a scope of their own. Near each model, the neighbour search adds the
    /// successors it can confirm by evaluation, blocked at once.
    fn enumerate_environment(
        &mut self,
        source: Vec<SmtFormula>,
        sources: &[BitVector],
    ) -> Result<Vec<BitVector>, AbstractionError> {
        self.environment.push();
        for literal in &source {
            self.environment.assert(literal);
        }
        let result = self.enumerate_with_neighbours(sources);
        self.environment.pop();
        result
    }

    /// The successors are system states; an observation class of them with an unsafe
    /// bit vector becomes an unsafe knowledge set, which is losing and never expanded.
    /// Such a set is kept as its unsafe bit vectors alone (the same set whichever were
    /// found first), and where classes are cubes the solver is told to look in the
    /// class only for unsafe ones: about half of case study 1's successors are safe
    /// vectors of unsafe classes.
    fn enumerate_with_neighbours(&mut self, sources: &[BitVector]) -> Result<Vec<BitVector>, AbstractionError> {
        let sources: FastSet<BitVector> = sources.iter().cloned().collect();
        let mut known: FastSet<BitVector> = FastSet::default();
        let mut tried: FastSet<BitVector> = FastSet::default();
        let mut unsafe_classes: FastSet<ClassKey> = FastSet::default();
        let mut out = Vec::new();
        loop {
            match self.environment.check() {
                Answer::Unsat => break,
                Answer::Unknown(reason) => return Err(AbstractionError::SolverUnknown(reason)),
                Answer::Sat => {}
            }
            let model = model_of_sat(self.environment.model())?;
            let bits: Vec<bool> = self.next_names.iter().map(|name| Encoder::truth(&model, name)).collect();
            let bits = BitVector::from_bits(&bits);
            let mut new = vec![bits.clone()];
            known.insert(bits);
            if self.neighbours.is_some() {
                let seed = self.concrete_transition(&model);
                let Some(search) = &self.neighbours else { unreachable!() };
                new.extend(search.search(self.predicates, seed, &sources, &mut known, &mut tried, NEIGHBOUR_BUDGET));
            }
            for bits in new {
                let blocking = Self::literals(&self.next_names, &bits).iter().map(SmtFormula::not).collect::<Vec<_>>();
                self.environment.assert(&SmtFormula::or(&blocking));
                if self.interpretation.unsafe_states.eval(&bits) && unsafe_classes.insert(self.class_key(&bits)) {
                    if let Some(UnsafeClassCut { visible, unsafe_next, .. }) = &self.unsafe_class_cut {
                        // Outside this class, or unsafe.
                        let mut clause: Vec<SmtFormula> = visible
                            .iter()
                            .map(|&index| {
                                let name = &self.next_names[index];
                                if bits.get(index) {
                                    name.not()
                                } else {
                                    name.clone()
                                }
                            })
                            .collect();
                        clause.push(unsafe_next.clone());
                        self.environment.assert(&SmtFormula::or(&clause));
                    }
                }
                out.push(bits);
            }
        }
        if !unsafe_classes.is_empty() {
            out.retain(|bits| {
                self.interpretation.unsafe_states.eval(bits) || !unsafe_classes.contains(&self.class_key(bits))
            });
        }
        out.sort();
        Ok(out)
    }

    /// What tells a bit vector's observation class: its visible bits where those are
    /// fixed, else its whole observation.
    fn class_key(&self, bits: &BitVector) -> ClassKey {
        match &self.unsafe_class_cut {
            Some(cut) => ClassKey::Visible(bits.and(&cut.mask)),
            None => ClassKey::Observation(self.interpretation.observation(self.game, self.predicates, bits)),
        }
    }

    fn concrete_transition(&mut self, model: &SmtModel) -> neighbours::ConcreteTransition {
        neighbours::ConcreteTransition { current: self.encoder.state(model, 0), next: self.encoder.state(model, 1) }
    }

    /// The system's post-image of one bit vector under a letter (the inputs keep their
    /// values unless the letter updates them, the output predicates take the letter's
    /// values, the turn passes).
    fn system_post(&mut self, bits: &BitVector, letter: usize) -> Result<Vec<BitVector>, AbstractionError> {
        if let Some(Some(posts)) = self.interpretation.update_posts.get(letter) {
            let values: Vec<bool> = posts.iter().map(|post| post.eval(bits)).collect();
            return Ok(vec![BitVector::from_bits(&values)]);
        }
        if self.interpretation.mixed {
            if let Some(posts) = self.system_post_cache.get(&(bits.clone(), letter)) {
                return Ok(posts.clone());
            }
            if self.system_solvers[letter].is_none() {
                let solver = SmtSolver::new(Phase::Abstraction, self.timeout);
                solver.assert(&self.encoder.formula(&self.game.system_transition(letter), 0, 1));
                solver.assert(&self.encoder.domain(0));
                solver.assert(&self.encoder.domain(1));
                solver.assert(&self.encoder.turn(0));
                solver.assert(&self.encoder.turn(1).not());
                self.system_solvers[letter] = Some(solver);
            }
            let Some(solver) = &self.system_solvers[letter] else { unreachable!("made above") };
            solver.push();
            for literal in Self::literals(&self.current, bits) {
                solver.assert(&literal);
            }
            let posts = Self::enumerate(solver, &self.next);
            solver.pop();
            // In a fixed order, whatever models the solver's earlier scopes led it to.
            let mut posts = posts?;
            posts.sort();
            self.system_post_cache.insert((bits.clone(), letter), posts.clone());
            return Ok(posts);
        }
        let mut next = bits.clone();
        for &(index, value) in &self.interpretation.letter_bits[letter] {
            next.set(index, value);
        }
        next.set(self.interpretation.turn, false);
        Ok(vec![next])
    }

    /// Splits bit vectors into observation classes, each a knowledge set.
    fn classes(&self, player: Player, vectors: Vec<BitVector>) -> Vec<KnowledgeSet> {
        let mut classes: BTreeMap<Observation, Vec<BitVector>> = BTreeMap::new();
        for bits in vectors {
            let observation = self.interpretation.observation(self.game, self.predicates, &bits);
            classes.entry(observation).or_default().push(bits);
        }
        classes
            .into_values()
            .map(|mut vectors| {
                vectors.sort();
                vectors.dedup();
                KnowledgeSet { player, vectors }
            })
            .collect()
    }

    /// The initial knowledge sets: the observation classes of the initial bit vectors,
    /// each belonging to the player whose turn its states have. `init` may say
    /// `turn == environment`; the turn is always observed, so a class never mixes turns.
    fn initial_classes(&self, vectors: Vec<BitVector>) -> Vec<KnowledgeSet> {
        let turn = self.interpretation.turn;
        let (system, environment): (Vec<BitVector>, Vec<BitVector>) =
            vectors.into_iter().partition(|bits| bits.get(turn));
        let mut classes = self.classes(Player::System, system);
        classes.extend(self.classes(Player::Environment, environment));
        classes
    }

    /// Builds the reachable abstract game, with helper threads for the environment's
    /// post-images when there are any.
    pub fn build(&mut self, limits: AbstractionLimits) -> Result<AbstractGame, AbstractionError> {
        self.build_on_demand(limits, |_| Demand::Everything)
    }

    /// Builds the abstract game as far as `demand` asks. System sets are built when
    /// they are met (their moves cost no solver call); an environment set's post-image
    /// is computed only when `demand`, shown the game built so far, names the set, or
    /// asks for everything. It is asked again whenever what it asked for is built. The
    /// game is numbered breadth-first, so a complete game is the one `build` returns.
    pub fn build_on_demand(
        &mut self,
        limits: AbstractionLimits,
        demand: impl FnMut(&AbstractGame) -> Demand,
    ) -> Result<AbstractGame, AbstractionError> {
        if self.helpers == 0 {
            return self.build_with(limits, demand, None);
        }
        std::thread::scope(|scope| self.build_with(limits, demand, Some(scope)))
    }

    fn build_with<'scope, 'env: 'scope>(
        &mut self,
        limits: AbstractionLimits,
        demand: impl FnMut(&AbstractGame) -> Demand,
        scope: Option<&'scope std::thread::Scope<'scope, 'env>>,
    ) -> Result<AbstractGame, AbstractionError>
    where
        'g: 'env,
    {
        let (game_ref, predicates, timeout, search) =
            (self.game, self.predicates, self.timeout, self.neighbours.is_some());
        // Started at the first batch large enough to share: a small game is built
        // before a helper would have its solver ready.
        let mut pool: Option<PostPool> = None;
        let built = self.build_frontier(limits, demand, |abstractor, batch, met| {
            match (&pool, scope) {
                (None, Some(scope)) if batch.len() >= MIN_SHARED_BATCH || met >= MIN_SHARED_GAME => {
                    pool = Some(PostPool::start(scope, abstractor.helpers, game_ref, predicates, timeout, search));
                }
                _ => {}
            }
            match &pool {
                Some(pool) => pool.posts(abstractor, batch),
                // Alone, one at a time: the loop checks the deadline between sets.
                None => Ok(vec![abstractor.environment_post_of(&batch[0])?]),
            }
        });
        if let Some(pool) = pool {
            pool.stop();
        }
        built
    }

    fn build_frontier(
        &mut self,
        limits: AbstractionLimits,
        mut demand: impl FnMut(&AbstractGame) -> Demand,
        mut posts: impl FnMut(&mut Self, Vec<Vec<BitVector>>, usize) -> Result<Vec<Vec<BitVector>>, AbstractionError>,
    ) -> Result<AbstractGame, AbstractionError> {
        let mut game = AbstractGame::default();
        // Post-images computed ahead, with the helpers, by knowledge-set id.
        let mut ahead: HashMap<usize, Vec<BitVector>> = HashMap::new();
        let mut frontier = Frontier { ids: FastMap::default(), queue: VecDeque::new(), max_states: limits.max_states };
        let unsafe_states = self.interpretation.unsafe_states.clone();
        let initial = self.initial_vectors()?;
        for id in frontier.intern_all(self.initial_classes(initial), &mut game, &unsafe_states)? {
            if !game.initial.contains(&id) {
                game.initial.push(id);
            }
        }
        // Environment sets met but not built, waiting for `demand`.
        let mut waiting: Vec<usize> = Vec::new();
        let mut everything = false;
        loop {
            while let Some(id) = frontier.queue.pop_front() {
                if limits.deadline.is_some_and(|deadline| Instant::now() > deadline) {
                    return Err(AbstractionError::Timeout);
                }
                // Unsafe states are losing whatever follows; their moves are not needed.
                if game.unsafe_sets[id] {
                    game.explored[id] = true;
                    continue;
                }
                match game.sets[id].player {
                    Player::System => self.build_system_set(id, &mut game, &mut frontier, &unsafe_states)?,
                    Player::Environment if !everything => waiting.push(id),
                    Player::Environment => {
                        if !self.post_known(id, &game, &ahead) {
                            // This set and the environment sets waiting in the queue
                            // whose post-images are not known, shared out between this
                            // thread and the helpers.
                            let ids: Vec<usize> = std::iter::once(id)
                                .chain(frontier.queue.iter().copied().filter(|&other| {
                                    !game.unsafe_sets[other]
                                        && game.sets[other].player == Player::Environment
                                        && !self.post_known(other, &game, &ahead)
                                }))
                                .take(MAX_SHARED_BATCH)
                                .collect();
                            self.compute_ahead(&ids, &game, &mut ahead, &mut posts)?;
                        }
                        self.build_environment_set(id, &mut game, &mut frontier, &unsafe_states, &mut ahead)?;
                    }
                }
            }
            if everything {
                break;
            }
            match demand(&game) {
                Demand::Done => break,
                Demand::Everything => {
                    everything = true;
                    frontier.queue.extend(waiting.drain(..));
                }
                Demand::Sets(ids) => {
                    let ids: Vec<usize> = ids.into_iter().filter(|&id| !game.explored[id]).collect();
                    if ids.is_empty() {
                        // Nothing it asks for is left to build: it would ask again.
                        break;
                    }
                    let mut pending: Vec<usize> =
                        ids.iter().copied().filter(|&id| !self.post_known(id, &game, &ahead)).collect();
                    while !pending.is_empty() {
                        if limits.deadline.is_some_and(|deadline| Instant::now() > deadline) {
                            return Err(AbstractionError::Timeout);
                        }
                        let mut batch: Vec<usize> = pending.iter().copied().take(MAX_SHARED_BATCH).collect();
                        let required = batch.len();
                        // Helpers would idle while a short batch is computed: they
                        // take waiting sets besides, the latest met first (the likeliest
                        // to be asked for next). Their post-images only go to `ahead`,
                        // so the game does not depend on how many threads there are.
                        let threads = self.helpers + 1;
                        let spare = required.div_ceil(threads) * threads - required;
                        batch.extend(
                            waiting
                                .iter()
                                .rev()
                                .copied()
                                .filter(|id| !ids.contains(id) && !self.post_known(*id, &game, &ahead))
                                .take(spare),
                        );
                        let done = self.compute_ahead(&batch, &game, &mut ahead, &mut posts)?;
                        pending.drain(..done.min(required));
                    }
                    for id in ids {
                        self.build_environment_set(id, &mut game, &mut frontier, &unsafe_states, &mut ahead)?;
                    }
                    waiting.retain(|id| !game.explored[*id]);
                }
            }
        }
        Ok(game.numbered_breadth_first())
    }

    /// The moves of a system set: one per letter whose guard holds in all of it.
    fn build_system_set(
        &mut self,
        id: usize,
        game: &mut AbstractGame,
        frontier: &mut Frontier,
        unsafe_states: &PredicateFormula,
    ) -> Result<(), AbstractionError> {
        let set = game.sets[id].clone();
        let mut moves = Vec::new();
        for letter in 0..self.game.alphabet.len() {
            let guard = &self.interpretation.guards[letter];
            if !set.vectors.iter().all(|bits| guard.eval(bits)) {
                continue;
            }
            let mut post = Vec::new();
            for bits in &set.vectors {
                post.extend(self.system_post(bits, letter)?);
            }
            let classes = self.classes(Player::Environment, post);
            let successors = frontier.intern_all(classes, game, unsafe_states)?;
            moves.push(AbstractMove { letter: Some(letter), successors });
        }
        game.moves[id] = moves;
        game.explored[id] = true;
        Ok(())
    }

    /// The move of an environment set, from its post-image (computed ahead, cached, or
    /// computed now).
    fn build_environment_set(
        &mut self,
        id: usize,
        game: &mut AbstractGame,
        frontier: &mut Frontier,
        unsafe_states: &PredicateFormula,
        ahead: &mut HashMap<usize, Vec<BitVector>>,
    ) -> Result<(), AbstractionError> {
        let post = match ahead.remove(&id) {
            Some(post) => post,
            None => self.environment_post_of(&game.sets[id].vectors)?,
        };
        if post.is_empty() {
            game.dead_ends += 1;
        } else {
            let classes = self.classes(Player::System, post);
            let successors = frontier.intern_all(classes, game, unsafe_states)?;
            game.moves[id] = vec![AbstractMove { letter: None, successors }];
        }
        game.explored[id] = true;
        Ok(())
    }

    /// Computes post-images of the environment sets `ids` (a prefix of them, at least
    /// the first) with `posts` into `ahead`; returns how many.
    fn compute_ahead(
        &mut self,
        ids: &[usize],
        game: &AbstractGame,
        ahead: &mut HashMap<usize, Vec<BitVector>>,
        posts: &mut impl FnMut(&mut Self, Vec<Vec<BitVector>>, usize) -> Result<Vec<Vec<BitVector>>, AbstractionError>,
    ) -> Result<usize, AbstractionError> {
        let batch: Vec<Vec<BitVector>> = ids.iter().map(|&other| game.sets[other].vectors.clone()).collect();
        let posts = posts(self, batch, game.sets.len())?;
        let done = posts.len();
        // One cache for single bit vectors, here: a vector is then enumerated once,
        // whichever thread did it.
        for (&other, post) in ids.iter().zip(&posts) {
            if let [bits] = game.sets[other].vectors.as_slice() {
                self.post_cache.entry(bits.clone()).or_insert_with(|| post.clone());
            }
        }
        ahead.extend(ids.iter().copied().zip(posts));
        Ok(done)
    }
}

/// The model of a `sat` answer. Without one the enumeration cannot go on, and
/// stopping there would leave a post-image smaller than it is (a system win that is
/// not one): it is an unknown answer.
fn model_of_sat(model: Option<SmtModel>) -> Result<SmtModel, AbstractionError> {
    model.ok_or_else(|| AbstractionError::SolverUnknown("z3 answered sat but gave no model".to_string()))
}

/// The observation class of a bit vector (see `Abstractor::class_key`).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum ClassKey {
    Visible(BitVector),
    Observation(Observation),
}

/// A formula over predicates as a solver formula over the predicates' names.
fn predicate_formula_over(formula: &PredicateFormula, names: &[SmtFormula]) -> SmtFormula {
    match formula {
        PredicateFormula::Const(value) => SmtFormula::constant(*value),
        PredicateFormula::Literal { index, positive } => {
            if *positive {
                names[*index].clone()
            } else {
                names[*index].not()
            }
        }
        PredicateFormula::Not(inner) => predicate_formula_over(inner, names).not(),
        PredicateFormula::And(parts) => {
            SmtFormula::and(&parts.iter().map(|part| predicate_formula_over(part, names)).collect::<Vec<_>>())
        }
        PredicateFormula::Or(parts) => {
            SmtFormula::or(&parts.iter().map(|part| predicate_formula_over(part, names)).collect::<Vec<_>>())
        }
        PredicateFormula::Iff(a, b) => predicate_formula_over(a, names).iff(&predicate_formula_over(b, names)),
    }
}

/// The smallest batch of environment post-images that starts the helper threads.
const MIN_SHARED_BATCH: usize = 8;

/// The number of knowledge sets met that starts the helper threads however small the
/// batch: a game built on demand asks for few sets at a time. A helper needs 15-20 ms
/// before its first post-image (a z3 context on a new thread, the encoding), more than
/// a game of a few dozen sets takes to build: at 32 the helpers cost Neider's box 14 %
/// and Cinderella 1.4 8 %; at 128 the paper's case 1 lost 15 %.
const MIN_SHARED_GAME: usize = 64;

/// The largest batch: the deadline is checked between batches.
const MAX_SHARED_BATCH: usize = 64;

/// Helper threads for the environment's post-images: `PSG_THREADS` threads in all when
/// that is set (1: none), else one fewer than the machine's cores (this thread is
/// one), at most three.
fn default_helpers() -> usize {
    if let Some(threads) = std::env::var("PSG_THREADS").ok().and_then(|value| value.trim().parse::<usize>().ok()) {
        return threads.saturating_sub(1);
    }
    std::thread::available_parallelism().map_or(0, |cores| cores.get().saturating_sub(1).min(3))
}

/// A helper's share of a batch: knowledge sets with their index in the batch.
type PostShare = Vec<(usize, Vec<BitVector>)>;

/// Helper threads, each with its own z3 context, encoder and solver (z3 objects cannot
/// cross threads), computing post-images of the batches the building thread sends.
struct PostPool {
    requests: Vec<std::sync::mpsc::Sender<PostShare>>,
    replies: std::sync::mpsc::Receiver<PostReply>,
    /// Set when the building thread gives up (an error, an interrupt): helpers stop
    /// taking work.
    abandoned: Arc<AtomicBool>,
}

/// One post-image, with the solver calls it took on the helper's thread.
struct PostReply {
    index: usize,
    post: Result<Vec<BitVector>, AbstractionError>,
    calls: u64,
}

impl PostPool {
    fn start<'scope, 'env: 'scope>(
        scope: &'scope std::thread::Scope<'scope, 'env>,
        helpers: usize,
        game: &'env Game,
        predicates: &'env Predicates,
        timeout: Option<Duration>,
        search: bool,
    ) -> PostPool {
        let (reply_to, replies) = std::sync::mpsc::channel::<PostReply>();
        let abandoned = Arc::new(AtomicBool::new(false));
        let mut requests = Vec::new();
        for _ in 0..helpers {
            let (request_to, incoming) = std::sync::mpsc::channel::<PostShare>();
            requests.push(request_to);
            let reply_to = reply_to.clone();
            let abandoned = Arc::clone(&abandoned);
            // A fresh z3 context (on a new thread, the thread's own), so that its
            // answers (and the successors it finds) do not depend on what ran before.
            // (A receiver is not `Sync`, which the context's closure must be.)
            let incoming = std::sync::Mutex::new(incoming);
            // The run's deadline holds on the helpers too (a thread-local of the caller's).
            let deadline = crate::smt::deadline();
            scope.spawn(move || {
                crate::smt::until(deadline, || {
                    crate::smt::in_fresh_context(move || {
                        let Ok(mut abstractor) = Abstractor::new(game, predicates, timeout) else { return };
                        abstractor.set_neighbour_search(search);
                        let incoming = incoming.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
                        for share in incoming {
                            for (index, vectors) in share {
                                if abandoned.load(Ordering::Relaxed) {
                                    break;
                                }
                                let before = crate::smt::solver_calls(Phase::Abstraction);
                                let post = abstractor.environment_post_of(&vectors);
                                let calls = crate::smt::solver_calls(Phase::Abstraction) - before;
                                if reply_to.send(PostReply { index, post, calls }).is_err() {
                                    return;
                                }
                            }
                        }
                    })
                })
            });
        }
        PostPool { requests, replies, abandoned }
    }

    /// The post-images of `sets`, in order, computed by `builder` and the helpers.
    fn posts(
        &self,
        builder: &mut Abstractor<'_>,
        sets: Vec<Vec<BitVector>>,
    ) -> Result<Vec<Vec<BitVector>>, AbstractionError> {
        // Set i goes to thread i mod (helpers + 1), this one being thread 0: every
        // thread then meets the same sets in the same order on every run, so its z3
        // context's history, and with it the solver calls counted, are reproducible.
        let count = sets.len();
        let threads = self.requests.len() + 1;
        let mut shares: Vec<PostShare> = (0..threads).map(|_| Vec::new()).collect();
        for (index, vectors) in sets.into_iter().enumerate() {
            shares[index % threads].push((index, vectors));
        }
        let mut shares = shares.into_iter();
        let own = shares.next().unwrap_or_default();
        for (request, share) in self.requests.iter().zip(shares) {
            if !share.is_empty() && request.send(share).is_err() {
                return Err(AbstractionError::SolverUnknown("a helper thread of the abstraction stopped".to_string()));
            }
        }
        let mut posts: Vec<Option<Result<Vec<BitVector>, AbstractionError>>> = (0..count).map(|_| None).collect();
        let mut done = 0;
        for (index, vectors) in own {
            let post = builder.environment_post_of(&vectors);
            let failed = post.is_err();
            posts[index] = Some(post);
            done += 1;
            if failed {
                self.abandoned.store(true, Ordering::Relaxed);
                break;
            }
        }
        while done < count && !self.abandoned.load(Ordering::Relaxed) {
            let Ok(reply) = self.replies.recv() else {
                return Err(AbstractionError::SolverUnknown("a helper thread of the abstraction stopped".to_string()));
            };
            crate::smt::add_solver_calls(Phase::Abstraction, reply.calls);
            if reply.post.is_err() {
                self.abandoned.store(true, Ordering::Relaxed);
            }
            posts[reply.index] = Some(reply.post);
            done += 1;
        }
        // The first error in batch order, else every post-image (all are there when
        // none failed).
        let mut out = Vec::with_capacity(count);
        let mut missing = false;
        for post in posts {
            match post {
                Some(Ok(post)) => out.push(post),
                Some(Err(error)) => return Err(error),
                None => missing = true,
            }
        }
        if missing {
            return Err(AbstractionError::SolverUnknown("a post-image of the batch is missing".to_string()));
        }
        Ok(out)
    }

    /// Lets the helpers finish: they see no more batches and end.
    fn stop(self) {
        self.abandoned.store(true, Ordering::Relaxed);
        drop(self.requests);
    }
}

/// The knowledge sets found so far and those whose moves are still to be built.
struct Frontier {
    ids: FastMap<KnowledgeSet, usize>,
    queue: VecDeque<usize>,
    max_states: usize,
}

impl Frontier {
    /// The id of a knowledge set, adding it to the game (and the queue) when it is new.
    fn intern(
        &mut self,
        set: KnowledgeSet,
        game: &mut AbstractGame,
        unsafe_states: &PredicateFormula,
    ) -> Result<usize, AbstractionError> {
        if let Some(&id) = self.ids.get(&set) {
            return Ok(id);
        }
        if game.sets.len() >= self.max_states {
            return Err(AbstractionError::TooManyStates { limit: self.max_states });
        }
        let id = game.sets.len();
        game.unsafe_sets.push(set.vectors.iter().any(|bits| unsafe_states.eval(bits)));
        game.explored.push(false);
        self.ids.insert(set.clone(), id);
        game.sets.push(set);
        game.moves.push(Vec::new());
        self.queue.push_back(id);
        Ok(id)
    }

    fn intern_all(
        &mut self,
        sets: Vec<KnowledgeSet>,
        game: &mut AbstractGame,
        unsafe_states: &PredicateFormula,
    ) -> Result<Vec<usize>, AbstractionError> {
        sets.into_iter().map(|set| self.intern(set, game, unsafe_states)).collect()
    }
}

/// `[s]`: the conjunction of predicate literals of a bit vector, as an IR formula (over
/// the predicates it has bits for: the list may have grown since it was built).
pub fn vector_formula(predicates: &Predicates, bits: &BitVector) -> crate::ir::Formula {
    crate::ir::Formula::and(predicates.list.iter().take(bits.len()).enumerate().map(|(index, predicate)| {
        if bits.get(index) {
            predicate.formula.clone()
        } else {
            predicate.formula.clone().negate()
        }
    }))
}

/// `[s^a]`: the disjunction of its bit vectors' formulas, factored (see [`factor`]).
pub fn knowledge_formula(predicates: &Predicates, set: &KnowledgeSet) -> crate::ir::Formula {
    factor::vectors_formula(predicates, &set.vectors)
}
