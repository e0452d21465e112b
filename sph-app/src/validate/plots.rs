//! The plots of `sph validate --plots DIR`: each case's result against its reference.

use super::heat::{HEAT_TIMES, two_slabs_t};
use super::internal_flows::{POISEUILLE, POISEUILLE_TIMES, poiseuille_u};
use crate::plot::{Plot, Series};
use crate::runner::RunResult;

fn line(name: &str, points: Vec<(f64, f64)>, colour: usize) -> Series {
    Series { name: name.into(), points, line: true, colour }
}
fn markers(name: &str, points: Vec<(f64, f64)>, colour: usize) -> Series {
    Series { name: name.into(), points, line: false, colour }
}

/// The plots of case `case` for the run `r` (none for a case without one).
pub fn plots(case: &str, r: &RunResult) -> Vec<Plot> {
    let s = &r.final_state;
    match case {
        "hydrostatic-2d" => {
            let (rho0, g, h) = (1000.0, 9.81, 1.0);
            vec![Plot {
                file: case.into(),
                title: format!("hydrostatic-2d: pressure against depth at t = {:.2} s", r.sim_time),
                x_label: "depth H − y (m)".into(),
                y_label: "p (Pa)".into(),
                series: vec![
                    markers("SPH particles", s.x.iter().zip(&s.p).map(|(x, p)| (h - x[1], *p)).collect(), 0),
                    line("ρ0 g (H − y)", vec![(0.0, 0.0), (h, rho0 * g * h)], 1),
                ],
            }]
        }
        "dam-break-2d" => {
            let (a, g): (f64, f64) = (1.0, 9.81);
            let scale = (2.0 * g / a).sqrt();
            let table = include_str!("../../data/dam_break_martin_moyce_1952_surge_table.csv");
            let exp: Vec<(f64, f64)> = table
                .lines()
                .filter(|l| !l.starts_with('#'))
                .skip(1)
                .filter_map(|l| {
                    let c: Vec<&str> = l.split(',').collect();
                    Some((c.get(1)?.trim().parse().ok()?, c.first()?.trim().parse().ok()?))
                })
                .collect();
            vec![Plot {
                file: case.into(),
                title: "dam-break-2d: surge front against Martin & Moyce 1952".into(),
                x_label: "T = t √(2g/a)".into(),
                y_label: "Z = x_front / a".into(),
                series: vec![
                    line("SPH front", r.gauges.iter().map(|gs| (gs.time * scale, gs.front_x / a)).collect(), 0),
                    markers("Martin & Moyce 1952", exp, 1),
                ],
            }]
        }
        "poiseuille-2d" => {
            let (l, nu, f) = POISEUILLE;
            let mut series = Vec::new();
            let sampled = r.samples.iter().filter(|(t, _)| POISEUILLE_TIMES.iter().any(|p| (p - t).abs() < 1e-9));
            for (k, (t, state)) in sampled.enumerate() {
                let pts = state.x.iter().zip(&state.v).map(|(x, v)| (x[1] * 1e3, v[0] * 1e5)).collect();
                series.push(markers(&format!("SPH t = {t:.4} s"), pts, k));
                series.push(line(
                    &format!("series t = {t:.4} s"),
                    (0..=50)
                        .map(|i| {
                            let y = l * i as f64 / 50.0;
                            (y * 1e3, poiseuille_u(y, *t, l, nu, f) * 1e5)
                        })
                        .collect(),
                    k,
                ));
            }
            vec![Plot {
                file: case.into(),
                title: "poiseuille-2d: start-up profiles against the series solution".into(),
                x_label: "y (mm)".into(),
                y_label: "u (1e-5 m/s)".into(),
                series,
            }]
        }
        "heat-conduction-2d" => {
            let mut series = Vec::new();
            let sampled = r.samples.iter().filter(|(t, _)| HEAT_TIMES.iter().any(|h| (h - t).abs() < 1e-9));
            for (k, (t, state)) in sampled.enumerate() {
                let pts: Vec<(f64, f64)> = state
                    .x
                    .iter()
                    .zip(&state.temperature)
                    .filter(|(x, _)| x[0].abs() <= 0.5)
                    .map(|(x, t)| (x[0], *t))
                    .collect();
                series.push(markers(&format!("SPH t = {t:.3} s"), pts, k));
                series.push(line(
                    &format!("erf solution t = {t:.3} s"),
                    (0..=200)
                        .map(|i| {
                            let x = -0.5 + i as f64 / 200.0;
                            (x, two_slabs_t(x, *t, (0.0, 1.0), (1.0, 10.0)))
                        })
                        .collect(),
                    k,
                ));
            }
            vec![Plot {
                file: case.into(),
                title: "heat-conduction-2d: two slabs (k2/k1 = 10) against the erf solution".into(),
                x_label: "x (m)".into(),
                y_label: "T".into(),
                series,
            }]
        }
        "taylor-green-2d" => {
            // U = 1, L = 1, Re = 100: max|u| = e^(−8π² t/Re)
            let b = -8.0 * std::f64::consts::PI.powi(2) / 100.0;
            let end = r.gauges.last().map_or(0.0, |g| g.time);
            vec![Plot {
                file: case.into(),
                title: "taylor-green-2d: decay of the largest speed at Re = 100".into(),
                x_label: "t (s)".into(),
                y_label: "max |u| / U".into(),
                series: vec![
                    line("SPH", r.gauges.iter().map(|g| (g.time, g.max_speed)).collect(), 0),
                    line(
                        "e^(−8π²t/Re)",
                        (0..=100).map(|i| end * i as f64 / 100.0).map(|t| (t, (b * t).exp())).collect(),
                        1,
                    ),
                ],
            }]
        }
        "laplace-droplet-2d" | "laplace-droplet-3d" => {
            let inside: Vec<usize> =
                (0..s.x.len()).filter(|&i| s.colour.get(i).copied().unwrap_or(0.0) > 0.5).collect();
            let n = inside.len().max(1) as f64;
            let c: [f64; 3] = std::array::from_fn(|k| inside.iter().map(|&i| s.x[i][k]).sum::<f64>() / n);
            let (radius, jump) = if case.ends_with("2d") {
                let r = 0.3 / std::f64::consts::PI.sqrt();
                (r, 1.0 / r)
            } else {
                let r = 0.3 * (3.0 / (4.0 * std::f64::consts::PI)).cbrt();
                (r, 2.0 / r)
            };
            let dist = |i: usize| (0..3).map(|k| (s.x[i][k] - c[k]).powi(2)).sum::<f64>().sqrt();
            let outer: Vec<f64> = (0..s.x.len()).filter(|&i| dist(i) > radius + 0.08).map(|i| s.p[i]).collect();
            let p_out = outer.iter().sum::<f64>() / outer.len().max(1) as f64;
            vec![Plot {
                file: case.into(),
                title: format!("{case}: pressure against distance from the droplet centre"),
                x_label: "r (m)".into(),
                y_label: "p − p_outside (Pa)".into(),
                series: vec![
                    markers("SPH particles", (0..s.x.len()).map(|i| (dist(i), s.p[i] - p_out)).collect(), 0),
                    line("Laplace jump", vec![(0.0, jump), (radius, jump), (radius, 0.0), (0.5, 0.0)], 1),
                ],
            }]
        }
        _ => Vec::new(),
    }
}
