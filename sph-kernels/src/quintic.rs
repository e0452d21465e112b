//! The quintic spline (M6) kernel as used by Morris, Fox & Zhu 1997.

use crate::{Kernel, Real};
use std::f64::consts::PI;

/// The quintic B-spline (M6) kernel of Schoenberg, used for low-Reynolds-number SPH by
/// Morris, Fox & Zhu 1997 (J. Comput. Phys. 136, 214), eq. (8).
///
/// **h convention: support radius 3h** (`κ = 3`), `q = r/h`:
///
/// `f(q) = (3−q)⁵₊ − 6 (2−q)⁵₊ + 15 (1−q)⁵₊`, with `(x)₊ = max(x, 0)`,
///
/// so `f(0) = 66`; for `q < 1` the expanded form `66 − 60q² + 30q⁴ − 10q⁵` is used. Normalisation `σ_1 = 1/120`, `σ_2 = 7/(478π)`, `σ_3 = 1/(120π)` (Morris
/// et al. 1997 give the 2D value; all three follow from `∫ f dV = 1/σ_d`, which the tests
/// check). Usual range `h/dx ∈ [1.0, 1.5]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct QuinticSpline;

impl Kernel for QuinticSpline {
    fn name(&self) -> &'static str {
        "quintic_spline"
    }
    #[inline(always)]
    fn kappa(&self) -> f64 {
        3.0
    }
    #[inline(always)]
    fn sigma(&self, dim: usize) -> f64 {
        match dim {
            1 => 1.0 / 120.0,
            2 => 7.0 / (478.0 * PI),
            _ => 1.0 / (120.0 * PI),
        }
    }
    #[inline(always)]
    fn f<R: Real>(&self, q: R, _dim: usize) -> R {
        if q < R::one() {
            // the expanded inner piece: the three-term form loses ~10 ulps to cancellation in f32
            let q2 = q * q;
            R::of(66.0) + q2 * (R::of(-60.0) + q2 * (R::of(30.0) - R::of(10.0) * q))
        } else {
            let t3 = (R::of(3.0) - q).max(R::zero());
            let t2 = (R::of(2.0) - q).max(R::zero());
            let p5 = |t: R| {
                let t2 = t * t;
                t2 * t2 * t
            };
            p5(t3) - R::of(6.0) * p5(t2)
        }
    }
    #[inline(always)]
    fn df<R: Real>(&self, q: R, _dim: usize) -> R {
        if q < R::one() {
            let q2 = q * q;
            q * (R::of(-120.0) + q2 * (R::of(120.0) - R::of(50.0) * q))
        } else {
            let t3 = (R::of(3.0) - q).max(R::zero());
            let t2 = (R::of(2.0) - q).max(R::zero());
            let p4 = |t: R| {
                let t2 = t * t;
                t2 * t2
            };
            R::of(-5.0) * (p4(t3) - R::of(6.0) * p4(t2))
        }
    }
}
