//! The controller as Rust: one file with no dependencies (the observation struct,
//! `Controller::reset`, `Controller::step`) and, with `--cfg psg_controller_main`, a
//! driver `main` that reads observations line by line from stdin.

use std::fmt::Write;

use crate::ir::{Comparison, EnumTerm, Formula, Player, Sort, Term, Time, VarId};

use super::names::{Identifiers, Namespace};
use super::{small_rational, CodegenError, DriverMessages, Field, FieldError, Language, Plan, Visibility};

/// Rust's strict, reserved and edition-2018+ keywords, and `_`: never a field,
/// variant or type name (raw identifiers cannot write `_`, `self`, `Self`, `super`,
/// `crate`, so mangling is the one rule for all).
const KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for", "if", "impl", "in",
    "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return", "self", "Self", "static", "struct", "super",
    "trait", "true", "type", "unsafe", "use", "where", "while", "async", "await", "dyn", "abstract", "become", "box",
    "do", "final", "macro", "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen", "_",
];

/// Names an enum type of the model must not take: the generator's types, the
/// prelude's and the primitive types the code uses, and the modules it names
/// (`enum Option` would break `Option<Rational>`, `enum bool` every `bool`).
const TYPES: &[&str] = &[
    "Rational",
    "Reading",
    "Turn",
    "StepError",
    "Q",
    "Observation",
    "Output",
    "Controller",
    "Option",
    "Some",
    "None",
    "Result",
    "Ok",
    "Err",
    "Vec",
    "String",
    "Box",
    "ToString",
    "ToOwned",
    "Clone",
    "Copy",
    "Send",
    "Sync",
    "Sized",
    "Unpin",
    "Drop",
    "Fn",
    "FnMut",
    "FnOnce",
    "Iterator",
    "IntoIterator",
    "DoubleEndedIterator",
    "ExactSizeIterator",
    "Extend",
    "Default",
    "Eq",
    "PartialEq",
    "Ord",
    "PartialOrd",
    "AsRef",
    "AsMut",
    "Into",
    "From",
    "TryFrom",
    "TryInto",
    "FromIterator",
    "Debug",
    "BufRead",
    "bool",
    "char",
    "str",
    "i8",
    "i16",
    "i32",
    "i64",
    "i128",
    "isize",
    "u8",
    "u16",
    "u32",
    "u64",
    "u128",
    "usize",
    "f32",
    "f64",
    "std",
    "core",
    "alloc",
    "fmt",
];

/// The generator's field of `Observation`.
const FIELDS: &[&str] = &["turn"];

fn keyword(name: &str) -> bool {
    KEYWORDS.contains(&name)
}

/// Model names in Rust: fields and enum types each in their namespace, variants per
/// enum; a keyword (or `_`) or a name the generator or the prelude has is mangled.
fn identifiers(game: &crate::ir::Game) -> Identifiers {
    let mut fields = Namespace::new(FIELDS, &keyword);
    let mut types = Namespace::new(TYPES, &keyword);
    let mut variants: Vec<Namespace> = game.enums.iter().map(|_| Namespace::new(&[], &keyword)).collect();
    let mut ids =
        Identifiers::new(game, &mut fields, |name| types.claim(name), |id, _, value| variants[id].claim(value));
    // An integer output is an `i64`; its values are integer literals (see `enum_value`).
    for (id, ty) in game.enums.iter().enumerate() {
        if ty.first_integer.is_some() {
            ids.enums[id] = "i64".to_string();
            ids.values[id] =
                (0..ty.values.len()).map(|index| format!("{}i64", ty.integer(index).unwrap_or(0))).collect();
        }
    }
    ids
}

const RUNTIME: &str = r#"#![allow(dead_code, non_camel_case_types, non_snake_case, clippy::all)]

use std::fmt;

/// An exact rational as observed: `den > 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rational {
    pub num: i64,
    pub den: i64,
}

/// Whether a predicate sensor reports, and what it reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reading {
    NotReporting,
    Reads(bool),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Turn {
    System,
    Environment,
}

/// Why a step failed; the memory state is left as it was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepError {
    /// No edge of the current memory state matches the observation.
    UnexpectedObservation,
    /// A value outside its type: a denominator <= 0, a non-integer or out-of-range int.
    InvalidObservation,
    /// Exact arithmetic left 128 bits.
    Overflow,
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            StepError::UnexpectedObservation => "unexpected observation",
            StepError::InvalidObservation => "invalid observation",
            StepError::Overflow => "overflow",
        })
    }
}

/// Exact arithmetic on 128-bit rationals (reduced, positive denominator).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Q {
    n: i128,
    d: i128,
}

fn gcd(mut a: i128, mut b: i128) -> i128 {
    a = a.abs();
    b = b.abs();
    while b != 0 {
        let t = a % b;
        a = b;
        b = t;
    }
    a
}

fn norm(n: i128, d: i128) -> Q {
    let g = gcd(n, d).max(1);
    let (n, d) = if d < 0 { (-n, -d) } else { (n, d) };
    Q { n: n / g, d: d / g }
}

fn q(n: i64, d: i64) -> Q {
    norm(n as i128, d as i128)
}

fn of(r: Rational) -> Q {
    q(r.num, r.den)
}

fn add(a: Q, b: Q) -> Result<Q, StepError> {
    let x = a.n.checked_mul(b.d).ok_or(StepError::Overflow)?;
    let y = b.n.checked_mul(a.d).ok_or(StepError::Overflow)?;
    let n = x.checked_add(y).ok_or(StepError::Overflow)?;
    let d = a.d.checked_mul(b.d).ok_or(StepError::Overflow)?;
    Ok(norm(n, d))
}

fn mul(a: Q, b: Q) -> Result<Q, StepError> {
    let n = a.n.checked_mul(b.n).ok_or(StepError::Overflow)?;
    let d = a.d.checked_mul(b.d).ok_or(StepError::Overflow)?;
    Ok(norm(n, d))
}

fn cmp(a: Q, b: Q) -> Result<std::cmp::Ordering, StepError> {
    let x = a.n.checked_mul(b.d).ok_or(StepError::Overflow)?;
    let y = b.n.checked_mul(a.d).ok_or(StepError::Overflow)?;
    Ok(x.cmp(&y))
}

fn valid_number(r: Rational, integer: bool, range: Option<(i64, i64)>) -> bool {
    if r.den <= 0 || (integer && r.num % r.den != 0) {
        return false;
    }
    match range {
        Some((lo, hi)) => r.num / r.den >= lo && r.num / r.den <= hi,
        None => true,
    }
}
"#;

struct Writer<'p, 'a> {
    plan: &'p Plan<'a>,
    ids: Identifiers,
}

impl Writer<'_, '_> {
    fn var(&self, var: VarId) -> String {
        self.ids.vars[var.0].clone()
    }

    /// A predicate sensor's field, by its name in the model.
    fn sensor(&self, name: &str) -> Result<String, CodegenError> {
        self.plan.sensor_index(name).map(|index| self.ids.sensors[index].clone())
    }

    fn enum_value(&self, id: crate::ir::EnumId, index: usize) -> String {
        if self.plan.game.enums[id.0].first_integer.is_some() {
            return self.ids.values[id.0][index].clone();
        }
        format!("{}::{}", self.ids.enums[id.0], self.ids.values[id.0][index])
    }

    fn field_type(&self, var: VarId) -> String {
        match self.plan.sort(var) {
            Sort::Bool => "bool".to_string(),
            Sort::Int | Sort::Real => "Rational".to_string(),
            Sort::Enum(id) => self.ids.enums[id.0].clone(),
        }
    }

    /// A variable's value; a conditionally observed input is unwrapped (keys check
    /// that it is visible before a fact reads it, and a missing value is an error).
    fn access(&self, var: VarId) -> Result<String, CodegenError> {
        let name = self.var(var);
        if self.plan.is_input(var) {
            match self.plan.visibility(var) {
                Some(Visibility::Always) => Ok(format!("obs.{name}")),
                Some(Visibility::Conditional) => Ok(format!("obs.{name}.ok_or(StepError::UnexpectedObservation)?")),
                None => Err(CodegenError(format!("a key reads `{}`, which is never observed", self.plan.name(var)))),
            }
        } else {
            Ok(format!("obs.{name}"))
        }
    }

    fn formula(&self, formula: &Formula) -> Result<String, CodegenError> {
        Ok(match formula {
            Formula::Const(value) => value.to_string(),
            Formula::BoolVar(var, Time::Current) => self.access(*var)?,
            Formula::Turn(Player::System) => "(obs.turn == Turn::System)".to_string(),
            Formula::Turn(Player::Environment) => "(obs.turn == Turn::Environment)".to_string(),
            Formula::Not(inner) => format!("!{}", self.formula(inner)?),
            Formula::And(parts) => self.join(parts, " && ", "true")?,
            Formula::Or(parts) => self.join(parts, " || ", "false")?,
            Formula::Implies(a, b) => format!("(!{} || {})", self.formula(a)?, self.formula(b)?),
            Formula::Iff(a, b) => format!("({} == {})", self.formula(a)?, self.formula(b)?),
            Formula::Compare(op, a, b) => {
                let test = match op {
                    Comparison::Eq => "is_eq",
                    Comparison::Ne => "is_ne",
                    Comparison::Lt => "is_lt",
                    Comparison::Le => "is_le",
                    Comparison::Gt => "is_gt",
                    Comparison::Ge => "is_ge",
                };
                format!("cmp({}, {})?.{test}()", self.term(a)?, self.term(b)?)
            }
            Formula::EnumEq(a, b) => format!("({} == {})", self.enum_term(a)?, self.enum_term(b)?),
            Formula::Ite(c, a, b) => {
                format!("(if {} {{ {} }} else {{ {} }})", self.formula(c)?, self.formula(a)?, self.formula(b)?)
            }
            Formula::BoolVar(_, Time::Next) => return Err(primed()),
        })
    }

    fn join(&self, parts: &[Formula], operator: &str, empty: &str) -> Result<String, CodegenError> {
        if parts.is_empty() {
            return Ok(empty.to_string());
        }
        let parts: Vec<String> = parts.iter().map(|part| self.formula(part)).collect::<Result<_, _>>()?;
        Ok(format!("({})", parts.join(operator)))
    }

    fn term(&self, term: &Term) -> Result<String, CodegenError> {
        Ok(match term {
            Term::Const(value) => {
                let (n, d) = small_rational(value)?;
                format!("q({n}, {d})")
            }
            Term::Var(var, Time::Current) => format!("of({})", self.access(*var)?),
            Term::Var(_, Time::Next) => return Err(primed()),
            Term::Add(parts) => {
                let mut parts = parts.iter();
                let Some(first) = parts.next() else { return Ok("q(0, 1)".to_string()) };
                let mut sum = self.term(first)?;
                for part in parts {
                    sum = format!("add({sum}, {})?", self.term(part)?);
                }
                sum
            }
            Term::Scale(factor, inner) => {
                let (n, d) = small_rational(factor)?;
                format!("mul(q({n}, {d}), {})?", self.term(inner)?)
            }
            Term::Ite(c, a, b) => {
                format!("(if {} {{ {} }} else {{ {} }})", self.formula(c)?, self.term(a)?, self.term(b)?)
            }
        })
    }

    fn enum_term(&self, term: &EnumTerm) -> Result<String, CodegenError> {
        Ok(match term {
            EnumTerm::Value(id, index) => self.enum_value(*id, *index),
            EnumTerm::Var(var, Time::Current) => self.access(*var)?,
            EnumTerm::Var(_, Time::Next) => return Err(primed()),
            EnumTerm::Ite(c, a, b) => {
                format!("(if {} {{ {} }} else {{ {} }})", self.formula(c)?, self.enum_term(a)?, self.enum_term(b)?)
            }
        })
    }

    fn key(&self, key: &crate::certify::ObservationKey<Formula>) -> Result<String, CodegenError> {
        let game = self.plan.game;
        let mut parts = Vec::new();
        for (name, value) in &key.observed {
            let var = game.var_named(name).ok_or_else(|| CodegenError(format!("unknown input `{name}`")))?;
            parts.push(match self.plan.visibility(var) {
                Some(Visibility::Always) => value.to_string(),
                None => (!value).to_string(),
                Some(Visibility::Conditional) => format!("(obs.{}.is_some() == {value})", self.var(var)),
            });
        }
        for (name, value) in &key.reporting {
            let op = if *value { "!=" } else { "==" };
            parts.push(format!("(obs.{} {op} Reading::NotReporting)", self.sensor(name)?));
        }
        for (name, value) in &key.readings {
            parts.push(format!("(obs.{} == Reading::Reads({value}))", self.sensor(name)?));
        }
        for fact in &key.facts {
            let formula = self.formula(&fact.formula)?;
            parts.push(if fact.value { formula } else { format!("!{formula}") });
        }
        if parts.is_empty() {
            return Ok("true".to_string());
        }
        Ok(parts.join("\n        && "))
    }

    fn valid(&self, var: VarId, access: &str) -> Result<Option<String>, CodegenError> {
        let game = self.plan.game;
        Ok(match self.plan.sort(var) {
            Sort::Enum(id) => match &game.enums[id.0] {
                ty if ty.first_integer.is_some() => Some(format!(
                    "({}..={}).contains(&{access})",
                    self.enum_value(id, 0),
                    self.enum_value(id, ty.values.len().saturating_sub(1))
                )),
                _ => None,
            },
            Sort::Bool => None,
            Sort::Real => Some(format!("valid_number({access}, false, None)")),
            Sort::Int => Some(match &game.var(var).range {
                Some((lo, hi)) => {
                    let lo = small_rational(lo)?.0;
                    let hi = small_rational(hi)?.0;
                    format!("valid_number({access}, true, Some(({lo}, {hi})))")
                }
                None => format!("valid_number({access}, true, None)"),
            }),
        })
    }
}

fn primed() -> CodegenError {
    CodegenError("an observation key reads a primed variable".to_string())
}

pub(super) fn generate(plan: &Plan) -> Result<String, CodegenError> {
    let w = Writer { plan, ids: identifiers(plan.game) };
    let game = plan.game;
    let mut out = String::new();
    for line in plan.header(Language::Rust) {
        let _ = writeln!(out, "//! {line}");
    }
    out.push_str("//!\n//! No dependencies. `rustc --edition 2021 --cfg psg_controller_main FILE` builds a driver\n");
    out.push_str("//! that reads one observation per line (fields in the order above, or `reset`; `-` for not\n");
    out.push_str("//! visible / not reporting) and prints `STATE LETTER` or `STATE wait`, or `error ...` for a\n");
    out.push_str("//! line it cannot use (the grammar: psg's docs/codegen.md).\n\n");
    out.push_str(RUNTIME);
    for ((ty, values), enumeration) in w.ids.enums.iter().zip(&w.ids.values).zip(&game.enums) {
        if enumeration.first_integer.is_some() {
            continue;
        }
        let _ = writeln!(
            out,
            "\n#[derive(Debug, Clone, Copy, PartialEq, Eq)]\n#[allow(non_camel_case_types)]\npub enum {ty} {{ {} }}",
            values.join(", ")
        );
    }
    out.push_str("\n/// What the system observes of one state.\n#[derive(Debug, Clone, Copy, PartialEq, Eq)]\npub struct Observation {\n");
    for field in &plan.fields {
        match field {
            Field::Input { var, visibility: Visibility::Always } | Field::Output { var } => {
                let _ = writeln!(out, "    pub {}: {},", w.var(*var), w.field_type(*var));
            }
            Field::Input { var, visibility: Visibility::Conditional } => {
                let _ = writeln!(
                    out,
                    "    /// `None` when not visible.\n    pub {}: Option<{}>,",
                    w.var(*var),
                    w.field_type(*var)
                );
            }
            Field::Sensor { index } => {
                let _ = writeln!(out, "    pub {}: Reading,", w.ids.sensors[*index].clone());
            }
            Field::Turn => out.push_str("    pub turn: Turn,\n"),
        }
    }
    out.push_str("}\n\n/// What to play: a letter of the system, or wait for the environment.\n#[derive(Debug, Clone, Copy, PartialEq, Eq)]\npub enum Output {\n");
    let outputs: Vec<VarId> = game.outputs().collect();
    let letter_type: Vec<String> = outputs.iter().map(|var| w.field_type(*var)).collect();
    let _ = writeln!(out, "    Move({}),\n    Wait,\n}}\n", letter_type.join(", "));
    out.push_str(
        "/// The controller's memory: the memory state, `None` before the first observation.\n\
         #[derive(Debug, Clone, Default)]\npub struct Controller {\n    pub state: Option<usize>,\n}\n\n",
    );
    out.push_str("fn valid(obs: &Observation) -> bool {\n    true");
    for field in &plan.fields {
        let check = match field {
            Field::Input { var, visibility: Visibility::Always } | Field::Output { var } => {
                w.valid(*var, &format!("obs.{}", w.var(*var)))?
            }
            Field::Input { var, visibility: Visibility::Conditional } => {
                w.valid(*var, "v")?.map(|check| format!("obs.{}.map_or(true, |v| {check})", w.var(*var)))
            }
            Field::Sensor { .. } | Field::Turn => None,
        };
        if let Some(check) = check {
            let _ = write!(out, "\n        && {check}");
        }
    }
    out.push_str("\n}\n\n");
    for from in std::iter::once(None).chain((0..plan.controller.states.len()).map(Some)) {
        let name = from.map_or("initial".to_string(), |s| format!("state{s}"));
        let _ = writeln!(
            out,
            "/// The memory state reached from {}, `None` if no edge matches.",
            from.map_or("the start".to_string(), |s| format!("memory state {s}"))
        );
        let _ = writeln!(out, "fn edges_{name}(obs: &Observation) -> Result<Option<usize>, StepError> {{");
        for edge in plan.edges(from) {
            let _ = writeln!(
                out,
                "    if {} {{\n        return Ok(Some({}));\n    }}",
                w.key(&edge.observation)?,
                edge.state
            );
        }
        out.push_str("    let _ = obs;\n    Ok(None)\n}\n\n");
    }
    out.push_str("impl Controller {\n    pub fn new() -> Self {\n        Controller { state: None }\n    }\n\n");
    out.push_str("    pub fn reset(&mut self) {\n        self.state = None;\n    }\n\n");
    out.push_str("    /// Follows the edge the observation selects and says what to play.\n");
    out.push_str("    pub fn step(&mut self, obs: &Observation) -> Result<Output, StepError> {\n");
    out.push_str("        if !valid(obs) {\n            return Err(StepError::InvalidObservation);\n        }\n");
    out.push_str("        let next = match self.state {\n            None => edges_initial(obs)?,\n");
    for index in 0..plan.controller.states.len() {
        let _ = writeln!(out, "            Some({index}) => edges_state{index}(obs)?,");
    }
    out.push_str("            Some(_) => None,\n        };\n");
    out.push_str(
        "        let next = next.ok_or(StepError::UnexpectedObservation)?;\n        self.state = Some(next);\n",
    );
    out.push_str("        Ok(match next {\n");
    for (index, letter) in plan.letters.iter().enumerate() {
        if let Some(values) = letter {
            let parts: Vec<String> = values
                .iter()
                .filter_map(|(var, value)| match plan.sort(*var) {
                    Sort::Enum(id) => Some(w.enum_value(id, *value)),
                    _ => None,
                })
                .collect();
            let _ = writeln!(out, "            {index} => Output::Move({}),", parts.join(", "));
        }
    }
    out.push_str("            _ => Output::Wait,\n        })\n    }\n}\n");
    out.push_str(&driver(&w, &outputs));
    Ok(out)
}

/// A Rust string as a Rust string literal.
fn literal(text: &str) -> String {
    format!("{text:?}")
}

/// The optional driver: observations from stdin, one step per line, in the grammar of
/// docs/codegen.md; every message comes from `DriverMessages` and `Plan::field_error`.
fn driver(w: &Writer, outputs: &[VarId]) -> String {
    let plan = w.plan;
    let game = plan.game;
    let mut out = String::new();
    let _ = write!(
        out,
        r#"
#[cfg(psg_controller_main)]
const MAX_LINE: usize = {max};

#[cfg(psg_controller_main)]
enum NumberError {{
    Syntax,
    TooLarge,
    ZeroDenominator,
}}

/// The value of ASCII digits after `start`; `fits` false when it leaves 63 bits.
#[cfg(psg_controller_main)]
fn digits_value(digits: &[u8], start: i64, fits: &mut bool) -> i64 {{
    digits.iter().fold(start, |value, digit| {{
        match value.checked_mul(10).and_then(|v| v.checked_add(i64::from(digit - b'0'))) {{
            Some(v) => v,
            None => {{
                *fits = false;
                0
            }}
        }}
    }})
}}

/// Reads `-?D+`, `-?D+.D+` or `-?D+/D+` exactly.
#[cfg(psg_controller_main)]
fn parse_number(text: &[u8]) -> Result<Rational, NumberError> {{
    let count = |bytes: &[u8]| bytes.iter().take_while(|b| b.is_ascii_digit()).count();
    let (negative, rest) = match text.split_first() {{
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    }};
    let whole = count(rest);
    if whole == 0 {{
        return Err(NumberError::Syntax);
    }}
    let (integer, after) = rest.split_at(whole);
    let mut fits = true;
    let mut num = digits_value(integer, 0, &mut fits);
    let mut den = 1i64;
    match after.split_first() {{
        None => {{}}
        Some((b'.', fraction)) => {{
            let n = count(fraction);
            if n == 0 || n != fraction.len() {{
                return Err(NumberError::Syntax);
            }}
            num = digits_value(fraction, num, &mut fits);
            match u32::try_from(n).ok().and_then(|n| 10i64.checked_pow(n)) {{
                Some(d) => den = d,
                None => fits = false,
            }}
        }}
        Some((b'/', denominator)) => {{
            let n = count(denominator);
            if n == 0 || n != denominator.len() {{
                return Err(NumberError::Syntax);
            }}
            den = digits_value(denominator, 0, &mut fits);
        }}
        Some(_) => return Err(NumberError::Syntax),
    }}
    if !fits {{
        return Err(NumberError::TooLarge);
    }}
    if den == 0 {{
        return Err(NumberError::ZeroDenominator);
    }}
    Ok(Rational {{ num: if negative {{ -num }} else {{ num }}, den }})
}}

/// Reads one line (without its newline) into `line`: `None` at the end of the input,
/// `Some(false)` when it has more than `MAX_LINE` bytes (the rest is skipped).
#[cfg(psg_controller_main)]
fn read_line(input: &mut impl std::io::BufRead, line: &mut Vec<u8>) -> std::io::Result<Option<bool>> {{
    line.clear();
    let (mut any, mut fits) = (false, true);
    loop {{
        let buffer = input.fill_buf()?;
        if buffer.is_empty() {{
            break;
        }}
        any = true;
        let (chunk, end) = match buffer.iter().position(|&b| b == b'\n') {{
            Some(newline) => (&buffer[..newline], Some(newline + 1)),
            None => (buffer, None),
        }};
        let room = MAX_LINE.saturating_sub(line.len());
        if chunk.len() > room {{
            fits = false;
        }}
        line.extend_from_slice(&chunk[..chunk.len().min(room)]);
        let used = end.unwrap_or(buffer.len());
        input.consume(used);
        if end.is_some() {{
            break;
        }}
    }}
    Ok(if any {{ Some(fits) }} else {{ None }})
}}

#[cfg(psg_controller_main)]
fn parse_observation(f: &[&[u8]]) -> Result<Observation, &'static str> {{
"#,
        max = super::MAX_LINE,
    );
    let parse = |position: usize, var: VarId| -> String {
        let token = format!("f[{position}]");
        let syntax = literal(&plan.field_error(position, FieldError::Syntax));
        match plan.sort(var) {
            Sort::Bool => {
                format!("match {token} {{ b\"true\" => true, b\"false\" => false, _ => return Err({syntax}) }}")
            }
            Sort::Int | Sort::Real => format!(
                "match parse_number({token}) {{ Ok(value) => value, Err(NumberError::Syntax) => return Err({syntax}), \
                 Err(NumberError::TooLarge) => return Err({}), Err(NumberError::ZeroDenominator) => return Err({}) }}",
                literal(&plan.field_error(position, FieldError::TooLarge)),
                literal(&plan.field_error(position, FieldError::ZeroDenominator))
            ),
            Sort::Enum(id) => {
                let ty = &game.enums[id.0];
                let arms: Vec<String> = (0..ty.values.len())
                    .map(|index| format!("b\"{}\" => {}", ty.values[index], w.enum_value(id, index)))
                    .collect();
                format!("match {token} {{ {}, _ => return Err({syntax}) }}", arms.join(", "))
            }
        }
    };
    let mut fields = Vec::new();
    for (position, field) in plan.fields.iter().enumerate() {
        let token = format!("f[{position}]");
        let syntax = literal(&plan.field_error(position, FieldError::Syntax));
        match field {
            Field::Input { var, visibility: Visibility::Always } | Field::Output { var } => {
                let _ = writeln!(out, "    let field_{} = {};", w.var(*var), parse(position, *var));
                fields.push(format!("{0}: field_{0}", w.var(*var)));
            }
            Field::Input { var, visibility: Visibility::Conditional } => {
                let _ = writeln!(
                    out,
                    "    let field_{} = if {token} == b\"-\" {{ None }} else {{ Some({}) }};",
                    w.var(*var),
                    parse(position, *var)
                );
                fields.push(format!("{0}: field_{0}", w.var(*var)));
            }
            Field::Sensor { index } => {
                let name = w.ids.sensors[*index].clone();
                let _ = writeln!(
                    out,
                    "    let field_{name} = match {token} {{ b\"-\" => Reading::NotReporting, b\"true\" => Reading::Reads(true), b\"false\" => Reading::Reads(false), _ => return Err({syntax}) }};"
                );
                fields.push(format!("{name}: field_{name}"));
            }
            Field::Turn => {
                let _ = writeln!(
                    out,
                    "    let field_turn = match {token} {{ b\"system\" => Turn::System, b\"environment\" => Turn::Environment, _ => return Err({syntax}) }};"
                );
                fields.push("turn: field_turn".to_string());
            }
        }
    }
    let _ = writeln!(out, "    Ok(Observation {{ {} }})\n}}\n", fields.join(", "));
    let bindings: Vec<String> = (0..outputs.len()).map(|i| format!("v{i}")).collect();
    let shown: Vec<String> = outputs
        .iter()
        .zip(&bindings)
        .map(|(var, binding)| {
            let Sort::Enum(id) = plan.sort(*var) else { return "\"?\"".to_string() };
            let ty = &game.enums[id.0];
            let mut arms: Vec<String> = (0..ty.values.len())
                .map(|index| format!("{} => \"{}\"", w.enum_value(id, index), ty.values[index]))
                .collect();
            // An `i64` has other values, which a letter never has.
            if ty.first_integer.is_some() {
                arms.push("_ => \"?\"".to_string());
            }
            format!("match {binding} {{ {} }}", arms.join(", "))
        })
        .collect();
    let letter = if shown.len() == 1 {
        shown[0].clone()
    } else {
        format!("format!(\"({})\", {})", vec!["{}"; shown.len()].join(","), shown.join(", "))
    };
    let _ = write!(
        out,
        r#"/// What the driver prints for one line: `None` for a blank line, `Err` for an error.
#[cfg(psg_controller_main)]
fn answer(controller: &mut Controller, line: &[u8]) -> Option<Result<String, String>> {{
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    let f: Vec<&[u8]> = line.split(|&b| b == b' ' || b == b'\t').filter(|field| !field.is_empty()).collect();
    if f.is_empty() {{
        return None;
    }}
    if f.len() == 1 && f[0] == b"reset" {{
        controller.reset();
        return Some(Ok("reset".to_string()));
    }}
    if f.len() != {count} {{
        return Some(Err(format!("error expected {count} fields, found {{}}", f.len())));
    }}
    let obs = match parse_observation(&f) {{
        Ok(obs) => obs,
        Err(message) => return Some(Err(message.to_string())),
    }};
    Some(match controller.step(&obs) {{
        Ok(Output::Move({bindings})) => Ok(format!("{{}} {{}}", controller.state.unwrap_or(0), {letter})),
        Ok(Output::Wait) => Ok(format!("{{}} wait", controller.state.unwrap_or(0))),
        Err(StepError::UnexpectedObservation) => Err({unexpected}.to_string()),
        Err(StepError::InvalidObservation) => Err({invalid}.to_string()),
        Err(StepError::Overflow) => Err({overflow}.to_string()),
    }})
}}

#[cfg(psg_controller_main)]
fn main() {{
    use std::io::Write;
    let mut input = std::io::stdin().lock();
    let mut output = std::io::stdout().lock();
    let mut controller = Controller::new();
    let mut line = Vec::new();
    let mut failed = false;
    loop {{
        let text = match read_line(&mut input, &mut line) {{
            Err(_) => {{
                eprintln!("error reading standard input");
                std::process::exit(2);
            }}
            Ok(None) => break,
            Ok(Some(false)) => Err({too_long}.to_string()),
            Ok(Some(true)) => match answer(&mut controller, &line) {{
                None => continue,
                Some(text) => text,
            }},
        }};
        let text = text.unwrap_or_else(|error| {{
            failed = true;
            error
        }});
        let _ = writeln!(output, "{{text}}");
        let _ = output.flush();
    }}
    std::process::exit(i32::from(failed));
}}
"#,
        count = plan.fields.len(),
        unexpected = literal(DriverMessages::UNEXPECTED),
        invalid = literal(DriverMessages::INVALID),
        overflow = literal(DriverMessages::OVERFLOW),
        too_long = literal(&DriverMessages::too_long()),
        bindings = bindings.join(", "),
    );
    out
}
