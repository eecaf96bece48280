//! One strategy's study, end to end (SPEC §1, §6 `mecomap run`): design → batch of solves →
//! surrogate, in a study folder
//!
//! ```text
//! DIR/config.toml        the effective configuration (every key, defaults included)
//! DIR/samples.csv|.parquet   the design (SPEC §6 columns)
//! DIR/study.json, journal.jsonl   the batch's fingerprint and journal (resumable)
//! DIR/solutions.csv|.parquet      one row per sample (SPEC §5)
//! DIR/polish.json        the polishing report (`solver.polish_neighbours` > 0)
//! DIR/outliers.json      the outlier pass (see below)
//! DIR/surrogate.json     the RBF model of the landing mass with its validation
//! DIR/fit.json           the fit report (ε, LOOCV and test errors, conditioning)
//! ```
//!
//! **Outlier pass** (with [`BatchOptions::outlier_neighbours`] = n > 0 and no polishing of
//! every sample): the solved samples, design and test points, whose margin is off the local plane through their
//! neighbours by more than [`OUTLIER_SIGMAS`] local robust standard deviations
//! ([`super::fit::loo_outliers`]) — a worse local optimum than their neighbours', typically —
//! are re-solved warm from each of their n nearest solved neighbours (the batch's polishing
//! restricted to them), the better optimum is kept, and the surrogate is fitted to the result.
//! The pass also re-solves, the same way, every solved sample whose loads on the re-propagated
//! trajectory still exceed SPEC's 0.1 % after its solves ([`SolveRecord::flown_over_tolerance`]:
//! the mesh refinement's passes ran out, or oscillated, before the loads came within it): a
//! neighbour's solution starts it on another path through the refinement, and a re-solve
//! within the tolerance ranks above one over it ([`SolveRecord::better_than`]).
//! The flags come from the records before any polishing, so a resumed run flags the same
//! samples and solves nothing again. `outliers.json` lists the
//! flagged samples with their errors, the samples over the load tolerance, and the polishing
//! summary (improved, by how much).
//!
//! The fingerprint that guards a resumed run covers the configuration without its `[maps]`
//! section and study name (which change figures, not solves) and the sample list.

use std::path::{Path, PathBuf};

use crate::batch::{final_records, run_batch, BatchOptions, BatchSummary};
use crate::config::{Config, Strategy};
use crate::surrogate::{RbfParams, Surrogate};

use super::fit::{fit_study, FitReport};
use super::record::{DrlTag, RtlsTag, SolveRecord, Tagged};
use super::solve::StudySolver;
use crate::batch::design::StudyDesign;
use crate::table::write_atomic;

/// File name of the effective configuration in a study folder.
pub const CONFIG_FILE: &str = "config.toml";
/// File name of the surrogate in a study folder.
pub const SURROGATE_FILE: &str = "surrogate.json";
/// File name of the fit report in a study folder.
pub const FIT_REPORT_FILE: &str = "fit.json";

/// File name of the outlier-pass report in a study folder.
pub const OUTLIERS_FILE: &str = "outliers.json";
/// The offset from the neighbours' local plane, in local robust standard deviations, above
/// which a sample is re-solved by the outlier pass.
pub const OUTLIER_SIGMAS: f64 = 3.0;

/// One sample flagged by the outlier pass.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FlaggedSample {
    /// Sample id.
    pub id: usize,
    /// Its offset from the local plane through its neighbours, before the pass, kg.
    pub residual_kg: f64,
    /// The local error scale it is measured against, kg.
    pub local_sigma_kg: f64,
}

/// `outliers.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct OutlierReport {
    /// The threshold, in σ.
    pub threshold_sigmas: f64,
    /// Neighbours each flagged sample is re-solved from.
    pub neighbours: usize,
    /// The flagged samples, largest ratio first.
    pub flagged: Vec<FlaggedSample>,
    /// Samples re-solved because their re-propagated loads exceed the 0.1 % path tolerance
    /// (not flagged as off the trend), ascending.
    pub over_load_tolerance: Vec<usize>,
    /// The re-solves (`None` when nothing was flagged).
    pub resolves: Option<Resolves>,
}

/// What the outlier pass's re-solves changed (the polishing summary without this run's
/// attempt count and wall time, so that the report is the same on a resumed run).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Resolves {
    /// Re-solves in the journal.
    pub attempts: usize,
    /// Flagged ids whose final record is a re-solve (a better optimum).
    pub improved_ids: Vec<usize>,
    /// Sum of the landing-mass improvements, kg.
    pub total_improvement_kg: f64,
    /// The largest improvement, kg (0 when none).
    pub largest_improvement_kg: f64,
    /// Per improved id: the neighbour, the margin before and after.
    pub improvements: Vec<crate::batch::PolishImprovement>,
}

impl OutlierReport {
    /// One line for the console.
    pub fn summary(&self) -> String {
        match &self.resolves {
            None => format!(
                "outlier pass: no sample off its neighbours' trend by more than {}σ or over the \
                 load tolerance",
                self.threshold_sigmas
            ),
            Some(r) => format!(
                "outlier pass: {} sample(s) off their neighbours' trend by more than {}σ and {} \
                 over the load tolerance re-solved from {} neighbours: {} improved (total {:.2} \
                 kg, largest {:.2} kg)",
                self.flagged.len(),
                self.threshold_sigmas,
                self.over_load_tolerance.len(),
                self.neighbours,
                r.improved_ids.len(),
                r.total_improvement_kg,
                r.largest_improvement_kg
            ),
        }
    }
}

/// What [`run_strategy`] did.
#[derive(Debug)]
pub struct StrategyOutcome {
    /// Strategy.
    pub strategy: Strategy,
    /// Study folder.
    pub dir: PathBuf,
    /// The batch's summary.
    pub batch: BatchSummary,
    /// The surrogate and its report, or why it could not be fitted.
    pub fit: std::result::Result<(Surrogate, FitReport), String>,
    /// The final records.
    pub records: Vec<SolveRecord>,
    /// The outlier pass, when it ran.
    pub outliers: Option<OutlierReport>,
}

/// The text the study fingerprint is computed from: the configuration of one strategy with
/// the figure-only keys reset.
pub fn solve_config_text(cfg: &Config, strategy: Strategy) -> String {
    let mut c = cfg.clone();
    c.maps = Default::default();
    c.study.name = String::new();
    c.study.strategies = vec![strategy];
    // polishing comes after the rounds and only adds journal entries: a study may be polished
    // (or polished from more neighbours) by running it again with a larger value
    c.solver.polish_neighbours = 0;
    // exact or differenced second derivatives, and the refinement's start from carried
    // multipliers, change how an optimum of the same transcribed problem is found, not the
    // problem: a study may be resumed with either (each key's name is unique in the file)
    c.to_toml_string()
        .lines()
        .filter(|l| {
            let l = l.trim_start();
            !l.starts_with("hessian = ") && !l.starts_with("refine_carried_multipliers = ")
        })
        .map(|l| format!("{l}\n"))
        .collect()
}

/// The contents of the model files a configuration names (the trimmed aerodynamic table of
/// `[vehicle.aero] trimmed_table`, when set), for the study fingerprint: a table edited in
/// place changes the study.
pub fn model_files(cfg: &Config) -> anyhow::Result<Vec<Vec<u8>>> {
    use anyhow::Context;
    let table = &cfg.vehicle.aero.trimmed_table;
    if table.is_empty() {
        return Ok(Vec::new());
    }
    let bytes = std::fs::read(table)
        .with_context(|| format!("[vehicle.aero] trimmed_table = {table:?}: cannot read"))?;
    Ok(vec![bytes])
}

/// The fingerprint of the study of `strategy` ([`crate::batch::study_fingerprint`]): the
/// configuration text of [`solve_config_text`], the samples and the model files
/// ([`model_files`]).
pub fn study_fingerprint_of(
    cfg: &Config,
    strategy: Strategy,
    samples: &[crate::batch::Sample],
) -> anyhow::Result<String> {
    let files = model_files(cfg)?;
    let bytes: Vec<&[u8]> = files.iter().map(Vec::as_slice).collect();
    Ok(crate::batch::study_fingerprint(
        &solve_config_text(cfg, strategy),
        samples,
        &bytes,
    ))
}

/// Run (or resume) the study of `strategy` in `dir`: write the design and the configuration,
/// solve every pending sample, fit and save the surrogate.
pub fn run_strategy(
    cfg: &Config,
    strategy: Strategy,
    dir: &Path,
    opts: &BatchOptions,
) -> anyhow::Result<StrategyOutcome> {
    use anyhow::Context;
    let design = StudyDesign::from_config(cfg, strategy)?;
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    design.write(dir)?;
    let cpath = dir.join(CONFIG_FILE);
    write_atomic(&cpath, cfg.to_toml_string().as_bytes())
        .with_context(|| format!("{}: cannot write", cpath.display()))?;
    let fp = study_fingerprint_of(cfg, strategy, &design.samples)?;
    // the polishing pass (`solver.polish_neighbours`), when the caller did not set one
    let mut opts = opts.clone();
    if opts.polish_neighbours == 0 {
        opts.polish_neighbours = cfg.solver.polish_neighbours as usize;
    }
    if cfg.solver.warm_start_tree && opts.warm_tree_centre.is_none() {
        let nom = crate::meco::MecoInputs::nominal(cfg, strategy);
        opts.warm_tree_centre = Some([nom.velocity_m_s, nom.fpa_deg, nom.third]);
    }
    let opts = &opts;
    let (mut batch, mut records) = solve_samples(cfg, strategy, dir, &fp, &design.samples, opts)?;
    if opts.shard.is_some() {
        return Ok(StrategyOutcome {
            strategy,
            dir: dir.to_path_buf(),
            batch,
            fit: Err(
                "a shard is not fitted: merge the shards (`mecomap merge`), then `mecomap fit`"
                    .into(),
            ),
            records,
            outliers: None,
        });
    }
    let outliers = if opts.outlier_neighbours > 0 && opts.polish_neighbours == 0 {
        let (report, polished) = outlier_pass(cfg, strategy, (dir, &fp), &design, opts)?;
        if let Some((mut b, r)) = polished {
            // the pass's batch knows the final records; the rounds' figures are the first run's
            b.attempts += batch.attempts;
            b.over_budget += batch.over_budget;
            b.elapsed_s += batch.elapsed_s;
            b.already_done = batch.already_done;
            b.recovered_by_retry = batch.recovered_by_retry;
            (batch, records) = (b, r);
        }
        Some(report)
    } else {
        None
    };
    let fit = fit_and_save(cfg, &design, &records, dir);
    Ok(StrategyOutcome {
        strategy,
        dir: dir.to_path_buf(),
        batch,
        fit,
        records,
        outliers,
    })
}

/// The batch summary and the final records after the outlier pass's re-solves.
type Polished = (BatchSummary, Vec<SolveRecord>);

/// The outlier pass of the module docs: flags from the fit of the pre-polish records,
/// re-solves of the flagged samples, `outliers.json`. Returns the report and, when samples were
/// re-solved, the batch summary and the final records after the pass.
fn outlier_pass(
    cfg: &Config,
    strategy: Strategy,
    (dir, fp): (&Path, &str),
    design: &StudyDesign,
    opts: &BatchOptions,
) -> anyhow::Result<(OutlierReport, Option<Polished>)> {
    use anyhow::Context;
    let pre = match strategy {
        Strategy::Rtls => crate::batch::pre_polish_records::<Tagged<RtlsTag>>(dir)?
            .into_iter()
            .map(|t| t.record)
            .collect::<Vec<_>>(),
        Strategy::Drl => crate::batch::pre_polish_records::<Tagged<DrlTag>>(dir)?
            .into_iter()
            .map(|t| t.record)
            .collect(),
    };
    let flagged = super::fit::loo_outliers(design, &pre, OUTLIER_SIGMAS);
    let over_load_tolerance = over_load_tolerance(&pre, &flagged);
    let mut report = OutlierReport {
        threshold_sigmas: OUTLIER_SIGMAS,
        neighbours: opts.outlier_neighbours,
        flagged: flagged
            .iter()
            .map(|&(id, e, sigma)| FlaggedSample {
                id,
                residual_kg: e,
                local_sigma_kg: sigma,
            })
            .collect(),
        over_load_tolerance: over_load_tolerance.clone(),
        resolves: None,
    };
    let polished = if flagged.is_empty() && over_load_tolerance.is_empty() {
        None
    } else {
        let mut ids: Vec<usize> = flagged.iter().map(|f| f.0).collect();
        ids.extend(over_load_tolerance);
        ids.sort_unstable();
        let mut o = opts.clone();
        o.polish_neighbours = opts.outlier_neighbours;
        o.polish_only = Some(ids);
        let (b, r) = solve_samples(cfg, strategy, dir, fp, &design.samples, &o)
            .context("the outlier pass")?;
        report.resolves = b.polish.as_ref().map(|p| Resolves {
            attempts: p.attempts_total,
            improved_ids: p.improved_ids.clone(),
            total_improvement_kg: p.total_improvement,
            largest_improvement_kg: p.largest_improvement,
            improvements: p.improvements.clone(),
        });
        Some((b, r))
    };
    let path = dir.join(OUTLIERS_FILE);
    let json = serde_json::to_string_pretty(&report).context("serialising the outlier report")?;
    write_atomic(&path, json.as_bytes())
        .with_context(|| format!("cannot write `{}`", path.display()))?;
    Ok((report, polished))
}

/// The ids, ascending, of the records whose re-propagated loads exceed the path tolerance
/// ([`SolveRecord::flown_over_tolerance`]) and that are not among the `flagged` outliers
/// (id, residual, σ).
fn over_load_tolerance(records: &[SolveRecord], flagged: &[(usize, f64, f64)]) -> Vec<usize> {
    let mut ids: Vec<usize> = records
        .iter()
        .filter(|r| r.flown_over_tolerance && !flagged.iter().any(|f| f.0 == r.id))
        .map(|r| r.id)
        .collect();
    ids.sort_unstable();
    ids
}

/// Solves (or resumes) `samples` of `strategy` in the journalled batch of `dir` with the
/// fingerprint `fp`, and returns the batch summary and the final records.
pub fn solve_samples(
    cfg: &Config,
    strategy: Strategy,
    dir: &Path,
    fp: &str,
    samples: &[crate::batch::Sample],
    opts: &BatchOptions,
) -> anyhow::Result<(crate::batch::BatchSummary, Vec<SolveRecord>)> {
    let batch = match strategy {
        Strategy::Rtls => run_batch(dir, fp, samples, &StudySolver::<RtlsTag>::new(cfg)?, opts)?,
        Strategy::Drl => run_batch(dir, fp, samples, &StudySolver::<DrlTag>::new(cfg)?, opts)?,
    };
    Ok((batch, load_records(dir, strategy)?))
}

/// The final records of a study folder: from its journal, or from its `solutions.csv` when
/// the folder has no journal (a curated copy such as `results/paper/rtls`).
pub fn load_records(dir: &Path, strategy: Strategy) -> crate::batch::Result<Vec<SolveRecord>> {
    // a curated folder keeps solutions.csv without the journal
    let csv = dir.join(crate::batch::SOLUTIONS_FILE);
    if !dir.join(crate::batch::JOURNAL_FILE).exists() && csv.exists() {
        return SolveRecord::read_csv(&csv, strategy).map_err(crate::batch::BatchError::Records);
    }
    Ok(match strategy {
        Strategy::Rtls => final_records::<Tagged<RtlsTag>>(dir)?
            .into_iter()
            .map(|t| t.record)
            .collect(),
        Strategy::Drl => final_records::<Tagged<DrlTag>>(dir)?
            .into_iter()
            .map(|t| t.record)
            .collect(),
    })
}

/// The strategy of a study folder, from the third column of its `samples.csv`.
pub fn study_strategy(dir: &Path) -> anyhow::Result<Strategy> {
    use anyhow::Context;
    let p = dir.join("samples.csv");
    let text = std::fs::read_to_string(&p).with_context(|| {
        format!(
            "{}: cannot read (is {} a study folder?)",
            p.display(),
            dir.display()
        )
    })?;
    let head = text.lines().next().unwrap_or("");
    if head.contains("downrange_km") {
        Ok(Strategy::Rtls)
    } else if head.contains("altitude_km") {
        Ok(Strategy::Drl)
    } else {
        anyhow::bail!(
            "{}: expected a downrange_km or altitude_km column",
            p.display()
        )
    }
}

/// The configuration saved in a study folder.
pub fn study_config(dir: &Path) -> anyhow::Result<Config> {
    let p = dir.join(CONFIG_FILE);
    Ok(Config::from_file(&p)?)
}

/// Fit the study surrogate from a study folder's records and save it (`surrogate.json`,
/// `fit.json`); the error is returned as text (an unfit study is reported, not fatal).
pub fn fit_and_save(
    cfg: &Config,
    design: &StudyDesign,
    records: &[SolveRecord],
    dir: &Path,
) -> std::result::Result<(Surrogate, FitReport), String> {
    let (s, report) =
        fit_study(cfg, design, records, &RbfParams::default()).map_err(|e| e.to_string())?;
    let p = dir.join(SURROGATE_FILE);
    s.save(&p).map_err(|e| format!("{}: {e}", p.display()))?;
    let rp = dir.join(FIT_REPORT_FILE);
    let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    write_atomic(&rp, json.as_bytes()).map_err(|e| format!("{}: {e}", rp.display()))?;
    Ok((s, report))
}

/// Refit a saved study (`mecomap fit STUDY`).
pub fn refit_study(dir: &Path) -> anyhow::Result<(Surrogate, FitReport)> {
    let strategy = study_strategy(dir)?;
    let cfg = study_config(dir)?;
    let design = StudyDesign::from_config(&cfg, strategy)?;
    let records = load_records(dir, strategy)?;
    if records.is_empty() {
        anyhow::bail!(
            "{}: the study has no solved samples yet (run it first)",
            dir.display()
        );
    }
    fit_and_save(&cfg, &design, &records, dir).map_err(|e| anyhow::anyhow!(e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The resume fingerprint's configuration text is the same for exact and differenced
    /// second derivatives and with or without the refinement's carried multipliers, and
    /// changes with a solver tolerance.
    #[test]
    fn the_fingerprint_text_leaves_out_the_solve_path_choices_only() {
        let cfg = Config::default();
        let mut fd = cfg.clone();
        fd.solver.hessian = crate::config::HessianChoice::FiniteDifference;
        fd.solver.refine_carried_multipliers = true;
        let text = solve_config_text(&cfg, Strategy::Drl);
        assert_eq!(text, solve_config_text(&fd, Strategy::Drl));
        assert!(text.contains("kkt_tolerance = ") && text.ends_with('\n'));
        let mut tol = cfg.clone();
        tol.solver.kkt_tolerance = 1e-8;
        assert_ne!(text, solve_config_text(&tol, Strategy::Drl));
    }

    /// The outlier pass re-solves the samples whose flown loads exceed the path tolerance,
    /// once each: not those within it, and not again those already flagged as off the trend.
    #[test]
    fn samples_over_the_load_tolerance_join_the_outlier_pass() {
        let rec = |id: usize, over: bool| {
            let mut r = SolveRecord::failed(id, "optimal", "");
            r.feasible = true;
            r.flown_over_tolerance = over;
            r
        };
        let records = vec![rec(4, true), rec(1, false), rec(7, true), rec(2, true)];
        let flagged = vec![(7, -40.0, 5.0)];
        assert_eq!(over_load_tolerance(&records, &flagged), vec![2, 4]);
        assert!(over_load_tolerance(&records[1..2], &[]).is_empty());
    }
}
