//! Pieces shared by the implicit pressure solvers: the compression, the summation
//! density (and its `Hybrid` copy), the velocity divergence over the step's pair cache, the
//! wall extrapolation, the automatic relaxation factor.

use crate::DensityEstimate;
use rayon::prelude::*;
use sph_core::{Neighborhood, PairCache, Sources};
use sph_kernels::SmoothingKernel;
use sph_kernels::prelude::*;

/// The parallel loops' minimum chunk length.
const CHUNK: usize = 4096;

/// The compression `max(ρ_a/ρ0 − 1, 0)` of a fluid particle: the measured density error of an
/// incompressible solver (expansion at a free surface is a kernel deficiency, not an error),
/// averaged over the fluid by [`crate::StepContext::owned_fluid_mean`].
pub fn compression<R: Real>(rho: R, rho0: f64) -> f64 {
    (rho.as_f64() / rho0 - 1.0).max(0.0)
}

/// The summation density an implicit solver keeps beside the store's `ρ` when it runs with
/// [`DensityEstimate::Hybrid`] (`ρ_a = max(Σ_b m_b W_ab, ρ*_a)`); with
/// [`DensityEstimate::Summation`] the store's `ρ` is the summation and no copy is kept.
pub(crate) struct HybridDensity<R> {
    rho_summation: Vec<R>,
}

impl<R: Real> HybridDensity<R> {
    /// No summation kept yet.
    pub(crate) fn new() -> Self {
        Self { rho_summation: Vec::new() }
    }
    /// The summation density `Σ_b m_b W_ab` of the last `prepare`, given the store's fluid
    /// `ρ` (which it is, under `Summation`).
    pub(crate) fn summation<'a>(&'a self, mode: DensityEstimate, rho_fluid: &'a [R]) -> &'a [R] {
        match mode {
            DensityEstimate::Summation => rho_fluid,
            DensityEstimate::Hybrid => &self.rho_summation,
        }
    }
    /// Where `prepare` writes `Σ_b m_b W_ab` for the `rho_fluid.len()` fluid particles: the
    /// store's `ρ` itself (`Summation`) or the kept copy (`Hybrid`).
    pub(crate) fn target<'a>(&'a mut self, mode: DensityEstimate, rho_fluid: &'a mut [R]) -> &'a mut [R] {
        match mode {
            DensityEstimate::Summation => rho_fluid,
            DensityEstimate::Hybrid => {
                self.rho_summation.resize(rho_fluid.len(), R::zero());
                &mut self.rho_summation
            }
        }
    }
    /// Once [`HybridDensity::target`] is filled: under `Hybrid`,
    /// `ρ_a ← max(Σ_b m_b W_ab, ρ_a)`, `ρ_a` holding the density the last solve predicted;
    /// nothing under `Summation`.
    pub(crate) fn combine(&self, mode: DensityEstimate, rho_fluid: &mut [R]) {
        if mode == DensityEstimate::Hybrid {
            let sum = &self.rho_summation;
            rho_fluid.par_iter_mut().zip(sum).with_min_len(CHUNK).for_each(|(r, s)| *r = r.max(*s));
        }
    }
}

/// `(Dρ/Dt)_a / ρ0 = Σ_b V_b (v_a − v_b)·∇W_ab` with rest volumes `V_b = m_b/ρ0`, over fluid
/// and wall neighbours (walls with their prescribed velocity), from the step's cached
/// `m_b ∇W_ab` (`inv_rho0 = 1/ρ0`): the continuity equation in the rest-volume form of
/// Bender & Koschier 2017 eq. 8. `finish(a, value)` maps it to the output.
pub(crate) fn velocity_divergence<V: SphVector>(
    pairs: &PairCache<V>,
    inv_rho0: V::Real,
    v: &[V],
    out: &mut [V::Real],
    finish: impl Fn(usize, V::Real) -> V::Real + Sync,
) {
    pairs.sweep(
        out,
        |a, _| (a, v[a], V::Real::zero()),
        |(_, v_a, d), b, mg| *d += (*v_a - v[b]).dot(*mg),
        |(a, _, d)| finish(a, d * inv_rho0),
    );
}

/// The error of a particle with residual `r` (compression) and stiffness `κ ≥ 0`: `|r|`
/// where it is under pressure, `max(r, 0)` where it is not (an expansion at zero pressure is
/// a free surface, not an error) — the residual of the complementarity conditions `κ ≥ 0`,
/// `r ≤ 0`, `κ r = 0`.
#[inline(always)]
pub(crate) fn complementarity<R: Real>(r: R, kappa: R) -> f64 {
    if kappa > R::zero() { r.abs().as_f64() } else { r.max(R::zero()).as_f64() }
}

/// The wall extrapolation of Adami, Hu & Adams 2012 (J. Comput. Phys. 231, eq. 27) for the
/// implicit solvers: each wall particle `w` with fluid neighbours `f` takes
/// `κ_w = max(Σ_f κ_f W_wf / Σ_f W_wf + head·h_w, 0)`, `h_w = g·Σ_f (x_w − x_f) W_wf / Σ_f W_wf`
/// the hydrostatic head (walls push, never pull). [`WallExtrapolation::update`] finds, once per
/// step, the walls with fluid neighbours (those in the fluid's pair table: the neighbourhood
/// is symmetric) and keeps their `W_wf` and Shepard weights; the iterations then sweep only
/// those (a tank has most of its wall particles out of the fluid's reach).
pub(crate) struct WallExtrapolation<R> {
    /// The number of fluid particles (the walls are the indices after them).
    n_fluid: usize,
    /// Scratch, per wall particle: its number of fluid neighbours, then where its next one
    /// goes in `fluid`.
    cursor: Vec<u32>,
    /// The wall particles with fluid neighbours, ascending.
    active: Vec<u32>,
    /// Scratch, per block of the fluid table: its pairs `(wall, fluid)` with a wall
    /// neighbour, in the table's order (found in parallel, block by block).
    wall_pairs: Vec<Vec<(u32, u32)>>,
    /// Scratch: the active walls' fluid neighbours (the fluid table transposed), wall by
    /// wall from `offsets`, in fluid index order.
    fluid: Vec<u32>,
    offsets: Vec<u32>,
    /// `(1/Σ_f W_wf, h_w)` of the active walls.
    weights: Vec<(R, R)>,
    /// The active walls' fluid neighbours with `W_wf`, at the step's positions.
    pairs: PairCache<R>,
    /// Scratch: the active walls' `Σ_f κ_f W_wf`.
    sums: Vec<R>,
}

impl<R: Real> WallExtrapolation<R> {
    pub(crate) fn new() -> Self {
        Self {
            n_fluid: 0,
            cursor: Vec::new(),
            wall_pairs: Vec::new(),
            active: Vec::new(),
            fluid: Vec::new(),
            offsets: Vec::new(),
            weights: Vec::new(),
            pairs: PairCache::new(),
            sums: Vec::new(),
        }
    }

    /// The weights at the current positions, `g` in the units of the extrapolated value per
    /// metre (`g` for DFSPH's κ, `ρ0 g` for a pressure), for the walls among the neighbours
    /// in `fluid_pairs` (the step's table of the fluid's pairs, all sources); keeps each
    /// one's `W_wf` for the step's extrapolations. The walls' fluid neighbours are the fluid
    /// table transposed (the neighbourhood is symmetric: `|r_fw| < κh` both ways), sorted by
    /// the ids `id`, so no wall is queried: the same pairs, in the same order, as a query of
    /// the walls' fluid neighbours would give.
    pub(crate) fn update<V: SphVector<Real = R>, K: Kernel, T: Copy + Send + Sync>(
        &mut self,
        nh: &Neighborhood<'_, V, K>,
        fluid_pairs: &PairCache<T>,
        id: &[u64],
        g: V,
    ) {
        let (n, len) = (nh.n_fluid(), nh.x().len());
        debug_assert_eq!(fluid_pairs.targets(), n, "the fluid's table (all sources) finds the walls in reach");
        self.n_fluid = n;
        // the fluid-wall pairs, block by block in parallel (most pairs are fluid-fluid)
        let blocks = fluid_pairs.blocks();
        if self.wall_pairs.len() < blocks {
            self.wall_pairs.resize_with(blocks, Vec::new);
        }
        self.wall_pairs[..blocks].par_iter_mut().enumerate().for_each(|(c, out)| {
            out.clear();
            out.extend(fluid_pairs.block_target_pairs(c).filter(|&(_, b)| b >= n).map(|(a, b)| (b as u32, a as u32)));
        });
        let wall_pairs = &self.wall_pairs[..blocks];
        let cursor = &mut self.cursor;
        cursor.clear();
        cursor.resize(len - n, 0);
        for &(w, _) in wall_pairs.iter().flatten() {
            cursor[w as usize - n] += 1;
        }
        self.active.clear();
        self.offsets.clear();
        self.offsets.push(0);
        let mut total = 0u32;
        for (k, c) in cursor.iter_mut().enumerate() {
            if *c > 0 {
                self.active.push((n + k) as u32);
                let count = *c;
                *c = total;
                total += count;
                self.offsets.push(total);
            }
        }
        self.fluid.resize(total as usize, 0);
        for &(w, a) in wall_pairs.iter().flatten() {
            let slot = &mut cursor[w as usize - n];
            self.fluid[*slot as usize] = a;
            *slot += 1;
        }
        let (active, offsets, fluid) = (&self.active, &self.offsets, &self.fluid);
        let (x, kernel, domain) = (nh.x(), nh.kernel(), nh.search().domain());
        let r_wf = |w: usize, f: usize| {
            let d = x[w] - x[f];
            domain.as_ref().map_or(d, |dom| dom.min_image(d))
        };
        self.weights.resize(active.len(), (R::zero(), R::zero()));
        self.pairs.fill(active.len(), &mut self.weights, |k, table| {
            let w = active[k] as usize;
            let start = table.len();
            table.extend(fluid[offsets[k] as usize..offsets[k + 1] as usize].iter().map(|&f| (f, R::zero())));
            // gathered in fluid index order, which is id order until the store is permuted (a
            // Morton reordering, exclusions): sorted only then
            let own = &mut table[start..];
            if !own.is_sorted_by_key(|&(f, _)| id[f as usize]) {
                own.sort_unstable_by_key(|&(f, _)| id[f as usize]);
            }
            let (mut sw, mut srw) = (R::zero(), V::ZERO);
            for (f, w_wf) in &mut table[start..] {
                let d = r_wf(w, *f as usize);
                *w_wf = kernel.w(d.length_squared().sqrt());
                sw += *w_wf;
                srw += d * *w_wf;
            }
            shepard_weights(sw, srw, g)
        });
        self.sums.resize(active.len(), R::zero());
    }

    /// As [`WallExtrapolation::update`], from a query of each wall in `walls` for its fluid
    /// neighbours (in id order, as the transposed table gives them: the same pairs and
    /// weights bit for bit), for a fluid table that holds a rank's own fluid only, whose
    /// transpose would miss the fluid copies near the rank's walls. Every wall in `walls` is
    /// kept (one without fluid neighbours extrapolates to 0, the value
    /// [`WallExtrapolation::clear`] gives it).
    pub(crate) fn update_queried<V: SphVector<Real = R>, K: Kernel>(
        &mut self,
        nh: &Neighborhood<'_, V, K>,
        walls: std::ops::Range<usize>,
        g: V,
    ) {
        self.n_fluid = nh.n_fluid();
        self.active.clear();
        self.active.extend(walls.map(|w| w as u32));
        let active = &self.active;
        self.weights.resize(active.len(), (R::zero(), R::zero()));
        self.pairs.build(
            nh,
            active.len(),
            |k| active[k] as usize,
            Sources::Fluid,
            &mut self.weights,
            |_| (R::zero(), V::ZERO),
            |(sw, srw), pair| {
                let w = pair.w();
                *sw += w;
                *srw += pair.r_ab * w;
                w
            },
            |(sw, srw)| shepard_weights(sw, srw, g),
        );
        self.sums.resize(active.len(), R::zero());
    }

    /// Sets every wall of `kappa` (`w ≥ n`) to 0, once per solve: the walls out of the
    /// fluid's reach keep it, as no fluid particle sees them and
    /// [`WallExtrapolation::extrapolate`] writes only the others.
    pub(crate) fn clear(kappa: &mut [R], n: usize) {
        kappa[n..].iter_mut().for_each(|k| *k = R::zero());
    }

    /// Writes the extrapolated walls into `kappa[w]` for the walls the fluid reaches; with
    /// `step`, `step[w]` gets each one's change (its share of a Jacobi increment).
    pub(crate) fn extrapolate(&mut self, kappa: &mut [R], head: R, step: Option<&mut [R]>) {
        let n = self.n_fluid;
        let (fluid, walls) = kappa.split_at_mut(n);
        let fluid: &[R] = fluid;
        self.pairs.sweep(&mut self.sums, |_, _| R::zero(), |s, f, w| *s += fluid[f] * *w, |s| s);
        let (weights, sums) = (&self.weights, &self.sums);
        let value = |k: usize| (sums[k] * weights[k].0 + head * weights[k].1).max(R::zero());
        match step {
            Some(step) => {
                for (k, &w) in self.active.iter().enumerate() {
                    let w = w as usize;
                    let new = value(k);
                    step[w] = new - walls[w - n];
                    walls[w - n] = new;
                }
            }
            None => {
                for (k, &w) in self.active.iter().enumerate() {
                    walls[w as usize - n] = value(k);
                }
            }
        }
    }
}

/// A wall's `(1/Σ_f W_wf, h_w)` from `sw = Σ_f W_wf` and `srw = Σ_f (x_w − x_f) W_wf`,
/// `h_w = g·srw/sw` (zeros without fluid neighbours): the one formula of both forms of
/// [`WallExtrapolation`]'s update, so that they agree bit for bit.
#[inline(always)]
fn shepard_weights<V: SphVector>(sw: V::Real, srw: V, g: V) -> (V::Real, V::Real) {
    if sw > V::Real::zero() {
        let inv = V::Real::one() / sw;
        (inv, g.dot(srw) * inv)
    } else {
        (V::Real::zero(), V::Real::zero())
    }
}

/// A spectral-radius estimate ρ for the Chebyshev acceleration, measured on the 3D dam break
/// (docs/performance.md, "Chebyshev acceleration"): on `scenes/dam_break_3d_dfsph.ron` with
/// the CFL step alone it cut DFSPH's iterations from 19.9 to 6.7 a step at 7 936 particles
/// (the fewest of the values tried; 0.9: 8.4, 0.97: 7.4) and from 31.1 to 9.6 at 31 250
/// (0.97 took 13% fewer: 8.4; 0.98: 8.9, 0.99: 11.1). The solvers do not use it unless asked
/// (`chebyshev: Some(ρ)`): it leaves noise in the pressure field and lets a column at rest
/// creep (docs/theory.md, "Chebyshev acceleration").
pub const CHEBYSHEV_RHO: f64 = 0.95;

/// Chebyshev semi-iterative acceleration of the solvers' projected Jacobi iteration (Golub
/// & Varga, Numer. Math. 3, 1961, the semi-iterative method; in the form Wang gives for
/// projective dynamics, "A Chebyshev Semi-Iterative Approach for Accelerating Projective and
/// Position-based Dynamics", ACM TOG 34(6), 2015, §4): with `x̂` the (projected) Jacobi
/// iterate from `x^k`,
///
/// `x^{k+1} = max(x^{k−1} + w_{k+1} (x̂ − x^{k−1}), 0)`,
/// `w_1 = 1`, `w_2 = 2/(2 − ρ²)`, `w_{k+1} = 4/(4 − ρ² w_k)`,
///
/// `ρ ∈ (0, 1)` the estimate of the Jacobi iteration's spectral radius. On a linear system
/// whose Jacobi iteration matrix has its spectrum in (−1, 1) the iteration converges for any
/// such ρ (the error in an eigenvector of eigenvalue μ is scaled by
/// `T_k(μ/ρ)/T_k(1/ρ)`, `T_k` the Chebyshev polynomial, which tends to zero for `|μ| < 1`),
/// fastest when ρ is the true radius; the projection onto `x ≥ 0` makes it a heuristic, as in
/// Wang's constraint projections. The stopping test is the solver's own, so a solve leaves a
/// density error within the same tolerance whatever ρ; ρ changes the number of iterations
/// (and how far below the tolerance the last one lands).
///
/// The price is noise in the pressure field. Measured: `sph validate hydrostatic-2d --quick
/// --solver dfsph` gives a pressure 1.8% (L2) off hydrostatic with plain Jacobi and 57% with
/// ρ = 0.95 (and max |v| 6.9e-2 m/s, over the case's 1% of √(gH)), while the time-averaged
/// pressure of a resting column stays within 1% (docs/theory.md, "Chebyshev acceleration",
/// with what is and is not known of the cause).
pub(crate) struct Chebyshev<R> {
    /// ρ; `None` leaves the Jacobi iteration plain.
    rho: Option<f64>,
    /// The last weight `w_k`.
    w: f64,
    /// `x^{k−1}` of every target.
    prev: Vec<R>,
}

impl<R: Real> Chebyshev<R> {
    /// No acceleration yet (see [`Chebyshev::start`]).
    pub(crate) fn new() -> Self {
        Self { rho: None, w: 1.0, prev: Vec::new() }
    }
    /// Starts a solve over `targets` unknowns with the estimate `rho` (`None`: no
    /// acceleration; the previous iterates are set by the first update, whose weight is 1).
    /// Panics unless `rho` is in (0, 1) (the weights are finite and > 1 only there).
    pub(crate) fn start(&mut self, targets: usize, rho: Option<f64>) {
        if let Some(r) = rho {
            assert!(r > 0.0 && r < 1.0, "the Chebyshev spectral-radius estimate {r} is not in (0, 1)");
            self.prev.resize(targets, R::zero());
        }
        self.rho = rho;
        self.w = 1.0;
    }
    /// The weight `w_{k+1}` of the update after `k` iterations (`k = 0` is the first update)
    /// and the previous iterates, or `None` without acceleration.
    pub(crate) fn weight(&mut self, k: u32) -> Option<(R, &mut [R])> {
        let rho = self.rho?;
        let r2 = rho * rho;
        self.w = match k {
            0 => 1.0,
            1 => 2.0 / (2.0 - r2),
            _ => 4.0 / (4.0 - r2 * self.w),
        };
        Some((R::of(self.w), &mut self.prev))
    }
}

/// One unknown's accelerated update (see [`Chebyshev`]): `x ← max(x_prev + w (x̂ − x_prev), 0)`
/// (`x ← x̂` when `w = 1`), `x_prev ← x`; returns the change of `x`. `hat ≥ 0`.
#[inline(always)]
pub(crate) fn accelerated<R: Real>(x: &mut R, prev: &mut R, hat: R, w: R) -> R {
    let new = if w == R::one() { hat } else { (*prev + w * (hat - *prev)).max(R::zero()) };
    let change = new - *x;
    *prev = *x;
    *x = new;
    change
}

/// The Jacobi relaxation factor for a scene: `ω = min(0.5, 1.5/λ_max)` with `λ_max` the
/// largest eigenvalue of the preconditioned system on the fluid's lattice
/// ([`SmoothingKernel::lattice_jacobi_bound`]), the spacing taken from the rest volume
/// `dx = (m/ρ0)^(1/d)` of the first fluid particle. The iteration converges for `ω λ_max < 2`;
/// 1.5 leaves room for disorder (ω λ_max = 2.1 diverged within a step on a 3D column at rest,
/// 1.47 held it). ω = 0.5 (IISPH's) where that is smaller, and for an empty fluid.
pub(crate) fn auto_omega<V: SphVector, K: Kernel>(kernel: &SmoothingKernel<V, K>, m: &[V::Real], rho0: f64) -> f64 {
    let Some(m0) = m.first() else { return 0.5 };
    let dx = (m0.as_f64() / rho0).powf(1.0 / V::DIM as f64);
    let lambda = kernel.lattice_jacobi_bound(dx);
    if lambda > 0.0 { (1.5 / lambda).min(0.5) } else { 0.5 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;
    use sph_kernels::WendlandC2;
    use sph_neighbors::{CellGrid, NeighborSearch};

    /// The walls' pairs taken from the fluid's table transposed are those a query of each
    /// wall's fluid neighbours gives, in the same (id) order: the weights, the heads and an
    /// extrapolation are bit-identical to the sums over the query, with ids in another order
    /// than the indices (as after a Morton reorder); and so is the extrapolation of
    /// [`WallExtrapolation::update_queried`] (a rank's form), over every wall.
    #[test]
    fn transposed_fluid_table_gives_the_walls_query_bit_identically() {
        let dx = 0.1;
        // fluid 0..n in a 12 × 10 block above a floor of 3 wall rows 30 wide, slightly shaken
        let mut x = Vec::new();
        for i in 0..120 {
            let (c, r) = ((i % 12) as f64, (i / 12) as f64);
            x.push(DVec2::new(c * dx + 0.003 * (i as f64 * 1.7).sin(), (r + 0.5) * dx + 0.002 * (i as f64).cos()));
        }
        let n = x.len();
        for i in 0..90 {
            x.push(DVec2::new((i % 30) as f64 * dx - 0.5, -((i / 30) as f64 + 0.5) * dx));
        }
        let len = x.len() as u64;
        let id: Vec<u64> = (0..len).map(|i| if (i as usize) < n { (i * 37) % n as u64 } else { i }).collect();
        let kernel = SmoothingKernel::new(WendlandC2, 1.3 * dx);
        let mut grid = CellGrid::new(kernel.support_radius(), None).unwrap();
        grid.update(&x, &id).unwrap();
        let nh = Neighborhood::new(&grid, &x, kernel, n);
        let mut fluid_pairs = PairCache::<()>::new();
        let mut unit = vec![(); n];
        fluid_pairs.build(&nh, n, |a| a, Sources::All, &mut unit, |_| (), |_, _| (), |_| ());
        let g = DVec2::new(0.0, -9.81);
        let mut walls = WallExtrapolation::new();
        walls.update(&nh, &fluid_pairs, &id, g);
        assert!(!walls.active.is_empty() && walls.active.len() < 90, "{} active walls", walls.active.len());
        // the same from a query of each active wall's fluid neighbours
        let mut want = vec![(0.0, 0.0); walls.active.len()];
        nh.reduce_pairs_at(
            &walls.active,
            Sources::Fluid,
            &mut want,
            |_| (0.0, DVec2::ZERO),
            |(sw, srw), pair| {
                *sw += pair.w();
                *srw += pair.r_ab * pair.w();
            },
            |(sw, srw): (f64, DVec2)| (1.0 / sw, g.dot(srw) * (1.0 / sw)),
        );
        assert_eq!(walls.weights, want);
        let mut kappa: Vec<f64> =
            (0..x.len()).map(|i| if i < n { 1.0 + (i as f64 * 0.3).sin() } else { 0.0 }).collect();
        // the queried form (a rank's walls, every one of them) extrapolates the same bits
        let mut queried = WallExtrapolation::new();
        queried.update_queried(&nh, n..x.len(), g);
        assert_eq!(queried.active.len(), 90);
        let mut kappa_queried = kappa.clone();
        queried.extrapolate(&mut kappa_queried, 2.0, None);
        walls.extrapolate(&mut kappa, 2.0, None);
        assert_eq!(
            kappa_queried.iter().map(|k| k.to_bits()).collect::<Vec<_>>(),
            kappa.iter().map(|k| k.to_bits()).collect::<Vec<_>>()
        );
        let mut sums = vec![0.0; walls.active.len()];
        let fluid_kappa = kappa[..n].to_vec();
        nh.reduce_pairs_at(
            &walls.active,
            Sources::Fluid,
            &mut sums,
            |_| 0.0,
            |s, pair| *s += fluid_kappa[pair.b] * pair.w(),
            |s| s,
        );
        for (k, &w) in walls.active.iter().enumerate() {
            let value = (sums[k] * want[k].0 + 2.0 * want[k].1).max(0.0);
            assert_eq!(kappa[w as usize].to_bits(), value.to_bits(), "wall {w}");
        }
    }

    /// Iterations of the projected Jacobi iteration `x ← max(x + D⁻¹(b − A x), 0)` on the 1D
    /// Poisson system `A = tridiag(−1, 2, −1)` (n = 60, `b = 1`: the solution is positive),
    /// until `‖b − A x‖∞ < 1e-8`, accelerated with `rho` or not; and the solution.
    fn poisson_jacobi(rho: Option<f64>) -> (u32, Vec<f64>) {
        let n = 60;
        let residual = |x: &[f64], i: usize| {
            let left = if i > 0 { x[i - 1] } else { 0.0 };
            let right = if i + 1 < n { x[i + 1] } else { 0.0 };
            1.0 - (2.0 * x[i] - left - right)
        };
        let (mut x, mut r) = (vec![0.0; n], vec![0.0; n]);
        let mut acc = Chebyshev::<f64>::new();
        acc.start(n, rho);
        for k in 0..100_000 {
            (0..n).for_each(|i| r[i] = residual(&x, i));
            if r.iter().all(|r| r.abs() < 1e-8) {
                return (k, x);
            }
            match acc.weight(k) {
                None => x.iter_mut().zip(&r).for_each(|(x, r)| *x = (*x + r / 2.0).max(0.0)),
                Some((w, prev)) => x.iter_mut().zip(&r).zip(prev).for_each(|((x, r), p)| {
                    accelerated(x, p, (*x + r / 2.0).max(0.0), w);
                }),
            }
        }
        panic!("no convergence");
    }

    /// Chebyshev's semi-iterative method (Golub & Varga 1961) with the Jacobi matrix's
    /// spectral radius `ρ = cos(π/(n+1))` solves the 1D Poisson system to the same solution
    /// as plain Jacobi in O(√κ) iterations instead of O(κ): the theory's rate
    /// `(1 − √(1 − ρ²))/ρ` per iteration against ρ gives ≈ 1/39 of Jacobi's iterations at n =
    /// 60; the test asks for fewer than a tenth. An underestimated ρ (0.95) still converges
    /// (the error of every mode with |μ| < 1 shrinks), more slowly. The weights tend to the
    /// fixed point `2/(1 + √(1 − ρ²))` of `w ← 4/(4 − ρ² w)`.
    #[test]
    fn chebyshev_acceleration_solves_the_poisson_system_in_a_tenth_of_the_iterations() {
        let rho = (std::f64::consts::PI / 61.0).cos();
        let (plain, x_plain) = poisson_jacobi(None);
        let (fast, x_fast) = poisson_jacobi(Some(rho));
        let (under, x_under) = poisson_jacobi(Some(0.95));
        assert!(fast * 10 < plain, "{fast} accelerated iterations against {plain}");
        assert!(under < plain && under > fast, "ρ = 0.95: {under} iterations ({fast}, {plain})");
        // the exact solution x_i = (i + 1)(n − i)/2
        for (i, ((a, b), c)) in x_plain.iter().zip(&x_fast).zip(&x_under).enumerate() {
            let exact = ((i + 1) * (60 - i)) as f64 / 2.0;
            for x in [a, b, c] {
                assert!((x - exact).abs() < 1e-5 * exact, "x_{i} = {x} against {exact}");
            }
        }
        let mut acc = Chebyshev::<f64>::new();
        acc.start(1, Some(0.9));
        let w: Vec<f64> = (0..60).map(|k| acc.weight(k).unwrap().0).collect();
        assert_eq!(w[0], 1.0);
        assert_eq!(w[1], 2.0 / (2.0 - 0.81));
        assert!((w[59] - 2.0 / (1.0 + (1.0f64 - 0.81).sqrt())).abs() < 1e-12, "{}", w[59]);
        acc.start(1, None);
        assert!(acc.weight(3).is_none(), "None switches the acceleration off");
    }

    /// A spectral-radius estimate outside (0, 1) is refused (the weights are finite and
    /// above 1 only inside).
    #[test]
    #[should_panic(expected = "not in (0, 1)")]
    fn a_chebyshev_estimate_of_one_is_refused() {
        Chebyshev::<f64>::new().start(1, Some(1.0));
    }

    #[test]
    #[should_panic(expected = "not in (0, 1)")]
    fn a_nan_chebyshev_estimate_is_refused() {
        Chebyshev::<f64>::new().start(1, Some(f64::NAN));
    }
}
