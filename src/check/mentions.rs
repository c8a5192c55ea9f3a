//! What a formula mentions **as written**: the variables it reads (current or primed)
//! and whether it names `turn`, after names and definitions are resolved but before any
//! constant folding or simplification.
//!
//! Two rules of docs/semantics.md depend on what a formula mentions: the frame rule (an
//! input a guarded environment branch does not mention primed keeps its value) and the
//! turn in `init` (`turn == system` is added only when `init` does not mention `turn`).
//! The IR's constructors fold constants (`0 * y'` is `0`, `φ || true` is `true`), so a
//! rule decided on the lowered formula would change with an algebraically irrelevant
//! rewrite: `x' == x + k * (y' - y)` with `const k = 0` would frame `y` while
//! `x' == x + k * y' - k * y` would not. The lowerer records every mention while it
//! walks the syntax tree, before folding, and these rules read that record only.

use super::expr::Use;
use crate::ir::{Time, VarId};

/// The record the lowerer keeps of one formula (see the module comment).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Mentions {
    /// Every variable read, in order, with where it was read (through a definition:
    /// where the definition was used).
    pub reads: Vec<Use>,
    /// Whether `turn` occurs, directly or in a definition used.
    pub turn: bool,
}

impl Mentions {
    /// The variables mentioned primed, each once, in the order of their variable ids:
    /// the inputs a guarded environment branch does not frame.
    pub fn primed(&self) -> Vec<VarId> {
        let mut primed: Vec<VarId> =
            self.reads.iter().filter(|read| read.time == Time::Next).map(|read| read.var).collect();
        primed.sort_unstable_by_key(|var| var.0);
        primed.dedup();
        primed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::syntax::Span;

    #[test]
    fn primed_variables_are_listed_once_in_id_order() {
        let read = |var, time| Use { var: VarId(var), time, span: Span::new(0, 1) };
        let mentions = Mentions {
            reads: vec![read(2, Time::Next), read(0, Time::Current), read(1, Time::Next), read(2, Time::Next)],
            turn: false,
        };
        assert_eq!(mentions.primed(), vec![VarId(1), VarId(2)]);
    }
}
