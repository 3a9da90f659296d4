//! `granhop bench dem --config`: the DEM throughput on a config's own settled
//! bed (a run config's or an intrusion config's, shrunk by overrides to a
//! quick test), settled into the bed cache first; the benchmark's lines
//! printed for one thread and all; bad arguments and bad overrides refused
//! with exit code 2.

mod common;

use common::{config, granhop, out_dir, text};

/// `granhop bench dem --config <name> --steps 3 --bed-cache <cache>`, with
/// `overrides` (`KEY=VALUE`, each after a `--set`).
fn bench_config(name: &str, cache: &std::path::Path, overrides: &[&str]) -> std::process::Output {
    let cfg = config(name);
    let mut args = vec![
        "bench",
        "dem",
        "--config",
        cfg.to_str().expect("utf-8"),
        "--steps",
        "3",
        "--bed-cache",
        cache.to_str().expect("utf-8"),
    ];
    for o in overrides {
        args.extend(["--set", o]);
    }
    granhop(&args)
}

/// A small bed: 500 spheres in a 5 × 5 cm box.
const SMALL_BED: [&str; 2] = ["bed.spheres=500", "bed.box_size_m=[0.05, 0.05, 0.2]"];

#[test]
fn a_run_configs_and_an_intrusion_configs_beds_are_benched_after_settling_into_the_cache() {
    let dir = out_dir("bench-dem-config");
    let cache = dir.join("beds");
    for name in ["hop_dem_small.toml", "intrude_small.toml"] {
        let out = bench_config(name, &cache, &SMALL_BED);
        let said = text(&out);
        assert!(out.status.success(), "{name}: {said}");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            stdout.contains(&format!("{name} (500 spheres), 3 steps of ")),
            "{name}: {stdout}"
        );
        assert!(stdout.contains("  1 thread(s): "), "{name}: {stdout}");
        assert!(
            stdout.matches("    per sphere-step: neighbours ").count() == 2,
            "{name}: a stage line for one thread and for all: {stdout}"
        );
        assert!(
            said.contains(&cache.display().to_string()) && said.contains(".snap"),
            "{name}: the bed's snapshot named: {said}"
        );
    }
    let snapshots = std::fs::read_dir(&cache).expect("the cache").count();
    assert_eq!(snapshots, 2, "one settled bed per config");
}

#[test]
fn a_bad_override_or_peers_with_a_config_is_refused_with_exit_code_2() {
    let dir = out_dir("bench-dem-refused");
    let cache = dir.join("beds");
    let unknown = bench_config("intrude_small.toml", &cache, &["bed.sphere_count=500"]);
    assert_eq!(unknown.status.code(), Some(2), "{}", text(&unknown));
    assert!(
        text(&unknown).contains("sphere_count"),
        "{}",
        text(&unknown)
    );
    let cfg = config("intrude_small.toml");
    let with_peers = granhop(&[
        "bench",
        "dem",
        "--config",
        cfg.to_str().expect("utf-8"),
        "--peers",
        "kit",
    ]);
    assert_eq!(with_peers.status.code(), Some(2), "{}", text(&with_peers));
    let neither = granhop(&["bench", "dem"]);
    assert_eq!(neither.status.code(), Some(2), "{}", text(&neither));
    let set_without_config = granhop(&["bench", "dem", "bed.data.gz", "--set", "bed.seed=2"]);
    assert_eq!(
        set_without_config.status.code(),
        Some(2),
        "{}",
        text(&set_without_config)
    );
    let missing = bench_config("no_such_config.toml", &cache, &[]);
    assert_eq!(missing.status.code(), Some(2), "{}", text(&missing));
    assert!(
        text(&missing).contains("no_such_config.toml"),
        "{}",
        text(&missing)
    );
    assert!(
        !cache.exists(),
        "nothing settled for a refused command: {}",
        cache.display()
    );
}
