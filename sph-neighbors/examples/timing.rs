//! Quick timing of one strategy (not a benchmark; use `cargo bench` for figures):
//! `cargo run --release -p sph-neighbors --example timing -- N STRATEGY THREADS [ORDER]`
//! with STRATEGY one of grid, kdtree, stored and ORDER `rows` (default), `lattice`, `morton` or `morton-ids`. Random 3D f32 points at ≈ 33 neighbours.
use glam::Vec3;
use sph_neighbors::{NeighborKind, par_map_particles};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1_000_000);
    let kind = match args.get(2).map(String::as_str).unwrap_or("grid") {
        "kdtree" => NeighborKind::KdTree,
        "stored" => NeighborKind::StoredList { skin: 0.1, rebuild_every: 1 },
        _ => NeighborKind::Grid,
    };
    let threads: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    rayon::ThreadPoolBuilder::new().num_threads(threads).build_global().unwrap();
    let side = (n as f64).cbrt();
    let radius = (33.0 * 3.0 / (4.0 * std::f64::consts::PI)).cbrt();
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut x: Vec<Vec3> = (0..n).map(|_| Vec3::new(rnd() as f32, rnd() as f32, rnd() as f32) * side as f32).collect();
    // ORDER: `rows`, the cells' row order; `lattice`, rows of edge radius/2.6, as a lattice at
    // h/dx = 1.3 is generated; `morton`, the Morton order of cells of edge radius/2 (what
    // `reorder_every` gives a run: Morton cells of h, support 2h), ids ascending with it;
    // `morton-ids`, the lattice order's ids carried into the Morton order (a reordered store:
    // the ids no longer ascend with the index)
    let order = args.get(4).map(String::as_str).unwrap_or("rows");
    let row_key = |edge: f64| {
        let cells = (side / edge).ceil() as usize + 1;
        move |p: &Vec3| {
            ((p.z as f64 / edge) as usize * cells + (p.y as f64 / edge) as usize) * cells + (p.x as f64 / edge) as usize
        }
    };
    let spread = |v: u64| (0..21).fold(0u64, |m, b| m | ((v >> b) & 1) << (3 * b));
    let morton = |p: &Vec3| {
        let c = |t: f32| (t as f64 / (radius / 2.0)) as u64;
        spread(c(p.x)) | spread(c(p.y)) << 1 | spread(c(p.z)) << 2
    };
    let mut ids: Vec<u64> = (0..n as u64).collect();
    match order {
        "morton" => x.sort_by_cached_key(morton),
        "morton-ids" => {
            x.sort_by_key(row_key(radius / 2.6));
            let mut pairs: Vec<(Vec3, u64)> = x.iter().copied().zip(ids.iter().copied()).collect();
            pairs.sort_by_cached_key(|(p, _)| morton(p));
            (x, ids) = pairs.into_iter().unzip();
        }
        "lattice" => x.sort_by_key(row_key(radius / 2.6)),
        _ => x.sort_by_key(row_key(radius)),
    }
    let mut search = kind.build::<Vec3>(radius, None).unwrap();
    let mut counts = vec![0u32; n];
    for rep in 0..3 {
        let t0 = Instant::now();
        search.update(&x, &ids).unwrap();
        let t1 = Instant::now();
        par_map_particles(search.as_ref(), &x, &mut counts, |_, nb| nb.len() as u32);
        let t2 = Instant::now();
        let total: u64 = counts.iter().map(|&c| c as u64).sum();
        println!(
            "rep {rep}: {} n={n} threads={threads}: rebuild {:.1} ms, query {:.1} ms ({:.0} ns/particle), mean neighbours {:.1}",
            search.name(),
            (t1 - t0).as_secs_f64() * 1e3,
            (t2 - t1).as_secs_f64() * 1e3,
            (t2 - t1).as_secs_f64() * 1e9 / n as f64,
            total as f64 / n as f64
        );
    }
}
