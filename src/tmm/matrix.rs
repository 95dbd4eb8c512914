//! The 2x2 transfer matrices of a rod segment, a point mass and a spring.

use nalgebra::Matrix2;
use num_complex::Complex64;

use crate::material::Material;

/// A complex number, `f64` parts.
pub type C64 = Complex64;

/// A 2x2 complex transfer matrix acting on the state `(u, F)`.
pub type TransferMatrix = Matrix2<C64>;

/// How a frequency-domain evaluation models the material damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    /// No damping: `E* = E`.
    None,
    /// A constant loss factor: `E* = E (1 + i eta)` (the continuum model of docs/physics.md
    /// section 1).
    Hysteretic,
    /// The viscous model the time domain integrates: a dashpot `c = eta k / omega_ref` beside
    /// every spring, i.e. `E* = E (1 + i eta omega / omega_ref)` (docs/physics.md, section 3).
    Viscous {
        /// The reference frequency at which the viscous model equals the loss factor, rad/s.
        reference_omega_rad_s: f64,
    },
}

impl Damping {
    /// A short description for reports: the model and its law.
    pub fn describe(&self) -> String {
        match *self {
            Damping::None => "none".into(),
            Damping::Hysteretic => "hysteretic (E* = E (1 + i eta))".into(),
            Damping::Viscous {
                reference_omega_rad_s,
            } => format!(
                "viscous, reference {} Hz (E* = E (1 + i eta f / f_ref))",
                reference_omega_rad_s / std::f64::consts::TAU
            ),
        }
    }

    /// The factor `E* / E` at `omega_rad_s` for a material of loss factor `eta`.
    pub fn modulus_factor(&self, loss_factor: f64, omega_rad_s: f64) -> C64 {
        match *self {
            Damping::None => C64::new(1.0, 0.0),
            Damping::Hysteretic => C64::new(1.0, loss_factor),
            Damping::Viscous {
                reference_omega_rad_s,
            } => C64::new(1.0, loss_factor * omega_rad_s / reference_omega_rad_s),
        }
    }
}

/// A uniform rod segment of one material.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// The segment's material.
    pub material: Material,
    /// Diameter D, m.
    pub diameter_m: f64,
    /// Length L, m.
    pub length_m: f64,
}

impl Segment {
    /// Cross-section `A = pi D^2 / 4`, m^2.
    pub fn area_m2(&self) -> f64 {
        std::f64::consts::PI * self.diameter_m * self.diameter_m / 4.0
    }

    /// Mass `rho A L`, kg.
    pub fn mass_kg(&self) -> f64 {
        self.material.density_kg_m3 * self.area_m2() * self.length_m
    }

    /// Static axial stiffness `E A / L`, N/m.
    pub fn static_stiffness_n_m(&self) -> f64 {
        self.material.youngs_modulus_pa * self.area_m2() / self.length_m
    }

    /// First internal (fixed-fixed) resonance `c / (2 L)`, Hz.
    pub fn first_resonance_hz(&self) -> f64 {
        self.material.wave_speed_m_s() / (2.0 * self.length_m)
    }

    /// Travel time of a wave through the segment, `L / c`, s.
    pub fn travel_time_s(&self) -> f64 {
        self.length_m / self.material.wave_speed_m_s()
    }

    /// The segment's complex modulus at `omega_rad_s` under the damping model, Pa.
    ///
    /// A viscoelastic material follows its own law whatever the model (it chose it): its
    /// `E*(omega)` under [`Damping::Hysteretic`] and [`Damping::Viscous`], its storage
    /// modulus `E'(omega)` under [`Damping::None`] (the undamped cell that band edges are
    /// defined on). A hysteretic material gets `E` times [`Damping::modulus_factor`].
    #[inline]
    pub fn modulus_pa(&self, omega_rad_s: f64, damping: Damping) -> C64 {
        match (&self.material.relaxation, damping) {
            (Some(law), Damping::None) => C64::new(law.complex_modulus_pa(omega_rad_s).re, 0.0),
            (Some(law), _) => law.complex_modulus_pa(omega_rad_s),
            (None, _) => {
                damping.modulus_factor(self.material.loss_factor, omega_rad_s)
                    * self.material.youngs_modulus_pa
            }
        }
    }

    /// Whether the segment's modulus under `damping` depends on frequency (a viscoelastic
    /// material, or the viscous model), so that [`Segment::prepare`] cannot stand for it.
    pub fn is_frequency_dependent(&self, damping: Damping) -> bool {
        self.material.is_viscoelastic() || matches!(damping, Damping::Viscous { .. })
    }

    /// The segment's transfer matrix `T_s` at `omega_rad_s` under the given damping model.
    pub fn transfer_matrix(&self, omega_rad_s: f64, damping: Damping) -> TransferMatrix {
        PreparedSegment::new(
            self.material.density_kg_m3,
            self.modulus_pa(omega_rad_s, damping),
            self.area_m2(),
            self.length_m,
        )
        .transfer_matrix(omega_rad_s)
    }

    /// The frequency-independent part of `T_s` for a constant complex modulus, for fast
    /// evaluation over many frequencies. Only valid where
    /// [`Segment::is_frequency_dependent`] is false; otherwise it holds the static modulus
    /// and callers evaluate [`Segment::transfer_matrix`] per frequency.
    pub fn prepare(&self, damping: Damping) -> PreparedSegment {
        let factor = match damping {
            Damping::None => C64::new(1.0, 0.0),
            Damping::Hysteretic => C64::new(1.0, self.material.loss_factor),
            // The viscous modulus depends on omega; callers evaluate it per frequency.
            Damping::Viscous { .. } => C64::new(1.0, 0.0),
        };
        let modulus = if self.material.is_viscoelastic() {
            C64::new(self.material.youngs_modulus_pa, 0.0)
        } else {
            factor * self.material.youngs_modulus_pa
        };
        PreparedSegment::new(
            self.material.density_kg_m3,
            modulus,
            self.area_m2(),
            self.length_m,
        )
    }
}

/// A segment reduced to its frequency-independent constants: `k = omega s` with
/// `s = sqrt(rho / E*)`, and `Z = omega z` with `z = E* A s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedSegment {
    slowness_s_m: C64,
    impedance_per_omega: C64,
    length_m: f64,
    static_compliance_m_n: C64,
}

impl PreparedSegment {
    /// Prepares a segment of density `rho`, complex modulus `E*`, area `A` and length `L`.
    pub fn new(density_kg_m3: f64, modulus_pa: C64, area_m2: f64, length_m: f64) -> Self {
        let slowness_s_m = (C64::new(density_kg_m3, 0.0) / modulus_pa).sqrt();
        PreparedSegment {
            slowness_s_m,
            impedance_per_omega: modulus_pa * area_m2 * slowness_s_m,
            length_m,
            static_compliance_m_n: C64::new(length_m, 0.0) / (modulus_pa * area_m2),
        }
    }

    /// `T_s` at `omega_rad_s`. At `omega = 0` it is the static limit `[[1, -L/(E* A)], [0, 1]]`.
    #[inline]
    pub fn transfer_matrix(&self, omega_rad_s: f64) -> TransferMatrix {
        if omega_rad_s == 0.0 {
            let one = C64::new(1.0, 0.0);
            let zero = C64::new(0.0, 0.0);
            return TransferMatrix::new(one, -self.static_compliance_m_n, zero, one);
        }
        let kl = self.slowness_s_m * (omega_rad_s * self.length_m);
        let z = self.impedance_per_omega * omega_rad_s;
        let (sin_kl, cos_kl) = sin_cos(kl);
        TransferMatrix::new(cos_kl, -sin_kl / z, z * sin_kl, cos_kl)
    }
}

/// `(sin z, cos z)` of a complex `z = x + i y`, sharing the four real transcendentals.
#[inline]
pub(crate) fn sin_cos(z: C64) -> (C64, C64) {
    let (sx, cx) = z.re.sin_cos();
    let (shy, chy) = if z.im.abs() < 1e-3 {
        // Short series: exact to rounding for small |y|, cheaper than two exponentials.
        let y2 = z.im * z.im;
        (
            z.im * (1.0 + y2 / 6.0 * (1.0 + y2 / 20.0)),
            1.0 + y2 / 2.0 * (1.0 + y2 / 12.0),
        )
    } else {
        (z.im.sinh(), z.im.cosh())
    };
    (C64::new(sx * chy, cx * shy), C64::new(cx * chy, -sx * shy))
}

/// The transfer matrix of a point mass, `M(m) = [[1, 0], [omega^2 m, 1]]`.
#[inline]
pub fn point_mass(mass_kg: f64, omega_rad_s: f64) -> TransferMatrix {
    let one = C64::new(1.0, 0.0);
    let zero = C64::new(0.0, 0.0);
    TransferMatrix::new(
        one,
        zero,
        C64::new(omega_rad_s * omega_rad_s * mass_kg, 0.0),
        one,
    )
}

/// The transfer matrix of a massless spring of complex stiffness `k*`,
/// `S(k) = [[1, -1/k*], [0, 1]]`.
#[inline]
pub fn spring(stiffness_n_m: C64) -> TransferMatrix {
    let one = C64::new(1.0, 0.0);
    let zero = C64::new(0.0, 0.0);
    TransferMatrix::new(one, -one / stiffness_n_m, zero, one)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_matches_num_complex() {
        for &(x, y) in &[
            (0.3, 0.0),
            (1.7, 2e-4),
            (-4.0, 0.02),
            (10.0, -1.5),
            (0.1, 5e-4),
        ] {
            let z = C64::new(x, y);
            let (s, c) = sin_cos(z);
            assert!((s - z.sin()).norm() < 1e-13 * (1.0 + z.sin().norm()));
            assert!((c - z.cos()).norm() < 1e-13 * (1.0 + z.cos().norm()));
        }
    }
}
