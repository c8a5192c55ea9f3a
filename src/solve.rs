//! `psg solve`: runs the engine on a model and reports the verdict, the iterations and
//! where the time went, as text or as one JSON document.

use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use serde_json::json;

use psg::check::check_source;
use psg::diagnostic::{render, Colour};
use psg::engine::{Costs, Engine, Iteration, Limits, Verdict};
use psg::ir::eval::Value;

/// Exit codes: distinct for each verdict.
const EXIT_REALIZABLE: u8 = 0;
const EXIT_UNREALIZABLE: u8 = 10;
const EXIT_INCONCLUSIVE: u8 = 20;
const EXIT_ERROR: u8 = 1;

pub fn solve(path: &Path, limits: Limits, json: bool, verbose: bool) -> ExitCode {
    let source = match std::fs::read_to_string(path) {
        Ok(source) => source,
        Err(error) => {
            eprintln!("error: cannot read {}: {error}", path.display());
            return ExitCode::from(2);
        }
    };
    let (_, checked) = check_source(&source);
    if !checked.diagnostics.is_empty() {
        eprint!("{}", render(&checked.diagnostics, &path.display().to_string(), &source, Colour::Plain));
    }
    let Some(game) = checked.game else { return ExitCode::from(EXIT_ERROR) };
    let started = Instant::now();
    let mut engine = Engine::new(game, limits);
    while engine.verdict.is_none() {
        let iteration = engine.step();
        if verbose && !json {
            print_iteration(&engine, &iteration);
        }
    }
    let elapsed = started.elapsed().as_secs_f64();
    let verdict = engine.verdict.clone().unwrap_or(Verdict::Inconclusive("no verdict".to_string()));
    let predicates: Vec<String> =
        engine.predicates.list.iter().map(|p| engine.game.show(&p.formula).to_string()).collect();
    let states = engine.iterations.last().map_or(0, |i| i.abstract_states);
    let costs = engine.total_costs();
    if json {
        let witness = match &verdict {
            Verdict::Unrealizable(witness) => witness_json(&engine, witness),
            _ => serde_json::Value::Null,
        };
        let reason = match &verdict {
            Verdict::Inconclusive(reason) => json!(reason),
            _ => serde_json::Value::Null,
        };
        let document = json!({
            "file": path.display().to_string(),
            "verdict": verdict.name(),
            "reason": reason,
            "iterations": engine.iterations.len(),
            "predicates": predicates,
            "abstract_states": states,
            "seconds": elapsed,
            "phases": costs_json(&costs),
            "witness": witness,
        });
        println!("{}", serde_json::to_string_pretty(&document).unwrap_or_default());
    } else {
        match &verdict {
            Verdict::Realizable => println!("{}: realizable (controller checked independently)", path.display()),
            Verdict::Unrealizable(_) => {
                println!("{}: unrealizable with these sensors (counterexample replayed)", path.display())
            }
            Verdict::Inconclusive(reason) => println!("{}: inconclusive: {reason}", path.display()),
        }
        println!(
            "  {} iterations, {} predicates, {} abstract states, {:.3} s",
            engine.iterations.len(),
            predicates.len(),
            states,
            elapsed
        );
        print_costs(&costs);
        if let Verdict::Unrealizable(witness) = &verdict {
            print_witness(&engine, witness);
        }
    }
    ExitCode::from(match verdict {
        Verdict::Realizable => EXIT_REALIZABLE,
        Verdict::Unrealizable(_) => EXIT_UNREALIZABLE,
        Verdict::Inconclusive(_) => EXIT_INCONCLUSIVE,
    })
}

fn costs_json(costs: &Costs) -> serde_json::Value {
    let phase = |cost: &psg::engine::PhaseCost| json!({ "seconds": cost.seconds, "solver_calls": cost.solver_calls });
    json!({
        "abstraction": phase(&costs.abstraction),
        "solving": phase(&costs.solving),
        "analysis": phase(&costs.analysis),
        "refinement": phase(&costs.refinement),
        "verification": phase(&costs.verification),
    })
}

fn print_costs(costs: &Costs) {
    for (name, cost) in [
        ("abstraction", &costs.abstraction),
        ("solving", &costs.solving),
        ("analysis", &costs.analysis),
        ("refinement", &costs.refinement),
        ("verification", &costs.verification),
    ] {
        println!("  {name:<13} {:>9.3} s {:>8} solver calls", cost.seconds, cost.solver_calls);
    }
}

fn print_iteration(engine: &Engine, iteration: &Iteration) {
    println!(
        "iteration {}: {} predicates, {} abstract states, {} edges, winner {:?}, tree {}",
        iteration.index,
        iteration.predicate_count,
        iteration.abstract_states,
        iteration.abstract_edges,
        iteration.winner,
        iteration.tree_size.map_or("-".to_string(), |size| size.to_string()),
    );
    for line in &iteration.explanation {
        println!("  {line}");
    }
    for index in &iteration.added {
        let predicate = &engine.predicates.list[*index];
        println!("  + {}   ({:?})", engine.game.show(&predicate.formula), predicate.origin);
    }
}

fn value_text(engine: &Engine, var: usize, value: &Value) -> String {
    match value {
        Value::Bool(b) => b.to_string(),
        Value::Num(n) => n.to_string(),
        Value::Enum(index) => match engine.game.variables[var].sort {
            psg::ir::Sort::Enum(id) => engine.game.enums[id.0].values[*index].clone(),
            _ => index.to_string(),
        },
    }
}

fn witness_json(engine: &Engine, witness: &psg::refine::Witness) -> serde_json::Value {
    let traces: Vec<serde_json::Value> = witness
        .traces
        .iter()
        .map(|trace| {
            let states: Vec<serde_json::Value> = trace
                .iter()
                .map(|state| {
                    let values: serde_json::Map<String, serde_json::Value> = state
                        .values
                        .iter()
                        .enumerate()
                        .map(|(var, value)| {
                            (engine.game.variables[var].name.clone(), json!(value_text(engine, var, value)))
                        })
                        .collect();
                    json!({ "node": state.node, "turn": format!("{:?}", state.turn).to_lowercase(), "values": values })
                })
                .collect();
            json!(states)
        })
        .collect();
    json!({ "traces": traces })
}

fn print_witness(engine: &Engine, witness: &psg::refine::Witness) {
    println!("  counterexample ({} trace(s)):", witness.traces.len());
    for (index, trace) in witness.traces.iter().enumerate() {
        println!("  trace {}:", index + 1);
        for state in trace {
            let values: Vec<String> = state
                .values
                .iter()
                .enumerate()
                .map(|(var, value)| format!("{} = {}", engine.game.variables[var].name, value_text(engine, var, value)))
                .collect();
            println!("    node {:>3} ({:?}): {}", state.node, state.turn, values.join(", "));
        }
    }
}
