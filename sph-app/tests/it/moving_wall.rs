//! A moving wall, seen by the wall condition: a piston pushed at constant speed `U` into a
//! channel of fluid at rest (no gravity). Linear acoustics (the piston problem, e.g. Lighthill
//! 1978, *Waves in Fluids*, §1.4) gives behind the wave front `x_f = x_piston(0) + c0 t` a
//! uniform state moving with the piston, `u = U`, at the acoustic overpressure
//! `p = ρ0 c0 U`, and the undisturbed fluid `u = 0`, `p = 0` ahead of it. At Mach 0.02 the
//! nonlinear correction to `p` is 4% for Tait γ = 7, so the plateau is compared with the exact
//! simple-wave value (below). Tolerances: 5% on the mean plateau velocity, 10% on the mean
//! plateau pressure — the impulsive start leaves acoustic ripples of about ±5% in `p` along
//! the plateau at t = 0.1 s (run with `PISTON_PROFILE=1 -- --nocapture` to print the profile);
//! measured: Adami u +3.8%, p −2.2%; dynamic boundaries u +0.8%, p −6.8%. A wall condition
//! that ignored the wall's velocity would give u = 0 and p = 0.

use sph_app::build::parse_scene;
use sph_app::runner::{RunOptions, run_scene};

const U: f64 = 0.2;
const C0: f64 = 10.0;
const RHO0: f64 = 1000.0;
const T_END: f64 = 0.1;

fn piston_scene(boundary: &str) -> String {
    format!(
        r#"Scene(
    name: "piston-2d",
    dimension: 2,
    precision: F64,
    spacing: 0.01,
    kernel: WendlandC2,
    h_over_dx: 1.5,
    material: (rho0: {RHO0}, c0: Some({C0})),
    gravity: [0.0, 0.0],
    fluid: [Block(lo: [0.0, 0.0], hi: [2.0, 0.2], hydrostatic: false)],
    walls: [
        Tank(lo: [-0.2, 0.0], hi: [2.0, 0.2], layers: 3, open_top: false),
        Box(lo: [-0.03, 0.0], hi: [0.0, 0.2], velocity: [{U}, 0.0]),
    ],
    physics: [
        Continuity(diffusion: MolteniColagrossi(delta: 0.1)),
        EquationOfState,
        {boundary},
        PressureForce,
        ArtificialViscosity(alpha: 0.1),
    ],
    time_step: Adaptive(cfl: 0.25, force: 0.25, viscous: 0.125),
    end_time: {T_END},
)"#
    )
}

/// The exact simple-wave overpressure behind a piston for the Tait equation: the Riemann
/// invariant `u − 2 (c − c0)/(γ − 1) = 0` gives `c = c0 + (γ − 1) U / 2`, and
/// `p = B ((c/c0)^(2γ/(γ−1)) − 1)` with `B = ρ0 c0²/γ`.
fn simple_wave_pressure(gamma: f64) -> f64 {
    let c = C0 + 0.5 * (gamma - 1.0) * U;
    RHO0 * C0 * C0 / gamma * ((c / C0).powf(2.0 * gamma / (gamma - 1.0)) - 1.0)
}

fn check(boundary: &str) {
    let text = piston_scene(boundary);
    let scene = parse_scene(&text, "piston.ron").unwrap_or_else(|e| panic!("{e}"));
    let r = run_scene(&scene, "piston.ron", &RunOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let t = r.sim_time;
    let piston = U * t;
    let front = C0 * t;
    let s = &r.final_state;
    // no fluid behind the moving piston face
    let behind = s.x.iter().filter(|x| x[0] < piston).count();
    assert_eq!(behind, 0, "{boundary}: {behind} fluid particles behind the piston at x = {piston:.4}");
    // the plateau between piston and front, away from the top and bottom walls
    let band = |x: &[f64; 3]| x[1] > 0.05 && x[1] < 0.15;
    let (mut p, mut u, mut n) = (0.0, 0.0, 0.0);
    let (mut p_ahead, mut u_ahead, mut n_ahead) = (0.0f64, 0.0f64, 0.0);
    for (k, x) in s.x.iter().enumerate() {
        if !band(x) {
            continue;
        }
        if x[0] > piston + 0.2 && x[0] < front - 0.2 {
            p += s.p[k];
            u += s.v[k][0];
            n += 1.0;
        } else if x[0] > front + 0.3 {
            p_ahead = p_ahead.max(s.p[k].abs());
            u_ahead = u_ahead.max(s.v[k][0].abs());
            n_ahead += 1.0;
        }
    }
    if std::env::var_os("PISTON_PROFILE").is_some() {
        for bin in 0..25 {
            let (lo, hi) = (bin as f64 * 0.08, bin as f64 * 0.08 + 0.08);
            let sel: Vec<usize> =
                (0..s.x.len()).filter(|&k| band(&s.x[k]) && s.x[k][0] >= lo && s.x[k][0] < hi).collect();
            let m = |f: &dyn Fn(usize) -> f64| sel.iter().map(|&k| f(k)).sum::<f64>() / sel.len().max(1) as f64;
            println!("x {lo:.2}-{hi:.2}: p {:8.1} u {:.4}", m(&|k| s.p[k]), m(&|k| s.v[k][0]));
        }
    }
    assert!(n > 100.0 && n_ahead > 100.0, "{boundary}: too few samples ({n}, {n_ahead})");
    let (p, u) = (p / n, u / n);
    let p_ref = simple_wave_pressure(7.0);
    println!(
        "{boundary}: t = {t:.4}, plateau u = {u:.4} (U = {U}), p = {p:.1} Pa (simple wave {p_ref:.1}, \
         acoustic {:.1}); ahead max |p| = {p_ahead:.2}, max |u| = {u_ahead:.4}",
        RHO0 * C0 * U
    );
    assert!((u - U).abs() <= 0.05 * U, "{boundary}: plateau velocity {u} vs piston {U}");
    assert!((p - p_ref).abs() <= 0.10 * p_ref, "{boundary}: plateau pressure {p} vs {p_ref}");
    assert!(p_ahead <= 0.05 * p_ref && u_ahead <= 0.05 * U, "{boundary}: the fluid ahead of the front moved");
}

#[test]
fn a_piston_drives_the_acoustic_plateau_with_adami_walls() {
    check("AdamiWall");
}

#[test]
fn a_piston_drives_the_acoustic_plateau_with_dynamic_boundaries() {
    check("DynamicBoundary");
}

/// A moving wall seen by viscosity: plane Couette flow between a fixed plate at y = 0 and a
/// plate at y = L sliding at U along the periodic x axis, the fluid at rest at t = 0. With
/// `AdamiWall` the sliding plate's particles present the no-slip velocity `2U − ṽ` to
/// `LaminarViscosity`, and the flow must reach the exact steady profile `u = U y/L` (the
/// start-up transient decays as e^(−π²νt/L²): 5e-5 of U at t = L²/ν). Tolerance: 2% relative
/// L2 error at L/20 (the Poiseuille case measures 0.85% at that spacing). A viscosity that
/// ignored the wall velocity would leave the fluid at rest (error 100%).
#[test]
fn couette_flow_reaches_the_linear_profile() {
    let (l, nu, u_wall) = (1e-3, 1e-6, 2.5e-5);
    let dx = l / 20.0;
    let text = format!(
        r#"Scene(
    name: "couette-2d",
    spacing: {dx},
    kernel: WendlandC2,
    h_over_dx: 2.0,
    domain: Some((lo: [0.0, -5e-4], hi: [1e-3, 1.5e-3], periodic: [true, false])),
    material: (rho0: 1000.0, c0: Some(0.01), eos: Linear, nu: {nu}),
    fluid: [Block(lo: [0.0, 0.0], hi: [1e-3, {l}], hydrostatic: false)],
    walls: [
        Box(lo: [0.0, -2e-4], hi: [1e-3, 0.0]),
        Box(lo: [0.0, {l}], hi: [1e-3, 1.2e-3], velocity: [{u_wall}, 0.0]),
    ],
    physics: [SummationDensity, EquationOfState, AdamiWall, PressureForce, LaminarViscosity(form: Morris)],
    end_time: 1.0,
    output: (format: None),
)"#
    );
    let scene = parse_scene(&text, "couette.ron").unwrap();
    let r = run_scene(&scene, "couette.ron", &RunOptions::default()).unwrap();
    let s = &r.final_state;
    let (mut num, mut den) = (0.0, 0.0);
    for (x, v) in s.x.iter().zip(&s.v) {
        let exact = u_wall * x[1] / l;
        num += (v[0] - exact).powi(2);
        den += exact * exact;
    }
    let err = (num / den).sqrt();
    println!("Couette: {} fluid particles, {} steps, L2 error {:.3}%", r.fluid, r.steps, 100.0 * err);
    assert!(err < 0.02, "Couette L2 error {err}");
    // the plates stay in the box: the sliding plate wrapped around the periodic axis
    assert!(s.x.iter().all(|x| x[0] >= 0.0 && x[0] < 1e-3));
}
