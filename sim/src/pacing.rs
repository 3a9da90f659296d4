//! The clock modes as strategies of the one tick loop (`docs/ARCHITECTURE.md`,
//! Time): when a tick starts, how long it waits for its command, what a
//! received command does, and what is applied.
//!
//! * [`Lockstep`]: a tick starts when the previous one ends, waits for the
//!   command answering its state until a wall-clock deadline (sending the
//!   state again meanwhile) and applies that command, or the fallback.
//! * [`RealTime`]: ticks paced to the clock at the control rate. A tick takes
//!   commands until it ends (or the one answering its state arrives) and
//!   applies the newest valid command held (zero-order hold), as a motor
//!   driver would. The clock starts when the first command arrives (tick 0
//!   waits for it up to `timing.startup_timeout_s`). A command answering an
//!   earlier state is late and still replaces an older one. A sim that falls
//!   `timing.max_missed_ticks` behind the clock fails as `sim behind real
//!   time`: its ticks would count as missed commands and blame a controller
//!   that had nothing to answer.

use crate::clock::Clock;
use crate::hop_world::Counters;
use granhop_bus::latency::LatencyHistogram;
use granhop_bus::{
    failure, Admission, AdmissionRule, CommandGate, MotorCommand, RobotState, Timeliness,
};
use granhop_config::RunConfig;
use std::time::{Duration, Instant};

/// What a tick applies once its wait is over.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TickCommand {
    /// The command to apply; `None`: the fallback.
    pub apply: Option<MotorCommand>,
    /// Whether a command answering this tick's state came.
    pub fresh: bool,
}

/// A clock mode.
pub(crate) trait Pacing {
    /// Waits for tick `seq` to start; `Some(failure code)` when the sim cannot
    /// keep the pace.
    fn start_tick(&mut self, seq: u64) -> Option<u8>;
    /// Until when tick `seq` waits for its command.
    fn deadline(&self, seq: u64) -> Instant;
    /// After how long without an answer the tick's state is sent again.
    fn resend_after(&self) -> Option<Duration>;
    /// Judges a received command with the gate; `true` when the tick has its
    /// answer.
    fn offer(&mut self, gate: &mut CommandGate, command: MotorCommand, state: &RobotState) -> bool;
    /// What tick `seq` applies, once its wait is over.
    fn take(&mut self, seq: u64) -> TickCommand;
    /// After tick `seq`'s step.
    fn end_tick(&mut self, seq: u64);
    /// Logs what the mode counted, once the run is over.
    fn report(&self, ticks: u64, counters: &Counters);
}

/// Lockstep with sim time: see the module documentation.
pub(crate) struct Lockstep<'c, C> {
    clock: &'c C,
    startup: Duration,
    tick_deadline: Duration,
    resend_after: Duration,
    answer: Option<MotorCommand>,
}

impl<'c, C: Clock> Lockstep<'c, C> {
    /// The lockstep timing of `cfg` on `clock`.
    pub(crate) fn new(cfg: &RunConfig, clock: &'c C) -> Self {
        Self {
            clock,
            startup: Duration::from_secs_f64(cfg.timing.startup_timeout_s),
            tick_deadline: Duration::from_secs_f64(cfg.timing.tick_deadline_s),
            resend_after: Duration::from_secs_f64(cfg.timing.state_resend_s),
            answer: None,
        }
    }
}

impl<C: Clock> Pacing for Lockstep<'_, C> {
    fn start_tick(&mut self, _seq: u64) -> Option<u8> {
        None
    }

    fn deadline(&self, seq: u64) -> Instant {
        let wait = if seq == 0 {
            self.startup
        } else {
            self.tick_deadline
        };
        self.clock.now() + wait
    }

    fn resend_after(&self) -> Option<Duration> {
        Some(self.resend_after)
    }

    fn offer(&mut self, gate: &mut CommandGate, command: MotorCommand, state: &RobotState) -> bool {
        let admission = gate.admit(
            &command,
            state.seq,
            state.sim_time_ns,
            AdmissionRule::Lockstep,
        );
        if matches!(admission, Admission::Accepted(_)) {
            self.answer = Some(command);
        }
        self.answer.is_some()
    }

    fn take(&mut self, _seq: u64) -> TickCommand {
        let apply = self.answer.take();
        TickCommand {
            apply,
            fresh: apply.is_some(),
        }
    }

    fn end_tick(&mut self, _seq: u64) {}

    fn report(&self, _ticks: u64, _counters: &Counters) {}
}

/// Real time at the control rate: see the module documentation.
pub(crate) struct RealTime<'c, C> {
    clock: &'c C,
    period: Duration,
    startup: Duration,
    max_behind: Duration,
    /// When tick 0's clock started (reset when the first command comes).
    start: Instant,
    tick_start: Instant,
    held: Option<MotorCommand>,
    fresh: bool,
    /// How late each tick started against the clock.
    tick_start_late: LatencyHistogram,
    /// Commands that answered an earlier state (applied, late).
    late_commands: u64,
    /// Ticks whose own work (receive, step) ran past the tick's end.
    overruns: u64,
}

impl<'c, C: Clock> RealTime<'c, C> {
    /// The real-time pacing of `cfg` on `clock`.
    pub(crate) fn new(cfg: &RunConfig, clock: &'c C) -> Self {
        let period = Duration::from_nanos(cfg.timing.control_period_ns());
        let now = clock.now();
        Self {
            clock,
            period,
            startup: Duration::from_secs_f64(cfg.timing.startup_timeout_s),
            max_behind: period * cfg.timing.max_missed_ticks,
            start: now,
            tick_start: now,
            held: None,
            fresh: false,
            tick_start_late: LatencyHistogram::default(),
            late_commands: 0,
            overruns: 0,
        }
    }
}

impl<C: Clock> Pacing for RealTime<'_, C> {
    fn start_tick(&mut self, seq: u64) -> Option<u8> {
        let period_ns = self.period.as_nanos() as u64;
        self.tick_start = self.start + Duration::from_nanos(period_ns.saturating_mul(seq));
        self.clock.sleep_until(self.tick_start);
        let behind = self.clock.now().saturating_duration_since(self.tick_start);
        self.tick_start_late.record(behind);
        self.fresh = false;
        if seq > 0 && behind >= self.max_behind {
            tracing::warn!(
                seq,
                behind_s = behind.as_secs_f64(),
                "the sim fell behind real time"
            );
            return Some(failure::SIM_BEHIND);
        }
        None
    }

    fn deadline(&self, seq: u64) -> Instant {
        // Tick 0 waits for the controller's first answer (as a motor driver
        // is armed before it runs); the clock starts with it.
        if seq == 0 {
            self.clock.now() + self.startup
        } else {
            self.tick_start + self.period
        }
    }

    fn resend_after(&self) -> Option<Duration> {
        None
    }

    fn offer(&mut self, gate: &mut CommandGate, command: MotorCommand, state: &RobotState) -> bool {
        let rule = AdmissionRule::RealTime {
            held_seq: self.held.map(|h| h.seq),
        };
        if let Admission::Accepted(timeliness) =
            gate.admit(&command, state.seq, state.sim_time_ns, rule)
        {
            self.fresh = timeliness == Timeliness::OnTime;
            self.late_commands += u64::from(timeliness == Timeliness::Late);
            self.held = Some(command);
        }
        self.fresh
    }

    fn take(&mut self, seq: u64) -> TickCommand {
        if seq == 0 && self.fresh {
            self.start = self.clock.now();
        }
        TickCommand {
            apply: self.held,
            fresh: self.fresh,
        }
    }

    fn end_tick(&mut self, seq: u64) {
        if seq > 0 && self.clock.now() > self.tick_start + self.period {
            self.overruns += 1;
        }
    }

    fn report(&self, ticks: u64, counters: &Counters) {
        tracing::info!(
            ticks,
            missed_commands = counters.missed,
            late_commands = self.late_commands,
            overruns = self.overruns,
            tick_start_late = %self.tick_start_late.summary(),
            "real-time ticks"
        );
    }
}

#[cfg(test)]
mod tests;
