//! Guards and exclusion in `sph run`: each guard stops the run with a message naming the
//! particle, field, value, step and time, after writing a frame of the failed state and a
//! checkpoint of the last good one (exit code 1); particles that leave the domain or exceed
//! the speed limit are excluded, recorded and accounted for (mass in = mass out + excluded),
//! and a resumed run excludes exactly as the run done in one go.

use sph_app::build::{SceneError, parse_scene};
use sph_app::checkpoint;
use sph_app::runner::{RunOptions, RunResult, run_scene};
use sph_physics::ExclusionReason;
use std::path::PathBuf;
use std::process::ExitCode;

/// A small 2D dam break: 10 × 20 particles in a tank.
const DAM: &str = r#"Scene(
    name: "guards",
    dimension: 2,
    spacing: 0.05,
    h_over_dx: 1.5,
    material: (rho0: 1000.0, expected_max_speed: Some(4.0)),
    gravity: [0.0, -9.81],
    fluid: [Block(lo: [0.0, 0.0], hi: [0.5, 1.0])],
    walls: [Tank(lo: [0.0, 0.0], hi: [2.0, 1.5])],
    physics: [Continuity(diffusion: Fourtakas(delta: 0.1)), EquationOfState, AdamiWall, PressureForce,
              ArtificialViscosity(alpha: 0.02), BodyForce],
    end_time: 0.05,
    output: (interval: 0.01),
)"#;

/// A 10 × 10 block falling freely (no walls) out of a domain whose floor is at y = −0.2, with
/// a speed limit of 2.6 m/s: the lowest rows fall through the floor (t ≈ 0.21–0.26 s) before
/// the speed limit (g t = 2.6 at t = 0.265 s) takes the rest.
const FALL: &str = r#"Scene(
    name: "fall",
    dimension: 2,
    spacing: 0.05,
    h_over_dx: 1.5,
    domain: Some((lo: [-1.0, -0.2], hi: [1.5, 1.0])),
    guards: (max_speed: Some(2.6)),
    material: (rho0: 1000.0, c0: Some(40.0)),
    gravity: [0.0, -9.81],
    fluid: [Block(lo: [0.0, 0.0], hi: [0.5, 0.5], hydrostatic: false)],
    physics: [Continuity(diffusion: None), EquationOfState, PressureForce, ArtificialViscosity(alpha: 0.02),
              BodyForce],
    end_time: 0.3,
    output: (interval: 0.1),
)"#;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sph-guards-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(text: &str, opts: &RunOptions) -> Result<RunResult, SceneError> {
    let scene = parse_scene(text, "guards.ron").unwrap_or_else(|e| panic!("{e}"));
    run_scene(&scene, "guards.ron", opts)
}

fn in_dir(out: &std::path::Path) -> RunOptions {
    RunOptions { out_dir: Some(out.to_path_buf()), ..Default::default() }
}

/// A fixed step of 1 ms gives (c0 + |v|) dt / h = 40 × 1e-3 / 0.075 ≈ 0.53 at rest, and
/// 2 ms ≈ 1.07 > 1: the CFL guard stops the run on its first step. The failed state goes to
/// a frame, the last good state (t = 0, step 0) to the checkpoint.
#[test]
fn a_cfl_violation_stops_the_run_after_saving_the_last_good_state() {
    let out = dir("cfl");
    let text = DAM.replace("end_time: 0.05", "time_step: Fixed(0.002), end_time: 0.05");
    let err = run(&text, &in_dir(&out)).expect_err("the CFL guard fires").to_string();
    for part in ["guards.ron", "step 1, t = 0.002000 s", "CFL number", "above guards.max_cfl = 1", "fluid particle"] {
        assert!(err.contains(part), "`{part}` missing from: {err}");
    }
    assert!(err.contains("frame_00001.vtp") && err.contains("checkpoint.bin (t = 0.000000 s)"), "{err}");
    assert!(out.join("frame_00001.vtp").exists(), "a frame of the failed state");
    let ck = checkpoint::load(&out.join("checkpoint.bin")).unwrap();
    assert_eq!(ck.clock().0, 0.0, "the checkpoint holds the state before the failing step");
    assert_eq!(ck.clock().1, 0);
    // the same step at 1 ms is legal
    let ok = DAM.replace("end_time: 0.05", "time_step: Fixed(0.001), end_time: 0.003");
    assert!(run(&ok, &RunOptions::default()).is_ok());
    // and the program exits 1
    let file = out.join("cfl.ron");
    std::fs::write(&file, &text).unwrap();
    let o = out.join("cli");
    let code = sph_app::main_with_args(["sph", "run", file.to_str().unwrap(), "--quiet", "--out", o.to_str().unwrap()]);
    assert_eq!(code, ExitCode::from(1));
    assert!(o.join("checkpoint.bin").exists());
}

/// The density band and the time-step floor each stop the run with their own message: the
/// hydrostatic start has ρ up to ρ0 (1 + ρ0 g H / B) ≈ 1.0048 ρ0 at the floor, outside a
/// band ending at 1.001 ρ0 (checked before the first step); a floor of 1 s is above any
/// step the adaptive control chooses here (≈ 1e-4 s).
#[test]
fn the_density_band_and_the_time_step_floor_stop_the_run() {
    let band = DAM.replace("gravity:", "guards: (density_ratio: (0.5, 1.001)),\n    gravity:");
    let err = run(&band, &RunOptions::default()).expect_err("the density guard fires").to_string();
    for part in ["step 0, t = 0.000000 s", "fluid particle", "has rho = 1.00", "outside the allowed band", "5.0"] {
        assert!(err.contains(part), "`{part}` missing from: {err}");
    }
    let floor = DAM.replace("gravity:", "guards: (min_dt: Some(1.0)),\n    gravity:");
    let out = dir("floor");
    let err = run(&floor, &in_dir(&out)).expect_err("the time-step floor fires").to_string();
    for part in ["step 1, t = ", "the time-step control chose dt = ", "below the floor guards.min_dt = 1e0 s"] {
        assert!(err.contains(part), "`{part}` missing from: {err}");
    }
    assert!(out.join("checkpoint.bin").exists());
    // a bad guard value is a scene error naming the field
    let bad = DAM.replace("gravity:", "guards: (max_cfl: -1.0),\n    gravity:");
    let err = parse_scene(&bad, "bad.ron").unwrap_err().to_string();
    assert!(err.contains("bad.ron: field `guards.max_cfl`"), "{err}");
}

/// Particles falling through the domain's floor or past the speed limit are excluded, each
/// recorded once with its reason; the fluid mass left plus the excluded mass is the initial
/// mass (to round-off, 1e-12); `excluded.csv` and `run.json` list them; and a run resumed from
/// a checkpoint written after some exclusions ends bit-identical to the run done in one go,
/// with the same records.
#[test]
fn excluded_particles_are_recorded_accounted_for_and_resumed() {
    let out = dir("fall");
    let whole = run(FALL, &in_dir(&out)).unwrap_or_else(|e| panic!("{e}"));
    let ex = &whole.excluded;
    let by = |r: ExclusionReason| ex.iter().filter(|e| e.reason == r).count();
    let (outside, fast) = (by(ExclusionReason::OutsideDomain), by(ExclusionReason::TooFast));
    assert!(outside >= 10 && fast >= 10, "both reasons: {outside} outside, {fast} too fast");
    assert_eq!(outside + fast + whole.final_state.x.len(), 100, "every particle is in the store or excluded");
    let mut ids: Vec<u64> = ex.iter().map(|e| e.id).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), ex.len(), "each particle excluded once");
    for e in ex {
        match e.reason {
            ExclusionReason::OutsideDomain => assert!(e.x[1] < -0.2, "{e:?}"),
            ExclusionReason::TooFast => assert!((e.v[0].powi(2) + e.v[1].powi(2)).sqrt() > 2.6, "{e:?}"),
        }
    }
    let excluded_mass: f64 = ex.iter().map(|e| e.m).sum();
    let (m0, m1) = whole.mass;
    assert!(((m1 + excluded_mass) - m0).abs() <= 1e-12 * m0, "mass {m0} = {m1} + {excluded_mass}");
    let csv = std::fs::read_to_string(out.join("excluded.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + ex.len());
    assert!(csv.starts_with("id,step,time,reason,") && csv.contains(",outside_domain,") && csv.contains(",too_fast,"));

    // stop after the first exclusions, then resume
    let half = dir("fall-half");
    let first = run(FALL, &RunOptions { end_time: Some(0.24), ..in_dir(&half) }).unwrap();
    assert!(!first.excluded.is_empty() && first.excluded.len() < ex.len());
    let ck = checkpoint::load(&half.join("checkpoint.bin")).unwrap();
    let resumed = run(FALL, &RunOptions { resume: Some((half.join("checkpoint.bin"), ck)), ..in_dir(&half) }).unwrap();
    assert_eq!(resumed.excluded, whole.excluded, "the same exclusion records");
    assert_eq!(resumed.final_state.hash(), whole.final_state.hash(), "bit-identical final state");
    assert_eq!(resumed.steps, whole.steps);
    assert_eq!(std::fs::read_to_string(half.join("excluded.csv")).unwrap(), csv);
}

/// `sph run` reports the exclusions and the state hash in `run.json`.
#[test]
fn run_json_counts_the_excluded_particles_and_gives_the_state_hash() {
    let out = dir("json");
    let file = out.join("fall.ron");
    std::fs::write(&file, FALL).unwrap();
    let o = out.join("run");
    let code = sph_app::main_with_args(["sph", "run", file.to_str().unwrap(), "--quiet", "--out", o.to_str().unwrap()]);
    assert_eq!(code, ExitCode::SUCCESS);
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(o.join("run.json")).unwrap()).unwrap();
    let n = json["excluded_particles"].as_u64().unwrap();
    let reasons = &json["excluded_by_reason"];
    assert_eq!(n, reasons["outside_domain"].as_u64().unwrap() + reasons["too_fast"].as_u64().unwrap());
    assert!(n >= 20, "{json}");
    let (m0, m1, mx) = (
        json["mass_start"].as_f64().unwrap(),
        json["mass_end"].as_f64().unwrap(),
        json["excluded_mass"].as_f64().unwrap(),
    );
    assert!((m1 + mx - m0).abs() <= 1e-12 * m0);
    let hash = json["state_hash"].as_str().unwrap();
    assert_eq!(hash.len(), 16, "{hash}");
    assert!(hash.chars().all(|c| c.is_ascii_hexdigit()));
}

/// No fluid is a clear error naming the field; one and two particles run (nothing to
/// interact with, or one pair) without NaN, and a lone particle falls freely.
#[test]
fn zero_particles_are_an_error_one_and_two_run() {
    let base = r#"Scene(spacing: 0.1, material: (c0: Some(10.0)), gravity: [0.0, -9.81], fluid: [FLUID],
        physics: [SummationDensity, EquationOfState, PressureForce, ArtificialViscosity(alpha: 0.1), BodyForce],
        end_time: 0.2)"#;
    let err = parse_scene(&base.replace("FLUID", ""), "zero.ron").unwrap_err().to_string();
    assert!(err.contains("zero.ron: field `fluid`") && err.contains("at least one"), "{err}");
    for (fluid, n) in [("Block(lo: [0.0, 0.0], hi: [0.1, 0.1])", 1), ("Block(lo: [0.0, 0.0], hi: [0.2, 0.1])", 2)] {
        let r = run(&base.replace("FLUID", fluid), &RunOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let s = &r.final_state;
        assert_eq!(s.x.len(), n);
        assert!(s.x.iter().chain(&s.v).flatten().chain(&s.rho).chain(&s.p).all(|v| v.is_finite()));
        let t = r.sim_time;
        // a lone particle: y = 0.05 − g t²/2 (the summation density has no neighbour to push it)
        if n == 1 {
            assert!((s.x[0][1] - (0.05 - 0.5 * 9.81 * t * t)).abs() < 1e-12, "{:?} at t = {t}", s.x[0]);
        }
    }
}

/// Settings at the extremes either run to their end with every value finite or stop with a
/// guard's message — never a panic, never NaN output: a very stiff fluid (c0 = 2000 m/s, 50×
/// the flow speed, so dt ≈ 1e-5 s), a tiny fixed step (1e-7 s), a very viscous fluid
/// (ν = 1 m²/s: honey is 1e-2, so the viscous step limit rules), an inviscid one (no
/// viscosity term at all), and an unstable fixed step at CFL 0.9 run for 300 steps.
#[test]
fn stiff_viscous_and_inviscid_extremes_run_or_stop_with_a_guard() {
    let viscous = DAM.replace("ArtificialViscosity(alpha: 0.02)", "LaminarViscosity(form: Morris)");
    let cases = [
        ("stiff", DAM.replace("expected_max_speed: Some(4.0)", "c0: Some(2000.0)")),
        ("tiny fixed step", DAM.replace("end_time: 0.05", "time_step: Fixed(1e-7), end_time: 0.05")),
        ("very viscous", viscous.replace("expected_max_speed: Some(4.0)", "expected_max_speed: Some(4.0), nu: 1.0")),
        ("inviscid", DAM.replace("ArtificialViscosity(alpha: 0.02),", "")),
        ("CFL 0.9", DAM.replace("end_time: 0.05", "time_step: Fixed(0.0017), end_time: 1.0")),
    ];
    for (what, text) in cases {
        let out = dir(&what.replace(' ', "-"));
        match run(&text, &RunOptions { max_steps: Some(300), ..in_dir(&out) }) {
            Ok(r) => {
                let s = &r.final_state;
                let values = s.x.iter().chain(&s.v).flatten().chain(&s.rho).chain(&s.p);
                assert!(values.into_iter().all(|v| v.is_finite()), "{what}: a non-finite value in the output");
                assert!(r.steps > 0, "{what}");
                println!("{what}: ran {} steps to t = {:.3e} s", r.steps, r.sim_time);
            }
            Err(SceneError::Failed { source, .. }) => {
                assert!(matches!(*source, sph_physics::SimError::Guard { .. }), "{what}: {source}");
                println!("{what}: stopped by a guard: {source}");
            }
            Err(e) => panic!("{what}: {e}"),
        }
    }
}

/// A scene's name (the default run folder `runs/NAME`) and its probes' names (files in
/// `OUT/probes/`) cannot climb out of the run folder.
#[test]
fn names_cannot_escape_the_run_folder() {
    for name in ["../../etc/evil", "/abs", "a/b", "..", ".hidden", "a\\\\b"] {
        let text = DAM.replace("name: \"guards\"", &format!("name: \"{name}\""));
        let err = parse_scene(&text, "n.ron").expect_err(name).to_string();
        assert!(err.contains("field `name`") && err.contains("plain file name"), "{name}: {err}");
    }
    for name in ["../x", "/abs", "a.b"] {
        let text = DAM.replace("end_time: 0.05", &format!("end_time: 0.05, probes: [Totals(name: \"{name}\")]"));
        let err = parse_scene(&text, "n.ron").expect_err(name).to_string();
        assert!(err.contains("probes[0].name"), "{name}: {err}");
    }
    assert!(parse_scene(&DAM.replace("name: \"guards\"", "name: \"dam break 2.b\""), "n.ron").is_ok());
}
