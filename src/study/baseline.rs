//! Baselines: a scene's RMS metrics stored with how and when they were produced, and the
//! check of a new run against them.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::compare::SceneAnalysis;
use crate::error::{Error, Result};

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

/// The metrics a baseline stores, by name.
pub fn metrics_of(a: &SceneAnalysis) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    m.insert(
        "transmitted_rms_m_s2".to_string(),
        a.summary.transmitted_rms_m_s2,
    );
    m.insert("engine_rms_m_s2".to_string(), a.summary.engine_rms_m_s2);
    for mount in &a.summary.mounts {
        m.insert(
            format!("mounts.{}.transmitted_rms_m_s2", mount.name),
            mount.transmitted_rms_m_s2,
        );
        m.insert(
            format!("mounts.{}.bottom_force_rms_n", mount.name),
            mount.bottom_force_rms_n,
        );
    }
    for o in &a.orders {
        m.insert(
            format!("orders.{}.transmitted_rms_m_s2", o.order),
            o.rms_m_s2,
        );
    }
    m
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
/// `scene_path`).
pub fn check(
    baseline: &Baseline,
    baseline_path: &Path,
    scene_path: &Path,
    analysis: &SceneAnalysis,
    rtol: f64,
) -> Result<Vec<CheckRow>> {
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
    let now = metrics_of(analysis);
    let mut rows = Vec::new();
    for (metric, &b) in &baseline.metrics {
        let Some(&v) = now.get(metric) else {
            return Err(Error::field(
                baseline_path,
                format!("metrics.{metric}"),
                "the scene has no such metric (a mount or order was renamed or removed)",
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

/// The file name a baseline records for a scene.
pub fn scene_file_name(scene_path: &Path) -> String {
    scene_path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}
