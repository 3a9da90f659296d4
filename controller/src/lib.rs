//! The controller: a hardware-like process that sees only robot state and plans
//! and answers each state with a motor command. The laws (thesis §4.3.2, §4.4):
//! stance feedforward from the plan, optionally plus PD on the centre of mass;
//! lift-off at the planned constant force; PD on leg length in flight.

pub mod law;
pub mod process;
pub mod profile;

pub use law::Controller;
