//! Kernel moments on a regular lattice: the Shepard sum and the gradient sum.

use crate::Kernel;

/// The discrete kernel moments at a node of a regular lattice of spacing `dx` (volume
/// `V_b = dx^d` per node):
///
/// `shepard_error = Σ_b V_b W_ab − 1` and `gradient_sum = |Σ_b V_b ∇_a W_ab|`,
///
/// which are the errors of the SPH interpolant of a constant and of its gradient (Quinlan,
/// Basa & Lastiwka 2006, Int. J. Numer. Meth. Eng. 66, 2064). On an exact lattice the
/// gradient sum vanishes by symmetry up to round-off; the Shepard error depends only on
/// `h/dx`, not on `h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatticeMoments {
    /// `Σ_b V_b W_ab − 1`.
    pub shepard_error: f64,
    /// `|Σ_b V_b ∇_a W_ab|` in units of `1/dx`.
    pub gradient_sum: f64,
    /// The number of lattice nodes inside the support (including `a`).
    pub neighbors: usize,
}

/// Computes [`LatticeMoments`] in f64 for `kernel` at `h/dx = h_over_dx` in `dim` = 1, 2 or 3
/// dimensions (lattice spacing 1, evaluation at the node at the origin).
///
/// ```
/// use sph_kernels::{lattice_moments, WendlandC2};
/// let m = lattice_moments(WendlandC2, 1.5, 2);
/// assert!(m.shepard_error.abs() < 0.01);
/// assert!(m.gradient_sum < 1e-12);
/// ```
pub fn lattice_moments<K: Kernel>(kernel: K, h_over_dx: f64, dim: usize) -> LatticeMoments {
    let h = h_over_dx;
    let support = kernel.kappa() * h;
    let n = support.ceil() as i64;
    let sigma = kernel.sigma(dim);
    let w_fac = sigma / h.powi(dim as i32);
    let dw_fac = sigma / h.powi(dim as i32 + 1);
    let span = |d: usize| if d < dim { -n..=n } else { 0..=0 };
    let (mut sum_w, mut grad, mut count) = (0.0f64, [0.0f64; 3], 0usize);
    for i in span(0) {
        for j in span(1) {
            for k in span(2) {
                // r_ab = r_a − r_b with r_a at the origin
                let r_ab = [-(i as f64), -(j as f64), -(k as f64)];
                let r = (r_ab[0] * r_ab[0] + r_ab[1] * r_ab[1] + r_ab[2] * r_ab[2]).sqrt();
                if r >= support {
                    continue;
                }
                count += 1;
                sum_w += w_fac * kernel.f(r / h, dim);
                if r > 0.0 {
                    let g = dw_fac * kernel.df(r / h, dim) / r;
                    for (gc, rc) in grad.iter_mut().zip(r_ab) {
                        *gc += g * rc;
                    }
                }
            }
        }
    }
    LatticeMoments {
        shepard_error: sum_w - 1.0,
        gradient_sum: (grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]).sqrt(),
        neighbors: count,
    }
}
