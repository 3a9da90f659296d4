use super::*;
use std::path::{Path, PathBuf};

fn thesis_tables() -> AlphaTable {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/foot_robot");
    let tables: Vec<(PathBuf, AlphaTable)> = ["data1.csv", "data2.csv", "data3.csv"]
        .iter()
        .map(|f| {
            let p = dir.join(f);
            let t = AlphaTable::load(&p).expect("loads");
            (p, t)
        })
        .collect();
    AlphaTable::mean(&tables).expect("same grid")
}

/// A known order-2 series sampled on a grid over the whole fit domain.
fn sampled(model: &RftModel) -> Vec<FitPoint> {
    let mut points = Vec::new();
    for i in 0..8 {
        for j in 0..16 {
            let beta = -FRAC_PI_2 + PI * f64::from(i) / 8.0;
            let gamma = -PI + 2.0 * PI * f64::from(j) / 16.0 + 0.05;
            points.push(FitPoint {
                beta_rad: beta,
                gamma_rad: gamma,
                alpha_z_n_per_cm3: model.alpha_z_n_per_cm3(beta, gamma),
                alpha_x_n_per_cm3: model.alpha_x_n_per_cm3(beta, gamma),
                measured: true,
            });
        }
    }
    points
}

fn known_model() -> RftModel {
    let term = |m, n, a, b, c, d| FourierTerm { m, n, a, b, c, d };
    RftModel {
        order: 2,
        terms: vec![
            term(0, 0, 0.06, 0.0, 0.05, 0.0),
            term(1, -1, 0.01, 0.02, -0.003, 0.004),
            term(-1, 1, 0.01, -0.02, -0.003, -0.004),
            term(0, 2, -0.008, 0.001, 0.002, 0.0005),
            term(0, -2, -0.008, -0.001, 0.002, -0.0005),
        ],
    }
}

#[test]
fn a_sampled_series_is_recovered_term_by_term() {
    let truth = known_model();
    for order in [2, 3] {
        let fitted = fit(&sampled(&truth), order).expect("fits");
        assert_eq!(fitted.terms.len(), (2 * order as usize + 1).pow(2));
        for t in &fitted.terms {
            let expected = truth
                .terms
                .iter()
                .find(|e| (e.m, e.n) == (t.m, t.n))
                .copied()
                .unwrap_or(FourierTerm {
                    m: t.m,
                    n: t.n,
                    a: 0.0,
                    b: 0.0,
                    c: 0.0,
                    d: 0.0,
                });
            for (got, want) in [
                (t.a, expected.a),
                (t.b, expected.b),
                (t.c, expected.c),
                (t.d, expected.d),
            ] {
                assert!(
                    (got - want).abs() < 1e-12,
                    "order {order} ({}, {}): {got} vs {want}",
                    t.m,
                    t.n
                );
            }
        }
    }
}

#[test]
fn the_thesis_grid_becomes_six_plates_mirrored_onto_the_full_circle() {
    let table = thesis_tables();
    let points = fit_points(&table, Mirror::Thesis);
    // β = ±π/2 is one plate; γ = ±π/2 lie on the mirror line.
    assert_eq!(points.len(), 6 * (14 + 12));
    assert!(points
        .iter()
        .all(|p| p.alpha_z_n_per_cm3 >= 0.0 && p.alpha_x_n_per_cm3 >= 0.0));
    let mirrored = points
        .iter()
        .find(|p| !p.measured && p.beta_rad == 0.0 && (p.gamma_rad - (PI - 0.2)).abs() < 1e-12)
        .expect("γ = 0.2 mirrored to π − 0.2");
    assert!((mirrored.alpha_z_n_per_cm3 - table.alpha_z_n_per_cm3[3][7].abs()).abs() < 1e-15);
    let scene = fit_points(&table, Mirror::Scene);
    let image = scene
        .iter()
        .find(|p| {
            !p.measured
                && (p.beta_rad + 0.524).abs() < 1e-12
                && (p.gamma_rad - (PI - 0.2)).abs() < 1e-12
        })
        .expect("(0.524, 0.2) mirrored to (−0.524, π − 0.2)");
    assert!((image.alpha_z_n_per_cm3 - table.alpha_z_n_per_cm3[2][7].abs()).abs() < 1e-15);
}

#[test]
fn the_thesis_sweeps_fit_within_the_thesis_error_and_better_with_order() {
    let points = fit_points(&thesis_tables(), Mirror::Thesis);
    let mut previous = (f64::INFINITY, f64::INFINITY);
    for order in 1..=MAX_ORDER {
        let model = fit(&points, order).expect("fits");
        let (z, x) = error_stats(&residuals(&model, &points));
        assert!(
            z.mean < previous.0 && x.mean < previous.1,
            "order {order}: {z:?} {x:?}"
        );
        if order == 2 {
            // Thesis Fig. 3.7: mean and standard deviation below 0.0211 N/cm³.
            for s in [z, x] {
                assert!(s.mean <= 0.0211 && s.sd <= 0.0211, "order 2: {s:?}");
            }
        }
        previous = (z.mean, x.mean);
    }
}

#[test]
fn unsupported_orders_and_empty_data_are_refused() {
    let points = sampled(&known_model());
    assert_eq!(fit(&points, 0), Err(FitError::Order(0)));
    assert_eq!(
        fit(&points, 4).expect_err("order 4").to_string(),
        "Fourier order 4 is not supported: orders 1 to 3"
    );
    assert_eq!(fit(&[], 2), Err(FitError::NoPoints));
}

#[test]
fn a_fitted_model_survives_its_coefficient_file() {
    let model = fit(&sampled(&known_model()), 2).expect("fits");
    let dir = tempfile_dir();
    let path = dir.join("fit.toml");
    std::fs::write(&path, model.to_toml("fitted in a test\nsecond line")).expect("write");
    let text = std::fs::read_to_string(&path).expect("read");
    assert!(
        text.starts_with("# fitted in a test\n# second line\n"),
        "{text}"
    );
    assert_eq!(RftModel::load(&path).expect("loads"), model);
}

fn tempfile_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("granhop-rft-fit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    dir
}
