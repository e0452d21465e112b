//! The internal-flow cases: start-up Poiseuille flow (Morris, Fox & Zhu 1997) and the
//! Taylor–Green vortex at Re = 100, with their analytic references.

use super::Evaluation;
use crate::runner::{FinalState, RunResult};
use std::f64::consts::PI;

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

pub(super) const POISEUILLE: (f64, f64, f64) = (1e-3, 1e-6, 2e-4); // L, ν, F of the shipped scene
pub(super) const POISEUILLE_TIMES: [f64; 4] = [0.0225, 0.045, 0.1125, 0.225];

/// Poiseuille: the steady profile at t_end (the slowest mode has decayed to e^(−π²νt/L²)),
/// and the transient profiles at 0.0225, 0.045, 0.1125 and 0.225 s against the series.
pub(super) fn poiseuille(r: &RunResult, _a: f64) -> Evaluation {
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
pub(super) fn taylor_green(r: &RunResult, _a: f64) -> Evaluation {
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
