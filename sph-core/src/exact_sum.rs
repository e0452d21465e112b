//! [`ExactSum`]: the exact sum of `f64` values, correctly rounded, whatever the order or the
//! grouping of the terms — the reduction that keeps a mean the same on any number of threads
//! or ranks.

/// The terms per batch of [`ExactSum::add_all`] (a batch's `i128` sum has 8 bits of headroom).
const BATCH: usize = 256;
/// The exponent span of a batch's fixed-point window: terms down to `2^−60` of the largest.
const SPAN: u64 = 60;
/// The biased exponents of a batch's largest term for which the window is used: its unit
/// `2^(e_max − 1075 − SPAN)` and its pieces' units up to `2^(e_max − 1075 − SPAN + 104)`
/// normal powers of two, and the batch's sum far from overflow.
const FAST_EXPONENTS: (u64, u64) = (SPAN + 53, 1900);

/// An accumulator that holds the exact sum of the `f64` values added to it, as a list of
/// non-overlapping partials in increasing magnitude (Shewchuk, "Adaptive Precision
/// Floating-Point Arithmetic and Fast Robust Geometric Predicates", Discrete Comput. Geom.
/// 18, 1997, Theorem 10 — the GROW-EXPANSION step with Knuth's TwoSum), and gives it rounded
/// to the nearest `f64` ([`ExactSum::value`], with the half-way correction of Python's
/// `math.fsum`). The rounded value of an exact sum depends on the terms only, so it is the
/// same bit for bit whatever order they are added in and however they are split between
/// accumulators that are [`ExactSum::merge`]d — across threads, or across ranks through
/// [`ExactSum::partials`] and [`ExactSum::from_partials`].
///
/// The `fsum` and `xsum` crates sum exactly too, but neither exposes its accumulator's state,
/// which a sum across ranks has to send.
///
/// Non-finite terms are summed apart (an infinity gives itself, `∞ − ∞` and NaN give NaN,
/// the same in any order). Finite terms whose partial sums overflow give a non-finite result
/// that may depend on the order (Python's `fsum` raises an error there).
///
/// ```
/// use sph_core::ExactSum;
/// let terms = [1e16, 1.0, -1e16, 0.1, 0.2];
/// let forward = ExactSum::of(terms.iter().copied()).value();
/// let backward = ExactSum::of(terms.iter().rev().copied()).value();
/// assert_eq!(forward.to_bits(), backward.to_bits());
/// assert_eq!(forward, 1.3); // 1 + 0.1 + 0.2 exactly, then rounded (a plain left-to-right sum gives 0.30000000000000004)
/// // split between two accumulators (two ranks), merged: the same bits
/// let mut a = ExactSum::of(terms[..2].iter().copied());
/// a.merge(&ExactSum::from_partials(ExactSum::of(terms[2..].iter().copied()).partials()));
/// assert_eq!(a.value().to_bits(), forward.to_bits());
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExactSum {
    /// Non-overlapping, non-zero partials in increasing magnitude; their exact sum is the
    /// sum of the finite terms.
    partials: Vec<f64>,
    /// The plain sum of the non-finite terms (0 when there were none).
    special: f64,
}

impl ExactSum {
    /// An empty sum (0).
    pub fn new() -> Self {
        Self::default()
    }

    /// The sum of `terms` ([`ExactSum::add_all`]).
    pub fn of(terms: impl IntoIterator<Item = f64>) -> Self {
        let mut s = Self::new();
        s.add_all(terms);
        s
    }

    /// Adds every term of `terms` exactly: the same exact sum as [`ExactSum::add`] term by
    /// term, without walking the partials for each term where many terms have similar
    /// magnitudes (a mean over the fluid). The terms go in batches of 256; within a batch,
    /// every finite term within `2^60` of the largest is a 53-bit integer times a power of
    /// two at or above `2^(e_max − 60 − 52)`, `e_max` the largest one's exponent, so their sum
    /// is an exact `i128` (below `2^(53 + 60 + 8) = 2^121`), which goes in as at most three exact
    /// 52-bit pieces; the other terms (much smaller ones, non-finite ones, and every term of
    /// a batch near the ends of the exponent range, where the pieces could leave it) are
    /// added one by one. The fixed-point accumulation is the "small superaccumulator" idea of
    /// Neal ("Fast exact summation using small and large superaccumulators", 2015) reduced
    /// to one `i128` window.
    pub fn add_all(&mut self, terms: impl IntoIterator<Item = f64>) {
        let mut terms = terms.into_iter();
        let mut batch = [0.0f64; BATCH];
        loop {
            let mut len = 0;
            let mut e_max = 0u64;
            for (slot, x) in batch.iter_mut().zip(terms.by_ref()) {
                *slot = x;
                len += 1;
                e_max = e_max.max((x.to_bits() >> 52) & 0x7ff);
            }
            if len == 0 {
                return;
            }
            self.add_batch(&batch[..len], e_max);
            if len < BATCH {
                return;
            }
        }
    }

    /// Adds the terms of one batch, `e_max` the largest biased exponent among them (2047
    /// for a non-finite one), as [`ExactSum::add_all`] describes.
    fn add_batch(&mut self, batch: &[f64], e_max: u64) {
        // the window's unit 2^q, q = e_max − 1075 − SPAN, kept a normal power of two and the
        // batch's sum ≤ 2^8 · 2^(e_max − 1022) finite
        if !(FAST_EXPONENTS.0..=FAST_EXPONENTS.1).contains(&e_max) {
            batch.iter().for_each(|&x| self.add(x));
            return;
        }
        let floor = e_max - SPAN;
        let mut total: i128 = 0;
        let mut windowed = false;
        for &x in batch {
            let bits = x.to_bits();
            let e = (bits >> 52) & 0x7ff;
            if e < floor {
                if x != 0.0 {
                    self.add(x);
                }
                continue;
            }
            // x = ±M 2^(e − 1075), M the 53-bit significand (e ≥ floor ≥ 1: normal)
            let m = ((bits & ((1 << 52) - 1)) | (1 << 52)) as i128;
            let scaled = m << (e - floor);
            total += if bits >> 63 == 1 { -scaled } else { scaled };
            windowed = true;
        }
        if windowed && total == 0 {
            // terms that cancel exactly: +0, as term-by-term addition leaves it (x − x = +0),
            // in place of a −0 the accumulator may hold (its sign would reach `value`)
            self.add(0.0);
        }
        // total · 2^q, q = floor − 1075, as three exact pieces of 52 bits
        let negative = total < 0;
        let mut u = total.unsigned_abs();
        let mut q = floor as i64 - 1075;
        while u != 0 {
            let piece = (u & ((1 << 52) - 1)) as f64 * f64::from_bits(((q + 1023) as u64) << 52);
            if piece != 0.0 {
                self.add(if negative { -piece } else { piece });
            }
            u >>= 52;
            q += 52;
        }
    }

    /// Adds `x` exactly.
    #[inline]
    pub fn add(&mut self, mut x: f64) {
        if !x.is_finite() {
            self.special += x;
            return;
        }
        let mut kept = 0;
        for j in 0..self.partials.len() {
            let mut y = self.partials[j];
            if x.abs() < y.abs() {
                std::mem::swap(&mut x, &mut y);
            }
            // TwoSum with |x| ≥ |y|: hi + lo = x + y exactly
            let hi = x + y;
            let lo = y - (hi - x);
            if lo != 0.0 {
                self.partials[kept] = lo;
                kept += 1;
            }
            x = hi;
        }
        self.partials.truncate(kept);
        if x != 0.0 || self.partials.is_empty() {
            self.partials.push(x);
        }
    }

    /// Adds every term of `other` exactly (the sum of both sets of terms).
    pub fn merge(&mut self, other: &ExactSum) {
        other.partials.iter().for_each(|&p| self.add(p));
        self.special += other.special;
    }

    /// The state as `f64` values (the partials, then the non-finite terms' sum), for sending
    /// to another rank: [`ExactSum::from_partials`] restores the same exact sum.
    pub fn partials(&self) -> Vec<f64> {
        let mut out = self.partials.clone();
        if self.special != 0.0 {
            out.push(self.special);
        }
        out
    }

    /// The sum of `partials` (as [`ExactSum::partials`] wrote them, or any terms).
    pub fn from_partials(partials: impl IntoIterator<Item = f64>) -> Self {
        Self::of(partials)
    }

    /// The exact sum rounded to the nearest `f64` (ties to even), as Python's `math.fsum`
    /// rounds it.
    pub fn value(&self) -> f64 {
        if self.special != 0.0 {
            return self.special + self.partials.iter().sum::<f64>();
        }
        let p = &self.partials;
        let Some(&top) = p.last() else { return 0.0 };
        let (mut hi, mut lo) = (top, 0.0);
        let mut k = p.len() - 1;
        // from the top down while the partials still fit in hi
        while k > 0 {
            let (x, y) = (hi, p[k - 1]);
            k -= 1;
            hi = x + y;
            lo = y - (hi - x);
            if lo != 0.0 {
                break;
            }
        }
        // a half-way case decided by the partials below: round away from it
        if k > 0 && ((lo < 0.0 && p[k - 1] < 0.0) || (lo > 0.0 && p[k - 1] > 0.0)) {
            let y = 2.0 * lo;
            let x = hi + y;
            if y == x - hi {
                hi = x;
            }
        }
        hi
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The exact sum of terms with exponents far apart, from an integer reference: terms
    /// that are integers times 2^-40 below 2^50 sum exactly in i128.
    fn reference(terms: &[i64]) -> f64 {
        let total: i128 = terms.iter().map(|&t| i128::from(t)).sum();
        // total · 2^-40, rounded once: i128 → f64 rounds to nearest, the scaling is exact
        (total as f64) * 2f64.powi(-40)
    }

    proptest! {
        /// Against an independent exact reference: integers in units of 2^-40, whose exact
        /// sum is an i128 rounded once.
        #[test]
        fn is_the_correctly_rounded_exact_sum(terms in prop::collection::vec(-(1i64 << 52)..(1i64 << 52), 0..200)) {
            let got = ExactSum::of(terms.iter().map(|&t| t as f64 * 2f64.powi(-40))).value();
            prop_assert_eq!(got.to_bits(), reference(&terms).to_bits());
        }

        /// The same bits in any order and any split into merged accumulators.
        #[test]
        fn is_independent_of_order_and_grouping(
            terms in prop::collection::vec(prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL, 0..100),
            cut in 0usize..100,
            seed in 0u64..1000,
        ) {
            // keep the partial sums finite
            let terms: Vec<f64> = terms.iter().map(|t| t * 1e-10).collect();
            let whole = ExactSum::of(terms.iter().copied()).value();
            let mut shuffled = terms.clone();
            // a deterministic shuffle
            let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            for i in (1..shuffled.len()).rev() {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                shuffled.swap(i, (s >> 33) as usize % (i + 1));
            }
            let cut = cut.min(shuffled.len());
            let mut a = ExactSum::of(shuffled[..cut].iter().copied());
            a.merge(&ExactSum::from_partials(ExactSum::of(shuffled[cut..].iter().copied()).partials()));
            prop_assert_eq!(a.value().to_bits(), whole.to_bits());
        }
    }

    /// Any f64 terms (the batches' window, the small terms beside it, zeros, subnormals,
    /// terms near overflow, in batches of any fill): `add_all` holds the exact sum `add`
    /// builds term by term, so its rounded value is the same bits.
    fn batched_against_one_by_one(terms: &[f64]) -> Result<(), TestCaseError> {
        let mut one = ExactSum::new();
        terms.iter().for_each(|&x| one.add(x));
        let all = ExactSum::of(terms.iter().copied());
        prop_assert_eq!(all.value().to_bits(), one.value().to_bits());
        // and the same exact sum: subtracting one from the other leaves zero
        let mut diff = all.clone();
        diff.merge(&ExactSum::from_partials(one.partials().iter().map(|p| -p)));
        prop_assert!(diff.value() == 0.0 || diff.value().is_nan());
        Ok(())
    }

    proptest! {
        #[test]
        fn batched_sums_are_the_exact_sum(
            terms in prop::collection::vec(
                prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO,
                0..700,
            ),
            scale in -300i32..300,
        ) {
            // scaled into every part of the exponent range; terms that overflow are dropped
            // (a batch with terms near overflow goes term by term, the same additions)
            let s = 2f64.powi(scale);
            let terms: Vec<f64> = terms.iter().map(|t| (t * 1e-20) * s).filter(|t| t.is_finite()).collect();
            batched_against_one_by_one(&terms)?;
        }

        /// Terms of similar magnitude (the solver's errors), the fast path's case, with a
        /// few far smaller ones.
        #[test]
        fn batched_sums_of_similar_terms_are_exact(
            terms in prop::collection::vec((1e-6f64..1e-2, prop::bool::ANY, 0u32..40), 0..1100),
        ) {
            let terms: Vec<f64> = terms
                .iter()
                .map(|&(x, neg, k)| if k == 0 { x * 1e-30 } else if neg { -x } else { x })
                .collect();
            batched_against_one_by_one(&terms)?;
        }
    }

    #[test]
    fn batched_sums_of_extreme_terms_are_exact() {
        let cases: [&[f64]; 5] = [
            &[f64::MAX, -f64::MAX, 1.0, 5e-324],
            &[1e300, 1e300, -1e300, 1e-300, 3.0],
            &[5e-324; 300],
            &[f64::INFINITY, 1.0, 2.0],
            &[1.0, f64::NAN],
        ];
        for terms in cases {
            let mut one = ExactSum::new();
            terms.iter().for_each(|&x| one.add(x));
            let all = ExactSum::of(terms.iter().copied()).value();
            assert!(all.to_bits() == one.value().to_bits() || (all.is_nan() && one.value().is_nan()), "{terms:?}");
        }
        // terms that cancel after a −0: +0, as term by term (the sign of an exact zero)
        let mut s = ExactSum::new();
        s.add(-0.0);
        s.add_all([1.0, -1.0]);
        assert_eq!(s.value().to_bits(), 0.0f64.to_bits());
        let mut s = ExactSum::new();
        s.add_all([-0.0; 300]);
        assert_eq!(s.value().to_bits(), (-0.0f64).to_bits(), "only −0 terms: −0, as term by term");
        // batches whose largest term sits at the window's ends (biased exponents 113 and 1900)
        for e_max in [113u64, 1900] {
            let top = f64::from_bits(e_max << 52);
            let terms: Vec<f64> = (0..600u64)
                .map(|k| top * (1.0 - k as f64 / 1024.0) * if k % 3 == 0 { -1.0 } else { 1.0 })
                .chain([top * 2f64.powi(-59), top * 2f64.powi(-61), f64::from_bits(1)])
                .collect();
            let mut one = ExactSum::new();
            terms.iter().for_each(|&x| one.add(x));
            assert_eq!(ExactSum::of(terms.iter().copied()).value().to_bits(), one.value().to_bits(), "e_max {e_max}");
        }
        // 1000 × 0.1 over four batches: 1000 · fl(0.1) = 100 + 5.55e-15, correctly rounded 100
        assert_eq!(ExactSum::of((0..1000).map(|_| 0.1)).value(), 100.0);
    }

    #[test]
    fn rounds_half_way_cases_by_the_terms_below() {
        // 1e16 + 1 is half-way between two doubles; the 1e-16 below decides it upwards
        assert_eq!(ExactSum::of([1e-16, 1.0, 1e16]).value(), 1.0000000000000002e16);
        assert_eq!(ExactSum::of([1e100, 1.0, -1e100]).value(), 1.0);
        assert_eq!(ExactSum::of((0..10).map(|_| 0.1)).value(), 1.0);
        assert_eq!(ExactSum::new().value(), 0.0);
    }

    #[test]
    fn non_finite_terms_give_the_non_finite_sum() {
        assert_eq!(ExactSum::of([1.0, f64::INFINITY]).value(), f64::INFINITY);
        assert!(ExactSum::of([f64::INFINITY, 2.0, f64::NEG_INFINITY]).value().is_nan());
        assert!(ExactSum::of([f64::NAN, 1.0]).value().is_nan());
        let mut a = ExactSum::of([f64::INFINITY]);
        a.merge(&ExactSum::from_partials(ExactSum::of([f64::NEG_INFINITY]).partials()));
        assert!(a.value().is_nan());
    }
}
