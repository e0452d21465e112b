//! One full step (neighbour update, every plugin, the integrator) of the shipped dam breaks,
//! rescaled to 10k and 100k fluid particles (1M with `SPH_BENCH_1M=1`), in 2D and 3D, f32 and
//! f64, with the grid and with the stored list, for each pressure solver: the scene's WCSPH,
//! and DFSPH and IISPH with default tolerances (as `sph bench --solver`): the per-step cost
//! behind `sph bench`. Throughput is in fluid particles, so criterion's elements/s are fluid
//! particle-steps per second (an implicit step is several of WCSPH's in cost and in
//! simulated time).
//! Run: `cargo bench -p sph-app --bench step` (one case: `-- step/3D/f32/100000/grid`, or
//! `-- step/3D/f32/100000/dfsph/grid`).

use clap::ValueEnum;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{DVec2, DVec3, Vec2, Vec3};
mod common;

use common::shipped_scene;
use sph_app::build::build_simulation;
use sph_app::scene::{Precision, PressureSolverSpec, SolverChoice};
use sph_kernels::WendlandC2;
use sph_kernels::prelude::*;
use sph_neighbors::NeighborKind;
use std::time::Duration;

fn bench_case<V: SphVector>(
    c: &mut Criterion,
    name: &str,
    precision: Precision,
    particles: usize,
    solver: SolverChoice,
) {
    // the stored list that `Auto` gives this solver
    let stored = PressureSolverSpec::of(solver).step_size().auto_stored_list();
    for (label, kind) in [("grid", NeighborKind::Grid), ("stored_list", stored)] {
        let mut s = shipped_scene(name, precision, particles, kind);
        // (WCSPH leaves the scene as it is)
        s.use_pressure_solver(PressureSolverSpec::of(solver));
        let label = match solver {
            SolverChoice::Wcsph => label.to_string(),
            // the `--solver` name
            implicit => format!("{}/{label}", implicit.to_possible_value().expect("named").get_name()),
        };
        assert_eq!(s.kernel, sph_kernels::KernelKind::WendlandC2, "the shipped dam breaks use Wendland C2");
        let mut sim = build_simulation::<V, WendlandC2>(&s, WendlandC2, name, Vec::new()).expect("builds");
        let n = sim.particles().n_fluid();
        let mut g = c.benchmark_group(format!("step/{}D/{}/{particles}", V::DIM, V::Real::NAME));
        g.throughput(Throughput::Elements(n as u64));
        if particles >= 1_000_000 {
            g.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(10));
        } else {
            g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
        }
        g.bench_function(&label, |b| b.iter(|| sim.step().expect("a dam break steps")));
        g.finish();
    }
}

fn step(c: &mut Criterion) {
    let mut sizes = vec![10_000, 100_000];
    if std::env::var_os("SPH_BENCH_1M").is_some() {
        sizes.push(1_000_000);
    }
    for &n in &sizes {
        for solver in [SolverChoice::Wcsph, SolverChoice::Dfsph, SolverChoice::Iisph] {
            bench_case::<Vec3>(c, "dam-break-3d", Precision::F32, n, solver);
            bench_case::<DVec3>(c, "dam-break-3d", Precision::F64, n, solver);
            bench_case::<Vec2>(c, "dam-break-2d", Precision::F32, n, solver);
            bench_case::<DVec2>(c, "dam-break-2d", Precision::F64, n, solver);
        }
    }
}

criterion_group!(benches, step);
criterion_main!(benches);
