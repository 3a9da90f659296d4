//! `granhop calibrate` end to end on the small DEM scene
//! (`configs/hop_dem_small.toml`, shrunk by overrides): the fit written,
//! readable and cached; a DEM run with `ground.model = "calibrated"` plans
//! with it; bad calibration input refused with exit code 2 naming the field.

mod common;

use common::{config, granhop, out_dir, text};
use granhop_model::CalibratedGround;
use std::path::Path;

/// Two intrusion speeds, a short extraction and two releases, 3 cm deep.
const SMALL: [&str; 12] = [
    "--set",
    "calibration.speeds_mps=[0.3, 1.0]",
    "--set",
    "calibration.extraction_speed_mps=0.5",
    "--set",
    "calibration.final_depth_m=0.03",
    "--set",
    "calibration.fit_depth_m=[0.003, 0.025]",
    "--set",
    "calibration.release_depths_m=[0.01, 0.02]",
    "--set",
    "ground.model=\"calibrated\"",
];

fn calibrate(cache: &Path, extra: &[&str]) -> std::process::Output {
    let cfg = config("hop_dem_small.toml");
    let mut args = vec![
        "calibrate",
        cfg.to_str().expect("utf-8"),
        "--bed-cache",
        cache.to_str().expect("utf-8"),
    ];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(extra);
    granhop(&args)
}

#[test]
fn calibration_is_written_cached_and_used_by_a_run() {
    let dir = out_dir("calibrate");
    let cache = dir.join("beds");
    let out = dir.join("fit");
    let made = calibrate(&cache, &["--out", out.to_str().expect("utf-8")]);
    assert!(made.status.success(), "{}", text(&made));
    let model = CalibratedGround::load(&out.join("calibration.toml")).expect("calibration");
    assert!(model.ground_stiffness_n_per_m > 0.0, "{model:?}");
    assert!(model.extraction_stiffness_n_per_m >= 0.0, "{model:?}");
    assert_eq!(model.speeds.len(), 2);
    // Two depths × the two default pull accelerations, each pushed by the bed.
    assert_eq!(model.releases.len(), 4, "{model:?}");
    assert!(
        model
            .releases
            .iter()
            .all(|r| r.impulse_n_s > 0.0 && r.held_force_n > 0.0 && r.release_time_s > 0.0),
        "{model:?}"
    );
    assert!(model.unloading_compliance_m_per_n > 0.0, "{model:?}");
    assert!(model.bed_depth_m > 0.05, "{model:?}");
    let mut csv = csv::Reader::from_path(out.join("calibration.csv")).expect("csv");
    let header = csv.headers().expect("header").clone();
    let column = |name: &str| header.iter().position(|h| h == name).expect(name);
    let (run, depth) = (column("run"), column("depth_m"));
    let rows: Vec<csv::StringRecord> = csv.records().map(|r| r.expect("row")).collect();
    assert!(rows.iter().any(|r| r[run].starts_with("extraction")));
    assert!(rows
        .iter()
        .any(|r| r[depth].parse::<f64>().expect("depth") > 0.02));
    assert!(out.join("calibration.png").metadata().expect("png").len() > 1000);
    // The cache holds the whole calibration and nothing half-written.
    let cached: Vec<String> = std::fs::read_dir(dir.join("ground"))
        .expect("ground cache")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        cached.len() == 1 && cached[0].starts_with("ground-") && !cached[0].contains("partial"),
        "{cached:?}"
    );

    // The second call loads the cached fit.
    let again = calibrate(&cache, &[]);
    assert!(again.status.success(), "{}", text(&again));
    assert!(
        text(&again).contains("loaded the calibrated ground"),
        "{}",
        text(&again)
    );

    // A DEM run with the calibrated model plans with that k_g (and k_e, and
    // the bed's push at lift-off).
    let cfg = config("hop_dem_small.toml");
    let run_dir = dir.join("run");
    let mut args = vec![
        "run",
        cfg.to_str().expect("utf-8"),
        "--out",
        run_dir.to_str().expect("utf-8"),
        "--bed-cache",
        cache.to_str().expect("utf-8"),
    ];
    args.extend_from_slice(&SMALL);
    let ran = granhop(&args);
    assert!(ran.status.success(), "{}", text(&ran));
    let record = granhop_recorder::read_run(&run_dir.join("run.mcap")).expect("recording");
    let plan = record.plans.first().expect("a plan");
    assert_eq!(
        plan.ground_stiffness_n_per_m,
        model.ground_stiffness_n_per_m
    );
    assert_eq!(
        plan.extraction_stiffness_n_per_m,
        model.extraction_stiffness_n_per_m
    );
    assert_eq!(
        plan.unloading_compliance_m_per_n,
        model.unloading_compliance_m_per_n
    );
    assert!(plan.held_force_n > 0.0, "{}", plan.held_force_n);
}

#[test]
fn bad_calibration_input_is_refused_naming_the_field() {
    let dir = out_dir("calibrate-bad");
    let cache = dir.join("beds");
    let cases: [(&[&str], &str); 3] = [
        (
            &[
                "--set",
                "calibration.final_depth_m=0.5",
                "--set",
                "calibration.fit_depth_m=[0.01, 0.05]",
            ],
            "calibration.final_depth_m = 0.5",
        ),
        (
            &["--set", "robot.foot_width_m=0.07"],
            "robot.foot_width_m = 0.07",
        ),
        (
            &[
                "--set",
                "ground.world=\"rft\"",
                "--set",
                "ground.model=\"thesis\"",
            ],
            "ground.world",
        ),
    ];
    for (extra, field) in cases {
        let refused = calibrate(&cache, extra);
        assert_eq!(
            refused.status.code(),
            Some(2),
            "{extra:?}: {}",
            text(&refused)
        );
        assert!(
            text(&refused).contains(field),
            "{extra:?}: {}",
            text(&refused)
        );
    }
}
