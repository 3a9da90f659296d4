//! The controller: a hardware-like process that sees only robot state and plans
//! and answers each state with a motor command. The laws (thesis §4.3.2, §4.4):
//! stance feedforward from the plan, optionally plus PD on the centre of mass;
//! lift-off at the planned constant force; PD on leg length in flight.

pub mod law;
pub mod process;
pub mod profile;

pub use law::{centre_of_mass, Controller};

use granhop_bus::PlanExpectation;
use granhop_config::RunConfig;

/// What a plan must be made for to be followed under `cfg`: its robot's
/// masses and motor limit and its control period (see
/// [`granhop_bus::Plan::check`]).
pub fn plan_expectation(cfg: &RunConfig) -> PlanExpectation {
    PlanExpectation {
        control_period_s: cfg.timing.control_period_s(),
        body_mass_kg: cfg.robot.body_mass_kg,
        foot_mass_kg: cfg.robot.foot_mass_kg,
        motor_force_limit_n: cfg.robot.motor_force_limit_n,
    }
}
