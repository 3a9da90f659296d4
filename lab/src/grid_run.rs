//! How `granhop sweep` and `granhop experiment` run their grids: where the
//! trials run (the local pool, or a Slurm job array) and which part of the
//! work is asked for (all of it, only the preparation, or only the tables of
//! what has finished).

use crate::slurm_grid::{self, Batch, SlurmOptions};
use crate::trial_pool::Pool;
use crate::LabRequest;
use std::path::Path;

/// Where a grid's trials run.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Scheduler {
    /// Child processes on this machine, `workers` at a time.
    #[default]
    Local,
    /// A Slurm job array after a preparation job.
    Slurm(SlurmOptions),
}

/// Which part of a grid command's work is asked for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GridMode {
    /// Prepare, run the trials that have not finished, write the results.
    #[default]
    Run,
    /// Only settle the beds (and calibrate the grounds) the unfinished trials
    /// need: the preparation job of a Slurm batch.
    PrepareOnly,
    /// Only write the results of the trials that have finished, and list the
    /// others (with their Slurm state where they were submitted).
    Collect,
}

/// How a grid command is run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GridRun {
    /// Where.
    pub scheduler: Scheduler,
    /// Which part.
    pub mode: GridMode,
}

/// What running a grid's pending trials came to.
pub enum Ran<T> {
    /// They ran (here or on the cluster); the ones that failed, and why.
    Finished(Vec<(T, String)>),
    /// Submitted and left to run (`--detach`).
    Submitted(Batch),
}

impl GridRun {
    /// Runs `pending` with `pool`: here after `prepare()`, or on Slurm after a
    /// preparation job running `granhop <prepare_args>`, each job asking for
    /// `mem_mb` of memory.
    pub fn run<T: Clone>(
        &self,
        pool: &Pool<'_, T>,
        pending: &[&T],
        prepare: &dyn Fn() -> anyhow::Result<()>,
        (prepare_args, mem_mb): (Vec<String>, u64),
        out_dir: &Path,
    ) -> anyhow::Result<Ran<T>> {
        match &self.scheduler {
            Scheduler::Local => {
                prepare()?;
                Ok(Ran::Finished(pool.run(pending)?))
            }
            Scheduler::Slurm(_) if pending.is_empty() => Ok(Ran::Finished(Vec::new())),
            Scheduler::Slurm(options) => {
                let batch =
                    slurm_grid::submit(pool, pending, prepare_args, mem_mb, options, out_dir)?;
                if options.detach {
                    return Ok(Ran::Submitted(batch));
                }
                Ok(Ran::Finished(slurm_grid::wait(
                    pool,
                    pending,
                    &batch,
                    options.poll,
                )?))
            }
        }
    }

    /// The trials of `pending` (not finished before) this command ran: all
    /// of them, unless it only prepared or collected.
    pub fn run_now(&self, pending: usize) -> usize {
        if self.mode == GridMode::Run {
            pending
        } else {
            0
        }
    }

    /// What the command did, for its last line: `finished` trials collected,
    /// or the `pending` ones run in `wall_s`.
    pub fn what_ran(&self, finished: usize, pending: usize, wall_s: f64) -> String {
        match self.mode {
            GridMode::Collect => format!("collected {finished} finished trials"),
            _ => format!("{} trials run in {wall_s:.1} s", self.run_now(pending)),
        }
    }

    /// The scheduler's name, as `sweep.json` and `experiment.json` give it:
    /// collecting, `slurm`
    /// where batches were submitted into `out_dir`.
    pub fn scheduler_name(&self, out_dir: &Path) -> &'static str {
        match (&self.scheduler, self.mode) {
            (Scheduler::Slurm(_), _) => "slurm",
            (Scheduler::Local, GridMode::Collect) if out_dir.join("slurm").exists() => "slurm",
            (Scheduler::Local, _) => "local",
        }
    }
}

/// The `granhop` arguments that rerun `request` as `command` (`sweep` or
/// `experiment`) with `--prepare-only`: a Slurm batch's preparation job.
/// Paths are made absolute, as the job may start elsewhere.
pub fn prepare_args(command: &str, request: &LabRequest) -> anyhow::Result<Vec<String>> {
    let absolute = |p: &Path| std::path::absolute(p).map(|p| p.display().to_string());
    let mut args = vec![
        command.to_owned(),
        absolute(&request.config)?,
        format!("--out={}", absolute(&request.out_dir)?),
        format!("--bed-cache={}", absolute(&request.bed_cache)?),
    ];
    args.extend(request.overrides.iter().map(|o| format!("--set={o}")));
    args.push("--prepare-only".to_owned());
    Ok(args)
}

/// Says what a detached submission left running and how to get its results.
pub fn say_submitted(command: &str, request: &LabRequest, batch: &Batch) {
    let mut collect = vec![
        format!("granhop {command}"),
        request.config.display().to_string(),
        format!("--out={}", request.out_dir.display()),
        format!("--bed-cache={}", request.bed_cache.display()),
    ];
    collect.extend(request.overrides.iter().map(|o| format!("'--set={o}'")));
    collect.push("--collect".to_owned());
    println!(
        "{command}: submitted; follow it with `squeue --jobs={},{}`, then build the results \
         of what has finished with `{}` (the same command as this one again resubmits only \
         the trials left unfinished)",
        batch.prepare_job,
        batch.array_job,
        collect.join(" ")
    );
}

/// The trials of `pending` (not finished) with where each is: the Slurm state
/// of the last batch that held it (queued, running, or how it ended, with its
/// log), or that it was not run. What `--collect` lists.
pub fn unfinished<T: Clone>(
    pending: &[&T],
    dir: &dyn Fn(&T) -> &Path,
    out_dir: &Path,
) -> Vec<(T, String)> {
    let submitted = slurm_grid::batches(out_dir).is_ok_and(|b| !b.is_empty());
    let states = if submitted {
        slurm_grid::last_states(out_dir).unwrap_or_else(|e| {
            eprintln!("warning: the Slurm states of the submitted trials are not known: {e:#}");
            Vec::new()
        })
    } else {
        Vec::new()
    };
    pending
        .iter()
        .map(|trial| {
            let trial_dir = std::path::absolute(dir(trial)).unwrap_or_else(|_| dir(trial).into());
            let state = states
                .iter()
                .find(|(d, _)| *d == trial_dir)
                .map_or("not finished (not run, or its run failed)", |(_, s)| {
                    s.as_str()
                });
            ((*trial).clone(), format!("unfinished: {state}"))
        })
        .collect()
}
