//! `granhop replay`: a recorded five-hop run republished on iceoryx2 as fast
//! as the subscribers take it arrives whole and unchanged (the replayer stays
//! until told to stop, so nothing is lost to a slow reader), a time window
//! replays only its messages, the states replayed at 1× drive a controller
//! process to exactly the recorded commands, and `--reexecute` finds the recorded
//! controller bitwise equal and a changed gain divergent.

mod common;

use common::remote::{spawn, stop, wait_at_most, wait_for_log};
use common::{config, granhop, out_dir, run_config, text};
use granhop_bus::iceoryx::Iceoryx;
use granhop_bus::{MotorCommand, RobotState, Subscribe, Topic, Transport};
use granhop_recorder::read_run;
use std::path::Path;
use std::time::Duration;

fn record(dir: &Path) -> std::path::PathBuf {
    let run = run_config(&config("five_hops_rft.toml"), dir, &[]);
    assert!(run.status.success(), "{}", text(&run));
    dir.join("run.mcap")
}

/// How long a reader waits for the next message before it gives up (a hang
/// guard: a replay that stops short fails the comparison after it).
const HANG_GUARD: Duration = Duration::from_secs(60);

/// Receives `n_states` states and `n_commands` commands, from both at once (a
/// publisher that exits takes its unread samples along, so neither may wait
/// for the other); fewer if the streams stop.
fn receive_both(
    states: &impl Subscribe<RobotState>,
    n_states: usize,
    commands: &impl Subscribe<MotorCommand>,
    n_commands: usize,
) -> (Vec<RobotState>, Vec<MotorCommand>) {
    let (mut s, mut c) = (Vec::new(), Vec::new());
    let mut last_progress = std::time::Instant::now();
    while (s.len() < n_states || c.len() < n_commands) && last_progress.elapsed() < HANG_GUARD {
        let before = s.len() + c.len();
        while let Some(m) = states.try_receive().expect("receive") {
            s.push(m);
        }
        while let Some(m) = commands.try_receive().expect("receive") {
            c.push(m);
        }
        if s.len() + c.len() > before {
            last_progress = std::time::Instant::now();
        } else {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    (s, c)
}

#[test]
fn replay_republishes_every_message_of_a_recording_and_of_a_window() {
    let dir = out_dir("replay");
    let mcap = record(&dir.join("run"));
    let recorded = read_run(&mcap).expect("recording");
    let mcap_arg = mcap.display().to_string();

    // As fast as possible: every state and command, unchanged, in order.
    let run_id = format!("replay-all-{}", std::process::id());
    let bus = Iceoryx::new(&run_id).expect("node");
    let states = bus.subscriber::<RobotState>(Topic::State).expect("sub");
    let commands = bus.subscriber::<MotorCommand>(Topic::Command).expect("sub");
    let args: Vec<String> = [
        "replay", &mcap_arg, "--run-id", &run_id, "--speed", "0", "--linger", "120",
    ]
    .map(String::from)
    .to_vec();
    let mut replayer = spawn(&dir, "replay-all", &[], &args);
    let (got_states, got_commands) = receive_both(
        &states,
        recorded.states.len(),
        &commands,
        recorded.commands.len(),
    );
    assert!(stop(&mut replayer), "the replayer did not stop on SIGTERM");
    assert_eq!(got_states, recorded.states);
    assert_eq!(got_commands, recorded.commands);

    // A window: only the states logged between 1.0 and 1.5 s, taken down by a
    // recorder process (a second reader in this process has missed a whole
    // replay now and then; a recorder process has not: docs/REMOTE.md).
    let run_id = format!("replay-window-{}", std::process::id());
    let cfg = config("five_hops_rft.toml").display().to_string();
    let got = dir.join("window.mcap").display().to_string();
    let recorder_args: Vec<String> = [
        "recorder", "--config", &cfg, "--run-id", &run_id, "--out", &got,
    ]
    .map(String::from)
    .to_vec();
    let mut recorder = spawn(&dir, "window-recorder", &[], &recorder_args);
    wait_for_log(&recorder.log, "recording");
    let args: Vec<String> = [
        "replay", &mcap_arg, "--run-id", &run_id, "--speed", "0", "--from", "1.0", "--to", "1.5",
        "--topics", "state", "--linger", "1",
    ]
    .map(String::from)
    .to_vec();
    let mut replayer = spawn(&dir, "replay-window", &[], &args);
    let replayed = wait_at_most(&mut replayer.child, Duration::from_secs(120));
    assert!(
        replayed.is_some_and(|s| s.success()),
        "the window replay failed"
    );
    assert!(stop(&mut recorder), "the recorder did not stop on SIGTERM");
    let expected: Vec<RobotState> = recorded
        .states
        .iter()
        .filter(|s| (1_000_000_000..=1_500_000_000).contains(&s.sim_time_ns))
        .copied()
        .collect();
    // Exactly the window: nothing before it, nothing after it.
    let window = read_run(Path::new(&got)).expect("window recording");
    assert_eq!(window.states.len(), 501);
    assert_eq!(window.states, expected);
    assert!(window.commands.is_empty());
}

#[test]
fn replayed_states_drive_a_controller_process_to_the_recorded_commands() {
    let dir = out_dir("replay-controller");
    let mcap = record(&dir.join("run"));
    let recorded = read_run(&mcap).expect("recording");
    let run_id = format!("replay-controller-{}", std::process::id());
    let cfg = config("five_hops_rft.toml").display().to_string();
    let common = |process: &str| -> Vec<String> {
        [process, "--config", &cfg, "--run-id", &run_id]
            .map(String::from)
            .to_vec()
    };
    // A recorder process takes the controller's answers down.
    let got = dir.join("answers.mcap").display().to_string();
    let mut recorder_args = common("recorder");
    recorder_args.extend(["--out".to_owned(), got.clone()]);
    let mut recorder = spawn(&dir, "recorder", &[], &recorder_args);
    wait_for_log(&recorder.log, "recording");
    let mut controller_args = common("controller");
    // Replayed states come when the replay sends them: no wall-clock staleness.
    controller_args.extend(["--set".into(), "controller.stale_state_timeout_s=60".into()]);
    let mut controller = spawn(&dir, "controller", &[], &controller_args);
    let mcap_arg = mcap.display().to_string();
    let args: Vec<String> = [
        "replay",
        &mcap_arg,
        "--run-id",
        &run_id,
        "--speed",
        "1",
        "--topics",
        "state,plan",
        "--wait-for",
        "state,plan",
        "--linger",
        "120",
    ]
    .map(String::from)
    .to_vec();
    let mut replayer = spawn(&dir, "replayer", &[], &args);
    // The recorder stops by itself once the controller says its hops are done.
    let ended = wait_at_most(&mut recorder.child, Duration::from_secs(120));
    assert!(stop(&mut replayer), "the replayer did not stop on SIGTERM");
    assert!(
        stop(&mut controller),
        "the controller did not stop on SIGTERM"
    );
    assert!(
        ended.is_some_and(|s| s.success()),
        "the recorder did not finish"
    );
    let answered = read_run(Path::new(&got)).expect("answers");
    assert_eq!(answered.commands.len(), recorded.commands.len());
    assert_eq!(answered.commands, recorded.commands);
}

#[test]
fn reexecution_finds_the_recorded_controller_equal_and_a_changed_gain_divergent() {
    let dir = out_dir("reexecute");
    let mcap = record(&dir);
    let mcap = mcap.to_str().expect("utf-8");
    let same = granhop(&["replay", "--reexecute", mcap]);
    assert!(same.status.success(), "{}", text(&same));
    assert!(text(&same).contains("bitwise equal: 2197 commands compared over 2197 states"));

    let changed = granhop(&[
        "replay",
        "--reexecute",
        mcap,
        "--set",
        "controller.com_kp_n_per_m=3100",
    ]);
    assert_eq!(changed.status.code(), Some(1), "{}", text(&changed));
    let verdict = text(&changed);
    assert!(verdict.contains("diverges at tick "), "{verdict}");
    let tick: u64 = verdict
        .split("diverges at tick ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .expect("a tick");
    // The gain acts from the first stance tick with a tracking error, not at 0.
    assert!(tick > 0 && tick < 2197, "{verdict}");

    let bad = granhop(&["replay", "--reexecute", mcap, "--set", "controller.kp=1"]);
    assert_eq!(bad.status.code(), Some(2), "{}", text(&bad));
    assert!(text(&bad).contains("unknown field `kp`"), "{}", text(&bad));
}
