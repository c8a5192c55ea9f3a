//! The second opinion on the lowering: the game the engine solved against the game of
//! the model as written (`check::reference`, a second and independent lowering),
//! proved equivalent part by part with z3. A certificate is checked against the game
//! it was found for, so without this a lowering mistake (a frame conjunct too many, a
//! `turn == system` added to an `init` that mentions the turn) would be one the engine
//! and the checker share, and the checker would vouch for a wrong verdict.
//!
//! Each part (init, each environment branch's guard and update with the frame rule
//! applied, the whole environment transition with its invariants, each letter's system
//! guard, each sensor, each predicate sensor, each spec and the unsafe states) must be
//! equivalent in every state of the variables' domains: `a <=> b` valid. Syntactically
//! equal pairs are not asked; the rest are asked at once, as one disjunction of their
//! differences, and only when that is not unsatisfiable one by one, to name the part.
//! z3's `unknown` is [`Rejection::Unknown`], never "equal".

use std::time::Duration;

use crate::ir::{Formula, Game, Player, Sort, VarId};
use crate::smt::{Answer, Encoder, ModelValue, Phase, SmtFormula, SmtModel, SmtSolver};

use super::{Obligation, Rejection};

/// One part of the game, as both lowerings give it.
struct Part {
    /// "the initial condition", "environment branch 2's update", ...
    name: String,
    lowered: Formula,
    written: Formula,
    /// Whether the part reads next values (shown in a counterexample).
    transition: bool,
    /// For a branch's update: the branch's guard, under which frame differences are
    /// looked for when the part differs.
    branch_guard: Option<(Formula, Formula)>,
}

fn obligation(part: &str) -> Obligation {
    Obligation::LoweringAgrees { part: part.to_string() }
}

/// [`compare_lowerings`] against the reference lowering of the model, or, when the
/// model could not be lowered a second time (`Err` with why), the rejection that says so.
pub fn compare_with_reference(
    lowered: &Game,
    as_written: Result<&Game, &str>,
    timeout: Option<Duration>,
) -> Result<usize, Rejection> {
    match as_written {
        Ok(reference) => compare_lowerings(lowered, reference, timeout),
        Err(error) => Err(Rejection::failed(
            obligation("model"),
            format!("the model as written could not be lowered a second time: {error}"),
        )),
    }
}

/// Proves that `lowered` (the game the engine solves and the certificate is checked
/// against) and `as_written` (the reference lowering of the same model) are the same
/// game. Returns how many parts were compared. `timeout` bounds each solver call.
pub fn compare_lowerings(lowered: &Game, as_written: &Game, timeout: Option<Duration>) -> Result<usize, Rejection> {
    same_declarations(lowered, as_written)?;
    let parts = parts(lowered, as_written);
    let count = parts.len();
    let differing: Vec<&Part> = parts.iter().filter(|part| part.lowered != part.written).collect();
    if differing.is_empty() {
        return Ok(count);
    }
    crate::smt::in_fresh_context(|| {
        let mut encoder = Encoder::new(lowered);
        let solver = SmtSolver::new(Phase::Verification, timeout);
        solver.assert(&encoder.domain(0));
        solver.assert(&encoder.domain(1));
        let differences: Vec<SmtFormula> = differing
            .iter()
            .map(|part| encoder.formula(&part.lowered, 0, 1).iff(&encoder.formula(&part.written, 0, 1)).not())
            .collect();
        solver.push();
        solver.assert(&SmtFormula::or(&differences));
        let all = solver.check();
        solver.pop();
        if all == Answer::Unsat {
            return Ok(count);
        }
        for (part, difference) in differing.iter().zip(&differences) {
            solver.push();
            solver.assert(difference);
            let answer = solver.check();
            let model = solver.model();
            solver.pop();
            match answer {
                Answer::Unsat => {}
                Answer::Unknown(reason) => {
                    return Err(Rejection::Unknown { obligation: obligation(&part.name), reason })
                }
                Answer::Sat => {
                    let detail = match &part.branch_guard {
                        Some(guards) => frame_difference(&mut encoder, &solver, part, guards),
                        None => None,
                    };
                    let detail = detail.unwrap_or_else(|| match &model {
                        Some(model) => {
                            let holds = Encoder::truth(model, &encoder.formula(&part.lowered, 0, 1));
                            let state = describe_state(&mut encoder, model, part.transition);
                            let (yes, no) = if holds { ("holds", "does not") } else { ("does not hold", "does") };
                            format!("in {state} the lowered formula {yes} and the model as written {no}")
                        }
                        None => "z3 finds a state where they differ".to_string(),
                    });
                    return Err(Rejection::failed(
                        obligation(&part.name),
                        format!("the lowered {} differs from the model as written: {detail}", part.name),
                    ));
                }
            }
        }
        // The disjunction was not refuted at once (unknown), but every part was.
        Ok(count)
    })
}

/// The parts of the game that do not need the solver: names, enums, variables, Σ,
/// which inputs have sensors, and how many branches, specs and predicate sensors.
fn same_declarations(lowered: &Game, as_written: &Game) -> Result<(), Rejection> {
    let differs = |what: &str, detail: String| {
        Err(Rejection::failed(
            obligation(what),
            format!("the lowered {what} differ from the model as written: {detail}"),
        ))
    };
    if lowered.name != as_written.name {
        return differs("declarations", format!("the game is `{}`, not `{}`", lowered.name, as_written.name));
    }
    if lowered.enums != as_written.enums {
        return differs("declarations", "the enums differ".to_string());
    }
    if lowered.variables != as_written.variables {
        return differs("declarations", "the variables (names, types, roles or ranges) differ".to_string());
    }
    if lowered.alphabet != as_written.alphabet {
        return differs("declarations", "the alphabet (its letters or their order) differs".to_string());
    }
    let sensor_vars = |game: &Game| game.sensors.iter().map(|sensor| sensor.var).collect::<Vec<VarId>>();
    if sensor_vars(lowered) != sensor_vars(as_written) {
        return differs("declarations", "the inputs with sensors differ".to_string());
    }
    let sensor_names =
        |game: &Game| game.predicate_sensors.iter().map(|sensor| sensor.name.clone()).collect::<Vec<_>>();
    if sensor_names(lowered) != sensor_names(as_written) {
        return differs("declarations", "the predicate sensors differ".to_string());
    }
    if lowered.objective.name() != as_written.objective.name() {
        return differs(
            "declarations",
            format!(
                "one lowering has a {} objective and the other a {} one",
                lowered.objective.name(),
                as_written.objective.name()
            ),
        );
    }
    for (what, a, b) in [
        ("environment branches", lowered.environment.len(), as_written.environment.len()),
        ("specs", lowered.specs.len(), as_written.specs.len()),
        ("system guards", lowered.system_guards.len(), as_written.system_guards.len()),
    ] {
        if a != b {
            return differs("declarations", format!("{a} {what} where the model as written has {b}"));
        }
    }
    Ok(())
}

/// Every part that must be equivalent, in a fixed order.
fn parts(lowered: &Game, as_written: &Game) -> Vec<Part> {
    let part = |name: String, lowered: &Formula, written: &Formula, transition: bool| Part {
        name,
        lowered: lowered.clone(),
        written: written.clone(),
        transition,
        branch_guard: None,
    };
    let mut parts = vec![part("initial condition".to_string(), &lowered.init, &as_written.init, false)];
    for (index, (a, b)) in lowered.environment.iter().zip(&as_written.environment).enumerate() {
        let number = index + 1;
        parts.push(part(format!("guard of environment branch {number}"), &a.guard, &b.guard, false));
        parts.push(Part {
            branch_guard: Some((a.guard.clone(), b.guard.clone())),
            ..part(format!("environment branch {number}"), &a.update, &b.update, true)
        });
    }
    parts.push(part(
        "environment transition".to_string(),
        &lowered.environment_transition(),
        &as_written.environment_transition(),
        true,
    ));
    for (index, (a, b)) in lowered.system_guards.iter().zip(&as_written.system_guards).enumerate() {
        let letter = lowered.letter_name(&lowered.alphabet[index]);
        parts.push(part(format!("system guard of letter {letter}"), a, b, false));
    }
    // The system's moves with their updates (docs/semantics.md, "System updates"):
    // the frame of the inputs and the new values of the updated ones.
    if lowered.has_system_updates() || as_written.has_system_updates() {
        for index in 0..lowered.alphabet.len().min(as_written.alphabet.len()) {
            let letter = lowered.letter_name(&lowered.alphabet[index]);
            parts.push(part(
                format!("system move of letter {letter}"),
                &lowered.system_transition(index),
                &as_written.system_transition(index),
                true,
            ));
        }
    }
    for (a, b) in lowered.sensors.iter().zip(&as_written.sensors) {
        let name = &lowered.var(a.var).name;
        parts.push(part(format!("sensor condition of `{name}`"), &a.condition, &b.condition, false));
    }
    for (a, b) in lowered.predicate_sensors.iter().zip(&as_written.predicate_sensors) {
        parts.push(part(format!("predicate of sensor `{}`", a.name), &a.predicate, &b.predicate, false));
        parts.push(part(format!("condition of sensor `{}`", a.name), &a.condition, &b.condition, false));
    }
    for (index, (a, b)) in lowered.specs.iter().zip(&as_written.specs).enumerate() {
        parts.push(part(format!("spec {}", index + 1), a, b, false));
    }
    parts.push(part("unsafe states".to_string(), &lowered.unsafe_states(), &as_written.unsafe_states(), false));
    if let (Some(a), Some(b)) = (lowered.objective.goal(), as_written.objective.goal()) {
        parts.push(part(format!("{} goal", lowered.objective.name()), a, b, false));
    }
    parts
}

/// For a branch whose update differs: an input one lowering keeps (`x' == x` in every
/// move of the branch) and the other lets change, in words.
fn frame_difference(
    encoder: &mut Encoder,
    solver: &SmtSolver,
    part: &Part,
    (lowered_guard, written_guard): &(Formula, Formula),
) -> Option<String> {
    let game = encoder.game;
    let inputs: Vec<VarId> = game.inputs().collect();
    for var in inputs {
        let changes = |encoder: &mut Encoder, guard: &Formula, update: &Formula| {
            solver.push();
            solver.assert(&encoder.formula(guard, 0, 1));
            solver.assert(&encoder.formula(update, 0, 1));
            solver.assert(&encoder.equal_copies(var, 0, 1).not());
            let answer = solver.check();
            solver.pop();
            answer
        };
        let lowered = changes(encoder, lowered_guard, &part.lowered);
        let written = changes(encoder, written_guard, &part.written);
        let name = &game.var(var).name;
        match (lowered, written) {
            (Answer::Unsat, Answer::Sat) => {
                return Some(format!(
                    "it frames `{name}` (keeps `{name}' == {name}`), which the branch as written mentions primed and lets change"
                ))
            }
            (Answer::Sat, Answer::Unsat) => {
                return Some(format!(
                    "it lets `{name}` change, which the branch as written does not mention primed, so the frame rule keeps it"
                ))
            }
            _ => {}
        }
    }
    None
}

/// The state of a model, as the model writes values: `x = 1, u = a, turn = system`,
/// and with `transition` the next values too (`x' = 2`).
fn describe_state(encoder: &mut Encoder, model: &SmtModel, transition: bool) -> String {
    let game = encoder.game;
    let mut values = Vec::new();
    let copies: &[(u32, &str)] = if transition { &[(0, ""), (1, "'")] } else { &[(0, "")] };
    for &(copy, prime) in copies {
        for (index, variable) in game.variables.iter().enumerate() {
            let value = match (encoder.value(model, VarId(index), copy), variable.sort) {
                (ModelValue::Bool(value), _) => value.to_string(),
                (ModelValue::Num(value), _) => value.to_string(),
                (ModelValue::Enum(value), Sort::Enum(id)) => {
                    game.enums[id.0].values.get(value).cloned().unwrap_or_else(|| value.to_string())
                }
                (ModelValue::Enum(value), _) => value.to_string(),
            };
            values.push(format!("{}{prime} = {value}", variable.name));
        }
    }
    let turn = if Encoder::truth(model, &encoder.turn(0)) { Player::System } else { Player::Environment };
    values.push(format!("turn = {}", super::Turn::from(turn)));
    format!("the state {}", values.join(", "))
}
