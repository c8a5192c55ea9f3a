//! `psg lsp`: a language server for `.psg` files over standard input and output.
//!
//! On open and on every change it parses and checks the document (never the solver,
//! so it answers at typing speed) and publishes the diagnostics with their codes,
//! ranges and related spans; the checker's "did you mean" help becomes a quick fix.
//! It also answers hover (a name's declaration and type, a definition's formula, an
//! input's sensor lines), go to definition, references, rename, the outline, `psg
//! fmt` as formatting, semantic tokens and completion ([`complete`], which the REPL
//! uses too). A "solve" code lens runs the engine on a background thread, cancelled
//! by an edit ([`solve`]); nothing else waits for the solver.
//!
//! The protocol layer is `lsp-server` with `lsp-types`, the crates rust-analyzer is
//! built on: a synchronous loop over a channel of messages, with no async runtime.
//! That fits psg, whose work per message is a parse and a check of one file taking
//! milliseconds and all of it on one thread; `tower-lsp` would bring tokio and an
//! async trait for no gain, and make the 64 MiB stack the checker may need (see
//! `main.rs`) harder to guarantee on its worker threads.
//!
//! Positions are UTF-16 columns (the protocol's default); [`text::LineIndex`]
//! converts them to psg's byte spans.

pub mod analysis;
pub mod complete;
pub mod features;
pub mod server;
pub mod solve;
pub mod text;
pub mod transport;

/// Serves the protocol on standard input and output until the client shuts the
/// server down. The framing is psg's own ([`transport`]: a capped message size);
/// `lsp-server` provides the message types and the handshake.
pub fn run_stdio() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    use std::sync::{Arc, Mutex};
    let (to_server, from_client) = crossbeam_channel::unbounded();
    let (to_client, from_server) = crossbeam_channel::unbounded();
    let (errors, error_answers) = crossbeam_channel::unbounded();
    let failure: Arc<Mutex<Option<transport::FrameError>>> = Arc::default();
    let reader_failure = Arc::clone(&failure);
    // The reader is never joined: after `shutdown` it may be waiting on stdin, and
    // the process ends without it.
    std::thread::Builder::new().name("psg-lsp-reader".to_string()).spawn(move || {
        let mut stdin = std::io::stdin().lock();
        let result = transport::read_messages(&mut stdin, transport::MAX_MESSAGE_BYTES, &to_server, &errors);
        if let (Err(error), Ok(mut slot)) = (result, reader_failure.lock()) {
            *slot = Some(error);
        }
        // Dropping the senders (after the failure is recorded) ends the server's loop.
    })?;
    let writer = std::thread::Builder::new().name("psg-lsp-writer".to_string()).spawn(move || {
        let mut stdout = std::io::stdout().lock();
        transport::write_messages(&mut stdout, &from_server, &error_answers)
    })?;
    let connection = lsp_server::Connection { sender: to_client, receiver: from_client };
    let served = server::serve(&connection);
    drop(connection);
    let written = writer.join().map_err(|_| "the writer thread panicked")?;
    served?;
    if let Some(error) = failure.lock().ok().and_then(|mut slot| slot.take()) {
        return Err(Box::new(error));
    }
    written?;
    Ok(())
}
