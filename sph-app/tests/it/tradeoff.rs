//! `sph tradeoff` on the quick hydrostatic tank: the grid and the stored list must give the
//! same error to the last bit (the strategy changes only the speed), f32 and f64 both run,
//! the front holds at least one run and no dominated one, and the CSV, markdown and PNG are
//! written.

use std::process::Command;

#[test]
fn a_small_sweep_writes_its_table_and_plot() {
    let out = std::env::temp_dir().join(format!("sph-tradeoff-{}", std::process::id()));
    let run = Command::new(env!("CARGO_BIN_EXE_sph"))
        .args(["tradeoff", "hydrostatic-2d", "--quick", "--neighbors", "Grid", "--neighbors", "Auto"])
        .args(["--precision", "f64,f32", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let csv = std::fs::read_to_string(out.join("tradeoff-hydrostatic-2d.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4, "{csv}");
    // columns: kernel,h_over_dx,spacing,neighbors,precision,particles,error,wall_s,…,pareto
    let error = |nb: &str, prec: &str| rows.iter().find(|r| r[3] == nb && r[4] == prec).map(|r| r[6]).unwrap();
    assert_eq!(error("grid", "F64"), error("Auto: stored_list", "F64"));
    assert_eq!(error("grid", "F32"), error("Auto: stored_list", "F32"));
    assert_ne!(error("grid", "F64"), error("grid", "F32"));
    let front: Vec<&Vec<&str>> = rows.iter().filter(|r| r[11] == "true").collect();
    assert!(!front.is_empty());
    // nothing on the front is beaten on both error and time by another run
    let num = |r: &Vec<&str>, k: usize| r[k].parse::<f64>().unwrap();
    for f in &front {
        assert!(!rows.iter().any(|r| num(r, 6) < num(f, 6) && num(r, 7) < num(f, 7)));
    }
    let md = std::fs::read_to_string(out.join("tradeoff-hydrostatic-2d.md")).unwrap();
    assert!(md.contains("★") && md.lines().count() == 6, "{md}");
    assert!(std::fs::metadata(out.join("tradeoff-hydrostatic-2d.png")).unwrap().len() > 1000);
    let _ = std::fs::remove_dir_all(&out);
}
