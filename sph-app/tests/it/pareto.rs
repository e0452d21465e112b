//! The trade sweep's grid of knobs and its Pareto front.

use sph_app::scene::Precision;
use sph_app::validate::CaseOptions;
use sph_app::validate::tradeoff::{Knobs, combinations, pareto_front};
use sph_kernels::KernelKind;

#[test]
fn the_front_keeps_only_undominated_points() {
    let pts = [(1.0, 0.5), (2.0, 0.1), (3.0, 0.1), (1.5, 0.6), (0.5, f64::INFINITY), (4.0, 0.01)];
    assert_eq!(pareto_front(&pts), vec![true, true, false, false, false, true]);
}

#[test]
fn combinations_cover_the_grid_and_keep_unset_knobs() {
    let k = Knobs {
        kernels: vec![KernelKind::WendlandC2, KernelKind::CubicSpline],
        h_over_dx: vec![1.3, 1.6, 2.0],
        precisions: vec![Precision::F32, Precision::F64],
        ..Default::default()
    };
    let base = CaseOptions { quick: true, spacing: Some(0.05), ..Default::default() };
    let all = combinations(&base, &k);
    assert_eq!(all.len(), 12);
    assert!(all.iter().all(|o| o.quick && o.spacing == Some(0.05) && o.neighbors.is_none()));
    assert_eq!(all[0].kernel, Some(KernelKind::WendlandC2));
    assert_eq!(all[11].precision, Some(Precision::F64));
}
