//! [`CellGrid`]: a uniform cell list built by a counting sort each update.

use crate::domain::check_search_radius;
use crate::search::{OrderKeys, in_subset, within};
use crate::{Domain, Neighbor, NeighborError, NeighborSearch, QueryCache, UpdateInfo, check_positions};
use rayon::prelude::*;
use sph_kernels::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// The cell-linked list of Hockney & Eastwood 1988 (§8-4) as used by SPH codes (Monaghan
/// 1992 §8; DualSPHysics' `JCellDiv`): uniform cells of edge ≥ the search radius, so the
/// neighbours of a point lie in its own and the 3^d adjacent cells.
///
/// Particles are binned by a counting sort into flat arrays (no `Vec` per cell, no hashing):
/// `cell_start[c]..cell_start[c+1]` are the slots of cell `c`, and each slot holds the
/// particle's original index and a copy of its position, kept by axis (one array of x, one of
/// y, one of z: structure of arrays), so a query streams contiguous memory and screens eight
/// candidates at once in SIMD registers. Cells are numbered with x fastest, so the three cells
/// of a stencil row are one contiguous slot range. Rebuilt on every
/// [`NeighborSearch::update`]; memory is O(N) plus one `u32` per cell, and the number of cells is capped at `2N + 64` (cells grow beyond the radius
/// for very sparse or clustered sets, which stays correct; the kd-tree serves those better).
///
/// ```
/// use sph_neighbors::{CellGrid, NeighborSearch};
/// use glam::DVec2;
/// let x = [DVec2::new(0.0, 0.0), DVec2::new(0.5, 0.0), DVec2::new(2.0, 0.0)];
/// let mut grid = CellGrid::new(1.0, None).unwrap();
/// grid.update(&x, &[0, 1, 2]).unwrap();
/// let mut out = Vec::new();
/// grid.neighbors(0, &x, &mut out);
/// let js: Vec<u32> = out.iter().map(|n| n.j).collect();
/// assert_eq!(js, vec![0, 1]); // itself and particle 1, sorted by id
/// ```
#[derive(Clone, Debug)]
pub struct CellGrid<V: SphVector> {
    radius: V::Real,
    domain: Option<Domain<V>>,
    origin: [f64; 3],
    inv_edge: [f64; 3],
    dims: [usize; 3],
    cell_start: Vec<u32>,
    order: Vec<u32>,
    /// The slots' positions by axis (`xs[c][slot]`, `c < V::DIM`), each followed by
    /// [`LANES`] zeros so that a screen may read a whole set of lanes past a run's end.
    xs: [Vec<V::Real>; 3],
    ids: OrderKeys,
    cell_of: Vec<u32>,
    cursor: Vec<u32>,
    /// This rebuild's number, unique in the process ([`BUILDS`]): what tells a
    /// [`QueryCache`] that its candidates are stale.
    build: u64,
    /// The SIMD screen where it runs (3D `f32` on an AVX-512 CPU), detected once here; used
    /// where no axis is periodic.
    simd: Option<crate::simd_screen::Avx512Screen>,
}

/// How a screen treats displacements: the SIMD screen's token where it runs and no axis is
/// periodic (else `None`), and the minimum image by axis (the identity without periodic
/// axes) for the portable screen.
type Screen<'i, F> = (Option<crate::simd_screen::Avx512Screen>, &'i F);

/// The rebuilds of all grids so far (each takes the next number as its [`CellGrid::build`]).
static BUILDS: AtomicU64 = AtomicU64::new(0);

/// The slots' positions by axis and their particle indices: a grid's own arrays, or a
/// [`QueryCache`]'s gathered copy of one stencil's.
#[derive(Clone, Copy)]
pub(crate) struct Slots<'a, R> {
    pub(crate) xs: [&'a [R]; 3],
    pub(crate) order: &'a [u32],
}

/// The slots [`CellGrid::screen`] tests at a time (its array of kept slots has
/// [`SCREEN_SLACK`] more places).
const SCREEN: usize = 64;

/// The places past [`SCREEN`] in the screen's array of kept slots: the portable screen
/// writes [`LANES`] at a time from the count so far, the SIMD one ([`crate::simd_screen`])
/// sixteen.
const SCREEN_SLACK: usize = 16;

/// The candidates [`CellGrid::screen`] tests together: two SSE registers of f32, four of f64
/// (the compiler's vectorisation of the lane loops of the portable screen; the AVX-512 one,
/// [`crate::simd_screen`], takes sixteen).
pub(crate) const LANES: usize = 8;

/// For each mask `m` of [`LANES`] bits, the set lanes in ascending order (the rest 0): the
/// left-pack table of [`CellGrid::screen`].
static COMPRESS: [[u8; LANES]; 1 << LANES] = compress_table();

/// The number of set bits of each mask of [`LANES`] bits (a table: the target's baseline has
/// no `popcnt` instruction).
static POPCOUNT: [u8; 1 << LANES] = popcount_table();

/// Builds [`POPCOUNT`].
const fn popcount_table() -> [u8; 1 << LANES] {
    let mut t = [0u8; 1 << LANES];
    let mut m = 0;
    while m < 1 << LANES {
        t[m] = (m as u32).count_ones() as u8;
        m += 1;
    }
    t
}

/// Builds [`COMPRESS`].
const fn compress_table() -> [[u8; LANES]; 1 << LANES] {
    let mut t = [[0u8; LANES]; 1 << LANES];
    let mut m = 0;
    while m < 1 << LANES {
        let (mut k, mut l) = (0, 0);
        while l < LANES {
            if (m >> l) & 1 == 1 {
                t[m][k] = l as u8;
                k += 1;
            }
            l += 1;
        }
        m += 1;
    }
    t
}

/// Up to three distinct cell indices along one axis, and for each the squared gap between the
/// query point and the cell's slab along that axis (0 for its own cell; what lets
/// [`CellGrid::for_each_run`] drop the stencil's cells that lie wholly beyond the radius).
#[derive(Clone, Copy)]
struct AxisCells {
    cells: [usize; 3],
    gap2: [f64; 3],
    len: usize,
}

/// The runs of slots of a 3^d stencil ([`CellGrid::stencil_runs`]): at most 3^(d−1) rows of
/// merged x cells, more only where a periodic x axis splits a row (27 at most in 3D).
struct StencilRuns {
    runs: [(u32, u32); 27],
    len: usize,
}

impl StencilRuns {
    /// The slot ranges.
    #[inline(always)]
    fn iter(&self) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        self.runs[..self.len].iter().map(|&(s, e)| s as usize..e as usize)
    }
}

impl<V: SphVector> CellGrid<V> {
    /// A grid for search radius `radius` over an optional (periodic) domain. Without a domain
    /// the grid spans the particles' bounding box at each update.
    pub fn new(radius: V::Real, domain: Option<Domain<V>>) -> Result<Self, NeighborError> {
        check_search_radius(radius.as_f64(), domain.as_ref())?;
        Ok(Self {
            radius,
            domain,
            origin: [0.0; 3],
            inv_edge: [0.0; 3],
            dims: [1; 3],
            cell_start: Vec::new(),
            order: Vec::new(),
            xs: [Vec::new(), Vec::new(), Vec::new()],
            ids: OrderKeys::default(),
            cell_of: Vec::new(),
            cursor: Vec::new(),
            build: 0,
            simd: crate::simd_screen::Avx512Screen::detect::<V::Real>(V::DIM),
        })
    }

    /// The number of cells along each axis (1 for axes beyond `V::DIM`).
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    fn periodic(&self, axis: usize) -> bool {
        self.domain.is_some_and(|d| d.is_periodic(axis))
    }

    /// Chooses origin, cell edges and cell counts for positions `x`.
    fn layout(&mut self, x: &[V]) {
        // Cells are a little wider than the radius, so that rounding in the cell coordinate
        // (done in f64) and in the distance test (done in V::Real, ~1e-7 relative in f32) can
        // never put a pair closer than the radius two cells apart.
        let r = self.radius.as_f64() * (1.0 + 1e-5);
        // bounding box (parallel min/max)
        let (lo, hi) = x
            .par_iter()
            .with_min_len(4096)
            .fold(
                || ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
                |(mut lo, mut hi), p| {
                    for i in 0..V::DIM {
                        let c = p.component(i).as_f64();
                        lo[i] = lo[i].min(c);
                        hi[i] = hi[i].max(c);
                    }
                    (lo, hi)
                },
            )
            .reduce(
                || ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
                |(l1, h1), (l2, h2)| {
                    (std::array::from_fn(|i| l1[i].min(l2[i])), std::array::from_fn(|i| h1[i].max(h2[i])))
                },
            );
        let mut origin = [0.0f64; 3];
        let mut edge = [r; 3];
        let mut dims = [1usize; 3];
        for i in 0..V::DIM {
            if self.periodic(i) {
                let d = self.domain.expect("periodic implies a domain");
                let l = d.period().component(i).as_f64();
                origin[i] = d.lo().component(i).as_f64();
                dims[i] = ((l / r).floor() as usize).max(1);
                edge[i] = l / dims[i] as f64;
            } else if x.is_empty() {
                dims[i] = 1;
            } else {
                origin[i] = lo[i];
                dims[i] = ((hi[i] - lo[i]) / r).floor() as usize + 1;
            }
        }
        // cap the number of cells for sparse or clustered sets by growing the cells
        let cap = 2 * x.len() + 64;
        while dims.iter().map(|&n| n as f64).product::<f64>() > cap as f64 {
            for i in 0..V::DIM {
                if self.periodic(i) {
                    dims[i] = (dims[i] / 2).max(1);
                    let l = self.domain.expect("periodic implies a domain").period().component(i).as_f64();
                    edge[i] = l / dims[i] as f64;
                } else {
                    edge[i] *= 2.0;
                    dims[i] = ((hi[i] - lo[i]) / edge[i]).floor() as usize + 1;
                }
            }
        }
        self.origin = origin;
        self.inv_edge = std::array::from_fn(|i| 1.0 / edge[i]);
        self.dims = dims;
    }

    /// The cell coordinate `t` of `p` along `axis` (`axis < V::DIM`), in cell edges from the
    /// origin: the particle bins into cell `⌊t⌋`.
    #[inline(always)]
    fn coord(&self, p: V, axis: usize) -> f64 {
        (p.component(axis).as_f64() - self.origin[axis]) * self.inv_edge[axis]
    }

    /// The raw (unclamped) cell of cell coordinate `t` along `axis`: −1 below the grid, `dims`
    /// above it.
    #[inline(always)]
    fn raw_cell(&self, t: f64, axis: usize) -> i64 {
        if t < 0.0 { -1 } else { (t as i64).min(self.dims[axis] as i64) }
    }

    /// The raw (unclamped) cell coordinate of `p` along `axis`: −1 below the grid, `dims`
    /// above it.
    #[inline(always)]
    fn raw_coord(&self, p: V, axis: usize) -> i64 {
        if axis >= V::DIM {
            return 0;
        }
        self.raw_cell(self.coord(p, axis), axis)
    }

    /// The cell of a particle inside the grid (clamped onto the edge cells).
    #[inline(always)]
    fn cell_of_point(&self, p: V) -> usize {
        let c = |axis: usize| self.raw_coord(p, axis).clamp(0, self.dims[axis] as i64 - 1) as usize;
        (c(2) * self.dims[1] + c(1)) * self.dims[0] + c(0)
    }

    /// The distinct cells along `axis` within one cell of `p`'s, ascending, with their gaps.
    ///
    /// The gap of cell `k` is `max(0, k − t, t − (k + 1))` cell edges, `t` being `p`'s cell
    /// coordinate: the distance from `p` to the cell's slab along the axis, computed with the
    /// same `t` that binned the particles (so a particle of cell `k` is at least that far from
    /// `p` along the axis). On a periodic axis the neighbour cells sit one cell to either
    /// side; with three cells or fewer they are all listed with gap 0.
    #[inline(always)]
    fn axis_cells(&self, axis: usize, p: V) -> AxisCells {
        let mut out = AxisCells { cells: [0; 3], gap2: [0.0; 3], len: 0 };
        if axis >= V::DIM {
            out.len = 1;
            return out;
        }
        let n = self.dims[axis] as i64;
        let t = self.coord(p, axis);
        let c = self.raw_cell(t, axis);
        let edge = 1.0 / self.inv_edge[axis];
        let gap2 = |lo: f64| {
            let g = (lo - t).max(t - (lo + 1.0)).max(0.0) * edge;
            g * g
        };
        if self.periodic(axis) {
            if n <= 3 {
                for k in 0..n as usize {
                    out.cells[k] = k;
                }
                out.len = n as usize;
            } else {
                let c = c.clamp(0, n - 1);
                let mut v = [-1i64, 0, 1].map(|o| ((c + o).rem_euclid(n) as usize, gap2((c + o) as f64)));
                v.sort_unstable_by_key(|&(k, _)| k);
                out.cells = v.map(|(k, _)| k);
                out.gap2 = v.map(|(_, g)| g);
                out.len = 3;
            }
        } else {
            let (lo, hi) = ((c - 1).max(0), (c + 1).min(n - 1));
            let mut k = lo;
            while k <= hi {
                out.cells[out.len] = k as usize;
                out.gap2[out.len] = gap2(k as f64);
                out.len += 1;
                k += 1;
            }
        }
        out
    }

    /// The runs of slots of the 3^d stencil around `p`, collected once for a caller that walks
    /// them twice (first to size its output, then to fill it).
    #[inline(always)]
    fn stencil_runs(&self, p: V) -> StencilRuns {
        let mut out = StencilRuns { runs: [(0, 0); 27], len: 0 };
        self.for_each_run(p, |range| {
            out.runs[out.len] = (range.start as u32, range.end as u32);
            out.len += 1;
        });
        out
    }

    /// Calls `f(slot_range)` for every run of slots in the 3^d stencil around `p`, leaving out
    /// the cells whose box lies wholly beyond the radius of `p` (the sum of their squared gaps
    /// along the three axes above `(1.001 r)²`; the margin covers the rounding of the distance
    /// test in `V::Real`). With cells of edge `r`, 20.6 of the 27 cells of a 3D stencil are
    /// kept on average (`1 + 6 + 12 π/4 + 8 π/6`, a point uniform in its cell): a quarter
    /// drop out.
    #[inline(always)]
    fn for_each_run(&self, p: V, f: impl FnMut(std::ops::Range<usize>)) {
        let reach = self.radius.as_f64() * 1.001;
        self.for_each_run_within(p, reach * reach, f);
    }

    /// [`CellGrid::for_each_run`] with the cells beyond `reach2` (squared) left out: all 3^d
    /// with `f64::INFINITY`.
    #[inline(always)]
    fn for_each_run_within(&self, p: V, reach2: f64, mut f: impl FnMut(std::ops::Range<usize>)) {
        if self.order.is_empty() {
            return;
        }
        let xs = self.axis_cells(0, p);
        let ys = self.axis_cells(1, p);
        let zs = self.axis_cells(2, p);
        for (&z, &gz) in zs.cells[..zs.len].iter().zip(&zs.gap2) {
            for (&y, &gy) in ys.cells[..ys.len].iter().zip(&ys.gap2) {
                let gyz = gz + gy;
                if gyz > reach2 {
                    continue;
                }
                let base = (z * self.dims[1] + y) * self.dims[0];
                // merge consecutive kept x cells into one contiguous slot range
                let mut k = 0;
                while k < xs.len {
                    if gyz + xs.gap2[k] > reach2 {
                        k += 1;
                        continue;
                    }
                    let first = xs.cells[k];
                    let mut last = first;
                    while k + 1 < xs.len && xs.cells[k + 1] == last + 1 && gyz + xs.gap2[k + 1] <= reach2 {
                        k += 1;
                        last += 1;
                    }
                    k += 1;
                    let (s, e) = (self.cell_start[base + first] as usize, self.cell_start[base + last + 1] as usize);
                    if s < e {
                        f(s..e);
                    }
                }
            }
        }
    }

    /// Calls `f(j)` for every particle `j` in the stencil cells around `p` (a superset of the
    /// neighbours within the grid radius of `p`), in slot order.
    #[inline(always)]
    pub(crate) fn for_each_candidate(&self, p: V, mut f: impl FnMut(u32)) {
        self.for_each_run(p, |range| self.order[range].iter().for_each(|&j| f(j)));
    }

    /// The position held in `slot`, with its minimum image taken from `p` by `image`:
    /// `image(c, p_c − x_c)` on each axis `c`.
    #[inline(always)]
    fn displacement(&self, pc: &[V::Real; 3], slot: usize, image: &impl Fn(usize, V::Real) -> V::Real) -> V {
        V::from_fn(|c| image(c, pc[c] - self.xs[c][slot]))
    }

    /// The grid's own slots.
    #[inline(always)]
    fn slots(&self) -> Slots<'_, V::Real> {
        Slots { xs: [&self.xs[0], &self.xs[1], &self.xs[2]], order: &self.order }
    }

    /// The screen of a run of at most [`SCREEN`] slots `run` of `slots` around the point of
    /// components `pc`: writes the slots whose `|p − x_b|² < r2` (minimum image by `image` on
    /// each axis) to `kept_slots`, in slot order, and returns how many. [`LANES`] slots at a
    /// time:
    /// 1. the squared distances of all lanes (summed over the axes in order, as
    ///    `length_squared` does, so each is the same number as `(p − x_b).length_squared()`),
    ///    the lanes past the run's end masked out (the arrays are padded, so they may be read);
    /// 2. the lanes within the radius as the bits of a mask `m`;
    /// 3. the compaction without a branch: [`COMPRESS`]`[m]` lists the set lanes in order,
    ///    all [`LANES`] entries are written from the next free place, and the place advances
    ///    by the number of set bits (the left-pack of Lemire's and others' SIMD filters,
    ///    here with a 256-entry table).
    ///
    /// In 3D `f32` without periodic axes on a CPU with AVX-512 (the grid's token, `simd`,
    /// which its callers pass only where `image` is the identity), [`crate::simd_screen`]
    /// does the same test sixteen slots at a time, with the same result.
    #[inline(always)]
    fn screen(
        slots: Slots<'_, V::Real>,
        pc: &[V::Real; 3],
        r2: V::Real,
        run: std::ops::Range<usize>,
        kept_slots: &mut [u32; SCREEN + SCREEN_SLACK],
        (simd, image): Screen<'_, impl Fn(usize, V::Real) -> V::Real>,
    ) -> usize {
        debug_assert!(run.len() <= SCREEN);
        if let Some(simd) = simd {
            return simd.screen(slots.xs, pc, r2, run, kept_slots);
        }
        let n8 = run.len().div_ceil(LANES) * LANES;
        let lanes = run.start..run.start + n8;
        let mut d2 = [V::Real::zero(); SCREEN];
        let d2 = &mut d2[..n8];
        // 1. squared distances: a loop the compiler vectorises
        let x0 = &slots.xs[0][lanes.clone()];
        match V::DIM {
            1 => {
                for (d2, &a) in d2.iter_mut().zip(x0) {
                    let d = image(0, pc[0] - a);
                    *d2 = d * d;
                }
            }
            2 => {
                let x1 = &slots.xs[1][lanes];
                for ((d2, &a), &b) in d2.iter_mut().zip(x0).zip(x1) {
                    let (d0, d1) = (image(0, pc[0] - a), image(1, pc[1] - b));
                    *d2 = d0 * d0 + d1 * d1;
                }
            }
            _ => {
                let (x1, x2) = (&slots.xs[1][lanes.clone()], &slots.xs[2][lanes]);
                for (((d2, &a), &b), &c) in d2.iter_mut().zip(x0).zip(x1).zip(x2) {
                    let (d0, d1, d2_) = (image(0, pc[0] - a), image(1, pc[1] - b), image(2, pc[2] - c));
                    *d2 = d0 * d0 + d1 * d1 + d2_ * d2_;
                }
            }
        }
        // 2.–3. the mask of each set of lanes and its left-pack
        let mut kept = 0;
        for (i, lanes) in d2.chunks_exact(LANES).enumerate() {
            let mut m = 0usize;
            for (l, &d2) in lanes.iter().enumerate() {
                m |= usize::from(d2 < r2) << l;
            }
            m &= (1usize << (run.len() - i * LANES).min(LANES)) - 1;
            let base = (run.start + i * LANES) as u32;
            let dst: &mut [u32; LANES] = (&mut kept_slots[kept..kept + LANES]).try_into().expect("room for LANES");
            for (d, &l) in dst.iter_mut().zip(&COMPRESS[m]) {
                *d = base + u32::from(l);
            }
            kept += usize::from(POPCOUNT[m]);
        }
        kept
    }

    /// Calls `f(kept slots)` for the slots of `runs` of `slots` within `sqrt(r2)` of the
    /// point of components `pc`, [`SCREEN`] candidates at a time ([`CellGrid::screen`]), in
    /// slot order.
    #[inline(always)]
    fn for_each_kept(
        slots: Slots<'_, V::Real>,
        pc: &[V::Real; 3],
        r2: V::Real,
        runs: impl Iterator<Item = std::ops::Range<usize>>,
        image: Screen<'_, impl Fn(usize, V::Real) -> V::Real>,
        mut f: impl FnMut(&[u32]),
    ) {
        let mut kept_slots = [0u32; SCREEN + SCREEN_SLACK];
        for range in runs {
            let mut s = range.start;
            while s < range.end {
                let e = (s + SCREEN).min(range.end);
                let kept = Self::screen(slots, pc, r2, s..e, &mut kept_slots, image);
                f(&kept_slots[..kept]);
                s = e;
            }
        }
    }

    /// Appends the [`Neighbor`] records of the `kept` slots of `slots` around the point of
    /// components `pc` to `out`: `r_ab` with its minimum image by `image`, and `|r_ab|²` (the
    /// caller takes the roots).
    #[inline(always)]
    fn record(
        slots: Slots<'_, V::Real>,
        pc: &[V::Real; 3],
        kept: &[u32],
        image: &impl Fn(usize, V::Real) -> V::Real,
        out: &mut Vec<Neighbor<V>>,
    ) {
        let [x0, x1, x2] = slots.xs;
        let d = |k: u32| {
            let k = k as usize;
            V::from_fn(|c| {
                let x = match c {
                    0 => x0[k],
                    1 => x1[k],
                    _ => x2[k],
                };
                image(c, pc[c] - x)
            })
        };
        out.reserve(kept.len());
        for &k in kept {
            let d = d(k);
            out.push(Neighbor { j: slots.order[k as usize], r_ab: d, r: d.length_squared() });
        }
    }

    /// The components of `p` on the grid's axes (0 beyond `V::DIM`).
    #[inline(always)]
    fn components(p: V) -> [V::Real; 3] {
        std::array::from_fn(|c| if c < V::DIM { p.component(c) } else { V::Real::zero() })
    }

    /// The minimum image of the component `d` of a displacement along `axis`.
    #[inline(always)]
    fn image_axis(&self, axis: usize, d: V::Real) -> V::Real {
        match &self.domain {
            Some(dom) => dom.min_image_axis(axis, d),
            None => d,
        }
    }

    /// The indices of the particles in the stencil cells around `p` that lie within
    /// `sqrt(r2)` of it (minimum image on periodic axes), in slot order, into `out` (cleared
    /// first). `p` is used as given (not wrapped into a periodic domain): a position from the
    /// last update, as the stored list's rebuild passes. Branch-free, as the stored list's
    /// query is (`filter_list` in `stored.rs`): every candidate is written at the next free
    /// slot, and the slot advances only when the candidate is within the radius. Of the
    /// stencil's cells (edge at least the grid radius r) only a ball's share is within r
    /// (4π/81 ≈ 16% of the 27 cells in 3D, ≈ 20% of the 20.6 left after the far ones are
    /// skipped), in no predictable pattern, so a branch on the test mispredicts often.
    ///
    /// Only the indices in `subset` are kept. The candidates come from `cache`
    /// ([`CellGrid::gather_in`]), refilled when `p` lies in another cell than the last
    /// query's or the subset differs.
    #[inline(always)]
    pub(crate) fn indices_within(
        &self,
        p: V,
        r2: V::Real,
        subset: std::ops::Range<usize>,
        out: &mut Vec<u32>,
        cache: &mut QueryCache<V>,
    ) {
        self.gather_in(p, cache, subset);
        let slots = cache.slots();
        let pc = Self::components(p);
        out.clear();
        let push = |out: &mut Vec<u32>, kept: &[u32]| out.extend(kept.iter().map(|&k| slots.order[k as usize]));
        let runs = std::iter::once(0..slots.order.len());
        if self.any_periodic() {
            Self::for_each_kept(slots, &pc, r2, runs, (None, &|c, d| self.image_axis(c, d)), |kept| push(out, kept));
        } else {
            Self::for_each_kept(slots, &pc, r2, runs, (self.simd, &|_, d| d), |kept| push(out, kept));
        }
    }

    /// Fills `cache` with the candidates of the whole 3^d stencil around `p` (no cell left
    /// out: the copy serves every point of `p`'s cell), unless it holds them already from
    /// this rebuild. The stencil depends only on the cell (its raw coordinates, which also
    /// tell the points beyond the grid's edge cells apart), so that is the key.
    ///
    /// The copy holds the stencil's ≈ 27 × 7.9 candidates for 33 neighbours in 3D, against
    /// ≈ 162 in the pruned runs of [`CellGrid::for_each_run`]: a third more to screen, in one
    /// run instead of about eight, with the stencil computed once per cell instead of once
    /// per particle.
    #[inline(always)]
    fn gather(&self, p: V, cache: &mut QueryCache<V>) {
        self.gather_in(p, cache, 0..u32::MAX as usize);
    }

    /// [`CellGrid::gather`] of only the candidates whose index lies in `subset` (the key
    /// holds the subset too): for a wall particle's query of its fluid neighbours the copy
    /// holds the fluid of its stencil, often nothing, and the screen has that little to do.
    #[inline(always)]
    fn gather_in(&self, p: V, cache: &mut QueryCache<V>, subset: std::ops::Range<usize>) {
        let key = [0, 1, 2].map(|c| self.raw_coord(p, c));
        let (lo, hi) = (subset.start.min(u32::MAX as usize) as u32, subset.end.min(u32::MAX as usize) as u32);
        if cache.build == self.build && cache.key == key && cache.subset == (lo, hi) {
            return;
        }
        cache.build = self.build;
        cache.key = key;
        cache.subset = (lo, hi);
        cache.order.clear();
        for xs in &mut cache.xs {
            xs.clear();
        }
        let all = (lo, hi) == (0, u32::MAX);
        self.for_each_run_within(p, f64::INFINITY, |range| {
            if all {
                cache.order.extend_from_slice(&self.order[range.clone()]);
                for c in 0..V::DIM {
                    cache.xs[c].extend_from_slice(&self.xs[c][range.clone()]);
                }
                return;
            }
            for slot in range.filter(|&slot| (lo..hi).contains(&self.order[slot])) {
                cache.order.push(self.order[slot]);
                for c in 0..V::DIM {
                    cache.xs[c].push(self.xs[c][slot]);
                }
            }
        });
        for xs in cache.xs.iter_mut().take(V::DIM) {
            xs.extend_from_slice(&[V::Real::zero(); LANES]);
        }
    }

    /// Whether any axis is periodic (so that displacements need [`CellGrid::min_image`]).
    #[inline(always)]
    pub(crate) fn any_periodic(&self) -> bool {
        self.domain.as_ref().is_some_and(|d| d.any_periodic())
    }

    #[inline(always)]
    pub(crate) fn min_image(&self, d: V) -> V {
        match &self.domain {
            Some(dom) => dom.min_image(d),
            None => d,
        }
    }

    /// The domain, if any.
    pub fn domain(&self) -> Option<Domain<V>> {
        self.domain
    }

    /// The particles within the radius of `p`, sorted by id, in two passes over the 3^d
    /// stencil's runs of slots ([`CellGrid::screen_and_record`]).
    #[inline(always)]
    fn query(&self, p: V, out: &mut Vec<Neighbor<V>>) {
        let p = self.domain.map_or(p, |d| d.wrap(p));
        let runs = self.stencil_runs(p);
        self.screen_and_record(self.slots(), p, runs.iter(), out);
    }

    /// [`CellGrid::query`] over the candidates held in `cache` ([`CellGrid::gather`]): the
    /// same list, bit for bit (the same set, the same operations on the same copies of the
    /// positions, the same sort).
    #[inline(always)]
    fn query_cached(&self, p: V, out: &mut Vec<Neighbor<V>>, cache: &mut QueryCache<V>) {
        let p = self.domain.map_or(p, |d| d.wrap(p));
        self.gather(p, cache);
        let slots = cache.slots();
        self.screen_and_record(slots, p, std::iter::once(0..slots.order.len()), out);
    }

    /// [`CellGrid::query_subset`] over the candidates in `subset` held in `cache`
    /// ([`CellGrid::gather_in`]): the same list, bit for bit.
    #[inline(always)]
    fn query_subset_cached(
        &self,
        p: V,
        out: &mut Vec<Neighbor<V>>,
        subset: std::ops::Range<usize>,
        cache: &mut QueryCache<V>,
    ) {
        let p = self.domain.map_or(p, |d| d.wrap(p));
        self.gather_in(p, cache, subset);
        let slots = cache.slots();
        self.screen_and_record(slots, p, std::iter::once(0..slots.order.len()), out);
    }

    /// The particles of `runs` of `slots` within the radius of `p` (wrapped), sorted by id,
    /// into `out` (cleared first), in two passes:
    /// 1. the screen ([`CellGrid::screen`]): `|p − x_b|²` against `r²` for [`LANES`]
    ///    candidates at once, the slots within the radius written to a small array on the
    ///    stack without a branch (one 4-byte store per candidate);
    /// 2. the record: for the kept slots only (about one candidate in five in 3D), the
    ///    displacement again (the same operations, so the same bits) and `|r_ab|`, pushed
    ///    as a [`Neighbor`].
    ///
    /// One scalar pass that writes every candidate's whole record (20 bytes in 3D f32) and
    /// advances past the kept ones took 665 ns per particle on 1M random 3D points
    /// (`examples/timing`, one thread); see docs/performance.md, "Neighbour search".
    #[inline(always)]
    fn screen_and_record(
        &self,
        slots: Slots<'_, V::Real>,
        p: V,
        runs: impl Iterator<Item = std::ops::Range<usize>>,
        out: &mut Vec<Neighbor<V>>,
    ) {
        let r2 = self.radius * self.radius;
        let pc = Self::components(p);
        out.clear();
        if self.any_periodic() {
            let image = |c, d| self.image_axis(c, d);
            Self::for_each_kept(slots, &pc, r2, runs, (None, &image), |kept| {
                Self::record(slots, &pc, kept, &image, out)
            });
        } else {
            let image = |_, d| d;
            Self::for_each_kept(slots, &pc, r2, runs, (self.simd, &image), |kept| {
                Self::record(slots, &pc, kept, &image, out)
            });
        }
        // the roots in a loop of their own: independent, so they overlap (taken in the loop
        // that pushes the records, each push waited for its root: 20% slower)
        for n in out.iter_mut() {
            n.r = n.r.sqrt();
        }
        self.ids.sort(out);
    }

    /// The particles within the radius of `p` whose index lies in `subset`, sorted by id:
    /// the index tested first, the distance only for those that pass, as the stored list does
    /// for its subsets. There most candidates fail the cheap index test (a wall's fluid-only
    /// query), and writing each of them, as [`CellGrid::query`] does, costs more than the
    /// branch.
    #[inline(always)]
    fn query_subset(&self, p: V, out: &mut Vec<Neighbor<V>>, subset: std::ops::Range<usize>) {
        out.clear();
        let p = self.domain.map_or(p, |d| d.wrap(p));
        let r2 = self.radius * self.radius;
        let periodic = self.any_periodic();
        let keep = in_subset(subset);
        let pc = Self::components(p);
        self.for_each_run(p, |range| {
            let slots = range.clone().zip(&self.order[range]);
            if periodic {
                let image = |c, d| self.image_axis(c, d);
                out.extend(
                    slots.filter_map(|(k, &j)| keep(j).then(|| within(j, self.displacement(&pc, k, &image), r2))?),
                );
            } else {
                let image = |_, d| d;
                out.extend(
                    slots.filter_map(|(k, &j)| keep(j).then(|| within(j, self.displacement(&pc, k, &image), r2))?),
                );
            }
        });
        self.ids.sort(out);
    }

    /// The ordering keys given to the last update, by particle index.
    pub(crate) fn keys(&self) -> &OrderKeys {
        &self.ids
    }

    /// Rebuilds from positions already checked by the caller.
    pub(crate) fn rebuild_checked(&mut self, x: &[V], ids: &[u64]) {
        self.layout(x);
        let n_cells = self.dims.iter().product::<usize>();
        let mut cell_of = std::mem::take(&mut self.cell_of);
        cell_of.resize(x.len(), 0);
        let this = &*self;
        cell_of
            .par_iter_mut()
            .zip(x.par_iter())
            .with_min_len(4096)
            .for_each(|(c, p)| *c = this.cell_of_point(*p) as u32);
        // counting sort: histogram, exclusive prefix sum, stable scatter
        self.cell_start.clear();
        self.cell_start.resize(n_cells + 1, 0);
        for &c in &cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..n_cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.cell_start[..n_cells]);
        self.order.resize(x.len(), 0);
        for (c, xs) in self.xs.iter_mut().enumerate() {
            xs.clear();
            xs.resize(if c < V::DIM { x.len() + LANES } else { 0 }, V::Real::zero());
        }
        for (i, &c) in cell_of.iter().enumerate() {
            let slot = self.cursor[c as usize] as usize;
            self.cursor[c as usize] += 1;
            self.order[slot] = i as u32;
            for (c, xs) in self.xs.iter_mut().enumerate().take(V::DIM) {
                xs[slot] = x[i].component(c);
            }
        }
        self.cell_of = cell_of;
        self.ids.set(ids);
        self.build = BUILDS.fetch_add(1, Ordering::Relaxed) + 1;
    }
}

impl<V: SphVector> NeighborSearch<V> for CellGrid<V> {
    fn name(&self) -> &'static str {
        "grid"
    }
    fn radius(&self) -> V::Real {
        self.radius
    }
    fn update(&mut self, x: &[V], ids: &[u64]) -> Result<UpdateInfo, NeighborError> {
        check_positions(x, ids, self.domain.as_ref())?;
        self.rebuild_checked(x, ids);
        Ok(UpdateInfo { rebuilt: true })
    }
    fn neighbors(&self, a: usize, x: &[V], out: &mut Vec<Neighbor<V>>) {
        self.query(x[a], out);
    }
    fn neighbors_cached(&self, a: usize, x: &[V], out: &mut Vec<Neighbor<V>>, cache: &mut QueryCache<V>) {
        self.query_cached(x[a], out, cache);
    }
    fn neighbors_in_cached(
        &self,
        a: usize,
        x: &[V],
        subset: std::ops::Range<usize>,
        out: &mut Vec<Neighbor<V>>,
        cache: &mut QueryCache<V>,
    ) {
        self.query_subset_cached(x[a], out, subset, cache);
    }
    fn neighbors_in(&self, a: usize, x: &[V], subset: std::ops::Range<usize>, out: &mut Vec<Neighbor<V>>) {
        self.query_subset(x[a], out, subset);
    }
    fn neighbors_of_point(&self, p: V, _x: &[V], out: &mut Vec<Neighbor<V>>) {
        self.query(p, out);
    }
    fn memory_bytes(&self) -> usize {
        self.cell_start.capacity() * 4
            + self.order.capacity() * 4
            + self.xs.iter().map(|xs| xs.capacity() * std::mem::size_of::<V::Real>()).sum::<usize>()
            + self.ids.memory_bytes()
            + self.cell_of.capacity() * 4
            + self.cursor.capacity() * 4
    }
    fn domain(&self) -> Option<Domain<V>> {
        self.domain
    }
}
