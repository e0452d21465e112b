use crate::fused::{AccelerationTerm, SweepFields, fill_p_over_rho2};
use crate::plugins::WALL_VELOCITY;
use crate::simulation::InPieces;
use crate::{Access, FieldUse, Plugin, Stage, StepContext};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::fields::names::{DRHO_DT, GRAD_RHO};
use sph_core::operators::{self, Selection};
use sph_core::{FieldError, Neighborhood, Pair, Particles, ScalarField, Sources, VectorField};
use sph_kernels::prelude::*;

mod lanes;
use super::simd_gather;
use lanes::DiffusionLanes;
pub(super) use lanes::{AT_X as LANE_AT_X, LaneRecord};
use lanes::{FourtakasLanes, LaneScratch, LaneSweep, MolteniColagrossiLanes, NoLaneForm, fill_records};

/// Density diffusion added to the continuity equation (δ-SPH), as a scene names it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum DensityDiffusion {
    /// None.
    None,
    /// Molteni & Colagrossi 2009 (Comput. Phys. Commun. 180, 861):
    /// `D_a = δ h c0 Σ_b V_b (ρ_b − ρ_a) 2 r_ba·∇_a W_ab / (r² + η²)`, `η = 0.1h`.
    MolteniColagrossi {
        /// `δ` (0.1 is usual).
        delta: f64,
    },
    /// Fourtakas et al. 2019 (Comput. Fluids 190, 346): as Molteni & Colagrossi with the
    /// hydrostatic part of the density difference removed, `ρ_ba → ρ_ba − ρ^H_ba`, so that a
    /// fluid at rest under gravity sees no diffusion (and no spurious flow near walls).
    Fourtakas {
        /// `δ` (0.1 is usual).
        delta: f64,
    },
    /// Antuono et al. 2010 (Comput. Phys. Commun. 181, 532, eqs. 2–3), "δ-SPH": Molteni &
    /// Colagrossi's `ψ_ab = 2 (ρ_b − ρ_a) r_ba / r²` less its first-order part,
    /// `ψ_ab − (⟨∇ρ⟩^L_a + ⟨∇ρ⟩^L_b)`, with the renormalised density gradient
    /// `⟨∇ρ⟩^L_a = L_a Σ_b V_b (ρ_b − ρ_a) ∇_a W_ab` (`L_a` the Bonet–Lok correction matrix)
    /// over fluid neighbours. Consistent (zero for a linear density field, so for a fluid at
    /// rest under gravity away from the surface) at the cost of one more neighbour sweep and
    /// the `grad_rho` field.
    Antuono {
        /// `δ` (0.1 is usual).
        delta: f64,
    },
}

impl DensityDiffusion {
    /// The coefficient `δ` (0 for `None`).
    pub fn delta(&self) -> f64 {
        match *self {
            DensityDiffusion::None => 0.0,
            DensityDiffusion::MolteniColagrossi { delta }
            | DensityDiffusion::Fourtakas { delta }
            | DensityDiffusion::Antuono { delta } => delta,
        }
    }
}

impl Default for DensityDiffusion {
    /// Fourtakas with δ = 0.1.
    fn default() -> Self {
        DensityDiffusion::Fourtakas { delta: 0.1 }
    }
}

/// The continuity equation (Monaghan 1992, eq. 3.1) with optional density diffusion:
///
/// `dρ_a/dt = Σ_b m_b (v_a − v_b)·∇_a W_ab + D_a`,
///
/// over fluid and wall neighbours (the diffusion over fluid neighbours only). Writes the
/// optional field `drho_dt` of the fluid particles; the integrator advances `ρ`.
#[derive(Clone, Debug)]
pub struct ContinuityDensity<V: SphVector> {
    /// The diffusion term.
    pub diffusion: DensityDiffusion,
    drho: Option<ScalarField>,
    grad_rho: Option<VectorField>,
    /// `V_b = m_b / ρ_b` of the fluid, recomputed each evaluation (kept for its allocation).
    volume: Vec<V::Real>,
}

impl<V: SphVector> ContinuityDensity<V> {
    /// The continuity equation with the given diffusion.
    pub fn new(diffusion: DensityDiffusion) -> Self {
        Self { diffusion, drho: None, grad_rho: None, volume: Vec::new() }
    }
}

impl<V: SphVector, K: Kernel> Plugin<V, K> for ContinuityDensity<V> {
    fn name(&self) -> &'static str {
        "continuity_density"
    }
    /// With Antuono's diffusion the renormalised density gradient (correction matrices, then
    /// the gradient) comes before the continuity sweep that reads it.
    fn sweeps(&self) -> usize {
        if matches!(self.diffusion, DensityDiffusion::Antuono { .. }) { 3 } else { 1 }
    }
    fn stage(&self) -> Stage {
        Stage::Density
    }
    fn fields(&self) -> Vec<FieldUse> {
        let mut uses = vec![FieldUse { name: DRHO_DT, scalar: true, access: Access::Write }];
        if matches!(self.diffusion, DensityDiffusion::Antuono { .. }) {
            uses.push(FieldUse { name: GRAD_RHO, scalar: false, access: Access::Write });
        }
        uses
    }
    fn init(&mut self, particles: &mut Particles<V>) -> Result<(), FieldError> {
        self.drho = Some(particles.scalar_handle(DRHO_DT)?);
        if matches!(self.diffusion, DensityDiffusion::Antuono { .. }) {
            self.grad_rho = Some(particles.vector_handle(GRAD_RHO)?);
        }
        Ok(())
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        /// The continuity equation in a sweep of its own.
        struct Alone;
        impl<V: SphVector, K: Kernel> ContinuityDriver<V, K> for Alone {
            fn drive<const DIFFUSE: bool, P, Q>(
                self,
                nh: &Neighborhood<'_, V, K>,
                c: &ContinuitySweep<'_, V>,
                drho: &mut [V::Real],
                _with: &[V],
                psi: P,
                _psi_lane: Q,
            ) where
                P: Fn(V::Real, usize, usize, V, V, V::Real) -> V::Real + Sync,
                Q: DiffusionLanes<V>,
            {
                nh.accumulate_pairs(0..c.targets, Sources::All, drho, |acc, p| c.add::<K, DIFFUSE, P>(acc, p, &psi));
            }
        }
        let f = particles.fields_mut();
        self.sweep(ctx, f.n_fluid, Inputs { x: f.x, v: f.v, m: f.m, rho: f.rho }, f.extra, None, Alone);
    }
}

impl<V: SphVector> ContinuityDensity<V> {
    /// The fluid targets' count: the owned fluid of a distributed run, unless Antuono's
    /// diffusion chains its gradient sweep into the continuity sweep (then every fluid
    /// particle, copies included, needs its gradient).
    fn targets<K: Kernel>(&self, ctx: &StepContext<'_, V, K>, n: usize) -> usize {
        match self.diffusion {
            DensityDiffusion::Antuono { .. } => n,
            _ => ctx.fluid_targets(n).end,
        }
    }

    /// One evaluation of the continuity equation for the fluid targets `0..n`: prepares what
    /// the diffusion variant needs (⟨∇ρ⟩^L for Antuono, the volumes `V_b`), then hands
    /// `driver` the neighbourhood, the pair body of the variant, `drho_dt` of the fluid (to
    /// accumulate into; the simulation zeroes it) and the vector field `with` (empty when
    /// `None`) for a force term sharing the sweep.
    fn sweep<K: Kernel, D: ContinuityDriver<V, K>>(
        &mut self,
        ctx: &StepContext<'_, V, K>,
        n: usize,
        Inputs { x, v, m, rho }: Inputs<'_, V>,
        extra: &mut sph_core::FieldSet<V>,
        with: Option<VectorField>,
        driver: D,
    ) {
        let handle = self.drho.expect("init registers drho_dt");
        let nh = ctx.neighborhood(x, n);
        if let Some(g) = self.grad_rho {
            // ⟨∇ρ⟩^L over fluid neighbours
            let fluid = Selection { targets: 0..n, sources: Sources::Fluid };
            operators::gradient_renormalised(&nh, &fluid, m, rho, rho, &mut extra.vector_mut(g)[..n]);
        }
        let (drho, [grad_rho, with]) = extra.scalar_mut_and_vectors(handle, [self.grad_rho, with]);
        let targets = self.targets(ctx, n);
        let drho = &mut drho[..targets];
        let mat = ctx.material;
        let h = ctx.h();
        let coef = V::Real::of(self.diffusion.delta() * mat.c0) * h;
        let g = ctx.gravity;
        let hydrostatic = HydrostaticDensity::new(mat);
        // V_b = m_b/ρ_b once per particle, not once per pair; only the diffusion reads it
        if self.diffusion != DensityDiffusion::None {
            self.volume.resize(n, V::Real::zero());
            self.volume.par_iter_mut().zip(&m[..n]).zip(&rho[..n]).in_pieces().for_each(|((vol, m), rho)| {
                *vol = *m / *rho;
            });
        }
        let volume = &self.volume;
        let c = ContinuitySweep { n, targets, m, v, rho, volume, coef };
        // each variant's share `psi(ρ_b − ρ_a, a, b, r_ab, ∇W, w)` and its lane form
        // ([`DiffusionLanes`])
        match self.diffusion {
            DensityDiffusion::None => {
                let zero = |_, _, _, _, _, _| V::Real::zero();
                driver.drive::<false, _, _>(&nh, &c, drho, with, zero, NoLaneForm)
            }
            DensityDiffusion::MolteniColagrossi { .. } => driver.drive::<true, _, _>(
                &nh,
                &c,
                drho,
                with,
                |d_rho, _, _, _, _, w| d_rho * w,
                MolteniColagrossiLanes,
            ),
            DensityDiffusion::Antuono { .. } => {
                let psi = |d_rho: V::Real, a: usize, b: usize, _, grad_w: V, w| {
                    let first_order = (grad_rho[a] + grad_rho[b]).dot(grad_w) * volume[b];
                    d_rho * w - first_order
                };
                driver.drive::<true, _, _>(&nh, &c, drho, with, psi, NoLaneForm)
            }
            // hydrostatic density difference ρ^H_b − ρ^H_a for the depth difference
            // ĝ·(r_b − r_a), consistent with the equation of state
            DensityDiffusion::Fourtakas { .. } => driver.drive::<true, _, _>(
                &nh,
                &c,
                drho,
                with,
                |d_rho, _, _, r_ab: V, _, w| (d_rho - hydrostatic.difference(g.dot(-r_ab))) * w,
                FourtakasLanes { hydrostatic, g },
            ),
        }
    }
}

/// The per-particle fields the continuity equation reads.
struct Inputs<'a, V: SphVector> {
    x: &'a [V],
    v: &'a [V],
    m: &'a [V::Real],
    rho: &'a [V::Real],
}

/// What runs the continuity sweep: alone, or with a force term in the same loop.
trait ContinuityDriver<V: SphVector, K: Kernel> {
    /// Sweeps the fluid targets with the continuity body `c.add::<K, DIFFUSE, P>` (and
    /// whatever else the driver adds per pair), `psi` being the diffusion variant's share
    /// and `psi_lane` its lane form ([`DiffusionLanes`], [`lane_shares`]).
    #[allow(clippy::too_many_arguments)]
    fn drive<const DIFFUSE: bool, P, Q>(
        self,
        nh: &Neighborhood<'_, V, K>,
        c: &ContinuitySweep<'_, V>,
        drho: &mut [V::Real],
        with: &[V],
        psi: P,
        psi_lane: Q,
    ) where
        P: Fn(V::Real, usize, usize, V, V, V::Real) -> V::Real + Sync,
        Q: DiffusionLanes<V>;
}

/// What the continuity sweep reads.
struct ContinuitySweep<'a, V: SphVector> {
    n: usize,
    /// The fluid targets are `0..targets` (the owned ones of a distributed run).
    targets: usize,
    m: &'a [V::Real],
    v: &'a [V],
    rho: &'a [V::Real],
    volume: &'a [V::Real],
    coef: V::Real,
}

/// The weight of a diffusion share, `w = 2 V_b r_ba·∇_a W_ab / (r² + η²)` (`inv_r2_eta2` is
/// `1/(r² + η²)`): the one expression the scalar body and the lanes both take, so that they
/// give the same bits.
#[inline(always)]
fn diffusion_weight<V: SphVector>(r_ab: V, grad_w: V, inv_r2_eta2: V::Real, volume_b: V::Real) -> V::Real {
    V::Real::of(2.0) * (-r_ab).dot(grad_w) * inv_r2_eta2 * volume_b
}

impl<V: SphVector> ContinuitySweep<'_, V> {
    /// Adds neighbour `p.b`'s share to `dρ_a/dt`: the continuity term over every neighbour,
    /// the diffusion over fluid ones. `psi(ρ_b − ρ_a, a, b, r_ab, ∇W, V_b 2 r_ba·∇W / (r² + η²))`
    /// is the diffusion variant's share of the pair, monomorphised so that the pair loop has
    /// no branch on the variant; without diffusion (`DIFFUSE = false`) the body is the
    /// continuity term alone. A fluid pair's two terms are added to `acc` as one sum,
    /// `acc + (cont + D)`, as the lanes add them ([`lanes::LaneSweep`]).
    #[inline(always)]
    fn add<K: Kernel, const DIFFUSE: bool, P>(&self, acc: &mut V::Real, p: &Pair<'_, V, K>, psi: &P)
    where
        P: Fn(V::Real, usize, usize, V, V, V::Real) -> V::Real,
    {
        let Self { n, m, v, rho, volume, coef, .. } = *self;
        let grad_w = p.grad_w();
        let cont = m[p.b] * (v[p.a] - v[p.b]).dot(grad_w);
        if !DIFFUSE || p.b >= n || p.b == p.a {
            *acc += cont;
            return;
        }
        let w = diffusion_weight(p.r_ab, grad_w, p.inv_r2_eta2(), volume[p.b]);
        // one add of the pair's whole share (the lanes' sums take one add a lane)
        *acc += cont + coef * psi(rho[p.b] - rho[p.a], p.a, p.b, p.r_ab, grad_w, w);
    }
}

/// The continuity equation ([`ContinuityDensity`]) and a force term ([`AccelerationTerm`],
/// e.g. the pressure force with artificial viscosity) in one neighbour sweep: one query and
/// one gather of each neighbour's position, velocity, mass and density serve both sums.
///
/// Runs at [`Stage::Forces`], after the equation of state and the walls, instead of at
/// [`Stage::Density`]: the same values as the two sweeps apart (bit for bit), provided no
/// plugin between those stages changes what the continuity equation reads (the fluid's
/// positions, velocities, masses and densities, the walls' positions, velocities and
/// masses) or reads `drho_dt`, as is the case for the equation of state, Adami walls
/// (which set the walls' pressure, density and no-slip velocity) and the body force.
/// The scene builder fuses only such pipelines.
pub struct ContinuityWithForces<V: SphVector, T> {
    continuity: ContinuityDensity<V>,
    term: T,
    name: &'static str,
    wall_v: Option<VectorField>,
    /// `p/ρ²` per particle when the term reads it (kept for its allocation).
    p_over_rho2: Vec<V::Real>,
    /// Every particle's record for the lanes (kept for its allocation; empty unless the
    /// sweep runs in lanes).
    records: Vec<LaneRecord<V::Real>>,
}

impl<V: SphVector, T> ContinuityWithForces<V, T> {
    /// The continuity equation `continuity` and the force `term` in one sweep, named `name`
    /// in timings.
    pub fn new(continuity: ContinuityDensity<V>, term: T, name: &'static str) -> Self {
        Self { continuity, term, name, wall_v: None, p_over_rho2: Vec::new(), records: Vec::new() }
    }
}

impl<V: SphVector, K: Kernel, T: AccelerationTerm<V, K>> Plugin<V, K> for ContinuityWithForces<V, T> {
    fn name(&self) -> &'static str {
        self.name
    }
    /// Those of the continuity equation it carries.
    fn sweeps(&self) -> usize {
        Plugin::<V, K>::sweeps(&self.continuity)
    }
    fn stage(&self) -> Stage {
        Stage::Forces
    }
    fn fields(&self) -> Vec<FieldUse> {
        Plugin::<V, K>::fields(&self.continuity)
    }
    fn init(&mut self, particles: &mut Particles<V>) -> Result<(), FieldError> {
        Plugin::<V, K>::init(&mut self.continuity, particles)?;
        self.wall_v = particles.vector_handle(WALL_VELOCITY).ok();
        Ok(())
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        /// The force term beside the continuity body, in the same loop.
        struct WithForces<'s, V: SphVector, T> {
            term: &'s T,
            a: &'s mut [V],
            s: SweepFields<'s, V>,
            records: &'s mut Vec<LaneRecord<V::Real>>,
        }
        impl<V: SphVector, K: Kernel, T: AccelerationTerm<V, K>> ContinuityDriver<V, K> for WithForces<'_, V, T> {
            fn drive<const DIFFUSE: bool, P, Q>(
                self,
                nh: &Neighborhood<'_, V, K>,
                c: &ContinuitySweep<'_, V>,
                drho: &mut [V::Real],
                with: &[V],
                psi: P,
                psi_lane: Q,
            ) where
                P: Fn(V::Real, usize, usize, V, V, V::Real) -> V::Real + Sync,
                Q: DiffusionLanes<V>,
            {
                let s = SweepFields { wall_v: if with.is_empty() { self.s.v } else { with }, ..self.s };
                let term = self.term;
                // the lanes where the force terms and the diffusion (if any) have lane forms;
                // Antuono's diffusion keeps the scalar body, which evaluates ∇W once a pair
                if term.has_lane_form() && (!DIFFUSE || Q::HAS_LANE_FORM) {
                    let kernel = nh.kernel();
                    fill_records::<V, DIFFUSE>(self.records, nh.x(), &s, c);
                    let simd = simd_gather::Avx512Gather::detect::<V>();
                    let lanes = LaneSweep { c, s: &s, records: self.records, kernel, psi: &psi, psi_lane, simd };
                    let scratch = LaneScratch::<V::Real>::boxed;
                    nh.accumulate_candidates2(0..c.targets, self.a, drho, scratch, |acc_a, acc_rho, a, list, buf| {
                        lanes.add::<DIFFUSE, T>(term, a, list, acc_a, acc_rho, buf)
                    });
                    return;
                }
                nh.accumulate_pairs2(0..c.targets, Sources::All, self.a, drho, |acc_a, acc_rho, pair| {
                    *acc_a += term.term(&s, pair);
                    c.add::<K, DIFFUSE, P>(acc_rho, pair, &psi);
                });
            }
        }
        let f = particles.fields_mut();
        let n = f.n_fluid;
        let sph_core::FieldsMut { x, v, a, m, rho, p, extra, .. } = f;
        let (x, v, m, rho, p) = (&*x, &*v, &*m, &*rho, &*p);
        fill_p_over_rho2(self.term.reads_p_over_rho2(), p, rho, &mut self.p_over_rho2);
        let s = SweepFields::new(ctx, m, rho, p, &self.p_over_rho2, v, v, n);
        let targets = self.continuity.targets(ctx, n);
        let driver = WithForces { term: &self.term, a: &mut a[..targets], s, records: &mut self.records };
        self.continuity.sweep(ctx, n, Inputs { x, v, m, rho }, extra, self.wall_v, driver);
    }
}

/// The hydrostatic density difference `ρ^H_ba` of Fourtakas et al. 2019 (eq. 12) for a depth
/// difference `g·(r_b − r_a)`, consistent with the equation of state: Tait,
/// `ρ^H = ρ0 ((1 + ρ0 g·r_ba / B)^(1/γ) − 1)`; linear, `ρ^H = ρ0 g·r_ba / c0²`.
///
/// Within a kernel support `x = ρ0 g·r_ba / B` is small (|x| ≈ 2e-3 for a 1 m column at
/// c0 = 10 √(2gH)), so the power is evaluated by its binomial series to x⁸,
/// `Σ_k C(1/γ, k) x^k`, whose remainder below |x| = 0.01 is under 1e-16 of the sum: the
/// f64 value of `powf` at a fraction of its cost. In f32 the series stops at x⁴ (remainder
/// under 2e-9 of the sum, below the f32 epsilon of 1.2e-7). Larger |x| falls back to `powf`.
#[derive(Clone, Copy, Debug)]
pub struct HydrostaticDensity<R: Real> {
    rho0: R,
    /// `ρ0 / B` (Tait) or `1 / c0²` (linear).
    scale: R,
    inv_gamma: R,
    /// `C(1/γ, k)` for k = 1..8 (zeros for the linear equation of state).
    binomial: [R; 8],
    /// Tait (else linear).
    tait: bool,
}

impl<R: Real> HydrostaticDensity<R> {
    /// For the material's equation of state.
    pub fn new(mat: &crate::Material) -> Self {
        let inv_gamma = 1.0 / mat.gamma;
        match mat.eos {
            crate::EosKind::Tait => {
                let mut c = [0.0f64; 8];
                let mut term = 1.0;
                for (k, c) in c.iter_mut().enumerate() {
                    term *= (inv_gamma - k as f64) / (k + 1) as f64;
                    *c = term;
                }
                Self {
                    rho0: R::of(mat.rho0),
                    scale: R::of(mat.rho0 / mat.tait_b()),
                    inv_gamma: R::of(inv_gamma),
                    binomial: c.map(R::of),
                    tait: true,
                }
            }
            crate::EosKind::Linear => Self {
                rho0: R::of(mat.rho0),
                scale: R::of(1.0 / (mat.c0 * mat.c0)),
                inv_gamma: R::of(inv_gamma),
                binomial: [R::zero(); 8],
                tait: false,
            },
        }
    }

    /// `ρ^H_ba` for `gz = g·(r_b − r_a)` (m²/s²).
    #[inline(always)]
    pub fn difference(&self, gz: R) -> R {
        match self.difference_by_series(gz) {
            (rho_h, true) => rho_h,
            (_, false) => {
                let x = self.scale * gz;
                self.rho0 * ((R::one() + x).max(R::of(1e-6)).powf(self.inv_gamma) - R::one())
            }
        }
    }

    /// The branch-free part of [`HydrostaticDensity::difference`], for a loop the compiler
    /// vectorises: `(ρ^H_ba, true)` where the series (Tait, `|x| ≤ 0.01`) or the linear law
    /// gives it, else `(unspecified, false)` (then `difference` takes `powf`).
    #[inline(always)]
    pub fn difference_by_series(&self, gz: R) -> (R, bool) {
        let x = self.scale * gz;
        let linear = self.rho0 * x;
        let c = &self.binomial;
        // f32 stops at x⁴: the x⁵ term is below 2e-9 of the sum (a sixtieth of the f32
        // epsilon) and the Horner chain is half as long
        let tail =
            if R::epsilon() > R::of(1e-10) { c[3] } else { c[3] + x * (c[4] + x * (c[5] + x * (c[6] + x * c[7]))) };
        let series = self.rho0 * x * (c[0] + x * (c[1] + x * (c[2] + x * tail)));
        let tait = self.tait;
        (if tait { series } else { linear }, !tait || x.abs() <= R::of(0.01))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{EosKind, Material};

    fn water(eos: EosKind) -> Material {
        Material { rho0: 1000.0, c0: 44.3, gamma: 7.0, background_pressure: 0.0, eos, nu: 1e-6 }
    }

    /// The series agrees with `ρ0((1 + x)^(1/γ) − 1)`, evaluated without cancellation as
    /// `ρ0 expm1(ln1p(x)/γ)`, to f64 round-off below the switch at |x| = 0.01, and within the
    /// cancellation error of `powf` (≈ 1e-15/|x| relative) above it; the linear form is
    /// `ρ0 g z / c0²`.
    #[test]
    fn hydrostatic_density_difference_matches_the_closed_form() {
        let mat = water(EosKind::Tait);
        let rho_h = HydrostaticDensity::<f64>::new(&mat);
        let scale = mat.rho0 / mat.tait_b();
        for k in -200..=200 {
            let x = 2e-4 * k as f64; // |x| up to 0.04, across the switch
            let gz = x / scale;
            // (1 + x)^(1/γ) − 1 without the cancellation of the closed form near x = 0
            let exact = mat.rho0 * (x.ln_1p() / mat.gamma).exp_m1();
            let got = rho_h.difference(gz);
            let tol = if x.abs() <= 0.01 { 1e-15 } else { 1e-15 / x.abs() };
            assert!((got - exact).abs() <= tol * exact.abs() + 1e-300, "x = {x}: {got} vs {exact}");
        }
        // f32: the series to x⁴, within 1.5 f32 epsilons of the closed form at the same x
        // (three terms leave 1.9e-7 of truncation at |x| = 0.01 and fail)
        let rho_h32 = HydrostaticDensity::<f32>::new(&mat);
        let scale32 = scale as f32;
        for k in -50..=50 {
            let gz = (2e-4 * k as f64 / scale) as f32;
            let x = scale32 * gz; // as the method forms it
            if x.abs() > 0.01 {
                continue;
            }
            let exact = mat.rho0 * ((x as f64).ln_1p() / mat.gamma).exp_m1();
            let got = rho_h32.difference(gz) as f64;
            let tol = 1.5 * f32::EPSILON as f64;
            assert!((got - exact).abs() <= tol * exact.abs() + 1e-30, "f32, x = {x}: {got} vs {exact}");
        }
        let lin = HydrostaticDensity::<f64>::new(&water(EosKind::Linear));
        let want = 1000.0 * 9.81 * 0.05 / (44.3f64 * 44.3);
        assert!((lin.difference(9.81 * 0.05) - want).abs() <= 1e-15 * want);
    }
}
