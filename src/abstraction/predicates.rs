//! The predicate set 𝒫: atoms over the current state, normalised over the variables'
//! sorts so that no meaning occurs twice (`x < 1` and `x <= 0` over `int` are one
//! predicate), each printed in its normal form, with where it came from.

use std::collections::{BTreeMap, BTreeSet};

use crate::ir::linear::{lift_ite, normalise, NormalAtom, Normalised};
use crate::ir::{EnumTerm, Formula, Game, Player, Role, Sort, Term, Time, VarId};

/// The identity of a predicate: equal keys are the same predicate.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PredicateKey {
    Linear(NormalAtom),
    Bool(VarId),
    /// `var == value` for an enum variable.
    EnumValue(VarId, usize),
    /// Two enum variables are equal.
    EnumVars(VarId, VarId),
    /// `turn == system`.
    Turn,
}

/// Why a predicate is in 𝒫.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    /// One of the initial predicates (spec, sensor model, guards, outputs, turn).
    Initial,
    /// The node formula (preconditions) of a counterexample-tree node.
    Precondition { iteration: usize, node: usize },
    /// An interpolant between traces of a counterexample tree.
    Interpolant { iteration: usize, node: usize },
    /// What the always-observed inputs say of a precondition over hidden inputs after
    /// any environment move (`refine::observable`).
    ObservableBound { iteration: usize, node: usize },
    /// Added by hand (the REPL).
    User,
    /// A `hint` line of the model.
    Hint,
    /// An atom of the winning region of the symbolic engine's fixpoint with every input
    /// observed, after `rounds` rounds (sensor design's candidates).
    WinningRegion { rounds: usize },
    /// A member of a family of bounds that refinement was stepping along, added in
    /// one go ([`Predicates::widened`]).
    Widened { iteration: usize },
}

/// Where a predicate came from, in words (the reports and the REPL print this).
impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Origin::Initial => write!(f, "initial"),
            Origin::Precondition { iteration, node } => write!(f, "precondition at iteration {iteration} node {node}"),
            Origin::Interpolant { iteration, node } => write!(f, "interpolant at iteration {iteration} node {node}"),
            Origin::ObservableBound { iteration, node } => {
                write!(f, "observable bound of a precondition at iteration {iteration} node {node}")
            }
            Origin::User => write!(f, "added by hand"),
            Origin::Hint => write!(f, "hint"),
            Origin::WinningRegion { rounds } => write!(
                f,
                "winning region with every input observed, {rounds} round{}",
                if *rounds == 1 { "" } else { "s" }
            ),
            Origin::Widened { iteration } => write!(f, "widening of a family of bounds at iteration {iteration}"),
        }
    }
}

impl Origin {
    /// The iteration whose refinement (or widening) found the predicate; `None` for
    /// predicates from the model, the user or the symbolic engine.
    pub fn refinement_iteration(&self) -> Option<usize> {
        match self {
            Origin::Precondition { iteration, .. }
            | Origin::Interpolant { iteration, .. }
            | Origin::ObservableBound { iteration, .. }
            | Origin::Widened { iteration } => Some(*iteration),
            Origin::Initial | Origin::User | Origin::Hint | Origin::WinningRegion { .. } => None,
        }
    }
}

/// A family of bounds: their linear part (without the constant) and relation.
type Family = (Vec<((VarId, Time), crate::ir::Rational)>, crate::ir::linear::Relation);

/// At most this many bounds are added by one widening ([`Predicates::widened`]): a
/// family whose ends are far apart is filled over several iterations, not at once.
pub const WIDENING_LIMIT: usize = 64;

/// One predicate.
#[derive(Debug, Clone)]
pub struct Predicate {
    pub key: PredicateKey,
    /// The predicate as a formula over the current state: a numeric one in its normal
    /// form ([`NormalAtom::to_formula`]), whichever equal-meaning atom added it, so
    /// that what psg prints does not depend on how a model or z3 wrote it.
    pub formula: Formula,
    pub origin: Origin,
    /// The variables it reads.
    pub vars: Vec<VarId>,
}

/// The indexed predicate set.
#[derive(Debug, Clone, Default)]
pub struct Predicates {
    pub list: Vec<Predicate>,
    index: BTreeMap<PredicateKey, usize>,
    /// Inputs that no formula of the game reads (see [`unread_inputs`]): atoms over
    /// them are not added, since no guard, update, sensor or spec can depend on them,
    /// and each would double the abstract game.
    unread: BTreeSet<VarId>,
    /// The `int` variables: atoms over them alone are keyed by the integer rules of
    /// [`normalise`]. Empty in a set made without a game, whose atoms are keyed as
    /// over the reals (exact for every sort, merging fewer atoms).
    integers: BTreeSet<VarId>,
}

/// A formula whose atoms have been replaced by predicate literals.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PredicateFormula {
    Const(bool),
    /// Predicate `index`, negated when `positive` is false.
    Literal {
        index: usize,
        positive: bool,
    },
    Not(Box<PredicateFormula>),
    And(Vec<PredicateFormula>),
    Or(Vec<PredicateFormula>),
    Iff(Box<PredicateFormula>, Box<PredicateFormula>),
}

impl PredicateFormula {
    /// The value on a bit vector.
    pub fn eval(&self, bits: &super::BitVector) -> bool {
        match self {
            PredicateFormula::Const(value) => *value,
            PredicateFormula::Literal { index, positive } => bits.get(*index) == *positive,
            PredicateFormula::Not(inner) => !inner.eval(bits),
            PredicateFormula::And(parts) => parts.iter().all(|part| part.eval(bits)),
            PredicateFormula::Or(parts) => parts.iter().any(|part| part.eval(bits)),
            PredicateFormula::Iff(a, b) => a.eval(bits) == b.eval(bits),
        }
    }
}

/// What an atom is to the predicate set, over the sorts `integer` describes.
enum AtomMeaning {
    /// The predicate's key and whether the atom is its negation.
    Predicate(PredicateKey, bool),
    /// A constant: `1 < 2`, or `2*x == 3` over an integer `x`.
    Constant(bool),
}

fn meaning(atom: &Formula, integer: &dyn Fn(VarId) -> bool) -> Option<AtomMeaning> {
    let predicate = |key, negated| Some(AtomMeaning::Predicate(key, negated));
    match atom {
        Formula::BoolVar(var, Time::Current) => predicate(PredicateKey::Bool(*var), false),
        Formula::Turn(Player::System) => predicate(PredicateKey::Turn, false),
        Formula::Turn(Player::Environment) => predicate(PredicateKey::Turn, true),
        Formula::Compare(op, a, b) => match normalise(*op, a, b, integer)? {
            Normalised::Atom { atom, negated } => predicate(PredicateKey::Linear(atom), negated),
            Normalised::Constant(value) => Some(AtomMeaning::Constant(value)),
        },
        Formula::EnumEq(a, b) => match (a, b) {
            (EnumTerm::Var(var, _), EnumTerm::Value(_, value)) | (EnumTerm::Value(_, value), EnumTerm::Var(var, _)) => {
                predicate(PredicateKey::EnumValue(*var, *value), false)
            }
            (EnumTerm::Var(x, _), EnumTerm::Var(y, _)) if x != y => {
                predicate(PredicateKey::EnumVars((*x).min(*y), (*x).max(*y)), false)
            }
            _ => None,
        },
        _ => None,
    }
}

/// The inputs that no formula of the game reads: not `init`, a spec, a reach goal, a guard, a
/// sensor, nor an environment branch except through the frame rule's `v' == v` for
/// the input itself. Such an input is noise: every state with it has the same future
/// whatever its value, so predicates over it (which refinement would otherwise find
/// in the frame rule, one per enum value) only multiply the abstract states.
pub fn unread_inputs(game: &Game) -> BTreeSet<VarId> {
    let mut read = BTreeSet::new();
    let mut note = |formula: &Formula| {
        formula.for_each_var(&mut |var, _| {
            read.insert(var);
        })
    };
    note(&game.init);
    game.specs.iter().for_each(&mut note);
    // A reach goal reads its inputs too: an input only the goal reads decides whether
    // a knowledge set lies in the goal.
    if let Some(goal) = game.reach_goal() {
        note(goal);
    }
    game.system_guards.iter().for_each(&mut note);
    for sensor in &game.sensors {
        note(&sensor.condition);
    }
    for sensor in &game.predicate_sensors {
        note(&sensor.predicate);
        note(&sensor.condition);
    }
    for branch in &game.environment {
        note(&branch.guard);
        let conjuncts = match &branch.update {
            Formula::And(parts) => parts.iter().collect(),
            other => vec![other],
        };
        for conjunct in conjuncts {
            if !is_frame(conjunct) {
                note(conjunct);
            }
        }
    }
    game.inputs().filter(|var| !read.contains(var)).collect()
}

/// `v' == v` (or `<=>` for bools) for one variable: the frame rule's conjunct.
fn is_frame(formula: &Formula) -> bool {
    match formula {
        Formula::Compare(crate::ir::Comparison::Eq, Term::Var(a, Time::Next), Term::Var(b, Time::Current)) => a == b,
        Formula::Iff(a, b) => {
            matches!((a.as_ref(), b.as_ref()), (Formula::BoolVar(x, Time::Next), Formula::BoolVar(y, Time::Current)) if x == y)
        }
        Formula::EnumEq(EnumTerm::Var(a, Time::Next), EnumTerm::Var(b, Time::Current)) => a == b,
        _ => false,
    }
}

/// Every atom of a formula (after lifting if-then-else), in order of occurrence.
pub fn atoms_of(formula: &Formula) -> Vec<Formula> {
    fn go(formula: &Formula, out: &mut Vec<Formula>) {
        match formula {
            Formula::Const(_) => {}
            Formula::BoolVar(..) | Formula::Turn(_) | Formula::Compare(..) | Formula::EnumEq(..) => {
                out.push(formula.clone())
            }
            Formula::Not(inner) => go(inner, out),
            Formula::And(parts) | Formula::Or(parts) => parts.iter().for_each(|part| go(part, out)),
            Formula::Implies(a, b) | Formula::Iff(a, b) => {
                go(a, out);
                go(b, out);
            }
            Formula::Ite(c, a, b) => {
                go(c, out);
                go(a, out);
                go(b, out);
            }
        }
    }
    let mut out = Vec::new();
    go(&lift_ite(formula), &mut out);
    out
}

impl Predicates {
    pub fn len(&self) -> usize {
        self.list.len()
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    pub fn index_of(&self, key: &PredicateKey) -> Option<usize> {
        self.index.get(key).copied()
    }

    /// An empty set that keys atoms over `game`'s sorts.
    pub fn over(game: &Game) -> Predicates {
        let integers = (0..game.variables.len()).map(VarId).filter(|var| game.var(*var).sort == Sort::Int).collect();
        Predicates { integers, ..Predicates::default() }
    }

    /// The key of an atom and whether the atom is the negation of the keyed predicate,
    /// over this set's sorts: atoms with one meaning have one key. `None` for constant
    /// atoms (`1 < 2`, `2*x == 3` over an integer `x`) and for what is not an atom.
    /// Every atom reaches the set through here, so there is one normalisation.
    pub fn key_of(&self, atom: &Formula) -> Option<(PredicateKey, bool)> {
        match meaning(atom, &|var| self.integers.contains(&var))? {
            AtomMeaning::Predicate(key, negated) => Some((key, negated)),
            AtomMeaning::Constant(_) => None,
        }
    }

    /// Adds an atom unless an equal one is present; returns whether it was new.
    pub fn add_atom(&mut self, atom: &Formula, origin: Origin) -> bool {
        let Some((key, negated)) = self.key_of(atom) else { return false };
        if self.index.contains_key(&key) {
            return false;
        }
        if !self.unread.is_empty() && atom.variables().iter().any(|(var, _)| self.unread.contains(var)) {
            return false;
        }
        // A numeric predicate is its normal form, whoever wrote it how (issue 29: one
        // canonical form in everything psg prints); an enum equality between a variable
        // and a value is kept as `var == value`.
        let formula = match (&key, negated) {
            (PredicateKey::Turn, _) => Formula::Turn(Player::System),
            (PredicateKey::Linear(normal), _) => normal.to_formula(),
            (_, false) => atom.clone(),
            (_, true) => atom.clone().negate(),
        };
        let formula = match formula {
            Formula::Not(inner) => *inner,
            other => other,
        };
        let vars = formula.variables().into_iter().map(|(var, _)| var).collect();
        self.index.insert(key.clone(), self.list.len());
        self.list.push(Predicate { key, formula, origin, vars });
        true
    }

    /// Adds every atom of `formula`; returns how many were new.
    pub fn add_atoms_of(&mut self, formula: &Formula, origin: Origin) -> usize {
        atoms_of(formula).iter().filter(|atom| self.add_atom(atom, origin.clone())).count()
    }

    /// The initial predicates: the atoms of the specs and of a reach goal, of the sensor model (input
    /// sensors and predicate sensors), of the system guards, `u == σ` for each value
    /// of each output, the turn, and then the atoms of the model's `hint` lines.
    pub fn initial(game: &Game) -> Predicates {
        let mut predicates = Predicates { unread: unread_inputs(game), ..Predicates::over(game) };
        for spec in &game.specs {
            predicates.add_atoms_of(spec, Origin::Initial);
        }
        // A reach goal's atoms, so that whether a knowledge set lies in the goal is a
        // function of its bit vectors (`game::goal_sets`).
        if let Some(goal) = game.reach_goal() {
            predicates.add_atoms_of(goal, Origin::Initial);
        }
        for sensor in &game.sensors {
            predicates.add_atoms_of(&sensor.condition, Origin::Initial);
        }
        for sensor in &game.predicate_sensors {
            predicates.add_atoms_of(&sensor.predicate, Origin::Initial);
            predicates.add_atoms_of(&sensor.condition, Origin::Initial);
        }
        for guard in &game.system_guards {
            predicates.add_atoms_of(guard, Origin::Initial);
        }
        for (index, var) in game.variables.iter().enumerate() {
            if var.role != Role::Output {
                continue;
            }
            if let crate::ir::Sort::Enum(id) = var.sort {
                for value in 0..game.enums[id.0].values.len() {
                    let atom = EnumTerm::Var(VarId(index), Time::Current).eq(EnumTerm::Value(id, value));
                    predicates.add_atom(&atom, Origin::Initial);
                }
            }
        }
        predicates.add_atom(&Formula::Turn(Player::System), Origin::Initial);
        for hint in &game.hints {
            predicates.add_atoms_of(hint, Origin::Hint);
        }
        predicates
    }

    /// Widening of predicate families: the bounds to add after an iteration whose
    /// refinement stepped along a family, so that the iterations do not grow with the
    /// distance the steps must cover.
    ///
    /// A family is the bounds `e <= c` (or `e < c`) of one linear part `e`. Where a
    /// predicate added at `iteration` (one of `added`) is the bound `c`, the nearest
    /// bound of its family on one side, `c - d`, was added by an earlier iteration's
    /// refinement, and `c - 2d` is in the family too, refinement is walking the family
    /// one step `d` per iteration (the box game with the robot's column hidden adds
    /// `x <= k` and `x <= w - 1 - k` at iteration k, the states from which the
    /// environment forces a wall within k rounds). The walk is bounded by the nearest
    /// bound beyond `c` in its direction (the other wall's `x <= w - 1 - k`), so the
    /// bounds `c + d, c + 2d, ...` strictly before that one are what the coming
    /// iterations would add: at most [`WIDENING_LIMIT`] of them are returned at once. A
    /// walk with nothing beyond it is not widened (it may be unbounded). Adding
    /// predicates never makes the abstraction unsound, only larger; and bounds of one
    /// linear part are ordered, so each adds at most one knowledge class per state of
    /// the others.
    pub fn widened(&self, added: &[usize], iteration: usize) -> Vec<Formula> {
        // Each family's bounds: value of the bound → (iteration of its refinement).
        let mut families: BTreeMap<Family, BTreeMap<crate::ir::Rational, Option<usize>>> = BTreeMap::new();
        let family_of = |atom: &NormalAtom| -> Family {
            (atom.expr.coefficients.iter().map(|(k, v)| (*k, v.clone())).collect(), atom.relation)
        };
        for predicate in &self.list {
            if let PredicateKey::Linear(atom) = &predicate.key {
                if atom.relation != crate::ir::linear::Relation::Eq {
                    families
                        .entry(family_of(atom))
                        .or_default()
                        .insert(atom.expr.constant.neg(), predicate.origin.refinement_iteration());
                }
            }
        }
        let mut out = Vec::new();
        for &index in added {
            let Some(Predicate { key: PredicateKey::Linear(atom), .. }) = self.list.get(index) else { continue };
            if atom.relation == crate::ir::linear::Relation::Eq {
                continue;
            }
            let family = family_of(atom);
            let Some(bounds) = families.get_mut(&family) else { continue };
            let c = atom.expr.constant.neg();
            for upward in [true, false] {
                // The nearest bound behind `c` in this direction, and the one beyond.
                let behind =
                    if upward { bounds.range(..c.clone()).next_back() } else { bounds.range(c.clone()..).nth(1) };
                let Some((previous, Some(found_at))) = behind.map(|(value, at)| (value.clone(), *at)) else { continue };
                if found_at >= iteration {
                    continue;
                }
                let step = c.sub(&previous);
                if !bounds.contains_key(&previous.sub(&step)) {
                    continue;
                }
                let beyond =
                    if upward { bounds.range(c.clone()..).nth(1) } else { bounds.range(..c.clone()).next_back() };
                let Some(end) = beyond.map(|(value, _)| value.clone()) else { continue };
                let mut next = c.add(&step);
                while out.len() < WIDENING_LIMIT && if upward { next < end } else { next > end } {
                    let mut widened = atom.clone();
                    widened.expr.constant = next.neg();
                    out.push(widened.to_formula());
                    bounds.insert(next.clone(), Some(iteration));
                    next = next.add(&step);
                }
            }
        }
        out
    }

    /// `formula` with its atoms replaced by predicate literals; `None` if an atom is
    /// not a predicate.
    pub fn translate(&self, formula: &Formula) -> Option<PredicateFormula> {
        let formula = lift_ite(formula);
        self.translate_lifted(&formula)
    }

    fn translate_lifted(&self, formula: &Formula) -> Option<PredicateFormula> {
        Some(match formula {
            Formula::Const(value) => PredicateFormula::Const(*value),
            Formula::Not(inner) => PredicateFormula::Not(Box::new(self.translate_lifted(inner)?)),
            Formula::And(parts) => {
                PredicateFormula::And(parts.iter().map(|part| self.translate_lifted(part)).collect::<Option<_>>()?)
            }
            Formula::Or(parts) => {
                PredicateFormula::Or(parts.iter().map(|part| self.translate_lifted(part)).collect::<Option<_>>()?)
            }
            Formula::Implies(a, b) => PredicateFormula::Or(vec![
                PredicateFormula::Not(Box::new(self.translate_lifted(a)?)),
                self.translate_lifted(b)?,
            ]),
            Formula::Iff(a, b) => {
                PredicateFormula::Iff(Box::new(self.translate_lifted(a)?), Box::new(self.translate_lifted(b)?))
            }
            Formula::Ite(..) => return None,
            atom => match meaning(atom, &|var| self.integers.contains(&var)) {
                Some(AtomMeaning::Constant(value)) => PredicateFormula::Const(value),
                None if !atom.variables().is_empty() => return None,
                None => {
                    // A constant comparison such as `1 < 2`.
                    let value =
                        crate::ir::eval::eval_formula(atom, &crate::ir::eval::Valuation::current(&[], Player::System));
                    PredicateFormula::Const(value)
                }
                Some(AtomMeaning::Predicate(key, negated)) => {
                    PredicateFormula::Literal { index: self.index_of(&key)?, positive: !negated }
                }
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn game(source: &str) -> Game {
        let (_, checked) = crate::check::check_source(source);
        assert!(!checked.has_errors(), "model does not check:\n{source}");
        checked.game.expect("a checked game")
    }

    /// An atom written in psg syntax over `source`'s variables (lowered as the last
    /// spec of a copy with `always not ATOM` appended).
    fn atom(source: &str, atom: &str) -> Formula {
        game(&format!("{source}\nalways not {atom}\n")).specs.last().expect("the appended spec").clone()
    }

    const MODEL: &str = "game g\nenum Move { stay, go }\ninput x: int\ninput y: int\ninput r: real\noutput u: Move\n\
        observe x always\nobserve y never\nobserve r always\ninit x == 0 && y == 0 && r == 0\n\
        environment { when true: x' == x && y' == y && r' == r }\n\
        always not (x < 1 && 3 > y && 2 * x - 2 * y < 1 && r > 2)\n";

    fn printed(game: &Game, predicates: &Predicates) -> Vec<String> {
        predicates.list.iter().map(|predicate| game.show(&predicate.formula).to_string()).collect()
    }

    /// An input that only the reach goal reads is read: the goal's atoms are initial
    /// predicates, and the goal is a formula over them (generated game reach 28 ended
    /// "the reach goal is not over the predicates" when `i1` was taken for noise).
    #[test]
    fn a_reach_goals_atoms_are_initial_predicates_even_over_inputs_only_it_reads() {
        let source = "game g\nenum Move { stay, go }\ninput x: int[0..3]\ninput b: bool\noutput u: Move\n\
            observe x always\nobserve b never\ninit x == 0\nenvironment { when true: x' == x }\n\
            always not x == 3\neventually b || x == 2\n";
        let g = game(source);
        let goal = g.reach_goal().expect("a reach goal");
        let predicates = Predicates::initial(&g);
        assert!(predicates.translate(goal).is_some(), "{:?}", printed(&g, &predicates));
        assert!(printed(&g, &predicates).contains(&"b".to_string()), "{:?}", printed(&g, &predicates));
    }

    #[test]
    fn atoms_with_one_meaning_over_integers_are_one_predicate() {
        let g = game(MODEL);
        let mut predicates = Predicates::initial(&g);
        let before = predicates.len();
        // Over `int` each is an initial predicate written another way (issue 26's
        // `mx <= 0` and `mx < 1`); over `real` strictness is a meaning.
        for same in ["x <= 0", "x >= 1", "0 >= x", "y <= 2", "y >= 3", "4 * x - 4 * y <= 3", "y - x >= 0"] {
            assert!(!predicates.add_atom(&atom(MODEL, same), Origin::User), "{same} is a predicate already");
            let (key, _) = predicates.key_of(&atom(MODEL, same)).expect("an atom");
            assert!(predicates.index_of(&key).is_some(), "{same}");
        }
        assert_eq!(predicates.len(), before);
        assert!(predicates.add_atom(&atom(MODEL, "r >= 2"), Origin::User), "r >= 2 is not r > 2 over the reals");
        // The literal of `x >= 1` is the negation of the literal of `x < 1`.
        let literal = |text: &str| predicates.translate(&atom(MODEL, text)).expect("over the predicates");
        let PredicateFormula::Literal { index, positive: true } = literal("x < 1") else { panic!("a literal") };
        assert_eq!(literal("x >= 1"), PredicateFormula::Literal { index, positive: false });
    }

    #[test]
    fn predicates_print_in_their_normal_form_whoever_wrote_them() {
        let g = game(MODEL);
        let mut predicates = Predicates::initial(&g);
        // The spec wrote `x < 1`, `3 > y`, `2 * x - 2 * y < 1` and `r > 2`.
        let shown = printed(&g, &predicates);
        for expected in ["x <= 0", "y <= 2", "x - y <= 0", "r <= 2"] {
            assert!(shown.contains(&expected.to_string()), "{expected} in {shown:?}");
        }
        for written in ["x < 1", "3 > y", "2 * x - 2 * y < 1", "r > 2", "y < 3"] {
            assert!(!shown.contains(&written.to_string()), "{written} in {shown:?}");
        }
        // One added as `y - x >= -4` prints as its normal form too.
        assert!(predicates.add_atom(&atom(MODEL, "y - x >= -4"), Origin::User));
        assert_eq!(printed(&g, &predicates).last().map(String::as_str), Some("x - y <= 4"));
    }

    #[test]
    fn an_integer_equality_the_gcd_does_not_divide_is_false_not_a_predicate() {
        let source = format!("{MODEL}always not (2 * x == 2 * y + 1 && x == 5)\n");
        let g = game(&source);
        let predicates = Predicates::initial(&g);
        assert!(predicates.key_of(&atom(&source, "2 * x == 2 * y + 1")).is_none());
        assert_eq!(predicates.translate(&atom(&source, "2 * x == 2 * y + 1")), Some(PredicateFormula::Const(false)));
        let different = predicates.translate(&atom(&source, "2 * x != 2 * y + 1")).expect("over the predicates");
        assert!(different.eval(&crate::abstraction::BitVector::new(predicates.len())), "{different:?}");
        // The spec is still over the predicates, and a predicate sensor on such an
        // atom observes nothing.
        let sensor = format!("{source}sensor odd: 2 * x == 2 * y + 1\n");
        let g = game(&sensor);
        let predicates = Predicates::initial(&g);
        let interpretation = crate::abstraction::Interpretation::new(&g, &predicates).expect("over the predicates");
        assert_eq!(interpretation.predicate_sensors.first().map(|(index, _)| *index), Some(None));
    }

    const WALLS: &str = "game g\nenum Move { stay, go }\ninput x: int\ninput r: real\noutput u: Move\n\
        observe x never\nobserve r always\ninit x == 0 && r == 0\n\
        environment { when true: x' - x >= -1 && x' - x <= 1 && r' == r }\n\
        always not (x < 0 || x > 20)\n";

    /// Adds `text` as a precondition of `iteration`; its index.
    fn refined(predicates: &mut Predicates, text: &str, iteration: usize) -> usize {
        assert!(predicates.add_atom(&atom(WALLS, text), Origin::Precondition { iteration, node: 0 }), "{text} is new");
        predicates.len() - 1
    }

    #[test]
    fn a_family_refinement_steps_along_is_widened_to_the_bound_that_ends_it() {
        let g = game(WALLS);
        let mut predicates = Predicates::initial(&g);
        // The walls: `x <= -1` and `x <= 20`. One step from the lower wall is no walk yet.
        let first = refined(&mut predicates, "x <= 0", 1);
        assert!(predicates.widened(&[first], 1).is_empty());
        // The second step, from a bound an earlier iteration found: `x <= 1` after
        // `x <= 0` after `x <= -1`, so `x <= 2 ... x <= 19` up to the other wall.
        let second = refined(&mut predicates, "x <= 1", 2);
        let widened: Vec<String> = predicates.widened(&[second], 2).iter().map(|f| g.show(f).to_string()).collect();
        let expected: Vec<String> = (2..=19).map(|c| format!("x <= {c}")).collect();
        assert_eq!(widened, expected);
        // Each is one predicate, new, that `translate` knows once added.
        for formula in predicates.widened(&[second], 2) {
            assert!(predicates.add_atom(&formula, Origin::Widened { iteration: 2 }));
        }
        assert!(predicates.translate(&atom(WALLS, "x > 12")).is_some());
        // The family is full between the walls now: nothing is left to add.
        assert!(predicates.widened(&[second], 2).is_empty());
    }

    #[test]
    fn a_walk_is_widened_with_its_step_downwards_and_never_past_its_end() {
        let g = game(WALLS);
        let mut predicates = Predicates::initial(&g);
        refined(&mut predicates, "x <= 18", 1);
        let second = refined(&mut predicates, "x <= 16", 3);
        let widened: Vec<String> = predicates.widened(&[second], 3).iter().map(|f| g.show(f).to_string()).collect();
        let expected: Vec<String> = [14, 12, 10, 8, 6, 4, 2, 0].iter().map(|c| format!("x <= {c}")).collect();
        assert_eq!(widened, expected, "step -2 from 16 down to the wall x <= -1");
    }

    #[test]
    fn no_widening_without_a_walk_across_iterations_or_without_an_end() {
        let g = game(WALLS);
        // Two bounds of one iteration are no walk.
        let mut predicates = Predicates::initial(&g);
        let a = refined(&mut predicates, "x <= 0", 2);
        let b = refined(&mut predicates, "x <= 1", 2);
        assert!(predicates.widened(&[a, b], 2).is_empty());
        // A walk away from the walls' family into a family with no bound beyond it.
        let mut predicates = Predicates::initial(&g);
        refined(&mut predicates, "r <= 1", 1);
        refined(&mut predicates, "r <= 2", 2);
        let third = refined(&mut predicates, "r <= 3", 3);
        assert!(predicates.widened(&[third], 3).is_empty(), "nothing bounds r from above");
        // Without `c - 2d` in the family the steps are not a walk yet.
        let mut predicates = Predicates::initial(&g);
        refined(&mut predicates, "x <= 5", 1);
        let next = refined(&mut predicates, "x <= 7", 2);
        assert!(predicates.widened(&[next], 2).is_empty());
    }

    #[test]
    fn a_widening_adds_at_most_its_limit_at_once() {
        let source = WALLS.replace("x > 20", "x > 1000");
        let g = game(&source);
        let mut predicates = Predicates::initial(&g);
        assert!(predicates.add_atom(&atom(&source, "x <= 0"), Origin::Precondition { iteration: 1, node: 0 }));
        assert!(predicates.add_atom(&atom(&source, "x <= 1"), Origin::Precondition { iteration: 2, node: 0 }));
        let widened = predicates.widened(&[predicates.len() - 1], 2);
        assert_eq!(widened.len(), WIDENING_LIMIT);
        assert_eq!(g.show(widened.last().expect("some")).to_string(), format!("x <= {}", WIDENING_LIMIT + 1));
    }
}
