//! The centre of mass, derived from each state with the run's masses and
//! recorded beside it on `/com` (JSON), so a viewer plots the CoM the thesis
//! plots (Fig. 4.6) without knowing the robot.

use granhop_bus::RobotState;
use granhop_model::HopperParams;
use serde_json::{json, Value};

/// The channel.
pub const COM_CHANNEL: &str = "/com";
/// Its message type.
pub const COM_TYPE: &str = "granhop.CenterOfMass";

/// The JSON schema of a `/com` message.
pub fn com_schema() -> Value {
    json!({
        "title": COM_TYPE,
        "type": "object",
        "properties": {
            "sim_time_ns": {"type": "integer", "description": "Sim time of the state, ns."},
            "com_height_m": {"type": ["number", "null"], "description": "CoM height above the undisturbed surface, m."},
            "com_velocity_mps": {"type": ["number", "null"], "description": "CoM velocity, m/s."}
        }
    })
}

/// The `/com` message of `state` for a robot of `params`, as JSON bytes.
pub fn com_message(state: &RobotState, params: &HopperParams) -> Vec<u8> {
    let (height, velocity) = state.centre_of_mass(params);
    let number = |v: f64| serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number);
    json!({
        "sim_time_ns": state.sim_time_ns,
        "com_height_m": number(height),
        "com_velocity_mps": number(velocity),
    })
    .to_string()
    .into_bytes()
}
