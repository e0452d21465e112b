//! Time integrators and time-step control.

use serde::{Deserialize, Serialize};

/// The time integration scheme.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum IntegratorKind {
    /// Kick–drift–kick leapfrog (velocity Verlet; Verlet 1967, Swope et al. 1982): second
    /// order, symplectic for conservative forces, one rates evaluation per step:
    /// `v ← v + dt/2 a`, `ρ ← ρ + dt/2 ρ̇`, `x ← x + dt v`, evaluate, `v ← v + dt/2 a`,
    /// `ρ ← ρ + dt/2 ρ̇`. With the continuity density this kicks ρ and v together, which is
    /// not symplectic for their acoustic coupling: measured unstable in the hydrostatic tank
    /// at cfl 0.25 (stable at 0.05). Use it with summation density or small steps.
    KickDriftKick,
    /// Predictor–corrector (the explicit midpoint rule, Monaghan 1989 J. Comput. Phys. 82, 1):
    /// predict to `t + dt/2` with the current rates, evaluate there, correct
    /// `v = v0 + dt a`, `x = x0 + dt (v0 + v)/2`, `ρ = ρ0 + dt ρ̇`, evaluate at `t + dt`.
    /// Second order, two rates evaluations per step; the scheme of DualSPHysics' symplectic
    /// option. The default.
    #[default]
    PredictorCorrector,
}

/// How the time step is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum TimeStepControl {
    /// A fixed step (s).
    Fixed(f64),
    /// The minimum of the acoustic (CFL), force and viscous conditions (Monaghan 1992 §10;
    /// Morris, Fox & Zhu 1997 eqs. 17–19):
    /// `dt = min(cfl h/(c0 + |v|max), force √(h/|a|max), viscous h²/ν)`.
    Adaptive {
        /// Acoustic coefficient (0.25; DualSPHysics uses 0.2).
        cfl: f64,
        /// Force coefficient (0.25).
        force: f64,
        /// Viscous coefficient (0.125).
        viscous: f64,
    },
}

impl Default for TimeStepControl {
    fn default() -> Self {
        TimeStepControl::Adaptive { cfl: 0.25, force: 0.25, viscous: 0.125 }
    }
}

impl TimeStepControl {
    /// The step for smoothing length `h`, speed of sound `c0`, kinematic viscosity `nu`, and
    /// the largest speed and acceleration among the fluid particles.
    pub fn dt(&self, h: f64, c0: f64, nu: f64, v_max: f64, a_max: f64) -> f64 {
        match *self {
            TimeStepControl::Fixed(dt) => dt,
            TimeStepControl::Adaptive { cfl, force, viscous } => {
                let mut dt = cfl * h / (c0 + v_max);
                if a_max > 0.0 {
                    dt = dt.min(force * (h / a_max).sqrt());
                }
                if nu > 0.0 {
                    dt = dt.min(viscous * h * h / nu);
                }
                dt
            }
        }
    }
}
