//! ns per evaluation of W and ∇W for every kernel, in 2D and 3D, f64 and f32.
//! Run: `cargo bench -p sph-kernels --bench kernels`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{DVec2, DVec3, Vec2, Vec3};
use sph_kernels::prelude::*;
use sph_kernels::{KernelKind, KernelVisitor, SmoothingKernel};
use std::hint::black_box;

const N: usize = 1024;

/// `N` displacement vectors spread over [0, 1.1 κh) (10% of them outside the support), h = 1.
fn samples<V: SphVector>(kappa: f64) -> Vec<(V, V::Real)> {
    (0..N)
        .map(|i| {
            let r = 1.1 * kappa * (i as f64 + 0.5) / N as f64;
            // a fixed, irregular direction per sample
            let dir = V::from_fn(|d| V::Real::of(((i * 7 + d * 13) % 11) as f64 - 5.0 + 0.1));
            let dir = dir / dir.length();
            let r_ab = dir * V::Real::of(r);
            (r_ab, r_ab.length())
        })
        .collect()
}

struct Bench<'a, V> {
    c: &'a mut Criterion,
    _v: std::marker::PhantomData<V>,
}

impl<V: SphVector> KernelVisitor for Bench<'_, V> {
    type Output = ();
    fn visit<K: Kernel>(self, kernel: K) {
        let sk = SmoothingKernel::<V, K>::new(kernel, V::Real::one());
        let xs = samples::<V>(kernel.kappa());
        let mut g = self.c.benchmark_group(format!("kernel/{}/{}D/{}", kernel.name(), V::DIM, V::Real::NAME));
        g.throughput(Throughput::Elements(N as u64));
        g.bench_function("W", |b| {
            b.iter(|| {
                let mut s = V::Real::zero();
                for &(_, r) in &xs {
                    s += sk.w(black_box(r));
                }
                s
            })
        });
        g.bench_function("grad_W", |b| {
            b.iter(|| {
                let mut s = V::ZERO;
                for &(r_ab, r) in &xs {
                    s += sk.grad_w(black_box(r_ab), r);
                }
                s
            })
        });
        g.finish();
    }
}

fn kernels(c: &mut Criterion) {
    for kind in KernelKind::ALL {
        kind.visit(Bench::<DVec2> { c, _v: Default::default() });
        kind.visit(Bench::<DVec3> { c, _v: Default::default() });
        kind.visit(Bench::<Vec2> { c, _v: Default::default() });
        kind.visit(Bench::<Vec3> { c, _v: Default::default() });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_millis(700));
    targets = kernels
}
criterion_main!(benches);
