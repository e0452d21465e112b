use crate::{Plugin, Stage, StepContext};
use sph_core::{Particles, Sources};
use sph_kernels::prelude::*;

/// The symmetric, momentum-conserving pressure force (Monaghan 1992, eq. 3.3):
///
/// `dv_a/dt += −Σ_b m_b (p_a/ρ_a² + p_b/ρ_b²) ∇_a W_ab`,
///
/// over fluid and wall neighbours (walls carry the pressure of their boundary condition).
#[derive(Clone, Copy, Debug, Default)]
pub struct PressureForce;

impl<V: SphVector, K: Kernel> Plugin<V, K> for PressureForce {
    fn name(&self) -> &'static str {
        "pressure_force"
    }
    fn stage(&self) -> Stage {
        Stage::Forces
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        let f = particles.fields_mut();
        let n = f.n_fluid;
        let (m, rho, p) = (&*f.m, &*f.rho, &*f.p);
        let nh = ctx.neighborhood(f.x, n);
        nh.accumulate_pairs(0..n, Sources::All, &mut f.a[..n], |acc, pair| {
            let (ra, rb) = (rho[pair.a], rho[pair.b]);
            *acc -= pair.grad_w() * (m[pair.b] * (p[pair.a] / (ra * ra) + p[pair.b] / (rb * rb)));
        });
    }
}
