//! Closed-loop simulation: every fast realizable example's controller runs against the
//! game with random and adversarial environments and never meets an unsafe state;
//! every fast unrealizable example's counterexample is replayed into the unsafe set; a
//! controller that does not win is caught; the knowledge intervals are exact.

use psg::certify::Evidence;
use psg::ir::{Formula, Player};
use psg::simulate::{show_interval, simulate, EnvironmentPolicy, Options, Outcome};
use psg::smt::Extreme;

use super::codegen::{scratch, solved, REALIZABLE};
use super::{psg, text, BLIND};

const UNREALIZABLE: [&str; 3] =
    ["examples/sensors/band.psg", "examples/sensors/hopeless.psg", "examples/sensors/local.psg"];

#[test]
fn realizable_examples_stay_safe_against_random_and_adversarial_environments() {
    for model in REALIZABLE {
        let (game, certificate, _) = solved(model);
        for (seed, environment) in
            [(0, EnvironmentPolicy::Random), (7, EnvironmentPolicy::Random), (1, EnvironmentPolicy::Adversarial)]
        {
            let run = simulate(&game, &certificate, &Options { steps: 30, seed, environment, ..Options::default() });
            assert!(
                matches!(run.outcome, Outcome::Safe | Outcome::EnvironmentStuck),
                "{model} seed {seed}: {:?} after {} steps",
                run.outcome,
                run.steps.len()
            );
            assert!(run.steps.iter().all(|step| !step.unsafe_state), "{model}: an unsafe step");
            if run.outcome == Outcome::Safe {
                assert_eq!(run.steps.len(), 30, "{model}: a safe run has every step");
            }
            assert!(run.steps.iter().all(|step| step.memory.is_some()), "{model}: every step has a memory state");
        }
    }
}

#[test]
fn random_runs_depend_on_the_seed_and_repeat_for_one_seed() {
    let (game, certificate, _) = solved("examples/threshold_when.psg");
    let run = |seed| simulate(&game, &certificate, &Options { steps: 20, seed, ..Options::default() });
    assert_eq!(run(3), run(3));
    let values = |seed| run(seed).steps.into_iter().map(|step| step.values).collect::<Vec<_>>();
    assert!((0..5).any(|seed| values(seed) != values(seed + 5)), "every seed gives the same run");
}

#[test]
fn unrealizable_examples_replay_their_counterexample_into_the_unsafe_set() {
    let dir = scratch("blind");
    let blind = dir.join("blind.psg");
    std::fs::write(&blind, BLIND).expect("writes the model");
    let mut models: Vec<String> = UNREALIZABLE.iter().map(|m| m.to_string()).collect();
    models.push(blind.display().to_string());
    for model in &models {
        let (game, certificate, _) = solved(model);
        let Evidence::Unrealizable { counter_strategy: Some(counter_strategy), .. } = &certificate.evidence else {
            panic!("{model} is realizable")
        };
        for seed in 0..counter_strategy.traces.len() as u64 {
            let run = simulate(&game, &certificate, &Options { seed, ..Options::default() });
            assert_eq!(run.outcome, Outcome::CounterexampleLost, "{model} trace {seed}");
            let last = run.steps.last().expect("a run has steps");
            let stuck = last.turn == Player::System
                && game.system_guards.iter().all(|guard| {
                    !psg::ir::eval::eval_formula(guard, &psg::ir::eval::Valuation::current(&last.values, last.turn))
                });
            assert!(last.unsafe_state || stuck, "{model}: the replayed run ends safe");
            assert!(run.steps[..run.steps.len() - 1].iter().all(|step| !step.unsafe_state));
        }
    }
}

#[test]
fn a_controller_that_does_not_win_is_caught_with_its_trace() {
    let (game, mut certificate, _) = solved("examples/paper/example2.psg");
    let Evidence::Realizable { controller } = &mut certificate.evidence else { panic!("not realizable") };
    // Always right, and keys that ignore x (the first edge is always taken): x goes
    // 4, 6, 8, 10, and x >= 9 is unsafe.
    for state in &mut controller.states {
        if state.letter.is_some() {
            state.letter = Some("right".to_string());
        }
        for edge in &mut state.successors {
            edge.observation.facts.clear();
        }
    }
    for edge in &mut controller.initial {
        edge.observation.facts.clear();
    }
    let run = simulate(&game, &certificate, &Options::default());
    assert_eq!(run.outcome, Outcome::UnsafeReached);
    assert!(!run.outcome.agrees_with_verdict());
    assert!(run.steps.last().is_some_and(|step| step.unsafe_state));
    assert!(run.steps.len() > 1, "the trace leading there is kept");
}

#[test]
fn knowledge_intervals_are_exact_bounds_of_the_memory_state() {
    psg::smt::in_fresh_context(|| {
        let (game, _, _) = solved("examples/threshold_when.psg");
        let y = game.var_named("y").expect("y");
        let x = game.var_named("x").expect("x");
        let term = |var| psg::ir::Term::Var(var, psg::ir::Time::Current);
        let constant = |text: &str| psg::ir::Term::Const(text.parse().expect("a number"));
        let compare = |op, var, value: &str| Formula::Compare(op, term(var), constant(value));
        use psg::ir::Comparison::{Ge, Le, Lt};
        let band = Formula::and([compare(Ge, y, "2.5"), compare(Lt, y, "4")]);
        let (low, high) = psg::smt::extremes(&game, &band, Player::System, y, None).expect("bounded");
        assert_eq!(
            (low, high),
            (Extreme::Attained("2.5".parse().expect("n")), Extreme::Approached("4".parse().expect("n")))
        );
        // Through another variable: y <= x && x <= 3 bounds y above by 3, attained.
        let linked = Formula::and([Formula::Compare(Le, term(y), term(x)), compare(Le, x, "3")]);
        let (low, high) = psg::smt::extremes(&game, &linked, Player::System, y, None).expect("has states");
        assert_eq!((low, high), (Extreme::Unbounded, Extreme::Attained("3".parse().expect("n"))));
        let empty = Formula::and([compare(Ge, y, "5"), compare(Le, y, "4")]);
        assert_eq!(psg::smt::extremes(&game, &empty, Player::System, y, None), None);
        let knowledge = psg::simulate::Knowledge {
            var: y,
            low: Extreme::Approached("-4".parse().expect("n")),
            high: Extreme::Attained("2.5".parse().expect("n")),
        };
        assert_eq!(show_interval(&knowledge), "(-4, 2.5]");
    })
}

#[test]
fn psg_simulate_prints_states_observations_memory_and_knowledge() {
    let output = psg(&["simulate", "examples/paper/example2.psg", "--steps", "6"]);
    let said = text(&output.stdout);
    assert_eq!(output.status.code(), Some(0), "{said}{}", text(&output.stderr));
    assert!(said.contains("step 0 (system): x=4 y=3 u=right"), "{said}");
    assert!(said.contains("observed: 4 right system"), "{said}");
    assert!(said.contains("memory state 0, plays right"), "{said}");
    assert!(said.contains("knows y in (-4, 4)"), "{said}");
    assert!(said.contains("every state safe"), "{said}");

    let output = psg(&["simulate", "examples/sensors/hopeless.psg", "--json", "--env", "adversarial"]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let document: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON");
    assert_eq!(document["verdict"], "unrealizable");
    assert_eq!(document["agrees_with_verdict"], true);
    let steps = document["steps"].as_array().expect("steps");
    assert_eq!(steps.last().map(|step| step["unsafe"].clone()), Some(serde_json::Value::Bool(true)));
}

/// Renders an SVG file with resvg; the pixels as RGBA.
fn render(svg: &std::path::Path) -> (u32, u32, Vec<u8>) {
    let text = std::fs::read_to_string(svg).unwrap_or_else(|error| panic!("{}: {error}", svg.display()));
    let tree = resvg::usvg::Tree::from_str(&text, &resvg::usvg::Options::default()).expect("the SVG parses");
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).expect("a non-empty picture");
    resvg::render(&tree, resvg::tiny_skia::Transform::default(), &mut pixmap.as_mut());
    (size.width(), size.height(), pixmap.data().to_vec())
}

/// Pixels within 4 of `colour` on every channel.
fn count(pixels: &[u8], colour: (u8, u8, u8)) -> usize {
    pixels
        .chunks(4)
        .filter(|p| {
            p[0].abs_diff(colour.0) <= 4 && p[1].abs_diff(colour.1) <= 4 && p[2].abs_diff(colour.2) <= 4 && p[3] == 255
        })
        .count()
}

/// Whether the SVG text element whose content is `label` starts right of `plot_width`
/// (the legend has a column of its own, so it never covers the data).
fn legend_right_of(svg: &str, label: &str, plot_width: u32) -> bool {
    let Some(at) = svg.find(&format!(">\n{label}\n<")).or_else(|| svg.find(&format!(">{label}<"))) else {
        return false;
    };
    let element = &svg[svg[..at].rfind("<text").unwrap_or(0)..at];
    let x = element.split("x=\"").nth(1).and_then(|rest| rest.split('"').next()).and_then(|x| x.parse::<f64>().ok());
    x.is_some_and(|x| x > f64::from(plot_width))
}

/// The colour of a band of palette colour `index` over white (20% opaque).
fn band(index: usize) -> (u8, u8, u8) {
    let colour = psg::simulate::picture::colour(index);
    let blend = |c: u8| (0.8 * 255.0 + 0.2 * f64::from(c)).round() as u8;
    (blend(colour.0), blend(colour.1), blend(colour.2))
}

#[test]
fn psg_simulate_draws_the_run_with_the_knowledge_band_of_the_hidden_input() {
    let dir = scratch("svg");
    let picture = dir.join("room.svg");
    let output =
        psg(&["simulate", "examples/paper/example2.psg", "--steps", "12", "--svg", &picture.display().to_string()]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let (width, height, pixels) = render(&picture);
    let drawn = pixels.chunks(4).filter(|p| p[0] < 250 || p[1] < 250 || p[2] < 250).count();
    assert!(drawn > (width * height / 50) as usize, "the picture is nearly empty ({drawn} pixels drawn)");
    // y (the second numeric variable) is never observed: its band, (-4, 4) at every
    // step, covers a large part of the plot. x is observed and has no band.
    let y_band = count(&pixels, band(1));
    assert!(y_band > 10_000, "no knowledge band for y ({y_band} pixels)");
    assert!(count(&pixels, band(0)) < 1_000, "a band for the observed x");

    // A model whose only input is observed has no band at all.
    let guarded = dir.join("guarded.svg");
    let output = psg(&["simulate", "examples/guarded.psg", "--steps", "12", "--svg", &guarded.display().to_string()]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let (_, _, pixels) = render(&guarded);
    assert!(count(&pixels, band(0)) < 1_000, "a band for the observed temp");

    let plane = dir.join("plane.svg");
    let output =
        psg(&["simulate", "examples/paper/example2.psg", "--svg", &plane.display().to_string(), "--plot", "x,y"]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let (width, height, pixels) = render(&plane);
    let trajectory = count(&pixels, {
        let c = psg::simulate::picture::colour(0);
        (c.0, c.1, c.2)
    });
    assert!(trajectory > 20, "no trajectory drawn in {width}x{height}");
    // The unsafe region x >= 9 || y >= 4 || x <= -1 || y <= -4 is shaded red (15%
    // over white; darker where two half-planes overlap).
    let shaded = count(&pixels, (255, 217, 217));
    assert!(shaded > 5_000, "no unsafe region drawn ({shaded} pixels)");
    let svg = std::fs::read_to_string(&plane).unwrap_or_default();
    assert!(svg.contains("unsafe states (the specification)"), "the shaded region is not named in a legend");
    assert!(legend_right_of(&svg, "the run in (x, y)", 640), "the plane's legend is not beside the plot");
    let svg = std::fs::read_to_string(&picture).unwrap_or_default();
    assert!(svg.contains("y: what the controller knows"), "the band is not named in the legend");
    assert!(legend_right_of(&svg, "y: what the controller knows", 900), "the legend covers the plot");
    let output = psg(&["simulate", "examples/paper/example2.psg", "--svg", "x.svg", "--plot", "x,nope"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(text(&output.stderr).contains("`nope` is not a variable"));
}

/// The REPL's `:plot` draws what `psg simulate --svg` draws: the knowledge band of the
/// hidden y is there, and with `x,y` the trajectory.
#[test]
fn the_repl_plots_a_simulated_run() {
    let dir = scratch("repl-plot");
    let (series, plane) = (dir.join("series.svg"), dir.join("plane.svg"));
    let script = format!(
        ":load examples/paper/example2.psg\n:run\n:plot {}\n:plot {} x,y\n:plot {} x\n",
        series.display(),
        plane.display(),
        dir.join("bad.svg").display()
    );
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_psg"))
        .arg("repl")
        .current_dir(super::root())
        .env("NO_COLOR", "1")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .and_then(|mut child| {
            use std::io::Write;
            child.stdin.take().expect("stdin").write_all(script.as_bytes())?;
            child.wait_with_output()
        })
        .expect("run the REPL");
    let said = text(&output.stdout) + &text(&output.stderr);
    assert!(said.contains("wrote ") && said.contains("(20 steps, every state safe)"), "{said}");
    // The last command was malformed: the script's status says so.
    assert!(said.contains("x,y"), "{said}");
    assert_eq!(output.status.code(), Some(1), "{said}");
    let (_, _, pixels) = render(&series);
    assert!(count(&pixels, band(1)) > 10_000, "no knowledge band for y in the REPL's picture");
    let (width, height, pixels) = render(&plane);
    let drawn = pixels.chunks(4).filter(|p| p[0] < 250 || p[1] < 250 || p[2] < 250).count();
    assert!(drawn > (width * height / 100) as usize, "the trajectory picture is nearly empty ({drawn} pixels)");
}

/// A running `psg simulate` whose stdout arrives line by line on a channel.
struct Streaming {
    child: std::process::Child,
    lines: std::sync::mpsc::Receiver<String>,
}

impl Streaming {
    fn start(args: &[&str]) -> Streaming {
        use std::io::BufRead;
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_psg"))
            .args(args)
            .current_dir(super::root())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap_or_else(|error| panic!("cannot run psg: {error}"));
        let stdout = child.stdout.take().unwrap_or_else(|| panic!("no stdout"));
        let (sender, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stdout).lines().map_while(Result::ok) {
                if sender.send(line).is_err() {
                    break;
                }
            }
        });
        Streaming { child, lines }
    }

    /// The lines printed until `line` starts with `wanted`; `None` if it never
    /// comes within the generous `bound` (then the program is killed).
    fn until(&mut self, wanted: &str, bound: std::time::Duration) -> Option<Vec<String>> {
        let deadline = std::time::Instant::now() + bound;
        let mut seen = Vec::new();
        while let Some(left) = deadline.checked_duration_since(std::time::Instant::now()) {
            match self.lines.recv_timeout(left) {
                Ok(line) if line.starts_with(wanted) => {
                    seen.push(line);
                    return Some(seen);
                }
                Ok(line) => seen.push(line),
                Err(_) => break,
            }
        }
        let _ = self.child.kill();
        None
    }

    /// The exit status, waiting at most `bound` (then the program is killed: `None`).
    fn status(&mut self, bound: std::time::Duration) -> Option<std::process::ExitStatus> {
        let deadline = std::time::Instant::now() + bound;
        while std::time::Instant::now() < deadline {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Some(status);
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
        None
    }
}

impl Drop for Streaming {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Issue 25, item 15: a run of 10^12 steps prints its steps as they are computed
/// (it printed nothing until the end, which never came).
#[test]
fn psg_simulate_streams_its_steps() {
    let bound = std::time::Duration::from_secs(120);
    let mut run = Streaming::start(&["simulate", "examples/paper/example2.psg", "--steps", "1000000000000"]);
    let lines = run.until("step 3 ", bound).unwrap_or_else(|| panic!("no fourth step within {bound:?}"));
    assert!(lines[0].contains("realizable; the certificate's controller"), "{lines:?}");
    assert!(lines.iter().any(|line| line.starts_with("step 2 (system)")), "{lines:?}");
    assert_eq!(run.child.try_wait().ok().flatten(), None, "the run goes on after printing its first steps");
}

/// Issue 25, item 15: `--timeout` bounds the simulation too, and the output says the
/// time limit ended the run (exit 20), after the steps it printed; in JSON as well.
#[test]
fn psg_simulate_ends_at_its_time_limit_and_says_so() {
    let bound = std::time::Duration::from_secs(120);
    let args = ["simulate", "examples/paper/example2.psg", "--steps", "1000000000000", "--timeout", "2"];
    let mut run = Streaming::start(&args);
    let lines = run.until("the time limit", bound).unwrap_or_else(|| panic!("the run did not end within {bound:?}"));
    let last = lines.last().cloned().unwrap_or_default();
    assert!(last.starts_with("the time limit (2 s, --timeout) ended the run after "), "{last}");
    let steps = lines.iter().filter(|line| line.starts_with("step ")).count();
    assert!(steps > 0 && last.ends_with(&format!("after {steps} steps")), "{steps} steps printed; {last}");
    assert_eq!(run.status(bound).and_then(|status| status.code()), Some(20));

    let mut json_args = args.to_vec();
    json_args.push("--json");
    let mut run = Streaming::start(&json_args);
    let status = run.status(bound).unwrap_or_else(|| panic!("the JSON run did not end within {bound:?}"));
    assert_eq!(status.code(), Some(20));
    let document: String = run.lines.try_iter().collect::<Vec<_>>().join("\n");
    let document: serde_json::Value = serde_json::from_str(&document).expect("one JSON document");
    let steps = document["steps"].as_array().map_or(0, Vec::len);
    assert!(steps > 0, "{document}");
    let outcome = document["outcome"].as_str().unwrap_or_default();
    assert!(outcome.starts_with("the time limit") && outcome.ends_with(&format!("after {steps} steps")), "{outcome}");
    assert_eq!(document["agrees_with_verdict"], false);
}

/// A deadline that has passed ends a run before its first step, for a controller and
/// for a replayed counterexample alike, as the time limit (not as z3's unknown, not
/// as a run that agrees with the verdict).
#[test]
fn a_passed_deadline_ends_the_run_as_the_time_limit() {
    for model in ["examples/paper/example2.psg", "examples/sensors/hopeless.psg"] {
        let (game, certificate, _) = solved(model);
        let options = Options { deadline: Some(std::time::Instant::now()), ..Options::default() };
        let run = simulate(&game, &certificate, &options);
        assert_eq!(run.outcome, Outcome::TimeLimit, "{model}");
        assert!(run.steps.is_empty(), "{model}");
        assert!(!run.outcome.agrees_with_verdict(), "{model}");
    }
}
