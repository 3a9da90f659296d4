//! `granhop sweep` and `granhop fit-rft` end to end: a reduced sweep on a
//! shrunken small scene writes α tables that a rerun leaves alone and that
//! `fit-rft` reads; `fit-rft` on the thesis's sweeps writes coefficient files
//! the run config loads as its ground; `rft-compare` predicts a trial's force; bad tables, orders and sweep configs
//! are refused naming what is wrong.

mod common;

use common::{config, granhop, out_dir, root, text};
use std::path::Path;

fn path(p: &Path) -> &str {
    p.to_str().expect("utf-8")
}

#[test]
fn a_reduced_sweep_writes_alpha_tables_and_resumes_without_rerunning() {
    let dir = out_dir("sweep");
    let sweep = dir.join("sweep.toml");
    std::fs::write(
        &sweep,
        format!(
            "intrude_config = {:?}\n\
             scene_overrides = [\"bed.spheres=500\", \"bed.box_size_m=[0.05, 0.05, 0.2]\", \
             \"intrusion.final_depth_m=0.012\", \"intrusion.fit_depth_m=[0.003, 0.011]\"]\n\
             beta_deg = [0.0, 30.0]\ngamma_deg = [-90.0, 90.0]\nseeds = [1]\nworkers = 2\n",
            path(&config("intrude_small.toml"))
        ),
    )
    .expect("write sweep");
    let out = dir.join("out");
    let cache = dir.join("beds");
    let args = [
        "sweep",
        path(&sweep),
        "--out",
        path(&out),
        "--bed-cache",
        path(&cache),
    ];
    let first = granhop(&args);
    assert!(first.status.success(), "{}", text(&first));
    let table = std::fs::read_to_string(out.join("alpha_seed1.csv")).expect("table");
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 6, "two blocks of header + 2 β rows: {table}");
    assert!(
        lines[0].starts_with(",-1.5707963267948966,1.5707963267948966"),
        "{table}"
    );
    assert!(out.join("trials/seed1/beta30_gamma90/forces.csv").exists());
    assert!(
        !out.join("alpha_sd.csv").exists(),
        "one seed has no spread to write"
    );
    // Straight down on a level plate: the bed pushes back.
    let alpha_z: f64 = lines[1]
        .split(',')
        .nth(2)
        .expect("cell")
        .parse()
        .expect("number");
    assert!(alpha_z > 0.0, "{table}");

    let again = granhop(&args);
    assert!(again.status.success(), "{}", text(&again));
    assert!(
        text(&again).contains("4 already finished"),
        "{}",
        text(&again)
    );
    assert!(text(&again).contains("0 trials run"), "{}", text(&again));
    assert_eq!(
        std::fs::read_to_string(out.join("alpha_seed1.csv")).expect("table"),
        table
    );

    let fit = granhop(&[
        "fit-rft",
        path(&out.join("alpha_mean.csv")),
        "--order",
        "1",
        "--out",
        path(&dir.join("fit")),
    ]);
    assert!(fit.status.success(), "{}", text(&fit));
    assert!(dir.join("fit/rft_order1.toml").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_sweep_configs_are_refused_naming_the_field() {
    let dir = out_dir("sweep-bad");
    let sweep = dir.join("sweep.toml");
    for (body, field) in [
        ("gamma_deg = [90.0, 45.0]", "gamma_deg = 45"),
        ("beta_deg = [120.0]", "beta_deg = 120"),
        ("workers = 0", "workers = 0"),
        ("colour = 3", "colour"),
    ] {
        std::fs::write(
            &sweep,
            format!(
                "intrude_config = {:?}\n{body}\n",
                path(&config("intrude_small.toml"))
            ),
        )
        .expect("write");
        let out = granhop(&["sweep", path(&sweep), "--out", path(&dir.join("out"))]);
        assert_eq!(out.status.code(), Some(2), "{body}: {}", text(&out));
        assert!(text(&out).contains(field), "{body}: {}", text(&out));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fit_rft_on_the_thesis_sweeps_writes_a_ground_the_run_config_loads() {
    let dir = out_dir("fit-rft");
    let data = root().join("data/foot_robot");
    let tables: Vec<String> = ["data1.csv", "data2.csv", "data3.csv"]
        .iter()
        .map(|f| path(&data.join(f)).to_owned())
        .collect();
    let reference = config("thesis_rft_order2.toml");
    let mut args = vec!["fit-rft"];
    args.extend(tables.iter().map(String::as_str));
    args.extend(["--out", path(&dir), "--compare", path(&reference)]);
    let out = granhop(&args);
    assert!(out.status.success(), "{}", text(&out));
    for file in [
        "rft_order1.toml",
        "rft_order2.toml",
        "rft_order3.toml",
        "error_map_order2.png",
        "error_map_order2.svg",
        "fit_errors.png",
        "compare_order2.csv",
    ] {
        assert!(dir.join(file).exists(), "{file}");
    }
    let errors = std::fs::read_to_string(dir.join("fit_errors.csv")).expect("errors");
    let mut table = csv::Reader::from_reader(errors.as_bytes());
    let header = table.headers().expect("header").clone();
    let column = |name: &str| header.iter().position(|h| h == name).expect(name);
    let (model, order, component, mean) = (
        column("model"),
        column("order"),
        column("component"),
        column("mean_abs_error_n_per_cm3"),
    );
    let order2_z: f64 = table
        .records()
        .map(|r| r.expect("row"))
        .find(|r| (&r[model], &r[order], &r[component]) == ("fit", "2", "alpha_z"))
        .and_then(|r| r[mean].parse().ok())
        .expect("order-2 alpha_z row");
    assert!(order2_z <= 0.0211, "{errors}");
    // The fitted file is a ground: the planner's k_g comes from α_z(0, π/2).
    let run = dir.join("run.toml");
    std::fs::write(
        &run,
        "[ground]\nmodel = \"rft-file\"\nrft_coefficients = \"rft_order2.toml\"\n",
    )
    .expect("write");
    let plan = granhop(&["plan", "--v0", "-0.2", "--config", path(&run), "--json"]);
    assert!(plan.status.success(), "{}", text(&plan));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fit_rft_refuses_bad_tables_and_orders_clearly() {
    let dir = out_dir("fit-rft-bad");
    let good = path(&root().join("data/foot_robot/data1.csv")).to_owned();
    let ragged = dir.join("ragged.csv");
    let text_of = std::fs::read_to_string(&good).expect("read");
    let broken: Vec<String> = text_of
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 4 {
                l.rsplit_once(',').expect("cells").0.to_owned()
            } else {
                l.to_owned()
            }
        })
        .collect();
    std::fs::write(&ragged, broken.join("\n")).expect("write");
    let out = granhop(&["fit-rft", path(&ragged), "--out", path(&dir.join("o"))]);
    assert!(!out.status.success());
    assert!(
        text(&out).contains("ragged.csv:5:15: α_z row has 14 cells"),
        "{}",
        text(&out)
    );
    let order = granhop(&[
        "fit-rft",
        &good,
        "--order",
        "4",
        "--out",
        path(&dir.join("o")),
    ]);
    assert!(!order.status.success());
    assert!(
        text(&order).contains("4 is not in 1..=3"),
        "{}",
        text(&order)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
