//! mountsim: periodic engine mounts as mechanical filters.
//!
//! A mount made of repeating cells (aluminium/rubber, or aluminium of two diameters) passes
//! longitudinal waves only in pass bands and attenuates them in stop bands. mountsim builds
//! the transfer matrices of segments and cells ([`tmm`]), finds the propagation constant
//! and the stop bands, computes the transmissibility of finite mounts, and derives lumped
//! mass-spring chains ([`mount`]) accurate up to a chosen frequency. The conventions and
//! equations are those of the project's PHYSICS.md; each module's documentation carries the
//! equations it implements.
//!
//! The layers, bottom up: [`material`], [`tmm`] and [`mount`] are pure physics (no I/O);
//! [`scene`] reads files into checked types; [`cli`] and [`plot`] sit on top.

pub mod cli;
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
    let (body_dt, chain_dt) = linear.stable_steps();
    if model.time.dt_s > body_dt {
        return Err(Error::field(
            path,
            "time.dt_s",
            format!(
                "{} s is above the stable step of the bodies on their mounts, {:.4e} s",
                model.time.dt_s, body_dt
            ),
        ));
    }
    let h = model.time.dt_s / model.time.chain_substeps as f64;
    if h > chain_dt {
        return Err(Error::field(
            path,
            "time.chain_substep_max_s",
            format!(
                "the chain step {h:.4e} s is above the stable step of the stiffest mount chain, {chain_dt:.4e} s"
            ),
        ));
    }
    Ok((model, text))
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
