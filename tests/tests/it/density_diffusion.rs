//! The δ-SPH density diffusion terms of the continuity plugin (Molteni & Colagrossi 2009,
//! Antuono et al. 2010, Fourtakas et al. 2019), evaluated on their own (fluid at rest, so the
//! continuity term vanishes and `dρ/dt` is the diffusion `D_a`):
//! - conservation: every variant is a sum of pairwise-antisymmetric terms, so
//!   `Σ_a V_a D_a = 0` (total mass `Σ V ρ` unchanged by diffusion) to round-off on a jittered
//!   set with random densities;
//! - consistency: on a linear density field with free surfaces all round, Molteni–Colagrossi
//!   diffuses at the surface (its `ψ` has a first-order part there), Antuono's renormalised
//!   correction removes that part (to the `η² = 0.01 h²` regularisation of `1/r²`), and
//!   Fourtakas' removes the hydrostatic profile exactly when the field is that profile.

use glam::DVec2;
use sph_core::Particles;
use sph_core::fields::names::DRHO_DT;
use sph_kernels::{SmoothingKernel, WendlandC2};
use sph_neighbors::NeighborKind;
use sph_physics::plugins::{ContinuityDensity, DensityDiffusion};
use sph_physics::{EosKind, Material, Pipeline, Stage, StepContext};
use sph_tests::lattice_2d;

const DX: f64 = 0.02;
const RHO0: f64 = 1000.0;
const C0: f64 = 20.0;
const G: f64 = 9.81;

fn material() -> Material {
    Material { rho0: RHO0, c0: C0, gamma: 7.0, background_pressure: 0.0, eos: EosKind::Linear, nu: 0.0 }
}

/// `D_a` for every fluid particle of `p` (at rest) with the given diffusion.
fn diffusion(p: &mut Particles<DVec2>, diffusion: DensityDiffusion) -> Vec<f64> {
    let kernel = SmoothingKernel::new(WendlandC2, 1.5 * DX);
    let mut search = NeighborKind::Grid.build::<DVec2>(kernel.support_radius(), None).unwrap();
    search.update(p.x(), p.ids()).unwrap();
    let mut pipe: Pipeline<DVec2, WendlandC2> = Pipeline::new();
    pipe.push(Box::new(ContinuityDensity::new(diffusion)));
    pipe.init(p).unwrap();
    let mat = material();
    let ctx = StepContext {
        search: search.as_ref(),
        kernel,
        material: &mat,
        gravity: DVec2::new(0.0, -G),
        time: 0.0,
        dt: 0.0,
        pair_gradients: None,
        step: 0,
        owned: None,
        halo: None,
    };
    pipe.run_stage(Stage::Density, &ctx, p);
    let h = p.scalar_handle(DRHO_DT).unwrap();
    p.extra().scalar(h)[..p.n_fluid()].to_vec()
}

const VARIANTS: [DensityDiffusion; 3] = [
    DensityDiffusion::MolteniColagrossi { delta: 0.1 },
    DensityDiffusion::Antuono { delta: 0.1 },
    DensityDiffusion::Fourtakas { delta: 0.1 },
];

#[test]
fn every_diffusion_variant_conserves_mass() {
    for variant in VARIANTS {
        let mut p = lattice_2d(24, 24, DX, RHO0, 0.2);
        let mut s = 0x2545_f491_4f6c_dd1du64;
        for rho in p.fields_mut().rho.iter_mut() {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            *rho = RHO0 * (1.0 + 0.01 * ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5));
        }
        let d = diffusion(&mut p, variant);
        let vol: Vec<f64> = p.m().iter().zip(p.rho()).map(|(m, r)| m / r).collect();
        let total: f64 = d.iter().zip(&vol).map(|(d, v)| d * v).sum();
        let scale: f64 = d.iter().zip(&vol).map(|(d, v)| (d * v).abs()).sum();
        assert!(scale > 0.0, "{variant:?}: no diffusion of a noisy field");
        assert!(total.abs() <= 1e-12 * scale, "{variant:?}: Σ V D = {total:e} (scale {scale:e})");
    }
}

#[test]
fn antuono_and_fourtakas_do_not_diffuse_a_hydrostatic_profile() {
    // ρ(y) for the linear equation of state under gravity: ρ = ρ0 (1 + g (H − y)/c0²)
    let build = || {
        let mut p = lattice_2d(30, 30, DX, RHO0, 0.15);
        let top = 30.0 * DX;
        let f = p.fields_mut();
        for (rho, x) in f.rho.iter_mut().zip(f.x.iter()) {
            *rho = RHO0 * (1.0 + G * (top - x.y) / (C0 * C0));
        }
        p
    };
    let worst = |d: &[f64]| d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mc = worst(&diffusion(&mut build(), VARIANTS[0]));
    let antuono = worst(&diffusion(&mut build(), VARIANTS[1]));
    let fourtakas = worst(&diffusion(&mut build(), VARIANTS[2]));
    println!("max |D|: Molteni–Colagrossi {mc:.3e}, Antuono {antuono:.3e}, Fourtakas {fourtakas:.3e}");
    // the surface particles of Molteni–Colagrossi see a density step of ρ0 g h / c0² per h
    assert!(mc > 1e-3, "Molteni–Colagrossi diffuses the hydrostatic profile at the surface ({mc:e})");
    assert!(antuono <= 0.03 * mc, "Antuono removes the first-order part ({antuono:e} vs {mc:e})");
    assert!(fourtakas <= 1e-9 * mc, "Fourtakas removes the hydrostatic part exactly ({fourtakas:e})");
}
