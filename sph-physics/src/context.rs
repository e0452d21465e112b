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
}

impl<V: SphVector, K: Kernel> StepContext<'_, V, K> {
    /// The pairwise-loop driver over positions `x` (which must be those the search was
    /// updated with) with `n_fluid` fluid particles.
    pub fn neighborhood<'b>(&'b self, x: &'b [V], n_fluid: usize) -> Neighborhood<'b, V, K> {
        Neighborhood::new(self.search, x, self.kernel, n_fluid)
    }
    /// `h`.
    pub fn h(&self) -> V::Real {
        self.kernel.h()
    }
}
