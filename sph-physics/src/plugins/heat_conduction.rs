use crate::{Access, FieldUse, Plugin, Stage, StepContext};
use sph_core::fields::names::{CONDUCTIVITY, DTEMPERATURE_DT, HEAT_CAPACITY, TEMPERATURE};
use sph_core::{FieldError, Particles, ScalarField, Sources};
use sph_kernels::prelude::*;

/// Heat conduction between SPH elements in the form of Cleary & Monaghan 1999 (J. Comput.
/// Phys. 148, 227, eq. 11), with `u = c_p T`:
///
/// `dT_a/dt = (1/c_a) Σ_b (4 m_b k_a k_b)/(ρ_a ρ_b (k_a + k_b)) (T_a − T_b) r_ab·∇_a W_ab/(r_ab² + η²)`,
///
/// the Brookshaw Laplacian of `T` with the harmonic mean of the conductivities, which keeps the
/// heat flux continuous across a jump in `k`. Every pair term is antisymmetric in `(a, b)` up
/// to the factor `m_a c_a`, so the total heat `Σ m c T` is conserved between fluid particles.
/// `η = 0.01 h` (Cleary & Monaghan's `η² = 0.01 h²` biases every pair weight by `r²/(r² + η²)`,
/// ~2% at h/dx 1.5, as measured for viscosity).
///
/// Wall neighbours exchange heat with the fluid through their own `k` and `T`: a wall with a
/// prescribed temperature keeps it (walls have no rate), and a wall with `k = 0` is adiabatic
/// (its pair terms vanish). Reads the per-particle fields `temperature`, `conductivity` and
/// `heat_capacity` (registered and set by the scene), writes `dtemperature_dt` for the fluid;
/// the integrators advance `T` with it.
#[derive(Clone, Debug, Default)]
pub struct HeatConduction {
    handles: Option<[ScalarField; 4]>,
}

impl HeatConduction {
    /// The conduction plugin.
    pub fn new() -> Self {
        Self::default()
    }
}

impl<V: SphVector, K: Kernel> Plugin<V, K> for HeatConduction {
    fn name(&self) -> &'static str {
        "heat_conduction"
    }
    fn stage(&self) -> Stage {
        Stage::Forces
    }
    fn fields(&self) -> Vec<FieldUse> {
        let read = |name| FieldUse { name, scalar: true, access: Access::Read };
        vec![
            read(TEMPERATURE),
            read(CONDUCTIVITY),
            read(HEAT_CAPACITY),
            FieldUse { name: DTEMPERATURE_DT, scalar: true, access: Access::Write },
        ]
    }
    fn init(&mut self, particles: &mut Particles<V>) -> Result<(), FieldError> {
        self.handles = Some([
            particles.scalar_handle(TEMPERATURE)?,
            particles.scalar_handle(CONDUCTIVITY)?,
            particles.scalar_handle(HEAT_CAPACITY)?,
            particles.scalar_handle(DTEMPERATURE_DT)?,
        ]);
        Ok(())
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        let [t, k, c, dt] = self.handles.expect("init looks up the heat fields");
        let f = particles.fields_mut();
        let n = f.n_fluid;
        let (m, rho) = (&*f.m, &*f.rho);
        let (rate, [temp, cond, cap]) = f.extra.scalar_mut_and_scalars(dt, [t, k, c]);
        let h = ctx.h();
        let eta2 = V::Real::of(1e-4) * h * h;
        let four = V::Real::of(4.0);
        let nh = ctx.neighborhood(f.x, n);
        nh.accumulate_pairs(0..n, Sources::All, &mut rate[..n], |acc, p| {
            let (a, b) = (p.a, p.b);
            let ksum = cond[a] + cond[b];
            if a != b && ksum > V::Real::zero() {
                let kk = four * m[b] * cond[a] * cond[b] / (rho[a] * rho[b] * ksum);
                *acc += kk * (temp[a] - temp[b]) * p.r_ab.dot(p.grad_w()) / ((p.r * p.r + eta2) * cap[a]);
            }
        });
    }
}
