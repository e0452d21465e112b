//! Shapes: a block or wall box keeps only its lattice points inside a `Sphere`, `Cylinder`,
//! `Shell` or `Outside(...)` shape. Checked: a disc of radius R holds π R²/dx² particles
//! (to the lattice's boundary error, < 3% at R = 10 dx); a 3D cylinder π R² L/dx³; a fluid
//! disc resting in a round `Shell` container under gravity stays inside it; a bad shape is
//! refused with the field named.

use sph_app::build::{parse_scene, particles_of};
use sph_app::runner::{RunOptions, run_scene};
use std::f64::consts::PI;

fn scene(dim: usize, fluid: &str, walls: &str, end: f64) -> String {
    let g = if dim == 2 { "[0.0, -9.81]" } else { "[0.0, 0.0, -9.81]" };
    format!(
        r#"Scene(
    dimension: {dim},
    precision: F64,
    spacing: 0.01,
    kernel: WendlandC2,
    h_over_dx: 1.5,
    material: (rho0: 1000.0, c0: Some(20.0)),
    gravity: {g},
    fluid: [{fluid}],
    walls: [{walls}],
    physics: [
        Continuity(diffusion: Fourtakas(delta: 0.1)),
        EquationOfState,
        AdamiWall,
        PressureForce,
        ArtificialViscosity(alpha: 0.05),
        BodyForce,
    ],
    end_time: {end},
    output: (format: None),
)"#
    )
}

fn n_of_2d(text: &str) -> usize {
    let s = parse_scene(text, "shape.ron").unwrap_or_else(|e| panic!("{e}"));
    particles_of::<glam::DVec2>(&s).n_fluid()
}

#[test]
fn shapes_select_the_lattice_points_inside() {
    let disc = scene(
        2,
        "Block(lo: [0.0, 0.0], hi: [0.2, 0.2], hydrostatic: false, shape: Some(Sphere(center: [0.1, 0.1], radius: 0.1)))",
        "",
        0.01,
    );
    let n_disc = n_of_2d(&disc);
    let n = n_disc as f64;
    let exact = PI * 0.1 * 0.1 / 1e-4;
    println!("disc: {n} particles, π R²/dx² = {exact:.1}");
    assert!((n / exact - 1.0).abs() < 0.03, "{n} vs {exact}");
    let cyl = scene(
        3,
        "Block(lo: [0.0, 0.0, 0.0], hi: [0.1, 0.1, 0.2], hydrostatic: false, shape: Some(Cylinder(center: [0.05, 0.05, 0.0], axis: 2, radius: 0.05)))",
        "",
        0.01,
    );
    let s = parse_scene(&cyl, "cyl.ron").unwrap_or_else(|e| panic!("{e}"));
    let n = particles_of::<glam::DVec3>(&s).n_fluid() as f64;
    let exact = PI * 0.05 * 0.05 * 0.2 / 1e-6;
    println!("cylinder: {n} particles, π R² L/dx³ = {exact:.1}");
    assert!((n / exact - 1.0).abs() < 0.05, "{n} vs {exact}");
    // a cavity: the 20 × 20 box minus the disc
    let holed =
        disc.replace("shape: Some(Sphere(", "shape: Some(Outside(Sphere(").replace("radius: 0.1)))", "radius: 0.1))))");
    assert_eq!(n_of_2d(&holed), 400 - n_disc, "Outside keeps exactly the complement");
}

#[test]
fn a_fluid_disc_rests_in_a_round_container() {
    let text = scene(
        2,
        "Block(lo: [0.0, 0.0], hi: [0.3, 0.15], hydrostatic: true, shape: Some(Sphere(center: [0.15, 0.15], radius: 0.145)))",
        "Box(lo: [-0.04, -0.04], hi: [0.34, 0.2], shape: Some(Shell(center: [0.15, 0.15], inner: 0.15, outer: 0.185)))",
        0.3,
    );
    let s = parse_scene(&text, "bowl.ron").unwrap_or_else(|e| panic!("{e}"));
    let r = run_scene(&s, "bowl.ron", &RunOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let outside =
        r.final_state.x.iter().filter(|x| ((x[0] - 0.15).powi(2) + (x[1] - 0.15).powi(2)).sqrt() > 0.15).count();
    let vmax = r.final_state.v.iter().map(|v| (v[0] * v[0] + v[1] * v[1]).sqrt()).fold(0.0, f64::max);
    println!(
        "bowl: {} fluid, {} wall particles, {outside} outside the bowl, max |v| {vmax:.3} m/s",
        r.fluid, r.boundary
    );
    assert_eq!(outside, 0, "fluid particles past the container's inner face");
    assert!(vmax < 0.5, "the fluid should settle, max |v| = {vmax}");
}

#[test]
fn a_bad_shape_is_refused() {
    let text = scene(
        2,
        "Block(lo: [0.0, 0.0], hi: [0.2, 0.2], hydrostatic: false, shape: Some(Sphere(center: [0.1], radius: 0.1)))",
        "",
        0.01,
    );
    let err = parse_scene(&text, "bad.ron").unwrap_err().to_string();
    assert!(err.contains("fluid[0].shape") && err.contains("Sphere needs"), "{err}");
}

/// Point files: a scene whose fluid and walls come from CSV files, or from `.vtp` files,
/// holding exactly the points of a block and a tank runs bit-identically to the scene with the block and the tank
/// (the points are written with Rust's shortest round-trip formatting, so they parse back
/// exactly; a relative file name is found beside the scene file).
#[test]
fn point_files_reproduce_a_block_and_a_tank() {
    let dir = std::env::temp_dir().join(format!("sph-points-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = scene(
        2,
        "Block(lo: [0.0, 0.0], hi: [0.2, 0.2], hydrostatic: false)",
        "Tank(lo: [0.0, 0.0], hi: [0.4, 0.3], layers: 3, open_top: true)",
        0.05,
    );
    let s = parse_scene(&base, "base.ron").unwrap_or_else(|e| panic!("{e}"));
    let p = particles_of::<glam::DVec2>(&s);
    let n = p.n_fluid();
    let csv = |range: std::ops::Range<usize>| {
        let mut t = String::from("# written by the test\nx,y\n");
        for x in &p.x()[range] {
            t.push_str(&format!("{},{}\n", x.x, x.y));
        }
        t
    };
    std::fs::write(dir.join("fluid.csv"), csv(0..n)).unwrap();
    std::fs::write(dir.join("walls.csv"), csv(n..p.len())).unwrap();
    let from_files = scene(2, r#"Points(file: "fluid.csv")"#, r#"Points(file: "walls.csv")"#, 0.05);
    let scene_file = dir.join("from_files.ron");
    std::fs::write(&scene_file, &from_files).unwrap();
    let f = sph_app::build::load_scene(&scene_file).unwrap_or_else(|e| panic!("{e}"));
    let a = run_scene(&s, "base.ron", &RunOptions::default()).unwrap();
    let b = run_scene(&f, "from_files.ron", &RunOptions::default()).unwrap();
    assert_eq!((a.fluid, a.boundary), (b.fluid, b.boundary));
    assert!(a.steps > 10);
    assert_eq!(a.final_state.x, b.final_state.x, "positions after {} steps", a.steps);
    assert_eq!(a.final_state.p, b.final_state.p);
    // the same points as VTK frames written by `sph` itself (raw appended Float64)
    sph_app::output::write_vtp(&dir.join("fluid.vtp"), 0.0, &p, 0..n).unwrap();
    sph_app::output::write_vtp(&dir.join("walls.vtp"), 0.0, &p, n..p.len()).unwrap();
    let vtk_scene = dir.join("from_vtk.ron");
    std::fs::write(&vtk_scene, scene(2, r#"Points(file: "fluid.vtp")"#, r#"Points(file: "walls.vtp")"#, 0.05)).unwrap();
    let v = sph_app::build::load_scene(&vtk_scene).unwrap_or_else(|e| panic!("{e}"));
    let c = run_scene(&v, "from_vtk.ron", &RunOptions::default()).unwrap();
    assert_eq!((a.fluid, a.boundary), (c.fluid, c.boundary));
    assert_eq!(a.final_state.x, c.final_state.x, "VTK points: positions after {} steps", a.steps);
    // a bad point file is a located error
    std::fs::write(dir.join("fluid.csv"), "x,y\n0.1,0.1\n0.2,zero\n").unwrap();
    let err = sph_app::build::load_scene(&scene_file).unwrap_err().to_string();
    assert!(err.contains("fluid[0].file") && err.contains("fluid.csv:3: `zero` is not a number"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
