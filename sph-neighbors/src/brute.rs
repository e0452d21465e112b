//! [`BruteForce`]: the O(N²) oracle every strategy is tested against.

use crate::domain::check_search_radius;
use crate::search::{OrderKeys, within};
use crate::{Domain, Neighbor, NeighborError, NeighborSearch, UpdateInfo, check_positions};
use sph_kernels::prelude::*;

/// Tests every particle against every other: O(N) per query. The reference the other
/// strategies are property-tested against, and adequate for a few hundred particles.
#[derive(Clone, Debug)]
pub struct BruteForce<V: SphVector> {
    radius: V::Real,
    domain: Option<Domain<V>>,
    ids: OrderKeys,
}

impl<V: SphVector> BruteForce<V> {
    /// A brute-force search with the given radius and optional (periodic) domain.
    pub fn new(radius: V::Real, domain: Option<Domain<V>>) -> Result<Self, NeighborError> {
        check_search_radius(radius.as_f64(), domain.as_ref())?;
        Ok(Self { radius, domain, ids: OrderKeys::default() })
    }
}

impl<V: SphVector> NeighborSearch<V> for BruteForce<V> {
    fn name(&self) -> &'static str {
        "brute_force"
    }
    fn radius(&self) -> V::Real {
        self.radius
    }
    fn update(&mut self, x: &[V], ids: &[u64]) -> Result<UpdateInfo, NeighborError> {
        check_positions(x, ids, self.domain.as_ref())?;
        self.ids.set(ids);
        Ok(UpdateInfo { rebuilt: true })
    }
    fn neighbors(&self, a: usize, x: &[V], out: &mut Vec<Neighbor<V>>) {
        self.neighbors_of_point(x[a], x, out);
    }
    fn neighbors_of_point(&self, p: V, x: &[V], out: &mut Vec<Neighbor<V>>) {
        out.clear();
        let r2 = self.radius * self.radius;
        let p = self.domain.map_or(p, |d| d.wrap(p));
        for (j, &xb) in x.iter().enumerate() {
            let d = self.domain.map_or(p - xb, |dom| dom.min_image(p - xb));
            out.extend(within(j as u32, d, r2));
        }
        self.ids.sort(out);
    }
    fn memory_bytes(&self) -> usize {
        self.ids.memory_bytes()
    }
    fn domain(&self) -> Option<Domain<V>> {
        self.domain
    }
}
