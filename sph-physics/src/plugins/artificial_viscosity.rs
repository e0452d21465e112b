use crate::fused::{PairFields, PairGeometry};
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
    /// With `v_ab·r_ab` taken as `min(v_ab·r_ab, 0)` in place of the test (`Π_ab = 0` for a
    /// receding pair either way, and `−m_b·0·∇W` adds nothing): no branch, which mispredicts
    /// for about half the pairs of a flow.
    #[inline(always)]
    fn term(&self, s: &SweepFields<'_, V>, p: &Pair<'_, V, K>) -> V {
        let vr = Self::v_dot_r(s, p.a, p.b, p.r_ab).min(V::Real::zero());
        p.grad_w() * (-s.m[p.b] * self.pi(s, s.rho[p.a], s.rho[p.b], vr, p.inv_r2_eta2()))
    }
    fn has_gradient_form(&self) -> bool {
        true
    }
    /// As [`AccelerationTerm::term`], from the streamed table.
    #[inline(always)]
    fn gradient_term(&self, s: &SweepFields<'_, V>, a: usize, b: usize, r_ab: V, m_grad_w: V) -> V {
        let vr = Self::v_dot_r(s, a, b, r_ab).min(V::Real::zero());
        m_grad_w * -self.pi(s, s.rho[a], s.rho[b], vr, sph_core::inv_r2_eta2(r_ab.length_squared(), s.h))
    }
    fn has_lane_form(&self) -> bool {
        true
    }
    /// As [`AccelerationTerm::term`], from the gathered fields.
    #[inline(always)]
    fn lane_term(&self, s: &SweepFields<'_, V>, fa: &PairFields<V>, fb: &PairFields<V>, g: &PairGeometry<V>) -> V {
        let vr = (fa.v - fb.v_visc).dot(g.r_ab).min(V::Real::zero());
        g.grad_w * (-fb.m * self.pi(s, fa.rho, fb.rho, vr, g.inv_r2_eta2))
    }
}

impl ArtificialViscosity {
    /// `v_ab·r_ab`, the wall neighbours with the velocity they present to viscosity.
    #[inline(always)]
    fn v_dot_r<V: SphVector>(s: &SweepFields<'_, V>, a: usize, b: usize, r_ab: V) -> V::Real {
        let vb = if b < s.n_fluid { s.v[b] } else { s.wall_v[b] };
        (s.v[a] - vb).dot(r_ab)
    }
    /// `Π_ab` from the densities `ρ_a`, `ρ_b`, `vr = v_ab·r_ab ≤ 0` and `inv_d = 1/(|r_ab|² + η²)`
    /// ([`sph_core::inv_r2_eta2`]).
    #[inline(always)]
    fn pi<V: SphVector>(
        &self,
        s: &SweepFields<'_, V>,
        rho_a: V::Real,
        rho_b: V::Real,
        vr: V::Real,
        inv_d: V::Real,
    ) -> V::Real {
        let mu = s.h * vr * inv_d;
        (-V::Real::of(self.alpha) * s.c0 * mu + V::Real::of(self.beta) * mu * mu) / (V::Real::of(0.5) * (rho_a + rho_b))
    }
}
