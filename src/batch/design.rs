//! The study design from the configuration (seed 001 §4.2, SPEC §4): for each strategy a
//! Latin hypercube plus the domain's vertices plus held-out test points, over
//! (velocity_m_s, fpa_deg, downrange_km) for RTLS and (velocity_m_s, fpa_deg, altitude_km) for
//! DRL. DRL's domain is split along velocity (`domain.drl.velocity_split_m_s`, seed: 1900 m/s)
//! into parts, each with its own LHS, vertices and test points; the vertices on a shared face are
//! listed — and solved — once (`mecomap_sampling::Design`).
//!
//! Test points are drawn uniformly inside each part at least 2 % of each axis width from the
//! faces and 0.03 (unit coordinates) from every design point, so they measure interpolation
//! error, not extrapolation. Every draw is seeded from `study.seed` and the strategy.

use std::path::Path;

use mecomap_sampling::{Design, DesignSpec, Domain, EseParams, LhsKind, MaximinParams, PointKind};

use crate::config::{self, Config, Strategy};
use crate::table::write_atomic;

/// Margin of the test points from the faces (fraction of each axis).
pub const TEST_MARGIN: f64 = 0.02;
/// Minimum distance of a test point to every design point (unit coordinates).
pub const TEST_MIN_DISTANCE: f64 = 0.03;

/// One sample of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Sample id, 0-based, contiguous.
    pub id: usize,
    /// `lhs`, `vertex` or `test`.
    pub kind: PointKind,
    /// Domain parts the sample belongs to (several for a shared vertex).
    pub parts: Vec<usize>,
    /// MECO speed, m/s.
    pub velocity_m_s: f64,
    /// Flight-path angle, degrees.
    pub fpa_deg: f64,
    /// RTLS downrange (km) or DRL altitude (km).
    pub third: f64,
}

/// The design of one strategy.
#[derive(Clone, Debug)]
pub struct StudyDesign {
    /// Strategy.
    pub strategy: Strategy,
    /// The whole domain (axis names with units).
    pub domain: Domain,
    /// The parts' domains.
    pub parts: Vec<Domain>,
    /// The samples, ids contiguous.
    pub samples: Vec<Sample>,
}

/// Errors of the design.
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    /// The sampling crate rejected the domain or the counts.
    #[error("design of {strategy}: {source}")]
    Sampling {
        /// Strategy.
        strategy: Strategy,
        /// Cause.
        source: mecomap_sampling::SamplingError,
    },
    /// Writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// File.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
}

fn lhs_kind(k: config::LhsKind) -> LhsKind {
    match k {
        config::LhsKind::Random => LhsKind::Random,
        config::LhsKind::Centred => LhsKind::Centred,
        config::LhsKind::Maximin => LhsKind::Maximin(MaximinParams::default()),
        config::LhsKind::Ese => LhsKind::Ese(EseParams::default()),
    }
}

/// The strategy's domain: velocity, FPA and the third input.
pub fn domain(cfg: &Config, strategy: Strategy) -> Result<Domain, DesignError> {
    let (v, f, t) = match strategy {
        Strategy::Rtls => {
            let d = &cfg.domain.rtls;
            (d.velocity_m_s, d.fpa_deg, d.downrange_km)
        }
        Strategy::Drl => {
            let d = &cfg.domain.drl;
            (d.velocity_m_s, d.fpa_deg, d.altitude_km)
        }
    };
    Domain::new(
        ["velocity_m_s", "fpa_deg", strategy.third_input()],
        vec![(v[0], v[1]), (f[0], f[1]), (t[0], t[1])],
    )
    .map_err(|source| DesignError::Sampling { strategy, source })
}

impl StudyDesign {
    /// Build the design of `strategy` from the configuration.
    pub fn from_config(cfg: &Config, strategy: Strategy) -> Result<Self, DesignError> {
        let dom = domain(cfg, strategy)?;
        let part = match strategy {
            Strategy::Rtls => &cfg.sampling.rtls,
            Strategy::Drl => &cfg.sampling.drl,
        };
        let stream = match strategy {
            Strategy::Rtls => 1,
            Strategy::Drl => 2,
        };
        let spec = DesignSpec::new(part.lhs_samples as usize, part.test_points as usize)
            .kind(lhs_kind(cfg.sampling.lhs_kind))
            .seed(mecomap_sampling::sub_seed(cfg.study.seed, stream))
            .vertices(part.vertices)
            .test_margin(TEST_MARGIN)
            .test_min_distance(TEST_MIN_DISTANCE);
        let err = |source| DesignError::Sampling { strategy, source };
        let design = match strategy {
            Strategy::Rtls => Design::generate(&dom, &spec).map_err(err)?,
            Strategy::Drl => {
                Design::generate_split(&dom, 0, &cfg.domain.drl.velocity_split_m_s, &spec)
                    .map_err(err)?
            }
        };
        let samples = design
            .points()
            .iter()
            .map(|p| Sample {
                id: p.id,
                kind: p.kind,
                parts: p.parts.clone(),
                velocity_m_s: p.x[0],
                fpa_deg: p.x[1],
                third: p.x[2],
            })
            .collect();
        Ok(Self {
            strategy,
            domain: dom,
            parts: design.parts().to_vec(),
            samples,
        })
    }

    /// The samples of a kind.
    pub fn count(&self, kind: PointKind) -> usize {
        self.samples.iter().filter(|s| s.kind == kind).count()
    }

    /// `samples.csv` (SPEC §6): `id, kind, velocity_m_s, fpa_deg, downrange_km|altitude_km`,
    /// plus `part` (parts joined by `;`).
    pub fn to_csv(&self) -> String {
        let mut s = format!(
            "id,kind,velocity_m_s,fpa_deg,{},part\n",
            self.strategy.third_input()
        );
        for p in &self.samples {
            let parts: Vec<String> = p.parts.iter().map(|k| k.to_string()).collect();
            s.push_str(&format!(
                "{},{},{:.6},{:.6},{:.6},{}\n",
                p.id,
                p.kind,
                p.velocity_m_s,
                p.fpa_deg,
                p.third,
                parts.join(";")
            ));
        }
        s
    }

    /// The samples as a table (the columns of `samples.csv`).
    pub fn to_table(&self) -> crate::table::Table {
        use crate::table::{Column, Table};
        let mut t = Table::default();
        let s = &self.samples;
        t.push("id", Column::I64(s.iter().map(|p| p.id as i64).collect()));
        t.push(
            "kind",
            Column::Str(s.iter().map(|p| p.kind.to_string()).collect()),
        );
        t.push(
            "velocity_m_s",
            Column::F64(s.iter().map(|p| p.velocity_m_s).collect()),
        );
        t.push(
            "fpa_deg",
            Column::F64(s.iter().map(|p| p.fpa_deg).collect()),
        );
        t.push(
            self.strategy.third_input(),
            Column::F64(s.iter().map(|p| p.third).collect()),
        );
        t.push(
            "part",
            Column::Str(
                s.iter()
                    .map(|p| {
                        let v: Vec<String> = p.parts.iter().map(|k| k.to_string()).collect();
                        v.join(";")
                    })
                    .collect(),
            ),
        );
        t
    }

    /// Write `samples.csv` and its twin `samples.parquet` into `dir`, each atomically
    /// (temporary file, then rename).
    pub fn write(&self, dir: &Path) -> Result<(), DesignError> {
        let io = |path: &Path| {
            let path = path.display().to_string();
            move |source| DesignError::Io { path, source }
        };
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        write_atomic(&dir.join("samples.csv"), self.to_csv().as_bytes()).map_err(io(dir))?;
        self.to_table()
            .write_parquet(&dir.join("samples.parquet"))
            .map_err(|e| DesignError::Io {
                path: dir.join("samples.parquet").display().to_string(),
                source: std::io::Error::other(e.to_string()),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_counts() {
        let cfg = Config::default();
        let r = StudyDesign::from_config(&cfg, Strategy::Rtls).unwrap();
        assert_eq!(r.samples.len(), 123);
        assert_eq!(r.count(PointKind::Lhs), 100);
        assert_eq!(r.count(PointKind::Vertex), 8);
        assert_eq!(r.count(PointKind::Test), 15);
        let d = StudyDesign::from_config(&cfg, Strategy::Drl).unwrap();
        // 2 × (100 + 8 + 17) = 250 listed, the 4 vertices on the 1900 m/s face solved once.
        assert_eq!(d.samples.len(), 246);
        assert_eq!(d.count(PointKind::Vertex), 12);
        assert_eq!(d.count(PointKind::Test), 34);
        assert_eq!(d.samples.iter().filter(|s| s.parts.len() == 2).count(), 4);
        for s in &d.samples {
            assert!((1400.0..=2400.0).contains(&s.velocity_m_s));
            assert!((80.0..=95.0).contains(&s.third));
        }
    }

    #[test]
    fn parquet_twin_matches_the_csv() {
        let mut cfg = Config::default();
        cfg.sampling.lhs_kind = config::LhsKind::Random;
        let d = StudyDesign::from_config(&cfg, Strategy::Drl).unwrap();
        let dir = std::env::temp_dir().join(format!("mecomap-samples-{}", std::process::id()));
        d.write(&dir).unwrap();
        let pq = crate::table::Table::read_parquet(&dir.join("samples.parquet")).unwrap();
        let csv = crate::table::Table::read_csv(&dir.join("samples.csv")).unwrap();
        assert_eq!(pq.n_rows(), d.samples.len());
        assert_eq!(pq.names, csv.names);
        let a = pq.f64_column("altitude_km", &dir).unwrap();
        let b = csv.f64_column("altitude_km", &dir).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-6);
        }
    }

    #[test]
    fn deterministic() {
        let mut cfg = Config::default();
        cfg.sampling.lhs_kind = config::LhsKind::Random;
        let a = StudyDesign::from_config(&cfg, Strategy::Rtls).unwrap();
        let b = StudyDesign::from_config(&cfg, Strategy::Rtls).unwrap();
        assert_eq!(a.to_csv(), b.to_csv());
        cfg.study.seed += 1;
        let c = StudyDesign::from_config(&cfg, Strategy::Rtls).unwrap();
        assert_ne!(a.to_csv(), c.to_csv());
    }
}
