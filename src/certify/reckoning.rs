//! Reckoned inputs (dead reckoning): an input the system does not observe, or observes
//! only sometimes, whose value it can nevertheless work out from the initial condition
//! and from everything it has observed. Neider's follower does not see its own robot's
//! `y0`, but `y0` starts at 0 and changes only by the follower's own moves.
//!
//! A set H of inputs is *reckoned* when two states that look the same to a system that
//! also sees H always have the same values of H after one more observation:
//! - **initially**: two initial states with one observation (of the model's sensors)
//!   agree on H;
//! - **after every move**: from two states of one turn that agree on what the system
//!   observes and on H, one move each (the same letter for a system move: the system
//!   sees its outputs), landing in two states with one observation, the landing states
//!   agree on H.
//!
//! Then, by induction over a play, H's values are a function of the observations so
//! far: a controller that reads H (the game with H observed always,
//! [`Game::with_observed`]) is one that reads only observations and remembers them,
//! so each verdict of that game is the model's. (A refutation would stand without
//! this, since the system sees more there; a controller needs it.) Each condition is
//! one solver query over four copies of the variables (s, its successor, s̃, its
//! successor): exact, with no abstraction, and also written as SMT-LIB for a second
//! solver.
//!
//! The engine looks for the largest reckoned set ([`largest`]); the checker
//! ([`check`]) proves the set a certificate names.

use std::time::Duration;

use crate::ir::{Formula, Game, Player, Time, VarId};
use crate::smt::{Answer, Encoder, Phase, SmtSolver};

use super::controller::{Expect, Obligations, Query};
use super::knowledge::{same_observation, same_value};
use super::{Obligation, Rejection};

/// The three kinds of query, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    Initially,
    SystemMove,
    EnvironmentMove,
}

impl Step {
    fn obligation(self) -> Obligation {
        Obligation::Reckoned {
            after: match self {
                Step::Initially => "initially",
                Step::SystemMove => "after a system move",
                Step::EnvironmentMove => "after an environment move",
            },
        }
    }
}

/// Copies: 0 a state, 1 its successor, 2 a second state, 3 its successor.
const FIRST: (u32, u32) = (0, 1);
const SECOND: (u32, u32) = (2, 3);

/// The queries that show `reckoned` reckoned in `game` (its sensors as the model
/// states them), each expected unsatisfiable, with the copy pair whose H must agree.
fn step_queries(game: &Game, reckoned: &[VarId]) -> Vec<(Step, Query, (u32, u32))> {
    let differ = Formula::or(reckoned.iter().map(|&var| same_value(game, var).negate()));
    let seen = same_observation(game);
    let seen_with_reckoned = same_observation(&game.with_observed(reckoned));
    let query = |step: Step, parts| Query { obligation: step.obligation(), parts, expect: Expect::Unsat, keys: None };
    let mut out = Vec::new();
    // The turn is observed: both initial states have the same one.
    for player in [Player::System, Player::Environment] {
        let parts = vec![
            (game.init.clone(), FIRST.0, FIRST.0),
            (Formula::Turn(player), FIRST.0, FIRST.0),
            (game.init.clone(), SECOND.0, SECOND.0),
            (Formula::Turn(player), SECOND.0, SECOND.0),
            (seen.clone(), FIRST.0, SECOND.0),
            (differ.clone(), FIRST.0, SECOND.0),
        ];
        out.push((Step::Initially, query(Step::Initially, parts), (FIRST.0, SECOND.0)));
    }
    let system_move = Formula::or((0..game.alphabet.len()).map(|letter| game.system_transition(letter)));
    for (step, player, transition) in [
        (Step::SystemMove, Player::System, system_move),
        (Step::EnvironmentMove, Player::Environment, game.environment_transition()),
    ] {
        let mut parts = Vec::new();
        for (now, next) in [FIRST, SECOND] {
            parts.push((Formula::Turn(player), now, now));
            parts.push((Formula::Turn(player).negate(), next, next));
            parts.push((transition.clone(), now, next));
        }
        // Outputs are observed, so the landing states' agreement includes the letter.
        parts.push((seen_with_reckoned.clone(), FIRST.0, SECOND.0));
        parts.push((seen.clone(), FIRST.1, SECOND.1));
        parts.push((differ.clone(), FIRST.1, SECOND.1));
        out.push((step, query(step, parts), (FIRST.1, SECOND.1)));
    }
    out
}

/// The solver queries of `reckoned`'s proof, for SMT-LIB files.
pub fn queries(game: &Game, reckoned: &[VarId]) -> Vec<Query> {
    if reckoned.is_empty() {
        return Vec::new();
    }
    step_queries(game, reckoned).into_iter().map(|(_, query, _)| query).collect()
}

/// Resolves the names a certificate gives: inputs of the model, each once, none
/// observed always already (that would say nothing).
pub fn resolve(game: &Game, names: &[String]) -> Result<Vec<VarId>, Rejection> {
    let mut vars = Vec::with_capacity(names.len());
    for name in names {
        let malformed = |detail: String| Rejection::failed(Obligation::WellFormed, detail);
        let var = game
            .var_named(name)
            .filter(|&var| game.var(var).role == crate::ir::Role::Input)
            .ok_or_else(|| malformed(format!("`reckoned` names `{name}`, which is no input of the model")))?;
        if vars.contains(&var) {
            return Err(malformed(format!("`reckoned` names `{name}` twice")));
        }
        if game.always_observed(var) {
            return Err(malformed(format!("`reckoned` names `{name}`, which the model observes always")));
        }
        vars.push(var);
    }
    Ok(vars)
}

/// Proves `reckoned` reckoned in `game`; returns how many obligations that took.
pub fn check(game: &Game, reckoned: &[VarId], timeout: Option<Duration>) -> Result<usize, Rejection> {
    if reckoned.is_empty() {
        return Ok(0);
    }
    let plan = queries(game, reckoned);
    crate::smt::in_fresh_context(|| {
        let mut solver = Obligations::new(game, timeout);
        solver.discharge_all(&plan)?;
        Ok(plan.len())
    })
}

/// The inputs that may be reckoned, by what the model says of them: not observed
/// always, mentioned by `init` (an input `init` leaves free has many initial values
/// with one observation), and constrained after every environment branch (a branch
/// that leaves it free gives it any value unseen). The rest cannot be reckoned, and
/// leaving them out keeps the queries small (a model with 10,000 inputs nothing reads).
fn candidates(game: &Game) -> Vec<VarId> {
    let mentions = |formula: &Formula, var: VarId, time: Time| {
        let mut found = false;
        formula.for_each_var(&mut |seen, at| found |= seen == var && at == time);
        found
    };
    game.inputs()
        .filter(|&var| !game.always_observed(var))
        .filter(|&var| mentions(&game.init, var, Time::Current))
        .filter(|&var| game.environment.iter().all(|branch| mentions(&branch.update, var, Time::Next)))
        .collect()
}

/// Why the search could not finish: z3 answered unknown (with its reason).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Undecided(pub String);

/// The largest set of reckoned inputs among those not observed always, in declaration
/// order. Reckoned sets are closed under union (a variable determined with the help of
/// some of them is determined with the help of more), so there is a largest; the search
/// starts from every candidate and drops the inputs on which a counterexample's two
/// landing states disagree, which no reckoned set can contain (its inputs agree before
/// the move, so they agree after it), until no query has a counterexample.
pub fn largest(game: &Game, timeout: Option<Duration>) -> Result<Vec<VarId>, Undecided> {
    let deadline = timeout.and_then(|timeout| std::time::Instant::now().checked_add(timeout));
    let mut reckoned = candidates(game);
    // No candidate, no solver: a fresh z3 context costs more than a small game's run.
    if reckoned.is_empty() {
        return Ok(reckoned);
    }
    crate::smt::in_fresh_context(|| {
        let mut encoder = Encoder::new(game);
        while !reckoned.is_empty() {
            let mut dropped = Vec::new();
            for (_, query, (a, b)) in step_queries(game, &reckoned) {
                if crate::smt::past_deadline() || deadline.is_some_and(|deadline| std::time::Instant::now() >= deadline)
                {
                    return Err(Undecided("timeout".to_string()));
                }
                let solver = SmtSolver::new(Phase::Abstraction, timeout);
                for copy in 0..4 {
                    solver.assert(&encoder.domain(copy));
                    solver.assert(&encoder.formula(&game.invariant(Time::Current), copy, copy));
                }
                for (formula, current, next) in &query.parts {
                    solver.assert(&encoder.formula(formula, *current, *next));
                }
                match solver.check() {
                    Answer::Unsat => {}
                    Answer::Unknown(reason) => return Err(Undecided(reason)),
                    Answer::Sat => {
                        let model = solver.model().ok_or_else(|| Undecided("z3 gave no model".to_string()))?;
                        let (first, second) = (encoder.state(&model, a), encoder.state(&model, b));
                        dropped.extend(reckoned.iter().copied().filter(|var| first[var.0] != second[var.0]));
                        if dropped.is_empty() {
                            return Err(Undecided("z3's model shows no input that differs".to_string()));
                        }
                        break;
                    }
                }
            }
            if dropped.is_empty() {
                break;
            }
            reckoned.retain(|var| !dropped.contains(var));
        }
        Ok(reckoned)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn game(source: &str) -> Game {
        crate::check::check_source(source).1.game.expect("the model checks")
    }

    fn names(game: &Game, vars: &[VarId]) -> Vec<String> {
        vars.iter().map(|&var| game.var(var).name.clone()).collect()
    }

    fn largest_names(source: &str) -> Vec<String> {
        let game = game(source);
        names(&game, &largest(&game, None).expect("z3 decides these"))
    }

    /// A robot whose `y` the system does not see: it starts at 0 and moves only as the
    /// system says. `z` is hidden and the environment sets it freely; `w` copies `z`,
    /// so it is as unknown; `k` follows `y` one move behind (the environment copies
    /// it), so it is known once `y` is.
    const ROBOT: &str = "\
game robot
enum Step { stay, up }
input y: int
input z: int
input w: int
input k: int
input seen: int
output u: Step
observe y never
observe z never
observe w never
observe k never
observe seen always
init y == 0 && k == 0 && w == 0
system { when u == up: y' == y + 1 }
environment { when true: k' == y && w' == z }
always not seen > y + 5
";

    #[test]
    fn reckoned_inputs_are_those_the_initial_condition_and_the_moves_determine() {
        assert_eq!(largest_names(ROBOT), ["y", "k"]);
        let game = game(ROBOT);
        let y_and_k: Vec<VarId> = ["y", "k"].iter().map(|name| game.var_named(name).unwrap()).collect();
        assert_eq!(check(&game, &y_and_k, None), Ok(4));
    }

    #[test]
    fn an_input_the_environment_sets_or_that_starts_unknown_is_not_reckoned() {
        let game = game(ROBOT);
        for name in ["z", "w"] {
            let var = game.var_named(name).unwrap();
            let Err(Rejection::Failed { obligation, .. }) = check(&game, &[var], None) else {
                panic!("`{name}` is not reckoned")
            };
            // `z` starts unknown, `w` is set from it.
            let after = if name == "z" { "initially" } else { "after an environment move" };
            assert_eq!(obligation, Obligation::Reckoned { after });
        }
        // Unknown from the start: `y` without its initial value.
        let unknown_source = ROBOT.replace("init y == 0 && ", "init ");
        assert_eq!(largest_names(&unknown_source), Vec::<String>::new());
        let unknown = super::tests::game(&unknown_source);
        let y = unknown.var_named("y").unwrap();
        let Err(Rejection::Failed { obligation, .. }) = check(&unknown, &[y], None) else { panic!("y starts unknown") };
        assert_eq!(obligation, Obligation::Reckoned { after: "initially" });
    }

    #[test]
    fn an_input_set_from_what_the_system_does_not_see_is_not_reckoned() {
        // The system's move copies the hidden `z` into `y`.
        let source = ROBOT.replace("y' == y + 1", "y' == z");
        let game = game(&source);
        assert_eq!(largest_names(&source), Vec::<String>::new());
        let y = game.var_named("y").unwrap();
        let Err(Rejection::Failed { obligation, .. }) = check(&game, &[y], None) else { panic!("y is copied from z") };
        assert_eq!(obligation, Obligation::Reckoned { after: "after a system move" });
    }

    #[test]
    fn a_sometimes_observed_input_is_reckoned_when_its_readings_decide_it() {
        // `z` is seen when it is positive, and the environment may only keep it or make
        // it positive: each change is seen, and it starts known.
        let source = "\
game sometimes
enum Unit { go }
input z: int
output u: Unit
observe z when z > 0
init z == 0
environment { when true: z' == z || z' > 0 }
always not z < 0
";
        assert_eq!(largest_names(source), ["z"]);
        // It may also become negative unseen: then not.
        let unseen = source.replace("z' == z || z' > 0", "z' == z || z' > 0 || z' == -1");
        assert_eq!(largest_names(&unseen), Vec::<String>::new());
    }

    #[test]
    fn the_certificate_names_are_resolved_strictly() {
        let game = game(ROBOT);
        let names = |list: &[&str]| list.iter().map(|name| name.to_string()).collect::<Vec<_>>();
        for (list, detail) in [
            (names(&["nothing"]), "no input of the model"),
            (names(&["u"]), "no input of the model"),
            (names(&["y", "y"]), "twice"),
            (names(&["seen"]), "observes always"),
        ] {
            let Err(Rejection::Failed { obligation, detail: said }) = resolve(&game, &list) else {
                panic!("{list:?} resolved")
            };
            assert_eq!(obligation, Obligation::WellFormed);
            assert!(said.contains(detail), "{said}");
        }
        assert_eq!(resolve(&game, &names(&["k", "y"])).map(|vars| vars.len()), Ok(2));
    }
}
