use super::*;

fn data_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data/foot_robot")
        .join(name)
}

fn parse_err(text: &str) -> String {
    AlphaTable::parse(text, Path::new("t.csv"))
        .expect_err("should be refused")
        .to_string()
}

const SMALL: &str = ",-1.5,0.5,1.5\n0,1,2,3\n0.5,4,5,6\n,-1.5,0.5,1.5\n0,-1,-2,-3\n0.5,-4,-5,-6\n";

#[test]
fn the_thesis_sweeps_load_with_their_grid() {
    let t = AlphaTable::load(&data_file("data1.csv")).expect("loads");
    assert_eq!(t.gamma_rad.len(), 14);
    assert_eq!(
        t.beta_rad,
        [1.571, 1.047, 0.524, 0.0, -0.524, -1.047, -1.571]
    );
    assert!((t.alpha_z_n_per_cm3[3][13] - 0.245650237).abs() < 1e-12);
    assert!((t.alpha_x_n_per_cm3[6][0] - 0.000161281).abs() < 1e-12);
}

#[test]
fn a_table_survives_its_csv_form_and_means_average_cells() {
    let t = AlphaTable::parse(SMALL, Path::new("t.csv")).expect("parses");
    assert_eq!(
        AlphaTable::parse(&t.to_csv(), Path::new("u.csv")).expect("again"),
        t
    );
    let mut doubled = t.clone();
    doubled.alpha_z_n_per_cm3[1][2] = 12.0;
    let tables = [("a".into(), t), ("b".into(), doubled)];
    let mean = AlphaTable::mean(&tables).expect("same grid");
    assert_eq!(mean.alpha_z_n_per_cm3[1][2], 9.0);
    assert_eq!(mean.alpha_x_n_per_cm3[0][0], -1.0);
    // The spread of 6 and 12 is 6/√2; equal cells have none.
    let sd = AlphaTable::sd(&tables).expect("same grid");
    assert!((sd.alpha_z_n_per_cm3[1][2] - 6.0 / 2f64.sqrt()).abs() < 1e-12);
    assert_eq!(sd.alpha_x_n_per_cm3[0][0], 0.0);
}

#[test]
fn comments_and_blank_lines_are_skipped() {
    let text = format!(
        "# a sweep\n\n{}",
        SMALL.replace(",-1.5,0.5,1.5\n0,-1", "\n,-1.5,0.5,1.5\n0,-1")
    );
    assert!(AlphaTable::parse(&text, Path::new("t.csv")).is_ok());
}

#[test]
fn bad_tables_name_file_line_and_column() {
    let bad_number = SMALL.replace("0.5,4,5", "0.5,4,x5");
    assert_eq!(parse_err(&bad_number), "t.csv:3:3: \"x5\" is not a number");
    let ragged = SMALL.replace("0.5,4,5,6", "0.5,4,5");
    let err = parse_err(&ragged);
    assert!(err.starts_with("t.csv:3:4: α_z row has 3 cells"), "{err}");
    let nan = SMALL.replace("0,-1,", "0,NaN,");
    assert_eq!(parse_err(&nan), "t.csv:5:2: NaN is not finite");
    let wide_gamma = SMALL.replacen(",1.5\n", ",3.0\n", 1);
    assert!(parse_err(&wide_gamma).starts_with("t.csv:1:4: γ = 3 rad is outside"));
    let wide_beta = SMALL.replace("0.5,-4", "2.5,-4");
    assert!(parse_err(&wide_beta).starts_with("t.csv:6:1: β = 2.5 rad is outside"));
    let no_x: String = SMALL.lines().take(3).map(|l| format!("{l}\n")).collect();
    assert!(parse_err(&no_x).contains("α_x block is missing"));
    let other_beta = SMALL.replace("0.5,-4", "0.25,-4");
    assert!(parse_err(&other_beta).starts_with("t.csv:5:1: the α_x block's β rows"));
    let unsorted = SMALL.replacen(",0.5,", ",-1.55,", 1);
    assert!(
        parse_err(&unsorted).starts_with("t.csv:1:3:"),
        "{}",
        parse_err(&unsorted)
    );
    assert!(parse_err("").contains("no table"));
}

#[test]
fn means_refuse_different_grids() {
    let t = AlphaTable::parse(SMALL, Path::new("t.csv")).expect("parses");
    let mut other = t.clone();
    other.gamma_rad[0] = -1.4;
    let err = AlphaTable::mean(&[("a.csv".into(), t), ("b.csv".into(), other)])
        .expect_err("grids differ")
        .to_string();
    assert_eq!(
        err,
        "b.csv: its (β, γ) grid differs from a.csv's: the γ columns differ"
    );
}

#[test]
fn a_missing_file_is_named() {
    let err = AlphaTable::load(Path::new("/nonexistent/alpha.csv"))
        .expect_err("absent")
        .to_string();
    assert!(err.contains("/nonexistent/alpha.csv"), "{err}");
}
