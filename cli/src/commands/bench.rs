//! `granhop bench`: the benchmarks ([`granhop_bench`]), figures for
//! docs/PERFORMANCE.md.

use granhop_bench::dem::{BenchBed, ConfigBed};
use granhop_config::{BedSection, ContactLaw, StepSection};
use std::path::Path;
use std::path::PathBuf;
use std::process::ExitCode;

/// Which benchmark.
#[derive(clap::Subcommand, Debug)]
pub enum BenchCmd {
    /// Planner solve time.
    Planner {
        /// Impact velocity, m/s.
        #[arg(long, default_value_t = -0.2, allow_hyphen_values = true)]
        v0: f64,
        /// Solves.
        #[arg(long, default_value_t = 50)]
        runs: usize,
    },
    /// DEM throughput on a bench-kit bed (LAMMPS data file, plain or .gz),
    /// or on the settled bed of a granhop config (--config).
    Dem {
        /// The bed, e.g. the kit's `beds/bed_small.data.gz`.
        #[arg(required_unless_present = "config", conflicts_with = "config")]
        bed: Option<PathBuf>,
        /// Instead of a kit bed, the settled bed of this config with its law,
        /// step and skin, e.g. configs/hop_dem_chapter3.toml (loaded from the
        /// bed cache, settled there first if missing).
        #[arg(long, conflicts_with = "peers")]
        config: Option<PathBuf>,
        /// The bed cache for --config (default: $GRANHOP_BED_CACHE, else
        /// ~/.cache/granhop/beds).
        #[arg(long, requires = "config")]
        bed_cache: Option<PathBuf>,
        /// Steps to time.
        #[arg(long, default_value_t = 200)]
        steps: usize,
        /// Also time LAMMPS and LIGGGHTS on the same bed through the kit's run.sh
        /// (the kit's folder, holding `run.sh` and `params.lmp`).
        #[arg(long, value_name = "KIT")]
        peers: Option<PathBuf>,
    },
    /// Lockstep state → command round trip over iceoryx2 and Zenoh (TCP
    /// loopback; with --echo-prefix, across network namespaces too).
    RoundTrip {
        /// Round trips.
        #[arg(long, default_value_t = 20000)]
        ticks: usize,
        /// Run the far end behind this command prefix, e.g. "ip netns exec
        /// granhop-b" (this process must then run where --listen is).
        #[arg(long, requires = "listen", value_name = "COMMAND")]
        echo_prefix: Option<String>,
        /// The Zenoh endpoint to listen on for the far end, e.g. tcp/10.77.0.1:17501.
        #[arg(long, requires = "echo_prefix", value_name = "ENDPOINT")]
        listen: Option<String>,
    },
    /// The far end of a round-trip benchmark: answers each state with a command.
    #[command(hide = true)]
    Echo {
        /// Run id.
        #[arg(long)]
        run_id: String,
        /// The bus to answer on.
        #[command(flatten)]
        transport: crate::transport_args::TransportArgs,
    },
    /// Particle frames: publish → receive of one frame of 10k, 95.7k and 1M
    /// spheres over iceoryx2 and Zenoh loopback, beside a memcpy of its bytes.
    Frames {
        /// Frames per size and transport.
        #[arg(long, default_value_t = 200)]
        repeats: usize,
    },
    /// What particle frames at 100 Hz cost the DEM tick: blocks of ticks with
    /// and without a frame, interleaved, with a recorder-like subscriber.
    FramesDem {
        /// A DEM run config (its bed is loaded from the bed cache, settled first if needed).
        #[arg(long, default_value = "configs/demo.toml")]
        config: PathBuf,
        /// Ticks to time.
        #[arg(long, default_value_t = 400)]
        ticks: usize,
    },
    /// Replay timing: a recording replayed at 1× to a subscriber on iceoryx2,
    /// the inter-arrival times against the recorded ones.
    Replay {
        /// The recording (e.g. runs/five_hops_rft/run.mcap).
        mcap: PathBuf,
    },
}

impl BenchCmd {
    /// Runs the benchmark.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        match self {
            Self::Planner { v0, runs } => {
                granhop_bench::planner(v0, runs).map(|()| ExitCode::SUCCESS)
            }
            Self::Dem {
                bed,
                config,
                bed_cache,
                steps,
                peers,
            } => {
                let cache = bed_cache.unwrap_or_else(granhop_sim::bed_scene::default_bed_cache);
                let run = match (&bed, &config) {
                    (Some(path), _) => {
                        granhop_bench::dem::throughput(BenchBed::Kit(path), steps, peers.as_deref())
                    }
                    (None, Some(path)) => {
                        let (bed, contact, step) = bed_sections(path)?;
                        let scene = ConfigBed {
                            path,
                            bed: &bed,
                            contact: &contact,
                            step: &step,
                            cache: &cache,
                        };
                        granhop_bench::dem::throughput(BenchBed::Config(scene), steps, None)
                    }
                    (None, None) => anyhow::bail!("bench dem: name a kit bed or --config"),
                };
                run.map(|()| ExitCode::SUCCESS)
            }
            Self::RoundTrip {
                ticks,
                echo_prefix,
                listen,
            } => {
                let remote =
                    echo_prefix
                        .zip(listen)
                        .map(|(prefix, endpoint)| granhop_bench::RemoteEcho {
                            prefix: prefix.split_whitespace().map(String::from).collect(),
                            endpoint,
                        });
                granhop_bench::round_trip(ticks, remote.as_ref()).map(|()| ExitCode::SUCCESS)
            }
            Self::Echo { run_id, transport } => (|| {
                let bus = transport.open(&run_id)?;
                let answered = granhop_bench::echo(&bus, || {})?;
                eprintln!("echo: answered {answered} states");
                Ok(ExitCode::SUCCESS)
            })(),
            Self::Frames { repeats } => {
                granhop_bench::frames::frames(repeats).map(|()| ExitCode::SUCCESS)
            }
            Self::FramesDem { config, ticks } => {
                granhop_bench::frames_dem::frames_dem(&config, ticks).map(|()| ExitCode::SUCCESS)
            }
            Self::Replay { mcap } => {
                granhop_bench::replay::replay_timing(&mcap).map(|()| ExitCode::SUCCESS)
            }
        }
    }
}

/// The bed, law and step of a run config, or of an intrusion config (one
/// with an `[intrusion]` table), each loaded and checked as its command does.
fn bed_sections(path: &Path) -> anyhow::Result<(BedSection, ContactLaw, StepSection)> {
    let text =
        std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let is_intrusion = text
        .parse::<toml::Table>()
        .is_ok_and(|table| table.contains_key("intrusion"));
    if is_intrusion {
        let cfg = granhop_lab::intrude_config::load_intrude(path, &[])?;
        Ok((cfg.bed, cfg.contact, cfg.step))
    } else {
        let cfg = granhop_config::load(path, &[])?;
        Ok((cfg.bed, cfg.contact, cfg.step))
    }
}
