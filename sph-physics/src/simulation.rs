//! [`Simulation`]: particles + neighbour search + pipeline + integrator, stepped in time.

use crate::{IntegratorKind, Material, Pipeline, Stage, StepContext, TimeStepControl};
use rayon::prelude::*;
use sph_core::fields::names::{CONDUCTIVITY, DRHO_DT, DTEMPERATURE_DT, HEAT_CAPACITY, SHIFT_VELOCITY, TEMPERATURE};
use sph_core::{FieldError, Particles, ScalarField, VectorField};
use sph_kernels::SmoothingKernel;
use sph_kernels::prelude::*;
use sph_neighbors::{Domain, NeighborError, NeighborSearch};
use std::time::{Duration, Instant};
use thiserror::Error;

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
    /// Rates evaluations.
    pub evaluations: u64,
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
    periodic: Option<Domain<V>>,
    x0: Vec<V>,
    v0: Vec<V>,
    rho0: Vec<V::Real>,
    reorder_every: Option<u64>,
    times: PhaseTimes,
}

impl<V: SphVector, K: Kernel> Simulation<V, K> {
    /// Wires the plugins' fields, evaluates the rates at t = 0 and chooses the first step.
    pub fn new(setup: SimulationSetup<V, K>) -> Result<Self, SimError> {
        let SimulationSetup { mut particles, search, mut pipeline, kernel, material, gravity, integrator, time_step } =
            setup;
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
        let periodic = search.domain().filter(|d| d.any_periodic());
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
            periodic,
            x0: Vec::new(),
            v0: Vec::new(),
            rho0: Vec::new(),
            reorder_every: None,
            times: PhaseTimes::default(),
        };
        sim.evaluate()?;
        sim.dt = sim.next_dt()?;
        Ok(sim)
    }

    /// The particles.
    pub fn particles(&self) -> &Particles<V> {
        &self.particles
    }
    /// The particles, for changing the state between steps (restoring a checkpoint,
    /// injecting fluid). The rates (`a`, `drho_dt`, …) are those of the last evaluation and
    /// are used as they are by the next step's first kick, so a restored state must bring its
    /// rates too; the fields' layout (which fields exist) must not change.
    pub fn particles_mut(&mut self) -> &mut Particles<V> {
        &mut self.particles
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
        let changed = perm.par_iter().enumerate().with_min_len(4096).any(|(k, &old)| k != old);
        if changed {
            self.particles.permute(&perm).expect("a Morton permutation keeps the fluid and wall ranges");
        }
        self.times.reorder += t0.elapsed();
        self.times.reorders += 1;
        changed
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
        self.search.update(self.particles.x(), self.particles.ids()).map_err(|source| SimError::Neighbors {
            step: self.step,
            time: self.time,
            source,
        })?;
        self.times.neighbors += t0.elapsed();
        self.times.evaluations += 1;
        let f = self.particles.fields_mut();
        f.a.par_iter_mut().with_min_len(4096).for_each(|a| *a = V::ZERO);
        if let Some(h) = self.drho {
            f.extra.scalar_mut(h).par_iter_mut().with_min_len(4096).for_each(|d| *d = V::Real::zero());
        }
        if let Some((_, h)) = self.heat {
            f.extra.scalar_mut(h).par_iter_mut().with_min_len(4096).for_each(|d| *d = V::Real::zero());
        }
        let ctx = StepContext {
            search: self.search.as_ref(),
            kernel: self.kernel,
            material: &self.material,
            gravity: self.gravity,
            time: self.time,
            dt: self.dt,
            step: self.step,
        };
        for stage in Stage::ALL {
            self.pipeline.run_stage(stage, &ctx, &mut self.particles);
        }
        Ok(())
    }

    fn next_dt(&self) -> Result<f64, SimError> {
        let n = self.particles.n_fluid();
        let (v_max2, a_max2) = self.particles.v()[..n]
            .par_iter()
            .zip(&self.particles.a()[..n])
            .with_min_len(4096)
            .map(|(v, a)| (v.length_squared().as_f64(), a.length_squared().as_f64()))
            .reduce(|| (0.0, 0.0), |x, y| (x.0.max(y.0), x.1.max(y.1)));
        let dt = self.time_step.dt(
            self.kernel.h().as_f64(),
            self.material.c0,
            // the diffusive limit h²/ν also bounds conduction, h²/α
            self.material.nu.max(self.alpha_max),
            v_max2.sqrt(),
            a_max2.sqrt(),
        );
        if dt.is_finite() && dt > 0.0 {
            Ok(dt)
        } else {
            Err(SimError::BadTimeStep { step: self.step, time: self.time, dt })
        }
    }

    /// `v += s a` for the fluid, `ρ += s ρ̇` where a rate exists.
    fn kick(&mut self, s: f64) {
        let s = V::Real::of(s);
        let drho = self.drho;
        let f = self.particles.fields_mut();
        let n = f.n_fluid;
        f.v[..n].par_iter_mut().zip(&f.a[..n]).with_min_len(4096).for_each(|(v, a)| *v += *a * s);
        if let Some(h) = drho {
            let d = f.extra.scalar(h);
            f.rho.par_iter_mut().zip(d).with_min_len(4096).for_each(|(r, d)| *r += *d * s);
        }
        if let Some((t, dt)) = self.heat {
            let (t, [dt]) = f.extra.scalar_mut_and_scalars(t, [dt]);
            t.par_iter_mut().zip(dt).with_min_len(4096).for_each(|(t, d)| *t += *d * s);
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
                x_fluid.par_iter_mut().zip(&f.v[..n]).zip(dv).with_min_len(4096).for_each(|((x, v), dv)| {
                    *x += (*v + *dv) * s;
                });
            }
            None => x_fluid.par_iter_mut().zip(&f.v[..n]).with_min_len(4096).for_each(|(x, v)| *x += *v * s),
        }
        x_wall.par_iter_mut().zip(&f.v[n..]).with_min_len(4096).for_each(|(x, v)| *x += *v * s);
        self.wrap_periodic();
    }

    /// Wraps every position into the domain along its periodic axes (nothing without one).
    fn wrap_periodic(&mut self) {
        if let Some(d) = self.periodic {
            let f = self.particles.fields_mut();
            f.x.par_iter_mut().with_min_len(4096).for_each(|x| *x = d.wrap(*x));
        }
    }

    /// Shortens the next step to at most `max_dt` (s), e.g. to land exactly on an output or
    /// sampling time; the step after it is chosen by the time-step control again.
    pub fn limit_next_dt(&mut self, max_dt: f64) {
        if max_dt > 0.0 && max_dt < self.dt {
            self.dt = max_dt;
        }
    }

    /// Advances by one time step with the configured integrator, then chooses the next step.
    pub fn step(&mut self) -> Result<(), SimError> {
        if self.reorder_every.is_some_and(|k| self.step % k == 0) {
            self.reorder();
        }
        let dt = self.dt;
        match self.integrator {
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
                    f.x[..n].par_iter_mut().zip(dv).with_min_len(4096).for_each(|(x, dv)| *x += *dv * s);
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
        self.dt = self.next_dt()?;
        self.times.integrate += t0.elapsed();
        Ok(())
    }
}
