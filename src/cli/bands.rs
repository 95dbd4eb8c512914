//! `mountsim bands`: the propagation constant and the stop bands of a mount's cell, for the
//! continuum and, with `--lumped`, for the lumped chain beside it.

use std::path::PathBuf;

use clap::Args;
use serde::Serialize;

use super::args::{check_lumped, DampingArg, FrequencyArgs, OutputArgs};
use super::output::{outln, print_json, OutputFile};
use crate::error::Result;
use crate::mount::{LumpedChain, LumpingRule, Mount, MountLumping, SegmentLumping};
use crate::plot::{self, BandSeries};
use crate::scene::read_mount;
use crate::tmm::{band_structure_into, stop_bands, PeriodicCell, PropagationConstant, StopBand};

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

/// One frequency of a band structure, as printed.
#[derive(Debug, Clone, Serialize)]
pub struct BandPoint {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Attenuation per cell, nepers.
    pub alpha: f64,
    /// Phase per cell, rad.
    pub beta: f64,
}

/// One stop band, as printed.
#[derive(Debug, Clone, Serialize)]
pub struct BandReport {
    /// Lower edge, Hz (undamped cell).
    pub lower_hz: f64,
    /// Upper edge, Hz (undamped cell).
    pub upper_hz: f64,
    /// Largest damped attenuation per cell over the band, nepers.
    pub max_alpha: f64,
    /// The band was already open at --f-min: `lower_hz` is not an edge.
    pub lower_open: bool,
    /// The band was still open at --f-max: `upper_hz` is not an edge.
    pub upper_open: bool,
}

/// The lumped chain's part of the report.
#[derive(Debug, Serialize)]
pub struct LumpedReport {
    /// The f_max the chain was derived for, Hz.
    pub f_max_hz: f64,
    /// Element counts per cell segment (a number, or "rigid").
    pub element_counts: Vec<String>,
    /// Node count of one cell's chain.
    pub nodes_per_cell: usize,
    /// The chain cell's propagation constant.
    pub points: Vec<BandPoint>,
    /// The chain cell's stop bands.
    pub stop_bands: Vec<BandReport>,
}

/// The whole report of `mountsim bands`.
#[derive(Debug, Serialize)]
pub struct BandsReport {
    /// The mount's name.
    pub mount: String,
    /// The file it was read from.
    pub file: String,
    /// The damping model of alpha and beta.
    pub damping: String,
    /// Length of one cell, m.
    pub cell_length_m: f64,
    /// The continuum cell's propagation constant.
    pub points: Vec<BandPoint>,
    /// The continuum cell's stop bands.
    pub stop_bands: Vec<BandReport>,
    /// The lumped chain, with `--lumped`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lumped: Option<LumpedReport>,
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
    let damping = args.damping.0;
    let (f_lo, f_hi) = (args.frequencies.f_min_hz, args.frequencies.f_max_hz);

    let continuum = mount.continuum_cell(damping);
    let (points, bands) = analyse(&continuum, &grid, f_lo, f_hi);

    let lumped = match lumped_f_max {
        Some(f_max_hz) => {
            let lumping = MountLumping::automatic(&mount, &LumpingRule::for_f_max(f_max_hz));
            let chain = LumpedChain::of_cell(&mount, &lumping)
                .map_err(|e| crate::Error::field(&args.mount, e.field, e.reason))?;
            let (points, stop_bands) = analyse(&chain.as_cell(damping), &grid, f_lo, f_hi);
            Some(LumpedReport {
                f_max_hz,
                element_counts: lumping.cell.iter().map(SegmentLumping::to_string).collect(),
                nodes_per_cell: chain.node_masses_kg().len(),
                points,
                stop_bands,
            })
        }
        None => None,
    };

    let report = BandsReport {
        mount: mount.name().to_string(),
        file: args.mount.display().to_string(),
        damping: args.damping.describe_for(&mount),
        cell_length_m: mount.cell().iter().map(|s| s.length_m).sum(),
        points,
        stop_bands: bands,
        lumped,
    };

    if let Some(file) = plot_file {
        let mut series = vec![band_series(
            format!("{} (continuum)", report.mount),
            &report.points,
            &report.stop_bands,
        )];
        if let Some(l) = &report.lumped {
            series.push(band_series(
                format!("lumped, f_max {} Hz", l.f_max_hz),
                &l.points,
                &l.stop_bands,
            ));
        }
        plot::bands(file.partial_path(), &report.mount, &series)
            .map_err(|reason| file.error(reason))?;
        let path = file.commit()?;
        eprintln!("wrote {}", path.display());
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

fn analyse(
    cell: &impl PeriodicCell,
    grid: &[f64],
    f_lo: f64,
    f_hi: f64,
) -> (Vec<BandPoint>, Vec<BandReport>) {
    let mut mu: Vec<PropagationConstant> = Vec::with_capacity(grid.len());
    band_structure_into(cell, grid, &mut mu);
    let points = grid
        .iter()
        .zip(&mu)
        .map(|(&frequency_hz, m)| BandPoint {
            frequency_hz,
            alpha: m.alpha_np,
            beta: m.beta_rad,
        })
        .collect();
    let bands = stop_bands(cell, f_lo, f_hi)
        .iter()
        .map(band_report)
        .collect();
    (points, bands)
}

fn band_series(label: String, points: &[BandPoint], bands: &[BandReport]) -> BandSeries {
    BandSeries {
        label,
        points: points
            .iter()
            .map(|p| (p.frequency_hz, p.alpha, p.beta))
            .collect(),
        stop_bands: bands.iter().map(|b| (b.lower_hz, b.upper_hz)).collect(),
    }
}

fn band_report(b: &StopBand) -> BandReport {
    BandReport {
        lower_hz: b.lower_hz,
        upper_hz: b.upper_hz,
        max_alpha: b.max_alpha_np,
        lower_open: b.lower_open,
        upper_open: b.upper_open,
    }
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

fn print_bands(title: &str, bands: &[BandReport]) -> Result<()> {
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
