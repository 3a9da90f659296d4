//! A five-hop run with the planner and controller on Zenoh and the sim,
//! recorder and bridge on iceoryx2, on this machine over TCP loopback: the
//! hops are those of the local run; a Python client (eclipse-zenoh) reads the
//! state through the bridge; a hostile Python peer's malformed commands are
//! refused and counted, none applied. (The same across network namespaces,
//! with TLS and access control, is tests/netns_run.rs.)

mod common;

use common::remote::{field, log_fields, Helper, RemoteRun, Side};
use common::{config, granhop, out_dir, text};
use std::time::Duration;

/// A free TCP port on the loopback interface (bound, read, released).
fn free_port() -> u16 {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    listener.local_addr().expect("address").port()
}

/// `hops.csv` of `granhop report` on a recording (or of `granhop run`).
fn hops_of(dir: &std::path::Path) -> String {
    std::fs::read_to_string(dir.join("hops.csv")).expect("hops.csv")
}

#[test]
fn five_hops_over_zenoh_equal_the_local_run_and_malformed_commands_are_refused() {
    let dir = out_dir("remote-run");
    let cfg = config("five_hops_rft.toml");
    let local_dir = dir.join("local");
    let local = granhop(&[
        "run",
        cfg.to_str().expect("utf-8"),
        "--out",
        local_dir.to_str().expect("utf-8"),
    ]);
    assert!(local.status.success(), "{}", text(&local));

    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let sim_side = Side {
        prefix: vec![],
        zenoh: vec!["--zenoh-listen".into(), endpoint.clone()],
    };
    let remote_side = Side {
        prefix: vec![],
        zenoh: vec!["--zenoh-connect".into(), endpoint.clone()],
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
            "tests/support/rogue_peer.py",
            &args(&["--send", "malformed", "--each", "5"]),
            &remote_dir.join("rogue.log"),
        );
        rogue.wait_for_line("ready");
        helpers.extend([viewer, rogue]);
    });
    let (sim, clean, remote_dir) = run.finish(Duration::from_secs(120));
    assert!(clean, "a process did not stop on SIGTERM");
    let sim = sim.expect("the sim ended");
    let rogue = helpers.pop().expect("rogue").rest(Duration::from_secs(30));
    let viewer = helpers.pop().expect("viewer").rest(Duration::from_secs(30));
    let logs = |name: &str| {
        std::fs::read_to_string(remote_dir.join(format!("{name}.log"))).unwrap_or_default()
    };
    assert!(
        sim.success(),
        "sim: {sim}\n{}\nbridge:\n{}",
        logs("sim"),
        logs("bridge")
    );

    // The hops are the local run's, to the last digit.
    let report = granhop(&[
        "report",
        remote_dir.join("run.mcap").to_str().expect("utf-8"),
    ]);
    assert!(report.status.success(), "{}", text(&report));
    assert_eq!(hops_of(&remote_dir), hops_of(&local_dir));

    // Every malformed message was refused: the bridge refused the bytes that
    // are not commands, the sim's gate the commands with NaN forces.
    let sent: serde_json::Value =
        serde_json::from_str(rogue.last().expect("rogue's report")).expect("JSON");
    assert_eq!(sent["connected"], true, "{rogue:?}");
    let bridge_lines = logs("bridge");
    let command_line = bridge_lines
        .lines()
        .find(|l| l.contains("topic=command") && l.contains("forwarded"))
        .expect("the bridge's command line");
    let refused_bytes: u64 = ["rejected_wrong_version", "rejected_wrong_type", "rejected_wrong_length"]
        .iter()
        .map(|k| {
            command_line
                .split_whitespace()
                .find_map(|w| w.strip_prefix(&format!("{k}=")))
                .and_then(|v| v.parse::<u64>().ok())
                .unwrap_or_else(|| panic!("{k} in {command_line}"))
        })
        .sum();
    let malformed = ["random", "wrong_version", "wrong_length"]
        .iter()
        .map(|k| sent[k].as_u64().expect("count"))
        .sum::<u64>();
    assert_eq!(refused_bytes, malformed, "{command_line}");
    let sim_counts = log_fields(&remote_dir.join("sim.log"), "run over");
    let gate_refused: u64 = ["rejected_non_finite", "rejected_stale", "rejected_future", "rejected_out_of_range"]
        .iter()
        .map(|k| field(&sim_counts, k))
        .sum();
    assert_eq!(gate_refused, sent["nan"].as_u64().expect("nan count"), "{sim_counts:?}");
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
