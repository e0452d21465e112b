//! Distributed runs are bit-identical to one process: the same scene stepped on 1, 2 and 3
//! ranks (threads over [`ThreadComm`], the same decomposition and messages as over MPI)
//! leaves every particle with the same bits in every field as the plain run, after enough
//! steps that particles migrate between slabs and the slabs are re-balanced.
//!
//! Cases:
//! - a 2D dam break with the WCSPH pipeline of the scenes (continuity with Fourtakas
//!   diffusion, Tait, Adami walls, fused pressure + artificial viscosity, gravity),
//!   predictor–corrector, cell grid;
//! - a stirred periodic box (the slabs cut the periodic axis, so the halo wraps across the
//!   faces) with summation density, Akinci surface tension (a plugin chaining two sweeps,
//!   [`sph_physics::Plugin::sweeps`]) and kick–drift–kick, over the stored neighbour list with
//!   Morton reordering every 7 steps;
//! - the 2D dam break with DFSPH and with IISPH in place of the weakly-compressible
//!   pressure (their iterations refresh the copies between sweeps and reduce the error over
//!   the ranks exactly): the iteration counts and the measured errors must agree too, also
//!   with the thinnest halo the step's motion allows, with particles excluded within the
//!   steps (a speed limit), and with Chebyshev acceleration (per-particle previous iterates);
//! - in one process, the DFSPH dam break reordered in memory every 3 steps against the same
//!   run without reordering.
//!
//! No tolerance: the comparison is of bits.

use glam::DVec2;
use sph_core::{ParticleInit, Particles};
use sph_kernels::{SmoothingKernel, WendlandC2};
use sph_neighbors::{Domain, NeighborKind};
use sph_physics::distributed::{SlabDecomposition, ThreadComm};
use sph_physics::plugins::{
    AdamiWall, AkinciSurfaceTension, ArtificialViscosity, BodyForce, ContinuityDensity, DensityDiffusion,
    EquationOfState, PressureForce, SummationDensity,
};
use sph_physics::solvers::{Dfsph, Iisph};
use sph_physics::{
    IntegratorKind, Pipeline, Plugin, PressureSolver, Simulation, SimulationSetup, SolverTolerances, Sweep,
    TimeStepControl,
};
use sph_tests::{lattice_2d, tait_water, uniform};

const RHO0: f64 = 1000.0;
const DX: f64 = 0.02;

type Sim = Simulation<DVec2, WendlandC2>;

fn pipeline(plugins: Vec<Box<dyn Plugin<DVec2, WendlandC2>>>) -> Pipeline<DVec2, WendlandC2> {
    let mut pipeline = Pipeline::new();
    for p in plugins {
        pipeline.push(p);
    }
    pipeline
}

/// A 0.4 × 0.6 m water column (20 × 30 particles) in the corner of a 1.2 m wide tank with
/// three layers of wall particles.
fn dam_break_particles() -> Particles<DVec2> {
    let mut p = lattice_2d(20, 30, DX, RHO0, 0.0);
    let m = RHO0 * DX * DX;
    for j in -3..40 {
        for i in -3..63 {
            if !(0..60).contains(&i) || j < 0 {
                let x = DVec2::new(i as f64 + 0.5, j as f64 + 0.5) * DX;
                p.add_boundary(ParticleInit { x, v: DVec2::ZERO, m, rho: RHO0 });
            }
        }
    }
    p
}

/// The dam break with the WCSPH pipeline of the scenes, c0 = 10 √(2 g H).
fn dam_break() -> Sim {
    let c0 = 10.0 * (2.0 * 9.81 * 0.6f64).sqrt();
    let kernel = SmoothingKernel::new(WendlandC2, 1.3 * DX);
    Simulation::new(SimulationSetup {
        particles: dam_break_particles(),
        search: NeighborKind::Grid.build::<DVec2>(kernel.support_radius(), None).unwrap(),
        pipeline: pipeline(vec![
            Box::new(ContinuityDensity::new(DensityDiffusion::Fourtakas { delta: 0.1 })),
            Box::new(EquationOfState),
            Box::new(AdamiWall::new()),
            Box::new(Sweep::new((PressureForce, ArtificialViscosity::new(0.02, 0.0)), "pressure+av")),
            Box::new(BodyForce),
        ]),
        kernel,
        material: tait_water(RHO0, c0),
        gravity: DVec2::new(0.0, -9.81),
        integrator: IntegratorKind::PredictorCorrector,
        time_step: TimeStepControl::default(),
    })
    .unwrap()
}

/// The dam break with an implicit pressure solver (artificial viscosity and gravity in the
/// pipeline), semi-implicit Euler, 0.05% density error.
fn dam_break_with(solver: Box<dyn PressureSolver<DVec2, WendlandC2>>) -> Sim {
    let kernel = SmoothingKernel::new(WendlandC2, 1.3 * DX);
    let mut sim = Simulation::with_pressure_solver(
        SimulationSetup {
            particles: dam_break_particles(),
            search: NeighborKind::Grid.build::<DVec2>(kernel.support_radius(), None).unwrap(),
            pipeline: pipeline(vec![
                Box::new(Sweep::new(ArtificialViscosity::new(0.02, 0.0), "artificial_viscosity")),
                Box::new(BodyForce),
            ]),
            kernel,
            material: tait_water(RHO0, 20.0),
            gravity: DVec2::new(0.0, -9.81),
            integrator: IntegratorKind::PredictorCorrector,
            time_step: TimeStepControl::Adaptive { cfl: 0.4, force: 0.25, viscous: 0.125 },
        },
        solver,
    )
    .unwrap();
    sim.set_max_dt(Some(0.004));
    sim
}

fn tolerances() -> SolverTolerances {
    SolverTolerances { max_density_error: 5e-4, ..SolverTolerances::default() }
}

fn dfsph_dam_break() -> Sim {
    dam_break_with(Box::new(Dfsph::new(tolerances(), 2)))
}

fn iisph_dam_break() -> Sim {
    dam_break_with(Box::new(Iisph::new(tolerances())))
}

/// Both solvers with Chebyshev acceleration (its weights follow the global iteration count,
/// its previous iterates are per particle).
fn accelerated_dam_break(iisph: bool) -> Sim {
    let rho = Some(sph_physics::solvers::CHEBYSHEV_RHO);
    let solver: Box<dyn PressureSolver<DVec2, WendlandC2>> = if iisph {
        let mut s = Iisph::new(tolerances());
        s.chebyshev = rho;
        Box::new(s)
    } else {
        let mut s = Dfsph::new(tolerances(), 2);
        s.chebyshev = rho;
        Box::new(s)
    };
    dam_break_with(solver)
}

/// The DFSPH dam break with a speed limit that the surge front exceeds: its fastest
/// particles are excluded within the steps (the store is then rearranged by the halo at the
/// next step, and the solver rebuilds its state for it).
fn dfsph_dam_break_excluding() -> Sim {
    with_speed_limit(dfsph_dam_break())
}

/// `sim` with a 3 m/s speed limit, which the surge front of the dam break exceeds.
fn with_speed_limit(mut sim: Sim) -> Sim {
    sim.set_guards(sph_physics::Guards { max_speed: 3.0, ..Default::default() });
    sim
}

/// `check` of a run that excludes particles within its steps: more than 10 of them in
/// `steps` steps, so that the comparison covers the rearranged stores.
fn check_with_exclusions(make: fn() -> Sim, steps: usize, what: &str) {
    let mut sim = make();
    for _ in 0..steps {
        sim.step().unwrap();
    }
    assert!(sim.excluded().len() > 10, "{what}: {} particles excluded", sim.excluded().len());
    check(make, steps, what);
}

/// A 24 × 12 periodic box, jittered and stirred (up to 1 m/s per component) on a drift of
/// 3 m/s along x, so that particles cross every cut and the periodic faces.
fn stirred_box() -> Sim {
    let mut sim = stirred_box_with(
        NeighborKind::StoredList { skin: 0.2, rebuild_every: 10 },
        Box::new(AkinciSurfaceTension::new(0.0728, 0.0)),
    );
    sim.set_reorder_every(Some(7));
    sim
}

/// The stirred periodic box (summation density, Tait, pressure + artificial viscosity, then
/// `surface_tension`), over `search`, kick–drift–kick.
fn stirred_box_with(search: NeighborKind, surface_tension: Box<dyn Plugin<DVec2, WendlandC2>>) -> Sim {
    let mut p = lattice_2d(24, 12, DX, RHO0, 0.1);
    let mut rnd = uniform(7);
    p.fields_mut().v.iter_mut().for_each(|v| *v = DVec2::new(3.0 + rnd(), rnd()));
    let domain = Domain::new(DVec2::ZERO, DVec2::new(24.0, 12.0) * DX, [true, true, false]).unwrap();
    let kernel = SmoothingKernel::new(WendlandC2, 1.5 * DX);
    Simulation::new(SimulationSetup {
        particles: p,
        search: search.build::<DVec2>(kernel.support_radius(), Some(domain)).unwrap(),
        pipeline: pipeline(vec![
            Box::new(SummationDensity),
            Box::new(EquationOfState),
            Box::new(Sweep::new((PressureForce, ArtificialViscosity::new(0.1, 0.0)), "pressure+av")),
            surface_tension,
        ]),
        kernel,
        material: tait_water(RHO0, 20.0),
        gravity: DVec2::ZERO,
        integrator: IntegratorKind::KickDriftKick,
        time_step: TimeStepControl::Adaptive { cfl: 0.1, force: 0.25, viscous: 0.125 },
    })
    .unwrap()
}

/// Every particle's record (every field's bits), in id order, with the clock.
type State = (Vec<Vec<u64>>, Vec<u64>);

fn records(p: &Particles<DVec2>, owned: impl Fn(usize) -> bool) -> Vec<u64> {
    let mine: Vec<usize> = (0..p.len()).filter(|&i| owned(i)).collect();
    let mut words = Vec::new();
    p.pack(&mine, &mut words);
    words
}

fn by_id(words: &[u64], n: usize) -> Vec<Vec<u64>> {
    let mut r: Vec<Vec<u64>> = words.chunks_exact(n).map(<[u64]>::to_vec).collect();
    r.sort_by_key(|w| w[0]);
    r
}

/// Steps, time and next time step; with an implicit solver, its iterations and the bits of
/// the errors it measured.
fn clock(sim: &Sim) -> Vec<u64> {
    let s = sim.solver_totals();
    let errors = [s.last_density.error, s.sum_density_error, s.max_density_error].map(f64::to_bits);
    let mut c =
        vec![sim.steps(), sim.time().to_bits(), sim.dt().to_bits(), s.density_iterations, s.divergence_iterations];
    c.extend(errors);
    c
}

/// `steps` steps in one process, no decomposition.
fn alone(make: fn() -> Sim, steps: usize) -> State {
    let mut sim = make();
    for _ in 0..steps {
        sim.step().unwrap();
    }
    let n = sim.particles().record_words();
    (by_id(&records(sim.particles(), |_| true), n), clock(&sim))
}

/// `steps` steps on `ranks` thread ranks, re-balancing every 25 (at a halo selection); the
/// owned particles of all ranks gathered, and per rank: particles owned and halo copies at the
/// end, particles migrated, halo selections and re-balancings.
fn on_ranks(make: fn() -> Sim, steps: usize, ranks: usize, skin: f64) -> (State, Vec<usize>) {
    let results: Vec<Option<(State, Vec<usize>)>> = std::thread::scope(|s| {
        let handles: Vec<_> = ThreadComm::world(ranks)
            .into_iter()
            .map(|comm| {
                s.spawn(move || {
                    let mut sim = make();
                    let halo = SlabDecomposition::new(comm, sim.search().domain().as_ref(), sim.particles(), 25)
                        .with_skin(skin);
                    sim.set_halo(Box::new(halo)).unwrap();
                    for _ in 0..steps {
                        sim.step().unwrap();
                    }
                    let words = records(sim.particles(), |i| sim.is_owned(i));
                    let owned = words.len() / sim.particles().record_words();
                    let stats = sim.halo().unwrap().stats();
                    let (migrated, selections, rebalances) =
                        (stats.migrated as usize, stats.selections as usize, stats.rebalances as usize);
                    let held = [owned, sim.particles().len() - owned, migrated, selections, rebalances];
                    let c = clock(&sim);
                    let n = sim.particles().record_words();
                    let halo = sim.halo_mut().unwrap();
                    let counts = halo.gather(&held.iter().map(|&c| c as u64).collect::<Vec<_>>());
                    halo.gather(&words).map(|all| {
                        let counts: Vec<usize> = counts.unwrap().concat().into_iter().map(|c| c as usize).collect();
                        ((by_id(&all.concat(), n), c), counts)
                    })
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    results.into_iter().next().flatten().expect("rank 0 gathers")
}

fn check(make: fn() -> Sim, steps: usize, what: &str) {
    check_with_skin(make, steps, what, SlabDecomposition::<ThreadComm>::SKIN);
}

/// [`check`] with the halo's margin beyond the reach set to `skin` reaches (0: the halo is
/// as deep as the reach and the step's motion allow, no deeper).
fn check_with_skin(make: fn() -> Sim, steps: usize, what: &str, skin: f64) {
    const PER_RANK: usize = 5;
    let reference = alone(make, steps);
    println!("{what}: steps, time, dt, density and divergence iterations, errors {:?}", reference.1);
    for ranks in [1, 2, 3] {
        let (state, counts) = on_ranks(make, steps, ranks, skin);
        assert_eq!(state.1, reference.1, "{what}, {ranks} ranks: clock (steps, time, dt; solver iterations, errors)");
        assert_eq!(state.0.len(), reference.0.len(), "{what}, {ranks} ranks: particle count");
        for (a, b) in state.0.iter().zip(&reference.0) {
            assert_eq!(a, b, "{what}, {ranks} ranks: particle {} differs", b[0]);
        }
        println!("{what}, {ranks} ranks: owned / copies / migrated / selections / re-balancings per rank {counts:?}");
        if ranks > 1 {
            // every rank owns a share, holds copies, and particles crossed between slabs
            assert!(counts.chunks(PER_RANK).all(|c| c[0] > 0 && c[1] > 0), "{what}: {counts:?}");
            assert!(counts.chunks(PER_RANK).map(|c| c[2]).sum::<usize>() > 0, "{what}: nothing migrated");
            // the halo was kept over some steps (with a margin) and selected anew over others,
            // and the slabs were re-cut after the start
            let (selections, rebalances) = (counts[3], counts[4]);
            let kept = skin == 0.0 || selections < steps;
            assert!(1 < selections && kept, "{what}: {selections} halo selections in {steps} steps");
            assert!(rebalances > 1, "{what}: the slabs were never re-balanced");
        }
    }
}

#[test]
fn a_dam_break_on_two_and_three_ranks_is_bit_identical() {
    check(dam_break, 1000, "dam break");
}

/// The solvers refresh the copies after each sweep, so a halo one support deep serves them:
/// also with no margin beyond what the step's motion needs.
#[test]
fn a_dam_break_with_dfsph_on_two_and_three_ranks_is_bit_identical() {
    check(dfsph_dam_break, 250, "DFSPH dam break");
    check_with_skin(dfsph_dam_break, 150, "DFSPH dam break, thinnest halo", 0.0);
}

/// The DFSPH dam break sorted into Morton order every 3 steps: the fluid's ids then no
/// longer ascend with the index, so the walls' fluid neighbours (the fluid table transposed,
/// in index order) need their sort by id.
fn dfsph_dam_break_reordered() -> Sim {
    let mut sim = dfsph_dam_break();
    sim.set_reorder_every(Some(3));
    sim
}

/// Reordering the particles in memory leaves every field of every particle the same bits
/// (one process), and the solver's iterations and errors too.
#[test]
fn a_dam_break_with_dfsph_reordered_in_memory_is_bit_identical() {
    // the reordering takes the fluid out of id order (else the sort is never needed)
    let mut sim = dfsph_dam_break_reordered();
    for _ in 0..4 {
        sim.step().unwrap();
    }
    let (ids, n) = (sim.particles().ids(), sim.particles().n_fluid());
    assert!(ids[..n].windows(2).any(|w| w[0] > w[1]), "the fluid is still in id order after reordering");
    let (plain, reordered) = (alone(dfsph_dam_break, 150), alone(dfsph_dam_break_reordered, 150));
    assert_eq!(reordered.1, plain.1, "clock (steps, time, dt; solver iterations, errors)");
    assert_eq!(reordered.0.len(), plain.0.len(), "particle count");
    for (a, b) in reordered.0.iter().zip(&plain.0) {
        assert_eq!(a, b, "particle {} differs", b[0]);
    }
}

#[test]
fn a_dam_break_with_dfsph_and_exclusions_on_two_and_three_ranks_is_bit_identical() {
    check_with_exclusions(dfsph_dam_break_excluding, 200, "DFSPH dam break with exclusions");
}

#[test]
fn accelerated_solvers_on_two_and_three_ranks_are_bit_identical() {
    check(|| accelerated_dam_break(false), 120, "DFSPH + Chebyshev dam break");
    check(|| accelerated_dam_break(true), 120, "IISPH + Chebyshev dam break");
    // with exclusions within the steps: the next step keeps its halo but the store is
    // rearranged (docs/distributed.md), and the solves (previous iterates included, sized to
    // the step's targets) run on the new arrangement
    check_with_exclusions(
        || with_speed_limit(accelerated_dam_break(false)),
        200,
        "DFSPH + Chebyshev dam break with exclusions",
    );
}

#[test]
fn a_dam_break_with_iisph_on_two_and_three_ranks_is_bit_identical() {
    check(iisph_dam_break, 250, "IISPH dam break");
    check_with_skin(iisph_dam_break, 150, "IISPH dam break, thinnest halo", 0.0);
}

#[test]
fn a_periodic_box_with_a_two_sweep_plugin_on_two_and_three_ranks_is_bit_identical() {
    check(stirred_box, 80, "stirred periodic box");
}

/// The test is not vacuous: a halo one sweep too thin (a plugin chaining two sweeps that
/// claims one) changes the result.
#[test]
fn a_halo_too_thin_for_a_plugin_breaks_the_identity() {
    struct OneSweep(AkinciSurfaceTension);
    impl Plugin<DVec2, WendlandC2> for OneSweep {
        fn name(&self) -> &'static str {
            "akinci claiming one sweep"
        }
        fn stage(&self) -> sph_physics::Stage {
            Plugin::<DVec2, WendlandC2>::stage(&self.0)
        }
        fn fields(&self) -> Vec<sph_physics::FieldUse> {
            Plugin::<DVec2, WendlandC2>::fields(&self.0)
        }
        fn init(&mut self, p: &mut Particles<DVec2>) -> Result<(), sph_core::FieldError> {
            Plugin::<DVec2, WendlandC2>::init(&mut self.0, p)
        }
        fn run(&mut self, ctx: &sph_physics::StepContext<'_, DVec2, WendlandC2>, p: &mut Particles<DVec2>) {
            self.0.run(ctx, p)
        }
    }
    fn thin() -> Sim {
        stirred_box_with(NeighborKind::Grid, Box::new(OneSweep(AkinciSurfaceTension::new(0.0728, 0.0))))
    }
    let reference = alone(thin, 20);
    let (state, _) = on_ranks(thin, 20, 2, SlabDecomposition::<ThreadComm>::SKIN);
    assert_ne!(state.0, reference.0, "a halo one support too thin went unnoticed");
}
