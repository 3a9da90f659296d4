//! Reading a run back: [`read_run`] decodes every message of a recording into
//! the bus types. A file without its footer (a recorder that was killed) is read
//! up to its last complete chunk.

use crate::layout::{channel_topic, METADATA_NAME};
use crate::record_lengths::{check_fields, first_malformed_record};
use granhop_bus::{
    MotorCommand, Plan, PlanExpectation, PlanFault, PlanRequest, RobotState, Schema, Topic,
};
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::{McapError, MAGIC};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// Every message of a recording, per topic in file order, and the run metadata.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunRecord {
    /// Robot states.
    pub states: Vec<RobotState>,
    /// Motor commands.
    pub commands: Vec<MotorCommand>,
    /// Plan requests.
    pub plan_requests: Vec<PlanRequest>,
    /// Plans.
    pub plans: Vec<Plan>,
    /// The `granhop` metadata record: `config`, `seed`, `version`, `run_id`.
    pub metadata: BTreeMap<String, String>,
    /// Whether the file was complete (ends with its footer). When false, the
    /// recorder stopped without finishing and the record holds the complete
    /// chunks that were written before it stopped.
    pub complete: bool,
}

impl RunRecord {
    /// States the recording misses: the numbers its state `seq`s skip
    /// ([`crate::gaps::SeqGaps`]).
    pub fn missing_states(&self) -> u64 {
        let mut gaps = crate::gaps::SeqGaps::default();
        self.states.iter().for_each(|s| gaps.note(s.seq));
        gaps.missing()
    }

    /// Removes the solved plans that fail [`Plan::check`] against `expected`
    /// (a recording holds whatever was published, a foreign publisher's
    /// forgeries included) and returns each one's `seq` and fault, in file
    /// order. What is left is what a controller would have followed.
    pub fn drop_unusable_plans(&mut self, expected: &PlanExpectation) -> Vec<(u64, PlanFault)> {
        let mut refused = Vec::new();
        self.plans.retain(|plan| {
            let fault = (plan.status == Plan::SOLVED)
                .then(|| plan.check(expected).err())
                .flatten();
            match fault {
                Some(fault) => {
                    refused.push((plan.seq, fault));
                    false
                }
                None => true,
            }
        });
        refused
    }
}

/// Why a recording could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be read.
    #[error("cannot read recording {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file does not start with the MCAP magic.
    #[error("{path} is not an MCAP file")]
    NotMcap {
        /// The file.
        path: PathBuf,
    },
    /// A complete file is damaged.
    #[error("damaged recording {path}: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The reader's error.
        source: McapError,
    },
    /// A record's inner lengths do not fit in it.
    #[error("damaged recording {path}: {detail}")]
    Malformed {
        /// The file.
        path: PathBuf,
        /// Which record and length.
        detail: String,
    },
    /// A message is not valid JSON of its topic's type.
    #[error("recording {path}: message {index} on {topic} is not a valid {type_name}: {detail}")]
    Message {
        /// The file.
        path: PathBuf,
        /// The channel topic.
        topic: String,
        /// Index of the message on its topic.
        index: usize,
        /// The expected type.
        type_name: &'static str,
        /// What was wrong.
        detail: String,
    },
    /// A message names a channel the file has not defined.
    #[error("recording {path}: message on unknown channel {channel_id}")]
    UnknownChannel {
        /// The file.
        path: PathBuf,
        /// The channel id.
        channel_id: u16,
    },
}

/// Reads the recording at `path` (into memory, front to back).
///
/// A complete file (ending with the MCAP magic) must read cleanly. A file
/// without its end, as left by a killed recorder, is read up to the first
/// record that is cut off or damaged: every chunk before it is returned (chunks
/// are CRC-checked before their messages are used, so a torn chunk contributes
/// nothing) and [`RunRecord::complete`] is false. Messages on topics other than
/// the four of the bus are skipped.
pub fn read_run(path: &Path) -> Result<RunRecord, ReadError> {
    let bytes = read_recording(path)?;
    read_run_bytes(&bytes, path)
}

/// [`read_run`] for a recording held in `bytes`, named `origin` in errors.
pub fn read_run_bytes(bytes: &[u8], origin: &Path) -> Result<RunRecord, ReadError> {
    let mut decoder = Decoder {
        path: origin,
        record: RunRecord::default(),
        topics: HashMap::new(),
    };
    decoder.record.complete = for_each_record_in(bytes, origin, |record| decoder.record(record))?;
    Ok(decoder.record)
}

/// The largest record, and the largest chunk once uncompressed, a recording may
/// hold: every length read from a file is checked against it before anything
/// is allocated (the recorder's chunks are a few MiB at most: a frame of the
/// thesis's bed is 1.5 MiB).
pub const RECORD_LENGTH_LIMIT: usize = 256 << 20;

/// The largest recording read (it is read into memory whole).
pub const RECORDING_SIZE_LIMIT: u64 = 64 << 30;

/// The bytes of the recording at `path`: a regular file of at most
/// [`RECORDING_SIZE_LIMIT`] bytes.
fn read_recording(path: &Path) -> Result<Vec<u8>, ReadError> {
    granhop_model::input_file::read_bounded(path, RECORDING_SIZE_LIMIT).map_err(|source| {
        ReadError::Io {
            path: path.to_owned(),
            source,
        }
    })
}

/// Reads the recording at `path` (into memory, front to back) and hands each
/// record of its data section to `visit` until it returns false. A complete
/// file must read cleanly; one without its end (a killed recorder) is read up
/// to the first record that is cut off or damaged (chunks are CRC-checked
/// before their messages are used). Returns whether the file was complete.
pub fn for_each_record(
    path: &Path,
    visit: impl FnMut(Record<'_>) -> Result<bool, ReadError>,
) -> Result<bool, ReadError> {
    let bytes = read_recording(path)?;
    for_each_record_in(&bytes, path, visit)
}

/// [`for_each_record`] for a recording held in `bytes`, named `path` in errors.
///
/// A complete file is checked whole: every chunk's CRC before its records are
/// used, and the data section's CRC (the `DataEnd` record) at its end, also
/// when `visit` stops early, so a changed byte anywhere in it (the recorded
/// config included) is reported as damage.
pub fn for_each_record_in(
    bytes: &[u8],
    path: &Path,
    mut visit: impl FnMut(Record<'_>) -> Result<bool, ReadError>,
) -> Result<bool, ReadError> {
    if !bytes.starts_with(MAGIC) {
        return Err(ReadError::NotMcap {
            path: path.to_owned(),
        });
    }
    let complete = bytes.len() >= 2 * MAGIC.len() && bytes.ends_with(MAGIC);
    let malformed = |detail: String| ReadError::Malformed {
        path: path.to_owned(),
        detail,
    };
    // A complete file with a malformed record is damaged; a truncated one is
    // read up to that record, as up to a torn chunk.
    let mut rest: &[u8] = bytes;
    if let Some((at, detail)) = first_malformed_record(bytes) {
        if complete {
            return Err(malformed(format!("at byte {at}: {detail}")));
        }
        rest = &bytes[..at];
    }
    let mcap_error = |source: McapError| ReadError::Mcap {
        path: path.to_owned(),
        source,
    };
    let options = LinearReaderOptions::default()
        .with_skip_end_magic(!complete)
        .with_prevalidate_chunk_crcs(true)
        .with_validate_data_section_crc(complete)
        .with_record_length_limit(RECORD_LENGTH_LIMIT);
    let mut reader = LinearReader::new_with_options(options);
    let mut visiting = true;
    while let Some(event) = reader.next_event() {
        let record = match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
                continue;
            }
            Ok(LinearReadEvent::Record { data, opcode }) => check_fields(opcode, data)
                .map_err(malformed)
                .and_then(|()| mcap::parse_record(opcode, data).map_err(mcap_error)),
            Err(e) => Err(mcap_error(e)),
        };
        match record {
            // The summary repeats the schemas and channels: stop at the data end.
            Ok(Record::DataEnd(_)) => break,
            Ok(record) => {
                if visiting {
                    visiting = visit(record)?;
                }
                if !visiting && !complete {
                    break;
                }
            }
            // A truncated file ends with a cut-off record or a torn chunk.
            Err(_) if !complete => break,
            Err(e) => return Err(e),
        }
    }
    Ok(complete)
}

/// Which bus topic an MCAP channel topic is.
fn bus_topic(channel: &str) -> Option<Topic> {
    Topic::ALL
        .into_iter()
        .find(|t| channel_topic(*t) == channel)
}

struct Decoder<'a> {
    path: &'a Path,
    record: RunRecord,
    /// Channel id to its topic (or `None` for a topic the bus does not have).
    topics: HashMap<u16, (String, Option<Topic>)>,
}

impl Decoder<'_> {
    /// Takes one record (always true: every record is wanted).
    fn record(&mut self, record: Record<'_>) -> Result<bool, ReadError> {
        match record {
            Record::Channel(channel) => {
                let topic = bus_topic(&channel.topic);
                self.topics.insert(channel.id, (channel.topic, topic));
            }
            Record::Metadata(metadata) if metadata.name == METADATA_NAME => {
                self.record.metadata = metadata.metadata;
            }
            Record::Message { header, data } => self.message(header.channel_id, &data)?,
            _ => {}
        }
        Ok(true)
    }

    fn message(&mut self, channel_id: u16, data: &[u8]) -> Result<(), ReadError> {
        let Some((name, topic)) = self.topics.get(&channel_id) else {
            return Err(ReadError::UnknownChannel {
                path: self.path.to_owned(),
                channel_id,
            });
        };
        let r = &mut self.record;
        let path = self.path;
        match topic {
            Some(Topic::State) => r.states.push(decode(path, name, r.states.len(), data)?),
            Some(Topic::Command) => r.commands.push(decode(path, name, r.commands.len(), data)?),
            Some(Topic::PlanRequest) => {
                r.plan_requests
                    .push(decode(path, name, r.plan_requests.len(), data)?);
            }
            Some(Topic::Plan) => r.plans.push(decode(path, name, r.plans.len(), data)?),
            None => {}
        }
        Ok(())
    }
}

fn decode<M: Schema>(path: &Path, topic: &str, index: usize, data: &[u8]) -> Result<M, ReadError> {
    let error = |detail: String| ReadError::Message {
        path: path.to_owned(),
        topic: topic.to_owned(),
        index,
        type_name: M::TYPE_NAME,
        detail,
    };
    let value: serde_json::Value =
        serde_json::from_slice(data).map_err(|e| error(e.to_string()))?;
    M::from_json(&value).ok_or_else(|| error("missing or mistyped field".to_owned()))
}
