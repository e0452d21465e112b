//! The truncated Gaussian kernel (Gingold & Monaghan 1977), renormalised on its support.

use crate::{Kernel, Real};
use std::f64::consts::PI;

/// The Gaussian kernel of Gingold & Monaghan 1977 (MNRAS 181, 375), truncated at `q = κ`
/// (Liu & Liu 2003, *Smoothed Particle Hydrodynamics*, §3.4) and renormalised so that the
/// truncated kernel still integrates to exactly one.
///
/// **h convention: support radius κh** (`κ = cutoff`, default 3), `q = r/h`:
/// `f(q) = exp(−q²)` for `q < κ`, 0 beyond.
/// `σ_d = 1 / (π^(d/2) m_d(κ))`, where `m_d` is the mass of the untruncated Gaussian inside
/// `q < κ`: `m_1 = erf κ`, `m_2 = 1 − e^(−κ²)`, `m_3 = erf κ − 2κ/√π e^(−κ²)`.
/// At `κ = 3` the jump of `W` at the cut is `e^(−9) ≈ 1.2e-4` of its peak.
/// Usual range `h/dx ∈ [1.0, 1.5]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gaussian {
    /// The truncation radius `κ` in units of `h` (≥ 2; 3 is the usual choice).
    pub cutoff: f64,
    sigma: [f64; 3],
}

impl Gaussian {
    /// A Gaussian truncated at `q = cutoff`. `cutoff` must be finite and at least 2 (below
    /// that the truncation removes more than 2% of the mass in 3D); the constructor clamps it
    /// into `[2, 10]`, so [`crate::KernelKind`] validates it before calling.
    pub fn new(cutoff: f64) -> Self {
        let k = if cutoff.is_finite() { cutoff.clamp(2.0, 10.0) } else { 3.0 };
        let e = (-k * k).exp();
        let erf = libm::erf(k);
        let m = [erf, 1.0 - e, erf - 2.0 * k / PI.sqrt() * e];
        let sigma = [1.0 / (PI.sqrt() * m[0]), 1.0 / (PI * m[1]), 1.0 / (PI.powf(1.5) * m[2])];
        Self { cutoff: k, sigma }
    }
}

impl Default for Gaussian {
    fn default() -> Self {
        Self::new(3.0)
    }
}

impl Kernel for Gaussian {
    fn name(&self) -> &'static str {
        "gaussian"
    }
    #[inline(always)]
    fn kappa(&self) -> f64 {
        self.cutoff
    }
    #[inline(always)]
    fn sigma(&self, dim: usize) -> f64 {
        self.sigma[dim.clamp(1, 3) - 1]
    }
    #[inline(always)]
    fn f<R: Real>(&self, q: R, _dim: usize) -> R {
        if q < R::of(self.cutoff) { (-q * q).exp() } else { R::zero() }
    }
    #[inline(always)]
    fn df<R: Real>(&self, q: R, dim: usize) -> R {
        q * self.df_over_q(q, dim)
    }
    #[inline(always)]
    fn df_over_q<R: Real>(&self, q: R, _dim: usize) -> R {
        if q < R::of(self.cutoff) { R::of(-2.0) * (-q * q).exp() } else { R::zero() }
    }
}
