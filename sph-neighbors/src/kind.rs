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

/// The stored list that [`NeighborKind::Auto`] picks for a solver with [`StepSize::Flow`]
/// steps (the implicit ones): a 20% skin, rebuilt at least every 20 updates (and sooner when
/// a particle moves half the skin).
pub const AUTO_STORED_LIST: NeighborKind = StepSize::Flow.auto_stored_list();

/// The stored list that [`NeighborKind::Auto`] picks for a solver with [`StepSize::Acoustic`]
/// steps (weakly compressible SPH): a 10% skin, rebuilt when a particle has moved half of it
/// (the cap of 1000 updates only refreshes the lists of a fluid at rest). On the benchmark
/// 3D dam break to 0.3 s it took 3–4% less wall time than [`AUTO_STORED_LIST`] and 22% less
/// list memory (docs/performance.md, "The stored list's skin on the benchmark scene").
pub const AUTO_STORED_LIST_ACOUSTIC: NeighborKind = StepSize::Acoustic.auto_stored_list();

/// How far a solver moves the particles in a step, which sets the skin that
/// [`NeighborKind::Auto`] gives the stored list: a list built at `(1 + skin)·r` lasts until a
/// particle has moved `skin·r/2`, and each loop filters `(1 + skin)^d` times the neighbours,
/// so small steps favour a thin skin and large steps a thick one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepSize {
    /// The acoustic CFL step of weakly compressible SPH, `Δt ∝ h / (c0 + |v|)`: a particle
    /// moves a small fraction of `h` a step ([`AUTO_STORED_LIST_ACOUSTIC`]).
    Acoustic,
    /// The flow CFL step of the incompressible solvers, `Δt ∝ h / |v|`, about ten times
    /// longer ([`AUTO_STORED_LIST`]).
    Flow,
}

impl StepSize {
    /// The skin and rebuild interval of the stored list that [`NeighborKind::Auto`] picks
    /// for these steps.
    const fn skin_and_rebuild_every(self) -> (f64, usize) {
        match self {
            StepSize::Acoustic => (0.1, 1000),
            StepSize::Flow => (0.2, 20),
        }
    }
    /// The stored list that [`NeighborKind::Auto`] picks for these steps.
    pub const fn auto_stored_list(self) -> NeighborKind {
        let (skin, rebuild_every) = self.skin_and_rebuild_every();
        NeighborKind::StoredList { skin, rebuild_every }
    }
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
    /// Chosen from the particle set and the solver's steps by [`NeighborKind::resolve`]: the
    /// stored list of [`StepSize::auto_stored_list`] when its estimated memory fits 2048 MB,
    /// else [`NeighborKind::Grid`]. Every strategy gives the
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
    /// searched at `radius` by a solver with `steps`, and why: `Auto` (and `AutoWithin`)
    /// becomes the stored list of [`StepSize::auto_stored_list`] when its estimated memory
    /// fits the budget, else the grid; any other kind is returned as it is.
    ///
    /// The stored list pays whenever a step runs at least one neighbour loop: rebuilt every
    /// 10 updates it costs less than 0.4 of a grid query per step on top of its own cheap
    /// queries (docs/performance.md, "When the stored list pays"), and every scene runs two
    /// or more loops. Its memory is estimated from the lattice: `4 n_b + 28` bytes per
    /// particle with `n_b = V_d ((1 + skin) radius / dx)^d` stored candidates (`V_d` the unit
    /// ball's volume: 2, π, 4π/3).
    ///
    /// ```
    /// use sph_neighbors::{NeighborKind, StepSize, AUTO_STORED_LIST, AUTO_STORED_LIST_ACOUSTIC};
    /// let (k, _) = NeighborKind::Auto.resolve(30_000, 3, 0.02, 0.052, StepSize::Flow);
    /// assert_eq!(k, AUTO_STORED_LIST);
    /// let (k, why) = NeighborKind::Auto.resolve(30_000, 3, 0.02, 0.052, StepSize::Acoustic);
    /// assert_eq!(k, AUTO_STORED_LIST_ACOUSTIC);
    /// assert!(why.contains("skin 0.1"));
    /// let budget = NeighborKind::AutoWithin { memory_budget_mb: 1.0 };
    /// let (k, why) = budget.resolve(30_000, 3, 0.02, 0.052, StepSize::Acoustic);
    /// assert_eq!(k, NeighborKind::Grid);
    /// assert!(why.contains("budget"));
    /// ```
    pub fn resolve(
        &self,
        particles: usize,
        dim: usize,
        dx: f64,
        radius: f64,
        steps: StepSize,
    ) -> (NeighborKind, String) {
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
        let (skin, rebuild_every) = steps.skin_and_rebuild_every();
        let candidates = ball * ((1.0 + skin) * radius / dx).powi(dim.clamp(1, 3) as i32);
        let mb = particles as f64 * (4.0 * candidates + 28.0) / 1e6;
        if mb <= memory_budget_mb {
            (
                steps.auto_stored_list(),
                format!(
                    "stored list (skin {skin}, rebuilt at least every {rebuild_every} steps, for {steps:?} steps): \
                     ≈ {mb:.0} MB for {particles} particles fits the {memory_budget_mb} MB budget"
                ),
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
