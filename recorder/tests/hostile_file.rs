//! Crafted and damaged recordings: every length read from the file is bounded
//! before anything is allocated, and a changed byte anywhere in a complete
//! file is reported as damage, never read as data.

mod common;

use common::record_run;
use granhop_recorder::{read_run, ReadError};
use std::path::{Path, PathBuf};

/// MCAP record opcodes used here.
const OPCODE_METADATA: u8 = 0x0C;
const OPCODE_CHUNK: u8 = 0x06;

/// Offset of the first record with `opcode` in a complete recording: records
/// are `opcode (1) | length (8, LE) | body`, after the 8-byte magic.
fn first_record(bytes: &[u8], opcode: u8) -> usize {
    let mut at = 8;
    while at + 9 <= bytes.len() {
        if bytes[at] == opcode {
            return at;
        }
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().expect("8 bytes"));
        at += 9 + len as usize;
    }
    panic!("no record with opcode {opcode:#x}");
}

/// A recording of `ticks` ticks and its bytes.
fn recording(dir: &Path, ticks: u64) -> (PathBuf, Vec<u8>) {
    let path = dir.join("run.mcap");
    record_run(ticks, &path);
    let bytes = std::fs::read(&path).expect("read back");
    (path, bytes)
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write");
    path
}

#[test]
fn a_chunk_claiming_an_enormous_uncompressed_size_is_an_error_not_an_abort() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (_, bytes) = recording(dir.path(), 20);
    // Chunk body: message start time (8), end time (8), uncompressed size (8).
    let size_at = first_record(&bytes, OPCODE_CHUNK) + 9 + 16;
    for size in [1u64 << 62, u64::MAX, (1 << 28) + 1] {
        let mut crafted = bytes.clone();
        crafted[size_at..size_at + 8].copy_from_slice(&size.to_le_bytes());
        let path = write(dir.path(), "crafted.mcap", &crafted);
        let err = read_run(&path).expect_err("refused");
        assert!(matches!(err, ReadError::Mcap { .. }), "{size}: {err}");
        assert!(err.to_string().contains("crafted.mcap"), "{err}");
        // Without its end the file is read up to the crafted chunk, which
        // contributes nothing.
        let cut = write(dir.path(), "cut.mcap", &crafted[..crafted.len() - 8]);
        let record = read_run(&cut).expect("a truncated file reads");
        assert!(!record.complete);
        assert!(record.states.is_empty(), "{size}");
    }
}

#[test]
fn a_record_claiming_an_enormous_length_is_an_error_not_an_abort() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (_, bytes) = recording(dir.path(), 20);
    let at = first_record(&bytes, OPCODE_METADATA);
    for len in [1u64 << 62, u64::MAX] {
        let mut crafted = bytes.clone();
        crafted[at + 1..at + 9].copy_from_slice(&len.to_le_bytes());
        let path = write(dir.path(), "crafted.mcap", &crafted);
        let err = read_run(&path).expect_err("refused");
        assert!(
            matches!(err, ReadError::Mcap { .. } | ReadError::Malformed { .. }),
            "{len}: {err}"
        );
    }
}

#[test]
fn a_changed_byte_in_the_recorded_config_is_damage() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (_, bytes) = recording(dir.path(), 20);
    // The metadata record lies outside the chunks: only the data section's
    // CRC (DataEnd) covers it.
    let at = first_record(&bytes, OPCODE_METADATA);
    let key = b"seed";
    let offset = bytes[at..]
        .windows(key.len())
        .position(|w| w == key)
        .expect("the metadata has a seed")
        + at;
    let mut changed = bytes.clone();
    changed[offset] = b'S';
    let path = write(dir.path(), "changed.mcap", &changed);
    let err = read_run(&path).expect_err("refused");
    let text = err.to_string();
    assert!(matches!(err, ReadError::Mcap { .. }), "{text}");
    assert!(text.contains("damaged") && text.contains("CRC"), "{text}");
}

#[test]
fn a_device_named_as_recording_is_refused_without_reading_it() {
    let err = read_run(Path::new("/dev/zero")).expect_err("refused");
    assert!(matches!(err, ReadError::Io { .. }), "{err}");
    assert!(err.to_string().contains("device"), "{err}");
}
