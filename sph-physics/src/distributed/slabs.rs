//! [`Slabs`]: the domain cut into slabs along one axis, one slab per rank.

/// Slabs along `axis`: rank `r` owns the particles whose coordinate `s` along the axis has
/// `cuts[r] ≤ s < cuts[r + 1]` (the first slab reaches down to `−∞`, the last up to `+∞`,
/// unless the axis is periodic, when they end at the domain's faces and the distance to a
/// slab is taken across the period too).
#[derive(Clone, Debug, PartialEq)]
pub struct Slabs {
    /// The axis the slabs are cut along.
    pub axis: usize,
    /// `size + 1` ascending cut coordinates; the first and last are the axis' extent.
    pub cuts: Vec<f64>,
    /// The period along the axis, if it is periodic.
    pub period: Option<f64>,
}

impl Slabs {
    /// Slabs along `axis` over `[lo, hi]` holding equal shares of the weighted coordinates
    /// `s` (coordinate, weight ≥ 0; sorted here): cut `k` lies midway between the last
    /// coordinate whose running weight stays below `k W/size` (`W` the total) and the next,
    /// so each slab holds a `1/size` share of the weight, to within one particle's. Without
    /// weight the slabs are of equal width.
    ///
    /// ```
    /// use sph_physics::distributed::Slabs;
    /// let mut s = vec![(0.9, 1.0), (0.1, 1.0), (0.2, 1.0), (0.3, 1.0)];
    /// let slabs = Slabs::balanced(0, 0.0, 1.0, None, 2, &mut s);
    /// assert_eq!(slabs.cuts, vec![0.0, 0.25, 1.0]);
    /// assert_eq!((slabs.owner(0.2), slabs.owner(0.3), slabs.owner(7.0)), (0, 1, 1));
    /// ```
    pub fn balanced(axis: usize, lo: f64, hi: f64, period: Option<f64>, size: usize, s: &mut [(f64, f64)]) -> Slabs {
        s.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let total: f64 = s.iter().map(|x| x.1).sum();
        let mut cuts = vec![lo];
        let (mut below, mut q) = (0.0, 0);
        for k in 1..size {
            if total <= 0.0 || s.len() < 2 {
                cuts.push(lo + (hi - lo) * k as f64 / size as f64);
                continue;
            }
            let target = total * k as f64 / size as f64;
            while q < s.len() - 1 && (below + s[q].1 <= target || q == 0) {
                below += s[q].1;
                q += 1;
            }
            cuts.push(0.5 * (s[q - 1].0 + s[q].0));
        }
        cuts.push(hi);
        Slabs { axis, cuts, period }
    }

    /// The number of slabs.
    pub fn size(&self) -> usize {
        self.cuts.len() - 1
    }

    /// The rank owning coordinate `s`.
    pub fn owner(&self, s: f64) -> usize {
        let inner = &self.cuts[1..self.size()];
        inner.partition_point(|&c| c <= s)
    }

    /// The distance along the axis from coordinate `s` to slab `r` (0 inside it), the
    /// shortest across the period on a periodic axis.
    pub fn distance(&self, s: f64, r: usize) -> f64 {
        let open = self.period.is_none();
        let lo = if r == 0 && open { f64::NEG_INFINITY } else { self.cuts[r] };
        let hi = if r + 1 == self.size() && open { f64::INFINITY } else { self.cuts[r + 1] };
        let to = |s: f64| {
            if s < lo {
                lo - s
            } else if s >= hi {
                s - hi
            } else {
                0.0
            }
        };
        match self.period {
            Some(l) => to(s).min(to(s - l)).min(to(s + l)),
            None => to(s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Slabs;

    #[test]
    fn shares_are_equal_and_every_coordinate_has_one_owner() {
        let mut s: Vec<(f64, f64)> = (0..1000).map(|i| (((i * 7919) % 1000) as f64 * 1e-3, 1.0)).collect();
        let slabs = Slabs::balanced(1, 0.0, 1.0, None, 3, &mut s);
        let mut count = [0; 3];
        for &(x, _) in &s {
            let r = slabs.owner(x);
            count[r] += 1;
            assert_eq!(slabs.distance(x, r), 0.0);
        }
        assert_eq!(count, [333, 333, 334]);
    }

    #[test]
    fn weights_move_the_cuts() {
        // ten heavy particles on the left, ten light ones on the right: the cut goes where
        // half the weight lies, not half the count
        let mut s: Vec<(f64, f64)> =
            (0..20).map(|i| (i as f64 * 0.05 + 0.025, if i < 10 { 1.0 } else { 0.25 })).collect();
        let slabs = Slabs::balanced(0, 0.0, 1.0, None, 2, &mut s);
        // weight 12.5 in all: the first 6 heavy particles hold 6 ≤ 6.25, the 7th passes it;
        // the cut lies between the 6th (0.275) and the 7th (0.325)
        assert!((slabs.cuts[1] - 0.3).abs() < 1e-12, "{:?}", slabs.cuts);
    }

    #[test]
    fn a_periodic_axis_measures_across_the_faces() {
        let mut s = vec![(0.1, 1.0), (0.4, 1.0), (0.6, 1.0), (0.9, 1.0)];
        let slabs = Slabs::balanced(0, 0.0, 1.0, Some(1.0), 2, &mut s);
        assert_eq!(slabs.cuts, vec![0.0, 0.5, 1.0]);
        assert!((slabs.distance(0.95, 0) - 0.05).abs() < 1e-12);
        assert!((slabs.distance(0.02, 1) - 0.02).abs() < 1e-12);
        let open = Slabs { period: None, ..slabs };
        assert!((open.distance(0.02, 1) - 0.48).abs() < 1e-12);
        assert_eq!(open.distance(-5.0, 0), 0.0);
    }
}
