//! The sim process: opens its ports, waits for its peers, and runs the
//! configured world in the configured clock mode through the one tick loop
//! (`docs/ARCHITECTURE.md`, Time). After the run the process stays until asked
//! to stop, so that its last samples remain readable by the recorder.

use crate::bed_scene::{default_bed_cache, prepare_bed};
use crate::clock::WallClock;
use crate::dem_hop::DemHopWorld;
use crate::frames::FrameSchedule;
use crate::hop_world::{Counters, HopWorld};
use crate::pacing::{Lockstep, RealTime};
use crate::run_end::end_failed;
use crate::tick_loop::{run_ticks, SimPorts};
use crate::world::RftWorld;
use granhop_bus::{failure, FrameTransport, MotorCommand, RobotState, Topic, Transport};
use granhop_config::{ClockMode, GroundWorld, RunConfig};
use std::time::{Duration, Instant};

pub use crate::run_end::Outcome;
pub use crate::tick_loop::PROGRESS_PREFIX;

/// Who must be listening before tick 0.
#[derive(Clone, Copy, Debug)]
pub struct Peers {
    /// Wait for a recorder on state and command as well as the controller.
    pub recorder: bool,
}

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
        spheres = world.grains.particles().len(),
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
    let counters = Counters::default();
    if !wait_for_peers(bus, cfg, peers, frames.enabled())? {
        let code = if bus.termination_requested() {
            failure::TERMINATED
        } else {
            failure::CONTROLLER_SILENT
        };
        return end_failed(bus, &states, world.robot_state(), 0, counters, code);
    }
    let ports = SimPorts {
        states: &states,
        frames: &frames,
        commands: &commands,
    };
    let clock = WallClock;
    match cfg.timing.mode {
        ClockMode::Lockstep => {
            let mut pacing = Lockstep::new(cfg, &clock);
            run_ticks(bus, cfg, &mut world, ports, (&mut pacing, &clock), counters)
        }
        ClockMode::RealTime => {
            let mut pacing = RealTime::new(cfg, &clock);
            run_ticks(bus, cfg, &mut world, ports, (&mut pacing, &clock), counters)
        }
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
