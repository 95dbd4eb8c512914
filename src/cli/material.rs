//! `mountsim material`: the material law of every material a mount file uses
//! ([`crate::study::MaterialsReport`]), as a table, JSON or CSV, with an optional plot of
//! `E'(f)` and `eta(f)` against the fit's target.

use std::path::PathBuf;

use clap::Args;

use super::args::OutputArgs;
use super::output::{print_json, print_text, OutputFile};
use crate::error::{Error, Result};
use crate::plot;
use crate::study::MaterialsReport;

/// Arguments of `mountsim material`.
#[derive(Debug, Args)]
pub struct MaterialArgs {
    /// The mount file (JSON, see scenes/mounts/).
    pub mount: PathBuf,
    /// Frequencies per decade of the printed curve.
    #[arg(long, default_value_t = 10, value_name = "N")]
    per_decade: usize,
    #[command(flatten)]
    output: OutputArgs,
}

/// Runs `mountsim material`.
pub fn run(args: &MaterialArgs) -> Result<()> {
    if args.per_decade == 0 || args.per_decade > 1000 {
        return Err(Error::argument(
            "--per-decade",
            format!("must be between 1 and 1000 (got {})", args.per_decade),
        ));
    }
    let plot_file = match &args.output.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.output.force, "--plot")?),
        None => None,
    };
    let report = MaterialsReport::read(&args.mount, args.per_decade)?;
    if let Some(file) = plot_file {
        file.draw(|path| {
            plot::curves(
                path,
                &report.file,
                "log10 frequency (Hz)",
                "loss factor (%), storage modulus (MPa)",
                &report.series(),
            )
        })?;
    }
    if args.output.json {
        print_json(&report)
    } else if args.output.csv {
        print_text(report.csv())
    } else {
        print_text(report.table())
    }
}
