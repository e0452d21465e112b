//! Heat exchange, against exact properties:
//! - conservation: conduction between fluid particles (unequal conductivities, jittered
//!   lattice) and adiabatic walls (k = 0) conserves the total heat `Σ m c_p T` to round-off;
//! - maximum principle: fluid beside a wall held at a fixed temperature warms monotonically
//!   and never leaves [T_fluid(0), T_wall];
//! - Boussinesq buoyancy adds exactly `−β (T − T0) g`.

use glam::DVec2;
use sph_core::fields::names::{CONDUCTIVITY, HEAT_CAPACITY, TEMPERATURE};
use sph_core::{ParticleInit, Particles};
use sph_kernels::{SmoothingKernel, WendlandC2};
use sph_neighbors::NeighborKind;
use sph_physics::plugins::{Buoyancy, HeatConduction};
use sph_physics::{EosKind, IntegratorKind, Material, Pipeline, Plugin, Simulation, SimulationSetup, TimeStepControl};
use sph_tests::lattice_2d;

const DX: f64 = 0.05;

/// `p` with (T, k, c_p) per particle from `props(index)`.
fn with_heat(mut p: Particles<DVec2>, props: impl Fn(usize, DVec2) -> (f64, f64, f64)) -> Particles<DVec2> {
    let x = p.x().to_vec();
    for (k, name) in [TEMPERATURE, CONDUCTIVITY, HEAT_CAPACITY].into_iter().enumerate() {
        let h = p.register_scalar(name, 0.0).unwrap();
        for (i, v) in p.scalar_mut(h).iter_mut().enumerate() {
            let (t, kk, c) = props(i, x[i]);
            *v = [t, kk, c][k];
        }
    }
    p
}

fn simulation(
    p: Particles<DVec2>,
    plugin: Box<dyn Plugin<DVec2, WendlandC2>>,
    g: DVec2,
) -> Simulation<DVec2, WendlandC2> {
    let mut pipeline = Pipeline::new();
    pipeline.push(plugin);
    Simulation::new(SimulationSetup {
        particles: p,
        search: NeighborKind::Grid.build::<DVec2>(2.0 * 1.5 * DX, None).unwrap(),
        pipeline,
        kernel: SmoothingKernel::new(WendlandC2, 1.5 * DX),
        material: Material { rho0: 1.0, c0: 1.0, gamma: 7.0, background_pressure: 0.0, eos: EosKind::Linear, nu: 0.0 },
        gravity: g,
        integrator: IntegratorKind::PredictorCorrector,
        time_step: TimeStepControl::default(),
    })
    .unwrap()
}

fn total_heat(sim: &Simulation<DVec2, WendlandC2>) -> f64 {
    let p = sim.particles();
    let (t, c) = (p.scalar(p.scalar_handle(TEMPERATURE).unwrap()), p.scalar(p.scalar_handle(HEAT_CAPACITY).unwrap()));
    (0..p.n_fluid()).map(|i| p.m()[i] * c[i] * t[i]).sum()
}

#[test]
fn conduction_conserves_total_heat_with_adiabatic_walls() {
    let mut p = lattice_2d(20, 20, DX, 1.0, 0.2);
    // an adiabatic wall row below (k = 0)
    for i in 0..20 {
        let x = DVec2::new((i as f64 + 0.5) * DX, -0.5 * DX);
        p.add_boundary(ParticleInit { x, v: DVec2::ZERO, m: DX * DX, rho: 1.0 });
    }
    let n = p.n_fluid();
    let p = with_heat(p, |i, x| {
        if i >= n {
            (5.0, 0.0, 1.0)
        } else if x.x < 0.5 {
            (0.0, 1.0, 2.0)
        } else {
            (1.0, 10.0, 1.0)
        }
    });
    let mut sim = simulation(p, Box::new(HeatConduction::new()), DVec2::ZERO);
    let q0 = total_heat(&sim);
    for _ in 0..200 {
        sim.step().unwrap();
    }
    let q1 = total_heat(&sim);
    println!("total heat {q0} → {q1}, {} steps, t = {}", sim.steps(), sim.time());
    assert!(((q1 - q0) / q0).abs() < 1e-12, "heat changed by {}", (q1 - q0) / q0);
    // the wall kept its temperature and gave no heat
    let p = sim.particles();
    let t = p.scalar(p.scalar_handle(TEMPERATURE).unwrap());
    assert!(t[n..].iter().all(|&t| t == 5.0));
}

#[test]
fn a_fixed_temperature_wall_heats_the_fluid_within_the_maximum_principle() {
    let mut p = lattice_2d(10, 10, DX, 1.0, 0.0);
    for j in 0..3 {
        for i in 0..10 {
            let x = DVec2::new((i as f64 + 0.5) * DX, -(j as f64 + 0.5) * DX);
            p.add_boundary(ParticleInit { x, v: DVec2::ZERO, m: DX * DX, rho: 1.0 });
        }
    }
    let n = p.n_fluid();
    let p = with_heat(p, |i, _| if i >= n { (1.0, 1.0, 1.0) } else { (0.0, 1.0, 1.0) });
    let mut sim = simulation(p, Box::new(HeatConduction::new()), DVec2::ZERO);
    let mut last = total_heat(&sim);
    for _ in 0..100 {
        sim.step().unwrap();
        let q = total_heat(&sim);
        assert!(q >= last, "heat fell from {last} to {q}");
        last = q;
        let p = sim.particles();
        let t = p.scalar(p.scalar_handle(TEMPERATURE).unwrap());
        assert!(t[..n].iter().all(|&t| (-1e-12..=1.0 + 1e-12).contains(&t)), "a temperature left [0, 1]");
    }
    assert!(last > 0.0, "the wall heated the fluid");
}

#[test]
fn boussinesq_buoyancy_is_minus_beta_dt_g() {
    let p = with_heat(lattice_2d(5, 5, DX, 1.0, 0.0), |i, _| (290.0 + i as f64, 0.6, 4186.0));
    let g = DVec2::new(0.0, -9.81);
    let sim = simulation(p, Box::new(Buoyancy::new(2.1e-4, 293.15)), g);
    let p = sim.particles();
    let t = p.scalar(p.scalar_handle(TEMPERATURE).unwrap());
    for (a, t) in p.a().iter().zip(t) {
        let exact = -g * (2.1e-4 * (t - 293.15));
        assert!((*a - exact).length() <= 1e-15, "{a} vs {exact}");
    }
}
