//! # sph-core (skeleton)
//!
//! SoA particle storage and the SPH interpolation, gradient, divergence and Laplacian sums,
//! with the pairwise-loop extension point. Filled by the particle-store issue.
