//! `sph check SCENE.ron`: parses, checks and builds a scene without running a step.

use crate::build::{SceneError, SceneVisitor, build_simulation, dispatch, load_scene};
use crate::scene::Scene;
use clap::Args;
use sph_kernels::prelude::*;
use std::path::PathBuf;

/// Arguments of `sph check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The scene file (RON).
    pub scene: PathBuf,
}

struct Build<'a> {
    scene: &'a Scene,
    path: &'a str,
}

impl SceneVisitor for Build<'_> {
    type Output = Result<String, SceneError>;
    fn visit<V: SphVector, K: Kernel>(self, kernel: K) -> Self::Output {
        let sim = build_simulation::<V, K>(self.scene, kernel, self.path, Vec::new())?;
        let p = sim.particles();
        let search = sim.search();
        Ok(format!(
            "{} fluid + {} wall particles, h = {} m, first dt = {:.3e} s, {} steps ≈ end {} s / dt; \
             neighbours: {} ({:.1} MB); plugins: {}",
            p.n_fluid(),
            p.n_boundary(),
            sim.kernel().h(),
            sim.dt(),
            (self.scene.end_time / sim.dt()).ceil(),
            self.scene.end_time,
            search.name(),
            search.memory_bytes() as f64 / 1e6,
            sim.plugin_names().join(", ")
        ))
    }
}

/// Sets up a checked scene as `sph check` does (particles, fields, neighbour search, the
/// first rates and time step) and returns its one-line summary.
pub fn set_up(scene: &Scene, path: &str) -> Result<String, SceneError> {
    dispatch(scene, Build { scene, path })
}

/// Checks the scene: 0 if it would run, 2 with the located error if not. The same checks
/// run before `sph run` steps: RON syntax and unknown fields (with "did you mean"), values
/// out of range, geometry (blocks outside the domain, too few wall layers, …), and the
/// set-up itself (fields, neighbour search, the first rates and time step).
pub fn run(args: &CheckArgs) -> u8 {
    let path = args.scene.display().to_string();
    let result = load_scene(&args.scene).and_then(|scene| set_up(&scene, &path));
    match result {
        Ok(summary) => {
            println!("{path}: ok — {summary}");
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}
