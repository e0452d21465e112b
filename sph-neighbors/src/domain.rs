//! The simulation box and its periodic axes: [`Domain`], minimum-image displacements.

use crate::NeighborError;
use sph_kernels::prelude::*;

/// An axis-aligned box `[lo, hi]` with optional periodicity per axis.
///
/// On a periodic axis of period `L = hi − lo` the displacement between two particles is the
/// minimum image `d − L·round(d/L)` (Allen & Tildesley 1987, §1.5.2), returned by
/// [`Domain::min_image`]; physics code never handles periodicity itself. The neighbour search
/// requires the search radius to be below `L/2` on periodic axes, so that every pair has one
/// image within range.
///
/// ```
/// use sph_neighbors::Domain;
/// use glam::DVec2;
/// let d = Domain::new(DVec2::ZERO, DVec2::ONE, [true, false, false]).unwrap();
/// let r_ab = d.min_image(DVec2::new(0.9, 0.9));
/// assert!((r_ab.x - (-0.1)).abs() < 1e-12 && r_ab.y == 0.9);
/// assert_eq!(d.wrap(DVec2::new(1.25, 0.5)).x, 0.25);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain<V: SphVector> {
    lo: V,
    hi: V,
    periodic: [bool; 3],
    period: V,
    half: V,
}

impl<V: SphVector> Domain<V> {
    /// A box `[lo, hi]`; `periodic[i]` makes axis `i` periodic (entries beyond `V::DIM` are
    /// ignored).
    pub fn new(lo: V, hi: V, periodic: [bool; 3]) -> Result<Self, NeighborError> {
        let ok = (0..V::DIM).all(|i| lo.component(i) < hi.component(i)) && lo.all_finite() && hi.all_finite();
        if !ok {
            return Err(NeighborError::BadDomain { lo: format!("{lo:?}"), hi: format!("{hi:?}") });
        }
        let mut p = [false; 3];
        p[..V::DIM].copy_from_slice(&periodic[..V::DIM]);
        let period = hi - lo;
        Ok(Self { lo, hi, periodic: p, period, half: period * V::Real::of(0.5) })
    }
    /// The lower corner.
    pub fn lo(&self) -> V {
        self.lo
    }
    /// The upper corner.
    pub fn hi(&self) -> V {
        self.hi
    }
    /// Whether axis `i` is periodic.
    pub fn is_periodic(&self, axis: usize) -> bool {
        self.periodic[axis]
    }
    /// Whether any axis is periodic.
    pub fn any_periodic(&self) -> bool {
        self.periodic.iter().any(|&p| p)
    }
    /// The period `hi − lo` of each axis.
    pub fn period(&self) -> V {
        self.period
    }
    /// The minimum-image form of a displacement `d = x_a − x_b` between two points of the
    /// box: on periodic axes `d` is shifted by ±L into `[−L/2, L/2]`.
    #[inline(always)]
    pub fn min_image(&self, d: V) -> V {
        if !self.any_periodic() {
            return d;
        }
        V::from_fn(|i| self.min_image_axis(i, d.component(i)))
    }
    /// The minimum image of the component `d` of a displacement along `axis`
    /// (`axis < V::DIM`): on a periodic axis shifted by ±L into `[−L/2, L/2]`, as
    /// [`Domain::min_image`] does on every axis.
    #[inline(always)]
    pub fn min_image_axis(&self, axis: usize, d: V::Real) -> V::Real {
        if !self.periodic[axis] {
            return d;
        }
        let (l, h) = (self.period.component(axis), self.half.component(axis));
        if d > h {
            d - l
        } else if d < -h {
            d + l
        } else {
            d
        }
    }
    /// `x` wrapped into `[lo, hi)` along the periodic axes (other axes unchanged).
    pub fn wrap(&self, x: V) -> V {
        let mut a = x.to_array();
        for (i, c) in a.as_mut().iter_mut().enumerate() {
            if self.periodic[i] {
                let (lo, l) = (self.lo.component(i), self.period.component(i));
                let mut y = *c - l * ((*c - lo) / l).floor();
                if y >= lo + l {
                    y = lo; // rounding put it on the upper edge
                }
                *c = y;
            }
        }
        V::from_array(a)
    }
    /// Whether `x` lies in the closed box `[lo, hi]`.
    pub fn contains(&self, x: V) -> bool {
        (0..V::DIM).all(|i| x.component(i) >= self.lo.component(i) && x.component(i) <= self.hi.component(i))
    }
    /// Checks that a search radius is usable: positive, finite, below half every period.
    pub fn check_radius(&self, radius: f64) -> Result<(), NeighborError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(NeighborError::BadRadius { radius });
        }
        for i in 0..V::DIM {
            let period = self.period.component(i).as_f64();
            if self.periodic[i] && radius >= 0.5 * period {
                return Err(NeighborError::PeriodTooShort { axis: i, period, radius });
            }
        }
        Ok(())
    }
}

/// Checks a search radius for a strategy: positive and finite, and below half of every
/// period when a domain is given.
pub fn check_search_radius<V: SphVector>(radius: f64, domain: Option<&Domain<V>>) -> Result<(), NeighborError> {
    match domain {
        Some(d) => d.check_radius(radius),
        None if !(radius.is_finite() && radius > 0.0) => Err(NeighborError::BadRadius { radius }),
        None => Ok(()),
    }
}

/// The test [`check_positions`] applies to each position: true where it is not finite or,
/// with a domain, outside it (for a search that folds it into a pass of its own).
#[inline(always)]
pub(crate) fn bad_position<V: SphVector>(domain: Option<&Domain<V>>) -> impl Fn(&V) -> bool + Sync + '_ {
    move |p: &V| !p.all_finite() | domain.is_some_and(|d| !d.contains(*p))
}

/// Checks that every position is finite and, if a domain is given, inside it; also that
/// `ids` has one entry per particle and that the count fits a `u32` index.
pub fn check_positions<V: SphVector>(x: &[V], ids: &[u64], domain: Option<&Domain<V>>) -> Result<(), NeighborError> {
    use rayon::prelude::*;
    if ids.len() != x.len() {
        return Err(NeighborError::IdsLength { ids: ids.len(), particles: x.len() });
    }
    if x.len() > u32::MAX as usize {
        return Err(NeighborError::TooManyParticles(x.len()));
    }
    let is_bad = bad_position(domain);
    // the common case, all good, tested without an early exit ([`crate::par_any`]); the
    // first bad point is looked for only when there is one
    if !crate::par_any(x.len(), |i| is_bad(&x[i])) {
        return Ok(());
    }
    let bad = x.par_iter().enumerate().with_min_len(4096).find_first(|(_, p)| is_bad(p));
    match bad {
        None => Ok(()),
        Some((index, p)) if !p.all_finite() => {
            Err(NeighborError::NonFinitePosition { index, position: format!("{p:?}") })
        }
        Some((index, p)) => {
            let d = domain.expect("only a domain makes a finite point bad");
            Err(NeighborError::OutsideDomain {
                index,
                position: format!("{p:?}"),
                lo: format!("{:?}", d.lo()),
                hi: format!("{:?}", d.hi()),
            })
        }
    }
}
