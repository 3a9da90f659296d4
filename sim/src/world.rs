//! The RFT world: the hybrid hopper of `granhop_model` with touchdown bookkeeping,
//! stepped per control tick with the configured number of physics steps.

use crate::hop_world::{frame_header, HopWorld, RobotReport, TickReport, WorldError};
use granhop_bus::{BusError, PublishFrame, RobotState, Sphere};
use granhop_config::{ConfigError, RunConfig};
use granhop_model::{GroundPhase, GroundSpring, HopperParams, HopperState, StepError};

/// The world's whole state: a pure function of the config and the commands applied.
#[derive(Clone, Debug, PartialEq)]
pub struct RftWorld {
    /// The robot.
    pub state: HopperState,
    /// Robot parameters.
    pub params: HopperParams,
    /// The world's ground.
    pub ground: GroundSpring,
    /// Sim time, ns.
    pub time_ns: u64,
    /// Tick period, ns.
    pub tick_ns: u64,
    /// Physics steps per tick.
    pub substeps: u32,
    /// Touchdowns so far (the run starts at touchdown 1, t = 0).
    pub touchdown_count: u32,
    /// Sim time of the latest touchdown, ns.
    pub touchdown_time_ns: u64,
    /// Ground phase now.
    pub phase: GroundPhase,
    /// Force applied during the last tick, N.
    pub applied_force_n: f64,
    /// Mean ground force over the last tick, N.
    pub ground_force_n: f64,
}

impl RftWorld {
    /// The world at the first touchdown of the run described by `cfg`.
    pub fn new(cfg: &RunConfig) -> Result<Self, ConfigError> {
        let params = cfg.robot;
        let ground = cfg.world_ground()?;
        let state = params.touchdown_state(cfg.hop.impact_velocity_mps);
        Ok(Self {
            state,
            params,
            ground,
            time_ns: 0,
            tick_ns: cfg.timing.control_period_ns(),
            substeps: cfg.timing.substeps(),
            touchdown_count: 1,
            touchdown_time_ns: 0,
            phase: GroundPhase::classify(&state, &params, &ground, 0.0),
            applied_force_n: 0.0,
            ground_force_n: 0.0,
        })
    }

    /// Advances one control tick under the motor force `force_n`. Pure: no clock,
    /// no I/O; the result depends only on the world and the force.
    pub fn tick(&mut self, force_n: f64) -> Result<TickReport, StepError> {
        let dt = self.tick_ns as f64 * 1e-9 / f64::from(self.substeps);
        let mut impulse = 0.0;
        let mut touchdown = false;
        for k in 0..self.substeps {
            let r = granhop_model::step(&mut self.state, &self.params, &self.ground, force_n, dt)?;
            impulse += r.mean_ground_force_n * dt;
            // A foot that ended the last step in flight and starts this one yielding
            // touched down on the step boundary.
            let on_boundary =
                self.phase == GroundPhase::Flight && r.initial_phase == GroundPhase::Yielding;
            if let Some(offset) = r.touchdown_offset_s.or(on_boundary.then_some(0.0)) {
                touchdown = true;
                self.touchdown_count += 1;
                let within_tick = (f64::from(k) * dt + offset) * 1e9;
                self.touchdown_time_ns = self.time_ns + within_tick.round() as u64;
            }
            self.phase = r.phase;
        }
        self.time_ns += self.tick_ns;
        self.applied_force_n = force_n;
        self.ground_force_n = impulse / (self.tick_ns as f64 * 1e-9);
        Ok(TickReport { touchdown })
    }
}

impl HopWorld for RftWorld {
    fn tick(&mut self, force_n: f64) -> Result<TickReport, WorldError> {
        Ok(RftWorld::tick(self, force_n)?)
    }

    fn robot_state(&self) -> RobotState {
        RobotReport {
            time_ns: self.time_ns,
            robot: self.state,
            ground_force_n: self.ground_force_n,
            applied_force_n: self.applied_force_n,
            touchdown_time_ns: self.touchdown_time_ns,
            // The spring acts below the undisturbed surface, wherever the foot
            // turned down.
            touchdown_foot_height_m: 0.0,
            touchdown_count: self.touchdown_count,
            phase: self.phase,
        }
        .message()
    }

    fn applied_force_n(&self) -> f64 {
        self.applied_force_n
    }

    fn sphere_count(&self) -> usize {
        0
    }

    /// The foot and body over the origin, on a surface at z = 0.
    fn publish_frame(&self, frames: &impl PublishFrame, seq: u64) -> Result<(), BusError> {
        let header = frame_header(&self.params, &self.robot_state(), seq, [0.0, 0.0], 0.0);
        frames.publish_frame(header, 0, |_| Sphere::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_commands_give_bitwise_identical_worlds_for_any_substeps() {
        let mut cfg = RunConfig::default();
        // A push that yields the foot, stops it and lifts the body, within the stroke.
        let forces: Vec<f64> = (0..150)
            .map(|k| 20.0 + 2.0 * (k as f64 * 0.05).sin())
            .collect();
        let run = |cfg: &RunConfig| {
            let mut w = RftWorld::new(cfg).expect("world");
            for f in &forces {
                w.tick(*f).expect("tick");
            }
            w
        };
        let a = run(&cfg);
        let b = run(&cfg);
        assert_eq!(
            a.state.body_height_m.to_bits(),
            b.state.body_height_m.to_bits()
        );
        assert_eq!(
            a.state.foot_height_m.to_bits(),
            b.state.foot_height_m.to_bits()
        );
        cfg.timing.physics_dt_s = 1e-4;
        let fine = run(&cfg);
        assert!((fine.state.foot_height_m - a.state.foot_height_m).abs() < 1e-10);
        assert_eq!(fine.touchdown_count, a.touchdown_count);
    }

    #[test]
    fn a_dropped_robot_touches_down_and_records_the_time() {
        let mut w = RftWorld::new(&RunConfig::default()).expect("world");
        // Released at rest with the foot 5 cm up: free fall to touchdown at √(2h/g).
        w.state = granhop_model::HopperState {
            body_height_m: 0.3,
            foot_height_m: 0.05,
            body_velocity_mps: 0.0,
            foot_velocity_mps: 0.0,
        };
        let mut ticks = 0;
        while !w.tick(0.0).expect("tick").touchdown {
            ticks += 1;
            assert!(ticks < 1000, "no touchdown");
        }
        assert_eq!(w.touchdown_count, 2);
        let expected_ns = (2.0 * 0.05 / 9.81f64).sqrt() * 1e9;
        assert!(
            (w.touchdown_time_ns as f64 - expected_ns).abs() < 1.0,
            "{} vs {expected_ns}",
            w.touchdown_time_ns
        );
    }
}
