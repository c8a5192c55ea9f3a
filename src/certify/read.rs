//! Reading a certificate file within limits, so that no file, however made, costs
//! more than its size: the file's bytes, each formula's bytes and nesting, each
//! value's characters. Over a limit the file is refused as one psg does not read
//! (exit 2 from `psg certify`); a formula that is not a formula over the model fails
//! the "well-formed" obligation (exit 3). psg's own certificates stay far inside.
//!
//! A trace value of a million digits took a minute to reject before: its exact
//! rational was built, and its arithmetic done, before anything looked at its size.

use crate::ir::Formula;
use crate::syntax::ast::MAX_NESTING;

use super::lower::{lower_certificate, LoweringError};
use super::{Certificate, Evidence, FORMAT, VERSION};

/// The most bytes a certificate file may have.
pub const MAX_CERTIFICATE_BYTES: usize = 64 << 20;
/// The most bytes one formula of a certificate may have.
pub const MAX_FORMULA_BYTES: usize = 1 << 20;
/// The most characters one value of a trace state may have (a number's digits,
/// sign, point and slash; exact values psg writes have a few dozen).
pub const MAX_VALUE_CHARS: usize = 10_000;
/// How deep JSON may nest: serde_json's own recursion limit.
pub const MAX_JSON_NESTING: usize = 128;

/// Why a certificate file was not read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReadError {
    /// Not JSON, not a psg certificate, or not this version of the format.
    NotACertificate(String),
    /// A limit of this module was exceeded: where, and which.
    Limit(String),
    /// A formula does not check against the model (the "well-formed" obligation).
    Formula(LoweringError),
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReadError::NotACertificate(error) | ReadError::Limit(error) => f.write_str(error),
            ReadError::Formula(error) => write!(f, "{error}"),
        }
    }
}

/// The text of a certificate file as a certificate (formulas as written), within the
/// limits on the file's size and its values' lengths.
pub fn parse(text: &str) -> Result<Certificate, ReadError> {
    if text.len() > MAX_CERTIFICATE_BYTES {
        return Err(ReadError::Limit(file_too_large(text.len() as u64)));
    }
    let certificate: Certificate =
        serde_json::from_str(text).map_err(|error| ReadError::NotACertificate(error.to_string()))?;
    if certificate.format != FORMAT {
        return Err(ReadError::NotACertificate(format!(
            "this is not a psg certificate (format {:?}, expected {FORMAT:?})",
            certificate.format
        )));
    }
    if certificate.version != VERSION {
        return Err(ReadError::NotACertificate(format!(
            "certificate version {} is not supported (this psg reads {VERSION})",
            certificate.version
        )));
    }
    if let Evidence::Unrealizable { counter_strategy: Some(counter_strategy), .. } = &certificate.evidence {
        for (trace, run) in counter_strategy.traces.iter().enumerate() {
            for (position, state) in run.states.iter().enumerate() {
                for (name, value) in &state.values {
                    if value.chars().count() > MAX_VALUE_CHARS {
                        return Err(ReadError::Limit(format!(
                            "the value at counter_strategy.traces[{trace}].states[{position}].values.{name} has {} characters, more than the limit of {MAX_VALUE_CHARS}",
                            value.chars().count()
                        )));
                    }
                }
            }
        }
    }
    Ok(certificate)
}

/// Reads a certificate file's text against the model whose source is `source` (which
/// must check without errors): the certificate as written and with its formulas
/// lowered. This is `psg certify`'s whole reading path.
pub fn read(source: &str, text: &str) -> Result<(Certificate, Certificate<Formula>), ReadError> {
    let certificate = parse(text)?;
    match lower_certificate(source, &certificate) {
        Ok(lowered) => Ok((certificate, lowered)),
        Err(error) if error.limit => {
            Err(ReadError::Limit(format!("the formula at {}: {}", error.place, error.diagnostics)))
        }
        Err(error) => Err(ReadError::Formula(error)),
    }
}

/// The message for a file of `bytes` bytes, over [`MAX_CERTIFICATE_BYTES`].
pub fn file_too_large(bytes: u64) -> String {
    format!(
        "the file has {bytes} bytes, more than the limit of {MAX_CERTIFICATE_BYTES} ({} MiB) for a certificate",
        MAX_CERTIFICATE_BYTES >> 20
    )
}

/// Why a formula's text is over a limit, before it is parsed: its size. (Its nesting
/// is measured by the parser, E0006, before anything recursive runs.)
pub(super) fn formula_too_large(text: &str) -> Option<String> {
    (text.len() > MAX_FORMULA_BYTES)
        .then(|| format!("it has {} bytes, more than the limit of {MAX_FORMULA_BYTES} for a formula", text.len()))
}

/// Why a formula is over the nesting limit, in words.
pub(super) fn formula_too_deep() -> String {
    format!("it is nested more than {MAX_NESTING} levels deep, the limit for a formula (E0006)")
}
