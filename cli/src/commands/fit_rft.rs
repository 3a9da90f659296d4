//! `granhop fit-rft`: the RFT Fourier series fitted to α tables
//! ([`granhop_lab::fit_rft`]).

use granhop_lab::rft_fit::Mirror;
use std::path::PathBuf;
use std::process::ExitCode;

/// `granhop fit-rft`'s arguments.
#[derive(clap::Args, Debug)]
pub struct FitRftArgs {
    /// α tables in the layout of data/foot_robot/data1.csv; repeats are averaged.
    #[arg(required = true)]
    tables: Vec<PathBuf>,
    /// Fourier orders to fit, 1 to 3 (e.g. `--order 2` or `--order 1,2,3`).
    #[arg(long = "order", value_delimiter = ',', default_values_t = [1, 2, 3],
          value_parser = clap::value_parser!(u32).range(1..=3))]
    orders: Vec<u32>,
    /// How the measured half |γ| ≤ π/2 is mirrored onto the rest of −π … π.
    #[arg(long, value_enum, default_value_t = MirrorArg::Thesis)]
    mirror: MirrorArg,
    /// Output folder (default: runs/fit-rft-<first table's name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Compare with this coefficient file (e.g. configs/thesis_rft_order2.toml).
    #[arg(long)]
    compare: Option<PathBuf>,
}

/// `--mirror`: see [`Mirror`].
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum MirrorArg {
    /// α(β, ±π − γ) = α(β, γ), as the thesis author's fitting script.
    Thesis,
    /// α(−β, ±π − γ) = α(β, γ): the mirror image of plate and motion.
    Scene,
}

impl FitRftArgs {
    /// Runs `granhop fit-rft`.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        let out_dir = self
            .out
            .unwrap_or_else(|| granhop_lab::fit_rft::default_out_dir(&self.tables[0]));
        let request = granhop_lab::fit_rft::FitRequest {
            out_dir,
            tables: self.tables,
            orders: self.orders,
            mirror: match self.mirror {
                MirrorArg::Thesis => Mirror::Thesis,
                MirrorArg::Scene => Mirror::Scene,
            },
            compare: self.compare,
        };
        granhop_lab::fit_rft::fit_rft(&request).map(|()| ExitCode::SUCCESS)
    }
}
