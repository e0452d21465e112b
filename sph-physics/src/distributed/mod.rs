//! Distributed runs: the domain decomposed across ranks, each stepping its part with a halo
//! of copies of its neighbours' particles, bit-identical to one process.
//!
//! - [`Communicator`]: the collective messages a run needs (MPI in `sph-app`'s `mpi`
//!   feature; [`ThreadComm`] between threads; [`SingleRank`]).
//! - [`Slabs`] and [`SlabDecomposition`]: slabs along the longest axis, balanced by fluid
//!   particle count, with migration and the halo exchange.
//! - [`Halo`]: what [`crate::Simulation`] asks of a decomposition during a step
//!   ([`crate::Simulation::set_halo`]).
//!
//! ```
//! use sph_physics::distributed::{Halo, SingleRank, SlabDecomposition};
//! use sph_core::{Particles, ParticleInit};
//! use glam::DVec2;
//! let mut p = Particles::<DVec2>::new();
//! p.add_fluid(ParticleInit { x: DVec2::X, v: DVec2::ZERO, m: 1.0, rho: 1000.0 });
//! let mut d = SlabDecomposition::new(SingleRank, None, &p, 50);
//! assert!(Halo::<DVec2>::prepare(&mut d, &mut p, 0, 0.1, 0.01, true).unwrap()); // the first selection
//! assert_eq!(p.len(), 1); // one rank owns everything and holds no copies
//! ```

mod comm;
mod decomposition;
mod slabs;
mod sync;
mod threads;

pub use comm::{Communicator, SingleRank};
pub use decomposition::SlabDecomposition;
pub use slabs::Slabs;
pub use sync::{HaloLink, HaloSync, global_sum};
pub use threads::ThreadComm;

use sph_core::Particles;
use sph_kernels::prelude::*;
use thiserror::Error;

/// Why a decomposition cannot go on.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum HaloError {
    /// A particle moved farther since the halo was selected than the halo allowed for: its
    /// neighbours may have been missing.
    #[error(
        "a particle moved {moved:.3e} m along the decomposition axis since the halo was selected, more than the {allowed:.3e} m the halo allows for; shorten the time step (max_dt)"
    )]
    TooFast {
        /// How far it moved (m).
        moved: f64,
        /// How far the halo allowed (m).
        allowed: f64,
    },
    /// Another rank stopped the run (its error is in its own output).
    #[error("step {step}: another rank stopped the run (see that rank's error)")]
    OtherRank {
        /// The step.
        step: u64,
    },
}

/// What a [`crate::Simulation`] asks of a domain decomposition. Every method is collective:
/// all ranks call it in the same order.
pub trait Halo<V: SphVector>: Send {
    /// This rank.
    fn rank(&self) -> usize;
    /// The number of ranks.
    fn size(&self) -> usize;
    /// At the start of a step: makes sure this rank holds, besides its own particles, copies
    /// of every particle its own ones can reach in the coming step — `reach` is how far one
    /// evaluation's sums look (the longest chain of sweeps times the support radius) and
    /// `motion` bounds how far a particle moves in the step — by keeping the halo it has or
    /// selecting a new one (moving particles that left this rank's part to their owners).
    /// With `strict` — the particles moved while this halo was in use, as an explicit step
    /// moves them between its evaluations — it fails if a particle moved farther than the
    /// halo allowed for; without (an implicit solver chooses the halo after its drift, for
    /// the positions every sweep uses until the next drift) it selects a new halo then.
    /// Returns whether the store changed (a new halo, or the kept one's particles arranged
    /// again after a reorder or an exclusion): state cached by index is then stale.
    fn prepare(
        &mut self,
        particles: &mut Particles<V>,
        step: u64,
        reach: f64,
        motion: f64,
        strict: bool,
    ) -> Result<bool, HaloError>;
    /// After a step: fails if a particle moved farther since the halo was selected than the
    /// halo allows for (some sum may then have missed a neighbour). Local: the caller reduces.
    fn check(&mut self, particles: &Particles<V>) -> Result<(), HaloError>;
    /// After a stage of an evaluation: writes each copy over with its original's fields.
    fn refresh(&mut self, particles: &mut Particles<V>);
    /// After particles were removed within a step (exclusion): maps the halo to the store
    /// as it is now. The same particles are removed on their owners and their copies.
    fn reindex(&mut self, particles: &Particles<V>);
    /// `(fluid, walls)` when the store holds this rank's own particles at the front of each
    /// kind's range, as [`crate::StepContext::owned`] reports them to the plugins; `None`
    /// when it does not (particles were excluded within the step).
    fn owned_counts(&self) -> Option<(usize, usize)>;
    /// Whether the particle with `id` is a halo copy here (not owned).
    fn is_halo(&self, id: u64) -> bool;
    /// Between the sweeps of an iteration (an implicit solver's): writes each copy's entry of
    /// every field in `fields` — arrays over the store, or over its fluid `0..n_fluid` — over
    /// with its original's, in one exchange.
    fn refresh_reals(&mut self, fields: &mut [&mut [V::Real]]);
    /// As [`Halo::refresh_reals`], for a vector field (an implicit solver's velocities).
    fn refresh_vectors(&mut self, field: &mut [V]);
    /// Whether the point `x` lies in this rank's part of the domain: every particle within
    /// the reach of it is here, owned or a copy. Exactly one rank owns each point.
    fn owns_point(&self, x: V) -> bool;
    /// The largest `x` over all ranks.
    fn max(&mut self, x: f64) -> f64;
    /// Every rank's `words` on rank 0, in rank order.
    fn gather(&mut self, words: &[u64]) -> Option<Vec<Vec<u64>>>;
    /// Every rank's `words` on every rank, in rank order.
    fn all_gather(&mut self, words: &[u64]) -> Vec<Vec<u64>>;
    /// What the decomposition did and cost on this rank so far.
    fn stats(&self) -> HaloStats;
}

/// What a decomposition did and cost on one rank.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HaloStats {
    /// Wall seconds in the refreshes after each stage (packing, exchange, unpacking).
    pub refresh_s: f64,
    /// Wall seconds in the preparations at the start of each step (dropping the halo,
    /// re-balancing, migration, selecting and fetching the new halo).
    pub prepare_s: f64,
    /// Refreshes done.
    pub refreshes: u64,
    /// Halo selections (with migration and re-balancing when due); the steps between keep
    /// the halo and the store as they are.
    pub selections: u64,
    /// Particles that this rank sent to another owner (migration).
    pub migrated: u64,
    /// Re-balancings of the slabs.
    pub rebalances: u64,
    /// Halo copies held now.
    pub copies: usize,
}
