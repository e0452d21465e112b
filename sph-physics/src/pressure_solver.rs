//! The [`PressureSolver`] trait: an implicit (incompressible) pressure solve in place of the
//! weakly-compressible equation of state and pressure force.

use crate::{FieldUse, StepContext};
use serde::{Deserialize, Serialize};
use sph_core::{FieldError, PairCache, Particles};
use sph_kernels::prelude::*;

/// The tolerances of an iterative pressure solve, as SPlisHSPlasH's users set them.
///
/// Errors are dimensionless: the density error is the mean over the fluid of the compression
/// `max(ρ*/ρ0 − 1, 0)` of the predicted density `ρ*`; the divergence error is the mean of
/// `max(Dρ/Dt, 0) Δt / ρ0`, the compression the velocity field would cause over one step.
/// With [`SolverTolerances::measured_feedback`] (the default) the simulation tightens the
/// density solve's stopping error by what the last step's motion added beyond the
/// prediction, so that the error *measured* at the next step (the summation density) stays
/// within `max_density_error` too ([`crate::solvers::DensityFeedback`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverTolerances {
    /// The largest mean density error accepted (1e-4 = 0.01%, SPlisHSPlasH's default).
    #[serde(default = "default_density_error")]
    pub max_density_error: f64,
    /// The largest mean divergence error accepted (1e-3 = 0.1%; DFSPH only).
    #[serde(default = "default_divergence_error")]
    pub max_divergence_error: f64,
    /// At most this many iterations per solve (100).
    #[serde(default = "default_max_iterations")]
    pub max_iterations: u32,
    /// At least this many density iterations per step (2, as in SPlisHSPlasH).
    #[serde(default = "default_min_iterations")]
    pub min_iterations: u32,
    /// Whether the density solve stops below `max_density_error` by the mismatch measured
    /// between its prediction and the next step's summation density
    /// ([`crate::solvers::DensityFeedback`]; true). `false` stops on the prediction alone, as
    /// the published solvers and SPlisHSPlasH do.
    #[serde(default = "default_measured_feedback")]
    pub measured_feedback: bool,
}

fn default_density_error() -> f64 {
    1e-4
}
fn default_divergence_error() -> f64 {
    1e-3
}
fn default_max_iterations() -> u32 {
    100
}
fn default_min_iterations() -> u32 {
    2
}
fn default_measured_feedback() -> bool {
    true
}

impl Default for SolverTolerances {
    fn default() -> Self {
        Self {
            max_density_error: default_density_error(),
            max_divergence_error: default_divergence_error(),
            max_iterations: default_max_iterations(),
            min_iterations: default_min_iterations(),
            measured_feedback: default_measured_feedback(),
        }
    }
}

/// Where an implicit solver takes each fluid particle's density `ρ_a` from at the start of a
/// step (the `ρ_a` of the predicted density `ρ*_a = ρ_a + Δt Dρ_a/Dt`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum DensityEstimate {
    /// `ρ_a = Σ_b m_b W_ab` at the new positions (Monaghan 1992, eq. 2.7), as DFSPH and IISPH
    /// are published and SPlisHSPlasH runs them. At a free surface the missing neighbours
    /// read as expansion: the top layers carry no pressure, the fluid below must hold them,
    /// and no lattice is an equilibrium, so a surface at rest re-packs. Measured on
    /// `hydrostatic-2d` (DFSPH, dx = 0.05 m, t = 2 s): the top 0.3 m disordered, the pressure
    /// 7.7% (L2) off ρ0 g (H − z), 0.098 m/s of motion.
    Summation,
    /// `ρ_a = max(Σ_b m_b W_ab, ρ̃_a)`, `ρ̃_a` the density the last solve predicted for the
    /// particle (the continuity equation the solve enforces, carried to the next step:
    /// `ρ̃^{n+1} = ρ*` with the corrected velocity; at the start, the store's `ρ`, which must
    /// be the rest state — the scene's blocks give ρ0). Where the summation is deficient (a
    /// free surface) the carried density keeps a surface layer at rest at ρ0, so it carries
    /// its share of the weight as in the continuum and the lattice is an equilibrium;
    /// elsewhere the summation density rules, so the positions cannot drift into
    /// compression. Same case: the lattice kept, 1.8% (L2), 1.5e-3 m/s. (The carried density
    /// alone, without the max, let the summation density drift to 0.82% mean compression in
    /// a 2D collapse (16× its tolerance) and 0.1% in the 3D dam break (10×): measured.)
    #[default]
    Hybrid,
}

/// What one iterative solve did: iterations and the error it reached.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveReport {
    /// Iterations taken.
    pub iterations: u32,
    /// The mean error reached (see [`SolverTolerances`]).
    pub error: f64,
}

/// An implicit pressure solver. It replaces the equation of state and the pressure force
/// (and the density plugins): the [`crate::Simulation`] built with one
/// ([`crate::Simulation::with_pressure_solver`]) takes semi-implicit Euler steps
///
/// 1. `v* = v + Δt a` with the non-pressure accelerations `a` of the pipeline;
/// 2. [`PressureSolver::project`]: correct `v*` so that the density predicted for the end of
///    the step is the rest density, writing `p`;
/// 3. `x ← x + Δt v*`, update the neighbours, [`PressureSolver::prepare`] (the density,
///    [`DensityEstimate`]; the solver's factors, DFSPH's divergence solve), then the pipeline
///    (viscosity, gravity, surface tension, heat, …) for the next step's `a`.
///
/// Plugins do not know which solver runs: they read `ρ`, `p`, `v` and add into `a` as they do
/// with the weakly-compressible solver. Per-particle state that must survive a step (warm
/// starts) lives in fields the solver declares, so it follows reordering, exclusion and
/// checkpoints.
pub trait PressureSolver<V: SphVector, K: Kernel>: Send + Sync {
    /// A short name for logs (`"dfsph"`, `"iisph"`).
    fn name(&self) -> &'static str;
    /// The fields it keeps in the store (all written; registered by the simulation).
    fn fields(&self) -> Vec<FieldUse> {
        Vec::new()
    }
    /// Called once after its fields are registered: look up handles here.
    fn init(&mut self, _particles: &mut Particles<V>) -> Result<(), FieldError> {
        Ok(())
    }
    /// At new positions, the neighbours updated: the density ([`DensityEstimate`]) and whatever the
    /// solve needs, and, for DFSPH, the divergence solve on `v` (`ctx.dt` the step just
    /// taken; none at `ctx.dt = 0`). Returns the divergence solve's report, if it ran one.
    fn prepare(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) -> Option<SolveReport>;
    /// Corrects the predicted velocity `v*` (in `v`) with the pressure acceleration so that
    /// the density at `x + Δt v*` is the rest density within `max_density_error` (the mean
    /// error of [`SolverTolerances`] at which the solve stops: the simulation passes the
    /// tolerance, tightened by [`crate::solvers::DensityFeedback`]); writes `p`.
    fn project(
        &mut self,
        ctx: &StepContext<'_, V, K>,
        particles: &mut Particles<V>,
        max_density_error: f64,
    ) -> SolveReport;
    /// The tolerances.
    fn tolerances(&self) -> &SolverTolerances;
    /// The fluid's summation density `Σ_b m_b W_ab` at the last [`PressureSolver::prepare`],
    /// from which the simulation measures the density error: `ρ` itself unless the solver
    /// carries ρ over steps ([`DensityEstimate::Hybrid`]).
    fn summation_density<'a>(&'a self, particles: &'a Particles<V>) -> &'a [V::Real] {
        &particles.rho()[..particles.n_fluid()]
    }
    /// The table of `m_b ∇W_ab` the last [`PressureSolver::prepare`] built, if it built one:
    /// the fluid targets [`StepContext::fluid_targets`] with all their neighbours (fluid and
    /// walls) in id order, at the current positions. The simulation lends it to the plugins
    /// of the same evaluation ([`StepContext::pair_gradients`]), so that a pairwise force
    /// streams it instead of searching and evaluating the kernel again. `None` by default.
    fn pair_gradients(&self) -> Option<&PairCache<V>> {
        None
    }
}

/// Running totals of a pressure solver's work and error over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolverTotals {
    /// Steps solved.
    pub steps: u64,
    /// Density iterations, summed.
    pub density_iterations: u64,
    /// Divergence iterations, summed (DFSPH).
    pub divergence_iterations: u64,
    /// The last step's density solve.
    pub last_density: SolveReport,
    /// The last step's divergence solve (DFSPH).
    pub last_divergence: Option<SolveReport>,
    /// The sum over steps of the measured mean density error (summation density at the start
    /// of each step: mean of `max(ρ/ρ0 − 1, 0)` over the fluid).
    pub sum_density_error: f64,
    /// The largest measured mean density error of a step.
    pub max_density_error: f64,
}

impl SolverTotals {
    /// Mean density iterations per step.
    pub fn mean_density_iterations(&self) -> f64 {
        self.density_iterations as f64 / (self.steps.max(1)) as f64
    }
    /// Mean divergence iterations per step.
    pub fn mean_divergence_iterations(&self) -> f64 {
        self.divergence_iterations as f64 / (self.steps.max(1)) as f64
    }
    /// The measured mean density error, averaged over the steps.
    pub fn mean_density_error(&self) -> f64 {
        self.sum_density_error / (self.steps.max(1)) as f64
    }
}
