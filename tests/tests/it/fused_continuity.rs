//! The continuity equation fused into the pressure-and-viscosity sweep
//! (`ContinuityWithForces`) gives the same state, bit for bit, as its own sweep at the density
//! stage: a small dam break (a jittered water column, Adami walls, gravity, Tait), every
//! diffusion variant, 40 predictor-corrector steps.

use glam::DVec2;
use sph_core::{ParticleInit, Particles};
use sph_kernels::{SmoothingKernel, WendlandC2};
use sph_neighbors::{Domain, NeighborKind};
use sph_physics::plugins::{
    AdamiWall, ArtificialViscosity, BodyForce, ContinuityDensity, ContinuityWithForces, DensityDiffusion,
    EquationOfState, PressureForce,
};
use sph_physics::{IntegratorKind, Pipeline, Simulation, SimulationSetup, Sweep, TimeStepControl};
use sph_tests::{lattice_2d, tait_water};

const DX: f64 = 0.02;

/// A 16 × 24 column (jittered 5% of dx) in the corner of a 1.0 × 0.8 m tank of 3 wall layers.
fn particles() -> Particles<DVec2> {
    let mut p = lattice_2d(16, 24, DX, 1000.0, 0.05);
    let (nx, ny, layers) = (50i64, 40i64, 3i64);
    for j in -layers..ny {
        for i in -layers..nx + layers {
            if (0..nx).contains(&i) && j >= 0 {
                continue;
            }
            let x = DVec2::new(i as f64 + 0.5, j as f64 + 0.5) * DX;
            p.add_boundary(ParticleInit { x, v: DVec2::ZERO, m: 1000.0 * DX * DX, rho: 1000.0 });
        }
    }
    p
}

fn simulation(diffusion: DensityDiffusion, fused: bool) -> Simulation<DVec2, WendlandC2> {
    let mut pipeline = Pipeline::new();
    let forces = (PressureForce, ArtificialViscosity::new(0.1, 0.0));
    if !fused {
        pipeline.push(Box::new(ContinuityDensity::new(diffusion)));
    }
    pipeline.push(Box::new(EquationOfState));
    pipeline.push(Box::new(AdamiWall::new()));
    if fused {
        pipeline.push(Box::new(ContinuityWithForces::new(ContinuityDensity::new(diffusion), forces, "fused")));
    } else {
        pipeline.push(Box::new(Sweep::new(forces, "forces")));
    }
    pipeline.push(Box::new(BodyForce));
    let h = 1.3 * DX;
    let domain = Domain::new(DVec2::splat(-0.2), DVec2::new(1.2, 1.0), [false; 3]).unwrap();
    Simulation::new(SimulationSetup {
        particles: particles(),
        search: NeighborKind::Grid.build::<DVec2>(2.0 * h, Some(domain)).unwrap(),
        pipeline,
        kernel: SmoothingKernel::new(WendlandC2, h),
        material: tait_water(1000.0, 20.0),
        gravity: DVec2::new(0.0, -9.81),
        integrator: IntegratorKind::PredictorCorrector,
        time_step: TimeStepControl::default(),
    })
    .unwrap()
}

#[test]
fn the_fused_continuity_sweep_is_bit_identical_to_its_own_sweep() {
    for diffusion in [
        DensityDiffusion::None,
        DensityDiffusion::MolteniColagrossi { delta: 0.1 },
        DensityDiffusion::Fourtakas { delta: 0.1 },
        DensityDiffusion::Antuono { delta: 0.1 },
    ] {
        let (mut apart, mut fused) = (simulation(diffusion, false), simulation(diffusion, true));
        assert!(fused.plugin_names().contains(&"fused") && !apart.plugin_names().contains(&"fused"));
        for _ in 0..40 {
            apart.step().unwrap();
            fused.step().unwrap();
        }
        let (a, b) = (apart.particles(), fused.particles());
        let moved = a.v().iter().map(|v| v.length()).fold(0.0, f64::max);
        assert!(moved > 1e-3, "{diffusion:?}: the column barely moved ({moved:e} m/s): a weak test");
        let bits = |s: &[f64]| s.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let bits2 = |s: &[DVec2]| s.iter().flat_map(|v| [v.x.to_bits(), v.y.to_bits()]).collect::<Vec<_>>();
        assert_eq!(a.ids(), b.ids(), "{diffusion:?}");
        assert_eq!(bits2(a.x()), bits2(b.x()), "{diffusion:?}: positions differ");
        assert_eq!(bits2(a.v()), bits2(b.v()), "{diffusion:?}: velocities differ");
        assert_eq!(bits(a.rho()), bits(b.rho()), "{diffusion:?}: densities differ");
        assert_eq!((apart.time(), apart.steps()), (fused.time(), fused.steps()));
    }
}
