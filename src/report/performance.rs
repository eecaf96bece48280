//! Performance maps (seed 001 §5.1–5.2, Figs. 6 and 8; SPEC §5): the propellant required,
//! `m_prop = m_MECO − ŷ(v, γ, s)` from the study surrogate ([`predict_study`]), over MECO
//! velocity v and flight-path angle γ at fixed values s of the third variable (RTLS downrange,
//! DRL altitude). Cells the surrogate predicts infeasible (ŷ < m_dry, or the nearest design
//! sample failed) are void. The samples are overlaid on the slice nearest their own third
//! coordinate.
//!
//! The uncertainty map ([`sigma_maps`]) shows, on the same slices, the predictive standard
//! deviation σ of the propellant (= σ of the landing mass, [`crate::surrogate::RbfModel::predict_with_sigma`])
//! in every cell, feasible or not, with the feasibility boundary (margin = 0) drawn over it:
//! where the map can be trusted to a few kilograms and where it cannot.

use std::path::Path;

use mecomap_maps::{
    Axis, ColourBar, Contours, Dash, Grid2, HeatmapFigure, LineStyle, Marker, Rgb, Scatter,
    SmallMultiples,
};

use super::{
    check_study_surrogate, file_number, maps_err, nearest_slice, render_fig, resolution,
    strategy_title, third_axis, Figures, ReportError, Result, SurrogateErrors,
};
use crate::config::{Config, Strategy};
use crate::recovery::refine::ACCEPT_VIOLATION_FRACTION;
use crate::study::fit::predict_study;
use crate::study::SolveRecord;
use crate::surrogate::Surrogate;

/// The horizontal axis of every (velocity, FPA) map.
pub(crate) fn velocity_axis() -> Axis {
    Axis::new("MECO velocity", "m/s")
}

/// The vertical axis of every (velocity, FPA) map.
pub(crate) fn fpa_axis() -> Axis {
    Axis::new("MECO flight-path angle", "deg")
}

/// The sample overlays of one slice: design samples by kind, test points, failed solves, and
/// a ring around every solved sample whose re-propagated loads exceed a configured limit by
/// more than the 1 % the recovery solve accepts between the nodes
/// ([`SolveRecord::over_load_limit`]; the records' `reason`
/// states every excess above `constraints.path_tol_fraction`, 0.1 %).
pub(crate) fn sample_overlays(
    cfg: &Config,
    strategy: Strategy,
    records: &[&SolveRecord],
) -> Vec<Scatter> {
    let pick = |f: &dyn Fn(&SolveRecord) -> bool| -> Vec<(f64, f64)> {
        records
            .iter()
            .filter(|r| f(r))
            .map(|r| (r.velocity_m_s, r.fpa_deg))
            .collect()
    };
    let ok = |r: &SolveRecord| r.has_margin();
    let sets = [
        (
            "LHS samples",
            pick(&|r| ok(r) && r.kind == "lhs"),
            Marker::Circle,
            Rgb::WHITE,
        ),
        (
            "hypercube vertices",
            pick(&|r| ok(r) && r.kind == "vertex"),
            Marker::Square,
            Rgb(230, 159, 0),
        ),
        (
            "test points (held out)",
            pick(&|r| ok(r) && r.kind == "test"),
            Marker::Triangle,
            Rgb(204, 121, 167),
        ),
        (
            "failed solves",
            pick(&|r| !ok(r)),
            Marker::Cross,
            Rgb(213, 94, 0),
        ),
    ];
    let tol = ACCEPT_VIOLATION_FRACTION;
    let over = format!(
        "re-propagated loads over a limit + {} % between the nodes",
        100.0 * tol
    );
    let flagged = (
        over.as_str(),
        pick(&|r| r.over_load_limit(&cfg.constraints, strategy)),
        Marker::Ring,
        Rgb::BLACK,
    );
    sets.into_iter()
        .chain([flagged])
        .filter(|s| !s.1.is_empty())
        .map(|(name, pts, marker, colour)| Scatter::new(name, pts, marker, colour))
        .collect()
}

/// The velocity and FPA bounds of a study surrogate's inputs.
pub(crate) fn vf_bounds(s: &Surrogate) -> ((f64, f64), (f64, f64)) {
    let i = s.model().inputs();
    ((i[0].lo, i[0].hi), (i[1].lo, i[1].hi))
}

/// The slices of the third variable the maps of `strategy` are drawn at (`[maps]`), checked
/// non-empty and finite.
fn map_slices(cfg: &Config, strategy: Strategy) -> Result<&[f64]> {
    let (slices, key) = match strategy {
        Strategy::Rtls => (&cfg.maps.rtls_downrange_km, "rtls_downrange_km"),
        Strategy::Drl => (&cfg.maps.drl_altitude_km, "drl_altitude_km"),
    };
    if slices.is_empty() || slices.iter().any(|s| !s.is_finite()) {
        return Err(ReportError::Invalid(format!(
            "{}: the map slices (maps.{key}) must be a non-empty list of finite values",
            strategy_title(strategy)
        )));
    }
    Ok(slices)
}

/// The records with finite inputs, grouped by the slice nearest their third coordinate.
fn records_by_slice<'r>(slices: &[f64], records: &'r [SolveRecord]) -> Vec<Vec<&'r SolveRecord>> {
    let mut by_slice: Vec<Vec<&SolveRecord>> = vec![Vec::new(); slices.len()];
    for r in records {
        if r.velocity_m_s.is_finite() && r.fpa_deg.is_finite() && r.third.is_finite() {
            by_slice[nearest_slice(slices, r.third)].push(r);
        }
    }
    by_slice
}

/// Writes the performance maps of `strategy` into `out_dir`:
/// `<strategy>_propellant_map` (small multiples over the slices of `cfg.maps`, one shared
/// colour scale) and `<strategy>_propellant_<downrange|altitude>_<value>km` (one figure per
/// slice, same colour scale). `records` are the strategy's solve records (overlaid as samples;
/// may be empty). A slice whose cells are all void is skipped and noted.
pub fn performance_maps(
    cfg: &Config,
    strategy: Strategy,
    surrogate: &Surrogate,
    records: &[SolveRecord],
    out_dir: &Path,
) -> Result<Figures> {
    let name = strategy_title(strategy);
    check_study_surrogate(surrogate, name)?;
    let slices = map_slices(cfg, strategy)?;
    let n = resolution(cfg.maps.resolution)?;
    let ((v0, v1), (g0, g1)) = vf_bounds(surrogate);
    let vs = Grid2::linspace(v0, v1, n);
    let gs = Grid2::linspace(g0, g1, n);
    let (third_label, third_unit, tag) = third_axis(strategy);

    // Evaluate every slice first: the colour scale is shared.
    let mut fields: Vec<Option<Vec<f64>>> = Vec::with_capacity(slices.len());
    for &s in slices {
        let mut vals = Vec::with_capacity(n * n);
        for &g in &gs {
            for &v in &vs {
                let p = predict_study(surrogate, &[v, g, s]).map_err(|source| {
                    ReportError::Surrogate {
                        what: format!("{name} surrogate at ({v} m/s, {g} deg, {s} {third_unit})"),
                        source,
                    }
                })?;
                vals.push(if p.feasible && p.propellant_kg.is_finite() {
                    p.propellant_kg
                } else {
                    f64::NAN
                });
            }
        }
        fields.push(vals.iter().any(|x| x.is_finite()).then_some(vals));
    }
    let (lo, hi) = fields
        .iter()
        .flatten()
        .flatten()
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let mut out = Figures::default();
    if !lo.is_finite() {
        out.notes.push(format!(
            "{name}: no feasible cell in any slice; no performance map drawn"
        ));
        return Ok(out);
    }
    let (lo, hi) = if hi - lo < 1e-6 {
        (lo - 1.0, hi + 1.0)
    } else {
        (lo, hi)
    };

    // Samples to the slice nearest their third coordinate.
    let by_slice = records_by_slice(slices, records);
    let errors = SurrogateErrors::of(surrogate).annotation();
    let void = "infeasible (margin < 0 or nearest sample failed)";
    let mut panels = Vec::new();
    for (k, (&s, field)) in slices.iter().zip(&fields).enumerate() {
        let stem = out_dir.join(format!(
            "{}_propellant_{tag}_{}km",
            strategy.name(),
            file_number(s)
        ));
        let Some(vals) = field else {
            out.notes.push(format!(
                "{name}: every cell infeasible at {third_label} {s} {third_unit}; slice skipped"
            ));
            continue;
        };
        let grid = Grid2::new(vs.clone(), gs.clone(), vals.clone()).map_err(maps_err(&stem))?;
        let mut fig = HeatmapFigure::new(
            format!("{third_label} {s} {third_unit}"),
            velocity_axis(),
            fpa_axis(),
            ColourBar::new("propellant required", "kg").with_range(lo, hi),
            grid,
        )
        .with_contours(Contours::count(8))
        .with_void_label(void);
        for o in sample_overlays(cfg, strategy, &by_slice[k]) {
            fig = fig.with_overlay(o);
        }
        let mut single = fig.clone();
        single.title = format!("{name}: propellant required at {third_label} {s} {third_unit}");
        single.annotation = Some(format!(
            "{errors}; samples with {third_label} nearest this slice"
        ));
        out.files.push(render_fig(&single, &stem)?);
        panels.push(fig);
    }
    let stem = out_dir.join(format!("{}_propellant_map", strategy.name()));
    let columns = if panels.len() <= 3 { panels.len() } else { 2 };
    let mut multi = SmallMultiples::new(
        format!("{name}: propellant required over the MECO domain"),
        panels,
        columns.max(1),
    );
    multi.annotation = Some(format!(
        "{errors}; samples shown on the slice nearest their {third_label}"
    ));
    out.files.insert(0, render_fig(&multi, &stem)?);
    Ok(out)
}

/// Writes `<strategy>_propellant_sigma_map`: small multiples over the slices of `cfg.maps` of
/// the 1σ of the propellant prediction (kg, one colour scale), with the predicted feasibility
/// boundary as a contour and the samples overlaid; the annotation states the σ's calibration
/// on the held-out test points.
pub fn sigma_maps(
    cfg: &Config,
    strategy: Strategy,
    surrogate: &Surrogate,
    records: &[SolveRecord],
    out_dir: &Path,
) -> Result<Figures> {
    let name = strategy_title(strategy);
    check_study_surrogate(surrogate, name)?;
    let slices = map_slices(cfg, strategy)?;
    let n = resolution(cfg.maps.resolution)?;
    let ((v0, v1), (g0, g1)) = vf_bounds(surrogate);
    let vs = Grid2::linspace(v0, v1, n);
    let gs = Grid2::linspace(g0, g1, n);
    let (third_label, third_unit, _) = third_axis(strategy);
    let model = surrogate.model();
    let surrogate_err = |what: String| {
        move |source| ReportError::Surrogate {
            what: what.clone(),
            source,
        }
    };
    let mut ev = model
        .sigma_evaluator()
        .map_err(surrogate_err(format!("{name} surrogate σ")))?;
    let dry = crate::study::fit::dry_mass_of(surrogate);
    let mut fields = Vec::with_capacity(slices.len());
    for &s in slices {
        let mut sigma = Vec::with_capacity(n * n);
        let mut margin = Vec::with_capacity(n * n);
        for &g in &gs {
            for &v in &vs {
                let (y, sd) = ev.predict(&[v, g, s]).map_err(surrogate_err(format!(
                    "{name} surrogate at ({v} m/s, {g} deg, {s} {third_unit})"
                )))?;
                sigma.push(sd);
                margin.push(y - dry);
            }
        }
        fields.push((s, sigma, margin));
    }
    let hi = fields
        .iter()
        .flat_map(|f| f.1.iter())
        .fold(0.0f64, |a, &b| a.max(b));
    let hi = if hi > 0.0 { hi } else { 1.0 };
    let by_slice = records_by_slice(slices, records);
    let stem = out_dir.join(format!("{}_propellant_sigma_map", strategy.name()));
    let mut panels = Vec::new();
    for (k, (s, sigma, margin)) in fields.into_iter().enumerate() {
        let grid = Grid2::new(vs.clone(), gs.clone(), sigma).map_err(maps_err(&stem))?;
        let boundary = Grid2::new(vs.clone(), gs.clone(), margin).map_err(maps_err(&stem))?;
        let mut fig = HeatmapFigure::new(
            format!("{third_label} {s} {third_unit}"),
            velocity_axis(),
            fpa_axis(),
            ColourBar::new("1σ of the propellant prediction", "kg").with_range(0.0, hi),
            grid,
        )
        .with_contours(Contours::count(6))
        .with_level_line(
            "predicted feasibility boundary (margin = 0)",
            boundary,
            0.0,
            LineStyle::new(Rgb(213, 94, 0), 2.0, Dash::Dashed),
        );
        for o in sample_overlays(cfg, strategy, &by_slice[k]) {
            fig = fig.with_overlay(o);
        }
        panels.push(fig);
    }
    let columns = if panels.len() <= 3 { panels.len() } else { 2 };
    let mut multi = SmallMultiples::new(
        format!("{name}: uncertainty of the propellant map (1σ)"),
        panels,
        columns.max(1),
    );
    multi.annotation = Some(sigma_annotation(surrogate));
    let mut out = Figures::default();
    out.files.push(render_fig(&multi, &stem)?);
    Ok(out)
}

/// What σ is and how well it held on the test points, for the uncertainty map.
fn sigma_annotation(surrogate: &Surrogate) -> String {
    let what =
        "σ: kriging variance + local LOOCV error level, 2σ covering 95 % of the LOOCV errors";
    match surrogate.model().validation() {
        Some(v) => match (v.within_2_sigma, v.mean_sigma) {
            (Some(w2), Some(ms)) => format!(
                "{what}; test points: {:.0} % within 2σ, mean σ {:.2} kg, RMSE {:.2} kg ({} pts)",
                100.0 * w2,
                ms,
                v.rmse,
                v.n_points
            ),
            _ => format!("{what}; test points: σ not checked"),
        },
        None => format!("{what}; no test points"),
    }
}
