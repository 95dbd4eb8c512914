//! The energy balance of a run, kept step by step (docs/physics.md, section 14).
//!
//! Symplectic Euler kicks the velocities with the forces at the step's positions, then
//! drifts the positions with the new velocities. With the product-form kinetic energy
//! `m v_(n-1/2) . v_(n+1/2) / 2` (the velocities before and after step `n`) and the potential
//! energy at `x_n`, the change of energy from one step to the next is exactly the trapezoidal
//! work `(F_n + F_(n+1)) / 2 . (x_(n+1) - x_n)` of the forces not in the potential, for any
//! forces and a quadratic potential. Each work term below is that trapezoid, so the residual
//! of the balance is what the time loop does not integrate exactly: the rigid bodies'
//! rotations (a potential that is not quadratic in the angles, the world inertia that turns
//! with the body), and the coupling of the sub-stepped chains to the bodies (the chains' ends
//! follow the attachment points linearly over a body step, the bodies feel the chains' mean
//! force). Both are second order in the step.
//!
//! Nothing here allocates after the start: the ground springs' previous states are a buffer
//! sized once.

use nalgebra::Vector3;

use crate::record::{Dissipation, EnergyBalance};

/// The running sums at one step, and the stored energy there.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Totals {
    /// The instant, s.
    pub time_s: f64,
    /// The excitation's work on the engine, J.
    pub input_work_j: f64,
    /// The work the chains' ends did on the chains, J.
    pub chain_end_work_j: f64,
    /// The energy stored in the chains, J.
    pub chain_stored_j: f64,
    /// The snubbers' dissipated energy, J.
    pub snubbers_j: f64,
    /// The ground dashpots' dissipated energy, J.
    pub ground_j: f64,
    /// Everything stored: the chains, the bodies' kinetic energy, the potential energy of
    /// the springs between the bodies and of gravity, J.
    pub stored_j: f64,
}

/// What the time loop keeps for the balance.
#[derive(Debug, Clone, Default)]
pub(super) struct EnergyAccount {
    /// The excitation's work on the engine so far, J.
    pub input_work_j: f64,
    /// The ground dashpots' dissipation so far, J.
    pub ground_j: f64,
    /// The excitation's force and moment about the engine's centre of mass at the last step.
    pub previous_input: Option<(Vector3<f64>, Vector3<f64>)>,
    /// Each ground spring's point and dashpot force at the last step.
    pub previous_ground: Vec<Option<(Vector3<f64>, Vector3<f64>)>>,
    /// The bodies' product-form kinetic energy at the last step's positions, J.
    pub body_kinetic_j: f64,
    /// The potential energy at the last step's positions: gravity on the bodies, the lateral
    /// and ground springs, the closed stops, J.
    pub body_potential_j: f64,
    /// The bodies' largest kinetic energy so far, J.
    pub peak_kinetic_j: f64,
    /// The totals after the first step, where the balance starts.
    pub start: Option<Totals>,
}

impl EnergyAccount {
    /// An account for a receiver with `ground_springs` ground springs.
    pub fn new(ground_springs: usize) -> Self {
        EnergyAccount {
            previous_ground: vec![None; ground_springs],
            ..Default::default()
        }
    }

    /// Adds the excitation's work over the step that brought the engine to this step's
    /// positions, the trapezoid of the force `force` and moment `moment` (about the centre of
    /// mass) between the previous step and this one over the displacement `displacement_m`
    /// and the rotation `rotation_rad`.
    pub fn add_input(
        &mut self,
        force: Vector3<f64>,
        moment: Vector3<f64>,
        displacement_m: Vector3<f64>,
        rotation_rad: Vector3<f64>,
    ) {
        if let Some((f0, m0)) = self.previous_input {
            self.input_work_j +=
                0.5 * ((f0 + force).dot(&displacement_m) + (m0 + moment).dot(&rotation_rad));
        }
        self.previous_input = Some((force, moment));
    }

    /// Adds ground spring `i`'s dashpot dissipation since the previous step: the trapezoid of
    /// its force on the receiver `force` at the point `point_m`.
    pub fn add_ground(&mut self, i: usize, point_m: Vector3<f64>, force: Vector3<f64>) {
        if let Some(Some((p0, f0))) = self.previous_ground.get(i) {
            self.ground_j -= 0.5 * (f0 + force).dot(&(point_m - p0));
        }
        if let Some(slot) = self.previous_ground.get_mut(i) {
            *slot = Some((point_m, force));
        }
    }

    /// The balance from `start` to `now`.
    pub fn balance(&self, start: &Totals, now: &Totals) -> EnergyBalance {
        let input = now.input_work_j - start.input_work_j;
        let mounts = (now.chain_end_work_j - start.chain_end_work_j)
            - (now.chain_stored_j - start.chain_stored_j);
        let snubbers = now.snubbers_j - start.snubbers_j;
        let ground = now.ground_j - start.ground_j;
        let total = mounts + snubbers + ground;
        let stored = now.stored_j - start.stored_j;
        let residual = input - total - stored;
        let scale = input
            .abs()
            .max(total.abs())
            .max(stored.abs())
            .max(self.peak_kinetic_j);
        EnergyBalance {
            window_s: [start.time_s, now.time_s],
            input_work_j: input,
            dissipated_j: Dissipation {
                mounts,
                snubbers,
                ground,
                total,
            },
            stored_change_j: stored,
            residual_j: residual,
            relative_residual: if scale > 0.0 { residual / scale } else { 0.0 },
        }
    }
}
