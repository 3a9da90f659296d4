//! Recordings and runs a hostile but fair user makes: a forged plan in a
//! recording, a changed byte in its recorded config, a truncated file, a
//! failed run into a folder that holds an earlier run's results, and a sim
//! whose run failed. Each is reported as what it is, never as a success.

mod common;

use common::{config, granhop, out_dir, run_config, text};
use granhop_bus::{Plan, Topic};
use granhop_recorder::{read_run, RunInfo, RunRecord, RunWriter};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A five-hop run on the RFT ground, recorded into `dir`.
fn recorded_run(dir: &Path) -> PathBuf {
    let run = run_config(&config("five_hops_rft.toml"), dir, &[]);
    assert!(run.status.success(), "{}", text(&run));
    dir.join("run.mcap")
}

/// The hop table `granhop report` prints for `mcap` (its lines on stdout that
/// start with a number) and everything it said.
fn report(mcap: &Path) -> (Vec<String>, String) {
    let out = granhop(&["report", mcap.to_str().expect("utf-8")]);
    assert!(out.status.success(), "{}", text(&out));
    let said = text(&out);
    // The table is on stdout; the log (a refused plan's warning) on stderr.
    let table = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
        .map(str::to_owned)
        .collect();
    (table, said)
}

/// A plan that claims to be solved but would lift the body 1e120 m: what a
/// foreign publisher could put on the plan topic.
fn forged(plan: &Plan) -> Plan {
    let mut forged = *plan;
    forged.seq += 1000;
    forged.u_coefficients = [1e120; 5];
    forged.terminal_body_height_m = 1.7e124;
    forged
}

/// Writes `record`'s messages into a finished MCAP file at `copy`, with
/// `plans` in place of its plans.
fn copy_with_plans(record: &RunRecord, plans: &[Plan], copy: &Path) {
    let info = RunInfo {
        run_id: &record.metadata["run_id"],
        seed: record.metadata["seed"].parse().expect("seed"),
        config_toml: &record.metadata["config"],
    };
    let mut writer = RunWriter::create(copy, &info, Duration::from_secs(1)).expect("writer");
    for request in &record.plan_requests {
        writer.write(Topic::PlanRequest, request).expect("write");
    }
    for plan in plans {
        writer.write(Topic::Plan, plan).expect("write");
    }
    for (state, command) in record.states.iter().zip(&record.commands) {
        writer.write(Topic::State, state).expect("write");
        writer.write(Topic::Command, command).expect("write");
    }
    for state in record.states.iter().skip(record.commands.len()) {
        writer.write(Topic::State, state).expect("write");
    }
    writer.finish().expect("finish");
}

#[test]
fn a_forged_plan_in_a_recording_is_refused_and_the_report_is_unchanged() {
    let dir = out_dir("forged-plan");
    let mcap = recorded_run(&dir.join("run"));
    let record = read_run(&mcap).expect("recording");
    let (table, _) = report(&mcap);
    assert!(!table.is_empty(), "a hop table");

    // The same messages, with a forged plan after the real ones.
    let copy_dir = dir.join("forged");
    std::fs::create_dir_all(&copy_dir).expect("folder");
    let copy = copy_dir.join("run.mcap");
    let mut plans = record.plans.clone();
    plans.push(forged(record.plans.last().expect("a plan")));
    copy_with_plans(&record, &plans, &copy);

    let (forged_table, said) = report(&copy);
    assert_eq!(forged_table, table, "{said}");
    assert!(said.contains("1 recorded plan(s) refused"), "{said}");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(copy_dir.join("summary.json")).expect("summary"),
    )
    .expect("json");
    assert_eq!(summary["refused_plans"], 1, "{summary}");
}

#[test]
fn a_changed_byte_in_the_recorded_config_is_damage_not_divergence() {
    let dir = out_dir("changed-config");
    let mcap = recorded_run(&dir.join("run"));
    let mut bytes = std::fs::read(&mcap).expect("read");
    // The metadata record holds the config as plain text.
    let needle = b"impact_velocity_mps = -0.2";
    let at = bytes
        .windows(needle.len())
        .position(|w| w == needle)
        .expect("the config in the file");
    bytes[at + needle.len() - 1] = b'3';
    let changed = dir.join("changed.mcap");
    std::fs::write(&changed, bytes).expect("write");
    let out = granhop(&["replay", "--reexecute", changed.to_str().expect("utf-8")]);
    let said = text(&out);
    assert!(!out.status.success(), "{said}");
    assert!(said.contains("damaged"), "{said}");
    assert!(!said.contains("diverges"), "{said}");
}

#[test]
fn a_truncated_recording_is_reexecuted_as_far_as_it_goes_and_said_to_be() {
    let dir = out_dir("truncated");
    let mcap = recorded_run(&dir.join("run"));
    let bytes = std::fs::read(&mcap).expect("read");
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 5]).expect("write");
    let record = read_run(&cut).expect("a cut file reads");
    assert!(!record.complete && !record.states.is_empty());
    let out = granhop(&["replay", "--reexecute", cut.to_str().expect("utf-8")]);
    let said = text(&out);
    assert!(said.contains("truncated"), "{said}");
    assert!(
        said.contains("bitwise equal up to the truncation"),
        "{said}"
    );
}

#[test]
fn a_truncated_recording_whose_replan_answer_is_past_the_cut_is_compared_up_to_the_request() {
    let dir = out_dir("answer-past-cut");
    let record = read_run(&recorded_run(&dir.join("run"))).expect("recording");
    assert!(record.plans.len() > 1, "re-plans in a five-hop run");
    // Only the first plan before the cut: the recorder drains each topic as it
    // comes, so a re-plan's answer can land in a chunk after the states that
    // follow its request. One byte less than the finished file: every chunk
    // is there, the footer is not.
    let finished = dir.join("first_plan_only.mcap");
    copy_with_plans(&record, &record.plans[..1], &finished);
    let bytes = std::fs::read(&finished).expect("read");
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() - 1]).expect("write");
    let request = record.plans[1].request_seq;

    let out = granhop(&["replay", "--reexecute", cut.to_str().expect("utf-8")]);
    let said = text(&out);
    assert!(out.status.success(), "{said}");
    assert!(
        said.contains("bitwise equal up to the truncation"),
        "{said}"
    );
    assert!(
        said.contains(&format!("(request {request}) was answered past the cut")),
        "{said}"
    );
    // The complete file without those answers is what a controller without
    // its re-plans did: re-executed to the end, it parts from the recording.
    let out = granhop(&["replay", "--reexecute", finished.to_str().expect("utf-8")]);
    let said = text(&out);
    assert!(said.contains("diverges at tick"), "{said}");
}

#[test]
fn a_failed_run_leaves_no_earlier_results_in_its_folder() {
    let dir = out_dir("stale-results");
    let run = dir.join("run");
    recorded_run(&run);
    for file in ["summary.json", "hops.csv", "com.png"] {
        assert!(run.join(file).exists(), "{file} after the first run");
    }
    let first: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).expect("summary"))
            .expect("json");
    // An impact faster than the motor can stop: the controller refuses to run.
    let failed = run_config(
        &config("five_hops_rft.toml"),
        &run,
        &["hop.impact_velocity_mps=-20"],
    );
    assert!(!failed.status.success(), "{}", text(&failed));
    assert!(
        !run.join("com.png").exists(),
        "the first run's plot is left"
    );
    if let Ok(summary) = std::fs::read_to_string(run.join("summary.json")) {
        let second: serde_json::Value = serde_json::from_str(&summary).expect("json");
        assert_ne!(second["run_id"], first["run_id"], "the first run's summary");
        assert_ne!(second["ending"], "Completed", "{second}");
    }
}

#[test]
fn a_sim_whose_run_failed_exits_with_the_run_failed_code() {
    // Alone, with nobody to connect: the run fails at start-up.
    let run_id = format!("lonely-sim-{}", std::process::id());
    let cfg = config("five_hops_rft.toml");
    let out = granhop(&[
        "sim",
        "--config",
        cfg.to_str().expect("utf-8"),
        "--run-id",
        &run_id,
        "--set",
        "timing.startup_timeout_s=0.5",
    ]);
    let said = text(&out);
    assert_eq!(out.status.code(), Some(3), "{said}");
    assert!(said.contains("controller silent"), "{said}");
}
