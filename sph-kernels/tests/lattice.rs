//! Lattice sums of every kernel: the Shepard sum (measured tolerance per kernel and
//! dimension over the kernel's usual h/dx range), the gradient sum, the Dirac-delta limit and
//! the published normalisation constants.

use sph_kernels::{Kernel, KernelKind, lattice_moments};

/// Measured maxima of |Σ_b V_b W_ab − 1| at a lattice node over each kernel's usual h/dx range
/// ([`KernelKind::h_over_dx_range`], sampled every 0.05), rounded up; the table is printed by
/// `cargo run --release -p sph-kernels --example shepard_table` and kept in docs/validation.md.
/// Order: 1D, 2D, 3D.
fn shepard_bound(kind: KernelKind) -> [f64; 3] {
    match kind {
        KernelKind::CubicSpline => [4.5e-3, 3.5e-3, 4.4e-3],
        KernelKind::QuinticSpline => [2.1e-4, 1.6e-4, 1.9e-4],
        KernelKind::WendlandC2 => [3.4e-3, 1.81e-2, 1.76e-2],
        KernelKind::WendlandC4 => [2.4e-3, 8.5e-3, 8.6e-3],
        KernelKind::WendlandC6 => [8.6e-4, 3.2e-3, 3.5e-3],
        KernelKind::Gaussian { .. } => [6.0e-5, 1.2e-4, 2.8e-4],
    }
}

#[test]
fn shepard_sum_within_measured_tolerance_over_usual_range() {
    for kind in KernelKind::ALL {
        let (lo, hi) = kind.h_over_dx_range();
        let steps = ((hi - lo) / 0.05).round() as usize;
        for dim in 1..=3 {
            let bound = shepard_bound(kind)[dim - 1];
            for i in 0..=steps {
                let h_dx = lo + 0.05 * i as f64;
                let m = lattice_moments(kind, h_dx, dim);
                assert!(
                    m.shepard_error.abs() <= bound,
                    "{} {dim}D h/dx = {h_dx}: Σ V W − 1 = {:e} > {bound:e}",
                    kind.name(),
                    m.shepard_error
                );
                assert!(
                    m.gradient_sum < 1e-12,
                    "{} {dim}D h/dx = {h_dx}: |Σ V ∇W| = {:e}",
                    kind.name(),
                    m.gradient_sum
                );
            }
        }
    }
}

/// `Σ_b V_b W(r_a − r_b, h) f(r_b)` on a lattice of spacing `dx = h / ratio` around `r_a = 0`,
/// for `f(x) = Π_i cos(x_i + 0.3 i + 0.2)`, and `f(r_a)`.
fn smoothed_at_origin<K: Kernel>(k: K, h: f64, ratio: f64, dim: usize) -> (f64, f64) {
    let f = |x: [f64; 3]| (0..dim).map(|i| (x[i] + 0.3 * i as f64 + 0.2).cos()).product::<f64>();
    let dx = h / ratio;
    let support = k.kappa() * h;
    let n = (support / dx).ceil() as i64;
    let span = |d: usize| if d < dim { -n..=n } else { 0..=0 };
    let (vol, w_fac) = (dx.powi(dim as i32), k.sigma(dim) / h.powi(dim as i32));
    let mut sum = 0.0;
    for i in span(0) {
        for j in span(1) {
            for l in span(2) {
                let x = [i as f64 * dx, j as f64 * dx, l as f64 * dx];
                let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
                if r < support {
                    sum += vol * w_fac * k.f(r / h, dim) * f(x);
                }
            }
        }
    }
    (sum, f([0.0; 3]))
}

/// As h → 0 (with h/dx fixed at 3, where the lattice error is below 1e-4), the SPH sum of a
/// smooth field tends to the field's value: W tends to a Dirac delta. The error of a
/// symmetric kernel is O(h²) (its first moment vanishes, Monaghan 1992 §2); the measured
/// order between h = 0.1 and h = 0.05 is asserted to be at least 1.8 for every kernel.
#[test]
fn kernel_tends_to_dirac_delta_with_second_order() {
    for kind in KernelKind::ALL {
        for dim in 1..=3 {
            let errs: Vec<f64> = [0.2, 0.1, 0.05]
                .iter()
                .map(|&h| {
                    let (s, f0) = smoothed_at_origin(kind, h, 3.0, dim);
                    (s - f0).abs()
                })
                .collect();
            let order = (errs[1] / errs[2]).log2();
            println!("{} {dim}D: errors {errs:?}, order {order:.3}", kind.name());
            assert!(errs[2] < errs[1] && errs[1] < errs[0], "{} {dim}D: not converging: {errs:?}", kind.name());
            assert!(order >= 1.8, "{} {dim}D: measured order {order:.3} < 1.8", kind.name());
        }
    }
}

/// Published normalisation constants and sample values (Monaghan 1992 cubic spline; Wendland
/// C2 as normalised by Dehnen & Aly 2012), from `tests/data/kernel_reference_values.csv`.
#[test]
fn matches_published_reference_values() {
    let text = include_str!("data/kernel_reference_values.csv");
    let mut rows = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let mut checked = 0;
    for line in rows.filter(|l| !l.trim().is_empty()) {
        let c: Vec<&str> = line.split(',').collect();
        let kind = match c[col("kernel")] {
            "cubic_spline_M4" => KernelKind::CubicSpline,
            "wendland_C2" => KernelKind::WendlandC2,
            other => panic!("unknown kernel {other}"),
        };
        let dim: usize = c[col("dim")].parse().unwrap();
        let num = |name: &str| c[col(name)].parse::<f64>().unwrap();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-11 * (1.0 + b.abs());
        assert_eq!(kind.kappa(), num("support_radius_over_h"));
        assert!(close(kind.sigma(dim), num("sigma_d")), "{kind:?} {dim}D sigma");
        assert!(close(kind.sigma(dim) * kind.f(0.0, dim), num("W0_h1")));
        for q in ["0.5", "1.0", "1.5", "2.0"] {
            let qv: f64 = q.parse().unwrap();
            assert!(close(kind.sigma(dim) * kind.f(qv, dim), num(&format!("W_q{q}"))), "{kind:?} {dim}D W({q})");
        }
        for q in ["0.5", "1.0", "1.5"] {
            let qv: f64 = q.parse().unwrap();
            assert!(
                close(kind.sigma(dim) * kind.df(qv, dim), num(&format!("dWdq_q{q}"))),
                "{kind:?} {dim}D dW/dq({q})"
            );
        }
        checked += 1;
    }
    assert_eq!(checked, 6);
}
