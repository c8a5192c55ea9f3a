//! Quantifier elimination: the driver of model-based projection ([`project`] and its
//! variants: the loop of cubes, each psg's own projection at a model,
//! [`super::projection`]), why one gives up ([`ProjectionFailure`]), and z3's `qe`
//! tactic ([`eliminate`]) under the run's deadline.

use std::time::{Duration, Instant};

use z3::ast::{Ast, Bool, Dynamic};
use z3::{Goal, Tactic};

use super::{
    deadline, has_quantifier, limit_with_deadline, projection, stoppable_until, Answer, Phase, SmtFormula, SmtModel,
    SmtSolver, SmtVariable,
};

/// `∃ vars. body` as a disjunction of cubes, by model-based projection: while some
/// state satisfies the body but no cube found so far, project the body at that model
/// onto the remaining variables and add the projection. Each projection implies the
/// quantified formula and contains the model, so the loop ends with an equivalent
/// formula (for linear real arithmetic it ends after finitely many cubes; `limit`
/// bounds it anyway). Boolean variables are fixed to their model values before the
/// projection, which is psg's own for real variables ([`projection`]). `None` when z3
/// answers unknown or the limit is reached.
pub fn project(
    vars: &[SmtVariable],
    body: &SmtFormula,
    phase: Phase,
    timeout: Option<Duration>,
    limit: usize,
) -> Option<SmtFormula> {
    project_explained(vars, body, phase, timeout, limit).ok()
}

/// Why a [`project`] gave up: never a property of the formula, only of the solver or
/// of the limit, so that callers report it as what it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ProjectionFailure {
    /// z3 answered unknown (its reason: a timeout, an interrupt, incompleteness).
    Unknown(String),
    /// The projection needed more cubes than its limit.
    CubeLimit(usize),
    /// A model or a term psg cannot use (no model after sat), or z3's `qe` tactic
    /// failed on what psg's own projection left.
    GaveUp(&'static str),
}

impl std::fmt::Display for ProjectionFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ProjectionFailure::Unknown(reason) => write!(f, "z3 answered unknown ({reason})"),
            ProjectionFailure::CubeLimit(limit) => write!(f, "the projection needed more than {limit} cubes"),
            ProjectionFailure::GaveUp(what) => f.write_str(what),
        }
    }
}

/// [`project`], saying why it gave up.
pub fn project_explained(
    vars: &[SmtVariable],
    body: &SmtFormula,
    phase: Phase,
    timeout: Option<Duration>,
    limit: usize,
) -> Result<SmtFormula, ProjectionFailure> {
    project_with_explained(&SmtSolver::new(phase, timeout), vars, body, limit)
}

/// [`project`] in a scope of `solver` (with its time limit), which is as it was
/// afterwards: for callers that project many times, since making a solver costs z3
/// more than many of the checks in it.
pub fn project_with(solver: &SmtSolver, vars: &[SmtVariable], body: &SmtFormula, limit: usize) -> Option<SmtFormula> {
    project_with_explained(solver, vars, body, limit).ok()
}

/// [`project_with`], saying why it gave up.
pub fn project_with_explained(
    solver: &SmtSolver,
    vars: &[SmtVariable],
    body: &SmtFormula,
    limit: usize,
) -> Result<SmtFormula, ProjectionFailure> {
    solver.push();
    let projected = project_in_scope(solver, vars, body, limit);
    solver.pop();
    projected
}

fn project_in_scope(
    solver: &SmtSolver,
    vars: &[SmtVariable],
    body: &SmtFormula,
    limit: usize,
) -> Result<SmtFormula, ProjectionFailure> {
    solver.assert(body);
    let body = &body.0;
    let mut cubes: Vec<Bool> = Vec::new();
    let (booleans, numbers): (Vec<&Dynamic>, Vec<&Dynamic>) =
        vars.iter().map(|var| &var.0).partition(|var| var.as_bool().is_some());
    for _ in 0..limit {
        match solver.check() {
            Answer::Unsat => return Ok(SmtFormula(Bool::or(&cubes).simplify())),
            Answer::Unknown(reason) => return Err(ProjectionFailure::Unknown(reason)),
            Answer::Sat => {}
        }
        let SmtModel(model) = solver.model().ok_or(ProjectionFailure::GaveUp("z3 answered sat but gave no model"))?;
        let fixed: Vec<(Dynamic, Dynamic)> = booleans
            .iter()
            .map(|var| {
                let value = var.as_bool().and_then(|b| model.eval(&b, true)).unwrap_or_else(|| Bool::from_bool(false));
                ((*var).clone(), Dynamic::from(value))
            })
            .collect();
        let pairs: Vec<(&Dynamic, &Dynamic)> = fixed.iter().map(|(a, b)| (a, b)).collect();
        let instantiated = Dynamic::from(body.clone())
            .substitute(&pairs)
            .as_bool()
            .ok_or(ProjectionFailure::GaveUp("the formula to project is not a Boolean term"))?;
        let cube = if numbers.is_empty() {
            instantiated
        } else if projection::z3_only() {
            let bounds: Vec<&dyn Ast> = numbers.iter().map(|var| *var as &dyn Ast).collect();
            z3::quantifier_elimination::QuantifierElimination::model_project(&model, &bounds, &instantiated)
        } else {
            projection::project_at(&model, &numbers, &instantiated)
                .ok_or(ProjectionFailure::GaveUp("z3's qe tactic could not eliminate what psg's projection left"))?
        }
        .simplify();
        solver.assert(&SmtFormula(cube.not()));
        cubes.push(cube);
    }
    Err(ProjectionFailure::CubeLimit(limit))
}

/// `tactic` applied to `goal`, stopped at the deadline of [`until`] (by the watcher of
/// the [`interruptible`] run); `None` when it fails, is interrupted or the deadline
/// passes first.
fn tactic_until_deadline(tactic: &Tactic, goal: &Goal) -> Option<z3::ApplyResult> {
    let deadline = deadline();
    if deadline.is_some_and(|deadline| Instant::now() >= deadline) {
        return None;
    }
    match stoppable_until(deadline, || tactic.apply(goal, None))? {
        (_, true) => None,
        (result, false) => result.ok(),
    }
}

/// `∃ vars. body` by z3's `qe` tactic (not its model-based projection), simplified;
/// `None` when the tactic fails or leaves a quantifier.
pub(super) fn eliminate_quantifier(vars: &[&Dynamic], body: &Bool) -> Option<Bool> {
    let bounds: Vec<&dyn Ast> = vars.iter().map(|var| *var as &dyn Ast).collect();
    let quantified = z3::ast::exists_const(&bounds, &[], body);
    let goal = Goal::new(false, false, false);
    goal.assert(&quantified);
    let tactic = Tactic::new("simplify").and_then(&Tactic::new("qe")).and_then(&Tactic::new("simplify"));
    let result = tactic_until_deadline(&tactic, &goal)?;
    let disjuncts: Vec<Bool> = result.list_subgoals().map(|subgoal| Bool::and(&subgoal.get_formulas())).collect();
    let eliminated = Bool::or(&disjuncts).simplify();
    (!has_quantifier(&eliminated)).then_some(eliminated)
}

/// `∃ vars. body`, with the quantifier eliminated by z3's `qe` tactic and the result
/// simplified. `None` when z3 fails (the caller reports it).
pub fn eliminate(vars: &[SmtVariable], body: &SmtFormula, timeout: Option<Duration>) -> Option<SmtFormula> {
    let body = &body.0;
    if vars.is_empty() {
        return Some(SmtFormula(body.simplify()));
    }
    let bounds: Vec<&dyn Ast> = vars.iter().map(|var| &var.0 as &dyn Ast).collect();
    let quantified = z3::ast::exists_const(&bounds, &[], body);
    let goal = Goal::new(false, false, false);
    goal.assert(&quantified);
    let mut tactic = Tactic::new("simplify").and_then(&Tactic::new("qe")).and_then(&Tactic::new("simplify"));
    if let Some(timeout) = limit_with_deadline(timeout) {
        tactic = tactic.try_for(timeout);
    }
    let result = tactic_until_deadline(&tactic, &goal)?;
    let mut disjuncts = Vec::new();
    for subgoal in result.list_subgoals() {
        let formulas = subgoal.get_formulas();
        disjuncts.push(Bool::and(&formulas));
    }
    let eliminated = Bool::or(&disjuncts).simplify();
    // The qe tactic leaves a quantifier in place when it cannot eliminate it.
    if has_quantifier(&eliminated) {
        return None;
    }
    Some(SmtFormula(eliminated))
}
