use crate::{Plugin, Stage, StepContext};
use rayon::prelude::*;
use sph_core::Particles;
use sph_kernels::prelude::*;

/// The equation of state of the material ([`crate::EosKind`]: Tait or linear) applied to the
/// fluid particles: `p_a = p(ρ_a)`.
#[derive(Clone, Copy, Debug, Default)]
pub struct EquationOfState;

impl<V: SphVector, K: Kernel> Plugin<V, K> for EquationOfState {
    fn name(&self) -> &'static str {
        "equation_of_state"
    }
    fn stage(&self) -> Stage {
        Stage::Pressure
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        let f = particles.fields_mut();
        let n = f.n_fluid;
        let mat = ctx.material;
        f.p[..n]
            .par_iter_mut()
            .zip(&f.rho[..n])
            .with_min_len(1024)
            .with_max_len(crate::simulation::PIECE)
            .for_each(|(p, &rho)| *p = mat.pressure(rho));
    }
}
