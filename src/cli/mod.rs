//! Command-line interface: the arguments of every command (clap) and one module per
//! command (`check`, `solve`, `sensors`, `certify`, `simulate`, `ir`, `fmt`, `import`, `lsp`;
//! `repl` is `psg::repl::terminal`), sharing `common`'s file reading, exit codes and
//! diagnostics printing. It reads files, calls the library, prints, and chooses the
//! exit code; it holds no logic of its own.

mod certify;
mod check;
mod common;
mod emit;
mod fmt;
mod import;
mod ir;
mod lsp;
mod progress;
mod sensors;
mod simulate;
mod solve;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand, ValueEnum};

/// The exit codes of `psg solve`, shown by `psg solve --help`.
const SOLVE_EXIT_CODES: &str = "\
Exit codes:
   0  realizable (the controller passed an independent check)
  10  unrealizable (a counterexample, replayed against the model)
  20  inconclusive (a limit was reached, z3 answered unknown, or refinement found nothing new)
   1  the model has errors
   2  the file cannot be read, or an output file cannot be written";

/// `psg --version`: psg's version and, on a second line, the Z3 release it runs with.
fn version_text() -> &'static str {
    static TEXT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TEXT.get_or_init(|| {
        let (major, minor, build) = psg::smt::z3_version();
        format!("{}\nz3 {major}.{minor}.{build}", env!("CARGO_PKG_VERSION"))
    })
}

#[derive(Parser)]
#[command(
    name = "psg",
    version = version_text(),
    about = "Partial-information reactive synthesis with abstraction refinement and sensor design"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Parse and type-check model files; print a summary per file or every diagnostic.
    Check {
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// `human` (default) or `json` (one JSON object per diagnostic per line, on stdout).
        #[arg(long, value_enum, default_value_t = Format::Human)]
        format: Format,
    },
    /// Decide whether the system can meet the specification with its sensors.
    #[command(after_help = SOLVE_EXIT_CODES)]
    Solve {
        file: PathBuf,
        /// Stop after this many iterations (inconclusive).
        #[arg(long, default_value_t = 100)]
        max_iterations: usize,
        /// Stop after this many seconds (inconclusive).
        #[arg(long, value_parser = parse_seconds)]
        timeout: Option<Duration>,
        /// Stop when an abstract game has more knowledge sets than this.
        #[arg(long, default_value_t = 200_000)]
        max_states: usize,
        /// Print one JSON document instead of text.
        #[arg(long)]
        json: bool,
        /// Print every iteration's report.
        #[arg(long, short)]
        verbose: bool,
        /// When realizable, write the controller (knowledge sets, letters, observations) as JSON to FILE.
        #[arg(long, value_name = "FILE")]
        strategy: Option<PathBuf>,
        /// Write the last abstract game (game.dot) and counterexample tree (tree.dot) into DIR.
        #[arg(long, value_name = "DIR")]
        dot: Option<PathBuf>,
        /// Build the whole reachable abstract game when the environment wins (slower): the game and
        /// counterexample tree the paper describes, rather than the part that shows the win.
        #[arg(long)]
        whole_game: bool,
        /// Start abstraction refinement from the atoms of the winning region with every input
        /// observed (the symbolic engine's fixpoint) as well as the initial predicates: fewer
        /// iterations on some games (the paper's case 1), slower on others.
        #[arg(long)]
        seed_full_observation: bool,
        /// Add only the predicates each counterexample gives, as the paper does: no widening of
        /// a family of bounds that refinement steps along (`x <= 1`, then `x <= 2`, ...) to the
        /// bound that ends it.
        #[arg(long)]
        no_widening: bool,
        /// Solve the game exactly as its sensors say: do not look for hidden inputs the system can
        /// work out from its observations (dead reckoning: a hidden input that starts at a known
        /// value and changes only in ways the system sees), which are otherwise treated as observed.
        #[arg(long)]
        no_reckoning: bool,
        /// Write the verdict's certificate (controller or counter-strategy, JSON) to FILE; check it
        /// again with `psg certify`.
        #[arg(long, value_name = "FILE")]
        certificate: Option<PathBuf>,
        /// Write the certificate's proof obligations as SMT-LIB 2 files into DIR, for another solver.
        #[arg(long, value_name = "DIR")]
        certificate_smt: Option<PathBuf>,
        /// When realizable, write the certificate's controller as code: `rust`, `c` or `python`, to OUT.
        #[arg(long, num_args = 2, value_names = ["LANG", "OUT"])]
        emit_controller: Vec<String>,
        /// Print every trace of a counterexample (by default the first, and how many more).
        #[arg(long)]
        all_traces: bool,
        /// Stop (inconclusive) when the process uses more memory than this many megabytes
        /// [default: half the machine's memory].
        #[arg(long, value_name = "MB", value_parser = clap::value_parser!(u64).range(1..=1 << 40))]
        max_memory: Option<u64>,
        /// Which engine decides the game: `symbolic` (the greatest fixpoint over concrete states; only
        /// when every input is `observe … always`), `cegar` (abstraction refinement, any game), or `auto`
        /// (symbolic where it applies).
        #[arg(long, value_enum, default_value_t = EngineArg::Auto)]
        engine: EngineArg,
        /// When realizable, do not look for a concrete state where the environment has no move (the
        /// warning's search takes at most 2 s, never past --timeout): for batch runs.
        #[arg(long)]
        no_dead_end_search: bool,
        /// How a state where the environment has no move reads: `env-loses` (no move is no
        /// transition, so the environment loses there; the verdict says when a win rests on
        /// it) or `system-loses` (such a state is unsafe, and a controller's certificate must
        /// show that the environment can always move).
        #[arg(long, value_enum, default_value_t = DeadEndsArg::EnvLoses)]
        dead_ends: DeadEndsArg,
    },
    /// Run the synthesized controller against the game, with environment moves from z3.
    #[command(after_help = simulate::EXIT_CODES)]
    Simulate(simulate::Args),
    /// Check a saved certificate against a model, from the model alone; say which obligation fails.
    #[command(after_help = certify::EXIT_CODES)]
    Certify {
        model: PathBuf,
        certificate: PathBuf,
        /// Give each solver call at most this many seconds (undecided beyond).
        #[arg(long, value_parser = parse_seconds)]
        timeout: Option<Duration>,
        /// Also write the proof obligations as SMT-LIB 2 files into DIR.
        #[arg(long, value_name = "DIR")]
        smt: Option<PathBuf>,
    },
    /// Print the lowered intermediate representation of a model.
    Ir { file: PathBuf },
    /// Step through abstraction refinement interactively (reads commands from stdin when it is not a terminal).
    Repl {
        file: Option<PathBuf>,
        /// Build the whole reachable abstract game when the environment wins (see `psg solve --whole-game`).
        #[arg(long)]
        whole_game: bool,
        /// The engine that :step runs (`:engine` changes it): abstraction refinement by
        /// default, since the REPL is for stepping through it.
        #[arg(long, value_enum, default_value_t = EngineArg::Cegar)]
        engine: EngineArg,
    },
    /// Print a model in canonical layout (comments kept).
    Fmt {
        file: PathBuf,
        /// Print nothing; exit 1 if the file is not already formatted.
        #[arg(long, conflicts_with = "write")]
        check: bool,
        /// Rewrite the file in place.
        #[arg(long)]
        write: bool,
    },
    /// Translate a reactive program game (`.rpg`, the rpgsolve/Issy format) into a psg model.
    Import {
        file: PathBuf,
        /// Write the model to OUT instead of printing it.
        #[arg(short = 'o', long = "output", value_name = "OUT")]
        output: Option<PathBuf>,
        /// How the game's step is split into psg's turns: `fused` (the environment's move applies the
        /// system's choice and picks the next inputs) or `update` (the system's move applies its choice
        /// as system updates); see docs/import.md.
        #[arg(long, value_enum, default_value_t = EncodingArg::Fused)]
        encoding: EncodingArg,
    },
    /// Run the language server (diagnostics, hover, rename, formatting, ...) on stdin and stdout.
    Lsp,
    /// Sensor design: which new sensors make an unrealizable model realizable (verified, minimal).
    #[command(after_help = sensors::EXIT_CODES)]
    Sensors {
        file: PathBuf,
        /// Stop each solve after this many iterations (inconclusive).
        #[arg(long, default_value_t = 100)]
        max_iterations: usize,
        /// Stop each solve after this many seconds (inconclusive).
        #[arg(long, value_parser = parse_seconds)]
        timeout: Option<Duration>,
        /// Stop the whole design after this many seconds (what is not done is reported as such).
        #[arg(long, value_parser = parse_seconds)]
        budget: Option<Duration>,
        /// Stop a solve when an abstract game has more knowledge sets than this.
        #[arg(long, default_value_t = 200_000)]
        max_states: usize,
        /// When the model is realizable, drop each observed input in turn to see which the
        /// controller needs, if it observes at most this many (one solve each).
        #[arg(long, value_name = "N", default_value_t = 6)]
        necessity_inputs: usize,
        /// Print the report as one JSON document.
        #[arg(long)]
        json: bool,
        /// Write the model with the chosen sensors added (formatted) to FILE.
        #[arg(long, value_name = "FILE")]
        emit_model: Option<PathBuf>,
    },
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    Human,
    Json,
}

/// `--dead-ends`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DeadEndsArg {
    EnvLoses,
    SystemLoses,
}

impl From<DeadEndsArg> for psg::certify::DeadEnds {
    fn from(rule: DeadEndsArg) -> Self {
        match rule {
            DeadEndsArg::EnvLoses => psg::certify::DeadEnds::EnvironmentLoses,
            DeadEndsArg::SystemLoses => psg::certify::DeadEnds::SystemLoses,
        }
    }
}

/// `psg import --encoding`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EncodingArg {
    Fused,
    Update,
}

impl From<EncodingArg> for psg::import::Encoding {
    fn from(encoding: EncodingArg) -> Self {
        match encoding {
            EncodingArg::Update => psg::import::Encoding::Update,
            EncodingArg::Fused => psg::import::Encoding::Fused,
        }
    }
}

/// `--engine`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EngineArg {
    Auto,
    Cegar,
    Symbolic,
}

impl From<EngineArg> for psg::engine::EngineChoice {
    fn from(engine: EngineArg) -> Self {
        match engine {
            EngineArg::Auto => psg::engine::EngineChoice::Auto,
            EngineArg::Cegar => psg::engine::EngineChoice::Cegar,
            EngineArg::Symbolic => psg::engine::EngineChoice::Symbolic,
        }
    }
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check { files, format } => check::check(&files, format),
        Command::Ir { file } => ir::ir(&file),
        Command::Solve {
            file,
            max_iterations,
            timeout,
            max_states,
            json,
            verbose,
            strategy,
            dot,
            whole_game,
            seed_full_observation,
            no_widening,
            no_reckoning,
            certificate,
            certificate_smt,
            emit_controller,
            all_traces,
            max_memory,
            engine,
            no_dead_end_search,
            dead_ends,
        } => {
            let limits = psg::engine::Limits { max_iterations, timeout, max_states };
            let emit_controller = match emit::parse(&emit_controller) {
                Ok(emit) => emit,
                Err(message) => return common::fail(&psg::failure::Failure::Usage(message)),
            };
            let options = solve::Options {
                json,
                verbose,
                strategy,
                dot,
                whole_game,
                seed_full_observation,
                widening: !no_widening,
                reckoning: !no_reckoning,
                certificate,
                certificate_smt,
                emit_controller,
                all_traces,
                max_memory: max_memory.map_or_else(psg::memory::default_limit_bytes, |mb| mb << 20),
                engine: engine.into(),
                dead_end_search: !no_dead_end_search,
                dead_ends: dead_ends.into(),
            };
            solve::solve(&file, limits, &options)
        }
        Command::Fmt { file, check, write } => fmt::fmt(&file, check, write),
        Command::Sensors { file, max_iterations, timeout, budget, max_states, necessity_inputs, json, emit_model } => {
            let design = psg::sensors::DesignOptions {
                limits: psg::engine::Limits { max_iterations, timeout, max_states },
                budget,
                max_necessity_inputs: necessity_inputs,
                ..psg::sensors::DesignOptions::default()
            };
            sensors::sensors(&file, &design, &sensors::Options { json, emit_model })
        }
        Command::Certify { model, certificate, timeout, smt } => {
            certify::certify(&model, &certificate, timeout, smt.as_deref())
        }
        Command::Simulate(args) => simulate::simulate(&args),
        Command::Repl { file, whole_game, engine } => {
            psg::repl::terminal::main(file.as_deref(), whole_game, engine.into())
        }
        Command::Import { file, output, encoding } => import::import(&file, output.as_deref(), encoding.into()),
        Command::Lsp => lsp::lsp(),
    }
}

/// The longest time limit accepted: a year. Longer is no limit in practice, and a
/// deadline computed from a much larger one overflows the clock.
const MAX_SECONDS: f64 = 365.0 * 24.0 * 3600.0;

/// Parses a time limit in seconds: a finite, non-negative number of at most a year.
fn parse_seconds(text: &str) -> Result<Duration, String> {
    let value: f64 = text.trim().parse().map_err(|_| format!("`{text}` is not a number of seconds"))?;
    if !value.is_finite() || value < 0.0 {
        return Err(format!("`{text}` is not a non-negative number of seconds"));
    }
    if value > MAX_SECONDS {
        return Err(format!("`{text}` seconds is more than a year ({MAX_SECONDS} s), the longest limit accepted"));
    }
    Duration::try_from_secs_f64(value).map_err(|error| format!("`{text}`: {error}"))
}
