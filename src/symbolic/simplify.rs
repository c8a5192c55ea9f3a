//! Keeps the fixpoint's regions small and readable after z3's contextual simplifier:
//! z3 leaves conjuncts that an enclosing conjunction already states (a region's
//! disjuncts repeat the safe states it is conjoined with) and literals that the
//! variables' domains or the other literals of their cube imply (`t <= 2` for
//! `t: int[0..2]`, `t < 2` beside `t == 1`). Both are removed here, exactly: a literal
//! goes only when a solver proves it implied where it stands, so the result is
//! equivalent to the input on every state of the domain.

use std::collections::HashMap;
use std::time::Instant;

use crate::ir::Formula;
use crate::smt::{Answer, Encoder, SmtFormula, SmtSolver};

use super::{time_left, PHASE};

/// Formulas with more literal occurrences than this keep z3's form only: each one costs
/// a satisfiability check.
const LITERAL_LIMIT: usize = 400;

/// `formula` without literals its context implies; see the module. A check that does not
/// answer leaves the literal in place.
pub(super) fn without_implied_literals(encoder: &mut Encoder, formula: Formula, deadline: Option<Instant>) -> Formula {
    let formula = pruned(negation_normal(formula, false), &[], deadline);
    if literal_count(&formula) > LITERAL_LIMIT {
        return formula;
    }
    let mut checks = Implications::new(encoder, deadline);
    let mut context = Vec::new();
    implied_removed(&mut checks, formula, &mut context)
}

/// One solver for all of a formula's implication checks. Each formula that occurs in
/// one is encoded once, behind two indicator constants (`on ⇒ formula`,
/// `off ⇒ ¬formula`), and a check assumes the premises on and the conclusion off: a
/// push, an encoding of the whole premise and a pop per check were most of the time.
///
/// The indicators are kept in a vector, in the order they were made, and only their
/// positions in the map: a map's drop order is random, and z3 gives the ids of the
/// terms it frees to the next terms it makes, whose order decides how z3 orders a
/// simplified formula's arguments. Freed from a map, the same input printed its
/// regions differently from run to run.
struct Implications<'e, 'g> {
    encoder: &'e mut Encoder<'g>,
    solver: SmtSolver,
    indicators: Vec<(SmtFormula, SmtFormula)>,
    positions: HashMap<Formula, usize>,
}

impl<'e, 'g> Implications<'e, 'g> {
    fn new(encoder: &'e mut Encoder<'g>, deadline: Option<Instant>) -> Self {
        let solver = SmtSolver::new(PHASE, time_left(deadline));
        solver.assert(&encoder.domain(0));
        Implications { encoder, solver, indicators: Vec::new(), positions: HashMap::new() }
    }

    fn indicators(&mut self, formula: &Formula) -> (SmtFormula, SmtFormula) {
        if let Some(&known) = self.positions.get(formula) {
            return self.indicators[known].clone();
        }
        let index = self.indicators.len();
        let encoded = self.encoder.formula(formula, 0, 0);
        let on = SmtFormula::named(&format!("implied!{index}!on"));
        let off = SmtFormula::named(&format!("implied!{index}!off"));
        self.solver.assert(&SmtFormula::or(&[on.not(), encoded.clone()]));
        self.solver.assert(&SmtFormula::or(&[off.not(), encoded.not()]));
        self.positions.insert(formula.clone(), index);
        self.indicators.push((on.clone(), off.clone()));
        (on, off)
    }

    /// Whether the conjunction of `premises` implies `conclusion` on the domain; `None`
    /// when the solver does not answer.
    fn holds<'f>(&mut self, premises: impl IntoIterator<Item = &'f Formula>, conclusion: &Formula) -> Option<bool> {
        let mut assumptions: Vec<SmtFormula> = premises.into_iter().map(|premise| self.indicators(premise).0).collect();
        assumptions.push(self.indicators(conclusion).1);
        match self.solver.check_assuming(&assumptions) {
            Answer::Unsat => Some(true),
            Answer::Sat => Some(false),
            Answer::Unknown(_) => None,
        }
    }
}

/// `formula` (negated when `negated`) with negations pushed down to the literals and a
/// negated comparison turned around (`!(x < 1)` is `x >= 1`: the sorts are numbers, no
/// NaN), so that every literal stands in a cube where the others can imply it.
fn negation_normal(formula: Formula, negated: bool) -> Formula {
    match (formula, negated) {
        (Formula::Not(inner), _) => negation_normal(*inner, !negated),
        (Formula::And(parts), false) => Formula::and(parts.into_iter().map(|part| negation_normal(part, false))),
        (Formula::And(parts), true) => Formula::or(parts.into_iter().map(|part| negation_normal(part, true))),
        (Formula::Or(parts), false) => Formula::or(parts.into_iter().map(|part| negation_normal(part, false))),
        (Formula::Or(parts), true) => Formula::and(parts.into_iter().map(|part| negation_normal(part, true))),
        (Formula::Compare(op, a, b), true) => Formula::Compare(op.negated(), a, b),
        (Formula::Const(value), true) => Formula::Const(!value),
        (literal, true) => literal.negate(),
        (literal, false) => literal,
    }
}

/// Whether `formula` is a literal here: neither a conjunction nor a disjunction.
fn is_literal(formula: &Formula) -> bool {
    !matches!(formula, Formula::And(_) | Formula::Or(_))
}

fn literal_count(formula: &Formula) -> usize {
    match formula {
        Formula::And(parts) | Formula::Or(parts) => parts.iter().map(literal_count).sum(),
        _ => 1,
    }
}

/// Syntactic: a part of a conjunction that an enclosing conjunction (or a sibling)
/// states is true there, its negation false. `known` holds the parts of the enclosing
/// conjunctions. Past the deadline a formula is returned as it is (pruning only makes
/// it smaller; the result is equivalent either way): on a region of millions of nodes
/// this pass once ran for minutes past a 10 s limit, cloning every sibling at every
/// level, so the context is borrowed and the parts deduplicated by hash.
fn pruned(formula: Formula, known: &[&Formula], deadline: Option<Instant>) -> Formula {
    if deadline.is_some_and(|deadline| Instant::now() >= deadline) {
        return formula;
    }
    match formula {
        Formula::And(parts) => {
            let mut kept: Vec<Formula> = Vec::new();
            let mut seen: HashMap<u64, Vec<usize>> = HashMap::new();
            for part in parts {
                let part = pruned_part(part, known);
                let hash = hash_of(&part);
                let same = seen.get(&hash).is_some_and(|at| at.iter().any(|index| kept[*index] == part));
                if !same {
                    seen.entry(hash).or_default().push(kept.len());
                    kept.push(part);
                }
            }
            // In negation normal form only a literal's negation can be a sibling.
            let contradicts = kept.iter().filter(|part| is_literal(part)).any(|part| {
                let negated = part.clone().negate();
                seen.get(&hash_of(&negated)).is_some_and(|at| at.iter().any(|index| kept[*index] == negated))
            });
            if contradicts {
                return Formula::Const(false);
            }
            let mut pruned_parts: Vec<Formula> = Vec::with_capacity(kept.len());
            for index in 0..kept.len() {
                let inner: Vec<&Formula> = known
                    .iter()
                    .copied()
                    .chain(kept.iter().enumerate().filter(|(at, _)| *at != index).map(|(_, part)| part))
                    .collect();
                pruned_parts.push(pruned(kept[index].clone(), &inner, deadline));
            }
            Formula::and(pruned_parts)
        }
        Formula::Or(parts) => Formula::or(parts.into_iter().map(|part| pruned(part, known, deadline))),
        literal => pruned_part(literal, known),
    }
}

fn hash_of(formula: &Formula) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    formula.hash(&mut hasher);
    hasher.finish()
}

fn pruned_part(formula: Formula, known: &[&Formula]) -> Formula {
    if known.contains(&&formula) {
        Formula::Const(true)
    } else if known.contains(&&formula.clone().negate()) {
        Formula::Const(false)
    } else {
        formula
    }
}

/// Drops each literal of a conjunction that the domain, `context` (the literals of the
/// enclosing conjunctions) and its sibling literals imply; a literal whose negation
/// they imply makes the conjunction false. In a disjunction each part is treated in the
/// same context.
fn implied_removed(checks: &mut Implications, formula: Formula, context: &mut Vec<Formula>) -> Formula {
    match formula {
        Formula::And(parts) => {
            let (mut literals, compound): (Vec<Formula>, Vec<Formula>) = parts.into_iter().partition(is_literal);
            let mut index = 0;
            while index < literals.len() {
                let premises: Vec<Formula> = context
                    .iter()
                    .chain(literals.iter().enumerate().filter(|(at, _)| *at != index).map(|(_, l)| l))
                    .cloned()
                    .collect();
                match checks.holds(&premises, &literals[index]) {
                    Some(true) => {
                        literals.remove(index);
                    }
                    _ => match checks.holds(&premises, &literals[index].clone().negate()) {
                        Some(true) => return Formula::Const(false),
                        _ => index += 1,
                    },
                }
            }
            let depth = context.len();
            context.extend(literals.iter().cloned());
            let compound: Vec<Formula> =
                compound.into_iter().map(|part| implied_removed(checks, part, context)).collect();
            context.truncate(depth);
            Formula::and(literals.into_iter().chain(compound))
        }
        Formula::Or(parts) => {
            let mut parts: Vec<Formula> =
                parts.into_iter().map(|part| implied_removed(checks, part, context)).collect();
            // A disjunct the others cover (where the context holds) goes.
            let mut index = 0;
            while index < parts.len() && parts.len() > 1 {
                let others =
                    Formula::or(parts.iter().enumerate().filter(|(at, _)| *at != index).map(|(_, p)| p.clone()));
                let premises: Vec<Formula> = context.iter().chain([&parts[index]]).cloned().collect();
                if checks.holds(&premises, &others) == Some(true) {
                    parts.remove(index);
                } else {
                    index += 1;
                }
            }
            Formula::or(parts)
        }
        literal => {
            let premises = context.clone();
            if checks.holds(&premises, &literal) == Some(true) {
                Formula::Const(true)
            } else if checks.holds(&premises, &literal.clone().negate()) == Some(true) {
                Formula::Const(false)
            } else {
                literal
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::check_source;
    use crate::ir::Game;

    const MODEL: &str = "game g\nenum M { a, b }\ninput x: real\ninput t: int[0..2]\noutput u: M\nobserve x always\nobserve t always\ninit x == 0 && t == 0\nenvironment { when true: t' == t }\n";

    fn game() -> Game {
        parsed("x > 5").0
    }

    /// The game, and `text` read as its specification's formula.
    fn parsed(text: &str) -> (Game, Formula) {
        let source = format!("{MODEL}always not ({text})\n");
        let game = check_source(&source).1.game.unwrap_or_else(|| panic!("{text} does not check"));
        let formula = game.unsafe_states();
        (game, formula)
    }

    fn parse(_game: &Game, text: &str) -> Formula {
        parsed(text).1
    }

    #[test]
    fn repeated_conjuncts_the_domain_and_implied_siblings_go() {
        let game = game();
        let cases = [
            ("x < 3 && (x < 3 && t == 1 || x < 3 && x > 1)", "x < 3 && (t == 1 || x > 1)"),
            ("t <= 2 && !(t < 0) && x < 1", "x < 1"),
            ("x < 3 && !(t < 2 && x < 4 && t == 1)", "x < 3 && t != 1"),
            ("t < 2 && !(t < -1) && t <= 1 && t == 1", "t == 1"),
            ("x < 1 && (x > 2 || t == 0)", "x < 1 && t == 0"),
            ("x < 1 && x > 2", "false"),
        ];
        for (input, expected) in cases {
            let simple = crate::smt::in_fresh_context(|| {
                let mut encoder = Encoder::new(&game);
                without_implied_literals(&mut encoder, parse(&game, input), None)
            });
            assert_eq!(game.show(&simple).to_string(), expected, "{input}");
        }
    }

    /// The syntactic pass prunes a repeated conjunct, and past the
    /// deadline leaves the formula as it is (it once ran for minutes past the limit).
    #[test]
    fn pruning_stops_at_the_deadline() {
        let game = game();
        let input = negation_normal(parse(&game, "x < 3 && (x < 3 && t == 1 || x > 1)"), false);
        let show = |formula: &Formula| game.show(formula).to_string();
        assert_eq!(show(&pruned(input.clone(), &[], None)), "x < 3 && (t == 1 || x > 1)");
        let past = Some(Instant::now() - std::time::Duration::from_secs(1));
        assert_eq!(pruned(input.clone(), &[], past), input);
    }

    #[test]
    fn the_result_is_equivalent_to_the_input() {
        let game = game();
        let input = parse(&game, "x < 3 && (x < 3 && t == 1 || x < 3 && x > 1) && t <= 2 || t == 0 && t < 2");
        crate::smt::in_fresh_context(|| {
            let mut encoder = Encoder::new(&game);
            let simple = without_implied_literals(&mut encoder, input.clone(), None);
            let solver = SmtSolver::new(PHASE, None);
            solver.assert(&encoder.domain(0));
            solver.assert(&encoder.formula(&Formula::Iff(Box::new(input), Box::new(simple)).negate(), 0, 0));
            assert_eq!(solver.check(), Answer::Unsat);
        });
    }
}
