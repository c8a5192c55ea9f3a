//! Reading a certificate's formulas (psg syntax) against the model: every formula is
//! appended to the model's source as one more specification, the whole is checked
//! once, and the lowered specifications are read back in order. So a certificate's
//! formulas mean exactly what the same text means in the model, names, definitions and
//! constants included.

use crate::check::check_source;
use crate::diagnostic::{render, Colour, Severity};
use crate::ir::Formula;

use super::{Certificate, Controller, Edge, Evidence, Fact, MemoryState, ObservationKey};

/// A certificate formula that does not check against the model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LoweringError {
    /// Where the formula is, e.g. "memory state 3".
    pub place: String,
    pub formula: String,
    /// The checker's diagnostics, rendered without colour.
    pub diagnostics: String,
}

impl std::fmt::Display for LoweringError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the formula of {} does not check against the model: {}\n{}",
            self.place, self.formula, self.diagnostics
        )
    }
}

/// The certificate with its formulas lowered against the model whose source is
/// `source` (which must check without errors).
pub fn lower_certificate(source: &str, certificate: &Certificate) -> Result<Certificate<Formula>, LoweringError> {
    let mut texts: Vec<(String, &str)> = Vec::new();
    if let Evidence::Realizable { controller } = &certificate.evidence {
        collect_keys(&controller.initial, "the initial choice", &mut texts);
        for state in &controller.states {
            texts.push((format!("memory state {}", state.id), &state.formula));
            collect_keys(&state.successors, &format!("memory state {}", state.id), &mut texts);
        }
    }
    let lowered = lower_all(source, &texts)?;
    let mut lowered = lowered.into_iter();
    let mut next = || lowered.next().unwrap_or(Formula::Const(false));
    let evidence = match &certificate.evidence {
        Evidence::Realizable { controller } => {
            let initial = lower_edges(&controller.initial, &mut next);
            let states = controller
                .states
                .iter()
                .map(|state| {
                    let formula = next();
                    MemoryState {
                        id: state.id,
                        turn: state.turn,
                        formula,
                        letter: state.letter.clone(),
                        successors: lower_edges(&state.successors, &mut next),
                    }
                })
                .collect();
            Evidence::Realizable { controller: Controller { initial, states } }
        }
        Evidence::Unrealizable { counter_strategy } => {
            Evidence::Unrealizable { counter_strategy: counter_strategy.clone() }
        }
    };
    Ok(Certificate {
        format: certificate.format.clone(),
        version: certificate.version,
        model: certificate.model.clone(),
        evidence,
    })
}

fn collect_keys<'c>(edges: &'c [Edge], place: &str, texts: &mut Vec<(String, &'c str)>) {
    for (index, edge) in edges.iter().enumerate() {
        for fact in &edge.observation.facts {
            texts.push((format!("a fact of key {index} of {place}"), &fact.formula));
        }
    }
}

fn lower_edges(edges: &[Edge], next: &mut impl FnMut() -> Formula) -> Vec<Edge<Formula>> {
    edges
        .iter()
        .map(|edge| Edge {
            observation: ObservationKey {
                observed: edge.observation.observed.clone(),
                reporting: edge.observation.reporting.clone(),
                readings: edge.observation.readings.clone(),
                facts: edge.observation.facts.iter().map(|fact| Fact { formula: next(), value: fact.value }).collect(),
            },
            state: edge.state,
        })
        .collect()
}

/// Lowers every text, in order, in one check of the model with the texts appended.
fn lower_all(source: &str, texts: &[(String, &str)]) -> Result<Vec<Formula>, LoweringError> {
    let (_, original) = check_source(source);
    let Some(game) = original.game else {
        return Err(LoweringError {
            place: "the model".to_string(),
            formula: String::new(),
            diagnostics: "the model has errors".to_string(),
        });
    };
    if texts.is_empty() {
        return Ok(Vec::new());
    }
    let before = game.specs.len();
    let mut augmented = String::with_capacity(source.len() + texts.iter().map(|(_, t)| t.len() + 16).sum::<usize>());
    augmented.push_str(source);
    let mut starts = Vec::with_capacity(texts.len());
    for (_, text) in texts {
        augmented.push_str("\nalways not (");
        starts.push(augmented.len());
        augmented.push_str(text);
        augmented.push_str("\n)");
    }
    augmented.push('\n');
    let (_, checked) = check_source(&augmented);
    let errors: Vec<_> = checked.diagnostics.iter().filter(|d| d.severity == Severity::Error).cloned().collect();
    if let Some(first) = errors.first() {
        // Name the formula the first error points into.
        let at = first.span().start;
        let index = starts.iter().rposition(|start| *start <= at).unwrap_or(0);
        let (place, text) = &texts[index];
        return Err(LoweringError {
            place: place.clone(),
            formula: text.to_string(),
            diagnostics: render(&errors[..1], "<certificate>", &augmented, Colour::Plain),
        });
    }
    match checked.game {
        Some(augmented_game) if augmented_game.specs.len() == before + texts.len() => {
            Ok(augmented_game.specs[before..].to_vec())
        }
        _ => Err(LoweringError {
            place: "the certificate".to_string(),
            formula: String::new(),
            diagnostics: "its formulas could not be lowered".to_string(),
        }),
    }
}
