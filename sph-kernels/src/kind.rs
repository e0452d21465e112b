//! [`KernelKind`]: the serde-deserialisable choice of kernel a scene names.

use crate::{CubicSpline, Gaussian, Kernel, QuinticSpline, Real, WendlandC2, WendlandC4, WendlandC6};
use serde::{Deserialize, Serialize};

fn default_cutoff() -> f64 {
    3.0
}

/// The kernel a scene chooses by name, with its parameters, e.g. in RON
/// `kernel: WendlandC2` or `kernel: Gaussian(cutoff: 3.0)`.
///
/// Two ways to run with it: [`KernelKind::visit`] dispatches once to a [`KernelVisitor`]
/// monomorphised for the concrete kernel type (the fastest pair loops, one copy of the code
/// per kernel); or the enum is itself a [`Kernel`] that matches on the variant at each
/// evaluation (one copy of the code for all kernels, the `sph` program's choice for every
/// kernel but Wendland C2).
///
/// ```
/// use sph_kernels::{KernelKind, Kernel};
/// let k: KernelKind = ron::from_str("Gaussian(cutoff: 2.5)").unwrap();
/// assert_eq!(k.kappa(), 2.5);
/// let k: KernelKind = ron::from_str("WendlandC2").unwrap();
/// assert_eq!(k.name(), "wendland_c2");
/// assert!(ron::from_str::<KernelKind>("Gaussian(cutof: 2.5)").is_err()); // unknown field
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum KernelKind {
    /// [`CubicSpline`], support 2h.
    CubicSpline,
    /// [`QuinticSpline`], support 3h.
    QuinticSpline,
    /// [`WendlandC2`], support 2h.
    WendlandC2,
    /// [`WendlandC4`], support 2h.
    WendlandC4,
    /// [`WendlandC6`], support 2h.
    WendlandC6,
    /// [`Gaussian`] truncated at `cutoff · h`.
    Gaussian {
        /// Truncation radius in units of h, in `[2, 10]` (default 3).
        #[serde(default = "default_cutoff")]
        cutoff: f64,
    },
}

impl Default for KernelKind {
    /// Wendland C2, DualSPHysics' default: no pairing instability (Dehnen & Aly 2012).
    fn default() -> Self {
        KernelKind::WendlandC2
    }
}

/// Code to run with a concrete kernel type, chosen at run time by [`KernelKind::visit`].
pub trait KernelVisitor {
    /// What the visit returns.
    type Output;
    /// Runs with the concrete kernel `kernel`.
    fn visit<K: Kernel>(self, kernel: K) -> Self::Output;
}

/// An error in a kernel's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct KernelParamError(pub String);

impl std::fmt::Display for KernelParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for KernelParamError {}

impl KernelKind {
    /// Every kernel with its default parameters, in documentation order.
    pub const ALL: [KernelKind; 6] = [
        KernelKind::CubicSpline,
        KernelKind::QuinticSpline,
        KernelKind::WendlandC2,
        KernelKind::WendlandC4,
        KernelKind::WendlandC6,
        KernelKind::Gaussian { cutoff: 3.0 },
    ];

    /// Checks the parameters (the Gaussian cutoff must lie in `[2, 10]`).
    pub fn validate(&self) -> Result<(), KernelParamError> {
        match *self {
            KernelKind::Gaussian { cutoff } if !(2.0..=10.0).contains(&cutoff) => Err(KernelParamError(format!(
                "Gaussian cutoff = {cutoff} is outside the valid range [2, 10] (in units of h)"
            ))),
            _ => Ok(()),
        }
    }

    /// The usual range of `h/dx` for this kernel: below it the Shepard sum on a lattice is off
    /// by more than a few percent, above it the cost grows as `(h/dx)^d` for little gain.
    pub fn h_over_dx_range(&self) -> (f64, f64) {
        match self {
            KernelKind::CubicSpline => (1.0, 2.0),
            KernelKind::QuinticSpline => (1.0, 1.5),
            KernelKind::WendlandC2 => (1.2, 2.0),
            KernelKind::WendlandC4 => (1.3, 2.5),
            KernelKind::WendlandC6 => (1.5, 3.0),
            KernelKind::Gaussian { .. } => (1.0, 1.5),
        }
    }

    /// Runs `visitor` with the concrete kernel type (one dispatch, then monomorphised code).
    pub fn visit<Vis: KernelVisitor>(&self, visitor: Vis) -> Vis::Output {
        match *self {
            KernelKind::CubicSpline => visitor.visit(CubicSpline),
            KernelKind::QuinticSpline => visitor.visit(QuinticSpline),
            KernelKind::WendlandC2 => visitor.visit(WendlandC2),
            KernelKind::WendlandC4 => visitor.visit(WendlandC4),
            KernelKind::WendlandC6 => visitor.visit(WendlandC6),
            KernelKind::Gaussian { cutoff } => visitor.visit(Gaussian::new(cutoff)),
        }
    }
}

/// Dispatch per call: a `match` on the variant at each evaluation. One compiled copy of the
/// caller serves every kernel; [`KernelKind::visit`] gives faster pair loops at the price of
/// one copy per kernel.
impl Kernel for KernelKind {
    fn name(&self) -> &'static str {
        struct Name;
        impl KernelVisitor for Name {
            type Output = &'static str;
            fn visit<K: Kernel>(self, k: K) -> &'static str {
                k.name()
            }
        }
        self.visit(Name)
    }
    fn kappa(&self) -> f64 {
        match *self {
            KernelKind::QuinticSpline => 3.0,
            KernelKind::Gaussian { cutoff } => Gaussian::new(cutoff).kappa(),
            _ => 2.0,
        }
    }
    fn sigma(&self, dim: usize) -> f64 {
        struct Sigma(usize);
        impl KernelVisitor for Sigma {
            type Output = f64;
            fn visit<K: Kernel>(self, k: K) -> f64 {
                k.sigma(self.0)
            }
        }
        self.visit(Sigma(dim))
    }
    fn f<R: Real>(&self, q: R, dim: usize) -> R {
        match *self {
            KernelKind::CubicSpline => CubicSpline.f(q, dim),
            KernelKind::QuinticSpline => QuinticSpline.f(q, dim),
            KernelKind::WendlandC2 => WendlandC2.f(q, dim),
            KernelKind::WendlandC4 => WendlandC4.f(q, dim),
            KernelKind::WendlandC6 => WendlandC6.f(q, dim),
            KernelKind::Gaussian { cutoff } => Gaussian::new(cutoff).f(q, dim),
        }
    }
    fn df<R: Real>(&self, q: R, dim: usize) -> R {
        match *self {
            KernelKind::CubicSpline => CubicSpline.df(q, dim),
            KernelKind::QuinticSpline => QuinticSpline.df(q, dim),
            KernelKind::WendlandC2 => WendlandC2.df(q, dim),
            KernelKind::WendlandC4 => WendlandC4.df(q, dim),
            KernelKind::WendlandC6 => WendlandC6.df(q, dim),
            KernelKind::Gaussian { cutoff } => Gaussian::new(cutoff).df(q, dim),
        }
    }
    fn df_over_q<R: Real>(&self, q: R, dim: usize) -> R {
        match *self {
            KernelKind::CubicSpline => CubicSpline.df_over_q(q, dim),
            KernelKind::QuinticSpline => QuinticSpline.df_over_q(q, dim),
            KernelKind::WendlandC2 => WendlandC2.df_over_q(q, dim),
            KernelKind::WendlandC4 => WendlandC4.df_over_q(q, dim),
            KernelKind::WendlandC6 => WendlandC6.df_over_q(q, dim),
            KernelKind::Gaussian { cutoff } => Gaussian::new(cutoff).df_over_q(q, dim),
        }
    }
}
