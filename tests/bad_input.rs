//! Bad configs are refused with exit code 2 naming the field and value; bad
//! commands from the bus are counted and never applied by a live sim.

mod common;

use common::{granhop, out_dir, text};
use granhop_bus::iceoryx::Iceoryx;
use granhop_bus::{control_phase, MotorCommand, Publish, RobotState, Subscribe, Topic, Transport};
use std::process::{Command, Stdio};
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
        seq: state.seq,
        sim_time_ns: state.sim_time_ns,
        force_n,
        feedforward_n: force_n,
        feedback_n: 0.0,
        hop_index: 0,
        late_ticks: 0,
        control_phase: control_phase::STANCE,
        run_complete: 0,
    }
}

/// The test plays the controller against a real sim process.
#[test]
fn live_sim_counts_nan_stale_and_out_of_range_commands_and_applies_none() {
    let dir = out_dir("nan-commands");
    let run_id = format!("it-nan-{}", std::process::id());
    let cfg = common::config("hop_rft.toml");
    let mut sim = Command::new(env!("CARGO_BIN_EXE_granhop"))
        .args([
            "sim",
            "--config",
            cfg.to_str().expect("utf-8"),
            "--run-id",
            &run_id,
        ])
        .args([
            "--set",
            "timing.tick_deadline_s=0.2",
            "--set",
            "timing.max_missed_ticks=3",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .expect("start sim");
    let bus = Iceoryx::new(&run_id).expect("node");
    let states = bus.subscriber::<RobotState>(Topic::State).expect("states");
    let commands = bus
        .publisher::<MotorCommand>(Topic::Command)
        .expect("commands");
    let next = || {
        states
            .receive_timeout(Duration::from_secs(20))
            .expect("bus")
            .expect("a state")
    };
    let s0 = next();
    assert_eq!(s0.seq, 0);
    // NaN, out of range and stale, then a valid command.
    commands.publish(&command(&s0, f64::NAN)).expect("send");
    commands.publish(&command(&s0, 1e6)).expect("send");
    let mut stale = command(&s0, 5.0);
    stale.sim_time_ns += 1;
    commands.publish(&stale).expect("send");
    commands.publish(&command(&s0, 7.0)).expect("send");
    let s1 = next();
    assert_eq!(s1.rejected_commands, 3);
    assert_eq!(s1.applied_force_n, 7.0, "only the valid command is applied");
    assert_eq!(s1.fallback_active, 0);
    // Only a NaN for state 1: the deadline passes and the fallback (zero force) applies.
    commands
        .publish(&command(&s1, f64::INFINITY))
        .expect("send");
    let s2 = next();
    assert_eq!(s2.rejected_commands, 4);
    assert_eq!(s2.missed_commands, 1);
    assert_eq!(s2.fallback_active, 1);
    assert_eq!(s2.applied_force_n, 0.0);
    assert!(s2.body_height_m.is_finite() && s2.foot_height_m.is_finite());
    // Silence: after max_missed_ticks in a row the sim ends the run as failed.
    let mut last = s2;
    while last.run_status == granhop_bus::run_status::RUNNING {
        last = next();
    }
    assert_eq!(last.failure, granhop_bus::failure::CONTROLLER_SILENT);
    let _ = sim.kill();
    let _ = sim.wait();
    let _ = std::fs::remove_dir_all(dir);
}
