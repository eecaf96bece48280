//! The figures of a dispersion study (`mecomap dispersion`, [`crate::study::dispersion`]):
//!
//! * `dispersion_propellant` — histogram of the propellant required over the dispersed MECO
//!   conditions, with P50, P95, P99 and the propellant at which the landing margin is zero;
//! * `dispersion_points` — the dispersed conditions (and the re-solved subsample) over the
//!   study's propellant map at the nominal third variable, infeasible cells void;
//! * `dispersion_feasibility_probability` (map mode) — the probability of a feasible landing
//!   over (v, γ) for the same dispersion about every node.

use std::path::Path;

use mecomap_maps::{
    Axis, ColourBar, Contours, Dash, Grid2, HeatmapFigure, LimitLine, LimitShape, LinePlot,
    LineStyle, Marker, Rgb, Scatter, Series, SeriesColour,
};

use super::performance::{fpa_axis, velocity_axis};
use super::{
    check_study_surrogate, maps_err, render_fig, resolution, strategy_title, third_axis, Figures,
    ReportError, Result,
};
use crate::config::{Config, Strategy};
use crate::study::fit::predict_study;
use crate::surrogate::Surrogate;

/// The most dispersed points drawn over the map (the rest would only hide it).
const MAX_POINTS_DRAWN: usize = 600;

/// What the dispersion figures show.
#[derive(Debug, Clone)]
pub struct DispersionPlotData<'a> {
    /// Nominal MECO point (velocity, FPA, third variable).
    pub nominal: [f64; 3],
    /// The dispersed conditions.
    pub points: &'a [[f64; 3]],
    /// Propellant required at each, kg.
    pub propellant_kg: &'a [f64],
    /// The re-solved subsample.
    pub verified: &'a [[f64; 3]],
    /// P50, P95, P99 of the propellant required, kg.
    pub percentiles_kg: [f64; 3],
    /// One line stating the probability of a feasible landing and the sample.
    pub headline: String,
    /// Map mode: velocity nodes, FPA nodes, probability (row-major by FPA).
    pub map: Option<(&'a [f64], &'a [f64], &'a [f64])>,
}

/// Writes the dispersion figures into `out_dir`.
pub fn dispersion_figures(
    cfg: &Config,
    strategy: Strategy,
    surrogate: &Surrogate,
    data: &DispersionPlotData<'_>,
    out_dir: &Path,
) -> Result<Figures> {
    let name = strategy_title(strategy);
    check_study_surrogate(surrogate, name)?;
    let mut out = Figures::default();
    out.files.push(histogram(cfg, name, data, out_dir)?);
    out.files
        .push(points_map(cfg, strategy, surrogate, data, out_dir)?);
    if let Some((vs, gs, p)) = data.map {
        let stem = out_dir.join("dispersion_feasibility_probability");
        let grid = Grid2::new(vs.to_vec(), gs.to_vec(), p.to_vec()).map_err(maps_err(&stem))?;
        let (label, unit, _) = third_axis(strategy);
        let fig = HeatmapFigure::new(
            format!(
                "{name}: probability of a feasible landing under the MECO dispersion ({label} {} {unit})",
                data.nominal[2]
            ),
            velocity_axis(),
            fpa_axis(),
            ColourBar::new("probability of a feasible landing", "").with_range(0.0, 1.0),
            grid,
        )
        .with_contours(Contours::values(vec![0.5, 0.9, 0.99]))
        .with_overlay(nominal_marker(data))
        .with_annotation(format!(
            "each node: the fraction of the dispersion about it predicted feasible; {}",
            data.headline
        ));
        out.files.push(render_fig(&fig, &stem)?);
    }
    Ok(out)
}

fn nominal_marker(data: &DispersionPlotData<'_>) -> Scatter {
    Scatter::new(
        "nominal MECO point",
        vec![(data.nominal[0], data.nominal[1])],
        Marker::Square,
        Rgb(230, 159, 0),
    )
}

fn histogram(
    cfg: &Config,
    name: &str,
    data: &DispersionPlotData<'_>,
    out_dir: &Path,
) -> Result<mecomap_maps::RenderedFiles> {
    let stem = out_dir.join("dispersion_propellant");
    let vals: Vec<f64> = data
        .propellant_kg
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    if vals.is_empty() {
        return Err(ReportError::Invalid(
            "dispersion: no finite propellant value to draw".into(),
        ));
    }
    let (lo, hi) = vals
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let (lo, hi) = if hi - lo < 1e-9 {
        (lo - 1.0, hi + 1.0)
    } else {
        (lo, hi)
    };
    let bins = 40usize;
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for v in &vals {
        let b = (((v - lo) / width) as usize).min(bins - 1);
        counts[b] += 1;
    }
    // Density per kg, drawn as a step outline.
    let norm = 1.0 / (vals.len() as f64 * width);
    let mut pts = vec![(lo, 0.0)];
    for (b, c) in counts.iter().enumerate() {
        let (x0, x1) = (lo + b as f64 * width, lo + (b + 1) as f64 * width);
        let y = *c as f64 * norm;
        pts.push((x0, y));
        pts.push((x1, y));
    }
    pts.push((hi, 0.0));
    let mut fig = LinePlot::new(
        format!("{name}: propellant required under the MECO dispersion"),
        Axis::new("propellant required", "kg"),
        Axis::new("probability density", "1/kg"),
    )
    .with_series(
        Series::new(pts, SeriesColour::Fixed(Rgb(0, 114, 178)))
            .named(format!("{} dispersed MECO conditions", vals.len())),
    )
    .with_annotation(data.headline.clone());
    let colours = [Rgb(0, 158, 115), Rgb(230, 159, 0), Rgb(213, 94, 0)];
    for ((label, v), colour) in ["P50", "P95", "P99"]
        .iter()
        .zip(data.percentiles_kg)
        .zip(colours)
    {
        fig = fig.with_limit(LimitLine::new(
            format!("{label} = {v:.1} kg"),
            LimitShape::ConstantX(v),
            LineStyle::new(colour, 1.8, Dash::Dashed),
        ));
    }
    let zero_margin = cfg.vehicle.meco_mass_kg - cfg.vehicle.dry_mass_kg;
    if zero_margin > lo && zero_margin < hi {
        fig = fig.with_limit(LimitLine::new(
            format!("no margin left ({zero_margin:.0} kg)"),
            LimitShape::ConstantX(zero_margin),
            LineStyle::new(Rgb::BLACK, 1.5, Dash::Solid),
        ));
    }
    render_fig(&fig, &stem)
}

fn points_map(
    cfg: &Config,
    strategy: Strategy,
    surrogate: &Surrogate,
    data: &DispersionPlotData<'_>,
    out_dir: &Path,
) -> Result<mecomap_maps::RenderedFiles> {
    let stem = out_dir.join("dispersion_points");
    let name = strategy_title(strategy);
    let (label, unit, _) = third_axis(strategy);
    let n = resolution(cfg.maps.resolution)?;
    let i = surrogate.model().inputs();
    let vs = Grid2::linspace(i[0].lo, i[0].hi, n);
    let gs = Grid2::linspace(i[1].lo, i[1].hi, n);
    let third = data.nominal[2];
    let mut vals = Vec::with_capacity(n * n);
    for &g in &gs {
        for &v in &vs {
            let p = predict_study(surrogate, &[v, g, third]).map_err(|source| {
                ReportError::Surrogate {
                    what: format!("{name} surrogate at ({v} m/s, {g} deg, {third} {unit})"),
                    source,
                }
            })?;
            vals.push(if p.feasible {
                p.propellant_kg
            } else {
                f64::NAN
            });
        }
    }
    let grid = Grid2::new(vs, gs, vals).map_err(maps_err(&stem))?;
    let step = data.points.len().div_ceil(MAX_POINTS_DRAWN).max(1);
    let shown: Vec<(f64, f64)> = data
        .points
        .iter()
        .step_by(step)
        .map(|p| (p[0], p[1]))
        .collect();
    let mut fig = HeatmapFigure::new(
        format!(
            "{name}: dispersed MECO conditions over the propellant map ({label} {third} {unit})"
        ),
        velocity_axis(),
        fpa_axis(),
        ColourBar::new("propellant required", "kg"),
        grid,
    )
    .with_contours(Contours::count(8))
    .with_void_label("infeasible (margin < 0 or nearest sample failed)")
    .with_overlay(Scatter::new(
        format!(
            "dispersed conditions ({} of {} shown)",
            shown.len(),
            data.points.len()
        ),
        shown,
        Marker::Circle,
        Rgb::WHITE,
    ));
    if !data.verified.is_empty() {
        fig = fig.with_overlay(Scatter::new(
            "re-solved with the optimal-control problem",
            data.verified.iter().map(|p| (p[0], p[1])).collect(),
            Marker::Triangle,
            Rgb(204, 121, 167),
        ));
    }
    fig = fig
        .with_overlay(nominal_marker(data))
        .with_annotation(format!(
            "map at the nominal {label} (the draws spread in {label} too)"
        ));
    render_fig(&fig, &stem)
}
