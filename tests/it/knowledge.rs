//! Unrealizability shown on the system's knowledge (`refine::knowledge`, checked by
//! `certify::knowledge`): with every counterexample followed on knowledge first, psg
//! reaches the verdicts it reaches with counterexample trees, and every knowledge
//! strategy it reports passes the checker again and replays as a lost run.
//!
//! The models are the examples of `examples/` (without the benchmarks and the slow case
//! studies, which `verdicts` tests on their own) made blind: every `observe … always` turned into `observe … never`, which
//! makes most of them unrealizable, with counterexamples of every shape.

use std::time::Duration;

use psg::certify::Evidence;
use psg::check::check_source;
use psg::engine::{Engine, Limits, Verdict};
use psg::simulate::{simulate, Options, Outcome};

use super::{files_under, relative, text};

fn limits() -> Limits {
    Limits { max_iterations: 100, timeout: Some(Duration::from_secs(60)), max_states: 200_000 }
}

#[test]
fn blind_examples_get_the_same_verdicts_on_knowledge_and_the_strategies_check_and_replay() {
    let mut by_knowledge = 0;
    let mut compared = 0;
    for path in files_under("examples", "psg") {
        let name = relative(&path);
        if name.starts_with("examples/benchmarks") || super::verdicts::SKIPPED.contains(&name.as_str()) {
            continue;
        }
        let source = text(&std::fs::read(&path).expect("reads the example"));
        let blind = source.replace(" always\n", " never\n");
        let Some(game) = check_source(&blind).1.game else { continue };
        let trees = Engine::new(game.clone(), limits()).run();
        let mut engine = Engine::new(game.clone(), limits());
        engine.knowledge_search_above = 0;
        let knowledge = engine.run();
        let decided = |verdict: &Verdict| matches!(verdict, Verdict::Realizable | Verdict::Unrealizable(_));
        if decided(&trees) && decided(&knowledge) {
            compared += 1;
            assert_eq!(
                matches!(trees, Verdict::Realizable),
                matches!(knowledge, Verdict::Realizable),
                "{name} made blind: {trees:?} with trees, {knowledge:?} on knowledge"
            );
        }
        let kind = match engine.certificate.as_ref().map(|certificate| &certificate.evidence) {
            Some(Evidence::Unrealizable { knowledge_strategy: Some(_), .. }) => "knowledge strategy",
            Some(Evidence::Unrealizable { .. }) => "tree",
            Some(Evidence::Realizable { .. }) => "controller",
            None => "none",
        };
        println!("{name} made blind: {} ({kind}), with trees {}", knowledge.name(), trees.name());
        if let Verdict::Inconclusive(reason) = &knowledge {
            println!("  {reason}");
        }
        let Some(certificate) = &engine.certificate else { continue };
        if let Evidence::Unrealizable { knowledge_strategy: Some(_), .. } = &certificate.evidence {
            by_knowledge += 1;
            assert!(psg::certify::check(&game, certificate, None).is_ok(), "{name}: the certificate checks again");
            for seed in 0..3 {
                let run = simulate(&game, certificate, &Options { seed, ..Options::default() });
                assert_eq!(run.outcome, Outcome::CounterexampleLost, "{name} made blind, seed {seed}");
            }
        }
    }
    assert!(compared >= 10, "only {compared} models were decided both ways");
    assert!(by_knowledge >= 5, "only {by_knowledge} models were refuted on knowledge");
}
