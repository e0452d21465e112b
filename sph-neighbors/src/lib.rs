//! # sph-neighbors
//!
//! "Which particles lie within the support radius of particle a?" — answered by
//! interchangeable strategies behind one trait, [`NeighborSearch`]:
//!
//! | strategy | build | memory | for |
//! |---|---|---|---|
//! | [`CellGrid`] | counting sort into cells of edge ≥ r, every step | O(N) + 1 u32 per cell | the default |
//! | [`KdTree`] | rstar R*-tree bulk load, every step | O(N) | scattered, very non-uniform sets; cross-check |
//! | [`StoredList`] | grid at (1+skin)·r into CSR lists, every k steps or on displacement | one u32 per stored pair | several loops per step |
//! | [`BruteForce`] | none | O(N) | the test oracle, tiny sets |
//!
//! All return, for each particle, the same list: every particle within the radius (itself
//! included), with the minimum-image displacement `r_ab` on periodic axes of the [`Domain`],
//! sorted by the ordering keys (global particle ids) given at update. Results therefore do not
//! depend on the strategy, its internal order or the thread count.
//!
//! ```
//! use sph_neighbors::{NeighborKind, NeighborSearch, Domain, par_for_each_particle};
//! use glam::DVec2;
//! let domain = Domain::new(DVec2::ZERO, DVec2::ONE, [true, true, false]).unwrap();
//! let x: Vec<DVec2> = (0..100).map(|i| DVec2::new((i % 10) as f64 * 0.1, (i / 10) as f64 * 0.1)).collect();
//! let ids: Vec<u64> = (0..100).collect();
//! let mut search = NeighborKind::Grid.build(0.15, Some(domain)).unwrap();
//! search.update(&x, &ids).unwrap();
//! let mut out = Vec::new();
//! search.neighbors(0, &x, &mut out);
//! assert_eq!(out.len(), 9); // a periodic lattice: itself and 8 around it, across the corners
//! ```

mod brute;
mod cache;
mod domain;
mod error;
mod grid;
mod kdtree;
mod kind;
mod search;
mod simd_screen;
mod simd_sort;
pub use simd_screen::cpu_has_avx512;
mod stored;

pub use brute::BruteForce;
pub use cache::QueryCache;
pub use domain::{Domain, check_positions};
pub use error::NeighborError;
pub use grid::CellGrid;
pub use kdtree::KdTree;
pub use kind::{AUTO_STORED_LIST, AUTO_STORED_LIST_ACOUSTIC, NeighborKind, StepSize};
pub use search::{
    Neighbor, NeighborSearch, NeighborStats, UpdateInfo, neighbor_stats, par_any, par_any_of, par_for_each_particle,
    par_map_particles,
};
pub use stored::StoredList;
