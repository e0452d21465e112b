//! The [`Plugin`] trait and the stages of a rates evaluation.

use crate::StepContext;
use sph_core::{FieldError, Particles};
use sph_kernels::prelude::*;

/// When in a rates evaluation a plugin runs. The pipeline runs the stages in this order and,
/// within a stage, the plugins in registration order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stage {
    /// Density (summation) or its rate (continuity, diffusion).
    Density,
    /// The equation of state: pressure from density.
    Pressure,
    /// Boundary conditions that need the fluid's pressure (wall extrapolation).
    Boundary,
    /// Advection-velocity corrections (particle shifting, transport velocity) that the force
    /// terms may read.
    Transport,
    /// Accelerations: pressure force, viscosity, body forces, surface tension, ….
    Forces,
}

impl Stage {
    /// All stages in execution order.
    pub const ALL: [Stage; 5] = [Stage::Density, Stage::Pressure, Stage::Boundary, Stage::Transport, Stage::Forces];
}

/// How a plugin uses a field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// Reads it.
    Read,
    /// Writes (or accumulates into) it.
    Write,
}

/// One optional field a plugin declares (core fields — x, v, a, m, rho, p — always exist).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldUse {
    /// The field's name (see `sph_core::fields::names`).
    pub name: &'static str,
    /// Scalar (true) or vector (false).
    pub scalar: bool,
    /// Read or write.
    pub access: Access,
}

/// A physics plugin: a trait object in the [`crate::Pipeline`], run once per rates evaluation
/// in its [`Stage`].
///
/// A plugin owns parameters, never per-particle state: everything per particle lives in the
/// store, declared through [`Plugin::fields`] and registered by the pipeline before the first
/// step (a scene that names no plugin using a field never allocates it). Forces write rates
/// (`a`, `drho_dt`, …); integrators alone update the state (`x`, `v`; `m` is
/// constant). A distributed run relies on it: after each stage it brings the halo copies up
/// to their originals' `a`, `rho`, `p` and optional fields, not their `x`, `v`, `m`. A plugin reads neighbours through
/// `ctx.neighborhood(x, n_fluid)` and the pairwise loops of `sph-core`.
///
/// A downstream crate implements this trait with the public API alone and registers its
/// plugin beside ours (see `examples/plugin-drag` in the workspace).
pub trait Plugin<V: SphVector, K: Kernel>: Send + Sync {
    /// A short name for logs and timings.
    fn name(&self) -> &'static str;
    /// The stage it runs in.
    fn stage(&self) -> Stage;
    /// The optional fields it reads or writes; the pipeline registers those it writes.
    fn fields(&self) -> Vec<FieldUse> {
        Vec::new()
    }
    /// Called once, after the pipeline registered the declared fields: look up handles here.
    fn init(&mut self, _particles: &mut Particles<V>) -> Result<(), FieldError> {
        Ok(())
    }
    /// How many neighbour sweeps one [`Plugin::run`] chains, each reading what the one before
    /// it wrote for the neighbours (1: one sweep, or sweeps that read only what earlier stages
    /// wrote). A distributed run ([`crate::distributed`]) gives each sub-domain a halo this
    /// many support radii deep, so that a particle's sums see its neighbours' values as one
    /// process would: a plugin that chains two sweeps (normals, then curvature from them) says
    /// 2 here. Pointwise loops in between do not count.
    fn sweeps(&self) -> usize {
        1
    }
    /// Runs the plugin for one rates evaluation.
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>);
}
