//! The granhop launcher and command-line tools: `granhop run` starts the sim,
//! planner, controller and recorder as separate processes and reports the hops;
//! `granhop plan` prints a plan; `granhop bench` measures. The process binaries
//! (`granhop-sim`, …) are thin shells in `src/bin/` around the crates' `process`
//! modules, built with this package so `cargo run` builds them all.

pub mod args;
pub mod bench;
pub mod launch;
pub mod plan_cmd;
pub mod report;
