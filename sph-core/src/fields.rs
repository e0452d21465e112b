//! Optional per-particle fields, registered by name and reached through typed handles.

use sph_kernels::prelude::*;
use thiserror::Error;

/// Well-known names of the optional fields used by the physics plugins. A plugin that reads
/// or writes one registers it; a scene that names no such plugin never allocates it.
pub mod names {
    /// Density rate `dρ/dt` (continuity equation), scalar.
    pub const DRHO_DT: &str = "drho_dt";
    /// Temperature `T`, scalar.
    pub const TEMPERATURE: &str = "temperature";
    /// Temperature rate `dT/dt`, scalar.
    pub const DTEMPERATURE_DT: &str = "dtemperature_dt";
    /// Thermal conductivity `k` (W m⁻¹ K⁻¹), scalar; 0 makes a particle adiabatic.
    pub const CONDUCTIVITY: &str = "conductivity";
    /// Specific heat capacity `c_p` (J kg⁻¹ K⁻¹), scalar.
    pub const HEAT_CAPACITY: &str = "heat_capacity";
    /// Colour function / phase indicator `c`, scalar.
    pub const COLOUR: &str = "colour";
    /// Surface normal `n`, vector.
    pub const NORMAL: &str = "normal";
    /// Interface curvature `κ`, scalar.
    pub const CURVATURE: &str = "curvature";
    /// Renormalised density gradient `⟨∇ρ⟩^L` (Antuono's δ-SPH), vector.
    pub const GRAD_RHO: &str = "grad_rho";
    /// Advection-velocity correction `δv` (particle shifting, transport velocity), vector:
    /// fluid particles are advected with `v + δv` instead of `v`.
    pub const SHIFT_VELOCITY: &str = "shift_velocity";
}

/// A typed handle to a registered scalar field (one `Real` per particle).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ScalarField(pub(crate) usize);

/// A typed handle to a registered vector field (one `V` per particle).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct VectorField(pub(crate) usize);

/// Errors of field registration and look-up.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum FieldError {
    /// No field of that name and type exists.
    #[error("no {kind} field named `{name}`; registered {kind} fields: [{available}]")]
    Missing {
        /// `"scalar"` or `"vector"`.
        kind: &'static str,
        /// The requested name.
        name: String,
        /// The registered names, comma-separated.
        available: String,
    },
    /// A field of that name exists with the other type.
    #[error("field `{name}` is registered as a {existing} field, not as a {requested} field")]
    WrongType {
        /// The name.
        name: String,
        /// Its registered type.
        existing: &'static str,
        /// The requested type.
        requested: &'static str,
    },
}

#[derive(Debug)]
pub(crate) struct Column<T> {
    pub(crate) name: String,
    pub(crate) data: Vec<T>,
    pub(crate) default: T,
}

impl<T: Clone> Clone for Column<T> {
    fn clone(&self) -> Self {
        Self { name: self.name.clone(), data: self.data.clone(), default: self.default.clone() }
    }
    /// Reuses the allocations: a snapshot taken every step allocates nothing once sized.
    fn clone_from(&mut self, src: &Self) {
        self.name.clone_from(&src.name);
        self.data.clone_from(&src.data);
        self.default.clone_from(&src.default);
    }
}

/// The optional fields of a particle store: named scalar and vector columns, each one value
/// per particle, kept in step with the core fields by [`crate::Particles`] (adding, removing,
/// permuting). Allocated only when registered.
#[derive(Debug, Default)]
pub struct FieldSet<V: SphVector> {
    pub(crate) scalars: Vec<Column<V::Real>>,
    pub(crate) vectors: Vec<Column<V>>,
}

impl<V: SphVector> Clone for FieldSet<V> {
    fn clone(&self) -> Self {
        Self { scalars: self.scalars.clone(), vectors: self.vectors.clone() }
    }
    /// Reuses the allocations of every column ([`crate::Particles::clone_from`]).
    fn clone_from(&mut self, src: &Self) {
        self.scalars.clone_from(&src.scalars);
        self.vectors.clone_from(&src.vectors);
    }
}

fn names_of<T>(cols: &[Column<T>]) -> String {
    cols.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
}

impl<V: SphVector> FieldSet<V> {
    pub(crate) fn register_scalar(
        &mut self,
        name: &str,
        default: V::Real,
        len: usize,
    ) -> Result<ScalarField, FieldError> {
        if self.vectors.iter().any(|c| c.name == name) {
            return Err(FieldError::WrongType { name: name.into(), existing: "vector", requested: "scalar" });
        }
        if let Some(i) = self.scalars.iter().position(|c| c.name == name) {
            return Ok(ScalarField(i));
        }
        self.scalars.push(Column { name: name.into(), data: vec![default; len], default });
        Ok(ScalarField(self.scalars.len() - 1))
    }
    pub(crate) fn register_vector(&mut self, name: &str, default: V, len: usize) -> Result<VectorField, FieldError> {
        if self.scalars.iter().any(|c| c.name == name) {
            return Err(FieldError::WrongType { name: name.into(), existing: "scalar", requested: "vector" });
        }
        if let Some(i) = self.vectors.iter().position(|c| c.name == name) {
            return Ok(VectorField(i));
        }
        self.vectors.push(Column { name: name.into(), data: vec![default; len], default });
        Ok(VectorField(self.vectors.len() - 1))
    }
    /// The handle of the scalar field `name`, or a clear error naming what exists.
    pub fn scalar_handle(&self, name: &str) -> Result<ScalarField, FieldError> {
        match self.scalars.iter().position(|c| c.name == name) {
            Some(i) => Ok(ScalarField(i)),
            None if self.vectors.iter().any(|c| c.name == name) => {
                Err(FieldError::WrongType { name: name.into(), existing: "vector", requested: "scalar" })
            }
            None => Err(FieldError::Missing { kind: "scalar", name: name.into(), available: names_of(&self.scalars) }),
        }
    }
    /// The handle of the vector field `name`, or a clear error naming what exists.
    pub fn vector_handle(&self, name: &str) -> Result<VectorField, FieldError> {
        match self.vectors.iter().position(|c| c.name == name) {
            Some(i) => Ok(VectorField(i)),
            None if self.scalars.iter().any(|c| c.name == name) => {
                Err(FieldError::WrongType { name: name.into(), existing: "scalar", requested: "vector" })
            }
            None => Err(FieldError::Missing { kind: "vector", name: name.into(), available: names_of(&self.vectors) }),
        }
    }
    /// The values of a scalar field.
    pub fn scalar(&self, f: ScalarField) -> &[V::Real] {
        &self.scalars[f.0].data
    }
    /// The values of a scalar field, mutable.
    pub fn scalar_mut(&mut self, f: ScalarField) -> &mut [V::Real] {
        &mut self.scalars[f.0].data
    }
    /// The values of a vector field.
    pub fn vector(&self, f: VectorField) -> &[V] {
        &self.vectors[f.0].data
    }
    /// The values of a vector field, mutable.
    pub fn vector_mut(&mut self, f: VectorField) -> &mut [V] {
        &mut self.vectors[f.0].data
    }
    /// A scalar field to write beside a vector field to read (they live in separate
    /// columns, so the two borrows coexist).
    pub fn scalar_mut_and_vector(&mut self, s: ScalarField, v: VectorField) -> (&mut [V::Real], &[V]) {
        (&mut self.scalars[s.0].data, &self.vectors[v.0].data)
    }
    /// A vector field mutable and a scalar field read-only, at once.
    pub fn vector_mut_and_scalar(&mut self, v: VectorField, s: ScalarField) -> (&mut [V], &[V::Real]) {
        (&mut self.vectors[v.0].data, &self.scalars[s.0].data)
    }
    /// A scalar field to write beside `N` vector fields to read, at once (separate columns);
    /// a `None` handle reads as an empty slice.
    pub fn scalar_mut_and_vectors<const N: usize>(
        &mut self,
        write: ScalarField,
        read: [Option<VectorField>; N],
    ) -> (&mut [V::Real], [&[V]; N]) {
        let vectors = &self.vectors;
        (&mut self.scalars[write.0].data, read.map(|v| v.map_or(&[][..], |v| vectors[v.0].data.as_slice())))
    }
    /// One scalar field mutable and `N` others read-only, at once (a rate computed from several
    /// per-particle properties), without copying.
    ///
    /// # Panics
    /// If a read handle is the written one.
    pub fn scalar_mut_and_scalars<const N: usize>(
        &mut self,
        write: ScalarField,
        read: [ScalarField; N],
    ) -> (&mut [V::Real], [&[V::Real]; N]) {
        assert!(read.iter().all(|r| *r != write), "a field cannot be read and written at once");
        let mut out = None;
        let mut reads: [Option<&[V::Real]>; N] = [None; N];
        for (i, col) in self.scalars.iter_mut().enumerate() {
            if i == write.0 {
                out = Some(col.data.as_mut_slice());
            } else {
                let col: &Column<V::Real> = col;
                for (k, r) in read.iter().enumerate() {
                    if r.0 == i {
                        reads[k] = Some(col.data.as_slice());
                    }
                }
            }
        }
        (out.expect("a registered handle"), reads.map(|r| r.expect("a registered handle")))
    }
    /// The names of the registered scalar fields, in registration order.
    pub fn scalar_names(&self) -> impl Iterator<Item = &str> {
        self.scalars.iter().map(|c| c.name.as_str())
    }
    /// The names of the registered vector fields, in registration order.
    pub fn vector_names(&self) -> impl Iterator<Item = &str> {
        self.vectors.iter().map(|c| c.name.as_str())
    }
    /// Every scalar field: (name, values), in registration order.
    pub fn scalar_columns(&self) -> impl Iterator<Item = (&str, &[V::Real])> {
        self.scalars.iter().map(|c| (c.name.as_str(), c.data.as_slice()))
    }
    /// Every vector field: (name, values), in registration order.
    pub fn vector_columns(&self) -> impl Iterator<Item = (&str, &[V])> {
        self.vectors.iter().map(|c| (c.name.as_str(), c.data.as_slice()))
    }
    /// Whether no optional field is registered.
    pub fn is_empty(&self) -> bool {
        self.scalars.is_empty() && self.vectors.is_empty()
    }
    pub(crate) fn memory_bytes(&self) -> usize {
        self.scalars.iter().map(|c| c.data.capacity() * std::mem::size_of::<V::Real>()).sum::<usize>()
            + self.vectors.iter().map(|c| c.data.capacity() * std::mem::size_of::<V>()).sum::<usize>()
    }
}
