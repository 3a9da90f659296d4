//! The granhop launcher and command-line tools: `granhop run` starts the sim,
//! planner, controller and recorder as separate OS processes and reports the
//! hops; `granhop plan` prints a plan; `granhop intrude` runs a DEM plate
//! intrusion; `granhop sweep` runs intrusions over a (β, γ) grid; `granhop fit-rft` fits the RFT series to α tables; `granhop rft-compare`
//! checks an RFT model against a DEM intrusion; `granhop bench` measures. The processes are
//! `granhop calibrate` fits the planner's ground to DEM intrusions of the
//! robot's foot. The processes are
//! subcommands of the same binary (`granhop sim`, …), thin shells around the
//! crates' `process` modules, so one `cargo run` builds everything a run needs.

pub mod args;
pub mod bed_prep;
pub mod bench;
pub mod bench_frames;
pub mod bench_frames_dem;
pub mod bench_peers;
pub mod bench_replay;
pub mod bridge_cmd;
pub mod calibrate_cmd;
pub mod experiment_cmd;
pub mod experiment_report;
pub mod fit_rft_cmd;
pub mod intrude_cmd;
pub mod launch;
pub mod launcher_watch;
pub mod live_args;
pub mod plan_cmd;
pub mod processes;
pub mod progress;
pub mod realtime_os;
pub mod render;
pub mod replay_cmd;
pub mod report;
pub mod report_cmd;
pub mod rft_compare_cmd;
pub mod run_cmd;
pub mod stance_compare_cmd;
pub mod sweep_cmd;
pub mod transport_args;
pub mod trial_pool;
