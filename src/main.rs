//! The `psg` command-line program: a thin layer over the library.

mod cli;

/// The stack of the thread that runs the command, and of every thread it spawns.
const STACK_BYTES: usize = 64 << 20;

fn main() -> std::process::ExitCode {
    // `psg solve ... | head` should end quietly when the reader goes away, as other
    // command-line tools do, instead of panicking on a failed write.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE at startup, before any
    // thread exists, is what C programs get by default.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // Every z3 context (one per phase of an iteration) allocates a 16 MB term table.
    // glibc serves blocks that large with a fresh mmap, and returns them when freed, so
    // each context paid again for zeroed pages (10-15 ms, a tenth of a small game's
    // run). Served from the heap and kept there, a context reuses the last one's pages.
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes allocator thresholds, before any thread exists.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 64 << 20);
    }
    // Checking, lowering and the engine recurse over formulas as deep as the input
    // limits allow (docs/language.md#limits: 256 levels of nesting, definitions up to
    // 512): an unoptimised build needs more than the 2 MiB std gives a spawned thread
    // (the abstraction's helpers, z3 watchers) or the 8 MiB of a main thread. Stack is
    // only reserved, not used, until a deep input needs it.
    if std::env::var_os("RUST_MIN_STACK").is_none() {
        std::env::set_var("RUST_MIN_STACK", STACK_BYTES.to_string());
    }
    let code = match std::thread::Builder::new().name("psg".to_string()).stack_size(STACK_BYTES).spawn(cli::main) {
        Ok(thread) => thread.join().unwrap_or(std::process::ExitCode::from(101)),
        // No thread to be had: run here, with the main thread's stack.
        Err(_) => cli::main(),
    };
    // The last line may still be buffered; a failure to write it is reported, not
    // ignored as the standard library's exit-time flush would.
    psg::output::flush_stdout();
    code
}
