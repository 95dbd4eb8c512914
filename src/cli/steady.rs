//! `mountsim steady`: the scene's steady state per rotor order at one speed or over a range
//! ([`crate::study::SteadySweep`]), as a table, JSON or CSV, with an optional plot and UFF.

use std::path::PathBuf;

use clap::Args;

use super::output::{check_distinct, print_json, print_text, OutputFile};
use crate::error::{Error, Result};
use crate::plot;
use crate::study::{RpmRange, SteadySweep};

/// Arguments of `mountsim steady`.
#[derive(Debug, Args)]
pub struct SteadyArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// One speed, rpm.
    #[arg(long, value_name = "RPM", conflicts_with = "rpm_range")]
    pub rpm: Option<f64>,
    /// A sweep FROM:TO:STEP, rpm.
    #[arg(long, value_name = "FROM:TO:STEP")]
    pub rpm_range: Option<String>,
    /// Print one JSON object.
    #[arg(long, conflicts_with = "csv")]
    pub json: bool,
    /// Print CSV: one row per speed (overall, engine, per order and per mount).
    #[arg(long)]
    pub csv: bool,
    /// Also write each mount's transmitted acceleration per order against rpm as UFF
    /// dataset 58 (ASCII order functions, complex); needs --rpm-range.
    #[arg(long, value_name = "FILE")]
    pub uff: Option<PathBuf>,
    /// Plot the transmitted RMS against rpm (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

/// `--rpm-range FROM:TO:STEP` parsed, its errors naming the flag.
fn parse_rpm_range(s: &str) -> Result<RpmRange> {
    s.parse()
        .map_err(|e: crate::study::RpmRangeError| Error::argument("--rpm-range", e.to_string()))
}

/// The speeds of `--rpm` or `--rpm-range`, checked.
fn speeds_rpm(args: &SteadyArgs) -> Result<Vec<f64>> {
    match (&args.rpm, &args.rpm_range) {
        (Some(r), None) if r.is_finite() && *r >= 0.0 => Ok(vec![*r]),
        (Some(r), None) => Err(Error::argument(
            "--rpm",
            format!("must be finite and not negative (got {r})"),
        )),
        (None, Some(s)) => Ok(parse_rpm_range(s)?.speeds_rpm()),
        _ => Err(Error::argument(
            "--rpm",
            "give --rpm RPM or --rpm-range FROM:TO:STEP",
        )),
    }
}

/// Runs `mountsim steady`.
pub fn run(args: &SteadyArgs) -> Result<()> {
    let rpms = speeds_rpm(args)?;
    let plot_file = match &args.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.force, "--plot")?),
        None => None,
    };
    let uff_file = match &args.uff {
        Some(_) if rpms.len() < 2 => {
            return Err(Error::argument(
                "--uff",
                "an order function needs at least two speeds (give --rpm-range FROM:TO:STEP)",
            ))
        }
        Some(p) => {
            if let Some(plot) = &args.plot {
                check_distinct(&[("--uff", p), ("--plot", plot)])?;
            }
            Some(OutputFile::prepare(p, args.force)?)
        }
        None => None,
    };

    let crate::CheckedScene { model, linear, .. } = crate::load(&args.scene)?;
    let sweep = SteadySweep::run(&model, &linear, &rpms);
    for c in &sweep.closed_snubbers {
        eprintln!("warning: {}: {}", args.scene.display(), c.describe());
    }

    if let Some(file) = plot_file {
        file.draw(|path| {
            plot::curves(
                path,
                "transmitted acceleration level",
                "crank speed (rpm)",
                "level (dB re 1e-6 m/s^2)",
                &sweep.level_series(&model),
            )
        })?;
    }
    if let Some(file) = uff_file {
        let datasets = sweep.order_functions(&args.scene, &model);
        let text = crate::export::uff::uff58_text(&datasets).map_err(|e| file.error(e))?;
        file.write_text(&text)?;
    }
    if args.json {
        print_json(&sweep.to_json())
    } else if args.csv {
        print_text(sweep.csv(&model))
    } else {
        print_text(sweep.table(&model))
    }
}
