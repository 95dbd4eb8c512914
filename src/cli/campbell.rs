//! `mountsim campbell`: the Campbell diagram of a run, with the map's level along each
//! engine order beside the steady solve's order level at the same speed
//! ([`crate::study::CampbellReport`]).

use std::path::PathBuf;

use clap::Args;

use super::args::OutputArgs;
use super::output::{print_json, print_text, OutputFile};
use crate::error::{Error, Result};
use crate::metrics::campbell::CampbellSettings;
use crate::plot::{self, CampbellFigure};
use crate::study::CampbellReport;

/// Arguments of `mountsim campbell`.
#[derive(Debug, Args)]
pub struct CampbellArgs {
    /// The scene file (a run-up).
    pub scene: PathBuf,
    /// Samples per short-time frame (Hann); at 10 kHz, 1024 is 0.1 s and 15 Hz resolution.
    #[arg(long, value_name = "N", default_value_t = 1024)]
    pub frame: usize,
    /// Overlap of successive frames, a fraction in [0, 1).
    #[arg(long, value_name = "F", default_value_t = 0.75)]
    pub overlap: f64,
    /// The highest frequency shown, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 700.0)]
    pub f_max: f64,
    /// The map plotted: a mount's name, or "all" (the RMS over the mounts).
    #[arg(long, value_name = "MOUNT", default_value = "all")]
    pub mount: String,
    /// Use the shortened duration the scene declares for tests.
    #[arg(long)]
    pub test_duration: bool,
    // --json: every map's grid and the order lines; --csv: the plotted map's grid (rpm,
    // time_s, frequency_hz, level_db); --plot: the diagram.
    #[command(flatten)]
    output: OutputArgs,
}

/// Runs `mountsim campbell`.
pub fn run(args: &CampbellArgs) -> Result<CampbellReport> {
    if args.frame < 16 {
        return Err(Error::argument(
            "--frame",
            format!("must be at least 16 samples (got {})", args.frame),
        ));
    }
    if !(0.0..1.0).contains(&args.overlap) {
        return Err(Error::argument(
            "--overlap",
            format!("must be in [0, 1) (got {})", args.overlap),
        ));
    }
    if !(args.f_max.is_finite() && args.f_max > 0.0) {
        return Err(Error::argument(
            "--f-max",
            format!("must be positive and finite (got {})", args.f_max),
        ));
    }
    let plot_file = match &args.output.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.output.force, "--plot")?),
        None => None,
    };
    let scene = crate::load(&args.scene)?.with_test_window(args.test_duration);
    let plotted = match args.mount.as_str() {
        "all" => scene.model.mounts.len(),
        name => scene.model.mount_index(name).map_err(|e| {
            Error::argument(
                "--mount",
                format!(
                    "{}: no mount named \"{}\" (the scene's mounts: {}, or all)",
                    args.scene.display(),
                    e.name,
                    e.mounts.join(", ")
                ),
            )
        })?,
    };
    let hop = ((1.0 - args.overlap) * args.frame as f64).round().max(1.0) as usize;
    let settings = CampbellSettings {
        frame_samples: args.frame,
        hop_samples: hop,
        padding: 8,
        f_max_hz: args.f_max,
    };
    let report = CampbellReport::compute(&args.scene, &scene, settings)?;
    let map = &report.map;
    if map.times_s.is_empty() {
        return Err(Error::argument(
            "--frame",
            format!(
                "{}: the run is shorter than one frame of {} samples",
                args.scene.display(),
                args.frame
            ),
        ));
    }
    if let Some(file) = plot_file {
        let title = format!(
            "{}: {} (Hann {:.3} s, {:.0} % overlap, {:.1} Hz resolution)",
            args.scene.display(),
            map.names[plotted],
            map.frame_s,
            100.0 * map.overlap,
            map.resolution_hz
        );
        plot::campbell(
            file.partial_path(),
            &CampbellFigure {
                title: &title,
                rpm: &map.rpm,
                frequencies_hz: &map.frequencies_hz,
                levels_db: &map.levels_db[plotted],
                orders: &report.orders,
                natural_hz: &report.natural_frequencies_hz,
            },
        )
        .map_err(|e| file.error(e))?;
        file.commit()?;
    }
    let scene_name = args.scene.display().to_string();
    if args.output.json {
        print_json(&report)?;
    } else if args.output.csv {
        print_text(report.csv(plotted))?;
    } else {
        print_text(report.table(&scene_name, args.f_max))?;
    }
    Ok(report)
}
