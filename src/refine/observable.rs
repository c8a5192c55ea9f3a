//! Observable bounds of a hidden predicate: what the always-observed inputs say of
//! it in every state an environment move can reach.
//!
//! A precondition over a hidden input (`t <= 21` for a thermostat whose room
//! temperature `t` is unseen) is exact, but the system cannot read it: its knowledge
//! sets split on bits it never observes, and refinement goes on adding thresholds of
//! `t` (22.5, 22, 21.5, ...) without ever giving the system something it sees. When
//! the environment's moves tie the hidden input to an observed one (a thermometer
//! `tm` within 0.5 of `t`), the observed input bounds the predicate: after any
//! environment move, `tm <= 20.5` guarantees `t <= 21` and `tm > 21.5` guarantees
//! `t > 21`. These are the formulas `¬∃X, h'. T₂(X, X') ∧ ¬p(X')` and
//! `¬∃X, h'. T₂(X, X') ∧ p(X')` (every variable of the state before the move and the
//! hidden inputs after it eliminated); their atoms over observed inputs become
//! predicates beside `p`, except the atoms of the range `∃X, h'. T₂` itself (which
//! every move satisfies, whatever `p`) and atoms over observed inputs that bound `p`
//! from one side only (an incidental relation, not a reading). Any predicate is sound for
//! the abstraction (the verdict's certificate is checked from the model either way),
//! so these only add precision the system can use.

use std::collections::BTreeMap;

use crate::abstraction::PredicateKey;
use crate::ir::{Formula, Role, Time, VarId};
use crate::smt::{SmtFormula, SmtVariable};

use super::{Analyser, GiveUpCause};

/// How far apart a reading and its value may be at most for the reading to be said to
/// track it (`Analyser::tracks`): any bound works for a sensor; unrelated variables
/// can be arbitrarily far apart.
const TRACKING: i64 = 1_000_000;

/// What the observable bounds of every atom of one tree share: neither depends on the
/// atom, and the thermostat's refinements asked for both once per atom.
#[derive(Default)]
pub(super) struct Cache {
    /// The predicate keys of the atoms of the range `∃X, h'. T₂` (`None` for an atom
    /// that is no predicate's), once computed.
    range: Option<Vec<Option<PredicateKey>>>,
    /// Whether observed input `.1` tracks hidden input `.0` ([`Analyser::tracks`]).
    tracking: BTreeMap<(VarId, VarId), bool>,
}

impl Analyser<'_> {
    /// Whether observed input `observed` stays within [`TRACKING`] of hidden `hidden`
    /// after every environment move (`context`: the move and the domains, over copies
    /// 0 and 1), asked z3 once per tree. `false` when z3 cannot tell.
    fn tracks(&mut self, context: &[SmtFormula], hidden: VarId, observed: VarId) -> bool {
        if let Some(known) = self.observable.tracking.get(&(hidden, observed)) {
            return *known;
        }
        let tracks = self.decide_tracking(context, hidden, observed);
        self.observable.tracking.insert((hidden, observed), tracks);
        tracks
    }

    fn decide_tracking(&mut self, context: &[SmtFormula], hidden: VarId, observed: VarId) -> bool {
        use crate::ir::{Comparison, Rational, Sort, Term};
        let numeric = |var: VarId| matches!(self.game.var(var).sort, Sort::Real | Sort::Int);
        if !numeric(hidden) || !numeric(observed) {
            return false;
        }
        let far = |a: VarId, b: VarId| {
            Formula::Compare(
                Comparison::Gt,
                Term::Var(a, Time::Current).minus(Term::Var(b, Time::Current)),
                Term::Const(Rational::from_i64(TRACKING)),
            )
        };
        let apart = Formula::or([far(hidden, observed), far(observed, hidden)]);
        let solver = crate::smt::SmtSolver::new(crate::smt::Phase::Refinement, self.time_left());
        for part in context {
            solver.assert(part);
        }
        solver.assert(&self.encoder.formula(&apart, 1, 1));
        solver.check() == crate::smt::Answer::Unsat
    }

    /// Whether `var` is an input the system does not always see.
    fn is_hidden(&self, var: VarId) -> bool {
        self.game.var(var).role == Role::Input && !self.game.always_observed(var)
    }

    /// The atoms of the observable bounds of `atom` (see the module comment), new and
    /// informative ones only; none when `atom` mentions no hidden input or the game
    /// observes no input always.
    pub(super) fn observable_bounds(&mut self, atom: &Formula) -> Result<Vec<Formula>, GiveUpCause> {
        let game = self.game;
        let mentions_hidden = atom.variables().iter().any(|(var, _)| self.is_hidden(*var));
        let observes_some = game.inputs().any(|var| game.always_observed(var));
        if !mentions_hidden || !observes_some {
            return Ok(Vec::new());
        }
        let transition = self.encoder.formula(&game.environment_transition(), 0, 1);
        let context = [
            transition,
            self.encoder.domain(0),
            self.encoder.domain(1),
            self.encoder.formula(&game.invariant(Time::Current), 0, 0),
        ];
        let predicate = self.encoder.formula(atom, 1, 1);
        let before: Vec<SmtVariable> = self.encoder.variables(0);
        let after: Vec<SmtVariable> = self.encoder.variables(1);
        let mut bound = before;
        bound.extend(
            (0..game.variables.len()).filter(|index| self.is_hidden(VarId(*index))).map(|index| after[index].clone()),
        );
        // The atoms of the range itself (the guards' and updates' bounds on observed
        // inputs, which any move satisfies) say nothing about `atom`: only those that
        // appear when `atom` or its negation is required are its bounds. (On the
        // paper's first case study, taking the range's atoms too added 21 predicates
        // and made it 7 times slower.)
        let keys = |analyser: &Self, formula: &SmtFormula| -> Vec<(Formula, Option<PredicateKey>)> {
            analyser
                .decode(formula)
                .into_iter()
                .map(|atom| {
                    let key = analyser.predicates.key_of(&atom).map(|(key, _)| key);
                    (atom, key)
                })
                .collect()
        };
        let in_range: Vec<Option<PredicateKey>> = match &self.observable.range {
            Some(known) => known.clone(),
            None => {
                let range = self.project(&bound, &SmtFormula::and(&context))?;
                let found: Vec<Option<PredicateKey>> = keys(self, &range).into_iter().map(|(_, key)| key).collect();
                self.observable.range = Some(found.clone());
                found
            }
        };
        // Per side (what guarantees `atom`, what guarantees its negation): the bounds,
        // and the observed variables they are over.
        let mut sides: Vec<Vec<(Formula, Option<PredicateKey>)>> = Vec::new();
        for side in [predicate.not(), predicate] {
            let mut found: Vec<(Formula, Option<PredicateKey>)> = Vec::new();
            let mut body = context.to_vec();
            body.push(side);
            let possible = self.project(&bound, &SmtFormula::and(&body))?;
            for (candidate, key) in keys(self, &possible) {
                let visible = candidate.variables().iter().all(|(var, _)| !self.is_hidden(*var));
                let over_an_input = candidate.variables().iter().any(|(var, _)| game.var(*var).role == Role::Input);
                if visible
                    && over_an_input
                    && key.is_some()
                    && !in_range.contains(&key)
                    && found.iter().all(|(_, known)| *known != key)
                {
                    found.push((candidate, key));
                }
            }
            sides.push(found);
        }
        // A sensor of the hidden value (a reading within δ of it) bounds it from both
        // sides over the same observed variables; an observed input that bounds it on
        // one side only is an incidental relation of the moves (an obstacle's position
        // after a robot's step), whose bound made the paper's first case study twice
        // as slow and never helped it.
        let variables = |found: &Vec<(Formula, Option<PredicateKey>)>| -> std::collections::BTreeSet<VarId> {
            found.iter().flat_map(|(atom, _)| atom.variables().into_iter().map(|(var, _)| var)).collect()
        };
        let both: std::collections::BTreeSet<VarId> =
            variables(&sides[0]).intersection(&variables(&sides[1])).copied().collect();
        // And a reading tracks its value: after every move the two differ by a bounded
        // amount (`|h' - o'| <= TRACKING` for some hidden `h` of the atom). Obstacles
        // that the moves' guards bound by a robot's position do not track it (the
        // paper's first case study with x hidden: their bounds took it from 3 s to
        // over 100 s).
        let hidden: Vec<VarId> =
            atom.variables().iter().map(|(var, _)| *var).filter(|var| self.is_hidden(*var)).collect();
        let both: std::collections::BTreeSet<VarId> =
            both.into_iter().filter(|observed| hidden.iter().any(|h| self.tracks(&context, *h, *observed))).collect();
        let mut out: Vec<Formula> = Vec::new();
        let mut keys_out: Vec<Option<PredicateKey>> = Vec::new();
        for (candidate, key) in sides.into_iter().flatten() {
            let sandwiched = candidate.variables().iter().all(|(var, _)| both.contains(var));
            if sandwiched && !keys_out.contains(&key) && self.is_informative(&candidate) {
                out.push(candidate);
                keys_out.push(key);
            }
        }
        Ok(out)
    }
}
