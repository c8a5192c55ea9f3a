//! Existential quantifiers as z3 terms, for the certificate checker's obligations that
//! say "every state of one set has a predecessor in another": there the checker asks
//! z3, which decides quantified linear arithmetic, rather than psg's own projection, so
//! that a bug in the engine's elimination cannot vouch for itself.

use z3::ast::{exists_const, Ast, Dynamic};

use super::{CopyId, Encoder, SmtFormula, SmtVariable};

impl SmtFormula {
    /// `∃ vars. body`.
    pub fn exists(vars: &[SmtVariable], body: &SmtFormula) -> SmtFormula {
        let bounds: Vec<&dyn Ast> = vars.iter().map(|var| &var.0 as &dyn Ast).collect();
        SmtFormula(exists_const(&bounds, &[], &body.0))
    }
}

impl Encoder<'_> {
    /// `turn#copy` as a variable, to quantify a whole copy of the state (its
    /// [`Encoder::variables`] and its turn).
    pub fn turn_variable(&mut self, copy: CopyId) -> SmtVariable {
        SmtVariable(Dynamic::from(self.turn_constant(copy)))
    }
}
