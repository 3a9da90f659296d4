//! `granhop bench dem`: DEM throughput, particle-steps per second on one
//! thread (the baseline) and on all threads, with each stage's share, on a
//! bench-kit bed (against the peer codes on the same bed, [`crate::peers`])
//! or on the settled bed of a granhop config (the hop's or an intrusion's,
//! with its own law, step and skin).

use granhop_config::{BedSection, ContactLaw as ConfigLaw, StepSection};
use granhop_dem::{read_data, ContactLaw, DemWorld, PairCensus, StageTimes, Wall};
use nalgebra::Vector3;
use std::path::Path;
use std::time::Instant;

/// Steps each world takes before the timed ones.
const WARM_UP_STEPS: usize = 10;

/// The bed a DEM benchmark steps.
#[derive(Clone, Copy, Debug)]
pub enum BenchBed<'a> {
    /// A bench-kit bed (the kit's `beds/*.data.gz`, a LAMMPS data file) with
    /// the kit's material parameters (`params.lmp`), its box's floor and side
    /// walls, a step of 5e-5 s.
    Kit(&'a Path),
    /// The settled bed of a granhop config's sections (loaded from the bed
    /// cache, settled there first if missing), with the config's law, walls,
    /// step and skin, and no intruder.
    Config(ConfigBed<'a>),
}

/// The bed sections of a granhop config (a run's or an intrusion's).
#[derive(Clone, Copy, Debug)]
pub struct ConfigBed<'a> {
    /// The config file, for the report.
    pub path: &'a Path,
    /// Its `[bed]`.
    pub bed: &'a BedSection,
    /// Its `[contact]`.
    pub contact: &'a ConfigLaw,
    /// Its `[step]`.
    pub step: &'a StepSection,
    /// The bed cache.
    pub cache: &'a Path,
}

/// DEM throughput on `bed` over `steps` steps: particle-steps per second on
/// one thread and on all threads, the one-thread figure the baseline; with
/// `peers` (the kit's folder, only for a kit bed), LAMMPS and LIGGGHTS on the
/// same bed too, each against granhop's one-thread figure.
pub fn throughput(bed: BenchBed, steps: usize, peers: Option<&Path>) -> anyhow::Result<()> {
    let (label, world) = match bed {
        BenchBed::Kit(path) => (path.display().to_string(), kit_world(path)?),
        BenchBed::Config(scene) => (scene.path.display().to_string(), config_world(scene)?),
    };
    let n = world.particles().len();
    let dt = world.dt;
    // The bed is moved into the last run's world rather than copied (peak memory).
    let mut bed_world = Some(world);
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
    let mut rates = Vec::new();
    let mut census = PairCensus::default();
    let runs = [1, threads];
    for (k, t) in runs.into_iter().enumerate() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(t).build()?;
        let mut world = if k + 1 == runs.len() {
            bed_world.take()
        } else {
            bed_world.clone()
        }
        .ok_or_else(|| anyhow::anyhow!("no bed left for the run on {t} threads"))?;
        let mut times = StageTimes::default();
        // Untimed, as LAMMPS's setup before its "Loop time": the first
        // steps size the scratch and fault in the pages.
        pool.install(|| (0..WARM_UP_STEPS).for_each(|_| world.step()));
        let started = Instant::now();
        pool.install(|| {
            for _ in 0..steps {
                world.step_timed(&mut times);
            }
        });
        let seconds = started.elapsed().as_secs_f64();
        rates.push((t, n as f64 * steps as f64 / seconds, times));
        census = world.pair_census();
    }
    println!(
        "DEM, {label} ({n} spheres), {steps} steps of {dt:e} s after {WARM_UP_STEPS} untimed; {} listed pairs, {} touching at the end, {} slabs; pair law in {}:",
        census.listed,
        census.touching,
        census.slabs,
        granhop_dem::simd_width()
    );
    for (t, rate, times) in &rates {
        println!(
            "  {t} thread(s): {:.3e} particle-steps/s ({:.2}× one thread)",
            rate,
            rate / rates[0].1
        );
        print_stages(times, n);
    }
    if let Some(kit) = peers {
        let BenchBed::Kit(path) = bed else {
            anyhow::bail!("--peers times the peer codes on a kit bed only, not on a config's bed");
        };
        let scene = crate::peers::scene_of(path)?;
        for (code, rate) in crate::peers::peer_rates(kit, scene, n, steps)? {
            println!(
                "  {code}, 1 rank: {rate:.3e} particle-steps/s (granhop 1 thread is {:.2}× this)",
                rates[0].1 / rate
            );
        }
    }
    Ok(())
}

/// A kit bed in its box (floor and four side walls) under the kit's law.
fn kit_world(path: &Path) -> anyhow::Result<DemWorld> {
    let data = read_data(path)?;
    let (lo, hi) = (data.lower, data.upper);
    let walls = [
        (lo, Vector3::z()),
        (lo, Vector3::x()),
        (hi, -Vector3::x()),
        (lo, Vector3::y()),
        (hi, -Vector3::y()),
    ]
    .map(|(point, normal)| Wall { point, normal });
    let diameter = 2.0 * data.particles.radius.first().copied().unwrap_or(3e-3);
    Ok(DemWorld::new(
        data.particles,
        walls.to_vec(),
        ContactLaw::BENCH_KIT,
        Vector3::new(0.0, 0.0, -9.81),
        5e-5,
        0.2 * diameter,
    ))
}

/// The settled bed of a config's sections, as its runs load it.
fn config_world(scene: ConfigBed) -> anyhow::Result<DemWorld> {
    eprintln!(
        "loading the bed of {} (settled first if not cached: minutes)",
        scene.path.display()
    );
    let prepared = granhop_sim::bed_scene::prepare_bed(
        scene.bed,
        scene.contact,
        scene.step,
        0.0,
        scene.cache,
        &mut |_| {},
    )?;
    eprintln!("bed: {}", prepared.snapshot.display());
    Ok(prepared.world)
}

/// Each stage's share of the timed steps and its time per sphere-step, the
/// whole step the baseline.
fn print_stages(times: &StageTimes, spheres: usize) {
    let total = times.total().as_secs_f64();
    let per = (times.steps as f64 * spheres as f64).max(1.0);
    let stages = [
        ("neighbours", times.neighbours),
        ("pairs", times.pairs),
        ("spheres", times.spheres),
        ("intruders", times.intruders),
    ];
    let line: Vec<String> = stages
        .iter()
        .map(|(name, d)| {
            let s = d.as_secs_f64();
            format!(
                "{name} {:.1} ns ({:.1} %)",
                s * 1e9 / per,
                100.0 * s / total.max(f64::MIN_POSITIVE)
            )
        })
        .collect();
    println!(
        "    per sphere-step: {} ({} rebuilds)",
        line.join(", "),
        times.rebuilds
    );
}
