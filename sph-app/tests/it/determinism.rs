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

/// The state hash of the scene `text` (file name `name`) after `steps` steps on `threads`.
fn final_hash(text: &str, name: &str, threads: usize, steps: u64) -> u64 {
    let scene = parse_scene(text, name).unwrap_or_else(|e| panic!("{e}"));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let opts = RunOptions { max_steps: Some(steps), ..Default::default() };
    let r = pool.install(|| run_scene(&scene, name, &opts)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.steps, steps);
    r.final_state.hash()
}

fn hash(neighbors: &str, reorder: &str, threads: usize) -> u64 {
    final_hash(&DAM.replace("NEIGHBORS", neighbors).replace("REORDER", reorder), "determinism.ron", threads, 60)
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

/// A small 3D f32 dam break (the benchmark scene at spacing 0.05): in 3D `f32` on an AVX-512
/// CPU the grid's screen, the stored list's sort, and the gathers of the fused sweep and the
/// Adami walls run in AVX-512 (`simd_screen.rs`, `simd_sort.rs`, `simd_gather.rs`), the
/// kd-tree in none of them.
const DAM_3D: &str = r#"Scene(
    name: "determinism-3d",
    dimension: 3,
    precision: F32,
    spacing: 0.05,
    kernel: WendlandC2,
    h_over_dx: 1.3,
    neighbors: NEIGHBORS,
    material: (rho0: 1000.0, expected_max_speed: Some(4.43)),
    gravity: [0.0, 0.0, -9.81],
    fluid: [Block(lo: [0.0, 0.0, 0.0], hi: [0.5, 0.5, 1.0], hydrostatic: true)],
    walls: [Tank(lo: [0.0, 0.0, 0.0], hi: [2.0, 0.5, 1.2], layers: 3, open_top: false)],
    physics: [Continuity(diffusion: Fourtakas(delta: 0.1)), EquationOfState, AdamiWall, PressureForce,
              ArtificialViscosity(alpha: 0.02), BodyForce],
    integrator: Verlet,
    end_time: 1.0,
)"#;

fn hash_3d(neighbors: &str, threads: usize) -> u64 {
    final_hash(&DAM_3D.replace("NEIGHBORS", neighbors), "determinism-3d.ron", threads, 40)
}

/// The SIMD paths give the portable paths' bits: the 3D f32 dam break ends in the same state
/// over the kd-tree (no SIMD path), the grid (the SIMD screen), the stored list (the screen,
/// the sort and the gathers; a skin and interval that make it rebuild), on 1 and 2 threads.
#[test]
fn the_3d_f32_state_hash_is_the_same_with_and_without_the_simd_paths() {
    let reference = hash_3d("KdTree", 1);
    for neighbors in ["Grid", "StoredList(skin: 0.1, rebuild_every: 7)", "Auto"] {
        for threads in [1, 2] {
            assert_eq!(hash_3d(neighbors, threads), reference, "{neighbors}, {threads} threads");
        }
    }
}

/// The same scene through the binary with the AVX-512 paths turned off
/// (`SPH_DISABLE_AVX512`, `sph_neighbors::cpu_has_avx512`) prints the same state hash as with
/// them (where the CPU has none, both runs take the portable paths).
#[test]
fn turning_the_avx512_paths_off_keeps_the_state_hash() {
    let dir = std::env::temp_dir().join(format!("sph-simd-off-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("dam3d.ron");
    std::fs::write(&scene, DAM_3D.replace("NEIGHBORS", "Auto")).unwrap();
    let hash = |disable: bool| {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_sph"));
        cmd.arg("run").arg(&scene).arg("--out").arg(dir.join(format!("out{disable}"))).arg("--force");
        cmd.args(["--end-time", "0.03", "--quiet", "--threads", "2"]);
        if disable {
            cmd.env("SPH_DISABLE_AVX512", "1");
        } else {
            cmd.env_remove("SPH_DISABLE_AVX512");
        }
        let out = cmd.output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let stdout = String::from_utf8(out.stdout).unwrap();
        stdout.lines().find_map(|l| l.strip_prefix("state hash: ").map(str::to_string)).expect("a state hash line")
    };
    assert_eq!(hash(true), hash(false));
    std::fs::remove_dir_all(&dir).ok();
}
