//! The planner (thesis §4.3.1): the stance motor force `u(t)` as a 4th-order
//! polynomial minimising `∫u²` subject to the hybrid hopper dynamics on the
//! assumed ground, terminal conditions set by the lift-off that makes the hop
//! periodic, and stroke, force and contact constraints. See `docs/PLANNER.md`.

pub mod formulation;
pub mod lift_off;
pub mod plan;
pub mod process;
pub mod qp;
pub mod solve;
pub mod sqp;
pub mod stance;

pub use plan::{plan_for, plan_from, request_start, PlanReport, Planned};
pub use solve::{PlanStatus, Solution};
pub use stance::StanceStart;
