//! The fused continuity-and-force sweep of [`super::ContinuityWithForces`] evaluated many
//! pairs at a time in SIMD lanes, for force terms with a lane form
//! ([`AccelerationTerm::lane_term`]), and the diffusion variants' lane forms.

use super::simd_gather::{self, KeptLanes};
use super::{ContinuitySweep, HydrostaticDensity, diffusion_weight};
use crate::fused::{AccelerationTerm, PairFields, PairGeometry, SweepFields};
use multiversion::multiversion;
use rayon::prelude::*;
use sph_core::{NeighborList, inv_r2_eta2};
use sph_kernels::SmoothingKernel;
use sph_kernels::prelude::*;

/// The lane form of a diffusion variant's share `ψ(ρ_b − ρ_a, r_ab, w)` for
/// [`lane_shares`]: `(ψ, true)`, or `(unspecified, false)` where the value is not final
/// (then the sweep takes the variant's scalar share). A `Copy` value handed to the lane loop
/// by value, not a closure over references: the compiler vectorised the loop only so.
pub(super) trait DiffusionLanes<V: SphVector>: Copy + Sync {
    /// Whether the variant has a lane form (else the fused sweep keeps the scalar body).
    const HAS_LANE_FORM: bool = true;
    /// The share and whether it is final.
    fn share(self, d_rho: V::Real, r_ab: V, w: V::Real) -> (V::Real, bool);
}

/// No lane form: no diffusion (the lanes then evaluate none), or Antuono's, which reads the
/// neighbour's density gradient (the fused sweep then keeps its scalar body).
#[derive(Clone, Copy)]
pub(super) struct NoLaneForm;

impl<V: SphVector> DiffusionLanes<V> for NoLaneForm {
    const HAS_LANE_FORM: bool = false;
    #[inline(always)]
    fn share(self, _: V::Real, _: V, _: V::Real) -> (V::Real, bool) {
        (V::Real::zero(), false)
    }
}

/// Molteni & Colagrossi's share, `(ρ_b − ρ_a) w`.
#[derive(Clone, Copy)]
pub(super) struct MolteniColagrossiLanes;

impl<V: SphVector> DiffusionLanes<V> for MolteniColagrossiLanes {
    #[inline(always)]
    fn share(self, d_rho: V::Real, _: V, w: V::Real) -> (V::Real, bool) {
        (d_rho * w, true)
    }
}

/// Fourtakas' share, `(ρ_b − ρ_a − ρ^H_ba) w`, final where the hydrostatic difference comes
/// from its series ([`HydrostaticDensity::difference_by_series`]).
#[derive(Clone, Copy)]
pub(super) struct FourtakasLanes<V: SphVector> {
    pub(super) hydrostatic: HydrostaticDensity<V::Real>,
    /// Gravity.
    pub(super) g: V,
}

impl<V: SphVector> DiffusionLanes<V> for FourtakasLanes<V> {
    #[inline(always)]
    fn share(self, d_rho: V::Real, r_ab: V, w: V::Real) -> (V::Real, bool) {
        let (rho_h, exact) = self.hydrostatic.difference_by_series(self.g.dot(-r_ab));
        ((d_rho - rho_h) * w, exact)
    }
}

/// One particle's fields as the lanes read them, in one record (64 bytes in f32, one cache
/// line), from index `AT_X` its position, from `AT_SCALARS` `m`, `ρ`, `p/ρ²` and the
/// diffusion's volume `V_b = m/ρ` (0 for a wall, or without diffusion) side by side, from
/// `AT_V` its `v` and from `AT_V_VISC` the velocity it presents to viscosity
/// ([`PairFields::gather`]), each vector given three components (those beyond the
/// dimension 0). Written once per sweep for every particle ([`fill_records`]), so that the
/// gather of a neighbour loads one record instead of six field arrays and copies each group
/// of four with one wide store.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct LaneRecord<R>(pub(crate) [R; 16]);

/// Where a [`LaneRecord`] holds the position, the four scalars, `v` and the viscous velocity.
pub(crate) const AT_X: usize = 0;
const AT_SCALARS: usize = 3;
const AT_V: usize = 7;
const AT_V_VISC: usize = 10;

/// Writes every particle's [`LaneRecord`] for a sweep over positions `x` with the fields `s`
/// and the continuity sweep `c` (whose volumes the diffusion reads, `DIFFUSE`): in blocks in
/// parallel, each block's fluid and wall particles in a loop of their own (a fluid particle
/// presents `v` to viscosity, a wall `s.wall_v`), over slices cut to the block, so that the
/// loops have no branch on the particle's kind and no bounds check on the fields (only the
/// volume, which the fluid alone has, is read with a checked `get`). The choices are
/// [`PairFields::gather`]'s, made once a block instead of once a particle.
pub(super) fn fill_records<V: SphVector, const DIFFUSE: bool>(
    records: &mut Vec<LaneRecord<V::Real>>,
    x: &[V],
    s: &SweepFields<'_, V>,
    c: &ContinuitySweep<'_, V>,
) {
    const BLOCK: usize = 4096;
    let zero = V::Real::zero();
    let n = x.len();
    records.resize(n, LaneRecord([zero; 16]));
    let n_fluid = s.n_fluid.min(n);
    let volumes = if DIFFUSE { &c.volume[..c.n.min(n)] } else { &[][..] };
    records.par_chunks_mut(BLOCK).enumerate().with_max_len(crate::simulation::PIECE / BLOCK).for_each(|(k, block)| {
        let lo = k * BLOCK;
        let hi = lo + block.len();
        let mid = n_fluid.clamp(lo, hi);
        let (fluid, walls) = block.split_at_mut(mid - lo);
        write_records::<V>(fluid, s, lo..mid, volumes, x, s.v);
        write_records::<V>(walls, s, mid..hi, volumes, x, s.wall_v);
    });
}

/// [`fill_records`] for the particles `range` (their records `out`), which present
/// `v_visc[i]` to viscosity; `V_b` is `volumes[i]` where `volumes` holds `i`, else 0.
#[inline(always)]
fn write_records<V: SphVector>(
    out: &mut [LaneRecord<V::Real>],
    s: &SweepFields<'_, V>,
    range: std::ops::Range<usize>,
    volumes: &[V::Real],
    x: &[V],
    v_visc: &[V],
) {
    let zero = V::Real::zero();
    let (lo, hi) = (range.start, range.end);
    let (x, m, rho, v, v_visc) = (&x[lo..hi], &s.m[lo..hi], &s.rho[lo..hi], &s.v[lo..hi], &v_visc[lo..hi]);
    // `p/ρ²` is empty unless a term reads it; the volumes end with the fluid
    let p_over_rho2 = s.p_over_rho2.get(lo..hi);
    let volume = &volumes[lo.min(volumes.len())..hi.min(volumes.len())];
    for (l, rec) in out.iter_mut().enumerate() {
        let mut r = [zero; 16];
        for k in 0..V::DIM {
            (r[AT_X + k], r[AT_V + k], r[AT_V_VISC + k]) =
                (x[l].component(k), v[l].component(k), v_visc[l].component(k));
        }
        let por = p_over_rho2.map_or(zero, |p| p[l]);
        let vol = volume.get(l).copied().unwrap_or(zero);
        r[AT_SCALARS..AT_SCALARS + 4].copy_from_slice(&[m[l], rho[l], por, vol]);
        *rec = LaneRecord(r);
    }
}

/// The fused continuity-and-force body of [`super::ContinuityWithForces`] evaluated many pairs at
/// a time, for a force term with a lane form ([`AccelerationTerm::lane_term`]):
/// each batch of a target's list is gathered into arrays by lane (one loop with the indexed
/// loads, each a neighbour's [`LaneRecord`]; over a stored list's candidates the same loop
/// tests the distances and keeps the neighbours within the radius, or in 3D `f32` on an
/// AVX-512 CPU [`simd_gather::Avx512Gather::within`] tests them sixteen at a time and a second loop
/// copies the kept lanes' fields), evaluated in a loop
/// without branches or indexed loads (which the compiler vectorises: the kernel gradient,
/// `1/(r² + η²)`, the force term, the continuity term and the diffusion's share of all lanes
/// at once), and added to the target's accumulators lane by lane in list order. Each lane
/// does the scalar body's arithmetic in its order, and the sums are taken in the same order,
/// so the result is the scalar sweep's bit for bit (checked by the `fused_continuity` tests
/// against the separate sweeps).
pub(super) struct LaneSweep<'s, V: SphVector, K: Kernel, P, Q> {
    pub(super) c: &'s ContinuitySweep<'s, V>,
    pub(super) s: &'s SweepFields<'s, V>,
    pub(super) records: &'s [LaneRecord<V::Real>],
    pub(super) kernel: &'s SmoothingKernel<V, K>,
    pub(super) psi: &'s P,
    pub(super) psi_lane: Q,
    /// The SIMD gather where it runs ([`simd_gather::Avx512Gather::detect`], once a sweep).
    pub(super) simd: Option<simd_gather::Avx512Gather>,
}

/// The lanes a [`LaneSweep`] gathers and evaluates at a time.
pub(super) const BATCH: usize = 128;

/// A worker's lane arrays for [`LaneSweep::add`]: a batch of one target's neighbours by lane
/// (what the pair body reads of each) and each lane's shares. A lane's four scalars, its `v`
/// and its viscous velocity are each a group of four side by side (a velocity's three
/// components and one unread), copied from the record with one wide store each; the lane
/// loop reads them with stride 4, which the compiler vectorises with shuffles.
pub(super) struct LaneScratch<R> {
    pub(super) j: [u32; BATCH],
    /// `m`, `ρ`, `p/ρ²`, `V_b`.
    scalars: [[R; 4]; BATCH],
    v: [[R; 4]; BATCH],
    v_visc: [[R; 4]; BATCH],
    pub(super) r: [R; BATCH],
    pub(super) r_ab: [[R; BATCH]; 3],
    force: [[R; BATCH]; 3],
    /// The continuity term's share.
    cont: [R; BATCH],
    /// The lane's whole share of `dρ_a/dt`: `cont` plus the diffusion's share (±0 for a
    /// wall neighbour or `a` itself).
    rho: [R; BATCH],
    /// Whether `rho` is final (else the diffusion's share is the scalar body's).
    exact: [bool; BATCH],
}

impl<R: Real> LaneScratch<R> {
    /// Zeroed, on the heap (≈ 11 kB in f32).
    pub(super) fn boxed() -> Box<Self> {
        let z = [R::zero(); BATCH];
        let z4 = [[R::zero(); 4]; BATCH];
        Box::new(Self {
            j: [0; BATCH],
            scalars: z4,
            v: z4,
            v_visc: z4,
            r: z,
            r_ab: [z; 3],
            force: [z; 3],
            cont: z,
            rho: z,
            exact: [false; BATCH],
        })
    }

    /// Lane `l` holds neighbour `j` (its record `rec`) at `r_ab`, `|r_ab| = r`.
    #[inline(always)]
    fn put<V: SphVector<Real = R>>(&mut self, l: usize, j: u32, rec: &LaneRecord<R>, r_ab: V, r: R) {
        (self.j[l], self.r[l]) = (j, r);
        self.put_fields(l, rec);
        for k in 0..V::DIM {
            self.r_ab[k][l] = r_ab.component(k);
        }
    }

    /// Lane `l` holds the fields of the record `rec` (all but its geometry).
    #[inline(always)]
    fn put_fields(&mut self, l: usize, rec: &LaneRecord<R>) {
        let f = &rec.0;
        self.scalars[l].copy_from_slice(&f[AT_SCALARS..AT_SCALARS + 4]);
        // `v`'s three components and, unread, the viscous velocity's first
        self.v[l].copy_from_slice(&f[AT_V..AT_V + 4]);
        self.v_visc[l].copy_from_slice(&f[AT_V_VISC..AT_V_VISC + 4]);
    }
}

impl<V: SphVector, K: Kernel, P, Q> LaneSweep<'_, V, K, P, Q>
where
    P: Fn(V::Real, usize, usize, V, V, V::Real) -> V::Real,
    Q: DiffusionLanes<V>,
{
    /// Adds the shares of the neighbours `list` of target `a` to `acc_a` (the force term)
    /// and `acc_rho` (the continuity equation with the diffusion over fluid neighbours), in
    /// batches of up to [`BATCH`] neighbours held in `scratch`.
    #[inline(always)]
    pub(super) fn add<const DIFFUSE: bool, T: AccelerationTerm<V, K>>(
        &self,
        term: &T,
        a: usize,
        list: NeighborList<'_, V>,
        acc_a: &mut V,
        acc_rho: &mut V::Real,
        scratch: &mut LaneScratch<V::Real>,
    ) {
        let fa = PairFields::gather(self.s, a);
        let records = self.records;
        match list {
            NeighborList::Within(list) => {
                for batch in list.chunks(BATCH) {
                    // 1. the gather (the indexed loads)
                    for (l, nb) in batch.iter().enumerate() {
                        scratch.put(l, nb.j, &records[nb.j as usize], nb.r_ab, nb.r);
                    }
                    self.evaluate::<DIFFUSE, T>(term, a, &fa, batch.len(), acc_a, acc_rho, scratch);
                }
            }
            NeighborList::Candidates { x_a, ids, r2 } if let Some(simd) = self.simd => {
                for batch in ids.chunks(BATCH) {
                    // 1. the distances of sixteen candidates at a time, the kept ones' ids and
                    // geometry packed to the front of the lanes, then their fields
                    let kept = KeptLanes { j: &mut scratch.j, r: &mut scratch.r, r_ab: &mut scratch.r_ab };
                    let n = simd.within(x_a, batch, records, r2, kept);
                    for l in 0..n {
                        scratch.put_fields(l, &records[scratch.j[l] as usize]);
                    }
                    self.evaluate::<DIFFUSE, T>(term, a, &fa, n, acc_a, acc_rho, scratch);
                }
            }
            NeighborList::Candidates { x_a, ids, r2 } => {
                for batch in ids.chunks(BATCH) {
                    // 1. the gather, keeping the candidates within the radius (each lane is
                    // written, and the next one overwrites it unless it is kept: no branch)
                    let mut n = 0;
                    for &j in batch {
                        let rec = &records[j as usize];
                        let r_ab = x_a - V::from_fn(|k| rec.0[AT_X + k]);
                        let r2_ab = r_ab.length_squared();
                        scratch.put(n, j, rec, r_ab, r2_ab.sqrt());
                        n += usize::from(r2_ab < r2);
                    }
                    self.evaluate::<DIFFUSE, T>(term, a, &fa, n, acc_a, acc_rho, scratch);
                }
            }
        }
    }

    /// Steps 2 and 3 of [`LaneSweep::add`] for the first `n` lanes of `scratch`: every
    /// lane's shares, then their sums in list order.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn evaluate<const DIFFUSE: bool, T: AccelerationTerm<V, K>>(
        &self,
        term: &T,
        a: usize,
        fa: &PairFields<V>,
        n: usize,
        acc_a: &mut V,
        acc_rho: &mut V::Real,
        scratch: &mut LaneScratch<V::Real>,
    ) {
        let Self { c, s, kernel, psi, psi_lane, .. } = *self;
        let h = kernel.h();
        let LaneScratch { j, scalars, v, v_visc, r, r_ab, force, cont, rho, exact } = scratch;
        // 2. every lane's shares: no branch, no indexed load (vectorised)
        let [f0, f1, f2] = force;
        lane_shares::<V, K, T, Q, DIFFUSE>(
            kernel,
            term,
            s,
            psi_lane,
            c.coef,
            fa,
            LaneInputs { scalars: &scalars[..n], v: &v[..n], v_visc: &v_visc[..n], r: &r[..n], r_ab },
            [&mut f0[..n], &mut f1[..n], &mut f2[..n]],
            &mut cont[..n],
            &mut rho[..n],
            &mut exact[..n],
        );
        // 3. the sums, in list order, one add a lane to each sum
        let all_exact = !DIFFUSE || exact[..n].iter().fold(true, |all, &e| all & e);
        if all_exact {
            for l in 0..n {
                *acc_a += V::from_fn(|k| force[k][l]);
                *acc_rho += rho[l];
            }
            return;
        }
        for l in 0..n {
            *acc_a += V::from_fn(|k| force[k][l]);
            let b = j[l] as usize;
            *acc_rho += if exact[l] {
                rho[l]
            } else if b >= c.n || b == a {
                cont[l]
            } else {
                // the lane form's diffusion share is not final here: the scalar body's
                let rv = V::from_fn(|k| r_ab[k][l]);
                let grad_w = kernel.grad_w(rv, r[l]);
                let w = diffusion_weight(rv, grad_w, inv_r2_eta2(r[l] * r[l], h), c.volume[b]);
                cont[l] + c.coef * psi(c.rho[b] - c.rho[a], a, b, rv, grad_w, w)
            };
        }
    }
}

/// The lanes' inputs of [`lane_shares`]: the batch's fields by lane (each slice of the
/// batch's length; the by-axis arrays of [`LaneScratch`]'s length).
pub(super) struct LaneInputs<'a, R> {
    /// `m`, `ρ`, `p/ρ²`, `V_b`.
    scalars: &'a [[R; 4]],
    v: &'a [[R; 4]],
    v_visc: &'a [[R; 4]],
    r: &'a [R],
    r_ab: &'a [[R; BATCH]; 3],
}

/// Step 2 of [`LaneSweep::add`]: each lane's force (by axis), its continuity share, its
/// whole share of `dρ_a/dt` (the continuity share plus the diffusion's), and whether the
/// diffusion's is final. A function of its own, so that each output
/// is a `&mut` argument of its own, which the compiler knows no other pointer reaches: the
/// loop then vectorises without checks that the outputs overlap the inputs.
///
/// Compiled three times ([`multiversion`]): for the baseline x86-64 (SSE, four f32 lanes an
/// instruction), for AVX2 (eight) and for AVX-512 (sixteen, and 32 vector registers where
/// AVX2 has 16, so fewer of the loop's values spill to the stack), the one to call chosen by
/// the CPU at run time. All do the same IEEE-754 operations, each correctly rounded in any
/// instruction set (Rust never contracts `a·b + c` into a fused multiply-add, though the
/// AVX-512 target has FMA), so the results are the same bits on every CPU.
#[multiversion(targets("x86_64+avx2+avx512f+avx512vl", "x86_64+avx2"))]
#[allow(clippy::too_many_arguments)]
fn lane_shares<V, K, T, Q, const DIFFUSE: bool>(
    kernel: &SmoothingKernel<V, K>,
    term: &T,
    s: &SweepFields<'_, V>,
    psi_lane: Q,
    coef: V::Real,
    fa: &PairFields<V>,
    inputs: LaneInputs<'_, V::Real>,
    force: [&mut [V::Real]; 3],
    cont: &mut [V::Real],
    rho_share: &mut [V::Real],
    exact: &mut [bool],
) where
    V: SphVector,
    K: Kernel,
    T: AccelerationTerm<V, K>,
    Q: DiffusionLanes<V>,
{
    let LaneInputs { scalars, v, v_visc, r, r_ab } = inputs;
    let n = scalars.len();
    let h = kernel.h();
    let (v, v_visc, r) = (&v[..n], &v_visc[..n], &r[..n]);
    let (cont, rho_share, exact) = (&mut cont[..n], &mut rho_share[..n], &mut exact[..n]);
    let r_ab: [&[V::Real]; 3] = std::array::from_fn(|k| &r_ab[k][..n]);
    let [f0, f1, f2] = force;
    let mut force: [&mut [V::Real]; 3] = [&mut f0[..n], &mut f1[..n], &mut f2[..n]];
    for l in 0..n {
        let [m, rho, p_over_rho2, volume] = scalars[l];
        let fb = PairFields { m, rho, p_over_rho2, v: V::from_fn(|k| v[l][k]), v_visc: V::from_fn(|k| v_visc[l][k]) };
        let rv = V::from_fn(|k| r_ab[k][l]);
        let grad_w = kernel.grad_w(rv, r[l]);
        let g = PairGeometry { r_ab: rv, r: r[l], grad_w, inv_r2_eta2: inv_r2_eta2(r[l] * r[l], h) };
        let f = term.lane_term(s, fa, &fb, &g);
        for (k, force) in force.iter_mut().enumerate().take(V::DIM) {
            force[l] = f.component(k);
        }
        let c = fb.m * (fa.v - fb.v).dot(grad_w);
        cont[l] = c;
        rho_share[l] = c;
        if DIFFUSE {
            let w = diffusion_weight(rv, grad_w, g.inv_r2_eta2, volume);
            let (d, ok) = psi_lane.share(fb.rho - fa.rho, rv, w);
            // the scalar body's `cont + coef ψ` for a fluid neighbour; for a wall (whose
            // record's volume is 0) and for `a` itself (`r_ab = 0`) `w` and the diffusion's
            // share are ±0, and `cont ± 0` adds to the sum what `cont` adds (a sum that
            // starts at +0 is never −0)
            rho_share[l] = c + coef * d;
            exact[l] = ok;
        }
    }
}
