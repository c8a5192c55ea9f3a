//! Exact rational numbers for constants, printed the way people write them (`4`,
//! `1.5`, `1/3`).

use std::fmt;
use std::str::FromStr;

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, Zero};

/// An exact rational constant.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Rational(pub BigRational);

impl Rational {
    pub fn zero() -> Self {
        Rational(BigRational::zero())
    }

    pub fn one() -> Self {
        Rational(BigRational::one())
    }

    pub fn from_integer(value: BigInt) -> Self {
        Rational(BigRational::from_integer(value))
    }

    pub fn from_i64(value: i64) -> Self {
        Rational::from_integer(BigInt::from(value))
    }

    pub fn is_zero(&self) -> bool {
        self.0.is_zero()
    }

    pub fn is_one(&self) -> bool {
        self.0.is_one()
    }

    pub fn is_integer(&self) -> bool {
        self.0.is_integer()
    }

    pub fn is_negative(&self) -> bool {
        self.0.is_negative()
    }

    /// The bits of the larger of numerator and denominator: how big the exact value is.
    pub fn bits(&self) -> u64 {
        self.numer().bits().max(self.denom().bits())
    }

    pub fn numer(&self) -> &BigInt {
        self.0.numer()
    }

    pub fn denom(&self) -> &BigInt {
        self.0.denom()
    }

    /// The integer value, if this is an integer.
    pub fn to_integer(&self) -> Option<BigInt> {
        self.is_integer().then(|| self.0.to_integer())
    }

    pub fn add(&self, other: &Rational) -> Rational {
        Rational(&self.0 + &other.0)
    }

    pub fn sub(&self, other: &Rational) -> Rational {
        Rational(&self.0 - &other.0)
    }

    pub fn mul(&self, other: &Rational) -> Rational {
        Rational(&self.0 * &other.0)
    }

    /// `None` when dividing by zero.
    pub fn div(&self, other: &Rational) -> Option<Rational> {
        (!other.is_zero()).then(|| Rational(&self.0 / &other.0))
    }

    pub fn neg(&self) -> Rational {
        Rational(-&self.0)
    }

    pub fn abs(&self) -> Rational {
        Rational(self.0.abs())
    }

    /// The number of decimal places needed to write the value exactly, or `None` when
    /// it has no finite decimal expansion (`1/3`).
    pub fn decimal_places(&self) -> Option<usize> {
        let mut denom = self.denom().clone();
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

/// Parses a decimal literal (`12`, `1.25`).
impl FromStr for Rational {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let (whole, fraction) = text.split_once('.').unwrap_or((text, ""));
        let digits = format!("{whole}{fraction}");
        let numer = BigInt::from_str(&digits).map_err(|error| format!("`{text}` is not a number: {error}"))?;
        let denom = BigInt::from(10).pow(u32::try_from(fraction.len()).map_err(|_| "too many digits".to_string())?);
        Ok(Rational(BigRational::new(numer, denom)))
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
                let scaled = (&self.0 * BigRational::from_integer(scale.clone())).to_integer();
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
        assert_eq!(r("1.5"), Rational(BigRational::new(3.into(), 2.into())));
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

    #[test]
    fn big_numbers_do_not_overflow() {
        let big = r("123456789012345678901234567890.5");
        assert_eq!(big.to_string(), "123456789012345678901234567890.5");
    }
}
