//! The solver session: [`SmtSolver`], a z3 solver with the phase its checks count
//! towards, its time limit (kept by z3 or by the watcher of the [`super::interruptible`]
//! run, never past the deadline of [`super::until`]), and the [`Answer`] of a check as
//! psg reports it (an unknown answer with its reason, `timeout` past the deadline,
//! [`super::INTERRUPTED`] after an interrupt); z3's own memory limit.

use std::time::{Duration, Instant};

use z3::{Params, SatResult, Solver};

use super::{
    count, deadline, debug_assert_in_fresh_context, earlier, interrupted, limit_with_deadline, note_canceled, raw,
    stoppable, stoppable_until, Phase, SmtFormula, SmtModel, INTERRUPTED, RUN,
};

/// The answer of one satisfiability check.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Answer {
    Sat,
    Unsat,
    /// z3 gave up (timeout, resource limit, incompleteness, [`INTERRUPTED`]), with its
    /// reason.
    Unknown(String),
}

/// A z3 solver with the phase its calls count towards.
pub struct SmtSolver {
    solver: Solver,
    phase: Phase,
    /// Whether it was given a time limit.
    has_time_limit: bool,
    /// The time limit of each check when the watcher of the [`interruptible`] run
    /// keeps it rather than z3 (see [`watcher_keeps_time`]).
    pub(super) watched_limit: Option<Duration>,
    /// The time limit z3 keeps for each check (set in the solver's parameters).
    z3_limit: Option<Duration>,
}

/// Whether a time limit can be left to the watcher of an [`interruptible`] run on this
/// thread: z3 keeps its own `timeout` with a timer thread it wakes and stops at every
/// check, which cost Cinderella 1.5 a tenth of its time under `--timeout` (about 700
/// checks of tens of microseconds each); the watcher is there anyway, and stops a call
/// that runs past its deadline at its next poll ([`WATCH_INTERVAL`]).
fn watcher_keeps_time() -> bool {
    RUN.with(|run| run.borrow().is_some())
}

/// Who keeps a time limit: the watcher's share and z3's share, one of them `None`.
fn split_limit(timeout: Option<Duration>) -> (Option<Duration>, Option<Duration>) {
    match timeout {
        Some(limit) if watcher_keeps_time() => (Some(limit), None),
        _ => (None, timeout),
    }
}

/// The headroom z3's own memory limit leaves above the process's cap: the cap's
/// watcher ([`crate::memory`]) interrupts z3 first; the limit is for z3 work that does
/// not stop when interrupted. z3 fails an allocation past its limit, and a term it then
/// cannot make would stop psg, so the limit must not be met in ordinary work.
const Z3_MEMORY_HEADROOM_MB: u64 = 256;

/// Caps z3's own allocations (z3's global `memory_max_size`) for a process whose
/// memory cap is `cap_bytes`: checks past it answer unknown. Set before any context is
/// made, as z3 reads it when it makes one.
pub fn limit_memory(cap_bytes: u64) {
    let megabytes = (cap_bytes >> 20).saturating_add(Z3_MEMORY_HEADROOM_MB);
    z3::set_global_param("memory_max_size", &megabytes.to_string());
}

/// The parameters of every solver psg makes: its time limit, and no SIGINT handler of
/// z3's own (z3 would otherwise install one during each check and take a Ctrl-C meant
/// for psg: the check would stop as "canceled" while psg's flag, and so
/// `interrupted`, never learnt of it).
fn solver_params(timeout: Option<Duration>) -> Params {
    let mut params = Params::new();
    params.set_bool("ctrl_c", false);
    if let Some(timeout) = timeout {
        params.set_u32("timeout", u32::try_from(timeout.as_millis()).unwrap_or(u32::MAX).max(1));
    }
    params
}

/// [`solver_params`] for a solver that may have had another limit before: no limit is
/// said as z3's default, which undoes an earlier one.
fn replacing_params(timeout: Option<Duration>) -> Params {
    let mut params = solver_params(timeout);
    if timeout.is_none() {
        params.set_u32("timeout", u32::MAX);
    }
    params
}

impl SmtSolver {
    pub fn new(phase: Phase, timeout: Option<Duration>) -> Self {
        debug_assert_in_fresh_context();
        let solver = Solver::new();
        let (watched_limit, z3_limit) = split_limit(timeout);
        solver.set_params(&solver_params(z3_limit));
        SmtSolver { solver, phase, has_time_limit: timeout.is_some(), watched_limit, z3_limit }
    }

    pub fn assert(&self, formula: &SmtFormula) {
        self.solver.assert(&formula.0);
    }

    /// A new time limit for the checks from now on (`None`: none), for a solver
    /// reused across checks made at different times.
    pub fn limit(&mut self, timeout: Option<Duration>) {
        let (watched_limit, z3_limit) = split_limit(timeout);
        self.watched_limit = watched_limit;
        self.z3_limit = z3_limit;
        self.solver.set_params(&replacing_params(z3_limit));
        self.has_time_limit = timeout.is_some();
    }

    pub fn push(&self) {
        self.solver.push();
    }

    pub fn pop(&self) {
        self.solver.pop(1);
    }

    pub fn check(&self) -> Answer {
        self.timed(|| {
            count(self.phase);
            self.solver.check()
        })
    }

    pub fn check_assuming(&self, assumptions: &[SmtFormula]) -> Answer {
        let assumptions = raw(assumptions);
        self.timed(|| {
            count(self.phase);
            self.solver.check_assumptions(&assumptions)
        })
    }

    /// A check, stoppable, with its time limit kept by z3 or by the watcher, and never
    /// past the deadline of [`until`]: once that has passed, `timeout` without a call.
    fn timed(&self, check: impl FnOnce() -> SatResult) -> Answer {
        let run_deadline = deadline();
        if run_deadline.is_some_and(|deadline| Instant::now() >= deadline) {
            return self.answer_timeout();
        }
        if watcher_keeps_time() {
            let own = self.watched_limit.map(|limit| Instant::now() + limit);
            return match stoppable_until(earlier(own, run_deadline), check) {
                Some((_, true)) => self.answer_timeout(),
                Some((result, _)) => self.answer(Some(result)),
                None => self.answer(None),
            };
        }
        // No watcher (outside a run, or outside the run the solver was made in): z3
        // keeps the limit, for this check the earlier of the solver's and the deadline.
        let own = self.watched_limit.or(self.z3_limit);
        let limit = limit_with_deadline(own);
        if limit == self.z3_limit {
            return self.answer(stoppable(check));
        }
        self.solver.set_params(&solver_params(limit));
        let answer = self.answer(stoppable(check));
        self.solver.set_params(&replacing_params(self.z3_limit));
        answer
    }

    /// The answer of a check stopped at its limit or the deadline (or not made, past
    /// the deadline): `timeout`, unless the run was interrupted.
    fn answer_timeout(&self) -> Answer {
        if interrupted() {
            return Answer::Unknown(INTERRUPTED.to_string());
        }
        Answer::Unknown("timeout".to_string())
    }

    /// The answer of a check, `None` when it was not made because of an interrupt.
    fn answer(&self, result: Option<SatResult>) -> Answer {
        // Nothing decided during an interrupt is trusted: z3 4.8.12 answered `sat` for
        // an unsatisfiable problem when an interrupt had reached its context between
        // calls (which `stoppable` now avoids), and interrupted work is thrown away.
        if interrupted() {
            return Answer::Unknown(INTERRUPTED.to_string());
        }
        match result {
            Some(SatResult::Sat) => Answer::Sat,
            Some(SatResult::Unsat) => Answer::Unsat,
            // z3 says "interrupted" or "canceled" depending on where it was stopped.
            Some(SatResult::Unknown) if interrupted() => Answer::Unknown(INTERRUPTED.to_string()),
            Some(SatResult::Unknown) => {
                let reason = self.solver.get_reason_unknown().unwrap_or_else(|| "unknown".to_string());
                // z3 also says "canceled" when a check's own time limit runs out (seen
                // with assumptions, under a CI machine's load): with `ctrl_c` off that
                // is the only way this solver's check is canceled, since psg's
                // interrupts set the run's flag before they reach z3 (`interrupted`
                // above). A timeout, then, not a Ctrl-C that would end the run.
                if reason == "canceled" && (self.has_time_limit || deadline().is_some()) {
                    return Answer::Unknown("timeout".to_string());
                }
                if reason == "canceled" && RUN.with(|run| run.borrow().is_some()) {
                    note_canceled();
                    return Answer::Unknown(INTERRUPTED.to_string());
                }
                Answer::Unknown(reason)
            }
            None => Answer::Unknown(INTERRUPTED.to_string()),
        }
    }

    pub fn model(&self) -> Option<SmtModel> {
        self.solver.get_model().map(SmtModel)
    }

    /// After an unsatisfiable [`SmtSolver::check_assuming`]: the assumptions z3 used to
    /// show it (a subset, not necessarily a smallest one), as printed terms.
    pub fn unsat_core(&self) -> Vec<String> {
        self.solver.get_unsat_core().iter().map(|term| term.to_string()).collect()
    }
}
