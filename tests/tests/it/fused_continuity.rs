//! The continuity equation fused into the pressure-and-viscosity sweep
//! (`ContinuityWithForces`) gives the same state, bit for bit, as its own sweep at the density
//! stage: a small dam break (a jittered water column, Adami walls, gravity, Tait), every
//! diffusion variant, 40 predictor-corrector steps; and a 3D column in f32 (Fourtakas, 40
//! Verlet steps), the benchmark's precision, where the fused sweep's lanes are vectorised.
//! Both run the fused sweep over the cell grid (the lanes read the neighbours' records) and
//! over the stored list (the lanes test its candidates' distances themselves).

use glam::{DVec2, Vec3};
use sph_core::{ParticleInit, Particles};
use sph_kernels::{SmoothingKernel, SphVector, WendlandC2};
use sph_neighbors::{Domain, NeighborKind};
use sph_physics::plugins::{
    AdamiWall, ArtificialViscosity, BodyForce, ContinuityDensity, ContinuityWithForces, DensityDiffusion,
    EquationOfState, PressureForce,
};
use sph_physics::{IntegratorKind, Pipeline, Simulation, SimulationSetup, Sweep, TimeStepControl};
use sph_tests::{lattice_2d, tait_water, uniform};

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

/// The dam break's plugins: the continuity equation (with `diffusion`) in a sweep of its own
/// before the equation of state and the pressure-and-viscosity sweep (artificial viscosity
/// `alpha`), or (`fused`) in that sweep.
fn pipeline<V: SphVector>(diffusion: DensityDiffusion, alpha: f64, fused: bool) -> Pipeline<V, WendlandC2> {
    let mut pipeline = Pipeline::new();
    let forces = (PressureForce, ArtificialViscosity::new(alpha, 0.0));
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
    pipeline
}

fn simulation(
    diffusion: DensityDiffusion,
    c0: f64,
    fused: bool,
    search: NeighborKind,
) -> Simulation<DVec2, WendlandC2> {
    let pipeline = pipeline(diffusion, 0.1, fused);
    let h = 1.3 * DX;
    let domain = Domain::new(DVec2::splat(-0.2), DVec2::new(1.2, 1.0), [false; 3]).unwrap();
    Simulation::new(SimulationSetup {
        particles: particles(),
        search: search.build::<DVec2>(2.0 * h, Some(domain)).unwrap(),
        pipeline,
        kernel: SmoothingKernel::new(WendlandC2, h),
        material: tait_water(1000.0, c0),
        gravity: DVec2::new(0.0, -9.81),
        integrator: IntegratorKind::PredictorCorrector,
        time_step: TimeStepControl::default(),
    })
    .unwrap()
}

#[test]
fn the_fused_continuity_sweep_is_bit_identical_to_its_own_sweep() {
    // c0 = 20 m/s keeps Fourtakas' x = ρ0 g·r_ba/B below 0.01 within the support (≤ 0.009),
    // where the fused sweep's lanes take the hydrostatic difference from its series; at
    // c0 = 12 m/s x reaches 0.025, and the pairs beyond 0.01 take the scalar `powf` path
    for (diffusion, c0) in [
        (DensityDiffusion::None, 20.0),
        (DensityDiffusion::MolteniColagrossi { delta: 0.1 }, 20.0),
        (DensityDiffusion::Fourtakas { delta: 0.1 }, 20.0),
        (DensityDiffusion::Fourtakas { delta: 0.1 }, 12.0),
        (DensityDiffusion::Antuono { delta: 0.1 }, 20.0),
    ] {
        // the fused sweep over the grid (its lanes read the neighbours' records) and over the
        // stored list (they test its candidates themselves)
        let stored = NeighborKind::StoredList { skin: 0.1, rebuild_every: 10 };
        // the separate sweeps once, the reference of both fused runs
        let mut apart = simulation(diffusion, c0, false, NeighborKind::Grid);
        for _ in 0..40 {
            apart.step().unwrap();
        }
        let a = apart.particles();
        let moved = a.v().iter().map(|v| v.length()).fold(0.0, f64::max);
        assert!(moved > 1e-3, "{diffusion:?}: the column barely moved ({moved:e} m/s): a weak test");
        for search in [NeighborKind::Grid, stored] {
            let mut fused = simulation(diffusion, c0, true, search);
            assert!(fused.plugin_names().contains(&"fused") && !apart.plugin_names().contains(&"fused"));
            for _ in 0..40 {
                fused.step().unwrap();
            }
            let b = fused.particles();
            let bits = |s: &[f64]| s.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            let bits2 = |s: &[DVec2]| s.iter().flat_map(|v| [v.x.to_bits(), v.y.to_bits()]).collect::<Vec<_>>();
            assert_eq!(a.ids(), b.ids(), "{diffusion:?}, {search:?}");
            assert_eq!(bits2(a.x()), bits2(b.x()), "{diffusion:?}, {search:?}: positions differ");
            assert_eq!(bits2(a.v()), bits2(b.v()), "{diffusion:?}, {search:?}: velocities differ");
            assert_eq!(bits(a.rho()), bits(b.rho()), "{diffusion:?}, {search:?}: densities differ");
            assert_eq!((apart.time(), apart.steps()), (fused.time(), fused.steps()));
        }
    }
}

/// A jittered 8 × 4 × 10 column of spacing 0.02 m in f32 in the corner of a 0.4 × 0.08 ×
/// 0.3 m tank of 3 wall layers (closed top): the fused sweep's lanes in the benchmark's
/// precision and dimension, where the compiler vectorises them; neighbours from `search`.
fn simulation_3d(fused: bool, search: NeighborKind) -> Simulation<Vec3, WendlandC2> {
    let dx = DX as f32;
    let mut p = Particles::<Vec3>::new();
    let mut rnd = uniform(0x2545_f491_4f6c_dd1d);
    let (rho0, m) = (1000.0f32, 1000.0 * dx * dx * dx);
    for k in 0..10 {
        for j in 0..4 {
            for i in 0..8 {
                let jitter = Vec3::new(rnd() as f32, rnd() as f32, rnd() as f32) * (0.05 * dx);
                let x = Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5) * dx + jitter;
                p.add_fluid(ParticleInit { x, v: Vec3::ZERO, m, rho: rho0 });
            }
        }
    }
    let (n, layers) = ([20i64, 4, 15], 3i64);
    for k in -layers..n[2] + layers {
        for j in -layers..n[1] + layers {
            for i in -layers..n[0] + layers {
                let inside = (0..n[0]).contains(&i) && (0..n[1]).contains(&j) && (0..n[2]).contains(&k);
                if !inside {
                    let x = Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5) * dx;
                    p.add_boundary(ParticleInit { x, v: Vec3::ZERO, m, rho: rho0 });
                }
            }
        }
    }
    let diffusion = DensityDiffusion::Fourtakas { delta: 0.1 };
    let pipeline = pipeline(diffusion, 0.02, fused);
    let h = 1.3 * dx;
    let domain = Domain::new(Vec3::splat(-0.1), Vec3::new(0.5, 0.2, 0.4), [false; 3]).unwrap();
    Simulation::new(SimulationSetup {
        particles: p,
        search: search.build::<Vec3>(2.0 * h as f64, Some(domain)).unwrap(),
        pipeline,
        kernel: SmoothingKernel::new(WendlandC2, h),
        material: tait_water(1000.0, 15.0),
        gravity: Vec3::new(0.0, 0.0, -9.81),
        integrator: IntegratorKind::Verlet,
        time_step: TimeStepControl::default(),
    })
    .unwrap()
}

#[test]
fn the_fused_sweep_in_f32_3d_is_bit_identical_to_the_separate_sweeps() {
    // the stored list (rebuilt every 10 steps, so most steps walk candidates that moved)
    // hands the lanes its candidates, the grid the neighbours' records
    let stored = NeighborKind::StoredList { skin: 0.1, rebuild_every: 10 };
    // the separate sweeps once, the reference of both fused runs
    let mut apart = simulation_3d(false, NeighborKind::Grid);
    for _ in 0..40 {
        apart.step().unwrap();
    }
    let a = apart.particles();
    let moved = a.v().iter().map(|v| v.length()).fold(0.0, f32::max);
    assert!(moved > 1e-3, "the column barely moved ({moved:e} m/s): a weak test");
    for search in [NeighborKind::Grid, stored] {
        let mut fused = simulation_3d(true, search);
        for _ in 0..40 {
            fused.step().unwrap();
        }
        let b = fused.particles();
        let bits = |s: &[Vec3]| s.iter().flat_map(|v| v.to_array().map(f32::to_bits)).collect::<Vec<_>>();
        assert_eq!(bits(a.x()), bits(b.x()), "{search:?}: positions differ");
        assert_eq!(bits(a.v()), bits(b.v()), "{search:?}: velocities differ");
        let rho = |s: &[f32]| s.iter().map(|r| r.to_bits()).collect::<Vec<_>>();
        assert_eq!(rho(a.rho()), rho(b.rho()), "{search:?}: densities differ");
    }
}
