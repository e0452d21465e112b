//! [`DensityFeedback`]: the stopping tolerance of a density solve and a bound on the next
//! step, from the error the last step's motion added beyond the solve's prediction.

/// The margin kept below the tolerance is this factor times the predicted mismatch.
pub const FEEDBACK_SAFETY: f64 = 1.25;
/// The least margin kept below the tolerance, as a fraction of it.
pub const FEEDBACK_SLACK: f64 = 0.05;
/// The mismatch estimate decays by this factor a step when the measured mismatch is smaller.
pub const FEEDBACK_DECAY: f64 = 0.9;
/// The stopping tolerance is never tightened below this fraction of the tolerance; the
/// rest, `1 − FEEDBACK_FLOOR`, is what the motion's mismatch (times the safety) may use
/// before the next step is shortened.
pub const FEEDBACK_FLOOR: f64 = 0.25;

/// Keeps the *measured* density error of an implicit solver within its tolerance.
///
/// A density solve stops when the density it predicts for the end of the step,
/// `ρ*_a = ρ_a + Δt Σ_b V_b v_ab·∇W_ab` (first order in Δt), is within `η` of ρ0 on average
/// ([`crate::SolverTolerances::max_density_error`]). What the next step measures is the
/// summation density at the moved positions, which differs from `ρ*` at second order in the
/// displacement `Δt |v_ab|` over `h`. At a CFL step that difference is a sizeable part of η:
/// on the 3D dam break (CFL step alone, η = 5e-4) the measured mean error exceeded the
/// solve's by up to 1e-4 at 31 250 particles, varying smoothly from step to step, and by up to
/// 4.2e-4 at 7 936 (docs/performance.md).
///
/// The controller measures that mismatch for the step `Δt_n` just taken,
/// `δ_n = e_measured(n+1) − e_solved(n)`, and keeps an estimate that follows a growing
/// mismatch at once (with its trend) and forgets a shrinking one slowly; with
/// `s = (Δt_n/Δt_ref)²` carrying the last estimate and mismatch (made for the step
/// `Δt_ref = Δt_{n−1}`) to the step just taken,
/// `m ← max(δ_n + max(δ_n − s δ_{n−1}, 0), FEEDBACK_DECAY · s m, 0)`, and then `Δt_ref = Δt_n`.
/// For a step `Δt` it predicts `m (Δt/Δt_ref)²` (second order in the displacement) and
///
/// - stops the solve at `η_n = max(η − max(FEEDBACK_SAFETY m (Δt/Δt_ref)², FEEDBACK_SLACK η),
///   FEEDBACK_FLOOR η)` ([`DensityFeedback::target`]);
/// - bounds the next step so that the predicted mismatch fits what the floor leaves:
///   `Δt ≤ Δt_ref √((1 − FEEDBACK_FLOOR) η / (FEEDBACK_SAFETY m))`
///   ([`DensityFeedback::dt_bound`]).
///
/// It is an error-feedback rule of our own (the published solvers stop on their prediction
/// alone: Bender & Koschier 2017 §4, Ihmsen et al. 2014 §3.2); its constants are round
/// values that kept the measured maximum within η on the 3D dam break at both sizes
/// (measured, docs/performance.md).
///
/// Its state is three numbers ([`DensityFeedback::to_bits`]), kept by checkpoints and
/// restored by a rewind; every input is a mean summed exactly over all ranks, so it is the
/// same bits on every rank and thread count.
///
/// ```
/// use sph_physics::solvers::DensityFeedback;
/// let mut f = DensityFeedback::default();
/// assert_eq!(f.target(1e-4, 1e-3), 0.95e-4); // no mismatch seen yet: the slack alone
/// assert_eq!(f.dt_bound(1e-4), None);
/// // the next step measured 1.2e-4 where the solve of a 1 ms step stopped at 0.9e-4
/// f.update(1.2e-4, 0.9e-4, 1e-3);
/// let m = 2.0 * 0.3e-4; // the mismatch and its trend (from none)
/// assert!((f.target(1e-4, 1e-3) - 0.25e-4).abs() < 1e-15); // 1e-4 − 1.25 m: the floor
/// assert!((f.target(1e-4, 0.5e-3) - (1e-4 - 1.25 * m / 4.0)).abs() < 1e-15); // half the step
/// let bound = f.dt_bound(1e-4).unwrap();
/// assert!((bound - 1e-3 * (0.75e-4 / (1.25 * m)).sqrt()).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DensityFeedback {
    margin: f64,
    last_delta: f64,
    dt_ref: f64,
}

impl DensityFeedback {
    /// `(dt/Δt_ref)²`, which carries an estimate made for `Δt_ref` to a step `dt` (0 before
    /// any estimate).
    fn carry(&self, dt: f64) -> f64 {
        if self.dt_ref > 0.0 { (dt / self.dt_ref).powi(2) } else { 0.0 }
    }

    /// The mismatch predicted for a step `dt`: `m (dt/Δt_ref)²`.
    fn predicted(&self, dt: f64) -> f64 {
        self.margin * self.carry(dt)
    }

    /// The tolerance the density solve of a step `dt` stops at, for the scene's tolerance
    /// `eta`.
    pub fn target(&self, eta: f64, dt: f64) -> f64 {
        let keep = (FEEDBACK_SAFETY * self.predicted(dt)).max(FEEDBACK_SLACK * eta);
        (eta - keep).max(FEEDBACK_FLOOR * eta)
    }

    /// The longest next step whose predicted mismatch (times the safety) fits in
    /// `(1 − FEEDBACK_FLOOR) eta`; `None` before any mismatch was measured.
    pub fn dt_bound(&self, eta: f64) -> Option<f64> {
        (self.margin > 0.0 && self.dt_ref > 0.0)
            .then(|| self.dt_ref * ((1.0 - FEEDBACK_FLOOR) * eta / (FEEDBACK_SAFETY * self.margin)).sqrt())
    }

    /// Takes in the mean error `measured` at the start of a step (the summation density),
    /// the mean error `solved` at which the solve of the step before stopped, and that
    /// step's `dt`.
    pub fn update(&mut self, measured: f64, solved: f64, dt: f64) {
        // the estimate and the last mismatch carried to this step's length
        let s = self.carry(dt);
        let delta = measured - solved;
        let trend = (delta - s * self.last_delta).max(0.0);
        self.margin = (delta + trend).max(FEEDBACK_DECAY * self.predicted(dt)).max(0.0);
        // a non-finite error (a blown-up step) is kept as none, as a checkpoint would read it
        self.last_delta = if delta.is_finite() { delta } else { 0.0 };
        self.dt_ref = dt;
    }

    /// The mismatch estimate `m` (≥ 0), for the step [`DensityFeedback::dt_ref`].
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// The step the estimate was measured for (0 before any).
    pub fn dt_ref(&self) -> f64 {
        self.dt_ref
    }

    /// The state as `f64::to_bits` words (margin, last mismatch, its step), for a checkpoint.
    pub fn to_bits(&self) -> [u64; 3] {
        [self.margin.to_bits(), self.last_delta.to_bits(), self.dt_ref.to_bits()]
    }

    /// The state [`DensityFeedback::to_bits`] wrote (non-finite words, from a damaged file,
    /// read as 0; a negative margin or step as 0).
    pub fn from_bits(bits: [u64; 3]) -> Self {
        let word = |b: u64| Some(f64::from_bits(b)).filter(|x| x.is_finite()).unwrap_or(0.0);
        Self { margin: word(bits[0]).max(0.0), last_delta: word(bits[1]), dt_ref: word(bits[2]).max(0.0) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A constant mismatch δ at a constant step is taken in after the first step (which has
    /// only the slack), and the solve then stops at `η − 1.25 δ`, so the measured error
    /// `η − 1.25 δ + δ` stays below η.
    #[test]
    fn after_one_step_a_steady_mismatch_keeps_the_measured_error_below_the_tolerance() {
        let (eta, delta, dt) = (5e-4, 8e-5, 1e-3);
        let mut f = DensityFeedback::default();
        let mut measured_max: f64 = 0.0;
        let mut solved = f.target(eta, dt);
        for _ in 0..50 {
            let measured = solved + delta;
            measured_max = measured_max.max(measured);
            f.update(measured, solved, dt);
            solved = f.target(eta, dt);
        }
        // the first step sees no mismatch yet: η − 0.05 η + δ
        assert!((measured_max - (0.95 * eta + delta)).abs() < 1e-12, "{measured_max}");
        assert!((solved - (eta - 1.25 * delta)).abs() < 1e-12);
        assert!(solved + delta < eta);
        // the step is bounded only where 1.25 δ would pass 0.75 η
        assert!(f.dt_bound(eta).unwrap() > dt);
    }

    /// A mismatch that grows by a constant amount a step (an accelerating flow) is met by
    /// its trend: the measured error stays below η until the target reaches its floor (the
    /// estimate alone, without the trend, lets it pass η at the fourth step).
    #[test]
    fn a_growing_mismatch_is_met_by_its_trend() {
        let (eta, dt) = (5e-4, 1e-3);
        let mut f = DensityFeedback::default();
        for n in 0..28 {
            let delta = 1e-5 * n as f64;
            let solved = f.target(eta, dt);
            let measured = solved + delta;
            assert!(measured < eta, "step {n}: {measured}");
            f.update(measured, solved, dt);
        }
    }

    /// A mismatch too large for the tolerance bounds the next step so that the mismatch
    /// predicted for it (∝ Δt²) fits in 0.75 η / 1.25; a shorter step predicts less.
    #[test]
    fn a_large_mismatch_bounds_the_step() {
        let (eta, dt) = (5e-4, 4e-3);
        let mut f = DensityFeedback::default();
        f.update(eta, 0.0, dt); // δ and its trend from none: 2 η
        f.update(eta, 0.0, dt); // no trend now, and 0.9 of the last: 1.8 η
        assert!((f.margin() - 1.8 * eta).abs() < 1e-15);
        let bound = f.dt_bound(eta).unwrap();
        assert!((bound - dt * (0.75f64 / (1.25 * 1.8)).sqrt()).abs() < 1e-15);
        assert!((FEEDBACK_SAFETY * f.predicted(bound) - 0.75 * eta).abs() < 1e-15);
        assert!((f.target(eta, bound) - 0.25 * eta).abs() < 1e-15);
    }

    /// A shrinking mismatch is forgotten by 0.9 a step; a negative one (the motion expanded
    /// the fluid) counts as none; the target never falls below a quarter of η; the state
    /// round-trips through its bits.
    #[test]
    fn the_estimate_decays_ignores_expansion_floors_and_round_trips() {
        let dt = 1e-3;
        let mut f = DensityFeedback::default();
        f.update(2e-4, 1e-4, dt);
        f.update(1e-4, 1e-4, dt);
        assert!((f.margin() - 0.9 * 2e-4).abs() < 1e-15, "{}", f.margin());
        assert_eq!(DensityFeedback::from_bits(f.to_bits()), f);
        let mut g = DensityFeedback::default();
        g.update(0.5e-4, 1e-4, dt);
        assert_eq!(g.margin(), 0.0);
        let mut h = DensityFeedback::default();
        h.update(1.0, 0.0, dt);
        assert_eq!(h.target(1e-4, dt), 0.25e-4);
        let bad = DensityFeedback::from_bits([f64::NAN.to_bits(), f64::INFINITY.to_bits(), (-1.0f64).to_bits()]);
        assert_eq!(bad, DensityFeedback::default());
    }
}
