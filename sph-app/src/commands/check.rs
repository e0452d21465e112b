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

/// What setting up a scene made: the summary `sph check` prints (its `Display`), and the
/// plugins and optional fields the simulation holds, so that a caller can see that a scene
/// allocates only what it names without instantiating the solver itself.
#[derive(Clone, Debug, PartialEq)]
pub struct SetUp {
    /// Fluid particles.
    pub n_fluid: usize,
    /// Wall particles.
    pub n_boundary: usize,
    /// Smoothing length h (m).
    pub h: f64,
    /// The first time step (s).
    pub dt: f64,
    /// The scene's end time (s).
    pub end_time: f64,
    /// The neighbour strategy chosen.
    pub neighbors: String,
    /// Bytes of the neighbour structure.
    pub neighbor_bytes: usize,
    /// The plugins' names, in pipeline order (fused sweeps as `a+b`).
    pub plugins: Vec<&'static str>,
    /// The optional scalar fields allocated (beyond x, v, m, ρ, p), in registration order.
    pub scalar_fields: Vec<String>,
    /// The optional vector fields allocated, in registration order.
    pub vector_fields: Vec<String>,
}

impl std::fmt::Display for SetUp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} fluid + {} wall particles, h = {:.4e} m, first dt = {:.3e} s, {} steps ≈ end {} s / dt; \
             neighbours: {} ({:.1} MB); plugins: {}",
            self.n_fluid,
            self.n_boundary,
            self.h,
            self.dt,
            (self.end_time / self.dt).ceil(),
            self.end_time,
            self.neighbors,
            self.neighbor_bytes as f64 / 1e6,
            self.plugins.join(", ")
        )
    }
}

impl SceneVisitor for Build<'_> {
    type Output = Result<SetUp, SceneError>;
    fn visit<V: SphVector, K: Kernel>(self, kernel: K) -> Self::Output {
        let sim = build_simulation::<V, K>(self.scene, kernel, self.path, Vec::new())?;
        let p = sim.particles();
        let search = sim.search();
        Ok(SetUp {
            n_fluid: p.n_fluid(),
            n_boundary: p.n_boundary(),
            h: sim.kernel().h().as_f64(),
            dt: sim.dt(),
            end_time: self.scene.end_time,
            neighbors: search.name().to_string(),
            neighbor_bytes: search.memory_bytes(),
            plugins: sim.plugin_names(),
            scalar_fields: p.extra().scalar_names().map(String::from).collect(),
            vector_fields: p.extra().vector_names().map(String::from).collect(),
        })
    }
}

/// Sets up a checked scene as `sph check` does (particles, fields, neighbour search, the
/// first rates and time step) and returns what it made; its `Display` is the one-line
/// summary.
pub fn set_up(scene: &Scene, path: &str) -> Result<SetUp, SceneError> {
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
