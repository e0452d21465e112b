//! # sph-app
//!
//! The `sph` program. The binary only calls [`main_with_args`]; everything lives in this
//! library so that it is testable. Subcommands so far:
//!
//! - `sph run SCENE.ron [--out DIR] [--force] [--end-time T] [--threads N] [--checkpoint-every N]`:
//!   runs a scene, writes VTK frames, probes, checkpoints and `run.json`;
//!   `sph run --resume OUT/checkpoint.bin` continues it bit-identically.
//! - `sph check SCENE.ron`: checks a scene and sets it up without running a step.
//! - `sph scene --example NAME`: prints a commented example scene (`--list` for the names).
//! - `sph validate [CASE…] [--quick] [--format table|json]`: validation cases against their
//!   references.
//! - `sph bench [SCENE.ron] [--particles N] [--steps K | --sim-time T] [--threads N]
//!   [--format table|json]`: particle-steps per second, memory and the time per phase.
//! - `sph tradeoff CASE [--quick] [--kernel K]… [--h-over-dx R,…] [--spacing DX,…]
//!   [--neighbors KIND]… [--precision f32,f64]`: the speed/accuracy trade of a case.
//! - `sph kernels [--dim D] [--format table|csv]`: the kernel table — normalisation, support,
//!   W and dW/dq at sample q, and the lattice Shepard error per h/dx.

pub mod build;
pub mod checkpoint;
pub mod commands;
pub mod distributed;
pub mod output;
pub mod plot;
pub mod points;
pub mod probes;
pub mod runner;
pub mod scene;
pub mod validate;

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
    /// Run a scene (or resume one from its checkpoint).
    Run(commands::run::RunArgs),
    /// Parse, check and set up a scene without running it.
    Check(commands::check::CheckArgs),
    /// Print a commented example scene to start from.
    Scene(commands::scene::SceneArgs),
    /// Run validation cases against their references.
    Validate(commands::validate::ValidateArgs),
    /// Measure how fast a scene steps (default: the 3D dam break), its memory and phases.
    Bench(commands::bench::BenchArgs),
    /// Run a validation case over a grid of knobs: error against wall time, Pareto front.
    Tradeoff(commands::tradeoff::TradeoffArgs),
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
    // under an MPI launcher, MPI is initialised for a run or a benchmark and finalised after
    #[cfg(feature = "mpi")]
    let _universe = match &cli.command {
        Command::Run(_) | Command::Bench(_) => distributed::launched_by_mpi().then(distributed::init_mpi).flatten(),
        _ => None,
    };
    #[cfg(feature = "mpi")]
    if _universe.is_some() {
        // a panicking rank stops the others, which would wait for it forever
        let report = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            report(info);
            distributed::abort_world(101);
        }));
    }
    #[cfg(not(feature = "mpi"))]
    if matches!(&cli.command, Command::Run(_) | Command::Bench(_)) && distributed::launched_by_mpi() {
        eprintln!(
            "error: started by an MPI launcher, but this sph was built without MPI: every rank would run the whole \
             scene on its own; build it with `cargo build --release -p sph-app --features mpi`"
        );
        return ExitCode::from(2);
    }
    let result = match cli.command {
        Command::Kernels(args) => commands::kernels::run(&args, &mut std::io::stdout().lock()),
        Command::Run(args) => return ExitCode::from(commands::run::run(&args)),
        Command::Check(args) => return ExitCode::from(commands::check::run(&args)),
        Command::Scene(args) => return ExitCode::from(commands::scene::run(&args)),
        Command::Validate(args) => return ExitCode::from(commands::validate::run(&args)),
        Command::Bench(args) => return ExitCode::from(commands::bench::run(&args)),
        Command::Tradeoff(args) => return ExitCode::from(commands::tradeoff::run(&args)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
