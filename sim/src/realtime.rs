//! Real-time mode (`docs/ARCHITECTURE.md`, Time: real time): ticks paced to
//! the wall clock at the control
//! rate. At each tick the sim publishes the state, takes commands until the
//! tick ends (or until the one answering this state arrives), and steps the
//! world with the newest valid command held (zero-order hold), as a motor
//! driver would. The clock starts when the first command arrives (tick 0
//! waits for it up to `timing.startup_timeout_s`). A tick without a fresh command is a missed command; one
//! answering an earlier state is late (and still replaces an older one). Too
//! many missed ticks in a row apply the fallback and fail the run; a sim that
//! itself falls as many ticks behind the wall clock fails as `sim behind real
//! time` instead.

use crate::frames::FrameSchedule;
use crate::hop_world::{Counters, HopWorld};
use crate::process::{
    end_failed, fallback_force, finish, progress_or_stop, timed_tick, with_fallback, Outcome,
};
use granhop_bus::latency::{sleep_until, LatencyHistogram};
use granhop_bus::{
    failure, run_status, CommandGate, MotorCommand, Publish, PublishFrame, RobotState, Subscribe,
    Timeliness, Transport,
};
use granhop_config::RunConfig;
use std::time::{Duration, Instant};

/// What real-time mode counts besides the [`Counters`].
#[derive(Clone, Debug, Default)]
struct Deadlines {
    /// How late each tick started against the wall clock.
    tick_start: LatencyHistogram,
    /// Commands that answered an earlier state (applied, late).
    late_commands: u64,
    /// Ticks whose own work (receive, step) ran past the tick's end.
    overruns: u64,
}

/// Runs the ticks of a started run in real time until it ends.
pub(crate) fn run_ticks<T: Transport, W: HopWorld, F: PublishFrame>(
    bus: &T,
    cfg: &RunConfig,
    world: &mut W,
    (states, frames): (&impl Publish<RobotState>, &FrameSchedule<F>),
    commands: &impl Subscribe<MotorCommand>,
    mut counters: Counters,
) -> anyhow::Result<Outcome> {
    let period_ns = cfg.timing.control_period_ns();
    let period = Duration::from_nanos(period_ns);
    let max_time_ns = (cfg.run.max_sim_time_s * 1e9) as u64;
    let mut gate = CommandGate::new(cfg.robot.motor_force_limit_n);
    let mut held: Option<MotorCommand> = None;
    let mut deadlines = Deadlines::default();
    let mut consecutive_missed = 0;
    let mut start = Instant::now();
    let mut seq: u64 = 0;
    let outcome = loop {
        let tick_start = start + Duration::from_nanos(period_ns.saturating_mul(seq));
        sleep_until(tick_start);
        let behind = Instant::now().saturating_duration_since(tick_start);
        deadlines.tick_start.record(behind);
        if seq > 0 && behind >= period * cfg.timing.max_missed_ticks {
            // The sim's own lateness: its ticks would count as missed commands
            // and blame a controller that had nothing to answer.
            counters.fallback_active = true;
            tracing::warn!(
                seq,
                behind_s = behind.as_secs_f64(),
                "the sim fell behind real time"
            );
            let last = with_fallback(world.robot_state(), cfg.timing.fallback);
            break end_failed(bus, states, last, seq, counters, failure::SIM_BEHIND)?;
        }
        if let Some(stopped) =
            progress_or_stop(bus, cfg, world, (states, frames), seq, &mut counters)?
        {
            break stopped;
        }
        let state = counters.stamp(world.robot_state(), seq);
        states.publish(&state)?;
        // Tick 0 waits for the controller's first answer (as a motor driver
        // is armed before it runs); the wall clock starts with it.
        let tick_end = if seq == 0 {
            Instant::now() + Duration::from_secs_f64(cfg.timing.startup_timeout_s)
        } else {
            tick_start + period
        };
        let mut fresh = false;
        while !fresh {
            let left = tick_end.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            let Some(command) = commands.receive_timeout(left)? else {
                break;
            };
            match gate.check_realtime(&command, seq, state.sim_time_ns, held.map(|h| h.seq)) {
                Ok(timeliness) => {
                    fresh = timeliness == Timeliness::OnTime;
                    deadlines.late_commands += u64::from(timeliness == Timeliness::Late);
                    held = Some(command);
                }
                Err(reason) => gate.refuse(reason),
            }
        }
        if seq == 0 && fresh {
            start = Instant::now();
        }
        gate.note_wire_rejects(commands.wire_rejects());
        counters.rejects = gate.counts();
        counters.rejected = counters.rejects.total();
        if fresh {
            consecutive_missed = 0;
        } else {
            consecutive_missed += 1;
            counters.missed += 1;
        }
        if consecutive_missed >= cfg.timing.max_missed_ticks {
            counters.fallback_active = true;
            let last = with_fallback(world.robot_state(), cfg.timing.fallback);
            break end_failed(
                bus,
                states,
                last,
                seq + 1,
                counters,
                failure::CONTROLLER_SILENT,
            )?;
        }
        let force = match held {
            Some(c) if c.run_complete == 1 => {
                counters.run_status = run_status::FINISHED;
                break finish(bus, seq + 1, counters, || Ok(true))?;
            }
            Some(c) => c.force_n,
            None => fallback_force(cfg.timing.fallback, world.applied_force_n()),
        };
        counters.fallback_active = held.is_none();
        if let Err(e) = timed_tick(world, force, &mut counters) {
            tracing::error!(seq, error = %e, "physics step failed");
            break end_failed(bus, states, state, seq + 1, counters, e.failure_code())?;
        }
        if seq > 0 && Instant::now() > tick_end {
            deadlines.overruns += 1;
        }
        seq += 1;
        let now = world.robot_state();
        if now.sim_time_ns > max_time_ns {
            break end_failed(bus, states, now, seq, counters, failure::TIME_LIMIT)?;
        }
    };
    tracing::info!(
        ticks = outcome.ticks,
        missed_commands = counters.missed,
        late_commands = deadlines.late_commands,
        overruns = deadlines.overruns,
        tick_start_late = %deadlines.tick_start.summary(),
        "real-time ticks"
    );
    Ok(outcome)
}
