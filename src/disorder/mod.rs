//! Disordered mounts: every cell's segments perturbed at random, the statistics of the
//! transmissibility over an ensemble of such mounts, and the localisation factor.
//!
//! A real periodic mount is never exactly periodic: lengths, diameters and moduli scatter
//! from cell to cell. Disorder turns the pass bands of the periodic cell into bands of
//! *localisation*: a wave decays along the chain even without damping, at a rate that grows
//! with the scatter (Anderson localisation of a mono-coupled structure).
//!
//! # The disorder
//!
//! Each cell segment's length, diameter and Young's modulus is multiplied by its own
//! `1 + d`, with `d` independent per parameter, segment, cell and sample, of mean 0 and
//! standard deviation `sigma` ([`Distribution`]: a normal truncated at `3 sigma`, or a
//! uniform on `+-sqrt(3) sigma`):
//!
//! ```text
//! L' = L (1 + d_L),   D' = D (1 + d_D),   E' = E (1 + d_E)
//! ```
//!
//! so `k L = omega L' sqrt(rho / E'*)` and `Z = E'* A' k` change with them (docs/physics.md,
//! section 1). Densities, loss factors and the mount's end segments are not perturbed. Sample
//! `i` draws from ChaCha8 keyed by the seed on stream `i`: runs reproduce, and sample `i` is
//! the same whatever the number of samples or threads.
//!
//! # Transmissibility of a sample
//!
//! Sample `i` of an `N`-cell mount has `T = T_receiver_end C_N ... C_1 T_engine_end`, `C_k`
//! its `k`-th (perturbed) cell's matrix, and the acceleration transmissibility with the far
//! end free, `TR = |a_N / a_0| = 1 / |T22|` (docs/physics.md, section 2). Per frequency the
//! ensemble reports the mean of `20 log10 TR`, `20 log10` of the mean of `TR`, and the 5th,
//! 50th and 95th percentiles, beside the periodic mount's `TR` ([`ensemble`]).
//!
//! # Localisation factor
//!
//! For a chain of `M` random cells `C_1, C_2, ...` (all the samples' cells in sample order,
//! `M = samples * cells`), the largest Lyapunov exponent
//!
//! ```text
//! gamma = lim (1/M) ln |C_M ... C_2 C_1 v_0|     (nepers per cell)
//! ```
//!
//! is the same for almost every start `v_0` (Furstenberg), and with `det C_k = 1` one vector
//! gives the largest exponent of the product. The product itself overflows, so the state is
//! carried instead: `v_k = C_k v_(k-1) / s_k` with `s_k` chosen after every cell to keep
//! `|v_k|` in `[1, 2)`, and `ln |C_M ... C_1 v_0| = sum ln s_k + ln |v_M|` (Benettin's
//! renormalisation; here `s_k` is a power of two, which divides exactly and adds no
//! rounding). The start is the eigenvector of `C_1` of larger `|lambda|`: without disorder
//! every cell then multiplies the state by exactly `lambda`, and `gamma = ln |lambda| =
//! Re mu = alpha`, the periodic attenuation of [`crate::tmm::propagation_constant`], in stop
//! and pass bands alike. The standard error of `gamma` comes from batch means: the chain is
//! cut into 20 consecutive batches, each batch's growth rate taken as one observation.
//!
//! # Weak disorder
//!
//! For a real (undamped) cell matrix `T0` in a pass band, with eigenvalues `e^{+-i beta}`,
//! `Q = [v, conj v]` (the eigenvector `v` of `e^{i beta}` and its conjugate),
//! `D = diag(e^{i beta}, e^{-i beta})`, and for each perturbed parameter `p_j` the first-order
//! change `dT_j = dT / d(ln p_j)`, let `P_j = D^-1 Q^-1 dT_j Q`. Then, to second order in
//! `sigma`,
//!
//! ```text
//! gamma = (sigma^2 / 2) sum_j |(P_j)_12|^2
//! ```
//!
//! ([`weak_disorder_factor`], [`weak_disorder_localisation`]). Derivation: in the eigenbasis
//! `z = Q^-1 v` a cell is `D (I + sum_j d_j P_j + O(d^2))`; `det = 1` forces `tr P_j = 0`, so
//! `(P_j)_11` is imaginary, and at second order fixes the trace of the `O(d^2)` term; with
//! the phase of `z_2 / z_1` uniformly distributed (it advances by `-2 beta` per cell) the
//! mean of `ln |z_(1,n+1) / z_(1,n)|` is then `<|sum_j d_j (P_j)_12|^2> / 2`. For the Anderson
//! tight-binding model `T = [[E - eps, -1], [1, 0]]` it is Thouless's
//! `<eps^2> / (8 sin^2 beta)` (D. J. Thouless, J. Phys. C 5, 77 (1972)); perturbation
//! approximations of the same kind for nearly periodic mono-coupled structures are in
//! M. P. Castanier and C. Pierre, J. Sound Vib. 183(3), 493-515 (1995).
//! The formula fails where the phase is not uniform: near the band edges (`beta` near 0 or
//! `pi`, where `|P_12|` grows as `1 / sin beta` and the expansion breaks down) and at the band
//! centre `beta = pi / 2` (the Kappus-Wegner anomaly: `e^{-4 i beta} = 1`). Away from them
//! odd moments of `d` vanish and the next term is of relative order `sigma^2`.
//!
//! # The ensemble's evaluation
//!
//! Over a uniform grid, `k L = omega s L` and `Z = omega z` are linear in `omega`
//! (hysteretic or no damping), so each segment's `(sin kL, cos kL)` is advanced from
//! frequency to frequency by angle addition instead of being evaluated afresh: seeded
//! directly at the first frequency of every block of 64, and carried by 8 interleaved
//! sequences of 8-step rotations, so that no value is more than 15 rotations from its seed
//! (drift below 1e-14 relative; tested). Blocks run in parallel (rayon); each holds its
//! frequencies' transmissibilities of every sample for the percentiles, and carries the
//! localisation state through all samples in order. The samples' transmissibility is carried
//! as the vector `T e2` (renormalised like the localisation state), so that long mounts in
//! stop bands do not overflow.
//!
//! A viscoelastic segment's modulus `E*(omega)` follows its relaxation law (docs/physics.md,
//! section 8), so its `k L` is not linear in `omega` and the recurrence does not apply. Its
//! matrix is evaluated afresh at every frequency instead: the disorder scales the whole law,
//! `E*' = (1 + d_E) E*(omega)`, so with `q = 1 + d_E` and the unperturbed segment's
//! `s0 = sqrt(rho / E*(omega))`,
//!
//! ```text
//! k L' = omega s0 L' / sqrt(q),   Z' = omega sqrt(q) A' E*(omega) s0
//! ```
//!
//! and `E*(omega)` and `s0` are evaluated once per frequency and cell position, shared by
//! every sample. Under [`crate::tmm::Damping::None`] the law gives its storage modulus
//! `E'(omega)`, as in every other command. Hysteretic segments keep the recurrence, and an
//! ensemble without viscoelastic segments is computed exactly as before.

mod ensemble;
mod localisation;
mod sampling;

pub use ensemble::{
    ensemble, Ensemble, EnsembleParameters, EnsemblePoint, FrequencyGrid, MEMORY_LIMIT_BYTES,
};
pub use localisation::{
    localisation_factor, weak_disorder_factor, weak_disorder_localisation, Localisation,
    LOCALISATION_BATCHES,
};
pub use sampling::{Disorder, DisorderError, Distribution, Realisation, RelativeDeviation};
