//! Studies over scenes and mounts, the workflows behind the commands:
//! - [`BandsReport`]: the propagation constant and stop bands of a mount's cell (`bands`);
//! - [`MaterialsReport`]: the material laws of a mount file (`material`);
//! - [`DisorderReport`]: an ensemble of randomly perturbed mounts (`disorder`);
//! - [`CampbellReport`]: a run's Campbell diagram and order lines (`campbell`);
//! - [`FrfReport`]: the transmissibility or dynamic stiffness of finite mounts (`frf`);
//! - [`SteadySweep`]: a scene's steady state per order over a list of speeds (`steady`);
//! - [`ModesReport`]: a scene's natural modes and torque roll axis (`modes`);
//! - [`Comparison`]: several scenes run in parallel and compared by what reaches the
//!   receiver (insertion loss overall, per order, per octave band and per rpm band), a
//!   [`ComparisonReport`] that prints as the tables and gives its figure (`compare`);
//! - [`check`]: a scene's metrics against a stored baseline, a [`CheckReport`] (`check`);
//!   [`Baseline::record`] stores a new one (`check --update`);
//! - [`orders`]: a run's order cuts beside the steady solve's (`orders`);
//! - [`Run`]: a scene run in the time domain with its recordings (`run`).

mod bands;
mod baseline;
mod campbell;
mod compare;
mod disorder;
mod frf;
mod material;
mod modes;
pub mod orders;
pub mod run;
mod steady;
mod text;

pub use bands::{damping_description, BandPoint, BandsReport, LumpedReport, StopBandReport};
pub use baseline::{
    check, check_applies, check_rows, metric_names, metrics_of, read_baseline,
    scene_file_name as scene_file_name_of, Baseline, CheckReport, CheckRow, DEFAULT_RTOL,
};
pub use campbell::{CampbellReport, OrderLine};
pub use compare::{
    analyse, insertion_loss_db, run_model, run_scene, score, score_transient, Comparison,
    ComparisonEntry, ComparisonFigure, ComparisonFile, ComparisonReport, OrderResult,
    SceneAnalysis, SceneRun, ScoredScene, TransientScore, RPM_BAND_WIDTH, TRANSIENT_LEFT_OUT,
};
pub use disorder::{stop_bands_hz, DisorderReport};
pub use frf::{
    CurvePoints, FrfCurve, FrfPoint, FrfQuantity, FrfReport, FrfSettings, StiffnessPoint,
};
pub use material::{CurvePoint, MaterialReport, MaterialsReport};
pub use modes::{
    closed_in_operating_range, scene_torque_axis, EnergyReport, GroupReport, ModeReport,
    ModesReport, TraReport,
};
pub use run::{Recordings, Run, RunCost, RunReport};
pub use steady::{
    MountPhasor, MountRms, OrderRms, RpmRange, RpmRangeError, SteadySpeed, SteadySweep,
    MAX_RANGE_SPEEDS,
};
pub use text::mount_description;
