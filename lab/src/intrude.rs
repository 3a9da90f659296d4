//! `granhop intrude`: the plate-intrusion experiment of thesis Chapter 2. Settles
//! (or loads from the bed cache) the config's bed, drives the plate from above
//! the surface to the final depth with a progress bar, and writes
//! `forces.csv`, `summary.json` and the stress-against-depth plot.

use crate::beds::settled_bed;
use crate::intrude_config::{load_intrude, IntrudeConfig};
use crate::LabRequest;
use crate::{check_path, drive, fit_alpha, place_plate, DriveProgress, Intrusion, LinearFit};
use anyhow::Context;
use granhop_report::progress::Progress;
use granhop_report::{plot_stress, StressLine, StressPlot};
use serde_json::json;
use std::path::Path;
use std::time::Instant;

/// Header of `forces.csv`.
pub const FORCES_CSV_HEADER: &str =
    "t_s,depth_m,plate_x_m,plate_z_m,fx_n,fy_n,fz_n,torque_y_n_m,sigma_x_n_per_cm2,sigma_z_n_per_cm2";

/// N/m³ in N/cm³, Pa in N/cm².
const PER_CM3: f64 = 1e-6;
const PER_CM2: f64 = 1e-4;

/// Runs the experiment and writes its outputs; prints α.
pub fn intrude(request: &LabRequest) -> anyhow::Result<()> {
    let cfg: IntrudeConfig = load_intrude(&request.config, &request.overrides)?;
    // A path through a wall is refused before minutes of settling.
    check_path(cfg.bed.box_size_m, &cfg.plate, &cfg.intrusion)?;
    let started = Instant::now();
    let speed = cfg.intrusion.speed_mps;
    let prepared = settled_bed(&cfg.bed, &cfg.contact, &cfg.step, speed, &request.bed_cache)?;
    let settle_wall_s = started.elapsed().as_secs_f64();
    let plate = place_plate(
        &prepared.world,
        cfg.bed.box_size_m,
        &cfg.plate,
        &cfg.intrusion,
    );
    let (start_center, start_lowest_z) = (plate.center, plate.lowest_z());
    let mut world = prepared.world.with_intruders(vec![plate]);
    world.intruder_law = cfg.plate.friction.map(|mu| cfg.contact.with_friction(mu));
    world.check_intruders().context("placing the plate")?;
    let drive_started = Instant::now();
    let mut drive_bar = Progress::new("intruding");
    let intrusion = drive(&mut world, 0, &cfg.intrusion, &mut |p: DriveProgress| {
        let message = match p.depth_m {
            Some(d) => format!(
                "depth {:.2} of {:.2} cm",
                d * 100.0,
                p.final_depth_m * 100.0
            ),
            None => "above the surface".to_owned(),
        };
        drive_bar.update(p.descent_m / p.expected_descent_m, message);
    })?;
    drive_bar.finish();
    let drive_wall_s = drive_started.elapsed().as_secs_f64();
    let area = cfg.plate.size_m[0] * cfg.plate.size_m[1];
    let fits = fit_alpha(&intrusion, area, cfg.intrusion.fit_depth_m);
    std::fs::create_dir_all(&request.out_dir)
        .with_context(|| format!("creating {}", request.out_dir.display()))?;
    write_forces_csv(&request.out_dir.join("forces.csv"), &intrusion, area)?;
    let summary = json!({
        "config": request.config.display().to_string(),
        "overrides": request.overrides,
        "beta_deg": cfg.intrusion.beta_deg,
        "gamma_deg": cfg.intrusion.gamma_deg,
        "speed_mps": speed,
        "alpha_x_n_per_cm3": fits.map(|f| f.0.slope * PER_CM3),
        "alpha_z_n_per_cm3": fits.map(|f| f.1.slope * PER_CM3),
        "r_squared_x": fits.map(|f| f.0.r_squared),
        "r_squared_z": fits.map(|f| f.1.r_squared),
        "fit_depth_m": cfg.intrusion.fit_depth_m,
        "samples_in_fit": fits.map(|f| f.1.samples),
        "surface_z_m": intrusion.surface_z_m,
        "plate_start_center_m": [start_center.x, start_center.y, start_center.z],
        "plate_start_lowest_z_m": start_lowest_z,
        "stray_contacts": intrusion.stray_contacts,
        "plate_area_m2": area,
        "plate_size_m": cfg.plate.size_m,
        "plate_friction": cfg.plate.friction,
        "plate_mass_kg": cfg.plate.mass_kg,
        "spheres": world.particles().len(),
        "dt_s": cfg.step.dt_s,
        "intrusion_steps": intrusion.steps,
        "bed_snapshot": prepared.snapshot.display().to_string(),
        "bed_key": format!("{:016x}", prepared.key),
        "bed_settled_steps": prepared.settled_steps,
        "settle_wall_time_s": settle_wall_s,
        "intrusion_wall_time_s": drive_wall_s,
        "threads": rayon::current_num_threads(),
        "contact": cfg.contact,
    });
    std::fs::write(
        request.out_dir.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    let plot = StressPlot {
        title: format!(
            "Plate stress, β = {}°, γ = {}°, {} cm/s",
            cfg.intrusion.beta_deg,
            cfg.intrusion.gamma_deg,
            speed * 100.0
        ),
        samples: intrusion
            .samples
            .iter()
            .map(|s| {
                let stress = s.force_n / area * PER_CM2;
                (
                    (intrusion.surface_z_m - s.center_m.z) * 100.0,
                    stress.x,
                    stress.z,
                )
            })
            .collect(),
        spread: Vec::new(),
        fits: fits.map(|(x, z)| (stress_line(&x), stress_line(&z))),
        fit_range_cm: cfg.intrusion.fit_depth_m.map(|d| d * 100.0),
    };
    plot_stress(&plot, &request.out_dir.join("stress.png"))?;
    match fits {
        Some((x, z)) => println!(
            "alpha_z = {:.4} N/cm^3 (R² {:.3}), alpha_x = {:.4} N/cm^3 (R² {:.3}) over {:.1}–{:.1} cm; \
             intrusion {drive_wall_s:.1} s wall",
            z.slope * PER_CM3,
            z.r_squared,
            x.slope * PER_CM3,
            x.r_squared,
            cfg.intrusion.fit_depth_m[0] * 100.0,
            cfg.intrusion.fit_depth_m[1] * 100.0,
        ),
        None => println!("no samples in the fit range: alpha not fitted"),
    }
    println!(
        "wrote {}/{{forces.csv, summary.json, stress.png, stress.svg}}",
        request.out_dir.display()
    );
    Ok(())
}

/// A fit in plot units (depth in cm, stress in N/cm²).
fn stress_line(fit: &LinearFit) -> StressLine {
    StressLine {
        slope_n_per_cm3: fit.slope * PER_CM3,
        intercept_n_per_cm2: fit.intercept * PER_CM2,
        r_squared: fit.r_squared,
    }
}

fn write_forces_csv(path: &Path, intrusion: &Intrusion, area_m2: f64) -> anyhow::Result<()> {
    let mut out = String::with_capacity(128 * intrusion.samples.len());
    out.push_str(FORCES_CSV_HEADER);
    out.push('\n');
    for s in &intrusion.samples {
        let stress = s.force_n / area_m2 * PER_CM2;
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            s.t_s,
            intrusion.surface_z_m - s.center_m.z,
            s.center_m.x,
            s.center_m.z,
            s.force_n.x,
            s.force_n.y,
            s.force_n.z,
            s.torque_n_m.y,
            stress.x,
            stress.z
        ));
    }
    std::fs::write(path, out).with_context(|| format!("writing {}", path.display()))
}
