//! Exact rational numbers for constants, printed the way people write them (`4`,
//! `1.5`, `1/3`).

use std::fmt;
use std::str::FromStr;

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, Zero};

/// An exact rational constant.
///
/// Most values psg meets are small (bucket levels, bounds, coefficients), and
/// arbitrary-precision arithmetic on them was a seventh of a fixpoint's time: a value
/// whose numerator and denominator fit in 64 bits is kept as two machine integers and
/// computed with 128-bit intermediates, anything larger as a big rational. The form is
/// canonical (small exactly when it fits), so equal values have equal representations,
/// and equality and hashing can compare them field by field.
#[derive(Clone, PartialEq, Eq, Hash)]
pub struct Rational(Repr);

#[derive(Clone, PartialEq, Eq, Hash)]
enum Repr {
    /// `numer / denom` in lowest terms, `denom > 0`, `numer != i64::MIN` (so that
    /// negation and absolute value stay small).
    Small(i64, i64),
    /// A value that does not fit `Small`, normalised by `num_rational`.
    Big(BigRational),
}

impl Default for Rational {
    fn default() -> Self {
        Rational::zero()
    }
}

impl fmt::Debug for Rational {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Rational({}/{})", self.numer(), self.denom())
    }
}

fn gcd(mut a: u128, mut b: u128) -> u128 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

impl Rational {
    pub fn zero() -> Self {
        Rational(Repr::Small(0, 1))
    }

    pub fn one() -> Self {
        Rational(Repr::Small(1, 1))
    }

    /// `numer / denom` from 128-bit parts (`denom != 0`), reduced, small if it fits.
    fn from_i128(numer: i128, denom: i128) -> Rational {
        debug_assert!(denom != 0);
        let divisor = gcd(numer.unsigned_abs(), denom.unsigned_abs());
        // Both parts are below 2^127 in magnitude here (the callers multiply 64-bit
        // values), so the division and the sign change cannot overflow.
        let divisor = divisor as i128;
        let (mut numer, mut denom) = (numer / divisor, denom / divisor);
        if denom < 0 {
            (numer, denom) = (-numer, -denom);
        }
        match (i64::try_from(numer), i64::try_from(denom)) {
            (Ok(n), Ok(d)) if n != i64::MIN => Rational(Repr::Small(n, d)),
            _ => Rational(Repr::Big(BigRational::new(BigInt::from(numer), BigInt::from(denom)))),
        }
    }

    /// A big rational in the canonical form: small when it fits.
    fn from_big(value: BigRational) -> Rational {
        match (i64::try_from(value.numer()), i64::try_from(value.denom())) {
            (Ok(n), Ok(d)) if n != i64::MIN => Rational(Repr::Small(n, d)),
            _ => Rational(Repr::Big(value)),
        }
    }

    /// The value as a big rational (for the rare large values and printing).
    fn big(&self) -> BigRational {
        match &self.0 {
            Repr::Small(n, d) => BigRational::new_raw(BigInt::from(*n), BigInt::from(*d)),
            Repr::Big(value) => value.clone(),
        }
    }

    pub fn from_integer(value: BigInt) -> Self {
        Rational::from_big(BigRational::from_integer(value))
    }

    pub fn from_i64(value: i64) -> Self {
        Rational::from_i128(i128::from(value), 1)
    }

    /// `numer / denom` (`None` when `denom` is zero).
    pub fn from_parts(numer: BigInt, denom: BigInt) -> Option<Self> {
        (!denom.is_zero()).then(|| Rational::from_big(BigRational::new(numer, denom)))
    }

    pub fn is_zero(&self) -> bool {
        matches!(self.0, Repr::Small(0, _))
    }

    pub fn is_one(&self) -> bool {
        matches!(self.0, Repr::Small(1, 1))
    }

    pub fn is_integer(&self) -> bool {
        match &self.0 {
            Repr::Small(_, d) => *d == 1,
            Repr::Big(value) => value.is_integer(),
        }
    }

    pub fn is_negative(&self) -> bool {
        match &self.0 {
            Repr::Small(n, _) => *n < 0,
            Repr::Big(value) => value.is_negative(),
        }
    }

    /// The bits of the larger of numerator and denominator: how big the exact value is.
    pub fn bits(&self) -> u64 {
        match &self.0 {
            Repr::Small(n, d) => u64::from(64 - n.unsigned_abs().max(d.unsigned_abs()).leading_zeros()),
            Repr::Big(value) => value.numer().bits().max(value.denom().bits()),
        }
    }

    /// Numerator and denominator in lowest terms when both fit 64 bits (without
    /// allocating, unlike [`Rational::numer`] and [`Rational::denom`]).
    pub fn small_parts(&self) -> Option<(i64, i64)> {
        match &self.0 {
            Repr::Small(n, d) => Some((*n, *d)),
            Repr::Big(_) => None,
        }
    }

    /// The numerator in lowest terms (negative for a negative value).
    pub fn numer(&self) -> BigInt {
        match &self.0 {
            Repr::Small(n, _) => BigInt::from(*n),
            Repr::Big(value) => value.numer().clone(),
        }
    }

    /// The denominator in lowest terms, positive.
    pub fn denom(&self) -> BigInt {
        match &self.0 {
            Repr::Small(_, d) => BigInt::from(*d),
            Repr::Big(value) => value.denom().clone(),
        }
    }

    /// The integer value, if this is an integer.
    pub fn to_integer(&self) -> Option<BigInt> {
        self.is_integer().then(|| self.numer())
    }

    /// The largest integer not above the value.
    pub fn floor(&self) -> BigInt {
        match &self.0 {
            Repr::Small(n, d) => BigInt::from(n.div_euclid(*d)),
            Repr::Big(value) => value.floor().to_integer(),
        }
    }

    /// The smallest integer not below the value.
    pub fn ceil(&self) -> BigInt {
        match &self.0 {
            Repr::Small(n, d) => BigInt::from(-((-n).div_euclid(*d))),
            Repr::Big(value) => value.ceil().to_integer(),
        }
    }

    /// The nearest double (for pictures and distances, never for decisions).
    pub fn to_f64(&self) -> Option<f64> {
        use num_traits::ToPrimitive;
        match &self.0 {
            Repr::Small(n, d) => Some(*n as f64 / *d as f64),
            Repr::Big(value) => value.to_f64(),
        }
    }

    pub fn add(&self, other: &Rational) -> Rational {
        match (&self.0, &other.0) {
            (Repr::Small(a, b), Repr::Small(c, d)) => {
                let (a, b, c, d) = (i128::from(*a), i128::from(*b), i128::from(*c), i128::from(*d));
                if b == d {
                    Rational::from_i128(a + c, b)
                } else {
                    Rational::from_i128(a * d + c * b, b * d)
                }
            }
            _ => Rational::from_big(self.big() + other.big()),
        }
    }

    pub fn sub(&self, other: &Rational) -> Rational {
        self.add(&other.neg())
    }

    pub fn mul(&self, other: &Rational) -> Rational {
        match (&self.0, &other.0) {
            (Repr::Small(a, b), Repr::Small(c, d)) => {
                Rational::from_i128(i128::from(*a) * i128::from(*c), i128::from(*b) * i128::from(*d))
            }
            _ => Rational::from_big(self.big() * other.big()),
        }
    }

    /// `None` when dividing by zero.
    pub fn div(&self, other: &Rational) -> Option<Rational> {
        if other.is_zero() {
            return None;
        }
        Some(match (&self.0, &other.0) {
            (Repr::Small(a, b), Repr::Small(c, d)) => {
                Rational::from_i128(i128::from(*a) * i128::from(*d), i128::from(*b) * i128::from(*c))
            }
            _ => Rational::from_big(self.big() / other.big()),
        })
    }

    pub fn neg(&self) -> Rational {
        match &self.0 {
            // `n != i64::MIN`, so `-n` fits.
            Repr::Small(n, d) => Rational(Repr::Small(-n, *d)),
            Repr::Big(value) => Rational::from_big(-value),
        }
    }

    pub fn abs(&self) -> Rational {
        if self.is_negative() {
            self.neg()
        } else {
            self.clone()
        }
    }

    /// The number of decimal places needed to write the value exactly, or `None` when
    /// it has no finite decimal expansion (`1/3`).
    pub fn decimal_places(&self) -> Option<usize> {
        let mut denom = self.denom();
        let two = BigInt::from(2);
        let five = BigInt::from(5);
        let (mut twos, mut fives) = (0usize, 0usize);
        while (&denom % &two).is_zero() {
            denom /= &two;
            twos += 1;
        }
        while (&denom % &five).is_zero() {
            denom /= &five;
            fives += 1;
        }
        denom.is_one().then_some(twos.max(fives))
    }
}

impl PartialOrd for Rational {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Rational {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        match (&self.0, &other.0) {
            // Denominators are positive: a/b ⋈ c/d exactly when a·d ⋈ c·b.
            (Repr::Small(a, b), Repr::Small(c, d)) => {
                (i128::from(*a) * i128::from(*d)).cmp(&(i128::from(*c) * i128::from(*b)))
            }
            _ => self.big().cmp(&other.big()),
        }
    }
}

/// Parses a decimal literal (`12`, `1.25`).
impl FromStr for Rational {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let (whole, fraction) = text.split_once('.').unwrap_or((text, ""));
        let digits = format!("{whole}{fraction}");
        let numer = BigInt::from_str(&digits).map_err(|error| format!("`{text}` is not a number: {error}"))?;
        let denom = BigInt::from(10).pow(u32::try_from(fraction.len()).map_err(|_| "too many digits".to_string())?);
        Ok(Rational::from_big(BigRational::new(numer, denom)))
    }
}

impl fmt::Display for Rational {
    /// Integers plainly, finite decimals as decimals, others as `p/q`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_integer() {
            return write!(f, "{}", self.numer());
        }
        match self.decimal_places() {
            Some(places) if places <= 12 => {
                let scale = BigInt::from(10).pow(places as u32);
                let scaled = (self.big() * BigRational::from_integer(scale.clone())).to_integer();
                let sign = if scaled.is_negative() { "-" } else { "" };
                let magnitude = scaled.abs();
                let whole = &magnitude / &scale;
                let fraction = &magnitude % &scale;
                write!(f, "{sign}{whole}.{fraction:0>places$}", fraction = fraction.to_string())
            }
            _ => write!(f, "{}/{}", self.numer(), self.denom()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(text: &str) -> Rational {
        text.parse().unwrap_or_else(|error| panic!("{error}"))
    }

    #[test]
    fn decimals_are_exact() {
        assert_eq!(Some(r("1.5")), Rational::from_parts(3.into(), 2.into()));
        assert_eq!(r("0.10").to_string(), "0.1");
        assert_eq!(r("12").to_string(), "12");
    }

    #[test]
    fn display_prefers_decimals() {
        assert_eq!(r("1").div(&r("3")).map(|q| q.to_string()).as_deref(), Some("1/3"));
        assert_eq!(r("-1.05").to_string(), "-1.05");
        assert_eq!(r("-0.5").to_string(), "-0.5");
        assert_eq!(r("3").div(&r("2")).map(|q| q.to_string()).as_deref(), Some("1.5"));
    }

    #[test]
    fn decimal_places_measure_precision() {
        assert_eq!(r("2.5").decimal_places(), Some(1));
        assert_eq!(r("4").decimal_places(), Some(0));
        assert_eq!(r("1").div(&r("3")).and_then(|q| q.decimal_places()), None);
    }

    /// Values around the edge of the small form: tiny, near 2^63, and big.
    fn edge(numer: i128, denom: i128) -> Option<(Rational, BigRational)> {
        let denom = if denom == 0 { 1 } else { denom };
        let big = BigRational::new(BigInt::from(numer), BigInt::from(denom));
        Some((Rational::from_parts(BigInt::from(numer), BigInt::from(denom))?, big))
    }

    fn interesting() -> impl proptest::strategy::Strategy<Value = i128> {
        use proptest::prelude::*;
        prop_oneof![
            -20i128..20,
            Just(i128::from(i64::MAX)),
            Just(i128::from(i64::MIN)),
            Just(i128::from(i64::MIN) + 1),
            Just(i128::from(i64::MAX) + 1),
            (i128::from(i64::MIN) - 5)..(i128::from(i64::MIN) + 5),
            (i128::from(i64::MAX) - 5)..(i128::from(i64::MAX) + 5),
            any::<i64>().prop_map(i128::from),
            any::<i128>().prop_map(|value| value >> 20),
        ]
    }

    proptest::proptest! {
        /// Every operation agrees with `num_rational` on the exact value, whichever
        /// form its operands and result take, and the form stays canonical (equal
        /// values compare and hash equal).
        #[test]
        fn arithmetic_agrees_with_big_rationals(
            a in interesting(), b in interesting(), c in interesting(), d in interesting()
        ) {
            let (Some((x, big_x)), Some((y, big_y))) = (edge(a, b), edge(c, d)) else { return Ok(()) };
            let same = |ours: &Rational, theirs: &BigRational| {
                ours.numer() == *theirs.numer()
                    && ours.denom() == *theirs.denom()
                    && *ours == Rational::from_parts(theirs.numer().clone(), theirs.denom().clone()).unwrap()
            };
            proptest::prop_assert!(same(&x.add(&y), &(&big_x + &big_y)));
            proptest::prop_assert!(same(&x.sub(&y), &(&big_x - &big_y)));
            proptest::prop_assert!(same(&x.mul(&y), &(&big_x * &big_y)));
            proptest::prop_assert!(same(&x.neg(), &-&big_x));
            proptest::prop_assert!(same(&x.abs(), &big_x.abs()));
            match x.div(&y) {
                Some(quotient) => proptest::prop_assert!(same(&quotient, &(&big_x / &big_y))),
                None => proptest::prop_assert!(big_y.is_zero()),
            }
            proptest::prop_assert_eq!(x.cmp(&y), big_x.cmp(&big_y));
            proptest::prop_assert_eq!(x == y, big_x == big_y);
            proptest::prop_assert_eq!(x.floor(), big_x.floor().to_integer());
            proptest::prop_assert_eq!(x.ceil(), big_x.ceil().to_integer());
            proptest::prop_assert_eq!(x.is_integer(), big_x.is_integer());
            proptest::prop_assert_eq!(x.is_negative(), big_x.is_negative());
            proptest::prop_assert_eq!(x.bits(), big_x.numer().bits().max(big_x.denom().bits()));
            if x == y {
                use std::hash::{BuildHasher, RandomState};
                let state = RandomState::new();
                proptest::prop_assert_eq!(state.hash_one(&x), state.hash_one(&y));
            }
        }
    }

    #[test]
    fn values_that_fit_are_small_and_others_are_not() {
        // i64::MIN is kept big so that negating a small value never overflows.
        let min = Rational::from_i64(i64::MIN);
        assert!(matches!(min.0, Repr::Big(_)));
        assert!(matches!(min.neg().0, Repr::Big(_)));
        assert!(matches!(min.neg().neg().0, Repr::Big(_)));
        assert_eq!(min.neg().neg(), min);
        let max = Rational::from_i64(i64::MAX);
        assert!(matches!(max.0, Repr::Small(..)));
        // Leaving the small range and coming back gives the small form again.
        let round_trip = max.add(&Rational::one()).sub(&Rational::one());
        assert!(matches!(round_trip.0, Repr::Small(..)));
        assert_eq!(round_trip, max);
    }

    #[test]
    fn big_numbers_do_not_overflow() {
        let big = r("123456789012345678901234567890.5");
        assert_eq!(big.to_string(), "123456789012345678901234567890.5");
    }
}
