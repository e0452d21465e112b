//! [`StepContext`]: everything a plugin may read during one evaluation of the rates.

use crate::Material;
use crate::distributed::HaloSync;
use rayon::prelude::*;
use sph_core::{ExactSum, Neighborhood, PairCache};
use sph_kernels::SmoothingKernel;
use sph_kernels::prelude::*;
use sph_neighbors::NeighborSearch;

/// The context of one rates evaluation, shared by every plugin: the neighbour search (already
/// updated for the current positions), the kernel bound to `h`, the material, the body
/// force, the time, the step and the time step.
pub struct StepContext<'a, V: SphVector, K: Kernel> {
    /// The neighbour search over all particles (fluid and boundary).
    pub search: &'a dyn NeighborSearch<V>,
    /// The smoothing kernel bound to `h`.
    pub kernel: SmoothingKernel<V, K>,
    /// The fluid's material constants.
    pub material: &'a Material,
    /// The body-force acceleration (gravity).
    pub gravity: V,
    /// Simulated time (s) at which the rates are evaluated.
    pub time: f64,
    /// The current time step (s).
    pub dt: f64,
    /// The step number.
    pub step: u64,
    /// In a distributed run, when the store holds this rank's own particles at the front of
    /// each kind's range — `(fluid, walls)`: fluid `0..fluid` and walls
    /// `n_fluid..n_fluid + walls` are its own, the rest of each range halo copies — their
    /// counts; `None` otherwise (every particle is a target). A plugin that does one sweep
    /// ([`crate::Plugin::sweeps`]) may take only these as targets
    /// ([`StepContext::fluid_targets`], [`StepContext::wall_targets`]): the copies' values are
    /// overwritten with their originals' after the stage.
    pub owned: Option<(usize, usize)>,
    /// In a distributed run, the collective operations between sweeps (an implicit solver's
    /// iterations refresh the copies and reduce their error over the ranks); `None` in one
    /// process.
    pub halo: Option<&'a dyn HaloSync<V>>,
    /// The step's `m_b ∇W_ab` of every pair of the fluid targets
    /// ([`StepContext::fluid_targets`]) with all their neighbours, in id order, at the current
    /// positions, when an implicit pressure solver built them this evaluation
    /// ([`crate::PressureSolver::pair_gradients`]); `None` otherwise. A pairwise force of the
    /// form `m_b f_ab ∇W_ab` may stream it instead of querying [`StepContext::search`]
    /// ([`crate::AccelerationTerm::gradient_term`]): the same pairs in the same order.
    pub pair_gradients: Option<&'a PairCache<V>>,
}

/// The chunk length of [`StepContext::owned_fluid_mean`]'s parallel sums.
const CHUNK: usize = 4096;

impl<V: SphVector, K: Kernel> StepContext<'_, V, K> {
    /// The pairwise-loop driver over positions `x` (which must be those the search was
    /// updated with) with `n_fluid` fluid particles.
    pub fn neighborhood<'b>(&'b self, x: &'b [V], n_fluid: usize) -> Neighborhood<'b, V, K> {
        Neighborhood::new(self.search, x, self.kernel, n_fluid)
    }
    /// The fluid targets a one-sweep plugin must compute: `0..n_fluid`, or the owned fluid of
    /// a distributed run ([`StepContext::owned`]).
    pub fn fluid_targets(&self, n_fluid: usize) -> std::ops::Range<usize> {
        0..self.owned.map_or(n_fluid, |(fluid, _)| fluid.min(n_fluid))
    }
    /// The wall targets a one-sweep plugin must compute: `n_fluid..len`, or the owned walls of
    /// a distributed run ([`StepContext::owned`]).
    pub fn wall_targets(&self, n_fluid: usize, len: usize) -> std::ops::Range<usize> {
        n_fluid..self.owned.map_or(len, |(_, walls)| (n_fluid + walls).min(len))
    }
    /// The mean of `f(a)` over this rank's own fluid particles — all of `0..n_fluid` in one
    /// process, those of every rank in a distributed run — summed exactly
    /// ([`ExactSum`]) so that it is the same bits whatever the thread and rank counts: what a
    /// convergence test decides on. `ids` are the store's ids; 0 without fluid.
    pub fn owned_fluid_mean(&self, n_fluid: usize, ids: &[u64], f: impl Fn(usize) -> f64 + Sync) -> f64 {
        let end = self.fluid_targets(n_fluid).end;
        // without the store's arrangement (particles excluded within the step), by id
        let copies = match (self.owned, self.halo) {
            (None, Some(h)) => Some(h.copy_mask(&ids[..end])),
            _ => None,
        };
        let own = |a: usize| copies.as_ref().is_none_or(|c| !c[a]);
        let (sum, count) = (0..end.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                // one pass: the ownership test and `f` once per particle, counted as summed
                let mut count = 0u64;
                let sum = ExactSum::of((c * CHUNK..((c + 1) * CHUNK).min(end)).filter(|&a| own(a)).map(|a| {
                    count += 1;
                    f(a)
                }));
                (sum, count)
            })
            .reduce(
                || (ExactSum::new(), 0),
                |(mut s, k), (t, l)| {
                    s.merge(&t);
                    (s, k + l)
                },
            );
        let (sum, count) = match self.halo {
            Some(h) => h.sum_and_count(&sum, count),
            None => (sum.value(), count),
        };
        if count == 0 { 0.0 } else { sum / count as f64 }
    }
    /// Whether `local` holds on any rank (itself in one process).
    pub fn any(&self, local: bool) -> bool {
        self.halo.map_or(local, |h| h.any(local))
    }
    /// In a distributed run, writes each halo copy's entry of every field in `fields` over
    /// with its original's ([`HaloSync::refresh_reals`]); nothing in one process.
    pub fn refresh_reals(&self, fields: &mut [&mut [V::Real]]) {
        if let Some(h) = self.halo {
            h.refresh_reals(fields);
        }
    }
    /// As [`StepContext::refresh_reals`], for a vector field.
    pub fn refresh_vectors(&self, field: &mut [V]) {
        if let Some(h) = self.halo {
            h.refresh_vectors(field);
        }
    }
    /// `h`.
    pub fn h(&self) -> V::Real {
        self.kernel.h()
    }
}
