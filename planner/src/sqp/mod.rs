//! Sequential quadratic programming for small smooth problems with equality and
//! inequality constraints and bounds, in the manner of Kraft's SLSQP (the method
//! of MATLAB's fmincon `sqp` and NLopt's SLSQP): a damped-BFGS model of the
//! Lagrangian's Hessian, one QP of the linearised problem a step (solved by
//! [`crate::qp`]; an elastic QP where the linearisation is inconsistent), and a
//! backtracking line search on the ℓ1 merit function with Powell's penalty
//! update. Pure Rust: no C build.
//!
//! Constraints are `h(x) = 0` and `g(x) ≤ 0`; the problem supplies values and
//! Jacobians at a point in one call (the stance problem gets both from one
//! simulation), the objective and its gradient in another.

mod merit;
mod step;
#[cfg(test)]
mod tests;

use merit::Penalties;
use nalgebra::{DMatrix, DVector};
use step::qp_step;

/// Constraint values and their Jacobians at one point.
#[derive(Clone, Debug)]
pub struct Linearised {
    /// `h(x)`, to be zero.
    pub equality: DVector<f64>,
    /// `g(x)`, to be ≤ 0.
    pub inequality: DVector<f64>,
    /// `∂h/∂x`, one row per constraint.
    pub equality_jacobian: DMatrix<f64>,
    /// `∂g/∂x`, one row per constraint.
    pub inequality_jacobian: DMatrix<f64>,
}

impl Linearised {
    /// Whether every value and Jacobian entry is finite.
    pub fn is_finite(&self) -> bool {
        [
            self.equality.as_slice(),
            self.inequality.as_slice(),
            self.equality_jacobian.as_slice(),
            self.inequality_jacobian.as_slice(),
        ]
        .into_iter()
        .all(|m| m.iter().all(|v| v.is_finite()))
    }

    /// The largest violation: `max(|h|, g⁺)`, infinite where a value is NaN.
    pub fn violation(&self) -> f64 {
        let values = self
            .equality
            .iter()
            .map(|h| h.abs())
            .chain(self.inequality.iter().copied());
        values.fold(
            0.0_f64,
            |m, v| if v.is_nan() { f64::INFINITY } else { m.max(v) },
        )
    }
}

/// A problem for [`minimize`].
pub trait Problem {
    /// Number of variables.
    fn dimension(&self) -> usize;
    /// Lower and upper bounds on each variable.
    fn bounds(&self) -> (Vec<f64>, Vec<f64>);
    /// The objective and its gradient.
    fn objective(&self, x: &[f64]) -> (f64, DVector<f64>);
    /// The constraints and their Jacobians.
    fn linearise(&self, x: &[f64]) -> Linearised;
}

/// Stopping rules of [`minimize`].
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// Largest constraint violation (in the problem's units) of an accepted point.
    pub feasibility_tolerance: f64,
    /// Converged when the QP step is below this times `max(1, |x|∞)`.
    pub step_tolerance: f64,
    /// Converged at a feasible point when the QP step's predicted decrease of
    /// the merit function, or a step below `1e3 ×` the step tolerance, changes
    /// the objective by less than this times `max(1, |f|)`.
    pub objective_tolerance: f64,
    /// Most points at which the constraints are evaluated.
    pub max_evaluations: u32,
    /// A violation above which a run whose violation no longer decreases is
    /// called locally infeasible ([`Ending::InfeasibleStall`]).
    pub stall_violation: f64,
}

/// How [`minimize`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// The QP step vanished at a feasible point.
    StepConverged,
    /// At a feasible point, the step would change the objective (or the merit
    /// function's model of it) by less than the tolerance.
    ObjectiveConverged,
    /// The line search found no decrease of the merit function.
    LineSearchFailed,
    /// The linearised problem had no solution, even relaxed.
    QpFailed,
    /// The evaluation limit was reached.
    EvaluationLimit,
    /// Far from feasible, the violation stopped decreasing (a locally
    /// infeasible problem).
    InfeasibleStall,
}

/// Iterations without a 1 % decrease of the violation after which a point
/// still violating by more than [`Settings::stall_violation`] ends the run.
const STALL_ITERATIONS: u32 = 30;

/// Tracks the best violation seen, for [`Ending::InfeasibleStall`].
struct InfeasibilityProgress {
    best: f64,
    since: u32,
}

impl InfeasibilityProgress {
    fn new(violation: f64) -> Self {
        Self {
            best: violation,
            since: 0,
        }
    }

    /// Records `violation`; whether the run has stalled far from feasible.
    fn stalled(&mut self, violation: f64, settings: &Settings) -> bool {
        if violation < 0.99 * self.best {
            self.best = violation;
            self.since = 0;
        } else {
            self.since += 1;
        }
        self.since >= STALL_ITERATIONS && violation > settings.stall_violation
    }
}

/// The result of [`minimize`]: its last accepted point.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The point.
    pub x: Vec<f64>,
    /// Its objective.
    pub objective: f64,
    /// Its largest constraint violation.
    pub violation: f64,
    /// Points at which the constraints were evaluated.
    pub evaluations: u32,
    /// SQP iterations (QPs solved).
    pub iterations: u32,
    /// Why it stopped.
    pub ending: Ending,
}

/// Armijo fraction of the predicted merit decrease a step must achieve.
const ARMIJO: f64 = 1e-4;
/// Most step reductions (each by a factor in [0.1, 0.5]) in one line search.
const BACKTRACKS: u32 = 8;

/// `∇f + ∂hᵀλ + ∂gᵀμ` (μ given by its nonzero rows).
fn lagrangian_gradient(
    gradient: &DVector<f64>,
    lin: &Linearised,
    lambda: &DVector<f64>,
    mu: &[(usize, f64)],
) -> DVector<f64> {
    let mut out = gradient + lin.equality_jacobian.tr_mul(lambda);
    for &(j, m) in mu {
        out += lin.inequality_jacobian.row(j).transpose() * m;
    }
    out
}

/// Powell's damped BFGS update of `b` with step `s` and gradient change `y`
/// (both finite: [`minimize`] takes no point with non-finite derivatives):
/// stays positive definite whatever the curvature along `s`.
fn damped_bfgs(b: &mut DMatrix<f64>, s: &DVector<f64>, y: &DVector<f64>) {
    let bs = &*b * s;
    let sbs = s.dot(&bs);
    if sbs <= f64::MIN_POSITIVE {
        return;
    }
    let sy = s.dot(y);
    let theta = if sy >= 0.2 * sbs {
        1.0
    } else {
        0.8 * sbs / (sbs - sy)
    };
    let r = y * theta + &bs * (1.0 - theta);
    let sr = s.dot(&r);
    if sr <= f64::MIN_POSITIVE {
        return;
    }
    *b += &r * r.transpose() / sr - &bs * bs.transpose() / sbs;
}

/// Minimises the problem from `start` (clamped into the bounds).
pub fn minimize<P: Problem>(problem: &P, start: &[f64], settings: &Settings) -> Outcome {
    let n = problem.dimension();
    let bounds = problem.bounds();
    let mut x: Vec<f64> = start
        .iter()
        .zip(bounds.0.iter().zip(&bounds.1))
        .map(|(&v, (&lo, &hi))| v.max(lo).min(hi))
        .collect();
    let mut lin = problem.linearise(&x);
    let mut evaluations = 1;
    let (mut f, mut gradient) = problem.objective(&x);
    let mut hessian = DMatrix::identity(n, n);
    let mut penalties = Penalties::new(lin.equality.len());
    let mut iterations = 0;
    let mut violation = lin.violation();
    let mut progress = InfeasibilityProgress::new(violation);
    let ending = loop {
        if evaluations >= settings.max_evaluations {
            break Ending::EvaluationLimit;
        }
        if progress.stalled(violation, settings) {
            break Ending::InfeasibleStall;
        }
        iterations += 1;
        let Ok(step) = qp_step(&hessian, &gradient, &lin, &x, &bounds) else {
            break Ending::QpFailed;
        };
        if !step.d.iter().all(|v| v.is_finite()) {
            break Ending::QpFailed;
        }
        let (d, lambda, mu) = (&step.d, &step.lambda, &step.mu);
        let x_scale = x.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        let feasible = violation <= settings.feasibility_tolerance;
        if feasible && d.amax() <= settings.step_tolerance * x_scale {
            break Ending::StepConverged;
        }
        penalties.update(&step);
        let merit = f + penalties.of(&lin);
        let predicted = penalties.predicted_change(&gradient, &lin, &step);
        if !predicted.is_finite() {
            break Ending::QpFailed;
        }
        let predicted = predicted.min(0.0);
        if feasible && -predicted <= settings.objective_tolerance * f.abs().max(1.0) {
            break Ending::ObjectiveConverged;
        }
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..=BACKTRACKS {
            let trial: Vec<f64> = x.iter().zip(d.iter()).map(|(v, s)| v + alpha * s).collect();
            let trial_lin = problem.linearise(&trial);
            evaluations += 1;
            let (trial_f, trial_gradient) = problem.objective(&trial);
            let trial_merit = trial_f + penalties.of(&trial_lin);
            // A point with any non-finite value or derivative is never taken
            // (it would poison the Hessian model and hide violated rows).
            let usable = trial_lin.is_finite() && trial_gradient.iter().all(|g| g.is_finite());
            if usable && trial_merit <= merit + ARMIJO * alpha * predicted {
                accepted = Some((trial, trial_lin, trial_f, trial_gradient));
                break;
            }
            if evaluations >= settings.max_evaluations {
                break;
            }
            // Minimiser of the quadratic through the merit, its predicted slope
            // and the trial, kept within [0.1, 0.5] of the step.
            let curvature = trial_merit - merit - alpha * predicted;
            let shrink = if curvature > 0.0 && usable && trial_merit.is_finite() {
                (-predicted * alpha / (2.0 * curvature)).clamp(0.1, 0.5)
            } else {
                0.1
            };
            alpha *= shrink;
        }
        let Some((x_new, lin_new, f_new, gradient_new)) = accepted else {
            break if evaluations >= settings.max_evaluations {
                Ending::EvaluationLimit
            } else {
                Ending::LineSearchFailed
            };
        };
        let s = DVector::from_iterator(n, x_new.iter().zip(&x).map(|(a, b)| a - b));
        let y = lagrangian_gradient(&gradient_new, &lin_new, lambda, mu)
            - lagrangian_gradient(&gradient, &lin, lambda, mu);
        damped_bfgs(&mut hessian, &s, &y);
        let change = (f_new - f).abs();
        x = x_new;
        lin = lin_new;
        f = f_new;
        gradient = gradient_new;
        violation = lin.violation();
        let feasible = violation <= settings.feasibility_tolerance;
        if feasible
            && change <= settings.objective_tolerance * f.abs().max(1.0)
            && s.amax() <= 1e3 * settings.step_tolerance * x_scale
        {
            break Ending::ObjectiveConverged;
        }
    };
    Outcome {
        violation,
        x,
        objective: f,
        evaluations,
        iterations,
        ending,
    }
}
