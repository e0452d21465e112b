use crate::{Access, FieldUse, Plugin, Stage, StepContext};
use sph_core::fields::names::{COLOUR, NORMAL};
use sph_core::{FieldError, Particles, ScalarField, Sources, VectorField};
use sph_kernels::prelude::*;

/// Akinci's cohesion spline without its `32/(π H⁹)` prefactor, as a function of `q = r/H`:
/// `s(q) = 2(1 − q)³q³ − 1/64` for `q ≤ 1/2`, `(1 − q)³q³` for `1/2 < q ≤ 1`, 0 beyond
/// (Akinci, Akinci & Teschner 2013, ACM TOG 32(6) 182, eq. 2). Repulsive below `q ≈ 0.27`,
/// attractive above, largest at `q = 1/2`.
pub fn cohesion_shape(q: f64) -> f64 {
    let c = (1.0 - q).powi(3) * q.powi(3);
    if q <= 0.5 {
        2.0 * c - 1.0 / 64.0
    } else if q <= 1.0 {
        c
    } else {
        0.0
    }
}

/// Akinci's adhesion spline without its `0.007/H³` prefactor: `(−4q² + 6q − 2)^(1/4)` for
/// `1/2 < q ≤ 1`, 0 elsewhere (Akinci et al. 2013, eq. 7). Attractive only, largest at
/// `q = 3/4`.
pub fn adhesion_shape(q: f64) -> f64 {
    if q > 0.5 && q <= 1.0 { (-4.0 * q * q + 6.0 * q - 2.0).max(0.0).powf(0.25) } else { 0.0 }
}

/// `∫₀¹ q^(d+1) f(q) dq` by composite Simpson on 2 × 65536 intervals, split at `q = 1/2` where
/// both splines change form (error < 1e-14 relative for the cohesion polynomial, ~1e-7 for the
/// adhesion spline, whose quarter-power ends have infinite slope).
fn moment(d: usize, f: fn(f64) -> f64) -> f64 {
    let piece = |lo: f64, hi: f64| {
        let n = 1 << 16;
        let step = (hi - lo) / n as f64;
        let g = |q: f64| q.powi(d as i32 + 1) * f(q);
        let mut s = g(lo) + g(hi);
        for i in 1..n {
            s += g(lo + i as f64 * step) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * step / 3.0
    };
    piece(0.0, 0.5) + piece(0.5, 1.0)
}

/// `32/π`: Akinci's cohesion prefactor is `32/(π H⁹)` on a spline of degree 6 in `r`, so the
/// cohesion kernel is `C(r) = (32/π) s(r/H)/H^d` with `d = 3`; the 2D form keeps `32/π` over
/// `H²` (as salva2d does), which gives `C` the units of an inverse volume in both.
const COHESION_PREFACTOR: f64 = 32.0 / std::f64::consts::PI;

/// The mean-field surface tension of Akinci's cohesion `F_ab = −γ m_a m_b C(r_ab) r̂_ab` in a
/// fluid of density `ρ0`: the Kirkwood–Buff integral with a uniform density up to a flat
/// interface (Rowlinson & Widom, *Molecular Theory of Capillarity*, §4.2),
/// `σ = (π/8) n² ∫ r⁴ u'(r) dr` in 3D and `σ = (1/3) n² ∫ r³ u'(r) dr` in 2D, with `n = ρ0/m`
/// and `u' = γ m² C(r)`; so `σ = γ ρ0² K_d (32/π) H² J_d`, `J_d = ∫₀¹ q^(d+1) s(q) dq`.
/// Returns `σ/γ`.
pub fn mean_field_tension_per_gamma(d: usize, rho0: f64, support: f64) -> f64 {
    let k = match d {
        3 => std::f64::consts::PI / 8.0,
        2 => 1.0 / 3.0,
        _ => 0.5, // 1D: σ = (n²/2) ∫ r² u'(r) dr
    };
    k * rho0 * rho0 * COHESION_PREFACTOR * support * support * moment(d, cohesion_shape)
}

/// Surface tension and wall adhesion as pair forces, after Akinci, Akinci & Teschner 2013
/// (ACM TOG 32(6) 182), the model SPlisHSPlasH and salva ship. For particles `a`, `b` of one
/// phase, with `H` the kernel support and `k_ab = 2ρ0/(ρ_a + ρ_b)`:
///
/// `dv_a/dt += −γ Σ_b k_ab [ m_b C(r_ab) r̂_ab + (n_a − n_b) ]`, `n_a = −H Σ_b V_b ∇_a W_ab`,
/// `C(r) = (32/π) s(r/H)/H^d`
///
/// — cohesion (a short-range attraction) plus the curvature term, which pulls a convex surface
/// in (`n_a` is the outward, unnormalised surface normal, zero inside the fluid). Wall
/// neighbours `w` attract with `dv_a/dt += −β Σ_w m_w a(r_aw/H) r̂_aw / H^d` (Akinci's
/// adhesion spline; its prefactor `0.007` is absorbed in β).
///
/// **Calibration.** Akinci's γ is a free parameter; here it follows from the material's σ by
/// the mean-field (Kirkwood–Buff) tension of the cohesion force,
/// [`mean_field_tension_per_gamma`], so a scene gives σ in N/m (N in 2D) for either model
/// and the Laplace cases compare them. With a colour field holding two phases, each phase
/// coheres only with itself and the interfacial tension is the sum of the two (Dupré), so
/// each phase carries `σ/2`. β follows from `adhesion`, the fluid–wall work of adhesion in
/// units of `2σ` (the fluid's own cohesion work): by the same mean-field integral
/// `β = adhesion · γ (32/π) J_d(s)/J_d(a)` for walls of the fluid's density, and Young–Dupré
/// predicts a contact angle `cos θ = 2·adhesion − 1` — 0 does not wet (θ = 180°), 1/2 gives
/// θ = 90°, 1 wets completely.
///
/// Writes `normal` (kept for output). Reads `colour` if the store has it.
#[derive(Clone, Debug)]
pub struct AkinciSurfaceTension {
    /// The surface-tension coefficient σ of the interface.
    pub sigma: f64,
    /// The fluid–wall work of adhesion in units of `2σ` (0: no adhesion).
    pub adhesion: f64,
    normal: Option<VectorField>,
    colour: Option<ScalarField>,
    two_phase: bool,
    /// `(H, γ, β)` for the support they were computed for.
    coefficients: Option<(f64, f64, f64)>,
}

impl AkinciSurfaceTension {
    /// The model with surface tension `sigma` and wall adhesion `adhesion` (in units of 2σ).
    pub fn new(sigma: f64, adhesion: f64) -> Self {
        Self { sigma, adhesion, normal: None, colour: None, two_phase: false, coefficients: None }
    }

    /// `(γ, β)` for support radius `support`, density `rho0`, dimension `d`.
    fn coefficients(&mut self, d: usize, rho0: f64, support: f64) -> (f64, f64) {
        match self.coefficients {
            Some((s, g, b)) if s == support => (g, b),
            _ => {
                let share = if self.two_phase { 0.5 } else { 1.0 };
                let gamma = share * self.sigma / mean_field_tension_per_gamma(d, rho0, support);
                let beta =
                    self.adhesion * gamma * COHESION_PREFACTOR * moment(d, cohesion_shape) / moment(d, adhesion_shape);
                self.coefficients = Some((support, gamma, beta));
                (gamma, beta)
            }
        }
    }
}

impl<V: SphVector, K: Kernel> Plugin<V, K> for AkinciSurfaceTension {
    fn name(&self) -> &'static str {
        "surface_tension_akinci"
    }
    /// Normals, then the cohesion and curvature forces that read them.
    fn sweeps(&self) -> usize {
        2
    }
    fn stage(&self) -> Stage {
        Stage::Forces
    }
    fn fields(&self) -> Vec<FieldUse> {
        vec![FieldUse { name: NORMAL, scalar: false, access: Access::Write }]
    }
    fn init(&mut self, particles: &mut Particles<V>) -> Result<(), FieldError> {
        self.normal = Some(particles.vector_handle(NORMAL)?);
        self.colour = particles.scalar_handle(COLOUR).ok();
        self.two_phase = self.colour.is_some_and(|c| {
            let colour = &particles.scalar(c)[..particles.n_fluid()];
            colour.iter().any(|&x| (x - colour[0]).abs().as_f64() > 0.5)
        });
        self.coefficients = None;
        Ok(())
    }
    fn run(&mut self, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        let nh_ = self.normal.expect("init looks up the normal field");
        let support = ctx.kernel.support_radius();
        let (gamma, beta) = self.coefficients(V::DIM, ctx.material.rho0, support.as_f64());
        let f = particles.fields_mut();
        let n = f.n_fluid;
        let (m, rho) = (&*f.m, &*f.rho);
        let nh = ctx.neighborhood(f.x, n);
        // one phase without a colour field; with one, pairs of one colour
        let (normal, colour) = match self.colour {
            Some(c) => {
                let (normal, colour) = f.extra.vector_mut_and_scalar(nh_, c);
                (normal, Some(colour))
            }
            None => (f.extra.vector_mut(nh_), None),
        };
        let half = V::Real::of(0.5);
        let same = |a: usize, b: usize| colour.is_none_or(|c| (c[a] - c[b]).abs() < half);
        nh.for_each_pair(
            0..n,
            Sources::Fluid,
            &mut normal[..n],
            |_| V::ZERO,
            |acc, p| {
                if same(p.a, p.b) {
                    *acc -= p.grad_w() * (m[p.b] / rho[p.b] * support);
                }
            },
        );
        let normal = &*normal;
        let (gamma, beta) = (V::Real::of(gamma), V::Real::of(beta));
        let two_rho0 = V::Real::of(2.0 * ctx.material.rho0);
        let inv_support = V::Real::one() / support;
        let inv_volume = V::Real::of(1.0 / support.as_f64().powi(V::DIM as i32));
        let c0 = V::Real::of(COHESION_PREFACTOR) * inv_volume;
        let r_min = V::Real::of(1e-12) * support;
        nh.accumulate_pairs(0..n, Sources::Fluid, &mut f.a[..n], |acc, p| {
            let (a, b) = (p.a, p.b);
            if a != b && same(a, b) && p.r > r_min {
                let s = c0 * V::Real::of(cohesion_shape((p.r * inv_support).as_f64()));
                let k_ab = two_rho0 / (rho[a] + rho[b]);
                *acc -= (p.r_ab * (m[b] * s / p.r) + (normal[a] - normal[b])) * (gamma * k_ab);
            }
        });
        if beta != V::Real::zero() {
            nh.accumulate_pairs(0..n, Sources::Boundary, &mut f.a[..n], |acc, p| {
                if p.r > r_min {
                    let s = inv_volume * V::Real::of(adhesion_shape((p.r * inv_support).as_f64()));
                    *acc -= p.r_ab * (beta * m[p.b] * s / p.r);
                }
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The splines as Akinci et al. draw them: the cohesion spline is repulsive at contact,
    /// crosses zero near q ≈ 0.27 and peaks at q = 1/2 with (1/2)⁶ = 1/64; the adhesion
    /// spline is zero up to q = 1/2 and peaks at q = 3/4.
    #[test]
    fn the_splines_have_akincis_shape() {
        assert_eq!(cohesion_shape(0.0), -1.0 / 64.0);
        assert!((cohesion_shape(0.5) - 1.0 / 64.0).abs() < 1e-15);
        assert!(cohesion_shape(0.26) < 0.0 && cohesion_shape(0.28) > 0.0);
        assert_eq!(cohesion_shape(1.0), 0.0);
        assert_eq!(adhesion_shape(0.5), 0.0);
        assert!(adhesion_shape(0.75) > adhesion_shape(0.7) && adhesion_shape(0.75) > adhesion_shape(0.8));
        assert!((adhesion_shape(0.75) - 0.25f64.powf(0.25)).abs() < 1e-15);
    }

    /// The Simpson moment of the cohesion spline against its closed form: `∫ q^k (1 − q)³ q³ dq`
    /// expanded binomially, on each piece.
    #[test]
    fn the_moments_match_their_closed_forms() {
        // ∫ q^k (1−q)^3 q^3 dq = Σ_j C(3,j)(−1)^j ∫ q^(k+3+j) dq
        let poly = |k: i32, lo: f64, hi: f64| -> f64 {
            let c = [1.0, -3.0, 3.0, -1.0];
            (0..4)
                .map(|j| c[j] * (hi.powi(k + 4 + j as i32) - lo.powi(k + 4 + j as i32)) / (k + 4 + j as i32) as f64)
                .sum()
        };
        for d in [2usize, 3] {
            let k = d as i32 + 1;
            let exact = 2.0 * poly(k, 0.0, 0.5) - 0.5f64.powi(k + 1) / (64.0 * (k + 1) as f64) + poly(k, 0.5, 1.0);
            let got = moment(d, cohesion_shape);
            assert!((got - exact).abs() < 1e-13 * exact.abs().max(1e-6), "d = {d}: {got} vs {exact}");
        }
    }

    /// The calibration on the particles themselves: the tension of a flat cut through a 2D
    /// square lattice, `σ = −E/2` with `E` the pair energy per unit length between the two
    /// half-lattices (`u(r) = −∫_r^H γ m² C dr`), against the σ the continuum calibration
    /// promises. The lattice sum falls short by the discreteness of the first few neighbour
    /// shells: measured 6.5% at H = 3 dx (WendlandC2, h/dx 1.5), 4.0% at 4 dx, 1.8% at 6 dx.
    #[test]
    fn the_calibration_holds_on_a_lattice() {
        let (rho0, sigma) = (1000.0, 1.0);
        for (h_over_dx, tol) in [(3.0, 0.08), (4.0, 0.05), (6.0, 0.025)] {
            let dx = 0.01;
            let support = h_over_dx * dx;
            let gamma = sigma / mean_field_tension_per_gamma(2, rho0, support);
            let m = rho0 * dx * dx;
            let c = |r: f64| COHESION_PREFACTOR * cohesion_shape(r / support) / (support * support);
            let u = |r: f64| {
                let n = 4000;
                let step = (support - r) / n as f64;
                -(0..n).map(|i| c(r + (i as f64 + 0.5) * step)).sum::<f64>() * step * gamma * m * m
            };
            let reach = h_over_dx as i64 + 2;
            let mut e = 0.0;
            for ja in -reach..0 {
                for jb in 0..reach {
                    for ib in -reach..=reach {
                        let r = ((ib as f64 * dx).powi(2) + ((jb - ja) as f64 * dx).powi(2)).sqrt();
                        if r < support {
                            e += u(r);
                        }
                    }
                }
            }
            let lattice_sigma = -e / dx / 2.0; // one column of targets per dx of interface
            let err = lattice_sigma / sigma - 1.0;
            println!("H = {h_over_dx} dx: lattice σ = {lattice_sigma:.4} ({:+.2}%)", 100.0 * err);
            assert!(err.abs() < tol, "H = {h_over_dx} dx: lattice σ {lattice_sigma} vs {sigma}");
        }
    }
}
