//! What choosing the kernel at run time costs: one step of the 3D f32 dam break (31k fluid
//! particles, the peers' resolution) with the kernel as a concrete type (`WendlandC2`,
//! `CubicSpline`: the pair loops monomorphised for it) against the same kernel as the
//! run-time enum `KernelKind` (a `match` per kernel evaluation), on the grid and on the
//! stored list. The enum costs no build time per kernel; the concrete types cost one solver
//! copy each per dimension and precision.
//! Run: `cargo bench -p sph-app --bench kernel_dispatch`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
mod common;

use common::shipped_scene;
use sph_app::build::build_simulation;
use sph_app::scene::Precision;
use sph_kernels::prelude::*;
use sph_kernels::{CubicSpline, KernelKind, WendlandC2};
use sph_neighbors::{AUTO_STORED_LIST_ACOUSTIC, NeighborKind};
use std::time::Duration;

fn one<K: Kernel>(c: &mut Criterion, group: &str, label: &str, kind: KernelKind, kernel: K, neighbors: NeighborKind) {
    let mut s = shipped_scene("dam-break-3d", Precision::F32, 31_250, neighbors);
    s.kernel = kind;
    let mut sim = build_simulation::<Vec3, K>(&s, kernel, "dam-break-3d", Vec::new()).expect("builds");
    let mut g = c.benchmark_group(group);
    g.throughput(Throughput::Elements(sim.particles().n_fluid() as u64));
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(4));
    g.bench_function(label, |b| b.iter(|| sim.step().expect("a dam break steps")));
    g.finish();
}

fn kernel_dispatch(c: &mut Criterion) {
    for (nb, kind) in [("grid", NeighborKind::Grid), ("stored_list", AUTO_STORED_LIST_ACOUSTIC)] {
        let w = KernelKind::WendlandC2;
        one(c, &format!("kernel_dispatch/wendland_c2/{nb}"), "concrete", w, WendlandC2, kind);
        one(c, &format!("kernel_dispatch/wendland_c2/{nb}"), "enum", w, w, kind);
        let cs = KernelKind::CubicSpline;
        one(c, &format!("kernel_dispatch/cubic_spline/{nb}"), "concrete", cs, CubicSpline, kind);
        one(c, &format!("kernel_dispatch/cubic_spline/{nb}"), "enum", cs, cs, kind);
    }
}

criterion_group!(benches, kernel_dispatch);
criterion_main!(benches);
