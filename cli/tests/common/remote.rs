//! Runs whose processes talk over Zenoh: the sim, recorder and bridge on one
//! side, planner and controller on the other (the same machine, or another
//! network namespace: each side can be wrapped in a command prefix such as
//! `ip netns exec <ns>`).

use super::root;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// One side of a remote run.
#[derive(Clone, Debug, Default)]
pub struct Side {
    /// A command prefix (e.g. `ip netns exec granhop-a`), empty for none.
    pub prefix: Vec<String>,
    /// Zenoh options for this side's processes (`--zenoh-listen …` for the
    /// bridge, `--zenoh-connect …` for the remote processes).
    pub zenoh: Vec<String>,
    /// A folder of `scripts/remote_credentials.sh`: each process then also
    /// takes `--zenoh-config <folder>/<bridge|planner|controller>.json5`.
    pub credentials: Option<PathBuf>,
}

impl Side {
    /// The Zenoh options of the process `role`.
    fn zenoh_args(&self, role: &str) -> Vec<String> {
        let mut args = self.zenoh.clone();
        if let Some(dir) = &self.credentials {
            args.extend([
                "--zenoh-config".to_owned(),
                dir.join(format!("{role}.json5")).display().to_string(),
            ]);
        }
        args
    }
}

/// A process of the run, its stderr going to a log file.
pub struct Spawned {
    /// Its name (also its log's name).
    pub name: String,
    /// The child.
    pub child: Child,
    /// The log file.
    pub log: PathBuf,
}

/// Starts `granhop <args>` behind `prefix`, stderr to `<dir>/<name>.log`.
pub fn spawn(dir: &Path, name: &str, prefix: &[String], args: &[String]) -> Spawned {
    let log = dir.join(format!("{name}.log"));
    let file = std::fs::File::create(&log).expect("log file");
    let (program, rest) = match prefix.split_first() {
        Some((first, rest)) => (first.clone(), rest.to_vec()),
        None => (env!("CARGO_BIN_EXE_granhop").to_owned(), Vec::new()),
    };
    let mut command = Command::new(program);
    command.args(rest);
    if !prefix.is_empty() {
        command.arg(env!("CARGO_BIN_EXE_granhop"));
    }
    let child = command
        .args(args)
        .env("NO_COLOR", "1")
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(file)
        .spawn()
        .expect("start granhop");
    Spawned {
        name: name.to_owned(),
        child,
        log,
    }
}

/// Waits for `child` at most `limit`; `None` if it is still running.
pub fn wait_at_most(child: &mut Child, limit: Duration) -> Option<ExitStatus> {
    let end = Instant::now() + limit;
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            return Some(status);
        }
        if Instant::now() > end {
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits until `log` holds `line` (a process says it got somewhere); a
/// process that never says so within a minute fails the test rather than
/// hang it.
pub fn wait_for_log(log: &Path, line: &str) {
    let give_up = Instant::now() + Duration::from_secs(60);
    while !std::fs::read_to_string(log)
        .unwrap_or_default()
        .contains(line)
    {
        assert!(Instant::now() < give_up, "no `{line}` in {}", log.display());
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// SIGTERM, then up to 10 s for the process to exit (SIGKILL after): whether
/// it exited on its own.
pub fn stop(p: &mut Spawned) -> bool {
    let pid = p.child.id().to_string();
    let _ = Command::new("kill").args(["-TERM", &pid]).status();
    if wait_at_most(&mut p.child, Duration::from_secs(10)).is_some() {
        return true;
    }
    let _ = p.child.kill();
    let _ = p.child.wait();
    false
}

/// The `key=value` fields of the last line of `log` holding all of `markers`.
pub fn log_fields(log: &Path, markers: &[&str]) -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(log).unwrap_or_default();
    let line = text
        .lines()
        .rev()
        .find(|l| markers.iter().all(|m| l.contains(m)))
        .unwrap_or_else(|| panic!("no line with {markers:?} in {}:\n{text}", log.display()));
    line.split_whitespace()
        .filter_map(|w| w.split_once('='))
        .map(|(k, v)| (k.to_owned(), v.trim_matches('"').to_owned()))
        .collect()
}

/// A numeric field of [`log_fields`].
pub fn field(fields: &BTreeMap<String, String>, key: &str) -> u64 {
    fields
        .get(key)
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no numeric {key} in {fields:?}"))
}

/// The processes of a remote run, started.
pub struct RemoteRun {
    /// The run id.
    pub run_id: String,
    /// Where the logs and the recording go.
    pub dir: PathBuf,
    /// Sim, recorder, bridge (local side), planner, controller (remote side).
    pub processes: Vec<Spawned>,
}

/// A helper script's process; its stdout is read as it comes (a full pipe
/// would stall it), line by line.
pub struct Helper {
    /// The child.
    pub child: Child,
    lines: std::sync::mpsc::Receiver<String>,
}

impl Helper {
    /// Starts `python3 <script> <args>` (stdout piped, stderr to `log`).
    pub fn python(prefix: &[String], script: &str, args: &[String], log: &Path) -> Self {
        use std::io::BufRead;
        let (program, rest) = match prefix.split_first() {
            Some((first, rest)) => (first.clone(), rest.to_vec()),
            None => ("python3".to_owned(), Vec::new()),
        };
        let mut command = Command::new(program);
        command.args(rest);
        if !prefix.is_empty() {
            command.arg("python3");
        }
        let mut child = command
            .arg(root().join(script))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(std::fs::File::create(log).expect("log"))
            .spawn()
            .expect("python3 with eclipse-zenoh (pip install eclipse-zenoh)");
        let stdout = child.stdout.take().expect("piped stdout");
        let (sender, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stdout)
                .lines()
                .map_while(Result::ok)
            {
                if sender.send(line).is_err() {
                    break;
                }
            }
        });
        Self { child, lines }
    }

    /// Reads lines until one equals `line` (the script says it is ready).
    pub fn wait_for_line(&mut self, line: &str) {
        while let Ok(got) = self.lines.recv_timeout(Duration::from_secs(30)) {
            if got == line {
                return;
            }
        }
        panic!("the helper printed no {line:?} line");
    }

    /// The rest of its stdout, once it has ended (killed after `limit`).
    pub fn rest(mut self, limit: Duration) -> Vec<String> {
        if wait_at_most(&mut self.child, limit).is_none() {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
        // The reader thread ends at EOF, closing the channel.
        self.lines.iter().collect()
    }
}

impl RemoteRun {
    /// Starts the run of `config` (with `overrides`): bridge, sim and recorder
    /// on `local`; then `meanwhile` (to start viewers, say), then planner and
    /// controller on `remote`.
    pub fn start(
        dir: &Path,
        config: &Path,
        overrides: &[&str],
        local: &Side,
        remote: &Side,
        meanwhile: impl FnOnce(&str),
    ) -> Self {
        std::fs::create_dir_all(dir).expect("run folder");
        let run_id = format!(
            "remote-{}-{}",
            std::process::id(),
            dir.file_name().and_then(|n| n.to_str()).unwrap_or("run")
        );
        let mut common: Vec<String> = vec![
            "--config".into(),
            config.display().to_string(),
            "--run-id".into(),
            run_id.clone(),
        ];
        for o in overrides {
            common.extend(["--set".to_owned(), (*o).to_owned()]);
        }
        let with = |head: &[&str], tail: &[String]| -> Vec<String> {
            head.iter()
                .map(|s| s.to_string())
                .chain(common.iter().cloned())
                .chain(tail.iter().cloned())
                .collect()
        };
        let mut bridge_args: Vec<String> = [
            "bridge",
            "--run-id",
            &run_id,
            "--to-zenoh",
            "state",
            "--from-zenoh",
            "command,plan_request,plan",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        bridge_args.extend(local.zenoh_args("bridge"));
        let mcap = dir.join("run.mcap").display().to_string();
        let remote_args = |role: &str| -> Vec<String> {
            let mut args = vec!["--transport".to_owned(), "zenoh".to_owned()];
            args.extend(remote.zenoh_args(role));
            args
        };
        let bridge = spawn(dir, "bridge", &local.prefix, &bridge_args);
        // Remote clients connect once: the bridge must listen first.
        wait_for_log(&bridge.log, "bridge up");
        let mut processes = vec![
            bridge,
            spawn(
                dir,
                "sim",
                &local.prefix,
                &with(&["sim", "--wait-for-recorder"], &[]),
            ),
            spawn(
                dir,
                "recorder",
                &local.prefix,
                &with(&["recorder", "--out", &mcap], &[]),
            ),
        ];
        meanwhile(&run_id);
        processes.extend([
            spawn(
                dir,
                "planner",
                &remote.prefix,
                &with(&["planner"], &remote_args("planner")),
            ),
            spawn(
                dir,
                "controller",
                &remote.prefix,
                &with(&["controller"], &remote_args("controller")),
            ),
        ]);
        Self {
            run_id,
            dir: dir.to_owned(),
            processes,
        }
    }

    /// The process named `name`.
    pub fn process(&mut self, name: &str) -> &mut Spawned {
        self.processes
            .iter_mut()
            .find(|p| p.name == name)
            .unwrap_or_else(|| panic!("no process {name}"))
    }

    /// Waits up to `limit` for the sim to end, then stops every process:
    /// the sim's exit status, and whether every process exited on SIGTERM
    /// (nothing hung).
    pub fn finish(mut self, limit: Duration) -> (Option<ExitStatus>, bool, PathBuf) {
        let sim = wait_at_most(&mut self.process("sim").child, limit);
        // The recorder closes its file by itself once it has the run's end
        // (a hang guard only: SIGTERM below also makes it drain and close).
        if let Some(recorder) = self.processes.iter_mut().find(|p| p.name == "recorder") {
            wait_at_most(&mut recorder.child, Duration::from_secs(10));
        }
        let mut clean = true;
        for p in &mut self.processes {
            if p.child.try_wait().expect("wait").is_none() {
                clean &= stop(p);
            }
        }
        (sim, clean, self.dir)
    }
}

/// `hops.csv` of `granhop run <config>` into `dir` on this machine.
pub fn local_hops(dir: &Path, config: &Path, overrides: &[&str]) -> String {
    let out = super::run_config(config, dir, overrides);
    assert!(out.status.success(), "{}", super::text(&out));
    std::fs::read_to_string(dir.join("hops.csv")).expect("hops.csv")
}

/// `hops.csv` of `granhop report` on the recording in `dir`.
pub fn reported_hops(dir: &Path) -> String {
    let mcap = dir.join("run.mcap").display().to_string();
    let out = super::granhop(&["report", &mcap]);
    assert!(out.status.success(), "{}", super::text(&out));
    std::fs::read_to_string(dir.join("hops.csv")).expect("hops.csv")
}

/// The sum of the numeric `keys` in the last line of `log` holding all of `markers`.
pub fn sum_fields(log: &Path, markers: &[&str], keys: &[&str]) -> u64 {
    let fields = log_fields(log, markers);
    keys.iter().map(|k| field(&fields, k)).sum()
}

/// The bridge's refusals of bytes that were not commands.
pub const WIRE_REJECTS: [&str; 3] = [
    "rejected_wrong_version",
    "rejected_wrong_type",
    "rejected_wrong_length",
];
/// The sim gate's refusals of well-formed commands.
pub const GATE_REJECTS: [&str; 4] = [
    "rejected_non_finite",
    "rejected_stale",
    "rejected_future",
    "rejected_out_of_range",
];

/// Checks that every malformed message a `rogue_peer.py --send malformed`
/// reported (`sent`) was refused: the bridge refused the bytes that are not
/// commands, the sim's gate the commands with NaN forces.
pub fn assert_malformed_refused(run_dir: &Path, sent: &serde_json::Value) {
    let count = |k: &str| sent[k].as_u64().expect("count");
    assert_eq!(
        sum_fields(
            &run_dir.join("bridge.log"),
            &["forwarded", "topic=command"],
            &WIRE_REJECTS
        ),
        count("random") + count("wrong_version") + count("wrong_length")
    );
    assert_eq!(
        sum_fields(&run_dir.join("sim.log"), &["run over"], &GATE_REJECTS),
        count("nan")
    );
}
