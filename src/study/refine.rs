//! `mecomap refine STUDY`: adaptive infill of a saved study — new MECO points where the
//! surrogate is least sure or where it might misjudge feasibility, solved, fitted, repeated.
//!
//! # One round
//!
//! 1. The surrogate of the study and every infill point so far (round 0: the study's own
//!    records) is fitted as by `run` ([`super::fit::fit_study`]).
//! 2. `C` candidates are drawn uniformly in the study's domain (seeded by the study seed and
//!    the round), each at least `r_min` from every sample and from each other, with `r_min`
//!    half the root-mean-square nearest-neighbour spacing of the fitted samples (normalised
//!    coordinates).
//! 3. Acquisition, from the predicted margin `m(x) = ŷ(x) − m_dry` and its σ(x)
//!    ([`crate::surrogate::RbfModel::predict_with_sigma`]):
//!    - boundary points: the candidates with `|m| ≤ 2σ` (the verdict feasible / infeasible is
//!      uncertain), ranked by `U = |m| / σ`, smallest first (Echard, Gayton & Lemaire,
//!      *Structural Safety* 33, 145–154, 2011, the AK-MCS learning function); half of the `K`
//!      new points (rounded up) when there are any;
//!    - the rest, one at a time, where a new sample most reduces the kriging variance summed
//!      over the domain (the integrated-MSE criterion of Sacks et al. 1989, with the rank-one
//!      update after each pick). The largest σ alone would put every point on the faces of the
//!      box, where σ peaks but a point informs little of the domain.
//!
//!    A candidate closer than `r_min` to one already picked is skipped.
//! 4. The `K` points are solved through the journalled batch in `STUDY/refine/round_<r>/`
//!    (resumable like `run`: a round already solved is read back; the picks are a function of
//!    the records, so they are the same on a resume), each warm-started from the solution of
//!    its nearest solved study sample when one is stored, cold otherwise.
//! 5. The surrogate is refitted on every sample and checked on the study's held-out test
//!    points: test RMSE and boundary misclassification (test points whose predicted
//!    feasibility differs from the solved one).
//!
//! The study's own files are not changed: the refined surrogate, its fit report, its maps and
//! `refine.json` (one entry per round, round 0 = before any infill) go to `STUDY/refine/`, and
//! the surrogate after each round to `STUDY/refine/round_<r>/surrogate.json` (a later round is
//! not always better: see `docs/validation.md`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use mecomap_sampling::PointKind;
use serde::Serialize;

use crate::batch::{BatchOptions, Sample, SampleSolver};
use crate::config::{Config, Strategy};
use crate::surrogate::{RbfParams, Surrogate};

use super::design::StudyDesign;
use super::fit::{dry_mass_of, fit_study, predict_study, FitReport};
use super::record::{DrlTag, RtlsTag, SolveRecord, StrategyTag, Tagged};
use super::run::{load_records, study_config, study_fingerprint_of, study_strategy};
use super::solve::StudySolver;

/// Sub-folder of a study holding the infill rounds and the refined surrogate.
pub const REFINE_DIR: &str = "refine";
/// The per-round report.
pub const REFINE_REPORT: &str = "refine.json";
/// The `kind` of an infill sample in the tables.
pub const INFILL_KIND: &str = "infill";

/// Options of `refine`.
#[derive(Clone, Debug, PartialEq)]
pub struct RefineOptions {
    /// Rounds.
    pub rounds: usize,
    /// New points per round.
    pub points_per_round: usize,
    /// Candidates drawn per round.
    pub candidates: usize,
}

/// One round of `refine.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RoundReport {
    /// Round (0 = the study before any infill).
    pub round: usize,
    /// Points added in this round.
    pub added: usize,
    /// Of those, picked as boundary points (`|m| ≤ 2σ`).
    pub boundary_picks: usize,
    /// Of those, solved with a margin.
    pub solved: usize,
    /// Design samples fitted after the round.
    pub fitted: usize,
    /// Total solves of design and infill points so far (test points not counted).
    pub design_solves: usize,
    /// LOOCV RMSE after the round, kg.
    pub loocv_rmse_kg: f64,
    /// Test RMSE after the round, kg.
    pub test_rmse_kg: f64,
    /// Largest test error after the round, kg.
    pub test_max_error_kg: f64,
    /// Test points whose predicted feasibility differs from the solved one.
    pub boundary_misclassified: usize,
    /// Test points with a solved margin.
    pub test_points: usize,
    /// Mean σ of the picked points before they were solved, kg.
    pub mean_sigma_of_picks_kg: f64,
}

/// A picked infill point.
#[derive(Clone, Debug, PartialEq)]
pub struct Pick {
    /// MECO velocity, FPA, third variable.
    pub x: [f64; 3],
    /// σ of the prediction there, kg.
    pub sigma_kg: f64,
    /// Whether it was picked as a boundary point.
    pub boundary: bool,
}

/// Reference points of the integrated-variance criterion (the first candidates).
const IMSE_REFERENCE_POINTS: usize = 500;

/// Picks `k` infill points among `candidates` (physical units) with the acquisition of the
/// module docs; `min_distance` in normalised coordinates of the surrogate's inputs.
pub fn pick_points(
    s: &Surrogate,
    candidates: &[Vec<f64>],
    k: usize,
    min_distance: f64,
) -> Result<Vec<Pick>> {
    let dry = dry_mass_of(s);
    let mut ev = s.model().sigma_evaluator()?;
    let mut boundary = Vec::new();
    let mut sigma = Vec::with_capacity(candidates.len());
    for (i, c) in candidates.iter().enumerate() {
        let (y, sd) = ev.predict(c)?;
        let m = y - dry;
        if sd > 0.0 && m.abs() <= 2.0 * sd {
            boundary.push((m.abs() / sd, i));
        }
        sigma.push(sd);
    }
    boundary.sort_by(|a, b| a.0.total_cmp(&b.0));
    let inputs = s.model().inputs();
    let unit =
        |x: &[f64]| -> Vec<f64> { x.iter().zip(inputs).map(|(v, a)| a.normalise(*v)).collect() };
    let units: Vec<Vec<f64>> = candidates.iter().map(|c| unit(c)).collect();
    let clear = |i: usize, picks: &[usize]| {
        picks.iter().all(|&j| {
            units[i]
                .iter()
                .zip(&units[j])
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                >= min_distance * min_distance
        })
    };
    let mut chosen: Vec<usize> = Vec::new();
    let quota_b = if boundary.is_empty() {
        0
    } else {
        k.div_ceil(2)
    };
    for &(_, i) in &boundary {
        if chosen.len() >= quota_b {
            break;
        }
        if clear(i, &chosen) {
            chosen.push(i);
        }
    }
    let n_boundary = chosen.len();
    imse_picks(s, candidates, k, &mut chosen, &clear)?;
    Ok(chosen
        .iter()
        .enumerate()
        .map(|(rank, &i)| Pick {
            x: [candidates[i][0], candidates[i][1], candidates[i][2]],
            sigma_kg: sigma[i],
            boundary: rank < n_boundary,
        })
        .collect())
}

/// Adds picks to `chosen` until it has `k`, each the candidate whose addition most reduces the
/// kriging variance summed over the reference points (the first [`IMSE_REFERENCE_POINTS`]
/// candidates): `Σ_r cov(x_r, c)² / v(c)`, with the posterior covariances updated after every
/// pick (and after the ones already in `chosen`) by the rank-one kriging update
/// `cov'(x, y) = cov(x, y) − cov(x, p) cov(p, y) / v(p)` (Sacks, Welch, Mitchell & Wynn,
/// *Stat. Sci.* 4, 409–423, 1989: the integrated-MSE design criterion).
fn imse_picks(
    s: &Surrogate,
    candidates: &[Vec<f64>],
    k: usize,
    chosen: &mut Vec<usize>,
    clear: &dyn Fn(usize, &[usize]) -> bool,
) -> Result<()> {
    let model = s.model();
    let mut ev = model.sigma_evaluator()?;
    let nc = candidates.len();
    let nr = nc.min(IMSE_REFERENCE_POINTS);
    let mut white = Vec::with_capacity(nc);
    let mut v = Vec::with_capacity(nc);
    for c in candidates {
        let (a, var) = ev.whitened_kernel(c)?;
        white.push(a);
        v.push(var);
    }
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let base_cov = |i: usize, j: usize| {
        model.kernel_between(&candidates[i], &candidates[j]) - dot(&white[i], &white[j])
    };
    // cov[r][c] for the reference points, and the rank-one factors of the picks so far
    let mut cov: Vec<Vec<f64>> = (0..nr)
        .map(|r| (0..nc).map(|c| base_cov(r, c)).collect())
        .collect();
    let mut factors: Vec<Vec<f64>> = Vec::new();
    let mut condition_on = |p: usize, cov: &mut Vec<Vec<f64>>, v: &mut Vec<f64>| {
        if v[p] <= 1e-14 {
            return;
        }
        let sp = v[p].sqrt();
        let w: Vec<f64> = (0..nc)
            .map(|c| {
                let prior: f64 = factors.iter().map(|u: &Vec<f64>| u[c] * u[p]).sum();
                (base_cov(c, p) - prior) / sp
            })
            .collect();
        for (c, vc) in v.iter_mut().enumerate() {
            *vc = (*vc - w[c] * w[c]).max(0.0);
        }
        for (r, row) in cov.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                *x -= w[r] * w[c];
            }
        }
        factors.push(w);
    };
    for &p in chosen.iter() {
        condition_on(p, &mut cov, &mut v);
    }
    while chosen.len() < k {
        let best = (0..nc)
            .filter(|&c| v[c] > 1e-14 && !chosen.contains(&c) && clear(c, chosen))
            .map(|c| (cov.iter().map(|row| row[c] * row[c]).sum::<f64>() / v[c], c))
            .max_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
        let Some((_, p)) = best else { break };
        chosen.push(p);
        condition_on(p, &mut cov, &mut v);
    }
    Ok(())
}

/// Solves an infill point from the stored solution of its nearest solved study sample, and
/// cold when there is none or that solve fails.
struct InfillSolver<'a, T: StrategyTag> {
    inner: StudySolver<T>,
    /// Study samples with a stored solution, and their normalised coordinates.
    base: Vec<(Vec<f64>, Tagged<T>)>,
    design: &'a StudyDesign,
}

impl<T: StrategyTag> InfillSolver<'_, T> {
    fn nearest(&self, sample: &Sample) -> Option<&Tagged<T>> {
        let u = self
            .design
            .domain
            .to_unit(&[sample.velocity_m_s, sample.fpa_deg, sample.third]);
        self.base
            .iter()
            .map(|(b, t)| {
                (
                    b.iter().zip(&u).map(|(p, q)| (p - q).powi(2)).sum::<f64>(),
                    t,
                )
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, t)| t)
    }
}

impl<T: StrategyTag> SampleSolver for InfillSolver<'_, T> {
    type Record = Tagged<T>;

    fn solve(&self, sample: &Sample, warm: Option<&Tagged<T>>, deadline: Instant) -> Tagged<T> {
        match warm {
            Some(_) => self.inner.solve(sample, warm, deadline),
            // the nearest stored solution as the parent: warm, cold when that fails
            None => self
                .inner
                .solve_from_parent(sample, self.nearest(sample), deadline),
        }
    }

    fn retry(
        &self,
        sample: &Sample,
        neighbours: &[&Tagged<T>],
        attempt: usize,
        deadline: Instant,
    ) -> Option<Tagged<T>> {
        self.inner.retry(sample, neighbours, attempt, deadline)
    }
}

fn solve_round<T: StrategyTag>(
    cfg: &Config,
    design: &StudyDesign,
    base: &[SolveRecord],
    (dir, fp): (&Path, &str),
    samples: &[Sample],
    opts: &BatchOptions,
) -> Result<Vec<SolveRecord>> {
    let solver = InfillSolver::<T> {
        inner: StudySolver::<T>::new(cfg)?,
        base: base
            .iter()
            .filter(|r| r.warm_start.is_some() && r.has_margin())
            .map(|r| {
                (
                    design.domain.to_unit(&[r.velocity_m_s, r.fpa_deg, r.third]),
                    Tagged::new(r.clone()),
                )
            })
            .collect(),
        design,
    };
    crate::batch::run_batch(dir, fp, samples, &solver, opts)?;
    Ok(load_records(dir, T::STRATEGY)?)
}

/// The parts of `design` whose box contains `x`.
fn parts_of(design: &StudyDesign, x: &[f64; 3]) -> Vec<usize> {
    let parts: Vec<usize> = design
        .parts
        .iter()
        .enumerate()
        .filter(|(_, d)| {
            d.bounds()
                .iter()
                .zip(x)
                .all(|(&(lo, hi), v)| *v >= lo - 1e-9 && *v <= hi + 1e-9)
        })
        .map(|(k, _)| k)
        .collect();
    if parts.is_empty() {
        vec![0]
    } else {
        parts
    }
}

/// The round's figures of merit from its fit and the test records.
fn round_report(
    round: usize,
    picks: &[Pick],
    solved: usize,
    (s, rep): (&Surrogate, &FitReport),
    records: &[SolveRecord],
    design: &StudyDesign,
) -> Result<RoundReport> {
    let mut mis = 0usize;
    let mut tests = 0usize;
    for r in records {
        let is_test = design
            .samples
            .get(r.id)
            .is_some_and(|smp| smp.kind == PointKind::Test);
        if is_test && r.has_margin() {
            tests += 1;
            let p = predict_study(s, &[r.velocity_m_s, r.fpa_deg, r.third])?;
            mis += usize::from(p.feasible != r.feasible);
        }
    }
    let design_solves = records
        .iter()
        .filter(|r| design.samples.get(r.id).is_some_and(|s| s.kind.is_design()))
        .count();
    Ok(RoundReport {
        round,
        added: picks.len(),
        boundary_picks: picks.iter().filter(|p| p.boundary).count(),
        solved,
        fitted: rep.fitted,
        design_solves,
        loocv_rmse_kg: rep.loocv_rmse_kg,
        test_rmse_kg: rep.test_rmse_kg,
        test_max_error_kg: rep.test_max_error_kg,
        boundary_misclassified: mis,
        test_points: tests,
        mean_sigma_of_picks_kg: if picks.is_empty() {
            f64::NAN
        } else {
            picks.iter().map(|p| p.sigma_kg).sum::<f64>() / picks.len() as f64
        },
    })
}

/// What `refine_study` did.
#[derive(Debug)]
pub struct RefineOutcome {
    /// One report per round, round 0 first.
    pub rounds: Vec<RoundReport>,
    /// The refined surrogate.
    pub surrogate: Surrogate,
    /// Its fit report.
    pub fit: FitReport,
    /// Where the refined files are.
    pub dir: PathBuf,
    /// The study's records and the infill records (ids after the study's samples).
    pub records: Vec<SolveRecord>,
    /// The configuration of the study.
    pub config: Config,
    /// Its strategy.
    pub strategy: Strategy,
}

/// Runs (or resumes) `opts.rounds` infill rounds on the study in `dir` (see the module docs).
pub fn refine_study(
    dir: &Path,
    opts: &RefineOptions,
    batch: &BatchOptions,
) -> Result<RefineOutcome> {
    let strategy = study_strategy(dir)?;
    let cfg = study_config(dir)?;
    let mut design = StudyDesign::from_config(&cfg, strategy)?;
    let mut records = load_records(dir, strategy)
        .with_context(|| format!("the records of `{}`", dir.display()))?;
    let base = records.clone();
    let params = RbfParams::default();
    let fit = |d: &StudyDesign, r: &[SolveRecord]| {
        fit_study(&cfg, d, r, &params).with_context(|| format!("fitting `{}`", dir.display()))
    };
    let rdir = dir.join(REFINE_DIR);
    std::fs::create_dir_all(&rdir)
        .with_context(|| format!("cannot create the folder `{}`", rdir.display()))?;
    let (mut s, mut rep) = fit(&design, &records)?;
    let mut reports = vec![round_report(0, &[], 0, (&s, &rep), &records, &design)?];
    for round in 1..=opts.rounds {
        let picks = pick_round(&cfg, &design, &s, &records, opts, round)?;
        let first_id = design.samples.len();
        let samples: Vec<Sample> = picks
            .iter()
            .enumerate()
            .map(|(k, p)| Sample {
                id: k,
                kind: PointKind::Lhs,
                parts: parts_of(&design, &p.x),
                velocity_m_s: p.x[0],
                fpa_deg: p.x[1],
                third: p.x[2],
            })
            .collect();
        let round_dir = rdir.join(format!("round_{round}"));
        std::fs::create_dir_all(&round_dir)
            .with_context(|| format!("cannot create the folder `{}`", round_dir.display()))?;
        let fp = study_fingerprint_of(&cfg, strategy, &samples)?;
        let new = match strategy {
            Strategy::Rtls => {
                solve_round::<RtlsTag>(&cfg, &design, &base, (&round_dir, &fp), &samples, batch)
            }
            Strategy::Drl => {
                solve_round::<DrlTag>(&cfg, &design, &base, (&round_dir, &fp), &samples, batch)
            }
        }
        .with_context(|| format!("refine round {round} in `{}`", round_dir.display()))?;
        let solved = new.iter().filter(|r| r.has_margin()).count();
        for (smp, mut r) in samples.iter().zip(new) {
            r.id = first_id + smp.id;
            r.kind = INFILL_KIND.to_string();
            records.push(r);
        }
        design.samples.extend(samples.into_iter().map(|mut smp| {
            smp.id += first_id;
            smp
        }));
        (s, rep) = fit(&design, &records)?;
        // every round's surrogate is kept: a later round is not always the better one
        s.save(round_dir.join(super::run::SURROGATE_FILE))?;
        reports.push(round_report(
            round,
            &picks,
            solved,
            (&s, &rep),
            &records,
            &design,
        )?);
    }
    write_outputs(&rdir, &s, &rep, &reports)?;
    Ok(RefineOutcome {
        rounds: reports,
        surrogate: s,
        fit: rep,
        dir: rdir,
        records,
        config: cfg,
        strategy,
    })
}

/// The candidates and picks of one round.
fn pick_round(
    cfg: &Config,
    design: &StudyDesign,
    s: &Surrogate,
    records: &[SolveRecord],
    opts: &RefineOptions,
    round: usize,
) -> Result<Vec<Pick>> {
    let fitted: Vec<Vec<f64>> = records
        .iter()
        .filter(|r| design.samples.get(r.id).is_some_and(|x| x.kind.is_design()))
        .map(|r| vec![r.velocity_m_s, r.fpa_deg, r.third])
        .collect();
    let units: Vec<Vec<f64>> = fitted.iter().map(|x| design.domain.to_unit(x)).collect();
    let spacing = mecomap_sampling::rms_nearest_neighbour_distance(&units).unwrap_or(1.0);
    let min_distance = 0.5 * spacing;
    let seed = mecomap_sampling::sub_seed(cfg.study.seed, 100 + round as u64);
    // Candidates keep clear of the samples by a quarter spacing (no near-duplicate centres);
    // the picks keep half a spacing from each other.
    let candidates = mecomap_sampling::random_points(
        &design.domain,
        opts.candidates,
        seed,
        &fitted,
        0.25 * spacing,
    )
    .or_else(|_| {
        mecomap_sampling::random_points(&design.domain, opts.candidates, seed, &fitted, 0.0)
    })
    .context("drawing the infill candidates")?;
    pick_points(s, &candidates, opts.points_per_round, min_distance)
}

fn write_outputs(
    rdir: &Path,
    s: &Surrogate,
    rep: &FitReport,
    reports: &[RoundReport],
) -> Result<()> {
    let write = |name: &str, text: String| {
        let p = rdir.join(name);
        crate::table::write_atomic(&p, text.as_bytes())
            .with_context(|| format!("cannot write `{}`", p.display()))
    };
    s.save(rdir.join(super::run::SURROGATE_FILE))?;
    write(
        super::run::FIT_REPORT_FILE,
        serde_json::to_string_pretty(rep).context("serialising the fit report")?,
    )?;
    write(
        REFINE_REPORT,
        serde_json::to_string_pretty(reports).context("serialising the rounds")?,
    )
}
