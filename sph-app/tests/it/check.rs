//! `sph check`: exit 0 and a summary for a good scene; exit 2 and a located error naming the
//! field, with a suggestion for a near-miss name, for a bad one — never a panic.

use std::process::ExitCode;

fn check(text: &str) -> ExitCode {
    let dir = std::env::temp_dir().join(format!("sph-check-{}-{}", std::process::id(), text.len()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("scene.ron");
    std::fs::write(&file, text).unwrap();
    let code = sph_app::main_with_args(["sph", "check", file.to_str().unwrap()]);
    let _ = std::fs::remove_dir_all(&dir);
    code
}

const GOOD: &str = include_str!("../../../scenes/hydrostatic_2d.ron");

#[test]
fn check_accepts_a_shipped_scene_and_refuses_broken_ones() {
    assert_eq!(check(GOOD), ExitCode::SUCCESS);
    assert_eq!(check(&GOOD.replace("gamma: 7.0", "gama: 7.0")), ExitCode::from(2), "a typo in a field name");
    assert_eq!(
        check(&GOOD.replace("h_over_dx: 1.5", "h_over_dx: 0.4")),
        ExitCode::from(2),
        "h/dx below the kernel's range"
    );
    assert_eq!(check(&GOOD.replace("end_time: 2.0", "end_time: -1.0")), ExitCode::from(2), "a negative end time");
    assert_eq!(check("Scene(dimension: 2"), ExitCode::from(2), "truncated RON");
}

#[test]
fn a_near_miss_field_name_gets_a_suggestion() {
    let err =
        sph_app::build::parse_scene(&GOOD.replace("gamma: 7.0", "gama: 7.0"), "typo.ron").unwrap_err().to_string();
    assert!(err.starts_with("typo.ron:"), "{err}");
    assert!(err.contains("`gama`") && err.contains("did you mean `gamma`?"), "{err}");
    let err =
        sph_app::build::parse_scene(&GOOD.replace("WendlandC2", "WendlandC3"), "typo.ron").unwrap_err().to_string();
    assert!(err.contains("did you mean `WendlandC2`?"), "{err}");
}

#[test]
fn every_example_scene_checks_and_an_unknown_one_is_refused() {
    for (name, _, text) in sph_app::commands::scene::EXAMPLES {
        sph_app::build::parse_scene(text, name).unwrap_or_else(|e| panic!("example {name}: {e}"));
    }
    assert_eq!(sph_app::main_with_args(["sph", "scene", "--example", "dam-break-2d"]), ExitCode::SUCCESS);
    assert_eq!(sph_app::main_with_args(["sph", "scene", "--example", "dam-brake"]), ExitCode::from(2));
}

#[test]
fn check_says_which_neighbour_strategy_auto_chose() {
    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/dam_break_2d.ron");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sph")).arg("check").arg(&scene).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("neighbours: stored_list ("), "{text}");
}
