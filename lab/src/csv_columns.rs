//! Numeric CSV columns read by name (the lab's own outputs, e.g. a trial's
//! `forces.csv`), with errors that name the file, the column and the line.

use anyhow::Context;
use std::path::Path;

/// The columns `names` of the CSV file at `path`, one row of numbers per
/// record, in the order of `names`.
pub(crate) fn read_columns<const N: usize>(
    path: &Path,
    names: [&str; N],
) -> anyhow::Result<Vec<[f64; N]>> {
    let mut reader =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let headers = reader.headers()?.clone();
    let mut columns = [0; N];
    for (column, name) in columns.iter_mut().zip(names) {
        *column = headers
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("{}: no column {name}", path.display()))?;
    }
    let mut rows = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let record = record?;
        let mut row = [0.0; N];
        for (value, &c) in row.iter_mut().zip(&columns) {
            *value = record[c]
                .parse()
                .with_context(|| format!("{}:{}: column {}", path.display(), i + 2, c + 1))?;
        }
        rows.push(row);
    }
    Ok(rows)
}
