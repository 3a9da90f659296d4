//! The command gate: the sim's check of every command it receives against the
//! state it must answer (`docs/ARCHITECTURE.md`, Time). A pure check: the
//! sim's wait feeds it what arrives, it says what to do with each and counts
//! refusals by reason. Every command is untrusted: stale, non-finite or
//! out-of-range ones are counted and never applied.

use crate::wire::{same_message, WireRejects};
use crate::MotorCommand;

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

/// What the gate makes of one received command ([`CommandGate::admit`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Admission {
    /// Valid: apply it (in lockstep only an answer to this tick is).
    Accepted(Timeliness),
    /// A copy of an answer already judged (the controller's answer to a state
    /// the sim sent again): dropped, not a refusal.
    Repeat,
    /// Refused for this reason (counted).
    Refused(RejectReason),
}

/// The rule a command is admitted by: the clock mode's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdmissionRule {
    /// Lockstep: only the answer to this tick ([`CommandGate::check`]);
    /// copies of the last accepted or last stale answer are repeats.
    Lockstep,
    /// Real time: the newest valid command, a late one too, replaces the one
    /// held (`held_seq`) ([`CommandGate::check_realtime`]).
    RealTime {
        /// The `seq` of the command held now.
        held_seq: Option<u64>,
    },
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
    /// sent again (see [`CommandGate::admit`]).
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

    fn refuse(&mut self, reason: RejectReason) {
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

    /// Judges `command` received while the state `(seq, sim_time_ns)` waits
    /// for its answer, under `rule`, and counts a refusal. In lockstep a copy
    /// (bit for bit) of the command accepted last, or of the last one refused
    /// only as stale (finite, in range), is the controller's answer to a state
    /// sent again: a [`Admission::Repeat`], so that a late answer is one
    /// refusal however often its state was resent (a peer replaying such a
    /// command is counted so too). Copies of a non-finite, out-of-range or
    /// future command are each a refusal.
    pub fn admit(
        &mut self,
        command: &MotorCommand,
        seq: u64,
        sim_time_ns: u64,
        rule: AdmissionRule,
    ) -> Admission {
        let judged = match rule {
            AdmissionRule::RealTime { held_seq } => {
                self.check_realtime(command, seq, sim_time_ns, held_seq)
            }
            AdmissionRule::Lockstep => {
                let copy_of =
                    |last: Option<MotorCommand>| last.is_some_and(|l| same_message(&l, command));
                if copy_of(self.last_accepted) || copy_of(self.last_stale) {
                    self.repeats += 1;
                    return Admission::Repeat;
                }
                let judged = self.check(command, seq, sim_time_ns);
                match judged {
                    Ok(()) => self.last_accepted = Some(*command),
                    // A late answer from the controller is finite and in range.
                    Err(RejectReason::Stale) if self.check_content(command).is_ok() => {
                        self.last_stale = Some(*command);
                    }
                    Err(_) => {}
                }
                judged.map(|()| Timeliness::OnTime)
            }
        };
        match judged {
            Ok(timeliness) => Admission::Accepted(timeliness),
            Err(reason) => {
                self.refuse(reason);
                Admission::Refused(reason)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(seq: u64, force_n: f64) -> MotorCommand {
        MotorCommand {
            force_n,
            feedforward_n: force_n,
            control_phase: crate::control_phase::STANCE,
            ..MotorCommand::waiting(seq, seq * 1_000_000)
        }
    }

    /// What the lockstep gate makes of `arrivals` while state `seq` waits.
    fn lockstep(gate: &mut CommandGate, seq: u64, arrivals: &[MotorCommand]) -> Vec<Admission> {
        arrivals
            .iter()
            .map(|c| gate.admit(c, seq, seq * 1_000_000, AdmissionRule::Lockstep))
            .collect()
    }

    const ON_TIME: Admission = Admission::Accepted(Timeliness::OnTime);

    #[test]
    fn bad_commands_are_counted_by_reason_and_the_good_one_passes() {
        let mut gate = CommandGate::new(90.0);
        let arrivals = [
            command(4, 1.0),
            command(5, f64::NAN),
            command(5, 1e6),
            command(9, 1.0),
            command(5, 2.0),
        ];
        let judged = lockstep(&mut gate, 5, &arrivals);
        let refused = |r| Admission::Refused(r);
        assert_eq!(
            judged,
            [
                refused(RejectReason::Stale),
                refused(RejectReason::NonFinite),
                refused(RejectReason::OutOfRange),
                refused(RejectReason::Future),
                ON_TIME
            ]
        );
        let c = gate.counts();
        assert_eq!(
            (c.stale, c.non_finite, c.out_of_range, c.future),
            (1, 1, 1, 1)
        );
    }

    #[test]
    fn a_repeat_of_the_accepted_command_is_dropped_uncounted_but_an_altered_copy_is_stale() {
        let mut gate = CommandGate::new(90.0);
        assert_eq!(lockstep(&mut gate, 5, &[command(5, 2.0)]), [ON_TIME]);
        // The answer to state 5 sent again, a forged variant of it, then tick 6's.
        let judged = lockstep(
            &mut gate,
            6,
            &[command(5, 2.0), command(5, 3.0), command(6, 1.0)],
        );
        assert_eq!(
            judged,
            [
                Admission::Repeat,
                Admission::Refused(RejectReason::Stale),
                ON_TIME
            ]
        );
        assert_eq!(gate.repeats(), 1);
        assert_eq!(gate.counts().stale, 1);
        assert_eq!(gate.counts().total(), 1);
    }

    #[test]
    fn a_late_answer_is_one_refusal_however_often_its_state_was_resent() {
        let mut gate = CommandGate::new(90.0);
        // Tick 5 was missed; its answer and two copies (one per resend) come late.
        let late = [
            command(5, 2.0),
            command(5, 2.0),
            command(5, 2.0),
            command(6, 1.0),
        ];
        assert_eq!(lockstep(&mut gate, 6, &late).last(), Some(&ON_TIME));
        assert_eq!((gate.counts().stale, gate.repeats()), (1, 2));
        // Copies of a NaN command, current or stale, are each refused: no
        // resend makes one.
        let mut arrivals: Vec<MotorCommand> = [7, 7, 7, 2, 2, 2]
            .into_iter()
            .map(|seq| command(seq, f64::NAN))
            .collect();
        arrivals.push(command(7, 1.0));
        assert_eq!(lockstep(&mut gate, 7, &arrivals).last(), Some(&ON_TIME));
        let c = gate.counts();
        assert_eq!((c.non_finite, c.stale, gate.repeats()), (3, 4, 2));
    }

    #[test]
    fn in_real_time_a_late_command_replaces_an_older_one_but_not_a_newer() {
        let mut gate = CommandGate::new(90.0);
        let rule = |held_seq| AdmissionRule::RealTime { held_seq };
        let late = gate.admit(&command(4, 1.0), 6, 6_000_000, rule(Some(3)));
        assert_eq!(late, Admission::Accepted(Timeliness::Late));
        let older = gate.admit(&command(3, 1.0), 6, 6_000_000, rule(Some(4)));
        assert_eq!(older, Admission::Refused(RejectReason::Stale));
        let now = gate.admit(&command(6, 1.0), 6, 6_000_000, rule(Some(4)));
        assert_eq!(now, ON_TIME);
        assert_eq!(gate.counts().total(), 1);
    }
}
