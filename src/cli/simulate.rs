//! `psg simulate`: solves a model, then runs the certificate's controller against the
//! concrete game (or replays the counterexample) and prints each step: the state, the
//! observation, the memory state and what the controller knows of the inputs it does
//! not see (see `psg::simulate`).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::ValueEnum;
use serde_json::json;

use psg::check::check_source;
use psg::codegen::Output;
use psg::engine::{Engine, Limits, Verdict};
use psg::ir::{Game, Player, VarId};
use psg::simulate::{show_interval, show_value, EnvironmentPolicy, Options, Outcome, Run};
use psg::{errln, out, outln};

use super::common::{print_diagnostics, read, EXIT_DIAGNOSTICS, EXIT_FAILURE};

pub const EXIT_CODES: &str = "\
Exit codes:
   0  the run shows the verdict: realizable and every step safe, or unrealizable and the
      counterexample ends lost
   3  the run contradicts the verdict: an unsafe state (or a controller error) while the
      controller claims to win, or a counterexample that does not end lost
  20  no verdict to simulate (inconclusive), or z3 answered unknown during the run
   1  the model has errors
   2  the file cannot be read";

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Environment {
    /// Varied moves: branches in a seeded random order, successors near seeded random targets.
    Random,
    /// Moves into the unsafe set when there are any, far-reaching moves otherwise.
    Adversarial,
}

#[derive(clap::Args)]
pub struct Args {
    file: PathBuf,
    /// States to visit (moves of either player).
    #[arg(long, default_value_t = 20)]
    steps: usize,
    /// Seed of the environment's choices (and of which counterexample run is replayed).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// How the environment picks its moves.
    #[arg(long = "env", value_enum, default_value_t = Environment::Random)]
    environment: Environment,
    /// Print one JSON document instead of text.
    #[arg(long)]
    json: bool,
    /// Draw the run as SVG into OUT: a time series of the numeric variables, with the
    /// knowledge interval of each unseen input as a band (or, with --plot, a trajectory).
    #[arg(long, value_name = "OUT")]
    svg: Option<PathBuf>,
    /// With --svg: draw the trajectory in the plane of two numeric variables, `x,y`.
    #[arg(long, value_name = "X,Y", requires = "svg")]
    plot: Option<String>,
    /// Stop solving after this many iterations (inconclusive).
    #[arg(long, default_value_t = 100)]
    max_iterations: usize,
    /// Stop solving after this many seconds (inconclusive).
    #[arg(long)]
    timeout: Option<f64>,
}

pub fn simulate(args: &Args) -> ExitCode {
    let source = match read(&args.file) {
        Ok(source) => source,
        Err(code) => return code,
    };
    let (parsed, checked) = check_source(&source);
    print_diagnostics(&checked.diagnostics, &args.file, &source);
    let Some(game) = checked.game else { return ExitCode::from(EXIT_DIAGNOSTICS) };
    let timeout = args.timeout.and_then(|seconds| std::time::Duration::try_from_secs_f64(seconds).ok());
    let limits = Limits { max_iterations: args.max_iterations, timeout, ..Limits::default() };
    let mut engine = Engine::new(game, limits);
    // The certificate simulated is one checked against the model as written too.
    engine.as_written = Some(psg::check::reference::lower_as_written(&parsed.model).map_err(|error| error.to_string()));
    let verdict = engine.run();
    let Some(certificate) = &engine.certificate else {
        let reason = match &verdict {
            Verdict::Inconclusive(reason) => reason.to_string(),
            other => other.name().to_string(),
        };
        errln!("{}: nothing to simulate: {reason}", args.file.display());
        return ExitCode::from(20);
    };
    let options = Options {
        steps: args.steps,
        seed: args.seed,
        environment: match args.environment {
            Environment::Random => EnvironmentPolicy::Random,
            Environment::Adversarial => EnvironmentPolicy::Adversarial,
        },
        ..Options::default()
    };
    let run = psg::simulate::simulate(&engine.game, certificate, &options);
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&run_json(&engine.game, &run)).unwrap_or_default());
    } else {
        print_run(&engine.game, &run, &args.file.display().to_string());
    }
    if let Some(out) = &args.svg {
        if let Err(message) = picture(&engine.game, &run, args, out) {
            errln!("error: {message}");
            return ExitCode::from(EXIT_FAILURE);
        }
    }
    ExitCode::from(match run.outcome {
        _ if run.outcome.agrees_with_verdict() => 0,
        Outcome::Unknown(_) => 20,
        _ => 3,
    })
}

fn turn_name(turn: Player) -> &'static str {
    match turn {
        Player::System => "system",
        Player::Environment => "environment",
    }
}

fn print_run(game: &Game, run: &Run, file: &str) {
    match run.trace {
        Some(trace) => outln!("{file}: unrealizable; replaying run {trace} of the counterexample"),
        None => outln!("{file}: realizable; the certificate's controller against the game"),
    }
    out!("{}", psg::simulate::run_text(game, run));
}

fn run_json(game: &Game, run: &Run) -> serde_json::Value {
    let steps: Vec<serde_json::Value> = run
        .steps
        .iter()
        .map(|step| {
            let values: serde_json::Map<String, serde_json::Value> = step
                .values
                .iter()
                .enumerate()
                .map(|(index, value)| {
                    (game.variables[index].name.clone(), json!(show_value(game, VarId(index), value)))
                })
                .collect();
            let knowledge: Vec<serde_json::Value> = step
                .knowledge
                .iter()
                .map(|k| json!({ "input": game.var(k.var).name, "interval": show_interval(k) }))
                .collect();
            json!({
                "turn": turn_name(step.turn),
                "values": values,
                "observation": step.observation,
                "memory_state": step.memory,
                "output": match &step.output {
                    Some(Output::Move(letter)) => json!(letter),
                    Some(Output::Wait) => json!("wait"),
                    None => serde_json::Value::Null,
                },
                "knowledge": knowledge,
                "unsafe": step.unsafe_state,
            })
        })
        .collect();
    json!({
        "verdict": if run.realizable { "realizable" } else { "unrealizable" },
        "trace": run.trace,
        "outcome": psg::simulate::outcome_text(&run.outcome),
        "agrees_with_verdict": run.outcome.agrees_with_verdict(),
        "steps": steps,
    })
}

/// Writes the run's picture (`--svg`, `--plot`).
fn picture(game: &Game, run: &Run, args: &Args, out: &std::path::Path) -> Result<(), String> {
    let title = format!("{}: {}", game.name, psg::simulate::outcome_text(&run.outcome));
    let svg = match &args.plot {
        Some(pair) => {
            let names: Vec<&str> = pair.split(',').map(str::trim).collect();
            let [x, y] = names.as_slice() else {
                return Err(format!("--plot wants two variables `x,y`, not `{pair}`"));
            };
            let var = |name: &str| {
                game.var_named(name).ok_or_else(|| format!("--plot: `{name}` is not a variable of the model"))
            };
            psg::simulate::picture::trajectory(game, run, var(x)?, var(y)?, &title)?
        }
        None => psg::simulate::picture::time_series(game, run, &[], &title)?,
    };
    psg::output::write_atomically(out, svg.as_bytes())
        .map_err(|error| format!("cannot write {}: {error}", out.display()))
}
