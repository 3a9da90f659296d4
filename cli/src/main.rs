//! `granhop`: run a hopping experiment as separate processes, plan, benchmark.

use clap::{Parser, Subcommand};
use granhop::args::EXIT_CONFIG;
use granhop::live_args::LiveArgs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "granhop",
    version,
    about = "A hopping monopod on simulated granular ground"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a config: sim, planner, controller and recorder as separate processes.
    Run {
        /// Run configuration (TOML).
        config: PathBuf,
        #[command(flatten)]
        place: DemPlace,
        /// Override a config value, e.g. `--set hop.impact_velocity_mps=-1`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// The live view.
        #[command(flatten)]
        live: LiveArgs,
    },
    /// Solve one stance plan and print it.
    Plan {
        /// Impact velocity V0 in m/s (≤ 0).
        #[arg(long, allow_hyphen_values = true)]
        v0: f64,
        /// Run configuration (default: the thesis's values).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Override a config value.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Include the stance trajectory samples in the JSON.
        #[arg(long)]
        samples: bool,
        /// Also draw the plan (heights, velocities, motor force; thesis Fig. 4.4)
        /// to this PNG, with an SVG of the same stem next to it.
        #[arg(long, value_name = "PATH.png")]
        plot: Option<PathBuf>,
    },
    /// Fit the planner's ground to the run's DEM bed: the robot's foot driven
    /// in at each calibration speed and pulled out once (cached; `run` does it
    /// on demand for `ground.model = "calibrated"`).
    Calibrate {
        /// Run configuration (TOML) with a DEM bed, e.g. configs/demo.toml.
        config: PathBuf,
        #[command(flatten)]
        place: DemPlace,
        /// Override a config value, e.g. `--set calibration.bed_seed=2`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// Drive a plate into a settled DEM bed (thesis Chapter 2) and fit α_x, α_z.
    Intrude {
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
        #[command(flatten)]
        place: DemPlace,
        /// Override a config value, e.g. `--set bed.seed=2`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// Run the (β, γ) × seed grid of intrusions (thesis Chapter 3) and write α
    /// tables; a rerun into the same --out skips the finished trials.
    Sweep {
        /// Sweep configuration (TOML), e.g. configs/sweep_chapter3.toml.
        config: PathBuf,
        #[command(flatten)]
        place: DemPlace,
        /// Override a sweep value, e.g. `--set workers=2` or `--set seeds=[1]`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// Run the hop grid of thesis Chapter 4 (single hops over V0 × foot size ×
    /// seed × controller, multi-hop runs over V0 × seed × controller) as
    /// parallel `granhop run` processes; a rerun into the same --out skips the
    /// finished trials.
    Experiment {
        /// Experiment configuration (TOML), e.g. configs/experiment_chapter4.toml.
        config: PathBuf,
        #[command(flatten)]
        place: DemPlace,
        /// Override an experiment value, e.g. `--set workers=2` or `--set seeds=[1]`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// Fit the RFT Fourier series (thesis Eq. 3.1–3.2) to α tables of DEM sweeps.
    FitRft {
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
    },
    /// Predict a finished intrusion's force with an RFT model and compare it with the DEM's.
    RftCompare {
        /// The output folder of a `granhop intrude` run (its summary.json and forces.csv).
        run: PathBuf,
        /// RFT coefficient file, e.g. configs/thesis_rft_order2.toml or a fit-rft output.
        #[arg(long)]
        rft: PathBuf,
    },
    /// Compare a DEM run's first stance with the RFT spring under the same motor
    /// forces, and the planner's k_g with the stiffness the grains show.
    StanceCompare {
        /// The output folder of a `granhop run` on DEM ground (its run.mcap).
        run: PathBuf,
    },
    /// Forward topics between this machine's iceoryx2 bus and Zenoh, so
    /// processes of a run can be on other machines (docs/REMOTE.md).
    Bridge(granhop::bridge_cmd::BridgeArgs),
    /// The hop table, hops.csv, summary.json and com.png of a recording (as
    /// `granhop run` writes them), e.g. of a run started process by process.
    Report {
        /// The recording.
        mcap: PathBuf,
        /// Output folder (default: the recording's folder).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Publish a recording on the bus again with its timing (to drive a
    /// controller, a bridge or a viewer), or, with --reexecute, feed its states
    /// to the controller law and compare the commands bit for bit.
    Replay(granhop::replay_cmd::ReplayArgs),
    /// Draw a recorded run's particle frames: a side section of the bed with
    /// the foot and body (`--at T --out frame.png`), or a video of every frame
    /// (`--video hop.mp4`, via ffmpeg).
    Render(granhop::render::RenderArgs),
    /// Benchmarks (figures for docs/PERFORMANCE.md).
    Bench {
        #[command(subcommand)]
        which: BenchCmd,
    },
    /// One process of a run, on its own (what `granhop run` starts).
    #[command(flatten)]
    Process(granhop::processes::Process),
}

/// Where a command writes and where it keeps settled DEM beds.
#[derive(clap::Args)]
struct DemPlace {
    /// Output folder (default: runs/<config name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Settled-bed cache (default: $GRANHOP_BED_CACHE or ~/.cache/granhop/beds).
    #[arg(long)]
    bed_cache: Option<PathBuf>,
}

impl DemPlace {
    /// The output folder and the bed cache, defaults filled in.
    fn resolve(self, config: &Path, fallback: &str) -> (PathBuf, PathBuf) {
        (
            out_dir(config, self.out, fallback),
            self.bed_cache
                .unwrap_or_else(granhop_sim::bed_scene::default_bed_cache),
        )
    }
}

/// `--mirror`: see `granhop_model::rft_fit::Mirror`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum MirrorArg {
    /// α(β, ±π − γ) = α(β, γ), as the thesis author's fitting script.
    Thesis,
    /// α(−β, ±π − γ) = α(β, γ): the mirror image of plate and motion.
    Scene,
}

#[derive(Subcommand)]
enum BenchCmd {
    /// Planner solve time.
    Planner {
        /// Impact velocity, m/s.
        #[arg(long, default_value_t = -0.2, allow_hyphen_values = true)]
        v0: f64,
        /// Solves.
        #[arg(long, default_value_t = 50)]
        runs: usize,
    },
    /// DEM throughput on a bench-kit bed (LAMMPS data file, plain or .gz).
    Dem {
        /// The bed, e.g. the kit's `beds/bed_small.data.gz`.
        bed: PathBuf,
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
        #[command(flatten)]
        transport: granhop::transport_args::TransportArgs,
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

fn main() -> ExitCode {
    // Output piped into `head` and closed early ends the process quietly, as
    // for any Unix tool, rather than panicking in `println!`.
    // SAFETY: called first, before any thread exists; SIG_DFL is always valid.
    #[allow(unsafe_code)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let command = match cli.command {
        Cmd::Process(process) => {
            granhop::launcher_watch::make_stderr_harmless();
            return process.run();
        }
        other => other,
    };
    granhop::args::init_logging("granhop");
    let result = match command {
        Cmd::Run {
            config,
            place,
            overrides,
            live,
        } => {
            let (out_dir, bed_cache) = place.resolve(&config, "run");
            granhop::run_cmd::run(&config, out_dir, bed_cache, overrides, live.address())
        }
        Cmd::Plan {
            v0,
            config,
            overrides,
            json,
            samples,
            plot,
        } => {
            match granhop::plan_cmd::print_plan(
                config.as_deref(),
                &overrides,
                v0,
                json,
                samples,
                plot.as_deref(),
            ) {
                Ok(true) => Ok(ExitCode::SUCCESS),
                Ok(false) => Ok(ExitCode::FAILURE),
                Err(e) => Err(e),
            }
        }
        Cmd::Calibrate {
            config,
            place,
            overrides,
        } => {
            let out = place.out.clone();
            let (_, bed_cache) = place.resolve(&config, "calibrate");
            let request = granhop::calibrate_cmd::CalibrateRequest {
                config,
                overrides,
                out_dir: out,
                bed_cache,
            };
            granhop::calibrate_cmd::calibrate(&request).map(|()| ExitCode::SUCCESS)
        }
        Cmd::Intrude {
            config,
            beta,
            gamma,
            speed,
            place,
            mut overrides,
        } => {
            let flags = [
                ("intrusion.beta_deg", beta),
                ("intrusion.gamma_deg", gamma),
                ("intrusion.speed_mps", speed),
            ];
            overrides.extend(
                flags
                    .iter()
                    .filter_map(|(key, v)| v.map(|v| format!("{key}={v:?}"))),
            );
            let (out_dir, bed_cache) = place.resolve(&config, "intrude");
            let request = granhop::intrude_cmd::IntrudeRequest {
                out_dir,
                bed_cache,
                config,
                overrides,
            };
            granhop::intrude_cmd::intrude(&request).map(|()| ExitCode::SUCCESS)
        }
        Cmd::Sweep {
            config,
            place,
            overrides,
        } => {
            let (out_dir, bed_cache) = place.resolve(&config, "sweep");
            let request = granhop::sweep_cmd::SweepRequest {
                out_dir,
                bed_cache,
                config,
                overrides,
            };
            granhop::sweep_cmd::sweep(&request).map(|ok| {
                if ok {
                    ExitCode::SUCCESS
                } else {
                    ExitCode::FAILURE
                }
            })
        }
        Cmd::Experiment {
            config,
            place,
            overrides,
        } => {
            let (out_dir, bed_cache) = place.resolve(&config, "experiment");
            let request = granhop::experiment_cmd::ExperimentRequest {
                out_dir,
                bed_cache,
                config,
                overrides,
            };
            granhop::experiment_cmd::experiment(&request).map(|ok| {
                if ok {
                    ExitCode::SUCCESS
                } else {
                    ExitCode::FAILURE
                }
            })
        }
        Cmd::FitRft {
            tables,
            orders,
            mirror,
            out,
            compare,
        } => {
            let request = granhop::fit_rft_cmd::FitRequest {
                out_dir: out.unwrap_or_else(|| granhop::fit_rft_cmd::default_out_dir(&tables[0])),
                tables,
                orders,
                mirror: match mirror {
                    MirrorArg::Thesis => granhop_model::rft_fit::Mirror::Thesis,
                    MirrorArg::Scene => granhop_model::rft_fit::Mirror::Scene,
                },
                compare,
            };
            granhop::fit_rft_cmd::fit_rft(&request).map(|()| ExitCode::SUCCESS)
        }
        Cmd::RftCompare { run, rft } => {
            granhop::rft_compare_cmd::rft_compare(&run, &rft).map(|()| ExitCode::SUCCESS)
        }
        Cmd::StanceCompare { run } => {
            granhop::stance_compare_cmd::stance_compare(&run).map(|()| ExitCode::SUCCESS)
        }
        Cmd::Bridge(args) => args.run().map(|()| ExitCode::SUCCESS),
        Cmd::Report { mcap, out } => {
            let out = out.unwrap_or_else(|| {
                mcap.parent()
                    .map_or_else(|| PathBuf::from("."), Path::to_owned)
            });
            granhop::report_cmd::report_run(&mcap, &out).map(|finished| {
                if finished {
                    ExitCode::SUCCESS
                } else {
                    ExitCode::FAILURE
                }
            })
        }
        Cmd::Replay(args) => args.run(),
        Cmd::Render(args) => granhop::render::render(&args).map(|()| ExitCode::SUCCESS),
        Cmd::Process(_) => unreachable!("handled above"),
        Cmd::Bench { which } => match which {
            BenchCmd::Planner { v0, runs } => {
                granhop::bench::planner(v0, runs).map(|()| ExitCode::SUCCESS)
            }
            BenchCmd::Dem { bed, steps, peers } => {
                granhop::bench::dem(&bed, steps, peers.as_deref()).map(|()| ExitCode::SUCCESS)
            }
            BenchCmd::RoundTrip {
                ticks,
                echo_prefix,
                listen,
            } => {
                let remote =
                    echo_prefix
                        .zip(listen)
                        .map(|(prefix, endpoint)| granhop::bench::RemoteEcho {
                            prefix: prefix.split_whitespace().map(String::from).collect(),
                            endpoint,
                        });
                granhop::bench::round_trip(ticks, remote.as_ref()).map(|()| ExitCode::SUCCESS)
            }
            BenchCmd::Echo { run_id, transport } => (|| {
                let bus = transport.open(&run_id)?;
                let answered = granhop::bench::echo(&bus, || {})?;
                eprintln!("echo: answered {answered} states");
                Ok(ExitCode::SUCCESS)
            })(),
            BenchCmd::Frames { repeats } => {
                granhop::bench_frames::frames(repeats).map(|()| ExitCode::SUCCESS)
            }
            BenchCmd::FramesDem { config, ticks } => {
                granhop::bench_frames_dem::frames_dem(&config, ticks).map(|()| ExitCode::SUCCESS)
            }
            BenchCmd::Replay { mcap } => {
                granhop::bench_replay::replay_timing(&mcap).map(|()| ExitCode::SUCCESS)
            }
        },
    };
    result.unwrap_or_else(|e| {
        eprintln!("error: {e:#}");
        let config_error = e.downcast_ref::<granhop_config::ConfigError>().is_some();
        ExitCode::from(if config_error { EXIT_CONFIG } else { 1 })
    })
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

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;

    #[test]
    fn every_subcommand_has_consistent_arguments() {
        Cli::command().debug_assert();
    }
}
