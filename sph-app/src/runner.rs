//! Runs a scene to its end time: frames, gauges, final state, timings.

use crate::build::{SceneError, SceneVisitor, build_simulation, dispatch};
use crate::checkpoint::{Checkpoint, RunnerState, save};
use crate::output::{Collection, write_csv_frame, write_pvtu, write_vtp, write_vtu};
use crate::probes::Probes;
use crate::scene::{OutputFormat, Scene};
use rayon::prelude::*;
use sph_kernels::prelude::*;
use sph_physics::distributed::SlabDecomposition;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

mod alternate;
mod witness;
pub use alternate::{AlternatePools, PoolTimes, Speedup};
pub use witness::{PASS_WITHIN, Witness};

/// One sample of the gauges recorded after every step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaugeSample {
    /// Simulated time (s).
    pub time: f64,
    /// Surge front: the largest x of any fluid particle (m).
    pub front_x: f64,
    /// Largest fluid speed (m/s).
    pub max_speed: f64,
}

/// The fluid's final state in f64, for metrics, in id order (the order the scene creates the
/// particles, whatever order the store holds them in).
#[derive(Clone, Debug, Default)]
pub struct FinalState {
    /// Global ids, ascending.
    pub ids: Vec<u64>,
    /// Positions, padded to 3 components.
    pub x: Vec<[f64; 3]>,
    /// Velocities, padded.
    pub v: Vec<[f64; 3]>,
    /// Pressures.
    pub p: Vec<f64>,
    /// Densities.
    pub rho: Vec<f64>,
    /// Temperatures (empty without a temperature field).
    pub temperature: Vec<f64>,
    /// Colours (empty without a colour field).
    pub colour: Vec<f64>,
}

impl FinalState {
    /// A 64-bit hash of the state (XXH3 of the ids and the bit patterns of every value, in
    /// id order): equal for bit-identical results, whatever the thread count, neighbour
    /// strategy or particle order; `run.json` reports it as `state_hash`.
    pub fn hash(&self) -> u64 {
        let mut h = xxhash_rust::xxh3::Xxh3::new();
        for id in &self.ids {
            h.update(&id.to_le_bytes());
        }
        let vectors = self.x.iter().chain(&self.v).flatten();
        for x in vectors.chain(&self.p).chain(&self.rho).chain(&self.temperature).chain(&self.colour) {
            h.update(&x.to_bits().to_le_bytes());
        }
        h.digest()
    }
}

/// What a run produced.
#[derive(Clone, Debug, Default)]
pub struct RunResult {
    /// Fluid particles.
    pub fluid: usize,
    /// Wall particles.
    pub boundary: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached (s).
    pub sim_time: f64,
    /// Wall time of the stepping (s).
    pub wall_s: f64,
    /// Total fluid mass at start and end (kg/m^(3−d)).
    pub mass: (f64, f64),
    /// Gauges after every step (and at t = 0).
    pub gauges: Vec<GaugeSample>,
    /// Final fluid state.
    pub final_state: FinalState,
    /// The fluid state at each of [`RunOptions::sample_times`] reached, with its time.
    pub samples: Vec<(f64, FinalState)>,
    /// Plugin names in pipeline order.
    pub plugins: Vec<String>,
    /// Seconds per phase of this run's steps (not the set-up): neighbours, integration, then
    /// each plugin.
    pub phases: Vec<(String, f64)>,
    /// Steps taken before this run started (a resumed run's checkpoint).
    pub steps_before: u64,
    /// Whether the run was stopped before its end time.
    pub stopped: bool,
    /// Each probe's CSV text (name, text), as written to `OUT/probes/NAME.csv`.
    pub probes: Vec<(String, String)>,
    /// The neighbour strategy that ran (`Auto` resolved).
    pub neighbor_strategy: String,
    /// Heap bytes of the neighbour structure at the end.
    pub neighbor_bytes: usize,
    /// Rebuilds of the neighbour structure during this run (a resumed run's own).
    pub neighbor_rebuilds: u64,
    /// Mean neighbours per particle (self included) at the end, fluid and walls.
    pub mean_neighbors: f64,
    /// Heap bytes of the particle store (every field, fluid and walls).
    pub particle_bytes: usize,
    /// The fluid particles excluded (left the domain, too fast), resumed runs' included.
    pub excluded: Vec<sph_physics::Excluded>,
    /// The implicit pressure solver's name and its iterations and errors over this run
    /// (a resumed run counts from the resume).
    pub pressure_solver: Option<(String, sph_physics::SolverTotals)>,
    /// In a distributed run: the number of ranks and what the domain decomposition did and
    /// cost on this rank.
    pub ranks: Option<(usize, sph_physics::distributed::HaloStats)>,
    /// In a distributed run, on rank 0: each rank's particles and time, in rank order.
    pub rank_loads: Vec<RankLoad>,
    /// With [`RunOptions::alternate_threads`]: what each pool's steps took, in the pools'
    /// order.
    pub alternated: Vec<PoolTimes>,
}

/// One rank's share of a distributed run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RankLoad {
    /// Particles it owned at the end (fluid and walls).
    pub owned: usize,
    /// Halo copies it held at the end.
    pub copies: usize,
    /// Seconds in the phases (neighbours, plugins, integration; the halo is in none).
    pub busy_s: f64,
    /// Seconds in the halo refreshes (the exchange and the wait for the slowest rank).
    pub refresh_s: f64,
}

impl RunResult {
    /// Fluid particle-steps per second of stepping.
    pub fn particle_steps_per_s(&self) -> f64 {
        self.fluid as f64 * (self.steps - self.steps_before) as f64 / self.wall_s.max(1e-12)
    }
}

/// Options of a run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Overrides the scene's end time.
    pub end_time: Option<f64>,
    /// Where frames go (none: no frames).
    pub out_dir: Option<PathBuf>,
    /// How to report progress.
    pub progress: ProgressMode,
    /// Times (s, ascending) at which to record the fluid state; steps are shortened to land
    /// on them exactly.
    pub sample_times: Vec<f64>,
    /// Write `checkpoint.bin` in the output folder every this many steps (and always at the
    /// end of the run, or when stopped).
    pub checkpoint_every: Option<u64>,
    /// Also write `checkpoint.bin` whenever this many seconds of wall time passed since the
    /// last one.
    pub checkpoint_every_s: Option<f64>,
    /// Continue from this checkpoint (its path, for errors) instead of t = 0.
    pub resume: Option<(PathBuf, Checkpoint)>,
    /// Set (e.g. by Ctrl-C) to stop after the current step, writing a final frame and a
    /// checkpoint.
    pub stop: Option<Arc<AtomicBool>>,
    /// Stop after this many steps (benchmarks), even before the end time.
    pub max_steps: Option<u64>,
    /// Take the steps in turn on these thread pools, each step timed with its pool
    /// ([`RunResult::alternated`]): a thread-scaling benchmark within one run.
    pub alternate_threads: Option<AlternatePools>,
}

fn state_of<V: SphVector>(p: &sph_core::Particles<V>) -> FinalState {
    let mut order: Vec<usize> = (0..p.n_fluid()).collect();
    order.sort_unstable_by_key(|&i| p.ids()[i]);
    let vectors = |f: &[V]| order.iter().map(|&i| f[i].to_f64x3()).collect();
    let scalars = |f: &[V::Real]| order.iter().map(|&i| f[i].as_f64()).collect();
    // an optional field's fluid values (empty if it is not registered)
    let optional = |name: &str| p.scalar_handle(name).map(|h| scalars(p.scalar(h))).unwrap_or_default();
    FinalState {
        ids: order.iter().map(|&i| p.ids()[i]).collect(),
        x: vectors(p.x()),
        v: vectors(p.v()),
        p: scalars(p.p()),
        rho: scalars(p.rho()),
        temperature: optional(sph_core::fields::names::TEMPERATURE),
        colour: optional(sph_core::fields::names::COLOUR),
    }
}

fn gauges<V: SphVector, K: Kernel>(sim: &mut sph_physics::Simulation<V, K>) -> GaugeSample {
    let p = sim.particles();
    let (x, v) = (&p.x()[p.fluid()], &p.v()[p.fluid()]);
    let front_x = x.par_iter().map(|p| p.component(0).as_f64()).reduce(|| f64::NEG_INFINITY, f64::max);
    let max_speed = v.par_iter().map(|u| u.length_squared().as_f64()).reduce(|| 0.0, f64::max).sqrt();
    let time = sim.time();
    match sim.halo_mut() {
        // a rank's copies are copies of other ranks' particles: the maxima over all ranks
        // of the local maxima are the global ones
        Some(h) => GaugeSample { time, front_x: h.max(front_x), max_speed: h.max(max_speed) },
        None => GaugeSample { time, front_x, max_speed },
    }
}

/// How often a distributed run re-balances its slabs (steps).
const REBALANCE_EVERY: u64 = 50;

/// In a distributed run, every rank's own particles gathered on rank 0 (`Some` there,
/// `None` on the other ranks), with the exclusions of all ranks; in a plain run, `None`.
#[allow(clippy::type_complexity)]
fn gathered<V: SphVector, K: Kernel>(
    sim: &mut sph_physics::Simulation<V, K>,
) -> Option<(sph_core::Particles<V>, Vec<sph_physics::Excluded>)> {
    sim.halo()?;
    let p = sim.particles();
    let owned: Vec<usize> = (0..p.len()).filter(|&i| sim.is_owned(i)).collect();
    let mut words = Vec::new();
    p.pack(&owned, &mut words);
    let excluded = crate::distributed::to_words(&sim.excluded().to_vec());
    let h = sim.halo_mut().expect("a distributed run");
    let all = h.gather(&words);
    let all_excluded = h.gather(&excluded);
    let (all, all_excluded) = all.zip(all_excluded)?;
    let store = crate::distributed::assemble(sim.particles(), &all);
    let mut excluded: Vec<sph_physics::Excluded> =
        all_excluded.iter().filter_map(|w| crate::distributed::from_words::<Vec<_>>(w)).flatten().collect();
    // one process records them by evaluation (time), each evaluation's in id order
    excluded.sort_by(|a, b| a.step.cmp(&b.step).then(a.time.total_cmp(&b.time)).then(a.id.cmp(&b.id)));
    Some((store, excluded))
}

/// Seconds spent so far per phase: neighbours, integration, reordering and the pressure
/// solver where they run, then each plugin.
fn phase_seconds<V: SphVector, K: Kernel>(sim: &sph_physics::Simulation<V, K>) -> Vec<(String, f64)> {
    let t = sim.phase_times();
    let mut phases = vec![
        ("neighbors".to_string(), t.neighbors.as_secs_f64()),
        ("integrate".to_string(), t.integrate.as_secs_f64()),
    ];
    if sim.reorder_every().is_some() {
        phases.push(("reorder".to_string(), t.reorder.as_secs_f64()));
    }
    if sim.pressure_solver().is_some() {
        phases.push(("pressure_solver".to_string(), t.pressure_solver.as_secs_f64()));
    }
    phases.extend(sim.plugin_times().into_iter().map(|(n, d)| (n.to_string(), d.as_secs_f64())));
    phases
}

struct Runner<'a> {
    scene: &'a Scene,
    path: &'a str,
    opts: &'a RunOptions,
}

impl SceneVisitor for Runner<'_> {
    type Output = Result<RunResult, SceneError>;
    fn visit<V: SphVector, K: Kernel>(self, kernel: K) -> Self::Output {
        let mut sim = build_simulation::<V, K>(self.scene, kernel, self.path, Vec::new())?;
        let end = self.opts.end_time.unwrap_or(self.scene.end_time);
        let n = sim.particles().n_fluid();
        let mass0: f64 = sim.particles().m()[..n].iter().map(|m| m.as_f64()).sum();
        let mut res = RunResult {
            fluid: n,
            boundary: sim.particles().n_boundary(),
            plugins: sim.plugin_names().iter().map(|s| s.to_string()).collect(),
            ..Default::default()
        };
        let format = self.scene.output.format;
        let frames = self.opts.out_dir.as_ref().filter(|_| format != OutputFormat::None);
        let interval = self.scene.output.interval;
        let mut next_frame = 0.0;
        let mut frame = 0usize;
        let mut collection = Collection::default();
        // walls are written once, unless one moves (then every frame holds them too)
        let scene_ron = ron::ser::to_string_pretty(self.scene, Default::default()).unwrap_or_default();
        if let Some((path, ck)) = &self.opts.resume {
            ck.apply_to(path, sim.particles_mut())?;
            let (t, step, dt) = ck.clock();
            sim.restore_clock(t, step, dt);
            sim.restore_density_feedback(ck.density_feedback());
            // the next step would rebuild the search and an implicit solver's state itself;
            // the probes and the run's statistics read the search before that
            sim.refresh().map_err(|source| SceneError::Setup { path: path.display().to_string(), source })?;
            let r = &ck.header.runner;
            frame = r.frame;
            next_frame = f64::from_bits(r.next_frame_bits);
            collection = Collection::from_entries(r.collection.iter().map(|(t, f)| (f64::from_bits(*t), f.clone())));
            sim.restore_excluded(r.excluded.clone());
            res.steps_before = step;
        }
        let comm = crate::distributed::take_comm();
        let (rank, size) = comm.as_ref().map_or((0, 1), |c| (c.rank(), c.size()));
        if comm.is_some() && rank > 0 {
            // rank 0 restored the exclusions: the others would count them again
            sim.restore_excluded(Vec::new());
        }
        // a step that fails a guard is undone, so the checkpoint holds the last good state
        // (a distributed run writes no failure checkpoint: the last periodic one stands)
        sim.set_keep_last_good(self.opts.out_dir.is_some() && comm.is_none());
        let p = sim.particles();
        let moving_walls = p.v()[p.boundary()].iter().any(|v| *v != V::ZERO);
        fn io(dir: &std::path::Path) -> impl Fn(std::io::Error) -> SceneError + '_ {
            move |source| SceneError::Io { path: dir.display().to_string(), source }
        }
        if let Some(dir) = frames
            && p.n_boundary() > 0
            && self.opts.resume.is_none()
            && rank == 0
        {
            match format {
                OutputFormat::Vtk => write_vtp(&dir.join("walls.vtp"), 0.0, p, p.boundary()),
                _ => write_csv_frame(&dir.join("walls.csv"), 0.0, p, p.boundary()),
            }
            .map_err(io(dir))?;
        }
        if let Some(comm) = comm {
            // every rank holds the whole scene until here; from now on, its slab and halo
            let domain = sim.search().domain();
            let halo = SlabDecomposition::new(comm, domain.as_ref(), sim.particles(), REBALANCE_EVERY);
            sim.set_halo(Box::new(halo)).map_err(|source| SceneError::Setup { path: self.path.into(), source })?;
        }
        let write = |sim: &sph_physics::Simulation<V, K>,
                     frame: usize,
                     collection: &mut Collection|
         -> Result<(), SceneError> {
            if let Some(dir) = frames {
                let (t, p) = (sim.time(), sim.particles());
                let frame_range = if moving_walls { 0..p.len() } else { p.fluid() };
                if size > 1 {
                    // each rank its piece, rank 0 the parallel file that assembles them
                    let owned: Vec<usize> = frame_range.filter(|&i| sim.is_owned(i)).collect();
                    return match format {
                        OutputFormat::Vtk => {
                            let piece = |r: usize| format!("frame_{frame:05}_{r}.vtu");
                            let file = format!("frame_{frame:05}.pvtu");
                            write_vtu(&dir.join(piece(rank)), t, p, &owned).and_then(|_| match rank {
                                0 => write_pvtu(&dir.join(&file), p, &(0..size).map(piece).collect::<Vec<_>>())
                                    .and_then(|_| collection.push_and_write(&dir.join("run.pvd"), t, &file)),
                                _ => Ok(()),
                            })
                        }
                        _ => write_csv_frame(&dir.join(format!("frame_{frame:05}_{rank}.csv")), t, p, owned),
                    }
                    .map_err(io(dir));
                }
                match format {
                    OutputFormat::Vtk => {
                        let file = format!("frame_{frame:05}.vtp");
                        write_vtp(&dir.join(&file), t, p, frame_range.clone())
                            .and_then(|_| collection.push_and_write(&dir.join("run.pvd"), t, &file))
                    }
                    _ => write_csv_frame(&dir.join(format!("frame_{frame:05}.csv")), t, p, frame_range.clone()),
                }
                .map_err(io(dir))?;
            }
            Ok(())
        };
        let checkpoint = |sim: &mut sph_physics::Simulation<V, K>,
                          frame: usize,
                          next_frame: f64,
                          collection: &Collection|
         -> Result<(), SceneError> {
            if let Some(dir) = &self.opts.out_dir {
                // a distributed run's checkpoint is the whole state, gathered on rank 0: it
                // restarts on any number of ranks, or in one process
                let whole = gathered(sim);
                if size > 1 && whole.is_none() {
                    return Ok(());
                }
                let (p, excluded) = match &whole {
                    Some((p, excluded)) => (p, excluded.as_slice()),
                    None => (sim.particles(), sim.excluded()),
                };
                let runner = RunnerState {
                    frame,
                    next_frame_bits: next_frame.to_bits(),
                    collection: collection.entries().iter().map(|(t, f)| (t.to_bits(), f.clone())).collect(),
                    excluded: excluded.to_vec(),
                };
                let clock = (sim.time(), sim.steps(), sim.dt());
                save(&dir.join("checkpoint.bin"), &scene_ron, p, clock, sim.density_feedback(), runner)?;
                if !excluded.is_empty() {
                    write_excluded(&dir.join("excluded.csv"), excluded).map_err(io(dir))?;
                }
            }
            Ok(())
        };
        let resume_time = self.opts.resume.as_ref().map(|(_, ck)| ck.clock().0);
        let mut probes = Probes::new(
            &self.scene.probes,
            &sim,
            // every rank samples (the reductions are collective), rank 0 writes
            self.opts.out_dir.as_deref().filter(|_| rank == 0),
            self.scene.output.probe_interval,
            self.path,
            resume_time,
        )?;
        if resume_time.is_none() {
            probes.sample(&mut sim);
        }
        res.gauges.push(gauges(&mut sim));
        // phases of this run's steps only (not the set-up evaluation, not a resumed run's past)
        let phases_before = phase_seconds(&sim);
        let rebuilds_before = sim.phase_times().neighbor_rebuilds;
        res.alternated = self.opts.alternate_threads.as_ref().map(AlternatePools::tallies).unwrap_or_default();
        let start = Instant::now();
        let mut last_checkpoint = start;
        let quiet = ProgressMode::Off;
        let mode = if rank == 0 { &self.opts.progress } else { &quiet };
        let mut progress = Progress::new(mode, sim.time(), end, n);
        let mut reported = sim.excluded().len();
        // a failed step: the failed state to a last frame, the last good one to the checkpoint
        let fail = |sim: &mut sph_physics::Simulation<V, K>,
                    source: sph_physics::SimError,
                    frame: usize,
                    next_frame: f64,
                    collection: &mut Collection|
         -> SceneError {
            if size > 1 {
                // another rank may be mid-step: no collective output now
                let (frame, checkpoint) = (
                    "no frame (a distributed run writes none on failure)".into(),
                    match &self.opts.out_dir {
                        Some(dir) => {
                            format!("the last periodic checkpoint, if any ({})", dir.join("checkpoint.bin").display())
                        }
                        None => "no checkpoint (no output)".into(),
                    },
                );
                return SceneError::Failed { path: self.path.into(), source: Box::new(source), frame, checkpoint };
            }
            let failed = write(sim, frame, collection).map(|_| match frames {
                Some(dir) => dir
                    .join(match format {
                        OutputFormat::Vtk => format!("frame_{frame:05}.vtp"),
                        _ => format!("frame_{frame:05}.csv"),
                    })
                    .display()
                    .to_string(),
                None => "no frame (no output)".into(),
            });
            let rewound = sim.rewind();
            let saved = match (&self.opts.out_dir, rewound) {
                (Some(dir), true) => checkpoint(sim, frame + 1, next_frame, collection)
                    .map(|_| format!("{} (t = {:.6} s)", dir.join("checkpoint.bin").display(), sim.time())),
                _ => Ok("no checkpoint (no output)".into()),
            };
            match (failed, saved) {
                (Ok(frame), Ok(checkpoint)) => {
                    SceneError::Failed { path: self.path.into(), source: Box::new(source), frame, checkpoint }
                }
                (Err(e), _) | (_, Err(e)) => e,
            }
        };
        while sim.time() < end - 1e-12 {
            if sim.time() >= next_frame - 1e-12 {
                write(&sim, frame, &mut collection)?;
                probes.flush()?;
                frame += 1;
                next_frame += interval;
            }
            let next_sample = self.opts.sample_times.get(res.samples.len()).copied();
            if let Some(ts) = next_sample {
                sim.limit_next_dt(ts - sim.time());
            }
            let stepped = match &self.opts.alternate_threads {
                Some(pools) => pools.step(sim.steps() - res.steps_before, &mut sim, &mut res.alternated),
                None => sim.step(),
            };
            if let Err(source) = stepped {
                progress.finish();
                probes.flush()?;
                return Err(fail(&mut sim, source, frame, next_frame, &mut collection));
            }
            if sim.excluded().len() > reported {
                log_exclusions(&sim.excluded()[reported..], sim.excluded(), sim.steps());
                reported = sim.excluded().len();
            }
            if let Some(ts) = next_sample
                && sim.time() >= ts - 1e-12 * ts.abs().max(1.0)
            {
                let state = match gathered(&mut sim) {
                    Some((p, _)) => state_of(&p),
                    None => state_of(sim.particles()),
                };
                res.samples.push((sim.time(), state));
            }
            probes.sample_if_due(&mut sim);
            res.gauges.push(gauges(&mut sim));
            progress.update(sim.time(), sim.steps(), sim.dt(), sim.steps() - res.steps_before, start);
            let by_steps = self.opts.checkpoint_every.is_some_and(|every| every > 0 && sim.steps() % every == 0);
            let mut by_time =
                self.opts.checkpoint_every_s.is_some_and(|s| last_checkpoint.elapsed().as_secs_f64() >= s);
            if let Some(h) = sim.halo_mut().filter(|_| self.opts.checkpoint_every_s.is_some()) {
                // each rank's clock says its own: checkpoint (a collective) together
                by_time = h.max(f64::from(u8::from(by_time))) > 0.0;
            }
            if by_steps || by_time {
                probes.flush()?;
                checkpoint(&mut sim, frame, next_frame, &collection)?;
                last_checkpoint = Instant::now();
            }
            let step_limit = self.opts.max_steps.is_some_and(|k| sim.steps() - res.steps_before >= k);
            let mut stop = self.opts.stop.as_ref().is_some_and(|s| s.load(Ordering::Relaxed));
            if let Some(h) = sim.halo_mut() {
                // Ctrl-C reaches each rank at its own moment: stop together
                stop = h.max(f64::from(u8::from(stop))) > 0.0;
            }
            if step_limit || stop {
                res.stopped = sim.time() < end - 1e-12;
                break;
            }
        }
        progress.finish();
        write(&sim, frame, &mut collection)?;
        probes.flush()?;
        res.probes =
            self.scene.probes.iter().filter_map(|p| Some((p.name().to_string(), probes.csv(p.name())?))).collect();
        // the final frame keeps its number: a resumed run goes on with the next one
        checkpoint(&mut sim, frame + 1, next_frame, &collection)?;
        res.wall_s = start.elapsed().as_secs_f64();
        res.steps = sim.steps();
        res.sim_time = sim.time();
        let whole = gathered(&mut sim);
        if let Some(h) = sim.halo() {
            let stats = h.stats();
            res.ranks = Some((h.size(), stats));
            let p = sim.particles();
            let owned = (0..p.len()).filter(|&i| sim.is_owned(i)).count();
            let busy: f64 = phase_seconds(&sim).iter().zip(&phases_before).map(|((_, s), (_, s0))| s - s0).sum();
            let words = [owned as f64, stats.copies as f64, busy, stats.refresh_s].map(f64::to_bits);
            let all = sim.halo_mut().expect("a distributed run").gather(&words);
            res.rank_loads = all
                .unwrap_or_default()
                .iter()
                .map(|w| {
                    let f = |k: usize| f64::from_bits(w[k]);
                    RankLoad { owned: f(0) as usize, copies: f(1) as usize, busy_s: f(2), refresh_s: f(3) }
                })
                .collect();
        }
        let (p, excluded) = match &whole {
            Some((p, excluded)) => (p, excluded.clone()),
            None => (sim.particles(), sim.excluded().to_vec()),
        };
        res.mass = (mass0, p.m()[p.fluid()].iter().map(|m| m.as_f64()).sum());
        res.final_state = state_of(p);
        res.excluded = excluded;
        res.phases = phase_seconds(&sim).into_iter().zip(phases_before).map(|((n, s), (_, s0))| (n, s - s0)).collect();
        let search = sim.search();
        res.neighbor_strategy = search.name().to_string();
        res.neighbor_bytes = search.memory_bytes();
        res.neighbor_rebuilds = sim.phase_times().neighbor_rebuilds - rebuilds_before;
        res.mean_neighbors = sph_neighbors::neighbor_stats(search, sim.particles().x()).mean;
        res.particle_bytes = sim.particles().memory_bytes();
        if let Some(name) = sim.pressure_solver() {
            let t = *sim.solver_totals();
            tracing::info!(
                "{name}: {:.2} density + {:.2} divergence iterations per step; measured density error mean {:.2e}, max {:.2e}",
                t.mean_density_iterations(),
                t.mean_divergence_iterations(),
                t.mean_density_error(),
                t.max_density_error,
            );
            res.pressure_solver = Some((name.to_string(), t));
        }
        Ok(res)
    }
}

/// Logs the particles just excluded: how many, why, and the totals so far.
fn log_exclusions(new: &[sph_physics::Excluded], all: &[sph_physics::Excluded], step: u64) {
    let count = |r: sph_physics::ExclusionReason| new.iter().filter(|e| e.reason == r).count();
    let (out, fast) =
        (count(sph_physics::ExclusionReason::OutsideDomain), count(sph_physics::ExclusionReason::TooFast));
    let mass: f64 = all.iter().map(|e| e.m).sum();
    tracing::warn!(
        "step {step}: excluded {} fluid particles ({out} left the domain, {fast} exceeded guards.max_speed); \
         {} excluded so far, mass {mass:.6e}; see excluded.csv",
        new.len(),
        all.len()
    );
}

/// Writes `excluded.csv` (atomically): one row per excluded particle — id, step, time,
/// reason, position, velocity, mass.
pub fn write_excluded(path: &std::path::Path, excluded: &[sph_physics::Excluded]) -> std::io::Result<()> {
    use std::fmt::Write;
    let mut text = String::from("id,step,time,reason,x,y,z,vx,vy,vz,mass\n");
    for e in excluded {
        let [x, y, z] = e.x;
        let [u, v, w] = e.v;
        let _ = writeln!(
            text,
            "{},{},{:e},{},{x:e},{y:e},{z:e},{u:e},{v:e},{w:e},{:e}",
            e.id,
            e.step,
            e.time,
            e.reason.name(),
            e.m
        );
    }
    crate::output::write_atomic(path, text.as_bytes())
}

/// How a run reports progress.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum ProgressMode {
    /// Nothing.
    #[default]
    Off,
    /// A tracing `info` line every this many seconds of wall time (logs, pipes, `--quiet`).
    Log(f64),
    /// A progress bar on the terminal (indicatif): simulated time / end time, steps, dt,
    /// particles, particle-steps per second, ETA.
    Bar,
}

/// The progress reporter of one run.
struct Progress {
    mode: ProgressMode,
    bar: Option<indicatif::ProgressBar>,
    last: Instant,
    t_start: f64,
    end: f64,
    n: usize,
}

impl Progress {
    fn new(mode: &ProgressMode, t_start: f64, end: f64, n: usize) -> Self {
        let bar = (*mode == ProgressMode::Bar).then(|| {
            let bar = indicatif::ProgressBar::new(1000);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{bar:30.cyan/blue} {percent:>3}% {msg} ETA {eta}")
                    .expect("a valid template"),
            );
            bar
        });
        Self { mode: mode.clone(), bar, last: Instant::now(), t_start, end, n }
    }

    fn update(&mut self, t: f64, step: u64, dt: f64, steps_here: u64, start: Instant) {
        let every = match self.mode {
            ProgressMode::Off => return,
            ProgressMode::Log(s) => s,
            ProgressMode::Bar => 0.1,
        };
        if self.last.elapsed().as_secs_f64() < every {
            return;
        }
        self.last = Instant::now();
        let el = start.elapsed().as_secs_f64().max(1e-9);
        let pss = self.n as f64 * steps_here as f64 / el;
        let msg = format!(
            "t = {t:.4}/{} s, step {step}, dt = {dt:.2e} s, {} particles, {pss:.3e} particle-steps/s",
            self.end, self.n
        );
        match &self.bar {
            Some(bar) => {
                bar.set_position(
                    (1000.0 * (t - self.t_start) / (self.end - self.t_start).max(1e-300)).clamp(0.0, 1000.0) as u64,
                );
                bar.set_message(msg);
            }
            None => {
                let eta = el * (self.end - t) / (t - self.t_start).max(1e-12);
                tracing::info!("{msg}, ETA {eta:.0} s");
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Runs a checked scene (`path` names it in errors).
pub fn run_scene(scene: &Scene, path: &str, opts: &RunOptions) -> Result<RunResult, SceneError> {
    dispatch(scene, Runner { scene, path, opts })
}
