//! The α table CSV of the thesis author's sweeps (the layout of the thesis's
//! `foot_robot/data*.csv` tables):
//! a header row of intrusion angles γ (rad), then one row per attack angle β
//! (rad, first cell) of α_z in N/cm³; then the same header and β rows for α_x.
//! Lines starting with `#` and blank lines are skipped. `granhop sweep` writes
//! this layout and `granhop fit-rft` reads it.

use crate::stats::mean_sd;
use std::path::{Path, PathBuf};

/// Angles may exceed ±π/2 by this much (the files print π/2 as 1.571).
const ANGLE_SLACK_RAD: f64 = 1e-3;

/// α_z and α_x over a (β, γ) grid.
#[derive(Clone, Debug, PartialEq)]
pub struct AlphaTable {
    /// Intrusion angles γ of the columns, rad (γ > 0 intrudes, γ < 0 extracts).
    pub gamma_rad: Vec<f64>,
    /// Attack angles β of the rows, rad.
    pub beta_rad: Vec<f64>,
    /// α_z, N/cm³, indexed `[row][column]`.
    pub alpha_z_n_per_cm3: Vec<Vec<f64>>,
    /// α_x, N/cm³, indexed `[row][column]`.
    pub alpha_x_n_per_cm3: Vec<Vec<f64>>,
}

/// Why an α table could not be read.
#[derive(Debug, thiserror::Error)]
pub enum AlphaTableError {
    /// The file could not be read.
    #[error("cannot read α table {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A cell or a line is wrong.
    #[error("{path}:{line}:{column}: {reason}")]
    Cell {
        /// The file.
        path: PathBuf,
        /// Line, from 1.
        line: usize,
        /// Column (cell), from 1.
        column: usize,
        /// What is wrong.
        reason: String,
    },
    /// Tables that should be averaged have different grids.
    #[error("{path}: its (β, γ) grid differs from {first}'s: {reason}")]
    Grid {
        /// The file that differs.
        path: PathBuf,
        /// The first file.
        first: PathBuf,
        /// Which axis.
        reason: String,
    },
}

/// One parsed block: its header's line number, γ, β and the rows.
struct Block {
    header_line: usize,
    gamma: Vec<f64>,
    beta: Vec<f64>,
    rows: Vec<Vec<f64>>,
}

/// One non-comment line: its number and cells.
struct Line<'a> {
    number: usize,
    cells: Vec<&'a str>,
}

struct Parser<'a> {
    path: &'a Path,
}

impl Parser<'_> {
    fn error(&self, line: usize, column: usize, reason: impl Into<String>) -> AlphaTableError {
        AlphaTableError::Cell {
            path: self.path.to_owned(),
            line,
            column,
            reason: reason.into(),
        }
    }

    fn number(&self, line: &Line, column: usize) -> Result<f64, AlphaTableError> {
        let text = line.cells[column].trim();
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(self.error(line.number, column + 1, format!("{text} is not finite"))),
            Err(_) => Err(self.error(line.number, column + 1, format!("{text:?} is not a number"))),
        }
    }

    fn angle(&self, line: &Line, column: usize, name: &str) -> Result<f64, AlphaTableError> {
        let v = self.number(line, column)?;
        let limit = std::f64::consts::FRAC_PI_2 + ANGLE_SLACK_RAD;
        if v.abs() > limit {
            return Err(self.error(
                line.number,
                column + 1,
                format!("{name} = {v} rad is outside −π/2 … π/2"),
            ));
        }
        Ok(v)
    }

    fn header(&self, line: &Line) -> Result<Vec<f64>, AlphaTableError> {
        if line.cells.len() < 2 {
            return Err(self.error(line.number, 1, "a header needs at least one γ column"));
        }
        let gamma = (1..line.cells.len())
            .map(|c| self.angle(line, c, "γ"))
            .collect::<Result<Vec<_>, _>>()?;
        for (c, pair) in gamma.windows(2).enumerate() {
            if pair[1] <= pair[0] {
                return Err(self.error(
                    line.number,
                    c + 3,
                    format!("γ = {} does not increase from {}", pair[1], pair[0]),
                ));
            }
        }
        Ok(gamma)
    }

    /// Reads one block: a header then β rows until the next header or the end.
    fn block<'l>(
        &self,
        lines: &mut std::iter::Peekable<impl Iterator<Item = Line<'l>>>,
        name: &str,
    ) -> Result<Block, AlphaTableError> {
        let header = lines.next().expect("caller checked");
        let gamma = self.header(&header)?;
        let (mut beta, mut rows) = (Vec::new(), Vec::new());
        while let Some(line) = lines.next_if(|l| !is_header(l)) {
            if line.cells.len() != gamma.len() + 1 {
                return Err(self.error(
                    line.number,
                    line.cells.len().min(gamma.len() + 1) + 1,
                    format!(
                        "{name} row has {} cells, the header on line {} has {}",
                        line.cells.len(),
                        header.number,
                        gamma.len() + 1
                    ),
                ));
            }
            beta.push(self.angle(&line, 0, "β")?);
            rows.push(
                (1..line.cells.len())
                    .map(|c| self.number(&line, c))
                    .collect::<Result<Vec<_>, _>>()?,
            );
        }
        if rows.is_empty() {
            return Err(self.error(header.number, 1, format!("the {name} block has no β rows")));
        }
        Ok(Block {
            header_line: header.number,
            gamma,
            beta,
            rows,
        })
    }
}

/// A header's first cell is empty or a label, never a number.
fn is_header(line: &Line) -> bool {
    line.cells[0].trim().parse::<f64>().is_err()
}

impl AlphaTable {
    /// Reads a table file.
    pub fn load(path: &Path) -> Result<Self, AlphaTableError> {
        let text =
            granhop_model::input_file::read_text(path).map_err(|source| AlphaTableError::Read {
                path: path.to_owned(),
                source,
            })?;
        Self::parse(&text, path)
    }

    /// Parses table text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, AlphaTableError> {
        let parser = Parser { path };
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
            .map(|(number, l)| Line {
                number,
                cells: l.split(',').collect(),
            })
            .peekable();
        let last_line = text.lines().count().max(1);
        match lines.peek() {
            None => return Err(parser.error(last_line, 1, "the file has no table")),
            Some(l) if !is_header(l) => {
                return Err(parser.error(l.number, 1, "expected the α_z header row of γ values"))
            }
            Some(_) => {}
        }
        let Block {
            gamma,
            beta,
            rows: alpha_z,
            ..
        } = parser.block(&mut lines, "α_z")?;
        if lines.peek().is_none() {
            return Err(parser.error(last_line, 1, "the α_x block is missing after α_z"));
        }
        let Block {
            header_line: x_header,
            gamma: gamma_x,
            beta: beta_x,
            rows: alpha_x,
        } = parser.block(&mut lines, "α_x")?;
        if let Some(c) = (0..gamma.len().max(gamma_x.len()))
            .find(|&c| gamma.get(c).is_none() || gamma.get(c) != gamma_x.get(c))
        {
            return Err(parser.error(
                x_header,
                c + 2,
                "the α_x header's γ values differ from the α_z header's",
            ));
        }
        if beta != beta_x {
            return Err(parser.error(
                x_header + 1,
                1,
                format!("the α_x block's β rows {beta_x:?} differ from α_z's {beta:?}"),
            ));
        }
        if let Some(extra) = lines.next() {
            return Err(parser.error(extra.number, 1, "unexpected third block"));
        }
        Ok(Self {
            gamma_rad: gamma,
            beta_rad: beta,
            alpha_z_n_per_cm3: alpha_z,
            alpha_x_n_per_cm3: alpha_x,
        })
    }

    /// The table in its CSV layout.
    pub fn to_csv(&self) -> String {
        let header: String = self.gamma_rad.iter().map(|g| format!(",{g}")).collect();
        let mut out = String::new();
        for block in [&self.alpha_z_n_per_cm3, &self.alpha_x_n_per_cm3] {
            out.push_str(&header);
            out.push('\n');
            for (beta, row) in self.beta_rad.iter().zip(block) {
                out.push_str(&beta.to_string());
                for v in row {
                    out.push_str(&format!(",{v}"));
                }
                out.push('\n');
            }
        }
        out
    }

    /// The cell-by-cell mean of `tables` (repeated sweeps), which must share a
    /// grid; `paths` name them in errors.
    pub fn mean(tables: &[(PathBuf, Self)]) -> Result<Self, AlphaTableError> {
        Self::cell_by_cell(tables, |values| mean_sd(values).0)
    }

    /// The cell-by-cell sample standard deviation (n − 1) of `tables`, as
    /// [`AlphaTable::mean`]: the spread over bed realisations.
    pub fn sd(tables: &[(PathBuf, Self)]) -> Result<Self, AlphaTableError> {
        Self::cell_by_cell(tables, |values| mean_sd(values).1)
    }

    /// Each cell of `tables` (one grid) reduced to one value.
    fn cell_by_cell(
        tables: &[(PathBuf, Self)],
        reduce: fn(&[f64]) -> f64,
    ) -> Result<Self, AlphaTableError> {
        let (first_path, first) = tables.first().expect("at least one table");
        for (path, t) in &tables[1..] {
            let axis = if t.gamma_rad != first.gamma_rad {
                Some("the γ columns differ")
            } else if t.beta_rad != first.beta_rad {
                Some("the β rows differ")
            } else {
                None
            };
            if let Some(reason) = axis {
                return Err(AlphaTableError::Grid {
                    path: path.clone(),
                    first: first_path.clone(),
                    reason: reason.to_owned(),
                });
            }
        }
        let average = |pick: fn(&Self) -> &Vec<Vec<f64>>| -> Vec<Vec<f64>> {
            (0..first.beta_rad.len())
                .map(|r| {
                    (0..first.gamma_rad.len())
                        .map(|c| {
                            let cell: Vec<f64> =
                                tables.iter().map(|(_, t)| pick(t)[r][c]).collect();
                            reduce(&cell)
                        })
                        .collect()
                })
                .collect()
        };
        Ok(Self {
            gamma_rad: first.gamma_rad.clone(),
            beta_rad: first.beta_rad.clone(),
            alpha_z_n_per_cm3: average(|t| &t.alpha_z_n_per_cm3),
            alpha_x_n_per_cm3: average(|t| &t.alpha_x_n_per_cm3),
        })
    }
}

#[cfg(test)]
mod tests;
