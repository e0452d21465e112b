//! The [`NeighborSearch`] trait every strategy implements, and the helpers around it.

use crate::{Domain, NeighborError, QueryCache};
use rayon::prelude::*;
use sph_kernels::prelude::*;
use std::ops::Range;

/// One neighbour `b` of a particle (or point) `a`: its index, the minimum-image displacement
/// `r_ab = r_a − r_b` and the distance `r = |r_ab|` (`r <` the search radius).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbor<V: SphVector> {
    /// The neighbour's index `b` in the position array.
    pub j: u32,
    /// `r_ab = r_a − r_b`, minimum image on periodic axes.
    pub r_ab: V,
    /// `|r_ab|`.
    pub r: V::Real,
}

/// What an [`NeighborSearch::update`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UpdateInfo {
    /// Whether the structure was rebuilt (always for the grid and the kd-tree; for the stored
    /// list only when due or when a particle moved more than half the skin).
    pub rebuilt: bool,
}

/// A neighbour-search strategy: which particles lie within the search radius of particle `a`?
///
/// Strategies are interchangeable behind this trait (a scene picks one by name through
/// [`crate::NeighborKind`]); the dispatch happens once per particle, never per neighbour:
/// [`NeighborSearch::neighbors`] fills a caller-owned buffer with all neighbours of one
/// particle, which the physics loop then iterates without further virtual calls.
///
/// Contract:
/// - call [`NeighborSearch::update`] whenever positions (or their order) change, then query
///   with the same positions;
/// - a particle's list contains every `b` with `|r_a − r_b| < radius` (minimum image on
///   periodic axes), **including `a` itself** (`r = 0`), and nothing else;
/// - lists are **sorted by the ordering key `ids[b]`** given to `update` (global particle ids),
///   so neighbour sums run in a fixed order whatever the strategy, the thread count, the
///   internal particle order or (later) the MPI decomposition;
/// - the buffer is cleared first and reused: no allocation per query in steady state.
pub trait NeighborSearch<V: SphVector>: Send + Sync {
    /// The strategy's name (`"grid"`, `"kdtree"`, `"stored_list"`, `"brute_force"`).
    fn name(&self) -> &'static str;
    /// The search radius (usually the kernel support `κh`).
    fn radius(&self) -> V::Real;
    /// Prepares for queries with positions `x`; `ids[b]` is the ordering key of particle `b`
    /// (unique; the global particle id). Fails on non-finite or out-of-domain positions.
    fn update(&mut self, x: &[V], ids: &[u64]) -> Result<UpdateInfo, NeighborError>;
    /// Writes the neighbours of particle `a` (itself included), sorted by id, into `out`.
    fn neighbors(&self, a: usize, x: &[V], out: &mut Vec<Neighbor<V>>);
    /// [`NeighborSearch::neighbors`] for a caller that queries many particles in turn, with a
    /// [`QueryCache`] of its own kept between the calls: the same list, bit for bit. The grid
    /// reuses the candidates it gathered for the last particle when this one lies in the same
    /// cell; the default ignores the cache.
    fn neighbors_cached(&self, a: usize, x: &[V], out: &mut Vec<Neighbor<V>>, cache: &mut QueryCache<V>) {
        let _ = cache;
        self.neighbors(a, x, out);
    }
    /// Writes the neighbours of particle `a` whose index lies in `subset` (the fluid
    /// `0..n_fluid`, or the walls after it), sorted by id, into `out`: the same list as
    /// [`NeighborSearch::neighbors`] with the others left out. Strategies override it to
    /// drop the others before the distance test and the sort, which makes a wall particle far
    /// from the fluid nearly free in a loop over its fluid neighbours.
    fn neighbors_in(&self, a: usize, x: &[V], subset: Range<usize>, out: &mut Vec<Neighbor<V>>) {
        self.neighbors(a, x, out);
        out.retain(|n| subset.contains(&(n.j as usize)));
    }
    /// [`NeighborSearch::neighbors_in`] with a caller's [`QueryCache`], as
    /// [`NeighborSearch::neighbors_cached`] is to [`NeighborSearch::neighbors`]: the same list,
    /// bit for bit. The grid's cache then holds only the stencil's particles in `subset`.
    fn neighbors_in_cached(
        &self,
        a: usize,
        x: &[V],
        subset: Range<usize>,
        out: &mut Vec<Neighbor<V>>,
        cache: &mut QueryCache<V>,
    ) {
        let _ = cache;
        self.neighbors_in(a, x, subset, out);
    }
    /// Whether some particle of `targets` may have a neighbour whose index lies in `subset`:
    /// `false` only where the strategy knows that none has one, so that a loop over `targets`
    /// asking [`NeighborSearch::neighbors_in`] for that `subset` may skip them all (each would
    /// get an empty list). The default, `true`, knows nothing; the stored list answers from
    /// the smallest and largest index of each list (a wall far from the fluid, asked for its
    /// fluid neighbours, has none), and counts the call as a query of `targets` for `subset`.
    fn may_have_neighbors_in(&self, targets: Range<usize>, subset: Range<usize>) -> bool {
        let _ = (targets, subset);
        true
    }
    /// The stored candidates of particle `a`, for a caller that tests the distances itself
    /// (the lanes of a sweep that evaluates many pairs at a time): `Some(list)` where the
    /// strategy keeps a list for `a` that holds every neighbour of `a`, sorted by id, so that
    /// the list [`NeighborSearch::neighbors`] writes is exactly the `b` of `list`, in its
    /// order, with `d = x[a] − x[b]` and `d.length_squared() < radius²` (`r_ab = d`,
    /// `r = √(d·d)`, as the records give them). `None` where no such list is kept (the
    /// default: the grid, the kd-tree, brute force; a periodic domain, whose minimum image the caller
    /// would have to apply); the caller then queries `neighbors`. It counts as a query of
    /// all of `a`'s neighbours (the stored list keeps `a`'s block listed whole).
    fn candidates(&self, a: usize) -> Option<&[u32]> {
        let _ = a;
        None
    }
    /// Like [`NeighborSearch::candidates`] for the neighbours of `a` whose index lies in
    /// `subset` (the fluid neighbours of a wall, say): `Some(list)` where the strategy keeps a
    /// list for `a` that holds every such neighbour and no index outside `subset`, sorted by
    /// id, so that the list [`NeighborSearch::neighbors_in`] writes for `subset` is exactly
    /// the `b` of `list` within the radius, in its order. `None` (the default) where no such
    /// list is kept; the caller then queries `neighbors_in`. It counts as a query of `a` for
    /// `subset`.
    fn candidates_in(&self, a: usize, subset: Range<usize>) -> Option<&[u32]> {
        let _ = (a, subset);
        None
    }
    /// Writes the particles within the radius of an arbitrary point `p` (probes, other
    /// particle sets), sorted by id, into `out`; `r_ab = p − r_b`.
    fn neighbors_of_point(&self, p: V, x: &[V], out: &mut Vec<Neighbor<V>>);
    /// Heap memory held by the structure, in bytes.
    fn memory_bytes(&self) -> usize;
    /// The (periodic) domain the search was built over, if any: integrators wrap positions
    /// into it along its periodic axes after every position update.
    fn domain(&self) -> Option<Domain<V>>;
}

/// Mean and maximum neighbour count (self included) over all particles.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NeighborStats {
    /// The number of particles.
    pub particles: usize,
    /// Total neighbour entries, `Σ_a |N(a)|`.
    pub total: usize,
    /// Mean neighbours per particle.
    pub mean: f64,
    /// Maximum neighbours of any particle.
    pub max: usize,
}

/// Runs `f(a, neighbours of a)` for every particle `a` in parallel (rayon), with one reused
/// buffer per worker; `f` must write only state that belongs to `a` (gather, no scatter).
///
/// ```
/// use sph_neighbors::{par_for_each_particle, CellGrid, NeighborSearch};
/// let x = vec![0.0f64, 0.5, 3.0];
/// let mut grid = CellGrid::new(1.0, None).unwrap();
/// grid.update(&x, &[0, 1, 2]).unwrap();
/// let counts = std::sync::Mutex::new(vec![0; 3]);
/// par_for_each_particle(&grid, &x, |a, nbrs| counts.lock().unwrap()[a] = nbrs.len());
/// assert_eq!(*counts.lock().unwrap(), vec![2, 2, 1]);
/// ```
pub fn par_for_each_particle<V, S, F>(search: &S, x: &[V], f: F)
where
    V: SphVector,
    S: NeighborSearch<V> + ?Sized,
    F: Fn(usize, &[Neighbor<V>]) + Sync + Send,
{
    (0..x.len()).into_par_iter().with_min_len(64).for_each_init(
        || (Vec::with_capacity(64), QueryCache::new()),
        |(buf, cache), a| {
            search.neighbors_cached(a, x, buf, cache);
            f(a, buf);
        },
    );
}

/// The most chunks of 4096 one piece of [`par_any`] and [`par_any_of`] takes: pieces of
/// 16 384 elements, so that a thread on a slower core does not hold up the pass with a large
/// piece of rayon's adaptive split.
const CHUNKS_PER_PIECE: usize = 4;

/// Whether `bad(i)` holds for some `i` in `0..n`, tested in parallel over chunks of 4 096
/// indices, each chunk without an early exit (`acc | bad(i)`: a plain loop, which the
/// compiler can vectorise). For the per-step checks over every particle (finite positions,
/// displacement since the last build, the guards), where the answer is almost always
/// `false`: rayon's `any` (or `find_first`) over the particles checks its shared stop state at
/// every element, which made the test of finite positions alone 1.3% of a WCSPH run's
/// time, and the neighbour phase a third longer (docs/performance.md).
///
/// ```
/// let x = [1.0f32, 2.0, f32::NAN, 4.0];
/// assert!(sph_neighbors::par_any(x.len(), |i| !x[i].is_finite()));
/// assert!(!sph_neighbors::par_any(2, |i| !x[i].is_finite()));
/// ```
pub fn par_any(n: usize, bad: impl Fn(usize) -> bool + Sync) -> bool {
    const CHUNK: usize = 4096;
    (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .with_max_len(CHUNKS_PER_PIECE)
        .any(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).fold(false, |acc, i| acc | bad(i)))
}

/// Whether `bad(x)` holds for some element of `xs`: [`par_any`] over a slice, each chunk of
/// 4096 elements folded without an early exit and without index checks, so the compiler
/// vectorises the test (the guards' finiteness test over a field's reals, [`SphVector::flat`]).
///
/// ```
/// let x = [1.0f32, 2.0, f32::INFINITY, 4.0];
/// assert!(sph_neighbors::par_any_of(&x, |r| !r.is_finite()));
/// assert!(!sph_neighbors::par_any_of(&x[..2], |r| !r.is_finite()));
/// ```
pub fn par_any_of<T: Sync>(xs: &[T], bad: impl Fn(&T) -> bool + Sync) -> bool {
    const CHUNK: usize = 4096;
    xs.par_chunks(CHUNK).with_max_len(CHUNKS_PER_PIECE).any(|c| c.iter().fold(false, |acc, x| acc | bad(x)))
}

/// Like [`par_for_each_particle`], writing one value per particle into `out` (gather:
/// `out[a] = f(a, neighbours of a)`).
pub fn par_map_particles<V, S, T, F>(search: &S, x: &[V], out: &mut [T], f: F)
where
    V: SphVector,
    S: NeighborSearch<V> + ?Sized,
    T: Send,
    F: Fn(usize, &[Neighbor<V>]) -> T + Sync + Send,
{
    assert_eq!(out.len(), x.len(), "one output per particle");
    out.par_iter_mut().enumerate().with_min_len(64).for_each_init(
        || (Vec::with_capacity(64), QueryCache::new()),
        |(buf, cache), (a, o)| {
            search.neighbors_cached(a, x, buf, cache);
            *o = f(a, buf);
        },
    );
}

/// Counts neighbours of every particle (a full query) and returns their mean and maximum.
pub fn neighbor_stats<V: SphVector, S: NeighborSearch<V> + ?Sized>(search: &S, x: &[V]) -> NeighborStats {
    let mut counts = vec![0usize; x.len()];
    par_map_particles(search, x, &mut counts, |_, n| n.len());
    let total: usize = counts.iter().sum();
    NeighborStats {
        particles: x.len(),
        total,
        mean: if x.is_empty() { 0.0 } else { total as f64 / x.len() as f64 },
        max: counts.into_iter().max().unwrap_or(0),
    }
}

/// The ordering keys of the last update (`ids[b]`, unique), and whether they ascend with the
/// index: then the index itself orders the list and the sort needs no key lookup (the usual
/// case until particles are reordered in memory).
#[derive(Clone, Debug, Default)]
pub(crate) struct OrderKeys {
    ids: Vec<u64>,
    ascending: bool,
}

impl OrderKeys {
    /// Keeps a copy of `ids` (reusing the allocation) and notes whether they ascend.
    pub(crate) fn set(&mut self, ids: &[u64]) {
        self.ids.clear();
        self.ids.extend_from_slice(ids);
        self.ascending = !par_any(ids.len().saturating_sub(1), |i| ids[i] >= ids[i + 1]);
    }
    /// The keys.
    pub(crate) fn ids(&self) -> &[u64] {
        &self.ids
    }
    /// Heap bytes held.
    pub(crate) fn memory_bytes(&self) -> usize {
        self.ids.capacity() * 8
    }
    /// Sorts a neighbour buffer by key (the keys are unique, so the order is total and the
    /// same as sorting by `ids[j]` in every case).
    #[inline]
    pub(crate) fn sort<V: SphVector>(&self, out: &mut [Neighbor<V>]) {
        if self.ascending {
            out.sort_unstable_by_key(|n| n.j);
        } else {
            out.sort_unstable_by_key(|n| self.ids[n.j as usize]);
        }
    }
    /// Sorts bare indices by key, as [`OrderKeys::sort`] sorts neighbour records; where the
    /// keys ascend with the index and the list is short enough, with the SIMD sorting network
    /// if it runs here (`simd`: the same order).
    #[inline]
    pub(crate) fn sort_indices(&self, out: &mut [u32], simd: Option<crate::simd_sort::Avx512Sort>) {
        match simd {
            Some(simd) if self.ascending && out.len() <= crate::simd_sort::MAX_LEN => simd.sort(out),
            _ if self.ascending => out.sort_unstable(),
            _ => out.sort_unstable_by_key(|&j| self.ids[j as usize]),
        }
    }
}

/// The index test of [`NeighborSearch::neighbors_in`]: whether `j` lies in `subset`.
#[inline(always)]
pub(crate) fn in_subset(subset: Range<usize>) -> impl Fn(u32) -> bool {
    let (lo, hi) = (subset.start.min(u32::MAX as usize) as u32, subset.end.min(u32::MAX as usize) as u32);
    move |j| j >= lo && j < hi
}

/// Returns the neighbour record for `b` at displacement `d` if `|d|² < radius²`.
#[inline(always)]
pub(crate) fn within<V: SphVector>(j: u32, d: V, radius2: V::Real) -> Option<Neighbor<V>> {
    let r2 = d.length_squared();
    (r2 < radius2).then(|| Neighbor { j, r_ab: d, r: r2.sqrt() })
}
