//! One module per `sph` subcommand.

pub mod bench;
pub mod check;
pub mod kernels;
pub mod run;
pub mod scene;
pub mod tradeoff;
pub mod validate;

/// How a command prints its results (`--format table|json`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A table for people.
    #[default]
    Table,
    /// JSON for programs (`sph validate`: one object per case and line; `sph bench`: one
    /// object).
    Json,
}

/// Sizes rayon's global pool to `threads` workers (none: all cores); the message on failure.
pub fn set_threads(threads: Option<usize>) -> Result<(), String> {
    match threads {
        Some(t) => {
            rayon::ThreadPoolBuilder::new().num_threads(t).build_global().map_err(|e| format!("--threads {t}: {e}"))
        }
        None => Ok(()),
    }
}

/// Runs `f` on a worker of rayon's global pool, the calling thread waiting for it, unless an
/// MPI launcher started this process (MPI is initialised `Funneled`: only the thread that
/// initialised it may call it, so a distributed run stays on the main thread). A step driven
/// from a worker hands each of its parallel loops to the pool from inside it, so the worker
/// that forks takes a share itself and no thread outside the pool sleeps and wakes around
/// every loop: 2–12% less wall time on the benchmark scene (four alternated runs of
/// `sph bench --sim-time 0.05 --threads 2`, docs/performance.md).
pub fn on_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    if crate::distributed::launched_by_mpi() { f() } else { rayon::scope(|_| f()) }
}
