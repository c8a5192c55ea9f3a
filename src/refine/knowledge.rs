//! The environment's abstract win followed on the system's concrete knowledge, for
//! counterexamples whose tree is too large to check trace by trace.
//!
//! A system that never sees a hidden input has one branch of the counterexample tree
//! per sequence of its letters, so the tree grows exponentially with its depth (the box
//! game with the robot's column hidden: 3,475 nodes at width 7, millions at width 15),
//! and so does the tree formula, which has a copy of the hidden variables per trace.
//! What the system can *know* grows far slower: after k rounds it knows an interval of
//! width 2k + 1, wherever its moves took it. So this search follows the environment's
//! rank-decreasing abstract strategy on concrete knowledge: from the initial states of
//! one observation, at a system set every allowed letter (its knowledge: the same
//! states with the letter's outputs), at an environment set the exact post-image by
//! projection, cut to one concrete observation (the readings kept as they were where
//! the environment can keep them, so that knowledge reached along different letters
//! meets again). Equal knowledge at the same abstract set is one node, so the result is
//! a DAG. When every leaf's knowledge meets the unsafe states (or has no allowed
//! letter), it is the environment's winning strategy in the knowledge game: an
//! unrealizability certificate (`certify::knowledge`), checked from the model alone.
//! When it does not, nothing is concluded: the caller analyses the tree as before.

use std::collections::HashMap;
use std::time::Instant;

use crate::abstraction::{knowledge_formula, AbstractGame, Predicates};
use crate::game::Solution;
use crate::ir::eval::Value;
use crate::ir::{Comparison, EnumTerm, Formula, Game, Player, Sort, Term, Time, VarId};
use crate::smt::{project_explained, Answer, Encoder, Phase, SmtFormula, SmtSolver};

/// The environment's strategy over knowledge, as the search found it.
#[derive(Debug, Clone)]
pub struct KnowledgeRefutation {
    pub initial: usize,
    pub sets: Vec<RefutingSet>,
}

/// One set of a [`KnowledgeRefutation`].
#[derive(Debug, Clone)]
pub struct RefutingSet {
    pub player: Player,
    /// Over current variables; the turn is `player`'s.
    pub formula: Formula,
    pub rank: usize,
    /// (letter at system sets, successor).
    pub successors: Vec<(Option<usize>, usize)>,
}

/// A set's rank and successors (letter at system sets, successor).
type Ranked = (usize, Vec<(Option<usize>, usize)>);

/// Cubes of a post-image projection that may fix a variable it cannot eliminate exactly
/// to its model values (`smt::ProjectionFailure::ModelValues`); exact ones are unbounded.
const MODEL_VALUE_CUBES: usize = 500;

/// Follows the abstract strategy from `root`. When it does not reach lost knowledge
/// everywhere (or meets more than `max_sets` sets, or runs out of time), the abstract
/// sets from the root to where it first failed: the path refinement should look at.
pub fn search(
    game: &Game,
    predicates: &Predicates,
    abstract_game: &AbstractGame,
    solution: &Solution,
    root: usize,
    max_sets: usize,
    deadline: Option<Instant>,
) -> Result<KnowledgeRefutation, Vec<usize>> {
    let mut encoder = Encoder::new(game);
    let solver = SmtSolver::new(Phase::Analysis, None);
    solver.assert(&encoder.domain(0));
    solver.assert(&encoder.formula(&game.invariant(Time::Current), 0, 0));
    let mut search = Search {
        solver,
        game,
        predicates,
        abstract_game,
        solution,
        encoder,
        sets: Vec::new(),
        memo: HashMap::new(),
        buckets: HashMap::new(),
        path: Vec::new(),
        failure: None,
        max_sets,
        deadline,
        lost: Formula::or([
            game.unsafe_states(),
            Formula::and(game.system_guards.iter().map(|guard| guard.clone().negate())),
        ]),
    };
    let player = abstract_game.sets[root].player;
    let start = Formula::and([game.init.clone(), Formula::Turn(player)]);
    let abstract_root = knowledge_formula(predicates, &abstract_game.sets[root]);
    let Some(model) = search.model(&[&start, &abstract_root]) else { return Err(vec![root]) };
    let observation = search.observation(&model, &[]);
    let knowledge = Formula::and([game.init.clone(), observation]);
    match search.visit(root, knowledge) {
        Some(initial) => Ok(KnowledgeRefutation { initial, sets: search.sets }),
        None => Err(search.failure.unwrap_or_else(|| vec![root])),
    }
}

struct Search<'a> {
    /// Copy 0's domains and ranges asserted; each check in a scope of its own.
    solver: SmtSolver,
    game: &'a Game,
    predicates: &'a Predicates,
    abstract_game: &'a AbstractGame,
    solution: &'a Solution,
    encoder: Encoder<'a>,
    sets: Vec<RefutingSet>,
    /// Finished sets by abstract set, turn and the knowledge's written form.
    memo: HashMap<(usize, String), usize>,
    /// Finished sets by abstract set.
    buckets: HashMap<usize, Vec<usize>>,
    /// The abstract sets from the root to the one being visited.
    path: Vec<usize>,
    /// The path to the deepest set of the first failure: where the abstract strategy
    /// met knowledge that does not go on to a loss.
    failure: Option<Vec<usize>>,
    max_sets: usize,
    deadline: Option<Instant>,
    /// Unsafe, or no letter allowed (the latter matters at system sets only).
    lost: Formula,
}

impl Search<'_> {
    fn past_deadline(&self) -> bool {
        self.deadline.is_some_and(|deadline| Instant::now() >= deadline) || crate::smt::past_deadline()
    }

    /// A model (copy 0) of the conjunction with the domains and ranges, or `None`.
    fn model(&mut self, parts: &[&Formula]) -> Option<Vec<Value>> {
        // One solver for all these checks (making one costs z3 more than a check).
        self.solver.push();
        for part in parts {
            let encoded = self.encoder.formula(part, 0, 0);
            self.solver.assert(&encoded);
        }
        let found = match self.solver.check() {
            Answer::Sat => self.solver.model().map(|model| self.encoder.state(&model, 0)),
            _ => None,
        };
        self.solver.pop();
        found
    }

    /// The observation of a state as a formula: outputs, and every sensor's report and
    /// reading. `keep` are the readings of the set before: a reading is pinned to its
    /// old value where `state` shows it, so that sets reached along different letters
    /// are written alike.
    fn observation(&self, state: &[Value], keep: &[(VarId, Value)]) -> Formula {
        let game = self.game;
        let valuation = crate::ir::eval::Valuation::current(state, Player::System);
        let truth = |formula: &Formula| crate::ir::eval::eval_formula(formula, &valuation);
        let mut parts: Vec<Formula> = game.outputs().map(|var| equals(game, var, &state[var.0])).collect();
        for sensor in &game.sensors {
            let reports = truth(&sensor.condition);
            if !matches!(sensor.condition, Formula::Const(_)) {
                parts.push(if reports { sensor.condition.clone() } else { sensor.condition.clone().negate() });
            }
            if reports {
                let value = keep.iter().find(|(var, _)| *var == sensor.var).map_or(&state[sensor.var.0], |(_, v)| v);
                parts.push(equals(game, sensor.var, value));
            }
        }
        for sensor in &game.predicate_sensors {
            let reports = truth(&sensor.condition);
            if !matches!(sensor.condition, Formula::Const(true)) {
                parts.push(if reports { sensor.condition.clone() } else { sensor.condition.clone().negate() });
            }
            if reports {
                parts.push(if truth(&sensor.predicate) {
                    sensor.predicate.clone()
                } else {
                    sensor.predicate.clone().negate()
                });
            }
        }
        Formula::and(parts)
    }

    /// The node for abstract set `at` with concrete knowledge `knowledge` (over current
    /// variables, its turn `at`'s player).
    fn visit(&mut self, at: usize, knowledge: Formula) -> Option<usize> {
        self.path.push(at);
        let found = self.visit_here(at, knowledge);
        if found.is_none() && self.failure.is_none() {
            self.failure = Some(self.path.clone());
        }
        self.path.pop();
        found
    }

    fn visit_here(&mut self, at: usize, knowledge: Formula) -> Option<usize> {
        if self.past_deadline() || self.sets.len() >= self.max_sets {
            return None;
        }
        let player = self.abstract_game.sets[at].player;
        // The set's turn is its player's: the formula need not say it (it is written
        // without `turn`, as the certificate's sets are over states of one turn).
        let knowledge = with_turn(&knowledge, player);
        let key = (at, written(self.game, &knowledge));
        if let Some(existing) = self.memo.get(&key) {
            return Some(*existing);
        }
        // A finished set of the same abstract set inside this knowledge will do: the
        // environment wins from more knowledge if it wins from less (it need only show
        // states the system cannot rule out). Written forms differ where the
        // projection's cubes fall differently.
        let bucket = self.buckets.get(&at).cloned().unwrap_or_default();
        for id in bucket {
            let inside = Formula::and([self.sets[id].formula.clone(), knowledge.clone().negate()]);
            if self.model(&[&inside]).is_none() {
                self.memo.insert(key, id);
                return Some(id);
            }
        }
        let turn = Formula::Turn(player);
        let lost =
            self.abstract_game.unsafe_sets[at] || (player == Player::System && self.abstract_game.moves[at].is_empty());
        let (rank, successors) = if lost {
            let lost = self.lost.clone();
            self.model(&[&knowledge, &turn, &lost])?;
            (0, Vec::new())
        } else {
            match player {
                Player::System => self.system(at, &knowledge)?,
                Player::Environment => self.environment(at, &knowledge)?,
            }
        };
        let id = self.sets.len();
        self.sets.push(RefutingSet { player, formula: knowledge, rank, successors });
        self.memo.insert(key, id);
        self.buckets.entry(at).or_default().push(id);
        Some(id)
    }

    /// The abstract successors of a move that the strategy may take: lower rank first.
    fn candidates(&self, at: usize, successors: &[usize]) -> Vec<usize> {
        let rank = self.solution.rank[at];
        let mut lower: Vec<usize> = successors
            .iter()
            .copied()
            .filter(|s| self.solution.rank[*s].is_some_and(|r| rank.is_none_or(|own| r < own)))
            .collect();
        lower.sort_by_key(|s| (self.solution.rank[*s], *s));
        lower.dedup();
        lower
    }

    fn system(&mut self, at: usize, knowledge: &Formula) -> Option<Ranked> {
        // The system's outputs are observed, so all states of the set have the same
        // ones: the knowledge after letter σ is the set with σ's outputs.
        let state = self.model(&[knowledge, &Formula::Turn(Player::System)])?;
        let inputs_only = without_outputs(self.game, knowledge, &state);
        let mut successors = Vec::new();
        let mut rank = 0;
        for abstract_move in self.abstract_game.moves[at].clone() {
            let Some(letter) = abstract_move.letter else { continue };
            let guard = &self.game.system_guards[letter];
            if !matches!(guard, Formula::Const(true)) && self.model(&[knowledge, guard]).is_none() {
                continue;
            }
            let after = Formula::and([
                inputs_only.clone(),
                self.game.letter_formula(&self.game.alphabet[letter], Time::Current),
            ]);
            let child = self
                .candidates(at, &abstract_move.successors)
                .into_iter()
                .find_map(|next| self.visit(next, after.clone()))?;
            rank = rank.max(self.sets[child].rank + 1);
            successors.push((Some(letter), child));
        }
        if successors.is_empty() {
            return None;
        }
        Some((rank, successors))
    }

    fn environment(&mut self, at: usize, knowledge: &Formula) -> Option<Ranked> {
        let abstract_move = self.abstract_game.moves[at].first()?.clone();
        let post = self.post(knowledge)?;
        let before = self.model(&[knowledge, &Formula::Turn(Player::Environment)])?;
        let readings: Vec<(VarId, Value)> =
            self.game.sensors.iter().map(|sensor| (sensor.var, before[sensor.var.0].clone())).collect();
        for next in self.candidates(at, &abstract_move.successors) {
            let abstract_next = knowledge_formula(self.predicates, &self.abstract_game.sets[next]);
            let turn = Formula::Turn(Player::System);
            let Some(state) = self.model(&[&post, &abstract_next, &turn]) else { continue };
            // Keep the old readings where the environment can, else the model's.
            let kept = self.observation(&state, &readings);
            let observation = if self.model(&[&post, &abstract_next, &turn, &kept]).is_some() {
                kept
            } else {
                self.observation(&state, &[])
            };
            let successor = pinned(self.game, &post, &observation);
            if let Some(child) = self.visit(next, successor) {
                return Some((self.sets[child].rank + 1, vec![(None, child)]));
            }
        }
        None
    }

    /// ∃ the state before. knowledge ∧ T₂, over current variables.
    fn post(&mut self, knowledge: &Formula) -> Option<Formula> {
        let game = self.game;
        let body = SmtFormula::and(&[
            self.encoder.domain(0),
            self.encoder.formula(&game.invariant(Time::Current), 0, 0),
            self.encoder.formula(knowledge, 0, 0),
            self.encoder.formula(&game.environment_transition(), 0, 1),
        ]);
        let before = self.encoder.variables(0);
        let projected = project_explained(&before, &body, Phase::Analysis, None, MODEL_VALUE_CUBES).ok()?;
        self.encoder.decode(&projected, 1).ok().map(crate::ir::linear::without_redundant_bounds)
    }
}

/// `var == value` as a formula over current variables.
fn equals(game: &Game, var: VarId, value: &Value) -> Formula {
    match (value, game.var(var).sort) {
        (Value::Bool(true), _) => Formula::BoolVar(var, Time::Current),
        (Value::Bool(false), _) => Formula::BoolVar(var, Time::Current).negate(),
        (Value::Num(number), _) => {
            Formula::Compare(Comparison::Eq, Term::Var(var, Time::Current), Term::Const(number.clone()))
        }
        (Value::Enum(index), Sort::Enum(id)) => EnumTerm::Var(var, Time::Current).eq(EnumTerm::Value(id, *index)),
        (Value::Enum(_), _) => Formula::Const(false),
    }
}

/// The knowledge with its outputs replaced by their (one) value: a formula over inputs.
fn without_outputs(game: &Game, knowledge: &Formula, state: &[Value]) -> Formula {
    let values: HashMap<VarId, usize> = game
        .outputs()
        .filter_map(|var| match state[var.0] {
            Value::Enum(index) => Some((var, index)),
            _ => None,
        })
        .collect();
    substitute(game, knowledge, &|var| values.get(&var).copied(), &HashMap::new())
}

/// The post-image with the readings the observation pins substituted (so that bounds
/// the pinned values make redundant fold away), and the observation conjoined.
fn pinned(game: &Game, post: &Formula, observation: &Formula) -> Formula {
    let mut numbers = HashMap::new();
    if let Formula::And(parts) = observation {
        for part in parts {
            if let Formula::Compare(Comparison::Eq, Term::Var(var, Time::Current), Term::Const(value)) = part {
                numbers.insert(*var, value.clone());
            }
        }
    } else if let Formula::Compare(Comparison::Eq, Term::Var(var, Time::Current), Term::Const(value)) = observation {
        numbers.insert(*var, value.clone());
    }
    let substituted = substitute(game, post, &|_| None, &numbers);
    Formula::and([crate::ir::linear::without_redundant_bounds(substituted), observation.clone()])
}

/// `formula` with enum variables `enums` gives a value for and numeric variables in
/// `numbers` replaced by constants (current time only), folded by the IR's constructors.
fn substitute(
    game: &Game,
    formula: &Formula,
    enums: &dyn Fn(VarId) -> Option<usize>,
    numbers: &HashMap<VarId, crate::ir::Rational>,
) -> Formula {
    let term = |value: &Term| substitute_term(game, value, enums, numbers);
    let enum_term = |value: &EnumTerm| substitute_enum(game, value, enums, numbers);
    let again = |inner: &Formula| substitute(game, inner, enums, numbers);
    match formula {
        Formula::Const(_) | Formula::BoolVar(..) | Formula::Turn(_) => formula.clone(),
        Formula::Not(inner) => again(inner).negate(),
        Formula::And(parts) => Formula::and(parts.iter().map(again)),
        Formula::Or(parts) => Formula::or(parts.iter().map(again)),
        Formula::Implies(a, b) => Formula::Implies(Box::new(again(a)), Box::new(again(b))),
        Formula::Iff(a, b) => Formula::Iff(Box::new(again(a)), Box::new(again(b))),
        Formula::Compare(comparison, a, b) => fold_compare(*comparison, term(a), term(b)),
        Formula::EnumEq(a, b) => match (enum_term(a), enum_term(b)) {
            (EnumTerm::Value(_, x), EnumTerm::Value(_, y)) => Formula::Const(x == y),
            (a, b) => Formula::EnumEq(a, b),
        },
        Formula::Ite(condition, then, otherwise) => {
            Formula::Ite(Box::new(again(condition)), Box::new(again(then)), Box::new(again(otherwise)))
        }
    }
}

fn substitute_term(
    game: &Game,
    term: &Term,
    enums: &dyn Fn(VarId) -> Option<usize>,
    numbers: &HashMap<VarId, crate::ir::Rational>,
) -> Term {
    match term {
        Term::Var(var, Time::Current) => {
            numbers.get(var).map_or_else(|| term.clone(), |value| Term::Const(value.clone()))
        }
        Term::Const(_) | Term::Var(..) => term.clone(),
        Term::Add(parts) => Term::Add(parts.iter().map(|part| substitute_term(game, part, enums, numbers)).collect()),
        Term::Scale(factor, inner) => {
            Term::Scale(factor.clone(), Box::new(substitute_term(game, inner, enums, numbers)))
        }
        Term::Ite(condition, then, otherwise) => Term::Ite(
            Box::new(substitute(game, condition, enums, numbers)),
            Box::new(substitute_term(game, then, enums, numbers)),
            Box::new(substitute_term(game, otherwise, enums, numbers)),
        ),
    }
}

fn substitute_enum(
    game: &Game,
    term: &EnumTerm,
    enums: &dyn Fn(VarId) -> Option<usize>,
    numbers: &HashMap<VarId, crate::ir::Rational>,
) -> EnumTerm {
    match term {
        EnumTerm::Var(var, Time::Current) => match (enums(*var), game.var(*var).sort) {
            (Some(index), Sort::Enum(id)) => EnumTerm::Value(id, index),
            _ => term.clone(),
        },
        EnumTerm::Value(..) | EnumTerm::Var(..) => term.clone(),
        EnumTerm::Ite(condition, then, otherwise) => EnumTerm::Ite(
            Box::new(substitute(game, condition, enums, numbers)),
            Box::new(substitute_enum(game, then, enums, numbers)),
            Box::new(substitute_enum(game, otherwise, enums, numbers)),
        ),
    }
}

/// `formula` with `turn == p` decided for states of `player`'s turn.
fn with_turn(formula: &Formula, player: Player) -> Formula {
    match formula {
        Formula::Turn(p) => Formula::Const(*p == player),
        Formula::Const(_) | Formula::BoolVar(..) | Formula::Compare(..) | Formula::EnumEq(..) => formula.clone(),
        Formula::Not(inner) => with_turn(inner, player).negate(),
        Formula::And(parts) => Formula::and(parts.iter().map(|part| with_turn(part, player))),
        Formula::Or(parts) => Formula::or(parts.iter().map(|part| with_turn(part, player))),
        Formula::Implies(a, b) => Formula::Implies(Box::new(with_turn(a, player)), Box::new(with_turn(b, player))),
        Formula::Iff(a, b) => Formula::Iff(Box::new(with_turn(a, player)), Box::new(with_turn(b, player))),
        Formula::Ite(condition, then, otherwise) => Formula::Ite(
            Box::new(with_turn(condition, player)),
            Box::new(with_turn(then, player)),
            Box::new(with_turn(otherwise, player)),
        ),
    }
}

/// A comparison of two terms, decided when both are constants.
fn fold_compare(comparison: Comparison, a: Term, b: Term) -> Formula {
    let constant = |term: &Term| {
        crate::ir::linear::LinearExpr::of_term(term)
            .filter(|linear| linear.coefficients.is_empty())
            .map(|linear| linear.constant)
    };
    match (constant(&a), constant(&b)) {
        (Some(x), Some(y)) => Formula::Const(comparison.holds(&x, &y)),
        _ => Formula::Compare(comparison, a, b),
    }
}

/// The knowledge's written form: its conjuncts printed, sorted and without repeats, so
/// that knowledge reached in two orders is found equal.
fn written(game: &Game, knowledge: &Formula) -> String {
    let mut parts: Vec<String> = match knowledge {
        Formula::And(parts) => parts.iter().map(|part| game.show(part).to_string()).collect(),
        other => vec![game.show(other).to_string()],
    };
    parts.sort();
    parts.dedup();
    parts.join(" && ")
}
