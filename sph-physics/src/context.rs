//! [`StepContext`]: everything a plugin may read during one evaluation of the rates.

use crate::Material;
use sph_core::Neighborhood;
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
}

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
    /// `h`.
    pub fn h(&self) -> V::Real {
        self.kernel.h()
    }
}
