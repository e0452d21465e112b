//! `sph bench` and the `Auto` neighbour choice: Auto picks the stored list within its memory
//! budget and the grid beyond it, and either way the run ends in exactly the state of the
//! grid run (every strategy gives the same lists in the same order); `sph bench --format
//! json` prints the documented keys, rescales to the requested particle count, and refuses
//! a bad strategy with exit code 2; `Auto` gives the stored list the skin of the solver's
//! steps.

use sph_app::build::parse_scene;
use sph_app::commands::scene::EXAMPLES;
use sph_app::runner::{AlternatePools, RunOptions, run_scene};
use sph_app::scene::{PressureSolverSpec, SolverChoice};
use sph_neighbors::{AUTO_STORED_LIST, AUTO_STORED_LIST_ACOUSTIC, NeighborKind, StepSize};
use std::process::Command;

#[test]
fn auto_picks_by_memory_and_changes_nothing_but_speed() {
    let text = EXAMPLES.iter().find(|(n, _, _)| *n == "dam-break-2d").unwrap().2;
    let mut s = parse_scene(text, "dam_break_2d.ron").unwrap();
    assert_eq!(s.neighbors, NeighborKind::Auto, "the shipped scenes choose automatically");
    s.spacing = 0.05;
    s.output.format = sph_app::scene::OutputFormat::None;
    s.probes.clear();
    let opts = RunOptions { max_steps: Some(40), ..Default::default() };
    let auto = run_scene(&s, "auto", &opts).unwrap();
    assert_eq!(auto.neighbor_strategy, "stored_list");
    assert_eq!(auto.steps, 40);
    s.neighbors = NeighborKind::Grid;
    let grid = run_scene(&s, "grid", &opts).unwrap();
    assert_eq!(grid.neighbor_strategy, "grid");
    assert!(auto.final_state.x == grid.final_state.x && auto.final_state.rho == grid.final_state.rho);
    assert!(auto.mean_neighbors > 10.0 && auto.mean_neighbors == grid.mean_neighbors);
    // a budget below the lists' estimate falls back to the grid
    s.neighbors = NeighborKind::AutoWithin { memory_budget_mb: 0.01 };
    assert_eq!(run_scene(&s, "small budget", &opts).unwrap().neighbor_strategy, "grid");
}

#[test]
fn bench_prints_the_documented_json() {
    let out = Command::new(env!("CARGO_BIN_EXE_sph"))
        .args(["bench", "--particles", "3000", "--steps", "3", "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "particles",
        "steps",
        "sim_time",
        "wall_s",
        "particle_steps_per_s",
        "peak_rss_bytes",
        "neighbor_bytes",
        "neighbor_rebuilds",
        "phases",
    ] {
        assert!(j.get(key).is_some(), "missing `{key}` in {j}");
    }
    let n = j["particles"].as_u64().unwrap() as f64;
    assert!((n / 3000.0 - 1.0).abs() < 0.1, "asked for 3000 fluid particles, got {n}");
    assert_eq!(j["steps"], 3);
    assert!(j["particle_steps_per_s"].as_f64().unwrap() > 0.0);
    assert!(
        j["phases"]["neighbors"].as_f64().is_some()
            && j["phases"]["continuity_density+pressure_force+artificial_viscosity"].as_f64().is_some()
    );
    let bad = Command::new(env!("CARGO_BIN_EXE_sph")).args(["bench", "--neighbors", "Gird"]).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("valid: Grid"));
}

#[test]
fn bench_overrides_the_kernel_and_h_over_dx() {
    let bench = |extra: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_sph"))
            .args(["bench", "--particles", "3000", "--steps", "2", "--format", "json"])
            .args(extra)
            .output()
            .unwrap();
        (out.status.code(), out.stdout, String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let json = |stdout: &[u8]| serde_json::from_slice::<serde_json::Value>(stdout).unwrap();
    let (code, out, err) = bench(&[]);
    assert_eq!(code, Some(0), "{err}");
    let scene = json(&out);
    assert_eq!((scene["kernel"].as_str(), scene["h_over_dx"].as_f64()), (Some("WendlandC2"), Some(1.3)));
    let (code, out, err) = bench(&["--kernel", "CubicSpline", "--h-over-dx", "1.0"]);
    assert_eq!(code, Some(0), "{err}");
    let knobs = json(&out);
    assert_eq!((knobs["kernel"].as_str(), knobs["h_over_dx"].as_f64()), (Some("CubicSpline"), Some(1.0)));
    // the same support 2h over a spacing 1.3x smaller in h: (1/1.3)^3 = 0.46 of the
    // neighbours in the bulk, fewer near the surface
    let ratio = knobs["mean_neighbors"].as_f64().unwrap() / scene["mean_neighbors"].as_f64().unwrap();
    assert!((0.3..0.6).contains(&ratio), "mean neighbours at h/dx 1.0 over 1.3: {ratio}");
    let (code, _, err) = bench(&["--h-over-dx", "0.5"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("h_over_dx"), "{err}");
    let (code, _, err) = bench(&["--kernel", "Wendland"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("valid: CubicSpline"), "{err}");
}

#[test]
fn auto_gives_the_stored_list_the_skin_of_the_solver_steps() {
    // WCSPH's acoustic steps move a particle little a step: a thin skin (docs/performance.md,
    // "The stored list's skin on the benchmark scene"); the implicit solvers keep 20%
    let mut s = parse_scene(include_str!("../../../scenes/dam_break_3d.ron"), "dam_break_3d.ron").unwrap();
    let resolve = |s: &sph_app::scene::Scene| {
        NeighborKind::Auto.resolve(31_250, 3, s.spacing, 2.6 * s.spacing, s.pressure_solver.step_size()).0
    };
    assert_eq!(resolve(&s), AUTO_STORED_LIST_ACOUSTIC);
    for solver in [SolverChoice::Dfsph, SolverChoice::Iisph] {
        s.use_pressure_solver(PressureSolverSpec::of(solver));
        assert_eq!(s.pressure_solver.step_size(), StepSize::Flow);
        assert_eq!(resolve(&s), AUTO_STORED_LIST, "{solver:?}");
    }
}

/// `--alternate-threads 1,2`: the steps go A B B A … to a pool of 1 and one of 2 threads, each
/// pool's steps are timed apart (each with the host's witness), and the run ends in exactly the state of a run on the
/// global pool (sums in id order whatever the threads); a pool of 0 threads is refused.
#[test]
fn alternated_threads_split_the_steps_and_change_no_bit() {
    let text = EXAMPLES.iter().find(|(n, _, _)| *n == "dam-break-2d").unwrap().2;
    let mut s = parse_scene(text, "dam_break_2d.ron").unwrap();
    s.spacing = 0.05;
    s.output.format = sph_app::scene::OutputFormat::None;
    s.probes.clear();
    let plain = run_scene(&s, "plain", &RunOptions { max_steps: Some(9), ..Default::default() }).unwrap();
    assert!(plain.alternated.is_empty());
    let pools = AlternatePools::new(&[1, 2]).unwrap();
    let opts = RunOptions { max_steps: Some(9), alternate_threads: Some(pools), ..Default::default() };
    let alt = run_scene(&s, "alternated", &opts).unwrap();
    assert_eq!(alt.steps, 9);
    assert_eq!(alt.final_state.x, plain.final_state.x);
    assert_eq!(alt.final_state.rho, plain.final_state.rho);
    let [one, two] = &alt.alternated[..] else { panic!("two pools, got {:?}", alt.alternated) };
    // rounds 0 1 | 1 0 | 0 1 | 1 0 | 0: five steps on the first pool, four on the second
    assert_eq!((one.threads, one.steps(), two.threads, two.steps()), (1, 5, 2, 4));
    assert_eq!((one.each_step_s.len(), two.each_step_s.len()), (5, 4));
    assert!((one.each_step_s.iter().sum::<f64>() - one.step_s()).abs() < 1e-9);
    // each pool's phases are its steps' share of the run's
    for (name, total) in &alt.phases {
        let split: f64 = alt.alternated.iter().map(|a| a.phases.iter().find(|(n, _)| n == name).unwrap().1).sum();
        assert!((split - total).abs() <= 1e-6 * total.max(1e-3), "{name}: {split} s split, {total} s in all");
    }
    assert!(two.speedup_over(one).is_some_and(|s| s.of_means > 0.0 && s.median_of_rounds > 0.0));
    // every step has its witness of the host, and the step with the pool's fastest witness
    // passes it
    for a in [one, two] {
        assert_eq!(a.each_witness_s.len(), a.each_step_s.len());
        assert!(a.each_witness_s.iter().all(|w| w.is_finite() && *w > 0.0), "{:?}", a.each_witness_s);
        let fastest = (0..a.each_witness_s.len()).min_by(|&i, &k| a.each_witness_s[i].total_cmp(&a.each_witness_s[k]));
        assert!(fastest.is_some_and(|r| a.passes(r)));
        assert!(!a.passes(a.each_witness_s.len()), "no witness, no pass");
        assert_eq!(a.each_burns_per_s.len(), a.each_step_s.len());
        // a pool of t threads gets through at most t burns in the slowest one's time
        for (rate, w) in a.each_burns_per_s.iter().zip(&a.each_witness_s) {
            assert!(rate.is_finite() && *rate > 0.0, "{:?}", a.each_burns_per_s);
            assert!(*rate * w >= 0.999, "{rate} burns/s against a slowest burn of {w} s");
        }
    }
    // the passed rounds, counted here from the witnesses: a step passes when its witness is
    // within PASS_WITHIN of the fastest of its pool's
    let pass =
        |w: &[f64], r: usize| w[r] <= sph_app::runner::PASS_WITHIN * w.iter().copied().fold(f64::INFINITY, f64::min);
    let s = two.speedup_over(one).unwrap();
    let passed = (0..4).filter(|&r| pass(&one.each_witness_s, r) && pass(&two.each_witness_s, r)).count();
    assert_eq!(s.passed_rounds, passed);
    assert_eq!(s.median_of_passed_rounds.is_some(), s.passed_rounds > 0);
    let out = Command::new(env!("CARGO_BIN_EXE_sph"))
        .args(["bench", "--particles", "2000", "--steps", "4", "--alternate-threads", "1,2", "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pools = j["alternated_threads"].as_array().unwrap();
    assert_eq!(pools.len(), 2);
    assert_eq!((pools[0]["threads"].clone(), pools[1]["steps"].clone()), (1.into(), 2.into()));
    assert!(pools[1]["speedup_median_of_rounds"].as_f64().is_some_and(|x| x > 0.0));
    assert_eq!(pools[1]["each_witness_s"].as_array().map(Vec::len), Some(2));
    let floats = |p: usize, key: &str| -> Vec<f64> {
        pools[p][key].as_array().unwrap().iter().map(|w| w.as_f64().unwrap()).collect()
    };
    let (w1, w2) = (floats(0, "each_witness_s"), floats(1, "each_witness_s"));
    let passed = (0..2).filter(|&r| pass(&w1, r) && pass(&w2, r)).count() as u64;
    assert_eq!(pools[1]["passed_rounds"].as_u64(), Some(passed));
    // the host's ceiling and the share of it, from the JSON's own rates and steps
    let (r1, r2, t1, t2) = (
        floats(0, "each_burns_per_s"),
        floats(1, "each_burns_per_s"),
        floats(0, "each_step_s"),
        floats(1, "each_step_s"),
    );
    assert_eq!((r1.len(), r2.len()), (2, 2));
    let median2 = |f: &dyn Fn(usize) -> f64| 0.5 * (f(0) + f(1));
    let ceiling = median2(&|r| r2[r] / r1[r]);
    let share = median2(&|r| (t1[r] / t2[r]) / (r2[r] / r1[r]));
    let near = |key: &str, want: f64| pools[1][key].as_f64().is_some_and(|x| (x - want).abs() <= 1e-12 * want);
    assert!(near("host_ceiling_median_of_rounds", ceiling), "{}", pools[1]);
    assert!(near("share_of_host_ceiling_median_of_rounds", share), "{}", pools[1]);
    assert!(pools[0]["host_ceiling_median_of_rounds"].as_f64().is_some_and(|c| (c - 1.0).abs() < 1e-12));
    let bad = Command::new(env!("CARGO_BIN_EXE_sph")).args(["bench", "--alternate-threads", "0,2"]).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("valid: 1 or more threads"));
}
