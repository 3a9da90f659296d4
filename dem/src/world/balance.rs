//! Where a step cuts its slabs into runs, one a thread, learned from the
//! steps before: each run's speed (the estimated work of the tasks it ran,
//! the boundaries and deferrals it ran beside its own chunk included, over
//! the wall time from the start of the parallel region to its end) smoothed
//! over the steps, and what a deferred move costs; the next cut is the one
//! these say ends soonest. A VM's CPUs run at speeds that wander and stay
//! apart for tens of steps, and a run that starts later, or whose work
//! reads farther caches, takes longer than the estimate says: an even cut
//! left one thread waiting for the other a tenth of a step. (The speeds are
//! a run's, not a thread's: rayon may give a run to either thread, and the
//! smoothing rides that out.) Where the slabs are cut changes nothing the
//! step computes (see [`super::wavefront`]), so the results stay the same
//! for any thread count.

use super::wavefront::Pace;
use std::time::Duration;

/// How far one step's figures move the smoothed ones (a time constant of
/// about four steps: one step's hiccup moves the cut a little).
const SMOOTHING: f64 = 0.25;

/// What a deferred sphere's move is taken to cost, in estimated work, until
/// one has been timed: its spheres were last worked by another thread, and
/// go back to it at the next step (measured on a 2-core VM: 1.6 to 3 times
/// a move of the run's own).
const DEFERRED_COST_UNTIMED: f64 = 2.0;

/// The range a step's measure of a deferred move's cost is held to (a
/// clock's hiccup, or the thread put off the CPU mid-deferral, says nothing;
/// the costs measured on the 2-core VM were 1.3–6).
const DEFERRED_COST_RANGE: std::ops::RangeInclusive<f64> = 0.5..=8.0;

/// How far the cost moves back toward [`DEFERRED_COST_UNTIMED`] at a step
/// that timed no deferral (a time constant of about a hundred steps): a cost
/// measured high keeps deferrals out, and they would never be timed again.
const DEFERRED_COST_FORGETTING: f64 = 0.01;

/// The fewest spheres a deferral is timed from. A deferral's first spheres
/// wait for their cache lines from the other thread's caches one after
/// another, before the hardware's prefetch sees the stream: on the 2-core
/// VM, the 64 spheres of a bed's first slab took 100–110 ns each, where
/// 1,500 took 31; learned from such few, the cost kept every larger
/// deferral out.
const DEFERRED_TIMED_FROM: u64 = 512;

/// What a run of a step did.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct RunDone {
    /// The estimated work of the tasks it ran, but a deferral it ran for
    /// the chunk before its own.
    pub work: u64,
    /// When it ended, from the start of the parallel region.
    pub took: Duration,
    /// The spheres of the deferral it ran for the chunk before, and the
    /// time that took, if it ran one.
    pub helped: Option<(u64, Duration)>,
}

/// The runs' smoothed speeds, in estimated work a second (only their ratios
/// count), and a deferred move's cost.
#[derive(Clone, Debug, Default)]
pub(super) struct Balance {
    speeds: Vec<f64>,
    deferred_cost: Option<f64>,
}

impl Balance {
    /// The pace of `runs` runs: their speeds once they are known for as many
    /// runs, equal ones before.
    pub fn pace(&self, runs: usize) -> Pace {
        let known =
            self.speeds.len() == runs && self.speeds.iter().all(|v| v.is_finite() && *v > 0.0);
        Pace {
            speeds: if known {
                self.speeds.clone()
            } else {
                vec![1.0; runs]
            },
            deferred_cost: self.deferred_cost(),
        }
    }

    /// What a deferred sphere's move costs, in estimated work.
    fn deferred_cost(&self) -> f64 {
        self.deferred_cost.unwrap_or(DEFERRED_COST_UNTIMED)
    }

    /// Learns from a step cut for `runs` runs that did `done` (a run of no
    /// time counts as a nanosecond): their speeds, and from each deferral of
    /// enough spheres a run ran for another, what a deferred move costs (at a
    /// step without one, the cost drifts back toward the untimed guess). A
    /// step cut into fewer (too few slabs left for a cut) says nothing about
    /// the next; one of another number of runs than those learned starts
    /// afresh.
    pub fn learn(&mut self, runs: usize, done: &[RunDone]) {
        if done.len() != runs {
            return;
        }
        let cost = self.deferred_cost();
        let speeds = done.iter().map(|run| {
            let helped = run.helped.map_or(0.0, |(spheres, _)| spheres as f64);
            (run.work as f64 + cost * helped) / run.took.as_secs_f64().max(1e-9)
        });
        if self.speeds.len() == done.len() {
            for (smoothed, v) in self.speeds.iter_mut().zip(speeds) {
                *smoothed += SMOOTHING * (v - *smoothed);
            }
        } else {
            self.speeds = speeds.collect();
        }
        // A deferral's time at its run's speed, per sphere.
        let mut timed_any = false;
        for (run, &speed) in done.iter().zip(&self.speeds) {
            let timed = run
                .helped
                .filter(|&(spheres, _)| spheres >= DEFERRED_TIMED_FROM);
            let Some((spheres, took)) = timed.filter(|_| speed.is_finite() && speed > 0.0) else {
                continue;
            };
            let measured = (took.as_secs_f64() * speed / spheres as f64)
                .clamp(*DEFERRED_COST_RANGE.start(), *DEFERRED_COST_RANGE.end());
            let cost = self.deferred_cost();
            self.deferred_cost = Some(cost + SMOOTHING * (measured - cost));
            timed_any = true;
        }
        if !timed_any {
            if let Some(cost) = &mut self.deferred_cost {
                *cost += DEFERRED_COST_FORGETTING * (DEFERRED_COST_UNTIMED - *cost);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs that did `work` in `took` milliseconds each, and helped none.
    fn runs(work: &[u64], took: &[u64]) -> Vec<RunDone> {
        work.iter()
            .zip(took)
            .map(|(&work, &ms)| RunDone {
                work,
                took: Duration::from_millis(ms),
                helped: None,
            })
            .collect()
    }

    #[test]
    fn equal_speeds_until_the_runs_are_timed_then_their_own() {
        let mut balance = Balance::default();
        assert_eq!(balance.pace(1).speeds, vec![1.0]);
        assert_eq!(balance.pace(4).speeds, vec![1.0; 4]);
        // The first run did as much in twice the time: half the speed.
        balance.learn(2, &runs(&[100, 100], &[20, 10]));
        assert_eq!(balance.pace(2).speeds, vec![5_000.0, 10_000.0]);
        // Another number of runs than timed: equal speeds.
        assert_eq!(balance.pace(3).speeds, vec![1.0; 3]);
        // Equal speeds from now on: a quarter of the way a step.
        balance.learn(2, &runs(&[100, 100], &[10, 10]));
        let speeds = balance.pace(2).speeds;
        assert!(
            (speeds[0] - 5_000.0 - 0.25 * 5_000.0).abs() < 1e-6,
            "{speeds:?}"
        );
        for _ in 0..100 {
            balance.learn(2, &runs(&[100, 100], &[10, 10]));
        }
        let speeds = balance.pace(2).speeds;
        assert!((speeds[0] / speeds[1] - 1.0).abs() < 1e-9, "{speeds:?}");
    }

    #[test]
    fn a_run_without_work_or_time_never_gives_a_speed_the_cut_cannot_use() {
        let mut balance = Balance::default();
        balance.learn(2, &runs(&[0, 100], &[0, 0]));
        assert_eq!(balance.pace(2).speeds, vec![1.0; 2]);
        balance.learn(2, &runs(&[100, 100], &[0, 1]));
        let speeds = balance.pace(2).speeds;
        assert!(
            speeds.iter().all(|v| v.is_finite() && *v > 0.0),
            "{speeds:?}"
        );
        // A step cut into fewer runs than asked for teaches nothing.
        balance.learn(2, &runs(&[100], &[1]));
        assert_eq!(balance.pace(2).speeds, speeds);
    }

    #[test]
    fn a_deferred_move_costs_what_its_time_at_its_runs_speed_says() {
        let mut balance = Balance::default();
        assert_eq!(balance.pace(2).deferred_cost, DEFERRED_COST_UNTIMED);
        // Too few spheres to time: the cost stays.
        let mut done = runs(&[160, 100], &[16, 16]);
        done[1].helped = Some((DEFERRED_TIMED_FROM - 1, Duration::from_millis(6)));
        balance.learn(2, &done);
        assert_eq!(balance.pace(2).deferred_cost, DEFERRED_COST_UNTIMED);
        // The second run did 10,000 of its own in 10 ms and moved 1,000
        // spheres for the first in 6: the time of 6,000, a cost of 6.
        let mut done = runs(&[16_000, 10_000], &[16, 16]);
        done[1].helped = Some((1_000, Duration::from_millis(6)));
        for _ in 0..200 {
            balance.learn(2, &done);
        }
        let pace = balance.pace(2);
        assert!((pace.deferred_cost - 6.0).abs() < 1e-6, "{pace:?}");
        // Its speed counts the spheres at that cost: 16,000 in 16 ms.
        assert!((pace.speeds[1] - 1e6).abs() < 1e-3, "{pace:?}");
        // A deferral timed at nothing moves the cost no lower than the range.
        done[1].helped = Some((1_000, Duration::ZERO));
        for _ in 0..200 {
            balance.learn(2, &done);
        }
        let cost = balance.pace(2).deferred_cost;
        assert!((cost - DEFERRED_COST_RANGE.start()).abs() < 1e-6, "{cost}");
        // One timed at far too long moves it no higher than the range, and
        // steps without a timed deferral take it back toward the guess.
        done[1].helped = Some((1_000, Duration::from_secs(60)));
        balance.learn(2, &done);
        let high = balance.pace(2).deferred_cost;
        assert!(high <= *DEFERRED_COST_RANGE.end(), "{high}");
        done[1].helped = None;
        for _ in 0..1_000 {
            balance.learn(2, &done);
        }
        let cost = balance.pace(2).deferred_cost;
        assert!(
            (cost - DEFERRED_COST_UNTIMED).abs() < 1e-3,
            "{high} then {cost}"
        );
    }

    #[test]
    fn every_run_that_helps_a_deferral_counts_toward_its_cost() {
        // Two helpers whose deferrals alone would teach two costs: both
        // together teach one between them.
        let learned = |helpers: &[usize]| {
            let mut done = runs(&[16_000, 10_000, 10_000], &[16, 16, 16]);
            for &k in helpers {
                let ms = if k == 1 { 6 } else { 2 };
                done[k].helped = Some((1_000, Duration::from_millis(ms)));
            }
            let mut balance = Balance::default();
            for _ in 0..500 {
                balance.learn(3, &done);
            }
            balance.pace(3).deferred_cost
        };
        let (first, second, both) = (learned(&[1]), learned(&[2]), learned(&[1, 2]));
        assert!(first > second + 1.0, "{first} {second}");
        assert!(
            second + 0.1 < both && both < first - 0.1,
            "{first} {second} {both}"
        );
    }
}
