//! The sim's side of the lockstep protocol (`docs/ARCHITECTURE.md`, Time:
//! lockstep): after publishing
//! state `k` it waits, until a wall-clock deadline, for the command answering `k`.
//! Every command is untrusted: stale, non-finite or out-of-range ones are counted
//! by reason and never applied.

use crate::transport::{BusError, Subscribe};
use crate::wire::{same_message, WireRejects};
use crate::MotorCommand;
use std::time::Instant;

/// Why a command was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RejectReason {
    /// A force or field that is NaN or infinite.
    NonFinite,
    /// A force beyond the motor limit, or a code outside its range.
    OutOfRange,
    /// An answer to an earlier state (or to this `seq` at another sim time).
    Stale,
    /// An answer to a state not yet published.
    Future,
}

/// Refused commands, by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RejectCounts {
    /// See [`RejectReason::NonFinite`].
    pub non_finite: u32,
    /// See [`RejectReason::OutOfRange`].
    pub out_of_range: u32,
    /// See [`RejectReason::Stale`].
    pub stale: u32,
    /// See [`RejectReason::Future`].
    pub future: u32,
    /// Bytes that were not a command at all (wrong version, type or length),
    /// refused by the transport before the gate saw them.
    pub wire: WireRejects,
}

impl RejectCounts {
    /// All refusals.
    pub fn total(&self) -> u32 {
        self.non_finite + self.out_of_range + self.stale + self.future + self.wire.total()
    }

    fn count(&mut self, reason: RejectReason) {
        let slot = match reason {
            RejectReason::NonFinite => &mut self.non_finite,
            RejectReason::OutOfRange => &mut self.out_of_range,
            RejectReason::Stale => &mut self.stale,
            RejectReason::Future => &mut self.future,
        };
        *slot = slot.saturating_add(1);
    }
}

/// Whether a command accepted in real-time mode answers the current tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Timeliness {
    /// It answers the state of this tick.
    OnTime,
    /// It answers an earlier state (arrived after that tick ended).
    Late,
}

/// What waiting for a tick's command produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GateOutcome {
    /// A valid command for this tick.
    Command(MotorCommand),
    /// No valid command before the deadline.
    Missed,
}

/// Validates commands against the state they must answer.
#[derive(Clone, Debug)]
pub struct CommandGate {
    force_limit_n: f64,
    counts: RejectCounts,
    last_accepted: Option<MotorCommand>,
    last_stale: Option<MotorCommand>,
    repeats: u64,
}

impl CommandGate {
    /// A gate admitting forces up to `force_limit_n` in magnitude.
    pub fn new(force_limit_n: f64) -> Self {
        Self {
            force_limit_n,
            counts: RejectCounts::default(),
            last_accepted: None,
            last_stale: None,
            repeats: 0,
        }
    }

    /// Copies of the command accepted last, or of a well-formed one refused
    /// last as stale, dropped and not counted as refusals: the controller's answers to a state the sim
    /// sent again (see [`CommandGate::await_command`]).
    pub fn repeats(&self) -> u64 {
        self.repeats
    }

    /// Refusals so far.
    pub fn counts(&self) -> RejectCounts {
        self.counts
    }

    /// Checks `command` as the answer to the state `(seq, sim_time_ns)`.
    pub fn check(
        &self,
        command: &MotorCommand,
        seq: u64,
        sim_time_ns: u64,
    ) -> Result<(), RejectReason> {
        if command.seq < seq || (command.seq == seq && command.sim_time_ns != sim_time_ns) {
            return Err(RejectReason::Stale);
        }
        if command.seq > seq {
            return Err(RejectReason::Future);
        }
        self.check_content(command)
    }

    /// Checks `command` in real-time mode, where the sim holds the newest valid
    /// command (`held_seq`) and a late answer to an earlier state still
    /// replaces an older one.
    pub fn check_realtime(
        &self,
        command: &MotorCommand,
        seq: u64,
        sim_time_ns: u64,
        held_seq: Option<u64>,
    ) -> Result<Timeliness, RejectReason> {
        if command.seq > seq {
            return Err(RejectReason::Future);
        }
        let outdated = held_seq.is_some_and(|held| command.seq <= held);
        if outdated || (command.seq == seq && command.sim_time_ns != sim_time_ns) {
            return Err(RejectReason::Stale);
        }
        self.check_content(command)?;
        Ok(if command.seq == seq {
            Timeliness::OnTime
        } else {
            Timeliness::Late
        })
    }

    /// Counts a refusal found by [`CommandGate::check_realtime`].
    pub fn refuse(&mut self, reason: RejectReason) {
        self.counts.count(reason);
    }

    /// Records the transport's refusals of received bytes.
    pub fn note_wire_rejects(&mut self, rejects: WireRejects) {
        self.counts.wire = rejects;
    }

    fn check_content(&self, command: &MotorCommand) -> Result<(), RejectReason> {
        let forces = [command.force_n, command.feedforward_n, command.feedback_n];
        if forces.iter().any(|f| !f.is_finite()) {
            return Err(RejectReason::NonFinite);
        }
        if command.force_n.abs() > self.force_limit_n
            || command.control_phase > crate::control_phase::SAFE
            || command.run_complete > 1
        {
            return Err(RejectReason::OutOfRange);
        }
        Ok(())
    }

    /// Receives until a valid command for `(seq, sim_time_ns)` arrives or the
    /// deadline passes; everything else received meanwhile is counted and
    /// dropped. A copy (bit for bit) of the command accepted last, or of the
    /// last one refused only as stale (finite, in range), is the controller's
    /// answer to a state sent again: it is
    /// dropped and counted as a repeat, so that a late answer is one refusal
    /// however often its state was resent (a peer replaying such a command is
    /// counted so too). Copies of a non-finite, out-of-range or future command
    /// are each a refusal.
    pub fn await_command(
        &mut self,
        commands: &impl Subscribe<MotorCommand>,
        seq: u64,
        sim_time_ns: u64,
        deadline: Instant,
    ) -> Result<GateOutcome, BusError> {
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let received = commands.receive_timeout(left)?;
            self.note_wire_rejects(commands.wire_rejects());
            let Some(command) = received else {
                return Ok(GateOutcome::Missed);
            };
            let copy_of =
                |last: Option<MotorCommand>| last.is_some_and(|l| same_message(&l, &command));
            if copy_of(self.last_accepted) || copy_of(self.last_stale) {
                self.repeats += 1;
                continue;
            }
            match self.check(&command, seq, sim_time_ns) {
                Ok(()) => {
                    self.last_accepted = Some(command);
                    return Ok(GateOutcome::Command(command));
                }
                Err(reason) => {
                    // A late answer from the controller is finite and in range.
                    if reason == RejectReason::Stale && self.check_content(&command).is_ok() {
                        self.last_stale = Some(command);
                    }
                    self.refuse(reason);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::in_process::InProcess;
    use crate::{Publish, Topic, Transport};
    use std::time::Duration;

    /// A command subscriber and a publisher to it.
    fn command_ports() -> (
        <InProcess as Transport>::Subscriber<MotorCommand>,
        <InProcess as Transport>::Publisher<MotorCommand>,
    ) {
        let bus = InProcess::default();
        let sub = bus.subscriber::<MotorCommand>(Topic::Command).expect("sub");
        let publisher = bus.publisher::<MotorCommand>(Topic::Command).expect("pub");
        (sub, publisher)
    }

    fn command(seq: u64, force_n: f64) -> MotorCommand {
        MotorCommand {
            seq,
            sim_time_ns: seq * 1_000_000,
            force_n,
            feedforward_n: force_n,
            feedback_n: 0.0,
            plan_seq: 0,
            hop_index: 0,
            missed_plans: 0,
            late_ticks: 0,
            control_phase: crate::control_phase::STANCE,
            run_complete: 0,
        }
    }

    #[test]
    fn bad_commands_are_counted_by_reason_and_the_good_one_passes() {
        let (sub, publisher) = command_ports();
        for c in [
            command(4, 1.0),
            command(5, f64::NAN),
            command(5, 1e6),
            command(9, 1.0),
            command(5, 2.0),
        ] {
            publisher.publish(&c).expect("publish");
        }
        let mut gate = CommandGate::new(90.0);
        let deadline = Instant::now() + Duration::from_secs(5);
        let got = gate
            .await_command(&sub, 5, 5_000_000, deadline)
            .expect("bus");
        assert_eq!(got, GateOutcome::Command(command(5, 2.0)));
        let c = gate.counts();
        assert_eq!(
            (c.stale, c.non_finite, c.out_of_range, c.future),
            (1, 1, 1, 1)
        );
        let missed = gate
            .await_command(
                &sub,
                6,
                6_000_000,
                Instant::now() + Duration::from_millis(20),
            )
            .expect("bus");
        assert_eq!(missed, GateOutcome::Missed);
    }

    #[test]
    fn a_repeat_of_the_accepted_command_is_dropped_uncounted_but_an_altered_copy_is_stale() {
        let (sub, publisher) = command_ports();
        let mut gate = CommandGate::new(90.0);
        let deadline = Instant::now() + Duration::from_secs(5);
        publisher.publish(&command(5, 2.0)).expect("publish");
        let first = gate.await_command(&sub, 5, 5_000_000, deadline);
        assert_eq!(first.expect("bus"), GateOutcome::Command(command(5, 2.0)));
        // The answer to state 5 sent again, a forged variant of it, then tick 6's.
        for c in [command(5, 2.0), command(5, 3.0), command(6, 1.0)] {
            publisher.publish(&c).expect("publish");
        }
        let next = gate.await_command(&sub, 6, 6_000_000, deadline);
        assert_eq!(next.expect("bus"), GateOutcome::Command(command(6, 1.0)));
        assert_eq!(gate.repeats(), 1);
        assert_eq!(gate.counts().stale, 1);
        assert_eq!(gate.counts().total(), 1);
    }

    #[test]
    fn a_late_answer_is_one_refusal_however_often_its_state_was_resent() {
        let (sub, publisher) = command_ports();
        let mut gate = CommandGate::new(90.0);
        // Tick 5 was missed; its answer and two copies (one per resend) come late.
        for c in [
            command(5, 2.0),
            command(5, 2.0),
            command(5, 2.0),
            command(6, 1.0),
        ] {
            publisher.publish(&c).expect("publish");
        }
        let deadline = Instant::now() + Duration::from_secs(5);
        let got = gate.await_command(&sub, 6, 6_000_000, deadline);
        assert_eq!(got.expect("bus"), GateOutcome::Command(command(6, 1.0)));
        assert_eq!((gate.counts().stale, gate.repeats()), (1, 2));
        // Copies of a NaN command, current or stale, are each refused: no
        // resend makes one.
        for seq in [7, 7, 7, 2, 2, 2] {
            publisher.publish(&command(seq, f64::NAN)).expect("publish");
        }
        publisher.publish(&command(7, 1.0)).expect("publish");
        let got = gate.await_command(&sub, 7, 7_000_000, deadline);
        assert_eq!(got.expect("bus"), GateOutcome::Command(command(7, 1.0)));
        let c = gate.counts();
        assert_eq!((c.non_finite, c.stale, gate.repeats()), (3, 4, 2));
    }
}
