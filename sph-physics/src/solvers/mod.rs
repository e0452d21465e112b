//! The implicit pressure solvers ([`crate::PressureSolver`]), one file per method.

mod common;
mod dfsph;
mod feedback;
mod iisph;

pub use common::{CHEBYSHEV_RHO, compression};
pub use dfsph::{DFSPH_ALPHA, DFSPH_KAPPA, DFSPH_KAPPA_V, Dfsph};
pub use feedback::{DensityFeedback, FEEDBACK_DECAY, FEEDBACK_FLOOR, FEEDBACK_SAFETY, FEEDBACK_SLACK};
pub use iisph::Iisph;
