//! The guards of `Simulation::step` through the library API: a NaN that a (downstream)
//! plugin writes into the rates stops the step with an error naming the particle, the field,
//! the value, the step and the time; `Simulation::rewind` then restores the state before the
//! failing step bit for bit; a bad value in any field, or a density outside the band, is
//! named by `Simulation::check_state`, in whichever chunk of the guard pass it sits; and a
//! particle leaving the domain is excluded, not an error.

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
    simulation_with(poison, domain, v0, IntegratorKind::PredictorCorrector)
}

fn simulation_with(
    poison: Option<PoisonAt>,
    domain: Domain<DVec2>,
    v0: DVec2,
    integrator: IntegratorKind,
) -> Simulation<DVec2, WendlandC2> {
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
        integrator,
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

/// The guard pass finds a NaN in every field the store holds (the built-in ones and the
/// optional ones the plugins and the Verlet integrator register, scalar and vector) and a
/// fluid density outside the band, each time naming the particle (the one of lowest id when
/// two are bad) and the field; a clean state passes.
#[test]
fn every_field_and_the_density_band_are_guarded() {
    let mut sim = simulation_with(None, big_box(), DVec2::ZERO, IntegratorKind::Verlet);
    for _ in 0..3 {
        sim.step().unwrap();
    }
    sim.check_state().expect("a clean state passes");
    let (scalars, vectors): (Vec<String>, Vec<String>) = {
        let e = sim.particles().extra();
        (
            e.scalar_columns().map(|(n, _)| n.to_string()).collect(),
            e.vector_columns().map(|(n, _)| n.to_string()).collect(),
        )
    };
    assert!(!scalars.is_empty() && !vectors.is_empty(), "optional fields of both kinds: {scalars:?} {vectors:?}");
    let fields: Vec<String> =
        ["x", "v", "a", "m", "rho", "p"].map(String::from).into_iter().chain(scalars).chain(vectors).collect();
    for field in &fields {
        for ids in [vec![42u64], vec![57, 13]] {
            let saved = sim.particles().clone();
            let p = sim.particles_mut();
            for &id in &ids {
                let i = p.ids().iter().position(|&x| x == id).unwrap();
                let nan = f64::NAN;
                match field.as_str() {
                    "x" => p.fields_mut().x[i].y = nan,
                    "v" => p.fields_mut().v[i].x = nan,
                    "a" => p.fields_mut().a[i].y = nan,
                    "m" => p.fields_mut().m[i] = nan,
                    "rho" => p.fields_mut().rho[i] = nan,
                    "p" => p.fields_mut().p[i] = f64::INFINITY,
                    name => match p.scalar_handle(name) {
                        Ok(h) => p.scalar_mut(h)[i] = nan,
                        Err(_) => p.vector_mut(p.vector_handle(name).unwrap())[i].x = nan,
                    },
                }
            }
            let lowest = *ids.iter().min().unwrap();
            match sim.check_state() {
                Err(SimError::Guard { violation: GuardViolation::NonFinite { id, field: f, .. }, .. }) => {
                    assert_eq!((id, f.as_str()), (lowest, field.as_str()), "a bad {field} at {ids:?}")
                }
                other => panic!("a bad {field} at {ids:?}: {other:?}"),
            }
            *sim.particles_mut() = saved;
        }
    }
    // a density out of the band [0.001, 2] ρ0
    let saved = sim.particles().clone();
    let i = sim.particles().ids().iter().position(|&x| x == 42).unwrap();
    sim.particles_mut().fields_mut().rho[i] = 2500.0;
    match sim.check_state() {
        Err(SimError::Guard { violation: GuardViolation::Density { id: 42, rho, .. }, .. }) => assert_eq!(rho, 2500.0),
        other => panic!("a density of 2.5 ρ0: {other:?}"),
    }
    *sim.particles_mut() = saved;
    sim.check_state().expect("the clean state again");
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

/// The guard pass runs over the store in chunks of 4096 particles: a bad value is found in
/// any chunk, the first, a middle one or the last with the walls in it, and named with the
/// particle of lowest id; a wall's density is outside the band's reach (walls get theirs from
/// their condition); and of two fast particles in different chunks, the CFL guard names the
/// faster.
#[test]
fn the_guards_hold_across_the_chunks_of_the_pass() {
    let mut particles = lattice_2d(100, 100, DX, 1000.0, 0.05);
    for i in 0..300 {
        let x = DVec2::new((i as f64 - 100.0) * DX / 2.0, -DX);
        particles.add_boundary(sph_core::ParticleInit { x, v: DVec2::ZERO, m: 1000.0 * DX * DX, rho: 1000.0 });
    }
    let mut pipeline = Pipeline::new();
    pipeline.push(Box::new(ContinuityDensity::new(DensityDiffusion::None)));
    pipeline.push(Box::new(EquationOfState));
    pipeline.push(Box::new(Sweep::new((PressureForce, ArtificialViscosity::new(0.05, 0.0)), "forces")));
    let h = 1.3 * DX;
    let mut sim = Simulation::new(SimulationSetup {
        particles,
        search: NeighborKind::Grid.build::<DVec2>(2.0 * h, Some(big_box())).unwrap(),
        pipeline,
        kernel: SmoothingKernel::new(WendlandC2, h),
        material: tait_water(1000.0, 20.0),
        gravity: DVec2::ZERO,
        integrator: IntegratorKind::PredictorCorrector,
        time_step: TimeStepControl::default(),
    })
    .unwrap();
    sim.step().unwrap();
    sim.check_state().expect("a clean state passes");
    let (n, len) = (sim.particles().n_fluid(), sim.particles().len());
    assert_eq!((n, len), (10_000, 10_300), "three chunks, the last with the walls");
    let saved = sim.particles().clone();
    let ids = saved.ids().to_vec();
    let id_of = |i: usize| ids[i];
    // NaNs in the pressure in each chunk (the first chunk's last particle, a chunk's first,
    // the last fluid particle, the last wall)
    for bad in [vec![4095usize], vec![8192], vec![9999, 4096], vec![10_299]] {
        for &i in &bad {
            sim.particles_mut().fields_mut().p[i] = f64::NAN;
        }
        let lowest = bad.iter().copied().min_by_key(|&i| id_of(i)).unwrap();
        match sim.check_state() {
            Err(SimError::Guard { violation: GuardViolation::NonFinite { id, wall, field, .. }, .. }) => {
                assert_eq!((id, wall, field.as_str()), (id_of(lowest), lowest >= n, "p"), "NaN at {bad:?}")
            }
            other => panic!("NaN at {bad:?}: {other:?}"),
        }
        *sim.particles_mut() = saved.clone();
    }
    // a wall's density is not the fluid's band; the last fluid particle's is
    sim.particles_mut().fields_mut().rho[10_150] = 2500.0;
    sim.check_state().expect("a wall's density is its condition's");
    sim.particles_mut().fields_mut().rho[9_999] = 2500.0;
    match sim.check_state() {
        Err(SimError::Guard { violation: GuardViolation::Density { id, .. }, .. }) => assert_eq!(id, id_of(9_999)),
        other => panic!("a density of 2.5 ρ0 at the last fluid particle: {other:?}"),
    }
    *sim.particles_mut() = saved;
    // two fast particles (c0 = 20 m/s), at 80 m/s in the first chunk and 90 m/s in the third:
    // the step breaks the CFL limit and the guard names the faster, whichever chunk holds it
    for (i, speed) in [(100, 80.0), (8300, 90.0)] {
        sim.particles_mut().fields_mut().v[i] = DVec2::new(0.0, speed);
    }
    match sim.step() {
        Err(SimError::Guard { violation: GuardViolation::Cfl { id, speed, .. }, .. }) => {
            assert_eq!(id, id_of(8300), "the faster of the two, in the third chunk");
            assert!(speed > 85.0, "{speed} m/s");
        }
        other => panic!("particles at 80 and 90 m/s: {other:?}"),
    }
}
