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

impl Model {
    /// Every noisy sensor, `observe x within δ`, one per listed input, in the order of
    /// the lines: the line, the input and the bound.
    pub fn noisy_sensors(&self) -> impl Iterator<Item = (&Item, &Ident, &Expr)> {
        self.items.iter().flat_map(|item| {
            let (vars, delta): (&[Ident], _) = match &item.kind {
                ItemKind::Observe { vars, observation: Observation::Within(delta) } => (vars, Some(delta)),
                _ => (&[], None),
            };
            vars.iter().filter_map(move |var| delta.map(|delta| (item, var, delta)))
        })
    }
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
    /// `observe NAME, ... always | never | when FORMULA`: one sensor line for each
    /// input listed (at least one), all with the same observation.
    Observe { vars: Vec<Ident>, observation: Observation },
    /// `sensor NAME: FORMULA [when FORMULA]`
    Sensor { name: Ident, predicate: Expr, condition: Option<Expr> },
    /// `hint FORMULA`: predicates for abstraction refinement to start with
    Hint { formula: Expr },
    /// `define NAME = FORMULA`
    Define { name: Ident, body: Expr },
    /// `init FORMULA`
    Init { formula: Expr },
    /// `system { allow FORMULA when FORMULA ... when FORMULA: UPDATE ... }`: the
    /// `allow` clauses and the updates of the system's move, each in source order (the
    /// formatter interleaves them again by position).
    System { clauses: Vec<AllowClause>, updates: Vec<Branch> },
    /// `environment { when G: F ... }` or `environment FORMULA`
    Environment { body: EnvironmentBody },
    /// `always not FORMULA`
    Spec { formula: Expr },
    /// `eventually FORMULA`, `always eventually FORMULA` or `eventually always FORMULA`:
    /// the objective beyond safety (at most one per model, the checker says)
    Goal { kind: GoalKind, formula: Expr },
    /// `always not eventually`, `always eventually always` or `eventually always
    /// eventually` before a formula: combinations psg does not support, kept so that the
    /// checker can say what is supported (and the formatter print them back).
    UnsupportedTemporal { operators: &'static str, span: Span, formula: Expr },
}

/// Which temporal objective a goal declaration states (docs/semantics.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalKind {
    /// `eventually φ`: reach φ once.
    Reach,
    /// `always eventually φ`: visit φ infinitely often (recurrence, Büchi).
    Buchi,
    /// `eventually always φ`: from some point on, stay in φ forever (persistence, co-Büchi).
    CoBuchi,
}

impl GoalKind {
    /// The keywords that start the declaration.
    pub fn keyword(self) -> &'static str {
        match self {
            GoalKind::Reach => "eventually",
            GoalKind::Buchi => "always eventually",
            GoalKind::CoBuchi => "eventually always",
        }
    }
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
            ItemKind::Hint { .. } => "hint",
            ItemKind::Define { .. } => "define",
            ItemKind::Init { .. } => "init",
            ItemKind::System { .. } => "system",
            ItemKind::Environment { .. } => "environment",
            ItemKind::Spec { .. } => "always not",
            ItemKind::Goal { kind, .. } => kind.keyword(),
            ItemKind::UnsupportedTemporal { operators, .. } => operators,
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
    /// `real[LO..HI]`: a real with inclusive bounds.
    RealRange {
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
            TypeExpr::Range { span, .. } | TypeExpr::RealRange { span, .. } => *span,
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
    /// `within DELTA`: a noisy numeric sensor; the system sees a reading, an input
    /// named `NAME_reading`, within `DELTA` (a constant) of the value.
    Within(Expr),
}

/// `allow FORMULA when GUARD` in the `system` block.
#[derive(Debug, Clone, PartialEq)]
pub struct AllowClause {
    pub choice: Expr,
    pub guard: Expr,
    pub span: Span,
}

/// One clause of the `system` block, as the grammar meets it.
#[derive(Debug, Clone, PartialEq)]
pub enum SystemPart {
    Allow(AllowClause),
    Update(Branch),
}

/// The two forms of the `environment` declaration.
#[derive(Debug, Clone, PartialEq)]
pub enum EnvironmentBody {
    /// Guarded branches, with the frame rule.
    Branches(Vec<Branch>),
    /// One transition formula, taken as written.
    Formula(Expr),
}

/// `when GUARD: UPDATE` in the `environment` block, and in the `system` block (a
/// deterministic update of the system's move, see docs/semantics.md).
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    pub guard: Expr,
    pub update: Expr,
    pub span: Span,
}

/// An expression: formulas and terms share one syntax; the checker tells them apart.
///
/// Dropping one is iterative (see the `Drop` impl), so a left-deep chain of 10⁵
/// operands is freed without recursion.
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
    /// `%`: the remainder of an integer by a positive integer constant.
    Mod,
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
            BinaryOp::Mod => "%",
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
    /// `abs(t)`, `min(a, b, ...)`, `max(a, b, ...)`: a built-in function applied to
    /// its arguments (the checker knows the functions; any name parses).
    Call {
        function: Ident,
        args: Vec<Expr>,
    },
    /// `free x`: a conjunct of an environment branch that lets the input `x` take any
    /// next value (the frame rule does not keep it).
    Free {
        var: Ident,
    },
}

/// How deeply an expression may nest (see [`Expr::too_deep`]): deeper input is
/// refused by the parser with E0006, so that the recursive stages after it (checker,
/// formatter, IR printer, evaluator, SMT encoder) stay well inside the stack.
pub const MAX_NESTING: usize = 256;

impl BinaryOp {
    /// Operators whose left-deep chains (`a && b && c`, `a - b + c`) every stage
    /// walks iteratively, so that a chain counts as one level of nesting however long
    /// it is. The others (`=>`, `<=>`, comparisons) nest: each adds a level.
    pub fn chain_level(self) -> Option<u8> {
        match self {
            BinaryOp::And => Some(0),
            BinaryOp::Or => Some(1),
            BinaryOp::Add | BinaryOp::Sub => Some(2),
            BinaryOp::Mul | BinaryOp::Div | BinaryOp::Mod => Some(3),
            _ => None,
        }
    }
}

impl Drop for Expr {
    /// Frees the tree with an explicit stack: the derived drop would recurse once per
    /// level, and a long chain is as deep as it is long.
    fn drop(&mut self) {
        let mut pending = Vec::new();
        take_children(&mut self.kind, &mut pending);
        while let Some(mut expr) = pending.pop() {
            take_children(&mut expr.kind, &mut pending);
            // `expr` now has no children, so dropping it here does not recurse.
        }
    }
}

/// Moves the boxed children of `kind` onto `out`, leaving a leaf behind.
fn take_children(kind: &mut ExprKind, out: &mut Vec<Expr>) {
    if matches!(
        kind,
        ExprKind::Number(_)
            | ExprKind::Bool(_)
            | ExprKind::Name { .. }
            | ExprKind::Qualified { .. }
            | ExprKind::Turn
            | ExprKind::Player(_)
            | ExprKind::Free { .. }
    ) {
        return;
    }
    match std::mem::replace(kind, ExprKind::Turn) {
        ExprKind::Unary { operand, .. } | ExprKind::Paren(operand) => out.push(*operand),
        ExprKind::Binary { lhs, rhs, .. } => {
            out.push(*lhs);
            out.push(*rhs);
        }
        ExprKind::Ite { cond, then, els } => {
            out.push(*cond);
            out.push(*then);
            out.push(*els);
        }
        ExprKind::Call { args, .. } => out.extend(args),
        _ => {}
    }
}

impl Expr {
    /// The first sub-expression (outermost first) that lies more than `limit` levels
    /// deep, counting a left-deep chain of one [`BinaryOp::chain_level`] as one level.
    /// Iterative, so it is safe on any tree the parser can build.
    pub fn too_deep(&self, limit: usize) -> Option<Span> {
        let mut pending = vec![(self, 0usize)];
        while let Some((expr, depth)) = pending.pop() {
            if depth > limit {
                return Some(expr.span);
            }
            match &expr.kind {
                ExprKind::Unary { operand: inner, .. } | ExprKind::Paren(inner) => pending.push((inner, depth + 1)),
                ExprKind::Binary { op, lhs, rhs } => {
                    let same_chain = match &lhs.kind {
                        ExprKind::Binary { op: inner, .. } => {
                            op.chain_level().is_some() && op.chain_level() == inner.chain_level()
                        }
                        _ => false,
                    };
                    pending.push((rhs, depth + 1));
                    pending.push((lhs, if same_chain { depth } else { depth + 1 }));
                }
                ExprKind::Ite { cond, then, els } => {
                    pending.push((els, depth + 1));
                    pending.push((then, depth + 1));
                    pending.push((cond, depth + 1));
                }
                ExprKind::Call { args, .. } => pending.extend(args.iter().rev().map(|arg| (arg, depth + 1))),
                _ => {}
            }
        }
        None
    }

    /// The operands and operators of the left-deep chain of one
    /// [`BinaryOp::chain_level`] rooted here: `a - b + c` gives `a` and
    /// `[(-, b), (+, c)]`. A node that is not such a chain is its own first operand.
    pub fn chain(&self) -> (&Expr, Vec<(BinaryOp, &Expr)>) {
        let mut rest = Vec::new();
        let mut current = self;
        let level = match &self.kind {
            ExprKind::Binary { op, .. } => op.chain_level(),
            _ => None,
        };
        while let ExprKind::Binary { op, lhs, rhs } = &current.kind {
            if level.is_none() || op.chain_level() != level {
                break;
            }
            rest.push((*op, rhs.as_ref()));
            current = lhs;
        }
        rest.reverse();
        (current, rest)
    }

    /// The expression without any enclosing parentheses.
    pub fn strip_parens(&self) -> &Expr {
        let mut expr = self;
        while let ExprKind::Paren(inner) = &expr.kind {
            expr = inner;
        }
        expr
    }
}

impl Item {
    /// Every expression written in this declaration, in source order.
    pub fn expressions(&self) -> Vec<&Expr> {
        match &self.kind {
            ItemKind::Game { .. } | ItemKind::Enum { .. } => Vec::new(),
            ItemKind::Const { value: expr, .. }
            | ItemKind::Define { body: expr, .. }
            | ItemKind::Init { formula: expr }
            | ItemKind::Spec { formula: expr }
            | ItemKind::Goal { formula: expr, .. }
            | ItemKind::UnsupportedTemporal { formula: expr, .. }
            | ItemKind::Hint { formula: expr }
            | ItemKind::Observe { observation: Observation::When(expr) | Observation::Within(expr), .. }
            | ItemKind::Environment { body: EnvironmentBody::Formula(expr) } => vec![expr],
            ItemKind::Observe { .. } => Vec::new(),
            ItemKind::Input { ty, .. } | ItemKind::Output { ty, .. } => match ty {
                TypeExpr::Range { lo, hi, .. } | TypeExpr::RealRange { lo, hi, .. } => vec![lo, hi],
                _ => Vec::new(),
            },
            ItemKind::Sensor { predicate, condition, .. } => std::iter::once(predicate).chain(condition).collect(),
            ItemKind::System { clauses, updates } => {
                let mut exprs: Vec<&Expr> = clauses.iter().flat_map(|clause| [&clause.choice, &clause.guard]).collect();
                exprs.extend(updates.iter().flat_map(|update| [&update.guard, &update.update]));
                exprs
            }
            ItemKind::Environment { body: EnvironmentBody::Branches(branches) } => {
                branches.iter().flat_map(|branch| [&branch.guard, &branch.update]).collect()
            }
        }
    }
}
