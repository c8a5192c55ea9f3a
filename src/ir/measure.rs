//! The size (nodes) and depth of IR formulas and terms, measured with an explicit
//! stack so that measuring is safe on any tree. The checker uses it to refuse
//! definitions whose expansion is too large or too deep before the recursive stages
//! (printer, evaluator, SMT encoder) see them.

use super::{EnumTerm, Formula, Term};

/// A formula, numeric term or enum term: the three kinds of IR node.
#[derive(Clone, Copy)]
pub enum Node<'a> {
    Formula(&'a Formula),
    Term(&'a Term),
    Enum(&'a EnumTerm),
}

/// How big and how deep a tree is; `size` stops growing just past the cap it was
/// measured with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Measure {
    pub size: usize,
    pub depth: usize,
}

/// Counts the nodes of `root` (stopping once more than `cap` are seen, so that a huge
/// tree costs no more than `cap` steps) and its depth among the nodes counted.
pub fn measure<'a>(root: Node<'a>, cap: usize) -> Measure {
    let mut pending = vec![(root, 1usize)];
    let mut out = Measure { size: 0, depth: 0 };
    while let Some((node, depth)) = pending.pop() {
        out.size += 1;
        out.depth = out.depth.max(depth);
        if out.size > cap {
            break;
        }
        let mut push = |child: Node<'a>| pending.push((child, depth + 1));
        match node {
            Node::Formula(formula) => match formula {
                Formula::Const(_) | Formula::BoolVar(..) | Formula::Turn(_) => {}
                Formula::Not(inner) => push(Node::Formula(inner)),
                Formula::And(parts) | Formula::Or(parts) => parts.iter().for_each(|part| push(Node::Formula(part))),
                Formula::Implies(a, b) | Formula::Iff(a, b) => {
                    push(Node::Formula(a));
                    push(Node::Formula(b));
                }
                Formula::Compare(_, a, b) => {
                    push(Node::Term(a));
                    push(Node::Term(b));
                }
                Formula::EnumEq(a, b) => {
                    push(Node::Enum(a));
                    push(Node::Enum(b));
                }
                Formula::Ite(c, a, b) => {
                    push(Node::Formula(c));
                    push(Node::Formula(a));
                    push(Node::Formula(b));
                }
            },
            Node::Term(term) => match term {
                Term::Const(_) | Term::Var(..) => {}
                Term::Add(parts) => parts.iter().for_each(|part| push(Node::Term(part))),
                Term::Scale(_, inner) => push(Node::Term(inner)),
                Term::Ite(c, a, b) => {
                    push(Node::Formula(c));
                    push(Node::Term(a));
                    push(Node::Term(b));
                }
            },
            Node::Enum(term) => match term {
                EnumTerm::Value(..) | EnumTerm::Var(..) => {}
                EnumTerm::Ite(c, a, b) => {
                    push(Node::Formula(c));
                    push(Node::Enum(a));
                    push(Node::Enum(b));
                }
            },
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{Time, VarId};

    #[test]
    fn counts_nodes_and_depth() {
        let x = Formula::BoolVar(VarId(0), Time::Current);
        let f = Formula::and([x.clone(), Formula::Not(Box::new(x))]);
        assert_eq!(measure(Node::Formula(&f), 100), Measure { size: 4, depth: 3 });
    }

    #[test]
    fn stops_past_the_cap() {
        let parts: Vec<Formula> = (0..1000).map(|k| Formula::BoolVar(VarId(k), Time::Current)).collect();
        let f = Formula::And(parts);
        assert_eq!(measure(Node::Formula(&f), 10).size, 11);
    }
}
