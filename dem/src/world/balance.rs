//! Where a step cuts its slabs into runs, one a thread, learned from the
//! steps before: each run's speed (the estimated work of the tasks it ran,
//! the boundaries and deferrals it ran beside its own chunk included, over
//! the wall time from the start of the parallel region to its end) smoothed
//! over the steps, and the next cut aimed at shares of the work in
//! proportion to the speeds. A VM's CPUs run at speeds that wander and stay
//! apart for tens of steps, and a run that starts later, or whose work
//! reads farther caches, takes longer than the estimate says: an even cut
//! left one thread waiting for the other a tenth of a step. (The speeds are
//! a run's, not a thread's: rayon may give a run to either thread, and the
//! smoothing rides that out.) Where the slabs are cut changes nothing the
//! step computes (see [`super::wavefront`]), so the results stay the same
//! for any thread count.

use std::time::Duration;

/// How far one step's speeds move the smoothed ones (a time constant of
/// about four steps: one step's hiccup moves the cut a little).
const SMOOTHING: f64 = 0.25;

/// The runs' smoothed speeds, in estimated work a second (only their ratios count).
#[derive(Clone, Debug, Default)]
pub(super) struct Balance {
    speeds: Vec<f64>,
}

impl Balance {
    /// The share of the work before each cut between `runs` runs
    /// (`runs − 1` of them, ascending in (0, 1)): in proportion to the runs'
    /// speeds once they are known for as many runs, equal shares before.
    pub fn aims(&self, runs: usize) -> Vec<f64> {
        let known =
            self.speeds.len() == runs && self.speeds.iter().all(|v| v.is_finite() && *v > 0.0);
        let speed = |k: usize| if known { self.speeds[k] } else { 1.0 };
        let total: f64 = (0..runs).map(speed).sum();
        (0..runs.saturating_sub(1))
            .scan(0.0, |before, k| {
                *before += speed(k);
                Some(*before / total)
            })
            .collect()
    }

    /// Learns from a step cut for `runs` runs whose runs did the estimated
    /// `work` and ended `took` after its parallel region began (a run of no
    /// time counts as a nanosecond). A step cut into fewer (too few slabs
    /// left for a cut) says nothing about the next; one of another number
    /// of runs than those learned starts afresh.
    pub fn learn(&mut self, runs: usize, work: &[u64], took: &[Duration]) {
        debug_assert_eq!(work.len(), took.len(), "a time for each run");
        if work.len() != runs {
            return;
        }
        let speeds = work
            .iter()
            .zip(took)
            .map(|(&w, t)| w as f64 / t.as_secs_f64().max(1e-9));
        if self.speeds.len() == work.len() {
            for (smoothed, v) in self.speeds.iter_mut().zip(speeds) {
                *smoothed += SMOOTHING * (v - *smoothed);
            }
        } else {
            self.speeds = speeds.collect();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_shares_until_the_runs_are_timed_then_in_proportion_to_their_speeds() {
        let mut balance = Balance::default();
        assert_eq!(balance.aims(1), Vec::<f64>::new());
        assert_eq!(balance.aims(2), vec![0.5]);
        assert_eq!(balance.aims(4), vec![0.25, 0.5, 0.75]);
        // The first run did as much in twice the time: half the speed.
        let ms = Duration::from_millis;
        balance.learn(2, &[100, 100], &[ms(20), ms(10)]);
        let aims = balance.aims(2);
        assert!((aims[0] - 1.0 / 3.0).abs() < 1e-12, "{aims:?}");
        // Another number of runs than timed: equal shares.
        assert_eq!(balance.aims(3), vec![1.0 / 3.0, 2.0 / 3.0]);
        // Equal speeds from now on: the aim moves a quarter of the way a step.
        balance.learn(2, &[100, 100], &[ms(10), ms(10)]);
        let speeds = &balance.speeds;
        assert!(
            (speeds[0] - 5_000.0 - 0.25 * 5_000.0).abs() < 1e-6,
            "{speeds:?}"
        );
        for _ in 0..100 {
            balance.learn(2, &[100, 100], &[ms(10), ms(10)]);
        }
        assert!((balance.aims(2)[0] - 0.5).abs() < 1e-9);
    }

    #[test]
    fn a_run_without_work_or_time_never_gives_an_aim_outside_the_work() {
        let mut balance = Balance::default();
        balance.learn(2, &[0, 100], &[Duration::ZERO, Duration::ZERO]);
        assert_eq!(balance.aims(2), vec![0.5]);
        balance.learn(2, &[100, 100], &[Duration::ZERO, Duration::from_millis(1)]);
        let aims = balance.aims(2);
        assert!(aims.iter().all(|a| (0.0..=1.0).contains(a)), "{aims:?}");
        // A step cut into fewer runs than asked for teaches nothing.
        let before = balance.aims(2);
        balance.learn(2, &[100], &[Duration::from_millis(1)]);
        assert_eq!(balance.aims(2), before);
    }
}
