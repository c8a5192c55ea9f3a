//! The syntax stage: lexer, parser, spanned AST, and the canonical printer used by
//! `psg fmt`. Nothing here knows about types or names; that is `check`'s job.

pub mod ast;
pub mod format;
pub mod lexer;
pub mod parser;

pub use lexer::KEYWORDS;
pub use parser::{parse, parse_expr, FailedDeclaration, ParsedFile};

use serde::Serialize;

/// A byte range in a source text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Self {
        Span { start, end }
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }

    pub fn contains(self, offset: usize) -> bool {
        self.start <= offset && offset < self.end
    }
}
