//! Pieces shared by the implicit pressure solvers: deterministic means, the summation
//! density, the pressure-acceleration sweep.

use rayon::prelude::*;
use sph_core::{Neighborhood, Sources};
use sph_kernels::prelude::*;

/// Fixed chunk length of the deterministic means: partial sums over fixed index ranges,
/// added in order, so the mean (and every convergence decision taken on it) is the same
/// whatever the thread count.
const CHUNK: usize = 4096;

/// The mean of `f(i)` over `0..n`, in f64, summed in fixed chunks (see [`CHUNK`]);
/// `partial` is reused scratch. 0 for `n = 0`.
pub(crate) fn mean_of(n: usize, partial: &mut Vec<f64>, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    if n == 0 {
        return 0.0;
    }
    let chunks = n.div_ceil(CHUNK);
    (0..chunks)
        .into_par_iter()
        .map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum::<f64>())
        .collect_into_vec(partial);
    partial.iter().sum::<f64>() / n as f64
}

/// The mean compression `max(ρ_a/ρ0 − 1, 0)` of the fluid: the measured density error of an
/// incompressible solver (expansion at a free surface is a kernel deficiency, not an error).
pub fn mean_compression<R: Real>(rho: &[R], rho0: f64, partial: &mut Vec<f64>) -> f64 {
    mean_of(rho.len(), partial, |i| (rho[i].as_f64() / rho0 - 1.0).max(0.0))
}

/// `ρ_a = Σ_b m_b W_ab` over fluid and wall neighbours (Monaghan 1992 eq. 2.7), the wall
/// particles standing in with their rest mass `m_b = ρ0 V_b` (Akinci et al. 2012, with the
/// lattice volume of the filled wall layers as `V_b`).
pub(crate) fn summation_density<V: SphVector, K: Kernel>(
    nh: &Neighborhood<'_, V, K>,
    m: &[V::Real],
    rho: &mut [V::Real],
) {
    let n = nh.n_fluid();
    nh.for_each_pair(0..n, Sources::All, &mut rho[..n], |_| V::Real::zero(), |r, pair| *r += m[pair.b] * pair.w());
}

/// `(Dρ/Dt)_a / ρ0 = Σ_b V_b (v_a − v_b)·∇W_ab` with rest volumes `V_b = m_b/ρ0`, over fluid
/// and wall neighbours (walls with their prescribed velocity): the continuity equation in
/// the rest-volume form of Bender & Koschier 2017 eq. 8. `finish(a, value)` maps it to the
/// output.
pub(crate) fn velocity_divergence<V: SphVector, K: Kernel>(
    nh: &Neighborhood<'_, V, K>,
    m: &[V::Real],
    v: &[V],
    inv_rho0: V::Real,
    out: &mut [V::Real],
    finish: impl Fn(usize, V::Real) -> V::Real + Sync,
) {
    let n = nh.n_fluid();
    nh.reduce_pairs(
        0..n,
        Sources::All,
        out,
        |a| (a, V::Real::zero()),
        |(_, d), pair| *d += m[pair.b] * inv_rho0 * (v[pair.a] - v[pair.b]).dot(pair.grad_w()),
        |(a, d)| finish(a, d),
    );
}

/// The error of a particle with residual `r` (compression) and stiffness `κ ≥ 0`: `|r|`
/// where it is under pressure, `max(r, 0)` where it is not (an expansion at zero pressure is
/// a free surface, not an error) — the residual of the complementarity conditions `κ ≥ 0`,
/// `r ≤ 0`, `κ r = 0`.
#[inline(always)]
pub(crate) fn complementarity<R: Real>(r: R, kappa: R) -> f64 {
    if kappa > R::zero() { r.abs().as_f64() } else { r.max(R::zero()).as_f64() }
}
