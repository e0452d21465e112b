//! [`Particles`]: the structure-of-arrays particle store.

use crate::fields::{FieldError, FieldSet, ScalarField, VectorField};
use rayon::prelude::*;
use sph_kernels::prelude::*;
use thiserror::Error;

/// The top bit of a boundary particle's id: boundary ids sort after every fluid id, so a
/// neighbour list sorted by id holds its fluid neighbours first, then its boundary ones.
pub const BOUNDARY_ID_BIT: u64 = 1 << 63;

/// Whether a global id belongs to a boundary (wall) particle.
#[inline(always)]
pub fn is_boundary_id(id: u64) -> bool {
    id & BOUNDARY_ID_BIT != 0
}

/// The initial state of one particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleInit<V: SphVector> {
    /// Position `r`.
    pub x: V,
    /// Velocity `v`.
    pub v: V,
    /// Mass `m`.
    pub m: V::Real,
    /// Density `ρ`.
    pub rho: V::Real,
}

/// Errors of store operations.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum StoreError {
    /// A permutation is not a bijection of `0..len` that keeps the fluid and boundary ranges.
    #[error("invalid permutation: {0}")]
    BadPermutation(String),
    /// An index is out of range.
    #[error("particle index {index} out of range (store holds {len})")]
    IndexOutOfRange {
        /// The index.
        index: usize,
        /// The store size.
        len: usize,
    },
}

/// Operations every column supports, so that all fields stay in step.
pub(crate) trait ColumnOps {
    fn swap(&mut self, i: usize, j: usize);
    fn truncate(&mut self, len: usize);
    /// `new[k] = old[perm[k]]` (also for a `perm` that selects a subset).
    fn permute(&mut self, perm: &[usize]);
}

impl<T: Copy + Send + Sync> ColumnOps for Vec<T> {
    fn swap(&mut self, i: usize, j: usize) {
        self.as_mut_slice().swap(i, j);
    }
    fn truncate(&mut self, len: usize) {
        Vec::truncate(self, len);
    }
    fn permute(&mut self, perm: &[usize]) {
        let permuted: Vec<T> = perm.par_iter().with_min_len(4096).map(|&old| self[old]).collect();
        *self = permuted;
    }
}

/// The particle store: one contiguous array per field (structure of arrays), so that loops
/// stream only the fields they touch.
///
/// **Core fields**, always present: global id, position `x`, velocity `v`, acceleration `a`
/// (`dv/dt`), mass `m`, density `rho`, pressure `p`. **Optional fields** (temperature, colour,
/// normal, curvature, `dρ/dt`, user fields) live in a [`FieldSet`] and are allocated only when
/// registered ([`Particles::register_scalar`]); see [`crate::fields::names`].
///
/// **Fluid and boundary particles share one store**, fluid first: indices
/// `0..n_fluid` are fluid, `n_fluid..len` are boundary (wall) particles. One store means one
/// neighbour search over both kinds (walls need fluid neighbours and vice versa), one set of
/// arrays to reorder, and wall particles carrying the same fields (density, pressure and
/// velocity for the wall conditions). Boundary particles get ids with [`BOUNDARY_ID_BIT`]
/// set, so every neighbour list, sorted by id, holds fluid neighbours first: loops can run
/// fluid–fluid and fluid–boundary interactions separately by splitting the list, with no test
/// per neighbour ([`crate::Sources`]).
///
/// Ids are stable global ids, assigned in order of creation (fluid `0, 1, …`, boundary
/// `BOUNDARY_ID_BIT | 0, …`); neighbour sums run in id order, so results do not depend on the
/// internal particle order. Adding, removing and permuting keep every field in step.
///
/// ```
/// use sph_core::{Particles, ParticleInit};
/// use glam::DVec2;
/// let mut p = Particles::<DVec2>::new();
/// p.add_fluid(ParticleInit { x: DVec2::ZERO, v: DVec2::X, m: 1.0, rho: 1000.0 });
/// p.add_boundary(ParticleInit { x: DVec2::Y, v: DVec2::ZERO, m: 1.0, rho: 1000.0 });
/// p.add_fluid(ParticleInit { x: DVec2::ONE, v: DVec2::ZERO, m: 1.0, rho: 1000.0 });
/// assert_eq!((p.n_fluid(), p.n_boundary()), (2, 1));
/// assert_eq!(p.x()[2], DVec2::Y); // the boundary particle stays behind the fluid ones
/// let t = p.register_scalar("temperature", 293.0).unwrap();
/// assert_eq!(p.scalar(t), &[293.0, 293.0, 293.0]);
/// assert!(p.scalar_handle("temprature").is_err()); // a typo is an error, not a new field
/// ```
#[derive(Debug, Default)]
pub struct Particles<V: SphVector> {
    pub(crate) n_fluid: usize,
    pub(crate) id: Vec<u64>,
    pub(crate) x: Vec<V>,
    pub(crate) v: Vec<V>,
    pub(crate) a: Vec<V>,
    pub(crate) m: Vec<V::Real>,
    pub(crate) rho: Vec<V::Real>,
    pub(crate) p: Vec<V::Real>,
    pub(crate) extra: FieldSet<V>,
    pub(crate) next_fluid_id: u64,
    pub(crate) next_boundary_id: u64,
}

impl<V: SphVector> Clone for Particles<V> {
    fn clone(&self) -> Self {
        let mut copy = Self::new();
        copy.clone_from(self);
        copy
    }
    /// Copies every field into `self`'s existing arrays: a snapshot of the state taken every
    /// step (the last good state a guard rewinds to) allocates nothing once sized.
    fn clone_from(&mut self, src: &Self) {
        self.n_fluid = src.n_fluid;
        self.id.clone_from(&src.id);
        self.x.clone_from(&src.x);
        self.v.clone_from(&src.v);
        self.a.clone_from(&src.a);
        self.m.clone_from(&src.m);
        self.rho.clone_from(&src.rho);
        self.p.clone_from(&src.p);
        self.extra.clone_from(&src.extra);
        self.next_fluid_id = src.next_fluid_id;
        self.next_boundary_id = src.next_boundary_id;
    }
}

/// Mutable views of every field at once, for loops that read some fields and write others
/// (`let FieldsMut { x, a, .. } = particles.fields_mut();`).
pub struct FieldsMut<'a, V: SphVector> {
    /// Global ids (read-only: ids are stable).
    pub id: &'a [u64],
    /// Positions.
    pub x: &'a mut [V],
    /// Velocities.
    pub v: &'a mut [V],
    /// Accelerations `dv/dt`.
    pub a: &'a mut [V],
    /// Masses.
    pub m: &'a mut [V::Real],
    /// Densities.
    pub rho: &'a mut [V::Real],
    /// Pressures.
    pub p: &'a mut [V::Real],
    /// The optional fields.
    pub extra: &'a mut FieldSet<V>,
    /// The number of fluid particles (indices `0..n_fluid`).
    pub n_fluid: usize,
}

impl<V: SphVector> Particles<V> {
    /// An empty store.
    pub fn new() -> Self {
        Self {
            n_fluid: 0,
            id: Vec::new(),
            x: Vec::new(),
            v: Vec::new(),
            a: Vec::new(),
            m: Vec::new(),
            rho: Vec::new(),
            p: Vec::new(),
            extra: FieldSet::default(),
            next_fluid_id: 0,
            next_boundary_id: 0,
        }
    }

    /// All particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// Whether the store is empty.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Fluid particles, indices `0..n_fluid`.
    pub fn n_fluid(&self) -> usize {
        self.n_fluid
    }
    /// Boundary particles, indices `n_fluid..len`.
    pub fn n_boundary(&self) -> usize {
        self.len() - self.n_fluid
    }
    /// The fluid index range.
    pub fn fluid(&self) -> std::ops::Range<usize> {
        0..self.n_fluid
    }
    /// The boundary index range.
    pub fn boundary(&self) -> std::ops::Range<usize> {
        self.n_fluid..self.len()
    }

    pub(crate) fn push(&mut self, id: u64, init: ParticleInit<V>) {
        self.id.push(id);
        self.x.push(init.x);
        self.v.push(init.v);
        self.a.push(V::ZERO);
        self.m.push(init.m);
        self.rho.push(init.rho);
        self.p.push(V::Real::zero());
        for c in &mut self.extra.scalars {
            c.data.push(c.default);
        }
        for c in &mut self.extra.vectors {
            c.data.push(c.default);
        }
    }

    pub(crate) fn columns(&mut self) -> Vec<&mut dyn ColumnOps> {
        let mut cols: Vec<&mut dyn ColumnOps> =
            vec![&mut self.id, &mut self.x, &mut self.v, &mut self.a, &mut self.m, &mut self.rho, &mut self.p];
        cols.extend(self.extra.scalars.iter_mut().map(|c| &mut c.data as &mut dyn ColumnOps));
        cols.extend(self.extra.vectors.iter_mut().map(|c| &mut c.data as &mut dyn ColumnOps));
        cols
    }

    /// Adds a fluid particle and returns its id. It goes to index `n_fluid` (the first
    /// boundary particle, if any, moves to the end: order within a kind is free, since sums
    /// run in id order).
    pub fn add_fluid(&mut self, init: ParticleInit<V>) -> u64 {
        let id = self.next_fluid_id;
        self.next_fluid_id += 1;
        self.push(id, init);
        let (last, n_fluid) = (self.len() - 1, self.n_fluid);
        if last != n_fluid {
            for c in self.columns() {
                c.swap(n_fluid, last);
            }
        }
        self.n_fluid += 1;
        id
    }

    /// Adds a boundary (wall) particle and returns its id (with [`BOUNDARY_ID_BIT`] set).
    pub fn add_boundary(&mut self, init: ParticleInit<V>) -> u64 {
        let id = BOUNDARY_ID_BIT | self.next_boundary_id;
        self.next_boundary_id += 1;
        self.push(id, init);
        id
    }

    /// Removes the particles at `indices` (any order, duplicates ignored), keeping every field
    /// in step and the fluid particles first. Returns the removed ids, in the order removed.
    pub fn remove(&mut self, indices: &[usize]) -> Result<Vec<u64>, StoreError> {
        let mut idx: Vec<usize> = indices.to_vec();
        idx.sort_unstable();
        idx.dedup();
        if let Some(&i) = idx.last().filter(|&&i| i >= self.len()) {
            return Err(StoreError::IndexOutOfRange { index: i, len: self.len() });
        }
        let mut removed = Vec::with_capacity(idx.len());
        // from the highest index down, so that lower indices stay valid
        for &i in idx.iter().rev() {
            removed.push(self.id[i]);
            let mut len = self.len();
            let mut n_fluid = self.n_fluid;
            let mut cols = self.columns();
            if i < n_fluid {
                // move the last fluid particle into the hole, then the last particle into its slot
                for c in cols.iter_mut() {
                    c.swap(i, n_fluid - 1);
                }
                for c in cols.iter_mut() {
                    c.swap(n_fluid - 1, len - 1);
                }
                n_fluid -= 1;
            } else {
                for c in cols.iter_mut() {
                    c.swap(i, len - 1);
                }
            }
            len -= 1;
            for c in cols.iter_mut() {
                c.truncate(len);
            }
            drop(cols);
            self.n_fluid = n_fluid;
        }
        Ok(removed)
    }

    /// Removes the particles at `indices` (any order, duplicates ignored) and keeps the others
    /// in their order (fluid first): one pass over every field, where [`Particles::remove`]
    /// moves particles into the holes. For removing many particles from a store in a
    /// cache-friendly order (a sub-domain's halo), keeping that order. Returns the removed
    /// ids, in store order.
    ///
    /// ```
    /// use sph_core::{Particles, ParticleInit};
    /// use glam::DVec2;
    /// let mut p = Particles::<DVec2>::new();
    /// for i in 0..5 {
    ///     p.add_fluid(ParticleInit { x: DVec2::splat(i as f64), v: DVec2::ZERO, m: 1.0, rho: 1.0 });
    /// }
    /// assert_eq!(p.remove_in_order(&[3, 0]).unwrap(), vec![0, 3]);
    /// assert_eq!(p.ids(), &[1, 2, 4]);
    /// ```
    pub fn remove_in_order(&mut self, indices: &[usize]) -> Result<Vec<u64>, StoreError> {
        let mut gone = vec![false; self.len()];
        for &i in indices {
            *gone.get_mut(i).ok_or(StoreError::IndexOutOfRange { index: i, len: self.len() })? = true;
        }
        let removed: Vec<u64> = (0..self.len()).filter(|&i| gone[i]).map(|i| self.id[i]).collect();
        if removed.is_empty() {
            return Ok(removed);
        }
        let kept: Vec<usize> = (0..self.len()).filter(|&i| !gone[i]).collect();
        let n_fluid = kept.partition_point(|&i| i < self.n_fluid);
        for c in self.columns() {
            c.permute(&kept);
        }
        self.n_fluid = n_fluid;
        Ok(removed)
    }

    /// Reorders every field by `perm` (`new[k] = old[perm[k]]`), e.g. into Morton order for
    /// cache-friendly loops ([`crate::morton_permutation`]). `perm` must be a bijection of
    /// `0..len` mapping the fluid range onto itself (and so the boundary range too).
    pub fn permute(&mut self, perm: &[usize]) -> Result<(), StoreError> {
        let n = self.len();
        if perm.len() != n {
            return Err(StoreError::BadPermutation(format!("length {} for {n} particles", perm.len())));
        }
        let mut seen = vec![false; n];
        for (k, &old) in perm.iter().enumerate() {
            if old >= n || seen[old] {
                return Err(StoreError::BadPermutation(format!("entry {k} = {old} is out of range or repeated")));
            }
            if (k < self.n_fluid) != (old < self.n_fluid) {
                return Err(StoreError::BadPermutation(format!(
                    "entry {k} = {old} moves a particle between the fluid (0..{}) and boundary ranges",
                    self.n_fluid
                )));
            }
            seen[old] = true;
        }
        for c in self.columns() {
            c.permute(perm);
        }
        Ok(())
    }

    /// Global ids.
    pub fn ids(&self) -> &[u64] {
        &self.id
    }
    /// Positions.
    pub fn x(&self) -> &[V] {
        &self.x
    }
    /// Velocities.
    pub fn v(&self) -> &[V] {
        &self.v
    }
    /// Accelerations.
    pub fn a(&self) -> &[V] {
        &self.a
    }
    /// Masses.
    pub fn m(&self) -> &[V::Real] {
        &self.m
    }
    /// Densities.
    pub fn rho(&self) -> &[V::Real] {
        &self.rho
    }
    /// Pressures.
    pub fn p(&self) -> &[V::Real] {
        &self.p
    }
    /// Mutable views of every field at once.
    pub fn fields_mut(&mut self) -> FieldsMut<'_, V> {
        FieldsMut {
            id: &self.id,
            x: &mut self.x,
            v: &mut self.v,
            a: &mut self.a,
            m: &mut self.m,
            rho: &mut self.rho,
            p: &mut self.p,
            extra: &mut self.extra,
            n_fluid: self.n_fluid,
        }
    }
    /// The optional fields.
    pub fn extra(&self) -> &FieldSet<V> {
        &self.extra
    }

    /// Registers (or finds) the scalar field `name`, filled with `default` for existing and
    /// future particles. Registering an existing name returns its handle.
    pub fn register_scalar(&mut self, name: &str, default: V::Real) -> Result<ScalarField, FieldError> {
        let n = self.len();
        self.extra.register_scalar(name, default, n)
    }
    /// Registers (or finds) the vector field `name`.
    pub fn register_vector(&mut self, name: &str, default: V) -> Result<VectorField, FieldError> {
        let n = self.len();
        self.extra.register_vector(name, default, n)
    }
    /// The handle of a registered scalar field (a clear error if it does not exist).
    pub fn scalar_handle(&self, name: &str) -> Result<ScalarField, FieldError> {
        self.extra.scalar_handle(name)
    }
    /// The handle of a registered vector field.
    pub fn vector_handle(&self, name: &str) -> Result<VectorField, FieldError> {
        self.extra.vector_handle(name)
    }
    /// A scalar field's values.
    pub fn scalar(&self, f: ScalarField) -> &[V::Real] {
        self.extra.scalar(f)
    }
    /// A scalar field's values, mutable.
    pub fn scalar_mut(&mut self, f: ScalarField) -> &mut [V::Real] {
        self.extra.scalar_mut(f)
    }
    /// A vector field's values.
    pub fn vector(&self, f: VectorField) -> &[V] {
        self.extra.vector(f)
    }
    /// A vector field's values, mutable.
    pub fn vector_mut(&mut self, f: VectorField) -> &mut [V] {
        self.extra.vector_mut(f)
    }

    /// Heap memory of all fields, in bytes.
    pub fn memory_bytes(&self) -> usize {
        self.id.capacity() * 8
            + (self.x.capacity() + self.v.capacity() + self.a.capacity()) * std::mem::size_of::<V>()
            + (self.m.capacity() + self.rho.capacity() + self.p.capacity()) * std::mem::size_of::<V::Real>()
            + self.extra.memory_bytes()
    }
}
