//! The sections of a run configuration. Defaults are the thesis's values.

use crate::dem::{BedSection, StepSection};
use granhop_dem::ContactLaw;
use granhop_model::HopperParams;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A whole run: every process reads the same file and uses its sections.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// What to run: hop count, seed.
    pub run: RunSection,
    /// The monopod.
    pub robot: HopperParams,
    /// The impact that starts the first hop.
    pub hop: HopSection,
    /// The world's ground (what the sim simulates).
    pub ground: GroundSection,
    /// The DEM bed (used when `ground.world = "dem"`).
    pub bed: BedSection,
    /// The DEM contact law (sphere–sphere, sphere–wall, sphere–foot).
    pub contact: ContactLaw,
    /// The DEM time step, neighbour skin and gravity.
    pub step: StepSection,
    /// How `ground.model = "calibrated"` is fitted (`granhop calibrate`).
    pub calibration: CalibrationSection,
    /// The planner's problem.
    pub planner: PlannerSection,
    /// The control laws and their gains.
    pub controller: ControllerSection,
    /// Control rate, physics step and the lockstep deadlines.
    pub timing: TimingSection,
    /// The recorder.
    pub recorder: RecorderSection,
    /// Particle frames for viewers and the recording.
    pub frames: FramesSection,
}

/// What to run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSection {
    /// Number of hops (default 1).
    pub hops: u32,
    /// Seed recorded with the run (the RFT world itself is deterministic).
    pub seed: u64,
    /// Longest simulated time before the run is stopped as failed, in s (default 30).
    pub max_sim_time_s: f64,
}

impl Default for RunSection {
    fn default() -> Self {
        Self {
            hops: 1,
            seed: 0,
            max_sim_time_s: 30.0,
        }
    }
}

/// The impact that starts the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HopSection {
    /// Impact velocity `V0` in m/s, ≤ 0 (thesis: 0 … −4; default −0.2).
    pub impact_velocity_mps: f64,
}

impl Default for HopSection {
    fn default() -> Self {
        Self {
            impact_velocity_mps: -0.2,
        }
    }
}

/// What the sim's ground is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GroundWorld {
    /// The unidirectional spring of the RFT (thesis Eq. 4.1), exact per step.
    #[default]
    Rft,
    /// The foot in a DEM bed of spheres (`[bed]`, `[contact]`, `[step]`).
    Dem,
}

/// Where the planner's ground model comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GroundModel {
    /// `k_g = alpha_z_n_per_cm3 · foot area` (thesis §4.1: 0.25 N/cm³).
    #[default]
    Thesis,
    /// α_z(0, π/2) of the RFT coefficient file `rft_coefficients`.
    RftFile,
    /// Fitted by `granhop calibrate` from intrusions and an extraction of
    /// this robot's foot in this run's bed (DEM world only; `granhop run`
    /// calibrates on demand and caches the fit).
    Calibrated,
}

/// The ground. The planner assumes the unidirectional spring `k_g` of
/// `model` (and the extraction drag `k_e` at lift-off); the sim simulates
/// it (`world = "rft"`) or a DEM bed (`world = "dem"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GroundSection {
    /// The sim's ground: `"rft"` (default) or `"dem"`.
    pub world: GroundWorld,
    /// The planner's ground model: `"thesis"` (default), `"rft-file"` or
    /// `"calibrated"`.
    pub model: GroundModel,
    /// `model = "calibrated"`: the fitted model (`calibration.toml` of
    /// `granhop calibrate`); `granhop run` sets it from its cache.
    pub calibration_file: Option<PathBuf>,
    /// `model = "thesis"` or `"rft-file"`: the extraction drag on a foot
    /// pulled up through the bed, N per m of depth (default 0: the thesis's
    /// ground lets go at once).
    pub extraction_stiffness_n_per_m: f64,
    /// DEM only: the foot's centre in x and y, m (default: the box's centre).
    pub foot_center_xy_m: Option<[f64; 2]>,
    /// `model = "thesis"`: stress gradient α_z(β = 0, γ = π/2) in N/cm³ (thesis: 0.25).
    pub alpha_z_n_per_cm3: f64,
    /// `model = "rft-file"`: the RFT coefficient file (thesis format);
    /// α_z(0, π/2) is taken from it. A relative path is relative to the config file.
    pub rft_coefficients: Option<PathBuf>,
    /// World only: the sim's ground is this many times as stiff as the ground the
    /// planner assumes (default 1; RFT world only).
    pub world_stiffness_scale: f64,
}

impl Default for GroundSection {
    fn default() -> Self {
        Self {
            world: GroundWorld::Rft,
            model: GroundModel::Thesis,
            calibration_file: None,
            extraction_stiffness_n_per_m: 0.0,
            foot_center_xy_m: None,
            alpha_z_n_per_cm3: 0.25,
            rft_coefficients: None,
            world_stiffness_scale: 1.0,
        }
    }
}

/// The ground calibration (`granhop calibrate`): the robot's foot, free to
/// move in z, loaded by a slowly rising force (the force the grains yield
/// at, over depth: `k_g`), then driven straight down into the run's settled bed at each
/// speed (the rate term) and pulled up once (the extraction drag), with the
/// forces fitted over depth (`docs/VALIDATION.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrationSection {
    /// How fast the load on the free foot rises, N/s (default 100: the
    /// demo's stance loads the ground at about that rate).
    pub load_rate_n_per_s: f64,
    /// Intrusion speeds at constant velocity, m/s: together the rate term of
    /// `F = k d + c v²` (default 0.1, 0.3, 1.0).
    pub speeds_mps: Vec<f64>,
    /// Extraction speed, m/s (default 0.3; the drag falls with speed: set the
    /// speed the lift-off reaches, as configs/demo.toml does).
    pub extraction_speed_mps: f64,
    /// The foot is driven until its bottom is this deep, m (default 0.08).
    pub final_depth_m: f64,
    /// Depths fitted over, m (default 0.005 … 0.07).
    pub fit_depth_m: [f64; 2],
    /// Forces are averaged over windows of this length, s (default 1e-3).
    pub sample_interval_s: f64,
    /// The bed seed calibrated on (default: `bed.seed`, the run's own bed;
    /// another seed calibrates on one bed and hops on another).
    pub bed_seed: Option<u64>,
    /// Depths of the foot under the rising load at which it is let go, m:
    /// pulled up as the lift-off pulls it, the bed's push as it lets go gives
    /// its unloading compliance (default 0.02, 0.035, 0.05: the demo's hops'
    /// depths; those deeper than `final_depth_m` are not reached, and skipped).
    pub release_depths_m: Vec<f64>,
    /// The foot's upward accelerations in those releases, m/s² (default 50,
    /// 150: about the lift-offs' range).
    pub release_accels_mps2: Vec<f64>,
}

impl Default for CalibrationSection {
    fn default() -> Self {
        Self {
            load_rate_n_per_s: 100.0,
            speeds_mps: vec![0.1, 0.3, 1.0],
            extraction_speed_mps: 0.3,
            final_depth_m: 0.08,
            fit_depth_m: [0.005, 0.07],
            sample_interval_s: 1e-3,
            bed_seed: None,
            release_depths_m: vec![0.02, 0.035, 0.05],
            release_accels_mps2: vec![50.0, 150.0],
        }
    }
}

/// The stance trajectory optimisation (thesis §4.3.1, `docs/PLANNER.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerSection {
    /// Stance duration `T_s` in s (thesis: 0.3).
    pub stance_duration_s: f64,
    /// Terminal foot depth `D` in m (< 0): the value, or the initial guess when optimised.
    pub terminal_foot_height_m: f64,
    /// Whether `D` is a decision variable (beyond the thesis) or fixed.
    pub optimise_terminal_foot_height: bool,
    /// Lift-off foot acceleration `a_f` in m/s² (> 0): the value, or the initial guess.
    pub lift_off_accel_mps2: f64,
    /// Whether `a_f` is a decision variable (beyond the thesis) or fixed.
    pub optimise_lift_off_accel: bool,
    /// Bounds on `D` when optimised, in m.
    pub terminal_foot_height_bounds_m: [f64; 2],
    /// Bounds on `a_f` when optimised, in m/s².
    pub lift_off_accel_bounds_mps2: [f64; 2],
    /// Robustness beyond the thesis: the foot must be at rest this long before `T_s`,
    /// so feedback acts on the CoM directly through a held foot, in s (default 0.03).
    pub rest_margin_s: f64,
    /// Robustness beyond the thesis: during that final rest, the holding force
    /// `u + m_f g` stays below `(1 − margin) k_g |D|`, leaving feedback this fraction
    /// of the ground's strength before the foot yields again (default 0.2).
    pub holding_force_margin: f64,
    /// Clearance kept from the stroke end stops in stance, m (default 0.02: a hop
    /// that starts up to a tick after touchdown must not reach the end stop).
    pub stroke_margin_m: f64,
    /// Points in stance where stroke, force and contact constraints are imposed.
    pub constraint_samples: u32,
    /// Largest constraint violation a plan may have, SI (m, m/s, N, s; default 1e-9).
    pub constraint_tolerance: f64,
    /// The SQP's evaluation limit for each start of the solver.
    pub max_evaluations: u32,
    /// The ground's depth under the foot (undisturbed surface to floor), m:
    /// the foot must stay `bed_floor_margin_m` above the floor (`D` is bounded
    /// so). `granhop run` sets it from the settled DEM bed; none: no bound.
    pub bed_depth_m: Option<f64>,
    /// Least clearance between the deepest foot and the floor, m (default 0.03).
    pub bed_floor_margin_m: f64,
}

impl Default for PlannerSection {
    fn default() -> Self {
        Self {
            stance_duration_s: 0.3,
            terminal_foot_height_m: -0.068,
            optimise_terminal_foot_height: true,
            lift_off_accel_mps2: 44.0,
            optimise_lift_off_accel: true,
            terminal_foot_height_bounds_m: [-0.4, -0.005],
            lift_off_accel_bounds_mps2: [5.0, 300.0],
            rest_margin_s: 0.03,
            stroke_margin_m: 0.02,
            holding_force_margin: 0.2,
            constraint_samples: 31,
            constraint_tolerance: 1e-9,
            max_evaluations: 2000,
            bed_depth_m: None,
            bed_floor_margin_m: 0.03,
        }
    }
}

/// Which stance control law runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ControllerMode {
    /// Open-loop feedforward: the planned `u(t)` only.
    #[serde(rename = "ff")]
    Feedforward,
    /// Feedforward plus PD on the centre of mass (thesis §4.3.2).
    #[serde(rename = "ff+fb")]
    FeedforwardFeedback,
}

impl ControllerMode {
    /// The mode's name in configs and tables: `"ff"` or `"ff+fb"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Feedforward => "ff",
            Self::FeedforwardFeedback => "ff+fb",
        }
    }
}

/// When the controller asks for a new plan.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReplanRule {
    /// At every hop's start, from the measured touchdown state (default).
    #[default]
    Touchdown,
    /// Once, for the nominal touchdown; every hop follows that plan (thesis).
    Once,
}

/// What starts the next hop.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HopRule {
    /// A landing touchdown after the lift-off (default; see
    /// `landing_max_com_velocity_mps` and `touchdown_timeout_s`).
    #[default]
    Touchdown,
    /// The plan's hop duration, whatever the foot does (thesis §4.5).
    FixedPeriod,
}

/// The stance feedback on the CoM.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ComFeedback {
    /// PD towards the planned CoM with `com_kp_n_per_m`, `com_kd_n_s_per_m`
    /// (default; thesis Fig. 4.5).
    #[default]
    Pd,
    /// Beyond the thesis: the constant force over the stance time left `T_r`
    /// that puts the CoM's height at the hop's end (thesis Eq. 4.11: `T_f`
    /// after the stance, in flight) onto the plan's,
    /// `M (e + ė (T_r + T_f)) / (T_r²/2 + T_r T_f)` with `e`, `ė` the CoM's
    /// height and velocity behind the plan. Where a PD, still closing its height error
    /// when the stance ends, leaves the CoM faster than planned (each mm/s of
    /// it `T_f` mm at the hop's end), this aims at what the hop is measured by,
    /// with forces small enough for the ground's strength.
    HopEnd,
}

/// The controller's laws and gains.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSection {
    /// `"ff"` or `"ff+fb"` (default).
    pub mode: ControllerMode,
    /// `"touchdown"` (default): a new plan at every hop's start from the
    /// measured state; `"once"`: the first plan for every hop (thesis).
    pub replan: ReplanRule,
    /// A new plan is taken into use this many ticks after the hop's start (≥ 1);
    /// one that has not arrived by then is counted as missed and the previous
    /// plan kept (in lockstep the controller waits for it instead).
    pub plan_deadline_ticks: u32,
    /// `"touchdown"` (default) or `"fixed-period"` (thesis §4.5).
    pub hop_rule: HopRule,
    /// The stance CoM feedback: `"pd"` (default, thesis) or `"hop-end"`.
    pub com_feedback: ComFeedback,
    /// Stance CoM PD: proportional gain in N/m.
    pub com_kp_n_per_m: f64,
    /// Stance CoM PD: derivative gain in N·s/m.
    pub com_kd_n_s_per_m: f64,
    /// The stance CoM PD acts only while the foot is held by the ground, i.e. its
    /// speed is below this, in m/s: a yielding foot cannot push the CoM, and pushing
    /// it only drives it deeper, irreversibly (default 1e-3).
    pub held_foot_speed_mps: f64,
    /// A touchdown after the lift-off starts the next hop only if the CoM
    /// rises no faster than this, m/s (default 0.05): a foot stopped in its
    /// hole while the robot still rises has not landed.
    pub landing_max_com_velocity_mps: f64,
    /// Without such a touchdown the next hop starts this long after the plan's
    /// hop duration, s (default 0.05).
    pub touchdown_timeout_s: f64,
    /// Flight PD on leg length `q_b − q_f`: proportional gain in N/m.
    pub leg_kp_n_per_m: f64,
    /// Flight PD on `q̇_b − q̇_f`: derivative gain in N·s/m.
    pub leg_kd_n_s_per_m: f64,
    /// Real time: state older than this (wall clock) puts the controller in
    /// safe mode, in s. Lockstep: after this long without state the controller
    /// says it is waiting (no time passes in the world between states).
    pub stale_state_timeout_s: f64,
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            mode: ControllerMode::FeedforwardFeedback,
            replan: ReplanRule::Touchdown,
            plan_deadline_ticks: 1,
            hop_rule: HopRule::Touchdown,
            com_feedback: ComFeedback::Pd,
            com_kp_n_per_m: 3000.0,
            com_kd_n_s_per_m: 150.0,
            held_foot_speed_mps: 1e-3,
            landing_max_com_velocity_mps: 0.05,
            touchdown_timeout_s: 0.05,
            leg_kp_n_per_m: 800.0,
            leg_kd_n_s_per_m: 20.0,
            stale_state_timeout_s: 0.5,
        }
    }
}

/// How the sim keeps time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ClockMode {
    /// Publish state(k), wait for command(k), step: deterministic
    /// (`docs/ARCHITECTURE.md`, Time: lockstep).
    Lockstep,
    /// Ticks paced to the wall clock; the newest valid command is held (zero-
    /// order hold); late and missing commands are counted, as a motor driver
    /// would (RFT ground only: the DEM world is slower than real time).
    RealTime,
}

/// What the sim applies when no valid command arrives in time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fallback {
    /// Motor off.
    ZeroForce,
    /// Keep the last applied force.
    Hold,
}

/// Control rate, physics step and deadlines.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimingSection {
    /// Control ticks per second (default 1000).
    pub control_rate_hz: f64,
    /// Physics step in s; the control period must be a whole multiple of it
    /// (default 1e-3: one step per tick; the RFT world is exact per step).
    pub physics_dt_s: f64,
    /// Clock mode: `lockstep` (default) or `real-time`.
    pub mode: ClockMode,
    /// Wall-clock deadline for the command of each tick, in s.
    pub tick_deadline_s: f64,
    /// Lockstep: wall-clock wait for a tick's command after which the sim
    /// publishes the tick's state again, in s, the wait doubling after each
    /// resend up to 1 s (default 0.05; keep it above the link's round trip).
    /// It recovers a state or command lost on a link that went down: Zenoh is
    /// reliable only while a link holds. Must be shorter than `tick_deadline_s`.
    pub state_resend_s: f64,
    /// Wall-clock wait for the first command and for all peers to connect, in s.
    pub startup_timeout_s: f64,
    /// Consecutive missed ticks after which the sim ends the run as failed.
    pub max_missed_ticks: u32,
    /// What the sim applies on a missed or rejected command.
    pub fallback: Fallback,
    /// Real-time mode: the CPU the sim process runs on (none: any).
    pub sim_cpu: Option<usize>,
    /// Real-time mode: the CPU the controller process runs on (none: any).
    pub controller_cpu: Option<usize>,
    /// Real-time mode: SCHED_FIFO priority (1–99) of sim and controller, 0 for
    /// the normal scheduler; needs CAP_SYS_NICE (else a warning, and normal).
    pub realtime_priority: u8,
}

impl Default for TimingSection {
    fn default() -> Self {
        Self {
            control_rate_hz: 1000.0,
            physics_dt_s: 1e-3,
            mode: ClockMode::Lockstep,
            tick_deadline_s: 0.25,
            state_resend_s: 0.05,
            startup_timeout_s: 20.0,
            max_missed_ticks: 4,
            fallback: Fallback::ZeroForce,
            sim_cpu: None,
            controller_cpu: None,
            realtime_priority: 0,
        }
    }
}

impl TimingSection {
    /// Control period in s.
    pub fn control_period_s(&self) -> f64 {
        1.0 / self.control_rate_hz
    }

    /// Control period in integer nanoseconds (sim time is kept in ns).
    pub fn control_period_ns(&self) -> u64 {
        (1e9 / self.control_rate_hz).round() as u64
    }

    /// Physics steps per control tick.
    pub fn substeps(&self) -> u32 {
        (self.control_period_s() / self.physics_dt_s).round() as u32
    }
}

/// The recorder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecorderSection {
    /// Longest time between MCAP chunk flushes, in s (default 1).
    pub flush_interval_s: f64,
}

impl Default for RecorderSection {
    fn default() -> Self {
        Self {
            flush_interval_s: 1.0,
        }
    }
}

/// Particle frames: every sphere with the foot and body, published by the sim
/// on the frame topic and written by the recorder as Foxglove scenes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FramesSection {
    /// Frames per second of sim time (0, the default: none). A frame is
    /// published at a control tick: the rate is at most `timing.control_rate_hz`.
    pub rate_hz: f64,
}

impl FramesSection {
    /// Whether frames are published.
    pub fn enabled(&self) -> bool {
        self.rate_hz > 0.0
    }

    /// Control ticks from one frame to the next, the rate rounded to whole
    /// ticks (`None`: no frames).
    pub fn ticks_per_frame(&self, control_rate_hz: f64) -> Option<u64> {
        self.enabled()
            .then(|| ((control_rate_hz / self.rate_hz).round() as u64).max(1))
    }
}
