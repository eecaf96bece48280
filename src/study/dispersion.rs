//! `mecomap dispersion`: how likely is a landing when MECO is not exactly nominal.
//!
//! # Method
//!
//! 1. `N` MECO conditions `x_k ~ N(x̄, Σ)` are drawn (seeded multivariate normal,
//!    [`mecomap_sampling::normal`]) about the nominal point `x̄` of a saved study, with the
//!    covariance of [`DispersionConfig::covariance`].
//! 2. The study surrogate gives at each draw the propellant required `m_MECO − ŷ(x_k)`, its
//!    predictive σ ([`crate::surrogate::RbfModel::predict_with_sigma`]), the margin
//!    `ŷ − m_dry` and the feasibility verdict of the maps (margin ≥ 0 and the nearest design
//!    sample not failed, [`crate::study::fit::predict_study`]).
//! 3. Probability of a feasible landing:
//!    - `P̂ = k/N`, the fraction of draws predicted feasible, with its 95 % Wilson score
//!      interval (MECO dispersion only: the surrogate taken as exact);
//!    - `P̄ = (1/N) Σ_k Φ(m_k / σ_k)`, which also spreads each verdict by the surrogate's own
//!      σ (0 where the failed-neighbour veto applies), with `± 1.96 s/√N` (`s` the sample
//!      standard deviation of the terms).
//! 4. Propellant percentiles P50, P95, P99 over all draws (Hyndman–Fan definition 7); where
//!    the stage cannot land the value is the shortfall-continued propellant of the fit
//!    (`m0,min − m_dry`, [`crate::study::fit`]), so a percentile above `m_MECO − m_dry` means
//!    that fraction of draws cannot land.
//! 5. Verification: the first `verify` draws (a random subsample, since the draws are
//!    independent) are solved with the optimal-control problem of the study's own
//!    configuration, through the journalled batch (`DIR/verify/`, resumable, warm-started
//!    along a tree rooted at the nominal point, each optimum polished from its two nearest
//!    solved neighbours and the better one kept), and compared with the surrogate: error, and
//!    whether it lies within 1σ and 2σ.
//! 6. Map mode: at every node `(v, γ)` of a grid at the nominal third variable, the fraction
//!    of `M` dispersed conditions about that node predicted feasible (common random numbers:
//!    the same `M` offsets at every node).
//!
//! Draws outside the study's domain are extrapolations of the surrogate; their fraction is
//! reported. Model parameters (drag, Isp) are not dispersed: the surrogate's inputs are the
//! MECO state alone.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use mecomap_sampling::normal::{cdf, quantile_sorted, wilson_interval, MultiNormal};
use mecomap_sampling::PointKind;
use serde::Serialize;

use crate::batch::{BatchOptions, Sample};
use crate::config::dispersion::DispersionConfig;
use crate::config::{Config, Strategy};
use crate::surrogate::Surrogate;

use super::fit::{dry_mass_of, predict_study};
use super::record::SolveRecord;
use super::run::{solve_samples, study_config, study_fingerprint_of, study_strategy};

/// Table of the dispersed conditions.
pub const DISPERSION_FILE: &str = "dispersion.csv";
/// Table of the verified subsample.
pub const VERIFIED_FILE: &str = "verified.csv";
/// Summary.
pub const SUMMARY_FILE: &str = "dispersion.json";
/// Sub-folder of the verification batch.
pub const VERIFY_DIR: &str = "verify";
/// Nearest solved neighbours each verification solve is polished from (at least).
pub const VERIFY_POLISH_NEIGHBOURS: usize = 2;

/// One dispersed condition evaluated on the surrogate.
#[derive(Clone, Debug, PartialEq)]
pub struct Draw {
    /// MECO velocity (m/s), FPA (deg), downrange or altitude (km).
    pub x: [f64; 3],
    /// Propellant required, kg.
    pub propellant_kg: f64,
    /// 1σ of the propellant prediction, kg.
    pub sigma_kg: f64,
    /// Predicted margin `ŷ − m_dry`, kg.
    pub margin_kg: f64,
    /// Predicted feasible (the maps' verdict).
    pub feasible: bool,
    /// `Φ(margin / σ)`, 0 under the failed-neighbour veto.
    pub feasible_probability: f64,
    /// Inside the study's domain.
    pub in_domain: bool,
}

/// The verification of one draw by the optimal-control problem.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verified {
    /// Index of the draw.
    pub id: usize,
    /// Solve status.
    pub status: String,
    /// Whether the solve found a feasible landing.
    pub feasible: bool,
    /// Propellant required by the solve, kg (NaN without a margin).
    pub propellant_kg: f64,
    /// Surrogate minus solve, kg (NaN without a margin).
    pub error_kg: f64,
}

/// The verified subsample's agreement with the surrogate.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct VerifySummary {
    /// Draws re-solved.
    pub requested: usize,
    /// Of those, solves with a computed margin.
    pub solved: usize,
    /// Fraction of the solved ones whose error is within 1σ.
    pub within_1_sigma: f64,
    /// Fraction within 2σ.
    pub within_2_sigma: f64,
    /// RMS error, kg.
    pub rmse_kg: f64,
    /// Largest error, kg.
    pub max_abs_error_kg: f64,
    /// Fraction of the solved ones whose feasibility verdict agrees with the surrogate's.
    pub feasibility_agreement: f64,
}

/// `dispersion.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DispersionSummary {
    /// Strategy of the study.
    pub strategy: Strategy,
    /// The study folder.
    pub study: String,
    /// Input names, in the order of `nominal` and `sigma`.
    pub inputs: Vec<String>,
    /// Nominal point.
    pub nominal: [f64; 3],
    /// 1σ of each input.
    pub sigma: [f64; 3],
    /// Draws.
    pub samples: usize,
    /// Seed.
    pub seed: u64,
    /// `k/N` predicted feasible.
    pub feasible_fraction: f64,
    /// Its 95 % Wilson interval.
    pub feasible_fraction_ci95: [f64; 2],
    /// Mean of `Φ(m/σ)`.
    pub feasible_probability: f64,
    /// Its 95 % interval (`± 1.96 s/√N`, clipped to [0, 1]).
    pub feasible_probability_ci95: [f64; 2],
    /// Mean propellant required, kg.
    pub propellant_mean_kg: f64,
    /// Median propellant required, kg.
    pub propellant_p50_kg: f64,
    /// 95th percentile, kg.
    pub propellant_p95_kg: f64,
    /// 99th percentile, kg.
    pub propellant_p99_kg: f64,
    /// Mean 1σ of the surrogate over the draws, kg.
    pub mean_sigma_kg: f64,
    /// Fraction of draws outside the study's domain (extrapolated).
    pub outside_domain_fraction: f64,
    /// The verified subsample, when one was asked for.
    pub verified: Option<VerifySummary>,
}

/// Everything `run_dispersion` produced.
#[derive(Debug)]
pub struct DispersionOutcome {
    /// The summary (also in `dispersion.json`).
    pub summary: DispersionSummary,
    /// The draws.
    pub draws: Vec<Draw>,
    /// The verified draws.
    pub verified: Vec<Verified>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Figures not drawn, with the reason.
    pub skipped: Vec<String>,
}

/// Evaluates the surrogate at every point: the prediction with σ and the maps' verdict.
pub fn evaluate(s: &Surrogate, points: &[Vec<f64>]) -> Result<Vec<Draw>> {
    let dry = dry_mass_of(s);
    let mut ev = s.model().sigma_evaluator()?;
    points
        .iter()
        .map(|p| {
            let (y, sigma) = ev.predict(p)?;
            let verdict = predict_study(s, p)?;
            let margin = y - dry;
            let vetoed = verdict.feasible != (margin >= 0.0);
            let feasible_probability = if vetoed {
                0.0
            } else if sigma > 0.0 {
                cdf(margin / sigma)
            } else {
                f64::from(u8::from(margin >= 0.0))
            };
            Ok(Draw {
                x: [p[0], p[1], p[2]],
                propellant_kg: verdict.propellant_kg,
                sigma_kg: sigma,
                margin_kg: margin,
                feasible: verdict.feasible,
                feasible_probability,
                in_domain: verdict.in_domain,
            })
        })
        .collect()
}

/// The statistics of the draws (without the verification).
fn summarise(
    strategy: Strategy,
    study: &Path,
    s: &Surrogate,
    dcfg: &DispersionConfig,
    (nominal, sigma): ([f64; 3], [f64; 3]),
    draws: &[Draw],
) -> DispersionSummary {
    let n = draws.len();
    let nf = n as f64;
    let k = draws.iter().filter(|d| d.feasible).count();
    let (lo, hi) = wilson_interval(k, n, 1.96);
    let p: Vec<f64> = draws.iter().map(|d| d.feasible_probability).collect();
    let p_mean = p.iter().sum::<f64>() / nf;
    let p_sd = (p.iter().map(|v| (v - p_mean).powi(2)).sum::<f64>() / (nf - 1.0).max(1.0)).sqrt();
    let half = 1.96 * p_sd / nf.sqrt();
    let mut prop: Vec<f64> = draws.iter().map(|d| d.propellant_kg).collect();
    prop.sort_by(f64::total_cmp);
    DispersionSummary {
        strategy,
        study: study.display().to_string(),
        inputs: s.model().inputs().iter().map(|a| a.name.clone()).collect(),
        nominal,
        sigma,
        samples: n,
        seed: dcfg.seed,
        feasible_fraction: k as f64 / nf,
        feasible_fraction_ci95: [lo, hi],
        feasible_probability: p_mean,
        feasible_probability_ci95: [(p_mean - half).max(0.0), (p_mean + half).min(1.0)],
        propellant_mean_kg: prop.iter().sum::<f64>() / nf,
        propellant_p50_kg: quantile_sorted(&prop, 0.50),
        propellant_p95_kg: quantile_sorted(&prop, 0.95),
        propellant_p99_kg: quantile_sorted(&prop, 0.99),
        mean_sigma_kg: draws.iter().map(|d| d.sigma_kg).sum::<f64>() / nf,
        outside_domain_fraction: draws.iter().filter(|d| !d.in_domain).count() as f64 / nf,
        verified: None,
    }
}

/// Solves the first `k` draws with the study's optimal-control problem in `dir/verify/` and
/// compares them with the surrogate.
fn verify(
    cfg: &Config,
    strategy: Strategy,
    draws: &[Draw],
    dir: &Path,
    nominal: [f64; 3],
    opts: &BatchOptions,
) -> Result<(Vec<Verified>, VerifySummary)> {
    let samples: Vec<Sample> = draws
        .iter()
        .enumerate()
        .map(|(id, d)| Sample {
            id,
            kind: PointKind::Test,
            parts: vec![0],
            velocity_m_s: d.x[0],
            fpa_deg: d.x[1],
            third: d.x[2],
        })
        .collect();
    let vdir = dir.join(VERIFY_DIR);
    std::fs::create_dir_all(&vdir)
        .with_context(|| format!("cannot create the folder `{}`", vdir.display()))?;
    let fp = study_fingerprint_of(cfg, strategy, &samples)?;
    let mut opts = opts.clone();
    if cfg.solver.warm_start_tree {
        opts.warm_tree_centre = Some(nominal);
    }
    // Each verified optimum is also re-solved from its nearest solved neighbours and the better
    // one kept: a verification must not compare the surrogate with a worse local optimum.
    opts.polish_neighbours = (cfg.solver.polish_neighbours as usize).max(VERIFY_POLISH_NEIGHBOURS);
    let (_, records) = solve_samples(cfg, strategy, &vdir, &fp, &samples, &opts)
        .with_context(|| format!("verification solves in `{}`", vdir.display()))?;
    Ok(compare_with_solves(cfg, draws, &records))
}

/// The verification rows and their summary from the solve records (one per draw id).
pub fn compare_with_solves(
    cfg: &Config,
    draws: &[Draw],
    records: &[SolveRecord],
) -> (Vec<Verified>, VerifySummary) {
    let m0 = cfg.vehicle.meco_mass_kg;
    let dry = cfg.vehicle.dry_mass_kg;
    let mut rows = Vec::new();
    let (mut w1, mut w2, mut agree, mut sq, mut max) = (0usize, 0usize, 0usize, 0.0, 0.0f64);
    for r in records {
        let Some(d) = draws.get(r.id) else { continue };
        let solved = r.has_margin();
        let prop = if solved {
            m0 - (dry + r.margin_kg)
        } else {
            f64::NAN
        };
        let err = d.propellant_kg - prop;
        if solved {
            w1 += usize::from(err.abs() <= d.sigma_kg);
            w2 += usize::from(err.abs() <= 2.0 * d.sigma_kg);
            agree += usize::from(r.feasible == d.feasible);
            sq += err * err;
            max = max.max(err.abs());
        }
        rows.push(Verified {
            id: r.id,
            status: r.status.clone(),
            feasible: r.feasible,
            propellant_kg: prop,
            error_kg: err,
        });
    }
    let solved = rows.iter().filter(|v| v.propellant_kg.is_finite()).count();
    let frac = |k: usize| {
        if solved > 0 {
            k as f64 / solved as f64
        } else {
            f64::NAN
        }
    };
    let summary = VerifySummary {
        requested: draws.len(),
        solved,
        within_1_sigma: frac(w1),
        within_2_sigma: frac(w2),
        rmse_kg: if solved > 0 {
            (sq / solved as f64).sqrt()
        } else {
            f64::NAN
        },
        max_abs_error_kg: if solved > 0 { max } else { f64::NAN },
        feasibility_agreement: frac(agree),
    };
    (rows, summary)
}

/// Map mode: the fraction of the `offsets` (dispersions about 0) predicted feasible about
/// every node of an `n × n` grid over the study's (velocity, FPA) box at `third`; row-major
/// by FPA, with the node coordinates.
pub fn feasibility_probability_map(
    s: &Surrogate,
    n: usize,
    third: f64,
    offsets: &[Vec<f64>],
) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let i = s.model().inputs();
    let lin = |lo: f64, hi: f64| -> Vec<f64> {
        (0..n)
            .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
            .collect()
    };
    let (vs, gs) = (lin(i[0].lo, i[0].hi), lin(i[1].lo, i[1].hi));
    let mut p = Vec::with_capacity(n * n);
    for &g in &gs {
        for &v in &vs {
            let mut k = 0usize;
            for o in offsets {
                let x = [v + o[0], g + o[1], third + o[2]];
                k += usize::from(predict_study(s, &x)?.feasible);
            }
            p.push(k as f64 / offsets.len() as f64);
        }
    }
    Ok((vs, gs, p))
}

/// Runs a dispersion study into `out` (see the module docs); `config_path` names the
/// dispersion file in errors.
pub fn run_dispersion(
    dcfg: &DispersionConfig,
    config_path: &Path,
    out: &Path,
    opts: &BatchOptions,
) -> Result<DispersionOutcome> {
    let study = &dcfg.study;
    let strategy = study_strategy(study)?;
    let cfg = study_config(study)?;
    let spath = study.join(super::run::SURROGATE_FILE);
    let sur = Surrogate::load(&spath)
        .with_context(|| format!("the study `{}` has no usable surrogate", study.display()))?;
    let named = |v: crate::config::Violation| {
        anyhow::anyhow!("{}: key `{}`: {}", config_path.display(), v.key, v.expected)
    };
    let nominal = dcfg.nominal.values(strategy, "nominal").map_err(named)?;
    let sigma = dcfg.sigma.values(strategy, "sigma").map_err(named)?;
    let cov = dcfg.covariance(strategy).map_err(named)?;
    let dist = MultiNormal::new(nominal.to_vec(), &cov)
        .map_err(|e| anyhow::anyhow!("{}: key `correlation`: {e}", config_path.display()))?;
    let points = dist.sample(dcfg.samples, dcfg.seed);
    let draws = evaluate(&sur, &points)?;
    let mut summary = summarise(strategy, study, &sur, dcfg, (nominal, sigma), &draws);
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create the folder `{}`", out.display()))?;
    let mut files = Vec::new();
    let (verified, vsum) = if dcfg.verify > 0 {
        let (rows, vs) = verify(&cfg, strategy, &draws[..dcfg.verify], out, nominal, opts)?;
        (rows, Some(vs))
    } else {
        (Vec::new(), None)
    };
    summary.verified = vsum;
    files.push(write_draws(out, &summary.inputs, &draws)?);
    if !verified.is_empty() {
        files.push(write_verified(out, &summary.inputs, &draws, &verified)?);
    }
    let map = match &dcfg.map {
        Some(m) => {
            let zero = MultiNormal::new(vec![0.0; 3], &cov)
                .map_err(|e| anyhow::anyhow!("{}: {e}", config_path.display()))?;
            let offsets = zero.sample(m.samples, dcfg.seed.wrapping_add(1));
            Some(feasibility_probability_map(
                &sur,
                m.resolution,
                nominal[2],
                &offsets,
            )?)
        }
        None => None,
    };
    let pts: Vec<[f64; 3]> = draws.iter().map(|d| d.x).collect();
    let prop: Vec<f64> = draws.iter().map(|d| d.propellant_kg).collect();
    let vpts: Vec<[f64; 3]> = verified.iter().map(|v| draws[v.id].x).collect();
    let figs = crate::report::dispersion_figures(
        &cfg,
        strategy,
        &sur,
        &crate::report::DispersionPlotData {
            nominal,
            points: &pts,
            propellant_kg: &prop,
            verified: &vpts,
            percentiles_kg: [
                summary.propellant_p50_kg,
                summary.propellant_p95_kg,
                summary.propellant_p99_kg,
            ],
            headline: headline(&summary),
            map: map
                .as_ref()
                .map(|(v, g, p)| (v.as_slice(), g.as_slice(), p.as_slice())),
        },
        out,
    );
    let (fig_files, skipped) = match figs {
        Ok(f) => (f.paths(), Vec::new()),
        Err(e) => (Vec::new(), vec![format!("dispersion figures: {e}")]),
    };
    files.extend(fig_files);
    let json = serde_json::to_string_pretty(&summary).context("serialising the summary")?;
    let jpath = out.join(SUMMARY_FILE);
    crate::table::write_atomic(&jpath, json.as_bytes())
        .with_context(|| format!("cannot write `{}`", jpath.display()))?;
    files.push(jpath);
    Ok(DispersionOutcome {
        summary,
        draws,
        verified,
        files,
        skipped,
    })
}

/// One line: the probability of a feasible landing with its interval, and the sample.
pub fn headline(s: &DispersionSummary) -> String {
    format!(
        "P(feasible) = {:.3} (95 % CI {:.3}–{:.3}), {} draws, seed {}; with the surrogate's σ {:.3}",
        s.feasible_fraction,
        s.feasible_fraction_ci95[0],
        s.feasible_fraction_ci95[1],
        s.samples,
        s.seed,
        s.feasible_probability
    )
}

fn write_draws(out: &Path, inputs: &[String], draws: &[Draw]) -> Result<PathBuf> {
    let mut t = inputs.join(",");
    t.push_str(
        ",propellant_kg,propellant_sigma_kg,margin_kg,feasible,feasible_probability,in_domain\n",
    );
    for d in draws {
        let _ = writeln!(
            t,
            "{},{},{},{},{},{},{},{},{}",
            d.x[0],
            d.x[1],
            d.x[2],
            d.propellant_kg,
            d.sigma_kg,
            d.margin_kg,
            d.feasible,
            d.feasible_probability,
            d.in_domain
        );
    }
    let p = out.join(DISPERSION_FILE);
    crate::table::write_atomic(&p, t.as_bytes())
        .with_context(|| format!("cannot write `{}`", p.display()))?;
    Ok(p)
}

fn write_verified(
    out: &Path,
    inputs: &[String],
    draws: &[Draw],
    verified: &[Verified],
) -> Result<PathBuf> {
    let mut t = format!(
        "id,{},surrogate_propellant_kg,propellant_sigma_kg,status,feasible,solved_propellant_kg,\
         error_kg,within_1_sigma,within_2_sigma\n",
        inputs.join(",")
    );
    for v in verified {
        let d = &draws[v.id];
        let _ = writeln!(
            t,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            v.id,
            d.x[0],
            d.x[1],
            d.x[2],
            d.propellant_kg,
            d.sigma_kg,
            v.status,
            v.feasible,
            v.propellant_kg,
            v.error_kg,
            v.error_kg.abs() <= d.sigma_kg,
            v.error_kg.abs() <= 2.0 * d.sigma_kg
        );
    }
    let p = out.join(VERIFIED_FILE);
    crate::table::write_atomic(&p, t.as_bytes())
        .with_context(|| format!("cannot write `{}`", p.display()))?;
    Ok(p)
}
