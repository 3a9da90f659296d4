//! Fuzz target `mcap_reader`: recordings (`granhop_recorder::reader`) from
//! valid seed files with mutations: bytes, extreme lengths written into the
//! records' own length and size fields, cuts. Every input is read with
//! `read_run_bytes` and with `for_each_record_in` stopping early; either
//! returns `Ok` or a typed `ReadError`, never panics, and allocates nothing
//! sized from an unchecked length. A seed cut anywhere (a killed recorder)
//! reads back a prefix of what the whole file holds.
//!
//! The seeds are `seeds/mcap/*.mcap`; `cargo test -p granhop-fuzz --test
//! mcap_reader -- --ignored write_seed_recordings` writes them again.

mod common;

use bolero::TypeGenerator;
use common::{alloc, Extreme, Mutation};
use granhop_bus::{
    run_status, MotorCommand, Plan, PlanRequest, RobotState, Schema, Topic, MAX_PLAN_SAMPLES,
};
use granhop_recorder::layout::{
    channel_topic, type_name, MESSAGE_ENCODING, METADATA_NAME, SCHEMA_ENCODING,
};
use granhop_recorder::reader::{for_each_record_in, read_run_bytes, RECORD_LENGTH_LIMIT};
use granhop_recorder::{RunInfo, RunRecord, RunWriter};
use mcap::records::{MessageHeader, Metadata};
use mcap::{WriteOptions, MAGIC};
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;
use std::time::Duration;

#[global_allocator]
static ALLOC: alloc::Bounded = alloc::Bounded;

/// Ticks in a seed recording as the recorder writes it.
const TICKS: u64 = 24;

/// Ticks in a seed recording without compression (kept small: a plan alone
/// is 20 KB of JSON).
const PLAIN_TICKS: u64 = 6;

/// A change to a recording, by byte or by record.
#[derive(Clone, Debug, TypeGenerator)]
enum McapMutation {
    /// A change to the bytes anywhere.
    Bytes(Mutation),
    /// Sets the length field of record `record` (counted over the file's
    /// records and those inside uncompressed chunks, modulo their number).
    Length {
        /// Which record.
        record: u16,
        /// Its new length.
        value: Extreme,
    },
    /// Overwrites 8 bytes at `offset` (mod its length) of a record's body:
    /// a chunk's sizes, a time, a string's or a map's length.
    BodyU64 {
        /// Which record.
        record: u16,
        /// Where in its body.
        offset: u16,
        /// The number.
        value: Extreme,
    },
    /// Overwrites 4 bytes of a record's body (string and map lengths are u32).
    BodyU32 {
        /// Which record.
        record: u16,
        /// Where in its body.
        offset: u16,
        /// The number.
        value: Extreme,
    },
    /// Changes a record's opcode.
    Opcode {
        /// Which record.
        record: u16,
        /// The new opcode.
        opcode: u8,
    },
}

/// One fuzz input: applied to every seed in turn.
#[derive(Clone, Debug, TypeGenerator)]
struct Input {
    /// The changes, in order.
    #[generator(bolero::produce::<Vec<McapMutation>>().with().len(0usize..=8))]
    mutations: Vec<McapMutation>,
    /// Where to cut the unchanged seed (mod its length + 1), for the prefix check.
    cut: u32,
    /// After how many records the early-stopping visitor stops.
    stop_after: u8,
}

/// Where a record lies: its opcode's offset and its body's range.
#[derive(Clone, Copy, Debug)]
struct RecordAt {
    opcode: usize,
    body: usize,
    end: usize,
}

/// The records of `bytes` as far as they can be walked: the top-level ones and
/// those inside chunks without compression.
fn records(bytes: &[u8]) -> Vec<RecordAt> {
    let mut out = Vec::new();
    walk(bytes, MAGIC.len(), bytes.len(), &mut out, 0);
    out
}

fn u64_at(bytes: &[u8], at: usize) -> Option<u64> {
    let raw = bytes.get(at..at.checked_add(8)?)?;
    Some(u64::from_le_bytes(raw.try_into().ok()?))
}

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let raw = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes(raw.try_into().ok()?))
}

fn walk(bytes: &[u8], mut at: usize, end: usize, out: &mut Vec<RecordAt>, depth: u8) {
    while at + 9 <= end && out.len() < 4096 {
        let Some(len) = u64_at(bytes, at + 1).and_then(|l| usize::try_from(l).ok()) else {
            return;
        };
        let body = at + 9;
        let Some(next) = body.checked_add(len).filter(|n| *n <= end) else {
            return;
        };
        out.push(RecordAt {
            opcode: at,
            body,
            end: next,
        });
        // A chunk: start, end, uncompressed size (u64 each), CRC (u32),
        // compression (u32 length + text), records (u64 length + bytes).
        if bytes[at] == 0x06 && depth == 0 {
            let compression_len = u32_at(bytes, body + 28).map_or(usize::MAX, |l| l as usize);
            if compression_len == 0 {
                let inner = body + 32 + 8;
                walk(bytes, inner, next, out, 1);
            }
        }
        at = next;
    }
}

/// Record `record` of `bytes`, counted mod the records there are.
fn record_at(bytes: &[u8], record: u16) -> Option<RecordAt> {
    let all = records(bytes);
    (!all.is_empty()).then(|| all[usize::from(record) % all.len()])
}

/// Writes `value` into the body of record `record` (mod the record count) at
/// `offset` (mod the body's length).
fn put_in_body(bytes: &mut [u8], record: u16, offset: u16, value: &[u8]) {
    if let Some(r) = record_at(bytes, record) {
        let at = r.body + usize::from(offset) % (r.end - r.body).max(1);
        common::put(bytes, at, value);
    }
}

impl McapMutation {
    fn apply(&self, bytes: &mut Vec<u8>) {
        match self {
            Self::Bytes(m) => m.apply(bytes),
            Self::Length { record, value } => {
                if let Some(r) = record_at(bytes, *record) {
                    common::put(bytes, r.opcode + 1, &value.get().to_le_bytes());
                }
            }
            Self::BodyU64 {
                record,
                offset,
                value,
            } => put_in_body(bytes, *record, *offset, &value.get().to_le_bytes()),
            Self::BodyU32 {
                record,
                offset,
                value,
            } => put_in_body(bytes, *record, *offset, &value.get_u32().to_le_bytes()),
            Self::Opcode { record, opcode } => {
                if let Some(r) = record_at(bytes, *record) {
                    bytes[r.opcode] = *opcode;
                }
            }
        }
    }
}

/// Whether `part` is where `whole` starts.
fn is_prefix<T: PartialEq>(part: &[T], whole: &[T]) -> bool {
    part.len() <= whole.len() && part == &whole[..part.len()]
}

/// Whether `cut` holds only what `whole` holds, each topic a prefix of its own.
fn is_prefix_record(cut: &RunRecord, whole: &RunRecord) -> bool {
    is_prefix(&cut.states, &whole.states)
        && is_prefix(&cut.commands, &whole.commands)
        && is_prefix(&cut.plan_requests, &whole.plan_requests)
        && is_prefix(&cut.plans, &whole.plans)
        && (cut.metadata.is_empty() || cut.metadata == whole.metadata)
}

/// The largest allocation a read of `len` bytes may make: a record (or an
/// uncompressed chunk) at the limit, in a buffer grown by doubling.
fn allocation_bound(len: usize) -> usize {
    2 * (RECORD_LENGTH_LIMIT + len) + (1 << 20)
}

/// What a read of `len` bytes is allowed to reserve in this target.
fn allowed(len: usize) -> usize {
    allocation_bound(len)
}

/// [`alloc::largest_during`] with the allocator's cap just above [`allowed`],
/// so an allocation past it is reported by the assertion, not by an abort.
fn measured<R>(len: usize, f: impl FnOnce() -> R) -> (R, usize) {
    alloc::with_cap(allowed(len).saturating_add(1), || alloc::largest_during(f))
}

fn check_one(name: &str, seed: &[u8], whole: &RunRecord, input: &Input) {
    let origin = Path::new(name);
    let mut bytes = seed.to_vec();
    for m in &input.mutations {
        m.apply(&mut bytes);
    }
    let (read, largest) = measured(bytes.len(), || read_run_bytes(&bytes, origin));
    assert!(
        largest <= allowed(bytes.len()),
        "{name}: an allocation of {largest} bytes for a {}-byte file",
        bytes.len()
    );
    if let Ok(record) = &read {
        assert!(
            !record.complete || bytes.ends_with(MAGIC),
            "{name}: complete without the end magic"
        );
    }
    if input.mutations.is_empty() {
        let record = read.unwrap_or_else(|e| panic!("{name}: the seed itself fails: {e}"));
        assert_eq!(&record, whole, "{name}: the seed reads differently");
    }
    let mut seen = 0u32;
    let stop = u32::from(input.stop_after);
    let (visited, largest) = measured(bytes.len(), || {
        for_each_record_in(&bytes, origin, |_| {
            seen += 1;
            Ok(seen <= stop)
        })
    });
    assert!(largest <= allowed(bytes.len()), "{name}: {largest} bytes");
    if input.mutations.is_empty() {
        visited.unwrap_or_else(|e| panic!("{name}: the seed fails when visiting: {e}"));
    }
    // A cut seed: what a killed recorder leaves.
    let cut = input.cut as usize % (seed.len() + 1);
    let piece = &seed[..cut];
    match read_run_bytes(piece, origin) {
        Ok(record) => {
            assert!(
                is_prefix_record(&record, whole),
                "{name} cut at {cut}: holds messages the whole file does not"
            );
            assert_eq!(record.complete, cut == seed.len() && whole.complete);
        }
        Err(e) => assert!(
            cut < MAGIC.len(),
            "{name} cut at {cut} (past the magic) is refused: {e}"
        ),
    }
}

/// The seed recordings and what each holds.
fn seeds() -> Vec<(String, Vec<u8>, RunRecord)> {
    common::seed_files("mcap")
        .into_iter()
        .map(|(name, bytes)| {
            let whole = read_run_bytes(&bytes, Path::new(&name))
                .unwrap_or_else(|e| panic!("seed {name}: {e}"));
            (name, bytes, whole)
        })
        .collect()
}

static CHECKED: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

#[test]
fn mcap_reader() {
    let seeds = seeds();
    bolero::check!(name = "mcap_reader")
        .with_type::<Input>()
        .with_iterations(8000)
        .for_each(|input| {
            common::count(&CHECKED);
            for (name, bytes, whole) in &seeds {
                check_one(name, bytes, whole, input);
            }
        });
    common::say_checked("mcap_reader", &CHECKED);
}

/// What the seeds must hold: the messages [`seed_messages`] makes.
#[test]
fn seeds_hold_the_messages_they_were_made_of() {
    for (name, _, record) in seeds() {
        let ticks = if name.starts_with("plain") {
            PLAIN_TICKS
        } else {
            TICKS
        };
        let messages = SeedMessages::new(ticks);
        assert_eq!(record.states, messages.states, "{name}");
        assert_eq!(record.commands, messages.commands, "{name}");
        assert_eq!(record.plan_requests, messages.plan_requests, "{name}");
        let plans = if name == "plain-chunked.mcap" {
            Vec::new()
        } else {
            messages.plans.clone()
        };
        assert_eq!(record.plans, plans, "{name}");
        assert_eq!(record.metadata["run_id"], "fuzz-seed", "{name}");
        assert_eq!(record.complete, !name.contains("killed"), "{name}");
        assert!(records(&read_seed(&name)).len() > 10, "{name}: walkable");
    }
}

fn read_seed(name: &str) -> Vec<u8> {
    std::fs::read(common::seeds_dir().join("mcap").join(name)).expect("seed")
}

/// The messages of every seed recording.
struct SeedMessages {
    states: Vec<RobotState>,
    commands: Vec<MotorCommand>,
    plan_requests: Vec<PlanRequest>,
    plans: Vec<Plan>,
}

impl SeedMessages {
    fn new(ticks: u64) -> Self {
        let state = |seq: u64| {
            let x = seq as f64;
            RobotState {
                seq,
                sim_time_ns: seq * 1_000_000,
                body_height_m: 0.5 - 1e-3 * x,
                foot_height_m: -0.01 * x,
                body_velocity_mps: -1.25 + 0.1 * x,
                foot_velocity_mps: 0.3 * x,
                ground_force_n: 12.5 * x,
                applied_force_n: -7.5 + x,
                touchdown_time_ns: 0,
                touchdown_foot_height_m: 0.0,
                touchdown_count: 1,
                missed_commands: 0,
                rejected_commands: (seq % 2) as u32,
                ground_phase: (seq % 3) as u8,
                fallback_active: 0,
                run_status: if seq + 1 == ticks {
                    run_status::FINISHED
                } else {
                    run_status::RUNNING
                },
                failure: 0,
            }
        };
        let command = |seq: u64| MotorCommand {
            seq,
            sim_time_ns: seq * 1_000_000,
            force_n: 10.0 + seq as f64,
            feedforward_n: 8.0 + seq as f64,
            feedback_n: 2.0,
            plan_seq: 0,
            hop_index: 0,
            missed_plans: 0,
            late_ticks: 0,
            control_phase: 1,
            run_complete: u8::from(seq + 1 == ticks),
        };
        let request = PlanRequest {
            seq: 0,
            sim_time_ns: 0,
            impact_velocity_mps: -0.2,
            body_height_m: 0.25,
            foot_height_m: 0.0,
            body_velocity_mps: -0.2,
            foot_velocity_mps: -0.2,
            surface_height_m: 0.0,
            hop_index: 0,
        };
        let mut plan = Plan::zeroed();
        plan.status = Plan::SOLVED;
        plan.u_coefficients = [100.0, -2.5, 0.125, 3e-4, -1e-9];
        plan.stance_duration_s = 0.3;
        plan.sample_period_s = 0.001;
        plan.sample_count = 16;
        for i in 0..16 {
            plan.com_height_m[i] = 0.4 + 1e-3 * i as f64;
            plan.motor_force_n[i] = 50.0 - 0.5 * i as f64;
        }
        assert!(plan.sample_count as usize <= MAX_PLAN_SAMPLES);
        Self {
            states: (0..ticks).map(state).collect(),
            commands: (0..ticks).map(command).collect(),
            plan_requests: vec![request],
            plans: vec![plan],
        }
    }

    /// Every message as `(topic, sim time, JSON)`, in the order a run
    /// publishes them; without the plan when `with_plan` is false.
    fn in_order(&self, with_plan: bool) -> Vec<(Topic, u64, Vec<u8>)> {
        let json = |m: &dyn Fn() -> serde_json::Value| serde_json::to_vec(&m()).expect("JSON");
        let mut out = vec![(
            Topic::PlanRequest,
            0,
            json(&|| self.plan_requests[0].to_json()),
        )];
        if with_plan {
            out.push((Topic::Plan, 0, json(&|| self.plans[0].to_json())));
        }
        for (s, c) in self.states.iter().zip(&self.commands) {
            out.push((Topic::State, s.sim_time_ns, json(&|| s.to_json())));
            out.push((Topic::Command, c.sim_time_ns, json(&|| c.to_json())));
        }
        out
    }
}

fn info() -> RunInfo<'static> {
    RunInfo {
        run_id: "fuzz-seed",
        seed: 7,
        config_toml: "[run]\nhops = 1\nseed = 7\n",
    }
}

/// A recording as the recorder writes it (zstd chunks, CRCs), its chunks
/// flushed every 8 ticks; when `killed`, without its last chunk's end and its
/// summary, as SIGKILL leaves it.
fn recorder_seed(path: &Path, killed: bool) {
    let messages = SeedMessages::new(TICKS);
    let mut writer = RunWriter::create(path, &info(), Duration::from_secs(3600)).expect("create");
    for (i, (topic, sim_time_ns, data)) in messages.in_order(true).into_iter().enumerate() {
        let record = granhop_recorder::JsonRecord { sim_time_ns, data };
        writer.write_json(topic, &record).expect("write");
        if i % 16 == 15 {
            writer.flush().expect("flush");
        }
    }
    if killed {
        writer.flush().expect("flush");
        // No destructor: nothing buffered after the last flush reaches the file.
        std::mem::forget(writer);
    } else {
        writer.finish().expect("finish");
    }
}

/// A recording in the recorder's layout without compression or CRCs, so a
/// change to a message reaches the JSON decoder: chunked (small chunks, no
/// plan, a summary) or unchunked (with the plan, no summary).
fn plain_seed(chunked: bool) -> Vec<u8> {
    let messages = SeedMessages::new(PLAIN_TICKS);
    let options = WriteOptions::new()
        .compression(None)
        .use_chunks(chunked)
        .chunk_size(Some(1500))
        .emit_summary_records(chunked)
        .emit_summary_offsets(chunked)
        .emit_message_indexes(chunked)
        .emit_chunk_indexes(chunked)
        .emit_statistics(chunked)
        .calculate_chunk_crcs(false)
        .calculate_data_section_crc(false)
        .calculate_summary_section_crc(false);
    let mut writer = options.create(Cursor::new(Vec::new())).expect("writer");
    let mut channels = BTreeMap::new();
    for topic in Topic::ALL {
        // The reader does not use the schemas: a stand-in keeps the seed small.
        let schema = serde_json::json!({ "title": type_name(topic) }).to_string();
        let schema_id = writer
            .add_schema(type_name(topic), SCHEMA_ENCODING, schema.as_bytes())
            .expect("schema");
        let id = writer
            .add_channel(
                schema_id,
                &channel_topic(topic),
                MESSAGE_ENCODING,
                &BTreeMap::new(),
            )
            .expect("channel");
        channels.insert(topic.leaf(), id);
    }
    let info = info();
    writer
        .write_metadata(&Metadata {
            name: METADATA_NAME.to_owned(),
            metadata: BTreeMap::from([
                ("config".to_owned(), info.config_toml.to_owned()),
                ("seed".to_owned(), info.seed.to_string()),
                ("run_id".to_owned(), info.run_id.to_owned()),
            ]),
        })
        .expect("metadata");
    for (sequence, (topic, time, data)) in messages.in_order(!chunked).into_iter().enumerate() {
        let header = MessageHeader {
            channel_id: channels[topic.leaf()],
            sequence: sequence as u32,
            log_time: time,
            publish_time: time,
        };
        writer
            .write_to_known_channel(&header, &data)
            .expect("message");
    }
    writer.finish().expect("finish");
    writer.into_inner().into_inner()
}

/// Writes `seeds/mcap/` again (run it after a change to the recording layout).
#[test]
#[ignore = "writes the seed recordings into the source tree"]
fn write_seed_recordings() {
    let dir = common::seeds_dir().join("mcap");
    std::fs::create_dir_all(&dir).expect("seed folder");
    recorder_seed(&dir.join("recorder.mcap"), false);
    recorder_seed(&dir.join("recorder-killed.mcap"), true);
    std::fs::write(dir.join("plain-chunked.mcap"), plain_seed(true)).expect("write");
    std::fs::write(dir.join("plain-unchunked.mcap"), plain_seed(false)).expect("write");
    for (name, bytes) in common::seed_files("mcap") {
        assert!(bytes.len() < 32 << 10, "{name}: {} bytes", bytes.len());
    }
}

/// The header record's profile string (its first field) given a length of
/// 2^31: the record is 30 bytes long, and reading it must not reserve 2 GiB
/// (`granhop_recorder::record_lengths` checks the length first).
#[test]
fn a_string_length_inside_a_record_is_not_allocated_up_front() {
    let seed = read_seed("recorder.mcap");
    let mut bytes = seed.clone();
    let header = records(&bytes)[0];
    assert_eq!(bytes[header.opcode], 0x01, "the first record is the header");
    common::put(&mut bytes, header.body, &(1u32 << 31).to_le_bytes());
    let (read, largest) = alloc::with_cap(usize::MAX, || {
        alloc::largest_during(|| read_run_bytes(&bytes, Path::new("header.mcap")))
    });
    assert!(read.is_err(), "a damaged header is refused");
    assert!(
        largest <= allocation_bound(bytes.len()),
        "reading a {}-byte file reserved {largest} bytes at once",
        bytes.len()
    );
}

/// The first record of the first chunk made one byte longer than the chunk:
/// refused with an error (mcap's `LinearReader` alone would subtract past
/// zero; `granhop_recorder::record_lengths` walks such chunks first).
#[test]
fn an_inner_record_longer_than_its_chunk_is_refused() {
    let mut bytes = read_seed("plain-chunked.mcap");
    let chunk = records(&bytes)
        .into_iter()
        .find(|r| bytes[r.opcode] == 0x06)
        .expect("a chunk");
    let records_len = u64_at(&bytes, chunk.body + 32).expect("records length");
    common::put(
        &mut bytes,
        chunk.body + 40 + 1,
        &(records_len - 8).to_le_bytes(),
    );
    let read = std::panic::catch_unwind(|| read_run_bytes(&bytes, Path::new("chunk.mcap")));
    assert!(
        matches!(read, Ok(Err(_))),
        "refused with an error, not a panic"
    );
}

/// The first chunk (without compression) given a length past the end of a
/// file that still ends with the magic: refused as damage, not read on into
/// the records after it.
#[test]
fn a_chunk_longer_than_the_file_is_refused() {
    let mut bytes = read_seed("plain-chunked.mcap");
    let chunk = records(&bytes)
        .into_iter()
        .find(|r| bytes[r.opcode] == 0x06)
        .expect("a chunk");
    let past_the_end = (bytes.len() as u64) * 4;
    common::put(&mut bytes, chunk.opcode + 1, &past_the_end.to_le_bytes());
    let read = std::panic::catch_unwind(|| read_run_bytes(&bytes, Path::new("long.mcap")));
    assert!(
        matches!(read, Ok(Err(_))),
        "refused with an error, not a panic"
    );
}
