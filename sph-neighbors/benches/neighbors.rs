//! Build and full query of every neighbour strategy at SPH density, 10k/100k/1M particles,
//! 2D and 3D, 1 and 2 threads. Run: `cargo bench -p sph-neighbors --bench neighbors`
//! (filter e.g. `-- 3D/1000000`). Memory and neighbour counts are printed once per set-up.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::{Vec2, Vec3};
use sph_kernels::prelude::*;
use sph_neighbors::{NeighborKind, NeighborSearch, neighbor_stats, par_map_particles};
use std::time::Duration;

/// `n` uniformly random points (fixed seed) at unit density (dx = 1) in a cube of side
/// n^(1/d), sorted by cell of edge `radius` (as a simulation keeps them by periodic
/// reordering), with the radius giving ≈ 33 neighbours in 3D and ≈ 20 in 2D.
fn cloud<V: SphVector<Real = f32>>(n: usize) -> (Vec<V>, Vec<u64>, f64) {
    let side = (n as f64).powf(1.0 / V::DIM as f64);
    let radius = if V::DIM == 3 {
        (33.0 * 3.0 / (4.0 * std::f64::consts::PI)).cbrt()
    } else {
        (20.0 / std::f64::consts::PI).sqrt()
    };
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut x: Vec<V> = (0..n).map(|_| V::from_fn(|_| f32::of(rnd() * side))).collect();
    let cells = (side / radius).ceil() as usize + 1;
    let key = |p: &V| (0..V::DIM).rev().fold(0usize, |k, i| k * cells + (p.component(i).as_f64() / radius) as usize);
    x.sort_by_key(key);
    let ids = (0..n as u64).collect();
    (x, ids, radius)
}

fn kinds() -> [NeighborKind; 3] {
    [NeighborKind::Grid, NeighborKind::KdTree, NeighborKind::StoredList { skin: 0.1, rebuild_every: 1 }]
}

fn bench_dim<V: SphVector<Real = f32>>(c: &mut Criterion, sizes: &[usize]) {
    for &n in sizes {
        let (x, ids, radius) = cloud::<V>(n);
        for kind in kinds() {
            for threads in [1usize, 2] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                let mut s: Box<dyn NeighborSearch<V>> = kind.build(radius, None).unwrap();
                pool.install(|| s.update(&x, &ids).unwrap());
                if threads == 1 {
                    let st = pool.install(|| neighbor_stats(s.as_ref(), &x));
                    eprintln!(
                        "setup {}D n={n} {}: mean neighbours {:.1}, max {}, memory {:.1} bytes/particle",
                        V::DIM,
                        s.name(),
                        st.mean,
                        st.max,
                        s.memory_bytes() as f64 / n as f64
                    );
                }
                let name = format!("neighbors/{}D/{n}/{}", V::DIM, s.name());
                let mut g = c.benchmark_group(name);
                g.throughput(Throughput::Elements(n as u64));
                if n >= 1_000_000 {
                    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(4));
                } else {
                    g.sample_size(20).warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_secs(2));
                }
                // for the stored list an update is a rebuild (rebuild_every = 1), which lists
                // only the blocks queried since the last one: alone, after the first, it is
                // the cell grid's rebuild; `rebuild_query_all` lists every block
                g.bench_function(BenchmarkId::new("rebuild", format!("{threads}t")), |b| {
                    b.iter(|| pool.install(|| s.update(&x, &ids).unwrap()))
                });
                // a gather loop: each particle writes its own slot (its neighbour count)
                let mut counts = vec![0u32; n];
                let query_all = |s: &dyn NeighborSearch<V>, counts: &mut [u32]| {
                    par_map_particles(s, &x, counts, |_, nb| nb.len() as u32)
                };
                // what a step with one neighbour loop costs: the update, then every particle's
                // neighbours (for the stored list: the lists written, then filtered)
                g.bench_function(BenchmarkId::new("rebuild_query_all", format!("{threads}t")), |b| {
                    b.iter(|| {
                        pool.install(|| {
                            s.update(&x, &ids).unwrap();
                            query_all(s.as_ref(), &mut counts)
                        })
                    })
                });
                // the query reuses the lists: one untimed update and full query first, so
                // that the stored list has listed every block whichever benches ran before
                pool.install(|| {
                    s.update(&x, &ids).unwrap();
                    query_all(s.as_ref(), &mut counts);
                    s.update(&x, &ids).unwrap();
                });
                g.bench_function(BenchmarkId::new("query_all", format!("{threads}t")), |b| {
                    b.iter(|| pool.install(|| query_all(s.as_ref(), &mut counts)))
                });
                if kind == NeighborKind::Grid {
                    // the same query through the concrete type: no virtual call per particle,
                    // to measure what the trait object's one dispatch per particle costs
                    let mut grid = sph_neighbors::CellGrid::<V>::new(V::Real::of(radius), None).unwrap();
                    pool.install(|| grid.update(&x, &ids).unwrap());
                    g.bench_function(BenchmarkId::new("query_all_static", format!("{threads}t")), |b| {
                        b.iter(|| pool.install(|| par_map_particles(&grid, &x, &mut counts, |_, nb| nb.len() as u32)))
                    });
                }
                g.finish();
            }
        }
    }
}

fn neighbors(c: &mut Criterion) {
    bench_dim::<Vec3>(c, &[10_000, 100_000, 1_000_000]);
    bench_dim::<Vec2>(c, &[10_000, 100_000, 1_000_000]);
}

criterion_group!(benches, neighbors);
criterion_main!(benches);
