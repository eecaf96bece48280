//! The figures of a study folder (`mecomap map DIR`, and the last step of `mecomap run`):
//! the performance maps from the surrogate, the phase-structure map, the DRL landing-point map
//! and the trajectory spectra, written into `DIR/maps/` by [`crate::report`]; and the
//! strategy comparison of two studies into a `compare/` folder.
//!
//! A figure that cannot be drawn (e.g. too few solved samples for a landing-point map) is
//! reported and skipped: the other figures are still written.

use std::path::{Path, PathBuf};

use crate::config::{Config, Strategy};
use crate::report::{self, CompareSummary, TrajectoryTrace};
use crate::surrogate::Surrogate;

use super::record::SolveRecord;
use super::run::{load_records, study_config, study_strategy, SURROGATE_FILE};

/// Sub-folder of a study folder holding its figures.
pub const MAPS_DIR: &str = "maps";

/// What [`write_study_maps`] wrote, and what it skipped and why.
#[derive(Debug, Default)]
pub struct MapsOutcome {
    /// Files written (PNG and SVG).
    pub files: Vec<PathBuf>,
    /// Figures skipped, with the reason.
    pub skipped: Vec<String>,
}

/// Write every figure of one strategy's study into `dir/maps/`.
pub fn write_study_maps(
    cfg: &Config,
    strategy: Strategy,
    dir: &Path,
    surrogate: Option<&Surrogate>,
    records: &[SolveRecord],
    trajectories: &[TrajectoryTrace],
) -> MapsOutcome {
    let out = dir.join(MAPS_DIR);
    let mut o = MapsOutcome::default();
    let mut keep = |what: &str, r: report::Result<report::Figures>| match r {
        Ok(f) => o.files.extend(f.paths()),
        Err(e) => o.skipped.push(format!("{what}: {e}")),
    };
    match surrogate {
        Some(s) => {
            keep(
                "performance maps",
                report::performance_maps(cfg, strategy, s, records, &out),
            );
            keep(
                "uncertainty map",
                report::sigma_maps(cfg, strategy, s, records, &out),
            );
        }
        None => o
            .skipped
            .push("performance maps: no surrogate (the fit failed)".into()),
    }
    let mut keep = |what: &str, r: report::Result<report::Figures>| match r {
        Ok(f) => o.files.extend(f.paths()),
        Err(e) => o.skipped.push(format!("{what}: {e}")),
    };
    keep(
        "phase-structure map",
        report::structure_map(cfg, strategy, records, &out),
    );
    if strategy == Strategy::Drl {
        keep(
            "landing-point map",
            report::drl_landing_map(cfg, records, &out),
        );
    }
    if trajectories.is_empty() {
        o.skipped
            .push("trajectory spectra: no trajectories recorded".into());
    } else {
        let aero = report::aero_for_corridor(cfg).ok().flatten();
        let aero_ref = aero.as_ref().map(|a| a as &dyn crate::aero::AeroModel);
        keep(
            "trajectory spectra",
            report::trajectory_spectra(cfg, strategy, trajectories, aero_ref, &out),
        );
        match crate::aero::trim_corridor_for(cfg) {
            Ok(c) => keep(
                "trim corridor",
                report::trim_corridor_figure(cfg, strategy, trajectories, &c, &out),
            ),
            Err(e) => o.skipped.push(format!("trim corridor: {e}")),
        }
    }
    o
}

/// `mecomap map DIR`: the figures of a saved study folder, or of every strategy folder of a
/// run folder (and their comparison when both are present).
pub fn map_folder(dir: &Path) -> anyhow::Result<Vec<(PathBuf, MapsOutcome)>> {
    let studies: Vec<PathBuf> = if dir.join("samples.csv").exists() {
        vec![dir.to_path_buf()]
    } else {
        [Strategy::Rtls, Strategy::Drl]
            .into_iter()
            .map(|s| dir.join(s.name()))
            .filter(|d| d.join("samples.csv").exists())
            .collect()
    };
    if studies.is_empty() {
        anyhow::bail!(
            "{}: not a study folder (no samples.csv) nor a run folder (no rtls/ or drl/)",
            dir.display()
        );
    }
    let mut out = Vec::new();
    for d in studies {
        let strategy = study_strategy(&d)?;
        let cfg = study_config(&d)?;
        let records = load_records(&d, strategy)?;
        let sp = d.join(SURROGATE_FILE);
        let surrogate = if sp.exists() {
            Some(Surrogate::load(&sp).map_err(|e| anyhow::anyhow!("{}: {e}", sp.display()))?)
        } else {
            None
        };
        let traj = super::trajectories::load_traces(&d, &records).unwrap_or_default();
        let o = write_study_maps(&cfg, strategy, &d, surrogate.as_ref(), &records, &traj);
        out.push((d, o));
    }
    Ok(out)
}

/// `mecomap compare RTLS_DIR DRL_DIR --out DIR`: the comparison of two saved studies (the
/// comparison slices and grid from the RTLS study's configuration).
pub fn compare_folders(
    rtls_dir: &Path,
    drl_dir: &Path,
    out: &Path,
) -> anyhow::Result<CompareSummary> {
    for (d, want) in [(rtls_dir, Strategy::Rtls), (drl_dir, Strategy::Drl)] {
        let got = study_strategy(d)?;
        if got != want {
            anyhow::bail!(
                "{}: a {got} study, expected a {want} study in this position",
                d.display()
            );
        }
    }
    let cfg = study_config(rtls_dir)?;
    let load = |d: &Path| -> anyhow::Result<Surrogate> {
        let p = d.join(SURROGATE_FILE);
        Surrogate::load(&p).map_err(|e| {
            anyhow::anyhow!(
                "{}: {e} (run `mecomap fit {}` first)",
                p.display(),
                d.display()
            )
        })
    };
    let (r, d) = (load(rtls_dir)?, load(drl_dir)?);
    Ok(report::compare(&cfg, &r, &d, out)?)
}
