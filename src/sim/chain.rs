//! A mount's lumped chain integrated by mountsim's own symplectic Euler, sub-stepped inside
//! each rigid-body step.

use crate::model::MountModel;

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
            u_m,
        }
    }

    /// Advances the interior nodes over one body step of `substeps` steps of `h_s`, with the
    /// ends moving as `u(tau) = u + tau v` from the bodies' state at the start of the step.
    /// Each sub-step is symplectic Euler: forces from the current state, velocities kicked,
    /// then positions drifted with the new velocities.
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
        for j in 0..substeps {
            let tau = j as f64 * h_s;
            self.u_m[0] = top.0 + tau * top.1;
            self.v_m_s[0] = top.1;
            self.u_m[last] = bottom.0 + tau * bottom.1;
            self.v_m_s[last] = bottom.1;
            for i in 0..last {
                self.forces[i] = self.stiffness[i] * (self.u_m[i] - self.u_m[i + 1])
                    + self.damping[i] * (self.v_m_s[i] - self.v_m_s[i + 1]);
            }
            for i in 1..last {
                let a = (self.forces[i - 1] - self.forces[i]) * self.inverse_mass[i]
                    + self.gravity_axial_m_s2;
                self.v_m_s[i] += h_s * a;
                self.u_m[i] += h_s * self.v_m_s[i];
            }
            top_sum += self.forces[0];
            bottom_sum += self.forces[last - 1];
        }
        EndForces {
            top_n: top_sum / substeps as f64,
            bottom_n: bottom_sum / substeps as f64,
        }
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
