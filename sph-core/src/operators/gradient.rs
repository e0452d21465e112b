use super::Selection;
use crate::Neighborhood;
use sph_kernels::prelude::*;

/// The plain SPH gradient (Gingold & Monaghan 1977; Monaghan 1992, eq. 2.5):
///
/// `∇A_a = Σ_b (m_b/ρ_b) A_b ∇_a W_ab`.
///
/// Not zero for a constant field unless the distribution is symmetric.
pub fn gradient_plain<V: SphVector, K: Kernel>(
    nh: &Neighborhood<'_, V, K>,
    sel: &Selection,
    m: &[V::Real],
    rho: &[V::Real],
    field: &[V::Real],
    out: &mut [V],
) {
    nh.for_each_pair(
        sel.targets.clone(),
        sel.sources,
        out,
        |_| V::ZERO,
        |acc, p| {
            *acc += p.grad_w() * (m[p.b] / rho[p.b] * field[p.b]);
        },
    );
}

/// The difference gradient (Monaghan 1992, eq. 2.9 with the volume form of Randles & Libersky
/// 1996):
///
/// `∇A_a = Σ_b (m_b/ρ_b) (A_b − A_a) ∇_a W_ab`,
///
/// exact (zero) for constants on any distribution; exact for linear fields only where
/// `Σ_b V_b ∇W_ab ⊗ (r_b − r_a) = I` — see [`gradient_corrected`].
pub fn gradient_difference<V: SphVector, K: Kernel>(
    nh: &Neighborhood<'_, V, K>,
    sel: &Selection,
    m: &[V::Real],
    rho: &[V::Real],
    field: &[V::Real],
    out: &mut [V],
) {
    nh.for_each_pair(
        sel.targets.clone(),
        sel.sources,
        out,
        |_| V::ZERO,
        |acc, p| {
            *acc += p.grad_w() * (m[p.b] / rho[p.b] * (field[p.b] - field[p.a]));
        },
    );
}

/// The symmetric gradient (Monaghan 1992, eq. 3.3, the momentum-conserving pressure gradient):
///
/// `∇A_a = ρ_a Σ_b m_b (A_a/ρ_a² + A_b/ρ_b²) ∇_a W_ab`.
///
/// With `A = p`, `Σ_a m_a (∇p/ρ)_a = 0` exactly (the pair terms are antisymmetric), which
/// conserves linear momentum; not consistent for constants.
pub fn gradient_symmetric<V: SphVector, K: Kernel>(
    nh: &Neighborhood<'_, V, K>,
    sel: &Selection,
    m: &[V::Real],
    rho: &[V::Real],
    field: &[V::Real],
    out: &mut [V],
) {
    nh.for_each_pair(
        sel.targets.clone(),
        sel.sources,
        out,
        |_| V::ZERO,
        |acc, p| {
            let (ra, rb) = (rho[p.a], rho[p.b]);
            *acc += p.grad_w() * (m[p.b] * (field[p.a] / (ra * ra) + field[p.b] / (rb * rb)));
        },
    );
    for (o, a) in out.iter_mut().zip(sel.targets.clone()) {
        *o *= rho[a];
    }
}

/// The corrected difference gradient (Bonet & Lok 1999, eq. 31; Randles & Libersky 1996):
///
/// `∇A_a = L_a Σ_b (m_b/ρ_b) (A_b − A_a) ∇_a W_ab`, `L_a` from [`super::correction_matrices`],
///
/// exact for linear fields on any distribution where `L_a` exists (including near a free
/// surface).
pub fn gradient_corrected<V: SphVector, K: Kernel>(
    nh: &Neighborhood<'_, V, K>,
    sel: &Selection,
    m: &[V::Real],
    rho: &[V::Real],
    field: &[V::Real],
    correction: &[V::Tensor],
    out: &mut [V],
) {
    assert_eq!(correction.len(), out.len(), "one correction tensor per target");
    gradient_difference(nh, sel, m, rho, field, out);
    for (o, l) in out.iter_mut().zip(correction) {
        *o = V::apply(*l, *o);
    }
}
