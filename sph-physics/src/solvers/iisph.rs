//! Implicit incompressible SPH (Ihmsen et al. 2014).

use super::common::{Chebyshev, HybridDensity, WallExtrapolation, accelerated, auto_omega, complementarity};
use crate::{DensityEstimate, PressureSolver, SolveReport, SolverTolerances, StepContext};
use rayon::prelude::*;
use sph_core::{PairCache, Particles, Sources};
use sph_kernels::prelude::*;

/// Per fluid particle: `(g_f, g_w, Σ_{b fluid} m_b |∇W_ab|²)`.
type Geometry<V> = (V, V, <V as SphVector>::Real);

/// Implicit incompressible SPH (Ihmsen, Cornelis, Solenthaler, Horvath & Teschner,
/// "Implicit Incompressible SPH", IEEE TVCG 20(3), 2014), in the form of the SPH tutorial of
/// Koschier, Bender, Solenthaler & Teschner (Eurographics 2019, §4.2): the pressure Poisson
/// equation `Δt² Σ_b m_b (a^p_a − a^p_b)·∇W_ab = ρ0 − ρ*_a`, with the symmetric pressure
/// acceleration `a^p_a = −Σ_b m_b (p_a/ρ_a² + p_b/ρ_b²) ∇W_ab` (walls: `p_b/ρ_b²` replaced by
/// `p_w/ρ_a²`, the wall pressure extrapolated from the fluid each iteration as in Adami, Hu &
/// Adams 2012, eq. 27: `p_w = max(Σ_f p_f W_wf/Σ_f W_wf + ρ0 g·Σ_f (x_w − x_f) W_wf/Σ_f W_wf, 0)`)
/// and the advected density `ρ*_a = ρ_a + Δt Σ_b m_b (v*_a − v*_b)·∇W_ab`,
/// solved by relaxed Jacobi:
///
/// `p_a ← max(p_a + ω (ρ0 − ρ*_a − (Ap)_a) / a_aa, 0)`,
/// `a_aa = −(Δt²/ρ_a²) ((g_f + 2 g_w)·(g_f + g_w) + m_a Σ_{b fluid} m_b |∇W_ab|²)`, `g_f`, `g_w`
/// the sums of `m_b ∇W_ab` over fluid and wall neighbours,
///
/// `ω` from [`Iisph::omega`] (by default `min(0.5, 1.5/λ_max)`, as DFSPH), warm-started from
/// half the last step's pressure, until the mean density error
/// `e_a = (Ap)_a − (ρ0 − ρ*_a)` (its size `|e_a|/ρ0` where `p_a > 0`, the compression
/// `max(e_a, 0)/ρ0` where `p_a = 0`) is below `max_density_error`. Then `v ← v* + Δt a^p`.
/// Wall particles stand in with their rest mass `m_b = ρ0 V_b`.
pub struct Iisph<V: SphVector> {
    tolerances: SolverTolerances,
    /// The relaxation factor ω; `None` (the default) picks it from the kernel and the spacing
    /// on the first step, as [`super::Dfsph::omega`] (0.5 in 2D at `h/dx = 1.3`, 0.36 in 3D).
    pub omega: Option<f64>,
    /// The Chebyshev acceleration of the Jacobi iteration, as [`super::Dfsph::chebyshev`]
    /// (`None`, the default: plain; read at the start of every solve).
    pub chebyshev: Option<f64>,
    /// Where `ρ_a` comes from ([`DensityEstimate`]; by default the larger of the summation
    /// density and the density the last solve predicted,
    /// `ρ* + Δt² Σ_b m_b (a^p_a − a^p_b)·∇W_ab`).
    pub density: DensityEstimate,
    /// The summation density of the last `prepare` (with [`DensityEstimate::Hybrid`]).
    rho_summation: HybridDensity<V::Real>,
    /// The step's pairs with `m_b ∇W_ab`, built in the summation-density sweep of `prepare`
    /// and read by the source sweep and every iteration.
    pairs: PairCache<V>,
    /// Per fluid particle, from the same sweep: `g_f`, `g_w` (the sums of `m_b ∇W_ab` over
    /// fluid and wall neighbours) and `Σ_{b fluid} m_b |∇W_ab|²`, for the diagonal.
    geometry: Vec<Geometry<V>>,
    /// Scratch: the summation density with the geometry, as the sweep returns them.
    prep: Vec<(V::Real, Geometry<V>)>,
    /// Scratch: the source `ρ0 − ρ*_a` and the diagonal `a_aa`.
    source_diag: Vec<(V::Real, V::Real)>,
    /// Scratch: `p_a/ρ_a²`.
    q: Vec<V::Real>,
    /// Scratch: the pressure acceleration.
    ap: Vec<V>,
    /// Scratch: `(Ap)_a`.
    ap_div: Vec<V::Real>,
    /// The walls' pressure extrapolation from the fluid, updated each step.
    walls: WallExtrapolation<V::Real>,
    /// The Chebyshev weights and previous pressures of the solve under way.
    acceleration: Chebyshev<V::Real>,
}

impl<V: SphVector> Iisph<V> {
    /// IISPH with the given tolerances and the automatic ω.
    pub fn new(tolerances: SolverTolerances) -> Self {
        Self {
            tolerances,
            omega: None,
            chebyshev: None,
            density: DensityEstimate::default(),
            rho_summation: HybridDensity::new(),
            pairs: PairCache::new(),
            geometry: Vec::new(),
            prep: Vec::new(),
            source_diag: Vec::new(),
            q: Vec::new(),
            ap: Vec::new(),
            ap_div: Vec::new(),
            walls: WallExtrapolation::new(),
            acceleration: Chebyshev::new(),
        }
    }
}

impl<V: SphVector, K: Kernel> PressureSolver<V, K> for Iisph<V> {
    fn name(&self) -> &'static str {
        "iisph"
    }
    fn tolerances(&self) -> &SolverTolerances {
        &self.tolerances
    }
    fn summation_density<'a>(&'a self, particles: &'a Particles<V>) -> &'a [V::Real] {
        self.rho_summation.summation(self.density, &particles.rho()[..particles.n_fluid()])
    }
    fn pair_gradients(&self) -> Option<&PairCache<V>> {
        Some(&self.pairs)
    }

    fn prepare(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) -> Option<SolveReport> {
        let f = particles.fields_mut();
        let nh = ctx.neighborhood(f.x, f.n_fluid);
        let n = f.n_fluid;
        // the targets: the fluid, or a rank's own fluid (the copies take their originals'
        // values after every sweep)
        let nt = ctx.fluid_targets(n).end;
        let m: &[V::Real] = f.m;
        let zero = V::Real::zero();
        // ρ_a = Σ_b m_b W_ab (Monaghan 1992 eq. 2.7, the walls with their rest mass) and the
        // diagonal's geometry, one sweep; m_b ∇W_ab is kept for the step (the positions stay
        // put until the projection has moved the particles)
        self.prep.resize(nt, (zero, (V::ZERO, V::ZERO, zero)));
        self.pairs.build(
            &nh,
            nt,
            |a| a,
            Sources::All,
            &mut self.prep,
            |_| (zero, V::ZERO, V::ZERO, zero),
            |(rho, gf, gw, s2), pair| {
                let mb = m[pair.b];
                *rho += mb * pair.w();
                let grad = pair.grad_w();
                if pair.b < n {
                    *gf += grad * mb;
                    *s2 += mb * grad.length_squared();
                } else {
                    *gw += grad * mb;
                }
                grad * mb
            },
            |(rho, gf, gw, s2)| (rho, (gf, gw, s2)),
        );
        self.geometry.resize(nt, (V::ZERO, V::ZERO, zero));
        let rho_out = &mut self.rho_summation.target(self.density, &mut f.rho[..n])[..nt];
        rho_out
            .par_iter_mut()
            .zip(&mut self.geometry)
            .zip(&self.prep)
            .with_min_len(4096)
            .for_each(|((rho, geometry), p)| (*rho, *geometry) = *p);
        self.rho_summation.combine(self.density, &mut f.rho[..n]);
        // across ranks: the copies' densities are their originals' (a copy near the halo's
        // edge misses neighbours)
        ctx.refresh_reals(&mut [&mut f.rho[..n]]);
        // the walls' weights, their heads in pressure units (ρ0 g·r)
        let g = ctx.gravity * V::Real::of(ctx.material.rho0);
        if nt == n {
            self.walls.update(&nh, &self.pairs, f.id, g);
        } else {
            // a rank's own walls: the own fluid's table misses their fluid copies
            self.walls.update_queried(&nh, ctx.wall_targets(n, f.x.len()), g);
        }
        None
    }

    fn project(
        &mut self,
        ctx: &StepContext<'_, V, K>,
        particles: &mut Particles<V>,
        max_density_error: f64,
    ) -> SolveReport {
        let rho0 = ctx.material.rho0;
        let dt = V::Real::of(ctx.dt);
        let dt2 = dt * dt;
        let zero = V::Real::zero();
        let omega =
            *self.omega.get_or_insert_with(|| auto_omega(&ctx.kernel, &particles.m()[..particles.n_fluid()], rho0));
        let omega = V::Real::of(omega);
        let f = particles.fields_mut();
        let n = f.n_fluid;
        let (m, rho, id): (&[V::Real], &[V::Real], &[u64]) = (f.m, f.rho, f.id);
        let v: &[V] = f.v;
        // the targets of the pair table (see `prepare`); `q` and `a^p` are read for every
        // fluid neighbour, the copies' taken from their originals
        let nt = self.pairs.targets();
        self.source_diag.resize(nt, (zero, zero));
        self.q.resize(n, zero);
        self.ap.resize(n, V::ZERO);
        self.ap_div.resize(nt, zero);
        let r0 = V::Real::of(rho0);
        // the source ρ0 − ρ*_a, ρ*_a = ρ_a + Δt Σ_b (v*_a − v*_b)·m_b ∇W_ab, and the diagonal
        let geometry = &self.geometry;
        self.pairs.sweep(
            &mut self.source_diag,
            |a, _| (a, zero),
            |(a, d), b, gm| *d += (v[*a] - v[b]).dot(*gm),
            |(a, d)| {
                let source = r0 - (rho[a] + dt * d);
                // the walls mirror p_a, so p_a acts on them twice
                let (gf, gw, s2) = geometry[a];
                let s2 = m[a] * s2;
                let sum = ((gf + gw * V::Real::of(2.0)).dot(gf + gw) + s2).max(s2);
                let diag = -(dt2 / (rho[a] * rho[a])) * sum;
                (source, diag)
            },
        );
        // warm start: half the last step's pressure
        let p = &mut f.p[..];
        p[..n].par_iter_mut().with_min_len(4096).for_each(|p| *p = (*p * V::Real::of(0.5)).max(zero));
        WallExtrapolation::clear(p, n);
        let eta = max_density_error;
        let acc = &mut self.acceleration;
        acc.start(nt, self.chebyshev);
        let mut iterations = 0;
        let mut error;
        loop {
            // across ranks, each sweep reads its neighbours' values, the copies' taken from
            // their originals: the fluid's pressures for the walls' extrapolation (after the
            // warm start, which halves every copy as its original, they are already), the
            // walls' (and the fluid's) for a^p, then a^p for (Ap)
            if iterations > 0 {
                ctx.refresh_reals(&mut [&mut *p]);
            }
            self.walls.extrapolate(p, V::Real::one(), None);
            ctx.refresh_reals(&mut [&mut *p]);
            self.q
                .par_iter_mut()
                .zip(&p[..n])
                .zip(&rho[..n])
                .with_min_len(4096)
                .for_each(|((q, p), r)| *q = *p / (*r * *r));
            let (q, pr) = (&self.q, &*p);
            // a^p_a = −Σ_b m_b (p_a/ρ_a² + p_b/ρ_b²) ∇W_ab, the walls with p_b/ρ_a²
            self.pairs.sweep(
                &mut self.ap[..nt],
                |a, _| (a, V::ZERO),
                |(a, acc), b, gm| {
                    let s = if b < n { q[*a] + q[b] } else { q[*a] + pr[b] / (rho[*a] * rho[*a]) };
                    *acc -= *gm * s;
                },
                |(_, acc)| acc,
            );
            ctx.refresh_vectors(&mut self.ap);
            let ap = &self.ap;
            // (Ap)_a / Δt² = Σ_b m_b (a^p_a − a^p_b)·∇W_ab, the walls still
            self.pairs.sweep(
                &mut self.ap_div,
                |a, _| (a, zero),
                |(a, acc), b, gm| {
                    let rel = if b < n { ap[*a] - ap[b] } else { ap[*a] };
                    *acc += rel.dot(*gm);
                },
                |(_, acc)| acc,
            );
            self.ap_div.par_iter_mut().with_min_len(4096).for_each(|x| *x *= dt2);
            let (sd, apd, pr) = (&self.source_diag, &self.ap_div, &*p);
            error = ctx.owned_fluid_mean(n, id, |a| complementarity(apd[a] - sd[a].0, pr[a])) / rho0;
            let done = error <= eta && iterations >= self.tolerances.min_iterations;
            if done || iterations >= self.tolerances.max_iterations {
                break;
            }
            // p ← max(p + ω (s − Ap)/a_aa, 0), accelerated
            let hat = |p: V::Real, s: V::Real, d: V::Real, ap: V::Real| {
                if d < zero { (p + omega * (s - ap) / d).max(zero) } else { zero }
            };
            match acc.weight(iterations) {
                None => p[..nt].par_iter_mut().zip(sd).zip(apd).with_min_len(4096).for_each(|((p, (s, d)), ap)| {
                    *p = hat(*p, *s, *d, *ap);
                }),
                Some((w, prev)) => p[..nt].par_iter_mut().zip(sd).zip(apd).zip(prev).with_min_len(4096).for_each(
                    |(((p, (s, d)), ap), pp)| {
                        let h = hat(*p, *s, *d, *ap);
                        accelerated(p, pp, h, w);
                    },
                ),
            }
            iterations += 1;
        }
        // v = v* + Δt a^p, a^p from the last p
        f.v[..nt].par_iter_mut().zip(&self.ap).with_min_len(4096).for_each(|(v, a)| *v += *a * dt);
        // the copies move as their originals
        ctx.refresh_vectors(f.v);
        if self.density == DensityEstimate::Hybrid {
            // ρ^{n+1} = ρ* + (Ap) = ρ0 + e, e the residual of the pressure the step moves with
            let (sd, apd) = (&self.source_diag, &self.ap_div);
            f.rho[..nt].par_iter_mut().zip(sd).zip(apd).with_min_len(4096).for_each(|((rho, (s, _)), ap)| {
                *rho = r0 + (*ap - *s);
            });
        }
        SolveReport { iterations, error }
    }
}
