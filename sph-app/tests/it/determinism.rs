//! Determinism: the same scene gives a bit-identical final state — the same `state_hash` in
//! `run.json` — for 1 and 2 threads, for every neighbour strategy, and with Morton
//! reordering, because every neighbour sum is gathered per particle in id order.

use sph_app::build::parse_scene;
use sph_app::runner::{RunOptions, run_scene};

/// A small 2D dam break with every optional physics term a shipped scene uses on walls:
/// δ-SPH diffusion, Adami walls, viscosity; 60 steps of splash against the wall.
const DAM: &str = r#"Scene(
    name: "determinism",
    dimension: 2,
    spacing: 0.04,
    h_over_dx: 1.5,
    neighbors: NEIGHBORS,
    material: (rho0: 1000.0, expected_max_speed: Some(4.0)),
    gravity: [0.0, -9.81],
    fluid: [Block(lo: [0.0, 0.0], hi: [0.4, 0.8])],
    walls: [Tank(lo: [0.0, 0.0], hi: [1.2, 1.0])],
    physics: [Continuity(diffusion: Fourtakas(delta: 0.1)), EquationOfState, AdamiWall, PressureForce,
              ArtificialViscosity(alpha: 0.02), BodyForce],
    reorder_every: REORDER,
    end_time: 1.0,
)"#;

fn hash(neighbors: &str, reorder: &str, threads: usize) -> u64 {
    let text = DAM.replace("NEIGHBORS", neighbors).replace("REORDER", reorder);
    let scene = parse_scene(&text, "determinism.ron").unwrap_or_else(|e| panic!("{e}"));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let opts = RunOptions { max_steps: Some(60), ..Default::default() };
    let r = pool.install(|| run_scene(&scene, "determinism.ron", &opts)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.steps, 60);
    r.final_state.hash()
}

#[test]
fn the_state_hash_is_the_same_for_every_thread_count_and_neighbour_strategy() {
    let reference = hash("Grid", "None", 1);
    for neighbors in ["Grid", "KdTree", "StoredList()", "StoredList(skin: 0.3, rebuild_every: 5)", "BruteForce", "Auto"]
    {
        for threads in [1, 2] {
            for reorder in ["None", "Some(7)"] {
                assert_eq!(
                    hash(neighbors, reorder, threads),
                    reference,
                    "{neighbors}, {threads} threads, reorder_every {reorder}"
                );
            }
        }
    }
}
