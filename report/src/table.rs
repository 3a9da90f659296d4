//! The hop table for the terminal.

use super::analysis::RunAnalysis;
use std::fmt::Write;

/// Column headings and widths of the hop table.
const COLUMNS: [(&str, usize); 9] = [
    ("hop", 4),
    ("start s", 9),
    ("end s", 9),
    ("h des m", 9),
    ("h act m", 9),
    ("η %", 8),
    ("v des m/s", 10),
    ("v act m/s", 10),
    ("v err %", 8),
];

/// The analysis as an aligned text table: a line on the run and plan, one row
/// per complete hop (desired and actual CoM at the hop end, η and the velocity
/// error), then the largest |η| and the counts of skipped hops and missed or
/// rejected commands.
pub fn format_hop_table(analysis: &RunAnalysis) -> String {
    let mut out = String::new();
    let p = &analysis.plan;
    // Writing to a String cannot fail.
    let _ = writeln!(
        out,
        "{}; controller {}, V0 = {:.3} m/s, k_g = {:.1} N/m, hop {:.4} s, cost {:.3} N²s",
        ending_line(analysis),
        analysis.controller,
        p.v0_mps,
        p.ground_stiffness_n_per_m,
        p.hop_duration_s,
        p.cost_n2_s
    );
    let header: Vec<String> = COLUMNS
        .iter()
        .map(|(name, width)| format!("{name:>width$}"))
        .collect();
    let header = header.join(" ");
    let _ = writeln!(out, "{header}");
    let _ = writeln!(out, "{}", "-".repeat(header.chars().count()));
    for row in &analysis.hops {
        let v_err = row
            .velocity_error_pct
            .map_or_else(|| "-".to_owned(), |e| format!("{e:+.2}"));
        let cells = [
            row.hop.to_string(),
            format!("{:.4}", row.start_s),
            format!("{:.4}", row.end_s),
            format!("{:.4}", row.desired_com_height_m),
            format!("{:.4}", row.actual_com_height_m),
            format!("{:+.2}", row.height_error_pct),
            format!("{:+.4}", row.desired_com_velocity_mps),
            format!("{:+.4}", row.actual_com_velocity_mps),
            v_err,
        ];
        let line: Vec<String> = cells
            .iter()
            .zip(COLUMNS)
            .map(|(cell, (_, width))| format!("{cell:>width$}"))
            .collect();
        let _ = writeln!(out, "{}", line.join(" "));
    }
    if analysis.hops.is_empty() {
        let _ = writeln!(out, "(no complete hops)");
    }
    let max = analysis
        .max_abs_height_error_pct
        .map_or_else(|| "-".to_owned(), |m| format!("{m:.2} %"));
    let _ = writeln!(
        out,
        "max |η| {max}; {} incomplete hop(s) skipped; {} tick(s), {} missed, {} rejected command(s)",
        analysis.incomplete_hops,
        analysis.ticks,
        analysis.missed_commands,
        analysis.rejected_commands
    );
    let within = analysis
        .hops
        .iter()
        .filter(|h| h.height_error_pct.abs() < WITHIN_PCT)
        .count();
    let _ = writeln!(
        out,
        "{within} of {} hop(s) within |η| < {WITHIN_PCT} % (the thesis's claim: 2 %); {} plan(s), {} re-plan(s) missed",
        analysis.hops.len(),
        analysis.messages.plans,
        analysis.missed_plans
    );
    out
}

/// The per-hop error the table counts hops within, %.
const WITHIN_PCT: f64 = 1.0;

/// How the run ended, in words: `run finished: 5 complete hops, max |η| 0.27 %`,
/// `run failed (stroke limit) after 3 complete hops`, …
pub fn ending_line(analysis: &RunAnalysis) -> String {
    let hops = match analysis.hops.len() {
        1 => "1 complete hop".to_owned(),
        n => format!("{n} complete hops"),
    };
    let mut line = match analysis.status.as_str() {
        "finished" => match analysis.max_abs_height_error_pct {
            Some(max) => format!("run finished: {hops}, max |η| {max:.2} %"),
            None => format!("run finished: {hops}"),
        },
        "failed" => format!("run failed ({}) after {hops}", analysis.failure),
        "running" => format!("recording ends while the run went on, after {hops}"),
        _ => "recording holds no robot state".to_owned(),
    };
    if analysis.missing_states > 0 {
        line += &format!(
            "; the recording misses {} state(s) (its recorder fell behind)",
            analysis.missing_states
        );
    }
    if analysis.refused_plans > 0 {
        line += &format!(
            "; {} recorded plan(s) refused as unusable (see the log)",
            analysis.refused_plans
        );
    }
    line
}
