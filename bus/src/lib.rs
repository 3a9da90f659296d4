//! The bus every granhop process shares: plain-data messages, topic names, the
//! shared QoS, the [`Transport`] trait family with its iceoryx2 and in-process
//! implementations, and the lockstep command gate.

pub mod iceoryx;
pub mod in_process;
pub mod lockstep;
pub mod messages;
mod schema;
pub mod topic;
pub mod transport;

pub use lockstep::{CommandGate, GateOutcome, RejectCounts, RejectReason};
pub use messages::*;
pub use schema::{JsonField, Schema};
pub use topic::Topic;
pub use transport::{BusError, Publish, Subscribe, Transport};
