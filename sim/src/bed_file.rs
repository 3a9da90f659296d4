//! A settled bed read from `bed.data_file` (a LAMMPS data file, e.g. the peer
//! benchmark kit's beds) instead of filled and settled: the file's spheres,
//! checked against what the config's `[bed]` says about them, so that a
//! mismatch is an error naming the field rather than a different scene.

use granhop_config::BedSection;
use granhop_dem::{read_data, DataBed, Particles};
use std::path::Path;

/// Why a data file does not give the config's bed.
#[derive(Debug, thiserror::Error)]
#[error("invalid config: {field} = {value}: {reason}")]
pub struct BedFileError {
    /// The config field at fault (`bed.data_file` for an unreadable file).
    pub field: &'static str,
    /// Its value in the config.
    pub value: String,
    /// What the file says instead.
    pub reason: String,
}

/// Relative tolerance of the comparisons between the file and the config: a
/// data file prints 16 significant digits.
const TOLERANCE: f64 = 1e-9;

/// Whether `a` and `b` differ beyond [`TOLERANCE`] (a NaN always differs).
fn differs(a: f64, b: f64) -> bool {
    let d = (a - b).abs();
    d.is_nan() || d > TOLERANCE * a.abs().max(b.abs())
}

/// The spheres of `path`, after checking that the file's box and spheres are
/// the section's: the box's corner at the origin, its edges `box_size_m`, and
/// `spheres` spheres, each of `sphere_radius_m` and
/// `sphere_density_kg_per_m3`, settled (kinetic energy per sphere at most
/// `settled_kinetic_energy_j`).
pub fn bed_from_file(bed: &BedSection, path: &Path) -> Result<Particles, BedFileError> {
    let data = read_data(path).map_err(|e| BedFileError {
        field: "bed.data_file",
        value: path.display().to_string(),
        reason: e.to_string(),
    })?;
    check_against(bed, &data, path)?;
    Ok(data.particles)
}

fn check_against(bed: &BedSection, data: &DataBed, path: &Path) -> Result<(), BedFileError> {
    let file = path.display();
    if data.lower != nalgebra::Vector3::zeros() {
        return Err(BedFileError {
            field: "bed.data_file",
            value: file.to_string(),
            reason: format!(
                "its box starts at ({}, {}, {}); granhop's box has its corner at the origin \
                 (shift the file's coordinates)",
                data.lower.x, data.lower.y, data.lower.z
            ),
        });
    }
    const BOX: [&str; 3] = [
        "bed.box_size_m[0]",
        "bed.box_size_m[1]",
        "bed.box_size_m[2]",
    ];
    for (axis, field) in BOX.into_iter().enumerate() {
        if differs(bed.box_size_m[axis], data.upper[axis]) {
            return Err(BedFileError {
                field,
                value: bed.box_size_m[axis].to_string(),
                reason: format!("{file}'s box edge is {} m", data.upper[axis]),
            });
        }
    }
    let p = &data.particles;
    if p.len() != bed.spheres as usize {
        return Err(BedFileError {
            field: "bed.spheres",
            value: bed.spheres.to_string(),
            reason: format!("{file} holds {} spheres", p.len()),
        });
    }
    let r = bed.sphere_radius_m;
    let mass = bed.sphere_density_kg_per_m3 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    if let Some(i) = (0..p.len()).find(|&i| differs(p.radius[i], r)) {
        return Err(BedFileError {
            field: "bed.sphere_radius_m",
            value: r.to_string(),
            reason: format!(
                "sphere {} (in increasing atom id) of {file} has radius {} m",
                i + 1,
                p.radius[i]
            ),
        });
    }
    if let Some(i) = (0..p.len()).find(|&i| differs(p.mass[i], mass)) {
        let density = p.mass[i] / (4.0 / 3.0 * std::f64::consts::PI * r.powi(3));
        return Err(BedFileError {
            field: "bed.sphere_density_kg_per_m3",
            value: bed.sphere_density_kg_per_m3.to_string(),
            reason: format!(
                "sphere {} (in increasing atom id) of {file} has density {density} kg/m³",
                i + 1
            ),
        });
    }
    let energy_j = p.kinetic_energy() / p.len().max(1) as f64;
    if energy_j > bed.settled_kinetic_energy_j {
        return Err(BedFileError {
            field: "bed.data_file",
            value: file.to_string(),
            reason: format!(
                "its spheres are still moving ({energy_j:.2e} J of kinetic energy per sphere, \
                 above bed.settled_kinetic_energy_j = {:e}): not a settled bed",
                bed.settled_kinetic_energy_j
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-sphere data file in a 0.1 m cube, radius 3 mm, 2600 kg/m³.
    fn two_spheres(dir: &Path, lower: f64) -> std::path::PathBuf {
        let path = dir.join("two.data");
        let text = format!(
            "LAMMPS data file\n\n2 atoms\n1 atom types\n\n\
             {lower} 0.1 xlo xhi\n0 0.1 ylo yhi\n0 0.1 zlo zhi\n\nAtoms # sphere\n\n\
             1 1 0.006 2600 0.05 0.05 0.003 0 0 0\n\
             2 1 0.006 2600 0.02 0.05 0.003 0 0 0\n\n\
             Velocities\n\n1 0 0 0.001 0 0 0\n2 0 0 0 0 0 0\n"
        );
        std::fs::write(&path, text).expect("writes");
        path
    }

    fn section() -> BedSection {
        BedSection {
            box_size_m: [0.1, 0.1, 0.1],
            sphere_radius_m: 0.003,
            sphere_density_kg_per_m3: 2600.0,
            spheres: 2,
            ..BedSection::default()
        }
    }

    #[test]
    fn a_matching_file_gives_its_spheres_with_their_velocities() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = two_spheres(dir.path(), 0.0);
        let p = bed_from_file(&section(), &path).expect("matches");
        assert_eq!(p.len(), 2);
        assert_eq!(p.position[1].x, 0.02);
        assert_eq!(p.velocity[0].z, 0.001);
    }

    #[test]
    fn each_mismatch_names_its_field_and_what_the_file_says() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = two_spheres(dir.path(), 0.0);
        let refused = |bed: BedSection| bed_from_file(&bed, &path).expect_err("refused");
        let cases = [
            (
                BedSection {
                    box_size_m: [0.1, 0.2, 0.1],
                    ..section()
                },
                "bed.box_size_m[1]",
                "box edge is 0.1 m",
            ),
            (
                BedSection {
                    spheres: 3,
                    ..section()
                },
                "bed.spheres",
                "holds 2 spheres",
            ),
            (
                BedSection {
                    sphere_radius_m: 0.0032,
                    ..section()
                },
                "bed.sphere_radius_m",
                "has radius 0.003 m",
            ),
            (
                BedSection {
                    sphere_density_kg_per_m3: 2500.0,
                    ..section()
                },
                "bed.sphere_density_kg_per_m3",
                "has density",
            ),
        ];
        for (bed, field, says) in cases {
            let e = refused(bed);
            assert_eq!(e.field, field);
            assert!(e.reason.contains(says), "{e}");
        }
        let shifted = two_spheres(dir.path(), -0.01);
        let e = bed_from_file(&section(), &shifted).expect_err("corner");
        assert_eq!(e.field, "bed.data_file");
        assert!(e.reason.contains("corner at the origin"), "{e}");
        let missing = bed_from_file(&section(), &dir.path().join("none.data")).expect_err("gone");
        assert_eq!(e.field, missing.field);
        assert!(missing.reason.contains("cannot read"), "{missing}");
    }
}
