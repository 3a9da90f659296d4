//! Where a command writes and where it keeps settled DEM beds.

use granhop_lab::LabRequest;
use std::path::{Path, PathBuf};

/// `--out` and `--bed-cache`.
#[derive(clap::Args, Debug)]
pub struct DemPlace {
    /// Output folder (default: runs/<config name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Settled-bed cache (default: $GRANHOP_BED_CACHE or ~/.cache/granhop/beds).
    #[arg(long)]
    pub bed_cache: Option<PathBuf>,
}

impl DemPlace {
    /// A lab request for `config` with `overrides`, defaults filled in.
    pub fn request(self, config: PathBuf, overrides: Vec<String>, fallback: &str) -> LabRequest {
        let (out_dir, bed_cache) = self.resolve(&config, fallback);
        LabRequest {
            config,
            overrides,
            out_dir,
            bed_cache,
        }
    }

    /// The output folder and the bed cache, defaults filled in.
    pub fn resolve(self, config: &Path, fallback: &str) -> (PathBuf, PathBuf) {
        (
            out_dir(config, self.out, fallback),
            self.bed_cache
                .unwrap_or_else(granhop_sim::bed_scene::default_bed_cache),
        )
    }
}

/// `out`, else `runs/<config's name>` (`fallback` for a name that is not UTF-8).
fn out_dir(config: &Path, out: Option<PathBuf>, fallback: &str) -> PathBuf {
    out.unwrap_or_else(|| {
        let stem = config
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or(fallback);
        PathBuf::from("runs").join(stem)
    })
}
