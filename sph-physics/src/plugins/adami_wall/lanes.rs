//! The Adami walls' sums over a wall particle's fluid neighbours, taken many pairs at a time:
//! the fluid's fields in one record per particle ([`FluidRecord`]), the distance test of a
//! batch of stored candidates in AVX-512 where it runs ([`Avx512Gather::within`]) or in a
//! branch-free loop, `W` of every kept lane in a loop the compiler vectorises
//! ([`lane_w`]), and the four sums taken in list order — the scalar body's arithmetic, pair
//! by pair, so the same bits.

use crate::plugins::simd_gather::{Avx512Gather, KeptLanes};
use crate::simulation::InPieces;
use multiversion::multiversion;
use rayon::prelude::*;
use sph_core::NeighborList;
use sph_kernels::SmoothingKernel;
use sph_kernels::prelude::*;

/// One fluid particle's fields as the walls' sums read them, in one record (32 bytes in
/// f32): from index [`AT_X`] its position, at `AT_P` its pressure, at `AT_RHO` its density and
/// from `AT_V` its velocity, each vector given three components (those beyond the dimension
/// 0). Written once per step for every fluid particle ([`fill_fluid_records`]), so that a
/// neighbour's fields are one load from one line instead of three arrays.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(crate) struct FluidRecord<R>(pub(crate) [R; 8]);

/// Where a [`FluidRecord`] holds the position, `p`, `ρ` and `v`.
pub(crate) const AT_X: usize = 0;
const AT_P: usize = 3;
const AT_RHO: usize = 4;
const AT_V: usize = 5;

/// Writes the [`FluidRecord`] of each fluid particle `0..x.len()`.
pub(super) fn fill_fluid_records<V: SphVector>(
    records: &mut Vec<FluidRecord<V::Real>>,
    x: &[V],
    p: &[V::Real],
    rho: &[V::Real],
    v: &[V],
) {
    let zero = V::Real::zero();
    records.resize(x.len(), FluidRecord([zero; 8]));
    records.par_iter_mut().enumerate().in_pieces().for_each(|(i, rec)| {
        let mut r = [zero; 8];
        for k in 0..V::DIM {
            (r[AT_X + k], r[AT_V + k]) = (x[i].component(k), v[i].component(k));
        }
        (r[AT_P], r[AT_RHO]) = (p[i], rho[i]);
        *rec = FluidRecord(r);
    });
}

/// The candidates a batch tests at a time.
const BATCH: usize = 128;

/// A worker's lane arrays: a batch's kept neighbours (ids, `|r_ab|`, `r_ab` by axis) and
/// their `W`.
pub(super) struct WallScratch<R> {
    j: [u32; BATCH],
    r: [R; BATCH],
    r_ab: [[R; BATCH]; 3],
    w: [R; BATCH],
}

impl<R: Real> WallScratch<R> {
    /// Zeroed, on the heap (≈ 3 kB in f32).
    pub(super) fn boxed() -> Box<Self> {
        let z = [R::zero(); BATCH];
        Box::new(Self { j: [0; BATCH], r: z, r_ab: [z; 3], w: z })
    }
}

/// A wall's sums over its fluid neighbours: `(Σ W, Σ p W, Σ ρ r_wf W, Σ v W)`.
pub(super) type WallSums<V> = (<V as SphVector>::Real, <V as SphVector>::Real, V, V);

/// The sums of one wall particle over its fluid neighbours `list`, each pair's shares added
/// in list (id) order: `W_wf`, `p_f W_wf`, `r_wf (ρ_f W_wf)` and `v_f W_wf`.
pub(super) fn wall_sums<V: SphVector, K: Kernel>(
    kernel: &SmoothingKernel<V, K>,
    records: &[FluidRecord<V::Real>],
    simd: Option<Avx512Gather>,
    list: NeighborList<'_, V>,
    s: &mut WallScratch<V::Real>,
) -> WallSums<V> {
    let mut acc = (V::Real::zero(), V::Real::zero(), V::ZERO, V::ZERO);
    let mut add = |rec: &FluidRecord<V::Real>, r_ab: V, w: V::Real| {
        let f = &rec.0;
        acc.0 += w;
        acc.1 += f[AT_P] * w;
        acc.2 += r_ab * (f[AT_RHO] * w);
        acc.3 += V::from_fn(|k| f[AT_V + k]) * w;
    };
    match list {
        NeighborList::Within(list) => {
            for nb in list {
                add(&records[nb.j as usize], nb.r_ab, kernel.w(nb.r));
            }
        }
        NeighborList::Candidates { x_a, ids, r2 } => {
            for batch in ids.chunks(BATCH) {
                // the distances (the kept ones packed to the front of the lanes) ...
                let n = match simd {
                    Some(simd) => {
                        let kept = KeptLanes { j: &mut s.j, r: &mut s.r, r_ab: &mut s.r_ab };
                        simd.within(x_a, batch, records, r2, kept)
                    }
                    None => {
                        // each lane is written, and the next overwrites it unless it is kept
                        let mut n = 0;
                        for &j in batch {
                            let rec = &records[j as usize].0;
                            let r_ab = x_a - V::from_fn(|k| rec[AT_X + k]);
                            let d2 = r_ab.length_squared();
                            (s.j[n], s.r[n]) = (j, d2.sqrt());
                            for k in 0..V::DIM {
                                s.r_ab[k][n] = r_ab.component(k);
                            }
                            n += usize::from(d2 < r2);
                        }
                        n
                    }
                };
                // ... W of every kept lane at once, then the sums in list order
                lane_w(kernel, &s.r[..n], &mut s.w[..n]);
                for l in 0..n {
                    add(&records[s.j[l] as usize], V::from_fn(|k| s.r_ab[k][l]), s.w[l]);
                }
            }
        }
    }
    acc
}

/// `w[l] = W(r[l])` for every lane: branch-free (the kernels clamp `1 − q/κ` at 0), so the
/// compiler vectorises it. Compiled for AVX-512 and AVX2 as well as the baseline
/// ([`multiversion`], chosen at run time); each instruction set rounds every operation the
/// same (no fused multiply-adds), so the same bits.
#[multiversion(targets("x86_64+avx2+avx512f+avx512vl", "x86_64+avx2"))]
fn lane_w<V: SphVector, K: Kernel>(kernel: &SmoothingKernel<V, K>, r: &[V::Real], w: &mut [V::Real]) {
    let w = &mut w[..r.len()];
    for (w, &r) in w.iter_mut().zip(r) {
        *w = kernel.w(r);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use sph_kernels::WendlandC2;
    use sph_neighbors::Neighbor;

    /// The sums over a stored list's candidates — the portable distance test and, where the
    /// CPU has AVX-512, the SIMD one — are the sums over the neighbours' records, bit for
    /// bit, for lists longer than a batch and with candidates beyond the radius.
    #[test]
    fn the_candidates_give_the_sums_of_the_records() {
        let kernel = SmoothingKernel::<Vec3, _>::new(WendlandC2, 0.026);
        let radius = kernel.support_radius();
        let mut seed = 0x2545_f491_u32;
        let mut rand = move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed as f32 / u32::MAX as f32
        };
        let x_a = Vec3::new(0.3, 0.2, 0.1);
        let n = 700;
        let x: Vec<Vec3> = (0..n).map(|_| x_a + (Vec3::new(rand(), rand(), rand()) - 0.5) * (2.4 * radius)).collect();
        let p: Vec<f32> = (0..n).map(|_| 1e4 * rand()).collect();
        let rho: Vec<f32> = (0..n).map(|_| 1000.0 + 30.0 * rand()).collect();
        let v: Vec<Vec3> = (0..n).map(|_| Vec3::new(rand(), rand(), rand()) - 0.5).collect();
        let mut records = Vec::new();
        fill_fluid_records(&mut records, &x, &p, &rho, &v);
        let ids: Vec<u32> = (0..n as u32).filter(|j| j % 5 != 0).collect(); // 560: five batches
        let r2 = radius * radius;
        let within: Vec<Neighbor<Vec3>> = ids
            .iter()
            .filter_map(|&j| {
                let d = x_a - x[j as usize];
                (d.length_squared() < r2).then(|| Neighbor { j, r_ab: d, r: d.length_squared().sqrt() })
            })
            .collect();
        assert!(within.len() > 100 && within.len() < ids.len(), "some candidates in, some out");
        let bits = |s: WallSums<Vec3>| {
            (s.0.to_bits(), s.1.to_bits(), s.2.to_array().map(f32::to_bits), s.3.to_array().map(f32::to_bits))
        };
        let mut scratch = WallScratch::<f32>::boxed();
        let want = bits(wall_sums(&kernel, &records, None, NeighborList::Within(&within), &mut scratch));
        let candidates = NeighborList::Candidates { x_a, ids: &ids, r2 };
        assert_eq!(bits(wall_sums(&kernel, &records, None, candidates, &mut scratch)), want, "portable");
        if let Some(simd) = Avx512Gather::detect::<Vec3>() {
            assert_eq!(bits(wall_sums(&kernel, &records, Some(simd), candidates, &mut scratch)), want, "AVX-512");
        }
        // and the records' sums are the sums over the fields themselves
        let mut acc = (0.0f32, 0.0f32, Vec3::ZERO, Vec3::ZERO);
        for nb in &within {
            let (b, w) = (nb.j as usize, kernel.w(nb.r));
            acc.0 += w;
            acc.1 += p[b] * w;
            acc.2 += nb.r_ab * (rho[b] * w);
            acc.3 += v[b] * w;
        }
        assert_eq!(bits(acc), want, "the fields");
    }
}
