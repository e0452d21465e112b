use crate::{Plugin, Stage, StepContext};
use sph_core::operators::{self, Selection};
use sph_core::{Particles, Sources};
use sph_kernels::prelude::*;

/// Density by summation over fluid and wall neighbours (Monaghan 1992, eq. 2.7):
/// `ρ_a = Σ_b m_b W_ab`. Exact mass conservation; underestimates density at free surfaces.
#[derive(Clone, Copy, Debug, Default)]
pub struct SummationDensity;

impl<V: SphVector, K: Kernel> Plugin<V, K> for SummationDensity {
    fn name(&self) -> &'static str {
        "summation_density"
    }
    fn stage(&self) -> Stage {
        Stage::Density
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        let f = particles.fields_mut();
        let nh = ctx.neighborhood(f.x, f.n_fluid);
        let sel = Selection { targets: 0..f.n_fluid, sources: Sources::All };
        operators::density_summation(&nh, &sel, f.m, &mut f.rho[..f.n_fluid]);
    }
}
