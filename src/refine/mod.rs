//! Counterexample analysis and refinement (the paper's Sections on analysing the
//! counterexample and refining the abstraction): trace formulas and the tree formula
//! of an abstract counterexample tree, checked with z3; for a genuine counterexample a
//! concrete witness (the engine writes it as a certificate that `certify` checks);
//! otherwise new predicates, from
//! node formulas with preconditions when a trace is infeasible, or from an interpolant
//! over the observable variables when only the observation equivalence is too coarse.
//! The trace formulas themselves are built as IR in `traces`.
//!
//! An interrupt (see `smt::interruptible`) makes every later z3 check answer unknown;
//! the analysis then reports [`Analysis::Interrupted`], whatever it was doing.

pub mod knowledge;
mod observable;
pub mod select;
pub mod traces;

use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

use crate::abstraction::{AbstractGame, Interpretation, Origin, PredicateFormula, PredicateKey, Predicates};
use crate::game::{CounterexampleTree, LeafKind};
use crate::ir::eval::Value;
use crate::ir::linear::Relation;
use crate::ir::{Comparison, EnumTerm, Formula, Game, Player, Rational, Sort, Term, Time, VarId};
use crate::smt::{
    project_explained, simplify_in_context, Answer, CopiedAtom, CopyId, Encoder, Phase, ProjectionFailure, SmtFormula,
    SmtModel, SmtSolver, SmtVariable,
};

pub use select::FeasibleChoice;
pub use traces::{Conjunct, Source, TraceFormulas, TracePart};

/// The concrete state of one tree node on one trace.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WitnessState {
    pub node: usize,
    pub values: Vec<Value>,
    pub turn: Player,
}

/// A genuine counterexample: for every trace of the tree (every sequence of system
/// choices), the concrete run the environment plays.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Witness {
    pub traces: Vec<Vec<WitnessState>>,
}

/// How a refinement found its predicates.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RefinementKind {
    /// A trace formula was unsatisfiable: node formulas (preconditions).
    Precondition,
    /// All traces were feasible but not together: an interpolant.
    Interpolant,
}

/// One predicate found by a refinement, with its explanation.
#[derive(Debug, Clone)]
pub struct FoundPredicate {
    pub formula: Formula,
    pub origin: Origin,
}

/// What the analysis of a counterexample tree concluded.
#[derive(Debug, Clone)]
pub enum Analysis {
    Genuine(Witness),
    Spurious {
        kind: RefinementKind,
        found: Vec<FoundPredicate>,
        explanation: Vec<String>,
    },
    /// z3 could not decide, or could not eliminate a quantifier.
    Unknown(String),
    /// The counterexample is spurious, but a step of the refinement gave up (a
    /// projection at its limit, z3 unknown, the time limit) and no other step found a
    /// new predicate: the refinement did not finish, which says nothing of the game.
    GaveUp {
        give_up: GiveUp,
        explanation: Vec<String>,
    },
    /// z3 was interrupted (Ctrl-C in the REPL): the analysis is incomplete.
    Interrupted,
}

/// A step of the refinement that could not be carried out, where, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GiveUp {
    /// What was being computed: "the node formula", "the interpolant".
    pub step: &'static str,
    /// The tree node it was computed at.
    pub node: usize,
    pub cause: GiveUpCause,
}

/// Why a refinement step gave up: the solver or a limit, never the game.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GiveUpCause {
    /// A projection (a precondition's ∃X', an interpolant's ∃) could not eliminate
    /// `variables` exactly, and more than `limit` of its cubes took their model values
    /// (`smt::ProjectionFailure::ModelValues`); exact projections have no cube limit.
    ProjectionLimit { limit: usize, variables: Vec<String> },
    /// z3 answered unknown, with its reason.
    SolverUnknown(String),
    /// The time limit ran out.
    TimeLimit,
    /// z3 or psg could not compute or read a result (the words say which).
    Failed(String),
}

impl GiveUpCause {
    fn of_projection(failure: ProjectionFailure, deadline_passed: bool) -> GiveUpCause {
        match failure {
            ProjectionFailure::Unknown(_) if deadline_passed => GiveUpCause::TimeLimit,
            ProjectionFailure::Unknown(reason) => GiveUpCause::SolverUnknown(reason),
            ProjectionFailure::ModelValues { limit, variables } => GiveUpCause::ProjectionLimit { limit, variables },
            ProjectionFailure::GaveUp(what) => GiveUpCause::Failed(what.to_string()),
        }
    }
}

impl std::fmt::Display for GiveUp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "computing {} at node {}: ", self.step, self.node)?;
        match &self.cause {
            GiveUpCause::ProjectionLimit { limit, variables } => write!(
                f,
                "the projection that eliminates the quantifier could not eliminate {} exactly, and more than {limit} cubes took its values one by one",
                variables.join(", ")
            ),
            GiveUpCause::SolverUnknown(reason) => write!(f, "z3 answered unknown ({reason})"),
            GiveUpCause::TimeLimit => write!(f, "the time limit was reached"),
            GiveUpCause::Failed(what) => f.write_str(what),
        }
    }
}

impl Conjunct {
    pub fn encode(&self, encoder: &mut Encoder) -> SmtFormula {
        match self {
            Conjunct::Formula { formula, current, next } => encoder.formula(formula, *current, *next),
            Conjunct::Knowledge { formula, copy, .. } => encoder.formula(formula, *copy, *copy),
            Conjunct::Domain(copy) => encoder.domain(*copy),
        }
    }
}

impl TraceFormulas<'_> {
    /// Whether the conjunction of `parts` is satisfiable.
    pub fn check(&self, parts: &[TracePart], timeout: Option<Duration>) -> Answer {
        let mut encoder = Encoder::new(self.game);
        let solver = SmtSolver::new(Phase::Analysis, timeout);
        for conjunct in parts.iter().flat_map(|part| &part.conjuncts) {
            solver.assert(&conjunct.encode(&mut encoder));
        }
        solver.check()
    }
}

/// The analysis of one counterexample tree.
pub struct Analyser<'a> {
    game: &'a Game,
    predicates: &'a Predicates,
    abstract_game: &'a AbstractGame,
    interpretation: &'a Interpretation,
    tree: &'a CounterexampleTree,
    iteration: usize,
    /// When the time limit runs out: every solver call and tactic gets what is left.
    deadline: Option<Instant>,
    encoder: Encoder<'a>,
    traces: TraceFormulas<'a>,
    paths: Vec<Vec<usize>>,
    /// Seconds spent computing node formulas and interpolants (the refinement proper,
    /// as opposed to deciding feasibility).
    pub refinement_seconds: f64,
    /// Whether each new atom seen so far is informative (`is_informative`).
    informative: BTreeMap<PredicateKey, bool>,
    /// The predicate literals that alone imply the unsafe states: the literals among
    /// the top-level disjuncts of the specification's E (`x <= -1` in `x <= -1 || ...`).
    unsafe_literals: Vec<(usize, bool)>,
    /// Makes every projection give up with this failure (a test's way to reach a
    /// give-up, which exact projections no longer have).
    #[cfg(test)]
    failing_projection: Option<ProjectionFailure>,
    /// Set by [`Analyser::refine_infeasible`]: refine only by an infeasible trace.
    preconditions_only: bool,
    /// Whether the last refinement found every trace feasible on its own.
    every_trace_feasible: bool,
    /// What `observable_bounds` computes once per tree, whatever the atom: the keys of
    /// the atoms of the environment move's range, and which observed input tracks
    /// which hidden one.
    observable: observable::Cache,
}

/// Trees whose knowledge sets, written out vector by vector, have more literals than
/// this are analysed with the sets' formulas factored (`abstraction::factor`): the
/// blind Cinderella game's last tree has 680,000 and its formula took z3 3.4 s to
/// decide written out, 1.3 s factored. Below, z3 decides the tree formula in
/// milliseconds either way, and the written-out form is kept: the predicates a
/// refinement finds depend on z3's models, and so on the shape of the formulas it was
/// given (the paper's second case study needs 26 abstract states with the predicates
/// the written-out form gives, 171 with those of the factored one).
const FACTOR_KNOWLEDGE_ABOVE: usize = 50_000;

/// At most this many cubes of one projection (precondition or interpolant) may fix
/// variables that cannot be eliminated exactly to their model values
/// (`smt::ProjectionFailure::ModelValues`); exact cubes have no limit but the deadline.
const MODEL_VALUE_CUBES: usize = 500;

impl<'a> Analyser<'a> {
    /// What is left of the time limit (at least a millisecond: z3 reads 0 as no limit).
    fn time_left(&self) -> Option<Duration> {
        self.deadline.map(|deadline| deadline.saturating_duration_since(Instant::now()).max(Duration::from_millis(1)))
    }

    /// Whether the time limit has run out (then an unknown answer is the limit's).
    /// Whether an unknown answer is the run's time limit (within [`crate::smt::TIMER_SLACK`]
    /// of the deadline: z3's timer can fire a little before psg's clock reaches it).
    fn deadline_passed(&self) -> bool {
        crate::smt::unknown_is_the_deadline(self.deadline)
    }

    #[allow(clippy::too_many_arguments)]
    pub fn new(
        game: &'a Game,
        predicates: &'a Predicates,
        abstract_game: &'a AbstractGame,
        interpretation: &'a Interpretation,
        tree: &'a CounterexampleTree,
        iteration: usize,
        timeout: Option<Duration>,
    ) -> Self {
        let mut traces = TraceFormulas::new(game, predicates, abstract_game, tree);
        traces.factor_knowledge(traces.knowledge_literals() > FACTOR_KNOWLEDGE_ABOVE);
        let paths = traces.paths().to_vec();
        Analyser {
            game,
            predicates,
            abstract_game,
            interpretation,
            tree,
            iteration,
            deadline: timeout.map(|left| Instant::now() + left),
            encoder: Encoder::new(game),
            traces,
            paths,
            refinement_seconds: 0.0,
            informative: BTreeMap::new(),
            unsafe_literals: {
                let mut literals = Vec::new();
                disjunct_literals(&interpretation.unsafe_states, true, &mut literals);
                literals
            },
            #[cfg(test)]
            failing_projection: None,
            preconditions_only: false,
            every_trace_feasible: false,
            observable: observable::Cache::default(),
        }
    }

    /// `∃ bound. body` ([`project_explained`]), or why it gave up. (Not cached: on the
    /// examples, the benchmarks and the notes' Cinderella, box and follow games no
    /// analysis asked for the same projection twice, since the node formulas of one
    /// path differ and the refinement stops at the first infeasible trace.)
    fn project(&self, bound: &[SmtVariable], body: &SmtFormula) -> Result<SmtFormula, GiveUpCause> {
        #[cfg(test)]
        if let Some(failure) = &self.failing_projection {
            return Err(GiveUpCause::of_projection(failure.clone(), self.deadline_passed()));
        }
        project_explained(bound, body, Phase::Refinement, self.time_left(), MODEL_VALUE_CUBES)
            .map_err(|failure| GiveUpCause::of_projection(failure, self.deadline_passed()))
    }

    fn knowledge(&self, node: usize) -> Formula {
        self.traces.knowledge(node)
    }

    fn player(&self, node: usize) -> Player {
        self.traces.player(node)
    }

    fn copy(&self, node: usize, path: usize) -> CopyId {
        self.traces.copy(node, path)
    }

    fn encode(&mut self, part: &TracePart) -> Vec<SmtFormula> {
        part.conjuncts.iter().map(|conjunct| conjunct.encode(&mut self.encoder)).collect()
    }

    /// The inputs observed at a node (all bit vectors of a knowledge set agree).
    fn observed_inputs(&self, node: usize) -> Vec<VarId> {
        let set = &self.abstract_game.sets[self.tree.nodes[node].set];
        set.vectors.first().map(|bits| self.interpretation.observed_inputs(bits)).unwrap_or_default()
    }

    /// The trace formula of path `index`, with `init`: its nodes and the edges between
    /// them from the root down, then that the root is initial.
    fn conjuncts(&mut self, index: usize) -> Vec<SmtFormula> {
        let parts = self.traces.trace(index, 0, self.paths[index].len(), true);
        parts.iter().flat_map(|part| self.encode(part)).collect()
    }

    /// The path copies of the observable variables (observed inputs, outputs, turn)
    /// equal the node's shared copy.
    fn sharing(&mut self, index: usize) -> Vec<SmtFormula> {
        let path = self.paths[index].clone();
        let mut out = Vec::new();
        for node in path {
            let copy = self.copy(node, index);
            let shared = self.traces.shared(node);
            let mut visible: Vec<VarId> = self.observed_inputs(node);
            visible.extend(self.game.outputs());
            for var in visible {
                out.push(self.encoder.equal_copies(var, copy, shared));
            }
            out.push(self.encoder.equal_turns(copy, shared));
        }
        out
    }

    /// The formula Φ_w of one whole trace: F(0, w) ∧ init, with its observable copies
    /// tied to the shared ones.
    fn trace(&mut self, index: usize) -> SmtFormula {
        let mut parts = self.conjuncts(index);
        parts.extend(self.sharing(index));
        SmtFormula::and(&parts)
    }

    /// Decides whether the counterexample is genuine, and refines if it is not.
    pub fn analyse(&mut self) -> Analysis {
        match self.genuine() {
            Some(analysis) => analysis,
            None => self.refine(),
        }
    }

    /// Whether the counterexample is genuine: the tree formula F(0) decides. `None`
    /// when it is spurious (then [`Analyser::refine`] may follow); otherwise the
    /// witness, or why z3 could not tell.
    pub fn genuine(&mut self) -> Option<Analysis> {
        let past = |deadline: Option<Instant>| deadline.is_some_and(|deadline| Instant::now() >= deadline);
        let mut traces: Vec<SmtFormula> = Vec::with_capacity(self.paths.len());
        for index in 0..self.paths.len() {
            // Encoding a tree of thousands of nodes takes seconds in itself: the time
            // limit is looked at between its traces, as z3's at its check.
            if past(self.deadline) {
                return Some(Analysis::Unknown("tree formula: timeout".to_string()));
            }
            traces.push(self.trace(index));
        }
        let tree_solver = SmtSolver::new(Phase::Analysis, self.time_left());
        for trace in &traces {
            // z3 rewrites what is asserted, and its time limit covers only the check:
            // asserting a tree of ten thousand nodes took longer than the check.
            if past(self.deadline) {
                return Some(Analysis::Unknown("tree formula: timeout".to_string()));
            }
            tree_solver.assert(trace);
        }
        let answer = tree_solver.check();
        let model = if answer == Answer::Sat { tree_solver.model() } else { None };
        let analysis = match answer {
            Answer::Sat => match model {
                Some(model) => Analysis::Genuine(self.witness(&model)),
                None => Analysis::Unknown("z3 said sat but gave no model".to_string()),
            },
            Answer::Unknown(reason) => Analysis::Unknown(format!("tree formula: {reason}")),
            Answer::Unsat => return None,
        };
        if crate::smt::interrupted() {
            return Some(Analysis::Interrupted);
        }
        Some(analysis)
    }

    /// Whether the lasso tree of a reach game (`CounterexampleTree::build_lasso`) is a
    /// concrete strategy of the environment that never reaches `goal` on a branch that
    /// loops: the tree formula, and on each path that ends in a loop the leaf's state
    /// equal to the state of the ancestor it repeats, no state of the path in the goal,
    /// and at every node a loop returns to one state shared by all paths through it
    /// (the play goes on from there along whichever branch the system's letters pick).
    /// `Some(Genuine)` with the witness when that is satisfiable (the certificate's
    /// checker proves it again, `certify::lasso`), `None` when it is not, else why z3
    /// could not tell.
    pub fn confirmed_lasso(&mut self, goal: &Formula) -> Option<Analysis> {
        let mut parts: Vec<SmtFormula> = Vec::new();
        for index in 0..self.paths.len() {
            parts.push(self.trace(index));
        }
        let variables: Vec<VarId> = (0..self.game.variables.len()).map(VarId).collect();
        // The first path through each loop target, whose state there the others share.
        let mut targets: BTreeMap<usize, usize> = BTreeMap::new();
        for (index, path) in self.paths.clone().iter().enumerate() {
            let Some(&leaf) = path.last() else { continue };
            let Some(LeafKind::Loop(ancestor)) = self.tree.nodes[leaf].leaf else { continue };
            targets.entry(ancestor).or_insert(index);
            let (at_leaf, at_ancestor) = (self.copy(leaf, index), self.copy(ancestor, index));
            for var in &variables {
                parts.push(self.encoder.equal_copies(*var, at_leaf, at_ancestor));
            }
            for &node in path {
                let copy = self.copy(node, index);
                parts.push(self.encoder.formula(&goal.clone().negate(), copy, copy));
            }
        }
        for (index, path) in self.paths.clone().iter().enumerate() {
            for &node in path {
                let Some(&first) = targets.get(&node) else { continue };
                let (here, there) = (self.copy(node, index), self.copy(node, first));
                for var in &variables {
                    parts.push(self.encoder.equal_copies(*var, here, there));
                }
            }
        }
        let solver = SmtSolver::new(Phase::Analysis, self.time_left());
        solver.assert(&SmtFormula::and(&parts));
        let analysis = match solver.check() {
            Answer::Unsat => return None,
            Answer::Unknown(reason) => Analysis::Unknown(format!("lasso formula: {reason}")),
            Answer::Sat => match solver.model() {
                Some(model) => Analysis::Genuine(self.witness(&model)),
                None => Analysis::Unknown("z3 said sat but gave no model".to_string()),
            },
        };
        if crate::smt::interrupted() {
            return Some(Analysis::Interrupted);
        }
        Some(analysis)
    }

    /// The refinement of a spurious counterexample (one [`Analyser::genuine`] found
    /// spurious): new predicates from node formulas or an interpolant.
    pub fn refine(&mut self) -> Analysis {
        let analysis = self.refine_tree();
        // After an interrupt every check answered unknown, and the refinement may have
        // gone on without the answers it needed (a node formula left out, say).
        if crate::smt::interrupted() {
            Analysis::Interrupted
        } else {
            analysis
        }
    }

    /// The refinement by node formulas of the first infeasible trace, without asking
    /// first whether the whole tree is genuine: for trees whose tree formula is too
    /// large to decide quickly. `None` when every trace is feasible on its own (then
    /// only the tree formula can tell whether the tree is genuine).
    pub fn refine_infeasible(&mut self) -> Option<Analysis> {
        self.preconditions_only = true;
        let analysis = self.refine();
        self.preconditions_only = false;
        if self.every_trace_feasible {
            None
        } else {
            Some(analysis)
        }
    }

    fn refine_tree(&mut self) -> Analysis {
        self.every_trace_feasible = false;
        // Each trace is encoded when it is first looked at: a refinement by node
        // formulas usually stops at the first infeasible trace, and the tree's other
        // traces (thousands, on the blind Cinderella game) are not needed then.
        let mut traces: Vec<SmtFormula> = Vec::with_capacity(self.paths.len());
        // Some trace infeasible on its own: refine the transitions with node formulas.
        let mut found = Vec::new();
        let mut explanation = Vec::new();
        let mut infeasible = 0;
        // The first step that gave up: the verdict's reason when nothing new is found.
        let mut gave_up: Option<GiveUp> = None;
        for index in 0..self.paths.len() {
            let trace = self.trace(index);
            traces.push(trace.clone());
            let solver = SmtSolver::new(Phase::Analysis, self.time_left());
            solver.assert(&trace);
            match solver.check() {
                Answer::Sat => continue,
                Answer::Unknown(reason) => return Analysis::Unknown(format!("trace formula: {reason}")),
                Answer::Unsat => {}
            }
            infeasible += 1;
            let (position, suffix_infeasible) = match self.deepest_infeasible(index) {
                Ok(found) => found,
                Err(reason) => return Analysis::Unknown(reason),
            };
            let node = self.paths[index][position];
            let started = std::time::Instant::now();
            let node_formula = self.node_formula(index, position);
            self.refinement_seconds += started.elapsed().as_secs_f64();
            match node_formula {
                Ok(chain) => {
                    // The node formula's atoms, or else those of the nearest formula of
                    // its chain that has a new one. When the trace is infeasible from
                    // the node itself (not only from the initial states), its node
                    // formula is unsatisfiable and says nothing: the edge below the node
                    // is the spurious one. It is cut by the predicates of the child's
                    // node formula, which separate the child's states that can go on
                    // from those the node reaches. The preconditions come last: they
                    // split the node's own states, none of which can follow the trace,
                    // and taking them first feeds each iteration's predicates into the
                    // next precondition without ever cutting the edge (x == 8, 10, 12,
                    // ... for a robot that moves by 2).
                    let order = chain_order(chain.len(), suffix_infeasible);
                    let mut atoms = Vec::new();
                    let mut selected = None;
                    for depth in order {
                        let formula = &chain[depth];
                        let candidates = self.decode(formula);
                        if self.any_informative(&candidates) {
                            if depth > 0 {
                                let below = self.paths[index][position + depth.div_ceil(2)];
                                let source = if depth % 2 == 0 {
                                    format!("the node formula at node {below}")
                                } else {
                                    format!("the precondition of node {below}'s node formula")
                                };
                                explanation.push(format!(
                                    "no state of node {node} can follow trace {}, so its node formula is false; using {source}",
                                    self.trace_name(index)
                                ));
                            }
                            atoms = candidates;
                            // Only the new atoms the formula needs (see `sufficient_atoms`).
                            let context = if depth == 0 { self.knowledge(node) } else { Formula::Const(true) };
                            selected = self.sufficient_atoms(formula, &context, &atoms);
                            break;
                        }
                    }
                    let new = self.count_informative(&atoms);
                    let unsafe_only = self.count_unsafe_only(&atoms);
                    let mut line = format!(
                        "trace {} is infeasible from node {node}; its node formula gives {} atom(s), {new} new{}",
                        self.trace_name(index),
                        atoms.len(),
                        left_out(unsafe_only)
                    );
                    if let Some(kept) = selected.take().filter(|kept| kept.len() < new) {
                        line.push_str(&format!(
                            "; {} of them {}: with the predicates there they tell the states that can follow the trace from those that cannot",
                            kept.len(),
                            if kept.len() == 1 { "suffices" } else { "suffice" }
                        ));
                        atoms = kept;
                    }
                    explanation.push(line);
                    let mut bounds: Vec<Formula> = Vec::new();
                    for atom in atoms {
                        if !self.is_informative(&atom) {
                            continue;
                        }
                        // What the observed inputs say of it (`observable.rs`): an
                        // optional precision, so a bound that cannot be computed is
                        // said and skipped, never the run's reason.
                        match self.observable_bounds(&atom) {
                            Ok(more) => {
                                for bound in more {
                                    if !bounds.contains(&bound) {
                                        bounds.push(bound);
                                    }
                                }
                            }
                            Err(cause) => {
                                let step = GiveUp { step: "an observable bound", node, cause };
                                explanation.push(format!("skipped {}: {step}", self.game.show(&atom)));
                            }
                        }
                        found.push(FoundPredicate {
                            formula: atom,
                            origin: Origin::Precondition { iteration: self.iteration, node },
                        });
                    }
                    if !bounds.is_empty() {
                        explanation.push(format!(
                            "{} observable bound(s) of the new predicates over hidden inputs",
                            bounds.len()
                        ));
                    }
                    for bound in bounds {
                        if found.iter().all(|known| known.formula != bound) {
                            found.push(FoundPredicate {
                                formula: bound,
                                origin: Origin::ObservableBound { iteration: self.iteration, node },
                            });
                        }
                    }
                    // One trace's new predicates per iteration keep the abstraction
                    // small; the next iteration's tree shows what is still missing.
                    if new > 0 {
                        break;
                    }
                }
                Err(cause) => {
                    let give_up = GiveUp { step: "the node formula", node, cause };
                    explanation.push(format!("gave up {give_up}"));
                    gave_up.get_or_insert(give_up);
                }
            }
        }
        if infeasible > 0 {
            // Interpolation needs every trace to be feasible; an infeasible trace whose
            // preconditions say nothing new leaves the refinement with nothing, unless
            // a node formula could not be computed: then that is the reason.
            return match gave_up {
                Some(give_up) if found.is_empty() => Analysis::GaveUp { give_up, explanation },
                _ => Analysis::Spurious { kind: RefinementKind::Precondition, found, explanation },
            };
        }
        self.every_trace_feasible = true;
        if self.preconditions_only {
            return Analysis::Spurious { kind: RefinementKind::Precondition, found, explanation };
        }
        // Every trace is feasible alone: the observation equivalence is too coarse.
        let started = std::time::Instant::now();
        let interpolant = self.interpolate(&traces);
        self.refinement_seconds += started.elapsed().as_secs_f64();
        match interpolant {
            Ok((node, atoms, text)) => {
                let unsafe_only = self.count_unsafe_only(&atoms);
                explanation.push(format!("{text}{}", left_out(unsafe_only)));
                let atoms: Vec<Formula> = atoms.into_iter().filter(|atom| self.is_informative(atom)).collect();
                let found = atoms
                    .into_iter()
                    .map(|formula| FoundPredicate {
                        formula,
                        origin: Origin::Interpolant { iteration: self.iteration, node },
                    })
                    .collect();
                Analysis::Spurious { kind: RefinementKind::Interpolant, found, explanation }
            }
            Err((node, cause)) => {
                let give_up = GiveUp { step: "the interpolant", node, cause };
                explanation.push(format!("gave up {give_up}"));
                // `found` is empty here: every trace was feasible, so no node formula ran.
                Analysis::GaveUp { give_up, explanation }
            }
        }
    }

    /// The trace as the letters on its edges.
    pub fn trace_name(&self, index: usize) -> String {
        self.traces.name(index)
    }

    /// The deepest position on the path whose suffix trace formula (without `init`)
    /// is unsatisfiable, with `true`; the root and `false` when only `init` makes the
    /// trace infeasible.
    fn deepest_infeasible(&mut self, index: usize) -> Result<(usize, bool), String> {
        let length = self.paths[index].len();
        let solver = SmtSolver::new(Phase::Analysis, self.time_left());
        // Add nodes from the leaf upwards until the suffix becomes unsatisfiable.
        for position in (0..length).rev() {
            let node = self.traces.node_part(index, position);
            for constraint in self.encode(&node) {
                solver.assert(&constraint);
            }
            if position + 1 < length {
                let edge = self.traces.edge_part(index, position);
                for constraint in self.encode(&edge) {
                    solver.assert(&constraint);
                }
            }
            match solver.check() {
                Answer::Unsat => return Ok((position, true)),
                Answer::Sat => {}
                Answer::Unknown(reason) => return Err(format!("suffix formula: {reason}")),
            }
        }
        Ok((0, false))
    }

    /// The node formula F̃ at `position` of a path, over copy 0 (the current state),
    /// followed by the formulas it was built from, nearest first: the precondition at
    /// that node, then the node formula and precondition of the child, and so on down
    /// to the leaf. When F̃ itself is false (no state of the knowledge set can follow
    /// the trace), the predicates that cut the spurious edge are in those.
    fn node_formula(&mut self, index: usize, position: usize) -> Result<Vec<SmtFormula>, GiveUpCause> {
        let path = self.paths[index].clone();
        let leaf = *path.last().ok_or_else(|| GiveUpCause::Failed("an empty path".to_string()))?;
        let set = &self.abstract_game.sets[self.tree.nodes[leaf].set];
        let leaf_formula = match self.tree.nodes[leaf].leaf {
            Some(LeafKind::Unsafe) => Formula::or(
                set.vectors
                    .iter()
                    .filter(|bits| self.interpretation.unsafe_states.eval(bits))
                    .map(|bits| crate::abstraction::vector_formula(self.predicates, bits)),
            ),
            _ => self.knowledge(leaf),
        };
        let mut current = self.encoder.formula(&leaf_formula, 0, 0);
        let mut chain = vec![current.clone()];
        for position_up in (position..path.len() - 1).rev() {
            let node = path[position_up];
            let child = path[position_up + 1];
            let knowledge = self.encoder.formula(&self.knowledge(node), 0, 0);
            let pre = match (self.player(node), self.tree.nodes[child].letter) {
                (Player::System, Some(letter)) => self.pre_system(letter, &current),
                _ => self.pre_environment(&current)?,
            };
            chain.push(pre.simplify());
            current = simplify_in_context(&SmtFormula::and(&[knowledge, pre]), self.time_left())
                .ok_or(GiveUpCause::TimeLimit)?;
            chain.push(current.clone());
        }
        chain.reverse();
        Ok(chain)
    }

    fn any_informative(&mut self, atoms: &[Formula]) -> bool {
        atoms.iter().any(|atom| self.is_informative(atom))
    }

    /// How many distinct new predicates the atoms would add (an atom and its negation,
    /// or the same atom read back twice, are one).
    fn count_informative(&mut self, atoms: &[Formula]) -> usize {
        let predicates = self.predicates;
        let keys: BTreeSet<PredicateKey> = atoms
            .iter()
            .filter(|atom| self.is_informative(atom))
            .filter_map(|atom| predicates.key_of(atom).map(|(key, _)| key))
            .collect();
        keys.len()
    }

    /// How many distinct new atoms are left out because they only split unsafe states.
    fn count_unsafe_only(&mut self, atoms: &[Formula]) -> usize {
        let predicates = self.predicates;
        let keys: BTreeSet<PredicateKey> = atoms
            .iter()
            .filter(|atom| self.is_new(atom) && !self.is_informative(atom))
            .filter_map(|atom| predicates.key_of(atom).map(|(key, _)| key))
            .collect();
        keys.len()
    }

    /// Whether an atom would tell the abstraction something new: it is not yet a
    /// predicate, and it does not only tell unsafe states apart.
    fn is_informative(&mut self, atom: &Formula) -> bool {
        if !self.is_new(atom) {
            return false;
        }
        let Some((key, _)) = self.predicates.key_of(atom) else { return false };
        if let Some(&known) = self.informative.get(&key) {
            return known;
        }
        let informative = !self.splits_only_unsafe(atom);
        self.informative.insert(key, informative);
        informative
    }

    /// Whether a new atom p can only split bit vectors that are unsafe anyway: p or ¬p
    /// implies a literal L over the current predicates that alone implies the unsafe
    /// states (x <= -3 when x <= -1 is unsafe; x < 12 when x >= 9 is). A bit vector
    /// with L lies inside the unsafe states; one without L has ¬L, so p is constant on
    /// it. Unsafe knowledge sets are losing and never expanded, so such a predicate
    /// only multiplies unsafe successors. Decided on the atoms alone (same linear part,
    /// compared bounds), so it reads the same variables as L: where p is observable L
    /// is too, and p cannot split an observation class that L leaves whole.
    fn splits_only_unsafe(&self, atom: &Formula) -> bool {
        let Some((PredicateKey::Linear(normal), _)) = self.predicates.key_of(atom) else {
            return false;
        };
        self.unsafe_literals.iter().any(|&(index, positive)| {
            // A literal's sign is that of the predicate's formula, which is its key's
            // normal form (so `negated` is false there, read anyway).
            match self.predicates.key_of(&self.predicates.list[index].formula) {
                Some((PredicateKey::Linear(unsafe_atom), negated)) => {
                    let sign = positive != negated;
                    normal.implies(true, &unsafe_atom, sign) || normal.implies(false, &unsafe_atom, sign)
                }
                _ => false,
            }
        })
    }

    /// The new atoms among `atoms` that a refinement needs to tell apart, within
    /// `context`, the states that satisfy `formula` (over copy 0) from those that do
    /// not: with them and the predicates there, no two states of `context` that agree
    /// on every one of them differ on `formula` (the formula is a Boolean function of
    /// them there, so the abstraction splits the node exactly as with every atom).
    /// Found as an unsat core of that statement, then made minimal by dropping atoms
    /// one at a time; informative atoms only. `None` where that cannot be shown (an
    /// atom or the formula psg cannot read back, z3 unknown, no atom new): the caller
    /// keeps every atom, as without the selection.
    fn sufficient_atoms(&mut self, formula: &SmtFormula, context: &Formula, atoms: &[Formula]) -> Option<Vec<Formula>> {
        /// The second state's copy: beyond any copy a trace uses.
        const OTHER: CopyId = CopyId::MAX - 1;
        /// Up to this many new atoms, all are kept.
        const KEEP_ALL: usize = 3;
        /// Beyond this many atoms in the core, it is kept as z3 gave it.
        const MINIMISE_LIMIT: usize = 64;
        let mut seen = BTreeSet::new();
        let predicates = self.predicates;
        let candidates: Vec<Formula> = atoms
            .iter()
            .filter(|atom| self.is_informative(atom))
            .filter(|atom| predicates.key_of(atom).is_some_and(|(key, _)| seen.insert(key)))
            .cloned()
            .collect();
        // A few new atoms are added as they are: choosing among them saves little in
        // the abstraction and may cost an iteration (band.psg: 3 iterations with its
        // first 3 atoms, 4 with the one atom that suffices).
        if candidates.len() <= KEEP_ALL {
            return None;
        }
        let decoded = self.encoder.decode(formula, 0).ok()?;
        let solver = SmtSolver::new(Phase::Refinement, self.time_left());
        solver.assert(&self.encoder.domain(0));
        solver.assert(&self.encoder.domain(OTHER));
        solver.assert(&self.encoder.formula(context, 0, 0));
        solver.assert(formula);
        solver.assert(&self.encoder.formula(&decoded, OTHER, OTHER).not());
        // Atoms that only split unsafe states are not added, but may be what the
        // formula needs there: they stay equal on both states, as the predicates do.
        let unsafe_only: Vec<Formula> =
            atoms.iter().filter(|atom| self.is_new(atom) && !self.is_informative(atom)).cloned().collect();
        let fixed: Vec<Formula> =
            self.predicates.list.iter().map(|predicate| predicate.formula.clone()).chain(unsafe_only).collect();
        for atom in &fixed {
            let (here, there) = (self.encoder.formula(atom, 0, 0), self.encoder.formula(atom, OTHER, OTHER));
            solver.assert(&here.iff(&there));
        }
        let mut switches = Vec::with_capacity(candidates.len());
        for (index, atom) in candidates.iter().enumerate() {
            let switch = SmtFormula::named(&format!("psg_same_atom_{index}"));
            let (here, there) = (self.encoder.formula(atom, 0, 0), self.encoder.formula(atom, OTHER, OTHER));
            solver.assert(&SmtFormula::or(&[switch.not(), here.iff(&there)]));
            switches.push(switch);
        }
        if solver.check_assuming(&switches) != Answer::Unsat {
            return None;
        }
        let core: BTreeSet<String> = solver.unsat_core().into_iter().collect();
        let mut kept: Vec<usize> =
            (0..candidates.len()).filter(|&index| core.contains(&switches[index].to_string())).collect();
        if kept.is_empty() {
            return None;
        }
        // Only atoms over hidden inputs are worth dropping: each one can double the
        // bit vectors a knowledge set holds, while an atom over observed variables
        // only splits the observations (and the core's extra ones often save the
        // next iterations: the paper's second case study takes 2 iterations with
        // them, 5 without).
        let hidden = |atom: &Formula| {
            atom.variables()
                .iter()
                .any(|(var, _)| self.game.var(*var).role == crate::ir::Role::Input && !self.game.always_observed(*var))
        };
        if kept.len() <= MINIMISE_LIMIT {
            let mut at = 0;
            while at < kept.len() && kept.len() > 1 {
                if !hidden(&candidates[kept[at]]) {
                    at += 1;
                    continue;
                }
                let without: Vec<SmtFormula> = kept
                    .iter()
                    .enumerate()
                    .filter(|(other, _)| *other != at)
                    .map(|(_, &index)| switches[index].clone())
                    .collect();
                match solver.check_assuming(&without) {
                    Answer::Unsat => {
                        kept.remove(at);
                    }
                    Answer::Sat => at += 1,
                    Answer::Unknown(_) => return None,
                }
            }
        }
        Some(kept.into_iter().map(|index| candidates[index].clone()).collect())
    }

    /// Whether an IR atom is not yet a predicate.
    fn is_new(&self, atom: &Formula) -> bool {
        self.predicates.key_of(atom).is_some_and(|(key, _)| self.predicates.index_of(&key).is_none())
    }

    /// Pre₁(σ, φ): the guard of σ, and φ with the outputs set to σ and the turn to the
    /// environment (the inputs do not change).
    fn pre_system(&mut self, letter: usize, formula: &SmtFormula) -> SmtFormula {
        let guard = self.encoder.formula(&self.game.system_guards[letter], 0, 0);
        let moved = self.encoder.after_system_move(formula, letter, 0);
        SmtFormula::and(&[guard, moved.unwrap_or_else(|| SmtFormula::constant(false)), self.encoder.turn(0)])
    }

    /// Pre₂(φ) = ∃X'. T₂(X, X') ∧ φ(X'), by quantifier elimination.
    fn pre_environment(&mut self, formula: &SmtFormula) -> Result<SmtFormula, GiveUpCause> {
        let transition = self.encoder.formula(&self.game.environment_transition(), 0, 1);
        let next = self
            .encoder
            .after_environment_move(formula, 0, 1)
            .ok_or_else(|| GiveUpCause::Failed("the successor of the formula is not a formula".to_string()))?;
        let body = SmtFormula::and(&[
            transition,
            next,
            self.encoder.domain(1),
            self.encoder.formula(&self.game.invariant(Time::Current), 1, 1),
        ]);
        let bound = self.encoder.variables(1);
        let eliminated = self.project(&bound, &body)?;
        Ok(SmtFormula::and(&[eliminated, self.encoder.turn(0).not()]))
    }

    /// The atoms of a formula over copies, mapped back to state variables.
    fn decode(&self, formula: &SmtFormula) -> Vec<Formula> {
        let decoded = self.encoder.atoms(formula);
        let mut out = Vec::new();
        for atom in decoded.atoms {
            out.extend(self.atom_formulas(&atom));
        }
        out
    }

    fn atom_formulas(&self, atom: &CopiedAtom) -> Vec<Formula> {
        match atom {
            CopiedAtom::BoolVar(var, _) => vec![Formula::BoolVar(*var, Time::Current)],
            CopiedAtom::Turn(_) => vec![Formula::Turn(Player::System)],
            CopiedAtom::Linear { coefficients, constant, relation } => {
                let mut merged: BTreeMap<VarId, Rational> = BTreeMap::new();
                for (var, _, value) in coefficients {
                    let entry = merged.entry(*var).or_insert_with(Rational::zero);
                    *entry = entry.add(value);
                }
                merged.retain(|_, value| !value.is_zero());
                if merged.is_empty() {
                    return Vec::new();
                }
                let enum_vars: Vec<VarId> =
                    merged.keys().copied().filter(|var| matches!(self.game.var(*var).sort, Sort::Enum(_))).collect();
                if !enum_vars.is_empty() {
                    // An enum compared numerically: the equalities with its values say
                    // the same in the language of the model.
                    return enum_vars
                        .into_iter()
                        .flat_map(|var| {
                            let Sort::Enum(id) = self.game.var(var).sort else { return Vec::new() };
                            (0..self.game.enums[id.0].values.len())
                                .map(|value| EnumTerm::Var(var, Time::Current).eq(EnumTerm::Value(id, value)))
                                .collect()
                        })
                        .collect();
                }
                let lhs = Term::Add(
                    merged
                        .into_iter()
                        .map(|(var, value)| Term::Scale(value, Box::new(Term::Var(var, Time::Current))))
                        .collect(),
                );
                let comparison = match relation {
                    Relation::Eq => Comparison::Eq,
                    Relation::Lt => Comparison::Lt,
                    Relation::Le => Comparison::Le,
                };
                vec![Formula::Compare(comparison, lhs, Term::Const(constant.neg()))]
            }
        }
    }

    /// Craig interpolation between a satisfiable set Ψ of traces and a trace φ that
    /// contradicts it, over the shared (observable) copies: θ = ∃(non-shared). ψ,
    /// checked with two solver calls.
    fn interpolate(&mut self, traces: &[SmtFormula]) -> Result<(usize, Vec<Formula>, String), (usize, GiveUpCause)> {
        let solver = SmtSolver::new(Phase::Refinement, self.time_left());
        let mut psi: Vec<usize> = Vec::new();
        let mut conflict = None;
        for (index, trace) in traces.iter().enumerate() {
            solver.push();
            solver.assert(trace);
            match solver.check() {
                Answer::Sat => psi.push(index),
                Answer::Unsat => {
                    solver.pop();
                    conflict = Some(index);
                    break;
                }
                Answer::Unknown(_) if self.deadline_passed() => return Err((0, GiveUpCause::TimeLimit)),
                Answer::Unknown(reason) => return Err((0, GiveUpCause::SolverUnknown(reason))),
            }
        }
        // The tree formula was unsatisfiable, so some traces contradict each other;
        // z3 finding them all satisfiable together is z3's inconsistency, not the game's.
        let Some(phi_index) = conflict else {
            return Err((
                0,
                GiveUpCause::Failed(
                    "every trace is feasible and so are all together, though the tree formula was not".to_string(),
                ),
            ));
        };
        let node = self.paths[phi_index].iter().copied().find(|node| node > &0).unwrap_or(0);
        let psi_formula = SmtFormula::and(&psi.iter().map(|index| traces[*index].clone()).collect::<Vec<_>>());
        let phi_formula = traces[phi_index].clone();
        // Shared variables: the shared copies of the nodes on φ's path.
        let phi_nodes: BTreeSet<usize> = self.paths[phi_index].iter().copied().collect();
        let keep: BTreeSet<CopyId> = phi_nodes.iter().map(|node| self.traces.shared(*node)).collect();
        let all_copies: BTreeSet<CopyId> = psi
            .iter()
            .flat_map(|index| self.paths[*index].iter().map(move |node| (*node, *index)))
            .map(|(node, index)| self.copy(node, index))
            .chain((0..self.tree.len()).map(|node| self.traces.shared(node)).filter(|copy| !keep.contains(copy)))
            .collect();
        let bound = self.encoder.copies_of(&all_copies);
        let theta = self.project(&bound, &psi_formula).map_err(|cause| (node, cause))?;
        // Check: ψ ⇒ θ, and θ ∧ φ is unsatisfiable.
        let implied = SmtSolver::new(Phase::Refinement, self.time_left());
        implied.assert(&psi_formula);
        implied.assert(&theta.not());
        let contradicts = SmtSolver::new(Phase::Refinement, self.time_left());
        contradicts.assert(&theta);
        contradicts.assert(&phi_formula);
        for check in [implied.check(), contradicts.check()] {
            match check {
                Answer::Unsat => {}
                Answer::Unknown(_) if self.deadline_passed() => return Err((node, GiveUpCause::TimeLimit)),
                Answer::Unknown(reason) => return Err((node, GiveUpCause::SolverUnknown(reason))),
                Answer::Sat => {
                    return Err((node, GiveUpCause::Failed("the interpolant failed its check".to_string())));
                }
            }
        }
        let atoms = self.decode(&theta);
        let text = format!(
            "traces {} are feasible together but not with trace {}; an interpolant over the observable variables gives {} atom(s)",
            psi.iter().map(|index| self.trace_name(*index)).collect::<Vec<_>>().join(", "),
            self.trace_name(phi_index),
            atoms.len()
        );
        Ok((node, atoms, text))
    }

    fn witness(&mut self, model: &SmtModel) -> Witness {
        let mut traces = Vec::new();
        for (index, path) in self.paths.clone().iter().enumerate() {
            let mut states = Vec::new();
            for &node in path {
                let copy = self.copy(node, index);
                let values = self.encoder.state(model, copy);
                states.push(WitnessState { node, values, turn: self.player(node) });
            }
            traces.push(states);
        }
        Witness { traces }
    }
}

/// The literals that are disjuncts of `formula` (of its negation when `positive` is
/// false), looking through `||`, `!` and the negation of `&&`.
fn disjunct_literals(formula: &PredicateFormula, positive: bool, out: &mut Vec<(usize, bool)>) {
    match formula {
        PredicateFormula::Literal { index, positive: sign } => out.push((*index, *sign == positive)),
        PredicateFormula::Not(inner) => disjunct_literals(inner, !positive, out),
        PredicateFormula::Or(parts) if positive => parts.iter().for_each(|part| disjunct_literals(part, true, out)),
        PredicateFormula::And(parts) if !positive => parts.iter().for_each(|part| disjunct_literals(part, false, out)),
        _ => {}
    }
}

/// The tail of an explanation line for atoms left out as uninformative.
fn left_out(unsafe_only: usize) -> String {
    match unsafe_only {
        0 => String::new(),
        1 => " (1 more left out: it only tells unsafe states apart)".to_string(),
        n => format!(" ({n} more left out: they only tell unsafe states apart)"),
    }
}

/// The order in which the formulas of a node-formula chain (see
/// `Analyser::node_formula`: F̃ at the node, then alternately the precondition and
/// the node formula of each node below) are tried for new predicates. When the trace
/// is infeasible from the node itself, the node formulas below come first, nearest
/// first, then the node's own (unsatisfiable) node formula and the preconditions;
/// otherwise the chain is taken as it is.
fn chain_order(length: usize, suffix_infeasible: bool) -> Vec<usize> {
    if !suffix_infeasible {
        return (0..length).collect();
    }
    let node_formulas = (2..length).step_by(2);
    let preconditions = (1..length).step_by(2);
    node_formulas.chain(std::iter::once(0)).chain(preconditions).collect()
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::AtomicBool;

    use super::*;
    use crate::abstraction::{AbstractionLimits, Abstractor};
    use crate::game::solve;
    use crate::smt::interruptible;

    /// The analysis of example 2's first counterexample tree, interrupted from the
    /// start: it reports the interrupt, not the unknown answers or a refinement
    /// without them.
    #[test]
    fn a_node_no_state_can_leave_looks_below_it_first() {
        // Chain: F̃(n), pre(n), F̃(n+1), pre(n+1), F̃(n+2).
        assert_eq!(chain_order(5, true), vec![2, 4, 0, 1, 3]);
        assert_eq!(chain_order(5, false), vec![0, 1, 2, 3, 4]);
        assert_eq!(chain_order(1, true), vec![0]);
    }

    /// Runs `test` on the analyser of example 2's first counterexample tree (in a fresh
    /// z3 context), with the tree's size.
    fn with_example2_first_tree(test: impl FnOnce(&mut Analyser, usize) + Send + Sync) {
        crate::smt::in_fresh_context(|| {
            let (_, checked) = crate::check::check_source(include_str!("../../examples/paper/example2.psg"));
            let game = checked.game.expect("example 2 checks");
            let predicates = Predicates::initial(&game);
            let mut abstractor = Abstractor::new(&game, &predicates, None).expect("an abstractor");
            let abstract_game =
                abstractor.build(AbstractionLimits { max_states: 1000, deadline: None }).expect("the abstract game");
            let solution = solve(&abstract_game);
            let tree = CounterexampleTree::build(&abstract_game, &solution, abstract_game.initial[0]);
            let mut analyser =
                Analyser::new(&game, &predicates, &abstract_game, abstractor.interpretation(), &tree, 1, None);
            test(&mut analyser, tree.len());
        })
    }

    /// Issue 25, item 8: a node formula whose projection gives up used to leave the
    /// refinement with nothing found, reported as "refinement found no new predicate"
    /// (the method stuck on the game). It is the give-up, with the step and the node.
    /// Example 2's projections are exact and have no cube limit, so the test makes
    /// every projection give up as one that fixes an integer to its model values too
    /// often does.
    #[test]
    fn a_projection_that_gives_up_is_the_reason_not_no_new_predicate() {
        with_example2_first_tree(|analyser, nodes| {
            assert!(analyser.genuine().is_none(), "example 2's first tree is spurious");
            let variables = vec!["n#1".to_string()];
            analyser.failing_projection =
                Some(ProjectionFailure::ModelValues { limit: 0, variables: variables.clone() });
            match analyser.refine() {
                Analysis::GaveUp { give_up, explanation } => {
                    assert_eq!(give_up.step, "the node formula");
                    assert_eq!(give_up.cause, GiveUpCause::ProjectionLimit { limit: 0, variables });
                    assert!(give_up.node < nodes);
                    let said = give_up.to_string();
                    assert!(said.contains(&format!("at node {}", give_up.node)), "{said}");
                    assert!(said.contains("could not eliminate n#1 exactly"), "{said}");
                    assert!(explanation.iter().any(|line| line.starts_with("gave up computing the node formula")));
                }
                other => panic!("not a give-up: {other:?}"),
            }
        })
    }

    #[test]
    fn an_interrupted_analysis_says_so() {
        with_example2_first_tree(|analyser, _| {
            static STOP: AtomicBool = AtomicBool::new(true);
            let (analysis, interrupted) = interruptible(&STOP, || analyser.analyse());
            assert!(interrupted);
            assert!(matches!(analysis, Analysis::Interrupted), "{analysis:?}");
            // Without the interrupt the same analysis refines.
            assert!(matches!(analyser.analyse(), Analysis::Spurious { .. }));
        })
    }
}
