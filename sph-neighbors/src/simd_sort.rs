//! The sort of a stored list's bare indices (at most 128 of them) in AVX-512 registers: a
//! bitonic sorting network (Batcher 1968) over one, two, four or eight vectors of sixteen
//! `u32`. In a profile of the 3D dam break to 0.2 s, `sort_unstable` in the stored list's
//! rebuilds took 5.7% of the samples and the network takes 1.1% (docs/performance.md). For
//! distinct indices the network's result is the one sorted order, as any sort's.
//!
//! With `simd_screen.rs` here and `sph-physics`' `plugins/simd_gather.rs`, one of the
//! modules of the workspace that allow `unsafe` (denied everywhere else): the masked loads
//! and stores through pointers are unsafe functions, as is a call into code compiled for a
//! CPU feature. Each block says why it is sound.
#![allow(unsafe_code)]

use crate::cpu_has_avx512;

/// The longest list [`Avx512Sort::sort`] takes (eight vectors of sixteen).
pub(crate) const MAX_LEN: usize = 128;

/// Proof that [`Avx512Sort::sort`] runs here (an x86-64 CPU with AVX-512F), taken once per
/// stored list rather than per sort.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx512Sort(());

impl Avx512Sort {
    /// The token where the SIMD sort runs, else `None`.
    pub(crate) fn detect() -> Option<Self> {
        cpu_has_avx512().then_some(Self(()))
    }

    /// Sorts `v` (at most [`MAX_LEN`] values) ascending.
    ///
    /// # Panics
    /// If `v` is longer than [`MAX_LEN`].
    pub(crate) fn sort(self, v: &mut [u32]) {
        assert!(v.len() <= MAX_LEN, "{} values for a network of {MAX_LEN}", v.len());
        if v.len() <= 1 {
            return;
        }
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the token exists only where the CPU has AVX-512F (`detect`).
        unsafe {
            sort_avx512(v)
        };
        #[cfg(not(target_arch = "x86_64"))]
        unreachable!("no token off x86-64")
    }
}

/// [`Avx512Sort::sort`] in AVX-512F for 2 to [`MAX_LEN`] values: loaded into the fewest of
/// 1, 2, 4 or 8 vectors that hold them, padded with `u32::MAX` (which sorts last, and is as
/// good as any equal input value), sorted by the network of that many lanes ([`network`]),
/// and the first `v.len()` lanes stored back.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn sort_avx512(v: &mut [u32]) {
    use std::arch::x86_64::*;
    let n = v.len();
    assert!((2..=MAX_LEN).contains(&n));
    let lane_mask = |k: usize| -> __mmask16 {
        let len = n.saturating_sub(16 * k).min(16);
        if len == 16 { !0 } else { (1u16 << len) - 1 }
    };
    let pad = _mm512_set1_epi32(-1); // u32::MAX in every lane
    let mut r = [pad; MAX_LEN / 16];
    // the vectors `v` fills (the rest of the network's stay padding: no pointer past `v`)
    let filled = n.div_ceil(16);
    let regs = filled.next_power_of_two();
    for (k, reg) in r.iter_mut().enumerate().take(filled) {
        // SAFETY: `16 k < n` (k < filled), so the pointer is inside `v`, and the masked load
        // reads only the lanes of `v[16k..]` inside `v`.
        *reg = unsafe { _mm512_mask_loadu_epi32(pad, lane_mask(k), v.as_ptr().add(16 * k) as *const i32) };
    }
    // one network per size, its loops over constants (unrolled, the vectors kept in registers)
    match regs {
        1 => network::<1>((&mut r[..1]).try_into().expect("1 vector")),
        2 => network::<2>((&mut r[..2]).try_into().expect("2 vectors")),
        4 => network::<4>((&mut r[..4]).try_into().expect("4 vectors")),
        _ => network::<8>(&mut r),
    }
    for (k, reg) in r.iter().enumerate().take(filled) {
        // SAFETY: `16 k < n` (k < filled), so the pointer is inside `v`, and the masked
        // store writes only the lanes of `v[16k..]` inside `v`.
        unsafe { _mm512_mask_storeu_epi32(v.as_mut_ptr().add(16 * k) as *mut i32, lane_mask(k), *reg) };
    }
}

/// The lanes `l` of a vector with `l & bit = 0`, for `bit` a power of two (all of them for
/// `bit ≥ 16`).
const fn lanes_without(bit: usize) -> u16 {
    match bit {
        1 => 0x5555,
        2 => 0x3333,
        4 => 0x0f0f,
        8 => 0x00ff,
        _ => 0xffff,
    }
}

/// The bitonic sorting network of `16 R` lanes in the vectors `r` (element `i` is lane
/// `i % 16` of vector `i / 16`), ascending: for each block size `2, 4, …, 16 R` and each
/// distance `j = size/2, …, 1`, one [`stage`]. Written out stage by stage, each a function of
/// constants, so that every loop unrolls and the vectors stay in registers (as loops over
/// the sizes, the compiler kept them on the stack and computed the masks at run time).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
fn network<const R: usize>(r: &mut [std::arch::x86_64::__m512i; R]) {
    macro_rules! stages {
        ($(($size:literal, $j:literal)),*) => { $(stage::<R, $size, $j>(r);)* };
    }
    stages!((2, 1), (4, 2), (4, 1), (8, 4), (8, 2), (8, 1), (16, 8), (16, 4), (16, 2), (16, 1));
    if R >= 2 {
        stages!((32, 16), (32, 8), (32, 4), (32, 2), (32, 1));
    }
    if R >= 4 {
        stages!((64, 32), (64, 16), (64, 8), (64, 4), (64, 2), (64, 1));
    }
    if R >= 8 {
        stages!((128, 64), (128, 32), (128, 16), (128, 8), (128, 4), (128, 2), (128, 1));
    }
}

/// One stage of the bitonic network of `16 R` lanes: every element `i` and its partner
/// `i ^ J` exchanged so that the lower of the two takes the minimum in the blocks of `SIZE`
/// that ascend (`i & SIZE = 0`) and the maximum in the others. Partners in other vectors
/// (`J ≥ 16`) are a minimum and a maximum of two vectors; partners in the same vector, a
/// permutation, a minimum, a maximum and a blend.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
fn stage<const R: usize, const SIZE: usize, const J: usize>(r: &mut [std::arch::x86_64::__m512i; R]) {
    use std::arch::x86_64::*;
    if SIZE > 16 * R {
        return; // beyond this network
    }
    if J >= 16 {
        let d = J / 16;
        for k in 0..R {
            if k & d == 0 {
                let (a, b) = (r[k], r[k | d]);
                let (lo, hi) = (_mm512_min_epu32(a, b), _mm512_max_epu32(a, b));
                (r[k], r[k | d]) = if (16 * k) & SIZE == 0 { (lo, hi) } else { (hi, lo) };
            }
        }
        return;
    }
    let lane = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
    let partner = _mm512_xor_si512(lane, _mm512_set1_epi32(J as i32));
    for (k, reg) in r.iter_mut().enumerate() {
        // lane l takes the minimum where `l & J = 0` matches its block's ascending
        let ascending = if SIZE < 16 {
            lanes_without(SIZE)
        } else if (16 * k) & SIZE == 0 {
            0xffff
        } else {
            0
        };
        let take_min = !(lanes_without(J) ^ ascending);
        let other = _mm512_permutexvar_epi32(partner, *reg);
        let (lo, hi) = (_mm512_min_epu32(*reg, other), _mm512_max_epu32(*reg, other));
        *reg = _mm512_mask_blend_epi32(take_min, hi, lo);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The network sorts every length from 0 to [`MAX_LEN`], from shuffled, sorted, reversed
    /// and run-structured inputs (as a stored list's candidates come, cell by cell), as
    /// `sort_unstable` does; skipped where the CPU has no AVX-512.
    #[test]
    fn the_network_sorts_as_sort_unstable_does() {
        let Some(simd) = Avx512Sort::detect() else {
            eprintln!("no AVX-512F here: the SIMD sort does not run, nothing to compare");
            return;
        };
        let mut seed = 0x9e37_79b9_u32;
        let mut rand = move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed
        };
        for len in 0..=MAX_LEN {
            for shape in 0..4 {
                // distinct values, as a list's indices are
                let mut v: Vec<u32> = match shape {
                    0 => {
                        let mut v: Vec<u32> = (0..len as u32).map(|i| i * 40_000 + rand() % 40_000).collect();
                        for i in (1..v.len()).rev() {
                            v.swap(i, rand() as usize % (i + 1));
                        }
                        v
                    }
                    1 => (0..len as u32).map(|i| 3 * i + 7).collect(),
                    2 => (0..len as u32).rev().collect(),
                    // ascending runs of 1 to 5, each from another part of the range
                    _ => {
                        let mut v = Vec::new();
                        let mut run_no = 0u32;
                        while v.len() < len {
                            let (start, run) = ((run_no * 7919) % 100_003, 1 + rand() % 5);
                            v.extend((0..run).map(|k| start * 8 + k).take(len - v.len()));
                            run_no += 1;
                        }
                        v
                    }
                };
                let mut want = v.clone();
                want.sort_unstable();
                simd.sort(&mut v);
                assert_eq!(v, want, "length {len}, shape {shape}");
            }
        }
        // the padding's value among the inputs sorts as well
        let mut max = vec![u32::MAX, 5, u32::MAX - 1, 0];
        simd.sort(&mut max);
        assert_eq!(max, [0, 5, u32::MAX - 1, u32::MAX]);
    }
}
