use super::Selection;
use crate::Neighborhood;
use sph_kernels::prelude::*;

/// The kernel-gradient correction matrices of Bonet & Lok 1999 (Comput. Methods Appl. Mech.
/// Engrg. 180, 97, eq. 31):
///
/// `L_a = ( Σ_b (m_b/ρ_b) ∇_a W_ab ⊗ (r_b − r_a) )⁻¹`,
///
/// so that the corrected difference gradient reproduces linear fields exactly. Where the
/// moment matrix is singular or nearly so (`|det| ≤ 1e-3`, e.g. an isolated particle), `L_a`
/// is the identity (no correction).
pub fn correction_matrices<V: SphVector, K: Kernel>(
    nh: &Neighborhood<'_, V, K>,
    sel: &Selection,
    m: &[V::Real],
    rho: &[V::Real],
    out: &mut [V::Tensor],
) {
    nh.for_each_pair(
        sel.targets.clone(),
        sel.sources,
        out,
        |_| V::tensor_zero(),
        |acc, p| {
            *acc += (p.grad_w() * (m[p.b] / rho[p.b])).outer(-p.r_ab);
        },
    );
    let min_det = V::Real::of(1e-3);
    for t in out.iter_mut() {
        *t = V::try_inverse(*t, min_det).unwrap_or_else(V::tensor_identity);
    }
}
