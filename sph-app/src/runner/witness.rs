//! A witness of what the host gives a thread pool's threads at a moment: a fixed amount of
//! arithmetic that touches no memory, run on every thread of the pool at once and timed on
//! each.
//!
//! On a shared machine another tenant (or another process of this machine) can share the
//! core that one of this program's threads runs on: on the core's other hardware thread, or
//! by turns. Either slows the thread, by up to half or more, for seconds at a time, and a
//! 2-thread step is slowed when either of its cores is. The burn's time does not depend on
//! this program's code, its memory or its caches, only on how much of the cores' arithmetic
//! the host gives it, so it tells a step that the host slowed from one the code made slow.
//! It is an in-run counterpart of `bench/host_probe.c`'s `fma` mode (which runs AVX-512
//! fused multiply-adds): independent chains that keep the floating-point units busy (a
//! core's other hardware thread then takes a share of them), not one chain that waits on
//! its own latency (which a busy sibling hardly slows), and long
//! enough (about 11 ms) to span several of the scheduler's turns, so that a process taking
//! the core by turns stretches it too. A 2 ms burn missed that: with a compiler taking one
//! of the two cores, 11 of 20 rounds of a 1M run passed it at a speed-up of 1.00
//! (docs/performance.md, "A witness of the host").
//!
//! The burn also measures the host's ceiling for thread scaling: the rate at which a pool's
//! threads get through it together ([`Witness::burns_per_s`]), against another pool's at the
//! same minute, is the speed-up pure arithmetic gets then. Code that reaches that ratio
//! scales as well as the host lets anything scale (docs/performance.md, "The host's
//! ceiling").

use std::hint::black_box;
use std::time::Instant;

/// Lanes of the burn: 48 independent chains (twelve 4-lane vectors in the baseline x86-64
/// instruction set, within its 16 vector registers), enough to keep the multipliers and
/// adders of a core busy: a round takes about 6 cycles both by the chains' latency and by
/// the units' throughput. (Built for AVX, `target-cpu=native`, the lanes make six 8-lane
/// vectors and the burn waits on latency, which a busy sibling hardware thread hardly
/// slows; the workspace builds for the baseline.)
const LANES: usize = 48;

/// Rounds of the burn: `x ← x·m + c` in every lane, each round's multiply and add depending
/// on the round before (so that no compiler folds them). About 11 ms on one core of the
/// benchmark host (AMD EPYC): the fastest witnesses of the runs in docs/performance.md took
/// 9.8–16.2 ms.
const BURN_ROUNDS: u32 = 5_000_000;

/// A step passes the witness when its witness time is within this factor of the fastest
/// witness of its pool's steps in the run ([`crate::runner::PoolTimes::passes`]).
pub const PASS_WITHIN: f64 = 1.25;

/// What the host gave a pool's threads at one moment: each thread's seconds for the burn,
/// all of them burning at once ([`rayon::ThreadPool::broadcast`]), in the pool's thread order.
///
/// ```
/// let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
/// let w = sph_app::runner::Witness::take(&pool);
/// assert_eq!(w.each_burn_s.len(), 2);
/// assert!(w.slowest_s() > 0.0 && w.slowest_s() < 10.0);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Witness {
    /// Each thread's seconds for the burn.
    pub each_burn_s: Vec<f64>,
}

impl Witness {
    /// Every thread of `pool` burns at once, each timed.
    pub fn take(pool: &rayon::ThreadPool) -> Self {
        Self { each_burn_s: pool.broadcast(|_| burn_s()) }
    }

    /// The slowest thread's seconds: what a loop split evenly between the threads waits for.
    pub fn slowest_s(&self) -> f64 {
        self.each_burn_s.iter().copied().fold(0.0, f64::max)
    }

    /// The arithmetic the pool got, in burns a second: `Σ_i 1 / b_i` over its threads' burn
    /// times `b_i`. A loop of pure arithmetic whose work the threads share out as they go
    /// (rayon's work stealing) runs at this rate, so the ratio of two pools' rates is the
    /// speed-up such a loop would get, the host's ceiling for it at that moment (2 for two
    /// threads on two cores the host leaves alone).
    ///
    /// ```
    /// let w = sph_app::runner::Witness { each_burn_s: vec![0.01, 0.02] };
    /// assert!((w.burns_per_s() - 150.0).abs() < 1e-9);
    /// assert_eq!(w.slowest_s(), 0.02);
    /// ```
    pub fn burns_per_s(&self) -> f64 {
        self.each_burn_s.iter().map(|b| 1.0 / b.max(1e-300)).sum()
    }
}

/// The burn on this thread, timed (s).
fn burn_s() -> f64 {
    let t0 = Instant::now();
    let (m, c) = black_box((0.999_999_f32, 1e-7_f32));
    let mut x: [f32; LANES] = black_box(std::array::from_fn(|l| l as f32));
    for _ in 0..BURN_ROUNDS {
        for v in &mut x {
            *v = *v * m + c;
        }
    }
    black_box(x);
    t0.elapsed().as_secs_f64()
}
