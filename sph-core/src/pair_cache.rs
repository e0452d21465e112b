//! [`PairCache`]: the pairs of a set of targets, each with a value computed once (such as
//! `m_b ∇W_ab`), for the sweeps that follow at the same positions.

use crate::pairs::{Neighborhood, Pair, QueryBuf, Sources};
use rayon::prelude::*;
use sph_kernels::prelude::*;

/// Targets per block: the unit of parallel work and of storage.
const BLOCK: usize = 512;

/// The cached pairs of `BLOCK` consecutive targets: target `k` of the block has the pairs
/// `pairs[offsets[k]..offsets[k + 1]]`.
#[derive(Clone, Debug)]
struct CacheBlock<T> {
    offsets: Vec<u32>,
    pairs: Vec<(u32, T)>,
}

impl<T> Default for CacheBlock<T> {
    fn default() -> Self {
        Self { offsets: Vec::new(), pairs: Vec::new() }
    }
}

/// A table of the neighbours `b` of each target, in id order, with one value per pair,
/// computed in one neighbour sweep ([`PairCache::build`]) and then read by any number of
/// sweeps ([`PairCache::sweep`]) while the positions stay put. The iterations of an implicit
/// pressure solve run at fixed positions, so every one of them uses the same `m_b ∇W_ab`: a
/// cached sweep streams the table instead of querying the search and evaluating the kernel
/// for every pair again, trading memory for time.
///
/// Storage is CSR per block of 512 targets (`u32` offsets, `(u32, T)` pairs), reused across
/// builds (no allocation in steady state); memory is `(4 + size_of T)` bytes per pair, rounded
/// up to `T`'s alignment ([`PairCache::memory_bytes`]). Gather-only and in id order, so every
/// sum over the table is bit-identical whatever the thread count.
///
/// ```
/// use sph_core::{Neighborhood, PairCache, Sources};
/// use sph_kernels::{SmoothingKernel, WendlandC2};
/// use sph_neighbors::{CellGrid, NeighborSearch};
/// use glam::DVec2;
/// // a 2D lattice; cache m_b ∇W_ab once, then take the divergence of v = (x, 0) twice
/// let dx = 0.1;
/// let x: Vec<DVec2> = (0..400).map(|i| DVec2::new((i % 20) as f64, (i / 20) as f64) * dx).collect();
/// let ids: Vec<u64> = (0..400).collect();
/// let kernel = SmoothingKernel::new(WendlandC2, 1.3 * dx);
/// let mut grid = CellGrid::new(kernel.support_radius(), None).unwrap();
/// grid.update(&x, &ids).unwrap();
/// let nh = Neighborhood::new(&grid, &x, kernel, x.len());
/// let (m, rho0) = (1000.0 * dx * dx, 1000.0);
/// let mut cache = PairCache::new();
/// let mut rho = vec![0.0; 400];
/// // the build's own sweep: the summation density, while m_b ∇W_ab is kept
/// cache.build(&nh, 400, |k| k, Sources::All, &mut rho, |_| 0.0, |r: &mut f64, pair| {
///     *r += m * pair.w();
///     pair.grad_w() * m
/// }, |r| r);
/// assert!((rho[210] / rho0 - 1.0).abs() < 0.05, "{}", rho[210]); // Wendland C2 at h/dx 1.3: a few % low on a lattice
/// let v: Vec<DVec2> = x.iter().map(|x| DVec2::new(x.x, 0.0)).collect();
/// let mut div = vec![0.0; 400];
/// cache.sweep(&mut div, |k, _| (k, 0.0), |(a, d), b, gm| *d += (v[b] - v[*a]).dot(*gm), |(_, d)| d / rho0);
/// assert!((div[210] - 1.0).abs() < 0.05); // ∇·v = 1 inside
/// ```
#[derive(Clone, Debug)]
pub struct PairCache<T> {
    /// The blocks; the first `targets.div_ceil(BLOCK)` hold the last build, the rest keep
    /// their capacity for a later, larger one.
    blocks: Vec<CacheBlock<T>>,
    targets: usize,
}

impl<T> Default for PairCache<T> {
    fn default() -> Self {
        Self { blocks: Vec::new(), targets: 0 }
    }
}

impl<T: Copy + Send + Sync> PairCache<T> {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// Rebuilds the table for the targets `target(k)`, `k = 0..count`, with their neighbours
    /// in `sources`, and sweeps them as [`Neighborhood::reduce_pairs`] does: `acc = start(a)`,
    /// for each neighbour in id order `value = body(&mut acc, pair)` (kept in the table), then
    /// `out[k] = finish(acc)`.
    ///
    /// # Panics
    /// If `out.len() != count` or a target exceeds the positions.
    #[allow(clippy::too_many_arguments)]
    pub fn build<V, K, O, A, P, S, F, G>(
        &mut self,
        nh: &Neighborhood<'_, V, K>,
        count: usize,
        target: P,
        sources: Sources,
        out: &mut [O],
        start: S,
        body: F,
        finish: G,
    ) where
        V: SphVector,
        K: Kernel,
        O: Send,
        P: Fn(usize) -> usize + Sync,
        S: Fn(usize) -> A + Sync,
        F: Fn(&mut A, &Pair<'_, V, K>) -> T + Sync,
        G: Fn(A) -> O + Sync,
    {
        assert_eq!(out.len(), count, "one output per target particle");
        let len = nh.x().len();
        let used = count.div_ceil(BLOCK);
        if self.blocks.len() < used {
            self.blocks.resize_with(used, CacheBlock::default);
        }
        self.targets = count;
        self.blocks[..used].par_iter_mut().zip(out.par_chunks_mut(BLOCK)).enumerate().for_each_init(
            QueryBuf::new,
            |buf, (c, (block, out))| {
                block.offsets.clear();
                block.pairs.clear();
                block.offsets.push(0);
                for (i, o) in out.iter_mut().enumerate() {
                    let a = target(c * BLOCK + i);
                    assert!(a < len, "target {a} beyond the {len} particles");
                    let mut acc = start(a);
                    nh.visit(a, sources, buf, |pair| {
                        let value = body(&mut acc, pair);
                        block.pairs.push((pair.b as u32, value));
                    });
                    block.offsets.push(block.pairs.len() as u32);
                    *o = finish(acc);
                }
            },
        );
    }

    /// Fills the table from pair lists the caller already has (a transpose of another
    /// table, say) instead of a neighbour query: for each target `k = 0..count`, in
    /// parallel, `out[k] = pairs_of(k, table)`, where `pairs_of` pushes the pairs `(b, value)`
    /// of target `k` (and only those) onto `table`, in id order. [`PairCache::sweep`] then
    /// streams them as after [`PairCache::build`].
    ///
    /// # Panics
    /// If `out.len() != count`.
    pub fn fill<O, P>(&mut self, count: usize, out: &mut [O], pairs_of: P)
    where
        O: Send,
        P: Fn(usize, &mut Vec<(u32, T)>) -> O + Sync,
    {
        assert_eq!(out.len(), count, "one output per target");
        let used = count.div_ceil(BLOCK);
        if self.blocks.len() < used {
            self.blocks.resize_with(used, CacheBlock::default);
        }
        self.targets = count;
        self.blocks[..used].par_iter_mut().zip(out.par_chunks_mut(BLOCK)).enumerate().for_each(|(c, (block, out))| {
            block.offsets.clear();
            block.pairs.clear();
            block.offsets.push(0);
            for (i, o) in out.iter_mut().enumerate() {
                *o = pairs_of(c * BLOCK + i, &mut block.pairs);
                block.offsets.push(block.pairs.len() as u32);
            }
        });
    }

    /// For each cached target `k`, in parallel: `acc = start(k, &out[k])`, then
    /// `body(&mut acc, b, &value)` for each of its pairs in id order, then
    /// `out[k] = finish(acc)`. No neighbour query, no kernel evaluation. `k` is the target's
    /// position in the build's list, which is the particle index only where the build's
    /// `target` was the identity (as for the fluid, `|a| a`).
    ///
    /// # Panics
    /// If `out.len()` differs from the target count of the last build.
    pub fn sweep<O, A, S, F, G>(&self, out: &mut [O], start: S, body: F, finish: G)
    where
        O: Send,
        S: Fn(usize, &O) -> A + Sync,
        F: Fn(&mut A, usize, &T) + Sync,
        G: Fn(A) -> O + Sync,
    {
        assert_eq!(out.len(), self.targets, "one output per cached target");
        self.used().par_iter().zip(out.par_chunks_mut(BLOCK)).enumerate().for_each(|(c, (block, out))| {
            for (i, o) in out.iter_mut().enumerate() {
                let mut acc = start(c * BLOCK + i, o);
                let (lo, hi) = (block.offsets[i] as usize, block.offsets[i + 1] as usize);
                for (b, value) in &block.pairs[lo..hi] {
                    body(&mut acc, *b as usize, value);
                }
                *o = finish(acc);
            }
        });
    }

    /// Like [`PairCache::sweep`], each accumulator starting from `out[k]` and written back.
    pub fn accumulate<O, F>(&self, out: &mut [O], body: F)
    where
        O: Send + Copy,
        F: Fn(&mut O, usize, &T) + Sync,
    {
        self.sweep(out, |_, o| *o, body, |acc| acc);
    }

    /// The blocks of the last build.
    fn used(&self) -> &[CacheBlock<T>] {
        &self.blocks[..self.targets.div_ceil(BLOCK)]
    }

    /// Every cached pair as `(k, b)`, `k` the target's position in the build's list, target
    /// by target in the stored (id) order.
    pub fn target_pairs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.blocks()).flat_map(|c| self.block_target_pairs(c))
    }

    /// The number of blocks of the last build (the unit of [`PairCache::block_target_pairs`]:
    /// consecutive targets, 512 to a block).
    pub fn blocks(&self) -> usize {
        self.used().len()
    }

    /// The pairs `(k, b)` of block `c`'s targets, in the stored order: the blocks can be
    /// walked in parallel, and in block order they are [`PairCache::target_pairs`].
    ///
    /// # Panics
    /// If `c ≥ self.blocks()`.
    pub fn block_target_pairs(&self, c: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        let block = &self.used()[c];
        block.offsets.windows(2).enumerate().flat_map(move |(i, w)| {
            block.pairs[w[0] as usize..w[1] as usize].iter().map(move |(j, _)| (c * BLOCK + i, *j as usize))
        })
    }

    /// The number of targets of the last build.
    pub fn targets(&self) -> usize {
        self.targets
    }

    /// The number of cached pairs.
    pub fn pairs(&self) -> usize {
        self.used().iter().map(|b| b.pairs.len()).sum()
    }

    /// Bytes held (capacities, so the steady-state footprint).
    pub fn memory_bytes(&self) -> usize {
        self.blocks
            .iter()
            .map(|b| b.offsets.capacity() * 4 + b.pairs.capacity() * std::mem::size_of::<(u32, T)>())
            .sum::<usize>()
            + self.blocks.capacity() * std::mem::size_of::<CacheBlock<T>>()
    }
}
