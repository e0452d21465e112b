//! The scalar type of a simulation: `f64` (default) or `f32`.

use std::fmt::{Debug, Display};
use std::iter::Sum;
use std::ops::{AddAssign, DivAssign, MulAssign, SubAssign};

/// A floating-point scalar an SPH simulation can run in.
///
/// It is [`num_traits::Float`] (all of `sqrt`, `exp`, `powi`, `min`, `max`, …) plus the compound
/// assignment operators and the thread-safety bounds every parallel loop needs, and two
/// conversions to and from `f64`, in which all constants of this workspace are written.
///
/// Implemented for `f32` and `f64`; precision is one of the knobs whose cost and error we
/// measure, so everything from the kernels up is generic over it. A scalar is also a 1D
/// [`crate::SphVector`] over itself, so generic code can treat scalar and vector fields alike.
///
/// ```
/// use sph_kernels::Real;
/// fn half<R: Real>(x: R) -> R { x * R::of(0.5) }
/// assert_eq!(half(3.0f32), 1.5);
/// assert_eq!(half(3.0f64), 1.5);
/// ```
pub trait Real:
    num_traits::Float
    + num_traits::FloatConst
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Sum
    + Default
    + Debug
    + Display
    + Send
    + Sync
    + 'static
    + crate::SphVector<Real = Self>
{
    /// `"f32"` or `"f64"`, for logs and benchmark names.
    const NAME: &'static str;
    /// Converts an `f64` constant to this scalar (rounding to nearest for `f32`).
    fn of(x: f64) -> Self;
    /// Widens this scalar to `f64` (exact).
    fn as_f64(self) -> f64;
}

impl Real for f32 {
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn as_f64(self) -> f64 {
        self as f64
    }
}

impl Real for f64 {
    const NAME: &'static str = "f64";
    #[inline(always)]
    fn of(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn as_f64(self) -> f64 {
        self
    }
}
