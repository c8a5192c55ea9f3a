//! Reading a certificate's formulas (psg syntax) against the model: each formula is
//! parsed on its own as one expression and lowered against the model's scope
//! ([`crate::check::ModelScope`]), as a specification's formula would be. So a
//! certificate's formulas mean what the same text means in the model (names,
//! definitions and constants included), and a formula can only be a formula: text
//! that would declare something, or close the expression and go on, does not parse.
//! (Formulas used to be pasted into the model's source, and a pasted declaration of
//! an input made the checker index past the game's variables.)

use crate::check::ModelScope;
use crate::diagnostic::{render, Colour};
use crate::ir::Formula;

use super::read::{formula_too_deep, formula_too_large};
use super::{
    Certificate, Controller, Edge, Evidence, Fact, KnowledgeNode, KnowledgeStrategy, MemoryState, ObservationKey,
};

/// A certificate formula that does not check against the model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LoweringError {
    /// Where the formula is in the certificate, as a JSON path:
    /// `controller.states[3].successors[0].observation.facts[1].formula`.
    pub place: String,
    pub formula: String,
    /// The checker's diagnostics, rendered without colour against the formula's text
    /// (named by `place`, so positions are line:column in the formula); for a limit,
    /// which one.
    pub diagnostics: String,
    /// Whether the formula is over a limit of the reader (its size or nesting)
    /// rather than wrong.
    pub limit: bool,
}

impl std::fmt::Display for LoweringError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.formula.is_empty() {
            return write!(f, "{}: {}", self.place, self.diagnostics);
        }
        // A formula near the size limit is not printed whole.
        let shown: String = self.formula.chars().take(200).collect();
        let cut = if shown.len() < self.formula.len() { "…" } else { "" };
        write!(
            f,
            "the formula at {} does not check against the model: {shown:?}{cut}\n{}",
            self.place, self.diagnostics
        )
    }
}

/// The certificate with its formulas lowered against the model whose source is
/// `source` (which must check without errors).
pub fn lower_certificate(source: &str, certificate: &Certificate) -> Result<Certificate<Formula>, LoweringError> {
    let Some(scope) = ModelScope::new(source) else {
        return Err(LoweringError {
            place: "the model".to_string(),
            formula: String::new(),
            diagnostics: "the model has errors".to_string(),
            limit: false,
        });
    };
    let lower = |place: String, text: &str| -> Result<Formula, LoweringError> {
        if let Some(reason) = formula_too_large(text) {
            return Err(LoweringError { place, formula: String::new(), diagnostics: reason, limit: true });
        }
        scope.formula(text).map_err(|diagnostics| {
            if diagnostics.iter().any(|diagnostic| diagnostic.code == "E0006") {
                return LoweringError {
                    place: place.clone(),
                    formula: String::new(),
                    diagnostics: formula_too_deep(),
                    limit: true,
                };
            }
            LoweringError {
                diagnostics: render(&diagnostics[..diagnostics.len().min(1)], &place, text, Colour::Plain),
                place,
                formula: text.to_string(),
                limit: false,
            }
        })
    };
    let evidence = match &certificate.evidence {
        Evidence::Realizable { controller } => {
            let initial = lower_edges(&controller.initial, "controller.initial", &lower)?;
            let mut states = Vec::with_capacity(controller.states.len());
            for (index, state) in controller.states.iter().enumerate() {
                let at = format!("controller.states[{index}]");
                states.push(MemoryState {
                    id: state.id,
                    turn: state.turn,
                    formula: lower(format!("{at}.formula"), &state.formula)?,
                    letter: state.letter.clone(),
                    successors: lower_edges(&state.successors, &format!("{at}.successors"), &lower)?,
                });
            }
            Evidence::Realizable { controller: Controller { initial, states } }
        }
        Evidence::Unrealizable { counter_strategy, knowledge_strategy } => {
            let knowledge_strategy = match knowledge_strategy {
                None => None,
                Some(strategy) => {
                    let mut sets = Vec::with_capacity(strategy.sets.len());
                    for (index, set) in strategy.sets.iter().enumerate() {
                        sets.push(KnowledgeNode {
                            id: set.id,
                            turn: set.turn,
                            formula: lower(format!("knowledge_strategy.sets[{index}].formula"), &set.formula)?,
                            rank: set.rank,
                            successors: set.successors.clone(),
                        });
                    }
                    Some(KnowledgeStrategy { initial: strategy.initial, sets })
                }
            };
            Evidence::Unrealizable { counter_strategy: counter_strategy.clone(), knowledge_strategy }
        }
    };
    let reach = match &certificate.reach {
        None => None,
        Some(reach) => Some(reach.try_map(|name, formula| lower(name, formula))?),
    };
    Ok(Certificate {
        format: certificate.format.clone(),
        version: certificate.version,
        model: certificate.model.clone(),
        dead_ends: certificate.dead_ends,
        reckoned: certificate.reckoned.clone(),
        evidence,
        reach,
    })
}

fn lower_edges(
    edges: &[Edge],
    at: &str,
    lower: &impl Fn(String, &str) -> Result<Formula, LoweringError>,
) -> Result<Vec<Edge<Formula>>, LoweringError> {
    let mut lowered = Vec::with_capacity(edges.len());
    for (index, edge) in edges.iter().enumerate() {
        let mut facts = Vec::with_capacity(edge.observation.facts.len());
        for (number, fact) in edge.observation.facts.iter().enumerate() {
            let place = format!("{at}[{index}].observation.facts[{number}].formula");
            facts.push(Fact { formula: lower(place, &fact.formula)?, value: fact.value });
        }
        lowered.push(Edge {
            observation: ObservationKey {
                observed: edge.observation.observed.clone(),
                reporting: edge.observation.reporting.clone(),
                readings: edge.observation.readings.clone(),
                facts,
            },
            state: edge.state,
        });
    }
    Ok(lowered)
}
