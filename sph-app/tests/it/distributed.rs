//! `sph run` across ranks, with the ranks as threads ([`sph_app::distributed::with_comm`]
//! over [`ThreadComm`]: the decomposition, the messages and the output of an `mpirun` run,
//! without MPI; `.ci/run` also runs a coarse 3D dam break under `mpirun -np 2` and `-np 3`,
//! `mpi.rs`):
//! - the state hash of a heated 2D tank (continuity, Adami walls, heat conduction) on 2 and 3
//!   ranks equals the single-process run's;
//! - each frame is one `.vtu` piece per rank and a `.pvtu` that VTK's parallel reader opens
//!   as one data set holding every fluid particle once, with the run's final positions,
//!   densities and temperatures bit for bit; `run.pvd` lists the `.pvtu` files;
//! - a checkpoint written by 2 ranks resumes on 3 ranks, and in one process, to the same
//!   final state as the run done in one go;
//! - every kind of probe writes on 2 and 3 ranks the CSV text of one process.

use sph_app::build::parse_scene;
use sph_app::checkpoint;
use sph_app::distributed::with_comm;
use sph_app::runner::{RunOptions, RunResult, run_scene};
use sph_physics::distributed::ThreadComm;
use std::path::{Path, PathBuf};
use std::process::Command;

const SCENE: &str = r#"Scene(
    name: "ranks",
    dimension: 2,
    precision: F64,
    spacing: 0.02,
    kernel: WendlandC2,
    h_over_dx: 1.5,
    material: (rho0: 1000.0, c0: Some(15.0)),
    fluid: [Block(lo: [0.0, 0.0], hi: [0.3, 0.3], temperature: Some(350.0))],
    walls: [Tank(lo: [0.0, 0.0], hi: [0.9, 0.4], layers: 3, temperature: Some(300.0))],
    physics: [
        Continuity(diffusion: MolteniColagrossi(delta: 0.1)),
        EquationOfState,
        AdamiWall,
        PressureForce,
        ArtificialViscosity(alpha: 0.05),
        BodyForce,
        HeatConduction,
    ],
    integrator: PredictorCorrector,
    end_time: 0.1,
    output: (interval: 0.025, format: Vtk),
)"#;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sph-ranks-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn opts(out: Option<&Path>, end_time: Option<f64>, resume: Option<&Path>) -> RunOptions {
    RunOptions {
        out_dir: out.map(Path::to_path_buf),
        end_time,
        resume: resume.map(|p| (p.to_path_buf(), checkpoint::load(p).unwrap_or_else(|e| panic!("{e}")))),
        ..Default::default()
    }
}

/// The scene on `ranks` thread ranks; rank 0's result.
fn on_ranks(ranks: usize, make: impl Fn() -> RunOptions + Sync) -> RunResult {
    let scene = parse_scene(SCENE, "ranks.ron").unwrap_or_else(|e| panic!("{e}"));
    let results: Vec<RunResult> = std::thread::scope(|s| {
        let handles: Vec<_> = ThreadComm::world(ranks)
            .into_iter()
            .map(|comm| {
                let (scene, make) = (&scene, &make);
                s.spawn(move || {
                    with_comm(Box::new(comm), || run_scene(scene, "ranks.ron", &make()))
                        .unwrap_or_else(|e| panic!("{e}"))
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    results.into_iter().next().unwrap()
}

fn alone(o: RunOptions) -> RunResult {
    let scene = parse_scene(SCENE, "ranks.ron").unwrap_or_else(|e| panic!("{e}"));
    run_scene(&scene, "ranks.ron", &o).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn two_and_three_ranks_give_the_state_hash_of_one_process() {
    let reference = alone(opts(None, None, None));
    for ranks in [2, 3] {
        let r = on_ranks(ranks, || opts(None, None, None));
        assert_eq!(r.steps, reference.steps, "{ranks} ranks: steps");
        assert_eq!(r.final_state.ids.len(), reference.final_state.ids.len(), "{ranks} ranks: fluid particles");
        assert_eq!(r.final_state.hash(), reference.final_state.hash(), "{ranks} ranks: state hash");
        let (n, h) = r.ranks.expect("a distributed run reports its ranks");
        assert_eq!(n, ranks);
        assert!(h.refreshes > 0 && h.copies > 0, "{h:?}");
        // the gauges are global: the same front as one process
        let front = |r: &RunResult| r.gauges.iter().map(|g| g.front_x.to_bits()).collect::<Vec<_>>();
        assert_eq!(front(&r), front(&reference), "{ranks} ranks: front gauge");
    }
}

const READER: &str = r#"
import json, sys, os
import xml.etree.ElementTree as ET
import vtk
from vtk.util.numpy_support import vtk_to_numpy
out = sys.argv[1]
sets = ET.parse(os.path.join(out, "run.pvd")).getroot().find("Collection").findall("DataSet")
files = [d.get("file") for d in sets]
r = vtk.vtkXMLPUnstructuredGridReader()
r.SetFileName(os.path.join(out, files[-1]))
r.Update()
g = r.GetOutput()
pd = g.GetPointData()
arr = lambda n: vtk_to_numpy(pd.GetArray(n)).tolist()
print(json.dumps({
    "files": files,
    "points": g.GetNumberOfPoints(),
    "cells": g.GetNumberOfCells(),
    "id": arr("id"),
    "x": vtk_to_numpy(g.GetPoints().GetData()).tolist(),
    "rho": arr("rho"),
    "T": arr("temperature"),
}))
"#;

#[test]
fn vtk_reads_a_two_rank_frame_back_as_one_data_set() {
    let out = dir("pvtu");
    let r = on_ranks(2, || opts(Some(&out), None, None));
    for f in ["frame_00004.pvtu", "frame_00004_0.vtu", "frame_00004_1.vtu", "run.pvd", "walls.vtp"] {
        assert!(out.join(f).exists(), "{f} is missing");
    }
    let script = out.join("read.py");
    std::fs::write(&script, READER).unwrap();
    let py = Command::new("python3").arg(&script).arg(&out).output().expect("python3 runs");
    assert!(py.status.success(), "VTK could not read the .pvtu: {}", String::from_utf8_lossy(&py.stderr));
    let v: serde_json::Value = serde_json::from_slice(&py.stdout).unwrap();
    let files: Vec<String> = serde_json::from_value(v["files"].clone()).unwrap();
    assert_eq!(files.len(), 5, "frames at t = 0, 0.025, …, 0.1");
    assert!(files.iter().all(|f| f.ends_with(".pvtu")), "{files:?}");
    let s = &r.final_state;
    assert_eq!(v["points"].as_u64().unwrap() as usize, s.ids.len(), "every fluid particle, once");
    assert_eq!(v["cells"].as_u64().unwrap() as usize, s.ids.len());
    let ids: Vec<u64> = serde_json::from_value(v["id"].clone()).unwrap();
    let mut sorted = ids.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, s.ids, "the pieces hold every fluid particle exactly once");
    let x: Vec<[f64; 3]> = serde_json::from_value(v["x"].clone()).unwrap();
    let rho: Vec<f64> = serde_json::from_value(v["rho"].clone()).unwrap();
    let t: Vec<f64> = serde_json::from_value(v["T"].clone()).unwrap();
    for (k, id) in ids.iter().enumerate() {
        let i = s.ids.binary_search(id).unwrap_or_else(|_| panic!("id {id} is not a fluid particle"));
        assert_eq!(x[k], s.x[i], "particle {id}: position");
        assert_eq!(rho[k].to_bits(), s.rho[i].to_bits(), "particle {id}: density");
        assert_eq!(t[k].to_bits(), s.temperature[i].to_bits(), "particle {id}: temperature");
    }
}

#[test]
fn a_checkpoint_of_two_ranks_resumes_on_three_and_in_one_process() {
    let reference = alone(opts(None, None, None));
    let out = dir("resume");
    let half = on_ranks(2, || opts(Some(&out), Some(0.05), None));
    assert!(half.sim_time < reference.sim_time);
    let ck = out.join("checkpoint.bin");
    let on_three = on_ranks(3, || opts(None, None, Some(&ck)));
    assert_eq!(on_three.final_state.hash(), reference.final_state.hash(), "resumed on 3 ranks");
    assert_eq!(on_three.steps, reference.steps);
    let in_one = alone(opts(None, None, Some(&ck)));
    assert_eq!(in_one.final_state.hash(), reference.final_state.hash(), "resumed in one process");
}

/// Probes across ranks write what one process writes, bit for bit: points and a line
/// crossing the cuts interpolated by their owners, water heights on either side, the front,
/// the wall force and the totals summed exactly over the ranks.
#[test]
fn probes_across_ranks_write_the_samples_of_one_process() {
    // the column collapses under gravity (the heated tank alone is at rest)
    let text = SCENE.replace(
        "    integrator: PredictorCorrector,",
        "    gravity: [0.0, -9.81],\n    integrator: PredictorCorrector,",
    );
    let text = text.replace(
        "    output: (interval: 0.025, format: Vtk),",
        r#"    output: (interval: 0.025, format: Vtk, probe_interval: 0.01),
    probes: [
        Point(name: "point", at: [0.1, 0.05], fields: ["p", "rho", "v", "temperature"]),
        Line(name: "line", from: [0.0, 0.02], to: [0.9, 0.02], points: 31, fields: ["p", "v"]),
        WaterHeight(name: "height_left", at: [0.05]),
        WaterHeight(name: "height_right", at: [0.5]),
        Front(name: "front"),
        WallForce(name: "wall_force"),
        Totals(name: "totals"),
    ],"#,
    );
    let scene = parse_scene(&text, "probes.ron").unwrap_or_else(|e| panic!("{e}"));
    let reference = run_scene(&scene, "probes.ron", &RunOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(reference.probes.len(), 7);
    // the samples are not trivial: the line finds pressure in the water and none beyond it,
    // the front moves right
    let probe = |name: &str| &reference.probes.iter().find(|(n, _)| n == name).unwrap().1;
    let pressures: Vec<f64> =
        probe("line").lines().skip(1).map(|l| l.split(',').nth(4).unwrap().parse().unwrap()).collect();
    assert!(pressures.iter().any(|p| *p > 1000.0) && pressures.iter().any(|p| p.is_nan()), "{}", probe("line"));
    let front: Vec<f64> =
        probe("front").lines().skip(1).map(|l| l.split(',').nth(1).unwrap().parse().unwrap()).collect();
    assert!(front.last().unwrap() > &(front[0] + 0.05), "{}", probe("front"));
    for ranks in [2, 3] {
        let results: Vec<_> = std::thread::scope(|s| {
            let handles: Vec<_> = ThreadComm::world(ranks)
                .into_iter()
                .map(|comm| {
                    let scene = &scene;
                    s.spawn(move || {
                        with_comm(Box::new(comm), || run_scene(scene, "probes.ron", &RunOptions::default()))
                            .unwrap_or_else(|e| panic!("{e}"))
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        let r = &results[0];
        assert_eq!(r.final_state.hash(), reference.final_state.hash(), "{ranks} ranks: state hash");
        for ((name, got), (_, want)) in r.probes.iter().zip(&reference.probes) {
            assert_eq!(got, want, "{ranks} ranks: probe `{name}`");
        }
    }
}
