use crate::{AccelerationTerm, SweepFields};
use serde::{Deserialize, Serialize};
use sph_core::Pair;
use sph_kernels::prelude::*;

/// The discrete form of the laminar viscous term `ν ∇²v`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ViscosityForm {
    /// Morris, Fox & Zhu 1997 (J. Comput. Phys. 136, 214, eq. 8), with `μ = ρν`:
    ///
    /// `dv_a/dt += Σ_b m_b (μ_a + μ_b)/(ρ_a ρ_b) · r_ab·∇_a W_ab/(r_ab² + η²) · v_ab`.
    ///
    /// The Brookshaw Laplacian of the velocity: exact for the shear of a Poiseuille or
    /// Couette profile; conserves linear but not angular momentum. The default.
    #[default]
    Morris,
    /// The pairwise central form of Monaghan & Gingold 1983 with the coefficient that makes it
    /// equal to `ν∇²v` in the continuum (Monaghan 2005, Rep. Prog. Phys. 68, 1703, §6; Cleary
    /// 1998, Appl. Math. Model. 22, 981):
    ///
    /// `dv_a/dt += Σ_b m_b 2(d + 2) ν/ρ̄_ab · v_ab·r_ab/(r_ab² + η²) · ∇_a W_ab`.
    ///
    /// Every pair force lies along `r_ab`, so it conserves angular momentum too.
    Monaghan,
}

/// Laminar (Newtonian) viscosity `ν ∇²v` with the material's kinematic viscosity `ν`, in the
/// form chosen by [`ViscosityForm`], with `η = 0.01 h`.
///
/// Morris et al. 1997 use `η = 0.1 h`, but `η` weights every pair by `r²/(r² + η²)`: at
/// `h/dx = 1.5` that lowers the viscous force by about 2% at every resolution, measured as a
/// +2.5% centre-line speed in `poiseuille-2d` that did not converge away (3.1% → 2.6% L2
/// error from L/20 to L/40). `η = 0.01 h` only keeps coincident particles finite.
///
/// Wall neighbours enter with their no-slip velocity when an [`crate::plugins::AdamiWall`]
/// provides one (`v_w* = 2 v_w − ṽ_f`, Adami et al. 2012 eq. 23: a moving wall's prescribed
/// velocity is seen by viscosity), else with their own velocity. An [`AccelerationTerm`], so
/// it can share the pressure force's sweep.
#[derive(Clone, Copy, Debug, Default)]
pub struct LaminarViscosity {
    /// The discrete form.
    pub form: ViscosityForm,
}

impl LaminarViscosity {
    /// Laminar viscosity in the given form.
    pub fn new(form: ViscosityForm) -> Self {
        Self { form }
    }
}

impl<V: SphVector, K: Kernel> AccelerationTerm<V, K> for LaminarViscosity {
    fn name(&self) -> &'static str {
        "laminar_viscosity"
    }
    #[inline(always)]
    fn term(&self, s: &SweepFields<'_, V>, p: &Pair<'_, V, K>) -> V {
        if p.a == p.b {
            return V::ZERO;
        }
        self.pair_term(s, p.a, p.b, p.r_ab, p.r * p.r, s.m[p.b], p.grad_w())
    }
    /// Both forms are `m_b ∇W_ab` times fields and `r_ab` (Morris through
    /// `r_ab·(m_b ∇W_ab)`), so a [`crate::Sweep`] streams them from an implicit solver's table.
    fn has_gradient_form(&self) -> bool {
        true
    }
    /// As [`AccelerationTerm::term`], from `m_grad_w = m_b ∇W_ab`. A self pair (`b = a`,
    /// which the table holds) adds zero: `r_ab`, `v_ab` and `∇W_aa` all vanish.
    #[inline(always)]
    fn gradient_term(&self, s: &SweepFields<'_, V>, a: usize, b: usize, r_ab: V, m_grad_w: V) -> V {
        self.pair_term(s, a, b, r_ab, r_ab.length_squared(), V::Real::one(), m_grad_w)
    }
}

impl LaminarViscosity {
    /// The pair's term in the chosen form, from `r_ab`, `r2 = |r_ab|²` and the kernel
    /// gradient as `m ∇W_ab` split into a factor `m` and a vector `g` (the search's
    /// `m_b` and `∇W_ab`, or the table's `1` and `m_b ∇W_ab`: each path multiplies as it
    /// did before the two shared this body).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn pair_term<V: SphVector>(
        &self,
        s: &SweepFields<'_, V>,
        a: usize,
        b: usize,
        r_ab: V,
        r2: V::Real,
        m: V::Real,
        g: V,
    ) -> V {
        let vb = if b < s.n_fluid { s.v[b] } else { s.wall_v[b] };
        let v_ab = s.v[a] - vb;
        let (ra, rb) = (s.rho[a], s.rho[b]);
        let q = r2 + V::Real::of(1e-4) * s.h * s.h;
        match self.form {
            ViscosityForm::Morris => v_ab * (m * s.nu * (ra + rb) / (ra * rb) * r_ab.dot(g) / q),
            ViscosityForm::Monaghan => {
                let k = V::Real::of(2.0 * (V::DIM as f64 + 2.0));
                g * (m * k * s.nu / (V::Real::of(0.5) * (ra + rb)) * v_ab.dot(r_ab) / q)
            }
        }
    }
}
