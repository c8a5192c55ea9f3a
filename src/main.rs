//! The `psg` command-line program: a thin layer over the library.

mod cli;
mod sensors_cmd;
mod solve;

fn main() -> std::process::ExitCode {
    // `psg solve ... | head` should end quietly when the reader goes away, as other
    // command-line tools do, instead of panicking on a failed write.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE at startup, before any
    // thread exists, is what C programs get by default.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let code = cli::main();
    // The last line may still be buffered; a failure to write it is reported, not
    // ignored as the standard library's exit-time flush would.
    psg::output::flush_stdout();
    code
}
