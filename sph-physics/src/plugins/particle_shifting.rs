use crate::{Access, FieldUse, Plugin, Stage, StepContext};
use rayon::prelude::*;
use sph_core::fields::names::SHIFT_VELOCITY;
use sph_core::{FieldError, Particles, Sources, VectorField};
use sph_kernels::prelude::*;

/// Particle shifting of the δ⁺-SPH model (Sun, Colagrossi, Marrone & Zhang 2017, Comput.
/// Methods Appl. Mech. Eng. 315, 25, eq. 7): fluid particles are advected with `v + δv`,
///
/// `δv_a = −coefficient · h · U · Σ_b [1 + R (W_ab/W(Δx))^n] ∇_a W_ab · m_b/ρ_b`,
///
/// with `R = 0.2`, `n = 4`, `Δx` the initial spacing and `U` the flow's reference speed. It
/// is the Fickian shift `δr = −D ∇C` of Lind et al. 2012 (J. Comput. Phys. 231, 1499) with
/// the anti-clumping term of Monaghan 2000, and Sun et al.'s `D = CFL·Ma·(2h)²` per step of
/// `Δt = CFL h/c0`, i.e. `δr/Δt = −4 h U Σ…` (coefficient 4). `∇C` vanishes on a uniform
/// distribution, so shifting moves particles only where they cluster or open gaps.
///
/// All neighbours (wall particles included) count in `Σ`, so walls push particles away
/// rather than attract them. As a safeguard the shift per step is capped at
/// `max_shift · h` (`|δv| Δt ≤ max_shift h`). Meant for internal flows: it has no
/// free-surface treatment, so at a free surface it would push particles outwards.
#[derive(Clone, Debug)]
pub struct ParticleShifting {
    /// The coefficient of `h U` (4 from Sun et al. 2017 as derived above).
    pub coefficient: f64,
    /// The reference flow speed `U` (m/s).
    pub u_ref: f64,
    /// The initial particle spacing `Δx` (m), for `W(Δx)`.
    pub dx: f64,
    /// The largest shift per step as a fraction of `h` (0.05).
    pub max_shift: f64,
    shift: Option<VectorField>,
}

impl ParticleShifting {
    /// δ⁺-SPH shifting with reference speed `u_ref` and spacing `dx`, coefficient 4, cap 0.05 h.
    pub fn new(u_ref: f64, dx: f64) -> Self {
        Self { coefficient: 4.0, u_ref, dx, max_shift: 0.05, shift: None }
    }
}

impl<V: SphVector, K: Kernel> Plugin<V, K> for ParticleShifting {
    fn name(&self) -> &'static str {
        "particle_shifting"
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
        let (m, rho) = (&*f.m, &*f.rho);
        let h = ctx.h();
        let w_dx = ctx.kernel.w(V::Real::of(self.dx));
        let r = V::Real::of(0.2);
        let scale = -V::Real::of(self.coefficient * self.u_ref) * h;
        let cap = V::Real::of(self.max_shift) * h / V::Real::of(ctx.dt.max(1e-300));
        let dv = &mut f.extra.vector_mut(self.shift.expect("init registers the shift velocity"))[..n];
        let nh = ctx.neighborhood(f.x, n);
        nh.reduce_pairs(
            0..n,
            Sources::All,
            dv,
            |_| V::ZERO,
            |acc, p| {
                let q = p.w() / w_dx;
                let q2 = q * q;
                *acc += p.grad_w() * ((V::Real::one() + r * q2 * q2) * m[p.b] / rho[p.b]);
            },
            |sum| sum * scale,
        );
        dv.par_iter_mut().with_min_len(4096).for_each(|d| {
            let len = d.length();
            if len > cap {
                *d *= cap / len;
            }
        });
    }
}
