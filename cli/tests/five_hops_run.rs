//! `granhop run` starts the real processes, the monopod hops five times on RFT
//! ground with FF+FB, and the recording holds every message of every tick.

mod common;

use common::{config, granhop, out_dir, python_read, run_config, text};

#[test]
fn five_hops_as_four_processes_are_recorded_losslessly() {
    let out = out_dir("five-hops");
    let cfg = config("five_hops_rft.toml");
    let run = granhop(&[
        "run",
        cfg.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(run.status.success(), "granhop run failed:\n{}", text(&run));

    // Per-hop errors: a plan from every touchdown keeps each hop on it to
    // within 0.05 % (the RFT world is the planner's model).
    let mut hops = csv::Reader::from_path(out.join("hops.csv")).expect("hops.csv");
    let header = hops.headers().expect("header").clone();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("hops.csv has no column {name}: {header:?}"))
    };
    let (hop, eta, v_err) = (
        column("hop"),
        column("height_error_pct"),
        column("velocity_error_pct"),
    );
    let rows: Vec<csv::StringRecord> = hops.records().map(|r| r.expect("row")).collect();
    assert_eq!(rows.len(), 5, "five hops");
    for row in &rows {
        let eta: f64 = row[eta].parse().expect("height error");
        let v_err: f64 = row[v_err].parse().expect("velocity error");
        assert!(
            eta.abs() < 0.05 && v_err.abs() < 0.05,
            "hop {}: eta {eta} %, velocity {v_err} %",
            &row[hop]
        );
    }

    // The independent reader sees every topic, its schema, and one state and one
    // command per tick.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    let ticks = summary["ticks"].as_u64().expect("ticks");
    let py = python_read(&out.join("run.mcap"));
    // The states are numbered 0..ticks by the sim: none is missing.
    assert_eq!(py["last"]["/state"]["seq"].as_u64(), Some(ticks - 1));
    assert_eq!(py["topics"]["/state"].as_u64(), Some(ticks));
    assert_eq!(py["topics"]["/command"].as_u64(), Some(ticks));
    // One plan per hop: the first, then one from each later touchdown, none missed.
    assert_eq!(py["topics"]["/plan"].as_u64(), Some(5));
    assert_eq!(py["topics"]["/plan_request"].as_u64(), Some(5));
    assert_eq!(py["last"]["/command"]["missed_plans"], 0);
    assert_eq!(py["last"]["/command"]["plan_seq"], 4);
    for schema in [
        "granhop.RobotState",
        "granhop.MotorCommand",
        "granhop.Plan",
        "granhop.PlanRequest",
    ] {
        assert!(
            py["schemas"]
                .as_array()
                .expect("schemas")
                .iter()
                .any(|s| s == schema),
            "{schema} missing"
        );
    }
    assert!(py["metadata"]["granhop"]["config"]
        .as_str()
        .expect("config")
        .contains("[controller]"));
    assert_eq!(py["last"]["/command"]["run_complete"], 1);
    assert!(out.join("com.png").metadata().expect("com.png").len() > 1000);
}

#[test]
fn lockstep_runs_are_reproducible_message_for_message() {
    let read = |name: &str| {
        let out = out_dir(name);
        let cfg = config("hop_rft.toml");
        let run = granhop(&[
            "run",
            cfg.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
        ]);
        assert!(run.status.success(), "{}", text(&run));
        granhop_recorder::reader::read_run(&out.join("run.mcap")).expect("readable")
    };
    let a = read("repro-a");
    let b = read("repro-b");
    assert_eq!(a.states.len(), b.states.len());
    for (x, y) in a.states.iter().zip(&b.states) {
        assert_eq!(
            x.body_height_m.to_bits(),
            y.body_height_m.to_bits(),
            "state {}",
            x.seq
        );
        assert_eq!(
            x.foot_velocity_mps.to_bits(),
            y.foot_velocity_mps.to_bits(),
            "state {}",
            x.seq
        );
    }
    assert_eq!(a.commands, b.commands);
}

#[test]
fn a_real_time_run_finishes_its_hops_and_reports_its_deadlines() {
    let out = out_dir("real-time");
    // The config fails a run after 20 ms without a command, which a busy
    // 2-core machine running other tests can take from the controller (seen
    // once: 51 missed ticks). This test is about the pacing and the figures
    // reported, not the scheduler's latency: allow a 1 s silence.
    let run = run_config(
        &config("realtime_rft.toml"),
        &out,
        &["timing.max_missed_ticks=1000"],
    );
    let said = text(&run);
    assert!(run.status.success(), "{said}");
    let hops = csv::Reader::from_path(out.join("hops.csv"))
        .expect("hops.csv")
        .records()
        .count();
    assert_eq!(hops, 5);
    // The sim's deadline figures and the controller's latency histogram.
    // (Field names, not `name=value`: the log may colour them.)
    for line in [
        "real-time ticks",
        "missed_commands",
        "tick_start_late",
        "p99.9=",
    ] {
        assert!(said.contains(line), "no `{line}` in:\n{said}");
    }
    // Sim time followed the wall clock: 2.2 s of hops took at least 2.2 s.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    let ticks = summary["ticks"].as_f64().expect("ticks");
    assert!(summary["wall_time_s"].as_f64().expect("wall time") >= ticks * 1e-3);
}

/// Logs written to a pipe carry no colour codes even without `NO_COLOR`, and
/// the run's last line says in words how it ended.
#[test]
fn a_piped_run_has_plain_logs_and_ends_with_how_it_ended() {
    let out = out_dir("plain-logs");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_granhop"))
        .args(["run", config("hop_rft.toml").to_str().expect("utf-8")])
        .args(["--out", out.to_str().expect("utf-8")])
        .env_remove("NO_COLOR")
        .output()
        .expect("run granhop");
    let said = text(&run);
    assert!(run.status.success(), "granhop run failed:\n{said}");
    assert!(
        !said.contains('\u{1b}'),
        "colour codes in piped output:\n{said}"
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    let last = stdout.lines().rev().find(|l| !l.trim().is_empty());
    assert!(
        last.is_some_and(|l| l.starts_with("run finished: 1 complete hop, max |η| ")),
        "last line {last:?} of:\n{stdout}"
    );
}
