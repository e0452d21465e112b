//! `sph run SCENE.ron [--out DIR]`.

use crate::build::load_scene;
use crate::output::write_atomic;
use crate::runner::{RunOptions, run_scene};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `sph run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scene file (RON).
    pub scene: PathBuf,
    /// Output folder (default: `runs/<scene name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overrides the scene's end time (s).
    #[arg(long)]
    pub end_time: Option<f64>,
    /// Rayon worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs the scene; returns the exit code (0 success, 1 failed run, 2 bad scene).
pub fn run(args: &RunArgs) -> u8 {
    let scene = match load_scene(&args.scene) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    if let Some(t) = args.threads
        && let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(t).build_global()
    {
        eprintln!("error: --threads {t}: {e}");
        return 2;
    }
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&scene.name));
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("error: cannot create {}: {e}", out.display());
        return 1;
    }
    let _ = write_atomic(
        &out.join("scene.ron"),
        ron::ser::to_string_pretty(&scene, Default::default()).unwrap_or_default().as_bytes(),
    );
    let opts = RunOptions {
        end_time: args.end_time,
        out_dir: Some(out.clone()),
        progress_every_s: (!args.quiet).then_some(2.0),
        sample_times: Vec::new(),
    };
    match run_scene(&scene, &args.scene.display().to_string(), &opts) {
        Ok(r) => {
            println!(
                "{}: {} fluid + {} wall particles, {} steps to t = {:.4} s in {:.2} s: {:.3e} fluid particle-steps/s; mass change {:.1e}; frames in {}",
                scene.name,
                r.fluid,
                r.boundary,
                r.steps,
                r.sim_time,
                r.wall_s,
                r.particle_steps_per_s(),
                (r.mass.1 - r.mass.0).abs() / r.mass.0,
                out.display()
            );
            let phases: Vec<String> = r.phases.iter().map(|(n, s)| format!("{n} {s:.2} s")).collect();
            println!("phases: {}", phases.join(", "));
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}
