//! Bad configs are refused with exit code 2 naming the field and value; bad
//! commands from the bus are counted and never applied by a live sim.

mod common;

use common::{granhop, out_dir, text};
use granhop_bus::iceoryx::Iceoryx;
use granhop_bus::{control_phase, MotorCommand, Publish, RobotState, Subscribe, Topic, Transport};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

fn refused(name: &str, toml: &str, expect: &str) {
    let dir = out_dir(name);
    let path = dir.join("bad.toml");
    std::fs::write(&path, toml).expect("write config");
    let out = granhop(&[
        "run",
        path.to_str().expect("utf-8"),
        "--out",
        dir.join("out").to_str().expect("utf-8"),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let said = text(&out);
    assert!(said.contains(expect), "expected `{expect}` in: {said}");
    assert!(!said.contains("panicked"), "{said}");
    assert!(
        !dir.join("out").join("run.mcap").exists(),
        "nothing may be started"
    );
}

#[test]
fn unknown_key_is_refused() {
    refused(
        "unknown-key",
        "[robot]\nbody_mass = 1.25\n",
        "unknown field `body_mass`",
    );
}

#[test]
fn negative_mass_is_refused() {
    refused(
        "negative-mass",
        "[robot]\nfoot_mass_kg = -0.25\n",
        "robot.foot_mass_kg = -0.25",
    );
}

#[test]
fn control_period_not_a_multiple_of_the_physics_step_is_refused() {
    refused(
        "period",
        "[timing]\ncontrol_rate_hz = 1000.0\nphysics_dt_s = 0.0007\n",
        "timing.physics_dt_s = 0.0007",
    );
}

#[test]
fn real_time_settings_out_of_range_are_refused() {
    refused(
        "rt-priority",
        "[timing]\nmode = \"real-time\"\nrealtime_priority = 120\n",
        "timing.realtime_priority = 120",
    );
    refused(
        "rt-cpu",
        "[timing]\nmode = \"real-time\"\nsim_cpu = 4096\n",
        "timing.sim_cpu = 4096",
    );
    refused(
        "rt-dem",
        "[ground]\nworld = \"dem\"\n[timing]\nmode = \"real-time\"\n",
        "timing.mode = real-time",
    );
}

#[test]
fn positive_impact_velocity_is_refused() {
    refused(
        "positive-v0",
        "[hop]\nimpact_velocity_mps = 1.0\n",
        "hop.impact_velocity_mps = 1",
    );
}

fn command(state: &RobotState, force_n: f64) -> MotorCommand {
    MotorCommand {
        force_n,
        feedforward_n: force_n,
        control_phase: control_phase::STANCE,
        ..MotorCommand::waiting(state.seq, state.sim_time_ns)
    }
}

/// A real sim process (the RFT hop) that the test plays the controller against.
struct PlayedSim {
    child: Child,
    states: <Iceoryx as Transport>::Subscriber<RobotState>,
    commands: <Iceoryx as Transport>::Publisher<MotorCommand>,
    _bus: Iceoryx,
}

impl PlayedSim {
    fn start(name: &str, overrides: &[&str]) -> Self {
        let run_id = format!("it-{name}-{}", std::process::id());
        let cfg = common::config("hop_rft.toml");
        let mut sim = Command::new(env!("CARGO_BIN_EXE_granhop"));
        sim.args(["sim", "--config", cfg.to_str().expect("utf-8")])
            .args(["--run-id", &run_id]);
        for o in overrides {
            sim.args(["--set", o]);
        }
        let child = sim.stderr(Stdio::null()).spawn().expect("start sim");
        let bus = Iceoryx::new(&run_id).expect("node");
        Self {
            child,
            states: bus.subscriber(Topic::State).expect("states"),
            commands: bus.publisher(Topic::Command).expect("commands"),
            _bus: bus,
        }
    }

    /// The next state the sim publishes, a resent copy included.
    fn receive(&self) -> RobotState {
        self.states
            .receive_timeout(Duration::from_secs(20))
            .expect("bus")
            .expect("a state")
    }

    /// The state of the tick after `last` (or tick 0): copies of `last`, which
    /// the sim sends again while no valid answer has come, are skipped.
    fn next_tick(&self, last: Option<&RobotState>) -> RobotState {
        loop {
            let state = self.receive();
            if last.map(|l| l.seq) != Some(state.seq) {
                return state;
            }
        }
    }

    fn send(&self, command: &MotorCommand) {
        self.commands.publish(command).expect("send");
    }
}

impl Drop for PlayedSim {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[test]
fn live_sim_counts_nan_stale_and_out_of_range_commands_and_applies_none() {
    let sim = PlayedSim::start(
        "nan",
        &["timing.tick_deadline_s=0.2", "timing.max_missed_ticks=3"],
    );
    let s0 = sim.next_tick(None);
    assert_eq!(s0.seq, 0);
    // NaN, out of range and stale, then a valid command.
    sim.send(&command(&s0, f64::NAN));
    sim.send(&command(&s0, 1e6));
    let mut stale = command(&s0, 5.0);
    stale.sim_time_ns += 1;
    sim.send(&stale);
    sim.send(&command(&s0, 7.0));
    let s1 = sim.next_tick(Some(&s0));
    assert_eq!(s1.rejected_commands, 3);
    assert_eq!(s1.applied_force_n, 7.0, "only the valid command is applied");
    assert_eq!(s1.fallback_active, 0);
    // Only a NaN for state 1: the deadline passes and the fallback (zero force) applies.
    sim.send(&command(&s1, f64::INFINITY));
    let s2 = sim.next_tick(Some(&s1));
    assert_eq!(s2.rejected_commands, 4);
    assert_eq!(s2.missed_commands, 1);
    assert_eq!(s2.fallback_active, 1);
    assert_eq!(s2.applied_force_n, 0.0);
    assert!(s2.body_height_m.is_finite() && s2.foot_height_m.is_finite());
    // Silence: after max_missed_ticks in a row the sim ends the run as failed.
    let mut last = s2;
    while last.run_status == granhop_bus::run_status::RUNNING {
        last = sim.next_tick(Some(&last));
    }
    assert_eq!(last.failure, granhop_bus::failure::CONTROLLER_SILENT);
}

/// A state or command lost in transit (as on a link that goes down and comes
/// back) costs a resend, not a missed tick; a repeated answer is not a refusal.
#[test]
fn live_sim_sends_an_unanswered_state_again_and_drops_a_repeated_answer() {
    let sim = PlayedSim::start("resend", &["timing.tick_deadline_s=5"]);
    let s0 = sim.next_tick(None);
    sim.send(&command(&s0, 3.0));
    // State 1 "lost": no answer to its first copy; the sim sends it again.
    let s1 = sim.next_tick(Some(&s0));
    let again = sim.receive();
    assert_eq!(again, s1, "the resent state is the same message");
    // Answer it twice, as a controller does that got both copies.
    sim.send(&command(&s1, 4.0));
    sim.send(&command(&s1, 4.0));
    let s2 = sim.next_tick(Some(&s1));
    assert_eq!(s2.missed_commands, 0, "no tick missed");
    assert_eq!(s2.fallback_active, 0);
    assert_eq!(s2.applied_force_n, 4.0);
    sim.send(&command(&s2, 5.0));
    let s3 = sim.next_tick(Some(&s2));
    assert_eq!(
        s3.rejected_commands, 0,
        "a repeated answer is not a refusal"
    );
    assert_eq!((s3.seq, s3.applied_force_n), (3, 5.0));
}
