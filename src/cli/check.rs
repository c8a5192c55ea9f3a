//! `psg check`: one summary line per good file, every diagnostic otherwise (or JSON
//! lines with `--format json`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use psg::check::check_source;
use psg::diagnostic::{render, render_json, Diagnostic, Severity};
use psg::ir::Game;
use psg::{err, errln, out, outln};

use super::common::{colour, read, EXIT_DIAGNOSTICS, EXIT_FAILURE};
use super::Format;

/// Prints diagnostics as the format asks: rendered on stderr, or JSON lines on stdout.
pub fn report(diagnostics: &[Diagnostic], path: &Path, source: &str, format: Format) {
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
        "game {}: {}, {}, {}, {}, {}{}",
        game.name,
        plural(inputs, "input"),
        plural(outputs, "output"),
        plural(game.alphabet.len(), "letter"),
        plural(game.environment.len(), "environment branch").replace("branchs", "branches"),
        plural(game.specs.len(), "spec"),
        match game.objective.goal() {
            Some(_) => format!(" and a {} goal", game.objective.name()),
            None => String::new(),
        },
    )
}

pub fn check(files: &[PathBuf], format: Format) -> ExitCode {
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
