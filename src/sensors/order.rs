//! The design order (issue 29): which of several candidate sensors, and which of several
//! designs that all make the model realizable, an engineer would rather install. A
//! total order, so that the design does not depend on the order in which z3 or the
//! engine happened to produce candidates (determinism).
//!
//! A candidate is simpler than another when, compared in this order:
//! 1. it reads fewer variables (`box < 5` before `x - box < -4`);
//! 2. its largest coefficient is smaller in absolute value, then the sum of its
//!    coefficients' absolute values (printed predicates have the gcd of their
//!    coefficients divided out, so `x - y < 1` has 1 and 2);
//! 3. its threshold is rounder: fewer decimal places (none for a constant such as 1/3
//!    counts as the most), then fewer significant digits (`6` before `60259741`),
//!    then a smaller absolute value, then positive before negative;
//! 4. its text, as a last resort (the same text is the same sensor).
//!
//! A design (a set of candidates) is simpler than another when, in this order:
//! 1. it has no relational sensor and the other has one (fewest variables first, as
//!    for candidates: a design of threshold sensors before any with a sensor that
//!    relates two variables, whatever their sizes);
//! 2. it has fewer sensors;
//! 3. its sensors, each list sorted simplest first, are simpler at the first place
//!    where they differ.
//!
//! Candidates are numbered in the candidate order, so the single-variable ones are
//! the first `single`, and point 3 is the lexicographic order of the sorted index
//! lists, the order in which `combinations` lists the subsets of one size: the first
//! realizable subset met is the simplest of its size. The designer follows point 1 by
//! verifying the single-variable candidates alone first and searching only among them
//! when they suffice.

use std::cmp::Ordering;

use num_bigint::BigInt;

use crate::ir::linear::LinearExpr;
use crate::ir::{Formula, Rational, Term};

/// How round a threshold is; smaller is rounder (see the module comment, point 3).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Roundness {
    /// `usize::MAX` when the threshold has no finite decimal expansion.
    pub decimal_places: usize,
    pub significant_digits: usize,
    pub magnitude: Rational,
    /// `true` for a negative threshold, which sorts after the positive one.
    pub negative: bool,
}

impl Roundness {
    pub fn of(threshold: &Rational) -> Roundness {
        let places = threshold.decimal_places();
        let significant_digits = match places {
            Some(places) => {
                // The threshold times 10^places is an integer; its digits without
                // trailing zeros are the significant ones.
                let scaled = threshold.abs().mul(&Rational::from_integer(BigInt::from(10).pow(places as u32)));
                let digits = scaled.to_integer().map(|n| n.to_string()).unwrap_or_default();
                let digits = digits.trim_end_matches('0');
                digits.len()
            }
            None => usize::MAX,
        };
        Roundness {
            decimal_places: places.unwrap_or(usize::MAX),
            significant_digits,
            magnitude: threshold.abs(),
            negative: threshold.is_negative(),
        }
    }
}

/// The key a candidate sorts by: smaller is simpler.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Simplicity {
    pub variables: usize,
    pub largest_coefficient: Rational,
    pub coefficient_sum: Rational,
    pub threshold: Roundness,
    pub text: String,
}

/// The parts of a threshold sensor `lhs ⋈ c`, as candidates are printed (variables on
/// the left, the constant on the right); `None` for another atom (a bool input, an enum
/// equality).
pub fn threshold_parts(formula: &Formula) -> Option<(crate::ir::Comparison, &Term, &Rational)> {
    match formula {
        Formula::Compare(comparison, lhs, Term::Const(threshold)) => Some((*comparison, lhs, threshold)),
        _ => None,
    }
}

/// The simplicity key of a candidate predicate that reads `variables` variables and
/// prints as `text`.
pub fn simplicity(formula: &Formula, variables: usize, text: &str) -> Simplicity {
    let (largest, sum, threshold) = match threshold_parts(formula) {
        Some((_, lhs, threshold)) => {
            let coefficients: Vec<Rational> = LinearExpr::of_term(lhs)
                .map(|expr| expr.coefficients.values().map(Rational::abs).collect())
                .unwrap_or_default();
            let largest = coefficients.iter().max().cloned().unwrap_or_else(Rational::zero);
            let sum = coefficients.iter().fold(Rational::zero(), |sum, c| sum.add(c));
            (largest, sum, Roundness::of(threshold))
        }
        None => (Rational::zero(), Rational::zero(), Roundness::of(&Rational::zero())),
    };
    Simplicity { variables, largest_coefficient: largest, coefficient_sum: sum, threshold, text: text.to_string() }
}

/// The design order on two sets of candidate indices (indices in candidate order, the
/// first `single` of them over one variable): designs without a relational sensor
/// first, then fewer sensors, then lexicographic on the sorted indices.
pub fn compare_designs(a: &[usize], b: &[usize], single: usize) -> Ordering {
    let sorted = |set: &[usize]| {
        let mut set = set.to_vec();
        set.sort_unstable();
        set
    };
    let relational = |set: &[usize]| set.iter().any(|index| *index >= single);
    relational(a).cmp(&relational(b)).then_with(|| a.len().cmp(&b.len())).then_with(|| sorted(a).cmp(&sorted(b)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODEL: &str = "\
game g
enum M { a, b }
input x: real
input y: real
input z: real
output u: M
observe x never
observe y never
observe z never
init x == 0 && u == a
environment { when u == a: x' == x + 1 }
always not x >= 10
";

    fn key(text: &str) -> Simplicity {
        let scope = crate::check::ModelScope::new(MODEL).expect("the model checks");
        let formula = scope.formula(text).expect("a formula");
        let variables = formula.variables().len();
        simplicity(&formula, variables, text)
    }

    fn r(text: &str) -> Rational {
        text.parse().unwrap_or_else(|error| panic!("{error}"))
    }

    #[test]
    fn fewer_variables_then_smaller_coefficients_then_rounder_thresholds() {
        let mut texts = vec![
            "8281 * x + 1719 * y < 6025.9741",
            "x - y < 0.5",
            "2 * x - y < 1",
            "x < 60259741",
            "x < 2.5",
            "x < 3",
            "x < -3",
            "x < 1 / 3",
            "x - y + z < 1",
        ];
        texts.sort_by_key(|text| key(text));
        assert_eq!(
            texts,
            vec![
                "x < 3",
                "x < -3",
                "x < 60259741",
                "x < 2.5",
                "x < 1 / 3",
                "x - y < 0.5",
                "2 * x - y < 1",
                "8281 * x + 1719 * y < 6025.9741",
                "x - y + z < 1",
            ]
        );
    }

    #[test]
    fn roundness_counts_places_then_significant_digits() {
        assert!(Roundness::of(&r("6000")) < Roundness::of(&r("6025")));
        assert!(Roundness::of(&r("6025")) < Roundness::of(&r("2.5")));
        assert!(Roundness::of(&r("2.5")) < Roundness::of(&r("0.25")));
        assert_eq!(Roundness::of(&r("60259741")).significant_digits, 8);
        assert_eq!(Roundness::of(&r("0.25")).significant_digits, 2);
        assert_eq!(Roundness::of(&r("0")).significant_digits, 0);
        let third = r("1").div(&r("3")).expect("a third");
        assert_eq!(Roundness::of(&third).decimal_places, usize::MAX);
    }

    /// Two texts of one meaning are one candidate, so the key's last part makes the
    /// order total: no two different candidates compare equal.
    #[test]
    fn the_order_is_total() {
        assert_ne!(key("x < 3").cmp(&key("y < 3")), Ordering::Equal);
        assert_eq!(key("x < 3").cmp(&key("x < 3")), Ordering::Equal);
    }

    #[test]
    fn designs_compare_by_size_then_by_their_simplest_sensors() {
        assert_eq!(compare_designs(&[5], &[0, 1], 10), Ordering::Less);
        assert_eq!(compare_designs(&[3, 0], &[1, 2], 10), Ordering::Less);
        assert_eq!(compare_designs(&[1, 2], &[2, 1], 10), Ordering::Equal);
        assert_eq!(compare_designs(&[1, 4], &[1, 3], 10), Ordering::Greater);
    }

    /// Candidates 0..3 read one variable, 3.. relate two: three threshold sensors come
    /// before one relational sensor.
    #[test]
    fn designs_of_single_variable_sensors_come_first() {
        assert_eq!(compare_designs(&[0, 1, 2], &[3], 3), Ordering::Less);
        assert_eq!(compare_designs(&[0, 4], &[5], 3), Ordering::Greater);
        assert_eq!(compare_designs(&[4], &[0, 3], 3), Ordering::Less);
    }
}
