//! `psg solve --emit-controller LANG OUT`: the accepted certificate's controller
//! written as Rust, C or Python (see `psg::codegen`).

use std::path::{Path, PathBuf};

use psg::certify::Evidence;
use psg::codegen::{generate, Language};
use psg::engine::Engine;
use psg::errln;

/// Reads the flag's two values; no values means the flag was not given.
pub fn parse(values: &[String]) -> Result<Option<(Language, PathBuf)>, String> {
    match values {
        [] => Ok(None),
        [language, out] => {
            let language = match language.as_str() {
                "rust" => Language::Rust,
                "c" => Language::C,
                "python" => Language::Python,
                other => return Err(format!("--emit-controller: unknown language `{other}` (rust, c or python)")),
            };
            Ok(Some((language, PathBuf::from(out))))
        }
        _ => Err("--emit-controller takes a language and a file".to_string()),
    }
}

/// Writes the controller; a note when there is none (not realizable). False when
/// writing failed.
pub fn emit(engine: &Engine, language: Language, file: &Path) -> bool {
    let Some(psg::certify::Certificate { evidence: Evidence::Realizable { controller }, .. }) = &engine.certificate
    else {
        errln!("note: the model is not realizable; no controller written to {}", file.display());
        return true;
    };
    // The controller reads the reckoned inputs as if observed; generated code does not
    // work them out from the readings yet, and must not pretend that a plant measures them.
    if let Some(reckoning) = &engine.reckoning {
        errln!(
            "error: the controller cannot be written as {}: it reads {}, which the system reckons from its observations, and generated code does not reckon yet; `psg solve --no-reckoning` looks for a controller over the sensors alone",
            language.name(),
            reckoning.listed()
        );
        return false;
    }
    match generate(&engine.game, controller, language) {
        Ok(code) => match psg::output::write_atomically(file, code.as_bytes()) {
            Ok(()) => true,
            Err(error) => {
                super::common::print_failure(&psg::failure::Failure::unwritable(file, error));
                false
            }
        },
        Err(error) => {
            errln!("error: the controller cannot be written as {}: {error}", language.name());
            false
        }
    }
}
