//! The Laplace droplet's shape metric can fail: the initial square is not a circle.

use sph_app::runner::{FinalState, RunResult};

/// On the lattice square of the shipped 2D scene the metric reports a radius spread far above
/// its 2% tolerance.
#[test]
fn the_shape_metric_rejects_the_initial_square() {
    let dx = 0.0125;
    let mut s = FinalState::default();
    for j in 0..80 {
        for i in 0..80 {
            let x = [(i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx, 0.0];
            let inside = (0.35..0.65).contains(&x[0]) && (0.35..0.65).contains(&x[1]);
            s.x.push(x);
            s.v.push([0.0; 3]);
            s.p.push(if inside { 5.9 } else { 0.0 });
            s.colour.push(if inside { 1.0 } else { 0.0 });
        }
    }
    let r = RunResult { final_state: s, ..Default::default() };
    let case = sph_app::validate::cases().into_iter().find(|c| c.name == "laplace-droplet-2d").unwrap();
    let ev = case.evaluate(&r, 1.0);
    let (_, pass, detail) = &ev.checks[0];
    assert!(!pass, "a square passed as a circle: {detail}");
    let spread: f64 = detail.trim_end_matches('%').parse().unwrap();
    assert!(spread > 10.0, "square spread {spread}%");
}
