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
//! after twice that, and so on up to a second (`granhop_bus::resend`); the
//! controller answers a repeated state with its first answer, and the gate
//! drops copies of the command it accepted last.

use crate::clock::Clock;
use crate::hop_world::Counters;
use granhop_bus::resend::ResendClock;
use granhop_bus::{CommandGate, MotorCommand, Publish, RobotState, Subscribe, Transport};
use std::time::{Duration, Instant};

/// Longest slice of a blocking wait, so a stop request is seen promptly.
pub(crate) const WAIT_SLICE: Duration = Duration::from_millis(20);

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
            slice_end = slice_end.min(r.clock.next());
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
