//! Fused neighbour sweeps: several pairwise acceleration terms evaluated in one loop over
//! the neighbours, sharing the neighbour query, `r_ab`, `W_ab` and `∇W_ab`.

use crate::plugins::WALL_VELOCITY;
use crate::{Plugin, Stage, StepContext};
use rayon::prelude::*;
use sph_core::{FieldError, Pair, Particles, Sources, VectorField};
use sph_kernels::prelude::*;

/// The fields and constants a pairwise acceleration term may read during one sweep.
pub struct SweepFields<'a, V: SphVector> {
    /// Masses.
    pub m: &'a [V::Real],
    /// Densities.
    pub rho: &'a [V::Real],
    /// Pressures.
    pub p: &'a [V::Real],
    /// `p/ρ²` of every particle, divided once per sweep rather than once per pair (the
    /// pressure force reads it); empty unless a term of the sweep asks for it
    /// ([`AccelerationTerm::reads_p_over_rho2`]).
    pub p_over_rho2: &'a [V::Real],
    /// Velocities.
    pub v: &'a [V],
    /// The velocity wall neighbours present to viscosity (the Adami no-slip velocity if an
    /// `AdamiWall` plugin provides one, else `v`).
    pub wall_v: &'a [V],
    /// Fluid particles are `0..n_fluid`.
    pub n_fluid: usize,
    /// Speed of sound.
    pub c0: V::Real,
    /// Smoothing length.
    pub h: V::Real,
    /// Kinematic viscosity `ν` of the material.
    pub nu: V::Real,
}

impl<'a, V: SphVector> SweepFields<'a, V> {
    /// The fields of one sweep, with the material's `c0` and `ν` and the kernel's `h` from
    /// `ctx`; `wall_v` is what wall neighbours present to viscosity (`v` without Adami walls),
    /// `p_over_rho2` is `p/ρ²` per particle ([`fill_p_over_rho2`]) or empty.
    #[allow(clippy::too_many_arguments)]
    pub fn new<K: Kernel>(
        ctx: &StepContext<'_, V, K>,
        m: &'a [V::Real],
        rho: &'a [V::Real],
        p: &'a [V::Real],
        p_over_rho2: &'a [V::Real],
        v: &'a [V],
        wall_v: &'a [V],
        n_fluid: usize,
    ) -> Self {
        Self {
            m,
            rho,
            p,
            p_over_rho2,
            v,
            wall_v,
            n_fluid,
            c0: V::Real::of(ctx.material.c0),
            h: ctx.h(),
            nu: V::Real::of(ctx.material.nu),
        }
    }
}

/// `out[i] = p_i/ρ_i²` for every particle (in parallel; `out` keeps its allocation between
/// sweeps), or `out` emptied when `needed` is false. The same division as the pressure
/// force's pair body did per pair, `p_b/(ρ_b ρ_b)`, so hoisting it changed no bit of the
/// result.
pub fn fill_p_over_rho2<R: Real>(needed: bool, p: &[R], rho: &[R], out: &mut Vec<R>) {
    if !needed {
        out.clear();
        return;
    }
    out.resize(p.len(), R::zero()); // zero-fills only what it adds
    out.par_iter_mut().zip(p).zip(rho).with_min_len(4096).for_each(|((o, p), rho)| *o = *p / (*rho * *rho));
}

/// What a pair term's lane form reads of one particle of the pair, gathered once per pair
/// from the sweep's fields ([`SweepFields`]): the loop that evaluates many pairs at once
/// then reads no array by index, which is what lets the compiler vectorise it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairFields<V: SphVector> {
    /// `m`.
    pub m: V::Real,
    /// `ρ`.
    pub rho: V::Real,
    /// `p/ρ²` ([`SweepFields::p_over_rho2`]; 0 when the sweep does not fill it).
    pub p_over_rho2: V::Real,
    /// `v`, the particle's own velocity.
    pub v: V,
    /// The velocity the particle presents to viscosity: `v` for a fluid particle,
    /// [`SweepFields::wall_v`] for a wall one.
    pub v_visc: V,
}

impl<V: SphVector> PairFields<V> {
    /// Particle `i`'s fields in the sweep `s`.
    #[inline(always)]
    pub fn gather(s: &SweepFields<'_, V>, i: usize) -> Self {
        Self {
            m: s.m[i],
            rho: s.rho[i],
            p_over_rho2: s.p_over_rho2.get(i).copied().unwrap_or(V::Real::zero()),
            v: s.v[i],
            v_visc: if i < s.n_fluid { s.v[i] } else { s.wall_v[i] },
        }
    }
}

/// The geometry of one pair as a lane form reads it: `r_ab = r_a − r_b`, `r = |r_ab|`,
/// `∇_a W_ab` and `1/(r² + η²)` ([`sph_core::inv_r2_eta2`], from `r·r` as
/// [`sph_core::Pair::inv_r2_eta2`] takes it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairGeometry<V: SphVector> {
    /// `r_ab`.
    pub r_ab: V,
    /// `|r_ab|`.
    pub r: V::Real,
    /// `∇_a W_ab`.
    pub grad_w: V,
    /// `1/(r² + (0.1 h)²)`.
    pub inv_r2_eta2: V::Real,
}

/// A pairwise term of `dv_a/dt` that can share a neighbour sweep with other terms: the sum
/// over neighbours `b` of `term(a, b)`. Tuples of terms are terms, so `(A, B)` evaluates both
/// in one sweep with static dispatch (the pair body is monomorphised, as in PySPH's groups).
pub trait AccelerationTerm<V: SphVector, K: Kernel>: Send + Sync {
    /// A short name.
    fn name(&self) -> &'static str;
    /// The contribution of neighbour `pair.b` to `dv_a/dt`.
    fn term(&self, s: &SweepFields<'_, V>, pair: &Pair<'_, V, K>) -> V;
    /// Whether [`AccelerationTerm::gradient_term`] gives the term (false by default): a term
    /// that reads the kernel only through `m_b ∇W_ab`, with the fields and `r_ab` (such as
    /// `m_b f_ab ∇W_ab`, or Morris's `v_ab (r_ab·m_b ∇W_ab) f_ab`), which a
    /// [`Sweep`] then evaluates from the step's table of `m_b ∇W_ab`
    /// ([`crate::StepContext::pair_gradients`]) when there is one, without a neighbour
    /// query or a kernel evaluation.
    fn has_gradient_form(&self) -> bool {
        false
    }
    /// Whether the term reads [`SweepFields::p_over_rho2`] (false by default; the sweep
    /// fills it only then).
    fn reads_p_over_rho2(&self) -> bool {
        false
    }
    /// The contribution of neighbour `b` to `dv_a/dt` from `r_ab = r_a − r_b` and
    /// `m_grad_w = m_b ∇W_ab` (the same value as [`AccelerationTerm::term`] up to rounding);
    /// called only where [`AccelerationTerm::has_gradient_form`] holds.
    fn gradient_term(&self, s: &SweepFields<'_, V>, a: usize, b: usize, r_ab: V, m_grad_w: V) -> V {
        let _ = (s, a, b, r_ab, m_grad_w);
        unreachable!("{} has no gradient form", self.name())
    }
    /// Whether [`AccelerationTerm::lane_term`] gives the term (false by default): a term
    /// that reads only the pair's [`PairFields`] and [`PairGeometry`] and the sweep's
    /// constants, which a fused sweep then evaluates many pairs at a time.
    fn has_lane_form(&self) -> bool {
        false
    }
    /// The contribution of `b` to `dv_a/dt` from the gathered fields of `a` and `b` and the
    /// pair's geometry: the same arithmetic as [`AccelerationTerm::term`], so the same
    /// number bit for bit. Called only where [`AccelerationTerm::has_lane_form`] holds; it
    /// must not branch (a select is fine) or index the sweep's arrays, or the loop over the
    /// lanes stays scalar.
    fn lane_term(&self, s: &SweepFields<'_, V>, fa: &PairFields<V>, fb: &PairFields<V>, g: &PairGeometry<V>) -> V {
        let _ = (s, fa, fb, g);
        unreachable!("{} has no lane form", self.name())
    }
}

impl<V: SphVector, K: Kernel, A: AccelerationTerm<V, K>, B: AccelerationTerm<V, K>> AccelerationTerm<V, K> for (A, B) {
    fn name(&self) -> &'static str {
        "fused"
    }
    #[inline(always)]
    fn term(&self, s: &SweepFields<'_, V>, pair: &Pair<'_, V, K>) -> V {
        self.0.term(s, pair) + self.1.term(s, pair)
    }
    fn has_gradient_form(&self) -> bool {
        self.0.has_gradient_form() && self.1.has_gradient_form()
    }
    fn reads_p_over_rho2(&self) -> bool {
        self.0.reads_p_over_rho2() || self.1.reads_p_over_rho2()
    }
    #[inline(always)]
    fn gradient_term(&self, s: &SweepFields<'_, V>, a: usize, b: usize, r_ab: V, m_grad_w: V) -> V {
        self.0.gradient_term(s, a, b, r_ab, m_grad_w) + self.1.gradient_term(s, a, b, r_ab, m_grad_w)
    }
    fn has_lane_form(&self) -> bool {
        self.0.has_lane_form() && self.1.has_lane_form()
    }
    #[inline(always)]
    fn lane_term(&self, s: &SweepFields<'_, V>, fa: &PairFields<V>, fb: &PairFields<V>, g: &PairGeometry<V>) -> V {
        self.0.lane_term(s, fa, fb, g) + self.1.lane_term(s, fa, fb, g)
    }
}

/// A plugin that evaluates an [`AccelerationTerm`] (one term or a tuple of them) in a single
/// neighbour sweep over fluid targets and all (fluid and wall) neighbours: from the step's
/// table of `m_b ∇W_ab` where an implicit solver built one and every term has a gradient form
/// ([`AccelerationTerm::has_gradient_form`]), else from the neighbour search. Measured on
/// `scenes/dam_break_3d_dfsph.ron` (31 250 particles, 2 threads, to 1 s, the two builds in
/// the same run), when it had an artificial viscosity: that took 12.0 ms a step from the
/// search and 5.4 ms from DFSPH's table (docs/performance.md, "Streaming the solver's
/// table"); its laminar viscosity now takes 3.4–5.0 ms a step from the table (docs/performance.md,
/// "DFSPH with the peer run's viscosity").
pub struct Sweep<V: SphVector, T> {
    term: T,
    name: &'static str,
    wall_v: Option<VectorField>,
    /// `p/ρ²` per particle when the term reads it (kept for its allocation).
    p_over_rho2: Vec<V::Real>,
}

impl<V: SphVector, T> Sweep<V, T> {
    /// A sweep of `term`, named `name` in timings.
    pub fn new(term: T, name: &'static str) -> Self {
        Self { term, name, wall_v: None, p_over_rho2: Vec::new() }
    }
}

impl<V: SphVector, K: Kernel, T: AccelerationTerm<V, K>> Plugin<V, K> for Sweep<V, T> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn stage(&self) -> Stage {
        Stage::Forces
    }
    fn init(&mut self, particles: &mut Particles<V>) -> Result<(), FieldError> {
        self.wall_v = particles.vector_handle(WALL_VELOCITY).ok();
        Ok(())
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        let f = particles.fields_mut();
        let n = f.n_fluid;
        let wall_v: &[V] = match self.wall_v {
            Some(h) => f.extra.vector(h),
            None => f.v,
        };
        let term = &self.term;
        fill_p_over_rho2(term.reads_p_over_rho2(), f.p, f.rho, &mut self.p_over_rho2);
        let s = SweepFields::new(ctx, f.m, f.rho, f.p, &self.p_over_rho2, f.v, wall_v, n);
        let t = ctx.fluid_targets(n);
        let x: &[V] = f.x;
        if let Some(table) = ctx.pair_gradients.filter(|_| term.has_gradient_form()) {
            assert_eq!(table.targets(), t.end, "the table's targets are the fluid targets");
            // r_ab as the search takes it (the minimum image on periodic axes)
            let domain = ctx.search.domain();
            let r_ab = |a: usize, b: usize| domain.as_ref().map_or(x[a] - x[b], |d| d.min_image(x[a] - x[b]));
            table.sweep(
                &mut f.a[t],
                |a, acc| (a, *acc),
                |(a, acc), b, mgw| *acc += term.gradient_term(&s, *a, b, r_ab(*a, b), *mgw),
                |(_, acc)| acc,
            );
            return;
        }
        let nh = ctx.neighborhood(x, n);
        nh.accumulate_pairs(t.clone(), Sources::All, &mut f.a[t], |acc, pair| *acc += term.term(&s, pair));
    }
}
