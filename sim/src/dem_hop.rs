//! The monopod on a DEM bed: the foot is a box in the grains that moves along
//! z only (no rotation) under the grains' force, gravity and the motor; the
//! body is a point mass above it, moved by gravity and the motor alone (it
//! never touches the grains). Each control tick is a whole number of DEM
//! steps under the tick's motor force (zero-order hold), so a tick is a pure
//! function of the world and the force, bitwise the same for any thread count.
//!
//! Heights are measured from the undisturbed surface under the foot: the
//! height at which the foot's bottom, let down from above, meets its first
//! grain when the run starts. A touchdown is counted when the foot, having been
//! airborne (above that surface, or rising faster than [`AIRBORNE_SPEED_MPS`]
//! in its hole), is not rising and the grains push it up with more than
//! [`TOUCHDOWN_FORCE_N`]: where the ground meets it (a heap above the surface,
//! the refilled bottom of its hole), as a foot contact switch would tell; that
//! height is reported with the state. The disturbed bed is never re-settled
//! between hops.

use crate::hop_world::{frame_header, HopWorld, RobotReport, TickReport, WorldError};
use granhop_bus::{BusError, PublishFrame, RobotState, Sphere};
use granhop_config::RunConfig;
use granhop_dem::{DemWorld, Intruder, Motion, SceneError, StageTimes};
use granhop_model::{GroundPhase, HopperParams, HopperState};
use nalgebra::Vector3;

/// A foot rising faster than this, m/s, is airborne even below the surface
/// (grain noise on a resting foot stays far below it).
pub const AIRBORNE_SPEED_MPS: f64 = 0.05;
/// An airborne foot that is not rising has touched down when the grains push
/// it up with more than this, N (a grain's first contact at hop speeds gives
/// far more; a resting foot's grain noise is not airborne).
pub const TOUCHDOWN_FORCE_N: f64 = 0.1;
/// A foot in the bed moving down faster than this, m/s, is reported yielding;
/// slower, static.
pub const YIELDING_SPEED_MPS: f64 = 1e-3;
/// The run stops as "bed too shallow" when the foot's bottom comes within this
/// many sphere diameters of the floor (as `granhop intrude` does for a plate).
pub const FLOOR_CLEARANCE_DIAMETERS: f64 = 3.0;

/// The monopod on a DEM bed.
#[derive(Clone, Debug)]
pub struct DemHopWorld {
    /// The grains; intruder 0 is the foot.
    pub grains: DemWorld,
    /// Robot parameters.
    pub params: HopperParams,
    /// Height of the undisturbed surface under the foot, m above the floor.
    pub surface_z_m: f64,
    /// Body height above the surface, m.
    pub body_height_m: f64,
    /// Body velocity, m/s.
    pub body_velocity_mps: f64,
    /// Sim time, ns.
    pub time_ns: u64,
    /// Tick period, ns.
    pub tick_ns: u64,
    /// DEM steps per tick.
    pub substeps: u32,
    /// Touchdowns so far (the run starts at touchdown 1, t = 0).
    pub touchdown_count: u32,
    /// Sim time of the latest touchdown, ns.
    pub touchdown_time_ns: u64,
    /// Foot height at the latest touchdown, m.
    pub touchdown_foot_height_m: f64,
    /// Whether the foot has left the ground since the last touchdown.
    pub airborne: bool,
    /// Force applied during the last tick, N.
    pub applied_force_n: f64,
    /// Mean vertical grain force on the foot over the last tick, N (up > 0).
    pub ground_force_n: f64,
    floor_clearance_m: f64,
    /// Where the DEM steps' wall time went (logged at the run's end).
    stages: StageTimes,
}

impl DemHopWorld {
    /// The robot at its first touchdown on the settled bed `bed`: the foot's
    /// bottom on the highest resting sphere under it, the body the leg length
    /// above, both moving at `hop.impact_velocity_mps`.
    pub fn new(cfg: &RunConfig, bed: DemWorld) -> Result<Self, SceneError> {
        let p = cfg.robot;
        let [bx, by, _] = cfg.bed.box_size_m;
        let [cx, cy] = cfg.ground.foot_center_xy_m.unwrap_or([bx / 2.0, by / 2.0]);
        let size = Vector3::new(p.foot_width_m, p.foot_length_m, p.foot_thickness_m);
        // A nanometre up, so that rounding leaves the foot touching nothing.
        let surface_z_m = first_contact_height(&bed, [cx, cy], [size.x, size.y]) + 1e-9;
        let v0 = cfg.hop.impact_velocity_mps;
        let foot = Intruder::axis_aligned(
            Vector3::new(cx, cy, surface_z_m + size.z / 2.0),
            size,
            Motion::DynamicZ {
                mass_kg: p.foot_mass_kg,
                velocity_z: v0,
                external_z_n: 0.0,
            },
        );
        let grains = bed.with_intruders(vec![foot]);
        grains.check_intruders()?;
        Ok(Self {
            grains,
            params: p,
            surface_z_m,
            body_height_m: p.leg_length_m,
            body_velocity_mps: v0,
            time_ns: 0,
            tick_ns: cfg.timing.control_period_ns(),
            substeps: (cfg.timing.control_period_s() / cfg.step.dt_s).round() as u32,
            touchdown_count: 1,
            touchdown_time_ns: 0,
            touchdown_foot_height_m: 0.0,
            airborne: false,
            applied_force_n: 0.0,
            ground_force_n: 0.0,
            floor_clearance_m: FLOOR_CLEARANCE_DIAMETERS * 2.0 * cfg.bed.sphere_radius_m,
            stages: StageTimes::default(),
        })
    }

    /// The foot.
    pub fn foot(&self) -> &Intruder {
        &self.grains.intruders[0]
    }

    /// Foot bottom's height above the surface, m.
    pub fn foot_height_m(&self) -> f64 {
        self.foot().lowest_z() - self.surface_z_m
    }

    /// Foot velocity, m/s.
    pub fn foot_velocity_mps(&self) -> f64 {
        self.foot().velocity().z
    }

    /// The ground phase reported in the state (the grains decide the motion;
    /// this only names it).
    pub fn phase(&self) -> GroundPhase {
        if self.airborne {
            GroundPhase::Flight
        } else if self.foot_velocity_mps() < -YIELDING_SPEED_MPS {
            GroundPhase::Yielding
        } else {
            GroundPhase::Static
        }
    }

    /// One DEM step under the motor force `force_n`; the touchdown's offset
    /// into the step as a fraction of it (1: at its end, where the force is
    /// seen), if one happened.
    fn step(&mut self, force_n: f64) -> Result<Option<f64>, WorldError> {
        if let Motion::DynamicZ { external_z_n, .. } = &mut self.grains.intruders[0].motion {
            *external_z_n = -force_n;
        }
        self.grains.try_step_timed(&mut self.stages)?;
        let dt = self.grains.dt;
        let body_accel = force_n / self.params.body_mass_kg - self.params.gravity_mps2;
        self.body_height_m += self.body_velocity_mps * dt + 0.5 * body_accel * dt * dt;
        self.body_velocity_mps += body_accel * dt;
        let (q, v) = (self.foot_height_m(), self.foot_velocity_mps());
        let spacing_m = self.body_height_m - q;
        if spacing_m <= self.params.stroke_min_m || spacing_m >= self.params.stroke_max_m {
            return Err(WorldError::StrokeLimit { spacing_m });
        }
        let floor_gap_m = self.foot().lowest_z();
        if floor_gap_m < self.floor_clearance_m {
            return Err(WorldError::BedTooShallow {
                depth_m: q,
                floor_gap_m,
            });
        }
        if self.airborne && v <= 0.0 && self.foot().force.z > TOUCHDOWN_FORCE_N {
            self.airborne = false;
            self.touchdown_foot_height_m = q;
            return Ok(Some(1.0));
        }
        let pushed = self.foot().force.z > TOUCHDOWN_FORCE_N;
        if (q > 0.0 || v > AIRBORNE_SPEED_MPS) && !pushed {
            self.airborne = true;
        }
        Ok(None)
    }
}

impl HopWorld for DemHopWorld {
    fn tick(&mut self, force_n: f64) -> Result<TickReport, WorldError> {
        if !force_n.is_finite() {
            return Err(WorldError::NonFiniteForce(force_n));
        }
        let dt = self.grains.dt;
        let mut impulse = 0.0;
        let mut touchdown = false;
        for k in 0..self.substeps {
            let landed = self.step(force_n)?;
            impulse += self.foot().force.z * dt;
            if let Some(fraction) = landed {
                touchdown = true;
                self.touchdown_count += 1;
                let within_tick = (f64::from(k) + fraction) * dt * 1e9;
                self.touchdown_time_ns = self.time_ns + within_tick.round() as u64;
            }
        }
        self.time_ns += self.tick_ns;
        self.applied_force_n = force_n;
        self.ground_force_n = impulse / (self.tick_ns as f64 * 1e-9);
        Ok(TickReport { touchdown })
    }

    fn robot_state(&self) -> RobotState {
        RobotReport {
            time_ns: self.time_ns,
            robot: HopperState {
                body_height_m: self.body_height_m,
                foot_height_m: self.foot_height_m(),
                body_velocity_mps: self.body_velocity_mps,
                foot_velocity_mps: self.foot_velocity_mps(),
            },
            ground_force_n: self.ground_force_n,
            applied_force_n: self.applied_force_n,
            touchdown_time_ns: self.touchdown_time_ns,
            touchdown_foot_height_m: self.touchdown_foot_height_m,
            touchdown_count: self.touchdown_count,
            phase: self.phase(),
        }
        .message()
    }

    fn applied_force_n(&self) -> f64 {
        self.applied_force_n
    }

    fn sphere_count(&self) -> usize {
        self.grains.particles().len()
    }

    fn dem_stages(&self) -> Option<StageTimes> {
        Some(self.stages)
    }

    /// The bed's spheres in single precision, with their speeds.
    fn publish_frame(&self, frames: &impl PublishFrame, seq: u64) -> Result<(), BusError> {
        let c = self.foot().center;
        let header = frame_header(
            &self.params,
            &self.robot_state(),
            seq,
            [c.x, c.y],
            self.surface_z_m,
        );
        let p = self.grains.particles();
        frames.publish_frame(header, p.len(), |i| {
            let (x, v) = (p.position[i], p.velocity[i]);
            Sphere {
                position_m: [x.x as f32, x.y as f32, x.z as f32],
                radius_m: p.radius[i] as f32,
                speed_mps: v.norm() as f32,
            }
        })
    }
}

/// The lowest height of a foot's bottom face (centre `center`, `size` in x
/// and y) at which it overlaps no sphere of `bed`: the foot let down from
/// above meets its first grain there (0 on an empty bed).
pub fn first_contact_height(bed: &DemWorld, center: [f64; 2], size: [f64; 2]) -> f64 {
    let p = bed.particles();
    (0..p.len())
        .filter_map(|i| {
            let c = p.position[i];
            let r = p.radius[i];
            let dx = ((c.x - center[0]).abs() - size[0] / 2.0).max(0.0);
            let dy = ((c.y - center[1]).abs() - size[1] / 2.0).max(0.0);
            let d2 = dx * dx + dy * dy;
            (d2 < r * r).then(|| c.z + (r * r - d2).sqrt())
        })
        .fold(0.0, f64::max)
}
