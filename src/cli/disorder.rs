//! `mountsim disorder`: an ensemble of randomly perturbed mounts ([`crate::disorder`]): per
//! frequency the percentiles and means of the samples' transmissibility and the localisation
//! factor, beside the periodic mount's transmissibility and attenuation
//! ([`crate::study::DisorderReport`]).

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::args::{DampingArg, OutputArgs};
use super::output::{print_json, print_text, OutputFile};
use super::progress;
use crate::disorder::{Disorder, DisorderError, Distribution, EnsembleParameters, FrequencyGrid};
use crate::error::{Error, Result};
use crate::scene::read_mount;
use crate::study::{stop_bands_hz, DisorderReport};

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
    let bar = progress::bar(
        progress::shown(args.quiet || args.output.json),
        grid.points() as u64,
        "{bar:40} {pos}/{len} frequencies, ETA {eta}",
    );
    let progress = |n: usize| bar.inc(n as u64);
    let report = DisorderReport::compute(
        &args.mount,
        &mount,
        &disorder,
        &grid,
        &parameters,
        Some(&progress),
    );
    bar.finish_and_clear();
    let report = report.map_err(argument_of)?;
    if let Some(file) = plot_file {
        let bands = stop_bands_hz(&mount, args.f_min_hz, args.f_max_hz);
        crate::plot::disorder(file.partial_path(), &report.title(), &report.points, &bands)
            .map_err(|reason| file.error(reason))?;
        let path = file.commit()?;
        // Under --json nothing but errors goes to standard error.
        if !args.output.json {
            eprintln!("wrote {}", path.display());
        }
    }
    if args.output.json {
        print_json(&report)
    } else if args.output.csv {
        print_text(report.csv())
    } else {
        print_text(report.table())
    }
}
