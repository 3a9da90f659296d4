//! The ground model `granhop calibrate` fits from DEM intrusions and an
//! extraction of the robot's own foot in the run's bed (thesis Chapter 3's
//! DEM → RFT step, closed on this engine): the vertical spring `k_g` of the
//! planner (thesis Eq. 4.1), the bed's unloading compliance `c_u` (its push
//! as it lets the held foot go), the extraction drag `k_e`, and the rate term
//! `c` of the dynamic-RFT form `F = k d + c v²`, which the data shows at
//! hop speeds. Stored as a TOML file.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Version of the file layout (and of the fit procedure): a cached
/// calibration of another version is made again.
pub const CALIBRATION_VERSION: u32 = 3;

/// The fit of one intrusion speed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedFit {
    /// Intrusion speed, m/s.
    pub speed_mps: f64,
    /// `F = k d` through the origin over the fit depths, N/m.
    pub stiffness_n_per_m: f64,
    /// Its coefficient of determination.
    pub r_squared: f64,
    /// Samples in the fit.
    pub samples: usize,
}

/// The foot, held in the bed, let go as the lift-off lets it go.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReleaseTest {
    /// Depth of the foot's bottom, m.
    pub depth_m: f64,
    /// The load that held it (with its weight), N.
    pub held_force_n: f64,
    /// The upward acceleration it was pulled with, m/s².
    pub accel_mps2: f64,
    /// The grains' impulse on it until their force first fell to 0, N·s.
    pub impulse_n_s: f64,
    /// When that was, s after the pull began.
    pub release_time_s: f64,
}

/// A calibrated ground.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibratedGround {
    /// Layout version ([`CALIBRATION_VERSION`]).
    pub version: u32,
    /// Key of everything it was calibrated on (bed, contact law, step, foot,
    /// calibration settings), hexadecimal.
    pub key: String,
    /// The planner's vertical spring `k_g`: the grains' force on the free
    /// foot while it yields under a slowly rising load, `F = k d` through the
    /// origin (the yield force over depth of thesis Eq. 4.1: the foot yields
    /// while `u + m_f g > k_g |q_f|`), N/m.
    pub ground_stiffness_n_per_m: f64,
    /// Coefficient of determination of that fit.
    pub ground_r_squared: f64,
    /// The load's rise, N/s.
    pub load_rate_n_per_s: f64,
    /// `k_g` over the foot's area, N/cm³ (the thesis's α_z, for comparison).
    pub alpha_z_n_per_cm3: f64,
    /// The bed's unloading compliance `c_u` as it lets the held foot go
    /// (beyond the thesis, whose ground lets go at once): the push
    /// `F_h (1 − t²/t_c²)`, `t_c = √(2 c_u F_h / a)` of [`crate::Rebound`]
    /// fitted to the releases' impulses, m/N.
    pub unloading_compliance_m_per_n: f64,
    /// Coefficient of determination of the releases' impulses.
    pub unloading_r_squared: f64,
    /// The releases fitted.
    #[serde(rename = "release")]
    pub releases: Vec<ReleaseTest>,
    /// The extraction drag `k_e`: `−F = k_e d` through the origin on the way
    /// up, N/m.
    pub extraction_stiffness_n_per_m: f64,
    /// Coefficient of determination of the extraction fit.
    pub extraction_r_squared: f64,
    /// Extraction speed, m/s.
    pub extraction_speed_mps: f64,
    /// `F = k d + c v²` fitted over every intrusion speed at once: `k`, N/m.
    pub rate_fit_stiffness_n_per_m: f64,
    /// … and `c`, N·s²/m².
    pub rate_coefficient_n_s2_per_m2: f64,
    /// … and its coefficient of determination.
    pub rate_fit_r_squared: f64,
    /// Depths fitted over, m.
    pub fit_depth_m: [f64; 2],
    /// Undisturbed surface to floor under the foot, m.
    pub bed_depth_m: f64,
    /// One fit per intrusion speed.
    #[serde(rename = "speed")]
    pub speeds: Vec<SpeedFit>,
}

/// Why a calibration file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// It cannot be read.
    #[error("cannot read the calibration {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// It is not a calibration.
    #[error("invalid calibration {path}: {reason}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

impl CalibratedGround {
    /// Reads and checks a calibration file.
    pub fn load(path: &Path) -> Result<Self, CalibrationError> {
        let text = crate::input_file::read_text(path).map_err(|source| CalibrationError::Read {
            path: path.to_owned(),
            source,
        })?;
        let invalid = |reason: String| CalibrationError::Invalid {
            path: path.to_owned(),
            reason,
        };
        let model: Self = toml::from_str(&text).map_err(|e| invalid(e.to_string()))?;
        if model.version != CALIBRATION_VERSION {
            return Err(invalid(format!(
                "version {} (this build reads {CALIBRATION_VERSION}): calibrate again",
                model.version
            )));
        }
        if !(model.ground_stiffness_n_per_m.is_finite() && model.ground_stiffness_n_per_m > 0.0) {
            return Err(invalid(format!(
                "ground_stiffness_n_per_m = {} must be > 0",
                model.ground_stiffness_n_per_m
            )));
        }
        if !(model.unloading_compliance_m_per_n.is_finite()
            && model.unloading_compliance_m_per_n > 0.0)
        {
            return Err(invalid(format!(
                "unloading_compliance_m_per_n = {} must be > 0",
                model.unloading_compliance_m_per_n
            )));
        }
        if !(model.extraction_stiffness_n_per_m.is_finite()
            && model.extraction_stiffness_n_per_m >= 0.0)
        {
            return Err(invalid(format!(
                "extraction_stiffness_n_per_m = {} must be >= 0",
                model.extraction_stiffness_n_per_m
            )));
        }
        Ok(model)
    }

    /// The model as a file, each line of `header` a leading `#` comment.
    pub fn to_toml(&self, header: &str) -> String {
        let comments: String = header.lines().map(|l| format!("# {l}\n")).collect();
        let body = toml::to_string(self).expect("numbers, strings and tables always serialise");
        format!("{comments}{body}")
    }
}

/// `y = k x` by least squares: `(k, R²)` with R² against the mean of `y`
/// (`None` without a nonzero `x`).
pub fn fit_through_origin(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let sxx: f64 = points.iter().map(|p| p.0 * p.0).sum();
    if sxx.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let k = points.iter().map(|p| p.0 * p.1).sum::<f64>() / sxx;
    let residual: f64 = points.iter().map(|p| (p.1 - k * p.0).powi(2)).sum();
    Some((k, r_squared(points.iter().map(|p| p.1), residual)))
}

/// The unloading compliance `c_u` whose push ([`crate::Rebound`]) gives the
/// releases' impulses, `J = (2/3) F_h t_c = β √c_u` with
/// `β = (2/3) F_h^{3/2} √(2/a)`, by least squares in `√c_u`: `(c_u, R²)`
/// (`None` without a release the bed pushed).
pub fn fit_unloading_compliance(releases: &[ReleaseTest]) -> Option<(f64, f64)> {
    let beta = |r: &ReleaseTest| {
        2.0 / 3.0 * r.held_force_n.max(0.0).powf(1.5) * (2.0 / r.accel_mps2).sqrt()
    };
    let points: Vec<(f64, f64)> = releases.iter().map(|r| (beta(r), r.impulse_n_s)).collect();
    let (root, r2) = fit_through_origin(&points)?;
    (root > 0.0).then_some((root * root, r2))
}

/// `F = k d + c v²` by least squares over `(d, v, F)` points: `(k, c, R²)`
/// (`None` when depth and speed cannot be told apart, e.g. one speed only).
pub fn fit_depth_and_speed(points: &[(f64, f64, f64)]) -> Option<(f64, f64, f64)> {
    let (mut a11, mut a12, mut a22, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(d, v, f) in points {
        let w = v * v;
        a11 += d * d;
        a12 += d * w;
        a22 += w * w;
        b1 += d * f;
        b2 += w * f;
    }
    let det = a11 * a22 - a12 * a12;
    if !(det.is_finite() && det > 1e-12 * a11 * a22) {
        return None;
    }
    let k = (b1 * a22 - b2 * a12) / det;
    let c = (a11 * b2 - a12 * b1) / det;
    let residual: f64 = points
        .iter()
        .map(|&(d, v, f)| (f - k * d - c * v * v).powi(2))
        .sum();
    Some((k, c, r_squared(points.iter().map(|p| p.2), residual)))
}

fn r_squared(values: impl Iterator<Item = f64> + Clone, residual: f64) -> f64 {
    let n = values.clone().count() as f64;
    let mean = values.clone().sum::<f64>() / n;
    let total: f64 = values.map(|y| (y - mean).powi(2)).sum();
    if total > 0.0 {
        1.0 - residual / total
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_recover_exact_models() {
        let line: Vec<(f64, f64)> = (1..20)
            .map(|i| (i as f64 * 0.003, 1200.0 * i as f64 * 0.003))
            .collect();
        let (k, r2) = fit_through_origin(&line).expect("fit");
        assert!((k - 1200.0).abs() < 1e-9 && (r2 - 1.0).abs() < 1e-12);
        assert!(fit_through_origin(&[(0.0, 1.0)]).is_none());
        let releases: Vec<ReleaseTest> = [(20.0, 50.0), (45.0, 150.0), (30.0, 100.0)]
            .iter()
            .map(|&(held, accel)| {
                let push = crate::Rebound {
                    held_force_n: held,
                    compliance_m_per_n: 4e-6,
                    accel_mps2: accel,
                };
                ReleaseTest {
                    depth_m: 0.03,
                    held_force_n: held,
                    accel_mps2: accel,
                    impulse_n_s: push.impulse_n_s(1.0),
                    release_time_s: push.release_time_s(),
                }
            })
            .collect();
        let (c, r2) = fit_unloading_compliance(&releases).expect("fit");
        assert!(
            (c - 4e-6).abs() < 1e-18 && (r2 - 1.0).abs() < 1e-12,
            "{c} {r2}"
        );
        assert!(fit_unloading_compliance(&[]).is_none());
        let points: Vec<(f64, f64, f64)> = [0.1, 0.3, 1.0]
            .iter()
            .flat_map(|&v| {
                (1..20).map(move |i| {
                    let d = i as f64 * 0.003;
                    (d, v, 1200.0 * d + 45.0 * v * v)
                })
            })
            .collect();
        let (k, c, r2) = fit_depth_and_speed(&points).expect("fit");
        assert!((k - 1200.0).abs() < 1e-6 && (c - 45.0).abs() < 1e-6 && (r2 - 1.0).abs() < 1e-12);
        let one_speed: Vec<_> = points.iter().filter(|p| p.1 == 0.3).copied().collect();
        // One speed: c v² and k d are still told apart only by the depth's spread.
        assert!(fit_depth_and_speed(&one_speed).is_some());
    }

    #[test]
    fn a_file_round_trips_and_bad_values_are_named() {
        let model = CalibratedGround {
            version: CALIBRATION_VERSION,
            key: "00ff".into(),
            ground_stiffness_n_per_m: 1200.0,
            ground_r_squared: 0.9,
            load_rate_n_per_s: 100.0,
            alpha_z_n_per_cm3: 0.48,
            unloading_compliance_m_per_n: 4e-6,
            unloading_r_squared: 0.99,
            releases: vec![ReleaseTest {
                depth_m: 0.03,
                held_force_n: 27.0,
                accel_mps2: 100.0,
                impulse_n_s: 0.02,
                release_time_s: 0.001,
            }],
            extraction_stiffness_n_per_m: 40.0,
            extraction_r_squared: 0.9,
            extraction_speed_mps: 0.3,
            rate_fit_stiffness_n_per_m: 1150.0,
            rate_coefficient_n_s2_per_m2: 45.0,
            rate_fit_r_squared: 0.8,
            fit_depth_m: [0.01, 0.06],
            bed_depth_m: 0.1,
            speeds: vec![SpeedFit {
                speed_mps: 0.1,
                stiffness_n_per_m: 1200.0,
                r_squared: 0.9,
                samples: 50,
            }],
        };
        let dir = std::env::temp_dir().join(format!("granhop-calib-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp");
        let path = dir.join("calibration.toml");
        std::fs::write(&path, model.to_toml("a test")).expect("write");
        assert_eq!(CalibratedGround::load(&path).expect("loads"), model);
        let bad = CalibratedGround {
            ground_stiffness_n_per_m: -1.0,
            ..model
        };
        std::fs::write(&path, bad.to_toml("")).expect("write");
        let err = CalibratedGround::load(&path)
            .expect_err("refused")
            .to_string();
        assert!(err.contains("ground_stiffness_n_per_m = -1"), "{err}");
    }
}
