use crate::{Access, FieldUse, Plugin, Stage, StepContext};
use sph_core::fields::names::SHIFT_VELOCITY;
use sph_core::{FieldError, Particles, Sources, VectorField};
use sph_kernels::prelude::*;

/// The transport-velocity formulation of Adami, Hu & Adams 2013 (J. Comput. Phys. 241, 292,
/// eqs. 7, 8 and 13): fluid particles are advected with `ṽ = v + δv`, where a constant
/// background pressure `p_b` pushes them towards a uniform distribution,
///
/// `δv_a = (Δt/2) · (−p_b/m_a) Σ_b (V_a² + V_b²) ∇_a W_ab`,   `V = m/ρ`,
///
/// (the half-step kick of `ṽ` in their velocity-Verlet scheme), and the momentum equation
/// gains the divergence of the extra stress `A = ρ v ⊗ (ṽ − v)` that the difference between
/// the two velocities carries:
///
/// `dv_a/dt += (1/m_a) Σ_b (V_a² + V_b²) ½(A_a + A_b)·∇_a W_ab`,  `(A·∇W)_i = ρ v_i (δv·∇W)`.
///
/// Wall neighbours count in the background-pressure sum (they keep particles off the walls);
/// walls are not shifted (`δv_w = 0`, so `A_w = 0`). Adami et al. and PySPH's Taylor–Green
/// example use `p_b = ρ0 c0²`; with this crate's pressure force and predictor–corrector that
/// value under-regularises the Taylor–Green vortex (kinetic energy −55% at t = 1 on 50²
/// particles), `10 ρ0 c0²` gives −1.8% (docs/validation.md), and the scene default is the latter.
#[derive(Clone, Debug)]
pub struct TransportVelocity {
    /// The background pressure `p_b` (Pa).
    pub background_pressure: f64,
    shift: Option<VectorField>,
}

impl TransportVelocity {
    /// The formulation with background pressure `p_b`.
    pub fn new(background_pressure: f64) -> Self {
        Self { background_pressure, shift: None }
    }
}

impl<V: SphVector, K: Kernel> Plugin<V, K> for TransportVelocity {
    fn name(&self) -> &'static str {
        "transport_velocity"
    }
    /// The background-pressure velocity, then the stress term that reads it.
    fn sweeps(&self) -> usize {
        2
    }
    fn stage(&self) -> Stage {
        Stage::Transport
    }
    fn fields(&self) -> Vec<FieldUse> {
        vec![FieldUse { name: SHIFT_VELOCITY, scalar: false, access: Access::Write }]
    }
    fn init(&mut self, particles: &mut Particles<V>) -> Result<(), FieldError> {
        self.shift = Some(particles.vector_handle(SHIFT_VELOCITY)?);
        Ok(())
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        let f = particles.fields_mut();
        let n = f.n_fluid;
        let (m, rho, v) = (&*f.m, &*f.rho, &*f.v);
        let handle = self.shift.expect("init registers the shift velocity");
        let nh = ctx.neighborhood(f.x, n);
        let k = -V::Real::of(0.5 * ctx.dt * self.background_pressure);
        {
            let dv = &mut f.extra.vector_mut(handle)[..n];
            nh.reduce_pairs(
                0..n,
                Sources::All,
                dv,
                |a| (a, V::ZERO),
                |acc, p| {
                    let (va, vb) = (m[p.a] / rho[p.a], m[p.b] / rho[p.b]);
                    acc.1 += p.grad_w() * (va * va + vb * vb);
                },
                |(a, sum)| sum * (k / m[a]),
            );
        }
        let dv = &f.extra.vector(handle)[..n];
        let half = V::Real::of(0.5);
        nh.accumulate_pairs(0..n, Sources::Fluid, &mut f.a[..n], |acc, p| {
            let (a, b) = (p.a, p.b);
            let (va, vb) = (m[a] / rho[a], m[b] / rho[b]);
            let g = p.grad_w();
            let stress = v[a] * (rho[a] * dv[a].dot(g)) + v[b] * (rho[b] * dv[b].dot(g));
            *acc += stress * (half * (va * va + vb * vb) / m[a]);
        });
    }
}
