//! The analysis as files: the hop table as CSV and the whole analysis as JSON.

use super::analysis::RunAnalysis;
use super::error::ReportError;
use serde_json::Value;
use std::path::Path;

/// Header row of the hops CSV, in column order.
pub const HOPS_CSV_HEADER: [&str; 13] = [
    "hop",
    "v0_mps",
    "controller",
    "start_s",
    "end_s",
    "desired_com_height_m",
    "actual_com_height_m",
    "desired_com_velocity_mps",
    "actual_com_velocity_mps",
    "height_error_pct",
    "velocity_error_pct",
    "height_error_m",
    "velocity_error_mps",
];

/// Writes one row per complete hop to `path` (comma separated, header first,
/// an empty cell where a value is `None`), readable by pandas and MATLAB.
/// A run without complete hops gets the header only.
pub fn write_hops_csv(path: &Path, analysis: &RunAnalysis) -> Result<(), ReportError> {
    let csv_error = |source| ReportError::Csv {
        path: path.to_owned(),
        source,
    };
    let mut writer = csv::WriterBuilder::new()
        .has_headers(false)
        .from_path(path)
        .map_err(csv_error)?;
    writer.write_record(HOPS_CSV_HEADER).map_err(csv_error)?;
    for row in &analysis.hops {
        writer.serialize(row).map_err(csv_error)?;
    }
    writer.flush().map_err(|source| ReportError::Io {
        path: path.to_owned(),
        source,
    })
}

/// Writes the analysis as pretty JSON to `path`, with the keys of `extra` (an
/// object, e.g. the run id and wall time; `null` for none) added at the top
/// level. A key of `extra` replaces the analysis key of the same name.
pub fn write_summary_json(
    path: &Path,
    analysis: &RunAnalysis,
    extra: Value,
) -> Result<(), ReportError> {
    let mut summary =
        serde_json::to_value(analysis).map_err(|e| ReportError::Json(e.to_string()))?;
    let Value::Object(fields) = &mut summary else {
        return Err(ReportError::Json(
            "analysis is not a JSON object".to_owned(),
        ));
    };
    match extra {
        Value::Null => {}
        Value::Object(more) => fields.extend(more),
        other => {
            return Err(ReportError::Json(format!(
                "extra summary fields must be an object, got {other}"
            )))
        }
    }
    let mut text =
        serde_json::to_string_pretty(&summary).map_err(|e| ReportError::Json(e.to_string()))?;
    text.push('\n');
    std::fs::write(path, text).map_err(|source| ReportError::Io {
        path: path.to_owned(),
        source,
    })
}
