//! The figures: band diagrams and transmissibility curves, drawn with plotters into SVG or
//! PNG (chosen by the file's extension).
//!
//! Text needs a TrueType font: the first found of `$MOUNTSIM_FONT` and the usual DejaVu and
//! Liberation paths is registered once per process.

mod campbell;
mod disorder;
mod orders;
mod time;

pub use campbell::{campbell, CampbellFigure};
pub use disorder::disorder;
pub use orders::{order_cuts, OrderPanel, OrderSeries};
pub use time::{time_panels, TimePanel, TimeSeries};

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;

/// One band structure to draw.
pub struct BandSeries {
    /// Legend label.
    pub label: String,
    /// `(frequency_hz, alpha_np, beta_rad)` per frequency.
    pub points: Vec<(f64, f64, f64)>,
    /// Stop bands to shade, `(lower_hz, upper_hz)`.
    pub stop_bands: Vec<(f64, f64)>,
}

/// One transmissibility curve to draw.
#[derive(Debug, Clone)]
pub struct FrfSeries {
    /// Legend label.
    pub label: String,
    /// `(frequency_hz, magnitude_db)` per frequency.
    pub points: Vec<(f64, f64)>,
    /// Draw dashed (lumped models).
    pub dashed: bool,
}

/// Why a figure could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// The file's extension is neither `.svg` nor `.png`.
    #[error("the plot's extension must be .svg or .png (got \"{}\")", .0.display())]
    Extension(PathBuf),
    /// No TrueType font was found.
    #[error("plots need a TrueType font and none was found (tried {tried}); set MOUNTSIM_FONT to a .ttf file")]
    NoFont {
        /// The paths tried, comma-separated.
        tried: String,
    },
    /// There is nothing to draw.
    #[error("nothing to plot")]
    Empty,
    /// The drawing backend failed (for example, the file could not be written).
    #[error("plotting failed: {0}")]
    Backend(String),
}

/// What every figure returns.
pub type PlotResult = Result<(), PlotError>;

const FONT_CANDIDATES: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// Registers the first TrueType font found (MOUNTSIM_FONT, then the usual system paths) as
/// `sans-serif`, once per process.
pub(crate) fn ensure_font() -> PlotResult {
    static FONT: OnceLock<PlotResult> = OnceLock::new();
    FONT.get_or_init(|| {
        let mut candidates: Vec<String> = Vec::new();
        if let Ok(p) = std::env::var("MOUNTSIM_FONT") {
            candidates.push(p);
        }
        candidates.extend(FONT_CANDIDATES.iter().map(|s| s.to_string()));
        for path in &candidates {
            if let Ok(bytes) = std::fs::read(path) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return Ok(());
                }
            }
        }
        Err(PlotError::NoFont {
            tried: candidates.join(", "),
        })
    })
    .clone()
}

/// Draws `draw` into `path`, an `.svg` or `.png` of `size` pixels.
fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl Fn(DrawingArea<SVGBackend, Shift>) -> PlotResult,
    draw_png: impl Fn(DrawingArea<BitMapBackend, Shift>) -> PlotResult,
) -> PlotResult {
    ensure_font()?;
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "svg" => draw(SVGBackend::new(path, size).into_drawing_area()),
        "png" => draw_png(BitMapBackend::new(path, size).into_drawing_area()),
        _ => Err(PlotError::Extension(path.to_path_buf())),
    }
}

fn err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Backend(e.to_string())
}

/// A page: `root` filled white, with `title` above what is drawn below it.
fn titled_page<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, PlotError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    root.titled(title, ("sans-serif", 24)).map_err(err)
}

/// How one chart is framed: its axis titles, the room for its y labels and an optional
/// caption above it. Every chart has a margin of 12 pixels and 40 for the x labels.
struct Frame<'t> {
    x_desc: &'t str,
    y_desc: &'t str,
    y_label_area: u32,
    /// The caption and its font size.
    caption: Option<(&'t str, u32)>,
    /// The y labels as powers of ten (`1e5`), for a logarithmic axis.
    exponent_y_labels: bool,
}

impl<'t> Frame<'t> {
    /// A frame without a caption, the y labels as the axis writes them.
    fn new(x_desc: &'t str, y_desc: &'t str, y_label_area: u32) -> Self {
        Frame {
            x_desc,
            y_desc,
            y_label_area,
            caption: None,
            exponent_y_labels: false,
        }
    }

    /// The same frame with `caption` above it in `size` points.
    fn caption(self, caption: &'t str, size: u32) -> Self {
        Frame {
            caption: Some((caption, size)),
            ..self
        }
    }

    /// The same frame with the y labels as powers of ten.
    fn exponent_y_labels(self) -> Self {
        Frame {
            exponent_y_labels: true,
            ..self
        }
    }

    /// A chart on `area` over `x` by `y`, its mesh and axis titles drawn.
    #[allow(clippy::type_complexity)]
    fn chart<'a, DB, X, Y>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
        x: X,
        y: Y,
    ) -> Result<ChartContext<'a, DB, Cartesian2d<X::CoordDescType, Y::CoordDescType>>, PlotError>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
        X: AsRangedCoord<Value = f64>,
        Y: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let mut builder = ChartBuilder::on(area);
        builder
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(self.y_label_area);
        if let Some((caption, size)) = self.caption {
            builder.caption(caption, ("sans-serif", size));
        }
        let mut chart = builder.build_cartesian_2d(x, y).map_err(err)?;
        let exponent = |v: &f64| format!("{v:.0e}");
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(self.x_desc).y_desc(self.y_desc);
        if self.exponent_y_labels {
            mesh.y_label_formatter(&exponent);
        }
        mesh.draw().map_err(err)?;
        Ok(chart)
    }
}

/// The chart's legend at `position`, on a translucent white box with a black border.
fn legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> PlotResult
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(position)
        .draw()
        .map_err(err)
}

/// How a curve is labelled in the legend.
#[derive(Debug, Clone, Copy)]
enum Legend<'a> {
    /// Not at all.
    None,
    /// By a short solid line.
    Line(&'a str),
    /// By a short line that shows the curve's dashing: two strokes, with a gap between them
    /// for a dashed curve, touching for a solid one.
    Dashing(&'a str),
}

/// `data` as a line in `color`, 2 pixels wide, dashed (8 on, 5 off) if `dashed`, labelled
/// in the legend as `legend` says.
fn draw_curve<'a, DB, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    data: Vec<(f64, f64)>,
    color: RGBColor,
    dashed: bool,
    legend: Legend<'_>,
) -> PlotResult
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let style = color.stroke_width(2);
    let drawn = if dashed {
        chart
            .draw_series(DashedLineSeries::new(data, 8, 5, style))
            .map_err(err)?
    } else {
        chart
            .draw_series(LineSeries::new(data, style))
            .map_err(err)?
    };
    match legend {
        Legend::None => {}
        Legend::Line(label) => {
            drawn.label(label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        }
        Legend::Dashing(label) => {
            let gap = if dashed { 4 } else { 0 };
            drawn.label(label).legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (10 - gap, 0)], color.stroke_width(2))
                    + PathElement::new(vec![(10 + gap, 0), (20, 0)], color.stroke_width(2))
            });
        }
    }
    Ok(())
}

const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

/// The band diagram: alpha (top) and beta (bottom) against frequency, stop bands shaded
/// (the first series' bands in grey, further series' bands as outlines).
pub fn bands(path: &Path, title: &str, series: &[BandSeries]) -> PlotResult {
    render(
        path,
        (1100, 800),
        |root| draw_bands(root, title, series),
        |root| draw_bands(root, title, series),
    )
}

fn draw_bands<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    series: &[BandSeries],
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    let root = titled_page(root, &format!("{title}: propagation constant per cell"))?;
    let (upper, lower) = root.split_vertically(root.dim_in_pixel().1 / 2);
    let Some(first) = series.first() else {
        return Err(PlotError::Empty);
    };
    let f_lo = first.points.first().map_or(0.0, |p| p.0);
    let f_hi = first.points.last().map_or(1.0, |p| p.0);
    let alpha_max = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .fold(0.0f64, f64::max)
        .max(1e-3)
        * 1.05;

    for (panel, area, y_max, y_label) in [
        (0, &upper, alpha_max, "alpha (Np per cell)"),
        (
            1,
            &lower,
            std::f64::consts::PI * 1.05,
            "beta (rad per cell)",
        ),
    ] {
        let mut chart =
            Frame::new("frequency (Hz)", y_label, 70).chart(area, f_lo..f_hi, 0.0..y_max)?;
        for (i, s) in series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            for b in &s.stop_bands {
                let rect = if i == 0 {
                    Rectangle::new(
                        [(b.0, 0.0), (b.1, y_max)],
                        RGBColor(200, 200, 200).mix(0.5).filled(),
                    )
                } else {
                    Rectangle::new([(b.0, 0.0), (b.1, y_max)], color.mix(0.8).stroke_width(1))
                };
                chart.draw_series(std::iter::once(rect)).map_err(err)?;
            }
            let data = s
                .points
                .iter()
                .map(|p| (p.0, if panel == 0 { p.1 } else { p.2 }))
                .collect();
            let label = if panel == 0 {
                Legend::Line(&s.label)
            } else {
                Legend::None
            };
            draw_curve(&mut chart, data, color, false, label)?;
        }
        if panel == 0 {
            legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
    }
    root.present().map_err(err)
}

/// Transmissibility magnitude (dB) against frequency, every curve overlaid.
pub fn frf(path: &Path, title: &str, series: &[FrfSeries]) -> PlotResult {
    curves(
        path,
        title,
        "frequency (Hz)",
        "transmissibility (dB)",
        series,
    )
}

/// Curves in dB (or any unit) against a linear x axis, overlaid.
pub fn curves(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[FrfSeries],
) -> PlotResult {
    render(
        path,
        (1100, 650),
        |root| draw_frf(root, title, x_label, y_label, series),
        |root| draw_frf(root, title, x_label, y_label, series),
    )
}

fn draw_frf<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[FrfSeries],
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let Some(first) = series.first() else {
        return Err(PlotError::Empty);
    };
    let f_lo = first.points.first().map_or(0.0, |p| p.0);
    let f_hi = first.points.last().map_or(1.0, |p| p.0);
    let values = || {
        series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .filter(|v| v.is_finite())
    };
    let y_max = values().fold(f64::NEG_INFINITY, f64::max).max(0.0) + 5.0;
    let y_min = values().fold(f64::INFINITY, f64::min).max(y_max - 250.0) - 5.0;
    let mut chart = Frame::new(x_label, y_label, 70).caption(title, 24).chart(
        &root,
        f_lo..f_hi,
        y_min..y_max,
    )?;
    for (i, s) in series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let data: Vec<(f64, f64)> = s.points.iter().map(|p| (p.0, p.1.max(y_min))).collect();
        draw_curve(&mut chart, data, color, s.dashed, Legend::Line(&s.label))?;
    }
    legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
    root.present().map_err(err)
}

/// One dynamic stiffness curve to draw.
pub struct StiffnessSeries {
    /// Legend label.
    pub label: String,
    /// `[frequency_hz, |k21| N/m, arg k21 deg, |k11| N/m, arg k11 deg]` per frequency.
    pub points: Vec<[f64; 5]>,
    /// Draw dashed (lumped models).
    pub dashed: bool,
}

/// The dynamic stiffness of mounts, receiver end blocked: the blocked transfer stiffness
/// `k21` (left) and the driving-point stiffness `k11` (right), magnitude on a logarithmic
/// axis in N/m (top) and loss angle in degrees (bottom), every curve overlaid.
pub fn dynamic_stiffness(path: &Path, title: &str, series: &[StiffnessSeries]) -> PlotResult {
    render(
        path,
        (1300, 850),
        |root| draw_stiffness(root, title, series),
        |root| draw_stiffness(root, title, series),
    )
}

fn draw_stiffness<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    series: &[StiffnessSeries],
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    let root = titled_page(root, title)?;
    let Some(first) = series.first() else {
        return Err(PlotError::Empty);
    };
    let f_lo = first.points.first().map_or(0.0, |p| p[0]);
    let f_hi = first.points.last().map_or(1.0, |p| p[0]);
    let panels = root.split_evenly((2, 2));
    // Columns: (magnitude index, angle index, name).
    for (col, (mag, ang, name)) in [(1, 2, "blocked transfer k21"), (3, 4, "driving point k11")]
        .into_iter()
        .enumerate()
    {
        let finite = |idx: usize| {
            series
                .iter()
                .flat_map(move |s| s.points.iter().map(move |p| p[idx]))
                .filter(|v| v.is_finite() && *v > 0.0)
        };
        let k_max = finite(mag).fold(f64::MIN_POSITIVE, f64::max) * 2.0;
        // Below 1e-8 of the largest value there is nothing to read (anti-resonances
        // of an undamped mount would pull the axis to zero).
        let k_min = finite(mag).fold(k_max, f64::min).max(k_max * 1e-8) * 0.5;
        let symbol = &name[name.len() - 3..];
        let magnitude = format!("|{symbol}| (N/m)");
        let mut chart = Frame::new("frequency (Hz)", &magnitude, 80)
            .caption(name, 18)
            .exponent_y_labels()
            .chart(&panels[col], f_lo..f_hi, (k_min..k_max).log_scale())?;
        for (i, s) in series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let data: Vec<(f64, f64)> =
                s.points.iter().map(|p| (p[0], p[mag].max(k_min))).collect();
            draw_curve(&mut chart, data, color, s.dashed, Legend::Line(&s.label))?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;

        let angle = format!("loss angle of {symbol} (deg)");
        let mut chart = Frame::new("frequency (Hz)", &angle, 80).chart(
            &panels[col + 2],
            f_lo..f_hi,
            -185.0..185.0,
        )?;
        for (i, s) in series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            for run in unwrapped_runs(s.points.iter().map(|p| (p[0], p[ang]))) {
                draw_curve(&mut chart, run, color, s.dashed, Legend::None)?;
            }
        }
    }
    root.present().map_err(err)
}

/// An angle curve in degrees split where it wraps (a jump of more than 180 degrees between
/// neighbours), so that no line crosses the panel at a wrap.
fn unwrapped_runs(points: impl Iterator<Item = (f64, f64)>) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    for p in points.filter(|p| p.1.is_finite()) {
        match runs.last_mut() {
            Some(run) if run.last().is_some_and(|q| (p.1 - q.1).abs() <= 180.0) => run.push(p),
            _ => runs.push(vec![p]),
        }
    }
    runs
}
