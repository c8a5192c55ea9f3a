//! The REPL's commands: their names, aliases, arguments and help, parsed from a typed
//! line by `FromStr`. Formulas stay text here; the session parses and checks them.

use std::fmt;
use std::str::FromStr;

/// What `:export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportKind {
    Tree,
    Game,
    Strategy,
    /// The verdict's certificate (the file `psg solve --certificate` writes).
    Certificate,
}

/// When an input is visible, as typed after `:observe x`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ObserveEdit {
    Always,
    Never,
    /// `when φ`, with the formula's text.
    When(String),
}

/// Whether `:reload` keeps the sensor-model edits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edits {
    Keep,
    Drop,
}

/// One parsed command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Command {
    Load(String),
    Reload(Edits),
    Reset,
    Step(usize),
    Run,
    Back,
    Preds,
    Game,
    State(usize),
    Strategy,
    /// `:simulate [N]`: the certificate's controller run for N steps.
    Simulate(usize),
    /// `:plot FILE [X,Y]`: a simulated run as an SVG picture, the time series or, with
    /// two variables, the trajectory in their plane.
    Plot {
        file: String,
        plane: Option<(String, String)>,
    },
    Tree(Option<usize>),
    Node(usize),
    Why,
    Sensors,
    Design,
    Observe {
        var: String,
        edit: ObserveEdit,
    },
    Pred(String),
    /// `:seed`: the atoms of the full-observation winning region as predicates.
    Seed,
    Sat(String),
    Export {
        kind: ExportKind,
        file: String,
    },
    /// `:engine [auto|cegar|symbolic]`: show or choose the engine.
    Engine(Option<crate::engine::EngineChoice>),
    /// `:widening [on|off]`: show or set whether refinement widens families of bounds.
    Widening(Option<bool>),
    /// `:reckoning [on|off]`: show or set whether hidden inputs the system can work out
    /// are reckoned (solved as observed).
    Reckoning(Option<bool>),
    Help(Option<String>),
    Quit,
}

/// A command's name, aliases, usage and explanation with an example.
pub struct CommandInfo {
    pub name: &'static str,
    pub aliases: &'static [&'static str],
    pub usage: &'static str,
    pub summary: &'static str,
    pub example: &'static str,
}

/// Every command, in the order `:help` lists them.
pub const COMMANDS: &[CommandInfo] = &[
    CommandInfo {
        name: "load",
        aliases: &["l"],
        usage: ":load FILE",
        summary: "load a model file and start from its initial predicates (drops sensor-model edits)",
        example: ":load examples/paper/example2.psg",
    },
    CommandInfo {
        name: "reload",
        aliases: &["r"],
        usage: ":reload [fresh]",
        summary: "read the file again and restart; keeps the :observe edits unless `fresh` is given",
        example: ":reload",
    },
    CommandInfo {
        name: "engine",
        aliases: &[],
        usage: ":engine [auto|cegar|symbolic]",
        summary: "show which engine steps, or choose one and restart: cegar (abstraction refinement, the default here), symbolic (the greatest fixpoint over concrete states, only where every input is observed always; each step is one round), auto (symbolic where it applies)",
        example: ":engine symbolic",
    },
    CommandInfo {
        name: "reset",
        aliases: &[],
        usage: ":reset",
        summary: "restart refinement from the initial predicates (keeps the file and the edits)",
        example: ":reset",
    },
    CommandInfo {
        name: "step",
        aliases: &["s"],
        usage: ":step [N]",
        summary: "run one (or N) iterations and print each report: sizes, winner, tree size, predicates added and why",
        example: ":step 2",
    },
    CommandInfo {
        name: "run",
        aliases: &[],
        usage: ":run",
        summary: "run iterations until a verdict or a limit (Ctrl-C stops it, also inside an iteration)",
        example: ":run",
    },
    CommandInfo {
        name: "back",
        aliases: &["b"],
        usage: ":back",
        summary: "undo the last :step iteration or :pred, restoring the predicates and reports before it",
        example: ":back",
    },
    CommandInfo {
        name: "preds",
        aliases: &["p"],
        usage: ":preds",
        summary: "list the predicates: index, formula, observable or hidden, origin and the iteration that added it",
        example: ":preds",
    },
    CommandInfo {
        name: "game",
        aliases: &["g"],
        usage: ":game",
        summary: "summarise the last abstract game: its knowledge sets, moves, initial and unsafe sets, winner",
        example: ":game",
    },
    CommandInfo {
        name: "state",
        aliases: &[],
        usage: ":state K",
        summary: "show knowledge set K of the last abstract game as a formula, its bit vectors and its moves",
        example: ":state 0",
    },
    CommandInfo {
        name: "strategy",
        aliases: &[],
        usage: ":strategy",
        summary: "show the controller (the letter in every reachable system set) when the system wins",
        example: ":strategy",
    },
    CommandInfo {
        name: "tree",
        aliases: &["t"],
        usage: ":tree [DEPTH]",
        summary: "show the last counterexample tree, indented, folded below DEPTH (default 8)",
        example: ":tree 3",
    },
    CommandInfo {
        name: "node",
        aliases: &[],
        usage: ":node N",
        summary: "show tree node N: its knowledge set, variable copies, trace formulas over the copies (x#4), whether each is satisfiable, and a genuine counterexample's state",
        example: ":node 0",
    },
    CommandInfo {
        name: "simulate",
        aliases: &[],
        usage: ":simulate [STEPS]",
        summary: "run the verdict's certificate against the concrete game (as psg simulate does): each step's state, observation, memory state and what the controller knows of unseen inputs; 10 steps by default",
        example: ":simulate 6",
    },
    CommandInfo {
        name: "plot",
        aliases: &[],
        usage: ":plot FILE [X,Y]",
        summary: "draw a simulated run (20 steps, as psg simulate --svg does) as an SVG: the time series with the knowledge band of each unseen input, or with X,Y the trajectory in that plane",
        example: ":plot run.svg x,y",
    },
    CommandInfo {
        name: "why",
        aliases: &[],
        usage: ":why",
        summary: "explain the last iteration in words: what was infeasible and which predicates it gave",
        example: ":why",
    },
    CommandInfo {
        name: "sensors",
        aliases: &[],
        usage: ":sensors",
        summary: "list the predicates over inputs that are not always observed: what would have to become sensors",
        example: ":sensors",
    },
    CommandInfo {
        name: "design",
        aliases: &[],
        usage: ":design",
        summary: "run sensor design on the loaded model with its :observe edits (which sensors would make it realizable)",
        example: ":design",
    },
    CommandInfo {
        name: "observe",
        aliases: &["o"],
        usage: ":observe INPUT always | never | when FORMULA",
        summary: "change when an input is visible, then restart from the initial predicates",
        example: ":observe y when y >= 2",
    },
    CommandInfo {
        name: "pred",
        aliases: &[],
        usage: ":pred FORMULA",
        summary: "add the atoms of a formula over the current state as predicates",
        example: ":pred x < 7",
    },
    CommandInfo {
        name: "seed",
        aliases: &[],
        usage: ":seed",
        summary: "add the atoms of the winning region with every input observed (the symbolic engine's fixpoint) as predicates, as psg solve --seed-full-observation does",
        example: ":seed",
    },
    CommandInfo {
        name: "widening",
        aliases: &[],
        usage: ":widening [on|off]",
        summary: "show or set whether a family of bounds that refinement walks one step per iteration is added up to the bound that ends it (on by default; off is the paper's plain refinement, as psg solve --no-widening)",
        example: ":widening off",
    },
    CommandInfo {
        name: "reckoning",
        aliases: &[],
        usage: ":reckoning [on|off]",
        summary: "show or set whether inputs the system does not see but can work out from what it has seen (dead reckoning) are solved as observed (on by default; off solves the game as its sensors say, as psg solve --no-reckoning); setting it restarts the model",
        example: ":reckoning off",
    },
    CommandInfo {
        name: "sat",
        aliases: &[],
        usage: ":sat FORMULA",
        summary: "ask z3 whether a formula over the game's variables is satisfiable, with a model when it is",
        example: ":sat x >= 4 && x < 5",
    },
    CommandInfo {
        name: "export",
        aliases: &["e"],
        usage: ":export tree|game|strategy|certificate FILE",
        summary: "write the counterexample tree or abstract game as Graphviz DOT, the controller as JSON (the file psg solve --strategy writes), or the verdict's certificate (psg solve --certificate; check it with psg certify)",
        example: ":export game game.dot",
    },
    CommandInfo {
        name: "help",
        aliases: &["h", "?"],
        usage: ":help [COMMAND]",
        summary: "list the commands, or explain one with an example",
        example: ":help step",
    },
    CommandInfo {
        name: "quit",
        aliases: &["q", "exit"],
        usage: ":quit",
        summary: "leave the REPL (Ctrl-D does too)",
        example: ":quit",
    },
];

/// The command a name or alias means.
pub fn lookup(name: &str) -> Option<&'static CommandInfo> {
    let name = name.strip_prefix(':').unwrap_or(name);
    COMMANDS.iter().find(|info| info.name == name || info.aliases.contains(&name))
}

/// Why a line is not a command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CommandError {
    /// The line does not start with `:`.
    NotACommand,
    /// An unknown name, with the closest known one.
    Unknown { name: String, suggestion: Option<&'static str> },
    /// A known command with bad arguments.
    Usage { info: &'static str, problem: String },
}

impl fmt::Display for CommandError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CommandError::NotACommand => write!(f, "commands start with `:`; type :help for the list"),
            CommandError::Unknown { name, suggestion: Some(suggestion) } => {
                write!(f, "unknown command `:{name}`; did you mean `:{suggestion}`?")
            }
            CommandError::Unknown { name, suggestion: None } => {
                write!(f, "unknown command `:{name}`; type :help for the list")
            }
            CommandError::Usage { info, problem } => write!(f, "{problem}; usage: {info}"),
        }
    }
}

fn number(info: &'static CommandInfo, text: &str, what: &str) -> Result<usize, CommandError> {
    text.parse::<usize>()
        .map_err(|_| CommandError::Usage { info: info.usage, problem: format!("`{text}` is not a {what}") })
}

impl FromStr for Command {
    type Err = CommandError;

    fn from_str(line: &str) -> Result<Command, CommandError> {
        let line = line.trim();
        let Some(rest) = line.strip_prefix(':') else { return Err(CommandError::NotACommand) };
        let (name, argument) = match rest.find(char::is_whitespace) {
            Some(at) => (&rest[..at], rest[at..].trim()),
            None => (rest, ""),
        };
        let Some(info) = lookup(name) else {
            let names = COMMANDS.iter().map(|info| info.name);
            return Err(CommandError::Unknown {
                name: name.to_string(),
                suggestion: crate::diagnostic::closest(name, names),
            });
        };
        let usage = |problem: &str| CommandError::Usage { info: info.usage, problem: problem.to_string() };
        let no_argument = |command: Command| {
            if argument.is_empty() {
                Ok(command)
            } else {
                Err(usage(&format!(":{} takes no argument", info.name)))
            }
        };
        let required = |what: &str| {
            if argument.is_empty() {
                Err(usage(&format!(":{} needs {what}", info.name)))
            } else {
                Ok(argument.to_string())
            }
        };
        match info.name {
            "load" => Ok(Command::Load(required("a file")?)),
            "reload" => match argument {
                "" => Ok(Command::Reload(Edits::Keep)),
                "fresh" => Ok(Command::Reload(Edits::Drop)),
                other => Err(usage(&format!("`{other}` is not `fresh`"))),
            },
            "reset" => no_argument(Command::Reset),
            "engine" => match argument {
                "" => Ok(Command::Engine(None)),
                text => match crate::engine::EngineChoice::parse(text) {
                    Some(choice) => Ok(Command::Engine(Some(choice))),
                    None => Err(usage(&format!("`{text}` is not `auto`, `cegar` or `symbolic`"))),
                },
            },
            "step" => match argument {
                "" => Ok(Command::Step(1)),
                text => match number(info, text, "number of iterations")? {
                    0 => Err(usage("the number of iterations must be at least 1")),
                    n => Ok(Command::Step(n)),
                },
            },
            "run" => no_argument(Command::Run),
            "back" => no_argument(Command::Back),
            "preds" => no_argument(Command::Preds),
            "game" => no_argument(Command::Game),
            "state" => Ok(Command::State(number(info, &required("a knowledge-set id")?, "knowledge-set id")?)),
            "strategy" => no_argument(Command::Strategy),
            "tree" => match argument {
                "" => Ok(Command::Tree(None)),
                text => Ok(Command::Tree(Some(number(info, text, "depth")?))),
            },
            "node" => Ok(Command::Node(number(info, &required("a node id")?, "node id")?)),
            "why" => no_argument(Command::Why),
            "simulate" => match argument {
                "" => Ok(Command::Simulate(10)),
                text => Ok(Command::Simulate(number(info, text, "number of steps")?)),
            },
            "plot" => {
                let text = required("a file, and optionally two variables `x,y`")?;
                let mut words = text.split_whitespace();
                let file = words.next().unwrap_or_default().to_string();
                let plane = match (words.next(), words.next()) {
                    (None, _) => None,
                    (Some(pair), None) => match pair.split_once(',') {
                        Some((x, y)) if !x.trim().is_empty() && !y.trim().is_empty() => {
                            Some((x.trim().to_string(), y.trim().to_string()))
                        }
                        _ => return Err(usage("give the plane as two variables `x,y`")),
                    },
                    _ => return Err(usage("give a file and at most one `x,y`")),
                };
                Ok(Command::Plot { file, plane })
            }
            "sensors" => no_argument(Command::Sensors),
            "design" => no_argument(Command::Design),
            "observe" => {
                let text = required("an input and `always`, `never` or `when FORMULA`")?;
                let (var, how) = match text.find(char::is_whitespace) {
                    Some(at) => (&text[..at], text[at..].trim()),
                    None => (text.as_str(), ""),
                };
                let edit = match how {
                    "always" => ObserveEdit::Always,
                    "never" => ObserveEdit::Never,
                    _ => match how.strip_prefix("when") {
                        Some(formula) if formula.starts_with(char::is_whitespace) && !formula.trim().is_empty() => {
                            ObserveEdit::When(formula.trim().to_string())
                        }
                        _ => return Err(usage("after the input write `always`, `never` or `when FORMULA`")),
                    },
                };
                Ok(Command::Observe { var: var.to_string(), edit })
            }
            "pred" => Ok(Command::Pred(required("a formula")?)),
            "seed" => no_argument(Command::Seed),
            "widening" => match argument {
                "" => Ok(Command::Widening(None)),
                "on" => Ok(Command::Widening(Some(true))),
                "off" => Ok(Command::Widening(Some(false))),
                text => Err(usage(&format!("`{text}` is not `on` or `off`"))),
            },
            "reckoning" => match argument {
                "" => Ok(Command::Reckoning(None)),
                "on" => Ok(Command::Reckoning(Some(true))),
                "off" => Ok(Command::Reckoning(Some(false))),
                text => Err(usage(&format!("`{text}` is not `on` or `off`"))),
            },
            "sat" => Ok(Command::Sat(required("a formula")?)),
            "export" => {
                let text = required("what to export and a file")?;
                let mut words = text.split_whitespace();
                let kind = match words.next() {
                    Some("tree") => ExportKind::Tree,
                    Some("game") => ExportKind::Game,
                    Some("strategy") => ExportKind::Strategy,
                    Some("certificate") => ExportKind::Certificate,
                    _ => return Err(usage("export `tree`, `game`, `strategy` or `certificate`")),
                };
                match (words.next(), words.next()) {
                    (Some(file), None) => Ok(Command::Export { kind, file: file.to_string() }),
                    _ => Err(usage("give exactly one file")),
                }
            }
            "help" => match argument {
                "" => Ok(Command::Help(None)),
                text => Ok(Command::Help(Some(text.trim_start_matches(':').to_string()))),
            },
            _ => no_argument(Command::Quit),
        }
    }
}

/// Where the formula argument starts in a line, for commands that take one (`:pred`,
/// `:sat`, `:observe x when`): the frontend's validator and highlighter use it.
pub fn formula_start(line: &str) -> Option<usize> {
    let trimmed = line.trim_start();
    let offset = line.len() - trimmed.len();
    let rest = trimmed.strip_prefix(':')?;
    let name_end = rest.find(char::is_whitespace)?;
    let info = lookup(&rest[..name_end])?;
    let after_name = offset + 1 + name_end;
    let skip_space = |from: usize| from + (line[from..].len() - line[from..].trim_start().len());
    match info.name {
        "pred" | "sat" => Some(skip_space(after_name)),
        "observe" => {
            let at = line.find(" when ")?;
            Some(skip_space(at + " when".len()))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aliases_parse_to_the_same_command() {
        assert_eq!(":s".parse::<Command>(), Ok(Command::Step(1)));
        assert_eq!(":step 3".parse::<Command>(), Ok(Command::Step(3)));
        assert_eq!(":b".parse::<Command>(), Ok(Command::Back));
        assert_eq!(":t 2".parse::<Command>(), Ok(Command::Tree(Some(2))));
        assert_eq!(":engine".parse::<Command>(), Ok(Command::Engine(None)));
        assert_eq!(
            ":engine symbolic".parse::<Command>(),
            Ok(Command::Engine(Some(crate::engine::EngineChoice::Symbolic)))
        );
        assert_eq!(
            ":observe y when y >= 2".parse::<Command>(),
            Ok(Command::Observe { var: "y".to_string(), edit: ObserveEdit::When("y >= 2".to_string()) })
        );
    }

    #[test]
    fn bad_lines_say_why() {
        assert_eq!("step".parse::<Command>(), Err(CommandError::NotACommand));
        assert!(matches!(":stp".parse::<Command>(), Err(CommandError::Unknown { suggestion: Some("step"), .. })));
        assert!(matches!(":step x".parse::<Command>(), Err(CommandError::Usage { .. })));
        assert!(matches!(":engine fast".parse::<Command>(), Err(CommandError::Usage { .. })));
    }

    #[test]
    fn formula_arguments_are_found() {
        assert_eq!(formula_start(":sat  x > 1"), Some(6));
        assert_eq!(formula_start(":observe y when y > 1"), Some(16));
        assert_eq!(formula_start(":step 2"), None);
    }
}
