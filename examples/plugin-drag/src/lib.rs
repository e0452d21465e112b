//! # sph-plugin-drag — a downstream plugin, written with sph's public API only
//!
//! [`LinearDrag`] adds `dv_a/dt += −k (v_a − v_ambient)` to every fluid particle (Stokes drag
//! of a porous medium or a sponge layer), and counts its own calls in a field of its own,
//! registered by name, to show both halves of the plugin API: declaring fields and writing
//! rates. The acceptance test (`tests/drag_in_a_scene.rs`) runs it in a scene and checks the
//! velocity decay against `v(t) = v0 e^(−k t)`.

use rayon::prelude::*;
use sph_core::{FieldError, Particles, ScalarField};
use sph_kernels::prelude::*;
use sph_physics::{Access, FieldUse, Plugin, Stage, StepContext};

/// The name of the field where [`LinearDrag`] accumulates the work of the drag per unit mass.
pub const DRAG_WORK: &str = "drag.work_rate";

/// Linear drag towards an ambient velocity: `dv_a/dt += −k (v_a − v_ambient)`.
pub struct LinearDrag<V: SphVector> {
    /// Drag coefficient `k` (1/s).
    pub k: f64,
    /// The ambient velocity.
    pub ambient: V,
    work: Option<ScalarField>,
}

impl<V: SphVector> LinearDrag<V> {
    /// Drag with coefficient `k` towards `ambient`.
    pub fn new(k: f64, ambient: V) -> Self {
        Self { k, ambient, work: None }
    }
}

impl<V: SphVector, K: Kernel> Plugin<V, K> for LinearDrag<V> {
    fn name(&self) -> &'static str {
        "linear_drag"
    }
    fn stage(&self) -> Stage {
        Stage::Forces
    }
    fn fields(&self) -> Vec<FieldUse> {
        vec![FieldUse { name: DRAG_WORK, scalar: true, access: Access::Write }]
    }
    fn init(&mut self, particles: &mut Particles<V>) -> Result<(), FieldError> {
        self.work = Some(particles.scalar_handle(DRAG_WORK)?);
        Ok(())
    }
    fn run(&mut self, _ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        let k = V::Real::of(self.k);
        let ambient = self.ambient;
        let f = particles.fields_mut();
        let n = f.n_fluid;
        let work = &mut f.extra.scalar_mut(self.work.expect("init looked it up"))[..n];
        f.a[..n].par_iter_mut().zip(&f.v[..n]).zip(work).for_each(|((a, v), w)| {
            let drag = (*v - ambient) * (-k);
            *a += drag;
            *w = drag.dot(*v); // power per unit mass, P = F·v / m
        });
    }
}
