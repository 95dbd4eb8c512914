//! The steady-state response at constant speed, order by order.

use nalgebra::{DMatrix, DVector, Vector3};
use num_complex::Complex64;

use super::LinearModel;
use crate::model::{rpm_to_rad_s, Model, MountModel};
use crate::tmm::TransferMatrix;

/// The response at one order.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderResponse {
    /// The order n.
    pub order: f64,
    /// Its frequency `n rpm / 60`, Hz.
    pub frequency_hz: f64,
    /// Each mount's transmitted acceleration phasor (receiver at the bottom point, along
    /// `d`), m/s^2; zero for a fixed receiver.
    pub transmitted_m_s2: Vec<Complex64>,
    /// Each mount's bottom force phasor (force on the receiver along `d`), N.
    pub bottom_force_n: Vec<Complex64>,
    /// The engine's centre-of-mass acceleration phasor, m/s^2.
    pub engine_acceleration_m_s2: Vector3<Complex64>,
    /// Each mount's compression phasor: the relative displacement of its engine point
    /// towards its receiver point along `d`, m (what a snubber's gaps are compared with).
    pub compression_m: Vec<Complex64>,
}

/// The steady state at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyPoint {
    /// Crank speed, rpm.
    pub rpm: f64,
    /// One entry per distinct order.
    pub orders: Vec<OrderResponse>,
}

/// The RMS of a sum of harmonics of distinct frequencies: `sqrt(sum |a|^2 / 2)`.
pub fn harmonic_rms(amplitudes: impl Iterator<Item = f64>) -> f64 {
    amplitudes.map(|a| 0.5 * a * a).sum::<f64>().sqrt()
}

impl SteadyPoint {
    /// Mount `i`'s transmitted acceleration RMS over all orders, m/s^2.
    pub fn transmitted_rms_m_s2(&self, i: usize) -> f64 {
        harmonic_rms(self.orders.iter().map(|o| o.transmitted_m_s2[i].norm()))
    }

    /// Mount `i`'s bottom force RMS (dynamic part) over all orders, N.
    pub fn bottom_force_rms_n(&self, i: usize) -> f64 {
        harmonic_rms(self.orders.iter().map(|o| o.bottom_force_n[i].norm()))
    }

    /// The RMS over all mounts: `sqrt(mean_i rms_i^2)`, m/s^2.
    pub fn overall_transmitted_rms_m_s2(&self, mounts: usize) -> f64 {
        crate::metrics::rms_over_mounts((0..mounts).map(|i| self.transmitted_rms_m_s2(i).powi(2)))
    }

    /// The engine's centre-of-mass acceleration RMS (vector magnitude), m/s^2.
    pub fn engine_rms_m_s2(&self) -> f64 {
        harmonic_rms(
            self.orders
                .iter()
                .map(|o| o.engine_acceleration_m_s2.norm()),
        )
    }
}

/// The complex stiffness `k*(omega)` of spring `j` of a mount's chain: `k + i omega c` with
/// its dashpot, or the law's `k*(omega)` for a viscoelastic spring (whose dashpot is zero).
fn spring_stiffness(mount: &MountModel, j: usize, omega: f64) -> Complex64 {
    let s = &mount.chain.springs()[j];
    match s.relaxation {
        Some(_) => mount
            .chain
            .spring_stiffness_n_m(j, omega, crate::tmm::Damping::Hysteretic),
        None => Complex64::new(s.stiffness_n_m, omega * mount.dashpots_n_s_m[j]),
    }
}

/// The transfer matrix of a chain without its end masses at `omega`:
/// `S(k*_(N-1)) M(m_(N-1)) ... M(m_1) S(k*_0)`. Each factor changes one row of the product:
/// `S(k*)` takes `1 / k*` times the force row from the displacement row, `M(m)` adds
/// `omega^2 m` times the displacement row to the force row, so the sweep costs two
/// complex multiply-adds per factor instead of a 2x2 product.
fn inner_chain_matrix(mount: &MountModel, omega: f64) -> TransferMatrix {
    let masses = mount.chain.node_masses_kg();
    let one = Complex64::new(1.0, 0.0);
    let zero = Complex64::new(0.0, 0.0);
    let (mut a, mut b, mut c, mut d) = (one, zero, zero, one);
    let last = masses.len() - 1;
    for j in 0..mount.chain.springs().len() {
        let flexibility = -one / spring_stiffness(mount, j, omega);
        a += flexibility * c;
        b += flexibility * d;
        if j + 1 < last {
            let inertia = omega * omega * masses[j + 1];
            c += a * inertia;
            d += b * inertia;
        }
    }
    TransferMatrix::new(a, b, c, d)
}

/// For each mount, the first earlier mount with the same chain and dashpots (whose condensed
/// chain it can share at every frequency), or `None`.
fn same_chain_as(model: &Model) -> Vec<Option<usize>> {
    model
        .mounts
        .iter()
        .enumerate()
        .map(|(i, m)| {
            model.mounts[..i]
                .iter()
                .position(|o| o.chain == m.chain && o.dashpots_n_s_m == m.dashpots_n_s_m)
        })
        .collect()
}

impl LinearModel {
    /// The generalised force on the body DOFs of the rotors and torques of one order at crank
    /// speed `omega_rad_s`: `[F; r x F + M]` on the engine (`M` the torques' block moment), all
    /// turned with the engine in the state linearised about.
    pub fn excitation(&self, model: &Model, order: f64, omega_rad_s: f64) -> DVector<Complex64> {
        let mut f = DVector::zeros(self.dofs.bodies());
        for r in model.rotors.iter().filter(|r| r.order == order) {
            let mut force = r.force_phasor(omega_rad_s, model.speed.theta0_rad());
            let mut lever = r.point_m - model.engine.center_of_mass_m;
            if let Some(turn) = &self.engine_rotation {
                let c = turn.map(|x| Complex64::new(x, 0.0));
                force = c * force;
                lever = turn * lever;
            }
            let lever = lever.map(|x| Complex64::new(x, 0.0));
            let moment = lever.cross(&force);
            for i in 0..3 {
                f[i] += force[i];
                f[3 + i] += moment[i];
            }
        }
        let rpm = omega_rad_s * 60.0 / std::f64::consts::TAU;
        for t in &model.torques {
            let mut moment = t.block_moment_phasor(order, rpm, model.speed.theta0_rad());
            if let Some(turn) = &self.engine_rotation {
                moment = turn.map(|x| Complex64::new(x, 0.0)) * moment;
            }
            for i in 0..3 {
                f[3 + i] += moment[i];
            }
        }
        f
    }

    /// The steady state at `rpm`, with the chains condensed through their transfer
    /// matrices.
    pub fn steady(&self, model: &Model, rpm: f64) -> SteadyPoint {
        let omega = rpm_to_rad_s(rpm);
        let nb = self.dofs.bodies();
        let sharing = same_chain_as(model);
        let orders = model
            .orders()
            .into_iter()
            .map(|order| {
                let w = order * omega;
                let mut z = DMatrix::<Complex64>::zeros(nb, nb);
                for i in 0..nb {
                    for j in 0..nb {
                        z[(i, j)] = Complex64::new(
                            self.body_stiffness[(i, j)] - w * w * self.body_mass[(i, j)],
                            w * self.body_damping[(i, j)],
                        );
                    }
                }
                let mut condensed = Vec::with_capacity(model.mounts.len());
                let mut chains: Vec<TransferMatrix> = Vec::with_capacity(model.mounts.len());
                for ((m, maps), same) in model.mounts.iter().zip(&self.mounts).zip(&sharing) {
                    let t = match same {
                        Some(earlier) => chains[*earlier],
                        None => inner_chain_matrix(m, w),
                    };
                    chains.push(t);
                    let (a, b, d) = (t[(0, 0)], t[(0, 1)], t[(1, 1)]);
                    let k_ee = -a / b;
                    let k_en = Complex64::new(1.0, 0.0) / b;
                    let k_nn = -d / b;
                    let je = maps.engine_axial;
                    for i in 0..6 {
                        for j in 0..6 {
                            z[(i, j)] += k_ee * je[i] * je[j];
                        }
                    }
                    if let Some(jr) = maps.receiver_axial {
                        for i in 0..6 {
                            for j in 0..6 {
                                z[(i, 6 + j)] += k_en * je[i] * jr[j];
                                z[(6 + i, j)] += k_en * jr[i] * je[j];
                                z[(6 + i, 6 + j)] += k_nn * jr[i] * jr[j];
                            }
                        }
                    }
                    condensed.push((k_en, k_nn));
                }
                let f = self.excitation(model, order, omega);
                let x = z.lu().solve(&f).unwrap_or_else(|| DVector::zeros(nb));
                let mut transmitted = Vec::new();
                let mut bottom = Vec::new();
                let mut compression = Vec::new();
                for (maps, (k_ne, k_nn)) in self.mounts.iter().zip(&condensed) {
                    let u0: Complex64 = (0..6).map(|i| x[i] * maps.engine_axial[i]).sum();
                    let un: Complex64 = match &maps.receiver_axial {
                        Some(jr) => (0..6).map(|i| x[6 + i] * jr[i]).sum(),
                        None => Complex64::new(0.0, 0.0),
                    };
                    transmitted.push(un * (-w * w));
                    bottom.push(-(k_ne * u0 + k_nn * un));
                    compression.push(u0 - un);
                }
                OrderResponse {
                    order,
                    frequency_hz: w / std::f64::consts::TAU,
                    transmitted_m_s2: transmitted,
                    bottom_force_n: bottom,
                    engine_acceleration_m_s2: Vector3::new(x[0], x[1], x[2])
                        * Complex64::new(-w * w, 0.0),
                    compression_m: compression,
                }
            })
            .collect();
        SteadyPoint { rpm, orders }
    }

    /// The steady state at `rpm` from the full, uncondensed system
    /// `(K - Omega^2 M + i Omega C) q = F` (a dense solve: slow, for checks).
    pub fn steady_full(&self, model: &Model, rpm: f64) -> SteadyPoint {
        let omega = rpm_to_rad_s(rpm);
        let n = self.dofs.total;
        let nb = self.dofs.bodies();
        let orders = model
            .orders()
            .into_iter()
            .map(|order| {
                let w = order * omega;
                let mut z = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
                    Complex64::new(
                        self.stiffness[(i, j)] - w * w * self.mass[(i, j)],
                        w * self.damping[(i, j)],
                    )
                });
                self.add_viscoelastic_part(&mut z, w);
                let mut f = DVector::zeros(n);
                let fb = self.excitation(model, order, omega);
                for i in 0..nb {
                    f[i] = fb[i];
                }
                let x = z.lu().solve(&f).unwrap_or_else(|| DVector::zeros(n));
                let mut transmitted = Vec::new();
                let mut bottom = Vec::new();
                let mut compression = Vec::new();
                for (mi, (m, maps)) in model.mounts.iter().zip(&self.mounts).enumerate() {
                    let un: Complex64 = match &maps.receiver_axial {
                        Some(jr) => (0..6).map(|i| x[6 + i] * jr[i]).sum(),
                        None => Complex64::new(0.0, 0.0),
                    };
                    let len = self.dofs.chain_len[mi];
                    let before: Complex64 = if len == 0 {
                        (0..6).map(|i| x[i] * maps.engine_axial[i]).sum()
                    } else {
                        x[self.dofs.chain_start[mi] + len - 1]
                    };
                    let last = m.chain.springs().len() - 1;
                    let k = spring_stiffness(m, last, w);
                    let u0: Complex64 = (0..6).map(|i| x[i] * maps.engine_axial[i]).sum();
                    transmitted.push(un * (-w * w));
                    bottom.push(k * (before - un));
                    compression.push(u0 - un);
                }
                OrderResponse {
                    order,
                    frequency_hz: w / std::f64::consts::TAU,
                    transmitted_m_s2: transmitted,
                    bottom_force_n: bottom,
                    engine_acceleration_m_s2: Vector3::new(x[0], x[1], x[2])
                        * Complex64::new(-w * w, 0.0),
                    compression_m: compression,
                }
            })
            .collect();
        SteadyPoint { rpm, orders }
    }
}
