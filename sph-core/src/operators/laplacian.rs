use super::Selection;
use crate::Neighborhood;
use sph_kernels::prelude::*;

/// The Laplacian of Brookshaw 1985 (Proc. ASA 6, 207) in the form of Morris, Fox & Zhu 1997
/// (J. Comput. Phys. 136, 214, eq. 10):
///
/// `(∇²A)_a = Σ_b (m_b/ρ_b) (A_a − A_b) · 2 r_ab·∇_a W_ab / (r_ab² + η²)`, `η = eta_over_h · h`,
///
/// which uses only the first derivative of the kernel (robust to particle disorder, unlike
/// the second derivative) and is exact for quadratic fields in the continuum limit.
/// Works for scalar and vector fields.
///
/// `η` only keeps coincident particles finite, but it biases every pair weight by
/// `r²/(r² + η²)`: Morris et al.'s `η = 0.1h` costs about `(η/dx)²` ≈ 2% at `h/dx = 1.5`
/// whatever the resolution, a floor on convergence (measured in
/// `tests/tests/it/operators.rs`). `η = 0.01h` moves that floor to ~2e-4.
pub fn laplacian_morris<V: SphVector, K: Kernel, T: SphVector<Real = V::Real>>(
    nh: &Neighborhood<'_, V, K>,
    sel: &Selection,
    m: &[V::Real],
    rho: &[V::Real],
    field: &[T],
    eta_over_h: f64,
    out: &mut [T],
) {
    let h = nh.kernel().h();
    let eta2 = V::Real::of(eta_over_h * eta_over_h) * h * h;
    let two = V::Real::of(2.0);
    nh.for_each_pair(
        sel.targets.clone(),
        sel.sources,
        out,
        |_| T::ZERO,
        |acc, p| {
            let f = two * p.r_ab.dot(p.grad_w()) / (p.r * p.r + eta2) * (m[p.b] / rho[p.b]);
            *acc += (field[p.a] - field[p.b]) * f;
        },
    );
}
