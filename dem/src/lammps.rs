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

/// The longest line a data file may have, in bytes (its newline excluded):
/// `write_data` lines are about 150 bytes, so anything longer is not a data
/// file, and a "line" without a newline is not read into memory whole.
pub const LINE_LENGTH_LIMIT: usize = 64 << 10;

/// The most bytes a data file may hold once decompressed: a million-sphere bed
/// is about 300 MB of text, so a `.gz` bomb (or an endless pipe) is stopped
/// here instead of filling memory.
pub const DATA_SIZE_LIMIT: u64 = 1 << 30;

/// What [`parse_data`] refuses to read past.
#[derive(Clone, Copy, Debug)]
struct Limits {
    /// See [`LINE_LENGTH_LIMIT`].
    line_bytes: usize,
    /// See [`DATA_SIZE_LIMIT`].
    total_bytes: u64,
}

const LIMITS: Limits = Limits {
    line_bytes: LINE_LENGTH_LIMIT,
    total_bytes: DATA_SIZE_LIMIT,
};

/// Reads a LAMMPS data file (plain or `.gz`).
pub fn read_data(path: &Path) -> Result<DataBed, DataError> {
    let file = std::fs::File::open(path).map_err(|source| DataError::Io {
        path: path.to_owned(),
        source,
    })?;
    read_data_from(file, path)
}

/// [`read_data`] for a data file read from `reader`: `path` names it in errors
/// and, when it ends in `.gz`, says that the bytes are gzip-compressed. At most
/// [`DATA_SIZE_LIMIT`] bytes (decompressed) in lines of at most
/// [`LINE_LENGTH_LIMIT`] bytes are read.
pub fn read_data_from(reader: impl Read, path: &Path) -> Result<DataBed, DataError> {
    parse_data(reader, path, LIMITS)
}

/// Why [`next_line`] stopped.
enum LineFault {
    /// The reader failed (a damaged `.gz` stream, say).
    Io(std::io::Error),
    /// A limit was reached: what it is.
    Limit(String),
}

/// The next line of `reader` into `line` (without its `\n` or `\r\n`); false at
/// the end. `read` counts the bytes read so far, against `limits`.
fn next_line(
    reader: &mut impl BufRead,
    line: &mut Vec<u8>,
    read: &mut u64,
    limits: Limits,
) -> Result<bool, LineFault> {
    line.clear();
    // One byte more than a line may have: a line that fills it is too long.
    let most = limits.line_bytes as u64 + 1;
    let n = reader
        .take(most)
        .read_until(b'\n', line)
        .map_err(LineFault::Io)?;
    *read += n as u64;
    if *read > limits.total_bytes {
        return Err(LineFault::Limit(format!(
            "more than {} bytes (the limit for a data file)",
            limits.total_bytes
        )));
    }
    if n == 0 {
        return Ok(false);
    }
    if line.last() == Some(&b'\n') {
        line.pop();
        if line.last() == Some(&b'\r') {
            line.pop();
        }
    } else if n as u64 == most {
        return Err(LineFault::Limit(format!(
            "a line longer than {} bytes (the limit for a data file)",
            limits.line_bytes
        )));
    }
    Ok(true)
}

fn parse_data(reader: impl Read, path: &Path, limits: Limits) -> Result<DataBed, DataError> {
    let reader: Box<dyn Read + '_> = if path.extension().is_some_and(|e| e == "gz") {
        Box::new(flate2::read::GzDecoder::new(reader))
    } else {
        Box::new(reader)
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
    let mut reader = BufReader::new(reader);
    let (mut raw, mut read) = (Vec::new(), 0u64);
    for index in 0.. {
        let number = index + 1;
        match next_line(&mut reader, &mut raw, &mut read, limits) {
            Ok(true) => {}
            Ok(false) => break,
            Err(LineFault::Io(source)) => {
                return Err(DataError::Io {
                    path: path.to_owned(),
                    source,
                })
            }
            Err(LineFault::Limit(reason)) => return Err(bad(number, reason)),
        }
        let line = std::str::from_utf8(&raw).map_err(|e| bad(number, format!("not UTF-8: {e}")))?;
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
                if !(lo.is_finite() && hi.is_finite()) {
                    return Err(bad(number, format!("box bounds {lo} {hi} must be finite")));
                }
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
        if !x.iter().all(|c| c.is_finite()) {
            return Err(bad(0, format!("atom {id}: position {x:?} must be finite")));
        }
        particles.push(x, diameter / 2.0, density);
        let mass = particles.mass[k];
        if !(mass.is_finite() && mass > 0.0) {
            return Err(bad(
                0,
                format!("atom {id}: diameter {diameter} m and density {density} kg/m³ give a mass of {mass} kg"),
            ));
        }
        if let Ok(at) = velocities.binary_search_by_key(&id, |v| v.0) {
            let (_, v, w) = velocities[at];
            if !v.iter().chain(w.iter()).all(|c| c.is_finite()) {
                return Err(bad(
                    0,
                    format!("atom {id}: velocity {v:?}, {w:?} must be finite"),
                ));
            }
            particles.velocity[k] = v;
            particles.angular_velocity[k] = w;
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
        for (from, to, says) in [
            ("0.0030 0.0055", "nan 0.0055", "position"),
            ("0 0.2 xlo", "0 inf xlo", "box bounds"),
            ("1 0.001 0 0", "1 0.001 nan 0", "velocity"),
            ("1 1 0.006 2600", "1 1 1e200 2600", "mass of inf"),
        ] {
            let text = SAMPLE.replace(from, to);
            let err = read_data_from(text.as_bytes(), Path::new("x.data"))
                .expect_err("refused")
                .to_string();
            assert!(err.contains(says), "{to}: {err}");
        }
    }

    #[test]
    fn bytes_read_the_same_as_the_file() {
        let from_file = read_data(&write("same.data", SAMPLE)).expect("file");
        let from_bytes = read_data_from(SAMPLE.as_bytes(), Path::new("same.data")).expect("bytes");
        assert_eq!(from_bytes, from_file);
        let crlf = SAMPLE.replace('\n', "\r\n");
        let from_crlf = read_data_from(crlf.as_bytes(), Path::new("crlf.data")).expect("crlf");
        assert_eq!(from_crlf, from_file);
    }

    #[test]
    fn a_line_past_the_limit_is_refused_naming_it() {
        let long = format!("{SAMPLE}# {}\n", "x".repeat(LINE_LENGTH_LIMIT));
        let err = read_data_from(long.as_bytes(), Path::new("long.data"))
            .expect_err("refused")
            .to_string();
        assert!(
            err.contains(&format!("longer than {LINE_LENGTH_LIMIT} bytes")),
            "{err}"
        );
        // A line just at the limit is read, also as the last line without a newline.
        let at = format!("{SAMPLE}#{}", "x".repeat(LINE_LENGTH_LIMIT - 1));
        read_data_from(at.as_bytes(), Path::new("at.data")).expect("at the limit");
        // An endless line (no newline at all) stops at the limit.
        let endless = std::io::repeat(b'7');
        let err = read_data_from(endless, Path::new("endless.data"))
            .expect_err("refused")
            .to_string();
        assert!(err.contains("endless.data:1: a line longer"), "{err}");
    }

    #[test]
    fn a_gzip_bomb_stops_at_the_size_limit() {
        use std::io::Write;
        let limits = Limits {
            line_bytes: 100,
            total_bytes: 1 << 20,
        };
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
        gz.write_all(SAMPLE.as_bytes()).expect("write");
        for _ in 0..(4 << 20) / 64 {
            gz.write_all(&[b'\n'; 64]).expect("write");
        }
        let bomb = gz.finish().expect("finish");
        assert!(bomb.len() < 64 << 10, "{} bytes", bomb.len());
        let err = parse_data(&bomb[..], Path::new("bomb.data.gz"), limits)
            .expect_err("refused")
            .to_string();
        assert!(
            err.contains(&format!("more than {} bytes", 1 << 20)),
            "{err}"
        );
        // The same stream under the real limit reads (4 MiB of blank lines).
        read_data_from(&bomb[..], Path::new("bomb.data.gz")).expect("under the real limit");
    }
}
