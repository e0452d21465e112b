//! Wetting with Akinci et al.'s (2013) adhesion: a square of fluid resting on a wall, without
//! gravity, pulled into a drop by cohesion. With the fluid–wall work of adhesion `a` (in units
//! of 2σ), Young–Dupré gives the contact angle `cos θ = 2a − 1`: `a = 0` does not wet
//! (θ = 180°, the drop beads up and its footprint shrinks), `a = 1` wets completely (θ = 0,
//! the footprint grows). The footprint is the number of fluid particles in the first
//! layer above the wall (10 at the start).

use sph_app::build::parse_scene;
use sph_app::runner::{RunOptions, run_scene};

const DX: f64 = 0.01;

fn drop_scene(adhesion: f64) -> String {
    format!(
        r#"Scene(
    name: "wetting-2d",
    dimension: 2,
    precision: F64,
    spacing: {DX},
    kernel: WendlandC2,
    h_over_dx: 1.5,
    material: (rho0: 1000.0, c0: Some(6.0), expected_max_speed: Some(0.5), nu: 5e-3, surface_tension: 1.0),
    gravity: [0.0, 0.0],
    fluid: [Block(lo: [-0.05, 0.0], hi: [0.05, 0.1], hydrostatic: false)],
    walls: [Tank(lo: [-0.4, 0.0], hi: [0.4, 0.4], layers: 3, open_top: true)],
    physics: [
        Continuity(diffusion: MolteniColagrossi(delta: 0.1)),
        EquationOfState,
        AdamiWall,
        PressureForce,
        LaminarViscosity(form: Morris),
        SurfaceTension(model: Akinci(adhesion: {adhesion})),
    ],
    time_step: Adaptive(cfl: 0.25, force: 0.25, viscous: 0.125),
    end_time: 1.5,
    output: (format: None),
)"#
    )
}

/// `(footprint, height)`: fluid particles within one spacing of the floor, and the highest
/// particle centre.
fn footprint(adhesion: f64) -> (usize, f64) {
    let text = drop_scene(adhesion);
    let scene = parse_scene(&text, "wetting.ron").unwrap_or_else(|e| panic!("{e}"));
    let r = run_scene(&scene, "wetting.ron", &RunOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let s = &r.final_state;
    let foot = s.x.iter().filter(|x| x[1] < DX).count();
    let top = s.x.iter().map(|x| x[1]).fold(f64::MIN, f64::max);
    println!("adhesion {adhesion}: footprint {foot} particles, top {top:.4} m, {} steps", r.steps);
    (foot, top)
}

#[test]
fn adhesion_decides_whether_a_drop_wets_the_wall() {
    let (dry, dry_top) = footprint(0.0);
    let (wet, wet_top) = footprint(1.0);
    assert!(dry < 10, "a non-wetting drop should bead up: footprint {dry} (start 10)");
    assert!(wet > 10, "a wetting drop should spread: footprint {wet} (start 10)");
    assert!(wet_top < dry_top, "the wetting drop should be flatter: top {wet_top} vs {dry_top}");
}
