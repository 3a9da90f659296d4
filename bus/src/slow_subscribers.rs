//! What an iceoryx2 publisher does about a subscriber whose buffer is full.
//!
//! In real time nothing waits: the sample is skipped for that subscriber
//! (`DiscardData`) and the robot keeps its clock. In lockstep the world's
//! clock is the sim's, so a subscriber that is only slow (a recorder starved
//! of CPU) may hold the publisher back for a short while, and loses nothing;
//! one that does not drain its buffer within that while (stopped, hung) is
//! marked stalled and skipped at once for [`STALL_HOLD`], after which it gets
//! the short while again. A stopped recorder then costs a lockstep run one
//! wait per [`STALL_HOLD`] and never stops it; what it misses it counts from
//! the gaps in the states' `seq`.

use iceoryx2::port::{BackpressureAction, BackpressureInfo};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

/// How long a subscriber marked stalled is skipped without waiting.
pub const STALL_HOLD: Duration = Duration::from_millis(250);

/// How long one retry sleeps before the buffer is tried again.
const RETRY_SLEEP: Duration = Duration::from_micros(50);

/// The backpressure handler of one publisher: wait up to `wait` for a full
/// subscriber, then skip it while it stays stalled.
#[derive(Clone, Debug)]
pub struct SlowSubscriberWait {
    wait: Duration,
    /// Stalled subscribers (receiver port ids) and when each was marked.
    stalled: Arc<Mutex<HashMap<u128, Instant>>>,
}

impl SlowSubscriberWait {
    /// A handler that waits at most `wait` for a full subscriber.
    pub fn new(wait: Duration) -> Self {
        Self {
            wait,
            stalled: Arc::default(),
        }
    }

    /// What to do about `receiver`, whose buffer has been full for `elapsed`
    /// of this send, at `now`.
    pub fn decide(&self, receiver: u128, elapsed: Duration, now: Instant) -> BackpressureAction {
        let mut stalled = self.stalled.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(since) = stalled.get(&receiver) {
            if now.duration_since(*since) < STALL_HOLD {
                return BackpressureAction::DiscardData;
            }
            stalled.remove(&receiver);
        }
        if elapsed < self.wait {
            return BackpressureAction::Retry;
        }
        stalled.insert(receiver, now);
        tracing::warn!(
            waited_s = elapsed.as_secs_f64(),
            "a subscriber's buffer stayed full: skipping it for {STALL_HOLD:?}"
        );
        BackpressureAction::DiscardData
    }

    /// The handler iceoryx2 calls ([`Self::decide`] now, a short sleep before
    /// a retry so that the wait does not spin).
    pub fn handle(&self, info: &BackpressureInfo) -> BackpressureAction {
        let action = self.decide(info.receiver_port_id, info.elapsed_time, Instant::now());
        if action == BackpressureAction::Retry {
            std::thread::sleep(RETRY_SLEEP);
        }
        action
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WAIT: Duration = Duration::from_millis(50);

    #[test]
    fn a_slow_subscriber_is_waited_for_then_skipped_while_stalled_then_waited_for_again() {
        let handler = SlowSubscriberWait::new(WAIT);
        let t0 = Instant::now();
        let ms = Duration::from_millis;
        assert_eq!(handler.decide(7, ms(0), t0), BackpressureAction::Retry);
        assert_eq!(handler.decide(7, ms(49), t0), BackpressureAction::Retry);
        // The wait is over: skipped, and from now on at once.
        assert_eq!(handler.decide(7, WAIT, t0), BackpressureAction::DiscardData);
        assert_eq!(
            handler.decide(7, ms(0), t0 + ms(10)),
            BackpressureAction::DiscardData
        );
        // Another subscriber is not affected.
        assert_eq!(
            handler.decide(8, ms(0), t0 + ms(10)),
            BackpressureAction::Retry
        );
        // After the hold, the stalled one is waited for again.
        let later = t0 + WAIT + STALL_HOLD;
        assert_eq!(handler.decide(7, ms(0), later), BackpressureAction::Retry);
    }

    #[test]
    fn with_no_wait_a_full_subscriber_is_skipped_at_once() {
        let handler = SlowSubscriberWait::new(Duration::ZERO);
        assert_eq!(
            handler.decide(1, Duration::ZERO, Instant::now()),
            BackpressureAction::DiscardData
        );
    }
}
