//! Shared helpers of the kernel tests: a radial Gauss–Legendre quadrature and the kernel list.
#![allow(dead_code)]

use sph_kernels::{Kernel, KernelKind};

/// Nodes and weights of the 8-point Gauss–Legendre rule on [-1, 1] (Abramowitz & Stegun 25.4.30).
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

/// `∫_{|x| < κh} W(|x|, h) dV` in `dim` dimensions, as the radial integral
/// `S_d ∫_0^{κh} W(r) r^(d−1) dr` (`S_1 = 2`, `S_2 = 2π`, `S_3 = 4π`) by composite 8-point
/// Gauss–Legendre on `60 κ` equal panels whose edges include every integer `q` (the breaks of
/// the piecewise kernels), so the rule is exact for the piecewise polynomials (degree ≤ 15 per
/// panel) up to round-off, and converged to ~1e-15 for the Gaussian.
pub fn radial_integral<K: Kernel>(k: K, h: f64, dim: usize) -> f64 {
    let kappa = k.kappa();
    let panels = (60.0 * kappa).round() as usize;
    let width = kappa * h / panels as f64;
    let sigma = k.sigma(dim) / h.powi(dim as i32);
    let shell = match dim {
        1 => 2.0,
        2 => 2.0 * std::f64::consts::PI,
        _ => 4.0 * std::f64::consts::PI,
    };
    let mut sum = 0.0;
    for p in 0..panels {
        let a = p as f64 * width;
        for (x, w) in GL8 {
            let r = a + 0.5 * width * (x + 1.0);
            sum += 0.5 * width * w * sigma * k.f(r / h, dim) * r.powi(dim as i32 - 1);
        }
    }
    shell * sum
}

/// Every kernel of the crate.
pub fn all_kernels() -> [KernelKind; 6] {
    KernelKind::ALL
}
