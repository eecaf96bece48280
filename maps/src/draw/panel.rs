//! Layout of one plot panel (title, plot frame, axes, a colour bar or category legend to the
//! right, a legend row below) and the drawing of those decorations.
//!
//! Margins are measured from the actual label texts with the embedded font, so tick labels,
//! captions and legends never leave the image; the legend sits outside the plot frame so it
//! never covers data.

use plotters::prelude::DrawingBackend;

use super::axes::{
    axis_ticks, below_plot_height, draw_axes, fit_text, fit_x_labels, max_label_width, AxisText,
    Frame,
};
use super::canvas::{Canvas, HAlign, PxRect, Theme, VAlign};
use crate::colour::{ColourScale, Rgb};
use crate::error::{MapsError, Result};
use crate::figure::{LineStyle, Marker};
use crate::ticks::{nice_ticks, Ticks};

/// What a legend entry shows before its text.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Glyph {
    Marker(Marker, Rgb),
    Line(LineStyle),
    Swatch(Rgb),
}

/// One legend entry.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LegendEntry {
    pub glyph: Glyph,
    pub label: String,
}

/// What is drawn to the right of the plot.
#[derive(Debug, Clone)]
pub(crate) enum Side {
    Nothing,
    ColourBar {
        scale: ColourScale,
        caption: String,
    },
    Categories {
        title: Option<String>,
        entries: Vec<LegendEntry>,
    },
}

/// Everything a panel shows besides its data.
#[derive(Debug, Clone)]
pub(crate) struct PanelSpec {
    pub title: Option<(String, f64)>,
    pub subtitle: Option<String>,
    pub x_caption: String,
    pub y_caption: String,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    pub side: Side,
    pub legend: Vec<LegendEntry>,
}

/// Where everything goes.
#[derive(Debug, Clone)]
pub(crate) struct PanelLayout {
    pub frame: Frame,
    pub x_labels: Vec<(f64, String)>,
    pub x_ticks: Ticks,
    pub y_ticks: Ticks,
    pub y_caption_x: f64,
    pub colour_ticks: Option<Ticks>,
    pub side_left: f64,
    legend_rows: LegendRows,
    legend_top: f64,
    legend_centre_x: f64,
    legend_bounds: (f64, f64),
    title_y: f64,
    subtitle_y: f64,
    rect: PxRect,
}

fn glyph_width(t: &Theme) -> f64 {
    2.0 * t.legend
}

fn legend_row_height(t: &Theme) -> f64 {
    1.6 * t.legend
}

/// Legend rows: per row, the entries as (index, width, label as drawn).
pub(crate) type LegendRows = Vec<Vec<(usize, f64, String)>>;

/// Splits legend entries into rows no wider than `width` (a label wider than a whole row is
/// shortened with an ellipsis).
pub(crate) fn legend_rows<DB: DrawingBackend>(
    c: &Canvas<DB>,
    entries: &[LegendEntry],
    width: f64,
) -> LegendRows {
    let t = &c.theme;
    let spacing = 1.4 * t.legend;
    let mut rows: LegendRows = Vec::new();
    let mut used = 0.0;
    for (k, e) in entries.iter().enumerate() {
        let label = ellipsize(c, &e.label, t.legend, width - glyph_width(t) - t.gap);
        let w = glyph_width(t) + t.gap + c.text_width(&label, t.legend);
        let extra = if rows.last().is_some_and(|r| !r.is_empty()) {
            spacing
        } else {
            0.0
        };
        if rows.is_empty() || used + extra + w > width {
            rows.push(vec![(k, w, label)]);
            used = w;
        } else if let Some(r) = rows.last_mut() {
            r.push((k, w, label));
            used += extra + w;
        }
    }
    rows
}

/// Width of the colour bar block (gap, bar, ticks, labels, caption).
fn colour_bar_width<DB: DrawingBackend>(c: &Canvas<DB>, ticks: &Ticks, caption: &str) -> f64 {
    let t = &c.theme;
    let labels = ticks.labels();
    let _ = caption;
    2.5 * t.gap
        + t.bar_width
        + t.tick_len
        + t.gap
        + max_label_width(c, &labels, t.tick)
        + 2.0 * t.gap
        + 1.1 * t.caption
}

/// Width of a vertical category legend.
fn categories_width<DB: DrawingBackend>(
    c: &Canvas<DB>,
    title: &Option<String>,
    entries: &[LegendEntry],
) -> f64 {
    let t = &c.theme;
    let names = entries
        .iter()
        .map(|e| c.text_width(&e.label, t.legend))
        .fold(0.0, f64::max);
    let body = glyph_width(t) + t.gap + names;
    let head = title.as_ref().map_or(0.0, |s| c.text_width(s, t.legend));
    3.0 * t.gap + body.max(head)
}

/// Colour-bar ticks for a bar of `height` px.
fn colour_ticks(scale: &ColourScale, height: f64, s: f64) -> Ticks {
    let n = ((height / (90.0 * s)).round() as usize).clamp(2, 10);
    nice_ticks(scale.min, scale.max, n)
}

/// Computes the layout of a panel inside `rect`.
pub(crate) fn layout<DB: DrawingBackend>(
    c: &Canvas<DB>,
    rect: PxRect,
    spec: &PanelSpec,
) -> Result<PanelLayout> {
    let t = c.theme;
    let mut top = rect.top + t.pad;
    let title_y = top;
    if let Some((_, size)) = &spec.title {
        top += 1.25 * size;
    }
    let subtitle_y = top;
    if spec.subtitle.is_some() {
        top += 1.35 * t.subtitle;
    }
    // Room for the upper half of the top y tick label.
    top += t.gap + 0.5 * t.tick;

    let inner_w = rect.width() - 2.0 * t.pad;
    let legend_rows = legend_rows(c, &spec.legend, inner_w);
    let legend_h = if legend_rows.is_empty() {
        0.0
    } else {
        t.gap + legend_rows.len() as f64 * legend_row_height(&t)
    };
    let bottom = rect.bottom - t.pad - legend_h - below_plot_height(&t);

    // Provisional plot size for the tick choice.
    let left_fixed = rect.left + t.pad + 1.1 * t.caption + 1.5 * t.gap + t.tick_len;
    let guess_label = c.text_width("0000", t.tick);
    let side_guess = match &spec.side {
        Side::Nothing => 0.0,
        Side::ColourBar { .. } => 6.0 * t.tick + 2.0 * t.caption,
        Side::Categories { title, entries } => categories_width(c, title, entries),
    };
    let prov_w = rect.right - t.pad - side_guess - (left_fixed + guess_label);
    let prov_h = bottom - top;
    if prov_w < 40.0 * t.scale || prov_h < 40.0 * t.scale {
        return Err(too_small(c, "plot area"));
    }
    let (x_ticks, y_ticks) = axis_ticks(spec.x_range, spec.y_range, prov_w, prov_h, t.scale);
    let y_label_w = max_label_width(c, &y_ticks.labels(), t.tick);
    let left = left_fixed + y_label_w;

    let (side_w, colour_ticks) = match &spec.side {
        Side::Nothing => (0.0, None),
        Side::ColourBar { scale, caption } => {
            let ct = colour_ticks(scale, prov_h, t.scale);
            (colour_bar_width(c, &ct, caption), Some(ct))
        }
        Side::Categories { title, entries } => (categories_width(c, title, entries), None),
    };
    // The last x tick label may stick out to the right of the frame by half its width.
    let last_label = x_ticks.labels().last().cloned().unwrap_or_default();
    let overhang = 0.5 * c.text_width(&last_label, t.tick);
    let right = rect.right - t.pad - side_w.max(overhang);
    if right - left < 40.0 * t.scale {
        return Err(too_small(c, "plot area"));
    }
    let frame = Frame {
        px: PxRect {
            left,
            top,
            right,
            bottom,
        },
        x: spec.x_range,
        y: spec.y_range,
    };
    let x_labels = fit_x_labels(c, &frame, &x_ticks);
    Ok(PanelLayout {
        frame,
        x_labels,
        x_ticks,
        y_ticks,
        y_caption_x: rect.left + t.pad,
        colour_ticks,
        side_left: right,
        legend_rows,
        legend_top: bottom + below_plot_height(&t) + t.gap,
        legend_centre_x: frame.px.centre_x(),
        legend_bounds: (rect.left + t.pad, rect.right - t.pad),
        title_y,
        subtitle_y,
        rect,
    })
}

pub(crate) fn too_small<DB: DrawingBackend>(c: &Canvas<DB>, what: &str) -> MapsError {
    MapsError::TooSmall {
        width_px: c.width as u32,
        height_px: c.height as u32,
        what: what.into(),
    }
}

/// Draws title, subtitle, axes, the side block and the legend row.
pub(crate) fn draw_decorations<DB: DrawingBackend>(
    c: &Canvas<DB>,
    spec: &PanelSpec,
    l: &PanelLayout,
) -> Result<()> {
    let t = c.theme;
    if let Some((title, size)) = &spec.title {
        let avail = l.rect.width() - 2.0 * t.pad;
        let (title, size) = fit_text(c, title, *size, avail);
        let x = centred_x(c, &title, size, l.frame.px.centre_x(), l.rect);
        c.text(
            &title,
            (x, l.title_y),
            size,
            HAlign::Centre,
            VAlign::Top,
            Rgb::BLACK,
            false,
        )?;
    }
    if let Some(sub) = &spec.subtitle {
        let avail = l.rect.width() - 2.0 * t.pad;
        let (sub, size) = fit_text(c, sub, t.subtitle, avail);
        let x = centred_x(c, &sub, size, l.frame.px.centre_x(), l.rect);
        c.text(
            &sub,
            (x, l.subtitle_y),
            size,
            HAlign::Centre,
            VAlign::Top,
            Rgb(60, 60, 60),
            false,
        )?;
    }
    draw_axes(
        c,
        &l.frame,
        &l.x_labels,
        &l.y_ticks,
        &AxisText {
            x_caption: &spec.x_caption,
            y_caption: &spec.y_caption,
            y_caption_x: l.y_caption_x,
        },
    )?;
    match &spec.side {
        Side::Nothing => {}
        Side::ColourBar { scale, caption } => {
            let ticks = l
                .colour_ticks
                .clone()
                .unwrap_or_else(|| colour_ticks(scale, l.frame.px.height(), t.scale));
            draw_colour_bar(
                c,
                scale,
                &ticks,
                caption,
                l.side_left,
                l.frame.px.top,
                l.frame.px.bottom,
            )?;
        }
        Side::Categories { title, entries } => {
            draw_categories(c, title, entries, l.side_left, l.frame.px.top)?;
        }
    }
    draw_legend_rows(
        c,
        &spec.legend,
        &l.legend_rows,
        l.legend_centre_x,
        l.legend_bounds,
        l.legend_top,
    )
}

/// x of a centred text near `want`, shifted to stay inside `rect`.
fn centred_x<DB: DrawingBackend>(
    c: &Canvas<DB>,
    text: &str,
    size: f64,
    want: f64,
    rect: PxRect,
) -> f64 {
    let half = 0.5 * c.text_width(text, size);
    let lo = rect.left + c.theme.pad + half;
    let hi = rect.right - c.theme.pad - half;
    if lo > hi {
        rect.centre_x()
    } else {
        want.clamp(lo, hi)
    }
}

/// Vertical viridis bar from `top` to `bottom`, starting a gap right of `x_left`.
pub(crate) fn draw_colour_bar<DB: DrawingBackend>(
    c: &Canvas<DB>,
    scale: &ColourScale,
    ticks: &Ticks,
    caption: &str,
    x_left: f64,
    top: f64,
    bottom: f64,
) -> Result<()> {
    let t = c.theme;
    let x0 = x_left + 2.5 * t.gap;
    let x1 = x0 + t.bar_width;
    let h = bottom - top;
    let n = (h.round() as usize).clamp(2, 256);
    for k in 0..n {
        let y_hi = bottom - h * (k + 1) as f64 / n as f64;
        let y_lo = bottom - h * k as f64 / n as f64;
        let v = scale.min + (scale.max - scale.min) * (k as f64 + 0.5) / n as f64;
        c.fill_rect(
            PxRect {
                left: x0,
                top: y_hi,
                right: x1,
                bottom: y_lo,
            },
            scale.colour(v),
            1.0,
        )?;
    }
    let lw = t.scale.max(1.0);
    c.stroke_rect(
        PxRect {
            left: x0,
            top,
            right: x1,
            bottom,
        },
        Rgb::BLACK,
        lw,
    )?;
    let labels = ticks.labels();
    for (v, label) in ticks.values.iter().zip(&labels) {
        let y = bottom - (v - scale.min) / (scale.max - scale.min) * h;
        c.polyline(&[(x1, y), (x1 + t.tick_len, y)], Rgb::BLACK, 1.0, lw)?;
        c.text(
            label,
            (x1 + t.tick_len + t.gap, y),
            t.tick,
            HAlign::Left,
            VAlign::Middle,
            Rgb::BLACK,
            false,
        )?;
    }
    let cap_x = x1 + t.tick_len + t.gap + max_label_width(c, &labels, t.tick) + 2.0 * t.gap;
    let (caption, size) = fit_text(c, caption, t.caption, h);
    c.text(
        &caption,
        (cap_x, 0.5 * (top + bottom)),
        size,
        HAlign::Centre,
        VAlign::Top,
        Rgb::BLACK,
        true,
    )
}

/// Vertical list of category swatches starting at the top of the plot.
fn draw_categories<DB: DrawingBackend>(
    c: &Canvas<DB>,
    title: &Option<String>,
    entries: &[LegendEntry],
    x_left: f64,
    top: f64,
) -> Result<()> {
    let t = c.theme;
    let x0 = x_left + 3.0 * t.gap;
    let row = legend_row_height(&t);
    let mut y = top;
    if let Some(title) = title {
        c.text(
            title,
            (x0, y),
            t.legend,
            HAlign::Left,
            VAlign::Top,
            Rgb::BLACK,
            false,
        )?;
        y += 1.5 * t.legend;
    }
    for e in entries {
        let yc = y + 0.5 * row;
        draw_glyph(c, &e.glyph, (x0 + 0.5 * glyph_width(&t), yc))?;
        c.text(
            &e.label,
            (x0 + glyph_width(&t) + t.gap, yc),
            t.legend,
            HAlign::Left,
            VAlign::Middle,
            Rgb::BLACK,
            false,
        )?;
        y += row;
    }
    Ok(())
}

/// Legend rows centred on `centre_x`, kept inside `bounds`.
pub(crate) fn draw_legend_rows<DB: DrawingBackend>(
    c: &Canvas<DB>,
    entries: &[LegendEntry],
    rows: &[Vec<(usize, f64, String)>],
    centre_x: f64,
    bounds: (f64, f64),
    top: f64,
) -> Result<()> {
    let t = c.theme;
    let spacing = 1.4 * t.legend;
    let row_h = legend_row_height(&t);
    for (r, row) in rows.iter().enumerate() {
        let total: f64 = row.iter().map(|(_, w, _)| w).sum::<f64>()
            + spacing * (row.len().saturating_sub(1)) as f64;
        let mut x = (centre_x - 0.5 * total).clamp(bounds.0, (bounds.1 - total).max(bounds.0));
        let yc = top + (r as f64 + 0.5) * row_h;
        for (k, w, label) in row {
            let e = &entries[*k];
            draw_glyph(c, &e.glyph, (x + 0.5 * glyph_width(&t), yc))?;
            c.text(
                label,
                (x + glyph_width(&t) + t.gap, yc),
                t.legend,
                HAlign::Left,
                VAlign::Middle,
                Rgb::BLACK,
                false,
            )?;
            x += *w + spacing;
        }
    }
    Ok(())
}

/// Height of the legend rows for `entries` in `width` px (for layouts built by hand).
pub(crate) fn legend_height<DB: DrawingBackend>(
    c: &Canvas<DB>,
    entries: &[LegendEntry],
    width: f64,
) -> (LegendRows, f64) {
    let rows = legend_rows(c, entries, width);
    let h = if rows.is_empty() {
        0.0
    } else {
        c.theme.gap + rows.len() as f64 * legend_row_height(&c.theme)
    };
    (rows, h)
}

fn draw_glyph<DB: DrawingBackend>(c: &Canvas<DB>, g: &Glyph, centre: (f64, f64)) -> Result<()> {
    let t = c.theme;
    match g {
        Glyph::Marker(m, colour) => draw_marker(c, *m, centre, *colour),
        Glyph::Line(style) => {
            let half = 0.5 * glyph_width(&t);
            c.styled_polyline(
                &[(centre.0 - half, centre.1), (centre.0 + half, centre.1)],
                *style,
            )
        }
        Glyph::Swatch(colour) => {
            let h = 0.5 * 0.9 * t.legend;
            let r = PxRect {
                left: centre.0 - 1.4 * h,
                top: centre.1 - h,
                right: centre.0 + 1.4 * h,
                bottom: centre.1 + h,
            };
            c.fill_rect(r, *colour, 1.0)?;
            c.stroke_rect(r, Rgb(90, 90, 90), 1.0)
        }
    }
}

/// `text` shortened with an ellipsis to fit `avail` pixels at `size`.
pub(crate) fn ellipsize<DB: DrawingBackend>(
    c: &Canvas<DB>,
    text: &str,
    size: f64,
    avail: f64,
) -> String {
    if c.text_width(text, size) <= avail {
        return text.to_string();
    }
    let mut chars: Vec<char> = text.chars().collect();
    while !chars.is_empty() {
        chars.pop();
        let candidate = format!("{}…", chars.iter().collect::<String>().trim_end());
        if c.text_width(&candidate, size) <= avail {
            return candidate;
        }
    }
    String::new()
}

/// A scatter marker centred at a pixel position.
pub(crate) fn draw_marker<DB: DrawingBackend>(
    c: &Canvas<DB>,
    m: Marker,
    (x, y): (f64, f64),
    colour: Rgb,
) -> Result<()> {
    let r = c.theme.marker;
    let outline = Some(Rgb::BLACK);
    match m {
        Marker::Circle => c.circle((x, y), r, colour, outline),
        Marker::Square => {
            let h = 0.9 * r;
            c.polygon(
                &[
                    (x - h, y - h),
                    (x + h, y - h),
                    (x + h, y + h),
                    (x - h, y + h),
                ],
                colour,
                outline,
            )
        }
        Marker::Ring => {
            let rr = 2.0 * r;
            let w = (1.5 * c.theme.scale).max(1.5);
            let pts: Vec<(f64, f64)> = (0..=40)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 40.0;
                    (x + rr * a.cos(), y + rr * a.sin())
                })
                .collect();
            c.polyline(&pts, Rgb::WHITE, 1.0, w + 2.0)?;
            c.polyline(&pts, colour, 1.0, w)
        }
        Marker::Triangle => {
            let h = 1.2 * r;
            c.polygon(
                &[(x, y - h), (x + h, y + 0.7 * h), (x - h, y + 0.7 * h)],
                colour,
                outline,
            )
        }
        Marker::Cross => {
            let h = 1.0 * r;
            let w = (2.0 * c.theme.scale).max(2.0);
            for (a, b) in [
                ((x - h, y - h), (x + h, y + h)),
                ((x - h, y + h), (x + h, y - h)),
            ] {
                c.polyline(&[a, b], Rgb::WHITE, 1.0, w + 2.0)?;
            }
            for (a, b) in [
                ((x - h, y - h), (x + h, y + h)),
                ((x - h, y + h), (x + h, y - h)),
            ] {
                c.polyline(&[a, b], colour, 1.0, w)?;
            }
            Ok(())
        }
    }
}
