//! Outputs of a run: the [`Recorder`] trait the simulation's driver loop feeds, and its
//! implementations (MCAP files, the Rerun viewer, CSV and Parquet tables, WAV audio, the
//! metrics).
//!
//! The loop decimates to the recording rate and calls [`Recorder::record`] with one
//! [`Sample`] per recorded instant; recorders never see the integrator's steps. Every
//! recorder is finished exactly once, with the run's [`RunOutcome`], also when the run fails
//! or is interrupted, so that what it wrote up to then stays valid.

pub mod columnar;
pub mod geometry;
pub mod mcap;
#[cfg(feature = "rerun")]
pub mod rerun;
#[cfg(feature = "rerun")]
mod rrd_file;
pub mod wav;

use serde::Serialize;

use crate::error::Result;
use crate::mount::ContactSide;

/// The state of a rigid body at one instant, world frame, SI units.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct BodySample {
    /// Position of the body's frame origin, m.
    pub position_m: [f64; 3],
    /// Orientation quaternion `[x, y, z, w]`.
    pub orientation_xyzw: [f64; 4],
    /// Velocity of the centre of mass, m/s.
    pub linear_velocity_m_s: [f64; 3],
    /// Angular velocity, rad/s.
    pub angular_velocity_rad_s: [f64; 3],
    /// Acceleration of the centre of mass, m/s^2.
    pub linear_acceleration_m_s2: [f64; 3],
    /// Angular acceleration, rad/s^2.
    pub angular_acceleration_rad_s2: [f64; 3],
}

/// What one mount passes to the receiver at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct MountSample {
    /// Receiver acceleration at the mount's bottom point along the mount axis (the
    /// transmitted acceleration), m/s^2.
    pub transmitted_acceleration_m_s2: f64,
    /// Force in the mount's bottom spring (compression positive, static preload included), N.
    pub bottom_force_n: f64,
    /// The snubber's contact force along the compression (positive resists compression, the
    /// compression stop; negative the rebound stop; zero while open), N, held over the body
    /// step that starts at this instant; `None` for a mount without a snubber (then left out
    /// of serialised samples, such as the MCAP messages).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub snubber_force_n: Option<f64>,
}

/// One recorded instant.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Simulated time, s.
    pub time_s: f64,
    /// Crank angle theta, rad.
    pub crank_angle_rad: f64,
    /// Crank speed, rpm.
    pub rpm: f64,
    /// The engine block.
    pub engine: BodySample,
    /// The receiver, unless it is fixed.
    pub receiver: Option<BodySample>,
    /// One entry per mount, in the scene's order.
    pub mounts: &'a [MountSample],
    /// Each rotor's force on the engine, N, world frame, in the scene's order.
    pub rotor_forces_n: &'a [[f64; 3]],
    /// Each mount's chain node displacements along its axis from the unloaded state, m.
    pub node_displacements_m: &'a [Vec<f64>],
}

/// Whether a snubber contact begins or ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactPhase {
    /// The stop closes.
    Engage,
    /// The stop opens again.
    Release,
}

impl ContactPhase {
    /// The phase's name in reports: `engage` or `release`.
    pub fn name(self) -> &'static str {
        match self {
            ContactPhase::Engage => "engage",
            ContactPhase::Release => "release",
        }
    }
}

/// A snubber contact event: a stop of a mount closing or opening (docs/physics.md,
/// section 12). Events are not decimated: every one reaches the recorders.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactEvent {
    /// When the compression crossed the gap (interpolated between two steps), s.
    pub time_s: f64,
    /// The mount's index in the scene.
    pub mount: usize,
    /// Which stop.
    pub side: ContactSide,
    /// Engagement or release.
    pub phase: ContactPhase,
    /// The penetration rate at the event, m/s: the closing speed (positive) at engagement,
    /// the opening speed (negative) at release.
    pub penetration_rate_m_s: f64,
    /// The largest contact force of the contact, N; at release only.
    pub peak_force_n: Option<f64>,
    /// How long the stop was closed, s; at release only.
    pub duration_s: Option<f64>,
}

/// The lumped chain of one mount, for metadata.
#[derive(Debug, Clone, Serialize)]
pub struct ChainInfo {
    /// The mount's name in the scene.
    pub mount: String,
    /// Element counts per cell segment ("rigid" or a number).
    pub element_counts: Vec<String>,
    /// Node masses, kg, engine side first.
    pub node_masses_kg: Vec<f64>,
    /// Spring stiffnesses, N/m.
    pub stiffness_n_m: Vec<f64>,
    /// Dashpots, N s/m.
    pub dashpots_n_s_m: Vec<f64>,
}

/// What a recorder learns before the first sample.
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// The scene file's path as given.
    pub scene_path: String,
    /// The scene file's text as given.
    pub scene_text: String,
    /// Mount names, in order.
    pub mount_names: Vec<String>,
    /// Rotor names, in order.
    pub rotor_names: Vec<String>,
    /// Whether the receiver is a body (else fixed).
    pub receiver_is_body: bool,
    /// Whether each mount has a snubber, in order.
    pub mount_snubbers: Vec<bool>,
    /// Each mount's chain.
    pub chains: Vec<ChainInfo>,
    /// The recording rate, Hz.
    pub record_rate_hz: f64,
    /// The simulated duration, s.
    pub duration_s: f64,
    /// mountsim's version.
    pub version: String,
}

/// How a run ended.
#[derive(Debug, Clone)]
pub enum RunOutcome {
    /// It ran to the end; the summary metrics as JSON.
    Completed {
        /// The summary.
        summary: serde_json::Value,
    },
    /// It stopped on an error at `time_s`.
    Failed {
        /// Simulated time, s.
        time_s: f64,
        /// The error.
        message: String,
    },
    /// It was interrupted (SIGINT) at `time_s`.
    Interrupted {
        /// Simulated time, s.
        time_s: f64,
    },
}

/// An observer of a run (the one interface every output implements): started once, fed each recorded sample,
/// finished once.
pub trait Recorder {
    /// Called once before the first sample.
    fn start(&mut self, info: &RunInfo) -> Result<()>;
    /// Called for each recorded instant, in time order.
    fn record(&mut self, sample: &Sample<'_>) -> Result<()>;
    /// Called for each snubber contact event, between `start` and `finish`, in time order
    /// among the events and interleaved with the samples (an event comes before the sample of
    /// the step that found it). Recorders that do not record events keep this default, which
    /// ignores them.
    fn contact(&mut self, event: &ContactEvent) -> Result<()> {
        let _ = event;
        Ok(())
    }
    /// Called once after the last step of a run that completed, before `finish`, with the
    /// run's energy balance. Recorders that do not report it keep this default, which
    /// ignores it.
    fn energy(&mut self, balance: &EnergyBalance) -> Result<()> {
        let _ = balance;
        Ok(())
    }
    /// Called once at the end, however the run ended.
    fn finish(&mut self, outcome: &RunOutcome) -> Result<()>;
}

/// A run's energy balance from its start to its last step (docs/physics.md, section 14):
/// `input_work_j = dissipated_j.total + stored_change_j + residual_j`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct EnergyBalance {
    /// The interval the balance covers, s: from the start to the instant of the last step.
    pub window_s: [f64; 2],
    /// The work the excitation did on the engine block: the rotor forces and the crank
    /// torques' reaction, J.
    pub input_work_j: f64,
    /// The energy dissipated, J.
    pub dissipated_j: Dissipation,
    /// The change of the stored energy: kinetic (bodies and chain nodes), elastic (chain
    /// springs, Maxwell branches, lateral and ground springs, closed stops) and
    /// gravitational, J.
    pub stored_change_j: f64,
    /// What the balance leaves over, `input - dissipated - stored change`: the integrator's
    /// error, J.
    pub residual_j: f64,
    /// The residual relative to the energy the run moved: the largest of the input work, the
    /// dissipated energy, the magnitude of the stored change and the bodies' peak kinetic
    /// energy (0 when all are 0).
    pub relative_residual: f64,
}

/// The energy dissipated during a run, by element, J.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Dissipation {
    /// The mounts' chains: dashpots (the hysteretic damping's equivalent ones included) and
    /// Maxwell branches.
    pub mounts: f64,
    /// The snubbers' contact damping.
    pub snubbers: f64,
    /// The receiver's ground dashpots.
    pub ground: f64,
    /// All of them.
    pub total: f64,
}
