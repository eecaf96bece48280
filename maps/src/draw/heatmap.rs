//! Heatmaps: cells coloured through viridis, void cells, contour lines with labels, point
//! overlays; also used for each panel of a small multiple.

use plotters::prelude::DrawingBackend;

use super::axes::Frame;
use super::canvas::{Canvas, HAlign, PxRect, VAlign};
use super::panel::{draw_marker, Glyph, LegendEntry};
use crate::colour::{ColourScale, Rgb};
use crate::contour::contour_lines;
use crate::error::{MapsError, Result};
use crate::figure::{caption, Axis, ContourLevels, HeatmapFigure, Scatter, VoidStyle};
use crate::grid::{cell_edges, Grid2};
use crate::ticks::{decimals_for_step, format_tick, nice_ticks, with_unicode_minus};

/// Checks a user range: finite and increasing.
pub(crate) fn check_range(what: &str, r: (f64, f64)) -> Result<(f64, f64)> {
    if r.0.is_finite() && r.1.is_finite() && r.0 < r.1 {
        Ok(r)
    } else {
        Err(MapsError::InvalidRange {
            what: what.into(),
            min: r.0,
            max: r.1,
        })
    }
}

/// Widens a degenerate data range so it can be drawn.
pub(crate) fn widen(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        let d = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        (lo - d, hi + d)
    }
}

/// View window of an axis: the fixed range or the grid extent.
pub(crate) fn view(axis: &Axis, extent: (f64, f64), name: &str) -> Result<(f64, f64)> {
    match axis.range {
        Some(r) => check_range(&format!("{name} axis \"{}\"", axis.label), r),
        None => Ok(extent),
    }
}

/// The colour scale of a heatmap: its fixed range or the finite range of its data.
pub(crate) fn colour_scale(fig: &HeatmapFigure) -> Result<ColourScale> {
    let (min, max) = match fig.colour_bar.range {
        Some(r) => check_range(&format!("colour bar \"{}\"", fig.colour_bar.label), r)?,
        None => {
            let (lo, hi) = fig.grid.finite_range();
            widen(lo, hi)
        }
    };
    Ok(ColourScale { min, max })
}

/// Legend entries of a heatmap: its level lines, overlays and, if labelled and present, void
/// cells.
pub(crate) fn heatmap_legend(fig: &HeatmapFigure) -> Vec<LegendEntry> {
    let mut v: Vec<LegendEntry> = fig
        .level_lines
        .iter()
        .filter(|l| !l.name.is_empty() && crosses(&l.grid, l.level))
        .map(|l| LegendEntry {
            glyph: Glyph::Line(l.style),
            label: l.name.clone(),
        })
        .collect();
    v.extend(overlay_legend(
        &fig.overlays,
        &fig.void,
        grid_has_void(&fig.grid),
    ));
    v
}

/// Whether the finite values of `g` lie on both sides of `level` (so its level line exists).
fn crosses(g: &Grid2, level: f64) -> bool {
    let (lo, hi) = g.finite_range();
    lo < level && hi > level
}

/// Legend entries of the overlays and, if labelled and present, of void cells.
pub(crate) fn overlay_legend(
    overlays: &[Scatter],
    void: &VoidStyle,
    has_void: bool,
) -> Vec<LegendEntry> {
    let mut v: Vec<LegendEntry> = Vec::new();
    for s in overlays {
        if !s.name.is_empty() && !v.iter().any(|e| e.label == s.name) {
            v.push(LegendEntry {
                glyph: Glyph::Marker(s.marker, s.colour),
                label: s.name.clone(),
            });
        }
    }
    if let (Some(label), true) = (&void.label, has_void) {
        v.push(LegendEntry {
            glyph: Glyph::Swatch(void.colour),
            label: label.clone(),
        });
    }
    v
}

pub(crate) fn grid_has_void(g: &Grid2) -> bool {
    g.values().iter().any(|v| v.is_nan())
}

/// Fills the visible part of every cell with `colour(i, j)`; horizontal runs of equal colour
/// are merged into one rectangle (much smaller SVG files, identical pixels).
pub(crate) fn fill_cells<DB: DrawingBackend>(
    c: &Canvas<DB>,
    x: &[f64],
    y: &[f64],
    frame: &Frame,
    colour: impl Fn(usize, usize) -> Rgb,
) -> Result<()> {
    let ex = cell_edges(x);
    let ey = cell_edges(y);
    let clamp_x = |v: f64| v.clamp(frame.x.0, frame.x.1);
    let clamp_y = |v: f64| v.clamp(frame.y.0, frame.y.1);
    for j in 0..y.len() {
        let (y0, y1) = (clamp_y(ey[j]), clamp_y(ey[j + 1]));
        if y1 <= y0 {
            continue;
        }
        let (top, bottom) = (frame.map_y(y1), frame.map_y(y0));
        // Current run: (left data x, right data x, colour).
        let mut run: Option<(f64, f64, Rgb)> = None;
        let flush = |run: Option<(f64, f64, Rgb)>| -> Result<()> {
            match run {
                Some((a, b, col)) => c.fill_rect(
                    PxRect {
                        left: frame.map_x(a),
                        right: frame.map_x(b),
                        top,
                        bottom,
                    },
                    col,
                    1.0,
                ),
                None => Ok(()),
            }
        };
        for i in 0..x.len() {
            let (x0, x1) = (clamp_x(ex[i]), clamp_x(ex[i + 1]));
            if x1 <= x0 {
                continue;
            }
            let col = colour(i, j);
            run = match run {
                Some((a, _, rc)) if rc == col => Some((a, x1, rc)),
                other => {
                    flush(other)?;
                    Some((x0, x1, col))
                }
            };
        }
        flush(run)?;
    }
    Ok(())
}

/// Draws cells, contours and overlays of `fig` inside `frame`.
pub(crate) fn draw_heatmap_content<DB: DrawingBackend>(
    c: &Canvas<DB>,
    frame: &Frame,
    fig: &HeatmapFigure,
    scale: &ColourScale,
) -> Result<()> {
    let g = &fig.grid;
    let nx = g.nx();
    fill_cells(c, g.x(), g.y(), frame, |i, j| {
        let v = g.values()[j * nx + i];
        if v.is_nan() {
            fig.void.colour
        } else {
            scale.colour(v)
        }
    })?;
    if let Some(cont) = &fig.contours {
        let (levels, step) = contour_levels(&cont.levels, g, scale);
        let mut placed: Vec<PxRect> = Vec::new();
        // Labels keep clear of the overlay markers.
        let m = 1.3 * c.theme.marker;
        let obstacles: Vec<PxRect> = fig
            .overlays
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0.is_finite() && p.1.is_finite() && frame.contains(**p))
            .map(|&p| {
                let (x, y) = frame.map(p);
                PxRect {
                    left: x - m,
                    right: x + m,
                    top: y - m,
                    bottom: y + m,
                }
            })
            .collect();
        let mut labels: Vec<(String, (f64, f64))> = Vec::new();
        let width = (1.0 * c.theme.scale).max(1.0);
        for level in levels {
            let text = level_label(level, step);
            for line in contour_lines(g, level) {
                for piece in frame.clip_polyline(&line.points) {
                    c.polyline(&piece, cont.colour, 0.85, width)?;
                    if cont.labelled {
                        place_labels(
                            c,
                            frame,
                            &piece,
                            &text,
                            &obstacles,
                            &mut placed,
                            &mut labels,
                        );
                    }
                }
            }
        }
        let pad = 0.25 * c.theme.contour_label;
        for (text, (x, y)) in &labels {
            let w = c.text_width(text, c.theme.contour_label);
            let h = 0.8 * c.theme.contour_label;
            c.fill_rect(
                PxRect {
                    left: x - 0.5 * w - pad,
                    right: x + 0.5 * w + pad,
                    top: y - 0.5 * h - pad,
                    bottom: y + 0.5 * h + pad,
                },
                Rgb::WHITE,
                0.8,
            )?;
            c.text(
                text,
                (*x, *y),
                c.theme.contour_label,
                HAlign::Centre,
                VAlign::Middle,
                Rgb(30, 30, 30),
                false,
            )?;
        }
    }
    for ll in &fig.level_lines {
        for line in contour_lines(&ll.grid, ll.level) {
            for piece in frame.clip_polyline(&line.points) {
                c.styled_polyline(&piece, ll.style)?;
            }
        }
    }
    draw_overlays(c, frame, &fig.overlays)
}

/// Markers of all overlays that fall inside the frame.
pub(crate) fn draw_overlays<DB: DrawingBackend>(
    c: &Canvas<DB>,
    frame: &Frame,
    overlays: &[Scatter],
) -> Result<()> {
    for s in overlays {
        for &p in &s.points {
            if p.0.is_finite() && p.1.is_finite() && frame.contains(p) {
                draw_marker(c, s.marker, frame.map(p), s.colour)?;
            }
        }
    }
    Ok(())
}

/// The contour levels and the spacing used to print them.
fn contour_levels(levels: &ContourLevels, g: &Grid2, scale: &ColourScale) -> (Vec<f64>, f64) {
    let (lo, hi) = g.finite_range();
    match levels {
        ContourLevels::Count(n) => {
            // Levels follow the colour scale (shared by all panels of a small multiple) and are
            // kept where this grid has data.
            let t = nice_ticks(scale.min, scale.max, (*n).max(1));
            let inside = t.values.into_iter().filter(|&v| v > lo && v < hi).collect();
            (inside, t.step)
        }
        ContourLevels::Values(v) => {
            let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
            v.sort_by(f64::total_cmp);
            v.dedup();
            let step = v
                .windows(2)
                .map(|w| w[1] - w[0])
                .fold(f64::INFINITY, f64::min);
            let step = if step.is_finite() {
                step
            } else {
                v.first().map_or(1.0, |x| {
                    10f64.powf(x.abs().max(1e-12).log10().floor() - 1.0)
                })
            };
            (v, step)
        }
    }
}

fn level_label(level: f64, step: f64) -> String {
    let d = decimals_for_step(step);
    if d <= 6 {
        format_tick(level, step)
    } else {
        with_unicode_minus(&format!("{level:.3e}"))
    }
}

/// Chooses label positions along a pixel polyline, avoiding earlier labels and the frame.
fn place_labels<DB: DrawingBackend>(
    c: &Canvas<DB>,
    frame: &Frame,
    piece: &[(f64, f64)],
    text: &str,
    obstacles: &[PxRect],
    placed: &mut Vec<PxRect>,
    out: &mut Vec<(String, (f64, f64))>,
) {
    let size = c.theme.contour_label;
    let w = c.text_width(text, size) + 0.5 * size;
    let h = 1.1 * size;
    let mut cum = vec![0.0];
    for s in piece.windows(2) {
        let d = ((s[1].0 - s[0].0).powi(2) + (s[1].1 - s[0].1).powi(2)).sqrt();
        cum.push(cum[cum.len() - 1] + d);
    }
    let total = cum[cum.len() - 1];
    if total < 3.0 * w {
        return;
    }
    let n = ((total / (380.0 * c.theme.scale)).floor() as usize).clamp(1, 3);
    let inner = PxRect {
        left: frame.px.left + 3.0,
        right: frame.px.right - 3.0,
        top: frame.px.top + 3.0,
        bottom: frame.px.bottom - 3.0,
    };
    for k in 0..n {
        // Try the nominal spot, then a little before and after it.
        for shift in [
            0.0, -0.06, 0.06, -0.12, 0.12, -0.18, 0.18, -0.25, 0.25, -0.32, 0.32,
        ] {
            let s = ((k as f64 + 0.5 + shift) / n as f64).clamp(0.05, 0.95) * total;
            let idx = cum.partition_point(|&v| v < s).clamp(1, piece.len() - 1);
            let seg = cum[idx] - cum[idx - 1];
            let t = if seg > 0.0 {
                (s - cum[idx - 1]) / seg
            } else {
                0.0
            };
            let (a, b) = (piece[idx - 1], piece[idx]);
            let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            let r = PxRect {
                left: p.0 - 0.5 * w,
                right: p.0 + 0.5 * w,
                top: p.1 - 0.5 * h,
                bottom: p.1 + 0.5 * h,
            };
            let grown = PxRect {
                left: r.left - 0.5 * w,
                right: r.right + 0.5 * w,
                top: r.top - h,
                bottom: r.bottom + h,
            };
            if inner.contains(&r)
                && !placed.iter().any(|q| q.intersects(&grown))
                && !obstacles.iter().any(|q| q.intersects(&r))
            {
                placed.push(r);
                out.push((text.to_string(), p));
                break;
            }
        }
    }
}

/// Caption of the colour bar of a heatmap.
pub(crate) fn colour_caption(fig: &HeatmapFigure) -> String {
    caption(&fig.colour_bar.label, &fig.colour_bar.unit)
}
