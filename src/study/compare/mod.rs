//! Comparisons of scenes: a reference and the scenes compared with it, read from a
//! comparison file or given as paths, checked together before any runs, run in parallel,
//! analysed (orders, octave bands, rpm bands) and scored by insertion loss; the report's
//! figure and tables are in [`report`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::metrics::{
    band_levels, order_rms, rpm_bands, BandFraction, BandLevel, MetricsRecorder, RpmBand,
    RunSummary, TransientRecorder, TransientSeries, TransientSummary,
};
use crate::model::Model;
use crate::record::Recorder;
use crate::sim::{self, RunOptions};
use crate::CheckedScene;

mod report;

pub use report::ComparisonFigure;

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
    /// Width of the rpm bands for run-ups, rpm. Default [`RPM_BAND_WIDTH`].
    #[serde(default = "default_band")]
    pub rpm_band_width: f64,
}

/// The width of the rpm bands a run-up is summarised in unless a comparison says otherwise,
/// rpm.
pub const RPM_BAND_WIDTH: f64 = 500.0;

fn default_band() -> f64 {
    RPM_BAND_WIDTH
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
    /// The transient metrics and series over the scene's event window, if it has one.
    pub transient: Option<TransientRecorder>,
}

/// Runs a scene (with its shortened test window if `test_duration`) and keeps its metrics.
pub fn run_scene(path: &Path, test_duration: bool) -> Result<SceneRun> {
    run_model(path, crate::load(path)?.with_test_window(test_duration))
}

/// Runs an already loaded scene at `path` from its equilibrium and keeps its metrics.
pub fn run_model(path: &Path, scene: CheckedScene) -> Result<SceneRun> {
    let text = String::new();
    let model = scene.model;
    let mut metrics = MetricsRecorder::new(model.time.metrics_from_s, model.warnings.clone());
    let mut transient = model.time.event_window_s.map(|(a, b)| {
        let d = model.time.duration_s;
        TransientRecorder::new(&model, (a.min(d), b.min(d)), true)
    });
    {
        let mut recorders: Vec<&mut dyn Recorder> = vec![&mut metrics];
        if let Some(t) = transient.as_mut() {
            recorders.push(t);
        }
        let options = RunOptions {
            scene_path: path.display().to_string(),
            scene_text: text,
            ..RunOptions::default()
        };
        sim::run_from(
            &model,
            &scene.equilibrium,
            &mut recorders,
            &options,
            &mut || serde_json::Value::Null,
        )?;
    }
    Ok(SceneRun {
        path: path.to_path_buf(),
        model,
        metrics,
        transient,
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
    /// Per octave band over the window (IEC 61260-1).
    pub octave_bands: Vec<BandLevel>,
    /// Per one-third-octave band over the window (IEC 61260-1).
    pub third_octave_bands: Vec<BandLevel>,
    /// Per rpm band (run-ups only).
    pub rpm_bands: Vec<RpmBand>,
    /// The transient metrics over the event window (scenes that declare one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transient: Option<TransientSummary>,
    /// The transient's time series, for figures.
    #[serde(skip)]
    pub transient_series: Option<TransientSeries>,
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
        octave_bands: band_levels(m, BandFraction::Octave),
        third_octave_bands: band_levels(m, BandFraction::ThirdOctave),
        rpm_bands: if steady {
            Vec::new()
        } else {
            rpm_bands(m, band_width_rpm, &orders)
        },
        transient: run.transient.as_ref().map(|t| t.summary()),
        transient_series: run.transient.as_ref().and_then(|t| t.series.clone()),
    }
}

/// A transient scored against the reference's: the insertion loss of each acceleration
/// figure over all mounts, `20 log10(reference / this)` dB, and the ratios of the engine's
/// peak roll change and of the largest mount deflection change (this over the reference).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TransientScore {
    /// Of the peak, dB.
    pub peak_insertion_loss_db: f64,
    /// Of the event RMS, dB.
    pub rms_insertion_loss_db: f64,
    /// Of the largest fast running RMS, dB.
    pub fast_insertion_loss_db: f64,
    /// Of the MTVV, dB.
    pub mtvv_insertion_loss_db: f64,
    /// Peak roll change over the reference's.
    pub roll_change_ratio: f64,
    /// Largest deflection change of any mount over the reference's.
    pub deflection_change_ratio: f64,
}

/// Scores transient `a` against the `reference` transient.
pub fn score_transient(reference: &TransientSummary, a: &TransientSummary) -> TransientScore {
    let (r, x) = (&reference.all_mounts, &a.all_mounts);
    TransientScore {
        peak_insertion_loss_db: insertion_loss_db(r.transmitted_peak_m_s2, x.transmitted_peak_m_s2),
        rms_insertion_loss_db: insertion_loss_db(r.transmitted_rms_m_s2, x.transmitted_rms_m_s2),
        fast_insertion_loss_db: insertion_loss_db(r.max_fast_rms_m_s2, x.max_fast_rms_m_s2),
        mtvv_insertion_loss_db: insertion_loss_db(r.mtvv_m_s2, x.mtvv_m_s2),
        roll_change_ratio: a.engine_roll.peak_change_rad / reference.engine_roll.peak_change_rad,
        deflection_change_ratio: a.largest_deflection_change_m()
            / reference.largest_deflection_change_m(),
    }
}

/// Insertion loss `20 log10(reference / value)`, dB: how much less reaches the receiver than
/// with the reference.
pub fn insertion_loss_db(reference: f64, value: f64) -> f64 {
    20.0 * (reference / value).log10()
}

/// One scene of a comparison: its file, and where it was named (a comparison file's field),
/// for errors.
#[derive(Debug, Clone, PartialEq)]
pub struct ComparisonEntry {
    /// The scene file.
    pub path: PathBuf,
    /// The field and the comparison file that named it; `None` when given directly.
    pub named_as: Option<(String, PathBuf)>,
}

impl ComparisonEntry {
    /// An error about the scene file, with where it was named.
    fn context(&self, e: Error) -> Error {
        match &self.named_as {
            Some((field, file)) => e.read_as(field, file),
            None => e,
        }
    }

    /// The error for this entry's own field in the comparison, or for the path given.
    fn refuse(&self, reason: String) -> Error {
        match &self.named_as {
            Some((field, file)) => Error::field(file, field.clone(), reason),
            None => Error::argument(self.path.display().to_string(), reason),
        }
    }
}

/// A comparison of scenes with a reference: the reference first, then the others, and the
/// width of the rpm bands run-ups are summarised in.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// The scenes, the reference first.
    pub entries: Vec<ComparisonEntry>,
    /// Width of the rpm bands of run-ups, rpm.
    pub band_width_rpm: f64,
}

/// One scene's analysis and its insertion losses against the reference.
#[derive(Debug, Clone, Serialize)]
pub struct ScoredScene {
    /// What the run gave.
    #[serde(flatten)]
    pub analysis: SceneAnalysis,
    /// Overall, dB.
    pub insertion_loss_db: f64,
    /// Per order, dB.
    pub order_insertion_loss_db: Vec<f64>,
    /// Per octave band, dB.
    pub octave_insertion_loss_db: Vec<f64>,
    /// Per rpm band (run-ups), dB.
    pub rpm_band_insertion_loss_db: Vec<f64>,
    /// Per rpm band and order (run-ups), dB.
    pub rpm_band_order_insertion_loss_db: Vec<Vec<f64>>,
    /// The transient against the reference's (both transients).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transient_score: Option<TransientScore>,
    /// What was left out of the analysis and the scores, and why (transients: the order and
    /// rpm-band figures).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left_out: Option<String>,
}

/// Why a transient's order and rpm-band figures are left out of a comparison.
pub const TRANSIENT_LEFT_OUT: &str = "orders and rpm bands left out: they describe a stationary response (the steady metric window, or a slow run-up's rpm bands), and an event is not one: the speed runs up from rest or down to it (after a key-off's stop every order sits at 0 Hz and its 'RMS' is the static offset) or the load steps inside the window; the event is scored by the transient metrics over its event window (transient_score, docs/physics.md section 13)";

/// What a comparison gives: every scene scored against the reference (itself first).
#[derive(Debug, Clone, Serialize)]
pub struct ComparisonReport {
    /// The reference scene file.
    pub reference: String,
    /// Every scene, the reference first.
    pub scenes: Vec<ScoredScene>,
}

impl Comparison {
    /// The comparison a comparison file describes; every scene it names must exist.
    pub fn from_file(path: &Path) -> Result<Self> {
        let file: ComparisonFile = crate::scene::read_json(path)?;
        if file.scenes.is_empty() {
            return Err(Error::field(
                path,
                "scenes",
                "lists no scene to compare with the reference",
            ));
        }
        if !(file.rpm_band_width.is_finite() && file.rpm_band_width > 0.0) {
            return Err(Error::field(
                path,
                "rpm_band_width",
                "must be positive and finite",
            ));
        }
        let named = |field: String, scene: &str| ComparisonEntry {
            path: crate::scene::resolve_beside(path, scene),
            named_as: Some((field, path.to_path_buf())),
        };
        let reference = named("reference".into(), &file.reference);
        let mut entries = vec![];
        for (i, s) in file.scenes.iter().enumerate() {
            let e = named(format!("scenes[{i}]"), s);
            if e.path != reference.path {
                entries.push(e);
            }
        }
        entries.insert(0, reference);
        for e in &entries {
            if !e.path.is_file() {
                return Err(e.refuse(format!("no scene file at {}", e.path.display())));
            }
        }
        Ok(Comparison {
            entries,
            band_width_rpm: file.rpm_band_width,
        })
    }

    /// The comparison of scene files with `reference` (which may be among them).
    pub fn from_paths(reference: &Path, scenes: &[PathBuf]) -> Self {
        let mut entries = vec![ComparisonEntry {
            path: reference.to_path_buf(),
            named_as: None,
        }];
        entries.extend(scenes.iter().filter(|p| p.as_path() != reference).map(|p| {
            ComparisonEntry {
                path: p.clone(),
                named_as: None,
            }
        }));
        Comparison {
            entries,
            band_width_rpm: RPM_BAND_WIDTH,
        }
    }

    /// The reference scene file.
    pub fn reference(&self) -> &Path {
        &self.entries[0].path
    }

    /// Reads and checks every scene before any runs: each loads, and each is comparable with
    /// the reference (the same kind of speed, steady or run-up, and the same orders). With
    /// `test_duration`, the scenes' shortened test windows.
    pub fn load(&self, test_duration: bool) -> Result<Vec<CheckedScene>> {
        let mut scenes = Vec::with_capacity(self.entries.len());
        for e in &self.entries {
            let scene = crate::load(&e.path).map_err(|err| e.context(err))?;
            scenes.push(scene.with_test_window(test_duration));
        }
        let reference_model = &scenes[0].model;
        let kind = |steady: bool| if steady { "steady" } else { "a run-up" };
        for (e, m) in self
            .entries
            .iter()
            .zip(scenes.iter().map(|s| &s.model))
            .skip(1)
        {
            let (steady, reference_steady) =
                (m.speed.is_constant(), reference_model.speed.is_constant());
            if steady != reference_steady {
                return Err(e.refuse(format!(
                    "{} is {} and the reference is {}: compare steady scenes with steady ones and run-ups with run-ups",
                    e.path.display(),
                    kind(steady),
                    kind(reference_steady)
                )));
            }
            if m.orders() != reference_model.orders() {
                return Err(e.refuse(format!(
                    "{} has the orders {:?} and the reference {:?}: the insertion loss per order needs the same orders",
                    e.path.display(),
                    m.orders(),
                    reference_model.orders()
                )));
            }
        }
        Ok(scenes)
    }

    /// Runs the loaded `scenes` (from [`Comparison::load`]) in parallel and scores each
    /// against the reference.
    pub fn run(&self, scenes: Vec<CheckedScene>) -> Result<ComparisonReport> {
        use rayon::prelude::*;
        let width = self.band_width_rpm;
        let runs: Vec<Result<SceneAnalysis>> = self
            .entries
            .par_iter()
            .zip(scenes)
            .map(|(e, scene)| run_model(&e.path, scene).map(|r| analyse(&r, width)))
            .collect();
        let analyses = runs.into_iter().collect::<Result<Vec<_>>>()?;
        let reference = analyses[0].clone();
        Ok(ComparisonReport {
            reference: self.reference().display().to_string(),
            scenes: analyses.into_iter().map(|a| score(&reference, a)).collect(),
        })
    }
}

/// Scores `a` against `reference`: the insertion loss overall, per order, per octave band,
/// and per rpm band (overall and per order) where both have the band. When either is a
/// transient (it declares an event window), its orders and rpm bands and their insertion
/// losses are left out ([`TRANSIENT_LEFT_OUT`] says why) and the transient is scored by its
/// own metrics.
pub fn score(reference: &SceneAnalysis, mut a: SceneAnalysis) -> ScoredScene {
    let r = reference;
    let il = insertion_loss_db(
        r.summary.transmitted_rms_m_s2,
        a.summary.transmitted_rms_m_s2,
    );
    let octave_il = a
        .octave_bands
        .iter()
        .zip(&r.octave_bands)
        .map(|(x, y)| insertion_loss_db(y.rms_m_s2, x.rms_m_s2))
        .collect();
    let transient_score = match (&r.transient, &a.transient) {
        (Some(rt), Some(at)) => Some(score_transient(rt, at)),
        _ => None,
    };
    if a.transient.is_some() || r.transient.is_some() {
        a.orders.clear();
        a.rpm_bands.clear();
        return ScoredScene {
            analysis: a,
            insertion_loss_db: il,
            order_insertion_loss_db: Vec::new(),
            octave_insertion_loss_db: octave_il,
            rpm_band_insertion_loss_db: Vec::new(),
            rpm_band_order_insertion_loss_db: Vec::new(),
            transient_score,
            left_out: Some(TRANSIENT_LEFT_OUT.to_string()),
        };
    }
    let order_il = a
        .orders
        .iter()
        .zip(&r.orders)
        .map(|(x, y)| insertion_loss_db(y.rms_m_s2, x.rms_m_s2))
        .collect();
    let band_pairs: Vec<_> = a
        .rpm_bands
        .iter()
        .filter_map(|b| {
            r.rpm_bands
                .iter()
                .find(|rb| rb.lower_rpm == b.lower_rpm)
                .map(|rb| (b, rb))
        })
        .collect();
    let band_il = band_pairs
        .iter()
        .map(|(b, rb)| insertion_loss_db(rb.rms_m_s2, b.rms_m_s2))
        .collect();
    let band_order_il = band_pairs
        .iter()
        .map(|(b, rb)| {
            b.order_rms_m_s2
                .iter()
                .zip(&rb.order_rms_m_s2)
                .map(|(x, y)| insertion_loss_db(*y, *x))
                .collect()
        })
        .collect();
    ScoredScene {
        analysis: a,
        insertion_loss_db: il,
        order_insertion_loss_db: order_il,
        octave_insertion_loss_db: octave_il,
        rpm_band_insertion_loss_db: band_il,
        rpm_band_order_insertion_loss_db: band_order_il,
        transient_score,
        left_out: None,
    }
}
