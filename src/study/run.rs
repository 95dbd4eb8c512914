//! A scene run in the time domain with its recordings, the workflow behind `mountsim run`:
//! the metrics recorder and every recording asked for are built ([`Run::new`]), fed by one
//! run from the scene's rest state ([`crate::sim::run_from`], docs/physics.md, section 4),
//! and what each left behind is reported ([`Run::simulate`]).
//!
//! Where a file is written and whether it is kept is the caller's business: each recording
//! writes to a [`FileTarget`]'s `write_path` and names itself by its `name` (the file the
//! caller moves it to once the recording says it is complete). [`RunCost`] estimates, before
//! any work, what a run would write and how long it would compute.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use crate::error::{Error, Result};
use crate::metrics::{MetricsRecorder, RunSummary, SharedMetrics};
use crate::model::Receiver;
#[cfg(feature = "parquet")]
use crate::record::columnar::ParquetRecorder;
use crate::record::columnar::{self, CsvRecorder};
use crate::record::geometry::SceneGeometry;
use crate::record::mcap::{McapOptions, McapRecorder};
use crate::record::wav::{WavGain, WavRecorder};
use crate::record::Recorder;
use crate::sim::{self, RunOptions};
use crate::CheckedScene;

/// Compressed MCAP bytes per recorded value (JSON numbers of 17 digits compress poorly):
/// measured on the standard periodic scene, 782 B per sample of 65 values.
const MCAP_BYTES_PER_VALUE: f64 = 12.0;

/// Computing time per body step and per chain-node update, s: together the 3.1 us per step
/// of the standard periodic scene that criterion measured on the development machine
/// (2 cores; `benches/simulation.rs`), of which 0.8 us are its chains' node updates. A
/// rough guide for refusing absurd runs, not a prediction.
const STEP_COST_S: f64 = 2.3e-6;
const NODE_UPDATE_COST_S: f64 = 5e-9;

/// The largest estimated recording a run writes unless its caller allows more, bytes.
pub const MAX_OUTPUT_BYTES: f64 = 20e9;

/// The longest estimated computing time a run takes unless its caller allows more, s.
pub const MAX_COMPUTE_S: f64 = 12.0 * 3600.0;

/// Where a recording is written (`write_path`) and the file it becomes (`name`), which it
/// names in its errors and metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct FileTarget {
    /// The file written during the run.
    pub write_path: PathBuf,
    /// The file it is known by.
    pub name: PathBuf,
}

/// Where the Rerun recording goes.
#[derive(Debug, Clone, PartialEq)]
pub enum RerunSink {
    /// A viewer spawned for it.
    Spawn,
    /// A running viewer (its default address if `None`).
    Connect(Option<String>),
    /// An `.rrd` file.
    Save(FileTarget),
}

/// The recordings a run writes besides its summary, each off unless given.
#[derive(Debug, Clone, Default)]
pub struct Recordings {
    /// An MCAP recording.
    pub mcap: Option<FileTarget>,
    /// A Rerun recording.
    pub rerun: Option<RerunSink>,
    /// The time series as CSV.
    pub csv: Option<FileTarget>,
    /// The time series as Parquet.
    pub parquet: Option<FileTarget>,
    /// One mount's transmitted acceleration as WAV: the file and the mount's index.
    pub wav: Option<(FileTarget, usize)>,
    /// Keep every recorded sample from t = 0 ([`RunReport::time_histories`]).
    pub time_histories: bool,
    /// Also record every chain node's displacement (MCAP).
    pub node_displacements: bool,
    /// Display gain of the motion in the 3D views; `None`: the scene geometry's own
    /// ([`SceneGeometry::display_gain`]).
    pub display_gain: Option<f64>,
}

/// What a run would cost, estimated before any work from the model and the recordings asked
/// for.
#[derive(Debug, Clone, PartialEq)]
pub struct RunCost {
    /// The simulated duration, s.
    pub duration_s: f64,
    /// The body step, s.
    pub dt_s: f64,
    /// The recording rate, Hz.
    pub record_rate_hz: f64,
    /// Whether every chain node's displacement is recorded.
    pub node_displacements: bool,
    /// Body steps.
    pub steps: f64,
    /// Recorded samples.
    pub samples: f64,
    /// Values per recorded sample in the MCAP and Rerun recordings.
    pub values: usize,
    /// Estimated bytes per kind of recording: MCAP/Rerun, CSV, Parquet, WAV.
    pub parts: [(&'static str, f64); 4],
    /// Estimated computing time, s.
    pub compute_s: f64,
}

impl RunCost {
    /// The cost of running `scene` with `recordings` (only which ones are asked for counts;
    /// a Rerun stream to a viewer writes no file).
    pub fn estimate(scene: &CheckedScene, recordings: &Recordings) -> RunCost {
        let model = &scene.model;
        let streams = usize::from(recordings.mcap.is_some())
            + usize::from(matches!(recordings.rerun, Some(RerunSink::Save(_))));
        let steps = model.time.duration_s / model.time.dt_s;
        let samples = model.time.duration_s * model.time.record_rate_hz;
        let nodes: usize = model.mounts.iter().map(|m| m.interior_nodes() + 2).sum();
        let node_updates = steps * (model.time.chain_substeps * nodes) as f64;
        let compute_s = steps * STEP_COST_S + node_updates * NODE_UPDATE_COST_S;
        let receiver_is_body = matches!(model.receiver, Receiver::Body { .. });
        let body_values = if receiver_is_body { 38 } else { 19 };
        let values = body_values
            + 3 * model.mounts.len()
            + 3
            + 3 * model.rotors.len()
            + if recordings.node_displacements {
                nodes + model.mounts.len()
            } else {
                0
            };
        // The tables and the sound have estimates of their own (record::columnar, record::wav).
        let columns = columnar::column_count(model.mounts.len(), receiver_is_body);
        let if_asked = |asked: bool, bytes: &dyn Fn() -> f64| if asked { bytes() } else { 0.0 };
        let parts = [
            (
                "MCAP/Rerun",
                samples * values as f64 * MCAP_BYTES_PER_VALUE * streams as f64,
            ),
            (
                "CSV",
                if_asked(recordings.csv.is_some(), &|| {
                    columnar::estimated_csv_bytes(samples, columns)
                }),
            ),
            (
                "Parquet",
                if_asked(recordings.parquet.is_some(), &|| {
                    columnar::estimated_parquet_bytes(samples, columns, scene.text.len())
                }),
            ),
            (
                "WAV",
                if_asked(recordings.wav.is_some(), &|| {
                    crate::record::wav::estimated_wav_bytes(
                        model.time.duration_s,
                        model.time.record_rate_hz,
                    )
                }),
            ),
        ];
        RunCost {
            duration_s: model.time.duration_s,
            dt_s: model.time.dt_s,
            record_rate_hz: model.time.record_rate_hz,
            node_displacements: recordings.node_displacements,
            steps,
            samples,
            values,
            parts,
            compute_s,
        }
    }

    /// The estimated bytes of every recording together.
    pub fn bytes(&self) -> f64 {
        self.parts.iter().map(|p| p.1).sum()
    }

    /// Refuses a run whose recordings ([`MAX_OUTPUT_BYTES`]) or computing time
    /// ([`MAX_COMPUTE_S`]) would be absurd, with the estimates.
    pub fn check(&self) -> std::result::Result<(), RunTooLarge> {
        if self.bytes() > MAX_OUTPUT_BYTES {
            Err(RunTooLarge::Output(Box::new(self.clone())))
        } else if self.compute_s > MAX_COMPUTE_S {
            Err(RunTooLarge::Compute(Box::new(self.clone())))
        } else {
            Ok(())
        }
    }
}

/// A run refused before any work ([`RunCost::check`]), with its estimates.
#[derive(Debug, Clone, PartialEq)]
pub enum RunTooLarge {
    /// The recordings would write more than [`MAX_OUTPUT_BYTES`].
    Output(Box<RunCost>),
    /// The run would compute longer than [`MAX_COMPUTE_S`].
    Compute(Box<RunCost>),
}

impl std::fmt::Display for RunTooLarge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let gb = |b: f64| b / 1e9;
        match self {
            RunTooLarge::Output(c) => {
                let each: Vec<String> = c
                    .parts
                    .iter()
                    .filter(|p| p.1 > 0.0)
                    .map(|(what, b)| format!("{what} {:.1} GB", gb(*b)))
                    .collect();
                write!(
                    f,
                    "{:.0} s at {} Hz would write about {:.1} GB ({}; {:.0} samples of {} values{}; the limit is {:.0} GB)",
                    c.duration_s,
                    c.record_rate_hz,
                    gb(c.bytes()),
                    each.join(", "),
                    c.samples,
                    c.values,
                    if c.node_displacements { ", node displacements included" } else { "" },
                    gb(MAX_OUTPUT_BYTES)
                )
            }
            RunTooLarge::Compute(c) => write!(
                f,
                "{:.3e} steps of {} s would take about {:.1} h of computing (the limit is {:.0} h)",
                c.steps,
                c.dt_s,
                c.compute_s / 3600.0,
                MAX_COMPUTE_S / 3600.0
            ),
        }
    }
}

impl std::error::Error for RunTooLarge {}

/// Which recordings were written whole (each `false` if not asked for).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Completed {
    /// The MCAP recording.
    pub mcap: bool,
    /// The Rerun `.rrd` file (or stream).
    pub rerun: bool,
    /// The CSV table.
    pub csv: bool,
    /// The Parquet table.
    pub parquet: bool,
    /// The WAV file.
    pub wav: bool,
}

/// What a run left behind.
#[derive(Debug)]
pub struct RunReport {
    /// The run's summary (the transient metrics included when the scene has an event
    /// window), or why it stopped: interrupted ([`Error::Interrupted`]), unstable, or a
    /// recording that failed during the run. Its recordings were finished either way and say
    /// how the run ended.
    pub outcome: Result<RunSummary>,
    /// Which recordings were written whole.
    pub completed: Completed,
    /// Every recorded sample from t = 0, if [`Recordings::time_histories`].
    pub time_histories: Option<MetricsRecorder>,
    /// The WAV file's scale, once written.
    pub wav_gain: Option<WavGain>,
    /// What the Rerun recorder warned about.
    pub rerun_warnings: Vec<String>,
}

/// What a run is watched with: a flag that stops it and a callback with the simulated time.
#[derive(Default, Clone, Copy)]
pub struct Watch<'a> {
    /// Set (from a signal handler, say) to stop the run at its next sample.
    pub interrupt: Option<&'a AtomicBool>,
    /// Called with the simulated time now and then, s.
    pub progress: Option<&'a (dyn Fn(f64) + Sync)>,
}

/// A run of a checked scene with its recorders built, ready to simulate.
pub struct Run<'s> {
    scene: &'s CheckedScene,
    scene_path: PathBuf,
    node_displacements: bool,
    metrics: SharedMetrics,
    histories: Option<MetricsRecorder>,
    mcap: Option<McapRecorder>,
    csv: Option<CsvRecorder>,
    #[cfg(feature = "parquet")]
    parquet: Option<ParquetRecorder>,
    wav: Option<WavRecorder>,
    #[cfg(feature = "rerun")]
    rerun: Option<crate::record::rerun::RerunRecorder>,
}

impl<'s> Run<'s> {
    /// Builds the recorders of `recordings` for `scene` (read from `scene_path`), in this
    /// order: Rerun (with the first mount's band diagram), the metrics, MCAP, CSV, Parquet,
    /// WAV. An error names the recording that could not be created. A recording whose
    /// output format was left out of the build ([`Recordings::rerun`] without the `rerun`
    /// feature, Parquet without `parquet`) is not written: the caller refuses it first.
    pub fn new(
        scene: &'s CheckedScene,
        scene_path: &Path,
        recordings: &Recordings,
    ) -> Result<Run<'s>> {
        let model = &scene.model;
        // What the 3D views draw, and at what scales (record::geometry).
        let geometry = SceneGeometry::of(model);
        let display_gain = recordings.display_gain.unwrap_or(geometry.display_gain);
        #[cfg(feature = "rerun")]
        let rerun = match &recordings.rerun {
            Some(sink) => Some(rerun_recorder(model, sink, &geometry, display_gain)?),
            None => None,
        };
        // Only the summary is kept: memory stays flat however long the run. A transient's
        // metrics are part of it, so the recordings' summaries carry them too.
        let metrics = SharedMetrics::new(
            MetricsRecorder::summary_only(model.time.metrics_from_s, model.warnings.clone())
                .with_snubbers(model)
                .with_transient(model),
        );
        let histories = recordings
            .time_histories
            .then(|| MetricsRecorder::new(0.0, Vec::new()));
        let mcap = match &recordings.mcap {
            Some(f) => {
                // The Foxglove 3D channels draw what the Rerun view draws, at the same gain.
                let mut drawn = geometry.clone();
                drawn.display_gain = display_gain;
                let options = McapOptions {
                    node_displacements: recordings.node_displacements,
                };
                Some(
                    McapRecorder::create_named(&f.write_path, &f.name, options)?
                        .with_geometry(drawn),
                )
            }
            None => None,
        };
        let csv = recordings
            .csv
            .as_ref()
            .map(|f| CsvRecorder::create_named(&f.write_path, &f.name))
            .transpose()?;
        #[cfg(feature = "parquet")]
        let parquet = recordings
            .parquet
            .as_ref()
            .map(|f| ParquetRecorder::create_named(&f.write_path, &f.name))
            .transpose()?;
        let wav = recordings.wav.as_ref().map(|(f, i)| {
            WavRecorder::create_named(&f.write_path, &f.name, *i, &model.mounts[*i].name)
        });
        Ok(Run {
            scene,
            scene_path: scene_path.to_path_buf(),
            node_displacements: recordings.node_displacements,
            metrics,
            histories,
            mcap,
            csv,
            #[cfg(feature = "parquet")]
            parquet,
            wav,
            #[cfg(feature = "rerun")]
            rerun,
        })
    }

    /// Runs the scene from its rest state, feeding every recorder, and finishes them (the
    /// recordings are closed when this returns). The error is one that leaves the run
    /// unreported: its summary could not be serialised into the recordings.
    pub fn simulate(mut self, watch: Watch<'_>) -> Result<RunReport> {
        let scene = self.scene;
        let options = RunOptions {
            interrupt: watch.interrupt,
            progress: watch.progress,
            node_displacements: self.node_displacements,
            scene_path: self.scene_path.display().to_string(),
            scene_text: scene.text.clone(),
        };
        let reader = self.metrics.clone();
        let mut summary_error = None;
        let result = {
            let mut recorders: Vec<&mut dyn Recorder> = vec![&mut self.metrics];
            if let Some(m) = self.mcap.as_mut() {
                recorders.push(m);
            }
            if let Some(c) = self.csv.as_mut() {
                recorders.push(c);
            }
            #[cfg(feature = "parquet")]
            if let Some(p) = self.parquet.as_mut() {
                recorders.push(p);
            }
            if let Some(w) = self.wav.as_mut() {
                recorders.push(w);
            }
            if let Some(h) = self.histories.as_mut() {
                recorders.push(h);
            }
            #[cfg(feature = "rerun")]
            if let Some(r) = self.rerun.as_mut() {
                recorders.push(r);
            }
            sim::run_from(
                &scene.model,
                &scene.equilibrium,
                &mut recorders,
                &options,
                &mut || {
                    serde_json::to_value(reader.summary()).unwrap_or_else(|e| {
                        // Kept for the report below; the recordings then carry no summary.
                        summary_error = Some(e.to_string());
                        serde_json::Value::Null
                    })
                },
            )
        };
        if let Some(e) = summary_error {
            return Err(Error::Write {
                path: "<summary>".into(),
                reason: e,
            });
        }
        #[cfg(feature = "rerun")]
        let (rerun_complete, rerun_warnings) = match &self.rerun {
            Some(r) => (r.is_complete(), r.warnings().to_vec()),
            None => (false, Vec::new()),
        };
        #[cfg(not(feature = "rerun"))]
        let (rerun_complete, rerun_warnings) = (false, Vec::new());
        #[cfg(feature = "parquet")]
        let parquet_complete = self.parquet.as_ref().is_some_and(|p| p.is_complete());
        #[cfg(not(feature = "parquet"))]
        let parquet_complete = false;
        let completed = Completed {
            mcap: self.mcap.as_ref().is_some_and(|m| m.is_complete()),
            rerun: rerun_complete,
            csv: self.csv.as_ref().is_some_and(|c| c.is_complete()),
            parquet: parquet_complete,
            wav: self.wav.as_ref().is_some_and(|w| w.is_complete()),
        };
        let wav_gain = self.wav.as_ref().and_then(|w| w.gain()).cloned();
        let outcome = result.map(|_| self.metrics.summary());
        Ok(RunReport {
            outcome,
            completed,
            time_histories: self.histories.take(),
            wav_gain,
            rerun_warnings,
        })
    }
}

/// The Rerun recorder for `sink`, with the first mount's band diagram beside the run (alpha
/// per cell against frequency, docs/physics.md, section 1).
#[cfg(feature = "rerun")]
fn rerun_recorder(
    model: &crate::model::Model,
    sink: &RerunSink,
    geometry: &SceneGeometry,
    display_gain: f64,
) -> Result<crate::record::rerun::RerunRecorder> {
    use crate::record::rerun::{RerunOptions, RerunRecorder};
    let options = RerunOptions {
        display_gain,
        geometry: Some(geometry.clone()),
    };
    let recorder = match sink {
        RerunSink::Save(f) => RerunRecorder::save_named(&f.write_path, &f.name, options)?,
        RerunSink::Connect(addr) => RerunRecorder::connect(addr.as_deref(), options)?,
        RerunSink::Spawn => RerunRecorder::spawn(options)?,
    };
    if let Some(first) = model.mounts.first() {
        let cell = first.mount.continuum_cell(crate::tmm::Damping::Hysteretic);
        let frequencies: Vec<f64> = (0..=500).map(|i| 10.0 + 10.0 * i as f64).collect();
        let mut mu = Vec::new();
        crate::tmm::band_structure_into(&cell, &frequencies, &mut mu);
        let alpha: Vec<f64> = mu.iter().map(|m| m.alpha_np).collect();
        recorder.log_band_diagram(&frequencies, &alpha)?;
    }
    Ok(recorder)
}
