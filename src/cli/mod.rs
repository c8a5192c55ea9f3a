//! Command-line interface: `psg check`, `psg solve`, `psg ir`, `psg fmt`. It reads files, calls
//! the library, prints, and chooses the exit code; it holds no logic of its own.

mod certify;
mod emit;
mod sensors;
mod simulate;
mod solve;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand, ValueEnum};

use psg::check::check_source;
use psg::diagnostic::{render, render_json, Colour, Diagnostic, Severity};
use psg::ir::{print_game, Game};
use psg::syntax::format::format_source;
use psg::{err, errln, out, outln};

/// Exit code when the input had errors.
const EXIT_DIAGNOSTICS: u8 = 1;
/// Exit code when psg could not do its job (unreadable file, bad usage).
const EXIT_FAILURE: u8 = 2;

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
        Command::Check { files, format } => check(&files, format),
        Command::Ir { file } => ir(&file),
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
            certificate,
            certificate_smt,
            emit_controller,
            all_traces,
            max_memory,
            engine,
        } => {
            let limits = psg::engine::Limits { max_iterations, timeout, max_states };
            let emit_controller = match emit::parse(&emit_controller) {
                Ok(emit) => emit,
                Err(message) => {
                    errln!("error: {message}");
                    return ExitCode::from(EXIT_FAILURE);
                }
            };
            let options = solve::Options {
                json,
                verbose,
                strategy,
                dot,
                whole_game,
                certificate,
                certificate_smt,
                emit_controller,
                all_traces,
                max_memory: max_memory.map_or_else(psg::memory::default_limit_bytes, |mb| mb << 20),
                engine: engine.into(),
            };
            solve::solve(&file, limits, &options)
        }
        Command::Fmt { file, check, write } => fmt(&file, check, write),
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
        Command::Repl { file, whole_game } => psg::repl::terminal::main(file.as_deref(), whole_game),
        Command::Lsp => match psg::lsp::run_stdio() {
            Ok(()) => ExitCode::SUCCESS,
            Err(error) => {
                errln!("psg lsp: {error}");
                ExitCode::from(EXIT_FAILURE)
            }
        },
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

fn colour() -> Colour {
    if std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none() {
        Colour::Terminal
    } else {
        Colour::Plain
    }
}

fn read(path: &Path) -> Result<String, ExitCode> {
    std::fs::read_to_string(path).map_err(|error| {
        errln!("error: cannot read {}: {error}", path.display());
        ExitCode::from(EXIT_FAILURE)
    })
}

fn report(diagnostics: &[Diagnostic], path: &Path, source: &str, format: Format) {
    let name = path.display().to_string();
    match format {
        Format::Human => err!("{}", render(diagnostics, &name, source, colour())),
        Format::Json => out!("{}", render_json(diagnostics, &name, source)),
    }
}

fn summary(game: &Game) -> String {
    let inputs = game.inputs().count();
    let outputs = game.outputs().count();
    let plural = |n: usize, word: &str| format!("{n} {word}{}", if n == 1 { "" } else { "s" });
    format!(
        "game {}: {}, {}, {}, {}, {}",
        game.name,
        plural(inputs, "input"),
        plural(outputs, "output"),
        plural(game.alphabet.len(), "letter"),
        plural(game.environment.len(), "environment branch").replace("branchs", "branches"),
        plural(game.specs.len(), "spec"),
    )
}

fn check(files: &[PathBuf], format: Format) -> ExitCode {
    let mut worst = 0u8;
    for path in files {
        let source = match read(path) {
            Ok(source) => source,
            Err(_) => {
                worst = EXIT_FAILURE;
                continue;
            }
        };
        let started = Instant::now();
        let (parsed, mut checked) = check_source(&source);
        if let (Some(game), false) = (&checked.game, checked.has_errors()) {
            checked.diagnostics.extend(psg::certify::model_warnings(&parsed, game));
        }
        let elapsed = started.elapsed();
        report(&checked.diagnostics, path, &source, format);
        let warnings = checked.diagnostics.iter().filter(|d| d.severity == Severity::Warning).count();
        let errors = checked.diagnostics.len() - warnings;
        match &checked.game {
            Some(game) if errors == 0 => {
                if format == Format::Human {
                    let warned = match warnings {
                        0 => String::new(),
                        1 => " with 1 warning".to_string(),
                        n => format!(" with {n} warnings"),
                    };
                    outln!("{}: ok{warned} ({}; {:.1} ms)", path.display(), summary(game), elapsed.as_secs_f64() * 1e3);
                }
            }
            _ => {
                if format == Format::Human {
                    errln!("{}: {errors} error{}", path.display(), if errors == 1 { "" } else { "s" });
                }
                worst = worst.max(EXIT_DIAGNOSTICS);
            }
        }
    }
    ExitCode::from(worst)
}

fn ir(path: &Path) -> ExitCode {
    let source = match read(path) {
        Ok(source) => source,
        Err(code) => return code,
    };
    let (_, checked) = check_source(&source);
    report(&checked.diagnostics, path, &source, Format::Human);
    match checked.game {
        Some(game) => {
            out!("{}", print_game(&game));
            ExitCode::SUCCESS
        }
        None => ExitCode::from(EXIT_DIAGNOSTICS),
    }
}

fn fmt(path: &Path, check: bool, write: bool) -> ExitCode {
    let source = match read(path) {
        Ok(source) => source,
        Err(code) => return code,
    };
    let formatted = match format_source(&source) {
        Ok(formatted) => formatted,
        Err(diagnostics) => {
            report(&diagnostics, path, &source, Format::Human);
            return ExitCode::from(EXIT_DIAGNOSTICS);
        }
    };
    if check {
        if formatted == source {
            return ExitCode::SUCCESS;
        }
        errln!("{} is not formatted; run `psg fmt --write {}`", path.display(), path.display());
        return ExitCode::from(EXIT_DIAGNOSTICS);
    }
    if write {
        if formatted != source {
            // Atomically: on a full disk the user's model stays as it was.
            if let Err(error) = psg::output::write_atomically(path, formatted.as_bytes()) {
                errln!("error: cannot write {}: {error}", path.display());
                return ExitCode::from(EXIT_FAILURE);
            }
        }
        return ExitCode::SUCCESS;
    }
    out!("{formatted}");
    ExitCode::SUCCESS
}
