//! Concrete dead ends: a state of a reachable environment knowledge set from which the
//! environment has no move. The system wins there (an environment with no move loses),
//! which is rarely what a modeller means, and the abstract game shows it only when a
//! whole knowledge set has no move: a set with one concrete dead end among states that
//! can move looks normal. This asks z3 for one such state, with "the environment can
//! move" computed once per game as ∃ next state. T₂ (quantifier elimination); [`report`]
//! gathers what a realizable verdict rests on, for the verdict line, the JSON and the
//! REPL, so that a win by dead ends is said in the verdict and not only in a warning.
//!
//! It also makes the stricter reading, `--dead-ends system-loses`, a game of its own:
//! [`system_loses`] adds the spec `always not (turn == environment && !CanMove)`, so
//! that every engine and the explicit solver see dead ends as unsafe without knowing
//! of the option. The certificate says which reading it is for, and the checker proves
//! that a controller's environment can move by itself (`certify::environment_moves`),
//! without this spec.

use std::time::{Duration, Instant};

use crate::abstraction::{AbstractGame, Predicates};
use crate::ir::eval::Value;
use crate::ir::{Formula, Game, Player, Time};
use crate::smt::{self, Answer, Encoder, Phase, SmtFormula, SmtSolver};

/// Cubes of the projection of the environment's move that may fix variables psg cannot
/// eliminate exactly to their model values before z3's `qe` is asked instead.
const MODEL_VALUE_CUBES: usize = 2_000;

/// The most time a search for a concrete dead end after a verdict may take: it only
/// qualifies the verdict.
pub const DEAD_END_SECONDS: u64 = 2;

/// What a search for a concrete dead end found.
#[derive(Debug, Clone, PartialEq)]
pub enum Search {
    /// A state with no environment move.
    Found(Vec<Value>),
    /// z3 showed there is none where it looked.
    None,
    /// z3 could not tell (its time budget, an unknown, a projection that gave up), or
    /// there was nowhere to look (no abstract game and no controller).
    Undecided,
    /// Not looked for (`--no-dead-end-search`, or no realizable verdict).
    NotRun,
}

/// What a realizable verdict under `env-loses` rests on, for the verdict line, the
/// JSON and the REPL: the abstract game's environment sets with no move at all, and a
/// concrete dead end among the states the system may be in.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Environment knowledge sets of the last abstract game with no move.
    pub abstract_states: usize,
    pub search: Search,
    /// Where the search looked, in words.
    pub place: &'static str,
}

impl Report {
    /// Whether the system's win may use dead ends: a concrete one was found, or a whole
    /// abstract environment set has no move.
    pub fn verdict_rests_on_them(&self) -> bool {
        self.abstract_states > 0 || matches!(self.search, Search::Found(_))
    }

    /// The verdict's qualification, `None` when it does not rest on dead ends: "by
    /// environment dead ends: …".
    pub fn qualification(&self, game: &Game) -> Option<String> {
        if !self.verdict_rests_on_them() {
            return None;
        }
        let example = match &self.search {
            Search::Found(state) => format!(" (e.g. {})", state_text(game, state)),
            _ => String::new(),
        };
        let place = match (&self.search, self.abstract_states) {
            (Search::Found(_), _) => self.place.to_string(),
            (_, count) => format!("{count} abstract state{}", if count == 1 { "" } else { "s" }),
        };
        Some(format!(
            "by environment dead ends: the environment has no move from {place}{example} and loses there; `--dead-ends system-loses` counts them against the system"
        ))
    }
}

/// A concrete state as `x = 4, u = right`.
pub fn state_text(game: &Game, state: &[Value]) -> String {
    state
        .iter()
        .enumerate()
        .map(|(var, value)| format!("{} = {}", game.variables[var].name, value_text(game, var, value)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A value as the model writes it.
pub fn value_text(game: &Game, var: usize, value: &Value) -> String {
    match (value, game.variables[var].sort) {
        (Value::Enum(index), crate::ir::Sort::Enum(id)) => {
            game.enums[id.0].values.get(*index).cloned().unwrap_or_else(|| index.to_string())
        }
        (Value::Bool(b), _) => b.to_string(),
        (Value::Num(q), _) => q.to_string(),
        (Value::Enum(index), _) => index.to_string(),
    }
}

/// The dead ends of a realizable verdict of `engine` under `env-loses`: the abstract
/// count, and one concrete search of at most `budget` (a deadline for the whole
/// search, not a limit per call: its projection makes up to 2,000 checks). The caller
/// runs it inside `smt::interruptible` when it should stop on an interrupt.
pub fn report(engine: &super::Engine, budget: Duration) -> Report {
    let abstract_states = engine.last_game.as_ref().map_or(0, |game| game.dead_ends);
    let controller = match &engine.certificate {
        Some(crate::certify::Certificate { evidence: crate::certify::Evidence::Realizable { controller }, .. }) => {
            Some(controller)
        }
        _ => None,
    };
    let deadline = Instant::now() + budget;
    let (search, place) = smt::until(Some(deadline), || match (&engine.last_game, controller) {
        _ if budget.is_zero() => (Search::Undecided, ""),
        (Some(abstract_game), _) => (
            find(&engine.game, &engine.predicates, abstract_game, Some(budget)),
            "some states of a reachable knowledge set",
        ),
        (None, Some(controller)) => {
            (find_in_controller(&engine.game, controller, Some(budget)), "some states the controller reaches")
        }
        (None, None) => (Search::Undecided, ""),
    });
    Report { abstract_states, search, place }
}

/// One concrete environment state with no move, in some environment knowledge set of
/// `abstract_game` (an unsafe set counts by its unsafe vectors only, as it is kept).
pub fn find(game: &Game, predicates: &Predicates, abstract_game: &AbstractGame, timeout: Option<Duration>) -> Search {
    let reachable = Formula::or(
        abstract_game
            .sets
            .iter()
            .filter(|set| set.player == Player::Environment)
            .flat_map(|set| &set.vectors)
            .map(|bits| crate::abstraction::vector_formula(predicates, bits)),
    );
    find_in(game, &reachable, timeout)
}

/// The same for a controller (the symbolic engine's): a state of one of its
/// environment memory states with no environment move.
pub fn find_in_controller(
    game: &Game,
    controller: &crate::certify::Controller<Formula>,
    timeout: Option<Duration>,
) -> Search {
    let reachable = Formula::or(
        controller
            .states
            .iter()
            .filter(|state| state.turn == crate::certify::Turn::Environment)
            .map(|state| state.formula.clone()),
    );
    find_in(game, &reachable, timeout)
}

/// The spec `turn == environment ∧ ¬∃s'. T₂(s, s')` that `system-loses` adds: the
/// environment states with no move, which the system then must avoid. `CanMove` is
/// computed as [`find`] computes it (psg's projection, z3's `qe` where that gives up)
/// and read back as IR; `Err` says why it could not be. The certificate checker does
/// not trust it for controllers (`certify::environment_moves`).
pub fn dead_end_spec(game: &Game, timeout: Option<Duration>) -> Result<Formula, String> {
    smt::in_fresh_context(|| {
        let mut encoder = Encoder::new(game);
        let can_move = can_move(&mut encoder, game, timeout)
            .ok_or_else(|| "the environment's move could not be projected onto the current state".to_string())?;
        let can_move = encoder.decode(&can_move, 0)?;
        Ok(Formula::and([Formula::Turn(Player::Environment), can_move.negate()]))
    })
}

/// `game` under `--dead-ends system-loses`: the same game with [`dead_end_spec`] as
/// one more `always not`.
pub fn system_loses(mut game: Game, timeout: Option<Duration>) -> Result<Game, String> {
    let spec = dead_end_spec(&game, timeout)?;
    game.specs.push(spec);
    Ok(game)
}

/// `CanMove = ∃s'. T₂(s, s')` over copy 0: psg's own model-based projection first
/// (exact, and fast on linear real arithmetic: Cinderella's move took z3's `qe` past
/// the 2 s budget), z3's quantifier elimination where it gives up; `None` when both do.
fn can_move(encoder: &mut Encoder, game: &Game, timeout: Option<Duration>) -> Option<SmtFormula> {
    let (current, next) = (0, 1);
    let transition = encoder.formula(&game.environment_transition(), current, next);
    let moves = SmtFormula::and(&[transition, encoder.domain(next)]);
    let next_vars = encoder.variables(next);
    smt::project(&next_vars, &moves, Phase::Verification, timeout, MODEL_VALUE_CUBES)
        .or_else(|| smt::eliminate(&next_vars, &moves, timeout))
}

/// An environment state in `reachable` with no move.
fn find_in(game: &Game, reachable: &Formula, timeout: Option<Duration>) -> Search {
    if *reachable == Formula::Const(false) {
        return Search::None;
    }
    smt::in_fresh_context(|| {
        let mut encoder = Encoder::new(game);
        let current = 0;
        let Some(can_move) = can_move(&mut encoder, game, timeout) else {
            return Search::Undecided;
        };
        let solver = SmtSolver::new(Phase::Verification, timeout);
        solver.assert(&encoder.formula(reachable, current, current));
        solver.assert(&encoder.formula(&game.invariant(Time::Current), current, current));
        solver.assert(&encoder.domain(current));
        solver.assert(&can_move.not());
        match solver.check() {
            Answer::Sat => match solver.model() {
                Some(model) => Search::Found(encoder.state(&model, current)),
                None => Search::Undecided,
            },
            Answer::Unsat => Search::None,
            Answer::Unknown(_) => Search::Undecided,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solved(source: &str) -> super::super::Engine {
        let (_, checked) = crate::check::check_source(source);
        let mut engine = super::super::Engine::new(checked.game.expect("the model checks"), Default::default());
        engine.run();
        engine
    }

    /// The blind robot wins by pushing into the end of its range: the report finds the
    /// dead end and qualifies the verdict; with no time it cannot tell, and says nothing
    /// it does not know.
    #[test]
    fn the_report_finds_the_blind_robots_dead_end_and_qualifies_the_verdict() {
        let engine = solved(include_str!("../../examples/blind_robot.psg"));
        assert_eq!(engine.verdict.as_ref().map(|verdict| verdict.name()), Some("realizable"));
        let found = report(&engine, Duration::from_secs(DEAD_END_SECONDS));
        let Search::Found(state) = &found.search else { panic!("no dead end found: {found:?}") };
        assert_eq!(state_text(&engine.game, state), "x = 4, u = right");
        let qualification = found.qualification(&engine.game).expect("the verdict rests on dead ends");
        assert!(qualification.starts_with("by environment dead ends:"), "{qualification}");
        assert!(qualification.contains("(e.g. x = 4, u = right)"), "{qualification}");
        let rushed = report(&engine, Duration::ZERO);
        assert_eq!(rushed.search, Search::Undecided);
        assert_eq!(rushed.qualification(&engine.game), None);
    }

    /// Under `system-loses` the dead ends are unsafe: the spec names the environment's
    /// states with no move, and the robot's game becomes unrealizable.
    #[test]
    fn system_loses_makes_the_dead_end_unsafe() {
        let (_, checked) = crate::check::check_source(include_str!("../../examples/blind_robot.psg"));
        let game = checked.game.expect("the model checks");
        let strict = system_loses(game.clone(), None).expect("the move projects");
        assert_eq!(strict.specs.len(), game.specs.len() + 1);
        let mut engine = super::super::Engine::new(strict, Default::default());
        assert_eq!(engine.run().name(), "unrealizable");
    }
}
