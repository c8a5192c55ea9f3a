//! `cargo bench --bench front_end`: how long parsing, checking and formatting take on
//! every example, as a table of medians over repeated runs (these machines are noisy,
//! so medians, not means).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use psg::check::check_source;
use psg::syntax::format::format_source;
use psg::syntax::parse;

const RUNS: usize = 200;

fn examples(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            examples(&path, out);
        } else if path.extension().is_some_and(|e| e == "psg") {
            out.push(path);
        }
    }
}

fn median(mut samples: Vec<Duration>) -> Duration {
    samples.sort();
    samples[samples.len() / 2]
}

fn time(mut run: impl FnMut()) -> Duration {
    run();
    median(
        (0..RUNS)
            .map(|_| {
                let started = Instant::now();
                run();
                started.elapsed()
            })
            .collect(),
    )
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    examples(&root.join("examples"), &mut files);
    files.sort();
    println!("{:<36} {:>7} {:>12} {:>12} {:>12}", "example", "bytes", "parse (µs)", "check (µs)", "fmt (µs)");
    for path in files {
        let source = std::fs::read_to_string(&path).unwrap_or_default();
        let parse_time = time(|| {
            std::hint::black_box(parse(&source));
        });
        let check_time = time(|| {
            std::hint::black_box(check_source(&source));
        });
        let format_time = time(|| {
            let _ = std::hint::black_box(format_source(&source));
        });
        let name = path.strip_prefix(&root).unwrap_or(&path).display().to_string();
        println!(
            "{name:<36} {:>7} {:>12.1} {:>12.1} {:>12.1}",
            source.len(),
            parse_time.as_secs_f64() * 1e6,
            check_time.as_secs_f64() * 1e6,
            format_time.as_secs_f64() * 1e6
        );
    }
}
