//! The time loop: the engine and the receiver are rapier3d (f64) rigid bodies; each mount's
//! lumped chain is integrated by mountsim's own symplectic Euler in sub-steps.
//!
//! # Why this design
//!
//! Measurements on the standard scene, when this module was written, compared three
//! designs: every chain node a rapier body (exact but unstable above dt ~9e-5, ~14 us per
//! step); rapier's implicit springs (they lose 2-20 % amplitude at 300-1000 Hz: numerical
//! damping that would fake isolation); and this one, rapier for the two rigid bodies with
//! each chain integrated explicitly and coupled through its end forces, which is as exact as
//! the first at a fraction of the cost. rapier integrates the bodies with one solver
//! iteration (`num_solver_iterations = 1`, since more sub-steps with forces held fixed would
//! break symplectic Euler), sleeping off, and no colliders: our forces are the only ones.
//!
//! # One step (of `dt`)
//!
//! 1. *Kinematics.* From each body's pose and velocity, the attachment points' displacement
//!    from the reference and velocity, world frame.
//! 2. *Chains.* Each chain is advanced over the step in `chain_substeps` symplectic-Euler
//!    sub-steps centred on the step's instant, its end nodes following the attachments
//!    linearly (`u + tau v`, `|tau| <= (chain_substeps - 1) h / 2`); the average compression
//!    of its end springs is the force it puts on the bodies, along `d`, at that instant.
//! 3. *Body forces.* Lateral springs, ground springs and dashpots, and the rotor forces at
//!    the crank state of this instant, and each snubber's contact force on the relative
//!    axial displacement of its attachment points ([`SnubberState`]), are added with `reset_forces`/`reset_torques` then
//!    `add_force_at_point` (rapier never clears user forces by itself); the crank torques'
//!    reaction on the block joins the engine's moment.
//! 4. *Accelerations.* The true rigid-body accelerations follow from the same forces:
//!    `a = F/m + g`, `alpha = I^-1 (tau - omega x I omega)`, and at a point
//!    `a_P = a + alpha x r + omega x (omega x r)`. They are what the metrics use.
//! 5. *Record* (every `record_every` steps), *step rapier*, *check* every body and chain node
//!    for non-finite values or motions beyond a physical bound.
//!
//! With `chain_substeps = 1` the whole system is one symplectic-Euler step.

mod chain;
mod contact;
mod energy;

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::{DVector, UnitQuaternion, Vector3};
use rapier3d_f64::prelude::*;

pub use chain::{ChainState, EndForces};
pub use contact::SnubberState;
use energy::{EnergyAccount, Totals};

use crate::error::{Error, Result};
use crate::linear::{BodyRest, LinearModel, RestState};
use crate::model::{Body, Model, Receiver};
use crate::record::{
    BodySample, ChainInfo, ContactEvent, EnergyBalance, MountSample, Recorder, RunInfo, RunOutcome,
    Sample,
};

/// glam (rapier's math) from nalgebra. The only place the two meet.
fn to_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// nalgebra from glam.
fn to_na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// Largest displacement of a body from its reference before the run is declared unstable, m.
const BODY_BOUND_M: f64 = 1.0;

/// One body's forces for a step, accumulated about its centre of mass.
#[derive(Debug, Clone, Copy, Default)]
struct Wrench {
    force: Vector3<f64>,
    torque: Vector3<f64>,
}

/// Options of a run.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Set from another thread (SIGINT) to stop the run; recorders are finished as
    /// interrupted.
    pub interrupt: Option<&'a AtomicBool>,
    /// Called with the simulated time now and then (every ~1 % of the run).
    pub progress: Option<&'a (dyn Fn(f64) + Sync)>,
    /// Pass the chain node displacements to the recorders.
    pub node_displacements: bool,
    /// The scene file's path and text, for the recorders' metadata.
    pub scene_path: String,
    /// The scene text.
    pub scene_text: String,
}

/// The state of a run: rapier's world and the chains.
pub struct Simulation<'m> {
    model: &'m Model,
    pipeline: PhysicsPipeline,
    params: IntegrationParameters,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    engine: RigidBodyHandle,
    receiver: Option<RigidBodyHandle>,
    chains: Vec<ChainState>,
    /// The snubbers of the mounts that have one.
    snubbers: Vec<SnubberState>,
    /// Reference (unloaded) world positions of each mount's top and bottom points.
    references: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Each mount's receiver point at the start of the step (a buffer reused every step).
    bottom_points: Vec<Vector3<f64>>,
    step_index: u64,
    last: StepOutputs,
    /// The energy balance's running sums (docs/physics.md, section 14).
    energy: EnergyAccount,
}

/// What one step computed, for the recorders and tests.
#[derive(Debug, Clone, Default)]
pub struct StepOutputs {
    /// Time at the start of the step, s.
    pub time_s: f64,
    /// Crank angle, rad, speed, rpm.
    pub crank_angle_rad: f64,
    /// Crank speed, rpm.
    pub rpm: f64,
    /// Engine state.
    pub engine: BodySample,
    /// Receiver state, if a body.
    pub receiver: Option<BodySample>,
    /// Per-mount outputs.
    pub mounts: Vec<MountSample>,
    /// Per-rotor force, world, N.
    pub rotor_forces_n: Vec<[f64; 3]>,
    /// The snubber contact events found by the step, in time order.
    pub contacts: Vec<ContactEvent>,
}

impl<'m> Simulation<'m> {
    /// Builds rapier's world at the static equilibrium of `model` (assembling its linear
    /// model: a caller that has a [`crate::CheckedScene`] starts from its equilibrium with
    /// [`Simulation::at_rest`] instead).
    pub fn new(model: &'m Model) -> Result<Self> {
        let linear = LinearModel::assemble(model);
        let q = linear.static_equilibrium()?;
        Ok(Self::at_state(model, &linear, &q))
    }

    /// Builds rapier's world with the linear-model displacement `q` from the reference (all
    /// velocities zero).
    pub fn at_state(model: &'m Model, linear: &LinearModel, q: &DVector<f64>) -> Self {
        Self::at_rest(model, &RestState::from_linear(model, linear, q))
    }

    /// Builds rapier's world at the state `rest` (all velocities zero).
    pub fn at_rest(model: &'m Model, rest: &RestState) -> Self {
        let mut bodies = RigidBodySet::new();
        let colliders = ColliderSet::new();
        let mut insert = |b: &Body, pose: &BodyRest| {
            let x = pose.displacement_m;
            let rotation = pose.rotation;
            // The frame origin moves with the centre of mass and turns about it.
            let origin = b.world_com() + x - rotation * b.center_of_mass_m;
            let mp = MassProperties::with_inertia_matrix(
                to_glam(&b.center_of_mass_m),
                b.mass_kg,
                Matrix::from_cols_array(&[
                    b.inertia_kg_m2[(0, 0)],
                    b.inertia_kg_m2[(1, 0)],
                    b.inertia_kg_m2[(2, 0)],
                    b.inertia_kg_m2[(0, 1)],
                    b.inertia_kg_m2[(1, 1)],
                    b.inertia_kg_m2[(2, 1)],
                    b.inertia_kg_m2[(0, 2)],
                    b.inertia_kg_m2[(1, 2)],
                    b.inertia_kg_m2[(2, 2)],
                ]),
            );
            let q = rotation.quaternion();
            let body = RigidBodyBuilder::dynamic()
                .pose(Pose::from_parts(
                    to_glam(&origin),
                    Rotation::from_xyzw(q.i, q.j, q.k, q.w),
                ))
                .additional_mass_properties(mp)
                .can_sleep(false)
                .allow_fast_rotation(true)
                .build();
            bodies.insert(body)
        };
        let engine = insert(&model.engine, &rest.engine);
        let receiver = match (&model.receiver, &rest.receiver) {
            (Receiver::Body { body, .. }, Some(pose)) => Some(insert(body, pose)),
            _ => None,
        };
        for h in [Some(engine), receiver].into_iter().flatten() {
            if let Some(b) = bodies.get_mut(h) {
                b.recompute_mass_properties_from_colliders(&colliders);
            }
        }
        let mut chains = Vec::new();
        let mut references = Vec::new();
        for (m, u) in model.mounts.iter().zip(&rest.chains_m) {
            let u = u.clone();
            chains.push(ChainState::new(m, u, model.gravity_m_s2.dot(&m.direction)));
            references.push((
                model.engine.world_point(&m.engine_point_m),
                model.receiver_world_point(m),
            ));
        }
        let params = IntegrationParameters {
            dt: model.time.dt_s,
            num_solver_iterations: 1,
            normalized_max_linear_velocity: Real::MAX,
            ..IntegrationParameters::default()
        };
        Simulation {
            model,
            pipeline: PhysicsPipeline::new(),
            params,
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            bodies,
            colliders,
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            engine,
            receiver,
            chains,
            snubbers: model
                .mounts
                .iter()
                .zip(&rest.chains_m)
                .enumerate()
                .filter_map(|(i, (m, u))| {
                    // The compression is a difference of positions of this size: some
                    // thousands of times their rounding (contact module).
                    let size_m = model.engine.world_point(&m.engine_point_m).norm()
                        + model.receiver_world_point(m).norm();
                    m.snubber
                        .map(|s| SnubberState::new(i, s, u[0] - u[u.len() - 1], 1e-12 * size_m))
                })
                .collect(),
            references,
            bottom_points: Vec::with_capacity(model.mounts.len()),
            step_index: 0,
            last: StepOutputs::default(),
            energy: EnergyAccount::new(match &model.receiver {
                Receiver::Body { ground, .. } => ground.len(),
                Receiver::Fixed => 0,
            }),
        }
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.step_index as f64 * self.model.time.dt_s
    }

    /// The chains' states.
    pub fn chains(&self) -> &[ChainState] {
        &self.chains
    }

    /// Sets the engine's centre-of-mass velocity, world, m/s (an impact: a mass arriving at a
    /// stop, or a hammer blow), leaving everything else where it is.
    pub fn set_engine_velocity(&mut self, velocity_m_s: Vector3<f64>) {
        self.bodies[self.engine].set_linvel(to_glam(&velocity_m_s), true);
    }

    /// The snubbers of the mounts that have one, in the scene's order.
    pub fn snubbers(&self) -> &[SnubberState] {
        &self.snubbers
    }

    /// What the last step computed (the state at its start).
    pub fn last_outputs(&self) -> &StepOutputs {
        &self.last
    }

    /// The world position of a body-frame point of the engine (or the receiver).
    fn point_state(
        &self,
        handle: RigidBodyHandle,
        local: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let b = &self.bodies[handle];
        let p = to_na(b.position().transform_point(to_glam(local)));
        let com = to_na(b.center_of_mass());
        let v = to_na(b.linvel()) + to_na(b.angvel()).cross(&(p - com));
        (p, v)
    }

    /// One step of `dt`.
    pub fn step(&mut self) -> Result<()> {
        let model = self.model;
        let t = self.time_s();
        let dt = model.time.dt_s;
        let substeps = model.time.chain_substeps;
        let h = dt / substeps as f64;
        let mut engine_wrench = Wrench::default();
        let mut receiver_wrench = Wrench::default();
        let engine_com = to_na(self.bodies[self.engine].center_of_mass());
        let receiver_com = self
            .receiver
            .map(|r| to_na(self.bodies[r].center_of_mass()));
        let add = |on_engine: bool,
                   f: Vector3<f64>,
                   p: Vector3<f64>,
                   ew: &mut Wrench,
                   rw: &mut Wrench| {
            let (w, com) = if on_engine {
                (ew, engine_com)
            } else {
                (rw, receiver_com.unwrap_or_default())
            };
            w.force += f;
            w.torque += (p - com).cross(&f);
        };

        // The buffers of the last step's outputs are reused: a step allocates nothing.
        let mut mount_samples = std::mem::take(&mut self.last.mounts);
        mount_samples.clear();
        let mut bottom_points = std::mem::take(&mut self.bottom_points);
        bottom_points.clear();
        let mut contacts = std::mem::take(&mut self.last.contacts);
        contacts.clear();
        let mut snubber_states = std::mem::take(&mut self.snubbers);
        let mut snubbers = snubber_states.iter_mut().peekable();
        // The potential energy at this step's positions (docs/physics.md, section 14).
        let mut potential_j = 0.0;
        for (mi, m) in model.mounts.iter().enumerate() {
            let d = m.direction.into_inner();
            let (top_ref, bottom_ref) = self.references[mi];
            let (pe, ve) = self.point_state(self.engine, &m.engine_point_m);
            let (pr, vr) = match self.receiver {
                Some(r) => self.point_state(r, &m.receiver_point_m),
                None => (bottom_ref, Vector3::zeros()),
            };
            let top = ((pe - top_ref).dot(&d), ve.dot(&d));
            let bottom = ((pr - bottom_ref).dot(&d), vr.dot(&d));
            let ends = self.chains[mi].advance(top, bottom, h, substeps);
            // The snubber acts between the attachment points, in parallel with the chain.
            let stop = snubbers.next_if(|s| s.mount() == mi).map(|s| {
                let f = s.step(t, top.0 - bottom.0, top.1 - bottom.1, &mut contacts);
                potential_j += s.stored_energy_j();
                f
            });
            let stop_n = stop.unwrap_or(0.0);
            add(
                true,
                -d * (ends.top_n + stop_n),
                pe,
                &mut engine_wrench,
                &mut receiver_wrench,
            );
            let delta = (pe - top_ref) - (pr - bottom_ref);
            let lateral = m.lateral_force_n(&delta);
            potential_j +=
                0.5 * m.lateral_stiffness_n_m * (delta - d * delta.dot(&d)).norm_squared();
            add(true, lateral, pe, &mut engine_wrench, &mut receiver_wrench);
            if self.receiver.is_some() {
                add(
                    false,
                    d * (ends.bottom_n + stop_n),
                    pr,
                    &mut engine_wrench,
                    &mut receiver_wrench,
                );
                add(
                    false,
                    -lateral,
                    pr,
                    &mut engine_wrench,
                    &mut receiver_wrench,
                );
            }
            mount_samples.push(MountSample {
                transmitted_acceleration_m_s2: 0.0,
                bottom_force_n: ends.bottom_n,
                snubber_force_n: stop,
            });
            bottom_points.push(pr);
        }
        drop(snubbers);
        self.snubbers = snubber_states;
        if let (Receiver::Body { body, ground }, Some(r)) = (&model.receiver, self.receiver) {
            for (i, g) in ground.iter().enumerate() {
                let (p, v) = self.point_state(r, &g.point_m);
                let delta = p - body.world_point(&g.point_m);
                let f = g.force_n(&delta, &v);
                add(false, f, p, &mut engine_wrench, &mut receiver_wrench);
                potential_j += 0.5 * delta.component_mul(&delta).dot(&g.stiffness_n_m);
                self.energy
                    .add_ground(i, p, -v.component_mul(&g.damping_n_s_m));
            }
        }
        potential_j += self.gravity_potential_j();
        let (theta, omega, omega_dot) = model.speed.state(t);
        let engine_rotation = to_na_rotation(self.bodies[self.engine].rotation());
        let engine_pose = *self.bodies[self.engine].position();
        let mut rotor_forces = std::mem::take(&mut self.last.rotor_forces_n);
        rotor_forces.clear();
        let mut input = Wrench::default();
        for r in &model.rotors {
            let f = engine_rotation * r.force_n(theta, omega, omega_dot);
            let p = to_na(engine_pose.transform_point(to_glam(&r.point_m)));
            add(true, f, p, &mut engine_wrench, &mut receiver_wrench);
            add(true, f, p, &mut input, &mut receiver_wrench);
            rotor_forces.push([f.x, f.y, f.z]);
        }
        let engine_torque = engine_rotation * model.engine_torque_n_m(t, theta, omega);
        engine_wrench.torque += engine_torque;
        input.torque += engine_torque;
        // The engine moved by dt times its present velocities from the last step's positions.
        let engine_body = &self.bodies[self.engine];
        self.energy.add_input(
            input.force,
            input.torque,
            to_na(engine_body.linvel()) * dt,
            to_na(engine_body.angvel()) * dt,
        );

        // Each body's forces go to rapier as their sum and their moment about its centre of
        // mass, the same sums rapier's `add_force_at_point` would make one force at a time.
        for (handle, wrench) in [
            (Some(self.engine), &engine_wrench),
            (self.receiver, &receiver_wrench),
        ] {
            let Some(handle) = handle else { continue };
            let b = &mut self.bodies[handle];
            b.reset_forces(false);
            b.reset_torques(false);
            b.add_force(to_glam(&wrench.force), true);
            b.add_torque(to_glam(&wrench.torque), true);
        }

        // True accelerations from the same forces (before rapier moves anything).
        let engine_sample = self.body_sample(self.engine, &engine_wrench);
        let receiver_sample = self.receiver.map(|r| self.body_sample(r, &receiver_wrench));
        if let (Some(r), Some(rs)) = (self.receiver, &receiver_sample) {
            let com = to_na(self.bodies[r].center_of_mass());
            let w = Vector3::from(rs.angular_velocity_rad_s);
            let alpha = Vector3::from(rs.angular_acceleration_rad_s2);
            let a = Vector3::from(rs.linear_acceleration_m_s2);
            for ((s, p), m) in mount_samples
                .iter_mut()
                .zip(&bottom_points)
                .zip(&model.mounts)
            {
                let rr = p - com;
                let a_p = a + alpha.cross(&rr) + w.cross(&w.cross(&rr));
                s.transmitted_acceleration_m_s2 = a_p.dot(&m.direction);
            }
        }
        self.bottom_points = bottom_points;
        self.last = StepOutputs {
            time_s: t,
            crank_angle_rad: theta,
            rpm: omega * 60.0 / std::f64::consts::TAU,
            engine: engine_sample,
            receiver: receiver_sample,
            mounts: mount_samples,
            rotor_forces_n: rotor_forces,
            contacts,
        };

        // The velocities before the step, for the product-form kinetic energy.
        let before = [Some(self.engine), self.receiver].map(|h| {
            h.map(|h| {
                let b = &self.bodies[h];
                let w = b.angvel();
                (
                    to_na(b.linvel()),
                    to_na(b.mass_properties().effective_angular_inertia() * w),
                )
            })
        });
        self.pipeline.step(
            to_glam(&model.gravity_m_s2),
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            &(),
        );
        let mut kinetic_j = 0.0;
        for (h, v) in [Some(self.engine), self.receiver].into_iter().zip(before) {
            if let (Some(h), Some((v, iw))) = (h, v) {
                let b = &self.bodies[h];
                kinetic_j +=
                    0.5 * (b.mass() * v.dot(&to_na(b.linvel())) + iw.dot(&to_na(b.angvel())));
            }
        }
        self.energy.body_kinetic_j = kinetic_j;
        self.energy.peak_kinetic_j = self.energy.peak_kinetic_j.max(kinetic_j);
        self.energy.body_potential_j = potential_j;
        self.step_index += 1;
        if self.step_index == 1 {
            self.energy.start = Some(self.energy_totals());
        }
        self.check(t + dt)
    }

    /// The running sums and the stored energy at the instant of the last step.
    fn energy_totals(&self) -> Totals {
        let chain_stored_j: f64 = self.chains.iter().map(|c| c.stored_energy_j()).sum();
        Totals {
            time_s: self.step_index.saturating_sub(1) as f64 * self.model.time.dt_s,
            input_work_j: self.energy.input_work_j,
            chain_end_work_j: self.chains.iter().map(|c| c.end_work_j()).sum(),
            chain_stored_j,
            snubbers_j: self.snubbers.iter().map(|s| s.dissipated_j()).sum(),
            ground_j: self.energy.ground_j,
            stored_j: chain_stored_j + self.energy.body_kinetic_j + self.energy.body_potential_j,
        }
    }

    /// The energy balance from the start to the instant of the last step (docs/physics.md,
    /// section 14); all zero before the first step.
    pub fn energy_balance(&self) -> EnergyBalance {
        match &self.energy.start {
            Some(start) => self.energy.balance(start, &self.energy_totals()),
            None => EnergyBalance::default(),
        }
    }

    fn body_sample(&self, handle: RigidBodyHandle, wrench: &Wrench) -> BodySample {
        let b = &self.bodies[handle];
        let mass = b.mass();
        let g = self.model.gravity_m_s2;
        let w = to_na(b.angvel());
        let inv_inertia = b.mass_properties().effective_world_inv_inertia;
        let inertia = b.mass_properties().effective_angular_inertia();
        let iw = to_na(inertia * to_glam(&w));
        let alpha = to_na(inv_inertia * to_glam(&(wrench.torque - w.cross(&iw))));
        let a = wrench.force / mass + g;
        let pose = b.position();
        let v = to_na(b.linvel());
        BodySample {
            position_m: [pose.translation.x, pose.translation.y, pose.translation.z],
            orientation_xyzw: [
                pose.rotation.x,
                pose.rotation.y,
                pose.rotation.z,
                pose.rotation.w,
            ],
            linear_velocity_m_s: [v.x, v.y, v.z],
            angular_velocity_rad_s: [w.x, w.y, w.z],
            linear_acceleration_m_s2: [a.x, a.y, a.z],
            angular_acceleration_rad_s2: [alpha.x, alpha.y, alpha.z],
        }
    }

    fn check(&self, t: f64) -> Result<()> {
        let unstable = |body: String, quantity: String| Error::Unstable {
            time_s: t,
            body,
            quantity,
        };
        for (name, h, model_body) in self.simulated_bodies() {
            let b = &self.bodies[h];
            let p = to_na(b.translation());
            let v = to_na(b.linvel());
            let w = to_na(b.angvel());
            if !(p
                .iter()
                .chain(v.iter())
                .chain(w.iter())
                .all(|x| x.is_finite()))
            {
                return Err(unstable(
                    name.into(),
                    format!(
                        "non-finite state (position {:?}, velocity {:?})",
                        p.as_slice(),
                        v.as_slice()
                    ),
                ));
            }
            let moved = (p - model_body.position_m).norm();
            if moved > BODY_BOUND_M {
                return Err(unstable(
                    name.into(),
                    format!("displacement {moved:.3e} m beyond the bound of {BODY_BOUND_M} m"),
                ));
            }
        }
        for (m, c) in self.model.mounts.iter().zip(&self.chains) {
            if let Some((node, u)) = c.first_bad_node(m.mount.length_m()) {
                return Err(unstable(
                    format!("mount {} chain node {node}", m.name),
                    format!("axial displacement {u:.3e} m (non-finite or beyond the mount length {:.3} m)", m.mount.length_m()),
                ));
            }
        }
        Ok(())
    }

    /// The velocities of every degree of freedom now: each body's (linear, angular) and
    /// each chain's node velocities.
    pub fn velocities(&self) -> Velocities {
        let bodies = [Some(self.engine), self.receiver]
            .into_iter()
            .flatten()
            .map(|h| {
                (
                    to_na(self.bodies[h].linvel()),
                    to_na(self.bodies[h].angvel()),
                )
            })
            .collect();
        Velocities {
            bodies,
            chains: self.chains.iter().map(|c| c.v_m_s.clone()).collect(),
        }
    }

    /// The kinetic energy of `v` with the bodies' present inertia, J.
    pub fn kinetic_energy_of(&self, v: &Velocities) -> f64 {
        let mut e = 0.0;
        for (h, (lin, ang)) in [Some(self.engine), self.receiver]
            .into_iter()
            .flatten()
            .zip(&v.bodies)
        {
            let b = &self.bodies[h];
            let iw = to_na(b.mass_properties().effective_angular_inertia() * to_glam(ang));
            e += 0.5 * b.mass() * lin.norm_squared() + 0.5 * ang.dot(&iw);
        }
        for (c, vc) in self.chains.iter().zip(&v.chains) {
            e += c.kinetic_energy_with(vc);
        }
        e
    }

    /// The simulated bodies with their names and their descriptions in the model: the engine,
    /// and the receiver unless it is fixed.
    fn simulated_bodies(&self) -> impl Iterator<Item = (&'static str, RigidBodyHandle, &Body)> {
        let receiver = match (&self.model.receiver, self.receiver) {
            (Receiver::Body { body, .. }, Some(h)) => Some(("receiver", h, body)),
            _ => None,
        };
        std::iter::once(("engine", self.engine, &self.model.engine)).chain(receiver)
    }

    /// The bodies' gravitational potential energy relative to their unloaded reference
    /// positions, `-sum m g . (c - c_ref)`, J.
    fn gravity_potential_j(&self) -> f64 {
        let g = self.model.gravity_m_s2;
        self.simulated_bodies()
            .map(|(_, h, body)| {
                let b = &self.bodies[h];
                -b.mass() * g.dot(&(to_na(b.center_of_mass()) - body.world_com()))
            })
            .sum()
    }

    /// The potential energy: elastic (chains, lateral and ground springs, closed snubbers) plus
    /// gravitational,
    /// relative to the unloaded reference, J.
    pub fn potential_energy_j(&self) -> f64 {
        let model = self.model;
        let mut e = self.gravity_potential_j();
        for (mi, (m, c)) in model.mounts.iter().zip(&self.chains).enumerate() {
            let d = m.direction.into_inner();
            let (top_ref, bottom_ref) = self.references[mi];
            let (pe, _) = self.point_state(self.engine, &m.engine_point_m);
            let pr = match self.receiver {
                Some(r) => self.point_state(r, &m.receiver_point_m).0,
                None => bottom_ref,
            };
            // The chain's end nodes sit where the bodies put them now.
            let mut u = c.u_m.clone();
            u[0] = (pe - top_ref).dot(&d);
            let last = u.len() - 1;
            u[last] = (pr - bottom_ref).dot(&d);
            e += c.elastic_energy_of(&u) + c.gravity_energy_j();
            let delta = (pe - top_ref) - (pr - bottom_ref);
            let lateral = delta - d * delta.dot(&d);
            e += 0.5 * m.lateral_stiffness_n_m * lateral.norm_squared();
            if let Some(s) = self.snubbers.iter().find(|s| s.mount() == mi) {
                e += s.elastic_energy_at_j((pe - top_ref).dot(&d) - (pr - bottom_ref).dot(&d));
            }
        }
        if let (Receiver::Body { body, ground }, Some(r)) = (&model.receiver, self.receiver) {
            for gs in ground {
                let (p, _) = self.point_state(r, &gs.point_m);
                let delta = p - body.world_point(&gs.point_m);
                e += 0.5 * delta.component_mul(&delta).dot(&gs.stiffness_n_m);
            }
        }
        e
    }

    /// Total mechanical energy with the present velocities, J. (Symplectic Euler's velocities
    /// lag the positions by half a step; averaging the velocities before and after a step,
    /// [`Simulation::velocities`] and [`Simulation::kinetic_energy_of`], gives the energy at
    /// the step's positions to second order.)
    pub fn mechanical_energy_j(&self) -> f64 {
        self.kinetic_energy_of(&self.velocities()) + self.potential_energy_j()
    }

    /// The displacement from the reference in the linear model's coordinates: each body's
    /// centre-of-mass displacement and rotation vector, then the chains' interior nodes.
    pub fn state_vector(&self, linear: &LinearModel) -> DVector<f64> {
        let mut q = DVector::zeros(linear.dofs.total);
        let mut put = |h: RigidBodyHandle, b: &Body, at: usize| {
            let rb = &self.bodies[h];
            let x = to_na(rb.center_of_mass()) - b.world_com();
            let theta = to_na_rotation(rb.rotation()).scaled_axis();
            for i in 0..3 {
                q[at + i] = x[i];
                q[at + 3 + i] = theta[i];
            }
        };
        put(self.engine, &self.model.engine, 0);
        if let (Some(h), Receiver::Body { body, .. }) = (self.receiver, &self.model.receiver) {
            put(h, body, 6);
        }
        for (k, c) in self.chains.iter().enumerate() {
            let s = linear.dofs.chain_start[k];
            for j in 0..linear.dofs.chain_len[k] {
                q[s + j] = c.u_m[j + 1];
            }
        }
        q
    }

    /// The engine's centre of mass, world, m.
    pub fn engine_com_m(&self) -> Vector3<f64> {
        to_na(self.bodies[self.engine].center_of_mass())
    }

    /// The receiver's centre of mass, world, m (None if fixed).
    pub fn receiver_com_m(&self) -> Option<Vector3<f64>> {
        self.receiver
            .map(|r| to_na(self.bodies[r].center_of_mass()))
    }
}

fn to_na_rotation(q: &Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
}

/// A snapshot of every velocity of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Velocities {
    /// Each body's (linear, angular) velocity, world, m/s and rad/s.
    pub bodies: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Each chain's node velocities, m/s.
    pub chains: Vec<Vec<f64>>,
}

impl Velocities {
    /// The average of two snapshots.
    pub fn average(&self, other: &Velocities) -> Velocities {
        Velocities {
            bodies: self
                .bodies
                .iter()
                .zip(&other.bodies)
                .map(|(a, b)| ((a.0 + b.0) * 0.5, (a.1 + b.1) * 0.5))
                .collect(),
            chains: self
                .chains
                .iter()
                .zip(&other.chains)
                .map(|(a, b)| a.iter().zip(b).map(|(x, y)| 0.5 * (x + y)).collect())
                .collect(),
        }
    }
}

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunStats {
    /// Steps taken.
    pub steps: u64,
    /// Samples recorded.
    pub samples: u64,
    /// Simulated time reached, s.
    pub time_s: f64,
    /// The energy balance from the start to the last step.
    pub energy: EnergyBalance,
}

/// The run's metadata for the recorders.
pub fn run_info(model: &Model, options: &RunOptions) -> RunInfo {
    RunInfo {
        scene_path: options.scene_path.clone(),
        scene_text: options.scene_text.clone(),
        mount_names: model.mounts.iter().map(|m| m.name.clone()).collect(),
        rotor_names: model.rotors.iter().map(|r| r.name.clone()).collect(),
        receiver_is_body: matches!(model.receiver, Receiver::Body { .. }),
        mount_snubbers: model.mounts.iter().map(|m| m.snubber.is_some()).collect(),
        chains: model
            .mounts
            .iter()
            .map(|m| ChainInfo {
                mount: m.name.clone(),
                element_counts: m.lumping.cell.iter().map(|l| l.to_string()).collect(),
                node_masses_kg: m.chain.node_masses_kg().to_vec(),
                stiffness_n_m: m.chain.springs().iter().map(|s| s.stiffness_n_m).collect(),
                dashpots_n_s_m: m.dashpots_n_s_m.clone(),
            })
            .collect(),
        record_rate_hz: model.time.record_rate_hz,
        duration_s: model.time.duration_s,
        version: env!("CARGO_PKG_VERSION").to_string(),
    }
}

/// Runs `model` from its static equilibrium (solved here) to its duration, feeding
/// `recorders` at the recording rate; see [`run_from`], which a caller with a
/// [`crate::CheckedScene`] calls with its equilibrium instead.
pub fn run(
    model: &Model,
    recorders: &mut [&mut dyn Recorder],
    options: &RunOptions,
    summarise: &mut dyn FnMut() -> serde_json::Value,
) -> Result<RunStats> {
    run_with(model, None, recorders, options, summarise)
}

/// Runs `model` from the state `start` (its static equilibrium) to its duration, feeding
/// `recorders` at the recording rate. `summarise` builds the summary for the recorders'
/// `finish` once the run completed. Whatever happens, every recorder is finished exactly
/// once.
pub fn run_from(
    model: &Model,
    start: &RestState,
    recorders: &mut [&mut dyn Recorder],
    options: &RunOptions,
    summarise: &mut dyn FnMut() -> serde_json::Value,
) -> Result<RunStats> {
    run_with(model, Some(start), recorders, options, summarise)
}

/// [`run_from`] from `start`, or from the static equilibrium solved here if `None`.
fn run_with(
    model: &Model,
    start: Option<&RestState>,
    recorders: &mut [&mut dyn Recorder],
    options: &RunOptions,
    summarise: &mut dyn FnMut() -> serde_json::Value,
) -> Result<RunStats> {
    let info = run_info(model, options);
    for r in recorders.iter_mut() {
        r.start(&info)?;
    }
    let outcome = drive(model, start, recorders, options);
    let finish = match &outcome {
        Ok(_) => RunOutcome::Completed {
            summary: summarise(),
        },
        Err(Error::Interrupted { time_s }) => RunOutcome::Interrupted { time_s: *time_s },
        Err(e) => RunOutcome::Failed {
            time_s: match e {
                Error::Unstable { time_s, .. } => *time_s,
                _ => 0.0,
            },
            message: e.to_string(),
        },
    };
    let mut finish_error = None;
    for r in recorders.iter_mut() {
        if let Err(e) = r.finish(&finish) {
            finish_error.get_or_insert(e);
        }
    }
    let stats = outcome?;
    match finish_error {
        Some(e) => Err(e),
        None => Ok(stats),
    }
}

fn drive(
    model: &Model,
    start: Option<&RestState>,
    recorders: &mut [&mut dyn Recorder],
    options: &RunOptions,
) -> Result<RunStats> {
    let mut sim = match start {
        Some(rest) => Simulation::at_rest(model, rest),
        None => Simulation::new(model)?,
    };
    let dt = model.time.dt_s;
    let steps = (model.time.duration_s / dt).round() as u64;
    let every = model.time.record_every as u64;
    let progress_every = (steps / 100).max(1);
    let mut samples = 0;
    let mut nodes: Vec<Vec<f64>> = Vec::new();
    for i in 0..steps {
        sim.step()?;
        for event in &sim.last_outputs().contacts {
            for r in recorders.iter_mut() {
                r.contact(event)?;
            }
        }
        if i % every == 0 {
            if options.node_displacements {
                nodes.clear();
                nodes.extend(sim.chains().iter().map(|c| c.u_m.clone()));
            }
            let out = sim.last_outputs();
            let sample = Sample {
                time_s: out.time_s,
                crank_angle_rad: out.crank_angle_rad,
                rpm: out.rpm,
                engine: out.engine,
                receiver: out.receiver,
                mounts: &out.mounts,
                rotor_forces_n: &out.rotor_forces_n,
                node_displacements_m: &nodes,
            };
            for r in recorders.iter_mut() {
                r.record(&sample)?;
            }
            samples += 1;
            if let Some(flag) = options.interrupt {
                if flag.load(Ordering::Relaxed) {
                    return Err(Error::Interrupted { time_s: out.time_s });
                }
            }
        }
        if i % progress_every == 0 {
            if let Some(p) = options.progress {
                p(sim.time_s());
            }
        }
    }
    let energy = sim.energy_balance();
    for r in recorders.iter_mut() {
        r.energy(&energy)?;
    }
    Ok(RunStats {
        steps,
        samples,
        time_s: sim.time_s(),
        energy,
    })
}
