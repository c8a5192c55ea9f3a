//! The typed first-order IR of a game: variables with sorts, the alphabet Σ, the
//! initial condition, the two transition relations (the system's: a letter and the
//! deterministic updates it makes), the sensor model and the unsafe
//! states. The checker produces it; the engine consumes it. It does not know the
//! solver, and it prints itself as valid psg syntax (see [`print`]).

pub mod eval;
pub mod linear;
pub mod measure;
mod print;
pub mod rational;
pub mod rewrite;

pub use print::{print_game, FormulaDisplay, TermDisplay};
pub use rational::Rational;

/// An index into [`Game::variables`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct VarId(pub usize);

/// An index into [`Game::enums`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct EnumId(pub usize);

/// Which copy of a variable a term reads: the current state or the next one (`x'`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Time {
    Current,
    Next,
}

/// The sort of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Sort {
    Bool,
    Int,
    Real,
    Enum(EnumId),
}

/// The two players. The system is the paper's player 1 (t = 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Player {
    System,
    Environment,
}

/// Who writes a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// Written by the environment (the paper's X_I).
    Input,
    /// Written by the system (the paper's X_O).
    Output,
}

/// A finite type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EnumType {
    pub name: String,
    pub values: Vec<String>,
    /// For the values of an integer output `int[lo..hi]`: `Some(lo)`. The value with
    /// index `i` is the integer `lo + i`, and its name is that integer written out, so
    /// letters, certificates and traces show numbers. Every numeric use of such an
    /// output is lowered to a term over its values, so formulas stay linear.
    pub first_integer: Option<i64>,
}

impl EnumType {
    /// The enum of the integer output `int[lo..hi]` (`lo <= hi`), named as the type.
    pub fn integers(lo: i64, hi: i64) -> EnumType {
        EnumType {
            name: format!("int[{lo}..{hi}]"),
            values: (lo..=hi).map(|value| value.to_string()).collect(),
            first_integer: Some(lo),
        }
    }

    /// The integer the value with this index stands for, if this is an integer
    /// output's enum.
    pub fn integer(&self, index: usize) -> Option<i64> {
        let offset = i64::try_from(index).ok()?;
        self.first_integer.and_then(|lo| lo.checked_add(offset))
    }
}

/// A state variable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Variable {
    pub name: String,
    pub sort: Sort,
    pub role: Role,
    /// For `int[lo..hi]` (integer bounds) and `real[lo..hi]`: the inclusive bounds,
    /// an invariant of every state.
    pub range: Option<(Rational, Rational)>,
}

/// Comparison operators on numeric terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Comparison {
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
}

impl Comparison {
    /// The comparison that holds exactly where this one fails (`<` and `>=`, ...).
    pub fn negated(self) -> Comparison {
        match self {
            Comparison::Eq => Comparison::Ne,
            Comparison::Ne => Comparison::Eq,
            Comparison::Lt => Comparison::Ge,
            Comparison::Le => Comparison::Gt,
            Comparison::Gt => Comparison::Le,
            Comparison::Ge => Comparison::Lt,
        }
    }

    /// Whether `a op b` holds, for any ordered values (rationals, enum indices).
    pub fn holds<T: PartialOrd>(self, a: &T, b: &T) -> bool {
        match self {
            Comparison::Eq => a == b,
            Comparison::Ne => a != b,
            Comparison::Lt => a < b,
            Comparison::Le => a <= b,
            Comparison::Gt => a > b,
            Comparison::Ge => a >= b,
        }
    }

    pub fn symbol(self) -> &'static str {
        match self {
            Comparison::Eq => "==",
            Comparison::Ne => "!=",
            Comparison::Lt => "<",
            Comparison::Le => "<=",
            Comparison::Gt => ">",
            Comparison::Ge => ">=",
        }
    }
}

/// A linear numeric term.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Term {
    Const(Rational),
    Var(VarId, Time),
    Add(Vec<Term>),
    /// A constant times a term: the only product linear arithmetic allows.
    Scale(Rational, Box<Term>),
    Ite(Box<Formula>, Box<Term>, Box<Term>),
}

/// A term of an enum sort.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum EnumTerm {
    /// The value with this index in the enum's value list.
    Value(EnumId, usize),
    Var(VarId, Time),
    Ite(Box<Formula>, Box<EnumTerm>, Box<EnumTerm>),
}

/// A quantifier-free formula.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Formula {
    Const(bool),
    BoolVar(VarId, Time),
    /// `turn == player` in the current state.
    Turn(Player),
    Not(Box<Formula>),
    And(Vec<Formula>),
    Or(Vec<Formula>),
    Implies(Box<Formula>, Box<Formula>),
    Iff(Box<Formula>, Box<Formula>),
    Compare(Comparison, Term, Term),
    EnumEq(EnumTerm, EnumTerm),
    Ite(Box<Formula>, Box<Formula>, Box<Formula>),
}

impl Formula {
    /// A conjunction, flattening nested conjunctions and dropping `true`.
    pub fn and(parts: impl IntoIterator<Item = Formula>) -> Formula {
        let mut out = Vec::new();
        for part in parts {
            match part {
                Formula::Const(true) => {}
                // The first conjunct's vector is reused, so that folding a chain is linear.
                Formula::And(inner) if out.is_empty() => out = inner,
                Formula::And(inner) => out.extend(inner),
                Formula::Const(false) => return Formula::Const(false),
                other => out.push(other),
            }
        }
        match out.len() {
            0 => Formula::Const(true),
            1 => out.remove(0),
            _ => Formula::And(out),
        }
    }

    /// A disjunction, flattening nested disjunctions and dropping `false`.
    pub fn or(parts: impl IntoIterator<Item = Formula>) -> Formula {
        let mut out = Vec::new();
        for part in parts {
            match part {
                Formula::Const(false) => {}
                // The first disjunct's vector is reused, so that folding a chain is linear.
                Formula::Or(inner) if out.is_empty() => out = inner,
                Formula::Or(inner) => out.extend(inner),
                Formula::Const(true) => return Formula::Const(true),
                other => out.push(other),
            }
        }
        match out.len() {
            0 => Formula::Const(false),
            1 => out.remove(0),
            _ => Formula::Or(out),
        }
    }

    pub fn negate(self) -> Formula {
        match self {
            Formula::Const(value) => Formula::Const(!value),
            Formula::Not(inner) => *inner,
            other => Formula::Not(Box::new(other)),
        }
    }

    /// Calls `visit` on every variable occurrence.
    pub fn for_each_var(&self, visit: &mut impl FnMut(VarId, Time)) {
        match self {
            Formula::Const(_) | Formula::Turn(_) => {}
            Formula::BoolVar(var, time) => visit(*var, *time),
            Formula::Not(inner) => inner.for_each_var(visit),
            Formula::And(parts) | Formula::Or(parts) => parts.iter().for_each(|part| part.for_each_var(visit)),
            Formula::Implies(a, b) | Formula::Iff(a, b) => {
                a.for_each_var(visit);
                b.for_each_var(visit);
            }
            Formula::Compare(_, a, b) => {
                a.for_each_var(visit);
                b.for_each_var(visit);
            }
            Formula::EnumEq(a, b) => {
                a.for_each_var(visit);
                b.for_each_var(visit);
            }
            Formula::Ite(c, a, b) => {
                c.for_each_var(visit);
                a.for_each_var(visit);
                b.for_each_var(visit);
            }
        }
    }

    /// Whether `turn` occurs.
    pub fn mentions_turn(&self) -> bool {
        match self {
            Formula::Turn(_) => true,
            Formula::Const(_) | Formula::BoolVar(..) => false,
            Formula::Not(inner) => inner.mentions_turn(),
            Formula::And(parts) | Formula::Or(parts) => parts.iter().any(Formula::mentions_turn),
            Formula::Implies(a, b) | Formula::Iff(a, b) => a.mentions_turn() || b.mentions_turn(),
            Formula::Compare(_, a, b) => a.mentions_turn() || b.mentions_turn(),
            Formula::EnumEq(a, b) => a.mentions_turn() || b.mentions_turn(),
            Formula::Ite(c, a, b) => c.mentions_turn() || a.mentions_turn() || b.mentions_turn(),
        }
    }

    /// The variables that occur, sorted and without repeats.
    pub fn variables(&self) -> Vec<(VarId, Time)> {
        let mut out = Vec::new();
        self.for_each_var(&mut |var, time| out.push((var, time)));
        out.sort();
        out.dedup();
        out
    }
}

impl Term {
    /// `self - other`.
    pub fn minus(self, other: Term) -> Term {
        Term::Add(vec![self, Term::Scale(Rational::from_i64(-1), Box::new(other))])
    }

    pub fn for_each_var(&self, visit: &mut impl FnMut(VarId, Time)) {
        match self {
            Term::Const(_) => {}
            Term::Var(var, time) => visit(*var, *time),
            Term::Add(parts) => parts.iter().for_each(|part| part.for_each_var(visit)),
            Term::Scale(_, inner) => inner.for_each_var(visit),
            Term::Ite(c, a, b) => {
                c.for_each_var(visit);
                a.for_each_var(visit);
                b.for_each_var(visit);
            }
        }
    }

    fn mentions_turn(&self) -> bool {
        match self {
            Term::Const(_) | Term::Var(..) => false,
            Term::Add(parts) => parts.iter().any(Term::mentions_turn),
            Term::Scale(_, inner) => inner.mentions_turn(),
            Term::Ite(c, a, b) => c.mentions_turn() || a.mentions_turn() || b.mentions_turn(),
        }
    }
}

impl EnumTerm {
    pub fn for_each_var(&self, visit: &mut impl FnMut(VarId, Time)) {
        match self {
            EnumTerm::Value(..) => {}
            EnumTerm::Var(var, time) => visit(*var, *time),
            EnumTerm::Ite(c, a, b) => {
                c.for_each_var(visit);
                a.for_each_var(visit);
                b.for_each_var(visit);
            }
        }
    }

    fn mentions_turn(&self) -> bool {
        match self {
            EnumTerm::Value(..) | EnumTerm::Var(..) => false,
            EnumTerm::Ite(c, a, b) => c.mentions_turn() || a.mentions_turn() || b.mentions_turn(),
        }
    }
}

/// One letter σ of the system's alphabet: a value for each output, in declaration order.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Letter {
    pub values: Vec<(VarId, usize)>,
}

/// When an input is visible: the paper's O_x, a formula over current inputs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputSensor {
    pub var: VarId,
    pub condition: Formula,
}

/// A Boolean sensor that reports whether `predicate` holds, whenever `condition` does.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PredicateSensor {
    pub name: String,
    pub predicate: Formula,
    pub condition: Formula,
}

/// One guarded alternative of the environment's move, with the frame rule applied:
/// `update` constrains every primed input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EnvironmentBranch {
    pub guard: Formula,
    pub update: Formula,
}

/// The value a system move gives a variable: a term over the current inputs (the
/// letter's outputs are already substituted), of the variable's sort.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum UpdateValue {
    Bool(Formula),
    Num(Term),
    Enum(EnumTerm),
}

/// `var' == value` in a system move (docs/semantics.md, "System updates"): `var` is an
/// always-observed input that only the system changes.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct SystemUpdate {
    pub var: VarId,
    pub value: UpdateValue,
}

impl SystemUpdate {
    /// `var' == value` as a formula over current and next variables.
    pub fn formula(&self) -> Formula {
        match &self.value {
            UpdateValue::Bool(value) => {
                Formula::Iff(Box::new(Formula::BoolVar(self.var, Time::Next)), Box::new(value.clone()))
            }
            UpdateValue::Num(value) => Formula::Compare(Comparison::Eq, Term::Var(self.var, Time::Next), value.clone()),
            UpdateValue::Enum(value) => EnumTerm::Var(self.var, Time::Next).eq(value.clone()),
        }
    }
}

/// What the system must achieve besides the safety part ([`Game::specs`], which holds in
/// every state of every play, also after a goal is reached).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Objective {
    /// `always not ψ` only: stay out of the unsafe states forever.
    #[default]
    Safety,
    /// `eventually φ`: reach a state of `goal` (of either player's turn unless `goal`
    /// mentions `turn`) while staying safe forever.
    Reach { goal: Formula },
    /// `always eventually φ`: visit states of `goal` infinitely often while staying safe
    /// forever (recurrence, Büchi).
    Buchi { goal: Formula },
    /// `eventually always φ`: from some point on stay in states of `goal` forever, and
    /// safe throughout (persistence, co-Büchi).
    CoBuchi { goal: Formula },
}

impl Objective {
    /// The goal of an objective beyond safety.
    pub fn goal(&self) -> Option<&Formula> {
        match self {
            Objective::Safety => None,
            Objective::Reach { goal } | Objective::Buchi { goal } | Objective::CoBuchi { goal } => Some(goal),
        }
    }

    /// The objective's name in messages and reasons: `safety`, `reach`, `Büchi`,
    /// `co-Büchi`.
    pub fn name(&self) -> &'static str {
        match self {
            Objective::Safety => "safety",
            Objective::Reach { .. } => "reach",
            Objective::Buchi { .. } => "Büchi",
            Objective::CoBuchi { .. } => "co-Büchi",
        }
    }

    /// The keywords that state it in a model (`always not` for safety).
    pub fn keyword(&self) -> &'static str {
        match self {
            Objective::Safety => "always not",
            Objective::Reach { .. } => "eventually",
            Objective::Buchi { .. } => "always eventually",
            Objective::CoBuchi { .. } => "eventually always",
        }
    }
}

/// A whole game, ready for the engine.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Game {
    pub name: String,
    pub enums: Vec<EnumType>,
    /// Inputs and outputs in declaration order.
    pub variables: Vec<Variable>,
    /// Σ: every combination of output values, lexicographic in declaration order.
    pub alphabet: Vec<Letter>,
    /// The initial condition, including `turn == system` unless the model says
    /// otherwise. Range invariants are in [`Game::invariant`], not here.
    pub init: Formula,
    /// For each letter of the alphabet (same index), when the system may choose it:
    /// a formula over outputs and always-observable inputs.
    pub system_guards: Vec<Formula>,
    /// For each letter (same index): the inputs its move changes, each at most once, in
    /// declaration order; every other input keeps its value. The guard of the letter
    /// already says that the new values are in range. Empty lists when the model has no
    /// system updates.
    pub system_updates: Vec<Vec<SystemUpdate>>,
    /// The alternatives of the environment's move (at least one).
    pub environment: Vec<EnvironmentBranch>,
    /// One sensor per input, in the order of the inputs.
    pub sensors: Vec<InputSensor>,
    pub predicate_sensors: Vec<PredicateSensor>,
    /// Each `always not φ`, as φ: the safety part of the objective.
    pub specs: Vec<Formula>,
    /// The objective beyond safety (`eventually φ`, `always eventually φ`, `eventually
    /// always φ`), if any.
    pub objective: Objective,
    /// Each `hint φ`: formulas whose atoms abstraction refinement starts with as
    /// predicates. No part of the game's meaning (verdicts and certificates do not
    /// depend on them), so the second lowering does not compare them.
    pub hints: Vec<Formula>,
}

/// The variable `v` of a frame conjunct `v' == v` (`<=>` for Booleans).
fn frame_variable(formula: &Formula) -> Option<VarId> {
    match formula {
        Formula::Compare(Comparison::Eq, Term::Var(a, Time::Next), Term::Var(b, Time::Current)) if a == b => Some(*a),
        Formula::Iff(a, b) => match (a.as_ref(), b.as_ref()) {
            (Formula::BoolVar(x, Time::Next), Formula::BoolVar(y, Time::Current)) if x == y => Some(*x),
            _ => None,
        },
        Formula::EnumEq(EnumTerm::Var(a, Time::Next), EnumTerm::Var(b, Time::Current)) if a == b => Some(*a),
        _ => None,
    }
}

impl Game {
    pub fn var(&self, id: VarId) -> &Variable {
        &self.variables[id.0]
    }

    pub fn var_named(&self, name: &str) -> Option<VarId> {
        self.variables.iter().position(|var| var.name == name).map(VarId)
    }

    pub fn inputs(&self) -> impl Iterator<Item = VarId> + '_ {
        self.variables.iter().enumerate().filter(|(_, var)| var.role == Role::Input).map(|(index, _)| VarId(index))
    }

    pub fn outputs(&self) -> impl Iterator<Item = VarId> + '_ {
        self.variables.iter().enumerate().filter(|(_, var)| var.role == Role::Output).map(|(index, _)| VarId(index))
    }

    /// Whether `var` is an input that every state shows the system (`observe … always`).
    pub fn always_observed(&self, var: VarId) -> bool {
        self.sensors.iter().any(|sensor| sensor.var == var && sensor.condition == Formula::Const(true))
    }

    /// The same game with every input's sensor `always` (sensor design's full-observation
    /// run, and the fixpoint that seeds abstraction refinement).
    pub fn with_every_input_observed(&self) -> Game {
        let mut full = self.clone();
        for sensor in &mut full.sensors {
            sensor.condition = Formula::Const(true);
        }
        full
    }

    /// The same game with the sensors of `vars` made `always`: the game the engines solve
    /// when those inputs are reckoned (`certify::reckoning`: the system can work them out
    /// from what it has observed, so observing them tells it nothing new).
    pub fn with_observed(&self, vars: &[VarId]) -> Game {
        let mut observed = self.clone();
        for sensor in &mut observed.sensors {
            if vars.contains(&sensor.var) {
                sensor.condition = Formula::Const(true);
            }
        }
        observed
    }

    /// The reach goal, when the objective is `eventually φ` (not a Büchi or co-Büchi
    /// goal: see [`Objective::goal`] for any).
    pub fn reach_goal(&self) -> Option<&Formula> {
        match &self.objective {
            Objective::Reach { goal } => Some(goal),
            Objective::Safety | Objective::Buchi { .. } | Objective::CoBuchi { .. } => None,
        }
    }

    /// Whether the objective is safety alone (no `eventually`, `always eventually` or
    /// `eventually always`).
    pub fn is_safety(&self) -> bool {
        self.objective == Objective::Safety
    }

    /// E: the unsafe states, the union of the specs.
    pub fn unsafe_states(&self) -> Formula {
        Formula::or(self.specs.iter().cloned())
    }

    /// The range invariants of bounded int and real variables at `time`.
    pub fn invariant(&self, time: Time) -> Formula {
        Formula::and(self.variables.iter().enumerate().filter_map(|(index, var)| {
            let (lo, hi) = var.range.as_ref()?;
            let term = Term::Var(VarId(index), time);
            Some(Formula::and([
                Formula::Compare(Comparison::Ge, term.clone(), Term::Const(lo.clone())),
                Formula::Compare(Comparison::Le, term, Term::Const(hi.clone())),
            ]))
        }))
    }

    /// `u == σ` for a letter, over the given copy of the outputs.
    pub fn letter_formula(&self, letter: &Letter, time: Time) -> Formula {
        Formula::and(letter.values.iter().map(|&(var, value)| {
            let Sort::Enum(id) = self.var(var).sort else {
                return Formula::Const(false);
            };
            EnumTerm::Var(var, time).eq(EnumTerm::Value(id, value))
        }))
    }

    /// The environment's transition relation T₂ over current and next variables: some
    /// branch applies, outputs keep their value, and the next state satisfies the
    /// range invariants. (The turn is not a variable of the formula: it is
    /// `environment` before and `system` after.)
    pub fn environment_transition(&self) -> Formula {
        let frame = self.outputs().map(|var| EnumTerm::Var(var, Time::Next).eq(EnumTerm::Var(var, Time::Current)));
        Formula::and(std::iter::once(self.environment_branches()).chain(frame).chain([self.invariant(Time::Next)]))
    }

    /// The environment's branches as one formula, `⋁ guard ∧ update`. The frame rule's
    /// `v' == v` of a variable that every branch keeps and no branch reads otherwise (an
    /// input nothing reads) is said once, beside the disjunction, instead of in every
    /// disjunct: the same formula, since `(F ∧ A) ∨ (F ∧ B)` is `F ∧ (A ∨ B)`. Written
    /// out in each of two branches, 10,000 such inputs took z3 over a minute and 8 GB to
    /// take in; factored, 0.6 s. A game without such variables gets the plain
    /// disjunction.
    pub fn environment_branches(&self) -> Formula {
        fn conjuncts(update: &Formula) -> Vec<&Formula> {
            match update {
                Formula::And(parts) => parts.iter().collect(),
                other => vec![other],
            }
        }
        let mut read = std::collections::BTreeSet::new();
        let mut kept_by_all: Option<std::collections::BTreeSet<VarId>> = None;
        for branch in &self.environment {
            branch.guard.for_each_var(&mut |var, _| {
                read.insert(var);
            });
            let mut kept = std::collections::BTreeSet::new();
            for conjunct in conjuncts(&branch.update) {
                match frame_variable(conjunct) {
                    Some(var) => {
                        kept.insert(var);
                    }
                    None => conjunct.for_each_var(&mut |var, _| {
                        read.insert(var);
                    }),
                }
            }
            kept_by_all = Some(match kept_by_all {
                None => kept,
                Some(before) => before.intersection(&kept).copied().collect(),
            });
        }
        let common: std::collections::BTreeSet<VarId> =
            kept_by_all.unwrap_or_default().difference(&read).copied().collect();
        let is_common = |conjunct: &Formula| frame_variable(conjunct).is_some_and(|var| common.contains(&var));
        let branches = Formula::or(self.environment.iter().map(|branch| {
            let update = if common.is_empty() {
                branch.update.clone()
            } else {
                Formula::and(conjuncts(&branch.update).into_iter().filter(|c| !is_common(c)).cloned())
            };
            Formula::and([branch.guard.clone(), update])
        }));
        // The first branch's frame conjuncts of those variables, in its order.
        let factored: Vec<Formula> = match self.environment.first() {
            Some(first) if !common.is_empty() => {
                conjuncts(&first.update).into_iter().filter(|c| is_common(c)).cloned().collect()
            }
            _ => Vec::new(),
        };
        Formula::and(std::iter::once(branches).chain(factored))
    }

    /// The system's transition relation T₁ for one letter: the letter is allowed, the
    /// next outputs are the letter, the inputs the letter updates take their new values
    /// and the other inputs keep theirs.
    pub fn system_transition(&self, letter_index: usize) -> Formula {
        let letter = &self.alphabet[letter_index];
        let updates = self.updates_of(letter_index);
        let inputs = self.inputs().map(|var| match updates.iter().find(|update| update.var == var) {
            Some(update) => update.formula(),
            None => keep(var, self.var(var).sort),
        });
        Formula::and(
            [self.system_guards[letter_index].clone(), self.letter_formula(letter, Time::Next)]
                .into_iter()
                .chain(inputs),
        )
    }

    /// The updates of a letter's move (none for a game built without them).
    pub fn updates_of(&self, letter_index: usize) -> &[SystemUpdate] {
        self.system_updates.get(letter_index).map_or(&[], Vec::as_slice)
    }

    /// Whether some letter's move changes an input.
    pub fn has_system_updates(&self) -> bool {
        self.system_updates.iter().any(|updates| !updates.is_empty())
    }

    /// Whether some letter's move may change `var`.
    pub fn system_updates_var(&self, var: VarId) -> bool {
        self.system_updates.iter().flatten().any(|update| update.var == var)
    }

    /// How a letter is written: `right`, or `(right, on)` with several outputs.
    pub fn letter_name(&self, letter: &Letter) -> String {
        let names: Vec<&str> = letter
            .values
            .iter()
            .map(|&(var, value)| match self.var(var).sort {
                Sort::Enum(id) => self.enums[id.0].values[value].as_str(),
                _ => "?",
            })
            .collect();
        if names.len() == 1 {
            names[0].to_string()
        } else {
            format!("({})", names.join(", "))
        }
    }
}

/// `var' == var` for a variable of `sort` (`<=>` for Booleans).
pub fn keep(var: VarId, sort: Sort) -> Formula {
    match sort {
        Sort::Bool => {
            Formula::Iff(Box::new(Formula::BoolVar(var, Time::Next)), Box::new(Formula::BoolVar(var, Time::Current)))
        }
        Sort::Enum(_) => EnumTerm::Var(var, Time::Next).eq(EnumTerm::Var(var, Time::Current)),
        Sort::Int | Sort::Real => {
            Formula::Compare(Comparison::Eq, Term::Var(var, Time::Next), Term::Var(var, Time::Current))
        }
    }
}

impl EnumTerm {
    /// `self == other` as a formula.
    pub fn eq(self, other: EnumTerm) -> Formula {
        Formula::EnumEq(self, other)
    }
}

#[cfg(test)]
mod tests {
    use super::Comparison;

    #[test]
    fn a_negated_comparison_holds_exactly_where_the_comparison_fails() {
        let all = [Comparison::Eq, Comparison::Ne, Comparison::Lt, Comparison::Le, Comparison::Gt, Comparison::Ge];
        for op in all {
            for (a, b) in [(0, 1), (1, 1), (2, 1)] {
                assert_ne!(op.holds(&a, &b), op.negated().holds(&a, &b), "{op:?} on {a} and {b}");
            }
            assert_eq!(op.negated().negated(), op);
        }
    }
}
