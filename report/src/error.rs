//! Why a report could not be made.

use std::fmt;
use std::path::PathBuf;

/// Why a run could not be analysed, written out or plotted.
#[derive(Debug)]
pub enum ReportError {
    /// The recording could not be read.
    Read(granhop_recorder::ReadError),
    /// The recording holds no plan with status solved.
    NoSolvedPlan {
        /// The recording (its path, or its run id when the path is not known).
        file: String,
        /// How many plans it holds (all unsolved).
        plans: usize,
    },
    /// The run config in the recording's metadata is not valid.
    Config(String),
    /// A file could not be created or written.
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The CSV writer failed.
    Csv {
        /// The file.
        path: PathBuf,
        /// The writer's error.
        source: csv::Error,
    },
    /// The summary could not be encoded as JSON, or `extra` is not an object.
    Json(String),
    /// Drawing the plot failed.
    Plot {
        /// The image file.
        path: PathBuf,
        /// What went wrong.
        detail: String,
    },
}

impl fmt::Display for ReportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Read(e) => write!(f, "{e}"),
            Self::NoSolvedPlan { file, plans } => write!(
                f,
                "no solved plan in {file} ({plans} plan(s) recorded, none with status solved)"
            ),
            Self::Config(detail) => write!(f, "recorded run config: {detail}"),
            Self::Io { path, source } => write!(f, "cannot write {}: {source}", path.display()),
            Self::Csv { path, source } => write!(f, "cannot write {}: {source}", path.display()),
            Self::Json(detail) => write!(f, "summary JSON: {detail}"),
            Self::Plot { path, detail } => {
                write!(f, "cannot draw plot {}: {detail}", path.display())
            }
        }
    }
}

impl std::error::Error for ReportError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Read(e) => Some(e),
            Self::Io { source, .. } => Some(source),
            Self::Csv { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl From<granhop_recorder::ReadError> for ReportError {
    fn from(e: granhop_recorder::ReadError) -> Self {
        Self::Read(e)
    }
}
