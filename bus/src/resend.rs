//! When a message that got no answer is sent again: after a first interval,
//! then at doubling intervals up to a second. Zenoh's reliability holds only
//! while a link holds, so a lockstep sim sends a tick's state again while no
//! command comes, and a lockstep controller its re-plan request while the
//! plan is awaited; the doubling gives a peer that is merely slow a few
//! copies, not a flood.

use std::time::{Duration, Instant};

/// The longest interval between resends (unless the first is longer):
/// within a long deadline, a link that comes back after an outage carries
/// the message again within a second.
const MAX_RESEND_INTERVAL: Duration = Duration::from_secs(1);

/// When a message is next sent again.
pub struct ResendClock {
    interval: Duration,
    cap: Duration,
    next: Instant,
}

impl ResendClock {
    /// The first resend `first` after `now`.
    pub fn new(first: Duration, now: Instant) -> Self {
        Self {
            interval: first,
            cap: first.max(MAX_RESEND_INTERVAL),
            next: now + first,
        }
    }

    /// When the next resend is due.
    pub fn next(&self) -> Instant {
        self.next
    }

    /// Whether a resend is due at `now`; if so, the next one is scheduled.
    pub fn due(&mut self, now: Instant) -> bool {
        if now < self.next {
            return false;
        }
        self.interval = self.interval.saturating_mul(2).min(self.cap);
        self.next = now + self.interval;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::ResendClock;
    use std::time::{Duration, Instant};

    #[test]
    fn resends_come_at_doubling_intervals_up_to_a_second() {
        let start = Instant::now();
        let mut clock = ResendClock::new(Duration::from_millis(50), start);
        let at = |ms| start + Duration::from_millis(ms);
        let due: Vec<u64> = (0..=4000).filter(|&ms| clock.due(at(ms))).collect();
        // Doubling up to the one-second cap.
        assert_eq!(due, [50, 150, 350, 750, 1550, 2550, 3550]);
    }
}
