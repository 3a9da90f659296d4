//! The peer DEM codes of the bench kit (`granhop bench dem --peers KIT`), timed on
//! the same settled bed in the same run as granhop's engine: LAMMPS
//! `gran/hertz/history` and LIGGGHTS `hertz tangential history`, one MPI rank,
//! through the kit's own `run.sh` (Debian's `lammps`, `liggghts`, `openmpi-bin`).

use anyhow::{bail, Context};
use std::path::Path;
use std::process::Command;

/// The peer codes `run.sh timed` knows, with their names for a table.
pub const PEERS: [(&str, &str); 2] = [
    ("lmp", "LAMMPS gran/hertz/history"),
    ("liggghts", "LIGGGHTS hertz/history"),
];

/// The kit's scene of a shipped bed file (`bed_small.data.gz` → `small`).
pub fn scene_of(bed: &Path) -> anyhow::Result<&'static str> {
    let name = bed.file_name().and_then(|n| n.to_str()).unwrap_or("");
    match name {
        n if n.starts_with("bed_small") => Ok("small"),
        n if n.starts_with("bed_large") => Ok("large"),
        _ => bail!(
            "{}: --peers needs one of the kit's beds (bed_small or bed_large)",
            bed.display()
        ),
    }
}

/// Runs each peer for `steps` steps on one rank on the kit's `scene` bed and
/// returns `(code, particle-steps per second)` from its "Loop time".
pub fn peer_rates(
    kit: &Path,
    scene: &str,
    spheres: usize,
    steps: usize,
) -> anyhow::Result<Vec<(&'static str, f64)>> {
    let work = tempfile::tempdir().context("scratch folder for the peer runs")?;
    // The runs start in the scratch folder, so a relative kit path would not hold there.
    let kit = std::fs::canonicalize(kit)
        .with_context(|| format!("the peer kit folder {}", kit.display()))?;
    let run_sh = kit.join("run.sh");
    let run = |args: &[&str]| -> anyhow::Result<()> {
        let status = Command::new(&run_sh)
            .args(args)
            .env("WORK", work.path())
            .current_dir(work.path())
            .status()
            .with_context(|| format!("running {}", run_sh.display()))?;
        if !status.success() {
            bail!("{} {} failed ({status})", run_sh.display(), args.join(" "));
        }
        Ok(())
    };
    run(&["usebed", scene])?;
    let mut rates = Vec::new();
    for (code, label) in PEERS {
        let steps_text = steps.to_string();
        run(&["timed", scene, "1", "1", &steps_text, code])?;
        let log = work.path().join(format!("timed_{code}_{scene}_np1_r1.log"));
        let text =
            std::fs::read_to_string(&log).with_context(|| format!("reading {}", log.display()))?;
        let seconds =
            loop_time(&text).with_context(|| format!("no \"Loop time\" in {}", log.display()))?;
        rates.push((label, spheres as f64 * steps as f64 / seconds));
    }
    Ok(rates)
}

/// Seconds of the "Loop time of X on N procs" line.
fn loop_time(log: &str) -> Option<f64> {
    log.lines()
        .find_map(|l| l.strip_prefix("Loop time of "))
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|s| s.parse().ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loop_time_and_scene_are_read() {
        let log = "Step Time\nLoop time of 8.7312 on 1 procs for 2000 steps with 20412 atoms\n";
        assert_eq!(loop_time(log), Some(8.7312));
        assert_eq!(loop_time("nothing"), None);
        assert_eq!(
            scene_of(Path::new("x/bed_large.data.gz")).ok(),
            Some("large")
        );
        assert!(scene_of(Path::new("x/mine.data")).is_err());
    }

    #[test]
    #[ignore = "needs LAMMPS and LIGGGHTS (apt: lammps liggghts openmpi-bin) and the peer kit in ../shared: scripts/test runs it where they are"]
    fn the_peers_run_from_a_kit_given_by_a_relative_path() {
        // Tests run in the crate's folder; the runs themselves in a scratch one.
        let kit = Path::new("../../shared/bench/dem-peers");
        let rates = peer_rates(kit, "small", 20_412, 20).expect("the peers run");
        let codes: Vec<&str> = rates.iter().map(|(code, _)| *code).collect();
        assert_eq!(
            codes,
            PEERS.iter().map(|(_, label)| *label).collect::<Vec<_>>()
        );
        assert!(
            rates
                .iter()
                .all(|(_, rate)| rate.is_finite() && *rate > 0.0),
            "{rates:?}"
        );
        let missing = peer_rates(Path::new("no/such/kit"), "small", 1, 1).expect_err("no kit");
        assert!(
            format!("{missing:#}").contains("no/such/kit"),
            "{missing:#}"
        );
    }
}
