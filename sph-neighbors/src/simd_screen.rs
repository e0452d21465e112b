//! The grid's screen ([`crate::CellGrid`]'s distance test of a run of candidate slots)
//! sixteen slots at a time in AVX-512, for 3D `f32` without periodic axes: the slots'
//! positions are loaded by axis (the grid keeps them so), `|p − x_b|²` is formed in sixteen
//! lanes, and the slots within the radius are packed with a compress instruction instead of
//! the portable screen's table of left-packs, eight lanes at a time.
//!
//! The arithmetic is the portable screen's: `p_c − x_c` by axis, `(d_0 d_0 + d_1 d_1) +
//! d_2 d_2` (no fused multiply-adds: Rust's intrinsics never form them) and an ordered `<`
//! (false for NaN, as Rust's `<`). So it keeps the same slots, in the same order.
//!
//! With the stored list's sort (`simd_sort.rs`) and `sph-physics`' gather
//! (`plugins/simd_gather.rs`), one of the three modules of the workspace that allow `unsafe`
//! (denied everywhere else): the intrinsics that load and store through pointers are unsafe
//! functions, as is a call into code compiled for a CPU feature. Each block says why it is
//! sound.
#![allow(unsafe_code)]

use sph_kernels::Real;
use std::any::TypeId;
use std::ops::Range;

/// Proof that [`Avx512Screen::screen`] runs here (3D `f32` on an x86-64 CPU with AVX-512F
/// and POPCNT), taken once per grid ([`crate::CellGrid::new`]) rather than per screened run.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx512Screen(());

impl Avx512Screen {
    /// The token where the SIMD screen runs for `dim`-dimensional points of reals `R`.
    pub(crate) fn detect<R: Real>(dim: usize) -> Option<Self> {
        (dim == 3 && TypeId::of::<R>() == TypeId::of::<f32>() && cpu_has_avx512()).then_some(Self(()))
    }

    /// Writes the slots of `run` (at most `kept.len() − 16` of them, 16 a round) whose
    /// positions `xs` (by axis) lie within `sqrt(r2)` of the point of components `pc`, to
    /// `kept`, in slot order; returns how many.
    ///
    /// # Panics
    /// If `R` is not `f32`, if `run` reaches past an axis of `xs`, or if `kept` has less
    /// than 16 more places than `run` has slots.
    #[inline(always)]
    pub(crate) fn screen<R: Real>(
        self,
        xs: [&[R]; 3],
        pc: &[R; 3],
        r2: R,
        run: Range<usize>,
        kept: &mut [u32],
    ) -> usize {
        assert!(TypeId::of::<R>() == TypeId::of::<f32>(), "the token is for f32");
        assert!(xs.iter().all(|x| run.end <= x.len()) && run.len() + 16 <= kept.len() && run.end <= u32::MAX as usize);
        // SAFETY: `R` is `f32` (checked above), so these are the same types.
        let xs = xs.map(|x| unsafe { &*(x as *const [R] as *const [f32]) });
        let pc = pc.map(|c| c.as_f64() as f32); // exact: the reals are f32
        let r2 = r2.as_f64() as f32;
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the token exists only where the CPU has AVX-512F and POPCNT (`detect`).
        return unsafe { screen_avx512(xs, pc, r2, run, kept) };
        #[cfg(not(target_arch = "x86_64"))]
        unreachable!("no token off x86-64")
    }
}

/// Whether this CPU runs the AVX-512 paths of the workspace (AVX-512F and POPCNT, detected
/// at run time and cached by the standard library): this crate's grid screen and stored
/// list's sort, and `sph-physics`' gather. False off x86-64, and where the environment
/// variable `SPH_DISABLE_AVX512` is set (read once per process): the portable paths then
/// run, which give the same bits, so a run's state hash can be checked against them.
#[cfg(target_arch = "x86_64")]
pub fn cpu_has_avx512() -> bool {
    static DISABLED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let disabled = *DISABLED.get_or_init(|| std::env::var_os("SPH_DISABLE_AVX512").is_some());
    !disabled && std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("popcnt")
}

/// Whether this CPU runs the AVX-512 paths of the workspace: never off x86-64.
#[cfg(not(target_arch = "x86_64"))]
pub fn cpu_has_avx512() -> bool {
    false
}

/// [`Avx512Screen::screen`] in AVX-512F, for a run inside every axis of `xs` and a `kept` with 16 places
/// more than the run has slots.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,popcnt")]
fn screen_avx512(xs: [&[f32]; 3], pc: [f32; 3], r2: f32, run: Range<usize>, kept: &mut [u32]) -> usize {
    use std::arch::x86_64::*;
    assert!(xs.iter().all(|x| run.end <= x.len()) && run.len() + 16 <= kept.len());
    let p = pc.map(|c| _mm512_set1_ps(c));
    let r2 = _mm512_set1_ps(r2);
    let lane = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
    let mut n = 0;
    let mut s = run.start;
    while s < run.end {
        let len = (run.end - s).min(16);
        let lanes: __mmask16 = if len == 16 { !0 } else { (1u16 << len) - 1 };
        // SAFETY: the masked loads read only the lanes in `lanes`, slots `s..s + len`, inside
        // every axis (checked above); the store writes 16 places from `n`, and `n` is at
        // most the slots of the rounds before, `s − run.start`, so `n + 16 ≤ run.len() + 16
        // ≤ kept.len()`.
        unsafe {
            let d: [__m512; 3] = std::array::from_fn(|c| {
                let x = _mm512_maskz_loadu_ps(lanes, xs[c].as_ptr().add(s));
                _mm512_sub_ps(p[c], x)
            });
            let sq = |v| _mm512_mul_ps(v, v);
            let d2 = _mm512_add_ps(_mm512_add_ps(sq(d[0]), sq(d[1])), sq(d[2]));
            let keep = _mm512_mask_cmp_ps_mask::<_CMP_LT_OQ>(lanes, d2, r2);
            let slots = _mm512_add_epi32(_mm512_set1_epi32(s as i32), lane);
            _mm512_storeu_epi32(kept.as_mut_ptr().add(n) as *mut i32, _mm512_maskz_compress_epi32(keep, slots));
            n += keep.count_ones() as usize;
        }
        s += len;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kept slots are the portable test's, in order, for runs of every length up to 64
    /// from several starts, with points on the radius and NaN positions; skipped where the
    /// CPU has no AVX-512.
    #[test]
    fn the_simd_screen_keeps_what_the_scalar_test_keeps() {
        let Some(simd) = Avx512Screen::detect::<f32>(3) else {
            eprintln!("no AVX-512F here: the SIMD screen does not run, nothing to compare");
            return;
        };
        let mut seed = 0x2545_f491_u32;
        let mut rand = move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed as f32 / u32::MAX as f32
        };
        // powers of two: the point on the radius is exactly on it (d² = r², not kept)
        let (pc, radius) = ([0.5f32, 0.75, 0.5], 0.125f32);
        let r2 = radius * radius;
        let xs: [Vec<f32>; 3] = std::array::from_fn(|c| {
            (0..300)
                .map(|i| match i % 41 {
                    0 if c == 0 => pc[0] + radius, // on the radius along x
                    0 => pc[c],
                    1 => f32::NAN,
                    _ => pc[c] + (rand() - 0.5) * 0.3,
                })
                .collect()
        });
        let xs_ref = [&xs[0][..], &xs[1][..], &xs[2][..]];
        for len in 0..=64 {
            for start in [0, 5, 200, 300 - len] {
                let run = start..start + len;
                let mut kept = [0u32; 80];
                let n = simd.screen(xs_ref, &pc, r2, run.clone(), &mut kept);
                let want: Vec<u32> = run
                    .clone()
                    .filter(|&k| {
                        let d = [0, 1, 2].map(|c| pc[c] - xs[c][k]);
                        d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < r2
                    })
                    .map(|k| k as u32)
                    .collect();
                assert_eq!(&kept[..n], &want[..], "run {run:?}");
                assert!(want.iter().all(|k| k % 41 != 0), "the points on the radius are not kept");
            }
        }
    }
}
