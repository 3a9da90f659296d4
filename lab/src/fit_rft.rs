//! `granhop fit-rft`: thesis Chapter 3's Fourier fit of α tables. Writes one
//! coefficient file per order (the format of `configs/thesis_rft_order2.toml`,
//! loadable as `ground.rft_coefficients`), the absolute-error statistics per
//! order (`fit_errors.csv`, Fig. 3.7 as `fit_errors.png`), an error map per
//! order (Fig. 3.4–3.6), and with `--compare` a term-by-term table against a
//! reference coefficient file.

use crate::alpha_table::AlphaTable;
use crate::rft_fit::{error_stats, fit, fit_points, residuals, Mirror, Residual};
use anyhow::Context;
use granhop_model::RftModel;
use granhop_report::{plot_error_map, plot_fit_errors, ErrorMap, ErrorPanel, OrderErrors};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Header of `fit_errors.csv`.
pub const FIT_ERRORS_CSV_HEADER: &str =
    "model,order,component,mean_abs_error_n_per_cm3,sd_abs_error_n_per_cm3,max_abs_error_n_per_cm3,points";

/// The error maps' colour scale, N/cm³ (the thesis's maps use ±0.1).
const MAP_LIMIT_N_PER_CM3: f64 = 0.1;

/// What `granhop fit-rft` was asked to do.
#[derive(Clone, Debug)]
pub struct FitRequest {
    /// α tables of repeated sweeps (averaged cell by cell).
    pub tables: Vec<PathBuf>,
    /// Fourier orders to fit.
    pub orders: Vec<u32>,
    /// How the measured half-plane is mirrored.
    pub mirror: Mirror,
    /// Output folder.
    pub out_dir: PathBuf,
    /// A coefficient file to compare with, term by term and by error.
    pub compare: Option<PathBuf>,
}

/// Runs the fit and writes its outputs; prints the errors.
pub fn fit_rft(request: &FitRequest) -> anyhow::Result<()> {
    let tables = request
        .tables
        .iter()
        .map(|p| AlphaTable::load(p).map(|t| (p.clone(), t)))
        .collect::<Result<Vec<_>, _>>()?;
    let mean = AlphaTable::mean(&tables)?;
    let points = fit_points(&mean, request.mirror);
    let reference = request
        .compare
        .as_deref()
        .map(|p| RftModel::load(p).map(|m| (p, m)))
        .transpose()?;
    std::fs::create_dir_all(&request.out_dir)
        .with_context(|| format!("creating {}", request.out_dir.display()))?;
    let sources = request
        .tables
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(" ");
    let mut csv = format!("{FIT_ERRORS_CSV_HEADER}\n");
    let mut order_errors = Vec::new();
    let mut written = Vec::new();
    for &order in &request.orders {
        let model = fit(&points, order)?;
        let res = residuals(&model, &points);
        let (z, x) = error_stats(&res);
        let file = format!("rft_order{order}.toml");
        let header = format!(
            "Order-{order} Fourier fit of |alpha| (thesis Eq. 3.1-3.2), written by granhop fit-rft.\n\
             alpha(beta, gamma) = sum A cos(2 m beta + n gamma) + B sin(2 m beta + n gamma); C, D for alpha_x.\n\
             Units: N/cm^3; angles in rad. Force direction: opposite to the plate's motion.\n\
             Data: mean of {sources}; mirror: {:?}; {} fit points.\n\
             Mean |error|: alpha_z {:.4}, alpha_x {:.4} N/cm^3.",
            request.mirror,
            points.len(),
            z.mean,
            x.mean
        );
        std::fs::write(request.out_dir.join(&file), model.to_toml(&header))?;
        written.push(file);
        for (component, s) in [("alpha_z", z), ("alpha_x", x)] {
            writeln!(
                csv,
                "fit,{order},{component},{},{},{},{}",
                s.mean,
                s.sd,
                s.max,
                res.len()
            )?;
        }
        let map_file = format!("error_map_order{order}.png");
        plot_error_map(
            &error_map(&format!("order-{order} fit"), &res),
            &request.out_dir.join(&map_file),
        )?;
        written.push(map_file);
        order_errors.push(OrderErrors {
            order,
            z: (z.mean, z.sd),
            x: (x.mean, x.sd),
        });
        println!(
            "order {order}: |error| alpha_z {:.4} ± {:.4}, alpha_x {:.4} ± {:.4} N/cm^3 (max {:.3}, {:.3}; {} points)",
            z.mean, z.sd, x.mean, x.sd, z.max, x.max, res.len()
        );
        if let Some((path, reference)) = &reference {
            if reference.order == order {
                let file = format!("compare_order{order}.csv");
                std::fs::write(
                    request.out_dir.join(&file),
                    compare_terms(&model, reference),
                )
                .with_context(|| format!("writing the comparison with {}", path.display()))?;
                written.push(file);
            }
        }
    }
    if let Some((path, reference)) = &reference {
        let res = residuals(reference, &points);
        let (z, x) = error_stats(&res);
        for (component, s) in [("alpha_z", z), ("alpha_x", x)] {
            writeln!(
                csv,
                "reference,{},{component},{},{},{},{}",
                reference.order,
                s.mean,
                s.sd,
                s.max,
                res.len()
            )?;
        }
        let map_file = "error_map_reference.png".to_owned();
        plot_error_map(
            &error_map(&format!("reference {}", path.display()), &res),
            &request.out_dir.join(&map_file),
        )?;
        written.push(map_file);
        println!(
            "reference {} (order {}): |error| alpha_z {:.4} ± {:.4}, alpha_x {:.4} ± {:.4} N/cm^3",
            path.display(),
            reference.order,
            z.mean,
            z.sd,
            x.mean,
            x.sd
        );
    }
    std::fs::write(request.out_dir.join("fit_errors.csv"), csv)?;
    plot_fit_errors(&order_errors, &request.out_dir.join("fit_errors.png"))?;
    written.extend(["fit_errors.csv".to_owned(), "fit_errors.png".to_owned()]);
    println!(
        "wrote {}/{{{}}}",
        request.out_dir.display(),
        written.join(", ")
    );
    Ok(())
}

fn error_map(what: &str, residuals: &[Residual]) -> ErrorMap {
    let panel = |name: &str, pick: fn(&Residual) -> f64| ErrorPanel {
        title: format!("{name}: fitted − data"),
        points: residuals
            .iter()
            .map(|r| (r.point.beta_rad, r.point.gamma_rad, pick(r)))
            .collect(),
    };
    ErrorMap {
        title: format!("Error map of the {what} (colour scale ±{MAP_LIMIT_N_PER_CM3} N/cm³)"),
        panels: vec![panel("α_z", |r| r.z), panel("α_x", |r| r.x)],
        limit: MAP_LIMIT_N_PER_CM3,
    }
}

/// `m,n` then each coefficient fitted, reference and difference; the terms of
/// both, in (m, n) order.
fn compare_terms(fitted: &RftModel, reference: &RftModel) -> String {
    let mut keys: Vec<(i32, i32)> = fitted
        .terms
        .iter()
        .chain(&reference.terms)
        .map(|t| (t.m, t.n))
        .collect();
    keys.sort_unstable();
    keys.dedup();
    let find = |model: &RftModel, key: (i32, i32)| {
        model
            .terms
            .iter()
            .find(|t| (t.m, t.n) == key)
            .map_or([0.0; 4], |t| [t.a, t.b, t.c, t.d])
    };
    let mut out = String::from("m,n");
    for name in ["A", "B", "C", "D"] {
        write!(out, ",{name}_fit,{name}_reference,{name}_difference").expect("to a String");
    }
    out.push('\n');
    for key in keys {
        let (f, r) = (find(fitted, key), find(reference, key));
        write!(out, "{},{}", key.0, key.1).expect("to a String");
        for k in 0..4 {
            write!(out, ",{},{},{}", f[k], r[k], f[k] - r[k]).expect("to a String");
        }
        out.push('\n');
    }
    out
}

/// The default output folder of `fit-rft`.
pub fn default_out_dir(first_table: &Path) -> PathBuf {
    let stem = first_table
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("alpha");
    PathBuf::from("runs").join(format!("fit-rft-{stem}"))
}
