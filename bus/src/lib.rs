//! The bus every granhop process shares: plain-data messages, topic names, the
//! shared QoS, the [`Transport`] trait family with its iceoryx2 (shared memory),
//! Zenoh (network, with the [`wire`] byte form) and in-process implementations,
//! and the command gate.

pub mod any_bus;
pub mod any_frames;
pub mod bridge;
pub mod command_gate;
pub mod frames;
pub mod iceoryx;
pub mod iceoryx_frames;
pub mod in_process;
pub mod latency;
pub mod messages;
pub mod plan_check;
pub mod resend;
mod robot_model;
mod schema;
pub mod slow_subscribers;
pub mod topic;
pub mod transport;
pub mod wire;
pub mod zenoh_bus;
pub mod zenoh_config;
pub mod zenoh_frames;

pub use any_bus::AnyBus;
pub use command_gate::{
    Admission, AdmissionRule, CommandGate, RejectCounts, RejectReason, Timeliness,
};
pub use frames::{FrameTransport, PublishFrame, SubscribeFrame};
pub use messages::*;
pub use plan_check::{PlanExpectation, PlanFault};
pub use schema::{JsonField, Schema};
pub use topic::Topic;
pub use transport::{BusError, Publish, Subscribe, Transport};
pub use wire::WIRE_VERSION;
