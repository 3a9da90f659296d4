//! `granhop sweep` and `granhop experiment`: a grid of trials from its config
//! file, run here or as a Slurm job array (docs/CLUSTER.md), and the hidden
//! `granhop grid-task` a Slurm job runs on its node.

use super::place::DemPlace;
use granhop_config::validate::invalid;
use granhop_lab::grid_run::{GridMode, GridRun, Scheduler};
use granhop_lab::slurm_grid::SlurmOptions;
use granhop_lab::LabRequest;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// The arguments of `granhop sweep` and `granhop experiment`.
#[derive(clap::Args, Debug)]
pub struct GridArgs {
    /// The grid's configuration (TOML): a sweep (e.g. configs/sweep_chapter3.toml)
    /// or an experiment (e.g. configs/experiment_chapter4.toml).
    config: PathBuf,
    #[command(flatten)]
    place: DemPlace,
    /// Override a value of the grid's config, e.g. `--set workers=2` or `--set seeds=[1]`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    #[command(flatten)]
    schedule: ScheduleArgs,
}

/// Where the trials run and which part of the work is asked for.
#[derive(clap::Args, Debug)]
struct ScheduleArgs {
    /// Where the trials run: `local` (child processes here, `workers` at a
    /// time) or `slurm` (a job array after a preparation job; this folder,
    /// --out and the bed cache on a file system the nodes share).
    #[arg(long, value_enum, default_value_t = SchedulerArg::Local)]
    scheduler: SchedulerArg,
    /// Only write the tables and figures of the trials that have finished,
    /// listing the others (with their Slurm state where they were submitted).
    #[arg(long, conflicts_with_all = ["prepare_only", "detach"])]
    collect: bool,
    /// Only settle the beds (and calibrate the grounds) the unfinished trials
    /// need, then stop (what a Slurm batch's preparation job runs).
    #[arg(long)]
    prepare_only: bool,
    /// With Slurm: return once submitted instead of waiting (then --collect).
    #[arg(long)]
    detach: bool,
    /// With Slurm: array tasks running at once (`--array=…%N`; default: the
    /// config's `workers`).
    #[arg(long, value_name = "N")]
    max_running: Option<usize>,
    /// With Slurm: the partition of every job.
    #[arg(long)]
    partition: Option<String>,
    /// With Slurm: the account every job is charged to.
    #[arg(long)]
    account: Option<String>,
    /// With Slurm: each job's time limit (sbatch --time, e.g. `2:00:00`).
    #[arg(long, value_name = "TIME")]
    time_limit: Option<String>,
    /// With Slurm: each job's memory, MB (default: from the bed's spheres).
    #[arg(long, value_name = "MB")]
    mem_mb: Option<u64>,
    /// With Slurm: CPUs (and threads) of the preparation job that settles the
    /// beds (default: `threads_per_trial`).
    #[arg(long, value_name = "N")]
    prepare_cpus: Option<usize>,
    /// With Slurm: a further sbatch option, passed as it is (repeatable),
    /// e.g. `--sbatch-arg=--qos=short`.
    #[arg(long, value_name = "OPTION", allow_hyphen_values = true)]
    sbatch_arg: Vec<String>,
    /// With Slurm: seconds between two looks at the queue while waiting.
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    poll_s: f64,
}

/// `--scheduler`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum SchedulerArg {
    Local,
    Slurm,
}

impl ScheduleArgs {
    /// The grid run asked for; options that only Slurm takes are refused
    /// without it, and out-of-range values named.
    fn grid_run(self) -> Result<GridRun, granhop_config::ConfigError> {
        let mode = match (self.collect, self.prepare_only) {
            (true, _) => GridMode::Collect,
            (false, true) => GridMode::PrepareOnly,
            (false, false) => GridMode::Run,
        };
        let scheduler = match self.scheduler {
            SchedulerArg::Local => {
                let slurm_only = [
                    ("--detach", self.detach.then(|| "true".to_owned())),
                    ("--max-running", self.max_running.map(|n| n.to_string())),
                    ("--partition", self.partition),
                    ("--account", self.account),
                    ("--time-limit", self.time_limit),
                    ("--mem-mb", self.mem_mb.map(|m| m.to_string())),
                    ("--prepare-cpus", self.prepare_cpus.map(|n| n.to_string())),
                    ("--sbatch-arg", self.sbatch_arg.first().cloned()),
                ];
                if let Some((flag, Some(value))) = slurm_only.into_iter().find(|(_, v)| v.is_some())
                {
                    return Err(invalid(flag, value, "needs --scheduler slurm"));
                }
                Scheduler::Local
            }
            SchedulerArg::Slurm => {
                if self.prepare_only {
                    return Err(invalid(
                        "--prepare-only",
                        "true",
                        "runs here: leave out --scheduler slurm (a submission prepares in its own job)",
                    ));
                }
                for (flag, value) in [
                    ("--max-running", self.max_running),
                    ("--prepare-cpus", self.prepare_cpus),
                ] {
                    if value == Some(0) {
                        return Err(invalid(flag, 0, "must be at least 1"));
                    }
                }
                if self.mem_mb == Some(0) {
                    return Err(invalid("--mem-mb", 0, "must be at least 1"));
                }
                if !(self.poll_s.is_finite() && (0.1..=3600.0).contains(&self.poll_s)) {
                    return Err(invalid("--poll-s", self.poll_s, "must be in 0.1 … 3600 s"));
                }
                Scheduler::Slurm(SlurmOptions {
                    max_running: self.max_running,
                    partition: self.partition,
                    account: self.account,
                    time_limit: self.time_limit,
                    mem_mb: self.mem_mb,
                    prepare_cpus: self.prepare_cpus,
                    sbatch_args: self.sbatch_arg,
                    detach: self.detach,
                    poll: Duration::from_secs_f64(self.poll_s),
                })
            }
        };
        Ok(GridRun { scheduler, mode })
    }
}

impl GridArgs {
    /// The request (defaults filled in: `runs/<config name>`, else
    /// `runs/<fallback>`) and how to run it.
    fn split(self, fallback: &str) -> anyhow::Result<(LabRequest, GridRun)> {
        let run = self.schedule.grid_run()?;
        Ok((
            self.place.request(self.config, self.overrides, fallback),
            run,
        ))
    }

    /// `granhop sweep`.
    pub fn sweep(self) -> anyhow::Result<ExitCode> {
        let (request, run) = self.split("sweep")?;
        granhop_lab::sweep::sweep(&request, &run).map(super::exit_code)
    }

    /// `granhop experiment`.
    pub fn experiment(self) -> anyhow::Result<ExitCode> {
        let (request, run) = self.split("experiment")?;
        granhop_lab::experiment::experiment(&request, &run).map(super::exit_code)
    }
}

/// The arguments of `granhop grid-task`.
#[derive(clap::Args, Debug)]
pub struct GridTaskArgs {
    /// The batch's task list (`<out>/slurm/batch<k>/tasks.json`).
    #[arg(long)]
    tasks: PathBuf,
    /// Run the batch's preparation instead of the array task
    /// `SLURM_ARRAY_TASK_ID`.
    #[arg(long)]
    prepare: bool,
}

impl GridTaskArgs {
    /// Runs the task; exits as its trial did.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        granhop_lab::slurm_grid::run_task(&self.tasks, self.prepare)
    }
}
