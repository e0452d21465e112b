//! `mpirun -np N sph run` (the `mpi` feature; `.ci/run` installs Open MPI and runs these
//! with `cargo test --workspace --release --features sph-app/mpi --test it mpi::`): a coarse 3D dam
//! break on 1 process and on 2 and 3 MPI ranks writes the same state hash to `run.json`, and
//! the 2-rank run's last `.pvtu` frame reads back in VTK as one data set of every fluid
//! particle; the same dam break with DFSPH and probes of every kind writes the same state
//! hash and the same probe files on 1, 2 and 3 ranks.

use std::path::{Path, PathBuf};
use std::process::Command;

const SCENE: &str = r#"Scene(
    name: "mpi-dam-break-3d",
    dimension: 3,
    precision: F32,
    spacing: 0.04,
    kernel: WendlandC2,
    h_over_dx: 1.3,
    material: (rho0: 1000.0, expected_max_speed: Some(3.13), gamma: 7.0),
    gravity: [0.0, 0.0, -9.81],
    fluid: [Block(lo: [0.0, 0.0, 0.0], hi: [0.24, 0.2, 0.48], hydrostatic: true)],
    walls: [Tank(lo: [0.0, 0.0, 0.0], hi: [0.96, 0.2, 0.6], layers: 3, open_top: false)],
    physics: [
        Continuity(diffusion: Fourtakas(delta: 0.1)),
        EquationOfState,
        AdamiWall,
        PressureForce,
        ArtificialViscosity(alpha: 0.02),
        BodyForce,
    ],
    integrator: PredictorCorrector,
    end_time: 0.15,
    output: (interval: 0.05, format: Vtk),
)"#;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sph-mpi-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `sph run SCENE --out OUT` on `ranks` MPI ranks (0: no mpirun); run.json.
fn run(scene: &Path, ranks: usize) -> (PathBuf, serde_json::Value) {
    let name = scene.file_stem().unwrap().to_string_lossy();
    let out = dir(&format!("{name}-np{ranks}"));
    let sph = env!("CARGO_BIN_EXE_sph");
    let mut cmd = if ranks == 0 {
        Command::new(sph)
    } else {
        let mut c = Command::new("mpirun");
        c.args(["--allow-run-as-root", "--oversubscribe", "-np", &ranks.to_string(), sph]);
        c
    };
    let o = cmd
        .args(["run", &scene.display().to_string(), "--out", &out.display().to_string(), "--quiet", "--threads", "1"])
        .output()
        .expect("mpirun runs (is Open MPI installed? apt-get install openmpi-bin libopenmpi-dev)");
    assert!(
        o.status.success(),
        "{ranks} ranks failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    println!("{ranks} ranks: {}", String::from_utf8_lossy(&o.stdout));
    let json = std::fs::read(out.join("run.json")).expect("rank 0 writes run.json");
    (out, serde_json::from_slice(&json).unwrap())
}

#[test]
fn mpi_ranks_give_the_state_hash_of_one_process_and_a_pvtu_series() {
    let scene = std::env::temp_dir().join(format!("sph-mpi-{}.ron", std::process::id()));
    std::fs::write(&scene, SCENE).unwrap();
    let (_, alone) = run(&scene, 0);
    let hash = alone["state_hash"].as_str().unwrap().to_string();
    let fluid = alone["fluid_particles"].as_u64().unwrap();
    for ranks in [2, 3] {
        let (out, r) = run(&scene, ranks);
        assert_eq!(r["ranks"].as_u64(), Some(ranks as u64));
        assert_eq!(r["state_hash"].as_str().unwrap(), hash, "{ranks} ranks: state hash");
        assert_eq!(r["steps"], alone["steps"], "{ranks} ranks: steps");
        if ranks == 2 {
            let py = Command::new("python3")
                .arg("-c")
                .arg(
                    r#"
import sys, vtk
r = vtk.vtkXMLPUnstructuredGridReader()
r.SetFileName(sys.argv[1])
r.Update()
print(r.GetOutput().GetNumberOfPoints(), r.GetNumberOfPieces())
"#,
                )
                .arg(out.join("frame_00003.pvtu"))
                .output()
                .expect("python3 runs");
            assert!(py.status.success(), "{}", String::from_utf8_lossy(&py.stderr));
            let text = String::from_utf8_lossy(&py.stdout);
            let n: Vec<u64> = text.split_whitespace().map(|w| w.parse().unwrap()).collect();
            assert_eq!(n, vec![fluid, 2], "points and pieces of the last frame");
        }
    }
}

/// The dam break with DFSPH in place of the weakly-compressible pressure, and probes.
fn dfsph_scene() -> String {
    let physics = SCENE.find("    physics: [").unwrap();
    let end = SCENE.find("    integrator: PredictorCorrector,").unwrap();
    let mut text = SCENE[..physics].to_string();
    text.push_str(
        r#"    physics: [ArtificialViscosity(alpha: 0.02), BodyForce],
    pressure_solver: Dfsph(tolerances: (max_density_error: 5e-4)),
    time_step: Adaptive(cfl: 0.4, force: 0.25, viscous: 0.125),
    probes: [
        Line(name: "line", from: [0.0, 0.1, 0.04], to: [0.96, 0.1, 0.04], points: 25, fields: ["p", "v"]),
        WaterHeight(name: "height", at: [0.4, 0.1]),
        Front(name: "front"),
        WallForce(name: "wall_force"),
        Totals(name: "totals"),
        Solver(name: "solver"),
    ],
"#,
    );
    text.push_str(&SCENE[end..].replace(
        "output: (interval: 0.05, format: Vtk)",
        "output: (interval: 0.05, format: Vtk, probe_interval: 0.01)",
    ));
    text
}

#[test]
fn dfsph_and_probes_on_mpi_ranks_write_what_one_process_writes() {
    let scene = std::env::temp_dir().join(format!("sph-mpi-dfsph-{}.ron", std::process::id()));
    std::fs::write(&scene, dfsph_scene()).unwrap();
    let (out0, alone) = run(&scene, 0);
    let probes = ["line", "height", "front", "wall_force", "totals", "solver"];
    let read =
        |out: &Path, name: &str| std::fs::read_to_string(out.join("probes").join(format!("{name}.csv"))).unwrap();
    let solver = read(&out0, "solver");
    assert!(solver.lines().count() > 10, "{solver}");
    for ranks in [2, 3] {
        let (out, r) = run(&scene, ranks);
        assert_eq!(r["state_hash"], alone["state_hash"], "{ranks} ranks: state hash");
        assert_eq!(r["steps"], alone["steps"], "{ranks} ranks: steps");
        for name in probes {
            assert_eq!(read(&out, name), read(&out0, name), "{ranks} ranks: probe `{name}`");
        }
    }
}
