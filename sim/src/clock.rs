//! The clock the sim's tick loop reads: the wall clock in a run, a clock that
//! moves only when told to in tests, so real-time pacing can be checked
//! deterministically.

use std::time::Instant;

/// Where the tick loop gets the time and how it waits for it.
pub trait Clock {
    /// The time now.
    fn now(&self) -> Instant;
    /// Returns once the time is `target` or later.
    fn sleep_until(&self, target: Instant);
}

/// The machine's monotonic clock; waits sleep, then spin the last 200 µs
/// ([`granhop_bus::latency::sleep_until`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct WallClock;

impl Clock for WallClock {
    fn now(&self) -> Instant {
        Instant::now()
    }

    fn sleep_until(&self, target: Instant) {
        granhop_bus::latency::sleep_until(target);
    }
}

/// A clock that stands still until advanced; waiting for a later time moves
/// it there at once.
#[cfg(test)]
#[derive(Debug)]
pub(crate) struct ManualClock(std::cell::Cell<Instant>);

#[cfg(test)]
impl ManualClock {
    /// A clock standing at an arbitrary instant.
    pub(crate) fn new() -> Self {
        Self(std::cell::Cell::new(Instant::now()))
    }

    /// Moves the clock on by `by`.
    pub(crate) fn advance(&self, by: std::time::Duration) {
        self.0.set(self.0.get() + by);
    }
}

#[cfg(test)]
impl Clock for ManualClock {
    fn now(&self) -> Instant {
        self.0.get()
    }

    fn sleep_until(&self, target: Instant) {
        if target > self.0.get() {
            self.0.set(target);
        }
    }
}
