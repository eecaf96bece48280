//! Operational maps from the solve records (SPEC §5):
//!
//! * where the DRL barge must wait — the great-circle distance of the landing point from the
//!   launch site, and the landing longitude and latitude, over the MECO (velocity, FPA) domain:
//!   a Gaussian RBF (same model as the study surrogate, ε by Rippa's LOOCV) fitted to the solved
//!   records over (velocity, FPA, altitude), cut at the configured altitudes;
//! * which phase structure won (with or without an entry burn, seed 001 §5.1): each
//!   (velocity, FPA) node takes the class of the nearest sample in normalised (velocity, FPA)
//!   (a Voronoi partition of the samples projected along the third variable).

use std::path::Path;

use mecomap_maps::{
    Category, CategoryGrid, ColourBar, Contours, Grid2, HeatmapFigure, Marker, RegionMapFigure,
    Rgb, Scatter, SmallMultiples,
};

use super::performance::{fpa_axis, sample_overlays, velocity_axis};
use super::{
    maps_err, nearest_slice, render_fig, resolution, strategy_title, third_axis, Figures,
    ReportError, Result,
};
use crate::config::{Config, Strategy};
use crate::study::SolveRecord;
use crate::surrogate::{InputAxis, ModelSpec, OutputInfo, RbfModel, RbfParams};

/// Fewest solved records to fit a landing-point RBF.
const MIN_LANDING_RECORDS: usize = 5;

fn strategy_domain(cfg: &Config, s: Strategy) -> [(f64, f64); 3] {
    let p = |a: [f64; 2]| (a[0], a[1]);
    match s {
        Strategy::Rtls => {
            let d = &cfg.domain.rtls;
            [p(d.velocity_m_s), p(d.fpa_deg), p(d.downrange_km)]
        }
        Strategy::Drl => {
            let d = &cfg.domain.drl;
            [p(d.velocity_m_s), p(d.fpa_deg), p(d.altitude_km)]
        }
    }
}

/// Fits one landing quantity over (velocity, FPA, altitude).
fn fit_landing(
    bounds: &[(f64, f64); 3],
    pts: &[Vec<f64>],
    vals: &[f64],
    name: &str,
    unit: &str,
) -> Result<RbfModel> {
    let axes = ["velocity_m_s", "fpa_deg", "altitude_km"]
        .iter()
        .zip(["m/s", "deg", "km"])
        .zip(bounds)
        .map(|((n, u), &(lo, hi))| InputAxis::new(*n, u, lo, hi))
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(|source| ReportError::Surrogate {
            what: "domain.drl bounds".into(),
            source,
        })?;
    let spec = ModelSpec::from_domain(axes, OutputInfo::new(name, unit));
    RbfModel::fit(&spec, pts, vals, &RbfParams::default()).map_err(|source| {
        ReportError::Surrogate {
            what: format!("RBF of the DRL {name}"),
            source,
        }
    })
}

/// Evaluates a model on the (velocity, FPA) grid at a fixed altitude.
fn slice_values(m: &RbfModel, vs: &[f64], gs: &[f64], alt_km: f64) -> Result<Vec<f64>> {
    let mut ev = m.evaluator();
    let mut out = Vec::with_capacity(vs.len() * gs.len());
    for &g in gs {
        for &v in vs {
            out.push(
                ev.predict(&[v, g, alt_km])
                    .map_err(|source| ReportError::Surrogate {
                        what: format!("landing RBF at ({v} m/s, {g} deg, {alt_km} km)"),
                        source,
                    })?,
            );
        }
    }
    Ok(out)
}

/// Writes the DRL landing-point maps into `out_dir`:
/// `drl_landing_distance` — the landing point's distance from the launch site (km) over
/// (velocity, FPA) at each altitude of `maps.drl_altitude_km` (small multiples, shared colour
/// scale, contours, the samples on their nearest slice), and `drl_landing_coordinates` — the
/// landing longitude and latitude (deg) at `maps.compare_altitude_km`. Both come from RBFs fitted
/// to the records with a converged solve and a finite landing point (at least 5).
pub fn drl_landing_map(cfg: &Config, records: &[SolveRecord], out_dir: &Path) -> Result<Figures> {
    let bounds = strategy_domain(cfg, Strategy::Drl);
    let used: Vec<&SolveRecord> = records
        .iter()
        .filter(|r| {
            r.has_margin()
                && [
                    r.velocity_m_s,
                    r.fpa_deg,
                    r.third,
                    r.landing_distance_from_launch_km,
                    r.landing_latitude_deg,
                    r.landing_longitude_deg,
                ]
                .iter()
                .all(|x| x.is_finite())
        })
        .collect();
    if used.len() < MIN_LANDING_RECORDS {
        return Err(ReportError::Invalid(format!(
            "DRL landing map: {} solved records with a landing point, at least \
             {MIN_LANDING_RECORDS} are needed",
            used.len()
        )));
    }
    let pts: Vec<Vec<f64>> = used
        .iter()
        .map(|r| vec![r.velocity_m_s, r.fpa_deg, r.third])
        .collect();
    let col = |f: fn(&SolveRecord) -> f64| used.iter().map(|r| f(r)).collect::<Vec<_>>();
    let dist = fit_landing(
        &bounds,
        &pts,
        &col(|r| r.landing_distance_from_launch_km),
        "landing_distance_from_launch_km",
        "km",
    )?;
    let n = resolution(cfg.maps.resolution)?;
    let vs = Grid2::linspace(bounds[0].0, bounds[0].1, n);
    let gs = Grid2::linspace(bounds[1].0, bounds[1].1, n);
    let slices = if cfg.maps.drl_altitude_km.is_empty() {
        vec![cfg.maps.compare_altitude_km]
    } else {
        cfg.maps.drl_altitude_km.clone()
    };
    let mut by_slice: Vec<Vec<&SolveRecord>> = vec![Vec::new(); slices.len()];
    for r in records
        .iter()
        .filter(|r| r.velocity_m_s.is_finite() && r.fpa_deg.is_finite() && r.third.is_finite())
    {
        by_slice[nearest_slice(&slices, r.third)].push(r);
    }
    let fit_note = format!(
        "RBF of the landing distance fitted to {} solved samples (LOOCV RMSE {:.2} km)",
        used.len(),
        dist.fit_info().loocv_rmse
    );
    let mut out = Figures::default();

    let stem = out_dir.join("drl_landing_distance");
    let mut panels = Vec::new();
    for (k, &alt) in slices.iter().enumerate() {
        let grid = Grid2::new(vs.clone(), gs.clone(), slice_values(&dist, &vs, &gs, alt)?)
            .map_err(maps_err(&stem))?;
        let mut p = HeatmapFigure::new(
            format!("MECO altitude {alt} km"),
            velocity_axis(),
            fpa_axis(),
            ColourBar::new("landing distance from the launch site", "km"),
            grid,
        )
        .with_contours(Contours::count(8));
        for o in sample_overlays(cfg, Strategy::Drl, &by_slice[k]) {
            p = p.with_overlay(o);
        }
        panels.push(p);
    }
    let columns = if panels.len() <= 3 { panels.len() } else { 2 };
    let mut multi = SmallMultiples::new(
        "DRL: where the barge must wait — landing distance from the launch site",
        panels,
        columns.max(1),
    );
    multi.annotation = Some(fit_note.clone());
    out.files.push(render_fig(&multi, &stem)?);

    // Landing coordinates at the comparison altitude.
    let alt = cfg.maps.compare_altitude_km;
    let stem = out_dir.join("drl_landing_coordinates");
    let mut panels = Vec::new();
    let k = nearest_slice(&slices, alt);
    for (name, label, f) in [
        (
            "landing_longitude_deg",
            "landing longitude",
            (|r: &SolveRecord| r.landing_longitude_deg) as fn(&SolveRecord) -> f64,
        ),
        (
            "landing_latitude_deg",
            "landing latitude",
            |r: &SolveRecord| r.landing_latitude_deg,
        ),
    ] {
        let m = fit_landing(&bounds, &pts, &col(f), name, "deg")?;
        let grid = Grid2::new(vs.clone(), gs.clone(), slice_values(&m, &vs, &gs, alt)?)
            .map_err(maps_err(&stem))?;
        let mut p = HeatmapFigure::new(
            label,
            velocity_axis(),
            fpa_axis(),
            ColourBar::new(label, "deg"),
            grid,
        )
        .with_contours(Contours::count(6));
        if (slices[k] - alt).abs() < 1e-9 {
            for o in sample_overlays(cfg, Strategy::Drl, &by_slice[k]) {
                p = p.with_overlay(o);
            }
        }
        panels.push(p);
    }
    let mut multi = SmallMultiples::new(
        format!("DRL landing point at MECO altitude {alt} km"),
        panels,
        2,
    );
    multi.shared_colour_range = false;
    multi.annotation = Some(format!(
        "RBFs fitted to {} solved samples over (velocity, FPA, altitude)",
        used.len()
    ));
    out.files.push(render_fig(&multi, &stem)?);
    Ok(out)
}

/// The phase-structure class of a record: 0 with entry burn, 1 without, 2 no converged solve.
fn structure_class(r: &SolveRecord) -> usize {
    if !r.has_margin() {
        2
    } else if r.structure == "without_entry_burn" {
        1
    } else {
        0
    }
}

/// Writes `<strategy>_phase_structure` into `out_dir`: which phase structure won (with or
/// without an entry burn) over (velocity, FPA), each node taking the class of the nearest sample
/// in normalised (velocity, FPA) coordinates (samples at every value of the third variable
/// projected), with the samples overlaid by class.
pub fn structure_map(
    cfg: &Config,
    strategy: Strategy,
    records: &[SolveRecord],
    out_dir: &Path,
) -> Result<Figures> {
    let name = strategy_title(strategy);
    let b = strategy_domain(cfg, strategy);
    let recs: Vec<&SolveRecord> = records
        .iter()
        .filter(|r| r.velocity_m_s.is_finite() && r.fpa_deg.is_finite())
        .collect();
    if recs.is_empty() {
        return Err(ReportError::Invalid(format!(
            "{name} phase-structure map: no record with finite MECO velocity and FPA"
        )));
    }
    let n = resolution(cfg.maps.resolution)?;
    let vs = Grid2::linspace(b[0].0, b[0].1, n);
    let gs = Grid2::linspace(b[1].0, b[1].1, n);
    let (sv, sg) = (b[0].1 - b[0].0, b[1].1 - b[1].0);
    let classes: Vec<usize> = recs.iter().map(|r| structure_class(r)).collect();
    let stem = out_dir.join(format!("{}_phase_structure", strategy.name()));
    let grid = CategoryGrid::from_fn(vs, gs, |v, g| {
        let d2 = |r: &SolveRecord| {
            let dv = (r.velocity_m_s - v) / sv;
            let dg = (r.fpa_deg - g) / sg;
            dv * dv + dg * dg
        };
        let mut best = (f64::INFINITY, 0);
        for (r, &c) in recs.iter().zip(&classes) {
            let d = d2(r);
            if d < best.0 {
                best = (d, c);
            }
        }
        Some(best.1)
    })
    .map_err(maps_err(&stem))?;
    let count = |c: usize| classes.iter().filter(|&&k| k == c).count();
    let categories = vec![
        Category::new("with entry burn", Rgb(86, 180, 233)),
        Category::new("without entry burn", Rgb(230, 159, 0)),
        Category::new("no converged solve", Rgb(190, 190, 190)),
    ];
    let pick = |c: usize| -> Vec<(f64, f64)> {
        recs.iter()
            .zip(&classes)
            .filter(|(_, &k)| k == c)
            .map(|(r, _)| (r.velocity_m_s, r.fpa_deg))
            .collect()
    };
    let (third_label, _, _) = third_axis(strategy);
    let mut fig = RegionMapFigure::new(
        format!("{name}: winning phase structure"),
        velocity_axis(),
        fpa_axis(),
        grid,
        categories,
    )
    .with_legend_title("phase structure")
    .with_annotation(format!(
        "{} with / {} without entry burn / {} failed; regions: nearest sample, all {third_label}s \
         projected",
        count(0),
        count(1),
        count(2)
    ));
    for (c, label, marker) in [
        (0, "sample with entry burn", Marker::Circle),
        (1, "sample without entry burn", Marker::Triangle),
        (2, "sample without converged solve", Marker::Cross),
    ] {
        let pts = pick(c);
        if !pts.is_empty() {
            let colour = if c == 2 {
                Rgb(213, 94, 0)
            } else {
                Rgb::DARK_GREY
            };
            fig = fig.with_overlay(Scatter::new(label, pts, marker, colour));
        }
    }
    Ok(Figures {
        files: vec![render_fig(&fig, &stem)?],
        notes: Vec::new(),
    })
}
