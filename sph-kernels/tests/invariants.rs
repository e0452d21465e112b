//! Property tests of every kernel in 1D, 2D and 3D: normalisation, compact support, sign and
//! monotonicity, symmetry, derivative consistency and lattice sums.

mod common;

use common::radial_integral;
use glam::{DVec2, DVec3};
use proptest::prelude::*;
use sph_kernels::prelude::*;
use sph_kernels::{
    CubicSpline, Gaussian, KernelKind, QuinticSpline, SmoothingKernel, WendlandC2, WendlandC4, WendlandC6,
    lattice_moments,
};

/// A random vector of the given dimension with components in [-1, 1].
fn unit_box<V: SphVector<Real = f64>>() -> impl Strategy<Value = V> {
    proptest::collection::vec(-1.0f64..1.0, V::DIM).prop_map(|c| V::from_fn(|i| c[i]))
}

/// Generates the property tests of one kernel (`$k`, an expression) in one dimension (`$v`, a
/// vector type over f64).
macro_rules! kernel_props {
    ($modname:ident, $k:expr, $v:ty) => {
        mod $modname {
            use super::*;
            type V = $v;
            fn k() -> impl Kernel {
                $k
            }

            #[test]
            fn normalisation_is_one() {
                for h in [1e-3, 0.02, 1.0, 7.5] {
                    let i = radial_integral(k(), h, V::DIM);
                    assert!((i - 1.0).abs() < 1e-6, "{} {}D h={h}: ∫W dV = {i}", k().name(), V::DIM);
                }
            }

            proptest! {
                #![proptest_config(ProptestConfig::with_cases(256))]

                #[test]
                fn normalisation_any_h(h in 1e-4f64..1e4) {
                    let i = radial_integral(k(), h, V::DIM);
                    prop_assert!((i - 1.0).abs() < 1e-6, "∫W dV = {} at h = {}", i, h);
                }

                #[test]
                fn compact_support(dir in unit_box::<V>(), h in 1e-3f64..10.0, extra in 0.0f64..3.0) {
                    prop_assume!(dir.length() > 1e-6);
                    let sk = SmoothingKernel::<V, _>::new(k(), h);
                    let r = sk.support_radius() * (1.0 + extra);
                    let r_ab = dir * (r / dir.length());
                    let r = r_ab.length();
                    prop_assume!(r >= sk.support_radius());
                    prop_assert_eq!(sk.w(r), 0.0);
                    prop_assert_eq!(sk.grad_w(r_ab, r), V::ZERO);
                }

                #[test]
                fn non_negative_and_non_increasing(q1 in 0.0f64..4.0, dq in 0.0f64..4.0) {
                    let q2 = q1 + dq;
                    let (f1, f2) = (k().f(q1, V::DIM), k().f(q2, V::DIM));
                    prop_assert!(f2 >= 0.0 && f1 >= f2, "f({}) = {}, f({}) = {}", q1, f1, q2, f2);
                    prop_assert!(k().df(q1, V::DIM) <= 0.0);
                }

                #[test]
                fn symmetric_and_antisymmetric(x in unit_box::<V>(), h in 0.1f64..2.0) {
                    let sk = SmoothingKernel::<V, _>::new(k(), h);
                    let (r, rn) = (x.length(), (-x).length());
                    prop_assert_eq!(sk.w(r), sk.w(rn));
                    prop_assert_eq!(sk.grad_w(-x, rn), -sk.grad_w(x, r));
                    prop_assert!(sk.grad_w(x, r).is_finite());
                }

                #[test]
                fn dw_dr_matches_central_difference(q in 0.0f64..3.5, h in 0.01f64..10.0) {
                    let sk = SmoothingKernel::<V, _>::new(k(), h);
                    let eps = 1e-6 * h;
                    let r = q * h;
                    let kappa = k().kappa();
                    // the truncated Gaussian jumps at its cut: no derivative there
                    prop_assume!((r - kappa * h).abs() > 2.0 * eps && r > eps);
                    let fd = (sk.w(r + eps) - sk.w(r - eps)) / (2.0 * eps);
                    let scale = sk.w(0.0) / h; // |dW/dr| is of order W(0)/h
                    prop_assert!((fd - sk.dw_dr(r)).abs() <= 1e-6 * scale,
                        "q = {}: finite difference {} vs dW/dr {}", q, fd, sk.dw_dr(r));
                }

                /// The division-free gradient `σ h^(−d−2) (f'(q)/q) r_ab` is the textbook
                /// `dW/dr · r_ab / r` to round-off.
                #[test]
                fn grad_w_is_dw_dr_along_r_ab(x in unit_box::<V>(), h in 0.1f64..2.0) {
                    let sk = SmoothingKernel::<V, _>::new(k(), h);
                    let r = x.length();
                    prop_assume!(r > 1e-9);
                    let want = x * (sk.dw_dr(r) / r);
                    let scale = sk.w(0.0) / h;
                    prop_assert!((sk.grad_w(x, r) - want).length() <= 1e-12 * scale,
                        "r = {}: {:?} vs {:?}", r, sk.grad_w(x, r), want);
                    prop_assert!((k().df_over_q(r / h, V::DIM) * (r / h) - k().df(r / h, V::DIM)).abs() <= 1e-12);
                }

                #[test]
                fn f32_agrees_with_f64(q in 0.0f64..3.5) {
                    let f64v = k().f(q, V::DIM);
                    let f32v = k().f(q as f32, V::DIM) as f64;
                    prop_assert!((f64v - f32v).abs() <= 1e-6 * k().f(0.0, V::DIM), "q={} f64 {} f32 {}", q, f64v, f32v);
                }
            }

            #[test]
            fn gradient_at_origin_is_zero() {
                let sk = SmoothingKernel::<V, _>::new(k(), 0.5);
                assert_eq!(sk.grad_w(V::ZERO, 0.0), V::ZERO);
                assert_eq!(sk.dw_dr(0.0), 0.0);
            }

            #[test]
            fn lattice_gradient_sum_vanishes() {
                for h_dx in [1.0, 1.3, 1.7, 2.0, 2.5] {
                    let m = lattice_moments(k(), h_dx, V::DIM);
                    assert!(m.gradient_sum < 1e-12, "h/dx = {h_dx}: |Σ V ∇W| = {}", m.gradient_sum);
                }
            }
        }
    };
}

kernel_props!(cubic_1d, CubicSpline, f64);
kernel_props!(cubic_2d, CubicSpline, DVec2);
kernel_props!(cubic_3d, CubicSpline, DVec3);
kernel_props!(quintic_1d, QuinticSpline, f64);
kernel_props!(quintic_2d, QuinticSpline, DVec2);
kernel_props!(quintic_3d, QuinticSpline, DVec3);
kernel_props!(wendland_c2_1d, WendlandC2, f64);
kernel_props!(wendland_c2_2d, WendlandC2, DVec2);
kernel_props!(wendland_c2_3d, WendlandC2, DVec3);
kernel_props!(wendland_c4_1d, WendlandC4, f64);
kernel_props!(wendland_c4_2d, WendlandC4, DVec2);
kernel_props!(wendland_c4_3d, WendlandC4, DVec3);
kernel_props!(wendland_c6_1d, WendlandC6, f64);
kernel_props!(wendland_c6_2d, WendlandC6, DVec2);
kernel_props!(wendland_c6_3d, WendlandC6, DVec3);
kernel_props!(gaussian_1d, Gaussian::default(), f64);
kernel_props!(gaussian_2d, Gaussian::default(), DVec2);
kernel_props!(gaussian_3d, Gaussian::default(), DVec3);

#[test]
fn kernel_kind_dispatch_matches_the_concrete_kernels() {
    for kind in KernelKind::ALL {
        kind.validate().unwrap();
        for dim in 1..=3 {
            for i in 0..40 {
                let q = i as f64 * 0.09;
                let (a, b, c) = (kind.f(q, dim), kind.df(q, dim), kind.df_over_q(q, dim));
                struct Eval(f64, usize);
                impl sph_kernels::KernelVisitor for Eval {
                    type Output = (f64, f64, f64);
                    fn visit<K: Kernel>(self, k: K) -> (f64, f64, f64) {
                        (k.f(self.0, self.1), k.df(self.0, self.1), k.df_over_q(self.0, self.1))
                    }
                }
                assert_eq!((a, b, c), kind.visit(Eval(q, dim)));
            }
        }
        let text = ron::to_string(&kind).unwrap();
        assert_eq!(ron::from_str::<KernelKind>(&text).unwrap(), kind);
    }
    assert!(KernelKind::Gaussian { cutoff: 1.0 }.validate().is_err());
    assert!(ron::from_str::<KernelKind>("WendlandC3").is_err());
}
