//! Where a step's time goes: the wall time of each of its stages, summed over
//! the steps timed, and a census of the listed pairs, for the per-stage
//! benchmark (`granhop bench dem`). Timing reads the clock four times a step
//! and twice per piece of a task's work (a slab's pairs, a unit's move), and
//! changes nothing the step computes.

use std::time::{Duration, Instant};

/// The wall time of each stage of [`super::DemWorld::step_timed`], summed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StageTimes {
    /// Steps timed.
    pub steps: u64,
    /// The neighbour rebuilds (re-sort, list, springs carried), and the
    /// staleness check where the spheres were changed from outside (the move
    /// tells it otherwise).
    pub neighbours: Duration,
    /// Neighbour rebuilds among the steps.
    pub rebuilds: u64,
    /// The pairs: every listed pair's contact force. The step works pairs
    /// and spheres in the same parallel region; its wall time is split
    /// between the two as the tasks' time on each.
    pub pairs: Duration,
    /// The spheres: the walls and intruders, the integration.
    pub spheres: Duration,
    /// The intruders' forces summed and their motion.
    pub intruders: Duration,
    /// The tasks' time on pairs and spheres, summed over the tasks.
    pub tasks_busy: Duration,
    /// The wall time of the stage of pairs and spheres (its parallel region
    /// and the serial setup around it) times the pool's threads: what the
    /// threads could have worked in it.
    pub threads_time: Duration,
}

impl StageTimes {
    /// All stages together.
    pub fn total(&self) -> Duration {
        self.neighbours + self.pairs + self.spheres + self.intruders
    }

    /// `stage`'s share of all stages together, % (0 when none was timed).
    pub fn share_pct(&self, stage: Duration) -> f64 {
        percent(stage, self.total())
    }

    /// How busy the threads were in the stage of pairs and spheres, % (the
    /// rest they waited: for the other run to end, to be woken, for the
    /// stage's serial setup); 0 when none was timed.
    pub fn threads_busy_pct(&self) -> f64 {
        percent(self.tasks_busy, self.threads_time)
    }
}

/// `part` of `whole`, % (0 of nothing).
fn percent(part: Duration, whole: Duration) -> f64 {
    100.0 * part.as_secs_f64() / whole.as_secs_f64().max(f64::MIN_POSITIVE)
}

/// A stopwatch for one step: each `lap` adds the time since the last to a
/// stage; without a [`StageTimes`] it reads no clock.
pub(super) struct Laps<'a> {
    times: Option<&'a mut StageTimes>,
    last: Option<Instant>,
}

impl<'a> Laps<'a> {
    /// Starts the step's stopwatch (a no-op one without `times`).
    pub fn start(times: Option<&'a mut StageTimes>) -> Self {
        let last = times.as_ref().map(|_| Instant::now());
        Self { times, last }
    }

    /// Adds the time since the last lap to the stage `stage` picks.
    pub fn lap(&mut self, stage: impl FnOnce(&mut StageTimes) -> &mut Duration) {
        if let (Some(times), Some(last)) = (self.times.as_deref_mut(), self.last.as_mut()) {
            let now = Instant::now();
            *stage(times) += now - *last;
            *last = now;
        }
    }

    /// Whether it reads the clock.
    pub fn is_timing(&self) -> bool {
        self.times.is_some()
    }

    /// Adds the time since the last lap to the two stages `stages` picks,
    /// split as the tasks' times `busy` on each.
    pub fn split_lap(
        &mut self,
        busy: (Duration, Duration),
        stages: impl FnOnce(&mut StageTimes) -> (&mut Duration, &mut Duration),
    ) {
        if let (Some(times), Some(last)) = (self.times.as_deref_mut(), self.last.as_mut()) {
            let now = Instant::now();
            let wall = now - *last;
            let both = (busy.0 + busy.1).as_secs_f64();
            let share = if both > 0.0 {
                busy.0.as_secs_f64() / both
            } else {
                0.5
            };
            let first = wall.mul_f64(share);
            times.tasks_busy += busy.0 + busy.1;
            let threads = u32::try_from(rayon::current_num_threads()).unwrap_or(u32::MAX);
            times.threads_time += wall.saturating_mul(threads);
            let (a, b) = stages(times);
            *a += first;
            *b += wall - first;
            *last = now;
        }
    }

    /// Counts a neighbour rebuild.
    pub fn rebuilt(&mut self) {
        if let Some(times) = self.times.as_deref_mut() {
            times.rebuilds += 1;
        }
    }

    /// Ends the step.
    pub fn finish(self) {
        if let Some(times) = self.times {
            times.steps += 1;
        }
    }
}

/// The listed pairs of a world, and how many of them touch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PairCensus {
    /// Spheres.
    pub spheres: usize,
    /// Pairs in the neighbour list.
    pub listed: usize,
    /// Listed pairs whose spheres overlap now.
    pub touching: usize,
    /// Slabs of the list (the pair pass works half of them at once).
    pub slabs: usize,
}
