//! Büchi (`always eventually φ`) and co-Büchi (`eventually always φ`) games in the
//! symbolic engine, inside the safety fixpoint's region `W = (S*, N*)`, per letter as
//! the safety regions are. `CPre(R)` is the system's controllable predecessor: in a
//! system state an allowed letter whose move lands in `R` (a substitution of its
//! updates), in an environment state every move landing in `R` (`¬∃x'. T₂ ∧ ¬R(x')`,
//! by psg's projection).
//!
//! - *Büchi*, `νZ. μY. W ∧ ((φ ∧ CPre(Z)) ∨ CPre(Y))`: from `Z_0 = W`, each outer step
//!   computes the base `B = W ∧ φ ∧ CPre(Z_i)` (the goal states that can move back into
//!   `Z_i`) and then the attractor to it inside `W`, one layer per round
//!   (`S_0 = B_sys`, `E_j = W ∧ (B ∨ CPre(S_j))`, `S_{j+1} = W ∧ (B ∨ CPre(E_j))`), until
//!   it stops growing: that is `Z_{i+1}`. Lost as soon as an initial state lies outside
//!   some `Z_i` (they only shrink), won when `Z_{i+1} = Z_i` holds every initial state;
//!   the last attractor's layers are then the certificate's ranking.
//! - *co-Büchi*, `μX. νY. W ∧ ((φ ∧ CPre(Y)) ∨ CPre(X))`: from `X_0 = ∅`, each outer
//!   step computes `P = CPre(X_i)` once and then the inner greatest fixpoint from
//!   `Y_0 = W`, one round per step (`E_{j+1} = W ∧ ((φ ∧ CPre(S_j)) ∨ P)`,
//!   `S_{j+1} = W ∧ ((φ ∧ CPre(E_{j+1})) ∨ P)`), until it stops shrinking: that is
//!   `X_{i+1}` (the round that computes `P` also computes the first inner step). Won
//!   as soon as some `X_i` holds every initial state (they only grow),
//!   lost when `X_{i+1} = X_i` does not; the levels are the certificate.
//!
//! A lost game's certificate is the environment's: the complements of the regions
//! (docs/certificates.md). Nothing accelerates the iterations: a goal that needs
//! unboundedly many rounds ends at the iteration limit, never in a verdict.

use std::time::Instant;

use super::{
    projection_failure, simplified_all, time_left, unknown, Encoder, Failure, Formula, Game, Pieces, Player,
    RoundResult, RoundSolver, SmtFormula,
};
use crate::ir::rewrite::{after_updates, shift_to_next};

/// Which of the two objectives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Buchi,
    CoBuchi,
}

/// Per-letter regions of both turns.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Pair {
    /// In a system state with `u = τ`, per τ.
    pub system: Vec<Formula>,
    /// In an environment state with `u = σ`, per σ.
    pub environment: Vec<Formula>,
}

/// The nested fixpoint of a Büchi or co-Büchi game (see the module comment).
#[derive(Debug, Clone)]
pub struct Recurrence {
    pub kind: Kind,
    /// Büchi: `Z_0 = W, Z_1, …`; co-Büchi: `X_1, X_2, …` (`X_0 = ∅` is not kept).
    pub outer: Vec<Pair>,
    /// The base of the current outer step: Büchi `B`, co-Büchi `P = CPre(X_i)`.
    pub base: Option<Pair>,
    /// The current outer step's rounds, `(S_j, E_j)`. Büchi: `E_j` from `S_j`;
    /// co-Büchi: `(S_0, E_0) = W`, then `E_j` from `S_{j-1}` and `S_j` from `E_j`.
    pub inner: Vec<Pair>,
    /// `Some(true)` when won, `Some(false)` when lost.
    pub decided: Option<bool>,
    /// The rounds computed so far (every base and inner round counts one).
    rounds: usize,
}

impl Recurrence {
    /// Before the first round, inside the safety region `within`.
    pub fn new(kind: Kind, within: Pair) -> Self {
        let outer = match kind {
            Kind::Buchi => vec![within],
            Kind::CoBuchi => Vec::new(),
        };
        Recurrence { kind, outer, base: None, inner: Vec::new(), decided: None, rounds: 0 }
    }

    /// The rounds computed so far.
    pub fn rounds(&self) -> usize {
        self.rounds
    }
}

/// `CPre` of system regions in environment states: `¬∃x'. T₂ ∧ ¬R[σ](x')`, per σ.
fn environment_pre(
    pieces: &Pieces,
    encoder: &mut Encoder,
    round: &mut RoundSolver,
    system: &[Formula],
    deadline: Option<Instant>,
) -> Result<Vec<Formula>, Failure> {
    let mut pre = Vec::with_capacity(system.len());
    for (letter, region) in system.iter().enumerate() {
        let escape = Formula::and([pieces.moves[letter].clone(), shift_to_next(region).negate()]);
        let body = SmtFormula::and(&[encoder.formula(&escape, 0, 1), encoder.domain(1)]);
        let next = encoder.variables(1);
        let escaping = round
            .project(&next, &body, time_left(deadline))
            .map_err(|failure| projection_failure(deadline, failure, "eliminating the environment's move"))?;
        pre.push(encoder.decode(&escaping, 0).map_err(Failure::Unreadable)?.negate());
    }
    Ok(pre)
}

/// `CPre` of environment regions in system states: an allowed letter σ with `R[σ]`
/// after σ's updates, per τ.
fn system_pre(pieces: &Pieces, game: &Game, environment: &[Formula]) -> Vec<Formula> {
    (0..pieces.guards.len())
        .map(|from| {
            Formula::or(environment.iter().enumerate().map(|(to, region)| {
                Formula::and([pieces.guards[from][to].clone(), after_updates(region, game.updates_of(to))])
            }))
        })
        .collect()
}

/// Whether every initial state of both turns lies in `region`.
fn holds_initial(
    pieces: &Pieces,
    encoder: &mut Encoder,
    round: &mut RoundSolver,
    region: &Pair,
    deadline: Option<Instant>,
) -> Result<bool, Failure> {
    for letter in 0..region.system.len() {
        for (init, inside) in [
            (&pieces.init_system[letter], &region.system[letter]),
            (&pieces.init_environment[letter], &region.environment[letter]),
        ] {
            if round.escapes(encoder, init, inside, time_left(deadline)).map_err(Failure::SolverUnknown)? {
                return Ok(false);
            }
        }
    }
    Ok(true)
}

/// Whether `inner ⊆ outer` for every letter of both turns.
fn contained(
    encoder: &mut Encoder,
    round: &mut RoundSolver,
    inner: &Pair,
    outer: &Pair,
    deadline: Option<Instant>,
) -> Result<bool, Failure> {
    for (inner, outer) in inner.system.iter().zip(&outer.system).chain(inner.environment.iter().zip(&outer.environment))
    {
        match round.escapes(encoder, inner, outer, time_left(deadline)) {
            Ok(false) => {}
            Ok(true) => return Ok(false),
            Err(reason) => return Err(unknown(deadline, reason, "comparing two rounds")),
        }
    }
    Ok(true)
}

/// `W ∧ (base ∨ extra)` per letter (`extra` the predecessor part).
fn within(safe: &[Formula], base: &[Formula], extra: Vec<Formula>) -> Vec<Formula> {
    safe.iter()
        .zip(base)
        .zip(extra)
        .map(|((safe, base), extra)| Formula::and([safe.clone(), Formula::or([base.clone(), extra])]))
        .collect()
}

/// `goal ∧ pre` per letter.
fn and_each(goal: &[Formula], pre: Vec<Formula>) -> Vec<Formula> {
    goal.iter().zip(pre).map(|(goal, pre)| Formula::and([goal.clone(), pre])).collect()
}

impl Recurrence {
    /// One round, in a fresh z3 context: a base, or one inner step.
    pub(super) fn round(
        &mut self,
        pieces: &Pieces,
        game: &Game,
        safe: &Pair,
        deadline: Option<Instant>,
    ) -> Result<RoundResult, Failure> {
        match self.decided {
            Some(true) => return Ok(RoundResult::Realizable),
            Some(false) => return Ok(RoundResult::Unrealizable),
            None => {}
        }
        let (Some(goal_system), Some(goal_environment)) = (&pieces.goal_system, &pieces.goal_environment) else {
            return Err(Failure::Unreadable("a recurrence round of a game without a goal".to_string()));
        };
        self.rounds += 1;
        let letters = game.alphabet.len();
        let none = vec![None; letters];
        let simplify = |encoder: &mut Encoder, pair: Pair| -> Result<Pair, Failure> {
            Ok(Pair {
                system: simplified_all(encoder, pair.system, &none, deadline)?,
                environment: simplified_all(encoder, pair.environment, &none, deadline)?,
            })
        };
        let kind = self.kind;
        let outer = self.outer.last().cloned();
        let base = self.base.clone();
        let last = self.inner.last().cloned();
        crate::smt::in_fresh_context(|| -> Result<RoundResult, Failure> {
            let mut encoder = Encoder::new(game);
            let mut round = RoundSolver::new();
            match (kind, base, last) {
                // Büchi, a new outer step: B = W ∧ φ ∧ CPre(Z_i), then S_0 and E_0.
                (Kind::Buchi, None, _) => {
                    let z = outer.ok_or_else(|| Failure::Unreadable("no outer region".to_string()))?;
                    let pre_environment = environment_pre(pieces, &mut encoder, &mut round, &z.system, deadline)?;
                    let base = simplify(
                        &mut encoder,
                        Pair {
                            system: within(
                                &safe.system,
                                &vec![Formula::Const(false); letters],
                                and_each(goal_system, system_pre(pieces, game, &z.environment)),
                            ),
                            environment: within(
                                &safe.environment,
                                &vec![Formula::Const(false); letters],
                                and_each(goal_environment, pre_environment),
                            ),
                        },
                    )?;
                    let first = base.system.clone();
                    let pre = environment_pre(pieces, &mut encoder, &mut round, &first, deadline)?;
                    let environment = within(&safe.environment, &base.environment, pre);
                    let pair = simplify(&mut encoder, Pair { system: first, environment })?;
                    self.base = Some(base);
                    self.inner = vec![pair];
                    Ok(RoundResult::Continue)
                }
                // Büchi, one attractor layer: S_{j+1} from E_j, then E_{j+1}.
                (Kind::Buchi, Some(base), Some(last)) => {
                    let system = within(&safe.system, &base.system, system_pre(pieces, game, &last.environment));
                    let system = simplified_all(&mut encoder, system, &none, deadline)?;
                    let grown = Pair { system: system.clone(), environment: last.environment.clone() };
                    let stable = contained(&mut encoder, &mut round, &grown, &last, deadline)?;
                    if !stable {
                        let pre = environment_pre(pieces, &mut encoder, &mut round, &system, deadline)?;
                        let environment = within(&safe.environment, &base.environment, pre);
                        let environment = simplified_all(&mut encoder, environment, &none, deadline)?;
                        self.inner.push(Pair { system, environment });
                        return Ok(RoundResult::Continue);
                    }
                    // Z_{i+1} is the attractor; the game is lost once it misses an
                    // initial state, won once it is Z_i again.
                    let z = outer.ok_or_else(|| Failure::Unreadable("no outer region".to_string()))?;
                    if !holds_initial(pieces, &mut encoder, &mut round, &last, deadline)? {
                        self.outer.push(last);
                        self.decided = Some(false);
                        return Ok(RoundResult::Unrealizable);
                    }
                    if contained(&mut encoder, &mut round, &z, &last, deadline)? {
                        self.decided = Some(true);
                        return Ok(RoundResult::Realizable);
                    }
                    self.outer.push(last);
                    self.base = None;
                    self.inner.clear();
                    Ok(RoundResult::Continue)
                }
                // co-Büchi: a new outer step computes P = CPre(X_i) (with Y_0 = W) and
                // its first inner round; then one inner round per call: E_{j+1} from
                // S_j, S_{j+1} from E_{j+1}.
                (Kind::CoBuchi, base, last) => {
                    let (base, last) = match (base, last) {
                        (Some(base), Some(last)) => (base, last),
                        (None, _) => {
                            let x = outer.clone().unwrap_or_else(|| Pair {
                                system: vec![Formula::Const(false); letters],
                                environment: vec![Formula::Const(false); letters],
                            });
                            let environment = environment_pre(pieces, &mut encoder, &mut round, &x.system, deadline)?;
                            let base = simplify(
                                &mut encoder,
                                Pair { system: system_pre(pieces, game, &x.environment), environment },
                            )?;
                            self.base = Some(base.clone());
                            self.inner = vec![safe.clone()];
                            (base, safe.clone())
                        }
                        (Some(_), None) => {
                            return Err(Failure::Unreadable("a base without its first round".to_string()))
                        }
                    };
                    let pre = environment_pre(pieces, &mut encoder, &mut round, &last.system, deadline)?;
                    let environment = within(&safe.environment, &base.environment, and_each(goal_environment, pre));
                    let environment = simplified_all(&mut encoder, environment, &none, deadline)?;
                    let pre = system_pre(pieces, game, &environment);
                    let system = within(&safe.system, &base.system, and_each(goal_system, pre));
                    let system = simplified_all(&mut encoder, system, &none, deadline)?;
                    let next = Pair { system, environment };
                    let stable = contained(&mut encoder, &mut round, &last, &next, deadline)?;
                    self.inner.push(next.clone());
                    if !stable {
                        return Ok(RoundResult::Continue);
                    }
                    if holds_initial(pieces, &mut encoder, &mut round, &next, deadline)? {
                        self.outer.push(next);
                        self.decided = Some(true);
                        return Ok(RoundResult::Realizable);
                    }
                    if let Some(x) = &outer {
                        if contained(&mut encoder, &mut round, &next, x, deadline)? {
                            self.decided = Some(false);
                            return Ok(RoundResult::Unrealizable);
                        }
                    }
                    self.outer.push(next);
                    self.base = None;
                    self.inner.clear();
                    Ok(RoundResult::Continue)
                }
                (Kind::Buchi, Some(_), None) => Err(Failure::Unreadable("a base without its first round".to_string())),
            }
        })
    }

    /// A won Büchi game's ranking over whole states (`L_0 = S_0`, `L_{2j+1} = S_j ∨ E_j`,
    /// `L_{2j+2} = S_{j+1} ∨ E_j`), or a won co-Büchi game's levels `X_1, …`; empty
    /// before the game is won.
    pub fn won(&self, game: &Game) -> Vec<Formula> {
        if self.decided != Some(true) {
            return Vec::new();
        }
        let system = |pair: &Pair| super::Fixpoint::of_turn(game, Player::System, &pair.system);
        let environment = |pair: &Pair| super::Fixpoint::of_turn(game, Player::Environment, &pair.environment);
        match self.kind {
            Kind::Buchi => {
                let mut layers = Vec::new();
                for (j, pair) in self.inner.iter().enumerate() {
                    if j == 0 {
                        layers.push(system(pair));
                    }
                    layers.push(Formula::or([system(pair), environment(pair)]));
                    if let Some(next) = self.inner.get(j + 1) {
                        layers.push(Formula::or([system(next), environment(pair)]));
                    }
                }
                layers
            }
            Kind::CoBuchi => self.outer.iter().map(|pair| Formula::or([system(pair), environment(pair)])).collect(),
        }
    }

    /// A lost game's sets for the environment's certificate: Büchi, the complements of
    /// `Z_1, Z_2, …` (levels); co-Büchi, the complements of the last outer step's
    /// half-rounds after `Y_0 = W` (layers). Empty before the game is lost.
    pub fn lost(&self, game: &Game) -> Vec<Formula> {
        if self.decided != Some(false) {
            return Vec::new();
        }
        let outside = |turn: Player, regions: &[Formula]| {
            super::Fixpoint::of_turn(
                game,
                turn,
                &regions.iter().map(|region| region.clone().negate()).collect::<Vec<_>>(),
            )
        };
        let complement = |system: &[Formula], environment: &[Formula]| {
            Formula::or([outside(Player::System, system), outside(Player::Environment, environment)])
        };
        match self.kind {
            Kind::Buchi => self.outer.iter().skip(1).map(|pair| complement(&pair.system, &pair.environment)).collect(),
            Kind::CoBuchi => {
                let mut layers = Vec::new();
                for pair in self.inner.windows(2) {
                    layers.push(complement(&pair[0].system, &pair[1].environment));
                    layers.push(complement(&pair[1].system, &pair[1].environment));
                }
                layers
            }
        }
    }

    /// The region an initial state lies outside of in a lost game: Büchi the last
    /// `Z_i`, co-Büchi the last `X_i`.
    pub fn losing_region(&self) -> Option<&Pair> {
        match self.kind {
            Kind::Buchi => self.outer.last(),
            Kind::CoBuchi => self.inner.last(),
        }
    }
}
