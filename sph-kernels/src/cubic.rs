//! The cubic B-spline (M4) kernel of Monaghan & Lattanzio 1985 / Monaghan 1992.

use crate::{Kernel, Real};
use std::f64::consts::PI;

/// The cubic B-spline (M4) kernel, Monaghan & Lattanzio 1985 (A&A 149, 135), reviewed in
/// Monaghan 1992 (Annu. Rev. Astron. Astrophys. 30, 543), eq. (2.6).
///
/// **h convention: support radius 2h** (`κ = 2`), `q = r/h`:
///
/// `f(q) = 1 − 3/2 q² + 3/4 q³` for `0 ≤ q < 1`, `1/4 (2 − q)³` for `1 ≤ q < 2`, 0 beyond,
///
/// written branch-free as `f = ¼ max(2−q, 0)³ − max(1−q, 0)³`.
/// Normalisation `σ_1 = 2/3`, `σ_2 = 10/(7π)`, `σ_3 = 1/π`.
/// Usual range `h/dx ∈ [1.0, 2.0]` (DualSPHysics and PySPH default to about 1.2–1.3).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CubicSpline;

impl Kernel for CubicSpline {
    fn name(&self) -> &'static str {
        "cubic_spline"
    }
    #[inline(always)]
    fn kappa(&self) -> f64 {
        2.0
    }
    #[inline(always)]
    fn sigma(&self, dim: usize) -> f64 {
        match dim {
            1 => 2.0 / 3.0,
            2 => 10.0 / (7.0 * PI),
            _ => 1.0 / PI,
        }
    }
    #[inline(always)]
    fn f<R: Real>(&self, q: R, _dim: usize) -> R {
        let t2 = (R::of(2.0) - q).max(R::zero());
        let t1 = (R::one() - q).max(R::zero());
        R::of(0.25) * t2 * t2 * t2 - t1 * t1 * t1
    }
    #[inline(always)]
    fn df<R: Real>(&self, q: R, _dim: usize) -> R {
        let t2 = (R::of(2.0) - q).max(R::zero());
        let t1 = (R::one() - q).max(R::zero());
        R::of(3.0) * t1 * t1 - R::of(0.75) * t2 * t2
    }
}
