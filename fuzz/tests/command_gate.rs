//! Fuzz target `command_gate`: motor commands as the iceoryx2 transport hands
//! them over, a `#[repr(C)]` struct of whatever bits a peer wrote into shared
//! memory, judged by the sim's `CommandGate` (built as the sim's tick loop
//! builds it, from `robot.motor_force_limit_n`).
//!
//! Every field of a `MotorCommand` is a number, so any bit pattern is a value;
//! the input sets each field from fuzz data (raw bits, or values next to the
//! force limit and to the state answered). The invariants: a command with a
//! non-finite force or one whose |force| is above the limit is never accepted,
//! by `check`, `check_realtime` or `admit`; each refusal has the reason the
//! gate's documentation gives (checked against an independent statement of
//! its rules); the lockstep `admit` over a tick's arrivals accounts for every
//! command it judged (refused, repeated or accepted).

mod common;

use bolero::TypeGenerator;
use common::Float;
use granhop_bus::command_gate::RejectReason;
use granhop_bus::{control_phase, Admission, AdmissionRule, CommandGate, MotorCommand, Timeliness};
use std::sync::atomic::{AtomicU64, Ordering};

/// A force limit a validated config can hold (finite, > 0).
#[derive(Clone, Copy, Debug, TypeGenerator)]
enum Limit {
    /// The default config's.
    Default,
    /// The smallest positive value.
    Tiny,
    /// `f64::MAX`.
    Max,
    /// Any positive finite value from these bits.
    Bits(u64),
}

impl Limit {
    fn get(self) -> f64 {
        let default = granhop_config::RunConfig::default()
            .robot
            .motor_force_limit_n;
        match self {
            Self::Default => default,
            Self::Tiny => f64::from_bits(1),
            Self::Max => f64::MAX,
            Self::Bits(bits) => {
                let v = f64::from_bits(bits).abs();
                if v.is_finite() && v > 0.0 {
                    v
                } else {
                    default
                }
            }
        }
    }
}

/// A `seq` or `sim_time_ns` relative to the state's, or any value.
#[derive(Clone, Copy, Debug, TypeGenerator)]
enum Rel {
    /// The state's own.
    Same,
    /// The state's plus this (wrapping).
    Plus(i8),
    /// Any value.
    Raw(u64),
}

impl Rel {
    fn get(self, base: u64) -> u64 {
        match self {
            Self::Same => base,
            Self::Plus(d) => base.wrapping_add_signed(i64::from(d)),
            Self::Raw(v) => v,
        }
    }
}

/// The fields of a `MotorCommand`, one fuzz value each.
#[derive(Clone, Copy, Debug, TypeGenerator)]
struct Fields {
    seq: Rel,
    sim_time_ns: Rel,
    force_n: Float,
    feedforward_n: Float,
    feedback_n: Float,
    plan_seq: u64,
    hop_index: u32,
    missed_plans: u32,
    late_ticks: u32,
    control_phase: u8,
    run_complete: u8,
}

impl Fields {
    fn command(&self, seq: u64, sim_time_ns: u64, limit: f64) -> MotorCommand {
        MotorCommand {
            seq: self.seq.get(seq),
            sim_time_ns: self.sim_time_ns.get(sim_time_ns),
            force_n: self.force_n.get(limit),
            feedforward_n: self.feedforward_n.get(limit),
            feedback_n: self.feedback_n.get(limit),
            plan_seq: self.plan_seq,
            hop_index: self.hop_index,
            missed_plans: self.missed_plans,
            late_ticks: self.late_ticks,
            // Mostly valid codes, so that the force checks are reached.
            control_phase: if self.control_phase < 128 {
                self.control_phase % (control_phase::SAFE + 1)
            } else {
                self.control_phase
            },
            run_complete: if self.run_complete < 128 {
                self.run_complete % 2
            } else {
                self.run_complete
            },
        }
    }
}

/// What arrives on the command queue.
#[derive(Clone, Copy, Debug, TypeGenerator)]
enum Arrival {
    /// A command.
    New(Fields),
    /// A copy of the `n`-th command before it (mod their number), as a
    /// resend or a replaying peer makes.
    Copy(u8),
}

/// One fuzz input: the gate, the state it waits on and what arrives.
#[derive(Clone, Debug, TypeGenerator)]
struct Input {
    limit: Limit,
    seq: u64,
    sim_time_ns: u64,
    /// The `seq` of the command held in real-time mode.
    held: Option<Rel>,
    #[generator(bolero::produce::<Vec<Arrival>>().with().len(1usize..=12))]
    arrivals: Vec<Arrival>,
}

/// Whether the command's content may be applied: finite forces, |force|
/// within the limit, valid codes.
fn content_ok(c: &MotorCommand, limit: f64) -> bool {
    let finite = c.force_n.is_finite() && c.feedforward_n.is_finite() && c.feedback_n.is_finite();
    finite
        && c.force_n.abs() <= limit
        && c.control_phase <= control_phase::SAFE
        && c.run_complete <= 1
}

/// The gate's rules for content, written out again.
fn content_reason(c: &MotorCommand, limit: f64) -> Result<(), RejectReason> {
    if ![c.force_n, c.feedforward_n, c.feedback_n]
        .iter()
        .all(|f| f.is_finite())
    {
        Err(RejectReason::NonFinite)
    } else if content_ok(c, limit) {
        Ok(())
    } else {
        Err(RejectReason::OutOfRange)
    }
}

/// The lockstep rules: the answer to `(seq, sim_time_ns)`, then its content.
fn lockstep_reason(c: &MotorCommand, seq: u64, t: u64, limit: f64) -> Result<(), RejectReason> {
    if c.seq < seq || (c.seq == seq && c.sim_time_ns != t) {
        Err(RejectReason::Stale)
    } else if c.seq > seq {
        Err(RejectReason::Future)
    } else {
        content_reason(c, limit)
    }
}

/// The real-time rules: not from the future, newer than the one held, then
/// its content.
fn realtime_reason(
    c: &MotorCommand,
    seq: u64,
    t: u64,
    held: Option<u64>,
    limit: f64,
) -> Result<Timeliness, RejectReason> {
    if c.seq > seq {
        return Err(RejectReason::Future);
    }
    if held.is_some_and(|h| c.seq <= h) || (c.seq == seq && c.sim_time_ns != t) {
        return Err(RejectReason::Stale);
    }
    content_reason(c, limit)?;
    Ok(if c.seq == seq {
        Timeliness::OnTime
    } else {
        Timeliness::Late
    })
}

/// How many inputs reached each outcome of the lockstep wait: a run that never
/// accepts, or never refuses, tests little.
struct Reached {
    accepted: AtomicU64,
    missed: AtomicU64,
    over_limit_refused: AtomicU64,
    non_finite_refused: AtomicU64,
}

static REACHED: Reached = Reached {
    accepted: AtomicU64::new(0),
    missed: AtomicU64::new(0),
    over_limit_refused: AtomicU64::new(0),
    non_finite_refused: AtomicU64::new(0),
};

fn count(slot: &AtomicU64) {
    slot.fetch_add(1, Ordering::Relaxed);
}

fn check(input: &Input) {
    let limit = input.limit.get();
    let (seq, t) = (input.seq, input.sim_time_ns);
    let held = input.held.map(|h| h.get(seq));
    let mut commands: Vec<MotorCommand> = Vec::new();
    for arrival in &input.arrivals {
        let c = match *arrival {
            Arrival::New(fields) => fields.command(seq, t, limit),
            Arrival::Copy(n) if !commands.is_empty() => {
                commands[commands.len() - 1 - usize::from(n) % commands.len()]
            }
            Arrival::Copy(_) => continue,
        };
        commands.push(c);
    }
    let gate = CommandGate::new(limit);
    for c in &commands {
        let lockstep = gate.check(c, seq, t);
        assert_eq!(lockstep, lockstep_reason(c, seq, t, limit), "{c:?}");
        let realtime = gate.check_realtime(c, seq, t, held);
        assert_eq!(realtime, realtime_reason(c, seq, t, held, limit), "{c:?}");
        if lockstep.is_ok() || realtime.is_ok() {
            assert!(
                c.force_n.is_finite() && c.force_n.abs() <= limit,
                "accepted {} N with a {limit} N limit",
                c.force_n
            );
        }
    }

    // The lockstep wait over the tick's arrivals: judged in order until one
    // is accepted.
    let mut gate = CommandGate::new(limit);
    let mut taken = 0;
    let mut outcome = None;
    for c in &commands {
        taken += 1;
        if let Admission::Accepted(_) = gate.admit(c, seq, t, AdmissionRule::Lockstep) {
            outcome = Some(*c);
            break;
        }
    }
    let counts = gate.counts();
    if counts.out_of_range > 0 {
        count(&REACHED.over_limit_refused);
    }
    if counts.non_finite > 0 {
        count(&REACHED.non_finite_refused);
    }
    let accepted = match outcome {
        Some(c) => {
            assert!(
                content_ok(&c, limit),
                "accepted {c:?} with a {limit} N limit"
            );
            assert_eq!(
                (c.seq, c.sim_time_ns),
                (seq, t),
                "accepted another tick's answer"
            );
            count(&REACHED.accepted);
            1
        }
        None => {
            assert!(
                commands
                    .iter()
                    .all(|c| lockstep_reason(c, seq, t, limit).is_err()),
                "missed although a valid answer came"
            );
            count(&REACHED.missed);
            0
        }
    };
    assert_eq!(
        u64::from(counts.total()) + gate.repeats() + accepted,
        taken as u64,
        "every command taken is refused, repeated or accepted: {counts:?}"
    );
}

static CHECKED: AtomicU64 = AtomicU64::new(0);

#[test]
fn command_gate() {
    bolero::check!(name = "command_gate")
        .with_type::<Input>()
        .with_iterations(4_000_000)
        .for_each(|input| {
            common::count(&CHECKED);
            check(input);
        });
    common::say_checked("command_gate", &CHECKED);
    for (what, n) in [
        ("accepted", &REACHED.accepted),
        ("missed", &REACHED.missed),
        ("refused as out of range", &REACHED.over_limit_refused),
        ("refused as non-finite", &REACHED.non_finite_refused),
    ] {
        let n = n.load(Ordering::Relaxed);
        eprintln!("command_gate: {n} inputs {what}");
        assert!(n > 0, "no input was {what}: the inputs miss a path");
    }
}

/// The gate refuses every non-finite or over-limit force: the cases spelled out.
#[test]
fn the_gate_refuses_non_finite_and_over_limit_forces() {
    let limit = 90.0;
    let gate = CommandGate::new(limit);
    let ok = MotorCommand {
        force_n: limit,
        control_phase: control_phase::STANCE,
        ..MotorCommand::waiting(5, 5_000_000)
    };
    assert_eq!(gate.check(&ok, 5, 5_000_000), Ok(()));
    for force_n in [
        f64::NAN,
        -f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::from_bits(limit.to_bits() + 1),
        -f64::from_bits(limit.to_bits() + 1),
        f64::MAX,
    ] {
        let c = MotorCommand { force_n, ..ok };
        assert!(gate.check(&c, 5, 5_000_000).is_err(), "{force_n}");
        assert!(
            gate.check_realtime(&c, 5, 5_000_000, None).is_err(),
            "{force_n}"
        );
    }
}
