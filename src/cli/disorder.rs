//! `mountsim disorder`: an ensemble of randomly perturbed mounts ([`crate::disorder`]): per
//! frequency the percentiles and means of the samples' transmissibility and the localisation
//! factor, beside the periodic mount's transmissibility and attenuation.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Serialize;

use super::args::{DampingArg, OutputArgs};
use super::bands::describe_mount;
use super::output::{outln, print_json, OutputFile};
use crate::disorder::{
    ensemble, Disorder, DisorderError, Distribution, Ensemble, EnsembleParameters, EnsemblePoint,
    FrequencyGrid,
};
use crate::error::{Error, Result};
use crate::scene::read_mount;
use crate::tmm::{stop_bands, Damping};

/// The distribution of the relative deviations (`--distribution`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DistributionArg {
    /// Normal, truncated at +-3 sigma (redrawn beyond), standard deviation sigma.
    Normal,
    /// Uniform on +-sqrt(3) sigma (standard deviation sigma).
    Uniform,
}

/// Arguments of `mountsim disorder`.
#[derive(Debug, Args)]
pub struct DisorderArgs {
    /// The mount file (JSON, see scenes/mounts/).
    pub mount: PathBuf,
    /// Standard deviation of the relative deviation of every cell segment's length,
    /// diameter and Young's modulus (0.05: 5 %).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    sigma: f64,
    /// Number of samples (randomly perturbed mounts).
    #[arg(long, value_name = "N")]
    samples: usize,
    /// Distribution of the relative deviations.
    #[arg(long, value_enum, default_value_t = DistributionArg::Normal)]
    distribution: DistributionArg,
    /// Seed of the generator (sample i draws from its own stream: runs reproduce).
    #[arg(long, value_name = "K", default_value_t = 1)]
    seed: u64,
    /// Use this many cells instead of the file's count.
    #[arg(long, value_name = "N")]
    cells: Option<usize>,
    /// Lowest frequency, Hz.
    #[arg(
        long = "f-min",
        value_name = "HZ",
        default_value_t = 10.0,
        allow_negative_numbers = true
    )]
    f_min_hz: f64,
    /// Highest frequency, Hz.
    #[arg(
        long = "f-max",
        value_name = "HZ",
        default_value_t = 5000.0,
        allow_negative_numbers = true
    )]
    f_max_hz: f64,
    /// Number of frequency points (linear spacing, both ends included).
    #[arg(long, value_name = "N", default_value_t = 2000)]
    points: usize,
    /// Damping model: none or hysteretic (the loss factors).
    #[arg(long, default_value = "hysteretic", value_name = "MODEL")]
    damping: DampingArg,
    #[command(flatten)]
    output: OutputArgs,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

/// The whole report of `mountsim disorder`.
#[derive(Debug, Serialize)]
pub struct DisorderReport {
    /// The mount's name.
    pub mount: String,
    /// The file it was read from.
    pub file: String,
    /// Cells per sample.
    pub cells: usize,
    /// Standard deviation of the relative deviations.
    pub sigma: f64,
    /// "normal" or "uniform".
    pub distribution: String,
    /// The generator's seed.
    pub seed: u64,
    /// Samples.
    pub samples: usize,
    /// The damping model.
    pub damping: String,
    /// Cells in the localisation chain (samples times cells).
    pub chain_cells: u64,
    /// Batches of the localisation factor's standard error.
    pub batches: usize,
    /// Wall time of the ensemble, s.
    pub wall_time_s: f64,
    /// Threads it ran on.
    pub threads: usize,
    /// One point per frequency.
    pub points: Vec<EnsemblePoint>,
}

/// The command-line argument a library parameter comes from.
fn argument_of(e: DisorderError) -> Error {
    let argument = match e.parameter {
        "sigma" => "--sigma",
        "samples" => "--samples",
        "f_min_hz" => "--f-min",
        "f_max_hz" => "--f-max",
        "points" => "--points",
        "damping" => "--damping",
        "cells" => "--cells",
        other => other,
    };
    Error::argument(argument, e.reason)
}

/// Runs `mountsim disorder`.
pub fn run(args: &DisorderArgs) -> Result<()> {
    let distribution = match args.distribution {
        DistributionArg::Normal => Distribution::Normal,
        DistributionArg::Uniform => Distribution::Uniform,
    };
    let disorder = Disorder::new(args.sigma, distribution, args.seed).map_err(argument_of)?;
    let grid =
        FrequencyGrid::linear(args.f_min_hz, args.f_max_hz, args.points).map_err(argument_of)?;
    let plot_file = match &args.output.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.output.force, "--plot")?),
        None => None,
    };
    let mut mount = read_mount(&args.mount)?;
    if let Some(n) = args.cells {
        mount = mount
            .with_cells(n)
            .map_err(|e| Error::argument("--cells", e.reason))?;
    }
    let parameters = EnsembleParameters {
        samples: args.samples,
        damping: args.damping.0,
        ..EnsembleParameters::default()
    };

    let show = !args.quiet && !args.output.json && std::io::stderr().is_terminal();
    let bar = show.then(|| {
        let bar = ProgressBar::new(grid.points() as u64);
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} frequencies, ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar
    });
    let progress = |n: usize| {
        if let Some(b) = &bar {
            b.inc(n as u64);
        }
    };
    let started = Instant::now();
    let result = ensemble(&mount, &disorder, &grid, &parameters, Some(&progress));
    let wall_time_s = started.elapsed().as_secs_f64();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let Ensemble {
        points,
        samples,
        cells,
        chain_cells,
        batches,
    } = result.map_err(argument_of)?;

    let report = DisorderReport {
        mount: mount.name().to_string(),
        file: args.mount.display().to_string(),
        cells,
        sigma: disorder.sigma(),
        distribution: distribution.name().to_string(),
        seed: disorder.seed(),
        samples,
        damping: args.damping.describe(),
        chain_cells,
        batches,
        wall_time_s,
        threads: rayon::current_num_threads(),
        points,
    };

    if let Some(file) = plot_file {
        let bands: Vec<(f64, f64)> = stop_bands(
            &mount.continuum_cell(Damping::None),
            args.f_min_hz,
            args.f_max_hz,
        )
        .iter()
        .map(|b| (b.lower_hz, b.upper_hz))
        .collect();
        plot(file.partial_path(), &report, &bands).map_err(|reason| Error::Write {
            path: file.target().to_path_buf(),
            reason,
        })?;
        let path = file.commit()?;
        if !args.output.json {
            eprintln!("wrote {}", path.display());
        }
    }

    if args.output.json {
        print_json(&report)?;
    } else if args.output.csv {
        print_csv(&report)?;
    } else {
        outln!("{}", describe_mount(&mount));
        print_table(&report)?;
    }
    Ok(())
}

/// The table rows printed: about 40, evenly spaced, the last frequency included.
fn decimated(n: usize) -> Vec<usize> {
    let step = n.div_ceil(40).max(1);
    let mut rows: Vec<usize> = (0..n).step_by(step).collect();
    if rows.last() != Some(&(n - 1)) {
        rows.push(n - 1);
    }
    rows
}

fn print_table(report: &DisorderReport) -> Result<()> {
    outln!(
        "disorder: sigma {} ({}), seed {}, {} samples of {} cells; every cell segment's length, diameter and modulus perturbed",
        report.sigma,
        match report.distribution.as_str() {
            "normal" => "normal, truncated at +-3 sigma",
            _ => "uniform on +-sqrt(3) sigma",
        },
        report.seed,
        report.samples,
        report.cells
    );
    outln!("damping: {}", report.damping);
    outln!(
        "localisation chain: {} cells, standard error from {} batch means; wall time {:.2} s on {} threads",
        report.chain_cells,
        report.batches,
        report.wall_time_s,
        report.threads
    );
    outln!(
        "{:>10} {:>11} {:>9} {:>9} {:>9} {:>9} {:>11} {:>11} {:>9} {:>11}",
        "f Hz",
        "periodic dB",
        "mean dB",
        "p5 dB",
        "median dB",
        "p95 dB",
        "mean|TR| dB",
        "gamma Np",
        "+- Np",
        "alpha Np"
    );
    for i in decimated(report.points.len()) {
        let p = &report.points[i];
        outln!(
            "{:>10.2} {:>11.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>11.3} {:>11.4e} {:>9.1e} {:>11.4e}",
            p.frequency_hz,
            p.periodic_db,
            p.mean_db,
            p.p5_db,
            p.median_db,
            p.p95_db,
            p.mean_magnitude_db,
            p.localisation_np,
            p.localisation_error_np,
            p.periodic_alpha_np
        );
    }
    Ok(())
}

fn print_csv(report: &DisorderReport) -> Result<()> {
    outln!(
        "frequency_hz,periodic_db,mean_db,mean_magnitude_db,p5_db,median_db,p95_db,min_db,max_db,localisation_np,localisation_error_np,periodic_alpha_np,periodic_beta_rad"
    );
    for p in &report.points {
        outln!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            p.frequency_hz,
            p.periodic_db,
            p.mean_db,
            p.mean_magnitude_db,
            p.p5_db,
            p.median_db,
            p.p95_db,
            p.min_db,
            p.max_db,
            p.localisation_np,
            p.localisation_error_np,
            p.periodic_alpha_np,
            p.periodic_beta_rad
        );
    }
    Ok(())
}

// ---- The figure --------------------------------------------------------------------------

fn plot_error<E: std::fmt::Debug>(e: E) -> String {
    format!("plotting failed: {e:?}")
}

/// The figure: the samples' transmissibility (5-95 % band, median, means) against the
/// periodic mount's (top), and the localisation factor against the periodic attenuation on
/// a logarithmic axis (bottom); stop bands of the undamped cell shaded.
fn plot(
    path: &Path,
    report: &DisorderReport,
    stop_bands: &[(f64, f64)],
) -> std::result::Result<(), String> {
    crate::plot::ensure_font()?;
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let size = (1100, 900);
    match ext.as_str() {
        "svg" => draw(
            SVGBackend::new(path, size).into_drawing_area(),
            report,
            stop_bands,
        ),
        "png" => draw(
            BitMapBackend::new(path, size).into_drawing_area(),
            report,
            stop_bands,
        ),
        _ => Err(format!(
            "the plot's extension must be .svg or .png (got \"{}\")",
            path.display()
        )),
    }
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    report: &DisorderReport,
    stop_bands: &[(f64, f64)],
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let points = &report.points;
    let (Some(first), Some(last)) = (points.first(), points.last()) else {
        return Err("nothing to plot".into());
    };
    let (f_lo, f_hi) = (first.frequency_hz, last.frequency_hz);
    root.fill(&WHITE).map_err(plot_error)?;
    let root = root
        .titled(
            &format!(
                "{}: {} cells, sigma {} ({}), {} samples",
                report.mount, report.cells, report.sigma, report.distribution, report.samples
            ),
            ("sans-serif", 24),
        )
        .map_err(plot_error)?;
    let (upper, lower) = root.split_vertically(root.dim_in_pixel().1 * 55 / 100);
    let blue = RGBColor(31, 119, 180);
    let red = RGBColor(214, 39, 40);
    let green = RGBColor(44, 160, 44);
    let grey = RGBColor(200, 200, 200).mix(0.5);

    // Transmissibility, dB.
    let finite = |v: f64| v.is_finite().then_some(v);
    let values = || {
        points
            .iter()
            .flat_map(|p| [p.p5_db, p.p95_db, p.periodic_db, p.mean_magnitude_db])
            .filter_map(finite)
    };
    let y_max = values().fold(f64::NEG_INFINITY, f64::max).max(0.0) + 5.0;
    let y_min = values().fold(f64::INFINITY, f64::min).max(y_max - 300.0) - 5.0;
    let clip = |v: f64| v.clamp(y_min, y_max);
    let mut chart = ChartBuilder::on(&upper)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(f_lo..f_hi, y_min..y_max)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("frequency (Hz)")
        .y_desc("transmissibility (dB)")
        .draw()
        .map_err(plot_error)?;
    chart
        .draw_series(
            stop_bands
                .iter()
                .map(|b| Rectangle::new([(b.0, y_min), (b.1, y_max)], grey.filled())),
        )
        .map_err(plot_error)?;
    let band: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.frequency_hz, clip(p.p95_db)))
        .chain(points.iter().rev().map(|p| (p.frequency_hz, clip(p.p5_db))))
        .collect();
    chart
        .draw_series(std::iter::once(Polygon::new(band, blue.mix(0.25).filled())))
        .map_err(plot_error)?
        .label("samples, 5-95 %")
        .legend(move |(x, y)| {
            Rectangle::new([(x, y - 5), (x + 20, y + 5)], blue.mix(0.25).filled())
        });
    let line = |f: fn(&EnsemblePoint) -> f64| -> Vec<(f64, f64)> {
        points
            .iter()
            .map(|p| (p.frequency_hz, clip(f(p))))
            .collect()
    };
    chart
        .draw_series(LineSeries::new(line(|p| p.median_db), blue.stroke_width(2)))
        .map_err(plot_error)?
        .label("median")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(2)));
    chart
        .draw_series(DashedLineSeries::new(
            line(|p| p.mean_db),
            6,
            4,
            green.stroke_width(2),
        ))
        .map_err(plot_error)?
        .label("mean of dB")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], green.stroke_width(2)));
    chart
        .draw_series(DashedLineSeries::new(
            line(|p| p.mean_magnitude_db),
            2,
            3,
            red.stroke_width(2),
        ))
        .map_err(plot_error)?
        .label("mean of |TR|")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(
            line(|p| p.periodic_db),
            BLACK.stroke_width(2),
        ))
        .map_err(plot_error)?
        .label("periodic")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerLeft)
        .draw()
        .map_err(plot_error)?;

    // Localisation factor and attenuation, Np per cell, logarithmic.
    let positive = || {
        points
            .iter()
            .flat_map(|p| [p.localisation_np, p.periodic_alpha_np])
            .filter(|v| v.is_finite() && *v > 0.0)
    };
    let hi = positive().fold(1e-12, f64::max) * 2.0;
    let lo = positive()
        .fold(f64::INFINITY, f64::min)
        .max(hi * 1e-6)
        .min(hi / 10.0)
        * 0.5;
    let floor = |v: f64| if v.is_finite() { v.clamp(lo, hi) } else { lo };
    let mut chart = ChartBuilder::on(&lower)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(f_lo..f_hi, (lo..hi).log_scale())
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc("frequency (Hz)")
        .y_desc("Np per cell")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(plot_error)?;
    chart
        .draw_series(
            stop_bands
                .iter()
                .map(|b| Rectangle::new([(b.0, lo), (b.1, hi)], grey.filled())),
        )
        .map_err(plot_error)?;
    chart
        .draw_series(LineSeries::new(
            points
                .iter()
                .map(|p| (p.frequency_hz, floor(p.periodic_alpha_np))),
            BLACK.stroke_width(2),
        ))
        .map_err(plot_error)?
        .label("periodic alpha")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(
            points
                .iter()
                .map(|p| (p.frequency_hz, floor(p.localisation_np))),
            red.stroke_width(2),
        ))
        .map_err(plot_error)?
        .label("localisation factor gamma")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(plot_error)?;
    root.present().map_err(plot_error)
}
