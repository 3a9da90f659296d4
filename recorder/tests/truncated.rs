//! Recordings whose recorder stopped without finishing still read back up to
//! their last flushed chunk.

mod common;

use common::{record_run, state};
use granhop_bus::{run_status, Topic};
use granhop_recorder::{read_run, ReadError, RunInfo, RunWriter};
use std::path::Path;
use std::time::Duration;

fn info() -> RunInfo<'static> {
    RunInfo {
        run_id: "crash",
        seed: 7,
        config_toml: "[run]\nseed = 7\n",
    }
}

/// Drops the writer the way SIGKILL does: no destructor, so nothing buffered
/// in memory (the open chunk, the `BufWriter`) reaches the file.
fn kill(writer: RunWriter) {
    std::mem::forget(writer);
}

fn file_len(path: &Path) -> u64 {
    std::fs::metadata(path).expect("file").len()
}

#[test]
fn file_missing_its_last_100_bytes_reads_every_message() {
    let dir = tempfile::tempdir().expect("temp dir");
    let full = dir.path().join("full.mcap");
    let (_, published) = record_run(100, &full);
    let bytes = std::fs::read(&full).expect("file");
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() - 100]).expect("write");

    let record = read_run(&cut).expect("reads the truncated file");
    assert!(!record.complete);
    assert_eq!(record.states, published.states);
    assert_eq!(record.commands, published.commands);
    assert_eq!(record.plan_requests, published.plan_requests);
    assert_eq!(record.plans, published.plans);
    assert_eq!(record.metadata["run_id"], "test-run");
}

#[test]
fn killed_writer_keeps_the_flushed_chunks_and_writes_no_part_of_the_open_one() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("killed.mcap");
    let mut writer = RunWriter::create(&path, &info(), Duration::from_secs(3600)).expect("create");
    let flushed: Vec<_> = (0..10).map(|seq| state(seq, run_status::RUNNING)).collect();
    for s in &flushed {
        writer.write(Topic::State, s).expect("write");
    }
    writer.flush().expect("flush");
    let flushed_len = file_len(&path);
    // Less than a whole chunk, so the writer does not end the chunk by itself:
    // the open chunk is built in memory and written whole, so a kill leaves
    // none of it (no chunk header with placeholder lengths for other readers
    // to stop at).
    for seq in 10..2000 {
        writer
            .write(Topic::State, &state(seq, run_status::RUNNING))
            .expect("write");
    }
    kill(writer);
    assert_eq!(
        file_len(&path),
        flushed_len,
        "part of the open chunk was written"
    );

    let record = read_run(&path).expect("reads the killed file");
    assert!(!record.complete);
    assert_eq!(record.states, flushed);
    assert!(record.commands.is_empty());
    assert_eq!(record.metadata["seed"], "7");
    assert_eq!(record.metadata["config"], "[run]\nseed = 7\n");
}

#[test]
fn writer_flushes_on_its_interval() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("interval.mcap");
    let mut writer = RunWriter::create(&path, &info(), Duration::from_millis(30)).expect("create");
    let states: Vec<_> = (0..3).map(|seq| state(seq, run_status::RUNNING)).collect();
    for s in &states {
        writer.write(Topic::State, s).expect("write");
    }
    std::thread::sleep(Duration::from_millis(40));
    writer.flush_if_due().expect("flush");
    kill(writer);

    let record = read_run(&path).expect("reads");
    assert!(!record.complete);
    assert_eq!(record.states, states);
}

#[test]
fn writer_killed_at_once_leaves_metadata_and_no_messages() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("empty.mcap");
    kill(RunWriter::create(&path, &info(), Duration::from_secs(1)).expect("create"));
    let record = read_run(&path).expect("reads");
    assert!(!record.complete);
    assert!(record.states.is_empty());
    assert_eq!(record.metadata["run_id"], "crash");
}

#[test]
fn not_an_mcap_file_is_an_error_naming_it() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("notes.txt");
    std::fs::write(&path, "hello").expect("write");
    let err = read_run(&path).expect_err("refused");
    assert!(matches!(err, ReadError::NotMcap { .. }));
    assert!(err.to_string().contains("notes.txt"), "{err}");
    let missing = dir.path().join("missing.mcap");
    let err = read_run(&missing).expect_err("refused");
    assert!(err.to_string().contains("missing.mcap"), "{err}");
}
