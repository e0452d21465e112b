//! The algebraic laws of [`SphVector`] for every implementing type.

use glam::{DVec2, DVec3, Vec2, Vec3};
use proptest::prelude::*;
use sph_kernels::prelude::*;

fn laws<V: SphVector>(a: V, b: V, s: V::Real) {
    assert_eq!(a + V::ZERO, a);
    let b_copy = a;
    assert_eq!(a - b_copy, V::ZERO);
    assert_eq!(a.dot(b), b.dot(a));
    assert!(a.length_squared() >= V::Real::zero());
    assert_eq!(a.length_squared(), a.dot(a));
    assert_eq!(V::from_array(a.to_array()), a);
    for i in 0..V::DIM {
        assert_eq!(a.component(i), a.to_array().as_ref()[i]);
        assert_eq!((a * s).component(i), a.component(i) * s);
        assert_eq!(a.mul_elementwise(b).component(i), a.component(i) * b.component(i));
    }
    assert_eq!(V::splat(s).component(V::DIM - 1), s);
    assert!(a.all_finite());
    let nan = V::from_fn(|i| if i == 0 { V::Real::nan() } else { V::Real::zero() });
    assert!(!nan.all_finite());
}

proptest! {
    #[test]
    fn laws_hold(c in proptest::collection::vec(-1e3f64..1e3, 7)) {
        laws::<f64>(c[0], c[1], c[6]);
        laws::<f32>(c[0] as f32, c[1] as f32, c[6] as f32);
        laws::<DVec2>(DVec2::new(c[0], c[1]), DVec2::new(c[2], c[3]), c[6]);
        laws::<DVec3>(DVec3::new(c[0], c[1], c[2]), DVec3::new(c[3], c[4], c[5]), c[6]);
        let f = |x: f64| x as f32;
        laws::<Vec2>(Vec2::new(f(c[0]), f(c[1])), Vec2::new(f(c[2]), f(c[3])), f(c[6]));
        laws::<Vec3>(Vec3::new(f(c[0]), f(c[1]), f(c[2])), Vec3::new(f(c[3]), f(c[4]), f(c[5])), f(c[6]));
    }
}

#[test]
fn dimensions() {
    assert_eq!(<f64 as SphVector>::DIM, 1);
    assert_eq!(<Vec2 as SphVector>::DIM, 2);
    assert_eq!(<DVec3 as SphVector>::DIM, 3);
}

fn tensor_laws<V: SphVector<Real = f64>>(a: V, b: V, c: V) {
    // (a ⊗ b)·c = a (b·c)
    let lhs = V::apply(a.outer(b), c);
    let rhs = a * b.dot(c);
    assert!((lhs - rhs).length() <= 1e-9 * (1.0 + rhs.length()));
    assert_eq!(V::apply(V::tensor_identity(), c), c);
    assert_eq!(V::apply(V::tensor_zero(), c), V::ZERO);
    // T = I + a ⊗ b/(1 + |a||b|) is invertible; T⁻¹(T c) = c
    let t = V::tensor_identity() + V::tensor_scale(a.outer(b), 0.5 / (1.0 + a.length() * b.length()));
    let inv = V::try_inverse(t, 1e-12).expect("invertible");
    assert!((V::apply(inv, V::apply(t, c)) - c).length() <= 1e-9 * (1.0 + c.length()));
    assert!(V::try_inverse(V::tensor_zero(), 1e-12).is_none());
}

proptest! {
    #[test]
    fn tensor_laws_hold(c in proptest::collection::vec(-10.0f64..10.0, 9)) {
        tensor_laws::<f64>(c[0], c[1], c[2]);
        tensor_laws::<DVec2>(DVec2::new(c[0], c[1]), DVec2::new(c[2], c[3]), DVec2::new(c[4], c[5]));
        tensor_laws::<DVec3>(DVec3::new(c[0], c[1], c[2]), DVec3::new(c[3], c[4], c[5]), DVec3::new(c[6], c[7], c[8]));
    }
}
