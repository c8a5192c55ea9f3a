//! The `psg` command-line program: a thin layer over the library.

mod cli;
mod solve;

fn main() -> std::process::ExitCode {
    cli::main()
}
