//! Distributed runs of `sph run`: which communicator a run gets, and gathering the ranks'
//! particles on rank 0 (final state, checkpoints).
//!
//! Under `mpirun -np N sph run SCENE.ron` (a build with the `mpi` feature) every rank builds
//! the scene, the simulation decomposes it into slabs
//! ([`sph_physics::distributed::SlabDecomposition`]) and each rank steps its slab; rank 0
//! gathers the state for the state hash, `run.json` and checkpoints. A test (or a program
//! using the library) runs ranks as threads with [`with_comm`].

use sph_core::Particles;
use sph_kernels::prelude::*;
use sph_physics::distributed::Communicator;
use std::cell::RefCell;

#[cfg(feature = "mpi")]
mod mpi_comm;
#[cfg(feature = "mpi")]
pub use mpi_comm::{MpiComm, init_mpi};

thread_local! {
    static COMM: RefCell<Option<Box<dyn Communicator>>> = const { RefCell::new(None) };
}

/// Runs `f` with `comm` as the communicator of the runs it starts on this thread (one rank
/// of a world of threads, e.g. [`sph_physics::distributed::ThreadComm`]).
pub fn with_comm<T>(comm: Box<dyn Communicator>, f: impl FnOnce() -> T) -> T {
    COMM.with(|c| *c.borrow_mut() = Some(comm));
    let out = f();
    COMM.with(|c| c.borrow_mut().take());
    out
}

/// The communicator for a run starting now: one set by [`with_comm`], else MPI's world when
/// this process is one of several MPI ranks, else none (a plain run).
pub(crate) fn take_comm() -> Option<Box<dyn Communicator>> {
    if let Some(c) = COMM.with(|c| c.borrow_mut().take()) {
        return Some(c);
    }
    #[cfg(feature = "mpi")]
    if let Some(c) = MpiComm::world().filter(|c| c.size() > 1) {
        return Some(Box::new(c));
    }
    None
}

/// Whether a communicator set by [`with_comm`] waits on this thread for a run to take it.
pub(crate) fn comm_is_set() -> bool {
    COMM.with(|c| c.borrow().is_some())
}

/// Whether an MPI launcher (`mpirun`, `srun`) started this process: Open MPI, MPICH/PMI or
/// PMIx set these variables for each rank.
pub fn launched_by_mpi() -> bool {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"].iter().any(|v| std::env::var_os(v).is_some())
}

/// Stops every rank of an MPI run (after this rank printed its error), so that none waits
/// forever for a message from this one; nothing outside MPI.
pub fn abort_world(code: i32) {
    #[cfg(feature = "mpi")]
    if let Some(c) = MpiComm::world().filter(|c| c.size() > 1) {
        c.abort(code);
    }
    let _ = code;
}

/// This process's rank and the number of ranks when it runs under MPI (else `(0, 1)`).
pub fn mpi_rank_and_size() -> (usize, usize) {
    #[cfg(feature = "mpi")]
    if let Some(c) = MpiComm::world() {
        return (c.rank(), c.size());
    }
    (0, 1)
}

/// One store with `template`'s field layout holding the particles of every record list in
/// `all` (each rank's own, gathered), fluid first, each kind in id order.
pub(crate) fn assemble<V: SphVector>(template: &Particles<V>, all: &[Vec<u64>]) -> Particles<V> {
    let mut store = template.clone();
    store.remove_in_order(&(0..store.len()).collect::<Vec<_>>()).expect("indices of the store");
    for w in all {
        store.append_records(w);
    }
    let mut order: Vec<usize> = (0..store.len()).collect();
    let n = store.n_fluid();
    order[..n].sort_by_key(|&i| store.ids()[i]);
    order[n..].sort_by_key(|&i| store.ids()[i]);
    store.permute(&order).expect("a permutation within each kind");
    store
}

/// Serialises `values` as words (RON text, padded), for gathering what is not particles.
pub(crate) fn to_words<T: serde::Serialize>(values: &T) -> Vec<u64> {
    let text = ron::to_string(values).unwrap_or_default();
    let mut bytes = text.into_bytes();
    let len = bytes.len() as u64;
    bytes.resize(bytes.len().div_ceil(8) * 8, b' ');
    std::iter::once(len).chain(bytes.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().expect("8")))).collect()
}

/// The inverse of [`to_words`].
pub(crate) fn from_words<T: serde::de::DeserializeOwned>(words: &[u64]) -> Option<T> {
    let (&len, rest) = words.split_first()?;
    let bytes: Vec<u8> = rest.iter().flat_map(|w| w.to_le_bytes()).take(len as usize).collect();
    ron::from_str(std::str::from_utf8(&bytes).ok()?).ok()
}
