//! A grid's trials (a sweep's intrusions, an experiment's hops) as a Slurm job
//! array: the preparation (bed settles, ground calibrations) as its own job,
//! the array after it (`--dependency=afterok`), each task running the very
//! `granhop` command a local worker runs ([`crate::trial_pool`]) into the same
//! folders, which must be on a file system the nodes share.
//!
//! Each submission is a batch, `<out>/slurm/batch<k>/`: `tasks.json` (what
//! the jobs run, read by `granhop grid-task` on the node), `jobs.json` (the
//! job ids and the trials' folders), and Slurm's logs of the jobs
//! (`prepare.out`, `task-<i>.out`; a trial's own log is its `log.txt`).

use crate::slurm::{self, JobId, Submission, TaskEnd};
use crate::trial_pool::{spawn_trial, Pool, TrialExit};
use anyhow::Context;
use granhop_report::progress::Progress;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// How to submit to Slurm (`granhop sweep|experiment --scheduler slurm …`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SlurmOptions {
    /// Array tasks running at once (`%N`); `None`: the config's `workers`.
    pub max_running: Option<usize>,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--account`.
    pub account: Option<String>,
    /// `--time` of each job.
    pub time_limit: Option<String>,
    /// `--mem` of each job, MB; `None`: from the bed size.
    pub mem_mb: Option<u64>,
    /// CPUs (and rayon threads) of the preparation job; `None`:
    /// `threads_per_trial`.
    pub prepare_cpus: Option<usize>,
    /// Further `sbatch` options, passed as they are.
    pub sbatch_args: Vec<String>,
    /// Return once submitted instead of waiting for the array.
    pub detach: bool,
    /// Time between two looks at the queue.
    pub poll: Duration,
}

impl SlurmOptions {
    /// The `sbatch` options every job of a batch gets.
    fn extra(&self) -> Vec<String> {
        let mut extra = Vec::new();
        if let Some(p) = &self.partition {
            extra.push(format!("--partition={p}"));
        }
        if let Some(a) = &self.account {
            extra.push(format!("--account={a}"));
        }
        if let Some(t) = &self.time_limit {
            extra.push(format!("--time={t}"));
        }
        extra.extend(self.sbatch_args.iter().cloned());
        extra
    }
}

/// What a trial needs of a node's memory: the bed's spheres at 4 kB each
/// (the engine holds under 1 kB; the rest is the listed pairs and the
/// outputs) on top of 512 MB for the binary and its buffers, MB.
pub fn trial_memory_mb(spheres: u32) -> u64 {
    512 + (u64::from(spheres) * 4096).div_ceil(1 << 20)
}

/// One array task: the trial's folder and its `granhop` arguments.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Task {
    /// The trial's folder (its `log.txt` goes there).
    pub dir: PathBuf,
    /// Its `granhop` arguments, as the local pool passes them.
    pub args: Vec<String>,
}

/// What a batch's jobs run (`tasks.json`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TaskList {
    /// The `granhop` binary.
    pub exe: PathBuf,
    /// `RAYON_NUM_THREADS` of each trial.
    pub threads_per_trial: usize,
    /// The folder the jobs run in (`--chdir`: the trials' relative paths are
    /// relative to it).
    pub workdir: PathBuf,
    /// The preparation job's `granhop` arguments.
    pub prepare: Vec<String>,
    /// The preparation job's `RAYON_NUM_THREADS`.
    pub prepare_threads: usize,
    /// The array's tasks, by index.
    pub tasks: Vec<Task>,
}

/// A submitted batch (`jobs.json`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Batch {
    /// Its folder.
    pub dir: PathBuf,
    /// The preparation job.
    pub prepare_job: JobId,
    /// The array job.
    pub array_job: JobId,
    /// The trials' folders (absolute), by task index.
    pub trials: Vec<PathBuf>,
}

impl Batch {
    /// Slurm's log of task `index`.
    pub fn task_log(&self, index: usize) -> PathBuf {
        self.dir.join(format!("task-{index}.out"))
    }

    /// Slurm's log of the preparation job.
    pub fn prepare_log(&self) -> PathBuf {
        self.dir.join("prepare.out")
    }
}

/// The batches submitted into `out_dir`, oldest first (a batch folder whose
/// submission did not get as far as its `jobs.json` is skipped).
pub fn batches(out_dir: &Path) -> anyhow::Result<Vec<Batch>> {
    let root = out_dir.join("slurm");
    let mut found = Vec::new();
    for k in 0..batch_folders(out_dir) {
        let file = root.join(format!("batch{k}")).join("jobs.json");
        if !file.exists() {
            continue;
        }
        let text = std::fs::read_to_string(&file)?;
        found.push(
            serde_json::from_str(&text).with_context(|| format!("reading {}", file.display()))?,
        );
    }
    Ok(found)
}

/// How many batch folders `out_dir` has (`batch0` … `batch<n−1>`): the next
/// submission's is `batch<n>`, never one an earlier submission's jobs read.
fn batch_folders(out_dir: &Path) -> usize {
    let root = out_dir.join("slurm");
    (0..)
        .find(|k| !root.join(format!("batch{k}")).exists())
        .unwrap_or_default()
}

/// Refuses to submit while an earlier batch into the same folder is still
/// queued or running: its trials would be run twice into one folder.
fn check_no_batch_active(out_dir: &Path) -> anyhow::Result<()> {
    for batch in batches(out_dir)? {
        for job in [batch.prepare_job, batch.array_job] {
            if !slurm::queued(job)?.is_empty() {
                anyhow::bail!(
                    "job {job} of an earlier submission into {} is still queued or running: wait \
                     for it (`squeue --jobs={job}`), build the tables of what finished with \
                     --collect, or cancel it (`scancel {job}`) before submitting again",
                    out_dir.display()
                );
            }
        }
    }
    Ok(())
}

/// Submits `pending` (not empty) as batch `<out_dir>/slurm/batch<k>`: the
/// preparation job running `granhop <prepare>`, then the array after it,
/// each job asking for `mem_mb` (unless `--mem-mb` says otherwise).
pub fn submit<T: Clone>(
    pool: &Pool<'_, T>,
    pending: &[&T],
    prepare: Vec<String>,
    mem_mb: u64,
    options: &SlurmOptions,
    out_dir: &Path,
) -> anyhow::Result<Batch> {
    slurm::check_commands()?;
    if let Some(partition) = &options.partition {
        slurm::check_partition(partition)?;
    }
    check_no_batch_active(out_dir)?;
    let k = batch_folders(out_dir);
    let dir = std::path::absolute(out_dir.join("slurm").join(format!("batch{k}")))?;
    std::fs::create_dir_all(&dir)?;
    let exe = std::env::current_exe().context("locating the granhop binary")?;
    let chdir = std::env::current_dir()?;
    let prepare_cpus = options.prepare_cpus.unwrap_or(pool.threads_per_trial);
    let mem_mb = options.mem_mb.unwrap_or(mem_mb);
    let list = TaskList {
        exe: exe.clone(),
        threads_per_trial: pool.threads_per_trial,
        workdir: chdir.clone(),
        prepare,
        prepare_threads: prepare_cpus,
        tasks: pending
            .iter()
            .map(|t| Task {
                dir: (pool.dir)(t).to_path_buf(),
                args: (pool.args)(t),
            })
            .collect(),
    };
    let tasks_file = dir.join("tasks.json");
    std::fs::write(&tasks_file, serde_json::to_string_pretty(&list)?)?;
    let runner = |prepare: bool| {
        let mut command = vec![
            exe.display().to_string(),
            "grid-task".to_owned(),
            format!("--tasks={}", tasks_file.display()),
        ];
        if prepare {
            command.push("--prepare".to_owned());
        }
        command
    };
    let job = |name: &str, output: PathBuf, command: Vec<String>| Submission {
        name: format!("granhop-{}-{name}", pool.name),
        array: None,
        cpus_per_task: pool.threads_per_trial,
        mem_mb,
        output,
        chdir: chdir.clone(),
        after_ok: None,
        extra: options.extra(),
        command,
    };
    let prepare_job = slurm::submit(&Submission {
        cpus_per_task: prepare_cpus,
        ..job("prepare", dir.join("prepare.out"), runner(true))
    })?;
    let array = Submission {
        array: Some((pending.len(), options.max_running.unwrap_or(pool.workers))),
        after_ok: Some(prepare_job),
        ..job("trials", dir.join("task-%a.out"), runner(false))
    };
    let array_job = match slurm::submit(&array) {
        Ok(id) => id,
        Err(e) => {
            // Nothing half submitted is left behind.
            let _ = slurm::cancel(&[prepare_job]);
            return Err(e.into());
        }
    };
    let batch = Batch {
        dir,
        prepare_job,
        array_job,
        trials: list.tasks.iter().map(|t| chdir.join(&t.dir)).collect(),
    };
    std::fs::write(
        batch.dir.join("jobs.json"),
        serde_json::to_string_pretty(&batch)?,
    )?;
    eprintln!(
        "{}: submitted {} trials to Slurm: preparation job {prepare_job}, array job {array_job} \
         (logs in {}; the jobs go on if this command is stopped)",
        pool.name,
        pending.len(),
        batch.dir.display()
    );
    Ok(batch)
}

/// Looks at the queue that may go unanswered in a row before a wait gives up.
const UNANSWERED_LOOKS: u32 = 5;

/// `look()`, looked again after `poll` while Slurm does not answer (a busy
/// controller times out now and then), at most [`UNANSWERED_LOOKS`] times in
/// all; then the error, saying that `batch`'s jobs go on.
fn answered<R>(
    batch: &Batch,
    poll: Duration,
    mut look: impl FnMut() -> Result<R, slurm::SlurmError>,
) -> anyhow::Result<R> {
    let mut unanswered = 0;
    loop {
        match look() {
            Ok(answer) => return Ok(answer),
            Err(e) if unanswered + 1 < UNANSWERED_LOOKS => {
                unanswered += 1;
                eprintln!("warning: Slurm did not answer ({e}); looking again");
                std::thread::sleep(poll);
            }
            Err(e) => {
                return Err(anyhow::Error::new(e).context(format!(
                    "Slurm did not answer {UNANSWERED_LOOKS} looks in a row; the jobs {} and {} \
                     go on: --collect builds the results of what has finished",
                    batch.prepare_job, batch.array_job
                )))
            }
        }
    }
}

/// Waits for `batch` to leave the queue with a progress bar over its finished
/// tasks; returns the trials that failed and why (their Slurm state and logs).
pub fn wait<T: Clone>(
    pool: &Pool<'_, T>,
    pending: &[&T],
    batch: &Batch,
    poll: Duration,
) -> anyhow::Result<Vec<(T, String)>> {
    let started = Instant::now();
    let mut bar = Progress::new(pool.name);
    loop {
        let (preparing, queued) = answered(batch, poll, || {
            Ok((
                slurm::queued(batch.prepare_job)?,
                slurm::queued(batch.array_job)?,
            ))
        })?;
        if preparing.is_empty() && queued.is_empty() {
            break;
        }
        let running = queued.values().filter(|s| *s == "RUNNING").count();
        let done = pending.len().saturating_sub(queued.len());
        let stage = if preparing.is_empty() {
            format!("{running} running")
        } else {
            "preparing the beds".to_owned()
        };
        bar.update(
            done as f64 / pending.len().max(1) as f64,
            format!(
                "{done} of {} trials left the queue, {stage}, {:.0} min so far",
                pending.len(),
                started.elapsed().as_secs_f64() / 60.0
            ),
        );
        std::thread::sleep(poll);
    }
    bar.finish();
    let prepare_end = answered(batch, poll, || slurm::ends(batch.prepare_job))?.remove(&None);
    let ends = answered(batch, poll, || slurm::ends(batch.array_job))?;
    let mut failures = Vec::new();
    for (index, trial) in pending.iter().enumerate() {
        let end = ends.get(&Some(index)).cloned().unwrap_or_else(|| TaskEnd {
            state: "UNKNOWN (Slurm no longer knows the task)".to_owned(),
            exit_code: String::new(),
        });
        if let Some(why) = (pool.failed)(trial, &TrialExit::Slurm(end)) {
            let log = batch.task_log(index);
            let why = match &prepare_end {
                Some(p) if !p.completed() => format!(
                    "not run: the preparation job {} ended with {p} (its log: {}; where that \
                     file is missing here, the node could not write into this folder)",
                    batch.prepare_job,
                    batch.prepare_log().display()
                ),
                _ => format!("{why} (Slurm log: {})", log.display()),
            };
            failures.push(((*trial).clone(), why));
        }
    }
    Ok(failures)
}

/// For each trial of the last batch that holds it and left it unfinished:
/// where Slurm says it is (queued, running, or how it ended), with its log.
pub fn last_states(out_dir: &Path) -> anyhow::Result<Vec<(PathBuf, String)>> {
    let mut states: Vec<(PathBuf, String)> = Vec::new();
    for batch in batches(out_dir)?.iter().rev() {
        let queued = slurm::queued(batch.array_job)?;
        let ends = slurm::ends(batch.array_job)?;
        for (index, dir) in batch.trials.iter().enumerate() {
            if states.iter().any(|(d, _)| d == dir) {
                continue;
            }
            let state = match (queued.get(&Some(index)), ends.get(&Some(index))) {
                (Some(state), _) => format!("Slurm state {state}"),
                (None, Some(end)) => end.to_string(),
                (None, None) => "not known to Slurm any more".to_owned(),
            };
            let log = batch.task_log(index);
            states.push((
                dir.clone(),
                format!("{state} (Slurm log: {})", log.display()),
            ));
        }
    }
    Ok(states)
}

/// `granhop grid-task`: on a node, runs the preparation (`prepare`) or the
/// array task `SLURM_ARRAY_TASK_ID` of the task list `tasks_file`, as the
/// local pool runs it; exits as the trial did.
pub fn run_task(tasks_file: &Path, prepare: bool) -> anyhow::Result<ExitCode> {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map_or_else(|_| "this node".to_owned(), |h| h.trim().to_owned());
    let text = std::fs::read_to_string(tasks_file).map_err(|e| {
        anyhow::anyhow!(
            "node {host} cannot read the task list {}: {e}; the results folder (--out) must be \
             on a file system the nodes share",
            tasks_file.display()
        )
    })?;
    let list: TaskList = serde_json::from_str(&text)
        .with_context(|| format!("reading the task list {}", tasks_file.display()))?;
    // Slurm starts a job in /tmp when the node has no `--chdir` folder.
    let here = std::env::current_dir()?;
    if here != list.workdir {
        anyhow::bail!(
            "node {host} started this job in {}, not in {} where it was submitted: submit from \
             a folder the nodes share",
            here.display(),
            list.workdir.display()
        );
    }
    let status = if prepare {
        println!("node {host}: granhop {}", list.prepare.join(" "));
        std::process::Command::new(&list.exe)
            .args(&list.prepare)
            .env("RAYON_NUM_THREADS", list.prepare_threads.to_string())
            .status()
            .with_context(|| format!("starting {}", list.exe.display()))?
    } else {
        let index: usize = std::env::var("SLURM_ARRAY_TASK_ID")
            .context("SLURM_ARRAY_TASK_ID is not set: `grid-task` runs as a Slurm array task")?
            .parse()
            .context("SLURM_ARRAY_TASK_ID is not a task index")?;
        let task = list.tasks.get(index).with_context(|| {
            format!(
                "task {index} is not in {} ({} tasks)",
                tasks_file.display(),
                list.tasks.len()
            )
        })?;
        println!(
            "node {host}, task {index}: granhop {} (its log: {})",
            task.args.join(" "),
            task.dir.join("log.txt").display()
        );
        spawn_trial(&list.exe, &task.args, &task.dir, list.threads_per_trial)?.wait()?
    };
    println!("{}", TrialExit::Exited(status));
    Ok(match status.code() {
        Some(0) => ExitCode::SUCCESS,
        Some(code) => ExitCode::from(u8::try_from(code).unwrap_or(1)),
        None => ExitCode::FAILURE,
    })
}
