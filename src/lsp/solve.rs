//! Solving from the editor: a "solve" code lens on the first declaration of a model
//! without errors runs the engine on a background thread, so the server keeps
//! answering; the verdict comes back as a `window/showMessage` and in the lens's
//! title. A new solve of the same document, an edit of it, closing it or shutting the
//! server down cancels the run in progress (the engine's z3 calls are interrupted, as
//! Ctrl-C does in the REPL) and its result is dropped. A solve has the memory cap of
//! `psg solve` (its watcher stops it; the verdict is then inconclusive).

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crossbeam_channel::Sender;
use lsp_server::{Message, Notification};
use lsp_types::notification::{Notification as _, ShowMessage};
use lsp_types::{CodeLens, Command, MessageType, ShowMessageParams, Uri};
use serde_json::json;

use crate::engine::{Engine, Limits, Verdict};

use super::features::Document;

/// The command the lens runs.
pub const COMMAND: &str = "psg.solve";

/// How long one solve from the editor may take.
const TIME_LIMIT: Duration = Duration::from_secs(60);

struct Job {
    /// Set by a cancellation (the result is dropped) and by the memory cap.
    stop: Arc<AtomicBool>,
    /// Set by a cancellation only.
    cancelled: Arc<AtomicBool>,
    /// Set once the verdict is recorded (before it is sent).
    done: Arc<AtomicBool>,
    thread: JoinHandle<()>,
}

/// The background solves, one per document at most, and the last verdict of each.
#[derive(Default)]
pub struct Solves {
    jobs: HashMap<Uri, Job>,
    verdicts: Arc<Mutex<HashMap<Uri, String>>>,
    /// The memory cap of a solve in bytes (`None`: the default of `psg solve`): the
    /// process's resident memory, the server's included.
    pub memory_limit: Option<u64>,
}

impl Solves {
    /// The lens: "solve" (with the last verdict) on the first declaration.
    pub fn lenses(&self, document: &Document, uri: &Uri) -> Vec<CodeLens> {
        let analysis = &document.analysis;
        if analysis.diagnostics.iter().any(|d| d.is_error()) {
            return Vec::new();
        }
        let Some(first) = analysis.items().first() else { return Vec::new() };
        let range = document.range(crate::syntax::Span::new(first.span.start, first.span.start));
        let last = self.verdicts.lock().ok().and_then(|verdicts| verdicts.get(uri).cloned());
        let running = self.jobs.get(uri).is_some_and(|job| !job.done.load(Ordering::SeqCst));
        let title = match (running, last) {
            (true, _) => "psg: solving… (click to restart)".to_string(),
            (false, Some(verdict)) => format!("psg: {verdict} — solve again"),
            (false, None) => "▶ psg solve".to_string(),
        };
        vec![CodeLens {
            range,
            command: Some(Command { title, command: COMMAND.to_string(), arguments: Some(vec![json!(uri.as_str())]) }),
            data: None,
        }]
    }

    /// Cancels the solve of `uri`, if one runs; its result will not be reported.
    pub fn cancel(&mut self, uri: &Uri) {
        if let Some(job) = self.jobs.remove(uri) {
            job.cancelled.store(true, Ordering::SeqCst);
            job.stop.store(true, Ordering::SeqCst);
        }
        self.jobs.retain(|_, job| !job.thread.is_finished());
    }

    /// Cancels every solve and waits for them to stop.
    pub fn cancel_all(&mut self) {
        for (_, job) in self.jobs.drain() {
            job.cancelled.store(true, Ordering::SeqCst);
            job.stop.store(true, Ordering::SeqCst);
            let _ = job.thread.join();
        }
    }

    /// Starts solving `text` (the document's) in the background; the verdict is sent
    /// to the client through `sender`.
    pub fn start(&mut self, uri: &Uri, text: String, sender: Sender<Message>) {
        self.cancel(uri);
        let stop = Arc::new(AtomicBool::new(false));
        let cancelled = Arc::new(AtomicBool::new(false));
        let verdicts = Arc::clone(&self.verdicts);
        let done = Arc::new(AtomicBool::new(false));
        let (job_stop, job_cancelled, job_done, job_uri) =
            (Arc::clone(&stop), Arc::clone(&cancelled), Arc::clone(&done), uri.clone());
        let memory_limit = self.memory_limit.unwrap_or_else(crate::memory::default_limit_bytes);
        // The engine recurses over formulas: it gets the stack the command line gives it.
        let spawned =
            std::thread::Builder::new().name("psg-lsp-solve".to_string()).stack_size(64 << 20).spawn(move || {
                let message = solve(&text, &job_stop, memory_limit);
                let finished = || job_done.store(true, Ordering::SeqCst);
                let Some((summary, message)) = message.filter(|_| !job_cancelled.load(Ordering::SeqCst)) else {
                    return finished();
                };
                if let Ok(mut verdicts) = verdicts.lock() {
                    verdicts.insert(job_uri, summary);
                }
                finished();
                let params = ShowMessageParams { typ: MessageType::INFO, message };
                let _ = sender.send(Message::Notification(Notification::new(ShowMessage::METHOD.to_string(), params)));
            });
        if let Ok(thread) = spawned {
            self.jobs.insert(uri.clone(), Job { stop, cancelled, done, thread });
        }
    }
}

/// Solves a model's text: the verdict in a few words, and the message to show;
/// `None` when `stop` was set by a cancellation. The memory cap sets `stop` too (the
/// watcher of `psg solve --max-memory`), and the verdict is then inconclusive.
fn solve(text: &str, stop: &Arc<AtomicBool>, memory_limit: u64) -> Option<(String, String)> {
    let (parsed, checked) = crate::check::check_source(text);
    let game = checked.game?;
    let name = game.name.clone();
    let started = Instant::now();
    let limits = Limits { timeout: Some(TIME_LIMIT), ..Limits::default() };
    let mut engine = Engine::new(game, limits);
    // As `psg solve` does: the verdict stands only if the game is the model as written.
    engine.as_written =
        Some(crate::check::reference::lower_as_written(&parsed.model).map_err(|error| error.to_string()));
    let watch = crate::memory::Watch::start(memory_limit, Arc::clone(stop));
    let (verdict, _) = crate::smt::interruptible(stop, || engine.run());
    let peak = watch.finish();
    let iterations = engine.iterations.len();
    let verdict = match verdict {
        Verdict::Interrupted if peak > memory_limit => {
            Verdict::Inconclusive(crate::engine::Inconclusive::MemoryLimit {
                limit_mb: memory_limit >> 20,
                resident_mb: peak >> 20,
                iterations,
            })
        }
        verdict => verdict,
    };
    let seconds = started.elapsed().as_secs_f64();
    let summary = match &verdict {
        Verdict::Realizable => "realizable".to_string(),
        Verdict::Unrealizable(_) => "unrealizable with these sensors".to_string(),
        Verdict::Inconclusive(reason) => format!("inconclusive: {reason}"),
        Verdict::Interrupted => return None,
    };
    let message = format!(
        "{name}: {summary} ({iterations} iteration{}, {seconds:.1} s; `psg solve` gives the certificate and the details)",
        if iterations == 1 { "" } else { "s" }
    );
    Some((summary, message))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A model that takes seconds to solve, so the cap stops it first.
    const SLOW: &str = include_str!("../../examples/benchmarks/partial/cinderella-2.5-blind.psg");

    #[cfg(target_os = "linux")]
    #[test]
    fn a_solve_past_its_memory_cap_is_inconclusive() {
        let stop = Arc::new(AtomicBool::new(false));
        let answer = solve(SLOW, &stop, 1);
        let (summary, _) = answer.unwrap_or_default();
        assert!(summary.starts_with("inconclusive: the memory limit (0 MB) was reached"), "{summary}");
    }
}
