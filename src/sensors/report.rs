//! The sensor-design report as text and as JSON.

use std::fmt::Write as _;

use super::{DesignVerdict, MinimumStatus, NoisyAlternative, RunSummary, SensorReport};

/// At most this many counterexample traces are printed in the text report.
const TRACES: usize = 2;

fn run_line(run: &RunSummary) -> String {
    let mut line = match run.engine {
        "symbolic" => format!(
            "{} (symbolic engine, {} round{} of the fixpoint, {:.3} s)",
            run.verdict,
            run.iterations,
            if run.iterations == 1 { "" } else { "s" },
            run.seconds
        ),
        _ => format!(
            "{} ({} iteration{}, {} predicates, {:.3} s)",
            run.verdict,
            run.iterations,
            if run.iterations == 1 { "" } else { "s" },
            run.predicates,
            run.seconds
        ),
    };
    if !run.reckoned.is_empty() {
        // Inside the parenthesis: `... s)` becomes `... s; reckoned: `y0`)`.
        line.pop();
        let names: Vec<String> = run.reckoned.iter().map(|name| format!("`{name}`")).collect();
        let _ = write!(line, "; reckoned: {})", names.join(", "));
    }
    if let Some(reason) = &run.reason {
        let _ = write!(line, ": {reason}");
    }
    line
}

/// One noisy alternative in words, with the bounds tried. Nothing tried means the
/// design's time ran out before the first bound, not that no bound suffices.
fn noisy_line(alternative: &NoisyAlternative) -> String {
    let tried: Vec<String> =
        alternative.tried.iter().map(|(bound, verdict)| format!("within {bound}: {verdict}")).collect();
    match &alternative.line {
        Some(line) => format!("{line}   ({})", tried.join(", ")),
        None if tried.is_empty() => format!("{}: not tried (the design's time ran out first)", alternative.input),
        None if alternative.tried.last().is_some_and(|(_, verdict)| verdict == "inconclusive") => {
            format!("{}: undecided within what a noisy solve may take ({})", alternative.input, tried.join(", "))
        }
        None => format!("{}: no bound tried suffices ({})", alternative.input, tried.join(", ")),
    }
}

impl SensorReport {
    /// The JSON document: top-level `verdict` (`sufficient`, `designed`, `impossible`,
    /// `inconclusive`) and `sensors` (the chosen sensor declarations), then the rest.
    pub fn to_json(&self) -> serde_json::Value {
        let mut value = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        if let serde_json::Value::Object(map) = &mut value {
            map.insert("verdict_text".to_string(), serde_json::Value::from(self.verdict.describe()));
        }
        value
    }

    /// The names of a set of candidates, for text.
    fn names(&self, set: &[usize]) -> Vec<String> {
        set.iter().filter_map(|index| self.candidates.get(*index)).map(|c| c.line.clone()).collect()
    }

    /// The report as text, for `psg sensors FILE`.
    pub fn text(&self, file: &str) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "{file}: {} [{}]", self.verdict.describe(), self.verdict.code());
        if let Some(reason) = &self.reason {
            let _ = writeln!(out, "  {reason}");
        }
        let _ = writeln!(out, "\ncurrent sensors:");
        for sensor in &self.current_sensors {
            let _ = writeln!(out, "  observe {} {}", sensor.input, sensor.observation);
        }
        for sensor in &self.current_predicate_sensors {
            let _ = writeln!(out, "  {sensor}");
        }
        let _ = writeln!(out, "  as modelled: {}", run_line(&self.original));
        if let Some(full) = &self.full_observation {
            let _ = writeln!(out, "  every input observed: {}", run_line(full));
        }
        if let Some(note) = &self.necessity_note {
            let _ = writeln!(out, "\nwhich observed inputs the controller needs: {note}");
        }
        if !self.necessity.is_empty() {
            let _ = writeln!(out, "\nobserved inputs (each dropped to `never` in turn):");
            for need in &self.necessity {
                let reason = need.reason.as_ref().map(|r| format!(" ({r})")).unwrap_or_default();
                let _ = writeln!(out, "  {}: {}{reason}", need.input, need.status);
            }
        }
        if !self.counterexample.is_empty()
            && matches!(self.verdict, DesignVerdict::Impossible | DesignVerdict::Inconclusive)
        {
            let which =
                if self.verdict == DesignVerdict::Impossible { "with every input observed" } else { "as modelled" };
            let _ = writeln!(out, "\ncounterexample {which} ({} trace(s)):", self.counterexample.len());
            for (index, trace) in self.counterexample.iter().take(TRACES).enumerate() {
                let _ = writeln!(out, "  trace {}:", index + 1);
                for state in trace {
                    let _ = writeln!(out, "    {state}");
                }
            }
            if self.counterexample.len() > TRACES {
                let _ =
                    writeln!(out, "  ... {} more trace(s) (--json has them all)", self.counterexample.len() - TRACES);
            }
        }
        if !self.candidates.is_empty() {
            let source = match self.full_observation.as_ref().map(|run| run.engine) {
                Some("symbolic") => "atoms of the winning region with every input observed",
                _ => "predicates of the full-observation run",
            };
            let _ = writeln!(out, "\ncandidate sensors ({source}, over inputs not always observed):");
            for group in &self.groups {
                let _ = writeln!(out, "  {}: precision {}", group.variable, group.precision.describe());
                for index in &group.candidates {
                    let Some(candidate) = self.candidates.get(*index) else { continue };
                    let mut tags = Vec::new();
                    if candidate.relational {
                        tags.push(format!("relational: {}", candidate.variables.join(", ")));
                    }
                    if let Some(condition) = &candidate.condition {
                        tags.push(format!("needed only where {condition}"));
                    }
                    tags.push(candidate.precision.describe());
                    let _ = writeln!(out, "    {}: {}   ({})", candidate.name, candidate.predicate, tags.join("; "));
                }
            }
        }
        if !self.constant_candidates.is_empty() {
            let _ = writeln!(
                out,
                "\nleft out: {} atom(s) over inputs no move changes that `init` already decides (one value in every play), e.g. {}",
                self.constant_candidates.len(),
                self.constant_candidates.iter().take(3).cloned().collect::<Vec<_>>().join(", ")
            );
        }
        if !self.needs_no_sensing.is_empty() {
            let _ = writeln!(out, "\nneed no sensing: {}", self.needs_no_sensing.join(", "));
        }
        if let Some(single) = &self.single_variable_verification {
            let _ = writeln!(
                out,
                "\nverification with the candidates over one variable only (s1 to s{}): {}",
                self.candidates.iter().take_while(|c| c.variables.len() == 1).count(),
                run_line(single)
            );
        }
        if let Some(verification) = &self.verification {
            if self.verified_candidates == self.candidates.len() {
                let _ = writeln!(
                    out,
                    "\nverification (all {} candidates added as sensors): {}",
                    self.candidates.len(),
                    run_line(verification)
                );
            } else {
                let _ = writeln!(
                    out,
                    "\nverification (the {} candidates over one variable added as sensors): {}\n  the {} relational \
                     candidate(s) are left out: a design of single-variable sensors comes first",
                    self.verified_candidates,
                    run_line(verification),
                    self.candidates.len() - self.verified_candidates
                );
            }
        }
        if self.verdict == DesignVerdict::Designed {
            let _ = writeln!(out, "\nminimal set ({} sensor(s); {} sets solved):", self.minimal.len(), self.solves);
            for line in self.names(&self.minimal) {
                let _ = writeln!(out, "  {line}");
            }
            let drops: Vec<String> = self
                .minimality_checks
                .iter()
                .map(|check| format!("without {}: {}", check.sensor, check.verdict))
                .collect();
            let claim = if self.minimality_verified {
                "minimal: no single sensor can be dropped"
            } else {
                "minimality not fully verified (a drop check was not unrealizable)"
            };
            let _ = writeln!(out, "  {claim} [{}]", drops.join("; "));
            let _ = write!(out, "\nminimum set: ");
            match self.minimum_status {
                MinimumStatus::MinimalIsMinimum => {
                    let _ = writeln!(out, "the minimal set is a minimum (no smaller set of candidates suffices)");
                    // Why no simpler set of the same size was looked for, or why the
                    // search for one is not complete.
                    if let Some(note) = &self.minimum_note {
                        let _ = writeln!(out, "  {note}");
                    }
                }
                MinimumStatus::Simpler => {
                    let _ = writeln!(
                        out,
                        "no smaller set suffices; a set of the same size comes first in the design order:"
                    );
                    for line in self.names(&self.minimum) {
                        let _ = writeln!(out, "  {line}");
                    }
                }
                MinimumStatus::Smaller => {
                    let _ = writeln!(out, "{} sensor(s), smaller than the minimal set:", self.minimum.len());
                    for line in self.names(&self.minimum) {
                        let _ = writeln!(out, "  {line}");
                    }
                }
                MinimumStatus::NotSearched | MinimumStatus::Incomplete => {
                    let note = self.minimum_note.clone().unwrap_or_default();
                    let _ = writeln!(out, "not known ({note}); the minimal set is reported");
                }
            }
            if !self.rounding.is_empty() {
                let _ = writeln!(out, "\nrounding (a rounder threshold is kept only if the design with it verifies):");
                for rounding in &self.rounding {
                    let tried: Vec<String> =
                        rounding.tried.iter().map(|(value, verdict)| format!("{value}: {verdict}")).collect();
                    let tried =
                        if tried.is_empty() { "no attempt: the time ran out".to_string() } else { tried.join(", ") };
                    match &rounding.rounded {
                        Some(rounded) => {
                            let _ = writeln!(
                                out,
                                "  {}: {} -> {}   ({tried})",
                                rounding.sensor, rounding.original, rounded
                            );
                        }
                        None => {
                            let _ = writeln!(out, "  {}: {} kept   ({tried})", rounding.sensor, rounding.original);
                        }
                    }
                }
            }
            let _ = writeln!(out, "\nchosen sensors:");
            for (index, line) in self.sensors.iter().enumerate() {
                match self.sensor_precision.get(index) {
                    Some(precision) => {
                        let _ = writeln!(out, "  {line}   (precision: {})", precision.describe());
                    }
                    None => {
                        let _ = writeln!(out, "  {line}");
                    }
                }
            }
            if !self.noisy.is_empty() {
                let _ = writeln!(
                    out,
                    "\nor a noisy sensor instead (a reading within the bound, with the chosen sensors over other inputs):"
                );
                for alternative in &self.noisy {
                    let _ = writeln!(out, "  {}", noisy_line(alternative));
                }
            }
        }
        let _ = writeln!(out, "\n{:.3} s in all", self.seconds);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn alternative(line: Option<&str>, tried: &[(&str, &str)]) -> NoisyAlternative {
        NoisyAlternative {
            input: "x".to_string(),
            line: line.map(str::to_string),
            tried: tried.iter().map(|(bound, verdict)| (bound.to_string(), verdict.to_string())).collect(),
        }
    }

    /// A design whose budget ran out before the first noisy bound said "no bound tried
    /// suffices ()" (cinderella-2.5-blind with `--budget 120`): nothing was tried.
    #[test]
    fn a_noisy_alternative_with_nothing_tried_says_so() {
        assert_eq!(noisy_line(&alternative(None, &[])), "x: not tried (the design's time ran out first)");
        assert_eq!(
            noisy_line(&alternative(None, &[("2", "unrealizable")])),
            "x: no bound tried suffices (within 2: unrealizable)"
        );
        assert_eq!(
            noisy_line(&alternative(None, &[("2", "unrealizable"), ("1", "inconclusive")])),
            "x: undecided within what a noisy solve may take (within 2: unrealizable, within 1: inconclusive)"
        );
        assert_eq!(
            noisy_line(&alternative(Some("observe x within 1"), &[("2", "unrealizable"), ("1", "realizable")])),
            "observe x within 1   (within 2: unrealizable, within 1: realizable)"
        );
    }

    /// A run that reckoned inputs says which, inside its parenthesis, before a reason.
    #[test]
    fn a_run_that_reckoned_inputs_names_them() {
        let mut run = RunSummary {
            verdict: "realizable".to_string(),
            reason: None,
            reason_kind: None,
            engine: "cegar",
            iterations: 6,
            predicates: 22,
            seconds: 3.76,
            reckoned: Vec::new(),
        };
        assert_eq!(run_line(&run), "realizable (6 iterations, 22 predicates, 3.760 s)");
        run.reckoned = vec!["y0".to_string(), "k".to_string()];
        assert_eq!(run_line(&run), "realizable (6 iterations, 22 predicates, 3.760 s; reckoned: `y0`, `k`)");
        run.engine = "symbolic";
        run.iterations = 1;
        assert_eq!(
            run_line(&run),
            "realizable (symbolic engine, 1 round of the fixpoint, 3.760 s; reckoned: `y0`, `k`)"
        );
    }
}
