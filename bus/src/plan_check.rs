//! The one check of a plan that came over the bus or out of a recording: the
//! controller runs it before following a plan, and `report` and re-execution
//! before taking one from a file. A plan is untrusted: every number it holds
//! must be finite and in a range a hop of this robot can have, and it must be
//! made for this robot and control rate, with consistent durations.

use crate::messages::{Plan, MAX_PLAN_SAMPLES};
use std::ops::RangeInclusive;

/// What a plan must have been made for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanExpectation {
    /// The control period the samples must have, s.
    pub control_period_s: f64,
    /// The robot's body mass, kg.
    pub body_mass_kg: f64,
    /// The robot's foot mass, kg.
    pub foot_mass_kg: f64,
    /// The motor's force limit, N: no planned force may exceed it.
    pub motor_force_limit_n: f64,
}

/// Why a plan is unusable.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanFault {
    /// A value that is not finite or outside what a hop can have.
    #[error("{field} = {value:e} is outside [{min:e}, {max:e}]")]
    OutOfRange {
        /// The field (with the sample index for per-sample values).
        field: String,
        /// Its value.
        value: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
    /// A sample count of zero or above the message's capacity.
    #[error("{0} samples (1..={MAX_PLAN_SAMPLES} expected)")]
    SampleCount(u32),
    /// Samples at another period than the control period.
    #[error("sampled every {got} s, but the control period is {expected} s")]
    SamplePeriod {
        /// The plan's sample period, s.
        got: f64,
        /// The control period, s.
        expected: f64,
    },
    /// Made for another robot.
    #[error("made for masses {plan_body} / {plan_foot} kg, this robot has {body} / {foot} kg")]
    Masses {
        /// The plan's body mass, kg.
        plan_body: f64,
        /// The plan's foot mass, kg.
        plan_foot: f64,
        /// The robot's body mass, kg.
        body: f64,
        /// The robot's foot mass, kg.
        foot: f64,
    },
    /// The hop is shorter than its stance and lift-off.
    #[error("inconsistent durations: stance {stance} s, lift-off {lift_off} s, hop {hop} s")]
    Durations {
        /// Stance, s.
        stance: f64,
        /// Lift-off, s.
        lift_off: f64,
        /// Whole hop, s.
        hop: f64,
    },
}

/// Heights of anything in a plan, m: the robot is below a metre tall.
const HEIGHT_M: RangeInclusive<f64> = -10.0..=10.0;
/// Velocities, m/s.
const VELOCITY_MPS: RangeInclusive<f64> = -100.0..=100.0;
/// Phase durations, s.
const DURATION_S: RangeInclusive<f64> = 0.0..=100.0;
/// Stiffnesses, N/m.
const STIFFNESS_N_PER_M: RangeInclusive<f64> = 0.0..=1e9;
/// The grains' force on a resting foot, N.
const GROUND_FORCE_N: RangeInclusive<f64> = -1e5..=1e5;
/// Compliance of the bed as it lets the foot go, m/N.
const COMPLIANCE_M_PER_N: RangeInclusive<f64> = 0.0..=1.0;
/// Lift-off foot acceleration, m/s² (strictly positive: checked apart).
const ACCEL_MPS2: RangeInclusive<f64> = 0.0..=1e4;
/// Cost and constraint violation.
const NON_NEGATIVE: RangeInclusive<f64> = 0.0..=f64::MAX;
/// Points over the stance where the stance force u(t) is checked.
const FORCE_CHECK_POINTS: u32 = 64;
/// Planned forces may exceed the motor limit by this fraction (the solver's
/// tolerance), no more.
const FORCE_TOLERANCE: f64 = 1e-3;

impl Plan {
    /// Checks every field against `expected` and the ranges a hop can have;
    /// the error names the first field that is wrong and its value. The
    /// status is not checked: a plan that is not solved is an answer too.
    pub fn check(&self, expected: &PlanExpectation) -> Result<(), PlanFault> {
        let n = self.sample_count as usize;
        if n == 0 || n > MAX_PLAN_SAMPLES {
            return Err(PlanFault::SampleCount(self.sample_count));
        }
        let limit = expected.motor_force_limit_n * (1.0 + FORCE_TOLERANCE);
        let force = -limit..=limit;
        let scalars: [(&str, f64, &RangeInclusive<f64>); 23] = [
            ("stance_duration_s", self.stance_duration_s, &DURATION_S),
            ("lift_off_force_n", self.lift_off_force_n, &force),
            ("lift_off_duration_s", self.lift_off_duration_s, &DURATION_S),
            ("hop_duration_s", self.hop_duration_s, &DURATION_S),
            ("cost_n2_s", self.cost_n2_s, &NON_NEGATIVE),
            ("max_violation", self.max_violation, &NON_NEGATIVE),
            (
                "terminal_foot_height_m",
                self.terminal_foot_height_m,
                &HEIGHT_M,
            ),
            (
                "terminal_body_height_m",
                self.terminal_body_height_m,
                &HEIGHT_M,
            ),
            (
                "terminal_body_velocity_mps",
                self.terminal_body_velocity_mps,
                &VELOCITY_MPS,
            ),
            ("lift_off_accel_mps2", self.lift_off_accel_mps2, &ACCEL_MPS2),
            (
                "ground_stiffness_n_per_m",
                self.ground_stiffness_n_per_m,
                &STIFFNESS_N_PER_M,
            ),
            ("body_mass_kg", self.body_mass_kg, &NON_NEGATIVE),
            ("foot_mass_kg", self.foot_mass_kg, &NON_NEGATIVE),
            (
                "impact_velocity_mps",
                self.impact_velocity_mps,
                &VELOCITY_MPS,
            ),
            (
                "touchdown_body_height_m",
                self.touchdown_body_height_m,
                &HEIGHT_M,
            ),
            (
                "touchdown_foot_height_m",
                self.touchdown_foot_height_m,
                &HEIGHT_M,
            ),
            (
                "touchdown_body_velocity_mps",
                self.touchdown_body_velocity_mps,
                &VELOCITY_MPS,
            ),
            (
                "touchdown_foot_velocity_mps",
                self.touchdown_foot_velocity_mps,
                &VELOCITY_MPS,
            ),
            ("surface_height_m", self.surface_height_m, &HEIGHT_M),
            (
                "extraction_stiffness_n_per_m",
                self.extraction_stiffness_n_per_m,
                &STIFFNESS_N_PER_M,
            ),
            ("held_force_n", self.held_force_n, &GROUND_FORCE_N),
            (
                "unloading_compliance_m_per_n",
                self.unloading_compliance_m_per_n,
                &COMPLIANCE_M_PER_N,
            ),
            ("sample_period_s", self.sample_period_s, &DURATION_S),
        ];
        for (field, value, range) in scalars {
            in_range(field.to_owned(), value, range)?;
        }
        for (i, &c) in self.u_coefficients.iter().enumerate() {
            in_range(format!("u_coefficients[{i}]"), c, &(f64::MIN..=f64::MAX))?;
        }
        // The stance force u(t) itself, at points over the stance.
        for k in 0..=FORCE_CHECK_POINTS {
            let t = self.stance_duration_s * f64::from(k) / f64::from(FORCE_CHECK_POINTS);
            let u = self
                .u_coefficients
                .iter()
                .rev()
                .fold(0.0, |acc, c| acc * t + c);
            in_range(format!("u(t = {t:e} s)"), u, &force)?;
        }
        let series: [(&str, &[f64], &RangeInclusive<f64>); 5] = [
            ("com_height_m", &self.com_height_m, &HEIGHT_M),
            ("com_velocity_mps", &self.com_velocity_mps, &VELOCITY_MPS),
            ("body_height_m", &self.body_height_m, &HEIGHT_M),
            ("foot_height_m", &self.foot_height_m, &HEIGHT_M),
            ("motor_force_n", &self.motor_force_n, &force),
        ];
        for (name, values, range) in series {
            for (i, &v) in values[..n].iter().enumerate() {
                in_range(format!("{name}[{i}]"), v, range)?;
            }
        }
        if self.lift_off_accel_mps2 <= 0.0 {
            in_range(
                "lift_off_accel_mps2".to_owned(),
                self.lift_off_accel_mps2,
                &(f64::MIN_POSITIVE..=*ACCEL_MPS2.end()),
            )?;
        }
        if (self.sample_period_s - expected.control_period_s).abs() > 1e-12 {
            return Err(PlanFault::SamplePeriod {
                got: self.sample_period_s,
                expected: expected.control_period_s,
            });
        }
        if self.body_mass_kg != expected.body_mass_kg || self.foot_mass_kg != expected.foot_mass_kg
        {
            return Err(PlanFault::Masses {
                plan_body: self.body_mass_kg,
                plan_foot: self.foot_mass_kg,
                body: expected.body_mass_kg,
                foot: expected.foot_mass_kg,
            });
        }
        let phases = self.stance_duration_s + self.lift_off_duration_s;
        if !(self.stance_duration_s > 0.0 && self.hop_duration_s >= phases) {
            return Err(PlanFault::Durations {
                stance: self.stance_duration_s,
                lift_off: self.lift_off_duration_s,
                hop: self.hop_duration_s,
            });
        }
        Ok(())
    }
}

fn in_range(field: String, value: f64, range: &RangeInclusive<f64>) -> Result<(), PlanFault> {
    if range.contains(&value) {
        return Ok(());
    }
    Err(PlanFault::OutOfRange {
        field,
        value,
        min: *range.start(),
        max: *range.end(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXPECTED: PlanExpectation = PlanExpectation {
        control_period_s: 1e-3,
        body_mass_kg: 1.25,
        foot_mass_kg: 0.25,
        motor_force_limit_n: 90.0,
    };

    /// A plausible plan: 100 ms of stance, 10 ms of lift-off.
    fn plan() -> Plan {
        let mut p = Plan::zeroed();
        p.status = Plan::SOLVED;
        p.u_coefficients = [20.0, 100.0, 0.0, 0.0, 0.0];
        p.stance_duration_s = 0.1;
        p.lift_off_duration_s = 0.01;
        p.hop_duration_s = 0.3;
        p.lift_off_force_n = -40.0;
        p.lift_off_accel_mps2 = 50.0;
        p.body_mass_kg = 1.25;
        p.foot_mass_kg = 0.25;
        p.impact_velocity_mps = -1.0;
        p.sample_period_s = 1e-3;
        p.sample_count = 110;
        for i in 0..110 {
            p.com_height_m[i] = 0.2;
            p.body_height_m[i] = 0.25;
            p.motor_force_n[i] = 30.0;
        }
        p
    }

    #[test]
    fn a_plausible_plan_passes() {
        assert_eq!(plan().check(&EXPECTED), Ok(()));
    }

    /// A change to a plan and the field its refusal must name.
    type Forgery = (fn(&mut Plan), &'static str);

    #[test]
    fn a_forged_value_is_refused_naming_the_field() {
        let cases: [Forgery; 8] = [
            (|p| p.hop_duration_s = 1.7e124, "hop_duration_s"),
            (|p| p.com_height_m[3] = f64::NAN, "com_height_m[3]"),
            (|p| p.com_velocity_mps[0] = 1e9, "com_velocity_mps[0]"),
            (|p| p.motor_force_n[7] = 500.0, "motor_force_n[7]"),
            (|p| p.u_coefficients[4] = 1e12, "u(t = "),
            (|p| p.lift_off_accel_mps2 = 0.0, "lift_off_accel_mps2"),
            (|p| p.held_force_n = f64::INFINITY, "held_force_n"),
            (
                |p| p.unloading_compliance_m_per_n = -1.0,
                "unloading_compliance",
            ),
        ];
        for (forge, field) in cases {
            let mut p = plan();
            forge(&mut p);
            let fault = p.check(&EXPECTED).expect_err(field).to_string();
            assert!(fault.starts_with(field), "{field}: {fault}");
        }
    }

    #[test]
    fn a_plan_for_another_robot_rate_or_hop_is_refused() {
        let mut p = plan();
        p.sample_count = 0;
        assert_eq!(p.check(&EXPECTED), Err(PlanFault::SampleCount(0)));
        let mut p = plan();
        p.sample_count = MAX_PLAN_SAMPLES as u32 + 1;
        assert!(matches!(p.check(&EXPECTED), Err(PlanFault::SampleCount(_))));
        let mut p = plan();
        p.sample_period_s = 2e-3;
        assert!(matches!(
            p.check(&EXPECTED),
            Err(PlanFault::SamplePeriod { .. })
        ));
        let mut p = plan();
        p.foot_mass_kg = 0.5;
        assert!(matches!(p.check(&EXPECTED), Err(PlanFault::Masses { .. })));
        let mut p = plan();
        p.hop_duration_s = 0.05;
        assert!(matches!(
            p.check(&EXPECTED),
            Err(PlanFault::Durations { .. })
        ));
    }
}
