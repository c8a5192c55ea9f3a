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

/// Serves the protocol on standard input and output until the client shuts the
/// server down.
pub fn run_stdio() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let (connection, io_threads) = lsp_server::Connection::stdio();
    server::serve(&connection)?;
    drop(connection);
    io_threads.join()?;
    Ok(())
}
