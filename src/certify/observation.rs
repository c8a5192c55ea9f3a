//! Observation keys as formulas over one concrete state, and the check that a key is
//! a function of what the system observes there (the paper's Obs(v): the turn, the
//! outputs, which sensors report, and what the reporting sensors read).

use std::collections::BTreeSet;

use crate::ir::{Formula, Game, Role, VarId};

use super::ObservationKey;

fn literal(formula: Formula, value: bool) -> Formula {
    if value {
        formula
    } else {
        formula.negate()
    }
}

/// The formula over the current state that says the key holds. Fails when the key
/// names an input or sensor the model does not have.
pub fn key_formula(game: &Game, key: &ObservationKey<Formula>) -> Result<Formula, String> {
    let mut parts = Vec::new();
    for (name, value) in &key.observed {
        let sensor = game
            .sensors
            .iter()
            .find(|sensor| game.var(sensor.var).name == *name)
            .ok_or_else(|| format!("the key names `{name}`, which is not an input of the model"))?;
        parts.push(literal(sensor.condition.clone(), *value));
    }
    for (name, value) in &key.reporting {
        let sensor = predicate_sensor(game, name)?;
        parts.push(literal(sensor.condition.clone(), *value));
    }
    for (name, value) in &key.readings {
        let sensor = predicate_sensor(game, name)?;
        parts.push(literal(sensor.predicate.clone(), *value));
    }
    for fact in &key.facts {
        parts.push(literal(fact.formula.clone(), fact.value));
    }
    Ok(Formula::and(parts))
}

fn predicate_sensor<'g>(game: &'g Game, name: &str) -> Result<&'g crate::ir::PredicateSensor, String> {
    game.predicate_sensors
        .iter()
        .find(|sensor| sensor.name == name)
        .ok_or_else(|| format!("the key names sensor `{name}`, which the model does not have"))
}

/// Whether the key's truth is determined by the observation of a state: every reading
/// is of a sensor the key says reports, and every fact reads only outputs, the turn and
/// inputs the key says are observed. Then two states with the same observation agree
/// on every entry (the sensor entries are part of the observation; the others read
/// only observed values), so they agree on the key. The error names what is read
/// unobserved.
pub fn key_is_observable(game: &Game, key: &ObservationKey<Formula>) -> Result<(), String> {
    for name in key.readings.keys() {
        if key.reporting.get(name) != Some(&true) {
            return Err(format!("it uses the reading of sensor `{name}` without requiring that the sensor reports"));
        }
    }
    let observed: BTreeSet<VarId> =
        game.inputs().filter(|var| key.observed.get(&game.var(*var).name) == Some(&true)).collect();
    for fact in &key.facts {
        for (var, _) in fact.formula.variables() {
            if game.var(var).role == Role::Input && !observed.contains(&var) {
                return Err(format!(
                    "the fact `{}` reads `{}`, which the key does not require to be observed",
                    game.show(&fact.formula),
                    game.var(var).name
                ));
            }
        }
    }
    Ok(())
}

/// Whether two keys visibly contradict each other: some sensor entry or fact appears
/// in both with opposite values. Sound (no state can satisfy both), not complete; the
/// checker asks the solver when this finds nothing.
pub fn keys_clash(first: &ObservationKey<Formula>, second: &ObservationKey<Formula>) -> bool {
    let opposite = |a: &std::collections::BTreeMap<String, bool>, b: &std::collections::BTreeMap<String, bool>| {
        a.iter().any(|(name, value)| b.get(name).is_some_and(|other| other != value))
    };
    opposite(&first.observed, &second.observed)
        || opposite(&first.reporting, &second.reporting)
        || opposite(&first.readings, &second.readings)
        || first
            .facts
            .iter()
            .any(|fact| second.facts.iter().any(|other| other.formula == fact.formula && other.value != fact.value))
}
