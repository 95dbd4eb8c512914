//! Transfer matrices of rod segments, lumped elements and periodic cells; the propagation
//! constant; stop bands; the transmissibility and the dynamic stiffness of a finite mount.
//!
//! # Convention (docs/physics.md, section 1)
//!
//! The state at a station is `Y = (u, F)`: the axial displacement `u` (m) and the axial force
//! `F` (N), positive in compression, acting rightwards on whatever lies to the right of the
//! station. A transfer matrix maps the left state of an element to its right state,
//! `Y_R = T Y_L`, and a chain of elements multiplies right to left: `T = T_n ... T_2 T_1`.
//!
//! A uniform rod of length `L`, area `A = pi D^2 / 4`, density `rho` and complex modulus
//! `E* = E (1 + i eta)` has the wave number `k = omega sqrt(rho / E*)` and the impedance
//! `Z = E* A k`. From Doyle's spectral element
//! `K = (Z / sin kL) [[cos kL, -1], [-1, cos kL]]` and the interface conditions
//! `u_R,k = u_L,k+1`, `F_R,k = -F_L,k+1`:
//!
//! ```text
//! T_s = [[ cos kL,     -sin kL / Z ],
//!        [ Z sin kL,    cos kL     ]]
//! ```
//!
//! The lumped elements in the same convention: a point mass `M(m) = [[1, 0], [omega^2 m, 1]]`
//! (Newton: `F_R = F_L + omega^2 m u`) and a massless spring `S(k) = [[1, -1/k], [0, 1]]`
//! (`F = k (u_L - u_R)`). Every such matrix has `det T = 1` (reciprocity).
//!
//! # Propagation constant
//!
//! The eigenvalues of a cell's `T` are `lambda` and `1/lambda` with
//! `cosh mu = tr T / 2`, `mu = alpha + i beta`: `alpha` is the attenuation per cell (nepers),
//! `beta` the phase per cell (rad). A stop band is where the *undamped* cell has
//! `|tr T / 2| > 1`; its edges are the roots of `|tr T / 2| - 1`, found by bracketing and
//! bisection (see [`stop_bands`]). With damping, `alpha > 0` everywhere, so the damped `alpha`
//! is reported beside the undamped edges.

mod bands;
mod frf;
mod matrix;
mod stiffness;

pub use bands::{
    band_structure_into, propagation_constant, stop_bands, PropagationConstant, StopBand,
};
pub use frf::{transmissibility, EndCondition, TransmissibilityKind};
pub(crate) use matrix::sin_cos;
pub use matrix::{point_mass, spring, Damping, PreparedSegment, Segment, TransferMatrix, C64};
pub use stiffness::{dynamic_stiffness, loss_angle_deg, DynamicStiffness};

/// Something that repeats: a cell whose transfer matrix can be evaluated at any frequency,
/// damped as modelled or undamped. The continuum cell and the lumped chain's cell both
/// implement it, so their band structures come from the same code ([`stop_bands`],
/// [`propagation_constant`]).
pub trait PeriodicCell {
    /// The cell's transfer matrix at `omega_rad_s`, with its damping model.
    fn transfer_matrix(&self, omega_rad_s: f64) -> TransferMatrix;
    /// The undamped cell's transfer matrix at `omega_rad_s` (band edges are defined on it).
    fn undamped_transfer_matrix(&self, omega_rad_s: f64) -> TransferMatrix;
    /// An upper bound on the wave travel time through the cell, s: the phase of any element
    /// grows by at most `omega * travel_time_s`, which sets the bracketing grid of the band
    /// edge search.
    fn travel_time_s(&self) -> f64;
}

/// `2 pi f`: hertz to rad/s.
pub fn omega_rad_s(frequency_hz: f64) -> f64 {
    std::f64::consts::TAU * frequency_hz
}
