//! Slurm through its own commands, no library: a job submitted with `sbatch
//! --parsable`, the tasks of an array still queued or running (`squeue`), the
//! end state of those that left the queue (`scontrol show job`, which the
//! controller keeps for `MinJobAge`, else `sacct --parsable2` where the
//! cluster keeps accounting), whether a partition exists (`sinfo`). A machine
//! without Slurm gets an error naming the missing command.

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;

/// Why talking to Slurm failed.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    /// A Slurm command is not on this machine.
    #[error(
        "`--scheduler slurm` needs Slurm's `{command}`, which is not on PATH here \
         (run on the cluster's login node, or install the Slurm client)"
    )]
    Missing {
        /// The command.
        command: &'static str,
    },
    /// A Slurm command ran and failed.
    #[error("`{command}` failed ({status}): {said}")]
    Failed {
        /// The command line.
        command: String,
        /// How it exited.
        status: String,
        /// What it printed on stderr.
        said: String,
    },
    /// A partition that Slurm does not have.
    #[error("partition {name:?} is not one of this cluster's ({known})")]
    UnknownPartition {
        /// The partition asked for.
        name: String,
        /// The partitions `sinfo` lists.
        known: String,
    },
    /// A Slurm command printed what it should not.
    #[error("`{command}` printed {printed:?}, not {expected}")]
    Unexpected {
        /// The command.
        command: &'static str,
        /// What it printed.
        printed: String,
        /// What was expected.
        expected: &'static str,
    },
}

/// A Slurm job id.
pub type JobId = u64;

/// One job for `sbatch`.
#[derive(Clone, Debug, PartialEq)]
pub struct Submission {
    /// `--job-name`.
    pub name: String,
    /// `--array=0-(n−1)%throttle` for an array of `n` tasks (`None`: one job).
    pub array: Option<(usize, usize)>,
    /// `--cpus-per-task`.
    pub cpus_per_task: usize,
    /// `--mem`, MB.
    pub mem_mb: u64,
    /// `--output` (Slurm's `%A` and `%a` patterns allowed).
    pub output: PathBuf,
    /// `--chdir`.
    pub chdir: PathBuf,
    /// `--dependency=afterok:<id>` with `--kill-on-invalid-dep=yes`.
    pub after_ok: Option<JobId>,
    /// Options passed as they are (partition, account, time limit, …).
    pub extra: Vec<String>,
    /// The job's command line (`--wrap`).
    pub command: Vec<String>,
}

impl Submission {
    /// The `sbatch` arguments.
    pub fn sbatch_args(&self) -> Vec<String> {
        let mut args = vec![
            "--parsable".to_owned(),
            format!("--job-name={}", self.name),
            format!("--cpus-per-task={}", self.cpus_per_task),
            format!("--mem={}", self.mem_mb),
            format!("--output={}", self.output.display()),
            format!("--chdir={}", self.chdir.display()),
        ];
        if let Some((tasks, throttle)) = self.array {
            args.push(format!("--array=0-{}%{throttle}", tasks.saturating_sub(1)));
        }
        if let Some(id) = self.after_ok {
            args.push(format!("--dependency=afterok:{id}"));
            args.push("--kill-on-invalid-dep=yes".to_owned());
        }
        args.extend(self.extra.iter().cloned());
        let words: Vec<String> = self.command.iter().map(|w| shell_word(w)).collect();
        args.push(format!("--wrap=exec {}", words.join(" ")));
        args
    }
}

/// `word` quoted for `sh` (what `--wrap` runs the job with).
fn shell_word(word: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c);
    if !word.is_empty() && word.chars().all(plain) {
        word.to_owned()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// Runs a Slurm command; its stdout, or why it failed.
fn slurm(command: &'static str, args: &[String]) -> Result<String, SlurmError> {
    let out = Command::new(command)
        .args(args)
        .output()
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => SlurmError::Missing { command },
            _ => SlurmError::Failed {
                command: command.to_owned(),
                status: e.to_string(),
                said: String::new(),
            },
        })?;
    if !out.status.success() {
        return Err(SlurmError::Failed {
            command: format!("{command} {}", args.join(" ")),
            status: out.status.to_string(),
            said: String::from_utf8_lossy(&out.stderr).trim().to_owned(),
        });
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Checks that the commands a submission uses are here.
pub fn check_commands() -> Result<(), SlurmError> {
    for command in ["sbatch", "squeue", "scontrol"] {
        slurm(command, &["--version".to_owned()])?;
    }
    Ok(())
}

/// Checks that each of `names` (one partition, or a comma-separated list as
/// sbatch takes it) is one of the cluster's partitions, hidden ones included.
pub fn check_partition(names: &str) -> Result<(), SlurmError> {
    let args = ["--all", "--noheader", "--format=%R"].map(str::to_owned);
    let listed = slurm("sinfo", &args)?;
    let known: Vec<&str> = listed.split_whitespace().collect();
    match names.split(',').find(|name| !known.contains(name)) {
        None => Ok(()),
        Some(name) => Err(SlurmError::UnknownPartition {
            name: name.to_owned(),
            known: known.join(", "),
        }),
    }
}

/// Submits `job`; its id.
pub fn submit(job: &Submission) -> Result<JobId, SlurmError> {
    let printed = slurm("sbatch", &job.sbatch_args())?;
    // `--parsable` prints `id` or `id;cluster`, last (a site's wrapper may
    // print more before it).
    let last = printed.lines().rev().find(|l| !l.trim().is_empty());
    let id = last.unwrap_or_default().trim().split(';').next();
    id.unwrap_or_default()
        .parse()
        .map_err(|_| SlurmError::Unexpected {
            command: "sbatch",
            printed: printed.trim().to_owned(),
            expected: "a job id",
        })
}

/// Cancels the jobs `ids` (what a submission that failed halfway leaves).
pub fn cancel(ids: &[JobId]) -> Result<(), SlurmError> {
    let ids: Vec<String> = ids.iter().map(JobId::to_string).collect();
    slurm("scancel", &ids).map(drop)
}

/// Which task of a job a state is of: the job itself, or an array task.
pub type TaskIndex = Option<usize>;

/// The tasks of job `id` still in the queue (pending, running, completing …),
/// each with its state.
pub fn queued(id: JobId) -> Result<HashMap<TaskIndex, String>, SlurmError> {
    let printed = slurm(
        "squeue",
        &[
            "--noheader".to_owned(),
            "--array".to_owned(),
            format!("--jobs={id}"),
            "--format=%i|%T".to_owned(),
        ],
    );
    match printed {
        Ok(text) => Ok(parse_states(&text, id)
            .into_iter()
            .map(|(task, end)| (task, end.state))
            .collect()),
        // A job the controller has forgotten is no longer queued.
        Err(SlurmError::Failed { said, .. }) if said.contains("Invalid job id") => {
            Ok(HashMap::new())
        }
        Err(e) => Err(e),
    }
}

/// How a task ended (or where it is, while it has not).
#[derive(Clone, Debug, PartialEq)]
pub struct TaskEnd {
    /// Slurm's state: COMPLETED, FAILED, CANCELLED, TIMEOUT, OUT_OF_MEMORY …
    pub state: String,
    /// Slurm's `exit:signal` (empty where the command does not say).
    pub exit_code: String,
}

impl TaskEnd {
    /// Whether the task ran to a zero exit.
    pub fn completed(&self) -> bool {
        self.state == "COMPLETED"
    }
}

impl std::fmt::Display for TaskEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.exit_code.is_empty() {
            write!(f, "Slurm state {}", self.state)
        } else {
            write!(
                f,
                "Slurm state {}, exit code {}",
                self.state, self.exit_code
            )
        }
    }
}

/// The states of job `id`'s tasks as the controller knows them (it keeps a
/// task for `MinJobAge` after it ends), the others as the accounting does
/// where the cluster keeps it; tasks neither knows are absent.
pub fn ends(id: JobId) -> Result<HashMap<TaskIndex, TaskEnd>, SlurmError> {
    let accounting = slurm(
        "sacct",
        &[
            "--parsable2".to_owned(),
            "--noheader".to_owned(),
            format!("--jobs={id}"),
            "--format=JobID,State,ExitCode".to_owned(),
        ],
    );
    let mut known = match accounting {
        Ok(text) => parse_states(&text, id),
        // No accounting here (sacct says so and fails), or no sacct at all.
        Err(SlurmError::Failed { .. } | SlurmError::Missing { .. }) => HashMap::new(),
        Err(e) => return Err(e),
    };
    let controller = slurm(
        "scontrol",
        &["show".into(), "job".into(), "-o".into(), id.to_string()],
    );
    match controller {
        // The controller's word is the newer one.
        Ok(text) => known.extend(parse_scontrol(&text, id)),
        Err(SlurmError::Failed { said, .. }) if said.contains("Invalid job id") => {}
        Err(e) => return Err(e),
    }
    Ok(known)
}

/// The tasks a job id as Slurm prints it names, if it is of job `id`: `id`
/// itself, `id_index`, or a range of tasks ended alike (`id_[3-5,7]`).
fn tasks_of(printed: &str, id: JobId) -> Option<Vec<TaskIndex>> {
    let (job, tasks) = match printed.split_once('_') {
        Some((job, tasks)) => {
            let tasks = tasks.trim_start_matches('[').trim_end_matches(']');
            (job, task_range(tasks)?.into_iter().map(Some).collect())
        }
        None => (printed, vec![None]),
    };
    (job.parse::<JobId>().ok()? == id).then_some(tasks)
}

/// The indices of an array range as Slurm prints it: `3`, `3-5`, `1,3-5`,
/// with an optional throttle (`3-5%2`).
fn task_range(text: &str) -> Option<Vec<usize>> {
    let text = text.split('%').next()?;
    let mut indices = Vec::new();
    for part in text.split(',') {
        match part.split_once('-') {
            Some((first, last)) => {
                let (first, last): (usize, usize) = (first.parse().ok()?, last.parse().ok()?);
                // Slurm's own limit (MaxArraySize) is far below this.
                if last.saturating_sub(first) > 10_000_000 {
                    return None;
                }
                indices.extend(first..=last);
            }
            None => indices.push(part.parse().ok()?),
        }
    }
    Some(indices)
}

/// Lines `jobid|state[|exit]` (squeue `%i|%T`, sacct `JobID,State,ExitCode`);
/// job steps (`id_3.batch`) and other jobs are skipped. sacct's
/// `CANCELLED by 0` keeps its first word.
fn parse_states(text: &str, id: JobId) -> HashMap<TaskIndex, TaskEnd> {
    let mut states = HashMap::new();
    for line in text.lines() {
        let mut fields = line.trim().split('|');
        let Some(tasks) = fields.next().and_then(|job| tasks_of(job, id)) else {
            continue;
        };
        let Some(state) = fields.next().and_then(|s| s.split_whitespace().next()) else {
            continue;
        };
        let exit_code = fields.next().unwrap_or_default();
        for task in tasks {
            let end = TaskEnd {
                state: state.to_owned(),
                exit_code: exit_code.to_owned(),
            };
            states.insert(task, end);
        }
    }
    states
}

/// `scontrol show job -o` lines (one a job or array task, `Key=Value`
/// separated by spaces) of job `id`. A range (`ArrayTaskId=3-5%2`) is the
/// tasks the controller holds as one record: still pending, or ended alike
/// (a pending range cancelled).
fn parse_scontrol(text: &str, id: JobId) -> HashMap<TaskIndex, TaskEnd> {
    let mut ends = HashMap::new();
    for line in text.lines() {
        let field = |key: &str| {
            line.split_whitespace()
                .find_map(|w| w.strip_prefix(key)?.strip_prefix('='))
        };
        let tasks: Option<Vec<TaskIndex>> = match field("ArrayJobId") {
            Some(array) => (array.parse::<JobId>().ok() == Some(id))
                .then(|| field("ArrayTaskId").and_then(task_range))
                .flatten()
                .map(|range| range.into_iter().map(Some).collect()),
            None => (field("JobId").and_then(|j| j.parse::<JobId>().ok()) == Some(id))
                .then(|| vec![None]),
        };
        let (Some(tasks), Some(state)) = (tasks, field("JobState")) else {
            continue;
        };
        for task in tasks {
            let end = TaskEnd {
                state: state.to_owned(),
                exit_code: field("ExitCode").unwrap_or_default().to_owned(),
            };
            ends.insert(task, end);
        }
    }
    ends
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn squeue_and_sacct_lines_name_the_tasks_of_the_job() {
        let squeue = "41_0|RUNNING\n41_3|PENDING\n42_0|RUNNING\n";
        let states = parse_states(squeue, 41);
        assert_eq!(states.len(), 2);
        assert_eq!(states[&Some(3)].state, "PENDING");
        let sacct = "41_0|COMPLETED|0:0\n41_0.batch|COMPLETED|0:0\n41_1|CANCELLED by 0|0:15\n40|FAILED|1:0\n";
        let ends = parse_states(sacct, 41);
        assert_eq!(ends.len(), 2, "{ends:?}");
        assert_eq!(
            ends[&Some(1)],
            TaskEnd {
                state: "CANCELLED".into(),
                exit_code: "0:15".into()
            }
        );
        assert!(ends[&Some(0)].completed());
        assert_eq!(
            parse_states("40|FAILED|1:0", 40)[&None].to_string(),
            "Slurm state FAILED, exit code 1:0"
        );
    }

    #[test]
    fn scontrol_lines_give_each_array_task_its_end() {
        let text = "JobId=44 ArrayJobId=41 ArrayTaskId=3 JobName=granhop-sweep JobState=FAILED Reason=NonZeroExitCode ExitCode=1:0 WorkDir=/a b\n\
                    JobId=41 ArrayJobId=41 ArrayTaskId=4-5%2 JobState=PENDING ExitCode=0:0\n\
                    JobId=50 JobName=x JobState=COMPLETED ExitCode=0:0\n";
        let ends = parse_scontrol(text, 41);
        assert_eq!(ends.len(), 3, "{ends:?}");
        assert_eq!(ends[&Some(3)].state, "FAILED");
        assert_eq!(ends[&Some(3)].exit_code, "1:0");
        assert_eq!(ends[&Some(5)].state, "PENDING");
        assert_eq!(parse_scontrol(text, 50)[&None].state, "COMPLETED");
    }

    #[test]
    fn a_range_of_tasks_ended_alike_gives_each_its_end() {
        let sacct = "41_[3-5]|CANCELLED by 0|0:0\n41_[7,9-10%2]|CANCELLED by 0|0:0\n";
        let ends = parse_states(sacct, 41);
        let mut tasks: Vec<usize> = ends.keys().map(|t| t.expect("an array task")).collect();
        tasks.sort_unstable();
        assert_eq!(tasks, [3, 4, 5, 7, 9, 10]);
        assert_eq!(task_range("2-1"), Some(Vec::new()));
        assert_eq!(task_range("x"), None);
    }

    #[test]
    fn the_wrapped_command_is_quoted_for_the_shell() {
        let job = Submission {
            name: "granhop-sweep".into(),
            array: Some((6, 2)),
            cpus_per_task: 1,
            mem_mb: 600,
            output: "/r/slurm/batch0/task-%a.out".into(),
            chdir: "/r".into(),
            after_ok: Some(7),
            extra: vec!["--partition=debug".into()],
            command: vec![
                "/bin/granhop".into(),
                "grid-task".into(),
                "/r/it's here".into(),
            ],
        };
        let args = job.sbatch_args();
        assert!(args.contains(&"--array=0-5%2".to_owned()), "{args:?}");
        assert!(
            args.contains(&"--dependency=afterok:7".to_owned()),
            "{args:?}"
        );
        assert_eq!(
            args.last().expect("wrap"),
            r"--wrap=exec /bin/granhop grid-task '/r/it'\''s here'"
        );
    }
}
