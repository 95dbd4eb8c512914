//! The transmissibility of a finite mount from its overall transfer matrix (docs/physics.md,
//! section 2).
//!
//! With `Y_N = T Y_0` and `det T = 1`:
//! - **acceleration**, left end driven, right end carrying a mass `m` (`F_N = -omega^2 m u_N`,
//!   so that `m a_N = F_N`): `u_N / u_0 = 1 / (T22 + omega^2 m T12)`; with a free end (`m = 0`)
//!   this is the paper's measured `TR = 1 / |T22|`. For one spring `k` it is the closed form
//!   `k / (k - m omega^2)`.
//! - **force**, a top mass `M` on the left end driven by a harmonic force, the right end on a
//!   rigid base (`u_N = 0`): `F_N / F = 1 / (T11 + omega^2 M T12)`; for one spring it is
//!   again `k / (k - M omega^2)`.

use super::{TransferMatrix, C64};

/// What the right end (acceleration) or the left end (force) carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EndCondition {
    /// Nothing: a free end (acceleration) or a massless driven end (force).
    Free,
    /// A rigid mass, kg.
    Mass {
        /// The mass, kg.
        mass_kg: f64,
    },
}

impl EndCondition {
    /// The mass the end carries, kg (zero when free).
    pub fn mass_kg(&self) -> f64 {
        match *self {
            EndCondition::Free => 0.0,
            EndCondition::Mass { mass_kg } => mass_kg,
        }
    }
}

/// Which transmissibility.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TransmissibilityKind {
    /// `a_N / a_0`: left end driven in motion, right end free or loaded by a mass.
    Acceleration,
    /// `F_N / F`: a force on a top mass at the left end, the right end on a rigid base.
    Force,
}

/// The complex transmissibility of a mount with overall transfer matrix `t` at
/// `omega_rad_s`.
#[inline]
pub fn transmissibility(
    t: &TransferMatrix,
    kind: TransmissibilityKind,
    end: EndCondition,
    omega_rad_s: f64,
) -> C64 {
    let w2m = omega_rad_s * omega_rad_s * end.mass_kg();
    let denominator = match kind {
        TransmissibilityKind::Acceleration => t[(1, 1)] + t[(0, 1)] * w2m,
        TransmissibilityKind::Force => t[(0, 0)] + t[(0, 1)] * w2m,
    };
    C64::new(1.0, 0.0) / denominator
}
