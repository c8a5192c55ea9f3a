//! `psg sensors`: runs the sensor design ([`psg::sensors::design`]) on a model and prints
//! the report as text or JSON; `--emit-model` writes the model with the chosen sensors.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use psg::sensors::{design, DesignError, DesignOptions, DesignVerdict};
use psg::{errln, out, outln};

use psg::failure::Failure;

use super::common::{print_diagnostics, print_failure, read, refuse_inputs_as_outputs, EXIT_DIAGNOSTICS, EXIT_FAILURE};

/// The exit codes of `psg sensors`, shown by `psg sensors --help`.
pub const EXIT_CODES: &str = "\
Verdicts (JSON `verdict`):
  sufficient    the model is realizable with its own sensors
  designed      a set of new sensors makes it realizable (verified by solving)
  impossible    unrealizable even with every input observed: no sensor can help
  inconclusive  a limit, z3 unknown, or candidates that did not verify

Exit codes:
   0  sufficient or designed
  10  impossible
  20  inconclusive
   1  the model has errors
   2  the file cannot be read, or the output model cannot be written";

const EXIT_IMPOSSIBLE: u8 = 10;
const EXIT_INCONCLUSIVE: u8 = 20;

/// What `psg sensors` prints and writes.
#[derive(Debug, Clone, Default)]
pub struct Options {
    pub json: bool,
    pub emit_model: Option<PathBuf>,
}

pub fn sensors(path: &Path, design_options: &DesignOptions, options: &Options) -> ExitCode {
    let source = match read(path) {
        Ok(source) => source,
        Err(code) => return code,
    };
    if let Err(code) = refuse_inputs_as_outputs(&options.emit_model, &[path]) {
        return code;
    }
    // The model asked for is written even when nobody reads stdout (`| true`).
    if options.emit_model.is_some() {
        psg::output::keep_going_when_stdout_fails();
    }
    // A terminal user sees which solve of the design runs; nothing for a pipe or a log.
    let progress = super::progress::start("psg sensors", options.json, false);
    let mut design_options = design_options.clone();
    design_options.progress = progress.as_ref().map(|(reporter, _)| reporter.clone());
    let designed = design(&source, &design_options);
    if let Some((_, line)) = progress {
        line.finish();
    }
    let report = match designed {
        Ok(report) => report,
        Err(DesignError::Model(diagnostics)) => {
            print_diagnostics(&diagnostics, path, &source);
            return ExitCode::from(EXIT_DIAGNOSTICS);
        }
    };
    if options.json {
        let mut document = report.to_json();
        if let serde_json::Value::Object(map) = &mut document {
            map.insert("file".to_string(), serde_json::Value::from(path.display().to_string()));
        }
        outln!("{}", serde_json::to_string_pretty(&document).unwrap_or_default());
    } else {
        out!("{}", report.text(&path.display().to_string()));
    }
    if let Some(out) = &options.emit_model {
        match &report.model {
            Some(model) => {
                if let Err(error) = psg::output::write_atomically(out, model.as_bytes()) {
                    print_failure(&Failure::unwritable(out, error));
                    return ExitCode::from(EXIT_FAILURE);
                }
                if !options.json {
                    outln!("wrote {}", out.display());
                }
            }
            None => errln!("note: the design is {}; no model written to {}", report.verdict.code(), out.display()),
        }
    }
    ExitCode::from(match report.verdict {
        DesignVerdict::Sufficient | DesignVerdict::Designed => 0,
        DesignVerdict::Impossible => EXIT_IMPOSSIBLE,
        DesignVerdict::Inconclusive => EXIT_INCONCLUSIVE,
    })
}
