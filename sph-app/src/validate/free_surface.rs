//! The free-surface cases: hydrostatic tank and Martin & Moyce dam break.

use super::Evaluation;
use crate::runner::RunResult;

/// Hydrostatic tank: relative L2 error of p(z) against ρ0 g (H − z) at the end, no particle
/// outside the tank, max speed against √(gH).
pub(super) fn hydrostatic(r: &RunResult, _a: f64) -> Evaluation {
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
pub(super) fn dam_break(r: &RunResult, a: f64) -> Evaluation {
    let table = include_str!("../../data/dam_break_martin_moyce_1952_surge_table.csv");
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
