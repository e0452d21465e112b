use crate::{Access, FieldUse, Plugin, Stage, StepContext};
use rayon::prelude::*;
use sph_core::fields::names::TEMPERATURE;
use sph_core::{FieldError, Particles, ScalarField};
use sph_kernels::prelude::*;

/// Thermal buoyancy in the Boussinesq approximation (Boussinesq 1903; e.g. Tritton,
/// *Physical Fluid Dynamics*, §13.2): the density varies only in the body force,
/// `ρ = ρ0 (1 − β (T − T0))`, which adds to the fluid's acceleration
///
/// `dv_a/dt += −β (T_a − T0) g`
///
/// (with `BodyForce` supplying `g` itself), so warm fluid rises and natural convection can be
/// simulated. Reads the `temperature` field.
#[derive(Clone, Copy, Debug)]
pub struct Buoyancy {
    /// The thermal expansion coefficient `β` (1/K; water ≈ 2.1e-4 at 20 °C).
    pub beta: f64,
    /// The reference temperature `T0` (K) at which the density is `ρ0`.
    pub t0: f64,
    temperature: Option<ScalarField>,
}

impl Buoyancy {
    /// Buoyancy with expansion coefficient `beta` about `t0`.
    pub fn new(beta: f64, t0: f64) -> Self {
        Self { beta, t0, temperature: None }
    }
}

impl<V: SphVector, K: Kernel> Plugin<V, K> for Buoyancy {
    fn name(&self) -> &'static str {
        "buoyancy"
    }
    fn stage(&self) -> Stage {
        Stage::Forces
    }
    fn fields(&self) -> Vec<FieldUse> {
        vec![FieldUse { name: TEMPERATURE, scalar: true, access: Access::Read }]
    }
    fn init(&mut self, particles: &mut Particles<V>) -> Result<(), FieldError> {
        self.temperature = Some(particles.scalar_handle(TEMPERATURE)?);
        Ok(())
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        let f = particles.fields_mut();
        let n = f.n_fluid;
        let t = &f.extra.scalar(self.temperature.expect("init looks up the temperature"))[..n];
        let (beta, t0, g) = (V::Real::of(self.beta), V::Real::of(self.t0), ctx.gravity);
        f.a[..n].par_iter_mut().zip(t).with_min_len(1024).for_each(|(a, &t)| *a -= g * (beta * (t - t0)));
    }
}
