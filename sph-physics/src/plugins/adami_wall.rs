use crate::plugins::simd_gather::Avx512Gather;
use crate::simulation::InPieces;
use crate::{Access, FieldUse, Plugin, Stage, StepContext};
use rayon::prelude::*;
use sph_core::{FieldError, Particles, Sources, VectorField};
use sph_kernels::prelude::*;

mod lanes;
pub(crate) use lanes::{AT_X as FLUID_AT_X, FluidRecord};
use lanes::{WallScratch, WallSums, fill_fluid_records, wall_sums};

/// The name of the wall particles' no-slip velocity field written by [`AdamiWall`].
pub const WALL_VELOCITY: &str = "wall_velocity";

/// The generalised wall boundary condition of Adami, Hu & Adams 2012 (J. Comput. Phys. 231,
/// 7057, eqs. 22–28): each wall particle `w` takes the pressure extrapolated from its fluid
/// neighbours `f`, corrected for the hydrostatic and acceleration head,
///
/// `p_w = (Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f r_wf W_wf) / Σ_f W_wf`,
///
/// its density from the inverse equation of state, `ρ_w = ρ(p_w)`, and for viscosity the
/// no-slip velocity `v_w* = 2 v_w − Σ_f v_f W_wf / Σ_f W_wf`, where `v_w` is the wall's
/// prescribed velocity (a sliding plate or lid) and `a_w` its acceleration (0 here). A wall
/// particle without fluid neighbours gets the background pressure `p_b`.
///
/// Walls push but never pull: `p_w` is clamped from below at `p_b` (so `ρ_w ≥ ρ0`). Without
/// the clamp, the slightly tensile pressure of a free-surface film beside a wall (Tait gives
/// `p < 0` for `ρ < ρ0`) is extrapolated into the wall, which then attracts the film into
/// itself; DualSPHysics clamps its boundary density at `ρ0` for the same reason ("avoid fluid
/// particles being absorbed by boundary ones", `JSphCpu::ComputeVelrhopBound`).
///
/// The sums read the fluid's `x`, `p`, `ρ` and `v` from one record per fluid particle,
/// written each step, and take a stored list's candidates many at a time (the distance test
/// in AVX-512 where it runs, `W` in SIMD lanes), adding the pairs in id order as a pair by
/// pair sum would (`adami_wall/lanes.rs`).
#[derive(Clone, Debug)]
pub struct AdamiWall<V: SphVector> {
    wall_v: Option<VectorField>,
    /// `(Σ W, Σ p W, Σ ρ r_wf W, Σ v W)` per wall particle, kept between steps so that a step
    /// allocates nothing.
    sums: Vec<WallSums<V>>,
    /// The fluid's records, likewise kept.
    records: Vec<FluidRecord<V::Real>>,
}

impl<V: SphVector> AdamiWall<V> {
    /// The wall condition.
    pub fn new() -> Self {
        Self { wall_v: None, sums: Vec::new(), records: Vec::new() }
    }
}

impl<V: SphVector> Default for AdamiWall<V> {
    fn default() -> Self {
        Self::new()
    }
}

impl<V: SphVector, K: Kernel> Plugin<V, K> for AdamiWall<V> {
    fn name(&self) -> &'static str {
        "adami_wall"
    }
    fn stage(&self) -> Stage {
        Stage::Boundary
    }
    fn fields(&self) -> Vec<FieldUse> {
        vec![FieldUse { name: WALL_VELOCITY, scalar: false, access: Access::Write }]
    }
    fn init(&mut self, particles: &mut Particles<V>) -> Result<(), FieldError> {
        self.wall_v = Some(particles.vector_handle(WALL_VELOCITY)?);
        Ok(())
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        let f = particles.fields_mut();
        let n = f.n_fluid;
        let walls = ctx.wall_targets(n, f.x.len());
        let (rho, p, v) = (&*f.rho, &*f.p, &*f.v);
        let g = ctx.gravity;
        // (Σ W, Σ p W, Σ ρ r_wf W, Σ v W) over fluid neighbours
        let zero = (V::Real::zero(), V::Real::zero(), V::ZERO, V::ZERO);
        self.sums.resize(walls.len(), zero);
        if !walls.is_empty() {
            fill_fluid_records(&mut self.records, &f.x[..n], &p[..n], &rho[..n], &v[..n]);
        }
        let nh = ctx.neighborhood(f.x, n);
        let (kernel, records) = (nh.kernel(), &self.records[..]);
        let simd = Avx512Gather::detect::<V>();
        nh.reduce_candidates(walls, Sources::Fluid, &mut self.sums, WallScratch::boxed, |acc, _, list, scratch| {
            *acc = wall_sums(kernel, records, simd, list, scratch);
        });
        let mat = ctx.material;
        let pb = V::Real::of(mat.background_pressure);
        // the density at the background pressure once, not once per wall far from the fluid
        let rho_pb = mat.density(pb);
        let two = V::Real::of(2.0);
        let wall_v = f.extra.vector_mut(self.wall_v.expect("init registers the wall velocity"));
        let end = n + self.sums.len();
        let walls = f.p[n..end].par_iter_mut().zip(&mut f.rho[n..end]).zip(&mut wall_v[n..end]).zip(&v[n..end]);
        walls.zip(&self.sums).in_pieces().for_each(|((((p_w, rho_w), v_visc_w), &v_w), &(sw, spw, srw, svw))| {
            if sw > V::Real::zero() {
                // walls push, never pull
                let pw = ((spw + g.dot(srw)) / sw).max(pb);
                (*p_w, *rho_w, *v_visc_w) = (pw, mat.density(pw), v_w * two - svw / sw);
            } else {
                (*p_w, *rho_w, *v_visc_w) = (pb, rho_pb, v_w);
            }
        });
    }
}
