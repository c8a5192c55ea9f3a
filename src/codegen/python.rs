//! The controller as Python 3 (standard library only): numbers are
//! `fractions.Fraction`, enum values and the turn are strings, an input not visible is
//! `None`, a predicate sensor not reporting is `None`. Run as a script it reads
//! observations line by line from stdin.

use std::fmt::Write;

use crate::ir::{EnumTerm, Formula, Player, Sort, Term, Time, VarId};

use super::names::{Identifiers, Namespace};
use super::{CodegenError, DriverMessages, Field, FieldError, Language, Plan, Visibility};

/// Python's keywords (soft keywords such as `match` and `_` are fine as attributes).
const KEYWORDS: &[&str] = &[
    "False", "None", "True", "and", "as", "assert", "async", "await", "break", "class", "continue", "def", "del",
    "elif", "else", "except", "finally", "for", "from", "global", "if", "import", "in", "is", "lambda", "nonlocal",
    "not", "or", "pass", "raise", "return", "try", "while", "with", "yield",
];

/// The generator's field of `Observation`.
const FIELDS: &[&str] = &["turn"];

/// The generator's module-level names.
const MODULE: &[&str] = &[
    "sys",
    "dataclass",
    "Fraction",
    "Optional",
    "Union",
    "StepError",
    "number",
    "Observation",
    "valid",
    "EDGES",
    "LETTERS",
    "Controller",
    "main",
];

/// Whether a model name cannot be a field of the `Observation` dataclass: a keyword,
/// or a name with two leading underscores, which the class body would rename
/// (`__x` becomes `_Observation__x`) or which is one of its special methods.
fn unsafe_field(name: &str) -> bool {
    KEYWORDS.contains(&name) || name.starts_with("__")
}

/// Model names in Python: fields of `Observation`, and for each enum the module-level
/// tuple of its values, `NAME_VALUES` in capitals (enum `e` and enum `E` would share
/// one); enum values are strings, so they need no identifier.
fn identifiers(game: &crate::ir::Game) -> Identifiers {
    let mut fields = Namespace::new(FIELDS, &unsafe_field);
    let never = |_: &str| false;
    let mut module = Namespace::new(MODULE, &never);
    let mut ids = Identifiers::new(
        game,
        &mut fields,
        |name| module.claim(&format!("{}_VALUES", name.to_uppercase())),
        |_, _, value| value.to_string(),
    );
    // An integer output's values are the ints of a `range`, written where used.
    for (id, ty) in game.enums.iter().enumerate() {
        if let (Some(lo), Some(hi)) = (ty.integer(0), ty.integer(ty.values.len().saturating_sub(1))) {
            if ty.first_integer.is_some() {
                ids.enums[id] = format!("range({lo}, {})", i128::from(hi) + 1);
            }
        }
    }
    ids
}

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

    fn access(&self, var: VarId) -> Result<String, CodegenError> {
        if self.plan.is_input(var) && self.plan.visibility(var).is_none() {
            return Err(CodegenError(format!("a key reads `{}`, which is never observed", self.plan.name(var))));
        }
        Ok(format!("obs.{}", self.var(var)))
    }

    fn formula(&self, formula: &Formula) -> Result<String, CodegenError> {
        Ok(match formula {
            Formula::Const(value) => (if *value { "True" } else { "False" }).to_string(),
            Formula::BoolVar(var, Time::Current) => format!("({} is True)", self.access(*var)?),
            Formula::Turn(Player::System) => "(obs.turn == \"system\")".to_string(),
            Formula::Turn(Player::Environment) => "(obs.turn == \"environment\")".to_string(),
            Formula::Not(inner) => format!("(not {})", self.formula(inner)?),
            Formula::And(parts) => self.join(parts, " and ", "True")?,
            Formula::Or(parts) => self.join(parts, " or ", "False")?,
            Formula::Implies(a, b) => format!("((not {}) or {})", self.formula(a)?, self.formula(b)?),
            Formula::Iff(a, b) => format!("({} == {})", self.formula(a)?, self.formula(b)?),
            Formula::Compare(op, a, b) => {
                let symbol = op.symbol();
                format!("({} {symbol} {})", self.term(a)?, self.term(b)?)
            }
            Formula::EnumEq(a, b) => format!("({} == {})", self.enum_term(a)?, self.enum_term(b)?),
            Formula::Ite(c, a, b) => {
                format!("({} if {} else {})", self.formula(a)?, self.formula(c)?, self.formula(b)?)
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
            Term::Const(value) => format!("Fraction({}, {})", value.numer(), value.denom()),
            Term::Var(var, Time::Current) => format!("number({})", self.access(*var)?),
            Term::Var(_, Time::Next) => return Err(primed()),
            Term::Add(parts) => {
                if parts.is_empty() {
                    return Ok("Fraction(0)".to_string());
                }
                let parts: Vec<String> = parts.iter().map(|part| self.term(part)).collect::<Result<_, _>>()?;
                format!("({})", parts.join(" + "))
            }
            Term::Scale(factor, inner) => {
                format!("(Fraction({}, {}) * {})", factor.numer(), factor.denom(), self.term(inner)?)
            }
            Term::Ite(c, a, b) => format!("({} if {} else {})", self.term(a)?, self.formula(c)?, self.term(b)?),
        })
    }

    fn enum_term(&self, term: &EnumTerm) -> Result<String, CodegenError> {
        Ok(match term {
            EnumTerm::Value(id, index) => python_value(&self.plan.game.enums[id.0], *index),
            EnumTerm::Var(var, Time::Current) => self.access(*var)?,
            EnumTerm::Var(_, Time::Next) => return Err(primed()),
            EnumTerm::Ite(c, a, b) => {
                format!("({} if {} else {})", self.enum_term(a)?, self.formula(c)?, self.enum_term(b)?)
            }
        })
    }

    fn key(&self, key: &crate::certify::ObservationKey<Formula>) -> Result<String, CodegenError> {
        let game = self.plan.game;
        let mut parts = Vec::new();
        for (name, value) in &key.observed {
            let var = game.var_named(name).ok_or_else(|| CodegenError(format!("unknown input `{name}`")))?;
            let python = |b: bool| (if b { "True" } else { "False" }).to_string();
            parts.push(match self.plan.visibility(var) {
                Some(Visibility::Always) => python(*value),
                None => python(!value),
                Some(Visibility::Conditional) => {
                    let op = if *value { "is not" } else { "is" };
                    format!("(obs.{} {op} None)", self.var(var))
                }
            });
        }
        for (name, value) in &key.reporting {
            let op = if *value { "is not" } else { "is" };
            parts.push(format!("(obs.{} {op} None)", self.sensor(name)?));
        }
        for (name, value) in &key.readings {
            let python = if *value { "True" } else { "False" };
            parts.push(format!("(obs.{} is {python})", self.sensor(name)?));
        }
        for fact in &key.facts {
            let formula = self.formula(&fact.formula)?;
            parts.push(if fact.value { formula } else { format!("(not {formula})") });
        }
        if parts.is_empty() {
            return Ok("True".to_string());
        }
        Ok(parts.join("\n            and "))
    }
}

/// A Rust string as a Python string literal (ASCII: Rust's escapes are Python's).
fn literal(text: &str) -> String {
    format!("{text:?}")
}

fn primed() -> CodegenError {
    CodegenError("an observation key reads a primed variable".to_string())
}

pub(super) fn generate(plan: &Plan) -> Result<String, CodegenError> {
    let w = Writer { plan, ids: identifiers(plan.game) };
    let game = plan.game;
    let mut out = String::from("\"\"\"\n");
    for line in plan.header(Language::Python) {
        let _ = writeln!(out, "{}", line.replace("\"\"\"", "'''"));
    }
    out.push_str(
        "\nStandard library only. Run as a script, it reads one observation per line (or `reset`)\n\
         (fields in the order above, `-` for not visible / not reporting) and prints\n\
         `STATE LETTER` or `STATE wait`, or `error ...` for a line it cannot use (the\n\
         grammar: psg's docs/codegen.md).\n\"\"\"\n\n",
    );
    out.push_str(
        "import re\nimport sys\nfrom dataclasses import dataclass\nfrom fractions import Fraction\nfrom typing import Optional, Union\n\n",
    );
    for (ty, tuple) in game.enums.iter().zip(&w.ids.enums) {
        if ty.first_integer.is_some() {
            continue;
        }
        let values: Vec<String> = (0..ty.values.len()).map(|index| python_value(ty, index)).collect();
        let _ = writeln!(out, "{tuple} = ({},)", values.join(", "));
    }
    out.push_str(
        r#"

class StepError(Exception):
    """An observation the controller was not built for; the memory state is unchanged."""


def number(value):
    """An observed number as an exact Fraction (never a float)."""
    if value is None:
        raise StepError("unexpected observation")
    return value


@dataclass(frozen=True)
class Observation:
    """What the system observes of one state."""
"#,
    );
    let mut checks = Vec::new();
    for field in &plan.fields {
        let (name, ty, var) = match field {
            Field::Input { var, visibility } => {
                let base = match plan.sort(*var) {
                    Sort::Bool => "bool",
                    Sort::Int | Sort::Real => "Fraction",
                    Sort::Enum(id) if game.enums[id.0].first_integer.is_some() => "int",
                    Sort::Enum(_) => "str",
                };
                let ty = match visibility {
                    Visibility::Always => base.to_string(),
                    Visibility::Conditional => format!("Optional[{base}]"),
                };
                (w.var(*var), ty, Some(*var))
            }
            Field::Sensor { index } => (w.ids.sensors[*index].clone(), "Optional[bool]".to_string(), None),
            Field::Output { var } => {
                let ty = match plan.sort(*var) {
                    Sort::Enum(id) if game.enums[id.0].first_integer.is_some() => "int",
                    _ => "str",
                };
                (w.var(*var), ty.to_string(), Some(*var))
            }
            Field::Turn => ("turn".to_string(), "str".to_string(), None),
        };
        let _ = writeln!(out, "    {name}: {ty}");
        let optional = matches!(field, Field::Input { visibility: Visibility::Conditional, .. } | Field::Sensor { .. });
        let check = match (field, var.map(|v| plan.sort(v))) {
            (Field::Turn, _) => "obs.turn in (\"system\", \"environment\")".to_string(),
            (Field::Sensor { .. }, _) => format!("isinstance(obs.{name}, bool)"),
            (_, Some(Sort::Bool)) => format!("isinstance(obs.{name}, bool)"),
            (_, Some(Sort::Real)) => format!("isinstance(obs.{name}, Fraction)"),
            (_, Some(Sort::Int)) => {
                let range = var
                    .and_then(|v| game.var(v).range.clone())
                    .map(|(lo, hi)| format!(" and {lo} <= obs.{name} <= {hi}"))
                    .unwrap_or_default();
                format!("isinstance(obs.{name}, Fraction) and obs.{name}.denominator == 1{range}")
            }
            // `True in (0, 1)` holds in Python: an integer output's value must be an int.
            (_, Some(Sort::Enum(id))) if game.enums[id.0].first_integer.is_some() => {
                format!("type(obs.{name}) is int and obs.{name} in {}", w.ids.enums[id.0])
            }
            (_, Some(Sort::Enum(id))) => format!("obs.{name} in {}", w.ids.enums[id.0]),
            (_, None) => "True".to_string(),
        };
        checks.push(if optional { format!("(obs.{name} is None or {check})") } else { check });
    }
    out.push_str("\n\ndef valid(obs):\n    return (\n        ");
    out.push_str(&checks.join("\n        and "));
    out.push_str("\n    )\n\n");
    for from in std::iter::once(None).chain((0..plan.controller.states.len()).map(Some)) {
        let name = from.map_or("initial".to_string(), |s| format!("state{s}"));
        let _ = writeln!(out, "\ndef edges_{name}(obs):");
        let _ = writeln!(
            out,
            "    \"\"\"The memory state reached from {}, None if no edge matches.\"\"\"",
            from.map_or("the start".to_string(), |s| format!("memory state {s}"))
        );
        for edge in plan.edges(from) {
            let _ = writeln!(
                out,
                "    if (\n            {}\n    ):\n        return {}",
                w.key(&edge.observation)?,
                edge.state
            );
        }
        out.push_str("    return None\n\n");
    }
    out.push_str("\nEDGES = [");
    let edge_names: Vec<String> = (0..plan.controller.states.len()).map(|s| format!("edges_state{s}")).collect();
    out.push_str(&edge_names.join(", "));
    out.push_str("]\n\n# The letter each system memory state plays (a tuple of output values).\nLETTERS = {\n");
    for (index, letter) in plan.letters.iter().enumerate() {
        if let Some(values) = letter {
            let parts: Vec<String> = values
                .iter()
                .filter_map(|(var, value)| match plan.sort(*var) {
                    Sort::Enum(id) => Some(python_value(&game.enums[id.0], *value)),
                    _ => None,
                })
                .collect();
            let _ = writeln!(out, "    {index}: ({},),", parts.join(", "));
        }
    }
    out.push_str(
        r#"}


class Controller:
    """The controller's memory: the memory state, None before the first observation."""

    def __init__(self):
        self.state = None

    def reset(self):
        self.state = None

    def step(self, obs: Observation) -> Union[tuple, str]:
        """The letter to play (a tuple of output values), or "wait"; StepError if unexpected."""
        if not valid(obs):
            raise StepError("invalid observation")
        edges = edges_initial if self.state is None else EDGES[self.state]
        nxt = edges(obs)
        if nxt is None:
            raise StepError("unexpected observation")
        self.state = nxt
        return LETTERS.get(nxt, "wait")


"#,
    );
    let _ = write!(
        out,
        "# The driver's input (docs/codegen.md): bytes, so that only ASCII digits and blanks count.\nMAX_LINE = {}\n",
        super::MAX_LINE
    );
    out.push_str(
        r#"_NUMBER = re.compile(rb"(-?)([0-9]+)(?:\.([0-9]+)|/([0-9]+))?")
_LIMIT = 2**63 - 1


class _LineError(Exception):
    """A line the driver cannot use; its message is the line to print."""


def _digits(digits):
    """The value of ASCII digits, or more than _LIMIT (never converting a long string)."""
    digits = digits.lstrip(b"0")
    return _LIMIT + 1 if len(digits) > 19 else int(digits or b"0")


def _number(token, syntax, too_large, zero):
    match = _NUMBER.fullmatch(token)
    if match is None:
        raise _LineError(syntax)
    sign, whole, fraction, denominator = match.groups()
    if fraction is not None:
        num, den = _digits(whole + fraction), (10 ** len(fraction) if len(fraction) <= 19 else _LIMIT + 1)
    elif denominator is not None:
        num, den = _digits(whole), _digits(denominator)
    else:
        num, den = _digits(whole), 1
    if num > _LIMIT or den > _LIMIT:
        raise _LineError(too_large)
    if den == 0:
        raise _LineError(zero)
    return Fraction(-num if sign else num, den)


def _bool(token, syntax):
    if token == b"true":
        return True
    if token == b"false":
        return False
    raise _LineError(syntax)


def _enum(token, values, syntax):
    value = token.decode("latin-1")
    if value not in values:
        raise _LineError(syntax)
    return value


def _integer(token, values, syntax):
    # The value as psg writes it (`2`, `-1`), never `+2` or `02`.
    value = token.decode("latin-1")
    if value not in [str(v) for v in values]:
        raise _LineError(syntax)
    return int(value)


def _turn(token, syntax):
    return _enum(token, ("system", "environment"), syntax)


def _parse(tokens):
    """The observation of a line's fields, or _LineError naming the first wrong one."""
"#,
    );
    let mut args = Vec::new();
    for (position, field) in plan.fields.iter().enumerate() {
        let token = format!("tokens[{position}]");
        let syntax = literal(&plan.field_error(position, FieldError::Syntax));
        let parse_var = |var: VarId| match plan.sort(var) {
            Sort::Bool => format!("_bool({token}, {syntax})"),
            Sort::Int | Sort::Real => format!(
                "_number({token}, {syntax}, {}, {})",
                literal(&plan.field_error(position, FieldError::TooLarge)),
                literal(&plan.field_error(position, FieldError::ZeroDenominator))
            ),
            Sort::Enum(id) if game.enums[id.0].first_integer.is_some() => {
                format!("_integer({token}, {}, {syntax})", w.ids.enums[id.0])
            }
            Sort::Enum(id) => format!("_enum({token}, {}, {syntax})", w.ids.enums[id.0]),
        };
        args.push(match field {
            Field::Input { var, visibility: Visibility::Always } | Field::Output { var } => parse_var(*var),
            Field::Input { var, visibility: Visibility::Conditional } => {
                format!("None if {token} == b\"-\" else {}", parse_var(*var))
            }
            Field::Sensor { .. } => format!("None if {token} == b\"-\" else _bool({token}, {syntax})"),
            Field::Turn => format!("_turn({token}, {syntax})"),
        });
    }
    out.push_str("    return Observation(\n");
    for arg in &args {
        let _ = writeln!(out, "        {arg},");
    }
    let _ = write!(
        out,
        r#"    )


def _lines(stream):
    """Each line of the byte stream without its newline; None for a line with more
    than MAX_LINE bytes before its newline (the rest of it is skipped)."""
    while True:
        line = _read(stream)
        if not line:
            return
        if line.endswith(b"\n"):
            yield line[:-1]
        elif len(line) <= MAX_LINE:
            yield line
        else:
            while line and not line.endswith(b"\n"):
                line = _read(stream)
            yield None


def _read(stream):
    try:
        return stream.readline(MAX_LINE + 1)
    except OSError:
        print("error reading standard input", file=sys.stderr)
        sys.exit(2)


def _answer(controller, line):
    """What the driver prints for one line: None for a blank line; _LineError for an error."""
    if line.endswith(b"\r"):
        line = line[:-1]
    tokens = [token for token in re.split(rb"[ \t]+", line) if token]
    if not tokens:
        return None
    if tokens == [b"reset"]:
        controller.reset()
        return "reset"
    if len(tokens) != {count}:
        raise _LineError("error expected {count} fields, found %d" % len(tokens))
    obs = _parse(tokens)
    try:
        out = controller.step(obs)
    except StepError as error:
        raise _LineError("error " + str(error))
    if out == "wait":
        return "%d wait" % controller.state
    if len(out) == 1:
        return "%d %s" % (controller.state, out[0])
    return "%d (%s)" % (controller.state, ",".join(str(value) for value in out))


def main():
    controller = Controller()
    failed = False
    for line in _lines(sys.stdin.buffer):
        if line is None:
            failed = True
            text = {too_long}
        else:
            try:
                text = _answer(controller, line)
            except _LineError as error:
                failed = True
                text = str(error)
            if text is None:
                continue
        print(text, flush=True)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
"#,
        count = plan.fields.len(),
        too_long = literal(&DriverMessages::too_long()),
    );
    Ok(out)
}

/// A value of an enum in Python: the value's name as a string, or for an integer
/// output the integer.
fn python_value(ty: &crate::ir::EnumType, index: usize) -> String {
    match ty.integer(index) {
        Some(value) if ty.first_integer.is_some() => value.to_string(),
        _ => format!("{:?}", ty.values[index]),
    }
}
