//! A five-hop run with the planner and controller on Zenoh and the sim,
//! recorder and bridge on iceoryx2, on this machine over TCP loopback: the
//! hops are those of the local run; a Python client (eclipse-zenoh) reads the
//! state through the bridge; a hostile Python peer's malformed commands are
//! refused and counted, none applied. (The same across network namespaces,
//! with TLS and access control, is cli/tests/netns_run.rs.)

mod common;

use common::remote::{
    assert_malformed_refused, field, local_hops, log_fields, reported_hops, Helper, RemoteRun, Side,
};
use common::{config, free_port, out_dir};
use std::time::Duration;

/// A free TCP port on the loopback interface (bound, read, released).
#[test]
fn five_hops_over_zenoh_equal_the_local_run_and_malformed_commands_are_refused() {
    let dir = out_dir("remote-run");
    let cfg = config("five_hops_rft.toml");
    let local = local_hops(&dir.join("local"), &cfg, &[]);

    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let sim_side = Side {
        zenoh: vec!["--zenoh-listen".into(), endpoint.clone()],
        ..Side::default()
    };
    let remote_side = Side {
        zenoh: vec!["--zenoh-connect".into(), endpoint.clone()],
        ..Side::default()
    };
    let remote_dir = dir.join("remote");
    let mut helpers = Vec::new();
    let run = RemoteRun::start(&remote_dir, &cfg, &[], &sim_side, &remote_side, |run_id| {
        let args = |extra: &[&str]| -> Vec<String> {
            ["--run-id", run_id, "--connect", &endpoint]
                .iter()
                .chain(extra)
                .map(|s| s.to_string())
                .collect()
        };
        let mut viewer = Helper::python(
            &[],
            "docs/python/state_client.py",
            &args(&[]),
            &remote_dir.join("viewer.log"),
        );
        viewer.wait_for_line("subscribed");
        let mut rogue = Helper::python(
            &[],
            "cli/tests/support/rogue_peer.py",
            &args(&["--send", "malformed", "--each", "5"]),
            &remote_dir.join("rogue.log"),
        );
        rogue.wait_for_line("ready");
        helpers.extend([viewer, rogue]);
    });
    let (sim, clean, remote_dir) = run.finish(Duration::from_secs(120));
    assert!(clean, "a process did not stop on SIGTERM");
    let rogue = helpers.pop().expect("rogue").rest(Duration::from_secs(30));
    let viewer = helpers.pop().expect("viewer").rest(Duration::from_secs(30));
    let sim_log = remote_dir.join("sim.log");
    assert!(
        sim.expect("the sim ended").success(),
        "{}",
        std::fs::read_to_string(&sim_log).unwrap_or_default()
    );

    // The hops are the local run's, to the last digit.
    assert_eq!(reported_hops(&remote_dir), local);

    // Every malformed message was refused: the bridge refused the bytes that
    // are not commands, the sim's gate the commands with NaN forces.
    let sent: serde_json::Value =
        serde_json::from_str(rogue.last().expect("rogue's report")).expect("JSON");
    assert_eq!(
        (&sent["connected"], &sent["matched"]),
        (&true.into(), &true.into()),
        "{rogue:?}"
    );
    assert_malformed_refused(&remote_dir, &sent);
    let sim_counts = log_fields(&sim_log, &["run over"]);
    assert_eq!(field(&sim_counts, "missed"), 0);

    // The Python client printed every state, through the bridge.
    let states: Vec<serde_json::Value> = viewer
        .iter()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    let ticks = field(&sim_counts, "ticks");
    assert_eq!(states.len() as u64, ticks);
    assert_eq!(states[0]["seq"], 0);
    assert_eq!(states.last().expect("a state")["seq"], ticks - 1);
}
