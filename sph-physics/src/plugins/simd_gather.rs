//! The distance test of a gather over a stored list's candidates
//! ([`sph_core::NeighborList::Candidates`]), sixteen candidates at a time in AVX-512 for 3D
//! `f32`: the candidates' positions are loaded from their records (the fused sweep's
//! [`LaneRecord`]s, the Adami walls' [`FluidRecord`]s: [`PositionHead`]) and transposed into
//! vectors by axis, `r_ab = x_a − x_b` and `r_ab·r_ab` are formed in sixteen lanes, and the
//! ids, `r_ab` and `|r_ab|` of the candidates within the radius are packed to the front of
//! the lane arrays with compress instructions — what the scalar gather does one candidate at
//! a time, with a compare and a store address that depends on it.
//!
//! The arithmetic is the scalar gather's, operation for operation: `x_a − x_b` by
//! component, `(r_x r_x + r_y r_y) + r_z r_z` (glam's `length_squared`, without fused
//! multiply-adds, which Rust's intrinsics never form), an ordered `<` (false for NaN, as
//! Rust's `<`) and a correctly rounded square root. So the kept lanes and their values are
//! the same bits, in the same (id) order.
//!
//! With the grid's screen and the stored list's sort (`sph-neighbors`, `simd_screen.rs` and
//! `simd_sort.rs`), one of the three modules of the workspace that allow `unsafe` (denied
//! everywhere else): the intrinsics that load and
//! store through pointers are unsafe functions, as is a call into code compiled for a CPU
//! feature. Each block says why it is sound.
#![allow(unsafe_code)]

use super::adami_wall::FluidRecord;
use super::continuity::LaneRecord;
use sph_kernels::prelude::*;
use sph_neighbors::cpu_has_avx512;
use std::any::TypeId;

mod sealed {
    /// Only this module implements [`super::PositionHead`].
    pub trait Sealed {}
}

/// A particle record that [`Avx512Gather::within`] reads the position from: `#[repr(C)]`,
/// at least four reals of type `Real`, the first three the particle's position (the test
/// loads the first 16 bytes of each candidate's record). Sealed: implemented here only, for
/// the records whose layout this module checks.
pub(crate) trait PositionHead: sealed::Sealed + Copy {
    /// The records' real type.
    type Real: Real;
}

impl<R: Real> sealed::Sealed for LaneRecord<R> {}
impl<R: Real> PositionHead for LaneRecord<R> {
    type Real = R;
}
impl<R: Real> sealed::Sealed for FluidRecord<R> {}
impl<R: Real> PositionHead for FluidRecord<R> {
    type Real = R;
}
// the layouts the loads rely on: the position first, and at least 16 bytes in f32
const _: () = {
    assert!(super::continuity::LANE_AT_X == 0 && super::adami_wall::FLUID_AT_X == 0);
    assert!(size_of::<LaneRecord<f32>>() >= 16 && size_of::<FluidRecord<f32>>() >= 16);
};

/// Where [`Avx512Gather::within`] writes the kept candidates: their ids, `|r_ab|` and
/// `r_ab` by axis, in the first lanes of arrays of `B` lanes (`B` whole rounds of 16).
pub(crate) struct KeptLanes<'a, R, const B: usize> {
    /// The kept candidates' ids.
    pub(crate) j: &'a mut [u32; B],
    /// Their `|r_ab|`.
    pub(crate) r: &'a mut [R; B],
    /// Their `r_ab`, by axis.
    pub(crate) r_ab: &'a mut [[R; B]; 3],
}

/// Proof that [`Avx512Gather::within`] runs here (3D `f32` on an x86-64 CPU with AVX-512F
/// and POPCNT), taken once per sweep ([`Avx512Gather::detect`]) rather than per target.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx512Gather(());

impl Avx512Gather {
    /// The token where the SIMD gather runs for vectors `V`, else `None`.
    pub(crate) fn detect<V: SphVector>() -> Option<Self> {
        (V::DIM == 3 && TypeId::of::<V::Real>() == TypeId::of::<f32>() && cpu_has_avx512()).then_some(Self(()))
    }

    /// Tests the candidates `ids` (at most `B`, indices into `records`) of a target at
    /// `x_a` against the radius squared `r2`, and writes the kept ones' ids, `r_ab` and
    /// `|r_ab|` to the first lanes of `kept` (in `ids`' order); returns how many it kept.
    ///
    /// # Panics
    /// If `ids` is longer than `B` or an id is past `records`.
    pub(crate) fn within<V: SphVector, T: PositionHead<Real = V::Real>, const B: usize>(
        self,
        x_a: V,
        ids: &[u32],
        records: &[T],
        r2: V::Real,
        kept: KeptLanes<'_, V::Real, B>,
    ) -> usize {
        // the stores' bound in `within_avx512`: 16 lanes from `n` stay inside B lanes only so
        const { assert!(B >= 16 && B.is_multiple_of(16), "a batch is whole rounds of 16") };
        assert!(V::DIM == 3 && TypeId::of::<V::Real>() == TypeId::of::<f32>(), "the token is for 3D f32");
        assert!(ids.len() <= B, "{} candidates in a batch of {B}", ids.len());
        let x_a = [0, 1, 2].map(|k| x_a.component(k).as_f64() as f32); // exact: the reals are f32
        let r2 = r2.as_f64() as f32;
        let KeptLanes { j, r, r_ab } = kept;
        // SAFETY: `V::Real` is `f32` (checked above), so these are the same types.
        let (r, r_ab) =
            unsafe { (&mut *(r as *mut [V::Real; B] as *mut [f32; B]), &mut *(r_ab as *mut _ as *mut [[f32; B]; 3])) };
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the token exists only where the CPU has AVX-512F and POPCNT (`detect`);
        // each record begins with four f32 (`PositionHead`, the reals being f32).
        return unsafe { within_avx512::<T, B>(x_a, ids, records, r2, j, r, r_ab) };
        #[cfg(not(target_arch = "x86_64"))]
        unreachable!("no token off x86-64")
    }
}

/// [`Avx512Gather::within`] in AVX-512F, sixteen candidates a round, for at most `B` ids
/// into `records`, each of which begins with four `f32`.
///
/// A round loads the first four reals of each candidate's record (`x`, `y`, `z` and one
/// more: one 16-byte load each, four to a vector) and transposes the four vectors into one
/// of the sixteen `x`, one of `y` and one of `z` with two rounds of unpacks, in the
/// candidates' order. (Gather instructions, measured first, took as long as the rest of the
/// fused sweep: they are slow on Zen 4.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,popcnt")]
#[allow(clippy::too_many_arguments)]
fn within_avx512<T: PositionHead, const B: usize>(
    x_a: [f32; 3],
    ids: &[u32],
    records: &[T],
    r2: f32,
    out_j: &mut [u32; B],
    out_r: &mut [f32; B],
    out_r_ab: &mut [[f32; B]; 3],
) -> usize {
    use std::arch::x86_64::*;
    // the 16-byte loads below stay inside a record (its first four reals, f32 here)
    const { assert!(size_of::<T>() >= 16, "a record holds at least four f32") };
    assert!(ids.len() <= B && B.is_multiple_of(16));
    // one bounds check a batch (here, in AVX-512: in the caller's baseline code it took 6% of
    // the fused sweep): the loads below read records[j] for each id j, unchecked
    let past = ids.iter().fold(false, |past, &j| past | (j as usize >= records.len()));
    assert!(!past, "a candidate id past the {} records", records.len());
    let base = records.as_ptr();
    let xa = [0, 1, 2].map(|k| _mm512_set1_ps(x_a[k]));
    let r2 = _mm512_set1_ps(r2);
    let mut n = 0;
    for chunk in ids.chunks(16) {
        let lanes: __mmask16 = if chunk.len() == 16 { !0 } else { (1u16 << chunk.len()) - 1 };
        // a short chunk's lanes past its end repeat its last candidate (masked out of `keep`)
        let last = chunk.len() - 1;
        let padded = <[u32; 16]>::try_from(chunk).unwrap_or_else(|_| std::array::from_fn(|l| chunk[l.min(last)]));
        // SAFETY: (all of the block) each 16-byte load reads the first four f32 of the
        // record of an id of `padded`, all of which are below `records.len()` (checked
        // above), and every record begins with four f32 (the caller's contract);
        // the masked load reads only `chunk`; the stores write 16 lanes from `n`, and `n` is
        // at most the candidates of the chunks before, at most B − 16, so they stay inside
        // the B-lane arrays.
        unsafe {
            let load = |l: usize| _mm_loadu_ps(base.add(padded[l] as usize) as *const f32);
            // 128-bit lane i of quad(q) holds candidate 4i + q
            let quad = |q: usize| {
                let v = _mm512_castps128_ps512(load(q));
                let v = _mm512_insertf32x4::<1>(v, load(4 + q));
                let v = _mm512_insertf32x4::<2>(v, load(8 + q));
                _mm512_insertf32x4::<3>(v, load(12 + q))
            };
            let (q0, q1, q2, q3) = (quad(0), quad(1), quad(2), quad(3));
            // per 128-bit lane i: [x_4i, x_4i+1, y_4i, y_4i+1] and [z_4i, z_4i+1, ..]
            let (lo01, hi01) = (_mm512_unpacklo_ps(q0, q1), _mm512_unpackhi_ps(q0, q1));
            let (lo23, hi23) = (_mm512_unpacklo_ps(q2, q3), _mm512_unpackhi_ps(q2, q3));
            let pd = _mm512_castps_pd;
            let x_b = [
                _mm512_unpacklo_pd(pd(lo01), pd(lo23)),
                _mm512_unpackhi_pd(pd(lo01), pd(lo23)),
                _mm512_unpacklo_pd(pd(hi01), pd(hi23)),
            ]
            .map(|v| _mm512_castpd_ps(v));
            let r_ab: [__m512; 3] = std::array::from_fn(|k| _mm512_sub_ps(xa[k], x_b[k]));
            let sq = |v| _mm512_mul_ps(v, v);
            let d2 = _mm512_add_ps(_mm512_add_ps(sq(r_ab[0]), sq(r_ab[1])), sq(r_ab[2]));
            let keep = _mm512_mask_cmp_ps_mask::<_CMP_LT_OQ>(lanes, d2, r2);
            let r = _mm512_sqrt_ps(d2);
            let j = _mm512_maskz_loadu_epi32(lanes, chunk.as_ptr() as *const i32);
            // compress in registers and store whole vectors: a compressing store to memory
            // is microcoded (slow) on Zen 4
            _mm512_storeu_epi32(out_j.as_mut_ptr().add(n) as *mut i32, _mm512_maskz_compress_epi32(keep, j));
            _mm512_storeu_ps(out_r.as_mut_ptr().add(n), _mm512_maskz_compress_ps(keep, r));
            for (k, r_k) in r_ab.into_iter().enumerate() {
                _mm512_storeu_ps(out_r_ab[k].as_mut_ptr().add(n), _mm512_maskz_compress_ps(keep, r_k));
            }
            n += keep.count_ones() as usize;
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// Lanes a batch in the tests (the fused sweep's).
    const BATCH: usize = 128;

    /// Runs the SIMD test on batches of every length up to [`BATCH`] (tails of every size)
    /// from `records` (positions `x[i]`) and compares with the scalar test, bit for bit.
    fn compare<T: PositionHead<Real = f32>>(simd: Avx512Gather, x_a: Vec3, r2: f32, x: &[Vec3], records: &[T]) {
        let ids: Vec<u32> = (0..x.len() as u32).step_by(3).collect();
        for len in 0..=BATCH {
            for start in [0, 7, 190] {
                let batch = &ids[start..start + len];
                let (mut j, mut r, mut r_ab) = ([0u32; BATCH], [0f32; BATCH], [[0f32; BATCH]; 3]);
                let kept = KeptLanes { j: &mut j, r: &mut r, r_ab: &mut r_ab };
                let n = simd.within(x_a, batch, records, r2, kept);
                let mut want = Vec::new();
                for &b in batch {
                    let d = x_a - x[b as usize];
                    let d2 = d.length_squared();
                    if d2 < r2 {
                        want.push((b, d.to_array().map(f32::to_bits), d2.sqrt().to_bits()));
                    }
                }
                let got: Vec<_> =
                    (0..n).map(|l| (j[l], [0, 1, 2].map(|k| r_ab[k][l].to_bits()), r[l].to_bits())).collect();
                assert_eq!(got, want, "batch of {len} from {start}");
                assert!(want.iter().all(|w| w.0 % 97 != 0), "the candidates on the radius are not kept");
            }
        }
    }

    /// The kept lanes are the scalar test's, bit for bit and in order, on candidates placed
    /// on both sides of the radius (and exactly on it), with NaN positions, for every batch
    /// length up to [`BATCH`], from both kinds of record (64 and 32 bytes apart); skipped
    /// where the CPU has no AVX-512.
    #[test]
    fn the_simd_distance_test_keeps_what_the_scalar_one_keeps() {
        let Some(simd) = Avx512Gather::detect::<Vec3>() else {
            eprintln!("no AVX-512F here: the SIMD gather does not run, nothing to compare");
            return;
        };
        // powers of two: the candidate on the radius is exactly on it (r_ab² = r², not kept)
        let radius = 0.0625f32;
        let r2 = radius * radius;
        let x_a = Vec3::new(0.5, 0.75, 0.25);
        let mut seed = 0x9e37_79b9_u32;
        let mut rand = move || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed as f32 / u32::MAX as f32
        };
        let x: Vec<Vec3> = (0..1000)
            .map(|i| match i % 97 {
                0 => x_a + Vec3::new(radius, 0.0, 0.0), // on the radius: not kept
                1 => Vec3::new(f32::NAN, 0.3, 0.3),
                _ => x_a + (Vec3::new(rand(), rand(), rand()) - 0.5) * (2.6 * radius),
            })
            .collect();
        // the other reals hold values the test does not read
        let lane_records: Vec<LaneRecord<f32>> = (0..x.len())
            .map(|i| LaneRecord(std::array::from_fn(|k| if k < 3 { x[i][k] } else { (i * 16 + k) as f32 })))
            .collect();
        compare(simd, x_a, r2, &x, &lane_records);
        let fluid_records: Vec<FluidRecord<f32>> = (0..x.len())
            .map(|i| FluidRecord(std::array::from_fn(|k| if k < 3 { x[i][k] } else { (i * 8 + k) as f32 })))
            .collect();
        compare(simd, x_a, r2, &x, &fluid_records);
    }
}
