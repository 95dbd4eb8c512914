//! Studies over scenes: running several in parallel and comparing what reaches the
//! receiver (insertion loss overall, per order, per octave band and per rpm band), and
//! checking a scene's metrics against a stored baseline.

mod baseline;
mod compare;
pub mod orders;

pub use baseline::{
    check, check_applies, metric_names, metrics_of, read_baseline,
    scene_file_name as scene_file_name_of, Baseline, CheckRow,
};
pub use compare::{
    analyse, insertion_loss_db, run_model, run_scene, score, score_transient, Comparison,
    ComparisonEntry, ComparisonFile, ComparisonReport, OrderResult, SceneAnalysis, SceneRun,
    ScoredScene, TransientScore, RPM_BAND_WIDTH,
};
