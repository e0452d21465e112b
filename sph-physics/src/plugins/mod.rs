//! The physics plugins shipped with sph-physics, one file per method.

mod adami_wall;
mod akinci_surface_tension;
mod artificial_viscosity;
mod body_force;
mod buoyancy;
mod continuity;
mod dynamic_boundary;
mod eos;
mod heat_conduction;
mod laminar_viscosity;
mod particle_shifting;
mod pressure_force;
mod simd_gather;
mod summation;
mod surface_tension;
mod transport_velocity;
mod velocity_damping;

pub use adami_wall::{AdamiWall, WALL_VELOCITY};
pub use akinci_surface_tension::{AkinciSurfaceTension, adhesion_shape, cohesion_shape, mean_field_tension_per_gamma};
pub use artificial_viscosity::ArtificialViscosity;
pub use body_force::BodyForce;
pub use buoyancy::Buoyancy;
pub use continuity::{ContinuityDensity, ContinuityWithForces, DensityDiffusion, HydrostaticDensity};
pub use dynamic_boundary::DynamicBoundary;
pub use eos::EquationOfState;
pub use heat_conduction::HeatConduction;
pub use laminar_viscosity::{LaminarViscosity, ViscosityForm};
pub use particle_shifting::ParticleShifting;
pub use pressure_force::PressureForce;
pub use summation::SummationDensity;
pub use surface_tension::ContinuumSurfaceForce;
pub use transport_velocity::TransportVelocity;
pub use velocity_damping::VelocityDamping;
