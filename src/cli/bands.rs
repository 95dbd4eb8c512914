//! `mountsim bands`: the propagation constant and the stop bands of a mount's cell
//! ([`crate::study::BandsReport`]), for the continuum and, with `--lumped`, for the lumped
//! chain beside it.

use std::path::PathBuf;

use clap::Args;

use super::args::{check_lumped, DampingArg, FrequencyArgs, OutputArgs};
use super::output::{print_json, print_text, OutputFile};
use crate::error::Result;
use crate::plot;
use crate::scene::read_mount;
use crate::study::BandsReport;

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
        print_json(&report)
    } else if args.output.csv {
        print_text(report.csv())
    } else {
        print_text(report.table())
    }
}
