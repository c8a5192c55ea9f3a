//! Rounding a verified design's thresholds (issue 29): a threshold the full-observation
//! run happened to produce (`y < 2.37`) is often one of many that work, and a round
//! one (`y < 2`) is what an engineer would install. Each rounder threshold is kept
//! only when the design with it still verifies (a full solve, its certificate
//! checked); the caller supplies that solve, so this module decides only which
//! thresholds to try and in what order, and when to stop.

use num_bigint::BigInt;

use crate::ir::Rational;

/// The steps tried, coarsest first: whole units, halves, tenths.
const STEPS: [(i64, i64); 3] = [(1, 1), (1, 2), (1, 10)];

/// At most this many rounded thresholds are tried for one sensor.
pub const MAX_ATTEMPTS: usize = 6;

/// The rounder thresholds to try instead of `threshold`, in order: for each step of
/// [`STEPS`] (coarsest first) the multiples of it just below and just above the
/// threshold, the nearer first (below on a tie); none once the threshold itself is a
/// multiple of the step (it is as round as that step makes it), and at most
/// [`MAX_ATTEMPTS`].
pub fn rounder_thresholds(threshold: &Rational) -> Vec<Rational> {
    let mut out: Vec<Rational> = Vec::new();
    for (numerator, denominator) in STEPS {
        let Some(step) = Rational::from_parts(BigInt::from(numerator), BigInt::from(denominator)) else { continue };
        let Some(units) = threshold.div(&step) else { continue };
        if units.is_integer() {
            break;
        }
        let below = Rational::from_integer(units.floor()).mul(&step);
        let above = Rational::from_integer(units.ceil()).mul(&step);
        let pair = if above.sub(threshold) < threshold.sub(&below) { [above, below] } else { [below, above] };
        for value in pair {
            if !out.contains(&value) {
                out.push(value);
            }
        }
    }
    out.truncate(MAX_ATTEMPTS);
    out
}

/// What one attempt answered.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Attempt {
    /// The design with this threshold verified (realizable, certified).
    Verified,
    /// The design with it is unrealizable (a genuine counterexample).
    Refuted,
    /// Not decided: the attempt's time limit, the run's deadline, z3 `unknown`.
    Undecided,
}

impl Attempt {
    pub fn name(&self) -> &'static str {
        match self {
            Attempt::Verified => "realizable",
            Attempt::Refuted => "unrealizable",
            Attempt::Undecided => "inconclusive",
        }
    }
}

/// Tries the rounder thresholds of `threshold` in order with `verify` until one
/// verifies, and returns it (`None`: keep the threshold) with every attempt and its
/// answer. `expired` is asked before each attempt: once it says the run's deadline has
/// passed, no attempt is made. An undecided attempt does not end the ladder (the next
/// threshold may be decided), a refuted or undecided one is never kept.
pub fn round(
    threshold: &Rational,
    mut verify: impl FnMut(&Rational) -> Attempt,
    expired: impl Fn() -> bool,
) -> (Option<Rational>, Vec<(Rational, Attempt)>) {
    let mut tried = Vec::new();
    for value in rounder_thresholds(threshold) {
        if expired() {
            break;
        }
        let answer = verify(&value);
        let verified = answer == Attempt::Verified;
        tried.push((value.clone(), answer));
        if verified {
            return (Some(value), tried);
        }
    }
    (None, tried)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(text: &str) -> Rational {
        text.parse().unwrap_or_else(|error| panic!("{error}"))
    }

    fn texts(values: &[Rational]) -> Vec<String> {
        values.iter().map(Rational::to_string).collect()
    }

    #[test]
    fn thresholds_are_tried_coarsest_step_first_nearest_first() {
        assert_eq!(texts(&rounder_thresholds(&r("2.37"))), ["2", "3", "2.5", "2.4", "2.3"]);
        assert_eq!(texts(&rounder_thresholds(&r("-1.8"))), ["-2", "-1", "-1.5"]);
        // A half is tried against the integers only; an integer is round already.
        assert_eq!(texts(&rounder_thresholds(&r("2.5"))), ["2", "3"]);
        assert!(rounder_thresholds(&r("4")).is_empty());
        let third = r("1").div(&r("3")).expect("a third");
        assert_eq!(texts(&rounder_thresholds(&third)), ["0", "1", "0.5", "0.3", "0.4"]);
        assert!(rounder_thresholds(&r("6025.9741")).len() <= MAX_ATTEMPTS);
    }

    /// A rounding that no longer verifies is not kept: 2 is refuted, so the threshold
    /// becomes 3, the next that verifies, never 2.
    #[test]
    fn a_rounding_that_does_not_verify_is_not_kept() {
        let (kept, tried) =
            round(&r("2.37"), |value| if *value == r("2") { Attempt::Refuted } else { Attempt::Verified }, || false);
        assert_eq!(kept, Some(r("3")));
        assert_eq!(tried, vec![(r("2"), Attempt::Refuted), (r("3"), Attempt::Verified)]);

        // Nothing verifies: the original threshold stays, every attempt reported.
        let (kept, tried) = round(&r("2.37"), |_| Attempt::Refuted, || false);
        assert_eq!(kept, None);
        assert_eq!(tried.len(), 5);
    }

    #[test]
    fn undecided_attempts_are_reported_and_never_kept() {
        let (kept, tried) =
            round(&r("2.37"), |value| if *value == r("2") { Attempt::Undecided } else { Attempt::Refuted }, || false);
        assert_eq!(kept, None);
        assert_eq!(tried[0], (r("2"), Attempt::Undecided));
        assert!(tried[1..].iter().all(|(_, answer)| *answer == Attempt::Refuted));
    }

    #[test]
    fn no_attempt_after_the_deadline() {
        let mut calls = 0;
        let (kept, tried) = round(
            &r("2.37"),
            |_| {
                calls += 1;
                Attempt::Refuted
            },
            || true,
        );
        assert_eq!((kept, tried.len(), calls), (None, 0, 0));
    }
}
