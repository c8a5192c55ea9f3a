//! The certificate's solver queries as SMT-LIB 2 files, printed from the IR by psg
//! itself (not by z3), so that a second solver can check them and a bug in z3, or in
//! psg's z3 encoding, cannot confirm itself. Each file declares the copies it uses,
//! asserts their domains and range invariants, the query's parts, and `(check-sat)`;
//! its first line says the answer the obligation needs (`; expect: unsat`).
//!
//! Encoding: reals are `Real`, ints `Int`, bools `Bool`; an enum value is its index,
//! an `Int` between 0 and the number of values; the turn of a copy is a `Bool`, true
//! for the system. Arithmetic is done over the reals (`to_real` on every int), which
//! is exact. The logic is `QF_LIRA`.

use std::collections::BTreeSet;
use std::fmt::Write;

use crate::ir::{Comparison, EnumTerm, Formula, Game, Rational, Sort, Term, Time, VarId};

use super::controller::{Expect, Query};

/// One SMT-LIB file: a name (from the obligation) and its text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SmtFile {
    pub name: String,
    pub text: String,
    pub expect: Expect,
}

/// The files of a list of queries, numbered in order.
pub fn files(game: &Game, queries: &[Query]) -> Vec<SmtFile> {
    queries
        .iter()
        .enumerate()
        .map(|(index, query)| SmtFile {
            name: format!("{index:05}-{}.smt2", slug(&query.obligation.to_string())),
            text: file(game, query),
            expect: query.expect,
        })
        .collect()
}

fn slug(text: &str) -> String {
    let mut out = String::new();
    for c in text.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    out.trim_matches('-').to_string()
}

/// The text of one query.
pub fn file(game: &Game, query: &Query) -> String {
    let mut copies = BTreeSet::new();
    for (_, current, next) in &query.parts {
        copies.insert(*current);
        copies.insert(*next);
    }
    let expect = match query.expect {
        Expect::Sat => "sat",
        Expect::Unsat => "unsat",
    };
    let mut out = String::new();
    let _ = writeln!(out, "; expect: {expect}");
    let _ = writeln!(out, "; psg certificate obligation: {}", query.obligation);
    let _ = writeln!(out, "; model: {}", game.name);
    out.push_str("(set-logic QF_LIRA)\n");
    for &copy in &copies {
        for (index, variable) in game.variables.iter().enumerate() {
            let sort = match variable.sort {
                Sort::Bool => "Bool",
                Sort::Real => "Real",
                Sort::Int | Sort::Enum(_) => "Int",
            };
            let _ = writeln!(out, "(declare-fun {} () {sort})", name(game, VarId(index), copy));
        }
        let _ = writeln!(out, "(declare-fun {} () Bool)", turn(copy));
        // Domains and ranges: true in every state.
        for (index, variable) in game.variables.iter().enumerate() {
            let bounds = match (&variable.sort, &variable.range) {
                (Sort::Enum(id), _) => Some((0.to_string(), (game.enums[id.0].values.len().max(1) - 1).to_string())),
                (Sort::Int, Some((lo, hi))) => Some((integer(&lo.ceil()), integer(&hi.floor()))),
                (_, Some((lo, hi))) => Some((real(lo), real(hi))),
                _ => None,
            };
            if let Some((lo, hi)) = bounds {
                let var = name(game, VarId(index), copy);
                let _ = writeln!(out, "(assert (and (<= {lo} {var}) (<= {var} {hi})))");
            }
        }
    }
    for (formula, current, next) in &query.parts {
        let mut printer = Printer { game, current: *current, next: *next, out: String::new() };
        printer.formula(formula);
        let _ = writeln!(out, "(assert {})", printer.out);
    }
    out.push_str("(check-sat)\n(exit)\n");
    out
}

fn name(game: &Game, var: VarId, copy: u32) -> String {
    // `|...|` quotes any name; psg names are identifiers, so no `|` or `\` occurs.
    format!("|{}@{copy}|", game.var(var).name)
}

fn turn(copy: u32) -> String {
    format!("|turn@{copy}|")
}

fn integer(value: &num_bigint::BigInt) -> String {
    if value.sign() == num_bigint::Sign::Minus {
        format!("(- {})", -value)
    } else {
        value.to_string()
    }
}

fn real(value: &Rational) -> String {
    let numer = value.numer();
    let denom = value.denom();
    let magnitude = if numer.sign() == num_bigint::Sign::Minus { -numer.clone() } else { numer.clone() };
    let body = if denom == num_bigint::BigInt::from(1) {
        format!("{magnitude}.0")
    } else {
        format!("(/ {magnitude}.0 {denom}.0)")
    };
    if numer.sign() == num_bigint::Sign::Minus {
        format!("(- {body})")
    } else {
        body
    }
}

/// Prints IR formulas as SMT-LIB terms, with an explicit stack so that deep formulas
/// cannot overflow the program's stack.
struct Printer<'g> {
    game: &'g Game,
    current: u32,
    next: u32,
    out: String,
}

enum Item<'a> {
    Formula(&'a Formula),
    Term(&'a Term),
    Enum(&'a EnumTerm),
    Text(&'static str),
    Owned(String),
}

impl Printer<'_> {
    fn copy(&self, time: Time) -> u32 {
        match time {
            Time::Current => self.current,
            Time::Next => self.next,
        }
    }

    fn formula(&mut self, formula: &Formula) {
        let mut stack = vec![Item::Formula(formula)];
        while let Some(item) = stack.pop() {
            match item {
                Item::Text(text) => self.out.push_str(text),
                Item::Owned(text) => self.out.push_str(&text),
                Item::Formula(formula) => self.push_formula(formula, &mut stack),
                Item::Term(term) => self.push_term(term, &mut stack),
                Item::Enum(term) => self.push_enum(term, &mut stack),
            }
        }
    }

    /// Pushes `(head a b ...)` for the items in order (the stack reverses them).
    fn application<'a>(head: &'static str, items: Vec<Item<'a>>, stack: &mut Vec<Item<'a>>) {
        stack.push(Item::Text(")"));
        for item in items.into_iter().rev() {
            stack.push(item);
            stack.push(Item::Text(" "));
        }
        stack.push(Item::Text(head));
        stack.push(Item::Text("("));
    }

    fn push_formula<'a>(&mut self, formula: &'a Formula, stack: &mut Vec<Item<'a>>) {
        match formula {
            Formula::Const(value) => self.out.push_str(if *value { "true" } else { "false" }),
            Formula::BoolVar(var, time) => self.out.push_str(&name(self.game, *var, self.copy(*time))),
            Formula::Turn(player) => match player {
                crate::ir::Player::System => self.out.push_str(&turn(self.current)),
                crate::ir::Player::Environment => {
                    self.out.push_str(&format!("(not {})", turn(self.current)));
                }
            },
            Formula::Not(inner) => Self::application("not", vec![Item::Formula(inner)], stack),
            Formula::And(parts) if parts.is_empty() => self.out.push_str("true"),
            Formula::Or(parts) if parts.is_empty() => self.out.push_str("false"),
            Formula::And(parts) => Self::application("and", parts.iter().map(Item::Formula).collect(), stack),
            Formula::Or(parts) => Self::application("or", parts.iter().map(Item::Formula).collect(), stack),
            Formula::Implies(a, b) => Self::application("=>", vec![Item::Formula(a), Item::Formula(b)], stack),
            Formula::Iff(a, b) => Self::application("=", vec![Item::Formula(a), Item::Formula(b)], stack),
            Formula::Ite(c, a, b) => {
                Self::application("ite", vec![Item::Formula(c), Item::Formula(a), Item::Formula(b)], stack)
            }
            Formula::EnumEq(a, b) => Self::application("=", vec![Item::Enum(a), Item::Enum(b)], stack),
            Formula::Compare(op, a, b) => {
                let items = vec![Item::Term(a), Item::Term(b)];
                match op {
                    Comparison::Eq => Self::application("=", items, stack),
                    Comparison::Ne => {
                        stack.push(Item::Text(")"));
                        Self::application("=", items, stack);
                        stack.push(Item::Text("(not "));
                    }
                    Comparison::Lt => Self::application("<", items, stack),
                    Comparison::Le => Self::application("<=", items, stack),
                    Comparison::Gt => Self::application(">", items, stack),
                    Comparison::Ge => Self::application(">=", items, stack),
                }
            }
        }
    }

    fn push_term<'a>(&mut self, term: &'a Term, stack: &mut Vec<Item<'a>>) {
        match term {
            Term::Const(value) => self.out.push_str(&real(value)),
            Term::Var(var, time) => {
                let text = name(self.game, *var, self.copy(*time));
                match self.game.var(*var).sort {
                    Sort::Int => self.out.push_str(&format!("(to_real {text})")),
                    _ => self.out.push_str(&text),
                }
            }
            Term::Add(parts) if parts.is_empty() => self.out.push_str("0.0"),
            Term::Add(parts) if parts.len() == 1 => stack.push(Item::Term(&parts[0])),
            Term::Add(parts) => Self::application("+", parts.iter().map(Item::Term).collect(), stack),
            Term::Scale(factor, inner) => {
                Self::application("*", vec![Item::Owned(real(factor)), Item::Term(inner)], stack)
            }
            Term::Ite(c, a, b) => Self::application("ite", vec![Item::Formula(c), Item::Term(a), Item::Term(b)], stack),
        }
    }

    fn push_enum<'a>(&mut self, term: &'a EnumTerm, stack: &mut Vec<Item<'a>>) {
        match term {
            EnumTerm::Value(_, index) => self.out.push_str(&index.to_string()),
            EnumTerm::Var(var, time) => self.out.push_str(&name(self.game, *var, self.copy(*time))),
            EnumTerm::Ite(c, a, b) => {
                Self::application("ite", vec![Item::Formula(c), Item::Enum(a), Item::Enum(b)], stack)
            }
        }
    }
}
