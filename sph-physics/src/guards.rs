//! Guards against bad states ([`Guards`], [`GuardViolation`]) and the exclusion of particles
//! that leave the domain or exceed the speed limit ([`Excluded`]).
//!
//! A run that goes wrong must stop loudly, not write NaN frames for hours. After every step
//! [`crate::Simulation::step`] checks, in the parallel pass that finds the next time step:
//! every field of every particle is finite; every fluid density lies in
//! `[ρ_min/ρ0, ρ_max/ρ0]`; the time-step control's step is above its floor; the step just
//! taken kept the acoustic CFL number `(c0 + |v|max) dt / h` below its limit. A violation is
//! an error ([`crate::SimError::Guard`]) naming the particle, the field, the value, the step
//! and the time.
//!
//! Particles that leave the domain (across a non-periodic face) or move faster than
//! `max_speed` are instead *excluded*, as DualSPHysics does with its "out" particles: removed
//! from the store before the neighbour search sees them, and recorded ([`Excluded`]) with
//! their id, time, reason, position, velocity and mass so that no mass is lost unaccounted.

use serde::{Deserialize, Serialize};

/// The limits checked after every step. `Default` gives the limits of a scene that names
/// none (see each field).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Guards {
    /// The band `[min, max]` of `ρ/ρ0` every fluid particle must stay in. Default
    /// `[0.001, 2.0]`: a weakly-compressible fluid stays within a few % of ρ0 (Monaghan 1994
    /// picks c0 for 1%); twice ρ0 means a Tait pressure of 127 B, a run that has failed. The
    /// lower bound admits an isolated splash particle under summation density, `ρ = m W(0)`,
    /// which is 0.003 ρ0 for the widest kernel allowed (Gaussian, h/dx = 4, 3D).
    pub density_ratio: [f64; 2],
    /// The smallest time step (s) the time-step control may choose; 0 disables. A step that
    /// collapses (an acceleration blowing up) stops the run instead of stalling it. Steps
    /// shortened to land on an output time do not count.
    pub min_dt: f64,
    /// The largest acoustic CFL number `(c0 + |v|max) dt / h` of a step taken (default 1: no
    /// particle moves, nor sound travels, more than h in one step; Monaghan 1992 §10).
    pub max_cfl: f64,
    /// Fluid particles faster than this (m/s) are excluded; `f64::INFINITY` disables.
    pub max_speed: f64,
}

impl Default for Guards {
    fn default() -> Self {
        Self { density_ratio: [0.001, 2.0], min_dt: 0.0, max_cfl: 1.0, max_speed: f64::INFINITY }
    }
}

/// What a guard found wrong.
#[derive(Clone, Debug, PartialEq)]
pub enum GuardViolation {
    /// A field holds NaN or ±∞.
    NonFinite {
        /// The particle's global id.
        id: u64,
        /// Whether it is a wall particle.
        wall: bool,
        /// The field.
        field: String,
        /// Its value, formatted.
        value: String,
    },
    /// A fluid density left the band of [`Guards::density_ratio`].
    Density {
        /// The particle's global id.
        id: u64,
        /// Its density.
        rho: f64,
        /// The band `[min, max]` in kg/m^d.
        band: [f64; 2],
    },
    /// The time-step control chose a step below [`Guards::min_dt`].
    TimeStep {
        /// The step chosen (s).
        dt: f64,
        /// The floor (s).
        min_dt: f64,
    },
    /// The step taken broke the CFL limit [`Guards::max_cfl`].
    Cfl {
        /// The fastest fluid particle's id.
        id: u64,
        /// Its speed (m/s).
        speed: f64,
        /// The step taken (s).
        dt: f64,
        /// `(c0 + speed) dt / h`.
        cfl: f64,
        /// The limit.
        max: f64,
    },
}

impl std::fmt::Display for GuardViolation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GuardViolation::NonFinite { id, wall, field, value } => {
                let kind = if *wall { "wall" } else { "fluid" };
                let id = id & !sph_core::BOUNDARY_ID_BIT;
                write!(f, "{kind} particle {id} has {field} = {value}; every field must be a finite number")
            }
            GuardViolation::Density { id, rho, band } => write!(
                f,
                "fluid particle {id} has rho = {rho:.6e} kg/m^d, outside the allowed band [{:.6e}, {:.6e}] \
                 (guards.density_ratio times rho0)",
                band[0], band[1]
            ),
            GuardViolation::TimeStep { dt, min_dt } => write!(
                f,
                "the time-step control chose dt = {dt:.4e} s, below the floor guards.min_dt = {min_dt:e} s \
                 (an acceleration is blowing up)"
            ),
            GuardViolation::Cfl { id, speed, dt, cfl, max } => write!(
                f,
                "the step dt = {dt:e} s gave a CFL number (c0 + |v|) dt / h = {cfl:.3} above guards.max_cfl = {max} \
                 (fluid particle {id} at {speed:.4e} m/s); use a smaller fixed step or the adaptive control"
            ),
        }
    }
}

/// Why a particle was excluded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ExclusionReason {
    /// It crossed a non-periodic face of the domain.
    OutsideDomain,
    /// Its speed exceeded [`Guards::max_speed`].
    TooFast,
}

impl ExclusionReason {
    /// A short name for tables and logs: `outside_domain`, `too_fast`.
    pub fn name(self) -> &'static str {
        match self {
            ExclusionReason::OutsideDomain => "outside_domain",
            ExclusionReason::TooFast => "too_fast",
        }
    }
}

/// One excluded particle: who, when, why, and what it carried away.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Excluded {
    /// Its global id.
    pub id: u64,
    /// The step during which it was excluded (steps taken before it).
    pub step: u64,
    /// The simulated time of the evaluation that excluded it (s).
    pub time: f64,
    /// Why.
    pub reason: ExclusionReason,
    /// Its position (padded to 3 components).
    pub x: [f64; 3],
    /// Its velocity (padded).
    pub v: [f64; 3],
    /// Its mass.
    pub m: f64,
}
