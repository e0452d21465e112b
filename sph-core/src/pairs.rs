//! The pairwise-loop extension point: for each particle a, for each neighbour b, with
//! `r_ab`, `|r_ab|`, `W_ab` and `∇W_ab` at hand — in parallel, gather-only, over any strategy.

use rayon::prelude::*;
use sph_kernels::SmoothingKernel;
use sph_kernels::prelude::*;
use sph_neighbors::{Neighbor, NeighborSearch, QueryCache};

/// Which neighbours a loop visits. The fluid are the indices `0..n_fluid` and the walls the
/// rest, so a subset is an index range that the search applies to each candidate before the
/// distance test and the sort ([`NeighborSearch::neighbors_in`]); boundary ids sort after
/// fluid ids ([`crate::BOUNDARY_ID_BIT`]), so a subset's list is the matching part of the
/// full one, in the same order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sources {
    /// Fluid and boundary neighbours.
    All,
    /// Fluid neighbours only (indices `< n_fluid`).
    Fluid,
    /// Boundary neighbours only (indices `≥ n_fluid`).
    Boundary,
}

/// One interacting pair `(a, b)` as a loop body sees it. `W_ab` and `∇_a W_ab` are evaluated
/// on demand ([`Pair::w`], [`Pair::grad_w`]); a body that needs both calls both once.
#[derive(Clone, Copy, Debug)]
pub struct Pair<'k, V: SphVector, K: Kernel> {
    /// The target particle `a`.
    pub a: usize,
    /// The neighbour `b` (`b = a` for the self term).
    pub b: usize,
    /// `r_ab = r_a − r_b` (minimum image on periodic axes).
    pub r_ab: V,
    /// `|r_ab|`.
    pub r: V::Real,
    kernel: &'k SmoothingKernel<V, K>,
}

impl<V: SphVector, K: Kernel> Pair<'_, V, K> {
    /// `W_ab = W(|r_ab|, h)`.
    #[inline(always)]
    pub fn w(&self) -> V::Real {
        self.kernel.w(self.r)
    }
    /// `∇_a W_ab` (zero for `a = b`).
    #[inline(always)]
    pub fn grad_w(&self) -> V {
        self.kernel.grad_w(self.r_ab, self.r)
    }
    /// `dW/dr` at `|r_ab|`.
    #[inline(always)]
    pub fn dw_dr(&self) -> V::Real {
        self.kernel.dw_dr(self.r)
    }
    /// The smoothing kernel (for `h`).
    #[inline(always)]
    pub fn kernel(&self) -> &SmoothingKernel<V, K> {
        self.kernel
    }
    /// `1/(|r_ab|² + η²)`, `η = 0.1 h` ([`inv_r2_eta2`]). Terms that share a sweep and each
    /// call it can share one division (the compiler merges the two after inlining).
    #[inline(always)]
    pub fn inv_r2_eta2(&self) -> V::Real {
        inv_r2_eta2(self.r * self.r, self.kernel.h())
    }
}

/// `1/(r² + η²)` with `η = 0.1 h`: the regularised inverse square distance of Monaghan's
/// artificial viscosity (`μ_ab = h v_ab·r_ab/(r² + η²)`, Monaghan 1992, eqs. 4.1–4.2) and of
/// the density diffusion of Molteni & Colagrossi 2009 (`2 r_ba·∇W/(r² + η²)`), finite as
/// `r → 0`. (Other terms regularise with other `η`: the laminar viscosity and heat
/// conduction use `0.01 h`.)
///
/// ```
/// let (r2, h) = (0.0004_f64, 0.026);
/// assert_eq!(sph_core::inv_r2_eta2(r2, h), 1.0 / (r2 + 0.01 * h * h));
/// ```
#[inline(always)]
pub fn inv_r2_eta2<R: Real>(r2: R, h: R) -> R {
    R::one() / (r2 + R::of(0.01) * h * h)
}

/// A target's neighbours as [`Neighborhood::accumulate_candidates2`] and
/// [`Neighborhood::reduce_candidates`] hand them to a body.
#[derive(Clone, Copy, Debug)]
pub enum NeighborList<'b, V: SphVector> {
    /// The neighbours' records (`j`, `r_ab`, `|r_ab|`), in id order.
    Within(&'b [Neighbor<V>]),
    /// The search's stored candidates of the target at `x_a`, in id order
    /// ([`NeighborSearch::candidates`], or [`NeighborSearch::candidates_in`] for a subset of
    /// the sources, whose candidates all lie in it): its neighbours are the `b` of `ids` with
    /// `d = x_a − x_b`, `d.length_squared() < r2`, and then `r_ab = d`, `|r_ab| = √(d·d)`,
    /// the same numbers as in their records.
    Candidates {
        /// The target's position.
        x_a: V,
        /// The candidates' indices, in id order.
        ids: &'b [u32],
        /// The search radius squared.
        r2: V::Real,
    },
}

/// What a pairwise loop needs: the neighbour search (already updated for the positions
/// `x`), the positions, the kernel bound to `h`, and the number of fluid particles.
///
/// This is the extension point that the operators of this crate and the physics plugins use:
/// a downstream crate writes its own SPH sum in a few lines with [`Neighborhood::for_each_pair`].
///
/// ```
/// use sph_core::{Neighborhood, Sources};
/// use sph_kernels::{SmoothingKernel, CubicSpline};
/// use sph_neighbors::{CellGrid, NeighborSearch};
/// use glam::DVec2;
/// // a 2D lattice of spacing 0.1 with m/ρ = dx²: the summation density Σ_b m_b W_ab ≈ ρ0
/// let dx = 0.1;
/// let x: Vec<DVec2> = (0..400).map(|i| DVec2::new((i % 20) as f64, (i / 20) as f64) * dx).collect();
/// let ids: Vec<u64> = (0..400).collect();
/// let kernel = SmoothingKernel::new(CubicSpline, 1.3 * dx);
/// let mut grid = CellGrid::new(kernel.support_radius(), None).unwrap();
/// grid.update(&x, &ids).unwrap();
/// let nh = Neighborhood::new(&grid, &x, kernel, x.len());
/// let (m, mut rho) = (1000.0 * dx * dx, vec![0.0; 400]);
/// nh.for_each_pair(0..400, Sources::All, &mut rho, |_| 0.0, |rho_a, pair| *rho_a += m * pair.w());
/// assert!((rho[210] - 1000.0).abs() < 5.0); // an interior particle
/// ```
pub struct Neighborhood<'a, V: SphVector, K: Kernel> {
    search: &'a dyn NeighborSearch<V>,
    x: &'a [V],
    kernel: SmoothingKernel<V, K>,
    n_fluid: usize,
}

impl<'a, V: SphVector, K: Kernel> Neighborhood<'a, V, K> {
    /// Bundles an updated search, its positions, the kernel and the fluid count. The search
    /// radius must cover the kernel support.
    ///
    /// # Panics
    /// If the search radius is smaller than the kernel's support radius (a wiring error).
    pub fn new(search: &'a dyn NeighborSearch<V>, x: &'a [V], kernel: SmoothingKernel<V, K>, n_fluid: usize) -> Self {
        assert!(
            search.radius() >= kernel.support_radius(),
            "neighbour search radius {:?} is below the kernel support {:?}",
            search.radius(),
            kernel.support_radius()
        );
        Self { search, x, kernel, n_fluid }
    }
    /// The kernel.
    pub fn kernel(&self) -> &SmoothingKernel<V, K> {
        &self.kernel
    }
    /// The positions.
    pub fn x(&self) -> &'a [V] {
        self.x
    }
    /// The number of fluid particles.
    pub fn n_fluid(&self) -> usize {
        self.n_fluid
    }
    /// The neighbour search.
    pub fn search(&self) -> &'a dyn NeighborSearch<V> {
        self.search
    }

    /// Writes the neighbours of `a` that `sources` selects into `buf`, in id order: the
    /// fluid are the indices `0..n_fluid`, the walls the rest, and the search drops the
    /// others before testing distances.
    /// The lists come through the worker's [`QueryCache`]
    /// ([`NeighborSearch::neighbors_cached`], [`NeighborSearch::neighbors_in_cached`]).
    #[inline(always)]
    fn query(&self, a: usize, sources: Sources, buf: &mut QueryBuf<V>) {
        let QueryBuf { list, cache } = buf;
        match self.subset(sources) {
            None => self.search.neighbors_cached(a, self.x, list, cache),
            Some(subset) => self.search.neighbors_in_cached(a, self.x, subset, list, cache),
        }
    }

    /// The index range a subset of the sources selects (`None` for all of them).
    fn subset(&self, sources: Sources) -> Option<std::ops::Range<usize>> {
        match sources {
            Sources::All => None,
            Sources::Fluid => Some(0..self.n_fluid),
            Sources::Boundary => Some(self.n_fluid..self.x.len()),
        }
    }

    /// The per-target loop that every sweep runs (the drivers below and
    /// [`crate::PairCache::build`]): the neighbours of `a` that `sources` selects, queried
    /// into `buf`, and `each(pair)` for each of them in id order.
    #[inline(always)]
    pub(crate) fn visit(
        &self,
        a: usize,
        sources: Sources,
        buf: &mut QueryBuf<V>,
        mut each: impl FnMut(&Pair<'_, V, K>),
    ) {
        self.query(a, sources, buf);
        for n in buf.list.iter() {
            each(&self.pair(a, n));
        }
    }

    /// The pair of target `a` and its neighbour record `n`.
    #[inline(always)]
    fn pair(&self, a: usize, n: &Neighbor<V>) -> Pair<'_, V, K> {
        Pair { a, b: n.j as usize, r_ab: n.r_ab, r: n.r, kernel: &self.kernel }
    }

    /// For every target particle `a` in `targets`, in parallel: `acc = init(a)`, then
    /// `body(&mut acc, pair)` for each neighbour `b` in `sources` (in id order), and
    /// `out[a − targets.start] = acc`. Gather-only: each particle writes only its own entry,
    /// so the result is bit-identical whatever the thread count.
    ///
    /// # Panics
    /// If `out.len() != targets.len()` or `targets` exceeds the positions.
    pub fn for_each_pair<T, I, F>(
        &self,
        targets: std::ops::Range<usize>,
        sources: Sources,
        out: &mut [T],
        init: I,
        body: F,
    ) where
        T: Send,
        I: Fn(usize) -> T + Sync,
        F: Fn(&mut T, &Pair<'_, V, K>) + Sync,
    {
        self.sweep(targets, sources, out, |a, _| init(a), body, |acc| acc);
    }

    /// Like [`Neighborhood::for_each_pair`], with an accumulator of another type than the
    /// output: `acc = init(a)`, `body(&mut acc, pair)` over the neighbours, then
    /// `out[a − targets.start] = finish(acc)`. For sums that end in a per-particle solve,
    /// such as a corrected gradient `L_a⁻¹ g_a` accumulated as the pair `(L_a, g_a)` in one sweep.
    pub fn reduce_pairs<T, A, I, F, G>(
        &self,
        targets: std::ops::Range<usize>,
        sources: Sources,
        out: &mut [T],
        init: I,
        body: F,
        finish: G,
    ) where
        T: Send,
        I: Fn(usize) -> A + Sync,
        F: Fn(&mut A, &Pair<'_, V, K>) + Sync,
        G: Fn(A) -> T + Sync,
    {
        self.sweep(targets, sources, out, |a, _| init(a), body, finish);
    }

    /// Like [`Neighborhood::for_each_pair`], but each accumulator starts from the current
    /// value `out[a − targets.start]`, so that several loops (plugins) add into one field,
    /// such as the acceleration.
    pub fn accumulate_pairs<T, F>(&self, targets: std::ops::Range<usize>, sources: Sources, out: &mut [T], body: F)
    where
        T: Send + Copy,
        F: Fn(&mut T, &Pair<'_, V, K>) + Sync,
    {
        self.sweep(targets, sources, out, |_, o| *o, body, |acc| acc);
    }

    /// Like [`Neighborhood::accumulate_pairs`] for two outputs at once, for a fused sweep
    /// that writes two fields (the acceleration and the density rate): the accumulators of
    /// target `a` start from `out_t[k]` and `out_u[k]` (`k = a − targets.start`), the body
    /// adds each neighbour's share to both, in id order, and each target writes only its own
    /// entries (bit-identical whatever the thread count, and to two separate sweeps whose
    /// bodies do the same additions).
    pub fn accumulate_pairs2<T, U, F>(
        &self,
        targets: std::ops::Range<usize>,
        sources: Sources,
        out_t: &mut [T],
        out_u: &mut [U],
        body: F,
    ) where
        T: Send + Copy,
        U: Send + Copy,
        F: Fn(&mut T, &mut U, &Pair<'_, V, K>) + Sync,
    {
        self.accumulate_lists2(
            targets,
            sources,
            out_t,
            out_u,
            || (),
            |t, u, a, list, _| {
                let (mut acc_t, mut acc_u) = (*t, *u);
                for n in list {
                    body(&mut acc_t, &mut acc_u, &self.pair(a, n));
                }
                *t = acc_t;
                *u = acc_u;
            },
        );
    }

    /// Like [`Neighborhood::accumulate_pairs2`], handing the body each target's whole
    /// neighbour list at once: `body(&mut out_t[k], &mut out_u[k], a, list)` with the
    /// neighbours of `a = targets.start + k` that `sources` selects, in id order. For a body
    /// that evaluates its pairs several at a time (in SIMD lanes) and adds their shares to
    /// the accumulators in list order, so that the sums are the same numbers as a body that
    /// takes the pairs one by one. Each worker makes one `scratch()` (the body's own
    /// buffers, such as its lane arrays) and hands it to every body call it runs.
    pub fn accumulate_lists2<T, U, S, I, F>(
        &self,
        targets: std::ops::Range<usize>,
        sources: Sources,
        out_t: &mut [T],
        out_u: &mut [U],
        scratch: I,
        body: F,
    ) where
        T: Send,
        U: Send,
        I: Fn() -> S + Sync + Send,
        F: Fn(&mut T, &mut U, usize, &[Neighbor<V>], &mut S) + Sync,
    {
        self.drive2(targets, out_t, out_u, scratch, |t, u, a, buf, scratch| {
            self.query(a, sources, buf);
            body(t, u, a, &buf.list, scratch);
        });
    }

    /// The driver of the two-output sweeps: `each(&mut out_t[k], &mut out_u[k], a, buf,
    /// scratch)` for every target `a = targets.start + k`, in parallel, each worker with a
    /// query buffer and one `scratch()` of its own.
    fn drive2<T, U, S, I, F>(
        &self,
        targets: std::ops::Range<usize>,
        out_t: &mut [T],
        out_u: &mut [U],
        scratch: I,
        each: F,
    ) where
        T: Send,
        U: Send,
        I: Fn() -> S + Sync + Send,
        F: Fn(&mut T, &mut U, usize, &mut QueryBuf<V>, &mut S) + Sync,
    {
        assert_eq!(out_t.len(), targets.len(), "one output per target particle");
        assert_eq!(out_u.len(), targets.len(), "one output per target particle");
        assert!(targets.end <= self.x.len(), "targets beyond the particles");
        let first = targets.start;
        out_t.par_iter_mut().zip(out_u.par_iter_mut()).enumerate().with_min_len(64).with_max_len(LEAF).for_each_init(
            || (QueryBuf::new(), scratch()),
            |(buf, scratch), (k, (t, u))| each(t, u, first + k, buf, scratch),
        );
    }

    /// Like [`Neighborhood::accumulate_lists2`] over all of each target's neighbours
    /// ([`Sources::All`]), handing the body the search's stored candidates of a target
    /// where it keeps them ([`NeighborSearch::candidates`]: the stored list), so that a body
    /// which evaluates its pairs in SIMD lanes tests the distances in its own gather instead
    /// of having the search copy the neighbours' records first; elsewhere the neighbours'
    /// records, as `accumulate_lists2` gives them. Either way the neighbours, their order and
    /// their `r_ab`, `|r_ab|` are the same numbers ([`NeighborList`]).
    pub fn accumulate_candidates2<T, U, S, I, F>(
        &self,
        targets: std::ops::Range<usize>,
        out_t: &mut [T],
        out_u: &mut [U],
        scratch: I,
        body: F,
    ) where
        T: Send,
        U: Send,
        I: Fn() -> S + Sync + Send,
        F: Fn(&mut T, &mut U, usize, NeighborList<'_, V>, &mut S) + Sync,
    {
        self.drive2(targets, out_t, out_u, scratch, |t, u, a, buf, scratch| {
            body(t, u, a, self.list_of(a, Sources::All, buf), scratch)
        });
    }

    /// The neighbours of `a` that `sources` selects as a [`NeighborList`]: the search's
    /// stored candidates where it keeps exactly those ([`NeighborSearch::candidates`] for
    /// all sources, [`NeighborSearch::candidates_in`] for a subset), else their records,
    /// queried into `buf`.
    #[inline(always)]
    fn list_of<'b>(&'b self, a: usize, sources: Sources, buf: &'b mut QueryBuf<V>) -> NeighborList<'b, V> {
        let stored = match self.subset(sources) {
            None => self.search.candidates(a),
            Some(s) => self.search.candidates_in(a, s),
        };
        match stored {
            Some(ids) => {
                let radius = self.search.radius();
                NeighborList::Candidates { x_a: self.x[a], ids, r2: radius * radius }
            }
            None => {
                self.query(a, sources, buf);
                NeighborList::Within(&buf.list)
            }
        }
    }

    /// For every target `a` in `targets`, in parallel: `body(&mut out[a − targets.start], a,
    /// list, scratch)` with the neighbours of `a` that `sources` selects, handed as the
    /// search's stored candidates of `a` where it keeps a list of exactly those
    /// ([`NeighborSearch::candidates`] for [`Sources::All`], [`NeighborSearch::candidates_in`]
    /// for a subset: the stored list), else as their records; either way the same
    /// neighbours, in id order, with the same `r_ab`, `|r_ab|` ([`NeighborList`]). A run of
    /// targets the search knows to have no neighbour in the subset
    /// ([`NeighborSearch::may_have_neighbors_in`]: walls far from the fluid, asked for their
    /// fluid neighbours) gets empty lists without a query. The body sets its output from the
    /// list (gather-only: bit-identical whatever the thread count). For a sweep that tests the
    /// distances and evaluates its pairs many at a time (the Adami walls' sums).
    ///
    /// # Panics
    /// If `out.len() != targets.len()` or `targets` exceeds the positions.
    ///
    /// ```
    /// use sph_core::{NeighborList, Neighborhood, Sources};
    /// use sph_kernels::{SmoothingKernel, CubicSpline};
    /// use sph_neighbors::{NeighborSearch, StoredList};
    /// let x: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
    /// let ids: Vec<u64> = (0..100).collect();
    /// let kernel = SmoothingKernel::new(CubicSpline, 0.13);
    /// let mut list = StoredList::new(kernel.support_radius(), 0.1, 10, None).unwrap();
    /// list.update(&x, &ids).unwrap();
    /// let nh = Neighborhood::new(&list, &x, kernel, 50);
    /// // the number of fluid neighbours (indices < 50, self included) of particles 40..60,
    /// // within the support 2h = 0.26
    /// let mut count = vec![0usize; 20];
    /// nh.reduce_candidates(40..60, Sources::Fluid, &mut count, || (), |c, _, list, _| {
    ///     *c = match list {
    ///         NeighborList::Within(l) => l.len(),
    ///         NeighborList::Candidates { x_a, ids, r2 } => {
    ///             ids.iter().filter(|&&j| (x_a - x[j as usize]).powi(2) < r2).count()
    ///         }
    ///     };
    /// });
    /// assert_eq!(&count[8..13], &[4, 3, 2, 1, 0]); // 48: 46 to 49; …; 51: 49; 52: none
    /// ```
    pub fn reduce_candidates<T, S, I, F>(
        &self,
        targets: std::ops::Range<usize>,
        sources: Sources,
        out: &mut [T],
        scratch: I,
        body: F,
    ) where
        T: Send,
        I: Fn() -> S + Sync + Send,
        F: Fn(&mut T, usize, NeighborList<'_, V>, &mut S) + Sync,
    {
        assert_eq!(out.len(), targets.len(), "one output per target particle");
        assert!(targets.end <= self.x.len(), "targets beyond the particles");
        let first = targets.start;
        let subset = self.subset(sources);
        out.par_chunks_mut(RUN).enumerate().with_max_len(LEAF / RUN).for_each_init(
            || (QueryBuf::new(), scratch()),
            |(buf, scratch), (c, run)| {
                let k0 = first + c * RUN;
                let visit = subset.clone().is_none_or(|s| self.search.may_have_neighbors_in(k0..k0 + run.len(), s));
                for (a, o) in (k0..).zip(run.iter_mut()) {
                    if !visit {
                        body(o, a, NeighborList::Within(&[]), scratch);
                        continue;
                    }
                    body(o, a, self.list_of(a, sources, buf), scratch);
                }
            },
        );
    }

    /// Like [`Neighborhood::reduce_pairs`] over a list of targets instead of a range:
    /// `out[k] = finish(acc)` for the target `a = targets[k]`. For sweeps that only some
    /// particles need (a sweep repeated over the same targets at fixed positions is cheaper
    /// over a [`crate::PairCache`]).
    ///
    /// # Panics
    /// If `out.len() != targets.len()` or a target exceeds the positions.
    pub fn reduce_pairs_at<T, A, I, F, G>(
        &self,
        targets: &[u32],
        sources: Sources,
        out: &mut [T],
        init: I,
        body: F,
        finish: G,
    ) where
        T: Send,
        I: Fn(usize) -> A + Sync,
        F: Fn(&mut A, &Pair<'_, V, K>) + Sync,
        G: Fn(A) -> T + Sync,
    {
        assert_eq!(out.len(), targets.len(), "one output per target particle");
        assert!(targets.iter().all(|&a| (a as usize) < self.x.len()), "targets beyond the particles");
        self.drive(|k| targets[k] as usize, |_| true, sources, out, |a, _| init(a), body, finish);
    }

    /// The driver of the range sweeps: `acc = start(a, &out[k])`, the body for each selected
    /// neighbour in id order, `out[k] = finish(acc)`, `a = targets.start + k`.
    fn sweep<T, A, S, F, G>(
        &self,
        targets: std::ops::Range<usize>,
        sources: Sources,
        out: &mut [T],
        start: S,
        body: F,
        finish: G,
    ) where
        T: Send,
        S: Fn(usize, &T) -> A + Sync,
        F: Fn(&mut A, &Pair<'_, V, K>) + Sync,
        G: Fn(A) -> T + Sync,
    {
        assert_eq!(out.len(), targets.len(), "one output per target particle");
        assert!(targets.end <= self.x.len(), "targets beyond the particles");
        let first = targets.start;
        // a run of targets the search knows to have no neighbour in a subset of the sources
        // (walls far from the fluid, asked for their fluid neighbours) takes no query
        let subset = self.subset(sources);
        let may_have = |run: std::ops::Range<usize>| {
            subset.clone().is_none_or(|s| self.search.may_have_neighbors_in(first + run.start..first + run.end, s))
        };
        self.drive(|k| first + k, may_have, sources, out, start, body, finish);
    }

    /// The one parallel driver, over runs of [`RUN`] outputs: for each output `k`, in
    /// parallel, the target `a = target(k)`, `acc = start(a, &out[k])`, the body for each
    /// selected neighbour in id order, `out[k] = finish(acc)`. Where `may_have(run)` is
    /// `false` for a run of outputs, its targets are known to have no neighbour among the
    /// sources and take no query: `out[k] = finish(start(a, &out[k]))`, as their empty
    /// lists would give.
    #[allow(clippy::too_many_arguments)]
    fn drive<T, A, P, M, S, F, G>(
        &self,
        target: P,
        may_have: M,
        sources: Sources,
        out: &mut [T],
        start: S,
        body: F,
        finish: G,
    ) where
        T: Send,
        P: Fn(usize) -> usize + Sync,
        M: Fn(std::ops::Range<usize>) -> bool + Sync,
        S: Fn(usize, &T) -> A + Sync,
        F: Fn(&mut A, &Pair<'_, V, K>) + Sync,
        G: Fn(A) -> T + Sync,
    {
        out.par_chunks_mut(RUN).enumerate().with_max_len(LEAF / RUN).for_each_init(QueryBuf::new, |buf, (c, run)| {
            let k0 = c * RUN;
            let visit = may_have(k0..k0 + run.len());
            for (k, o) in (k0..).zip(run.iter_mut()) {
                let a = target(k);
                let mut acc = start(a, o);
                if visit {
                    self.visit(a, sources, buf, |pair| body(&mut acc, pair));
                }
                *o = finish(acc);
            }
        });
    }
}

/// The outputs a sweep's worker takes at a time, and the run of targets it asks the search
/// about at once ([`NeighborSearch::may_have_neighbors_in`]) before querying them one by one.
const RUN: usize = 64;

/// The most targets one piece of a parallel sweep holds. Rayon's adaptive split cuts a sweep
/// into a few pieces per thread, and a piece once started is one thread's to finish, so the
/// sweep ends when the thread with the last large piece does: later when one core runs
/// slower than the other, as a shared host's cores do. Pieces of at most 1024 targets (a
/// fraction of a ms in the 3D sweeps) leave the faster thread the rest. Each piece makes its
/// own scratch (`for_each_init`), a few kB. On the 1M-particle dam break, 2 threads against
/// 1 (`sph bench --alternate-threads 1,2`, binaries alternated, eight runs each in a busy
/// hour, docs/performance.md): the median speed-up over rounds went from 1.67 to 1.82, and the
/// fastest 2-thread step from 241 to 217 ms. The host's load moves that median as much: the
/// same code gave 1.65 in a quieter hour.
const LEAF: usize = 1024;

/// A worker's scratch for its queries: the list of the particle at hand and the
/// [`QueryCache`] kept from one particle to the next.
pub(crate) struct QueryBuf<V: SphVector> {
    /// The neighbours of the particle at hand.
    pub(crate) list: Vec<Neighbor<V>>,
    /// The candidates of the last cell queried.
    pub(crate) cache: QueryCache<V>,
}

impl<V: SphVector> QueryBuf<V> {
    /// Empty, with room for 64 neighbours.
    pub(crate) fn new() -> Self {
        Self { list: Vec::with_capacity(64), cache: QueryCache::new() }
    }
}
