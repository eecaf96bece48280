//! The dispersion configuration (`mecomap dispersion CONFIG`): a nominal MECO point of a saved
//! study, the normal dispersion of the MECO state about it, and what to compute.
//!
//! ```toml
//! study = "../results/paper/drl"    # a study folder (surrogate.json, config.toml), relative to this file
//! samples = 10000                   # dispersed MECO conditions evaluated on the surrogate
//! seed = 2026                       # seeds the draws
//! verify = 12                       # of those, re-solved with the optimal-control problem
//!
//! [nominal]                         # the nominal MECO point
//! velocity_m_s = 1900.0
//! fpa_deg = 50.0
//! altitude_km = 85.0                # DRL studies; RTLS studies name downrange_km
//!
//! [sigma]                           # 1σ of each MECO variable (0 fixes it)
//! velocity_m_s = 25.0
//! fpa_deg = 2.0
//! altitude_km = 1.0
//!
//! # correlation = [[1, 0.5, 0], [0.5, 1, 0], [0, 0, 1]]   # optional, order as above
//!
//! [map]                             # optional: probability of a feasible landing over (v, γ)
//! resolution = 31                   # nodes per axis
//! samples = 400                     # dispersed conditions per node
//! ```
//!
//! The covariance is `Σ_ab = ρ_ab σ_a σ_b` with the correlation matrix `ρ` (identity when
//! omitted); it must be symmetric positive semi-definite. Every key is checked when the file is
//! loaded and a bad one is reported with the file, the key and what was expected.

use serde::Deserialize;
use std::path::{Path, PathBuf};

use super::{parse_toml, ConfigError, Result, Strategy, Violation};

/// The MECO point of a dispersion (nominal or 1σ), physical units.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MecoPoint {
    /// MECO speed, m/s.
    pub velocity_m_s: f64,
    /// Flight-path angle, degrees.
    pub fpa_deg: f64,
    /// RTLS: downrange to the pad, km.
    pub downrange_km: Option<f64>,
    /// DRL: MECO altitude, km.
    pub altitude_km: Option<f64>,
}

impl MecoPoint {
    /// `[velocity, fpa, third]` for `strategy`, or the violation naming the missing or
    /// misplaced key under `table`.
    pub fn values(
        &self,
        strategy: Strategy,
        table: &str,
    ) -> std::result::Result<[f64; 3], Violation> {
        let (want, other, third, stray) = match strategy {
            Strategy::Rtls => (
                "downrange_km",
                "altitude_km",
                self.downrange_km,
                self.altitude_km,
            ),
            Strategy::Drl => (
                "altitude_km",
                "downrange_km",
                self.altitude_km,
                self.downrange_km,
            ),
        };
        if stray.is_some() {
            return Err(Violation {
                key: format!("{table}.{other}"),
                expected: format!(
                    "not used by a {strategy} study (its third MECO variable is `{want}`)"
                ),
            });
        }
        let Some(third) = third else {
            return Err(Violation {
                key: format!("{table}.{want}"),
                expected: format!("a value: a {strategy} study's third MECO variable"),
            });
        };
        Ok([self.velocity_m_s, self.fpa_deg, third])
    }
}

/// The probability-of-feasibility map over (velocity, FPA) at the nominal third variable.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MapMode {
    /// Nodes per axis.
    #[serde(default = "default_map_resolution")]
    pub resolution: usize,
    /// Dispersed conditions per node.
    #[serde(default = "default_map_samples")]
    pub samples: usize,
}

fn default_map_resolution() -> usize {
    31
}
fn default_map_samples() -> usize {
    400
}
fn default_samples() -> usize {
    10_000
}
fn default_seed() -> u64 {
    2026
}

/// A dispersion study.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DispersionConfig {
    /// The study folder (resolved against the configuration file's folder when relative).
    pub study: PathBuf,
    /// Dispersed conditions evaluated on the surrogate.
    #[serde(default = "default_samples")]
    pub samples: usize,
    /// Seed of the draws.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// How many of the draws (the first ones) are re-solved with the optimal-control problem.
    #[serde(default)]
    pub verify: usize,
    /// The nominal MECO point.
    pub nominal: MecoPoint,
    /// 1σ of each MECO variable.
    pub sigma: MecoPoint,
    /// Correlation matrix of the three MECO variables (identity when omitted).
    pub correlation: Option<Vec<Vec<f64>>>,
    /// The probability map, when wanted.
    pub map: Option<MapMode>,
}

impl DispersionConfig {
    /// Reads and checks a dispersion file; `study` is resolved against the file's folder.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            file: path.to_path_buf(),
            source,
        })?;
        let mut cfg: Self = parse_toml(&text, path)?;
        cfg.check().map_err(|violation| ConfigError::Invalid {
            file: path.to_path_buf(),
            violation,
        })?;
        if cfg.study.is_relative() {
            if let Some(dir) = path.parent() {
                cfg.study = dir.join(&cfg.study);
            }
        }
        Ok(cfg)
    }

    /// The range checks that do not need the study (the strategy's variables are checked by
    /// [`MecoPoint::values`]).
    pub fn check(&self) -> std::result::Result<(), Violation> {
        let bad = |key: &str, expected: String| {
            Err(Violation {
                key: key.into(),
                expected,
            })
        };
        if !(10..=10_000_000).contains(&self.samples) {
            return bad("samples", format!("10 to 10 000 000, got {}", self.samples));
        }
        if self.verify > self.samples.min(1000) {
            return bad(
                "verify",
                format!("at most min(samples, 1000), got {}", self.verify),
            );
        }
        let finite = |table: &str, p: &MecoPoint, nonneg: bool| {
            let vals = [
                ("velocity_m_s", Some(p.velocity_m_s)),
                ("fpa_deg", Some(p.fpa_deg)),
                ("downrange_km", p.downrange_km),
                ("altitude_km", p.altitude_km),
            ];
            for (k, v) in vals {
                if let Some(v) = v {
                    if !v.is_finite() || (nonneg && v < 0.0) {
                        let what = if nonneg {
                            "a finite 1σ ≥ 0"
                        } else {
                            "a finite value"
                        };
                        return bad(&format!("{table}.{k}"), format!("{what}, got {v}"));
                    }
                }
            }
            Ok(())
        };
        finite("nominal", &self.nominal, false)?;
        finite("sigma", &self.sigma, true)?;
        if let Some(rho) = &self.correlation {
            if rho.len() != 3 || rho.iter().any(|r| r.len() != 3) {
                return bad(
                    "correlation",
                    "a 3 × 3 matrix (velocity, fpa, third)".into(),
                );
            }
            for (k, v) in (0..9).map(|k| (k, rho[k / 3][k % 3])) {
                let (a, b) = (k / 3, k % 3);
                let ok = if a == b {
                    v == 1.0
                } else {
                    v.is_finite() && v.abs() <= 1.0 && v == rho[b][a]
                };
                if !ok {
                    return bad(
                        "correlation",
                        format!(
                            "a symmetric matrix with unit diagonal and entries in [−1, 1], \
                             got {v} at [{a}][{b}]"
                        ),
                    );
                }
            }
        }
        if let Some(m) = &self.map {
            if !(5..=201).contains(&m.resolution) {
                return bad("map.resolution", format!("5 to 201, got {}", m.resolution));
            }
            if !(10..=100_000).contains(&m.samples) {
                return bad("map.samples", format!("10 to 100 000, got {}", m.samples));
            }
        }
        Ok(())
    }

    /// The row-major 3 × 3 covariance `ρ_ab σ_a σ_b` for `strategy`.
    pub fn covariance(&self, strategy: Strategy) -> std::result::Result<Vec<f64>, Violation> {
        let s = self.sigma.values(strategy, "sigma")?;
        let rho = |a: usize, b: usize| match &self.correlation {
            Some(r) => r[a][b],
            None => f64::from(u8::from(a == b)),
        };
        Ok((0..9)
            .map(|k| rho(k / 3, k % 3) * s[k / 3] * s[k % 3])
            .collect())
    }
}
