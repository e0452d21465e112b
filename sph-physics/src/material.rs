//! The fluid's material constants and its equation of state.

use serde::{Deserialize, Serialize};
use sph_kernels::prelude::*;

/// The weakly-compressible equation of state `p(ρ)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum EosKind {
    /// Tait (Cole 1948; Monaghan 1994, J. Comput. Phys. 110, 399):
    /// `p = B ((ρ/ρ0)^γ − 1) + p_b`, `B = ρ0 c0² / γ`.
    #[default]
    Tait,
    /// Linear: `p = c0² (ρ − ρ0) + p_b` (Morris, Fox & Zhu 1997).
    Linear,
}

/// Material constants of the fluid, with the equation of state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Rest density `ρ0` (kg/m^d).
    pub rho0: f64,
    /// Speed of sound `c0` (m/s).
    pub c0: f64,
    /// Tait exponent `γ` (7 for water).
    pub gamma: f64,
    /// Background pressure `p_b` (Pa), added to the equation of state.
    pub background_pressure: f64,
    /// The equation of state.
    pub eos: EosKind,
    /// Kinematic viscosity `ν` (m²/s), used by laminar viscosity and the viscous time step.
    pub nu: f64,
}

impl Material {
    /// `B = ρ0 c0²/γ` of the Tait equation.
    pub fn tait_b(&self) -> f64 {
        self.rho0 * self.c0 * self.c0 / self.gamma
    }
    /// `p(ρ)`.
    #[inline(always)]
    pub fn pressure<R: Real>(&self, rho: R) -> R {
        let pb = R::of(self.background_pressure);
        match self.eos {
            EosKind::Tait => R::of(self.tait_b()) * ((rho / R::of(self.rho0)).powf(R::of(self.gamma)) - R::one()) + pb,
            EosKind::Linear => R::of(self.c0 * self.c0) * (rho - R::of(self.rho0)) + pb,
        }
    }
    /// The inverse `ρ(p)` (for wall particles whose pressure is prescribed, Adami et al. 2012).
    #[inline(always)]
    pub fn density<R: Real>(&self, p: R) -> R {
        let p = p - R::of(self.background_pressure);
        match self.eos {
            EosKind::Tait => {
                let x = (p / R::of(self.tait_b()) + R::one()).max(R::of(1e-6));
                R::of(self.rho0) * x.powf(R::of(1.0 / self.gamma))
            }
            EosKind::Linear => R::of(self.rho0) + p / R::of(self.c0 * self.c0),
        }
    }
    /// The hydrostatic density at depth `depth` below a free surface under gravity `g`
    /// (consistent with the equation of state): `ρ = ρ(ρ0 g depth)`.
    pub fn hydrostatic_density(&self, g: f64, depth: f64) -> f64 {
        self.density(self.rho0 * g * depth + self.background_pressure)
    }
}
