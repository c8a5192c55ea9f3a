//! The progress line of `psg solve` and `psg sensors` on stderr: a thread draws
//! `psg::progress::line` from the run's `Reporter` at once and every 200 ms, rewritten
//! in place (a carriage return, then erase to the end of the line), and erases it when
//! the work ends, before the verdict is printed. Only when stderr is a terminal and the
//! output is neither JSON nor `--verbose` (whose per-iteration lines on stdout would
//! be torn by it): a pipe, a file or a program reading the output gets nothing.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use psg::err;
use psg::progress::{line, Reporter};

const EVERY: Duration = Duration::from_millis(200);

/// A progress line being drawn; [`Line::finish`] (or dropping it) erases it.
pub struct Line {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// Whether a progress line should be drawn at all.
pub fn wanted(json: bool, verbose: bool) -> bool {
    !json && !verbose && std::io::stderr().is_terminal()
}

/// Starts drawing `command`'s progress when [`wanted`]: the reporter for the work to
/// update, and the line; `None` otherwise.
pub fn start(command: &'static str, json: bool, verbose: bool) -> Option<(Reporter, Line)> {
    if !wanted(json, verbose) {
        return None;
    }
    let reporter = Reporter::new();
    let stop = Arc::new(AtomicBool::new(false));
    let started = Instant::now();
    let (shown, stopped) = (reporter.clone(), stop.clone());
    let thread = std::thread::Builder::new()
        .name("progress".to_string())
        .spawn(move || loop {
            // One write per frame, so that nothing else lands inside it.
            err!("\r{}\x1b[K", line(command, &shown.status(), started.elapsed(), width()));
            // Drawn at least once, however short the work.
            if stopped.load(Ordering::SeqCst) {
                break;
            }
            std::thread::park_timeout(EVERY);
        })
        .ok()?;
    Some((reporter, Line { stop, thread: Some(thread) }))
}

impl Line {
    pub fn finish(self) {}
}

impl Drop for Line {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(thread) = self.thread.take() {
            thread.thread().unpark();
            let _ = thread.join();
        }
        err!("\r\x1b[K");
    }
}

/// The terminal's width in columns (stderr's), 80 when it cannot be told.
fn width() -> usize {
    #[cfg(unix)]
    {
        // SAFETY: TIOCGWINSZ writes a winsize into the struct it is given, nothing else.
        let mut size: libc::winsize = unsafe { std::mem::zeroed() };
        if unsafe { libc::ioctl(libc::STDERR_FILENO, libc::TIOCGWINSZ, &mut size) } == 0 && size.ws_col > 0 {
            return usize::from(size.ws_col);
        }
    }
    std::env::var("COLUMNS").ok().and_then(|columns| columns.parse().ok()).unwrap_or(80)
}
