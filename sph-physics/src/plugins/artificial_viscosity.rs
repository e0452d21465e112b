use crate::{AccelerationTerm, SweepFields};
use sph_core::Pair;
use sph_kernels::prelude::*;

/// Monaghan's artificial viscosity (Monaghan 1992, eq. 4.1; Monaghan & Gingold 1983):
///
/// `dv_a/dt += −Σ_b m_b Π_ab ∇_a W_ab`, `Π_ab = (−α c0 μ_ab + β μ_ab²)/ρ̄_ab` if
/// `v_ab·r_ab < 0` (approaching), else 0, with `μ_ab = h v_ab·r_ab/(r_ab² + 0.01h²)` and
/// `ρ̄_ab = (ρ_a + ρ_b)/2`.
///
/// Wall neighbours enter with their no-slip velocity when an [`crate::plugins::AdamiWall`]
/// provides one (the `wall_velocity` field), else with their own velocity. An
/// [`AccelerationTerm`], so it can share the pressure force's sweep.
#[derive(Clone, Copy, Debug)]
pub struct ArtificialViscosity {
    /// `α` (0.01–0.1 for water; DualSPHysics' dam break uses 0.01).
    pub alpha: f64,
    /// `β` (usually 0 for liquids).
    pub beta: f64,
}

impl ArtificialViscosity {
    /// With coefficients `α`, `β`.
    pub fn new(alpha: f64, beta: f64) -> Self {
        Self { alpha, beta }
    }
}

impl<V: SphVector, K: Kernel> AccelerationTerm<V, K> for ArtificialViscosity {
    fn name(&self) -> &'static str {
        "artificial_viscosity"
    }
    #[inline(always)]
    fn term(&self, s: &SweepFields<'_, V>, p: &Pair<'_, V, K>) -> V {
        let vb = if p.b < s.n_fluid { s.v[p.b] } else { s.wall_v[p.b] };
        let vr = (s.v[p.a] - vb).dot(p.r_ab);
        if vr < V::Real::zero() {
            let eta2 = V::Real::of(0.01) * s.h * s.h;
            let mu = s.h * vr / (p.r * p.r + eta2);
            let pi = (-V::Real::of(self.alpha) * s.c0 * mu + V::Real::of(self.beta) * mu * mu)
                / (V::Real::of(0.5) * (s.rho[p.a] + s.rho[p.b]));
            p.grad_w() * (-s.m[p.b] * pi)
        } else {
            V::ZERO
        }
    }
}
