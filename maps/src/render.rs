//! Rendering a figure to `<stem>.png` and `<stem>.svg` with the same content.
//!
//! Both images are drawn by the same code on two plotters backends (an RGB bitmap, encoded as
//! PNG, and SVG). Both are drawn completely in memory before anything is written, so a figure
//! that fails to draw leaves no partial files behind. Missing parent directories of the stem
//! are created.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use plotters::prelude::{BitMapBackend, DrawingBackend, IntoDrawingArea, SVGBackend};

use crate::draw::canvas::{ensure_font, BackendKind, Canvas, Theme};
use crate::draw::figures;
use crate::error::{MapsError, Result};
use crate::figure::{HeatmapFigure, LinePlot, RegionMapFigure, SmallMultiples};

/// Default image size of single-panel figures, in pixels.
pub const DEFAULT_SIZE_PX: (u32, u32) = (1000, 750);

/// Smallest accepted image size, in pixels.
pub const MIN_SIZE_PX: (u32, u32) = (240, 180);

/// Largest accepted image side, in pixels.
pub const MAX_SIDE_PX: u32 = 8_000;

/// Any figure this crate renders (built from a reference with `.into()`).
#[derive(Debug, Clone, Copy)]
pub enum AnyFigure<'a> {
    /// A scalar heatmap.
    Heatmap(&'a HeatmapFigure),
    /// A categorical region map.
    RegionMap(&'a RegionMapFigure),
    /// A line plot.
    Lines(&'a LinePlot),
    /// A grid of heatmap panels.
    SmallMultiples(&'a SmallMultiples),
}

impl<'a> From<&'a HeatmapFigure> for AnyFigure<'a> {
    fn from(f: &'a HeatmapFigure) -> Self {
        AnyFigure::Heatmap(f)
    }
}

impl<'a> From<&'a RegionMapFigure> for AnyFigure<'a> {
    fn from(f: &'a RegionMapFigure) -> Self {
        AnyFigure::RegionMap(f)
    }
}

impl<'a> From<&'a LinePlot> for AnyFigure<'a> {
    fn from(f: &'a LinePlot) -> Self {
        AnyFigure::Lines(f)
    }
}

impl<'a> From<&'a SmallMultiples> for AnyFigure<'a> {
    fn from(f: &'a SmallMultiples) -> Self {
        AnyFigure::SmallMultiples(f)
    }
}

impl AnyFigure<'_> {
    /// The size used when [`RenderOptions::size_px`] is `None`: 1000 × 750 px for one panel;
    /// for small multiples 560 × 470 px per panel plus room for the title, colour bar and
    /// legend.
    pub fn default_size_px(&self) -> (u32, u32) {
        match self {
            AnyFigure::SmallMultiples(m) => {
                let (cols, rows) = figures::multiples_grid(m);
                let bar = if m.shared_colour_range { 140 } else { 0 };
                (cols as u32 * 560 + bar, rows as u32 * 470 + 110)
            }
            _ => DEFAULT_SIZE_PX,
        }
    }

    /// Checks the figure description without drawing.
    pub fn validate(&self) -> Result<()> {
        match self {
            AnyFigure::Heatmap(f) => figures::validate_heatmap(f),
            AnyFigure::RegionMap(f) => figures::validate_region(f),
            AnyFigure::Lines(f) => figures::validate_lines(f),
            AnyFigure::SmallMultiples(f) => figures::validate_multiples(f),
        }
    }

    fn theme(&self, w: u32, h: u32) -> Theme {
        match self {
            AnyFigure::SmallMultiples(m) => figures::panel_theme(m, w, h),
            _ => Theme::for_size(w, h),
        }
    }

    fn draw<DB: DrawingBackend>(&self, c: &Canvas<DB>) -> Result<()> {
        c.clear()?;
        match self {
            AnyFigure::Heatmap(f) => figures::draw_heatmap(c, f),
            AnyFigure::RegionMap(f) => figures::draw_region(c, f),
            AnyFigure::Lines(f) => figures::draw_lines(c, f),
            AnyFigure::SmallMultiples(f) => figures::draw_multiples(c, f),
        }
    }
}

/// Rendering options.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RenderOptions {
    /// Image size `(width, height)` in pixels; `None` = the figure's default size. Fonts and
    /// line widths scale with the size.
    pub size_px: Option<(u32, u32)>,
}

/// The files written by [`render`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RenderedFiles {
    /// The PNG image.
    pub png: PathBuf,
    /// The SVG image.
    pub svg: PathBuf,
}

/// `<stem>.<ext>` (appended, so dots inside the stem are kept).
fn with_suffix(stem: &Path, ext: &str) -> PathBuf {
    let mut s: OsString = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Renders `figure` at its default size to `<path_stem>.png` and `<path_stem>.svg`.
pub fn render<'a>(
    figure: impl Into<AnyFigure<'a>>,
    path_stem: impl AsRef<Path>,
) -> Result<RenderedFiles> {
    render_with(figure, path_stem, &RenderOptions::default())
}

/// Renders `figure` with `options` to `<path_stem>.png` and `<path_stem>.svg`.
pub fn render_with<'a>(
    figure: impl Into<AnyFigure<'a>>,
    path_stem: impl AsRef<Path>,
    options: &RenderOptions,
) -> Result<RenderedFiles> {
    let figure = figure.into();
    let stem = path_stem.as_ref();
    if stem.as_os_str().is_empty() {
        return Err(MapsError::InvalidFigure("empty output path stem".into()));
    }
    let png_path = with_suffix(stem, "png");
    let svg_path = with_suffix(stem, "svg");
    let (png, svg) = render_to_memory(figure, options).map_err(|e| match e {
        MapsError::Backend { message, .. } => MapsError::Backend {
            path: png_path.clone(),
            message,
        },
        other => other,
    })?;
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| MapsError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    for (path, bytes) in [(&png_path, png.as_slice()), (&svg_path, svg.as_bytes())] {
        write_atomic(path, bytes).map_err(|source| MapsError::Io {
            path: path.clone(),
            source,
        })?;
    }
    Ok(RenderedFiles {
        png: png_path,
        svg: svg_path,
    })
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so a
/// reader never sees a half-written figure; on a failure the temporary file is removed.
fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write as _;
    let mut name: OsString = path.as_os_str().to_owned();
    name.push(".tmp");
    let tmp = PathBuf::from(name);
    let done = std::fs::File::create(&tmp)
        .and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        })
        .and_then(|()| std::fs::rename(&tmp, path));
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done
}

/// Draws `figure` and returns `(PNG bytes, SVG text)` without touching the file system.
pub fn render_to_memory<'a>(
    figure: impl Into<AnyFigure<'a>>,
    options: &RenderOptions,
) -> Result<(Vec<u8>, String)> {
    let figure = figure.into();
    figure.validate()?;
    let (w, h) = options.size_px.unwrap_or_else(|| figure.default_size_px());
    if w < MIN_SIZE_PX.0 || h < MIN_SIZE_PX.1 || w > MAX_SIDE_PX || h > MAX_SIDE_PX {
        return Err(MapsError::TooSmall {
            width_px: w,
            height_px: h,
            what: format!(
                "limits (need {}x{} to {MAX_SIDE_PX}x{MAX_SIDE_PX} px)",
                MIN_SIZE_PX.0, MIN_SIZE_PX.1
            ),
        });
    }
    ensure_font()?;
    let theme = figure.theme(w, h);

    let mut svg = String::new();
    {
        let area = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        figure.draw(&Canvas::new(&area, BackendKind::Svg, theme))?;
        area.present().map_err(|e| MapsError::Backend {
            path: PathBuf::new(),
            message: e.to_string(),
        })?;
    }

    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let area = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        figure.draw(&Canvas::new(&area, BackendKind::Bitmap, theme))?;
        area.present().map_err(|e| MapsError::Backend {
            path: PathBuf::new(),
            message: e.to_string(),
        })?;
    }
    let mut png = Vec::new();
    {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(&mut png)
            .write_image(&rgb, w, h, image::ColorType::Rgb8)
            .map_err(|e| MapsError::Backend {
                path: PathBuf::new(),
                message: format!("PNG encoding: {e}"),
            })?;
    }
    Ok((png, svg))
}
