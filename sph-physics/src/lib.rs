//! # sph-physics
//!
//! The physics of the solver, on top of `sph-core`'s store and pairwise loops:
//!
//! - [`Plugin`]: a trait object in the [`Pipeline`], declaring the optional fields it
//!   uses and the [`Stage`] it runs in (density → pressure → boundary → transport → forces). Downstream
//!   crates implement it with the public API alone.
//! - [`plugins`]: summation density; continuity with δ-SPH diffusion (Molteni–Colagrossi,
//!   Fourtakas); Tait / linear equation of state; symmetric pressure force; Monaghan
//!   artificial viscosity; laminar viscosity (Morris 1997, Monaghan 2005); body force; Adami
//!   2012 generalised walls; dynamic boundary particles (DBC); δ⁺-SPH particle shifting and
//!   the transport-velocity formulation (advection with `v + δv`); velocity damping.
//! - [`Sweep`] of [`AccelerationTerm`]s: pairwise force terms (pressure, viscosity) that share
//!   one neighbour sweep when fused (a tuple of terms is a term), or run alone.
//! - [`Simulation`]: particles + neighbour search + pipeline + [`IntegratorKind`]
//!   (kick–drift–kick, predictor–corrector) + [`TimeStepControl`] (adaptive CFL/force/viscous
//!   or fixed); positions are wrapped into the search's domain along its periodic axes.
//! - [`PressureSolver`]s ([`solvers`]): DFSPH (Bender & Koschier 2017) and IISPH (Ihmsen et
//!   al. 2014) in place of the equation of state and pressure force, with semi-implicit
//!   Euler steps bound by the flow speed instead of the speed of sound
//!   ([`Simulation::with_pressure_solver`]).

mod context;
pub mod distributed;
mod fused;
pub mod guards;
mod integrator;
mod material;
mod pipeline;
mod plugin;
pub mod plugins;
mod pressure_solver;
mod simulation;
pub mod solvers;

pub use context::StepContext;
pub use fused::{AccelerationTerm, PairFields, PairGeometry, Sweep, SweepFields, fill_p_over_rho2};
pub use guards::{Excluded, ExclusionReason, GuardViolation, Guards};
pub use integrator::{IntegratorKind, TimeStepControl, VERLET_EULER_EVERY, VERLET_RHO_BASE, VERLET_V_BASE};
pub use material::{EosKind, Material};
pub use pipeline::Pipeline;
pub use plugin::{Access, FieldUse, Plugin, Stage};
pub use pressure_solver::{DensityEstimate, PressureSolver, SolveReport, SolverTolerances, SolverTotals};
pub use simulation::{PhaseTimes, SimError, Simulation, SimulationSetup};
