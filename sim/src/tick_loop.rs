//! The sim's one tick loop, in either clock mode ([`crate::pacing`]): publish
//! state(k) → take the command for k → step → k+1. A missed tick gets the
//! fallback; too many missed ticks in a row, a failed step, a stop request or
//! the time limit end the run as failed, a command marked `run_complete` ends
//! it as finished ([`crate::run_end`]).

use crate::clock::Clock;
use crate::command_wait::{receive_commands, Resend, WaitEnd};
use crate::frames::FrameSchedule;
use crate::hop_world::{Counters, HopWorld};
use crate::pacing::Pacing;
use crate::run_end::{end_failed, fallback_force, finish, with_fallback, Outcome};
use granhop_bus::resend::ResendClock;
use granhop_bus::{
    failure, run_status, CommandGate, MotorCommand, Publish, PublishFrame, RobotState, Subscribe,
    Transport,
};
use granhop_config::RunConfig;
use std::io::Write;

/// Ticks between checks for a stop request while commands keep coming.
const TERMINATION_CHECK_TICKS: u64 = 16;
/// Ticks between the progress lines the sim prints (by sim time, not the
/// wall clock, so the loop reads no clock for them).
const PROGRESS_TICKS: u64 = 100;
/// The start of a progress line on stderr (`granhop run` turns them into a bar).
pub const PROGRESS_PREFIX: &str = "progress sim_time_s=";

/// The sim's ports: its state publisher, the particle frames, its command
/// subscriber.
pub(crate) struct SimPorts<'a, S, F, C> {
    /// Robot state.
    pub states: &'a S,
    /// Particle frames, when due.
    pub frames: &'a FrameSchedule<F>,
    /// Motor commands.
    pub commands: &'a C,
}

/// Runs the ticks of a started run, paced by `pacing` on `clock`, until the
/// run ends; then lingers until stopped.
pub(crate) fn run_ticks<T, W, S, F, C>(
    bus: &T,
    cfg: &RunConfig,
    world: &mut W,
    ports: SimPorts<'_, S, F, C>,
    (pacing, clock): (&mut impl Pacing, &impl Clock),
    mut counters: Counters,
) -> anyhow::Result<Outcome>
where
    T: Transport,
    W: HopWorld,
    S: Publish<RobotState>,
    F: PublishFrame,
    C: Subscribe<MotorCommand>,
{
    let fallback = cfg.timing.fallback;
    let max_time_ns = (cfg.run.max_sim_time_s * 1e9) as u64;
    let mut gate = CommandGate::new(cfg.robot.motor_force_limit_n);
    let mut consecutive_missed = 0;
    let mut seq: u64 = 0;
    let states = ports.states;
    let outcome = loop {
        if let Some(code) = pacing.start_tick(seq) {
            counters.fallback_active = true;
            let last = with_fallback(world.robot_state(), fallback);
            break end_failed(bus, states, last, seq, counters, code)?;
        }
        if let Some(stopped) = progress_or_stop(bus, cfg, world, &ports, seq, &mut counters)? {
            break stopped;
        }
        let state = counters.stamp(world.robot_state(), seq);
        states.publish(&state)?;
        let resend = pacing.resend_after().map(|after| Resend {
            clock: ResendClock::new(after, clock.now()),
            states,
            state: &state,
        });
        let wait = receive_commands(
            bus,
            (ports.commands, &mut gate),
            clock,
            pacing.deadline(seq),
            resend,
            &mut counters,
            |gate, command| pacing.offer(gate, command, &state),
        )?;
        counters.repeated_commands = gate.repeats();
        if wait == WaitEnd::Stopped {
            // Asked to stop: the motor goes to the fallback and the run is failed.
            counters.fallback_active = true;
            let last = with_fallback(world.robot_state(), fallback);
            break end_failed(bus, states, last, seq + 1, counters, failure::TERMINATED)?;
        }
        let tick = pacing.take(seq);
        counters.rejects = gate.counts();
        counters.rejected = counters.rejects.total();
        if tick.fresh {
            consecutive_missed = 0;
        } else {
            consecutive_missed += 1;
            counters.missed += 1;
        }
        counters.fallback_active = tick.apply.is_none();
        if consecutive_missed >= cfg.timing.max_missed_ticks {
            counters.fallback_active = true;
            let last = with_fallback(world.robot_state(), fallback);
            let code = failure::CONTROLLER_SILENT;
            break end_failed(bus, states, last, seq + 1, counters, code)?;
        }
        let force = match tick.apply {
            Some(c) if c.run_complete == 1 => {
                counters.run_status = run_status::FINISHED;
                break finish(bus, seq + 1, counters, || Ok(true))?;
            }
            Some(c) => c.force_n,
            None => fallback_force(fallback, world.applied_force_n()),
        };
        let started = clock.now();
        let ticked = world.tick(force);
        counters.tick_wall_ns += clock.now().saturating_duration_since(started).as_nanos() as u64;
        counters.dem_stages = world.dem_stages();
        if let Err(e) = ticked {
            // The tick did not complete: report the world as it was at its start.
            tracing::error!(seq, error = %e, "physics step failed");
            break end_failed(bus, states, state, seq + 1, counters, e.failure_code())?;
        }
        pacing.end_tick(seq);
        seq += 1;
        let now = world.robot_state();
        if now.sim_time_ns > max_time_ns {
            break end_failed(bus, states, now, seq, counters, failure::TIME_LIMIT)?;
        }
    };
    pacing.report(outcome.ticks, &counters);
    Ok(outcome)
}

/// Every tick's housekeeping before the tick's state: a particle frame when
/// one is due, a progress line every [`PROGRESS_TICKS`], and a stop request
/// seen even while the controller answers every tick (checked every few
/// ticks: the check is a system call), which ends the run as failed with the
/// fallback applied.
fn progress_or_stop<T: Transport, W: HopWorld, S: Publish<RobotState>, F: PublishFrame, C>(
    bus: &T,
    cfg: &RunConfig,
    world: &W,
    ports: &SimPorts<'_, S, F, C>,
    seq: u64,
    counters: &mut Counters,
) -> anyhow::Result<Option<Outcome>> {
    ports.frames.on_tick(world, seq, counters)?;
    if seq % PROGRESS_TICKS == 0 && seq > 0 {
        let t = world.robot_state().sim_time_ns as f64 * 1e-9;
        // Not eprintln!: a closed stderr (the launcher died) must not panic.
        let _ = writeln!(std::io::stderr().lock(), "{PROGRESS_PREFIX}{t:.3}");
    }
    if seq % TERMINATION_CHECK_TICKS == 0 && seq > 0 && bus.termination_requested() {
        counters.fallback_active = true;
        let last = with_fallback(world.robot_state(), cfg.timing.fallback);
        let code = failure::TERMINATED;
        return end_failed(bus, ports.states, last, seq, *counters, code).map(Some);
    }
    Ok(None)
}
