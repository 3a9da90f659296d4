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

/// Checks that `name` is one of the cluster's partitions.
pub fn check_partition(name: &str) -> Result<(), SlurmError> {
    let listed = slurm(
        "sinfo",
        &["--noheader".to_owned(), "--format=%R".to_owned()],
    )?;
    let known: Vec<&str> = listed.split_whitespace().collect();
    if known.contains(&name) {
        Ok(())
    } else {
        Err(SlurmError::UnknownPartition {
            name: name.to_owned(),
            known: known.join(", "),
        })
    }
}

/// Submits `job`; its id.
pub fn submit(job: &Submission) -> Result<JobId, SlurmError> {
    let printed = slurm("sbatch", &job.sbatch_args())?;
    // `--parsable` prints `id` or `id;cluster`.
    let id = printed.trim().split(';').next().unwrap_or_default();
    id.parse().map_err(|_| SlurmError::Unexpected {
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

/// The states of job `id`'s tasks as the controller knows them, else as the
/// accounting does; tasks neither knows are absent.
pub fn ends(id: JobId) -> Result<HashMap<TaskIndex, TaskEnd>, SlurmError> {
    let controller = slurm(
        "scontrol",
        &["show".into(), "job".into(), "-o".into(), id.to_string()],
    );
    match controller {
        Ok(text) => {
            let known = parse_scontrol(&text, id);
            if !known.is_empty() {
                return Ok(known);
            }
        }
        Err(SlurmError::Failed { said, .. }) if said.contains("Invalid job id") => {}
        Err(e) => return Err(e),
    }
    match slurm(
        "sacct",
        &[
            "--parsable2".to_owned(),
            "--noheader".to_owned(),
            format!("--jobs={id}"),
            "--format=JobID,State,ExitCode".to_owned(),
        ],
    ) {
        Ok(text) => Ok(parse_states(&text, id)),
        // No accounting (and the controller forgot the job): nothing known.
        Err(SlurmError::Failed { .. }) => Ok(HashMap::new()),
        Err(e) => Err(e),
    }
}

/// The task a job id as Slurm prints it names, if it is of job `id`: `id`
/// itself, or `id_index`.
fn task_of(printed: &str, id: JobId) -> Option<TaskIndex> {
    let (job, task) = match printed.split_once('_') {
        Some((job, task)) => (job, Some(task.parse().ok()?)),
        None => (printed, None),
    };
    (job.parse::<JobId>().ok()? == id).then_some(task)
}

/// Lines `jobid|state[|exit]` (squeue `%i|%T`, sacct `JobID,State,ExitCode`);
/// job steps (`id_3.batch`) and other jobs are skipped. sacct's
/// `CANCELLED by 0` keeps its first word.
fn parse_states(text: &str, id: JobId) -> HashMap<TaskIndex, TaskEnd> {
    text.lines()
        .filter_map(|line| {
            let mut fields = line.trim().split('|');
            let task = task_of(fields.next()?, id)?;
            let state = fields.next()?.split_whitespace().next()?.to_owned();
            let exit_code = fields.next().unwrap_or_default().to_owned();
            Some((task, TaskEnd { state, exit_code }))
        })
        .collect()
}

/// `scontrol show job -o` lines (one a job or array task, `Key=Value`
/// separated by spaces) of job `id`.
fn parse_scontrol(text: &str, id: JobId) -> HashMap<TaskIndex, TaskEnd> {
    text.lines()
        .filter_map(|line| {
            let field = |key: &str| {
                line.split_whitespace()
                    .find_map(|w| w.strip_prefix(key)?.strip_prefix('='))
            };
            let job: JobId = field("JobId")?.parse().ok()?;
            let task = match field("ArrayJobId") {
                Some(array) => {
                    let array: JobId = array.parse().ok()?;
                    // A pending range (`3-5%2`) is still queued, not ended.
                    (array == id).then_some(Some(field("ArrayTaskId")?.parse().ok()?))?
                }
                None => (job == id).then_some(None)?,
            };
            let end = TaskEnd {
                state: field("JobState")?.to_owned(),
                exit_code: field("ExitCode").unwrap_or_default().to_owned(),
            };
            Some((task, end))
        })
        .collect()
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
        assert_eq!(ends.len(), 1, "{ends:?}");
        assert_eq!(ends[&Some(3)].state, "FAILED");
        assert_eq!(ends[&Some(3)].exit_code, "1:0");
        assert_eq!(parse_scontrol(text, 50)[&None].state, "COMPLETED");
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
