//! The checked model of a scene: the engine block and its rotors, the speed profile, the
//! mounts with their lumped chains, the receiver, gravity and the time settings. Built once
//! from a [`SceneFile`](crate::scene::SceneFile) by [`Model::from_scene`]; everything
//! downstream trusts it.
//!
//! # Geometry
//!
//! Each body has a frame whose axes are the world's in the unloaded reference state, and
//! whose origin sits at `position_m`. A mount runs from its engine point to its receiver
//! point; in the reference state the two are the mount's length apart along its axis, and
//! the chain's unit vector `d` points from the engine side to the receiver side. Chain node
//! displacements are measured along `d` from the unloaded state, so the static preload is
//! part of the solution, not of the geometry.
//!
//! The chain's end nodes move with the bodies they are bolted to: their masses are added to
//! the engine and the receiver as point masses at the attachment points (so both the time
//! domain and the linear model see the same bodies). The interior nodes are the chain's own
//! degrees of freedom.

mod convert;
mod rotor;
mod torque;

use nalgebra::{Matrix3, Unit, Vector3};

pub use rotor::{in_plane_pair, rpm_to_rad_s, Rotor, RotorKind, SpeedProfile};
pub use torque::{LoadStep, MeanTorque, StepShape, Table, Torque, TorqueOrder};

use crate::mount::{LumpedChain, Mount, MountLumping, Snubber};

/// A rigid body's mass properties and reference placement.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Mass, kg, including the chain end nodes bolted to it.
    pub mass_kg: f64,
    /// Inertia about the centre of mass, body frame, kg m^2 (end nodes included).
    pub inertia_kg_m2: Matrix3<f64>,
    /// Centre of mass in the body frame, m (end nodes included).
    pub center_of_mass_m: Vector3<f64>,
    /// World position of the frame origin in the reference state, m.
    pub position_m: Vector3<f64>,
}

impl Body {
    /// The world position of a body-frame point in the reference state.
    pub fn world_point(&self, local_m: &Vector3<f64>) -> Vector3<f64> {
        self.position_m + local_m
    }

    /// The centre of mass in the world, reference state.
    pub fn world_com(&self) -> Vector3<f64> {
        self.position_m + self.center_of_mass_m
    }

    /// The same body with point masses added at body-frame points.
    pub fn with_point_masses(&self, masses: &[(f64, Vector3<f64>)]) -> Body {
        let extra: f64 = masses.iter().map(|(m, _)| m).sum();
        let total = self.mass_kg + extra;
        let com = (self.center_of_mass_m * self.mass_kg
            + masses.iter().map(|(m, p)| p * *m).sum::<Vector3<f64>>())
            / total;
        let steiner =
            |m: f64, r: Vector3<f64>| (Matrix3::identity() * r.dot(&r) - r * r.transpose()) * m;
        let mut inertia = self.inertia_kg_m2 + steiner(self.mass_kg, self.center_of_mass_m - com);
        for (m, p) in masses {
            inertia += steiner(*m, p - com);
        }
        Body {
            mass_kg: total,
            inertia_kg_m2: inertia,
            center_of_mass_m: com,
            position_m: self.position_m,
        }
    }
}

/// One mount placed in the scene.
#[derive(Debug, Clone)]
pub struct MountModel {
    /// Name in reports.
    pub name: String,
    /// Where the mount came from: its file's stem, or "inline".
    pub source: String,
    /// The mount.
    pub mount: Mount,
    /// Its lumping.
    pub lumping: MountLumping,
    /// Its lumped chain (node 0 at the engine).
    pub chain: LumpedChain,
    /// Dashpot beside each spring, `eta k / omega_ref`, N s/m.
    pub dashpots_n_s_m: Vec<f64>,
    /// Engine attachment, engine frame, m.
    pub engine_point_m: Vector3<f64>,
    /// Receiver attachment, receiver frame (world if the receiver is fixed), m.
    pub receiver_point_m: Vector3<f64>,
    /// Unit vector from the engine side to the receiver side, world.
    pub direction: Unit<Vector3<f64>>,
    /// Shear stiffness normal to the axis, N/m.
    pub lateral_stiffness_n_m: f64,
    /// Reference frequency of the viscous damping, Hz.
    pub damping_reference_hz: f64,
    /// Its travel limiter, if it has one.
    pub snubber: Option<Snubber>,
}

impl MountModel {
    /// Number of interior chain nodes (the chain's own degrees of freedom).
    pub fn interior_nodes(&self) -> usize {
        self.chain.node_masses_kg().len() - 2
    }

    /// The lateral springs' force on the engine point, N, when the engine point has moved by
    /// `delta_m` relative to the receiver point (world): the part of `delta_m` normal to `d`,
    /// times the lateral stiffness, against it.
    pub fn lateral_force_n(&self, delta_m: &Vector3<f64>) -> Vector3<f64> {
        let d = self.direction.into_inner();
        -(delta_m - d * delta_m.dot(&d)) * self.lateral_stiffness_n_m
    }
}

/// A ground spring of the receiver.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundSpring {
    /// Receiver-frame point, m.
    pub point_m: Vector3<f64>,
    /// Stiffness along world x, y, z, N/m.
    pub stiffness_n_m: Vector3<f64>,
    /// Dashpots along world x, y, z, N s/m.
    pub damping_n_s_m: Vector3<f64>,
}

impl GroundSpring {
    /// Its force on the receiver, N, with the receiver point displaced by `delta_m` from its
    /// reference and moving at `velocity_m_s` (world).
    pub fn force_n(&self, delta_m: &Vector3<f64>, velocity_m_s: &Vector3<f64>) -> Vector3<f64> {
        -delta_m.component_mul(&self.stiffness_n_m)
            - velocity_m_s.component_mul(&self.damping_n_s_m)
    }
}

/// The receiver.
#[derive(Debug, Clone, PartialEq)]
pub enum Receiver {
    /// Fixed to the ground.
    Fixed,
    /// A rigid body on ground springs.
    Body {
        /// Mass properties (end nodes included).
        body: Body,
        /// Ground springs.
        ground: Vec<GroundSpring>,
    },
}

/// Time settings, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSettings {
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Body step, s.
    pub dt_s: f64,
    /// Chain sub-steps per body step (chain step `dt_s / chain_substeps`).
    pub chain_substeps: usize,
    /// Recording rate, Hz (`1 / (dt_s * record_every)`).
    pub record_rate_hz: f64,
    /// Body steps per recorded sample.
    pub record_every: usize,
    /// Start of the metric window, s.
    pub metrics_from_s: f64,
    /// The scene's shortened duration for tests, s, and its window start.
    pub test_window_s: Option<(f64, f64)>,
    /// The event window of a transient, `(from_s, to_s)`, over which the transient metrics
    /// are taken (None: the scene reports none).
    pub event_window_s: Option<(f64, f64)>,
}

/// The checked model of a scene.
#[derive(Debug, Clone)]
pub struct Model {
    /// The scene's description.
    pub description: String,
    /// The engine block (end nodes included).
    pub engine: Body,
    /// The rotors.
    pub rotors: Vec<Rotor>,
    /// The crank torques, whose reactions act on the engine block.
    pub torques: Vec<Torque>,
    /// The crank speed profile.
    pub speed: SpeedProfile,
    /// The mounts.
    pub mounts: Vec<MountModel>,
    /// The receiver.
    pub receiver: Receiver,
    /// Gravity, world, m/s^2.
    pub gravity_m_s2: Vector3<f64>,
    /// Time settings.
    pub time: TimeSettings,
    /// Legal but suspicious inputs, for stderr and the JSON summary.
    pub warnings: Vec<String>,
}

/// A mount name that is not one of the scene's ([`Model::mount_index`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("no mount named \"{name}\" (the scene's mounts: {})", .mounts.join(", "))]
pub struct UnknownMount {
    /// The name asked for.
    pub name: String,
    /// The scene's mounts, in order.
    pub mounts: Vec<String>,
}

impl Model {
    /// The index of the mount named `name`.
    pub fn mount_index(&self, name: &str) -> std::result::Result<usize, UnknownMount> {
        self.mounts
            .iter()
            .position(|m| m.name == name)
            .ok_or_else(|| UnknownMount {
                name: name.to_string(),
                mounts: self.mounts.iter().map(|m| m.name.clone()).collect(),
            })
    }

    /// The highest excitation frequency anywhere in the run, Hz.
    pub fn max_excitation_hz(&self) -> f64 {
        max_excitation_hz(&self.rotors, &self.torques, &self.speed)
    }

    /// The reaction of every crank torque on the block, engine frame, N m, at time `t_s`,
    /// crank angle `theta_rad` and crank speed `omega_rad_s`.
    pub fn engine_torque_n_m(&self, t_s: f64, theta_rad: f64, omega_rad_s: f64) -> Vector3<f64> {
        let rpm = omega_rad_s * 60.0 / std::f64::consts::TAU;
        self.torques
            .iter()
            .map(|q| q.block_moment_n_m(t_s, theta_rad, rpm))
            .sum()
    }

    /// The mean crank torques' reaction on the block at the start of the run (time 0, the
    /// speed there), engine frame, N m: the static equilibrium carries it.
    pub fn static_engine_torque_n_m(&self) -> Vector3<f64> {
        let (_, omega, _) = self.speed.state(0.0);
        let rpm = omega * 60.0 / std::f64::consts::TAU;
        self.torques
            .iter()
            .map(|q| q.mean_block_moment_n_m(0.0, rpm))
            .sum()
    }

    /// The same model over a different duration and metric window start (both checked by
    /// the caller to be positive and ordered).
    pub fn with_duration(&self, duration_s: f64, metrics_from_s: f64) -> Model {
        let mut m = self.clone();
        m.time.duration_s = duration_s;
        m.time.metrics_from_s = metrics_from_s;
        m
    }

    /// The receiver point of a mount in the world, reference state.
    pub fn receiver_world_point(&self, mount: &MountModel) -> Vector3<f64> {
        match &self.receiver {
            Receiver::Fixed => mount.receiver_point_m,
            Receiver::Body { body, .. } => body.world_point(&mount.receiver_point_m),
        }
    }

    /// The distinct orders of the rotors and the torques, ascending.
    pub fn orders(&self) -> Vec<f64> {
        let mut orders: Vec<f64> = self
            .rotors
            .iter()
            .map(|r| r.order)
            .chain(
                self.torques
                    .iter()
                    .flat_map(|t| t.orders.iter().map(|o| o.order)),
            )
            .collect();
        orders.sort_by(f64::total_cmp);
        orders.dedup();
        orders
    }
}

/// The highest excitation frequency of rotors and torques over a speed profile, Hz.
pub(crate) fn max_excitation_hz(rotors: &[Rotor], torques: &[Torque], speed: &SpeedProfile) -> f64 {
    let max_order = rotors
        .iter()
        .map(|r| r.order)
        .chain(
            torques
                .iter()
                .flat_map(|t| t.orders.iter().map(|o| o.order)),
        )
        .fold(0.0, f64::max);
    max_order * speed.max_omega_rad_s() / std::f64::consts::TAU
}
