//! The engine's symbolic mode: where every input is observed always, each
//! [`Engine::step`] is one round of the greatest fixpoint ([`crate::symbolic`]) instead
//! of an abstraction-refinement iteration. Its verdicts go through the same checker
//! as the abstraction's: the fixpoint's controller, or its losing tree written as a
//! counter-strategy, must be accepted by `certify::check` before it is reported.

use std::time::{Duration, Instant};

use crate::certify::{
    Certificate, Child, ConcreteState, Controller, CounterStrategy, Evidence, Reach, Trace, TreeNode, Turn,
};
use crate::ir::eval::Value;
use crate::ir::{Formula, Game, Objective, Player};
use crate::refine::{Witness, WitnessState};
use crate::smt::{interrupted, solver_calls};
use crate::symbolic::{self, Failure, Fixpoint, LosingTree, NotApplicable, RoundResult};

use super::{certificate, cost, Engine, Inconclusive, Iteration, Verdict};

/// Which engine a user asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EngineChoice {
    /// The symbolic engine where it applies, abstraction refinement otherwise.
    #[default]
    Auto,
    Cegar,
    Symbolic,
}

impl EngineChoice {
    pub fn parse(text: &str) -> Option<Self> {
        match text {
            "auto" => Some(EngineChoice::Auto),
            "cegar" => Some(EngineChoice::Cegar),
            "symbolic" => Some(EngineChoice::Symbolic),
            _ => None,
        }
    }
}

/// Which engine runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Abstraction refinement with knowledge sets (any game).
    #[default]
    Cegar,
    /// The greatest fixpoint over concrete states (every input observed always).
    Symbolic,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Cegar => "cegar",
            Method::Symbolic => "symbolic",
        }
    }
}

/// The method `choice` means for `game`: `Auto` picks the symbolic engine exactly when
/// it applies; asking for it where it does not is an error that says why.
pub fn method_for(game: &Game, choice: EngineChoice) -> Result<Method, NotApplicable> {
    match choice {
        EngineChoice::Cegar => Ok(Method::Cegar),
        EngineChoice::Symbolic => symbolic::applies(game).map(|()| Method::Symbolic),
        EngineChoice::Auto => Ok(if symbolic::applies(game).is_ok() { Method::Symbolic } else { Method::Cegar }),
    }
}

impl Engine {
    /// Chooses the engine; call before the first step. Errors where the symbolic
    /// engine was asked for and does not apply. `Auto` on a game the symbolic engine
    /// decides starts with a probe ([`Engine::probe`]): abstraction refinement's first
    /// iteration decides many such games (every Neider benchmark) in a fraction of a
    /// fixpoint round's time, and costs little where it does not (0.2 s on Cinderella).
    /// The method returned is the one that decides when the probe does not; after it,
    /// `auto` alternates between the engines in slices (`engine::auto`).
    pub fn choose(&mut self, choice: EngineChoice) -> Result<Method, NotApplicable> {
        let method = method_for(&self.game, choice)?;
        // The probe is abstraction refinement, which solves safety games only; so is
        // every slice of it `auto` would hand over to.
        self.probe = choice == EngineChoice::Auto && method == Method::Symbolic && self.game.is_safety();
        self.schedule = self.probe.then(super::auto::Schedule::default);
        let first = if self.probe { Method::Cegar } else { method };
        if first != self.method {
            self.method = first;
            self.fixpoint = None;
        }
        Ok(method)
    }

    /// Ends an unrealizable run whose certificate is the environment's sets (a reach
    /// game's trap, a Büchi or co-Büchi game's sets outside the nested fixpoint):
    /// checks it, and makes the witness the initial state `start` finds, from which the
    /// environment keeps every play from the goal (the certificate says how).
    fn finish_with_environment_sets(
        &mut self,
        mut iteration: Iteration,
        sets: Reach<Formula>,
        (started, calls): (Instant, u64),
        timeout: Option<Duration>,
        start: impl FnOnce(&Fixpoint, &Game, Option<Duration>) -> Result<(Player, Vec<Value>), Failure>,
    ) -> Iteration {
        let mut certificate =
            Certificate::new(&self.game, Evidence::Unrealizable { counter_strategy: None, knowledge_strategy: None })
                .reading(self.dead_ends)
                .with_reach(sets);
        let checked = super::check_certificate(&self.reckoning, &self.game, &mut certificate, timeout);
        iteration.costs.verification = cost(started, crate::smt::Phase::Verification, calls);
        if interrupted() {
            return Self::interrupted(iteration);
        }
        let start = self.fixpoint.as_ref().map(|fixpoint| start(fixpoint, &self.game, timeout));
        match (checked, start) {
            (Ok(_), Some(Ok((turn, values)))) => {
                self.certificate = Some(certificate);
                let witness = Witness { traces: vec![vec![WitnessState { node: 0, values, turn }]] };
                self.finish(iteration, Verdict::Unrealizable(witness))
            }
            (Ok(_), Some(Err(failure))) => self.finish(iteration, Verdict::Inconclusive(inconclusive(failure))),
            (Ok(_), None) => {
                self.finish(iteration, Verdict::Inconclusive(Inconclusive::Internal("no fixpoint".to_string())))
            }
            (Err(rejection), _) => self.finish(
                iteration,
                Verdict::Inconclusive(Inconclusive::CertificateRejected { verdict: "unrealizable", rejection }),
            ),
        }
    }

    /// One round of the fixpoint.
    pub(super) fn symbolic_step(&mut self, mut iteration: Iteration, deadline: Option<Instant>) -> Iteration {
        if self.fixpoint.is_none() {
            if let Some(iteration) = self.vacuous_step(&mut iteration) {
                return iteration;
            }
        }
        let started = Instant::now();
        let calls = solver_calls(symbolic::PHASE);
        let game = &self.game;
        let fixpoint = self.fixpoint.get_or_insert_with(|| Fixpoint::new(game));
        let before = fixpoint.rounds();
        let goal_round = fixpoint.in_goal_phase();
        let accelerated_before = fixpoint.reach.as_ref().map_or(0, |reach| reach.accelerated.len());
        let result = fixpoint.round(game, deadline);
        iteration.costs.solving = cost(started, symbolic::PHASE, calls);
        if interrupted() {
            return Self::interrupted(iteration);
        }
        // A goal's round reports the regions it computed, not the safety region it runs in.
        iteration.predicate_count = if goal_round {
            fixpoint.last_goal_regions().iter().map(atom_count).sum()
        } else {
            let regions = fixpoint.last();
            regions.system.iter().chain(&regions.environment).map(atom_count).sum()
        };
        // A round in which an initial state falls outside keeps its regions as the
        // fixpoint computed them (see `Fixpoint::round`): more atoms, the same states.
        let unsimplified = if matches!(result, Ok(RoundResult::Unrealizable)) {
            ", not simplified: the round decides the game"
        } else {
            ""
        };
        let computed = match (goal_round, &game.objective) {
            (false, _) | (true, Objective::Safety) => "the environment's safe region and the system's next region",
            (true, Objective::Reach { .. }) => "the next layers of the system's attractor to the goal",
            (true, Objective::Buchi { .. } | Objective::CoBuchi { .. }) => {
                "the next sets of the goal's nested fixpoint"
            }
        };
        iteration.explanation.push(format!(
            "round {}: {computed} computed ({} atoms in all{unsimplified})",
            before + 1,
            iteration.predicate_count
        ));
        // An accelerated round says which lemma added its states (docs/symbolic.md).
        if let Some(reach) = fixpoint.reach.as_ref().filter(|reach| reach.accelerated.len() > accelerated_before) {
            if let Some(acceleration) = reach.accelerated.values().next_back() {
                iteration.explanation.push(format!(
                    "accelerated along {0}: the lemma adds the layers' states unbounded along {0}, where {1}; from them the system reaches the attractor, its moves lowering {0} by at least {2} and the environment's by at least {3}",
                    game.show_term(&acceleration.term),
                    game.show(&acceleration.bound_formula()),
                    acceleration.system_decrease,
                    acceleration.environment_decrease,
                ));
            }
        }
        let timeout = self.remaining();
        match result {
            Err(failure) => self.finish(iteration, Verdict::Inconclusive(inconclusive(failure))),
            Ok(RoundResult::Continue) => {
                self.iterations.push(iteration.clone());
                iteration
            }
            Ok(RoundResult::Realizable) => {
                iteration.explanation.push("the regions are a fixpoint that contains every initial state".to_string());
                let started = Instant::now();
                let calls = solver_calls(crate::smt::Phase::Verification);
                let controller = self.fixpoint.as_ref().map(|fixpoint| fixpoint.controller(&self.game, timeout));
                let result = match controller {
                    Some(Ok(controller)) => {
                        let mut certificate =
                            Certificate::new(&self.game, Evidence::Realizable { controller }).reading(self.dead_ends);
                        // A reach goal: the attractor's layers as the ranking into it; a
                        // Büchi or co-Büchi goal: the nested fixpoint's sets.
                        if let Some(fixpoint) = &self.fixpoint {
                            let won = || fixpoint.recurrence.as_ref().map(|nested| nested.won(&self.game));
                            match self.game.objective {
                                Objective::Reach { .. } => {
                                    let (layers, accelerated) = fixpoint.ranking(&self.game);
                                    certificate = certificate.with_reach(Reach::Ranking { layers, accelerated });
                                }
                                Objective::Buchi { .. } => {
                                    certificate =
                                        certificate.with_reach(Reach::Recurrence { layers: won().unwrap_or_default() });
                                }
                                Objective::CoBuchi { .. } => {
                                    certificate = certificate
                                        .with_reach(Reach::Persistence { levels: won().unwrap_or_default() });
                                }
                                Objective::Safety => {}
                            }
                        }
                        let checked = super::check_certificate(&self.reckoning, &self.game, &mut certificate, timeout);
                        Ok((certificate, checked))
                    }
                    Some(Err(failure)) => Err(failure),
                    None => Err(Failure::Unreadable("no fixpoint".to_string())),
                };
                iteration.costs.verification = cost(started, crate::smt::Phase::Verification, calls);
                if interrupted() {
                    return Self::interrupted(iteration);
                }
                match result {
                    Ok((certificate, Ok(accepted))) => {
                        self.certificate = Some(certificate);
                        self.vacuous = accepted.vacuous;
                        self.finish(iteration, Verdict::Realizable)
                    }
                    Ok((_, Err(rejection))) => self.finish(
                        iteration,
                        Verdict::Inconclusive(Inconclusive::CertificateRejected { verdict: "realizable", rejection }),
                    ),
                    Err(failure) => self.finish(iteration, Verdict::Inconclusive(inconclusive(failure))),
                }
            }
            Ok(RoundResult::Unrealizable) => {
                iteration
                    .explanation
                    .push("an initial state lies outside the region: the environment wins".to_string());
                let started = Instant::now();
                let calls = solver_calls(crate::smt::Phase::Verification);
                // A Büchi or co-Büchi game whose safety region held the initial states:
                // the environment's sets outside the nested fixpoint's.
                if let Some(refutation) = self.fixpoint.as_ref().and_then(|fixpoint| {
                    let nested = fixpoint.recurrence.as_ref().filter(|nested| nested.decided == Some(false))?;
                    let unsafe_layers = fixpoint.unsafe_layers(&self.game);
                    let sets = nested.lost(&self.game);
                    Some(match nested.kind {
                        symbolic::recurrence::Kind::Buchi => Reach::Avoidance { unsafe_layers, levels: sets },
                        symbolic::recurrence::Kind::CoBuchi => Reach::Departure { unsafe_layers, layers: sets },
                    })
                }) {
                    iteration.explanation.push(format!(
                        "the nested fixpoint for the {} goal lost an initial state: the environment's sets outside it",
                        self.game.objective.name()
                    ));
                    return self.finish_with_environment_sets(
                        iteration,
                        refutation,
                        (started, calls),
                        timeout,
                        |fixpoint, game, timeout| fixpoint.recurrence_start(game, timeout),
                    );
                }
                // A reach game whose safety region held the initial states: the trap
                // outside the attractor (the safety part lost has the losing tree).
                if let Some((region, unsafe_layers)) =
                    self.fixpoint.as_ref().and_then(|fixpoint| fixpoint.trap(&self.game))
                {
                    iteration.explanation.push(
                        "the attractor to the goal stopped growing without every initial state: a trap".to_string(),
                    );
                    let trap = Reach::Trap { region, unsafe_layers };
                    return self.finish_with_environment_sets(
                        iteration,
                        trap,
                        (started, calls),
                        timeout,
                        |fixpoint, game, timeout| fixpoint.trap_start(game, timeout),
                    );
                }
                let tree = self.fixpoint.as_ref().map(|fixpoint| fixpoint.losing_tree(&self.game, timeout));
                let result = match tree {
                    Some(Ok(tree)) => {
                        iteration.tree_size = Some(tree.nodes.len());
                        let (counter_strategy, witness) = counter_strategy(&self.game, &tree);
                        let mut certificate = Certificate::new(
                            &self.game,
                            Evidence::Unrealizable {
                                counter_strategy: Some(counter_strategy),
                                knowledge_strategy: None,
                            },
                        )
                        .reading(self.dead_ends);
                        let checked = super::check_certificate(&self.reckoning, &self.game, &mut certificate, timeout);
                        Ok((certificate, witness, checked))
                    }
                    Some(Err(failure)) => Err(failure),
                    None => Err(Failure::Unreadable("no fixpoint".to_string())),
                };
                iteration.costs.verification = cost(started, crate::smt::Phase::Verification, calls);
                if interrupted() {
                    return Self::interrupted(iteration);
                }
                match result {
                    Ok((certificate, witness, Ok(_))) => {
                        self.certificate = Some(certificate);
                        self.finish(iteration, Verdict::Unrealizable(witness))
                    }
                    Ok((_, _, Err(rejection))) => self.finish(
                        iteration,
                        Verdict::Inconclusive(Inconclusive::CertificateRejected { verdict: "unrealizable", rejection }),
                    ),
                    Err(failure) => self.finish(iteration, Verdict::Inconclusive(inconclusive(failure))),
                }
            }
        }
    }
}

impl Engine {
    /// Vacuity first, as abstraction refinement finds it (no initial knowledge set): a
    /// model with no initial state is won by the controller with no memory state, which
    /// the checker accepts as vacuous. The fixpoint would not see it: its rounds look
    /// for initial states outside the regions, and with none it went on to the
    /// iteration limit (an unsatisfiable `init` over an enum or an int range). `None`
    /// when the model has an initial state (or z3 cannot tell): the rounds decide.
    fn vacuous_step(&mut self, iteration: &mut Iteration) -> Option<Iteration> {
        let started = Instant::now();
        let calls = solver_calls(crate::smt::Phase::Verification);
        if crate::certify::initial_states_exist(&self.game, self.remaining()) != Some(false) {
            return None;
        }
        let controller = Controller { initial: Vec::new(), states: Vec::new() };
        let mut certificate = Certificate::new(&self.game, Evidence::Realizable { controller }).reading(self.dead_ends);
        match self.game.objective {
            Objective::Reach { .. } => {
                certificate = certificate.with_reach(Reach::Ranking { layers: Vec::new(), accelerated: Vec::new() })
            }
            Objective::Buchi { .. } => certificate = certificate.with_reach(Reach::Recurrence { layers: Vec::new() }),
            Objective::CoBuchi { .. } => {
                certificate = certificate.with_reach(Reach::Persistence { levels: Vec::new() })
            }
            Objective::Safety => {}
        }
        let checked = super::check_certificate(&self.reckoning, &self.game, &mut certificate, self.remaining());
        iteration.costs.verification = cost(started, crate::smt::Phase::Verification, calls);
        if interrupted() {
            return Some(Self::interrupted(iteration.clone()));
        }
        iteration
            .explanation
            .push("the model has no initial state: the controller with no memory state wins".to_string());
        Some(match checked {
            Ok(accepted) => {
                self.certificate = Some(certificate);
                self.vacuous = accepted.vacuous;
                self.finish(iteration.clone(), Verdict::Realizable)
            }
            Err(rejection) => self.finish(
                iteration.clone(),
                Verdict::Inconclusive(Inconclusive::CertificateRejected { verdict: "realizable", rejection }),
            ),
        })
    }

    /// Seeds abstraction refinement with the atoms of the winning region of the same
    /// game with every input observed (the symbolic engine's fixpoint): the predicates
    /// a controller with full information needs, as a start for the one with the
    /// sensors there. Call before the first step; returns how many predicates were
    /// added, or why none were (the fixpoint does not apply, runs out of time, or z3
    /// gives up). Its time counts against the run's time limit.
    ///
    /// Off by default, because it does not pay everywhere (issue 17's measurements):
    /// the paper's case 1 takes 1 iteration instead of 2 and a third of the time, the
    /// blind Cinderella games three times as long.
    pub fn seed_from_full_observation(&mut self) -> Result<usize, String> {
        let full = self.game.with_every_input_observed();
        symbolic::applies(&full).map_err(|not| not.to_string())?;
        let deadline = self.remaining().map(|left| Instant::now() + left);
        let mut fixpoint = Fixpoint::new(&full);
        loop {
            match fixpoint.round(&full, deadline) {
                Ok(RoundResult::Continue) => {}
                Ok(_) => break,
                Err(failure) => return Err(inconclusive(failure).to_string()),
            }
        }
        let origin = crate::abstraction::Origin::WinningRegion { rounds: fixpoint.rounds() };
        let regions = fixpoint.last();
        let before = self.predicates.len();
        for region in regions.system.iter().chain(&regions.environment) {
            self.predicates.add_atoms_of(region, origin.clone());
        }
        Ok(self.predicates.len() - before)
    }
}

fn inconclusive(failure: Failure) -> Inconclusive {
    match failure {
        Failure::TimeLimit(during) => Inconclusive::TimeLimit { during: Some(during), solver: None },
        Failure::SolverUnknown(reason) => Inconclusive::SolverUnknown(reason),
        Failure::ProjectionLimit { limit, variables, during } => {
            Inconclusive::ProjectionLimit { limit, variables, during }
        }
        Failure::Unreadable(what) => Inconclusive::Internal(what),
        Failure::TreeTooLarge(nodes) => Inconclusive::CounterexampleTooLarge(nodes),
    }
}

/// The number of comparison and Boolean atoms of a region.
fn atom_count(formula: &crate::ir::Formula) -> usize {
    use crate::ir::Formula;
    let mut count = 0;
    let mut stack = vec![formula];
    while let Some(formula) = stack.pop() {
        match formula {
            Formula::Const(_) => {}
            Formula::BoolVar(..) | Formula::Turn(_) | Formula::Compare(..) | Formula::EnumEq(..) => count += 1,
            Formula::Not(inner) => stack.push(inner),
            Formula::And(parts) | Formula::Or(parts) => stack.extend(parts),
            Formula::Implies(a, b) | Formula::Iff(a, b) => stack.extend([&**a, &**b]),
            Formula::Ite(c, a, b) => stack.extend([&**c, &**a, &**b]),
        }
    }
    count
}

/// The losing tree as a counter-strategy (one trace per root-to-leaf path) and as the
/// witness the CLI prints.
fn counter_strategy(game: &Game, tree: &LosingTree) -> (CounterStrategy, Witness) {
    let nodes = tree
        .nodes
        .iter()
        .enumerate()
        .map(|(id, node)| TreeNode {
            id,
            turn: Turn::from(node.turn),
            children: node
                .children
                .iter()
                .map(|(letter, child)| Child {
                    letter: letter.map(|letter| game.letter_name(&game.alphabet[letter])),
                    node: *child,
                })
                .collect(),
        })
        .collect();
    let paths = tree.paths();
    let traces = paths
        .iter()
        .map(|path| Trace {
            nodes: path.clone(),
            states: path
                .iter()
                .map(|&node| ConcreteState {
                    turn: Turn::from(tree.nodes[node].turn),
                    values: certificate::written_values(game, &tree.nodes[node].values),
                })
                .collect(),
        })
        .collect();
    let witness = Witness {
        traces: paths
            .iter()
            .map(|path| {
                path.iter()
                    .map(|&node| WitnessState {
                        node,
                        values: tree.nodes[node].values.clone(),
                        turn: tree.nodes[node].turn,
                    })
                    .collect()
            })
            .collect(),
    };
    (CounterStrategy { nodes, traces }, witness)
}
