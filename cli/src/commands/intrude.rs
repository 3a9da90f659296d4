//! `granhop intrude`: one DEM plate intrusion ([`granhop_lab::intrude`]).

use super::place::DemPlace;
use std::path::PathBuf;
use std::process::ExitCode;

/// `granhop intrude`'s arguments.
#[derive(clap::Args, Debug)]
pub struct IntrudeArgs {
    /// Intrusion configuration (TOML), e.g. configs/intrude_chapter2.toml.
    config: PathBuf,
    /// Attack angle β, degrees (overrides intrusion.beta_deg).
    #[arg(long, allow_hyphen_values = true)]
    beta: Option<f64>,
    /// Intrusion angle γ, degrees (overrides intrusion.gamma_deg).
    #[arg(long, allow_hyphen_values = true)]
    gamma: Option<f64>,
    /// Plate speed, m/s (overrides intrusion.speed_mps).
    #[arg(long)]
    speed: Option<f64>,
    /// Bed realisations: the same intrusion into N beds (`bed.seed`,
    /// `bed.seed` + 1, …), in parallel where the cores allow, with α reported
    /// as mean ± sd (`seeds.csv`, `summary.json`; each bed in `seed<S>/`).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=64))]
    seeds: u32,
    #[command(flatten)]
    place: DemPlace,
    /// Override a config value, e.g. `--set bed.seed=2`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl IntrudeArgs {
    /// Runs `granhop intrude`.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        let flags = [
            ("intrusion.beta_deg", self.beta),
            ("intrusion.gamma_deg", self.gamma),
            ("intrusion.speed_mps", self.speed),
        ];
        let mut overrides = self.overrides;
        overrides.extend(
            flags
                .iter()
                .filter_map(|(key, v)| v.map(|v| format!("{key}={v:?}"))),
        );
        let request = self.place.request(self.config, overrides, "intrude");
        if self.seeds == 1 {
            granhop_lab::intrude::intrude(&request).map(|()| ExitCode::SUCCESS)
        } else {
            granhop_lab::intrude_seeds::intrude_seeds(&request, self.seeds).map(super::exit_code)
        }
    }
}
