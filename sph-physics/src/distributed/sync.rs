//! [`HaloSync`]: the collective operations an evaluation may need between its sweeps — an
//! implicit solver's iterations — and [`HaloLink`], which provides them from a [`Halo`].

use super::Halo;
use sph_core::ExactSum;
use sph_kernels::prelude::*;
use std::sync::Mutex;

/// What a pressure solver (or any part of an evaluation that iterates) asks of the ranks of
/// a distributed run, through [`crate::StepContext::halo`]. Every method is collective: all
/// ranks call it in the same order.
pub trait HaloSync<V: SphVector>: Sync {
    /// Writes each halo copy's entry of every field in `fields` over with its original's
    /// ([`Halo::refresh_reals`]).
    fn refresh_reals(&self, fields: &mut [&mut [V::Real]]);
    /// As [`HaloSync::refresh_reals`], for a vector field.
    fn refresh_vectors(&self, field: &mut [V]);
    /// The sum over all ranks of each rank's exact sum `local` (rounded once, so the same
    /// bits whatever the rank count) and of its term count `count`.
    fn sum_and_count(&self, local: &ExactSum, count: u64) -> (f64, u64);
    /// Whether `local` is true on any rank.
    fn any(&self, local: bool) -> bool;
    /// For each of `ids`, whether that particle is a halo copy here (one lookup of the
    /// decomposition for all of them).
    fn copy_mask(&self, ids: &[u64]) -> Vec<bool>;
}

/// A [`Halo`] shared by reference for the length of one evaluation ([`HaloSync`]).
pub struct HaloLink<'a, V: SphVector>(Mutex<&'a mut (dyn Halo<V> + 'static)>);

impl<'a, V: SphVector> HaloLink<'a, V> {
    /// Lends `halo` to an evaluation.
    pub fn new(halo: &'a mut (dyn Halo<V> + 'static)) -> Self {
        Self(Mutex::new(halo))
    }
    /// The stage refresh of the copies ([`Halo::refresh`]).
    pub fn refresh(&self, particles: &mut sph_core::Particles<V>) {
        self.with(|h| h.refresh(particles));
    }
    fn with<T>(&self, f: impl FnOnce(&mut dyn Halo<V>) -> T) -> T {
        let mut guard = self.0.lock().unwrap_or_else(|e| e.into_inner());
        f(&mut **guard)
    }
}

impl<V: SphVector> HaloSync<V> for HaloLink<'_, V> {
    fn refresh_reals(&self, fields: &mut [&mut [V::Real]]) {
        self.with(|h| h.refresh_reals(fields));
    }
    fn refresh_vectors(&self, field: &mut [V]) {
        self.with(|h| h.refresh_vectors(field));
    }
    fn sum_and_count(&self, local: &ExactSum, count: u64) -> (f64, u64) {
        self.with(|h| global_sum(h, local, count))
    }
    fn any(&self, local: bool) -> bool {
        self.with(|h| h.max(if local { 1.0 } else { 0.0 }) > 0.0)
    }
    fn copy_mask(&self, ids: &[u64]) -> Vec<bool> {
        self.with(|h| ids.iter().map(|&id| h.is_halo(id)).collect())
    }
}

/// The sum over all ranks of each one's exact sum `local`, rounded once — bit-identical to the
/// exact sum of all the terms in one process — and of the counts `count`: every rank's
/// partials ([`ExactSum::partials`]) are gathered on every rank and summed exactly.
pub fn global_sum<V: SphVector>(halo: &mut dyn Halo<V>, local: &ExactSum, count: u64) -> (f64, u64) {
    if halo.size() == 1 {
        return (local.value(), count);
    }
    let mut words = vec![count];
    words.extend(local.partials().iter().map(|x| x.to_bits()));
    let all = halo.all_gather(&words);
    let total = ExactSum::of(all.iter().flat_map(|w| w[1..].iter().map(|&b| f64::from_bits(b))));
    (total.value(), all.iter().map(|w| w[0]).sum())
}
