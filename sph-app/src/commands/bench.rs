//! `sph bench [SCENE.ron] [--particles N] [--steps K | --sim-time T] [--threads N]
//! [--neighbors KIND] [--kernel K] [--h-over-dx H] [--alternate-threads 1,2] [--format
//! table|json]`: how fast a scene steps, and where the time and the memory go.

use super::Format;
use crate::build::{check_scene, load_scene, parse_scene, particles_of};
use crate::commands::scene::EXAMPLES;
use crate::runner::{RunOptions, RunResult, run_scene};
use crate::scene::{OutputFormat, Scene};
use clap::Args;
use sph_neighbors::NeighborKind;
use std::path::PathBuf;

/// The scene `sph bench` runs without one: the 3D dam break of `../shared/peers`.
pub const DEFAULT_SCENE: &str = "dam-break-3d";

/// Arguments of `sph bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The scene file (RON); default the built-in 3D dam break (`sph scene --example
    /// dam-break-3d`).
    pub scene: Option<PathBuf>,
    /// Rescale the spacing so that the fluid has about this many particles.
    #[arg(long)]
    pub particles: Option<usize>,
    /// Steps to run (default 20).
    #[arg(long, conflicts_with = "sim_time")]
    pub steps: Option<u64>,
    /// Simulated time to run (s) instead of a step count.
    #[arg(long)]
    pub sim_time: Option<f64>,
    /// Rayon worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Override the scene's neighbour strategy, in scene syntax: `Grid`, `KdTree`,
    /// `"StoredList(rebuild_every: 10)"`, `Auto`.
    #[arg(long)]
    pub neighbors: Option<String>,
    /// Override the scene's kernel, in scene syntax (`WendlandC2`, `CubicSpline`, …).
    #[arg(long, value_parser = super::validate::parse_kernel)]
    pub kernel: Option<sph_kernels::KernelKind>,
    /// Override the scene's h/dx (the scene's checks then apply: enough wall layers for the
    /// kernel's support, …).
    #[arg(long)]
    pub h_over_dx: Option<f64>,
    /// Override the scene's `reorder_every`: sort the particles into Morton order every K
    /// steps (0: never).
    #[arg(long, value_name = "K")]
    pub reorder_every: Option<u64>,
    /// Run the scene with this pressure solver (`Scene::use_pressure_solver`) instead of its
    /// own.
    #[arg(long, value_enum)]
    pub solver: Option<crate::scene::SolverChoice>,
    /// Take the steps in turn on pools of these thread counts (A B B A …, comma-separated)
    /// and time each pool's steps apart: the speed-up of more threads, measured within one
    /// run so that a shared machine's drifting load reaches every pool alike.
    #[arg(long, value_delimiter = ',', value_name = "N,M")]
    pub alternate_threads: Vec<usize>,
    /// `table` or `json` (one object with the keys `particles`, `steps`, `sim_time`,
    /// `wall_s`, `particle_steps_per_s`, `peak_rss_bytes`, `neighbor_bytes`, `phases`, …).
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

/// The peak resident set size of this process (`VmHWM` of `/proc/self/status`, Linux), in
/// bytes; `None` where the kernel does not report it.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The fluid particle count of `scene` (its lattice, without running anything).
fn fluid_count(scene: &Scene) -> usize {
    match scene.dimension {
        1 => particles_of::<f64>(scene).n_fluid(),
        2 => particles_of::<glam::DVec2>(scene).n_fluid(),
        _ => particles_of::<glam::DVec3>(scene).n_fluid(),
    }
}

/// Rescales the spacing (h/dx fixed) so that the fluid has about `target` particles: two
/// passes of `dx ← dx (n/target)^(1/d)`, each recounting the lattice, then the closest count
/// among spacings within ±5% of that (a lattice grows by whole layers, so a count is only
/// reachable to about one layer, `d/N^(1/d)` relative).
pub fn rescale_to(scene: &mut Scene, target: usize) {
    let target = target.max(1);
    for _ in 0..2 {
        let n = fluid_count(scene).max(1);
        scene.spacing *= (n as f64 / target as f64).powf(1.0 / scene.dimension as f64);
    }
    let dx = scene.spacing;
    let miss = |n: usize| (n as f64 - target as f64).abs();
    let mut best = (miss(fluid_count(scene)), dx);
    for k in 1..=10 {
        for sign in [-1.0, 1.0] {
            scene.spacing = dx * (1.0 + sign * 0.005 * k as f64);
            let m = miss(fluid_count(scene));
            if m < best.0 {
                best = (m, scene.spacing);
            }
        }
    }
    scene.spacing = best.1;
}

/// The benchmark's result as one JSON object.
pub fn to_json(scene: &Scene, r: &RunResult, threads: usize, peak_rss: Option<u64>) -> serde_json::Value {
    let mut j = run_json(scene, r, threads, peak_rss);
    j["alternated_threads"] = alternated_json(r);
    j
}

/// Each alternated pool's steps as JSON objects (`threads`, `steps`, `step_s`,
/// `each_step_s`, `each_witness_s`, `each_burns_per_s`, `particle_steps_per_s`, the
/// speed-ups over the first pool `speedup_of_means`, `speedup_median_of_rounds`,
/// `speedup_of_fastest`, `speedup_median_of_passed_rounds` with `passed_rounds`, the host's
/// ceiling `host_ceiling_median_of_rounds` and `share_of_host_ceiling_median_of_rounds`,
/// `phases`); empty without them.
fn alternated_json(r: &RunResult) -> serde_json::Value {
    let pool = |a: &crate::runner::PoolTimes| {
        let phases: serde_json::Map<String, serde_json::Value> =
            a.phases.iter().map(|(n, s)| (n.clone(), serde_json::json!(s))).collect();
        let speedup = speedup(r, a);
        serde_json::json!({
            "threads": a.threads, "steps": a.steps(), "step_s": a.step_s(),
            "particle_steps_per_s": a.particle_steps_per_s(r.fluid), "each_step_s": a.each_step_s,
            "each_witness_s": a.each_witness_s, "each_burns_per_s": a.each_burns_per_s,
            "speedup_of_means": speedup.map(|s| s.of_means),
            "speedup_median_of_rounds": speedup.map(|s| s.median_of_rounds),
            "speedup_of_fastest": speedup.map(|s| s.of_fastest),
            "passed_rounds": speedup.map(|s| s.passed_rounds),
            "speedup_median_of_passed_rounds": speedup.and_then(|s| s.median_of_passed_rounds),
            "host_ceiling_median_of_rounds": speedup.and_then(|s| s.median_host_ceiling),
            "share_of_host_ceiling_median_of_rounds": speedup.and_then(|s| s.median_share_of_host_ceiling),
            "phases": phases,
        })
    };
    serde_json::Value::Array(r.alternated.iter().map(pool).collect())
}

/// The run's keys of [`to_json`].
fn run_json(scene: &Scene, r: &RunResult, threads: usize, peak_rss: Option<u64>) -> serde_json::Value {
    let phases: serde_json::Map<String, serde_json::Value> =
        r.phases.iter().map(|(n, s)| (n.clone(), serde_json::json!(s))).collect();
    serde_json::json!({
        "scene": scene.name,
        "dimension": scene.dimension,
        "precision": format!("{:?}", scene.precision),
        "spacing": scene.spacing,
        "kernel": format!("{:?}", scene.kernel),
        "h_over_dx": scene.h_over_dx,
        "threads": threads,
        "particles": r.fluid,
        "wall_particles": r.boundary,
        "steps": r.steps - r.steps_before,
        "sim_time": r.sim_time,
        "wall_s": r.wall_s,
        "particle_steps_per_s": r.particle_steps_per_s(),
        "mean_neighbors": r.mean_neighbors,
        "neighbor_strategy": r.neighbor_strategy,
        "reorder_every": scene.reorder_every,
        "neighbor_bytes": r.neighbor_bytes,
        "neighbor_rebuilds": r.neighbor_rebuilds,
        "particle_bytes": r.particle_bytes,
        "peak_rss_bytes": peak_rss,
        "phases": phases,
        "pressure_solver": solver_name(r),
        "wall_s_per_sim_s": r.wall_s / r.sim_time.max(1e-300),
        "density_iterations_per_step": r.pressure_solver.as_ref().map(|(_, t)| t.mean_density_iterations()),
        "divergence_iterations_per_step": r.pressure_solver.as_ref().map(|(_, t)| t.mean_divergence_iterations()),
        "mean_density_error": r.pressure_solver.as_ref().map(|(_, t)| t.mean_density_error()),
        "max_density_error": r.pressure_solver.as_ref().map(|(_, t)| t.max_density_error),
        "front_vs_martin_moyce": front_error(scene, r).map(|(e, d)| serde_json::json!({"max_deviation": e, "points": d})),
        "ranks": r.ranks.as_ref().map_or(1, |(n, _)| *n),
        "halo_refresh_s": r.ranks.as_ref().map(|(_, h)| h.refresh_s),
        "halo_refreshes": r.ranks.as_ref().map(|(_, h)| h.refreshes),
        "halo_prepare_s": r.ranks.as_ref().map(|(_, h)| h.prepare_s),
        "halo_copies": r.ranks.as_ref().map(|(_, h)| h.copies),
        "halo_selections": r.ranks.as_ref().map(|(_, h)| h.selections),
        "rank_loads": r.rank_loads.iter().map(|l| serde_json::json!({
            "owned": l.owned, "copies": l.copies, "busy_s": l.busy_s, "refresh_s": l.refresh_s,
        })).collect::<Vec<_>>(),
    })
}

/// An alternated pool's speed-up over the first pool ([`crate::runner::PoolTimes::speedup_over`]).
fn speedup(r: &RunResult, a: &crate::runner::PoolTimes) -> Option<crate::runner::Speedup> {
    a.speedup_over(r.alternated.first()?)
}

/// The table of the alternated pools: each pool's steps, wall time, speed and speed-up over
/// the first, then every phase's µs a step on each pool.
fn alternated_table(r: &RunResult) -> String {
    let first = r.alternated.first().map_or(1, |a| a.threads);
    let speedups: Vec<Option<crate::runner::Speedup>> = r.alternated.iter().map(|a| speedup(r, a)).collect();
    let mut t = format!("threads alternated step by step (A B B A …), speed-up over {first} thread(s):\n");
    t += "  threads   steps   step wall s     µs/step  particle-steps/s   speed-up: of means, median of rounds, of fastest steps\n";
    for (a, s) in r.alternated.iter().zip(&speedups) {
        t += &format!(
            "  {:>7} {:>7} {:>13.3} {:>11.0} {:>17.3e}   {}\n",
            a.threads,
            a.steps(),
            a.step_s(),
            1e6 * a.step_s() / a.steps().max(1) as f64,
            a.particle_steps_per_s(r.fluid),
            s.map_or("-".into(), |s| format!("{:.3}, {:.3}, {:.3}", s.of_means, s.median_of_rounds, s.of_fastest))
        );
    }
    // the pools after the first, with their speed-ups over it
    let others: Vec<_> =
        r.alternated.iter().zip(&speedups).skip(1).filter_map(|(a, s)| s.map(|s| (a.threads, s))).collect();
    let three = |x: Option<f64>| x.map_or("-".into(), |m| format!("{m:.3}"));
    if r.alternated.len() > 1 {
        t += &format!(
            "  rounds whose two steps pass the witness of the host (within {:.0}% of their pool's fastest in this run):\n",
            100.0 * (crate::runner::PASS_WITHIN - 1.0)
        );
        for (threads, s) in &others {
            let median = three(s.median_of_passed_rounds);
            t += &format!(
                "  {threads:>7} threads: {} of {} rounds, median speed-up {median}\n",
                s.passed_rounds, s.rounds
            );
        }
        t += "  the host's ceiling (what the same rounds' burns of pure arithmetic scaled by), median over rounds,\n";
        t += "  and the speed-up's share of it, round by round:\n";
        for (threads, s) in &others {
            let (ceiling, share) = (three(s.median_host_ceiling), three(s.median_share_of_host_ceiling));
            t += &format!("  {threads:>7} threads: ceiling {ceiling}, share {share}\n");
        }
    }
    let names: Vec<&String> =
        r.alternated.first().map(|a| a.phases.iter().map(|(n, _)| n).collect()).unwrap_or_default();
    let head: String = r.alternated.iter().map(|a| format!(" {:>12}", format!("{} thr µs", a.threads))).collect();
    t += &format!("  {:<36}{head}\n", "phase");
    for name in names {
        let row: String = r
            .alternated
            .iter()
            .map(|a| {
                let s = a.phases.iter().find(|(n, _)| n == name).map_or(0.0, |(_, s)| *s);
                format!(" {:>12.0}", 1e6 * s / a.steps().max(1) as f64)
            })
            .collect();
        t += &format!("  {name:<36}{row}\n");
    }
    t
}

/// The solver's name: the implicit one's, else `wcsph`.
fn solver_name(r: &RunResult) -> String {
    r.pressure_solver.as_ref().map_or("wcsph".into(), |(n, _)| n.clone())
}

/// For a dam break (a scene named `dam-break…`): the largest relative deviation of the front
/// from Martin & Moyce up to the run's end and the per-point details; `a` is the first fluid
/// block's width along x.
fn front_error(scene: &Scene, r: &RunResult) -> Option<(f64, Vec<String>)> {
    if !scene.name.starts_with("dam-break") || r.steps_before > 0 {
        return None;
    }
    let a = scene.fluid.iter().find_map(|f| match f {
        crate::scene::FluidSpec::Block { lo, hi, .. } => Some(hi[0] - lo[0]),
        _ => None,
    })?;
    let ev = crate::validate::martin_moyce(r, a);
    (!ev.details.is_empty()).then_some((ev.error, ev.details))
}

/// The benchmark's result as a table.
pub fn to_table(scene: &Scene, r: &RunResult, threads: usize, peak_rss: Option<u64>) -> String {
    let all = (r.fluid + r.boundary).max(1) as f64;
    let mb = |b: f64| b / 1e6;
    let mut t = format!(
        "sph bench: {} ({}D, {:?}, {:?}, dx = {:.4} m, h/dx = {}), {threads} threads\n",
        scene.name, scene.dimension, scene.precision, scene.kernel, scene.spacing, scene.h_over_dx
    );
    t += &format!("particles         {} fluid + {} wall\n", r.fluid, r.boundary);
    if let Some(k) = scene.reorder_every {
        t += &format!("reorder           Morton order every {k} steps\n");
    }
    t += &format!("steps             {} to t = {:.5} s\n", r.steps - r.steps_before, r.sim_time);
    t += &format!("wall time         {:.3} s\n", r.wall_s);
    t += &format!("particle-steps/s  {:.3e} (fluid)\n", r.particle_steps_per_s());
    t += &format!(
        "neighbours        {}, mean {:.1} per particle, {:.1} MB ({:.0} bytes/particle), {} rebuilds\n",
        r.neighbor_strategy,
        r.mean_neighbors,
        mb(r.neighbor_bytes as f64),
        r.neighbor_bytes as f64 / all,
        r.neighbor_rebuilds
    );
    t += &format!(
        "particle store    {:.1} MB ({:.0} bytes/particle)\n",
        mb(r.particle_bytes as f64),
        r.particle_bytes as f64 / all
    );
    match peak_rss {
        Some(b) => t += &format!("peak RSS          {:.1} MB ({:.0} bytes/particle)\n", mb(b as f64), b as f64 / all),
        None => t += "peak RSS          (not reported on this system)\n",
    }
    t += &format!(
        "pressure solver   {}, {:.1} s of wall time per simulated second\n",
        solver_name(r),
        r.wall_s / r.sim_time.max(1e-300)
    );
    if let Some((_, s)) = &r.pressure_solver {
        t += &format!(
            "iterations        {:.2} density + {:.2} divergence per step; density error mean {:.2e}, max {:.2e}\n",
            s.mean_density_iterations(),
            s.mean_divergence_iterations(),
            s.mean_density_error(),
            s.max_density_error
        );
    }
    if let Some((e, details)) = front_error(scene, r) {
        t += &format!("front             max deviation {:.1}% from Martin & Moyce 1952\n", 100.0 * e);
        for d in details {
            t += &format!("                  {d}\n");
        }
    }
    if let Some((n, h)) = &r.ranks {
        t += &format!(
            "ranks             {n} (MPI); rank 0: {} halo copies, {} halo selections, halo refresh {:.3} s ({:.0} µs each), step preparation {:.3} s\n",
            h.copies,
            h.selections,
            h.refresh_s,
            1e6 * h.refresh_s / h.refreshes.max(1) as f64,
            h.prepare_s
        );
        for (k, l) in r.rank_loads.iter().enumerate() {
            t += &format!(
                "  rank {k}          {} owned + {} copies, busy {:.3} s, halo refresh {:.3} s\n",
                l.owned, l.copies, l.busy_s, l.refresh_s
            );
        }
    }
    let total: f64 = r.phases.iter().map(|(_, s)| s).sum::<f64>().max(1e-12);
    t += "phase                                      s   share   µs/step\n";
    let steps = (r.steps - r.steps_before).max(1) as f64;
    for (name, s) in &r.phases {
        t += &format!("  {name:<36} {s:>8.3} {:>6.1}% {:>9.0}\n", 100.0 * s / total, 1e6 * s / steps);
    }
    if !r.alternated.is_empty() {
        t += &alternated_table(r);
    }
    t
}

/// Runs the benchmark; returns the exit code (0 success, 1 failed run, 2 bad scene or usage).
pub fn run(args: &BenchArgs) -> u8 {
    if let Some(t) = args.sim_time
        && !(t.is_finite() && t > 0.0)
    {
        eprintln!("error: --sim-time {t} must be a positive time in s");
        return 2;
    }
    let loaded = match &args.scene {
        Some(file) => load_scene(file),
        None => {
            let text = EXAMPLES.iter().find(|(n, _, _)| *n == DEFAULT_SCENE).expect("shipped").2;
            parse_scene(text, "dam_break_3d.ron (built in)")
        }
    };
    let mut scene = match loaded {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    if let Some(kind) = &args.neighbors {
        match ron::from_str::<NeighborKind>(kind) {
            Ok(k) => scene.neighbors = k,
            Err(e) => {
                eprintln!(
                    "error: --neighbors `{kind}`: {e}; valid: Grid, KdTree, StoredList(skin: 0.1, rebuild_every: 10), \
                     Auto, AutoWithin(memory_budget_mb: 500), BruteForce"
                );
                return 2;
            }
        }
    }
    if let Some(k) = args.kernel {
        scene.kernel = k;
    }
    if let Some(r) = args.h_over_dx {
        scene.h_over_dx = r;
    }
    if let Some(k) = args.reorder_every {
        scene.reorder_every = (k > 0).then_some(k);
    }
    if let Some(choice) = args.solver {
        scene.use_pressure_solver(crate::scene::PressureSolverSpec::of(choice));
    }
    if let Some(n) = args.particles {
        if n == 0 {
            eprintln!("error: --particles must be at least 1");
            return 2;
        }
        rescale_to(&mut scene, n);
    }
    scene.output.format = OutputFormat::None;
    scene.probes.clear();
    if let Err(e) = check_scene(&scene, "the benchmark scene") {
        eprintln!("error: {e}");
        return 2;
    }
    if let Err(e) = super::set_threads(args.threads) {
        eprintln!("error: {e}");
        return 2;
    }
    let alternate_threads = match args.alternate_threads.as_slice() {
        [] => None,
        threads => match crate::runner::AlternatePools::new(threads) {
            Ok(p) => Some(p),
            Err(e) => {
                eprintln!("error: --alternate-threads: {e}");
                return 2;
            }
        },
    };
    let opts = RunOptions {
        end_time: Some(args.sim_time.unwrap_or(f64::INFINITY)),
        alternate_threads,
        max_steps: if args.sim_time.is_some() { None } else { Some(args.steps.unwrap_or(20)) },
        ..Default::default()
    };
    let result = match super::on_pool(|| run_scene(&scene, "the benchmark scene", &opts)) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            crate::distributed::abort_world(1);
            return 1;
        }
    };
    if crate::distributed::mpi_rank_and_size().0 > 0 {
        return 0; // rank 0 reports
    }
    let threads = rayon::current_num_threads();
    let rss = peak_rss_bytes();
    match args.format {
        Format::Table => print!("{}", to_table(&scene, &result, threads, rss)),
        Format::Json => println!("{}", to_json(&scene, &result, threads, rss)),
    }
    0
}
