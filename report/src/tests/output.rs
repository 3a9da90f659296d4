//! The CSV, JSON, table and plot outputs.

use super::{close, plan, record};
use crate::{
    analyse, format_hop_table, plot_com, write_hops_csv, write_summary_json, ReportError,
    HOPS_CSV_HEADER,
};
use granhop_bus::Plan;
use granhop_model::HopperParams;
use serde_json::{json, Value};

fn field(row: &csv::StringRecord, name: &str) -> String {
    let i = HOPS_CSV_HEADER
        .iter()
        .position(|h| *h == name)
        .expect("column");
    row.get(i).expect("cell").to_owned()
}

fn number(row: &csv::StringRecord, name: &str) -> f64 {
    field(row, name).parse().expect("a number")
}

#[test]
fn the_hops_csv_reads_back() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("hops.csv");
    let a = analyse(&record(), &HopperParams::default()).expect("analyses");
    write_hops_csv(&path, &a).expect("writes");
    let text = std::fs::read_to_string(&path).expect("reads");
    assert!(text.starts_with(
        "hop,v0_mps,controller,start_s,end_s,desired_com_height_m,actual_com_height_m,\
         desired_com_velocity_mps,actual_com_velocity_mps,height_error_pct,\
         velocity_error_pct,height_error_m,velocity_error_mps\n"
    ));
    let mut reader = csv::Reader::from_path(&path).expect("opens");
    let header: Vec<String> = reader
        .headers()
        .expect("header")
        .iter()
        .map(str::to_owned)
        .collect();
    assert_eq!(header, HOPS_CSV_HEADER);
    let rows: Vec<csv::StringRecord> = reader.records().collect::<Result<_, _>>().expect("rows");
    assert_eq!(rows.len(), 2);
    for (row, hop) in rows.iter().zip(&a.hops) {
        assert_eq!(field(row, "hop"), hop.hop.to_string());
        assert_eq!(field(row, "controller"), "ff");
        assert_eq!(number(row, "v0_mps"), hop.v0_mps);
        assert_eq!(number(row, "end_s"), hop.end_s);
        assert_eq!(number(row, "actual_com_height_m"), hop.actual_com_height_m);
        assert_eq!(number(row, "height_error_pct"), hop.height_error_pct);
        assert_eq!(
            Some(number(row, "velocity_error_pct")),
            hop.velocity_error_pct
        );
    }
}

#[test]
fn a_missing_value_is_an_empty_csv_cell() {
    let mut r = record();
    r.plans = vec![plan(1, Plan::SOLVED)];
    r.plans[0].impact_velocity_mps = 0.0;
    let a = analyse(&r, &HopperParams::default()).expect("analyses");
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("hops.csv");
    write_hops_csv(&path, &a).expect("writes");
    let mut reader = csv::Reader::from_path(&path).expect("opens");
    let rows: Vec<csv::StringRecord> = reader.records().collect::<Result<_, _>>().expect("rows");
    assert_eq!(rows.len(), 2);
    assert_eq!(field(&rows[0], "velocity_error_pct"), "");
    close(number(&rows[0], "velocity_error_mps"), -0.485_905);
}

#[test]
fn the_summary_json_holds_the_analysis_and_the_extra_keys() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("summary.json");
    let a = analyse(&record(), &HopperParams::default()).expect("analyses");
    let extra = json!({ "run_id": "test-run", "wall_time_s": 1.5 });
    write_summary_json(&path, &a, extra).expect("writes");
    let text = std::fs::read_to_string(&path).expect("reads");
    let v: Value = serde_json::from_str(&text).expect("valid JSON");
    assert_eq!(v["run_id"], "test-run");
    assert_eq!(v["wall_time_s"], 1.5);
    assert_eq!(v["status"], "finished");
    assert_eq!(v["controller"], "ff");
    assert_eq!(v["ticks"], 251);
    assert_eq!(v["messages"]["plans"], 3);
    assert_eq!(v["incomplete_hops"], 1);
    assert_eq!(v["plan"]["seq"], 1);
    assert_eq!(v["hops"].as_array().map(Vec::len), Some(2));
    assert_eq!(v["hops"][0]["end_s"], 0.1005);
    assert!(text.contains("\n  \"hops\": ["), "pretty printed");

    write_summary_json(&path, &a, Value::Null).expect("no extra keys");
    let e = write_summary_json(&path, &a, json!([1])).expect_err("not an object");
    assert!(matches!(e, ReportError::Json(_)), "{e}");
}

#[test]
fn the_hop_table_is_aligned() {
    let a = analyse(&record(), &HopperParams::default()).expect("analyses");
    let table = format_hop_table(&a);
    let lines: Vec<&str> = table.lines().collect();
    assert!(lines[0].contains("controller ff"), "{table}");
    assert!(lines[0].contains("V0 = -0.500 m/s"), "{table}");
    assert!(lines[1].trim_start().starts_with("hop"), "{table}");
    let width = lines[1].chars().count();
    for line in &lines[2..5] {
        assert_eq!(line.chars().count(), width, "{table}");
    }
    assert!(lines[3].contains("0.2090"), "{table}");
    assert!(lines[3].contains("+0.34"), "{table}");
    assert!(lines[5].contains("1 incomplete hop(s)"), "{table}");
    // The fixture's two hops are within 1 %; three plans recorded.
    assert!(
        lines[6].starts_with("2 of 2 hop(s) within |η| < 1 %")
            && lines[6].contains("3 plan(s), 0 re-plan(s) missed"),
        "{table}"
    );
}

#[test]
fn plot_com_writes_a_png_and_an_svg() {
    let dir = tempfile::tempdir().expect("temp dir");
    let png = dir.path().join("com.png");
    let r = record();
    let p = HopperParams::default();
    let a = analyse(&r, &p).expect("analyses");
    plot_com(&r, &a, &p, &png).expect("plots");
    let bytes = std::fs::read(&png).expect("png");
    assert!(bytes.len() > 1000);
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"));
    let svg = std::fs::read_to_string(dir.path().join("com.svg")).expect("svg");
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
    assert!(svg.contains("CoM height (m)"));
    assert!(svg.contains("CoM velocity (m/s)"));
    assert!(svg.contains("V0 = -0.50 m/s, controller ff"));
}

#[test]
fn plot_com_reports_a_bad_path() {
    let r = record();
    let p = HopperParams::default();
    let a = analyse(&r, &p).expect("analyses");
    let png = std::path::Path::new("/nonexistent-dir/com.png");
    let e = plot_com(&r, &a, &p, png).expect_err("cannot write");
    assert!(e.to_string().contains("/nonexistent-dir/com.png"), "{e}");
}
