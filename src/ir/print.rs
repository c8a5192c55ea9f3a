//! The IR's text form: formulas and terms print as valid psg syntax with the fewest
//! parentheses the precedence allows, and [`print_game`] gives the stable dump of
//! `psg ir`. [`Game::show_copies`] prints a formula over numbered copies of the state
//! variables instead (`x#4`, for the REPL's trace formulas), which is not psg syntax.

use std::fmt::{self, Write as _};

use super::{EnumTerm, Formula, Game, Player, Rational, Role, Sort, Term, Time, VarId};

/// Binding strength, loosest first, as in the grammar.
const TOP: u8 = 0;
const IFF: u8 = 1;
const IMPLIES: u8 = 2;
const OR: u8 = 3;
const AND: u8 = 4;
const NOT: u8 = 5;
const COMPARE: u8 = 6;
const SUM: u8 = 7;
const PRODUCT: u8 = 8;
const NEGATION: u8 = 9;
const ATOM: u8 = 10;

/// Displays a formula of `game` in psg syntax.
pub struct FormulaDisplay<'a> {
    pub game: &'a Game,
    pub formula: &'a Formula,
    /// The copies the current and the next state are read from, if any.
    pub copies: Option<(u32, u32)>,
}

/// Displays a term of `game` in psg syntax.
pub struct TermDisplay<'a> {
    pub game: &'a Game,
    pub term: &'a Term,
}

impl fmt::Display for FormulaDisplay<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut out = String::new();
        Printer { game: self.game, copies: self.copies, out: &mut out }.formula(self.formula, TOP);
        f.write_str(&out)
    }
}

impl fmt::Display for TermDisplay<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut out = String::new();
        Printer { game: self.game, copies: None, out: &mut out }.term(self.term, TOP);
        f.write_str(&out)
    }
}

impl Game {
    /// `formula` in psg syntax.
    pub fn show<'a>(&'a self, formula: &'a Formula) -> FormulaDisplay<'a> {
        FormulaDisplay { game: self, formula, copies: None }
    }

    /// `formula` with the current state read from copy `current` and the next from copy
    /// `next`: `x` prints as `x#current`, `x'` as `x#next`, the turn as `turn#current`.
    pub fn show_copies<'a>(&'a self, formula: &'a Formula, current: u32, next: u32) -> FormulaDisplay<'a> {
        FormulaDisplay { game: self, formula, copies: Some((current, next)) }
    }

    /// `term` in psg syntax.
    pub fn show_term<'a>(&'a self, term: &'a Term) -> TermDisplay<'a> {
        TermDisplay { game: self, term }
    }
}

struct Printer<'a> {
    game: &'a Game,
    copies: Option<(u32, u32)>,
    out: &'a mut String,
}

impl Printer<'_> {
    fn open(&mut self, own: u8, context: u8) -> bool {
        let parens = own < context;
        if parens {
            self.out.push('(');
        }
        parens
    }

    fn close(&mut self, parens: bool) {
        if parens {
            self.out.push(')');
        }
    }

    fn var(&mut self, var: VarId, time: Time) {
        self.out.push_str(&self.game.var(var).name);
        match (self.copies, time) {
            (None, Time::Current) => {}
            (None, Time::Next) => self.out.push('\''),
            (Some((current, _)), Time::Current) => {
                let _ = write!(self.out, "#{current}");
            }
            (Some((_, next)), Time::Next) => {
                let _ = write!(self.out, "#{next}");
            }
        }
    }

    /// `turn`, or `turn#c` over copies.
    fn turn(&mut self) {
        self.out.push_str("turn");
        if let Some((current, _)) = self.copies {
            let _ = write!(self.out, "#{current}");
        }
    }

    fn formula(&mut self, formula: &Formula, context: u8) {
        match formula {
            Formula::Const(value) => self.out.push_str(if *value { "true" } else { "false" }),
            Formula::BoolVar(var, time) => self.var(*var, *time),
            Formula::Turn(player) => {
                let parens = self.open(COMPARE, context);
                self.turn();
                self.out.push_str(match player {
                    Player::System => " == system",
                    Player::Environment => " == environment",
                });
                self.close(parens);
            }
            Formula::Not(inner) => match inner.as_ref() {
                Formula::EnumEq(a, b) => {
                    let parens = self.open(COMPARE, context);
                    self.enum_term(a);
                    self.out.push_str(" != ");
                    self.enum_term(b);
                    self.close(parens);
                }
                Formula::Turn(player) => {
                    let parens = self.open(COMPARE, context);
                    self.turn();
                    self.out.push_str(match player {
                        Player::System => " != system",
                        Player::Environment => " != environment",
                    });
                    self.close(parens);
                }
                _ => {
                    let parens = self.open(NOT, context);
                    self.out.push('!');
                    // `!(a < b)` rather than the equivalent but misleading `!a < b`.
                    self.formula(inner, SUM);
                    self.close(parens);
                }
            },
            Formula::And(parts) => self.chain(parts, " && ", AND, context),
            Formula::Or(parts) => self.chain(parts, " || ", OR, context),
            Formula::Implies(a, b) => {
                let parens = self.open(IMPLIES, context);
                self.formula(a, OR);
                self.out.push_str(" => ");
                self.formula(b, IMPLIES);
                self.close(parens);
            }
            Formula::Iff(a, b) => {
                let parens = self.open(IFF, context);
                self.formula(a, IFF);
                self.out.push_str(" <=> ");
                self.formula(b, IMPLIES);
                self.close(parens);
            }
            Formula::Compare(op, a, b) => {
                let parens = self.open(COMPARE, context);
                self.term(a, SUM);
                let _ = write!(self.out, " {} ", op.symbol());
                self.term(b, SUM);
                self.close(parens);
            }
            Formula::EnumEq(a, b) => {
                let parens = self.open(COMPARE, context);
                self.enum_term(a);
                self.out.push_str(" == ");
                self.enum_term(b);
                self.close(parens);
            }
            Formula::Ite(c, a, b) => {
                let parens = self.open(TOP, context.min(IFF));
                self.ite(|p| p.formula(c, TOP), |p| p.formula(a, TOP), |p| p.formula(b, TOP));
                self.close(parens);
            }
        }
    }

    fn ite(&mut self, c: impl FnOnce(&mut Self), a: impl FnOnce(&mut Self), b: impl FnOnce(&mut Self)) {
        self.out.push_str("if ");
        c(self);
        self.out.push_str(" then ");
        a(self);
        self.out.push_str(" else ");
        b(self);
    }

    fn chain(&mut self, parts: &[Formula], separator: &str, own: u8, context: u8) {
        let parens = self.open(own, context);
        for (index, part) in parts.iter().enumerate() {
            if index > 0 {
                self.out.push_str(separator);
            }
            // Left-associative: every operand binds tighter than the operator.
            self.formula(part, own + 1);
        }
        self.close(parens);
    }

    fn enum_term(&mut self, term: &EnumTerm) {
        match term {
            EnumTerm::Var(var, time) => self.var(*var, *time),
            EnumTerm::Value(id, value) => {
                let name = &self.game.enums[id.0].values[*value];
                // An integer output's value is a number (no enum to qualify it with).
                let shared = self.game.enums[id.0].first_integer.is_none()
                    && self.game.enums.iter().filter(|e| e.values.contains(name)).count() > 1;
                if shared {
                    let _ = write!(self.out, "{}.", self.game.enums[id.0].name);
                }
                self.out.push_str(name);
            }
            EnumTerm::Ite(c, a, b) => {
                self.out.push('(');
                self.ite(|p| p.formula(c, TOP), |p| p.enum_term(a), |p| p.enum_term(b));
                self.out.push(')');
            }
        }
    }

    fn constant(&mut self, value: &Rational, context: u8) {
        let text = value.to_string();
        let own = if value.is_negative() {
            NEGATION
        } else if text.contains('/') {
            PRODUCT
        } else {
            ATOM
        };
        let parens = self.open(own, context);
        self.out.push_str(&text);
        self.close(parens);
    }

    fn term(&mut self, term: &Term, context: u8) {
        match term {
            Term::Const(value) => self.constant(value, context),
            Term::Var(var, time) => self.var(*var, *time),
            Term::Add(parts) => {
                let parens = self.open(SUM, context);
                for (index, part) in parts.iter().enumerate() {
                    if index == 0 {
                        self.term(part, SUM);
                        continue;
                    }
                    match part {
                        Term::Const(value) if value.is_negative() => {
                            self.out.push_str(" - ");
                            self.constant(&value.neg(), PRODUCT);
                        }
                        Term::Scale(factor, inner) if factor.is_negative() => {
                            self.out.push_str(" - ");
                            self.scaled(&factor.neg(), inner, PRODUCT);
                        }
                        _ => {
                            self.out.push_str(" + ");
                            self.term(part, PRODUCT);
                        }
                    }
                }
                self.close(parens);
            }
            Term::Scale(factor, inner) => self.scaled(factor, inner, context),
            Term::Ite(c, a, b) => {
                self.out.push('(');
                self.ite(|p| p.formula(c, TOP), |p| p.term(a, TOP), |p| p.term(b, TOP));
                self.out.push(')');
            }
        }
    }

    fn scaled(&mut self, factor: &Rational, inner: &Term, context: u8) {
        if factor.is_one() {
            return self.term(inner, context);
        }
        if factor.neg().is_one() {
            let parens = self.open(NEGATION, context);
            self.out.push('-');
            self.term(inner, NEGATION);
            self.close(parens);
            return;
        }
        let parens = self.open(PRODUCT, context);
        let reciprocal = Rational::one().div(factor);
        match reciprocal {
            Some(divisor) if divisor.is_integer() && !divisor.is_negative() => {
                self.term(inner, PRODUCT);
                let _ = write!(self.out, " / {divisor}");
            }
            _ => {
                self.constant(factor, PRODUCT);
                self.out.push_str(" * ");
                self.term(inner, NEGATION);
            }
        }
        self.close(parens);
    }
}

fn sort_name(game: &Game, sort: Sort) -> String {
    match sort {
        Sort::Bool => "bool".to_string(),
        Sort::Int => "int".to_string(),
        Sort::Real => "real".to_string(),
        Sort::Enum(id) => game.enums[id.0].name.clone(),
    }
}

/// The stable text dump of a game printed by `psg ir`.
pub fn print_game(game: &Game) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "game {}", game.name);
    let _ = writeln!(out);
    let _ = writeln!(out, "enums:");
    // An integer output's values are shown by its type, `int[lo..hi]`.
    let declared: Vec<&crate::ir::EnumType> = game.enums.iter().filter(|e| e.first_integer.is_none()).collect();
    if declared.is_empty() {
        let _ = writeln!(out, "  (none)");
    }
    for enumeration in declared {
        let _ = writeln!(out, "  {} = {{ {} }}", enumeration.name, enumeration.values.join(", "));
    }
    let _ = writeln!(out, "variables:");
    for (index, var) in game.variables.iter().enumerate() {
        let role = match var.role {
            Role::Input => "input ",
            Role::Output => "output",
        };
        let mut sort = sort_name(game, var.sort);
        if let Some((lo, hi)) = &var.range {
            sort = format!("{sort}[{lo}..{hi}]");
        }
        let observed = match var.role {
            Role::Output => "always (outputs are observable)".to_string(),
            Role::Input => game
                .sensors
                .iter()
                .find(|sensor| sensor.var == VarId(index))
                .map(|sensor| match &sensor.condition {
                    Formula::Const(true) => "always".to_string(),
                    Formula::Const(false) => "never".to_string(),
                    condition => format!("when {}", game.show(condition)),
                })
                .unwrap_or_else(|| "never".to_string()),
        };
        let _ = writeln!(out, "  {role} {}: {sort}  observed {observed}", var.name);
    }
    let _ = writeln!(out, "predicate sensors:");
    if game.predicate_sensors.is_empty() {
        let _ = writeln!(out, "  (none)");
    }
    for sensor in &game.predicate_sensors {
        let _ = write!(out, "  {}: {}", sensor.name, game.show(&sensor.predicate));
        if sensor.condition != Formula::Const(true) {
            let _ = write!(out, " when {}", game.show(&sensor.condition));
        }
        let _ = writeln!(out);
    }
    let letters: Vec<String> = game.alphabet.iter().map(|letter| game.letter_name(letter)).collect();
    let _ = writeln!(out, "alphabet ({} letters): {}", letters.len(), letters.join(", "));
    let _ = writeln!(out, "init: {}", game.show(&game.init));
    let invariant = game.invariant(Time::Current);
    if invariant != Formula::Const(true) {
        let _ = writeln!(out, "invariant: {}", game.show(&invariant));
    }
    let _ = writeln!(out, "system:");
    for (index, (letter, guard)) in letters.iter().zip(&game.system_guards).enumerate() {
        let _ = writeln!(out, "  {letter} allowed when {}", game.show(guard));
        let updates = game.updates_of(index);
        if !updates.is_empty() {
            let sets = Formula::and(updates.iter().map(crate::ir::SystemUpdate::formula));
            let _ = writeln!(out, "  {letter} sets {}", game.show(&sets));
        }
    }
    let _ = writeln!(out, "environment:");
    for branch in &game.environment {
        let _ = writeln!(out, "  when {}: {}", game.show(&branch.guard), game.show(&branch.update));
    }
    let _ = writeln!(out, "unsafe:");
    for spec in &game.specs {
        let _ = writeln!(out, "  {}", game.show(spec));
    }
    if let Some(goal) = game.objective.goal() {
        let heading = match game.objective {
            crate::ir::Objective::Buchi { .. } => "recurrence (always eventually):",
            crate::ir::Objective::CoBuchi { .. } => "persistence (eventually always):",
            _ => "reach:",
        };
        let _ = writeln!(out, "{heading}");
        let _ = writeln!(out, "  {}", game.show(goal));
    }
    if !game.hints.is_empty() {
        let _ = writeln!(out, "hints:");
        for hint in &game.hints {
            let _ = writeln!(out, "  {}", game.show(hint));
        }
    }
    out
}
