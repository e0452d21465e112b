//! Cost of the sph-core operators per particle: summation density, symmetric gradient,
//! Morris Laplacian and the correction matrices, on a 3D lattice (≈ 33 neighbours at
//! h/dx = 1.0 with the cubic spline... here Wendland C2 at h/dx = 1.0, support 2h), f32 and
//! f64, 100k particles, with the neighbour grid already built.
//! Run: `cargo bench -p sph-core --bench operators`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{DVec3, Vec3};
use sph_core::operators::{self, Selection};
use sph_core::{Neighborhood, ParticleInit, Particles};
use sph_kernels::prelude::*;
use sph_kernels::{SmoothingKernel, WendlandC2};
use sph_neighbors::NeighborKind;
use std::time::Duration;

fn bench_precision<V: SphVector>(c: &mut Criterion) {
    let n_side = 46; // 97 336 particles
    let dx = 0.01;
    let mut p = Particles::<V>::new();
    for k in 0..n_side {
        for j in 0..n_side {
            for i in 0..n_side {
                let x = V::from_fn(|d| V::Real::of([i, j, k][d] as f64 * dx));
                p.add_fluid(ParticleInit {
                    x,
                    v: V::ZERO,
                    m: V::Real::of(1000.0 * dx * dx * dx),
                    rho: V::Real::of(1000.0),
                });
            }
        }
    }
    let kernel = SmoothingKernel::<V, _>::new(WendlandC2, V::Real::of(1.0 * dx));
    let mut search = NeighborKind::Grid.build::<V>(kernel.support_radius().as_f64(), None).unwrap();
    search.update(p.x(), p.ids()).unwrap();
    let nh = Neighborhood::new(search.as_ref(), p.x(), kernel, p.n_fluid());
    let sel = Selection::all(p.fluid());
    let n = p.len();
    let f: Vec<V::Real> = p.x().iter().map(|x| x.component(0)).collect();
    let mut g = c.benchmark_group(format!("operators/{}D/{}/{n}", V::DIM, V::Real::NAME));
    g.throughput(Throughput::Elements(n as u64)).sample_size(10).measurement_time(Duration::from_secs(3));
    let mut out = vec![V::Real::zero(); n];
    g.bench_function("density_summation", |b| b.iter(|| operators::density_summation(&nh, &sel, p.m(), &mut out)));
    let mut gv = vec![V::ZERO; n];
    g.bench_function("gradient_symmetric", |b| {
        b.iter(|| operators::gradient_symmetric(&nh, &sel, p.m(), p.rho(), &f, &mut gv))
    });
    g.bench_function("laplacian_morris", |b| {
        b.iter(|| operators::laplacian_morris(&nh, &sel, p.m(), p.rho(), &f, 0.01, &mut out))
    });
    let mut l = vec![V::tensor_zero(); n];
    g.bench_function("correction_matrices", |b| {
        b.iter(|| operators::correction_matrices(&nh, &sel, p.m(), p.rho(), &mut l))
    });
    g.finish();
}

fn operators_bench(c: &mut Criterion) {
    bench_precision::<DVec3>(c);
    bench_precision::<Vec3>(c);
}

criterion_group!(benches, operators_bench);
criterion_main!(benches);
