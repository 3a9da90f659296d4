//! Solving the stance NLP with NLopt's SLSQP (real equality constraints, as
//! MATLAB's fmincon in the thesis), from a minimum-effort initial guess, with a
//! few deterministic restarts; the result is verified by re-simulation and is
//! reported infeasible, never returned as a plan, when it violates a constraint.

use crate::formulation::{ConstraintValues, Decision, Formulation};
use crate::lift_off::LiftOff;
use crate::stance::StanceTrajectory;
use nalgebra::{SMatrix, SVector};
use nlopt::{Algorithm, Nlopt, Target};
use std::cell::RefCell;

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

/// Forward-difference step in scaled variables (for the closed-form cost).
const FD_STEP: f64 = 1e-7;

struct Evaluation {
    x: Vec<f64>,
    values: ConstraintValues,
    /// Row-major Jacobians, present when computed.
    equality_jacobian: Option<Vec<f64>>,
    inequality_jacobian: Option<Vec<f64>>,
}

/// Caches the constraint values (and Jacobians) of the last point, since NLopt
/// asks for the equality and inequality sets separately at the same `x`.
struct Evaluator<'a> {
    f: &'a Formulation,
    last: RefCell<Option<Evaluation>>,
    evaluations: RefCell<u32>,
}

impl<'a> Evaluator<'a> {
    fn new(f: &'a Formulation) -> Self {
        Self {
            f,
            last: RefCell::new(None),
            evaluations: RefCell::new(0),
        }
    }

    /// Fills `out` from the cached evaluation at `x`, computing it (with the
    /// Jacobians when asked for) if needed; one stance simulation either way.
    fn with<R>(&self, x: &[f64], jacobian: bool, read: impl FnOnce(&Evaluation) -> R) -> R {
        let mut last = self.last.borrow_mut();
        let fresh = last
            .as_ref()
            .is_some_and(|e| e.x == x && (!jacobian || e.equality_jacobian.is_some()));
        if !fresh {
            *self.evaluations.borrow_mut() += 1;
            let evaluation = if jacobian {
                let (values, eq, ineq) = self.f.jacobian(x);
                Evaluation {
                    x: x.to_vec(),
                    values,
                    equality_jacobian: Some(eq),
                    inequality_jacobian: Some(ineq),
                }
            } else {
                Evaluation {
                    x: x.to_vec(),
                    values: self.f.constraints(x).0,
                    equality_jacobian: None,
                    inequality_jacobian: None,
                }
            };
            *last = Some(evaluation);
        }
        match last.as_ref() {
            Some(e) => read(e),
            None => unreachable!("filled above"),
        }
    }
}

fn copy_out(
    result: &mut [f64],
    values: &[f64],
    grad: Option<&mut [f64]>,
    jacobian: Option<&Vec<f64>>,
) {
    result.copy_from_slice(values);
    if let (Some(g), Some(j)) = (grad, jacobian) {
        g.copy_from_slice(j);
    }
}

/// The minimum-`∫u²` polynomial that meets the two (linear) body conditions of
/// the stance in continuous time: a start close to feasible for SLSQP.
pub fn initial_guess(f: &Formulation, d: f64, a_f: f64) -> Decision {
    let m = &f.model;
    let p = &m.params;
    let t_s = m.stance_duration_s;
    let v0 = m.impact_velocity_mps;
    let lo = LiftOff::new(p, v0, d, a_f);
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
        lo.stance_end_body_height_m - p.leg_length_m - v0 * t_s + 0.5 * g * t_s * t_s,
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

/// One SLSQP run from `start`; returns the final `x`, evaluations and the message.
fn run_slsqp(f: &Formulation, start: &[f64]) -> (Vec<f64>, u32, String) {
    let n = f.dimension();
    let evaluator = Evaluator::new(f);
    let objective = |x: &[f64], grad: Option<&mut [f64]>, _: &mut ()| -> f64 {
        let c = f.cost(x);
        if let Some(g) = grad {
            let mut probe = x.to_vec();
            for j in 0..x.len() {
                probe[j] = x[j] + FD_STEP;
                g[j] = (f.cost(&probe) - c) / FD_STEP;
                probe[j] = x[j];
            }
        }
        c
    };
    let mut opt = Nlopt::new(Algorithm::Slsqp, n, objective, Target::Minimize, ());
    let (lo, hi) = f.bounds();
    let tol = 1e-11;
    let setup = [
        opt.set_lower_bounds(&lo).err(),
        opt.set_upper_bounds(&hi).err(),
        opt.add_equality_mconstraint(
            3,
            |r: &mut [f64], x: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
                evaluator.with(x, g.is_some(), |e| {
                    copy_out(r, &e.values.equality, g, e.equality_jacobian.as_ref())
                })
            },
            (),
            &[tol; 3],
        )
        .err(),
        opt.add_inequality_mconstraint(
            f.inequality_count(),
            |r: &mut [f64], x: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
                evaluator.with(x, g.is_some(), |e| {
                    copy_out(r, &e.values.inequality, g, e.inequality_jacobian.as_ref())
                })
            },
            (),
            &vec![tol; f.inequality_count()],
        )
        .err(),
        opt.set_xtol_rel(1e-10).err(),
        opt.set_ftol_rel(1e-12).err(),
        opt.set_maxeval(f.settings.max_evaluations).err(),
    ];
    if let Some(fail) = setup.into_iter().flatten().next() {
        return (start.to_vec(), 0, format!("NLopt set-up failed: {fail:?}"));
    }
    let mut x = start.to_vec();
    let message = match opt.optimize(&mut x) {
        Ok((state, _)) => format!("{state:?}"),
        Err((state, _)) => format!("{state:?}"),
    };
    let evaluations = *evaluator.evaluations.borrow();
    (x, evaluations, message)
}

/// Solves the stance problem: SLSQP from the configured `D`, `a_f`, then from a
/// fixed list of other starts until one gives a verified plan.
pub fn solve(f: &Formulation) -> Solution {
    let s = &f.settings;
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
    for (tried, &(d, a_f)) in starts.iter().enumerate() {
        let guess = initial_guess(f, d, a_f);
        let (x, used, message) = run_slsqp(f, &f.encode(&guess));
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
