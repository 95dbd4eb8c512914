//! `mountsim run`: the scene in the time domain ([`crate::study::Run`]), with a summary of
//! what reaches the receiver; the recordings asked for are kept when written whole.

use std::path::{Path, PathBuf};

use clap::Args;

use super::args::RerunTarget;
use super::output::{check_distinct, outln, print_json, OutputFile};
use super::{progress, signals};
use crate::error::{Error, Result};
use crate::metrics::RunSummary;
use crate::study::run::{
    FileTarget, Recordings, RerunSink, Run, RunCost, RunReport, Watch, MAX_COMPUTE_S,
    MAX_OUTPUT_BYTES,
};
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

/// Refuses, before any work, a run whose recordings or computing time would be absurd,
/// with the estimates and the flag that allows it.
fn check_run_size(scene: &CheckedScene, args: &RunArgs, cost: &RunCost) -> Result<()> {
    if args.allow_large {
        return Ok(());
    }
    let time = &scene.model.time;
    let gb = |b: f64| b / 1e9;
    let bytes = cost.bytes();
    if bytes > MAX_OUTPUT_BYTES {
        let each: Vec<String> = cost
            .parts
            .iter()
            .filter(|p| p.1 > 0.0)
            .map(|(what, b)| format!("{what} {:.1} GB", gb(*b)))
            .collect();
        return Err(Error::argument(
            "--allow-large",
            format!(
                "{}: {:.0} s at {} Hz would write about {:.1} GB ({}; {:.0} samples of {} values{}; the limit is {:.0} GB); shorten --duration, or pass --allow-large if you mean it",
                args.scene.display(),
                time.duration_s,
                time.record_rate_hz,
                gb(bytes),
                each.join(", "),
                cost.samples,
                cost.values,
                if args.nodes { ", node displacements included" } else { "" },
                gb(MAX_OUTPUT_BYTES)
            ),
        ));
    }
    if cost.compute_s > MAX_COMPUTE_S {
        return Err(Error::argument(
            "--allow-large",
            format!(
                "{}: {:.3e} steps of {} s would take about {:.1} h of computing (the limit is {:.0} h); shorten --duration, or pass --allow-large if you mean it",
                args.scene.display(),
                cost.steps,
                time.dt_s,
                cost.compute_s / 3600.0,
                MAX_COMPUTE_S / 3600.0
            ),
        ));
    }
    Ok(())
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

/// The index of the mount `--wav` writes: `--wav-mount`'s, or the first.
fn wav_mount(args: &RunArgs, scene: &CheckedScene) -> Result<Option<usize>> {
    let mounts = &scene.model.mounts;
    match (&args.wav, &args.wav_mount) {
        (None, _) => Ok(None),
        (Some(_), None) => Ok(Some(0)),
        (Some(_), Some(name)) => match mounts.iter().position(|m| &m.name == name) {
            Some(i) => Ok(Some(i)),
            None => Err(Error::argument(
                "--wav-mount",
                format!(
                    "{}: no mount named \"{name}\" (the scene's mounts: {})",
                    args.scene.display(),
                    mounts
                        .iter()
                        .map(|m| m.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
        },
    }
}

/// Refuses two outputs that name one file.
fn outputs_distinct(args: &RunArgs, rrd_path: Option<&Path>) -> Result<()> {
    let named: Vec<(&str, &Path)> = [
        ("--mcap", args.mcap.as_deref()),
        ("--rerun save=", rrd_path),
        ("--csv", args.csv.as_deref()),
        ("--parquet", args.parquet.as_deref()),
        ("--wav", args.wav.as_deref()),
        ("--uff", args.uff.as_deref()),
    ]
    .into_iter()
    .filter_map(|(flag, p)| p.map(|p| (flag, p)))
    .collect();
    check_distinct(&named)
}

/// Runs `mountsim run`.
pub fn run(args: &RunArgs) -> Result<RunSummary> {
    // The free-text flag parsed before anything is read.
    let rerun_target = args.rerun.as_deref().map(RerunTarget::parse).transpose()?;
    if cfg!(not(feature = "rerun")) && rerun_target.is_some() {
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
    let scene = scene_over_duration(args)?;
    for w in &scene.model.warnings {
        eprintln!("warning: {w}");
    }
    let rrd_path = match &rerun_target {
        Some(RerunTarget::Save(p)) => Some(p.as_path()),
        _ => None,
    };
    outputs_distinct(args, rrd_path)?;
    let wav_mount = wav_mount(args, &scene)?;
    // The files are not prepared yet: only which recordings are asked for counts here.
    let planned = |p: &Option<PathBuf>| {
        p.as_ref().map(|p| FileTarget {
            write_path: p.clone(),
            name: p.clone(),
        })
    };
    let asked = Recordings {
        csv: planned(&args.csv),
        parquet: planned(&args.parquet),
        wav: planned(&args.wav).zip(wav_mount),
        node_displacements: args.nodes,
        ..Recordings::default()
    };
    let streams = [args.mcap.is_some(), rrd_path.is_some()]
        .iter()
        .filter(|s| **s)
        .count();
    check_run_size(&scene, args, &RunCost::estimate(&scene, &asked, streams))?;
    if let Some(g) = args.display_gain {
        if !(g.is_finite() && g > 0.0) {
            return Err(Error::argument(
                "--display-gain",
                format!("must be positive and finite (got {g})"),
            ));
        }
    }
    let files = Files::prepare(args, rrd_path)?;
    let target = |f: &Option<OutputFile>| {
        f.as_ref().map(|f| FileTarget {
            write_path: f.partial_path().to_path_buf(),
            name: f.target().to_path_buf(),
        })
    };
    let recordings = Recordings {
        mcap: target(&files.mcap),
        rerun: match rerun_target {
            Some(RerunTarget::Spawn) => Some(RerunSink::Spawn),
            Some(RerunTarget::Connect(addr)) => Some(RerunSink::Connect(addr)),
            Some(RerunTarget::Save(_)) => target(&files.rrd).map(RerunSink::Save),
            None => None,
        },
        csv: target(&files.csv),
        parquet: target(&files.parquet),
        wav: target(&files.wav).zip(wav_mount),
        time_histories: files.uff.is_some(),
        node_displacements: args.nodes,
        display_gain: args.display_gain,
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
    let report = report?;
    let summary = files.keep(args, &scene, report)?;
    if args.json {
        print_json(&summary)?;
    } else {
        print_summary(&args.scene.display().to_string(), &summary)?;
    }
    Ok(summary)
}

/// The output files of a run, prepared before any work.
struct Files {
    rrd: Option<OutputFile>,
    mcap: Option<OutputFile>,
    csv: Option<OutputFile>,
    parquet: Option<OutputFile>,
    wav: Option<OutputFile>,
    uff: Option<OutputFile>,
}

impl Files {
    /// Prepares each output file (each checked before any work).
    fn prepare(args: &RunArgs, rrd_path: Option<&Path>) -> Result<Files> {
        let prepare = |p: Option<&Path>| -> Result<Option<OutputFile>> {
            p.map(|p| OutputFile::prepare(p, args.force)).transpose()
        };
        Ok(Files {
            mcap: prepare(args.mcap.as_deref())?,
            rrd: prepare(rrd_path)?,
            csv: prepare(args.csv.as_deref())?,
            parquet: prepare(args.parquet.as_deref())?,
            wav: prepare(args.wav.as_deref())?,
            uff: prepare(args.uff.as_deref())?,
        })
    }

    /// Keeps each recording of `report` that was written whole (moving it into place,
    /// `wrote PATH`), also when the run failed or was interrupted (it then says so inside);
    /// one that was not is removed, and an existing target stays as it was. The time
    /// histories are written only for a run that completed. The run's own error comes first;
    /// then the first write that failed.
    fn keep(self, args: &RunArgs, scene: &CheckedScene, report: RunReport) -> Result<RunSummary> {
        let ended = match &report.outcome {
            Ok(_) => String::new(),
            Err(Error::Interrupted { time_s }) => {
                format!(" (interrupted at t = {time_s:.6} s; the recording says so)")
            }
            Err(e) => format!(" (the run stopped: {e}; the recording says so)"),
        };
        for w in &report.rerun_warnings {
            eprintln!("warning: {w}");
        }
        if let Some(g) = &report.wav_gain {
            if !args.json {
                eprintln!(
                    "wav: {} frames at {} Hz, full scale {:.6e} m/s^2",
                    g.frames, g.rate_hz, g.full_scale_m_s2
                );
            }
        }
        let mut write_errors: Vec<Error> = Vec::new();
        let done = report.completed;
        for (file, complete) in [
            (self.rrd, done.rerun),
            (self.mcap, done.mcap),
            (self.csv, done.csv),
            (self.parquet, done.parquet),
            (self.wav, done.wav),
        ] {
            let Some(file) = file else { continue };
            if complete {
                match file.commit() {
                    Ok(path) => {
                        if !args.json {
                            eprintln!("wrote {}{ended}", path.display());
                        }
                    }
                    Err(e) => write_errors.push(e),
                }
            } else {
                let kept = if file.target().exists() {
                    "the existing file is unchanged"
                } else {
                    "no file was left"
                };
                eprintln!(
                    "{}: not written whole, so not kept; {kept}",
                    file.target().display()
                );
                if report.outcome.is_ok() {
                    write_errors.push(file.error("the recording could not be completed"));
                }
            }
        }
        if let (Some(file), Some(h)) = (self.uff, &report.time_histories) {
            if report.outcome.is_ok() {
                let datasets = crate::export::run_time_histories(
                    &args.scene.display().to_string(),
                    &scene.model,
                    h,
                );
                let written = crate::export::uff::uff58_text(&datasets)
                    .map_err(|e| file.error(e))
                    .and_then(|text| file.write_all(text.as_bytes()))
                    .and_then(|()| file.commit());
                match written {
                    Ok(path) => {
                        if !args.json {
                            eprintln!("wrote {}", path.display());
                        }
                    }
                    Err(e) => write_errors.push(e),
                }
            } else {
                eprintln!(
                    "{}: the run did not complete, so no time histories were written",
                    file.target().display()
                );
            }
        }
        let summary = report.outcome?;
        match write_errors.into_iter().next() {
            Some(e) => Err(e),
            None => Ok(summary),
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
    for n in &s.snubbers {
        for (side, c) in [("compression", &n.compression), ("rebound", &n.rebound)] {
            outln!(
                "snubber {:<16} {side:<11} {} contacts, peak force {:.4e} N, closed {:.4e} s",
                n.mount,
                c.contacts,
                c.peak_force_n,
                c.closed_s
            );
        }
    }
    if let Some(t) = &s.transient {
        print_transient(t)?;
    }
    Ok(())
}

/// The transient metrics' tables (docs/physics.md, section 13).
fn print_transient(t: &crate::metrics::TransientSummary) -> Result<()> {
    outln!(
        "transient: event window {:.3} s to {:.3} s ({} samples); running RMS fast {} s (exponential), MTVV {} s (linear)",
        t.window_s[0],
        t.window_s[1],
        t.samples,
        t.fast_time_constant_s,
        t.mtvv_integration_s
    );
    outln!(
        "{:<16} {:>13} {:>13} {:>13} {:>13} {:>13} {:>13}",
        "mount",
        "peak m/s^2",
        "RMS m/s^2",
        "fast max",
        "MTVV m/s^2",
        "defl. start m",
        "defl. change m"
    );
    for m in &t.mounts {
        outln!(
            "{:<16} {:>13.5e} {:>13.5e} {:>13.5e} {:>13.5e} {:>13.5e} {:>13.5e}",
            m.name,
            m.transmitted_peak_m_s2,
            m.transmitted_rms_m_s2,
            m.max_fast_rms_m_s2,
            m.mtvv_m_s2,
            m.deflection_start_m,
            m.deflection_peak_change_m
        );
    }
    let a = &t.all_mounts;
    outln!(
        "{:<16} {:>13.5e} {:>13.5e} {:>13.5e} {:>13.5e}",
        "all mounts",
        a.transmitted_peak_m_s2,
        a.transmitted_rms_m_s2,
        a.max_fast_rms_m_s2,
        a.mtvv_m_s2
    );
    let r = &t.engine_roll;
    outln!(
        "engine roll: start {:.4e} rad, range {:.4e} to {:.4e} rad, peak change {:.4e} rad ({:.3} deg)",
        r.start_rad,
        r.min_rad,
        r.max_rad,
        r.peak_change_rad,
        r.peak_change_rad.to_degrees()
    );
    Ok(())
}
