//! Output that never loses a file and never panics: files are written to a temporary
//! file in the same directory and renamed over the target, so a failed write (a full
//! disk, an interrupted run) leaves the old file intact; an output path that names an
//! input is refused; and writes to stdout and stderr report failure instead of
//! panicking (the `out!`, `outln!`, `err!` and `errln!` macros).

use std::fmt;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The exit status after a failed write to standard output (a full disk): psg could
/// not do its job.
pub const EXIT_WRITE_FAILED: i32 = 2;

/// The status a program killed by SIGPIPE reports (128 + 13), used when the reader of
/// standard output went away and the signal did not end the program itself (SIGPIPE
/// ignored by the parent, or no signals).
pub const EXIT_BROKEN_PIPE: i32 = 141;

/// Writes `bytes` to `path` so that either the whole new content or the old file is
/// there afterwards: a temporary file in the same directory (so the rename stays on
/// one file system) is written, flushed to disk and renamed over `path`. On failure
/// the temporary file is removed and `path` is untouched.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomically_with(path, bytes, |file, bytes| file.write_all(bytes))
}

/// [`write_atomically`] with the write itself given, so that tests can make it fail.
fn write_atomically_with(
    path: &Path,
    bytes: &[u8],
    write: impl FnOnce(&mut std::fs::File, &[u8]) -> io::Result<()>,
) -> io::Result<()> {
    // Through a symbolic link to the file it names, so that the link stays a link.
    let resolved = std::fs::canonicalize(path).ok();
    let path = resolved.as_deref().unwrap_or(path);
    let temporary = temporary_path(path)?;
    let result = (|| {
        let mut file = std::fs::OpenOptions::new().write(true).create_new(true).open(&temporary)?;
        write(&mut file, bytes)?;
        file.sync_all()?;
        drop(file);
        // Keep the permissions of the file being replaced (a script stays executable).
        if let Ok(metadata) = std::fs::metadata(path) {
            std::fs::set_permissions(&temporary, metadata.permissions())?;
        }
        std::fs::rename(&temporary, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result
}

/// `.NAME.psg-tmp-PID-N` next to `path`.
fn temporary_path(path: &Path) -> io::Result<PathBuf> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let name =
        path.file_name().ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "the output path names no file"))?;
    let unique = COUNTER.fetch_add(1, Ordering::Relaxed);
    let temporary = format!(".{}.psg-tmp-{}-{unique}", name.to_string_lossy(), std::process::id());
    Ok(path.with_file_name(temporary))
}

/// An error when `output` is the same file as one of `inputs` (by canonical path, so
/// `./m.psg` and `m.psg` are the same), so that `--strategy m.psg` cannot overwrite
/// the model it was computed from.
pub fn refuse_input_as_output(output: &Path, inputs: &[&Path]) -> Result<(), String> {
    let canonical_output = canonical(output);
    for input in inputs {
        if canonical(input) == canonical_output {
            return Err(format!(
                "the output file {} is the input file {}; choose another name",
                output.display(),
                input.display()
            ));
        }
    }
    Ok(())
}

/// The canonical form of a path; for a file that does not exist yet, its directory's
/// canonical form joined with its name (a new file can equal no input).
fn canonical(path: &Path) -> PathBuf {
    if let Ok(canonical) = path.canonicalize() {
        return canonical;
    }
    let directory = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => {
            parent.canonicalize().unwrap_or_else(|_| parent.to_path_buf())
        }
        _ => std::env::current_dir().unwrap_or_default(),
    };
    match path.file_name() {
        Some(name) => directory.join(name),
        None => path.to_path_buf(),
    }
}

/// Writes to standard output; on failure ends the program: quietly with
/// [`EXIT_BROKEN_PIPE`] when the reader went away, with a message and
/// [`EXIT_WRITE_FAILED`] otherwise (a full disk).
pub fn print(args: fmt::Arguments<'_>) {
    if let Err(error) = io::stdout().lock().write_fmt(args) {
        stdout_failed(&error);
    }
}

/// Flushes standard output (the last line may still be buffered), ending the program
/// as [`print`] does on failure. Called before the program exits.
pub fn flush_stdout() {
    if let Err(error) = io::stdout().lock().flush() {
        stdout_failed(&error);
    }
}

fn stdout_failed(error: &io::Error) -> ! {
    if error.kind() == io::ErrorKind::BrokenPipe {
        std::process::exit(EXIT_BROKEN_PIPE);
    }
    let _ = writeln!(io::stderr(), "error: cannot write to standard output: {error}");
    std::process::exit(EXIT_WRITE_FAILED);
}

/// Writes to standard error; when even that fails there is nowhere to report it, so
/// the program ends with [`EXIT_WRITE_FAILED`].
pub fn eprint(args: fmt::Arguments<'_>) {
    if io::stderr().lock().write_fmt(args).is_err() {
        std::process::exit(EXIT_WRITE_FAILED);
    }
}

/// `print!` that never panics (see [`print`]).
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => { $crate::output::print(format_args!($($arg)*)) };
}

/// `println!` that never panics (see [`print`]).
#[macro_export]
macro_rules! outln {
    () => { $crate::output::print(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::output::print(format_args!("{}\n", format_args!($($arg)*))) };
}

/// `eprint!` that never panics (see [`eprint`]).
#[macro_export]
macro_rules! err {
    ($($arg:tt)*) => { $crate::output::eprint(format_args!($($arg)*)) };
}

/// `eprintln!` that never panics (see [`eprint`]).
#[macro_export]
macro_rules! errln {
    () => { $crate::output::eprint(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::output::eprint(format_args!("{}\n", format_args!($($arg)*))) };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("psg-output-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap_or_else(|error| panic!("{error}"));
        dir
    }

    fn listing(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .map(|entries| entries.flatten().map(|entry| entry.file_name().to_string_lossy().into_owned()).collect())
            .unwrap_or_default();
        names.sort();
        names
    }

    #[test]
    fn replaces_the_file() {
        let dir = scratch("replace");
        let path = dir.join("m.psg");
        std::fs::write(&path, "old").unwrap_or_else(|error| panic!("{error}"));
        write_atomically(&path, b"new").unwrap_or_else(|error| panic!("{error}"));
        assert_eq!(std::fs::read_to_string(&path).unwrap_or_default(), "new");
        assert_eq!(listing(&dir), ["m.psg"], "no temporary file is left");
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = scratch("fail");
        let path = dir.join("m.psg");
        std::fs::write(&path, "the user's model").unwrap_or_else(|error| panic!("{error}"));
        // Half the bytes reach the disk, then the disk is full.
        let result = write_atomically_with(&path, b"formatted model", |file, bytes| {
            file.write_all(&bytes[..bytes.len() / 2])?;
            Err(io::Error::new(io::ErrorKind::StorageFull, "no space left on device"))
        });
        assert!(result.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap_or_default(), "the user's model");
        assert_eq!(listing(&dir), ["m.psg"]);
    }

    #[cfg(unix)]
    #[test]
    fn a_symbolic_link_stays_a_link() {
        let dir = scratch("link");
        let target = dir.join("real.psg");
        let link = dir.join("link.psg");
        std::fs::write(&target, "old").unwrap_or_else(|error| panic!("{error}"));
        std::os::unix::fs::symlink(&target, &link).unwrap_or_else(|error| panic!("{error}"));
        write_atomically(&link, b"new").unwrap_or_else(|error| panic!("{error}"));
        assert!(std::fs::symlink_metadata(&link).map(|m| m.file_type().is_symlink()).unwrap_or(false));
        assert_eq!(std::fs::read_to_string(&target).unwrap_or_default(), "new");
    }

    #[test]
    fn an_unwritable_directory_is_an_error() {
        let dir = scratch("missing");
        let result = write_atomically(&dir.join("no-such-dir").join("m.psg"), b"x");
        assert!(result.is_err());
    }

    #[test]
    fn an_input_is_not_an_output() {
        let dir = scratch("same");
        let model = dir.join("m.psg");
        std::fs::write(&model, "x").unwrap_or_else(|error| panic!("{error}"));
        let spelled_otherwise = dir.join(".").join("m.psg");
        assert!(refuse_input_as_output(&spelled_otherwise, &[&model]).is_err());
        assert!(refuse_input_as_output(&dir.join("controller.json"), &[&model]).is_ok());
    }
}
