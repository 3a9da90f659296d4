//! The Fourier fit of thesis Chapter 3: from α tables of repeated sweeps to the
//! series of Eq. 3.1–3.2. The procedure is the thesis's: average the repeats,
//! take absolute values, mirror the measured half-plane |γ| ≤ π/2 onto
//! −π < γ < π, and fit `α(β, γ) = Σ A cos(2mβ + nγ) + B sin(2mβ + nγ)` with
//! |m|, |n| ≤ N over −π/2 < β < π/2. The coefficients are the least-squares
//! solution at the measured points (the author's script took an FFT of the data
//! interpolated onto a uniform grid instead; docs/VALIDATION.md compares both).

use crate::alpha_table::AlphaTable;
use granhop_model::rft::{FourierTerm, RftModel};
use nalgebra::DMatrix;
use std::f64::consts::{FRAC_PI_2, PI};

/// The highest order fitted: the thesis's sweeps sample β at six distinct
/// angles per period π, which resolve `cos 2mβ` up to m = 3.
pub const MAX_ORDER: u32 = 3;

/// Angles closer than this are the same sample, rad (the files round to 1e-3).
const SAME_ANGLE_RAD: f64 = 2e-3;

/// How the measured half-plane |γ| ≤ π/2 is mirrored onto π/2 < |γ| < π.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mirror {
    /// As the thesis author's fitting script: α(β, ±π − γ) = α(β, γ), β kept.
    Thesis,
    /// The mirror image of the scene in the vertical plane across the motion:
    /// α(−β, ±π − γ) = α(β, γ) (plate and velocity both mirrored).
    Scene,
}

/// One point of the fit domain: |α| at (β, γ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitPoint {
    /// Attack angle, rad.
    pub beta_rad: f64,
    /// Intrusion angle, rad, in −π … π.
    pub gamma_rad: f64,
    /// |α_z|, N/cm³.
    pub alpha_z_n_per_cm3: f64,
    /// |α_x|, N/cm³.
    pub alpha_x_n_per_cm3: f64,
    /// Whether the point was measured (not mirrored).
    pub measured: bool,
}

/// Why a fit could not be made.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum FitError {
    /// The order is not one this fit supports.
    #[error("Fourier order {0} is not supported: orders 1 to {MAX_ORDER}")]
    Order(u32),
    /// There are no points.
    #[error("no α values to fit")]
    NoPoints,
}

/// The fit domain of a (mean) table: absolute values; rows whose β differ by a
/// multiple of π (the same plate: the series has period π in β) averaged into
/// the first; every point with |γ| < π/2 also mirrored as `mirror` says.
pub fn fit_points(table: &AlphaTable, mirror: Mirror) -> Vec<FitPoint> {
    let mut rows: Vec<(f64, Vec<usize>)> = Vec::new();
    for (i, &beta) in table.beta_rad.iter().enumerate() {
        let same_plate = |b: f64| {
            let d = (beta - b) / PI;
            (d - d.round()).abs() * PI < SAME_ANGLE_RAD
        };
        match rows.iter_mut().find(|(b, _)| same_plate(*b)) {
            Some((_, members)) => members.push(i),
            None => rows.push((beta, vec![i])),
        }
    }
    let mut points = Vec::new();
    for (beta, members) in &rows {
        for (c, &gamma) in table.gamma_rad.iter().enumerate() {
            let mean_abs = |block: &Vec<Vec<f64>>| {
                members.iter().map(|&r| block[r][c]).sum::<f64>().abs() / members.len() as f64
            };
            let point = FitPoint {
                beta_rad: *beta,
                gamma_rad: gamma,
                alpha_z_n_per_cm3: mean_abs(&table.alpha_z_n_per_cm3),
                alpha_x_n_per_cm3: mean_abs(&table.alpha_x_n_per_cm3),
                measured: true,
            };
            points.push(point);
            if gamma.abs() < FRAC_PI_2 - SAME_ANGLE_RAD {
                let beta_mirrored = match mirror {
                    Mirror::Thesis => *beta,
                    Mirror::Scene => -*beta,
                };
                points.push(FitPoint {
                    beta_rad: beta_mirrored,
                    gamma_rad: PI.copysign(gamma) - gamma,
                    measured: false,
                    ..point
                });
            }
        }
    }
    points
}

/// The `(m, n)` pairs with `(m, n) > (0, 0)`: each stands for itself and
/// `(−m, −n)`, whose coefficients a real series ties to it.
fn pairs(order: u32) -> Vec<(i32, i32)> {
    let n = order as i32;
    (0..=n)
        .flat_map(|m| (-n..=n).map(move |k| (m, k)))
        .filter(|&(m, k)| m > 0 || k > 0)
        .collect()
}

/// The least-squares Fourier series of `order` through `points`, for α_z and
/// α_x. Directions the samples cannot tell apart (e.g. `sin 6β` on a π/6 grid)
/// get the minimum-norm solution, zero.
pub fn fit(points: &[FitPoint], order: u32) -> Result<RftModel, FitError> {
    if !(1..=MAX_ORDER).contains(&order) {
        return Err(FitError::Order(order));
    }
    if points.is_empty() {
        return Err(FitError::NoPoints);
    }
    let pairs = pairs(order);
    let design = DMatrix::from_fn(points.len(), 1 + 2 * pairs.len(), |r, c| {
        if c == 0 {
            return 1.0;
        }
        let (m, n) = pairs[(c - 1) / 2];
        let p = &points[r];
        let phase = 2.0 * f64::from(m) * p.beta_rad + f64::from(n) * p.gamma_rad;
        if (c - 1) % 2 == 0 {
            phase.cos()
        } else {
            phase.sin()
        }
    });
    let rhs = DMatrix::from_fn(points.len(), 2, |r, c| {
        if c == 0 {
            points[r].alpha_z_n_per_cm3
        } else {
            points[r].alpha_x_n_per_cm3
        }
    });
    let svd = design.svd(true, true);
    let cutoff = 1e-9 * svd.singular_values.max();
    let solution = svd
        .solve(&rhs, cutoff)
        .expect("both singular vector sets were computed");
    let coeff = |c: usize, k: usize| solution[(c, k)];
    let mut terms = vec![FourierTerm {
        m: 0,
        n: 0,
        a: coeff(0, 0),
        b: 0.0,
        c: coeff(0, 1),
        d: 0.0,
    }];
    for (i, &(m, n)) in pairs.iter().enumerate() {
        // The pair's cos and sin weights split evenly between (m, n) and (−m, −n):
        // cos is even in the phase, sin odd.
        let (cos_k, sin_k) = (1 + 2 * i, 2 + 2 * i);
        for sign in [1.0, -1.0] {
            terms.push(FourierTerm {
                m: if sign > 0.0 { m } else { -m },
                n: if sign > 0.0 { n } else { -n },
                a: coeff(cos_k, 0) / 2.0,
                b: sign * coeff(sin_k, 0) / 2.0,
                c: coeff(cos_k, 1) / 2.0,
                d: sign * coeff(sin_k, 1) / 2.0,
            });
        }
    }
    terms.sort_by_key(|t| (t.m, t.n));
    Ok(RftModel { order, terms })
}

/// Mean, standard deviation and largest value of absolute errors, N/cm³.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorStats {
    /// Mean of |error|.
    pub mean: f64,
    /// Standard deviation of |error| (population).
    pub sd: f64,
    /// Largest |error|.
    pub max: f64,
}

impl ErrorStats {
    fn of(errors: impl Iterator<Item = f64> + Clone) -> Self {
        let n = errors.clone().count().max(1) as f64;
        let mean = errors.clone().map(f64::abs).sum::<f64>() / n;
        let var = errors
            .clone()
            .map(|e| (e.abs() - mean).powi(2))
            .sum::<f64>()
            / n;
        Self {
            mean,
            sd: var.sqrt(),
            max: errors.map(f64::abs).fold(0.0, f64::max),
        }
    }
}

/// The fit error (model − data) at one point, N/cm³.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residual {
    /// Where.
    pub point: FitPoint,
    /// α_z error.
    pub z: f64,
    /// α_x error.
    pub x: f64,
}

/// `model` − data at every point.
pub fn residuals(model: &RftModel, points: &[FitPoint]) -> Vec<Residual> {
    points
        .iter()
        .map(|p| Residual {
            point: *p,
            z: model.alpha_z_n_per_cm3(p.beta_rad, p.gamma_rad) - p.alpha_z_n_per_cm3,
            x: model.alpha_x_n_per_cm3(p.beta_rad, p.gamma_rad) - p.alpha_x_n_per_cm3,
        })
        .collect()
}

/// The absolute-error statistics of α_z and α_x over `residuals` (thesis Fig. 3.7).
pub fn error_stats(residuals: &[Residual]) -> (ErrorStats, ErrorStats) {
    (
        ErrorStats::of(residuals.iter().map(|r| r.z)),
        ErrorStats::of(residuals.iter().map(|r| r.x)),
    )
}

#[cfg(test)]
mod tests;
