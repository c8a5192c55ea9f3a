//! A memory cap for long runs: a watcher thread reads the process's resident memory
//! (`/proc/self/statm`) every few milliseconds and sets a flag once it passes the cap.
//! `psg solve` runs the engine under [`crate::smt::interruptible`] with that flag, so
//! the z3 call in progress stops, the engine ends the step as interrupted, and the run
//! ends as inconclusive with what was finished, instead of being killed by the
//! kernel's out-of-memory killer. Where `/proc` is missing (not Linux) nothing is
//! watched.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How often the watcher looks: allocation between two looks can overshoot the cap by
/// what the engine allocates in this time (tens of megabytes at most).
const POLL: Duration = Duration::from_millis(20);

/// The default cap: half the machine's memory, so that the run and the rest of the
/// machine both survive; 4 GiB when the machine's memory cannot be read.
pub fn default_limit_bytes() -> u64 {
    physical_bytes().map_or(4 << 30, |total| total / 2)
}

/// The process's resident set size in bytes, or `None` where it cannot be read.
pub fn resident_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages.saturating_mul(page_size()))
}

fn page_size() -> u64 {
    #[cfg(unix)]
    {
        // SAFETY: sysconf only reads a system constant.
        let size = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
        if size > 0 {
            return size as u64;
        }
    }
    4096
}

/// MemTotal from `/proc/meminfo`, in bytes.
fn physical_bytes() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = meminfo.lines().find(|line| line.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

/// A running watcher; dropping it stops the thread.
pub struct Watch {
    stop: std::sync::Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<u64>>,
}

impl Watch {
    /// Starts watching: `exceeded` is set once resident memory passes `limit` bytes.
    /// Shared, so that a run of its own (a solve from the language server's lens) can
    /// have a flag of its own.
    pub fn start(limit: u64, exceeded: std::sync::Arc<AtomicBool>) -> Watch {
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let stopped = stop.clone();
        let thread = std::thread::Builder::new()
            .name("psg-memory".to_string())
            .spawn(move || {
                let mut peak = 0;
                while !stopped.load(Ordering::SeqCst) {
                    let Some(resident) = resident_bytes() else { return peak };
                    peak = peak.max(resident);
                    if resident > limit {
                        exceeded.store(true, Ordering::SeqCst);
                    }
                    std::thread::park_timeout(POLL);
                }
                peak
            })
            .ok();
        Watch { stop, thread }
    }

    /// Stops the watcher and returns the largest resident size it saw, in bytes.
    pub fn finish(mut self) -> u64 {
        self.stop_thread()
    }

    fn stop_thread(&mut self) -> u64 {
        self.stop.store(true, Ordering::SeqCst);
        match self.thread.take() {
            Some(thread) => {
                thread.thread().unpark();
                thread.join().unwrap_or(0)
            }
            None => 0,
        }
    }
}

impl Drop for Watch {
    fn drop(&mut self) {
        self.stop_thread();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_os = "linux")]
    #[test]
    fn reads_the_resident_size() {
        let resident = resident_bytes().unwrap_or(0);
        assert!(resident > 1 << 20, "{resident}");
        assert!(default_limit_bytes() > resident);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_cap_below_the_current_size_sets_the_flag() {
        let exceeded = std::sync::Arc::new(AtomicBool::new(false));
        let watch = Watch::start(1, exceeded.clone());
        let started = std::time::Instant::now();
        while !exceeded.load(Ordering::SeqCst) && started.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(watch.finish() > 0);
        assert!(exceeded.load(Ordering::SeqCst));
    }
}
