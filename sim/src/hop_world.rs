//! What the sim process runs: a world of the monopod on some ground, advanced
//! one control tick at a time under a motor force — the RFT spring
//! ([`crate::RftWorld`]) or a DEM bed ([`crate::DemHopWorld`]) — and the
//! bookkeeping the process stamps on each state it publishes.

use granhop_bus::{failure, BusError, FrameHeader, PublishFrame, RobotState};
use granhop_dem::StageTimes;
use granhop_model::{GroundPhase, HopperParams, HopperState, StepError};

/// A world the sim process can run in lockstep. Each tick is a pure function
/// of the world and the force: no clock, no I/O.
pub trait HopWorld {
    /// Advances one control tick under the motor force `force_n`. On an error
    /// the world is left as the failing step made it; the process reports the
    /// state from before the tick.
    fn tick(&mut self, force_n: f64) -> Result<TickReport, WorldError>;
    /// The robot's state now, without the process's counters (`seq` 0).
    fn robot_state(&self) -> RobotState;
    /// The force applied during the last tick, N.
    fn applied_force_n(&self) -> f64;
    /// Spheres a particle frame of this world holds (none on the RFT spring).
    fn sphere_count(&self) -> usize;
    /// Publishes the world now as particle frame `seq`: the foot, the body
    /// and every sphere, written in place into the publisher's sample.
    fn publish_frame(&self, frames: &impl PublishFrame, seq: u64) -> Result<(), BusError>;
    /// Where the DEM steps' wall time has gone so far, stage by stage (none
    /// on the RFT spring, which has no stages).
    fn dem_stages(&self) -> Option<StageTimes> {
        None
    }
}

/// The header of a particle frame showing the robot of `params` in `state`,
/// its foot centred over `foot_xy_m` of a bed whose surface is at `surface_z_m`
/// (spheres, count and send time are the port's).
pub fn frame_header(
    params: &HopperParams,
    state: &RobotState,
    seq: u64,
    foot_xy_m: [f64; 2],
    surface_z_m: f64,
) -> FrameHeader {
    let [x, y] = foot_xy_m;
    let foot_center_z = surface_z_m + state.foot_height_m + params.foot_thickness_m / 2.0;
    FrameHeader {
        seq,
        sim_time_ns: state.sim_time_ns,
        foot_center_m: [x, y, foot_center_z],
        foot_size_m: [
            params.foot_width_m,
            params.foot_length_m,
            params.foot_thickness_m,
        ],
        body_center_m: [x, y, surface_z_m + state.body_height_m],
        surface_z_m,
        ..FrameHeader::default()
    }
}

/// What a world knows of the robot now; [`RobotReport::message`] makes the
/// state message of it (`seq` and the process's counters zero).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotReport {
    /// Sim time, ns.
    pub time_ns: u64,
    /// Heights (from the surface) and velocities.
    pub robot: HopperState,
    /// Mean ground force on the foot over the last tick, N.
    pub ground_force_n: f64,
    /// Force applied during the last tick, N.
    pub applied_force_n: f64,
    /// Sim time of the latest touchdown, ns.
    pub touchdown_time_ns: u64,
    /// Foot height at the latest touchdown, m.
    pub touchdown_foot_height_m: f64,
    /// Touchdowns so far.
    pub touchdown_count: u32,
    /// Ground phase now.
    pub phase: GroundPhase,
}

impl RobotReport {
    /// The state message, before the process stamps it.
    pub fn message(&self) -> RobotState {
        let r = &self.robot;
        RobotState {
            seq: 0,
            sim_time_ns: self.time_ns,
            body_height_m: r.body_height_m,
            foot_height_m: r.foot_height_m,
            body_velocity_mps: r.body_velocity_mps,
            foot_velocity_mps: r.foot_velocity_mps,
            ground_force_n: self.ground_force_n,
            applied_force_n: self.applied_force_n,
            touchdown_time_ns: self.touchdown_time_ns,
            touchdown_foot_height_m: self.touchdown_foot_height_m,
            touchdown_count: self.touchdown_count,
            missed_commands: 0,
            rejected_commands: 0,
            ground_phase: self.phase as u8,
            fallback_active: 0,
            run_status: 0,
            failure: 0,
        }
    }
}

/// What one tick did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickReport {
    /// Whether a touchdown happened during the tick.
    pub touchdown: bool,
}

/// Why a tick could not be completed.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The hopper on the RFT spring (stroke end stop, non-finite, Zeno).
    #[error(transparent)]
    Hopper(#[from] StepError),
    /// The DEM step went wrong (a non-finite or escaped sphere).
    #[error(transparent)]
    Grains(#[from] granhop_dem::StepFault),
    /// The leg reached an end stop of its stroke on the DEM bed.
    #[error("leg stroke limit reached on the DEM bed: q_b - q_f = {spacing_m:.6} m")]
    StrokeLimit {
        /// Spacing `q_b − q_f` then, m.
        spacing_m: f64,
    },
    /// The foot came within three sphere diameters of the floor.
    #[error(
        "bed too shallow: the foot's bottom is {floor_gap_m:.4} m above the floor at depth {depth_m:.4} m \
         (a deeper bed, or a slower impact)"
    )]
    BedTooShallow {
        /// The foot's height below the surface, m (< 0).
        depth_m: f64,
        /// Its lowest point's height above the floor, m.
        floor_gap_m: f64,
    },
    /// The motor force is not finite.
    #[error("non-finite motor force {0}")]
    NonFiniteForce(f64),
}

impl WorldError {
    /// The failure code a state message reports for this error.
    pub fn failure_code(&self) -> u8 {
        match self {
            Self::Hopper(StepError::StrokeLimit { .. }) | Self::StrokeLimit { .. } => {
                failure::STROKE_LIMIT
            }
            Self::BedTooShallow { .. } => failure::BED_TOO_SHALLOW,
            Self::Hopper(_) | Self::Grains(_) | Self::NonFiniteForce(_) => failure::PHYSICS,
        }
    }
}

/// The sim's bookkeeping that goes into each state message.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Ticks that missed their deadline.
    pub missed: u32,
    /// Commands refused.
    pub rejected: u32,
    /// Commands refused, by reason.
    pub rejects: granhop_bus::RejectCounts,
    /// Whether the last tick applied the fallback.
    pub fallback_active: bool,
    /// Run status code.
    pub run_status: u8,
    /// Failure code.
    pub failure: u8,
    /// Lockstep: states published again for want of an answer (logged at the
    /// end, not part of the state message).
    pub resent_states: u64,
    /// Lockstep: repeated answers to a state sent again, dropped (logged).
    pub repeated_commands: u64,
    /// Particle frames published (not part of the state message).
    pub frames_published: u64,
    /// Wall time spent in the world's ticks (the physics alone), ns; logged
    /// at the end, never part of a message.
    pub tick_wall_ns: u64,
    /// Where the DEM steps' wall time went so far, stage by stage (none on
    /// the RFT spring); logged at the end, never part of a message.
    pub dem_stages: Option<StageTimes>,
}

impl Counters {
    /// `state` as the message of tick `seq`, with these counters and status.
    pub fn stamp(&self, state: RobotState, seq: u64) -> RobotState {
        RobotState {
            seq,
            missed_commands: self.missed,
            rejected_commands: self.rejected,
            fallback_active: u8::from(self.fallback_active),
            run_status: self.run_status,
            failure: self.failure,
            ..state
        }
    }
}
