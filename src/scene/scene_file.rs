//! The scene file: the engine, its rotors and speed, four (or any number of) mounts, the
//! receiver and the time settings, as plain serde structs. [`crate::model::Model`] is the
//! checked form; `TryFrom` lives there.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::MountFile;

/// A scene as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Free text: what the scene shows and which figure of the paper it follows.
    #[serde(default)]
    pub description: String,
    /// The engine block.
    pub engine: BodySpec,
    /// The unbalanced rotors (or a harmonic shaker) driving the engine.
    #[serde(default)]
    pub rotors: Vec<RotorSpec>,
    /// Crank torques about axes (gas and inertia torque orders, mean drive torque), whose
    /// reactions act on the engine block.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub torques: Vec<TorqueSpec>,
    /// The crank speed against time.
    pub speed: SpeedSpec,
    /// Crank angle at t = 0, degrees. Default 0.
    #[serde(default)]
    pub initial_crank_angle_deg: f64,
    /// The mounts between the engine and the receiver.
    pub mounts: Vec<MountPlacementSpec>,
    /// The receiver (car body side).
    pub receiver: ReceiverSpec,
    /// Gravity, m/s^2, world frame. Default `[0, 0, -9.81]`.
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: [f64; 3],
    /// Time settings.
    pub time: TimeSpec,
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

/// A rigid body as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Inertia about the centre of mass, in the body frame.
    pub inertia: InertiaSpec,
    /// Centre of mass in the body frame, m. Default the frame origin.
    #[serde(default)]
    pub center_of_mass_m: [f64; 3],
    /// World position of the body frame's origin in the unloaded reference state, m (the
    /// frame's axes are the world's). Default the world origin.
    #[serde(default)]
    pub position_m: [f64; 3],
    /// Named points in the body frame, m: mount attachments and the like.
    #[serde(default)]
    pub points_m: BTreeMap<String, [f64; 3]>,
    /// Ground springs (receiver only): each anchors a body point to the ground.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ground: Vec<GroundSpec>,
}

/// An inertia tensor, or a uniform box whose tensor follows from the mass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum InertiaSpec {
    /// A uniform box of these edge lengths (x, y, z), m.
    UniformBox {
        /// Edge lengths, m.
        size_m: [f64; 3],
    },
    /// A full symmetric tensor about the centre of mass, kg m^2.
    Tensor {
        /// Rows of the tensor, kg m^2.
        kg_m2: [[f64; 3]; 3],
    },
}

/// A ground spring at a receiver point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundSpec {
    /// The point in the receiver frame, m.
    pub point_m: [f64; 3],
    /// Stiffness along world x, y, z, N/m.
    pub stiffness_n_m: [f64; 3],
    /// Dashpots along world x, y, z, N s/m. Default none.
    #[serde(default)]
    pub damping_n_s_m: [f64; 3],
}

/// One rotor (or shaker) as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorSpec {
    /// A name for reports. Default `rotor<i>`.
    #[serde(default)]
    pub name: String,
    /// `rotating`, `reciprocating` or `harmonic` (a force of fixed amplitude at
    /// `order` times the crank frequency, for shaker scenes).
    #[serde(rename = "type")]
    pub kind: String,
    /// Unbalance U, kg m (rotating and reciprocating).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unbalance_kg_m: Option<f64>,
    /// Force amplitude, N (harmonic only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_n: Option<f64>,
    /// Order n: multiples of the crank speed.
    pub order: f64,
    /// Phase phi, degrees. Default 0.
    #[serde(default)]
    pub phase_deg: f64,
    /// Rotation axis (rotating only), engine frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<[f64; 3]>,
    /// Force direction (reciprocating and harmonic), engine frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f64; 3]>,
    /// Point of action in the engine frame, m. Default the frame origin.
    #[serde(default)]
    pub point_m: [f64; 3],
}

/// A crank torque about an axis, as written: `T(t) = T_mean + sum_n A_n cos(n theta + phi_n)`;
/// the block feels `-T(t)` about the axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueSpec {
    /// A name for reports. Default `torque<i>`.
    #[serde(default)]
    pub name: String,
    /// The torque's axis (right-handed), engine frame.
    pub axis: [f64; 3],
    /// The mean crank torque (the drive torque). Default none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<MeanTorqueSpec>,
    /// The harmonic orders.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub orders: Vec<TorqueOrderSpec>,
    /// When the entry acts (a gas torque that fires from a stated rpm, or stops at a fuel
    /// cut). Default: throughout the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub active: Option<TorqueActiveSpec>,
    /// A load step (tip-in, tip-out) that scales the whole entry, mean and orders, as the
    /// gas torque of a cycle of fixed shape scales with its indicated mean pressure.
    /// Default: no step (factor 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_step: Option<LoadStepSpec>,
}

/// When a torque entry acts: from a start (an instant, or the first instant the crank
/// reaches a speed) until an end (likewise). Give at least one field, and at most one of
/// each pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueActiveSpec {
    /// The entry acts from the first instant the crank speed is at or above this, rpm
    /// (firing from a stated speed on a key-on).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_rpm: Option<f64>,
    /// The entry acts from this instant, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_s: Option<f64>,
    /// The entry stops at the first instant the crank speed is at or above this, rpm (the
    /// starter's compression torque while cranking).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until_rpm: Option<f64>,
    /// The entry stops at this instant, s (the fuel cut of a key-off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until_s: Option<f64>,
}

/// A load step: the factor on a torque entry goes from `from_factor` to `to_factor` over
/// `rise_time_s` from `start_s`, with the given shape; constant before and after.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadStepSpec {
    /// Start of the step, s.
    pub start_s: f64,
    /// Its duration from the old to the new load (0 to 100 %), s; positive.
    pub rise_time_s: f64,
    /// The factor before the step.
    pub from_factor: f64,
    /// The factor after the step.
    pub to_factor: f64,
    /// `linear` (a ramp) or `cosine` (a half cosine, zero slope at both ends: 10 to 90 %
    /// in 0.590 of the rise time). Default `cosine`.
    #[serde(default)]
    pub shape: StepShapeSpec,
}

/// The shape of a load step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepShapeSpec {
    /// A linear ramp.
    Linear,
    /// A half cosine, `(1 - cos(pi u)) / 2` over the rise time.
    #[default]
    Cosine,
}

/// A mean crank torque: constant, against rpm, or against time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum MeanTorqueSpec {
    /// A constant torque, N m.
    ConstantNM(f64),
    /// `[rpm, N m]` rows, rpm strictly increasing; constant outside.
    RpmTable(Vec<[f64; 2]>),
    /// `[time_s, N m]` rows, times strictly increasing; constant outside.
    TimeTable(Vec<[f64; 2]>),
}

/// One harmonic order of a crank torque: a constant amplitude and phase, or a table of them
/// against rpm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueOrderSpec {
    /// The order n: multiples of the crank speed.
    pub order: f64,
    /// A constant amplitude, N m. Give this or `rpm_table`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_n_m: Option<f64>,
    /// The phase of a constant amplitude, degrees. Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_deg: Option<f64>,
    /// `[rpm, amplitude N m, phase deg]` rows, rpm strictly increasing; constant outside.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpm_table: Option<Vec<[f64; 3]>>,
}

/// The crank speed against time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum SpeedSpec {
    /// A constant speed, rpm.
    ConstantRpm(f64),
    /// A linear run-up (or run-down) between two speeds, constant before and after.
    RunUp {
        /// Speed before `start_s`, rpm.
        start_rpm: f64,
        /// Speed after `end_s`, rpm.
        end_rpm: f64,
        /// Start of the ramp, s.
        start_s: f64,
        /// End of the ramp, s.
        end_s: f64,
    },
    /// A piecewise-linear table of `[time_s, rpm]`, times strictly increasing; constant
    /// outside it.
    Table(Vec<[f64; 2]>),
}

/// One mount placed between the engine and the receiver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountPlacementSpec {
    /// The mount's name in reports.
    pub name: String,
    /// The engine attachment: a name from `engine.points_m`.
    pub engine_point: String,
    /// The receiver attachment: a name from `receiver`'s `points_m`.
    pub receiver_point: String,
    /// The mount's axis (either sense), world frame. The attachment points must lie on it,
    /// the mount's length apart.
    pub axis: [f64; 3],
    /// A mount file, relative to the scene's folder. Give this or `mount`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mount_file: Option<String>,
    /// The mount inline. Give this or `mount_file`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mount: Option<MountFile>,
    /// How the mount is lumped.
    pub lumping: LumpingSpec,
    /// Shear stiffness between the two attachment points normal to the axis, N/m.
    pub lateral_stiffness_n_m: f64,
    /// Reference frequency of the viscous damping model, `c = eta k / omega_ref`, Hz.
    pub damping_reference_hz: f64,
    /// A travel limiter between the two attachment points along the axis. Default none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub snubber: Option<SnubberSpec>,
}

/// A travel limiter (snubber) as written: stops that close when the mount's compression from
/// its working point (the static balance a run starts from) leaves a gap, with a
/// Hunt-Crossley contact law `F = k delta (1 + alpha d(delta)/dt)` (docs/physics.md,
/// section 12).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SnubberSpec {
    /// Free travel in compression from the static balance, m (>= 0). Default: no compression
    /// stop.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compression_gap_m: Option<f64>,
    /// Free travel in rebound (extension) from the static balance, m (>= 0). Default: no
    /// rebound stop.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rebound_gap_m: Option<f64>,
    /// Contact stiffness `k`, N/m (> 0).
    pub contact_stiffness_n_m: f64,
    /// Hunt-Crossley damping `alpha`, s/m (>= 0); the restitution at impact speed `v` is
    /// about `1 - 2 alpha v / 3`. Default 0 (elastic).
    #[serde(default)]
    pub hunt_crossley_damping_s_m: f64,
}

/// The lumping of a mount: automatic for `f_max_hz`, or explicit counts per segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LumpingSpec {
    /// Choose the counts for this f_max, Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_max_hz: Option<f64>,
    /// Explicit counts for the cell's segments: a number of elements or `"rigid"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell: Option<Vec<LumpEntry>>,
    /// Explicit counts for the engine-end segments.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub engine_end: Vec<LumpEntry>,
    /// Explicit counts for the receiver-end segments.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub receiver_end: Vec<LumpEntry>,
}

/// An element count, or the word `"rigid"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum LumpEntry {
    /// A number of equal elements.
    Count(usize),
    /// `"rigid"`.
    Word(String),
}

/// The receiver: fixed to the ground, or a rigid body on ground springs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum ReceiverSpec {
    /// Fixed: the attachment points are world points.
    Fixed {
        /// Named world points, m.
        points_m: BTreeMap<String, [f64; 3]>,
    },
    /// A rigid body.
    Body(BodySpec),
}

/// Time settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Step of the rigid-body integrator, s. Default 2e-5.
    #[serde(default = "default_dt")]
    pub dt_s: f64,
    /// Largest step of the mounts' chains (sub-stepped inside a body step), s. Default 2e-5.
    #[serde(default = "default_dt")]
    pub chain_substep_max_s: f64,
    /// Recording rate, Hz. Default 10,000.
    #[serde(default = "default_rate")]
    pub record_rate_hz: f64,
    /// Start of the metric window, s. Default 1.
    #[serde(default = "default_metrics_from")]
    pub metrics_from_s: f64,
    /// The event window of a transient, `[from_s, to_s]`: the transient metrics (peaks,
    /// running RMS, roll and mount deflections) are taken over it and reported beside the
    /// steady ones. Default none: no transient metrics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub event_window_s: Option<[f64; 2]>,
    /// A shorter duration the integration tests use, s (and the metric window start they
    /// use with it, `test_metrics_from_s`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_duration_s: Option<f64>,
    /// The metric window start for `test_duration_s`, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_metrics_from_s: Option<f64>,
}

fn default_dt() -> f64 {
    2.0e-5
}

fn default_rate() -> f64 {
    10_000.0
}

fn default_metrics_from() -> f64 {
    1.0
}
