//! `mountsim run`: the scene in the time domain ([`crate::study::Run`]), with a summary of
//! what reaches the receiver; the recordings asked for are kept when written whole.

use std::path::PathBuf;

use clap::Args;

use super::args::RerunTarget;
use super::output::{print_json, print_text, RunPaths};
use super::{progress, signals};
use crate::error::{Error, Result};
use crate::metrics::RunSummary;
use crate::study::run::{Recordings, Run, RunCost, Watch};
#[cfg(doc)]
use crate::study::run::{MAX_COMPUTE_S, MAX_OUTPUT_BYTES};
use crate::CheckedScene;

/// Arguments of `mountsim run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// Simulate this long instead of the scene's duration, s (the metric window then starts
    /// at half of it unless the scene's window start is earlier).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Use the shortened duration and window the scene declares for tests.
    #[arg(long, conflicts_with = "duration")]
    pub test_duration: bool,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write an MCAP recording to this file.
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
    /// Write each mount's transmitted acceleration and bottom force over the whole run as
    /// UFF dataset 58 (ASCII time histories) to this file.
    #[arg(long, value_name = "FILE")]
    pub uff: Option<PathBuf>,
    /// Rerun output: spawn (a viewer), connect[=ADDR] (a running viewer) or save=FILE.rrd.
    #[arg(long, value_name = "MODE")]
    pub rerun: Option<String>,
    /// Write the time series as CSV to this file: one row per recorded sample (time, crank
    /// angle, rpm, each mount's transmitted acceleration and bottom force, the engine's and
    /// the receiver's accelerations).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the same time series as a Parquet file.
    #[arg(long, value_name = "FILE")]
    pub parquet: Option<PathBuf>,
    /// Write one mount's transmitted acceleration as a mono WAV file, normalised to full
    /// scale, the scale in its INFO comment.
    #[arg(long, value_name = "FILE")]
    pub wav: Option<PathBuf>,
    /// The mount whose transmitted acceleration --wav writes (default: the scene's first).
    #[arg(long, value_name = "MOUNT", requires = "wav")]
    pub wav_mount: Option<String>,
    /// Display gain of the motion in the 3D views (micrometres are invisible at 1). Default:
    /// the engine's peak motion about 5 % of its size, from the steady solve.
    #[arg(long, value_name = "GAIN")]
    pub display_gain: Option<f64>,
    /// Also record every chain node's displacement (large).
    #[arg(long)]
    pub nodes: bool,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Run even when the estimated output size or computing time is beyond the limits
    /// ([`MAX_OUTPUT_BYTES`], [`MAX_COMPUTE_S`]).
    #[arg(long)]
    pub allow_large: bool,
}

/// The scene over `--duration` or `--test-duration`, checked.
fn scene_over_duration(args: &RunArgs) -> Result<CheckedScene> {
    let scene = crate::load(&args.scene)?;
    match args.duration {
        Some(d) if !(d.is_finite() && d > 0.0) => Err(Error::argument(
            "--duration",
            format!("must be positive and finite (got {d})"),
        )),
        Some(d) => {
            let from = scene.model.time.metrics_from_s.min(0.5 * d);
            Ok(scene.with_duration(d, from))
        }
        None => Ok(scene.with_test_window(args.test_duration)),
    }
}

/// Refuses an output format left out of the build before anything is read.
fn check_features(rerun: Option<&RerunTarget>, args: &RunArgs) -> Result<()> {
    if cfg!(not(feature = "rerun")) && rerun.is_some() {
        return Err(Error::argument(
            "--rerun",
            "Rerun output needs the `rerun` feature (build with default features)",
        ));
    }
    if cfg!(not(feature = "parquet")) && args.parquet.is_some() {
        return Err(Error::argument(
            "--parquet",
            "Parquet output needs the `parquet` feature (build with default features)",
        ));
    }
    Ok(())
}

/// Runs `mountsim run`.
pub fn run(args: &RunArgs) -> Result<RunSummary> {
    // The free-text flag parsed before anything is read.
    let rerun_target = args.rerun.as_deref().map(RerunTarget::parse).transpose()?;
    check_features(rerun_target.as_ref(), args)?;
    let scene = scene_over_duration(args)?;
    for w in &scene.model.warnings {
        eprintln!("warning: {w}");
    }
    let paths = RunPaths {
        mcap: args.mcap.as_deref(),
        rrd: match &rerun_target {
            Some(RerunTarget::Save(p)) => Some(p.as_path()),
            _ => None,
        },
        csv: args.csv.as_deref(),
        parquet: args.parquet.as_deref(),
        wav: args.wav.as_deref(),
        uff: args.uff.as_deref(),
    };
    paths.check_distinct()?;
    let wav_mount = match (&args.wav, &args.wav_mount) {
        (None, _) => None,
        (Some(_), None) => Some(0),
        (Some(_), Some(name)) => Some(scene.model.mount_index(name).map_err(|e| {
            Error::argument("--wav-mount", format!("{}: {e}", args.scene.display()))
        })?),
    };
    let planned = paths.planned(wav_mount, args.nodes);
    if !args.allow_large {
        RunCost::estimate(&scene, &planned).check().map_err(|e| {
            Error::argument(
                "--allow-large",
                format!(
                    "{}: {e}; shorten --duration, or pass --allow-large if you mean it",
                    args.scene.display()
                ),
            )
        })?;
    }
    if let Some(g) = args.display_gain {
        if !(g.is_finite() && g > 0.0) {
            return Err(Error::argument(
                "--display-gain",
                format!("must be positive and finite (got {g})"),
            ));
        }
    }
    let files = paths.prepare(args.force)?;
    let recordings = Recordings {
        display_gain: args.display_gain,
        ..files.recordings(planned, rerun_target)
    };
    let run = Run::new(&scene, &args.scene, &recordings)?;
    let (bar, progress) = progress::simulated_time(
        progress::shown(args.quiet || args.json),
        scene.model.time.duration_s,
    );
    let report = {
        // The first SIGINT or SIGTERM stops the run at the next sample, and the recorders
        // finish as for any other end (signals module).
        let _cooperative = signals::Cooperative::begin();
        run.simulate(Watch {
            interrupt: Some(signals::interrupt_flag()),
            progress: Some(&progress),
        })
    };
    bar.finish_and_clear();
    let name = args.scene.display().to_string();
    let summary = files.keep(report?, args.json, |h| {
        let datasets = crate::export::run_time_histories(&name, &scene.model, h);
        crate::export::uff::uff58_text(&datasets)
    })?;
    if args.json {
        print_json(&summary)?;
    } else {
        print_text(summary.table(&name))?;
    }
    Ok(summary)
}
