//! The static balance of the full nonlinear model, and the state at rest the time domain
//! starts from ([`crate::sim::Simulation::at_rest`]).
//!
//! # The nonlinear static balance
//!
//! The time domain moves the bodies with exact rotations: a body point `P` sits at
//! `c + x + R (p - c)`, with `c` the reference centre of mass, `x` its displacement and `R`
//! the body's rotation; a chain end follows its attachment point's displacement along the
//! mount's fixed `d`; lateral springs act on the displacement normal to `d`, ground springs on
//! the ground point's displacement, gravity at the centres of mass. The linear model's static
//! equilibrium `K q = f_g` takes `R = I + [theta]x` and the levers of the unloaded geometry,
//! so a scene that sits tilted at rest is not quite balanced there.
//!
//! [`RestState::solve`] finds the state where every force of the time domain balances:
//! Newton's method on the residual `r(s)` (the net force and moment about the present centre
//! of mass on each body, the net force on each interior chain node, [`RestState::residual`]),
//! starting from the linear equilibrium. Each iteration assembles the tangent stiffness
//! about the present state ([`LinearModel::about`]: the levers and inertia of the turned
//! bodies, and the geometric stiffness `-[f]x [r]x` of the static forces there) and updates
//! `x += dx`, `R <- exp([dtheta]x) R`, `u += du` with `K_t ds = r` (solved with the chains
//! condensed, [`LinearModel::solve_static`]). It stops when the
//! residual no longer falls (at rounding), at most [`NEWTON_MAX_ITERATIONS`] times.

use nalgebra::{DVector, UnitQuaternion, Vector3};

use super::{Dofs, LinearModel, StaticLoad};
use crate::error::{Error, Result};
use crate::model::{Body, Model, Receiver};

/// The most Newton iterations of [`RestState::solve`] (with the exact tangent it converges
/// quadratically from the linear equilibrium, so a few suffice).
pub const NEWTON_MAX_ITERATIONS: usize = 50;

/// The largest residual [`RestState::solve`] accepts, relative to the total weight: far
/// above rounding (about 1e-15), far below anything a run could show.
const ACCEPTED_RESIDUAL: f64 = 1e-9;

/// The residual [`RestState::solve`] always accepts, relative to the spring force scale
/// `sum_i k_i L_i` (each mount's stiffest chain spring times its length between the
/// attachment points): positions of size `L` carry rounding of about 1e-16 `L`, which a
/// spring turns into 1e-16 `k L`; this is 1e4 times that. It matters where the weight gives
/// no scale: a scene without gravity, whose balance is the reference, is rounding away from
/// a zero residual.
const ROUNDING_RESIDUAL: f64 = 1e-12;

/// A rigid body at rest: its centre of mass's displacement from the reference and its
/// rotation about the centre of mass.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyRest {
    /// Displacement of the centre of mass from the reference, world, m.
    pub displacement_m: Vector3<f64>,
    /// Rotation from the reference orientation.
    pub rotation: UnitQuaternion<f64>,
}

impl BodyRest {
    /// The world position of body-frame point `local_m` of `body` in this state.
    pub fn world_point(&self, body: &Body, local_m: &Vector3<f64>) -> Vector3<f64> {
        body.world_com() + self.displacement_m + self.lever(body, local_m)
    }

    /// The lever `P - COM` of body-frame point `local_m` in this state, world.
    pub fn lever(&self, body: &Body, local_m: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * (local_m - body.center_of_mass_m)
    }

    /// Moves by `dx` and turns by the rotation vector `dtheta` (world axes) about the centre
    /// of mass.
    fn update(&mut self, dx: Vector3<f64>, dtheta: Vector3<f64>) {
        self.displacement_m += dx;
        self.rotation = UnitQuaternion::from_scaled_axis(dtheta) * self.rotation;
    }

    /// The pose of the linear model's six DOFs starting at `at` of `q`: the translation and
    /// the rotation vector `theta` (a rotation by `|theta|` about `theta`).
    fn from_dofs(q: &DVector<f64>, at: usize) -> BodyRest {
        BodyRest {
            displacement_m: Vector3::new(q[at], q[at + 1], q[at + 2]),
            rotation: UnitQuaternion::from_scaled_axis(Vector3::new(
                q[at + 3],
                q[at + 4],
                q[at + 5],
            )),
        }
    }
}

/// The whole model at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct RestState {
    /// The engine.
    pub engine: BodyRest,
    /// The receiver, if it is a body.
    pub receiver: Option<BodyRest>,
    /// Each mount's chain node displacements along its `d`, m, end nodes included (node 0 at
    /// the engine).
    pub chains_m: Vec<Vec<f64>>,
}

impl RestState {
    /// The state of the linear model's displacement `q` from the reference: bodies from their
    /// six DOFs, chain interior nodes from theirs, and chain end nodes by the linear end maps.
    pub fn from_linear(model: &Model, linear: &LinearModel, q: &DVector<f64>) -> RestState {
        let chains_m = model
            .mounts
            .iter()
            .enumerate()
            .map(|(mi, m)| {
                let maps = &linear.mounts[mi];
                let n = m.chain.node_masses_kg().len();
                let mut u = vec![0.0; n];
                u[0] = (0..6).map(|i| maps.engine_axial[i] * q[i]).sum();
                if let Some(jr) = &maps.receiver_axial {
                    u[n - 1] = (0..6).map(|i| jr[i] * q[6 + i]).sum();
                }
                for j in 1..n - 1 {
                    u[j] = q[linear.dofs.chain_start[mi] + j - 1];
                }
                u
            })
            .collect();
        RestState {
            engine: BodyRest::from_dofs(q, 0),
            receiver: linear.dofs.receiver_body.then(|| BodyRest::from_dofs(q, 6)),
            chains_m,
        }
    }
}

impl RestState {
    /// The static balance of the full nonlinear model, by Newton's method from the linear
    /// equilibrium of `reference` (the model assembled about its unloaded reference), and the
    /// linear model about it. Fails if the linear model has no equilibrium or Newton does not
    /// reach a residual of 1e-9 of the weight (or, without a weight to compare with, within
    /// 1e4 times the rounding of the springs' forces).
    pub fn solve(model: &Model, reference: &LinearModel) -> Result<(RestState, LinearModel)> {
        let q = reference.static_equilibrium()?;
        let mut rest = RestState::from_linear(model, reference, &q);
        rest.place_chain_ends(model);
        let weight_n = (0..reference.dofs.total)
            .map(|i| reference.gravity_load[i].abs())
            .sum::<f64>()
            .max(f64::MIN_POSITIVE);
        let spring_scale_n: f64 = model
            .mounts
            .iter()
            .map(|m| {
                let k = m
                    .chain
                    .springs()
                    .iter()
                    .map(|s| s.stiffness_n_m)
                    .fold(0.0, f64::max);
                let length = (model.engine.world_point(&m.engine_point_m)
                    - model.receiver_world_point(m))
                .norm();
                k * length
            })
            .sum();
        let accepted_n = (ACCEPTED_RESIDUAL * weight_n).max(ROUNDING_RESIDUAL * spring_scale_n);
        let mut linear = LinearModel::about(model, &rest);
        let mut residual = rest.residual(model, &linear.dofs).amax();
        for _ in 0..NEWTON_MAX_ITERATIONS {
            if residual == 0.0 {
                break;
            }
            let r = rest.residual(model, &linear.dofs);
            let Some(step) = linear.solve_static(&linear.stiffness, &r) else {
                break;
            };
            let next = rest.moved_by(model, &step, &linear.dofs);
            let next_residual = next.residual(model, &linear.dofs).amax();
            // A NaN residual fails this too and stops the iteration.
            if next_residual.partial_cmp(&residual) != Some(std::cmp::Ordering::Less) {
                break;
            }
            rest = next;
            residual = next_residual;
            linear = LinearModel::about(model, &rest);
        }
        if !matches!(
            residual.partial_cmp(&accepted_n),
            Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
        ) {
            return Err(Error::Argument {
                argument: "scene".into(),
                reason: format!(
                    "the static balance of the full model was not found: Newton's method stopped at a residual of {residual:.3e} N, above the {accepted_n:.3e} N accepted (1e-9 of the weight of {weight_n:.3e} N, or rounding)"
                ),
            });
        }
        Ok((rest, linear))
    }

    /// The chain end nodes where the bodies put them: each attachment point's displacement
    /// along its mount's `d`.
    fn place_chain_ends(&mut self, model: &Model) {
        for mi in 0..model.mounts.len() {
            let (top, bottom) = self.end_displacements_m(model, mi);
            let u = &mut self.chains_m[mi];
            let last = u.len() - 1;
            u[0] = top;
            u[last] = bottom;
        }
    }

    /// Mount `mi`'s attachment points' displacements along `d`: `(engine end, receiver end)`.
    fn end_displacements_m(&self, model: &Model, mi: usize) -> (f64, f64) {
        let (pe, pr) = self.attachment_points_m(model, mi);
        let m = &model.mounts[mi];
        let d = m.direction.into_inner();
        (
            (pe - model.engine.world_point(&m.engine_point_m)).dot(&d),
            (pr - model.receiver_world_point(m)).dot(&d),
        )
    }

    /// Mount `mi`'s attachment points in this state, world: `(engine, receiver)`.
    fn attachment_points_m(&self, model: &Model, mi: usize) -> (Vector3<f64>, Vector3<f64>) {
        let m = &model.mounts[mi];
        let pe = self.engine.world_point(&model.engine, &m.engine_point_m);
        let pr = match (&model.receiver, &self.receiver) {
            (Receiver::Body { body, .. }, Some(r)) => r.world_point(body, &m.receiver_point_m),
            _ => model.receiver_world_point(m),
        };
        (pe, pr)
    }

    /// This state moved by `ds` (the linear model's DOF layout: translations, world rotation
    /// vectors, interior node displacements), with the chain ends where the bodies put them.
    pub fn moved_by(&self, model: &Model, ds: &DVector<f64>, dofs: &Dofs) -> RestState {
        let mut next = self.clone();
        next.apply(ds, dofs);
        next.place_chain_ends(model);
        next
    }

    /// Adds the step `ds` (the linear model's DOF layout) to this state.
    fn apply(&mut self, ds: &DVector<f64>, dofs: &Dofs) {
        let v = |at: usize| Vector3::new(ds[at], ds[at + 1], ds[at + 2]);
        self.engine.update(v(0), v(3));
        if let Some(r) = &mut self.receiver {
            r.update(v(6), v(9));
        }
        for (mi, u) in self.chains_m.iter_mut().enumerate() {
            for j in 0..dofs.chain_len[mi] {
                u[j + 1] += ds[dofs.chain_start[mi] + j];
            }
        }
    }

    /// The net generalised force in this state, in the linear model's DOF layout: on each
    /// body the net force and the net moment about its present centre of mass (gravity and the
    /// mean crank torques included), on each interior chain node the net axial force. Zero at
    /// the static balance.
    pub fn residual(&self, model: &Model, dofs: &Dofs) -> DVector<f64> {
        let mut r = DVector::zeros(dofs.total);
        let g = model.gravity_m_s2;
        // The mean crank torques' reaction, turned with the engine.
        let torque = self.engine.rotation * model.static_engine_torque_n_m();
        for i in 0..3 {
            r[i] += model.engine.mass_kg * g[i];
            r[3 + i] += torque[i];
        }
        if let Receiver::Body { body, .. } = &model.receiver {
            for i in 0..3 {
                r[6 + i] += body.mass_kg * g[i];
            }
        }
        for load in static_loads(model, self) {
            let moment = load.lever_m.cross(&load.force_n);
            for i in 0..3 {
                r[load.body + i] += load.force_n[i];
                r[load.body + 3 + i] += moment[i];
            }
        }
        for (mi, m) in model.mounts.iter().enumerate() {
            let u = &self.chains_m[mi];
            let springs = m.chain.springs();
            let masses = m.chain.node_masses_kg();
            let g_axial = g.dot(&m.direction);
            for j in 1..u.len() - 1 {
                let above = springs[j - 1].stiffness_n_m * (u[j - 1] - u[j]);
                let below = springs[j].stiffness_n_m * (u[j] - u[j + 1]);
                r[dofs.chain_start[mi] + j - 1] = above - below + masses[j] * g_axial;
            }
        }
        r
    }
}

/// Every static force on the bodies in the state `rest` but gravity: each chain's end spring
/// force along `d` at its attachment points, each lateral spring's force normal to `d`, each
/// ground spring's force, with their levers from the present centres of mass. (The chain end
/// nodes are taken where the bodies put them.)
pub(crate) fn static_loads(model: &Model, rest: &RestState) -> Vec<StaticLoad> {
    let mut loads = Vec::new();
    let receiver_body = match (&model.receiver, &rest.receiver) {
        (Receiver::Body { body, .. }, Some(r)) => Some((body, r)),
        _ => None,
    };
    for (mi, m) in model.mounts.iter().enumerate() {
        let d = m.direction.into_inner();
        let (pe, pr) = rest.attachment_points_m(model, mi);
        let (top, bottom) = rest.end_displacements_m(model, mi);
        let u = &rest.chains_m[mi];
        let n = u.len();
        let springs = m.chain.springs();
        let top_n = springs[0].stiffness_n_m * (top - if n > 2 { u[1] } else { bottom });
        let bottom_n = springs[n - 2].stiffness_n_m * (if n > 2 { u[n - 2] } else { top } - bottom);
        let delta = (pe - model.engine.world_point(&m.engine_point_m))
            - (pr - model.receiver_world_point(m));
        let lateral = m.lateral_force_n(&delta);
        let engine_lever = rest.engine.lever(&model.engine, &m.engine_point_m);
        loads.push(StaticLoad {
            body: 0,
            lever_m: engine_lever,
            force_n: -d * top_n + lateral,
        });
        if let Some((body, r)) = receiver_body {
            loads.push(StaticLoad {
                body: 6,
                lever_m: r.lever(body, &m.receiver_point_m),
                force_n: d * bottom_n - lateral,
            });
        }
    }
    if let (Receiver::Body { body, ground }, Some(r)) = (&model.receiver, &rest.receiver) {
        for g in ground {
            let p = r.world_point(body, &g.point_m);
            loads.push(StaticLoad {
                body: 6,
                lever_m: r.lever(body, &g.point_m),
                force_n: g.force_n(&(p - body.world_point(&g.point_m)), &Vector3::zeros()),
            });
        }
    }
    loads
}
