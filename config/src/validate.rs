//! Range checks on a parsed configuration.

use crate::{ClockMode, ConfigError, GroundModel, GroundWorld, RunConfig};
use granhop_model::{CalibratedGround, GroundSpring, RftModel};

/// The error for `field` holding `value`, and why it is refused.
pub fn invalid(
    field: &'static str,
    value: impl ToString,
    reason: impl Into<String>,
) -> ConfigError {
    ConfigError::Invalid {
        field,
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// `value` must lie in `[lo, hi]`.
pub fn within(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(invalid(field, value, format!("must be in [{lo}, {hi}]")))
    }
}

/// `value` must be finite and strictly positive.
pub fn positive(field: &'static str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, value, "must be a finite number > 0"))
    }
}

/// Longest duration a time setting may have, in s (a day): longer ones are
/// mistakes, and would overflow clocks.
const MAX_DURATION_S: f64 = 86_400.0;

/// A duration: finite, > 0 and at most [`MAX_DURATION_S`].
pub fn duration(field: &'static str, value: f64) -> Result<(), ConfigError> {
    positive(field, value)?;
    if value > MAX_DURATION_S {
        return Err(invalid(
            field,
            value,
            format!("must be at most {MAX_DURATION_S} s"),
        ));
    }
    Ok(())
}

/// `value` must be finite and ≥ 0.
pub fn non_negative(field: &'static str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, value, "must be a finite number >= 0"))
    }
}

/// Whether `a / b` is a whole number (to 1e-9 relative).
pub fn is_multiple(a: f64, b: f64) -> bool {
    let ratio = a / b;
    ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() < 1e-9 * ratio.max(1.0)
}

impl RunConfig {
    /// Checks every value; the error names the first bad field and its value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_robot()?;
        self.validate_timing()?;
        self.validate_planner()?;
        self.validate_rest()?;
        self.validate_dem_ground()
    }

    fn validate_robot(&self) -> Result<(), ConfigError> {
        let r = &self.robot;
        positive("robot.body_mass_kg", r.body_mass_kg)?;
        positive("robot.foot_mass_kg", r.foot_mass_kg)?;
        positive("robot.foot_width_m", r.foot_width_m)?;
        positive("robot.foot_length_m", r.foot_length_m)?;
        non_negative("robot.stroke_min_m", r.stroke_min_m)?;
        positive("robot.stroke_max_m", r.stroke_max_m)?;
        positive("robot.motor_force_limit_n", r.motor_force_limit_n)?;
        positive("robot.gravity_mps2", r.gravity_mps2)?;
        if !(r.leg_length_m > r.stroke_min_m && r.leg_length_m < r.stroke_max_m) {
            return Err(invalid(
                "robot.leg_length_m",
                r.leg_length_m,
                format!(
                    "must lie strictly inside the stroke ({}, {}) m",
                    r.stroke_min_m, r.stroke_max_m
                ),
            ));
        }
        Ok(())
    }

    fn validate_timing(&self) -> Result<(), ConfigError> {
        let t = &self.timing;
        positive("timing.control_rate_hz", t.control_rate_hz)?;
        if t.control_rate_hz > 100_000.0 {
            return Err(invalid(
                "timing.control_rate_hz",
                t.control_rate_hz,
                "must be <= 100000",
            ));
        }
        // Sim time is kept in integer nanoseconds: the period must be a whole number of them.
        let period_ns = 1e9 / t.control_rate_hz;
        if (period_ns - period_ns.round()).abs() > 1e-6 {
            return Err(invalid(
                "timing.control_rate_hz",
                t.control_rate_hz,
                "the control period must be a whole number of nanoseconds (e.g. 1000, 500, 2000 Hz)",
            ));
        }
        positive("timing.physics_dt_s", t.physics_dt_s)?;
        if !is_multiple(t.control_period_s(), t.physics_dt_s) {
            return Err(invalid(
                "timing.physics_dt_s",
                t.physics_dt_s,
                format!(
                    "the control period {} s must be a whole multiple of the physics step",
                    t.control_period_s()
                ),
            ));
        }
        if t.substeps() > 100_000 {
            return Err(invalid(
                "timing.physics_dt_s",
                t.physics_dt_s,
                "more than 100000 physics steps per tick",
            ));
        }
        duration("timing.tick_deadline_s", t.tick_deadline_s)?;
        duration("timing.state_resend_s", t.state_resend_s)?;
        if t.mode == ClockMode::Lockstep && t.state_resend_s >= t.tick_deadline_s {
            return Err(invalid(
                "timing.state_resend_s",
                t.state_resend_s,
                format!(
                    "must be shorter than timing.tick_deadline_s ({} s), or a lost state is never sent again in time",
                    t.tick_deadline_s
                ),
            ));
        }
        duration("timing.startup_timeout_s", t.startup_timeout_s)?;
        if t.max_missed_ticks == 0 {
            return Err(invalid("timing.max_missed_ticks", 0, "must be >= 1"));
        }
        if t.realtime_priority > 99 {
            return Err(invalid(
                "timing.realtime_priority",
                t.realtime_priority,
                "must be 0 (normal scheduling) or a SCHED_FIFO priority 1..=99",
            ));
        }
        let cpus = std::thread::available_parallelism().map_or(1, usize::from);
        for (field, cpu) in [
            ("timing.sim_cpu", t.sim_cpu),
            ("timing.controller_cpu", t.controller_cpu),
        ] {
            if let Some(cpu) = cpu.filter(|&c| c >= cpus) {
                return Err(invalid(
                    field,
                    cpu,
                    format!("this machine has CPUs 0..={}", cpus - 1),
                ));
            }
        }
        if t.mode == ClockMode::RealTime && self.ground.world == GroundWorld::Dem {
            return Err(invalid(
                "timing.mode",
                "real-time",
                "the DEM world runs slower than real time; use lockstep, or ground.world = \"rft\"",
            ));
        }
        Ok(())
    }

    fn validate_planner(&self) -> Result<(), ConfigError> {
        let p = &self.planner;
        positive("planner.stance_duration_s", p.stance_duration_s)?;
        if !is_multiple(p.stance_duration_s, self.timing.control_period_s()) {
            return Err(invalid(
                "planner.stance_duration_s",
                p.stance_duration_s,
                format!(
                    "must be a whole multiple of the control period {} s",
                    self.timing.control_period_s()
                ),
            ));
        }
        let [d_lo, d_hi] = p.terminal_foot_height_bounds_m;
        if !(d_lo.is_finite() && d_lo < d_hi && d_hi < 0.0) {
            return Err(invalid(
                "planner.terminal_foot_height_bounds_m",
                format!("[{d_lo}, {d_hi}]"),
                "must be finite, ordered and below the surface (< 0)",
            ));
        }
        let d = p.terminal_foot_height_m;
        if !(d.is_finite() && d >= d_lo && d <= d_hi) {
            return Err(invalid(
                "planner.terminal_foot_height_m",
                d,
                format!("must lie in the bounds [{d_lo}, {d_hi}] m"),
            ));
        }
        let [a_lo, a_hi] = p.lift_off_accel_bounds_mps2;
        if !(a_lo.is_finite() && a_hi.is_finite() && 0.0 < a_lo && a_lo < a_hi) {
            return Err(invalid(
                "planner.lift_off_accel_bounds_mps2",
                format!("[{a_lo}, {a_hi}]"),
                "must be finite, ordered and > 0",
            ));
        }
        let a = p.lift_off_accel_mps2;
        if !(a.is_finite() && a >= a_lo && a <= a_hi) {
            return Err(invalid(
                "planner.lift_off_accel_mps2",
                a,
                format!("must lie in the bounds [{a_lo}, {a_hi}] m/s^2"),
            ));
        }
        if !(p.rest_margin_s.is_finite()
            && p.rest_margin_s >= 0.0
            && p.rest_margin_s < p.stance_duration_s)
        {
            return Err(invalid(
                "planner.rest_margin_s",
                p.rest_margin_s,
                "must be >= 0 and shorter than the stance",
            ));
        }
        if !(p.stroke_margin_m.is_finite() && p.stroke_margin_m >= 0.0) {
            return Err(invalid(
                "planner.stroke_margin_m",
                p.stroke_margin_m,
                "must be a finite number >= 0",
            ));
        }
        if !(p.holding_force_margin.is_finite() && (0.0..1.0).contains(&p.holding_force_margin)) {
            return Err(invalid(
                "planner.holding_force_margin",
                p.holding_force_margin,
                "must be in [0, 1)",
            ));
        }
        if p.stance_duration_s * self.timing.control_rate_hz > 1000.0 + 1e-9 {
            return Err(invalid(
                "planner.stance_duration_s",
                p.stance_duration_s,
                "at most 1000 control ticks fit in a plan message: shorten the stance or lower the control rate",
            ));
        }
        if !(2..=1000).contains(&p.constraint_samples) {
            return Err(invalid(
                "planner.constraint_samples",
                p.constraint_samples,
                "must be in 2..=1000",
            ));
        }
        positive("planner.constraint_tolerance", p.constraint_tolerance)?;
        if p.max_evaluations == 0 {
            return Err(invalid("planner.max_evaluations", 0, "must be >= 1"));
        }
        Ok(())
    }

    fn validate_rest(&self) -> Result<(), ConfigError> {
        let v0 = self.hop.impact_velocity_mps;
        if !(v0.is_finite() && (-20.0..=0.0).contains(&v0)) {
            return Err(invalid(
                "hop.impact_velocity_mps",
                v0,
                "must be in [-20, 0] m/s (the foot moves down at impact)",
            ));
        }
        positive("ground.alpha_z_n_per_cm3", self.ground.alpha_z_n_per_cm3)?;
        non_negative(
            "ground.extraction_stiffness_n_per_m",
            self.ground.extraction_stiffness_n_per_m,
        )?;
        if let Some(path) = &self.ground.rft_coefficients {
            if self.ground.model != GroundModel::RftFile {
                return Err(invalid(
                    "ground.rft_coefficients",
                    path.display(),
                    "is used only with ground.model = \"rft-file\"",
                ));
            }
        }
        if self.ground.model == GroundModel::Calibrated
            && self.ground.world != GroundWorld::Dem
            && self.ground.calibration_file.is_none()
        {
            return Err(invalid(
                "ground.model",
                "calibrated",
                "is calibrated on the DEM bed: needs ground.world = \"dem\" (or a ground.calibration_file)",
            ));
        }
        if let Some(depth) = self.planner.bed_depth_m {
            positive("planner.bed_depth_m", depth)?;
        }
        non_negative(
            "planner.bed_floor_margin_m",
            self.planner.bed_floor_margin_m,
        )?;
        self.validate_calibration()?;
        positive(
            "ground.world_stiffness_scale",
            self.ground.world_stiffness_scale,
        )?;
        let c = &self.controller;
        non_negative("controller.com_kp_n_per_m", c.com_kp_n_per_m)?;
        non_negative("controller.com_kd_n_s_per_m", c.com_kd_n_s_per_m)?;
        non_negative("controller.held_foot_speed_mps", c.held_foot_speed_mps)?;
        non_negative(
            "controller.landing_max_com_velocity_mps",
            c.landing_max_com_velocity_mps,
        )?;
        non_negative("controller.touchdown_timeout_s", c.touchdown_timeout_s)?;
        non_negative("controller.leg_kp_n_per_m", c.leg_kp_n_per_m)?;
        non_negative("controller.leg_kd_n_s_per_m", c.leg_kd_n_s_per_m)?;
        duration("controller.stale_state_timeout_s", c.stale_state_timeout_s)?;
        if !(1..=100).contains(&c.plan_deadline_ticks) {
            return Err(invalid(
                "controller.plan_deadline_ticks",
                c.plan_deadline_ticks,
                "must be in 1..=100 (the touchdown tick's own command cannot wait for a plan)",
            ));
        }
        if !(1..=10_000).contains(&self.run.hops) {
            return Err(invalid("run.hops", self.run.hops, "must be in 1..=10000"));
        }
        duration("run.max_sim_time_s", self.run.max_sim_time_s)?;
        duration("recorder.flush_interval_s", self.recorder.flush_interval_s)?;
        non_negative("frames.rate_hz", self.frames.rate_hz)?;
        if self.frames.rate_hz > self.timing.control_rate_hz {
            return Err(invalid(
                "frames.rate_hz",
                self.frames.rate_hz,
                format!(
                    "must be at most timing.control_rate_hz = {} (a frame is published at a control tick)",
                    self.timing.control_rate_hz
                ),
            ));
        }
        Ok(())
    }

    fn validate_calibration(&self) -> Result<(), ConfigError> {
        let c = &self.calibration;
        if let (Some(seed), Some(why)) = (
            c.bed_seed.filter(|&s| s != self.bed.seed),
            self.bed.seed_changes_nothing(),
        ) {
            return Err(invalid(
                "calibration.bed_seed",
                seed,
                format!("{why}: a calibration on seed {seed} would be on the run's own bed"),
            ));
        }
        if c.speeds_mps.is_empty() || c.speeds_mps.len() > 10 {
            return Err(invalid(
                "calibration.speeds_mps",
                format!("{:?}", c.speeds_mps),
                "must list 1 to 10 speeds",
            ));
        }
        for &v in &c.speeds_mps {
            if !(v.is_finite() && v > 0.0 && v <= 10.0) {
                return Err(invalid(
                    "calibration.speeds_mps",
                    v,
                    "each must be in (0, 10] m/s",
                ));
            }
        }
        positive("calibration.extraction_speed_mps", c.extraction_speed_mps)?;
        positive("calibration.load_rate_n_per_s", c.load_rate_n_per_s)?;
        positive("calibration.final_depth_m", c.final_depth_m)?;
        duration("calibration.sample_interval_s", c.sample_interval_s)?;
        let [from, to] = c.fit_depth_m;
        if !(from.is_finite()
            && to.is_finite()
            && 0.0 <= from
            && from < to
            && to <= c.final_depth_m)
        {
            return Err(invalid(
                "calibration.fit_depth_m",
                format!("[{from}, {to}]"),
                format!(
                    "must be 0 <= from < to <= calibration.final_depth_m = {}",
                    c.final_depth_m
                ),
            ));
        }
        let lists = [
            ("calibration.release_depths_m", &c.release_depths_m, 1.0),
            (
                "calibration.release_accels_mps2",
                &c.release_accels_mps2,
                1e3,
            ),
        ];
        for (field, values, most) in lists {
            if values.is_empty() || values.len() > 10 {
                return Err(invalid(
                    field,
                    format!("{values:?}"),
                    "must list 1 to 10 values",
                ));
            }
            if let Some(&v) = values
                .iter()
                .find(|v| !(v.is_finite() && **v > 0.0 && **v < most))
            {
                return Err(invalid(field, v, format!("each must be in (0, {most})")));
            }
        }
        // The ramp lets the foot go only at the depths it reaches.
        if !c.release_depths_m.iter().any(|&d| d < c.final_depth_m) {
            return Err(invalid(
                "calibration.release_depths_m",
                format!("{:?}", c.release_depths_m),
                format!(
                    "at least one must be shallower than calibration.final_depth_m = {}",
                    c.final_depth_m
                ),
            ));
        }
        if self.ground.model == GroundModel::Calibrated || self.ground.world == GroundWorld::Dem {
            let [bx, by, _] = self.bed.box_size_m;
            let r = &self.robot;
            for (field, foot, side) in [
                ("robot.foot_width_m", r.foot_width_m, bx),
                ("robot.foot_length_m", r.foot_length_m, by),
            ] {
                if foot >= side {
                    return Err(invalid(
                        field,
                        foot,
                        format!("the foot must fit in the bed's box ({side} m across)"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The ground the planner assumes, by `ground.model`: `k_g = α_z · foot
    /// area` with `ground.alpha_z_n_per_cm3` (thesis) or α_z(0, π/2) of the RFT
    /// file, or the calibrated `k_g`.
    pub fn planner_ground(&self) -> Result<GroundSpring, ConfigError> {
        let alpha = match self.ground.model {
            GroundModel::Thesis => self.ground.alpha_z_n_per_cm3,
            GroundModel::RftFile => {
                let path = self.ground.rft_coefficients.as_deref().ok_or_else(|| {
                    invalid(
                        "ground.rft_coefficients",
                        "(none)",
                        "ground.model = \"rft-file\" needs a coefficient file",
                    )
                })?;
                RftModel::load(path)?.alpha_z_n_per_cm3(0.0, std::f64::consts::FRAC_PI_2)
            }
            GroundModel::Calibrated => {
                return Ok(GroundSpring {
                    stiffness_n_per_m: self.calibration()?.ground_stiffness_n_per_m,
                })
            }
        };
        if !(alpha.is_finite() && alpha > 0.0) {
            return Err(invalid(
                "ground.rft_coefficients",
                alpha,
                "alpha_z(0, pi/2) must be > 0",
            ));
        }
        Ok(GroundSpring::from_alpha(alpha, self.robot.foot_area_m2()))
    }

    /// The extraction drag `k_e` the planner's lift-off assumes, N/m: the
    /// calibrated one, else `ground.extraction_stiffness_n_per_m`.
    pub fn planner_extraction_stiffness(&self) -> Result<f64, ConfigError> {
        match self.ground.model {
            GroundModel::Calibrated => Ok(self.calibration()?.extraction_stiffness_n_per_m),
            _ => Ok(self.ground.extraction_stiffness_n_per_m),
        }
    }

    /// The bed's unloading compliance the planner's lift-off assumes, m/N:
    /// the calibrated one, else 0 (the thesis's ground lets go at once).
    pub fn planner_unloading_compliance(&self) -> Result<f64, ConfigError> {
        match self.ground.model {
            GroundModel::Calibrated => Ok(self.calibration()?.unloading_compliance_m_per_n),
            _ => Ok(0.0),
        }
    }

    /// The calibration `ground.calibration_file` names.
    pub fn calibration(&self) -> Result<CalibratedGround, ConfigError> {
        let path = self.ground.calibration_file.as_deref().ok_or_else(|| {
            invalid(
                "ground.calibration_file",
                "(none)",
                "ground.model = \"calibrated\" needs a calibration: `granhop run` makes one on \
                 demand, or name the calibration.toml of `granhop calibrate`",
            )
        })?;
        Ok(CalibratedGround::load(path)?)
    }

    /// The ground the sim simulates: the planner's, scaled by
    /// `ground.world_stiffness_scale`.
    pub fn world_ground(&self) -> Result<GroundSpring, ConfigError> {
        let planned = self.planner_ground()?;
        Ok(GroundSpring {
            stiffness_n_per_m: planned.stiffness_n_per_m * self.ground.world_stiffness_scale,
        })
    }
}

#[cfg(test)]
mod tests;
