//! Divergence-free SPH (Bender & Koschier 2015, 2017).

use super::common::{
    Chebyshev, HybridDensity, WallExtrapolation, accelerated, auto_omega, complementarity, velocity_divergence,
};
use crate::{Access, DensityEstimate, FieldUse, PressureSolver, SolveReport, SolverTolerances, StepContext};
use rayon::prelude::*;
use sph_core::{FieldError, PairCache, Particles, ScalarField, Sources};
use sph_kernels::prelude::*;

/// The DFSPH stiffness factor `α_a` (field, per fluid particle).
pub const DFSPH_ALPHA: &str = "dfsph_alpha";
/// The constant-density solve's `κ_a` of the last step, its warm start (field).
pub const DFSPH_KAPPA: &str = "dfsph_kappa";
/// The divergence solve's `κ^v_a` of the last step, its warm start (field).
pub const DFSPH_KAPPA_V: &str = "dfsph_kappa_v";

/// Divergence-free SPH (Bender & Koschier, "Divergence-Free SPH for Incompressible and
/// Viscous Fluids", IEEE TVCG 23(3), 2017; SCA 2015): two pressure solves per step, each a
/// Jacobi iteration on the per-particle stiffness `κ_a` with the pressure acceleration
/// `a^p_a = −Σ_b V_b (κ_a + κ_b) ∇W_ab`, rest volumes `V_b = m_b/ρ0`. Wall particles (filled
/// layers of the fluid's lattice) carry their own κ, extrapolated from their fluid neighbours
/// each iteration as the wall pressure of Adami, Hu & Adams 2012 (J. Comput. Phys. 231,
/// eq. 27), `κ_w = max(Σ_f κ_f W_wf / Σ_f W_wf + g·Σ_f (x_w − x_f) W_wf / Σ_f W_wf, 0)`, the
/// hydrostatic head in the density solve only. (Extrapolating per pair from `κ_a` alone, as in
/// Band et al. 2018, pushed the free-surface particles beside a side wall into the wall, and
/// mirroring `κ_w = κ_a` lets the wall layer slide down the wall: both blew a 3D column at
/// rest up within 0.3 s, measured; with this model it moved at most 0.1 m/s at 0.3 s.)
///
/// - the **constant-density solve** (eq. 12) after the non-pressure kick: the predicted
///   density ratio `ρ*_a/ρ0 = ρ_a/ρ0 + Δt Σ_b V_b (v_a − v_b)·∇W_ab`, then
///   `κ_a ← max(κ_a + (ρ*_a/ρ0 − 1) α_a / Δt², 0)` and `v_a ← v_a + Δt a^p_a` with the
///   change of κ, until the mean error (`|ρ*/ρ0 − 1|` where `κ > 0`, the compression
///   `max(ρ*/ρ0 − 1, 0)` where `κ = 0`) is below `max_density_error`;
/// - the **divergence solve** (eq. 9) at the new positions:
///   `κ^v_a ← max(κ^v_a + (Dρ_a/Dt)/ρ0 α_a / Δt, 0)` with the same update, until the mean of
///   the same error of `(Dρ/Dt) Δt/ρ0` is below `max_divergence_error`.
///
/// κ is kept non-negative (a free surface pulls nothing), so the iteration is a projected
/// Jacobi step, like IISPH's clamped pressure; the residual itself is not clamped, so a
/// stiffness that overshoots (or a warm start that is too strong) comes down again. Particles
/// with fewer than [`Dfsph::min_neighbors`] neighbours (spray) are left out of the divergence
/// solve, as in SPlisHSPlasH.
///
/// The factor `α_a = 1 / ((g_f + 2 g_w)·(g_f + g_w) + Σ_{b fluid} |V_b ∇W_ab|²)`, with
/// `g_f`, `g_w` the sums of `V_b ∇W_ab` over fluid and wall neighbours (eq. 11 with the walls
/// mirrored, an upper bound of the diagonal with extrapolated walls), is the inverse diagonal
/// of the pressure Poisson system. Each solve starts from half the previous step's κ (warm
/// start, §4: a full warm start let κ drift in the modes the symmetric pressure gradient does
/// not see, measured in a resting column) and relaxes with [`Dfsph::omega`], by default
/// `min(0.5, 1.5/λ_max)` from the lattice spectrum of the system
/// ([`sph_kernels::SmoothingKernel::lattice_jacobi_bound`]: Jacobi diverges for
/// `ω λ_max > 2`, and λ_max is 2.6 in 2D but 4.2 in 3D at `h/dx = 1.3`). The pressure
/// written to `p` is `p_a = κ_a ρ_a²/ρ0`, which makes `a^p` the symmetric SPH pressure force
/// `−Σ m_b (p_a/ρ_a² + p_b/ρ_b²) ∇W_ab`; the walls get `p_w = κ_w ρ0`.
pub struct Dfsph<V: SphVector> {
    tolerances: SolverTolerances,
    /// Whether the divergence solve runs (true).
    pub divergence_solve: bool,
    /// Particles with fewer neighbours than this are left out of the divergence solve.
    pub min_neighbors: u32,
    /// The Jacobi relaxation factor ω of both solves, `κ ← max(κ + ω r α / Δt², 0)`; `None`
    /// (the default) picks it from the kernel and the spacing on the first step
    /// (`min(0.5, 1.5/λ_max)`, see [`sph_kernels::SmoothingKernel::lattice_jacobi_bound`]:
    /// 0.5 in 2D at `h/dx = 1.3`, 0.36 in 3D).
    pub omega: Option<f64>,
    /// The spectral-radius estimate ρ in (0, 1) of the Chebyshev acceleration of both solves
    /// (`None`, the default: plain projected Jacobi); read at the start of every solve, and a
    /// value outside (0, 1) panics there. [`super::CHEBYSHEV_RHO`] cut the iterations 3× on
    /// the 3D dam break, at the price of noise in the pressure field (docs/theory.md,
    /// "Chebyshev acceleration").
    pub chebyshev: Option<f64>,
    /// Where `ρ_a` comes from ([`DensityEstimate`]; by default the larger of the summation
    /// density and the `ρ*` the last constant-density solve predicted).
    pub density: DensityEstimate,
    handles: Option<[ScalarField; 3]>,
    /// Scratch: the residual of each fluid particle, then its κ increment (the walls'
    /// increments after the fluid's).
    kappa_step: Vec<V::Real>,
    /// The Chebyshev weights and previous iterates of the solve under way.
    acceleration: Chebyshev<V::Real>,
    /// The walls' extrapolation from the fluid, updated each step.
    walls: WallExtrapolation<V::Real>,
    /// Scratch: neighbour counts from the last `prepare`.
    neighbors: Vec<u32>,
    /// The step's fluid pairs with `m_b ∇W_ab` (`ρ0 V_b ∇W_ab`), built in the factor sweep
    /// and read by every iteration of both solves (and lent to the step's plugins:
    /// [`PressureSolver::pair_gradients`]).
    pairs: PairCache<V>,
    /// Scratch: `(α_a, neighbour count, Σ_b m_b W_ab)` from the factor sweep.
    prep: Vec<(V::Real, u32, V::Real)>,
    /// The summation density of the last `prepare` (with [`DensityEstimate::Hybrid`]).
    rho_summation: HybridDensity<V::Real>,
}

impl<V: SphVector> Dfsph<V> {
    /// DFSPH with the given tolerances, for `dim` dimensions (the spray cut-off is 20
    /// neighbours in 3D and 7 in 2D, as in SPlisHSPlasH; none in 1D).
    pub fn new(tolerances: SolverTolerances, dim: usize) -> Self {
        let min_neighbors = match dim {
            3 => 20,
            2 => 7,
            _ => 0,
        };
        Self {
            tolerances,
            divergence_solve: true,
            min_neighbors,
            omega: None,
            chebyshev: None,
            density: DensityEstimate::default(),
            handles: None,
            kappa_step: Vec::new(),
            acceleration: Chebyshev::new(),
            walls: WallExtrapolation::new(),
            neighbors: Vec::new(),
            pairs: PairCache::new(),
            prep: Vec::new(),
            rho_summation: HybridDensity::new(),
        }
    }
}

/// Adds `increment` to the stiffness `total`, keeping it ≥ 0 (a free surface pulls
/// nothing: the projected Jacobi step of the linear complementarity problem, as IISPH clamps
/// its pressure), and returns the change actually made.
#[inline(always)]
fn project_increment<R: Real>(total: &mut R, increment: R) -> R {
    let new = (*total + increment).max(R::zero());
    let change = new - *total;
    *total = new;
    change
}

/// One iteration's update of the stiffness: the residual `r_a` in `step[a]` becomes the
/// change of `κ_a`, `κ_a ← max(κ_a + r_a α_a c, 0)` (`c` = ω/Δt² or ω/Δt), accelerated by
/// `acceleration` after `k` iterations (see [`Chebyshev`]).
fn update_kappa<R: Real>(step: &mut [R], alpha: &[R], kappa: &mut [R], c: R, acceleration: &mut Chebyshev<R>, k: u32) {
    match acceleration.weight(k) {
        None => step.par_iter_mut().zip(alpha).zip(kappa).with_min_len(4096).for_each(|((s, a), kt)| {
            *s = project_increment(kt, *s * *a * c);
        }),
        Some((w, prev)) => {
            step.par_iter_mut().zip(alpha).zip(kappa).zip(prev).with_min_len(4096).for_each(|(((s, a), kt), kp)| {
                let hat = (*kt + *s * *a * c).max(R::zero());
                *s = accelerated(kt, kp, hat, w);
            })
        }
    }
}

/// One Jacobi iteration's velocity update: `v_a += Δt a^p_a` with
/// `a^p_a = −Σ_b V_b (κ_a + κ_b) ∇W_ab`, `V_b = m_b/ρ0`, over fluid and wall neighbours
/// (`kappa` holds both, the walls' extrapolated from the fluid), from the step's cached
/// `m_b ∇W_ab`; `dt_over_rho0 = Δt/ρ0`.
pub(crate) fn apply_kappa<V: SphVector>(pairs: &PairCache<V>, kappa: &[V::Real], dt_over_rho0: V::Real, v: &mut [V]) {
    let n = pairs.targets();
    // κ_a read once per particle, the sum scaled once: the loop over the pairs carries
    // only the running sum
    pairs.sweep(
        &mut v[..n],
        |a, v| (kappa[a], *v, V::ZERO),
        |(k_a, _, s), b, mg| *s += *mg * (*k_a + kappa[b]),
        |(_, v, s)| v - s * dt_over_rho0,
    );
}

impl<V: SphVector, K: Kernel> PressureSolver<V, K> for Dfsph<V> {
    fn name(&self) -> &'static str {
        "dfsph"
    }
    fn fields(&self) -> Vec<FieldUse> {
        [DFSPH_ALPHA, DFSPH_KAPPA, DFSPH_KAPPA_V]
            .into_iter()
            .map(|name| FieldUse { name, scalar: true, access: Access::Write })
            .collect()
    }
    fn init(&mut self, particles: &mut Particles<V>) -> Result<(), FieldError> {
        self.handles = Some([
            particles.scalar_handle(DFSPH_ALPHA)?,
            particles.scalar_handle(DFSPH_KAPPA)?,
            particles.scalar_handle(DFSPH_KAPPA_V)?,
        ]);
        Ok(())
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
        let [h_alpha, _, h_kappa_v] = self.handles.expect("init ran");
        let rho0 = ctx.material.rho0;
        let inv_rho0 = V::Real::of(1.0 / rho0);
        let f = particles.fields_mut();
        let n = f.n_fluid;
        // the targets: the fluid, or a rank's own fluid (the copies take their originals'
        // values after every sweep)
        let nt = ctx.fluid_targets(n).end;
        let nh = ctx.neighborhood(f.x, n);
        let m: &[V::Real] = f.m;
        let omega = *self.omega.get_or_insert_with(|| auto_omega(&ctx.kernel, &m[..n], rho0));
        // α_a, the neighbour count and the summation density ρ_a = Σ_b m_b W_ab (Monaghan
        // 1992 eq. 2.7, the walls with their rest mass), one sweep
        self.prep.resize(nt, (V::Real::zero(), 0, V::Real::zero()));
        // m_b ∇W_ab is kept for every later sweep of the step (the positions stay put)
        self.pairs.build(
            &nh,
            nt,
            |a| a,
            Sources::All,
            &mut self.prep,
            |_| (V::ZERO, V::ZERO, V::Real::zero(), 0u32, V::Real::zero()),
            |(gf, gw, s2, count, rho), pair| {
                *rho += m[pair.b] * pair.w();
                let mg = pair.grad_w() * m[pair.b];
                let gv = mg * inv_rho0;
                if pair.b < n {
                    *gf += gv;
                    *s2 += gv.length_squared();
                } else {
                    *gw += gv;
                }
                *count += u32::from(pair.b != pair.a);
                mg
            },
            |(gf, gw, s2, count, rho)| {
                // the walls mirror κ_a, so κ_a acts on them twice (see the type's doc)
                let d = (gf + gw * V::Real::of(2.0)).dot(gf + gw) + s2;
                let d = d.max(s2);
                (if d.as_f64() > 1e-30 { V::Real::one() / d } else { V::Real::zero() }, count, rho)
            },
        );
        self.neighbors.resize(nt, 0);
        let rho_out = &mut self.rho_summation.target(self.density, &mut f.rho[..n])[..nt];
        let alpha = f.extra.scalar_mut(h_alpha);
        alpha[..nt]
            .par_iter_mut()
            .zip(&mut self.neighbors)
            .zip(rho_out)
            .zip(&self.prep)
            .with_min_len(4096)
            .for_each(|(((alpha, count), rho), p)| (*alpha, *count, *rho) = *p);
        self.rho_summation.combine(self.density, &mut f.rho[..n]);
        // across ranks: the copies' densities are their originals' (a copy near the halo's
        // edge misses neighbours)
        ctx.refresh_reals(&mut [&mut f.rho[..n]]);
        let len = f.x.len();
        if nt == n {
            self.walls.update(&nh, &self.pairs, f.id, ctx.gravity);
        } else {
            // a rank's own walls: the own fluid's table misses their fluid copies
            self.walls.update_queried(&nh, ctx.wall_targets(n, len), ctx.gravity);
        }
        if !self.divergence_solve || ctx.dt <= 0.0 {
            return None;
        }
        let dt = V::Real::of(ctx.dt);
        let w_dt = V::Real::of(omega / ctx.dt);
        let eta = self.tolerances.max_divergence_error;
        let (kappa_v, [alpha]) = f.extra.scalar_mut_and_scalars(h_kappa_v, [h_alpha]);
        self.kappa_step.resize(len, V::Real::zero());
        // warm start with half the last step's κ^v, the walls' extrapolated (no head: κ^v
        // corrects a rate, it carries no weight)
        kappa_v[..n].par_iter_mut().with_min_len(4096).for_each(|k| *k *= V::Real::of(0.5));
        WallExtrapolation::clear(kappa_v, n);
        // a warm start of zeros moves nothing (the walls' extrapolation of zeros is zero):
        // κ^v is all zero until the divergence solve first iterates (on the shipped DFSPH
        // scene it never does at the 0.1% default) and again ~150 f32 steps after its last
        // iteration, when the halving reaches zero
        if ctx.any(sph_neighbors::par_any(n, |i| kappa_v[i] != V::Real::zero())) {
            self.walls.extrapolate(kappa_v, V::Real::zero(), None);
            ctx.refresh_reals(&mut [&mut *kappa_v]);
            apply_kappa(&self.pairs, kappa_v, dt * inv_rho0, f.v);
            ctx.refresh_vectors(f.v);
        }
        let min_nb = self.min_neighbors;
        let counts = &self.neighbors;
        let acc = &mut self.acceleration;
        acc.start(nt, self.chebyshev);
        let mut iterations = 0;
        let mut error;
        loop {
            // residual: the density rate where the neighbourhood is full
            velocity_divergence(&self.pairs, inv_rho0, f.v, &mut self.kappa_step[..nt], |a, d| {
                if counts[a] < min_nb { V::Real::zero() } else { d }
            });
            let (ks, kv) = (&self.kappa_step, &*kappa_v);
            error = ctx.owned_fluid_mean(n, f.id, |a| complementarity(ks[a], kv[a])) * ctx.dt;
            if error <= eta || iterations >= self.tolerances.max_iterations {
                break;
            }
            // κ^v += (Dρ/Dt)/ρ0 · α / Δt, kept ≥ 0 (accelerated)
            update_kappa(&mut self.kappa_step[..nt], &alpha[..nt], &mut kappa_v[..nt], w_dt, acc, iterations);
            // across ranks, each sweep reads its neighbours' values, the copies' taken from
            // their originals: the fluid's κ^v and increments for the walls' extrapolation,
            // the walls' for the velocity update, the velocities for the next residual
            ctx.refresh_reals(&mut [&mut *kappa_v, &mut self.kappa_step[..]]);
            self.walls.extrapolate(kappa_v, V::Real::zero(), Some(&mut self.kappa_step));
            ctx.refresh_reals(&mut [&mut *kappa_v, &mut self.kappa_step[..]]);
            apply_kappa(&self.pairs, &self.kappa_step, dt * inv_rho0, f.v);
            ctx.refresh_vectors(f.v);
            iterations += 1;
        }
        Some(SolveReport { iterations, error })
    }

    fn project(
        &mut self,
        ctx: &StepContext<'_, V, K>,
        particles: &mut Particles<V>,
        max_density_error: f64,
    ) -> SolveReport {
        let [h_alpha, h_kappa, _] = self.handles.expect("init ran");
        let rho0 = ctx.material.rho0;
        let inv_rho0 = V::Real::of(1.0 / rho0);
        let dt = V::Real::of(ctx.dt);
        let omega =
            *self.omega.get_or_insert_with(|| auto_omega(&ctx.kernel, &particles.m()[..particles.n_fluid()], rho0));
        let w_dt2 = V::Real::of(omega / (ctx.dt * ctx.dt));
        let eta = max_density_error;
        let f = particles.fields_mut();
        let (n, len) = (f.n_fluid, f.x.len());
        // the targets of the pair table (see `prepare`)
        let nt = self.pairs.targets();
        let rho: &mut [V::Real] = f.rho;
        let (kappa, [alpha]) = f.extra.scalar_mut_and_scalars(h_kappa, [h_alpha]);
        self.kappa_step.resize(len, V::Real::zero());
        // warm start with half the last step's κ (∝ pressure, so the same across step
        // sizes), the walls' extrapolated with their hydrostatic head
        let one = V::Real::one();
        kappa[..n].par_iter_mut().with_min_len(4096).for_each(|k| *k *= V::Real::of(0.5));
        WallExtrapolation::clear(kappa, n);
        self.walls.extrapolate(kappa, one, None);
        ctx.refresh_reals(&mut [&mut *kappa]);
        apply_kappa(&self.pairs, kappa, dt * inv_rho0, f.v);
        ctx.refresh_vectors(f.v);
        let acc = &mut self.acceleration;
        acc.start(nt, self.chebyshev);
        let mut iterations = 0;
        let mut error;
        loop {
            // residual: the predicted compression ρ*/ρ0 − 1
            velocity_divergence(&self.pairs, inv_rho0, f.v, &mut self.kappa_step[..nt], |a, d| {
                rho[a] * inv_rho0 + d * dt - V::Real::one()
            });
            let (ks, kt) = (&self.kappa_step, &*kappa);
            error = ctx.owned_fluid_mean(n, f.id, |a| complementarity(ks[a], kt[a]));
            let done = error <= eta && iterations >= self.tolerances.min_iterations;
            if done || iterations >= self.tolerances.max_iterations {
                break;
            }
            // κ += (ρ*/ρ0 − 1) α / Δt², kept ≥ 0 (accelerated)
            update_kappa(&mut self.kappa_step[..nt], &alpha[..nt], &mut kappa[..nt], w_dt2, acc, iterations);
            // across ranks: as in the divergence solve
            ctx.refresh_reals(&mut [&mut *kappa, &mut self.kappa_step[..]]);
            self.walls.extrapolate(kappa, one, Some(&mut self.kappa_step));
            ctx.refresh_reals(&mut [&mut *kappa, &mut self.kappa_step[..]]);
            apply_kappa(&self.pairs, &self.kappa_step, dt * inv_rho0, f.v);
            ctx.refresh_vectors(f.v);
            iterations += 1;
        }
        // p = κ ρ²/ρ0 (the walls': κ ρ0)
        f.p[..n].par_iter_mut().zip(&kappa[..n]).zip(&rho[..n]).with_min_len(4096).for_each(|((p, k), r)| {
            *p = *k * *r * *r * inv_rho0;
        });
        f.p[n..].par_iter_mut().zip(&kappa[n..]).with_min_len(4096).for_each(|(p, k)| *p = *k * V::Real::of(rho0));
        if self.density == DensityEstimate::Hybrid {
            // ρ^{n+1} = ρ* = ρ0 (1 + r), r the residual of the velocity the step moves with
            let r0 = V::Real::of(rho0);
            rho[..nt].par_iter_mut().zip(&self.kappa_step[..nt]).with_min_len(4096).for_each(|(rho, r)| {
                *rho = r0 * (V::Real::one() + *r);
            });
        }
        SolveReport { iterations, error }
    }
}
