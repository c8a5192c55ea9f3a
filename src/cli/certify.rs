//! `psg certify MODEL CERTIFICATE`: checks a saved certificate (`psg solve
//! --certificate`) against the model alone and says which obligation fails, and
//! writes certificates and their SMT-LIB obligations for `psg solve`.

use std::path::Path;
use std::process::ExitCode;
use std::time::Duration;

use psg::certify::read::{file_too_large, MAX_CERTIFICATE_BYTES};
use psg::certify::DeadEnds;
use psg::certify::{
    check, compare_with_reference, queries, read as read_certificate, smtlib, Certificate, ReadError, Rejection,
};
use psg::check::check_source;
use psg::check::reference::lower_as_written;
use psg::engine::dead_ends::system_loses;
use psg::ir::{Formula, Game};
use psg::{errln, outln};

use psg::failure::Failure;

use super::common::{fail, print_diagnostics, print_failure, read, EXIT_DIAGNOSTICS, EXIT_FAILURE};

/// The exit codes of `psg certify`, shown by `psg certify --help`.
pub const EXIT_CODES: &str = "\
Exit codes:
   0  the certificate is accepted: the verdict it carries holds
   3  the certificate is rejected (the failing obligation is printed)
  20  undecided: z3 answered unknown on an obligation
   1  the model has errors
   2  a file cannot be read, or the certificate is not one psg can read
      (not JSON, not a psg certificate, or over a size limit)";

const EXIT_REJECTED: u8 = 3;
const EXIT_UNDECIDED: u8 = 20;

pub fn certify(model: &Path, file: &Path, timeout: Option<Duration>, smt: Option<&Path>) -> ExitCode {
    let (source, text) = match (read(model), read_limited(file)) {
        (Ok(source), Ok(text)) => (source, text),
        (Err(code), _) | (_, Err(code)) => return code,
    };
    let (parsed, checked) = check_source(&source);
    if checked.has_errors() {
        print_diagnostics(&checked.diagnostics, model, &source);
        return ExitCode::from(EXIT_DIAGNOSTICS);
    }
    let Some(game) = checked.game else { return ExitCode::from(EXIT_DIAGNOSTICS) };
    let (certificate, lowered) = match read_certificate(&source, &text) {
        Ok(read) => read,
        Err(ReadError::NotACertificate(error)) => {
            return fail(&Failure::NotACertificate { path: file.to_path_buf(), error });
        }
        Err(ReadError::Limit(error)) => return fail(&Failure::CertificateLimit { path: file.to_path_buf(), error }),
        Err(ReadError::Formula(error)) => {
            outln!("{}: certificate rejected: obligation \"well-formed\" fails: {error}", file.display());
            return ExitCode::from(EXIT_REJECTED);
        }
    };
    if let Some(dir) = smt {
        if !write_smt(&game, &lowered, dir) {
            return ExitCode::from(EXIT_FAILURE);
        }
    }
    // The game the certificate is checked against must be the model as written: a
    // second, independent lowering of it, proved equivalent part by part.
    let mut as_written = lower_as_written(&parsed.model).map_err(|error| error.to_string());
    // An environment win under `system-loses` may end in a dead end, which the
    // stricter game makes unsafe (both lowerings get the spec). A controller is checked
    // against the model itself: the checker's own obligation (`EnvironmentMoves`, with
    // z3's quantifiers) shows that the environment can always move.
    let unrealizable = matches!(lowered.evidence, psg::certify::Evidence::Unrealizable { .. });
    let game = if lowered.dead_ends == DeadEnds::SystemLoses && unrealizable {
        as_written = as_written.and_then(|reference| system_loses(reference, timeout));
        match system_loses(game, timeout) {
            Ok(game) => game,
            Err(reason) => {
                outln!(
                    "{}: certificate undecided: the dead-end spec of `system-loses` could not be computed ({reason})",
                    file.display()
                );
                return ExitCode::from(EXIT_UNDECIDED);
            }
        }
    } else {
        game
    };
    let compared = compare_with_reference(&game, as_written.as_ref().map_err(String::as_str), timeout);
    match compared.and_then(|_| check(&game, &lowered, timeout)) {
        Ok(accepted) => {
            let vacuous = if accepted.vacuous { ", vacuously: the model has no initial state" } else { "" };
            outln!(
                "{}: certificate accepted: {} ({} obligations){vacuous}",
                file.display(),
                certificate.verdict(),
                accepted.obligations
            );
            ExitCode::SUCCESS
        }
        Err(rejection @ Rejection::Unknown { .. }) => {
            outln!("{}: certificate undecided: {rejection}", file.display());
            ExitCode::from(EXIT_UNDECIDED)
        }
        Err(rejection) => {
            outln!("{}: certificate rejected: {rejection}", file.display());
            ExitCode::from(EXIT_REJECTED)
        }
    }
}

/// Reads a certificate file, refusing one over [`MAX_CERTIFICATE_BYTES`] without
/// reading more than that (a file of gigabytes is not read into memory first).
fn read_limited(path: &Path) -> Result<String, ExitCode> {
    use std::io::Read;
    let over = |bytes: u64| fail(&Failure::CertificateLimit { path: path.to_path_buf(), error: file_too_large(bytes) });
    let file = std::fs::File::open(path).map_err(|error| fail(&Failure::unreadable(path, error)))?;
    let limit = MAX_CERTIFICATE_BYTES as u64;
    if let Ok(metadata) = file.metadata() {
        if metadata.is_file() && metadata.len() > limit {
            return Err(over(metadata.len()));
        }
    }
    let mut bytes = Vec::new();
    // One byte more than the limit tells a file over it (a pipe has no length).
    file.take(limit + 1).read_to_end(&mut bytes).map_err(|error| fail(&Failure::unreadable(path, error)))?;
    if bytes.len() as u64 > limit {
        return Err(over(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|error| fail(&Failure::unreadable(path, error)))
}

/// Writes the certificate's solver queries as SMT-LIB 2 files into `dir`, with an
/// `expected.txt` listing each file's needed answer. Reports failures on stderr.
pub fn write_smt(game: &Game, certificate: &Certificate<Formula>, dir: &Path) -> bool {
    let queries = match queries(game, certificate) {
        Ok(queries) => queries,
        Err(rejection) => {
            errln!("error: the certificate's obligations cannot be written: {rejection}");
            return false;
        }
    };
    if let Err(error) = std::fs::create_dir_all(dir) {
        print_failure(&Failure::unwritable(dir, error));
        return false;
    }
    let mut expected = String::new();
    for file in smtlib::files(game, &queries) {
        let answer = match file.expect {
            psg::certify::controller::Expect::Sat => "sat",
            psg::certify::controller::Expect::Unsat => "unsat",
        };
        expected.push_str(&format!("{} {answer}\n", file.name));
        if let Err(error) = psg::output::write_atomically(&dir.join(&file.name), file.text.as_bytes()) {
            print_failure(&Failure::unwritable(dir.join(&file.name), error));
            return false;
        }
    }
    if let Err(error) = psg::output::write_atomically(&dir.join("expected.txt"), expected.as_bytes()) {
        print_failure(&Failure::unwritable(dir.join("expected.txt"), error));
        return false;
    }
    true
}
