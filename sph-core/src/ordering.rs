//! Cache-friendly particle order: the Morton (Z-order) permutation.

use rayon::prelude::*;
use sph_kernels::prelude::*;

/// Spreads the low 21 bits of `v` to every third bit (for 3D Morton codes).
fn spread3(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

/// Spreads the low 32 bits of `v` to every second bit (for 2D Morton codes).
fn spread2(v: u64) -> u64 {
    let mut x = v & 0xffff_ffff;
    x = (x | x << 16) & 0x0000_ffff_0000_ffff;
    x = (x | x << 8) & 0x00ff_00ff_00ff_00ff;
    x = (x | x << 4) & 0x0f0f_0f0f_0f0f_0f0f;
    x = (x | x << 2) & 0x3333_3333_3333_3333;
    x = (x | x << 1) & 0x5555_5555_5555_5555;
    x
}

/// The Morton (Z-order, Morton 1966) code of the cell of edge `cell` containing `p`,
/// relative to `origin`.
pub fn morton_code<V: SphVector>(p: V, origin: V, cell: f64) -> u64 {
    let c = |i: usize| ((p.component(i) - origin.component(i)).as_f64() / cell).max(0.0) as u64;
    match V::DIM {
        1 => c(0),
        2 => spread2(c(0)) | spread2(c(1)) << 1,
        _ => spread3(c(0)) | spread3(c(1)) << 1 | spread3(c(2)) << 2,
    }
}

/// The permutation that sorts `range` of `x` by Morton code of cells of edge `cell` (ties by
/// index, so it is deterministic), leaving indices outside `range` in place. Apply it with
/// [`crate::Particles::permute`]; particles close in space then sit close in memory, so the
/// neighbour loops hit the cache (Springel 2005, §5; SPlisHSPlasH's z-sort).
///
/// Each code is computed once and the `(code, index)` pairs are sorted in parallel; the
/// result is the same whatever the thread count (the keys are unique).
///
/// ```
/// use sph_core::morton_permutation;
/// let x = [3.0f64, 0.0, 2.0, 1.0];
/// assert_eq!(morton_permutation(&x, 0..4, 1.0), vec![1, 3, 2, 0]);
/// assert_eq!(morton_permutation(&x, 1..3, 1.0), vec![0, 1, 2, 3]); // 0.0 before 2.0 already
/// ```
pub fn morton_permutation<V: SphVector>(x: &[V], range: std::ops::Range<usize>, cell: f64) -> Vec<usize> {
    let mut perm: Vec<usize> = (0..x.len()).collect();
    if range.is_empty() {
        return perm;
    }
    let lo = range.start;
    let origin = x[range.clone()].par_iter().with_min_len(4096).copied().reduce(
        || V::from_fn(|_| V::Real::of(f64::INFINITY)),
        |a, b| V::from_fn(|i| a.component(i).min(b.component(i))),
    );
    let mut keys: Vec<(u64, usize)> =
        x[range.clone()].par_iter().enumerate().map(|(k, p)| (morton_code(*p, origin, cell), lo + k)).collect();
    keys.par_sort_unstable();
    perm[range].par_iter_mut().zip(&keys).for_each(|(p, k)| *p = k.1);
    perm
}
