//! The Wendland C2, C4 and C6 kernels, normalised as in Dehnen & Aly 2012.

use crate::{Kernel, Real};
use std::f64::consts::PI;

// Dehnen & Aly 2012 (MNRAS 425, 1068), Table 1, write ψ(r) with the support radius H and
// r = |x|/H; we use H = 2h and q = r/h, so their r is q/2 and σ_d = C_d / 2^d.

/// Wendland C2 (Wendland 1995, Adv. Comput. Math. 4, 389), normalised as in Dehnen & Aly 2012
/// (MNRAS 425, 1068), Table 1.
///
/// **h convention: support radius 2h** (`κ = 2`), `q = r/h`, `t = max(1 − q/2, 0)`:
/// `f(q) = t⁴ (1 + 2q)` in 2D/3D, `t³ (1 + 3q/2)` in 1D.
/// `σ_1 = 5/8`, `σ_2 = 7/(4π)`, `σ_3 = 21/(16π)` (Dehnen & Aly's `C = 5/4, 7/π, 21/(2π)` for
/// support `H = 2h`; the same values as PySPH's `WendlandQuintic`).
/// Usual range `h/dx ∈ [1.2, 2.0]` (DualSPHysics' default kernel).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WendlandC2;

/// Wendland C4, normalised as in Dehnen & Aly 2012, Table 1.
///
/// **h convention: support radius 2h**, `t = max(1 − q/2, 0)`:
/// `f(q) = t⁶ (1 + 3q + 35/12 q²)` in 2D/3D, `t⁵ (1 + 5q/2 + 2q²)` in 1D.
/// `σ_1 = 3/4`, `σ_2 = 9/(4π)`, `σ_3 = 495/(256π)` (Dehnen & Aly's `C = 3/2, 9/π, 495/(32π)`).
/// Usual range `h/dx ∈ [1.3, 2.5]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WendlandC4;

/// Wendland C6, normalised as in Dehnen & Aly 2012, Table 1.
///
/// **h convention: support radius 2h**, `t = max(1 − q/2, 0)`:
/// `f(q) = t⁸ (1 + 4q + 25/4 q² + 4q³)` in 2D/3D, `t⁷ (1 + 7q/2 + 19/4 q² + 21/8 q³)` in 1D.
/// `σ_1 = 55/64`, `σ_2 = 39/(14π)`, `σ_3 = 1365/(512π)` (Dehnen & Aly's
/// `C = 55/32, 78/(7π), 1365/(64π)`). Usual range `h/dx ∈ [1.5, 3.0]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WendlandC6;

#[inline(always)]
fn t<R: Real>(q: R) -> R {
    (R::one() - R::of(0.5) * q).max(R::zero())
}

impl Kernel for WendlandC2 {
    fn name(&self) -> &'static str {
        "wendland_c2"
    }
    #[inline(always)]
    fn kappa(&self) -> f64 {
        2.0
    }
    #[inline(always)]
    fn sigma(&self, dim: usize) -> f64 {
        match dim {
            1 => 5.0 / 8.0,
            2 => 7.0 / (4.0 * PI),
            _ => 21.0 / (16.0 * PI),
        }
    }
    #[inline(always)]
    fn f<R: Real>(&self, q: R, dim: usize) -> R {
        let t = t(q);
        let t2 = t * t;
        if dim == 1 { t2 * t * (R::one() + R::of(1.5) * q) } else { t2 * t2 * (R::one() + R::of(2.0) * q) }
    }
    #[inline(always)]
    fn df<R: Real>(&self, q: R, dim: usize) -> R {
        q * self.df_over_q(q, dim)
    }
    #[inline(always)]
    fn df_over_q<R: Real>(&self, q: R, dim: usize) -> R {
        let t = t(q);
        if dim == 1 { R::of(-3.0) * t * t } else { R::of(-5.0) * t * t * t }
    }
}

impl Kernel for WendlandC4 {
    fn name(&self) -> &'static str {
        "wendland_c4"
    }
    #[inline(always)]
    fn kappa(&self) -> f64 {
        2.0
    }
    #[inline(always)]
    fn sigma(&self, dim: usize) -> f64 {
        match dim {
            1 => 3.0 / 4.0,
            2 => 9.0 / (4.0 * PI),
            _ => 495.0 / (256.0 * PI),
        }
    }
    #[inline(always)]
    fn f<R: Real>(&self, q: R, dim: usize) -> R {
        let t = t(q);
        let t2 = t * t;
        if dim == 1 {
            t2 * t2 * t * (R::one() + q * (R::of(2.5) + R::of(2.0) * q))
        } else {
            t2 * t2 * t2 * (R::one() + q * (R::of(3.0) + R::of(35.0 / 12.0) * q))
        }
    }
    #[inline(always)]
    fn df<R: Real>(&self, q: R, dim: usize) -> R {
        q * self.df_over_q(q, dim)
    }
    #[inline(always)]
    fn df_over_q<R: Real>(&self, q: R, dim: usize) -> R {
        let t = t(q);
        let t2 = t * t;
        if dim == 1 {
            R::of(-3.5) * (R::one() + R::of(2.0) * q) * t2 * t2
        } else {
            R::of(-14.0 / 3.0) * (R::one() + R::of(2.5) * q) * t2 * t2 * t
        }
    }
}

impl Kernel for WendlandC6 {
    fn name(&self) -> &'static str {
        "wendland_c6"
    }
    #[inline(always)]
    fn kappa(&self) -> f64 {
        2.0
    }
    #[inline(always)]
    fn sigma(&self, dim: usize) -> f64 {
        match dim {
            1 => 55.0 / 64.0,
            2 => 39.0 / (14.0 * PI),
            _ => 1365.0 / (512.0 * PI),
        }
    }
    #[inline(always)]
    fn f<R: Real>(&self, q: R, dim: usize) -> R {
        let t = t(q);
        let t2 = t * t;
        let t4 = t2 * t2;
        if dim == 1 {
            let p = R::one() + q * (R::of(3.5) + q * (R::of(4.75) + R::of(2.625) * q));
            t4 * t2 * t * p
        } else {
            let p = R::one() + q * (R::of(4.0) + q * (R::of(6.25) + R::of(4.0) * q));
            t4 * t4 * p
        }
    }
    #[inline(always)]
    fn df<R: Real>(&self, q: R, dim: usize) -> R {
        q * self.df_over_q(q, dim)
    }
    #[inline(always)]
    fn df_over_q<R: Real>(&self, q: R, dim: usize) -> R {
        let t = t(q);
        let t2 = t * t;
        let t4 = t2 * t2;
        if dim == 1 {
            let p = R::one() + q * (R::of(3.0) + R::of(35.0 / 12.0) * q);
            R::of(-4.5) * p * t4 * t2
        } else {
            let p = R::one() + q * (R::of(3.5) + R::of(4.0) * q);
            R::of(-5.5) * p * t4 * t2 * t
        }
    }
}
