//! Renders every figure kind from small synthetic data and checks the files: both exist, the
//! PNG decodes at the requested size and is not blank, the SVG parses as XML, has the same
//! size, carries the title and legend texts, and no text runs off the canvas.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use mecomap_maps::{
    render, render_with, Axis, Category, CategoryGrid, ColourBar, Contours, Dash, Grid2,
    HeatmapFigure, LimitLine, LimitShape, LinePlot, LineStyle, MapsError, Marker, RegionMapFigure,
    RenderOptions, Rgb, Scatter, Series, SeriesColour, SmallMultiples,
};

fn out_dir(name: &str) -> PathBuf {
    // Cargo's per-target scratch directory; the files stay there for inspection.
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("mecomap-maps")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A 40 × 30 Gaussian bump with a void disc.
fn bump_grid() -> Grid2 {
    Grid2::from_fn(
        Grid2::linspace(0.0, 4.0, 40),
        Grid2::linspace(-1.5, 1.5, 30),
        |x, y| {
            if (x - 3.2).powi(2) + (y - 0.8).powi(2) < 0.25 {
                f64::NAN
            } else {
                100.0 * (-((x - 1.5).powi(2) + y * y) / 1.2).exp()
            }
        },
    )
    .unwrap()
}

fn bump_figure(title: &str) -> HeatmapFigure {
    HeatmapFigure::new(
        title,
        Axis::new("distance", "km"),
        Axis::new("offset", "km"),
        ColourBar::new("intensity", "W/m²"),
        bump_grid(),
    )
    .with_contours(Contours::count(6))
    .with_overlay(Scatter::new(
        "samples",
        vec![(0.5, 0.0), (1.5, 0.5), (2.5, -0.7)],
        Marker::Circle,
        Rgb::WHITE,
    ))
    .with_overlay(Scatter::new(
        "failed",
        vec![(3.5, 1.0)],
        Marker::Cross,
        Rgb(220, 0, 0),
    ))
    .with_void_label("void")
    .with_annotation("test RMSE 3.2 kg")
}

/// Decodes the PNG, checks its size and returns the set of distinct colours.
fn check_png(path: &Path, size: (u32, u32)) -> HashSet<[u8; 3]> {
    let img = image::open(path).expect("PNG decodes").to_rgb8();
    assert_eq!(img.dimensions(), size, "PNG size of {}", path.display());
    img.pixels().map(|p| p.0).collect()
}

/// Parses the SVG, checks its size and returns all text contents; also checks that every text
/// stays inside the canvas (width estimated at 0.5 em per character, a lower bound for DejaVu
/// Sans, so this flags only real overflows).
fn check_svg(path: &Path, size: (u32, u32)) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("SVG parses as XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(root.attribute("width"), Some(size.0.to_string().as_str()));
    assert_eq!(root.attribute("height"), Some(size.1.to_string().as_str()));
    let (w, h) = (f64::from(size.0), f64::from(size.1));
    let mut texts = Vec::new();
    for n in doc.descendants().filter(|n| n.has_tag_name("text")) {
        let content: String = n.text().unwrap_or("").trim().to_string();
        let x: f64 = n.attribute("x").unwrap().parse().unwrap();
        let y: f64 = n.attribute("y").unwrap().parse().unwrap();
        let fs: f64 = n.attribute("font-size").unwrap().parse().unwrap();
        let len = 0.5 * fs * content.chars().count() as f64;
        let (before, after) = match n.attribute("text-anchor") {
            Some("middle") => (0.5 * len, 0.5 * len),
            Some("end") => (len, 0.0),
            _ => (0.0, len),
        };
        let rotated = n
            .attribute("transform")
            .is_some_and(|t| t.starts_with("rotate(270"));
        if rotated {
            // Reads upwards from (x, y).
            assert!(
                y + before <= h + 0.5 && y - after >= -0.5,
                "rotated text {content:?} leaves the canvas"
            );
            assert!(
                x >= 0.0 && x + fs <= w,
                "rotated text {content:?} leaves the canvas"
            );
        } else {
            assert!(
                x - before >= -0.5 && x + after <= w + 0.5,
                "text {content:?} leaves the canvas (x = {x})"
            );
            assert!(
                y >= 0.0 && y + fs <= h,
                "text {content:?} leaves the canvas (y = {y})"
            );
        }
        texts.push(content);
    }
    texts
}

fn assert_has(texts: &[String], want: &str) {
    assert!(
        texts.iter().any(|t| t == want),
        "SVG lacks text {want:?}; has {texts:?}"
    );
}

#[test]
fn heatmap_renders_to_png_and_svg() {
    let fig = bump_figure("Gaussian bump");
    let files = render(&fig, out_dir("heatmap").join("bump")).unwrap();
    assert!(files.png.ends_with("bump.png") && files.svg.ends_with("bump.svg"));
    let colours = check_png(&files.png, (1000, 750));
    assert!(colours.len() > 50, "only {} colours", colours.len());
    assert!(colours.contains(&[221, 221, 221]), "void grey missing");
    let texts = check_svg(&files.svg, (1000, 750));
    for t in [
        "Gaussian bump",
        "test RMSE 3.2 kg",
        "distance [km]",
        "offset [km]",
        "intensity [W/m²]",
        "samples",
        "failed",
        "void",
    ] {
        assert_has(&texts, t);
    }
    // Labelled contours: at least one level label such as "40" appears.
    assert!(texts
        .iter()
        .any(|t| ["20", "40", "60", "80"].contains(&t.as_str())));
}

/// A ring flags points already drawn with another marker: its colour appears in the image
/// (it is not a colour of the colour map or of the other markers) and its name in the legend.
#[test]
fn ring_marker_flags_points_in_image_and_legend() {
    let ring = Rgb(0, 200, 255);
    let fig = bump_figure("flagged samples").with_overlay(Scatter::new(
        "flagged",
        vec![(0.5, 0.0), (2.5, -0.7)],
        Marker::Ring,
        ring,
    ));
    let files = render(&fig, out_dir("ring").join("ring")).unwrap();
    let colours = check_png(&files.png, (1000, 750));
    assert!(colours.contains(&[0, 200, 255]), "ring colour missing");
    let plain = render(&bump_figure("plain"), out_dir("ring").join("plain")).unwrap();
    assert!(!check_png(&plain.png, (1000, 750)).contains(&[0, 200, 255]));
    assert_has(&check_svg(&files.svg, (1000, 750)), "flagged");
}

#[test]
fn region_map_renders_categories_and_legend() {
    let grid = CategoryGrid::from_fn(
        Grid2::linspace(0.0, 10.0, 50),
        Grid2::linspace(0.0, 5.0, 25),
        |x, y| {
            if y > 4.5 {
                None
            } else if x < 3.0 {
                Some(0)
            } else if x < 7.0 {
                Some(1)
            } else {
                Some(2)
            }
        },
    )
    .unwrap();
    let cats = vec![
        Category::new("only A feasible", Rgb(240, 200, 40)),
        Category::new("only B feasible", Rgb(60, 110, 200)),
        Category::new("neither", Rgb(90, 90, 90)),
    ];
    let mut fig = RegionMapFigure::new(
        "Three regions",
        Axis::new("velocity", "m/s"),
        Axis::new("angle", "deg"),
        grid,
        cats,
    )
    .with_legend_title("strategy");
    fig.void.label = Some("outside domain".into());
    let files = render(&fig, out_dir("region").join("regions")).unwrap();
    let colours = check_png(&files.png, (1000, 750));
    for c in [
        [240, 200, 40],
        [60, 110, 200],
        [90, 90, 90],
        [221, 221, 221],
    ] {
        assert!(colours.contains(&c), "category colour {c:?} missing");
    }
    let texts = check_svg(&files.svg, (1000, 750));
    for t in [
        "Three regions",
        "strategy",
        "only A feasible",
        "only B feasible",
        "neither",
        "outside domain",
    ] {
        assert_has(&texts, t);
    }
}

#[test]
fn line_plot_renders_series_and_limits() {
    let mut plot = LinePlot::new(
        "Twenty lines",
        Axis::new("velocity", "km/s"),
        Axis::new("altitude", "km"),
    )
    .with_colour_bar(ColourBar::new("landing mass", "t"));
    for k in 0..20 {
        let a = 1.0 + 0.1 * f64::from(k);
        let pts = (0..50)
            .map(|i| {
                (
                    f64::from(i) * 0.05,
                    a * (f64::from(i) * 0.1).sin() * 10.0 + 40.0,
                )
            })
            .collect();
        plot = plot.with_series(Series::new(
            pts,
            SeriesColour::Value(25.0 + f64::from(k) * 0.3),
        ));
    }
    plot = plot
        .with_series(
            Series::new(
                vec![(0.0, 5.0), (2.0, 15.0)],
                SeriesColour::Fixed(Rgb::BLACK),
            )
            .named("reference"),
        )
        .with_limit(LimitLine::new(
            "q limit",
            LimitShape::Curve(vec![(0.0, 10.0), (2.5, 70.0)]),
            LineStyle::new(Rgb(200, 0, 0), 2.0, Dash::Dashed),
        ))
        .with_limit(LimitLine::new(
            "ceiling",
            LimitShape::ConstantY(65.0),
            LineStyle::new(Rgb::BLACK, 1.5, Dash::Dotted),
        ));
    let files = render(&plot, out_dir("lines").join("lines")).unwrap();
    let colours = check_png(&files.png, (1000, 750));
    assert!(colours.len() > 30);
    assert!(
        colours.contains(&[200, 0, 0]),
        "dashed limit colour missing"
    );
    let texts = check_svg(&files.svg, (1000, 750));
    for t in [
        "Twenty lines",
        "q limit",
        "ceiling",
        "reference",
        "landing mass [t]",
        "velocity [km/s]",
    ] {
        assert_has(&texts, t);
    }
}

#[test]
fn small_multiples_render_panels_with_shared_bar() {
    let panels: Vec<HeatmapFigure> = (0..4).map(|k| bump_figure(&format!("panel {k}"))).collect();
    let fig = SmallMultiples::new("Two by two", panels, 2);
    let files = render(&fig, out_dir("multiples").join("grid.v1")).unwrap();
    assert!(
        files.png.to_string_lossy().ends_with("grid.v1.png"),
        "dots in the stem are kept"
    );
    let size = mecomap_maps::AnyFigure::from(&fig).default_size_px();
    let colours = check_png(&files.png, size);
    assert!(colours.len() > 50);
    let texts = check_svg(&files.svg, size);
    for t in [
        "Two by two",
        "panel 0",
        "panel 3",
        "intensity [W/m²]",
        "samples",
    ] {
        assert_has(&texts, t);
    }
    // One shared colour bar: its caption appears once.
    assert_eq!(texts.iter().filter(|t| *t == "intensity [W/m²]").count(), 1);

    let mut separate = fig.clone();
    separate.shared_colour_range = false;
    let files = render(&separate, out_dir("multiples").join("separate")).unwrap();
    let size = mecomap_maps::AnyFigure::from(&separate).default_size_px();
    let texts = check_svg(&files.svg, size);
    assert_eq!(texts.iter().filter(|t| *t == "intensity [W/m²]").count(), 4);
}

#[test]
fn long_texts_and_many_legend_entries_stay_inside_a_small_figure() {
    let mut fig = bump_figure(
        "A very long title about the propellant required for the recovery of a first stage at many MECO conditions",
    );
    fig.x_axis = Axis::new(
        "velocity norm at main engine cut-off in the inertial frame of reference",
        "m/s",
    );
    fig.y_axis = Axis::new(
        "flight-path angle at main engine cut-off relative to the local horizontal",
        "deg",
    );
    fig.colour_bar = ColourBar::new(
        "propellant mass required for the complete recovery manoeuvre",
        "kg",
    );
    for k in 0..8 {
        fig = fig.with_overlay(Scatter::new(
            format!("sample set number {k} with a long description"),
            vec![(1.0, -1.0 + 0.25 * f64::from(k))],
            Marker::Square,
            mecomap_maps::category_colour(k as usize),
        ));
    }
    let size = (640, 480);
    let files = render_with(
        &fig,
        out_dir("stress").join("long_texts"),
        &RenderOptions {
            size_px: Some(size),
        },
    )
    .unwrap();
    check_png(&files.png, size);
    let texts = check_svg(&files.svg, size);
    assert!(
        texts.iter().any(|t| t.ends_with('…')),
        "over-long title is shortened"
    );
}

#[test]
fn custom_sizes_are_respected() {
    let fig = bump_figure("Small");
    for size in [(640, 480), (1600, 1200)] {
        let files = render_with(
            &fig,
            out_dir("sizes").join(format!("bump_{}", size.0)),
            &RenderOptions {
                size_px: Some(size),
            },
        )
        .unwrap();
        check_png(&files.png, size);
        check_svg(&files.svg, size);
    }
    let err = render_with(
        &fig,
        out_dir("sizes").join("tiny"),
        &RenderOptions {
            size_px: Some((50, 40)),
        },
    );
    assert!(matches!(err, Err(MapsError::TooSmall { .. })));
}

#[test]
fn bad_figures_are_errors_not_panics() {
    let dir = out_dir("errors");
    // Category index beyond the list.
    let grid = CategoryGrid::new(
        vec![0.0, 1.0],
        vec![0.0, 1.0],
        vec![Some(0), Some(3), None, Some(0)],
    )
    .unwrap();
    let fig = RegionMapFigure::new(
        "bad",
        Axis::new("x", ""),
        Axis::new("y", ""),
        grid,
        vec![Category::new("a", Rgb::BLACK)],
    );
    assert!(matches!(
        render(&fig, dir.join("r")),
        Err(MapsError::CategoryOutOfRange { index: 3, count: 1 })
    ));
    // Value-coloured series without a colour bar.
    let plot = LinePlot::new("bad", Axis::new("x", ""), Axis::new("y", "")).with_series(
        Series::new(vec![(0.0, 0.0), (1.0, 1.0)], SeriesColour::Value(1.0)),
    );
    assert!(matches!(
        render(&plot, dir.join("l")),
        Err(MapsError::InvalidFigure(_))
    ));
    // No data at all.
    let empty = LinePlot::new("empty", Axis::new("x", ""), Axis::new("y", ""));
    assert!(matches!(
        render(&empty, dir.join("e")),
        Err(MapsError::Empty { .. })
    ));
    // Reversed colour range.
    let mut f = bump_figure("bad range");
    f.colour_bar.range = Some((5.0, 1.0));
    assert!(matches!(
        render(&f, dir.join("c")),
        Err(MapsError::InvalidRange { .. })
    ));
    // No panels.
    let m = SmallMultiples::new("none", Vec::new(), 2);
    assert!(matches!(
        render(&m, dir.join("m")),
        Err(MapsError::Empty { .. })
    ));
    // Nothing was written for the failed figures.
    assert!(!dir.join("r.png").exists() && !dir.join("l.svg").exists());
}

#[test]
fn unwritable_path_is_an_io_error() {
    let dir = out_dir("unwritable");
    let file = dir.join("not_a_dir");
    std::fs::write(&file, b"x").unwrap();
    let err = render(&bump_figure("x"), file.join("sub").join("stem"));
    assert!(matches!(err, Err(MapsError::Io { .. })), "{err:?}");
}
