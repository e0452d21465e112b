//! [`SlabDecomposition`]: each rank steps its slab of the domain with a halo of copies.

use super::{Communicator, Halo, HaloError, HaloStats, Slabs};
use sph_core::Particles;
use sph_kernels::prelude::*;
use sph_neighbors::Domain;
use std::collections::HashMap;

/// The particles a rank sends to one peer after each stage, and where the peer's copies of
/// its own particles sit here.
#[derive(Clone, Debug, Default)]
struct Plan {
    /// Ids of this rank's particles that the peer holds copies of, in the order sent.
    send_ids: Vec<u64>,
    send_at: Vec<usize>,
    /// Ids of the peer's particles held here as copies, in the order the peer sends them.
    recv_ids: Vec<u64>,
    recv_at: Vec<usize>,
}

/// A domain decomposition into slabs ([`Slabs`]) along the longest axis, one per rank,
/// balanced by fluid particle count and re-balanced every `rebalance_every` steps as the flow
/// moves. At the start of each step (and, with an implicit solver, after its drift:
/// [`Halo::prepare`]) a rank keeps its halo, or drops it, sends the
/// particles that left its slab to their new owners (migration), and receives from every
/// other rank copies of the particles within the halo width of its slab; after every stage
/// of an evaluation ([`Halo::refresh`]) the copies are brought up to their originals.
///
/// **Why the halo makes the run bit-identical.** A sum over the neighbours of an owned
/// particle runs in id order over the same neighbours with the same values as in one process:
/// the neighbours are there (the halo is as deep as the longest chain of sweeps in one
/// plugin, [`crate::Plugin::sweeps`], plus what the particles can move in a step), and their
/// values are their owners' (refreshed after each stage; the integrator updates a copy from
/// its refreshed rates as the owner updates the original). The time step is the minimum of
/// the same bound over the global maxima. So the owned particles hold exactly the values one
/// process computes, whatever the number of ranks.
///
/// Every rank starts from the whole initial store (each builds the same scene, or reads the
/// same checkpoint); the first [`Halo::prepare`] keeps only its own slab.
pub struct SlabDecomposition<C: Communicator> {
    comm: C,
    slabs: Slabs,
    rebalance_every: u64,
    wall_weight: f64,
    /// The axis' extent for the balance (the domain's, or the initial particles').
    extent: (f64, f64),
    started: bool,
    /// Ids of the halo copies held now, sorted.
    halo_ids: Vec<u64>,
    plans: Vec<Plan>,
    /// Ids and axis coordinates of the particles held when the halo was selected, and the
    /// margin (m) its width left beyond the reach: the halo stands while every particle moved
    /// less than half of it.
    selected: (Vec<u64>, Vec<f64>, f64),
    /// The displacement the check after the last step measured, for the next prepare.
    moved: Option<f64>,
    /// The reach the halo was selected for.
    reach: f64,
    /// The step of the last re-balancing.
    balanced_at: Option<u64>,
    /// The halo's margin beyond the reach, in units of the reach.
    skin: f64,
    send: Vec<Vec<u64>>,
    recv: Vec<Vec<u64>>,
    stats: HaloStats,
    /// Owned fluid and walls at the front of their ranges, while the store is so arranged.
    arranged: Option<(usize, usize)>,
}

impl<C: Communicator> SlabDecomposition<C> {
    /// The decomposition of `particles` (the whole initial store, the same on every rank) in
    /// `domain` (the search's, if bounded) over the ranks of `comm`.
    pub fn new<V: SphVector>(
        comm: C,
        domain: Option<&Domain<V>>,
        particles: &Particles<V>,
        rebalance_every: u64,
    ) -> Self {
        let (lo, hi) = match domain {
            Some(d) => (d.lo().to_f64x3(), d.hi().to_f64x3()),
            None => bounding_box(particles.x()),
        };
        let axis = (0..V::DIM).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).unwrap_or(0);
        let period = domain.filter(|d| d.is_periodic(axis)).map(|_| hi[axis] - lo[axis]);
        let n = comm.size();
        SlabDecomposition {
            comm,
            slabs: Slabs::balanced(axis, lo[axis], hi[axis], period, n, &mut []),
            rebalance_every: rebalance_every.max(1),
            wall_weight: Self::WALL_WEIGHT,
            extent: (lo[axis], hi[axis]),
            started: false,
            halo_ids: Vec::new(),
            plans: vec![Plan::default(); n],
            selected: (Vec::new(), Vec::new(), 0.0),
            moved: None,
            reach: 0.0,
            balanced_at: None,
            skin: Self::SKIN,
            send: vec![Vec::new(); n],
            recv: vec![Vec::new(); n],
            stats: HaloStats::default(),
            arranged: None,
        }
    }

    /// The slabs as they are now.
    pub fn slabs(&self) -> &Slabs {
        &self.slabs
    }

    /// Whether the particle with `id` is a halo copy here.
    pub fn is_copy(&self, id: u64) -> bool {
        self.halo_ids.binary_search(&id).is_ok()
    }

    fn coordinate<V: SphVector>(&self, x: V) -> f64 {
        x.component(self.slabs.axis).as_f64()
    }

    /// Weighs a wall particle at `w` fluid particles in the balance (default
    /// [`SlabDecomposition::WALL_WEIGHT`]): a wall costs the neighbour search and the wall
    /// condition's sweep where fluid is near, less than a fluid particle's sweeps.
    pub fn with_wall_weight(mut self, w: f64) -> Self {
        self.wall_weight = w.max(0.0);
        self
    }

    /// Sets the halo's margin beyond the reach, as a fraction of the reach (default
    /// [`SlabDecomposition::SKIN`]): a wider halo holds more copies to refresh, and is
    /// selected anew (with migration and a rebuild of the neighbour search) less often.
    pub fn with_skin(mut self, skin: f64) -> Self {
        self.skin = skin.max(0.0);
        self
    }

    /// The default margin of the halo beyond the reach, as a fraction of the reach.
    pub const SKIN: f64 = 0.5;

    /// The default weight of a wall particle in the balance, in fluid particles: 0.1,
    /// measured on the 3D dam break (WCSPH with Adami walls over the stored list, 2 ranks):
    /// at 1M particles the 2-rank run took 17.9–18.1 s with 0.1 against 19.4 s with 0, where
    /// the rank holding the empty part of the tank (62% more particles, mostly walls) was
    /// the slower one (docs/distributed.md).
    pub const WALL_WEIGHT: f64 = 0.1;

    /// Re-cuts the slabs at equal shares of the weight (fluid 1, walls
    /// [`SlabDecomposition::with_wall_weight`]) of every rank's owned particles, gathered (at
    /// the start each rank holds them all).
    fn rebalance<V: SphVector>(&mut self, particles: &Particles<V>) {
        let n = particles.n_fluid();
        let mut own: Vec<u64> = Vec::new();
        for (i, &x) in particles.x().iter().enumerate() {
            let w = if i < n { 1.0 } else { self.wall_weight };
            if w > 0.0 && !self.is_copy(particles.ids()[i]) {
                own.extend([self.coordinate(x).to_bits(), w.to_bits()]);
            }
        }
        let words: Vec<u64> = if self.started { self.comm.all_gather(&own).concat() } else { own };
        let mut s: Vec<(f64, f64)> =
            words.chunks_exact(2).map(|w| (f64::from_bits(w[0]), f64::from_bits(w[1]))).collect();
        let (lo, hi) = self.extent;
        self.slabs = Slabs::balanced(self.slabs.axis, lo, hi, self.slabs.period, self.comm.size(), &mut s);
        self.stats.rebalances += 1;
    }

    /// The largest displacement along the axis of any particle here since the halo was
    /// selected (0 before the first selection).
    fn displacement<V: SphVector>(&self, particles: &Particles<V>) -> f64 {
        let (ids, x0) = (&self.selected.0, &self.selected.1);
        let axis = self.slabs.axis;
        let along = |x: V, x0: f64| {
            let d = (x.component(axis).as_f64() - x0).abs();
            self.slabs.period.map_or(d, |l| d.min((d - l).abs()))
        };
        if particles.ids() == ids.as_slice() {
            particles.x().iter().zip(x0).map(|(&x, &x0)| along(x, x0)).fold(0.0, f64::max)
        } else {
            // reordered (Morton) or particles excluded since: by id
            let at: HashMap<u64, f64> = ids.iter().copied().zip(x0.iter().copied()).collect();
            let p = particles;
            (0..p.len()).filter_map(|i| at.get(&p.ids()[i]).map(|&x0| along(p.x()[i], x0))).fold(0.0, f64::max)
        }
    }

    /// Packs into `self.send[r]` the particles at each `to[r]` (`to[rank]` empty), in order.
    fn pack_for<V: SphVector>(&mut self, particles: &Particles<V>, to: &[Vec<usize>]) {
        for (buf, at) in self.send.iter_mut().zip(to) {
            buf.clear();
            particles.pack(at, buf);
        }
    }

    /// For each rank, the indices of the particles with `pick(i, r)`, in store order
    /// (none for this rank).
    fn pick<V: SphVector>(&self, particles: &Particles<V>, pick: impl Fn(usize, usize) -> bool) -> Vec<Vec<usize>> {
        let me = self.comm.rank();
        (0..self.comm.size())
            .map(|r| if r == me { Vec::new() } else { (0..particles.len()).filter(|&i| pick(i, r)).collect() })
            .collect()
    }

    /// After the store was reordered (Morton) or particles were excluded since the
    /// selection: own particles to the front again, and the plans and the selection's record
    /// follow the store. False (nothing changed) if the store holds a particle the selection
    /// did not.
    fn follow<V: SphVector>(&mut self, particles: &mut Particles<V>) -> bool {
        let at: HashMap<u64, f64> = self.selected.0.iter().copied().zip(self.selected.1.iter().copied()).collect();
        if !particles.ids().iter().all(|id| at.contains_key(id)) {
            return false;
        }
        self.arrange(particles);
        self.index_plans(particles);
        self.selected.0 = particles.ids().to_vec();
        self.selected.1 = self.selected.0.iter().map(|id| at[id]).collect();
        true
    }

    /// Orders the store as `[own fluid | fluid copies | own walls | wall copies]`, each part
    /// in its current order, so that one-sweep plugins can skip the copies
    /// ([`crate::StepContext::owned`]).
    fn arrange<V: SphVector>(&mut self, particles: &mut Particles<V>) {
        let (ids, n) = (particles.ids(), particles.n_fluid());
        let own = |i: &usize| !self.is_copy(ids[*i]);
        let (f_own, f_copy): (Vec<usize>, Vec<usize>) = (0..n).partition(own);
        let (w_own, w_copy): (Vec<usize>, Vec<usize>) = (n..particles.len()).partition(own);
        let counts = (f_own.len(), w_own.len());
        let perm: Vec<usize> = [f_own, f_copy, w_own, w_copy].concat();
        if perm.iter().enumerate().any(|(k, &i)| k != i) {
            particles.permute(&perm).expect("a permutation within each kind");
        }
        self.arranged = Some(counts);
    }

    /// One exchange of `k` words per copy: `pack(state, i, buf)` appends particle `i`'s
    /// words for each peer holding a copy of it, `unpack(state, i, words)` writes them over
    /// copy `i`.
    fn refresh_words<S: ?Sized>(
        &mut self,
        k: usize,
        state: &mut S,
        pack: impl Fn(&S, usize, &mut Vec<u64>),
        unpack: impl Fn(&mut S, usize, &[u64]),
    ) {
        if self.comm.size() == 1 {
            return;
        }
        let t0 = std::time::Instant::now();
        for (r, p) in self.plans.iter().enumerate() {
            let buf = &mut self.send[r];
            buf.clear();
            p.send_at.iter().for_each(|&i| pack(state, i, buf));
            self.recv[r].resize(p.recv_at.len() * k, 0);
        }
        self.comm.exchange_sized(&self.send, &mut self.recv);
        for (r, p) in self.plans.iter().enumerate().filter(|&(r, _)| r != self.comm.rank()) {
            p.recv_at.iter().zip(self.recv[r].chunks_exact(k)).for_each(|(&i, words)| unpack(state, i, words));
        }
        self.stats.refresh_s += t0.elapsed().as_secs_f64();
        self.stats.refreshes += 1;
    }

    /// Index lists of every plan for the store as it is now (after the step's halo was
    /// appended, or after particles were excluded).
    fn index_plans<V: SphVector>(&mut self, particles: &Particles<V>) {
        let at: HashMap<u64, usize> = particles.ids().iter().enumerate().map(|(i, &id)| (id, i)).collect();
        for p in &mut self.plans {
            p.send_ids.retain(|id| at.contains_key(id));
            p.recv_ids.retain(|id| at.contains_key(id));
            p.send_at = p.send_ids.iter().map(|id| at[id]).collect();
            p.recv_at = p.recv_ids.iter().map(|id| at[id]).collect();
        }
        self.halo_ids.retain(|id| at.contains_key(id));
    }
}

fn bounding_box<V: SphVector>(x: &[V]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in x {
        let p = p.to_f64x3();
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

impl<V: SphVector, C: Communicator> Halo<V> for SlabDecomposition<C> {
    fn rank(&self) -> usize {
        self.comm.rank()
    }
    fn size(&self) -> usize {
        self.comm.size()
    }

    /// Keeps the halo while it is deep enough: every particle moved less than half the
    /// margin since the selection, also after the coming step (`motion`), and the reach did
    /// not grow. Otherwise (and at the start) drops the halo, re-balances the slabs when
    /// `rebalance_every` steps have passed, migrates and selects a new halo of width
    /// `reach + margin`, `margin = skin reach + 2 motion`. A pair of particles within the
    /// reach of each other now was within `reach + 2 d` at the selection, `d` the largest
    /// displacement since: so `d ≤ margin/2` keeps every neighbour of an owned particle here.
    fn prepare(
        &mut self,
        particles: &mut Particles<V>,
        step: u64,
        reach: f64,
        motion: f64,
        strict: bool,
    ) -> Result<bool, HaloError> {
        let t0 = std::time::Instant::now();
        if self.started {
            // the check after the last step measured it (and stopped the run if too far)
            let mut moved = self.moved.take().unwrap_or_else(|| self.displacement(particles));
            if self.comm.size() > 1 {
                moved = self.comm.max(moved);
            }
            let allowed = 0.5 * self.selected.2;
            if strict && moved > allowed {
                return Err(HaloError::TooFast { moved, allowed });
            }
            // `moved`, `motion` and `reach` are the same on every rank, so is this decision
            if moved + motion <= allowed && reach <= self.reach {
                // a store holding a particle the selection did not (changed from outside) is
                // selected anew, on every rank together
                let unchanged = particles.ids() == self.selected.0.as_slice();
                let kept = unchanged || self.follow(particles);
                if self.comm.size() == 1 || self.comm.max(if kept { 0.0 } else { 1.0 }) == 0.0 {
                    self.stats.prepare_s += t0.elapsed().as_secs_f64();
                    return Ok(!unchanged);
                }
            }
        }
        self.stats.selections += 1;
        let me = self.comm.rank();
        // drop the halo
        let halo: Vec<usize> = (0..particles.len()).filter(|&i| self.is_copy(particles.ids()[i])).collect();
        particles.remove_in_order(&halo).expect("indices of the store");
        self.halo_ids.clear();
        if self.balanced_at.is_none_or(|b| step >= b + self.rebalance_every) {
            self.rebalance(particles);
            self.balanced_at = Some(step);
        }
        // migration: every particle to the owner of its slab (at the start each rank holds
        // the whole store and keeps its own slab)
        let owners: Vec<usize> = particles.x().iter().map(|&x| self.slabs.owner(self.coordinate(x))).collect();
        let leaving = self.pick(particles, |i, r| owners[i] == r);
        let gone: Vec<usize> = leaving.concat();
        if self.started {
            self.pack_for(particles, &leaving);
            self.stats.migrated += gone.len() as u64;
        }
        particles.remove_in_order(&gone).expect("indices of the store");
        if self.started {
            self.comm.exchange(&self.send, &mut self.recv);
            for r in (0..self.comm.size()).filter(|&r| r != me) {
                particles.append_records(&self.recv[r]);
            }
        }
        self.started = true;
        // the halo: copies of the particles within `width` of another rank's slab
        let margin = self.skin * reach + 2.0 * motion;
        let width = reach + margin;
        let coordinates: Vec<f64> = particles.x().iter().map(|&x| self.coordinate(x)).collect();
        let copies = self.pick(particles, |i, r| self.slabs.distance(coordinates[i], r) <= width);
        self.pack_for(particles, &copies);
        for (p, at) in self.plans.iter_mut().zip(&copies) {
            p.send_ids = at.iter().map(|&i| particles.ids()[i]).collect();
            p.recv_ids.clear();
        }
        self.comm.exchange(&self.send, &mut self.recv);
        let words = particles.record_words();
        for r in (0..self.comm.size()).filter(|&r| r != me) {
            particles.append_records(&self.recv[r]);
            let ids = self.recv[r].chunks_exact(words).map(|w| w[0]);
            self.plans[r].recv_ids.extend(ids.clone());
            self.halo_ids.extend(ids);
        }
        self.halo_ids.sort_unstable();
        self.arrange(particles);
        self.index_plans(particles);
        let axis = self.slabs.axis;
        self.selected =
            (particles.ids().to_vec(), particles.x().iter().map(|x| x.component(axis).as_f64()).collect(), margin);
        self.reach = reach;
        self.stats.copies = self.halo_ids.len();
        self.stats.prepare_s += t0.elapsed().as_secs_f64();
        Ok(true)
    }

    fn refresh(&mut self, particles: &mut Particles<V>) {
        if self.comm.size() == 1 {
            return;
        }
        let t0 = std::time::Instant::now();
        // what a stage may write (`x`, `v`, `m` change in the integrator alone, which updates
        // a copy as its original)
        let words = particles.rates_words();
        for (r, p) in self.plans.iter().enumerate() {
            self.send[r].clear();
            particles.pack_rates(&p.send_at, &mut self.send[r]);
            self.recv[r].resize(p.recv_at.len() * words, 0);
        }
        self.comm.exchange_sized(&self.send, &mut self.recv);
        for (r, p) in self.plans.iter().enumerate().filter(|&(r, _)| r != self.comm.rank()) {
            particles.overwrite_rates(&p.recv_at, &self.recv[r]);
        }
        self.stats.refresh_s += t0.elapsed().as_secs_f64();
        self.stats.refreshes += 1;
    }

    fn refresh_reals(&mut self, fields: &mut [&mut [V::Real]]) {
        if fields.is_empty() {
            return;
        }
        // an index past a fluid-only field is a wall's (its copies are walls too): 0 is sent
        self.refresh_words(
            fields.len(),
            fields,
            |fields, i, buf| buf.extend(fields.iter().map(|f| f.get(i).map_or(0, |x| x.as_f64().to_bits()))),
            |fields, i, words| {
                for (f, &w) in fields.iter_mut().zip(words) {
                    if let Some(x) = f.get_mut(i) {
                        *x = V::Real::of(f64::from_bits(w));
                    }
                }
            },
        );
    }

    fn refresh_vectors(&mut self, field: &mut [V]) {
        self.refresh_words(
            V::DIM,
            field,
            |f, i, buf| buf.extend((0..V::DIM).map(|d| f.get(i).map_or(0, |x| x.component(d).as_f64().to_bits()))),
            |f, i, words| {
                if let Some(x) = f.get_mut(i) {
                    *x = V::from_fn(|d| V::Real::of(f64::from_bits(words[d])));
                }
            },
        );
    }

    fn owns_point(&self, x: V) -> bool {
        let mut s = self.coordinate(x);
        if let Some(l) = self.slabs.period {
            // a point given outside the periodic extent is the one it wraps to
            s = self.extent.0 + (s - self.extent.0).rem_euclid(l);
        }
        self.slabs.owner(s) == self.comm.rank()
    }

    fn check(&mut self, particles: &Particles<V>) -> Result<(), HaloError> {
        let (moved, allowed) = (self.displacement(particles), 0.5 * self.selected.2);
        // the next prepare decides on the same displacement
        self.moved = Some(moved);
        if self.started && moved > allowed {
            return Err(HaloError::TooFast { moved, allowed });
        }
        Ok(())
    }

    fn reindex(&mut self, particles: &Particles<V>) {
        self.index_plans(particles);
        self.stats.copies = self.halo_ids.len();
        // removals moved particles across the parts: every particle is a target until the
        // next step arranges the store again
        self.arranged = None;
    }

    fn owned_counts(&self) -> Option<(usize, usize)> {
        self.arranged
    }

    fn is_halo(&self, id: u64) -> bool {
        self.is_copy(id)
    }

    fn max(&mut self, x: f64) -> f64 {
        self.comm.max(x)
    }

    fn gather(&mut self, words: &[u64]) -> Option<Vec<Vec<u64>>> {
        self.comm.gather(words)
    }

    fn all_gather(&mut self, words: &[u64]) -> Vec<Vec<u64>> {
        self.comm.all_gather(words)
    }

    fn stats(&self) -> HaloStats {
        self.stats
    }
}
