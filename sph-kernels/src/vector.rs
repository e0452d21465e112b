//! The one abstraction tying dimension, scalar and vector together: [`SphVector`].

use crate::Real;
use glam::{DMat2, DMat3, DVec2, DVec3, Mat2, Mat3, Vec2, Vec3};
use num_traits::Float as _;
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A position/velocity vector of an SPH simulation in `DIM` spatial dimensions over the scalar
/// [`SphVector::Real`].
///
/// Every generic item of the workspace is parameterised by one `V: SphVector`; the scalar is
/// `V::Real` and the dimension `V::DIM`, a constant the compiler folds (so `match V::DIM`
/// in a kernel normalisation costs nothing). Implemented for
///
/// | type | dimension | scalar |
/// |---|---|---|
/// | `f32`, `f64` | 1 | itself |
/// | [`glam::Vec2`], [`glam::DVec2`] | 2 | `f32`, `f64` |
/// | [`glam::Vec3`], [`glam::DVec3`] | 3 | `f32`, `f64` |
///
/// Laws (checked by property tests): `a + ZERO = a`, `a − a = ZERO`, `dot` is symmetric and
/// bilinear, `length_squared(a) = dot(a, a) ≥ 0`, `from_array(to_array(a)) = a`, and
/// `component(i)` is the `i`-th entry of `to_array`.
///
/// ```
/// use sph_kernels::SphVector;
/// use glam::DVec2;
/// fn norm<V: SphVector>(v: V) -> V::Real { v.length() }
/// assert_eq!(norm(DVec2::new(3.0, 4.0)), 5.0);
/// assert_eq!(<glam::Vec3 as SphVector>::DIM, 3);
/// assert_eq!(norm(-2.0f64), 2.0); // a scalar is a 1D vector
/// ```
pub trait SphVector:
    Copy
    + Debug
    + PartialEq
    + Default
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + Mul<<Self as SphVector>::Real, Output = Self>
    + Div<<Self as SphVector>::Real, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign<<Self as SphVector>::Real>
{
    /// The scalar type (`f32` or `f64`).
    type Real: Real;
    /// The components as a fixed-size array `[Real; DIM]` (e.g. for an rstar point).
    type Array: Copy + Debug + Default + PartialEq + Send + Sync + AsRef<[Self::Real]> + AsMut<[Self::Real]>;
    /// A `DIM × DIM` matrix (second-order tensor) over `Real`: glam's `Mat2`/`Mat3`/`DMat2`/
    /// `DMat3`, or the scalar itself in 1D. Used for kernel-gradient correction (Bonet & Lok
    /// 1999) and velocity gradients.
    type Tensor: Copy + Debug + PartialEq + Send + Sync + 'static + Add<Output = Self::Tensor> + AddAssign;
    /// The number of spatial dimensions, 1, 2 or 3.
    const DIM: usize;
    /// The zero vector.
    const ZERO: Self;

    /// The vector with every component equal to `x`.
    fn splat(x: Self::Real) -> Self;
    /// The Euclidean inner product `a · b`.
    fn dot(self, other: Self) -> Self::Real;
    /// The squared length `a · a`.
    #[inline(always)]
    fn length_squared(self) -> Self::Real {
        self.dot(self)
    }
    /// The Euclidean length `|a|`.
    #[inline(always)]
    fn length(self) -> Self::Real {
        self.length_squared().sqrt()
    }
    /// The components as an array.
    fn to_array(self) -> Self::Array;
    /// The vector with the given components.
    fn from_array(a: Self::Array) -> Self;
    /// Component `i` (`0 ≤ i < DIM`).
    #[inline(always)]
    fn component(self, i: usize) -> Self::Real {
        self.to_array().as_ref()[i]
    }
    /// The vector whose component `i` is `f(i)`.
    #[inline]
    fn from_fn(mut f: impl FnMut(usize) -> Self::Real) -> Self {
        let mut a = Self::Array::default();
        for (i, c) in a.as_mut().iter_mut().enumerate() {
            *c = f(i);
        }
        Self::from_array(a)
    }
    /// The component-wise product.
    #[inline]
    fn mul_elementwise(self, other: Self) -> Self {
        let (a, b) = (self.to_array(), other.to_array());
        Self::from_fn(|i| a.as_ref()[i] * b.as_ref()[i])
    }
    /// The components of a slice of vectors as one slice of reals, `[x_0, y_0, z_0, x_1, …]`
    /// (glam's vectors are `#[repr(C)]` rows of `DIM` reals; the cast is bytemuck's): for
    /// the streaming passes over every component, such as the guards' finiteness test, which
    /// the compiler vectorises over the reals.
    ///
    /// ```
    /// use sph_kernels::SphVector;
    /// let x = [glam::Vec3::new(1.0, 2.0, 3.0), glam::Vec3::new(4.0, 5.0, 6.0)];
    /// assert_eq!(glam::Vec3::flat(&x), &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    /// ```
    fn flat(v: &[Self]) -> &[Self::Real];
    /// Whether every component is finite (neither NaN nor ±∞).
    #[inline]
    fn all_finite(self) -> bool {
        self.to_array().as_ref().iter().all(|c| c.is_finite())
    }
    /// The components as three `f64`, the missing ones 0 (for output and records, which are
    /// 3D whatever the dimension).
    ///
    /// ```
    /// use sph_kernels::SphVector;
    /// assert_eq!(glam::Vec2::new(1.5, -2.0).to_f64x3(), [1.5, -2.0, 0.0]);
    /// ```
    #[inline]
    fn to_f64x3(self) -> [f64; 3] {
        std::array::from_fn(|i| if i < Self::DIM { self.component(i).as_f64() } else { 0.0 })
    }
    /// The zero tensor.
    fn tensor_zero() -> Self::Tensor;
    /// The identity tensor.
    fn tensor_identity() -> Self::Tensor;
    /// The outer product `a ⊗ b = a bᵀ`, so that `(a ⊗ b)·c = a (b·c)`.
    fn outer(self, other: Self) -> Self::Tensor;
    /// The tensor applied to a vector, `T·v`.
    fn apply(t: Self::Tensor, v: Self) -> Self;
    /// The tensor times a scalar.
    fn tensor_scale(t: Self::Tensor, s: Self::Real) -> Self::Tensor;
    /// The determinant of `t`.
    fn determinant(t: Self::Tensor) -> Self::Real;
    /// The inverse of `t`, or `None` if `|det t| ≤ min_det` (singular or nearly so).
    fn try_inverse(t: Self::Tensor, min_det: Self::Real) -> Option<Self::Tensor>;
}

macro_rules! impl_scalar_as_1d {
    ($t:ty) => {
        impl SphVector for $t {
            type Real = $t;
            type Array = [$t; 1];
            type Tensor = $t;
            const DIM: usize = 1;
            const ZERO: Self = 0.0;
            #[inline(always)]
            fn splat(x: $t) -> Self {
                x
            }
            #[inline(always)]
            fn dot(self, other: Self) -> $t {
                self * other
            }
            #[inline(always)]
            fn length(self) -> $t {
                self.abs()
            }
            #[inline(always)]
            fn to_array(self) -> [$t; 1] {
                [self]
            }
            #[inline(always)]
            fn from_array(a: [$t; 1]) -> Self {
                a[0]
            }
            #[inline(always)]
            fn flat(v: &[Self]) -> &[$t] {
                v
            }
            fn tensor_zero() -> $t {
                0.0
            }
            fn tensor_identity() -> $t {
                1.0
            }
            #[inline(always)]
            fn outer(self, other: Self) -> $t {
                self * other
            }
            #[inline(always)]
            fn apply(t: $t, v: Self) -> Self {
                t * v
            }
            #[inline(always)]
            fn tensor_scale(t: $t, s: $t) -> $t {
                t * s
            }
            fn determinant(t: $t) -> $t {
                t
            }
            fn try_inverse(t: $t, min_det: $t) -> Option<$t> {
                (t.abs() > min_det).then(|| 1.0 / t)
            }
        }
    };
}
impl_scalar_as_1d!(f32);
impl_scalar_as_1d!(f64);

macro_rules! impl_glam {
    ($t:ty, $r:ty, $d:expr, $m:ty) => {
        impl SphVector for $t {
            type Real = $r;
            type Array = [$r; $d];
            type Tensor = $m;
            const DIM: usize = $d;
            const ZERO: Self = <$t>::ZERO;
            #[inline(always)]
            fn splat(x: $r) -> Self {
                <$t>::splat(x)
            }
            #[inline(always)]
            fn dot(self, other: Self) -> $r {
                <$t>::dot(self, other)
            }
            #[inline(always)]
            fn length_squared(self) -> $r {
                <$t>::length_squared(self)
            }
            #[inline(always)]
            fn length(self) -> $r {
                <$t>::length(self)
            }
            #[inline(always)]
            fn to_array(self) -> [$r; $d] {
                <$t>::to_array(&self)
            }
            #[inline(always)]
            fn from_array(a: [$r; $d]) -> Self {
                <$t>::from_array(a)
            }
            #[inline(always)]
            fn mul_elementwise(self, other: Self) -> Self {
                self * other
            }
            #[inline(always)]
            fn all_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            #[inline(always)]
            fn flat(v: &[Self]) -> &[$r] {
                bytemuck::cast_slice(v)
            }
            fn tensor_zero() -> $m {
                <$m>::ZERO
            }
            fn tensor_identity() -> $m {
                <$m>::IDENTITY
            }
            #[inline(always)]
            fn outer(self, other: Self) -> $m {
                let b = other.to_array();
                <$m>::from_cols_array_2d(&std::array::from_fn(|j| (self * b[j]).to_array()))
            }
            #[inline(always)]
            fn apply(t: $m, v: Self) -> Self {
                t * v
            }
            #[inline(always)]
            fn tensor_scale(t: $m, s: $r) -> $m {
                t * s
            }
            fn determinant(t: $m) -> $r {
                t.determinant()
            }
            fn try_inverse(t: $m, min_det: $r) -> Option<$m> {
                (t.determinant().abs() > min_det).then(|| t.inverse())
            }
        }
    };
}
impl_glam!(Vec2, f32, 2, Mat2);
impl_glam!(Vec3, f32, 3, Mat3);
impl_glam!(DVec2, f64, 2, DMat2);
impl_glam!(DVec3, f64, 3, DMat3);
