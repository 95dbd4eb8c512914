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
//! - [`mount`]: mounts of cells and the lumped chains derived from them (pure physics);
//! - [`disorder`]: randomly perturbed mounts and the localisation factor;
//! - [`scene`]: the file formats (mount files, scene files), parsed into checked types;
//! - [`model`]: the checked model of a scene (bodies, mounts, rotors, time settings);
//! - [`linear`]: its matrices, static equilibrium, steady state and modes;
//! - [`sim`]: the time loop (rapier for the bodies, own sub-steps for the chains);
//! - [`record`]: the [`record::Recorder`] trait and the MCAP and Rerun recorders;
//! - [`metrics`]: what a run reports (RMS, peaks, orders, bands);
//! - [`study`]: comparisons and regression baselines;
//! - [`design`]: design studies (spec, candidates, objectives, search, explanation);
//! - [`plot`]: the figures;
//! - [`cli`]: the command line, one file per subcommand;
//! - [`fuzz_entry`]: the entry points of the fuzz targets;
//! - [`error`]: the error type, which names the file, the field and the reason.

pub mod cli;
pub mod design;
pub mod disorder;
pub mod error;
pub mod fuzz_entry;
pub mod linear;
pub mod material;
pub mod metrics;
pub mod model;
pub mod mount;
pub mod plot;
pub mod record;
pub mod scene;
pub mod sim;
pub mod study;
pub mod tmm;

pub use error::{Error, Result};

use std::path::Path;

/// Reads a scene file and converts it into the checked model, including the check that its
/// time steps are stable for the explicit integrators (the message gives the largest stable
/// value). Returns the model and the file's text as given.
pub fn load_scene(path: &Path) -> Result<(model::Model, String)> {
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
    Ok((model, text))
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
    let modes = linear.modes();
    let Some((_, _, shape)) = modes.first() else {
        return Error::field(
            path,
            "mounts",
            "the engine and receiver have no static equilibrium",
        );
    };
    let weight = |i: usize| shape[i] * shape[i] * linear.mass[(i, i)];
    let dominant = (0..linear.dofs.bodies())
        .max_by(|&a, &b| weight(a).total_cmp(&weight(b)))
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
