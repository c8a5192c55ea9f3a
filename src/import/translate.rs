//! From a parsed `.rpg` file to psg source: names resolved (variables and locations),
//! terms typed and turned into psg expressions, each location's `if`/`sys` tree
//! flattened into one clause per choice (the path's conditions conjoined), and the
//! model written in the encoding asked for (docs/import.md has the semantics and the
//! mapping of each construct).

use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};

use super::expr::{Comparison, Expr};
use super::parser::{Choice, Name, Role, RpgFile, Sexp, Transition};
use crate::diagnostic::Diagnostic;
use crate::syntax::Span;

/// How the game's step is split between psg's two players.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// The system's move only picks the choice; the environment's move applies it
    /// and picks the inputs afresh, in one branch per choice. The default: on the
    /// public safety games psg solves it 1.3 to 40 times faster (docs/import.md).
    #[default]
    Fused,
    /// The system's move applies its choice as system updates (`system { when … }`);
    /// the environment's move picks the inputs afresh.
    Update,
}

/// The objective a `type` line names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    Safety,
    Reach,
    Buechi,
    CoBuechi,
    Parity,
}

impl Objective {
    fn read(text: &str) -> Option<Objective> {
        Some(match text {
            "Safety" => Objective::Safety,
            "Reach" => Objective::Reach,
            "Buechi" => Objective::Buechi,
            // rpgsolve reads `coBuechi`; the capitalised spelling is accepted too.
            "coBuechi" | "CoBuechi" => Objective::CoBuechi,
            "Parity" => Objective::Parity,
            _ => return None,
        })
    }
}

/// A value's sort in the game.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sort {
    Bool,
    Int,
    Real,
}

impl Sort {
    fn read(text: &str) -> Option<Sort> {
        // `BInt` and `BReal` are rpgsolve's hint that the variable stays bounded
        // (domain knowledge for its heuristics), not a bound: they are `int` and `real`.
        Some(match text {
            "Bool" => Sort::Bool,
            "Int" | "BInt" => Sort::Int,
            "Real" | "BReal" => Sort::Real,
            _ => return None,
        })
    }

    fn psg(self) -> &'static str {
        match self {
            Sort::Bool => "bool",
            Sort::Int => "int",
            Sort::Real => "real",
        }
    }

    fn numeric(self) -> bool {
        self != Sort::Bool
    }

    fn describe(self) -> &'static str {
        match self {
            Sort::Bool => "a Boolean",
            Sort::Int => "an integer",
            Sort::Real => "a real",
        }
    }
}

struct Variable {
    psg: String,
    sort: Sort,
    role: Role,
}

struct Location {
    raw: String,
    span: Span,
    psg: String,
    value: u64,
}

/// One choice after flattening: its assignments (identity ones dropped) and target.
struct Move {
    assignments: Vec<(usize, Expr)>,
    target: usize,
}

/// A leaf of a location's transition tree: the conditions on the way there.
struct Leaf {
    location: usize,
    path: Vec<Expr>,
    moves: Vec<Move>,
}

/// The translated model and what the CLI reports about it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Imported {
    /// The psg source (not yet formatted).
    pub source: String,
    pub objective: Objective,
}

/// What psg reserves: its keywords and the built-in functions.
fn reserved(name: &str) -> bool {
    crate::syntax::lexer::KEYWORDS.contains(&name) || matches!(name, "abs" | "min" | "max")
}

/// Names made psg identifiers, each distinct from the others, with the renamings
/// recorded for the model's header.
#[derive(Default)]
struct Names {
    taken: BTreeSet<String>,
    renamed: Vec<String>,
}

impl Names {
    /// `raw` as a psg identifier: characters psg does not allow become `_`, a leading
    /// digit gets `v_` before it, a keyword `_` after it, and a name already taken a
    /// number (`_2`, `_3`, ...).
    fn claim(&mut self, raw: &str, what: &str) -> String {
        let mut name: String =
            raw.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
        let mut reason = if name != raw { Some("not a psg identifier") } else { None };
        if name.is_empty() || name.starts_with(|c: char| c.is_ascii_digit()) {
            name = format!("v_{name}");
            reason = Some("not a psg identifier");
        }
        if reserved(&name) {
            name.push('_');
            reason = Some("a psg keyword");
        }
        let base = name.clone();
        let mut counter = 2;
        while self.taken.contains(&name) {
            name = format!("{base}_{counter}");
            counter += 1;
            reason = reason.or(Some("the name is taken"));
        }
        self.taken.insert(name.clone());
        if let Some(reason) = reason {
            self.renamed.push(format!("{what} `{raw}` is `{name}` ({reason})"));
        }
        name
    }

    /// A name psg's encoding introduces: `preferred`, or with a number if taken.
    fn fresh(&mut self, preferred: &str) -> String {
        let mut name = preferred.to_string();
        let mut counter = 2;
        while self.taken.contains(&name) {
            name = format!("{preferred}_{counter}");
            counter += 1;
        }
        self.taken.insert(name.clone());
        name
    }
}

fn error(code: &'static str, message: impl Into<String>, span: Span, label: impl Into<String>) -> Diagnostic {
    Diagnostic::error(code, message, span, label)
}

/// Digits and dots with at least one digit: rpgsolve and Issy read any number of dots.
fn is_number(text: &str) -> bool {
    text.chars().all(|c| c == '.' || c.is_ascii_digit()) && text.chars().any(|c| c.is_ascii_digit())
}

/// A numeral as psg writes it: `.5` is `0.5`, `3.` is `3`. A numeral with more than
/// one dot, such as the published Cinderella files' `2.0.0`, is read as rpgsolve and
/// Issy read it (their `tryParseRat`): each group of digits after a dot adds its own
/// decimal fraction, so `2.0.0` is 2.0 and `1.5.5` is 2.0.
fn psg_number(text: &str) -> String {
    let mut groups = text.split('.');
    let whole = groups.next().unwrap_or("");
    let fractions: Vec<&str> = groups.filter(|group| !group.is_empty()).collect();
    let whole = if whole.is_empty() { "0" } else { whole };
    match fractions.as_slice() {
        [] => whole.to_string(),
        [fraction] => format!("{whole}.{fraction}"),
        _ => {
            // Exact: digits of the sum at the longest fraction's scale, carried by hand
            // (the numerals may be longer than any machine integer).
            let scale = fractions.iter().map(|fraction| fraction.len()).max().unwrap_or(0);
            let mut digits: Vec<u32> = vec![0; scale];
            let mut carry = 0u32;
            for fraction in &fractions {
                for (place, digit) in fraction.chars().enumerate() {
                    digits[place] += digit.to_digit(10).unwrap_or(0);
                }
            }
            for place in (0..scale).rev() {
                let total = digits[place] + carry;
                digits[place] = total % 10;
                carry = total / 10;
            }
            let whole = add_small(whole, carry);
            let fraction: String = digits.iter().map(|digit| char::from(b'0' + *digit as u8)).collect();
            let fraction = fraction.trim_end_matches('0');
            if fraction.is_empty() {
                whole
            } else {
                format!("{whole}.{fraction}")
            }
        }
    }
}

/// The decimal numeral `whole` plus `carry`, both natural numbers.
fn add_small(whole: &str, carry: u32) -> String {
    let mut digits: Vec<u32> = whole.chars().map(|c| c.to_digit(10).unwrap_or(0)).collect();
    let mut carry = carry;
    for digit in digits.iter_mut().rev() {
        let total = *digit + carry;
        *digit = total % 10;
        carry = total / 10;
    }
    let mut out = String::new();
    if carry > 0 {
        out.push_str(&carry.to_string());
    }
    out.extend(digits.iter().map(|digit| char::from(b'0' + *digit as u8)));
    out
}

fn is_zero(expr: &Expr) -> bool {
    matches!(expr, Expr::Number(text) if text.chars().all(|c| c == '0' || c == '.'))
}

struct Translator {
    variables: Vec<Variable>,
    variable_index: BTreeMap<String, usize>,
    locations: Vec<Location>,
    location_index: BTreeMap<String, usize>,
    pending: RefCell<Vec<Diagnostic>>,
    /// Numerals with more than one dot and how they were read, for the header.
    readings: RefCell<BTreeSet<String>>,
}

impl Translator {
    fn location(&self, name: &Name) -> Result<usize, Diagnostic> {
        self.location_index.get(&name.text).copied().ok_or_else(|| {
            let known: Vec<&str> = self.locations.iter().map(|l| l.raw.as_str()).collect();
            error("I0005", format!("no location `{}` is declared", name.text), name.span, "not a location")
                .with_note(format!("the locations are {}", known.join(", ")))
        })
    }

    /// A term as a psg expression with its sort.
    fn term(&self, sexp: &Sexp) -> Result<(Expr, Sort), Diagnostic> {
        match sexp {
            Sexp::Atom(name) => self.atom(name),
            Sexp::List(items, span) => {
                let Some((head, arguments)) = items.split_first() else {
                    return Err(error("I0007", "an empty term `()`", *span, "empty"));
                };
                match head {
                    Sexp::Atom(operator) => self.application(operator, arguments, *span),
                    // `((+ x 1))`: rpgsolve reads a list of one term as that term.
                    Sexp::List(..) if arguments.is_empty() => self.term(head),
                    Sexp::List(..) => Err(error(
                        "I0007",
                        "a term applies a term: the head of a list must be an operator",
                        head.span(),
                        "not an operator",
                    )),
                }
            }
        }
    }

    fn atom(&self, name: &Name) -> Result<(Expr, Sort), Diagnostic> {
        match name.text.as_str() {
            "true" => return Ok((Expr::Bool(true), Sort::Bool)),
            "false" => return Ok((Expr::Bool(false), Sort::Bool)),
            _ => {}
        }
        if is_number(&name.text) {
            let sort = if name.text.contains('.') { Sort::Real } else { Sort::Int };
            let number = psg_number(&name.text);
            if name.text.matches('.').count() > 1 {
                self.readings.borrow_mut().insert(format!("`{}` is {number}", name.text));
            }
            return Ok((Expr::Number(number), sort));
        }
        match self.variable_index.get(&name.text) {
            Some(&index) => Ok((Expr::Var(self.variables[index].psg.clone()), self.variables[index].sort)),
            None => {
                let mut diagnostic =
                    error("I0005", format!("no variable `{}` is declared", name.text), name.span, "not declared");
                if self.location_index.contains_key(&name.text) {
                    diagnostic = diagnostic.with_note("it is a location; terms are over inputs and outputs");
                }
                Err(diagnostic)
            }
        }
    }

    fn arguments(&self, arguments: &[Sexp]) -> Result<Vec<(Expr, Sort, Span)>, Diagnostic> {
        arguments.iter().map(|argument| self.term(argument).map(|(expr, sort)| (expr, sort, argument.span()))).collect()
    }

    fn application(&self, operator: &Name, arguments: &[Sexp], span: Span) -> Result<(Expr, Sort), Diagnostic> {
        let op = operator.text.as_str();
        let arity = |low: usize, high: Option<usize>| -> Result<(), Diagnostic> {
            let count = arguments.len();
            if count < low || high.is_some_and(|high| count > high) {
                let wanted = match high {
                    Some(high) if high == low => format!("{low}"),
                    Some(high) => format!("{low} to {high}"),
                    None => format!("at least {low}"),
                };
                return Err(error(
                    "I0007",
                    format!("`{op}` takes {wanted} argument{}, not {count}", if wanted == "1" { "" } else { "s" }),
                    span,
                    "wrong number of arguments",
                ));
            }
            Ok(())
        };
        let want = |(expr, sort, at): (Expr, Sort, Span), boolean: bool| -> Result<(Expr, Sort), Diagnostic> {
            if (sort == Sort::Bool) == boolean {
                Ok((expr, sort))
            } else {
                Err(error(
                    "I0007",
                    format!(
                        "`{op}` needs {} here, not {}",
                        if boolean { "a formula" } else { "a number" },
                        sort.describe()
                    ),
                    at,
                    if boolean { "not a formula" } else { "not a number" },
                ))
            }
        };
        let numeric_sort =
            |parts: &[(Expr, Sort)]| if parts.iter().any(|(_, s)| *s == Sort::Real) { Sort::Real } else { Sort::Int };
        match op {
            "and" | "or" | "not" | "=>" => {
                let parts: Vec<Expr> = self
                    .arguments(arguments)?
                    .into_iter()
                    .map(|part| want(part, true).map(|(expr, _)| expr))
                    .collect::<Result<_, _>>()?;
                let expr = match op {
                    "and" => match parts.len() {
                        0 => Expr::Bool(true),
                        1 => parts.into_iter().next().unwrap_or(Expr::Bool(true)),
                        _ => Expr::And(parts),
                    },
                    "or" => match parts.len() {
                        0 => Expr::Bool(false),
                        1 => parts.into_iter().next().unwrap_or(Expr::Bool(false)),
                        _ => Expr::Or(parts),
                    },
                    "not" => {
                        arity(1, Some(1))?;
                        Expr::negation(parts.into_iter().next().unwrap_or(Expr::Bool(true)))
                    }
                    _ => {
                        arity(2, None)?;
                        // Right-associative, as SMT-LIB's `=>`.
                        let mut parts = parts.into_iter().rev();
                        let last = parts.next().unwrap_or(Expr::Bool(true));
                        parts.fold(last, |right, left| Expr::Implies(Box::new(left), Box::new(right)))
                    }
                };
                Ok((expr, Sort::Bool))
            }
            "=" | "distinct" | "<" | "<=" | ">" | ">=" => {
                arity(2, None)?;
                let parts = self.arguments(arguments)?;
                let boolean = parts[0].1 == Sort::Bool;
                if !matches!(op, "=" | "distinct") && boolean {
                    want(parts[0].clone(), false)?;
                }
                let parts: Vec<Expr> =
                    parts.into_iter().map(|part| want(part, boolean).map(|(e, _)| e)).collect::<Result<_, _>>()?;
                let compare = |a: &Expr, b: &Expr| -> Expr {
                    let (a, b) = (a.clone(), b.clone());
                    match (op, boolean) {
                        ("=", true) => Expr::Iff(Box::new(a), Box::new(b)),
                        ("distinct", true) => Expr::negation(Expr::Iff(Box::new(a), Box::new(b))),
                        ("=", false) => Expr::compare(Comparison::Equal, a, b),
                        ("distinct", false) => Expr::compare(Comparison::NotEqual, a, b),
                        ("<", _) => Expr::compare(Comparison::Less, a, b),
                        ("<=", _) => Expr::compare(Comparison::LessEqual, a, b),
                        (">", _) => Expr::compare(Comparison::Greater, a, b),
                        _ => Expr::compare(Comparison::GreaterEqual, a, b),
                    }
                };
                let mut pairs = Vec::new();
                if op == "distinct" {
                    for (i, a) in parts.iter().enumerate() {
                        for b in &parts[i + 1..] {
                            pairs.push(compare(a, b));
                        }
                    }
                } else {
                    for pair in parts.windows(2) {
                        pairs.push(compare(&pair[0], &pair[1]));
                    }
                }
                Ok((Expr::and(pairs), Sort::Bool))
            }
            "+" | "-" | "*" | "/" | "abs" | "to_real" => {
                arity(1, if matches!(op, "abs" | "to_real") { Some(1) } else { None })?;
                if op == "/" {
                    arity(2, None)?;
                }
                let parts: Vec<(Expr, Sort)> =
                    self.arguments(arguments)?.into_iter().map(|part| want(part, false)).collect::<Result<_, _>>()?;
                let sort = numeric_sort(&parts);
                if op == "*" && parts.iter().filter(|(expr, _)| !expr.is_constant()).count() > 1 {
                    return Err(error(
                        "I0008",
                        "a product of two variables is not linear, and psg's terms are",
                        span,
                        "non-linear",
                    ));
                }
                if op == "/" {
                    for ((divisor, _), argument) in parts.iter().zip(arguments).skip(1) {
                        if !divisor.is_constant() {
                            return Err(error(
                                "I0008",
                                "division by a variable is not linear, and psg's terms are",
                                argument.span(),
                                "not a constant",
                            ));
                        }
                        if is_zero(divisor) {
                            return Err(error("I0008", "division by zero", argument.span(), "zero"));
                        }
                    }
                }
                let mut exprs: Vec<Expr> = parts.into_iter().map(|(expr, _)| expr).collect();
                let expr = match op {
                    "abs" => Expr::Abs(Box::new(exprs.remove(0))),
                    "to_real" => exprs.remove(0),
                    _ if exprs.len() == 1 && op == "-" => Expr::Neg(Box::new(exprs.remove(0))),
                    _ if exprs.len() == 1 => exprs.remove(0),
                    "+" => Expr::Add(exprs),
                    "-" => Expr::Sub(exprs),
                    "*" => Expr::Mul(exprs),
                    _ => {
                        let mut exprs = exprs.into_iter();
                        let first = exprs.next().unwrap_or(Expr::Number("0".into()));
                        exprs.fold(first, |a, b| Expr::Div(Box::new(a), Box::new(b)))
                    }
                };
                let sort = match op {
                    "/" | "to_real" => Sort::Real,
                    _ => sort,
                };
                Ok((expr, sort))
            }
            "ite" => {
                arity(3, Some(3))?;
                let mut parts = self.arguments(arguments)?;
                let otherwise = parts.pop();
                let then = parts.pop();
                let (Some(condition), Some(then), Some(otherwise)) = (parts.pop(), then, otherwise) else {
                    return Err(error("I0007", "`ite` takes 3 arguments", span, "wrong number of arguments"));
                };
                let (condition, _) = want(condition, true)?;
                let boolean = then.1 == Sort::Bool;
                let then = want(then, boolean)?;
                let otherwise = want(otherwise, boolean)?;
                let sort = if boolean { Sort::Bool } else { numeric_sort(&[then.clone(), otherwise.clone()]) };
                Ok((Expr::Ite(Box::new(condition), Box::new(then.0), Box::new(otherwise.0)), sort))
            }
            "mod" | "div" | "let" | "forall" | "exists" => {
                let (message, help) = match op {
                    "mod" | "div" => (
                        format!("`{op}` of an unbounded integer has no psg form"),
                        "psg's `%` needs an `int[LO..HI]` variable; the game's integers are unbounded",
                    ),
                    "let" => ("`let` is not supported".to_string(), "write the bound terms out in place"),
                    _ => (
                        format!("`{op}`: a quantifier in a condition or an update"),
                        "the game's conditions must be quantifier-free (rpgsolve refuses quantifiers there too)",
                    ),
                };
                Err(error("I0008", message, operator.span, "not supported").with_help(help))
            }
            _ => {
                let message = if self.variable_index.contains_key(op) {
                    format!("`{op}` is a variable, not a function")
                } else {
                    format!("no function `{op}` is known")
                };
                Err(error("I0005", message, operator.span, "not a function").with_note(
                    "the functions are and, or, not, =>, =, distinct, <, <=, >, >=, +, -, *, /, abs, to_real, ite",
                ))
            }
        }
    }

    fn choice(&self, choice: &Choice) -> Result<Move, Diagnostic> {
        let target = self.location(&choice.target)?;
        let mut assignments: Vec<(usize, Expr)> = Vec::new();
        let mut seen = BTreeSet::new();
        for (variable, value) in &choice.assignments {
            let Some(&index) = self.variable_index.get(&variable.text) else {
                return Err(error(
                    "I0005",
                    format!("no variable `{}` is declared", variable.text),
                    variable.span,
                    "not declared",
                ));
            };
            let declared = &self.variables[index];
            if declared.role != Role::Output {
                return Err(error(
                    "I0009",
                    format!("`{}` is an input: only outputs (program variables) are assigned", variable.text),
                    variable.span,
                    "an input",
                )
                .with_help("the environment picks the inputs in every step; assign an output instead"));
            }
            if !seen.insert(index) {
                return Err(error(
                    "I0009",
                    format!("`{}` is assigned twice in one choice", variable.text),
                    variable.span,
                    "assigned again",
                ));
            }
            let (expr, sort) = self.term(value)?;
            let fits = match declared.sort {
                Sort::Bool => sort == Sort::Bool,
                Sort::Int => sort == Sort::Int,
                Sort::Real => sort.numeric(),
            };
            if !fits {
                return Err(error(
                    "I0007",
                    format!("`{}` is {} and is given {}", variable.text, declared.sort.describe(), sort.describe()),
                    value.span(),
                    format!("{} value", sort.describe()),
                ));
            }
            // `(x x)` keeps x, as an unmentioned output does.
            if expr != Expr::Var(declared.psg.clone()) {
                assignments.push((index, expr));
            }
        }
        Ok(Move { assignments, target })
    }

    /// The leaves of a location's tree, in source order (`then` before `else`).
    fn leaves(&self, location: usize, body: &Transition, path: &mut Vec<Expr>, out: &mut Vec<Leaf>) {
        match body {
            Transition::If { condition, then, otherwise } => {
                let condition = match self.term(condition) {
                    Ok((expr, Sort::Bool)) => expr,
                    Ok((_, sort)) => {
                        self.push(error(
                            "I0007",
                            format!("an `if` condition must be a formula, not {}", sort.describe()),
                            condition.span(),
                            "not a formula",
                        ));
                        return;
                    }
                    Err(diagnostic) => {
                        self.push(diagnostic);
                        return;
                    }
                };
                path.push(condition.clone());
                self.leaves(location, then, path, out);
                path.pop();
                path.push(Expr::negation(condition));
                self.leaves(location, otherwise, path, out);
                path.pop();
            }
            Transition::Sys { choices, .. } => {
                let mut moves = Vec::new();
                for choice in choices {
                    match self.choice(choice) {
                        Ok(step) => moves.push(step),
                        Err(diagnostic) => self.push(diagnostic),
                    }
                }
                if moves.len() == choices.len() {
                    out.push(Leaf { location, path: path.clone(), moves });
                }
            }
            Transition::Goto(target) => match self.location(target) {
                Ok(target) => out.push(Leaf {
                    location,
                    path: path.clone(),
                    moves: vec![Move { assignments: Vec::new(), target }],
                }),
                Err(diagnostic) => self.push(diagnostic),
            },
        }
    }

    fn push(&self, diagnostic: Diagnostic) {
        // Through a cell, so that `leaves` recurses on a shared borrow.
        self.pending.borrow_mut().push(diagnostic);
    }
}

/// The header comment's explanation of the encoding, one line each.
fn encoding_note(encoding: Encoding, location: &str, choice: &str) -> Vec<String> {
    let mut lines = vec![
        format!("The location is the input `{location}`. The game's inputs are inputs the environment picks"),
        "afresh in every step; its outputs (program variables) are inputs only the system's".to_string(),
        format!("choices change. The output `{choice}` picks among the choices of the `sys (...)` the"),
        format!("step reaches, first to last (a `{choice}` past the last takes the last)."),
    ];
    lines.extend(match encoding {
        Encoding::Update => [
            "The system's move applies its choice (system updates: the assignments, evaluated".to_string(),
            "in the state before the move, and the new location); the environment's move then".to_string(),
            "picks the next inputs. Everything is observed (the game has full information).".to_string(),
        ],
        Encoding::Fused => [
            "The system's move only picks; the environment's move applies the choice (the".to_string(),
            "assignments and the new location) and picks the next inputs, in one branch per".to_string(),
            "choice. Everything is observed (the game has full information).".to_string(),
        ],
    });
    let name = match encoding {
        Encoding::Fused => "fused",
        Encoding::Update => "update",
    };
    lines.push(format!("(`psg import --encoding {name}`; psg's docs/import.md has the details.)"));
    lines
}

/// Translates a parsed `.rpg` file into psg source (unformatted); `file_name` names
/// the source in the header and `game_name` is the model's name. Every problem found
/// is reported (in source order); a parity objective, which psg cannot state, is
/// refused (I0010) once the rest of the file is known to be good.
pub fn translate(
    file: &RpgFile,
    file_name: &str,
    game_name: &str,
    encoding: Encoding,
) -> Result<Imported, Vec<Diagnostic>> {
    let mut diagnostics = Vec::new();
    let start = Span::new(0, 0);
    let objective = match file.objectives.split_first() {
        None => {
            diagnostics.push(
                error("I0006", "the file has no `type` line, so no objective", start, "no objective")
                    .with_help("start the file with `type Safety`"),
            );
            None
        }
        Some((first, rest)) => {
            for again in rest {
                diagnostics.push(error("I0004", "a second `type` line", again.span, "the objective again"));
            }
            match Objective::read(&first.text) {
                Some(objective) => Some((objective, first)),
                None => {
                    diagnostics.push(
                        error("I0003", format!("unknown objective `{}`", first.text), first.span, "not an objective")
                            .with_note("the objectives are Safety, Reach, Buechi, coBuechi and Parity"),
                    );
                    None
                }
            }
        }
    };

    let mut names = Names::default();
    let mut translator = Translator {
        variables: Vec::new(),
        variable_index: BTreeMap::new(),
        locations: Vec::new(),
        location_index: BTreeMap::new(),
        pending: RefCell::new(Vec::new()),
        readings: RefCell::new(BTreeSet::new()),
    };
    for variable in &file.variables {
        let Some(sort) = Sort::read(&variable.sort.text) else {
            diagnostics.push(
                error("I0003", format!("unknown sort `{}`", variable.sort.text), variable.sort.span, "not a sort")
                    .with_note("the sorts are Int, Real, Bool, BInt and BReal"),
            );
            continue;
        };
        if translator.variable_index.contains_key(&variable.name.text) {
            diagnostics.push(error(
                "I0004",
                format!("the variable `{}` is declared twice", variable.name.text),
                variable.name.span,
                "declared again",
            ));
            continue;
        }
        let psg = names.claim(&variable.name.text, "variable");
        translator.variable_index.insert(variable.name.text.clone(), translator.variables.len());
        translator.variables.push(Variable { psg, sort, role: variable.role });
    }
    for location in &file.locations {
        if translator.location_index.contains_key(&location.name.text) {
            diagnostics.push(error(
                "I0004",
                format!("the location `{}` is declared twice", location.name.text),
                location.name.span,
                "declared again",
            ));
            continue;
        }
        let Ok(value) = location.value.text.parse::<u64>() else {
            diagnostics.push(
                error(
                    "I0011",
                    format!(
                        "the value of location `{}` is `{}`, not a natural number",
                        location.name.text, location.value.text
                    ),
                    location.value.span,
                    "not a natural number",
                )
                .with_help("write `loc NAME 1` for a location in the objective's set, `loc NAME 0` for one outside it"),
            );
            continue;
        };
        let psg = names.claim(&location.name.text, "location");
        translator.location_index.insert(location.name.text.clone(), translator.locations.len());
        translator.locations.push(Location { raw: location.name.text.clone(), span: location.name.span, psg, value });
    }

    let initial = match file.inits.split_first() {
        None => {
            diagnostics.push(
                error("I0006", "the file has no `init` line, so no initial location", start, "no initial location")
                    .with_help("add `init LOCATION`"),
            );
            None
        }
        Some((first, rest)) => {
            for again in rest {
                diagnostics.push(error("I0004", "a second `init` line", again.span, "the initial location again"));
            }
            match translator.location(first) {
                Ok(index) => Some(index),
                Err(diagnostic) => {
                    diagnostics.push(diagnostic);
                    None
                }
            }
        }
    };

    let mut bodies: BTreeMap<usize, &Transition> = BTreeMap::new();
    for trans in &file.transitions {
        match translator.location(&trans.location) {
            Ok(index) if bodies.contains_key(&index) => diagnostics.push(error(
                "I0004",
                format!("a second `trans` for location `{}`", trans.location.text),
                trans.location.span,
                "its transition again",
            )),
            Ok(index) => {
                bodies.insert(index, &trans.body);
            }
            Err(diagnostic) => diagnostics.push(diagnostic),
        }
    }
    let mut leaves = Vec::new();
    for (index, location) in translator.locations.iter().enumerate() {
        match bodies.get(&index) {
            Some(body) => translator.leaves(index, body, &mut Vec::new(), &mut leaves),
            None => diagnostics.push(
                error("I0006", format!("location `{}` has no `trans`", location.raw), location.span, "no transition")
                    .with_help(format!("add `trans {0} {0}` for a location the game stays in", location.raw)),
            ),
        }
    }
    diagnostics.append(&mut translator.pending.borrow_mut());
    let (Some((objective, objective_name)), Some(initial), true) = (objective, initial, diagnostics.is_empty()) else {
        diagnostics.sort_by_key(|diagnostic| (diagnostic.span().start, diagnostic.code));
        return Err(diagnostics);
    };
    if objective == Objective::Parity {
        return Err(vec![error(
            "I0010",
            format!(
                "the objective `{}` is not supported yet: psg imports safety, reach, Büchi and co-Büchi games",
                objective_name.text
            ),
            objective_name.span,
            "a parity objective",
        )
        .with_help("psg solves safety (`always not`), reach (`eventually`), Büchi (`always eventually`) and co-Büchi (`eventually always`) games; parity objectives are not supported yet")]);
    }
    Ok(Imported {
        source: write(&translator, &leaves, initial, Written { file_name, game_name, encoding, objective }, names),
        objective,
    })
}

/// What the written model says beside the game: where it came from, its name, the
/// encoding asked for and the objective.
struct Written<'a> {
    file_name: &'a str,
    game_name: &'a str,
    encoding: Encoding,
    objective: Objective,
}

/// Whether the fused encoding may let the environment pick the inputs in the move that
/// reads them rather than in the move before: when no choice of the system's depends on
/// them (every leaf with two or more choices reads no input, in its conditions or its
/// values). The game's step lets the system see the inputs before it picks; where its
/// pick does not depend on them, seeing them one move later, in the state the move
/// leads to, changes nothing, and the inputs of the state before are then read by no
/// formula. On neider-follow (inputs `stax`, `stay`, `incx`, `incy` pick robot 1's
/// step where the system has no choice) the symbolic regions fell from 86,600 atoms
/// to 22,973, and abstraction refinement went from a strategy too large to check to a
/// verdict.
fn fresh_inputs(encoding: Encoding, inputs: &[&Variable], leaves: &[Leaf]) -> bool {
    if encoding != Encoding::Fused || inputs.is_empty() {
        return false;
    }
    let names: BTreeSet<String> = inputs.iter().map(|v| v.psg.clone()).collect();
    leaves.iter().filter(|leaf| leaf.moves.len() > 1).all(|leaf| {
        !leaf.path.iter().any(|condition| condition.mentions(&names))
            && leaf.moves.iter().all(|step| step.assignments.iter().all(|(_, value)| !value.mentions(&names)))
    })
}

fn write(translator: &Translator, leaves: &[Leaf], initial: usize, written: Written<'_>, mut names: Names) -> String {
    let Written { file_name, game_name, encoding, objective } = written;
    let type_name = names.fresh("Location");
    let location = names.fresh("loc");
    let choice = names.fresh("choice");
    let choices = leaves.iter().map(|leaf| leaf.moves.len()).max().unwrap_or(1).max(1);
    let variables = &translator.variables;
    let locations = &translator.locations;
    let inputs: Vec<&Variable> = variables.iter().filter(|v| v.role == Role::Input).collect();
    let outputs: Vec<&Variable> = variables.iter().filter(|v| v.role == Role::Output).collect();
    let fresh = fresh_inputs(encoding, &inputs, leaves);
    // Safety: the locations of value 0 are to be avoided; reach: those of nonzero value
    // are to be reached (rpgsolve's `extractPos`, the same set for both).
    let unsafe_locations: Vec<&Location> = locations.iter().filter(|l| l.value == 0).collect();
    let goal_locations: Vec<&Location> = locations.iter().filter(|l| l.value != 0).collect();

    let mut out = String::new();
    let mut line = |text: &str| {
        out.push_str(text);
        out.push('\n');
    };
    line(&format!("// Imported by `psg import` from {file_name}, a reactive program game whose objective"));
    line(match objective {
        Objective::Reach => "// is reach: the system wins if the game enters a location of nonzero value.",
        Objective::Buechi => {
            "// is Büchi: the system wins if the game enters locations of nonzero value infinitely often."
        }
        Objective::CoBuechi => {
            "// is co-Büchi: the system wins if the game eventually stays in locations of nonzero value."
        }
        Objective::Safety | Objective::Parity => {
            "// is safety: the system wins if the game never enters a location of value 0."
        }
    });
    line("//");
    for text in encoding_note(encoding, &location, &choice) {
        line(&format!("// {text}"));
    }
    if fresh {
        line("//");
        line("// No choice of the system's depends on the inputs, so the environment picks them in");
        line("// the move that reads them (primed there): the system sees them in the state after.");
    }
    if !names.renamed.is_empty() {
        line("//");
        line("// Renamed for psg:");
        for renamed in &names.renamed {
            line(&format!("//   {renamed}"));
        }
    }
    let readings = translator.readings.borrow();
    if !readings.is_empty() {
        line("//");
        line("// Numerals with more than one dot, read as rpgsolve and Issy read them (each group");
        line("// after a dot adds its own decimal fraction):");
        for reading in readings.iter() {
            line(&format!("//   {reading}"));
        }
    }
    line(&format!("game {game_name}"));
    line("");
    let values: Vec<&str> = locations.iter().map(|l| l.psg.as_str()).collect();
    line(&format!("enum {type_name} {{ {} }}", values.join(", ")));
    line("");
    if !inputs.is_empty() {
        line("// The game's inputs: the environment picks them in every step.");
        for variable in &inputs {
            line(&format!("input {}: {}", variable.psg, variable.sort.psg()));
        }
    }
    if !outputs.is_empty() {
        line("// The game's outputs: only the system's choices change them.");
        for variable in &outputs {
            line(&format!("input {}: {}", variable.psg, variable.sort.psg()));
        }
    }
    line("// Where the game is, and the system's pick of a choice.");
    line(&format!("input {location}: {type_name}"));
    line(&format!("output {choice}: int[1..{choices}]"));
    line("");
    // One line per variable, so that a sensor model is one word's edit away
    // (`observe x never`).
    for variable in variables {
        line(&format!("observe {} always", variable.psg));
    }
    line(&format!("observe {location} always"));
    line("");
    line(&format!("// The game starts in `{}` with any values of its variables.", locations[initial].raw));
    line(&format!("init {location} == {}", locations[initial].psg));
    line("");

    let at = |index: usize| {
        Expr::compare(Comparison::Equal, Expr::Var(location.clone()), Expr::Var(locations[index].psg.clone()))
    };
    let frees: Vec<Expr> = inputs.iter().map(|v| Expr::Var(format!("free {}", v.psg))).collect();
    let input_names: BTreeSet<String> = inputs.iter().map(|v| v.psg.clone()).collect();
    let mut clauses: Vec<(usize, String)> = Vec::new();
    for leaf in leaves {
        let count = leaf.moves.len();
        // With fresh inputs, the conditions that read them are the environment's
        // choice in this move (the inputs primed), the rest the branch's guard.
        let (guard_path, drawn): (Vec<Expr>, Vec<Expr>) = if fresh {
            leaf.path.iter().cloned().partition(|condition| !condition.mentions(&input_names))
        } else {
            (leaf.path.clone(), Vec::new())
        };
        for (number, step) in leaf.moves.iter().enumerate() {
            let number = number + 1;
            let mut condition = vec![at(leaf.location)];
            condition.extend(guard_path.iter().cloned());
            if count > 1 {
                // The last choice also takes the letters past it.
                let op = if number < count || count == choices { Comparison::Equal } else { Comparison::GreaterEqual };
                condition.push(Expr::compare(op, Expr::Var(choice.clone()), Expr::Number(number.to_string())));
            }
            let mut body: Vec<Expr> = drawn.iter().map(|condition| condition.primed(&input_names)).collect();
            body.extend(step.assignments.iter().map(|(index, value)| {
                let value = if fresh { value.primed(&input_names) } else { value.clone() };
                let next = Expr::Var(format!("{}'", variables[*index].psg));
                if variables[*index].sort == Sort::Bool {
                    Expr::Iff(Box::new(next), Box::new(value))
                } else {
                    Expr::compare(Comparison::Equal, next, value)
                }
            }));
            body.push(Expr::compare(
                Comparison::Equal,
                Expr::Var(format!("{location}'")),
                Expr::Var(locations[step.target].psg.clone()),
            ));
            if encoding == Encoding::Fused {
                body.extend(frees.iter().cloned());
            }
            let text = format!("when {}: {}", Expr::and(condition).to_psg(), Expr::And(body).to_psg());
            clauses.push((leaf.location, text.replace("when true && ", "when ")));
        }
    }
    let block = |keyword: &str, clauses: &[(usize, String)], out: &mut String| {
        out.push_str(&format!("{keyword} {{\n"));
        let mut last = None;
        for (index, text) in clauses {
            if last != Some(*index) {
                out.push_str(&format!("  // trans {}\n", locations[*index].raw));
                last = Some(*index);
            }
            out.push_str(&format!("  {text}\n"));
        }
        out.push_str("}\n\n");
    };
    match encoding {
        Encoding::Update => {
            block("system", &clauses, &mut out);
            let step = if frees.is_empty() {
                Expr::compare(Comparison::Equal, Expr::Var(format!("{location}'")), Expr::Var(location.clone()))
            } else {
                Expr::and(frees)
            };
            out.push_str(&format!("environment {{\n  when true: {}\n}}\n\n", step.to_psg()));
        }
        Encoding::Fused => block("environment", &clauses, &mut out),
    }
    let at_any = |chosen: &[&Location]| -> Expr {
        let at: Vec<Expr> = chosen
            .iter()
            .map(|l| Expr::compare(Comparison::Equal, Expr::Var(location.clone()), Expr::Var(l.psg.clone())))
            .collect();
        if at.len() == 1 {
            at.into_iter().next().unwrap_or(Expr::Bool(false))
        } else {
            Expr::Or(at)
        }
    };
    // Büchi and co-Büchi read the same set (rpgsolve's `extractPos`): the locations of
    // nonzero value, to be visited infinitely often, or from some point on never left.
    // A location keeps its value through the move that does not change it, so counting
    // every state (as psg does) counts the same plays as counting locations entered.
    if matches!(objective, Objective::Buechi | Objective::CoBuechi) {
        let keyword = if objective == Objective::Buechi { "always eventually" } else { "eventually always" };
        if goal_locations.is_empty() {
            out.push_str(&format!(
                "// No location has a nonzero value: the objective cannot be met.\n{keyword} false\n"
            ));
        } else {
            out.push_str(&format!("{keyword} {}\n", at_any(&goal_locations).to_psg()));
        }
    } else if objective == Objective::Reach {
        // The goal counts in any state (a location changes in one move, and the state
        // after it has the new location whoever's turn it is), the initial one too, as
        // rpgsolve's attractor starts from the goal locations.
        if goal_locations.is_empty() {
            out.push_str("// No location has a nonzero value: there is nothing to reach.\neventually false\n");
        } else {
            out.push_str(&format!("eventually {}\n", at_any(&goal_locations).to_psg()));
        }
    } else if unsafe_locations.is_empty() {
        out.push_str("// No location has value 0: nothing is unsafe.\nalways not false\n");
    } else {
        out.push_str(&format!("always not {}\n", at_any(&unsafe_locations).to_psg()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import::parser::parse;

    const HEAD: &str = "type Safety\ninput a Bool\ninput d Real\noutput x Int\noutput r Real\noutput b Bool\nloc l 1\nloc bad 0\ninit l\ntrans bad bad\n";

    fn model(transition: &str, encoding: Encoding) -> Result<String, Vec<Diagnostic>> {
        let file = parse(&format!("{HEAD}trans l {transition}\n")).map_err(|d| vec![d])?;
        translate(&file, "t.rpg", "t", encoding).map(|imported| imported.source)
    }

    /// The clauses of location `l` in the update encoding.
    fn clauses(transition: &str) -> Vec<String> {
        let source = model(transition, Encoding::Update).unwrap_or_else(|d| panic!("{d:?}"));
        source.lines().filter(|line| line.starts_with("  when loc == l")).map(|line| line.trim().to_string()).collect()
    }

    fn code(transition: &str) -> Option<&'static str> {
        model(transition, Encoding::Update).err().and_then(|d| d.first().map(|d| d.code))
    }

    #[test]
    fn a_bare_location_is_one_move_without_assignments() {
        assert_eq!(clauses("bad"), ["when loc == l: loc' == bad"]);
    }

    #[test]
    fn each_choice_is_a_clause_and_the_last_takes_the_letters_past_it() {
        let source =
            model("if a then sys (((x 1)) l ((x 2)) l ((x 3)) l) else sys (((x 4)) l ((x x)) bad)", Encoding::Update)
                .unwrap_or_else(|d| panic!("{d:?}"));
        assert!(source.contains("output choice: int[1..3]"), "{source}");
        let lines: Vec<&str> = source.lines().filter(|l| l.starts_with("  when loc == l")).map(str::trim).collect();
        assert_eq!(
            lines,
            [
                "when loc == l && a && choice == 1: x' == 1 && loc' == l",
                "when loc == l && a && choice == 2: x' == 2 && loc' == l",
                "when loc == l && a && choice == 3: x' == 3 && loc' == l",
                "when loc == l && !a && choice == 1: x' == 4 && loc' == l",
                // `(x x)` keeps x, so it is left out.
                "when loc == l && !a && choice >= 2: loc' == bad",
            ]
        );
    }

    #[test]
    fn numerals_with_several_dots_are_read_as_rpgsolve_reads_them() {
        // rpgsolve's and Issy's tryParseRat: each group after a dot is a new decimal
        // fraction (the published popl24-cinderella-20.rpg has `2.0.0`).
        for (text, expected) in [
            ("2.0.0", "2"),
            ("3.0.0", "3"),
            ("1.5.5", "2"),
            ("0.75.5", "1.25"),
            ("9.9.9.9", "11.7"),
            ("99.99.01", "100"),
            (".5", "0.5"),
            ("3.", "3"),
            ("1.25", "1.25"),
            ("7", "7"),
        ] {
            assert_eq!(psg_number(text), expected, "{text}");
        }
        let source = model("if (> r 2.0.0) then bad else l", Encoding::Update).unwrap_or_else(|d| panic!("{d:?}"));
        assert!(source.contains("//   `2.0.0` is 2\n"), "{source}");
        assert!(source.contains("r > 2"), "{source}");
        let plain = model("if (> r 2.5) then bad else l", Encoding::Update).unwrap_or_else(|d| panic!("{d:?}"));
        assert!(!plain.contains("more than one dot"), "{plain}");
    }

    #[test]
    fn terms_become_psg_expressions() {
        let cases = [
            ("(and a (< x 0) (>= r 1.5))", "a && x < 0 && r >= 1.5"),
            ("(or a (not a))", "(a || !a)"),
            ("(=> a b (= x 1))", "(a => b => x == 1)"),
            ("(= a b)", "(a <=> b)"),
            ("(distinct x 1 r)", "x != 1 && x != r && 1 != r"),
            ("(< 0 x 5)", "0 < x && x < 5"),
            ("(> (- x) (- x 1 2))", "-x > x - 1 - 2"),
            ("(= (* 2 (+ x 1)) (/ r 4))", "2 * (x + 1) == r / 4"),
            ("(<= (abs (to_real x)) .5)", "abs(x) <= 0.5"),
            ("(= r (ite a x (- d)))", "r == (if a then x else -d)"),
            ("(ite a b (> d 0))", "(if a then b else d > 0)"),
            ("(and)", "true"),
            ("((< x 1))", "x < 1"),
        ];
        for (term, expected) in cases {
            let lines = clauses(&format!("if {term} then l else bad"));
            let expected =
                if expected == "true" { "when loc == l".to_string() } else { format!("when loc == l && {expected}") };
            assert!(lines[0].starts_with(&format!("{expected}:")), "{term}: {}", lines[0]);
        }
    }

    #[test]
    fn assignments_of_each_sort() {
        assert_eq!(
            clauses("sys (((b (> d 0)) (r (+ r d)) (x (- x 1))) l)"),
            ["when loc == l: (b' <=> d > 0) && r' == r + d && x' == x - 1 && loc' == l"]
        );
        // A real output may take an integer.
        assert_eq!(clauses("sys (((r x)) l)"), ["when loc == l: r' == x && loc' == l"]);
    }

    #[test]
    fn the_fused_encoding_moves_in_the_environment_and_frees_the_inputs() {
        let source = model("sys (((x 1)) l ((x 2)) bad)", Encoding::Fused).unwrap_or_else(|d| panic!("{d:?}"));
        assert!(!source.contains("system {"), "{source}");
        assert!(source.contains("when loc == l && choice == 1: x' == 1 && loc' == l && free a && free d"), "{source}");
        assert!(source.contains("when loc == bad: loc' == bad && free a && free d"), "{source}");
        let update = model("sys (((x 1)) l ((x 2)) bad)", Encoding::Update).unwrap_or_else(|d| panic!("{d:?}"));
        assert!(update.contains("environment {\n  when true: free a && free d\n}"), "{update}");
    }

    #[test]
    fn buechi_and_co_buechi_games_are_over_the_locations_of_nonzero_value() {
        let import = |objective: &str, locations: &str, encoding: Encoding| {
            let source =
                format!("type {objective}\noutput x Int\n{locations}init a\ntrans a b\ntrans b c\ntrans c a\n");
            let file = parse(&source).unwrap_or_else(|d| panic!("{d:?}"));
            translate(&file, "t.rpg", "t", encoding).unwrap_or_else(|d| panic!("{d:?}"))
        };
        for encoding in [Encoding::Fused, Encoding::Update] {
            let buechi = import("Buechi", "loc a 0\nloc b 1\nloc c 3\n", encoding);
            assert_eq!(buechi.objective, Objective::Buechi);
            assert!(buechi.source.ends_with("\nalways eventually loc == b || loc == c\n"), "{}", buechi.source);
            assert!(buechi.source.contains("// is Büchi: the system wins if"), "{}", buechi.source);
            assert!(!buechi.source.contains("always not"), "{}", buechi.source);
            let co_buechi = import("coBuechi", "loc a 0\nloc b 1\nloc c 3\n", encoding);
            assert_eq!(co_buechi.objective, Objective::CoBuechi);
            assert!(co_buechi.source.ends_with("\neventually always loc == b || loc == c\n"), "{}", co_buechi.source);
            assert!(co_buechi.source.contains("// is co-Büchi: the system wins if"), "{}", co_buechi.source);
        }
        let none = import("Buechi", "loc a 0\nloc b 0\nloc c 0\n", Encoding::Fused);
        assert!(none.source.ends_with("\nalways eventually false\n"), "{}", none.source);
        let none = import("coBuechi", "loc a 0\nloc b 0\nloc c 0\n", Encoding::Fused);
        assert!(none.source.ends_with("\neventually always false\n"), "{}", none.source);
    }

    #[test]
    fn a_reach_game_is_to_eventually_enter_a_location_of_nonzero_value() {
        let reach = |locations: &str| {
            let source = format!("type Reach\noutput x Int\n{locations}init a\ntrans a a\ntrans b b\ntrans c c\n");
            let file = parse(&source).unwrap_or_else(|d| panic!("{d:?}"));
            let imported = translate(&file, "t.rpg", "t", Encoding::Fused).unwrap_or_else(|d| panic!("{d:?}"));
            assert_eq!(imported.objective, Objective::Reach);
            imported.source
        };
        let model = reach("loc a 0\nloc b 1\nloc c 2\n");
        assert!(model.ends_with("\neventually loc == b || loc == c\n"), "{model}");
        assert!(!model.contains("always not"), "{model}");
        assert!(
            model.contains("// is reach: the system wins if the game enters a location of nonzero value."),
            "{model}"
        );
        // The initial location counts: a goal at the start is reached at once.
        assert!(reach("loc a 1\nloc b 0\nloc c 0\n").ends_with("\neventually loc == a\n"));
        assert!(reach("loc a 0\nloc b 0\nloc c 0\n").ends_with("\neventually false\n"));
    }

    #[test]
    fn names_psg_reserves_or_cannot_spell_are_renamed_and_listed() {
        let source = "type Safety\ninput loc Int\noutput in-x Int\nloc init 1\nloc 2nd 0\ninit init\ntrans init sys (((in-x loc)) 2nd)\ntrans 2nd 2nd\n";
        let file = parse(source).unwrap_or_else(|d| panic!("{d:?}"));
        let model = translate(&file, "t.rpg", "t", Encoding::Update).unwrap_or_else(|d| panic!("{d:?}")).source;
        assert!(model.contains("//   variable `in-x` is `in_x` (not a psg identifier)"), "{model}");
        assert!(model.contains("//   location `init` is `init_` (a psg keyword)"), "{model}");
        assert!(model.contains("//   location `2nd` is `v_2nd` (not a psg identifier)"), "{model}");
        // The encoding's own names give way to the game's.
        assert!(model.contains("input loc_2: Location"), "{model}");
        assert!(model.contains("when loc_2 == init_: in_x' == loc && loc_2' == v_2nd"), "{model}");
    }

    #[test]
    fn bad_terms_and_assignments_are_refused_with_codes() {
        assert_eq!(code("if (* 2 x) then l else l"), Some("I0007"));
        assert_eq!(code("if (< (* x r) 1) then l else l"), Some("I0008"));
        assert_eq!(code("if (< (/ 1 x) 1) then l else l"), Some("I0008"));
        assert_eq!(code("if (< (/ x 0) 1) then l else l"), Some("I0008"));
        assert_eq!(code("if (< (mod x 2) 1) then l else l"), Some("I0008"));
        assert_eq!(code("if (exists ((y Int)) (< x y)) then l else l"), Some("I0008"));
        assert_eq!(code("if (< y 1) then l else l"), Some("I0005"));
        assert_eq!(code("if (f x) then l else l"), Some("I0005"));
        assert_eq!(code("if (not a a) then l else l"), Some("I0007"));
        assert_eq!(code("if (+ x 1) then l else l"), Some("I0007"));
        assert_eq!(code("sys (((a true)) l)"), Some("I0009"));
        assert_eq!(code("sys (((x 1) (x 2)) l)"), Some("I0009"));
        assert_eq!(code("sys (((x r)) l)"), Some("I0007"));
        assert_eq!(code("sys (((b 1)) l)"), Some("I0007"));
        assert_eq!(code("sys (((x 1)) nowhere)"), Some("I0005"));
    }

    #[test]
    fn declarations_are_checked() {
        let refuse = |source: &str| -> Vec<&'static str> {
            let file = parse(source).unwrap_or_else(|d| panic!("{d:?}"));
            translate(&file, "t.rpg", "t", Encoding::Update).err().unwrap_or_default().iter().map(|d| d.code).collect()
        };
        assert_eq!(refuse("type Safety\nloc l 1\ninit l\n"), ["I0006"]);
        assert_eq!(refuse("loc l 1\ninit l\ntrans l l\n"), ["I0006"]);
        assert_eq!(refuse("type Safety\nloc l 1\ntrans l l\n"), ["I0006"]);
        assert_eq!(refuse("type Safe\nloc l 1\ninit l\ntrans l l\n"), ["I0003"]);
        assert_eq!(refuse("type Safety\ninput a Nat\nloc l 1\ninit l\ntrans l l\n"), ["I0003"]);
        assert_eq!(refuse("type Safety\nloc l 1\nloc l 0\ninit l\ntrans l l\n"), ["I0004"]);
        assert_eq!(refuse("type Safety\nloc l 1\ninit l\ntrans l l\ntrans l l\n"), ["I0004"]);
        assert_eq!(refuse("type Safety\nloc l 1\nloc m -1\ninit l\ntrans l l\n"), ["I0011"]);
        assert_eq!(refuse("type Parity\nloc l 1\ninit l\ntrans l l\n"), ["I0010"]);
        assert!(refuse("type Buechi\nloc l 1\ninit l\ntrans l l\n").is_empty());
        assert!(refuse("type coBuechi\nloc l 1\ninit l\ntrans l l\n").is_empty());
        // Other problems are reported before the objective is refused.
        assert_eq!(refuse("type Parity\nloc l 1\ninit m\ntrans l l\n"), ["I0005"]);
    }

    #[test]
    fn terms_and_ifs_at_the_nesting_limits_translate_on_a_test_thread() {
        // `(< ... 1)` is one level of the limit.
        let depth = crate::import::parser::MAX_TERM_NESTING - 1;
        let term = format!("{}x{}", "(- ".repeat(depth), ")".repeat(depth));
        assert!(model(&format!("if (< {term} 1) then l else bad"), Encoding::Update).is_ok());
        let depth = crate::import::parser::MAX_IF_NESTING;
        let chain = "if (< x 1) then bad else ".repeat(depth - 1);
        let deepest = format!("{chain}if (< {term} 1) then l else bad");
        assert!(model(&deepest, Encoding::Update).is_ok());
    }
    /// Inputs read only where the system has one choice are picked by the environment
    /// in the move that reads them; one read above a system choice keeps the game's
    /// order (the system sees them first).
    #[test]
    fn inputs_no_choice_depends_on_are_picked_in_the_move_that_reads_them() {
        let fresh = model("if a then sys (((r (+ r d))) l) else sys (((x 0)) bad)", Encoding::Fused)
            .unwrap_or_else(|d| panic!("{d:?}"));
        let lines: Vec<&str> = fresh.lines().filter(|l| l.starts_with("  when loc == l")).map(str::trim).collect();
        assert_eq!(
            lines,
            [
                "when loc == l: a' && r' == r + d' && loc' == l && free a && free d",
                "when loc == l: !a' && x' == 0 && loc' == bad && free a && free d",
            ]
        );
        assert!(fresh.contains("the environment picks them in"), "{fresh}");
        // A choice under `a`: the system must see `a` before it picks.
        let seen = model("if a then sys (((x 1)) l ((x 2)) l) else sys (((x 0)) bad)", Encoding::Fused)
            .unwrap_or_else(|d| panic!("{d:?}"));
        assert!(seen.contains("when loc == l && a && choice == 1: x' == 1"), "{seen}");
        assert!(!seen.contains("a'"), "{seen}");
        // A choice whose value reads an input: the same.
        let valued = model("sys (((r d)) l ((x 0)) l)", Encoding::Fused).unwrap_or_else(|d| panic!("{d:?}"));
        assert!(valued.contains("choice == 1: r' == d && "), "{valued}");
        // The update encoding keeps the game's order always.
        let update = model("if a then sys (((x 1)) l) else sys (((x 0)) bad)", Encoding::Update)
            .unwrap_or_else(|d| panic!("{d:?}"));
        assert!(!update.contains("a'"), "{update}");
    }
}
