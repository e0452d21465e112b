//! Validation cases: shipped scenes run against published or analytic references.

use crate::build::{SceneError, check_scene, parse_scene};
use crate::runner::{FinalState, RunOptions, RunResult, run_scene};
use crate::scene::PluginSpec;
use serde::Serialize;
use std::f64::consts::PI;

/// A validation case.
pub struct Case {
    /// Its name (`hydrostatic-2d`, …).
    pub name: &'static str,
    /// The shipped scene (full resolution).
    pub scene: &'static str,
    /// The scene's path in the repository, for messages.
    pub path: &'static str,
    /// Spacing of the quick version.
    pub quick_spacing: f64,
    /// Tolerances (full, quick) of the metric.
    pub tolerance: (f64, f64),
    /// What the metric is.
    pub metric: &'static str,
    /// Times (s) at which the run records the fluid state for the metric.
    pub sample_times: &'static [f64],
    evaluate: fn(&RunResult, a: f64) -> Evaluation,
}

/// The outcome of one case's metric.
#[derive(Clone, Debug, Default)]
pub struct Evaluation {
    /// The metric's value (the error).
    pub error: f64,
    /// Further checks that must hold (name, passed, detail).
    pub checks: Vec<(String, bool, String)>,
    /// Per-point details for the report.
    pub details: Vec<String>,
}

/// One line of `sph validate` output.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Case name.
    pub case: String,
    /// Metric description.
    pub metric: String,
    /// Measured error.
    pub error: f64,
    /// Tolerance applied.
    pub tolerance: f64,
    /// Whether the error and every check pass.
    pub pass: bool,
    /// Fluid particles.
    pub particles: usize,
    /// Wall particles.
    pub wall_particles: usize,
    /// Stepping wall time (s).
    pub wall_s: f64,
    /// Steps.
    pub steps: u64,
    /// Spacing used (m).
    pub spacing: f64,
    /// Quick or full.
    pub quick: bool,
    /// Relative change of total fluid mass over the run.
    pub mass_error: f64,
    /// Fluid particle-steps per second.
    pub particle_steps_per_s: f64,
    /// Extra checks: name → passed (with details).
    pub checks: Vec<(String, bool, String)>,
    /// Per-point details.
    pub details: Vec<String>,
    /// Wall time per phase (neighbours, integration, each plugin), s.
    pub phases: Vec<(String, f64)>,
}

/// Hydrostatic tank: relative L2 error of p(z) against ρ0 g (H − z) at the end, no particle
/// outside the tank, max speed against √(gH).
fn hydrostatic(r: &RunResult, _a: f64) -> Evaluation {
    let (rho0, g, h_col, width) = (1000.0, 9.81, 1.0, 1.0);
    let (mut num, mut den) = (0.0, 0.0);
    for (x, p) in r.final_state.x.iter().zip(&r.final_state.p) {
        let exact = rho0 * g * (h_col - x[1]);
        num += (p - exact) * (p - exact);
        den += exact * exact;
    }
    let outside = r.final_state.x.iter().filter(|x| x[0] < 0.0 || x[0] > width || x[1] < 0.0).count();
    let vmax = r.gauges.last().map_or(0.0, |g| g.max_speed);
    let vref = (g * h_col).sqrt();
    Evaluation {
        error: (num / den).sqrt(),
        checks: vec![
            ("no particle through a wall".into(), outside == 0, format!("{outside} fluid particles outside the tank")),
            (
                "max speed ≤ 1% of √(gH)".into(),
                vmax <= 0.01 * vref,
                format!("max |v| = {vmax:.3e} m/s, √(gH) = {vref:.3} m/s"),
            ),
        ],
        details: vec![],
    }
}

/// Martin & Moyce 1952 (Table 2/6, Ocellaris transcription): Z = x_front/a against
/// T = t √(2g/a); the error is the largest |Z_sim − Z_exp| / Z_exp over the tabulated points.
fn dam_break(r: &RunResult, a: f64) -> Evaluation {
    let table = include_str!("../data/dam_break_martin_moyce_1952_surge_table.csv");
    let scale = (2.0 * 9.81 / a).sqrt();
    let mut worst: f64 = 0.0;
    let mut details = Vec::new();
    for line in table.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let cols: Vec<&str> = line.split(',').collect();
        let (Ok(z), Ok(t_nd)) = (cols[0].trim().parse::<f64>(), cols.get(1).unwrap_or(&"").trim().parse::<f64>())
        else {
            continue;
        };
        let t = t_nd / scale;
        if t > r.sim_time + 1e-9 {
            continue;
        }
        // front at t, linear between the recorded steps
        let k = r.gauges.partition_point(|g| g.time < t).max(1).min(r.gauges.len() - 1);
        let (g0, g1) = (r.gauges[k - 1], r.gauges[k]);
        let w = if g1.time > g0.time { (t - g0.time) / (g1.time - g0.time) } else { 1.0 };
        let z_sim = (g0.front_x + w * (g1.front_x - g0.front_x)) / a;
        let dev = (z_sim - z) / z;
        worst = worst.max(dev.abs());
        details.push(format!("T = {t_nd:.2}: Z_exp = {z:.2}, Z_sim = {z_sim:.3}, deviation {:+.1}%", 100.0 * dev));
    }
    Evaluation { error: worst, checks: vec![], details }
}

/// Start-up plane Poiseuille flow between plates at y = 0 and y = L driven by a body force
/// `F` (Morris, Fox & Zhu 1997, §5): the series solution
///
/// `u(y,t) = F y (L − y)/(2ν) − Σ_n 4 F L²/(ν π³ (2n+1)³) sin((2n+1)π y/L) e^(−(2n+1)²π²νt/L²)`,
///
/// summed to 1000 terms (the reference table's own truncation); `t = ∞` gives the steady
/// parabola.
pub fn poiseuille_u(y: f64, t: f64, l: f64, nu: f64, f: f64) -> f64 {
    let mut u = f / (2.0 * nu) * y * (l - y);
    if t.is_finite() {
        for n in 0..1000 {
            let k = (2 * n + 1) as f64;
            let decay = (-k * k * PI * PI * nu * t / (l * l)).exp();
            if decay < 1e-300 {
                break;
            }
            u -= 4.0 * f * l * l / (nu * PI.powi(3) * k.powi(3)) * (k * PI * y / l).sin() * decay;
        }
    }
    u
}

/// Relative L2 error `√(Σ_a (u_a − u(y_a))² / Σ_a u(y_a)²)` of the fluid's x-velocity.
fn profile_error(s: &FinalState, exact: impl Fn(f64) -> f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (x, v) in s.x.iter().zip(&s.v) {
        let u = exact(x[1]);
        num += (v[0] - u) * (v[0] - u);
        den += u * u;
    }
    (num / den).sqrt()
}

const POISEUILLE: (f64, f64, f64) = (1e-3, 1e-6, 2e-4); // L, ν, F of the shipped scene
const POISEUILLE_TIMES: [f64; 4] = [0.0225, 0.045, 0.1125, 0.225];

/// Poiseuille: the steady profile at t_end (the slowest mode has decayed to e^(−π²νt/L²)),
/// and the transient profiles at 0.0225, 0.045, 0.1125 and 0.225 s against the series.
fn poiseuille(r: &RunResult, _a: f64) -> Evaluation {
    let (l, nu, f) = POISEUILLE;
    let steady = profile_error(&r.final_state, |y| poiseuille_u(y, f64::INFINITY, l, nu, f));
    let transient_tol = 0.05;
    let mut checks = Vec::new();
    let mut details = vec![format!(
        "t = {:.4} s (steady; slowest mode e^(−π²νt/L²) = {:.1e}): L2 error {:.3}%",
        r.sim_time,
        (-PI * PI * nu * r.sim_time / (l * l)).exp(),
        100.0 * steady
    )];
    for &t in &POISEUILLE_TIMES {
        let Some((ts, state)) = r.samples.iter().find(|(ts, _)| (ts - t).abs() < 1e-9) else {
            checks.push((format!("profile at t = {t} s"), false, "not reached".into()));
            continue;
        };
        let e = profile_error(state, |y| poiseuille_u(y, *ts, l, nu, f));
        details.push(format!("t = {t} s: L2 error {:.3}%", 100.0 * e));
        checks.push((
            format!("L2 error at t = {t} s ≤ {:.0}%", 100.0 * transient_tol),
            e <= transient_tol,
            format!("{:.3}%", 100.0 * e),
        ));
    }
    let u_max = r.final_state.v.iter().map(|v| v[0]).fold(f64::NEG_INFINITY, f64::max);
    details.push(format!("u_max = {u_max:.4e} m/s (exact {:.4e})", f * l * l / (8.0 * nu)));
    Evaluation { error: steady, checks, details }
}

/// Nearest-neighbour distances over a periodic box of side `period`: (min, coefficient of
/// variation) of `d_nn/dx`. Uniform lattice: (1, 0); clumping shows as a small minimum.
pub fn nn_uniformity(x: &[[f64; 3]], period: [f64; 2], dx: f64) -> (f64, f64) {
    let n = x.len();
    let cells = [(period[0] / dx).floor().max(1.0) as usize, (period[1] / dx).floor().max(1.0) as usize];
    let cell_of = |p: &[f64; 3]| {
        let c = |k: usize| ((p[k].rem_euclid(period[k]) / period[k] * cells[k] as f64) as usize).min(cells[k] - 1);
        (c(0), c(1))
    };
    let mut bins = vec![Vec::new(); cells[0] * cells[1]];
    for (i, p) in x.iter().enumerate() {
        let (cx, cy) = cell_of(p);
        bins[cx + cells[0] * cy].push(i);
    }
    let mut d_nn = vec![f64::INFINITY; n];
    for (i, p) in x.iter().enumerate() {
        let (cx, cy) = cell_of(p);
        for oy in -2i64..=2 {
            for ox in -2i64..=2 {
                let bx = (cx as i64 + ox).rem_euclid(cells[0] as i64) as usize;
                let by = (cy as i64 + oy).rem_euclid(cells[1] as i64) as usize;
                for &j in &bins[bx + cells[0] * by] {
                    if j != i {
                        let mut d2 = 0.0;
                        for k in 0..2 {
                            let mut d = p[k] - x[j][k];
                            d -= period[k] * (d / period[k]).round();
                            d2 += d * d;
                        }
                        d_nn[i] = d_nn[i].min(d2.sqrt());
                    }
                }
            }
        }
    }
    let mean = d_nn.iter().sum::<f64>() / n as f64;
    let var = d_nn.iter().map(|d| (d - mean) * (d - mean)).sum::<f64>() / n as f64;
    (d_nn.iter().cloned().fold(f64::INFINITY, f64::min) / dx, var.sqrt() / mean)
}

/// Taylor–Green at Re = 100 (U = 1, L = 1, ν = 0.01): relative error of max|u| against
/// `exp(−8π² t/Re)` at t_end (PySPH's measure); also the kinetic-energy ratio against
/// `exp(−16π² t/Re)`, the L1 velocity error (PySPH's `l1`), and particle uniformity.
fn taylor_green(r: &RunResult, _a: f64) -> Evaluation {
    let re = 100.0;
    let b = -8.0 * PI * PI / re;
    let t = r.sim_time;
    let s = &r.final_state;
    let vmag = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1]).sqrt();
    let umax = s.v.iter().map(vmag).fold(0.0, f64::max);
    let umax_exact = (b * t).exp();
    let err = (umax - umax_exact).abs() / umax_exact;
    let ke: f64 = s.v.iter().map(|v| v[0] * v[0] + v[1] * v[1]).sum();
    let exact = |x: &[f64; 3], t: f64| {
        let f = (b * t).exp();
        let (sx, cx) = (2.0 * PI * x[0]).sin_cos();
        let (sy, cy) = (2.0 * PI * x[1]).sin_cos();
        [-f * cx * sy, f * sx * cy]
    };
    let ke_exact: f64 = s.x.iter().map(|x| exact(x, t)).map(|u| u[0] * u[0] + u[1] * u[1]).sum();
    let ke_err = (ke / ke_exact - 1.0).abs();
    let (mut l1, mut l1e) = (0.0, 0.0);
    for (x, v) in s.x.iter().zip(&s.v) {
        let u = exact(x, t);
        l1 += (vmag(v) - (u[0] * u[0] + u[1] * u[1]).sqrt()).abs();
        l1e += (u[0] * u[0] + u[1] * u[1]).sqrt();
    }
    let n = s.x.len() as f64;
    let dx = 1.0 / n.sqrt();
    let (min_nn, cv) = nn_uniformity(&s.x, [1.0, 1.0], dx);
    let mut details = vec![
        format!(
            "t = {t:.4}: max|u| = {umax:.5}, exact {umax_exact:.5}, error {:+.2}%",
            100.0 * (umax / umax_exact - 1.0)
        ),
        format!("KE/KE_exact − 1 = {:+.2}%; L1 |u| error {:.2}%", 100.0 * (ke / ke_exact - 1.0), 100.0 * l1 / l1e),
        format!("uniformity: min d_nn = {min_nn:.3} dx, CV(d_nn) = {cv:.4}"),
    ];
    for tk in [0.25, 0.5, 0.75] {
        if let Some(g) = r.gauges.iter().find(|g| g.time >= tk) {
            let ex = (b * g.time).exp();
            details.push(format!("t = {:.3}: max|u| error {:+.2}%", g.time, 100.0 * (g.max_speed / ex - 1.0)));
        }
    }
    Evaluation {
        error: err,
        checks: vec![
            ("kinetic energy within 5% of exp(−16π²t/Re)".into(), ke_err <= 0.05, format!("{:.2}%", 100.0 * ke_err)),
            ("no clumping: min d_nn ≥ 0.5 dx".into(), min_nn >= 0.5, format!("{min_nn:.3} dx, CV {cv:.4}")),
        ],
        details,
    }
}

/// Every validation case.
pub fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "hydrostatic-2d",
            scene: include_str!("../../scenes/hydrostatic_2d.ron"),
            path: "scenes/hydrostatic_2d.ron",
            quick_spacing: 0.05,
            tolerance: (0.02, 0.03),
            metric: "relative L2 error of p(z) vs ρ0 g (H − z) at t_end",
            sample_times: &[],
            evaluate: hydrostatic,
        },
        Case {
            name: "dam-break-2d",
            scene: include_str!("../../scenes/dam_break_2d.ron"),
            path: "scenes/dam_break_2d.ron",
            quick_spacing: 0.05,
            tolerance: (0.10, 0.15),
            metric: "max relative deviation of the surge front from Martin & Moyce 1952",
            sample_times: &[],
            evaluate: dam_break,
        },
        Case {
            name: "poiseuille-2d",
            scene: include_str!("../../scenes/poiseuille_2d.ron"),
            path: "scenes/poiseuille_2d.ron",
            quick_spacing: 5e-5,
            tolerance: (0.02, 0.03),
            metric: "relative L2 error of u(y) vs the steady Morris 1997 profile (transients ≤ 5% as checks)",
            sample_times: &POISEUILLE_TIMES,
            evaluate: poiseuille,
        },
        Case {
            name: "taylor-green-2d",
            scene: include_str!("../../scenes/taylor_green_2d.ron"),
            path: "scenes/taylor_green_2d.ron",
            quick_spacing: 0.04,
            tolerance: (0.05, 0.08),
            metric: "relative error of max|u| vs exp(−8π²t/Re) at t = 1 (Re = 100)",
            sample_times: &[],
            evaluate: taylor_green,
        },
    ]
}

/// The advection correction a case runs with, replacing the scene's own (`--shifting`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ShiftingChoice {
    /// Advection with v alone.
    None,
    /// δ⁺-SPH particle shifting (Sun et al. 2017).
    DeltaPlus,
    /// The transport-velocity formulation (Adami, Hu & Adams 2013).
    TransportVelocity,
}

/// What to change in a case's shipped scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CaseOptions {
    /// Runs this scene file instead of the shipped one (a variant of it).
    pub scene: Option<std::path::PathBuf>,
    /// Quick (coarse) version.
    pub quick: bool,
    /// Spacing override (m).
    pub spacing: Option<f64>,
    /// h/dx override.
    pub h_over_dx: Option<f64>,
    /// Kernel override.
    pub kernel: Option<sph_kernels::KernelKind>,
    /// Advection-correction override.
    pub shifting: Option<ShiftingChoice>,
}

/// Replaces the scene's shifting / transport-velocity plugin by `choice`, placed where the
/// scene had one, else before the pressure force.
fn apply_shifting(physics: &mut Vec<PluginSpec>, choice: ShiftingChoice) {
    let is_shift = |p: &PluginSpec| matches!(p, PluginSpec::Shifting { .. } | PluginSpec::TransportVelocity { .. });
    let at = physics
        .iter()
        .position(is_shift)
        .or_else(|| physics.iter().position(|p| matches!(p, PluginSpec::PressureForce)))
        .unwrap_or(physics.len());
    physics.retain(|p| !is_shift(p));
    let spec = match choice {
        ShiftingChoice::None => return,
        ShiftingChoice::DeltaPlus => PluginSpec::Shifting { coefficient: 4.0, max_shift: 0.05 },
        ShiftingChoice::TransportVelocity => PluginSpec::TransportVelocity { background_pressure: None },
    };
    physics.insert(at.min(physics.len()), spec);
}

/// Runs one case at full resolution or quick, with optional overrides.
pub fn run_case(case: &Case, opts: &CaseOptions) -> Result<Report, SceneError> {
    let quick = opts.quick;
    let mut scene = match &opts.scene {
        Some(path) => crate::build::load_scene(path)?,
        None => parse_scene(case.scene, case.path)?,
    };
    if let Some(dx) = opts.spacing.or(quick.then_some(case.quick_spacing)) {
        scene.spacing = dx;
    }
    if let Some(r) = opts.h_over_dx {
        scene.h_over_dx = r;
    }
    if let Some(k) = opts.kernel {
        scene.kernel = k;
    }
    if let Some(choice) = opts.shifting {
        apply_shifting(&mut scene.physics, choice);
    }
    // the overridden scene must pass the same checks as a file
    check_scene(&scene, case.path)?;
    let run_opts = RunOptions { sample_times: case.sample_times.to_vec(), ..Default::default() };
    let r = run_scene(&scene, case.path, &run_opts)?;
    let ev = (case.evaluate)(&r, 1.0);
    let tolerance = if quick { case.tolerance.1 } else { case.tolerance.0 };
    let pass = ev.error <= tolerance && ev.checks.iter().all(|c| c.1);
    Ok(Report {
        case: case.name.into(),
        metric: case.metric.into(),
        error: ev.error,
        tolerance,
        pass,
        particles: r.fluid,
        wall_particles: r.boundary,
        wall_s: r.wall_s,
        steps: r.steps,
        spacing: scene.spacing,
        quick,
        mass_error: (r.mass.1 - r.mass.0).abs() / r.mass.0,
        particle_steps_per_s: r.particle_steps_per_s(),
        checks: ev.checks,
        details: ev.details,
        phases: r.phases,
    })
}
