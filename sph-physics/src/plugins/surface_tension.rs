use crate::{Access, FieldUse, Plugin, Stage, StepContext};
use rayon::prelude::*;
use sph_core::fields::names::{COLOUR, CURVATURE, NORMAL};
use sph_core::{FieldError, Particles, ScalarField, Sources, VectorField};
use sph_kernels::prelude::*;

/// Surface tension as a continuum surface force (Brackbill, Kothe & Zemach 1992) in the SPH
/// form of Morris 2000 (Int. J. Numer. Meth. Fluids 33, 333, §3) for an interface marked by
/// a colour field `c` (1 in one phase, 0 in the other; same equation of state):
///
/// - normal `n_a = Σ_b V_b (c_b − c_a) ∇_a W_ab`, trusted only where `|n_a| > ε/h`
///   (`ε = 0.01`), `N_a ∈ {0, 1}`, `n̂_a = n_a/|n_a|` there and 0 elsewhere;
/// - curvature `κ_a = −∇·n̂ = −Σ_b min(N_a, N_b) V_b (n̂_b − n̂_a)·∇_a W_ab / Σ_b min(N_a, N_b) V_b W_ab`
///   (the kernel-sum normalisation corrects the truncated support near the interface);
/// - force per unit mass `dv_a/dt += σ κ_a n_a / ρ_a` (`|n|` is the surface delta).
///
/// The sweeps run over fluid neighbours; `σ` is the surface-tension coefficient (N/m in 3D,
/// N in 2D). Reads `colour`, writes `normal` and `curvature` (kept for output).
#[derive(Clone, Debug)]
pub struct ContinuumSurfaceForce<V: SphVector> {
    /// The surface-tension coefficient `σ`.
    pub sigma: f64,
    handles: Option<(ScalarField, VectorField, ScalarField)>,
    /// `n̂_a` where the normal is trusted, 0 elsewhere; kept between steps (no allocation
    /// per step) so each pair reads it instead of normalising both normals again.
    unit: Vec<V>,
}

impl<V: SphVector> ContinuumSurfaceForce<V> {
    /// CSF with coefficient `sigma`.
    pub fn new(sigma: f64) -> Self {
        Self { sigma, handles: None, unit: Vec::new() }
    }
}

impl<V: SphVector, K: Kernel> Plugin<V, K> for ContinuumSurfaceForce<V> {
    fn name(&self) -> &'static str {
        "surface_tension_csf"
    }
    /// Colour gradient (normals), then the curvature from the unit normals.
    fn sweeps(&self) -> usize {
        2
    }
    fn stage(&self) -> Stage {
        Stage::Forces
    }
    fn fields(&self) -> Vec<FieldUse> {
        vec![
            FieldUse { name: COLOUR, scalar: true, access: Access::Read },
            FieldUse { name: NORMAL, scalar: false, access: Access::Write },
            FieldUse { name: CURVATURE, scalar: true, access: Access::Write },
        ]
    }
    fn init(&mut self, particles: &mut Particles<V>) -> Result<(), FieldError> {
        self.handles = Some((
            particles.scalar_handle(COLOUR)?,
            particles.vector_handle(NORMAL)?,
            particles.scalar_handle(CURVATURE)?,
        ));
        Ok(())
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        let (c, nh_, kh) = self.handles.expect("init looks up the surface fields");
        let f = particles.fields_mut();
        let n = f.n_fluid;
        let (m, rho) = (&*f.m, &*f.rho);
        let h = ctx.h();
        let threshold = V::Real::of(0.01) / h;
        let nh = ctx.neighborhood(f.x, n);
        {
            let (normal, colour) = f.extra.vector_mut_and_scalar(nh_, c);
            nh.for_each_pair(
                0..n,
                Sources::Fluid,
                &mut normal[..n],
                |_| V::ZERO,
                |acc, p| *acc += p.grad_w() * (m[p.b] / rho[p.b] * (colour[p.b] - colour[p.a])),
            );
        }
        let normal = f.extra.vector(nh_);
        self.unit.clear();
        self.unit.extend(
            normal[..n]
                .iter()
                .map(|&v| if v.length() > threshold { v * (V::Real::one() / v.length()) } else { V::ZERO }),
        );
        let unit = &self.unit;
        nh.reduce_pairs(
            0..n,
            Sources::Fluid,
            &mut f.extra.scalar_mut(kh)[..n],
            |_| (V::Real::zero(), V::Real::zero()),
            |acc, p| {
                // a trusted normal has a nonzero unit vector
                if unit[p.a] != V::ZERO && unit[p.b] != V::ZERO {
                    let v = m[p.b] / rho[p.b];
                    acc.0 += (unit[p.b] - unit[p.a]).dot(p.grad_w()) * v;
                    acc.1 += p.w() * v;
                }
            },
            |(div, norm)| if norm > V::Real::zero() { -div / norm } else { V::Real::zero() },
        );
        let normal = f.extra.vector(nh_);
        let curv = f.extra.scalar(kh);
        let sigma = V::Real::of(self.sigma);
        f.a[..n].par_iter_mut().enumerate().with_min_len(1024).for_each(|(a, acc)| {
            if normal[a].length() > threshold {
                *acc += normal[a] * (sigma * curv[a] / rho[a]);
            }
        });
    }
}
