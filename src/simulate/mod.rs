//! Closed-loop simulation: the certificate's controller (stepped exactly as generated
//! code steps it, `codegen::Stepper`) against the concrete game, with the
//! environment's moves found by z3. For a realizable model each step records the
//! state, the observation, the memory state, and for every input the controller does
//! not see, the interval its knowledge (the memory state's formula) allows, by
//! optimisation. A step that reaches the unsafe set is a failure of the certificate.
//! For an unrealizable model it replays a run of the certificate's counter-strategy,
//! which ends in the unsafe set (or with the system stuck).
//!
//! Steps are handed out as they are computed ([`simulate_each`]), so a long run shows
//! its progress and need not be kept; an optional deadline ends the run between steps
//! (and cuts the solver calls of the step in progress), reported as its own outcome.
//!
//! Environment moves: `Random` takes the branches in a seeded random order and asks
//! for a successor near a seeded random target for every numeric input (`x' >= t` or
//! `x' <= t`, dropped when no successor meets them), so runs vary with the seed and
//! repeat for one seed. `Adversarial` first asks for a successor in the unsafe set,
//! and otherwise takes a random move with targets far from the current values.

pub mod picture;

use std::time::{Duration, Instant};

use crate::certify::{Certificate, Evidence};
use crate::codegen::{observation_line, Output, Stepper};
use crate::ir::eval::{eval_formula, Valuation, Value};
use crate::ir::{Comparison, EnumTerm, Formula, Game, Player, Rational, Role, Sort, Term, Time, VarId};
use crate::smt::{self, Answer, Encoder, Extreme, Phase, SmtSolver};

/// How the environment picks its moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnvironmentPolicy {
    Random,
    Adversarial,
}

/// What to simulate.
#[derive(Debug, Clone)]
pub struct Options {
    /// Concrete states to visit (moves of either player).
    pub steps: usize,
    pub seed: u64,
    pub environment: EnvironmentPolicy,
    /// For each solver call.
    pub timeout: Option<Duration>,
    /// When the whole run must end (`psg simulate --timeout`): no step starts after it,
    /// and solver calls get at most the time left.
    pub deadline: Option<Instant>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            steps: 20,
            seed: 0,
            environment: EnvironmentPolicy::Random,
            timeout: Some(Duration::from_secs(10)),
            deadline: None,
        }
    }
}

impl Options {
    /// The time limit of the next solver call: the per-call one, cut to what is left
    /// before the deadline.
    fn call_timeout(&self) -> Option<Duration> {
        let left = self.deadline.map(|deadline| deadline.saturating_duration_since(Instant::now()));
        match (self.timeout, left) {
            (Some(timeout), Some(left)) => Some(timeout.min(left)),
            (timeout, left) => timeout.or(left),
        }
    }

    fn past_deadline(&self) -> bool {
        self.deadline.is_some_and(|deadline| Instant::now() >= deadline)
    }

    /// z3's unknown, or the time limit when the deadline has passed (which is what cut
    /// the call short).
    fn unknown(&self, reason: String) -> Outcome {
        if self.past_deadline() {
            Outcome::TimeLimit
        } else {
            Outcome::Unknown(reason)
        }
    }
}

/// What the controller knows of one input it does not see.
#[derive(Debug, Clone, PartialEq)]
pub struct Knowledge {
    pub var: VarId,
    pub low: Extreme,
    pub high: Extreme,
}

/// One concrete state of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    pub turn: Player,
    pub values: Vec<Value>,
    /// The observation in the drivers' line format (`codegen::observation_line`).
    pub observation: String,
    /// The controller's memory state after observing this state (realizable runs).
    pub memory: Option<usize>,
    /// What the controller plays here (realizable runs).
    pub output: Option<Output>,
    /// Intervals of the inputs not visible in this state (realizable runs).
    pub knowledge: Vec<Knowledge>,
    pub unsafe_state: bool,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// Realizable: every step was safe.
    Safe,
    /// Realizable: the environment had no move (the system wins there).
    EnvironmentStuck,
    /// Realizable, but a step reached the unsafe set: the certificate was wrong.
    UnsafeReached,
    /// Realizable, but the controller had no edge for an observation, or played a
    /// letter not allowed: the certificate was wrong.
    ControllerFailed(String),
    /// Unrealizable: the counterexample's run ended lost, as it must.
    CounterexampleLost,
    /// Unrealizable, but the replayed run did not end lost.
    CounterexampleNotLost,
    /// Unrealizable (a reach game's lasso): the run ends in the state it had at this
    /// step, from which it goes round again, never in the goal (the checker proved it).
    CounterexampleLoops(usize),
    /// The model has no initial state.
    NoInitialState,
    /// z3 could not answer.
    Unknown(String),
    /// The deadline ([`Options::deadline`]) ended the run before its last step: every
    /// step before it is as reported, nothing is known of the rest.
    TimeLimit,
}

impl Outcome {
    /// Whether the run shows what the verdict claims.
    pub fn agrees_with_verdict(&self) -> bool {
        matches!(
            self,
            Outcome::Safe
                | Outcome::EnvironmentStuck
                | Outcome::CounterexampleLost
                | Outcome::CounterexampleLoops(_)
                | Outcome::NoInitialState
        )
    }
}

/// A simulated run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub realizable: bool,
    pub steps: Vec<Step>,
    pub outcome: Outcome,
    /// For an unrealizable model: which of the counter-strategy's traces was replayed.
    pub trace: Option<usize>,
}

/// How a run ended, without its steps (which [`simulate_each`] handed out).
#[derive(Debug, Clone, PartialEq)]
pub struct Ending {
    pub realizable: bool,
    pub outcome: Outcome,
    /// For an unrealizable model: which of the counter-strategy's traces was replayed.
    pub trace: Option<usize>,
    /// How many steps there were.
    pub steps: usize,
}

/// Simulates a checked certificate's verdict on its game.
pub fn simulate(game: &Game, certificate: &Certificate<Formula>, options: &Options) -> Run {
    let mut steps = Vec::new();
    let ending = simulate_each(game, certificate, options, &mut |step| steps.push(step));
    Run { realizable: ending.realizable, steps, outcome: ending.outcome, trace: ending.trace }
}

/// [`simulate`], handing each step to `on_step` as soon as it is computed and keeping
/// none: what `psg simulate` streams, for runs of any length.
pub fn simulate_each(
    game: &Game,
    certificate: &Certificate<Formula>,
    options: &Options,
    on_step: &mut (dyn FnMut(Step) + Send),
) -> Ending {
    match &certificate.evidence {
        Evidence::Realizable { controller } => {
            let Ok(stepper) = Stepper::new(game, controller) else {
                let outcome = Outcome::ControllerFailed("the controller's keys do not resolve".to_string());
                return Ending { realizable: true, outcome, trace: None, steps: 0 };
            };
            // The z3 context may run the work elsewhere, which a plain `&mut` cannot
            // be shared with; the lock is only ever taken here.
            let on_step = std::sync::Mutex::new(on_step);
            smt::in_fresh_context(|| {
                let mut on_step = on_step.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                closed_loop(game, controller, stepper, options, &mut **on_step)
            })
        }
        Evidence::Unrealizable { counter_strategy: Some(counter_strategy), .. } => {
            let loops = match &certificate.reach {
                Some(crate::certify::Reach::Lasso { loops }) => loops.as_slice(),
                _ => &[],
            };
            replay(game, counter_strategy, loops, options, on_step)
        }
        Evidence::Unrealizable { knowledge_strategy: Some(strategy), .. } => {
            // One run the strategy shows lost, along letters the seed picks.
            let mut random = Random(options.seed);
            let pick = |count: usize| usize::try_from(random.next() % count.max(1) as u64).unwrap_or(0);
            let run = crate::certify::knowledge::losing_run(game, strategy, pick, options.timeout);
            let states: Vec<crate::certify::ConcreteState> = run
                .unwrap_or_default()
                .into_iter()
                .map(|(_, values, turn)| crate::certify::ConcreteState {
                    turn: turn.into(),
                    values: game
                        .variables
                        .iter()
                        .enumerate()
                        .zip(&values)
                        .map(|((index, var), value)| (var.name.clone(), show_value(game, VarId(index), value)))
                        .collect(),
                })
                .collect();
            let nodes: Vec<usize> = (0..states.len()).collect();
            let traces = if states.is_empty() { Vec::new() } else { vec![crate::certify::Trace { nodes, states }] };
            let single = crate::certify::CounterStrategy { nodes: Vec::new(), traces };
            replay(game, &single, &[], &Options { seed: 0, ..options.clone() }, on_step)
        }
        Evidence::Unrealizable { .. } => {
            Ending { realizable: false, outcome: Outcome::CounterexampleNotLost, trace: None, steps: 0 }
        }
    }
}

/// Which trace of the certificate's counter-strategy a run replays (picked by the
/// seed), as [`Run::trace`] will say; `None` for a controller, or a counter-strategy
/// without traces. Known before the run, for a header.
pub fn replayed_trace(certificate: &Certificate<Formula>, options: &Options) -> Option<usize> {
    match &certificate.evidence {
        Evidence::Realizable { .. } => None,
        Evidence::Unrealizable { counter_strategy: None, .. } => None,
        Evidence::Unrealizable { counter_strategy: Some(counter_strategy), .. } => {
            let index = trace_index(counter_strategy, options);
            counter_strategy.traces.get(index).map(|_| index)
        }
    }
}

fn trace_index(strategy: &crate::certify::CounterStrategy, options: &Options) -> usize {
    if strategy.traces.is_empty() {
        0
    } else {
        usize::try_from(options.seed % strategy.traces.len() as u64).unwrap_or(0)
    }
}

/// A seeded generator (splitmix64): the same seed gives the same run.
struct Random(u64);

impl Random {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A number in `-range..=range`.
    fn signed(&mut self, range: u64) -> i64 {
        let span = 2 * range + 1;
        i64::try_from(self.next() % span).unwrap_or(0) - i64::try_from(range).unwrap_or(0)
    }
}

fn closed_loop(
    game: &Game,
    controller: &crate::certify::Controller<Formula>,
    mut stepper: Stepper,
    options: &Options,
    on_step: &mut dyn FnMut(Step),
) -> Ending {
    let mut random = Random(options.seed);
    let mut steps = 0;
    let run = |steps, outcome| Ending { realizable: true, outcome, trace: None, steps };
    if options.past_deadline() {
        return run(steps, Outcome::TimeLimit);
    }
    let (mut values, mut turn) = match initial_state(game, &mut random, options) {
        Ok(Some(state)) => state,
        Ok(None) => return run(steps, Outcome::NoInitialState),
        Err(reason) => return run(steps, options.unknown(reason)),
    };
    let unsafe_states = game.unsafe_states();
    for _ in 0..options.steps {
        if options.past_deadline() {
            return run(steps, Outcome::TimeLimit);
        }
        let valuation = Valuation::current(&values, turn);
        let unsafe_state = eval_formula(&unsafe_states, &valuation);
        let observation = observation_line(game, &values, turn);
        let output = stepper.step(&values, turn);
        let memory = stepper.state;
        let knowledge = match memory {
            Some(memory) => knowledge(game, &controller.states[memory].formula, &values, turn, options),
            None => Vec::new(),
        };
        // An interval whose optimisation the deadline cut would be missing from the
        // step: such a step is not reported.
        if options.past_deadline() {
            return run(steps, Outcome::TimeLimit);
        }
        steps += 1;
        on_step(Step {
            turn,
            values: values.clone(),
            observation,
            memory,
            output: output.clone().ok(),
            knowledge,
            unsafe_state,
        });
        if unsafe_state {
            return run(steps, Outcome::UnsafeReached);
        }
        let output = match output {
            Ok(output) => output,
            Err(reason) => return run(steps, Outcome::ControllerFailed(reason)),
        };
        match (turn, output) {
            (Player::System, Output::Move(letter)) => {
                let Some(index) = crate::certify::letter_index(game, &letter) else {
                    return run(steps, Outcome::ControllerFailed(format!("`{letter}` is not a letter")));
                };
                if !eval_formula(&game.system_guards[index], &valuation) {
                    return run(steps, Outcome::ControllerFailed(format!("`{letter}` is not allowed here")));
                }
                values = crate::ir::eval::after_system_move(game, &values, index);
                turn = Player::Environment;
            }
            (Player::Environment, _) => match environment_move(game, &values, &mut random, options) {
                Ok(Some(next)) => {
                    values = next;
                    turn = Player::System;
                }
                Ok(None) => return run(steps, Outcome::EnvironmentStuck),
                Err(reason) => return run(steps, options.unknown(reason)),
            },
            (Player::System, Output::Wait) => {
                return run(steps, Outcome::ControllerFailed("the controller waits on the system's turn".to_string()))
            }
        }
    }
    run(steps, Outcome::Safe)
}

/// The inputs not visible in this state, with the range the memory state's formula
/// allows each.
fn knowledge(game: &Game, formula: &Formula, values: &[Value], turn: Player, options: &Options) -> Vec<Knowledge> {
    let valuation = Valuation::current(values, turn);
    game.sensors
        .iter()
        .filter(|sensor| !eval_formula(&sensor.condition, &valuation))
        .filter(|sensor| matches!(game.var(sensor.var).sort, Sort::Int | Sort::Real))
        .filter_map(|sensor| {
            let (low, high) = smt::extremes(game, formula, turn, sensor.var, options.call_timeout())?;
            Some(Knowledge { var: sensor.var, low, high })
        })
        .collect()
}

/// Constraints near seeded random targets for the numeric inputs of copy `copy`:
/// `x >= t` or `x <= t` with `t` within `spread` of the current value.
fn targets(game: &Game, values: &[Value], random: &mut Random, spread: u64, time: Time) -> Vec<Formula> {
    game.inputs()
        .filter_map(|var| {
            let Value::Num(current) = &values[var.0] else { return None };
            let offset = Rational::from_i64(random.signed(spread * 4)).div(&Rational::from_i64(4))?;
            let target = current.add(&offset);
            let op = if random.next().is_multiple_of(2) { Comparison::Ge } else { Comparison::Le };
            Some(Formula::Compare(op, Term::Var(var, time), Term::Const(target)))
        })
        .collect()
}

fn initial_state(game: &Game, random: &mut Random, options: &Options) -> Result<Option<(Vec<Value>, Player)>, String> {
    let mut encoder = Encoder::new(game);
    let solver = SmtSolver::new(Phase::Verification, options.call_timeout());
    solver.assert(&encoder.domain(0));
    solver.assert(&encoder.formula(&game.invariant(Time::Current), 0, 0));
    solver.assert(&encoder.formula(&game.init, 0, 0));
    let zero = vec![Value::Num(Rational::zero()); game.variables.len()];
    let preferences: Vec<_> =
        targets(game, &zero, random, 8, Time::Current).iter().map(|f| encoder.formula(f, 0, 0)).collect();
    let answer = match solver.check_assuming(&preferences) {
        Answer::Sat => Answer::Sat,
        _ => solver.check(),
    };
    match answer {
        Answer::Sat => {
            let model = solver.model().ok_or("z3 said sat but gave no model")?;
            let turn = if Encoder::truth(&model, &encoder.turn(0)) { Player::System } else { Player::Environment };
            Ok(Some((encoder.state(&model, 0), turn)))
        }
        Answer::Unsat => Ok(None),
        Answer::Unknown(reason) => Err(reason),
    }
}

/// The formula that holds exactly in the state with these values (current copy).
fn pinned(game: &Game, values: &[Value]) -> Formula {
    Formula::and(game.variables.iter().enumerate().zip(values).map(|((index, var), value)| {
        let id = VarId(index);
        match (value, var.sort) {
            (Value::Bool(true), _) => Formula::BoolVar(id, Time::Current),
            (Value::Bool(false), _) => Formula::BoolVar(id, Time::Current).negate(),
            (Value::Num(number), _) => {
                Formula::Compare(Comparison::Eq, Term::Var(id, Time::Current), Term::Const(number.clone()))
            }
            (Value::Enum(index), Sort::Enum(enum_id)) => {
                EnumTerm::Var(id, Time::Current).eq(EnumTerm::Value(enum_id, *index))
            }
            (Value::Enum(_), _) => Formula::Const(false),
        }
    }))
}

/// A successor of an environment state by the policy; `None` when there is none.
fn environment_move(
    game: &Game,
    values: &[Value],
    random: &mut Random,
    options: &Options,
) -> Result<Option<Vec<Value>>, String> {
    let mut encoder = Encoder::new(game);
    let solver = SmtSolver::new(Phase::Verification, options.call_timeout());
    solver.assert(&encoder.domain(0));
    solver.assert(&encoder.domain(1));
    solver.assert(&encoder.formula(&pinned(game, values), 0, 0));
    let frame = game.outputs().map(|var| EnumTerm::Var(var, Time::Next).eq(EnumTerm::Var(var, Time::Current)));
    let fixed = Formula::and(frame.chain([game.invariant(Time::Next)]));
    solver.assert(&encoder.formula(&fixed, 0, 1));
    let take = |solver: &SmtSolver, encoder: &mut Encoder| -> Result<Option<Vec<Value>>, String> {
        let model = solver.model().ok_or("z3 said sat but gave no model")?;
        Ok(Some(encoder.state(&model, 1)))
    };
    let mut branches: Vec<usize> = (0..game.environment.len()).collect();
    for index in (1..branches.len()).rev() {
        let other = usize::try_from(random.next() % (index as u64 + 1)).unwrap_or(0);
        branches.swap(index, other);
    }
    if options.environment == EnvironmentPolicy::Adversarial {
        let unsafe_next = encoder.formula(&game.unsafe_states(), 1, 1);
        let all = encoder.formula(&game.environment_transition(), 0, 1);
        if solver.check_assuming(&[all, unsafe_next]) == Answer::Sat {
            return take(&solver, &mut encoder);
        }
    }
    let spread = match options.environment {
        EnvironmentPolicy::Random => 2,
        EnvironmentPolicy::Adversarial => 20,
    };
    let mut unknown = None;
    for branch in branches {
        let branch = &game.environment[branch];
        let chosen = encoder.formula(&Formula::and([branch.guard.clone(), branch.update.clone()]), 0, 1);
        let mut assumptions = vec![chosen.clone()];
        assumptions.extend(
            targets(game, values, random, spread, Time::Next).iter().map(|target| encoder.formula(target, 0, 1)),
        );
        if solver.check_assuming(&assumptions) == Answer::Sat {
            return take(&solver, &mut encoder);
        }
        match solver.check_assuming(&[chosen]) {
            Answer::Sat => return take(&solver, &mut encoder),
            Answer::Unsat => {}
            Answer::Unknown(reason) => unknown = Some(reason),
        }
    }
    match unknown {
        Some(reason) => Err(reason),
        None => Ok(None),
    }
}

/// Replays one trace of a counter-strategy (picked by the seed); `loops` says, per
/// trace of a reach game's lasso, the step its last state repeats.
fn replay(
    game: &Game,
    strategy: &crate::certify::CounterStrategy,
    loops: &[Option<usize>],
    options: &Options,
    on_step: &mut dyn FnMut(Step),
) -> Ending {
    let index = trace_index(strategy, options);
    let run = |steps, outcome| Ending { realizable: false, outcome, trace: Some(index), steps };
    let Some(trace) = strategy.traces.get(index) else {
        return Ending { realizable: false, outcome: Outcome::CounterexampleNotLost, trace: None, steps: 0 };
    };
    let unsafe_states = game.unsafe_states();
    let mut steps = 0;
    let mut lost = false;
    for state in &trace.states {
        if options.past_deadline() {
            return run(steps, Outcome::TimeLimit);
        }
        let Some(values) = values_of(game, state) else {
            return run(steps, Outcome::CounterexampleNotLost);
        };
        let turn = Player::from(state.turn);
        let valuation = Valuation::current(&values, turn);
        let unsafe_state = eval_formula(&unsafe_states, &valuation);
        // Whether this state, if it is the last, ends the run lost.
        lost = unsafe_state
            || (turn == Player::System && game.system_guards.iter().all(|guard| !eval_formula(guard, &valuation)));
        steps += 1;
        on_step(Step {
            turn,
            observation: observation_line(game, &values, turn),
            values,
            memory: None,
            output: None,
            knowledge: Vec::new(),
            unsafe_state,
        });
    }
    let repeats = |step: usize| trace.states.get(step) == trace.states.last() && step + 1 < trace.states.len();
    match loops.get(index).copied().flatten() {
        Some(step) if repeats(step) => run(steps, Outcome::CounterexampleLoops(step)),
        _ => run(steps, if lost { Outcome::CounterexampleLost } else { Outcome::CounterexampleNotLost }),
    }
}

/// A written state's values in variable order; `None` when one does not parse.
fn values_of(game: &Game, state: &crate::certify::ConcreteState) -> Option<Vec<Value>> {
    game.variables
        .iter()
        .map(|var| {
            let text = state.values.get(&var.name)?;
            Some(match var.sort {
                Sort::Bool => Value::Bool(text == "true"),
                Sort::Enum(id) => Value::Enum(game.enums[id.0].values.iter().position(|value| value == text)?),
                Sort::Int | Sort::Real => Value::Num(crate::certify::counterexample::parse_number(text)?),
            })
        })
        .collect()
}

/// A value as the model writes it.
pub fn show_value(game: &Game, var: VarId, value: &Value) -> String {
    match (value, game.var(var).sort) {
        (Value::Bool(b), _) => b.to_string(),
        (Value::Num(q), _) => q.to_string(),
        (Value::Enum(i), Sort::Enum(id)) => game.enums[id.0].values.get(*i).cloned().unwrap_or_default(),
        (Value::Enum(i), _) => i.to_string(),
    }
}

/// The interval of a [`Knowledge`], written `[1, 2)`, `(-inf, 4]`.
pub fn show_interval(knowledge: &Knowledge) -> String {
    let low = match &knowledge.low {
        Extreme::Unbounded => "(-inf".to_string(),
        Extreme::Attained(value) => format!("[{value}"),
        Extreme::Approached(value) => format!("({value}"),
    };
    let high = match &knowledge.high {
        Extreme::Unbounded => "+inf)".to_string(),
        Extreme::Attained(value) => format!("{value}]"),
        Extreme::Approached(value) => format!("{value})"),
    };
    format!("{low}, {high}")
}

/// Whether a variable is an input (for callers that print states).
pub fn is_input(game: &Game, var: VarId) -> bool {
    game.var(var).role == Role::Input
}

/// How a run ended, in words.
pub fn outcome_text(outcome: &Outcome) -> String {
    match outcome {
        Outcome::Safe => "every state safe".to_string(),
        Outcome::EnvironmentStuck => "the environment has no move (the system wins there)".to_string(),
        Outcome::UnsafeReached => "FAILURE: an unsafe state was reached while the controller claims to win".to_string(),
        Outcome::ControllerFailed(reason) => format!("FAILURE: the controller failed: {reason}"),
        Outcome::CounterexampleLost => "the counterexample's run ends lost, as it must".to_string(),
        Outcome::CounterexampleNotLost => "FAILURE: the counterexample's run does not end lost".to_string(),
        Outcome::CounterexampleLoops(step) => format!(
            "the counterexample's run is back in its state of step {step}, and goes round again, never in the goal"
        ),
        Outcome::NoInitialState => "the model has no initial state".to_string(),
        Outcome::Unknown(reason) => format!("z3 answered unknown: {reason}"),
        Outcome::TimeLimit => "the time limit ended the run".to_string(),
    }
}

/// A run as text, one block per step (state, observation, memory state, knowledge),
/// then how it ended: what `psg simulate` and the REPL's `:simulate` print.
pub fn run_text(game: &Game, run: &Run) -> String {
    use std::fmt::Write;
    let mut text = String::new();
    for (index, step) in run.steps.iter().enumerate() {
        text.push_str(&step_text(game, index, step));
    }
    let _ = writeln!(text, "{}", outcome_text(&run.outcome));
    text
}

/// One step of a run as text (the state, then indented lines for the observation, the
/// memory state and the knowledge), as [`run_text`] prints it.
pub fn step_text(game: &Game, index: usize, step: &Step) -> String {
    use std::fmt::Write;
    let mut text = String::new();
    let turn = match step.turn {
        Player::System => "system",
        Player::Environment => "environment",
    };
    let values: Vec<String> = step
        .values
        .iter()
        .enumerate()
        .map(|(var, value)| format!("{}={}", game.variables[var].name, show_value(game, VarId(var), value)))
        .collect();
    let _ = writeln!(text, "step {index} ({turn}): {}", values.join(" "));
    let _ = writeln!(text, "  observed: {}", step.observation);
    if let Some(memory) = step.memory {
        let plays = match &step.output {
            Some(Output::Move(letter)) => format!(", plays {letter}"),
            Some(Output::Wait) => ", waits".to_string(),
            None => String::new(),
        };
        let _ = writeln!(text, "  memory state {memory}{plays}");
    }
    for knowledge in &step.knowledge {
        let _ = writeln!(text, "  knows {} in {}", game.var(knowledge.var).name, show_interval(knowledge));
    }
    if step.unsafe_state {
        text.push_str("  UNSAFE\n");
    }
    text
}
