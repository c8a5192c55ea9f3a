//! Quantifier elimination: the driver of model-based projection ([`project`] and its
//! variants: the loop of cubes, each psg's own projection at a model,
//! [`super::projection`], with no cap on exact cubes and a bound on those that fix a
//! variable to its model values), why one gives up
//! ([`ProjectionFailure`]), and z3's `qe` tactic ([`eliminate`]) under the run's
//! deadline.

use std::collections::BTreeSet;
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
/// formula as soon as no state is left.
///
/// There is no cap on the cubes: psg's projection of real variables and of integers
/// with coefficient ±1 ([`projection`]), and z3's `qe` tactic on what it leaves, have
/// finitely many results, so the loop ends, and only the run's deadline ([`until`],
/// which every check obeys) or the memory cap stops it sooner. The one projection that
/// is not exact, variables fixed to their values in the model where the `qe` tactic
/// failed, may have infinitely many results (an unbounded integer): at most
/// `model_value_limit` cubes may take it, past that the projection gives up
/// ([`ProjectionFailure::ModelValues`], naming the variables). Boolean variables are
/// fixed to their model values before the projection (finitely many). `None` when z3
/// answers unknown or the projection gives up.
///
/// [`until`]: super::until
pub fn project(
    vars: &[SmtVariable],
    body: &SmtFormula,
    phase: Phase,
    timeout: Option<Duration>,
    model_value_limit: usize,
) -> Option<SmtFormula> {
    project_explained(vars, body, phase, timeout, model_value_limit).ok()
}

/// Why a [`project`] gave up: never a property of the formula, only of the solver or
/// of the limit, so that callers report it as what it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ProjectionFailure {
    /// z3 answered unknown (its reason: a timeout, an interrupt, incompleteness).
    Unknown(String),
    /// More cubes than the limit fixed `variables` (as z3 prints them, `n#1`) to their
    /// values in the model, because neither psg nor z3's `qe` tactic could eliminate
    /// them (an integer with another coefficient than ±1 next to real variables, say).
    ModelValues { limit: usize, variables: Vec<String> },
    /// A model or a term psg cannot use (no model after sat, a value it cannot read).
    GaveUp(&'static str),
}

impl std::fmt::Display for ProjectionFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ProjectionFailure::Unknown(reason) => write!(f, "z3 answered unknown ({reason})"),
            ProjectionFailure::ModelValues { limit, variables } => write!(
                f,
                "the projection could not eliminate {} exactly, and more than {limit} cubes took its values one by one",
                variables.join(", ")
            ),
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
    model_value_limit: usize,
) -> Result<SmtFormula, ProjectionFailure> {
    project_with_explained(&SmtSolver::new(phase, timeout), vars, body, model_value_limit)
}

/// [`project`] in a scope of `solver` (with its time limit), which is as it was
/// afterwards: for callers that project many times, since making a solver costs z3
/// more than many of the checks in it.
pub fn project_with(
    solver: &SmtSolver,
    vars: &[SmtVariable],
    body: &SmtFormula,
    model_value_limit: usize,
) -> Option<SmtFormula> {
    project_with_explained(solver, vars, body, model_value_limit).ok()
}

/// [`project_with`], saying why it gave up.
pub fn project_with_explained(
    solver: &SmtSolver,
    vars: &[SmtVariable],
    body: &SmtFormula,
    model_value_limit: usize,
) -> Result<SmtFormula, ProjectionFailure> {
    solver.push();
    let projected = project_in_scope(solver, vars, body, model_value_limit);
    solver.pop();
    projected
}

fn project_in_scope(
    solver: &SmtSolver,
    vars: &[SmtVariable],
    body: &SmtFormula,
    model_value_limit: usize,
) -> Result<SmtFormula, ProjectionFailure> {
    solver.assert(body);
    let body = &body.0;
    let mut cubes: Vec<Bool> = Vec::new();
    let (booleans, numbers): (Vec<&Dynamic>, Vec<&Dynamic>) =
        vars.iter().map(|var| &var.0).partition(|var| var.as_bool().is_some());
    // The cubes that fixed variables to model values so far, and those variables.
    let mut by_value = 0;
    let mut fixed_by_value: BTreeSet<String> = BTreeSet::new();
    loop {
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
            let at_model = projection::project_at(&model, &numbers, &instantiated)
                .ok_or(ProjectionFailure::GaveUp("the projection could not read a value of the model"))?;
            if !at_model.by_value.is_empty() {
                by_value += 1;
                fixed_by_value.extend(at_model.by_value);
                if by_value > model_value_limit {
                    return Err(ProjectionFailure::ModelValues {
                        limit: model_value_limit,
                        variables: fixed_by_value.into_iter().collect(),
                    });
                }
            }
            at_model.cube
        }
        .simplify();
        solver.assert(&SmtFormula(cube.not()));
        cubes.push(cube);
    }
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

#[cfg(test)]
mod tests {
    use z3::ast::{Int, Real};

    use super::*;

    fn real(numerator: i64, denominator: i64) -> Real {
        Real::from_rational(numerator, denominator)
    }

    /// Whether `projected ⇔ ∃ vars. body` is valid, by z3 (with the quantifier).
    fn equivalent_to_quantified(projected: &SmtFormula, vars: &[SmtVariable], body: &SmtFormula) -> Answer {
        let bounds: Vec<&dyn Ast> = vars.iter().map(|var| &var.0 as &dyn Ast).collect();
        let quantified = z3::ast::exists_const(&bounds, &[], &body.0);
        let solver = SmtSolver::new(Phase::Refinement, None);
        solver.assert(&SmtFormula(projected.0.iff(&quantified).not()));
        solver.check()
    }

    fn disjuncts(formula: &SmtFormula) -> usize {
        let is_or = formula.0.safe_decl().is_ok_and(|decl| decl.kind() == z3::DeclKind::OR);
        if is_or {
            formula.0.children().len()
        } else {
            1
        }
    }

    /// Issue 26: the projection stopped at 500 cubes (refinement's limit) although it
    /// is exact and ends. ∃y. ⋁ᵢ (i ≤ y ≤ i + ½ ∧ x = y + i) for i < 600 is x in one of
    /// 600 disjoint intervals [2i, 2i + ½], so it needs at least 600 cubes (each is
    /// convex); with no model value allowed (a limit of 0) it is computed exactly.
    #[test]
    fn an_exact_projection_has_no_cube_limit() {
        crate::smt::in_fresh_context(|| {
            let (x, y) = (Real::new_const("x"), Real::new_const("y"));
            let cases: Vec<Bool> = (0..600)
                .map(|i| {
                    Bool::and(&[
                        real(2 * i, 2).le(&y),
                        y.le(real(2 * i + 1, 2)),
                        x.eq(Real::add(&[y.clone(), real(i, 1)])),
                    ])
                })
                .collect();
            let body = SmtFormula(Bool::or(&cases));
            let vars = vec![SmtVariable(Dynamic::from(y))];
            let projected = project_explained(&vars, &body, Phase::Refinement, None, 0)
                .unwrap_or_else(|failure| panic!("the projection gave up: {failure}"));
            assert!(disjuncts(&projected) >= 600, "{} cubes", disjuncts(&projected));
            assert_eq!(equivalent_to_quantified(&projected, &vars, &body), Answer::Unsat, "not equivalent");
        })
    }

    /// What is still bounded, and typed: ∃n. x = 2n over a real x and an integer n is
    /// "x is an even integer", which neither psg's projection (a real next to the
    /// integer) nor z3's `qe` tactic eliminates, so each cube fixes n to its value in
    /// the model (x = 2k for one k at a time, without end). Past the limit the
    /// projection gives up naming n, never as z3's unknown and never with a result.
    #[test]
    fn a_variable_fixed_to_model_values_is_bounded_and_named() {
        crate::smt::in_fresh_context(|| {
            let x = Real::new_const("x");
            let n = Int::new_const("n");
            let body = SmtFormula(x.eq(Real::mul(&[real(2, 1), n.to_real()])));
            let vars = vec![SmtVariable(Dynamic::from(n))];
            let failure = project_explained(&vars, &body, Phase::Refinement, None, 5);
            assert_eq!(
                failure.as_ref().err(),
                Some(&ProjectionFailure::ModelValues { limit: 5, variables: vec!["n".to_string()] })
            );
            let said = failure.err().map(|failure| failure.to_string()).unwrap_or_default();
            assert!(said.contains("could not eliminate n exactly") && said.contains("more than 5 cubes"), "{said}");
        })
    }
}
