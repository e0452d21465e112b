//! The surface-tension cases: a square droplet relaxing to a circle, against the Laplace jump.

use super::Evaluation;
use crate::runner::{FinalState, RunResult};

/// The particles of the droplet (colour 1).
fn droplet(s: &FinalState) -> Vec<usize> {
    (0..s.x.len()).filter(|&i| s.colour.get(i).copied().unwrap_or(0.0) > 0.5).collect()
}

/// The Laplace jump of the droplet `inside`: the mean pressure within `r_in` of its centroid
/// minus the mean pressure of the outer phase beyond `r_out`; also the centroid.
fn laplace_jump(s: &FinalState, inside: &[usize], r_in: f64, r_out: f64) -> (f64, f64, f64, [f64; 3]) {
    let n_in = inside.len().max(1) as f64;
    let c: [f64; 3] = std::array::from_fn(|k| inside.iter().map(|&i| s.x[i][k]).sum::<f64>() / n_in);
    let dist = |i: usize| (0..3).map(|k| (s.x[i][k] - c[k]).powi(2)).sum::<f64>().sqrt();
    let mean = |v: Vec<f64>| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let p_in = mean(inside.iter().filter(|&&i| dist(i) < r_in).map(|&i| s.p[i]).collect());
    let p_out = mean(
        (0..s.x.len())
            .filter(|&i| s.colour.get(i).copied().unwrap_or(0.0) < 0.5 && dist(i) > r_out)
            .map(|i| s.p[i])
            .collect(),
    );
    (p_in - p_out, p_in, p_out, c)
}

/// The 3D Laplace droplet: a cube of side 0.3 relaxes to the sphere of equal volume,
/// `R = 0.3 (3/(4π))^(1/3)`, `Δp = 2σ/R` (σ = 1), measured as in 2D.
pub(super) fn laplace_droplet_3d(r: &RunResult, _a: f64) -> Evaluation {
    let s = &r.final_state;
    let radius = 0.3 * (3.0 / (4.0 * std::f64::consts::PI)).cbrt();
    let (dp, p_in, p_out, _) = laplace_jump(s, &droplet(s), 0.5 * radius, radius + 0.08);
    let exact = 2.0 / radius;
    let vmax = s.v.iter().map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()).fold(0.0, f64::max);
    Evaluation {
        error: (dp / exact - 1.0).abs(),
        checks: vec![],
        details: vec![
            format!(
                "Δp = {dp:.4} (inside {p_in:.4}, outside {p_out:.4}), exact 2σ/R = {exact:.4}, {:+.2}%",
                100.0 * (dp / exact - 1.0)
            ),
            format!("spurious speed max |v| = {vmax:.3e}"),
        ],
    }
}

/// The 2D Laplace droplet: a square of side 0.3 (colour 1) in the periodic unit box relaxes to
/// a circle of the same area, `R = 0.3/√π`, with `Δp = σ/R` (σ = 1). Δp is the mean pressure of
/// the droplet's particles within R/2 of its centroid minus the mean pressure of the outer
/// phase's particles more than R + 0.06 from it; the shape check is the spread
/// `(max − min)/R` of the area-equivalent radius of the droplet in 8 angular sectors (a square
/// gives 14%); the largest speed (the spurious currents) is reported.
pub(super) fn laplace_droplet_2d(r: &RunResult, _a: f64) -> Evaluation {
    let s = &r.final_state;
    let (sigma, radius) = (1.0, 0.3 / std::f64::consts::PI.sqrt());
    let inside = droplet(s);
    let (dp, p_in, p_out, c) = laplace_jump(s, &inside, 0.5 * radius, radius + 0.06);
    let (cx, cy) = (c[0], c[1]);
    let n_in = inside.len().max(1) as f64;
    let exact = sigma / radius;
    // area-based radius in 8 sectors centred on the axes and the diagonals (where a square's
    // sides and corners are): r_k = R √(8 N_k / N), so a circle gives r_k = R in every sector
    let mut count = [0usize; 8];
    for &i in &inside {
        let a = (s.x[i][1] - cy).atan2(s.x[i][0] - cx) + std::f64::consts::PI / 8.0;
        let k = (a.rem_euclid(2.0 * std::f64::consts::PI) / (std::f64::consts::PI / 4.0)) as usize % 8;
        count[k] += 1;
    }
    let r_k: Vec<f64> = count.iter().map(|&c| radius * (8.0 * c as f64 / n_in).sqrt()).collect();
    let (rmin, rmax) = r_k.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &r| (lo.min(r), hi.max(r)));
    let spread = (rmax - rmin) / radius;
    let vmax = s.v.iter().map(|v| (v[0] * v[0] + v[1] * v[1]).sqrt()).fold(0.0, f64::max);
    Evaluation {
        error: (dp / exact - 1.0).abs(),
        checks: vec![("circular: radius spread ≤ 2%".into(), spread <= 0.02, format!("{:.2}%", 100.0 * spread))],
        details: vec![
            format!(
                "Δp = {dp:.4} (inside {p_in:.4}, outside {p_out:.4}), exact σ/R = {exact:.4}, {:+.2}%",
                100.0 * (dp / exact - 1.0)
            ),
            format!(
                "area radius per sector {rmin:.4}..{rmax:.4} (R = {radius:.4}); spurious speed max |v| = {vmax:.3e}"
            ),
        ],
    }
}
