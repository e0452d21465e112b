use super::Selection;
use crate::Neighborhood;
use sph_kernels::prelude::*;

/// The difference divergence of a vector field (Monaghan 1992, eq. 2.9 applied to `∇·A`):
///
/// `(∇·A)_a = Σ_b (m_b/ρ_b) (A_b − A_a) · ∇_a W_ab`,
///
/// zero for a constant field on any distribution.
pub fn divergence_difference<V: SphVector, K: Kernel>(
    nh: &Neighborhood<'_, V, K>,
    sel: &Selection,
    m: &[V::Real],
    rho: &[V::Real],
    field: &[V],
    out: &mut [V::Real],
) {
    nh.for_each_pair(
        sel.targets.clone(),
        sel.sources,
        out,
        |_| V::Real::zero(),
        |acc, p| {
            *acc += (field[p.b] - field[p.a]).dot(p.grad_w()) * (m[p.b] / rho[p.b]);
        },
    );
}
