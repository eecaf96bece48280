//! `mecomap run`, `mecomap fit STUDY`: the study pipeline of [`crate::study::run`] from the
//! command line, with a closing summary.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::batch::BatchOptions;
use crate::config::{Config, Strategy};
use crate::study::run::{refit_study, run_strategy, StrategyOutcome};

/// The configuration `mecomap run` uses without an argument.
pub const DEFAULT_RUN_CONFIG: &str = "configs/paper.toml";

/// The batch options of a command: `--jobs` (0 = all cores), the configuration's time budget
/// and multistart retries, the progress bar unless `--quiet`.
fn batch_options(cfg: &Config, jobs: Option<usize>, quiet: bool) -> BatchOptions {
    BatchOptions {
        jobs: jobs.unwrap_or(0),
        time_budget_s: cfg.solver.time_budget_s,
        retries: cfg.solver.multistarts as usize,
        progress: !quiet,
        ..BatchOptions::default()
    }
}

/// Neighbours each outlier is re-solved from by `run` (unless `--no-outlier-pass`).
pub const OUTLIER_NEIGHBOURS: usize = 4;

/// `mecomap run [CONFIG] [--out DIR] [--jobs N] [--shard K/N] [--quiet] [--resume-anyway]
/// [--no-outlier-pass]`; `flags` = (`--quiet`, `--resume-anyway`, `--no-outlier-pass`).
pub fn run_cmd(
    config: Option<&Path>,
    out: Option<&Path>,
    jobs: Option<usize>,
    shard: Option<crate::batch::Shard>,
    (quiet, resume_anyway, no_outlier_pass): (bool, bool, bool),
) -> Result<()> {
    let cpath = config
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(DEFAULT_RUN_CONFIG));
    if !cpath.exists() {
        anyhow::bail!(
            "{}: no such configuration file{}",
            cpath.display(),
            if config.is_none() {
                " (the default of `mecomap run`; run from the repository root or name a CONFIG)"
            } else {
                ""
            }
        );
    }
    let cfg = Config::from_file(&cpath)?;
    let out = out.map(Path::to_path_buf).unwrap_or_else(|| {
        let name = if cfg.study.name.is_empty() {
            cpath
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "study".into())
        } else {
            cfg.study.name.clone()
        };
        PathBuf::from("results").join(name)
    });
    if jobs == Some(0) {
        anyhow::bail!("--jobs: expected at least 1 worker");
    }
    let opts = BatchOptions {
        shard,
        resume_other_version: resume_anyway,
        outlier_neighbours: if no_outlier_pass {
            0
        } else {
            OUTLIER_NEIGHBOURS
        },
        ..batch_options(&cfg, jobs, quiet)
    };
    let t0 = std::time::Instant::now();
    eprintln!(
        "mecomap run {} → {} ({} strateg{})",
        cpath.display(),
        out.display(),
        cfg.study.strategies.len(),
        if cfg.study.strategies.len() == 1 {
            "y"
        } else {
            "ies"
        }
    );
    let mut outcomes = Vec::new();
    for &s in &cfg.study.strategies {
        let dir = out.join(s.name());
        eprintln!("{s}: solving into {}", dir.display());
        let o = run_strategy(&cfg, s, &dir, &opts)
            .with_context(|| format!("{s} study in {}", dir.display()))?;
        println!("{}", strategy_line(&o));
        if shard.is_none() {
            let traces =
                crate::study::trajectories::load_traces(&o.dir, &o.records).unwrap_or_default();
            let m = crate::study::maps::write_study_maps(
                &cfg,
                s,
                &o.dir,
                o.fit.as_ref().ok().map(|(s, _)| s),
                &o.records,
                &traces,
            );
            print_maps(&o.dir, &m);
        }
        outcomes.push(o);
    }
    let fitted = |s: Strategy| {
        outcomes
            .iter()
            .find(|o| o.strategy == s && o.fit.is_ok())
            .map(|o| o.dir.clone())
    };
    let cmp = match (fitted(Strategy::Rtls), fitted(Strategy::Drl)) {
        (Some(r), Some(d)) => Some(compare_cmd(&r, &d, &out.join("compare"))?),
        _ => None,
    };
    let elapsed = t0.elapsed().as_secs_f64();
    if shard.is_none() {
        let note = format!(
            "`mecomap run {}` took {elapsed:.0} s with {} worker(s) on this machine.",
            cpath.display(),
            if opts.jobs == 0 {
                std::thread::available_parallelism().map_or(1, |n| n.get())
            } else {
                opts.jobs
            }
        );
        write_findings(&out, cmp.as_ref(), Some(&note))?;
    }
    println!("done in {elapsed:.1} s; results in {}", out.display());
    Ok(())
}

/// Writes `out/summary.md` and `out/findings.json`: this run's findings beside seed 001's
/// ([`crate::report::claims`]), from the fitted studies `out/rtls` and `out/drl` present.
pub fn write_findings(
    out: &Path,
    cmp: Option<&crate::report::CompareSummary>,
    note: Option<&str>,
) -> Result<()> {
    let mut found = Vec::new();
    for s in [Strategy::Rtls, Strategy::Drl] {
        let dir = out.join(s.name());
        let sp = dir.join(crate::study::run::SURROGATE_FILE);
        if !sp.exists() {
            found.push(None);
            continue;
        }
        let cfg = crate::study::run::study_config(&dir)?;
        let sur =
            crate::surrogate::Surrogate::load(&sp).with_context(|| format!("{}", sp.display()))?;
        let records = crate::study::run::load_records(&dir, s)?;
        found.push(Some(crate::report::strategy_findings(
            &cfg, s, &sur, &records, 21,
        )?));
    }
    if found.iter().all(Option::is_none) {
        return Ok(());
    }
    let title = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    let mut md = crate::report::findings_markdown(
        &format!("mecomap run `{title}`"),
        found[0].as_ref(),
        found[1].as_ref(),
        cmp,
    );
    if let Some(n) = note {
        md.push_str(&format!("\n{n}\n"));
    }
    let path = out.join("summary.md");
    crate::table::write_atomic(&path, md.as_bytes())
        .with_context(|| format!("{}", path.display()))?;
    let claims = crate::report::claims(found[0].as_ref(), found[1].as_ref(), cmp);
    let json = serde_json::json!({
        "rtls": found[0],
        "drl": found[1],
        "claims": claims,
        "note": note,
    });
    let jpath = out.join("findings.json");
    crate::table::write_atomic(
        &jpath,
        (serde_json::to_string_pretty(&json)? + "\n").as_bytes(),
    )
    .with_context(|| format!("{}", jpath.display()))?;
    println!("findings beside seed 001 → {}", path.display());
    Ok(())
}

/// One line per strategy for the closing summary.
fn strategy_line(o: &StrategyOutcome) -> String {
    let feasible = o.records.iter().filter(|r| r.feasible).count();
    let fit = match &o.fit {
        Ok((_, rep)) => format!(
            "surrogate: ε = {:.3}, LOOCV RMSE {:.2} kg, test RMSE {:.2} kg (max {:.2} kg) → {}\n  {}",
            rep.epsilon,
            rep.loocv_rmse_kg,
            rep.test_rmse_kg,
            rep.test_max_error_kg,
            o.dir.join(crate::study::run::SURROGATE_FILE).display(),
            rep.sigma_summary()
        ),
        Err(e) => format!("surrogate not fitted: {e}"),
    };
    let outliers = o
        .outliers
        .as_ref()
        .map_or(String::new(), |r| format!("\n  {}", r.summary()));
    format!(
        "{}: {} — {feasible} feasible of {} samples; {fit}{outliers}",
        o.strategy,
        o.batch,
        o.records.len()
    )
}

/// `mecomap fit STUDY`: refit the surrogate of a saved study folder.
pub fn fit_study_cmd(dir: &Path) -> Result<()> {
    let (_, rep) = refit_study(dir)?;
    println!(
        "{}: surrogate refitted: ε = {:.3}, LOOCV RMSE {:.2} kg, test RMSE {:.2} kg (max {:.2} kg) → {}",
        dir.display(),
        rep.epsilon,
        rep.loocv_rmse_kg,
        rep.test_rmse_kg,
        rep.test_max_error_kg,
        dir.join(crate::study::run::SURROGATE_FILE).display()
    );
    println!("{}", rep.shape_summary());
    println!("{}", rep.sigma_summary());
    Ok(())
}

/// `mecomap map DIR`.
pub fn map_cmd(dir: &Path) -> Result<()> {
    for (d, o) in crate::study::maps::map_folder(dir)? {
        print_maps(&d, &o);
    }
    if let (Some(r), Some(dd)) = (
        [dir.join("rtls")]
            .into_iter()
            .find(|p| p.join("surrogate.json").exists()),
        [dir.join("drl")]
            .into_iter()
            .find(|p| p.join("surrogate.json").exists()),
    ) {
        let cmp = compare_cmd(&r, &dd, &dir.join("compare"))?;
        write_findings(dir, Some(&cmp), None)?;
    } else if dir.join("rtls").exists() || dir.join("drl").exists() {
        write_findings(dir, None, None)?;
    }
    Ok(())
}

fn print_maps(dir: &Path, o: &crate::study::maps::MapsOutcome) {
    println!(
        "{}: {} figure files in {}",
        dir.display(),
        o.files.len(),
        dir.join(crate::study::maps::MAPS_DIR).display()
    );
    for s in &o.skipped {
        println!("  skipped {s}");
    }
}

/// `mecomap compare RTLS_DIR DRL_DIR --out DIR`.
pub fn compare_cmd(rtls: &Path, drl: &Path, out: &Path) -> Result<crate::report::CompareSummary> {
    let s = crate::study::maps::compare_folders(rtls, drl, out)?;
    println!(
        "comparison at {} km downrange (RTLS) / {} km altitude (DRL) → {}",
        s.rtls_downrange_km,
        s.drl_altitude_km,
        out.join("summary.md").display()
    );
    for r in &s.regions {
        if r.fraction > 0.0 {
            println!("  {:<45} {:6.1} %", r.label, 100.0 * r.fraction);
        }
    }
    if let Some(d) = s.mean_propellant_difference_drl_minus_rtls_kg {
        println!("  mean propellant DRL − RTLS where both are feasible: {d:+.1} kg");
    }
    Ok(s)
}

/// `mecomap dispersion CONFIG [--out DIR] [--jobs N] [--quiet]`.
pub fn dispersion_cmd(
    config: &Path,
    out: Option<&Path>,
    jobs: Option<usize>,
    quiet: bool,
) -> Result<()> {
    use crate::study::dispersion::{headline, run_dispersion};
    let dcfg = crate::config::dispersion::DispersionConfig::from_file(config)?;
    if jobs == Some(0) {
        anyhow::bail!("--jobs: expected at least 1 worker");
    }
    let out = out.map(Path::to_path_buf).unwrap_or_else(|| {
        let stem = config
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "dispersion".into());
        PathBuf::from("results").join(stem)
    });
    let study_cfg = crate::study::run::study_config(&dcfg.study)?;
    let opts = batch_options(&study_cfg, jobs, quiet);
    eprintln!(
        "mecomap dispersion {} → {} ({} draws, {} re-solved)",
        config.display(),
        out.display(),
        dcfg.samples,
        dcfg.verify
    );
    let o = run_dispersion(&dcfg, config, &out, &opts)?;
    let s = &o.summary;
    println!("{}", headline(s));
    println!(
        "propellant required: P50 {:.1} kg, P95 {:.1} kg, P99 {:.1} kg (mean {:.1} kg; mean 1σ of \
         the surrogate {:.2} kg; {:.1} % of the draws outside the study's domain)",
        s.propellant_p50_kg,
        s.propellant_p95_kg,
        s.propellant_p99_kg,
        s.propellant_mean_kg,
        s.mean_sigma_kg,
        100.0 * s.outside_domain_fraction
    );
    if let Some(v) = &s.verified {
        println!(
            "verified: {} of {} re-solved draws with a margin; errors within 1σ: {:.0} %, within \
             2σ: {:.0} %; RMS error {:.2} kg (max {:.2} kg); feasibility verdicts agree: {:.0} %",
            v.solved,
            v.requested,
            100.0 * v.within_1_sigma,
            100.0 * v.within_2_sigma,
            v.rmse_kg,
            v.max_abs_error_kg,
            100.0 * v.feasibility_agreement
        );
    }
    for f in &o.skipped {
        println!("  skipped {f}");
    }
    println!("wrote {} files to {}", o.files.len(), out.display());
    Ok(())
}

/// `mecomap refine STUDY [--rounds R] [--points K] [--candidates C] [--jobs N] [--quiet]`.
pub fn refine_cmd(
    study: &Path,
    opts: &crate::study::refine::RefineOptions,
    jobs: Option<usize>,
    quiet: bool,
) -> Result<()> {
    if jobs == Some(0) {
        anyhow::bail!("--jobs: expected at least 1 worker");
    }
    if opts.rounds == 0 || opts.points_per_round == 0 {
        anyhow::bail!("--rounds and --points: expected at least 1");
    }
    if opts.candidates < opts.points_per_round {
        anyhow::bail!(
            "--candidates: expected at least --points ({}), got {}",
            opts.points_per_round,
            opts.candidates
        );
    }
    let cfg = crate::study::run::study_config(study)?;
    let batch = batch_options(&cfg, jobs, quiet);
    eprintln!(
        "mecomap refine {}: {} round(s) of {} point(s) → {}",
        study.display(),
        opts.rounds,
        opts.points_per_round,
        study.join(crate::study::refine::REFINE_DIR).display()
    );
    let o = crate::study::refine::refine_study(study, opts, &batch)?;
    println!("round  added  boundary  solved  fitted  test RMSE [kg]  max [kg]  misclassified");
    for r in &o.rounds {
        println!(
            "{:>5}  {:>5}  {:>8}  {:>6}  {:>6}  {:>14.3}  {:>8.3}  {:>6} of {}",
            r.round,
            r.added,
            r.boundary_picks,
            r.solved,
            r.fitted,
            r.test_rmse_kg,
            r.test_max_error_kg,
            r.boundary_misclassified,
            r.test_points
        );
    }
    let traces = crate::study::trajectories::load_traces(study, &o.records).unwrap_or_default();
    let m = crate::study::maps::write_study_maps(
        &o.config,
        o.strategy,
        &o.dir,
        Some(&o.surrogate),
        &o.records,
        &traces,
    );
    print_maps(&o.dir, &m);
    println!("{}", o.fit.sigma_summary());
    println!(
        "wrote {}",
        o.dir.join(crate::study::refine::REFINE_REPORT).display()
    );
    Ok(())
}
