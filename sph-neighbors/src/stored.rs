//! [`StoredList`]: explicit per-particle neighbour lists (CSR) with a skin, reused for k steps.

use crate::search::{in_subset, within};
use crate::{CellGrid, Domain, Neighbor, NeighborError, NeighborSearch, QueryCache, UpdateInfo, check_positions};
use rayon::prelude::*;
use sph_kernels::prelude::*;
use std::ops::Range;
use std::sync::atomic::{AtomicU32, Ordering};

/// Particles per CSR block (the unit in which lists are built on demand).
const BLOCK: usize = 512;

/// The lists of `BLOCK` consecutive particles: particle `k` of the block has the neighbours
/// `list[offsets[k]..offsets[k + 1]]`.
#[derive(Clone, Debug, Default)]
struct CsrBlock {
    offsets: Vec<u32>,
    list: Vec<u32>,
    /// Per particle, the smallest and largest index in its list (`(u32::MAX, 0)` when
    /// empty): a query for a subset of indices skips a list that holds none of it (a wall
    /// far from the fluid asking for its fluid neighbours) without walking it.
    bounds: Vec<(u32, u32)>,
}

/// The stored neighbour list ("Neighbors List" of Rocky; the Verlet list of Verlet 1967 with a
/// skin, as in GPUSPH): for each particle the indices of all particles within the enlarged
/// radius `(1 + skin)·r`, built with the [`CellGrid`] and sorted by id, stored compactly in
/// CSR form (`u32` offsets and one flat `u32` index array) per block of 512 consecutive
/// particles. Blocks let the build run in parallel straight into the storage, with no
/// concatenation, and keep their capacity between rebuilds (no allocation in steady state).
///
/// Lists are kept only where they are used: the first build makes every block's lists, and
/// each later rebuild only those of the blocks queried since the build before (a query marks
/// its block), holding only the candidates whose index lies in the hull of the index ranges
/// those queries asked for. A particle of a block without lists, or queried
/// for indices its block's lists do not hold, is answered from the build's cell grid, with
/// the same result (the candidates within the enlarged radius at the build, tested at the
/// current positions and sorted by id), and its block gets such lists at the next rebuild.
/// So wall particles that no loop visits as targets (an implicit solver's walls, reached
/// through the fluid's lists only) cost neither rebuild time nor memory, and walls that are
/// asked only for their fluid neighbours (the Adami walls' sweep, `neighbors_in`) keep lists
/// of fluid candidates only.
///
/// [`NeighborSearch::update`] rebuilds it when `rebuild_every` updates have passed since the
/// last build, or earlier, as soon as any particle has moved more than `skin·r/2` from where
/// it was at the build (then no pair can have come from beyond `(1+skin)·r` to within `r`:
/// each of the two moved at most `skin·r/2`), or when the particle count or order changed.
/// Queries walk the stored candidates and keep those within `r` at the current positions:
/// every SPH loop of a step reuses the list instead of searching again. A query for a subset
/// of the indices (`neighbors_in`: a wall's fluid neighbours) first compares the subset with
/// the smallest and largest index of the list, so a wall far from the fluid costs no walk.
/// Memory: one `u32` per stored pair, two per particle, plus the grid.
///
/// ```
/// use sph_neighbors::{StoredList, NeighborSearch};
/// let mut x = vec![0.0f64, 0.9, 2.0];
/// let ids = [0, 1, 2];
/// let mut list = StoredList::new(1.0, 0.2, 10, None).unwrap();
/// assert!(list.update(&x, &ids).unwrap().rebuilt);
/// x[1] = 0.95; // moved 0.05 < skin·r/2 = 0.1: the list is reused
/// assert!(!list.update(&x, &ids).unwrap().rebuilt);
/// let mut out = Vec::new();
/// list.neighbors(1, &x, &mut out);
/// assert_eq!(out.iter().map(|n| n.j).collect::<Vec<_>>(), vec![0, 1]); // 2 is 1.05 away
/// ```
pub struct StoredList<V: SphVector> {
    radius: V::Real,
    skin: f64,
    rebuild_every: usize,
    grid: CellGrid<V>,
    blocks: Vec<CsrBlock>,
    /// The indices block `c`'s lists hold in the current build.
    listed: Vec<Listed>,
    /// The hull of the index ranges block `c` was queried for since the last build.
    queried: Vec<Queried>,
    x_built: Vec<V>,
    updates_since_build: usize,
    built: bool,
    rebuilds: usize,
    /// The SIMD sort of the lists where it runs (an AVX-512 CPU), detected once here.
    sort: Option<crate::simd_sort::Avx512Sort>,
}

impl<V: SphVector> StoredList<V> {
    /// A stored list for search radius `radius`, built at `(1 + skin)·radius` and rebuilt at
    /// least every `rebuild_every` updates (`skin ≥ 0`, `rebuild_every ≥ 1`).
    pub fn new(
        radius: V::Real,
        skin: f64,
        rebuild_every: usize,
        domain: Option<Domain<V>>,
    ) -> Result<Self, NeighborError> {
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(NeighborError::BadParameter(format!("stored list skin = {skin} must be a finite number ≥ 0")));
        }
        if rebuild_every == 0 {
            return Err(NeighborError::BadParameter("stored list rebuild_every must be ≥ 1".into()));
        }
        let outer = V::Real::of(radius.as_f64() * (1.0 + skin));
        Ok(Self {
            radius,
            skin,
            rebuild_every,
            grid: CellGrid::new(outer, domain)?,
            blocks: Vec::new(),
            listed: Vec::new(),
            queried: Vec::new(),
            x_built: Vec::new(),
            updates_since_build: 0,
            built: false,
            rebuilds: 0,
            sort: crate::simd_sort::Avx512Sort::detect(),
        })
    }

    /// How many times the list has been rebuilt.
    pub fn rebuilds(&self) -> usize {
        self.rebuilds
    }

    /// Stored pairs (the total length of the CSR index arrays of the blocks with lists).
    pub fn stored_pairs(&self) -> usize {
        self.blocks.iter().zip(&self.listed).filter(|(_, l)| !l.is_empty()).map(|(b, _)| b.list.len()).sum()
    }

    /// The particles with stored lists in the current build (whole blocks of 512).
    pub fn listed_particles(&self) -> usize {
        self.particles_of_blocks(|l| !l.is_empty())
    }

    /// The particles whose stored lists hold every candidate (not only those of a subset of
    /// the indices) in the current build (whole blocks of 512).
    pub fn fully_listed_particles(&self) -> usize {
        self.particles_of_blocks(Listed::is_all)
    }

    /// The particles of the blocks whose lists pass `keep`.
    fn particles_of_blocks(&self, keep: impl Fn(Listed) -> bool) -> usize {
        let len = self.x_built.len();
        self.listed.iter().enumerate().filter(|(_, l)| keep(**l)).map(|(c, _)| BLOCK.min(len - c * BLOCK)).sum()
    }

    /// The candidates of `a` within the radius now (only those whose index is in `subset`,
    /// if given), in id order: from its stored list, or from the cell grid where its block has none.
    #[inline(always)]
    fn copy_list(&self, a: usize, x: &[V], out: &mut Vec<Neighbor<V>>, subset: Option<Range<usize>>) {
        out.clear();
        let r2 = self.radius * self.radius;
        let p = x[a];
        let asked = Listed::of(subset.clone());
        if asked.is_empty() {
            return; // an empty subset has no neighbours
        }
        let Some((list, bounds)) = self.stored(a, asked) else {
            self.query_grid(p, x, out, in_subset(subset.unwrap_or(0..usize::MAX)));
            return;
        };
        match subset {
            // a list with no index in the subset: nothing to walk
            Some(s) if !bounds_meet(bounds, &s) => {}
            // a subset (a wall asking for its fluid neighbours, say) is tested by index first,
            // so the positions of the others are never loaded
            Some(s) => {
                let keep = in_subset(s);
                for &j in list.iter().filter(|j| keep(**j)) {
                    out.extend(within(j, self.grid.min_image(p - x[j as usize]), r2));
                }
            }
            None if self.grid.any_periodic() => filter_list(list, p, x, r2, out, |d| self.grid.min_image(d)),
            None => filter_list(list, p, x, r2, out, |d| d),
        }
    }

    /// The stored list of `a` and its smallest and largest index, where `a`'s block holds
    /// the indices `asked` (else `None`: the caller asks the grid); marks the block queried
    /// for `asked`, so that its next rebuild lists them.
    #[inline(always)]
    fn stored(&self, a: usize, asked: Listed) -> Option<(&[u32], (u32, u32))> {
        let c = a / BLOCK;
        self.queried[c].widen(asked);
        if !self.listed[c].holds(asked) {
            return None;
        }
        let block = &self.blocks[c];
        let k = a % BLOCK;
        Some((&block.list[block.offsets[k] as usize..block.offsets[k + 1] as usize], block.bounds[k]))
    }

    /// The particles within the radius of `p` now that pass `keep`, sorted by id, from the
    /// build's grid: a particle now within `r` of `p` was within `r + skin·r/2 < (1+skin)·r`
    /// of it at the build, so the grid's candidates hold it.
    #[inline(always)]
    fn query_grid(&self, p: V, x: &[V], out: &mut Vec<Neighbor<V>>, keep: impl Fn(u32) -> bool) {
        out.clear();
        let r2 = self.radius * self.radius;
        self.grid.for_each_candidate(p, |j| {
            if keep(j) {
                out.extend(within(j, self.grid.min_image(p - x[j as usize]), r2));
            }
        });
        self.grid.keys().sort(out);
    }

    /// Whether the update must rebuild whatever the positions: before the first build, when
    /// the lists are due (`rebuild_every`), and when the particle count changed.
    fn due(&self, x: &[V], ids: &[u64]) -> bool {
        !self.built
            || self.updates_since_build >= self.rebuild_every
            || x.len() != self.x_built.len()
            || ids.len() != x.len()
    }

    /// The per-step tests of an update that is not [`StoredList::due`], in one parallel pass
    /// over the particles ([`crate::par_any`]): whether some position is bad (not finite or
    /// outside the domain: [`check_positions`] then names it), some key changed since the
    /// build (reordered or relabelled: indices mean other particles now), or some particle
    /// moved more than half the skin. Three passes, one of them serial (the keys), took
    /// 0.3 ms a step of the 3D dam break on 2 threads (docs/performance.md).
    fn flagged(&self, x: &[V], ids: &[u64], domain: Option<&Domain<V>>) -> bool {
        // half the skin, less a margin for rounding in the distance tests
        let limit = V::Real::of(0.5 * self.skin * self.radius.as_f64() * (1.0 - 1e-5));
        let limit2 = limit * limit;
        let (grid, x_built, keys) = (&self.grid, &self.x_built[..x.len()], &self.grid.keys().ids()[..x.len()]);
        let (ids, is_bad) = (&ids[..x.len()], crate::domain::bad_position(domain));
        crate::par_any(x.len(), |i| {
            is_bad(&x[i]) | (ids[i] != keys[i]) | (grid.min_image(x[i] - x_built[i]).length_squared() > limit2)
        })
    }

    fn rebuild(&mut self, x: &[V], ids: &[u64]) {
        self.grid.rebuild_checked(x, ids);
        let outer2 = self.grid.radius() * self.grid.radius();
        let (grid, sort) = (&self.grid, self.sort);
        let keys = grid.keys();
        let blocks = x.len().div_ceil(BLOCK);
        self.blocks.resize_with(blocks, CsrBlock::default);
        self.listed.resize(blocks, Listed::NONE);
        self.queried.resize_with(blocks, Queried::default);
        let every = !self.built;
        // only the indices are stored: test r² (no square root) and sort bare u32 indices
        self.blocks.par_iter_mut().zip(&mut self.listed).zip(&mut self.queried).enumerate().for_each_init(
            || (Vec::with_capacity(128), QueryCache::new()),
            |(buf, cache): &mut (Vec<u32>, QueryCache<V>), (c, ((block, listed), queried))| {
                *listed = if every { Listed::ALL } else { queried.take() };
                block.offsets.clear();
                block.list.clear();
                block.bounds.clear();
                if listed.is_empty() {
                    // unused since the last build: give the memory back
                    block.offsets.shrink_to_fit();
                    block.list.shrink_to_fit();
                    block.bounds.shrink_to_fit();
                    return;
                }
                block.offsets.push(0);
                for p in &x[c * BLOCK..((c + 1) * BLOCK).min(x.len())] {
                    grid.indices_within(*p, outer2, listed.range(), buf, cache);
                    keys.sort_indices(buf, sort);
                    block.list.extend_from_slice(buf);
                    block.offsets.push(block.list.len() as u32);
                    block.bounds.push(buf.iter().fold((u32::MAX, 0), |(lo, hi), &j| (lo.min(j), hi.max(j))));
                }
                // lists narrowed to a subset (a wall block after the first build) give back
                // what they no longer need; a list within a factor 2 of its capacity keeps it
                if block.list.capacity() > 2 * block.list.len() {
                    block.list.shrink_to_fit();
                }
            },
        );
        self.x_built.clear();
        self.x_built.extend_from_slice(x);
        self.updates_since_build = 0;
        self.built = true;
        self.rebuilds += 1;
    }
}

/// The indices `lo..hi` a block's lists hold (`lo ≥ hi`: none; `0..u32::MAX`: all): the hull
/// of the index ranges its particles were queried for since the build before, so a wall block
/// asked only for its fluid neighbours (`neighbors_in(a, x, 0..n_fluid)`) lists only fluid
/// candidates. A list restricted to `lo..hi` is the full list with the other indices left out,
/// in the same order, so a query for a range within it gives the same neighbours.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Listed {
    lo: u32,
    hi: u32,
}

impl Listed {
    /// No lists.
    const NONE: Self = Self { lo: u32::MAX, hi: 0 };
    /// Every candidate.
    const ALL: Self = Self { lo: 0, hi: u32::MAX };

    /// The indices a query for `subset` (`None`: all) asks for.
    #[inline(always)]
    fn of(subset: Option<Range<usize>>) -> Self {
        subset.map_or(Self::ALL, |s| Self {
            lo: s.start.min(u32::MAX as usize) as u32,
            hi: s.end.min(u32::MAX as usize) as u32,
        })
    }
    fn is_empty(self) -> bool {
        self.lo >= self.hi
    }
    fn is_all(self) -> bool {
        self == Self::ALL
    }
    /// Whether these lists hold every index of `asked` (not empty).
    #[inline(always)]
    fn holds(self, asked: Self) -> bool {
        !self.is_empty() && self.lo <= asked.lo && asked.hi <= self.hi
    }
    /// As an index range.
    fn range(self) -> Range<usize> {
        if self.is_empty() { 0..0 } else { self.lo as usize..self.hi as usize }
    }
}

/// The hull of the index ranges a block was queried for since the last build, widened by
/// each query from any thread: a minimum and a maximum, so the result does not depend on the
/// order of the queries.
#[derive(Debug)]
struct Queried {
    lo: AtomicU32,
    hi: AtomicU32,
}

impl Default for Queried {
    fn default() -> Self {
        Self { lo: AtomicU32::new(Listed::NONE.lo), hi: AtomicU32::new(Listed::NONE.hi) }
    }
}

impl Queried {
    /// Widens the hull to hold `asked`; reads first, so the many queries that widen nothing
    /// write nothing (no cache line bounced between the workers).
    #[inline(always)]
    fn widen(&self, asked: Listed) {
        if self.lo.load(Ordering::Relaxed) > asked.lo {
            self.lo.fetch_min(asked.lo, Ordering::Relaxed);
        }
        if self.hi.load(Ordering::Relaxed) < asked.hi {
            self.hi.fetch_max(asked.hi, Ordering::Relaxed);
        }
    }
    /// The hull, reset to none.
    fn take(&mut self) -> Listed {
        let lo = std::mem::replace(self.lo.get_mut(), Listed::NONE.lo);
        let hi = std::mem::replace(self.hi.get_mut(), Listed::NONE.hi);
        Listed { lo, hi }
    }
}

/// Whether a list whose smallest and largest index are `(lo, hi)` (`(u32::MAX, 0)` when
/// empty) may hold an index of `subset`.
#[inline(always)]
fn bounds_meet((lo, hi): (u32, u32), subset: &Range<usize>) -> bool {
    (lo as usize) < subset.end && hi as usize >= subset.start
}

/// The entries of a stored `list` now within `sqrt(r2)` of `p`, in list order, into `out`
/// (cleared first); `image` maps a displacement to its minimum image. Branch-free: every
/// entry is written at the next free slot, and the slot advances only when the entry is
/// within the radius, so the distance test costs no mispredicted branch (about 40% of a list
/// with a 20% skin, `Auto`'s for the implicit solvers, is outside the radius, 1 − 1/1.2³, in
/// no predictable pattern; 25% with a 10% skin, `Auto`'s for WCSPH and the bench's). Measured
/// on 100 000 random 3D points (criterion, `neighbors/3D/100000/stored_list/query_all`, the two
/// versions interleaved three times): 38–41 ms against 77–91 ms with the branch on one
/// thread, 19–31 against 36–52 ms on two (docs/performance.md).
#[inline(always)]
fn filter_list<V: SphVector>(
    list: &[u32],
    p: V,
    x: &[V],
    r2: V::Real,
    out: &mut Vec<Neighbor<V>>,
    image: impl Fn(V) -> V,
) {
    out.clear();
    out.resize(list.len(), Neighbor { j: 0, r_ab: V::ZERO, r: V::Real::zero() });
    let mut kept = 0;
    for &j in list {
        let d = image(p - x[j as usize]);
        let d2 = d.length_squared();
        out[kept] = Neighbor { j, r_ab: d, r: d2.sqrt() };
        kept += usize::from(d2 < r2);
    }
    out.truncate(kept);
}

impl<V: SphVector> NeighborSearch<V> for StoredList<V> {
    fn name(&self) -> &'static str {
        "stored_list"
    }
    fn radius(&self) -> V::Real {
        self.radius
    }
    fn update(&mut self, x: &[V], ids: &[u64]) -> Result<UpdateInfo, NeighborError> {
        let domain = self.grid.domain();
        self.updates_since_build += 1;
        // without a rebuild, `flagged` has tested every position
        let rebuild = self.due(x, ids) || self.flagged(x, ids, domain.as_ref());
        if rebuild {
            // (a flag may be a bad position: this names it)
            check_positions(x, ids, domain.as_ref())?;
            self.rebuild(x, ids);
        }
        Ok(UpdateInfo { rebuilt: rebuild })
    }
    fn neighbors(&self, a: usize, x: &[V], out: &mut Vec<Neighbor<V>>) {
        self.copy_list(a, x, out, None);
    }
    fn neighbors_in(&self, a: usize, x: &[V], subset: Range<usize>, out: &mut Vec<Neighbor<V>>) {
        self.copy_list(a, x, out, Some(subset));
    }
    /// The stored list of `a` (the candidates within `(1 + skin)·r` at the build, in id
    /// order) where `a`'s block is listed whole and the domain has no periodic axis: the
    /// query [`StoredList::neighbors`] filters, and the same numbers (`copy_list`).
    fn candidates(&self, a: usize) -> Option<&[u32]> {
        if self.grid.any_periodic() {
            return None;
        }
        self.stored(a, Listed::ALL).map(|(list, _)| list)
    }
    /// The stored list of `a` where `a`'s block is listed for `subset`, every index of the
    /// list lies in `subset` (a wall block asked only for its fluid neighbours lists only
    /// fluid candidates after the first build) and the domain has no periodic axis: then
    /// [`StoredList::neighbors_in`] filters exactly this list (`copy_list`). Else `None`.
    fn candidates_in(&self, a: usize, subset: Range<usize>) -> Option<&[u32]> {
        let asked = Listed::of(Some(subset.clone()));
        if self.grid.any_periodic() || asked.is_empty() {
            return None;
        }
        let (list, (lo, hi)) = self.stored(a, asked)?;
        let inside = list.is_empty() || (lo as usize >= subset.start && (hi as usize) < subset.end);
        inside.then_some(list)
    }
    /// `false` where every particle of `targets` lies in a block listed for `subset` and no
    /// list holds an index in `subset` (the test of `copy_list` that makes such a query
    /// walk nothing); each block is marked queried for `subset`, as the queries would mark it.
    fn may_have_neighbors_in(&self, targets: Range<usize>, subset: Range<usize>) -> bool {
        let asked = Listed::of(Some(subset.clone()));
        if asked.is_empty() || targets.is_empty() {
            return false;
        }
        if targets.end > self.x_built.len() {
            return true; // not built for these particles: nothing known
        }
        let mut a = targets.start;
        while a < targets.end {
            let c = a / BLOCK;
            let end = targets.end.min((c + 1) * BLOCK);
            self.queried[c].widen(asked);
            if !self.listed[c].holds(asked) {
                return true;
            }
            let bounds = &self.blocks[c].bounds[a % BLOCK..a % BLOCK + (end - a)];
            if bounds.iter().any(|&b| bounds_meet(b, &subset)) {
                return true;
            }
            a = end;
        }
        false
    }
    fn neighbors_of_point(&self, p: V, x: &[V], out: &mut Vec<Neighbor<V>>) {
        let p = self.grid.domain().map_or(p, |d| d.wrap(p));
        self.query_grid(p, x, out, |_| true);
    }
    fn memory_bytes(&self) -> usize {
        self.grid.memory_bytes()
            + self
                .blocks
                .iter()
                .map(|b| (b.offsets.capacity() + b.list.capacity() + 2 * b.bounds.capacity()) * 4)
                .sum::<usize>()
            + self.blocks.capacity() * std::mem::size_of::<CsrBlock>()
            + self.listed.capacity() * std::mem::size_of::<Listed>()
            + self.queried.capacity() * std::mem::size_of::<Queried>()
            + self.x_built.capacity() * std::mem::size_of::<V>()
    }
    fn domain(&self) -> Option<Domain<V>> {
        self.grid.domain()
    }
}
