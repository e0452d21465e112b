//! The VTK frames read back with VTK itself (the `vtk` Python package, which `.ci/run`
//! installs): a run of a small heated tank writes `.vtp` frames, `walls.vtp` and `run.pvd`;
//! VTK's own XML reader must find every fluid particle of the last frame with the exact
//! (binary, bit-for-bit) position, density, pressure and temperature of the run's final
//! state, the temperature field among the point data, the walls' point count, and the
//! collection must list every frame with increasing times.

use sph_app::build::parse_scene;
use sph_app::runner::{RunOptions, run_scene};
use std::process::Command;

const SCENE: &str = r#"Scene(
    name: "vtk-readback",
    dimension: 2,
    precision: F64,
    spacing: 0.02,
    kernel: WendlandC2,
    h_over_dx: 1.5,
    material: (rho0: 1000.0, c0: Some(10.0)),
    fluid: [Block(lo: [0.0, 0.0], hi: [0.4, 0.2], temperature: Some(350.0))],
    walls: [Tank(lo: [0.0, 0.0], hi: [0.4, 0.4], layers: 3, temperature: Some(300.0))],
    physics: [
        Continuity(diffusion: MolteniColagrossi(delta: 0.1)),
        EquationOfState,
        AdamiWall,
        PressureForce,
        ArtificialViscosity(alpha: 0.05),
        BodyForce,
        HeatConduction,
    ],
    end_time: 0.03,
    output: (interval: 0.01, format: Vtk),
)"#;

const READER: &str = r#"
import json, sys, os
import xml.etree.ElementTree as ET
import vtk
from vtk.util.numpy_support import vtk_to_numpy
out = sys.argv[1]
sets = ET.parse(os.path.join(out, "run.pvd")).getroot().find("Collection").findall("DataSet")
times = [float(d.get("timestep")) for d in sets]
files = [d.get("file") for d in sets]
def read(name):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(os.path.join(out, name))
    r.Update()
    return r.GetOutput()
last = read(files[-1])
pd = last.GetPointData()
arr = lambda n: vtk_to_numpy(pd.GetArray(n)).tolist()
pts = vtk_to_numpy(last.GetPoints().GetData()).tolist()
print(json.dumps({
    "times": times,
    "all_exist": all(os.path.exists(os.path.join(out, f)) for f in files),
    "points": last.GetNumberOfPoints(),
    "verts": last.GetNumberOfVerts(),
    "arrays": [pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())],
    "x": pts, "rho": arr("rho"), "p": arr("p"), "T": arr("temperature"),
    "time_value": vtk_to_numpy(last.GetFieldData().GetArray("TimeValue")).tolist()[0],
    "walls": read("walls.vtp").GetNumberOfPoints(),
}))
"#;

#[test]
fn vtk_reads_back_the_frames() {
    let out = std::env::temp_dir().join(format!("sph-vtk-readback-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    let scene = parse_scene(SCENE, "vtk.ron").unwrap_or_else(|e| panic!("{e}"));
    let opts = RunOptions { out_dir: Some(out.clone()), ..Default::default() };
    let r = run_scene(&scene, "vtk.ron", &opts).unwrap_or_else(|e| panic!("{e}"));
    let script = out.join("read.py");
    std::fs::write(&script, READER).unwrap();
    let py = Command::new("python3").arg(&script).arg(&out).output().expect("python3 runs");
    assert!(
        py.status.success(),
        "VTK could not read the frames (is the `vtk` Python package installed? `pip install vtk`): {}",
        String::from_utf8_lossy(&py.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&py.stdout).expect("the reader prints JSON");
    let s = &r.final_state;
    let n = s.x.len();
    assert!(v["all_exist"].as_bool().unwrap(), "the collection lists a missing file");
    let times: Vec<f64> = v["times"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect();
    assert_eq!(times.len(), 4, "frames at t = 0, 0.01, 0.02 and the end: {times:?}");
    assert!(times.windows(2).all(|w| w[1] > w[0]), "times not increasing: {times:?}");
    assert_eq!(v["time_value"].as_f64().unwrap(), r.sim_time);
    assert_eq!(v["points"].as_u64().unwrap() as usize, n);
    assert_eq!(v["verts"].as_u64().unwrap() as usize, n);
    assert_eq!(v["walls"].as_u64().unwrap() as usize, r.boundary);
    let arrays: Vec<&str> = v["arrays"].as_array().unwrap().iter().map(|a| a.as_str().unwrap()).collect();
    for name in ["id", "velocity", "rho", "p", "mass", "temperature", "conductivity", "heat_capacity"] {
        assert!(arrays.contains(&name), "point data lacks `{name}`: {arrays:?}");
    }
    let col = |k: &str| -> Vec<f64> { v[k].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect() };
    assert_eq!(col("rho"), s.rho, "density differs");
    assert_eq!(col("p"), s.p, "pressure differs");
    assert_eq!(col("T"), s.temperature, "temperature differs");
    assert!(s.temperature.iter().any(|&t| t < 350.0), "no heat left the fluid: the test would not see T");
    for (i, x) in v["x"].as_array().unwrap().iter().enumerate() {
        let x: Vec<f64> = x.as_array().unwrap().iter().map(|c| c.as_f64().unwrap()).collect();
        assert_eq!(x, s.x[i].to_vec(), "position of particle {i}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
