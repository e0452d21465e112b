use crate::{Plugin, Stage, StepContext};
use rayon::prelude::*;
use sph_core::Particles;
use sph_kernels::prelude::*;

/// A uniform body force per unit mass on the fluid, `dv_a/dt += g` (gravity, or any
/// constant acceleration such as a Poiseuille driving force).
#[derive(Clone, Copy, Debug, Default)]
pub struct BodyForce;

impl<V: SphVector, K: Kernel> Plugin<V, K> for BodyForce {
    fn name(&self) -> &'static str {
        "body_force"
    }
    fn stage(&self) -> Stage {
        Stage::Forces
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        let f = particles.fields_mut();
        let g = ctx.gravity;
        f.a[..f.n_fluid].par_iter_mut().with_min_len(1024).for_each(|a| *a += g);
    }
}
