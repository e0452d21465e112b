//! The [`Kernel`] trait: a dimensionless radial shape with its normalisation.

use crate::Real;

/// A smoothing kernel written in the usual dimensionless form
///
/// `W(r, h) = σ_d / h^d · f(q)`, `q = r / h`, with compact support `f(q) = 0` for `q ≥ κ`,
///
/// so that `∫ W dV = 1` in `d` dimensions, and
///
/// `dW/dr = σ_d / h^(d+1) · f'(q)`, `∇_a W_ab = dW/dr · r_ab / |r_ab|` (`r_ab = r_a − r_b`).
///
/// Implementors give the shape `f`, its derivative `f'`, the support factor `κ` and the
/// normalisation `σ_d`; [`crate::SmoothingKernel`] binds a kernel to a smoothing length `h`
/// and evaluates `W`, `dW/dr` and `∇W` cheaply. Downstream crates add their own kernels by
/// implementing this trait; everything generic over `K: Kernel` then accepts them.
///
/// `dim` is passed to `f` because some kernels (Wendland) use a different polynomial in 1D;
/// callers pass a compile-time constant (`V::DIM`), so the choice folds away.
///
/// ```
/// use sph_kernels::{Kernel, CubicSpline};
/// let k = CubicSpline;
/// assert_eq!(k.kappa(), 2.0);
/// assert_eq!(k.f(0.0f64, 3), 1.0);
/// assert!((k.sigma(3) - 1.0 / std::f64::consts::PI).abs() < 1e-15);
/// ```
pub trait Kernel: Copy + Send + Sync + std::fmt::Debug + 'static {
    /// A short name (`"cubic_spline"`, …) for logs and benchmark ids.
    fn name(&self) -> &'static str;
    /// The support radius in units of `h`: `W = 0` for `r ≥ κ h`.
    fn kappa(&self) -> f64;
    /// The normalisation `σ_d` of `W = σ_d / h^d f(q)` in `dim` = 1, 2 or 3 dimensions.
    fn sigma(&self, dim: usize) -> f64;
    /// The dimensionless shape `f(q)`, `q = r/h ≥ 0`; zero for `q ≥ κ`.
    fn f<R: Real>(&self, q: R, dim: usize) -> R;
    /// Its derivative `f'(q) = df/dq`; zero for `q ≥ κ`.
    fn df<R: Real>(&self, q: R, dim: usize) -> R;
    /// `f'(q) / q`, finite at `q = 0` (any finite value there: it multiplies `r_ab = 0`), for
    /// the gradient `∇_a W_ab = σ_d / h^(d+2) · (f'(q)/q) · r_ab` without a division by `r`.
    /// The default divides; kernels whose `f'` has a factor `q` (the Wendland functions, the
    /// Gaussian) give the quotient in closed form, which is cheaper and exact at `q = 0`.
    #[inline(always)]
    fn df_over_q<R: Real>(&self, q: R, dim: usize) -> R {
        if q > R::zero() { self.df(q, dim) / q } else { R::zero() }
    }
}
