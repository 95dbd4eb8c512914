//! A mount's lumped chain integrated by mountsim's own symplectic Euler, sub-stepped inside
//! each rigid-body step.
//!
//! A viscoelastic spring's force is `k_inf e + sum_j s_j` (`e` its compression). Each branch
//! force `s_j` is an internal variable, advanced every sub-step with the exact exponential
//! update of [`crate::material::viscoelastic::MaxwellStep`] over the compression increment
//! since the previous sub-step: `s_j <- exp(-h / tau_j) s_j + k_j tau_j (1 - exp(-h / tau_j))
//! de / h`. The update is unconditionally stable whatever `h / tau_j`, and its stiffness over
//! a step is at most `k_j`, so the stable step is that of the glassy spring
//! ([`crate::linear::LinearModel::stable_steps`]). A run starts at the relaxed static
//! equilibrium with every branch force zero.
//!
//! # Energy
//!
//! The chain keeps the work its two end nodes did on it, the trapezoidal sum of the end
//! springs' forces over the ends' displacements from sub-step to sub-step (across the body
//! steps too). Its stored energy ([`ChainState::stored_energy_j`]) is taken at the last
//! sub-step whose forces were evaluated, with symplectic Euler's product-form kinetic energy
//! `m v_(j-1/2) v_(j+1/2) / 2`; with it, the work of the ends less the change of the stored
//! energy is, to rounding, what the dashpots and the Maxwell branches dissipated
//! (docs/physics.md, section 14).

use crate::material::viscoelastic::MaxwellStep;
use crate::material::PronyTerm;
use crate::model::MountModel;

/// The Maxwell branches of one viscoelastic spring.
#[derive(Debug, Clone)]
struct Branches {
    /// The spring's index in the chain.
    spring: usize,
    /// The branches `(k_j, tau_j)`, N/m and s.
    terms: Vec<PronyTerm>,
    /// Their update coefficients for the current sub-step.
    steps: Vec<MaxwellStep>,
    /// The branch forces, N.
    forces_n: Vec<f64>,
    /// The spring's compression at the last update, m.
    compression_m: f64,
}

/// The state of one chain: axial displacements and velocities of every node along `d`
/// (nodes 0 and N are the attachment ends, prescribed by the bodies).
#[derive(Debug, Clone)]
pub struct ChainState {
    /// Node displacements from the unloaded state, m.
    pub u_m: Vec<f64>,
    /// Node velocities, m/s.
    pub v_m_s: Vec<f64>,
    stiffness: Vec<f64>,
    damping: Vec<f64>,
    inverse_mass: Vec<f64>,
    gravity_axial_m_s2: f64,
    forces: Vec<f64>,
    branches: Vec<Branches>,
    branch_step_s: f64,
    /// The work the end nodes have done on the chain so far, J.
    end_work_j: f64,
    /// The end springs' forces and the end nodes' displacements at the last sub-step:
    /// `[f_top, f_bottom, u_top, u_bottom]`.
    previous_ends: Option<[f64; 4]>,
}

/// The end forces of a chain over one body step: the compression of its first and last
/// springs, averaged over the sub-steps, N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndForces {
    /// First spring (engine side).
    pub top_n: f64,
    /// Last spring (receiver side).
    pub bottom_n: f64,
}

impl ChainState {
    /// A chain at rest with node displacements `u_m` (from the static equilibrium).
    pub fn new(mount: &MountModel, u_m: Vec<f64>, gravity_axial_m_s2: f64) -> Self {
        let n = u_m.len();
        ChainState {
            v_m_s: vec![0.0; n],
            stiffness: mount
                .chain
                .springs()
                .iter()
                .map(|s| s.stiffness_n_m)
                .collect(),
            damping: mount.dashpots_n_s_m.clone(),
            inverse_mass: mount
                .chain
                .node_masses_kg()
                .iter()
                .map(|m| 1.0 / m)
                .collect(),
            gravity_axial_m_s2,
            forces: vec![0.0; n - 1],
            branches: (0..n - 1)
                .filter_map(|i| {
                    mount.chain.spring_law(i).map(|law| Branches {
                        spring: i,
                        steps: Vec::new(),
                        forces_n: vec![0.0; law.terms.len()],
                        terms: law.terms,
                        compression_m: u_m[i] - u_m[i + 1],
                    })
                })
                .collect(),
            branch_step_s: f64::NAN,
            end_work_j: 0.0,
            previous_ends: None,
            u_m,
        }
    }

    /// The branch forces of every viscoelastic spring, N: `(spring, forces)`.
    pub fn branch_forces_n(&self) -> impl Iterator<Item = (usize, &[f64])> + '_ {
        self.branches
            .iter()
            .map(|b| (b.spring, b.forces_n.as_slice()))
    }

    /// Advances the interior nodes over one body step of `substeps` steps of `h_s`, with the
    /// ends moving as `u(tau) = u + tau v` from the bodies' state at the body instant `t`.
    /// Each sub-step is symplectic Euler: forces from the current state, velocities kicked,
    /// then positions drifted with the new velocities.
    ///
    /// The sub-steps are centred on `t`: they start at `tau = -(substeps - 1) h / 2`, so that
    /// the end forces, averaged over the sub-steps, stand for the instant `t` at which the
    /// bodies' symplectic Euler step applies them (and the recorders report them). Starting
    /// at `tau = 0` put them `(substeps - 1) h / 2` ahead of the bodies: with 3 sub-steps of
    /// 1.67e-5 s, the recorded accelerations led the linear model's swept response by
    /// 16.7 us (3.6 degrees at 600 Hz).
    pub fn advance(
        &mut self,
        top: (f64, f64),
        bottom: (f64, f64),
        h_s: f64,
        substeps: usize,
    ) -> EndForces {
        let n = self.u_m.len();
        let last = n - 1;
        let mut top_sum = 0.0;
        let mut bottom_sum = 0.0;
        if h_s != self.branch_step_s {
            for b in &mut self.branches {
                b.steps = b.terms.iter().map(|t| MaxwellStep::new(t, h_s)).collect();
            }
            self.branch_step_s = h_s;
        }
        let first_tau = -0.5 * (substeps as f64 - 1.0) * h_s;
        for j in 0..substeps {
            let tau = first_tau + j as f64 * h_s;
            self.u_m[0] = top.0 + tau * top.1;
            self.v_m_s[0] = top.1;
            self.u_m[last] = bottom.0 + tau * bottom.1;
            self.v_m_s[last] = bottom.1;
            for i in 0..last {
                self.forces[i] = self.stiffness[i] * (self.u_m[i] - self.u_m[i + 1])
                    + self.damping[i] * (self.v_m_s[i] - self.v_m_s[i + 1]);
            }
            for b in &mut self.branches {
                let i = b.spring;
                let compression = self.u_m[i] - self.u_m[i + 1];
                let increment = compression - b.compression_m;
                b.compression_m = compression;
                let mut sum = 0.0;
                for (force, step) in b.forces_n.iter_mut().zip(&b.steps) {
                    *force = step.advance(*force, increment);
                    sum += *force;
                }
                self.forces[i] += sum;
            }
            for i in 1..last {
                let a = (self.forces[i - 1] - self.forces[i]) * self.inverse_mass[i]
                    + self.gravity_axial_m_s2;
                self.v_m_s[i] += h_s * a;
                self.u_m[i] += h_s * self.v_m_s[i];
            }
            let ends = [
                self.forces[0],
                self.forces[last - 1],
                self.u_m[0],
                self.u_m[last],
            ];
            if let Some([f0, f1, u0, u1]) = self.previous_ends {
                // The first spring pushes back on the top end, the last on the bottom end.
                self.end_work_j +=
                    0.5 * (f0 + ends[0]) * (ends[2] - u0) - 0.5 * (f1 + ends[1]) * (ends[3] - u1);
            }
            self.previous_ends = Some(ends);
            top_sum += self.forces[0];
            bottom_sum += self.forces[last - 1];
        }
        EndForces {
            top_n: top_sum / substeps as f64,
            bottom_n: bottom_sum / substeps as f64,
        }
    }

    /// The work the end nodes have done on the chain so far, J (trapezoidal in the end
    /// springs' forces over the ends' displacements, sub-step by sub-step).
    pub fn end_work_j(&self) -> f64 {
        self.end_work_j
    }

    /// The energy stored in the chain at the last sub-step whose forces were evaluated, J:
    /// the interior nodes' product-form kinetic energy `m v_(j-1/2) v_(j+1/2) / 2`, the
    /// springs' elastic energy, the Maxwell branches' `s^2 / (2 k_j)`, and the interior
    /// nodes' gravitational energy from the unloaded state. Before the first sub-step, that
    /// of the present state.
    pub fn stored_energy_j(&self) -> f64 {
        let n = self.u_m.len();
        let last = n - 1;
        // The state the last sub-step's forces came from: the drift and the kick undone.
        let h = if self.previous_ends.is_some() {
            self.branch_step_s
        } else {
            0.0
        };
        let u = |i: usize| {
            if i == 0 || i == last {
                self.u_m[i]
            } else {
                self.u_m[i] - h * self.v_m_s[i]
            }
        };
        let mut e = 0.0;
        for i in 1..last {
            let m = 1.0 / self.inverse_mass[i];
            let a = (self.forces[i - 1] - self.forces[i]) * self.inverse_mass[i]
                + self.gravity_axial_m_s2;
            let v = self.v_m_s[i];
            e += 0.5 * m * v * (v - h * a) - m * self.gravity_axial_m_s2 * u(i);
        }
        for (i, k) in self.stiffness.iter().enumerate() {
            e += 0.5 * k * (u(i) - u(i + 1)).powi(2);
        }
        for b in &self.branches {
            for (s, t) in b.forces_n.iter().zip(&b.terms) {
                if t.modulus_pa > 0.0 {
                    // The lumped law's moduli are N/m.
                    e += 0.5 * s * s / t.modulus_pa;
                }
            }
        }
        e
    }

    /// The first non-finite or out-of-bound interior node: `(node, displacement)`.
    pub fn first_bad_node(&self, bound_m: f64) -> Option<(usize, f64)> {
        self.u_m
            .iter()
            .enumerate()
            .find(|(_, u)| !(u.is_finite() && u.abs() < bound_m))
            .map(|(i, u)| (i, *u))
    }

    /// Elastic energy of the springs with node displacements `u_m`, J.
    pub fn elastic_energy_of(&self, u_m: &[f64]) -> f64 {
        self.stiffness
            .iter()
            .enumerate()
            .map(|(i, k)| 0.5 * k * (u_m[i] - u_m[i + 1]).powi(2))
            .sum()
    }

    /// Kinetic energy of the interior nodes with velocities `v_m_s`, J.
    pub fn kinetic_energy_with(&self, v_m_s: &[f64]) -> f64 {
        let last = self.u_m.len() - 1;
        (1..last)
            .map(|i| 0.5 * v_m_s[i] * v_m_s[i] / self.inverse_mass[i])
            .sum()
    }

    /// Gravitational potential energy of the interior nodes relative to the unloaded state, J
    /// (a node displaced by `u` along `d` drops by `u g.d`).
    pub fn gravity_energy_j(&self) -> f64 {
        let last = self.u_m.len() - 1;
        (1..last)
            .map(|i| -self.u_m[i] * self.gravity_axial_m_s2 / self.inverse_mass[i])
            .sum()
    }
}
