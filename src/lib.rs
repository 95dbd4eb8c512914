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
pub mod material;
pub mod mount;
pub mod plot;
pub mod scene;
pub mod tmm;

pub use error::{Error, Result};

/// The types most programs need.
pub mod prelude {
    pub use crate::material::Material;
    pub use crate::mount::{LumpedChain, LumpingRule, Mount, MountLumping, SegmentLumping};
    pub use crate::tmm::{
        propagation_constant, stop_bands, transmissibility, Damping, EndCondition, PeriodicCell,
        Segment, StopBand, TransferMatrix, TransmissibilityKind,
    };
}
