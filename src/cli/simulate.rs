//! `psg simulate`: solves a model, then runs the certificate's controller against the
//! concrete game (or replays the counterexample) and prints each step as soon as it is
//! computed: the state, the observation, the memory state and what the controller
//! knows of the inputs it does not see (see `psg::simulate`). `--timeout` bounds
//! solving and the run together.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::ValueEnum;
use serde_json::json;

use psg::check::check_source;
use psg::codegen::Output;
use psg::engine::{Engine, Limits, Verdict};
use psg::ir::{Game, Player, VarId};
use psg::simulate::{show_interval, show_value, EnvironmentPolicy, Options, Outcome, Run, Step};
use psg::{errln, out, outln};

use psg::failure::Failure;

use super::common::{print_diagnostics, print_failure, read, refuse_inputs_as_outputs, EXIT_DIAGNOSTICS, EXIT_FAILURE};

pub const EXIT_CODES: &str = "\
Exit codes:
   0  the run shows the verdict: realizable and every step safe, or unrealizable and the
      counterexample ends lost
   3  the run contradicts the verdict: an unsafe state (or a controller error) while the
      controller claims to win, or a counterexample that does not end lost
  20  no verdict to simulate (inconclusive), z3 answered unknown during the run, or the
      time limit (--timeout) ended the run
   1  the model has errors
   2  the file cannot be read, the --svg file cannot be written or is the model";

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
    /// Stop after this many seconds, solving and simulating together: an inconclusive
    /// verdict, or a run ended by the time limit after the steps it printed.
    #[arg(long, value_parser = super::parse_seconds)]
    timeout: Option<std::time::Duration>,
}

pub fn simulate(args: &Args) -> ExitCode {
    let started = Instant::now();
    let source = match read(&args.file) {
        Ok(source) => source,
        Err(code) => return code,
    };
    if let Err(code) = refuse_inputs_as_outputs(&args.svg, &[&args.file]) {
        return code;
    }
    // The picture asked for is drawn even when nobody reads stdout (`| true`).
    if args.svg.is_some() {
        psg::output::keep_going_when_stdout_fails();
    }
    let (parsed, checked) = check_source(&source);
    print_diagnostics(&checked.diagnostics, &args.file, &source);
    let Some(game) = checked.game else { return ExitCode::from(EXIT_DIAGNOSTICS) };
    let timeout = args.timeout;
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
        deadline: timeout.and_then(|timeout| started.checked_add(timeout)),
        ..Options::default()
    };
    let game = &engine.game;
    let trace = psg::simulate::replayed_trace(certificate, &options);
    let realizable = matches!(certificate.evidence, psg::certify::Evidence::Realizable { .. });
    if args.json {
        // One document, written as the steps come: the head, each step, the ending.
        outln!("{{");
        outln!("  \"verdict\": {},", json!(if realizable { "realizable" } else { "unrealizable" }));
        outln!("  \"trace\": {},", json!(trace));
        out!("  \"steps\": [");
    } else {
        match trace {
            Some(trace) => outln!("{}: unrealizable; replaying run {trace} of the counterexample", args.file.display()),
            None if !realizable => {
                outln!("{}: unrealizable; the counterexample has no run to replay", args.file.display())
            }
            // Under partial information the controller's memory states are the ranking:
            // run alone, it reaches the goal.
            None if matches!(certificate.reach, Some(psg::certify::Reach::MemoryRanks { .. })) => outln!(
                "{}: realizable; the certificate's controller against the game (its ranked memory states lead it to the goal)",
                args.file.display()
            ),
            None if !game.is_safety() => outln!(
                "{}: realizable; the certificate's controller against the game (it keeps the play safe; the strategy down its ranking or layers, which meets the {} goal, is not simulated)",
                args.file.display(),
                game.objective.name()
            ),
            None => outln!("{}: realizable; the certificate's controller against the game", args.file.display()),
        }
    }
    // The picture needs every step; the printout none once it is printed.
    let mut kept = Vec::new();
    let mut index = 0;
    let ending = psg::simulate::simulate_each(game, certificate, &options, &mut |step| {
        if args.json {
            let text = serde_json::to_string_pretty(&step_json(game, &step)).unwrap_or_default();
            out!("{}\n    {}", if index == 0 { "" } else { "," }, text.replace('\n', "\n    "));
        } else {
            out!("{}", psg::simulate::step_text(game, index, &step));
        }
        index += 1;
        if args.svg.is_some() {
            kept.push(step);
        }
    });
    let outcome = match ending.outcome {
        Outcome::TimeLimit => format!(
            "the time limit ({} s, --timeout) ended the run after {} step{}",
            timeout.map_or(0.0, |timeout| timeout.as_secs_f64()),
            ending.steps,
            if ending.steps == 1 { "" } else { "s" }
        ),
        ref other => psg::simulate::outcome_text(other),
    };
    if args.json {
        outln!("{}],", if index == 0 { "" } else { "\n  " });
        outln!("  \"outcome\": {},", json!(outcome));
        outln!("  \"agrees_with_verdict\": {}", json!(ending.outcome.agrees_with_verdict()));
        outln!("}}");
    } else {
        outln!("{outcome}");
    }
    let run = Run { realizable: ending.realizable, steps: kept, outcome: ending.outcome, trace: ending.trace };
    if let Some(out) = &args.svg {
        let svg = match picture(game, &run, args) {
            Ok(svg) => svg,
            Err(message) => {
                errln!("error: {message}");
                return ExitCode::from(EXIT_FAILURE);
            }
        };
        if let Err(error) = psg::output::write_atomically(out, svg.as_bytes()) {
            print_failure(&Failure::unwritable(out, error));
            return ExitCode::from(EXIT_FAILURE);
        }
    }
    ExitCode::from(match run.outcome {
        _ if run.outcome.agrees_with_verdict() => 0,
        Outcome::Unknown(_) | Outcome::TimeLimit => 20,
        _ => 3,
    })
}

fn turn_name(turn: Player) -> &'static str {
    match turn {
        Player::System => "system",
        Player::Environment => "environment",
    }
}

/// One step as the JSON document's `steps` have it.
fn step_json(game: &Game, step: &Step) -> serde_json::Value {
    let values: serde_json::Map<String, serde_json::Value> = step
        .values
        .iter()
        .enumerate()
        .map(|(index, value)| (game.variables[index].name.clone(), json!(show_value(game, VarId(index), value))))
        .collect();
    let knowledge: Vec<serde_json::Value> =
        step.knowledge.iter().map(|k| json!({ "input": game.var(k.var).name, "interval": show_interval(k) })).collect();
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
}

/// The run's picture (`--svg`, `--plot`).
fn picture(game: &Game, run: &Run, args: &Args) -> Result<String, String> {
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
    Ok(svg)
}
