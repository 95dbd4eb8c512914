//! `mountsim compare`: scenes run in parallel and scored against a reference by insertion
//! loss ([`Comparison`]); the tables and the figure are the report's own
//! ([`ComparisonReport`](crate::study::ComparisonReport)).

use std::path::PathBuf;

use clap::Args;

use super::output::{print_json, print_text, OutputFile};
use crate::error::{Error, Result};
use crate::study::Comparison;

/// Arguments of `mountsim compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// A comparison file, or several scene files (then give --reference).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// The reference scene when scene files are given.
    #[arg(long, value_name = "SCENE")]
    pub reference: Option<PathBuf>,
    /// Use each scene's shortened test duration.
    #[arg(long)]
    pub test_duration: bool,
    /// Width of the rpm bands of run-ups, rpm.
    #[arg(long, value_name = "RPM")]
    pub rpm_band_width: Option<f64>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Plot: transmitted RMS against rpm (run-ups) or octave bands (steady), all overlaid;
    /// for transients (scenes with an event window), their time histories.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

/// Runs `mountsim compare`.
pub fn run_compare(args: &CompareArgs) -> Result<()> {
    let mut comparison = if args.files.len() == 1 && args.reference.is_none() {
        Comparison::from_file(&args.files[0])?
    } else {
        let reference = args.reference.as_ref().ok_or_else(|| {
            Error::argument(
                "--reference",
                "give the reference scene when comparing scene files",
            )
        })?;
        Comparison::from_paths(reference, &args.files)
    };
    if let Some(width) = args.rpm_band_width {
        if !(width.is_finite() && width > 0.0) {
            return Err(Error::argument(
                "--rpm-band-width",
                format!("must be positive and finite (got {width})"),
            ));
        }
        comparison.band_width_rpm = width;
    }
    let scenes = comparison.load(args.test_duration)?;
    let plot_file = match &args.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.force, "--plot")?),
        None => None,
    };
    let report = comparison.run(scenes)?;
    if let Some(file) = plot_file {
        report
            .figure()
            .draw(file.partial_path())
            .map_err(|reason| file.error(reason))?;
        let path = file.commit()?;
        eprintln!("wrote {}", path.display());
    }
    if args.json {
        // Through a JSON value, whose keys are sorted, as the command has always printed.
        let value =
            serde_json::to_value(&report).map_err(|e| Error::Stdout(std::io::Error::other(e)))?;
        return print_json(&value);
    }
    print_text(&report)
}
