//! The granhop launcher and command table. `granhop run` starts the sim,
//! planner, controller and recorder as separate OS processes ([`launch`]) and
//! reports the hops; the processes are subcommands of the same binary
//! (`granhop sim`, …, [`processes`]), thin shells around the crates'
//! `process` modules, so one `cargo run` builds everything a run needs. Every
//! other command ([`commands`]) owns its arguments and calls the crate that
//! does the work: the lab (`intrude`, `sweep`, `calibrate`, `experiment`,
//! `fit-rft`, …), the report (`report`, `render`), the benchmarks (`bench`),
//! the bus (`bridge`, `replay`).

pub mod args;
pub mod commands;
pub mod launch;
pub mod launcher_watch;
pub mod live_args;
pub mod processes;
pub mod realtime_os;
pub mod transport_args;
