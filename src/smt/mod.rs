//! The only module that talks to z3. It encodes IR formulas over numbered copies of the
//! state variables, runs satisfiability checks (counting them per phase), substitutes
//! into encoded formulas (the successor of a move), eliminates quantifiers (by
//! model-based projection, or z3's `qe` tactic), simplifies, and reads z3 formulas back
//! as IR atoms.
//!
//! The solver session ([`SmtSolver`], [`Answer`]) is `solver.rs`; quantifier
//! elimination (the projection's loop, [`project`], and z3's `qe`) is `quantifier.rs`,
//! psg's projection at one model `projection.rs`; all are re-exported here.
//!
//! Other modules hold z3's terms and models only as the opaque [`SmtFormula`],
//! [`SmtVariable`] and [`SmtModel`], so that what psg asks of z3, and in which order, is
//! decided here alone.
//!
//! Variable copies: a copy is a number; copy `c` of variable `x` is the z3 constant
//! `x#c`, and the turn of copy `c` is `turn#c` (true when it is the system's turn).
//! Enum values are integers `0..n` with their domain asserted wherever a copy is used.
//!
//! Interrupts: [`interruptible`] runs some work while a watcher thread waits for a
//! flag (set by a Ctrl-C handler, which itself may not call z3) and then stops the z3
//! call in progress on the working thread. From then on every check of that work
//! answers unknown ([`INTERRUPTED`]) at once, so callers see one consistent reason.
//!
//! Deadlines: [`until`] gives the work on this thread a deadline for all of it (the
//! run's `--timeout`), not a limit per call: no check or tactic runs past it, and every
//! one asked after it answers unknown (`timeout`) at once, so a loop of z3 calls (a
//! projection's cubes, an enumeration) ends at the deadline whatever its own bound.

use std::cell::{Cell, RefCell};
use std::collections::{BTreeMap, BTreeSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use num_bigint::BigInt;
use z3::ast::{Ast, Bool, Dynamic, Int, Real};
use z3::{DeclKind, Goal, Params, SatResult, Solver, Tactic};

use crate::ir::{EnumTerm, Formula, Game, Player, Rational, Sort, Term, Time, VarId};

mod decode;
mod exists;
mod projection;
mod quantifier;
mod solver;

pub use quantifier::{eliminate, project, project_explained, project_with, project_with_explained, ProjectionFailure};
pub use solver::{limit_memory, Answer, SmtSolver};

/// A copy number of the state variables.
pub type CopyId = u32;

/// The phases whose solver calls are counted separately.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Phase {
    Abstraction,
    Analysis,
    Refinement,
    Verification,
}

thread_local! {
    static CALLS: [Cell<u64>; 4] = const { [Cell::new(0), Cell::new(0), Cell::new(0), Cell::new(0)] };
}

/// How many solver calls each phase has made on this thread so far.
pub fn solver_calls(phase: Phase) -> u64 {
    CALLS.with(|calls| calls[phase as usize].get())
}

/// Adds calls made for this thread's work on another thread (the abstraction's
/// helpers), so that the phase's count is the same however the work was shared.
pub fn add_solver_calls(phase: Phase, calls: u64) {
    CALLS.with(|counts| {
        let cell = &counts[phase as usize];
        cell.set(cell.get() + calls);
    });
}

fn count(phase: Phase) {
    CALLS.with(|calls| {
        let cell = &calls[phase as usize];
        cell.set(cell.get() + 1);
    });
}

thread_local! {
    /// How many [`in_fresh_context`] calls this thread is inside.
    static FRESH_DEPTH: Cell<usize> = const { Cell::new(0) };
    /// Whether this thread's default z3 context is still unused (see [`in_fresh_context`]).
    static DEFAULT_UNUSED: Cell<bool> = const { Cell::new(true) };
}

/// Runs `work` with a z3 context of its own (the default configuration), dropped when
/// `work` ends. z3's answers depend on the history of its context (term ids decide the
/// order of its search), so work that must be reproducible starts from a fresh one.
/// z3 objects must not leave `work` (its bounds make them hard to smuggle out).
///
/// Every z3 object psg makes is made inside this (debug builds check it in
/// [`Encoder::new`], [`SmtSolver::new`] and [`SmtFormula`]'s constructors), so the
/// default context the z3 crate gives each thread on its first z3 call is untouched
/// until the thread's first outermost call here, which runs in it: it is as fresh as a
/// new one. A z3 4.15 context costs about 12 ms and 16 MB of new memory to make (its
/// term tables), and the default one was made, and kept, only to be set aside. Later
/// calls take a context made ahead on a thread of its own ([`ReadyContexts`]): the
/// symbolic engine's run on Cinderella 1.5 makes six, and making them beside the work
/// rather than in its way takes 5–10% off its 0.2 s.
pub fn in_fresh_context<R: Send + Sync>(work: impl FnOnce() -> R + Send + Sync) -> R {
    /// Leaves the depth as it was, also when `work` panics.
    struct Inside;
    impl Drop for Inside {
        fn drop(&mut self) {
            FRESH_DEPTH.with(|depth| depth.set(depth.get() - 1));
        }
    }
    let outermost = FRESH_DEPTH.with(|depth| depth.replace(depth.get() + 1)) == 0;
    let _inside = Inside;
    if outermost && DEFAULT_UNUSED.with(|unused| unused.replace(false)) {
        return work();
    }
    match ReadyContexts::take() {
        Some(context) => z3::with_z3_context(&context, work),
        None => z3::with_z3_config(&z3::Config::new(), work),
    }
}

/// Fresh z3 contexts, made one ahead of need on a thread of their own, so that
/// [`in_fresh_context`] does not wait while z3 makes one (its term tables and theory
/// plugins: milliseconds, most of them page faults on new memory). A context made
/// there is as fresh as one made where it is used: nothing has touched it, and z3 may
/// use a context on any thread, one at a time. When none is ready (the first call, or
/// calls faster than the maker) the caller makes its own, as before, and the answers
/// are the same either way (`contexts_made_ahead_answer_as_new_ones`).
struct ReadyContexts;

/// A context nobody else holds, on its way from the maker to its user.
struct MadeContext(z3_sys::Z3_context);

// Safety: the context is used by one thread at a time: made on the maker's thread,
// then handed over, never touched there again.
unsafe impl Send for MadeContext {}

impl ReadyContexts {
    /// The channel from the maker, started on first use; `None` when no thread could
    /// be started.
    fn channel() -> Option<&'static Mutex<std::sync::mpsc::Receiver<MadeContext>>> {
        static READY: std::sync::OnceLock<Option<Mutex<std::sync::mpsc::Receiver<MadeContext>>>> =
            std::sync::OnceLock::new();
        READY
            .get_or_init(|| {
                // One context waits; the maker makes the next as soon as it is taken.
                let (sender, receiver) = std::sync::mpsc::sync_channel::<MadeContext>(1);
                std::thread::Builder::new()
                    .name("psg-z3-contexts".to_string())
                    .spawn(move || loop {
                        let Some(context) = make_context() else { return };
                        if let Err(unsent) = sender.send(context) {
                            // Nobody will take it: the process is ending.
                            unsafe { z3_sys::Z3_del_context(unsent.0 .0) };
                            return;
                        }
                    })
                    .ok()
                    .map(|_| Mutex::new(receiver))
            })
            .as_ref()
    }

    /// A fresh context if one is ready now.
    fn take() -> Option<z3::Context> {
        let receiver = Self::channel()?.lock().unwrap_or_else(PoisonError::into_inner);
        let made = receiver.try_recv().ok()?;
        // Safety: the maker made it with `Z3_mk_context_rc` and let go of it; the
        // `Context` now owns it and deletes it when its last term is dropped.
        Some(unsafe { z3::Context::from_raw(made.0) })
    }
}

/// A context as the z3 crate makes one (`Context::new`): reference-counted, the default
/// configuration, no error handler (errors are read where they happen).
fn make_context() -> Option<MadeContext> {
    unsafe {
        let config = z3_sys::Z3_mk_config()?;
        let context = z3_sys::Z3_mk_context_rc(config);
        z3_sys::Z3_del_config(config);
        let context = context?;
        z3_sys::Z3_set_error_handler(context, None);
        Some(MadeContext(context))
    }
}

/// Debug builds: z3 work outside [`in_fresh_context`] would run in the thread's default
/// context, whose history then depends on what ran before (and which
/// [`in_fresh_context`] would take for fresh).
fn debug_assert_in_fresh_context() {
    debug_assert!(
        FRESH_DEPTH.with(Cell::get) > 0,
        "z3 work outside smt::in_fresh_context: its answers would depend on what ran before on this thread"
    );
}

/// The reason of every unknown answer after an interrupt.
pub const INTERRUPTED: &str = "interrupted";

/// What the watcher and the working thread share about one [`interruptible`] run.
#[derive(Default)]
struct Interrupts {
    /// While the working thread is inside a z3 call that may be stopped (a check or a
    /// tactic), the context the call runs in. The engine gives every iteration (and
    /// phase) a fresh context, so it is looked up at each call.
    running: Option<Running>,
    /// An interrupt was asked for; it stays until the run ends.
    requested: bool,
    /// When the call in progress must stop (see [`stoppable_until`]), and whether the
    /// watcher stopped it for that; both are for that one call only.
    deadline: Option<Instant>,
    overdue: bool,
}

/// The context of a z3 call in progress, as the z3 crate's handle for interrupting
/// from another thread, with its borrow of the context widened to `'static`.
struct Running(z3::ContextHandle<'static>);

impl Running {
    /// # Safety
    ///
    /// The value must be dropped before `context` is dropped or moved; [`stoppable`]
    /// keeps the context in place for the whole call and takes the value out of
    /// [`Interrupts`] (under the lock the watcher interrupts under) before it lets the
    /// context go.
    unsafe fn new(context: &z3::Context) -> Running {
        // SAFETY: only the lifetime changes; the caller keeps the context alive.
        Running(unsafe { std::mem::transmute::<z3::ContextHandle<'_>, z3::ContextHandle<'static>>(context.handle()) })
    }
}

type Shared = Arc<Mutex<Interrupts>>;

thread_local! {
    /// The interrupt state of the [`interruptible`] run on this thread, if any.
    static RUN: RefCell<Option<Shared>> = const { RefCell::new(None) };
}

fn lock(shared: &Shared) -> std::sync::MutexGuard<'_, Interrupts> {
    shared.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Stops, from another thread, the z3 calls of the work an [`interruptible`] run does.
#[derive(Clone)]
pub struct InterruptHandle {
    shared: Shared,
}

impl InterruptHandle {
    /// Asks the work to stop: the z3 call in progress, if it may be stopped, is
    /// interrupted, and every later check answers unknown. z3 is only interrupted while
    /// the working thread is inside such a call, and under the lock the working thread
    /// takes to leave it: an interrupt outside one would stay pending in z3's context
    /// and make the next `simplify` fail, which the z3 crate turns into a panic. Call it
    /// again while the work runs: z3 drops an interrupt that arrives just before it
    /// starts a check.
    pub fn interrupt(&self) {
        let mut state = lock(&self.shared);
        state.requested = true;
        if let Some(running) = &state.running {
            running.0.interrupt();
        }
    }

    /// Stops the call in progress when it has run past its deadline, without
    /// interrupting the run: the caller reports the time limit, and later calls work.
    fn interrupt_if_overdue(&self) {
        let mut state = lock(&self.shared);
        if state.deadline.is_some_and(|deadline| Instant::now() >= deadline) {
            if let Some(running) = &state.running {
                running.0.interrupt();
                state.overdue = true;
            }
        }
    }
}

/// How often the watcher looks at the flag.
const WATCH_INTERVAL: Duration = Duration::from_millis(20);

/// Runs `work` on this thread while a watcher thread polls `stop`; once `stop` is set,
/// the watcher interrupts the z3 call in progress (again at every poll, until the work
/// returns) and every later check of the work answers unknown with reason
/// [`INTERRUPTED`]. Returns what the work returned and whether it was interrupted. The
/// work should look at [`interrupted`] before it trusts an unknown answer, or any
/// answer once it has seen one. z3 is left ready for the next command; `stop` is not
/// reset. A run inside another one shares its state: either flag stops both. Only this
/// thread's calls are stopped, never those of other threads.
pub fn interruptible<T>(stop: &AtomicBool, work: impl FnOnce() -> T) -> (T, bool) {
    let shared: Shared = RUN.with(|run| run.borrow().clone()).unwrap_or_default();
    let handle = InterruptHandle { shared: shared.clone() };
    /// Puts back the run this one is inside, if any, also when the work panics.
    struct Restore(Option<Shared>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let outer = self.0.take();
            RUN.with(|run| run.replace(outer));
        }
    }
    let _restore = Restore(RUN.with(|run| run.replace(Some(shared.clone()))));
    let done = AtomicBool::new(false);
    let result = std::thread::scope(|scope| {
        let watcher = scope.spawn(|| {
            while !done.load(Ordering::SeqCst) {
                if stop.load(Ordering::SeqCst) {
                    handle.interrupt();
                } else {
                    handle.interrupt_if_overdue();
                }
                std::thread::park_timeout(WATCH_INTERVAL);
            }
        });
        // Set on every way out of the work, a panic included, or the scope would wait
        // for the watcher forever.
        struct Done<'a>(&'a AtomicBool, &'a std::thread::Thread);
        impl Drop for Done<'_> {
            fn drop(&mut self) {
                self.0.store(true, Ordering::SeqCst);
                self.1.unpark();
            }
        }
        let _done = Done(&done, watcher.thread());
        work()
    });
    let interrupted = lock(&shared).requested;
    (result, interrupted)
}

/// The handle of the [`interruptible`] run on this thread, for another thread to stop
/// it directly (the run's flag does the same); `None` outside a run. Once the run has
/// ended, interrupting through the handle does nothing.
pub fn interrupt_handle() -> Option<InterruptHandle> {
    RUN.with(|run| run.borrow().clone()).map(|shared| InterruptHandle { shared })
}

/// Records that the [`interruptible`] work on this thread was stopped by a Ctrl-C that
/// z3 caught itself (where its `ctrl_c` switch is not off).
fn note_canceled() {
    RUN.with(|run| {
        if let Some(shared) = run.borrow().as_ref() {
            lock(shared).requested = true;
        }
    });
}

/// The release of the Z3 library psg runs with (the one loaded, which need not be the one
/// it was built against): `(major, minor, build)`, as `Z3_get_version` reports it.
pub fn z3_version() -> (u32, u32, u32) {
    // z3's `Version` keeps its numbers private; its full version reads "Z3 4.15.4.0".
    let full = z3::full_version();
    let mut numbers =
        full.trim_start_matches(|c: char| !c.is_ascii_digit()).split('.').map(|part| part.parse().unwrap_or(0));
    (numbers.next().unwrap_or(0), numbers.next().unwrap_or(0), numbers.next().unwrap_or(0))
}

/// Whether the [`interruptible`] work running on this thread has been interrupted.
pub fn interrupted() -> bool {
    RUN.with(|run| run.borrow().as_ref().is_some_and(|shared| lock(shared).requested))
}

thread_local! {
    /// The deadline of the work on this thread ([`until`]), if any.
    static DEADLINE: Cell<Option<Instant>> = const { Cell::new(None) };
}

/// Runs `work` with `deadline` (or an enclosing [`until`]'s, if earlier) for every z3
/// call it makes on this thread: a check is stopped there (by the watcher of the
/// [`interruptible`] run, or by z3's own limit outside one), and answers unknown with
/// reason `timeout`, without a call, once it has passed. A per-call limit ("each check
/// gets the time left") let a loop of calls run one limit per call: a projection of
/// 20,000 cubes ran 87 s under `--timeout 2`.
pub fn until<T>(deadline: Option<Instant>, work: impl FnOnce() -> T) -> T {
    /// Puts back the enclosing deadline, also when the work panics.
    struct Restore(Option<Instant>);
    impl Drop for Restore {
        fn drop(&mut self) {
            DEADLINE.with(|cell| cell.set(self.0));
        }
    }
    let outer = DEADLINE.with(Cell::get);
    let _restore = Restore(outer);
    DEADLINE.with(|cell| cell.set(earlier(outer, deadline)));
    work()
}

/// The deadline of the work on this thread ([`until`]), for work that hands part of
/// itself to other threads (which then call [`until`] with it).
pub fn deadline() -> Option<Instant> {
    DEADLINE.with(Cell::get)
}

/// How close to a deadline an unknown answer counts as the deadline's: z3's timer, set
/// to the time left in whole milliseconds, can fire a little before psg's clock reaches
/// the deadline, and such an answer is the time limit, not a property of the game.
pub const TIMER_SLACK: Duration = Duration::from_millis(100);

/// Whether an unknown answer given now is `deadline`'s: it has passed, or is within
/// [`TIMER_SLACK`].
pub fn unknown_is_the_deadline(deadline: Option<Instant>) -> bool {
    deadline.is_some_and(|deadline| Instant::now() + TIMER_SLACK >= deadline)
}

/// Whether the deadline of the work on this thread ([`until`]) has passed.
pub fn past_deadline() -> bool {
    deadline().is_some_and(|deadline| Instant::now() >= deadline)
}

/// The earlier of two optional instants (`None` is never).
fn earlier(a: Option<Instant>, b: Option<Instant>) -> Option<Instant> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, None) => a,
        (None, b) => b,
    }
}

/// The time left until the deadline of [`until`] and a call's own limit, whichever
/// comes first (`None`: no limit).
fn limit_with_deadline(limit: Option<Duration>) -> Option<Duration> {
    let left = deadline().map(|deadline| deadline.saturating_duration_since(Instant::now()));
    match (limit, left) {
        (Some(limit), Some(left)) => Some(limit.min(left)),
        (limit, None) => limit,
        (None, left) => left,
    }
}

/// Runs one z3 call that an interrupt may stop; `None`, without the call, when the
/// work was interrupted already.
fn stoppable<T>(call: impl FnOnce() -> T) -> Option<T> {
    stoppable_until(None, call).map(|(result, _)| result)
}

/// [`stoppable`], and the watcher of the [`interruptible`] run also stops the call once
/// `deadline` has passed (for tactics, which have no reliable time limit of their own
/// in z3 4.8: `try_for` cancels `ctx-solver-simplify` at once). With the result, whether
/// it was stopped for the deadline. Outside a run there is no watcher, and no deadline.
fn stoppable_until<T>(deadline: Option<Instant>, call: impl FnOnce() -> T) -> Option<(T, bool)> {
    let Some(shared) = RUN.with(|run| run.borrow().clone()) else {
        return Some((call(), false));
    };
    if lock(&shared).requested {
        return None;
    }
    /// Leaves the call on every way out of it. It owns the call's context, which the
    /// handle in [`Interrupts::running`] borrows: `drop` takes the handle out before
    /// the fields, the context among them, are dropped.
    struct Leave {
        shared: Shared,
        context: z3::Context,
    }
    impl Drop for Leave {
        fn drop(&mut self) {
            let requested = {
                let mut state = lock(&self.shared);
                state.running = None;
                state.deadline = None;
                state.requested || std::mem::take(&mut state.overdue)
            };
            // An interrupt that reached z3 may still be pending in its context (it is
            // after a tactic): a check clears it, so that `simplify` and the tactics
            // work again.
            if requested && !std::thread::panicking() {
                let _ = Solver::new().check();
            }
        }
    }
    let leave = Leave { shared, context: z3::Context::thread_local() };
    // SAFETY: `leave` is not moved again, and it takes the handle out before it drops
    // the context. (An interrupt asked for since the look above reaches the call at the
    // watcher's next poll.)
    {
        let mut state = lock(&leave.shared);
        state.running = Some(unsafe { Running::new(&leave.context) });
        state.deadline = deadline;
        state.overdue = false;
    }
    let result = call();
    let overdue = lock(&leave.shared).overdue;
    Some((result, overdue))
}

/// A Boolean term of the solver: an encoded formula, a turn, a predicate's name, or a
/// combination of them. Like every z3 object it belongs to the z3 context of the thread
/// (and [`in_fresh_context`] run) that made it.
#[derive(Clone, Debug)]
pub struct SmtFormula(Bool);

impl SmtFormula {
    /// `true` or `false`.
    pub fn constant(value: bool) -> Self {
        debug_assert_in_fresh_context();
        SmtFormula(Bool::from_bool(value))
    }

    /// The Boolean constant called `name`: the same term for the same name, so that a
    /// name defined once in a solver (`name ⇔ formula`) stands for its definition there.
    pub fn named(name: &str) -> Self {
        debug_assert_in_fresh_context();
        SmtFormula(Bool::new_const(name))
    }

    pub fn and(parts: &[SmtFormula]) -> Self {
        SmtFormula(Bool::and(&raw(parts)))
    }

    pub fn or(parts: &[SmtFormula]) -> Self {
        SmtFormula(Bool::or(&raw(parts)))
    }

    pub fn not(&self) -> Self {
        SmtFormula(self.0.not())
    }

    pub fn iff(&self, other: &SmtFormula) -> Self {
        SmtFormula(self.0.iff(&other.0))
    }

    /// z3's rewriting without a solver (constant propagation, flattening, normal forms
    /// of arithmetic atoms): cheap, and it makes the atoms [`Encoder::atoms`] reads
    /// back simpler.
    pub fn simplify(&self) -> Self {
        SmtFormula(self.0.simplify())
    }
}

impl std::fmt::Display for SmtFormula {
    /// z3's SMT-LIB printing.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

/// The z3 terms of some formulas, for z3's functions over lists of terms.
fn raw(formulas: &[SmtFormula]) -> Vec<Bool> {
    formulas.iter().map(|formula| formula.0.clone()).collect()
}

/// A copy of a state variable (or of the turn) as a solver constant: what [`project`]
/// and [`eliminate`] quantify over.
#[derive(Clone, Debug)]
pub struct SmtVariable(Dynamic);

/// A model of the last satisfiable check of a solver, read through
/// [`Encoder::value`], [`Encoder::state`] and [`Encoder::truth`].
#[derive(Debug)]
pub struct SmtModel(z3::Model);

/// A value read from a model.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum ModelValue {
    Bool(bool),
    Num(Rational),
    Enum(usize),
}

/// Encodes IR formulas of one game over variable copies.
pub struct Encoder<'g> {
    pub game: &'g Game,
    vars: BTreeMap<(VarId, CopyId), Dynamic>,
    turns: BTreeMap<CopyId, Bool>,
}

impl<'g> Encoder<'g> {
    pub fn new(game: &'g Game) -> Self {
        debug_assert_in_fresh_context();
        Encoder { game, vars: BTreeMap::new(), turns: BTreeMap::new() }
    }

    /// The name of copy `copy` of a variable, as z3 sees it.
    pub fn name(&self, var: VarId, copy: CopyId) -> String {
        format!("{}#{copy}", self.game.var(var).name)
    }

    /// Copy `copy` of `var`.
    fn var(&mut self, var: VarId, copy: CopyId) -> Dynamic {
        if let Some(existing) = self.vars.get(&(var, copy)) {
            return existing.clone();
        }
        let name = self.name(var, copy);
        let value: Dynamic = match self.game.var(var).sort {
            Sort::Bool => Bool::new_const(name).into(),
            Sort::Int | Sort::Enum(_) => Int::new_const(name).into(),
            Sort::Real => Real::new_const(name).into(),
        };
        self.vars.insert((var, copy), value.clone());
        value
    }

    /// `turn#copy`: true on the system's turn.
    pub fn turn(&mut self, copy: CopyId) -> SmtFormula {
        SmtFormula(self.turn_constant(copy))
    }

    fn turn_constant(&mut self, copy: CopyId) -> Bool {
        self.turns.entry(copy).or_insert_with(|| Bool::new_const(format!("turn#{copy}"))).clone()
    }

    /// Copy `copy` of every state variable, in declaration order (the turn not among
    /// them).
    pub fn variables(&mut self, copy: CopyId) -> Vec<SmtVariable> {
        (0..self.game.variables.len()).map(|index| SmtVariable(self.var(VarId(index), copy))).collect()
    }

    /// Copy `a` of `var` equals copy `b`: what ties a trace's copy of an observable
    /// variable to the copy its traces share.
    pub fn equal_copies(&mut self, var: VarId, a: CopyId, b: CopyId) -> SmtFormula {
        let a = self.var(var, a);
        let b = self.var(var, b);
        SmtFormula(a.eq(b))
    }

    /// `turn#a` equals `turn#b`.
    pub fn equal_turns(&mut self, a: CopyId, b: CopyId) -> SmtFormula {
        let a = self.turn_constant(a);
        let b = self.turn_constant(b);
        SmtFormula(a.eq(b))
    }

    /// What `formula` (over copy `copy`) says of the state a system move with `letter`
    /// leads to from copy `copy`: the letter's outputs replaced by its values, the
    /// inputs it updates by their new values (terms over copy `copy`), the turn by the
    /// environment's. A system move is deterministic, so the precondition Pre₁ needs
    /// this substitution (and the guard), no quantifier elimination. `None` when z3
    /// gives back no formula.
    pub fn after_system_move(&mut self, formula: &SmtFormula, letter: usize, copy: CopyId) -> Option<SmtFormula> {
        let mut from: Vec<Dynamic> = Vec::new();
        let mut to: Vec<Dynamic> = Vec::new();
        let game = self.game;
        for update in game.updates_of(letter) {
            from.push(self.var(update.var, copy));
            to.push(match (&update.value, game.var(update.var).sort) {
                (crate::ir::UpdateValue::Bool(value), _) => self.encode(value, copy, copy).into(),
                (crate::ir::UpdateValue::Num(value), Sort::Int) => self.int_term(value, copy, copy).into(),
                (crate::ir::UpdateValue::Num(value), _) => self.real_term(value, copy, copy).into(),
                (crate::ir::UpdateValue::Enum(value), _) => self.enum_term(value, copy, copy).into(),
            });
        }
        for &(var, value) in &self.game.alphabet[letter].values {
            from.push(self.var(var, copy));
            to.push(Int::from_u64(value as u64).into());
        }
        from.push(self.turn_constant(copy).into());
        to.push(Bool::from_bool(false).into());
        let pairs: Vec<(&Dynamic, &Dynamic)> = from.iter().zip(&to).collect();
        Dynamic::from(formula.0.clone()).substitute(&pairs).as_bool().map(SmtFormula)
    }

    /// `formula` (over copy `current`) as a condition on the state an environment move
    /// leads to: over copy `next` of every variable, with the turn the system's. The
    /// environment may change every input, so the precondition Pre₂ conjoins this with
    /// the transition and projects copy `next` away. `None` when z3 gives back no
    /// formula.
    pub fn after_environment_move(
        &mut self,
        formula: &SmtFormula,
        current: CopyId,
        next: CopyId,
    ) -> Option<SmtFormula> {
        let mut from: Vec<Dynamic> = Vec::new();
        let mut to: Vec<Dynamic> = Vec::new();
        for index in 0..self.game.variables.len() {
            from.push(self.var(VarId(index), current));
            to.push(self.var(VarId(index), next));
        }
        from.push(self.turn_constant(current).into());
        to.push(Bool::from_bool(true).into());
        let pairs: Vec<(&Dynamic, &Dynamic)> = from.iter().zip(&to).collect();
        Dynamic::from(formula.0.clone()).substitute(&pairs).as_bool().map(SmtFormula)
    }

    /// The domain of every enum variable and the range of every bounded int and real,
    /// for one copy: true in every state.
    pub fn domain(&mut self, copy: CopyId) -> SmtFormula {
        let mut parts = Vec::new();
        for (index, variable) in self.game.variables.iter().enumerate() {
            let var = VarId(index);
            let bounds = match (&variable.sort, &variable.range) {
                (Sort::Enum(id), _) => {
                    Some((BigInt::from(0), BigInt::from(self.game.enums[id.0].values.len().saturating_sub(1))))
                }
                (Sort::Real, Some((lo, hi))) => {
                    if let Some(value) = self.var(var, copy).as_real() {
                        parts.push(value.ge(real_constant(lo)));
                        parts.push(value.le(real_constant(hi)));
                    }
                    None
                }
                (_, Some((lo, hi))) => Some((lo.ceil(), hi.floor())),
                _ => None,
            };
            if let Some((lo, hi)) = bounds {
                if let Some(value) = self.var(var, copy).as_int() {
                    parts.push(value.ge(Int::from_big_int(&lo)));
                    parts.push(value.le(Int::from_big_int(&hi)));
                }
            }
        }
        SmtFormula(Bool::and(&parts))
    }

    /// Encodes `formula`, reading `Time::Current` from copy `current` and
    /// `Time::Next` from copy `next`.
    pub fn formula(&mut self, formula: &Formula, current: CopyId, next: CopyId) -> SmtFormula {
        SmtFormula(self.encode(formula, current, next))
    }

    fn encode(&mut self, formula: &Formula, current: CopyId, next: CopyId) -> Bool {
        match formula {
            Formula::Const(value) => Bool::from_bool(*value),
            Formula::BoolVar(var, time) => {
                let copy = pick(*time, current, next);
                self.var(*var, copy).as_bool().unwrap_or_else(|| Bool::from_bool(false))
            }
            Formula::Turn(player) => {
                let turn = self.turn_constant(current);
                match player {
                    Player::System => turn,
                    Player::Environment => turn.not(),
                }
            }
            Formula::Not(inner) => self.encode(inner, current, next).not(),
            Formula::And(parts) => {
                let parts: Vec<Bool> = parts.iter().map(|part| self.encode(part, current, next)).collect();
                Bool::and(&parts)
            }
            Formula::Or(parts) => {
                let parts: Vec<Bool> = parts.iter().map(|part| self.encode(part, current, next)).collect();
                Bool::or(&parts)
            }
            Formula::Implies(a, b) => self.encode(a, current, next).implies(self.encode(b, current, next)),
            Formula::Iff(a, b) => self.encode(a, current, next).eq(self.encode(b, current, next)),
            Formula::Ite(c, a, b) => {
                let c = self.encode(c, current, next);
                let a = self.encode(a, current, next);
                let b = self.encode(b, current, next);
                c.ite(&a, &b)
            }
            Formula::EnumEq(a, b) => {
                let a = self.enum_term(a, current, next);
                let b = self.enum_term(b, current, next);
                a.eq(b)
            }
            Formula::Compare(op, a, b) => {
                let integral = self.is_integral(a) && self.is_integral(b);
                if integral {
                    let a = self.int_term(a, current, next);
                    let b = self.int_term(b, current, next);
                    compare(*op, &a, &b, |x, y| x.lt(y), |x, y| x.le(y))
                } else {
                    let a = self.real_term(a, current, next);
                    let b = self.real_term(b, current, next);
                    compare(*op, &a, &b, |x, y| x.lt(y), |x, y| x.le(y))
                }
            }
        }
    }

    fn enum_term(&mut self, term: &EnumTerm, current: CopyId, next: CopyId) -> Int {
        match term {
            EnumTerm::Value(_, index) => Int::from_u64(*index as u64),
            EnumTerm::Var(var, time) => {
                self.var(*var, pick(*time, current, next)).as_int().unwrap_or_else(|| Int::from_i64(0))
            }
            EnumTerm::Ite(c, a, b) => {
                let c = self.encode(c, current, next);
                let a = self.enum_term(a, current, next);
                let b = self.enum_term(b, current, next);
                c.ite(&a, &b)
            }
        }
    }

    /// Whether a term has only integer variables and integer constants.
    fn is_integral(&self, term: &Term) -> bool {
        match term {
            Term::Const(value) => value.is_integer(),
            Term::Var(var, _) => matches!(self.game.var(*var).sort, Sort::Int),
            Term::Add(parts) => parts.iter().all(|part| self.is_integral(part)),
            Term::Scale(factor, inner) => factor.is_integer() && self.is_integral(inner),
            Term::Ite(_, a, b) => self.is_integral(a) && self.is_integral(b),
        }
    }

    fn int_term(&mut self, term: &Term, current: CopyId, next: CopyId) -> Int {
        match term {
            Term::Const(value) => int_constant(value),
            Term::Var(var, time) => {
                self.var(*var, pick(*time, current, next)).as_int().unwrap_or_else(|| Int::from_i64(0))
            }
            Term::Add(parts) => {
                let parts: Vec<Int> = parts.iter().map(|part| self.int_term(part, current, next)).collect();
                Int::add(&parts)
            }
            Term::Scale(factor, inner) => {
                let factor = int_constant(factor);
                Int::mul(&[factor, self.int_term(inner, current, next)])
            }
            Term::Ite(c, a, b) => {
                let c = self.encode(c, current, next);
                let a = self.int_term(a, current, next);
                let b = self.int_term(b, current, next);
                c.ite(&a, &b)
            }
        }
    }

    fn real_term(&mut self, term: &Term, current: CopyId, next: CopyId) -> Real {
        match term {
            Term::Const(value) => real_constant(value),
            Term::Var(var, time) => {
                let value = self.var(*var, pick(*time, current, next));
                match (value.as_real(), value.as_int()) {
                    (Some(real), _) => real,
                    (None, Some(int)) => int.to_real(),
                    _ => real_constant(&Rational::zero()),
                }
            }
            Term::Add(parts) => {
                let parts: Vec<Real> = parts.iter().map(|part| self.real_term(part, current, next)).collect();
                Real::add(&parts)
            }
            Term::Scale(factor, inner) => Real::mul(&[real_constant(factor), self.real_term(inner, current, next)]),
            Term::Ite(c, a, b) => {
                let c = self.encode(c, current, next);
                let a = self.real_term(a, current, next);
                let b = self.real_term(b, current, next);
                c.ite(&a, &b)
            }
        }
    }

    /// Every copy of a variable created so far, for quantifier elimination.
    pub fn copies_of(&self, copies: &BTreeSet<CopyId>) -> Vec<SmtVariable> {
        let mut out: Vec<SmtVariable> = self
            .vars
            .iter()
            .filter(|((_, copy), _)| copies.contains(copy))
            .map(|(_, value)| SmtVariable(value.clone()))
            .collect();
        out.extend(
            self.turns
                .iter()
                .filter(|(copy, _)| copies.contains(copy))
                .map(|(_, turn)| SmtVariable(Dynamic::from(turn.clone()))),
        );
        out
    }

    /// The value of copy `copy` of `var` in a model (completed with defaults).
    pub fn value(&mut self, model: &SmtModel, var: VarId, copy: CopyId) -> ModelValue {
        let model = &model.0;
        let value = self.var(var, copy);
        match self.game.var(var).sort {
            Sort::Bool => ModelValue::Bool(
                value.as_bool().and_then(|b| model.eval(&b, true)).and_then(|b| b.as_bool()).unwrap_or(false),
            ),
            Sort::Enum(_) => ModelValue::Enum(
                value
                    .as_int()
                    .and_then(|i| model.eval(&i, true))
                    .and_then(|i| i.as_u64())
                    .and_then(|i| usize::try_from(i).ok())
                    .unwrap_or(0),
            ),
            Sort::Int => ModelValue::Num(
                value
                    .as_int()
                    .and_then(|i| model.eval(&i, true))
                    .and_then(|i| numeral_value(&Dynamic::from(i)))
                    .unwrap_or_else(Rational::zero),
            ),
            Sort::Real => ModelValue::Num(
                value
                    .as_real()
                    .and_then(|r| model.eval(&r, true))
                    .and_then(|r| numeral_value(&Dynamic::from(r)))
                    .unwrap_or_else(Rational::zero),
            ),
        }
    }

    /// Copy `copy` of every variable in a model, as values the IR evaluator reads.
    pub fn state(&mut self, model: &SmtModel, copy: CopyId) -> Vec<crate::ir::eval::Value> {
        use crate::ir::eval::Value;
        (0..self.game.variables.len())
            .map(|index| match self.value(model, VarId(index), copy) {
                ModelValue::Bool(value) => Value::Bool(value),
                ModelValue::Num(value) => Value::Num(value),
                ModelValue::Enum(value) => Value::Enum(value),
            })
            .collect()
    }

    /// The truth of a Boolean in a model (completed).
    pub fn truth(model: &SmtModel, formula: &SmtFormula) -> bool {
        model.0.eval(&formula.0, true).and_then(|b| b.as_bool()).unwrap_or(false)
    }

    /// Reads a quantifier-free z3 formula over copies back into IR atoms: each atom
    /// with the copy of every variable in it. Atoms psg cannot represent (`mod`,
    /// non-linear terms) are returned in `unsupported` as text.
    pub fn atoms(&self, formula: &SmtFormula) -> DecodedAtoms {
        let mut out = DecodedAtoms::default();
        let names = self.name_table();
        collect_atoms(&Dynamic::from(formula.0.clone()), &names, &mut out);
        out
    }

    fn name_table(&self) -> BTreeMap<String, NameRef> {
        let mut names = BTreeMap::new();
        for ((var, copy), value) in &self.vars {
            names.insert(constant_name(value).unwrap_or_default(), NameRef::Var(*var, *copy));
        }
        for (copy, turn) in &self.turns {
            names.insert(constant_name(&Dynamic::from(turn.clone())).unwrap_or_default(), NameRef::Turn(*copy));
        }
        names
    }
}

fn pick(time: Time, current: CopyId, next: CopyId) -> CopyId {
    match time {
        Time::Current => current,
        Time::Next => next,
    }
}

fn compare<T>(op: crate::ir::Comparison, a: &T, b: &T, lt: impl Fn(&T, &T) -> Bool, le: impl Fn(&T, &T) -> Bool) -> Bool
where
    T: Ast + Clone,
{
    use crate::ir::Comparison;
    match op {
        Comparison::Eq => a.eq(b.clone()),
        Comparison::Ne => a.eq(b.clone()).not(),
        Comparison::Lt => lt(a, b),
        Comparison::Le => le(a, b),
        Comparison::Gt => lt(b, a),
        Comparison::Ge => le(b, a),
    }
}

/// A rational constant: from machine integers where both parts fit 32 bits (z3's
/// `Z3_mk_real` takes C ints, and `Real::from_rational` truncates to them), from
/// strings beyond. Printing every constant was 4% of a fixpoint's instructions.
fn real_constant(value: &Rational) -> Real {
    if let Some((numer, denom)) = value.small_parts() {
        if i32::try_from(numer).is_ok() && i32::try_from(denom).is_ok() {
            return Real::from_rational(numer, denom);
        }
    }
    Real::from_rational_str(&value.numer().to_string(), &value.denom().to_string())
        .unwrap_or_else(|| Real::from_rational(0, 1))
}

/// An integer constant (a rational that is an integer): from a machine integer where
/// it fits 64 bits, from its digits beyond.
fn int_constant(value: &Rational) -> Int {
    match value.small_parts() {
        Some((numer, 1)) => Int::from_i64(numer),
        _ => Int::from_big_int(&value.to_integer().unwrap_or_default()),
    }
}

/// Parses z3's printing of a numeral: `3`, `(- 3)`, `(/ 3.0 2.0)`, `(- (/ 3.0 2.0))`, `1.5`.
/// The declared name of an uninterpreted constant (`x#0`); `None` for any other term.
/// Read from the declaration, not printed: z3 builds a pretty-printer for every
/// `to_string`, which was a fifth of a fixpoint round's time.
pub(crate) fn constant_name(ast: &Dynamic) -> Option<String> {
    let decl = ast.safe_decl().ok()?;
    (decl.kind() == DeclKind::UNINTERPRETED && decl.arity() == 0).then(|| decl.name())
}

/// The value of a numeral (an integer or rational constant, as z3's models give them);
/// `None` for any other term. Numerals that fit 64 bits are read directly, larger ones
/// from their text.
pub(crate) fn numeral_value(ast: &Dynamic) -> Option<Rational> {
    let small = match ast.sort_kind() {
        z3::SortKind::Real => ast.as_real().and_then(|real| real.as_rational()),
        z3::SortKind::Int => ast.as_int().and_then(|int| int.as_i64()).map(|value| (value, 1)),
        _ => return None,
    };
    match small {
        Some((numerator, denominator)) => Rational::from_i64(numerator).div(&Rational::from_i64(denominator)),
        None if ast.is_const() => parse_numeral(&ast.to_string()),
        None => None,
    }
}

pub fn parse_numeral(text: &str) -> Option<Rational> {
    let text = text.trim();
    if let Some(inner) = text.strip_prefix("(-").and_then(|rest| rest.strip_suffix(')')) {
        return parse_numeral(inner).map(|value| value.neg());
    }
    if let Some(inner) = text.strip_prefix("(/").and_then(|rest| rest.strip_suffix(')')) {
        let mut parts = inner.split_whitespace();
        let numer = parse_numeral(parts.next()?)?;
        let denom = parse_numeral(parts.next()?)?;
        return numer.div(&denom);
    }
    let text = text.strip_suffix(".0").unwrap_or(text);
    text.parse().ok()
}

/// The result of reading z3 atoms back.
#[derive(Debug, Default)]
pub struct DecodedAtoms {
    pub atoms: Vec<CopiedAtom>,
    pub unsupported: Vec<String>,
}

/// An atom over variable copies: a linear comparison `Σ c·x#copy + k ⋈ 0`, a Boolean
/// variable, a turn, or an enum variable compared with constants.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CopiedAtom {
    Linear { coefficients: Vec<(VarId, CopyId, Rational)>, constant: Rational, relation: crate::ir::linear::Relation },
    BoolVar(VarId, CopyId),
    Turn(CopyId),
}

#[derive(Debug, Clone, Copy)]
enum NameRef {
    Var(VarId, CopyId),
    Turn(CopyId),
}

fn children(ast: &Dynamic) -> Vec<Dynamic> {
    ast.children()
}

fn collect_atoms(ast: &Dynamic, names: &BTreeMap<String, NameRef>, out: &mut DecodedAtoms) {
    use crate::ir::linear::Relation;
    let Ok(decl) = ast.safe_decl() else {
        return;
    };
    let kind = decl.kind();
    let args = children(ast);
    match kind {
        DeclKind::TRUE | DeclKind::FALSE => {}
        DeclKind::AND | DeclKind::OR | DeclKind::NOT | DeclKind::IMPLIES | DeclKind::XOR | DeclKind::IFF => {
            args.iter().for_each(|arg| collect_atoms(arg, names, out));
        }
        DeclKind::ITE => {
            if ast.as_bool().is_some() {
                args.iter().for_each(|arg| collect_atoms(arg, names, out));
            } else {
                out.unsupported.push(ast.to_string());
            }
        }
        DeclKind::UNINTERPRETED => match constant_name(ast).and_then(|name| names.get(&name)) {
            Some(NameRef::Var(var, copy)) => out.atoms.push(CopiedAtom::BoolVar(*var, *copy)),
            Some(NameRef::Turn(copy)) => out.atoms.push(CopiedAtom::Turn(*copy)),
            None => out.unsupported.push(ast.to_string()),
        },
        DeclKind::EQ | DeclKind::LE | DeclKind::GE | DeclKind::LT | DeclKind::GT | DeclKind::DISTINCT
            if args.len() == 2 =>
        {
            if args[0].as_bool().is_some() {
                args.iter().for_each(|arg| collect_atoms(arg, names, out));
                return;
            }
            let (Some(a), Some(b)) = (linear(&args[0], names), linear(&args[1], names)) else {
                out.unsupported.push(ast.to_string());
                return;
            };
            // a ⋈ b as (a - b) ⋈ 0, or (b - a) for > and >=.
            let (lhs, rhs, relation) = match kind {
                DeclKind::LE => (a, b, Relation::Le),
                DeclKind::LT => (a, b, Relation::Lt),
                DeclKind::GE => (b, a, Relation::Le),
                DeclKind::GT => (b, a, Relation::Lt),
                _ => (a, b, Relation::Eq),
            };
            let mut coefficients = lhs.0;
            for (key, value) in rhs.0 {
                let entry = coefficients.entry(key).or_insert_with(Rational::zero);
                *entry = entry.sub(&value);
            }
            coefficients.retain(|_, value| !value.is_zero());
            let constant = lhs.1.sub(&rhs.1);
            if coefficients.is_empty() {
                return;
            }
            out.atoms.push(CopiedAtom::Linear {
                coefficients: coefficients.into_iter().map(|((var, copy), value)| (var, copy, value)).collect(),
                constant,
                relation,
            });
        }
        _ => out.unsupported.push(ast.to_string()),
    }
}

type Linear = (BTreeMap<(VarId, CopyId), Rational>, Rational);

fn linear(ast: &Dynamic, names: &BTreeMap<String, NameRef>) -> Option<Linear> {
    let decl = ast.safe_decl().ok()?;
    let args = children(ast);
    match decl.kind() {
        DeclKind::ANUM => Some((BTreeMap::new(), numeral_value(ast)?)),
        DeclKind::UNINTERPRETED if args.is_empty() => match names.get(&constant_name(ast)?)? {
            NameRef::Var(var, copy) => Some((BTreeMap::from([((*var, *copy), Rational::one())]), Rational::zero())),
            NameRef::Turn(_) => None,
        },
        DeclKind::TO_REAL | DeclKind::TO_INT if args.len() == 1 => {
            if decl.kind() == DeclKind::TO_INT {
                return None;
            }
            linear(&args[0], names)
        }
        DeclKind::ADD => {
            let mut out: Linear = (BTreeMap::new(), Rational::zero());
            for arg in &args {
                let (coefficients, constant) = linear(arg, names)?;
                for (key, value) in coefficients {
                    let entry = out.0.entry(key).or_insert_with(Rational::zero);
                    *entry = entry.add(&value);
                }
                out.1 = out.1.add(&constant);
            }
            Some(out)
        }
        DeclKind::SUB if !args.is_empty() => {
            let mut out = linear(&args[0], names)?;
            for arg in &args[1..] {
                let (coefficients, constant) = linear(arg, names)?;
                for (key, value) in coefficients {
                    let entry = out.0.entry(key).or_insert_with(Rational::zero);
                    *entry = entry.sub(&value);
                }
                out.1 = out.1.sub(&constant);
            }
            Some(out)
        }
        DeclKind::UMINUS if args.len() == 1 => {
            let (coefficients, constant) = linear(&args[0], names)?;
            Some((coefficients.into_iter().map(|(k, v)| (k, v.neg())).collect(), constant.neg()))
        }
        DeclKind::MUL => {
            let mut factor = Rational::one();
            let mut rest: Option<Linear> = None;
            for arg in &args {
                let (coefficients, constant) = linear(arg, names)?;
                if coefficients.is_empty() {
                    factor = factor.mul(&constant);
                } else if rest.is_none() {
                    rest = Some((coefficients, constant));
                } else {
                    return None;
                }
            }
            let (coefficients, constant) = rest.unwrap_or((BTreeMap::new(), Rational::one()));
            Some((coefficients.into_iter().map(|(k, v)| (k, v.mul(&factor))).collect(), constant.mul(&factor)))
        }
        DeclKind::DIV if args.len() == 2 => {
            let (coefficients, constant) = linear(&args[0], names)?;
            let (divisor_vars, divisor) = linear(&args[1], names)?;
            if !divisor_vars.is_empty() {
                return None;
            }
            let inverse = Rational::one().div(&divisor)?;
            Some((coefficients.into_iter().map(|(k, v)| (k, v.mul(&inverse))).collect(), constant.mul(&inverse)))
        }
        _ => None,
    }
}

/// Formulas with more distinct terms than this get the cheaper `ctx-simplify`. (About
/// 100,000 printed characters; counted, not printed, because printing every formula to
/// measure it was 3% of a fixpoint's time.)
const SOLVER_SIMPLIFY_LIMIT: usize = 10_000;

/// Simplifies a formula in context: literals that the rest of the formula already
/// implies are dropped, so a precondition conjoined with its knowledge set keeps only
/// the atoms that say something new. Up to a size bound it uses `ctx-solver-simplify`
/// (which decides implication with a solver), beyond it the syntactic `ctx-simplify`.
/// `None` when `time_left` runs out first. The result is never a cheaper stand-in
/// computed because time was short: the predicates psg finds must not depend on how
/// busy the machine is, so a run either finds them or reports the time limit.
pub fn simplify_in_context(formula: &SmtFormula, time_left: Option<Duration>) -> Option<SmtFormula> {
    let formula = &formula.0;
    let goal = Goal::new(false, false, false);
    goal.assert(formula);
    let contextual =
        if term_count_at_most(formula, SOLVER_SIMPLIFY_LIMIT) { "ctx-solver-simplify" } else { "ctx-simplify" };
    let tactic = Tactic::new("simplify").and_then(&Tactic::new(contextual)).and_then(&Tactic::new("simplify"));
    let deadline = earlier(time_left.map(|left| Instant::now() + left), deadline());
    if deadline.is_some_and(|deadline| Instant::now() >= deadline) {
        return None;
    }
    // After an interrupt the caller throws the result away: any equivalent will do.
    match stoppable_until(deadline, || tactic.apply(&goal, None)) {
        Some((_, true)) => None,
        Some((Ok(result), false)) => {
            let parts: Vec<Bool> = result.list_subgoals().map(|goal| Bool::and(&goal.get_formulas())).collect();
            Some(SmtFormula(Bool::or(&parts).simplify()))
        }
        Some((Err(_), false)) | None => Some(SmtFormula(formula.simplify())),
    }
}

/// Whether `formula` has at most `limit` distinct subterms (the walk stops past it).
fn term_count_at_most(formula: &Bool, limit: usize) -> bool {
    !some_term(formula, |_, seen| seen > limit)
}

/// Whether a quantifier occurs in `formula`.
fn has_quantifier(formula: &Bool) -> bool {
    some_term(formula, |term, _| term.kind() == z3::AstKind::Quantifier)
}

/// Whether `found` holds of some distinct subterm of `formula` (each shared subterm
/// looked at once, with the number looked at so far; quantifier bodies are not entered).
fn some_term(formula: &Bool, mut found: impl FnMut(&Dynamic, usize) -> bool) -> bool {
    let mut seen = std::collections::HashSet::new();
    let mut pending = vec![Dynamic::from(formula.clone())];
    while let Some(term) = pending.pop() {
        if seen.insert(term.clone()) {
            if found(&term, seen.len()) {
                return true;
            }
            if term.kind() == z3::AstKind::App {
                pending.extend(term.children());
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_memory_cap_sets_z3s_own_limit_above_it() {
        // A cap far above what any test uses: the parameter is global to the process.
        limit_memory(64 << 30);
        assert_eq!(z3::get_global_param("memory_max_size").as_deref(), Some("65792"));
    }

    #[test]
    fn numerals_parse_exactly() {
        assert_eq!(parse_numeral("3"), Some(Rational::from_i64(3)));
        assert_eq!(parse_numeral("(- 3)"), Some(Rational::from_i64(-3)));
        assert_eq!(parse_numeral("(/ 3.0 2.0)"), "1.5".parse().ok());
        assert_eq!(parse_numeral("(- (/ 1.0 3.0))"), Rational::from_i64(-1).div(&Rational::from_i64(3)));
    }

    /// A projection follows z3's models, so it shows any difference between a context
    /// made ahead on the maker's thread and one made where it is used: there is none.
    /// (It does show history: run after one unrelated check with z, y, x in that
    /// context, the same projection gave four cubes instead of three.)
    #[test]
    fn contexts_made_ahead_answer_as_new_ones() {
        fn projection() -> String {
            // ∃ y z. x < y ∧ y < z ∧ (z < 3 ∨ z > 7) ∧ (x > 1 ∨ x < -1 ∨ y == 2 z): the
            // cubes found, and their order, depend on the models z3 picks.
            let (x, y, z) = (Real::new_const("x"), Real::new_const("y"), Real::new_const("z"));
            let n = |value: i64| real_constant(&Rational::from_i64(value));
            let body = Bool::and(&[
                x.lt(&y),
                y.lt(&z),
                Bool::or(&[z.lt(n(3)), z.gt(n(7))]),
                Bool::or(&[x.gt(n(1)), x.lt(n(-1)), y.eq(Real::mul(&[n(2), z.clone()]))]),
            ]);
            let vars = [SmtVariable(Dynamic::from(y)), SmtVariable(Dynamic::from(z))];
            let projected = project(&vars, &SmtFormula(body), Phase::Analysis, None, 100);
            projected.map(|formula| formula.0.to_string()).unwrap_or_default()
        }
        let made_ahead = loop {
            // The maker starts on first use and has a context ready within milliseconds.
            if let Some(context) = ReadyContexts::take() {
                break context;
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        let depth = FRESH_DEPTH.with(|depth| depth.replace(1));
        let ahead = z3::with_z3_context(&made_ahead, projection);
        let here = z3::with_z3_config(&z3::Config::new(), projection);
        FRESH_DEPTH.with(|level| level.set(depth));
        assert!(!ahead.is_empty(), "the projection failed");
        assert_eq!(ahead, here);
    }

    #[test]
    fn terms_are_counted_once_however_often_they_are_shared() {
        crate::smt::in_fresh_context(|| {
            // (x <= 1 ∧ y <= 1) ∨ ¬(x <= 1 ∧ y <= 1): or, and, not, two comparisons,
            // x, y and 1 — eight distinct terms, the conjunction counted once.
            let (x, y) = (Real::new_const("x"), Real::new_const("y"));
            let one = real_constant(&Rational::from_i64(1));
            let both = Bool::and(&[x.le(&one), y.le(&one)]);
            let formula = Bool::or(&[both.clone(), both.not()]);
            assert!(term_count_at_most(&formula, 8));
            assert!(!term_count_at_most(&formula, 7));
        })
    }

    #[test]
    fn quantifier_elimination_gives_the_precondition() {
        crate::smt::in_fresh_context(|| {
            let x = Real::new_const("x#0");
            let y = Real::new_const("x#1");
            // ∃ x'. x' = x + 2 ∧ x' >= 9  ≡  x >= 7
            let body = Bool::and(&[
                y.eq(Real::add(&[x.clone(), real_constant(&Rational::from_i64(2))])),
                y.ge(real_constant(&Rational::from_i64(9))),
            ]);
            let eliminated = eliminate(&[SmtVariable(Dynamic::from(y))], &SmtFormula(body), None)
                .unwrap_or_else(|| panic!("qe failed"));
            let solver = SmtSolver::new(Phase::Refinement, None);
            let expected = x.ge(real_constant(&Rational::from_i64(7)));
            solver.assert(&SmtFormula(eliminated.0.eq(expected).not()));
            assert_eq!(solver.check(), Answer::Unsat, "{eliminated}");
        })
    }

    /// The pigeonhole formula for `holes + 1` pigeons: unsatisfiable, and z3 needs
    /// many seconds to say so for ten holes.
    fn pigeonhole(holes: usize) -> Vec<SmtFormula> {
        let pigeons: Vec<Vec<Bool>> = (0..=holes)
            .map(|pigeon| (0..holes).map(|hole| Bool::new_const(format!("p{pigeon}_{hole}"))).collect())
            .collect();
        let mut out: Vec<Bool> = pigeons.iter().map(|row| Bool::or(row)).collect();
        for hole in 0..holes {
            for (index, first) in pigeons.iter().enumerate() {
                for second in &pigeons[index + 1..] {
                    out.push(Bool::and(&[first[hole].clone(), second[hole].clone()]).not());
                }
            }
        }
        out.into_iter().map(SmtFormula).collect()
    }

    /// Sets `flag` after `delay`, from another thread, as a Ctrl-C handler would.
    fn set_later(flag: &'static AtomicBool, delay: Duration) -> std::thread::JoinHandle<()> {
        std::thread::spawn(move || {
            std::thread::sleep(delay);
            flag.store(true, Ordering::SeqCst);
        })
    }

    /// `x > 3 || x > 2`, which only the contextual simplification shortens.
    fn simple() -> SmtFormula {
        let x = Int::new_const("x");
        SmtFormula(Bool::or(&[x.gt(Int::from_i64(3)), x.gt(Int::from_i64(2))]))
    }

    const SHORTENED: &str = "(not (<= x 2))";
    const SIMPLIFIED: &str = "(or (not (<= x 3)) (not (<= x 2)))";

    #[test]
    fn an_interrupt_stops_a_long_check_and_every_later_one() {
        crate::smt::in_fresh_context(|| {
            static STOP: AtomicBool = AtomicBool::new(false);
            let hard = SmtSolver::new(Phase::Analysis, None);
            pigeonhole(10).iter().for_each(|clause| hard.assert(clause));
            let easy = SmtSolver::new(Phase::Analysis, None);
            easy.assert(&simple());
            let setter = set_later(&STOP, Duration::from_millis(200));
            let started = std::time::Instant::now();
            let ((first, second, inside), interrupted) =
                interruptible(&STOP, || (hard.check(), easy.check(), super::interrupted()));
            let _ = setter.join();
            assert!(started.elapsed() < Duration::from_secs(5), "{:?}", started.elapsed());
            assert_eq!(first, Answer::Unknown(INTERRUPTED.to_string()));
            assert_eq!(second, Answer::Unknown(INTERRUPTED.to_string()));
            assert!(inside && interrupted);
            // Afterwards z3 works as before: checks, tactics and simplification.
            assert!(!super::interrupted());
            assert_eq!(easy.check(), Answer::Sat);
            assert_eq!(simplify_in_context(&simple(), None).expect("no time limit").to_string(), SHORTENED);
            STOP.store(false, Ordering::SeqCst);
            let (answer, interrupted) = interruptible(&STOP, || easy.check());
            assert_eq!((answer, interrupted), (Answer::Sat, false));
        })
    }

    /// The same in a fresh context, as the engine's steps run: the watcher stops the
    /// context the call runs in.
    #[test]
    fn an_interrupt_stops_a_check_in_a_fresh_context() {
        static STOP: AtomicBool = AtomicBool::new(false);
        let setter = set_later(&STOP, Duration::from_millis(200));
        let (answer, interrupted) = interruptible(&STOP, || {
            in_fresh_context(|| {
                let hard = SmtSolver::new(Phase::Analysis, None);
                pigeonhole(10).iter().for_each(|clause| hard.assert(clause));
                hard.check()
            })
        });
        let _ = setter.join();
        assert!(interrupted);
        assert_eq!(answer, Answer::Unknown(INTERRUPTED.to_string()));
    }

    #[test]
    fn an_interrupt_stops_a_long_tactic() {
        static STOP: AtomicBool = AtomicBool::new(false);
        let hard = SmtFormula::and(&pigeonhole(10));
        let setter = set_later(&STOP, Duration::from_millis(200));
        let started = std::time::Instant::now();
        let (_, interrupted) = interruptible(&STOP, || simplify_in_context(&hard, None));
        let _ = setter.join();
        assert!(interrupted);
        assert!(started.elapsed() < Duration::from_secs(5), "{:?}", started.elapsed());
        assert_eq!(simplify_in_context(&simple(), None).expect("no time limit").to_string(), SHORTENED);
        assert_eq!(simple().simplify().to_string(), SIMPLIFIED);
    }

    #[test]
    fn a_time_limit_stops_a_long_tactic_and_says_so() {
        crate::smt::in_fresh_context(|| {
            static NEVER: AtomicBool = AtomicBool::new(false);
            let hard = SmtFormula::and(&pigeonhole(10));
            let started = std::time::Instant::now();
            let (stopped, interrupted) =
                interruptible(&NEVER, || simplify_in_context(&hard, Some(Duration::from_millis(200))));
            assert!(stopped.is_none());
            assert!(started.elapsed() < Duration::from_secs(5), "{:?}", started.elapsed());
            // The deadline stops that call, not the run: later calls work, and with time to
            // spare the answer is the one without a limit.
            assert!(!interrupted);
            let (limited, _) = interruptible(&NEVER, || {
                simplify_in_context(&simple(), Some(Duration::from_secs(60))).map(|f| f.to_string())
            });
            assert_eq!(limited.as_deref(), Some(SHORTENED));
            let solver = SmtSolver::new(Phase::Analysis, None);
            assert_eq!(interruptible(&NEVER, || solver.check()).0, Answer::Sat);
        })
    }

    /// Inside an interruptible run a check's time limit is kept by the watcher, not by
    /// z3 (`watcher_keeps_time`): the check stops, says timeout (not interrupted), and
    /// the solver's next check has its own limit again; outside a run z3 keeps it.
    #[test]
    fn a_check_past_its_time_limit_says_timeout_and_later_checks_work() {
        crate::smt::in_fresh_context(|| {
            static NEVER: AtomicBool = AtomicBool::new(false);
            let limit = Some(Duration::from_millis(200));
            let (answers, interrupted) = interruptible(&NEVER, || {
                let hard = SmtSolver::new(Phase::Analysis, limit);
                assert!(hard.watched_limit.is_some(), "the watcher keeps the limit");
                pigeonhole(10).iter().for_each(|clause| hard.assert(clause));
                let started = std::time::Instant::now();
                let stopped = hard.check();
                let took = started.elapsed();
                let easy = SmtSolver::new(Phase::Analysis, limit);
                (stopped, took, easy.check())
            });
            let (stopped, took, easy) = answers;
            assert!(!interrupted);
            assert_eq!(stopped, Answer::Unknown("timeout".to_string()));
            assert!(took < Duration::from_secs(5), "{took:?}");
            assert_eq!(easy, Answer::Sat);
            // Outside a run, z3's own limit.
            let hard = SmtSolver::new(Phase::Analysis, limit);
            assert!(hard.watched_limit.is_none());
            pigeonhole(10).iter().for_each(|clause| hard.assert(clause));
            assert_eq!(hard.check(), Answer::Unknown("timeout".to_string()));
        })
    }

    /// A deadline (`until`) holds for all the checks of the work, whatever limit each
    /// has: a check is stopped at it, and one asked after it answers timeout without a
    /// call (a loop of them ends there). Inside a run the watcher keeps it, outside z3.
    #[test]
    fn a_deadline_stops_every_check_after_it_whatever_their_own_limits() {
        crate::smt::in_fresh_context(|| {
            static NEVER: AtomicBool = AtomicBool::new(false);
            let own = Some(Duration::from_secs(600));
            let work = || {
                until(Some(Instant::now() + Duration::from_millis(300)), || {
                    let hard = SmtSolver::new(Phase::Analysis, own);
                    pigeonhole(10).iter().for_each(|clause| hard.assert(clause));
                    let started = Instant::now();
                    let first = hard.check();
                    let took = started.elapsed();
                    // z3's timer may fire a little before the deadline: what is tested
                    // is that no check is made once it has passed.
                    while !past_deadline() {
                        std::thread::sleep(Duration::from_millis(1));
                    }
                    let calls = solver_calls(Phase::Analysis);
                    let later: Vec<Answer> = (0..1000).map(|_| hard.check()).collect();
                    (first, took, later, solver_calls(Phase::Analysis) - calls, past_deadline())
                })
            };
            for inside in [true, false] {
                let (first, took, later, calls, past) = if inside { interruptible(&NEVER, work).0 } else { work() };
                assert_eq!(first, Answer::Unknown("timeout".to_string()), "inside a run: {inside}");
                assert!(took < Duration::from_secs(30), "{took:?}");
                assert!(later.iter().all(|answer| *answer == Answer::Unknown("timeout".to_string())));
                assert_eq!((calls, past), (0, true), "no check is made past the deadline");
            }
            // Afterwards the deadline is gone.
            assert!(deadline().is_none());
            let easy = SmtSolver::new(Phase::Analysis, None);
            assert_eq!(easy.check(), Answer::Sat);
        })
    }

    #[test]
    fn a_handle_stops_the_work_from_another_thread() {
        crate::smt::in_fresh_context(|| {
            static NEVER: AtomicBool = AtomicBool::new(false);
            assert!(interrupt_handle().is_none());
            let hard = SmtSolver::new(Phase::Analysis, None);
            pigeonhole(10).iter().for_each(|clause| hard.assert(clause));
            let (answer, interrupted) = interruptible(&NEVER, || {
                let handle = interrupt_handle().expect("the run's handle");
                let stopper = std::thread::spawn(move || {
                    std::thread::sleep(Duration::from_millis(200));
                    handle.interrupt();
                });
                // One interrupt may come too early for z3; every later check is stopped.
                let answers = [hard.check(), hard.check()];
                let _ = stopper.join();
                answers
            });
            assert!(interrupted);
            assert_eq!(answer[1], Answer::Unknown(INTERRUPTED.to_string()));
        })
    }

    /// An interrupt while no z3 call runs is not passed to z3, where it would stay
    /// pending and make the next `simplify` fail (a panic in the z3 crate).
    #[test]
    fn an_interrupt_between_calls_leaves_z3_usable() {
        static STOP: AtomicBool = AtomicBool::new(true);
        let ((), interrupted) = interruptible(&STOP, || std::thread::sleep(Duration::from_millis(100)));
        assert!(interrupted);
        assert_eq!(simple().simplify().to_string(), SIMPLIFIED);
        let ((), interrupted) = interruptible(&STOP, || {
            std::thread::sleep(Duration::from_millis(100));
            // Within the run the tactic is skipped, and simplification still works.
            assert_eq!(simplify_in_context(&simple(), None).expect("no time limit").to_string(), SIMPLIFIED);
        });
        assert!(interrupted);
    }
}

/// One end of the range of a numeric variable over a formula's states.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Extreme {
    /// No bound in this direction.
    Unbounded,
    /// Some state has exactly this value.
    Attained(Rational),
    /// A strict bound: values come arbitrarily close, none equals it.
    Approached(Rational),
}

/// The minimum and maximum of numeric variable `var` over the states (copy 0, of
/// `turn`) that satisfy `formula`, the types' ranges and the domains. `None` when the
/// formula has no state or z3 cannot tell.
///
/// Ints: z3's optimiser gives a candidate, confirmed by asking for a smaller (larger)
/// value; if there is one, the variable is unbounded that way (a bounded set of
/// integers has a least element). Reals: an optimiser's model says nothing exact about
/// a strict or missing bound, so the formula is projected onto `var` (z3's `qe`), whose
/// atoms' constants c₁ < … < cₖ cut the line into cells (-∞, c₁), {c₁}, (c₁, c₂), …;
/// the projection is constant on each, so the first (last) cell with a state gives the
/// infimum (supremum), attained when that cell is a point.
pub fn extremes(
    game: &Game,
    formula: &Formula,
    turn: Player,
    var: VarId,
    timeout: Option<Duration>,
) -> Option<(Extreme, Extreme)> {
    let sort = game.var(var).sort;
    if !matches!(sort, Sort::Int | Sort::Real) {
        return None;
    }
    let mut encoder = Encoder::new(game);
    let system = encoder.turn(0);
    let states = SmtFormula::and(&[
        encoder.domain(0),
        encoder.formula(&game.invariant(Time::Current), 0, 0),
        encoder.formula(formula, 0, 0),
        if turn == Player::System { system } else { system.not() },
    ]);
    let solver = SmtSolver::new(Phase::Verification, timeout);
    solver.assert(&states);
    let has = |encoder: &mut Encoder, cell: Formula| -> Option<bool> {
        match solver.check_assuming(&[encoder.formula(&cell, 0, 0)]) {
            Answer::Sat => Some(true),
            Answer::Unsat => Some(false),
            Answer::Unknown(_) => None,
        }
    };
    if !has(&mut encoder, Formula::Const(true))? {
        return None;
    }
    let term = Term::Var(var, Time::Current);
    let compare =
        |op: crate::ir::Comparison, value: &Rational| Formula::Compare(op, term.clone(), Term::Const(value.clone()));
    use crate::ir::Comparison::{Eq, Gt, Lt};
    if sort == Sort::Int {
        let value = encoder.var(var, 0);
        let mut end = |maximise: bool| -> Option<Extreme> {
            let optimize = z3::Optimize::new();
            let mut params = Params::new();
            params.set_bool("ctrl_c", false);
            if let Some(timeout) = timeout {
                params.set_u32("timeout", u32::try_from(timeout.as_millis()).unwrap_or(u32::MAX).max(1));
            }
            optimize.set_params(&params);
            optimize.assert(&states.0);
            if maximise {
                optimize.maximize(&value);
            } else {
                optimize.minimize(&value);
            }
            count(Phase::Verification);
            if optimize.check(&[]) != SatResult::Sat {
                return None;
            }
            let model = optimize.get_model()?;
            let candidate = numeral_value(&model.eval(&value, true)?)?;
            let beyond = compare(if maximise { Gt } else { Lt }, &candidate);
            Some(if has(&mut encoder, beyond)? { Extreme::Unbounded } else { Extreme::Attained(candidate) })
        };
        return Some((end(false)?, end(true)?));
    }
    let others: Vec<SmtVariable> =
        encoder.copies_of(&BTreeSet::from([0])).into_iter().filter(|other| other.0 != encoder.var(var, 0)).collect();
    let projected = eliminate(&others, &states, timeout)?;
    let decoded = encoder.atoms(&projected);
    if !decoded.unsupported.is_empty() {
        return None;
    }
    let mut cuts: Vec<Rational> = decoded
        .atoms
        .iter()
        .filter_map(|atom| match atom {
            CopiedAtom::Linear { coefficients, constant, .. } => match coefficients.as_slice() {
                [(v, 0, coefficient)] if *v == var => constant.neg().div(coefficient),
                _ => None,
            },
            _ => None,
        })
        .collect();
    cuts.sort();
    cuts.dedup();
    // The cells in increasing order: open intervals between the cuts and the cuts.
    let mut cells: Vec<(Formula, Extreme, Extreme)> = Vec::new();
    let Some(first) = cuts.first() else {
        return Some((Extreme::Unbounded, Extreme::Unbounded));
    };
    cells.push((compare(Lt, first), Extreme::Unbounded, Extreme::Approached(first.clone())));
    for (index, cut) in cuts.iter().enumerate() {
        cells.push((compare(Eq, cut), Extreme::Attained(cut.clone()), Extreme::Attained(cut.clone())));
        match cuts.get(index + 1) {
            Some(next) => cells.push((
                Formula::and([compare(Gt, cut), compare(Lt, next)]),
                Extreme::Approached(cut.clone()),
                Extreme::Approached(next.clone()),
            )),
            None => cells.push((compare(Gt, cut), Extreme::Approached(cut.clone()), Extreme::Unbounded)),
        }
    }
    let mut low = None;
    for (cell, lower, _) in &cells {
        if has(&mut encoder, cell.clone())? {
            low = Some(lower.clone());
            break;
        }
    }
    let mut high = None;
    for (cell, _, upper) in cells.iter().rev() {
        if has(&mut encoder, cell.clone())? {
            high = Some(upper.clone());
            break;
        }
    }
    Some((low?, high?))
}
