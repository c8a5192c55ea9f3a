//! Errors that reach a user without a place in a source file: an unreadable input, an
//! unwritable output, an output that would overwrite an input, a file that is not a
//! certificate, a bad argument. Each has a stable code (`psg::…`, miette's convention;
//! the `E0xxx` codes are for diagnostics in a model) and, where one helps, a hint.
//!
//! Like the checker's [`crate::diagnostic::Diagnostic`], they implement
//! [`miette::Diagnostic`], and so do the typed reasons of an inconclusive verdict
//! ([`crate::engine::Inconclusive`]) and of a rejected certificate
//! ([`crate::certify::Rejection`]): one trait for every error psg reports.

use std::fmt;
use std::path::PathBuf;

use crate::certify::Rejection;
use crate::engine::Inconclusive;

/// A failure of psg to do its job that no model position explains.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Failure {
    /// An input file that cannot be read.
    Unreadable { path: PathBuf, error: String },
    /// An output file (or directory) that cannot be written or created.
    Unwritable { path: PathBuf, error: String },
    /// An output path that names an input file (refused before any work starts).
    InputAsOutput(String),
    /// A file given as a certificate that is not one.
    NotACertificate { path: PathBuf, error: String },
    /// A certificate over a limit of the reader (`certify::read`): its size, a
    /// formula's size or nesting, a value's length.
    CertificateLimit { path: PathBuf, error: String },
    /// A command-line argument that makes no sense.
    Usage(String),
    /// `--engine symbolic` on a game it does not decide (an input not always observed).
    EngineNotApplicable { path: PathBuf, reason: String },
}

impl Failure {
    pub fn unreadable(path: impl Into<PathBuf>, error: impl fmt::Display) -> Failure {
        Failure::Unreadable { path: path.into(), error: error.to_string() }
    }

    pub fn unwritable(path: impl Into<PathBuf>, error: impl fmt::Display) -> Failure {
        Failure::Unwritable { path: path.into(), error: error.to_string() }
    }

    /// The stable code.
    pub fn code(&self) -> &'static str {
        match self {
            Failure::Unreadable { .. } => "psg::unreadable-input",
            Failure::Unwritable { .. } => "psg::unwritable-output",
            Failure::InputAsOutput(_) => "psg::input-as-output",
            Failure::NotACertificate { .. } => "psg::not-a-certificate",
            Failure::CertificateLimit { .. } => "psg::certificate-limit",
            Failure::Usage(_) => "psg::usage",
            Failure::EngineNotApplicable { .. } => "psg::engine-not-applicable",
        }
    }

    /// The failure as psg prints it: `error[CODE]: message`, then the hint on a
    /// `  = help:` line (the command line on stderr, the REPL as a command's output).
    pub fn report(&self) -> String {
        let mut text = format!("error[{}]: {self}\n", self.code());
        if let Some(hint) = self.hint() {
            text.push_str(&format!("  = help: {hint}\n"));
        }
        text
    }

    /// What to do about it, where something can be said.
    pub fn hint(&self) -> Option<&'static str> {
        match self {
            Failure::Unreadable { .. } => Some("check the path and that the file is readable text"),
            Failure::Unwritable { .. } => {
                Some("check that the directory exists and is writable and that the disk is not full; an existing file is left as it was")
            }
            Failure::InputAsOutput(_) => Some("choose another output path"),
            Failure::NotACertificate { .. } => Some("certificates are written by `psg solve --certificate FILE`"),
            Failure::CertificateLimit { .. } => Some(
                "the limits keep reading a certificate fast and psg's own certificates stay far inside them (docs/certificates.md)",
            ),
            Failure::Usage(_) => None,
            Failure::EngineNotApplicable { .. } => {
                Some("use `--engine cegar` (or `auto`), which decides games with hidden inputs")
            }
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Unreadable { path, error } => write!(f, "cannot read {}: {error}", path.display()),
            Failure::Unwritable { path, error } => write!(f, "cannot write {}: {error}", path.display()),
            Failure::InputAsOutput(message) | Failure::Usage(message) => f.write_str(message),
            Failure::NotACertificate { path, error } => {
                write!(f, "{} is not a psg certificate: {error}", path.display())
            }
            Failure::CertificateLimit { path, error } => {
                write!(f, "{} is not read as a certificate: {error}", path.display())
            }
            Failure::EngineNotApplicable { path, reason } => {
                write!(f, "`--engine symbolic` does not apply to {}: {reason}", path.display())
            }
        }
    }
}

impl std::error::Error for Failure {}

impl miette::Diagnostic for Failure {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(Failure::code(self)))
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.hint().map(|hint| Box::new(hint) as Box<dyn fmt::Display>)
    }
}

impl std::error::Error for Inconclusive {}

impl miette::Diagnostic for Inconclusive {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(format!("psg::inconclusive::{}", self.kind())))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(miette::Severity::Warning)
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        let hint = match self {
            Inconclusive::IterationLimit(_) => "allow more iterations with `--max-iterations N`",
            Inconclusive::TimeLimit { .. } => "allow more time with `--timeout SECONDS`",
            Inconclusive::StateLimit(_) => "allow larger abstract games with `--max-states N`",
            Inconclusive::MemoryLimit { .. } => "allow more memory with `--max-memory MB`",
            Inconclusive::SolverUnknown(_) => {
                "z3 could not decide a query; non-linear or very large formulas are the usual cause"
            }
            Inconclusive::NoNewPredicate => "a predicate sensor or a simpler specification may help the refinement",
            Inconclusive::RefinementGaveUp(give_up) => match give_up.cause {
                crate::refine::GiveUpCause::ProjectionLimit { .. } => {
                    "an integer next to real variables (or with a coefficient other than 1 or -1) could not be eliminated exactly: a predicate sensor, or fewer hidden inputs, avoids the projection"
                }
                crate::refine::GiveUpCause::SolverUnknown(_) => {
                    "z3 could not decide a refinement query; non-linear or very large formulas are the usual cause"
                }
                crate::refine::GiveUpCause::TimeLimit => "allow more time with `--timeout SECONDS`",
                crate::refine::GiveUpCause::Failed(_) => "a limitation of psg's refinement: please report it with the model",
            },
            Inconclusive::ProjectionLimit { .. } => {
                "an integer next to real variables (or with a coefficient other than 1 or -1) could not be eliminated exactly; `--engine cegar` abstracts instead"
            },
            Inconclusive::CertificateRejected { .. } => {
                "psg found a verdict its own checker rejects: a bug in psg, please report it with the model"
            }
            Inconclusive::CounterexampleTooLarge(_) => {
                "the environment's winning strategy is too large to certify; a smaller instance of the model may show the same loss"
            }
            Inconclusive::LassoUnconfirmed { .. } => {
                "abstraction refinement proves a reach game lost only where every branch of the environment's strategy ends unsafe; with every input observed always the symbolic engine decides it (`--engine symbolic`)"
            }
            Inconclusive::Internal(_) => "a bug in psg: please report it with the model",
            // A reason added to the engine later gets no hint until one is written here
            // (so that adding one does not break this module).
            #[allow(unreachable_patterns)]
            _ => return None,
        };
        Some(Box::new(hint))
    }
}

impl std::error::Error for Rejection {}

impl miette::Diagnostic for Rejection {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(match self {
            Rejection::Failed { .. } => "psg::certificate-rejected",
            Rejection::Unknown { .. } => "psg::certificate-undecided",
        }))
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(match self {
            Rejection::Failed { .. } => "the certificate does not prove its verdict for this model",
            Rejection::Unknown { .. } => {
                "z3 could not decide the obligation; try `--timeout` or another solver on `--smt DIR`"
            }
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use miette::Diagnostic as _;

    #[test]
    fn failures_have_codes_and_hints() {
        let failure = Failure::unreadable("m.psg", "No such file or directory");
        assert_eq!(failure.to_string(), "cannot read m.psg: No such file or directory");
        assert_eq!(miette::Diagnostic::code(&failure).map(|c| c.to_string()).as_deref(), Some("psg::unreadable-input"));
        assert!(failure.help().is_some());
        let reason = Inconclusive::TimeLimit { during: None, solver: None };
        assert_eq!(reason.code().map(|c| c.to_string()).as_deref(), Some("psg::inconclusive::time-limit"));
        assert!(reason.help().map(|h| h.to_string()).unwrap_or_default().contains("--timeout"));
    }
}
