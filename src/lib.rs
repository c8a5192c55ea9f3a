//! psg: partial-information reactive synthesis with abstraction refinement and sensor
//! design. The stages, in the order data flows through them, are `syntax` → `check` →
//! `ir`; see ARCHITECTURE.md for the map.

pub mod abstraction;
pub mod certify;
pub mod check;
pub mod codegen;
pub mod diagnostic;
pub mod engine;
pub mod explicit;
pub mod failure;
pub mod game;
pub mod import;
pub mod input;
pub mod ir;
pub mod lsp;
pub mod memory;
pub mod output;
pub mod progress;
pub mod refine;
pub mod repl;
pub mod sensors;
pub mod simulate;
pub mod smt;
pub mod symbolic;
pub mod syntax;
