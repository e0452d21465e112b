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
fn default_budget_mb() -> f64 {
    2048.0
}

const AUTO_SKIN: f64 = 0.2;

/// The stored list that [`NeighborKind::Auto`] picks: a 20% skin, rebuilt at least every 20
/// updates (and sooner when a particle moves half the skin).
pub const AUTO_STORED_LIST: NeighborKind = NeighborKind::StoredList { skin: AUTO_SKIN, rebuild_every: 20 };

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
    /// Chosen from the particle set by [`NeighborKind::resolve`]: [`AUTO_STORED_LIST`] when its
    /// estimated memory fits 2048 MB, else [`NeighborKind::Grid`]. Every strategy gives the
    /// same lists in the same order, so the choice changes the speed and the memory, never
    /// the results.
    Auto,
    /// As [`NeighborKind::Auto`] with another memory budget for the stored lists.
    AutoWithin {
        /// The most memory (MB, 10^6 bytes) the stored lists may take.
        memory_budget_mb: f64,
    },
}

impl NeighborKind {
    /// The concrete strategy for `particles` particles of spacing `dx` in `dim` dimensions
    /// searched at `radius`, and why: `Auto` (and `AutoWithin`) becomes the stored list when its estimated
    /// memory fits the budget, else the grid; any other kind is returned as it is.
    ///
    /// The stored list pays whenever a step runs at least one neighbour loop: rebuilt every
    /// 10 updates it costs less than 0.4 of a grid query per step on top of its own cheap
    /// queries (docs/performance.md, "When the stored list pays"), and every scene runs two
    /// or more loops. Its memory is estimated from the lattice: `4 n_b + 28` bytes per
    /// particle with `n_b = V_d ((1 + skin) radius / dx)^d` stored candidates (`V_d` the unit
    /// ball's volume: 2, π, 4π/3).
    ///
    /// ```
    /// use sph_neighbors::{NeighborKind, AUTO_STORED_LIST};
    /// let (k, _) = NeighborKind::Auto.resolve(30_000, 3, 0.02, 0.052);
    /// assert_eq!(k, AUTO_STORED_LIST);
    /// let (k, why) = NeighborKind::AutoWithin { memory_budget_mb: 1.0 }.resolve(30_000, 3, 0.02, 0.052);
    /// assert_eq!(k, NeighborKind::Grid);
    /// assert!(why.contains("budget"));
    /// ```
    pub fn resolve(&self, particles: usize, dim: usize, dx: f64, radius: f64) -> (NeighborKind, String) {
        let memory_budget_mb = match *self {
            NeighborKind::Auto => default_budget_mb(),
            NeighborKind::AutoWithin { memory_budget_mb } => memory_budget_mb,
            other => return (other, "as the scene names it".into()),
        };
        let ball = match dim {
            1 => 2.0,
            2 => std::f64::consts::PI,
            _ => 4.0 / 3.0 * std::f64::consts::PI,
        };
        let candidates = ball * ((1.0 + AUTO_SKIN) * radius / dx).powi(dim.clamp(1, 3) as i32);
        let mb = particles as f64 * (4.0 * candidates + 28.0) / 1e6;
        if mb <= memory_budget_mb {
            (
                AUTO_STORED_LIST,
                format!("stored list: ≈ {mb:.0} MB for {particles} particles fits the {memory_budget_mb} MB budget"),
            )
        } else {
            (
                NeighborKind::Grid,
                format!("grid: a stored list would take ≈ {mb:.0} MB, over the {memory_budget_mb} MB budget"),
            )
        }
    }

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
            NeighborKind::Auto | NeighborKind::AutoWithin { .. } => {
                return Err(NeighborError::BadParameter(
                    "Auto must be resolved to a strategy first (NeighborKind::resolve)".into(),
                ));
            }
        })
    }
}
