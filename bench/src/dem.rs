//! `granhop bench dem`: DEM throughput, particle-steps per second on one
//! thread (the baseline) and on all threads, with each stage's share, on a
//! bench-kit bed (against the peer codes on the same bed, [`crate::peers`])
//! or on the settled bed of a granhop config (the hop's or an intrusion's,
//! with its own law, step and skin).

use granhop_dem::{read_data, ContactLaw, DemWorld, PairCensus, StageTimes, Wall};
use nalgebra::Vector3;
use std::path::Path;
use std::time::Instant;

/// Steps each world takes before the timed ones.
const WARM_UP_STEPS: usize = 10;

/// DEM throughput on a bench-kit bed (the kit's `beds/*.data.gz`, a LAMMPS
/// data file) with the kit's material parameters (`params.lmp`), its box's
/// floor and side walls and a step of 5e-5 s, over `steps` steps; with
/// `peers` (the kit's folder), LAMMPS and LIGGGHTS on the same bed too, each
/// against granhop's one-thread figure.
pub fn kit(path: &Path, steps: usize, peers: Option<&Path>) -> anyhow::Result<()> {
    let peers = peers
        .map(|kit| crate::peers::scene_of(path).map(|scene| (kit, scene)))
        .transpose()?;
    // The spheres are moved into the last run's world rather than copied
    // (peak memory: one world at a time).
    let mut bed = Some(KitBed::read(path)?);
    let mut world_for_run = |last: bool| {
        let run_bed = if last { bed.take() } else { bed.clone() };
        run_bed
            .map(KitBed::world)
            .ok_or_else(|| anyhow::anyhow!("the kit bed was used up"))
    };
    let (n, rate) = throughput(&path.display().to_string(), &mut world_for_run, steps)?;
    if let Some((kit, scene)) = peers {
        for (code, peer) in crate::peers::peer_rates(kit, scene, n, steps)? {
            println!(
                "  {code}, 1 rank: {peer:.3e} particle-steps/s (granhop 1 thread is {:.2}× this)",
                rate / peer
            );
        }
    }
    Ok(())
}

/// DEM throughput on a bed made by `load` (a config's settled bed, with its
/// law, walls, step and skin; `label` names it), over `steps` steps. `load`
/// is called once for each run, so that only one world is held at a time.
pub fn loaded(
    label: &str,
    load: &mut dyn FnMut() -> anyhow::Result<DemWorld>,
    steps: usize,
) -> anyhow::Result<()> {
    throughput(label, &mut |_| load(), steps).map(|_| ())
}

/// Particle-steps per second on one thread and on all threads, each run on
/// the world `world_for_run` makes (told whether it is the last run), the
/// one-thread figure the baseline, printed with each stage's share; gives
/// back the spheres and the one-thread rate.
fn throughput(
    label: &str,
    world_for_run: &mut dyn FnMut(bool) -> anyhow::Result<DemWorld>,
    steps: usize,
) -> anyhow::Result<(usize, f64)> {
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
    let runs = [1, threads];
    let mut rates = Vec::new();
    let mut census = PairCensus::default();
    let (mut n, mut dt) = (0, 0.0);
    for (k, t) in runs.into_iter().enumerate() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(t).build()?;
        let mut world = world_for_run(k + 1 == runs.len())?;
        (n, dt) = (world.particles().len(), world.dt);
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
    Ok((n, rates[0].1))
}

/// A kit bed's spheres and box.
#[derive(Clone)]
struct KitBed {
    particles: granhop_dem::Particles,
    walls: [Wall; 5],
}

impl KitBed {
    /// The bed of the kit's data file at `path`, in its box (floor and four
    /// side walls).
    fn read(path: &Path) -> anyhow::Result<Self> {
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
        Ok(Self {
            particles: data.particles,
            walls,
        })
    }

    /// Its world under the kit's law, with a skin of a fifth of a diameter.
    fn world(self) -> DemWorld {
        let diameter = 2.0 * self.particles.radius.first().copied().unwrap_or(3e-3);
        DemWorld::new(
            self.particles,
            self.walls.to_vec(),
            ContactLaw::BENCH_KIT,
            Vector3::new(0.0, 0.0, -9.81),
            5e-5,
            0.2 * diameter,
        )
    }
}

/// Each stage's share of the timed steps and its time per sphere-step, the
/// whole step the baseline.
fn print_stages(times: &StageTimes, spheres: usize) {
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
            format!(
                "{name} {:.1} ns ({:.1} %)",
                d.as_secs_f64() * 1e9 / per,
                times.share_pct(*d)
            )
        })
        .collect();
    println!(
        "    per sphere-step: {} ({} rebuilds); threads busy {:.1} % of the pairs and spheres",
        line.join(", "),
        times.rebuilds,
        times.threads_busy_pct()
    );
}
