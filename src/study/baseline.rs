//! Baselines: a scene's RMS metrics stored with how and when they were produced
//! ([`Baseline::record`]), and the check of a new run against them ([`check`], whose
//! [`CheckReport`] prints as the check's table).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::compare::{analyse, run_model, run_scene, SceneAnalysis, RPM_BAND_WIDTH};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::scene::read_json;

/// A stored baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baseline {
    /// The scene's file name (the check refuses a baseline of another scene).
    pub scene: String,
    /// How the numbers were produced.
    pub produced_by: String,
    /// mountsim's version that produced them.
    pub mountsim_version: String,
    /// When (UTC, RFC 3339).
    pub created_utc: String,
    /// Simulated duration of the run, s.
    pub duration_s: f64,
    /// Start of the metric window, s.
    pub metrics_from_s: f64,
    /// Relative tolerance of the check.
    pub rtol: f64,
    /// The metrics by name, m/s^2.
    pub metrics: BTreeMap<String, f64>,
}

/// The relative tolerance a new baseline is recorded with unless told otherwise.
pub const DEFAULT_RTOL: f64 = 1e-6;

/// The name of a mount's metric: `mounts.NAME.QUANTITY`.
fn mount_metric(mount: &str, quantity: &str) -> String {
    format!("mounts.{mount}.{quantity}")
}

/// The name of an order's metric: `orders.ORDER.transmitted_rms_m_s2`.
fn order_metric(order: f64) -> String {
    format!("orders.{order}.transmitted_rms_m_s2")
}

const TOTAL: &str = "transmitted_rms_m_s2";
const ENGINE: &str = "engine_rms_m_s2";
const MOUNT_QUANTITIES: [&str; 2] = ["transmitted_rms_m_s2", "bottom_force_rms_n"];

/// The metrics a baseline stores, by name.
pub fn metrics_of(a: &SceneAnalysis) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    m.insert(TOTAL.to_string(), a.summary.transmitted_rms_m_s2);
    m.insert(ENGINE.to_string(), a.summary.engine_rms_m_s2);
    for mount in &a.summary.mounts {
        let values = [mount.transmitted_rms_m_s2, mount.bottom_force_rms_n];
        for (quantity, value) in MOUNT_QUANTITIES.iter().zip(values) {
            m.insert(mount_metric(&mount.name, quantity), value);
        }
    }
    for o in &a.orders {
        m.insert(order_metric(o.order), o.rms_m_s2);
    }
    m
}

/// The names of the metrics a run of `model` produces (those of [`metrics_of`]), known
/// before the run.
pub fn metric_names(model: &Model) -> BTreeSet<String> {
    let mut names: BTreeSet<String> = [TOTAL, ENGINE].iter().map(|s| s.to_string()).collect();
    for mount in &model.mounts {
        names.extend(
            MOUNT_QUANTITIES
                .iter()
                .map(|q| mount_metric(&mount.name, q)),
        );
    }
    names.extend(model.orders().into_iter().map(order_metric));
    names
}

/// Reads a baseline and checks its numbers: a tolerance that is finite and not negative, a
/// duration that is positive with the metric window inside it, and at least one metric,
/// each finite and not negative (an RMS).
pub fn read_baseline(path: &Path) -> Result<Baseline> {
    let b: Baseline = read_json(path)?;
    let refuse = |field: &str, reason: String| Err(Error::field(path, field, reason));
    if !(b.rtol.is_finite() && b.rtol >= 0.0) {
        return refuse(
            "rtol",
            format!("must be finite and not negative (got {})", b.rtol),
        );
    }
    if !(b.duration_s.is_finite() && b.duration_s > 0.0) {
        return refuse(
            "duration_s",
            format!("must be positive and finite (got {})", b.duration_s),
        );
    }
    if !(b.metrics_from_s.is_finite() && b.metrics_from_s >= 0.0 && b.metrics_from_s < b.duration_s)
    {
        return refuse(
            "metrics_from_s",
            format!(
                "must lie in [0, duration_s = {} s) (got {})",
                b.duration_s, b.metrics_from_s
            ),
        );
    }
    if b.metrics.is_empty() {
        return refuse("metrics", "holds no metric to check".into());
    }
    for (name, &value) in &b.metrics {
        if !(value.is_finite() && value >= 0.0) {
            return refuse(
                &format!("metrics.{name}"),
                format!("an RMS is finite and not negative (got {value})"),
            );
        }
    }
    Ok(b)
}

/// Checks, before the run, that the baseline is of the scene at `scene_path` and that every
/// metric it stores is one the scene's model produces.
pub fn check_applies(
    baseline: &Baseline,
    baseline_path: &Path,
    scene_path: &Path,
    model: &Model,
) -> Result<()> {
    let name = scene_file_name(scene_path);
    if baseline.scene != name {
        return Err(Error::field(
            baseline_path,
            "scene",
            format!(
                "this baseline is for the scene \"{}\", not \"{name}\"",
                baseline.scene
            ),
        ));
    }
    let durations = std::iter::once((model.time.duration_s, model.time.metrics_from_s))
        .chain(model.time.test_window_s);
    let matches = |(d, from): (f64, f64)| {
        (d - baseline.duration_s).abs() <= 1e-9 * d
            && (from - baseline.metrics_from_s).abs() <= 1e-9 * d.max(1.0)
    };
    if !durations.clone().any(matches) {
        let listed: Vec<String> = durations
            .map(|(d, f)| format!("{d} s from {f} s"))
            .collect();
        return Err(Error::field(
            baseline_path,
            "duration_s",
            format!(
                "{} s from {} s is neither of the runs {name} defines ({})",
                baseline.duration_s,
                baseline.metrics_from_s,
                listed.join(", ")
            ),
        ));
    }
    let names = metric_names(model);
    if let Some(missing) = baseline.metrics.keys().find(|k| !names.contains(*k)) {
        return Err(Error::field(
            baseline_path,
            format!("metrics.{missing}"),
            format!("{name} has no such metric (a mount or order was renamed or removed)"),
        ));
    }
    Ok(())
}

/// One metric's check.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CheckRow {
    /// Metric name.
    pub metric: String,
    /// The baseline's value.
    pub baseline: f64,
    /// This run's value.
    pub value: f64,
    /// Relative difference.
    pub relative: f64,
    /// Within the tolerance.
    pub pass: bool,
}

/// Checks `analysis` against `baseline` (read from `baseline_path`, for the scene file
/// `scene_path`; [`check_applies`] has been called before the run).
pub fn check_rows(
    baseline: &Baseline,
    baseline_path: &Path,
    scene_path: &Path,
    analysis: &SceneAnalysis,
    rtol: f64,
) -> Result<Vec<CheckRow>> {
    let name = scene_file_name(scene_path);
    let now = metrics_of(analysis);
    let mut rows = Vec::new();
    for (metric, &b) in &baseline.metrics {
        let Some(&v) = now.get(metric) else {
            return Err(Error::field(
                baseline_path,
                format!("metrics.{metric}"),
                format!("{name} has no such metric (a mount or order was renamed or removed)"),
            ));
        };
        let relative = if b == 0.0 {
            v.abs()
        } else {
            (v - b).abs() / b.abs()
        };
        rows.push(CheckRow {
            metric: metric.clone(),
            baseline: b,
            value: v,
            relative,
            pass: relative <= rtol,
        });
    }
    Ok(rows)
}

/// A scene's run checked against its baseline: a row per stored metric and how many failed.
/// The fields are declared in alphabetical order, the order the JSON has always had.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CheckReport {
    /// How many rows are outside the tolerance.
    pub failed: usize,
    /// One row per metric the baseline stores, by name.
    pub rows: Vec<CheckRow>,
    /// The relative tolerance checked against.
    pub rtol: f64,
    /// The scene file, as given.
    #[serde(skip)]
    pub scene: PathBuf,
}

impl CheckReport {
    /// Whether every metric is within the tolerance.
    pub fn passed(&self) -> bool {
        self.failed == 0
    }
}

/// The check's table: a row per metric with its verdict, then how many passed.
impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:<44} {:>16} {:>16} {:>10}  result",
            "metric", "baseline", "this run", "rel. diff"
        )?;
        for r in &self.rows {
            writeln!(
                f,
                "{:<44} {:>16.9e} {:>16.9e} {:>10.2e}  {}",
                r.metric,
                r.baseline,
                r.value,
                r.relative,
                if r.pass { "pass" } else { "FAIL" }
            )?;
        }
        writeln!(
            f,
            "{}: {} of {} metrics within rtol {:e}",
            self.scene.display(),
            self.rows.len() - self.failed,
            self.rows.len(),
            self.rtol
        )
    }
}

/// Checks the scene at `scene_path` against the baseline at `baseline_path`: reads both and
/// refuses, before the run, a baseline of another scene or of a run the scene does not
/// define ([`check_applies`]); then runs the scene over the baseline's duration and metric
/// window and checks every stored metric to `rtol` (the baseline's own when `None`).
pub fn check(scene_path: &Path, baseline_path: &Path, rtol: Option<f64>) -> Result<CheckReport> {
    let baseline = read_baseline(baseline_path)?;
    let scene = crate::load(scene_path)?;
    check_applies(&baseline, baseline_path, scene_path, &scene.model)?;
    let scene = scene.with_duration(baseline.duration_s, baseline.metrics_from_s);
    let run = run_model(scene_path, scene)?;
    let analysis = analyse(&run, RPM_BAND_WIDTH);
    let rtol = rtol.unwrap_or(baseline.rtol);
    let rows = check_rows(&baseline, baseline_path, scene_path, &analysis, rtol)?;
    Ok(CheckReport {
        failed: rows.iter().filter(|r| !r.pass).count(),
        rows,
        rtol,
        scene: scene_path.to_path_buf(),
    })
}

impl Baseline {
    /// A new baseline of the scene at `scene_path`: runs it (over its shortened test window
    /// if `test_duration`) and stores its metrics ([`metrics_of`]) with `rtol` (default
    /// [`DEFAULT_RTOL`]), how they were produced (`produced_by`), this version of mountsim
    /// and the time now.
    pub fn record(
        scene_path: &Path,
        test_duration: bool,
        rtol: Option<f64>,
        produced_by: String,
    ) -> Result<Baseline> {
        let run = run_scene(scene_path, test_duration)?;
        let analysis = analyse(&run, RPM_BAND_WIDTH);
        Ok(Baseline {
            scene: scene_file_name(scene_path),
            produced_by,
            mountsim_version: env!("CARGO_PKG_VERSION").to_string(),
            created_utc: humantime::format_rfc3339_seconds(std::time::SystemTime::now())
                .to_string(),
            duration_s: run.model.time.duration_s,
            metrics_from_s: run.model.time.metrics_from_s,
            rtol: rtol.unwrap_or(DEFAULT_RTOL),
            metrics: metrics_of(&analysis),
        })
    }
}

/// The file name a baseline records for a scene.
pub fn scene_file_name(scene_path: &Path) -> String {
    scene_path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}
