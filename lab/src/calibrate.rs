//! `granhop calibrate CONFIG`: the ground model of thesis Chapter 3's DEM → RFT
//! step, closed on this engine for the run's own robot and bed. The robot's
//! foot (its box, at its place, its mass) rests on the settled bed free to
//! move in z under a load rising at `calibration.load_rate_n_per_s`: the
//! grains' force while it yields, over depth, is the planner's spring `k_g`
//! (the yield force of thesis Eq. 4.1, met as the robot's foot meets it:
//! under load, not at a set speed); let go on the way down as the lift-off
//! lets it go, the foot is pushed by the bed (its unloading compliance).
//! Then it is driven straight down at each `calibration.speeds_mps`
//! (the rate term `c` of `F = k d + c v²`) and pulled up once (the extraction
//! drag `k_e`). The fit is
//! cached content-addressed beside the beds (`ground-<key>/`), with its CSV
//! and plot; `granhop run` with `ground.model = "calibrated"` calls this.

use crate::beds::{settled_bed, setup_error};
use crate::intrude_config::{IntrusionSection, PlateSection};
use crate::{check_path, drive, place_plate, ForceSample, Intrusion};
use anyhow::{bail, Context};
use granhop_config::{ConfigError, GroundWorld, RunConfig};
use granhop_dem::{key_of, DemWorld, Intruder, Motion};
use granhop_model::calibrated_ground::{
    fit_depth_and_speed, fit_through_origin, fit_unloading_compliance, ReleaseTest,
};
use granhop_model::{CalibratedGround, SpeedFit};
use granhop_report::progress::Progress;
use granhop_report::{plot_calibration, CalibrationPlot, CalibrationSeries};
use granhop_sim::dem_hop::{first_contact_height, FLOOR_CLEARANCE_DIAMETERS};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

/// File names of a calibration, in its cache folder and in `--out`.
const FILES: [&str; 4] = [
    "calibration.toml",
    "calibration.csv",
    "calibration.png",
    "calibration.svg",
];

/// Header of `calibration.csv`.
pub const CALIBRATION_CSV_HEADER: &str = "run,speed_mps,t_s,depth_m,fz_n";

/// The foot starts this far above the bed's top, m.
const START_GAP_M: f64 = 0.002;

/// A contact that starts the depth count, N (as `granhop intrude`'s default).
const SURFACE_FORCE_N: f64 = 0.01;

/// N/m in N/cm³ for a foot of `area_m2`.
fn alpha_n_per_cm3(stiffness_n_per_m: f64, area_m2: f64) -> f64 {
    stiffness_n_per_m / area_m2 * 1e-6
}

/// The ground-model cache when none is named: `ground/` beside the bed cache.
pub fn ground_cache(bed_cache: &Path) -> PathBuf {
    bed_cache
        .parent()
        .map_or_else(|| PathBuf::from("ground"), |p| p.join("ground"))
}

/// A calibration ready to use.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// The model.
    pub model: CalibratedGround,
    /// Its `calibration.toml`.
    pub file: PathBuf,
    /// Whether it was made now (else loaded from the cache).
    pub made: bool,
}

/// The key of everything a calibration of `cfg` depends on.
fn calibration_key(cfg: &RunConfig, bed_seed: u64) -> u64 {
    let r = &cfg.robot;
    let bed = granhop_config::BedSection {
        seed: bed_seed,
        ..cfg.bed.clone()
    };
    key_of(&[
        &granhop_model::calibrated_ground::CALIBRATION_VERSION,
        &bed,
        &cfg.contact,
        &cfg.step,
        &[r.foot_width_m, r.foot_length_m, r.foot_thickness_m],
        &cfg.ground.foot_center_xy_m,
        &cfg.calibration,
    ])
}

/// The calibration of `cfg` from `cache`, made there first if missing (settling
/// its bed into `bed_cache` if need be).
pub fn calibrated(cfg: &RunConfig, bed_cache: &Path, cache: &Path) -> anyhow::Result<Calibration> {
    if cfg.ground.world != GroundWorld::Dem {
        return Err(ConfigError::Invalid {
            field: "ground.world",
            value: "rft".into(),
            reason: "the ground is calibrated on the DEM bed: set ground.world = \"dem\"".into(),
        }
        .into());
    }
    let seed = cfg.calibration.bed_seed.unwrap_or(cfg.bed.seed);
    let key = calibration_key(cfg, seed);
    let dir = cache.join(format!("ground-{key:016x}"));
    let file = dir.join(FILES[0]);
    if let Ok(model) = CalibratedGround::load(&file) {
        eprintln!("loaded the calibrated ground {}", file.display());
        return Ok(Calibration {
            model,
            file,
            made: false,
        });
    }
    let model = measure(cfg, seed, key, bed_cache, &dir)?;
    Ok(Calibration {
        model,
        file,
        made: true,
    })
}

/// Runs the intrusions and the extraction, fits, and writes the files into `dir`.
fn measure(
    cfg: &RunConfig,
    seed: u64,
    key: u64,
    bed_cache: &Path,
    dir: &Path,
) -> anyhow::Result<CalibratedGround> {
    let c = &cfg.calibration;
    let r = &cfg.robot;
    let [bx, by, _] = cfg.bed.box_size_m;
    let center = cfg.ground.foot_center_xy_m.unwrap_or([bx / 2.0, by / 2.0]);
    let plate = PlateSection {
        size_m: [r.foot_width_m, r.foot_length_m, r.foot_thickness_m],
        center_xy_m: Some(center),
        start_gap_m: START_GAP_M,
        friction: None,
        mass_kg: None,
    };
    let bed_section = granhop_config::BedSection {
        seed,
        ..cfg.bed.clone()
    };
    let fastest = c
        .speeds_mps
        .iter()
        .copied()
        .fold(c.extraction_speed_mps, f64::max);
    let bed = settled_bed(&bed_section, &cfg.contact, &cfg.step, fastest, bed_cache)?;
    let bed_depth_m = first_contact_height(&bed.world, center, [plate.size_m[0], plate.size_m[1]]);
    let clearance = FLOOR_CLEARANCE_DIAMETERS * 2.0 * cfg.bed.sphere_radius_m;
    if c.final_depth_m + clearance > bed_depth_m {
        return Err(ConfigError::Invalid {
            field: "calibration.final_depth_m",
            value: c.final_depth_m.to_string(),
            reason: format!(
                "the settled bed is {bed_depth_m:.4} m deep under the foot: the foot may go at most \
                 {:.4} m down ({FLOOR_CLEARANCE_DIAMETERS} sphere diameters above the floor); \
                 lower it or deepen the bed (bed.spheres, bed.box_size_m)",
                bed_depth_m - clearance
            ),
        }
        .into());
    }
    let runs: Vec<(String, f64, f64)> = c
        .speeds_mps
        .iter()
        .map(|&v| (format!("intrusion {v} m/s"), v, 90.0))
        .chain([(
            format!("extraction {} m/s", c.extraction_speed_mps),
            c.extraction_speed_mps,
            -90.0,
        )])
        .collect();
    let (ramp, releases) = load_ramp(&bed.world, cfg, center, c.final_depth_m)?;
    let mut results = Vec::with_capacity(runs.len() + 1);
    for (label, speed, gamma) in &runs {
        let section = IntrusionSection {
            beta_deg: 0.0,
            gamma_deg: *gamma,
            speed_mps: *speed,
            final_depth_m: c.final_depth_m,
            surface_force_n: SURFACE_FORCE_N,
            fit_depth_m: c.fit_depth_m,
            sample_interval_s: c.sample_interval_s,
        };
        check_path(cfg.bed.box_size_m, &plate, &section)?;
        let intrusion = drive_foot(&bed.world, cfg.bed.box_size_m, &plate, &section, label)?;
        results.push((label.clone(), *speed, intrusion));
    }
    let area = r.foot_area_m2();
    let in_range = |i: &Intrusion, sign: f64| -> Vec<(f64, f64)> {
        i.samples
            .iter()
            .map(|s| (i.surface_z_m - s.center_m.z, sign * s.force_n.z))
            .filter(|(d, _)| (c.fit_depth_m[0]..=c.fit_depth_m[1]).contains(d))
            .collect()
    };
    let yielding: Vec<(f64, f64)> = ramp
        .samples
        .windows(2)
        .filter(|w| {
            let speed = (w[1].center_m.z - w[0].center_m.z) / (w[1].t_s - w[0].t_s);
            speed < -YIELDING_SPEED_MPS
        })
        .map(|w| (ramp.surface_z_m - w[1].center_m.z, w[1].force_n.z))
        .filter(|(d, _)| (c.fit_depth_m[0]..=c.fit_depth_m[1]).contains(d))
        .collect();
    let (k_g, ground_r2) = fit_through_origin(&yielding).with_context(|| {
        "the foot under the rising load never yielded within calibration.fit_depth_m".to_owned()
    })?;
    if !(k_g.is_finite() && k_g > 0.0) {
        bail!("the load ramp gives k_g = {k_g} N/m: the bed does not hold the foot");
    }
    let (compliance, unloading_r2) = fit_unloading_compliance(&releases)
        .context("the bed never pushed the released foot: no unloading compliance")?;
    let (intrusions, extraction) = results.split_at(results.len() - 1);
    let mut speeds = Vec::new();
    let mut pooled = Vec::new();
    for (_, speed, intrusion) in intrusions {
        let points = in_range(intrusion, 1.0);
        let (k, r2) = fit_through_origin(&points)
            .with_context(|| format!("no samples in calibration.fit_depth_m at {speed} m/s"))?;
        pooled.extend(points.iter().map(|&(d, f)| (d, *speed, f)));
        speeds.push(SpeedFit {
            speed_mps: *speed,
            stiffness_n_per_m: k,
            r_squared: r2,
            samples: points.len(),
        });
    }
    let (rate_k, rate_c, rate_r2) =
        fit_depth_and_speed(&pooled).unwrap_or((f64::NAN, f64::NAN, f64::NAN));
    let (_, extraction_speed, pulled) = &extraction[0];
    let (k_e, extraction_r2) = fit_through_origin(&in_range(pulled, -1.0))
        .context("no extraction samples in calibration.fit_depth_m")?;
    let model = CalibratedGround {
        version: granhop_model::calibrated_ground::CALIBRATION_VERSION,
        key: format!("{key:016x}"),
        ground_stiffness_n_per_m: k_g,
        ground_r_squared: ground_r2,
        load_rate_n_per_s: c.load_rate_n_per_s,
        alpha_z_n_per_cm3: alpha_n_per_cm3(k_g, area),
        unloading_compliance_m_per_n: compliance,
        unloading_r_squared: unloading_r2,
        releases,
        extraction_stiffness_n_per_m: k_e.max(0.0),
        extraction_r_squared: extraction_r2,
        extraction_speed_mps: *extraction_speed,
        rate_fit_stiffness_n_per_m: rate_k,
        rate_coefficient_n_s2_per_m2: rate_c,
        rate_fit_r_squared: rate_r2,
        fit_depth_m: c.fit_depth_m,
        bed_depth_m,
        speeds,
    };
    results.insert(
        0,
        (
            format!("load ramp {} N/s", c.load_rate_n_per_s),
            f64::NAN,
            ramp,
        ),
    );
    // Written beside the cache folder and renamed into place, so that a
    // killed or failed calibration never leaves a half-written one behind
    // (a folder with its calibration.toml is a whole calibration).
    let staging = dir.with_extension(format!("partial-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&staging);
    if let Err(e) = write_files(&staging, cfg, seed, &model, &results, area) {
        let _ = std::fs::remove_dir_all(&staging);
        return Err(e);
    }
    if let Err(e) = std::fs::rename(&staging, dir) {
        let _ = std::fs::remove_dir_all(&staging);
        // Another process may have put the same calibration there first.
        if CalibratedGround::load(&dir.join(FILES[0])).is_err() {
            return Err(e).with_context(|| format!("moving the calibration to {}", dir.display()));
        }
    }
    Ok(model)
}

/// A foot moving down faster than this under the load ramp is yielding, m/s.
const YIELDING_SPEED_MPS: f64 = 1e-3;

/// The robot's foot at rest on `bed` (its bottom where it meets the first
/// grain), free in z, under its weight and a load rising at
/// `calibration.load_rate_n_per_s`, until its bottom is `final_depth_m` deep
/// (or the load is ten times the motor's limit): the grains' force on it
/// averaged over each sample window, as an [`Intrusion`] whose surface is
/// the foot centre's starting height; and, from a copy of the bed at each of
/// `calibration.release_depths_m` on the way, the foot let go at each of
/// `calibration.release_accels_mps2` ([`release`]).
fn load_ramp(
    bed: &DemWorld,
    cfg: &RunConfig,
    center: [f64; 2],
    final_depth_m: f64,
) -> anyhow::Result<(Intrusion, Vec<ReleaseTest>)> {
    let r = &cfg.robot;
    let c = &cfg.calibration;
    let size = Vector3::new(r.foot_width_m, r.foot_length_m, r.foot_thickness_m);
    let bottom = first_contact_height(bed, center, [size.x, size.y]) + 1e-9;
    let start = Vector3::new(center[0], center[1], bottom + size.z / 2.0);
    let foot = Intruder::axis_aligned(
        start,
        size,
        Motion::DynamicZ {
            mass_kg: r.foot_mass_kg,
            velocity_z: 0.0,
            external_z_n: 0.0,
        },
    );
    let mut world = bed.clone().with_intruders(vec![foot]);
    world.check_intruders().context("placing the foot")?;
    let dt = world.dt;
    let per_window = ((c.sample_interval_s / dt).round() as u64).max(1);
    let max_load = 10.0 * r.motor_force_limit_n;
    let load_at = |step: u64| c.load_rate_n_per_s * step as f64 * dt;
    let mut depths = c.release_depths_m.clone();
    depths.sort_by(f64::total_cmp);
    let mut depths = depths.into_iter().peekable();
    let mut samples = Vec::new();
    let mut releases = Vec::new();
    let mut steps = 0u64;
    let mut bar = Progress::new("calibrating");
    loop {
        let (mut force, mut centre) = (Vector3::zeros(), Vector3::zeros());
        for _ in 0..per_window {
            let load = load_at(steps);
            if let Motion::DynamicZ { external_z_n, .. } = &mut world.intruders[0].motion {
                *external_z_n = -load;
            }
            world.try_step()?;
            steps += 1;
            force += world.intruders[0].force;
            centre += world.intruders[0].center;
        }
        let n = per_window as f64;
        let t_s = steps as f64 * dt;
        samples.push(ForceSample {
            t_s: t_s - n * dt / 2.0,
            center_m: centre / n,
            force_n: force / n,
            torque_n_m: Vector3::zeros(),
        });
        let depth = start.z - world.intruders[0].center.z;
        let load = load_at(steps);
        while depths.next_if(|&d| depth >= d).is_some() {
            let held = load + r.foot_mass_kg * world.gravity.z.abs();
            for &accel in &c.release_accels_mps2 {
                releases.push(release(&world, r.foot_mass_kg, depth, held, accel)?);
            }
        }
        bar.update(
            depth / final_depth_m,
            format!("load ramp: {load:.1} N, depth {:.2} cm", depth * 100.0),
        );
        if depth >= final_depth_m || load > max_load {
            bar.finish();
            let ramp = Intrusion {
                samples,
                surface_z_m: start.z,
                stray_contacts: 0,
                steps,
            };
            return Ok((ramp, releases));
        }
    }
}

/// Longest a release is followed, s.
const RELEASE_WINDOW_S: f64 = 0.02;

/// Lets the foot of a copy of `world` go: held at `depth_m` by
/// `held_force_n`, it is pulled up from then on so that it would rise at
/// `accel_mps2` in free space (its weight and `m_f a` on top, as the lift-off
/// pulls), while the grains push it for as long as they touch it.
fn release(
    world: &DemWorld,
    foot_mass_kg: f64,
    depth_m: f64,
    held_force_n: f64,
    accel_mps2: f64,
) -> anyhow::Result<ReleaseTest> {
    let mut world = world.clone();
    let gravity = world.gravity.z.abs();
    if let Motion::DynamicZ { external_z_n, .. } = &mut world.intruders[0].motion {
        *external_z_n = foot_mass_kg * (accel_mps2 + gravity);
    }
    let dt = world.dt;
    let (mut impulse, mut t) = (0.0, 0.0);
    while t < RELEASE_WINDOW_S {
        world.try_step()?;
        t += dt;
        let push = world.intruders[0].force.z;
        if push <= 0.0 {
            break;
        }
        impulse += push * dt;
    }
    Ok(ReleaseTest {
        depth_m,
        held_force_n,
        accel_mps2,
        impulse_n_s: impulse,
        release_time_s: t,
    })
}

/// One drive of the foot into (or out of) a copy of `bed`, with a progress bar.
fn drive_foot(
    bed: &DemWorld,
    box_size_m: [f64; 3],
    plate: &PlateSection,
    section: &IntrusionSection,
    label: &str,
) -> anyhow::Result<Intrusion> {
    let foot = place_plate(bed, box_size_m, plate, section);
    let mut world = bed.clone().with_intruders(vec![foot]);
    world.check_intruders().context("placing the foot")?;
    let mut bar = Progress::new("calibrating");
    let intrusion = drive(&mut world, 0, section, &mut |p| {
        let depth = p.depth_m.map_or("above the surface".to_owned(), |d| {
            format!("depth {:.2} cm", d * 100.0)
        });
        bar.update(
            p.descent_m / p.expected_descent_m,
            format!("{label}: {depth}"),
        );
    })?;
    bar.finish();
    Ok(intrusion)
}

/// `calibration.toml`, `.csv` and the plot into `dir`.
fn write_files(
    dir: &Path,
    cfg: &RunConfig,
    seed: u64,
    model: &CalibratedGround,
    results: &[(String, f64, Intrusion)],
    area: f64,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let header = format!(
        "granhop calibrate: the planner's ground for this robot's foot ({} × {} m) in the\n\
         bed of {} spheres, seed {seed}, dt {} s; contact {:?}.",
        cfg.robot.foot_width_m,
        cfg.robot.foot_length_m,
        cfg.bed.spheres,
        cfg.step.dt_s,
        cfg.contact
    );
    std::fs::write(dir.join(FILES[0]), model.to_toml(&header))?;
    let mut csv = String::from(CALIBRATION_CSV_HEADER);
    csv.push('\n');
    for (label, speed, intrusion) in results {
        // The load ramp has no drive speed: an empty cell.
        let speed = if speed.is_nan() {
            String::new()
        } else {
            speed.to_string()
        };
        for s in &intrusion.samples {
            csv.push_str(&format!(
                "{label},{speed},{},{},{}\n",
                s.t_s,
                intrusion.surface_z_m - s.center_m.z,
                s.force_n.z
            ));
        }
    }
    std::fs::write(dir.join(FILES[1]), csv)?;
    let series = results
        .iter()
        .map(|(label, speed, intrusion)| {
            let extraction = label.starts_with("extraction");
            let sign = if extraction { -1.0 } else { 1.0 };
            let slope = if extraction {
                model.extraction_stiffness_n_per_m
            } else if speed.is_nan() {
                model.ground_stiffness_n_per_m
            } else {
                model
                    .speeds
                    .iter()
                    .find(|s| s.speed_mps == *speed)
                    .map_or(f64::NAN, |s| s.stiffness_n_per_m)
            };
            CalibrationSeries {
                label: format!(
                    "{label}{}: k = {slope:.0} N/m",
                    if extraction { " (−F)" } else { "" }
                ),
                points: intrusion
                    .samples
                    .iter()
                    .map(|s| {
                        (
                            (intrusion.surface_z_m - s.center_m.z) * 100.0,
                            sign * s.force_n.z,
                        )
                    })
                    .collect(),
                slope_n_per_m: slope,
            }
        })
        .collect();
    plot_calibration(
        &CalibrationPlot {
            title: format!(
                "Ground calibration: k_g = {:.0} N/m (α_z {:.3} N/cm³), k_e = {:.0} N/m, c = {:.1} N s²/m²",
                model.ground_stiffness_n_per_m,
                alpha_n_per_cm3(model.ground_stiffness_n_per_m, area),
                model.extraction_stiffness_n_per_m,
                model.rate_coefficient_n_s2_per_m2
            ),
            series,
            fit_range_cm: model.fit_depth_m.map(|d| d * 100.0),
        },
        &dir.join(FILES[2]),
    )?;
    Ok(())
}

/// What `granhop calibrate` was asked to do.
#[derive(Clone, Debug)]
pub struct CalibrateRequest {
    /// The run config.
    pub config: PathBuf,
    /// `section.key=value` overrides.
    pub overrides: Vec<String>,
    /// Where the calibration's files are copied (none: only the cache).
    pub out_dir: Option<PathBuf>,
    /// Where settled beds are cached.
    pub bed_cache: PathBuf,
}

/// `granhop calibrate`: calibrates (or loads), prints the model and where it is.
pub fn calibrate(request: &CalibrateRequest) -> anyhow::Result<()> {
    let cfg = granhop_config::load(&request.config, &request.overrides)?;
    let cache = ground_cache(&request.bed_cache);
    let calibration = calibrated(&cfg, &request.bed_cache, &cache).map_err(|e| {
        match e.downcast::<granhop_sim::bed_scene::SceneSetupError>() {
            Ok(setup) => setup_error(setup),
            Err(other) => other,
        }
    })?;
    let m = &calibration.model;
    let folder = calibration.file.parent().unwrap_or(Path::new("."));
    if let Some(out) = &request.out_dir {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        for name in FILES {
            std::fs::copy(folder.join(name), out.join(name))
                .with_context(|| format!("copying {name} to {}", out.display()))?;
        }
    }
    println!(
        "k_g = {:.1} N/m (alpha_z {:.4} N/cm^3; thesis 0.25; R² {:.3}) under a load rising {} N/s, \
         unloading compliance {:.3e} m/N (k_u {:.0} N/m, R² {:.3}), k_e = {:.1} N/m (R² {:.3}), F = {:.1} d + {:.2} v² at constant speeds (R² {:.3}); \
         bed {:.4} m deep under the foot",
        m.ground_stiffness_n_per_m,
        m.alpha_z_n_per_cm3,
        m.ground_r_squared,
        m.load_rate_n_per_s,
        m.unloading_compliance_m_per_n,
        1.0 / m.unloading_compliance_m_per_n,
        m.unloading_r_squared,
        m.extraction_stiffness_n_per_m,
        m.extraction_r_squared,
        m.rate_fit_stiffness_n_per_m,
        m.rate_coefficient_n_s2_per_m2,
        m.rate_fit_r_squared,
        m.bed_depth_m
    );
    for s in &m.speeds {
        println!(
            "  {} m/s: k = {:.1} N/m (R² {:.3}, {} samples)",
            s.speed_mps, s.stiffness_n_per_m, s.r_squared, s.samples
        );
    }
    for r in &m.releases {
        println!(
            "  let go at {:.1} cm, {:.1} N held, pulled at {} m/s²: pushed {:.4} N s for {:.2} ms",
            r.depth_m * 100.0,
            r.held_force_n,
            r.accel_mps2,
            r.impulse_n_s,
            r.release_time_s * 1e3
        );
    }
    let place = request.out_dir.as_deref().unwrap_or(folder);
    println!("wrote {}/{{{}}}", place.display(), FILES.join(", "));
    Ok(())
}
