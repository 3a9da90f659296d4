//! `granhop sweep --scheduler slurm` through a real single-node Slurm
//! (scripts/slurm.sh, started by scripts/test as root): the α tables and every
//! trial's forces equal the local pool's byte for byte (and an experiment's
//! trial table and hops on the RFT ground equal its local run's); a killed array task
//! leaves its trial unfinished, `--collect` names it with its Slurm state, and
//! a resubmission runs that trial alone; a preparation that fails on the node
//! cancels the array and names every trial; a second submission while the
//! first is queued, an unknown partition, and the flags that only Slurm takes
//! are refused before anything is submitted.

mod common;

use common::{config, granhop, out_dir, text};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const NEEDS_SLURM: &str = "needs a running Slurm: `SLURM_CONF=$(scripts/slurm.sh up)` as root \
                           (scripts/test does it and runs these tests)";

fn path(p: &Path) -> &str {
    p.to_str().expect("utf-8")
}

/// `granhop sweep configs/sweep_small.toml --out <out> --bed-cache <beds> <more>`.
fn sweep_small(out: &Path, beds: &Path, more: &[&str]) -> std::process::Output {
    let sweep = config("sweep_small.toml");
    let mut args = vec![
        "sweep",
        path(&sweep),
        "--out",
        path(out),
        "--bed-cache",
        path(beds),
    ];
    args.extend(more);
    granhop(&args)
}

/// Every file the trials and the tables wrote that must not depend on where
/// they ran: the α tables and each trial's force–depth samples.
fn results(out: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files = vec![out.join("alpha_seed1.csv"), out.join("alpha_mean.csv")];
    let trials = out.join("trials/seed1");
    let mut cells: Vec<PathBuf> = std::fs::read_dir(&trials)
        .expect("trials")
        .map(|e| e.expect("entry").path().join("forces.csv"))
        .collect();
    cells.sort();
    files.extend(cells);
    files
        .into_iter()
        .map(|f| {
            let bytes = std::fs::read(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            (f.strip_prefix(out).expect("inside").to_path_buf(), bytes)
        })
        .collect()
}

fn slurm_is_up() {
    let sinfo = Command::new("sinfo").arg("--noheader").output();
    assert!(
        sinfo.is_ok_and(|o| o.status.success()),
        "{NEEDS_SLURM}: sinfo does not answer (SLURM_CONF={:?})",
        std::env::var("SLURM_CONF")
    );
}

/// The ids `jobs.json` of batch `k` gives (preparation, array).
fn batch_jobs(out: &Path, k: usize) -> (u64, u64) {
    let file = out.join(format!("slurm/batch{k}/jobs.json"));
    let jobs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(file).expect("jobs.json")).expect("json");
    let id = |key: &str| jobs[key].as_u64().expect("job id");
    (id("prepare_job"), id("array_job"))
}

/// `squeue`'s `%i|%T` lines of `job`'s tasks still in the queue.
fn queued(job: u64) -> Vec<String> {
    let out = Command::new("squeue")
        .args([
            "--noheader",
            "--array",
            &format!("--jobs={job}"),
            "--format=%i|%T",
        ])
        .output()
        .expect("squeue");
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_owned)
        .collect()
}

fn wait_until(what: &str, mut done: impl FnMut() -> bool) {
    let deadline = Instant::now() + Duration::from_secs(300);
    while !done() {
        assert!(Instant::now() < deadline, "{what} within 300 s");
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
#[ignore = "needs a running Slurm: scripts/test starts one as root (scripts/slurm.sh) and runs it"]
fn a_sweep_on_slurm_writes_the_local_pools_tables_byte_for_byte() {
    slurm_is_up();
    let dir = out_dir("slurm-sweep");
    let beds = dir.join("beds");
    let local = dir.join("local");
    let run = sweep_small(&local, &beds, &[]);
    assert!(run.status.success(), "{}", text(&run));

    let on_slurm = dir.join("slurm");
    let run = sweep_small(
        &on_slurm,
        &beds,
        &["--scheduler", "slurm", "--poll-s", "0.5"],
    );
    let said = text(&run);
    assert!(run.status.success(), "{said}");
    assert!(said.contains("submitted 6 trials to Slurm"), "{said}");
    assert_eq!(results(&on_slurm), results(&local));
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(on_slurm.join("sweep.json")).expect("sweep.json"),
    )
    .expect("json");
    assert_eq!(summary["scheduler"], "slurm", "{summary}");
    assert_eq!(
        summary["failed"].as_array().map(Vec::len),
        Some(0),
        "{summary}"
    );
    // Each task ran the local worker's command into its trial's own log.
    let task_log = std::fs::read_to_string(on_slurm.join("slurm/batch0/task-0.out")).expect("log");
    assert!(task_log.contains("granhop intrude"), "{task_log}");
    assert!(task_log.contains("exit status: 0"), "{task_log}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The rows of `trials.csv` in `out`, each column by name but the two that
/// differ between any two runs (`wall_time_s`, `dir`).
fn trial_rows(out: &Path) -> Vec<Vec<(String, String)>> {
    let mut reader = csv::Reader::from_path(out.join("trials.csv")).expect("trials.csv");
    let header = reader.headers().expect("header").clone();
    reader
        .records()
        .map(|row| {
            let row = row.expect("row");
            header
                .iter()
                .zip(row.iter())
                .filter(|(name, _)| !["wall_time_s", "dir"].contains(name))
                .map(|(name, value)| (name.to_owned(), value.to_owned()))
                .collect()
        })
        .collect()
}

#[test]
#[ignore = "needs a running Slurm: scripts/test starts one as root (scripts/slurm.sh) and runs it"]
fn an_experiment_on_slurm_hops_as_the_local_pool_does() {
    slurm_is_up();
    let dir = out_dir("slurm-experiment");
    let grid = dir.join("experiment.toml");
    std::fs::write(
        &grid,
        format!(
            "run_config = {:?}\nimpact_velocities_mps = [-0.2, -0.5]\nfoot_sides_m = [0.05]\n\
             reference_foot_side_m = 0.05\nseeds = [1]\ncontrollers = [\"ff\", \"ff+fb\"]\n\
             single_hops = true\nmulti_hops = 2\nworkers = 2\nthreads_per_trial = 1\n\
             overrides = [\"timing.tick_deadline_s=10\"]\n",
            path(&config("hop_rft.toml"))
        ),
    )
    .expect("write");
    // A lockstep tick whose command is later than `tick_deadline_s` (0.25 s by
    // default) counts a missed command and parts the runs: in CI, with the
    // other Slurm tests' trials on the same two cores, one two-hop run missed
    // one. Ten seconds keep the test about equality, not about load.
    let run = |out: &Path, more: &[&str]| {
        let mut args = vec!["experiment", path(&grid), "--out", path(out)];
        args.extend(more);
        granhop(&args)
    };
    let local = dir.join("local");
    let here = run(&local, &[]);
    assert!(here.status.success(), "{}", text(&here));
    let on_slurm = dir.join("slurm");
    let there = run(&on_slurm, &["--scheduler", "slurm", "--poll-s", "0.5"]);
    assert!(there.status.success(), "{}", text(&there));
    assert!(
        text(&there).contains("submitted 8 trials to Slurm"),
        "{}",
        text(&there)
    );
    let rows = trial_rows(&on_slurm);
    assert_eq!(rows.len(), 8);
    assert_eq!(rows, trial_rows(&local));
    for trial in [
        "hops1/foot5cm/v0_-0.5/seed1_fffb",
        "hops2/foot5cm/v0_-0.2/seed1_ff",
    ] {
        let hops = |out: &Path| std::fs::read(out.join("trials").join(trial).join("hops.csv"));
        assert_eq!(
            hops(&on_slurm).expect("hops.csv"),
            hops(&local).expect("hops.csv"),
            "{trial}"
        );
    }
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(on_slurm.join("experiment.json")).expect("experiment.json"),
    )
    .expect("json");
    assert_eq!(summary["scheduler"], "slurm", "{summary}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[ignore = "needs a running Slurm: scripts/test starts one as root (scripts/slurm.sh) and runs it"]
fn a_killed_array_task_is_named_and_its_trial_alone_is_resubmitted() {
    slurm_is_up();
    let dir = out_dir("slurm-cancel");
    let beds = dir.join("beds");
    let out = dir.join("out");
    let detached = sweep_small(
        &out,
        &beds,
        &["--scheduler", "slurm", "--detach", "--max-running", "1"],
    );
    assert!(detached.status.success(), "{}", text(&detached));
    assert!(text(&detached).contains("--collect"), "{}", text(&detached));
    let (prepare, array) = batch_jobs(&out, 0);

    // A second submission into the same folder while the first is queued.
    let twice = sweep_small(&out, &beds, &["--scheduler", "slurm"]);
    assert!(!twice.status.success(), "{}", text(&twice));
    assert!(
        text(&twice).contains("still queued or running"),
        "{}",
        text(&twice)
    );
    assert!(
        !out.join("slurm/batch1").exists(),
        "nothing more was submitted"
    );

    // Kill a task still waiting its turn (one runs at a time): a running one
    // may finish its trial before the signal lands.
    let mut killed = String::new();
    wait_until("a task running and the others waiting", || {
        let tasks = queued(array);
        let running = tasks.iter().any(|l| l.ends_with("|RUNNING"));
        match tasks.iter().rev().find(|l| l.ends_with("|PENDING")) {
            Some(line) if running => {
                killed = line.split('|').next().expect("id").to_owned();
                true
            }
            _ => false,
        }
    });
    let scancel = Command::new("scancel")
        .arg(&killed)
        .status()
        .expect("scancel");
    assert!(scancel.success());
    wait_until("the batch to leave the queue", || {
        queued(prepare).is_empty() && queued(array).is_empty()
    });
    let index: usize = killed
        .split('_')
        .nth(1)
        .expect("task")
        .parse()
        .expect("index");

    let collected = sweep_small(&out, &beds, &["--collect"]);
    let said = text(&collected);
    assert!(
        !collected.status.success(),
        "one trial is unfinished: {said}"
    );
    // A pending task cancelled leaves no record on a Slurm without accounting
    // (the controller drops it from the array's), so its state is not named.
    assert!(said.contains("unfinished"), "{said}");
    assert!(said.contains(&format!("task-{index}.out")), "{said}");
    assert!(said.contains("collected 5 finished trials"), "{said}");

    let resubmitted = sweep_small(&out, &beds, &["--scheduler", "slurm", "--poll-s", "0.5"]);
    let said = text(&resubmitted);
    assert!(resubmitted.status.success(), "{said}");
    assert!(said.contains("5 already finished"), "{said}");
    assert!(said.contains("submitted 1 trials to Slurm"), "{said}");
    let tasks: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("slurm/batch1/tasks.json")).expect("tasks.json"),
    )
    .expect("json");
    assert_eq!(tasks["tasks"].as_array().map(Vec::len), Some(1), "{tasks}");

    // The same tables as a local pool's, the killed trial included.
    let local = dir.join("local");
    let run = sweep_small(&local, &beds, &[]);
    assert!(run.status.success(), "{}", text(&run));
    assert_eq!(results(&out), results(&local));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[ignore = "needs a running Slurm: scripts/test starts one as root (scripts/slurm.sh) and runs it"]
fn an_unknown_partition_is_refused_before_anything_is_submitted() {
    slurm_is_up();
    let dir = out_dir("slurm-partition");
    let out = dir.join("out");
    let run = sweep_small(
        &out,
        &dir.join("beds"),
        &["--scheduler", "slurm", "--partition", "nowhere"],
    );
    let said = text(&run);
    assert!(!run.status.success(), "{said}");
    assert!(
        said.contains("partition \"nowhere\" is not one of this cluster's (debug)"),
        "{said}"
    );
    assert!(!out.join("slurm").exists(), "nothing submitted: {said}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[ignore = "needs a running Slurm: scripts/test starts one as root (scripts/slurm.sh) and runs it"]
fn a_preparation_that_fails_on_the_node_cancels_the_array_and_names_every_trial() {
    slurm_is_up();
    let dir = out_dir("slurm-prepare-fails");
    let out = dir.join("out");
    // A bed cache no node can write: the preparation job cannot settle into it.
    let run = sweep_small(
        &out,
        Path::new("/proc/granhop-beds"),
        &["--scheduler", "slurm", "--poll-s", "0.5"],
    );
    let said = text(&run);
    assert!(!run.status.success(), "{said}");
    let not_run = said.matches("not run: the preparation job").count();
    assert_eq!(not_run, 6, "every trial named: {said}");
    assert!(said.contains("prepare.out"), "{said}");
    let log = std::fs::read_to_string(out.join("slurm/batch0/prepare.out")).expect("log");
    assert!(log.contains("/proc/granhop-beds"), "{log}");
    assert!(!out.join("alpha_seed1.csv").exists(), "{said}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn without_sbatch_a_slurm_sweep_says_so_before_anything_is_submitted() {
    let dir = out_dir("slurm-missing");
    let out = dir.join("out");
    let empty = dir.join("bin");
    std::fs::create_dir_all(&empty).expect("folder");
    let sweep = config("sweep_small.toml");
    let run = Command::new(env!("CARGO_BIN_EXE_granhop"))
        .args([
            "sweep",
            path(&sweep),
            "--out",
            path(&out),
            "--scheduler",
            "slurm",
        ])
        .env("PATH", &empty)
        .output()
        .expect("granhop");
    let said = text(&run);
    assert_eq!(run.status.code(), Some(1), "{said}");
    assert!(
        said.contains("needs Slurm's `sbatch`, which is not on PATH"),
        "{said}"
    );
    assert!(!out.join("slurm").exists(), "{said}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn slurm_only_flags_without_slurm_and_bad_values_are_refused_naming_the_flag() {
    let dir = out_dir("slurm-flags");
    let out = dir.join("out");
    for (flags, said_) in [
        (
            &["--partition", "debug"][..],
            "--partition = debug: needs --scheduler slurm",
        ),
        (
            &["--detach"][..],
            "--detach = true: needs --scheduler slurm",
        ),
        (
            &["--scheduler", "slurm", "--max-running", "0"][..],
            "--max-running = 0",
        ),
        (
            &["--scheduler", "slurm", "--poll-s", "0"][..],
            "--poll-s = 0",
        ),
    ] {
        let run = sweep_small(&out, &dir.join("beds"), flags);
        assert_eq!(run.status.code(), Some(2), "{flags:?}: {}", text(&run));
        assert!(text(&run).contains(said_), "{flags:?}: {}", text(&run));
    }
    assert!(!out.exists(), "nothing ran");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_task_list_or_folder_the_node_cannot_reach_is_said_to_be_unshared() {
    let dir = out_dir("slurm-unshared");
    let missing = dir.join("slurm/batch0/tasks.json");
    let run = granhop(&["grid-task", "--tasks", path(&missing), "--prepare"]);
    let said = text(&run);
    assert!(!run.status.success(), "{said}");
    assert!(said.contains("cannot read the task list"), "{said}");
    assert!(said.contains("on a file system the nodes share"), "{said}");

    // A node without the submitting folder: Slurm starts the job elsewhere.
    let list = dir.join("tasks.json");
    let elsewhere = serde_json::json!({
        "exe": env!("CARGO_BIN_EXE_granhop"), "threads_per_trial": 1,
        "workdir": "/nonexistent/submitted-here", "prepare": ["--version"],
        "prepare_threads": 1, "tasks": [],
    });
    std::fs::write(&list, elsewhere.to_string()).expect("write");
    let run = granhop(&["grid-task", "--tasks", path(&list), "--prepare"]);
    let said = text(&run);
    assert!(!run.status.success(), "{said}");
    assert!(
        said.contains("not in /nonexistent/submitted-here where it was submitted"),
        "{said}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
