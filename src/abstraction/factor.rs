//! The formula of a set of bit vectors, factored. `[s^a]` written as the disjunction of
//! its bit vectors' conjunctions has one literal per predicate per vector: a knowledge
//! set of 72 vectors over 21 predicates is 1,512 literals, and a counterexample tree
//! asserts one such formula per node and trace (the tree formula of a blind Cinderella
//! game spent seconds in z3 reading them). Sets that are products of independent parts
//! (the system knows nothing about bucket 3 *and* nothing about bucket 4) have a far
//! smaller formula: the conjunction of each part's.
//!
//! The factoring is exact as a Boolean function of the predicate values, so it means
//! the same in every theory: literals shared by every vector are pulled out; predicates
//! that read disjoint variables are split into groups, and when the set is the product
//! of its projections onto the groups it is their conjunction; otherwise it splits on a
//! predicate (Shannon expansion), dropping it when both halves agree.

use std::collections::BTreeSet;

use super::{BitVector, Predicates};
use crate::ir::{Formula, VarId};

/// The formula of a non-empty set of bit vectors (all of one length, at most the
/// number of predicates; predicates beyond it are not read), exactly equivalent to the
/// disjunction of their conjunctions of literals.
pub fn vectors_formula(predicates: &Predicates, vectors: &[BitVector]) -> Formula {
    let Some(first) = vectors.first() else {
        return Formula::Const(false);
    };
    let active: Vec<usize> = (0..first.len()).collect();
    let distinct: BTreeSet<BitVector> = vectors.iter().cloned().collect();
    let distinct: Vec<BitVector> = distinct.into_iter().collect();
    factor(predicates, &distinct, &active)
}

fn literal(predicates: &Predicates, index: usize, value: bool) -> Formula {
    let formula = predicates.list[index].formula.clone();
    if value {
        formula
    } else {
        formula.negate()
    }
}

fn mask(len: usize, indices: &[usize]) -> BitVector {
    let mut out = BitVector::new(len);
    for index in indices {
        out.set(*index, true);
    }
    out
}

/// The vectors restricted to the bits of `mask`, without repeats, sorted.
fn project(vectors: &[BitVector], mask: &BitVector) -> Vec<BitVector> {
    let projected: BTreeSet<BitVector> = vectors.iter().map(|bits| bits.and(mask)).collect();
    projected.into_iter().collect()
}

/// `vectors` are distinct, and zero outside `active`.
fn factor(predicates: &Predicates, vectors: &[BitVector], active: &[usize]) -> Formula {
    let len = vectors[0].len();
    let mut parts = Vec::new();
    let mut varying = Vec::new();
    for &index in active {
        let value = vectors[0].get(index);
        if vectors.iter().all(|bits| bits.get(index) == value) {
            parts.push(literal(predicates, index, value));
        } else {
            varying.push(index);
        }
    }
    if varying.is_empty() {
        return Formula::and(parts);
    }
    let vectors = if parts.is_empty() { vectors.to_vec() } else { project(vectors, &mask(len, &varying)) };

    let groups = independent_groups(predicates, &varying);
    if groups.len() > 1 {
        let projections: Vec<Vec<BitVector>> =
            groups.iter().map(|group| project(&vectors, &mask(len, group))).collect();
        let product = projections.iter().try_fold(1usize, |acc, part| acc.checked_mul(part.len()));
        if product == Some(vectors.len()) {
            for (group, projection) in groups.iter().zip(&projections) {
                parts.push(factor(predicates, projection, group));
            }
            return Formula::and(parts);
        }
    }

    let split = varying[0];
    let rest: Vec<usize> = varying[1..].to_vec();
    let rest_mask = mask(len, &rest);
    let half = |value: bool| -> Vec<BitVector> {
        let chosen: Vec<BitVector> = vectors.iter().filter(|bits| bits.get(split) == value).cloned().collect();
        project(&chosen, &rest_mask)
    };
    let (ones, zeros) = (half(true), half(false));
    if ones == zeros {
        parts.push(factor(predicates, &ones, &rest));
    } else {
        parts.push(Formula::or([
            Formula::and([literal(predicates, split, true), factor(predicates, &ones, &rest)]),
            Formula::and([literal(predicates, split, false), factor(predicates, &zeros, &rest)]),
        ]));
    }
    Formula::and(parts)
}

/// The predicates of `indices` in groups that read pairwise disjoint variables (the
/// connected components of "reads a variable in common"), each group in index order,
/// groups by their first index.
fn independent_groups(predicates: &Predicates, indices: &[usize]) -> Vec<Vec<usize>> {
    let mut groups: Vec<(BTreeSet<VarId>, Vec<usize>)> = Vec::new();
    for &index in indices {
        let vars: BTreeSet<VarId> = predicates.list[index].vars.iter().copied().collect();
        let mut merged = (vars, vec![index]);
        let mut kept = Vec::new();
        for group in groups {
            if group.0.is_disjoint(&merged.0) {
                kept.push(group);
            } else {
                merged.0.extend(group.0);
                merged.1.extend(group.1);
            }
        }
        kept.push(merged);
        groups = kept;
    }
    let mut out: Vec<Vec<usize>> = groups
        .into_iter()
        .map(|(_, mut members)| {
            members.sort_unstable();
            members
        })
        .collect();
    out.sort();
    out
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::abstraction::{Origin, PredicateFormula};
    use crate::check::check_source;

    /// Seven predicates: a pair over `a`, one tying `a` to `b`, one over `b` alone, two
    /// over `c`, and one over nothing but the turn, so that the groups, the product
    /// test and the Shannon split all get exercised.
    fn predicates() -> Predicates {
        let source = "game g\ninput a: real\ninput b: real\ninput c: real\nenum U { go }\noutput u: U\n\
                      observe a always\nobserve b always\nobserve c always\ninit a == 0\n\
                      environment { when u == go: true }\nalways not a > 100\n";
        let mut predicates = Predicates::default();
        for atom in ["a <= 0", "a <= 1", "a + b <= 2", "b <= 0", "c <= 0", "c <= 5"] {
            let (_, checked) = check_source(&format!("{source}always not {atom}\n"));
            let formula = checked.game.expect("the atom checks").specs.last().expect("the spec").clone();
            assert!(predicates.add_atom(&formula, Origin::User), "{atom}");
        }
        assert!(predicates.add_atom(&Formula::Turn(crate::ir::Player::System), Origin::User));
        predicates
    }

    fn vector(width: usize, word: u32) -> BitVector {
        let mut bits = BitVector::new(width);
        for index in 0..width {
            bits.set(index, word >> index & 1 == 1);
        }
        bits
    }

    /// The factored formula holds on exactly the vectors of the set: checked on every
    /// vector of the width, through the predicates' own reading of the formula.
    fn agrees(predicates: &Predicates, width: usize, words: &[u32]) {
        let vectors: Vec<BitVector> = words.iter().map(|word| vector(width, *word)).collect();
        let formula = vectors_formula(predicates, &vectors);
        let translated = predicates.translate(&formula).expect("a formula over the predicates");
        for word in 0..1u32 << width {
            let bits = vector(width, word);
            assert_eq!(translated.eval(&bits), vectors.contains(&bits), "vector {} of {words:?}", bits.to_text());
        }
    }

    #[test]
    fn a_product_of_independent_parts_is_a_conjunction() {
        let predicates = predicates();
        // Every combination of (a <= 0, a <= 1) in {11, 01, 00} with c <= 0 free, the
        // rest fixed: 3 × 2 vectors, 6 × 7 literals as a disjunction.
        let words: Vec<u32> =
            [0b11u32, 0b10, 0b00].iter().flat_map(|a| [0u32, 1].map(|c| a | c << 4 | 1 << 5 | 1 << 6)).collect();
        agrees(&predicates, 7, &words);
        let formula = vectors_formula(&predicates, &words.iter().map(|word| vector(7, *word)).collect::<Vec<_>>());
        let translated = predicates.translate(&formula).expect("a formula over the predicates");
        // c <= 0 (predicate 4) is free, so not mentioned, and so is a <= 1 where
        // a <= 0 is false: 7 literals instead of 42.
        let mut literals = Vec::new();
        collect_literals(&translated, &mut literals);
        literals.sort_unstable();
        assert_eq!(literals, vec![0, 0, 1, 2, 3, 5, 6], "{formula:?}");
    }

    fn collect_literals(formula: &PredicateFormula, out: &mut Vec<usize>) {
        match formula {
            PredicateFormula::Const(_) => {}
            PredicateFormula::Literal { index, .. } => out.push(*index),
            PredicateFormula::Not(inner) => collect_literals(inner, out),
            PredicateFormula::And(parts) | PredicateFormula::Or(parts) => {
                parts.iter().for_each(|part| collect_literals(part, out))
            }
            PredicateFormula::Iff(a, b) => {
                collect_literals(a, out);
                collect_literals(b, out);
            }
        }
    }

    proptest! {
        #[test]
        fn the_factored_formula_is_the_set(words in proptest::collection::btree_set(0u32..128, 1..40)) {
            let words: Vec<u32> = words.into_iter().collect();
            agrees(&predicates(), 7, &words);
        }

        #[test]
        fn vectors_shorter_than_the_predicates_read_only_their_own(words in proptest::collection::btree_set(0u32..16, 1..12)) {
            let words: Vec<u32> = words.into_iter().collect();
            agrees(&predicates(), 4, &words);
        }
    }
}
