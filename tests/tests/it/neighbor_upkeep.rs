//! The neighbour-upkeep counter ([`sph_physics::PhaseTimes::neighbor_rebuilds`], reported by
//! `sph bench`): the grid rebuilds at every update; the stored list every `rebuild_every`
//! updates while no particle has moved half its skin since the last build, and as soon as any
//! particle has (Verlet-list bookkeeping, as in GPUSPH).

use glam::DVec2;
use sph_kernels::{SmoothingKernel, WendlandC2};
use sph_neighbors::NeighborKind;
use sph_physics::{IntegratorKind, Pipeline, Simulation, SimulationSetup, TimeStepControl};
use sph_tests::{lattice_2d, tait_water};

const DX: f64 = 0.01;
const DT: f64 = 1e-3;
const STEPS: usize = 20;

/// A 10 × 10 lattice moving at the uniform velocity `u`, with no forces, for `STEPS` fixed
/// kick–drift–kick steps; returns (rebuilds, rates evaluations).
fn count(neighbors: NeighborKind, u: f64) -> (u64, u64) {
    let mut particles = lattice_2d(10, 10, DX, 1000.0, 0.0);
    particles.fields_mut().v.iter_mut().for_each(|v| *v = DVec2::new(u, 0.0));
    let kernel = SmoothingKernel::new(WendlandC2, 1.3 * DX);
    let mut sim = Simulation::new(SimulationSetup {
        particles,
        search: neighbors.build::<DVec2>(kernel.support_radius(), None).unwrap(),
        pipeline: Pipeline::new(),
        kernel,
        material: tait_water(1000.0, 10.0),
        gravity: DVec2::ZERO,
        integrator: IntegratorKind::KickDriftKick,
        time_step: TimeStepControl::Fixed(DT),
    })
    .unwrap();
    for _ in 0..STEPS {
        sim.step().unwrap();
    }
    let t = sim.phase_times();
    (t.neighbor_rebuilds, t.evaluations)
}

#[test]
fn the_grid_rebuilds_every_update_and_the_stored_list_only_when_due() {
    let (grid, evaluations) = count(NeighborKind::Grid, 0.0);
    assert!(evaluations >= STEPS as u64, "{evaluations} evaluations for {STEPS} steps");
    // one update per evaluation (the constructor's included)
    assert_eq!(grid, evaluations, "grid: {grid} rebuilds, {evaluations} evaluations");
    let every = 5;
    let stored = NeighborKind::StoredList { skin: 0.2, rebuild_every: every };
    // at rest: a rebuild every 5th update
    let (resting, e) = count(stored, 0.0);
    assert_eq!(e, evaluations);
    assert_eq!(resting, grid.div_ceil(every as u64), "at rest: {resting} rebuilds of {grid} updates");
    // moving 2 × 10⁻³ m a step: half the skin (0.1 × 2.6 × 10⁻² m = 2.6 × 10⁻³ m) is passed
    // after two steps (4 × 10⁻³ m), so a rebuild every second update
    let (moving, _) = count(stored, 2.0);
    // moving 3 × 10⁻³ m a step: passed after every step
    let (fast, _) = count(stored, 3.0);
    println!("{evaluations} evaluations: grid {grid}, stored list at rest {resting}, moving {moving}, fast {fast}");
    assert_eq!(moving, grid.div_ceil(2), "moving: {moving} rebuilds of {grid} updates");
    assert_eq!(fast, grid, "fast: {fast} rebuilds of {grid} updates");
}
