//! `sph run SCENE.ron [--out DIR] [--force] [--end-time T] [--threads N] [--checkpoint-every N]`
//! and `sph run --resume CHECKPOINT`.

use crate::build::{check_scene, load_scene, parse_scene};
use crate::checkpoint;
use crate::output::write_atomic;
use crate::runner::{ProgressMode, RunOptions, RunResult, run_scene};
use crate::scene::Scene;
use clap::Args;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Arguments of `sph run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scene file (RON); not needed with `--resume`.
    #[arg(required_unless_present = "resume")]
    pub scene: Option<PathBuf>,
    /// Output folder (default: `runs/<scene name>`; with `--resume`, the checkpoint's folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write into an existing, non-empty output folder.
    #[arg(long)]
    pub force: bool,
    /// Overrides the scene's end time (s).
    #[arg(long)]
    pub end_time: Option<f64>,
    /// Rayon worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write `checkpoint.bin` every N steps (one is always written at the end or on Ctrl-C).
    #[arg(long)]
    pub checkpoint_every: Option<u64>,
    /// Also write `checkpoint.bin` every S seconds of wall time.
    #[arg(long)]
    pub checkpoint_every_s: Option<f64>,
    /// Continue a run from its checkpoint, bit-identically to a run done in one go.
    #[arg(long, conflicts_with = "scene")]
    pub resume: Option<PathBuf>,
    /// No progress bar: plain log lines every 10 s instead.
    #[arg(long)]
    pub quiet: bool,
    /// More log detail (-v debug, -vv trace); `RUST_LOG` overrides.
    #[arg(short, long, action = clap::ArgAction::Count)]
    pub verbose: u8,
}

/// Sends tracing events to stderr: `RUST_LOG` if set, else info (debug with -v, trace -vv).
fn init_logging(verbose: u8) {
    let default = match verbose {
        0 => "info",
        1 => "debug",
        _ => "trace",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default));
    let _ =
        tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_target(false).try_init();
}

/// Whether `dir` exists and holds anything.
fn non_empty(dir: &Path) -> bool {
    std::fs::read_dir(dir).map(|mut d| d.next().is_some()).unwrap_or(false)
}

/// Runs the scene; returns the exit code (0 success, 1 failed run, 2 bad scene or usage).
pub fn run(args: &RunArgs) -> u8 {
    init_logging(args.verbose);
    // under mpirun, rank 0 checks the folder and reports; every rank runs its slab
    let (rank, size) = crate::distributed::mpi_rank_and_size();
    let code = run_rank(args, rank);
    if code != 0 && size > 1 {
        // the other ranks may wait on this one: stop them all
        crate::distributed::abort_world(i32::from(code));
    }
    code
}

fn run_rank(args: &RunArgs, rank: usize) -> u8 {
    // the scene: from its file, or as run, from the checkpoint
    let (scene, path, resume, out) = match &args.resume {
        Some(ck_path) => {
            let ck = match checkpoint::load(ck_path) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("error: {e}");
                    return 2;
                }
            };
            let label = format!("{} (scene as run)", ck_path.display());
            let scene = match parse_scene(&ck.header.scene, &label).and_then(|s| check_scene(&s, &label).map(|_| s)) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return 2;
                }
            };
            let out = args.out.clone().unwrap_or_else(|| ck_path.parent().unwrap_or(Path::new(".")).to_path_buf());
            (scene, label, Some((ck_path.clone(), ck)), out)
        }
        None => {
            let file = args.scene.as_ref().expect("clap requires a scene without --resume");
            let scene: Scene = match load_scene(file) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return 2;
                }
            };
            let out = args.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&scene.name));
            if rank == 0 && non_empty(&out) && !args.force {
                eprintln!(
                    "error: the output folder {} exists and is not empty; pass --force to write into it, \
                     --out DIR for another, or --resume {}/checkpoint.bin to continue it",
                    out.display(),
                    out.display()
                );
                return 2;
            }
            (scene, file.display().to_string(), None, out)
        }
    };
    if let Err(e) = super::set_threads(args.threads) {
        eprintln!("error: {e}");
        return 2;
    }
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("error: cannot create {}: {e}", out.display());
        return 1;
    }
    let scene_text = ron::ser::to_string_pretty(&scene, Default::default()).unwrap_or_default();
    // every rank would write the same file: rank 0 does
    if rank == 0
        && let Err(e) = write_atomic(&out.join("scene.ron"), scene_text.as_bytes())
    {
        eprintln!("error: cannot write {}: {e}", out.join("scene.ron").display());
        return 1;
    }
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // a second Ctrl-C while stopping kills the process as usual
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("\nstopping after this step (a final frame and a checkpoint follow); Ctrl-C again to kill");
        });
    }
    let progress =
        if args.quiet || !std::io::stderr().is_terminal() { ProgressMode::Log(10.0) } else { ProgressMode::Bar };
    let opts = RunOptions {
        end_time: args.end_time,
        out_dir: Some(out.clone()),
        progress,
        checkpoint_every: args.checkpoint_every,
        checkpoint_every_s: args.checkpoint_every_s,
        resume,
        stop: Some(stop),
        ..Default::default()
    };
    let started = std::time::SystemTime::now();
    match super::on_pool(|| run_scene(&scene, &path, &opts)) {
        Ok(_) if rank > 0 => 0,
        Ok(r) => {
            println!(
                "{}: {} fluid + {} wall particles, steps {}–{} to t = {:.4} s in {:.2} s: {:.3e} fluid particle-steps/s; mass change {:.1e}{}; frames in {}",
                scene.name,
                r.fluid,
                r.boundary,
                r.steps_before,
                r.steps,
                r.sim_time,
                r.wall_s,
                r.particle_steps_per_s(),
                (r.mass.1 - r.mass.0).abs() / r.mass.0,
                if r.stopped { " (stopped: resume with --resume)" } else { "" },
                out.display()
            );
            let phases: Vec<String> = r.phases.iter().map(|(n, s)| format!("{n} {s:.2} s")).collect();
            println!("phases: {}", phases.join(", "));
            if !r.excluded.is_empty() {
                let mass: f64 = r.excluded.iter().map(|e| e.m).sum();
                println!(
                    "excluded: {} fluid particles, mass {mass:.6e} ({:.2e} of the total); listed in {}",
                    r.excluded.len(),
                    mass / r.mass.0,
                    out.join("excluded.csv").display()
                );
            }
            if let Some((ranks, h)) = &r.ranks {
                println!(
                    "ranks: {ranks}; on rank 0: halo refreshes {:.3} s ({} of them, {:.1} µs each), step preparations (migration, halo) {:.3} s, {} migrated, {} halo copies at the end",
                    h.refresh_s,
                    h.refreshes,
                    1e6 * h.refresh_s / (h.refreshes.max(1) as f64),
                    h.prepare_s,
                    h.migrated,
                    h.copies
                );
            }
            println!("state hash: {:016x}", r.final_state.hash());
            if let Err(e) = write_run_json(&out, &r, started) {
                eprintln!("error: cannot write {}: {e}", out.join("run.json").display());
                return 1;
            }
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}

/// `run.json`: the version, the command line, the timings and the final statistics.
fn write_run_json(out: &Path, r: &RunResult, started: std::time::SystemTime) -> std::io::Result<()> {
    let since_epoch =
        |t: std::time::SystemTime| t.duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let json = serde_json::json!({
        "version": env!("CARGO_PKG_VERSION"),
        "command_line": std::env::args().collect::<Vec<_>>(),
        "started_unix_s": since_epoch(started),
        "threads": rayon::current_num_threads(),
        "ranks": r.ranks.as_ref().map_or(1, |(n, _)| *n),
        "halo": r.ranks.as_ref().map(|(_, h)| serde_json::json!({
            "refresh_s": h.refresh_s,
            "refreshes": h.refreshes,
            "prepare_s": h.prepare_s,
            "migrated": h.migrated,
            "rebalances": h.rebalances,
            "copies": h.copies,
        })),
        "fluid_particles": r.fluid,
        "wall_particles": r.boundary,
        "steps_before": r.steps_before,
        "steps": r.steps,
        "sim_time_s": r.sim_time,
        "stopped": r.stopped,
        "wall_s": r.wall_s,
        "fluid_particle_steps_per_s": r.particle_steps_per_s(),
        "mass_start": r.mass.0,
        "mass_end": r.mass.1,
        "neighbor_strategy": r.neighbor_strategy,
        "neighbor_bytes": r.neighbor_bytes,
        "mean_neighbors": r.mean_neighbors,
        "particle_bytes": r.particle_bytes,
        "peak_rss_bytes": super::bench::peak_rss_bytes(),
        "state_hash": format!("{:016x}", r.final_state.hash()),
        "excluded_particles": r.excluded.len(),
        "excluded_mass": r.excluded.iter().map(|e| e.m).sum::<f64>(),
        "excluded_by_reason": {
            "outside_domain": r.excluded.iter().filter(|e| e.reason == sph_physics::ExclusionReason::OutsideDomain).count(),
            "too_fast": r.excluded.iter().filter(|e| e.reason == sph_physics::ExclusionReason::TooFast).count(),
        },
        "phases_s": r.phases.iter().map(|(n, s)| (n.clone(), serde_json::json!(s))).collect::<serde_json::Map<_, _>>(),
        "pressure_solver": r.pressure_solver.as_ref().map(|(name, t)| serde_json::json!({
            "name": name,
            "steps": t.steps,
            "mean_density_iterations": t.mean_density_iterations(),
            "mean_divergence_iterations": t.mean_divergence_iterations(),
            "mean_density_error": t.mean_density_error(),
            "max_density_error": t.max_density_error,
        })),
    });
    write_atomic(&out.join("run.json"), serde_json::to_string_pretty(&json).unwrap_or_default().as_bytes())
}
