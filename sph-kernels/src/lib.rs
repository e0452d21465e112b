//! # sph-kernels
//!
//! Smoothing kernels for SPH and the scalar/vector abstraction that every layer of the
//! workspace (`sph-neighbors`, `sph-core`, `sph-physics`, `sph-app`) is generic over.
//!
//! - [`Real`]: the scalar, `f64` (default) or `f32`.
//! - [`SphVector`]: a vector of `DIM` = 1, 2 or 3 components over `Real`, implemented for
//!   `f32`/`f64` (1D) and glam's `Vec2`, `Vec3`, `DVec2`, `DVec3`.
//! - [`Kernel`]: a dimensionless shape `f(q)` with support `κ` and normalisation `σ_d`, so that
//!   `W(r, h) = σ_d / h^d f(r/h)`. Implemented by [`CubicSpline`], [`QuinticSpline`],
//!   [`WendlandC2`], [`WendlandC4`], [`WendlandC6`] and [`Gaussian`]; downstream crates add
//!   their own.
//! - [`SmoothingKernel`]: a kernel bound to `h`, evaluating `W`, `dW/dr` and `∇W`.
//! - [`KernelKind`]: the scene's choice by name (serde), dispatched once by
//!   [`KernelKind::visit`].
//! - [`lattice_moments`]: the Shepard and gradient sums on a regular lattice.
//!
//! | kernel | support | σ_1 | σ_2 | σ_3 | source |
//! |---|---|---|---|---|---|
//! | cubic spline | 2h | 2/3 | 10/(7π) | 1/π | Monaghan 1992 |
//! | quintic spline | 3h | 1/120 | 7/(478π) | 1/(120π) | Morris, Fox & Zhu 1997 |
//! | Wendland C2 | 2h | 5/8 | 7/(4π) | 21/(16π) | Dehnen & Aly 2012 |
//! | Wendland C4 | 2h | 3/4 | 9/(4π) | 495/(256π) | Dehnen & Aly 2012 |
//! | Wendland C6 | 2h | 55/64 | 39/(14π) | 1365/(512π) | Dehnen & Aly 2012 |
//! | Gaussian | κh (3h) | renormalised | | | Gingold & Monaghan 1977 |
//!
//! ```
//! use sph_kernels::{SmoothingKernel, WendlandC2, SphVector};
//! use glam::DVec3;
//! let k = SmoothingKernel::<DVec3, _>::new(WendlandC2, 0.01);
//! let r_ab = DVec3::new(0.004, 0.0, 0.003);
//! let (w, grad_w) = k.w_and_grad(r_ab, r_ab.length());
//! assert!(w > 0.0 && grad_w.x < 0.0);
//! ```

mod cubic;
mod gaussian;
mod kernel;
mod kind;
mod lattice;
mod quintic;
mod real;
mod smoothing;
mod vector;
mod wendland;

pub use cubic::CubicSpline;
pub use gaussian::Gaussian;
pub use kernel::Kernel;
pub use kind::{KernelKind, KernelParamError, KernelVisitor};
pub use lattice::{LatticeMoments, lattice_moments};
pub use quintic::QuinticSpline;
pub use real::Real;
pub use smoothing::SmoothingKernel;
pub use vector::SphVector;
pub use wendland::{WendlandC2, WendlandC4, WendlandC6};

/// `num_traits` re-exported, so that downstream crates use the same `Float` methods of [`Real`].
pub use num_traits;

/// The traits needed to write generic SPH code: `use sph_kernels::prelude::*;`.
pub mod prelude {
    pub use crate::{Kernel, Real, SphVector};
    pub use num_traits::{Float, FloatConst, One, Zero};
}
