//! `psg lsp`: the language server on stdin and stdout (all of it is in `psg::lsp`).

use std::process::ExitCode;

use psg::errln;

use super::common::EXIT_FAILURE;

pub fn lsp() -> ExitCode {
    match psg::lsp::run_stdio() {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            errln!("psg lsp: {error}");
            ExitCode::from(EXIT_FAILURE)
        }
    }
}
