//! Scene → simulation: loading with located errors, checks, particle generation, and the
//! one dispatch from the scene's dimension, precision and kernel to monomorphised code.

use crate::scene::{
    FlowProfile, FluidSpec, ParticleMass, PluginSpec, Precision, PressureSolverSpec, Scene, SurfaceTensionModel,
    WallSpec,
};
use glam::{DVec2, DVec3, Vec2, Vec3};
use sph_core::{ParticleInit, Particles};
use sph_kernels::prelude::*;
use sph_kernels::{KernelKind, SmoothingKernel};
use sph_neighbors::{Domain, NeighborKind};
use sph_physics::plugins::{
    AdamiWall, AkinciSurfaceTension, ArtificialViscosity, BodyForce, Buoyancy, ContinuityDensity, ContinuityWithForces,
    ContinuumSurfaceForce, DensityDiffusion, DynamicBoundary, EquationOfState, HeatConduction, LaminarViscosity,
    ParticleShifting, PressureForce, SummationDensity, TransportVelocity, VelocityDamping,
};
use sph_physics::solvers::{Dfsph, Iisph};
use sph_physics::{IntegratorKind, Material, Pipeline, SimError, Simulation, SimulationSetup, Sweep, TimeStepControl};
use std::path::Path;
use thiserror::Error;

/// A scene that cannot be read, is invalid, or cannot be set up.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The file cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// RON syntax or an unknown / mistyped field, located.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What was wrong.
        message: String,
    },
    /// A value that parses but is invalid.
    #[error("{path}: field `{field}`: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// The field path, e.g. `fluid[0].hi`.
        field: String,
        /// What is wrong and what would be valid.
        message: String,
    },
    /// The simulation could not start.
    #[error("{path}: {source}")]
    Setup {
        /// The file.
        path: String,
        /// The cause.
        source: SimError,
    },
    /// The run stopped on an error after it started (a guard, the neighbour search): the
    /// failed state went to a last frame, the state before the failing step to the checkpoint.
    #[error(
        "{path}: {source}\n  the failed state is in {frame}; the last good state (before the failing step) in {checkpoint}"
    )]
    Failed {
        /// The file.
        path: String,
        /// The cause.
        source: Box<SimError>,
        /// The frame holding the failed state (or "no frame" without output).
        frame: String,
        /// The checkpoint of the last good state (or "no checkpoint" without output).
        checkpoint: String,
    },
    /// A checkpoint cannot be written, read or applied.
    #[error(transparent)]
    Checkpoint(#[from] crate::checkpoint::CheckpointError),
}

/// RON's message, with "did you mean `…`?" for an unknown field or variant that is close
/// (Levenshtein distance ≤ 1/3 of its length, at least 2) to a valid one.
fn with_suggestion(code: &ron::Error) -> String {
    let (found, expected): (&str, &[&str]) = match code {
        ron::Error::NoSuchStructField { expected, found, .. } => (found, expected),
        ron::Error::NoSuchEnumVariant { expected, found, .. } => (found, expected),
        _ => return code.to_string(),
    };
    let best = expected.iter().map(|e| (strsim::levenshtein(found, e), *e)).min();
    match best {
        Some((d, name)) if d <= (found.chars().count() / 3).max(2) => format!("{code}; did you mean `{name}`?"),
        _ => code.to_string(),
    }
}

/// Parses a scene from RON text; `path` names it in errors.
pub fn parse_scene(text: &str, path: &str) -> Result<Scene, SceneError> {
    let mut scene: Scene = ron::from_str(text).map_err(|e| SceneError::Parse {
        path: path.into(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: with_suggestion(&e.code),
    })?;
    if scene.name.is_empty() {
        scene.name = Path::new(path).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    }
    // point files are relative to the scene file
    let base = Path::new(path).parent().filter(|b| !b.as_os_str().is_empty());
    let resolve = |file: &mut String| {
        if let Some(b) = base
            && Path::new(file.as_str()).is_relative()
        {
            *file = b.join(file.as_str()).display().to_string();
        }
    };
    for f in &mut scene.fluid {
        if let FluidSpec::Points { file, .. } = f {
            resolve(file);
        }
    }
    for w in &mut scene.walls {
        if let WallSpec::Points { file, .. } = w {
            resolve(file);
        }
    }
    check_scene(&scene, path)?;
    Ok(scene)
}

/// Reads and checks a scene file.
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    let p = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io { path: p.clone(), source })?;
    parse_scene(&text, &p)
}

/// The speed of sound of the scene: `c0`, or 10 × `expected_max_speed` (Monaghan 1994).
pub fn speed_of_sound(scene: &Scene) -> Option<f64> {
    scene.material.c0.or(scene.material.expected_max_speed.map(|u| 10.0 * u))
}

/// Checks a `Points` entry of fluid or walls: its file reads as `d`-dimensional points and its
/// velocity, if given, has `d` finite components; the error names the sub-field.
fn point_file_ok(file: &str, velocity: &[f64], d: usize) -> Result<(), (&'static str, String)> {
    crate::points::read_points(file, d).map_err(|e| ("file", e))?;
    let velocity_ok = velocity.is_empty() || (velocity.len() == d && velocity.iter().all(|c| c.is_finite()));
    if velocity_ok { Ok(()) } else { Err(("velocity", format!("needs {d} components"))) }
}

/// Checks every value that parses but cannot run; errors name the field and what is valid.
pub fn check_scene(s: &Scene, path: &str) -> Result<(), SceneError> {
    let bad =
        |field: &str, message: String| Err(SceneError::Invalid { path: path.into(), field: field.into(), message });
    if !(s.dimension == 2 || s.dimension == 3) {
        return bad("dimension", format!("{} is not supported; valid: 2 or 3", s.dimension));
    }
    // the name becomes the default run folder, runs/NAME: it must not climb out of runs/
    let plain = |c: char| c.is_alphanumeric() || "_-. ".contains(c);
    if !s.name.is_empty() && (!s.name.chars().all(plain) || s.name.starts_with('.')) {
        return bad(
            "name",
            format!(
                "`{}` must be a plain file name (letters, digits, `_`, `-`, `.`, spaces; no `/`, `\\` or leading `.`)",
                s.name
            ),
        );
    }
    let d = s.dimension;
    let vec_ok = |v: &[f64]| v.len() == d && v.iter().all(|c| c.is_finite());
    check_pressure_solver(s, path)?;
    if !(s.spacing.is_finite() && s.spacing > 0.0) {
        return bad("spacing", format!("{} must be a positive length in m", s.spacing));
    }
    if let Err(e) = s.kernel.validate() {
        return bad("kernel", e.to_string());
    }
    if !(s.h_over_dx.is_finite() && s.h_over_dx >= 1.0 && s.h_over_dx <= 4.0) {
        return bad(
            "h_over_dx",
            format!(
                "h/dx = {} is outside [1.0, 4.0] (usual for this kernel: {:?})",
                s.h_over_dx,
                s.kernel.h_over_dx_range()
            ),
        );
    }
    if let NeighborKind::AutoWithin { memory_budget_mb } = s.neighbors
        && !(memory_budget_mb.is_finite() && memory_budget_mb >= 0.0)
    {
        return bad("neighbors.memory_budget_mb", format!("{memory_budget_mb} must be a memory size in MB, ≥ 0"));
    }
    if s.reorder_every == Some(0) {
        return bad("reorder_every", "0 steps: give a number of steps ≥ 1 (e.g. Some(100)), or None".into());
    }
    if !s.gravity.is_empty() && !vec_ok(&s.gravity) {
        return bad("gravity", format!("needs {d} finite components, got {:?}", s.gravity));
    }
    let m = &s.material;
    if !(m.rho0 > 0.0 && m.rho0.is_finite()) {
        return bad("material.rho0", format!("{} must be a positive density", m.rho0));
    }
    match speed_of_sound(s) {
        Some(c0) if c0.is_finite() && c0 > 0.0 => {}
        Some(c0) => return bad("material.c0", format!("speed of sound {c0} must be positive")),
        None => return bad("material", "needs `c0` or `expected_max_speed` (then c0 = 10 × U_max)".into()),
    }
    if !(m.gamma >= 1.0 && m.gamma.is_finite()) {
        return bad("material.gamma", format!("{} must be ≥ 1 (7 for water)", m.gamma));
    }
    if !(m.nu >= 0.0 && m.nu.is_finite()) {
        return bad("material.nu", format!("{} must be ≥ 0", m.nu));
    }
    let finite_nonneg = |v: f64| v.is_finite() && v >= 0.0;
    if !finite_nonneg(m.conductivity) {
        return bad("material.conductivity", format!("{} must be ≥ 0 (W m⁻¹ K⁻¹; water 0.6)", m.conductivity));
    }
    if !(m.heat_capacity.is_finite() && m.heat_capacity > 0.0) {
        return bad("material.heat_capacity", format!("{} must be > 0 (J kg⁻¹ K⁻¹; water 4186)", m.heat_capacity));
    }
    if !(m.surface_tension.is_finite() && m.surface_tension >= 0.0) {
        return bad("material.surface_tension", format!("{} must be ≥ 0 (N/m; water–air 0.0728)", m.surface_tension));
    }
    if !m.temperature.is_finite() {
        return bad("material.temperature", format!("{} must be a finite temperature", m.temperature));
    }
    for (i, f) in s.fluid.iter().enumerate() {
        let (temperature, conductivity, heat_capacity) = f.thermal();
        if temperature.is_some_and(|t| !t.is_finite()) {
            return bad(&format!("fluid[{i}].temperature"), "must be a finite temperature".into());
        }
        if conductivity.is_some_and(|k| !finite_nonneg(k)) {
            return bad(&format!("fluid[{i}].conductivity"), "must be ≥ 0 (W m⁻¹ K⁻¹)".into());
        }
        if heat_capacity.is_some_and(|c| !(c.is_finite() && c > 0.0)) {
            return bad(&format!("fluid[{i}].heat_capacity"), "must be > 0 (J kg⁻¹ K⁻¹)".into());
        }
    }
    if s.fluid.is_empty() {
        return bad("fluid", "no fluid block: a scene needs at least one".into());
    }
    for (i, f) in s.fluid.iter().enumerate() {
        let (lo, hi, velocity, flow, shape) = match f {
            FluidSpec::Block { lo, hi, velocity, flow, shape, .. } => (lo, hi, velocity, flow, shape),
            FluidSpec::Points { file, velocity, .. } => {
                if let Err((field, e)) = point_file_ok(file, velocity, d) {
                    return bad(&format!("fluid[{i}].{field}"), e);
                }
                continue;
            }
        };
        if let Some(Err(e)) = shape.as_ref().map(|sh| sh.check(d)) {
            return bad(&format!("fluid[{i}].shape"), e);
        }
        if let Some(FlowProfile::TaylorGreen { u_max }) = flow {
            if d != 2 {
                return bad(&format!("fluid[{i}].flow"), "TaylorGreen is a 2D flow; use dimension: 2".into());
            }
            if !(u_max.is_finite() && *u_max > 0.0) {
                return bad(&format!("fluid[{i}].flow"), format!("TaylorGreen u_max {u_max} must be a positive speed"));
            }
            if vec_ok(lo) && vec_ok(hi) && ((hi[0] - lo[0]) - (hi[1] - lo[1])).abs() > 1e-9 * (hi[0] - lo[0]).abs() {
                return bad(&format!("fluid[{i}]"), format!("TaylorGreen needs a square block, got {lo:?}..{hi:?}"));
            }
        }
        if !vec_ok(lo) || !vec_ok(hi) || (0..d).any(|k| hi[k] - lo[k] < s.spacing) {
            return bad(
                &format!("fluid[{i}]"),
                format!("block lo {lo:?}, hi {hi:?} must have {d} components and be at least one spacing wide"),
            );
        }
        if !velocity.is_empty() && !vec_ok(velocity) {
            return bad(&format!("fluid[{i}].velocity"), format!("needs {d} components"));
        }
        if let Some(dom) = &s.domain
            && dom.lo.len() == d
            && dom.hi.len() == d
            && (0..d).any(|k| lo[k] < dom.lo[k] || hi[k] > dom.hi[k])
        {
            return bad(
                &format!("fluid[{i}]"),
                format!("block [{lo:?}, {hi:?}] lies outside the domain [{:?}, {:?}]", dom.lo, dom.hi),
            );
        }
    }
    let support = s.kernel.kappa() * s.h_over_dx * s.spacing;
    for (i, w) in s.walls.iter().enumerate() {
        let (lo, hi, velocity) = match w {
            WallSpec::Tank { lo, hi, velocity, layers, .. } => {
                if (*layers as f64) * s.spacing < support * (1.0 - 1e-9) {
                    let need = (support / s.spacing).ceil();
                    return bad(
                        &format!("walls[{i}].layers"),
                        format!(
                            "{layers} layers cover {:.4e} m, less than the kernel support {support:.4e} m; use at least {need}",
                            *layers as f64 * s.spacing
                        ),
                    );
                }
                (lo, hi, velocity)
            }
            WallSpec::Box { lo, hi, velocity, shape, .. } => {
                if let Some(Err(e)) = shape.as_ref().map(|sh| sh.check(d)) {
                    return bad(&format!("walls[{i}].shape"), e);
                }
                (lo, hi, velocity)
            }
            WallSpec::Points { file, velocity, .. } => {
                if let Err((field, e)) = point_file_ok(file, velocity, d) {
                    return bad(&format!("walls[{i}].{field}"), e);
                }
                continue;
            }
        };
        if !vec_ok(lo) || !vec_ok(hi) || (0..d).any(|k| hi[k] <= lo[k]) {
            return bad(&format!("walls[{i}]"), format!("lo {lo:?}, hi {hi:?} must have {d} components with lo < hi"));
        }
        if !velocity.is_empty() && !vec_ok(velocity) {
            return bad(&format!("walls[{i}].velocity"), format!("needs {d} components"));
        }
    }
    if let Some(dom) = &s.domain {
        if !vec_ok(&dom.lo) || !vec_ok(&dom.hi) || (0..d).any(|k| dom.hi[k] <= dom.lo[k]) {
            return bad("domain", format!("lo {:?}, hi {:?} must have {d} components with lo < hi", dom.lo, dom.hi));
        }
        if !dom.periodic.is_empty() && dom.periodic.len() != d {
            return bad("domain.periodic", format!("needs {d} entries"));
        }
        for (k, _) in dom.periodic.iter().enumerate().filter(|(_, p)| **p) {
            let cells = (dom.hi[k] - dom.lo[k]) / s.spacing;
            if (cells - cells.round()).abs() > 1e-6 * cells.max(1.0) {
                return bad(
                    "domain",
                    format!(
                        "periodic axis {k}: the period {} m is not a whole number of spacings ({cells:.4} × {}); \
                         use a period of {} or {} spacings so the lattice closes across the seam",
                        dom.hi[k] - dom.lo[k],
                        s.spacing,
                        cells.floor(),
                        cells.ceil()
                    ),
                );
            }
        }
    }
    if s.physics.is_empty() {
        return bad("physics", "no plugin: name at least a density, an equation of state and a pressure force".into());
    }
    for (i, spec) in s.physics.iter().enumerate() {
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        match spec {
            PluginSpec::ArtificialViscosity { alpha, beta } if !(nonneg(*alpha) && nonneg(*beta)) => {
                return bad(&format!("physics[{i}]"), format!("alpha {alpha}, beta {beta} must be ≥ 0 (α ≈ 0.01–0.1)"));
            }
            PluginSpec::Continuity { diffusion } if !nonneg(diffusion.delta()) => {
                let delta = diffusion.delta();
                return bad(&format!("physics[{i}].diffusion"), format!("delta {delta} must be ≥ 0 (0.1 is usual)"));
            }
            PluginSpec::Buoyancy { beta, t0 } if !(beta.is_finite() && t0.is_finite()) => {
                return bad(&format!("physics[{i}]"), format!("Buoyancy needs finite beta and t0, got {beta}, {t0}"));
            }
            PluginSpec::SurfaceTension { model: SurfaceTensionModel::Akinci { adhesion } } if !nonneg(*adhesion) => {
                return bad(
                    &format!("physics[{i}].model.adhesion"),
                    format!(
                        "{adhesion} must be ≥ 0 (work of adhesion in units of 2σ: 0 no wetting, 0.5 → 90°, 1 full wetting)"
                    ),
                );
            }
            PluginSpec::LaminarViscosity { .. } if m.nu <= 0.0 => {
                return bad(
                    &format!("physics[{i}]"),
                    "LaminarViscosity needs the kinematic viscosity `material.nu` > 0 (m²/s; water 1e-6)".into(),
                );
            }
            PluginSpec::Shifting { coefficient, max_shift }
                if !(coefficient.is_finite() && *coefficient > 0.0 && *max_shift > 0.0 && *max_shift <= 1.0) =>
            {
                return bad(
                    &format!("physics[{i}]"),
                    format!(
                        "Shifting needs coefficient > 0 (4 is usual) and 0 < max_shift ≤ 1, got {coefficient}, {max_shift}"
                    ),
                );
            }
            PluginSpec::TransportVelocity { background_pressure: Some(pb) } if !(pb.is_finite() && *pb > 0.0) => {
                return bad(
                    &format!("physics[{i}].background_pressure"),
                    format!(
                        "{pb} must be a positive pressure in Pa (Adami et al. use ρ0 c0²; the default is 10 ρ0 c0²)"
                    ),
                );
            }
            PluginSpec::Damping { tau, until } if !(tau.is_finite() && *tau > 0.0 && nonneg(*until)) => {
                return bad(
                    &format!("physics[{i}]"),
                    format!("Damping needs tau > 0 and until ≥ 0 (s), got {tau}, {until}"),
                );
            }
            _ => {}
        }
    }
    if !(s.end_time.is_finite() && s.end_time > 0.0) {
        return bad("end_time", format!("{} must be a positive time in s", s.end_time));
    }
    if !(s.output.interval.is_finite() && s.output.interval > 0.0) {
        return bad("output.interval", format!("{} must be a positive time in s", s.output.interval));
    }
    if !(s.output.probe_interval.is_finite() && s.output.probe_interval > 0.0) {
        return bad("output.probe_interval", format!("{} must be a positive time in s", s.output.probe_interval));
    }
    check_size(s, path)?;
    let g = &s.guards;
    let (lo, hi) = g.density_ratio;
    if !((0.0..1.0).contains(&lo) && hi.is_finite() && hi > 1.0) {
        return bad("guards.density_ratio", format!("({lo}, {hi}) must satisfy 0 <= min < 1 < max"));
    }
    if g.min_dt.is_some_and(|t| !(t.is_finite() && t >= 0.0)) {
        return bad("guards.min_dt", format!("{:?} must be a time >= 0 in s", g.min_dt));
    }
    if !(g.max_cfl.is_finite() && g.max_cfl > 0.0) {
        return bad("guards.max_cfl", format!("{} must be a positive number (1 is the classical limit)", g.max_cfl));
    }
    if g.max_speed.is_some_and(|u| u.is_nan() || u <= 0.0) {
        return bad("guards.max_speed", format!("{:?} must be a positive speed in m/s", g.max_speed));
    }
    crate::probes::check_probes(&s.probes, d, path)?;
    match s.time_step {
        sph_physics::TimeStepControl::Fixed(dt) if !(dt.is_finite() && dt > 0.0) => {
            return bad("time_step", format!("fixed step {dt} must be positive"));
        }
        sph_physics::TimeStepControl::Adaptive { cfl, force, viscous }
            if ![cfl, force, viscous].iter().all(|c| c.is_finite() && *c > 0.0 && *c <= 1.0) =>
        {
            return bad(
                "time_step",
                format!("coefficients cfl {cfl}, force {force}, viscous {viscous} must lie in (0, 1]"),
            );
        }
        _ => {}
    }
    Ok(())
}

fn vec_of<V: SphVector>(c: &[f64]) -> V {
    V::from_fn(|i| V::Real::of(c.get(i).copied().unwrap_or(0.0)))
}

/// The lattice points `lo + (i + ½) dx` for `i` in `from[k]..to[k]` on each axis.
fn lattice(lo: &[f64], dx: f64, from: &[i64], to: &[i64], mut f: impl FnMut(Vec<f64>, &[i64])) {
    let d = lo.len();
    let mut idx: Vec<i64> = from.to_vec();
    if (0..d).any(|k| from[k] >= to[k]) {
        return;
    }
    loop {
        let x: Vec<f64> = (0..d).map(|k| lo[k] + (idx[k] as f64 + 0.5) * dx).collect();
        f(x, &idx);
        let mut k = 0;
        loop {
            idx[k] += 1;
            if idx[k] < to[k] {
                break;
            }
            idx[k] = from[k];
            k += 1;
            if k == d {
                return;
            }
        }
    }
}

/// The material of a checked scene.
pub fn material_of(scene: &Scene) -> Material {
    let m = &scene.material;
    Material {
        rho0: m.rho0,
        c0: speed_of_sound(scene).expect("checked"),
        gamma: m.gamma,
        background_pressure: m.background_pressure,
        eos: m.eos,
        nu: m.nu,
    }
}

/// An implicit pressure solver's settings, and a physics list without the plugins it
/// replaces.
fn check_pressure_solver(s: &Scene, path: &str) -> Result<(), SceneError> {
    let bad =
        |field: &str, message: String| Err(SceneError::Invalid { path: path.into(), field: field.into(), message });
    let (tol, max_dt, chebyshev, omega, name) = match s.pressure_solver {
        PressureSolverSpec::Wcsph => return Ok(()),
        PressureSolverSpec::Dfsph { tolerances, max_dt, chebyshev, omega, .. } => {
            (tolerances, max_dt, chebyshev, omega, "Dfsph")
        }
        PressureSolverSpec::Iisph { tolerances, max_dt, chebyshev, omega, .. } => {
            (tolerances, max_dt, chebyshev, omega, "Iisph")
        }
    };
    let f = "pressure_solver";
    if !(max_dt.is_finite() && max_dt > 0.0) {
        return bad(&format!("{f}.max_dt"), format!("{max_dt} must be a positive time step in s (0.005 is usual)"));
    }
    // the two options that take a factor in (0, 1) or None; `what` completes "must be"
    let unit_factors = [
        (
            "chebyshev",
            chebyshev,
            "a spectral radius in (0, 1) (Some(0.95) cut the iterations 3× on the 3D dam break), or None",
        ),
        (
            "omega",
            omega,
            "a relaxation factor in (0, 1), or None for min(0.5, 1.5/λ_max); Jacobi diverges for ω λ_max ≥ 2 (λ_max is 2.8 for the cubic spline at h/dx 1.0 in 3D, 4.2 for Wendland C2 at 1.3), so keep ω below 2/λ_max",
        ),
    ];
    for (key, value, what) in unit_factors {
        if let Some(x) = value
            && !(x.is_finite() && x > 0.0 && x < 1.0)
        {
            return bad(&format!("{f}.{key}"), format!("Some({x:?}) must be {what}"));
        }
    }
    for (k, e) in [("max_density_error", tol.max_density_error), ("max_divergence_error", tol.max_divergence_error)] {
        if !(e.is_finite() && e > 0.0 && e < 0.1) {
            return bad(&format!("{f}.tolerances.{k}"), format!("{e} must be in (0, 0.1) (1e-4 = 0.01% is usual)"));
        }
    }
    if tol.max_iterations == 0 || tol.min_iterations > tol.max_iterations {
        return bad(
            &format!("{f}.tolerances"),
            format!(
                "min_iterations {} and max_iterations {} must satisfy 1 ≤ max and min ≤ max",
                tol.min_iterations, tol.max_iterations
            ),
        );
    }
    if matches!(s.time_step, sph_physics::TimeStepControl::Fixed(_)) {
        return bad("time_step", format!("{name} chooses its step from the flow speed: use Adaptive(cfl: 0.4, ..)"));
    }
    for (i, f) in s.fluid.iter().enumerate() {
        if let FluidSpec::Block { hydrostatic: true, mass: ParticleMass::Lattice, .. } = f {
            return bad(
                &format!("fluid[{i}].mass"),
                format!(
                    "Lattice masses (ρ dx^d) read as a 0.5% compression to {name}'s summation density; it holds \
                     the density at ρ0 and needs mass: Rest"
                ),
            );
        }
    }
    for (i, p) in s.physics.iter().enumerate() {
        if p.is_weakly_compressible_pressure() {
            return bad(
                &format!("physics[{i}]"),
                format!(
                    "{p:?} is the weakly-compressible pressure's; with pressure_solver: {name} the solver computes \
                     density and pressure and the walls' pressure itself: remove it"
                ),
            );
        }
    }
    Ok(())
}

/// Generates the particles of a checked scene: fluid blocks (hydrostatic density if asked,
/// with the weakly-compressible pressure; ρ0 with an implicit solver),
/// then wall particles, all of mass `ρ0 dx^d`.
pub fn particles_of<V: SphVector>(scene: &Scene) -> Particles<V> {
    let dx = scene.spacing;
    let d = scene.dimension;
    let mat = material_of(scene);
    let mass = V::Real::of(mat.rho0 * dx.powi(d as i32));
    let g: Vec<f64> = if scene.gravity.is_empty() { vec![0.0; d] } else { scene.gravity.clone() };
    let g_mag = g.iter().map(|c| c * c).sum::<f64>().sqrt();
    let up_axis = (0..d).max_by(|&a, &b| g[a].abs().total_cmp(&g[b].abs())).unwrap_or(d - 1);
    let periodic: &[bool] = scene.domain.as_ref().map_or(&[], |dom| &dom.periodic);
    let mut p = Particles::new();
    // (T, k, c_p) per particle, stored only when the scene has heat physics
    let ms = &scene.material;
    let mut thermal: Vec<(f64, f64, f64)> = Vec::new();
    let mut colours: Vec<f64> = Vec::new();
    let implicit = scene.pressure_solver.is_implicit();
    for f in &scene.fluid {
        if let FluidSpec::Points { file, velocity, temperature, conductivity, heat_capacity, colour } = f {
            let props = (
                temperature.unwrap_or(ms.temperature),
                conductivity.unwrap_or(ms.conductivity),
                heat_capacity.unwrap_or(ms.heat_capacity),
            );
            let v = vec_of::<V>(velocity);
            // checked by check_scene
            for x in crate::points::read_points(file, d).unwrap_or_default() {
                p.add_fluid(ParticleInit { x: vec_of(&x), v, m: mass, rho: V::Real::of(mat.rho0) });
                thermal.push(props);
                colours.push(*colour);
            }
            continue;
        }
        let FluidSpec::Block {
            lo,
            hi,
            velocity,
            hydrostatic,
            mass: mass_rule,
            flow,
            temperature,
            conductivity,
            heat_capacity,
            colour,
            shape,
        } = f
        else {
            continue; // point files were added above
        };
        let props = (
            temperature.unwrap_or(ms.temperature),
            conductivity.unwrap_or(ms.conductivity),
            heat_capacity.unwrap_or(ms.heat_capacity),
        );
        let n: Vec<i64> = (0..d).map(|k| ((hi[k] - lo[k]) / dx).round() as i64).collect();
        let v_uniform = vec_of::<V>(velocity);
        // the free surface is the block's face against gravity
        let top = if g[up_axis] <= 0.0 { hi[up_axis] } else { lo[up_axis] };
        lattice(lo, dx, &vec![0; d], &n, |x, _| {
            if shape.as_ref().is_some_and(|s| !s.contains(&x)) {
                return;
            }
            let depth = (top - x[up_axis]).abs();
            // an implicit solver's fluid is incompressible: it starts at ρ0 (its `Hybrid` density
            // carries the start over, docs/theory.md)
            let compressed = *hydrostatic && g_mag > 0.0 && !implicit;
            let mut rho = if compressed { mat.hydrostatic_density(g_mag, depth) } else { mat.rho0 };
            let mut v = v_uniform;
            if let Some(FlowProfile::TaylorGreen { u_max }) = flow {
                let tau = 2.0 * std::f64::consts::PI / (hi[0] - lo[0]);
                let (sx, cx) = (tau * (x[0] - lo[0])).sin_cos();
                let (sy, cy) = (tau * (x[1] - lo[1])).sin_cos();
                v += vec_of::<V>(&[-u_max * cx * sy, u_max * sx * cy]);
                // cos 2θ = 2cos²θ − 1
                let p = -0.25 * mat.rho0 * u_max * u_max * ((2.0 * cx * cx - 1.0) + (2.0 * cy * cy - 1.0));
                if !implicit {
                    rho = mat.density(p + mat.background_pressure);
                }
            }
            let m = match mass_rule {
                ParticleMass::Rest => mass,
                ParticleMass::Lattice => V::Real::of(rho * dx.powi(d as i32)),
            };
            p.add_fluid(ParticleInit { x: vec_of(&x), v, m, rho: V::Real::of(rho) });
            thermal.push(props);
            colours.push(*colour);
        });
    }
    // a fixed-temperature wall conducts with the material's k; an adiabatic one has k = 0
    let wall_props = |t: &Option<f64>| match t {
        Some(t) => (*t, ms.conductivity, ms.heat_capacity),
        None => (ms.temperature, 0.0, ms.heat_capacity),
    };
    for w in &scene.walls {
        match w {
            WallSpec::Tank { lo, hi, layers, open_top, velocity, temperature } => {
                let v = vec_of::<V>(velocity);
                let props = wall_props(temperature);
                let l = *layers as i64;
                let n: Vec<i64> = (0..d).map(|k| ((hi[k] - lo[k]) / dx).round() as i64).collect();
                let from = vec![-l; d];
                let mut from = from;
                let mut to: Vec<i64> = n.iter().map(|&n| n + l).collect();
                if *open_top {
                    to[up_axis] = n[up_axis];
                }
                // no wall across a periodic axis
                for k in (0..d).filter(|&k| periodic.get(k).copied().unwrap_or(false)) {
                    from[k] = 0;
                    to[k] = n[k];
                }
                lattice(lo, dx, &from, &to, |x, idx| {
                    let inside = (0..d).all(|k| idx[k] >= 0 && idx[k] < n[k]);
                    if !inside {
                        p.add_boundary(ParticleInit { x: vec_of(&x), v, m: mass, rho: V::Real::of(mat.rho0) });
                        thermal.push(props);
                    }
                });
            }
            WallSpec::Points { file, velocity, temperature } => {
                let v = vec_of::<V>(velocity);
                let props = wall_props(temperature);
                for x in crate::points::read_points(file, d).unwrap_or_default() {
                    p.add_boundary(ParticleInit { x: vec_of(&x), v, m: mass, rho: V::Real::of(mat.rho0) });
                    thermal.push(props);
                }
            }
            WallSpec::Box { lo, hi, velocity, temperature, shape } => {
                let v = vec_of::<V>(velocity);
                let props = wall_props(temperature);
                let n: Vec<i64> = (0..d).map(|k| ((hi[k] - lo[k]) / dx).round().max(1.0) as i64).collect();
                lattice(lo, dx, &vec![0; d], &n, |x, _| {
                    if shape.as_ref().is_some_and(|s| !s.contains(&x)) {
                        return;
                    }
                    p.add_boundary(ParticleInit { x: vec_of(&x), v, m: mass, rho: V::Real::of(mat.rho0) });
                    thermal.push(props);
                });
            }
        }
    }
    if uses_heat(scene) {
        use sph_core::fields::names::{CONDUCTIVITY, HEAT_CAPACITY, TEMPERATURE};
        register_filled(&mut p, TEMPERATURE, thermal.iter().map(|t| t.0));
        register_filled(&mut p, CONDUCTIVITY, thermal.iter().map(|t| t.1));
        register_filled(&mut p, HEAT_CAPACITY, thermal.iter().map(|t| t.2));
    }
    if scene.physics.iter().any(|p| matches!(p, PluginSpec::SurfaceTension { .. })) {
        register_filled(&mut p, sph_core::fields::names::COLOUR, colours.iter().copied());
    }
    p
}

/// Registers the scalar field `name` with one value per particle, in store order.
fn register_filled<V: SphVector>(p: &mut Particles<V>, name: &str, values: impl Iterator<Item = f64>) {
    let h = p.register_scalar(name, V::Real::zero()).expect("a new scalar field");
    for (dst, v) in p.scalar_mut(h).iter_mut().zip(values) {
        *dst = V::Real::of(v);
    }
}

/// Whether the scene names a plugin that needs the temperature fields.
pub fn uses_heat(scene: &Scene) -> bool {
    scene.physics.iter().any(|p| matches!(p, PluginSpec::HeatConduction | PluginSpec::Buoyancy { .. }))
}

/// The diffusion of the scene's continuity equation if that equation can join the fused
/// pressure-and-viscosity sweep ([`ContinuityWithForces`]): `fuse_forces` is on, the scene
/// has one `Continuity` and one `PressureForce` directly followed by `ArtificialViscosity`,
/// and every other plugin is one that leaves what the continuity equation reads unchanged
/// between the density and force stages (`EquationOfState`, `AdamiWall`, `BodyForce`).
/// That is the shipped dam breaks' pipeline.
pub fn fused_continuity(scene: &Scene) -> Option<DensityDiffusion> {
    if !scene.fuse_forces {
        return None;
    }
    let (mut diffusion, mut forces) = (None, 0);
    for (k, spec) in scene.physics.iter().enumerate() {
        match spec {
            PluginSpec::Continuity { diffusion: d } if diffusion.is_none() => diffusion = Some(*d),
            PluginSpec::PressureForce
                if matches!(scene.physics.get(k + 1), Some(PluginSpec::ArtificialViscosity { .. })) =>
            {
                forces += 1
            }
            PluginSpec::ArtificialViscosity { .. }
                if k > 0 && matches!(scene.physics[k - 1], PluginSpec::PressureForce) => {}
            PluginSpec::EquationOfState | PluginSpec::AdamiWall | PluginSpec::BodyForce => {}
            _ => return None,
        }
    }
    diffusion.filter(|_| forces == 1)
}

/// The pipeline of the scene's plugin list. With `fuse_forces` (the default), a
/// `PressureForce` immediately followed by `ArtificialViscosity` (or `LaminarViscosity`)
/// becomes one fused neighbour sweep, which also evaluates the continuity equation where
/// [`fused_continuity`] allows; otherwise each runs its own sweep.
pub fn pipeline_of<V: SphVector, K: Kernel>(scene: &Scene) -> Pipeline<V, K> {
    let mut pipe = Pipeline::new();
    let mat = material_of(scene);
    let with_continuity = fused_continuity(scene);
    let mut i = 0;
    while i < scene.physics.len() {
        let spec = &scene.physics[i];
        let next = scene.physics.get(i + 1);
        match (spec, next) {
            (PluginSpec::Continuity { .. }, _) if with_continuity.is_some() => {} // in the force sweep
            (PluginSpec::PressureForce, Some(PluginSpec::ArtificialViscosity { alpha, beta }))
                if with_continuity.is_some() =>
            {
                let diffusion = with_continuity.expect("checked");
                pipe.push(Box::new(ContinuityWithForces::new(
                    ContinuityDensity::new(diffusion),
                    (PressureForce, ArtificialViscosity::new(*alpha, *beta)),
                    "continuity_density+pressure_force+artificial_viscosity",
                )));
                i += 2;
                continue;
            }
            (PluginSpec::PressureForce, Some(PluginSpec::ArtificialViscosity { alpha, beta })) if scene.fuse_forces => {
                pipe.push(Box::new(Sweep::new(
                    (PressureForce, ArtificialViscosity::new(*alpha, *beta)),
                    "pressure_force+artificial_viscosity",
                )));
                i += 2;
                continue;
            }
            (PluginSpec::PressureForce, Some(PluginSpec::LaminarViscosity { form })) if scene.fuse_forces => {
                pipe.push(Box::new(Sweep::new(
                    (PressureForce, LaminarViscosity::new(*form)),
                    "pressure_force+laminar_viscosity",
                )));
                i += 2;
                continue;
            }
            (PluginSpec::LaminarViscosity { form }, _) => {
                pipe.push(Box::new(Sweep::new(LaminarViscosity::new(*form), "laminar_viscosity")))
            }
            (PluginSpec::Shifting { coefficient, max_shift }, _) => {
                let u_ref = mat.c0 / 10.0;
                let u_ref = scene.material.expected_max_speed.unwrap_or(u_ref);
                let mut shifting = ParticleShifting::new(u_ref, scene.spacing);
                shifting.coefficient = *coefficient;
                shifting.max_shift = *max_shift;
                pipe.push(Box::new(shifting))
            }
            (PluginSpec::TransportVelocity { background_pressure }, _) => {
                let pb = background_pressure.unwrap_or(10.0 * mat.rho0 * mat.c0 * mat.c0);
                pipe.push(Box::new(TransportVelocity::new(pb)))
            }
            (PluginSpec::SummationDensity, _) => pipe.push(Box::new(SummationDensity)),
            (PluginSpec::Continuity { diffusion }, _) => pipe.push(Box::new(ContinuityDensity::new(*diffusion))),
            (PluginSpec::EquationOfState, _) => pipe.push(Box::new(EquationOfState)),
            (PluginSpec::PressureForce, _) => pipe.push(Box::new(Sweep::new(PressureForce, "pressure_force"))),
            (PluginSpec::ArtificialViscosity { alpha, beta }, _) => {
                pipe.push(Box::new(Sweep::new(ArtificialViscosity::new(*alpha, *beta), "artificial_viscosity")))
            }
            (PluginSpec::BodyForce, _) => pipe.push(Box::new(BodyForce)),
            (PluginSpec::SurfaceTension { model: SurfaceTensionModel::Csf }, _) => {
                pipe.push(Box::new(ContinuumSurfaceForce::new(scene.material.surface_tension)))
            }
            (PluginSpec::SurfaceTension { model: SurfaceTensionModel::Akinci { adhesion } }, _) => {
                pipe.push(Box::new(AkinciSurfaceTension::new(scene.material.surface_tension, *adhesion)))
            }
            (PluginSpec::HeatConduction, _) => pipe.push(Box::new(HeatConduction::new())),
            (PluginSpec::Buoyancy { beta, t0 }, _) => pipe.push(Box::new(Buoyancy::new(*beta, *t0))),
            (PluginSpec::AdamiWall, _) => pipe.push(Box::new(AdamiWall::new())),
            (PluginSpec::DynamicBoundary, _) => pipe.push(Box::new(DynamicBoundary::new())),
            (PluginSpec::Damping { tau, until }, _) => {
                pipe.push(Box::new(VelocityDamping { tau: *tau, until: *until }))
            }
        }
        i += 1;
    }
    pipe
}

/// Builds the simulation of a checked scene with `extra` plugins appended (downstream
/// plugins, tests).
pub fn build_simulation<V: SphVector, K: Kernel>(
    scene: &Scene,
    kernel: K,
    path: &str,
    extra: Vec<Box<dyn sph_physics::Plugin<V, K>>>,
) -> Result<Simulation<V, K>, SceneError> {
    let setup_err = |source| SceneError::Setup { path: path.into(), source };
    let h = scene.h_over_dx * scene.spacing;
    let smoothing = SmoothingKernel::<V, K>::new(kernel, V::Real::of(h));
    let domain =
        match &scene.domain {
            None => None,
            Some(d) => {
                let mut periodic = [false; 3];
                for (k, &p) in d.periodic.iter().enumerate().take(3) {
                    periodic[k] = p;
                }
                Some(Domain::new(vec_of::<V>(&d.lo), vec_of::<V>(&d.hi), periodic).map_err(|e| {
                    SceneError::Invalid { path: path.into(), field: "domain".into(), message: e.to_string() }
                })?)
            }
        };
    let mut particles = particles_of::<V>(scene);
    if scene.pressure_solver.is_implicit() {
        // an implicit solver holds the summation density at ρ0: masses for which the lattice
        // at rest is exactly ρ0 (SmoothingKernel::lattice_sum)
        let s = V::Real::of(smoothing.lattice_sum(scene.spacing));
        particles.fields_mut().m.iter_mut().for_each(|m| *m /= s);
    }
    let radius = smoothing.support_radius().as_f64();
    let steps = scene.pressure_solver.step_size();
    let (kind, why) = scene.neighbors.resolve(particles.len(), V::DIM, scene.spacing, radius, steps);
    if matches!(scene.neighbors, NeighborKind::Auto | NeighborKind::AutoWithin { .. }) {
        tracing::info!("neighbors: Auto chose the {why}");
    }
    let search = kind.build::<V>(radius, domain).map_err(|e| SceneError::Invalid {
        path: path.into(),
        field: "neighbors".into(),
        message: e.to_string(),
    })?;
    if let (IntegratorKind::Verlet, TimeStepControl::Adaptive { cfl, .. }, false) =
        (scene.integrator, scene.time_step, scene.pressure_solver.is_implicit())
        && cfl > 0.2
    {
        tracing::warn!(
            "{path}: integrator Verlet with time_step cfl {cfl}: it left the density band at cfl 0.25 on \
                 the 3D dam break; cfl 0.2 (DualSPHysics' default) is what it was validated at"
        );
    }
    let mut pipeline = pipeline_of::<V, K>(scene);
    for p in extra {
        pipeline.push(p);
    }
    let setup = SimulationSetup {
        particles,
        search,
        pipeline,
        kernel: smoothing,
        material: material_of(scene),
        gravity: if scene.gravity.is_empty() { V::ZERO } else { vec_of::<V>(&scene.gravity) },
        integrator: scene.integrator,
        time_step: scene.time_step,
    };
    let d = scene.dimension;
    let built = match scene.pressure_solver {
        PressureSolverSpec::Wcsph => Simulation::new(setup),
        PressureSolverSpec::Dfsph { tolerances, max_dt, density, chebyshev, omega } => {
            let mut solver = Dfsph::new(tolerances, d);
            solver.density = density;
            solver.chebyshev = chebyshev;
            solver.omega = omega;
            Simulation::with_pressure_solver(setup, Box::new(solver)).map(|mut s| {
                s.set_max_dt(Some(max_dt));
                s
            })
        }
        PressureSolverSpec::Iisph { tolerances, max_dt, density, chebyshev, omega } => {
            let mut solver = Iisph::<V>::new(tolerances);
            solver.density = density;
            solver.chebyshev = chebyshev;
            solver.omega = omega;
            Simulation::with_pressure_solver(setup, Box::new(solver)).map(|mut s| {
                s.set_max_dt(Some(max_dt));
                s
            })
        }
    };
    built
        .and_then(|mut sim| {
            sim.set_reorder_every(scene.reorder_every);
            sim.set_guards(guards_of(scene, h));
            sim.check_state()?;
            Ok(sim)
        })
        .map_err(setup_err)
}

/// Bytes per particle assumed when checking that a scene fits in memory: the f64 store with
/// a few optional fields and the cell grid (≈ 150 B; docs/performance.md measures 89 B in
/// f32), not the stored list.
const BYTES_PER_PARTICLE: f64 = 150.0;

/// The number of lattice particles the scene's blocks and walls create, at most (shapes cut
/// it down; point files count once read); NaN or ∞ for an infinite extent.
pub fn lattice_particles(s: &Scene) -> f64 {
    let cells = |lo: &[f64], hi: &[f64], pad: f64| -> f64 {
        lo.iter().zip(hi).map(|(a, b)| ((b - a) / s.spacing).round().max(0.0) + 2.0 * pad).product()
    };
    let fluid: f64 = s
        .fluid
        .iter()
        .map(|f| match f {
            FluidSpec::Block { lo, hi, .. } => cells(lo, hi, 0.0),
            FluidSpec::Points { .. } => 0.0,
        })
        .sum();
    let walls: f64 = s
        .walls
        .iter()
        .map(|w| match w {
            WallSpec::Tank { lo, hi, layers, .. } => cells(lo, hi, *layers as f64) - cells(lo, hi, 0.0),
            WallSpec::Box { lo, hi, .. } => cells(lo, hi, 0.0),
            WallSpec::Points { .. } => 0.0,
        })
        .sum();
    fluid + walls
}

/// Refuses a scene whose lattices would not fit: more particles than the neighbour lists'
/// u32 indices address, or more memory than the machine has (a spacing typed 1000× too
/// small must be an error naming the spacing, not an allocation that never returns).
fn check_size(s: &Scene, path: &str) -> Result<(), SceneError> {
    let n = lattice_particles(s);
    let bad = |message: String| Err(SceneError::Invalid { path: path.into(), field: "spacing".into(), message });
    // NaN-safe: an infinite extent makes the tank's shell ∞ − ∞
    if n.is_nan() || n > u32::MAX as f64 {
        return bad(format!(
            "{n:.3e} particles at spacing {} m: more than the {} a run can index",
            s.spacing,
            u32::MAX
        ));
    }
    let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        let kb = m.lines().find(|l| l.starts_with("MemTotal:"))?.split_whitespace().nth(1)?.parse::<f64>().ok()?;
        Some(kb * 1024.0)
    });
    if let Some(total) = total
        && n * BYTES_PER_PARTICLE > total
    {
        return bad(format!(
            "{n:.3e} particles at spacing {} m need about {:.1} GB, more than this machine's {:.1} GB",
            s.spacing,
            n * BYTES_PER_PARTICLE / 1e9,
            total / 1e9
        ));
    }
    Ok(())
}

/// The scene's guards, with their defaults filled in: `min_dt` 10⁻³ of the acoustic step at
/// rest (`cfl h / c0`, none with a fixed step), `max_speed` c0.
pub fn guards_of(scene: &Scene, h: f64) -> sph_physics::Guards {
    let g = &scene.guards;
    let c0 = speed_of_sound(scene).expect("checked");
    let min_dt = g.min_dt.unwrap_or(match scene.time_step {
        sph_physics::TimeStepControl::Adaptive { cfl, .. } => 1e-3 * cfl * h / c0,
        sph_physics::TimeStepControl::Fixed(_) => 0.0,
    });
    sph_physics::Guards {
        density_ratio: [g.density_ratio.0, g.density_ratio.1],
        min_dt,
        max_cfl: g.max_cfl,
        max_speed: g.max_speed.unwrap_or(c0),
    }
}

/// Code to run with the scene's concrete vector and kernel types.
pub trait SceneVisitor {
    /// What the visit returns.
    type Output;
    /// Runs with vector type `V` and kernel `K`.
    fn visit<V: SphVector, K: Kernel>(self, kernel: K) -> Self::Output;
}

/// Dispatches once on the scene's dimension, precision and kernel to monomorphised code.
///
/// The solver is compiled once per dimension × precision × kernel type. Wendland C2, the
/// default and the kernel of every shipped scene but one, is a concrete type (its pair loops
/// specialised), and so is the cubic spline in 3D f32, the combination of the shipped
/// `scenes/dam_break_3d_dfsph.ron`; the other combinations run through the enum
/// [`KernelKind`], whose evaluation matches on the variant. That keeps the solver to 9
/// copies instead of 24 (24 took about three times the release build time of 8,
/// docs/performance.md). Built with the feature `all-kernels`, every kernel is a concrete
/// type: faster pair loops for the other kernels (see `cargo bench -p sph-app --bench
/// kernel_dispatch` and docs/performance.md).
pub fn dispatch<Vis: SceneVisitor>(scene: &Scene, vis: Vis) -> Vis::Output {
    #[cfg(feature = "all-kernels")]
    fn by_kernel<Vis: SceneVisitor, V: SphVector>(kind: KernelKind, vis: Vis) -> Vis::Output {
        struct ByKernel<Vis, V>(Vis, std::marker::PhantomData<V>);
        impl<Vis: SceneVisitor, V: SphVector> sph_kernels::KernelVisitor for ByKernel<Vis, V> {
            type Output = Vis::Output;
            fn visit<K: Kernel>(self, kernel: K) -> Vis::Output {
                self.0.visit::<V, K>(kernel)
            }
        }
        kind.visit(ByKernel::<Vis, V>(vis, std::marker::PhantomData))
    }
    #[cfg(not(feature = "all-kernels"))]
    fn by_kernel<Vis: SceneVisitor, V: SphVector>(kind: KernelKind, vis: Vis) -> Vis::Output {
        match kind {
            KernelKind::WendlandC2 => vis.visit::<V, sph_kernels::WendlandC2>(sph_kernels::WendlandC2),
            _ => vis.visit::<V, KernelKind>(kind),
        }
    }
    match (scene.dimension, scene.precision) {
        #[cfg(not(feature = "all-kernels"))]
        (3, Precision::F32) if matches!(scene.kernel, KernelKind::CubicSpline) => {
            vis.visit::<Vec3, sph_kernels::CubicSpline>(sph_kernels::CubicSpline)
        }
        (2, Precision::F64) => by_kernel::<Vis, DVec2>(scene.kernel, vis),
        (2, Precision::F32) => by_kernel::<Vis, Vec2>(scene.kernel, vis),
        (_, Precision::F64) => by_kernel::<Vis, DVec3>(scene.kernel, vis),
        (_, Precision::F32) => by_kernel::<Vis, Vec3>(scene.kernel, vis),
    }
}
