//! What particle order in memory costs a step: the 3D dam break (f32) at 100k fluid particles
//! (1M with `SPH_BENCH_1M=1`), stepped from
//! - `lattice`: the order the scene builds (row by row, already local);
//! - `shuffled`: a random order, as after a long stirring flow without reordering;
//! - `lattice+morton_10`: the built order, sorted into Morton order at the first step and every
//!   10th step after (what reordering costs where the order was already good);
//! - `shuffled+morton_k`: the same random start with `reorder_every = k` (the first step sorts
//!   the store into Morton order, then every k-th step keeps it sorted; the cost of each
//!   reordering and the neighbour rebuild it forces are inside the measured steps).
//!
//! Criterion's elements/s are fluid particle-steps per second. The time of one reordering
//! is printed once per case. Run: `cargo bench -p sph-app --bench reorder`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
mod common;

use common::shipped_scene;
use sph_app::build::build_simulation;
use sph_app::scene::Precision;
use sph_kernels::WendlandC2;
use sph_neighbors::{AUTO_STORED_LIST_ACOUSTIC, NeighborKind};
use sph_physics::Simulation;
use std::time::Duration;

/// A random permutation (xorshift Fisher–Yates, fixed seed) of the fluid range and of the wall
/// range, each within itself.
fn shuffle(sim: &mut Simulation<Vec3, WendlandC2>) {
    let p = sim.particles_mut();
    let (n, len) = (p.n_fluid(), p.len());
    let mut perm: Vec<usize> = (0..len).collect();
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for range in [0..n, n..len] {
        let slice = &mut perm[range];
        for i in (1..slice.len()).rev() {
            slice.swap(i, (next() % (i as u64 + 1)) as usize);
        }
    }
    p.permute(&perm).expect("a permutation within the fluid and the walls");
}

fn bench_order(c: &mut Criterion, particles: usize) {
    for (label, kind) in [("grid", NeighborKind::Grid), ("stored_list", AUTO_STORED_LIST_ACOUSTIC)] {
        let s = shipped_scene("dam-break-3d", Precision::F32, particles, kind);
        let mut g = c.benchmark_group(format!("reorder/3D/f32/{particles}/{label}"));
        if particles >= 1_000_000 {
            g.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(15));
        } else {
            g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(4));
        }
        for (case, shuffled, every) in [
            ("lattice", false, None),
            ("lattice+morton_10", false, Some(10)),
            ("shuffled", true, None),
            ("shuffled+morton_1", true, Some(1)),
            ("shuffled+morton_10", true, Some(10)),
            ("shuffled+morton_100", true, Some(100)),
        ] {
            let mut sim =
                build_simulation::<Vec3, WendlandC2>(&s, WendlandC2, "dam-break-3d", Vec::new()).expect("builds");
            g.throughput(Throughput::Elements(sim.particles().n_fluid() as u64));
            if shuffled {
                shuffle(&mut sim);
            }
            sim.set_reorder_every(every);
            g.bench_function(case, |b| b.iter(|| sim.step().expect("a dam break steps")));
            let t = sim.phase_times();
            if t.reorders > 0 {
                eprintln!(
                    "{label} {particles} {case}: {} reorderings, {:.2} ms each",
                    t.reorders,
                    1e3 * t.reorder.as_secs_f64() / t.reorders as f64
                );
            }
        }
        g.finish();
    }
}

fn reorder(c: &mut Criterion) {
    bench_order(c, 100_000);
    if std::env::var_os("SPH_BENCH_1M").is_some() {
        bench_order(c, 1_000_000);
    }
}

criterion_group!(benches, reorder);
criterion_main!(benches);
