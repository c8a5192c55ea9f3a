//! Output that never loses a file and never panics: a regular file (or a new one) is
//! written to a temporary file in the same directory and renamed over the target, so a
//! failed write (a full disk, an interrupted run) leaves the old file intact; anything
//! else (a FIFO, a device such as `/dev/null`) is written in place, since renaming over
//! it would replace the node itself; an output path that names an input is refused;
//! writes to stdout and stderr report failure instead of panicking (the `out!`,
//! `outln!`, `err!` and `errln!` macros); and a command that still has files to write
//! can have a closed or full stdout remembered instead of ending the program
//! ([`keep_going_when_stdout_fails`]).

use std::fmt;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

/// The exit status after a failed write to standard output (a full disk): psg could
/// not do its job.
pub const EXIT_WRITE_FAILED: i32 = 2;

/// The status a program killed by SIGPIPE reports (128 + 13), used when the reader of
/// standard output went away and the signal did not end the program itself (SIGPIPE
/// ignored by the parent, or no signals).
pub const EXIT_BROKEN_PIPE: i32 = 141;

/// Writes `bytes` to `path`, the one way every output file of psg is written. When
/// `path` is a regular file (through symbolic links) or does not exist, either the
/// whole new content or the old file is there afterwards: a temporary file in the same
/// directory (so the rename stays on one file system) is written, flushed to disk and
/// renamed over `path`; on failure the temporary file is removed and `path` is
/// untouched. Anything else that exists (a FIFO, a character device, a socket) has no
/// content to keep and must stay what it is, so the bytes are written to it in place,
/// as the shell's `>` would: `/dev/null` swallows them, a FIFO's reader gets them, and
/// `/dev/full` gives the error of a full disk. A directory is an error either way.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomically_with(path, bytes, |file, bytes| file.write_all(bytes))
}

/// [`write_atomically`] with the write itself given, so that tests can make it fail.
fn write_atomically_with(
    path: &Path,
    bytes: &[u8],
    write: impl FnOnce(&mut std::fs::File, &[u8]) -> io::Result<()>,
) -> io::Result<()> {
    if let Ok(metadata) = std::fs::metadata(path) {
        if !metadata.is_file() {
            return write_in_place(path, bytes, write);
        }
    }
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

/// Writes to an existing target that is not a regular file, where it is (no temporary
/// file, no rename, no `fsync`, which a pipe or a device refuses).
fn write_in_place(
    path: &Path,
    bytes: &[u8],
    write: impl FnOnce(&mut std::fs::File, &[u8]) -> io::Result<()>,
) -> io::Result<()> {
    let mut file = std::fs::OpenOptions::new().write(true).truncate(true).open(path)?;
    write(&mut file, bytes)?;
    file.flush()
}

/// `.NAME.psg-tmp-PID-N` next to `path`.
fn temporary_path(path: &Path) -> io::Result<PathBuf> {
    use std::sync::atomic::AtomicUsize;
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

/// Whether a failed write to standard output is remembered rather than the end of the
/// program (see [`keep_going_when_stdout_fails`]).
static KEEP_GOING: AtomicBool = AtomicBool::new(false);
/// The exit status a failed write to standard output left for the end of the program
/// (0: none failed); later output is dropped.
static STDOUT_FAILED: AtomicI32 = AtomicI32::new(0);

/// From here on, a write to standard output that fails (the reader went away, a full
/// disk) no longer ends the program at once: the failure is reported as it would be,
/// later output is dropped, and [`flush_stdout`] ends the program with the failure's
/// status once the command is done. For commands with files still to write
/// (`--certificate`, `--emit-controller`, `--svg`, …): `psg solve … | true` must
/// not lose them. SIGPIPE is ignored so that a closed pipe is an error to remember
/// rather than a signal that kills the process.
pub fn keep_going_when_stdout_fails() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to SIG_IGN installs no handler; it is
    // process-wide and safe to do with other threads running.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_IGN);
    }
    KEEP_GOING.store(true, Ordering::SeqCst);
}

/// Whether a write to standard output has failed (only ever true after
/// [`keep_going_when_stdout_fails`]): a command may stop work whose only product
/// was that output.
pub fn stdout_failed() -> bool {
    STDOUT_FAILED.load(Ordering::SeqCst) != 0
}

/// Writes to standard output; on failure ends the program: quietly with
/// [`EXIT_BROKEN_PIPE`] when the reader went away, with a message and
/// [`EXIT_WRITE_FAILED`] otherwise (a full disk), unless
/// [`keep_going_when_stdout_fails`] said to remember it.
pub fn print(args: fmt::Arguments<'_>) {
    if stdout_failed() {
        return;
    }
    if let Err(error) = io::stdout().lock().write_fmt(args) {
        failed_on_stdout(&error);
    }
}

/// Flushes standard output (the last line may still be buffered), ending the program
/// as [`print`] does on failure, or with the status of a failure remembered earlier.
/// Called before the program exits.
pub fn flush_stdout() {
    if !stdout_failed() {
        if let Err(error) = io::stdout().lock().flush() {
            failed_on_stdout(&error);
        }
    }
    let status = STDOUT_FAILED.load(Ordering::SeqCst);
    if status != 0 {
        std::process::exit(status);
    }
}

fn failed_on_stdout(error: &io::Error) {
    let status = if error.kind() == io::ErrorKind::BrokenPipe {
        EXIT_BROKEN_PIPE
    } else {
        let _ = writeln!(io::stderr(), "error: cannot write to standard output: {error}");
        EXIT_WRITE_FAILED
    };
    if KEEP_GOING.load(Ordering::SeqCst) {
        STDOUT_FAILED.store(status, Ordering::SeqCst);
    } else {
        std::process::exit(status);
    }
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

    #[cfg(unix)]
    #[test]
    fn a_fifo_is_written_through_and_stays_a_fifo() {
        use std::os::unix::fs::FileTypeExt;
        let dir = scratch("fifo");
        let fifo = dir.join("fifo");
        let name = std::ffi::CString::new(fifo.to_string_lossy().into_owned()).unwrap_or_default();
        // SAFETY: a valid C string; mkfifo only creates the node.
        assert_eq!(unsafe { libc::mkfifo(name.as_ptr(), 0o600) }, 0);
        let reader_path = fifo.clone();
        let reader = std::thread::spawn(move || std::fs::read_to_string(reader_path).unwrap_or_default());
        write_atomically(&fifo, b"through the pipe").unwrap_or_else(|error| panic!("{error}"));
        assert!(std::fs::symlink_metadata(&fifo).is_ok_and(|m| m.file_type().is_fifo()));
        assert_eq!(reader.join().unwrap_or_default(), "through the pipe");
        assert_eq!(listing(&dir), ["fifo"], "no temporary file");
    }

    #[test]
    fn a_directory_is_an_error_and_stays() {
        let dir = scratch("directory");
        let target = dir.join("out");
        std::fs::create_dir(&target).unwrap_or_else(|error| panic!("{error}"));
        assert!(write_atomically(&target, b"x").is_err());
        assert!(target.is_dir());
        assert_eq!(listing(&dir), ["out"]);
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
