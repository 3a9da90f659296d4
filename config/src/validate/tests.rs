use crate::{load, ConfigError, RunConfig};
use std::path::{Path, PathBuf};

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("granhop-config-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path
}

/// Each test writes its own file: tests run in parallel.
fn error_of(name: &str, text: &str) -> String {
    let path = write(&format!("{name}.toml"), text);
    load(&path, &[]).expect_err("must be refused").to_string()
}

#[test]
fn defaults_are_valid_and_give_the_thesis_ground() {
    let c = RunConfig::default();
    c.validate().expect("defaults valid");
    let k = c.planner_ground().expect("ground").stiffness_n_per_m;
    assert!((k - 625.0).abs() < 1e-9, "{k}");
}

#[test]
fn unknown_key_is_named() {
    let e = error_of("case2", "[robot]\nbody_mas_kg = 1.0\n");
    assert!(e.contains("body_mas_kg"), "{e}");
}

#[test]
fn negative_mass_is_named_with_its_value() {
    let e = error_of("case3", "[robot]\nbody_mass_kg = -1.25\n");
    assert!(e.contains("robot.body_mass_kg = -1.25"), "{e}");
}

#[test]
fn positive_impact_velocity_is_refused() {
    let e = error_of("case4", "[hop]\nimpact_velocity_mps = 0.5\n");
    assert!(e.contains("hop.impact_velocity_mps = 0.5"), "{e}");
}

#[test]
fn control_period_must_be_a_multiple_of_the_physics_step() {
    let e = error_of("case5", "[timing]\nphysics_dt_s = 0.0003\n");
    assert!(
        e.contains("timing.physics_dt_s = 0.0003") && e.contains("multiple"),
        "{e}"
    );
}

#[test]
fn overrides_apply_and_are_checked() {
    let path = write("base.toml", "[hop]\nimpact_velocity_mps = -0.2\n");
    let c = load(
        &path,
        &[
            "hop.impact_velocity_mps=-1".into(),
            "controller.mode=ff".into(),
        ],
    )
    .expect("valid overrides");
    assert_eq!(c.hop.impact_velocity_mps, -1.0);
    assert_eq!(c.controller.mode, crate::ControllerMode::Feedforward);
    let bad = load(&path, &["nonsense".into()]).expect_err("bad override");
    assert!(matches!(bad, ConfigError::Override(_)));
    // A newline would let the value's text open sections of its own.
    let smuggled = load(&path, &["hop.impact_velocity_mps=-1\n[x]\ny=2".into()])
        .expect_err("multi-line override");
    assert!(matches!(smuggled, ConfigError::Override(_)), "{smuggled}");
    let unknown = load(&path, &["hop.speed=1".into()])
        .expect_err("unknown key")
        .to_string();
    assert!(unknown.contains("speed"), "{unknown}");
}

#[test]
fn rft_file_sets_the_ground_relative_to_the_config() {
    let rft = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/thesis_rft_order2.toml"),
    )
    .expect("thesis table");
    write("rft.toml", &rft);
    let path = write(
        "with_rft.toml",
        "[ground]\nmodel = \"rft-file\"\nrft_coefficients = \"rft.toml\"\n",
    );
    let c = load(&path, &[]).expect("valid");
    let k = c.planner_ground().expect("ground").stiffness_n_per_m;
    // alpha_z(0, pi/2) = 0.2962 N/cm^3 over 25 cm^2.
    assert!((k - 740.5).abs() < 0.2, "{k}");
    // The file without its model, or the model without its file, is refused.
    let e = error_of(
        "case-rft-no-model",
        "[ground]\nrft_coefficients = \"rft.toml\"\n",
    );
    assert!(
        e.contains("ground.rft_coefficients") && e.contains("rft-file"),
        "{e}"
    );
    let no_file = write("rft-no-file.toml", "[ground]\nmodel = \"rft-file\"\n");
    let e = load(&no_file, &[]).expect_err("no file").to_string();
    assert!(e.contains("ground.rft_coefficients"), "{e}");
}

#[test]
fn calibrated_ground_needs_a_dem_bed_or_a_file_and_a_foot_that_fits() {
    let e = error_of("case-cal-rft", "[ground]\nmodel = \"calibrated\"\n");
    assert!(
        e.contains("ground.model = calibrated") && e.contains("dem"),
        "{e}"
    );
    // (case, config, what the error names)
    let refused: [(&str, &str, &[&str]); 7] = [
        (
            "case-cal-wide",
            "[ground]\nworld = \"dem\"\nmodel = \"calibrated\"\n[robot]\nfoot_width_m = 0.5\n[bed]\nbox_size_m = [0.1, 0.1, 0.3]\n",
            &["robot.foot_width_m = 0.5"],
        ),
        (
            "case-cal-fit",
            "[calibration]\nfinal_depth_m = 0.05\nfit_depth_m = [0.01, 0.07]\n",
            &["calibration.fit_depth_m"],
        ),
        (
            "case-cal-speed",
            "[calibration]\nspeeds_mps = [0.1, -1.0]\n",
            &["calibration.speeds_mps = -1"],
        ),
        (
            "case-cal-release",
            "[calibration]\nrelease_depths_m = [0.02, 1.5]\n",
            &["calibration.release_depths_m = 1.5"],
        ),
        (
            "case-cal-release-reached",
            "[calibration]\nrelease_depths_m = [0.085, 0.09]\n",
            &["calibration.release_depths_m", "final_depth_m = 0.08"],
        ),
        (
            "case-cal-release-accel",
            "[calibration]\nrelease_accels_mps2 = []\n",
            &["calibration.release_accels_mps2"],
        ),
        (
            "case-deadline",
            "[controller]\nplan_deadline_ticks = 0\n",
            &["controller.plan_deadline_ticks = 0"],
        ),
    ];
    for (case, text, names) in refused {
        let e = error_of(case, text);
        assert!(names.iter().all(|n| e.contains(n)), "{case}: {e}");
    }
    // A named calibration that is not one is refused at load, naming it.
    let bad = write("not-a-calibration.toml", "k = 3\n");
    let cfg = write(
        "with-bad-calibration.toml",
        &format!(
            "[ground]\nworld = \"dem\"\nmodel = \"calibrated\"\ncalibration_file = {:?}\n",
            bad.display().to_string()
        ),
    );
    let e = load(&cfg, &[]).expect_err("bad calibration").to_string();
    assert!(
        e.contains("ground.calibration_file") && e.contains("not-a-calibration"),
        "{e}"
    );
}

#[test]
fn absurd_durations_and_fractional_nanosecond_periods_are_refused() {
    let e = error_of("case-huge", "[timing]\nstartup_timeout_s = 1e20\n");
    assert!(
        e.contains("timing.startup_timeout_s = 100000000000000000000"),
        "{e}"
    );
    let e = error_of(
        "case-3khz",
        "[timing]\ncontrol_rate_hz = 3000.0\nphysics_dt_s = 0.000333333333333\n",
    );
    assert!(e.contains("timing.control_rate_hz = 3000"), "{e}");
}

#[test]
fn a_missing_rft_file_is_refused_at_load() {
    let e = error_of(
        "case-rft",
        "[ground]\nrft_coefficients = \"no-such-file.toml\"\n",
    );
    assert!(e.contains("no-such-file.toml"), "{e}");
}

#[test]
fn a_frame_rate_above_the_control_rate_or_negative_is_refused() {
    let e = error_of("frames-fast", "[frames]\nrate_hz = 2000.0\n");
    assert!(e.contains("frames.rate_hz = 2000"), "{e}");
    assert!(e.contains("timing.control_rate_hz"), "{e}");
    let e = error_of("frames-negative", "[frames]\nrate_hz = -1.0\n");
    assert!(e.contains("frames.rate_hz = -1"), "{e}");
    let e = error_of("frames-key", "[frames]\nrate = 100.0\n");
    assert!(e.contains("rate"), "{e}");
}

#[test]
fn frames_are_off_by_default_and_fall_on_control_ticks() {
    let c = RunConfig::default();
    assert_eq!(c.frames.ticks_per_frame(c.timing.control_rate_hz), None);
    let mut f = c.frames.clone();
    f.rate_hz = 100.0;
    assert_eq!(f.ticks_per_frame(1000.0), Some(10));
    f.rate_hz = 1000.0;
    assert_eq!(f.ticks_per_frame(1000.0), Some(1));
}

#[test]
fn a_state_resend_no_shorter_than_the_tick_deadline_is_refused() {
    let e = error_of(
        "case-resend",
        "[timing]\ntick_deadline_s = 0.2\nstate_resend_s = 0.5\n",
    );
    assert!(
        e.contains("timing.state_resend_s = 0.5") && e.contains("tick_deadline_s (0.2 s)"),
        "{e}"
    );
}

#[test]
fn a_device_as_config_path_is_refused_without_reading_it() {
    let err = load(Path::new("/dev/zero"), &[]).expect_err("refused");
    let text = err.to_string();
    assert!(matches!(err, ConfigError::Read { .. }), "{text}");
    assert!(
        text.contains("/dev/zero") && text.contains("device"),
        "{text}"
    );
}

#[test]
fn another_calibration_seed_of_a_bed_the_seed_cannot_change_is_refused() {
    let e = error_of(
        "calibration-seed-same-bed",
        "[bed]\nlattice_jitter_fraction = 0.0\n\n[calibration]\nbed_seed = 2\n",
    );
    assert!(e.contains("calibration.bed_seed = 2"), "{e}");
    assert!(e.contains("bed.seed changes nothing"), "{e}");
    let fine = write(
        "calibration-seed-jittered.toml",
        "[bed]\nlattice_jitter_fraction = 0.01\n\n[calibration]\nbed_seed = 2\n",
    );
    load(&fine, &[]).expect("a jittered bed's seed 2 is another bed");
}
