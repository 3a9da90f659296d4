//! The one place where bus messages meet the model: a state message's
//! heights and velocities as a [`HopperState`], its centre of mass, and what
//! a plan must fit to be followed by a robot.

use crate::{PlanExpectation, RobotState};
use granhop_model::{HopperParams, HopperState};

impl RobotState {
    /// The heights and velocities of the state.
    pub fn hopper_state(&self) -> HopperState {
        HopperState {
            body_height_m: self.body_height_m,
            foot_height_m: self.foot_height_m,
            body_velocity_mps: self.body_velocity_mps,
            foot_velocity_mps: self.foot_velocity_mps,
        }
    }

    /// CoM height and velocity of the robot of `params` in this state:
    /// `(m_b q + m_f q_f) / (m_b + m_f)` for heights and for velocities.
    pub fn centre_of_mass(&self, params: &HopperParams) -> (f64, f64) {
        let robot = self.hopper_state();
        (robot.com_height_m(params), robot.com_velocity_mps(params))
    }
}

impl PlanExpectation {
    /// What a plan must be made for to be followed by the robot of `robot`
    /// controlled every `control_period_s`: its masses and motor limit and
    /// that period (see [`crate::Plan::check`]).
    pub fn of(robot: &HopperParams, control_period_s: f64) -> Self {
        Self {
            control_period_s,
            body_mass_kg: robot.body_mass_kg,
            foot_mass_kg: robot.foot_mass_kg,
            motor_force_limit_n: robot.motor_force_limit_n,
        }
    }
}
