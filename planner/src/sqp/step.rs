//! One SQP step: the QP of the linearisation at a point (elastic where it is
//! inconsistent), solved on the rows near activity first.

use super::Linearised;
use crate::qp::{Qp, QpError, VIOLATION_TOLERANCE};
use nalgebra::{DMatrix, DVector};

/// Weight of the relaxation variable of the elastic QP.
const ELASTIC_WEIGHT: f64 = 100.0;
/// Inequality rows further below zero than this (in the problem's units) are
/// left out of a step's first QP; any the step then violates are added and
/// the QP solved again, so the step is the full QP's (or, after an infeasible
/// or cycling QP, the full elastic QP's).
const SCREEN: f64 = 0.1;

/// The QP of the linearisation at `x`: rows `−∂g d ≥ g` (for the inequality
/// rows `selected`), `d ≥ lo − x`, `−d ≥ x − hi` (finite bounds only), and
/// `∂h d = −h`, with `elastic` adding the relaxation variable `δ ∈ [0, 1]`:
/// the equality rows then hold only as `h(1 − δ) + ∂h d = 0` and the violated
/// inequality rows as `g(1 − δ) + ∂g d ≤ 0`.
fn subproblem(
    hessian: &DMatrix<f64>,
    gradient: &DVector<f64>,
    lin: &Linearised,
    x: &[f64],
    bounds: &(Vec<f64>, Vec<f64>),
    selected: &[usize],
    elastic: bool,
) -> Qp {
    let n = x.len();
    let nv = n + usize::from(elastic);
    let (lo, hi) = bounds;
    let finite_lo: Vec<usize> = (0..n).filter(|&i| lo[i].is_finite()).collect();
    let finite_hi: Vec<usize> = (0..n).filter(|&i| hi[i].is_finite()).collect();
    let m_g = selected.len();
    let rows = m_g + finite_lo.len() + finite_hi.len() + 2 * usize::from(elastic);
    let mut normals = DMatrix::zeros(rows, nv);
    let mut rhs = DVector::zeros(rows);
    for (k, &j) in selected.iter().enumerate() {
        let g = lin.inequality[j];
        for i in 0..n {
            normals[(k, i)] = -lin.inequality_jacobian[(j, i)];
        }
        rhs[k] = g;
        if elastic && g > 0.0 {
            normals[(k, n)] = g;
        }
    }
    let mut row = m_g;
    for &i in &finite_lo {
        normals[(row, i)] = 1.0;
        rhs[row] = lo[i] - x[i];
        row += 1;
    }
    for &i in &finite_hi {
        normals[(row, i)] = -1.0;
        rhs[row] = x[i] - hi[i];
        row += 1;
    }
    if elastic {
        normals[(row, n)] = 1.0;
        normals[(row + 1, n)] = -1.0;
        rhs[row + 1] = -1.0;
    }
    let m_h = lin.equality.len();
    let mut eq_normals = DMatrix::zeros(m_h, nv);
    let mut eq_rhs = DVector::zeros(m_h);
    eq_normals
        .view_mut((0, 0), (m_h, n))
        .copy_from(&lin.equality_jacobian);
    for k in 0..m_h {
        if elastic {
            eq_normals[(k, n)] = -lin.equality[k];
        }
        eq_rhs[k] = -lin.equality[k];
    }
    let mut g = DMatrix::zeros(nv, nv);
    g.view_mut((0, 0), (n, n)).copy_from(hessian);
    let mut a = DVector::zeros(nv);
    a.rows_mut(0, n).copy_from(gradient);
    if elastic {
        g[(n, n)] = ELASTIC_WEIGHT;
    }
    Qp {
        hessian: g,
        linear: a,
        equality_normals: eq_normals,
        equality_bounds: eq_rhs,
        inequality_normals: normals,
        inequality_bounds: rhs,
    }
}

/// A QP step: `d`, the multipliers `(λ, μ)` of `h` and `g` in
/// `∇f + ∂hᵀλ + ∂gᵀμ + B d = 0` (plus the bounds' multipliers, and the
/// relaxation's in an elastic step), and the linearised `g + ∂g d`.
pub(super) struct Step {
    /// The step.
    pub d: DVector<f64>,
    /// Multipliers of the equality rows.
    pub lambda: DVector<f64>,
    /// The nonzero μ, by row, in row order.
    pub mu: Vec<(usize, f64)>,
    /// `g + ∂g d`, every inequality row.
    pub reached: DVector<f64>,
}

pub(super) fn qp_step(
    hessian: &DMatrix<f64>,
    gradient: &DVector<f64>,
    lin: &Linearised,
    x: &[f64],
    bounds: &(Vec<f64>, Vec<f64>),
) -> Result<Step, QpError> {
    let n = x.len();
    let m_g = lin.inequality.len();
    let mut chosen: Vec<bool> = lin.inequality.iter().map(|&g| g >= -SCREEN).collect();
    let mut elastic = false;
    loop {
        let selected: Vec<usize> = (0..m_g).filter(|&j| chosen[j]).collect();
        let solved = match subproblem(hessian, gradient, lin, x, bounds, &selected, elastic).solve()
        {
            Ok(solved) => solved,
            Err(QpError::Infeasible | QpError::Cycling) if !elastic => {
                elastic = true;
                continue;
            }
            Err(e) => return Err(e),
        };
        let d = solved.x.rows(0, n).into_owned();
        let reached = &lin.inequality + &lin.inequality_jacobian * &d;
        let mut complete = true;
        for (c, &g) in chosen.iter_mut().zip(reached.iter()) {
            if !*c && g > VIOLATION_TOLERANCE {
                *c = true;
                complete = false;
            }
        }
        if !complete {
            continue;
        }
        // The QP's rows are `∂h d = −h` and `−∂g d ≥ g`: λ = −(its equality
        // multipliers), μ = its inequality multipliers.
        let lambda = -solved.equality_multipliers;
        let mu = selected
            .iter()
            .zip(solved.inequality_multipliers.iter())
            .filter(|(_, &m)| m != 0.0)
            .map(|(&j, &m)| (j, m))
            .collect();
        return Ok(Step {
            d,
            lambda,
            mu,
            reached,
        });
    }
}
