//! Versioned binary snapshots of a DEM world's state — spheres, neighbour list
//! and every tangential spring — so that save → load → continue equals an
//! uninterrupted run bit for bit. A snapshot carries the key of what made it
//! (e.g. a hash of the bed specification, law and step) and is refused under
//! another key.

use super::neighbours::NeighbourList;
use super::world::{BodySpring, DemWorld, Particles, SavedState};
use nalgebra::Vector3;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// File magic and format version (2: half neighbour list, original ids; 3:
/// wall and intruder springs only of touching contacts).
const MAGIC: &[u8; 8] = b"GHDEMSN3";

/// Why a snapshot could not be written or used.
#[derive(Debug, thiserror::Error)]
pub enum SnapshotError {
    /// Reading or writing failed.
    #[error("snapshot {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not a snapshot of this version, or made from something else.
    #[error("snapshot {path}: {reason}")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// What does not match.
        reason: String,
    },
}

/// FNV-1a over the debug text of what defines a scene: a stable key for
/// snapshot files (`bed-<key>.snap`).
pub fn key_of(parts: &[&dyn std::fmt::Debug]) -> u64 {
    let text: String = parts.iter().map(|p| format!("{p:?};")).collect();
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn put_f64s(out: &mut Vec<u8>, values: impl IntoIterator<Item = f64>) {
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

fn put_vectors(out: &mut Vec<u8>, values: &[Vector3<f64>]) {
    put_f64s(out, values.iter().flat_map(|v| [v.x, v.y, v.z]));
}

/// A cursor over snapshot bytes.
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn take(&mut self, n: usize) -> Option<&[u8]> {
        let slice = self.bytes.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(slice)
    }
    fn u64(&mut self) -> Option<u64> {
        self.take(8)
            .map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
    }
    fn f64(&mut self) -> Option<f64> {
        self.u64().map(f64::from_bits)
    }
    fn f64s(&mut self, n: usize) -> Option<Vec<f64>> {
        (0..n).map(|_| self.f64()).collect()
    }
    fn vectors(&mut self, n: usize) -> Option<Vec<Vector3<f64>>> {
        (0..n)
            .map(|_| Some(Vector3::new(self.f64()?, self.f64()?, self.f64()?)))
            .collect()
    }
    fn usizes(&mut self, n: usize) -> Option<Vec<usize>> {
        (0..n)
            .map(|_| self.u64().and_then(|v| usize::try_from(v).ok()))
            .collect()
    }
    fn u32(&mut self) -> Option<u32> {
        self.u64().and_then(|v| u32::try_from(v).ok())
    }
    fn u32s(&mut self, n: usize) -> Option<Vec<u32>> {
        (0..n).map(|_| self.u32()).collect()
    }
    fn body_springs(&mut self, n: usize) -> Option<Vec<BodySpring>> {
        (0..n)
            .map(|_| {
                Some(BodySpring {
                    sphere: self.u32()?,
                    body: self.u32()?,
                    spring: Vector3::new(self.f64()?, self.f64()?, self.f64()?),
                })
            })
            .collect()
    }
}

impl DemWorld {
    /// Writes the world's state under `key`.
    pub fn save_snapshot(&self, path: &Path, key: u64) -> Result<(), SnapshotError> {
        let p = &self.particles;
        let state = self.contact_state();
        let (list, pairs, bodies, ids) = (
            state.neighbours,
            state.pair_history,
            state.body_springs,
            state.original_ids,
        );
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        for v in [
            key,
            p.len() as u64,
            list.indices.len() as u64,
            bodies.len() as u64,
            self.steps_taken(),
        ] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        for field in [&p.position, &p.velocity, &p.angular_velocity] {
            put_vectors(&mut out, field);
        }
        put_f64s(&mut out, p.radius.iter().chain(&p.mass).copied());
        for v in ids {
            out.extend_from_slice(&(*v as u64).to_le_bytes());
        }
        for v in list.offsets.iter().chain(&list.indices) {
            out.extend_from_slice(&u64::from(*v).to_le_bytes());
        }
        put_vectors(&mut out, list.built_positions());
        put_f64s(&mut out, [list.skin()]);
        put_vectors(&mut out, pairs);
        for e in bodies.entries() {
            for v in [e.sphere, e.body] {
                out.extend_from_slice(&u64::from(v).to_le_bytes());
            }
            put_f64s(&mut out, [e.spring.x, e.spring.y, e.spring.z]);
        }
        let io = |source| SnapshotError::Io {
            path: path.to_owned(),
            source,
        };
        let mut file = std::fs::File::create(path).map_err(io)?;
        file.write_all(&out).map_err(io)?;
        file.sync_all().map_err(io)
    }

    /// Restores the state saved under `key` into this world (which must have the
    /// same walls and intruders it was saved with).
    pub fn load_snapshot(&mut self, path: &Path, key: u64) -> Result<(), SnapshotError> {
        let mismatch = |reason: String| SnapshotError::Mismatch {
            path: path.to_owned(),
            reason,
        };
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|mut f| f.read_to_end(&mut bytes))
            .map_err(|source| SnapshotError::Io {
                path: path.to_owned(),
                source,
            })?;
        if bytes.get(..8) != Some(MAGIC.as_slice()) {
            return Err(mismatch("not a granhop DEM snapshot of format 3".into()));
        }
        let mut c = Cursor {
            bytes: &bytes,
            at: 8,
        };
        let truncated = || mismatch("truncated".into());
        let header: Vec<u64> = (0..5)
            .map(|_| c.u64())
            .collect::<Option<_>>()
            .ok_or_else(truncated)?;
        if header[0] != key {
            return Err(mismatch(format!(
                "made from another scene (key {:016x}, expected {key:016x})",
                header[0]
            )));
        }
        let size = |v: u64| usize::try_from(v).map_err(|_| truncated());
        let (n, pairs, bodies) = (size(header[1])?, size(header[2])?, size(header[3])?);
        let mut read = || -> Option<SavedState> {
            let (position, velocity, angular_velocity) =
                (c.vectors(n)?, c.vectors(n)?, c.vectors(n)?);
            let (radius, mass) = (c.f64s(n)?, c.f64s(n)?);
            let original_ids = c.usizes(n)?;
            let offsets = c.u32s(n + 1)?;
            let indices = c.u32s(pairs)?;
            let built = c.vectors(n)?;
            let skin = c.f64()?;
            // Checked before the lower rows are worked out from them.
            let rows_fit = offsets.len() == n + 1
                && offsets.windows(2).all(|w| w[0] <= w[1])
                && offsets.last().map(|&end| end as usize) == Some(indices.len())
                && indices.iter().all(|&j| (j as usize) < n);
            let neighbours =
                rows_fit.then(|| NeighbourList::from_parts(offsets, indices, built, skin))?;
            let particles = Particles {
                position,
                velocity,
                angular_velocity,
                radius,
                mass,
            };
            Some(SavedState {
                particles,
                neighbours,
                pair_history: c.vectors(pairs)?,
                body_springs: c.body_springs(bodies)?,
                original_ids,
            })
        };
        let saved = read().ok_or_else(truncated)?;
        if c.at != bytes.len() {
            return Err(mismatch("trailing bytes".into()));
        }
        self.restore(saved, header[4])
            .map_err(|reason| mismatch(reason.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bed::BedSpec;
    use crate::law::ContactLaw;

    #[test]
    fn save_load_continue_equals_an_uninterrupted_run_bit_for_bit() {
        let spec = BedSpec {
            box_size: Vector3::new(0.03, 0.03, 0.1),
            radius: 3e-3,
            density: 2600.0,
            count: 80,
            lattice: crate::Lattice::Cubic,
            spacing_factor: 1.2,
            jitter_fraction: 0.08,
            floor_gap: 0.0,
            wall_gap: 0.0,
            initial_speed_range: [0.40, 0.45],
            seed: 3,
        };
        let law = ContactLaw::BENCH_KIT;
        let g = Vector3::new(0.0, 0.0, -9.81);
        let key = key_of(&[&spec, &law, &5e-5]);
        let mut straight = spec.world(law, g, 5e-5).expect("bed");
        let mut resumed = straight.clone();
        // Saved where the last step left the list stale: the loaded world
        // must rebuild it first, as the uninterrupted one does.
        let mut saved_at = 0;
        while saved_at < 1500
            || !resumed
                .contact_state()
                .neighbours
                .is_stale(&resumed.particles.position)
        {
            resumed.step();
            saved_at += 1;
            assert!(saved_at < 3000, "no step left the list stale");
        }
        for _ in 0..saved_at + 1500 {
            straight.step();
        }
        let path = std::env::temp_dir().join(format!("granhop-snap-{}.snap", std::process::id()));
        resumed.save_snapshot(&path, key).expect("save");
        let mut loaded = spec.world(law, g, 5e-5).expect("bed");
        loaded.load_snapshot(&path, key).expect("load");
        resumed.step();
        loaded.step();
        let built_at = |w: &DemWorld| w.contact_state().neighbours.built_positions().to_vec();
        assert!(
            built_at(&loaded) == built_at(&resumed),
            "the loaded world rebuilt its list where the uninterrupted one did"
        );
        for _ in 1..1500 {
            loaded.step();
        }
        for i in 0..straight.particles.len() {
            for k in 0..3 {
                assert_eq!(
                    straight.particles.position[i][k].to_bits(),
                    loaded.particles.position[i][k].to_bits()
                );
                assert_eq!(
                    straight.particles.angular_velocity[i][k].to_bits(),
                    loaded.particles.angular_velocity[i][k].to_bits()
                );
            }
        }
        let other = key_of(&[&BedSpec { seed: 4, ..spec }, &law, &5e-5]);
        assert!(matches!(
            loaded.load_snapshot(&path, other),
            Err(SnapshotError::Mismatch { .. })
        ));
        std::fs::write(&path, b"GHDEMSN1short").expect("write");
        assert!(matches!(
            loaded.load_snapshot(&path, key),
            Err(SnapshotError::Mismatch { .. })
        ));
        let _ = std::fs::remove_file(&path);
    }
}
