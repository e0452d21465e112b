//! Steps of one run alternated between thread pools of different sizes, each step timed
//! with the pool it ran on: a measurement of thread scaling that a shared machine's drifting
//! load cannot bias, because every pool sees the same minutes of it.
//!
//! Two runs one after the other (one on 1 thread, one on 2) are minutes apart on a 1M-particle
//! scene, and a host whose other tenants come and go changes speed by 1.5× within minutes, so
//! such a pair's ratio says as much about the host as about the code. Here the pools take
//! turns step by step, in the order A B B A A B B A … (each pool as often first as second, so
//! a steady drift cancels), in one process on one state. The steps are the run's own: the
//! results are the same bits whatever pool takes a step (sums in id order, no atomics).

use super::witness::{PASS_WITHIN, Witness};
use crate::runner::phase_seconds;
use sph_kernels::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// The thread pools a run's steps alternate between, in the order given.
#[derive(Clone, Debug)]
pub struct AlternatePools {
    pools: Vec<Arc<rayon::ThreadPool>>,
}

impl AlternatePools {
    /// One pool per entry of `threads` (each at least 1), with the program's worker stack.
    ///
    /// ```
    /// let pools = sph_app::runner::AlternatePools::new(&[1, 2]).unwrap();
    /// assert_eq!(pools.threads(), vec![1, 2]);
    /// assert!(sph_app::runner::AlternatePools::new(&[0, 2]).is_err());
    /// ```
    pub fn new(threads: &[usize]) -> Result<Self, String> {
        if threads.is_empty() {
            return Err("no thread counts given; valid: a list such as 1,2".into());
        }
        let pools = threads
            .iter()
            .map(|&t| {
                if t == 0 {
                    return Err("a thread count of 0; valid: 1 or more threads".to_string());
                }
                let pool = rayon::ThreadPoolBuilder::new().num_threads(t).stack_size(crate::commands::WORKER_STACK);
                pool.build().map(Arc::new).map_err(|e| format!("a pool of {t} threads: {e}"))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { pools })
    }

    /// Each pool's thread count, in order.
    pub fn threads(&self) -> Vec<usize> {
        self.pools.iter().map(|p| p.current_num_threads()).collect()
    }

    /// The pool that takes the run's `k`-th step (from 0): forwards through the pools, then
    /// back (A B B A for two, A B C C B A for three), so that over whole rounds each pool
    /// takes as many steps on the way up as on the way down.
    ///
    /// ```
    /// let pools = sph_app::runner::AlternatePools::new(&[1, 2]).unwrap();
    /// let order: Vec<usize> = (0..8).map(|k| pools.pool_of(k)).collect();
    /// assert_eq!(order, vec![0, 1, 1, 0, 0, 1, 1, 0]);
    /// ```
    pub fn pool_of(&self, k: u64) -> usize {
        let n = self.pools.len() as u64;
        let (round, at) = (k / n, k % n);
        (if round % 2 == 0 { at } else { n - 1 - at }) as usize
    }

    /// Empty tallies, one per pool.
    pub(crate) fn tallies(&self) -> Vec<PoolTimes> {
        self.threads().into_iter().map(|threads| PoolTimes { threads, ..Default::default() }).collect()
    }

    /// Takes the run's `k`-th step on its pool ([`AlternatePools::pool_of`]) and adds the
    /// step's wall time and phase seconds to that pool's tally, with the host's witness
    /// ([`Witness`]) taken on the pool just before the step and just after it: the slower of
    /// the two slowest burns, and the mean of the two rates ([`Witness::burns_per_s`]);
    /// neither burn is in the step's time.
    pub(crate) fn step<V: SphVector, K: Kernel>(
        &self,
        k: u64,
        sim: &mut sph_physics::Simulation<V, K>,
        tallies: &mut [PoolTimes],
    ) -> Result<(), sph_physics::SimError> {
        let at = self.pool_of(k);
        let pool = &self.pools[at];
        let before = phase_seconds(sim);
        let witness_before = Witness::take(pool);
        let t0 = Instant::now();
        let stepped = pool.install(|| sim.step());
        let step_s = t0.elapsed().as_secs_f64();
        let witness_after = Witness::take(pool);
        let tally = &mut tallies[at];
        tally.each_step_s.push(step_s);
        tally.each_witness_s.push(witness_before.slowest_s().max(witness_after.slowest_s()));
        tally.each_burns_per_s.push(0.5 * (witness_before.burns_per_s() + witness_after.burns_per_s()));
        for ((name, s), (_, s0)) in phase_seconds(sim).into_iter().zip(before) {
            match tally.phases.iter_mut().find(|(n, _)| *n == name) {
                Some((_, total)) => *total += s - s0,
                None => tally.phases.push((name, s - s0)),
            }
        }
        stepped
    }
}

/// What the steps that one pool took cost.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoolTimes {
    /// The pool's threads.
    pub threads: usize,
    /// Each step's wall time, from its start to its end, in order (s): the `r`-th is the
    /// pool's step of round `r` ([`AlternatePools::pool_of`]).
    pub each_step_s: Vec<f64>,
    /// Each step's witness of the host (s, [`Witness::slowest_s`]: the slower of the
    /// slowest burns just before and just after it), in the same order.
    pub each_witness_s: Vec<f64>,
    /// The arithmetic the host gave the pool around each step, in burns a second
    /// ([`Witness::burns_per_s`], the mean of the rates just before and just after it), in
    /// the same order.
    pub each_burns_per_s: Vec<f64>,
    /// Their seconds per phase, named as [`crate::runner::RunResult::phases`].
    pub phases: Vec<(String, f64)>,
}

impl PoolTimes {
    /// Steps it took.
    pub fn steps(&self) -> u64 {
        self.each_step_s.len() as u64
    }

    /// Their wall time (s).
    pub fn step_s(&self) -> f64 {
        self.each_step_s.iter().sum()
    }

    /// Fluid particle-steps per second of wall time: `n_fluid · steps / step_s`.
    pub fn particle_steps_per_s(&self, n_fluid: usize) -> f64 {
        n_fluid as f64 * self.steps() as f64 / self.step_s().max(1e-300)
    }

    /// Whether the pool's `r`-th step passes the witness: its witness within
    /// [`PASS_WITHIN`] of the fastest witness of the pool's steps in this run (false without
    /// a witness). A relative test: it drops the steps around which the host slowed the
    /// pool's threads against the run's best moment, and says nothing of a host that was
    /// slow for the whole run.
    pub fn passes(&self, r: usize) -> bool {
        self.passes_each().get(r).copied().unwrap_or(false)
    }

    /// [`PoolTimes::passes`] for every step that has a witness, in order.
    fn passes_each(&self) -> Vec<bool> {
        let fastest = self.each_witness_s.iter().copied().fold(f64::INFINITY, f64::min);
        self.each_witness_s.iter().map(|&w| w <= PASS_WITHIN * fastest).collect()
    }

    /// This pool's speed-up over `base`, four ways: the ratio of their mean seconds a step;
    /// the median over rounds of `t_base / t_self`, the two steps of a round being taken one
    /// after the other (a burst of the host's load spoils a few rounds, not the median); the
    /// ratio of their fastest steps (the least disturbed ones); and the median over the
    /// rounds both of whose steps pass the witness ([`PoolTimes::passes`]), with how many
    /// rounds those were. Beside them, the host's ceiling: the median over rounds of the
    /// ratio of the two steps' burn rates, `R_self / R_base` ([`Witness::burns_per_s`]), the
    /// speed-up a loop of pure arithmetic would have got in the same rounds; and the median
    /// over rounds of the speed-up's share of it, `(t_base / t_self) / (R_self / R_base)`
    /// (1 for code that scales as well as the host lets arithmetic scale). `None` without
    /// steps (or without time in them). The first round holds the run's first step, on the
    /// first pool (its caches cold); the ratio of means feels that, the medians hardly.
    ///
    /// ```
    /// use sph_app::runner::PoolTimes;
    /// let pool = |threads, each_step_s, each_witness_s, each_burns_per_s| PoolTimes {
    ///     threads, each_step_s, each_witness_s, each_burns_per_s, phases: vec![],
    /// };
    /// let one = pool(1, vec![2.0, 2.0, 6.0], vec![1e-3; 3], vec![1e3; 3]);
    /// // the host slowed the 2-thread pool's threads around its third step
    /// let two = pool(2, vec![1.0, 1.25, 2.0], vec![1e-3, 1.05e-3, 1.5e-3], vec![2e3, 1.9e3, 1.5e3]);
    /// let s = two.speedup_over(&one).unwrap();
    /// assert!((s.of_means - 10.0 / 4.25).abs() < 1e-12); // 10 s against 4.25 s
    /// assert_eq!((s.median_of_rounds, s.of_fastest), (2.0, 2.0)); // rounds 2, 1.6, 3
    /// assert_eq!(s.passed_rounds, 2); // rounds 2 and 1.6
    /// assert!((s.median_of_passed_rounds.unwrap() - 1.8).abs() < 1e-12);
    /// // ceilings 2, 1.9, 1.5; shares 2/2 = 1, 1.6/1.9 = 0.842, 3/1.5 = 2
    /// assert!((s.median_host_ceiling.unwrap() - 1.9).abs() < 1e-12);
    /// assert!((s.median_share_of_host_ceiling.unwrap() - 1.0).abs() < 1e-12);
    /// ```
    pub fn speedup_over(&self, base: &PoolTimes) -> Option<Speedup> {
        let (steps, step_s, base_steps, base_s) = (self.steps(), self.step_s(), base.steps(), base.step_s());
        if steps == 0 || base_steps == 0 || step_s <= 0.0 || base_s <= 0.0 {
            return None;
        }
        let ratio = |r: usize| base.each_step_s[r] / self.each_step_s[r];
        let sorted = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v
        };
        let common = base.each_step_s.len().min(self.each_step_s.len());
        let rounds = sorted((0..common).map(ratio).collect());
        let (base_passes, passes) = (base.passes_each(), self.passes_each());
        let both = |r: usize| base_passes.get(r).is_some_and(|p| *p) && passes.get(r).is_some_and(|p| *p);
        let passed = sorted((0..common).filter(|&r| both(r)).map(ratio).collect());
        let fastest = |t: &[f64]| t.iter().copied().fold(f64::INFINITY, f64::min);
        let rated = common.min(base.each_burns_per_s.len()).min(self.each_burns_per_s.len());
        let ceiling = |r: usize| self.each_burns_per_s[r] / base.each_burns_per_s[r];
        let ceilings = sorted((0..rated).map(ceiling).collect());
        let shares = sorted((0..rated).map(|r| ratio(r) / ceiling(r)).collect());
        Some(Speedup {
            of_means: (base_s / base_steps as f64) / (step_s / steps as f64),
            median_of_rounds: median(&rounds),
            of_fastest: fastest(&base.each_step_s) / fastest(&self.each_step_s),
            rounds: common,
            passed_rounds: passed.len(),
            median_of_passed_rounds: (!passed.is_empty()).then(|| median(&passed)),
            median_host_ceiling: (rated > 0).then(|| median(&ceilings)),
            median_share_of_host_ceiling: (rated > 0).then(|| median(&shares)),
        })
    }
}

/// The median of sorted values (the mean of the middle two for an even count).
fn median(sorted: &[f64]) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => sorted[n / 2],
        n => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    }
}

/// A pool's speed-up over another ([`PoolTimes::speedup_over`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Speedup {
    /// The ratio of the mean seconds a step.
    pub of_means: f64,
    /// The median over rounds of the ratio of the round's two steps.
    pub median_of_rounds: f64,
    /// The ratio of the fastest steps.
    pub of_fastest: f64,
    /// The rounds compared: the fewer of the two pools' steps.
    pub rounds: usize,
    /// The rounds both of whose steps pass the witness ([`PoolTimes::passes`]).
    pub passed_rounds: usize,
    /// The median over those rounds of the ratio of the round's two steps (`None` without
    /// such a round).
    pub median_of_passed_rounds: Option<f64>,
    /// The host's ceiling: the median over rounds of the ratio of the two steps' burn rates
    /// ([`PoolTimes::each_burns_per_s`]), the speed-up pure arithmetic got in the same rounds
    /// (`None` without burn rates).
    pub median_host_ceiling: Option<f64>,
    /// The median over rounds of the round's speed-up divided by its ceiling (`None` without
    /// burn rates).
    pub median_share_of_host_ceiling: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pool(threads: usize, each_step_s: Vec<f64>, each_witness_s: Vec<f64>) -> PoolTimes {
        let each_burns_per_s = each_witness_s.iter().map(|w| threads as f64 / w).collect();
        PoolTimes { threads, each_step_s, each_witness_s, each_burns_per_s, phases: vec![] }
    }

    /// A round counts only when both of its steps pass: the base's first step and the
    /// other pool's third fail, so only the second round (ratio 1.9) is left.
    #[test]
    fn a_round_passes_only_when_both_of_its_steps_pass() {
        let one = pool(1, vec![4.0, 3.8, 4.0], vec![2e-2, 1e-2, 1e-2]);
        let two = pool(2, vec![2.5, 2.0, 3.0], vec![1e-2, 1.2e-2, 1.3e-2]);
        assert_eq!((one.passes(0), one.passes(1), two.passes(1), two.passes(2)), (false, true, true, false));
        let s = two.speedup_over(&one).unwrap();
        assert_eq!(s.passed_rounds, 1);
        assert!((s.median_of_passed_rounds.unwrap() - 1.9).abs() < 1e-12);
        // no witnesses (a tally built without them): no round passes
        let (bare_one, bare_two) = (pool(1, vec![4.0], vec![]), pool(2, vec![2.0], vec![]));
        let s = bare_two.speedup_over(&bare_one).unwrap();
        assert_eq!((s.passed_rounds, s.median_of_passed_rounds, s.median_of_rounds), (0, None, 2.0));
    }

    /// The ceiling is the ratio of the burn rates round by round, and the share divides each
    /// round's speed-up by its own ceiling (not the median speed-up by the median ceiling):
    /// a round that the host slowed counts against its own ceiling.
    #[test]
    fn the_host_ceiling_is_the_ratio_of_the_burn_rates_round_by_round() {
        let mut one = pool(1, vec![4.0, 4.0, 4.0, 4.0], vec![1e-2; 4]);
        let mut two = pool(2, vec![2.0, 4.0, 2.5, 2.0], vec![1e-2; 4]);
        one.each_burns_per_s = vec![100.0, 100.0, 50.0, 100.0];
        // round 1: the host gave the 2-thread step as much arithmetic as the 1-thread one
        two.each_burns_per_s = vec![200.0, 100.0, 100.0, 160.0];
        let s = two.speedup_over(&one).unwrap();
        // speed-ups 2, 1, 1.6, 2; ceilings 2, 1, 2, 1.6; shares 1, 1, 0.8, 1.25
        let near = |x: Option<f64>, want: f64| x.is_some_and(|x| (x - want).abs() < 1e-12);
        assert!(near(Some(s.median_of_rounds), 1.8) && near(s.median_host_ceiling, 1.8), "{s:?}");
        assert!(near(s.median_share_of_host_ceiling, 1.0), "{s:?}");
        // fewer rates than steps: only the rounds with both rates count
        two.each_burns_per_s.truncate(1);
        let s = two.speedup_over(&one).unwrap();
        assert_eq!((s.rounds, s.median_host_ceiling, s.median_share_of_host_ceiling), (4, Some(2.0), Some(1.0)));
        two.each_burns_per_s.clear();
        assert_eq!(two.speedup_over(&one).unwrap().median_host_ceiling, None);
    }
}
