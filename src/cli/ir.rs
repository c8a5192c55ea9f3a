//! `psg ir`: the lowered game in its stable text form.

use std::path::Path;
use std::process::ExitCode;

use psg::check::check_source;
use psg::ir::print_game;
use psg::out;

use super::check::report;
use super::common::{read, EXIT_DIAGNOSTICS};
use super::Format;

pub fn ir(path: &Path) -> ExitCode {
    let source = match read(path) {
        Ok(source) => source,
        Err(code) => return code,
    };
    let (_, checked) = check_source(&source);
    report(&checked.diagnostics, path, &source, Format::Human);
    match checked.game {
        Some(game) => {
            out!("{}", print_game(&game));
            ExitCode::SUCCESS
        }
        None => ExitCode::from(EXIT_DIAGNOSTICS),
    }
}
