//! `mountsim check`: a scene's run against its stored baseline ([`study::check`]), or, with
//! `--update`, a new baseline from this run ([`Baseline::record`]).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::output::{print_json, print_text, OutputFile};
use crate::error::{Error, Result};
use crate::study::{self, Baseline};

/// Arguments of `mountsim check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// The baseline file.
    #[arg(long, value_name = "FILE")]
    pub baseline: PathBuf,
    /// Relative tolerance (default: the baseline's).
    #[arg(long, value_name = "R")]
    pub rtol: Option<f64>,
    /// Rewrite the baseline from this run (with the version and the date).
    #[arg(long)]
    pub update: bool,
    /// With --update: use the scene's shortened test duration.
    #[arg(long)]
    pub test_duration: bool,
    /// Print the rows as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `mountsim check`; exit code 1 on a regression.
pub fn run_check(args: &CheckArgs) -> Result<ExitCode> {
    if let Some(r) = args.rtol {
        if !(r.is_finite() && r >= 0.0) {
            return Err(Error::argument(
                "--rtol",
                format!("must be finite and not negative (got {r})"),
            ));
        }
    }
    if args.update {
        let file = OutputFile::prepare(&args.baseline, true)?;
        let produced_by = format!(
            "mountsim check {} --baseline {} --update{} (the time-domain run's own metrics)",
            args.scene.display(),
            args.baseline.display(),
            if args.test_duration {
                " --test-duration"
            } else {
                ""
            }
        );
        let baseline = Baseline::record(&args.scene, args.test_duration, args.rtol, produced_by)?;
        file.write_json(&baseline)?;
        let path = file.commit()?;
        eprintln!(
            "wrote {} ({} metrics)",
            path.display(),
            baseline.metrics.len()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let report = study::check(&args.scene, &args.baseline, args.rtol)?;
    if args.json {
        // Through a JSON value, whose keys are sorted, as the command has always printed.
        let value =
            serde_json::to_value(&report).map_err(|e| Error::Stdout(std::io::Error::other(e)))?;
        print_json(&value)?;
    } else {
        print_text(&report)?;
    }
    Ok(if report.passed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
