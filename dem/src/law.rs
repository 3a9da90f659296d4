//! Hertz–Mindlin contact laws with tangential history and a Coulomb limit, in
//! two parameterisations (SI units throughout):
//!
//! * **Chrono::Gpu's** (the thesis's JSON scene files):
//!   `F_n = √(δ/R)·(K_n δ − Γ_n m_eff v_n)`,
//!   `F_t = √(δ/R)·(−K_t δ_t − Γ_t m_eff v_t)`, with `K` in N/m (the JSON's
//!   g/s² × 1e-3), `Γ` in 1/s and `R` the sphere radius (Chrono's
//!   `penetration / sphereRadius`, not the pair's effective radius);
//! * **material** (E, ν, restitution e with Tsuji damping), as LIGGGHTS
//!   `hertz tangential history` and LAMMPS `pair granular hertz/material …
//!   damping tsuji`: `k_n = 4/3 E* √(R* δ)`, `k_t = 8 G* √(R* δ)`,
//!   `γ = −2 √(5/6) β √(S m*)`, `β = ln e / √(ln² e + π²)`.
//!
//! In both the tangential spring `δ_t` is the contact's history: it
//! accumulates the tangential relative displacement and is rescaled when the
//! force reaches `μ |F_n|` (sliding).

use nalgebra::Vector3;

/// Which contact law, and its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "law", deny_unknown_fields))]
pub enum ContactLaw {
    /// Chrono::Gpu's mass-scaled Hertzian law, as the thesis's JSON files:
    /// `F_n = √(δ/r)(K_n δ − Γ_n m_eff v_n)`, the tangential spring alike.
    #[cfg_attr(feature = "serde", serde(rename = "chrono"))]
    Chrono {
        /// `K_n`, N/m (the JSON's `normalStiffS2S` in g/s² × 1e-3).
        normal_stiffness_n_per_m: f64,
        /// `Γ_n`, 1/s (the JSON's `normalDampS2S`, already 1/s).
        normal_damping_per_s: f64,
        /// `K_t`, N/m (`tangentStiffS2S` × 1e-3).
        tangential_stiffness_n_per_m: f64,
        /// `Γ_t`, 1/s (`tangentDampS2S`).
        tangential_damping_per_s: f64,
        /// Coulomb friction coefficient (`static_friction_coeffS2S`).
        friction: f64,
        /// Whether the normal force may pull: Chrono::Gpu (2020) does not cut
        /// it at zero, so a separating contact whose damping exceeds its
        /// spring attracts, and the Coulomb limit is `μ |F_n|`; `false` (the
        /// default) cuts it at zero.
        #[cfg_attr(feature = "serde", serde(default))]
        normal_force_may_pull: bool,
    },
    /// Hertz–Mindlin from material constants with Tsuji damping (LIGGGHTS
    /// `hertz tangential history`, LAMMPS `pair granular hertz/material`).
    #[cfg_attr(feature = "serde", serde(rename = "material"))]
    Material {
        /// Young's modulus, Pa.
        youngs_modulus_pa: f64,
        /// Poisson's ratio.
        poisson_ratio: f64,
        /// Coefficient of restitution, (0, 1].
        restitution: f64,
        /// Coulomb friction coefficient.
        friction: f64,
        /// What the Coulomb limit caps (default: the spring, as LIGGGHTS).
        #[cfg_attr(feature = "serde", serde(default))]
        coulomb_cap: CoulombCap,
    },
}

/// What the Coulomb limit `μ |F_n|` of the material law caps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum CoulombCap {
    /// The whole tangential force, spring and damping together, the spring
    /// then set to match (Chrono's form, which the `chrono` law always
    /// uses, and LAMMPS `gran/*/history`'s). Where the damping alone exceeds the limit (fast slip, a coarse
    /// step) that spring points along the slip: on the peer kit's bed at its
    /// 5e-5 s (0.6 Rayleigh times) it gave a bed 38 % weaker than LIGGGHTS's;
    /// at 2.5e-5 s the two agree (`docs/VALIDATION.md`).
    Total,
    /// The spring alone, as LIGGGHTS's `tangential history`: a sticking
    /// contact adds its damping on top (its total may exceed the limit), a
    /// sliding one has no damping.
    #[default]
    Spring,
}

impl ContactLaw {
    /// The glass beads of the peer DEM benchmark kit (its `params.lmp`):
    /// E = 1e8 Pa, ν = 0.25, e = 0.7, μ = 0.385.
    pub const BENCH_KIT: ContactLaw = ContactLaw::Material {
        youngs_modulus_pa: 1e8,
        poisson_ratio: 0.25,
        restitution: 0.7,
        friction: 0.385,
        coulomb_cap: CoulombCap::Spring,
    };

    /// Coulomb friction coefficient.
    pub fn friction(&self) -> f64 {
        match *self {
            Self::Chrono { friction, .. } | Self::Material { friction, .. } => friction,
        }
    }

    /// Whether its normal force may pull (Chrono's unclamped form).
    pub fn normal_force_may_pull(&self) -> bool {
        matches!(
            *self,
            Self::Chrono {
                normal_force_may_pull: true,
                ..
            }
        )
    }

    /// This law with Coulomb friction coefficient `friction` instead.
    pub fn with_friction(mut self, friction: f64) -> Self {
        match &mut self {
            Self::Chrono { friction: mu, .. } | Self::Material { friction: mu, .. } => {
                *mu = friction
            }
        }
        self
    }
}

impl Default for ContactLaw {
    /// The bench kit's glass beads.
    fn default() -> Self {
        Self::BENCH_KIT
    }
}

/// What a contact's force depends on besides the law: the pair's effective
/// radius and mass (`R/2`, `m/2` for two equal spheres; `R`, `m` for a sphere
/// on a wall), and the radius Chrono's law scales with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPair {
    /// Effective radius `R*`, m.
    pub radius_m: f64,
    /// Effective mass `m*`, kg.
    pub mass_kg: f64,
    /// The sphere radius `R` of Chrono's `√(δ/R)`, m: the sphere's for a wall
    /// contact, `2 r_i r_j / (r_i + r_j)` (the common radius of equal spheres,
    /// symmetric in the pair) for two spheres.
    pub sphere_radius_m: f64,
}

impl ContactPair {
    /// Two spheres (for two equal ones, simply half the radius and mass).
    pub fn spheres(r_i: f64, m_i: f64, r_j: f64, m_j: f64) -> Self {
        let (radius_m, mass_kg) = if r_i == r_j && m_i == m_j {
            (0.5 * r_i, 0.5 * m_i)
        } else {
            (r_i * r_j / (r_i + r_j), m_i * m_j / (m_i + m_j))
        };
        Self {
            radius_m,
            mass_kg,
            sphere_radius_m: 2.0 * radius_m,
        }
    }

    /// A sphere of mass `m` on a body of mass `mass_kg` (`None`: a wall, whose
    /// mass does not count: `m* = m`).
    pub fn body(r: f64, m: f64, mass_kg: Option<f64>) -> Self {
        let mut pair = Self::wall(r, m);
        if let Some(big) = mass_kg {
            pair.mass_kg = m * big / (m + big);
        }
        pair
    }

    /// A sphere on a wall.
    pub fn wall(r: f64, m: f64) -> Self {
        Self {
            radius_m: r,
            mass_kg: m,
            sphere_radius_m: r,
        }
    }
}

/// The force of one contact on the first body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactResult {
    /// Normal force, N (positive: repulsive; negative, attractive, only
    /// where the law's normal force may pull).
    pub normal_n: f64,
    /// Tangential force, N (in the tangent plane).
    pub tangential_n: Vector3<f64>,
    /// Whether the Coulomb limit capped the tangential force.
    pub sliding: bool,
}

/// The forms of [`PreparedLaw`], each compiled apart into the engine's pair
/// loop (so that a loop of SIMD lanes works out one form only, not all of
/// them side by side).
pub(crate) mod form {
    /// Chrono's law, the normal force cut at zero.
    pub const CHRONO: u8 = 0;
    /// Chrono's law, the normal force free to pull.
    pub const CHRONO_PULLING: u8 = 1;
    /// The material law, the Coulomb limit on the spring ([`super::CoulombCap::Spring`]).
    pub const MATERIAL_SPRING_CAP: u8 = 2;
    /// The material law, the Coulomb limit on the whole force ([`super::CoulombCap::Total`]).
    pub const MATERIAL_TOTAL_CAP: u8 = 3;
    /// Whichever form the law has, picked at run time.
    pub const ANY: u8 = u8::MAX;
}

/// A contact law with the constants that do not depend on the contact worked
/// out once (from E*, G* and the damping factor of e), for the step's inner loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedLaw {
    /// Its form, one of [`form`]'s.
    form: u8,
    /// Material: `k_n = normal_stiffness √(R* δ)`, with `4/3 E*`; Chrono: `K_n`.
    normal_stiffness: f64,
    /// Material: `S_n = normal_s √(R* δ)`, with `2 E*`; Chrono: `Γ_n`.
    normal_s: f64,
    /// Material: `k_t = S_t = tangential_stiffness √(R* δ)`, with `8 G*`; Chrono: `K_t`.
    tangential_stiffness: f64,
    /// Material: `−2 √(5/6) β`; Chrono: `Γ_t`.
    damping_factor: f64,
    /// Material: `γ_t / γ_n = √(S_t / S_n) = √(4 G* / E*)`.
    damping_ratio: f64,
    /// Coulomb friction coefficient.
    friction: f64,
}

impl PreparedLaw {
    /// Prepares `law`.
    pub fn new(law: ContactLaw) -> Self {
        match law {
            ContactLaw::Material {
                youngs_modulus_pa,
                poisson_ratio: nu,
                restitution,
                friction,
                coulomb_cap,
            } => {
                let ln_e = restitution.ln();
                let beta = ln_e / (ln_e * ln_e + std::f64::consts::PI.powi(2)).sqrt();
                let e_star = youngs_modulus_pa / (2.0 * (1.0 - nu * nu));
                let g_star = youngs_modulus_pa / (4.0 * (2.0 - nu) * (1.0 + nu));
                Self {
                    form: match coulomb_cap {
                        CoulombCap::Spring => form::MATERIAL_SPRING_CAP,
                        CoulombCap::Total => form::MATERIAL_TOTAL_CAP,
                    },
                    normal_stiffness: 4.0 / 3.0 * e_star,
                    normal_s: 2.0 * e_star,
                    tangential_stiffness: 8.0 * g_star,
                    damping_factor: -2.0 * (5.0f64 / 6.0).sqrt() * beta,
                    damping_ratio: if e_star > 0.0 {
                        (4.0 * g_star / e_star).sqrt()
                    } else {
                        0.0
                    },
                    friction,
                }
            }
            ContactLaw::Chrono {
                normal_stiffness_n_per_m,
                normal_damping_per_s,
                tangential_stiffness_n_per_m,
                tangential_damping_per_s,
                friction,
                normal_force_may_pull,
            } => Self {
                form: if normal_force_may_pull {
                    form::CHRONO_PULLING
                } else {
                    form::CHRONO
                },
                normal_stiffness: normal_stiffness_n_per_m,
                normal_s: normal_damping_per_s,
                tangential_stiffness: tangential_stiffness_n_per_m,
                damping_factor: tangential_damping_per_s,
                damping_ratio: 0.0,
                friction,
            },
        }
    }

    /// Its form, one of [`form`]'s.
    pub(crate) fn form(&self) -> u8 {
        self.form
    }

    /// The contact force for overlap `overlap_m` (> 0), normal approach speed
    /// `approach_mps` (> 0 when closing), tangential relative velocity
    /// `slip_mps` (of the first body's contact point relative to the second's,
    /// in the tangent plane); advances the tangential spring `history` by `dt`.
    pub fn force(
        &self,
        pair: ContactPair,
        overlap_m: f64,
        approach_mps: f64,
        slip_mps: Vector3<f64>,
        history: &mut Vector3<f64>,
        dt: f64,
    ) -> ContactResult {
        let contact = (pair, overlap_m, approach_mps, slip_mps);
        match self.form {
            form::CHRONO => self.force_as::<{ form::CHRONO }>(contact, history, dt),
            form::CHRONO_PULLING => self.force_as::<{ form::CHRONO_PULLING }>(contact, history, dt),
            form::MATERIAL_SPRING_CAP => {
                self.force_as::<{ form::MATERIAL_SPRING_CAP }>(contact, history, dt)
            }
            _ => self.force_as::<{ form::MATERIAL_TOTAL_CAP }>(contact, history, dt),
        }
    }

    /// [`PreparedLaw::force`] of a law of form `FORM` (its own or
    /// [`form::ANY`]; another's gives a meaningless result), of `(pair,
    /// overlap, approach, slip)`.
    /// Inlined into the loop over the spheres' wall and intruder contacts
    /// (a call passed the pair and the result through memory).
    #[inline(always)]
    pub(crate) fn force_as<const FORM: u8>(
        &self,
        contact: (ContactPair, f64, f64, Vector3<f64>),
        history: &mut Vector3<f64>,
        dt: f64,
    ) -> ContactResult {
        if FORM == form::ANY {
            let (pair, overlap_m, approach_mps, slip_mps) = contact;
            return self.force(pair, overlap_m, approach_mps, slip_mps, history, dt);
        }
        let (pair, overlap_m, approach_mps, slip_mps) = contact;
        let coefficients = self.advance::<FORM>(pair, overlap_m, slip_mps, history, dt);
        self.force_with::<FORM>(coefficients, (overlap_m, approach_mps, slip_mps), history)
    }

    /// The first half of [`PreparedLaw::force_as`] (of a law of form `FORM`,
    /// its own, not [`form::ANY`]): advances the tangential spring `history`
    /// by the slip `slip_mps` over `dt`, and gives the coefficients at
    /// overlap `overlap_m`.
    #[inline(always)]
    pub(crate) fn advance<const FORM: u8>(
        &self,
        pair: ContactPair,
        overlap_m: f64,
        slip_mps: Vector3<f64>,
        history: &mut Vector3<f64>,
        dt: f64,
    ) -> Coefficients {
        *history += slip_mps * dt;
        self.coefficients::<FORM>(pair, overlap_m)
    }

    /// The second half of [`PreparedLaw::force_as`] (likewise of its own
    /// form): the force of `motion` (overlap, approach, slip) with
    /// `coefficients`, the spring `history` (advanced) cut back where it
    /// slides.
    #[inline(always)]
    pub(crate) fn force_with<const FORM: u8>(
        &self,
        coefficients: Coefficients,
        motion: (f64, f64, Vector3<f64>),
        history: &mut Vector3<f64>,
    ) -> ContactResult {
        let trial = self.trial::<FORM>(coefficients, motion, history);
        let sliding = trial.slides();
        let tangential_n = if sliding {
            Self::slid::<FORM>(&trial, coefficients, motion.2, history)
        } else {
            trial.tangential
        };
        ContactResult {
            normal_n: trial.normal,
            tangential_n,
            sliding,
        }
    }

    /// The force of `(overlap, approach, slip)` with `coefficients` and the
    /// spring `history` (advanced) as if the contact sticks, and whether it
    /// does (a law of form `FORM`, its own).
    #[inline(always)]
    pub(crate) fn trial<const FORM: u8>(
        &self,
        coefficients: Coefficients,
        (overlap_m, approach_mps, slip_mps): (f64, f64, Vector3<f64>),
        history: &Vector3<f64>,
    ) -> Trial {
        let Coefficients { kn, gn, kt, gt } = coefficients;
        let spring_and_damping = kn * overlap_m + gn * approach_mps;
        let (normal, limit) = if FORM == form::CHRONO_PULLING {
            let pull = spring_and_damping;
            (pull, self.friction * pull.abs())
        } else {
            let push = spring_and_damping.max(0.0);
            (push, self.friction * push)
        };
        let spring = -kt * *history;
        let tangential = spring - gt * slip_mps;
        Trial {
            normal,
            limit,
            tangential,
            // The spring cap limits the spring alone (a sticking contact
            // adds its damping), the other the whole force.
            capped_squared: if FORM == form::MATERIAL_SPRING_CAP {
                spring.norm_squared()
            } else {
                tangential.norm_squared()
            },
        }
    }

    /// The tangential force of a contact that slides (`trial.slides()`,
    /// with the `coefficients` and slip `slip_mps` the trial had), the
    /// spring `history` cut back to match.
    #[inline(always)]
    pub(crate) fn slid<const FORM: u8>(
        trial: &Trial,
        coefficients: Coefficients,
        slip_mps: Vector3<f64>,
        history: &mut Vector3<f64>,
    ) -> Vector3<f64> {
        let Coefficients { kt, gt, .. } = coefficients;
        // Past the limit what it caps is not zero.
        let scale = trial.limit / trial.capped_squared.sqrt();
        if FORM == form::MATERIAL_SPRING_CAP {
            // The spring is cut back to the limit and slides without damping.
            let spring = -kt * *history;
            *history *= scale;
            spring * scale
        } else {
            // The whole force is capped, the spring kept consistent with it.
            let tangential = trial.tangential * scale;
            *history = if kt > 0.0 {
                (tangential + gt * slip_mps) * (-1.0 / kt)
            } else {
                Vector3::zeros()
            };
            tangential
        }
    }

    /// The coefficients at this overlap.
    #[inline(always)]
    fn coefficients<const FORM: u8>(&self, pair: ContactPair, overlap_m: f64) -> Coefficients {
        if FORM == form::CHRONO || FORM == form::CHRONO_PULLING {
            let scale = (overlap_m / pair.sphere_radius_m).sqrt();
            Coefficients {
                kn: scale * self.normal_stiffness,
                gn: scale * self.normal_s * pair.mass_kg,
                kt: scale * self.tangential_stiffness,
                gt: scale * self.damping_factor * pair.mass_kg,
            }
        } else {
            let root = (pair.radius_m * overlap_m).sqrt();
            let gn = self.damping_factor * (self.normal_s * root * pair.mass_kg).sqrt();
            Coefficients {
                kn: self.normal_stiffness * root,
                gn,
                kt: self.tangential_stiffness * root,
                gt: gn * self.damping_ratio,
            }
        }
    }
}

/// A contact's coefficients at its overlap: `F_n = k_n δ + γ_n v_approach`,
/// `F_t = −k_t δ_t − γ_t v_t`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Coefficients {
    /// `k_n`, N/m.
    pub kn: f64,
    /// `γ_n`, N s/m.
    pub gn: f64,
    /// `k_t`, N/m.
    pub kt: f64,
    /// `γ_t`, N s/m.
    pub gt: f64,
}

/// A contact's force as if it sticks (see [`PreparedLaw::trial`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Trial {
    /// The normal force, N.
    pub normal: f64,
    /// The Coulomb limit `μ |F_n|`, N.
    pub limit: f64,
    /// The tangential force of a contact that sticks (with the whole force
    /// capped, also what the limit caps), N.
    pub tangential: Vector3<f64>,
    /// The squared size of what the limit caps (the spring's force, or the
    /// whole tangential force, as the law's form says), N².
    pub capped_squared: f64,
}

impl Trial {
    /// Whether the contact slides: what the limit caps is past it
    /// (compared squared: the square root only for a sliding contact).
    #[inline(always)]
    pub(crate) fn slides(&self) -> bool {
        self.capped_squared > self.limit * self.limit
    }
}

#[cfg(test)]
mod tests;
