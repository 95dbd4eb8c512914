//! The excitation: unbalanced rotors driven by the crank, and the crank speed profile
//! (docs/physics.md, section 4).
//!
//! A rotor of order `n` and phase `phi` turns at the angle `psi = n theta + phi`, with
//! `psi' = n omega` and `psi'' = n omega'`. Its force on the engine is the bearing reaction
//! of the unbalance, `F = -U d^2 e/dt^2` for the unit vector `e(psi)` that points at the
//! unbalance:
//! - **rotating** (axis `a`, with `(e1, e2, a)` right-handed, `e = e1 cos psi + e2 sin psi`):
//!   `F = U psi'^2 e - U psi'' e_perp`, `e_perp = -e1 sin psi + e2 cos psi`: the force
//!   `U (n omega)^2` that turns with the rotor, plus the tangential term `U n omega'` while
//!   the speed changes;
//! - **reciprocating** (a counter-rotating pair, direction `s`): `F = U (psi'^2 cos psi +
//!   psi'' sin psi) s`, i.e. `U (n omega)^2 cos(n theta + phi)` at constant speed;
//! - **harmonic** (a shaker, direction `s`, amplitude `A`): `F = A cos psi s`.
//!
//! Its moment about the centre of mass is `r x F`. For the steady solve, at constant speed
//! the force is `Re(F_hat e^(i n omega t))` with `F_hat = U (n omega)^2 e^(i psi_0) (e1 - i e2)`
//! (rotating) or `U (n omega)^2 e^(i psi_0) s` (reciprocating), `psi_0 = n theta_0 + phi`.

use nalgebra::{Unit, Vector3};
use num_complex::Complex64;

/// How a rotor's force acts.
#[derive(Debug, Clone, PartialEq)]
pub enum RotorKind {
    /// An unbalance turning about `axis`; `e1`, `e2` complete the right-handed frame.
    Rotating {
        /// The rotation axis (engine frame).
        axis: Unit<Vector3<f64>>,
        /// First in-plane direction.
        e1: Vector3<f64>,
        /// Second in-plane direction, `axis x e1`.
        e2: Vector3<f64>,
    },
    /// A counter-rotating pair: a force along `direction`.
    Reciprocating {
        /// The force direction (engine frame).
        direction: Unit<Vector3<f64>>,
    },
    /// A harmonic force of fixed amplitude (a shaker).
    Harmonic {
        /// The force direction (engine frame).
        direction: Unit<Vector3<f64>>,
        /// Amplitude, N.
        amplitude_n: f64,
    },
}

/// One checked rotor.
#[derive(Debug, Clone, PartialEq)]
pub struct Rotor {
    /// Name for reports.
    pub name: String,
    /// Kind and direction.
    pub kind: RotorKind,
    /// Unbalance U, kg m (zero for a harmonic shaker).
    pub unbalance_kg_m: f64,
    /// Order n (non-negative).
    pub order: f64,
    /// Phase phi, rad.
    pub phase_rad: f64,
    /// Point of action, engine frame, m.
    pub point_m: Vector3<f64>,
}

/// The in-plane pair `(e1, e2)` of a rotation axis: for the axis x it is (y, z), for y
/// (z, x), for z (x, y); for other axes, the next cyclic basis vector after the axis's
/// largest component, made normal to it.
pub fn in_plane_pair(axis: &Unit<Vector3<f64>>) -> (Vector3<f64>, Vector3<f64>) {
    let a = axis.into_inner();
    let dominant = a.iamax();
    let mut c = Vector3::zeros();
    c[(dominant + 1) % 3] = 1.0;
    let e1 = (c - a * a.dot(&c)).normalize();
    let e2 = a.cross(&e1);
    (e1, e2)
}

impl Rotor {
    /// The force on the engine (engine frame), N, at crank angle `theta_rad`, speed
    /// `omega_rad_s` and crank acceleration `omega_dot_rad_s2`.
    pub fn force_n(&self, theta_rad: f64, omega_rad_s: f64, omega_dot_rad_s2: f64) -> Vector3<f64> {
        let psi = self.order * theta_rad + self.phase_rad;
        let psi_dot = self.order * omega_rad_s;
        let psi_ddot = self.order * omega_dot_rad_s2;
        let (s, c) = psi.sin_cos();
        let u = self.unbalance_kg_m;
        match &self.kind {
            RotorKind::Rotating { e1, e2, .. } => {
                let e = e1 * c + e2 * s;
                let e_perp = -e1 * s + e2 * c;
                e * (u * psi_dot * psi_dot) - e_perp * (u * psi_ddot)
            }
            RotorKind::Reciprocating { direction } => {
                direction.into_inner() * (u * (psi_dot * psi_dot * c + psi_ddot * s))
            }
            RotorKind::Harmonic {
                direction,
                amplitude_n,
            } => direction.into_inner() * (amplitude_n * c),
        }
    }

    /// The complex force amplitude `F_hat` (engine frame) at constant crank speed
    /// `omega_rad_s`, such that `F(t) = Re(F_hat e^(i n omega t))` with the crank angle
    /// `theta = theta_0 + omega t`.
    pub fn force_phasor(&self, omega_rad_s: f64, theta0_rad: f64) -> Vector3<Complex64> {
        let psi0 = self.order * theta0_rad + self.phase_rad;
        let w = self.order * omega_rad_s;
        let rot = Complex64::from_polar(1.0, psi0);
        let to_c = |v: &Vector3<f64>| v.map(|x| Complex64::new(x, 0.0));
        match &self.kind {
            RotorKind::Rotating { e1, e2, .. } => {
                let scale = rot * (self.unbalance_kg_m * w * w);
                (to_c(e1) - to_c(e2) * Complex64::i()) * scale
            }
            RotorKind::Reciprocating { direction } => {
                to_c(&direction.into_inner()) * (rot * (self.unbalance_kg_m * w * w))
            }
            RotorKind::Harmonic {
                direction,
                amplitude_n,
            } => to_c(&direction.into_inner()) * (rot * *amplitude_n),
        }
    }
}

/// The crank speed against time: piecewise linear through knots, constant outside them.
/// The crank angle is the exact integral of the speed.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedProfile {
    times_s: Vec<f64>,
    omega_rad_s: Vec<f64>,
    theta_at_knot_rad: Vec<f64>,
    theta0_rad: f64,
}

/// rpm to rad/s.
pub fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * std::f64::consts::TAU / 60.0
}

impl SpeedProfile {
    /// A profile through `(time_s, rpm)` knots, times strictly increasing (checked by the
    /// caller), starting at crank angle `theta0_rad`. One knot is a constant speed.
    pub fn new(knots: &[(f64, f64)], theta0_rad: f64) -> Self {
        let times_s: Vec<f64> = knots.iter().map(|k| k.0).collect();
        let omega_rad_s: Vec<f64> = knots.iter().map(|k| rpm_to_rad_s(k.1)).collect();
        let mut theta_at_knot_rad = vec![0.0; knots.len()];
        // theta(0) = theta0; the angle at the first knot integrates the constant speed
        // before it (which may be negative time if the first knot is after 0).
        theta_at_knot_rad[0] = theta0_rad + omega_rad_s[0] * times_s[0];
        for i in 1..knots.len() {
            let dt = times_s[i] - times_s[i - 1];
            theta_at_knot_rad[i] =
                theta_at_knot_rad[i - 1] + 0.5 * (omega_rad_s[i] + omega_rad_s[i - 1]) * dt;
        }
        SpeedProfile {
            times_s,
            omega_rad_s,
            theta_at_knot_rad,
            theta0_rad,
        }
    }

    /// `(theta, omega, omega')` at `t_s`: rad, rad/s, rad/s^2.
    pub fn state(&self, t_s: f64) -> (f64, f64, f64) {
        let n = self.times_s.len();
        if t_s <= self.times_s[0] {
            let w = self.omega_rad_s[0];
            return (self.theta0_rad + w * t_s, w, 0.0);
        }
        if t_s >= self.times_s[n - 1] {
            let w = self.omega_rad_s[n - 1];
            return (
                self.theta_at_knot_rad[n - 1] + w * (t_s - self.times_s[n - 1]),
                w,
                0.0,
            );
        }
        let i = self.times_s.partition_point(|&k| k <= t_s) - 1;
        let tau = t_s - self.times_s[i];
        let slope = (self.omega_rad_s[i + 1] - self.omega_rad_s[i])
            / (self.times_s[i + 1] - self.times_s[i]);
        let w = self.omega_rad_s[i] + slope * tau;
        (
            self.theta_at_knot_rad[i] + self.omega_rad_s[i] * tau + 0.5 * slope * tau * tau,
            w,
            slope,
        )
    }

    /// The highest speed anywhere, rad/s.
    pub fn max_omega_rad_s(&self) -> f64 {
        self.omega_rad_s.iter().cloned().fold(0.0, f64::max)
    }

    /// The lowest and the highest speed anywhere, rpm.
    pub fn rpm_range(&self) -> (f64, f64) {
        let to_rpm = |w: f64| w * 60.0 / std::f64::consts::TAU;
        let low = self
            .omega_rad_s
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        (to_rpm(low), to_rpm(self.max_omega_rad_s()))
    }

    /// The first instant `t >= 0` at which the crank speed is at or above `rpm`, s (None
    /// if it never is).
    pub fn first_time_at_or_above_rpm(&self, rpm: f64) -> Option<f64> {
        let target = rpm_to_rad_s(rpm);
        let (_, w0, _) = self.state(0.0);
        if w0 >= target {
            return Some(0.0);
        }
        // Before the first knot the speed is w0 < target; after the last it is constant.
        for i in 1..self.times_s.len() {
            let (t0, t1) = (self.times_s[i - 1], self.times_s[i]);
            let (a, b) = (self.omega_rad_s[i - 1], self.omega_rad_s[i]);
            if t1 <= 0.0 || b < target {
                continue;
            }
            // a < target <= b on this segment (or it starts before t = 0).
            let t = if b > a {
                t0 + (target - a) / (b - a) * (t1 - t0)
            } else {
                t0
            };
            return Some(t.max(0.0));
        }
        None
    }

    /// The crank angle at t = 0, rad.
    pub fn theta0_rad(&self) -> f64 {
        self.theta0_rad
    }

    /// True if the speed never changes.
    pub fn is_constant(&self) -> bool {
        self.omega_rad_s.windows(2).all(|w| w[0] == w[1])
    }
}
