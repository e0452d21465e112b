//! Internal-flow building blocks, each against an exact property:
//! - periodic axes: a uniform flow on a periodic lattice is translated exactly across the
//!   seams (Galilean invariance; any seam error shows as a force), positions stay wrapped;
//! - laminar viscosity: both discrete forms reproduce the analytic `ν∇²u` of a shear wave
//!   `u_x = U sin(2πy/L)` (`ν∇²u = −ν(2π/L)² u_x`);
//! - particle shifting and the transport velocity: zero on a perfect lattice, and they relax
//!   a jittered lattice towards uniformity (the RMS of `∇C = Σ_b V_b ∇W_ab` falls).

use glam::DVec2;
use sph_core::Particles;
use sph_core::fields::names::SHIFT_VELOCITY;
use sph_kernels::{SmoothingKernel, WendlandC2};
use sph_neighbors::{Domain, NeighborKind, NeighborSearch};
use sph_physics::plugins::{
    EquationOfState, LaminarViscosity, ParticleShifting, PressureForce, SummationDensity, TransportVelocity,
    ViscosityForm,
};
use sph_physics::{
    EosKind, IntegratorKind, Material, Pipeline, Plugin, Simulation, SimulationSetup, Sweep, TimeStepControl,
};
use sph_tests::lattice_2d;
use std::f64::consts::PI;

const N: usize = 20;
const DX: f64 = 1.0 / N as f64;

fn material(nu: f64, background_pressure: f64) -> Material {
    Material { rho0: 1.0, c0: 10.0, gamma: 7.0, background_pressure, eos: EosKind::Linear, nu }
}

fn periodic_search(h: f64) -> Box<dyn NeighborSearch<DVec2>> {
    let domain = Domain::new(DVec2::ZERO, DVec2::ONE, [true, true, false]).unwrap();
    NeighborKind::Grid.build::<DVec2>(2.0 * h, Some(domain)).unwrap()
}

/// A periodic unit box of spacing `DX` (or `dx`, for the convergence test).
fn simulation(
    particles: Particles<DVec2>,
    plugins: Vec<Box<dyn Plugin<DVec2, WendlandC2>>>,
    h_over_dx: f64,
    nu: f64,
    dt: f64,
    background_pressure: f64,
) -> Simulation<DVec2, WendlandC2> {
    simulation_dx(particles, plugins, h_over_dx * DX, nu, dt, background_pressure)
}

fn simulation_dx(
    particles: Particles<DVec2>,
    plugins: Vec<Box<dyn Plugin<DVec2, WendlandC2>>>,
    h: f64,
    nu: f64,
    dt: f64,
    background_pressure: f64,
) -> Simulation<DVec2, WendlandC2> {
    let mut pipeline = Pipeline::new();
    for p in plugins {
        pipeline.push(p);
    }
    Simulation::new(SimulationSetup {
        particles,
        search: periodic_search(h),
        pipeline,
        kernel: SmoothingKernel::new(WendlandC2, h),
        material: material(nu, background_pressure),
        gravity: DVec2::ZERO,
        integrator: IntegratorKind::PredictorCorrector,
        time_step: TimeStepControl::Fixed(dt),
    })
    .unwrap()
}

/// A uniform velocity on a periodic lattice with the full internal-flow pipeline: after 1.5
/// periods in x (and 0.9 in y) every particle sits where pure translation puts it, velocity
/// and density unchanged, every position inside the box. (With a step 7× the acoustic limit,
/// c0 dt/h = 1.3, round-off grows ×1e4 per 100 steps: the step, not the seams, was the
/// limit when this test was first written.)
#[test]
fn a_uniform_flow_crosses_periodic_seams_unchanged() {
    let mut p = lattice_2d(N, N, DX, 1.0, 0.0);
    let u = DVec2::new(1.0, 0.6);
    p.fields_mut().v.iter_mut().for_each(|v| *v = u);
    let x0: Vec<DVec2> = p.x().to_vec();
    let plugins: Vec<Box<dyn Plugin<DVec2, WendlandC2>>> = vec![
        Box::new(SummationDensity),
        Box::new(EquationOfState),
        Box::new(ParticleShifting::new(1.0, DX)),
        Box::new(Sweep::new((PressureForce, LaminarViscosity::new(ViscosityForm::Morris)), "forces")),
    ];
    // acoustic CFL c0 dt/h = 0.13
    let dt = 1e-3;
    let mut sim = simulation(p, plugins, 1.5, 0.01, dt, 1.0);
    let rho_start = sim.particles().rho()[0];
    for _ in 0..1500 {
        sim.step().unwrap();
    }
    let t = sim.time();
    assert!((t - 1.5).abs() < 1e-9);
    let p = sim.particles();
    let d = Domain::new(DVec2::ZERO, DVec2::ONE, [true, true, false]).unwrap();
    for (k, x) in p.x().iter().enumerate() {
        assert!(x.x >= 0.0 && x.x < 1.0 && x.y >= 0.0 && x.y < 1.0, "particle {k} at {x} outside the box");
        let off = d.min_image(*x - d.wrap(x0[k] + u * t));
        assert!(off.length() < 1e-9, "particle {k} is {off} from its translated position");
        assert!((p.v()[k] - u).length() < 1e-10, "particle {k}: v = {}", p.v()[k]);
        assert!((p.rho()[k] - rho_start).abs() < 1e-10, "particle {k}: rho = {}", p.rho()[k]);
    }
}

/// `ν∇²u` of the shear wave `u_x = sin(2πy)`, at rest density on a periodic lattice, from each
/// discrete form alone, at h/dx = 2. Morris: below 3% relative L2 error with 20 particles per
/// wavelength, and second order — the error falls by more than 3× with 40 (the kernel's
/// smoothing error of a wave, `∝ (kh)²`; measured 2.8% → 0.78%). Monaghan's central form is
/// exact in the continuum only through the fourth lattice moment of `W'`, which at h/dx = 2 is
/// off by a few per cent whatever dx: measured 5.9% → 4.5%, so it is held to 6% at 40 per
/// wavelength and documented as the less accurate form on lattices.
#[test]
fn laminar_viscosity_matches_the_analytic_laplacian() {
    let nu = 0.01;
    let error = |form: ViscosityForm, n: usize| -> f64 {
        let dx = 1.0 / n as f64;
        let mut p = lattice_2d(n, n, dx, 1.0, 0.0);
        let x = p.x().to_vec();
        p.fields_mut().v.iter_mut().zip(&x).for_each(|(v, x)| *v = DVec2::new((2.0 * PI * x.y).sin(), 0.0));
        let plugins: Vec<Box<dyn Plugin<DVec2, WendlandC2>>> =
            vec![Box::new(Sweep::new(LaminarViscosity::new(form), "laminar_viscosity"))];
        let sim = simulation_dx(p, plugins, 2.0 * dx, nu, 1e-4, 0.0);
        let (mut num, mut den) = (0.0, 0.0);
        for (a, x) in sim.particles().a().iter().zip(&x) {
            let exact = DVec2::new(-nu * 4.0 * PI * PI * (2.0 * PI * x.y).sin(), 0.0);
            num += (*a - exact).length_squared();
            den += exact.length_squared();
        }
        (num / den).sqrt()
    };
    let (e20, e40) = (error(ViscosityForm::Morris, 20), error(ViscosityForm::Morris, 40));
    println!("Morris: relative L2 error of ν∇²u {e20:.3e} (20/λ), {e40:.3e} (40/λ)");
    assert!(e20 < 0.03, "Morris: error {e20} at 20 per wavelength");
    assert!(e40 < e20 / 3.0, "Morris: {e20} → {e40} is not second order");
    let (m20, m40) = (error(ViscosityForm::Monaghan, 20), error(ViscosityForm::Monaghan, 40));
    println!("Monaghan: relative L2 error of ν∇²u {m20:.3e} (20/λ), {m40:.3e} (40/λ)");
    assert!(m40 < 0.06 && m40 < m20, "Monaghan: {m20} → {m40}");
}

/// RMS over particles of `|Σ_b V_b ∇W_ab|`, the gradient of the kernel sum (0 on a lattice).
fn grad_c_rms(sim: &Simulation<DVec2, WendlandC2>) -> f64 {
    let p = sim.particles();
    let k = sim.kernel();
    let mut out = Vec::new();
    let mut total = 0.0;
    for a in 0..p.len() {
        sim.search().neighbors(a, p.x(), &mut out);
        let g: DVec2 = out.iter().map(|n| k.grad_w(n.r_ab, n.r) * (p.m()[n.j as usize] / p.rho()[n.j as usize])).sum();
        total += g.length_squared();
    }
    (total / p.len() as f64).sqrt()
}

/// Shifting and the transport velocity give no correction on a perfect lattice and relax a
/// lattice jittered by ±0.2 dx: with the fluid at rest, 40 steps cut the RMS of `∇C` by half
/// or more.
#[test]
fn shifting_and_transport_velocity_relax_a_jittered_lattice() {
    let make = |k: usize| -> Box<dyn Plugin<DVec2, WendlandC2>> {
        match k {
            0 => Box::new(ParticleShifting::new(1.0, DX)),
            _ => Box::new(TransportVelocity::new(100.0)),
        }
    };
    for k in 0..2 {
        let sim = simulation(lattice_2d(N, N, DX, 1.0, 0.0), vec![make(k)], 1.5, 0.0, 2e-3, 0.0);
        let h = sim.particles().vector_handle(SHIFT_VELOCITY).unwrap();
        let mut sim2 = simulation(lattice_2d(N, N, DX, 1.0, 0.0), vec![make(k)], 1.5, 0.0, 2e-3, 0.0);
        sim2.step().unwrap();
        let dv_max = sim2.particles().vector(h).iter().map(|d| d.length()).fold(0.0, f64::max);
        assert!(dv_max < 1e-12, "plugin {k}: δv = {dv_max} on a perfect lattice");

        let mut sim = simulation(lattice_2d(N, N, DX, 1.0, 0.2), vec![make(k)], 1.5, 0.0, 2e-3, 0.0);
        let before = grad_c_rms(&sim);
        for _ in 0..40 {
            sim.step().unwrap();
        }
        let after = grad_c_rms(&sim);
        println!("plugin {k}: RMS ∇C {before:.4} → {after:.4}");
        assert!(after < 0.5 * before, "plugin {k}: RMS ∇C {before} → {after}");
        assert!(sim.particles().v().iter().all(|v| *v == DVec2::ZERO), "only the advection is corrected");
    }
}

/// The internal-flow pipeline (periodic seams, continuity, shifting, laminar viscosity) on a
/// jittered Taylor–Green-like flow gives bit-identical states with 1 and 2 threads.
#[test]
fn internal_flow_steps_do_not_depend_on_the_thread_count() {
    let run = |threads: usize| -> Vec<(DVec2, DVec2, f64)> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut p = lattice_2d(N, N, DX, 1.0, 0.1);
            let x = p.x().to_vec();
            p.fields_mut().v.iter_mut().zip(&x).for_each(|(v, x)| {
                *v = DVec2::new(
                    -(2.0 * PI * x.x).cos() * (2.0 * PI * x.y).sin(),
                    (2.0 * PI * x.x).sin() * (2.0 * PI * x.y).cos(),
                );
            });
            let plugins: Vec<Box<dyn Plugin<DVec2, WendlandC2>>> = vec![
                Box::new(sph_physics::plugins::ContinuityDensity::new(
                    sph_physics::plugins::DensityDiffusion::Antuono { delta: 0.1 },
                )),
                Box::new(EquationOfState),
                Box::new(ParticleShifting::new(1.0, DX)),
                Box::new(Sweep::new((PressureForce, LaminarViscosity::new(ViscosityForm::Morris)), "forces")),
            ];
            let mut sim = simulation(p, plugins, 1.5, 0.01, 1e-3, 0.0);
            for _ in 0..30 {
                sim.step().unwrap();
            }
            let p = sim.particles();
            (0..p.len()).map(|k| (p.x()[k], p.v()[k], p.rho()[k])).collect()
        })
    };
    let one = run(1);
    assert!(run(2) == one, "2 threads differ from 1");
}
