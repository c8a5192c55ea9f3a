//! `psg import FILE.rpg [-o OUT.psg] [--encoding fused|update]`: a reactive program
//! game translated into a formatted psg model, printed or written atomically; the
//! `.rpg` file's problems as diagnostics (exit 1).

use std::path::Path;
use std::process::ExitCode;

use psg::failure::Failure;
use psg::import::Encoding;
use psg::out;

use super::common::{fail, print_diagnostics, read, refuse_inputs_as_outputs, EXIT_DIAGNOSTICS};

pub fn import(path: &Path, output: Option<&Path>, encoding: Encoding) -> ExitCode {
    if let Err(code) = refuse_inputs_as_outputs(output, &[path]) {
        return code;
    }
    let source = match read(path) {
        Ok(source) => source,
        Err(code) => return code,
    };
    // The file's name alone, so that the model does not depend on the directory.
    let name = path.file_name().map_or_else(|| path.display().to_string(), |name| name.to_string_lossy().into_owned());
    match psg::import::import(&source, &name, encoding) {
        Ok(model) => match output {
            Some(output) => match psg::output::write_atomically(output, model.as_bytes()) {
                Ok(()) => ExitCode::SUCCESS,
                Err(error) => fail(&Failure::unwritable(output, error)),
            },
            None => {
                out!("{model}");
                ExitCode::SUCCESS
            }
        },
        Err(diagnostics) => {
            print_diagnostics(&diagnostics, path, &source);
            ExitCode::from(EXIT_DIAGNOSTICS)
        }
    }
}
