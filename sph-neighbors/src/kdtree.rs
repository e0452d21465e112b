//! [`KdTree`]: an R*-tree (rstar) bulk-loaded at each update, queried by radius.

use crate::domain::check_search_radius;
use crate::search::{OrderKeys, within};
use crate::{Domain, Neighbor, NeighborError, NeighborSearch, UpdateInfo, check_positions};
use rstar::RTree;
use rstar::primitives::GeomWithData;
use sph_kernels::prelude::*;

type Point = GeomWithData<[f64; 3], u32>;

/// A spatial tree over the particles: rstar's R*-tree (Beckmann et al. 1990), bulk-loaded with
/// the overlap-minimising OMT packing at every update and queried with
/// `locate_within_distance`. Independent of any cell size, it serves scattered or very
/// non-uniform particle sets, and it is the cross-check for the grid.
///
/// Points are stored as `[f64; 3]` (padded with zeros below 3D, exact for f32 input); the final
/// `|r_ab| < radius` test is done in `V::Real` on the caller's positions, with the same formula
/// as every other strategy, so all strategies return bit-identical lists. On periodic axes the
/// query is repeated for the images of the point that lie within the radius of a face.
///
/// ```
/// use sph_neighbors::{KdTree, NeighborSearch};
/// let x = [0.0f64, 0.4, 0.85, 5.0];
/// let mut tree = KdTree::new(0.5, None).unwrap();
/// tree.update(&x, &[3, 2, 1, 0]).unwrap();
/// let mut out = Vec::new();
/// tree.neighbors(1, &x, &mut out);
/// let js: Vec<u32> = out.iter().map(|n| n.j).collect();
/// assert_eq!(js, vec![2, 1, 0]); // sorted by id: ids[2] = 1 < ids[1] = 2 < ids[0] = 3
/// ```
pub struct KdTree<V: SphVector> {
    radius: V::Real,
    domain: Option<Domain<V>>,
    tree: RTree<Point>,
    ids: OrderKeys,
    points: usize,
}

impl<V: SphVector> KdTree<V> {
    /// A tree for search radius `radius` over an optional (periodic) domain.
    pub fn new(radius: V::Real, domain: Option<Domain<V>>) -> Result<Self, NeighborError> {
        check_search_radius(radius.as_f64(), domain.as_ref())?;
        Ok(Self { radius, domain, tree: RTree::new(), ids: OrderKeys::default(), points: 0 })
    }
}

fn to3<V: SphVector>(p: V) -> [f64; 3] {
    std::array::from_fn(|i| if i < V::DIM { p.component(i).as_f64() } else { 0.0 })
}

impl<V: SphVector> NeighborSearch<V> for KdTree<V> {
    fn name(&self) -> &'static str {
        "kdtree"
    }
    fn radius(&self) -> V::Real {
        self.radius
    }
    fn update(&mut self, x: &[V], ids: &[u64]) -> Result<UpdateInfo, NeighborError> {
        check_positions(x, ids, self.domain.as_ref())?;
        let pts: Vec<Point> = x.iter().enumerate().map(|(i, &p)| Point::new(to3(p), i as u32)).collect();
        self.tree = RTree::bulk_load(pts);
        self.ids.set(ids);
        self.points = x.len();
        Ok(UpdateInfo { rebuilt: true })
    }
    fn neighbors(&self, a: usize, x: &[V], out: &mut Vec<Neighbor<V>>) {
        self.neighbors_of_point(x[a], x, out);
    }
    fn neighbors_of_point(&self, p: V, x: &[V], out: &mut Vec<Neighbor<V>>) {
        out.clear();
        let p = self.domain.map_or(p, |d| d.wrap(p));
        let r = self.radius.as_f64();
        // the tree query is a superset (slightly enlarged radius); the exact test follows
        let query_r2 = (r * (1.0 + 1e-6)) * (r * (1.0 + 1e-6));
        let r2 = self.radius * self.radius;
        let base = to3(p);
        // the shifts of the query point: 0 on every axis, ±L where p is within r of a face
        let mut shifts: [[f64; 3]; 3] = [[0.0; 3]; 3];
        let mut counts = [1usize; 3];
        if let Some(d) = &self.domain {
            for i in 0..V::DIM {
                if d.is_periodic(i) {
                    let (lo, hi, l) =
                        (d.lo().component(i).as_f64(), d.hi().component(i).as_f64(), d.period().component(i).as_f64());
                    if base[i] - lo < r {
                        shifts[i][counts[i]] = l;
                        counts[i] += 1;
                    }
                    if hi - base[i] < r {
                        shifts[i][counts[i]] = -l;
                        counts[i] += 1;
                    }
                }
            }
        }
        for sx in &shifts[0][..counts[0]] {
            for sy in &shifts[1][..counts[1]] {
                for sz in &shifts[2][..counts[2]] {
                    let q = [base[0] + sx, base[1] + sy, base[2] + sz];
                    for hit in self.tree.locate_within_distance(q, query_r2) {
                        let j = hit.data;
                        let d = p - x[j as usize];
                        let d = self.domain.map_or(d, |dom| dom.min_image(d));
                        out.extend(within(j, d, r2));
                    }
                }
            }
        }
        self.ids.sort(out);
        out.dedup_by_key(|n| n.j);
    }
    fn memory_bytes(&self) -> usize {
        // rstar does not report its allocation; estimate the leaves (point + index) plus
        // inner nodes (~1/6 of the leaves at the default fan-out of 6).
        let leaf = std::mem::size_of::<Point>() + 8;
        self.points * leaf * 7 / 6 + self.ids.memory_bytes()
    }
    fn domain(&self) -> Option<Domain<V>> {
        self.domain
    }
}
