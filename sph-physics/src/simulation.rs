//! [`Simulation`]: particles + neighbour search + pipeline + integrator, stepped in time.

use crate::distributed::{Halo, HaloError, HaloLink, HaloSync};
use crate::guards::{Excluded, ExclusionReason, GuardViolation, Guards};
use crate::{
    Access, IntegratorKind, Material, Pipeline, PressureSolver, SolveReport, SolverTotals, Stage, StepContext,
    TimeStepControl, VERLET_EULER_EVERY, VERLET_RHO_BASE, VERLET_V_BASE, solvers::DensityFeedback,
};
use rayon::prelude::*;
use sph_core::fields::names::{CONDUCTIVITY, DRHO_DT, DTEMPERATURE_DT, HEAT_CAPACITY, SHIFT_VELOCITY, TEMPERATURE};
use sph_core::{FieldError, Particles, ScalarField, VectorField};
use sph_kernels::SmoothingKernel;
use sph_kernels::prelude::*;
use sph_neighbors::{Domain, NeighborError, NeighborSearch, par_any};
use std::time::{Duration, Instant};
use thiserror::Error;

/// The most particles one piece of a parallel pass over the store holds (`with_max_len`):
/// rayon's adaptive split leaves a few large pieces per thread, and a pass ends when the
/// thread with the last one does, later when one core runs slower than the other (as a
/// shared host's do). Pieces of 16 384 particles (tens of µs of a streaming pass) let the
/// faster thread take the rest ([`sph_core`]'s sweeps do the same with pieces of 1024 targets).
pub(crate) const PIECE: usize = 16_384;

/// The split of the per-step streaming passes over the store: pieces of at least 4 096
/// particles (so that a pass over a small store does not cost more in rayon's bookkeeping
/// than in its work) and at most [`PIECE`].
pub(crate) trait InPieces: IndexedParallelIterator {
    /// `self.with_min_len(4096).with_max_len(PIECE)`.
    fn in_pieces(self) -> rayon::iter::MaxLen<rayon::iter::MinLen<Self>> {
        self.with_min_len(4096).with_max_len(PIECE)
    }
}

impl<I: IndexedParallelIterator> InPieces for I {}

/// Why a simulation cannot be set up or cannot go on.
#[derive(Debug, Error)]
pub enum SimError {
    /// The neighbour search refused the positions (NaN, outside the domain, …).
    #[error("step {step}, t = {time:.6} s: {source}")]
    Neighbors {
        /// The step.
        step: u64,
        /// The time.
        time: f64,
        /// The cause.
        source: NeighborError,
    },
    /// A plugin's fields could not be wired.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// The time step is not positive and finite (e.g. a NaN acceleration).
    #[error("step {step}, t = {time:.6} s: time step {dt} is not a positive finite number")]
    BadTimeStep {
        /// The step.
        step: u64,
        /// The time.
        time: f64,
        /// The offending step.
        dt: f64,
    },
    /// A guard found a bad state after a step ([`Guards`]).
    #[error("step {step}, t = {time:.6} s: {violation}")]
    Guard {
        /// The step that produced the state (steps taken, this one included).
        step: u64,
        /// The time reached.
        time: f64,
        /// What is wrong.
        violation: GuardViolation,
    },
    /// The domain decomposition of a distributed run cannot go on.
    #[error("step {step}, t = {time:.6} s: {source}")]
    Halo {
        /// The step.
        step: u64,
        /// The time.
        time: f64,
        /// The cause.
        source: HaloError,
    },
}

/// What a [`Simulation`] is made of.
pub struct SimulationSetup<V: SphVector, K: Kernel> {
    /// The particles (fluid first, then walls).
    pub particles: Particles<V>,
    /// The neighbour search, radius ≥ the kernel support.
    pub search: Box<dyn NeighborSearch<V>>,
    /// The plugins.
    pub pipeline: Pipeline<V, K>,
    /// The kernel bound to h.
    pub kernel: SmoothingKernel<V, K>,
    /// The material.
    pub material: Material,
    /// The body force.
    pub gravity: V,
    /// The integrator.
    pub integrator: IntegratorKind,
    /// The time-step control.
    pub time_step: TimeStepControl,
}

/// Wall time spent in each phase of the stepping.
#[derive(Clone, Debug, Default)]
pub struct PhaseTimes {
    /// Neighbour search updates.
    pub neighbors: Duration,
    /// Integration (state updates, dt).
    pub integrate: Duration,
    /// Reordering the particles in memory ([`Simulation::set_reorder_every`]).
    pub reorder: Duration,
    /// The implicit pressure solver ([`PressureSolver::prepare`] and
    /// [`PressureSolver::project`]: its factors, its solves and its neighbour sweeps).
    pub pressure_solver: Duration,
    /// Rates evaluations.
    pub evaluations: u64,
    /// Neighbour-structure rebuilds ([`sph_neighbors::UpdateInfo::rebuilt`]): one per update
    /// for the grid, the kd-tree and brute force; for the stored list, how often its skin ran
    /// out, its `rebuild_every` came round, or the particles were reordered or excluded.
    pub neighbor_rebuilds: u64,
    /// Reorderings done.
    pub reorders: u64,
}

/// A running simulation.
pub struct Simulation<V: SphVector, K: Kernel> {
    particles: Particles<V>,
    search: Box<dyn NeighborSearch<V>>,
    pipeline: Pipeline<V, K>,
    kernel: SmoothingKernel<V, K>,
    material: Material,
    gravity: V,
    integrator: IntegratorKind,
    time_step: TimeStepControl,
    time: f64,
    step: u64,
    dt: f64,
    drho: Option<ScalarField>,
    /// `(T, dT/dt)` when a plugin computes a temperature rate.
    heat: Option<(ScalarField, ScalarField)>,
    /// The largest thermal diffusivity `k/(ρ c_p)` of the fluid at the start (0 without heat).
    alpha_max: f64,
    t0: Vec<V::Real>,
    shift: Option<VectorField>,
    /// The Verlet integrator's previous-step fields ([`VERLET_V_BASE`], and
    /// [`VERLET_RHO_BASE`] with a continuity density), when it runs.
    verlet: Option<(VectorField, Option<ScalarField>)>,
    periodic: Option<Domain<V>>,
    x0: Vec<V>,
    v0: Vec<V>,
    rho0: Vec<V::Real>,
    reorder_every: Option<u64>,
    times: PhaseTimes,
    guards: Guards,
    /// The search's domain (exclusion across its non-periodic faces).
    domain: Option<Domain<V>>,
    excluded: Vec<Excluded>,
    /// The state before the current step, kept when [`Simulation::set_keep_last_good`].
    last_good: Option<Box<LastGood<V>>>,
    /// Whether a step is under way (errors then name the step being taken).
    stepping: bool,
    /// The implicit pressure solver, if any ([`Simulation::with_pressure_solver`]).
    solver: Option<Box<dyn PressureSolver<V, K>>>,
    /// Its work and error so far.
    solver_totals: SolverTotals,
    /// The divergence solve and measured density error of the last evaluation.
    solver_pending: (Option<SolveReport>, f64),
    /// The density solve's stopping tolerance from the measured error
    /// ([`SolverTolerances::measured_feedback`]).
    feedback: DensityFeedback,
    /// An upper bound on the time step (s), if any.
    max_dt: Option<f64>,
    /// Whether an implicit solver's per-step state (the neighbour search, its factors and
    /// pair cache, which the next projection reads before any evaluation) lags the store:
    /// set by whatever changes the store between steps ([`Simulation::reorder`],
    /// [`Simulation::rewind`], [`Simulation::particles_mut`]); cleared by the rebuild at the
    /// start of the next step or by [`Simulation::refresh`].
    solver_stale: bool,
    /// The domain decomposition of a distributed run ([`Simulation::set_halo`]).
    halo: Option<Box<dyn Halo<V>>>,
    /// A bound on how far a fluid particle moves in the next step (m), from the global
    /// largest speed and acceleration: the halo's allowance for motion.
    motion: f64,
}

/// The state at the start of a step, to rewind to when the step fails a guard.
struct LastGood<V: SphVector> {
    particles: Particles<V>,
    clock: (f64, u64, f64),
    feedback: DensityFeedback,
    excluded: usize,
}

/// What the guard pass over the particles found: the largest fluid speed and acceleration
/// (for the next step) and the bad particle of lowest id, if any.
#[derive(Clone)]
struct Scan {
    v_max2: f64,
    fastest: u64,
    a_max2: f64,
    bad: Option<(u64, GuardViolation)>,
}

impl Scan {
    /// No motion yet (the identity of [`Scan::merge_motion`]).
    const STILL: (f64, u64, f64) = (0.0, 0, 0.0);
    /// Combines two partial maxima `(|v|², id, |a|²)`: the faster (ties to the lower id, so
    /// the result does not depend on how rayon splits the range) and the larger `|a|²`.
    fn merge_motion(a: (f64, u64, f64), b: (f64, u64, f64)) -> (f64, u64, f64) {
        let (v_max2, fastest) = match a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)) {
            std::cmp::Ordering::Less => (b.0, b.1),
            _ => (a.0, a.1),
        };
        (v_max2, fastest, a.2.max(b.2))
    }
    /// The bad particle of lower id of two partial scans.
    fn lowest_bad(a: Option<(u64, GuardViolation)>, b: Option<(u64, GuardViolation)>) -> Option<(u64, GuardViolation)> {
        match (a, b) {
            (Some(x), Some(y)) => Some(if x.0 <= y.0 { x } else { y }),
            (x, y) => x.or(y),
        }
    }
}

/// The [`StepContext`] of simulation `$sim` at its clock, with time step `$dt`, the owned
/// counts `$owned` and the halo link `$link` (a distributed run's). A macro, not a method, so
/// that it borrows only the fields it reads and leaves `solver`, `particles` and `halo` free
/// to be borrowed mutably beside it.
macro_rules! step_context {
    ($sim:expr, $dt:expr, $owned:expr, $link:expr) => {
        StepContext {
            search: $sim.search.as_ref(),
            kernel: $sim.kernel,
            material: &$sim.material,
            gravity: $sim.gravity,
            time: $sim.time,
            dt: $dt,
            step: $sim.step,
            owned: $owned,
            halo: $link.as_ref().map(|l| l as &dyn HaloSync<_>),
            pair_gradients: None,
        }
    };
}

impl<V: SphVector, K: Kernel> Simulation<V, K> {
    /// Wires the plugins' fields, evaluates the rates at t = 0 and chooses the first step.
    pub fn new(setup: SimulationSetup<V, K>) -> Result<Self, SimError> {
        Self::build(setup, None)
    }

    /// Like [`Simulation::new`], with an implicit pressure solver (DFSPH, IISPH, …) in place
    /// of the weakly-compressible pressure: each step is then a semi-implicit Euler step
    /// (`v* = v + Δt a`, the solver's projection, `x += Δt v*`; [`PressureSolver`]) whatever
    /// `setup.integrator` says, and the time-step control sees no speed of sound (`c0 = 0`:
    /// the CFL condition is on the flow speed, `dt = cfl h / |v|max`, bounded by the force
    /// and viscous conditions and [`Simulation::set_max_dt`]). The pipeline must not hold
    /// a density, equation-of-state or pressure-force plugin: the solver does their work.
    pub fn with_pressure_solver(
        setup: SimulationSetup<V, K>,
        solver: Box<dyn PressureSolver<V, K>>,
    ) -> Result<Self, SimError> {
        Self::build(setup, Some(solver))
    }

    fn build(
        setup: SimulationSetup<V, K>,
        mut solver: Option<Box<dyn PressureSolver<V, K>>>,
    ) -> Result<Self, SimError> {
        let SimulationSetup { mut particles, search, mut pipeline, kernel, material, gravity, integrator, time_step } =
            setup;
        if let Some(solver) = solver.as_mut() {
            for f in solver.fields().into_iter().filter(|f| f.access == Access::Write) {
                if f.scalar {
                    particles.register_scalar(f.name, V::Real::zero())?;
                } else {
                    particles.register_vector(f.name, V::ZERO)?;
                }
            }
            solver.init(&mut particles)?;
        }
        pipeline.init(&mut particles)?;
        let drho = particles.scalar_handle(DRHO_DT).ok();
        let shift = particles.vector_handle(SHIFT_VELOCITY).ok();
        let heat = particles.scalar_handle(TEMPERATURE).ok().zip(particles.scalar_handle(DTEMPERATURE_DT).ok());
        let alpha_max = match (particles.scalar_handle(CONDUCTIVITY), particles.scalar_handle(HEAT_CAPACITY)) {
            (Ok(k), Ok(c)) => {
                let n = particles.n_fluid();
                let (k, c, rho) = (&particles.scalar(k)[..n], &particles.scalar(c)[..n], &particles.rho()[..n]);
                k.iter().zip(c).zip(rho).map(|((k, c), r)| (*k / (*c * *r)).as_f64()).fold(0.0, f64::max)
            }
            _ => 0.0,
        };
        let verlet = match integrator {
            IntegratorKind::Verlet if solver.is_none() => {
                let v = particles.register_vector(VERLET_V_BASE, V::ZERO)?;
                let rho = drho.map(|_| particles.register_scalar(VERLET_RHO_BASE, V::Real::zero())).transpose()?;
                Some((v, rho))
            }
            _ => None,
        };
        let domain = search.domain();
        let periodic = domain.filter(|d| d.any_periodic());
        let mut sim = Self {
            particles,
            search,
            pipeline,
            kernel,
            material,
            gravity,
            integrator,
            time_step,
            time: 0.0,
            step: 0,
            dt: 0.0,
            drho,
            heat,
            alpha_max,
            t0: Vec::new(),
            shift,
            verlet,
            periodic,
            x0: Vec::new(),
            v0: Vec::new(),
            rho0: Vec::new(),
            reorder_every: None,
            times: PhaseTimes::default(),
            guards: Guards::default(),
            domain,
            excluded: Vec::new(),
            last_good: None,
            stepping: false,
            solver,
            solver_totals: SolverTotals::default(),
            solver_pending: (None, 0.0),
            feedback: DensityFeedback::default(),
            max_dt: None,
            solver_stale: false,
            halo: None,
            motion: 0.0,
        };
        sim.evaluate()?;
        sim.dt = sim.next_dt(None)?;
        Ok(sim)
    }

    /// The implicit pressure solver's name, if one runs.
    pub fn pressure_solver(&self) -> Option<&'static str> {
        self.solver.as_ref().map(|s| s.name())
    }
    /// The implicit pressure solver's iterations and errors so far (all zero without one).
    pub fn solver_totals(&self) -> &SolverTotals {
        &self.solver_totals
    }
    /// Bounds every later time step by `max_dt` (s), e.g. the first steps of an
    /// incompressible run at rest, where the flow-speed CFL condition gives no bound.
    pub fn set_max_dt(&mut self, max_dt: Option<f64>) {
        self.max_dt = max_dt.filter(|d| *d > 0.0);
        if let Some(m) = self.max_dt {
            self.dt = self.dt.min(m);
        }
    }
    /// Runs this simulation as one rank of a distributed run: `halo` decomposes the domain
    /// ([`crate::distributed::SlabDecomposition`]); each step then starts with its
    /// [`Halo::prepare`] (migration, the halo copies), each stage of an evaluation ends with
    /// its [`Halo::refresh`], and the time step comes from the global largest speed and
    /// acceleration. The store must hold the whole initial state (every rank the same); from
    /// the first step on it holds this rank's particles and its halo copies
    /// ([`Simulation::is_owned`]). The owned particles' state is then bit-identical to one
    /// process's, whatever the number of ranks (the `distributed` tests check it).
    ///
    /// An implicit pressure solver (DFSPH, IISPH) refreshes the copies between its sweeps
    /// and reduces its error over the ranks exactly ([`StepContext::halo`]), so its iteration
    /// counts, too, are those of one process.
    pub fn set_halo(&mut self, halo: Box<dyn Halo<V>>) -> Result<(), SimError> {
        self.halo = Some(halo);
        // the motion bound of the next step for the state as it is now (a resumed state's
        // too); every rank holds the whole store here, so the local maxima are global
        let scan = self.scan();
        let h = self.kernel.h().as_f64();
        self.motion = self.halo_motion(scan.v_max2.sqrt().max(self.drift_speed()), scan.a_max2.sqrt(), self.dt, h);
        // decompose now, so that output and probes before the first step see this rank's part
        self.prepare_halo(true)?;
        if self.solver.is_some() { self.refresh() } else { self.update_search() }
    }

    /// The halo's [`Halo::prepare`] for the next step.
    fn prepare_halo(&mut self, strict: bool) -> Result<(), SimError> {
        if let Some(halo) = self.halo.as_mut() {
            // (an implicit solver refreshes the copies after each of its sweeps: one support
            // is its reach, which `max_sweeps` always covers)
            let reach = self.pipeline.max_sweeps() as f64 * self.search.radius().as_f64();
            let (step, time) = (self.step, self.time);
            let changed = halo
                .prepare(&mut self.particles, step, reach, self.motion, strict)
                .map_err(|source| SimError::Halo { step, time, source })?;
            // a new halo, or the kept one's particles arranged again, changed the store: the
            // solver's per-step state follows it (agreed across ranks before it is rebuilt)
            if changed {
                self.mark_solver_stale();
            }
        }
        Ok(())
    }
    /// The domain decomposition, in a distributed run.
    pub fn halo(&self) -> Option<&dyn Halo<V>> {
        self.halo.as_deref()
    }
    /// The domain decomposition, in a distributed run (for its collective operations).
    pub fn halo_mut(&mut self) -> Option<&mut (dyn Halo<V> + 'static)> {
        self.halo.as_deref_mut()
    }
    /// Whether particle `i` of the store is this rank's own (always, outside a distributed
    /// run) rather than a halo copy: output, probes and statistics read the owned ones.
    pub fn is_owned(&self, i: usize) -> bool {
        self.halo.as_ref().is_none_or(|h| !h.is_halo(self.particles.ids()[i]))
    }
    /// The particles.
    pub fn particles(&self) -> &Particles<V> {
        &self.particles
    }
    /// The particles, for changing the state between steps (restoring a checkpoint,
    /// injecting fluid). The rates (`a`, `drho_dt`, …) are those of the last evaluation and
    /// are used as they are by the next step's first kick, so a restored state must bring its
    /// rates too; the fields' layout (which fields exist) must not change. The next step
    /// rebuilds an implicit solver's per-step state for the store as changed.
    pub fn particles_mut(&mut self) -> &mut Particles<V> {
        self.mark_solver_stale();
        &mut self.particles
    }
    /// Brings the neighbour search, and an implicit pressure solver's per-step state (its
    /// [`PressureSolver::prepare`] at `Δt = 0`: factors, density, wall weights; no divergence
    /// solve), up to the store as it is now, without the pipeline. The next step does this by
    /// itself after the store was changed between steps (a checkpoint applied through
    /// [`Simulation::particles_mut`], [`Simulation::reorder`], [`Simulation::rewind`]); call
    /// it when something reads [`Simulation::search`] before that step (probes, statistics).
    /// The state is unchanged (the `Hybrid` density's max is idempotent), so a resumed run
    /// stays bit-identical to one done in one go.
    pub fn refresh(&mut self) -> Result<(), SimError> {
        self.refresh_solver()?;
        self.solver_stale = false;
        Ok(())
    }

    /// Marks an implicit solver's per-step state as lagging the store (see `solver_stale`).
    fn mark_solver_stale(&mut self) {
        self.solver_stale |= self.solver.is_some();
    }

    /// Updates the neighbour search to the current positions.
    fn update_search(&mut self) -> Result<(), SimError> {
        let (step, time) = (self.step, self.time);
        let (x, ids) = (self.particles.x(), self.particles.ids());
        let info = self.search.update(x, ids).map_err(|source| SimError::Neighbors { step, time, source })?;
        self.times.neighbor_rebuilds += u64::from(info.rebuilt);
        Ok(())
    }

    fn refresh_solver(&mut self) -> Result<(), SimError> {
        self.update_search()?;
        if let Some(solver) = self.solver.as_mut() {
            let owned = self.halo.as_ref().and_then(|h| h.owned_counts());
            let link = self.halo.as_deref_mut().map(HaloLink::new);
            let ctx = step_context!(self, 0.0, owned, link);
            let t0 = Instant::now();
            solver.prepare(&ctx, &mut self.particles);
            self.times.pressure_solver += t0.elapsed();
        }
        Ok(())
    }

    /// The state of the density solve's feedback ([`DensityFeedback`]; its default without
    /// an implicit solver or before the first step), for a checkpoint.
    pub fn density_feedback(&self) -> DensityFeedback {
        self.feedback
    }
    /// Sets the density solve's feedback, as when restoring a checkpoint that stored
    /// [`Simulation::density_feedback`].
    pub fn restore_density_feedback(&mut self, feedback: DensityFeedback) {
        self.feedback = feedback;
    }
    /// Sets the clock — time, steps taken, next time step — as when restoring a checkpoint
    /// written after step `step`.
    pub fn restore_clock(&mut self, time: f64, step: u64, dt: f64) {
        (self.time, self.step, self.dt) = (time, step, dt);
    }
    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }
    /// The next time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// The kernel.
    pub fn kernel(&self) -> &SmoothingKernel<V, K> {
        &self.kernel
    }
    /// The material.
    pub fn material(&self) -> &Material {
        &self.material
    }
    /// The neighbour search (updated for the current positions).
    pub fn search(&self) -> &dyn NeighborSearch<V> {
        self.search.as_ref()
    }
    /// Sorts the particles in memory into Morton (Z-) order of cells of edge `h`, the fluid
    /// and the walls each in their own range, before every step whose number is a multiple of
    /// `every` (`None`, the default, or 0 never reorders). Neighbours then sit close in memory,
    /// so the neighbour loops gather from cache instead of main memory once the flow has
    /// stirred the initial order (Springel 2005, §5; SPlisHSPlasH's z-sort).
    ///
    /// Results are bit-identical with and without reordering: every field moves together and
    /// neighbour sums run in id order. Only the order of the arrays (and so of the output
    /// files' points) changes. Per-particle state that a plugin keeps between steps must live
    /// in the store's fields to follow the particles.
    pub fn set_reorder_every(&mut self, every: Option<u64>) {
        self.reorder_every = every.filter(|&k| k > 0);
    }
    /// The reordering interval in steps, if any.
    pub fn reorder_every(&self) -> Option<u64> {
        self.reorder_every
    }
    /// Sorts the particles into Morton order now (see [`Simulation::set_reorder_every`]).
    /// Returns whether the order changed (an already sorted store is left alone, so the
    /// neighbour search keeps its lists).
    pub fn reorder(&mut self) -> bool {
        let t0 = Instant::now();
        let p = &self.particles;
        let (n, cell) = (p.n_fluid(), self.kernel.h().as_f64());
        let mut perm = sph_core::morton_permutation(p.x(), p.fluid(), cell);
        let walls = sph_core::morton_permutation(p.x(), p.boundary(), cell);
        perm[n..].copy_from_slice(&walls[n..]);
        let changed = perm.par_iter().enumerate().in_pieces().any(|(k, &old)| k != old);
        if changed {
            self.particles.permute(&perm).expect("a Morton permutation keeps the fluid and wall ranges");
            self.mark_solver_stale();
        }
        self.times.reorder += t0.elapsed();
        self.times.reorders += 1;
        changed
    }
    /// Sets the guards checked after every step and the exclusion limits ([`Guards`]). The
    /// initial state is checked by [`Simulation::check_state`].
    pub fn set_guards(&mut self, guards: Guards) {
        self.guards = guards;
    }
    /// The guards.
    pub fn guards(&self) -> &Guards {
        &self.guards
    }
    /// Checks the current state against the guards (every field finite, fluid densities in
    /// their band), as every step does after it: e.g. the initial state, once the guards are
    /// set.
    pub fn check_state(&self) -> Result<(), SimError> {
        match self.scan().bad {
            Some((_, violation)) => Err(SimError::Guard { step: self.step, time: self.time, violation }),
            None => Ok(()),
        }
    }
    /// Keep a copy of the state at the start of every step (one copy of every field, reused),
    /// so that a step that fails can be undone with [`Simulation::rewind`].
    pub fn set_keep_last_good(&mut self, keep: bool) {
        if !keep {
            self.last_good = None;
        } else if self.last_good.is_none() {
            let clock = (self.time, self.step, self.dt);
            let particles = self.particles.clone();
            let (feedback, excluded) = (self.feedback, self.excluded.len());
            self.last_good = Some(Box::new(LastGood { particles, clock, feedback, excluded }));
        }
    }
    /// Restores the state at the start of the last step (kept with
    /// [`Simulation::set_keep_last_good`]): particles, clock, the density feedback and
    /// exclusions. Returns whether
    /// there was one to restore. The neighbour search, and an implicit solver's per-step state
    /// (its factors and pair cache, which the next projection reads before any evaluation),
    /// are rebuilt at the start of the next step.
    pub fn rewind(&mut self) -> bool {
        if self.halo.is_some() {
            // the halo's bookkeeping follows the store forward only
            return false;
        }
        let Some(last) = self.last_good.as_mut() else { return false };
        std::mem::swap(&mut self.particles, &mut last.particles);
        (self.time, self.step, self.dt) = last.clock;
        self.feedback = last.feedback;
        self.excluded.truncate(last.excluded);
        self.mark_solver_stale();
        true
    }
    /// The particles excluded so far (leaving the domain, too fast), in the order excluded.
    pub fn excluded(&self) -> &[Excluded] {
        &self.excluded
    }
    /// Sets the record of excluded particles, as when restoring a checkpoint (the particles
    /// themselves are already absent from the restored store).
    pub fn restore_excluded(&mut self, excluded: Vec<Excluded>) {
        self.excluded = excluded;
    }
    /// Time per phase so far.
    pub fn phase_times(&self) -> &PhaseTimes {
        &self.times
    }
    /// Time per plugin so far.
    pub fn plugin_times(&self) -> Vec<(&'static str, Duration)> {
        self.pipeline.timings()
    }
    /// The plugins' names.
    pub fn plugin_names(&self) -> Vec<&'static str> {
        self.pipeline.names()
    }

    /// Updates the neighbour search and runs every stage of the pipeline at the current state:
    /// afterwards `a` and `drho_dt` hold the rates.
    fn evaluate(&mut self) -> Result<(), SimError> {
        let t0 = Instant::now();
        let len = self.particles.len();
        self.exclude()?;
        if let Some(h) = self.halo.as_mut().filter(|_| self.particles.len() != len) {
            h.reindex(&self.particles);
        }
        self.update_search()?;
        self.times.neighbors += t0.elapsed();
        self.times.evaluations += 1;
        let f = self.particles.fields_mut();
        f.a.par_iter_mut().in_pieces().for_each(|a| *a = V::ZERO);
        let zero = |rate: &mut [V::Real]| rate.par_iter_mut().in_pieces().for_each(|d| *d = V::Real::zero());
        if let Some(h) = self.drho {
            zero(f.extra.scalar_mut(h));
        }
        if let Some((_, h)) = self.heat {
            zero(f.extra.scalar_mut(h));
        }
        let owned = self.halo.as_ref().and_then(|h| h.owned_counts());
        let link = self.halo.as_deref_mut().map(HaloLink::new);
        let ctx = step_context!(self, self.dt, owned, link);
        if let Some(solver) = self.solver.as_mut() {
            let t0 = Instant::now();
            let divergence = solver.prepare(&ctx, &mut self.particles);
            self.times.pressure_solver += t0.elapsed();
            let rho = solver.summation_density(&self.particles);
            let rho0 = self.material.rho0;
            let error =
                ctx.owned_fluid_mean(rho.len(), self.particles.ids(), |i| crate::solvers::compression(rho[i], rho0));
            self.solver_pending = (divergence, error);
        }
        // the solver's table of m_b ∇W_ab, at these positions, for the pipeline's sweeps
        let ctx = StepContext { pair_gradients: self.solver.as_ref().and_then(|s| s.pair_gradients()), ..ctx };
        for stage in Stage::ALL {
            self.pipeline.run_stage(stage, &ctx, &mut self.particles);
            if let Some(link) = link.as_ref().filter(|_| self.pipeline.runs(stage)) {
                link.refresh(&mut self.particles);
            }
        }
        Ok(())
    }

    /// One semi-implicit Euler step with the pressure solver: `v* = v + Δt a`, the
    /// projection, `x += Δt v*`, then the evaluation at the new positions (DFSPH's divergence
    /// solve, the pipeline's accelerations for the next step).
    fn advance_incompressible(&mut self, dt: f64) -> Result<(), SimError> {
        let t0 = Instant::now();
        self.kick(dt);
        let owned = self.halo.as_ref().and_then(|h| h.owned_counts());
        let link = self.halo.as_deref_mut().map(HaloLink::new);
        let ctx = step_context!(self, dt, owned, link);
        let solver = self.solver.as_mut().expect("an incompressible step has a solver");
        let t1 = Instant::now();
        let eta = solver.tolerances().max_density_error;
        let target = if solver.tolerances().measured_feedback { self.feedback.target(eta, dt) } else { eta };
        let report = solver.project(&ctx, &mut self.particles, target);
        let t2 = Instant::now();
        self.drift(dt);
        self.time += dt;
        self.times.pressure_solver += t2 - t1;
        self.times.integrate += (t1 - t0) + t2.elapsed();
        // across ranks, the halo for the new positions, which every sweep up to the next
        // drift uses (the projection moved the particles at a speed no bound knew before);
        // the evaluation rebuilds the solver's state for a new one
        self.prepare_halo(false)?;
        self.evaluate()?;
        self.solver_stale = false;
        let totals = &mut self.solver_totals;
        let (divergence, error) = self.solver_pending;
        totals.steps += 1;
        totals.density_iterations += u64::from(report.iterations);
        totals.divergence_iterations += u64::from(divergence.map_or(0, |d| d.iterations));
        totals.last_density = report;
        totals.last_divergence = divergence;
        totals.sum_density_error += error;
        totals.max_density_error = totals.max_density_error.max(error);
        self.feedback.update(error, report.error, dt);
        Ok(())
    }

    /// The guard pass: every field of every particle finite, fluid densities in their band,
    /// and the largest fluid speed and acceleration, in one parallel pass.
    fn scan(&self) -> Scan {
        let p = &self.particles;
        let (n, ids, extra) = (p.n_fluid(), p.ids(), p.extra());
        let rho0 = self.material.rho0;
        let band = self.guards.density_ratio.map(|r| r * rho0);
        let non_finite = |i: usize, field: &str, value: String| GuardViolation::NonFinite {
            id: ids[i],
            wall: i >= n,
            field: field.to_string(),
            value,
        };
        let violation = |i: usize| -> Option<GuardViolation> {
            let vectors = [("x", p.x()[i]), ("v", p.v()[i]), ("a", p.a()[i])];
            if let Some((name, x)) = vectors.into_iter().find(|(_, x)| !x.all_finite()) {
                return Some(non_finite(i, name, format!("{x:?}")));
            }
            let scalars = [("m", p.m()[i]), ("rho", p.rho()[i]), ("p", p.p()[i])];
            if let Some((name, x)) = scalars.into_iter().find(|(_, x)| !x.as_f64().is_finite()) {
                return Some(non_finite(i, name, format!("{x:?}")));
            }
            if let Some((name, c)) = extra.scalar_columns().find(|(_, c)| !c[i].as_f64().is_finite()) {
                return Some(non_finite(i, name, format!("{:?}", c[i])));
            }
            if let Some((name, c)) = extra.vector_columns().find(|(_, c)| !c[i].all_finite()) {
                return Some(non_finite(i, name, format!("{:?}", c[i])));
            }
            let rho = p.rho()[i].as_f64();
            (i < n && !(band[0]..=band[1]).contains(&rho)).then_some(GuardViolation::Density { id: ids[i], rho, band })
        };
        // the maxima and the guards in one streaming pass (no record built), and the particle
        // by particle pass that names the bad particle of lowest id only when one is bad
        let ((v_max2, fastest, a_max2), any_bad) = self.motion_and_guards(band);
        let bad = if any_bad {
            (0..p.len())
                .into_par_iter()
                .in_pieces()
                .map(|i| violation(i).map(|v| (ids[i], v)))
                .reduce(|| None, Scan::lowest_bad)
        } else {
            None
        };
        Scan { v_max2, fastest, a_max2, bad }
    }

    /// The fluid's largest speed and acceleration `(|v|², id of the fastest, |a|²)`, and
    /// whether any particle breaks a guard of [`Simulation::scan`] (a non-finite value in any
    /// field, a fluid density outside `band`), in one pass over the store in chunks of 4096
    /// particles. In each chunk every field's slice is folded without an early exit (a vector
    /// field's components as one slice, [`SphVector::flat`]), which the compiler vectorises,
    /// and the maxima are taken over the chunk's fluid. One fork that reads each chunk's fields
    /// while they are in cache, in place of a parallel pass per field and one more for the
    /// maxima (which read `v` and `a` twice; docs/performance.md). The maxima are the same
    /// bits however the chunks are combined ([`Scan::merge_motion`]).
    fn motion_and_guards(&self, band: [f64; 2]) -> ((f64, u64, f64), bool) {
        const CHUNK: usize = 4096;
        let p = &self.particles;
        let (n, len, ids, extra) = (p.n_fluid(), p.len(), p.ids(), p.extra());
        let bad_real = |acc: bool, r: &V::Real| acc | !r.is_finite();
        let reals = |x: &[V::Real], r: &std::ops::Range<usize>| x[r.clone()].iter().fold(false, bad_real);
        let vectors = |x: &[V], r: &std::ops::Range<usize>| V::flat(&x[r.clone()]).iter().fold(false, bad_real);
        let outside = |acc: bool, rho: &V::Real| acc | !(band[0]..=band[1]).contains(&rho.as_f64());
        (0..len.div_ceil(CHUNK))
            .into_par_iter()
            .with_max_len(PIECE / CHUNK)
            .map(|c| {
                let r = c * CHUNK..((c + 1) * CHUNK).min(len);
                let fluid = r.start.min(n)..r.end.min(n);
                let motion = fluid.clone().fold(Scan::STILL, |m, i| {
                    let (v2, a2) = (p.v()[i].length_squared().as_f64(), p.a()[i].length_squared().as_f64());
                    Scan::merge_motion(m, (v2, ids[i], a2))
                });
                let bad = [p.x(), p.v(), p.a()].into_iter().any(|x| vectors(x, &r))
                    || [p.m(), p.rho(), p.p()].into_iter().any(|x| reals(x, &r))
                    || extra.scalar_columns().any(|(_, c)| reals(c, &r))
                    || extra.vector_columns().any(|(_, c)| vectors(c, &r))
                    || p.rho()[fluid].iter().fold(false, outside);
                (motion, bad)
            })
            .reduce(|| (Scan::STILL, false), |(m, b), (m2, b2)| (Scan::merge_motion(m, m2), b | b2))
    }

    /// Checks the state after a step (`taken`: the step just taken) against the guards and
    /// chooses the next step. At t = 0 (`taken` none) only the step is chosen: the guards are
    /// set after [`Simulation::new`], which then checks the initial state with
    /// [`Simulation::check_state`].
    fn next_dt(&mut self, taken: Option<f64>) -> Result<f64, SimError> {
        let mut scan = self.scan();
        let mut drift = 0.0;
        let local_drift = if self.halo.is_some() { self.drift_speed() } else { 0.0 };
        if let Some(h) = self.halo.as_mut() {
            // how far the step just taken moved the particles (an error if farther than the
            // halo allowed: then some sum missed a neighbour)
            let checked = if taken.is_some() { h.check(&self.particles) } else { Ok(()) };
            // the same collectives on every rank, whatever each found: every rank stops when
            // one finds a bad particle or a halo too thin; the maxima are global
            let flag = |bad: bool| if bad { 1.0 } else { 0.0 };
            let stop = h.max(flag(scan.bad.is_some() || checked.is_err())) > 0.0;
            scan.v_max2 = h.max(scan.v_max2);
            scan.a_max2 = h.max(scan.a_max2);
            drift = h.max(local_drift);
            checked.map_err(|source| SimError::Halo { step: self.step, time: self.time, source })?;
            if stop && scan.bad.is_none() {
                let source = HaloError::OtherRank { step: self.step };
                return Err(SimError::Halo { step: self.step, time: self.time, source });
            }
        }
        let guard = |violation| SimError::Guard { step: self.step, time: self.time, violation };
        if let Some((_, violation)) = scan.bad.filter(|_| taken.is_some()) {
            return Err(guard(violation));
        }
        // an incompressible solver's step is bound by the flow, not the speed of sound
        let c0 = if self.solver.is_some() { 0.0 } else { self.material.c0 };
        let (h, v_max) = (self.kernel.h().as_f64(), scan.v_max2.sqrt());
        if let Some(dt) = taken {
            let cfl = (c0 + v_max) * dt / h;
            if cfl > self.guards.max_cfl {
                let max = self.guards.max_cfl;
                return Err(guard(GuardViolation::Cfl { id: scan.fastest, speed: v_max, dt, cfl, max }));
            }
        }
        let dt = self.time_step.dt(
            h,
            c0,
            // the diffusive limit h²/ν also bounds conduction, h²/α
            self.material.nu.max(self.alpha_max),
            v_max,
            scan.a_max2.sqrt(),
        );
        let dt = self.max_dt.map_or(dt, |m| dt.min(m));
        // the measured density error's bound on an implicit solver's step
        let feedback_eta = self.solver.as_ref().map(|s| s.tolerances()).filter(|t| t.measured_feedback);
        let dt = feedback_eta.and_then(|t| self.feedback.dt_bound(t.max_density_error)).map_or(dt, |b| dt.min(b));
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::BadTimeStep { step: self.step, time: self.time, dt });
        }
        if dt < self.guards.min_dt {
            return Err(guard(GuardViolation::TimeStep { dt, min_dt: self.guards.min_dt }));
        }
        self.motion = self.halo_motion(v_max.max(drift), scan.a_max2.sqrt(), dt, h);
        Ok(dt)
    }

    /// The halo's allowance for the motion between its choice and the last sweep that uses
    /// it: [`Simulation::motion_bound`] for an explicit step; the floor alone with an implicit
    /// solver, whose halo is chosen after the drift, for the positions its sweeps use.
    fn halo_motion(&self, v: f64, a: f64, dt: f64, h: f64) -> f64 {
        if self.solver.is_some() { Self::motion_bound(0.0, 0.0, dt, h) } else { Self::motion_bound(v, a, dt, h) }
    }

    /// Twice the PC/KDK displacement bound `|v| Δt + |a| Δt²` of a step `dt` (`v` the largest
    /// drift speed, with the shifting or transport velocity, walls included; `a` the largest
    /// acceleration), and a floor of `1e-3 h` for a flow at rest: the halo's allowance for
    /// one step's motion.
    fn motion_bound(v: f64, a: f64, dt: f64, h: f64) -> f64 {
        2.0 * (v * dt + a * dt * dt) + 1e-3 * h
    }

    /// The largest speed at which `drift` moves a particle here: `|v + δv|` for the fluid
    /// (`δv` the shifting or transport velocity, where a plugin provides one), `|v|` for the
    /// walls.
    fn drift_speed(&self) -> f64 {
        let p = &self.particles;
        let n = p.n_fluid();
        let dv = self.shift.map(|h| p.vector(h));
        (0..p.len())
            .into_par_iter()
            .in_pieces()
            .map(|i| {
                let v = match dv {
                    Some(dv) if i < n => p.v()[i] + dv[i],
                    _ => p.v()[i],
                };
                v.length_squared().as_f64()
            })
            .reduce(|| 0.0, f64::max)
            .sqrt()
    }

    /// Removes the fluid particles that left the domain across a non-periodic face or move
    /// faster than [`Guards::max_speed`], recording each ([`Excluded`]); a non-finite
    /// position or velocity is a guard error instead. Runs before every neighbour update, so
    /// that the search never sees such a particle.
    fn exclude(&mut self) -> Result<(), SimError> {
        let p = &self.particles;
        let n = p.n_fluid();
        let bounded = self.domain.filter(|d| (0..V::DIM).any(|k| !d.is_periodic(k)));
        let max2 = self.guards.max_speed * self.guards.max_speed;
        let reason = |i: usize| -> Option<ExclusionReason> {
            let (x, v) = (p.x()[i], p.v()[i]);
            if bounded.is_some_and(|d| !d.contains(x)) {
                Some(ExclusionReason::OutsideDomain)
            } else if v.length_squared().as_f64() > max2 {
                Some(ExclusionReason::TooFast)
            } else {
                None
            }
        };
        let finite = |i: usize| p.x()[i].all_finite() && p.v()[i].all_finite();
        // one pass in the common case (nothing to report); the rare case looks again
        if !par_any(n, |i| !finite(i) | reason(i).is_some()) {
            return Ok(());
        }
        if par_any(n, |i| !finite(i)) {
            // within a step, name the step being taken (as the check after it does)
            let step = self.step + u64::from(self.stepping);
            return match self.check_state() {
                Err(SimError::Guard { time, violation, .. }) => Err(SimError::Guard { step, time, violation }),
                other => other,
            };
        }
        // rare: allocating here is fine
        let out: Vec<(usize, ExclusionReason)> =
            (0..n).into_par_iter().filter_map(|i| reason(i).map(|r| (i, r))).collect();
        let mut records: Vec<Excluded> = out
            .iter()
            .map(|&(i, reason)| Excluded {
                id: p.ids()[i],
                step: self.step,
                time: self.time,
                reason,
                x: p.x()[i].to_f64x3(),
                v: p.v()[i].to_f64x3(),
                m: p.m()[i].as_f64(),
            })
            .collect();
        if let Some(h) = self.halo.as_ref() {
            // a halo copy is excluded with its original: the owner records it
            records.retain(|r| !h.is_halo(r.id));
        }
        records.sort_by_key(|r| r.id);
        let old_ids = p.ids().to_vec();
        let indices: Vec<usize> = out.iter().map(|&(i, _)| i).collect();
        self.particles.remove(&indices).expect("indices of fluid particles");
        self.excluded.extend(records);
        // the predictor–corrector's start-of-step copies follow the store
        if self.x0.len() == old_ids.len() {
            let index: std::collections::HashMap<u64, usize> =
                old_ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
            let old: Vec<usize> = self.particles.ids().iter().map(|id| index[id]).collect();
            self.x0 = old.iter().map(|&i| self.x0[i]).collect();
            self.v0 = old.iter().map(|&i| self.v0[i]).collect();
            self.rho0 = old.iter().map(|&i| self.rho0[i]).collect();
            if self.t0.len() == old_ids.len() {
                self.t0 = old.iter().map(|&i| self.t0[i]).collect();
            }
        }
        Ok(())
    }

    /// `v += s a` for the fluid, `ρ += s ρ̇` where a rate exists.
    fn kick(&mut self, s: f64) {
        let s = V::Real::of(s);
        let drho = self.drho;
        let f = self.particles.fields_mut();
        let n = f.n_fluid;
        f.v[..n].par_iter_mut().zip(&f.a[..n]).in_pieces().for_each(|(v, a)| *v += *a * s);
        if let Some(h) = drho {
            let d = f.extra.scalar(h);
            f.rho.par_iter_mut().zip(d).in_pieces().for_each(|(r, d)| *r += *d * s);
        }
        if let Some((t, dt)) = self.heat {
            let (t, [dt]) = f.extra.scalar_mut_and_scalars(t, [dt]);
            t.par_iter_mut().zip(dt).in_pieces().for_each(|(t, d)| *t += *d * s);
        }
    }

    /// The update of [`IntegratorKind::Verlet`] from step `n` to `n + 1` (the rates `a`, `ρ̇`
    /// are those of step `n`; `base` holds `v⁻ + dt⁻ a`): `x ← x + dt (v + δv) + dt²/2 a`,
    /// `v ← base + dt a` (or `v + dt a` on an Euler step), and `base ← v` (the old `v`, to
    /// which [`Simulation::verlet_advance_base`] adds `dt a` once the new rates exist); the
    /// same for `ρ` with `ρ̇` where a continuity density runs, on every particle (the walls'
    /// `ρ̇` comes from a dynamic boundary; Adami walls have none and take back their previous
    /// `ρ`, which the wall plugin overwrites, with the walls' pressure, at the next
    /// evaluation's boundary stage, before the force sweeps read them); walls move with their
    /// velocity; a temperature takes `T ← T + dt Ṫ`.
    fn verlet_update(&mut self, dt: f64) {
        let euler = self.step.is_multiple_of(VERLET_EULER_EVERY);
        let (s, half_s2) = (V::Real::of(dt), V::Real::of(0.5 * dt * dt));
        let (base_v, base_rho) = self.verlet.expect("the Verlet integrator registered its fields");
        let (drho, shift) = (self.drho, self.shift);
        let f = self.particles.fields_mut();
        let n = f.n_fluid;
        let base = &mut f.extra.vector_mut(base_v)[..n];
        f.x[..n].par_iter_mut().zip(&mut f.v[..n]).zip(&f.a[..n]).zip(base).in_pieces().for_each(
            |(((x, v), a), base)| {
                let v_old = *v;
                *x += v_old * s + *a * half_s2;
                *v = if euler { v_old } else { *base } + *a * s;
                *base = v_old;
            },
        );
        if let Some(h) = shift {
            let dv = &f.extra.vector(h)[..n];
            f.x[..n].par_iter_mut().zip(dv).in_pieces().for_each(|(x, dv)| *x += *dv * s);
        }
        f.x[n..].par_iter_mut().zip(&f.v[n..]).in_pieces().for_each(|(x, v)| *x += *v * s);
        if let (Some(d), Some(b)) = (drho, base_rho) {
            let (base, [d]) = f.extra.scalar_mut_and_scalars(b, [d]);
            f.rho.par_iter_mut().zip(base).zip(d).in_pieces().for_each(|((r, base), d)| {
                let r_old = *r;
                *r = if euler { r_old } else { *base } + *d * s;
                *base = r_old;
            });
        }
        if let Some((t, dt)) = self.heat {
            let (t, [dt]) = f.extra.scalar_mut_and_scalars(t, [dt]);
            t.par_iter_mut().zip(dt).in_pieces().for_each(|(t, d)| *t += *d * s);
        }
        self.wrap_periodic();
    }

    /// Completes [`IntegratorKind::Verlet`]'s `base` after the evaluation at the new state:
    /// `base ← base + dt a` (and the same for `ρ`), i.e. `v⁻ + dt⁻ a` for the next step.
    fn verlet_advance_base(&mut self, dt: f64) {
        let s = V::Real::of(dt);
        let (base_v, base_rho) = self.verlet.expect("the Verlet integrator registered its fields");
        let drho = self.drho;
        let f = self.particles.fields_mut();
        let n = f.n_fluid;
        let base = &mut f.extra.vector_mut(base_v)[..n];
        base.par_iter_mut().zip(&f.a[..n]).in_pieces().for_each(|(b, a)| *b += *a * s);
        if let (Some(d), Some(b)) = (drho, base_rho) {
            let (base, [d]) = f.extra.scalar_mut_and_scalars(b, [d]);
            base.par_iter_mut().zip(d).in_pieces().for_each(|(b, d)| *b += *d * s);
        }
    }

    /// `x += s (v + δv)` for the fluid (`δv` the advection-velocity correction of particle
    /// shifting or the transport velocity, where a plugin provides one), `x += s v` for the
    /// walls (they move with their prescribed velocity); then positions are wrapped into
    /// the domain along its periodic axes.
    fn drift(&mut self, s: f64) {
        let s = V::Real::of(s);
        let shift = self.shift;
        let f = self.particles.fields_mut();
        let n = f.n_fluid;
        let (x_fluid, x_wall) = f.x.split_at_mut(n);
        match shift {
            Some(h) => {
                let dv = &f.extra.vector(h)[..n];
                x_fluid.par_iter_mut().zip(&f.v[..n]).zip(dv).in_pieces().for_each(|((x, v), dv)| {
                    *x += (*v + *dv) * s;
                });
            }
            None => x_fluid.par_iter_mut().zip(&f.v[..n]).in_pieces().for_each(|(x, v)| *x += *v * s),
        }
        x_wall.par_iter_mut().zip(&f.v[n..]).in_pieces().for_each(|(x, v)| *x += *v * s);
        self.wrap_periodic();
    }

    /// Wraps every position into the domain along its periodic axes (nothing without one).
    fn wrap_periodic(&mut self) {
        if let Some(d) = self.periodic {
            let f = self.particles.fields_mut();
            f.x.par_iter_mut().in_pieces().for_each(|x| *x = d.wrap(*x));
        }
    }

    /// Shortens the next step to at most `max_dt` (s), e.g. to land exactly on an output or
    /// sampling time; the step after it is chosen by the time-step control again.
    pub fn limit_next_dt(&mut self, max_dt: f64) {
        if max_dt > 0.0 && max_dt < self.dt {
            self.dt = max_dt;
        }
    }

    /// Advances by one time step with the configured integrator, then checks the state
    /// against the guards ([`Simulation::set_guards`]) and chooses the next step. An error
    /// names the step being taken (the number [`Simulation::steps`] would reach).
    pub fn step(&mut self) -> Result<(), SimError> {
        self.stepping = true;
        let result = self.advance();
        self.stepping = false;
        result
    }

    fn advance(&mut self) -> Result<(), SimError> {
        if self.reorder_every.is_some_and(|k| self.step.is_multiple_of(k)) {
            self.reorder();
        }
        self.prepare_halo(true)?;
        // across ranks the solver's rebuild is collective: one rank's reorder or change of
        // the store makes every rank rebuild
        let stale = match self.halo.as_mut() {
            Some(h) if self.solver.is_some() => h.max(f64::from(u8::from(self.solver_stale))) > 0.0,
            _ => self.solver_stale,
        };
        if stale {
            // the projection reads the neighbours, the solver's factors and its pair cache
            // before any evaluation: bring them to the store as it is now
            self.refresh()?;
        }
        if let Some(last) = self.last_good.as_mut() {
            last.particles.clone_from(&self.particles);
            last.clock = (self.time, self.step, self.dt);
            last.feedback = self.feedback;
            last.excluded = self.excluded.len();
        }
        let dt = self.dt;
        match self.integrator {
            _ if self.solver.is_some() => self.advance_incompressible(dt)?,
            IntegratorKind::KickDriftKick => {
                let t0 = Instant::now();
                self.kick(0.5 * dt);
                self.drift(dt);
                self.time += dt;
                self.times.integrate += t0.elapsed();
                self.evaluate()?;
                let t0 = Instant::now();
                self.kick(0.5 * dt);
                self.times.integrate += t0.elapsed();
            }
            IntegratorKind::Verlet => {
                let t0 = Instant::now();
                self.verlet_update(dt);
                self.time += dt;
                self.times.integrate += t0.elapsed();
                self.evaluate()?;
                let t0 = Instant::now();
                self.verlet_advance_base(dt);
                self.times.integrate += t0.elapsed();
            }
            IntegratorKind::PredictorCorrector => {
                let t0 = Instant::now();
                self.x0.clear();
                self.x0.extend_from_slice(self.particles.x());
                self.v0.clear();
                self.v0.extend_from_slice(self.particles.v());
                self.rho0.clear();
                self.rho0.extend_from_slice(self.particles.rho());
                if let Some((t, _)) = self.heat {
                    self.t0.clear();
                    self.t0.extend_from_slice(self.particles.scalar(t));
                }
                self.drift(0.5 * dt);
                self.kick(0.5 * dt);
                self.time += 0.5 * dt;
                self.times.integrate += t0.elapsed();
                self.evaluate()?;
                let t0 = Instant::now();
                let s = V::Real::of(dt);
                let half = V::Real::of(0.5 * dt);
                let (drho, shift) = (self.drho, self.shift);
                let (x0, v0, rho0) = (&self.x0, &self.v0, &self.rho0);
                let f = self.particles.fields_mut();
                let n = f.n_fluid;
                f.v[..n].par_iter_mut().zip(&f.a[..n]).zip(&v0[..n]).for_each(|((v, a), v0)| *v = *v0 + *a * s);
                f.x.par_iter_mut().zip(&*f.v).zip(x0.par_iter().zip(v0)).for_each(|((x, v), (x0, v0))| {
                    *x = *x0 + (*v0 + *v) * half;
                });
                if let Some(h) = shift {
                    // advected with v + δv, δv from the mid-step evaluation
                    let dv = &f.extra.vector(h)[..n];
                    f.x[..n].par_iter_mut().zip(dv).in_pieces().for_each(|(x, dv)| *x += *dv * s);
                }
                if let Some(h) = drho {
                    let d = f.extra.scalar(h);
                    f.rho.par_iter_mut().zip(d).zip(rho0).for_each(|((r, d), r0)| *r = *r0 + *d * s);
                }
                if let Some((t, dt)) = self.heat {
                    let (t, [dt]) = f.extra.scalar_mut_and_scalars(t, [dt]);
                    t.par_iter_mut().zip(dt).zip(&self.t0).for_each(|((t, d), t0)| *t = *t0 + *d * s);
                }
                self.wrap_periodic();
                self.time += 0.5 * dt;
                self.times.integrate += t0.elapsed();
                self.evaluate()?;
            }
        }
        self.step += 1;
        let t0 = Instant::now();
        self.dt = self.next_dt(Some(dt))?;
        self.times.integrate += t0.elapsed();
        Ok(())
    }
}
