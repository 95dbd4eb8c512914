//! `mountsim run`: the scene in the time domain, with a summary of what reaches the
//! receiver.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use super::output::{check_distinct, outln, print_json, OutputFile};
use super::signals;
use crate::error::{Error, Result};
use crate::metrics::{MetricsRecorder, RunSummary, SharedMetrics};
#[cfg(feature = "parquet")]
use crate::record::columnar::ParquetRecorder;
use crate::record::columnar::{self, CsvRecorder};
use crate::record::mcap::{McapOptions, McapRecorder};
use crate::record::wav::WavRecorder;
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

/// The largest estimated recording a run writes without `--allow-large`, bytes.
pub const MAX_OUTPUT_BYTES: f64 = 20e9;

/// The longest estimated computing time a run takes without `--allow-large`, s.
pub const MAX_COMPUTE_S: f64 = 12.0 * 3600.0;

/// Compressed MCAP bytes per recorded value (JSON numbers of 17 digits compress poorly):
/// measured on the standard periodic scene, 782 B per sample of 65 values.
const MCAP_BYTES_PER_VALUE: f64 = 12.0;

/// Computing time per body step and per chain-node update, s: together the 3.1 us per step
/// of the standard periodic scene that criterion measured on the development machine
/// (2 cores; `benches/simulation.rs`), of which 0.8 us are its chains' node updates. A
/// rough guide for refusing absurd runs, not a prediction.
const STEP_COST_S: f64 = 2.3e-6;
const NODE_UPDATE_COST_S: f64 = 5e-9;

/// Refuses, before any work, a run whose recordings or computing time would be absurd,
/// with the estimates and the flag that allows it.
fn check_run_size(
    model: &crate::model::Model,
    args: &RunArgs,
    outputs: &[Option<&Path>],
) -> Result<()> {
    if args.allow_large {
        return Ok(());
    }
    let steps = model.time.duration_s / model.time.dt_s;
    let samples = model.time.duration_s * model.time.record_rate_hz;
    let nodes: usize = model.mounts.iter().map(|m| m.interior_nodes() + 2).sum();
    let node_updates = steps * (model.time.chain_substeps * nodes) as f64;
    let compute_s = steps * STEP_COST_S + node_updates * NODE_UPDATE_COST_S;
    let body_values = if matches!(model.receiver, crate::model::Receiver::Body { .. }) {
        38
    } else {
        19
    };
    let values = body_values
        + 3 * model.mounts.len()
        + 3
        + 3 * model.rotors.len()
        + if args.nodes {
            nodes + model.mounts.len()
        } else {
            0
        };
    let files = outputs.iter().filter(|o| o.is_some()).count();
    // The tables and the sound have estimates of their own (record::columnar, record::wav).
    let columns = columnar::column_count(
        model.mounts.len(),
        matches!(model.receiver, crate::model::Receiver::Body { .. }),
    );
    let scene_bytes = std::fs::metadata(&args.scene).map_or(0, |m| m.len() as usize);
    let parts = [
        (
            "MCAP/Rerun",
            samples * values as f64 * MCAP_BYTES_PER_VALUE * files as f64,
        ),
        (
            "CSV",
            args.csv
                .as_ref()
                .map_or(0.0, |_| columnar::estimated_csv_bytes(samples, columns)),
        ),
        (
            "Parquet",
            args.parquet.as_ref().map_or(0.0, |_| {
                columnar::estimated_parquet_bytes(samples, columns, scene_bytes)
            }),
        ),
        (
            "WAV",
            args.wav.as_ref().map_or(0.0, |_| {
                crate::record::wav::estimated_wav_bytes(
                    model.time.duration_s,
                    model.time.record_rate_hz,
                )
            }),
        ),
    ];
    let bytes: f64 = parts.iter().map(|p| p.1).sum();
    let gb = |b: f64| b / 1e9;
    if bytes > MAX_OUTPUT_BYTES {
        let each: Vec<String> = parts
            .iter()
            .filter(|p| p.1 > 0.0)
            .map(|(what, b)| format!("{what} {:.1} GB", gb(*b)))
            .collect();
        return Err(Error::argument(
            "--allow-large",
            format!(
                "{}: {:.0} s at {} Hz would write about {:.1} GB ({}; {:.0} samples of {values} values{}; the limit is {:.0} GB); shorten --duration, or pass --allow-large if you mean it",
                args.scene.display(),
                model.time.duration_s,
                model.time.record_rate_hz,
                gb(bytes),
                each.join(", "),
                samples,
                if args.nodes { ", node displacements included" } else { "" },
                gb(MAX_OUTPUT_BYTES)
            ),
        ));
    }
    if compute_s > MAX_COMPUTE_S {
        return Err(Error::argument(
            "--allow-large",
            format!(
                "{}: {:.3e} steps of {} s would take about {:.1} h of computing (the limit is {:.0} h); shorten --duration, or pass --allow-large if you mean it",
                args.scene.display(),
                steps,
                model.time.dt_s,
                compute_s / 3600.0,
                MAX_COMPUTE_S / 3600.0
            ),
        ));
    }
    Ok(())
}

/// Runs `mountsim run`.
pub fn run(args: &RunArgs) -> Result<RunSummary> {
    let crate::CheckedScene {
        model,
        equilibrium,
        text,
        ..
    } = crate::load(&args.scene)?;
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
    let rerun_target = match &args.rerun {
        Some(mode) => Some(RerunTarget::parse(mode)?),
        None => None,
    };
    let rrd_path = match &rerun_target {
        Some(RerunTarget::Save(p)) => Some(p.as_path()),
        _ => None,
    };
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
    check_distinct(&named)?;
    let outputs = [args.mcap.as_deref(), rrd_path];
    let wav_mount = match (&args.wav, &args.wav_mount) {
        (None, _) => None,
        (Some(_), None) => Some(0),
        (Some(_), Some(name)) => Some(
            model
                .mounts
                .iter()
                .position(|m| &m.name == name)
                .ok_or_else(|| {
                    Error::argument(
                        "--wav-mount",
                        format!(
                            "{}: no mount named \"{name}\" (the scene's mounts: {})",
                            args.scene.display(),
                            model
                                .mounts
                                .iter()
                                .map(|m| m.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                })?,
        ),
    };
    check_run_size(&model, args, &outputs)?;
    if let Some(g) = args.display_gain {
        if !(g.is_finite() && g > 0.0) {
            return Err(Error::argument(
                "--display-gain",
                format!("must be positive and finite (got {g})"),
            ));
        }
    }
    // What the 3D views draw, and at what scales (record::geometry).
    let geometry = crate::record::geometry::SceneGeometry::of(&model);
    let display_gain =
        |g: &crate::record::geometry::SceneGeometry| args.display_gain.unwrap_or(g.display_gain);
    let mcap_file = match &args.mcap {
        Some(p) => Some(OutputFile::prepare(p, args.force)?),
        None => None,
    };
    let rrd_file = match &rerun_target {
        Some(RerunTarget::Save(p)) => Some(OutputFile::prepare(p, args.force)?),
        _ => None,
    };
    let prepare = |p: &Option<PathBuf>| -> Result<Option<OutputFile>> {
        p.as_deref()
            .map(|p| OutputFile::prepare(p, args.force))
            .transpose()
    };
    let csv_file = prepare(&args.csv)?;
    let parquet_file = prepare(&args.parquet)?;
    let wav_file = prepare(&args.wav)?;
    let uff_file = prepare(&args.uff)?;
    // The time histories for --uff: every recorded sample from t = 0.
    let mut histories = uff_file
        .as_ref()
        .map(|_| MetricsRecorder::new(0.0, Vec::new()));
    #[cfg(feature = "rerun")]
    let mut rerun = match &rerun_target {
        Some(target) => {
            let options = crate::record::rerun::RerunOptions {
                display_gain: display_gain(&geometry),
                geometry: Some(geometry.clone()),
            };
            Some(match (target, &rrd_file) {
                (RerunTarget::Save(_), Some(f)) => crate::record::rerun::RerunRecorder::save_named(
                    f.partial_path(),
                    f.target(),
                    options,
                )?,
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
    // Only the summary is kept: memory stays flat however long the run.
    let mut metrics = SharedMetrics::new(
        MetricsRecorder::summary_only(model.time.metrics_from_s, model.warnings.clone())
            .with_snubbers(&model),
    );
    let reader = metrics.clone();
    // A transient's metrics over its event window (cut to the run's duration).
    let mut transient = model.time.event_window_s.map(|(a, b)| {
        let d = model.time.duration_s;
        crate::metrics::TransientRecorder::new(&model, (a.min(d), b.min(d)), false)
    });
    let mut mcap = match &mcap_file {
        Some(f) => {
            // The Foxglove 3D channels draw what the Rerun view draws, at the same gain.
            let mut drawn = geometry.clone();
            drawn.display_gain = display_gain(&geometry);
            Some(
                McapRecorder::create_named(
                    f.partial_path(),
                    f.target(),
                    McapOptions {
                        node_displacements: args.nodes,
                    },
                )?
                .with_geometry(drawn),
            )
        }
        None => None,
    };
    let mut csv = csv_file
        .as_ref()
        .map(|f| CsvRecorder::create_named(f.partial_path(), f.target()))
        .transpose()?;
    #[cfg(feature = "parquet")]
    let mut parquet = parquet_file
        .as_ref()
        .map(|f| ParquetRecorder::create_named(f.partial_path(), f.target()))
        .transpose()?;
    #[cfg(not(feature = "parquet"))]
    if parquet_file.is_some() {
        return Err(Error::argument(
            "--parquet",
            "Parquet output needs the `parquet` feature (build with default features)",
        ));
    }
    let mut wav = match (&wav_file, wav_mount) {
        (Some(f), Some(i)) => Some(WavRecorder::create_named(
            f.partial_path(),
            f.target(),
            i,
            &model.mounts[i].name,
        )),
        _ => None,
    };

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
        interrupt: Some(signals::interrupt_flag()),
        progress: Some(&progress),
        node_displacements: args.nodes,
        scene_path: args.scene.display().to_string(),
        scene_text: text,
    };
    let mut summary_error = None;
    let result = {
        // The first SIGINT or SIGTERM stops the run at the next sample, and the recorders
        // finish as for any other end (signals module).
        let _cooperative = signals::Cooperative::begin();
        let mut recorders: Vec<&mut dyn Recorder> = vec![&mut metrics];
        if let Some(m) = mcap.as_mut() {
            recorders.push(m);
        }
        if let Some(c) = csv.as_mut() {
            recorders.push(c);
        }
        #[cfg(feature = "parquet")]
        if let Some(p) = parquet.as_mut() {
            recorders.push(p);
        }
        if let Some(w) = wav.as_mut() {
            recorders.push(w);
        }
        if let Some(h) = histories.as_mut() {
            recorders.push(h);
        }
        if let Some(t) = transient.as_mut() {
            recorders.push(t);
        }
        #[cfg(feature = "rerun")]
        if let Some(r) = rerun.as_mut() {
            recorders.push(r);
        }
        sim::run_from(&model, &equilibrium, &mut recorders, &options, &mut || {
            serde_json::to_value(reader.summary()).unwrap_or_else(|e| {
                // Kept for the report below; the recordings then carry no summary.
                summary_error = Some(e.to_string());
                serde_json::Value::Null
            })
        })
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(e) = summary_error {
        return Err(Error::Write {
            path: "<summary>".into(),
            reason: e,
        });
    }
    // A recording is kept when it was written whole, also when the run failed or was
    // interrupted (it then says so inside); one that was not is removed, and an existing
    // target stays as it was.
    let ended = match &result {
        Ok(_) => String::new(),
        Err(Error::Interrupted { time_s }) => {
            format!(" (interrupted at t = {time_s:.6} s; the recording says so)")
        }
        Err(e) => format!(" (the run stopped: {e}; the recording says so)"),
    };
    let mut write_errors: Vec<Error> = Vec::new();
    #[cfg(feature = "rerun")]
    if let Some(r) = &rerun {
        for w in r.warnings() {
            eprintln!("warning: {w}");
        }
    }
    #[cfg(feature = "rerun")]
    let rrd_complete = rerun.as_ref().is_some_and(|r| r.is_complete());
    #[cfg(not(feature = "rerun"))]
    let rrd_complete = false;
    let mcap_complete = mcap.as_ref().is_some_and(|m| m.is_complete());
    let csv_complete = csv.as_ref().is_some_and(|c| c.is_complete());
    #[cfg(feature = "parquet")]
    let parquet_complete = parquet.as_ref().is_some_and(|p| p.is_complete());
    #[cfg(not(feature = "parquet"))]
    let parquet_complete = false;
    let wav_complete = wav.as_ref().is_some_and(|w| w.is_complete());
    if let Some(g) = wav.as_ref().and_then(|w| w.gain()) {
        if !args.json {
            eprintln!(
                "wav: {} frames at {} Hz, full scale {:.6e} m/s^2",
                g.frames, g.rate_hz, g.full_scale_m_s2
            );
        }
    }
    drop(mcap);
    drop(csv);
    #[cfg(feature = "parquet")]
    drop(parquet);
    drop(wav);
    #[cfg(feature = "rerun")]
    drop(rerun);
    for (file, complete) in [
        (rrd_file, rrd_complete),
        (mcap_file, mcap_complete),
        (csv_file, csv_complete),
        (parquet_file, parquet_complete),
        (wav_file, wav_complete),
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
            if result.is_ok() {
                write_errors.push(file.error("the recording could not be completed"));
            }
        }
    }
    // The time histories are written only for a run that completed: an interrupted or
    // failed run leaves no UFF file (an existing one stays as it was).
    if let (Some(file), Some(h)) = (uff_file, &histories) {
        if result.is_ok() {
            let datasets =
                crate::export::run_time_histories(&args.scene.display().to_string(), &model, h);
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
    // The run's own error first: when a write failed, it is that write's error.
    result?;
    if let Some(e) = write_errors.into_iter().next() {
        return Err(e);
    }
    let mut summary = metrics.summary();
    summary.transient = transient.as_ref().map(|t| t.summary());
    if args.json {
        print_json(&summary)?;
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
