//! Probes against a hydrostatic tank and a cooling block, where their values are known:
//! - `Point` and `Line`: the kernel-interpolated pressure `p = ρ0 g (H − y)` (within 3%; the
//!   hydrostatic case itself reads 0.5–1% at this spacing, docs/validation.md);
//! - `WaterHeight`: the free surface H = 1 m within half a spacing;
//! - `Front`: the largest x of the fluid, 1 − dx/2 in a full tank;
//! - `WallForce`: at rest the walls carry the fluid's weight, `F_y = −M g` (within 3%),
//!   `F_x ≈ 0` (the side walls push equally both ways);
//! - `Totals`: the mass is constant to round-off;
//! - `Solver`: with DFSPH and IISPH, each row's iterations are within the limit and its
//!   error within the tolerance or at the limit; a WCSPH scene rejects it, naming the probe;
//! - a `Point` on `temperature` follows a block cooling against 300 K walls: it starts at
//!   350 K and falls, never below 300 K or above 350 K (a maximum principle).

use sph_app::build::parse_scene;
use sph_app::runner::{RunOptions, RunResult, run_scene};

const DX: f64 = 0.05;

fn tank(extra_physics: &str, probes: &str, end: f64) -> RunResult {
    let text = format!(
        r#"Scene(
    name: "probes",
    dimension: 2,
    precision: F64,
    spacing: {DX},
    kernel: WendlandC2,
    h_over_dx: 1.5,
    material: (rho0: 1000.0, expected_max_speed: Some(3.132)),
    gravity: [0.0, -9.81],
    fluid: [Block(lo: [0.0, 0.0], hi: [1.0, 1.0], hydrostatic: true, mass: Lattice, temperature: Some(350.0))],
    walls: [Tank(lo: [0.0, 0.0], hi: [1.0, 1.2], layers: 3, open_top: true, temperature: Some(300.0))],
    physics: [
        Continuity(diffusion: Fourtakas(delta: 0.1)),
        EquationOfState,
        AdamiWall,
        PressureForce,
        ArtificialViscosity(alpha: 0.05),
        BodyForce,
        Damping(tau: 0.1, until: 0.4),
        {extra_physics}
    ],
    integrator: PredictorCorrector,
    end_time: {end},
    probes: [{probes}],
    output: (format: None, probe_interval: 0.05),
)"#
    );
    let scene = parse_scene(&text, "probes.ron").unwrap_or_else(|e| panic!("{e}"));
    run_scene(&scene, "probes.ron", &RunOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// The rows of probe `name` as numbers, without the header.
fn rows(r: &RunResult, name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = &r.probes.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no probe {name}")).1;
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    (header, lines.map(|l| l.split(',').map(|c| c.parse().unwrap()).collect()).collect())
}

#[test]
fn probes_read_a_hydrostatic_tank() {
    let r = tank(
        "",
        r#"Point(name: "mid", at: [0.5, 0.5], fields: ["p", "rho", "v"]),
           Line(name: "profile", from: [0.5, 0.1], to: [0.5, 0.9], points: 5, fields: ["p"]),
           WaterHeight(name: "height", at: [0.5]),
           Front(name: "front"),
           WallForce(name: "walls"),
           Totals(name: "totals")"#,
        0.6,
    );
    let (rho0, g) = (1000.0, 9.81);
    let (header, mid) = rows(&r, "mid");
    assert_eq!(header, ["t", "p", "rho", "vx", "vy"]);
    assert_eq!(mid.len(), 13, "samples every 0.05 s from 0 to 0.6 s");
    let last = mid.last().unwrap();
    let p_exact = rho0 * g * 0.5;
    println!("mid: p = {:.1} (exact {p_exact:.1}), rho = {:.3}", last[1], last[2]);
    assert!((last[1] / p_exact - 1.0).abs() < 0.03, "mid-depth pressure {} vs {p_exact}", last[1]);
    let (_, profile) = rows(&r, "profile");
    for row in profile.iter().filter(|row| row[0] == last[0]) {
        let exact = rho0 * g * (1.0 - row[3]);
        println!("profile y = {:.2}: p = {:.1} (exact {exact:.1})", row[3], row[4]);
        assert!((row[4] / exact - 1.0).abs() < 0.03, "p at y = {}: {} vs {exact}", row[3], row[4]);
    }
    let (_, height) = rows(&r, "height");
    let h = height.last().unwrap()[1];
    println!("water height {h:.4} m");
    assert!((h - 1.0).abs() <= 0.5 * DX, "water height {h} vs 1.0");
    let (_, front) = rows(&r, "front");
    assert!((front.last().unwrap()[1] - (1.0 - 0.5 * DX)).abs() < 0.1 * DX, "front {:?}", front.last());
    let (_, walls) = rows(&r, "walls");
    let weight: f64 = r.mass.1 * g;
    let f = walls.last().unwrap();
    println!("wall force ({:.1}, {:.1}) N/m, weight {weight:.1} N/m", f[1], f[2]);
    assert!((-f[2] / weight - 1.0).abs() < 0.03, "the walls carry {} of the weight {weight}", -f[2]);
    assert!(f[1].abs() < 0.01 * weight, "net horizontal wall force {}", f[1]);
    let (_, totals) = rows(&r, "totals");
    assert!(totals.iter().all(|row| row[2] == totals[0][2]), "mass changed");
    assert!(totals.iter().all(|row| row[1] >= 0.0));
}

#[test]
fn a_point_probe_follows_the_temperature() {
    let r = tank("HeatConduction,", r#"Point(name: "corner", at: [0.1, 0.1], fields: ["temperature"])"#, 0.3);
    let (header, t) = rows(&r, "corner");
    assert_eq!(header, ["t", "temperature"]);
    let series: Vec<f64> = t.iter().map(|row| row[1]).collect();
    println!("T at (0.1, 0.1): {series:?}");
    assert!((series[0] - 350.0).abs() < 1e-9, "starts at 350 K: {}", series[0]);
    assert!(series.iter().all(|&v| (300.0..=350.0).contains(&v)), "outside [300, 350] K: {series:?}");
    assert!(series.last().unwrap() < &(series[0] - 1e-6), "no cooling seen: {series:?}");
}

/// A 2D column at rest (0.5 × 0.5 m, dx 0.05) with `pressure_solver`, probed by `Solver`.
fn implicit_column(solver: &str) -> Result<RunResult, String> {
    let text = format!(
        r#"Scene(
    name: "solver-probe",
    dimension: 2,
    precision: F64,
    spacing: 0.05,
    kernel: WendlandC2,
    h_over_dx: 1.3,
    material: (rho0: 1000.0, expected_max_speed: Some(2.2)),
    gravity: [0.0, -9.81],
    fluid: [Block(lo: [0.0, 0.0], hi: [0.5, 0.5], hydrostatic: false, mass: Rest)],
    walls: [Tank(lo: [0.0, 0.0], hi: [0.5, 0.7], layers: 3, open_top: true)],
    physics: [ArtificialViscosity(alpha: 0.02), BodyForce],
    pressure_solver: {solver},
    time_step: Adaptive(cfl: 0.4, force: 0.25, viscous: 0.125),
    end_time: 0.2,
    probes: [Solver(name: "solver")],
    output: (format: None, probe_interval: 0.05),
)"#
    );
    let scene = parse_scene(&text, "solver.ron").map_err(|e| e.to_string())?;
    run_scene(&scene, "solver.ron", &RunOptions::default()).map_err(|e| e.to_string())
}

#[test]
fn a_solver_probe_records_the_iterations() {
    for (solver, divergence) in [("Dfsph(max_dt: 0.005)", true), ("Iisph(max_dt: 0.005)", false)] {
        let r = implicit_column(solver).unwrap_or_else(|e| panic!("{e}"));
        let (header, table) = rows(&r, "solver");
        assert_eq!(header[..4], ["t", "steps", "density_iterations", "density_error"]);
        assert_eq!(table.len(), 5, "samples every 0.05 s from 0 to 0.2 s");
        for (prev, row) in table.iter().zip(&table[1..]) {
            println!("{solver}: {row:?}");
            assert!(row[1] > prev[1], "steps increase");
            // default tolerances: 100 iterations, mean density error 1e-4
            assert!(row[2] >= 2.0 && row[2] <= 100.0, "density iterations {}", row[2]);
            assert!(row[3] >= 0.0 && (row[3] <= 1e-4 || row[2] == 100.0), "density error {}", row[3]);
            assert_eq!(row[4].is_finite(), divergence, "divergence iterations {}", row[4]);
            assert!(row[6] >= 2.0, "mean density iterations {}", row[6]);
        }
    }
    let Err(text) = implicit_column("Wcsph") else { panic!("a WCSPH scene rejects the Solver probe") };
    println!("{text}");
    assert!(text.contains("probes[0]") && text.contains("Dfsph"), "{text}");
}
