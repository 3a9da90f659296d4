//! Trials as child processes of the `granhop` binary, `workers` at a time,
//! each logging into its own folder, with a progress bar and an ETA: what
//! `sweep` and `experiment` run their grids with here (and what a Slurm array
//! task runs on a node, [`crate::slurm_grid`]).

use crate::slurm::TaskEnd;
use anyhow::Context;
use granhop_config::validate::invalid;
use granhop_config::ConfigError;
use granhop_report::progress::Progress;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// How to run one kind of trial.
pub struct Pool<'a, T> {
    /// The progress bar's name.
    pub name: &'static str,
    /// Trials at once.
    pub workers: usize,
    /// `RAYON_NUM_THREADS` of each trial.
    pub threads_per_trial: usize,
    /// A trial's folder (its `log.txt` goes there).
    pub dir: &'a dyn Fn(&T) -> &Path,
    /// The `granhop` arguments of a trial.
    pub args: &'a dyn Fn(&T) -> Vec<String>,
    /// Why a trial that ended so failed (`None`: it did not).
    pub failed: &'a dyn Fn(&T, &TrialExit) -> Option<String>,
}

/// How a trial's process ended.
#[derive(Clone, Debug, PartialEq)]
pub enum TrialExit {
    /// It ran here (or in a Slurm task) and exited so.
    Exited(ExitStatus),
    /// It ran as a Slurm array task that ended so.
    Slurm(TaskEnd),
}

impl TrialExit {
    /// Whether the process exited with 0.
    pub fn success(&self) -> bool {
        match self {
            Self::Exited(status) => status.success(),
            Self::Slurm(end) => end.completed(),
        }
    }
}

impl std::fmt::Display for TrialExit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Exited(status) => write!(f, "exited with {status}"),
            Self::Slurm(end) => write!(f, "ended with {end}"),
        }
    }
}

/// Starts `exe args` as a trial logging into `dir/log.txt` (made first),
/// with `threads` rayon threads.
pub fn spawn_trial(
    exe: &Path,
    args: &[String],
    dir: &Path,
    threads: usize,
) -> anyhow::Result<Child> {
    std::fs::create_dir_all(dir)?;
    let log = std::fs::File::create(dir.join("log.txt"))?;
    Command::new(exe)
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .stdin(Stdio::null())
        .stdout(log.try_clone()?)
        .stderr(log)
        .spawn()
        .with_context(|| {
            format!(
                "starting a trial with {} (a binary rebuilt or removed while the \
                 pool runs is gone from under it: finished trials are kept, run \
                 the command again to resume)",
                exe.display()
            )
        })
}

impl<T: Clone> Pool<'_, T> {
    /// Runs `pending`; returns the failed trials and why.
    pub fn run(&self, pending: &[&T]) -> anyhow::Result<Vec<(T, String)>> {
        let exe = std::env::current_exe().context("locating the granhop binary")?;
        let mut queue = pending.iter().copied();
        let mut running: Vec<(&T, Child)> = Vec::new();
        let mut failures = Vec::new();
        let mut done = 0usize;
        let started = Instant::now();
        let mut bar = Progress::new(self.name);
        loop {
            while running.len() < self.workers {
                let Some(trial) = queue.next() else { break };
                let args = (self.args)(trial);
                let child = spawn_trial(&exe, &args, (self.dir)(trial), self.threads_per_trial)?;
                running.push((trial, child));
            }
            if running.is_empty() {
                break;
            }
            std::thread::sleep(Duration::from_millis(200));
            let mut still = Vec::new();
            for (trial, mut child) in running {
                match child.try_wait()? {
                    None => still.push((trial, child)),
                    Some(status) => {
                        done += 1;
                        if let Some(why) = (self.failed)(trial, &TrialExit::Exited(status)) {
                            failures.push((trial.clone(), why));
                        }
                        let per_trial = started.elapsed().as_secs_f64() / done as f64;
                        let left = (pending.len() - done) as f64 * per_trial;
                        bar.update(
                            done as f64 / pending.len() as f64,
                            format!(
                                "{done} of {} trials, {} failed, about {:.0} min left",
                                pending.len(),
                                failures.len(),
                                left / 60.0
                            ),
                        );
                    }
                }
            }
            running = still;
        }
        bar.finish();
        Ok(failures)
    }
}

/// `workers` and `threads_per_trial` of a grid of trial processes: 1 … 256 each.
pub(crate) fn check_pool_size(workers: usize, threads_per_trial: usize) -> Result<(), ConfigError> {
    if !(1..=256).contains(&workers) {
        return Err(invalid("workers", workers, "must be in 1 … 256"));
    }
    if !(1..=256).contains(&threads_per_trial) {
        return Err(invalid(
            "threads_per_trial",
            threads_per_trial,
            "must be in 1 … 256",
        ));
    }
    Ok(())
}
