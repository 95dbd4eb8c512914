//! The dynamic stiffness of a mount from its overall transfer matrix (docs/physics.md,
//! section 2, "Dynamic stiffness"), as ISO 10846 defines it for resilient elements.
//!
//! With `Y_N = T Y_0`, `det T = 1`, and the receiver end blocked (`u_N = 0`), a displacement
//! `u_0` imposed at the engine end needs the force `F_0 = -(T11 / T12) u_0` there and
//! produces `F_N = T21 u_0 + T22 F_0 = -(det T / T12) u_0 = -u_0 / T12` at the blocked end:
//! - the **blocked transfer stiffness** `k21 = F_N / u_0 = -1 / T12`;
//! - the **driving-point stiffness** `k11 = F_0 / u_0 = -T11 / T12`.
//!
//! For a massless spring `S(k)` both are `k`. For a uniform rod (`T11 = cos kL`,
//! `T12 = -sin kL / Z`, `Z = E* A k`) they are `k21 = E* A k / sin kL` and
//! `k11 = E* A k cot kL`, both `E* A / L` in the static limit. The loss angle is
//! `arg k`: for a hysteretic material at low frequency it is `atan eta`.

use super::{TransferMatrix, C64};

/// The dynamic stiffness of a mount at one frequency, N/m (complex).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicStiffness {
    /// Blocked transfer stiffness `k21`: force at the blocked end per displacement at the
    /// driven end, N/m.
    pub transfer_n_m: C64,
    /// Driving-point stiffness `k11`: force at the driven end per displacement there, with
    /// the other end blocked, N/m.
    pub driving_point_n_m: C64,
}

/// The loss angle of a complex stiffness, degrees: `arg k`.
pub fn loss_angle_deg(stiffness_n_m: C64) -> f64 {
    stiffness_n_m.arg().to_degrees()
}

/// The dynamic stiffness of a mount whose overall transfer matrix (engine end to receiver
/// end) is `t`, with the receiver end blocked.
#[inline]
pub fn dynamic_stiffness(t: &TransferMatrix) -> DynamicStiffness {
    let t12 = t[(0, 1)];
    DynamicStiffness {
        transfer_n_m: -C64::new(1.0, 0.0) / t12,
        driving_point_n_m: -t[(0, 0)] / t12,
    }
}
