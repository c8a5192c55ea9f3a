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
//! projection, cut to one concrete observation (each reading at its initial value
//! where the environment can put it there, else kept as it was where the environment
//! can keep it, so that knowledge reached along different letters meets again).
//! Equal knowledge at the same abstract set is one node, so the result is a DAG. When
//! every leaf's knowledge meets the unsafe states (or has no allowed letter), it is the
//! environment's winning strategy in the knowledge game: an unrealizability
//! certificate (`certify::knowledge`), checked from the model alone. When it does not,
//! nothing is concluded: the caller analyses the tree as before.

use std::collections::HashMap;
use std::time::Instant;

use crate::abstraction::{knowledge_formula, AbstractGame, Predicates};
use crate::game::Solution;
use crate::ir::eval::Value;
use crate::ir::rewrite::{fold_turn, map_formula, value_formula, Rewrite};
use crate::ir::{Comparison, EnumId, Formula, Game, Player, Sort, Term, Time, VarId};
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
        root_readings: Vec::new(),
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
    search.root_readings = game.sensors.iter().map(|sensor| (sensor.var, model[sensor.var.0].clone())).collect();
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
    /// Every sensor's reading in the initial observation (the environment's moves steer
    /// readings back to these where they can).
    root_readings: Vec<(VarId, Value)>,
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
        let mut parts: Vec<Formula> = game.outputs().map(|var| value_formula(game, var, &state[var.0])).collect();
        for sensor in &game.sensors {
            let reports = truth(&sensor.condition);
            if !matches!(sensor.condition, Formula::Const(_)) {
                parts.push(if reports { sensor.condition.clone() } else { sensor.condition.clone().negate() });
            }
            if reports {
                let value = keep.iter().find(|(var, _)| *var == sensor.var).map_or(&state[sensor.var.0], |(_, v)| v);
                parts.push(value_formula(game, sensor.var, value));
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
        let game = self.game;
        // Merged intervals of the hidden integers: a post-image's cubes overlap, and
        // their order follows z3's models, so the same knowledge came in many forms.
        let knowledge = crate::ir::linear::merged_integer_intervals(&fold_turn(&knowledge, player), &|var| {
            game.var(var).sort == Sort::Int
        });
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
        // ones: the knowledge after letter σ is the set with σ's outputs (and the
        // inputs σ updates, always observed and so one value in all of it, at their
        // new values).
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
            // An input the letter updates from what the system does not see (a hidden
            // position the robot's own step moves) has many values in the set: the
            // knowledge after the move is the exact post-image, as after the
            // environment's moves.
            let moved = if updates_known(self.game, letter) {
                after_updates(self.game, &inputs_only, &state, letter)
            } else if let Some(shifted) = shifted(self.game, &inputs_only, &state, letter) {
                shifted
            } else {
                self.system_post(knowledge, letter)?
            };
            let after = Formula::and([moved, self.game.letter_formula(&self.game.alphabet[letter], Time::Current)]);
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
            let Some(mut state) = self.model(&[&post, &abstract_next, &turn]) else { continue };
            // Each reading at its value in the initial observation where the environment
            // can put it there, else as it was, else as a model has it: knowledge reached
            // along different letters then meets again even where the system's own moves
            // change what it reads (a robot's observed row that the environment can
            // move back, in the update and phase encodings of the box game). `state`
            // satisfies the readings pinned so far: a value it has needs no check.
            let mut pinned_readings: Vec<(VarId, Value)> = Vec::new();
            let mut fixed = Formula::Const(true);
            // `readings` and `root_readings` are in the order of the sensors (taken out
            // for the loop, whose checks borrow the search, and put back after it).
            let root_readings = std::mem::take(&mut self.root_readings);
            for ((sensor, (var, before_value)), (_, root_value)) in
                self.game.sensors.iter().zip(&readings).zip(&root_readings)
            {
                // A reading is pinned only where the sensor reports it: a hidden value
                // pinned would choose the state, not the observation.
                if sensor.condition == Formula::Const(false) {
                    continue;
                }
                for value in [root_value, before_value] {
                    let pin = Formula::and([sensor.condition.clone(), value_formula(self.game, *var, value)]);
                    let holds = state[var.0] == *value
                        && crate::ir::eval::eval_formula(
                            &sensor.condition,
                            &crate::ir::eval::Valuation::current(&state, Player::System),
                        );
                    let candidate = Formula::and([fixed.clone(), pin]);
                    if !holds {
                        match self.model(&[&post, &abstract_next, &turn, &candidate]) {
                            Some(witness) => state = witness,
                            None => continue,
                        }
                    }
                    pinned_readings.push((*var, value.clone()));
                    fixed = candidate;
                    break;
                }
            }
            self.root_readings = root_readings;
            let observation = self.observation(&state, &pinned_readings);
            let successor = pinned(&post, &observation);
            if let Some(child) = self.visit(next, successor) {
                return Some((self.sets[child].rank + 1, vec![(None, child)]));
            }
        }
        None
    }

    /// ∃ the state before. knowledge ∧ T₂, over current variables.
    fn post(&mut self, knowledge: &Formula) -> Option<Formula> {
        self.post_by(knowledge, &self.game.environment_transition())
    }

    /// ∃ the state before. knowledge ∧ T₁(σ): the system's move with `letter`'s
    /// updates, over current variables (outputs conjoined by the caller).
    fn system_post(&mut self, knowledge: &Formula, letter: usize) -> Option<Formula> {
        self.post_by(knowledge, &self.game.system_transition(letter))
    }

    fn post_by(&mut self, knowledge: &Formula, transition: &Formula) -> Option<Formula> {
        let game = self.game;
        let body = SmtFormula::and(&[
            self.encoder.domain(0),
            self.encoder.formula(&game.invariant(Time::Current), 0, 0),
            self.encoder.formula(knowledge, 0, 0),
            self.encoder.formula(transition, 0, 1),
        ]);
        let before = self.encoder.variables(0);
        let projected = project_explained(&before, &body, Phase::Analysis, None, MODEL_VALUE_CUBES).ok()?;
        self.encoder.decode(&projected, 1).ok().map(crate::ir::linear::without_redundant_bounds)
    }
}

/// The knowledge with its outputs replaced by their (one) value: a formula over inputs.
fn without_outputs(game: &Game, knowledge: &Formula, state: &[Value]) -> Formula {
    let values: HashMap<VarId, (EnumId, usize)> = game
        .outputs()
        .filter_map(|var| match (&state[var.0], game.var(var).sort) {
            (Value::Enum(index), Sort::Enum(id)) => Some((var, (id, *index))),
            _ => None,
        })
        .collect();
    let enum_value = |var| values.get(&var).copied();
    map_formula(
        knowledge,
        &Rewrite {
            rename: &|var, time| Some((var, time)),
            enum_value: &enum_value,
            number: &|_, _| None,
            truth: &|_, _| None,
        },
    )
}

/// Whether every input `letter` updates is always observed and gets a value from
/// always-observed inputs: then it has one value in a knowledge set, before and after.
fn updates_known(game: &Game, letter: usize) -> bool {
    game.updates_of(letter).iter().all(|update| known_update(game, update))
}

/// Whether `update` sets an always-observed input from always-observed inputs and
/// outputs.
fn known_update(game: &Game, update: &crate::ir::SystemUpdate) -> bool {
    let mut known = game.always_observed(update.var);
    let formula = update.formula();
    formula.for_each_var(&mut |var, time| {
        known &= time == Time::Next || game.var(var).role == crate::ir::Role::Output || game.always_observed(var);
    });
    known
}

/// `knowledge` after a system move with `letter` whose updates of hidden inputs are
/// shifts, `h' == h + t` with `t` over outputs and always-observed inputs (one value in
/// the set, read from `state`): the set after the move is `knowledge[h := h - t]`, the
/// exact post-image without a projection (a robot's own step moving its hidden
/// position: the box game with system updates made 19,000 solver calls in projections
/// of these). The other updated inputs as [`after_updates`]. `None` when an update of
/// a hidden input is not such a shift.
fn shifted(game: &Game, knowledge: &Formula, state: &[Value], letter: usize) -> Option<Formula> {
    use crate::ir::eval::{eval_term, Valuation};
    use crate::ir::{SystemUpdate, UpdateValue};
    let updates = game.updates_of(letter);
    let observed = |var: VarId| game.var(var).role == crate::ir::Role::Output || game.always_observed(var);
    let mut inverse: Vec<SystemUpdate> = Vec::new();
    let mut known: Vec<SystemUpdate> = Vec::new();
    for update in updates {
        if observed(update.var) {
            known.push(update.clone());
            continue;
        }
        let UpdateValue::Num(term) = &update.value else { return None };
        // `h + t`: `h`'s coefficient 1, every other variable of `t` one that has one
        // value in the set and that the letter does not update (its old value counts).
        let mut linear = crate::ir::linear::LinearExpr::of_term(term)?;
        if linear.coefficients.remove(&(update.var, Time::Current)) != Some(crate::ir::Rational::one()) {
            return None;
        }
        let fixed =
            linear.coefficients.keys().all(|(var, _)| observed(*var) && updates.iter().all(|other| other.var != *var));
        if !fixed {
            return None;
        }
        let shift = eval_term(&linear.to_term(), &Valuation::new(state, state, Player::System));
        let back = Term::Var(update.var, Time::Current).minus(Term::Const(shift));
        inverse.push(SystemUpdate { var: update.var, value: UpdateValue::Num(back) });
    }
    if !known.iter().all(|update| known_update(game, update)) {
        return None;
    }
    let moved = crate::ir::rewrite::after_updates(knowledge, &inverse);
    Some(after_these_updates(game, &moved, state, letter, &known))
}

/// `knowledge` after a system move with `letter` that updates inputs: each updated
/// input's old value (the same in every state of the set, since it is always observed)
/// substituted, and its new value, computed from `state`, conjoined.
fn after_updates(game: &Game, knowledge: &Formula, state: &[Value], letter: usize) -> Formula {
    after_these_updates(game, knowledge, state, letter, game.updates_of(letter))
}

fn after_these_updates(
    game: &Game,
    knowledge: &Formula,
    state: &[Value],
    letter: usize,
    updates: &[crate::ir::SystemUpdate],
) -> Formula {
    if updates.is_empty() {
        return knowledge.clone();
    }
    let old = |var: VarId| updates.iter().any(|update| update.var == var).then(|| &state[var.0]);
    let enum_value = |var: VarId| match (old(var), game.var(var).sort) {
        (Some(Value::Enum(index)), Sort::Enum(id)) => Some((id, *index)),
        _ => None,
    };
    let number = |var: VarId, time| match (old(var), time) {
        (Some(Value::Num(value)), Time::Current) => Some(value.clone()),
        _ => None,
    };
    let truth = |var: VarId, time| match (old(var), time) {
        (Some(Value::Bool(value)), Time::Current) => Some(*value),
        _ => None,
    };
    let rest = map_formula(
        knowledge,
        &Rewrite { rename: &|var, time| Some((var, time)), enum_value: &enum_value, number: &number, truth: &truth },
    );
    let next = crate::ir::eval::after_system_move(game, state, letter);
    Formula::and(
        std::iter::once(rest).chain(updates.iter().map(|update| value_formula(game, update.var, &next[update.var.0]))),
    )
}

/// The post-image with the readings the observation pins substituted (so that bounds
/// the pinned values make redundant fold away), and the observation conjoined.
fn pinned(post: &Formula, observation: &Formula) -> Formula {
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
    let number = |var, time| if time == Time::Current { numbers.get(&var).cloned() } else { None };
    let substituted = map_formula(
        post,
        &Rewrite {
            rename: &|var, time| Some((var, time)),
            enum_value: &|_| None,
            number: &number,
            truth: &|_, _| None,
        },
    );
    Formula::and([crate::ir::linear::without_redundant_bounds(substituted), observation.clone()])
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
