//! Helpers for the multi-process integration tests: run the real binaries, read
//! recordings back with the independent Python `mcap` reader.

#![allow(dead_code)]

pub mod remote;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A config in `configs/`.
pub fn config(name: &str) -> PathBuf {
    root().join("configs").join(name)
}

/// A fresh output folder for one test.
pub fn out_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("granhop-it-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create test output folder");
    dir
}

/// A free TCP port on the loopback interface.
pub fn free_port() -> u16 {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    listener.local_addr().expect("address").port()
}

/// `granhop <args>` to completion, with plain (uncoloured) logs so that
/// tests can read their fields.
pub fn granhop(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_granhop"))
        .args(args)
        .env("NO_COLOR", "1")
        .output()
        .expect("run granhop")
}

/// `granhop run <config> --out <out> [--set …]` to completion.
pub fn run_config(config: &Path, out: &Path, overrides: &[&str]) -> Output {
    let mut args = vec![
        "run".to_owned(),
        config.display().to_string(),
        "--out".to_owned(),
        out.display().to_string(),
    ];
    for o in overrides {
        args.extend(["--set".to_owned(), (*o).to_owned()]);
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    granhop(&refs)
}

/// The recording as the Python `mcap` package reads it (see recorder/tests/python/read_mcap.py).
pub fn python_read(mcap: &Path) -> serde_json::Value {
    python_check("read_mcap.py", mcap, "pip install mcap").0
}

/// The JSON that `recorder/tests/python/<script>` prints about the recording `mcap`,
/// and all it said; `install` is what to install when the script fails.
pub fn python_check(script: &str, mcap: &Path, install: &str) -> (serde_json::Value, String) {
    let out = Command::new("python3")
        .arg(root().join("recorder/tests/python").join(script))
        .arg(mcap)
        .output()
        .expect("python3 must be installed");
    let said = text(&out);
    assert!(out.status.success(), "{script} failed ({install}): {said}");
    let json = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{script} prints JSON ({e}): {said}"));
    (json, said)
}

/// Text of both output streams.
pub fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}
