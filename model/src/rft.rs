//! The resistive-force-theory stress gradients α_z(β, γ), α_x(β, γ) as the
//! Fourier series of thesis Eq. 3.1–3.2, loaded from a coefficient TOML file in
//! the format of `configs/thesis_rft_order2.toml`.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One term of the double Fourier series, for the pair `(m, n)`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FourierTerm {
    /// Index on `2β`.
    pub m: i32,
    /// Index on `γ`.
    pub n: i32,
    /// α_z cosine coefficient, N/cm³.
    #[serde(rename = "A")]
    pub a: f64,
    /// α_z sine coefficient, N/cm³.
    #[serde(rename = "B")]
    pub b: f64,
    /// α_x cosine coefficient, N/cm³.
    #[serde(rename = "C")]
    pub c: f64,
    /// α_x sine coefficient, N/cm³.
    #[serde(rename = "D")]
    pub d: f64,
}

/// A fitted RFT model: `α(β, γ) = Σ A cos(2mβ + nγ) + B sin(2mβ + nγ)`.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RftModel {
    /// Fourier order `N`: `|m|, |n| ≤ N`.
    pub order: u32,
    /// The series terms.
    #[serde(rename = "term")]
    pub terms: Vec<FourierTerm>,
}

/// Why a coefficient file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum RftError {
    /// The file could not be read.
    #[error("cannot read RFT coefficients {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid TOML of the expected shape.
    #[error("invalid RFT coefficients {path}: {source}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parse error, with line and column.
        source: toml::de::Error,
    },
    /// A term is outside the declared order, repeated, or not finite.
    #[error("invalid RFT coefficients {path}: term {index} (m = {m}, n = {n}): {reason}")]
    Term {
        /// The file.
        path: PathBuf,
        /// Position of the term in the file, from 0.
        index: usize,
        /// The term's `m`.
        m: i32,
        /// The term's `n`.
        n: i32,
        /// What is wrong.
        reason: &'static str,
    },
}

impl RftModel {
    /// Reads and checks a coefficient file.
    pub fn load(path: &Path) -> Result<Self, RftError> {
        let text = crate::input_file::read_text(path).map_err(|source| RftError::Read {
            path: path.to_owned(),
            source,
        })?;
        let model: Self = toml::from_str(&text).map_err(|source| RftError::Parse {
            path: path.to_owned(),
            source,
        })?;
        model.check(path)?;
        Ok(model)
    }

    /// The model as a coefficient file, each line of `header` a leading `#` comment.
    pub fn to_toml(&self, header: &str) -> String {
        let comments: String = header.lines().map(|l| format!("# {l}\n")).collect();
        let body = toml::to_string(self).expect("numbers and tables always serialise");
        format!("{comments}{body}")
    }

    fn check(&self, path: &Path) -> Result<(), RftError> {
        let order = self.order as i32;
        let mut seen = std::collections::HashSet::new();
        for (index, t) in self.terms.iter().enumerate() {
            let fail = |reason| RftError::Term {
                path: path.to_owned(),
                index,
                m: t.m,
                n: t.n,
                reason,
            };
            if t.m.abs() > order || t.n.abs() > order {
                return Err(fail("index beyond the declared order"));
            }
            if ![t.a, t.b, t.c, t.d].iter().all(|v| v.is_finite()) {
                return Err(fail("coefficient is not finite"));
            }
            if !seen.insert((t.m, t.n)) {
                return Err(fail("repeated (m, n) pair"));
            }
        }
        Ok(())
    }

    /// Vertical stress gradient α_z in N/cm³ for attack angle `beta` and intrusion
    /// angle `gamma` (radians; γ = π/2 is straight down).
    pub fn alpha_z_n_per_cm3(&self, beta: f64, gamma: f64) -> f64 {
        self.sum(beta, gamma, |t| (t.a, t.b))
    }

    /// Horizontal stress gradient α_x in N/cm³.
    pub fn alpha_x_n_per_cm3(&self, beta: f64, gamma: f64) -> f64 {
        self.sum(beta, gamma, |t| (t.c, t.d))
    }

    fn sum(&self, beta: f64, gamma: f64, coeffs: impl Fn(&FourierTerm) -> (f64, f64)) -> f64 {
        self.terms
            .iter()
            .map(|t| {
                let (cos_c, sin_c) = coeffs(t);
                let phase = 2.0 * f64::from(t.m) * beta + f64::from(t.n) * gamma;
                cos_c * phase.cos() + sin_c * phase.sin()
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn thesis_table() -> RftModel {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/thesis_rft_order2.toml");
        RftModel::load(&path).expect("thesis table loads")
    }

    #[test]
    fn thesis_table_reproduces_the_checks_in_its_header() {
        let m = thesis_table();
        let half_pi = std::f64::consts::FRAC_PI_2;
        assert!((m.alpha_z_n_per_cm3(0.0, half_pi) - 0.2962).abs() < 5e-5);
        assert!((m.alpha_x_n_per_cm3(0.0, half_pi) - 0.0289).abs() < 5e-5);
        assert!((m.alpha_z_n_per_cm3(std::f64::consts::FRAC_PI_6, half_pi) - 0.1848).abs() < 5e-5);
    }

    #[test]
    fn bad_files_name_the_problem() {
        let dir = std::env::temp_dir().join(format!("granhop-rft-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp");
        let write = |name: &str, text: &str| {
            let p = dir.join(name);
            std::fs::write(&p, text).expect("write");
            p
        };
        let beyond = write(
            "beyond.toml",
            "order = 1\n[[term]]\nm = 2\nn = 0\nA = 1\nB = 0\nC = 0\nD = 0\n",
        );
        let err = RftModel::load(&beyond)
            .expect_err("beyond order")
            .to_string();
        assert!(
            err.contains("beyond the declared order") && err.contains("m = 2"),
            "{err}"
        );
        let unknown = write("unknown.toml", "order = 1\nfoo = 3\n");
        let err = RftModel::load(&unknown)
            .expect_err("unknown key")
            .to_string();
        assert!(err.contains("foo"), "{err}");
        let missing = RftModel::load(&dir.join("absent.toml"))
            .expect_err("absent")
            .to_string();
        assert!(missing.contains("absent.toml"), "{missing}");
    }
}
