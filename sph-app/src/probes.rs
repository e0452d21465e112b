//! Probes: time series sampled during a run and written as CSV files in `OUT/probes/`.
//!
//! - `Point(name, at, fields)`: field values at a point, interpolated with the kernel and
//!   Shepard-normalised over the fluid, `A(r) = Σ_b V_b A_b W(r − r_b) / Σ_b V_b W(r − r_b)`
//!   (Monaghan 2005, Rep. Prog. Phys. 68, §2; the normalisation keeps a constant exact near
//!   a free surface); empty (NaN) where no fluid particle is within the support.
//! - `Line(name, from, to, points, fields)`: the same at `points` equally spaced points — a
//!   profile — one row per point and sample.
//! - `WaterHeight(name, at)`: the free-surface height above the horizontal position `at`
//!   (x in 2D, (x, y) in 3D): the highest point of the vertical line where the kernel sum
//!   `Σ_b V_b W` is at least 1/2, as the gauges of DualSPHysics' MeasureTool define it.
//! - `Front(name)`: the surge front, the largest x of any fluid particle.
//! - `WallForce(name)`: the pressure force of the fluid on the walls,
//!   `F = Σ_w Σ_a m_w m_a (p_a/ρ_a² + p_w/ρ_w²) ∇_a W_aw` — the reaction to the pressure force
//!   the walls exert on the fluid (the viscous part is not included).
//! - `Totals(name)`: kinetic energy `½ Σ m v²`, mass `Σ m` and momentum `Σ m v` of the fluid.
//! - `Solver(name)`: the implicit pressure solver's last step (density and divergence
//!   iterations and the mean errors they reached; the divergence columns are NaN for IISPH)
//!   and its mean iterations per step so far. Only with `pressure_solver: Dfsph(..)` or
//!   `Iisph(..)`.
//!
//! A sample is taken every `output.probe_interval` of simulated time (no step is shortened
//! for it). Each file is rewritten atomically at every frame and at the end.
//!
//! **Across ranks** (`mpirun`), each rank samples what it owns and the samples are reduced
//! to the values one process writes, bit for bit: a point is interpolated by the rank whose
//! part of the domain holds it (every neighbour of the point is there, owned or a halo copy,
//! and the sum runs in id order), the front and the water height's extent are global maxima
//! and minima, and the sums (`WallForce`, `Totals`) are exact sums ([`ExactSum`]) over the
//! owned particles — exact in one process too, so that their rounding does not depend on the
//! particles' order. Rank 0 writes the files.

use crate::build::SceneError;
use crate::output::write_atomic;
use serde::{Deserialize, Serialize};
use sph_core::ExactSum;
use sph_kernels::prelude::*;
use sph_neighbors::Neighbor;
use sph_physics::Simulation;
use std::path::{Path, PathBuf};

/// A probe declared in a scene (`probes: [...]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ProbeSpec {
    /// Field values at a point.
    Point {
        /// File name (without `.csv`).
        name: String,
        /// The point (m).
        at: Vec<f64>,
        /// Fields: `rho`, `p`, `v` (components), or any field of the store (`temperature`, …).
        fields: Vec<String>,
    },
    /// Field values along a segment.
    Line {
        /// File name.
        name: String,
        /// Start (m).
        from: Vec<f64>,
        /// End (m).
        to: Vec<f64>,
        /// Number of points (≥ 2).
        points: usize,
        /// Fields, as for `Point`.
        fields: Vec<String>,
    },
    /// Free-surface height above a horizontal position.
    WaterHeight {
        /// File name.
        name: String,
        /// x in 2D, (x, y) in 3D (m).
        at: Vec<f64>,
    },
    /// The largest x of the fluid.
    Front {
        /// File name.
        name: String,
    },
    /// The fluid's pressure force on the walls.
    WallForce {
        /// File name.
        name: String,
    },
    /// Kinetic energy, mass and momentum of the fluid.
    Totals {
        /// File name.
        name: String,
    },
    /// The implicit pressure solver's iterations and errors.
    Solver {
        /// File name.
        name: String,
    },
}

impl ProbeSpec {
    /// The probe's file name.
    pub fn name(&self) -> &str {
        match self {
            Self::Point { name, .. }
            | Self::Line { name, .. }
            | Self::WaterHeight { name, .. }
            | Self::Front { name }
            | Self::WallForce { name }
            | Self::Totals { name }
            | Self::Solver { name } => name,
        }
    }
}

/// Checks the probes against the scene's dimension (names, points, counts); field names are
/// checked when the store exists ([`Probes::new`]).
pub fn check_probes(probes: &[ProbeSpec], dim: usize, path: &str) -> Result<(), SceneError> {
    let bad = |i: usize, field: &str, message: String| {
        Err(SceneError::Invalid { path: path.into(), field: format!("probes[{i}].{field}"), message })
    };
    let mut names = std::collections::HashSet::new();
    for (i, p) in probes.iter().enumerate() {
        let name = p.name();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
            return bad(i, "name", format!("`{name}` must be a non-empty file name of letters, digits, `_` or `-`"));
        }
        if !names.insert(name.to_string()) {
            return bad(i, "name", format!("`{name}` names two probes"));
        }
        let point = |v: &Vec<f64>, n: usize| v.len() == n && v.iter().all(|x| x.is_finite());
        match p {
            ProbeSpec::Point { at, .. } if !point(at, dim) => {
                return bad(i, "at", format!("{at:?} must be {dim} finite coordinates"));
            }
            ProbeSpec::Line { from, .. } if !point(from, dim) => {
                return bad(i, "from", format!("{from:?} must be {dim} finite coordinates"));
            }
            ProbeSpec::Line { to, .. } if !point(to, dim) => {
                return bad(i, "to", format!("{to:?} must be {dim} finite coordinates"));
            }
            ProbeSpec::Line { points, .. } if *points < 2 => return bad(i, "points", format!("{points} must be ≥ 2")),
            ProbeSpec::WaterHeight { at, .. } if !point(at, dim - 1) => {
                return bad(i, "at", format!("{at:?} must be {} finite horizontal coordinates", dim - 1));
            }
            _ => {}
        }
    }
    Ok(())
}

/// One interpolated quantity: a named column and where its value comes from.
#[derive(Clone, Debug)]
enum Source {
    Rho,
    P,
    V(usize),
    Scalar(sph_core::ScalarField),
    Vector(sph_core::VectorField, usize),
}

/// The columns for the field names `fields` of a store with the given optional fields.
fn columns<V: SphVector>(
    p: &sph_core::Particles<V>,
    fields: &[String],
    path: &str,
    i: usize,
) -> Result<Vec<(String, Source)>, SceneError> {
    let axes = ["x", "y", "z"];
    let mut out = Vec::new();
    for (j, f) in fields.iter().enumerate() {
        match f.as_str() {
            "rho" => out.push(("rho".into(), Source::Rho)),
            "p" => out.push(("p".into(), Source::P)),
            "v" => out.extend((0..V::DIM).map(|k| (format!("v{}", axes[k]), Source::V(k)))),
            name => {
                if let Ok(h) = p.scalar_handle(name) {
                    out.push((name.into(), Source::Scalar(h)));
                } else if let Ok(h) = p.vector_handle(name) {
                    out.extend((0..V::DIM).map(|k| (format!("{name}_{}", axes[k]), Source::Vector(h, k))));
                } else {
                    let mut valid = vec!["rho".to_string(), "p".into(), "v".into()];
                    valid.extend(p.extra().scalar_names().map(String::from));
                    valid.extend(p.extra().vector_names().map(String::from));
                    return Err(SceneError::Invalid {
                        path: path.into(),
                        field: format!("probes[{i}].fields[{j}]"),
                        message: format!("`{name}` is not a field of this scene; valid: {}", valid.join(", ")),
                    });
                }
            }
        }
    }
    Ok(out)
}

/// `(Σ_b V_b W, Σ_b V_b W A_b for each column)` over the fluid neighbours of the point `at`.
fn kernel_sums<V: SphVector, K: Kernel>(
    sim: &Simulation<V, K>,
    at: V,
    cols: &[(String, Source)],
    buf: &mut Vec<Neighbor<V>>,
) -> (f64, Vec<f64>) {
    let p = sim.particles();
    let n = p.n_fluid();
    sim.search().neighbors_of_point(at, p.x(), buf);
    let mut sum = vec![0.0; cols.len()];
    let mut norm = 0.0;
    for nb in buf.iter().filter(|nb| (nb.j as usize) < n) {
        let b = nb.j as usize;
        let wv = (p.m()[b] / p.rho()[b] * sim.kernel().w(nb.r)).as_f64();
        norm += wv;
        for (s, (_, src)) in sum.iter_mut().zip(cols) {
            let value = match src {
                Source::Rho => p.rho()[b].as_f64(),
                Source::P => p.p()[b].as_f64(),
                Source::V(k) => p.v()[b].component(*k).as_f64(),
                Source::Scalar(h) => p.scalar(*h)[b].as_f64(),
                Source::Vector(h, k) => p.vector(*h)[b].component(*k).as_f64(),
            };
            *s += wv * value;
        }
    }
    (norm, sum)
}

/// The Shepard-normalised kernel interpolation of `cols` at `at`, or NaN without fluid within
/// the support.
fn interpolate<V: SphVector, K: Kernel>(
    sim: &Simulation<V, K>,
    at: V,
    cols: &[(String, Source)],
    buf: &mut Vec<Neighbor<V>>,
) -> Vec<f64> {
    let (norm, sum) = kernel_sums(sim, at, cols, buf);
    if norm > 0.0 { sum.iter().map(|s| s / norm).collect() } else { vec![f64::NAN; cols.len()] }
}

/// [`interpolate`] at each of `points`, each done by the rank that owns the point (all of
/// them in one process) and shared with every rank.
fn interpolate_owned<V: SphVector, K: Kernel>(
    sim: &mut Simulation<V, K>,
    points: &[V],
    cols: &[(String, Source)],
    buf: &mut Vec<Neighbor<V>>,
) -> Vec<Vec<f64>> {
    let own = |x: V| sim.halo().is_none_or(|h| h.owns_point(x));
    let local: Vec<Option<Vec<f64>>> = points.iter().map(|&x| own(x).then(|| interpolate(sim, x, cols, buf))).collect();
    let Some(halo) = sim.halo_mut() else { return local.into_iter().flatten().collect() };
    // per point: whether this rank owns it, then its values
    let mut words = Vec::with_capacity(points.len() * (1 + cols.len()));
    for v in &local {
        words.push(u64::from(v.is_some()));
        words.extend((0..cols.len()).map(|k| v.as_ref().map_or(0, |v| v[k].to_bits())));
    }
    let all = halo.all_gather(&words);
    (0..points.len())
        .map(|k| {
            let at = k * (1 + cols.len());
            let owner = all.iter().find(|w| w[at] == 1).expect("each point has one owner");
            owner[at + 1..at + 1 + cols.len()].iter().map(|&b| f64::from_bits(b)).collect()
        })
        .collect()
}

/// The largest `x` over the ranks (`x` itself in one process).
fn global_max<V: SphVector, K: Kernel>(sim: &mut Simulation<V, K>, x: f64) -> f64 {
    sim.halo_mut().map_or(x, |h| h.max(x))
}

/// Each of `sums` over the ranks, rounded once (exact: the same bits on any rank count).
fn global_sums<V: SphVector, K: Kernel>(sim: &mut Simulation<V, K>, sums: &[ExactSum]) -> Vec<f64> {
    match sim.halo_mut() {
        None => sums.iter().map(ExactSum::value).collect(),
        Some(h) => sums.iter().map(|s| sph_physics::distributed::global_sum(h, s, 0).0).collect(),
    }
}

fn vec_of<V: SphVector>(c: &[f64]) -> V {
    V::from_fn(|k| V::Real::of(c.get(k).copied().unwrap_or(0.0)))
}

/// A probe ready to sample: its spec, columns and rows so far.
struct Live {
    spec: ProbeSpec,
    cols: Vec<(String, Source)>,
    header: String,
    rows: String,
}

/// The probes of a run.
pub struct Probes {
    live: Vec<Live>,
    dir: Option<PathBuf>,
    interval: f64,
    next: f64,
}

impl Probes {
    /// Sets up `specs` for the store of `sim`, writing to `dir/probes/` (none: kept in memory).
    /// On resume, `resume_time` keeps the rows already on disk up to that time.
    pub fn new<V: SphVector, K: Kernel>(
        specs: &[ProbeSpec],
        sim: &Simulation<V, K>,
        dir: Option<&Path>,
        interval: f64,
        path: &str,
        resume_time: Option<f64>,
    ) -> Result<Self, SceneError> {
        let p = sim.particles();
        let axes = ["x", "y", "z"];
        let mut live = Vec::new();
        for (i, spec) in specs.iter().enumerate() {
            let (cols, header) = match spec {
                ProbeSpec::Point { fields, .. } => {
                    let cols = columns(p, fields, path, i)?;
                    let h =
                        std::iter::once("t".to_string()).chain(cols.iter().map(|c| c.0.clone())).collect::<Vec<_>>();
                    (cols, h.join(","))
                }
                ProbeSpec::Line { fields, .. } => {
                    let cols = columns(p, fields, path, i)?;
                    let mut h = vec!["t".to_string(), "point".into()];
                    h.extend(axes[..V::DIM].iter().map(|a| a.to_string()));
                    h.extend(cols.iter().map(|c| c.0.clone()));
                    (cols, h.join(","))
                }
                ProbeSpec::WaterHeight { .. } => (vec![], "t,height".into()),
                ProbeSpec::Front { .. } => (vec![], "t,front_x".into()),
                ProbeSpec::WallForce { .. } => (
                    vec![],
                    std::iter::once("t".to_string())
                        .chain(axes[..V::DIM].iter().map(|a| format!("f{a}")))
                        .collect::<Vec<_>>()
                        .join(","),
                ),
                ProbeSpec::Totals { .. } => {
                    let mut h = vec!["t".to_string(), "kinetic_energy".into(), "mass".into()];
                    h.extend(axes[..V::DIM].iter().map(|a| format!("momentum_{a}")));
                    (vec![], h.join(","))
                }
                ProbeSpec::Solver { .. } => {
                    if sim.pressure_solver().is_none() {
                        return Err(SceneError::Invalid {
                            path: path.into(),
                            field: format!("probes[{i}]"),
                            message: "`Solver` reads an implicit pressure solver, and this scene's \
                                      `pressure_solver` is `Wcsph`; valid with `Dfsph(..)` or `Iisph(..)`"
                                .into(),
                        });
                    }
                    let h = "t,steps,density_iterations,density_error,divergence_iterations,divergence_error,\
                             mean_density_iterations,mean_divergence_iterations";
                    (vec![], h.into())
                }
            };
            let mut rows = String::new();
            if let (Some(t_resume), Some(d)) = (resume_time, dir)
                && let Ok(text) = std::fs::read_to_string(d.join("probes").join(format!("{}.csv", spec.name())))
            {
                for line in text.lines().skip(1) {
                    let t: f64 = line.split(',').next().and_then(|t| t.parse().ok()).unwrap_or(f64::INFINITY);
                    if t <= t_resume {
                        rows.push_str(line);
                        rows.push('\n');
                    }
                }
            }
            live.push(Live { spec: spec.clone(), cols, header, rows });
        }
        if let Some(d) = dir
            && !live.is_empty()
        {
            std::fs::create_dir_all(d.join("probes"))
                .map_err(|source| SceneError::Io { path: d.join("probes").display().to_string(), source })?;
        }
        // without a resume the caller samples t = 0 itself
        let next = resume_time.map_or(interval, |t| ((t / interval).floor() + 1.0) * interval);
        Ok(Self { live, dir: dir.map(Path::to_path_buf), interval, next })
    }

    /// Samples every probe if the next sampling time is reached (collective across ranks:
    /// every rank calls it after each step).
    pub fn sample_if_due<V: SphVector, K: Kernel>(&mut self, sim: &mut Simulation<V, K>) {
        if self.live.is_empty() || sim.time() < self.next - 1e-12 {
            return;
        }
        self.next += self.interval;
        while self.next <= sim.time() {
            self.next += self.interval;
        }
        self.sample(sim);
    }

    /// Samples every probe now (collective across ranks).
    pub fn sample<V: SphVector, K: Kernel>(&mut self, sim: &mut Simulation<V, K>) {
        use std::fmt::Write as _;
        let t = sim.time();
        let mut buf = Vec::new();
        for live in &mut self.live {
            let row = &mut live.rows;
            match &live.spec {
                ProbeSpec::Point { at, .. } => {
                    let v = interpolate_owned(sim, &[vec_of::<V>(at)], &live.cols, &mut buf);
                    let _ = writeln!(row, "{t},{}", join(&v[0]));
                }
                ProbeSpec::Line { from, to, points, .. } => {
                    let at: Vec<Vec<f64>> = (0..*points)
                        .map(|k| {
                            let s = k as f64 / (*points - 1) as f64;
                            (0..V::DIM).map(|d| from[d] + s * (to[d] - from[d])).collect()
                        })
                        .collect();
                    let points: Vec<V> = at.iter().map(|c| vec_of::<V>(c)).collect();
                    let values = interpolate_owned(sim, &points, &live.cols, &mut buf);
                    for (k, (c, v)) in at.iter().zip(&values).enumerate() {
                        let _ = writeln!(row, "{t},{k},{},{}", join(c), join(v));
                    }
                }
                ProbeSpec::WaterHeight { at, .. } => {
                    let _ = writeln!(row, "{t},{}", water_height(sim, at, &mut buf));
                }
                ProbeSpec::Front { .. } => {
                    let p = sim.particles();
                    let front = (0..p.n_fluid())
                        .filter(|&a| sim.is_owned(a))
                        .map(|a| p.x()[a].component(0).as_f64())
                        .fold(f64::NEG_INFINITY, f64::max);
                    let front = global_max(sim, front);
                    let _ = writeln!(row, "{t},{front}");
                }
                ProbeSpec::WallForce { .. } => {
                    let _ = writeln!(row, "{t},{}", join(&wall_force(sim, &mut buf)));
                }
                ProbeSpec::Totals { .. } => {
                    let p = sim.particles();
                    // kinetic energy, mass, momentum components
                    let mut sums = vec![ExactSum::new(); 2 + V::DIM];
                    for a in (0..p.n_fluid()).filter(|&a| sim.is_owned(a)) {
                        let (m, v) = (p.m()[a].as_f64(), p.v()[a]);
                        sums[0].add(0.5 * m * v.length_squared().as_f64());
                        sums[1].add(m);
                        for d in 0..V::DIM {
                            sums[2 + d].add(m * v.component(d).as_f64());
                        }
                    }
                    let s = global_sums(sim, &sums);
                    let _ = writeln!(row, "{t},{},{},{}", s[0], s[1], join(&s[2..]));
                }
                ProbeSpec::Solver { .. } => {
                    // the solver's iterations and errors are global already
                    let s = sim.solver_totals();
                    let (d, v) = (s.last_density, s.last_divergence);
                    let (vi, ve) = v.map_or((f64::NAN, f64::NAN), |v| (f64::from(v.iterations), v.error));
                    let (md, mv) = (s.mean_density_iterations(), s.mean_divergence_iterations());
                    let _ = writeln!(row, "{t},{},{},{},{vi},{ve},{md},{mv}", s.steps, d.iterations, d.error);
                }
            }
        }
    }

    /// Rewrites every probe file (atomically).
    pub fn flush(&self) -> Result<(), SceneError> {
        let Some(dir) = &self.dir else { return Ok(()) };
        for live in &self.live {
            let path = dir.join("probes").join(format!("{}.csv", live.spec.name()));
            let text = format!("{}\n{}", live.header, live.rows);
            write_atomic(&path, text.as_bytes())
                .map_err(|source| SceneError::Io { path: path.display().to_string(), source })?;
        }
        Ok(())
    }

    /// The CSV text of probe `name` (header and rows), as it would be written.
    pub fn csv(&self, name: &str) -> Option<String> {
        self.live.iter().find(|l| l.spec.name() == name).map(|l| format!("{}\n{}", l.header, l.rows))
    }
}

fn join(v: &[f64]) -> String {
    v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(",")
}

/// The highest point above `at` where `Σ_b V_b W ≥ 1/2`, scanned in steps of h/4 from the
/// lowest to above the highest fluid particle; NaN where the column holds no fluid. Across
/// ranks, each point of the scan is tested by its owner.
fn water_height<V: SphVector, K: Kernel>(sim: &mut Simulation<V, K>, at: &[f64], buf: &mut Vec<Neighbor<V>>) -> f64 {
    let p = sim.particles();
    let up = V::DIM - 1;
    let (lo, hi) = (0..p.n_fluid())
        .filter(|&a| sim.is_owned(a))
        .map(|a| p.x()[a].component(up).as_f64())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| (a.min(y), b.max(y)));
    let (lo, hi) = (-global_max(sim, -lo), global_max(sim, hi));
    if lo > hi {
        return f64::NAN;
    }
    let h = sim.kernel().h().as_f64();
    let step = 0.25 * h;
    let mut best = f64::NEG_INFINITY;
    let mut z = lo - 2.0 * h;
    while z <= hi + 2.0 * h {
        let mut c: Vec<f64> = at.to_vec();
        c.push(z);
        let x = vec_of::<V>(&c);
        if sim.halo().is_none_or(|h| h.owns_point(x)) && kernel_sums(sim, x, &[], buf).0 >= 0.5 {
            best = z;
        }
        z += step;
    }
    let best = global_max(sim, best);
    if best == f64::NEG_INFINITY { f64::NAN } else { best }
}

/// `Σ_w Σ_a m_w m_a (p_a/ρ_a² + p_w/ρ_w²) ∇_a W_aw` over fluid particles `a` and their wall
/// neighbours `w`: the pressure force of the fluid on the walls, summed exactly over the
/// (owned) fluid.
fn wall_force<V: SphVector, K: Kernel>(sim: &mut Simulation<V, K>, buf: &mut Vec<Neighbor<V>>) -> Vec<f64> {
    let p = sim.particles();
    let n = p.n_fluid();
    let mut f = vec![ExactSum::new(); V::DIM];
    for a in (0..n).filter(|&a| sim.is_owned(a)) {
        sim.search().neighbors(a, p.x(), buf);
        for nb in buf.iter().filter(|nb| nb.j as usize >= n) {
            let w = nb.j as usize;
            let pa = p.p()[a] / (p.rho()[a] * p.rho()[a]);
            let pw = p.p()[w] / (p.rho()[w] * p.rho()[w]);
            let pair = sim.kernel().grad_w(nb.r_ab, nb.r) * (p.m()[a] * p.m()[w] * (pa + pw));
            for (d, s) in f.iter_mut().enumerate() {
                s.add(pair.component(d).as_f64());
            }
        }
    }
    global_sums(sim, &f)
}
