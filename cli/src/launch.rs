//! `granhop run`: starts recorder, planner, controller and sim as separate OS
//! processes on one run id, watches them, stops them cleanly at the end, on a
//! failure or on Ctrl-C, then analyses the recording.

use anyhow::{bail, Context};
use granhop_recorder::live::LiveAddress;
use granhop_report::progress::Progress;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

/// The processes of a run, in start order.
pub const PROCESSES: [&str; 4] = ["recorder", "planner", "controller", "sim"];

/// What to launch.
#[derive(Clone, Debug)]
pub struct LaunchSpec {
    /// The config file.
    pub config: PathBuf,
    /// `--set` overrides passed on to every process.
    pub overrides: Vec<String>,
    /// Output folder.
    pub out_dir: PathBuf,
    /// Bus run id.
    pub run_id: String,
    /// The settled-bed cache the sim loads a DEM bed from
    /// (`GRANHOP_BED_CACHE` of every process).
    pub bed_cache: PathBuf,
    /// The sim time the run should take, s: the sim's progress lines drive a
    /// bar against it (`None`: they are printed as they come).
    pub expected_sim_time_s: Option<f64>,
    /// Where the recorder serves the live view, if it does.
    pub live: Option<LiveAddress>,
}

/// How the processes ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Ending {
    /// The recorder closed the file after the run ended on its own.
    Completed,
    /// A process exited before the end: its name and why.
    ProcessFailed {
        /// The process.
        process: String,
        /// Its exit status and last error line.
        reason: String,
    },
    /// Ctrl-C / SIGTERM to the launcher.
    Interrupted,
}

struct Running {
    name: &'static str,
    child: Child,
    last_error: Arc<Mutex<String>>,
    /// Forwards the child's stderr; ends when the child's stderr closes.
    reader: Option<std::thread::JoinHandle<()>>,
}

fn spawn(name: &'static str, spec: &LaunchSpec) -> anyhow::Result<Running> {
    let exe = std::env::current_exe().context("locating the granhop executable")?;
    let mut cmd = Command::new(exe);
    cmd.arg(name)
        .arg("--config")
        .arg(&spec.config)
        .arg("--run-id")
        .arg(&spec.run_id)
        .env("GRANHOP_BED_CACHE", &spec.bed_cache)
        .env(
            crate::launcher_watch::LAUNCHER_PID_ENV,
            std::process::id().to_string(),
        );
    for o in &spec.overrides {
        cmd.arg("--set").arg(o);
    }
    match name {
        "recorder" => {
            cmd.arg("--out").arg(spec.out_dir.join("run.mcap"));
            if let Some(live) = &spec.live {
                cmd.arg("--live-host").arg(&live.host);
                cmd.arg("--live-port").arg(live.port.to_string());
            }
        }
        "sim" => {
            cmd.arg("--wait-for-recorder");
        }
        _ => {}
    }
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("starting {name}"))?;
    let last_error = Arc::new(Mutex::new(String::new()));
    let expected = spec.expected_sim_time_s;
    let reader = child.stderr.take().map(|stderr| {
        let last = Arc::clone(&last_error);
        std::thread::spawn(move || {
            let mut bar = None;
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                // Progress lines feed the bar (when the run's length is known), never the log.
                if let Some(t) = line.strip_prefix(granhop_sim::process::PROGRESS_PREFIX) {
                    if let (Ok(t), Some(total)) = (t.parse::<f64>(), expected) {
                        bar.get_or_insert_with(|| Progress::new("simulating"))
                            .update(t / total, format!("sim time {t:.2} of about {total:.2} s"));
                    }
                    continue;
                }
                eprintln!("[{name}] {line}");
                if line.contains("error") || line.contains("ERROR") {
                    *last.lock().unwrap_or_else(PoisonError::into_inner) = line;
                }
            }
            if let Some(bar) = bar {
                bar.finish();
            }
        })
    });
    Ok(Running {
        name,
        child,
        last_error,
        reader,
    })
}

fn terminate(r: &Running) {
    if let Ok(pid) = libc::pid_t::try_from(r.child.id()) {
        // SAFETY: kill(2) with a pid we spawned and still own (not yet reaped) and
        // a valid signal number; it has no memory effects in this process.
        #[allow(unsafe_code)]
        unsafe {
            libc::kill(pid, libc::SIGTERM);
        }
    }
}

fn describe(status: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exited with status {code}"),
        (None, Some(sig)) => format!("was killed by signal {sig}"),
        _ => "ended".into(),
    }
}

/// What a run writes into its output folder (the recording, the process ids,
/// the report): all removed before a run starts, so that a run that fails
/// leaves no result of an earlier run beside its own.
pub const RUN_OUTPUTS: [&str; 6] = [
    "run.mcap",
    "processes.json",
    "summary.json",
    "hops.csv",
    "com.png",
    "com.svg",
];

/// Creates `dir` and removes the [`RUN_OUTPUTS`] an earlier run left there.
fn fresh_out_dir(dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for name in RUN_OUTPUTS {
        let path = dir.join(name);
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(e).with_context(|| format!("removing the earlier {}", path.display()))
            }
            _ => {}
        }
    }
    Ok(())
}

/// Starts the processes, waits for the run to end, stops everything.
pub fn launch(spec: &LaunchSpec, interrupted: &AtomicBool) -> anyhow::Result<Ending> {
    fresh_out_dir(&spec.out_dir)?;
    let mut running = Vec::new();
    for name in PROCESSES {
        let started = spawn(name, spec).and_then(|r| {
            running.push(r);
            if name == "recorder" {
                await_recorder(spec, &mut running)?;
            }
            Ok(())
        });
        if let Err(e) = started {
            stop_all(&mut running);
            return Err(e);
        }
    }
    write_pids(&spec.out_dir, &running)?;
    let ending = watch(&mut running, interrupted);
    stop_all(&mut running);
    Ok(ending)
}

/// Waits until the recorder subscribes to every topic, so it records each
/// message from the first (history alone is not enough: iceoryx2 hands it over
/// only when the publisher next sends).
fn await_recorder(spec: &LaunchSpec, running: &mut [Running]) -> anyhow::Result<()> {
    use granhop_bus::{MotorCommand, Plan, PlanRequest, RobotState, Topic, Transport};
    let bus = granhop_bus::iceoryx::Iceoryx::new(&spec.run_id)?;
    let deadline = Instant::now() + Duration::from_secs(20);
    while Instant::now() < deadline {
        let ready = bus.subscriber_count::<RobotState>(Topic::State)? >= 1
            && bus.subscriber_count::<MotorCommand>(Topic::Command)? >= 1
            && bus.subscriber_count::<PlanRequest>(Topic::PlanRequest)? >= 1
            && bus.subscriber_count::<Plan>(Topic::Plan)? >= 1;
        if ready {
            return Ok(());
        }
        if let Some(r) = running.iter_mut().find(|r| r.name == "recorder") {
            if let Ok(Some(status)) = r.child.try_wait() {
                bail!("recorder {} before it was ready", describe(status));
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    bail!("the recorder did not subscribe within 20 s")
}

fn write_pids(dir: &Path, running: &[Running]) -> anyhow::Result<()> {
    let pids: BTreeMap<&str, u32> = running.iter().map(|r| (r.name, r.child.id())).collect();
    let path = dir.join("processes.json");
    std::fs::write(&path, serde_json::to_string_pretty(&pids)?)
        .with_context(|| format!("writing {}", path.display()))
}

/// How long the recorder may take to close the file once the sim has ended
/// the run: it drains what is queued (a few thousand messages at most) and
/// writes the summary. One that takes longer is stopped or hung.
const RECORDER_FINISH: Duration = Duration::from_secs(10);

/// How long after the sim's exit the recorder may take to stop by itself
/// before it is told to (SIGTERM: it drains and closes the file). A recorder
/// that fell behind may have missed the message that ends the run, and with
/// the sim gone nothing more can come.
const RECORDER_CATCH_UP: Duration = Duration::from_secs(1);

fn watch(running: &mut [Running], interrupted: &AtomicBool) -> Ending {
    let mut run_over_at: Option<Instant> = None;
    let mut recorder_told = false;
    loop {
        if interrupted.load(Ordering::SeqCst) {
            return Ending::Interrupted;
        }
        for r in running.iter_mut() {
            let Ok(Some(status)) = r.child.try_wait() else {
                continue;
            };
            if r.name == "recorder" && status.success() {
                return Ending::Completed;
            }
            let run_over =
                status.success() || status.code() == Some(i32::from(crate::args::EXIT_RUN_FAILED));
            if r.name == "sim" && run_over {
                // The run is over (its outcome is in the last state); the
                // recorder is closing the file.
                run_over_at.get_or_insert_with(Instant::now);
                continue;
            }
            // The child's last words may still be in its pipe: read them to the end.
            if let Some(reader) = r.reader.take() {
                let _ = reader.join();
            }
            let last = r
                .last_error
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .clone();
            let mut reason = describe(status);
            if !last.is_empty() {
                reason = format!("{reason}: {last}");
            }
            return Ending::ProcessFailed {
                process: r.name.to_string(),
                reason,
            };
        }
        if !recorder_told && run_over_at.is_some_and(|at| at.elapsed() > RECORDER_CATCH_UP) {
            recorder_told = true;
            eprintln!(
                "warning: the run is over but the recorder has not seen its end: stopping it"
            );
            for r in running.iter_mut().filter(|r| r.name == "recorder") {
                terminate(r);
            }
        }
        if run_over_at.is_some_and(|at| at.elapsed() > RECORDER_FINISH) {
            return Ending::ProcessFailed {
                process: "recorder".to_owned(),
                reason: format!(
                    "did not close the recording within {} s of the run's end \
                     (stopped or hung; the file holds what it flushed before)",
                    RECORDER_FINISH.as_secs()
                ),
            };
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Stops every live process: the sim first (it publishes a final state with the
/// fallback applied), then the recorder (it drains and closes the file), then the
/// rest; anything still alive after a grace period is killed.
fn stop_all(running: &mut [Running]) {
    let alive = |r: &mut Running| matches!(r.child.try_wait(), Ok(None));
    let grace = |running: &mut [Running], name: &str, wait: Duration| {
        let deadline = Instant::now() + wait;
        while Instant::now() < deadline && running.iter_mut().any(|r| r.name == name && alive(r)) {
            std::thread::sleep(Duration::from_millis(5));
        }
    };
    for r in running.iter_mut().filter(|r| r.name == "sim") {
        if alive(r) {
            terminate(r);
        }
    }
    // Let the sim publish its last state before the recorder drains.
    std::thread::sleep(Duration::from_millis(100));
    for r in running.iter_mut().filter(|r| r.name == "recorder") {
        if alive(r) {
            terminate(r);
        }
    }
    grace(running, "recorder", Duration::from_millis(600));
    for r in running.iter_mut() {
        if alive(r) {
            terminate(r);
        }
    }
    // The sim stays at least its 0.3 s linger after its last state.
    let deadline = Instant::now() + Duration::from_millis(500);
    while Instant::now() < deadline && running.iter_mut().any(alive) {
        std::thread::sleep(Duration::from_millis(5));
    }
    for r in running.iter_mut() {
        if alive(r) {
            let _ = r.child.kill();
        }
        let _ = r.child.wait();
    }
}

/// A run id unique on this machine: config stem, launcher pid and start time.
pub fn fresh_run_id(config: &Path) -> String {
    let stem = config
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("run")
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect::<String>();
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    format!("{stem}-{}-{nanos}", std::process::id())
}

/// Installs the Ctrl-C / SIGTERM handler for the launcher.
pub fn interrupt_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = Arc::clone(&flag);
    ctrlc::set_handler(move || f.store(true, Ordering::SeqCst))
        .context("installing the Ctrl-C handler")?;
    Ok(flag)
}
