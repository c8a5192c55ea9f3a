//! Controllers as code: a certificate's controller (`certify::Controller`, a
//! finite-state machine over observations) written as a self-contained Rust, C or
//! Python file with an observation type, the memory state, `reset` and
//! `step(observation) -> output`. It reads only `certify` and `ir` types: what is
//! compiled is the checked certificate, never the abstraction's knowledge sets.
//!
//! **Observations.** The fields, in this order, are what the model's sensor model lets
//! the system see of one concrete state: every input whose sensor is not `never` (a
//! plain value when it is `always`, a value or "not visible" when it has a condition),
//! every predicate sensor (not reporting, or its reading), every output, and the turn.
//! The controller is stepped after every move of either player: the observation of a
//! state where it is the system's turn returns the letter to play, one where it is the
//! environment's returns "wait".
//!
//! **Numbers.** Facts such as `x < 7` must be decided exactly as psg decides them, so
//! numbers are exact rationals, never floating point (a double would put `x = 7 -
//! 1e-17` on the wrong side of a boundary). In C and Rust an observed number is a
//! numerator and a positive denominator of 64 bits; arithmetic runs on 128-bit
//! integers with overflow checks, and an overflow is an error value, not a wrong
//! answer. Python uses `fractions.Fraction`, which is exact and unbounded. The driver
//! programs (`PSG_CONTROLLER_MAIN` in C, `--cfg psg_controller_main` in Rust, running
//! the Python file) read numbers written as psg writes them: `3`, `-1.5`, `7/3`.
//!
//! **Driver input.** The three drivers read one grammar of lines (docs/codegen.md) and
//! answer each line alike, errors included, down to the message: the lines they print
//! are built here (`DriverMessages`), and each language only decides which applies.
//! They read bytes, never text, so a non-ASCII digit or space is no digit or space.
//!
//! **Names.** Model names may be keywords, macros or the generator's own names in a
//! target language; `names.rs` gives each one an identifier that is safe there
//! (docs/codegen.md), so the generated code compiles for every model psg accepts.
//!
//! **Errors.** An observation the controller was not built for (no key of the current
//! memory state matches, a value outside its type or range, a zero denominator, an
//! overflow) is an error value; the memory state is left as it was.

mod c;
mod names;
mod python;
mod rust;

use std::fmt;

use crate::certify::{Controller, Edge, ObservationKey};
use crate::ir::eval::{eval_formula, Valuation, Value};
use crate::ir::{Formula, Game, Player, Role, Sort, VarId};

/// A target language.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Language {
    Rust,
    C,
    Python,
}

impl Language {
    pub fn name(self) -> &'static str {
        match self {
            Language::Rust => "rust",
            Language::C => "c",
            Language::Python => "python",
        }
    }
}

/// Why a controller cannot be written as code.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CodegenError(pub String);

impl fmt::Display for CodegenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// The controller of a certificate as source code in `language`.
pub fn generate(game: &Game, controller: &Controller<Formula>, language: Language) -> Result<String, CodegenError> {
    // A reach game's certificate controller is its safety invariant: run alone it need
    // never reach the goal, and the ranking's strategy is not generated (yet).
    if !game.is_safety() {
        return Err(CodegenError(format!(
            "the model has a {} goal (`{}`): the certificate's controller only keeps it safe, and psg does not generate the ranking's strategy that meets the goal yet",
            game.objective.name(),
            game.objective.keyword()
        )));
    }
    let plan = Plan::new(game, controller)?;
    match language {
        Language::Rust => rust::generate(&plan),
        Language::C => c::generate(&plan),
        Language::Python => python::generate(&plan),
    }
}

/// How an input is seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Visibility {
    Always,
    Conditional,
}

/// One field of the observation type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Field {
    Input {
        var: VarId,
        visibility: Visibility,
    },
    /// A predicate sensor, by index in `Game::predicate_sensors`.
    Sensor {
        index: usize,
    },
    Output {
        var: VarId,
    },
    Turn,
}

/// What every generator needs: the game, the controller and the observation's fields.
pub(crate) struct Plan<'a> {
    pub game: &'a Game,
    pub controller: &'a Controller<Formula>,
    pub fields: Vec<Field>,
    /// Inputs whose sensor is `never`: not part of the observation.
    pub hidden: Vec<VarId>,
    /// For each memory state, the output values of its letter (system states).
    pub letters: Vec<Option<Vec<(VarId, usize)>>>,
}

impl<'a> Plan<'a> {
    fn new(game: &'a Game, controller: &'a Controller<Formula>) -> Result<Self, CodegenError> {
        let mut fields = Vec::new();
        let mut hidden = Vec::new();
        for sensor in &game.sensors {
            match sensor.condition {
                Formula::Const(false) => hidden.push(sensor.var),
                Formula::Const(true) => fields.push(Field::Input { var: sensor.var, visibility: Visibility::Always }),
                _ => fields.push(Field::Input { var: sensor.var, visibility: Visibility::Conditional }),
            }
        }
        fields.extend((0..game.predicate_sensors.len()).map(|index| Field::Sensor { index }));
        fields.extend(game.outputs().map(|var| Field::Output { var }));
        fields.push(Field::Turn);
        let letters = controller
            .states
            .iter()
            .map(|state| match &state.letter {
                None => Ok(None),
                Some(name) => crate::certify::letter_index(game, name)
                    .map(|index| Some(game.alphabet[index].values.clone()))
                    .ok_or_else(|| {
                        CodegenError(format!("the controller's letter `{name}` is not a letter of the model"))
                    }),
            })
            .collect::<Result<_, _>>()?;
        for edge in controller.initial.iter().chain(controller.states.iter().flat_map(|s| &s.successors)) {
            if edge.state >= controller.states.len() {
                return Err(CodegenError(format!(
                    "an edge leads to memory state {}, which does not exist",
                    edge.state
                )));
            }
        }
        Ok(Plan { game, controller, fields, hidden, letters })
    }

    pub fn name(&self, var: VarId) -> &str {
        &self.game.var(var).name
    }

    /// The visibility of an input in the observation; `None` for a `never` input.
    pub fn visibility(&self, var: VarId) -> Option<Visibility> {
        self.fields.iter().find_map(|field| match field {
            Field::Input { var: v, visibility } if *v == var => Some(*visibility),
            _ => None,
        })
    }

    /// The header lines every language writes as a comment.
    pub fn header(&self, language: Language) -> Vec<String> {
        let game = self.game;
        let mut lines = vec![
            format!(
                "Controller for the psg model `{}`, generated by `psg solve --emit-controller {}`.",
                game.name,
                language.name()
            ),
            "It is the controller of the certificate psg checked (docs/certificates.md): a".to_string(),
            "finite-state machine over observations. Call `step` after every move of either".to_string(),
            "player with what the system observes of the new state; on the system's turn it".to_string(),
            "returns the letter to play, on the environment's it returns \"wait\".".to_string(),
            "Numbers are exact rationals (numerator and positive denominator), so facts such as".to_string(),
            "`x < 7` are decided exactly as psg decides them; an observation the controller was".to_string(),
            "not built for is an error value and leaves the memory state unchanged.".to_string(),
            String::new(),
            "Observation fields:".to_string(),
        ];
        for field in &self.fields {
            lines.push(match field {
                Field::Input { var, visibility: Visibility::Always } => {
                    format!("  {}: input, always observed", self.name(*var))
                }
                Field::Input { var, visibility: Visibility::Conditional } => {
                    let sensor =
                        game.sensors.iter().find(|s| s.var == *var).map(|s| game.show(&s.condition).to_string());
                    format!("  {}: input, observed when {}", self.name(*var), sensor.unwrap_or_default())
                }
                Field::Sensor { index } => {
                    let sensor = &game.predicate_sensors[*index];
                    format!(
                        "  {}: sensor reading whether {} (reports when {})",
                        sensor.name,
                        game.show(&sensor.predicate),
                        game.show(&sensor.condition)
                    )
                }
                Field::Output { var } => format!("  {}: output (the last letter played)", self.name(*var)),
                Field::Turn => "  turn: whose turn it is".to_string(),
            });
        }
        for var in &self.hidden {
            lines.push(format!("  ({} is never observed, so it is not a field)", self.name(*var)));
        }
        lines.push(String::new());
        lines.push("Memory states (the concrete states the controller may be in there):".to_string());
        for state in &self.controller.states {
            let letter = state.letter.as_ref().map(|l| format!(", plays {l}")).unwrap_or_default();
            lines.push(format!("  {} ({}{letter}): {}", state.id, state.turn, game.show(&state.formula)));
        }
        lines.iter().map(|line| line.replace("*/", "* /")).collect()
    }

    /// The edges leaving memory state `from` (`None`: the initial choice).
    pub fn edges(&self, from: Option<usize>) -> &[Edge<Formula>] {
        match from {
            None => &self.controller.initial,
            Some(state) => &self.controller.states[state].successors,
        }
    }

    /// A predicate sensor's index, by its name in the model (keys name sensors).
    pub fn sensor_index(&self, name: &str) -> Result<usize, CodegenError> {
        self.game
            .predicate_sensors
            .iter()
            .position(|sensor| sensor.name == name)
            .ok_or_else(|| CodegenError(format!("a key reads the sensor `{name}`, which the model does not declare")))
    }

    pub fn sort(&self, var: VarId) -> Sort {
        self.game.var(var).sort
    }

    pub fn is_input(&self, var: VarId) -> bool {
        self.game.var(var).role == Role::Input
    }
}

/// psg's own stepping of a controller over concrete states, by exact evaluation of its
/// keys: what generated code must reproduce.
#[derive(Debug, Clone)]
pub struct Stepper<'a> {
    controller: &'a Controller<Formula>,
    keys: Vec<Vec<Formula>>,
    initial: Vec<Formula>,
    /// The memory state, `None` before the first observation.
    pub state: Option<usize>,
}

/// What one step of a controller gives.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Output {
    /// The system's turn: the letter to play (its name as the model writes it).
    Move(String),
    /// The environment's turn.
    Wait,
}

impl<'a> Stepper<'a> {
    pub fn new(game: &'a Game, controller: &'a Controller<Formula>) -> Result<Self, CodegenError> {
        let lower = |key: &ObservationKey<Formula>| crate::certify::key_formula(game, key).map_err(CodegenError);
        let initial = controller.initial.iter().map(|edge| lower(&edge.observation)).collect::<Result<_, _>>()?;
        let keys = controller
            .states
            .iter()
            .map(|state| state.successors.iter().map(|edge| lower(&edge.observation)).collect())
            .collect::<Result<_, _>>()?;
        Ok(Stepper { controller, keys, initial, state: None })
    }

    pub fn reset(&mut self) {
        self.state = None;
    }

    /// Follows the edge whose key the state matches; an error when none does.
    pub fn step(&mut self, values: &[Value], turn: Player) -> Result<Output, String> {
        let keys = match self.state {
            None => &self.initial,
            Some(state) => &self.keys[state],
        };
        let edges = match self.state {
            None => &self.controller.initial,
            Some(state) => &self.controller.states[state].successors,
        };
        let valuation = Valuation::current(values, turn);
        let index = keys
            .iter()
            .position(|key| eval_formula(key, &valuation))
            .ok_or_else(|| "no key of the current memory state matches the observation".to_string())?;
        let next = edges[index].state;
        self.state = Some(next);
        Ok(match &self.controller.states[next].letter {
            Some(letter) => Output::Move(letter.clone()),
            None => Output::Wait,
        })
    }
}

/// One line of the drivers' input format for a concrete state: the observation's
/// fields separated by spaces, `-` for an input not visible or a sensor not
/// reporting.
pub fn observation_line(game: &Game, values: &[Value], turn: Player) -> String {
    let valuation = Valuation::current(values, turn);
    let value = |var: VarId| match (&values[var.0], game.var(var).sort) {
        (Value::Bool(b), _) => b.to_string(),
        (Value::Num(q), _) => q.to_string(),
        (Value::Enum(i), Sort::Enum(id)) => game.enums[id.0].values.get(*i).cloned().unwrap_or_default(),
        (Value::Enum(i), _) => i.to_string(),
    };
    let mut parts = Vec::new();
    for sensor in &game.sensors {
        match sensor.condition {
            Formula::Const(false) => {}
            Formula::Const(true) => parts.push(value(sensor.var)),
            _ if eval_formula(&sensor.condition, &valuation) => parts.push(value(sensor.var)),
            _ => parts.push("-".to_string()),
        }
    }
    for sensor in &game.predicate_sensors {
        parts.push(if !eval_formula(&sensor.condition, &valuation) {
            "-".to_string()
        } else {
            eval_formula(&sensor.predicate, &valuation).to_string()
        });
    }
    parts.extend(game.outputs().map(value));
    parts.push(
        match turn {
            Player::System => "system",
            Player::Environment => "environment",
        }
        .to_string(),
    );
    parts.join(" ")
}

/// The longest line the drivers read, in bytes before its newline (a final CR
/// counts). A longer line is one error, not several observations.
pub const MAX_LINE: usize = 1 << 20;

/// The lines a driver prints for input it cannot use, the same in every language.
pub struct DriverMessages;

impl DriverMessages {
    pub fn too_long() -> String {
        format!("error line longer than {MAX_LINE} bytes")
    }

    pub fn field_count(expected: usize, found: usize) -> String {
        format!("error expected {expected} fields, found {found}")
    }

    pub const UNEXPECTED: &'static str = "error unexpected observation";
    pub const INVALID: &'static str = "error invalid observation";
    pub const OVERFLOW: &'static str = "error overflow";
}

/// How one field of a line went wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FieldError {
    /// Not of the field's syntax.
    Syntax,
    /// A number whose numerator or denominator, as written, leaves 64 bits.
    TooLarge,
    /// `n/0`.
    ZeroDenominator,
}

impl Plan<'_> {
    /// The name a field has in messages and in the header: the model's name.
    pub fn field_name(&self, field: &Field) -> &str {
        match field {
            Field::Input { var, .. } | Field::Output { var } => self.name(*var),
            Field::Sensor { index } => &self.game.predicate_sensors[*index].name,
            Field::Turn => "turn",
        }
    }

    /// What a field's text must be, for its syntax error.
    pub fn expected(&self, field: &Field) -> String {
        let value = |var: VarId| match self.sort(var) {
            Sort::Bool => "true or false".to_string(),
            Sort::Int | Sort::Real => "a number (3, -1.5 or 7/3)".to_string(),
            Sort::Enum(id) => format!("one of {}", self.game.enums[id.0].values.join(", ")),
        };
        match field {
            Field::Input { var, visibility: Visibility::Always } | Field::Output { var } => value(*var),
            Field::Input { var, visibility: Visibility::Conditional } => format!("{} or -", value(*var)),
            Field::Sensor { .. } => "true, false or -".to_string(),
            Field::Turn => "system or environment".to_string(),
        }
    }

    /// The line a driver prints when field `position` (from 0) is wrong.
    pub(crate) fn field_error(&self, position: usize, error: FieldError) -> String {
        let field = &self.fields[position];
        let what = match error {
            FieldError::Syntax => format!("expected {}", self.expected(field)),
            FieldError::TooLarge => "number does not fit 64-bit numerator and denominator".to_string(),
            FieldError::ZeroDenominator => "zero denominator".to_string(),
        };
        format!("error field {} ({}): {what}", position + 1, self.field_name(field))
    }
}

/// The line a driver prints for one step: `STATE LETTER` or `STATE wait`, `error ...`
/// when the observation was not expected.
pub fn output_line(state: usize, output: &Output) -> String {
    match output {
        Output::Move(letter) => format!("{state} {}", letter.replace(' ', "")),
        Output::Wait => format!("{state} wait"),
    }
}

/// A 64-bit numerator and denominator of a constant, for C and Rust.
pub(crate) fn small_rational(value: &crate::ir::Rational) -> Result<(i64, i64), CodegenError> {
    let numer = i64::try_from(value.numer()).ok();
    let denom = i64::try_from(value.denom()).ok();
    match (numer, denom) {
        (Some(n), Some(d)) => Ok((n, d)),
        _ => Err(CodegenError(format!("the constant {value} does not fit 64-bit numerator and denominator"))),
    }
}
