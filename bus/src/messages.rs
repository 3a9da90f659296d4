//! The messages: `#[repr(C)]` plain data with fixed-size fields only, each with
//! `seq` and `sim_time_ns`, shared by every process. Explicit type names keep
//! Python/C++ peers and future wire formats independent of crate paths.

// SAFETY: the only unsafe code here is what `#[derive(ZeroCopySend)]` generates:
// an `unsafe impl` asserting that each message is self-contained plain data. Every
// field is a number or a fixed array of numbers (no pointers, no heap), and the
// derive checks each field's type implements `ZeroCopySend`.
#![allow(unsafe_code)]

use crate::schema::{object_schema, JsonField, Schema};
use crate::wire::{Wire, WireField};
use iceoryx2::prelude::ZeroCopySend;
use serde_json::{Map, Value};

/// Most samples a plan carries (stance plus lift-off at the control rate).
pub const MAX_PLAN_SAMPLES: usize = 1024;

/// Defines a bus message: the struct (with the derives every message needs) and its
/// [`Schema`] from the same field list.
macro_rules! bus_message {
    (
        $(#[doc = $doc:literal])*
        #[type_name($type_name:literal)]
        #[wire_id($wire_id:literal)]
        pub struct $name:ident {
            $( $(#[doc = $field_doc:literal])* pub $field:ident : $ty:ty, )*
        }
    ) => {
        $(#[doc = $doc])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
        #[type_name($type_name)]
        pub struct $name {
            $( $(#[doc = $field_doc])* pub $field: $ty, )*
        }

        impl Schema for $name {
            const TYPE_NAME: &'static str = $type_name;

            fn json_schema() -> Value {
                object_schema($type_name, &[
                    $( (stringify!($field), <$ty as JsonField>::schema(), concat!($($field_doc),*)), )*
                ])
            }

            fn to_json(&self) -> Value {
                let mut object = Map::new();
                $( object.insert(stringify!($field).into(), JsonField::to_json(&self.$field)); )*
                Value::Object(object)
            }

            fn from_json(value: &Value) -> Option<Self> {
                Some(Self {
                    $( $field: JsonField::from_json(value.get(stringify!($field))?)?, )*
                })
            }
        }

        impl Wire for $name {
            const TYPE_ID: u16 = $wire_id;
            const PAYLOAD_LEN: usize = 0 $( + <$ty as WireField>::LEN )*;

            fn put_payload(&self, out: &mut Vec<u8>) {
                $( WireField::put(&self.$field, out); )*
            }

            fn take_payload(bytes: &[u8]) -> Self {
                let mut at = 0;
                $(
                    let $field = <$ty as WireField>::take(&bytes[at..]);
                    at += <$ty as WireField>::LEN;
                )*
                debug_assert_eq!(at, Self::PAYLOAD_LEN);
                Self { $( $field, )* }
            }

            fn same_payload(&self, other: &Self) -> bool {
                true $( && WireField::same_bits(&self.$field, &other.$field) )*
            }
        }
    };
}

bus_message! {
    /// The robot's measured state after tick `seq`, published by the sim.
    #[type_name("granhop.RobotState")]
    #[wire_id(1)]
    pub struct RobotState {
        /// Tick index, from 0.
        pub seq: u64,
        /// Sim time of this state, ns.
        pub sim_time_ns: u64,
        /// Body height q_b above the undisturbed surface, m.
        pub body_height_m: f64,
        /// Foot height q_f (negative below the surface), m.
        pub foot_height_m: f64,
        /// Body velocity, m/s.
        pub body_velocity_mps: f64,
        /// Foot velocity, m/s.
        pub foot_velocity_mps: f64,
        /// Mean ground force on the foot over the last tick, N (upward positive).
        pub ground_force_n: f64,
        /// Motor force applied during the last tick, N (positive pushes apart).
        pub applied_force_n: f64,
        /// Sim time of the latest touchdown, ns (the run starts at touchdown 0).
        pub touchdown_time_ns: u64,
        /// Foot height at the latest touchdown, m: where the ground met the foot
        /// (0 on the RFT ground; on a DEM bed the grains' height there).
        pub touchdown_foot_height_m: f64,
        /// Touchdowns so far, counting the initial impact.
        pub touchdown_count: u32,
        /// Ticks whose command missed the deadline (fallback applied).
        pub missed_commands: u32,
        /// Commands refused by validation (see the sim's reject counts).
        pub rejected_commands: u32,
        /// Ground phase: 0 flight, 1 yielding, 2 static.
        pub ground_phase: u8,
        /// 1 while the fallback force is applied instead of a command.
        pub fallback_active: u8,
        /// Run status: 0 running, 1 finished, 2 failed.
        pub run_status: u8,
        /// Failure reason when failed: 0 none, 1 controller silent, 2 stroke limit, 3 time limit, 4 terminated, 5 physics error.
        pub failure: u8,
    }
}

bus_message! {
    /// The controller's motor command answering state `seq`.
    #[type_name("granhop.MotorCommand")]
    #[wire_id(2)]
    pub struct MotorCommand {
        /// The `seq` of the state this command answers.
        pub seq: u64,
        /// The `sim_time_ns` of that state.
        pub sim_time_ns: u64,
        /// Motor force to apply over the next tick, N (positive pushes apart).
        pub force_n: f64,
        /// Feedforward part of the force, N.
        pub feedforward_n: f64,
        /// Feedback part of the force, N.
        pub feedback_n: f64,
        /// The `seq` of the plan this command follows.
        pub plan_seq: u64,
        /// Hop index, from 0.
        pub hop_index: u32,
        /// Re-plans that missed their deadline so far (the previous plan kept).
        pub missed_plans: u32,
        /// Ticks on which the controller answered later than its control period,
        /// in real-time mode; 0 in lockstep, where the sim waits for
        /// every command and payloads must not depend on wall time (the
        /// controller logs its late ticks instead).
        pub late_ticks: u32,
        /// Control phase: 0 waiting for a plan, 1 stance, 2 lift-off, 3 flight, 4 safe mode.
        pub control_phase: u8,
        /// 1 once the configured hops are complete: the sim ends the run.
        pub run_complete: u8,
    }
}

bus_message! {
    /// A request for a stance plan, controller → planner.
    #[type_name("granhop.PlanRequest")]
    #[wire_id(3)]
    pub struct PlanRequest {
        /// Request number.
        pub seq: u64,
        /// Sim time of the request, ns.
        pub sim_time_ns: u64,
        /// Impact velocity V0 of the periodic hop to return to, m/s (≤ 0).
        pub impact_velocity_mps: f64,
        /// Body height at the stance's first tick, m.
        pub body_height_m: f64,
        /// Foot height at the stance's first tick, m.
        pub foot_height_m: f64,
        /// Body velocity at the stance's first tick, m/s.
        pub body_velocity_mps: f64,
        /// Foot velocity at the stance's first tick, m/s.
        pub foot_velocity_mps: f64,
        /// Height where the foot touched the ground, m.
        pub surface_height_m: f64,
        /// The hop the plan is for, from 0.
        pub hop_index: u32,
    }
}

bus_message! {
    /// A stance plan and the lift-off that follows it (thesis §4.3.1).
    #[type_name("granhop.Plan")]
    #[wire_id(4)]
    pub struct Plan {
        /// Plan number.
        pub seq: u64,
        /// Sim time of the request answered, ns.
        pub sim_time_ns: u64,
        /// The `seq` of the request answered.
        pub request_seq: u64,
        /// Solver status: 0 solved, 1 infeasible (no plan meets the constraints), 2 solver failure, 3 request refused.
        pub status: u8,
        /// Stance motor force u(t) = sum c_i t^i, t in s from touchdown, N.
        pub u_coefficients: [f64; 5],
        /// Stance duration T_s, s.
        pub stance_duration_s: f64,
        /// Constant lift-off motor force, N.
        pub lift_off_force_n: f64,
        /// Lift-off duration, s.
        pub lift_off_duration_s: f64,
        /// Touchdown to next touchdown, s.
        pub hop_duration_s: f64,
        /// Cost: integral of u^2 over stance and lift-off, N^2 s.
        pub cost_n2_s: f64,
        /// Largest constraint violation of the plan (m, m/s or N).
        pub max_violation: f64,
        /// Terminal foot height D, m.
        pub terminal_foot_height_m: f64,
        /// Terminal body height C, m.
        pub terminal_body_height_m: f64,
        /// Terminal body velocity E, m/s.
        pub terminal_body_velocity_mps: f64,
        /// Lift-off foot acceleration a_f, m/s^2.
        pub lift_off_accel_mps2: f64,
        /// Ground stiffness the plan assumes, N/m.
        pub ground_stiffness_n_per_m: f64,
        /// Body mass, kg.
        pub body_mass_kg: f64,
        /// Foot mass, kg.
        pub foot_mass_kg: f64,
        /// Impact velocity V0, m/s.
        pub impact_velocity_mps: f64,
        /// Body height at the stance's first tick q_b0, m.
        pub touchdown_body_height_m: f64,
        /// Foot height at the stance's first tick, m.
        pub touchdown_foot_height_m: f64,
        /// Body velocity at the stance's first tick, m/s.
        pub touchdown_body_velocity_mps: f64,
        /// Foot velocity at the stance's first tick, m/s.
        pub touchdown_foot_velocity_mps: f64,
        /// Height where the foot touched the ground, m (the plan's spring acts below it).
        pub surface_height_m: f64,
        /// Extraction resistance the lift-off assumes, N per m of depth.
        pub extraction_stiffness_n_per_m: f64,
        /// The grains' force on the resting foot at the stance's end, N (the bed
        /// pushes it back as the leg pulls).
        pub held_force_n: f64,
        /// The bed's unloading compliance 1/k_u the lift-off assumes, m/N (0: rigid).
        pub unloading_compliance_m_per_n: f64,
        /// Period of the samples below, s.
        pub sample_period_s: f64,
        /// Samples used (stance and lift-off), at most 1024.
        pub sample_count: u32,
        /// Desired CoM height at each sample, m.
        pub com_height_m: [f64; MAX_PLAN_SAMPLES],
        /// Desired CoM velocity at each sample, m/s.
        pub com_velocity_mps: [f64; MAX_PLAN_SAMPLES],
        /// Desired body height at each sample, m.
        pub body_height_m: [f64; MAX_PLAN_SAMPLES],
        /// Desired foot height at each sample, m.
        pub foot_height_m: [f64; MAX_PLAN_SAMPLES],
        /// Planned motor force (mean over each sample period), N.
        pub motor_force_n: [f64; MAX_PLAN_SAMPLES],
    }
}

impl MotorCommand {
    /// The answer to the state `(seq, sim_time_ns)` that applies no force:
    /// waiting for a plan, no plan, hop 0, nothing missed or late. Fill in
    /// what differs.
    pub fn waiting(seq: u64, sim_time_ns: u64) -> Self {
        Self {
            seq,
            sim_time_ns,
            force_n: 0.0,
            feedforward_n: 0.0,
            feedback_n: 0.0,
            plan_seq: 0,
            hop_index: 0,
            missed_plans: 0,
            late_ticks: 0,
            control_phase: control_phase::WAITING,
            run_complete: 0,
        }
    }
}

impl Plan {
    /// Solver status of a plan that meets all its constraints.
    pub const SOLVED: u8 = 0;
    /// Solver status when no plan meets the constraints.
    pub const INFEASIBLE: u8 = 1;
    /// Solver status when the solver itself failed.
    pub const SOLVER_FAILURE: u8 = 2;
    /// Status of the answer to a request the planner refused (e.g. V0 > 0 or NaN).
    pub const REFUSED: u8 = 3;

    /// A plan with every field zero (for filling in).
    pub fn zeroed() -> Self {
        Self {
            seq: 0,
            sim_time_ns: 0,
            request_seq: 0,
            status: Self::SOLVER_FAILURE,
            u_coefficients: [0.0; 5],
            stance_duration_s: 0.0,
            lift_off_force_n: 0.0,
            lift_off_duration_s: 0.0,
            hop_duration_s: 0.0,
            cost_n2_s: 0.0,
            max_violation: 0.0,
            terminal_foot_height_m: 0.0,
            terminal_body_height_m: 0.0,
            terminal_body_velocity_mps: 0.0,
            lift_off_accel_mps2: 0.0,
            ground_stiffness_n_per_m: 0.0,
            body_mass_kg: 0.0,
            foot_mass_kg: 0.0,
            impact_velocity_mps: 0.0,
            touchdown_body_height_m: 0.0,
            touchdown_foot_height_m: 0.0,
            touchdown_body_velocity_mps: 0.0,
            touchdown_foot_velocity_mps: 0.0,
            surface_height_m: 0.0,
            extraction_stiffness_n_per_m: 0.0,
            held_force_n: 0.0,
            unloading_compliance_m_per_n: 0.0,
            sample_period_s: 0.0,
            sample_count: 0,
            com_height_m: [0.0; MAX_PLAN_SAMPLES],
            com_velocity_mps: [0.0; MAX_PLAN_SAMPLES],
            body_height_m: [0.0; MAX_PLAN_SAMPLES],
            foot_height_m: [0.0; MAX_PLAN_SAMPLES],
            motor_force_n: [0.0; MAX_PLAN_SAMPLES],
        }
    }
}

/// Run status codes in [`RobotState::run_status`].
pub mod run_status {
    /// Running.
    pub const RUNNING: u8 = 0;
    /// Finished: the controller reported its hops complete.
    pub const FINISHED: u8 = 1;
    /// Failed: see [`super::RobotState::failure`].
    pub const FAILED: u8 = 2;
}

/// Failure codes in [`RobotState::failure`].
pub mod failure {
    /// No failure.
    pub const NONE: u8 = 0;
    /// The controller missed too many deadlines.
    pub const CONTROLLER_SILENT: u8 = 1;
    /// The leg reached a stroke end stop.
    pub const STROKE_LIMIT: u8 = 2;
    /// The run reached `run.max_sim_time_s`.
    pub const TIME_LIMIT: u8 = 3;
    /// The sim was asked to stop (SIGTERM/SIGINT).
    pub const TERMINATED: u8 = 4;
    /// The physics step failed (non-finite state, Zeno, an escaped grain).
    pub const PHYSICS: u8 = 5;
    /// The foot came within three sphere diameters of the DEM bed's floor.
    pub const BED_TOO_SHALLOW: u8 = 6;
    /// Real time: the sim itself fell `timing.max_missed_ticks` ticks behind
    /// the wall clock (it was stopped or starved of CPU), so the ticks it
    /// missed are its own, not the controller's.
    pub const SIM_BEHIND: u8 = 7;

    /// A short name for a failure code.
    pub fn name(code: u8) -> &'static str {
        match code {
            NONE => "none",
            CONTROLLER_SILENT => "controller silent",
            STROKE_LIMIT => "stroke limit",
            TIME_LIMIT => "time limit",
            TERMINATED => "terminated",
            PHYSICS => "physics error",
            BED_TOO_SHALLOW => "bed too shallow",
            SIM_BEHIND => "sim behind real time",
            _ => "unknown",
        }
    }
}

/// Control phase codes in [`MotorCommand::control_phase`].
pub mod control_phase {
    /// Waiting for a plan (motor off).
    pub const WAITING: u8 = 0;
    /// Stance: feedforward (plus feedback).
    pub const STANCE: u8 = 1;
    /// Lift-off: constant force.
    pub const LIFT_OFF: u8 = 2;
    /// Flight: PD on leg length.
    pub const FLIGHT: u8 = 3;
    /// Safe mode: motor off because state went stale.
    pub const SAFE: u8 = 4;
}

bus_message! {
    /// The header of a particle frame ([`crate::frames`]): which tick it shows,
    /// and where the foot and body are. The spheres follow it in the same
    /// shared-memory sample (a slice of [`Sphere`]).
    #[type_name("granhop.FrameHeader")]
    #[wire_id(5)]
    pub struct FrameHeader {
        /// Frame number, from 0.
        pub seq: u64,
        /// Sim time of the frame, ns.
        pub sim_time_ns: u64,
        /// Wall clock (Unix time) when the port sent the frame, ns: a subscriber
        /// on the same machine reads the frame's age from it. Set by the port.
        pub sent_unix_ns: u64,
        /// Spheres in the frame.
        pub sphere_count: u64,
        /// Foot centre in the bed's frame (x, y, z), m.
        pub foot_center_m: [f64; 3],
        /// Foot box size along x, y, z, m.
        pub foot_size_m: [f64; 3],
        /// Body centre in the bed's frame, m (the body is a point mass).
        pub body_center_m: [f64; 3],
        /// Height of the undisturbed surface in the bed's frame, m (the state's
        /// heights are above it).
        pub surface_z_m: f64,
    }
}

/// The shared-memory user header needs a default: every field zero.
impl Default for FrameHeader {
    fn default() -> Self {
        Self {
            seq: 0,
            sim_time_ns: 0,
            sent_unix_ns: 0,
            sphere_count: 0,
            foot_center_m: [0.0; 3],
            foot_size_m: [0.0; 3],
            body_center_m: [0.0; 3],
            surface_z_m: 0.0,
        }
    }
}

/// One sphere of a particle frame, in the bed's frame: single precision, as a
/// viewer draws it (20 bytes; a 95,700-sphere bed is a 1.9 MB frame).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("granhop.Sphere")]
pub struct Sphere {
    /// Centre (x, y, z), m.
    pub position_m: [f32; 3],
    /// Radius, m.
    pub radius_m: f32,
    /// Speed |v|, m/s.
    pub speed_mps: f32,
}

impl Sphere {
    /// Bytes of [`Sphere::to_le_bytes`].
    pub const BYTES: usize = 20;

    /// Position, radius and speed, little-endian `f32`s in that order (the
    /// wire form and the recorded point cloud's point).
    pub fn to_le_bytes(&self) -> [u8; Self::BYTES] {
        let [x, y, z] = self.position_m;
        let mut out = [0; Self::BYTES];
        for (slot, v) in out
            .chunks_exact_mut(4)
            .zip([x, y, z, self.radius_m, self.speed_mps])
        {
            slot.copy_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// The sphere of [`Sphere::to_le_bytes`] (the first [`Sphere::BYTES`]
    /// of `bytes`, which the caller has checked are there).
    pub fn from_le_bytes(bytes: &[u8]) -> Self {
        let f = |i: usize| f32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        Self {
            position_m: [f(0), f(4), f(8)],
            radius_m: f(12),
            speed_mps: f(16),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_round_trip_keeps_every_field() {
        let mut plan = Plan::zeroed();
        plan.u_coefficients = [1.0, -2.0, 3.5, 0.0, 1e-9];
        plan.sample_count = 3;
        plan.com_height_m[2] = 0.125;
        let back = Plan::from_json(&plan.to_json()).expect("decodes");
        assert_eq!(back, plan);
        let schema = Plan::json_schema();
        assert_eq!(schema["title"], "granhop.Plan");
        assert_eq!(schema["properties"]["u_coefficients"]["type"], "array");
    }

    #[test]
    fn nan_is_written_as_null_and_read_back_as_nan() {
        let cmd = MotorCommand {
            force_n: f64::NAN,
            control_phase: 1,
            ..MotorCommand::waiting(1, 2)
        };
        let json = cmd.to_json();
        assert!(json["force_n"].is_null());
        assert!(MotorCommand::from_json(&json)
            .expect("decodes")
            .force_n
            .is_nan());
    }
}
