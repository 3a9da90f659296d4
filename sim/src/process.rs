//! The sim process: publish state(k) → wait for command(k) until the deadline →
//! step → k+1 (`docs/ARCHITECTURE.md`, Time: lockstep). A missed or refused
//! command gets the fallback; too many missed ticks in a row, a stroke end
//! stop, or the time limit end the run as failed. After the run the process stays until asked to stop, so that its last
//! samples remain readable by the recorder.

use crate::bed_scene::{default_bed_cache, prepare_bed};
use crate::command_wait::{await_command, TickPorts};
use crate::dem_hop::DemHopWorld;
use crate::frames::FrameSchedule;
use crate::hop_world::{Counters, HopWorld};
use crate::world::RftWorld;
use granhop_bus::{
    failure, run_status, CommandGate, FrameTransport, GateOutcome, MotorCommand, Publish,
    PublishFrame, RobotState, Topic, Transport,
};
use granhop_config::{ClockMode, Fallback, GroundWorld, RunConfig};
use std::io::Write;
use std::time::{Duration, Instant};

/// Who must be listening before tick 0.
#[derive(Clone, Copy, Debug)]
pub struct Peers {
    /// Wait for a recorder on state and command as well as the controller.
    pub recorder: bool,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// Run status code.
    pub run_status: u8,
    /// Failure code.
    pub failure: u8,
    /// Ticks completed.
    pub ticks: u64,
}

/// Ticks between checks for a stop request while commands keep coming.
const TERMINATION_CHECK_TICKS: u64 = 16;
/// Longest slice of a blocking wait, so a stop request is seen promptly.
pub(crate) const WAIT_SLICE: Duration = Duration::from_millis(20);
/// How long the process stays after the run if nobody stops it.
const LINGER: Duration = Duration::from_secs(3);
/// Ticks between the progress lines the sim prints (by sim time, not the
/// wall clock, so the loop reads no clock for them).
const PROGRESS_TICKS: u64 = 100;
/// The start of a progress line on stderr (`granhop run` turns them into a bar).
pub const PROGRESS_PREFIX: &str = "progress sim_time_s=";

/// How long it stays at least, even when asked to stop, so the recorder can read
/// the last samples (a publisher that exits takes unread samples with it).
const MIN_LINGER: Duration = Duration::from_millis(300);

/// Runs the configured world (`ground.world`) in lockstep until the run ends,
/// then lingers until stopped. A DEM bed is loaded from the bed cache
/// (`$GRANHOP_BED_CACHE` or `~/.cache/granhop/beds`), settled first if it is
/// not there.
pub fn run<T: Transport + FrameTransport>(
    bus: &T,
    cfg: &RunConfig,
    peers: Peers,
) -> anyhow::Result<Outcome> {
    match cfg.ground.world {
        GroundWorld::Rft => run_world(bus, cfg, peers, RftWorld::new(cfg)?),
        GroundWorld::Dem => run_world(bus, cfg, peers, dem_world(cfg)?),
    }
}

/// The DEM world of `cfg`: its bed loaded from the bed cache
/// (`$GRANHOP_BED_CACHE` or `~/.cache/granhop/beds`), settled first if it is
/// not there, with the foot placed on it.
pub fn dem_world(cfg: &RunConfig) -> anyhow::Result<DemHopWorld> {
    let speed = cfg.hop.impact_velocity_mps.abs();
    let prepared = prepare_bed(
        &cfg.bed,
        &cfg.contact,
        &cfg.step,
        speed,
        &default_bed_cache(),
        &mut |_| {},
    )?;
    if let Some(steps) = prepared.settled_steps {
        tracing::info!(steps, snapshot = %prepared.snapshot.display(), "settled the bed");
    }
    let world = DemHopWorld::new(cfg, prepared.world)?;
    tracing::info!(
        spheres = world.grains.particles.len(),
        surface_z_m = world.surface_z_m,
        "foot placed on the DEM bed"
    );
    Ok(world)
}

/// Runs `world` in the configured clock mode until the run ends, then lingers
/// until stopped.
fn run_world<T: Transport + FrameTransport, W: HopWorld>(
    bus: &T,
    cfg: &RunConfig,
    peers: Peers,
    mut world: W,
) -> anyhow::Result<Outcome> {
    let states = bus.publisher::<RobotState>(Topic::State)?;
    let commands = bus.subscriber::<MotorCommand>(Topic::Command)?;
    let frames = FrameSchedule::open(bus, cfg, &world)?;
    let mut counters = Counters::default();
    if !wait_for_peers(bus, cfg, peers, frames.enabled())? {
        let code = if bus.termination_requested() {
            failure::TERMINATED
        } else {
            failure::CONTROLLER_SILENT
        };
        return end_failed(bus, &states, world.robot_state(), 0, counters, code);
    }
    if cfg.timing.mode == ClockMode::RealTime {
        return crate::realtime::run_ticks(
            bus,
            cfg,
            &mut world,
            (&states, &frames),
            &commands,
            counters,
        );
    }
    let mut gate = CommandGate::new(cfg.robot.motor_force_limit_n);
    let resend_after = Duration::from_secs_f64(cfg.timing.state_resend_s);
    let max_time_ns = (cfg.run.max_sim_time_s * 1e9) as u64;
    let mut consecutive_missed = 0;
    let mut seq = 0;
    loop {
        let outputs = (&states, &frames);
        if let Some(stopped) = progress_or_stop(bus, cfg, &world, outputs, seq, &mut counters)? {
            return Ok(stopped);
        }
        let state = counters.stamp(world.robot_state(), seq);
        states.publish(&state)?;
        let timeout = if seq == 0 {
            cfg.timing.startup_timeout_s
        } else {
            cfg.timing.tick_deadline_s
        };
        let deadline = Instant::now() + Duration::from_secs_f64(timeout);
        let ports = TickPorts {
            states: &states,
            commands: &commands,
        };
        let outcome = await_command(
            bus,
            &mut gate,
            &ports,
            &state,
            resend_after,
            deadline,
            &mut counters,
        )?;
        let force = match outcome {
            Some(GateOutcome::Command(c)) => {
                if c.run_complete == 1 {
                    let counters = Counters {
                        run_status: run_status::FINISHED,
                        ..counters
                    };
                    return finish(bus, seq + 1, counters, || Ok(true));
                }
                consecutive_missed = 0;
                counters.fallback_active = false;
                c.force_n
            }
            Some(GateOutcome::Missed) => {
                consecutive_missed += 1;
                counters.missed += 1;
                counters.fallback_active = true;
                fallback_force(cfg.timing.fallback, world.applied_force_n())
            }
            None => {
                // Asked to stop: the motor goes to the fallback and the run is failed.
                counters.fallback_active = true;
                let last = with_fallback(world.robot_state(), cfg.timing.fallback);
                return end_failed(bus, &states, last, seq + 1, counters, failure::TERMINATED);
            }
        };
        counters.rejects = gate.counts();
        counters.rejected = counters.rejects.total();
        if consecutive_missed >= cfg.timing.max_missed_ticks {
            return end_failed(
                bus,
                &states,
                world.robot_state(),
                seq + 1,
                counters,
                failure::CONTROLLER_SILENT,
            );
        }
        if let Err(e) = timed_tick(&mut world, force, &mut counters) {
            // The tick did not complete: report the world as it was at its start.
            tracing::error!(seq, error = %e, "physics step failed");
            let code = e.failure_code();
            return end_failed(bus, &states, state, seq + 1, counters, code);
        }
        seq += 1;
        let now = world.robot_state();
        if now.sim_time_ns > max_time_ns {
            return end_failed(bus, &states, now, seq, counters, failure::TIME_LIMIT);
        }
    }
}

/// Every tick's housekeeping in either clock mode before the tick's state: a
/// particle frame when one is due, a progress line every [`PROGRESS_TICKS`],
/// and a stop request seen even while the controller answers every tick
/// (checked every few ticks: the check is a system call), which ends the run
/// as failed with the fallback applied.
pub(crate) fn progress_or_stop<T: Transport, W: HopWorld, F: PublishFrame>(
    bus: &T,
    cfg: &RunConfig,
    world: &W,
    (states, frames): (&impl Publish<RobotState>, &FrameSchedule<F>),
    seq: u64,
    counters: &mut Counters,
) -> anyhow::Result<Option<Outcome>> {
    frames.on_tick(world, seq, counters)?;
    if seq % PROGRESS_TICKS == 0 && seq > 0 {
        let t = world.robot_state().sim_time_ns as f64 * 1e-9;
        // Not eprintln!: a closed stderr (the launcher died) must not panic.
        let _ = writeln!(std::io::stderr().lock(), "{PROGRESS_PREFIX}{t:.3}");
    }
    if seq % TERMINATION_CHECK_TICKS == 0 && seq > 0 && bus.termination_requested() {
        counters.fallback_active = true;
        let last = with_fallback(world.robot_state(), cfg.timing.fallback);
        return end_failed(bus, states, last, seq, *counters, failure::TERMINATED).map(Some);
    }
    Ok(None)
}

/// `world.tick(force_n)`, its wall time added to the counters.
pub(crate) fn timed_tick<W: HopWorld>(
    world: &mut W,
    force_n: f64,
    counters: &mut Counters,
) -> Result<crate::TickReport, crate::WorldError> {
    let started = Instant::now();
    let ticked = world.tick(force_n);
    counters.tick_wall_ns += started.elapsed().as_nanos() as u64;
    ticked
}

pub(crate) fn fallback_force(fallback: Fallback, applied_n: f64) -> f64 {
    match fallback {
        Fallback::ZeroForce => 0.0,
        Fallback::Hold => applied_n,
    }
}

/// `state` with the fallback as its applied force (the motor's last word).
pub(crate) fn with_fallback(state: RobotState, fallback: Fallback) -> RobotState {
    RobotState {
        applied_force_n: fallback_force(fallback, state.applied_force_n),
        ..state
    }
}

/// Waits until the controller (and the recorder, if expected, on frames too
/// when `frames` are published) subscribe and someone publishes commands.
fn wait_for_peers<T: Transport + FrameTransport>(
    bus: &T,
    cfg: &RunConfig,
    peers: Peers,
    frames: bool,
) -> anyhow::Result<bool> {
    let need_state = 1 + usize::from(peers.recorder);
    // The sim's own command subscriber counts too.
    let need_command = 1 + usize::from(peers.recorder);
    let deadline = Instant::now() + Duration::from_secs_f64(cfg.timing.startup_timeout_s);
    while Instant::now() < deadline && !bus.termination_requested() {
        let ready = bus.subscriber_count::<RobotState>(Topic::State)? >= need_state
            && bus.subscriber_count::<MotorCommand>(Topic::Command)? >= need_command
            && bus.publisher_count::<MotorCommand>(Topic::Command)? >= 1
            && (!(frames && peers.recorder) || bus.frame_subscriber_count()? >= 1);
        if ready {
            return Ok(true);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    Ok(false)
}

/// Publishes `last` as the failed run's final state (tick `seq`) and lingers.
pub(crate) fn end_failed<T: Transport>(
    bus: &T,
    states: &impl Publish<RobotState>,
    last: RobotState,
    seq: u64,
    mut counters: Counters,
    code: u8,
) -> anyhow::Result<Outcome> {
    counters.run_status = run_status::FAILED;
    counters.failure = code;
    tracing::warn!(seq, reason = failure::name(code), "run failed");
    let last = counters.stamp(last, seq);
    finish(bus, seq, counters, || Ok(states.publish_to_all(&last)?))
}

/// Logs the run's counters and lingers (see [`LINGER`]). `send_last` sends the
/// run's final state, if it has one, and says whether every subscriber got it:
/// it is sent again while lingering until they all have (a recorder that fell
/// behind has a full buffer, and the final state is what tells it the run is
/// over).
pub(crate) fn finish<T: Transport>(
    bus: &T,
    ticks: u64,
    counters: Counters,
    mut send_last: impl FnMut() -> anyhow::Result<bool>,
) -> anyhow::Result<Outcome> {
    let mut delivered = send_last()?;
    let r = counters.rejects;
    tracing::info!(
        ticks,
        missed = counters.missed,
        rejected_non_finite = r.non_finite,
        rejected_out_of_range = r.out_of_range,
        rejected_stale = r.stale,
        rejected_future = r.future,
        rejected_wrong_version = r.wire.wrong_version,
        rejected_wrong_type = r.wire.wrong_type,
        rejected_wrong_length = r.wire.wrong_length,
        resent_states = counters.resent_states,
        repeated_commands = counters.repeated_commands,
        frames_published = counters.frames_published,
        tick_wall_s = counters.tick_wall_ns as f64 * 1e-9,
        "run over"
    );
    let start = Instant::now();
    let (at_least, at_most) = (start + MIN_LINGER, start + LINGER);
    while Instant::now() < at_most && !(Instant::now() >= at_least && bus.termination_requested()) {
        std::thread::sleep(Duration::from_millis(5));
        if !delivered {
            delivered = send_last()?;
        }
    }
    if !delivered {
        tracing::warn!("the final state did not reach every subscriber (one fell behind)");
    }
    Ok(Outcome {
        run_status: counters.run_status,
        failure: counters.failure,
        ticks,
    })
}
