//! Two machines on one host: network namespaces joined by a veth pair
//! (`scripts/netns.sh up`, which `.ci/run` does; the test reads
//! `GRANHOP_NETNS=<ns-a>,<ns-b>,<address of a>,<veth in a>`). The sim, recorder
//! and bridge run in the first, planner and controller in the second, over
//! Zenoh with TLS, user/password authentication and access control
//! (`scripts/remote_credentials.sh`). Checked, one after the other (they share
//! the namespaces and the port):
//! - five hops equal the local run's, while a peer authenticated as a mere
//!   viewer publishes valid-looking commands (access control drops them), a
//!   peer without credentials cannot connect, and a buggy authorised peer's
//!   malformed commands are refused and counted;
//! - with netem delay and loss on the link the hops are still the same (a
//!   test of its own, run where the kernel has netem);
//! - with the link down for a second within generous deadlines the run waits
//!   and resumes, with the same hops;
//! - with the link cut mid-run the sim applies its fallback and fails the run
//!   as `controller silent`, the controller (lockstep: no time passes in its
//!   world) says it is waiting for state, nothing hangs.

mod common;

use common::remote::{
    assert_malformed_refused, field, local_hops, log_fields, reported_hops, wait_for_log, Helper,
    RemoteRun, Side,
};
use common::{config, out_dir, root};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

struct Namespaces {
    a: String,
    b: String,
    address: String,
    veth: String,
}

fn namespaces() -> Option<Namespaces> {
    let spec = std::env::var("GRANHOP_NETNS").ok()?;
    let parts: Vec<&str> = spec.split(',').collect();
    let [a, b, address, veth] = parts[..] else {
        panic!("GRANHOP_NETNS={spec}: expected <ns-a>,<ns-b>,<address of a>,<veth in a>");
    };
    Some(Namespaces {
        a: a.into(),
        b: b.into(),
        address: address.into(),
        veth: veth.into(),
    })
}

fn in_ns(ns: &str) -> Vec<String> {
    ["ip", "netns", "exec", ns].map(String::from).to_vec()
}

/// `ip <args>`, which must succeed.
fn ip(args: &[&str]) {
    let status = Command::new("ip").args(args).status().expect("iproute2");
    assert!(status.success(), "ip {args:?}");
}

/// `tc <args>` in namespace `ns`.
fn tc(ns: &str, args: &[&str]) -> bool {
    Command::new("ip")
        .args(["netns", "exec", ns, "tc"])
        .args(args)
        .status()
        .expect("tc (iproute2)")
        .success()
}

fn credentials(dir: &Path, address: &str) -> PathBuf {
    let creds = dir.join("credentials");
    let status = Command::new(root().join("scripts/remote_credentials.sh"))
        .arg(&creds)
        .arg(address)
        .status()
        .expect("scripts/remote_credentials.sh (openssl)");
    assert!(status.success(), "making credentials");
    creds
}

fn sides(ns: &Namespaces, creds: &Path) -> (Side, Side) {
    let side = |name: &str| Side {
        prefix: in_ns(name),
        credentials: Some(creds.to_owned()),
        ..Side::default()
    };
    (side(&ns.a), side(&ns.b))
}

fn secure_run_with_intruders(ns: &Namespaces, dir: &Path, local: &str) {
    let creds = credentials(dir, &ns.address);
    let (sim_side, remote_side) = sides(ns, &creds);
    let run_dir = dir.join("secure");
    let endpoint = format!("tls/{}:7447", ns.address);
    let mut intruders = Vec::new();
    let cfg = config("five_hops_rft.toml");
    let run = RemoteRun::start(&run_dir, &cfg, &[], &sim_side, &remote_side, |run_id| {
        let rogue = |name: &str, identity: Option<&str>, send: &str| {
            let mut args: Vec<String> = [
                "--run-id",
                run_id,
                "--connect",
                &endpoint,
                "--send",
                send,
                "--each",
                "5",
            ]
            .map(String::from)
            .to_vec();
            if let Some(who) = identity {
                args.extend([
                    "--config".into(),
                    creds.join(format!("{who}.json5")).display().to_string(),
                ]);
            }
            let log = run_dir.join(format!("{name}.log"));
            let mut h = Helper::python(
                &in_ns(&ns.b),
                "cli/tests/support/rogue_peer.py",
                &args,
                &log,
            );
            h.wait_for_line("ready");
            h
        };
        intruders.push(rogue("viewer", Some("viewer"), "valid"));
        intruders.push(rogue("stranger", None, "valid"));
        intruders.push(rogue("buggy", Some("controller"), "malformed"));
    });
    let (sim, clean, run_dir) = run.finish(Duration::from_secs(120));
    assert!(clean, "a process did not stop on SIGTERM");
    let reports: Vec<serde_json::Value> = intruders
        .into_iter()
        .map(|h| {
            let lines = h.rest(Duration::from_secs(30));
            serde_json::from_str(lines.last().expect("a report")).expect("JSON")
        })
        .collect();
    let sim_log = run_dir.join("sim.log");
    assert!(
        sim.expect("the sim ended").success(),
        "{}",
        std::fs::read_to_string(&sim_log).unwrap_or_default()
    );
    assert_eq!(
        reported_hops(&run_dir),
        local,
        "hops differ from the local run"
    );

    let [viewer, stranger, buggy] = &reports[..] else {
        panic!("{reports:?}")
    };
    // The viewer got in and saw the command subscriber, but may not publish.
    assert_eq!(
        (&viewer["connected"], &viewer["matched"]),
        (&true.into(), &true.into()),
        "{viewer}"
    );
    assert_eq!(viewer["valid"], 5);
    // No credentials, no session.
    assert_eq!(stranger["connected"], false, "{stranger}");
    // The authorised but buggy peer's malformed commands: refused by reason.
    assert_malformed_refused(&run_dir, buggy);
    let count = |k: &str| buggy[k].as_u64().expect("count");
    let bridge_log = run_dir.join("bridge.log");
    // Nothing else reached the sim: one command per tick, the controller's
    // answers to states the sim sent again, and the NaN ones. A command
    // lost on the way (the sim then sends its state again, and the
    // controller answers the copy) is one fewer: at most one per state sent
    // again, so at least a command per tick and the NaN ones came.
    let sim_counts = log_fields(&sim_log, &["run over"]);
    let controller = log_fields(&run_dir.join("controller.log"), &["tick latency"]);
    let forwarded = field(
        &log_fields(&bridge_log, &["forwarded", "topic=command"]),
        "messages",
    );
    let (ticks, nan) = (field(&sim_counts, "ticks"), count("nan"));
    let most = ticks + field(&controller, "repeated_states") + nan;
    assert!(
        (ticks + nan..=most).contains(&forwarded),
        "{forwarded} commands forwarded: {ticks} ticks, {nan} NaN, at most {most}"
    );
}

fn run_through_a_bad_link(ns: &Namespaces, dir: &Path, local: &str) {
    let netem = [
        "qdisc", "add", "dev", &ns.veth, "root", "netem", "delay", "1ms", "loss", "0.5%",
    ];
    assert!(
        tc(&ns.a, &netem),
        "this kernel has no netem qdisc (`tc qdisc add … netem` fails): run this test where it works"
    );
    same_hops_despite(
        ns,
        dir,
        "netem",
        &["timing.tick_deadline_s=2"],
        local,
        |_| {},
    );
    tc(&ns.a, &["qdisc", "del", "dev", &ns.veth, "root"]);
}

/// A five-hop run across the namespaces with `overrides`, `during` applied
/// while it runs: every process stops on SIGTERM, the sim ends the run
/// cleanly, and the hops are the local run's.
fn same_hops_despite(
    ns: &Namespaces,
    dir: &Path,
    name: &str,
    overrides: &[&str],
    local: &str,
    during: impl FnOnce(&RemoteRun),
) {
    let (sim_side, remote_side) = sides(ns, &dir.join("credentials"));
    let cfg = config("five_hops_rft.toml");
    let run = RemoteRun::start(
        &dir.join(name),
        &cfg,
        overrides,
        &sim_side,
        &remote_side,
        |_| {},
    );
    during(&run);
    let (sim, clean, run_dir) = run.finish(Duration::from_secs(300));
    assert!(clean, "{name}: a process did not stop on SIGTERM");
    assert!(sim.expect("the sim ended").success());
    assert_eq!(
        reported_hops(&run_dir),
        local,
        "{name}: hops differ from the local run"
    );
}

/// Waits until the sim of `run` has simulated half a second, then runs `fault`.
fn once_hopping(run: &RemoteRun, fault: impl FnOnce()) {
    wait_for_log(&run.dir.join("sim.log"), "progress sim_time_s=0.5");
    fault();
}

/// A one-second outage within generous deadlines: the lockstep run waits and
/// resumes, and its hops are still the local run's.
fn run_through_a_short_outage(ns: &Namespaces, dir: &Path, local: &str) {
    let overrides = [
        "timing.tick_deadline_s=10",
        "controller.stale_state_timeout_s=20",
    ];
    same_hops_despite(ns, dir, "outage", &overrides, local, |run| {
        once_hopping(run, || {
            ip(&["-n", &ns.a, "link", "set", &ns.veth, "down"]);
            std::thread::sleep(Duration::from_secs(1));
            ip(&["-n", &ns.a, "link", "set", &ns.veth, "up"]);
        });
    });
}

fn run_with_the_link_cut(ns: &Namespaces, dir: &Path) {
    let creds = dir.join("credentials");
    let (sim_side, remote_side) = sides(ns, &creds);
    let cfg = config("five_hops_rft.toml");
    let run_dir = dir.join("cut");
    let mut run = RemoteRun::start(&run_dir, &cfg, &[], &sim_side, &remote_side, |_| {});
    // Cut the link once the hops are under way.
    once_hopping(&run, || ip(&["-n", &ns.a, "link", "set", &ns.veth, "down"]));
    let sim = common::remote::wait_at_most(&mut run.process("sim").child, Duration::from_secs(60));
    ip(&["-n", &ns.a, "link", "set", &ns.veth, "up"]);
    let (_, clean, run_dir) = run.finish(Duration::from_secs(1));
    assert!(clean, "a process hung after the link was cut");
    assert!(sim.is_some(), "the sim hung after the link was cut");
    let sim_text = std::fs::read_to_string(run_dir.join("sim.log")).unwrap_or_default();
    assert!(
        sim_text.contains("reason=\"controller silent\""),
        "{sim_text}"
    );
    let controller = std::fs::read_to_string(run_dir.join("controller.log")).unwrap_or_default();
    assert!(controller.contains("lockstep: waiting"), "{controller}");
    // The recording is readable and says the run failed.
    let mcap = run_dir.join("run.mcap").display().to_string();
    let report = common::granhop(&["report", &mcap]);
    assert!(!report.status.success());
    assert!(
        common::text(&report).contains("controller silent"),
        "{}",
        common::text(&report)
    );
}

/// The namespaces (from `GRANHOP_NETNS`), a fresh output folder named `name`,
/// and the hops of the same five-hop run on this machine alone.
fn prepare(name: &str) -> (Namespaces, PathBuf, String) {
    let ns = namespaces().expect(
        "no GRANHOP_NETNS (as root: export GRANHOP_NETNS=$(scripts/netns.sh up), or run scripts/test)",
    );
    let dir = out_dir(name);
    let local = local_hops(&dir.join("local"), &config("five_hops_rft.toml"), &[]);
    (ns, dir, local)
}

#[test]
#[ignore = "needs root and two network namespaces: scripts/test makes them as root and runs it"]
fn five_hops_across_namespaces_over_tls_survive_intruders_and_link_faults() {
    let (ns, dir, local) = prepare("netns-run");
    secure_run_with_intruders(&ns, &dir, &local);
    run_through_a_short_outage(&ns, &dir, &local);
    run_with_the_link_cut(&ns, &dir);
}

/// The netem phase: delay and loss on the link, and the hops are still the
/// local run's. Kernels without the netem qdisc cannot run it; scripts/test
/// runs it (one test at a time: both use the same namespaces) where
/// `tc qdisc add … netem` works and says so where it does not.
#[test]
#[ignore = "needs root, two network namespaces and the kernel's netem qdisc: scripts/test runs it where tc can add netem"]
fn five_hops_across_namespaces_survive_a_delayed_lossy_link() {
    let (ns, dir, local) = prepare("netns-netem");
    run_through_a_bad_link(&ns, &dir, &local);
}
