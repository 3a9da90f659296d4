//! `granhop rft-compare`: the RFT plate model ([`RftPlate`]) on
//! the trajectory of a finished `granhop intrude` run, against its DEM force.
//! Writes `rft_compare.csv`, `rft_compare.json` (the relative difference over
//! the run's fit depth range) and `rft_compare.png`.

use crate::csv_columns::read_columns;
use crate::plate_velocity;
use crate::rft_plate::RftPlate;
use anyhow::{bail, Context};
use granhop_model::RftModel;
use granhop_report::{plot_force_compare, ForceCompare, ForcePair};
use std::fmt::Write as _;
use std::path::Path;

/// Relative difference of RFT against DEM over the samples in range:
/// `Σ|F_rft − F_dem| / Σ|F_dem|`, and the largest pointwise `|ΔF| / |F_dem|`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Difference {
    /// Aggregate relative difference.
    pub relative: f64,
    /// Largest pointwise relative difference.
    pub max_pointwise: f64,
    /// Mean RFT over mean DEM force.
    pub ratio_of_means: f64,
}

fn difference(pairs: &[ForcePair], k: usize) -> Difference {
    let dem: f64 = pairs.iter().map(|p| p.dem_n[k].abs()).sum();
    let diff: f64 = pairs.iter().map(|p| (p.rft_n[k] - p.dem_n[k]).abs()).sum();
    Difference {
        relative: diff / dem,
        max_pointwise: pairs
            .iter()
            .map(|p| (p.rft_n[k] - p.dem_n[k]).abs() / p.dem_n[k].abs())
            .fold(0.0, f64::max),
        ratio_of_means: pairs.iter().map(|p| p.rft_n[k]).sum::<f64>()
            / pairs.iter().map(|p| p.dem_n[k]).sum::<f64>(),
    }
}

/// Compares the run in `run_dir` with the RFT model in `coefficients`; writes
/// into `run_dir`.
pub fn rft_compare(run_dir: &Path, coefficients: &Path) -> anyhow::Result<()> {
    let summary_path = run_dir.join("summary.json");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&summary_path)
            .with_context(|| format!("reading {}", summary_path.display()))?,
    )
    .with_context(|| format!("parsing {}", summary_path.display()))?;
    let config = summary["config"]
        .as_str()
        .with_context(|| format!("{}: no config", summary_path.display()))?;
    let overrides: Vec<String> = summary["overrides"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(str::to_owned))
                .collect()
        })
        .unwrap_or_default();
    let cfg = crate::intrude_config::load_intrude(Path::new(config), &overrides)?;
    let model = RftModel::load(coefficients)?;
    let plate = RftPlate {
        length_m: cfg.plate.size_m[0],
        width_m: cfg.plate.size_m[1],
        beta_rad: cfg.intrusion.beta_deg.to_radians(),
    };
    let v = plate_velocity(&cfg.intrusion);
    let forces_path = run_dir.join("forces.csv");
    let samples: Vec<ForcePair> = read_columns(&forces_path, ["depth_m", "fx_n", "fz_n"])?
        .into_iter()
        .map(|[depth, fx, fz]| ForcePair {
            depth_cm: depth * 100.0,
            dem_n: [fx, fz],
            rft_n: plate.force_n(&model, depth, [v.x, v.z]),
        })
        .collect();
    let [from, to] = cfg.intrusion.fit_depth_m;
    let in_range: Vec<ForcePair> = samples
        .iter()
        .copied()
        .filter(|s| (from * 100.0..=to * 100.0).contains(&s.depth_cm))
        .collect();
    if in_range.is_empty() {
        bail!(
            "{}: no samples between {from} and {to} m deep",
            forces_path.display()
        );
    }
    let z = difference(&in_range, 1);
    // Straight up or down, the RFT gives no F_x: nothing to compare.
    let horizontal = v.x.abs() > 1e-9 * v.norm();
    let x = horizontal.then(|| difference(&in_range, 0));
    let mut csv = String::from("depth_m,dem_fx_n,dem_fz_n,rft_fx_n,rft_fz_n\n");
    for s in &samples {
        writeln!(
            csv,
            "{},{},{},{},{}",
            s.depth_cm / 100.0,
            s.dem_n[0],
            s.dem_n[1],
            s.rft_n[0],
            s.rft_n[1]
        )?;
    }
    std::fs::write(run_dir.join("rft_compare.csv"), csv)?;
    let json = serde_json::json!({
        "coefficients": coefficients.display().to_string(),
        "beta_deg": cfg.intrusion.beta_deg,
        "gamma_deg": cfg.intrusion.gamma_deg,
        "depth_range_m": [from, to],
        "samples": in_range.len(),
        "fz": z,
        "fx": x,
    });
    std::fs::write(
        run_dir.join("rft_compare.json"),
        serde_json::to_string_pretty(&json)?,
    )?;
    let fx_words = x.map_or("no F_x (vertical motion)".to_owned(), |x| {
        format!("F_x by {:.0} %", x.relative * 100.0)
    });
    let title = format!(
        "DEM vs RFT, β = {}°, γ = {}°: F_z differs by {:.0} %, {fx_words} over {:.1}–{:.1} cm",
        cfg.intrusion.beta_deg,
        cfg.intrusion.gamma_deg,
        z.relative * 100.0,
        from * 100.0,
        to * 100.0
    );
    plot_force_compare(
        &ForceCompare {
            title,
            samples,
            range_cm: [from * 100.0, to * 100.0],
        },
        &run_dir.join("rft_compare.png"),
    )?;
    let fx_line = x.map_or("F_x: none from RFT (vertical motion)".to_owned(), |x| {
        format!(
            "F_x: RFT vs DEM {:.1} % (ratio of means {:.3})",
            x.relative * 100.0,
            x.ratio_of_means
        )
    });
    println!(
        "F_z: RFT vs DEM {:.1} % (largest pointwise {:.0} %, ratio of means {:.3}); {fx_line}; \
         over {:.1}–{:.1} cm, {} samples",
        z.relative * 100.0,
        z.max_pointwise * 100.0,
        z.ratio_of_means,
        from * 100.0,
        to * 100.0,
        in_range.len()
    );
    println!(
        "wrote {}/{{rft_compare.csv, rft_compare.json, rft_compare.png}}",
        run_dir.display()
    );
    Ok(())
}
