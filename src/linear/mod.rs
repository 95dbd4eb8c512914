//! The linearised model about the unloaded reference: mass, damping and stiffness matrices,
//! the static equilibrium under gravity, the steady-state response to the rotors, the
//! natural modes, and the stable time steps (docs/physics.md, sections 4 and 7).
//!
//! # Degrees of freedom
//!
//! `q = [engine (x, theta) | receiver (x, theta), if a body | each mount's interior chain
//! nodes]`: a body's translation of its centre of mass and its small rotation vector, then
//! each chain node's axial displacement along the mount's `d`. A body point `P` moves by
//! `x + theta x r`, `r = P - COM`; its displacement along a unit vector `n` is
//! `n . x + (r x n) . theta`. Every spring, dashpot and the chain end nodes use that map; the
//! chain's end nodes are bolted to the bodies (their masses are part of the bodies').
//!
//! # Steady state
//!
//! At crank speed `omega` each order `n` forces the engine at `Omega = n omega` with the
//! phasor `F_hat` of [`crate::model::Rotor::force_phasor`], and
//! `(K - Omega^2 M + i Omega C) X = F` is solved order by order. The chains are condensed
//! exactly: a chain without its end masses has the transfer matrix
//! `T = S(k*_(N-1)) M(m_(N-1)) ... M(m_1) S(k*_0)`, `k* = k + i Omega c`, built from the same
//! element matrices as [`crate::tmm`], and its end forces are
//! `f_0 = -(-A/B u_0 + 1/B u_N)`, `f_N = -(1/B u_0 - D/B u_N)` along `d`. That leaves a
//! 6x6 or 12x12 complex solve per order and speed; [`LinearModel::steady_full`] solves the
//! uncondensed system instead, as a check.
//!
//! # Viscoelastic springs
//!
//! A chain spring of a viscoelastic material (a relaxed spring `k_inf` in parallel with
//! Maxwell branches `(k_j, c_j = k_j tau_j)`, see [`crate::mount::LumpedChain::spring_law`])
//! enters [`LinearModel::stiffness`] with its relaxed stiffness `k_inf` and
//! [`LinearModel::damping`] with nothing: the static equilibrium is the relaxed one. The
//! steady state uses its complex stiffness `k*(Omega) = k_inf + sum_j k_j i Omega tau_j /
//! (1 + i Omega tau_j)` at each order's frequency, in the condensed chains and in the full
//! solve alike ([`LinearModel::viscoelastic`]). The stable steps use its glassy stiffness
//! `k_inf + sum_j k_j` ([`LinearModel::glassy_stiffness`]): the time domain's exact
//! exponential branch update is unconditionally stable, and its stiffness over a step never
//! exceeds the glassy one.

pub mod clearance;
mod condensation;
mod equilibrium;
mod steady;

use nalgebra::{DMatrix, DVector, Matrix3, RowVector6, SymmetricEigen, Vector3};

pub use equilibrium::{BodyRest, RestState};
pub use steady::{OrderResponse, SteadyPoint};

use crate::error::{Error, Result};
use crate::model::{Model, Receiver};

/// Where each part's degrees of freedom sit in `q`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dofs {
    /// Whether the receiver is a body (its DOFs are 6..12).
    pub receiver_body: bool,
    /// Start index of each mount's interior nodes.
    pub chain_start: Vec<usize>,
    /// Interior node count of each mount.
    pub chain_len: Vec<usize>,
    /// Total count.
    pub total: usize,
}

impl Dofs {
    /// Number of body DOFs (6 or 12).
    pub fn bodies(&self) -> usize {
        if self.receiver_body {
            12
        } else {
            6
        }
    }
}

/// A sparse row: `(dof, coefficient)` pairs.
type Row = Vec<(usize, f64)>;

/// The kinematic maps of one mount: how its ends move with the bodies.
#[derive(Debug, Clone)]
pub struct MountMaps {
    /// Axial displacement of the top end along `d`, over the engine DOFs.
    pub engine_axial: RowVector6<f64>,
    /// Axial displacement of the bottom end along `d`, over the receiver DOFs (None: fixed).
    pub receiver_axial: Option<RowVector6<f64>>,
    /// Engine-point lever `r = P - COM`, world, m.
    pub engine_lever_m: Vector3<f64>,
    /// Receiver-point lever, world, m (zero if fixed).
    pub receiver_lever_m: Vector3<f64>,
}

/// The assembled linear model.
#[derive(Debug, Clone)]
pub struct LinearModel {
    /// DOF layout.
    pub dofs: Dofs,
    /// Mass matrix, kg and kg m^2.
    pub mass: DMatrix<f64>,
    /// Damping matrix (viscous), N s/m.
    pub damping: DMatrix<f64>,
    /// Stiffness matrix, N/m.
    pub stiffness: DMatrix<f64>,
    /// The static load: gravity, N, and on the engine's rotations the mean crank torques'
    /// reaction at the start of the run, N m.
    pub gravity_load: DVector<f64>,
    /// The body-only part of mass, damping and stiffness (lateral and ground springs, no
    /// chains), for the condensed steady solve.
    body_mass: DMatrix<f64>,
    body_damping: DMatrix<f64>,
    body_stiffness: DMatrix<f64>,
    /// Each mount's maps.
    pub mounts: Vec<MountMaps>,
    /// The viscoelastic chain springs, whose stiffness depends on frequency.
    pub viscoelastic: Vec<ViscoelasticSpring>,
    /// The stiffness matrix with every viscoelastic spring at its glassy stiffness, N/m (the
    /// stable steps are computed on it).
    pub glassy_stiffness: DMatrix<f64>,
    /// The engine's rotation from its reference orientation in the state linearised about
    /// (None: the reference itself); the rotor forces and their points turn with it.
    engine_rotation: Option<Matrix3<f64>>,
}

/// Where a body sits in the state a linear model is assembled about: the reference (`None`)
/// or a state at rest.
#[derive(Clone, Copy)]
struct Frame<'a> {
    body: &'a crate::model::Body,
    rotation: Option<Matrix3<f64>>,
}

impl Frame<'_> {
    /// The lever `r = P - COM` of a body-frame point, world.
    fn lever(&self, local_m: &Vector3<f64>) -> Vector3<f64> {
        match &self.rotation {
            None => self.body.world_point(local_m) - self.body.world_com(),
            Some(r) => r * (local_m - self.body.center_of_mass_m),
        }
    }

    /// A body-frame vector in world axes.
    fn turned(&self, local: &Vector3<f64>) -> Vector3<f64> {
        match &self.rotation {
            None => *local,
            Some(r) => r * local,
        }
    }

    /// The inertia about the centre of mass, world axes.
    fn inertia(&self) -> Matrix3<f64> {
        match &self.rotation {
            None => self.body.inertia_kg_m2,
            Some(r) => r * self.body.inertia_kg_m2 * r.transpose(),
        }
    }
}

/// A viscoelastic chain spring of the linear model: where its ends sit in `q` and its law.
#[derive(Debug, Clone)]
pub struct ViscoelasticSpring {
    /// The map of its engine-side end, `(dof, coefficient)` pairs.
    pub top: Vec<(usize, f64)>,
    /// The map of its receiver-side end.
    pub bottom: Vec<(usize, f64)>,
    /// Its law in N/m: `k_inf` and the branches `(k_j, tau_j)`.
    pub law: crate::material::PronySeries,
}

impl LinearModel {
    /// Adds to `z` (complex, over all DOFs) `k*(omega) - k_inf` of every viscoelastic spring:
    /// with [`LinearModel::stiffness`] (which holds `k_inf`) it makes the dynamic stiffness
    /// of the viscoelastic chains at `omega_rad_s`.
    pub fn add_viscoelastic_part(&self, z: &mut DMatrix<num_complex::Complex64>, omega_rad_s: f64) {
        for v in &self.viscoelastic {
            let extra = v.law.complex_modulus_pa(omega_rad_s) - v.law.relaxed_modulus_pa;
            let mut e: Row = v.top.clone();
            e.extend(v.bottom.iter().map(|&(i, c)| (i, -c)));
            for &(i, ci) in &e {
                for &(j, cj) in &e {
                    z[(i, j)] += extra * (ci * cj);
                }
            }
        }
    }
}

/// A static force on a body: which body (the index of its first DOF, 0 or 6), the lever of
/// its point from the centre of mass and the force, world.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StaticLoad {
    pub body: usize,
    pub lever_m: Vector3<f64>,
    pub force_n: Vector3<f64>,
}

/// The map of a body point's displacement along `n`: `[n, r x n]`.
fn axial_row(n: &Vector3<f64>, lever: &Vector3<f64>) -> RowVector6<f64> {
    let rn = lever.cross(n);
    RowVector6::new(n.x, n.y, n.z, rn.x, rn.y, rn.z)
}

fn offset_row(row: &RowVector6<f64>, start: usize) -> Row {
    row.iter()
        .enumerate()
        .map(|(i, &v)| (start + i, v))
        .filter(|(_, v)| *v != 0.0)
        .collect()
}

fn add_spring(matrix: &mut DMatrix<f64>, a: &Row, b: &Row, k: f64) {
    let mut e: Row = a.clone();
    e.extend(b.iter().map(|&(i, v)| (i, -v)));
    for &(i, vi) in &e {
        for &(j, vj) in &e {
            matrix[(i, j)] += k * vi * vj;
        }
    }
}

/// Two unit vectors normal to `d` (and to each other).
pub fn normal_pair(d: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let c = if d.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let p1 = (c - d * d.dot(&c)).normalize();
    (p1, d.cross(&p1))
}

impl LinearModel {
    /// Assembles the model's matrices about its unloaded reference, with the geometric
    /// stiffness of the linear static equilibrium's preload.
    pub fn assemble(model: &Model) -> LinearModel {
        let mut linear = Self::assemble_at(model, None);
        linear.add_preload_stiffness(model);
        linear.finish_glassy();
        linear
    }

    /// Assembles the model's matrices about the state at rest `rest` (its static balance,
    /// [`RestState::solve`]): the levers, the inertia and the rotor forces of the bodies as
    /// they sit there, and the geometric stiffness of the static forces there (lateral
    /// springs included). The DOFs are displacements from `rest`.
    pub fn about(model: &Model, rest: &RestState) -> LinearModel {
        let mut linear = Self::assemble_at(model, Some(rest));
        let loads = equilibrium::static_loads(model, rest);
        linear.add_geometric_stiffness(&loads);
        linear.finish_glassy();
        linear
    }

    /// The matrices without the geometric stiffness, about the reference or `rest`.
    fn assemble_at(model: &Model, rest: Option<&RestState>) -> LinearModel {
        let rotation = |b: &equilibrium::BodyRest| b.rotation.to_rotation_matrix().into_inner();
        let engine_frame = Frame {
            body: &model.engine,
            rotation: rest.map(|r| rotation(&r.engine)),
        };
        let receiver_body = matches!(model.receiver, Receiver::Body { .. });
        let nb = if receiver_body { 12 } else { 6 };
        let mut chain_start = Vec::new();
        let mut chain_len = Vec::new();
        let mut n = nb;
        for m in &model.mounts {
            chain_start.push(n);
            chain_len.push(m.interior_nodes());
            n += m.interior_nodes();
        }
        let dofs = Dofs {
            receiver_body,
            chain_start,
            chain_len,
            total: n,
        };
        let mut mass = DMatrix::zeros(n, n);
        let mut damping = DMatrix::zeros(n, n);
        let mut stiffness = DMatrix::zeros(n, n);
        let mut gravity = DVector::zeros(n);
        let mut body_stiffness = DMatrix::zeros(nb, nb);
        let mut body_damping = DMatrix::zeros(nb, nb);
        let g = model.gravity_m_s2;

        let put_body = |m: &mut DMatrix<f64>, gl: &mut DVector<f64>, start: usize, f: &Frame| {
            let inertia = f.inertia();
            for i in 0..3 {
                m[(start + i, start + i)] = f.body.mass_kg;
                gl[start + i] = f.body.mass_kg * g[i];
            }
            for i in 0..3 {
                for j in 0..3 {
                    m[(start + 3 + i, start + 3 + j)] = inertia[(i, j)];
                }
            }
        };
        put_body(&mut mass, &mut gravity, 0, &engine_frame);
        // The mean crank torques' reaction, turned with the engine, rolls it to its working
        // point.
        let mean_torque = engine_frame.turned(&model.static_engine_torque_n_m());
        for i in 0..3 {
            gravity[3 + i] += mean_torque[i];
        }
        let receiver_frame = match &model.receiver {
            Receiver::Body { body, ground } => {
                let frame = Frame {
                    body,
                    rotation: rest.and_then(|r| r.receiver.as_ref()).map(rotation),
                };
                put_body(&mut mass, &mut gravity, 6, &frame);
                for gs in ground {
                    let lever = frame.lever(&gs.point_m);
                    for axis in 0..3 {
                        let mut e = Vector3::zeros();
                        e[axis] = 1.0;
                        let row = offset_row(&axial_row(&e, &lever), 6);
                        add_spring(&mut body_stiffness, &row, &vec![], gs.stiffness_n_m[axis]);
                        add_spring(&mut body_damping, &row, &vec![], gs.damping_n_s_m[axis]);
                    }
                }
                Some(frame)
            }
            Receiver::Fixed => None,
        };

        let mut maps = Vec::new();
        let mut viscoelastic = Vec::new();
        for (mi, m) in model.mounts.iter().enumerate() {
            let d = m.direction.into_inner();
            let engine_lever = engine_frame.lever(&m.engine_point_m);
            let engine_axial = axial_row(&d, &engine_lever);
            let receiver_lever = match &receiver_frame {
                Some(f) => f.lever(&m.receiver_point_m),
                None => Vector3::zeros(),
            };
            let receiver_axial = receiver_frame.map(|_| axial_row(&d, &receiver_lever));
            // Lateral springs: two springs normal to d between the attachment points.
            let (p1, p2) = normal_pair(&d);
            for p in [p1, p2] {
                let top = offset_row(&axial_row(&p, &engine_lever), 0);
                let bottom = match receiver_frame {
                    Some(_) => offset_row(&axial_row(&p, &receiver_lever), 6),
                    None => vec![],
                };
                add_spring(&mut body_stiffness, &top, &bottom, m.lateral_stiffness_n_m);
            }
            // The chain.
            let start = dofs.chain_start[mi];
            let nodes = m.chain.node_masses_kg();
            let last = nodes.len() - 1;
            let node_row = |j: usize| -> Row {
                if j == 0 {
                    offset_row(&engine_axial, 0)
                } else if j == last {
                    match &receiver_axial {
                        Some(r) => offset_row(r, 6),
                        None => vec![],
                    }
                } else {
                    vec![(start + j - 1, 1.0)]
                }
            };
            for j in 1..last {
                mass[(start + j - 1, start + j - 1)] = nodes[j];
                gravity[start + j - 1] = nodes[j] * g.dot(&d);
            }
            for (j, (s, c)) in m.chain.springs().iter().zip(&m.dashpots_n_s_m).enumerate() {
                add_spring(
                    &mut stiffness,
                    &node_row(j),
                    &node_row(j + 1),
                    s.stiffness_n_m,
                );
                add_spring(&mut damping, &node_row(j), &node_row(j + 1), *c);
                if let Some(law) = m.chain.spring_law(j) {
                    viscoelastic.push(ViscoelasticSpring {
                        top: node_row(j),
                        bottom: node_row(j + 1),
                        law,
                    });
                }
            }
            maps.push(MountMaps {
                engine_axial,
                receiver_axial,
                engine_lever_m: engine_lever,
                receiver_lever_m: receiver_lever,
            });
        }
        let body_mass = mass.view((0, 0), (nb, nb)).into_owned();
        for i in 0..nb {
            for j in 0..nb {
                stiffness[(i, j)] += body_stiffness[(i, j)];
                damping[(i, j)] += body_damping[(i, j)];
            }
        }
        let glassy_stiffness = stiffness.clone();
        LinearModel {
            dofs,
            mass,
            damping,
            stiffness,
            gravity_load: gravity,
            body_mass,
            body_damping,
            body_stiffness,
            mounts: maps,
            viscoelastic,
            glassy_stiffness,
            engine_rotation: engine_frame.rotation,
        }
    }

    /// Sets [`LinearModel::glassy_stiffness`] from the finished stiffness.
    fn finish_glassy(&mut self) {
        let mut glassy = self.stiffness.clone();
        for v in &self.viscoelastic {
            let extra = v.law.glassy_modulus_pa() - v.law.relaxed_modulus_pa;
            add_spring(&mut glassy, &v.top, &v.bottom, extra);
        }
        self.glassy_stiffness = glassy;
    }

    /// Adds the geometric stiffness of the static preload. A force `f` fixed in direction,
    /// applied at a body point of lever `r`, has the moment `(R r) x f`; as the body turns by
    /// `theta`, that moment changes by `(theta x r) x f = [f]x [r]x theta`, a stiffness
    /// `-[f]x [r]x` on the rotation. The chains' and ground springs' static forces (gravity
    /// acts at the centres of mass, with no lever) make it; in equilibrium it is symmetric.
    /// The time domain has it through rapier's exact rotations, so the linear model must too.
    fn add_preload_stiffness(&mut self, model: &Model) {
        let Ok(q) = self.static_equilibrium() else {
            return;
        };
        let mut loads = Vec::new();
        for (mi, (m, maps)) in model.mounts.iter().zip(&self.mounts).enumerate() {
            let d = m.direction.into_inner();
            let n = m.chain.node_masses_kg().len();
            let node = |j: usize| -> f64 {
                if j == 0 {
                    (0..6).map(|i| maps.engine_axial[i] * q[i]).sum()
                } else if j == n - 1 {
                    match &maps.receiver_axial {
                        Some(r) => (0..6).map(|i| r[i] * q[6 + i]).sum(),
                        None => 0.0,
                    }
                } else {
                    q[self.dofs.chain_start[mi] + j - 1]
                }
            };
            let springs = m.chain.springs();
            let top = springs[0].stiffness_n_m * (node(0) - node(1));
            let bottom = springs[n - 2].stiffness_n_m * (node(n - 2) - node(n - 1));
            loads.push(StaticLoad {
                body: 0,
                lever_m: maps.engine_lever_m,
                force_n: -d * top,
            });
            if maps.receiver_axial.is_some() {
                loads.push(StaticLoad {
                    body: 6,
                    lever_m: maps.receiver_lever_m,
                    force_n: d * bottom,
                });
            }
        }
        if let Receiver::Body { body, ground } = &model.receiver {
            let com = body.world_com();
            for g in ground {
                let lever = body.world_point(&g.point_m) - com;
                let x = Vector3::new(q[6], q[7], q[8]);
                let theta = Vector3::new(q[9], q[10], q[11]);
                let displacement = x + theta.cross(&lever);
                let f = -displacement.component_mul(&g.stiffness_n_m);
                loads.push(StaticLoad {
                    body: 6,
                    lever_m: lever,
                    force_n: f,
                });
            }
        }
        self.add_geometric_stiffness(&loads);
    }

    /// Adds the geometric stiffness `-[f]x [r]x` of each static load (symmetrised) to the
    /// rotation blocks.
    fn add_geometric_stiffness(&mut self, loads: &[StaticLoad]) {
        let mut geometric = DMatrix::<f64>::zeros(self.dofs.bodies(), self.dofs.bodies());
        for load in loads {
            let k = -(skew(&load.force_n) * skew(&load.lever_m));
            for i in 0..3 {
                for j in 0..3 {
                    geometric[(load.body + 3 + i, load.body + 3 + j)] += k[(i, j)];
                }
            }
        }
        let sym = (&geometric + geometric.transpose()) * 0.5;
        let nb = self.dofs.bodies();
        for i in 0..nb {
            for j in 0..nb {
                self.stiffness[(i, j)] += sym[(i, j)];
                self.body_stiffness[(i, j)] += sym[(i, j)];
            }
        }
    }

    /// The static equilibrium under gravity: `K q = f_g`, with the chains condensed
    /// ([`LinearModel::solve_static`]).
    pub fn static_equilibrium(&self) -> Result<DVector<f64>> {
        let q = self
            .solve_static(&self.stiffness, &self.gravity_load)
            .ok_or_else(|| Error::Argument {
            argument: "scene".into(),
            reason: "the model has no static equilibrium: a rigid-body motion is free (add ground springs or mounts)".into(),
        })?;
        if q.iter().any(|x| !x.is_finite()) {
            return Err(Error::Argument {
                argument: "scene".into(),
                reason: "the static equilibrium is not finite: a rigid-body motion is free".into(),
            });
        }
        Ok(q)
    }

    /// Solves `k q = f` for a stiffness `k` of this model's layout (the chain blocks
    /// tridiagonal) by static condensation of the chains: a tridiagonal sweep per chain and
    /// a dense LU over the body DOFs only (docs/physics.md section 3). A matrix of another
    /// layout is solved by a dense LU. `None` if `k` is singular.
    pub fn solve_static(&self, k: &DMatrix<f64>, f: &DVector<f64>) -> Option<DVector<f64>> {
        condensation::solve(k, f, &self.dofs)
    }

    /// The dense LU solve of `k q = f` over all coordinates, the reference
    /// [`LinearModel::solve_static`] is checked against.
    pub fn solve_static_dense(&self, k: &DMatrix<f64>, f: &DVector<f64>) -> Option<DVector<f64>> {
        k.clone().lu().solve(f)
    }

    /// The largest stable steps of the explicit integrators: `(body_dt_s, chain_dt_s)`.
    ///
    /// Symplectic Euler with explicit dashpots is stable on a mode of circular frequency
    /// `omega` and modal decay rate `delta = zeta omega = phi^T C phi / (2 phi^T M phi)` for
    /// `h <= 2 / (sqrt(omega^2 + delta^2) + delta)`, which is the classical bound
    /// `omega h <= 2 (sqrt(1 + zeta^2) - zeta)`: the undamped `omega h < 2` when `zeta = 0`,
    /// and `h < 2 m / c` for a pure dashpot. The limit is the smallest over all modes, since
    /// a heavily damped slow mode can bind before the fastest one. For the bodies, the modes
    /// have every interior chain node held (the explicit coupling sees the first chain spring
    /// whole); for each chain, its modes with both ends held. Viscoelastic springs count with
    /// their glassy stiffness and no dashpot ([`LinearModel::glassy_stiffness`]): their
    /// branches are updated exactly, with a stiffness over a step at most the glassy one.
    pub fn stable_steps(&self) -> Result<(f64, f64)> {
        let nb = self.dofs.bodies();
        let body = stable_step(
            &self.glassy_stiffness.view((0, 0), (nb, nb)).into_owned(),
            &self.body_mass,
            &self.damping.view((0, 0), (nb, nb)).into_owned(),
        )?;
        let mut chain = f64::INFINITY;
        for (&s, &len) in self.dofs.chain_start.iter().zip(&self.dofs.chain_len) {
            if len == 0 {
                continue;
            }
            let block = |a: &DMatrix<f64>| a.view((s, s), (len, len)).into_owned();
            chain = chain.min(stable_step(
                &block(&self.glassy_stiffness),
                &block(&self.mass),
                &block(&self.damping),
            )?);
        }
        Ok((body, chain))
    }

    /// The largest stable body step with the stops of `contacts` (`(mount, contact stiffness
    /// N/m)` pairs) closed: [`LinearModel::stable_steps`]' body step with each contact
    /// stiffness added between its mount's attachment points along the axis. The contact's
    /// damping is left out: its rate `alpha k delta` vanishes at engagement and stays far
    /// below `2 m / h` at the penetrations of a snubber.
    pub fn stable_body_step_with_contacts(&self, contacts: &[(usize, f64)]) -> Result<f64> {
        let nb = self.dofs.bodies();
        let mut k = self.glassy_stiffness.view((0, 0), (nb, nb)).into_owned();
        for &(mi, stiffness) in contacts {
            let maps = &self.mounts[mi];
            let mut row = DVector::zeros(nb);
            for i in 0..6 {
                row[i] = maps.engine_axial[i];
            }
            if let Some(r) = &maps.receiver_axial {
                for i in 0..6 {
                    row[6 + i] = -r[i];
                }
            }
            k += &row * row.transpose() * stiffness;
        }
        stable_step(
            &k,
            &self.body_mass,
            &self.damping.view((0, 0), (nb, nb)).into_owned(),
        )
    }

    /// Natural modes: `(frequency_hz, damping_ratio, shape)`, ascending. The damping ratio is
    /// the modal one, `phi^T C phi / (2 omega phi^T M phi)`. Viscoelastic springs count with
    /// their relaxed stiffness and no damping here; [`LinearModel::modes_below`] evaluates
    /// them at each mode's own frequency.
    pub fn modes(&self) -> Vec<(f64, f64, DVector<f64>)> {
        self.modes_structured(&self.stiffness, &self.damping)
    }

    /// The natural modes of `(stiffness, M)`, with modal damping ratios from `damping`, by
    /// dense products over all coordinates: `L^-1` by a dense inverse of the mass matrix's
    /// Cholesky factor, `A = L^-1 K L^-T` and each mode's quadratic forms by dense products.
    /// The reference [`LinearModel::modes_structured`] (which [`LinearModel::modes`] uses) is
    /// checked against.
    pub fn modes_with(
        &self,
        stiffness: &DMatrix<f64>,
        damping: &DMatrix<f64>,
    ) -> Vec<(f64, f64, DVector<f64>)> {
        self.modes_dense(stiffness, damping)
    }

    fn modes_dense(
        &self,
        stiffness: &DMatrix<f64>,
        damping: &DMatrix<f64>,
    ) -> Vec<(f64, f64, DVector<f64>)> {
        let Some(chol) = self.mass.clone().cholesky() else {
            return Vec::new();
        };
        let l = chol.l();
        let Some(l_inv) = l.clone().try_inverse() else {
            return Vec::new();
        };
        let a = &l_inv * stiffness * l_inv.transpose();
        let a = (&a + a.transpose()) * 0.5;
        let Some(eig) = SymmetricEigen::try_new(a, f64::EPSILON, EIGEN_MAX_ITERATIONS) else {
            return Vec::new();
        };
        let mut modes: Vec<(f64, f64, DVector<f64>)> = eig
            .eigenvalues
            .iter()
            .zip(eig.eigenvectors.column_iter())
            .map(|(&lambda, y)| {
                let phi = l_inv.transpose() * y;
                let m = phi.dot(&(&self.mass * &phi));
                let c = phi.dot(&(damping * &phi));
                mode_entry(lambda, m, c, phi)
            })
            .collect();
        modes.sort_by(|a, b| a.0.total_cmp(&b.0));
        modes
    }

    /// The natural modes of `(stiffness, M)` with modal damping ratios from `damping`,
    /// ascending, as the dense [`LinearModel::modes_with`] gives them, computed with the mass matrix's layout: a
    /// dense block over the body DOFs and a diagonal over the chain nodes
    /// ([`LinearModel::mass`]). Its Cholesky factor `L` is then the body block's factor
    /// beside `sqrt(m_i)`, so `A = L^-1 K L^-T` is formed in `O(n^2)` (the chain entries
    /// are `K_ij / sqrt(m_i m_j)`) instead of by a dense inverse and two dense products, and
    /// each mode's `phi = L^-T y`, `phi^T M phi` and `phi^T C phi` cost `O(n)` with `C`'s
    /// nonzeros; the eigen solve of `A` is the same. Agrees with the dense
    /// [`LinearModel::modes_with`] to rounding (`tests/design.rs`). A mass matrix of another
    /// layout takes the dense path.
    pub fn modes_structured(
        &self,
        stiffness: &DMatrix<f64>,
        damping: &DMatrix<f64>,
    ) -> Vec<(f64, f64, DVector<f64>)> {
        let n = self.dofs.total;
        let nb = self.dofs.bodies();
        let m = &self.mass;
        let layout_holds = (0..n)
            .all(|i| (0..n).all(|j| i == j || (i < nb && j < nb) || m[(i, j)] == 0.0))
            && (nb..n).all(|i| m[(i, i)] > 0.0);
        if !layout_holds {
            return self.modes_dense(stiffness, damping);
        }
        let Some(body) = m.view((0, 0), (nb, nb)).into_owned().cholesky() else {
            return Vec::new();
        };
        let Some(w) = body.l().try_inverse() else {
            return Vec::new();
        };
        // `L^-1` is `w` on the body DOFs and `1 / sqrt(m_i)` on the chain nodes.
        let scale: Vec<f64> = (nb..n).map(|i| 1.0 / m[(i, i)].sqrt()).collect();
        let mut a = DMatrix::<f64>::zeros(n, n);
        let a_bb = &w * stiffness.view((0, 0), (nb, nb)) * w.transpose();
        a.view_mut((0, 0), (nb, nb)).copy_from(&a_bb);
        let mut a_bc = &w * stiffness.view((0, nb), (nb, n - nb));
        for (j, s) in scale.iter().enumerate() {
            a_bc.column_mut(j).scale_mut(*s);
        }
        a.view_mut((0, nb), (nb, n - nb)).copy_from(&a_bc);
        a.view_mut((nb, 0), (n - nb, nb))
            .copy_from(&a_bc.transpose());
        for j in nb..n {
            for i in nb..n {
                let k = stiffness[(i, j)];
                if k != 0.0 {
                    a[(i, j)] = scale[i - nb] * k * scale[j - nb];
                }
            }
        }
        for j in 0..n {
            for i in j + 1..n {
                let mean = 0.5 * (a[(i, j)] + a[(j, i)]);
                a[(i, j)] = mean;
                a[(j, i)] = mean;
            }
        }
        let Some(eig) = SymmetricEigen::try_new(a, f64::EPSILON, EIGEN_MAX_ITERATIONS) else {
            return Vec::new();
        };
        let c_entries: Vec<(usize, usize, f64)> = (0..n)
            .flat_map(|j| (0..n).map(move |i| (i, j)))
            .filter_map(|(i, j)| {
                let c = damping[(i, j)];
                (c != 0.0).then_some((i, j, c))
            })
            .collect();
        let w_t = w.transpose();
        let mut modes: Vec<(f64, f64, DVector<f64>)> = eig
            .eigenvalues
            .iter()
            .zip(eig.eigenvectors.column_iter())
            .map(|(&lambda, y)| {
                let mut phi = DVector::<f64>::zeros(n);
                let phi_b = &w_t * y.rows(0, nb);
                phi.rows_mut(0, nb).copy_from(&phi_b);
                for (i, s) in scale.iter().enumerate() {
                    phi[nb + i] = s * y[nb + i];
                }
                let body_mass = m.view((0, 0), (nb, nb));
                let mut modal_mass = phi_b.dot(&(body_mass * &phi_b));
                for i in nb..n {
                    modal_mass += m[(i, i)] * phi[i] * phi[i];
                }
                let modal_damping: f64 =
                    c_entries.iter().map(|&(i, j, c)| c * phi[i] * phi[j]).sum();
                mode_entry(lambda, modal_mass, modal_damping, phi)
            })
            .collect();
        modes.sort_by(|a, b| a.0.total_cmp(&b.0));
        modes
    }

    /// The stiffness and damping matrices with every viscoelastic spring evaluated at
    /// `omega_rad_s`: its storage stiffness `k'(omega)` in `K`, and its loss as the
    /// equivalent dashpot `k''(omega) / omega` in `C`.
    pub fn matrices_at(&self, omega_rad_s: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let mut k = self.stiffness.clone();
        let mut c = self.damping.clone();
        for v in &self.viscoelastic {
            let star = v.law.complex_modulus_pa(omega_rad_s);
            add_spring(
                &mut k,
                &v.top,
                &v.bottom,
                star.re - v.law.relaxed_modulus_pa,
            );
            if omega_rad_s > 0.0 {
                add_spring(&mut c, &v.top, &v.bottom, star.im / omega_rad_s);
            }
        }
        (k, c)
    }

    /// The natural modes up to `f_max_hz`, each with the viscoelastic springs evaluated at its
    /// own frequency, and the fixed-point iterations each took.
    ///
    /// Method: mode `i` (in ascending order) is the fixed point `f = f_i(K(f))`, where `K(f)`
    /// holds every viscoelastic spring's storage stiffness `k'(2 pi f)` and `f_i(K)` is the
    /// `i`-th natural frequency of `(K, M)`. Starting from the relaxed model's `f_i`, each
    /// iteration re-solves the eigenproblem at the last frequency, until the frequency changes
    /// by less than 1e-10 relative ([`MODE_TOLERANCE`]; at most [`MODE_MAX_ITERATIONS`]). Since
    /// `k'` rises slowly with frequency (its logarithmic slope is about `2 eta / pi`, 0.064
    /// for the rubber), the map is a contraction with a factor of about that slope over two, so
    /// it converges linearly (measured on the standard periodic scene below 700 Hz: 7 or 8
    /// iterations for every surge mode, 2 to 11 for the rigid-body modes, 47 for the lowest,
    /// the engine's lateral mode at 2.3 Hz, whose neighbour lies 11 % above it). The damping
    /// ratio uses the loss at the same frequency, as the dashpot `k'' / omega`. Without viscoelastic springs this is
    /// [`LinearModel::modes`] below `f_max_hz`, with zero iterations.
    pub fn modes_below(&self, f_max_hz: f64) -> Vec<(f64, f64, DVector<f64>, usize)> {
        let relaxed = self.modes();
        if self.viscoelastic.is_empty() {
            return relaxed
                .into_iter()
                .filter(|m| m.0 <= f_max_hz)
                .map(|(f, z, phi)| (f, z, phi, 0))
                .collect();
        }
        let mut out = Vec::new();
        for (i, (f0, _, _)) in relaxed.iter().enumerate() {
            if *f0 > f_max_hz {
                break;
            }
            let mut f = *f0;
            let mut iterations = 0;
            let mut mode = None;
            while iterations < MODE_MAX_ITERATIONS {
                let (k, c) = self.matrices_at(std::f64::consts::TAU * f);
                let modes = self.modes_structured(&k, &c);
                let Some(m) = modes.into_iter().nth(i) else {
                    break;
                };
                iterations += 1;
                let change = (m.0 - f).abs() / f.max(f64::MIN_POSITIVE);
                f = m.0;
                mode = Some(m);
                if change < MODE_TOLERANCE {
                    break;
                }
            }
            if let Some((f, zeta, phi)) = mode {
                if f <= f_max_hz {
                    out.push((f, zeta, phi, iterations));
                }
            }
        }
        out
    }
}

/// The relative change of a mode's frequency at which [`LinearModel::modes_below`] stops.
pub const MODE_TOLERANCE: f64 = 1e-10;
/// The most fixed-point iterations [`LinearModel::modes_below`] makes per mode.
pub const MODE_MAX_ITERATIONS: usize = 100;

/// One mode as the mode solvers return it, `(frequency in Hz, damping ratio, shape)`, from
/// its eigenvalue `lambda = omega^2` (negative rounding read as 0) and its modal mass
/// `phi^T M phi` and damping `phi^T C phi`: `zeta = c / (2 omega m)`, 0 for a rigid-body mode.
fn mode_entry(
    lambda: f64,
    modal_mass: f64,
    modal_damping: f64,
    phi: DVector<f64>,
) -> (f64, f64, DVector<f64>) {
    let omega = lambda.max(0.0).sqrt();
    let zeta = if omega > 0.0 {
        modal_damping / (2.0 * omega * modal_mass)
    } else {
        0.0
    };
    (omega / std::f64::consts::TAU, zeta, phi)
}

/// The iteration cap of the symmetric eigen solver. The matrices here are at most a few
/// hundred rows; the QR sweeps converge in a few per eigenvalue, so hitting the cap means a
/// matrix with non-finite or absurd entries.
const EIGEN_MAX_ITERATIONS: usize = 10_000;

/// The largest stable step of symplectic Euler with explicit dashpots on `M q'' + C q' + K q`
/// (M symmetric positive definite): the smallest over the undamped modes of
/// `2 / (sqrt(omega^2 + delta^2) + delta)`, with `delta` the modal decay rate. Infinite for a
/// system with neither stiffness nor damping.
fn stable_step(k: &DMatrix<f64>, m: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<f64> {
    let unsolvable = |reason: &str| Error::Argument {
        argument: "scene".into(),
        reason: format!("the stable time step cannot be found: {reason}"),
    };
    let chol = m
        .clone()
        .cholesky()
        .ok_or_else(|| unsolvable("the mass matrix is not positive definite"))?;
    let l_inv = chol
        .l()
        .try_inverse()
        .ok_or_else(|| unsolvable("the mass matrix is singular"))?;
    let a = &l_inv * k * l_inv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::try_new(a, f64::EPSILON, EIGEN_MAX_ITERATIONS)
        .ok_or_else(|| unsolvable("the eigen solver did not converge"))?;
    let mut step = f64::INFINITY;
    for (&lambda, y) in eig.eigenvalues.iter().zip(eig.eigenvectors.column_iter()) {
        let phi = l_inv.transpose() * y;
        let modal_mass = phi.dot(&(m * &phi));
        let decay = phi.dot(&(c * &phi)) / (2.0 * modal_mass);
        if !lambda.is_finite() || !decay.is_finite() {
            return Err(unsolvable("the matrices are not finite"));
        }
        let omega = lambda.max(0.0).sqrt();
        let rate = (omega * omega + decay * decay).sqrt() + decay.max(0.0);
        if rate > 0.0 {
            step = step.min(2.0 / rate);
        }
    }
    Ok(step)
}

/// The skew matrix `[r]x` with `[r]x v = r x v`.
pub fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}
