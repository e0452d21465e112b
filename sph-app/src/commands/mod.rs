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

/// The stack of rayon's workers: the main thread's usual 8 MiB, since [`on_pool`] drives a
/// whole run (scene set-up, output, checkpoints) from one of them.
pub(crate) const WORKER_STACK: usize = 8 << 20;

/// Sizes rayon's global pool to `threads` workers (none: all cores), each with
/// an 8 MiB stack; the message on failure. Without `threads` a pool built earlier in the
/// process (a library caller's, or an earlier command's) is kept as it is.
pub fn set_threads(threads: Option<usize>) -> Result<(), String> {
    let pool = rayon::ThreadPoolBuilder::new().stack_size(WORKER_STACK);
    match threads {
        Some(t) => pool.num_threads(t).build_global().map_err(|e| format!("--threads {t}: {e}")),
        None => {
            let _ = pool.build_global();
            Ok(())
        }
    }
}

/// Runs `f` on a worker of rayon's global pool, the calling thread waiting for it, when the
/// caller is the program's main thread, no MPI launcher started this process (MPI is
/// initialised `Funneled`: only the thread that initialised it may call it) and no
/// communicator waits in this thread's [`crate::distributed::with_comm`] (a run takes it
/// from its own thread). Elsewhere `f` runs here: a library caller's threads (several runs
/// at once, as the tests start them) are not queued on the pool's workers. A step driven
/// from a worker hands each of its parallel loops to the pool from inside it, so the worker
/// that forks takes a share itself and no thread outside the pool sleeps and wakes around
/// every loop: 2–12% less wall time on the benchmark scene (four alternated runs of
/// `sph bench --sim-time 0.05 --threads 2`, docs/performance.md).
pub fn on_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    let main = std::thread::current().name() == Some("main");
    if !main || crate::distributed::launched_by_mpi() || crate::distributed::comm_is_set() {
        f()
    } else {
        rayon::scope(|_| f())
    }
}
