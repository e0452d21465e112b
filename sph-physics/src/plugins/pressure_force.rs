use crate::fused::{PairFields, PairGeometry};
use crate::{AccelerationTerm, SweepFields};
use sph_core::Pair;
use sph_kernels::prelude::*;

/// The symmetric, momentum-conserving pressure force (Monaghan 1992, eq. 3.3):
///
/// `dv_a/dt += −Σ_b m_b (p_a/ρ_a² + p_b/ρ_b²) ∇_a W_ab`,
///
/// over fluid and wall neighbours (walls carry the pressure of their boundary condition).
/// An [`AccelerationTerm`]: run alone as `Sweep::new(PressureForce, …)` or fused with other
/// terms in one neighbour sweep.
#[derive(Clone, Copy, Debug, Default)]
pub struct PressureForce;

impl<V: SphVector, K: Kernel> AccelerationTerm<V, K> for PressureForce {
    fn name(&self) -> &'static str {
        "pressure_force"
    }
    /// `p_a/ρ_a²` and `p_b/ρ_b²` from [`SweepFields::p_over_rho2`], divided once per
    /// particle.
    #[inline(always)]
    fn term(&self, s: &SweepFields<'_, V>, pair: &Pair<'_, V, K>) -> V {
        let p_over_rho2 = s.p_over_rho2;
        debug_assert_eq!(p_over_rho2.len(), s.p.len(), "SweepFields::p_over_rho2 unfilled (fill_p_over_rho2)");
        pair.grad_w() * (-s.m[pair.b] * (p_over_rho2[pair.a] + p_over_rho2[pair.b]))
    }
    fn reads_p_over_rho2(&self) -> bool {
        true
    }
    fn has_lane_form(&self) -> bool {
        true
    }
    #[inline(always)]
    fn lane_term(&self, _: &SweepFields<'_, V>, fa: &PairFields<V>, fb: &PairFields<V>, g: &PairGeometry<V>) -> V {
        g.grad_w * (-fb.m * (fa.p_over_rho2 + fb.p_over_rho2))
    }
}
