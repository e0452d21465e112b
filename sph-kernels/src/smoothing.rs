//! [`SmoothingKernel`]: a kernel bound to a smoothing length `h`, for the hot loops.

use crate::{Kernel, Real, SphVector};

/// A [`Kernel`] bound to one smoothing length `h` in `V::DIM` dimensions, with its constant
/// factors precomputed, so that each evaluation is one shape polynomial and a multiply:
///
/// `W(r) = σ_d h^(−d) f(r/h)`, `dW/dr = σ_d h^(−d−1) f'(r/h)`,
/// `∇_a W_ab = dW/dr(|r_ab|) · r_ab / |r_ab| = σ_d h^(−d−2) (f'(q)/q) r_ab` with
/// `r_ab = r_a − r_b` (zero at `r_ab = 0`; [`Kernel::df_over_q`], no division by `r`).
///
/// Kernels are values that own `h` and their normalisation (no global state, unlike
/// SPlisHSPlasH's static kernel radius).
///
/// ```
/// use sph_kernels::{SmoothingKernel, CubicSpline};
/// use glam::DVec2;
/// let k = SmoothingKernel::<DVec2, _>::new(CubicSpline, 0.1);
/// assert!((k.support_radius() - 0.2).abs() < 1e-15);
/// assert_eq!(k.w(0.25), 0.0);                       // outside the support
/// assert_eq!(k.grad_w(DVec2::ZERO, 0.0), DVec2::ZERO); // never NaN at r = 0
/// let r_ab = DVec2::new(0.05, 0.0);
/// assert!(k.grad_w(r_ab, 0.05).x < 0.0);            // points from b towards a, W decreasing
/// ```
#[derive(Clone, Copy, Debug)]
pub struct SmoothingKernel<V: SphVector, K: Kernel> {
    kernel: K,
    h: V::Real,
    inv_h: V::Real,
    support: V::Real,
    w_factor: V::Real,
    dw_factor: V::Real,
    grad_factor: V::Real,
}

impl<V: SphVector, K: Kernel> SmoothingKernel<V, K> {
    /// Binds `kernel` to the smoothing length `h`.
    ///
    /// # Panics
    /// If `h` is not finite and positive: a scene is validated before a kernel is built, so
    /// this is a programming error, not a user error.
    pub fn new(kernel: K, h: V::Real) -> Self {
        let hf = h.as_f64();
        assert!(hf.is_finite() && hf > 0.0, "smoothing length h must be finite and > 0, got {hf}");
        let d = V::DIM as i32;
        let sigma = kernel.sigma(V::DIM);
        Self {
            kernel,
            h,
            inv_h: V::Real::of(1.0 / hf),
            support: V::Real::of(kernel.kappa() * hf),
            w_factor: V::Real::of(sigma / hf.powi(d)),
            dw_factor: V::Real::of(sigma / hf.powi(d + 1)),
            grad_factor: V::Real::of(sigma / hf.powi(d + 2)),
        }
    }
    /// The underlying kernel.
    #[inline(always)]
    pub fn kernel(&self) -> K {
        self.kernel
    }
    /// The smoothing length `h`.
    #[inline(always)]
    pub fn h(&self) -> V::Real {
        self.h
    }
    /// The support radius `κ h`: `W = 0` for `r ≥ κ h`.
    #[inline(always)]
    pub fn support_radius(&self) -> V::Real {
        self.support
    }
    /// `W(r, h)` for a distance `r ≥ 0`.
    #[inline(always)]
    pub fn w(&self, r: V::Real) -> V::Real {
        self.w_factor * self.kernel.f(r * self.inv_h, V::DIM)
    }
    /// `dW/dr (r, h)` for a distance `r ≥ 0` (≤ 0 for the kernels of this crate).
    #[inline(always)]
    pub fn dw_dr(&self, r: V::Real) -> V::Real {
        self.dw_factor * self.kernel.df(r * self.inv_h, V::DIM)
    }
    /// `∇_a W_ab = dW/dr · r_ab/|r_ab| = σ_d h^(−d−2) (f'(q)/q) r_ab` for `r_ab = r_a − r_b`
    /// and `r = |r_ab|`, `q = r/h`; zero at `r = 0`.
    #[inline(always)]
    pub fn grad_w(&self, r_ab: V, r: V::Real) -> V {
        r_ab * (self.grad_factor * self.kernel.df_over_q(r * self.inv_h, V::DIM))
    }
    /// `W_ab` and `∇_a W_ab` together (one shape evaluation of `q`).
    #[inline(always)]
    pub fn w_and_grad(&self, r_ab: V, r: V::Real) -> (V::Real, V) {
        (self.w(r), self.grad_w(r_ab, r))
    }
    /// The kernel summed over an infinite square (cubic) lattice of spacing `dx`, times the
    /// lattice volume: `S = dx^d Σ_j W(|x_j|)` over the lattice points `x_j` (the origin
    /// included). The summation density of a lattice's interior is `S m / dx^d`, so
    /// `m = ρ0 dx^d / S` gives a lattice at rest exactly `ρ0` (SPlisHSPlasH's 0.8 dx³ volume
    /// plays this part); `S → 1` as `h/dx` grows (the kernel integrates to one).
    ///
    /// ```
    /// use sph_kernels::{SmoothingKernel, WendlandC2};
    /// use glam::DVec2;
    /// let s = SmoothingKernel::<DVec2, _>::new(WendlandC2, 1.5 * 0.02).lattice_sum(0.02);
    /// assert!((s - 1.0).abs() < 0.01);
    /// ```
    pub fn lattice_sum(&self, dx: f64) -> f64 {
        let reach = (self.support_radius().as_f64() / dx).ceil() as i64;
        let range = |k: usize| if k < V::DIM { -reach..=reach } else { 0..=0 };
        let mut sum = 0.0;
        for i in range(0) {
            for j in range(1) {
                for k in range(2) {
                    let r = dx * ((i * i + j * j + k * k) as f64).sqrt();
                    sum += self.w(V::Real::of(r)).as_f64();
                }
            }
        }
        sum * dx.powi(V::DIM as i32)
    }

    /// The largest eigenvalue of the Jacobi-preconditioned pressure Poisson matrix of the
    /// implicit solvers (DFSPH, IISPH) on an infinite square (cubic) lattice of spacing `dx`:
    /// `λ_max = max_k |Σ_j V ∇W(x_j) sin(k·x_j)|² / Σ_j |V ∇W(x_j)|²`, `V = dx^d`.
    ///
    /// The matrix maps stiffnesses to density changes through the symmetric pressure gradient
    /// and the SPH divergence (Bender & Koschier 2017 eqs. 8–11; Ihmsen et al. 2014 eq. 12);
    /// on the lattice it is a convolution whose symbol is the numerator, and its diagonal is the
    /// denominator. Relaxed Jacobi `x ← x + ω D⁻¹ r` converges only for `ω λ_max < 2`: λ_max
    /// grows with the number of neighbours (measured here: 2.6 at `h/dx = 1.3` in 2D, 3.3 at 1.5;
    /// 4.2 and 6.2 in 3D), so the ω = 0.5 usual in 2D diverges in 3D. Evaluated on a grid of
    /// wave vectors over `[0, π/dx]^d` (the symbol is even in each component).
    ///
    /// ```
    /// use sph_kernels::{SmoothingKernel, WendlandC2};
    /// use glam::{DVec2, DVec3};
    /// let l2 = SmoothingKernel::<DVec2, _>::new(WendlandC2, 1.3 * 0.02).lattice_jacobi_bound(0.02);
    /// let l3 = SmoothingKernel::<DVec3, _>::new(WendlandC2, 1.3 * 0.02).lattice_jacobi_bound(0.02);
    /// assert!(l2 > 2.0 && l2 < 3.0 && l3 > 4.0 && l3 < 4.5);
    /// ```
    pub fn lattice_jacobi_bound(&self, dx: f64) -> f64 {
        let reach = (self.support_radius().as_f64() / dx).ceil() as i64;
        let range = |k: usize| if k < V::DIM { -reach..=reach } else { 0..=0 };
        // the lattice gradients V ∇W(x_j) (in units of dx: only ratios matter)
        let mut g: Vec<([f64; 3], [f64; 3])> = Vec::new();
        for i in range(0) {
            for j in range(1) {
                for k in range(2) {
                    let o = [i as f64, j as f64, k as f64];
                    let r = (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt();
                    let dw = if r > 0.0 { self.dw_dr(V::Real::of(r * dx)).as_f64() } else { 0.0 };
                    if dw != 0.0 {
                        g.push((o, [dw * o[0] / r, dw * o[1] / r, dw * o[2] / r]));
                    }
                }
            }
        }
        let diag: f64 = g.iter().map(|(_, v)| v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sum();
        if diag <= 0.0 {
            return 0.0;
        }
        const STEPS: usize = 24;
        let ks = |d: usize| if d < V::DIM { 0..=STEPS } else { 0..=0 };
        let mut best: f64 = 0.0;
        for a in ks(0) {
            for b in ks(1) {
                for c in ks(2) {
                    let k = [a, b, c].map(|s| std::f64::consts::PI * s as f64 / STEPS as f64);
                    let mut sum = [0.0; 3];
                    for (o, v) in &g {
                        let s = (k[0] * o[0] + k[1] * o[1] + k[2] * o[2]).sin();
                        sum.iter_mut().zip(v).for_each(|(acc, v)| *acc += v * s);
                    }
                    best = best.max(sum.iter().map(|x| x * x).sum::<f64>() / diag);
                }
            }
        }
        best
    }
}
