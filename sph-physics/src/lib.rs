//! # sph-physics (skeleton)
//!
//! This crate will hold the physics of the solver, built on `sph-core`'s particle store and
//! pairwise-loop extension point:
//!
//! - the plugin pipeline: physics plugins as trait objects, each declaring the fields it reads
//!   and writes and the stage it runs in (density → equation of state → forces → after
//!   integration);
//! - pressure (Tait / linear equation of state, symmetric pressure force), viscosity
//!   (Monaghan artificial, Morris laminar), density diffusion (δ-SPH), wall conditions (Adami
//!   2012 generalised wall, dynamic boundary particles), surface tension and heat exchange;
//! - integrators (symplectic kick–drift–kick, predictor–corrector) and time-step control.
//!
//! Nothing is implemented here yet; the fluid-solver issue fills it.
