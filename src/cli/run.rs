//! `mountsim run`: the scene in the time domain, with a summary of what reaches the
//! receiver.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use super::output::{outln, OutputFile};
use crate::error::{Error, Result};
use crate::metrics::{MetricsRecorder, RunSummary, SharedMetrics};
use crate::record::mcap::{McapOptions, McapRecorder};
use crate::record::Recorder;
use crate::sim::{self, RunOptions};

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
    /// Rerun output: spawn (a viewer), connect[=ADDR] (a running viewer) or save=FILE.rrd.
    #[arg(long, value_name = "MODE")]
    pub rerun: Option<String>,
    /// Display gain of body motion in the Rerun 3D view (micrometres are invisible at 1).
    #[arg(long, value_name = "GAIN", default_value_t = 1.0)]
    pub display_gain: f64,
    /// Also record every chain node's displacement (large).
    #[arg(long)]
    pub nodes: bool,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs `mountsim run`.
pub fn run(args: &RunArgs) -> Result<RunSummary> {
    let (model, text) = crate::load_scene(&args.scene)?;
    let model = match (args.duration, args.test_duration) {
        (Some(d), _) => {
            if !(d.is_finite() && d > 0.0) {
                return Err(Error::argument(
                    "--duration",
                    format!("must be positive and finite (got {d})"),
                ));
            }
            let from = model.time.metrics_from_s.min(0.5 * d);
            model.with_duration(d, from)
        }
        (None, true) => match model.time.test_window_s {
            Some((d, from)) => model.with_duration(d, from),
            None => model,
        },
        (None, false) => model,
    };
    for w in &model.warnings {
        eprintln!("warning: {w}");
    }
    let mcap_file = match &args.mcap {
        Some(p) => Some(OutputFile::prepare(p, args.force)?),
        None => None,
    };
    let rerun_target = match &args.rerun {
        Some(mode) => Some(RerunTarget::parse(mode)?),
        None => None,
    };
    let rrd_file = match &rerun_target {
        Some(RerunTarget::Save(p)) => Some(OutputFile::prepare(p, args.force)?),
        _ => None,
    };
    #[cfg(feature = "rerun")]
    let mut rerun = match &rerun_target {
        Some(target) => {
            let options = crate::record::rerun::RerunOptions {
                display_gain: args.display_gain,
            };
            Some(match (target, &rrd_file) {
                (RerunTarget::Save(_), Some(f)) => {
                    crate::record::rerun::RerunRecorder::save(f.partial_path(), options)?
                }
                (RerunTarget::Connect(addr), _) => {
                    crate::record::rerun::RerunRecorder::connect(addr.as_deref(), options)?
                }
                _ => crate::record::rerun::RerunRecorder::spawn(options)?,
            })
        }
        None => None,
    };
    #[cfg(feature = "rerun")]
    if let (Some(r), Some(first)) = (&rerun, model.mounts.first()) {
        // The first mount's band diagram beside the run (alpha per cell against frequency).
        let cell = first.mount.continuum_cell(crate::tmm::Damping::Hysteretic);
        let frequencies: Vec<f64> = (0..=500).map(|i| 10.0 + 10.0 * i as f64).collect();
        let mut mu = Vec::new();
        crate::tmm::band_structure_into(&cell, &frequencies, &mut mu);
        let alpha: Vec<f64> = mu.iter().map(|m| m.alpha_np).collect();
        r.log_band_diagram(&frequencies, &alpha)?;
    }
    #[cfg(not(feature = "rerun"))]
    if rerun_target.is_some() {
        return Err(Error::argument(
            "--rerun",
            "Rerun output needs the `rerun` feature (build with default features)",
        ));
    }
    let mut metrics = SharedMetrics::new(MetricsRecorder::new(
        model.time.metrics_from_s,
        model.warnings.clone(),
    ));
    let reader = metrics.clone();
    let mut mcap = match &mcap_file {
        Some(f) => Some(McapRecorder::create(
            f.partial_path(),
            McapOptions {
                node_displacements: args.nodes,
            },
        )?),
        None => None,
    };

    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupted.clone();
        // A second handler cannot be installed in the same process; then Ctrl-C just kills.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    }
    let show = !args.quiet && !args.json && std::io::stderr().is_terminal();
    let bar = if show {
        let bar = ProgressBar::new((model.time.duration_s * 1000.0) as u64);
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {msg} simulated, {per_sec} ms/s, ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Some(bar)
    } else {
        None
    };
    let progress = |t: f64| {
        if let Some(b) = &bar {
            b.set_position((t * 1000.0) as u64);
            b.set_message(format!("{t:.3} s"));
        }
    };
    let options = RunOptions {
        interrupt: Some(&interrupted),
        progress: Some(&progress),
        node_displacements: args.nodes,
        scene_path: args.scene.display().to_string(),
        scene_text: text,
    };
    let result = {
        let mut recorders: Vec<&mut dyn Recorder> = vec![&mut metrics];
        if let Some(m) = mcap.as_mut() {
            recorders.push(m);
        }
        #[cfg(feature = "rerun")]
        if let Some(r) = rerun.as_mut() {
            recorders.push(r);
        }
        sim::run(&model, &mut recorders, &options, &mut || {
            serde_json::to_value(reader.summary()).unwrap_or(serde_json::Value::Null)
        })
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    // The recordings are kept, complete and readable, whatever happened to the run.
    drop(mcap);
    #[cfg(feature = "rerun")]
    drop(rerun);
    if let Some(f) = rrd_file {
        let path = f.commit()?;
        if !args.json {
            eprintln!("wrote {}", path.display());
        }
    }
    if let Some(f) = mcap_file {
        let path = f.commit()?;
        if !args.json {
            eprintln!("wrote {}", path.display());
        }
    }
    result?;
    let summary = metrics.summary();
    if args.json {
        let text = serde_json::to_string_pretty(&summary).map_err(|e| Error::Write {
            path: "<stdout>".into(),
            reason: e.to_string(),
        })?;
        outln!("{text}");
    } else {
        print_summary(&args.scene.display().to_string(), &summary)?;
    }
    Ok(summary)
}

/// Where `--rerun` sends the recording.
#[derive(Debug, Clone, PartialEq)]
pub enum RerunTarget {
    /// Spawn a viewer.
    Spawn,
    /// Connect to a running viewer (default address if None).
    Connect(Option<String>),
    /// Save to an .rrd file.
    Save(PathBuf),
}

impl RerunTarget {
    /// Parses `spawn`, `connect`, `connect=ADDR` or `save=FILE`.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "spawn" => Ok(RerunTarget::Spawn),
            "connect" => Ok(RerunTarget::Connect(None)),
            _ => {
                if let Some(addr) = s.strip_prefix("connect=") {
                    if addr.is_empty() {
                        return Err(Error::argument("--rerun", "connect= needs an address"));
                    }
                    Ok(RerunTarget::Connect(Some(addr.to_string())))
                } else if let Some(file) = s.strip_prefix("save=") {
                    if file.is_empty() {
                        return Err(Error::argument("--rerun", "save= needs a file name"));
                    }
                    Ok(RerunTarget::Save(PathBuf::from(file)))
                } else {
                    Err(Error::argument(
                        "--rerun",
                        format!("expected spawn, connect[=ADDR] or save=FILE.rrd (got \"{s}\")"),
                    ))
                }
            }
        }
    }
}

fn print_summary(scene: &str, s: &RunSummary) -> Result<()> {
    outln!(
        "{scene}: window {:.3} s to {:.3} s ({} samples)",
        s.window_s[0],
        s.window_s[1],
        s.samples
    );
    outln!(
        "{:<16} {:>16} {:>16} {:>16}",
        "mount",
        "RMS m/s^2",
        "peak m/s^2",
        "force RMS N"
    );
    for m in &s.mounts {
        outln!(
            "{:<16} {:>16.6e} {:>16.6e} {:>16.6e}",
            m.name,
            m.transmitted_rms_m_s2,
            m.transmitted_peak_m_s2,
            m.bottom_force_rms_n
        );
    }
    outln!("{:<16} {:>16.6e}", "all mounts", s.transmitted_rms_m_s2);
    outln!("{:<16} {:>16.6e}", "engine", s.engine_rms_m_s2);
    Ok(())
}
