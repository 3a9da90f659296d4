//! Reading the LAMMPS data-file beds of the peer benchmark kit (`write_data …
//! nocoeff`, `atom_style sphere`, SI units): the `Atoms # sphere` section
//! (`id type diameter density x y z [ix iy iz]`) and the optional `Velocities`
//! section (`id vx vy vz wx wy wz`); `.gz` files are decompressed on the fly.

use super::world::Particles;
use nalgebra::Vector3;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

/// A bed read from a data file.
#[derive(Clone, Debug, PartialEq)]
pub struct DataBed {
    /// The spheres, in increasing atom id.
    pub particles: Particles,
    /// Box lower corner, m.
    pub lower: Vector3<f64>,
    /// Box upper corner, m.
    pub upper: Vector3<f64>,
}

/// Why a data file was refused.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A line that does not parse, or a missing section.
    #[error("{path}:{line}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// Line number, from 1 (0: the whole file).
        line: usize,
        /// What is wrong.
        reason: String,
    },
}

/// Reads a LAMMPS data file (plain or `.gz`).
pub fn read_data(path: &Path) -> Result<DataBed, DataError> {
    let io = |source| DataError::Io {
        path: path.to_owned(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let reader: Box<dyn Read> = if path.extension().is_some_and(|e| e == "gz") {
        Box::new(flate2::read::GzDecoder::new(file))
    } else {
        Box::new(file)
    };
    let bad = |line: usize, reason: String| DataError::Format {
        path: path.to_owned(),
        line,
        reason,
    };
    let mut atoms: Vec<(u64, f64, f64, Vector3<f64>)> = Vec::new();
    let mut velocities: Vec<(u64, Vector3<f64>, Vector3<f64>)> = Vec::new();
    let (mut lower, mut upper) = (Vector3::zeros(), Vector3::zeros());
    let mut section = "";
    for (index, line) in BufReader::new(reader).lines().enumerate() {
        let number = index + 1;
        let line = line.map_err(io)?;
        let text = line.split('#').next().unwrap_or("").trim();
        if index == 0 || text.is_empty() {
            continue;
        }
        match text {
            "Atoms" => {
                section = "atoms";
                continue;
            }
            "Velocities" => {
                section = "velocities";
                continue;
            }
            _ => {}
        }
        let fields: Vec<&str> = text.split_whitespace().collect();
        let floats = |range: std::ops::Range<usize>| -> Result<Vec<f64>, DataError> {
            fields
                .get(range.clone())
                .ok_or_else(|| {
                    bad(
                        number,
                        format!(
                            "expected at least {} columns, found {}",
                            range.end,
                            fields.len()
                        ),
                    )
                })?
                .iter()
                .map(|f| {
                    f.parse::<f64>()
                        .map_err(|_| bad(number, format!("`{f}` is not a number")))
                })
                .collect()
        };
        let id = || {
            fields
                .first()
                .and_then(|f| f.parse::<u64>().ok())
                .ok_or_else(|| bad(number, "bad atom id".into()))
        };
        match (section, fields.as_slice()) {
            ("", [lo, hi, axis, _]) if axis.ends_with("lo") => {
                let (lo, hi) = (lo.parse::<f64>(), hi.parse::<f64>());
                let (Ok(lo), Ok(hi)) = (lo, hi) else {
                    return Err(bad(number, "bad box bounds".into()));
                };
                let k = match *axis {
                    "xlo" => 0,
                    "ylo" => 1,
                    "zlo" => 2,
                    other => return Err(bad(number, format!("unknown bound `{other}`"))),
                };
                lower[k] = lo;
                upper[k] = hi;
            }
            ("", _) => {}
            ("atoms", _) => {
                let v = floats(2..7)?;
                atoms.push((id()?, v[0], v[1], Vector3::new(v[2], v[3], v[4])));
            }
            _ => {
                let v = floats(1..7)?;
                velocities.push((
                    id()?,
                    Vector3::new(v[0], v[1], v[2]),
                    Vector3::new(v[3], v[4], v[5]),
                ));
            }
        }
    }
    if atoms.is_empty() {
        return Err(bad(0, "no `Atoms # sphere` section".into()));
    }
    atoms.sort_by_key(|a| a.0);
    velocities.sort_by_key(|v| v.0);
    let mut particles = Particles::default();
    for (k, &(id, diameter, density, x)) in atoms.iter().enumerate() {
        if !(diameter.is_finite() && diameter > 0.0 && density.is_finite() && density > 0.0) {
            return Err(bad(
                0,
                format!("atom {id}: diameter {diameter} m and density {density} kg/m³ must be > 0"),
            ));
        }
        particles.push(x, diameter / 2.0, density);
        if let Ok(at) = velocities.binary_search_by_key(&id, |v| v.0) {
            particles.velocity[k] = velocities[at].1;
            particles.angular_velocity[k] = velocities[at].2;
        }
    }
    Ok(DataBed {
        particles,
        lower,
        upper,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("granhop-lammps-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp");
        let path = dir.join(name);
        std::fs::write(&path, text).expect("write");
        path
    }

    const SAMPLE: &str = "LAMMPS data file via write_data, version 29 Sep 2021, timestep = 8000

3 atoms
1 atom types

0 0.2 xlo xhi
0 0.2 ylo yhi
0 0.25 zlo zhi

Atoms # sphere

2 1 0.006 2600 0.0117 0.0030 0.0030 0 0 0
1 1 0.006 2600 0.0030 0.0055 0.0030 0 0 0
3 1 0.006 2600 0.0170 0.0058 0.0030 0 0 0

Velocities

1 0.001 0 0 0 0 0.5
2 0 0 -0.002 0 0 0
3 0 0 0 0 0 0
";

    #[test]
    fn reads_atoms_velocities_and_the_box_in_id_order() {
        let bed = read_data(&write("bed.data", SAMPLE)).expect("parses");
        assert_eq!(bed.particles.len(), 3);
        assert_eq!(bed.upper, Vector3::new(0.2, 0.2, 0.25));
        assert_eq!(
            bed.particles.position[0],
            Vector3::new(0.0030, 0.0055, 0.0030)
        );
        assert_eq!(bed.particles.radius[0], 0.003);
        assert_eq!(bed.particles.velocity[1], Vector3::new(0.0, 0.0, -0.002));
        assert_eq!(bed.particles.angular_velocity[0].z, 0.5);
        let mass = 4.0 / 3.0 * std::f64::consts::PI * 0.003f64.powi(3) * 2600.0;
        assert!((bed.particles.mass[0] - mass).abs() < 1e-18);
    }

    #[test]
    fn gzip_files_read_the_same() {
        use std::io::Write;
        let path =
            std::env::temp_dir().join(format!("granhop-lammps-{}/bed.data.gz", std::process::id()));
        std::fs::create_dir_all(path.parent().expect("dir")).expect("tmp");
        let mut gz = flate2::write::GzEncoder::new(
            std::fs::File::create(&path).expect("create"),
            flate2::Compression::fast(),
        );
        gz.write_all(SAMPLE.as_bytes()).expect("write");
        gz.finish().expect("finish");
        let plain = read_data(&write("plain.data", SAMPLE)).expect("plain");
        assert_eq!(read_data(&path).expect("gz"), plain);
    }

    #[test]
    fn bad_lines_name_file_and_line() {
        let broken = SAMPLE.replace("2 1 0.006 2600 0.0117", "2 1 0.006 2600 zero");
        let err = read_data(&write("broken.data", &broken))
            .expect_err("refused")
            .to_string();
        assert!(
            err.contains("broken.data:12") && err.contains("`zero`"),
            "{err}"
        );
        let negative = SAMPLE.replace("1 1 0.006 2600", "1 1 -0.006 2600");
        let err = read_data(&write("negative.data", &negative))
            .expect_err("refused")
            .to_string();
        assert!(
            err.contains("atom 1") && err.contains("must be > 0"),
            "{err}"
        );
        let err = read_data(&write("empty.data", "header\n\n"))
            .expect_err("refused")
            .to_string();
        assert!(err.contains("no `Atoms"), "{err}");
    }
}
