//! `mountsim bands`: the propagation constant and the stop bands of a mount's cell
//! ([`crate::study::BandsReport`]), for the continuum and, with `--lumped`, for the lumped
//! chain beside it.

use std::path::PathBuf;

use clap::Args;

use super::args::{check_lumped, DampingArg, FrequencyArgs, OutputArgs};
use super::output::{outln, print_json, OutputFile};
use crate::error::Result;
use crate::mount::Mount;
use crate::plot;
use crate::scene::read_mount;
use crate::study::{BandsReport, StopBandReport};

/// Arguments of `mountsim bands`.
#[derive(Debug, Args)]
pub struct BandsArgs {
    /// The mount file (JSON, see scenes/mounts/).
    pub mount: PathBuf,
    #[command(flatten)]
    frequencies: FrequencyArgs,
    /// Add the lumped chain derived for this f_max, Hz.
    #[arg(long, value_name = "F_MAX_HZ")]
    lumped: Option<f64>,
    /// Damping model: none, hysteretic (the loss factor), or viscous:REF_HZ (the time
    /// domain's dashpots). Band edges are always those of the undamped cell.
    #[arg(long, default_value = "hysteretic", value_name = "MODEL")]
    damping: DampingArg,
    #[command(flatten)]
    output: OutputArgs,
}

/// Runs `mountsim bands`.
pub fn run(args: &BandsArgs) -> Result<()> {
    let grid = args.frequencies.grid()?;
    let lumped_f_max = check_lumped(args.lumped)?;
    let plot_file = match &args.output.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.output.force, "--plot")?),
        None => None,
    };
    let mount = read_mount(&args.mount)?;
    let range_hz = (args.frequencies.f_min_hz, args.frequencies.f_max_hz);
    let report = BandsReport::compute(
        &args.mount,
        &mount,
        args.damping.0,
        &grid,
        range_hz,
        lumped_f_max,
    )?;
    if let Some(file) = plot_file {
        file.draw(|path| plot::bands(path, &report.mount, &report.series()))?;
    }
    if args.output.json {
        print_json(&report)?;
    } else if args.output.csv {
        print_csv(&report)?;
    } else {
        print_table(&mount, &report)?;
    }
    Ok(())
}

/// A one-line description of a mount, for headers.
pub fn describe_mount(mount: &Mount) -> String {
    let cell: Vec<String> = mount
        .cell()
        .iter()
        .map(|s| {
            format!(
                "{} D {:.1} mm L {:.1} mm",
                s.material.name,
                s.diameter_m * 1e3,
                s.length_m * 1e3
            )
        })
        .collect();
    format!(
        "{}: {} cell(s) of [{}]{}; length {:.1} mm, mass {:.4} kg, static stiffness {:.4e} N/m",
        mount.name(),
        mount.cells(),
        cell.join(" | "),
        if mount.engine_end().is_empty() && mount.receiver_end().is_empty() {
            String::new()
        } else {
            format!(
                " with {} + {} end segment(s)",
                mount.engine_end().len(),
                mount.receiver_end().len()
            )
        },
        mount.length_m() * 1e3,
        mount.mass_kg(),
        mount.static_stiffness_n_m()
    )
}

fn print_bands(title: &str, bands: &[StopBandReport]) -> Result<()> {
    outln!("{title}");
    if bands.is_empty() {
        outln!("  none in the range");
    } else {
        outln!(
            "  {:>14} {:>14} {:>14}",
            "lower Hz",
            "upper Hz",
            "max alpha Np"
        );
        for b in bands {
            let lower = if b.lower_open {
                format!("<{:.6}", b.lower_hz)
            } else {
                format!("{:.6}", b.lower_hz)
            };
            let upper = if b.upper_open {
                format!(">{:.6}", b.upper_hz)
            } else {
                format!("{:.6}", b.upper_hz)
            };
            outln!("  {lower:>14} {upper:>14} {:>14.6}", b.max_alpha);
        }
    }
    Ok(())
}

fn print_table(mount: &Mount, report: &BandsReport) -> Result<()> {
    outln!("{}", describe_mount(mount));
    outln!("damping: {}", report.damping);
    print_bands(
        "stop bands of the continuum cell (undamped edges):",
        &report.stop_bands,
    )?;
    if let Some(l) = &report.lumped {
        print_bands(
            &format!(
                "stop bands of the lumped cell (f_max {} Hz, elements per segment [{}]):",
                l.f_max_hz,
                l.element_counts.join(", ")
            ),
            &l.stop_bands,
        )?;
    }
    match &report.lumped {
        Some(l) => {
            outln!(
                "{:>12} {:>12} {:>10} {:>12} {:>10}",
                "f Hz",
                "alpha Np",
                "beta rad",
                "lumped alpha",
                "lumped beta"
            );
            for (p, q) in report.points.iter().zip(&l.points) {
                outln!(
                    "{:>12.3} {:>12.6} {:>10.6} {:>12.6} {:>10.6}",
                    p.frequency_hz,
                    p.alpha,
                    p.beta,
                    q.alpha,
                    q.beta
                );
            }
        }
        None => {
            outln!("{:>12} {:>12} {:>10}", "f Hz", "alpha Np", "beta rad");
            for p in &report.points {
                outln!(
                    "{:>12.3} {:>12.6} {:>10.6}",
                    p.frequency_hz,
                    p.alpha,
                    p.beta
                );
            }
        }
    }
    Ok(())
}

fn print_csv(report: &BandsReport) -> Result<()> {
    match &report.lumped {
        Some(l) => {
            outln!("frequency_hz,alpha,beta,lumped_alpha,lumped_beta");
            for (p, q) in report.points.iter().zip(&l.points) {
                outln!(
                    "{},{},{},{},{}",
                    p.frequency_hz,
                    p.alpha,
                    p.beta,
                    q.alpha,
                    q.beta
                );
            }
        }
        None => {
            outln!("frequency_hz,alpha,beta");
            for p in &report.points {
                outln!("{},{},{}", p.frequency_hz, p.alpha, p.beta);
            }
        }
    }
    Ok(())
}
