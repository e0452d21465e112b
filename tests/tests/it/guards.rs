//! The guards of `Simulation::step` through the library API: a NaN that a (downstream)
//! plugin writes into the rates stops the step with an error naming the particle, the field,
//! the value, the step and the time; `Simulation::rewind` then restores the state before the
//! failing step bit for bit; and a particle leaving the domain is excluded, not an error.

use glam::DVec2;
use sph_core::Particles;
use sph_kernels::{SmoothingKernel, WendlandC2};
use sph_neighbors::{Domain, NeighborKind};
use sph_physics::plugins::{ArtificialViscosity, ContinuityDensity, DensityDiffusion, EquationOfState, PressureForce};
use sph_physics::{
    ExclusionReason, GuardViolation, IntegratorKind, Pipeline, Plugin, SimError, Simulation, SimulationSetup, Stage,
    StepContext, Sweep, TimeStepControl,
};
use sph_tests::{lattice_2d, tait_water};

const DX: f64 = 0.05;

/// Writes NaN into the acceleration of the particle with id `id` at the evaluations of
/// step `at` (a broken downstream force).
struct PoisonAt {
    at: u64,
    id: u64,
}

impl Plugin<DVec2, WendlandC2> for PoisonAt {
    fn name(&self) -> &'static str {
        "poison"
    }
    fn stage(&self) -> Stage {
        Stage::Forces
    }
    fn run(&mut self, ctx: &StepContext<'_, DVec2, WendlandC2>, p: &mut Particles<DVec2>) {
        if ctx.step == self.at {
            let i = p.ids().iter().position(|&id| id == self.id).unwrap();
            p.fields_mut().a[i] = DVec2::new(f64::NAN, 0.0);
        }
    }
}

fn simulation(poison: Option<PoisonAt>, domain: Domain<DVec2>, v0: DVec2) -> Simulation<DVec2, WendlandC2> {
    let mut particles = lattice_2d(10, 10, DX, 1000.0, 0.05);
    particles.fields_mut().v.iter_mut().for_each(|v| *v = v0);
    let mut pipeline = Pipeline::new();
    pipeline.push(Box::new(ContinuityDensity::new(DensityDiffusion::None)));
    pipeline.push(Box::new(EquationOfState));
    pipeline.push(Box::new(Sweep::new((PressureForce, ArtificialViscosity::new(0.05, 0.0)), "forces")));
    if let Some(p) = poison {
        pipeline.push(Box::new(p));
    }
    let h = 1.3 * DX;
    Simulation::new(SimulationSetup {
        particles,
        search: NeighborKind::Grid.build::<DVec2>(2.0 * h, Some(domain)).unwrap(),
        pipeline,
        kernel: SmoothingKernel::new(WendlandC2, h),
        material: tait_water(1000.0, 20.0),
        gravity: DVec2::ZERO,
        integrator: IntegratorKind::PredictorCorrector,
        time_step: TimeStepControl::default(),
    })
    .unwrap()
}

fn big_box() -> Domain<DVec2> {
    Domain::new(DVec2::splat(-10.0), DVec2::splat(10.0), [false; 3]).unwrap()
}

/// The NaN written at step 7 (the 8th step) is caught after that step, named by particle id,
/// field and value; rewinding restores the state after step 7 exactly as a clean run has it.
#[test]
fn a_nan_stops_the_step_and_rewind_restores_the_last_good_state() {
    let mut clean = simulation(None, big_box(), DVec2::ZERO);
    let mut bad = simulation(Some(PoisonAt { at: 7, id: 42 }), big_box(), DVec2::ZERO);
    bad.set_keep_last_good(true);
    for _ in 0..7 {
        clean.step().unwrap();
        bad.step().unwrap();
    }
    let err = bad.step().expect_err("the NaN is caught");
    match &err {
        SimError::Guard {
            step: 8, violation: GuardViolation::NonFinite { id: 42, wall: false, field, .. }, ..
        } => {
            assert!(field == "a" || field == "v" || field == "x", "the first bad field of particle 42: {field}");
        }
        other => panic!("unexpected error {other:?}"),
    }
    let msg = err.to_string();
    assert!(msg.starts_with("step 8, t = ") && msg.contains("fluid particle 42 has ") && msg.contains("NaN"), "{msg}");
    assert!(bad.rewind());
    assert_eq!(
        (bad.steps(), bad.time().to_bits(), bad.dt().to_bits()),
        (7, clean.time().to_bits(), clean.dt().to_bits())
    );
    let (a, b) = (bad.particles(), clean.particles());
    assert_eq!(a.ids(), b.ids());
    assert_eq!(a.x(), b.x());
    assert_eq!(a.v(), b.v());
    assert_eq!(a.rho(), b.rho());
    assert_eq!(a.a(), b.a(), "the rates of the last evaluation come back too");
}

/// A block moving at 1 m/s towards the domain's face at x = 0.6 loses its particles there,
/// one record each, and never fails the neighbour search; without a domain nothing is lost.
#[test]
fn particles_crossing_a_face_of_the_domain_are_excluded_not_fatal() {
    let narrow = Domain::new(DVec2::splat(-1.0), DVec2::new(0.6, 1.0), [false; 3]).unwrap();
    let mut sim = simulation(None, narrow, DVec2::new(1.0, 0.0));
    while sim.time() < 0.2 {
        sim.step().unwrap_or_else(|e| panic!("{e}"));
    }
    let ex = sim.excluded();
    assert!(ex.len() >= 20, "{} excluded", ex.len());
    assert!(ex.iter().all(|e| e.reason == ExclusionReason::OutsideDomain && e.x[0] > 0.6));
    assert_eq!(ex.len() + sim.particles().n_fluid(), 100);
    assert!(sim.particles().x().iter().all(|x| narrow.contains(*x)));
    let mut free = simulation(None, big_box(), DVec2::new(1.0, 0.0));
    while free.time() < 0.2 {
        free.step().unwrap();
    }
    assert!(free.excluded().is_empty() && free.particles().n_fluid() == 100);
}
