//! The wait for a tick's command, the same in both clock modes: receive until
//! the pacing has the tick's answer, the deadline passes or a stop is asked
//! for, in slices so a stop request ends the wait; in lockstep the tick's state
//! is sent again while no answer comes.
//!
//! Zenoh's reliability holds only while a link holds: when a link goes down
//! and comes back, messages in flight on it are lost. A lost state or command
//! would stall the tick until its deadline and then apply the fallback, so a
//! brief outage would change the run. Instead the lockstep sim publishes the
//! same state again after `timing.state_resend_s` without an answer, then
//! after twice that, and so on up to a second; the controller answers a
//! repeated state with its first answer, and the gate drops copies of the
//! command it accepted last.

use crate::clock::Clock;
use crate::hop_world::Counters;
use granhop_bus::{CommandGate, MotorCommand, Publish, RobotState, Subscribe, Transport};
use std::time::{Duration, Instant};

/// Longest slice of a blocking wait, so a stop request is seen promptly.
pub(crate) const WAIT_SLICE: Duration = Duration::from_millis(20);

/// The longest interval between resends (unless `timing.state_resend_s` is
/// longer): within a long deadline, a link that comes back after an outage
/// carries the state again within a second.
const MAX_RESEND_INTERVAL: Duration = Duration::from_secs(1);

/// How a tick's wait ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum WaitEnd {
    /// The pacing has the tick's answer.
    Answered,
    /// The deadline passed first.
    Deadline,
    /// A stop was asked for.
    Stopped,
}

/// When the tick's state is next sent again: the interval doubles after each
/// resend up to [`MAX_RESEND_INTERVAL`], so a controller that is merely slow (a
/// planner still solving before tick 0) gets a few copies, not a flood.
pub(crate) struct ResendClock {
    interval: Duration,
    cap: Duration,
    next: Instant,
}

impl ResendClock {
    /// The first resend `first` after `now`.
    pub(crate) fn new(first: Duration, now: Instant) -> Self {
        Self {
            interval: first,
            cap: first.max(MAX_RESEND_INTERVAL),
            next: now + first,
        }
    }

    /// Whether a resend is due at `now`; if so, the next one is scheduled.
    fn due(&mut self, now: Instant) -> bool {
        if now < self.next {
            return false;
        }
        self.interval = self.interval.saturating_mul(2).min(self.cap);
        self.next = now + self.interval;
        true
    }
}

/// The tick's state and where to send it again (lockstep only).
pub(crate) struct Resend<'a, S> {
    /// When.
    pub clock: ResendClock,
    /// The sim's state publisher.
    pub states: &'a S,
    /// The tick's state.
    pub state: &'a RobotState,
}

/// Receives commands until `take` says the tick has its answer (it sees each
/// one with the gate), `deadline` passes or a stop is asked for; `resend`, if
/// given, sends the tick's state again on its clock. Resends and the
/// transport's refusals are counted.
pub(crate) fn receive_commands<T, S, C>(
    bus: &T,
    (commands, gate): (&C, &mut CommandGate),
    clock: &impl Clock,
    deadline: Instant,
    mut resend: Option<Resend<'_, S>>,
    counters: &mut Counters,
    mut take: impl FnMut(&mut CommandGate, MotorCommand) -> bool,
) -> anyhow::Result<WaitEnd>
where
    T: Transport,
    S: Publish<RobotState>,
    C: Subscribe<MotorCommand>,
{
    loop {
        let now = clock.now();
        let mut slice_end = deadline.min(now + WAIT_SLICE);
        if let Some(r) = &resend {
            slice_end = slice_end.min(r.clock.next);
        }
        let received = commands.receive_timeout(slice_end.saturating_duration_since(now))?;
        gate.note_wire_rejects(commands.wire_rejects());
        if let Some(command) = received {
            if take(gate, command) {
                return Ok(WaitEnd::Answered);
            }
            continue;
        }
        let now = clock.now();
        if now >= deadline {
            return Ok(WaitEnd::Deadline);
        }
        if bus.termination_requested() {
            return Ok(WaitEnd::Stopped);
        }
        if let Some(r) = &mut resend {
            if r.clock.due(now) {
                r.states.publish(r.state)?;
                counters.resent_states += 1;
            }
        }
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
