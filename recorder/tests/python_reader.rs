//! A recording is readable by the independent Python `mcap` reader
//! (`tests/python/read_mcap.py`), which needs `pip install mcap`.

mod common;

use std::process::Command;

const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python/read_mcap.py");

#[test]
fn python_mcap_reads_the_recording() {
    let probe = Command::new("python3").args(["-c", "import mcap"]).output();
    match probe {
        Ok(o) if o.status.success() => {}
        Ok(o) => panic!(
            "the Python mcap package is missing (pip install mcap): {}",
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => panic!("cannot run python3 ({e}); install Python 3 and pip install mcap"),
    }

    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("run.mcap");
    common::record_run(30, &out);

    let output = Command::new("python3")
        .arg(SCRIPT)
        .arg(&out)
        .output()
        .expect("runs python3");
    assert!(
        output.status.success(),
        "read_mcap.py failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON report");
    assert_eq!(report["topics"]["/state"], 31);
    assert_eq!(report["topics"]["/command"], 30);
    assert_eq!(report["topics"]["/plan_request"], 1);
    assert_eq!(report["topics"]["/plan"], 1);
    let schemas: Vec<&str> = report["schemas"]
        .as_array()
        .expect("schema list")
        .iter()
        .filter_map(serde_json::Value::as_str)
        .collect();
    for name in [
        "granhop.RobotState",
        "granhop.MotorCommand",
        "granhop.PlanRequest",
        "granhop.Plan",
    ] {
        assert!(schemas.contains(&name), "{name} missing from {schemas:?}");
    }
    let metadata = &report["metadata"]["granhop"];
    assert_eq!(metadata["seed"], "42");
    assert_eq!(metadata["run_id"], "test-run");
    assert_eq!(metadata["config"], common::CONFIG_TEXT);
}
