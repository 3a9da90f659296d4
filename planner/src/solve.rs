//! Solving the stance NLP with the SQP of [`crate::sqp`] (real equality
//! constraints, as MATLAB's fmincon in the thesis), from a minimum-effort initial guess, with a
//! few deterministic restarts; the result is verified by re-simulation and is
//! reported infeasible, never returned as a plan, when it violates a constraint.

use crate::formulation::{Decision, Formulation};
use crate::lift_off::LiftOff;
use crate::sqp::{self, Linearised, Problem, Settings};
use crate::stance::StanceTrajectory;
use nalgebra::{DVector, SMatrix, SVector};

/// Outcome class of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// All constraints met to the tolerance.
    Solved,
    /// No start led to a plan that meets the constraints.
    Infeasible,
}

/// A verified solution (or the least-violating attempt, when infeasible).
#[derive(Clone, Debug)]
pub struct Solution {
    /// Solved or infeasible.
    pub status: PlanStatus,
    /// The decision, SI.
    pub decision: Decision,
    /// Its lift-off.
    pub lift_off: LiftOff,
    /// Its simulated stance.
    pub stance: StanceTrajectory,
    /// Cost, N²·s.
    pub cost_n2_s: f64,
    /// Largest constraint violation, SI.
    pub max_violation: f64,
    /// Objective and constraint evaluations used, over all starts.
    pub evaluations: u32,
    /// Starts tried.
    pub starts: u32,
    /// What the solver said on the start that produced this result.
    pub solver_message: String,
}

/// Stopping rules of each SQP run, in the formulation's scaled units: rows met to
/// 1e-11, steps below 1e-10 of the variables, the objective to 1e-12; a run
/// stuck above 1e-3 is given up (an infeasible start).
const SQP_SETTINGS: Settings = Settings {
    feasibility_tolerance: 1e-11,
    step_tolerance: 1e-10,
    objective_tolerance: 1e-12,
    max_evaluations: 0,
    stall_violation: 1e-3,
};

/// The stance NLP as an SQP [`Problem`]: one simulation with sensitivities per
/// point gives every constraint and its Jacobian.
struct StanceProblem<'a>(&'a Formulation);

impl Problem for StanceProblem<'_> {
    fn dimension(&self) -> usize {
        self.0.dimension()
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        self.0.bounds()
    }

    fn objective(&self, x: &[f64]) -> (f64, DVector<f64>) {
        (self.0.cost(x), DVector::from_vec(self.0.cost_gradient(x)))
    }

    fn linearise(&self, x: &[f64]) -> Linearised {
        let (values, equality_jacobian, inequality_jacobian) = self.0.jacobian(x);
        Linearised {
            equality: DVector::from_row_slice(&values.equality),
            inequality: DVector::from_vec(values.inequality),
            equality_jacobian,
            inequality_jacobian,
        }
    }
}

/// The minimum-`∫u²` polynomial that meets the two (linear) body conditions of
/// the stance in continuous time: a start close to feasible for SLSQP.
pub fn initial_guess(f: &Formulation, d: f64, a_f: f64) -> Decision {
    let m = &f.model;
    let p = &m.params;
    let t_s = m.stance_duration_s;
    let lo = f.lift_off(&Decision {
        u: granhop_model::Polynomial([0.0; 5]),
        terminal_foot_height_m: d,
        lift_off_accel_mps2: a_f,
    });
    let start = m.start.state;
    let (q0, v0) = (start.body_height_m, start.body_velocity_mps);
    let g = p.gravity_mps2;
    let scale = f.force_scale();
    // v_b(T) = v0 + (F T / m_b) Σ x_i/(i+1) − g T;  q_b(T) = q0 + v0 T + (F T²/m_b) Σ x_i/((i+1)(i+2)) − g T²/2.
    let mut rows = SMatrix::<f64, 2, 5>::zeros();
    for i in 0..5 {
        let k = i as f64;
        rows[(0, i)] = scale * t_s / p.body_mass_kg / (k + 1.0);
        rows[(1, i)] = scale * t_s * t_s / p.body_mass_kg / ((k + 1.0) * (k + 2.0));
    }
    let rhs = SVector::<f64, 2>::new(
        lo.stance_end_body_velocity_mps - v0 + g * t_s,
        lo.stance_end_body_height_m - q0 - v0 * t_s + 0.5 * g * t_s * t_s,
    );
    let gram = SMatrix::<f64, 5, 5>::from_fn(|i, j| 1.0 / (i + j + 1) as f64);
    let gram_inv = gram.try_inverse().unwrap_or_else(SMatrix::identity);
    let schur = rows * gram_inv * rows.transpose();
    let multipliers = schur.try_inverse().map_or_else(SVector::zeros, |s| s * rhs);
    let x = gram_inv * rows.transpose() * multipliers;
    let t_s_pow = |i: i32| t_s.powi(i);
    let mut u = [0.0; 5];
    for (i, c) in u.iter_mut().enumerate() {
        *c = scale * x[i] / t_s_pow(i as i32);
    }
    Decision {
        u: granhop_model::Polynomial(u),
        terminal_foot_height_m: d,
        lift_off_accel_mps2: a_f,
    }
}

/// One SQP run from `start`; returns the final `x`, evaluations and how it ended.
fn run_sqp(f: &Formulation, start: &[f64]) -> (Vec<f64>, u32, String) {
    let settings = Settings {
        max_evaluations: f.settings.max_evaluations,
        ..SQP_SETTINGS
    };
    let out = sqp::minimize(&StanceProblem(f), start, &settings);
    let message = format!("{:?} after {} iterations", out.ending, out.iterations);
    (out.x, out.evaluations, message)
}

/// Solves the stance problem: the SQP from `warm_start` (the previous hop's
/// decision) when given, then from the configured `D`, `a_f`, then from a
/// fixed list of other starts until one gives a verified plan.
pub fn solve(f: &Formulation, warm_start: Option<&Decision>) -> Solution {
    let s = &f.settings;
    let warm = warm_start.map(|d| f.encode(d));
    let mut starts = vec![(s.terminal_foot_height_m, s.lift_off_accel_mps2)];
    if s.optimise_terminal_foot_height {
        let [lo, hi] = s.terminal_foot_height_bounds_m;
        starts.extend([0.25, 0.5, 0.75].map(|w| (hi + w * (lo - hi), s.lift_off_accel_mps2)));
    }
    if s.optimise_lift_off_accel {
        let [lo, hi] = s.lift_off_accel_bounds_mps2;
        starts.extend([0.1, 0.4].map(|w| (s.terminal_foot_height_m, lo + w * (hi - lo))));
    }
    let mut best: Option<Solution> = None;
    let mut evaluations = 0;
    let cold = starts
        .iter()
        .map(|&(d, a_f)| f.encode(&initial_guess(f, d, a_f)));
    for (tried, start) in warm.into_iter().chain(cold).enumerate() {
        let (x, used, message) = run_sqp(f, &start);
        evaluations += used;
        let candidate = verify(f, &x, evaluations, tried as u32 + 1, message);
        let better = best.as_ref().is_none_or(|b| rank(&candidate) < rank(b));
        if better {
            best = Some(candidate);
        }
        if best
            .as_ref()
            .is_some_and(|b| b.status == PlanStatus::Solved)
        {
            break;
        }
    }
    let mut out = best.expect("at least one start");
    out.evaluations = evaluations;
    let below = f.floor_violation_m(Some(&out.stance));
    if out.status == PlanStatus::Infeasible && below > f.settings.constraint_tolerance {
        out.solver_message = format!(
            "{}; no plan fits the bed: the foot would go {below:.4} m below planner.bed_depth_m − \
             planner.bed_floor_margin_m",
            out.solver_message
        );
    }
    out
}

/// Orders solutions: solved before infeasible, then by cost or by violation.
fn rank(s: &Solution) -> (u8, f64) {
    match s.status {
        PlanStatus::Solved => (0, s.cost_n2_s),
        PlanStatus::Infeasible => (1, s.max_violation),
    }
}

fn verify(
    f: &Formulation,
    x: &[f64],
    evaluations: u32,
    starts: u32,
    solver_message: String,
) -> Solution {
    let decision = f.decode(x);
    let (values, trajectory) = f.constraints(x);
    let max_violation = f.violation_si(&values, trajectory.as_ref());
    let status = if max_violation <= f.settings.constraint_tolerance {
        PlanStatus::Solved
    } else {
        PlanStatus::Infeasible
    };
    Solution {
        status,
        decision,
        lift_off: f.lift_off(&decision),
        stance: trajectory.unwrap_or_default(),
        cost_n2_s: f.cost_si(x),
        max_violation,
        evaluations,
        starts,
        solver_message,
    }
}
