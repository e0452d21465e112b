//! [`NeighborKind`]: the strategy a scene names, and the factory that builds it.

use crate::{BruteForce, CellGrid, Domain, KdTree, NeighborError, NeighborSearch, StoredList};
use serde::{Deserialize, Serialize};
use sph_kernels::prelude::*;

fn default_skin() -> f64 {
    0.1
}
fn default_rebuild_every() -> usize {
    1
}

/// The neighbour strategy of a scene, e.g. in RON `neighbors: Grid` or
/// `neighbors: StoredList(skin: 0.1, rebuild_every: 10)`.
///
/// ```
/// use sph_neighbors::NeighborKind;
/// let k: NeighborKind = ron::from_str("StoredList(rebuild_every: 5)").unwrap();
/// assert_eq!(k, NeighborKind::StoredList { skin: 0.1, rebuild_every: 5 });
/// let search = k.build::<glam::DVec3>(0.02, None).unwrap();
/// assert_eq!(search.name(), "stored_list");
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum NeighborKind {
    /// [`CellGrid`], rebuilt every step (the default: least memory, fast).
    #[default]
    Grid,
    /// [`KdTree`] on rstar, rebuilt every step (scattered, very non-uniform sets).
    KdTree,
    /// [`StoredList`]: CSR lists built at `(1 + skin)·r`, rebuilt every `rebuild_every` steps
    /// or as soon as a particle moved more than `skin·r/2`.
    StoredList {
        /// Relative skin (default 0.1).
        #[serde(default = "default_skin")]
        skin: f64,
        /// Rebuild interval in steps (default 1).
        #[serde(default = "default_rebuild_every")]
        rebuild_every: usize,
    },
    /// [`BruteForce`], O(N²): tests and tiny sets only.
    BruteForce,
}

impl NeighborKind {
    /// Builds the strategy for search radius `radius` over an optional (periodic) domain.
    pub fn build<V: SphVector>(
        &self,
        radius: f64,
        domain: Option<Domain<V>>,
    ) -> Result<Box<dyn NeighborSearch<V>>, NeighborError> {
        let r = V::Real::of(radius);
        Ok(match *self {
            NeighborKind::Grid => Box::new(CellGrid::new(r, domain)?),
            NeighborKind::KdTree => Box::new(KdTree::new(r, domain)?),
            NeighborKind::StoredList { skin, rebuild_every } => {
                Box::new(StoredList::new(r, skin, rebuild_every, domain)?)
            }
            NeighborKind::BruteForce => Box::new(BruteForce::new(r, domain)?),
        })
    }
}
