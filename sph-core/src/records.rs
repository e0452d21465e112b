//! Particle records: every field of a particle as a run of `u64` words, for moving particles
//! between stores (the sub-domains of a distributed run: migration and halo copies).
//!
//! A record is `id`, then `x`, `v`, `a` (`DIM` words each), `m`, `rho`, `p`, then each optional
//! scalar and each optional vector field in registration order. A real is written as the bits
//! of its `f64` value: `f32 → f64 → f32` is exact, so a record carries a value bit for bit and a
//! copy computes exactly what its original does.

use crate::Particles;
use crate::particles::is_boundary_id;
use sph_kernels::prelude::*;

fn word<R: Real>(x: R) -> u64 {
    x.as_f64().to_bits()
}

fn real<R: Real>(w: u64) -> R {
    R::of(f64::from_bits(w))
}

impl<V: SphVector> Particles<V> {
    /// Words per record in this store's field layout:
    /// `1 + 3 DIM + 3 + n_scalars + DIM n_vectors`.
    pub fn record_words(&self) -> usize {
        1 + 3 * V::DIM + 3 + self.extra_words()
    }

    /// Words of the optional fields in a record: `n_scalars + DIM n_vectors`.
    fn extra_words(&self) -> usize {
        self.extra.scalars.len() + V::DIM * self.extra.vectors.len()
    }

    /// Appends the records of the particles at `indices`, in that order, to `out`.
    ///
    /// ```
    /// use sph_core::{Particles, ParticleInit};
    /// use glam::DVec2;
    /// let mut a = Particles::<DVec2>::new();
    /// a.add_fluid(ParticleInit { x: DVec2::X, v: DVec2::Y, m: 2.0, rho: 1000.0 });
    /// a.add_boundary(ParticleInit { x: DVec2::ZERO, v: DVec2::ZERO, m: 2.0, rho: 1000.0 });
    /// let mut words = Vec::new();
    /// a.pack(&[1, 0], &mut words);
    /// let mut b = Particles::<DVec2>::new();
    /// b.append_records(&words);
    /// assert_eq!((b.n_fluid(), b.n_boundary()), (1, 1));
    /// assert_eq!(b.ids(), a.ids());
    /// assert_eq!(b.v()[0], DVec2::Y);
    /// ```
    pub fn pack(&self, indices: &[usize], out: &mut Vec<u64>) {
        out.reserve(indices.len() * self.record_words());
        for &i in indices {
            out.push(self.id[i]);
            for x in [self.x[i], self.v[i], self.a[i]] {
                out.extend((0..V::DIM).map(|k| word(x.component(k))));
            }
            out.extend([word(self.m[i]), word(self.rho[i]), word(self.p[i])]);
            self.pack_extra(i, out);
        }
    }

    /// Appends particle `i`'s optional fields, scalars then vectors, in registration order.
    fn pack_extra(&self, i: usize, out: &mut Vec<u64>) {
        out.extend(self.extra.scalars.iter().map(|c| word(c.data[i])));
        for c in &self.extra.vectors {
            out.extend((0..V::DIM).map(|k| word(c.data[i].component(k))));
        }
    }

    /// Writes the optional fields of particle `i` from `r`, the words [`Particles::pack_extra`]
    /// wrote.
    fn write_extra(&mut self, i: usize, r: &[u64]) {
        let (mut o, d) = (0, V::DIM);
        for c in &mut self.extra.scalars {
            c.data[i] = real(r[o]);
            o += 1;
        }
        for c in &mut self.extra.vectors {
            c.data[i] = V::from_fn(|k| real(r[o + k]));
            o += d;
        }
    }

    /// Writes record `r` over particle `i`, every field but the id.
    fn write_record(&mut self, i: usize, r: &[u64]) {
        let d = V::DIM;
        let vec_at = |o: usize| V::from_fn(|k| real(r[o + k]));
        (self.x[i], self.v[i], self.a[i]) = (vec_at(1), vec_at(1 + d), vec_at(1 + 2 * d));
        let o = 1 + 3 * d;
        (self.m[i], self.rho[i], self.p[i]) = (real(r[o]), real(r[o + 1]), real(r[o + 2]));
        self.write_extra(i, &r[o + 3..]);
    }

    /// Appends the particles of `words` (records of a store with this store's field layout),
    /// each to its kind's range by its id ([`crate::BOUNDARY_ID_BIT`]): fluid records go
    /// behind the fluid (the boundary particle there moves to the end, as in
    /// [`Particles::add_fluid`]), boundary records at the end. Ids are kept as they are, so the
    /// caller keeps them unique.
    ///
    /// # Panics
    /// If `words` is not a whole number of records.
    pub fn append_records(&mut self, words: &[u64]) {
        let n = self.record_words();
        assert!(words.len().is_multiple_of(n), "{} words are not a whole number of {n}-word records", words.len());
        for r in words.chunks_exact(n) {
            let id = r[0];
            let init = crate::ParticleInit { x: V::ZERO, v: V::ZERO, m: V::Real::zero(), rho: V::Real::zero() };
            self.push(id, init);
            let last = self.len() - 1;
            self.write_record(last, r);
            if !is_boundary_id(id) {
                let n_fluid = self.n_fluid;
                if last != n_fluid {
                    for c in self.columns() {
                        c.swap(n_fluid, last);
                    }
                }
                self.n_fluid += 1;
            }
        }
    }

    /// Writes the records of `words` over the particles at `indices` (one record each, in
    /// order): a halo copy brought up to its original.
    ///
    /// # Panics
    /// If the counts differ or a record's id is not that of the particle it is written over.
    pub fn overwrite_records(&mut self, indices: &[usize], words: &[u64]) {
        let n = self.record_words();
        assert_eq!(words.len(), indices.len() * n, "one {n}-word record per index");
        for (&i, r) in indices.iter().zip(words.chunks_exact(n)) {
            assert_eq!(self.id[i], r[0], "record of particle {} written over particle {}", r[0], self.id[i]);
            self.write_record(i, r);
        }
    }

    /// Words per rates record: `1 + DIM + 2 + n_scalars + DIM n_vectors` (see
    /// [`Particles::pack_rates`]).
    pub fn rates_words(&self) -> usize {
        1 + V::DIM + 2 + self.extra_words()
    }

    /// Appends the rates records of the particles at `indices` to `out`: the id, then what a
    /// rates evaluation may write — `a`, `rho`, `p` and every optional field — and not the
    /// state only integrators change (`x`, `v`, `m`; the contract of `sph_physics::Plugin`).
    /// A halo copy is brought up to its original after each stage of an evaluation with it
    /// ([`Particles::overwrite_rates`]), at 40–60% of a full record's words.
    pub fn pack_rates(&self, indices: &[usize], out: &mut Vec<u64>) {
        out.reserve(indices.len() * self.rates_words());
        for &i in indices {
            out.push(self.id[i]);
            out.extend((0..V::DIM).map(|k| word(self.a[i].component(k))));
            out.extend([word(self.rho[i]), word(self.p[i])]);
            self.pack_extra(i, out);
        }
    }

    /// Writes the rates records of `words` ([`Particles::pack_rates`]) over the particles at
    /// `indices`.
    ///
    /// # Panics
    /// If the counts differ or a record's id is not that of the particle it is written over.
    pub fn overwrite_rates(&mut self, indices: &[usize], words: &[u64]) {
        let n = self.rates_words();
        let d = V::DIM;
        assert_eq!(words.len(), indices.len() * n, "one {n}-word rates record per index");
        for (&i, r) in indices.iter().zip(words.chunks_exact(n)) {
            assert_eq!(self.id[i], r[0], "record of particle {} written over particle {}", r[0], self.id[i]);
            self.a[i] = V::from_fn(|k| real(r[1 + k]));
            (self.rho[i], self.p[i]) = (real(r[1 + d]), real(r[2 + d]));
            self.write_extra(i, &r[3 + d..]);
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{ParticleInit, Particles};
    use glam::Vec3;

    fn store() -> Particles<Vec3> {
        let mut p = Particles::<Vec3>::new();
        for i in 0..5 {
            let x = Vec3::new(i as f32 * 0.1, 0.3, 1.0 / 3.0);
            p.add_fluid(ParticleInit { x, v: Vec3::splat(0.7 + i as f32), m: 1.25, rho: 999.9 });
            p.add_boundary(ParticleInit { x: -x, v: Vec3::ZERO, m: 1.5, rho: 1000.1 });
        }
        let t = p.register_scalar("temperature", 293.15).unwrap();
        let n = p.register_vector("normal", Vec3::ZERO).unwrap();
        p.scalar_mut(t)[3] = f32::MIN_POSITIVE;
        p.vector_mut(n)[6] = Vec3::new(1e-30, -0.0, f32::MAX);
        p.fields_mut().a[2] = Vec3::new(0.1, 0.2, 0.3);
        p.fields_mut().p[7] = 12.5;
        p
    }

    /// Every field of every particle comes back bit for bit, fluid and boundary in their
    /// ranges.
    #[test]
    fn a_round_trip_is_exact() {
        let a = store();
        let all: Vec<usize> = (0..a.len()).rev().collect();
        let mut words = Vec::new();
        a.pack(&all, &mut words);
        assert_eq!(words.len(), all.len() * a.record_words());
        let mut b = store();
        b.remove(&(0..b.len()).collect::<Vec<_>>()).unwrap();
        b.append_records(&words);
        assert_eq!((b.n_fluid(), b.n_boundary()), (5, 5));
        assert!(b.ids()[..5].iter().all(|&id| !crate::is_boundary_id(id)));
        let by_id = |p: &Particles<Vec3>| {
            let mut order: Vec<usize> = (0..p.len()).collect();
            order.sort_by_key(|&i| p.ids()[i]);
            let mut words = Vec::new();
            p.pack(&order, &mut words);
            words
        };
        let (again, orig) = (by_id(&b), by_id(&a));
        assert_eq!(again, orig);
    }

    /// An overwrite changes the state of the named particles only, and refuses a record of
    /// another particle.
    #[test]
    fn an_overwrite_takes_the_record_of_the_same_particle() {
        let mut a = store();
        let mut b = store();
        b.fields_mut().rho[4] = 1.0;
        b.fields_mut().v[1] = Vec3::ZERO;
        let mut words = Vec::new();
        b.pack(&[4, 1], &mut words);
        a.overwrite_records(&[4, 1], &words);
        assert_eq!(a.rho()[4], 1.0);
        assert_eq!(a.v()[1], Vec3::ZERO);
        assert_eq!(a.v()[0], Vec3::splat(0.7));
        let wrong = std::panic::catch_unwind(move || a.overwrite_records(&[4, 2], &words));
        assert!(wrong.is_err());
    }

    /// A rates record carries `a`, `rho`, `p` and the optional fields, and leaves `x`, `v`
    /// and `m` alone.
    #[test]
    fn a_rates_record_leaves_the_state_alone() {
        let mut a = store();
        let mut b = store();
        {
            let f = b.fields_mut();
            (f.a[2], f.rho[2], f.p[2], f.x[2], f.v[2], f.m[2]) = (Vec3::X, 1.0, 2.0, Vec3::Y, Vec3::Z, 3.0);
        }
        let t = b.scalar_handle("temperature").unwrap();
        b.scalar_mut(t)[2] = 400.0;
        let mut words = Vec::new();
        b.pack_rates(&[2], &mut words);
        assert_eq!(words.len(), a.rates_words());
        a.overwrite_rates(&[2], &words);
        assert_eq!((a.a()[2], a.rho()[2], a.p()[2], a.scalar(t)[2]), (Vec3::X, 1.0, 2.0, 400.0));
        assert_ne!(a.x()[2], Vec3::Y);
        assert_ne!(a.v()[2], Vec3::Z);
        assert_ne!(a.m()[2], 3.0);
    }
}
