//! Dense strictly convex quadratic programs, by Goldfarb and Idnani's dual
//! active-set method (Math. Programming 27, 1–33, 1983): the subproblems of the
//! SQP in [`crate::sqp`], a handful of variables and a few hundred rows.
//!
//! `min ½ xᵀ G x + aᵀ x` subject to `E x = e` and `C x ≥ c` (each row of the
//! constraint matrices is one constraint's normal), `G` positive definite. The
//! method starts from the unconstrained minimum and adds the most violated
//! constraint at a time, dropping active ones whose multipliers would turn
//! negative; it needs no feasible start and proves a problem infeasible when a
//! violated constraint can be neither reached nor freed. With so few variables
//! the active set's factors are kept by Gram–Schmidt (grown when a constraint
//! is added, rebuilt when one is dropped) instead of Givens rotations.

use nalgebra::{DMatrix, DVector};

/// A strictly convex QP (see the module documentation).
#[derive(Clone, Debug)]
pub struct Qp {
    /// `G`, n×n, positive definite.
    pub hessian: DMatrix<f64>,
    /// `a`, n.
    pub linear: DVector<f64>,
    /// Equality normals, one row each (m_e×n).
    pub equality_normals: DMatrix<f64>,
    /// Equality right-hand sides, m_e.
    pub equality_bounds: DVector<f64>,
    /// Inequality normals (`nᵀx ≥ b`), one row each (m_i×n).
    pub inequality_normals: DMatrix<f64>,
    /// Inequality right-hand sides, m_i.
    pub inequality_bounds: DVector<f64>,
}

/// A QP's minimiser and its Lagrange multipliers: at the solution
/// `G x + a = Eᵀλ + Cᵀμ` (`E`, `C`: the normals, one row each) with `μ ≥ 0`,
/// zero for inactive rows.
#[derive(Clone, Debug, PartialEq)]
pub struct QpSolution {
    /// The minimiser.
    pub x: DVector<f64>,
    /// Multipliers of the equality rows.
    pub equality_multipliers: DVector<f64>,
    /// Multipliers of the inequality rows (≥ 0).
    pub inequality_multipliers: DVector<f64>,
}

/// Why a QP has no solution.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum QpError {
    /// `G` is not positive definite.
    #[error("the QP's Hessian is not positive definite")]
    NotConvex,
    /// No point meets every constraint.
    #[error("the QP's constraints are inconsistent")]
    Infeasible,
    /// The active-set iteration did not end (degenerate rows).
    #[error("the QP's active-set iteration did not end")]
    Cycling,
    /// A coefficient is NaN or infinite.
    #[error("the QP has a coefficient that is not finite")]
    NotFinite,
}

/// A violation smaller than this (in the rows' own units) counts as met.
pub const VIOLATION_TOLERANCE: f64 = 1e-13;

/// A constraint in the active set: equality `i` with its sign, or inequality `i`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Active {
    Equality { row: usize, sign: f64 },
    Inequality { row: usize },
}

/// An orthonormal basis `Q₁` of `L⁻¹N` for the active normals `N` (`G = LLᵀ`)
/// with the upper triangle `R` of `L⁻¹N = Q₁R`: grown by Gram–Schmidt (two
/// passes) as constraints are added, rebuilt when one is dropped.
#[derive(Default)]
struct ActiveBasis {
    columns: Vec<DVector<f64>>,
    /// Column k of `R`: k + 1 entries.
    r: Vec<Vec<f64>>,
}

impl ActiveBasis {
    /// `(Q₁ᵀv, v − Q₁Q₁ᵀv)`.
    fn project(&self, v: &DVector<f64>) -> (Vec<f64>, DVector<f64>) {
        let mut coefficients = vec![0.0; self.columns.len()];
        let mut rest = v.clone();
        for _ in 0..2 {
            for (c, q) in coefficients.iter_mut().zip(&self.columns) {
                let dot = q.dot(&rest);
                rest.axpy(-dot, q, 1.0);
                *c += dot;
            }
        }
        (coefficients, rest)
    }

    /// Adds a column whose projection is `(coefficients, rest)`, `rest ≠ 0`.
    fn push(&mut self, mut coefficients: Vec<f64>, rest: DVector<f64>) {
        let norm = rest.norm();
        coefficients.push(norm);
        self.r.push(coefficients);
        self.columns.push(rest / norm);
    }

    /// The basis of the vectors `vs` (linearly independent).
    fn of(vs: &[DVector<f64>]) -> Self {
        let mut basis = Self::default();
        for v in vs {
            let (coefficients, rest) = basis.project(v);
            basis.push(coefficients, rest);
        }
        basis
    }

    /// `R⁻¹ b` by back substitution.
    fn solve_r(&self, b: &[f64]) -> Vec<f64> {
        let q = b.len();
        let mut x = b.to_vec();
        for k in (0..q).rev() {
            for j in k + 1..q {
                x[k] -= self.r[j][k] * x[j];
            }
            x[k] /= self.r[k][k];
        }
        x
    }
}

impl Qp {
    /// The normal (oriented: `nᵀx ≥ b`) and right-hand side of an active row.
    fn row(&self, c: Active) -> (DVector<f64>, f64) {
        match c {
            Active::Equality { row, sign } => (
                self.equality_normals.row(row).transpose() * sign,
                self.equality_bounds[row] * sign,
            ),
            Active::Inequality { row } => (
                self.inequality_normals.row(row).transpose(),
                self.inequality_bounds[row],
            ),
        }
    }

    /// Solves the QP (see the module documentation).
    pub fn solve(&self) -> Result<QpSolution, QpError> {
        let finite = |m: &[f64]| m.iter().all(|v| v.is_finite());
        if ![
            self.hessian.as_slice(),
            self.linear.as_slice(),
            self.equality_normals.as_slice(),
            self.equality_bounds.as_slice(),
            self.inequality_normals.as_slice(),
            self.inequality_bounds.as_slice(),
        ]
        .into_iter()
        .all(finite)
        {
            return Err(QpError::NotFinite);
        }
        let n = self.linear.len();
        let l = self
            .hessian
            .clone()
            .cholesky()
            .ok_or(QpError::NotConvex)?
            .l();
        let l_inverse = l.try_inverse().ok_or(QpError::NotConvex)?;
        let g_inverse = l_inverse.transpose() * &l_inverse;
        let mut x = -(&g_inverse * &self.linear);
        let mut active: Vec<Active> = Vec::new();
        let mut multipliers: Vec<f64> = Vec::new();
        // L⁻¹n of each active constraint, and their basis.
        let mut transformed: Vec<DVector<f64>> = Vec::new();
        let mut basis = ActiveBasis::default();
        let limit = 10 * (n + self.equality_bounds.len() + self.inequality_bounds.len()) + 50;
        let mut steps = 0;
        let mut pending_equalities = 0..self.equality_bounds.len();
        loop {
            // The next constraint to add: the equalities in turn, then the most
            // violated inequality.
            let next = match pending_equalities.next() {
                Some(row) => {
                    let s = self.equality_normals.row(row).transpose().dot(&x)
                        - self.equality_bounds[row];
                    let sign = if s > 0.0 { -1.0 } else { 1.0 };
                    Some(Active::Equality { row, sign })
                }
                None => {
                    let slacks = &self.inequality_normals * &x - &self.inequality_bounds;
                    slacks
                        .iter()
                        .enumerate()
                        .filter(|&(row, &s)| {
                            s < -VIOLATION_TOLERANCE
                                && !active.contains(&Active::Inequality { row })
                        })
                        .min_by(|a, b| a.1.total_cmp(b.1))
                        .map(|(row, _)| Active::Inequality { row })
                }
            };
            let Some(p) = next else { break };
            let (normal, bound) = self.row(p);
            let v = &l_inverse * &normal;
            let mut added = 0.0;
            loop {
                steps += 1;
                if steps > limit {
                    return Err(QpError::Cycling);
                }
                let slack = normal.dot(&x) - bound;
                // Primal direction z = L⁻ᵀ(I − Q₁Q₁ᵀ)L⁻¹n, dual direction r = R⁻¹Q₁ᵀL⁻¹n.
                let (coefficients, rest) = basis.project(&v);
                let z = l_inverse.tr_mul(&rest);
                let r = basis.solve_r(&coefficients);
                // Partial step: the active inequality whose multiplier reaches
                // zero first (equalities are never dropped).
                let partial = active
                    .iter()
                    .enumerate()
                    .filter(|(k, c)| matches!(c, Active::Inequality { .. }) && r[*k] > 0.0)
                    .map(|(k, _)| (k, (multipliers[k] / r[k]).max(0.0)))
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                let curvature = rest.norm_squared();
                let full = (curvature > 1e-14 * v.norm_squared())
                    .then(|| -slack / curvature)
                    .filter(|t| t.is_finite());
                let step = match (partial, full) {
                    (None, None) => {
                        if slack.abs() <= VIOLATION_TOLERANCE {
                            // A dependent equality that already holds.
                            break;
                        }
                        return Err(QpError::Infeasible);
                    }
                    (Some((k, t)), full) if full.is_none_or(|tf| t < tf) => (t, Some(k)),
                    (_, Some(t)) => (t, None),
                    (Some(_), None) => unreachable!("covered by the guard above"),
                };
                let t = step.0;
                x.axpy(t, &z, 1.0);
                for (u, rk) in multipliers.iter_mut().zip(&r) {
                    *u -= t * rk;
                }
                added += t;
                match step.1 {
                    Some(k) => {
                        // Drop constraint k (a dual or partial primal step).
                        active.remove(k);
                        multipliers.remove(k);
                        transformed.remove(k);
                        basis = ActiveBasis::of(&transformed);
                    }
                    None => {
                        active.push(p);
                        multipliers.push(added);
                        transformed.push(v);
                        basis.push(coefficients, rest);
                        break;
                    }
                }
            }
        }
        let mut equality_multipliers = DVector::zeros(self.equality_bounds.len());
        let mut inequality_multipliers = DVector::zeros(self.inequality_bounds.len());
        for (c, u) in active.iter().zip(multipliers) {
            match *c {
                Active::Equality { row, sign } => equality_multipliers[row] = sign * u,
                Active::Inequality { row } => inequality_multipliers[row] = u,
            }
        }
        Ok(QpSolution {
            x,
            equality_multipliers,
            inequality_multipliers,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn qp(g: &[f64], a: &[f64], eq: (&[f64], &[f64]), ineq: (&[f64], &[f64])) -> Qp {
        let n = a.len();
        Qp {
            hessian: DMatrix::from_row_slice(n, n, g),
            linear: DVector::from_row_slice(a),
            equality_normals: DMatrix::from_row_slice(eq.1.len(), n, eq.0),
            equality_bounds: DVector::from_row_slice(eq.1),
            inequality_normals: DMatrix::from_row_slice(ineq.1.len(), n, ineq.0),
            inequality_bounds: DVector::from_row_slice(ineq.1),
        }
    }

    /// The example of R's quadprog (`solve.QP`): minimise
    /// `−(0,5,0)ᵀx + ½xᵀx` with `Aᵀx ≥ (−8, 2, 0)`; solution (10, 22, 44)/21,
    /// multipliers (0, 5, 44)/21.
    #[test]
    fn solves_the_quadprog_example() {
        let a_t = [-4.0, -3.0, 0.0, 2.0, 1.0, 0.0, 0.0, -2.0, 1.0];
        let s = qp(
            &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            &[0.0, -5.0, 0.0],
            (&[], &[]),
            (&a_t, &[-8.0, 2.0, 0.0]),
        )
        .solve()
        .expect("solvable");
        let expected = [10.0 / 21.0, 22.0 / 21.0, 44.0 / 21.0];
        for (x, e) in s.x.iter().zip(expected) {
            assert!((x - e).abs() < 1e-12, "{} vs {expected:?}", s.x);
        }
        let mu = [0.0, 5.0 / 21.0, 44.0 / 21.0];
        for (u, e) in s.inequality_multipliers.iter().zip(mu) {
            assert!((u - e).abs() < 1e-12, "{}", s.inequality_multipliers);
        }
    }

    /// Equalities and inequalities together, checked through the KKT conditions.
    #[test]
    fn meets_the_kkt_conditions_with_equalities() {
        let p = qp(
            &[4.0, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, 2.0],
            &[1.0, -2.0, 3.0],
            (&[1.0, 1.0, 1.0], &[1.0]),
            (
                &[1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0],
                &[0.5, -0.2, 0.0],
            ),
        );
        let s = p.solve().expect("solvable");
        let stationarity = &p.hessian * &s.x + &p.linear
            - p.equality_normals.transpose() * &s.equality_multipliers
            - p.inequality_normals.transpose() * &s.inequality_multipliers;
        assert!(stationarity.amax() < 1e-12, "{stationarity}");
        assert!((s.x.sum() - 1.0).abs() < 1e-12);
        let slack = &p.inequality_normals * &s.x - &p.inequality_bounds;
        for (sl, mu) in slack.iter().zip(s.inequality_multipliers.iter()) {
            assert!(*sl > -1e-12 && *mu >= 0.0 && (sl * mu).abs() < 1e-12);
        }
        assert!(s.inequality_multipliers.amax() > 0.0, "some row active");
    }

    #[test]
    fn reports_inconsistent_rows() {
        let p = qp(
            &[1.0, 0.0, 0.0, 1.0],
            &[0.0, 0.0],
            (&[], &[]),
            (&[1.0, 0.0, -1.0, 0.0], &[1.0, 0.0]),
        );
        assert_eq!(p.solve(), Err(QpError::Infeasible));
        let q = qp(&[1.0, 2.0, 2.0, 1.0], &[0.0, 0.0], (&[], &[]), (&[], &[]));
        assert_eq!(q.solve(), Err(QpError::NotConvex));
        let r = qp(
            &[1.0, 0.0, 0.0, 1.0],
            &[f64::NAN, 0.0],
            (&[], &[]),
            (&[], &[]),
        );
        assert_eq!(r.solve(), Err(QpError::NotFinite));
    }
}
