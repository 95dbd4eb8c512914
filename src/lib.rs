//! mountsim: periodic engine mounts as mechanical filters.
//!
//! A mount made of repeating cells (aluminium/rubber, or aluminium of two diameters) passes
//! longitudinal waves only in pass bands and attenuates them in stop bands. mountsim builds
//! the transfer matrices of segments and cells ([`tmm`]), finds the propagation constant
//! and the stop bands, computes the transmissibility of finite mounts, derives lumped
//! mass-spring chains ([`mount`]) accurate up to a chosen frequency, and simulates an engine
//! on four such mounts in the time domain ([`sim`]). The conventions and equations are those
//! of `docs/physics.md` in the repository; each module's documentation carries the equations
//! it implements.
//!
//! The modules, bottom up:
//! - [`material`]: materials and their complex modulus (pure physics, no I/O);
//! - [`tmm`]: transfer matrices of segments and cells, bands, transmissibility (pure physics);
//! - [`mount`]: mounts of cells, the lumped chains derived from them, and travel limiters
//!   (snubbers) (pure physics);
//! - [`disorder`]: randomly perturbed mounts and the localisation factor;
//! - [`scene`]: the file formats (mount files, scene files), parsed into checked types;
//! - [`model`]: the checked model of a scene (bodies, mounts, rotors, time settings);
//! - [`linear`]: its matrices, static equilibrium, steady state and modes;
//! - [`decoupling`]: the torque roll axis and the modes' kinetic energy distribution;
//! - [`sim`]: the time loop (rapier for the bodies, own sub-steps for the chains);
//! - [`record`]: the [`record::Recorder`] trait and its recorders (MCAP, Rerun, CSV/Parquet, WAV);
//! - [`metrics`]: what a run reports (RMS, peaks, orders, IEC 61260-1 bands, order cuts,
//!   Campbell maps);
//! - [`export`]: exchange formats for other tools (UFF dataset 58);
//! - [`study`]: the workflows behind the commands, each returning a report type that also
//!   reads as the text the command prints (`table`, `csv`):
//!   [`study::Run`] and its [`study::RunReport`], [`study::BandsReport`],
//!   [`study::MaterialsReport`], [`study::DisorderReport`], [`study::CampbellReport`],
//!   [`study::orders::OrderCuts`], [`study::FrfReport`], [`study::SteadySweep`],
//!   [`study::ModesReport`], [`study::Comparison`] and its [`study::ComparisonReport`], and
//!   the regression [`study::check`] of a [`study::Baseline`] and its [`study::CheckReport`];
//! - [`design`]: design studies (spec, candidates, objectives, search, explanation), the
//!   workflow both share ([`design::workflow`]) and their reports, [`design::Study`] and
//!   [`design::placement::PlacementStudy`], with their text ([`design::report`]);
//! - [`plot`]: the figures;
//! - [`progress`]: the progress a long workflow reports to its caller;
//! - [`cli`]: the command line, one file per subcommand;
//! - `fuzz_entry` (feature `fuzzing`): the entry points of the fuzz targets;
//! - [`error`]: the error type, which names the file, the field and the reason.

pub mod cli;
pub mod decoupling;
pub mod design;
pub mod disorder;
pub mod error;
pub mod export;
#[cfg(feature = "fuzzing")]
pub mod fuzz_entry;
pub mod linear;
pub mod material;
pub mod metrics;
pub mod model;
pub mod mount;
pub mod plot;
pub mod progress;
pub mod record;
pub mod scene;
pub mod sim;
pub mod study;
pub mod tmm;

pub use error::{Error, Result};

use std::path::Path;

/// A scene read, converted and checked once: what every command that runs or linearises a
/// scene starts from ([`load`]).
#[derive(Debug, Clone)]
pub struct CheckedScene {
    /// The checked model.
    pub model: model::Model,
    /// Its linear model, about [`CheckedScene::equilibrium`] ([`linear::LinearModel::about`]).
    pub linear: linear::LinearModel,
    /// The static balance of the full nonlinear model under gravity
    /// ([`linear::RestState::solve`]), where runs start.
    pub equilibrium: linear::RestState,
    /// The scene file's text as given.
    pub text: String,
}

impl CheckedScene {
    /// The same scene over a different duration and metric window start (both checked by the
    /// caller to be positive and ordered); the linear model and equilibrium do not depend on
    /// them.
    pub fn with_duration(mut self, duration_s: f64, metrics_from_s: f64) -> CheckedScene {
        self.model.time.duration_s = duration_s;
        self.model.time.metrics_from_s = metrics_from_s;
        self
    }

    /// The scene over its shortened test window if `test_duration` and it declares one.
    pub fn with_test_window(self, test_duration: bool) -> CheckedScene {
        match (test_duration, self.model.time.test_window_s) {
            (true, Some((d, from))) => self.with_duration(d, from),
            _ => self,
        }
    }
}

/// Reads a scene file, converts it into the checked model, assembles its linear model and
/// solves its static equilibrium, with the checks that it has one and that its time steps are
/// stable for the explicit integrators (the message gives the largest stable value). The
/// equilibrium is the static balance of the full nonlinear model, found by Newton's method
/// from the linear one, and the linear model returned is assembled about it.
pub fn load(path: &Path) -> Result<CheckedScene> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let file: scene::SceneFile = scene::parse_json(path, &text)?;
    let model = model::Model::from_scene(&file, path)?;
    let linear = linear::LinearModel::assemble(&model);
    if linear.static_equilibrium().is_err() {
        return Err(free_motion_error(path, &linear));
    }
    let (body_dt, chain_dt) = linear
        .stable_steps()
        .map_err(|e| Error::field(path, "time.dt_s", e.to_string()))?;
    if model.time.dt_s > body_dt {
        return Err(Error::field(
            path,
            "time.dt_s",
            format!(
                "{} s is above the stable step of the bodies on their mounts, {} s",
                model.time.dt_s,
                format_rounded_down(body_dt)
            ),
        ));
    }
    let contacts: Vec<(usize, f64)> = model
        .mounts
        .iter()
        .enumerate()
        .filter_map(|(i, m)| m.snubber.map(|s| (i, s.contact_stiffness_n_m)))
        .collect();
    if !contacts.is_empty() {
        let closed_dt = linear
            .stable_body_step_with_contacts(&contacts)
            .map_err(|e| Error::field(path, "time.dt_s", e.to_string()))?;
        if model.time.dt_s > closed_dt {
            return Err(Error::field(
                path,
                "time.dt_s",
                format!(
                    "{} s is above the stable step of the bodies with every snubber closed, {} s (lower the step or the contact_stiffness_n_m)",
                    model.time.dt_s,
                    format_rounded_down(closed_dt)
                ),
            ));
        }
    }
    let h = model.time.dt_s / model.time.chain_substeps as f64;
    if h > chain_dt {
        return Err(Error::field(
            path,
            "time.chain_substep_max_s",
            format!(
                "the chain step {h:.4e} s is above the stable step of the stiffest mount chain, {} s",
                format_rounded_down(chain_dt)
            ),
        ));
    }
    let (equilibrium, linear) = linear::RestState::solve(&model, &linear)
        .map_err(|e| Error::field(path, "mounts", e.to_string()))?;
    Ok(CheckedScene {
        model,
        linear,
        equilibrium,
        text,
    })
}

/// The model and text of [`load`], for callers that need neither the linear model nor the
/// equilibrium.
pub fn load_scene(path: &Path) -> Result<(model::Model, String)> {
    load(path).map(|s| (s.model, s.text))
}

/// A step limit to five significant digits, rounded down so that the value quoted is itself
/// stable.
fn format_rounded_down(step_s: f64) -> String {
    if !(step_s.is_finite() && step_s > 0.0) {
        return format!("{step_s:.4e}");
    }
    format!("{:.4e}", round_down(step_s, 5))
}

/// `x > 0` rounded down to `digits` significant digits: a stable step limit quoted or written
/// so that the value given stays on the stable side.
pub fn round_down(x: f64, digits: i32) -> f64 {
    let scale = 10f64.powf(x.log10().floor() - f64::from(digits - 1));
    (x / scale).floor() * scale
}

/// The error for a model without static equilibrium: it names the body whose rigid motion
/// is free (from the softest mode's shape) and the field that would hold it.
fn free_motion_error(path: &Path, linear: &linear::LinearModel) -> Error {
    const MOTIONS: [&str; 6] = [
        "translation along x",
        "translation along y",
        "translation along z",
        "rotation about x",
        "rotation about y",
        "rotation about z",
    ];
    // The dense solve, whose order among the degenerate free motions the messages in
    // tests/bad_inputs/ were written from.
    let modes = linear.modes_with(&linear.stiffness, &linear.damping);
    let Some((_, _, shape)) = modes.first() else {
        return Error::field(
            path,
            "mounts",
            "the engine and receiver have no static equilibrium",
        );
    };
    let shares = decoupling::kinetic_energy_shares(linear, shape).bodies();
    let dominant = (0..shares.len())
        .max_by(|&a, &b| shares[a].total_cmp(&shares[b]))
        .unwrap_or(0);
    let motion = MOTIONS[dominant % 6];
    if dominant >= 6 {
        Error::field(
            path,
            "receiver.body.ground",
            format!(
                "the receiver has no static equilibrium: its {motion} is free; add ground springs that hold it"
            ),
        )
    } else {
        Error::field(
            path,
            "mounts",
            format!(
                "the engine has no static equilibrium: its {motion} is free; add mounts or lateral stiffness that hold it"
            ),
        )
    }
}

/// The types most programs need.
pub mod prelude {
    pub use crate::material::Material;
    pub use crate::mount::{LumpedChain, LumpingRule, Mount, MountLumping, SegmentLumping};
    pub use crate::tmm::{
        propagation_constant, stop_bands, transmissibility, Damping, EndCondition, PeriodicCell,
        Segment, StopBand, TransferMatrix, TransmissibilityKind,
    };
}
