//! The fault matrix: {SIGKILL, SIGSTOP then SIGCONT} × {recorder, planner,
//! controller, sim, launcher} × {lockstep, real time}. Each cell starts a long
//! `granhop run`, waits until it hops, injects the fault, and checks: the run
//! ends within a bound (a run that goes on after a pause is then stopped with
//! Ctrl-C), no process outlives the run, the failing process is named, the
//! recording reads back (with the Python `mcap` reader too) up to the fault,
//! and what the recording lost is said. The cells run one after another (a
//! real-time run beside a busy lockstep one would measure the machine), and
//! the test prints the matrix as the table of docs/RELIABILITY.md.

mod common;

use common::{config, out_dir, python_read};
use granhop_recorder::read_run;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The signal a cell sends.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Fault {
    /// SIGKILL.
    Kill,
    /// SIGSTOP, a while ([`pause`]), SIGCONT.
    Pause,
}

/// The clock mode of a cell's run.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Lockstep,
    RealTime,
}

impl Mode {
    fn config(self) -> PathBuf {
        config(match self {
            Self::Lockstep => "five_hops_rft.toml",
            Self::RealTime => "realtime_rft.toml",
        })
    }
}

/// How long a paused process stays stopped: a second; the recorder longer,
/// so that it always overflows its 4096-state buffer and the run must go on
/// without it (real time: five seconds at 1 kHz; lockstep: two seconds, at
/// thousands of ticks a second even on a slow machine).
fn pause(victim: &str, mode: Mode) -> Duration {
    match (victim, mode) {
        ("recorder", Mode::RealTime) => Duration::from_secs(5),
        ("recorder", Mode::Lockstep) => Duration::from_secs(2),
        _ => Duration::from_secs(1),
    }
}

/// How long a run that goes on after a pause is watched before Ctrl-C.
const WATCH_AFTER_PAUSE: Duration = Duration::from_millis(1500);

/// Hang guards (not performance checks): the launcher must exit, and every
/// process be gone, within these after the fault.
const EXIT_BOUND: Duration = Duration::from_secs(30);
const GONE_BOUND: Duration = Duration::from_secs(10);

/// The failure codes of `granhop_bus::failure` that the checks name.
const TERMINATED: u64 = 4;
const CONTROLLER_SILENT: u64 = 1;
const SIM_BEHIND: u64 = 7;

/// What one cell saw.
struct Seen {
    /// The launcher's exit code (None: killed by a signal).
    exit: Option<i32>,
    /// From the fault to the launcher's exit.
    exit_after: Duration,
    /// From the fault until every process of the run was gone.
    gone_after: Duration,
    /// Processes of the run still alive after [`GONE_BOUND`].
    orphans: Vec<String>,
    /// The launcher's stderr.
    stderr: String,
    /// The Python reader's view of the recording.
    py: Value,
    /// States recorded when the fault came (granhop's reader).
    states_at_fault: usize,
}

impl Seen {
    fn last_state(&self) -> &Value {
        &self.py["last"]["/state"]
    }

    fn states(&self) -> u64 {
        self.py["topics"]["/state"].as_u64().unwrap_or(0)
    }

    /// (run_status, failure) of the last recorded state.
    fn ending(&self) -> (u64, u64) {
        let last = self.last_state();
        (
            last["run_status"].as_u64().unwrap_or(99),
            last["failure"].as_u64().unwrap_or(99),
        )
    }
}

/// Whether `pid` runs (a zombie, which its parent has not reaped, has ended).
fn alive(pid: i64) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|stat| {
        let state = stat
            .rsplit(')')
            .next()
            .and_then(|rest| rest.split_whitespace().next());
        state != Some("Z")
    })
}

#[allow(unsafe_code)]
fn signal(pid: i64, sig: libc::c_int) {
    let pid = libc::pid_t::try_from(pid).expect("pid");
    // SAFETY: kill(2) on a pid of this test's run; an ended one gives ESRCH.
    unsafe {
        libc::kill(pid, sig);
    }
}

/// Starts the cell's run and waits until it hops: processes up and a
/// recording holding at least 200 states.
#[allow(clippy::zombie_processes)] // the caller waits on the launcher
fn start(out: &Path, mode: Mode) -> (Child, serde_json::Map<String, Value>) {
    let mut launcher = Command::new(env!("CARGO_BIN_EXE_granhop"))
        .arg("run")
        .arg(mode.config())
        .arg("--out")
        .arg(out)
        .args([
            "--set",
            "run.hops=10000",
            "--set",
            "run.max_sim_time_s=3600",
        ])
        // Real time: 100 missed ticks (0.1 s) end the run, so that a busy test
        // machine's scheduling hiccups are not taken for the injected fault.
        .args(match mode {
            Mode::Lockstep => vec![],
            Mode::RealTime => vec!["--set", "timing.max_missed_ticks=100"],
        })
        .env("NO_COLOR", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start granhop run");
    let give_up = Instant::now() + Duration::from_secs(120);
    loop {
        assert!(Instant::now() < give_up, "the run never started hopping");
        let pids = std::fs::read_to_string(out.join("processes.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<Value>(&t).ok());
        let hopping = read_run(&out.join("run.mcap")).is_ok_and(|r| r.states.len() >= 200);
        if let (Some(Value::Object(pids)), true) = (pids, hopping) {
            return (launcher, pids);
        }
        if let Ok(Some(status)) = launcher.try_wait() {
            panic!("the run ended before the fault: {status}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Runs one cell.
fn run_cell(fault: Fault, victim: &str, mode: Mode) -> Seen {
    let out = out_dir(&format!("fault-{fault:?}-{victim}-{mode:?}"));
    let (mut launcher, pids) = start(&out, mode);
    let launcher_pid = i64::from(launcher.id());
    let victim_pid = if victim == "launcher" {
        launcher_pid
    } else {
        pids[victim].as_i64().expect("pid")
    };
    // The launcher's stderr, read as it comes (a full pipe would stall it).
    let mut pipe = launcher.stderr.take().expect("stderr");
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut pipe, &mut text).ok();
        text
    });
    let states_at_fault = read_run(&out.join("run.mcap")).map_or(0, |r| r.states.len());
    let at = Instant::now();
    match fault {
        Fault::Kill => signal(victim_pid, libc::SIGKILL),
        Fault::Pause => {
            signal(victim_pid, libc::SIGSTOP);
            std::thread::sleep(pause(victim, mode));
            signal(victim_pid, libc::SIGCONT);
            // A run that goes on is watched, then stopped as a user would.
            let watch_until = Instant::now() + WATCH_AFTER_PAUSE;
            while Instant::now() < watch_until && launcher.try_wait().expect("wait").is_none() {
                std::thread::sleep(Duration::from_millis(10));
            }
            if launcher.try_wait().expect("wait").is_none() {
                signal(launcher_pid, libc::SIGINT);
            }
        }
    }
    let status = loop {
        if let Some(status) = launcher.try_wait().expect("wait") {
            break status;
        }
        if at.elapsed() > EXIT_BOUND {
            for pid in pids
                .values()
                .filter_map(Value::as_i64)
                .chain([launcher_pid])
            {
                signal(pid, libc::SIGKILL);
            }
            let _ = launcher.wait();
            panic!("{fault:?} {victim} {mode:?}: granhop run hangs");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let exit_after = at.elapsed();
    while at.elapsed() < exit_after + GONE_BOUND
        && pids.values().filter_map(Value::as_i64).any(alive)
    {
        std::thread::sleep(Duration::from_millis(10));
    }
    let gone_after = at.elapsed();
    let orphans: Vec<String> = pids
        .iter()
        .filter(|(_, pid)| pid.as_i64().is_some_and(alive))
        .map(|(name, _)| name.clone())
        .collect();
    for pid in pids.values().filter_map(Value::as_i64) {
        signal(pid, libc::SIGKILL);
    }
    Seen {
        exit: status.code(),
        exit_after,
        gone_after,
        orphans,
        stderr: reader.join().expect("stderr reader"),
        py: python_read(&out.join("run.mcap")),
        states_at_fault,
    }
}

/// What the cell must show beyond the common checks; `Err` says what is wrong.
fn check(fault: Fault, victim: &str, mode: Mode, seen: &Seen) -> Result<(), String> {
    let says = |text: &str| {
        if seen.stderr.contains(text) {
            Ok(())
        } else {
            Err(format!("stderr lacks {text:?}"))
        }
    };
    let ending = seen.ending();
    let ends = |expected: (u64, u64)| {
        if ending == expected {
            Ok(())
        } else {
            Err(format!("last state ends {ending:?}, not {expected:?}"))
        }
    };
    let complete = || {
        if seen.py["complete"] == true {
            Ok(())
        } else {
            Err("the recorder did not close the file".to_owned())
        }
    };
    // A run that went on after a pause: stopped by Ctrl-C, every state since
    // the pause recorded or its loss stated.
    let went_on = || -> Result<(), String> {
        if seen.exit != Some(130) {
            return Err(format!("exit {:?}, not 130 (Ctrl-C)", seen.exit));
        }
        ends((2, TERMINATED))?;
        complete()?;
        let seq = seen.last_state()["seq"].as_u64().unwrap_or(0);
        if seen.states() <= seen.states_at_fault as u64 + 100 {
            return Err(format!(
                "the run did not go on: {} states, {} at the fault",
                seen.states(),
                seen.states_at_fault
            ));
        }
        let missing = (seq + 1).saturating_sub(seen.states());
        if missing > 0 {
            says(&format!("misses {missing} state(s)"))?;
        }
        if victim != "recorder" && missing > 0 {
            return Err(format!("{missing} states lost though the recorder ran"));
        }
        Ok(())
    };
    match (fault, victim) {
        (Fault::Kill, "launcher") => {
            if seen.exit.is_some() {
                return Err(format!("launcher exit {:?} after SIGKILL", seen.exit));
            }
            complete()?;
            ends((2, TERMINATED))
        }
        (Fault::Kill, "recorder") => {
            says("error: recorder was killed by signal 9")?;
            says("not closed: read up to its last whole chunk")?;
            if seen.states() < 200 {
                return Err(format!("only {} states readable", seen.states()));
            }
            Ok(())
        }
        (Fault::Kill, "sim") => {
            says("error: sim was killed by signal 9")?;
            says("recording ends while the run went on")?;
            complete()?;
            ends((0, 0))
        }
        (Fault::Kill, _) => {
            says(&format!("error: {victim} was killed by signal 9"))?;
            complete()?;
            // In real time the sim may see the silence before the launcher's stop.
            match (mode, victim, ending) {
                (Mode::RealTime, "controller", (2, CONTROLLER_SILENT)) => Ok(()),
                _ => ends((2, TERMINATED)),
            }?;
            if seen.last_state()["fallback_active"] != 1 {
                return Err("no fallback in the last state".to_owned());
            }
            Ok(())
        }
        (Fault::Pause, "controller") if mode == Mode::RealTime => {
            says("run failed (controller silent)")?;
            complete()?;
            ends((2, CONTROLLER_SILENT))
        }
        (Fault::Pause, "sim") if mode == Mode::RealTime => {
            says("run failed (sim behind real time)")?;
            complete()?;
            ends((2, SIM_BEHIND))
        }
        (Fault::Pause, "recorder") => {
            went_on()?;
            // The sim went on while the recorder was stopped past its buffer:
            // it did not wait for it.
            let seq = seen.last_state()["seq"].as_u64().unwrap_or(0);
            if (seq + 1).saturating_sub(seen.states()) == 0 {
                return Err("no state was skipped: the sim waited for the stopped recorder".into());
            }
            Ok(())
        }
        (Fault::Pause, _) => went_on(),
    }
}

#[test]
fn every_fault_ends_in_bounded_time_names_its_process_and_leaves_a_readable_recording() {
    let mut failures = Vec::new();
    eprintln!("| mode | fault | process | launcher exit | exit after | all gone after | states | last state | lost |");
    eprintln!("|---|---|---|---|---|---|---|---|---|");
    for mode in [Mode::Lockstep, Mode::RealTime] {
        for fault in [Fault::Kill, Fault::Pause] {
            for victim in ["recorder", "planner", "controller", "sim", "launcher"] {
                let seen = run_cell(fault, victim, mode);
                let seq = seen.last_state()["seq"].as_u64().unwrap_or(0);
                eprintln!(
                    "| {mode:?} | {fault:?} | {victim} | {} | {:.2} s | {:.2} s | {} | {:?} | {} |",
                    seen.exit.map_or("killed".to_owned(), |c| c.to_string()),
                    seen.exit_after.as_secs_f64(),
                    seen.gone_after.as_secs_f64(),
                    seen.states(),
                    seen.ending(),
                    (seq + 1).saturating_sub(seen.states()),
                );
                let mut verdict = check(fault, victim, mode, &seen);
                if !seen.orphans.is_empty() {
                    verdict = Err(format!("orphans: {:?}", seen.orphans));
                }
                if let Err(why) = verdict {
                    failures.push(format!(
                        "{mode:?} {fault:?} {victim}: {why}\n{}",
                        seen.stderr
                            .lines()
                            .rev()
                            .take(6)
                            .collect::<Vec<_>>()
                            .join("\n")
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
