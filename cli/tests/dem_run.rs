//! The monopod on a DEM bed through the real processes and bus, in lockstep
//! (`configs/hop_dem_small.toml`): two runs of one config give byte-identical
//! MCAP message payloads, and so does a run with one DEM thread instead of
//! two; the recording reads back with the independent Python reader; the same
//! config with only the ground switched runs on the RFT spring.

mod common;

use common::{config, granhop, out_dir, python_read, text};
use std::path::Path;
use std::process::Command;

/// `granhop run` of the small DEM hop into `out` with `threads` DEM threads.
fn run(out: &Path, cache: &Path, threads: &str, extra: &[&str]) {
    let cfg = config("hop_dem_small.toml");
    let output = Command::new(env!("CARGO_BIN_EXE_granhop"))
        .args(["run", cfg.to_str().expect("utf-8"), "--out"])
        .arg(out)
        .arg("--bed-cache")
        .arg(cache)
        .args(extra.iter().flat_map(|o| ["--set", o]))
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .expect("run granhop");
    assert!(output.status.success(), "{}", text(&output));
}

/// Every message of the recording as (topic kind, payload), topic by topic
/// in file order (the recorder interleaves topics as they arrive; the run id
/// in the topic names differs from run to run).
fn payloads(mcap: &Path) -> Vec<(String, Vec<u8>)> {
    let bytes = std::fs::read(mcap).expect("recording");
    let mut all: Vec<(String, Vec<u8>)> = mcap::MessageStream::new(&bytes)
        .expect("mcap")
        .map(|m| {
            let m = m.expect("message");
            let kind = m.channel.topic.rsplit('/').next().unwrap_or("").to_owned();
            (kind, m.data.into_owned())
        })
        .collect();
    // Stable: the order within a topic is kept.
    all.sort_by(|a, b| a.0.cmp(&b.0));
    all
}

#[test]
fn lockstep_dem_runs_are_byte_identical_for_any_thread_count() {
    let dir = out_dir("dem-run");
    let cache = dir.join("beds");
    for (name, threads) in [("a", "2"), ("b", "2"), ("one_thread", "1")] {
        run(&dir.join(name), &cache, threads, &[]);
    }
    let a = payloads(&dir.join("a/run.mcap"));
    let states = a.iter().filter(|(k, _)| k == "state").count();
    assert!(states > 400, "a whole hop of states: {states}");
    for other in ["b", "one_thread"] {
        let b = payloads(&dir.join(other).join("run.mcap"));
        assert_eq!(a.len(), b.len(), "{other}: message count");
        if let Some(i) = (0..a.len()).find(|&i| a[i] != b[i]) {
            panic!(
                "{other}: message {i} ({}) differs:\n{}\n{}",
                a[i].0,
                String::from_utf8_lossy(&a[i].1),
                String::from_utf8_lossy(&b[i].1)
            );
        }
    }
    let py = python_read(&dir.join("a/run.mcap"));
    let topics = py["topics"].as_object().expect("topics");
    let py_states: u64 = topics
        .iter()
        .filter(|(t, _)| t.ends_with("/state"))
        .map(|(_, n)| n.as_u64().expect("count"))
        .sum();
    assert_eq!(py_states as usize, states);
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("a/summary.json")).expect("summary"),
    )
    .expect("json");
    assert_eq!(summary["status"], "finished", "{summary}");
    assert_eq!(summary["hops"].as_array().map(Vec::len), Some(1));

    // The first stance against the RFT spring under the same motor forces.
    let compared = granhop(&["stance-compare", dir.join("a").to_str().expect("utf-8")]);
    assert!(compared.status.success(), "{}", text(&compared));
    let cmp: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("a/stance_compare.json")).expect("json"),
    )
    .expect("json");
    // k_g = 0.25 N/cm³ × 4 cm² × 100 = 100 N/m.
    let planned = cmp["planner_stiffness_n_per_m"].as_f64().expect("k_g");
    assert!((planned - 100.0).abs() < 1e-9, "{cmp}");
    let dem = cmp["dem_yielding_stiffness_n_per_m"].as_f64().expect("fit");
    assert!(dem > 0.0 && dem.is_finite(), "{cmp}");
    assert_eq!(cmp["stance_ticks"], 300, "{cmp}");
    assert!(dir.join("a/stance_compare.png").exists());
}

#[test]
fn the_same_config_with_only_the_ground_switched_runs_on_rft() {
    let dir = out_dir("dem-config-on-rft");
    let cfg = config("hop_dem_small.toml");
    let out = dir.join("rft");
    let output = granhop(&[
        "run",
        cfg.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
        "--set",
        "ground.world=rft",
    ]);
    assert!(output.status.success(), "{}", text(&output));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(summary["status"], "finished", "{summary}");
    // The exact spring world tracks its own plan (the DEM bed does not).
    let eta = summary["hops"][0]["height_error_pct"].as_f64().expect("η");
    assert!(eta.abs() < 0.1, "η on the RFT ground: {eta} %");
}
