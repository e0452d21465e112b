//! The SPH operators of sph-core on lattices and jittered particle sets: consistency
//! (constants, linear fields), convergence orders on a periodic lattice, momentum
//! conservation of the symmetric gradient, and independence from neighbour strategy, thread
//! count and internal particle order.

use glam::{DMat2, DVec2};
use sph_core::operators::{self, Selection};
use sph_core::{Neighborhood, Particles, Sources};
use sph_kernels::{Kernel, QuinticSpline, SmoothingKernel, WendlandC2};
use sph_neighbors::{Domain, NeighborKind, NeighborSearch};
use sph_tests::lattice_2d;
use std::f64::consts::PI;

fn search_for(
    p: &Particles<DVec2>,
    radius: f64,
    domain: Option<Domain<DVec2>>,
    kind: NeighborKind,
) -> Box<dyn NeighborSearch<DVec2>> {
    let mut s = kind.build::<DVec2>(radius, domain).unwrap();
    s.update(p.x(), p.ids()).unwrap();
    s
}

/// Constants: the Shepard interpolant is exact and the difference operators vanish, on a
/// jittered set with free surfaces all round (to round-off, 1e-12 relative).
#[test]
fn constants_are_reproduced_on_a_jittered_set() {
    let p = lattice_2d(30, 30, 0.02, 1000.0, 0.2);
    let k = SmoothingKernel::new(WendlandC2, 1.5 * 0.02);
    let s = search_for(&p, k.support_radius(), None, NeighborKind::Grid);
    let nh = Neighborhood::new(s.as_ref(), p.x(), k, p.n_fluid());
    let sel = Selection::all(p.fluid());
    let c = vec![4.2f64; p.len()];
    let mut out = vec![0.0; p.len()];
    operators::interpolate_shepard(&nh, &sel, p.m(), p.rho(), &c, &mut out);
    assert!(out.iter().all(|v| (v - 4.2).abs() < 1e-12 * 4.2), "Shepard interpolant of a constant");
    let mut g = vec![DVec2::ZERO; p.len()];
    operators::gradient_difference(&nh, &sel, p.m(), p.rho(), &c, &mut g);
    assert!(g.iter().all(|v| *v == DVec2::ZERO));
    let cv = vec![DVec2::new(1.0, -2.0); p.len()];
    operators::divergence_difference(&nh, &sel, p.m(), p.rho(), &cv, &mut out);
    assert!(out.iter().all(|v| *v == 0.0));
    operators::laplacian_morris(&nh, &sel, p.m(), p.rho(), &c, 0.1, &mut out);
    assert!(out.iter().all(|v| *v == 0.0));
    // the plain interpolant is off by the Shepard error, largest at the free surface
    operators::interpolate(&nh, &sel, p.m(), p.rho(), &c, &mut out);
    let worst = out.iter().map(|v| (v / 4.2 - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst > 0.3, "the plain interpolant is not consistent at a free surface ({worst})");
}

/// Linear fields: the Bonet–Lok corrected gradient is exact to round-off everywhere, on a
/// lattice and on a jittered set, including the free-surface particles at the edges and
/// corners; the uncorrected difference gradient is not, at the surface.
#[test]
fn corrected_gradient_is_exact_for_linear_fields_even_at_a_free_surface() {
    for jitter in [0.0, 0.25] {
        let p = lattice_2d(25, 25, 0.04, 1000.0, jitter);
        let k = SmoothingKernel::new(WendlandC2, 1.3 * 0.04);
        let s = search_for(&p, k.support_radius(), None, NeighborKind::Grid);
        let nh = Neighborhood::new(s.as_ref(), p.x(), k, p.n_fluid());
        let sel = Selection::all(p.fluid());
        let g0 = DVec2::new(3.0, -1.5);
        let a: Vec<f64> = p.x().iter().map(|x| g0.dot(*x) + 0.7).collect();
        let mut l = vec![DMat2::ZERO; p.len()];
        operators::correction_matrices(&nh, &sel, p.m(), p.rho(), &mut l);
        let mut g = vec![DVec2::ZERO; p.len()];
        operators::gradient_corrected(&nh, &sel, p.m(), p.rho(), &a, &l, &mut g);
        let worst = g.iter().map(|g| (*g - g0).length() / g0.length()).fold(0.0, f64::max);
        println!("jitter {jitter}: corrected gradient max relative error {worst:.3e}");
        assert!(worst < 1e-12, "jitter {jitter}: corrected gradient error {worst:e}");
        operators::gradient_difference(&nh, &sel, p.m(), p.rho(), &a, &mut g);
        let corner = (g[0] - g0).length() / g0.length();
        println!("jitter {jitter}: uncorrected difference gradient error at the corner {corner:.3}");
        assert!(corner > 0.1, "jitter {jitter}: uncorrected corner error {corner} should be large");
    }
}

/// A smooth periodic field on an N×N periodic lattice of the unit square, and its exact
/// gradient and Laplacian: `f = sin 2πx cos 2πy`, `∇f = 2π (cos 2πx cos 2πy, −sin 2πx sin 2πy)`,
/// `∇²f = −8π² f`. Returns the max errors (relative to the max of the exact field) of the
/// plain interpolant, difference gradient and Morris Laplacian.
fn periodic_errors<K: Kernel>(kernel: K, n: usize, h_over_dx: f64, eta_over_h: f64) -> [f64; 3] {
    let dx = 1.0 / n as f64;
    let p = lattice_2d(n, n, dx, 1.0, 0.0);
    let k = SmoothingKernel::new(kernel, h_over_dx * dx);
    let domain = Domain::new(DVec2::ZERO, DVec2::ONE, [true, true, false]).unwrap();
    let s = search_for(&p, k.support_radius(), Some(domain), NeighborKind::Grid);
    let nh = Neighborhood::new(s.as_ref(), p.x(), k, p.n_fluid());
    let sel = Selection::all(p.fluid());
    let tau = 2.0 * PI;
    let f: Vec<f64> = p.x().iter().map(|x| (tau * x.x).sin() * (tau * x.y).cos()).collect();
    let mut fi = vec![0.0; p.len()];
    operators::interpolate(&nh, &sel, p.m(), p.rho(), &f, &mut fi);
    let mut g = vec![DVec2::ZERO; p.len()];
    operators::gradient_difference(&nh, &sel, p.m(), p.rho(), &f, &mut g);
    let mut lap = vec![0.0; p.len()];
    operators::laplacian_morris(&nh, &sel, p.m(), p.rho(), &f, eta_over_h, &mut lap);
    let mut e = [0.0f64; 3];
    for (i, x) in p.x().iter().enumerate() {
        let ge = DVec2::new((tau * x.x).cos() * (tau * x.y).cos(), -(tau * x.x).sin() * (tau * x.y).sin()) * tau;
        e[0] = e[0].max((fi[i] - f[i]).abs());
        e[1] = e[1].max((g[i] - ge).length() / tau);
        e[2] = e[2].max((lap[i] + 2.0 * tau * tau * f[i]).abs() / (2.0 * tau * tau));
    }
    e
}

/// Interpolant, gradient and Laplacian converge as dx → 0 at fixed h/dx on a periodic
/// lattice (no surface): measured orders between N = 40 and N = 80 asserted ≥ 1.5 (the
/// kernel's second moment gives O(h²) for all three; observed values are printed), with the
/// Laplacian's regularisation η = 0.01h. With Morris' η = 0.1h the Laplacian stalls at a
/// ≈1% floor instead (asserted too, so the documented bias stays true).
#[test]
fn operators_converge_on_a_periodic_lattice() {
    for (name, h_dx) in [("quintic", 1.5), ("wendland_c2", 2.0)] {
        let errs: Vec<[f64; 3]> = [20, 40, 80]
            .iter()
            .map(|&n| {
                if name == "quintic" {
                    periodic_errors(QuinticSpline, n, h_dx, 0.01)
                } else {
                    periodic_errors(WendlandC2, n, h_dx, 0.01)
                }
            })
            .collect();
        for (op, label) in ["interpolant", "gradient", "laplacian"].iter().enumerate() {
            let o1 = (errs[0][op] / errs[1][op]).log2();
            let o2 = (errs[1][op] / errs[2][op]).log2();
            println!(
                "{name} h/dx={h_dx} {label}: errors {:.3e} {:.3e} {:.3e}, orders {o1:.2} {o2:.2}",
                errs[0][op], errs[1][op], errs[2][op]
            );
            assert!(o2 >= 1.5, "{name} {label}: order {o2:.2} < 1.5");
        }
    }
    let floor = periodic_errors(QuinticSpline, 80, 1.5, 0.1)[2];
    println!("quintic h/dx=1.5 laplacian with eta = 0.1h at N = 80: {floor:.3e}");
    assert!(floor > 5e-3, "η = 0.1h bias: {floor:e}");
}

/// The symmetric gradient conserves linear momentum: `Σ_a m_a (∇p/ρ)_a = 0` to round-off for
/// random pressures and densities on a jittered set, because each pair contributes
/// antisymmetrically.
#[test]
fn symmetric_gradient_conserves_momentum() {
    let mut p = lattice_2d(30, 20, 0.01, 1000.0, 0.3);
    let k = SmoothingKernel::new(WendlandC2, 1.3 * 0.01);
    let n = p.len();
    let mut s = 12345u64;
    let mut rnd = move || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let f = p.fields_mut();
    for i in 0..n {
        f.rho[i] = 1000.0 * (1.0 + 0.05 * rnd());
        f.p[i] = 1e4 * rnd();
    }
    let search = search_for(&p, k.support_radius(), None, NeighborKind::Grid);
    let nh = Neighborhood::new(search.as_ref(), p.x(), k, p.n_fluid());
    let mut g = vec![DVec2::ZERO; n];
    operators::gradient_symmetric(&nh, &Selection::all(0..n), p.m(), p.rho(), p.p(), &mut g);
    let (mut total, mut scale) = (DVec2::ZERO, 0.0);
    for (i, gi) in g.iter().enumerate() {
        let f = *gi * (p.m()[i] / p.rho()[i]);
        total += f;
        scale += f.length();
    }
    println!("momentum: |Σ m ∇p/ρ| / Σ |m ∇p/ρ| = {:.3e}", total.length() / scale);
    assert!(total.length() <= 1e-13 * scale, "Σ m ∇p/ρ = {total:?} against Σ|·| = {scale:e}");
}

/// Every operator gives bit-identical results with 1 and 2 threads, with every neighbour
/// strategy, and after the store is permuted (sums run in id order).
#[test]
fn results_do_not_depend_on_threads_strategy_or_order() {
    let base = lattice_2d(24, 24, 0.05, 1000.0, 0.3);
    let k = SmoothingKernel::new(WendlandC2, 1.4 * 0.05);
    let run = |p: &Particles<DVec2>, kind: NeighborKind, threads: usize| -> Vec<(u64, f64, DVec2, f64, f64)> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let s = search_for(p, k.support_radius(), None, kind);
            let nh = Neighborhood::new(s.as_ref(), p.x(), k, p.n_fluid());
            let sel = Selection::all(p.fluid());
            let n = p.len();
            let f: Vec<f64> = p.x().iter().map(|x| x.x.sin() + x.y * x.y).collect();
            let vel: Vec<DVec2> = p.x().iter().map(|x| DVec2::new(x.y, -x.x)).collect();
            let (mut rho, mut grad, mut lap, mut drho) =
                (vec![0.0; n], vec![DVec2::ZERO; n], vec![0.0; n], vec![0.0; n]);
            operators::density_summation(&nh, &sel, p.m(), &mut rho);
            operators::gradient_symmetric(&nh, &sel, p.m(), p.rho(), &f, &mut grad);
            operators::laplacian_morris(&nh, &sel, p.m(), p.rho(), &f, 0.1, &mut lap);
            operators::continuity_rate(&nh, &sel, p.m(), &vel, &mut drho);
            let mut out: Vec<_> = (0..n).map(|i| (p.ids()[i], rho[i], grad[i], lap[i], drho[i])).collect();
            out.sort_by_key(|e| e.0);
            out
        })
    };
    let reference = run(&base, NeighborKind::Grid, 1);
    for kind in [
        NeighborKind::Grid,
        NeighborKind::KdTree,
        NeighborKind::StoredList { skin: 0.2, rebuild_every: 1 },
        NeighborKind::BruteForce,
    ] {
        for threads in [1, 2] {
            assert!(run(&base, kind, threads) == reference, "{kind:?} with {threads} threads differs");
        }
    }
    let mut shuffled = base.clone();
    let perm: Vec<usize> = (0..shuffled.len()).rev().collect();
    shuffled.permute(&perm).unwrap();
    assert!(run(&shuffled, NeighborKind::Grid, 2) == reference, "a permuted store gives other sums");
}

/// Fluid–fluid and fluid–boundary parts run separately: the fluid part equals the sum over a
/// store without the walls (bit for bit), and fluid + boundary parts equal the full sum to
/// round-off.
#[test]
fn fluid_and_boundary_sources_split_the_sum() {
    let fluid_only = lattice_2d(20, 10, 0.02, 1000.0, 0.0);
    let mut with_walls = fluid_only.clone();
    for i in 0..20 {
        for layer in 0..3 {
            let x = DVec2::new((i as f64 + 0.5) * 0.02, -(layer as f64 + 0.5) * 0.02);
            with_walls.add_boundary(sph_core::ParticleInit { x, v: DVec2::ZERO, m: 0.4, rho: 1000.0 });
        }
    }
    let k = SmoothingKernel::new(WendlandC2, 1.3 * 0.02);
    let density = |p: &Particles<DVec2>, sources: Sources| {
        let s = search_for(p, k.support_radius(), None, NeighborKind::Grid);
        let nh = Neighborhood::new(s.as_ref(), p.x(), k, p.n_fluid());
        let mut rho = vec![0.0; p.n_fluid()];
        operators::density_summation(&nh, &Selection { targets: p.fluid(), sources }, p.m(), &mut rho);
        rho
    };
    let alone = density(&fluid_only, Sources::All);
    assert_eq!(density(&with_walls, Sources::Fluid), alone);
    let (all, wall) = (density(&with_walls, Sources::All), density(&with_walls, Sources::Boundary));
    assert!(wall.iter().any(|&w| w > 0.0), "the bottom row sees the wall");
    for i in 0..alone.len() {
        assert!((alone[i] + wall[i] - all[i]).abs() <= 1e-12 * all[i]);
    }
}

/// The one-sweep renormalised gradient equals the correction matrices followed by the
/// corrected gradient (same sums, same order: to round-off) on a jittered set with surfaces.
#[test]
fn renormalised_gradient_is_the_corrected_gradient_in_one_sweep() {
    let p = lattice_2d(20, 20, 0.04, 1000.0, 0.25);
    let k = SmoothingKernel::new(WendlandC2, 1.3 * 0.04);
    let s = search_for(&p, k.support_radius(), None, NeighborKind::Grid);
    let nh = Neighborhood::new(s.as_ref(), p.x(), k, p.n_fluid());
    let sel = Selection::all(p.fluid());
    let field: Vec<f64> = p.x().iter().map(|x| (3.0 * x.x).sin() + x.y * x.y).collect();
    let mut l = vec![DMat2::ZERO; p.len()];
    operators::correction_matrices(&nh, &sel, p.m(), p.rho(), &mut l);
    let mut two_sweeps = vec![DVec2::ZERO; p.len()];
    operators::gradient_corrected(&nh, &sel, p.m(), p.rho(), &field, &l, &mut two_sweeps);
    let mut one_sweep = vec![DVec2::ZERO; p.len()];
    operators::gradient_renormalised(&nh, &sel, p.m(), p.rho(), &field, &mut one_sweep);
    for (a, b) in two_sweeps.iter().zip(&one_sweep) {
        assert!((*a - *b).length() <= 1e-12 * (1.0 + a.length()), "{a} vs {b}");
    }
}
