//! [`QueryCache`]: a worker's copy of the candidates of the last cell it queried.

use sph_kernels::prelude::*;

/// The candidates of one cell's 3^d stencil, gathered into contiguous arrays so that the
/// queries of the particles of that cell screen one long run instead of up to nine short
/// ones and compute the stencil once ([`crate::NeighborSearch::neighbors_cached`]).
///
/// A worker keeps one and passes it to every query it makes; a query in another cell, or
/// after the search was rebuilt, refills it. Particles in a cache-friendly order (sorted by
/// cell, or Morton order as `sph-core` keeps them) hit it most of the time: a cell of edge
/// `r` holds about eight of 33 neighbours' particles. Strategies without cells ignore it.
///
/// ```
/// use sph_neighbors::{CellGrid, NeighborSearch, QueryCache};
/// let x = vec![0.0f64, 0.5, 3.0];
/// let mut grid = CellGrid::new(1.0, None).unwrap();
/// grid.update(&x, &[0, 1, 2]).unwrap();
/// let (mut out, mut cache) = (Vec::new(), QueryCache::default());
/// grid.neighbors_cached(1, &x, &mut out, &mut cache);
/// assert_eq!(out.iter().map(|n| n.j).collect::<Vec<_>>(), vec![0, 1]);
/// ```
#[derive(Clone, Debug)]
pub struct QueryCache<V: SphVector> {
    /// The rebuild the candidates were gathered from (0: none yet).
    pub(crate) build: u64,
    /// The raw cell coordinates of the stencil's centre cell.
    pub(crate) key: [i64; 3],
    /// The indices `lo..hi` the candidates were taken from (`0..u32::MAX`: all).
    pub(crate) subset: (u32, u32),
    /// The candidates' positions by axis, each padded with `LANES` zeros past `order.len()`.
    pub(crate) xs: [Vec<V::Real>; 3],
    /// The candidates' particle indices.
    pub(crate) order: Vec<u32>,
}

impl<V: SphVector> Default for QueryCache<V> {
    fn default() -> Self {
        Self {
            build: 0,
            key: [0; 3],
            subset: (0, u32::MAX),
            xs: [Vec::new(), Vec::new(), Vec::new()],
            order: Vec::new(),
        }
    }
}

impl<V: SphVector> QueryCache<V> {
    /// The gathered slots, as the grid's screen reads them.
    #[inline(always)]
    pub(crate) fn slots(&self) -> crate::grid::Slots<'_, V::Real> {
        crate::grid::Slots { xs: [&self.xs[0], &self.xs[1], &self.xs[2]], order: &self.order }
    }
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }
    /// Heap bytes held (a few kilobytes per worker).
    pub fn memory_bytes(&self) -> usize {
        self.order.capacity() * 4
            + self.xs.iter().map(|xs| xs.capacity() * std::mem::size_of::<V::Real>()).sum::<usize>()
    }
}
