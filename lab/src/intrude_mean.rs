//! The mean stress–depth curve of `granhop intrude --seeds N`: each bed's
//! σ_x and σ_z (its `forces.csv`, read by column name) interpolated onto one
//! depth grid (the beds' surfaces differ, so their samples fall at other
//! depths), averaged with the spread across the beds, and fitted over the fit
//! range. On one grid the fitted slope is linear in the stresses, so the mean
//! curve's α is the mean of the beds' α on that grid; its R² says how
//! straight the response is once the force chains of single beds average out.

use crate::csv_columns::read_columns;
use crate::intrusion::{fit_line, LinearFit};
use crate::stats::mean_sd;
use anyhow::{bail, Context};
use granhop_report::render::write_whole;
use std::cmp::Ordering;
use std::path::Path;

/// One bed's stresses against depth, in sample order.
#[derive(Clone, Debug, PartialEq)]
pub struct BedCurve {
    /// `(depth m, σ_x N/cm², σ_z N/cm²)` per sample.
    pub samples: Vec<(f64, f64, f64)>,
}

/// The beds' mean curve and its fits.
#[derive(Clone, Debug, PartialEq)]
pub struct MeanCurve {
    /// `(depth m, [σ_x mean, σ_x sd, σ_z mean, σ_z sd] N/cm²)` per grid depth.
    pub points: Vec<(f64, [f64; 4])>,
    /// The fit of the mean σ_x over the fit range (slope in N/cm² per m).
    pub fit_x: LinearFit,
    /// The fit of the mean σ_z over the fit range.
    pub fit_z: LinearFit,
    /// Beds averaged.
    pub beds: usize,
}

/// The column names of `mean_curve.csv`.
pub const MEAN_CURVE_CSV_HEADER: &str = "depth_m,sigma_x_mean_n_per_cm2,sigma_x_sd_n_per_cm2,\
sigma_z_mean_n_per_cm2,sigma_z_sd_n_per_cm2,beds";

/// Reads a trial's `forces.csv` (columns `depth_m`, `sigma_x_n_per_cm2`,
/// `sigma_z_n_per_cm2`).
pub fn read_bed_curve(path: &Path) -> anyhow::Result<BedCurve> {
    let rows = read_columns(path, ["depth_m", "sigma_x_n_per_cm2", "sigma_z_n_per_cm2"])?;
    Ok(BedCurve {
        samples: rows.into_iter().map(|[d, x, z]| (d, x, z)).collect(),
    })
}

/// `curve`'s stresses at `depth` (within its range), linearly between the
/// samples around it; `cursor` is where the last lookup ended (depths ascend).
fn stresses_at(curve: &BedCurve, depth: f64, cursor: &mut usize) -> [f64; 2] {
    let s = &curve.samples;
    while *cursor + 2 < s.len() && s[*cursor + 1].0 < depth {
        *cursor += 1;
    }
    let (a, b) = (s[*cursor], s[*cursor + 1]);
    let t = if b.0 > a.0 {
        ((depth - a.0) / (b.0 - a.0)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    [a.1 + t * (b.1 - a.1), a.2 + t * (b.2 - a.2)]
}

/// The mean curve of `beds` (each with depths ascending, as a plate that
/// moves down gives) on a grid of their first bed's median depth step over
/// the depths all of them reach, fitted over `[from, to]` m.
pub fn mean_curve(beds: &[BedCurve], [from, to]: [f64; 2]) -> anyhow::Result<MeanCurve> {
    if beds.is_empty() || beds.iter().any(|b| b.samples.len() < 2) {
        bail!("the mean curve needs beds of two samples or more");
    }
    let descends = |w: &[(f64, f64, f64)]| {
        !matches!(
            w[1].0.partial_cmp(&w[0].0),
            Some(Ordering::Greater | Ordering::Equal)
        )
    };
    if beds.iter().any(|b| b.samples.windows(2).any(descends)) {
        bail!("a bed's depth does not grow from sample to sample: no curve against depth");
    }
    let mut steps: Vec<f64> = beds[0]
        .samples
        .windows(2)
        .map(|w| w[1].0 - w[0].0)
        .filter(|d| *d > 0.0)
        .collect();
    steps.sort_by(f64::total_cmp);
    let Some(&step) = steps.get(steps.len() / 2) else {
        bail!("the first bed's depth does not grow: no curve against depth");
    };
    let lo = beds.iter().map(|b| b.samples[0].0).fold(f64::MIN, f64::max);
    let hi = beds
        .iter()
        .map(|b| b.samples[b.samples.len() - 1].0)
        .fold(f64::MAX, f64::min);
    let count = ((hi - lo) / step).floor() as usize + 1;
    let mut cursors = vec![0; beds.len()];
    let points: Vec<(f64, [f64; 4])> = (0..count)
        .map(|k| {
            let depth = lo + k as f64 * step;
            let at: Vec<[f64; 2]> = beds
                .iter()
                .zip(&mut cursors)
                .map(|(bed, cursor)| stresses_at(bed, depth, cursor))
                .collect();
            let (x, sx) = mean_sd(&at.iter().map(|s| s[0]).collect::<Vec<_>>());
            let (z, sz) = mean_sd(&at.iter().map(|s| s[1]).collect::<Vec<_>>());
            (depth, [x, sx, z, sz])
        })
        .collect();
    let in_range = |k: usize| -> Vec<(f64, f64)> {
        points
            .iter()
            .filter(|(d, _)| (from..=to).contains(d))
            .map(|(d, s)| (*d, s[k]))
            .collect()
    };
    let fit = |k: usize, name: &str| {
        fit_line(&in_range(k)).with_context(|| {
            format!("the mean curve has under two depths in {from}–{to} m to fit {name}")
        })
    };
    Ok(MeanCurve {
        fit_x: fit(0, "σ_x")?,
        fit_z: fit(2, "σ_z")?,
        points,
        beds: beds.len(),
    })
}

/// Writes `curve` as `mean_curve.csv`, whole or not at all.
pub fn write_mean_curve_csv(path: &Path, curve: &MeanCurve) -> anyhow::Result<()> {
    let mut out = format!("{MEAN_CURVE_CSV_HEADER}\n");
    for (depth, [x, sx, z, sz]) in &curve.points {
        out.push_str(&format!("{depth},{x},{sx},{z},{sz},{}\n", curve.beds));
    }
    write_whole(path, |part| Ok(std::fs::write(part, out)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bed whose stresses are `k · depth` plus a wiggle of its own, sampled
    /// from `start` m down every 0.3 mm.
    fn bed(start: f64, k: f64, wiggle: f64) -> BedCurve {
        BedCurve {
            samples: (0..300)
                .map(|i| {
                    let d = start + i as f64 * 3e-4;
                    let w = wiggle * (d * 900.0).sin();
                    (d, 0.1 * k * d + w, k * d + w)
                })
                .collect(),
        }
    }

    #[test]
    fn beds_of_other_surfaces_average_on_one_grid_and_their_wiggles_cancel() {
        // Two beds of the same slope whose wiggles are opposite: the mean is straight.
        let beds = [bed(-0.004, 30.0, 0.15), bed(-0.0031, 30.0, -0.15)];
        let curve = mean_curve(&beds, [0.02, 0.075]).expect("mean curve");
        assert_eq!(curve.beds, 2);
        assert!(
            (curve.points[0].0 - -0.0031).abs() < 1e-12,
            "the deeper start"
        );
        let last = curve.points.last().expect("points").0;
        assert!(last <= -0.004 + 299.0 * 3e-4 + 1e-12, "the shallower end");
        assert!((curve.fit_z.slope - 30.0).abs() < 0.05, "{:?}", curve.fit_z);
        assert!((curve.fit_x.slope - 3.0).abs() < 0.05, "{:?}", curve.fit_x);
        let single = mean_curve(&beds[..1], [0.02, 0.075]).expect("one bed");
        assert!(curve.fit_z.r_squared > 0.999, "{:?}", curve.fit_z);
        assert!(single.fit_z.r_squared < 0.99, "{:?}", single.fit_z);
        // The spread is the beds' disagreement: at most √2 × their wiggle.
        let spread = curve.points.iter().map(|p| p.1[3]).fold(0.0, f64::max);
        assert!(
            spread > 0.2 && spread < 0.15 * 2f64.sqrt() + 1e-9,
            "{spread}"
        );
    }

    #[test]
    fn a_plate_that_does_not_go_deeper_has_no_curve_against_depth() {
        let mut flat = bed(0.0, 30.0, 0.0);
        for s in &mut flat.samples {
            s.0 = 0.03;
        }
        let mut back = bed(0.0, 30.0, 0.0);
        back.samples.reverse();
        for beds in [vec![flat], vec![back]] {
            let error = mean_curve(&beds, [0.02, 0.075]).expect_err("refused");
            assert!(error.to_string().contains("depth"), "{error}");
        }
    }

    #[test]
    fn forces_csv_is_read_by_column_name() {
        let dir = tempfile::tempdir().expect("dir");
        let path = dir.path().join("forces.csv");
        std::fs::write(
            &path,
            "sigma_z_n_per_cm2,t_s,depth_m,sigma_x_n_per_cm2\n1.5,0,0.01,0.25\n2.5,1,0.02,0.5\n",
        )
        .expect("write");
        let curve = read_bed_curve(&path).expect("read");
        assert_eq!(curve.samples, vec![(0.01, 0.25, 1.5), (0.02, 0.5, 2.5)]);
        std::fs::write(&path, "depth_m,sigma_x_n_per_cm2\n0.01,0.2\n").expect("write");
        let error = read_bed_curve(&path).expect_err("no sigma_z");
        assert!(error.to_string().contains("sigma_z_n_per_cm2"), "{error}");
    }
}
