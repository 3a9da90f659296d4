//! `granhop experiment` on a tiny grid of the small DEM hop: every trial runs
//! as its own `granhop run`, the tables and figures are written, a rerun runs
//! nothing, and a bad experiment config is refused naming the field.

mod common;

use common::{config, granhop, out_dir, text};

#[test]
fn a_tiny_grid_runs_writes_its_tables_and_resumes() {
    let dir = out_dir("experiment");
    let cfg = dir.join("experiment.toml");
    let base = config("hop_dem_small.toml");
    std::fs::write(
        &cfg,
        format!(
            r#"run_config = "{}"
impact_velocities_mps = [-0.2]
foot_sides_m = [0.02]
reference_foot_side_m = 0.02
seeds = [1]
controllers = ["ff", "ff+fb"]
multi_hops = 2
workers = 2
# The ground calibrated once, before the workers, on a short drive.
overrides = [
    'ground.model="calibrated"',
    "calibration.speeds_mps=[0.3, 1.0]",
    "calibration.extraction_speed_mps=0.5",
    "calibration.final_depth_m=0.03",
    "calibration.fit_depth_m=[0.003, 0.025]",
]
"#,
            base.display()
        ),
    )
    .expect("write config");
    let out = dir.join("out");
    let beds = dir.join("beds");
    let args = [
        "experiment",
        cfg.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
        "--bed-cache",
        beds.to_str().expect("utf-8"),
    ];
    let first = granhop(&args);
    assert!(first.status.success(), "{}", text(&first));
    let calibrations = std::fs::read_dir(dir.join("ground"))
        .expect("ground cache")
        .count();
    assert_eq!(calibrations, 1, "one calibration for the grid's one foot");
    let trials = std::fs::read_to_string(out.join("trials.csv")).expect("trials.csv");
    let mut table = csv::Reader::from_reader(trials.as_bytes());
    let status = table
        .headers()
        .expect("header")
        .iter()
        .position(|h| h == "status")
        .expect("a status column");
    let rows: Vec<csv::StringRecord> = table.records().map(|r| r.expect("row")).collect();
    assert_eq!(rows.len(), 4, "{trials}");
    assert!(
        rows.iter().all(|r| &r[status] == "finished"),
        "every trial finished: {trials}"
    );
    for file in [
        "foot_errors.csv",
        "v0_errors.csv",
        "multi_hop_errors.csv",
        "error_vs_foot.png",
        "error_vs_v0.png",
        "multi_hop_errors.png",
        "com_hops1_v0_-0.2.png",
        "com_hops2_v0_-0.2.png",
        "experiment.json",
    ] {
        assert!(out.join(file).exists(), "{file} missing");
    }
    let feet = std::fs::read_to_string(out.join("foot_errors.csv")).expect("foot_errors");
    assert_eq!(feet.lines().count(), 3, "a row per controller: {feet}");
    let again = granhop(&args);
    assert!(again.status.success(), "{}", text(&again));
    assert!(
        text(&again).contains("experiment: 0 trials run"),
        "a rerun runs nothing: {}",
        text(&again)
    );
}

#[test]
fn a_bad_experiment_config_is_refused_naming_the_field() {
    let dir = out_dir("experiment-bad");
    let cfg = dir.join("bad.toml");
    let base = config("hop_dem_small.toml");
    std::fs::write(
        &cfg,
        format!(
            "run_config = \"{}\"\nimpact_velocities_mps = [0.5]\n",
            base.display()
        ),
    )
    .expect("write config");
    let out = granhop(&["experiment", cfg.to_str().expect("utf-8")]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        text(&out).contains("impact_velocities_mps = 0.5"),
        "{}",
        text(&out)
    );
}
