//! Validation and drawing of each figure kind on a [`Canvas`].

use plotters::prelude::DrawingBackend;

use super::axes::draw_grid_lines;
use super::canvas::{Canvas, PxRect, Theme};
use super::heatmap::{
    check_range, colour_caption, colour_scale, draw_heatmap_content, draw_overlays, fill_cells,
    heatmap_legend, overlay_legend, view, widen,
};
use super::panel::{
    draw_colour_bar, draw_decorations, draw_legend_rows, layout, legend_height, too_small, Glyph,
    LegendEntry, PanelSpec, Side,
};
use crate::colour::{ColourScale, Rgb};
use crate::error::{MapsError, Result};
use crate::figure::{
    caption, HeatmapFigure, LimitShape, LinePlot, RegionMapFigure, SeriesColour, SmallMultiples,
};
use crate::ticks::nice_ticks;

fn title_of(title: &str, size: f64) -> Option<(String, f64)> {
    (!title.trim().is_empty()).then(|| (title.to_string(), size))
}

fn full_rect<DB: DrawingBackend>(c: &Canvas<DB>) -> PxRect {
    PxRect {
        left: 0.0,
        top: 0.0,
        right: c.width,
        bottom: c.height,
    }
}

// ---------------------------------------------------------------- heatmap

pub(crate) fn validate_heatmap(fig: &HeatmapFigure) -> Result<()> {
    colour_scale(fig)?;
    let (xe, ye) = fig.grid.extent();
    view(&fig.x_axis, xe, "x")?;
    view(&fig.y_axis, ye, "y")?;
    if let Some(crate::figure::Contours {
        levels: crate::figure::ContourLevels::Count(0),
        ..
    }) = &fig.contours
    {
        return Err(MapsError::InvalidFigure(
            "contour count must be at least 1".into(),
        ));
    }
    Ok(())
}

fn heatmap_spec(
    fig: &HeatmapFigure,
    title_size: f64,
    side: Side,
    legend: Vec<LegendEntry>,
) -> Result<PanelSpec> {
    let (xe, ye) = fig.grid.extent();
    Ok(PanelSpec {
        title: title_of(&fig.title, title_size),
        subtitle: fig.annotation.clone(),
        x_caption: fig.x_axis.caption(),
        y_caption: fig.y_axis.caption(),
        x_range: view(&fig.x_axis, xe, "x")?,
        y_range: view(&fig.y_axis, ye, "y")?,
        side,
        legend,
    })
}

pub(crate) fn draw_heatmap<DB: DrawingBackend>(c: &Canvas<DB>, fig: &HeatmapFigure) -> Result<()> {
    let scale = colour_scale(fig)?;
    let side = Side::ColourBar {
        scale,
        caption: colour_caption(fig),
    };
    let legend = heatmap_legend(fig);
    let spec = heatmap_spec(fig, c.theme.title, side, legend)?;
    let l = layout(c, full_rect(c), &spec)?;
    draw_heatmap_content(c, &l.frame, fig, &scale)?;
    draw_decorations(c, &spec, &l)
}

// ---------------------------------------------------------------- region map

pub(crate) fn validate_region(fig: &RegionMapFigure) -> Result<()> {
    if fig.categories.is_empty() {
        return Err(MapsError::Empty {
            what: "region map categories".into(),
        });
    }
    if let Some(m) = fig.grid.max_index() {
        if m >= fig.categories.len() {
            return Err(MapsError::CategoryOutOfRange {
                index: m,
                count: fig.categories.len(),
            });
        }
    }
    let g = &fig.grid;
    view(&fig.x_axis, (g.x()[0], g.x()[g.x().len() - 1]), "x")?;
    view(&fig.y_axis, (g.y()[0], g.y()[g.y().len() - 1]), "y")?;
    Ok(())
}

pub(crate) fn draw_region<DB: DrawingBackend>(c: &Canvas<DB>, fig: &RegionMapFigure) -> Result<()> {
    let g = &fig.grid;
    let xe = (g.x()[0], g.x()[g.x().len() - 1]);
    let ye = (g.y()[0], g.y()[g.y().len() - 1]);
    let mut entries: Vec<LegendEntry> = fig
        .categories
        .iter()
        .map(|k| LegendEntry {
            glyph: Glyph::Swatch(k.colour),
            label: k.name.clone(),
        })
        .collect();
    if let (Some(label), true) = (&fig.void.label, g.cells().iter().any(Option::is_none)) {
        entries.push(LegendEntry {
            glyph: Glyph::Swatch(fig.void.colour),
            label: label.clone(),
        });
    }
    let spec = PanelSpec {
        title: title_of(&fig.title, c.theme.title),
        subtitle: fig.annotation.clone(),
        x_caption: fig.x_axis.caption(),
        y_caption: fig.y_axis.caption(),
        x_range: view(&fig.x_axis, xe, "x")?,
        y_range: view(&fig.y_axis, ye, "y")?,
        side: Side::Categories {
            title: fig.legend_title.clone(),
            entries,
        },
        legend: overlay_legend(&fig.overlays, &Default::default(), false),
    };
    let l = layout(c, full_rect(c), &spec)?;
    let nx = g.x().len();
    fill_cells(c, g.x(), g.y(), &l.frame, |i, j| {
        match g.cells()[j * nx + i] {
            Some(k) => fig
                .categories
                .get(k)
                .map_or(fig.void.colour, |cat| cat.colour),
            None => fig.void.colour,
        }
    })?;
    draw_overlays(c, &l.frame, &fig.overlays)?;
    draw_decorations(c, &spec, &l)
}

// ---------------------------------------------------------------- line plot

fn line_colour_scale(fig: &LinePlot) -> Result<Option<ColourScale>> {
    let values: Vec<f64> = fig
        .series
        .iter()
        .filter_map(|s| match s.colour {
            SeriesColour::Value(v) => Some(v),
            SeriesColour::Fixed(_) => None,
        })
        .collect();
    if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
        return Err(MapsError::InvalidValue {
            what: "series colour value".into(),
            value: *bad,
        });
    }
    let Some(cb) = &fig.colour_bar else {
        return if values.is_empty() {
            Ok(None)
        } else {
            Err(MapsError::InvalidFigure(
                "series coloured by value need a colour bar (LinePlot::colour_bar)".into(),
            ))
        };
    };
    let (min, max) = match cb.range {
        Some(r) => check_range(&format!("colour bar \"{}\"", cb.label), r)?,
        None if values.is_empty() => {
            return Err(MapsError::InvalidFigure(
                "a line plot colour bar needs a range or value-coloured series".into(),
            ))
        }
        None => {
            let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            widen(lo, hi)
        }
    };
    Ok(Some(ColourScale { min, max }))
}

/// Data range of the series (or, without series data, of the limit lines), padded by 2 %.
fn line_ranges(fig: &LinePlot) -> Result<((f64, f64), (f64, f64))> {
    let mut pts: Vec<(f64, f64)> = fig
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let mut xs_only = Vec::new();
    let mut ys_only = Vec::new();
    if pts.is_empty() {
        for l in &fig.limit_lines {
            match &l.shape {
                LimitShape::Curve(c) => pts.extend(
                    c.iter()
                        .copied()
                        .filter(|p| p.0.is_finite() && p.1.is_finite()),
                ),
                LimitShape::ConstantX(x) if x.is_finite() => xs_only.push(*x),
                LimitShape::ConstantY(y) if y.is_finite() => ys_only.push(*y),
                _ => {}
            }
        }
    }
    let range = |fixed: Option<(f64, f64)>, vals: Vec<f64>, name: &str| -> Result<(f64, f64)> {
        if let Some(r) = fixed {
            return check_range(&format!("{name} axis"), r);
        }
        if vals.is_empty() {
            return Err(MapsError::Empty {
                what: format!("line plot data along {name} (and no fixed {name} range)"),
            });
        }
        let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = widen(lo, hi);
        let pad = 0.02 * (hi - lo);
        Ok((lo - pad, hi + pad))
    };
    let xv: Vec<f64> = pts.iter().map(|p| p.0).chain(xs_only).collect();
    let yv: Vec<f64> = pts.iter().map(|p| p.1).chain(ys_only).collect();
    Ok((
        range(fig.x_axis.range, xv, "x")?,
        range(fig.y_axis.range, yv, "y")?,
    ))
}

pub(crate) fn validate_lines(fig: &LinePlot) -> Result<()> {
    line_colour_scale(fig)?;
    line_ranges(fig)?;
    Ok(())
}

pub(crate) fn draw_lines<DB: DrawingBackend>(c: &Canvas<DB>, fig: &LinePlot) -> Result<()> {
    let scale = line_colour_scale(fig)?;
    let (xr, yr) = line_ranges(fig)?;
    let colour_of = |sc: SeriesColour| match (sc, scale) {
        (SeriesColour::Fixed(rgb), _) => rgb,
        (SeriesColour::Value(v), Some(s)) => s.colour(v),
        (SeriesColour::Value(_), None) => Rgb::BLACK,
    };
    let mut legend: Vec<LegendEntry> = Vec::new();
    for s in &fig.series {
        if let Some(name) = &s.name {
            if !legend.iter().any(|e| &e.label == name) {
                legend.push(LegendEntry {
                    glyph: Glyph::Line(crate::figure::LineStyle::new(
                        colour_of(s.colour),
                        2.0,
                        crate::figure::Dash::Solid,
                    )),
                    label: name.clone(),
                });
            }
        }
    }
    for l in &fig.limit_lines {
        legend.push(LegendEntry {
            glyph: Glyph::Line(l.style),
            label: l.label.clone(),
        });
    }
    let side = match (&fig.colour_bar, scale) {
        (Some(cb), Some(s)) => Side::ColourBar {
            scale: s,
            caption: caption(&cb.label, &cb.unit),
        },
        _ => Side::Nothing,
    };
    let spec = PanelSpec {
        title: title_of(&fig.title, c.theme.title),
        subtitle: fig.annotation.clone(),
        x_caption: fig.x_axis.caption(),
        y_caption: fig.y_axis.caption(),
        x_range: xr,
        y_range: yr,
        side,
        legend,
    };
    let l = layout(c, full_rect(c), &spec)?;
    if fig.grid_lines {
        draw_grid_lines(c, &l.frame, &l.x_ticks, &l.y_ticks)?;
    }
    for s in &fig.series {
        let colour = colour_of(s.colour);
        let width = (s.width_px * c.theme.scale).max(1.0);
        for piece in l.frame.clip_polyline(&s.points) {
            c.polyline(&piece, colour, 0.9, width)?;
        }
    }
    for lim in &fig.limit_lines {
        let pts = match &lim.shape {
            LimitShape::Curve(p) => p.clone(),
            LimitShape::ConstantX(x) => vec![(*x, yr.0), (*x, yr.1)],
            LimitShape::ConstantY(y) => vec![(xr.0, *y), (xr.1, *y)],
        };
        for piece in l.frame.clip_polyline(&pts) {
            c.styled_polyline(&piece, lim.style)?;
        }
    }
    draw_decorations(c, &spec, &l)
}

// ---------------------------------------------------------------- small multiples

pub(crate) fn validate_multiples(fig: &SmallMultiples) -> Result<()> {
    if fig.panels.is_empty() {
        return Err(MapsError::Empty {
            what: "small multiple panels".into(),
        });
    }
    if fig.columns == 0 {
        return Err(MapsError::InvalidFigure(
            "small multiple needs at least one column".into(),
        ));
    }
    fig.panels.iter().try_for_each(validate_heatmap)
}

pub(crate) fn multiples_grid(fig: &SmallMultiples) -> (usize, usize) {
    let cols = fig.columns.clamp(1, fig.panels.len().max(1));
    let rows = fig.panels.len().div_ceil(cols);
    (cols, rows)
}

/// Theme of one panel of a small multiple of `w × h` pixels.
pub(crate) fn panel_theme(fig: &SmallMultiples, w: u32, h: u32) -> Theme {
    let (cols, rows) = multiples_grid(fig);
    let cw = f64::from(w) / cols as f64;
    let ch = f64::from(h) / rows as f64;
    Theme::scaled((1.15 * super::canvas::area_scale(cw, ch)).clamp(0.6, 2.5))
}

fn shared_scale(fig: &SmallMultiples) -> Result<ColourScale> {
    let first = &fig.panels[0];
    if let Some(r) = first.colour_bar.range {
        let (min, max) = check_range(&format!("colour bar \"{}\"", first.colour_bar.label), r)?;
        return Ok(ColourScale { min, max });
    }
    let (lo, hi) = fig
        .panels
        .iter()
        .map(|p| p.grid.finite_range())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, b| {
            (a.0.min(b.0), a.1.max(b.1))
        });
    let (min, max) = widen(lo, hi);
    Ok(ColourScale { min, max })
}

pub(crate) fn draw_multiples<DB: DrawingBackend>(
    c: &Canvas<DB>,
    fig: &SmallMultiples,
) -> Result<()> {
    let t = c.theme;
    let (cols, rows) = multiples_grid(fig);
    let shared = if fig.shared_colour_range {
        Some(shared_scale(fig)?)
    } else {
        None
    };
    // Header.
    let mut top = t.pad;
    let title_size = 1.15 * t.title;
    let title_y = top;
    if !fig.title.trim().is_empty() {
        top += 1.25 * title_size;
    }
    let sub_y = top;
    if fig.annotation.is_some() {
        top += 1.35 * t.subtitle;
    }
    // Shared legend at the bottom.
    let mut legend: Vec<LegendEntry> = Vec::new();
    for p in &fig.panels {
        for e in heatmap_legend(p) {
            if !legend.iter().any(|q| q.label == e.label) {
                legend.push(e);
            }
        }
    }
    let (legend_rows, legend_h) = legend_height(c, &legend, c.width - 2.0 * t.pad);
    // Shared colour bar on the right.
    let bar_caption = colour_caption(&fig.panels[0]);
    let bar_ticks = shared.map(|s| nice_ticks(s.min, s.max, 6));
    let bar_w = match &bar_ticks {
        Some(ticks) => {
            let w = ticks
                .labels()
                .iter()
                .map(|l| c.text_width(l, t.tick))
                .fold(0.0, f64::max);
            2.5 * t.gap
                + t.bar_width
                + t.tick_len
                + t.gap
                + w
                + 2.0 * t.gap
                + 1.1 * t.caption
                + t.pad
        }
        None => 0.0,
    };
    let grid_rect = PxRect {
        left: 0.0,
        top,
        right: c.width - bar_w,
        bottom: c.height - legend_h - t.pad,
    };
    let cw = grid_rect.width() / cols as f64;
    let ch = grid_rect.height() / rows as f64;
    if cw < 120.0 || ch < 100.0 {
        return Err(too_small(c, "panels"));
    }
    let mut plot_top = f64::INFINITY;
    let mut plot_bottom = f64::NEG_INFINITY;
    let mut plot_right = 0.0f64;
    for (k, panel) in fig.panels.iter().enumerate() {
        let (r, col) = (k / cols, k % cols);
        let rect = PxRect {
            left: grid_rect.left + col as f64 * cw,
            top: grid_rect.top + r as f64 * ch,
            right: grid_rect.left + (col + 1) as f64 * cw,
            bottom: grid_rect.top + (r + 1) as f64 * ch,
        };
        let scale = match shared {
            Some(s) => s,
            None => colour_scale(panel)?,
        };
        let side = if shared.is_some() {
            Side::Nothing
        } else {
            Side::ColourBar {
                scale,
                caption: colour_caption(panel),
            }
        };
        let spec = heatmap_spec(panel, t.panel_title, side, Vec::new())?;
        let l = layout(c, rect, &spec)?;
        draw_heatmap_content(c, &l.frame, panel, &scale)?;
        draw_decorations(c, &spec, &l)?;
        plot_top = plot_top.min(l.frame.px.top);
        plot_bottom = plot_bottom.max(l.frame.px.bottom);
        plot_right = plot_right.max(l.frame.px.right);
    }
    if !fig.title.trim().is_empty() {
        let (title, size) = super::axes::fit_text(c, &fig.title, title_size, c.width - 2.0 * t.pad);
        c.text(
            &title,
            (0.5 * c.width, title_y),
            size,
            super::canvas::HAlign::Centre,
            super::canvas::VAlign::Top,
            Rgb::BLACK,
            false,
        )?;
    }
    if let Some(sub) = &fig.annotation {
        let (sub, size) = super::axes::fit_text(c, sub, t.subtitle, c.width - 2.0 * t.pad);
        c.text(
            &sub,
            (0.5 * c.width, sub_y),
            size,
            super::canvas::HAlign::Centre,
            super::canvas::VAlign::Top,
            Rgb(60, 60, 60),
            false,
        )?;
    }
    if let (Some(s), Some(ticks)) = (shared, bar_ticks) {
        draw_colour_bar(
            c,
            &s,
            &ticks,
            &bar_caption,
            grid_rect.right,
            plot_top,
            plot_bottom,
        )?;
    }
    let legend_top = c.height - legend_h - t.pad + t.gap;
    draw_legend_rows(
        c,
        &legend,
        &legend_rows,
        0.5 * grid_rect.right,
        (t.pad, c.width - t.pad),
        legend_top,
    )
}
