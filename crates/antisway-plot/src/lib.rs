//! # antisway-plot
//!
//! Every figure of antisway, described once as plain data, drawn as SVG with
//! [plotters](https://docs.rs/plotters) and rasterised to PNG by [resvg](https://docs.rs/resvg)
//! (pure Rust, the DejaVu Sans font compiled in, no system font lookup). Callers build a
//! [`Figure`] and call [`save`]; nothing else to learn.
//!
//! Kinds: line charts with one or several panels stacked over a shared x axis ([`LineChart`],
//! [`Stacked`]; series drawn as lines, steps, dashed lines or points — an empirical CDF is
//! [`Series::cdf`]), heat maps of a surface z(x, y) with a colour bar ([`Surface`]), grouped
//! bar charts ([`BarChart`]) and histograms ([`Histogram`]).
//!
//! ```no_run
//! use antisway_plot::{save, LineChart, Series, Stacked, Panel};
//! let t: Vec<f64> = (0..=100).map(|i| i as f64 * 0.41).collect();
//! let offset = Series::line("fuzzy PID", t.iter().map(|&t| (t, (t / 5.0).sin())).collect());
//! let chart = LineChart::new("Body offset", "time (s)", "δ (mm)").with(offset.clone());
//! save(&chart.into(), "target/fig/offset").unwrap(); // writes offset.png and offset.svg
//!
//! let two = Stacked {
//!     x_log: false,
//!     title: "Crossing".into(),
//!     x_label: "time (s)".into(),
//!     panels: vec![
//!         Panel::new("δ (mm)").with(offset),
//!         Panel::new("θ1 (°)").with(Series::step("command", vec![(0.0, 0.0), (20.0, 3.0)])),
//!     ],
//!     size: None,
//! };
//! save(&two.into(), "target/fig/crossing").unwrap();
//! ```

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// What went wrong while drawing or writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("figure `{title}`: {message}")]
    Data { title: String, message: String },
    #[error("drawing {path}: {message}")]
    Draw { path: PathBuf, message: String },
    /// The OS's reason is the source (printed once by a `{:#}` chain).
    #[error("creating directory {path}")]
    CreateDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("writing {path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Style {
    #[default]
    Line,
    Dashed,
    /// Holds each value until the next x (sample-and-hold signals, CDFs).
    Step,
    Points,
}

/// One named curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
}

impl Series {
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            style: Style::Line,
        }
    }
    pub fn dashed(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            style: Style::Dashed,
        }
    }
    pub fn step(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            style: Style::Step,
        }
    }
    pub fn points(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            style: Style::Points,
        }
    }
    /// Empirical CDF of `values` (non-finite values are dropped) as a step series.
    pub fn cdf(name: impl Into<String>, values: &[f64]) -> Self {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        v.sort_by(|a, b| a.total_cmp(b));
        let n = v.len() as f64;
        let mut pts = Vec::with_capacity(v.len() + 1);
        if let Some(&first) = v.first() {
            pts.push((first, 0.0));
        }
        for (i, &x) in v.iter().enumerate() {
            pts.push((x, (i + 1) as f64 / n));
        }
        Series::step(name, pts)
    }
}

/// One panel of a [`Stacked`] figure.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Panel {
    pub y_label: String,
    pub series: Vec<Series>,
    /// Fixed y range; `None` fits the data (with a small margin).
    pub y_range: Option<(f64, f64)>,
}

impl Panel {
    pub fn new(y_label: impl Into<String>) -> Self {
        Panel {
            y_label: y_label.into(),
            ..Default::default()
        }
    }
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
}

/// A single-panel line chart.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    /// Pixels (width, height); `None` is 1000 × 600.
    pub size: Option<(u32, u32)>,
}

impl LineChart {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        LineChart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Default::default()
        }
    }
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }
}

/// Several panels stacked vertically over one shared x axis.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Stacked {
    pub title: String,
    pub x_label: String,
    /// A logarithmic x axis (decades labelled 0.01, 0.1, 1, …; points with x ≤ 0 are
    /// left out), e.g. for a Bode plot.
    pub x_log: bool,
    pub panels: Vec<Panel>,
    /// Pixels; `None` is 1000 × (300 per panel + 60).
    pub size: Option<(u32, u32)>,
}

/// A heat map of z over a rectangular grid, with a colour bar.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Surface {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub z_label: String,
    /// Grid coordinates, increasing.
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// `z[j][i]` is the value at (`x[i]`, `y[j]`).
    pub z: Vec<Vec<f64>>,
    /// Curves and points drawn over the map (e.g. a trajectory through it), with a legend.
    pub overlay: Vec<Series>,
    pub size: Option<(u32, u32)>,
}

/// One group of bars (one colour), with one value per category.
#[derive(Clone, Debug, PartialEq)]
pub struct BarGroup {
    pub name: String,
    pub values: Vec<f64>,
}

/// Grouped bars: for each category, one bar per group side by side.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct BarChart {
    pub title: String,
    pub y_label: String,
    pub categories: Vec<String>,
    pub groups: Vec<BarGroup>,
    pub size: Option<(u32, u32)>,
}

/// Histograms of one or more samples over shared bins.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Histogram {
    pub title: String,
    pub x_label: String,
    /// e.g. "count" or "fraction".
    pub y_label: String,
    /// (name, values); non-finite values are dropped.
    pub samples: Vec<(String, Vec<f64>)>,
    pub bins: usize,
    /// Divide counts by the sample size.
    pub normalize: bool,
    pub size: Option<(u32, u32)>,
}

/// Any figure antisway draws.
#[derive(Clone, Debug, PartialEq)]
pub enum Figure {
    Line(LineChart),
    Stacked(Stacked),
    Surface(Surface),
    Bars(BarChart),
    Histogram(Histogram),
}

impl From<LineChart> for Figure {
    fn from(v: LineChart) -> Self {
        Figure::Line(v)
    }
}
impl From<Stacked> for Figure {
    fn from(v: Stacked) -> Self {
        Figure::Stacked(v)
    }
}
impl From<Surface> for Figure {
    fn from(v: Surface) -> Self {
        Figure::Surface(v)
    }
}
impl From<BarChart> for Figure {
    fn from(v: BarChart) -> Self {
        Figure::Bars(v)
    }
}
impl From<Histogram> for Figure {
    fn from(v: Histogram) -> Self {
        Figure::Histogram(v)
    }
}

impl Figure {
    pub fn title(&self) -> &str {
        match self {
            Figure::Line(f) => &f.title,
            Figure::Stacked(f) => &f.title,
            Figure::Surface(f) => &f.title,
            Figure::Bars(f) => &f.title,
            Figure::Histogram(f) => &f.title,
        }
    }
    fn size(&self) -> (u32, u32) {
        match self {
            Figure::Line(f) => f.size.unwrap_or((1000, 600)),
            Figure::Stacked(f) => f
                .size
                .unwrap_or((1000, 300 * f.panels.len().max(1) as u32 + 60)),
            Figure::Surface(f) => f.size.unwrap_or((900, 700)),
            Figure::Bars(f) => f.size.unwrap_or((1000, 600)),
            Figure::Histogram(f) => f.size.unwrap_or((1000, 600)),
        }
    }
}

/// Writes `<stem>.png` and `<stem>.svg` (creating the directory) and returns both paths.
pub fn save(figure: &Figure, stem: impl AsRef<Path>) -> Result<[PathBuf; 2], PlotError> {
    let stem = stem.as_ref();
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| PlotError::CreateDir {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    // Drawn once: the PNG is the SVG rasterised.
    let text = to_svg_string(figure)?;
    write_file(&svg, text.as_bytes())?;
    write_png(&text, &png)?;
    Ok([png, svg])
}

/// Writes one PNG: the figure's SVG rendered by resvg (text laid out with the same
/// compiled-in DejaVu Sans; plotters' own bitmap text put gaps inside words, "tim e").
pub fn save_png(figure: &Figure, path: &Path) -> Result<(), PlotError> {
    let svg = to_svg_string(figure)?;
    write_png(&svg, path)
}

/// Writes one SVG.
pub fn save_svg(figure: &Figure, path: &Path) -> Result<(), PlotError> {
    let svg = to_svg_string(figure)?;
    write_file(path, svg.as_bytes())
}

/// Renders to an SVG string (for tests and embedding).
pub fn to_svg_string(figure: &Figure) -> Result<String, PlotError> {
    register_fonts();
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, figure.size()).into_drawing_area();
        draw(figure, root).map_err(|message| PlotError::Draw {
            path: PathBuf::from("<string>"),
            message,
        })?;
    }
    Ok(out)
}

/// Rasterises an SVG (white background) and writes it as PNG.
fn write_png(svg: &str, path: &Path) -> Result<(), PlotError> {
    use resvg::{tiny_skia, usvg};
    let draw_error = |message: String| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    };
    let options = usvg::Options {
        fontdb: png_fonts(),
        ..Default::default()
    };
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| draw_error(e.to_string()))?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| draw_error(format!("empty image {}×{}", size.width(), size.height())))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    let png = pixmap.encode_png().map_err(|e| draw_error(e.to_string()))?;
    write_file(path, &png)
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    std::fs::write(path, bytes).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The fonts resvg lays the PNG's text out with: the DejaVu Sans plotters measured it with.
fn png_fonts() -> std::sync::Arc<resvg::usvg::fontdb::Database> {
    static DB: std::sync::OnceLock<std::sync::Arc<resvg::usvg::fontdb::Database>> =
        std::sync::OnceLock::new();
    DB.get_or_init(|| {
        let mut db = resvg::usvg::fontdb::Database::new();
        db.load_font_data(dejavu::sans::regular().to_vec());
        db.load_font_data(dejavu::sans::bold().to_vec());
        db.set_sans_serif_family("DejaVu Sans");
        std::sync::Arc::new(db)
    })
    .clone()
}

fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The fonts are compiled in, so registration cannot fail on a valid build.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// A fixed palette so the same series gets the same colour in every figure.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

type DrawResult = Result<(), String>;

fn e2s<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

fn data_err(title: &str, message: &str) -> String {
    format!("figure `{title}`: {message}")
}

fn draw<DB: DrawingBackend>(figure: &Figure, root: DrawingArea<DB, Shift>) -> DrawResult {
    root.fill(&WHITE).map_err(e2s)?;
    match figure {
        Figure::Line(f) => {
            let area = root.titled(&f.title, ("sans-serif", 24)).map_err(e2s)?;
            let x_range = f
                .x_range
                .or_else(|| x_extent(&f.series))
                .unwrap_or((0.0, 1.0));
            let y_range = f
                .y_range
                .or_else(|| y_extent(&f.series))
                .unwrap_or((0.0, 1.0));
            draw_lines(
                &area,
                &f.series,
                &f.x_label,
                &f.y_label,
                pad(x_range, 0.0),
                pad(y_range, 0.05),
                true,
                false,
            )?;
        }
        Figure::Stacked(f) => {
            if f.panels.is_empty() {
                return Err(data_err(&f.title, "no panels"));
            }
            let area = root.titled(&f.title, ("sans-serif", 24)).map_err(e2s)?;
            // On a log axis the panels are drawn in log10 x.
            let panels: Vec<Panel> = if f.x_log {
                f.panels.iter().map(log10_x).collect()
            } else {
                f.panels.clone()
            };
            let all: Vec<Series> = panels
                .iter()
                .flat_map(|p| p.series.iter().cloned())
                .collect();
            let x_range = pad(x_extent(&all).unwrap_or((0.0, 1.0)), 0.0);
            let areas = area.split_evenly((panels.len(), 1));
            let last = panels.len() - 1;
            for (k, (p, a)) in panels.iter().zip(areas.iter()).enumerate() {
                let y_range = p
                    .y_range
                    .or_else(|| y_extent(&p.series))
                    .unwrap_or((0.0, 1.0));
                let xl = if k == last { f.x_label.as_str() } else { "" };
                draw_lines(
                    a,
                    &p.series,
                    xl,
                    &p.y_label,
                    x_range,
                    pad(y_range, 0.05),
                    k == last,
                    f.x_log,
                )?;
            }
        }
        Figure::Surface(f) => draw_surface(&root, f)?,
        Figure::Bars(f) => draw_bars(&root, f)?,
        Figure::Histogram(f) => draw_histogram(&root, f)?,
    }
    root.present().map_err(e2s)
}

/// The panel with every x replaced by log10 x (x ≤ 0 and non-finite x dropped).
fn log10_x(p: &Panel) -> Panel {
    Panel {
        series: p
            .series
            .iter()
            .map(|s| Series {
                points: s
                    .points
                    .iter()
                    .filter(|(x, _)| *x > 0.0 && x.is_finite())
                    .map(|&(x, y)| (x.log10(), y))
                    .collect(),
                ..s.clone()
            })
            .collect(),
        ..p.clone()
    }
}

/// 10^v as a tick label: 0.001, 0.01, …, 1, 10, 1000; other exponents in short form.
fn format_decade(v: f64) -> String {
    let x = 10f64.powf(v);
    if (v - v.round()).abs() < 1e-9 {
        let e = v.round() as i32;
        if (-4..=4).contains(&e) {
            return if e < 0 {
                format!("{:.*}", (-e) as usize, x)
            } else {
                format!("{x:.0}")
            };
        }
        return format!("1e{e}");
    }
    format!("{x:.3}")
}

fn finite_points(s: &Series) -> impl Iterator<Item = (f64, f64)> + '_ {
    s.points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
}

fn x_extent(series: &[Series]) -> Option<(f64, f64)> {
    extent(series.iter().flat_map(|s| finite_points(s).map(|p| p.0)))
}

fn y_extent(series: &[Series]) -> Option<(f64, f64)> {
    extent(series.iter().flat_map(|s| finite_points(s).map(|p| p.1)))
}

fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let mut r: Option<(f64, f64)> = None;
    for v in values {
        r = Some(match r {
            None => (v, v),
            Some((a, b)) => (a.min(v), b.max(v)),
        });
    }
    r
}

/// Widens a range by `frac` on each side, and makes an empty range usable.
fn pad((lo, hi): (f64, f64), frac: f64) -> (f64, f64) {
    if hi > lo {
        let m = (hi - lo) * frac;
        (lo - m, hi + m)
    } else {
        let m = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        (lo - m, hi + m)
    }
}

#[allow(clippy::too_many_arguments)]
fn draw_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    series: &[Series],
    x_label: &str,
    y_label: &str,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    x_labels: bool,
    x_log: bool,
) -> DrawResult {
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(if x_labels { 45 } else { 10 })
        .y_label_area_size(75)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e2s)?;
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17));
    // x is log10 of the value: label the value (whole decades when the span allows).
    let pow10 = |v: &f64| format_decade(*v);
    if x_log {
        let decades = ((x1 - x0).floor() as usize).clamp(2, 12);
        mesh.x_labels(decades + 1).x_label_formatter(&pow10);
    }
    if x_labels {
        mesh.x_desc(x_label);
    } else {
        mesh.x_label_formatter(&|_| String::new());
    }
    mesh.draw().map_err(e2s)?;
    draw_series_on(&mut chart, series, 0, (x0, x1), (y0, y1))
}

/// `series` on `chart` in the palette from colour `first_color`, with a legend in the emptiest
/// corner if any is named.
fn draw_series_on<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    series: &[Series],
    first_color: usize,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> DrawResult {
    let mut labelled = false;
    for (i, s) in series.iter().enumerate() {
        let c = color(first_color + i);
        let pts: Vec<(f64, f64)> = finite_points(s).collect();
        let style = c.stroke_width(2);
        let anno = match s.style {
            Style::Line => chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(e2s)?,
            Style::Dashed => chart
                .draw_series(DashedLineSeries::new(pts, 8, 5, style))
                .map_err(e2s)?,
            Style::Step => {
                let mut stepped = Vec::with_capacity(pts.len() * 2);
                for (k, &(x, y)) in pts.iter().enumerate() {
                    if k > 0 {
                        stepped.push((x, pts[k - 1].1));
                    }
                    stepped.push((x, y));
                }
                chart
                    .draw_series(LineSeries::new(stepped, style))
                    .map_err(e2s)?
            }
            Style::Points => chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))
                .map_err(e2s)?,
        };
        if !s.name.is_empty() {
            labelled = true;
            anno.label(s.name.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(3))
            });
        }
    }
    if labelled {
        let (w, h) = chart.plotting_area().dim_in_pixel();
        let corner = legend_corner(series, (x0, x1), (y0, y1), (w as f64, h as f64));
        chart
            .configure_series_labels()
            .position(corner)
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .draw()
            .map_err(e2s)?;
    }
    Ok(())
}

/// The corner of the plot whose legend box would cover the fewest data points (and line
/// midpoints): upper right unless another corner is emptier. `plot` is the plotting area's
/// size in pixels; the box size is estimated from the labels (15 px font).
fn legend_corner(
    series: &[Series],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    (plot_w, plot_h): (f64, f64),
) -> SeriesLabelPosition {
    let named: Vec<&Series> = series.iter().filter(|s| !s.name.is_empty()).collect();
    let longest = named
        .iter()
        .map(|s| s.name.chars().count())
        .max()
        .unwrap_or(0) as f64;
    // Fractions of the plot the box takes: about 8 px per character plus the line sample,
    // 20 px per row; never more than half the width or 60 % of the height.
    let bw = ((longest * 8.0 + 50.0) / plot_w.max(1.0)).min(0.5);
    let bh = ((named.len() as f64 * 20.0 + 14.0) / plot_h.max(1.0)).min(0.6);
    let (sx, sy) = (x1 - x0, y1 - y0);
    if !(sx > 0.0 && sy > 0.0) {
        return SeriesLabelPosition::UpperRight;
    }
    let corners = [
        (
            SeriesLabelPosition::UpperRight,
            (1.0 - bw, 1.0),
            (1.0 - bh, 1.0),
        ),
        (SeriesLabelPosition::UpperLeft, (0.0, bw), (1.0 - bh, 1.0)),
        (SeriesLabelPosition::LowerRight, (1.0 - bw, 1.0), (0.0, bh)),
        (SeriesLabelPosition::LowerLeft, (0.0, bw), (0.0, bh)),
    ];
    let mut counts = [0usize; 4];
    for s in series {
        let pts: Vec<(f64, f64)> = finite_points(s)
            .map(|(x, y)| ((x - x0) / sx, (y - y0) / sy))
            .collect();
        let mids = pts
            .windows(2)
            .map(|w| (0.5 * (w[0].0 + w[1].0), 0.5 * (w[0].1 + w[1].1)));
        for (u, v) in pts.iter().copied().chain(mids) {
            for (k, (_, (ua, ub), (va, vb))) in corners.iter().enumerate() {
                if u >= *ua && u <= *ub && v >= *va && v <= *vb {
                    counts[k] += 1;
                }
            }
        }
    }
    let best = (0..4).min_by_key(|&k| (counts[k], k)).unwrap_or(0);
    corners[best].0.clone()
}

fn draw_surface<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &Surface) -> DrawResult {
    let (nx, ny) = (f.x.len(), f.y.len());
    if nx < 2 || ny < 2 {
        return Err(data_err(
            &f.title,
            "a surface needs at least 2 x and 2 y values",
        ));
    }
    if f.z.len() != ny || f.z.iter().any(|row| row.len() != nx) {
        return Err(data_err(
            &f.title,
            "z must have one row per y value and one column per x value",
        ));
    }
    let (zmin, zmax) = pad(
        extent(f.z.iter().flatten().copied().filter(|v| v.is_finite())).unwrap_or((0.0, 1.0)),
        0.0,
    );
    let area = root.titled(&f.title, ("sans-serif", 24)).map_err(e2s)?;
    let (w, _) = area.dim_in_pixel();
    let (main, bar) = area.split_horizontally(w.saturating_sub(130));
    // Cell edges halfway between grid points.
    let edges = |v: &[f64]| -> Vec<f64> {
        let mut e = Vec::with_capacity(v.len() + 1);
        e.push(v[0] - 0.5 * (v[1] - v[0]));
        for k in 0..v.len() - 1 {
            e.push(0.5 * (v[k] + v[k + 1]));
        }
        let n = v.len();
        e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
        e
    };
    let (ex, ey) = (edges(&f.x), edges(&f.y));
    let mut chart = ChartBuilder::on(&main)
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(ex[0]..ex[nx], ey[0]..ey[ny])
        .map_err(e2s)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&f.x_label)
        .y_desc(&f.y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(e2s)?;
    let cells = (0..ny).flat_map(|j| (0..nx).map(move |i| (i, j)));
    chart
        .draw_series(cells.map(|(i, j)| {
            let v = f.z[j][i];
            let c = if v.is_finite() {
                ViridisRGB::get_color_normalized(v, zmin, zmax)
            } else {
                RGBColor(200, 200, 200)
            };
            Rectangle::new([(ex[i], ey[j]), (ex[i + 1], ey[j + 1])], c.filled())
        }))
        .map_err(e2s)?;
    // Overlays from the palette's red on, which stands out on viridis.
    draw_series_on(&mut chart, &f.overlay, 1, (ex[0], ex[nx]), (ey[0], ey[ny]))?;
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(12)
        .margin_bottom(57)
        .margin_right(10)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, zmin..zmax)
        .map_err(e2s)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(&f.z_label)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(e2s)?;
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let a = zmin + (zmax - zmin) * k as f64 / steps as f64;
        let b = zmin + (zmax - zmin) * (k + 1) as f64 / steps as f64;
        let c = ViridisRGB::get_color_normalized(0.5 * (a + b), zmin, zmax);
        Rectangle::new([(0.0, a), (1.0, b)], c.filled())
    }))
    .map_err(e2s)?;
    Ok(())
}

fn draw_bars<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &BarChart) -> DrawResult {
    let n = f.categories.len();
    if n == 0 || f.groups.is_empty() {
        return Err(data_err(
            &f.title,
            "a bar chart needs categories and at least one group",
        ));
    }
    if let Some(g) = f.groups.iter().find(|g| g.values.len() != n) {
        return Err(data_err(
            &f.title,
            &format!(
                "group `{}` has {} values for {n} categories",
                g.name,
                g.values.len()
            ),
        ));
    }
    let (lo, hi) = extent(
        f.groups
            .iter()
            .flat_map(|g| g.values.iter().copied())
            .filter(|v| v.is_finite()),
    )
    .unwrap_or((0.0, 1.0));
    let (y0, y1) = pad((lo.min(0.0), hi.max(0.0)), 0.05);
    let area = root.titled(&f.title, ("sans-serif", 24)).map_err(e2s)?;
    let mut chart = ChartBuilder::on(&area)
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), y0..y1)
        .map_err(e2s)?;
    let cats = f.categories.clone();
    let fmt = move |v: &f64| {
        let k = v.round();
        if (v - k).abs() < 1e-9 && k >= 0.0 && (k as usize) < cats.len() {
            cats[k as usize].clone()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n.min(40))
        .x_label_formatter(&fmt)
        .y_desc(&f.y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(e2s)?;
    let g = f.groups.len() as f64;
    let width = 0.8 / g;
    for (gi, group) in f.groups.iter().enumerate() {
        let c = color(gi);
        let bars = group
            .values
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .map(move |(k, &v)| {
                let left = k as f64 - 0.4 + width * gi as f64;
                Rectangle::new([(left, 0.0), (left + width * 0.92, v)], c.filled())
            });
        chart
            .draw_series(bars)
            .map_err(e2s)?
            .label(group.name.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], c.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(e2s)?;
    Ok(())
}

fn draw_histogram<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &Histogram) -> DrawResult {
    if f.bins == 0 || f.samples.is_empty() {
        return Err(data_err(
            &f.title,
            "a histogram needs bins > 0 and at least one sample",
        ));
    }
    let (lo, hi) = pad(
        extent(
            f.samples
                .iter()
                .flat_map(|(_, v)| v.iter().copied())
                .filter(|v| v.is_finite()),
        )
        .unwrap_or((0.0, 1.0)),
        0.0,
    );
    let bw = (hi - lo) / f.bins as f64;
    let counts: Vec<Vec<f64>> = f
        .samples
        .iter()
        .map(|(_, v)| {
            let mut c = vec![0.0; f.bins];
            let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
            for x in &finite {
                let k = (((x - lo) / bw) as usize).min(f.bins - 1);
                c[k] += 1.0;
            }
            if f.normalize && !finite.is_empty() {
                let n = finite.len() as f64;
                c.iter_mut().for_each(|x| *x /= n);
            }
            c
        })
        .collect();
    let top = counts.iter().flatten().copied().fold(0.0, f64::max);
    let area = root.titled(&f.title, ("sans-serif", 24)).map_err(e2s)?;
    let mut chart = ChartBuilder::on(&area)
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(lo..hi, 0.0..(top * 1.08).max(1e-12))
        .map_err(e2s)?;
    chart
        .configure_mesh()
        .x_desc(&f.x_label)
        .y_desc(&f.y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(e2s)?;
    for (si, ((name, _), c)) in f.samples.iter().zip(&counts).enumerate() {
        let col = color(si);
        let alpha = if f.samples.len() > 1 { 0.45 } else { 0.8 };
        chart
            .draw_series(c.iter().enumerate().map(move |(k, &v)| {
                let x = lo + bw * k as f64;
                Rectangle::new([(x, 0.0), (x + bw, v)], col.mix(alpha).filled())
            }))
            .map_err(e2s)?
            .label(name.clone())
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 14, y + 6)], col.mix(alpha).filled())
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(e2s)?;
    Ok(())
}

#[cfg(test)]
mod legend_tests {
    use super::*;

    fn corner_for(points: Vec<(f64, f64)>) -> SeriesLabelPosition {
        let s = vec![Series::line("a series", points)];
        legend_corner(&s, (0.0, 10.0), (0.0, 10.0), (800.0, 400.0))
    }

    fn is(p: SeriesLabelPosition, q: SeriesLabelPosition) -> bool {
        format!("{p:?}") == format!("{q:?}")
    }

    #[test]
    fn the_legend_goes_to_the_emptiest_corner() {
        // A rising line fills the lower-left and upper-right corners.
        let rising: Vec<(f64, f64)> = (0..=100)
            .map(|i| (i as f64 / 10.0, i as f64 / 10.0))
            .collect();
        let c = corner_for(rising);
        assert!(
            is(c.clone(), SeriesLabelPosition::UpperLeft)
                || is(c.clone(), SeriesLabelPosition::LowerRight),
            "{c:?}"
        );
        // A falling one: upper left and lower right are taken.
        let falling: Vec<(f64, f64)> = (0..=100)
            .map(|i| (i as f64 / 10.0, 10.0 - i as f64 / 10.0))
            .collect();
        let c = corner_for(falling);
        assert!(
            is(c.clone(), SeriesLabelPosition::UpperRight)
                || is(c.clone(), SeriesLabelPosition::LowerLeft),
            "{c:?}"
        );
        // Data in the middle only: the default, upper right.
        let flat: Vec<(f64, f64)> = (0..=100).map(|i| (2.0 + i as f64 / 20.0, 5.0)).collect();
        assert!(is(corner_for(flat), SeriesLabelPosition::UpperRight));
    }
}
