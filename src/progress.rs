//! Progress of long work, for a user at a terminal: what the engine and the sensor
//! design are doing (the stage, the iteration, predicates, knowledge sets), in a
//! [`Reporter`] the work updates and another thread reads, and [`line`], the one line
//! that shows it. No terminal code here: `cli::progress` draws the line on stderr, and
//! only when stderr is a terminal, so output that is read by programs never has it.

use std::sync::{Arc, Mutex};
use std::time::Duration;

/// What the work is doing now.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Status {
    /// The part of a longer job (the sensor design's solves), if any.
    pub stage: Option<String>,
    /// The iteration running (from 1; 0 before the first).
    pub iteration: usize,
    pub predicates: usize,
    /// The knowledge sets of the iteration's abstract game so far (the engine counts
    /// them after every batch it builds), once there is one.
    pub knowledge_sets: Option<usize>,
}

/// A shared [`Status`]: cloned into the work, read by whoever shows it.
#[derive(Debug, Clone, Default)]
pub struct Reporter(Arc<Mutex<Status>>);

impl Reporter {
    pub fn new() -> Self {
        Reporter::default()
    }

    pub fn update(&self, change: impl FnOnce(&mut Status)) {
        // A panic elsewhere while holding the lock leaves a status worth showing.
        let mut status = self.0.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        change(&mut status);
    }

    pub fn status(&self) -> Status {
        self.0.lock().unwrap_or_else(|poisoned| poisoned.into_inner()).clone()
    }

    /// A new stage of a longer job: the engine's counts start again.
    pub fn stage(&self, stage: impl Into<String>) {
        let stage = stage.into();
        self.update(|status| *status = Status { stage: Some(stage), ..Status::default() });
    }
}

/// The progress line of `command` (`psg solve`) for `status` after `elapsed`, at most
/// `width - 1` characters, so that a terminal never wraps it (a wrapped line would not
/// be rewritten in place by a carriage return).
pub fn line(command: &str, status: &Status, elapsed: Duration, width: usize) -> String {
    let plural = |count: usize, word: &str| format!("{count} {word}{}", if count == 1 { "" } else { "s" });
    let mut parts = Vec::new();
    if status.iteration == 0 {
        parts.push("starting".to_string());
    } else {
        parts.push(format!("iteration {}", status.iteration));
        parts.push(plural(status.predicates, "predicate"));
        if let Some(sets) = status.knowledge_sets {
            parts.push(plural(sets, "knowledge set"));
        }
    }
    parts.push(format!("{:.1} s", elapsed.as_secs_f64()));
    let stage = status.stage.as_ref().map(|stage| format!("{stage}: ")).unwrap_or_default();
    let text = format!("{command}: {stage}{}", parts.join(", "));
    let limit = width.saturating_sub(1).max(1);
    if text.chars().count() <= limit {
        return text;
    }
    let mut cut: String = text.chars().take(limit.saturating_sub(1)).collect();
    cut.push('…');
    cut
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_says_iteration_predicates_sets_and_time() {
        let status = Status { stage: None, iteration: 3, predicates: 15, knowledge_sets: Some(31) };
        assert_eq!(
            line("psg solve", &status, Duration::from_millis(4_250), 80),
            "psg solve: iteration 3, 15 predicates, 31 knowledge sets, 4.2 s"
        );
        let first = Status { iteration: 1, predicates: 1, ..Status::default() };
        assert_eq!(line("psg solve", &first, Duration::ZERO, 80), "psg solve: iteration 1, 1 predicate, 0.0 s");
        assert_eq!(line("psg solve", &Status::default(), Duration::ZERO, 80), "psg solve: starting, 0.0 s");
    }

    #[test]
    fn the_line_names_the_stage_and_never_wraps() {
        let reporter = Reporter::new();
        reporter.update(|status| status.iteration = 4);
        reporter.stage("with every input observed");
        let status = reporter.status();
        assert_eq!(status.iteration, 0, "a new stage starts its counts again");
        assert_eq!(
            line("psg sensors", &status, Duration::from_secs(2), 80),
            "psg sensors: with every input observed: starting, 2.0 s"
        );
        let long = line("psg sensors", &status, Duration::from_secs(2), 20);
        assert_eq!(long.chars().count(), 19, "{long}");
        assert!(long.ends_with('…'), "{long}");
        assert_eq!(line("psg sensors", &status, Duration::from_secs(2), 0).chars().count(), 1);
    }
}
