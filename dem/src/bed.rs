//! Beds: spheres filled layer by layer on a jittered lattice in a walled box,
//! with optional random initial velocities, then settled under gravity until
//! their kinetic energy per sphere is below a threshold. Seeded: the same
//! specification gives the same bed.

use super::checks::StepFault;
use super::law::ContactLaw;
use super::world::{DemWorld, Particles, Wall};
use nalgebra::Vector3;

/// The initial arrangement of a bed's spheres, layer by layer from the floor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Lattice {
    /// Simple cubic (the bench kit's beds).
    #[default]
    #[cfg_attr(feature = "serde", serde(rename = "cubic"))]
    Cubic,
    /// Triangular (hexagonal) layers stacked straight above each other, the
    /// layer pitch equal to the spacing: what the thesis's Chrono code makes
    /// (`HCPSampler(2.05 r).SampleBox` one layer at a time, 2.05 r apart).
    #[cfg_attr(feature = "serde", serde(rename = "hexagonal_layers"))]
    HexagonalLayers,
}

/// How to make a bed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BedSpec {
    /// Box interior (x, y, z), m; the floor is at z = 0.
    pub box_size: Vector3<f64>,
    /// Sphere radius, m.
    pub radius: f64,
    /// Sphere density, kg/m³.
    pub density: f64,
    /// Number of spheres.
    pub count: usize,
    /// The arrangement of the spheres before settling.
    pub lattice: Lattice,
    /// Lattice spacing (nearest neighbours) over the diameter (the bench kit: 1.2).
    pub spacing_factor: f64,
    /// Uniform jitter of each coordinate, as a fraction of the diameter (kit: 0.08).
    pub jitter_fraction: f64,
    /// Gap between the lowest layer and the floor, m.
    pub floor_gap: f64,
    /// Gap between the outermost spheres and the side walls, m.
    pub wall_gap: f64,
    /// Each velocity component's magnitude is drawn in this range with a random
    /// sign, m/s (thesis Chapter 3: 0.40–0.45; `[0, 0]` for a bed at rest).
    pub initial_speed_range: [f64; 2],
    /// Seed of the random jitter and velocities.
    pub seed: u64,
}

/// Why a bed could not be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BedError {
    /// The lattice does not fit the box.
    #[error("{count} spheres of radius {radius} m at spacing {spacing} m do not fit the box ({x} × {y} × {z} m)")]
    DoesNotFit {
        /// Spheres asked for.
        count: usize,
        /// Their radius, m.
        radius: f64,
        /// Lattice spacing, m.
        spacing: f64,
        /// Box x, m.
        x: f64,
        /// Box y, m.
        y: f64,
        /// Box z, m.
        z: f64,
    },
    /// Jitter so large that neighbours could overlap.
    #[error("jitter {jitter_fraction} of the diameter lets lattice neighbours overlap at spacing factor {spacing_factor}")]
    Overlapping {
        /// Jitter fraction.
        jitter_fraction: f64,
        /// Spacing factor.
        spacing_factor: f64,
    },
    /// Settling did not reach the threshold.
    #[error("the bed did not settle: kinetic energy {energy_per_sphere_j:e} J per sphere after {steps} steps (threshold {threshold_j:e} J)")]
    NotSettled {
        /// Energy per sphere at the end, J.
        energy_per_sphere_j: f64,
        /// Steps taken.
        steps: usize,
        /// Threshold, J.
        threshold_j: f64,
    },
    /// A sphere went wrong while settling.
    #[error("settling: {0}")]
    Fault(StepFault),
}

/// SplitMix64: a small, well-known seeded generator (Steele, Lea, Flood 2014).
#[derive(Clone, Copy, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

impl BedSpec {
    /// The walls of the box: floor and four sides (no lid).
    pub fn walls(&self) -> Vec<Wall> {
        let s = self.box_size;
        let wall = |point: Vector3<f64>, normal: Vector3<f64>| Wall { point, normal };
        vec![
            wall(Vector3::zeros(), Vector3::z()),
            wall(Vector3::zeros(), Vector3::x()),
            wall(Vector3::new(s.x, 0.0, 0.0), -Vector3::x()),
            wall(Vector3::zeros(), Vector3::y()),
            wall(Vector3::new(0.0, s.y, 0.0), -Vector3::y()),
        ]
    }

    /// The spheres on their jittered lattice, layer by layer from the floor.
    pub fn fill(&self) -> Result<Particles, BedError> {
        let d = 2.0 * self.radius;
        let spacing = self.spacing_factor * d;
        if 2.0 * self.jitter_fraction * d >= spacing - d {
            return Err(BedError::Overlapping {
                jitter_fraction: self.jitter_fraction,
                spacing_factor: self.spacing_factor,
            });
        }
        // In-row pitch, row pitch and the shift of every other row.
        let (pitch_x, pitch_y, row_shift) = match self.lattice {
            Lattice::Cubic => (spacing, spacing, 0.0),
            Lattice::HexagonalLayers => (spacing, spacing * 3f64.sqrt() / 2.0, spacing / 2.0),
        };
        let per_row =
            |length: f64, pitch: f64| ((length - d) / pitch).floor().max(0.0) as usize + 1;
        let (inner_x, inner_y) = (
            self.box_size.x - 2.0 * self.wall_gap,
            self.box_size.y - 2.0 * self.wall_gap,
        );
        let nx = per_row(inner_x - row_shift, pitch_x);
        let ny = per_row(inner_y, pitch_y);
        let layers = self.count.div_ceil((nx * ny).max(1));
        let bottom = self.radius + self.floor_gap;
        let top = bottom + (layers.saturating_sub(1)) as f64 * spacing + self.radius;
        if inner_x < d + row_shift || inner_y < d || top > self.box_size.z {
            let s = self.box_size;
            return Err(BedError::DoesNotFit {
                count: self.count,
                radius: self.radius,
                spacing,
                x: s.x,
                y: s.y,
                z: s.z,
            });
        }
        let mut rng = SplitMix64::new(self.seed);
        let jitter = self.jitter_fraction * d;
        let margin = self.radius + jitter;
        let mut particles = Particles::default();
        let [lo, hi] = self.initial_speed_range;
        for k in 0..self.count {
            let (i, j, layer) = (k % nx, (k / nx) % ny, k / (nx * ny));
            let mut axis = |base: f64, length: f64| {
                (base + (2.0 * rng.next_f64() - 1.0) * jitter)
                    .clamp(margin.min(length / 2.0), length - margin.min(length / 2.0))
            };
            let shift = if j % 2 == 1 { row_shift } else { 0.0 };
            let start = self.radius + self.wall_gap;
            let x = axis(start + shift + i as f64 * pitch_x, self.box_size.x);
            let y = axis(start + j as f64 * pitch_y, self.box_size.y);
            let z = bottom + jitter + layer as f64 * spacing;
            particles.push(Vector3::new(x, y, z), self.radius, self.density);
            let mut component = || {
                let size = lo + (hi - lo) * rng.next_f64();
                if rng.next_u64() & 1 == 0 {
                    size
                } else {
                    -size
                }
            };
            particles.velocity[k] = Vector3::new(component(), component(), component());
        }
        Ok(particles)
    }

    /// A world holding this bed, unsettled.
    pub fn world(
        &self,
        law: ContactLaw,
        gravity: Vector3<f64>,
        dt: f64,
    ) -> Result<DemWorld, BedError> {
        Ok(DemWorld::new(
            self.fill()?,
            self.walls(),
            law,
            gravity,
            dt,
            0.2 * 2.0 * self.radius,
        ))
    }
}

/// Steps `world` until its kinetic energy per sphere is below `threshold_j`
/// (checked every [`SETTLE_CHECK_STEPS`] steps, when `progress` is told the
/// steps so far and the energy per sphere), at most `max_steps`; returns the
/// steps taken. A sphere that goes non-finite or escapes stops it.
pub fn settle(
    world: &mut DemWorld,
    threshold_j: f64,
    max_steps: usize,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<usize, BedError> {
    let n = world.particles.len().max(1) as f64;
    let mut steps = 0;
    loop {
        let energy = world.particles.kinetic_energy() / n;
        progress(steps, energy);
        if energy < threshold_j && steps > 0 {
            return Ok(steps);
        }
        if steps >= max_steps {
            return Err(BedError::NotSettled {
                energy_per_sphere_j: energy,
                steps,
                threshold_j,
            });
        }
        for _ in 0..SETTLE_CHECK_STEPS {
            world.try_step().map_err(BedError::Fault)?;
        }
        steps += SETTLE_CHECK_STEPS;
    }
}

/// Steps `world` exactly `steps` times, whatever its motion then (telling
/// `progress` the steps so far and the kinetic energy per sphere every
/// [`SETTLE_CHECK_STEPS`]); returns `steps`. A sphere that goes non-finite or
/// escapes stops it.
pub fn settle_for(
    world: &mut DemWorld,
    steps: usize,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<usize, BedError> {
    let n = world.particles.len().max(1) as f64;
    let mut done = 0;
    while done < steps {
        progress(done, world.particles.kinetic_energy() / n);
        let chunk = SETTLE_CHECK_STEPS.min(steps - done);
        for _ in 0..chunk {
            world.try_step().map_err(BedError::Fault)?;
        }
        done += chunk;
    }
    progress(done, world.particles.kinetic_energy() / n);
    Ok(done)
}

/// Steps between two kinetic-energy checks while settling.
pub const SETTLE_CHECK_STEPS: usize = 100;

#[cfg(test)]
mod tests;
