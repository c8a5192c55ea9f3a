//! The symbolic engine: the greatest fixpoint of the system's safe, controllable states
//! over concrete states, for games in which the system observes every input (every
//! input's sensor is `observe x always`; predicate sensors then add nothing). There the
//! knowledge-based subset construction is the identity and no abstraction is needed:
//! the winning region is computed directly, as GenSys does, with quantifier elimination
//! by psg's model-based projection ([`crate::smt::project`]).
//!
//! The regions are kept per value of the output `u` (a letter of Σ), as IR formulas
//! over the inputs:
//! - `S_k[τ]`: system states with `u = τ` from which the system stays safe for k more
//!   rounds; `S_0[τ]` is the safe ones.
//! - `N_k[σ] = safe ∧ ∀x'. T₂(x, σ, x') → S_k[σ](x')`: environment states with `u = σ`
//!   all of whose moves stay in `S_k`; computed as `safe ∧ ¬∃x'. T₂ ∧ ¬S_k[σ](x')`.
//! - `S_{k+1}[τ] = safe ∧ ⋁_σ guard_σ(τ, x) ∧ N_k[σ](x[σ])`, where `x[σ]` is `x`
//!   with the inputs σ's move updates at their new values (docs/semantics.md, "System
//!   updates"): the system's move is deterministic, so its pre-image is a
//!   substitution.
//!
//! Each round is one call of [`Fixpoint::round`], in a fresh z3 context (so the
//! formulas found depend only on the game), and is simplified in context so formulas
//! stay small. `S_{k+1} ⊆ S_k` always; the run ends
//! - *realizable* when `S_k ⊆ S_{k+1}` (a fixpoint) and every initial state lies in it;
//!   the [`Controller`] picks, in a system state, the first letter whose guard holds
//!   and whose environment region contains the state; its memory states are the
//!   regions, an inductive invariant the certificate checker confirms;
//! - *unrealizable* as soon as an initial state lies outside `S_k` or `N_k`: the
//!   environment then wins within k rounds. The complements of the regions are its
//!   attractor layers, and [`Fixpoint::losing_tree`] unrolls them from one initial
//!   state into a concrete counter-strategy (every allowed letter branched, each
//!   environment move a concrete state the solver found, in exact arithmetic).
//!
//! It imports `ir`, `smt` and the certificate types of `certify` only; the engine
//! (`crate::engine`) decides when it applies and turns its results into verdicts.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::time::{Duration, Instant};

use crate::certify::{Accelerated, Controller, Edge, Fact, MemoryState, ObservationKey, Turn};
use crate::ir::eval::{after_system_move, eval_formula, Valuation, Value};
use crate::ir::rewrite::{after_updates, fold_turn, map_formula, pin_inputs, shift_to_next, Rewrite};
use crate::ir::{EnumId, Formula, Game, Letter, Player, Sort, Time, VarId};
use crate::smt::{simplify_in_context, Answer, Encoder, Phase, SmtFormula, SmtSolver};

mod accelerate;
pub mod recurrence;
mod simplify;

pub use accelerate::Acceleration;

#[cfg(test)]
mod tests;

/// The phase the fixpoint's solver calls count towards.
pub const PHASE: Phase = Phase::Abstraction;

/// Cubes of one projection that may fix variables psg cannot eliminate exactly to their
/// model values before the round gives up (`smt::ProjectionFailure::ModelValues`);
/// exact cubes have no limit but the deadline.
const MODEL_VALUE_CUBES: usize = 20_000;

/// Nodes the losing tree may have before psg gives up writing it.
pub const MAX_TREE_NODES: usize = 100_000;

/// Why the symbolic engine does not apply to a game.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NotApplicable {
    /// The inputs whose sensor is not `always`.
    pub hidden: Vec<String>,
}

impl std::fmt::Display for NotApplicable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<String> = self.hidden.iter().map(|name| format!("`{name}`")).collect();
        write!(
            f,
            "the symbolic engine needs every input observed always, and {} {} not (`observe {} always` would make it so)",
            names.join(", "),
            if names.len() == 1 { "is" } else { "are" },
            self.hidden.first().map_or("x", String::as_str)
        )
    }
}

/// Whether the symbolic engine decides `game`: every input's sensor is `always`.
pub fn applies(game: &Game) -> Result<(), NotApplicable> {
    let hidden: Vec<String> = game
        .sensors
        .iter()
        .filter(|sensor| sensor.condition != Formula::Const(true))
        .map(|sensor| game.var(sensor.var).name.clone())
        .collect();
    if hidden.is_empty() {
        Ok(())
    } else {
        Err(NotApplicable { hidden })
    }
}

/// Why a round stopped without a result.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Failure {
    /// The time limit ran out, while doing what is said.
    TimeLimit(&'static str),
    /// z3 answered unknown.
    SolverUnknown(String),
    /// A projection could not eliminate `variables` exactly, and more than `limit` of
    /// its cubes took their model values, while doing what is said.
    ProjectionLimit { limit: usize, variables: Vec<String>, during: &'static str },
    /// z3 gave back a formula psg cannot read as IR.
    Unreadable(String),
    /// The losing tree has more than [`MAX_TREE_NODES`] nodes.
    TreeTooLarge(usize),
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::TimeLimit(during) => write!(f, "the time limit was reached while {during}"),
            Failure::SolverUnknown(reason) => write!(f, "z3 answered unknown ({reason})"),
            Failure::ProjectionLimit { limit, variables, during } => write!(
                f,
                "the projection could not eliminate {} exactly, and more than {limit} cubes took its values one by one, while {during}",
                variables.join(", ")
            ),
            Failure::Unreadable(what) => write!(f, "{what}"),
            Failure::TreeTooLarge(nodes) => {
                write!(f, "the environment's winning strategy unrolls into more than {nodes} nodes")
            }
        }
    }
}

/// What one round concluded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RoundResult {
    /// Not yet a fixpoint, and every initial state is still inside.
    Continue,
    /// A fixpoint that contains every initial state.
    Realizable,
    /// An initial state outside the regions of this round.
    Unrealizable,
}

/// The game's formulas with the turn and the output fixed to each letter, over the
/// inputs only.
#[derive(Debug, Clone)]
struct Pieces {
    /// `¬E ∧ range invariant` in a system state with `u = τ`.
    safe_system: Vec<Formula>,
    /// The same in an environment state with `u = σ`.
    safe_environment: Vec<Formula>,
    /// `guards[τ][σ]`: σ is allowed in a system state with `u = τ`.
    guards: Vec<Vec<Formula>>,
    /// T₂ with `u = u' = σ`, over current and next inputs, with the next state's ranges.
    moves: Vec<Formula>,
    /// `init` in a system (environment) state with `u = τ`, with the ranges.
    init_system: Vec<Formula>,
    init_environment: Vec<Formula>,
    /// `E` in a system (environment) state with `u = τ`.
    unsafe_system: Vec<Formula>,
    unsafe_environment: Vec<Formula>,
    /// The goal (reach, Büchi or co-Büchi) in a system (environment) state with `u = τ`;
    /// `None` in a safety game.
    goal_system: Option<Vec<Formula>>,
    goal_environment: Option<Vec<Formula>>,
    /// `same_system[τ] = Some(τ₀)` when an earlier letter τ₀ has the same safe states
    /// and guards, so that its region is τ's too (the output often matters to neither);
    /// the same for environment regions (same safe states and moves).
    same_system: Vec<Option<usize>>,
    same_environment: Vec<Option<usize>>,
    /// Whether τ's initial states and regions are an earlier letter's (`same_system`
    /// with equal `init_system`): the initial-state check of that letter answered for
    /// τ too, so τ's is not asked (four of Cinderella's five letters, every round).
    repeats_system: Vec<bool>,
    repeats_environment: Vec<bool>,
}

impl Pieces {
    fn new(game: &Game) -> Self {
        let letters = &game.alphabet;
        let invariant = game.invariant(Time::Current);
        let unsafe_states = game.unsafe_states();
        let fixed = |formula: &Formula, turn: Player, letter: &Letter| specialise(game, formula, turn, letter);
        let unsafe_system: Vec<Formula> =
            letters.iter().map(|letter| fixed(&unsafe_states, Player::System, letter)).collect();
        let unsafe_environment: Vec<Formula> =
            letters.iter().map(|letter| fixed(&unsafe_states, Player::Environment, letter)).collect();
        let safe = |unsafe_states: &Formula| Formula::and([unsafe_states.clone().negate(), invariant.clone()]);
        let branches = game.environment_branches();
        let next_invariant = game.invariant(Time::Next);
        let mut pieces = Pieces {
            safe_system: unsafe_system.iter().map(safe).collect(),
            safe_environment: unsafe_environment.iter().map(safe).collect(),
            guards: letters
                .iter()
                .map(|from| game.system_guards.iter().map(|guard| fixed(guard, Player::System, from)).collect())
                .collect(),
            moves: letters
                .iter()
                .map(|letter| Formula::and([fixed(&branches, Player::Environment, letter), next_invariant.clone()]))
                .collect(),
            init_system: letters
                .iter()
                .map(|letter| Formula::and([fixed(&game.init, Player::System, letter), invariant.clone()]))
                .collect(),
            init_environment: letters
                .iter()
                .map(|letter| Formula::and([fixed(&game.init, Player::Environment, letter), invariant.clone()]))
                .collect(),
            goal_system: game
                .objective
                .goal()
                .map(|goal| letters.iter().map(|letter| fixed(goal, Player::System, letter)).collect()),
            goal_environment: game
                .objective
                .goal()
                .map(|goal| letters.iter().map(|letter| fixed(goal, Player::Environment, letter)).collect()),
            unsafe_system,
            unsafe_environment,
            same_system: Vec::new(),
            same_environment: Vec::new(),
            repeats_system: Vec::new(),
            repeats_environment: Vec::new(),
        };
        pieces.same_system = (0..letters.len())
            .map(|letter| {
                (0..letter).find(|&earlier| {
                    pieces.safe_system[earlier] == pieces.safe_system[letter]
                        && pieces.guards[earlier] == pieces.guards[letter]
                })
            })
            .collect();
        pieces.same_environment = (0..letters.len())
            .map(|letter| {
                (0..letter).find(|&earlier| {
                    pieces.safe_environment[earlier] == pieces.safe_environment[letter]
                        && pieces.moves[earlier] == pieces.moves[letter]
                        && pieces.same_system[earlier].unwrap_or(earlier)
                            == pieces.same_system[letter].unwrap_or(letter)
                })
            })
            .collect();
        pieces.repeats_system = repeats(&pieces.same_system, &pieces.init_system);
        pieces.repeats_environment = repeats(&pieces.same_environment, &pieces.init_environment);
        pieces
    }
}

/// Per letter, whether it has an earlier letter's region (`same`) and initial states.
fn repeats(same: &[Option<usize>], init: &[Formula]) -> Vec<bool> {
    same.iter().enumerate().map(|(letter, same)| same.is_some_and(|same| init[same] == init[letter])).collect()
}

/// How the controller selects a letter in a system state: the facts of its key (the
/// earlier letters' choices fail, this one's holds), the states where it does, and the
/// states where the letter wins (its memory state's formula).
type Selection = (Vec<Fact<Formula>>, Formula, Formula);

/// The regions of one round. Either list may be shorter than Σ after the round that
/// decides an unrealizable game: it stopped at the letter that decided (see
/// `Fixpoint::environment`).
#[derive(Debug, Clone, PartialEq)]
pub struct Regions {
    /// `S_k[τ]`, per letter.
    pub system: Vec<Formula>,
    /// `N_k[σ]`, per letter (empty for round 0, which has only `S_0`).
    pub environment: Vec<Formula>,
}

/// The fixpoint computation of one game, one round at a time.
#[derive(Debug, Clone)]
pub struct Fixpoint {
    pieces: Pieces,
    /// `S_0, S_1, …`: the system regions of every round so far.
    pub system: Vec<Vec<Formula>>,
    /// `N_0, N_1, …`: `environment[k]` is computed from `system[k]`.
    ///
    /// The round that decides an unrealizable game stops at the first letter whose
    /// initial states lie outside its region: its last regions may hold fewer letters
    /// than Σ has (only the root of the losing tree is in that round).
    pub environment: Vec<Vec<Formula>>,
    /// Where an initial state lost: the player whose state it is, its letter and the
    /// round whose region it is outside.
    pub lost_at: Option<(Player, usize, usize)>,
    pub finished: bool,
    /// With a reach goal, once the safety fixpoint above contains every initial state:
    /// the system's attractor to the goal inside it, one layer per round.
    pub reach: Option<Attractor>,
    /// With a Büchi or co-Büchi goal, which (`None` otherwise).
    pub recurrence_kind: Option<recurrence::Kind>,
    /// Its nested fixpoint inside the safety region, once that contains every initial
    /// state ([`recurrence`]).
    pub recurrence: Option<recurrence::Recurrence>,
}

/// The reach attractor (reach-avoid) inside the safety fixpoint's region `W = (S*, N*)`,
/// per letter as the safety regions are:
/// - `RS_0[τ] = S*[τ] ∧ goal`: from there the system stays safe forever, in `W`;
/// - `RE_j[σ] = N*[σ] ∧ (goal ∨ ¬∃x'. T₂ ∧ ¬RS_j[σ](x'))`;
/// - `RS_{j+1}[τ] = S*[τ] ∧ (goal ∨ ⋁_σ guard ∧ RE_j[σ] after σ's updates)`.
///
/// The layers grow; the game is won as soon as every initial state is inside, lost at
/// a fixpoint (no new system state) without. Where the layers grow by a shift along a
/// term, a round may instead add all further shifts at once, proved by a lemma
/// (`accelerate.rs`); a goal that takes unboundedly many rounds otherwise ends at the
/// iteration limit, never in a verdict.
#[derive(Debug, Clone, Default)]
pub struct Attractor {
    /// `RS_0, RS_1, …`.
    pub system: Vec<Vec<Formula>>,
    /// `RE_0, RE_1, …`: `environment[j]` is computed from `system[j]`.
    pub environment: Vec<Vec<Formula>>,
    /// `Some(true)` once every initial state is inside, `Some(false)` at a fixpoint
    /// that leaves one out.
    pub decided: Option<bool>,
    /// The rounds whose layers an acceleration lemma added (`environment[j]` and
    /// `system[j + 1]`, keyed by `j`), with the ranking that proves them.
    pub accelerated: BTreeMap<usize, Acceleration>,
    /// The directions whose lemmas failed, so as not to try each again every round.
    tried: accelerate::Tried,
}

impl Fixpoint {
    /// The fixpoint of `game`, before its first round. Panics never; call [`applies`]
    /// first to know whether its verdicts are the game's.
    pub fn new(game: &Game) -> Self {
        let pieces = Pieces::new(game);
        let first = pieces.safe_system.clone();
        let recurrence_kind = match game.objective {
            crate::ir::Objective::Buchi { .. } => Some(recurrence::Kind::Buchi),
            crate::ir::Objective::CoBuchi { .. } => Some(recurrence::Kind::CoBuchi),
            crate::ir::Objective::Safety | crate::ir::Objective::Reach { .. } => None,
        };
        Fixpoint {
            pieces,
            system: vec![first],
            environment: Vec::new(),
            lost_at: None,
            finished: false,
            reach: None,
            recurrence_kind,
            recurrence: None,
        }
    }

    /// One round of the Büchi or co-Büchi fixpoint inside the safety region.
    fn recurrence_round(
        &mut self,
        game: &Game,
        kind: recurrence::Kind,
        deadline: Option<Instant>,
    ) -> Result<RoundResult, Failure> {
        let safe = recurrence::Pair {
            system: self.system.last().cloned().unwrap_or_default(),
            environment: self.environment.last().cloned().unwrap_or_default(),
        };
        let nested = self.recurrence.get_or_insert_with(|| recurrence::Recurrence::new(kind, safe.clone()));
        nested.round(&self.pieces, game, &safe, deadline)
    }

    /// The environment's layers to the unsafe states: the complements of the safety
    /// rounds' regions. `B_{2k}`: the system states outside `S_k` and the environment
    /// states outside `N_{k-1}`; `B_{2k+1}`: outside `S_k` and `N_k` (the regions
    /// shrink, so the layers grow without repeating the ones below).
    pub fn unsafe_layers(&self, game: &Game) -> Vec<Formula> {
        let outside = |turn: Player, regions: &[Formula]| {
            Self::of_turn(game, turn, &regions.iter().map(|region| region.clone().negate()).collect::<Vec<_>>())
        };
        let mut layers = Vec::new();
        for (k, system) in self.system.iter().enumerate() {
            let below = k.checked_sub(1).and_then(|k| self.environment.get(k));
            layers.push(Formula::or(
                std::iter::once(outside(Player::System, system))
                    .chain(below.map(|environment| outside(Player::Environment, environment))),
            ));
            if let Some(environment) = self.environment.get(k) {
                layers.push(Formula::or([outside(Player::System, system), outside(Player::Environment, environment)]));
            }
        }
        layers
    }

    /// An initial state outside a lost Büchi or co-Büchi game's region, with its turn.
    pub fn recurrence_start(&self, game: &Game, timeout: Option<Duration>) -> Result<(Player, Vec<Value>), Failure> {
        let Some(region) = self
            .recurrence
            .as_ref()
            .filter(|nested| nested.decided == Some(false))
            .and_then(|nested| nested.losing_region())
        else {
            return Err(Failure::Unreadable("the nested fixpoint did not lose".to_string()));
        };
        crate::smt::in_fresh_context(|| {
            let mut encoder = Encoder::new(game);
            for letter in 0..game.alphabet.len() {
                for (player, init, inside) in [
                    (Player::System, &self.pieces.init_system[letter], &region.system[letter]),
                    (Player::Environment, &self.pieces.init_environment[letter], &region.environment[letter]),
                ] {
                    let start = Formula::and([init.clone(), inside.clone().negate()]);
                    if let Some(values) = model_state(&mut encoder, &start, game, letter, timeout)? {
                        return Ok((player, values));
                    }
                }
            }
            Err(Failure::Unreadable("every initial state lies in the region".to_string()))
        })
    }

    /// The number of rounds computed (the attractor's too).
    pub fn rounds(&self) -> usize {
        self.environment.len()
            + self.reach.as_ref().map_or(0, |reach| reach.environment.len())
            + self.recurrence.as_ref().map_or(0, recurrence::Recurrence::rounds)
    }

    /// The winning region of the last round, per letter, for reports: `(S[τ], N[σ])`.
    pub fn last(&self) -> Regions {
        Regions {
            system: self.system.last().cloned().unwrap_or_default(),
            environment: self.environment.last().cloned().unwrap_or_default(),
        }
    }

    /// Whether the next round is one of the goal's (the reach attractor or the Büchi or
    /// co-Büchi nested fixpoint), the safety region around it being computed.
    pub fn in_goal_phase(&self) -> bool {
        self.finished && self.lost_at.is_none() && self.pieces.goal_system.is_some()
    }

    /// The regions the goal's last round computed, per letter, for reports: the
    /// attractor's last layers (reach), or the nested fixpoint's last sets (Büchi,
    /// co-Büchi); empty before the first such round.
    pub fn last_goal_regions(&self) -> Vec<Formula> {
        if let Some(reach) = &self.reach {
            return reach.system.last().into_iter().chain(reach.environment.last()).flatten().cloned().collect();
        }
        let Some(nested) = &self.recurrence else { return Vec::new() };
        let last = nested.inner.last().or(nested.base.as_ref()).or(nested.outer.last());
        last.map(|pair| pair.system.iter().chain(&pair.environment).cloned().collect()).unwrap_or_default()
    }

    /// The last round's regions simplified as the fixpoint simplifies the system's
    /// (the environment's are kept as the projection gave them until the fixpoint is
    /// reached, see `round`), in a fresh z3 context: for people to read.
    pub fn readable_last(&self, game: &Game, deadline: Option<Instant>) -> Result<Regions, Failure> {
        let last = self.last();
        crate::smt::in_fresh_context(|| {
            let mut encoder = Encoder::new(game);
            // A list shorter than Σ (the round that decided) is simplified as far as it goes.
            Ok(Regions {
                system: simplified_all(&mut encoder, last.system, &self.pieces.same_system, deadline)?,
                environment: simplified_all(&mut encoder, last.environment, &self.pieces.same_environment, deadline)?,
            })
        })
    }

    /// Computes `N_k` from `S_k` and `S_{k+1}` from `N_k`, in a fresh z3 context.
    /// Round 0 also checks that the initial states are safe.
    pub fn round(&mut self, game: &Game, deadline: Option<Instant>) -> Result<RoundResult, Failure> {
        if self.finished && self.lost_at.is_none() && self.pieces.goal_system.is_some() {
            if let Some(kind) = self.recurrence_kind {
                return self.recurrence_round(game, kind, deadline);
            }
            return self.reach_round(game, deadline);
        }
        if self.finished {
            return Ok(if self.lost_at.is_some() { RoundResult::Unrealizable } else { RoundResult::Realizable });
        }
        let pieces = &self.pieces;
        let current = self.system.last().cloned().unwrap_or_default();
        let k = self.environment.len();
        let computed = crate::smt::in_fresh_context(|| -> Result<_, Failure> {
            let mut encoder = Encoder::new(game);
            let mut round = RoundSolver::new();
            let left = || time_left(deadline);
            if k == 0 {
                for (letter, (init, region)) in pieces.init_system.iter().zip(&current).enumerate() {
                    if !pieces.repeats_system[letter] && outside(&mut round, &mut encoder, init, region, left())? {
                        return Ok(Err((Player::System, letter)));
                    }
                }
            }
            // N_k[σ] = safe ∧ ¬∃x'. T₂ ∧ ¬S_k[σ](x').
            let mut environment: Vec<Formula> = Vec::new();
            for (letter, safe) in pieces.safe_environment.iter().enumerate() {
                if let Some(same) = pieces.same_environment[letter] {
                    let region = environment[same].clone();
                    environment.push(region);
                    if !pieces.repeats_environment[letter]
                        && outside(
                            &mut round,
                            &mut encoder,
                            &pieces.init_environment[letter],
                            &environment[letter],
                            left(),
                        )?
                    {
                        return Ok(Ok((environment, None, Some(letter))));
                    }
                    continue;
                }
                // The current state's safety and domain are left out of the body: the
                // region conjoins the first, and every check asserts the second, so
                // the cubes stay free of both.
                let escape = Formula::and([pieces.moves[letter].clone(), shift_to_next(&current[letter]).negate()]);
                let body = crate::smt::SmtFormula::and(&[encoder.formula(&escape, 0, 1), encoder.domain(1)]);
                // Every next-state variable, the outputs' too (their domain is asserted).
                let next = encoder.variables(1);
                let escaping = round
                    .project(&next, &body, left())
                    .map_err(|failure| projection_failure(deadline, failure, "eliminating the environment's move"))?;
                let escaping = encoder.decode(&escaping, 0).map_err(Failure::Unreadable)?;
                let escaping = without_redundant_disjuncts(&mut round, &mut encoder, escaping, Some(safe), deadline)?;
                environment.push(Formula::and([safe.clone(), escaping.negate()]));
                // Whether an initial state lies outside is asked as soon as the
                // letter's region is known, before the other letters' projections and
                // before any simplification: a round that ends the game stops there
                // and keeps its regions as they are (the same states), because the
                // rest, two thirds of an unrealizable game's last round, would be for
                // nothing.
                if outside(&mut round, &mut encoder, &pieces.init_environment[letter], &environment[letter], left())? {
                    return Ok(Ok((environment, None, Some(letter))));
                }
            }
            // The environment's regions are not simplified here: the next projection
            // reads only the system's, which are built from these and simplified as a
            // whole, so simplifying both did the work twice (a quarter of Cinderella
            // 1.4's time). They are simplified once, for the controller and the
            // reports, when the fixpoint is reached.
            // S_{k+1}[τ] = safe ∧ ⋁_σ guard ∧ N_k[σ] after σ's updates.
            let mut system: Vec<Formula> = Vec::new();
            for (from, safe) in pieces.safe_system.iter().enumerate() {
                if let Some(same) = pieces.same_system[from] {
                    let region = system[same].clone();
                    system.push(region);
                } else {
                    let choices = Formula::or(environment.iter().enumerate().map(|(to, region)| {
                        Formula::and([pieces.guards[from][to].clone(), after_updates(region, game.updates_of(to))])
                    }));
                    let choices = without_redundant_disjuncts(&mut round, &mut encoder, choices, Some(safe), deadline)?;
                    system.push(Formula::and([safe.clone(), choices]));
                }
                if !pieces.repeats_system[from]
                    && outside(&mut round, &mut encoder, &pieces.init_system[from], &system[from], left())?
                {
                    return Ok(Ok((environment, Some((system, false)), Some(from))));
                }
            }
            let system = simplified_all(&mut encoder, system, &pieces.same_system, deadline)?;
            let mut stable = true;
            for (old, new) in current.iter().zip(&system) {
                match round.escapes(&mut encoder, old, new, left()) {
                    Ok(false) => {}
                    Ok(true) => {
                        stable = false;
                        break;
                    }
                    Err(reason) => return Err(unknown(deadline, reason, "comparing two rounds")),
                }
            }
            let environment = if stable {
                simplified_all(&mut encoder, environment, &pieces.same_environment, deadline)?
            } else {
                environment
            };
            Ok(Ok((environment, Some((system, stable)), None)))
        })?;
        match computed {
            Err((player, letter)) => {
                self.lost_at = Some((player, letter, 0));
                self.finished = true;
                self.environment.push(Vec::new());
                Ok(RoundResult::Unrealizable)
            }
            Ok((environment, system, lost)) => {
                self.environment.push(environment);
                let Some((system, stable)) = system else {
                    self.lost_at = Some((Player::Environment, lost.unwrap_or(0), k));
                    self.finished = true;
                    return Ok(RoundResult::Unrealizable);
                };
                self.system.push(system);
                if let Some(letter) = lost {
                    self.lost_at = Some((Player::System, letter, k + 1));
                    self.finished = true;
                    return Ok(RoundResult::Unrealizable);
                }
                if stable {
                    self.finished = true;
                    // With a goal, safety is only the region the attractor runs in.
                    return Ok(if self.pieces.goal_system.is_some() {
                        RoundResult::Continue
                    } else {
                        RoundResult::Realizable
                    });
                }
                Ok(RoundResult::Continue)
            }
        }
    }

    /// One round of the reach attractor (see [`Attractor`]), in a fresh z3 context.
    fn reach_round(&mut self, game: &Game, deadline: Option<Instant>) -> Result<RoundResult, Failure> {
        let pieces = &self.pieces;
        let (Some(goal_system), Some(goal_environment)) = (&pieces.goal_system, &pieces.goal_environment) else {
            return Err(Failure::Unreadable("a reach round of a game without a goal".to_string()));
        };
        let safe_system = self.system.last().cloned().unwrap_or_default();
        let safe_environment = self.environment.last().cloned().unwrap_or_default();
        let reach = self.reach.get_or_insert_with(|| Attractor {
            system: vec![safe_system
                .iter()
                .zip(goal_system)
                .map(|(w, goal)| Formula::and([w.clone(), goal.clone()]))
                .collect()],
            ..Attractor::default()
        });
        match reach.decided {
            Some(true) => return Ok(RoundResult::Realizable),
            Some(false) => return Ok(RoundResult::Unrealizable),
            None => {}
        }
        let current = reach.system.last().cloned().unwrap_or_default();
        let letters = game.alphabet.len();
        if let Some(last_environment) = reach.environment.last() {
            let attracted = accelerate::Attracted {
                game,
                pieces,
                goal_system,
                goal_environment,
                safe_system: &safe_system,
                safe_environment: &safe_environment,
                system: &current,
                environment: last_environment,
            };
            if let Some(lemma) = accelerate::lemma(&attracted, &reach.system, &mut reach.tried, deadline)? {
                let (environment, system, inside) = crate::smt::in_fresh_context(|| -> Result<_, Failure> {
                    let mut encoder = Encoder::new(game);
                    let mut round = RoundSolver::new();
                    let none = vec![None; letters];
                    let system = simplified_all(&mut encoder, lemma.system, &none, deadline)?;
                    let environment = simplified_all(&mut encoder, lemma.environment, &none, deadline)?;
                    let inside = initial_inside(&mut round, &mut encoder, pieces, &system, &environment, deadline)?;
                    Ok((environment, system, inside))
                })?;
                reach.accelerated.insert(reach.environment.len(), lemma.ranking);
                reach.environment.push(environment);
                reach.system.push(system);
                if inside {
                    reach.decided = Some(true);
                    return Ok(RoundResult::Realizable);
                }
                return Ok(RoundResult::Continue);
            }
        }
        let (environment, system, inside, stable) = crate::smt::in_fresh_context(|| -> Result<_, Failure> {
            let mut encoder = Encoder::new(game);
            let mut round = RoundSolver::new();
            let left = || time_left(deadline);
            let mut environment = Vec::with_capacity(letters);
            for letter in 0..letters {
                let escape = Formula::and([pieces.moves[letter].clone(), shift_to_next(&current[letter]).negate()]);
                let body = SmtFormula::and(&[encoder.formula(&escape, 0, 1), encoder.domain(1)]);
                let next = encoder.variables(1);
                let escaping = round
                    .project(&next, &body, left())
                    .map_err(|failure| projection_failure(deadline, failure, "eliminating the environment's move"))?;
                let escaping = encoder.decode(&escaping, 0).map_err(Failure::Unreadable)?;
                let forced = Formula::or([goal_environment[letter].clone(), escaping.negate()]);
                environment.push(Formula::and([safe_environment[letter].clone(), forced]));
            }
            let mut system = Vec::with_capacity(letters);
            for from in 0..letters {
                let choices = Formula::or(environment.iter().enumerate().map(|(to, region)| {
                    Formula::and([pieces.guards[from][to].clone(), after_updates(region, game.updates_of(to))])
                }));
                let forced = Formula::or([goal_system[from].clone(), choices]);
                system.push(Formula::and([safe_system[from].clone(), forced]));
            }
            let none = vec![None; letters];
            let system = simplified_all(&mut encoder, system, &none, deadline)?;
            let environment = simplified_all(&mut encoder, environment, &none, deadline)?;
            let inside = initial_inside(&mut round, &mut encoder, pieces, &system, &environment, deadline)?;
            let mut stable = true;
            if !inside {
                for (old, new) in current.iter().zip(&system) {
                    match round.escapes(&mut encoder, new, old, left()) {
                        Ok(false) => {}
                        Ok(true) => {
                            stable = false;
                            break;
                        }
                        Err(reason) => return Err(unknown(deadline, reason, "comparing two rounds")),
                    }
                }
            }
            Ok((environment, system, inside, stable))
        })?;
        reach.environment.push(environment);
        reach.system.push(system);
        if inside {
            reach.decided = Some(true);
            Ok(RoundResult::Realizable)
        } else if stable {
            reach.decided = Some(false);
            Ok(RoundResult::Unrealizable)
        } else {
            Ok(RoundResult::Continue)
        }
    }

    /// An initial state outside a lost reach game's attractor, with its turn: the start
    /// of every play the trap (or its unsafe layers) keeps from the goal, for the
    /// verdict's witness.
    pub fn trap_start(&self, game: &Game, timeout: Option<Duration>) -> Result<(Player, Vec<Value>), Failure> {
        let reach = self.reach.as_ref().filter(|reach| reach.decided == Some(false));
        let (Some(system), Some(environment)) =
            (reach.and_then(|reach| reach.system.last()), reach.and_then(|reach| reach.environment.last()))
        else {
            return Err(Failure::Unreadable("the attractor did not stop short of the initial states".to_string()));
        };
        crate::smt::in_fresh_context(|| {
            let mut encoder = Encoder::new(game);
            for letter in 0..game.alphabet.len() {
                for (player, init, region) in [
                    (Player::System, &self.pieces.init_system[letter], &system[letter]),
                    (Player::Environment, &self.pieces.init_environment[letter], &environment[letter]),
                ] {
                    let start = Formula::and([init.clone(), region.clone().negate()]);
                    if let Some(values) = model_state(&mut encoder, &start, game, letter, timeout)? {
                        return Ok((player, values));
                    }
                }
            }
            Err(Failure::Unreadable("every initial state lies in the attractor".to_string()))
        })
    }

    /// The full-state formula of per-letter regions of one turn: `turn ∧ u = τ ∧ R[τ]`
    /// for every letter.
    fn of_turn(game: &Game, turn: Player, regions: &[Formula]) -> Formula {
        Formula::or(regions.iter().enumerate().map(|(letter, region)| {
            Formula::and([
                Formula::Turn(turn),
                game.letter_formula(&game.alphabet[letter], Time::Current),
                region.clone(),
            ])
        }))
    }

    /// A won reach game's ranking over whole states: `L_0 = RS_0`, `L_{2j+1} = RS_j ∨
    /// RE_j` and `L_{2j+2} = RS_{j+1} ∨ RE_j` (each turn's regions grow, so the layers
    /// do): from a non-goal state of a layer that is not in the one below, the system's
    /// move or every environment move leads into the one below. An accelerated round j
    /// is one layer, `RS_{j+1} ∨ RE_j`, whose moves may also stay in it with its ranking
    /// term lowered (the second list). Empty before the attractor decided.
    pub fn ranking(&self, game: &Game) -> (Vec<Formula>, Vec<Accelerated<Formula>>) {
        let Some(reach) = self.reach.as_ref().filter(|reach| reach.decided == Some(true)) else {
            return (Vec::new(), Vec::new());
        };
        let system = |j: usize| Self::of_turn(game, Player::System, &reach.system[j]);
        let mut layers = vec![system(0)];
        let mut accelerated = Vec::new();
        for (j, environment) in reach.environment.iter().enumerate() {
            let environment = Self::of_turn(game, Player::Environment, environment);
            if let Some(acceleration) = reach.accelerated.get(&j) {
                layers.push(Formula::or([system(j + 1), environment]));
                accelerated.push(Accelerated {
                    layer: layers.len() - 1,
                    bound: acceleration.bound_formula(),
                    system_decrease: acceleration.system_decrease.to_string(),
                    environment_decrease: acceleration.environment_decrease.to_string(),
                });
                continue;
            }
            layers.push(Formula::or([system(j), environment.clone()]));
            layers.push(Formula::or([system(j + 1), environment]));
        }
        (layers, accelerated)
    }

    /// A lost reach game's refutation, once the safety region contained the initial
    /// states and the attractor stopped growing without them: the trap (every state
    /// outside the attractor) and the environment's layers to the unsafe states (the
    /// complements of the safety rounds' regions), into which the system can only
    /// escape from the trap. `None` otherwise.
    pub fn trap(&self, game: &Game) -> Option<(Formula, Vec<Formula>)> {
        let reach = self.reach.as_ref().filter(|reach| reach.decided == Some(false))?;
        // Inside the safety region only: a goal state outside it is lost all the same,
        // but by the unsafe layers, not by the trap (which must avoid the goal).
        let within = |regions: &[Formula], safe: &[Formula]| -> Vec<Formula> {
            regions
                .iter()
                .zip(safe)
                .map(|(region, safe)| Formula::and([safe.clone(), region.clone().negate()]))
                .collect()
        };
        let trap = Formula::or([
            Self::of_turn(game, Player::System, &within(reach.system.last()?, self.system.last()?)),
            Self::of_turn(game, Player::Environment, &within(reach.environment.last()?, self.environment.last()?)),
        ]);
        Some((trap, self.unsafe_layers(game)))
    }

    /// The controller of a realizable fixpoint (see the module comment), with only the
    /// memory states its initial keys reach (all of them in a reach game).
    pub fn controller(&self, game: &Game, timeout: Option<Duration>) -> Result<Controller<Formula>, Failure> {
        let pieces = &self.pieces;
        let system = self.system.last().cloned().unwrap_or_default();
        let environment = self.environment.last().cloned().unwrap_or_default();
        let letters = game.alphabet.len();
        crate::smt::in_fresh_context(|| {
            let mut encoder = Encoder::new(game);
            let satisfiable = |encoder: &mut Encoder, formula: &Formula| -> Result<bool, Failure> {
                let solver = SmtSolver::new(PHASE, timeout);
                solver.assert(&encoder.domain(0));
                solver.assert(&encoder.formula(formula, 0, 0));
                match solver.check() {
                    Answer::Sat => Ok(true),
                    Answer::Unsat => Ok(false),
                    Answer::Unknown(reason) => Err(Failure::SolverUnknown(reason)),
                }
            };
            // choice[τ][σ]: σ allowed and its environment region holds after σ's move.
            let choice: Vec<Vec<Formula>> = (0..letters)
                .map(|from| {
                    (0..letters)
                        .map(|to| {
                            let after = after_updates(&environment[to], game.updates_of(to));
                            Formula::and([pieces.guards[from][to].clone(), after])
                        })
                        .collect()
                })
                .collect();
            // The key that selects σ: the earlier letters' choices fail, σ's holds.
            let mut selections: Vec<Vec<Option<Selection>>> = Vec::new();
            for (from, choices) in choice.iter().enumerate() {
                let mut row = Vec::new();
                let mut facts: Vec<Fact<Formula>> = Vec::new();
                // One solver per source letter, σ's region asked under a push: the region
                // grows by one negated choice per selected letter, so the encoding of the
                // system region and of the earlier failures is made once, not per letter
                // (the phase encodings' 9×9 letters spent most of their controller here).
                let solver = SmtSolver::new(PHASE, timeout);
                solver.assert(&encoder.domain(0));
                solver.assert(&encoder.formula(&system[from], 0, 0));
                for allowed in choices {
                    let region = Formula::and(
                        std::iter::once(system[from].clone())
                            .chain(facts.iter().map(|fact| fact.formula.clone().negate()))
                            .chain([allowed.clone()]),
                    );
                    let encoded = encoder.formula(allowed, 0, 0);
                    solver.push();
                    solver.assert(&encoded);
                    let answer = solver.check();
                    solver.pop();
                    let selected = match answer {
                        Answer::Sat => true,
                        Answer::Unsat => false,
                        Answer::Unknown(reason) => return Err(Failure::SolverUnknown(reason)),
                    };
                    if selected {
                        solver.assert(&encoded.not());
                        let mut selecting = facts.clone();
                        selecting.push(Fact { formula: allowed.clone(), value: true });
                        // The memory state needs only that σ wins here: the earlier
                        // letters' failures make the key select one state, and are in
                        // the key already. Without them the formulas of a 3×3-letter
                        // game are a tenth as long, and the certificate's check is
                        // that much cheaper.
                        let winning = Formula::and([system[from].clone(), allowed.clone()]);
                        row.push(Some((selecting, region, winning)));
                        facts.push(Fact { formula: allowed.clone(), value: false });
                    } else {
                        row.push(None);
                    }
                }
                selections.push(row);
            }
            let observed: BTreeMap<String, bool> =
                game.inputs().map(|var| (game.var(var).name.clone(), true)).collect();
            let key = |facts: Vec<Fact<Formula>>| ObservationKey {
                observed: observed.clone(),
                reporting: BTreeMap::new(),
                readings: BTreeMap::new(),
                facts,
            };
            let state_of = |turn: Player, letter: usize| {
                Formula::and([Formula::Turn(turn), game.letter_formula(&game.alphabet[letter], Time::Current)])
            };
            // Memory states: environment σ is index σ; system (τ, σ) after them.
            let mut states: Vec<MemoryState<Formula>> = Vec::new();
            let mut system_index: BTreeMap<(usize, usize), usize> = BTreeMap::new();
            for (letter, region) in environment.iter().enumerate() {
                states.push(MemoryState {
                    id: letter,
                    turn: Turn::Environment,
                    formula: Formula::and([state_of(Player::Environment, letter), region.clone()]),
                    letter: None,
                    successors: Vec::new(),
                });
            }
            for (from, row) in selections.iter().enumerate() {
                for (to, selection) in row.iter().enumerate() {
                    if let Some((_, _, winning)) = selection {
                        system_index.insert((from, to), states.len());
                        states.push(MemoryState {
                            id: states.len(),
                            turn: Turn::System,
                            formula: Formula::and([state_of(Player::System, from), winning.clone()]),
                            letter: Some(game.letter_name(&game.alphabet[to])),
                            successors: vec![Edge { observation: key(Vec::new()), state: to }],
                        });
                    }
                }
            }
            for (letter, state) in states.iter_mut().enumerate().take(letters) {
                for (to, selection) in selections[letter].iter().enumerate() {
                    if let Some((facts, _, _)) = selection {
                        state
                            .successors
                            .push(Edge { observation: key(facts.clone()), state: system_index[&(letter, to)] });
                    }
                }
            }
            let mut initial = Vec::new();
            for letter in 0..letters {
                if satisfiable(&mut encoder, &pieces.init_environment[letter])? {
                    let at = Fact { formula: state_of(Player::Environment, letter), value: true };
                    initial.push(Edge { observation: key(vec![at]), state: letter });
                }
                for (to, selection) in selections[letter].iter().enumerate() {
                    let Some((facts, region, _)) = selection else { continue };
                    if satisfiable(&mut encoder, &Formula::and([pieces.init_system[letter].clone(), region.clone()]))? {
                        let at = Fact { formula: state_of(Player::System, letter), value: true };
                        let facts = std::iter::once(at).chain(facts.iter().cloned()).collect();
                        initial.push(Edge { observation: key(facts), state: system_index[&(letter, to)] });
                    }
                }
            }
            // A reach (Büchi, co-Büchi) game's ranking must lie in the controller's memory states, and it
            // goes where the safety controller alone never would: every memory state
            // with a state stays (system ones have one by construction).
            let mut roots = Vec::new();
            if !game.is_safety() {
                for (index, state) in states.iter().enumerate() {
                    if state.turn == Turn::System || satisfiable(&mut encoder, &state.formula)? {
                        roots.push(index);
                    }
                }
            }
            Ok(reachable_part(Controller { initial, states }, roots))
        })
    }

    /// The environment's winning strategy from an initial state outside the regions,
    /// unrolled into a tree of concrete states: at a system node every allowed letter,
    /// at an environment node one move (the solver's) into the lowest layer it can
    /// reach. Only for an unrealizable fixpoint.
    pub fn losing_tree(&self, game: &Game, timeout: Option<Duration>) -> Result<LosingTree, Failure> {
        let Some((player, letter, round)) = self.lost_at else {
            return Err(Failure::Unreadable("the fixpoint is not unrealizable".to_string()));
        };
        let pieces = &self.pieces;
        crate::smt::in_fresh_context(|| {
            let mut encoder = Encoder::new(game);
            let (init, region) = match player {
                Player::System => (&pieces.init_system[letter], &self.system[round][letter]),
                Player::Environment => (&pieces.init_environment[letter], &self.environment[round][letter]),
            };
            let start = Formula::and([init.clone(), region.clone().negate()]);
            let values = model_state(&mut encoder, &start, game, letter, timeout)?
                .ok_or_else(|| Failure::SolverUnknown("the losing initial state has vanished".to_string()))?;
            let mut tree = LosingTree { nodes: Vec::new() };
            let mut escapes: BTreeMap<(usize, usize), SmtSolver> = BTreeMap::new();
            let mut moves_made: BTreeMap<(usize, Vec<Value>), Vec<Value>> = BTreeMap::new();
            // The moves the solver found, per letter and layer, to try on other states.
            let mut found: BTreeMap<(usize, usize), Vec<Vec<Value>>> = BTreeMap::new();
            let mut queue: VecDeque<usize> = VecDeque::new();
            tree.nodes.push(LosingNode { turn: player, letter, values, children: Vec::new(), lost: false });
            queue.push_back(0);
            while let Some(index) = queue.pop_front() {
                if tree.nodes.len() > MAX_TREE_NODES {
                    return Err(Failure::TreeTooLarge(MAX_TREE_NODES));
                }
                let node = tree.nodes[index].clone();
                let valuation = Valuation::current(&node.values, node.turn);
                match node.turn {
                    Player::System => {
                        if eval_formula(&pieces.unsafe_system[node.letter], &valuation) {
                            tree.nodes[index].lost = true;
                            continue;
                        }
                        let allowed: Vec<usize> = (0..game.alphabet.len())
                            .filter(|&to| eval_formula(&pieces.guards[node.letter][to], &valuation))
                            .collect();
                        if allowed.is_empty() {
                            tree.nodes[index].lost = true;
                        }
                        for to in allowed {
                            let values = after_system_move(game, &node.values, to);
                            let child = tree.nodes.len();
                            tree.nodes.push(LosingNode {
                                turn: Player::Environment,
                                letter: to,
                                values,
                                children: Vec::new(),
                                lost: false,
                            });
                            tree.nodes[index].children.push((Some(to), child));
                            queue.push_back(child);
                        }
                    }
                    Player::Environment => {
                        if eval_formula(&pieces.unsafe_environment[node.letter], &valuation) {
                            tree.nodes[index].lost = true;
                            continue;
                        }
                        // The lowest layer this state is outside of, then the lowest
                        // system layer a move reaches.
                        let layer = self
                            .environment
                            .iter()
                            .position(|round| {
                                round.get(node.letter).is_some_and(|region| !eval_formula(region, &valuation))
                            })
                            .ok_or_else(|| {
                                Failure::Unreadable("a losing state lies in every environment region".to_string())
                            })?;
                        // The same state (and letter) often recurs in the tree: the
                        // system's choices differ but leave the state alike (emptying
                        // buckets that are empty). Its move is looked up, not solved again.
                        let key = (node.letter, node.values.clone());
                        let reused = || {
                            // A move found for another state often serves this one too
                            // (the stepmother pours into the same bucket); it is taken
                            // when exact evaluation shows it is a move from here that
                            // leaves the layer, as the solver's answer would be.
                            found.get(&(node.letter, layer)).and_then(|candidates: &Vec<Vec<Value>>| {
                                candidates
                                    .iter()
                                    .find(|next| {
                                        eval_formula(
                                            &self.pieces.moves[node.letter],
                                            &Valuation::new(&node.values, next, Player::Environment),
                                        ) && !eval_formula(
                                            &self.system[layer][node.letter],
                                            &Valuation::current(next, Player::System),
                                        )
                                    })
                                    .cloned()
                            })
                        };
                        let next = match moves_made.get(&key).cloned().or_else(reused) {
                            Some(next) => next,
                            None => {
                                // A move out of S_layer, the system region of the same
                                // round: the state is inside every earlier environment
                                // region, so no move leaves an earlier (larger) system
                                // region, the unsafe states S_0 among them, and asking
                                // for one would be a wasted unsatisfiable call. One
                                // solver per letter and layer, the move and the layer
                                // asserted once; each node only assumes its own state.
                                // (One solver for all, each behind an indicator, gave
                                // other models and a losing tree a third larger on
                                // Cinderella 1.9.)
                                let solver = escapes.entry((node.letter, layer)).or_insert_with(|| {
                                    let escape = Formula::and([
                                        self.pieces.moves[node.letter].clone(),
                                        shift_to_next(&self.system[layer][node.letter]).negate(),
                                    ]);
                                    let solver = SmtSolver::new(PHASE, timeout);
                                    solver.assert(&encoder.domain(0));
                                    solver.assert(&encoder.domain(1));
                                    solver.assert(&encoder.formula(&escape, 0, 1));
                                    solver
                                });
                                let here = encoder.formula(&pin_inputs(game, &node.values), 0, 1);
                                match solver.check_assuming(&[here]) {
                                    Answer::Sat => {}
                                    Answer::Unsat => {
                                        return Err(Failure::Unreadable(
                                            "no environment move leaves the winning region".to_string(),
                                        ))
                                    }
                                    Answer::Unknown(reason) => return Err(Failure::SolverUnknown(reason)),
                                }
                                let model = solver
                                    .model()
                                    .ok_or_else(|| Failure::SolverUnknown("sat without a model".to_string()))?;
                                let next = with_letter(game, &encoder.state(&model, 1), node.letter);
                                found.entry((node.letter, layer)).or_default().push(next.clone());
                                next
                            }
                        };
                        moves_made.entry(key).or_insert_with(|| next.clone());
                        let child = tree.nodes.len();
                        tree.nodes.push(LosingNode {
                            turn: Player::System,
                            letter: node.letter,
                            values: next,
                            children: Vec::new(),
                            lost: false,
                        });
                        tree.nodes[index].children.push((None, child));
                        queue.push_back(child);
                    }
                }
            }
            Ok(tree)
        })
    }
}

/// A tree of concrete states in which the environment wins: what the engine writes as
/// a counter-strategy.
#[derive(Debug, Clone, PartialEq)]
pub struct LosingTree {
    /// Node 0 is the root; children come after their parent.
    pub nodes: Vec<LosingNode>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LosingNode {
    pub turn: Player,
    /// The output's current value, as an index of Σ.
    pub letter: usize,
    /// Every variable's value, in declaration order (outputs included).
    pub values: Vec<Value>,
    /// `(letter chosen, child)`: a letter on a system node's edges.
    pub children: Vec<(Option<usize>, usize)>,
    /// An unsafe state, or a system state with no allowed letter.
    pub lost: bool,
}

impl LosingTree {
    /// Every root-to-leaf path, as node indices.
    pub fn paths(&self) -> Vec<Vec<usize>> {
        let mut out = Vec::new();
        let mut stack = vec![vec![0usize]];
        while let Some(path) = stack.pop() {
            let last = *path.last().unwrap_or(&0);
            let children = &self.nodes[last].children;
            if children.is_empty() {
                out.push(path);
                continue;
            }
            for (_, child) in children.iter().rev() {
                let mut longer = path.clone();
                longer.push(*child);
                stack.push(longer);
            }
        }
        out
    }
}

/// The memory states the initial keys reach, renumbered in breadth-first order.
fn reachable_part(controller: Controller<Formula>, roots: Vec<usize>) -> Controller<Formula> {
    let mut order: Vec<usize> = Vec::new();
    let mut seen: BTreeSet<usize> = BTreeSet::new();
    let mut queue: VecDeque<usize> = controller.initial.iter().map(|edge| edge.state).chain(roots).collect();
    while let Some(state) = queue.pop_front() {
        if !seen.insert(state) {
            continue;
        }
        order.push(state);
        queue.extend(controller.states[state].successors.iter().map(|edge| edge.state));
    }
    let renumber: BTreeMap<usize, usize> = order.iter().enumerate().map(|(new, old)| (*old, new)).collect();
    let edges = |edges: &[Edge<Formula>]| -> Vec<Edge<Formula>> {
        edges.iter().map(|edge| Edge { observation: edge.observation.clone(), state: renumber[&edge.state] }).collect()
    };
    Controller {
        initial: edges(&controller.initial),
        states: order
            .iter()
            .enumerate()
            .map(|(new, old)| {
                let state = &controller.states[*old];
                MemoryState {
                    id: new,
                    turn: state.turn,
                    formula: state.formula.clone(),
                    letter: state.letter.clone(),
                    successors: edges(&state.successors),
                }
            })
            .collect(),
    }
}

fn time_left(deadline: Option<Instant>) -> Option<Duration> {
    deadline.map(|deadline| deadline.saturating_duration_since(Instant::now()).max(Duration::from_millis(1)))
}

/// Whether an unknown answer is the deadline's (within [`crate::smt::TIMER_SLACK`] of it).
fn past(deadline: Option<Instant>) -> bool {
    crate::smt::unknown_is_the_deadline(deadline)
}

fn unknown(deadline: Option<Instant>, reason: String, during: &'static str) -> Failure {
    if past(deadline) {
        Failure::TimeLimit(during)
    } else {
        Failure::SolverUnknown(reason)
    }
}

/// A projection that gave up, as what it is: the time limit, z3's unknown, or the
/// projection's own limit on cubes of model values (a limit of psg's, not a property
/// of the game).
fn projection_failure(
    deadline: Option<Instant>,
    failure: crate::smt::ProjectionFailure,
    during: &'static str,
) -> Failure {
    match failure {
        crate::smt::ProjectionFailure::Unknown(reason) => {
            unknown(deadline, format!("{reason}, while {during}"), during)
        }
        crate::smt::ProjectionFailure::ModelValues { limit, variables } => {
            Failure::ProjectionLimit { limit, variables, during }
        }
        crate::smt::ProjectionFailure::GaveUp(what) => Failure::SolverUnknown(format!("{what}, while {during}")),
    }
}

/// A disjunction without the disjuncts the others cover (within `context`): the
/// projection's cubes overlap, and a region's choices often repeat one another.
///
/// One solver for all the checks: each disjunct is encoded once, behind two
/// indicator constants (`on ⇒ part`, `off ⇒ ¬part`), and each check assumes one
/// disjunct on and every other kept one off. A fresh solver per check encoded the
/// whole disjunction again every time (a fifth of Cinderella 1.9's time).
fn without_redundant_disjuncts(
    round: &mut RoundSolver,
    encoder: &mut Encoder,
    formula: Formula,
    context: Option<&Formula>,
    deadline: Option<Instant>,
) -> Result<Formula, Failure> {
    let Formula::Or(parts) = formula else { return Ok(formula) };
    round.solver.limit(time_left(deadline));
    round.solver.push();
    let kept = redundant_disjuncts_in_scope(&round.solver, encoder, &parts, context, deadline);
    round.solver.pop();
    let kept = kept?;
    Ok(Formula::or(parts.into_iter().zip(kept).filter(|(_, keep)| *keep).map(|(part, _)| part)))
}

/// Which disjuncts [`without_redundant_disjuncts`] keeps, decided in the current scope
/// of `solver`.
fn redundant_disjuncts_in_scope(
    solver: &SmtSolver,
    encoder: &mut Encoder,
    parts: &[Formula],
    context: Option<&Formula>,
    deadline: Option<Instant>,
) -> Result<Vec<bool>, Failure> {
    solver.assert(&encoder.domain(0));
    if let Some(context) = context {
        solver.assert(&encoder.formula(context, 0, 0));
    }
    let mut on = Vec::with_capacity(parts.len());
    let mut off = Vec::with_capacity(parts.len());
    for (index, part) in parts.iter().enumerate() {
        let encoded = encoder.formula(part, 0, 0);
        let (yes, no) =
            (SmtFormula::named(&format!("part!{index}!on")), SmtFormula::named(&format!("part!{index}!off")));
        solver.assert(&SmtFormula::or(&[yes.not(), encoded.clone()]));
        solver.assert(&SmtFormula::or(&[no.not(), encoded.not()]));
        on.push(yes);
        off.push(no);
    }
    let mut kept: Vec<bool> = vec![true; parts.len()];
    let mut left = parts.len();
    for index in 0..parts.len() {
        if left <= 1 {
            break;
        }
        let assumptions: Vec<SmtFormula> = std::iter::once(on[index].clone())
            .chain((0..parts.len()).filter(|&other| other != index && kept[other]).map(|other| off[other].clone()))
            .collect();
        match solver.check_assuming(&assumptions) {
            Answer::Unsat => {
                kept[index] = false;
                left -= 1;
            }
            Answer::Sat => {}
            Answer::Unknown(reason) => return Err(unknown(deadline, reason, "simplifying the winning region")),
        }
    }
    Ok(kept)
}

/// Each region simplified, once per distinct letter (`same[letter]` names an earlier
/// letter with the same region).
fn simplified_all(
    encoder: &mut Encoder,
    regions: Vec<Formula>,
    same: &[Option<usize>],
    deadline: Option<Instant>,
) -> Result<Vec<Formula>, Failure> {
    let mut simple: Vec<Formula> = Vec::with_capacity(regions.len());
    for (letter, region) in regions.into_iter().enumerate() {
        let region = match same[letter] {
            Some(earlier) => simple[earlier].clone(),
            None => simplified(encoder, &region, deadline)?,
        };
        simple.push(region);
    }
    Ok(simple)
}

/// `formula`, simplified in context by z3 and read back.
fn simplified(encoder: &mut Encoder, formula: &Formula, deadline: Option<Instant>) -> Result<Formula, Failure> {
    let encoded = encoder.formula(formula, 0, 0);
    let simple = simplify_in_context(&encoded, time_left(deadline))
        .ok_or(Failure::TimeLimit("simplifying the winning region"))?;
    let simple = encoder.decode(&simple, 0).map_err(Failure::Unreadable)?;
    Ok(simplify::without_implied_literals(encoder, simple, deadline))
}

/// Whether every initial state lies in the attractor's regions of its turn and letter.
fn initial_inside(
    round: &mut RoundSolver,
    encoder: &mut Encoder,
    pieces: &Pieces,
    system: &[Formula],
    environment: &[Formula],
    deadline: Option<Instant>,
) -> Result<bool, Failure> {
    for letter in 0..system.len() {
        if outside(round, encoder, &pieces.init_system[letter], &system[letter], time_left(deadline))?
            || outside(round, encoder, &pieces.init_environment[letter], &environment[letter], time_left(deadline))?
        {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Whether some initial state (of one letter) lies outside its region.
fn outside(
    round: &mut RoundSolver,
    encoder: &mut Encoder,
    init: &Formula,
    region: &Formula,
    timeout: Option<Duration>,
) -> Result<bool, Failure> {
    round.escapes(encoder, init, region, timeout).map_err(Failure::SolverUnknown)
}

/// One solver for a round's projections, redundancy checks and containment checks
/// (initial states in their regions, a round's regions in the last one's), each in a
/// scope of its own: making a z3 solver and dropping it again cost more than most of
/// the checks in it (a tactic-based solver with its parameter tables; 13% of
/// Cinderella 1.5's instructions with a solver per use).
struct RoundSolver {
    solver: SmtSolver,
}

impl RoundSolver {
    fn new() -> Self {
        RoundSolver { solver: SmtSolver::new(PHASE, None) }
    }

    /// `∃vars. body` as a disjunction of cubes ([`crate::smt::project_with`]).
    fn project(
        &mut self,
        vars: &[crate::smt::SmtVariable],
        body: &crate::smt::SmtFormula,
        timeout: Option<Duration>,
    ) -> Result<crate::smt::SmtFormula, crate::smt::ProjectionFailure> {
        self.solver.limit(timeout);
        crate::smt::project_with_explained(&self.solver, vars, body, MODEL_VALUE_CUBES)
    }

    /// Whether some state of the domain is in `inner` and not in `outer`; the solver's
    /// reason when it does not answer.
    fn escapes(
        &mut self,
        encoder: &mut Encoder,
        inner: &Formula,
        outer: &Formula,
        timeout: Option<Duration>,
    ) -> Result<bool, String> {
        self.solver.limit(timeout);
        self.solver.push();
        self.solver.assert(&encoder.domain(0));
        self.solver.assert(&encoder.formula(&Formula::and([inner.clone(), outer.clone().negate()]), 0, 0));
        let answer = self.solver.check();
        self.solver.pop();
        match answer {
            Answer::Sat => Ok(true),
            Answer::Unsat => Ok(false),
            Answer::Unknown(reason) => Err(reason),
        }
    }
}

/// A state satisfying `formula` (over current inputs), with the output set to `letter`.
fn model_state(
    encoder: &mut Encoder,
    formula: &Formula,
    game: &Game,
    letter: usize,
    timeout: Option<Duration>,
) -> Result<Option<Vec<Value>>, Failure> {
    let solver = SmtSolver::new(PHASE, timeout);
    solver.assert(&encoder.domain(0));
    solver.assert(&encoder.formula(formula, 0, 0));
    match solver.check() {
        Answer::Sat => {}
        Answer::Unsat => return Ok(None),
        Answer::Unknown(reason) => return Err(Failure::SolverUnknown(reason)),
    }
    let model = solver.model().ok_or_else(|| Failure::SolverUnknown("sat without a model".to_string()))?;
    Ok(Some(with_letter(game, &encoder.state(&model, 0), letter)))
}

/// `values` with the outputs set to `letter`'s.
fn with_letter(game: &Game, values: &[Value], letter: usize) -> Vec<Value> {
    let mut out = values.to_vec();
    for &(var, value) in &game.alphabet[letter].values {
        if let Some(slot) = out.get_mut(var.0) {
            *slot = Value::Enum(value);
        }
    }
    out
}

/// `formula` with the turn and every output fixed: `turn == player` becomes a constant,
/// each output (current or next) the letter's value; constants are folded.
pub fn specialise(game: &Game, formula: &Formula, turn: Player, letter: &Letter) -> Formula {
    let values: BTreeMap<VarId, (EnumId, usize)> = letter
        .values
        .iter()
        .filter_map(|&(var, value)| match game.var(var).sort {
            Sort::Enum(id) => Some((var, (id, value))),
            _ => None,
        })
        .collect();
    let enum_value = |var| values.get(&var).copied();
    let fixed = map_formula(
        formula,
        &Rewrite {
            rename: &|var, time| Some((var, time)),
            enum_value: &enum_value,
            number: &|_, _| None,
            truth: &|_, _| None,
        },
    );
    fold_turn(&fixed, turn)
}
