//! psg expressions as the importer builds them from prefix terms, and their printing
//! in psg's infix syntax with only the parentheses psg's precedence needs (loosest
//! first: `<=>`, `=>`, `||`, `&&`, `!`, comparisons, `+ -`, `* /`, unary `-`), so
//! that the imported model reads as if written by hand.

/// A comparison operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Comparison {
    Equal,
    NotEqual,
    Less,
    LessEqual,
    Greater,
    GreaterEqual,
}

impl Comparison {
    fn symbol(self) -> &'static str {
        match self {
            Comparison::Equal => "==",
            Comparison::NotEqual => "!=",
            Comparison::Less => "<",
            Comparison::LessEqual => "<=",
            Comparison::Greater => ">",
            Comparison::GreaterEqual => ">=",
        }
    }
}

/// A psg expression (formula or term).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Expr {
    Bool(bool),
    /// A numeral as psg writes it (`3`, `0.25`).
    Number(String),
    Var(String),
    Not(Box<Expr>),
    And(Vec<Expr>),
    Or(Vec<Expr>),
    Implies(Box<Expr>, Box<Expr>),
    Iff(Box<Expr>, Box<Expr>),
    Compare(Comparison, Box<Expr>, Box<Expr>),
    Add(Vec<Expr>),
    /// `a - b - c`: the first minus the others.
    Sub(Vec<Expr>),
    Neg(Box<Expr>),
    Mul(Vec<Expr>),
    Div(Box<Expr>, Box<Expr>),
    Ite(Box<Expr>, Box<Expr>, Box<Expr>),
    Abs(Box<Expr>),
}

/// Binding strength, loosest first; an operand printed where a tighter one is needed
/// gets parentheses.
const IFF: u8 = 0;
const IMPLIES: u8 = 1;
const OR: u8 = 2;
const AND: u8 = 3;
const NOT: u8 = 4;
const COMPARE: u8 = 5;
const ADD: u8 = 6;
const MUL: u8 = 7;
const NEG: u8 = 8;
const ATOM: u8 = 9;

impl Expr {
    pub fn compare(op: Comparison, left: Expr, right: Expr) -> Expr {
        Expr::Compare(op, Box::new(left), Box::new(right))
    }

    pub fn negation(inner: Expr) -> Expr {
        Expr::Not(Box::new(inner))
    }

    /// A conjunction, flattened, with `true` conjuncts left out.
    pub fn and(parts: Vec<Expr>) -> Expr {
        let mut flat = Vec::new();
        for part in parts {
            match part {
                Expr::Bool(true) => {}
                Expr::And(inner) => flat.extend(inner),
                other => flat.push(other),
            }
        }
        match flat.len() {
            0 => Expr::Bool(true),
            1 => flat.pop().unwrap_or(Expr::Bool(true)),
            _ => Expr::And(flat),
        }
    }

    /// Whether the expression mentions no variable.
    pub fn is_constant(&self) -> bool {
        match self {
            Expr::Bool(_) | Expr::Number(_) => true,
            Expr::Var(_) => false,
            Expr::Not(a) | Expr::Neg(a) | Expr::Abs(a) => a.is_constant(),
            Expr::And(parts) | Expr::Or(parts) | Expr::Add(parts) | Expr::Sub(parts) | Expr::Mul(parts) => {
                parts.iter().all(Expr::is_constant)
            }
            Expr::Implies(a, b) | Expr::Iff(a, b) | Expr::Compare(_, a, b) | Expr::Div(a, b) => {
                a.is_constant() && b.is_constant()
            }
            Expr::Ite(c, a, b) => c.is_constant() && a.is_constant() && b.is_constant(),
        }
    }

    /// Whether the expression reads one of `names`. (Import nesting is bounded, I0012,
    /// so the recursion is too.)
    pub fn mentions(&self, names: &std::collections::BTreeSet<String>) -> bool {
        match self {
            Expr::Bool(_) | Expr::Number(_) => false,
            Expr::Var(name) => names.contains(name),
            Expr::Not(a) | Expr::Neg(a) | Expr::Abs(a) => a.mentions(names),
            Expr::And(parts) | Expr::Or(parts) | Expr::Add(parts) | Expr::Sub(parts) | Expr::Mul(parts) => {
                parts.iter().any(|part| part.mentions(names))
            }
            Expr::Implies(a, b) | Expr::Iff(a, b) | Expr::Compare(_, a, b) | Expr::Div(a, b) => {
                a.mentions(names) || b.mentions(names)
            }
            Expr::Ite(c, a, b) => c.mentions(names) || a.mentions(names) || b.mentions(names),
        }
    }

    /// The expression with each of `names` read in the next state (`x'`).
    pub fn primed(&self, names: &std::collections::BTreeSet<String>) -> Expr {
        let each = |parts: &[Expr]| parts.iter().map(|part| part.primed(names)).collect::<Vec<_>>();
        let one = |a: &Expr| Box::new(a.primed(names));
        match self {
            Expr::Bool(_) | Expr::Number(_) => self.clone(),
            Expr::Var(name) if names.contains(name) => Expr::Var(format!("{name}'")),
            Expr::Var(_) => self.clone(),
            Expr::Not(a) => Expr::Not(one(a)),
            Expr::Neg(a) => Expr::Neg(one(a)),
            Expr::Abs(a) => Expr::Abs(one(a)),
            Expr::And(parts) => Expr::And(each(parts)),
            Expr::Or(parts) => Expr::Or(each(parts)),
            Expr::Add(parts) => Expr::Add(each(parts)),
            Expr::Sub(parts) => Expr::Sub(each(parts)),
            Expr::Mul(parts) => Expr::Mul(each(parts)),
            Expr::Implies(a, b) => Expr::Implies(one(a), one(b)),
            Expr::Iff(a, b) => Expr::Iff(one(a), one(b)),
            Expr::Compare(op, a, b) => Expr::Compare(*op, one(a), one(b)),
            Expr::Div(a, b) => Expr::Div(one(a), one(b)),
            Expr::Ite(c, a, b) => Expr::Ite(one(c), one(a), one(b)),
        }
    }

    fn strength(&self) -> u8 {
        match self {
            Expr::Bool(_) | Expr::Number(_) | Expr::Var(_) | Expr::Ite(..) | Expr::Abs(_) => ATOM,
            Expr::Not(_) => NOT,
            Expr::And(_) => AND,
            Expr::Or(_) => OR,
            Expr::Implies(..) => IMPLIES,
            Expr::Iff(..) => IFF,
            Expr::Compare(..) => COMPARE,
            Expr::Add(_) | Expr::Sub(_) => ADD,
            Expr::Mul(_) | Expr::Div(..) => MUL,
            Expr::Neg(_) => NEG,
        }
    }

    /// The expression in psg syntax.
    pub fn to_psg(&self) -> String {
        let mut out = String::new();
        self.write(&mut out);
        out
    }

    fn operand(&self, needed: u8, out: &mut String) {
        if self.strength() < needed {
            out.push('(');
            self.write(out);
            out.push(')');
        } else {
            self.write(out);
        }
    }

    fn list(parts: &[Expr], separator: &str, first: u8, rest: u8, out: &mut String) {
        for (index, part) in parts.iter().enumerate() {
            if index > 0 {
                out.push_str(separator);
            }
            part.operand(if index == 0 { first } else { rest }, out);
        }
    }

    fn write(&self, out: &mut String) {
        match self {
            Expr::Bool(value) => out.push_str(if *value { "true" } else { "false" }),
            Expr::Number(text) | Expr::Var(text) => out.push_str(text),
            Expr::Not(inner) => {
                out.push('!');
                inner.operand(ATOM, out);
            }
            Expr::And(parts) => Expr::list(parts, " && ", AND, AND, out),
            Expr::Or(parts) => Expr::list(parts, " || ", OR, OR, out),
            Expr::Implies(a, b) => {
                a.operand(OR, out);
                out.push_str(" => ");
                b.operand(IMPLIES, out);
            }
            Expr::Iff(a, b) => {
                a.operand(IMPLIES, out);
                out.push_str(" <=> ");
                b.operand(IMPLIES, out);
            }
            Expr::Compare(op, a, b) => {
                a.operand(ADD, out);
                out.push(' ');
                out.push_str(op.symbol());
                out.push(' ');
                b.operand(ADD, out);
            }
            Expr::Add(parts) => Expr::list(parts, " + ", ADD, ADD, out),
            Expr::Sub(parts) => Expr::list(parts, " - ", ADD, MUL, out),
            Expr::Mul(parts) => Expr::list(parts, " * ", MUL, NEG, out),
            Expr::Div(a, b) => {
                a.operand(MUL, out);
                out.push_str(" / ");
                b.operand(NEG, out);
            }
            Expr::Neg(inner) => {
                out.push('-');
                inner.operand(ATOM, out);
            }
            Expr::Ite(c, a, b) => {
                out.push_str("(if ");
                c.write(out);
                out.push_str(" then ");
                a.write(out);
                out.push_str(" else ");
                b.write(out);
                out.push(')');
            }
            Expr::Abs(inner) => {
                out.push_str("abs(");
                inner.write(out);
                out.push(')');
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn var(name: &str) -> Expr {
        Expr::Var(name.to_string())
    }

    fn num(text: &str) -> Expr {
        Expr::Number(text.to_string())
    }

    #[test]
    fn operands_get_parentheses_only_where_precedence_needs_them() {
        let sum = Expr::Add(vec![var("x"), num("1")]);
        let difference = Expr::Sub(vec![var("a"), sum.clone()]);
        assert_eq!(difference.to_psg(), "a - (x + 1)");
        assert_eq!(Expr::Add(vec![var("a"), Expr::Sub(vec![var("b"), var("c")])]).to_psg(), "a + b - c");
        let below = Expr::compare(Comparison::Less, var("x"), num("0"));
        let above = Expr::compare(Comparison::Greater, var("x"), num("2"));
        let either = Expr::Or(vec![below.clone(), above]);
        assert_eq!(Expr::And(vec![either.clone(), var("b")]).to_psg(), "(x < 0 || x > 2) && b");
        assert_eq!(Expr::negation(either).to_psg(), "!(x < 0 || x > 2)");
        assert_eq!(Expr::negation(var("b")).to_psg(), "!b");
        assert_eq!(Expr::Neg(Box::new(sum.clone())).to_psg(), "-(x + 1)");
        assert_eq!(Expr::Mul(vec![num("2"), sum]).to_psg(), "2 * (x + 1)");
        let iff = Expr::Iff(Box::new(var("b")), Box::new(below));
        assert_eq!(Expr::And(vec![iff, var("c")]).to_psg(), "(b <=> x < 0) && c");
        let implies =
            Expr::Implies(Box::new(Expr::Implies(Box::new(var("a")), Box::new(var("b")))), Box::new(var("c")));
        assert_eq!(implies.to_psg(), "(a => b) => c");
        let ite = Expr::Ite(Box::new(var("b")), Box::new(var("x")), Box::new(num("0")));
        assert_eq!(Expr::Add(vec![ite, num("1")]).to_psg(), "(if b then x else 0) + 1");
    }

    #[test]
    fn conjunctions_flatten_and_drop_true() {
        let conjunction = Expr::and(vec![Expr::Bool(true), Expr::And(vec![var("a"), var("b")]), var("c")]);
        assert_eq!(conjunction.to_psg(), "a && b && c");
        assert_eq!(Expr::and(vec![Expr::Bool(true)]), Expr::Bool(true));
        assert!(Expr::Mul(vec![num("2"), num("3")]).is_constant());
        assert!(!Expr::Mul(vec![num("2"), var("x")]).is_constant());
    }
}
