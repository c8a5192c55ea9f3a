//! The controller as C (C99 with GCC/Clang's `__int128` and overflow builtins): one
//! file with the observation struct, `psg_reset`, `psg_step` and, under
//! `PSG_CONTROLLER_MAIN`, a driver that reads observations line by line from stdin.

use std::fmt::Write;

use crate::ir::{EnumTerm, Formula, Player, Sort, Term, Time};

use super::names::{Identifiers, Namespace};
use super::{small_rational, CodegenError, Field, Language, Plan, Visibility};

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
/// (a leading underscore), or possibly a macro.
fn unsafe_member(name: &str) -> bool {
    KEYWORDS.contains(&name)
        || LOWERCASE_MACROS.contains(&name)
        || name.starts_with('_')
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
    ids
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
                    let (lo, hi) = (
                        small_rational(&crate::ir::Rational::from_integer(lo.clone()))?.0,
                        small_rational(&crate::ir::Rational::from_integer(hi.clone()))?.0,
                    );
                    format!("psg_valid_number({access}, true, true, {lo}LL, {hi}LL)")
                }
                None => format!("psg_valid_number({access}, true, false, 0, 0)"),
            }),
            Sort::Enum(id) => {
                Some(format!("((int){access} >= 0 && (int){access} < {})", game.enums[id.0].values.len()))
            }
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
    out.push_str(" * `-` for not visible / not reporting) and prints `STATE LETTER` or `STATE wait`.\n */\n\n");
    out.push_str(RUNTIME);
    out.push('\n');
    for (ty, names) in w.ids.enums.iter().zip(&w.ids.values) {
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

/// The optional driver: observations from stdin, one step per line.
fn driver(w: &Writer) -> Result<String, CodegenError> {
    let plan = w.plan;
    let game = plan.game;
    let mut out = String::new();
    out.push_str(
        r#"
#ifdef PSG_CONTROLLER_MAIN
/* Reads `3`, `-1.5` or `7/3` exactly. */
static inline bool psg_parse_number(const char *text, psg_rational *out) {
    int64_t num = 0, den = 1;
    int sign = 1;
    const char *p = text;
    bool digits = false;
    if (*p == '-') { sign = -1; p++; }
    for (; *p >= '0' && *p <= '9'; p++) {
        if (__builtin_mul_overflow(num, 10, &num) || __builtin_add_overflow(num, *p - '0', &num)) return false;
        digits = true;
    }
    if (*p == '.') {
        for (p++; *p >= '0' && *p <= '9'; p++) {
            if (__builtin_mul_overflow(num, 10, &num) || __builtin_add_overflow(num, *p - '0', &num)
                || __builtin_mul_overflow(den, 10, &den)) return false;
            digits = true;
        }
    } else if (*p == '/') {
        den = 0;
        for (p++; *p >= '0' && *p <= '9'; p++) {
            if (__builtin_mul_overflow(den, 10, &den) || __builtin_add_overflow(den, *p - '0', &den)) return false;
        }
    }
    if (!digits || *p != '\0') return false;
    out->num = sign * num;
    out->den = den;
    return true;
}

static inline bool psg_parse_bool(const char *text, bool *out) {
    if (strcmp(text, "true") == 0) { *out = true; return true; }
    if (strcmp(text, "false") == 0) { *out = false; return true; }
    return false;
}

int main(void) {
    char line[4096];
    psg_controller ctl;
    psg_reset(&ctl);
    while (fgets(line, sizeof line, stdin)) {
        psg_observation obs;
        char *token;
        bool ok = true;
        memset(&obs, 0, sizeof obs);
        line[strcspn(line, "\r\n")] = '\0';
        if (line[0] == '\0') continue;
        if (strcmp(line, "reset") == 0) { psg_reset(&ctl); printf("reset\n"); continue; }
"#,
    );
    let mut first = true;
    let mut next_token = |out: &mut String| {
        let call = if first { "strtok(line, \" \")" } else { "strtok(NULL, \" \")" };
        first = false;
        let _ = writeln!(out, "        token = {call};\n        if (!token) ok = false;");
    };
    let parse = |out: &mut String, var: crate::ir::VarId, target: &str| match plan.sort(var) {
        Sort::Bool => {
            let _ = writeln!(out, "        if (ok && !psg_parse_bool(token, &{target})) ok = false;");
        }
        Sort::Int | Sort::Real => {
            let _ = writeln!(out, "        if (ok && !psg_parse_number(token, &{target})) ok = false;");
        }
        Sort::Enum(id) => {
            let ty = &game.enums[id.0];
            out.push_str("        if (ok) {\n            ");
            for (value, constant) in ty.values.iter().zip(&w.ids.values[id.0]) {
                let _ = write!(out, "if (strcmp(token, \"{value}\") == 0) {target} = {constant};\n            else ");
            }
            out.push_str("ok = false;\n        }\n");
        }
    };
    for field in &plan.fields {
        next_token(&mut out);
        match field {
            Field::Input { var, visibility: Visibility::Always } | Field::Output { var } => {
                parse(&mut out, *var, &format!("obs.{}", w.var(*var)));
            }
            Field::Input { var, visibility: Visibility::Conditional } => {
                let name = w.var(*var);
                let _ = writeln!(out, "        if (ok && strcmp(token, \"-\") == 0) obs.{name}.visible = false;");
                let _ = writeln!(out, "        else if (ok) {{\n        obs.{name}.visible = true;");
                parse(&mut out, *var, &format!("obs.{name}.value"));
                out.push_str("        }\n");
            }
            Field::Sensor { index } => {
                let name = w.ids.sensors[*index].clone();
                let _ = writeln!(
                    out,
                    "        if (ok) {{\n            if (strcmp(token, \"-\") == 0) obs.{name} = PSG_NOT_REPORTING;\n            \
                     else if (strcmp(token, \"true\") == 0) obs.{name} = PSG_READS_TRUE;\n            \
                     else if (strcmp(token, \"false\") == 0) obs.{name} = PSG_READS_FALSE;\n            else ok = false;\n        }}"
                );
            }
            Field::Turn => {
                out.push_str(
                    "        if (ok) {\n            if (strcmp(token, \"system\") == 0) obs.turn = PSG_SYSTEM;\n            \
                     else if (strcmp(token, \"environment\") == 0) obs.turn = PSG_ENVIRONMENT;\n            else ok = false;\n        }\n",
                );
            }
        }
    }
    out.push_str("        if (!ok) { printf(\"error unreadable observation\\n\"); continue; }\n");
    out.push_str("        {\n            psg_output o = psg_step(&ctl, &obs);\n");
    out.push_str("            if (o.status != PSG_OK) { printf(\"error %d\\n\", (int)o.status); continue; }\n");
    out.push_str("            if (!o.is_move) { printf(\"%d wait\\n\", ctl.state); continue; }\n");
    let outputs: Vec<crate::ir::VarId> = game.outputs().collect();
    let mut names = Vec::new();
    for var in &outputs {
        let Sort::Enum(id) = plan.sort(*var) else { continue };
        let ty = &game.enums[id.0];
        let cases: Vec<String> = ty.values.iter().map(|value| format!("\"{value}\"")).collect();
        let _ =
            writeln!(out, "            static const char *const names_{}[] = {{ {} }};", w.var(*var), cases.join(", "));
        names.push(format!("names_{}[o.{}]", w.var(*var), w.var(*var)));
    }
    if names.len() == 1 {
        let _ = writeln!(out, "            printf(\"%d %s\\n\", ctl.state, {});", names[0]);
    } else {
        let format: Vec<&str> = names.iter().map(|_| "%s").collect();
        let _ = writeln!(out, "            printf(\"%d ({})\\n\", ctl.state, {});", format.join(","), names.join(", "));
    }
    out.push_str("        }\n    }\n    return 0;\n}\n#endif\n");
    Ok(out)
}
