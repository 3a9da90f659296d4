//! A SIGKILLed controller or sim: the sim applies the fallback, `granhop run`
//! reports the failure naming the process, and the MCAP so far is readable.

mod common;

use common::{config, out_dir, python_read};
use std::process::{Command, Stdio};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// The tests of this file take turns: the real-time run keeps the wall clock,
/// and other runs beside it on two cores make its sim's stalls likelier
/// (see the real-time test). Each test holds this for its whole run.
static ONE_RUN_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Waits for the other tests' runs to end (a test that panicked still passes
/// the turn on).
fn one_run_at_a_time() -> MutexGuard<'static, ()> {
    ONE_RUN_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Starts a 1000-hop run of `config_name` with `overrides` (`--set`) and waits
/// until it is hopping (processes started, the recording past its first
/// flush); returns the launcher, the output folder and the process ids.
// The caller waits on the returned child; a panic here fails the test anyway.
#[allow(clippy::zombie_processes)]
fn start_long_run(
    name: &str,
    (config_name, overrides): (&str, &[&str]),
    stderr: Stdio,
) -> (std::process::Child, std::path::PathBuf, serde_json::Value) {
    let out = out_dir(name);
    let cfg = config(config_name);
    let mut launcher = Command::new(env!("CARGO_BIN_EXE_granhop"))
        .args([
            "run",
            cfg.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
        ])
        .args(["--set", "run.hops=1000"])
        .args(overrides.iter().flat_map(|o| ["--set", o]))
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()
        .expect("start granhop run");
    let give_up = Instant::now() + Duration::from_secs(60);
    loop {
        if Instant::now() >= give_up {
            let _ = launcher.kill();
            let _ = launcher.wait();
            panic!("the run never started");
        }
        let grown = std::fs::metadata(out.join("run.mcap")).is_ok_and(|m| m.len() > 20_000);
        if let (Ok(text), true) = (std::fs::read_to_string(out.join("processes.json")), grown) {
            let pids = serde_json::from_str(&text).expect("pids json");
            return (launcher, out, pids);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Starts a long run, waits until it is hopping, SIGKILLs `victim`, and returns
/// the launcher's exit status, its stderr, the time from kill to exit, and the
/// Python reader's view of the recording.
fn kill_mid_run(
    victim: &str,
    (config_name, overrides): (&str, &[&str]),
) -> (
    std::process::ExitStatus,
    String,
    Duration,
    serde_json::Value,
) {
    let name = format!("kill-{victim}-{}", config_name.trim_end_matches(".toml"));
    let run = (config_name, overrides);
    let (mut launcher, out, pids) = start_long_run(&name, run, Stdio::piped());
    let pid = pids[victim].as_i64().expect("pid") as libc::pid_t;
    // SAFETY: kill(2) on the pid of a child of the launcher that is still running.
    #[allow(unsafe_code)]
    let killed = unsafe { libc::kill(pid, libc::SIGKILL) };
    assert_eq!(killed, 0, "kill {victim}");
    let at = Instant::now();
    // A timeout on the wait (a hang guard, not a performance check).
    let give_up = at + Duration::from_secs(20);
    let output = loop {
        if let Some(_status) = launcher.try_wait().expect("wait") {
            break launcher.wait_with_output().expect("output");
        }
        if Instant::now() > give_up {
            let _ = launcher.kill();
            let _ = launcher.wait();
            panic!("granhop run hangs after {victim} was killed");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let took = at.elapsed();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    let py = python_read(&out.join("run.mcap"));
    (output.status, stderr, took, py)
}

#[test]
fn killed_controller_gets_the_fallback_and_the_run_reports_it() {
    let _turn = one_run_at_a_time();
    let (status, stderr, took, py) = kill_mid_run("controller", ("five_hops_rft.toml", &[]));
    eprintln!("launcher exited {took:?} after the controller was killed");
    assert!(!status.success());
    assert!(
        stderr.contains("error: controller was killed by signal 9"),
        "{stderr}"
    );
    let last = &py["last"]["/state"];
    assert_eq!(last["fallback_active"], 1, "last state {last}");
    assert_eq!(last["run_status"], 2, "failed");
    assert!(py["topics"]["/state"].as_u64().expect("states") > 100);
}

#[test]
fn in_real_time_a_killed_controller_gets_the_fallback_within_the_missed_tick_limit() {
    let _turn = one_run_at_a_time();
    // 100 missed ticks (0.1 s) rather than the config's 20: the sim, which
    // keeps the wall clock on this unprivileged host, was measured stalling
    // 20–26 ms now and then (a debug-profile run fell behind at 0.6–0.8 s in
    // two of two 3 s runs with 20, in none of four 4 s runs with 100), and a
    // stall inside the window ends the run as SIM_BEHIND (failure 7) before
    // the controller's silence is judged.
    let limit = ["timing.max_missed_ticks=100"];
    let (status, stderr, _, py) = kill_mid_run("controller", ("realtime_rft.toml", &limit));
    assert!(!status.success());
    assert!(
        stderr.contains("controller was killed by signal 9"),
        "{stderr}"
    );
    let last = &py["last"]["/state"];
    // Failed, with the fallback applied: as controller silent (1) once the
    // missed-tick limit passed, or as terminated (4) when the launcher, which
    // saw the controller die, stopped the sim first.
    assert_eq!(last["run_status"], 2, "{last}");
    assert!(matches!(last["failure"].as_u64(), Some(1 | 4)), "{last}");
    assert_eq!(last["fallback_active"], 1, "{last}");
    // The sim kept the wall clock: where it judged the controller silent,
    // the silent ticks were counted as missed (where the launcher stopped it
    // first, it may have missed none: seen once in CI, failure 4 with 0).
    if last["failure"] == 1 {
        assert!(
            last["missed_commands"].as_u64().expect("missed") >= 1,
            "{last}"
        );
    }
}

#[test]
fn killed_sim_stops_the_run_and_leaves_a_readable_recording() {
    let _turn = one_run_at_a_time();
    let (status, stderr, took, py) = kill_mid_run("sim", ("five_hops_rft.toml", &[]));
    eprintln!("launcher exited {took:?} after the sim was killed");
    assert!(!status.success());
    assert!(
        stderr.contains("error: sim was killed by signal 9"),
        "{stderr}"
    );
    assert!(py["topics"]["/state"].as_u64().expect("states") > 100);
    assert!(py["topics"]["/command"].as_u64().expect("commands") > 100);
}

#[test]
fn ctrl_c_stops_every_process_and_closes_the_recording() {
    let _turn = one_run_at_a_time();
    let (mut launcher, out, pids) =
        start_long_run("ctrl-c", ("five_hops_rft.toml", &[]), Stdio::null());
    let launcher_pid = libc::pid_t::try_from(launcher.id()).expect("pid");
    // SAFETY: kill(2) on our own running child.
    #[allow(unsafe_code)]
    let sent = unsafe { libc::kill(launcher_pid, libc::SIGINT) };
    assert_eq!(sent, 0);
    let status = launcher.wait().expect("launcher exits");
    assert_eq!(status.code(), Some(130));
    for (name, pid) in pids.as_object().expect("object") {
        let pid = pid.as_i64().expect("pid") as libc::pid_t;
        // SAFETY: signal 0 only checks whether the process exists.
        #[allow(unsafe_code)]
        let alive = unsafe { libc::kill(pid, 0) } == 0;
        assert!(!alive, "{name} still running after Ctrl-C");
    }
    let py = python_read(&out.join("run.mcap"));
    assert!(py["topics"]["/state"].as_u64().expect("states") > 100);
    // The sim saw the stop, applied the fallback and said so before the file closed.
    let last = &py["last"]["/state"];
    assert_eq!(
        (last["run_status"].as_u64(), last["failure"].as_u64()),
        (Some(2), Some(4)),
        "{last}"
    );
    assert_eq!(last["fallback_active"], 1);
}
