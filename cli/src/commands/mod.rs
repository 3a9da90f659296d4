//! The command table: each `granhop` subcommand's arguments and what it runs,
//! one module per command (the work itself is in the crates: the launcher
//! here, the lab, the report, the benchmarks).

pub mod bench;
pub mod bridge;
pub mod calibrate;
pub mod fit_rft;
pub mod grid;
pub mod intrude;
pub mod place;
pub mod plan;
pub mod render;
pub mod replay;
pub mod report;
pub mod rft_compare;
pub mod run;
pub mod stance_compare;

use std::process::ExitCode;

/// The subcommands.
#[derive(clap::Subcommand)]
pub enum Cmd {
    /// Run a config: sim, planner, controller and recorder as separate processes.
    Run(run::RunArgs),
    /// Solve one stance plan and print it.
    Plan(plan::PlanArgs),
    /// Fit the planner's ground to the run's DEM bed: the robot's foot driven
    /// in at each calibration speed and pulled out once (cached; `run` does it
    /// on demand for `ground.model = "calibrated"`).
    Calibrate(calibrate::CalibrateArgs),
    /// Drive a plate into a settled DEM bed (thesis Chapter 2) and fit α_x, α_z.
    Intrude(intrude::IntrudeArgs),
    /// Run the (β, γ) × seed grid of intrusions (thesis Chapter 3), here or as
    /// a Slurm job array (--scheduler slurm), and write α tables; a rerun
    /// into the same --out skips the finished trials.
    Sweep(grid::GridArgs),
    /// Run the hop grid of thesis Chapter 4 (single hops over V0 × foot size ×
    /// seed × controller, multi-hop runs over V0 × seed × controller) as
    /// parallel `granhop run` processes, here or as a Slurm job array
    /// (--scheduler slurm); a rerun into the same --out skips the finished
    /// trials.
    Experiment(grid::GridArgs),
    /// One job of a grid submitted to Slurm: the preparation or one array task
    /// (what `sweep` and `experiment` submit; not for use by hand).
    #[command(hide = true)]
    GridTask(grid::GridTaskArgs),
    /// Fit the RFT Fourier series (thesis Eq. 3.1–3.2) to α tables of DEM sweeps.
    FitRft(fit_rft::FitRftArgs),
    /// Predict a finished intrusion's force with an RFT model and compare it with the DEM's.
    RftCompare(rft_compare::RftCompareArgs),
    /// Compare a DEM run's first stance with the RFT spring under the same motor
    /// forces, and the planner's k_g with the stiffness the grains show.
    StanceCompare(stance_compare::StanceCompareArgs),
    /// Forward topics between this machine's iceoryx2 bus and Zenoh, so
    /// processes of a run can be on other machines (docs/REMOTE.md).
    Bridge(bridge::BridgeArgs),
    /// The hop table, hops.csv, summary.json and com.png of a recording (as
    /// `granhop run` writes them), e.g. of a run started process by process.
    Report(report::ReportArgs),
    /// Publish a recording on the bus again with its timing (to drive a
    /// controller, a bridge or a viewer), or, with --reexecute, feed its states
    /// to the controller law and compare the commands bit for bit.
    Replay(replay::ReplayArgs),
    /// Draw a recorded run's particle frames: a side section of the bed with
    /// the foot and body (`--at T --out frame.png`), or a video of every frame
    /// (`--video hop.mp4`, via ffmpeg).
    Render(render::RenderArgs),
    /// Benchmarks (figures for docs/PERFORMANCE.md).
    #[command(subcommand)]
    Bench(bench::BenchCmd),
    /// One process of a run, on its own (what `granhop run` starts).
    #[command(flatten)]
    Process(crate::processes::Process),
}

impl Cmd {
    /// Runs the command.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        match self {
            Self::Run(args) => args.run(),
            Self::Plan(args) => args.run(),
            Self::Calibrate(args) => args.run(),
            Self::Intrude(args) => args.run(),
            Self::Sweep(args) => args.sweep(),
            Self::Experiment(args) => args.experiment(),
            Self::GridTask(args) => args.run(),
            Self::FitRft(args) => args.run(),
            Self::RftCompare(args) => args.run(),
            Self::StanceCompare(args) => args.run(),
            Self::Bridge(args) => args.run().map(|()| ExitCode::SUCCESS),
            Self::Report(args) => args.run(),
            Self::Replay(args) => args.run(),
            Self::Render(args) => args.run(),
            Self::Bench(which) => which.run(),
            Self::Process(process) => Ok(process.run()),
        }
    }
}

/// Success when `ok`, else failure (a run or trial that failed).
fn exit_code(ok: bool) -> ExitCode {
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
