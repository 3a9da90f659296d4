//! A DEM world of spheres and plane walls: each pair's contact force worked
//! out once, in parallel (rayon), and added to both its spheres in a fixed
//! order, so the result is bitwise the same for any thread count; semi-implicit Euler
//! for translation and rotation. The spheres are kept in cell order (re-sorted
//! at each neighbour rebuild) for locality; `original_ids` maps them back.

use super::intruder::Intruder;
use super::law::{ContactLaw, PreparedLaw};
use super::neighbours::NeighbourList;
use balance::Balance;
pub(crate) use body_springs::{BodySpring, BodySprings};
use contact::ForceCouple;
use nalgebra::Vector3;
use sizes::OneSize;
pub(crate) use spheres::Fault;
use stages::Laps;
pub use stages::{PairCensus, StageTimes};
use wall_reach::WallReach;

/// Spheres per task when a neighbour rebuild carries the pair springs over.
const BLOCK: usize = 512;

/// The SIMD width the pair law runs in on this CPU, in words (the widest
/// of AVX-512, AVX2 and the build's baseline the CPU has).
pub fn simd_width() -> &'static str {
    pair_batch::Lanes::detect().name()
}

/// A plane wall: the half-space `(x − point)·normal ≥ 0` is inside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    /// A point on the plane, m.
    pub point: Vector3<f64>,
    /// Unit normal pointing into the domain.
    pub normal: Vector3<f64>,
}

/// Spheres in structure-of-arrays storage.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Centres, m.
    pub position: Vec<Vector3<f64>>,
    /// Velocities, m/s.
    pub velocity: Vec<Vector3<f64>>,
    /// Angular velocities, rad/s.
    pub angular_velocity: Vec<Vector3<f64>>,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// Masses, kg.
    pub mass: Vec<f64>,
}

impl Particles {
    /// Adds a sphere of density `density` at rest.
    pub fn push(&mut self, position: Vector3<f64>, radius: f64, density: f64) {
        self.position.push(position);
        self.velocity.push(Vector3::zeros());
        self.angular_velocity.push(Vector3::zeros());
        self.radius.push(radius);
        self.mass
            .push(4.0 / 3.0 * std::f64::consts::PI * radius.powi(3) * density);
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Total kinetic energy (translation and rotation), J.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                let inertia = 0.4 * self.mass[i] * self.radius[i].powi(2);
                0.5 * self.mass[i] * self.velocity[i].norm_squared()
                    + 0.5 * inertia * self.angular_velocity[i].norm_squared()
            })
            .sum()
    }
}

/// The world and everything its step needs.
///
/// The spheres' order in [`DemWorld::particles`] changes when the world is made
/// and whenever the neighbour list is rebuilt (they are sorted by cell);
/// [`DemWorld::original_ids`] gives each one's place in the particles the world
/// was made with.
#[derive(Clone, Debug)]
pub struct DemWorld {
    /// The spheres, in cell order as of the last neighbour rebuild
    /// ([`DemWorld::particles`], [`DemWorld::particles_mut`]).
    pub(crate) particles: Particles,
    /// The walls.
    pub walls: Vec<Wall>,
    /// The intruders (plates, feet).
    pub intruders: Vec<Intruder>,
    /// The contact law (sphere–sphere and sphere–wall, and sphere–intruder
    /// unless `intruder_law` is set).
    pub law: ContactLaw,
    /// The law of the sphere–intruder contacts where it differs from `law`
    /// (e.g. a plate of another friction).
    pub intruder_law: Option<ContactLaw>,
    /// Gravity, m/s².
    pub gravity: Vector3<f64>,
    /// Time step, s.
    pub dt: f64,
    /// Verlet skin, m.
    pub skin: f64,
    neighbours: NeighbourList,
    /// Steps taken.
    steps: u64,
    /// Tangential springs of the sphere–sphere contacts, aligned with the list,
    /// each seen from the pair's lower-indexed sphere.
    pair_history: Vec<Vector3<f64>>,
    /// Tangential springs of the touching sphere–wall and sphere–intruder
    /// contacts.
    body_springs: BodySprings,
    /// Each sphere's index in the particles the world was made with.
    original_ids: Vec<usize>,
    /// Scratch: this step's sum of each sphere's pair forces (zero between steps).
    pair_sums: Vec<ForceCouple>,
    /// Whether the last step left a sphere further from where the list was
    /// built than the skin allows.
    list_stale: bool,
    /// Whether the spheres may have been changed from outside since the last
    /// step (the next one then checks the list against them, and works out
    /// the wall reach and the one size again).
    check_list: bool,
    /// The first faulty sphere after the last step, if any.
    fault: Option<(usize, Fault)>,
    /// Which spheres a wall may reach while the list stands.
    wall_reach: WallReach,
    /// Where the step cuts the slabs into runs (changes nothing it computes).
    balance: Balance,
    /// The radius and mass of every sphere, where all have the same (worked
    /// out again whenever the spheres may have been changed from outside).
    one_size: Option<OneSize>,
}

impl DemWorld {
    /// A world of `particles` inside `walls` (the spheres are re-sorted, see
    /// [`DemWorld::original_ids`]).
    pub fn new(
        particles: Particles,
        walls: Vec<Wall>,
        law: ContactLaw,
        gravity: Vector3<f64>,
        dt: f64,
        skin: f64,
    ) -> Self {
        let n = particles.len();
        let one_size = OneSize::of(&particles);
        let mut world = Self {
            particles,
            body_springs: BodySprings::new(n),
            walls,
            intruders: Vec::new(),
            law,
            intruder_law: None,
            gravity,
            dt,
            skin,
            neighbours: NeighbourList::default(),
            steps: 0,
            pair_history: Vec::new(),
            original_ids: (0..n).collect(),
            pair_sums: Vec::new(),
            list_stale: false,
            check_list: false,
            fault: None,
            wall_reach: WallReach::default(),
            balance: Balance::default(),
            one_size,
        };
        world.rebuild_neighbours();
        world
    }

    /// The spheres, in cell order as of the last neighbour rebuild.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// The spheres, to change in place, not in number (the next step then
    /// checks its neighbour list against them, and whether they still have
    /// one size).
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.check_list = true;
        &mut self.particles
    }

    /// The first faulty sphere after the last step (non-finite, or wholly
    /// behind a wall), if any: its index and its fault.
    pub(crate) fn first_fault(&self) -> Option<(usize, Fault)> {
        self.fault
    }

    /// Steps taken since the world was made.
    pub fn steps_taken(&self) -> u64 {
        self.steps
    }

    /// `original_ids()[i]`: where sphere `i` was in the particles the world was
    /// made with.
    pub fn original_ids(&self) -> &[usize] {
        &self.original_ids
    }

    /// Sphere `i`'s current neighbours with a larger index (within reach at the
    /// last list build).
    pub fn neighbour_row(&self, i: usize) -> &[u32] {
        self.neighbours.row(i)
    }

    /// The same world with these intruders instead of its own; the wall
    /// springs are kept, the new intruders' start at zero.
    pub fn with_intruders(mut self, intruders: Vec<Intruder>) -> Self {
        let walls = u32::try_from(self.walls.len()).expect("fewer than 2^32 walls");
        self.body_springs.keep_bodies_below(walls);
        self.intruders = intruders;
        self
    }

    /// One time step: neighbours if stale, contact forces, semi-implicit Euler
    /// for the spheres, the grains' force on each intruder (summed in sphere
    /// order, so independent of the thread count) and its motion.
    pub fn step(&mut self) {
        self.step_with(Laps::start(None));
    }

    /// [`DemWorld::step`], its stages' wall times added to `times`.
    pub fn step_timed(&mut self, times: &mut StageTimes) {
        self.step_with(Laps::start(Some(times)));
    }

    /// The listed pairs and how many of them touch now.
    pub fn pair_census(&self) -> PairCensus {
        let p = &self.particles;
        let touching = (0..p.len())
            .map(|a| {
                let row = self.neighbours.row(a);
                row.iter()
                    .filter(|&&b| {
                        let b = b as usize;
                        let reach = p.radius[a] + p.radius[b];
                        (p.position[a] - p.position[b]).norm_squared() < reach * reach
                    })
                    .count()
            })
            .sum();
        PairCensus {
            spheres: p.len(),
            listed: self.neighbours.indices.len(),
            slabs: self.neighbours.slabs().len().saturating_sub(1),
            touching,
        }
    }

    fn step_with(&mut self, mut laps: Laps<'_>) {
        // The last step's move said whether a sphere went too far, unless
        // the spheres were changed from outside since.
        let stale = if std::mem::take(&mut self.check_list) {
            self.wall_reach.clear();
            self.one_size = OneSize::of(&self.particles);
            self.neighbours.is_stale(&self.particles.position)
        } else {
            self.list_stale
        };
        if stale {
            self.rebuild_neighbours();
            laps.rebuilt();
        }
        let near_wall = self.wall_reach.near_wall(
            &self.walls,
            self.neighbours.built_positions(),
            &self.particles.radius,
            self.neighbours.skin(),
        );
        laps.lap(|t| &mut t.neighbours);
        let law = PreparedLaw::new(self.law);
        self.pair_sums
            .resize(self.particles.len(), ForceCouple::default());
        let circumradii: Vec<f64> = self.intruders.iter().map(Intruder::circumradius).collect();
        let scene = spheres::Scene {
            walls: &self.walls,
            near_wall,
            intruders: &self.intruders,
            circumradii: &circumradii,
            law,
            intruder_law: self.intruder_law.map_or(law, PreparedLaw::new),
            one_size: self.one_size,
            gravity: self.gravity,
            dt: self.dt,
            stale_beyond_sq: self.neighbours.stale_beyond_sq(),
        };
        let stepped = forces::step(
            &mut self.particles,
            &self.neighbours,
            &scene,
            (&mut self.pair_history, &mut self.pair_sums),
            &mut self.body_springs,
            (laps.is_timing(), &mut self.balance),
        );
        self.steps += 1;
        laps.split_lap(stepped.busy, |t| (&mut t.pairs, &mut t.spheres));
        for body in &mut self.intruders {
            body.force = Vector3::zeros();
            body.torque = Vector3::zeros();
        }
        self.list_stale = stepped.moved.far;
        self.fault = stepped.moved.fault;
        for (k, f, point) in stepped.moved.touched {
            let body = &mut self.intruders[k];
            body.force -= f;
            body.torque += (point - body.center).cross(&-f);
        }
        for body in &mut self.intruders {
            body.advance(self.gravity, self.dt);
        }
        laps.lap(|t| &mut t.intruders);
        laps.finish();
    }

    /// The neighbour list, the pair springs, the wall/intruder springs and the
    /// original ids.
    pub(crate) fn contact_state(&self) -> ContactState<'_> {
        ContactState {
            neighbours: &self.neighbours,
            pair_history: &self.pair_history,
            body_springs: &self.body_springs,
            original_ids: &self.original_ids,
        }
    }

    /// Replaces the state with a saved one, if its sizes fit this world.
    pub(crate) fn restore(&mut self, saved: SavedState, steps: u64) -> Result<(), &'static str> {
        let SavedState {
            particles,
            neighbours,
            pair_history,
            body_springs,
            original_ids,
        } = saved;
        let n = particles.len();
        let bodies = self.walls.len() + self.intruders.len();
        let offsets = &neighbours.offsets;
        let rows_fit = offsets.len() == n + 1
            && offsets.windows(2).all(|w| w[0] <= w[1])
            && offsets.last().map(|&end| end as usize) == Some(neighbours.indices.len())
            && (0..n).all(|i| {
                let row = neighbours.row(i);
                row.first().is_none_or(|&j| j as usize > i)
                    && row.windows(2).all(|w| w[0] < w[1])
                    && row.last().is_none_or(|&j| (j as usize) < n)
            });
        let mut seen = vec![false; n];
        let ids_fit = original_ids.len() == n
            && original_ids
                .iter()
                .all(|&id| id < n && !std::mem::replace(&mut seen[id], true));
        if !rows_fit
            || !ids_fit
            || neighbours.built_positions().len() != n
            || pair_history.len() != neighbours.indices.len()
        {
            return Err("sizes do not fit this world (other walls or intruders?)");
        }
        self.body_springs = BodySprings::from_entries(n, bodies, body_springs)
            .ok_or("wall or intruder springs out of order, or of other spheres or bodies")?;
        self.particles = particles;
        self.neighbours = neighbours;
        self.pair_history = pair_history;
        self.original_ids = original_ids;
        self.steps = steps;
        // The next step checks the list against the spheres and works the
        // wall reach and the one size out again (`check_list`).
        (self.check_list, self.list_stale, self.fault) = (true, false, None);
        Ok(())
    }
}

/// What a snapshot writes besides the spheres, borrowed from the world.
pub(crate) struct ContactState<'a> {
    /// The neighbour list.
    pub neighbours: &'a NeighbourList,
    /// The pair springs.
    pub pair_history: &'a [Vector3<f64>],
    /// The wall and intruder springs.
    pub body_springs: &'a BodySprings,
    /// The spheres' original ids.
    pub original_ids: &'a [usize],
}

/// What a snapshot holds besides the step count.
pub(crate) struct SavedState {
    /// The spheres, in the world's order.
    pub particles: Particles,
    /// The neighbour list.
    pub neighbours: NeighbourList,
    /// The pair springs.
    pub pair_history: Vec<Vector3<f64>>,
    /// The wall and intruder springs, by sphere then body.
    pub body_springs: Vec<BodySpring>,
    /// The spheres' original ids.
    pub original_ids: Vec<usize>,
}

mod balance;
mod body_springs;
mod contact;
mod forces;
mod handover;
mod pair_batch;
mod prefetch;
mod reorder;
mod sizes;
mod slab_pairs;
mod span;
mod spheres;
mod stages;
#[cfg(test)]
mod tests;
mod wall_reach;
mod wavefront;
