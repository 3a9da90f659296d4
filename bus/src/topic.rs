//! Topic names: `granhop/<run-id>/<topic>`, so parallel runs never collide.

use std::fmt;

/// The topics of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Topic {
    /// Robot state, sim → controller, recorder; one per control tick.
    State,
    /// Motor command, controller → sim, recorder; one per control tick.
    Command,
    /// Plan request, controller → planner.
    PlanRequest,
    /// Plan, planner → controller, recorder.
    Plan,
}

impl Topic {
    /// Every topic, in recording order.
    pub const ALL: [Topic; 4] = [
        Topic::State,
        Topic::Command,
        Topic::PlanRequest,
        Topic::Plan,
    ];

    /// The last path element.
    pub fn leaf(self) -> &'static str {
        match self {
            Topic::State => "state",
            Topic::Command => "command",
            Topic::PlanRequest => "plan_request",
            Topic::Plan => "plan",
        }
    }

    /// The topic whose [`Topic::leaf`] is `leaf`.
    pub fn from_leaf(leaf: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.leaf() == leaf)
    }

    /// The full service name for a run.
    pub fn service_name(self, run_id: &str) -> String {
        service_name(run_id, self.leaf())
    }
}

/// The service name of the topic `leaf` of the run `run_id`:
/// `granhop/<run-id>/<leaf>`.
pub fn service_name(run_id: &str, leaf: &str) -> String {
    format!("granhop/{run_id}/{leaf}")
}

impl fmt::Display for Topic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.leaf())
    }
}
