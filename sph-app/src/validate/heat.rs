//! The heat-conduction case: two slabs in contact (Cleary & Monaghan 1999) against the erf
//! solution of two semi-infinite solids (Carslaw & Jaeger 1959, §2.15).

use super::Evaluation;
use crate::runner::RunResult;

/// The tabulated times (s) of `heat_conduction_two_slabs.csv`.
pub(super) const HEAT_TIMES: [f64; 4] = [0.001, 0.005, 0.01, 0.05];

/// The exact temperature at `x`, time `t` for slabs `x < 0` at `t1` (conductivity `k1`) and
/// `x > 0` at `t2` (`k2`), `ρ c_p = 1` in both: with `α_i = k_i`, effusivity `e_i = √k_i`,
/// the contact temperature `T_c = (e1 T1 + e2 T2)/(e1 + e2)` and
/// `T = T_c + (T_i − T_c) erf(|x|/(2√(α_i t)))` on side `i`.
pub fn two_slabs_t(x: f64, t: f64, (t1, k1): (f64, f64), (t2, k2): (f64, f64)) -> f64 {
    let (e1, e2) = (k1.sqrt(), k2.sqrt());
    let tc = (e1 * t1 + e2 * t2) / (e1 + e2);
    if x < 0.0 {
        tc + (t1 - tc) * libm::erf(-x / (2.0 * (k1 * t).sqrt()))
    } else {
        tc + (t2 - tc) * libm::erf(x / (2.0 * (k2 * t).sqrt()))
    }
}

/// Two slabs, case B of the reference (T1 = 0, k1 = 1; T2 = 1, k2 = 10): the error is the
/// largest |T_sim − T_exact| over the fluid particles with |x| ≤ 0.5 at each tabulated time,
/// relative to the initial difference T2 − T1 = 1.
pub(super) fn heat_conduction(r: &RunResult, _a: f64) -> Evaluation {
    let (s1, s2) = ((0.0, 1.0), (1.0, 10.0));
    let mut worst: f64 = 0.0;
    let mut details = Vec::new();
    let mut checks = Vec::new();
    for &t in &HEAT_TIMES {
        let Some((ts, state)) = r.samples.iter().find(|(ts, _)| (ts - t).abs() < 1e-9) else {
            checks.push((format!("profile at t = {t}"), false, "not reached".into()));
            continue;
        };
        let e = state
            .x
            .iter()
            .zip(&state.temperature)
            .filter(|(x, _)| x[0].abs() <= 0.5)
            .map(|(x, temp)| (temp - two_slabs_t(x[0], *ts, s1, s2)).abs())
            .fold(0.0, f64::max);
        worst = worst.max(e);
        details.push(format!("t = {t}: max |T − T_exact| = {:.3}% of ΔT", 100.0 * e));
    }
    Evaluation { error: worst, checks, details }
}
