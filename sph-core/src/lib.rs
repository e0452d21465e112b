//! # sph-core
//!
//! The particle store and the SPH sums built on `sph-kernels` and `sph-neighbors`:
//!
//! - [`Particles`]: structure-of-arrays storage with stable global ids; fluid and boundary
//!   particles in one store (fluid first); optional fields registered by name
//!   ([`fields`]) and allocated only when some plugin needs them; add, remove and permute
//!   keep every field in step; [`morton_permutation`] for cache-friendly order.
//! - [`Neighborhood::for_each_pair`]: the pairwise-loop extension point — for each particle
//!   `a`, for each neighbour `b` in id order, with `r_ab`, `|r_ab|`, `W_ab`, `∇W_ab`; parallel
//!   (rayon), gather-only, over any neighbour strategy.
//! - [`PairCache`]: the pairs of a sweep with one value each (`m_b ∇W_ab`), kept for the
//!   sweeps that follow at the same positions (an implicit solve's iterations).
//! - [`operators`]: interpolation (plain and Shepard), gradient (plain, difference,
//!   symmetric, Bonet–Lok corrected), difference divergence, Morris Laplacian, summation
//!   density and the continuity rate.
//!
//! ```
//! use sph_core::{Particles, ParticleInit, Neighborhood, operators::{self, Selection}};
//! use sph_kernels::{SmoothingKernel, WendlandC2};
//! use sph_neighbors::{NeighborKind, NeighborSearch};
//! use glam::DVec2;
//! let dx = 0.05;
//! let mut p = Particles::<DVec2>::new();
//! for i in 0..40 { for j in 0..40 {
//!     let x = DVec2::new(i as f64, j as f64) * dx;
//!     p.add_fluid(ParticleInit { x, v: DVec2::ZERO, m: 1000.0 * dx * dx, rho: 1000.0 });
//! } }
//! let kernel = SmoothingKernel::new(WendlandC2, 1.5 * dx);
//! let mut search = NeighborKind::Grid.build::<DVec2>(2.0 * 1.5 * dx, None).unwrap();
//! search.update(p.x(), p.ids()).unwrap();
//! let nh = Neighborhood::new(search.as_ref(), p.x(), kernel, p.n_fluid());
//! // the gradient of the linear field A = 3x + 2y with the corrected difference form
//! let a: Vec<f64> = p.x().iter().map(|x| 3.0 * x.x + 2.0 * x.y).collect();
//! let sel = Selection::all(p.fluid());
//! let mut l = vec![glam::DMat2::ZERO; p.len()];
//! operators::correction_matrices(&nh, &sel, p.m(), p.rho(), &mut l);
//! let mut grad = vec![DVec2::ZERO; p.len()];
//! operators::gradient_corrected(&nh, &sel, p.m(), p.rho(), &a, &l, &mut grad);
//! assert!((grad[0] - DVec2::new(3.0, 2.0)).length() < 1e-9); // even at a corner
//! ```

mod exact_sum;
pub mod fields;
pub mod operators;
mod ordering;
mod pair_cache;
mod pairs;
mod particles;
mod records;

pub use exact_sum::ExactSum;
pub use fields::{FieldError, FieldSet, ScalarField, VectorField};
pub use ordering::{morton_code, morton_permutation};
pub use pair_cache::PairCache;
pub use pairs::{NeighborList, Neighborhood, Pair, Sources, inv_r2_eta2};
pub use particles::{BOUNDARY_ID_BIT, FieldsMut, ParticleInit, Particles, StoreError, is_boundary_id};
