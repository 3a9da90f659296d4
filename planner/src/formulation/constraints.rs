//! The stance NLP's constraints: values on a simulated stance, their Jacobians
//! (sensitivities of the simulation plus differences of the closed-form rows),
//! and the SI violation a plan is verified by.

use super::{Formulation, LENGTH_SCALE_M, VELOCITY_SCALE_MPS};
use crate::stance::StanceTrajectory;
use granhop_model::GroundPhase;
use nalgebra::DMatrix;

/// Constraint values at one decision vector, scaled (≤ 0 / = 0 when met).
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintValues {
    /// Foot height, body height, body velocity at `T_s` minus targets.
    pub equality: [f64; 3],
    /// Force limits, foot contact, stroke, holding headroom, lift-off force, foot at
    /// rest by `T_s` minus the rest margin.
    pub inequality: Vec<f64>,
}

/// A constraint value with NaN (which `f64::max` would pass over) as an
/// infinite violation.
fn not_a_number_violates(v: f64) -> f64 {
    if v.is_nan() {
        f64::INFINITY
    } else {
        v
    }
}

/// The constraint rows with a direct dependence on the decision (see
/// [`Formulation::jacobian`]), scaled like [`ConstraintValues`].
struct ExplicitRows {
    /// All three equalities.
    equality: [f64; 3],
    /// The force limits at the polynomial samples, two rows a sample.
    samples: Vec<f64>,
    /// The holding headroom rows.
    holding: Vec<f64>,
    /// The lift-off force row.
    lift_off: f64,
}

/// Difference step for the explicit (closed-form) dependence on `x`.
const EXPLICIT_STEP: f64 = 1e-7;

impl Formulation {
    /// Simulates the stance of `x` and evaluates every constraint.
    pub fn constraints(&self, x: &[f64]) -> (ConstraintValues, Option<StanceTrajectory>) {
        match self.model.simulate(&self.decode(x).u, None) {
            Ok(trajectory) => {
                let explicit = self.explicit_rows(x, &trajectory);
                (self.assemble(&explicit, &trajectory), Some(trajectory))
            }
            Err(_) => (self.unsimulable(), None),
        }
    }

    /// Every constraint reported violated (a stance that cannot be simulated:
    /// non-finite or Zeno).
    fn unsimulable(&self) -> ConstraintValues {
        ConstraintValues {
            equality: [1e3; 3],
            inequality: vec![1e3; self.inequality_count()],
        }
    }

    /// The constraint values and their Jacobians (a row per constraint,
    /// `dimension()` columns), from one simulation: the explicit dependence on `x` by
    /// differences with the trajectory held (cheap, closed forms), the dependence
    /// through the trajectory from its exact sensitivities.
    pub fn jacobian(&self, x: &[f64]) -> (ConstraintValues, DMatrix<f64>, DMatrix<f64>) {
        let n = self.dimension();
        let (m_eq, m_in) = (3, self.inequality_count());
        let (mut jac_eq, mut jac_in) = (DMatrix::zeros(m_eq, n), DMatrix::zeros(m_in, n));
        // The tick force rows: linear in the force points, a constant block.
        jac_in
            .view_mut((0, 0), self.tick_jacobian.shape())
            .copy_from(&self.tick_jacobian);
        let Ok(trajectory) = self
            .model
            .simulate(&self.decode(x).u, Some(&self.force_tangents))
        else {
            return (self.unsimulable(), jac_eq, jac_in);
        };
        let held = self.explicit_rows(x, &trajectory);
        let base = self.assemble(&held, &trajectory);
        let (samples_at, holding_at) = (self.sample_rows_start(), self.holding_rows_start());
        let lift_off_at = holding_at + held.holding.len();
        let mut probe = x.to_vec();
        for j in 0..n {
            probe[j] = x[j] + EXPLICIT_STEP;
            let moved = self.explicit_rows(&probe, &trajectory);
            probe[j] = x[j];
            let slope = |a: f64, b: f64| (a - b) / EXPLICIT_STEP;
            for r in 0..m_eq {
                jac_eq[(r, j)] = slope(moved.equality[r], held.equality[r]);
            }
            let rows = [
                (samples_at, &moved.samples, &held.samples),
                (holding_at, &moved.holding, &held.holding),
            ];
            for (start, moved, held) in rows {
                for (r, (a, b)) in moved.iter().zip(held.iter()).enumerate() {
                    jac_in[(start + r, j)] = slope(*a, *b);
                }
            }
            jac_in[(lift_off_at, j)] = slope(moved.lift_off, held.lift_off);
        }
        let t_s = self.model.stance_duration_s;
        let samples = self.samples.len();
        let ticks = self.model.ticks();
        let end = trajectory.tangents.last().copied().unwrap_or_default();
        for j in 0..5 {
            jac_eq[(0, j)] += end.foot_height[j] / LENGTH_SCALE_M;
            jac_eq[(1, j)] += end.body_height[j] / LENGTH_SCALE_M;
            jac_eq[(2, j)] += end.body_velocity[j] / VELOCITY_SCALE_MPS;
            for (m, &s) in self.samples.iter().enumerate() {
                let t = &trajectory.tangents[self.sample_tick(s)];
                let spacing = (t.body_height[j] - t.foot_height[j]) / LENGTH_SCALE_M;
                let row = 2 * ticks + 2 * samples + 2 * m;
                jac_in[(row, j)] -= spacing;
                jac_in[(row + 1, j)] += spacing;
            }
            let rest = trajectory.rest_time_tangent.map_or(0.0, |r| r[j]);
            jac_in[(m_in - 1, j)] += rest / t_s;
        }
        (base, jac_eq, jac_in)
    }

    /// The tick whose state stands for constraint sample `s`.
    fn sample_tick(&self, s: f64) -> usize {
        let ticks = self.model.ticks();
        ((s * ticks as f64).round() as usize).min(ticks)
    }

    /// The rows that depend on `x` directly, not only through the simulated
    /// stance (held fixed here): what [`Formulation::jacobian`] differences.
    fn explicit_rows(&self, x: &[f64], trajectory: &StanceTrajectory) -> ExplicitRows {
        let d = self.decode(x);
        let lo = self.lift_off(&d);
        let p = &self.model.params;
        let f = self.force_scale;
        let limit = p.motor_force_limit_n;
        let t_s = self.model.stance_duration_s;
        let weight = p.foot_mass_kg * p.gravity_mps2;
        let lowest = (-limit).max(-weight);
        // The force limits (see `assemble`) at the samples of the polynomial,
        // between the ticks.
        let samples = self
            .samples
            .iter()
            .flat_map(|&s| {
                let u = d.u.value(s * t_s);
                [(u - limit) / f, (lowest - u) / f]
            })
            .collect();
        // Holding-force headroom during the final rest.
        let depth = self.model.start.surface_height_m - d.terminal_foot_height_m;
        let strength = self.model.ground.stiffness_n_per_m * depth;
        let holding = self
            .holding_samples
            .iter()
            .map(|&s| {
                let u = d.u.value(s * t_s);
                (u + weight - (1.0 - self.settings.holding_force_margin) * strength) / f
            })
            .collect();
        let end = trajectory.terminal();
        ExplicitRows {
            equality: [
                (end.foot_height_m - d.terminal_foot_height_m) / LENGTH_SCALE_M,
                (end.body_height_m - lo.stance_end_body_height_m) / LENGTH_SCALE_M,
                (end.body_velocity_mps - lo.stance_end_body_velocity_mps) / VELOCITY_SCALE_MPS,
            ],
            samples,
            holding,
            lift_off: (-lo.peak_force_n - limit) / f,
        }
    }

    /// Index of the first polynomial-sample force row.
    fn sample_rows_start(&self) -> usize {
        2 * self.model.ticks()
    }

    /// Index of the first holding-headroom row.
    fn holding_rows_start(&self) -> usize {
        self.sample_rows_start() + 4 * self.samples.len()
    }

    /// Every constraint on a simulated stance, with the rows of `x` that depend
    /// on it directly ([`Formulation::explicit_rows`]).
    fn assemble(&self, explicit: &ExplicitRows, trajectory: &StanceTrajectory) -> ConstraintValues {
        let p = &self.model.params;
        let f = self.force_scale;
        let limit = p.motor_force_limit_n;
        let weight = p.foot_mass_kg * p.gravity_mps2;
        let mut inequality = Vec::with_capacity(self.inequality_count());
        // Every tick's force (what the controller sends) within the motor limit, and
        // above the motor limit or (tighter) what keeps the foot on the ground: a
        // pair of rows per tick, each linear in the force points (a row for the
        // largest and one for the smallest tick force would be the same set, but
        // with a kink wherever the extreme moves to another tick, where an SQP
        // step that the linearisation calls feasible is not).
        let lowest = (-limit).max(-weight);
        for k in 0..self.model.ticks() {
            let u = trajectory.forces_n.get(k).copied().unwrap_or(f64::NAN);
            inequality.push((u - limit) / f);
            inequality.push((lowest - u) / f);
        }
        inequality.extend(&explicit.samples);
        let (stroke_min, stroke_max) = self.stroke;
        let margin = self.settings.stroke_margin_m;
        for &s in &self.samples {
            let spacing = trajectory.states[self.sample_tick(s)].spacing_m();
            inequality.push((stroke_min + margin - spacing) / LENGTH_SCALE_M);
            inequality.push((spacing - stroke_max + margin) / LENGTH_SCALE_M);
        }
        inequality.extend(&explicit.holding);
        inequality.push(explicit.lift_off);
        // The foot at rest at T_s (q̇_f = 0), as "comes to rest no later than T_s":
        // a continuous function of x where q̇_f(T_s) has a kink.
        let rest = trajectory.rest_time_from_end_s.unwrap_or(1.0);
        inequality.push((rest + self.settings.rest_margin_s) / self.model.stance_duration_s);
        ConstraintValues {
            equality: explicit.equality,
            inequality,
        }
    }

    /// Largest violation in SI units (m, m/s, N) of `values`, and whether the
    /// foot left the ground during the stance of `trajectory`.
    pub fn violation_si(
        &self,
        values: &ConstraintValues,
        trajectory: Option<&StanceTrajectory>,
    ) -> f64 {
        let eq_scales = [LENGTH_SCALE_M, LENGTH_SCALE_M, VELOCITY_SCALE_MPS];
        let eq = values
            .equality
            .iter()
            .zip(eq_scales)
            .map(|(v, s)| not_a_number_violates((v * s).abs()))
            .fold(0.0, f64::max);
        let foot_speed = trajectory.map_or(f64::INFINITY, |t| t.terminal().foot_velocity_mps.abs());
        let ineq = values
            .inequality
            .iter()
            .zip(&self.row_scales)
            .map(|(v, scale)| not_a_number_violates(v * scale).max(0.0))
            .fold(0.0, f64::max);
        let flight = trajectory.map_or(f64::INFINITY, |t| {
            if t.phases.contains(&GroundPhase::Flight) {
                f64::INFINITY
            } else {
                0.0
            }
        });
        eq.max(ineq)
            .max(flight)
            .max(foot_speed)
            .max(self.floor_violation_m(trajectory))
    }

    /// How far the foot goes below the bed's floor margin, m (0 without a bed
    /// depth or when it stays above).
    pub fn floor_violation_m(&self, trajectory: Option<&StanceTrajectory>) -> f64 {
        let Some(floor) = super::depth_floor_m(&self.settings) else {
            return 0.0;
        };
        trajectory.map_or(f64::INFINITY, |t| {
            t.states
                .iter()
                .map(|s| floor - s.foot_height_m)
                .fold(0.0, f64::max)
        })
    }
}
