//! Running scenes and analysing their records for comparison.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::metrics::{
    octave_bands, order_rms, rpm_bands, MetricsRecorder, OctaveBand, RpmBand, RunSummary,
};
use crate::model::Model;
use crate::record::Recorder;
use crate::sim::{self, RunOptions};

/// A comparison file: a set of scenes and the reference among them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComparisonFile {
    /// What the comparison shows.
    #[serde(default)]
    pub description: String,
    /// The reference scene (relative to this file's folder).
    pub reference: String,
    /// The scenes compared with it (relative to this file's folder); the reference may be
    /// among them or not.
    pub scenes: Vec<String>,
    /// Width of the rpm bands for run-ups, rpm. Default 500.
    #[serde(default = "default_band")]
    pub rpm_band_width: f64,
}

fn default_band() -> f64 {
    500.0
}

/// A finished run of one scene: its model and what its metrics recorder kept.
#[derive(Debug, Clone)]
pub struct SceneRun {
    /// The scene file.
    pub path: PathBuf,
    /// The model as run.
    pub model: Model,
    /// The window's samples.
    pub metrics: MetricsRecorder,
}

/// Runs a scene (with its shortened test window if `test_duration`) and keeps its metrics.
pub fn run_scene(path: &Path, test_duration: bool) -> Result<SceneRun> {
    let (model, _) = crate::load_scene(path)?;
    run_model(path, with_test_window(model, test_duration))
}

/// The model with its shortened test window if `test_duration` and the scene gives one.
pub fn with_test_window(model: Model, test_duration: bool) -> Model {
    match (test_duration, model.time.test_window_s) {
        (true, Some((d, from))) => model.with_duration(d, from),
        _ => model,
    }
}

/// Runs an already loaded model of the scene at `path` and keeps its metrics.
pub fn run_model(path: &Path, model: Model) -> Result<SceneRun> {
    let text = String::new();
    let mut metrics = MetricsRecorder::new(model.time.metrics_from_s, model.warnings.clone());
    {
        let mut recorders: Vec<&mut dyn Recorder> = vec![&mut metrics];
        let options = RunOptions {
            scene_path: path.display().to_string(),
            scene_text: text,
            ..RunOptions::default()
        };
        sim::run(&model, &mut recorders, &options, &mut || {
            serde_json::Value::Null
        })?;
    }
    Ok(SceneRun {
        path: path.to_path_buf(),
        model,
        metrics,
    })
}

/// One order's RMS over the window.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct OrderResult {
    /// The order.
    pub order: f64,
    /// RMS over all mounts, m/s^2.
    pub rms_m_s2: f64,
}

/// What a comparison needs of one run.
#[derive(Debug, Clone, Serialize)]
pub struct SceneAnalysis {
    /// The scene file.
    pub scene: String,
    /// The first mount's source (its file stem).
    pub mount: String,
    /// Its cell count.
    pub cells: usize,
    /// Whether the speed was constant.
    pub steady: bool,
    /// The run's summary.
    pub summary: RunSummary,
    /// Per order over the window.
    pub orders: Vec<OrderResult>,
    /// Per octave band over the window.
    pub octave_bands: Vec<OctaveBand>,
    /// Per rpm band (run-ups only).
    pub rpm_bands: Vec<RpmBand>,
}

/// Analyses a run: orders, octave bands and (for run-ups) rpm bands of `band_width_rpm`.
pub fn analyse(run: &SceneRun, band_width_rpm: f64) -> SceneAnalysis {
    let model = &run.model;
    let m = &run.metrics;
    let orders = model.orders();
    let all: Vec<usize> = (0..m.times_s.len()).collect();
    let steady = model.speed.is_constant();
    SceneAnalysis {
        scene: run.path.display().to_string(),
        mount: model
            .mounts
            .first()
            .map(|x| x.source.clone())
            .unwrap_or_default(),
        cells: model.mounts.first().map(|x| x.mount.cells()).unwrap_or(0),
        steady,
        summary: m.summary(),
        orders: orders
            .iter()
            .map(|&order| OrderResult {
                order,
                rms_m_s2: order_rms(m, order, &all),
            })
            .collect(),
        octave_bands: octave_bands(m),
        rpm_bands: if steady {
            Vec::new()
        } else {
            rpm_bands(m, band_width_rpm, &orders)
        },
    }
}
