//! Rendering for mecomap: journal-style figures from plain data, each written as PNG and SVG
//! with the same content. The crate knows nothing about rockets; quantities and units are
//! strings supplied by the caller and drawn as `label [unit]`.
//!
//! Figure kinds ([`figure`]):
//! * [`HeatmapFigure`] — a scalar field on a rectilinear [`Grid2`] in the viridis colour map
//!   ([`colour::viridis`], van der Walt & Smith 2015) with a colour bar, void (NaN) cells,
//!   labelled contour lines ([`contour`], marching squares) and scatter overlays;
//! * [`RegionMapFigure`] — a categorical [`CategoryGrid`] with a legend of the categories;
//! * [`LinePlot`] — many series (fixed colours or coloured by a value with a colour bar) and
//!   limit lines;
//! * [`SmallMultiples`] — a grid of heatmap panels, optionally sharing one colour scale.
//!
//! Tick values are 1–2–5 × 10ᵏ multiples ([`ticks`], Heckbert 1990). Text uses the embedded
//! DejaVu Sans font, so no system font is needed. [`render()`] writes `<stem>.png` and
//! `<stem>.svg`; all input problems are returned as [`MapsError`].
//!
//! ```no_run
//! use mecomap_maps::{render, Axis, ColourBar, Contours, Grid2, HeatmapFigure};
//! let x = Grid2::linspace(1500.0, 2500.0, 41);
//! let y = Grid2::linspace(20.0, 40.0, 31);
//! let grid = Grid2::from_fn(x, y, |v, g| 5000.0 + 2.0 * (v - 1500.0) + 30.0 * g).unwrap();
//! let fig = HeatmapFigure::new(
//!     "Propellant required",
//!     Axis::new("velocity", "m/s"),
//!     Axis::new("flight-path angle", "deg"),
//!     ColourBar::new("propellant", "kg"),
//!     grid,
//! )
//! .with_contours(Contours::count(8));
//! let files = render(&fig, "/tmp/maps/propellant").unwrap();
//! println!("{} {}", files.png.display(), files.svg.display());
//! ```

#![warn(missing_docs)]

pub mod colour;
pub mod contour;
mod draw;
pub mod error;
pub mod figure;
pub mod grid;
pub mod render;
pub mod ticks;

pub use colour::{category_colour, viridis, ColourScale, Rgb};
pub use contour::{contour_lines, ContourLine};
pub use error::{MapsError, Result};
pub use figure::{
    Axis, Category, ColourBar, ContourLevels, Contours, Dash, HeatmapFigure, LevelLine, LimitLine,
    LimitShape, LinePlot, LineStyle, Marker, RegionMapFigure, Scatter, Series, SeriesColour,
    SmallMultiples, VoidStyle,
};
pub use grid::{CategoryGrid, Grid2};
pub use render::{render, render_to_memory, render_with, AnyFigure, RenderOptions, RenderedFiles};
