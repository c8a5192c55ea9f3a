//! `psg fmt`: the canonical layout, printed, checked (`--check`) or written back
//! atomically (`--write`).

use std::path::Path;
use std::process::ExitCode;

use psg::syntax::format::format_source;
use psg::{errln, out};

use super::check::report;
use psg::failure::Failure;

use super::common::{print_failure, read, EXIT_DIAGNOSTICS, EXIT_FAILURE};
use super::Format;

pub fn fmt(path: &Path, check: bool, write: bool) -> ExitCode {
    let source = match read(path) {
        Ok(source) => source,
        Err(code) => return code,
    };
    let formatted = match format_source(&source) {
        Ok(formatted) => formatted,
        Err(diagnostics) => {
            report(&diagnostics, path, &source, Format::Human);
            return ExitCode::from(EXIT_DIAGNOSTICS);
        }
    };
    if check {
        if formatted == source {
            return ExitCode::SUCCESS;
        }
        errln!("{} is not formatted; run `psg fmt --write {}`", path.display(), path.display());
        return ExitCode::from(EXIT_DIAGNOSTICS);
    }
    if write {
        if formatted != source {
            // Atomically: on a full disk the user's model stays as it was.
            if let Err(error) = psg::output::write_atomically(path, formatted.as_bytes()) {
                print_failure(&Failure::unwritable(path, error));
                return ExitCode::from(EXIT_FAILURE);
            }
        }
        return ExitCode::SUCCESS;
    }
    out!("{formatted}");
    ExitCode::SUCCESS
}
