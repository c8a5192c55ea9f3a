//! `cargo bench --bench solve`: how long the abstraction-refinement engine takes on
//! every example (`examples/*.psg`, `examples/sensors/*.psg` and the paper's models),
//! as a table of the median and the fastest of five runs, with the size of the last
//! abstraction, and for the median run the seconds and solver calls of each phase (where
//! the time goes). `PSG_BENCH_CASES=0` leaves out the two case studies (the slowest
//! rows); `PSG_BENCH_TIMEOUT=SECONDS` bounds every run.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use psg::check::check_source;
use psg::engine::{Costs, Engine, Limits, PhaseCost};

const RUNS: usize = 5;

/// What one run measured.
struct Run {
    seconds: f64,
    verdict: &'static str,
    iterations: usize,
    predicates: usize,
    states: usize,
    costs: Costs,
}

fn run(source: &str, limits: Limits) -> Option<Run> {
    let (_, checked) = check_source(source);
    let game = checked.game?;
    let started = Instant::now();
    let mut engine = Engine::new(game, limits);
    let verdict = engine.run().name();
    let seconds = started.elapsed().as_secs_f64();
    Some(Run {
        seconds,
        verdict,
        iterations: engine.iterations.len(),
        predicates: engine.predicates.len(),
        states: engine.iterations.last().map_or(0, |i| i.abstract_states),
        costs: engine.total_costs(),
    })
}

fn models_in(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|entries| {
            entries.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|e| e == "psg")).collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

fn examples(root: &Path, cases: bool) -> Vec<PathBuf> {
    let mut files = models_in(&root.join("examples"));
    files.extend(models_in(&root.join("examples/sensors")));
    files.push(root.join("examples/paper/example2.psg"));
    if cases {
        files.push(root.join("examples/paper/case1.psg"));
        files.push(root.join("examples/paper/case2.psg"));
    }
    files
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cases = std::env::var("PSG_BENCH_CASES").map_or(true, |v| v != "0");
    let timeout = std::env::var("PSG_BENCH_TIMEOUT").ok().and_then(|v| v.parse::<f64>().ok());
    let limits = Limits { timeout: timeout.map(Duration::from_secs_f64), ..Limits::default() };
    println!(
        "{:<28} {:>12} {:>9} {:>9} {:>5} {:>6} {:>7} {:>15} {:>13} {:>13} {:>13}",
        "example",
        "verdict",
        "median s",
        "min s",
        "iter",
        "preds",
        "states",
        "abstr s/calls",
        "anal s/calls",
        "refine s/calls",
        "verify s/calls"
    );
    for path in examples(&root, cases) {
        let name = path.strip_prefix(&root).unwrap_or(&path).to_string_lossy().replace('\\', "/");
        let source = std::fs::read_to_string(&path).unwrap_or_default();
        let mut runs: Vec<Run> = (0..RUNS).filter_map(|_| run(&source, limits)).collect();
        if runs.is_empty() {
            println!("{name:<28} (does not check)");
            continue;
        }
        runs.sort_by(|a, b| a.seconds.total_cmp(&b.seconds));
        let median = &runs[runs.len() / 2];
        let fastest = &runs[0];
        let phase = |cost: &PhaseCost| format!("{:.3}/{}", cost.seconds, cost.solver_calls);
        println!(
            "{:<28} {:>12} {:>9.3} {:>9.3} {:>5} {:>6} {:>7} {:>15} {:>13} {:>13} {:>13}",
            name,
            median.verdict,
            median.seconds,
            fastest.seconds,
            median.iterations,
            median.predicates,
            median.states,
            phase(&median.costs.abstraction),
            phase(&median.costs.analysis),
            phase(&median.costs.refinement),
            phase(&median.costs.verification),
        );
    }
    println!(
        "seconds/solver calls per phase of the median run: abstr = abstraction, anal = analysis, refine = refinement, verify = verification"
    );
    println!("(solving the finite game makes no solver calls)");
}
