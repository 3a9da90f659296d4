//! The lockstep wait for a tick's command (`docs/ARCHITECTURE.md`, Time:
//! lockstep), with the state sent
//! again while no answer comes.
//!
//! Zenoh's reliability holds only while a link holds: when a link goes down
//! and comes back, messages in flight on it are lost. A lost state or command
//! would stall the tick until its deadline and then apply the fallback, so a
//! brief outage would change the run. Instead the sim publishes the same state
//! again after `timing.state_resend_s` without an answer, then after twice that,
//! and so on up to a second; the controller answers a repeated state with its first answer,
//! and the gate drops copies of the command it accepted last.

use crate::hop_world::Counters;
use crate::process::WAIT_SLICE;
use granhop_bus::{
    CommandGate, GateOutcome, MotorCommand, Publish, RobotState, Subscribe, Transport,
};
use std::time::{Duration, Instant};

/// The ports of one tick's wait: the commands to take, and the state publisher
/// that sends the tick's state again.
pub(crate) struct TickPorts<'a, S, C> {
    /// The sim's state publisher.
    pub states: &'a S,
    /// The sim's command subscriber.
    pub commands: &'a C,
}

/// The longest interval between resends (unless `timing.state_resend_s` is
/// longer): within a long deadline, a link that comes back after an outage
/// carries the state again within a second.
const MAX_RESEND_INTERVAL: Duration = Duration::from_secs(1);

/// When the tick's state is next sent again: the interval doubles after each
/// resend up to [`MAX_RESEND_INTERVAL`], so a controller that is merely slow (a
/// planner still solving before tick 0) gets a few copies, not a flood.
struct ResendClock {
    interval: Duration,
    cap: Duration,
    next: Instant,
}

impl ResendClock {
    fn new(first: Duration) -> Self {
        Self {
            interval: first,
            cap: first.max(MAX_RESEND_INTERVAL),
            next: Instant::now() + first,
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

/// Waits for the command answering `state` until `deadline`, in slices so a
/// stop request ends the wait, sending `state` again `resend_after` without an
/// answer and then on the doubling resend clock;
/// `None` when asked to stop. Resends and repeated answers are counted in
/// `counters`.
pub(crate) fn await_command<T, S, C>(
    bus: &T,
    gate: &mut CommandGate,
    ports: &TickPorts<'_, S, C>,
    state: &RobotState,
    resend_after: Duration,
    deadline: Instant,
    counters: &mut Counters,
) -> anyhow::Result<Option<GateOutcome>>
where
    T: Transport,
    S: Publish<RobotState>,
    C: Subscribe<MotorCommand>,
{
    let mut resend = ResendClock::new(resend_after);
    let outcome = loop {
        let slice_end = deadline.min(Instant::now() + WAIT_SLICE).min(resend.next);
        let now =
            match gate.await_command(ports.commands, state.seq, state.sim_time_ns, slice_end)? {
                GateOutcome::Command(c) => break Some(GateOutcome::Command(c)),
                GateOutcome::Missed => Instant::now(),
            };
        if now >= deadline {
            break Some(GateOutcome::Missed);
        }
        if bus.termination_requested() {
            break None;
        }
        if resend.due(now) {
            ports.states.publish(state)?;
            counters.resent_states += 1;
        }
    };
    counters.repeated_commands = gate.repeats();
    Ok(outcome)
}

#[cfg(test)]
mod tests {
    use super::ResendClock;
    use std::time::Duration;

    #[test]
    fn resends_come_at_doubling_intervals_up_to_a_second() {
        let first = Duration::from_millis(50);
        let mut clock = ResendClock::new(first);
        let start = clock.next - first;
        let at = |ms| start + Duration::from_millis(ms);
        let due: Vec<u64> = (0..=4000).filter(|&ms| clock.due(at(ms))).collect();
        // Doubling up to the one-second cap.
        assert_eq!(due, [50, 150, 350, 750, 1550, 2550, 3550]);
    }
}
