//! What a person reads and looks at: the hop analysis of a recording (thesis
//! Eq. 4.11), its CSV, JSON and terminal-table forms, the plots (the CoM of
//! thesis Fig. 4.6, plans, stresses, fits, error bars), pictures and videos of
//! a recording's particle frames ([`render`]), and progress bars
//! ([`progress`]).
//!
//! ```text
//! let record = granhop_recorder::read_run(path)?;
//! let analysis = report::analyse(&record, &params)?;
//! report::write_hops_csv(&dir.join("hops.csv"), &analysis)?;
//! report::write_summary_json(&dir.join("summary.json"), &analysis, extra)?;
//! println!("{}", report::format_hop_table(&analysis));
//! report::plot_com(&record, &analysis, &params, &dir.join("com.png"))?;
//! ```

mod analysis;
mod calibration_plot;
mod com;
mod error;
mod error_bars;
mod error_map;
mod force_compare;
mod plan_plot;
mod plot;
pub mod progress;
pub mod render;
mod stance_force;
mod stress_plot;
mod table;
mod write;

pub use analysis::{
    analyse, analyse_file, controller_mode, HopRow, MessageCounts, PlanSummary, RunAnalysis,
    DEFAULT_CONTROLLER_MODE,
};
pub use calibration_plot::{
    plot_calibration, CalibrationPlot, CalibrationSeries, CALIBRATION_PLOT_SIZE,
};
pub use error::ReportError;
pub use error_bars::{
    plot_error_bars, ErrorBarFigure, ErrorBarPanel, ErrorBarSeries, ERROR_BARS_SIZE,
};
pub use error_map::{
    plot_error_map, plot_fit_errors, ErrorMap, ErrorPanel, OrderErrors, ERROR_MAP_SIZE,
    FIT_ERRORS_SIZE,
};
pub use force_compare::{plot_force_compare, ForceCompare, ForcePair, FORCE_COMPARE_SIZE};
pub use plan_plot::{plot_plan, PLAN_PLOT_SIZE};
pub use plot::{plot_com, plot_com_runs, PLOT_SIZE};
pub use stance_force::{plot_stance_force, StanceForce, StanceSample, STANCE_FORCE_SIZE};
pub use stress_plot::{plot_stress, StressLine, StressPlot, STRESS_PLOT_SIZE};
pub use table::{ending_line, format_hop_table};
pub use write::{write_hops_csv, write_summary_json, HOPS_CSV_HEADER};

#[cfg(test)]
mod tests;
