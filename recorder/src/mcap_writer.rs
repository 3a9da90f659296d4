//! [`RunWriter`]: one MCAP file per run. zstd-compressed chunks, one JSON channel
//! per topic with the message's JSON schema, sim time as the timeline, a
//! `granhop` metadata record, and a chunk flush at least every flush interval so
//! that a killed recorder loses at most that much.

use crate::com::{com_schema, COM_CHANNEL, COM_TYPE};
use crate::layout::{
    channel_topic, index, json_schema, type_name, TopicCounts, MESSAGE_ENCODING, METADATA_NAME,
    SCHEMA_ENCODING,
};
use crate::scene::{scene_encoding, scene_schemas, SceneMessages};
use granhop_bus::{Schema, Topic};
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, McapError, WriteOptions, Writer};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What the `granhop` metadata record says about the run.
#[derive(Clone, Copy, Debug)]
pub struct RunInfo<'a> {
    /// The run id (as in the topic service names).
    pub run_id: &'a str,
    /// `run.seed`.
    pub seed: u64,
    /// The resolved configuration as TOML text.
    pub config_toml: &'a str,
}

/// Why a record could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The file could not be created, flushed or synced.
    #[error("cannot write recording {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("cannot write recording {path}: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The writer's error.
        source: McapError,
    },
    /// A message of the wrong type for its topic.
    #[error(
        "recording {path}: a {got} cannot be written on topic {topic} (it carries {expected})"
    )]
    WrongType {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: Topic,
        /// The topic's type.
        expected: &'static str,
        /// The message's type.
        got: &'static str,
    },
    /// A frame written before the scene channels were added.
    #[error("recording {path}: a frame came but the recording has no scene channels")]
    NoSceneChannels {
        /// The file.
        path: PathBuf,
    },
    /// The message's JSON form has no unsigned `sim_time_ns`.
    #[error("recording {path}: a {type_name} has no sim_time_ns")]
    NoSimTime {
        /// The file.
        path: PathBuf,
        /// The message's type.
        type_name: &'static str,
    },
}

/// A message in the JSON form it is recorded in.
#[derive(Clone, Debug, PartialEq)]
pub struct JsonRecord {
    /// Its sim time (log and publish time), ns.
    pub sim_time_ns: u64,
    /// The JSON bytes.
    pub data: Vec<u8>,
}

/// An MCAP file being written for one run.
pub struct RunWriter {
    path: PathBuf,
    writer: Writer<BufWriter<File>>,
    channels: [u16; 4],
    counts: TopicCounts,
    /// The `/com` channel's id and the messages written on it.
    com: (u16, u64),
    /// The scene channels' ids, once added, and the frames written on them.
    scene: Option<([u16; 3], u64)>,
    flush_interval: Duration,
    last_flush: Instant,
    unflushed: bool,
}

impl RunWriter {
    /// Creates (truncating) `path` and writes the schemas, the channels and the
    /// `granhop` metadata record, then flushes so that even a recorder killed at
    /// once leaves a readable file. Chunks are then ended at least every
    /// `flush_interval` of wall time (checked on each write and by
    /// [`RunWriter::flush_if_due`]).
    pub fn create(
        path: &Path,
        info: &RunInfo<'_>,
        flush_interval: Duration,
    ) -> Result<Self, WriteError> {
        let io_error = |source| WriteError::Io {
            path: path.to_owned(),
            source,
        };
        let mcap_error = |source| WriteError::Mcap {
            path: path.to_owned(),
            source,
        };
        let file = File::create(path).map_err(io_error)?;
        // One compression thread: chunks are small and the recorder shares the
        // machine with the lockstep processes. Without seeking, each chunk is
        // built in memory and written whole: a killed recorder leaves whole
        // chunks and at most one cut-off write at the end, never a chunk
        // header with placeholder lengths that other readers stop at.
        let options = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_threads(0)
            .disable_seeking(true);
        let mut writer = options.create(BufWriter::new(file)).map_err(mcap_error)?;
        let mut channels = [0; 4];
        for topic in Topic::ALL {
            let schema = serde_json::to_vec(&json_schema(topic)).map_err(|e| io_error(e.into()))?;
            let schema_id = writer
                .add_schema(type_name(topic), SCHEMA_ENCODING, &schema)
                .map_err(mcap_error)?;
            let metadata =
                BTreeMap::from([("service".to_owned(), topic.service_name(info.run_id))]);
            channels[index(topic)] = writer
                .add_channel(
                    schema_id,
                    &channel_topic(topic),
                    MESSAGE_ENCODING,
                    &metadata,
                )
                .map_err(mcap_error)?;
        }
        let com_schema = serde_json::to_vec(&com_schema()).map_err(|e| io_error(e.into()))?;
        let com_schema_id = writer
            .add_schema(COM_TYPE, SCHEMA_ENCODING, &com_schema)
            .map_err(mcap_error)?;
        let com_channel = writer
            .add_channel(
                com_schema_id,
                COM_CHANNEL,
                MESSAGE_ENCODING,
                &BTreeMap::new(),
            )
            .map_err(mcap_error)?;
        let metadata = Metadata {
            name: METADATA_NAME.to_owned(),
            metadata: BTreeMap::from([
                ("config".to_owned(), info.config_toml.to_owned()),
                ("seed".to_owned(), info.seed.to_string()),
                ("version".to_owned(), env!("CARGO_PKG_VERSION").to_owned()),
                ("run_id".to_owned(), info.run_id.to_owned()),
            ]),
        };
        writer.write_metadata(&metadata).map_err(mcap_error)?;
        writer.flush().map_err(mcap_error)?;
        Ok(Self {
            path: path.to_owned(),
            writer,
            channels,
            counts: TopicCounts::default(),
            com: (com_channel, 0),
            scene: None,
            flush_interval,
            last_flush: Instant::now(),
            unflushed: false,
        })
    }

    /// Writes `message` on `topic`, stamped (log and publish time) with its
    /// `sim_time_ns`, and ends the chunk if the flush interval has passed.
    pub fn write<M: Schema>(&mut self, topic: Topic, message: &M) -> Result<(), WriteError> {
        let record = self.json_record(topic, message)?;
        self.write_json(topic, &record)
    }

    /// The JSON bytes `message` is written as on `topic`, with its sim time
    /// (the live view sends the same bytes).
    pub fn json_record<M: Schema>(
        &self,
        topic: Topic,
        message: &M,
    ) -> Result<JsonRecord, WriteError> {
        if M::TYPE_NAME != type_name(topic) {
            return Err(WriteError::WrongType {
                path: self.path.clone(),
                topic,
                expected: type_name(topic),
                got: M::TYPE_NAME,
            });
        }
        let json = message.to_json();
        let sim_time_ns = json
            .get("sim_time_ns")
            .and_then(serde_json::Value::as_u64)
            .ok_or_else(|| WriteError::NoSimTime {
                path: self.path.clone(),
                type_name: M::TYPE_NAME,
            })?;
        let data = serde_json::to_vec(&json).map_err(|e| self.io_error(e.into()))?;
        Ok(JsonRecord { sim_time_ns, data })
    }

    /// Writes a record made by [`RunWriter::json_record`] for `topic`.
    pub fn write_json(&mut self, topic: Topic, record: &JsonRecord) -> Result<(), WriteError> {
        let count = self.counts.slot(topic);
        let sequence = *count;
        *count += 1;
        let channel = self.channels[index(topic)];
        self.write_bytes(channel, sequence, record.sim_time_ns, &record.data)
    }

    /// Writes a `/com` message ([`crate::com::com_message`]) at `sim_time_ns`.
    pub fn write_com(&mut self, sim_time_ns: u64, data: &[u8]) -> Result<(), WriteError> {
        let (channel, count) = self.com;
        self.com.1 += 1;
        self.write_bytes(channel, count, sim_time_ns, data)
    }

    /// Adds the Foxglove scene channels ([`crate::scene`]) of a run with frames.
    pub fn add_scene_channels(&mut self) -> Result<(), WriteError> {
        let mut ids = [0; 3];
        for (id, (channel, schema)) in ids.iter_mut().zip(scene_schemas()) {
            let schema_id = self
                .writer
                .add_schema(&schema.name, &schema.encoding, &schema.data)
                .map_err(|source| self.mcap_error(source))?;
            *id = self
                .writer
                .add_channel(schema_id, channel, &scene_encoding(), &BTreeMap::new())
                .map_err(|source| self.mcap_error(source))?;
        }
        self.scene = Some((ids, 0));
        Ok(())
    }

    /// Writes one frame's scene messages (the scene channels must be added).
    pub fn write_scene(&mut self, scene: &SceneMessages) -> Result<(), WriteError> {
        let Some((ids, frames)) = self.scene else {
            return Err(WriteError::NoSceneChannels {
                path: self.path.clone(),
            });
        };
        for (&channel, (_, data)) in ids.iter().zip(scene.by_channel()) {
            self.write_bytes(channel, frames, scene.sim_time_ns, data)?;
        }
        self.scene = Some((ids, frames + 1));
        Ok(())
    }

    /// Frames written so far.
    pub fn frames_written(&self) -> u64 {
        self.scene.map_or(0, |(_, frames)| frames)
    }

    fn write_bytes(
        &mut self,
        channel_id: u16,
        sequence: u64,
        sim_time_ns: u64,
        data: &[u8],
    ) -> Result<(), WriteError> {
        let header = MessageHeader {
            channel_id,
            // MCAP's sequence is 32 bits; it wraps after 4 billion messages.
            sequence: sequence as u32,
            log_time: sim_time_ns,
            publish_time: sim_time_ns,
        };
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(|source| self.mcap_error(source))?;
        self.unflushed = true;
        self.flush_if_due()
    }

    fn mcap_error(&self, source: McapError) -> WriteError {
        WriteError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    /// Ends the current chunk and flushes the file if messages were written and
    /// the flush interval has passed since the last flush.
    pub fn flush_if_due(&mut self) -> Result<(), WriteError> {
        if self.unflushed && Instant::now() >= self.last_flush + self.flush_interval {
            self.flush()?;
        }
        Ok(())
    }

    /// Ends the current chunk and flushes it to the file (to the OS, not to disk):
    /// every message written so far survives a crash of this process.
    pub fn flush(&mut self) -> Result<(), WriteError> {
        self.writer
            .flush()
            .map_err(|source| self.mcap_error(source))?;
        self.last_flush = Instant::now();
        self.unflushed = false;
        Ok(())
    }

    /// Writes the last chunk, the summary and the footer, flushes and syncs the
    /// file, and returns the counts.
    pub fn finish(mut self) -> Result<TopicCounts, WriteError> {
        self.writer
            .finish()
            .map_err(|source| self.mcap_error(source))?;
        let file = self
            .writer
            .into_inner()
            .into_inner()
            .map_err(|e| WriteError::Io {
                path: self.path.clone(),
                source: e.into_error(),
            })?;
        file.sync_all().map_err(|source| WriteError::Io {
            path: self.path,
            source,
        })?;
        Ok(self.counts)
    }

    fn io_error(&self, source: std::io::Error) -> WriteError {
        WriteError::Io {
            path: self.path.clone(),
            source,
        }
    }
}
