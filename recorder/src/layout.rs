//! What a recording looks like: the MCAP channel of each bus topic, its message
//! type and encodings, the metadata record's name, and per-topic counts.

use granhop_bus::{MotorCommand, Plan, PlanRequest, RobotState, Schema, Topic};

/// Name of the metadata record that describes the run.
pub const METADATA_NAME: &str = "granhop";
/// Message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";
/// Schema encoding of every schema.
pub const SCHEMA_ENCODING: &str = "jsonschema";

/// The MCAP channel topic of a bus topic: `/` and the topic's leaf, e.g. `/state`.
pub fn channel_topic(topic: Topic) -> String {
    format!("/{}", topic.leaf())
}

/// The message type recorded on `topic`.
pub fn type_name(topic: Topic) -> &'static str {
    match topic {
        Topic::State => RobotState::TYPE_NAME,
        Topic::Command => MotorCommand::TYPE_NAME,
        Topic::PlanRequest => PlanRequest::TYPE_NAME,
        Topic::Plan => Plan::TYPE_NAME,
    }
}

/// The JSON schema of the message type recorded on `topic`.
pub fn json_schema(topic: Topic) -> serde_json::Value {
    match topic {
        Topic::State => RobotState::json_schema(),
        Topic::Command => MotorCommand::json_schema(),
        Topic::PlanRequest => PlanRequest::json_schema(),
        Topic::Plan => Plan::json_schema(),
    }
}

/// Position of `topic` in [`Topic::ALL`].
pub(crate) fn index(topic: Topic) -> usize {
    match topic {
        Topic::State => 0,
        Topic::Command => 1,
        Topic::PlanRequest => 2,
        Topic::Plan => 3,
    }
}

/// Messages per topic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TopicCounts {
    /// Robot states.
    pub state: u64,
    /// Motor commands.
    pub command: u64,
    /// Plan requests.
    pub plan_request: u64,
    /// Plans.
    pub plan: u64,
}

impl TopicCounts {
    /// The count of `topic`.
    pub fn get(&self, topic: Topic) -> u64 {
        match topic {
            Topic::State => self.state,
            Topic::Command => self.command,
            Topic::PlanRequest => self.plan_request,
            Topic::Plan => self.plan,
        }
    }

    pub(crate) fn slot(&mut self, topic: Topic) -> &mut u64 {
        match topic {
            Topic::State => &mut self.state,
            Topic::Command => &mut self.command,
            Topic::PlanRequest => &mut self.plan_request,
            Topic::Plan => &mut self.plan,
        }
    }

    /// Messages on all topics.
    pub fn total(&self) -> u64 {
        self.state + self.command + self.plan_request + self.plan
    }
}
