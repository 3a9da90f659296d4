//! Trials as child processes of the `granhop` binary, `workers` at a time,
//! each logging into its own folder, with a progress bar and an ETA: what
//! `sweep` and `experiment` run their grids with.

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
    /// Why a trial that exited with this status failed (`None`: it did not).
    pub failed: &'a dyn Fn(&T, ExitStatus) -> Option<String>,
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
                let dir = (self.dir)(trial);
                std::fs::create_dir_all(dir)?;
                let log = std::fs::File::create(dir.join("log.txt"))?;
                let child = Command::new(&exe)
                    .args((self.args)(trial))
                    .env("RAYON_NUM_THREADS", self.threads_per_trial.to_string())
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
                    })?;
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
                        if let Some(why) = (self.failed)(trial, status) {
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
