//! Figure descriptions: plain data, no drawing. Each figure kind is rendered by
//! [`crate::render()`]; units are strings supplied by the caller and shown as `label [unit]`.

use crate::colour::Rgb;
use crate::grid::{CategoryGrid, Grid2};

/// An axis caption, shown as `label [unit]` (just `label` when the unit is empty), with an
/// optional fixed range (otherwise taken from the data).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Quantity name, e.g. "velocity at MECO".
    pub label: String,
    /// Unit, e.g. "m/s"; empty for dimensionless quantities.
    pub unit: String,
    /// Fixed `(min, max)`; `None` = from the data.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// Axis with a label and a unit, range from the data.
    pub fn new(label: impl Into<String>, unit: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            unit: unit.into(),
            range: None,
        }
    }

    /// Same axis with a fixed range.
    pub fn with_range(mut self, min: f64, max: f64) -> Self {
        self.range = Some((min, max));
        self
    }

    /// The caption as drawn: `label [unit]`.
    pub fn caption(&self) -> String {
        caption(&self.label, &self.unit)
    }
}

/// `label [unit]`, or `label` alone for an empty unit.
pub(crate) fn caption(label: &str, unit: &str) -> String {
    if unit.trim().is_empty() {
        label.to_string()
    } else {
        format!("{label} [{unit}]")
    }
}

/// The colour bar of a scalar map (viridis).
#[derive(Debug, Clone, PartialEq)]
pub struct ColourBar {
    /// Quantity name, e.g. "propellant mass".
    pub label: String,
    /// Unit, e.g. "kg".
    pub unit: String,
    /// Fixed `(min, max)` of the colour scale; `None` = finite range of the data. Values
    /// outside take the end colours.
    pub range: Option<(f64, f64)>,
}

impl ColourBar {
    /// Colour bar with a label and a unit, range from the data.
    pub fn new(label: impl Into<String>, unit: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            unit: unit.into(),
            range: None,
        }
    }

    /// Same colour bar with a fixed range.
    pub fn with_range(mut self, min: f64, max: f64) -> Self {
        self.range = Some((min, max));
        self
    }
}

/// How contour levels are chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum ContourLevels {
    /// About this many nice levels (1–2–5 × 10ᵏ steps) inside the colour range.
    Count(usize),
    /// These exact levels.
    Values(Vec<f64>),
}

/// Contour lines drawn over a heatmap.
#[derive(Debug, Clone, PartialEq)]
pub struct Contours {
    /// The levels.
    pub levels: ContourLevels,
    /// Whether each line carries its value as a label.
    pub labelled: bool,
    /// Line colour.
    pub colour: Rgb,
}

impl Contours {
    /// About `n` nice levels, labelled, in dark grey.
    pub fn count(n: usize) -> Self {
        Self {
            levels: ContourLevels::Count(n),
            labelled: true,
            colour: Rgb::DARK_GREY,
        }
    }

    /// The given levels, labelled, in dark grey.
    pub fn values(levels: Vec<f64>) -> Self {
        Self {
            levels: ContourLevels::Values(levels),
            labelled: true,
            colour: Rgb::DARK_GREY,
        }
    }
}

/// Marker shape of a scatter overlay.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// Filled circle with a dark outline.
    Circle,
    /// Diagonal cross (×) with a white halo, e.g. for failed samples.
    Cross,
    /// Filled upward triangle with a dark outline.
    Triangle,
    /// Filled square with a dark outline.
    Square,
    /// Open ring (twice the marker radius, white halo) drawn around a point, e.g. to flag
    /// samples already drawn with another marker.
    Ring,
}

/// A set of points drawn over a map, listed in the legend under `name`.
#[derive(Debug, Clone, PartialEq)]
pub struct Scatter {
    /// Legend text, e.g. "training samples".
    pub name: String,
    /// Points in data coordinates (non-finite points are skipped).
    pub points: Vec<(f64, f64)>,
    /// Marker shape.
    pub marker: Marker,
    /// Fill (or stroke, for crosses) colour.
    pub colour: Rgb,
}

impl Scatter {
    /// A scatter set.
    pub fn new(
        name: impl Into<String>,
        points: Vec<(f64, f64)>,
        marker: Marker,
        colour: Rgb,
    ) -> Self {
        Self {
            name: name.into(),
            points,
            marker,
            colour,
        }
    }
}

/// How void (NaN / `None`) cells are drawn and listed.
#[derive(Debug, Clone, PartialEq)]
pub struct VoidStyle {
    /// Fill colour of void cells.
    pub colour: Rgb,
    /// Legend text for void cells (e.g. "no feasible trajectory"); `None` = not listed.
    pub label: Option<String>,
}

impl Default for VoidStyle {
    fn default() -> Self {
        Self {
            colour: Rgb::VOID_GREY,
            label: None,
        }
    }
}

/// A scalar field as a heatmap with a colour bar, optional contours and point overlays.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatmapFigure {
    /// Figure title (panel caption inside a [`SmallMultiples`]).
    pub title: String,
    /// Horizontal axis; a fixed range sets the view (default: the grid extent), cells outside
    /// it are clipped.
    pub x_axis: Axis,
    /// Vertical axis.
    pub y_axis: Axis,
    /// Colour bar (label, unit, range).
    pub colour_bar: ColourBar,
    /// The field.
    pub grid: Grid2,
    /// Contour lines, if any.
    pub contours: Option<Contours>,
    /// Point overlays, drawn in order.
    pub overlays: Vec<Scatter>,
    /// How void cells look and whether they appear in the legend.
    pub void: VoidStyle,
    /// A short note shown under the title, e.g. "surrogate test RMSE 3.2 kg".
    pub annotation: Option<String>,
    /// Level lines of other fields on the same axes (e.g. a boundary), drawn over the contours.
    pub level_lines: Vec<LevelLine>,
}

/// The `level` line of another field over a heatmap (e.g. a feasibility boundary drawn on an
/// uncertainty map), listed in the legend under `name`.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelLine {
    /// Legend text.
    pub name: String,
    /// The field whose level line is drawn (any grid over the same axes).
    pub grid: Grid2,
    /// The level.
    pub level: f64,
    /// The stroke.
    pub style: LineStyle,
}

impl HeatmapFigure {
    /// A heatmap without contours, overlays or annotation.
    pub fn new(
        title: impl Into<String>,
        x_axis: Axis,
        y_axis: Axis,
        colour_bar: ColourBar,
        grid: Grid2,
    ) -> Self {
        Self {
            title: title.into(),
            x_axis,
            y_axis,
            colour_bar,
            grid,
            contours: None,
            overlays: Vec::new(),
            void: VoidStyle::default(),
            annotation: None,
            level_lines: Vec::new(),
        }
    }

    /// Adds the `level` line of `grid`, drawn with `style` and listed in the legend as `name`.
    pub fn with_level_line(
        mut self,
        name: impl Into<String>,
        grid: Grid2,
        level: f64,
        style: LineStyle,
    ) -> Self {
        self.level_lines.push(LevelLine {
            name: name.into(),
            grid,
            level,
            style,
        });
        self
    }

    /// Adds contour lines.
    pub fn with_contours(mut self, contours: Contours) -> Self {
        self.contours = Some(contours);
        self
    }

    /// Adds a point overlay.
    pub fn with_overlay(mut self, scatter: Scatter) -> Self {
        self.overlays.push(scatter);
        self
    }

    /// Sets the legend text of void cells.
    pub fn with_void_label(mut self, label: impl Into<String>) -> Self {
        self.void.label = Some(label.into());
        self
    }

    /// Sets the annotation shown under the title.
    pub fn with_annotation(mut self, text: impl Into<String>) -> Self {
        self.annotation = Some(text.into());
        self
    }
}

/// One category of a region map.
#[derive(Debug, Clone, PartialEq)]
pub struct Category {
    /// Legend text, e.g. "only RTLS feasible".
    pub name: String,
    /// Fill colour.
    pub colour: Rgb,
}

impl Category {
    /// A category.
    pub fn new(name: impl Into<String>, colour: Rgb) -> Self {
        Self {
            name: name.into(),
            colour,
        }
    }
}

/// A categorical field as coloured regions with a legend beside the plot.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionMapFigure {
    /// Figure title.
    pub title: String,
    /// Horizontal axis.
    pub x_axis: Axis,
    /// Vertical axis.
    pub y_axis: Axis,
    /// Category index of each node (`None` = void).
    pub grid: CategoryGrid,
    /// The categories, indexed by the grid values; all are listed in the legend.
    pub categories: Vec<Category>,
    /// Heading of the legend, if any.
    pub legend_title: Option<String>,
    /// Point overlays.
    pub overlays: Vec<Scatter>,
    /// How void cells look and whether they appear in the legend.
    pub void: VoidStyle,
    /// A short note shown under the title.
    pub annotation: Option<String>,
}

impl RegionMapFigure {
    /// A region map without overlays or annotation.
    pub fn new(
        title: impl Into<String>,
        x_axis: Axis,
        y_axis: Axis,
        grid: CategoryGrid,
        categories: Vec<Category>,
    ) -> Self {
        Self {
            title: title.into(),
            x_axis,
            y_axis,
            grid,
            categories,
            legend_title: None,
            overlays: Vec::new(),
            void: VoidStyle::default(),
            annotation: None,
        }
    }

    /// Sets the legend heading.
    pub fn with_legend_title(mut self, title: impl Into<String>) -> Self {
        self.legend_title = Some(title.into());
        self
    }

    /// Adds a point overlay.
    pub fn with_overlay(mut self, scatter: Scatter) -> Self {
        self.overlays.push(scatter);
        self
    }

    /// Sets the annotation shown under the title.
    pub fn with_annotation(mut self, text: impl Into<String>) -> Self {
        self.annotation = Some(text.into());
        self
    }
}

/// Dash pattern of a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// Continuous.
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dots.
    Dotted,
    /// Dash–dot.
    DashDot,
}

/// Stroke of a line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineStyle {
    /// Colour.
    pub colour: Rgb,
    /// Width in pixels (at the default figure size).
    pub width_px: f64,
    /// Dash pattern.
    pub dash: Dash,
}

impl LineStyle {
    /// A style.
    pub fn new(colour: Rgb, width_px: f64, dash: Dash) -> Self {
        Self {
            colour,
            width_px,
            dash,
        }
    }
}

/// How a line series is coloured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SeriesColour {
    /// A fixed colour.
    Fixed(Rgb),
    /// The colour of this value on the plot's colour bar (viridis).
    Value(f64),
}

/// One line of a [`LinePlot`].
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; `None` = not listed (typical for hundreds of trajectories). Series with the
    /// same name are listed once.
    pub name: Option<String>,
    /// Points in data coordinates; a non-finite point breaks the line.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub colour: SeriesColour,
    /// Width in pixels (at the default figure size).
    pub width_px: f64,
}

impl Series {
    /// An unnamed series of width 1.2 px.
    pub fn new(points: Vec<(f64, f64)>, colour: SeriesColour) -> Self {
        Self {
            name: None,
            points,
            colour,
            width_px: 1.2,
        }
    }

    /// Sets the legend text.
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = Some(name.into());
        self
    }
}

/// The shape of a limit line.
#[derive(Debug, Clone, PartialEq)]
pub enum LimitShape {
    /// A polyline in data coordinates (e.g. a dynamic-pressure limit in altitude–velocity).
    Curve(Vec<(f64, f64)>),
    /// A vertical line at this x.
    ConstantX(f64),
    /// A horizontal line at this y.
    ConstantY(f64),
}

/// A limit or reference line, listed in the legend.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitLine {
    /// Legend text, e.g. "q = 60 kPa".
    pub label: String,
    /// Where the line runs.
    pub shape: LimitShape,
    /// How it is stroked.
    pub style: LineStyle,
}

impl LimitLine {
    /// A limit line.
    pub fn new(label: impl Into<String>, shape: LimitShape, style: LineStyle) -> Self {
        Self {
            label: label.into(),
            shape,
            style,
        }
    }
}

/// Many line series with limit lines, optionally coloured by a value with a colour bar.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    /// Figure title.
    pub title: String,
    /// Horizontal axis (range from the series when not fixed).
    pub x_axis: Axis,
    /// Vertical axis (range from the series when not fixed).
    pub y_axis: Axis,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// Limit lines, drawn over the series.
    pub limit_lines: Vec<LimitLine>,
    /// Colour bar; required when a series uses [`SeriesColour::Value`].
    pub colour_bar: Option<ColourBar>,
    /// Light grid lines at the ticks.
    pub grid_lines: bool,
    /// A short note shown under the title.
    pub annotation: Option<String>,
}

impl LinePlot {
    /// A plot with no series yet, grid lines on.
    pub fn new(title: impl Into<String>, x_axis: Axis, y_axis: Axis) -> Self {
        Self {
            title: title.into(),
            x_axis,
            y_axis,
            series: Vec::new(),
            limit_lines: Vec::new(),
            colour_bar: None,
            grid_lines: true,
            annotation: None,
        }
    }

    /// Adds a series.
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a limit line.
    pub fn with_limit(mut self, limit: LimitLine) -> Self {
        self.limit_lines.push(limit);
        self
    }

    /// Sets the colour bar used by value-coloured series.
    pub fn with_colour_bar(mut self, colour_bar: ColourBar) -> Self {
        self.colour_bar = Some(colour_bar);
        self
    }

    /// Sets the annotation shown under the title.
    pub fn with_annotation(mut self, text: impl Into<String>) -> Self {
        self.annotation = Some(text.into());
        self
    }
}

/// A grid of heatmap panels (e.g. one per downrange value) with a common title.
#[derive(Debug, Clone, PartialEq)]
pub struct SmallMultiples {
    /// Overall title.
    pub title: String,
    /// The panels, filled row by row; each panel's title is its caption.
    pub panels: Vec<HeatmapFigure>,
    /// Panels per row (≥ 1).
    pub columns: usize,
    /// One colour scale for all panels, with a single colour bar (taken from the first panel's
    /// label and unit; range = first panel's fixed range or the union of all data).
    /// `false` = each panel keeps its own colour bar.
    pub shared_colour_range: bool,
    /// A short note shown under the title.
    pub annotation: Option<String>,
}

impl SmallMultiples {
    /// Panels in `columns` columns sharing one colour range.
    pub fn new(title: impl Into<String>, panels: Vec<HeatmapFigure>, columns: usize) -> Self {
        Self {
            title: title.into(),
            panels,
            columns,
            shared_colour_range: true,
            annotation: None,
        }
    }
}
