//! The speed/accuracy trade: one validation case run over a grid of knobs (kernel, h/dx,
//! spacing, neighbour strategy, precision), each run's error against the case's reference
//! beside its stepping wall time, and the Pareto front — the runs that no other run beats on
//! both error and time.

use super::{Case, CaseOptions, run_case};
use crate::plot::{Plot, Series};
use crate::scene::Precision;
use sph_kernels::KernelKind;
use sph_neighbors::NeighborKind;

/// The values each knob takes; an empty list keeps the case's own value.
#[derive(Clone, Debug, Default)]
pub struct Knobs {
    /// Kernels.
    pub kernels: Vec<KernelKind>,
    /// h/dx ratios.
    pub h_over_dx: Vec<f64>,
    /// Spacings (m).
    pub spacings: Vec<f64>,
    /// Neighbour strategies.
    pub neighbors: Vec<NeighborKind>,
    /// Precisions.
    pub precisions: Vec<Precision>,
}

/// One run of the sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct TradeoffPoint {
    /// The knobs of the run, as text (`scene` where the case's own value was kept).
    pub kernel: String,
    /// h/dx, or `scene`.
    pub h_over_dx: String,
    /// Spacing used (m).
    pub spacing: f64,
    /// The neighbour strategy that ran (a stored list with its skin and rebuild interval; `Auto:`
    /// and its choice where Auto chose).
    pub neighbors: String,
    /// Precision, or `scene`.
    pub precision: String,
    /// Fluid particles.
    pub particles: usize,
    /// The case's error metric (infinite for a run that failed).
    pub error: f64,
    /// Stepping wall time (s).
    pub wall_s: f64,
    /// Fluid particle-steps per second.
    pub particle_steps_per_s: f64,
    /// Bytes of the neighbour structure at the end of the run.
    pub neighbor_bytes: usize,
    /// Whether the run passed the case's tolerance and checks.
    pub pass: bool,
    /// On the Pareto front of (wall time, error).
    pub pareto: bool,
    /// Why a run failed (empty when it ran).
    pub failure: String,
}

/// Every combination of the knobs, applied on top of `base`.
pub fn combinations(base: &CaseOptions, k: &Knobs) -> Vec<CaseOptions> {
    fn or_keep<T: Clone>(v: &[T]) -> Vec<Option<T>> {
        if v.is_empty() { vec![None] } else { v.iter().cloned().map(Some).collect() }
    }
    let mut out = Vec::new();
    for kernel in or_keep(&k.kernels) {
        for h in or_keep(&k.h_over_dx) {
            for dx in or_keep(&k.spacings) {
                for nb in or_keep(&k.neighbors) {
                    for prec in or_keep(&k.precisions) {
                        out.push(CaseOptions {
                            kernel: kernel.or(base.kernel),
                            h_over_dx: h.or(base.h_over_dx),
                            spacing: dx.or(base.spacing),
                            neighbors: nb.or(base.neighbors),
                            precision: prec.or(base.precision),
                            plots: false,
                            ..base.clone()
                        });
                    }
                }
            }
        }
    }
    out
}

/// Marks the Pareto front of `(cost, error)` pairs: a point is on it when no other point has
/// cost ≤ and error ≤ with one of them strictly less. Non-finite errors are never on it.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<bool> {
    points
        .iter()
        .map(|&(c, e)| {
            e.is_finite() && !points.iter().any(|&(c2, e2)| e2.is_finite() && c2 <= c && e2 <= e && (c2 < c || e2 < e))
        })
        .collect()
}

/// Runs `case` for every combination; a run that fails (an unstable extreme) is kept as a
/// point with an infinite error and its message.
pub fn sweep(
    case: &Case,
    base: &CaseOptions,
    knobs: &Knobs,
    mut progress: impl FnMut(&TradeoffPoint),
) -> Vec<TradeoffPoint> {
    let mut points: Vec<TradeoffPoint> = Vec::new();
    for opts in combinations(base, knobs) {
        let label = |o: Option<String>| o.unwrap_or_else(|| "scene".into());
        let mut point = TradeoffPoint {
            kernel: label(opts.kernel.map(|k| format!("{k:?}"))),
            h_over_dx: label(opts.h_over_dx.map(|h| h.to_string())),
            spacing: opts.spacing.unwrap_or(f64::NAN),
            neighbors: label(opts.neighbors.map(|n| format!("{n:?}"))),
            precision: label(opts.precision.map(|p| format!("{p:?}"))),
            particles: 0,
            error: f64::INFINITY,
            wall_s: f64::NAN,
            particle_steps_per_s: 0.0,
            neighbor_bytes: 0,
            pass: false,
            pareto: false,
            failure: String::new(),
        };
        match run_case(case, &opts) {
            Ok(r) => {
                point.spacing = r.spacing;
                point.neighbors = match opts.neighbors {
                    Some(NeighborKind::Auto | NeighborKind::AutoWithin { .. }) => {
                        format!("Auto: {}", r.neighbor_strategy)
                    }
                    Some(k @ NeighborKind::StoredList { .. }) => format!("{k:?}"),
                    _ => r.neighbor_strategy.clone(),
                };
                point.particles = r.particles;
                point.error = r.error;
                point.wall_s = r.wall_s;
                point.particle_steps_per_s = r.particle_steps_per_s;
                point.neighbor_bytes = r.neighbor_bytes;
                point.pass = r.pass;
            }
            Err(e) => point.failure = e.to_string(),
        }
        progress(&point);
        points.push(point);
    }
    let front = pareto_front(&points.iter().map(|p| (p.wall_s, p.error)).collect::<Vec<_>>());
    for (p, on) in points.iter_mut().zip(front) {
        p.pareto = on;
    }
    points
}

/// A CSV field, quoted (RFC 4180) when it holds a comma or a quote.
fn field(s: &str) -> String {
    if s.contains(',') || s.contains('"') { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

/// The sweep as CSV, one row per run.
pub fn csv(points: &[TradeoffPoint]) -> String {
    let mut s = String::from(
        "kernel,h_over_dx,spacing,neighbors,precision,particles,error,wall_s,particle_steps_per_s,neighbor_bytes,pass,pareto,failure\n",
    );
    for p in points {
        s += &format!(
            "{},{},{},{},{},{},{:e},{},{:e},{},{},{},{}\n",
            field(&p.kernel),
            p.h_over_dx,
            p.spacing,
            field(&p.neighbors),
            p.precision,
            p.particles,
            p.error,
            p.wall_s,
            p.particle_steps_per_s,
            p.neighbor_bytes,
            p.pass,
            p.pareto,
            field(&p.failure)
        );
    }
    s
}

/// The sweep as a markdown table, the Pareto front marked ★.
pub fn markdown(points: &[TradeoffPoint]) -> String {
    let mut s = String::from(
        "| kernel | h/dx | dx (m) | neighbours | precision | particles | error | wall s | particle-steps/s | neighbour MB | pass | front |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for p in points {
        let error = if p.failure.is_empty() { format!("{:.3e}", p.error) } else { format!("failed: {}", p.failure) };
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.2} | {:.3e} | {:.2} | {} | {} |\n",
            p.kernel,
            p.h_over_dx,
            p.spacing,
            p.neighbors,
            p.precision,
            p.particles,
            error,
            p.wall_s,
            p.particle_steps_per_s,
            p.neighbor_bytes as f64 / 1e6,
            if p.pass { "yes" } else { "no" },
            if p.pareto { "★" } else { "" }
        );
    }
    s
}

/// Error against wall time on log–log axes (as log10 values), every run as a marker and the
/// Pareto front as a line.
pub fn plot(case: &str, points: &[TradeoffPoint]) -> Plot {
    let log = |p: &TradeoffPoint| (p.wall_s.max(1e-9).log10(), p.error.max(1e-16).log10());
    let ran: Vec<&TradeoffPoint> = points.iter().filter(|p| p.error.is_finite()).collect();
    let mut front: Vec<(f64, f64)> = ran.iter().filter(|p| p.pareto).map(|p| log(p)).collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    Plot {
        file: format!("tradeoff-{case}"),
        title: format!("{case}: error against stepping time"),
        x_label: "log10(wall time / s)".into(),
        y_label: "log10(error)".into(),
        series: vec![
            Series { name: "runs".into(), points: ran.iter().map(|p| log(p)).collect(), line: false, colour: 0 },
            Series { name: "Pareto front".into(), points: front, line: true, colour: 1 },
        ],
    }
}
