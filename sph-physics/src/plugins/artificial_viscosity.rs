use crate::plugins::WALL_VELOCITY;
use crate::{Plugin, Stage, StepContext};
use sph_core::{FieldError, Particles, Sources, VectorField};
use sph_kernels::prelude::*;

/// Monaghan's artificial viscosity (Monaghan 1992, eq. 4.1; Monaghan & Gingold 1983):
///
/// `dv_a/dt += −Σ_b m_b Π_ab ∇_a W_ab`, `Π_ab = (−α c0 μ_ab + β μ_ab²)/ρ̄_ab` if
/// `v_ab·r_ab < 0` (approaching), else 0, with `μ_ab = h v_ab·r_ab/(r_ab² + 0.01h²)` and
/// `ρ̄_ab = (ρ_a + ρ_b)/2`.
///
/// Wall neighbours enter with their no-slip velocity when an [`crate::plugins::AdamiWall`]
/// provides one (the `wall_velocity` field), else with their own velocity.
#[derive(Clone, Copy, Debug)]
pub struct ArtificialViscosity {
    /// `α` (0.01–0.1 for water; DualSPHysics' dam break uses 0.01).
    pub alpha: f64,
    /// `β` (usually 0 for liquids).
    pub beta: f64,
    wall_v: Option<VectorField>,
}

impl ArtificialViscosity {
    /// With coefficients `α`, `β`.
    pub fn new(alpha: f64, beta: f64) -> Self {
        Self { alpha, beta, wall_v: None }
    }
}

impl<V: SphVector, K: Kernel> Plugin<V, K> for ArtificialViscosity {
    fn name(&self) -> &'static str {
        "artificial_viscosity"
    }
    fn stage(&self) -> Stage {
        Stage::Forces
    }
    fn init(&mut self, particles: &mut Particles<V>) -> Result<(), FieldError> {
        self.wall_v = particles.vector_handle(WALL_VELOCITY).ok();
        Ok(())
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        let f = particles.fields_mut();
        let n = f.n_fluid;
        let (m, rho, v) = (&*f.m, &*f.rho, &*f.v);
        let wall_v: &[V] = match self.wall_v {
            Some(h) => f.extra.vector(h),
            None => v,
        };
        let h = ctx.h();
        let eta2 = V::Real::of(0.01) * h * h;
        let (alpha_c, beta) = (V::Real::of(self.alpha * ctx.material.c0), V::Real::of(self.beta));
        let half = V::Real::of(0.5);
        let nh = ctx.neighborhood(f.x, n);
        nh.accumulate_pairs(0..n, Sources::All, &mut f.a[..n], |acc, p| {
            let vb = if p.b < n { v[p.b] } else { wall_v[p.b] };
            let vr = (v[p.a] - vb).dot(p.r_ab);
            if vr < V::Real::zero() {
                let mu = h * vr / (p.r * p.r + eta2);
                let pi = (-alpha_c * mu + beta * mu * mu) / (half * (rho[p.a] + rho[p.b]));
                *acc -= p.grad_w() * (m[p.b] * pi);
            }
        });
    }
}
