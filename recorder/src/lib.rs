//! MCAP recording of every topic and the recorder process.
//!
//! - [`layout`]: what a recording holds: a JSON channel per topic with its JSON
//!   schema, the `granhop` metadata record, [`TopicCounts`].
//! - [`mcap_writer`]: [`RunWriter`], one zstd-chunked MCAP file per run, sim time
//!   as the timeline, chunks flushed on an interval.
//! - [`reader`]: [`read_run`], the recording back as bus messages, tolerating a
//!   file whose recorder was killed.
//! - [`process`]: [`process::run`], the recorder's loop over a [`granhop_bus::Transport`].
//! - [`replay`]: a recording published on the bus again with its timing.
//! - [`gaps`]: [`gaps::SeqGaps`], the states a recording misses.
//! - [`com`]: the centre of mass of each state, recorded on `/com`.
//! - [`scene`]: particle frames as Foxglove scenes (point cloud, cubes, transforms).
//! - [`scene_reader`]: the frames back from a recording, for pictures.
//! - [`live`]: [`live::LiveView`], the recorded topics served over the Foxglove
//!   WebSocket protocol while the run goes on.

pub mod com;
pub mod gaps;
pub mod layout;
pub mod live;
pub mod mcap_writer;
pub mod process;
pub mod reader;
pub mod record_lengths;
pub mod replay;
pub mod scene;
pub mod scene_reader;

pub use layout::TopicCounts;
pub use mcap_writer::{JsonRecord, RunInfo, RunWriter, WriteError};
pub use process::{RecordSummary, StopReason};
pub use reader::{read_run, ReadError, RunRecord};
