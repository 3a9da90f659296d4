//! The plate-intrusion experiment of thesis Chapter 2: a rigid plate at attack
//! angle β driven at constant velocity along intrusion angle γ into a settled
//! bed, the grains' force on it averaged over sample windows, and α_x, α_z
//! extracted as the thesis's tables were: stress = force / plate area, the
//! surface is the plate centre's height at the first `F_z` ≥ a threshold (of a
//! contact that lasts: one followed by a sample window without force was a
//! stray sphere above the bed, and is counted but not taken), the
//! depth is the surface minus the plate centre's height, α the slope of a
//! linear fit of stress against depth over a depth range.

use crate::intrude_config::{IntrusionSection, PlateSection};
use granhop_dem::DemWorld;
use granhop_dem::StepFault;
use granhop_dem::{Intruder, Motion};
use nalgebra::{Matrix3, Rotation3, Vector3};

/// An intrusion stops, as too deep for the bed, when the plate's lowest point
/// comes this many sphere diameters above the floor.
pub const FLOOR_CLEARANCE_DIAMETERS: f64 = 3.0;

/// One averaged sample of the plate's force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceSample {
    /// Middle of the window, s from the start of the intrusion.
    pub t_s: f64,
    /// Plate centre at the middle of the window, m.
    pub center_m: Vector3<f64>,
    /// Mean force of the grains on the plate over the window, N.
    pub force_n: Vector3<f64>,
    /// Mean torque about the plate centre over the window, N·m.
    pub torque_n_m: Vector3<f64>,
}

/// What the drive reports after each sample window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveProgress {
    /// Depth of the plate centre below the surface, m (`None` before contact).
    pub depth_m: Option<f64>,
    /// The depth at which the run ends, m.
    pub final_depth_m: f64,
    /// Height the plate centre has come down since the start, m.
    pub descent_m: f64,
    /// Expected total descent (to the bed top, then the final depth;
    /// from the surface once met), m.
    pub expected_descent_m: f64,
}

/// A finished intrusion.
#[derive(Clone, Debug, PartialEq)]
pub struct Intrusion {
    /// The samples, one per window.
    pub samples: Vec<ForceSample>,
    /// Height of the plate centre at the first step with `F_z` ≥ the threshold
    /// of the contact that lasted to the end, m.
    pub surface_z_m: f64,
    /// Contacts before that one which a whole sample window without force
    /// followed (a stray sphere above the bed, not its surface).
    pub stray_contacts: u32,
    /// Steps taken.
    pub steps: u64,
}

/// Why an intrusion could not finish.
#[derive(Debug, thiserror::Error)]
pub enum IntrusionError {
    /// A sphere went wrong.
    #[error(transparent)]
    Fault(#[from] StepFault),
    /// The plate came within [`FLOOR_CLEARANCE_DIAMETERS`] sphere diameters of the floor first.
    #[error(
        "the plate reached the floor region (centre at z = {center_z_m:.4} m) before {final_depth_m} m \
         below the surface{}: the bed is too shallow for this run",
        surface_z_m.map_or(" (it never met the surface)".to_owned(), |s| format!(" (surface at z = {s:.4} m)"))
    )]
    TooShallow {
        /// The plate centre's height, m.
        center_z_m: f64,
        /// The depth asked for, m.
        final_depth_m: f64,
        /// The surface, if met.
        surface_z_m: Option<f64>,
    },
    /// The plate's sampled path would take it through a side wall.
    #[error(
        "the plate's path spans x = {from_x_m:.3} … {to_x_m:.3} m, beyond the box's 0 … {box_x_m} m: \
         at this gamma the final depth needs a longer box (lower intrusion.final_depth_m or \
         widen bed.box_size_m)"
    )]
    PathOutsideBox {
        /// The plate's lowest x along the path, m.
        from_x_m: f64,
        /// Its highest x, m.
        to_x_m: f64,
        /// The box's length in x, m.
        box_x_m: f64,
    },
}

/// How far the plate's centre moves in −x over the sampled path: an intrusion
/// from the start gap to the final depth, an extraction from it back up, m.
fn horizontal_run(plate: &PlateSection, intrusion: &IntrusionSection) -> f64 {
    let gamma = intrusion.gamma_deg.to_radians();
    if gamma < 0.0 {
        intrusion.final_depth_m * gamma.cos() / gamma.sin().abs()
    } else {
        (plate.start_gap_m + intrusion.final_depth_m) * gamma.cos() / gamma.sin()
    }
}

/// Where the plate's centre starts in x and y: `plate.center_xy_m`, or by
/// default where its sampled path is centred in the box, m.
fn start_xy(box_size_m: [f64; 3], plate: &PlateSection, intrusion: &IntrusionSection) -> [f64; 2] {
    plate.center_xy_m.unwrap_or([
        (box_size_m[0] + horizontal_run(plate, intrusion)) / 2.0,
        box_size_m[1] / 2.0,
    ])
}

/// Checks, from the config alone (before any bed exists), that the plate's
/// path stays between the side walls in x.
pub fn check_path(
    box_size_m: [f64; 3],
    plate: &PlateSection,
    intrusion: &IntrusionSection,
) -> Result<(), IntrusionError> {
    let beta = intrusion.beta_deg.to_radians();
    let half_x = (beta.cos().abs() * plate.size_m[0] + beta.sin().abs() * plate.size_m[2]) / 2.0;
    let [start, _] = start_xy(box_size_m, plate, intrusion);
    let end = start - horizontal_run(plate, intrusion);
    let from_x_m = start.min(end) - half_x;
    let to_x_m = start.max(end) + half_x;
    if from_x_m < 0.0 || to_x_m > box_size_m[0] {
        return Err(IntrusionError::PathOutsideBox {
            from_x_m,
            to_x_m,
            box_x_m: box_size_m[0],
        });
    }
    Ok(())
}

/// The plate's velocity for intrusion angle γ at `speed`: towards −x and down,
/// `v = speed (−cos γ, 0, −sin γ)` (γ = 90°: straight down). With
/// [`plate_rotation`] these are the conventions of the thesis's α tables
/// (`foot_robot/`): α_x > 0 is a force against the horizontal
/// motion, and at β > 0 the leading edge is raised.
pub fn plate_velocity(intrusion: &IntrusionSection) -> Vector3<f64> {
    let gamma = intrusion.gamma_deg.to_radians();
    intrusion.speed_mps * Vector3::new(-gamma.cos(), 0.0, -gamma.sin())
}

/// The plate's orientation at attack angle β, degrees: turned about y so that
/// its leading (−x) edge rises and its trailing (+x) edge sinks for β > 0.
pub fn plate_rotation(beta_deg: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), beta_deg.to_radians()).into_inner()
}

/// Spheres faster than this are in flight (a stray bounce of settling), not
/// part of the bed's surface, m/s.
pub const RESTING_SPEED_MPS: f64 = 0.01;

/// A rectangle of the floor: x range and y range, m.
pub type FloorRegion = ([f64; 2], [f64; 2]);

/// The top of the bed: the highest sphere top among the spheres at rest
/// (all spheres, if none is) whose centres lie in `region` (anywhere, if
/// none does).
pub fn bed_top_in(world: &DemWorld, region: FloorRegion) -> f64 {
    let p = world.particles();
    let ([x0, x1], [y0, y1]) = region;
    let inside = |i: usize| {
        let c = p.position[i];
        (x0..=x1).contains(&c.x) && (y0..=y1).contains(&c.y)
    };
    let top = |resting: bool, within: bool| {
        (0..p.len())
            .filter(|&i| !resting || p.velocity[i].norm() < RESTING_SPEED_MPS)
            .filter(|&i| !within || inside(i))
            .map(|i| p.position[i].z + p.radius[i])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    [(true, true), (false, true), (true, false)]
        .into_iter()
        .map(|(resting, within)| top(resting, within))
        .find(|t| t.is_finite())
        .unwrap_or_else(|| top(false, false).max(0.0))
}

/// The plate above the bed in `world`: turned about y by β, at
/// `plate.center_xy_m` or by default where its path (start gap plus final
/// depth down, along γ) is centred in the box, its lowest point
/// `plate.start_gap_m` above the highest resting sphere under that path (the
/// bed's edges, heaped against the walls, stand higher than its middle and
/// would only add descent through the air).
pub fn place_plate(
    world: &DemWorld,
    box_size_m: [f64; 3],
    plate: &PlateSection,
    intrusion: &IntrusionSection,
) -> Intruder {
    let rotation = plate_rotation(intrusion.beta_deg);
    let half = Vector3::from(plate.size_m) / 2.0;
    let across = horizontal_run(plate, intrusion);
    let [cx, cy] = start_xy(box_size_m, plate, intrusion);
    // Spheres a diameter beyond the plate's reach along the path count too.
    let margin = 2.0 * world.particles().radius.iter().copied().fold(0.0, f64::max);
    let reach = half.norm() + margin;
    let path_x = [cx.min(cx - across) - reach, cx.max(cx - across) + reach];
    let top = bed_top_in(world, (path_x, [cy - reach, cy + reach]));
    let mut placed = Intruder {
        center: Vector3::new(cx, cy, 0.0),
        rotation,
        half_extents: half,
        motion: Motion::Kinematic {
            velocity: plate_velocity(intrusion),
        },
        force: Vector3::zeros(),
        torque: Vector3::zeros(),
        contact_mass_kg: plate.mass_kg,
    };
    placed.center.z = top + plate.start_gap_m - placed.lowest_z();
    placed
}

/// Drives intruder `plate` of `world` until its centre is
/// `intrusion.final_depth_m` below the surface, averaging its force over windows
/// of `intrusion.sample_interval_s`; `progress` hears after every window. An
/// extraction (γ < 0) first goes straight down to that depth, unsampled, then
/// along γ until the centre is back at the surface.
pub fn drive(
    world: &mut DemWorld,
    plate: usize,
    intrusion: &IntrusionSection,
    progress: &mut dyn FnMut(DriveProgress),
) -> Result<Intrusion, IntrusionError> {
    let dt = world.dt;
    let per_window = ((intrusion.sample_interval_s / dt).round() as u64).max(1);
    let start = world.intruders[plate].center;
    // Grains jammed between the plate and the floor: no longer a bed's response.
    let floor_clearance = FLOOR_CLEARANCE_DIAMETERS
        * 2.0
        * world.particles().radius.iter().copied().fold(0.0, f64::max);
    let extraction = intrusion.gamma_deg < 0.0;
    // The way back up, for the progress of an extraction.
    let rise_path_m = if extraction {
        intrusion.final_depth_m / intrusion.gamma_deg.to_radians().sin().abs()
    } else {
        0.0
    };
    let insertion = Vector3::new(0.0, 0.0, -intrusion.speed_mps);
    world.intruders[plate].motion = Motion::Kinematic {
        velocity: if extraction {
            insertion
        } else {
            plate_velocity(intrusion)
        },
    };
    let under = {
        let body = &world.intruders[plate];
        let reach = body.half_extents.norm();
        let c = body.center;
        ([c.x - reach, c.x + reach], [c.y - reach, c.y + reach])
    };
    let expected_descent_m = (world.intruders[plate].lowest_z() - bed_top_in(world, under))
        .max(0.0)
        + intrusion.final_depth_m;
    let mut surface_z_m: Option<f64> = None;
    // Where an extraction turned, once it has.
    let mut turned_at: Option<Vector3<f64>> = None;
    let mut stray_contacts = 0;
    let mut samples = Vec::new();
    let mut steps = 0u64;
    loop {
        let (mut force, mut torque, mut center) =
            (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        let mut touched = false;
        for _ in 0..per_window {
            world.try_step()?;
            steps += 1;
            let body = &world.intruders[plate];
            let touching = body.force.z >= intrusion.surface_force_n;
            if surface_z_m.is_none() && touching {
                surface_z_m = Some(body.center.z);
            }
            touched |= touching;
            force += body.force;
            torque += body.torque;
            center += body.center;
        }
        if turned_at.is_none() && !touched && surface_z_m.take().is_some() {
            // A whole window without contact: that was a stray sphere, not the bed.
            stray_contacts += 1;
        }
        let n = per_window as f64;
        let center_m = center / n;
        samples.push(ForceSample {
            t_s: (steps as f64 - n / 2.0) * dt,
            center_m,
            force_n: force / n,
            torque_n_m: torque / n,
        });
        let now = world.intruders[plate].center;
        let depth_m = surface_z_m.map(|s| s - now.z);
        let down_m = surface_z_m.map_or(expected_descent_m, |s| {
            start.z - s + intrusion.final_depth_m
        });
        progress(DriveProgress {
            depth_m,
            final_depth_m: intrusion.final_depth_m,
            descent_m: turned_at.map_or(start.z - now.z, |t| start.z - t.z + (now - t).norm()),
            expected_descent_m: down_m + rise_path_m,
        });
        if let (Some(surface), Some(depth)) = (surface_z_m, depth_m) {
            let finished = match (extraction, turned_at) {
                (false, _) => depth >= intrusion.final_depth_m,
                (true, None) => {
                    if depth >= intrusion.final_depth_m {
                        turned_at = Some(now);
                        samples.clear();
                        world.intruders[plate].motion = Motion::Kinematic {
                            velocity: plate_velocity(intrusion),
                        };
                    }
                    false
                }
                (true, Some(_)) => depth <= 0.0,
            };
            if finished {
                return Ok(Intrusion {
                    samples,
                    surface_z_m: surface,
                    stray_contacts,
                    steps,
                });
            }
        }
        if world.intruders[plate].lowest_z() < floor_clearance {
            return Err(IntrusionError::TooShallow {
                center_z_m: now.z,
                final_depth_m: intrusion.final_depth_m,
                surface_z_m,
            });
        }
    }
}

/// A straight-line fit of stress against depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearFit {
    /// Slope, Pa/m (= N/m³; × 1e-6 for N/cm³).
    pub slope: f64,
    /// Stress at zero depth, Pa.
    pub intercept: f64,
    /// Coefficient of determination.
    pub r_squared: f64,
    /// Samples in the fit range.
    pub samples: usize,
}

/// Least squares through `(x, y)`; `None` with fewer than two distinct x.
pub fn fit_line(points: &[(f64, f64)]) -> Option<LinearFit> {
    let n = points.len() as f64;
    let mean_x = points.iter().map(|p| p.0).sum::<f64>() / n;
    let mean_y = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mean_x).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mean_x) * (p.1 - mean_y)).sum();
    let syy: f64 = points.iter().map(|p| (p.1 - mean_y).powi(2)).sum();
    if points.len() < 2 || sxx.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let slope = sxy / sxx;
    let residual = syy - slope * sxy;
    Some(LinearFit {
        slope,
        intercept: mean_y - slope * mean_x,
        r_squared: if syy > 0.0 { 1.0 - residual / syy } else { 1.0 },
        samples: points.len(),
    })
}

/// α_x and α_z of an intrusion: the fits of `F_x / area` and `F_z / area`
/// against depth over `[from, to]` m. `None` if the range holds under two samples.
pub fn fit_alpha(
    intrusion: &Intrusion,
    plate_area_m2: f64,
    [from, to]: [f64; 2],
) -> Option<(LinearFit, LinearFit)> {
    let in_range: Vec<(f64, Vector3<f64>)> = intrusion
        .samples
        .iter()
        .map(|s| {
            (
                intrusion.surface_z_m - s.center_m.z,
                s.force_n / plate_area_m2,
            )
        })
        .filter(|(depth, _)| (from..=to).contains(depth))
        .collect();
    let component = |k: usize| -> Vec<(f64, f64)> {
        in_range.iter().map(|(d, stress)| (*d, stress[k])).collect()
    };
    Some((fit_line(&component(0))?, fit_line(&component(2))?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_is_fitted_exactly_and_noise_lowers_r_squared() {
        let exact: Vec<(f64, f64)> = (0..20).map(|k| (k as f64, 3.0 * k as f64 - 2.0)).collect();
        let fit = fit_line(&exact).expect("fit");
        assert!((fit.slope - 3.0).abs() < 1e-12 && (fit.intercept + 2.0).abs() < 1e-12);
        assert!((fit.r_squared - 1.0).abs() < 1e-12);
        let noisy: Vec<(f64, f64)> = exact
            .iter()
            .enumerate()
            .map(|(k, &(x, y))| (x, y + if k % 2 == 0 { 4.0 } else { -4.0 }))
            .collect();
        let fit = fit_line(&noisy).expect("fit");
        assert!(
            fit.r_squared < 0.99 && fit.r_squared > 0.5,
            "{}",
            fit.r_squared
        );
        assert!(fit_line(&[(1.0, 1.0)]).is_none());
        assert!(fit_line(&[(1.0, 1.0), (1.0, 2.0)]).is_none());
    }

    #[test]
    fn gamma_sets_the_direction_and_beta_turns_the_plate() {
        let mut section = IntrusionSection {
            gamma_deg: 90.0,
            speed_mps: 0.02,
            ..IntrusionSection::default()
        };
        let v = plate_velocity(&section);
        assert!(v.x.abs() < 1e-15 && (v.z + 0.02).abs() < 1e-15);
        section.gamma_deg = 30.0;
        let v = plate_velocity(&section);
        assert!(v.x < 0.0 && v.z < 0.0 && (v.norm() - 0.02).abs() < 1e-15);
        // β = 30°: the +x (trailing) edge sinks, the −x (leading) edge rises.
        let x_axis = plate_rotation(30.0).column(0).into_owned();
        assert!((x_axis.z + 0.5).abs() < 1e-12, "{x_axis}");
        // The plate's up normal then leans towards +x: pressure from below
        // pushes it against the motion (α_x > 0, as in the thesis's tables).
        assert!(plate_rotation(30.0).column(2).x > 0.0);
    }
}
