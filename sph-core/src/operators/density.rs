use super::Selection;
use crate::Neighborhood;
use sph_kernels::prelude::*;

/// Density by summation (Monaghan 1992, eq. 2.7): `ρ_a = Σ_b m_b W_ab` (self term included).
pub fn density_summation<V: SphVector, K: Kernel>(
    nh: &Neighborhood<'_, V, K>,
    sel: &Selection,
    m: &[V::Real],
    out: &mut [V::Real],
) {
    nh.for_each_pair(sel.targets.clone(), sel.sources, out, |_| V::Real::zero(), |acc, p| *acc += m[p.b] * p.w());
}

/// The density rate by the continuity equation (Monaghan 1992, eq. 3.1):
///
/// `dρ_a/dt = Σ_b m_b (v_a − v_b) · ∇_a W_ab`,
///
/// Galilean invariant and zero for uniform motion.
pub fn continuity_rate<V: SphVector, K: Kernel>(
    nh: &Neighborhood<'_, V, K>,
    sel: &Selection,
    m: &[V::Real],
    v: &[V],
    out: &mut [V::Real],
) {
    nh.for_each_pair(
        sel.targets.clone(),
        sel.sources,
        out,
        |_| V::Real::zero(),
        |acc, p| {
            *acc += m[p.b] * (v[p.a] - v[p.b]).dot(p.grad_w());
        },
    );
}
