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
