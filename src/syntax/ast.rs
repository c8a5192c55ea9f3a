//! The spanned syntax tree of a `.psg` file, exactly as written (parentheses kept, no
//! names resolved). The checker reads it; the formatter prints it back.

use super::Span;

/// A name as written, with where it was written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// A parsed file: its declarations in source order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Model {
    pub items: Vec<Item>,
}

/// One declaration with its full span.
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    pub kind: ItemKind,
    pub span: Span,
}

/// The declarations of the language (see docs/language.md).
#[derive(Debug, Clone, PartialEq)]
pub enum ItemKind {
    /// `game NAME`
    Game { name: Ident },
    /// `enum NAME { a, b, c }`
    Enum { name: Ident, values: Vec<Ident> },
    /// `const NAME = EXPR`
    Const { name: Ident, value: Expr },
    /// `input NAME: TYPE`
    Input { name: Ident, ty: TypeExpr },
    /// `output NAME: TYPE`
    Output { name: Ident, ty: TypeExpr },
    /// `observe NAME always | never | when FORMULA`
    Observe { var: Ident, observation: Observation },
    /// `sensor NAME: FORMULA [when FORMULA]`
    Sensor { name: Ident, predicate: Expr, condition: Option<Expr> },
    /// `define NAME = FORMULA`
    Define { name: Ident, body: Expr },
    /// `init FORMULA`
    Init { formula: Expr },
    /// `system { allow FORMULA when FORMULA ... }`
    System { clauses: Vec<AllowClause> },
    /// `environment { when G: F ... }` or `environment FORMULA`
    Environment { body: EnvironmentBody },
    /// `always not FORMULA`
    Spec { formula: Expr },
}

impl ItemKind {
    /// The keyword(s) that start this declaration, for messages.
    pub fn keyword(&self) -> &'static str {
        match self {
            ItemKind::Game { .. } => "game",
            ItemKind::Enum { .. } => "enum",
            ItemKind::Const { .. } => "const",
            ItemKind::Input { .. } => "input",
            ItemKind::Output { .. } => "output",
            ItemKind::Observe { .. } => "observe",
            ItemKind::Sensor { .. } => "sensor",
            ItemKind::Define { .. } => "define",
            ItemKind::Init { .. } => "init",
            ItemKind::System { .. } => "system",
            ItemKind::Environment { .. } => "environment",
            ItemKind::Spec { .. } => "always not",
        }
    }
}

/// A type as written after `:`.
#[derive(Debug, Clone, PartialEq)]
pub enum TypeExpr {
    Real(Span),
    Int(Span),
    Bool(Span),
    /// `int[LO..HI]`
    Range {
        lo: Expr,
        hi: Expr,
        span: Span,
    },
    /// An enum's name.
    Named(Ident),
}

impl TypeExpr {
    pub fn span(&self) -> Span {
        match self {
            TypeExpr::Real(span) | TypeExpr::Int(span) | TypeExpr::Bool(span) => *span,
            TypeExpr::Range { span, .. } => *span,
            TypeExpr::Named(ident) => ident.span,
        }
    }
}

/// When an input is visible.
#[derive(Debug, Clone, PartialEq)]
pub enum Observation {
    Always(Span),
    Never(Span),
    When(Expr),
}

/// `allow FORMULA when GUARD` in the `system` block.
#[derive(Debug, Clone, PartialEq)]
pub struct AllowClause {
    pub choice: Expr,
    pub guard: Expr,
    pub span: Span,
}

/// The two forms of the `environment` declaration.
#[derive(Debug, Clone, PartialEq)]
pub enum EnvironmentBody {
    /// Guarded branches, with the frame rule.
    Branches(Vec<Branch>),
    /// One transition formula, taken as written.
    Formula(Expr),
}

/// `when GUARD: UPDATE` in the `environment` block.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    pub guard: Expr,
    pub update: Expr,
    pub span: Span,
}

/// An expression: formulas and terms share one syntax; the checker tells them apart.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

/// Which player a `system`/`environment` value in `turn == ...` names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlayerName {
    System,
    Environment,
}

/// Unary operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnaryOp {
    /// `!`
    Not,
    /// `-`
    Neg,
}

/// Binary operators, loosest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinaryOp {
    Iff,
    Implies,
    Or,
    And,
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    Add,
    Sub,
    Mul,
    Div,
}

impl BinaryOp {
    pub fn symbol(self) -> &'static str {
        match self {
            BinaryOp::Iff => "<=>",
            BinaryOp::Implies => "=>",
            BinaryOp::Or => "||",
            BinaryOp::And => "&&",
            BinaryOp::Eq => "==",
            BinaryOp::Ne => "!=",
            BinaryOp::Lt => "<",
            BinaryOp::Le => "<=",
            BinaryOp::Gt => ">",
            BinaryOp::Ge => ">=",
            BinaryOp::Add => "+",
            BinaryOp::Sub => "-",
            BinaryOp::Mul => "*",
            BinaryOp::Div => "/",
        }
    }

    pub fn is_comparison(self) -> bool {
        matches!(self, BinaryOp::Eq | BinaryOp::Ne | BinaryOp::Lt | BinaryOp::Le | BinaryOp::Gt | BinaryOp::Ge)
    }
}

/// The shapes of expressions.
#[derive(Debug, Clone, PartialEq)]
pub enum ExprKind {
    /// A decimal literal, as written (`1.5`).
    Number(String),
    /// `true` / `false`
    Bool(bool),
    /// A name, optionally primed (`x`, `x'`).
    Name {
        name: Ident,
        primed: bool,
    },
    /// `Enum.value`
    Qualified {
        ty: Ident,
        value: Ident,
    },
    /// `turn`
    Turn,
    /// `system` / `environment` as the value of `turn`.
    Player(PlayerName),
    Unary {
        op: UnaryOp,
        operand: Box<Expr>,
    },
    Binary {
        op: BinaryOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
    /// `if C then A else B`
    Ite {
        cond: Box<Expr>,
        then: Box<Expr>,
        els: Box<Expr>,
    },
    /// `( E )`, kept so that `psg fmt` prints what the user wrote.
    Paren(Box<Expr>),
}

impl Expr {
    /// The expression without any enclosing parentheses.
    pub fn strip_parens(&self) -> &Expr {
        match &self.kind {
            ExprKind::Paren(inner) => inner.strip_parens(),
            _ => self,
        }
    }
}
