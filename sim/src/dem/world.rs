//! A DEM world of spheres and plane walls: forces gathered per particle over
//! its neighbours in parallel (rayon), so the result is bitwise the same for any
//! thread count; semi-implicit Euler for translation and rotation.

use super::intruder::Intruder;
use super::law::{ContactLaw, ContactPair, PreparedLaw};
use super::neighbours::NeighbourList;
use nalgebra::Vector3;
use rayon::prelude::*;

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
#[derive(Clone, Debug)]
pub struct DemWorld {
    /// The spheres.
    pub particles: Particles,
    /// The walls.
    pub walls: Vec<Wall>,
    /// The intruders (plates, feet).
    pub intruders: Vec<Intruder>,
    /// The contact law (sphere–sphere and sphere–wall).
    pub law: ContactLaw,
    /// Gravity, m/s².
    pub gravity: Vector3<f64>,
    /// Time step, s.
    pub dt: f64,
    /// Verlet skin, m.
    pub skin: f64,
    neighbours: NeighbourList,
    /// Steps taken.
    steps: u64,
    /// Tangential springs of the sphere–sphere contacts, aligned with the list.
    pair_history: Vec<Vector3<f64>>,
    /// Tangential springs of the sphere–wall contacts, `walls.len()` per sphere,
    /// then of the sphere–intruder contacts, `intruders.len()` per sphere.
    wall_history: Vec<Vector3<f64>>,
}

/// Force and torque on one sphere, with its updated springs.
struct Gathered {
    force: Vector3<f64>,
    torque: Vector3<f64>,
    /// `(intruder, force on this sphere, contact point)` of each intruder contact.
    on_intruders: Vec<(usize, Vector3<f64>, Vector3<f64>)>,
}

impl DemWorld {
    /// A world of `particles` inside `walls`.
    pub fn new(
        particles: Particles,
        walls: Vec<Wall>,
        law: ContactLaw,
        gravity: Vector3<f64>,
        dt: f64,
        skin: f64,
    ) -> Self {
        let neighbours = NeighbourList::build(&particles.position, &particles.radius, skin);
        let pair_history = vec![Vector3::zeros(); neighbours.indices.len()];
        let wall_history = vec![Vector3::zeros(); particles.len() * walls.len()];
        Self {
            particles,
            walls,
            intruders: Vec::new(),
            law,
            gravity,
            dt,
            skin,
            neighbours,
            steps: 0,
            pair_history,
            wall_history,
        }
    }

    /// Steps taken since the world was made.
    pub fn steps_taken(&self) -> u64 {
        self.steps
    }

    /// Sphere `i`'s current neighbours (within reach at the last list build).
    pub fn neighbour_row(&self, i: usize) -> &[usize] {
        self.neighbours.row(i)
    }

    /// The same world with these intruders instead of its own; the wall
    /// springs are kept, the new intruders' start at zero.
    pub fn with_intruders(mut self, intruders: Vec<Intruder>) -> Self {
        let walls = self.walls.len();
        let (old, new) = (walls + self.intruders.len(), walls + intruders.len());
        let mut history = vec![Vector3::zeros(); self.particles.len() * new];
        for (to, from) in history
            .chunks_exact_mut(new)
            .zip(self.wall_history.chunks_exact(old.max(1)))
        {
            to[..walls].copy_from_slice(&from[..walls]);
        }
        self.intruders = intruders;
        self.wall_history = history;
        self
    }

    /// One time step: neighbours if stale, contact forces, semi-implicit Euler
    /// for the spheres, the grains' force on each intruder (summed in sphere
    /// order, so independent of the thread count) and its motion.
    pub fn step(&mut self) {
        if self.neighbours.is_stale(&self.particles.position) {
            self.rebuild_neighbours();
        }
        let gathered = self.gather();
        self.steps += 1;
        for body in &mut self.intruders {
            body.force = Vector3::zeros();
            body.torque = Vector3::zeros();
        }
        for g in &gathered {
            for &(k, f, point) in &g.on_intruders {
                let body = &mut self.intruders[k];
                body.force -= f;
                body.torque += (point - body.center).cross(&-f);
            }
        }
        for body in &mut self.intruders {
            body.advance(self.gravity, self.dt);
        }
        let p = &mut self.particles;
        for (i, g) in gathered.iter().enumerate() {
            let inertia = 0.4 * p.mass[i] * p.radius[i].powi(2);
            p.velocity[i] += (g.force / p.mass[i] + self.gravity) * self.dt;
            p.angular_velocity[i] += g.torque / inertia * self.dt;
            let v = p.velocity[i];
            p.position[i] += v * self.dt;
        }
    }

    /// The neighbour list, the pair springs and the wall/intruder springs.
    pub(crate) fn contact_state(&self) -> (&NeighbourList, &[Vector3<f64>], &[Vector3<f64>]) {
        (&self.neighbours, &self.pair_history, &self.wall_history)
    }

    /// Replaces the state with a saved one, if its sizes fit this world.
    pub(crate) fn restore(
        &mut self,
        particles: Particles,
        neighbours: NeighbourList,
        pair_history: Vec<Vector3<f64>>,
        wall_history: Vec<Vector3<f64>>,
        steps: u64,
    ) -> Result<(), &'static str> {
        let n = particles.len();
        let bodies = self.walls.len() + self.intruders.len();
        let rows_fit = neighbours.offsets.len() == n + 1
            && neighbours.offsets.windows(2).all(|w| w[0] <= w[1])
            && neighbours.offsets.last() == Some(&neighbours.indices.len())
            && neighbours.indices.iter().all(|&j| j < n);
        if !rows_fit
            || pair_history.len() != neighbours.indices.len()
            || wall_history.len() != n * bodies
        {
            return Err("sizes do not fit this world (other walls or intruders?)");
        }
        self.particles = particles;
        self.neighbours = neighbours;
        self.pair_history = pair_history;
        self.wall_history = wall_history;
        self.steps = steps;
        Ok(())
    }

    /// Rebuilds the list, carrying each surviving contact's spring over.
    fn rebuild_neighbours(&mut self) {
        let fresh =
            NeighbourList::build(&self.particles.position, &self.particles.radius, self.skin);
        let mut history = vec![Vector3::zeros(); fresh.indices.len()];
        for i in 0..self.particles.len() {
            for (k, &j) in fresh.row(i).iter().enumerate() {
                if let Some(old) = self.neighbours.slot(i, j) {
                    history[fresh.offsets[i] + k] = self.pair_history[old];
                }
            }
        }
        self.neighbours = fresh;
        self.pair_history = history;
    }

    /// Forces and torques on every sphere, each gathered by its own task.
    fn gather(&mut self) -> Vec<Gathered> {
        let list = &self.neighbours;
        let mut pair_rows: Vec<&mut [Vector3<f64>]> = Vec::with_capacity(self.particles.len());
        let mut rest = self.pair_history.as_mut_slice();
        for i in 0..self.particles.len() {
            let (row, tail) = rest.split_at_mut(list.offsets[i + 1] - list.offsets[i]);
            pair_rows.push(row);
            rest = tail;
        }
        let bodies = self.walls.len() + self.intruders.len();
        let mut wall_rows: Vec<&mut [Vector3<f64>]> = Vec::with_capacity(self.particles.len());
        let mut rest = self.wall_history.as_mut_slice();
        for _ in 0..self.particles.len() {
            let (row, tail) = rest.split_at_mut(bodies);
            wall_rows.push(row);
            rest = tail;
        }
        let scene = Scene {
            particles: &self.particles,
            walls: &self.walls,
            intruders: &self.intruders,
            law: PreparedLaw::new(self.law),
            dt: self.dt,
        };
        pair_rows
            .into_par_iter()
            .zip(wall_rows.into_par_iter())
            .enumerate()
            .map(|(i, (pairs, body_springs))| {
                gather_one(i, &scene, list.row(i), pairs, body_springs)
            })
            .collect()
    }
}

/// What every sphere's gather reads.
struct Scene<'a> {
    particles: &'a Particles,
    walls: &'a [Wall],
    intruders: &'a [Intruder],
    law: PreparedLaw,
    dt: f64,
}

/// The force and torque on sphere `i` from its neighbours, the walls and the
/// intruders; `body_springs` holds its wall springs, then its intruder springs.
fn gather_one(
    i: usize,
    scene: &Scene<'_>,
    neighbours: &[usize],
    pair_springs: &mut [Vector3<f64>],
    body_springs: &mut [Vector3<f64>],
) -> Gathered {
    let (p, law, dt) = (scene.particles, scene.law, scene.dt);
    let mut out = Gathered {
        force: Vector3::zeros(),
        torque: Vector3::zeros(),
        on_intruders: Vec::new(),
    };
    let (x, v, w, r, m) = (
        p.position[i],
        p.velocity[i],
        p.angular_velocity[i],
        p.radius[i],
        p.mass[i],
    );
    for (&j, spring) in neighbours.iter().zip(pair_springs.iter_mut()) {
        let d = x - p.position[j];
        let distance = d.norm();
        let overlap = r + p.radius[j] - distance;
        if overlap <= 0.0 || distance == 0.0 {
            *spring = Vector3::zeros();
            continue;
        }
        let n = d / distance;
        // Written so that the pair's two sides compute exactly negated values.
        let spin = w.cross(&(n * r)) + p.angular_velocity[j].cross(&(n * p.radius[j]));
        let relative = (v - p.velocity[j]) - spin;
        let pair = ContactPair::spheres(r, m, p.radius[j], p.mass[j]);
        contact(&mut out, law, pair, overlap, n, relative, r, spring, dt);
    }
    let (wall_springs, intruder_springs) = body_springs.split_at_mut(scene.walls.len());
    for (wall, spring) in scene.walls.iter().zip(wall_springs.iter_mut()) {
        let overlap = r - (x - wall.point).dot(&wall.normal);
        if overlap <= 0.0 {
            *spring = Vector3::zeros();
            continue;
        }
        let n = wall.normal;
        let relative = v - w.cross(&(n * r));
        contact(
            &mut out,
            law,
            ContactPair::wall(r, m),
            overlap,
            n,
            relative,
            r,
            spring,
            dt,
        );
    }
    for (k, (body, spring)) in scene
        .intruders
        .iter()
        .zip(intruder_springs.iter_mut())
        .enumerate()
    {
        let Some(c) = body.contact(&x, r) else {
            *spring = Vector3::zeros();
            continue;
        };
        let relative = v - w.cross(&(c.normal * r)) - body.velocity();
        let before = out.force;
        contact(
            &mut out,
            law,
            ContactPair::wall(r, m),
            c.overlap,
            c.normal,
            relative,
            r,
            spring,
            dt,
        );
        out.on_intruders.push((k, out.force - before, c.point));
    }
    out
}

/// Adds one contact's force and torque to `out`; `n` points from the other body
/// to this sphere, `relative` is this sphere's contact-point velocity relative
/// to the other's.
#[allow(clippy::too_many_arguments)]
fn contact(
    out: &mut Gathered,
    law: PreparedLaw,
    pair: ContactPair,
    overlap: f64,
    n: Vector3<f64>,
    relative: Vector3<f64>,
    radius: f64,
    spring: &mut Vector3<f64>,
    dt: f64,
) {
    let approach = -relative.dot(&n);
    let slip = relative + n * approach;
    // Keep the spring in the current tangent plane.
    *spring -= n * spring.dot(&n);
    let f = law.force(pair, overlap, approach, slip, spring, dt);
    let total = n * f.normal_n + f.tangential_n;
    out.force += total;
    out.torque += (n * -radius).cross(&f.tangential_n);
}

#[cfg(test)]
mod tests;
