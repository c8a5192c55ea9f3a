//! The controller as C (C99 with GCC/Clang's `__int128` and overflow builtins): one
//! file with the observation struct, `psg_reset`, `psg_step` and, under
//! `PSG_CONTROLLER_MAIN`, a driver that reads observations line by line from stdin.

use std::fmt::Write;

use crate::ir::{EnumTerm, Formula, Player, Sort, Term, Time};

use super::names::{Identifiers, Namespace};
use super::{small_rational, CodegenError, DriverMessages, Field, FieldError, Language, Plan, Visibility};

/// C's keywords up to C23 and GCC's `asm`: never a member name.
const KEYWORDS: &[&str] = &[
    "auto",
    "break",
    "case",
    "char",
    "const",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "int",
    "long",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "typedef",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    "bool",
    "true",
    "false",
    "alignas",
    "alignof",
    "constexpr",
    "nullptr",
    "static_assert",
    "thread_local",
    "typeof",
    "typeof_unqual",
    "asm",
];

/// Object-like macros with lowercase letters that the included headers or GCC in its
/// GNU modes define (`linux` is `1` under `-std=gnu17`, the default). Names without a
/// lowercase letter (`NULL`, `EOF`, `INT64_MAX`) are mangled anyway.
const LOWERCASE_MACROS: &[&str] = &[
    "stdin",
    "stdout",
    "stderr",
    "errno",
    "assert",
    "linux",
    "unix",
    "i386",
    "sun",
    "vax",
    "mips",
    "sparc",
    "complex",
    "imaginary",
    "noreturn",
    "L_tmpnam",
    "L_ctermid",
    "L_cuserid",
    "P_tmpdir",
];

/// The generator's members of `psg_observation` and `psg_output`.
const MEMBERS: &[&str] = &["turn", "status", "is_move"];

/// Whether a model name cannot be a struct member as it is: a keyword, reserved
/// (a leading underscore), possibly a macro, or in the generator's `psg_` namespace
/// (a member may share a typedef's name, but a reader should not have to know that).
fn unsafe_member(name: &str) -> bool {
    KEYWORDS.contains(&name)
        || LOWERCASE_MACROS.contains(&name)
        || name.starts_with('_')
        || name.starts_with("psg_")
        || !name.bytes().any(|b| b.is_ascii_lowercase())
}

/// Model names in C: members as they are where safe; every file-scope name (enum
/// types and constants) prefixed `m_`, because the headers declare hundreds of
/// functions and types (`free`, `div`, `index` in GNU mode) and the generator's own
/// are `psg_…`.
fn identifiers(game: &crate::ir::Game) -> Identifiers {
    let mut members = Namespace::new(MEMBERS, &unsafe_member);
    let always = |_: &str| true;
    let mut file = Namespace::new(&[], &always);
    let types: Vec<String> = game.enums.iter().map(|ty| file.claim(&ty.name)).collect();
    // Constants after the types, in one namespace with them: `T_v` may also be the
    // name of a type (enum `T_v`) or of another enum's constant.
    let mut ids = Identifiers::new(game, &mut members, |name| name.to_string(), |_, ty, value| format!("{ty}_{value}"));
    ids.enums = types;
    for names in &mut ids.values {
        for name in names.iter_mut() {
            *name = file.claim(name);
        }
    }
    // An integer output is an `int64_t` and its values are integer constants.
    for (id, ty) in game.enums.iter().enumerate() {
        if ty.first_integer.is_some() {
            ids.enums[id] = "int64_t".to_string();
            ids.values[id] = (0..ty.values.len()).map(|index| c_integer(ty.integer(index).unwrap_or(0))).collect();
        }
    }
    ids
}

/// An `int64_t` constant (the most negative one has no literal).
fn c_integer(value: i64) -> String {
    if value == i64::MIN {
        "INT64_MIN".to_string()
    } else {
        format!("INT64_C({value})")
    }
}

const RUNTIME: &str = r#"#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* An exact rational as observed: den > 0. */
typedef struct { int64_t num; int64_t den; } psg_rational;

/* Whether a predicate sensor reports, and what it reads. */
typedef enum { PSG_NOT_REPORTING = 0, PSG_READS_FALSE = 1, PSG_READS_TRUE = 2 } psg_reading;

typedef enum { PSG_SYSTEM = 0, PSG_ENVIRONMENT = 1 } psg_turn;

typedef enum {
    PSG_OK = 0,
    /* No edge of the current memory state matches the observation. */
    PSG_UNEXPECTED_OBSERVATION = 1,
    /* A value outside its type: a denominator <= 0, a non-integer or out-of-range int,
       an unknown enum value, reading or turn. */
    PSG_INVALID_OBSERVATION = 2,
    /* Exact arithmetic left 128 bits. */
    PSG_OVERFLOW = 3
} psg_status;

/* Internal exact arithmetic on 128-bit rationals, with overflow reported in *err. */
typedef struct { __int128 n; __int128 d; } psg_q;

static inline __int128 psg_gcd(__int128 a, __int128 b) {
    if (a < 0) a = -a;
    if (b < 0) b = -b;
    while (b != 0) { __int128 t = a % b; a = b; b = t; }
    return a;
}

static inline psg_q psg_norm(__int128 n, __int128 d) {
    psg_q q;
    __int128 g = psg_gcd(n, d);
    if (g == 0) g = 1;
    if (d < 0) { n = -n; d = -d; }
    q.n = n / g;
    q.d = d / g;
    return q;
}

static inline psg_q psg_const(int64_t n, int64_t d) { return psg_norm(n, d); }

static inline psg_q psg_of(psg_rational r) { return psg_norm(r.num, r.den); }

static inline psg_q psg_add(psg_q a, psg_q b, int *err) {
    __int128 x, y, n, d;
    if (__builtin_mul_overflow(a.n, b.d, &x) || __builtin_mul_overflow(b.n, a.d, &y)
        || __builtin_add_overflow(x, y, &n) || __builtin_mul_overflow(a.d, b.d, &d)) {
        *err = 1;
        return psg_const(0, 1);
    }
    return psg_norm(n, d);
}

static inline psg_q psg_mul(psg_q a, psg_q b, int *err) {
    __int128 n, d;
    if (__builtin_mul_overflow(a.n, b.n, &n) || __builtin_mul_overflow(a.d, b.d, &d)) {
        *err = 1;
        return psg_const(0, 1);
    }
    return psg_norm(n, d);
}

/* -1, 0 or 1 as a < b, a == b, a > b (denominators are positive). */
static inline int psg_cmp(psg_q a, psg_q b, int *err) {
    __int128 x, y;
    if (__builtin_mul_overflow(a.n, b.d, &x) || __builtin_mul_overflow(b.n, a.d, &y)) {
        *err = 1;
        return 0;
    }
    return (x > y) - (x < y);
}

static inline bool psg_valid_number(psg_rational r, bool integer, bool bounded, int64_t lo, int64_t hi) {
    if (r.den <= 0) return false;
    if (integer && r.num % r.den != 0) return false;
    if (bounded && (r.num / r.den < lo || r.num / r.den > hi)) return false;
    return true;
}
"#;

struct Writer<'p, 'a> {
    plan: &'p Plan<'a>,
    ids: Identifiers,
}

impl Writer<'_, '_> {
    fn var(&self, var: crate::ir::VarId) -> String {
        self.ids.vars[var.0].clone()
    }

    /// A predicate sensor's member, by its name in the model.
    fn sensor(&self, name: &str) -> Result<String, CodegenError> {
        self.plan.sensor_index(name).map(|index| self.ids.sensors[index].clone())
    }

    fn enum_value(&self, id: crate::ir::EnumId, index: usize) -> String {
        self.ids.values[id.0][index].clone()
    }

    /// The value of a variable in `obs`: the `.value` of a conditionally observed input
    /// (read only after the key has checked `.visible`).
    fn access(&self, var: crate::ir::VarId) -> Result<String, CodegenError> {
        let name = self.var(var);
        if self.plan.is_input(var) {
            match self.plan.visibility(var) {
                Some(Visibility::Always) => Ok(format!("obs->{name}")),
                Some(Visibility::Conditional) => Ok(format!("obs->{name}.value")),
                None => Err(CodegenError(format!("a key reads `{}`, which is never observed", self.plan.name(var)))),
            }
        } else {
            Ok(format!("obs->{name}"))
        }
    }

    fn formula(&self, formula: &Formula) -> Result<String, CodegenError> {
        Ok(match formula {
            Formula::Const(value) => (if *value { "true" } else { "false" }).to_string(),
            Formula::BoolVar(var, Time::Current) => self.access(*var)?,
            Formula::BoolVar(_, Time::Next) => return Err(primed()),
            Formula::Turn(Player::System) => "(obs->turn == PSG_SYSTEM)".to_string(),
            Formula::Turn(Player::Environment) => "(obs->turn == PSG_ENVIRONMENT)".to_string(),
            Formula::Not(inner) => format!("!{}", self.formula(inner)?),
            Formula::And(parts) => self.join(parts, " && ", "true")?,
            Formula::Or(parts) => self.join(parts, " || ", "false")?,
            Formula::Implies(a, b) => format!("(!{} || {})", self.formula(a)?, self.formula(b)?),
            Formula::Iff(a, b) => format!("(!{} == !{})", self.formula(a)?, self.formula(b)?),
            Formula::Compare(op, a, b) => {
                let symbol = op.symbol();
                format!("(psg_cmp({}, {}, err) {symbol} 0)", self.term(a)?, self.term(b)?)
            }
            Formula::EnumEq(a, b) => format!("({} == {})", self.enum_term(a)?, self.enum_term(b)?),
            Formula::Ite(c, a, b) => format!("({} ? {} : {})", self.formula(c)?, self.formula(a)?, self.formula(b)?),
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
                format!("psg_const({n}, {d})")
            }
            Term::Var(var, Time::Current) => format!("psg_of({})", self.access(*var)?),
            Term::Var(_, Time::Next) => return Err(primed()),
            Term::Add(parts) => {
                let mut parts = parts.iter();
                let Some(first) = parts.next() else { return Ok("psg_const(0, 1)".to_string()) };
                let mut sum = self.term(first)?;
                for part in parts {
                    sum = format!("psg_add({sum}, {}, err)", self.term(part)?);
                }
                sum
            }
            Term::Scale(factor, inner) => {
                let (n, d) = small_rational(factor)?;
                format!("psg_mul(psg_const({n}, {d}), {}, err)", self.term(inner)?)
            }
            Term::Ite(c, a, b) => format!("({} ? {} : {})", self.formula(c)?, self.term(a)?, self.term(b)?),
        })
    }

    fn enum_term(&self, term: &EnumTerm) -> Result<String, CodegenError> {
        Ok(match term {
            EnumTerm::Value(id, index) => self.enum_value(*id, *index),
            EnumTerm::Var(var, Time::Current) => self.access(*var)?,
            EnumTerm::Var(_, Time::Next) => return Err(primed()),
            EnumTerm::Ite(c, a, b) => {
                format!("({} ? {} : {})", self.formula(c)?, self.enum_term(a)?, self.enum_term(b)?)
            }
        })
    }

    /// A key as a C condition: sensor entries first, so that a fact reads a
    /// conditionally observed input only once `.visible` has been checked.
    fn key(&self, key: &crate::certify::ObservationKey<Formula>) -> Result<String, CodegenError> {
        let game = self.plan.game;
        let mut parts = Vec::new();
        for (name, value) in &key.observed {
            let var = game.var_named(name).ok_or_else(|| CodegenError(format!("unknown input `{name}`")))?;
            parts.push(match self.plan.visibility(var) {
                Some(Visibility::Always) => value.to_string(),
                None => (!value).to_string(),
                Some(Visibility::Conditional) => {
                    format!("(obs->{}.visible == {value})", self.var(var))
                }
            });
        }
        for (name, value) in &key.reporting {
            let op = if *value { "!=" } else { "==" };
            parts.push(format!("(obs->{} {op} PSG_NOT_REPORTING)", self.sensor(name)?));
        }
        for (name, value) in &key.readings {
            let reading = if *value { "PSG_READS_TRUE" } else { "PSG_READS_FALSE" };
            parts.push(format!("(obs->{} == {reading})", self.sensor(name)?));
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

    fn field_type(&self, var: crate::ir::VarId) -> String {
        match self.plan.sort(var) {
            Sort::Bool => "bool".to_string(),
            Sort::Int | Sort::Real => "psg_rational".to_string(),
            Sort::Enum(id) => self.ids.enums[id.0].clone(),
        }
    }

    /// The check that a visible value fits its type.
    fn valid(&self, var: crate::ir::VarId, access: &str) -> Result<Option<String>, CodegenError> {
        let game = self.plan.game;
        Ok(match self.plan.sort(var) {
            Sort::Bool => None,
            Sort::Real => Some(format!("psg_valid_number({access}, false, false, 0, 0)")),
            Sort::Int => Some(match &game.var(var).range {
                Some((lo, hi)) => {
                    let (lo, hi) = (small_rational(lo)?.0, small_rational(hi)?.0);
                    format!("psg_valid_number({access}, true, true, {lo}LL, {hi}LL)")
                }
                None => format!("psg_valid_number({access}, true, false, 0, 0)"),
            }),
            Sort::Enum(id) => match &game.enums[id.0] {
                ty if ty.first_integer.is_some() => Some(format!(
                    "({access} >= {} && {access} <= {})",
                    self.enum_value(id, 0),
                    self.enum_value(id, ty.values.len().saturating_sub(1))
                )),
                ty => Some(format!("((int){access} >= 0 && (int){access} < {})", ty.values.len())),
            },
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
    out.push_str("/*\n");
    for line in plan.header(Language::C) {
        let _ = writeln!(out, "{}", format!(" * {line}").trim_end());
    }
    out.push_str(" *\n * Compile with a C99 compiler that has __int128 (GCC, Clang); add -DPSG_CONTROLLER_MAIN\n");
    out.push_str(" * for a driver that reads one observation per line (fields in the order above, or `reset`,\n");
    out.push_str(" * `-` for not visible / not reporting) and prints `STATE LETTER` or `STATE wait`, or\n");
    out.push_str(" * `error ...` for a line it cannot use (the grammar: psg's docs/codegen.md).\n */\n\n");
    out.push_str(RUNTIME);
    out.push('\n');
    for ((ty, names), enumeration) in w.ids.enums.iter().zip(&w.ids.values).zip(&game.enums) {
        if enumeration.first_integer.is_some() {
            continue;
        }
        let values: Vec<String> = names.iter().enumerate().map(|(i, value)| format!("{value} = {i}")).collect();
        let _ = writeln!(out, "typedef enum {{ {} }} {ty};", values.join(", "));
    }
    out.push_str("\n/* What the system observes of one state. */\ntypedef struct {\n");
    for field in &plan.fields {
        match field {
            Field::Input { var, visibility: Visibility::Always } => {
                let _ = writeln!(out, "    {} {};", w.field_type(*var), w.var(*var));
            }
            Field::Input { var, visibility: Visibility::Conditional } => {
                let _ = writeln!(
                    out,
                    "    struct {{ bool visible; {} value; }} {}; /* value read only when visible */",
                    w.field_type(*var),
                    w.var(*var)
                );
            }
            Field::Sensor { index } => {
                let _ = writeln!(out, "    psg_reading {};", w.ids.sensors[*index].clone());
            }
            Field::Output { var } => {
                let _ = writeln!(out, "    {} {};", w.field_type(*var), w.var(*var));
            }
            Field::Turn => out.push_str("    psg_turn turn;\n"),
        }
    }
    out.push_str("} psg_observation;\n\n");
    out.push_str("/* What one step gives: on PSG_OK, the letter when is_move, else wait. */\ntypedef struct {\n");
    out.push_str("    psg_status status;\n    bool is_move;\n");
    for var in game.outputs() {
        let _ = writeln!(out, "    {} {};", w.field_type(var), w.var(var));
    }
    out.push_str("} psg_output;\n\n");
    out.push_str(
        "/* The controller's memory: the memory state, -1 before the first observation. */\n\
         typedef struct { int state; } psg_controller;\n\n\
         void psg_reset(psg_controller *ctl) { ctl->state = -1; }\n\n",
    );
    // Validation of an observation.
    out.push_str("static bool psg_valid(const psg_observation *obs) {\n");
    for field in &plan.fields {
        let check = match field {
            Field::Input { var, visibility: Visibility::Always } => w.valid(*var, &format!("obs->{}", w.var(*var)))?,
            Field::Input { var, visibility: Visibility::Conditional } => w
                .valid(*var, &format!("obs->{}.value", w.var(*var)))?
                .map(|check| format!("(!obs->{}.visible || {check})", w.var(*var))),
            Field::Sensor { index } => {
                let name = w.ids.sensors[*index].clone();
                Some(format!("((int)obs->{name} >= 0 && (int)obs->{name} <= 2)"))
            }
            Field::Output { var } => w.valid(*var, &format!("obs->{}", w.var(*var)))?,
            Field::Turn => Some("((int)obs->turn == 0 || (int)obs->turn == 1)".to_string()),
        };
        if let Some(check) = check {
            let _ = writeln!(out, "    if (!{check}) return false;");
        }
    }
    out.push_str("    return true;\n}\n\n");
    // One function per choice of edge: the index of the matching edge, -1 if none.
    for from in std::iter::once(None).chain((0..plan.controller.states.len()).map(Some)) {
        let name = from.map_or("initial".to_string(), |s| format!("state{s}"));
        let _ = writeln!(
            out,
            "/* The edge taken from {}; -1 if none matches. */",
            from.map_or("the start".to_string(), |s| format!("memory state {s}"))
        );
        let _ = writeln!(out, "static int psg_edges_{name}(const psg_observation *obs, int *err) {{");
        for (index, edge) in plan.edges(from).iter().enumerate() {
            let _ = writeln!(out, "    if ({}) return {index}; /* -> {} */", w.key(&edge.observation)?, edge.state);
        }
        out.push_str("    (void)obs; (void)err;\n    return -1;\n}\n\n");
    }
    // The step function.
    out.push_str("/* Follows the edge the observation selects and says what to play. */\n");
    out.push_str("psg_output psg_step(psg_controller *ctl, const psg_observation *obs) {\n");
    out.push_str("    psg_output out;\n    int err = 0, edge, next = -1;\n    memset(&out, 0, sizeof out);\n");
    out.push_str("    if (!psg_valid(obs)) { out.status = PSG_INVALID_OBSERVATION; return out; }\n");
    out.push_str("    switch (ctl->state) {\n");
    let targets = |from: Option<usize>| -> String {
        plan.edges(from).iter().map(|edge| edge.state.to_string()).collect::<Vec<_>>().join(", ")
    };
    for from in std::iter::once(None).chain((0..plan.controller.states.len()).map(Some)) {
        let (label, name) = match from {
            None => ("-1".to_string(), "initial".to_string()),
            Some(s) => (s.to_string(), format!("state{s}")),
        };
        let list = targets(from);
        let _ = writeln!(out, "    case {label}: {{");
        if list.is_empty() {
            let _ = writeln!(out, "        edge = psg_edges_{name}(obs, &err); (void)edge;");
        } else {
            let _ = writeln!(out, "        static const int targets[] = {{ {list} }};");
            let _ = writeln!(out, "        edge = psg_edges_{name}(obs, &err);");
            out.push_str("        if (edge >= 0) next = targets[edge];\n");
        }
        out.push_str("        break;\n    }\n");
    }
    out.push_str("    default: break;\n    }\n");
    out.push_str("    if (err) { out.status = PSG_OVERFLOW; return out; }\n");
    out.push_str("    if (next < 0) { out.status = PSG_UNEXPECTED_OBSERVATION; return out; }\n");
    out.push_str("    ctl->state = next;\n    out.status = PSG_OK;\n    switch (next) {\n");
    for (index, letter) in plan.letters.iter().enumerate() {
        if let Some(values) = letter {
            let _ = write!(out, "    case {index}: out.is_move = true;");
            for (var, value) in values {
                if let Sort::Enum(id) = plan.sort(*var) {
                    let _ = write!(out, " out.{} = {};", w.var(*var), w.enum_value(id, *value));
                }
            }
            out.push_str(" break;\n");
        }
    }
    out.push_str("    default: out.is_move = false; break;\n    }\n    return out;\n}\n");
    out.push_str(&driver(&w)?);
    Ok(out)
}

/// A Rust string as a C string literal (messages hold model names and ASCII only).
fn literal(text: &str) -> String {
    format!("\"{}\"", text.replace('\\', "\\\\").replace('"', "\\\""))
}

/// The optional driver: observations from stdin, one step per line, in the grammar of
/// docs/codegen.md; every message comes from `DriverMessages` and `Plan::field_error`.
fn driver(w: &Writer) -> Result<String, CodegenError> {
    let plan = w.plan;
    let game = plan.game;
    let count = plan.fields.len();
    let mut out = String::new();
    let _ = write!(
        out,
        r#"
#ifdef PSG_CONTROLLER_MAIN
#define PSG_MAX_LINE {max}
#define PSG_FIELDS {count}

/* One field of a line: its bytes, not NUL-terminated (a NUL byte is a byte like any
   other, so it makes the field unreadable instead of ending the line). */
typedef struct {{ const char *text; size_t len; }} psg_field;

static char psg_line[PSG_MAX_LINE];
static bool psg_failed = false;

static bool psg_is(psg_field field, const char *word) {{
    size_t len = strlen(word);
    return field.len == len && memcmp(field.text, word, len) == 0;
}}

static void psg_answer(const char *text) {{
    fputs(text, stdout);
    fputc('\n', stdout);
    fflush(stdout);
}}

static void psg_fail(const char *text) {{
    psg_failed = true;
    psg_answer(text);
}}

/* Reads one line into psg_line: its length, -1 at the end of the input, -2 when it has
   more than PSG_MAX_LINE bytes before its newline (the rest is skipped), -3 when
   reading fails. */
static long psg_read_line(void) {{
    size_t len = 0;
    bool any = false, too_long = false;
    int c;
    while ((c = getchar()) != EOF) {{
        any = true;
        if (c == '\n') break;
        if (len < PSG_MAX_LINE) psg_line[len++] = (char)c;
        else too_long = true;
    }}
    if (ferror(stdin)) return -3;
    if (!any) return -1;
    if (too_long) return -2;
    return (long)len;
}}

/* Adds a decimal digit to *value; false when it leaves 63 bits. */
static inline bool psg_digit(int64_t *value, char digit) {{
    return !__builtin_mul_overflow(*value, 10, value) && !__builtin_add_overflow(*value, digit - '0', value);
}}

/* Reads -?D+, -?D+.D+ or -?D+/D+ exactly: 0 when read, 1 when not of that syntax, 2 when
   the numerator or denominator as written leaves 64 bits, 3 for a zero denominator. */
static inline int psg_parse_number(psg_field field, psg_rational *out) {{
    const char *p = field.text, *end = field.text + field.len;
    int64_t num = 0, den = 1;
    bool negative = false, fits = true, digits = false;
    if (p < end && *p == '-') {{ negative = true; p++; }}
    for (; p < end && *p >= '0' && *p <= '9'; p++) {{ fits = fits && psg_digit(&num, *p); digits = true; }}
    if (!digits) return 1;
    if (p < end && *p == '.') {{
        digits = false;
        for (p++; p < end && *p >= '0' && *p <= '9'; p++) {{
            fits = fits && psg_digit(&num, *p) && !__builtin_mul_overflow(den, 10, &den);
            digits = true;
        }}
        if (!digits) return 1;
    }} else if (p < end && *p == '/') {{
        den = 0;
        digits = false;
        for (p++; p < end && *p >= '0' && *p <= '9'; p++) {{ fits = fits && psg_digit(&den, *p); digits = true; }}
        if (!digits) return 1;
    }}
    if (p != end) return 1;
    if (!fits) return 2;
    if (den == 0) return 3;
    out->num = negative ? -num : num;
    out->den = den;
    return 0;
}}

int main(void) {{
    psg_controller ctl;
    psg_reset(&ctl);
    for (;;) {{
        psg_field f[PSG_FIELDS];
        size_t found = 0, i = 0;
        long len = psg_read_line();
        psg_observation obs;
        int r = 0;
        if (len == -1) break;
        if (len == -3) {{ fputs("error reading standard input\n", stderr); return 2; }}
        if (len == -2) {{ psg_fail({too_long}); continue; }}
        if (len > 0 && psg_line[len - 1] == '\r') len--;
        while (i < (size_t)len) {{
            size_t start;
            while (i < (size_t)len && (psg_line[i] == ' ' || psg_line[i] == '\t')) i++;
            if (i == (size_t)len) break;
            start = i;
            while (i < (size_t)len && psg_line[i] != ' ' && psg_line[i] != '\t') i++;
            if (found < PSG_FIELDS) {{ f[found].text = psg_line + start; f[found].len = i - start; }}
            found++;
        }}
        if (found == 0) continue;
        if (found == 1 && psg_is(f[0], "reset")) {{ psg_reset(&ctl); psg_answer("reset"); continue; }}
        if (found != PSG_FIELDS) {{
            char message[96];
            snprintf(message, sizeof message, "error expected %d fields, found %lu", PSG_FIELDS, (unsigned long)found);
            psg_fail(message);
            continue;
        }}
        memset(&obs, 0, sizeof obs);
        (void)r;
"#,
        max = super::MAX_LINE,
        too_long = literal(&DriverMessages::too_long()),
    );
    // Each field: a syntax error names it; a number also has its size and zero errors.
    let fail = |position: usize, error: FieldError| {
        format!("psg_fail({}); continue;", literal(&plan.field_error(position, error)))
    };
    let parse = |out: &mut String, position: usize, var: crate::ir::VarId, target: &str| {
        let token = format!("f[{position}]");
        match plan.sort(var) {
            Sort::Bool => {
                let _ = writeln!(
                    out,
                    "        if (psg_is({token}, \"true\")) {target} = true;\n        else if (psg_is({token}, \"false\")) {target} = false;\n        else {{ {} }}",
                    fail(position, FieldError::Syntax)
                );
            }
            Sort::Int | Sort::Real => {
                let _ = writeln!(
                    out,
                    "        r = psg_parse_number({token}, &{target});\n        if (r == 1) {{ {} }}\n        if (r == 2) {{ {} }}\n        if (r == 3) {{ {} }}",
                    fail(position, FieldError::Syntax),
                    fail(position, FieldError::TooLarge),
                    fail(position, FieldError::ZeroDenominator)
                );
            }
            Sort::Enum(id) => {
                let ty = &game.enums[id.0];
                out.push_str("        ");
                for (value, constant) in ty.values.iter().zip(&w.ids.values[id.0]) {
                    let _ = write!(out, "if (psg_is({token}, \"{value}\")) {target} = {constant};\n        else ");
                }
                let _ = writeln!(out, "{{ {} }}", fail(position, FieldError::Syntax));
            }
        }
    };
    for (position, field) in plan.fields.iter().enumerate() {
        let token = format!("f[{position}]");
        match field {
            Field::Input { var, visibility: Visibility::Always } | Field::Output { var } => {
                parse(&mut out, position, *var, &format!("obs.{}", w.var(*var)));
            }
            Field::Input { var, visibility: Visibility::Conditional } => {
                let name = w.var(*var);
                let _ = writeln!(out, "        obs.{name}.visible = !psg_is({token}, \"-\");");
                let _ = writeln!(out, "        if (obs.{name}.visible) {{");
                let mut inner = String::new();
                parse(&mut inner, position, *var, &format!("obs.{name}.value"));
                for line in inner.lines() {
                    let _ = writeln!(out, "    {line}");
                }
                out.push_str("        }\n");
            }
            Field::Sensor { index } => {
                let name = &w.ids.sensors[*index];
                let _ = writeln!(
                    out,
                    "        if (psg_is({token}, \"-\")) obs.{name} = PSG_NOT_REPORTING;\n        \
                     else if (psg_is({token}, \"true\")) obs.{name} = PSG_READS_TRUE;\n        \
                     else if (psg_is({token}, \"false\")) obs.{name} = PSG_READS_FALSE;\n        else {{ {} }}",
                    fail(position, FieldError::Syntax)
                );
            }
            Field::Turn => {
                let _ = writeln!(
                    out,
                    "        if (psg_is({token}, \"system\")) obs.turn = PSG_SYSTEM;\n        \
                     else if (psg_is({token}, \"environment\")) obs.turn = PSG_ENVIRONMENT;\n        else {{ {} }}",
                    fail(position, FieldError::Syntax)
                );
            }
        }
    }
    let _ = write!(
        out,
        "        {{\n            char answer[64];\n            psg_output o = psg_step(&ctl, &obs);\n            \
         if (o.status == PSG_UNEXPECTED_OBSERVATION) {{ psg_fail({}); continue; }}\n            \
         if (o.status == PSG_INVALID_OBSERVATION) {{ psg_fail({}); continue; }}\n            \
         if (o.status != PSG_OK) {{ psg_fail({}); continue; }}\n            \
         if (!o.is_move) {{ snprintf(answer, sizeof answer, \"%d wait\", ctl.state); psg_answer(answer); continue; }}\n",
        literal(DriverMessages::UNEXPECTED),
        literal(DriverMessages::INVALID),
        literal(DriverMessages::OVERFLOW)
    );
    let outputs: Vec<crate::ir::VarId> = game.outputs().collect();
    let mut names = Vec::new();
    for var in &outputs {
        let Sort::Enum(id) = plan.sort(*var) else { continue };
        let ty = &game.enums[id.0];
        let cases: Vec<String> = ty.values.iter().map(|value| format!("\"{value}\"")).collect();
        let _ =
            writeln!(out, "            static const char *const names_{}[] = {{ {} }};", w.var(*var), cases.join(", "));
        // An integer output's names are indexed from its lowest value.
        let offset = if ty.first_integer.is_some() { format!(" - {}", w.enum_value(id, 0)) } else { String::new() };
        names.push(format!("names_{}[o.{}{offset}]", w.var(*var), w.var(*var)));
    }
    // The letter's names are model names, so the answer's length is known here.
    let longest: usize = outputs
        .iter()
        .filter_map(|var| match plan.sort(*var) {
            Sort::Enum(id) => game.enums[id.0].values.iter().map(String::len).max(),
            _ => None,
        })
        .map(|len| len + 1)
        .sum::<usize>()
        + 32;
    let _ = writeln!(out, "            {{\n                char letter[{longest}];");
    if names.len() == 1 {
        let _ = writeln!(out, "                snprintf(letter, sizeof letter, \"%d %s\", ctl.state, {});", names[0]);
    } else {
        let format: Vec<&str> = names.iter().map(|_| "%s").collect();
        let _ = writeln!(
            out,
            "                snprintf(letter, sizeof letter, \"%d ({})\", ctl.state, {});",
            format.join(","),
            names.join(", ")
        );
    }
    out.push_str("                psg_answer(letter);\n            }\n            (void)answer;\n        }\n    }\n");
    out.push_str("    return psg_failed ? 1 : 0;\n}\n#endif\n");
    Ok(out)
}
