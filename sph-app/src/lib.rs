//! # sph-app
//!
//! The `sph` program. The binary only calls [`main_with_args`]; everything lives in this
//! library so that it is testable. Subcommands so far:
//!
//! - `sph kernels [--dim D] [--format table|csv]`: the kernel table — normalisation, support,
//!   W and dW/dq at sample q, and the lattice Shepard error per h/dx.
//!
//! Later issues add `run`, `validate`, `check`, `bench`.

pub mod commands;

use clap::{Parser, Subcommand};
use std::ffi::OsString;
use std::process::ExitCode;

/// Command-line interface of `sph`.
#[derive(Debug, Parser)]
#[command(name = "sph", version, about = "Smoothed Particle Hydrodynamics: scenes, runs, validation")]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands of `sph`.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print every kernel's normalisation, sample values and lattice Shepard errors.
    Kernels(commands::kernels::KernelsArgs),
}

/// Parses `args` (including the program name) and runs the command; the exit code is 0 on
/// success, 2 for a usage error.
pub fn main_with_args<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    let mut out = std::io::stdout().lock();
    let result = match cli.command {
        Command::Kernels(args) => commands::kernels::run(&args, &mut out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
