//! `granhop bench`: the benchmarks ([`granhop_bench`]), figures for
//! docs/PERFORMANCE.md.

use granhop_config::{BedSection, ContactLaw, StepSection};
use std::path::{Path, PathBuf};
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
        /// Instead of a kit bed, the settled bed of this run or intrusion
        /// config with its law, step and skin, e.g.
        /// configs/hop_dem_chapter3.toml (loaded from the bed cache, settled
        /// there first if missing).
        #[arg(long, conflicts_with = "peers")]
        config: Option<PathBuf>,
        /// The bed cache for --config (default: $GRANHOP_BED_CACHE, else
        /// ~/.cache/granhop/beds).
        #[arg(long, conflicts_with = "bed")]
        bed_cache: Option<PathBuf>,
        /// Override a value of the --config, e.g. `--set bed.spheres=2000`.
        #[arg(long = "set", value_name = "KEY=VALUE", conflicts_with = "bed")]
        overrides: Vec<String>,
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
                overrides,
                steps,
                peers,
            } => {
                let cache = bed_cache.unwrap_or_else(granhop_sim::bed_scene::default_bed_cache);
                let run = match (&bed, &config) {
                    (Some(path), _) => granhop_bench::dem::kit(path, steps, peers.as_deref()),
                    (None, Some(path)) => {
                        let scene = DemScene::load(path, &overrides)?;
                        let mut load = || {
                            let prepared = granhop_lab::beds::settled_bed(
                                &scene.bed,
                                &scene.contact,
                                &scene.step,
                                scene.speed_mps,
                                &cache,
                            )?;
                            Ok(prepared.world)
                        };
                        granhop_bench::dem::loaded(&path.display().to_string(), &mut load, steps)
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

/// What `bench dem --config` needs of a config: its bed, law and step, and
/// the fastest its bodies hit the grains (the time step is checked against
/// it as the config's command checks it).
struct DemScene {
    bed: BedSection,
    contact: ContactLaw,
    step: StepSection,
    speed_mps: f64,
}

impl DemScene {
    /// The scene of a run config (the hop's impact speed), or of an
    /// intrusion config (one with an `[intrusion]` table; the plate's
    /// speed), loaded with `overrides` and checked as its command does.
    fn load(path: &Path, overrides: &[String]) -> anyhow::Result<Self> {
        if has_intrusion_table(path) {
            let cfg = granhop_lab::intrude_config::load_intrude(path, overrides)?;
            Ok(Self {
                speed_mps: cfg.intrusion.speed_mps,
                bed: cfg.bed,
                contact: cfg.contact,
                step: cfg.step,
            })
        } else {
            let cfg = granhop_config::load(path, overrides)?;
            Ok(Self {
                speed_mps: cfg.hop.impact_velocity_mps.abs(),
                bed: cfg.bed,
                contact: cfg.contact,
                step: cfg.step,
            })
        }
    }
}

/// Whether the TOML file at `path` has an `[intrusion]` table. A file that
/// cannot be read or parsed has none: the run config's loader then says
/// what is wrong with it.
fn has_intrusion_table(path: &Path) -> bool {
    use std::io::Read;
    /// Far beyond any config; a larger file is the loader's to refuse.
    const LIMIT: u64 = 1 << 20;
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(LIMIT).read_to_string(&mut text))
        .is_ok()
        && text
            .parse::<toml::Table>()
            .is_ok_and(|table| table.contains_key("intrusion"))
}
