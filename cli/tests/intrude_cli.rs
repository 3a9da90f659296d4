//! `granhop intrude` end to end on the small scene (shrunk further by
//! overrides): outputs written and readable, the bed settled once and then
//! loaded from the cache with the same result bit for bit, bad configs refused
//! with exit code 2 naming the field; `--seeds N` intrudes N beds and reports
//! α as mean ± sd.

mod common;

use common::{config, granhop, out_dir, text};
use std::path::Path;

/// The small scene, cut to a quick test: 500 spheres, 1.2 cm deep.
const SHRINK: [&str; 8] = [
    "--set",
    "bed.spheres=500",
    "--set",
    "intrusion.final_depth_m=0.012",
    "--set",
    "intrusion.fit_depth_m=[0.003, 0.011]",
    "--set",
    "bed.box_size_m=[0.05, 0.05, 0.2]",
];

fn intrude(out: &Path, cache: &Path, extra: &[&str]) -> std::process::Output {
    let cfg = config("intrude_small.toml");
    let mut args = vec![
        "intrude",
        cfg.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
        "--bed-cache",
        cache.to_str().expect("utf-8"),
    ];
    args.extend_from_slice(&SHRINK);
    args.extend_from_slice(extra);
    granhop(&args)
}

#[test]
fn intrusion_writes_forces_summary_and_plot_and_reuses_the_bed() {
    let dir = out_dir("intrude");
    let cache = dir.join("beds");
    let first = intrude(&dir.join("a"), &cache, &[]);
    assert!(first.status.success(), "{}", text(&first));
    assert!(
        text(&first).contains("settled 500 spheres"),
        "{}",
        text(&first)
    );
    let second = intrude(&dir.join("b"), &cache, &[]);
    assert!(second.status.success(), "{}", text(&second));
    assert!(
        text(&second).contains("loaded the settled bed"),
        "{}",
        text(&second)
    );
    let forces =
        |run: &str| std::fs::read_to_string(dir.join(run).join("forces.csv")).expect("csv");
    assert_eq!(
        forces("a"),
        forces("b"),
        "a loaded bed must give the same run"
    );

    let mut reader = csv::Reader::from_path(dir.join("a/forces.csv")).expect("csv");
    let header = reader.headers().expect("header").clone();
    assert_eq!(header.get(0), Some("t_s"));
    assert!(header.iter().any(|h| h == "depth_m") && header.iter().any(|h| h == "fz_n"));
    let rows: Vec<Vec<f64>> = reader
        .records()
        .map(|r| {
            r.expect("row")
                .iter()
                .map(|v| v.parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    let depth = header.iter().position(|h| h == "depth_m").expect("depth_m");
    let deepest = rows.iter().map(|r| r[depth]).fold(f64::MIN, f64::max);
    assert!(deepest >= 0.012 - 1e-3, "ran to the final depth: {deepest}");
    assert!(
        rows.iter().all(|r| r.iter().all(|v| v.is_finite())),
        "finite"
    );

    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("a/summary.json")).expect("summary"),
    )
    .expect("json");
    let alpha_z = summary["alpha_z_n_per_cm3"].as_f64().expect("alpha_z");
    // Glass beads resist a plate with α_z of order 0.1–1 N/cm³ (thesis: 0.29).
    assert!((0.05..2.0).contains(&alpha_z), "alpha_z = {alpha_z}");
    assert!(summary["alpha_x_n_per_cm3"].as_f64().is_some());
    assert!(summary["r_squared_z"].as_f64().expect("R²") > 0.5);
    for plot in ["stress.png", "stress.svg"] {
        let size = std::fs::metadata(dir.join("a").join(plot))
            .expect(plot)
            .len();
        assert!(size > 1000, "{plot}: {size} bytes");
    }
}

fn refused(name: &str, extra: &[&str], expect: &[&str]) {
    let dir = out_dir(name);
    let out = intrude(&dir.join("out"), &dir.join("beds"), extra);
    let said = text(&out);
    assert_eq!(out.status.code(), Some(2), "{said}");
    for e in expect {
        assert!(said.contains(e), "expected `{e}` in: {said}");
    }
    assert!(!said.contains("panicked"), "{said}");
    assert!(!dir.join("out/forces.csv").exists());
}

#[test]
fn too_large_a_time_step_is_refused_with_the_largest_safe_one() {
    refused(
        "intrude-dt",
        &["--set", "step.dt_s=0.0008"],
        &["step.dt_s = 0.0008", "largest safe dt"],
    );
}

#[test]
fn bad_intrusion_values_are_refused_naming_the_field() {
    refused(
        "intrude-gamma",
        &["--gamma", "-180"],
        &["intrusion.gamma_deg = -180"],
    );
    refused(
        "intrude-radius",
        &["--set", "bed.sphere_radius_m=-0.003"],
        &["bed.sphere_radius_m = -0.003"],
    );
    refused(
        "intrude-unknown",
        &["--set", "plate.thickness_m=0.01"],
        &["unknown field `thickness_m`"],
    );
    refused(
        "intrude-law",
        &["--set", "contact.law=\"hooke\""],
        &["hooke"],
    );
}

#[test]
fn a_path_through_a_side_wall_is_refused_before_the_plate_moves() {
    let dir = out_dir("intrude-wall");
    let out = intrude(&dir.join("out"), &dir.join("beds"), &["--gamma", "5"]);
    let said = text(&out);
    assert_eq!(out.status.code(), Some(1), "{said}");
    assert!(said.contains("beyond the box's 0 … 0.05 m"), "{said}");
    assert!(!dir.join("out/forces.csv").exists());
}

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).expect("summary");
    serde_json::from_str(&text).expect("json")
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-12)
}

#[test]
fn intrusions_into_several_beds_report_alpha_as_mean_and_spread() {
    let dir = out_dir("intrude-seeds");
    let out = dir.join("run");
    let run = intrude(&out, &dir.join("beds"), &["--seeds", "2"]);
    assert!(run.status.success(), "{}", text(&run));
    assert!(
        text(&run).contains("over 2 beds: alpha_z ="),
        "{}",
        text(&run)
    );
    let mut reader = csv::Reader::from_path(out.join("seeds.csv")).expect("seeds.csv");
    let headers = reader.headers().expect("header").clone();
    let column = |name: &str| headers.iter().position(|h| h == name).expect("column");
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.expect("row")).collect();
    let value =
        |row: &csv::StringRecord, name: &str| -> f64 { row[column(name)].parse().expect("number") };
    let seeds: Vec<f64> = rows.iter().map(|r| value(r, "seed")).collect();
    assert_eq!(seeds, [1.0, 2.0], "bed.seed of the config, then the next");
    let alpha_z: Vec<f64> = rows.iter().map(|r| value(r, "alpha_z_n_per_cm3")).collect();
    for (row, seed) in rows.iter().zip(&seeds) {
        let own = json(&out.join(format!("seed{seed}")).join("summary.json"));
        let own_z = own["alpha_z_n_per_cm3"].as_f64().expect("alpha_z");
        assert!(close(own_z, value(row, "alpha_z_n_per_cm3")), "seed {seed}");
        let own_r2 = own["r_squared_z"].as_f64().expect("r_squared_z");
        assert!(close(own_r2, value(row, "r_squared_z")), "seed {seed}");
    }
    assert_ne!(
        alpha_z[0], alpha_z[1],
        "two beds, two networks of force chains"
    );
    let summary = json(&out.join("summary.json"));
    let stats = &summary["alpha_z_n_per_cm3"];
    let mean = (alpha_z[0] + alpha_z[1]) / 2.0;
    let sd = (alpha_z[0] - alpha_z[1]).abs() / 2f64.sqrt();
    assert!(
        close(stats["mean"].as_f64().expect("mean"), mean),
        "{stats}"
    );
    assert!(close(stats["sd"].as_f64().expect("sd"), sd), "{stats}");
    let r2_min = rows
        .iter()
        .map(|r| value(r, "r_squared_z"))
        .fold(f64::INFINITY, f64::min);
    assert!(close(
        summary["r_squared_z_min"].as_f64().expect("r2"),
        r2_min
    ));
    mean_curve_is_the_beds_averaged(&out, &summary, mean);
}

/// `mean_curve.csv` (read by column name) holds the two beds' average on one
/// depth grid, with their spread; its fit, in `summary.json`, is close to the
/// mean of the beds' own α (the same slope on interpolated samples), and
/// straighter than the less straight bed's fit; the plot is written.
fn mean_curve_is_the_beds_averaged(out: &Path, summary: &serde_json::Value, mean_alpha: f64) {
    let mut reader = csv::Reader::from_path(out.join("mean_curve.csv")).expect("mean_curve.csv");
    let headers = reader.headers().expect("header").clone();
    let column = |name: &str| headers.iter().position(|h| h == name).expect(name);
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.expect("row")).collect();
    let value =
        |row: &csv::StringRecord, name: &str| -> f64 { row[column(name)].parse().expect(name) };
    assert!(rows.len() > 50, "{} depths", rows.len());
    let depths: Vec<f64> = rows.iter().map(|r| value(r, "depth_m")).collect();
    assert!(depths.windows(2).all(|w| w[1] > w[0]), "depths ascend");
    assert!(rows.iter().all(|r| value(r, "beds") == 2.0));
    assert!(rows.iter().all(|r| value(r, "sigma_z_sd_n_per_cm2") >= 0.0));
    let deepest = rows.last().expect("rows");
    assert!(
        value(deepest, "sigma_z_mean_n_per_cm2") > 0.0,
        "the plate is pushed up"
    );
    let fit = &summary["mean_curve"];
    assert_eq!(fit["beds"], 2, "{fit}");
    let alpha = fit["alpha_z_n_per_cm3"].as_f64().expect("alpha_z");
    assert!(
        (alpha - mean_alpha).abs() < 0.05 * mean_alpha.abs(),
        "mean curve {alpha} vs mean of the beds {mean_alpha}"
    );
    let r2 = fit["r_squared_z"].as_f64().expect("r2");
    let r2_min = summary["r_squared_z_min"].as_f64().expect("r2 min");
    assert!(r2 > r2_min && r2 <= 1.0, "{r2} vs the beds' {r2_min}");
    for plot in ["stress_mean.png", "stress_mean.svg"] {
        let bytes = std::fs::metadata(out.join(plot)).expect(plot).len();
        assert!(bytes > 1000, "{plot}: {bytes} bytes");
    }
}

/// A LAMMPS data file of `layers` square layers of 8 × 8 touching spheres of
/// the small scene (r = 3 mm, 2600 kg/m³) stacked on the floor of a
/// 5 × 5 × 20 cm box, moving up at `speed_mps` (0: at rest, a bed that needs
/// no settling).
fn stacked_bed(path: &Path, layers: usize, speed_mps: f64) {
    let mut atoms = String::new();
    let mut velocities = String::new();
    let mut id = 0;
    for k in 0..layers {
        for j in 0..8 {
            for i in 0..8 {
                id += 1;
                let (x, y, z) = (
                    0.003 + 0.0061 * i as f64,
                    0.003 + 0.0061 * j as f64,
                    0.003 + 0.006 * k as f64,
                );
                atoms.push_str(&format!("{id} 1 0.006 2600 {x} {y} {z} 0 0 0\n"));
                velocities.push_str(&format!("{id} 0 0 {speed_mps} 0 0 0\n"));
            }
        }
    }
    let text = format!(
        "LAMMPS data file via write_data\n\n{id} atoms\n1 atom types\n\n\
         0 0.05 xlo xhi\n0 0.05 ylo yhi\n0 0.2 zlo zhi\n\n\
         Atoms # sphere\n\n{atoms}\nVelocities\n\n{velocities}"
    );
    std::fs::write(path, text).expect("data file");
}

#[test]
fn a_bed_from_a_data_file_is_used_as_it_is_and_checked_against_the_config() {
    let dir = out_dir("intrude-data-file");
    let data = dir.join("stack.data");
    stacked_bed(&data, 7, 0.0);
    let file = format!("bed.data_file=\"{}\"", data.display());
    let cache = dir.join("beds");
    let run = intrude(
        &dir.join("run"),
        &cache,
        &["--set", &file, "--set", "bed.spheres=448"],
    );
    let said = text(&run);
    assert!(run.status.success(), "{said}");
    assert!(said.contains("loaded the settled bed"), "{said}");
    assert!(!said.contains("settled 448 spheres"), "{said}");
    assert!(!cache.exists(), "nothing is settled, so nothing is cached");
    let summary = json(&dir.join("run/summary.json"));
    assert_eq!(summary["bed_snapshot"], data.display().to_string());
    assert!(summary["bed_settled_steps"].is_null());
    assert_eq!(summary["spheres"], 448);
    // The stack's top is 4.2 cm up, the plate 2 mm above it.
    let lowest = summary["plate_start_lowest_z_m"].as_f64().expect("lowest");
    assert!((lowest - 0.044).abs() < 1e-3, "{lowest}");

    refused(
        "intrude-data-file-count",
        &["--set", &file, "--set", "bed.spheres=500"],
        &["bed.spheres = 500", "holds 448 spheres"],
    );
    let moving = dir.join("moving.data");
    stacked_bed(&moving, 7, 0.1);
    refused(
        "intrude-data-file-moving",
        &[
            "--set",
            &format!("bed.data_file=\"{}\"", moving.display()),
            "--set",
            "bed.spheres=448",
        ],
        &["bed.data_file", "still moving", "not a settled bed"],
    );
    refused(
        "intrude-data-file-seeds",
        &["--set", &file, "--set", "bed.spheres=448", "--seeds", "2"],
        &["--seeds = 2", "bed.data_file", "holds one bed"],
    );
}

#[test]
fn seeds_of_a_bed_the_seed_cannot_change_are_refused() {
    refused(
        "intrude-seeds-same-bed",
        &["--set", "bed.lattice_jitter_fraction=0", "--seeds", "3"],
        &["--seeds = 3", "bed.seed changes nothing", "same spheres"],
    );
}
