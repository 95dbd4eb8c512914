//! The torque roll axis and the decoupling of the modes of an engine on its mounts
//! (docs/physics.md, section 9).
//!
//! # Torque roll axis
//!
//! A free rigid body under a pure torque `T = T t` (unit axis `t`) keeps its centre of mass
//! still and starts turning with `alpha = I^-1 T`, `I` its inertia tensor about the centre of
//! mass. The torque roll axis (TRA) is the line through the centre of mass along
//! `u = I^-1 t / |I^-1 t|`. Unless `t` is a principal axis, `u` leans away from `t`, towards
//! the principal axis of least inertia.
//!
//! # Kinetic energy distribution
//!
//! In a mode of shape `phi` (kinetic energy `E = omega^2 phi^T M phi / 2` at the peak velocity),
//! coordinate `k` holds the share `e_k = phi_k (M phi)_k / (phi^T M phi)` of it. The shares add
//! up to one; a coordinate coupled to others by off-diagonal mass (the products of inertia)
//! can hold a slightly negative share. A mode is decoupled in coordinate `k` when `e_k` is
//! close to one. The coordinates are each body's centre-of-mass translation (x, y, z) and
//! rotation (about x, y, z), and each mount's interior chain nodes, summed per mount.
//!
//! # Distance from pure TRA roll
//!
//! Pure TRA roll is the shape `psi` that turns the engine by `I^-1 t` and moves nothing else.
//! The fraction of a mode's kinetic energy that is pure TRA roll is the mass-weighted
//! projection of its shape on `psi`:
//! `s = (phi^T M psi)^2 / ((phi^T M phi) (psi^T M psi)) = (theta . t)^2 / ((phi^T M phi) (t^T I^-1 t))`,
//! `theta` the engine's rotation in `phi` (only the engine block of `M` meets `psi`, and it
//! gives `theta^T I I^-1 t`). `s = 1` for a mode that turns the engine about the TRA and
//! nothing else; by Cauchy-Schwarz `0 <= s <= 1`. The roll mode is the mode of largest `s`;
//! how far it is from pure TRA roll is `1 - s`, and the angle between `theta` and `u`.
//!
//! # Near-degenerate groups
//!
//! Modes whose frequencies lie within a small relative gap of their neighbour (for example the
//! four mounts' surge modes, a few tenths of a hertz apart) are reported as a group: any mix
//! of them is nearly a mode too, so the group's summed energy distribution is what is
//! meaningful, and each member is described by its pattern, the signed mean displacement of
//! each mount's chain (which mounts move in phase).

use nalgebra::{DVector, Matrix3, Unit, Vector3};

use crate::linear::LinearModel;

/// The torque roll axis of a body of inertia `inertia_kg_m2` (about its centre of mass) under a
/// torque about `torque_axis`: `I^-1 t`, normalised. None if the inertia is singular.
pub fn torque_roll_axis(
    inertia_kg_m2: &Matrix3<f64>,
    torque_axis: &Unit<Vector3<f64>>,
) -> Option<Unit<Vector3<f64>>> {
    let alpha = inertia_kg_m2.try_inverse()? * torque_axis.into_inner();
    Unit::try_new(alpha, f64::EPSILON)
}

/// The angle between two axes, either sense, degrees.
pub fn axis_angle_deg(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let c = a.dot(b).abs() / (a.norm() * b.norm());
    c.min(1.0).acos().to_degrees()
}

/// A mode's kinetic energy shares over the model's coordinates (they add up to one).
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyShares {
    /// The engine's x, y, z translation and rotation about x, y, z.
    pub engine: [f64; 6],
    /// The receiver's, if it is a body.
    pub receiver: Option<[f64; 6]>,
    /// Each mount's interior chain nodes, summed.
    pub mounts: Vec<f64>,
}

impl EnergyShares {
    /// The shares of the body coordinates in `q` order: the engine's six, then the
    /// receiver's six if it is a body.
    pub fn bodies(&self) -> Vec<f64> {
        let mut v = self.engine.to_vec();
        if let Some(r) = &self.receiver {
            v.extend_from_slice(r);
        }
        v
    }

    /// The engine's total share.
    pub fn engine_total(&self) -> f64 {
        self.engine.iter().sum()
    }

    /// The receiver's total share (zero for a fixed receiver).
    pub fn receiver_total(&self) -> f64 {
        self.receiver.map_or(0.0, |r| r.iter().sum())
    }

    /// The mounts' chains' total share.
    pub fn mounts_total(&self) -> f64 {
        self.mounts.iter().sum()
    }
}

/// The kinetic energy distribution of the mode `shape` over the coordinates of `linear`:
/// `e_k = phi_k (M phi)_k / (phi^T M phi)`.
pub fn kinetic_energy_shares(linear: &LinearModel, shape: &DVector<f64>) -> EnergyShares {
    let m_phi = &linear.mass * shape;
    let total = shape.dot(&m_phi);
    let share = |k: usize| {
        if total > 0.0 {
            shape[k] * m_phi[k] / total
        } else {
            0.0
        }
    };
    let six = |at: usize| std::array::from_fn(|i| share(at + i));
    EnergyShares {
        engine: six(0),
        receiver: linear.dofs.receiver_body.then(|| six(6)),
        mounts: linear
            .dofs
            .chain_start
            .iter()
            .zip(&linear.dofs.chain_len)
            .map(|(&s, &len)| (s..s + len).map(share).sum())
            .collect(),
    }
}

/// The engine's inertia tensor about its centre of mass as the linear model holds it, kg m^2.
pub fn engine_inertia_kg_m2(linear: &LinearModel) -> Matrix3<f64> {
    linear.mass.fixed_view::<3, 3>(3, 3).into_owned()
}

/// The fraction of the kinetic energy of the mode `shape` that is pure roll about the torque
/// roll axis of `torque_axis`: `(theta . t)^2 / ((phi^T M phi) (t^T I^-1 t))`, between 0 and 1.
/// Zero if nothing moves or the engine's inertia is singular.
pub fn tra_roll_share(
    linear: &LinearModel,
    shape: &DVector<f64>,
    torque_axis: &Unit<Vector3<f64>>,
) -> f64 {
    let total_energy = shape.dot(&(&linear.mass * shape));
    let Some(inverse) = engine_inertia_kg_m2(linear).try_inverse() else {
        return 0.0;
    };
    let t = torque_axis.into_inner();
    let roll_energy = t.dot(&(inverse * t));
    if !(total_energy > 0.0 && roll_energy > 0.0) {
        return 0.0;
    }
    engine_rotation(shape).dot(&t).powi(2) / (total_energy * roll_energy)
}

/// The engine's rotation vector in `shape` (its rad part per unit of the shape).
pub fn engine_rotation(shape: &DVector<f64>) -> Vector3<f64> {
    Vector3::new(shape[3], shape[4], shape[5])
}

/// Each mount's signed mean chain displacement in `shape`, `sum_j m_j u_j / sum_j m_j` over
/// its interior nodes, scaled so the largest magnitude is one and positive. A mount without
/// interior nodes counts the mean of its end displacements along its axis. All zero if no
/// mount moves.
pub fn mount_pattern(linear: &LinearModel, shape: &DVector<f64>) -> Vec<f64> {
    let mut values: Vec<f64> = linear
        .dofs
        .chain_start
        .iter()
        .zip(&linear.dofs.chain_len)
        .zip(&linear.mounts)
        .map(|((&s, &len), maps)| {
            if len == 0 {
                let top: f64 = (0..6).map(|i| maps.engine_axial[i] * shape[i]).sum();
                let bottom: f64 = maps
                    .receiver_axial
                    .map_or(0.0, |r| (0..6).map(|i| r[i] * shape[6 + i]).sum());
                return 0.5 * (top + bottom);
            }
            let mass: f64 = (s..s + len).map(|i| linear.mass[(i, i)]).sum();
            (s..s + len)
                .map(|i| linear.mass[(i, i)] * shape[i])
                .sum::<f64>()
                / mass
        })
        .collect();
    let largest = values
        .iter()
        .copied()
        .max_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap_or(0.0);
    if largest != 0.0 {
        for v in &mut values {
            *v /= largest;
        }
    }
    values
}

/// Groups of near-degenerate modes: runs of consecutive frequencies (ascending) in which each
/// is within `relative_gap` of the one before (`f_(i+1) - f_i <= relative_gap f_i`). Returns
/// the index ranges of the runs with two or more modes.
pub fn near_degenerate_groups(
    frequencies_hz: &[f64],
    relative_gap: f64,
) -> Vec<std::ops::Range<usize>> {
    let mut groups = Vec::new();
    let mut start = 0;
    for i in 1..=frequencies_hz.len() {
        let joins = i < frequencies_hz.len()
            && frequencies_hz[i] - frequencies_hz[i - 1] <= relative_gap * frequencies_hz[i - 1];
        if !joins {
            if i - start >= 2 {
                groups.push(start..i);
            }
            start = i;
        }
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_are_runs_of_close_neighbours() {
        let f = [
            2.4, 2.66, 6.53, 6.54, 7.9, 132.5, 132.8, 132.9, 132.93, 140.0,
        ];
        assert_eq!(near_degenerate_groups(&f, 0.01), vec![2..4, 5..9]);
        assert!(near_degenerate_groups(&f, 0.0).is_empty());
    }

    #[test]
    fn the_tra_of_a_principal_axis_is_that_axis() {
        let inertia = Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 5.0));
        let tra = torque_roll_axis(&inertia, &Vector3::y_axis()).expect("regular");
        assert!(axis_angle_deg(&tra, &Vector3::y()) < 1e-12);
    }
}
