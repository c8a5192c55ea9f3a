//! What every command shares: the exit codes common to all of them, reading the input
//! file, and printing diagnostics (in colour when stderr is a terminal and `NO_COLOR`
//! is unset).

use std::io::IsTerminal;
use std::path::Path;
use std::process::ExitCode;

use psg::diagnostic::{render, Colour, Diagnostic};
use psg::err;
use psg::failure::Failure;

/// Exit code when the input had errors (diagnostics were printed).
pub const EXIT_DIAGNOSTICS: u8 = 1;
/// Exit code when psg could not do its job (unreadable file, unwritable output, bad usage).
pub const EXIT_FAILURE: u8 = 2;

/// Whether rendered diagnostics may use colour.
pub fn colour() -> Colour {
    if std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none() {
        Colour::Terminal
    } else {
        Colour::Plain
    }
}

/// Prints a failure with its code and hint.
pub fn print_failure(failure: &Failure) {
    err!("{}", failure.report());
}

/// Prints a failure; the exit code is [`EXIT_FAILURE`].
pub fn fail(failure: &Failure) -> ExitCode {
    print_failure(failure);
    ExitCode::from(EXIT_FAILURE)
}

/// Reads an input file (at most [`psg::input::MAX_INPUT_BYTES`]); when it cannot be
/// read, says so and gives the exit code.
pub fn read(path: &Path) -> Result<String, ExitCode> {
    psg::input::read_text(path).map_err(|error| fail(&Failure::unreadable(path, error)))
}

/// Prints diagnostics of `source` (read from `path`) on stderr, if there are any.
pub fn print_diagnostics(diagnostics: &[Diagnostic], path: &Path, source: &str) {
    if !diagnostics.is_empty() {
        err!("{}", render(diagnostics, &path.display().to_string(), source, colour()));
    }
}

/// Refuses output files that would overwrite an input (before any long work starts).
pub fn refuse_inputs_as_outputs<P: AsRef<Path>>(
    outputs: impl IntoIterator<Item = P>,
    inputs: &[&Path],
) -> Result<(), ExitCode> {
    for output in outputs {
        if let Err(message) = psg::output::refuse_input_as_output(output.as_ref(), inputs) {
            return Err(fail(&Failure::InputAsOutput(message)));
        }
    }
    Ok(())
}
