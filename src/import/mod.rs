//! `psg import`: reactive program games (`.rpg`, the format rpgsolve and Issy read,
//! used by the rpgsolve, Issy and sweap benchmarks) translated into `.psg` models.
//! This module owns the format: its parser (`parser`), the typing of its terms and
//! the encoding of its steps as psg's turns (`translate`, docs/import.md), and the
//! printing of its terms in psg syntax (`expr`). It sits beside `syntax` and `check`
//! and uses them only to format the result and to check that it is a model.
//!
//! Import diagnostics have their own codes, `I00xx`, since they point into the `.rpg`
//! file, not into a model.

pub mod expr;
pub mod parser;
pub mod translate;

pub use translate::{Encoding, Objective};

use crate::diagnostic::Diagnostic;
use crate::syntax::Span;

/// The name of the game: the file's stem with what psg does not allow in a name as `_`.
pub fn game_name(file_name: &str) -> String {
    let stem = std::path::Path::new(file_name).file_stem().and_then(|stem| stem.to_str()).unwrap_or("imported");
    let mut name: String = stem.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
    if name.is_empty() || name.starts_with(|c: char| c.is_ascii_digit()) {
        name = format!("g_{name}");
    }
    if crate::syntax::lexer::KEYWORDS.contains(&name.as_str()) {
        name.push('_');
    }
    name
}

/// Translates the text of an `.rpg` file into a formatted psg model. `file_name` (the
/// file's name, without directories, so that the output does not depend on where the
/// file lies) names the source in the header and gives the game's name. The result
/// is checked as a model before it is returned: a translation psg's checker refuses
/// is reported (I0099) with psg's diagnostic, never printed.
pub fn import(source: &str, file_name: &str, encoding: Encoding) -> Result<String, Vec<Diagnostic>> {
    let file = parser::parse(source).map_err(|diagnostic| vec![diagnostic])?;
    let imported = translate::translate(&file, file_name, &game_name(file_name), encoding)?;
    // What psg's own parser or checker says about the translation: something the
    // importer let through that psg cannot express (a constant divisor that is zero,
    // a constant past psg's limits), or a bug of the importer.
    let refused = |what: &str, diagnostics: Vec<Diagnostic>| {
        let first = diagnostics.iter().find(|d| d.is_error()).map(|d| format!("psg says: {}: {}", d.code, d.message));
        vec![Diagnostic::error(
            "I0099",
            format!("the translation {what}"),
            Span::new(0, 0),
            "in this file",
        )
        .with_note(first.unwrap_or_default())
        .with_help("the file uses something psg cannot express (see the note); if it should translate, please report it with the file")]
    };
    let formatted = crate::syntax::format::format_source(&imported.source)
        .map_err(|d| refused("does not parse as a psg model", d))?;
    let (_, checked) = crate::check::check_source(&formatted);
    if checked.has_errors() || checked.game.is_none() {
        return Err(refused("is refused by psg's checker", checked.diagnostics));
    }
    Ok(formatted)
}
