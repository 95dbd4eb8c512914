//! Viscoelastic rubber as a generalised Maxwell (Prony) series, and its fits.
//!
//! # The material law
//!
//! A linear viscoelastic solid whose relaxation spectrum is a set of discrete relaxation times
//! (a generalised Maxwell model: one spring `E_inf` in parallel with Maxwell branches, each a
//! spring `E_j` in series with a dashpot of viscosity `E_j tau_j`) has the complex modulus
//!
//! ```text
//! E*(omega) = E_inf + sum_j E_j (i omega tau_j) / (1 + i omega tau_j)
//!
//! E'(omega)  = E_inf + sum_j E_j (omega tau_j)^2 / (1 + (omega tau_j)^2)    storage modulus
//! E''(omega) =         sum_j E_j (omega tau_j)   / (1 + (omega tau_j)^2)    loss modulus
//! eta(omega) = E''(omega) / E'(omega)                                       loss factor
//! ```
//!
//! with `E_inf > 0` (the relaxed, static modulus), `E_j >= 0` and `tau_j > 0`. The same law in
//! the time domain is the relaxation modulus `E(t) = E_inf + sum_j E_j exp(-t / tau_j)`: the
//! stress that follows a unit step of strain. `E(0) = E_inf + sum_j E_j` is the glassy
//! (instantaneous, high-frequency) modulus. Every such series is causal and passive: `E''` is
//! positive at every frequency above zero, and `E'` rises monotonically from `E_inf` to the
//! glassy modulus. Tschoegl (1989, *The Phenomenological Theory of Linear Viscoelastic
//! Behavior*, ch. 3-4) derives these forms; Park and Schapery (1999, *Int. J. Solids Struct.*
//! 36, "Methods of interconversion between linear viscoelastic material functions. Part I -
//! a numerical method based on Prony series") fit them to measured data over log-spaced
//! relaxation times, which is the approach taken here.
//!
//! Frequencies shown to people are in Hz (`frequency_hz`); formulas take `omega_rad_s`.
//!
//! # Lumped springs
//!
//! A rod element of area `A` and length `L` made of this material is a spring whose stiffness
//! follows the same law, `k*(omega) = E*(omega) A / L`: a spring `k_inf` in parallel with
//! Maxwell branches `(k_j, c_j = k_j tau_j)`, with the moduli all multiplied by the same
//! factor and the relaxation times unchanged. [`PronySeries::scaled`] builds it; the fields
//! named `_pa` then hold N/m and strains become elongations in m.
//!
//! # Time domain: the exact exponential update
//!
//! The stress of branch `j` obeys `ds_j/dt = E_j de/dt - s_j / tau_j`, and the total stress is
//! `sigma = E_inf e + sum_j s_j`. If the strain varies linearly over a step of length `h`, from
//! `e(t)` to `e(t) + de`, this linear ODE integrates exactly:
//!
//! ```text
//! s_j(t + h) = exp(-h / tau_j) s_j(t) + E_j tau_j (1 - exp(-h / tau_j)) (de / h)
//! ```
//!
//! The decay factor lies in `(0, 1)` for every `h > 0`, so the update is unconditionally stable
//! whatever the ratio `h / tau_j`; a branch with `tau_j << h` behaves as a dashpot, one with
//! `tau_j >> h` as a spring `E_j`. The instantaneous stiffness of the update,
//! `d s_j(t + h) / d de = E_j tau_j (1 - exp(-h / tau_j)) / h`, is at most `E_j`, so the
//! tangent modulus of the whole series over a step never exceeds the glassy modulus, which is
//! therefore a safe (conservative) stiffness for a stable-step estimate. See [`MaxwellStep`].
//!
//! # Non-negative least squares
//!
//! The fits solve `min ||A x - b||_2` subject to `x >= 0` by the active-set algorithm of
//! Lawson and Hanson (1974, *Solving Least Squares Problems*, Prentice-Hall, ch. 23, algorithm
//! NNLS), written here with nalgebra's QR factorisation; see [`nnls`]. Non-negativity is what
//! keeps every fitted `E_j >= 0`, and therefore the fitted material passive; the active set
//! also picks few relaxation times out of the candidates, which keeps the fit well posed
//! although neighbouring Maxwell terms are nearly collinear.
//!
//! # Fits
//!
//! Both fits offer NNLS a grid of relaxation times log-spaced over the fitted band extended by
//! a margin of `margin_decades` (default 1) on each side, with `relaxation_times` (default
//! [`RelaxationTimes::PerDecade`]`(2.0)`) candidates per decade, plus the relaxed modulus
//! `E_inf`:
//!
//! ```text
//! tau_min = 1 / (2 pi f_hi) / 10^margin,   tau_max = 10^margin / (2 pi f_lo)
//! ```
//!
//! *Why one decade of margin.* The loss of one Maxwell branch, `E_j x / (1 + x^2)` with
//! `x = omega tau_j`, is a bell of width about 1.1 decades (half height) in log frequency:
//! `1 / (2 cosh y)` with `y = ln x`. The loss at the band edge is therefore fed by relaxation
//! times up to about a decade beyond it; a grid that stopped at the band edge would lose about
//! half of the loss there. The fraction of the loss of a flat spectrum at the band edge that
//! comes from relaxation times more than `D` decades beyond it is `(pi/2 - gd(D ln 10)) / pi`
//! (`gd` the Gudermannian function): 6.3 % for one decade. NNLS makes that up by weighting the
//! outermost terms, so one decade suffices. A wider margin does not help and does harm: a
//! branch whose corner lies far below the band adds a nearly constant `E'` and almost no
//! `E''` there, just like `E_inf`, and one far above adds almost nothing, so their columns are
//! nearly collinear with `E_inf` (or with zero) and the split between them is arbitrary. The
//! relaxed and glassy moduli of a band fit are extrapolations, set by where the grid stops:
//! for `eta = 0.1` over 10 Hz to 2 kHz, one decade of margin gives `E_inf` within 1 % whether
//! two or three terms per decade are offered, while two decades let it wander by a factor of
//! three. With one decade the fitted loss factor stays at `eta` from about 3 Hz to 10 kHz and
//! falls off outside, towards the relaxed plateau below about 1 Hz and the glassy one above
//! about 20 kHz.
//!
//! *Why two terms per decade.* Equally weighted Debye bells spaced `d = ln 10 / p` apart in
//! `y` (p per decade) sum to a rippled curve; by Poisson summation, with the Fourier transform
//! of `1 / (2 cosh y)` being `(pi / 2) sech(pi xi / 2)`, the relative ripple of the summed loss
//! is `2 sech(pi^2 / d)`: 5.5 % for one term per decade, 0.08 % for two. One per decade would
//! use up the whole 5 % budget of a constant-loss fit on ripple alone; two per decade leave it
//! to the fit. Measured for `eta = 0.1` over 10 Hz to 2 kHz: one per decade gives 5 terms and
//! a largest loss-factor error of 3.4 %, 1.5 per decade 8 terms and 0.4 %, two per decade 10
//! terms and 0.06 %. Fewer terms are cheaper in the time domain, where each is an internal
//! variable per element.
//!
//! *Weighting.* Each fitted frequency `f_k` gives two rows, the storage and the loss modulus,
//! divided by their target values: the residuals are the relative errors
//! `(E'_fit - E'_target) / E'_target` and `(E''_fit - E''_target) / E''_target`, all with weight
//! one. Since `eta = E'' / E'`, the relative error of the loss factor is at most the sum of
//! the two, so a fit that is good in both is good in `eta`. Dividing both rows by `|E*|`
//! instead would weight the relative loss error by about `eta^2` in the sum of squares (a
//! hundredth for rubber). Where the series can follow the target closely that makes no
//! difference (the constant-loss fit below reaches 6.2e-4 in `eta` either way); where it
//! cannot, it moves the error into the loss factor: for a table of isolated relaxation times
//! fitted with two terms per decade, 14 % in `eta` against 7 % here. It follows that every
//! target loss must be positive; a Prony series with any branch has `E'' > 0` at every
//! frequency, so a zero loss cannot be fitted in relative terms anyway.
//!
//! *Constant loss factor.* A causal material cannot have a loss factor that is constant at
//! all frequencies together with a constant storage modulus: the Kramers-Kronig relations tie
//! a loss to a rise of `E'` with frequency. The target used here is Kjartansson's constant-Q
//! model (Kjartansson 1979, "Constant Q-wave propagation and attenuation", *J. Geophys. Res.*
//! 84(B9), 4737-4748):
//!
//! ```text
//! E*(omega) = E_0 (i omega / omega_0)^(2 gamma),   gamma = atan(eta) / pi
//! E'(omega) = E_0 cos(pi gamma) (omega / omega_0)^(2 gamma),   E'' = eta E'  exactly
//! ```
//!
//! It is causal (a fractional derivative), its loss factor is exactly `eta` at every
//! frequency, and its storage modulus rises as the power law `(f / f_0)^(2 gamma)`: by
//! `(f_hi / f_lo)^(2 gamma)` over a band, a factor 1.400 over 10 Hz to 2 kHz for `eta = 0.1`.
//! The target is normalised so that its `E'` equals the stated modulus at the stated
//! frequency; the fitted series is finally scaled (all moduli by one factor) so that its own
//! `E'` equals the stated modulus there exactly. The errors reported are those against the
//! target at `check_points` (default 200) log-spaced frequencies over the band.
//!
//! *Tables.* A DMA master curve (frequency, storage modulus, and loss factor or loss modulus)
//! is fitted at its own points, with the relaxation-time grid built from its frequency range
//! (or a band within it), and the errors are reported at the table's points.
//!
//! Both fits refuse a result that misses the stated tolerance and say what they reached
//! ([`FitError::ToleranceMissed`]).

use std::f64::consts::PI;
use std::fmt;

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

// ------------------------------------------------------------------------------------------
// The material law
// ------------------------------------------------------------------------------------------

/// One Maxwell branch of a Prony series: a spring `E_j` in series with a dashpot of viscosity
/// `E_j tau_j`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PronyTerm {
    /// The branch modulus `E_j >= 0`, Pa (N/m for a lumped spring, see [`PronySeries::scaled`]).
    pub modulus_pa: f64,
    /// The relaxation time `tau_j > 0`, s.
    pub relaxation_time_s: f64,
}

impl PronyTerm {
    /// The branch's contribution to the complex modulus,
    /// `E_j (i omega tau_j) / (1 + i omega tau_j)`, Pa, at angular frequency `omega_rad_s`.
    pub fn complex_modulus_pa(&self, omega_rad_s: f64) -> Complex64 {
        // Written in real form: x^2 / (1 + x^2) and x / (1 + x^2), x = omega tau.
        let x = omega_rad_s * self.relaxation_time_s;
        let denominator = 1.0 + x * x;
        Complex64::new(
            self.modulus_pa * x * x / denominator,
            self.modulus_pa * x / denominator,
        )
    }

    /// The viscosity of the branch's dashpot, `E_j tau_j`, Pa s (N s/m, a damping coefficient
    /// `c_j`, for a lumped spring).
    pub fn viscosity_pa_s(&self) -> f64 {
        self.modulus_pa * self.relaxation_time_s
    }
}

/// A generalised Maxwell (Prony series) material:
/// `E*(omega) = E_inf + sum_j E_j (i omega tau_j) / (1 + i omega tau_j)`.
///
/// The fields are plain so that the series can be read from a file; call
/// [`PronySeries::validate`] before trusting one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PronySeries {
    /// The relaxed (static, long-time) modulus `E_inf > 0`, Pa.
    pub relaxed_modulus_pa: f64,
    /// The Maxwell branches, in any order.
    pub terms: Vec<PronyTerm>,
}

impl PronySeries {
    /// A purely elastic material of modulus `modulus_pa` (no branch).
    pub fn elastic(modulus_pa: f64) -> Self {
        PronySeries {
            relaxed_modulus_pa: modulus_pa,
            terms: Vec::new(),
        }
    }

    /// Checks that `E_inf` is finite and positive, every `E_j` finite and non-negative and
    /// every `tau_j` finite and positive. The error names the first offending field.
    pub fn validate(&self) -> Result<(), PronyError> {
        check_value(
            PronyField::RelaxedModulus,
            self.relaxed_modulus_pa,
            Requirement::FinitePositive,
        )?;
        for (index, term) in self.terms.iter().enumerate() {
            check_value(
                PronyField::TermModulus(index),
                term.modulus_pa,
                Requirement::FiniteNonNegative,
            )?;
            check_value(
                PronyField::TermRelaxationTime(index),
                term.relaxation_time_s,
                Requirement::FinitePositive,
            )?;
        }
        Ok(())
    }

    /// The complex modulus `E*(omega)`, Pa, at angular frequency `omega_rad_s` (rad/s).
    pub fn complex_modulus_pa(&self, omega_rad_s: f64) -> Complex64 {
        self.terms
            .iter()
            .fold(Complex64::new(self.relaxed_modulus_pa, 0.0), |sum, term| {
                sum + term.complex_modulus_pa(omega_rad_s)
            })
    }

    /// The storage modulus `E'(f)`, Pa, at frequency `frequency_hz` (Hz).
    pub fn storage_modulus_pa(&self, frequency_hz: f64) -> f64 {
        self.complex_modulus_pa(2.0 * PI * frequency_hz).re
    }

    /// The loss modulus `E''(f)`, Pa, at frequency `frequency_hz` (Hz).
    pub fn loss_modulus_pa(&self, frequency_hz: f64) -> f64 {
        self.complex_modulus_pa(2.0 * PI * frequency_hz).im
    }

    /// The loss factor `eta(f) = E''(f) / E'(f)`, dimensionless, at frequency `frequency_hz`.
    pub fn loss_factor(&self, frequency_hz: f64) -> f64 {
        let modulus = self.complex_modulus_pa(2.0 * PI * frequency_hz);
        modulus.im / modulus.re
    }

    /// The glassy (instantaneous, infinite-frequency) modulus `E_inf + sum_j E_j`, Pa.
    pub fn glassy_modulus_pa(&self) -> f64 {
        self.relaxed_modulus_pa + self.terms.iter().map(|t| t.modulus_pa).sum::<f64>()
    }

    /// The relaxation modulus `E(t) = E_inf + sum_j E_j exp(-t / tau_j)`, Pa: the stress per
    /// unit strain a time `time_s` (s) after a step of strain.
    pub fn relaxation_modulus_pa(&self, time_s: f64) -> f64 {
        self.relaxed_modulus_pa
            + self
                .terms
                .iter()
                .map(|t| t.modulus_pa * (-time_s / t.relaxation_time_s).exp())
                .sum::<f64>()
    }

    /// The same law with every modulus (`E_inf` and each `E_j`) multiplied by `factor` and the
    /// relaxation times unchanged. A rod element of area `A` and length `L` is the lumped
    /// spring `scaled(A / L)`, whose fields then hold stiffnesses in N/m. `factor` must be
    /// finite and positive; [`PronySeries::validate`] on the result catches any other.
    pub fn scaled(&self, factor: f64) -> PronySeries {
        PronySeries {
            relaxed_modulus_pa: self.relaxed_modulus_pa * factor,
            terms: self
                .terms
                .iter()
                .map(|t| PronyTerm {
                    modulus_pa: t.modulus_pa * factor,
                    relaxation_time_s: t.relaxation_time_s,
                })
                .collect(),
        }
    }

    /// The exact-update coefficients of every branch for a time step `step_s` (s), in the
    /// order of [`PronySeries::terms`].
    pub fn branch_steps(&self, step_s: f64) -> Vec<MaxwellStep> {
        self.terms
            .iter()
            .map(|term| MaxwellStep::new(term, step_s))
            .collect()
    }
}

/// The field of a [`PronySeries`] that an error refers to. Displays as the field's path in a
/// file: `relaxed_modulus_pa`, `terms[2].modulus_pa`, `terms[2].relaxation_time_s`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PronyField {
    /// `relaxed_modulus_pa`.
    RelaxedModulus,
    /// `terms[j].modulus_pa`, with the term's index (from zero).
    TermModulus(usize),
    /// `terms[j].relaxation_time_s`, with the term's index (from zero).
    TermRelaxationTime(usize),
}

impl fmt::Display for PronyField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PronyField::RelaxedModulus => write!(f, "relaxed_modulus_pa"),
            PronyField::TermModulus(j) => write!(f, "terms[{j}].modulus_pa"),
            PronyField::TermRelaxationTime(j) => write!(f, "terms[{j}].relaxation_time_s"),
        }
    }
}

/// What a value must satisfy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Requirement {
    /// Finite and strictly greater than zero.
    FinitePositive,
    /// Finite and not negative.
    FiniteNonNegative,
}

impl Requirement {
    fn holds(self, value: f64) -> bool {
        match self {
            Requirement::FinitePositive => value.is_finite() && value > 0.0,
            Requirement::FiniteNonNegative => value.is_finite() && value >= 0.0,
        }
    }
}

impl fmt::Display for Requirement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Requirement::FinitePositive => write!(f, "must be finite and greater than zero"),
            Requirement::FiniteNonNegative => write!(f, "must be finite and not negative"),
        }
    }
}

/// An invalid field of a [`PronySeries`].
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{field} = {value}: {requirement}")]
pub struct PronyError {
    /// The offending field.
    pub field: PronyField,
    /// Its value.
    pub value: f64,
    /// What it must satisfy.
    pub requirement: Requirement,
}

fn check_value(field: PronyField, value: f64, requirement: Requirement) -> Result<(), PronyError> {
    if requirement.holds(value) {
        Ok(())
    } else {
        Err(PronyError {
            field,
            value,
            requirement,
        })
    }
}

// ------------------------------------------------------------------------------------------
// Time domain
// ------------------------------------------------------------------------------------------

/// The exact update of one Maxwell branch's stress over a step in which the strain varies
/// linearly: `s(t + h) = decay s(t) + gain de`, with
///
/// ```text
/// decay = exp(-h / tau),   gain = E_j tau (1 - exp(-h / tau)) / h
/// ```
///
/// the solution of `ds/dt = E_j de/dt - s / tau` with `de/dt = de / h` constant over the step.
/// `0 < decay < 1` for every `h > 0` (unconditionally stable), and `0 < gain <= E_j`: the
/// instantaneous stiffness of the branch over the step never exceeds its spring. For a lumped
/// spring (moduli scaled to N/m) the stress is the branch force in N and `de` the elongation
/// increment in m. Compute it once per branch for a fixed step and reuse it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaxwellStep {
    /// `exp(-h / tau)`, dimensionless.
    pub decay: f64,
    /// `E_j tau (1 - exp(-h / tau)) / h`, Pa per unit strain (N/m for a lumped spring).
    pub gain_pa: f64,
}

impl MaxwellStep {
    /// The coefficients for branch `term` and a step of `step_s` (s, `>= 0`).
    pub fn new(term: &PronyTerm, step_s: f64) -> Self {
        let ratio = step_s / term.relaxation_time_s;
        // (1 - exp(-r)) / r, evaluated with expm1 so that it stays accurate (-> 1) for the
        // short steps, r << 1, that a stiff branch sees in practice.
        let relaxed_fraction = if ratio == 0.0 {
            1.0
        } else {
            -(-ratio).exp_m1() / ratio
        };
        MaxwellStep {
            decay: (-ratio).exp(),
            gain_pa: term.modulus_pa * relaxed_fraction,
        }
    }

    /// The branch stress at the end of the step, from the stress `stress_pa` at its start and
    /// the strain increment `strain_increment` over it.
    pub fn advance(&self, stress_pa: f64, strain_increment: f64) -> f64 {
        self.decay * stress_pa + self.gain_pa * strain_increment
    }
}

/// The exact update of one Maxwell branch's stress over a step `step_s` in which the strain
/// changes linearly by `strain_increment`:
/// `s(t + h) = exp(-h / tau) s(t) + E_j tau (1 - exp(-h / tau)) (de / h)`. Returns Pa.
/// See [`MaxwellStep`], which precomputes the coefficients for a fixed step.
pub fn maxwell_branch_update(
    term: &PronyTerm,
    stress_pa: f64,
    strain_increment: f64,
    step_s: f64,
) -> f64 {
    MaxwellStep::new(term, step_s).advance(stress_pa, strain_increment)
}

// ------------------------------------------------------------------------------------------
// Non-negative least squares (Lawson and Hanson 1974, ch. 23)
// ------------------------------------------------------------------------------------------

/// The solution of a non-negative least-squares problem.
#[derive(Debug, Clone, PartialEq)]
pub struct NnlsSolution {
    /// The minimiser `x >= 0` of `||A x - b||_2`.
    pub x: DVector<f64>,
    /// The residual norm `||A x - b||_2`.
    pub residual_norm: f64,
    /// The number of least-squares subproblems solved (the quantity the limit caps).
    pub iterations: usize,
}

/// Why [`nnls`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NnlsError {
    /// The right-hand side does not have as many rows as the matrix.
    #[error("NNLS: the matrix has {matrix_rows} rows but the right-hand side has {rhs_rows}")]
    DimensionMismatch {
        /// Rows of `A`.
        matrix_rows: usize,
        /// Rows of `b`.
        rhs_rows: usize,
    },
    /// `A` or `b` holds a NaN or an infinity.
    #[error("NNLS: the matrix or the right-hand side holds a non-finite value")]
    NonFinite,
    /// The iteration limit was reached before the optimality conditions held.
    #[error(
        "NNLS did not converge within {limit} least-squares solves (3 n for n = {columns} \
         unknowns): {active} columns were active and the largest dual variable was {max_dual:e} \
         against a tolerance of {tolerance:e}"
    )]
    IterationLimit {
        /// The limit reached.
        limit: usize,
        /// The number of unknowns `n`.
        columns: usize,
        /// The size of the active (positive) set when it stopped.
        active: usize,
        /// The largest component of `w = A^T (b - A x)` over the inactive set.
        max_dual: f64,
        /// The tolerance below which `w` counts as non-positive.
        tolerance: f64,
    },
    /// A subproblem on a subset of an independent set of columns was numerically singular,
    /// which exact arithmetic rules out; the problem is too ill-conditioned.
    #[error("NNLS: a least-squares subproblem on {columns} columns was numerically singular")]
    SingularSubproblem {
        /// Columns in the subproblem.
        columns: usize,
    },
}

/// The iteration limit of [`nnls`] for `columns` unknowns: `3 n`, as in Lawson and Hanson's
/// Fortran NNLS (`ITMAX = 3 N`), counted as least-squares subproblems solved.
pub const fn nnls_iteration_limit(columns: usize) -> usize {
    3 * columns
}

/// Solves `min ||A x - b||_2` subject to `x >= 0` by Lawson and Hanson's active-set algorithm
/// (1974, ch. 23), with the limit [`nnls_iteration_limit`].
///
/// The steps, numbered as in the book:
///
/// 1. Start from `x = 0` with every index in the zero set `Z` and none in the positive set `P`.
/// 2. Compute the dual vector (the negative gradient of `||A x - b||^2 / 2`)
///    `w = A^T (b - A x)`.
/// 3. If `Z` is empty, or `w_j <= tol` for every `j` in `Z`, stop: `x` satisfies the
///    Kuhn-Tucker conditions (`w_j = 0` on `P`, `w_j <= 0` on `Z`) and is optimal. Here
///    `tol = 10 eps max(m, n) ||A||_F ||b||_2`, a rounding-level bound on `w`.
/// 4. Pick `t` in `Z` with the largest `w_t`: moving `x_t` off zero lowers the residual
///    fastest.
/// 5. Move `t` from `Z` to `P`.
/// 6. Solve the unconstrained least-squares problem on the columns in `P` (QR factorisation),
///    giving `z` (with `z_j = 0` for `j` in `Z`).
/// 7. If `z_j > 0` for every `j` in `P`, set `x = z` and go to step 2.
/// 8. Otherwise find, over the `j` in `P` with `z_j <= 0`, the smallest ratio
///    `alpha = x_j / (x_j - z_j)`,
/// 9. which is the longest step from `x` towards `z` that keeps `x >= 0`;
/// 10. set `x = x + alpha (z - x)`;
/// 11. move every `j` of `P` with `x_j = 0` back to `Z` and go to step 6.
///
/// Two safeguards of the book's Fortran are kept, since in floating point the guarantee that
/// the entering `z_t` is positive (its Lemma 23.17) can fail: a column `t` whose subproblem
/// gives `z_t <= 0`, or that is numerically dependent on the columns already in `P`, is
/// refused and the next largest `w` tried; and `P` never grows beyond `m` columns.
pub fn nnls(a: &DMatrix<f64>, b: &DVector<f64>) -> Result<NnlsSolution, NnlsError> {
    nnls_with_iteration_limit(a, b, nnls_iteration_limit(a.ncols()))
}

/// [`nnls`] with an explicit limit on the number of least-squares subproblems solved.
pub fn nnls_with_iteration_limit(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    limit: usize,
) -> Result<NnlsSolution, NnlsError> {
    let (rows, columns) = a.shape();
    if b.len() != rows {
        return Err(NnlsError::DimensionMismatch {
            matrix_rows: rows,
            rhs_rows: b.len(),
        });
    }
    if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return Err(NnlsError::NonFinite);
    }
    let tolerance = 10.0 * f64::EPSILON * rows.max(columns) as f64 * a.norm() * b.norm();

    // Step 1.
    let mut x = DVector::<f64>::zeros(columns);
    let mut positive = vec![false; columns];
    let mut iterations = 0_usize;

    loop {
        // Step 2.
        let w = a.tr_mul(&(b - a * &x));
        // Steps 3-6, with the refusal safeguard: `refused` marks the columns tried and refused
        // since the last one that entered.
        let mut refused = vec![false; columns];
        let entered = loop {
            let active = positive.iter().filter(|&&p| p).count();
            if active >= rows {
                break None;
            }
            let candidate = (0..columns)
                .filter(|&j| !positive[j] && !refused[j])
                .max_by(|&i, &j| w[i].total_cmp(&w[j]));
            let t = match candidate {
                Some(t) if w[t] > tolerance => t,
                _ => break None,
            };
            iterations += 1;
            if iterations > limit {
                return Err(iteration_limit_error(
                    limit, columns, &positive, &w, tolerance,
                ));
            }
            positive[t] = true;
            match solve_on_columns(a, b, &positive) {
                Some(z) if z[t] > 0.0 => break Some(z),
                _ => {
                    positive[t] = false;
                    refused[t] = true;
                }
            }
        };
        let Some(mut z) = entered else {
            break;
        };
        // Steps 7-11.
        loop {
            if (0..columns).all(|j| !positive[j] || z[j] > 0.0) {
                x = z;
                break;
            }
            let mut alpha = f64::INFINITY;
            let mut blocking = 0;
            for j in (0..columns).filter(|&j| positive[j] && z[j] <= 0.0) {
                let ratio = x[j] / (x[j] - z[j]);
                if ratio < alpha {
                    alpha = ratio;
                    blocking = j;
                }
            }
            x += (&z - &x) * alpha;
            // The blocking index is zero in exact arithmetic; set it so, so that at least one
            // index leaves P and the inner loop terminates.
            x[blocking] = 0.0;
            for j in 0..columns {
                if positive[j] && x[j] <= 0.0 {
                    x[j] = 0.0;
                    positive[j] = false;
                }
            }
            iterations += 1;
            if iterations > limit {
                let w = a.tr_mul(&(b - a * &x));
                return Err(iteration_limit_error(
                    limit, columns, &positive, &w, tolerance,
                ));
            }
            z = solve_on_columns(a, b, &positive).ok_or(NnlsError::SingularSubproblem {
                columns: positive.iter().filter(|&&p| p).count(),
            })?;
        }
    }
    let residual_norm = (b - a * &x).norm();
    Ok(NnlsSolution {
        x,
        residual_norm,
        iterations,
    })
}

fn iteration_limit_error(
    limit: usize,
    columns: usize,
    positive: &[bool],
    w: &DVector<f64>,
    tolerance: f64,
) -> NnlsError {
    let max_dual = (0..columns)
        .filter(|&j| !positive[j])
        .map(|j| w[j])
        .fold(f64::NEG_INFINITY, f64::max);
    NnlsError::IterationLimit {
        limit,
        columns,
        active: positive.iter().filter(|&&p| p).count(),
        max_dual,
        tolerance,
    }
}

/// The unconstrained least-squares solution on the columns marked `selected`, scattered back
/// to full length with zeros elsewhere; `None` if those columns are numerically dependent.
fn solve_on_columns(a: &DMatrix<f64>, b: &DVector<f64>, selected: &[bool]) -> Option<DVector<f64>> {
    let indices: Vec<usize> = (0..a.ncols()).filter(|&j| selected[j]).collect();
    let mut solution = DVector::<f64>::zeros(a.ncols());
    if indices.is_empty() {
        return Some(solution);
    }
    let sub = a.select_columns(indices.iter());
    let dependence_bound = 100.0 * f64::EPSILON * sub.norm();
    let qr = sub.qr();
    let mut rhs = b.clone();
    qr.q_tr_mul(&mut rhs);
    let r = qr.r();
    let k = indices.len();
    // A column numerically in the span of the ones before it leaves a negligible diagonal
    // entry in R; the triangular solve would amplify rounding without bound.
    if r.nrows() < k || (0..k).any(|i| r[(i, i)].abs() <= dependence_bound) {
        return None;
    }
    let z = r.solve_upper_triangular(&rhs.rows(0, k))?;
    for (position, &j) in indices.iter().enumerate() {
        solution[j] = z[position];
    }
    Some(solution)
}

// ------------------------------------------------------------------------------------------
// Fits
// ------------------------------------------------------------------------------------------

/// The relative tolerances a fit must meet, as the largest relative error over its check
/// points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitTolerance {
    /// Largest allowed `|E'_fit - E'_target| / E'_target`.
    pub storage_modulus_rel: f64,
    /// Largest allowed `|eta_fit - eta_target| / eta_target`.
    pub loss_factor_rel: f64,
}

impl FitTolerance {
    /// The same relative tolerance on the storage modulus and on the loss factor.
    pub fn uniform(relative: f64) -> Self {
        FitTolerance {
            storage_modulus_rel: relative,
            loss_factor_rel: relative,
        }
    }
}

/// What a fit reached, measured at its check points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Largest `|E'_fit - E'_target| / E'_target` over the check points.
    pub max_storage_error_rel: f64,
    /// The frequency of that largest storage error, Hz.
    pub max_storage_error_at_hz: f64,
    /// Largest `|eta_fit - eta_target| / eta_target` over the check points.
    pub max_loss_factor_error_rel: f64,
    /// The frequency of that largest loss-factor error, Hz.
    pub max_loss_factor_error_at_hz: f64,
    /// The number of check points the errors are measured at.
    pub points: usize,
    /// The number of frequencies the least-squares problem was posed at (two rows each).
    pub fit_points: usize,
    /// The number of Maxwell terms with a non-zero modulus in the result.
    pub terms_used: usize,
    /// The number of candidate relaxation times offered to NNLS.
    pub terms_offered: usize,
    /// The shortest candidate relaxation time, s.
    pub shortest_relaxation_time_s: f64,
    /// The longest candidate relaxation time, s.
    pub longest_relaxation_time_s: f64,
    /// The lower edge of the fitted band, Hz.
    pub band_lo_hz: f64,
    /// The upper edge of the fitted band, Hz.
    pub band_hi_hz: f64,
    /// `E'_fit(band_hi) / E'_fit(band_lo)`: how much the fitted storage modulus rises over the
    /// band.
    pub storage_rise: f64,
    /// The same ratio of the target (the Kjartansson power law `(f_hi / f_lo)^(2 gamma)` for a
    /// constant-loss fit, the table's last over first storage modulus in the band for a table).
    pub target_storage_rise: f64,
    /// The number of least-squares subproblems NNLS solved.
    pub nnls_iterations: usize,
}

/// A fitted series and what it reached.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fit {
    /// The fitted material, with only its non-zero terms, sorted by relaxation time.
    pub series: PronySeries,
    /// The errors reached and the fit's bookkeeping.
    pub report: FitReport,
}

/// Why a fit failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// A scalar argument is out of range.
    #[error("{field} = {value}: {requirement}")]
    InvalidArgument {
        /// The argument's name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// An entry of a table is non-finite, negative or zero.
    #[error("points[{index}].{field} = {value}: {requirement}")]
    InvalidTableEntry {
        /// The row of the table, from zero.
        index: usize,
        /// The column.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// The table's frequencies do not increase.
    #[error(
        "points[{index}].frequency_hz = {frequency_hz} Hz comes after {previous_hz} Hz: the \
         table must be sorted by increasing frequency"
    )]
    UnsortedTable {
        /// The row that is out of order.
        index: usize,
        /// Its frequency, Hz.
        frequency_hz: f64,
        /// The frequency of the row before it, Hz.
        previous_hz: f64,
    },
    /// Two rows share a frequency.
    #[error("points[{index}].frequency_hz = {frequency_hz} Hz repeats the row before it")]
    DuplicateFrequency {
        /// The second of the two rows.
        index: usize,
        /// The repeated frequency, Hz.
        frequency_hz: f64,
    },
    /// Fewer table points (in the band) than relaxation times to fit.
    #[error(
        "the table has {points} points in the fitted band but the fit has {terms} relaxation \
         times: it needs at least as many points as terms, and two at least"
    )]
    TooFewPoints {
        /// Points in the band.
        points: usize,
        /// Relaxation times offered.
        terms: usize,
    },
    /// The fit band is not inside the table's frequency range.
    #[error(
        "the fit band {band_lo_hz} Hz to {band_hi_hz} Hz is outside the table, which covers \
         {table_lo_hz} Hz to {table_hi_hz} Hz"
    )]
    BandOutsideTable {
        /// Lower edge of the band asked, Hz.
        band_lo_hz: f64,
        /// Upper edge of the band asked, Hz.
        band_hi_hz: f64,
        /// The table's lowest frequency, Hz.
        table_lo_hz: f64,
        /// The table's highest frequency, Hz.
        table_hi_hz: f64,
    },
    /// The least-squares fit put no weight on the relaxed modulus, so the result would have
    /// `E_inf = 0` and no static stiffness.
    #[error(
        "the fit gave a zero relaxed modulus: the data show no low-frequency plateau within \
         the relaxation-time grid; widen the margin or the band"
    )]
    NoRelaxedModulus,
    /// NNLS failed.
    #[error(transparent)]
    Nnls(#[from] NnlsError),
    /// The fit misses the stated tolerance. The rejected fit is attached for inspection.
    #[error(
        "the fit reached a relative error of {storage_reached_rel:.3e} in E' and \
         {loss_factor_reached_rel:.3e} in the loss factor, against {storage_asked_rel:.3e} and \
         {loss_factor_asked_rel:.3e} asked"
    )]
    ToleranceMissed {
        /// Largest relative storage-modulus error reached.
        storage_reached_rel: f64,
        /// Largest relative storage-modulus error allowed.
        storage_asked_rel: f64,
        /// Largest relative loss-factor error reached.
        loss_factor_reached_rel: f64,
        /// Largest relative loss-factor error allowed.
        loss_factor_asked_rel: f64,
        /// The rejected fit.
        fit: Box<Fit>,
    },
}

/// Kjartansson's (1979) constant-Q model, normalised to a storage modulus at a reference
/// frequency: `E*(omega) = E_0 (i omega / omega_0)^(2 gamma)`, `gamma = atan(eta) / pi`, so
/// that `E'(f) = storage_modulus_pa (f / reference_frequency_hz)^(2 gamma)` and `E'' = eta E'`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantQModel {
    /// The loss factor `eta`, constant at every frequency.
    pub loss_factor: f64,
    /// The storage modulus at the reference frequency, Pa.
    pub storage_modulus_pa: f64,
    /// The reference frequency `f_0`, Hz.
    pub reference_frequency_hz: f64,
}

impl ConstantQModel {
    /// The power-law exponent `2 gamma = (2 / pi) atan(eta)` of the storage modulus.
    pub fn exponent(&self) -> f64 {
        2.0 / PI * self.loss_factor.atan()
    }

    /// The complex modulus, Pa, at angular frequency `omega_rad_s`.
    pub fn complex_modulus_pa(&self, omega_rad_s: f64) -> Complex64 {
        let frequency_hz = omega_rad_s / (2.0 * PI);
        let storage = self.storage_modulus_pa(frequency_hz);
        Complex64::new(storage, self.loss_factor * storage)
    }

    /// The storage modulus `E'(f)`, Pa, at `frequency_hz`.
    pub fn storage_modulus_pa(&self, frequency_hz: f64) -> f64 {
        self.storage_modulus_pa * (frequency_hz / self.reference_frequency_hz).powf(self.exponent())
    }

    /// The loss modulus `E''(f) = eta E'(f)`, Pa, at `frequency_hz`.
    pub fn loss_modulus_pa(&self, frequency_hz: f64) -> f64 {
        self.loss_factor * self.storage_modulus_pa(frequency_hz)
    }

    /// `E'(f_hi) / E'(f_lo) = (f_hi / f_lo)^(2 gamma)`.
    pub fn storage_rise(&self, band_lo_hz: f64, band_hi_hz: f64) -> f64 {
        (band_hi_hz / band_lo_hz).powf(self.exponent())
    }
}

/// A constant loss factor over a band, holding the storage modulus at a stated frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantLossFactorTarget {
    /// The loss factor `eta > 0`.
    pub loss_factor: f64,
    /// The lower edge of the band, Hz.
    pub band_lo_hz: f64,
    /// The upper edge of the band, Hz (above the lower).
    pub band_hi_hz: f64,
    /// The storage modulus held, Pa.
    pub storage_modulus_pa: f64,
    /// The frequency at which it is held, Hz, inside the band.
    pub at_frequency_hz: f64,
}

impl ConstantLossFactorTarget {
    /// The Kjartansson model that the fit approximates.
    pub fn constant_q_model(&self) -> ConstantQModel {
        ConstantQModel {
            loss_factor: self.loss_factor,
            storage_modulus_pa: self.storage_modulus_pa,
            reference_frequency_hz: self.at_frequency_hz,
        }
    }
}

/// How the relaxation-time grid is spaced.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RelaxationTimes {
    /// This many relaxation times per decade (rounded up to whole steps over the grid's span).
    PerDecade(f64),
    /// Exactly this many relaxation times over the grid's span.
    Count(usize),
}

/// Settings of [`fit_constant_loss_factor_with`]; see the module docs for why the defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConstantLossFactorSettings {
    /// The relaxation-time grid. Default: 2 per decade.
    pub relaxation_times: RelaxationTimes,
    /// Decades by which the grid extends beyond the band on each side. Default: 1.
    pub margin_decades: f64,
    /// Frequencies per decade at which the least-squares problem is posed, over the band.
    /// Default: 20, ten samples per term, so the discrete sum stands for the integral of the
    /// squared relative error over log frequency.
    pub fit_points_per_decade: f64,
    /// Log-spaced frequencies over the band at which the errors are measured. Default: 200.
    pub check_points: usize,
}

impl Default for ConstantLossFactorSettings {
    fn default() -> Self {
        ConstantLossFactorSettings {
            relaxation_times: RelaxationTimes::PerDecade(2.0),
            margin_decades: 1.0,
            fit_points_per_decade: 20.0,
            check_points: 200,
        }
    }
}

/// Fits a Prony series to a constant loss factor `loss_factor` over `band_lo_hz` to
/// `band_hi_hz`, with storage modulus `storage_modulus_pa` at `at_frequency_hz`, using the
/// default [`ConstantLossFactorSettings`]. See [`fit_constant_loss_factor_with`].
pub fn fit_constant_loss_factor(
    loss_factor: f64,
    band_lo_hz: f64,
    band_hi_hz: f64,
    storage_modulus_pa: f64,
    at_frequency_hz: f64,
    tolerance: FitTolerance,
) -> Result<Fit, FitError> {
    fit_constant_loss_factor_with(
        &ConstantLossFactorTarget {
            loss_factor,
            band_lo_hz,
            band_hi_hz,
            storage_modulus_pa,
            at_frequency_hz,
        },
        &ConstantLossFactorSettings::default(),
        tolerance,
    )
}

/// Fits a Prony series to Kjartansson's constant-Q model of `target` (module docs): NNLS on
/// relative storage and loss residuals at log-spaced frequencies over the band, then one scale
/// factor so that `E'(at_frequency_hz)` is exactly the stated modulus. The errors are measured
/// against the constant-Q target at `settings.check_points` log-spaced frequencies over the
/// band, and a fit that misses `tolerance` is refused.
pub fn fit_constant_loss_factor_with(
    target: &ConstantLossFactorTarget,
    settings: &ConstantLossFactorSettings,
    tolerance: FitTolerance,
) -> Result<Fit, FitError> {
    require_positive("loss_factor", target.loss_factor)?;
    let (band_lo_hz, band_hi_hz) = check_band(target.band_lo_hz, target.band_hi_hz)?;
    require_positive("storage_modulus_pa", target.storage_modulus_pa)?;
    require_positive("at_frequency_hz", target.at_frequency_hz)?;
    if target.at_frequency_hz < band_lo_hz || target.at_frequency_hz > band_hi_hz {
        return Err(FitError::InvalidArgument {
            field: "at_frequency_hz",
            value: target.at_frequency_hz,
            requirement: "must lie inside the fitted band",
        });
    }
    check_settings(settings.relaxation_times, settings.margin_decades)?;
    require_positive("fit_points_per_decade", settings.fit_points_per_decade)?;
    if settings.check_points < 2 {
        return Err(FitError::InvalidArgument {
            field: "check_points",
            value: settings.check_points as f64,
            requirement: "must be at least 2",
        });
    }
    check_tolerance(tolerance)?;

    let model = target.constant_q_model();
    let decades = (band_hi_hz / band_lo_hz).log10();
    let fit_count = (decades * settings.fit_points_per_decade).ceil() as usize + 1;
    let fit_frequencies_hz = log_spaced(band_lo_hz, band_hi_hz, fit_count.max(2));
    let storage: Vec<f64> = fit_frequencies_hz
        .iter()
        .map(|&f| model.storage_modulus_pa(f))
        .collect();
    let loss: Vec<f64> = fit_frequencies_hz
        .iter()
        .map(|&f| model.loss_modulus_pa(f))
        .collect();
    let taus = relaxation_time_grid(
        band_lo_hz,
        band_hi_hz,
        settings.margin_decades,
        settings.relaxation_times,
    );
    let (fitted, nnls_iterations) = fit_on_grid(&fit_frequencies_hz, &storage, &loss, &taus)?;
    // One factor for all moduli: it keeps the shape of the fit and makes E'(f_at) exact.
    let series = fitted
        .scaled(target.storage_modulus_pa / fitted.storage_modulus_pa(target.at_frequency_hz));

    let check_frequencies_hz = log_spaced(band_lo_hz, band_hi_hz, settings.check_points);
    let check: Vec<(f64, f64, f64)> = check_frequencies_hz
        .iter()
        .map(|&f| (f, model.storage_modulus_pa(f), model.loss_factor))
        .collect();
    let report = build_report(
        &series,
        &check,
        GridFacts {
            fit_points: fit_frequencies_hz.len(),
            taus: &taus,
            band_lo_hz,
            band_hi_hz,
            target_storage_rise: model.storage_rise(band_lo_hz, band_hi_hz),
            nnls_iterations,
        },
    );
    accept(Fit { series, report }, tolerance)
}

/// The loss column of a DMA table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DmaLoss {
    /// The loss factor `eta = E'' / E'`, dimensionless.
    LossFactor(f64),
    /// The loss modulus `E''`, Pa.
    LossModulusPa(f64),
}

/// One row of a DMA master-curve table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DmaPoint {
    /// The frequency, Hz.
    pub frequency_hz: f64,
    /// The storage modulus `E'`, Pa.
    pub storage_modulus_pa: f64,
    /// The loss factor or the loss modulus.
    pub loss: DmaLoss,
}

impl DmaPoint {
    /// A row given with its loss factor.
    pub fn with_loss_factor(frequency_hz: f64, storage_modulus_pa: f64, loss_factor: f64) -> Self {
        DmaPoint {
            frequency_hz,
            storage_modulus_pa,
            loss: DmaLoss::LossFactor(loss_factor),
        }
    }

    /// A row given with its loss modulus.
    pub fn with_loss_modulus(
        frequency_hz: f64,
        storage_modulus_pa: f64,
        loss_modulus_pa: f64,
    ) -> Self {
        DmaPoint {
            frequency_hz,
            storage_modulus_pa,
            loss: DmaLoss::LossModulusPa(loss_modulus_pa),
        }
    }

    /// The loss factor of the row, dimensionless.
    pub fn loss_factor(&self) -> f64 {
        match self.loss {
            DmaLoss::LossFactor(eta) => eta,
            DmaLoss::LossModulusPa(loss) => loss / self.storage_modulus_pa,
        }
    }

    /// The loss modulus of the row, Pa.
    pub fn loss_modulus_pa(&self) -> f64 {
        match self.loss {
            DmaLoss::LossFactor(eta) => eta * self.storage_modulus_pa,
            DmaLoss::LossModulusPa(loss) => loss,
        }
    }
}

/// Settings of [`fit_table`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TableFitSettings {
    /// The relaxation-time grid. Default: 2 per decade.
    pub relaxation_times: RelaxationTimes,
    /// Decades by which the grid extends beyond the band on each side. Default: 1.
    pub margin_decades: f64,
    /// The band to fit, `[lo, hi]` in Hz, inside the table; the table points in it (ends
    /// included) are fitted. Default: `None`, the whole table.
    pub band_hz: Option<[f64; 2]>,
}

impl Default for TableFitSettings {
    fn default() -> Self {
        TableFitSettings {
            relaxation_times: RelaxationTimes::PerDecade(2.0),
            margin_decades: 1.0,
            band_hz: None,
        }
    }
}

/// Fits a Prony series to a DMA master-curve table by NNLS on relative storage and loss
/// residuals at the table's points (module docs), and reports the errors at those points.
///
/// Refuses: a table with a non-finite, zero or negative entry (a zero loss cannot be fitted
/// in relative terms, and a Prony series has positive loss at every frequency); frequencies
/// that do not strictly increase; a band outside the table; fewer points in the band than
/// relaxation times; and a fit that misses `tolerance`.
pub fn fit_table(
    points: &[DmaPoint],
    settings: &TableFitSettings,
    tolerance: FitTolerance,
) -> Result<Fit, FitError> {
    check_table(points)?;
    check_settings(settings.relaxation_times, settings.margin_decades)?;
    check_tolerance(tolerance)?;
    let (table_lo_hz, table_hi_hz) = match (points.first(), points.last()) {
        (Some(first), Some(last)) => (first.frequency_hz, last.frequency_hz),
        _ => {
            return Err(FitError::TooFewPoints {
                points: 0,
                terms: 2,
            })
        }
    };
    let (band_lo_hz, band_hi_hz) = match settings.band_hz {
        None => (table_lo_hz, table_hi_hz),
        Some([lo, hi]) => {
            let (lo, hi) = check_band(lo, hi)?;
            if lo < table_lo_hz || hi > table_hi_hz {
                return Err(FitError::BandOutsideTable {
                    band_lo_hz: lo,
                    band_hi_hz: hi,
                    table_lo_hz,
                    table_hi_hz,
                });
            }
            (lo, hi)
        }
    };
    let in_band: Vec<&DmaPoint> = points
        .iter()
        .filter(|p| p.frequency_hz >= band_lo_hz && p.frequency_hz <= band_hi_hz)
        .collect();
    let taus = if band_hi_hz > band_lo_hz {
        relaxation_time_grid(
            band_lo_hz,
            band_hi_hz,
            settings.margin_decades,
            settings.relaxation_times,
        )
    } else {
        Vec::new()
    };
    if in_band.len() < taus.len().max(2) {
        return Err(FitError::TooFewPoints {
            points: in_band.len(),
            terms: taus.len().max(2),
        });
    }
    let frequencies_hz: Vec<f64> = in_band.iter().map(|p| p.frequency_hz).collect();
    let storage: Vec<f64> = in_band.iter().map(|p| p.storage_modulus_pa).collect();
    let loss: Vec<f64> = in_band.iter().map(|p| p.loss_modulus_pa()).collect();
    let (series, nnls_iterations) = fit_on_grid(&frequencies_hz, &storage, &loss, &taus)?;

    let check: Vec<(f64, f64, f64)> = in_band
        .iter()
        .map(|p| (p.frequency_hz, p.storage_modulus_pa, p.loss_factor()))
        .collect();
    let target_storage_rise = storage[storage.len() - 1] / storage[0];
    let report = build_report(
        &series,
        &check,
        GridFacts {
            fit_points: frequencies_hz.len(),
            taus: &taus,
            band_lo_hz,
            band_hi_hz,
            target_storage_rise,
            nnls_iterations,
        },
    );
    accept(Fit { series, report }, tolerance)
}

/// `count` log-spaced values from `lo` to `hi`, both included.
fn log_spaced(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    if count < 2 {
        return vec![(lo * hi).sqrt()];
    }
    let ratio = (hi / lo).ln();
    (0..count)
        .map(|i| {
            if i + 1 == count {
                hi
            } else {
                lo * (ratio * i as f64 / (count - 1) as f64).exp()
            }
        })
        .collect()
}

/// The candidate relaxation times for a band (module docs):
/// `1 / (2 pi f_hi) / 10^margin` to `10^margin / (2 pi f_lo)`, log-spaced.
fn relaxation_time_grid(
    band_lo_hz: f64,
    band_hi_hz: f64,
    margin_decades: f64,
    spacing: RelaxationTimes,
) -> Vec<f64> {
    let margin = 10f64.powf(margin_decades);
    let shortest_s = 1.0 / (2.0 * PI * band_hi_hz) / margin;
    let longest_s = margin / (2.0 * PI * band_lo_hz);
    let count = match spacing {
        // The small allowance keeps an exact whole number of steps from rounding up.
        RelaxationTimes::PerDecade(per_decade) => {
            ((longest_s / shortest_s).log10() * per_decade - 1e-9).ceil() as usize + 1
        }
        RelaxationTimes::Count(count) => count,
    };
    log_spaced(shortest_s, longest_s, count)
}

/// NNLS for `E_inf` and the moduli of the terms at `taus`, on relative residuals of the
/// storage and loss moduli at `frequencies_hz`. Returns the series (non-zero terms only,
/// sorted by relaxation time) and the NNLS iteration count.
fn fit_on_grid(
    frequencies_hz: &[f64],
    storage_pa: &[f64],
    loss_pa: &[f64],
    taus: &[f64],
) -> Result<(PronySeries, usize), FitError> {
    let points = frequencies_hz.len();
    let unknowns = taus.len() + 1;
    // Unknowns in units of a typical modulus, so that the matrix entries are of order one.
    let reference_pa = storage_pa.iter().sum::<f64>() / points as f64;
    let mut a = DMatrix::<f64>::zeros(2 * points, unknowns);
    for (k, &f) in frequencies_hz.iter().enumerate() {
        let omega = 2.0 * PI * f;
        let storage_row = 2 * k;
        let loss_row = 2 * k + 1;
        a[(storage_row, 0)] = reference_pa / storage_pa[k];
        for (j, &tau) in taus.iter().enumerate() {
            let basis = PronyTerm {
                modulus_pa: reference_pa,
                relaxation_time_s: tau,
            }
            .complex_modulus_pa(omega);
            a[(storage_row, j + 1)] = basis.re / storage_pa[k];
            a[(loss_row, j + 1)] = basis.im / loss_pa[k];
        }
    }
    // Every target divided by itself: the right-hand side is all ones.
    let b = DVector::<f64>::from_element(2 * points, 1.0);
    // Scaling each column to unit norm leaves the NNLS minimiser unchanged (x_j scales
    // inversely) but makes step 4's "largest w_j" the column best correlated with the
    // residual rather than the one with the largest entries.
    let norms: Vec<f64> = a.column_iter().map(|c| c.norm()).collect();
    for (j, &norm) in norms.iter().enumerate() {
        if norm > 0.0 {
            a.column_mut(j).unscale_mut(norm);
        }
    }
    let solution = nnls(&a, &b)?;
    let coefficient = |j: usize| -> f64 {
        if norms[j] > 0.0 {
            solution.x[j] / norms[j] * reference_pa
        } else {
            0.0
        }
    };
    let relaxed_modulus_pa = coefficient(0);
    if relaxed_modulus_pa <= 0.0 {
        return Err(FitError::NoRelaxedModulus);
    }
    // The grid is sorted, so the kept terms are too.
    let terms = taus
        .iter()
        .enumerate()
        .map(|(j, &tau)| PronyTerm {
            modulus_pa: coefficient(j + 1),
            relaxation_time_s: tau,
        })
        .filter(|t| t.modulus_pa > 0.0)
        .collect();
    Ok((
        PronySeries {
            relaxed_modulus_pa,
            terms,
        },
        solution.iterations,
    ))
}

/// Facts about the fit's grid that go into its report.
struct GridFacts<'a> {
    fit_points: usize,
    taus: &'a [f64],
    band_lo_hz: f64,
    band_hi_hz: f64,
    target_storage_rise: f64,
    nnls_iterations: usize,
}

/// The report of `series` against `check`: (frequency Hz, target E' Pa, target eta).
fn build_report(series: &PronySeries, check: &[(f64, f64, f64)], facts: GridFacts) -> FitReport {
    let mut storage_error = (0.0, f64::NAN);
    let mut loss_error = (0.0, f64::NAN);
    for &(f, storage_target, eta_target) in check {
        let storage = (series.storage_modulus_pa(f) - storage_target).abs() / storage_target;
        let eta = (series.loss_factor(f) - eta_target).abs() / eta_target;
        // A NaN error must be reported, not skipped: it compares as the largest.
        if storage.is_nan() || storage > storage_error.0 {
            storage_error = (storage, f);
        }
        if eta.is_nan() || eta > loss_error.0 {
            loss_error = (eta, f);
        }
    }
    FitReport {
        max_storage_error_rel: storage_error.0,
        max_storage_error_at_hz: storage_error.1,
        max_loss_factor_error_rel: loss_error.0,
        max_loss_factor_error_at_hz: loss_error.1,
        points: check.len(),
        fit_points: facts.fit_points,
        terms_used: series.terms.len(),
        terms_offered: facts.taus.len(),
        shortest_relaxation_time_s: facts.taus.first().copied().unwrap_or(f64::NAN),
        longest_relaxation_time_s: facts.taus.last().copied().unwrap_or(f64::NAN),
        band_lo_hz: facts.band_lo_hz,
        band_hi_hz: facts.band_hi_hz,
        storage_rise: series.storage_modulus_pa(facts.band_hi_hz)
            / series.storage_modulus_pa(facts.band_lo_hz),
        target_storage_rise: facts.target_storage_rise,
        nnls_iterations: facts.nnls_iterations,
    }
}

/// The fit if it meets `tolerance`, else the error saying what it reached.
fn accept(fit: Fit, tolerance: FitTolerance) -> Result<Fit, FitError> {
    let report = &fit.report;
    // Written so that a NaN error fails the test.
    let storage_ok = report.max_storage_error_rel <= tolerance.storage_modulus_rel;
    let loss_ok = report.max_loss_factor_error_rel <= tolerance.loss_factor_rel;
    if storage_ok && loss_ok {
        Ok(fit)
    } else {
        Err(FitError::ToleranceMissed {
            storage_reached_rel: report.max_storage_error_rel,
            storage_asked_rel: tolerance.storage_modulus_rel,
            loss_factor_reached_rel: report.max_loss_factor_error_rel,
            loss_factor_asked_rel: tolerance.loss_factor_rel,
            fit: Box::new(fit),
        })
    }
}

fn require_positive(field: &'static str, value: f64) -> Result<(), FitError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(FitError::InvalidArgument {
            field,
            value,
            requirement: "must be finite and greater than zero",
        })
    }
}

fn check_band(band_lo_hz: f64, band_hi_hz: f64) -> Result<(f64, f64), FitError> {
    require_positive("band_lo_hz", band_lo_hz)?;
    require_positive("band_hi_hz", band_hi_hz)?;
    if band_hi_hz <= band_lo_hz {
        return Err(FitError::InvalidArgument {
            field: "band_hi_hz",
            value: band_hi_hz,
            requirement: "must be above band_lo_hz",
        });
    }
    Ok((band_lo_hz, band_hi_hz))
}

fn check_settings(spacing: RelaxationTimes, margin_decades: f64) -> Result<(), FitError> {
    match spacing {
        RelaxationTimes::PerDecade(per_decade) => {
            require_positive("relaxation_times.per_decade", per_decade)?
        }
        RelaxationTimes::Count(0) => {
            return Err(FitError::InvalidArgument {
                field: "relaxation_times.count",
                value: 0.0,
                requirement: "must be at least 1",
            })
        }
        RelaxationTimes::Count(_) => {}
    }
    if !(margin_decades.is_finite() && margin_decades >= 0.0) {
        return Err(FitError::InvalidArgument {
            field: "margin_decades",
            value: margin_decades,
            requirement: "must be finite and not negative",
        });
    }
    Ok(())
}

fn check_tolerance(tolerance: FitTolerance) -> Result<(), FitError> {
    require_positive(
        "tolerance.storage_modulus_rel",
        tolerance.storage_modulus_rel,
    )?;
    require_positive("tolerance.loss_factor_rel", tolerance.loss_factor_rel)
}

fn check_table(points: &[DmaPoint]) -> Result<(), FitError> {
    const POSITIVE: &str = "must be finite and greater than zero";
    for (index, point) in points.iter().enumerate() {
        let (loss_field, loss_value) = match point.loss {
            DmaLoss::LossFactor(eta) => ("loss_factor", eta),
            DmaLoss::LossModulusPa(loss) => ("loss_modulus_pa", loss),
        };
        for (field, value) in [
            ("frequency_hz", point.frequency_hz),
            ("storage_modulus_pa", point.storage_modulus_pa),
            (loss_field, loss_value),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(FitError::InvalidTableEntry {
                    index,
                    field,
                    value,
                    requirement: POSITIVE,
                });
            }
        }
        if index > 0 {
            let previous_hz = points[index - 1].frequency_hz;
            if point.frequency_hz == previous_hz {
                return Err(FitError::DuplicateFrequency {
                    index,
                    frequency_hz: point.frequency_hz,
                });
            }
            if point.frequency_hz < previous_hz {
                return Err(FitError::UnsortedTable {
                    index,
                    frequency_hz: point.frequency_hz,
                    previous_hz,
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::LN_10;

    // ---- helpers ---------------------------------------------------------------------

    /// SplitMix64: a small deterministic generator, so the tests need no extra crate.
    struct SplitMix64(u64);

    impl SplitMix64 {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        /// Uniform in [-1, 1).
        fn symmetric(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    fn sls() -> PronySeries {
        PronySeries {
            relaxed_modulus_pa: 2.0e6,
            terms: vec![PronyTerm {
                modulus_pa: 3.0e6,
                relaxation_time_s: 1.0e-3,
            }],
        }
    }

    /// Drives `series` with strain `strain(t)` sampled every `step_s` for `steps` steps,
    /// using the exact update; returns (t, strain, stress) samples, starting at rest.
    fn drive(
        series: &PronySeries,
        step_s: f64,
        steps: usize,
        strain: impl Fn(f64) -> f64,
    ) -> Vec<(f64, f64, f64)> {
        let branch_steps = series.branch_steps(step_s);
        let mut branch_stress = vec![0.0; series.terms.len()];
        let mut e_prev = strain(0.0);
        let mut out = Vec::with_capacity(steps + 1);
        // At rest: the branches carry no stress yet.
        out.push((0.0, e_prev, series.relaxed_modulus_pa * e_prev));
        for n in 1..=steps {
            let t = n as f64 * step_s;
            let e = strain(t);
            for (s, step) in branch_stress.iter_mut().zip(&branch_steps) {
                *s = step.advance(*s, e - e_prev);
            }
            let sigma = series.relaxed_modulus_pa * e + branch_stress.iter().sum::<f64>();
            out.push((t, e, sigma));
            e_prev = e;
        }
        out
    }

    // ---- the material law ------------------------------------------------------------

    #[test]
    fn complex_modulus_has_the_relaxed_and_glassy_limits() {
        let series = PronySeries {
            relaxed_modulus_pa: 1.0e6,
            terms: vec![
                PronyTerm {
                    modulus_pa: 2.0e6,
                    relaxation_time_s: 1.0e-2,
                },
                PronyTerm {
                    modulus_pa: 5.0e5,
                    relaxation_time_s: 1.0e-5,
                },
            ],
        };
        assert!(series.validate().is_ok());
        assert!(rel(series.complex_modulus_pa(1e-9).re, 1.0e6) < 1e-9);
        assert!(
            rel(
                series.complex_modulus_pa(1e15).re,
                series.glassy_modulus_pa()
            ) < 1e-9
        );
        assert_eq!(series.glassy_modulus_pa(), 3.5e6);
        assert!(rel(series.relaxation_modulus_pa(0.0), 3.5e6) < 1e-15);
        assert!(rel(series.relaxation_modulus_pa(10.0), 1.0e6) < 1e-15);
        // The definitions, term by term, against complex arithmetic.
        let omega = 2.0 * PI * 37.0;
        let mut direct = Complex64::new(series.relaxed_modulus_pa, 0.0);
        for t in &series.terms {
            let iwt = Complex64::new(0.0, omega * t.relaxation_time_s);
            direct += t.modulus_pa * iwt / (1.0 + iwt);
        }
        let got = series.complex_modulus_pa(omega);
        assert!((got - direct).norm() / direct.norm() < 1e-14);
        assert!(rel(series.storage_modulus_pa(37.0), direct.re) < 1e-14);
        assert!(rel(series.loss_modulus_pa(37.0), direct.im) < 1e-14);
        assert!(rel(series.loss_factor(37.0), direct.im / direct.re) < 1e-14);
        assert_eq!(series.terms[0].viscosity_pa_s(), 2.0e4);
    }

    #[test]
    fn validate_names_the_field_and_the_reason() {
        let good = sls();
        let cases: Vec<(PronySeries, &str)> = vec![
            (
                PronySeries {
                    relaxed_modulus_pa: 0.0,
                    ..good.clone()
                },
                "relaxed_modulus_pa = 0: must be finite and greater than zero",
            ),
            (
                PronySeries {
                    relaxed_modulus_pa: f64::NAN,
                    ..good.clone()
                },
                "relaxed_modulus_pa = NaN: must be finite and greater than zero",
            ),
            (
                PronySeries {
                    relaxed_modulus_pa: 1.0,
                    terms: vec![
                        good.terms[0],
                        PronyTerm {
                            modulus_pa: -1.0,
                            relaxation_time_s: 1.0,
                        },
                    ],
                },
                "terms[1].modulus_pa = -1: must be finite and not negative",
            ),
            (
                PronySeries {
                    relaxed_modulus_pa: 1.0,
                    terms: vec![PronyTerm {
                        modulus_pa: f64::INFINITY,
                        relaxation_time_s: 1.0,
                    }],
                },
                "terms[0].modulus_pa = inf: must be finite and not negative",
            ),
            (
                PronySeries {
                    relaxed_modulus_pa: 1.0,
                    terms: vec![
                        good.terms[0],
                        good.terms[0],
                        PronyTerm {
                            modulus_pa: 1.0,
                            relaxation_time_s: 0.0,
                        },
                    ],
                },
                "terms[2].relaxation_time_s = 0: must be finite and greater than zero",
            ),
            (
                PronySeries {
                    relaxed_modulus_pa: 1.0,
                    terms: vec![PronyTerm {
                        modulus_pa: 1.0,
                        relaxation_time_s: -2.0,
                    }],
                },
                "terms[0].relaxation_time_s = -2: must be finite and greater than zero",
            ),
        ];
        for (series, message) in cases {
            let error = series.validate().expect_err("invalid series accepted");
            assert_eq!(error.to_string(), message);
        }
        // A zero branch modulus is allowed (the branch is absent).
        let zero_branch = PronySeries {
            relaxed_modulus_pa: 1.0,
            terms: vec![PronyTerm {
                modulus_pa: 0.0,
                relaxation_time_s: 1.0,
            }],
        };
        assert!(zero_branch.validate().is_ok());
        let error = PronySeries {
            relaxed_modulus_pa: -3.0,
            terms: vec![],
        }
        .validate()
        .expect_err("negative accepted");
        assert_eq!(error.field, PronyField::RelaxedModulus);
        assert_eq!(error.requirement, Requirement::FinitePositive);
    }

    #[test]
    fn scaled_multiplies_every_modulus_and_keeps_the_times() {
        let series = sls();
        let area_m2 = PI * 0.043f64.powi(2) / 4.0;
        let length_m = 0.015;
        let spring = series.scaled(area_m2 / length_m);
        assert!(spring.validate().is_ok());
        for f in [1.0, 100.0, 1e4] {
            let expected = series.complex_modulus_pa(2.0 * PI * f) * (area_m2 / length_m);
            let got = spring.complex_modulus_pa(2.0 * PI * f);
            assert!((got - expected).norm() / expected.norm() < 1e-14);
        }
        assert_eq!(
            spring.terms[0].relaxation_time_s,
            series.terms[0].relaxation_time_s
        );
    }

    // ---- the exact update ------------------------------------------------------------

    #[test]
    fn exact_update_matches_a_fine_step_integration() {
        let term = PronyTerm {
            modulus_pa: 3.0e6,
            relaxation_time_s: 1.0e-3,
        };
        for step_over_tau in [1e-4, 0.1, 1.0, 7.0] {
            let h = step_over_tau * term.relaxation_time_s;
            let de = 2.0e-3;
            let s0 = 1.5e3;
            let exact = maxwell_branch_update(&term, s0, de, h);
            // RK4 on ds/dt = E de/h - s / tau with 20 000 substeps.
            let rate = |s: f64| term.modulus_pa * de / h - s / term.relaxation_time_s;
            let substeps = 20_000;
            let dt = h / substeps as f64;
            let mut s = s0;
            for _ in 0..substeps {
                let k1 = rate(s);
                let k2 = rate(s + 0.5 * dt * k1);
                let k3 = rate(s + 0.5 * dt * k2);
                let k4 = rate(s + dt * k3);
                s += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            }
            eprintln!(
                "h/tau = {step_over_tau}: exact vs RK4 {:.2e}",
                rel(exact, s)
            );
            assert!(
                rel(exact, s) < 1e-6,
                "h/tau = {step_over_tau}: exact {exact}, RK4 {s}"
            );
        }
        // The limits: a zero step changes nothing; the gain never exceeds the spring.
        let zero = MaxwellStep::new(&term, 0.0);
        assert_eq!(zero.decay, 1.0);
        assert_eq!(zero.gain_pa, term.modulus_pa);
        for h in [1e-9, 1e-3, 1.0] {
            let step = MaxwellStep::new(&term, h);
            // exp(-1000) underflows to zero for the longest step: still a decay, never growth.
            assert!((0.0..1.0).contains(&step.decay));
            assert!(step.gain_pa > 0.0 && step.gain_pa <= term.modulus_pa);
        }
    }

    #[test]
    fn step_strain_relaxes_as_the_relaxation_modulus() {
        let series = PronySeries {
            relaxed_modulus_pa: 1.0e6,
            terms: vec![
                PronyTerm {
                    modulus_pa: 2.0e6,
                    relaxation_time_s: 3.0e-3,
                },
                PronyTerm {
                    modulus_pa: 8.0e5,
                    relaxation_time_s: 4.0e-5,
                },
            ],
        };
        let strain = 0.01;
        // The step applied as a ramp over 1e-12 s: the ramp shifts the response by a factor
        // (tau / h0)(exp(h0 / tau) - 1) = 1 + h0 / (2 tau) ~ 1 + 1.3e-8 for the shortest tau.
        let ramp_s = 1.0e-12;
        let ramp_steps = series.branch_steps(ramp_s);
        let mut branch: Vec<f64> = ramp_steps.iter().map(|s| s.advance(0.0, strain)).collect();
        // Then held with a step that is long against one branch and short against the other.
        let hold_s = 1.0e-4;
        let hold_steps = series.branch_steps(hold_s);
        let mut worst = 0.0f64;
        for n in 1..=200 {
            for (s, step) in branch.iter_mut().zip(&hold_steps) {
                *s = step.advance(*s, 0.0);
            }
            let t = ramp_s + n as f64 * hold_s;
            let stress = series.relaxed_modulus_pa * strain + branch.iter().sum::<f64>();
            let expected = series.relaxation_modulus_pa(t) * strain;
            assert!(
                rel(stress, expected) < 1e-6,
                "t = {t}: {stress} vs {expected}"
            );
            worst = worst.max(rel(stress, expected));
        }
        eprintln!("step relaxation: largest relative error {worst:.2e}");
    }

    // ---- a standard linear solid -----------------------------------------------------

    #[test]
    fn harmonic_response_matches_the_complex_modulus() {
        let series = sls();
        let tau = series.terms[0].relaxation_time_s;
        let corner_hz = 1.0 / (2.0 * PI * tau);
        let amplitude = 1.0e-3;
        for factor in [0.3, 0.6, 1.0, 1.6, 3.0] {
            let f = factor * corner_hz;
            let omega = 2.0 * PI * f;
            let period_s = 1.0 / f;
            let steps_per_period = 200;
            let h = period_s / steps_per_period as f64;
            // 40 periods: the start-up transient decays as exp(-t / tau), at least
            // exp(-40 * 2 pi * 0.3) ~ 1e-33 of its size by the last 10.
            let periods = 40;
            let samples = drive(&series, h, periods * steps_per_period, |t| {
                amplitude * (omega * t).sin()
            });
            // Project the last 10 periods on sin and cos (trapezoid rule over whole periods,
            // which is exact for trigonometric polynomials of low order).
            let window = &samples[(periods - 10) * steps_per_period..];
            let (mut in_phase, mut quadrature) = (0.0, 0.0);
            for pair in window.windows(2) {
                let (t0, _, s0) = pair[0];
                let (t1, _, s1) = pair[1];
                in_phase += 0.5 * (s0 * (omega * t0).sin() + s1 * (omega * t1).sin()) * h;
                quadrature += 0.5 * (s0 * (omega * t0).cos() + s1 * (omega * t1).cos()) * h;
            }
            let duration = 10.0 * period_s;
            let storage = 2.0 * in_phase / duration / amplitude;
            let loss = 2.0 * quadrature / duration / amplitude;
            let expected = series.complex_modulus_pa(omega);
            let amplitude_error = rel(storage.hypot(loss), expected.norm());
            let phase_error_deg = (loss.atan2(storage) - expected.arg()).to_degrees().abs();
            eprintln!(
                "harmonic at {factor} f_c: amplitude {amplitude_error:.2e}, \
                 phase {phase_error_deg:.2e} deg"
            );
            assert!(
                amplitude_error < 5e-3,
                "f = {factor} f_c: amplitude off by {amplitude_error}"
            );
            assert!(
                phase_error_deg < 0.5,
                "f = {factor} f_c: phase off by {phase_error_deg} deg"
            );
        }
    }

    #[test]
    fn energy_dissipated_per_cycle_is_pi_loss_modulus_amplitude_squared() {
        let series = sls();
        let tau = series.terms[0].relaxation_time_s;
        let amplitude = 2.0e-3;
        for factor in [0.5, 1.0, 2.0] {
            let f = factor / (2.0 * PI * tau);
            let omega = 2.0 * PI * f;
            let steps_per_period = 400;
            let h = 1.0 / f / steps_per_period as f64;
            let periods = 30;
            let samples = drive(&series, h, periods * steps_per_period, |t| {
                amplitude * (omega * t).sin()
            });
            let last = &samples[(periods - 1) * steps_per_period..];
            // W = integral of sigma de over the cycle, trapezoidal in strain.
            let dissipated: f64 = last
                .windows(2)
                .map(|p| 0.5 * (p[0].2 + p[1].2) * (p[1].1 - p[0].1))
                .sum();
            let expected = PI * series.loss_modulus_pa(f) * amplitude * amplitude;
            eprintln!(
                "dissipation at {factor} f_c: {:.2e} relative",
                rel(dissipated, expected)
            );
            assert!(
                rel(dissipated, expected) < 1e-2,
                "f = {factor} f_c: {dissipated} J/m^3 vs {expected}"
            );
        }
    }

    // ---- NNLS ------------------------------------------------------------------------

    /// The NNLS minimiser by enumeration: the best unconstrained least-squares solution over
    /// every subset of columns whose coefficients are all non-negative (the optimum's support
    /// is one of them). Solved by SVD, independently of the QR inside `nnls`.
    fn brute_force_nnls(a: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
        let n = a.ncols();
        let mut best = DVector::<f64>::zeros(n);
        let mut best_residual = b.norm();
        for mask in 1u32..(1 << n) {
            let columns: Vec<usize> = (0..n).filter(|&j| mask & (1 << j) != 0).collect();
            let sub = a.select_columns(columns.iter());
            let z = sub
                .clone()
                .svd(true, true)
                .solve(b, 1e-14)
                .expect("SVD solve");
            if z.iter().any(|&v| v < 0.0) {
                continue;
            }
            let residual = (b - &sub * &z).norm();
            if residual < best_residual {
                best_residual = residual;
                best = DVector::<f64>::zeros(n);
                for (position, &j) in columns.iter().enumerate() {
                    best[j] = z[position];
                }
            }
        }
        best
    }

    #[test]
    fn nnls_matches_brute_force_enumeration_on_random_problems() {
        let mut random = SplitMix64(0x5eed);
        let mut constrained_cases = 0;
        for case in 0..300 {
            let n = 1 + case % 6;
            let m = n + 1 + (case / 6) % 5;
            let a = DMatrix::<f64>::from_fn(m, n, |_, _| random.symmetric());
            let b = DVector::<f64>::from_fn(m, |_, _| random.symmetric());
            let solution = nnls(&a, &b).expect("NNLS converges");
            let expected = brute_force_nnls(&a, &b);
            let error = (&solution.x - &expected).amax();
            assert!(
                error < 1e-10 * expected.amax().max(1.0),
                "case {case} ({m}x{n}): NNLS {} vs brute force {}",
                solution.x.transpose(),
                expected.transpose()
            );
            assert!(solution.iterations <= nnls_iteration_limit(n));
            assert!(solution.x.iter().all(|&v| v >= 0.0));
            if expected.iter().any(|&v| v == 0.0) {
                constrained_cases += 1;
            }
        }
        // The test exercises the constraints, not only unconstrained solutions.
        assert!(constrained_cases > 100, "{constrained_cases}");
    }

    #[test]
    fn nnls_recovers_a_known_non_negative_solution() {
        let mut random = SplitMix64(7);
        for case in 0..50 {
            let n = 2 + case % 9;
            let m = n + 3;
            let a = DMatrix::<f64>::from_fn(m, n, |_, _| random.symmetric());
            // Every third coefficient zero: the solution sits on the constraint boundary.
            let x_true = DVector::<f64>::from_fn(n, |j, _| {
                if j % 3 == 0 {
                    0.0
                } else {
                    1.0 + random.symmetric().abs()
                }
            });
            let b = &a * &x_true;
            let solution = nnls(&a, &b).expect("NNLS converges");
            assert!((&solution.x - &x_true).amax() < 1e-10, "case {case}");
            assert!(solution.residual_norm < 1e-10);
        }
        // A textbook case: min ||x - (1, -1)|| with x >= 0 is (1, 0).
        let a = DMatrix::<f64>::identity(2, 2);
        let b = DVector::from_vec(vec![1.0, -1.0]);
        let solution = nnls(&a, &b).expect("NNLS converges");
        assert_eq!(solution.x, DVector::from_vec(vec![1.0, 0.0]));
        // All-negative correlation: the answer is zero, found without a solve.
        let solution = nnls(&a, &(-b.abs())).expect("NNLS converges");
        assert_eq!(solution.x, DVector::zeros(2));
        assert_eq!(solution.iterations, 0);
    }

    #[test]
    fn nnls_reports_its_limits_and_bad_input() {
        let a = DMatrix::<f64>::identity(3, 3);
        let b = DVector::from_vec(vec![1.0, 2.0, 3.0]);
        let error = nnls_with_iteration_limit(&a, &b, 2).expect_err("limit ignored");
        match &error {
            NnlsError::IterationLimit {
                limit,
                columns,
                active,
                ..
            } => {
                assert_eq!((*limit, *columns, *active), (2, 3, 2));
            }
            other => panic!("wrong error {other:?}"),
        }
        assert!(error.to_string().contains("did not converge within 2"));
        assert!(nnls_with_iteration_limit(&a, &b, 3).is_ok());
        assert_eq!(
            nnls(&a, &DVector::zeros(2)),
            Err(NnlsError::DimensionMismatch {
                matrix_rows: 3,
                rhs_rows: 2
            })
        );
        let mut bad = a.clone();
        bad[(1, 1)] = f64::NAN;
        assert_eq!(nnls(&bad, &b), Err(NnlsError::NonFinite));
    }

    // ---- fits ------------------------------------------------------------------------

    #[test]
    fn the_grid_rules_stated_in_the_docs_hold() {
        // Ripple of equally weighted Debye bells: 2 sech(pi^2 / d), d = ln 10 / p.
        for (per_decade, expected) in [(1.0, 0.055), (2.0, 7.6e-4)] {
            let d = LN_10 / per_decade;
            let formula = 2.0 / (PI * PI / d).cosh();
            assert!(rel(formula, expected) < 0.02, "{formula}");
            // Against a direct sum far from the ends of a long grid.
            let loss_at = |y: f64| -> f64 {
                (-200..=200)
                    .map(|n| 0.5 / (y - n as f64 * d).cosh())
                    .sum::<f64>()
            };
            let samples: Vec<f64> = (0..100).map(|i| loss_at(i as f64 * d / 100.0)).collect();
            let max = samples.iter().copied().fold(f64::MIN, f64::max);
            let min = samples.iter().copied().fold(f64::MAX, f64::min);
            let ripple = (max - min) / (0.5 * (max + min));
            // Peak to peak is twice the first harmonic's amplitude.
            assert!(rel(ripple, 2.0 * formula) < 0.02, "{ripple} vs {formula}");
        }
        // Loss from beyond a one-decade margin: (pi/2 - gd(ln 10)) / pi = 6.3 %.
        let gd = (LN_10.sinh()).atan();
        assert!(rel((PI / 2.0 - gd) / PI, 0.0634) < 0.01);
        // The grid itself.
        let taus = relaxation_time_grid(10.0, 2000.0, 1.0, RelaxationTimes::PerDecade(2.0));
        assert_eq!(taus.len(), 10);
        assert!(rel(taus[0], 1.0 / (2.0 * PI * 2000.0) / 10.0) < 1e-14);
        assert!(rel(taus[9], 10.0 / (2.0 * PI * 10.0)) < 1e-14);
    }

    #[test]
    fn constant_q_model_has_constant_loss_and_the_power_law_rise() {
        let model = ConstantQModel {
            loss_factor: 0.1,
            storage_modulus_pa: 2.45e6,
            reference_frequency_hz: 100.0,
        };
        // Against the definition E_0 (i omega / omega_0)^(2 gamma).
        let e0 = 2.45e6 / (PI * model.exponent() / 2.0).cos();
        for f in [3.0, 100.0, 5000.0] {
            let direct = e0 * Complex64::new(0.0, f / 100.0).powf(model.exponent());
            let got = model.complex_modulus_pa(2.0 * PI * f);
            assert!((got - direct).norm() / direct.norm() < 1e-12);
            assert!(rel(got.im / got.re, 0.1) < 1e-12);
        }
        assert!(rel(model.storage_rise(10.0, 2000.0), 1.3996) < 1e-4);
    }

    #[test]
    fn constant_loss_factor_fit_for_rubber() {
        let (lo, hi) = (10.0_f64, 2000.0_f64);
        let at_hz = (lo * hi).sqrt();
        let fit = fit_constant_loss_factor(0.1, lo, hi, 2.45e6, at_hz, FitTolerance::uniform(0.05))
            .expect("the rubber fit meets 5 %");
        assert!(fit.series.validate().is_ok());
        // The check asked for: eta within 5 % at 200 log-spaced points over the band,
        // measured here independently of the report.
        let mut worst_eta = 0.0f64;
        for f in log_spaced(lo, hi, 200) {
            worst_eta = worst_eta.max(rel(fit.series.loss_factor(f), 0.1));
        }
        assert!(worst_eta < 0.05, "{worst_eta}");
        assert!(rel(worst_eta, fit.report.max_loss_factor_error_rel) < 1e-12);
        assert_eq!(fit.report.points, 200);
        assert!(rel(fit.series.storage_modulus_pa(at_hz), 2.45e6) < 1e-12);
        // E' rises over the band as the Kjartansson power law says, to the fit's accuracy.
        let power_law = (hi / lo).powf(2.0 / PI * 0.1f64.atan());
        assert!(rel(fit.report.target_storage_rise, power_law) < 1e-12);
        assert!(rel(fit.report.storage_rise, power_law) < 0.05);
        assert!(fit.series.relaxed_modulus_pa < fit.series.storage_modulus_pa(lo));
        assert!(fit.series.glassy_modulus_pa() > fit.series.storage_modulus_pa(hi));
        eprintln!("rubber fit at {at_hz:.1} Hz: {:#?}", fit);
        eprintln!(
            "relaxed {:.4e} Pa, glassy {:.4e} Pa, E'(lo) {:.4e}, E'(hi) {:.4e}",
            fit.series.relaxed_modulus_pa,
            fit.series.glassy_modulus_pa(),
            fit.series.storage_modulus_pa(lo),
            fit.series.storage_modulus_pa(hi)
        );
    }

    /// Guards the margin rule of the module docs: with one decade of margin the relaxed and
    /// glassy moduli (extrapolations outside the band) do not depend on how densely the grid
    /// is filled.
    #[test]
    fn relaxed_and_glassy_moduli_are_set_by_the_margin_not_the_density() {
        let target = ConstantLossFactorTarget {
            loss_factor: 0.1,
            band_lo_hz: 10.0,
            band_hi_hz: 2000.0,
            storage_modulus_pa: 2.45e6,
            at_frequency_hz: 141.42,
        };
        let fit_with = |per_decade: f64| {
            let settings = ConstantLossFactorSettings {
                relaxation_times: RelaxationTimes::PerDecade(per_decade),
                ..ConstantLossFactorSettings::default()
            };
            fit_constant_loss_factor_with(&target, &settings, FitTolerance::uniform(0.05))
        };
        let two = fit_with(2.0).expect("fit").series;
        let three = fit_with(3.0).expect("fit").series;
        assert!(rel(two.relaxed_modulus_pa, three.relaxed_modulus_pa) < 0.02);
        assert!(rel(two.glassy_modulus_pa(), three.glassy_modulus_pa()) < 0.02);
        // One term per decade still meets 5 %, with half the branches.
        let one = fit_with(1.0).expect("one per decade meets 5 %");
        assert!(one.report.terms_used <= 6);
    }

    #[test]
    fn constant_loss_factor_fit_refuses_a_tolerance_it_cannot_meet() {
        let error = fit_constant_loss_factor(0.1, 10.0, 2000.0, 2.45e6, 100.0, {
            FitTolerance::uniform(1e-6)
        })
        .expect_err("1e-6 is out of reach");
        match &error {
            FitError::ToleranceMissed {
                storage_reached_rel,
                loss_factor_reached_rel,
                loss_factor_asked_rel,
                fit,
                ..
            } => {
                assert!(*loss_factor_reached_rel > 1e-6);
                assert_eq!(*loss_factor_asked_rel, 1e-6);
                assert_eq!(*storage_reached_rel, fit.report.max_storage_error_rel);
            }
            other => panic!("wrong error {other:?}"),
        }
        let message = error.to_string();
        assert!(message.contains("against 1.000e-6"), "{message}");
    }

    #[test]
    fn constant_loss_factor_fit_refuses_bad_arguments() {
        let tol = FitTolerance::uniform(0.05);
        let cases = [
            (
                fit_constant_loss_factor(0.0, 10.0, 2000.0, 2.45e6, 100.0, tol),
                "loss_factor = 0",
            ),
            (
                fit_constant_loss_factor(0.1, 2000.0, 10.0, 2.45e6, 100.0, tol),
                "band_hi_hz = 10: must be above band_lo_hz",
            ),
            (
                fit_constant_loss_factor(0.1, 10.0, 2000.0, f64::NAN, 100.0, tol),
                "storage_modulus_pa = NaN",
            ),
            (
                fit_constant_loss_factor(0.1, 10.0, 2000.0, 2.45e6, 5000.0, tol),
                "at_frequency_hz = 5000: must lie inside the fitted band",
            ),
            (
                fit_constant_loss_factor(0.1, 10.0, 2000.0, 2.45e6, 100.0, {
                    FitTolerance::uniform(-1.0)
                }),
                "tolerance.storage_modulus_rel = -1",
            ),
        ];
        for (result, start) in cases {
            let message = result.expect_err("bad argument accepted").to_string();
            assert!(message.starts_with(start), "{message}");
        }
    }

    /// A rubber-like series: a smooth spectrum, two relaxation times per decade from 1.6 us to
    /// 50 ms, placed off the grids the fits below offer.
    fn known_rubber() -> PronySeries {
        PronySeries {
            relaxed_modulus_pa: 1.2e6,
            terms: (0..10)
                .map(|k| PronyTerm {
                    modulus_pa: 2.0e5 * (1.0 + 0.3 * (0.7 * k as f64).sin()),
                    relaxation_time_s: 10f64.powf(-5.8 + 0.5 * k as f64),
                })
                .collect(),
        }
    }

    fn table_of(series: &PronySeries, lo: f64, hi: f64, count: usize) -> Vec<DmaPoint> {
        log_spaced(lo, hi, count)
            .into_iter()
            .map(|f| {
                DmaPoint::with_loss_factor(f, series.storage_modulus_pa(f), series.loss_factor(f))
            })
            .collect()
    }

    /// The largest relative errors of `fit` against `truth` in E' and eta at the log midpoints
    /// of the table's intervals.
    fn errors_between_points(
        fit: &PronySeries,
        truth: &PronySeries,
        table: &[DmaPoint],
    ) -> (f64, f64) {
        let mut worst = (0.0f64, 0.0f64);
        for pair in table.windows(2) {
            let f = (pair[0].frequency_hz * pair[1].frequency_hz).sqrt();
            worst.0 = worst
                .0
                .max(rel(fit.storage_modulus_pa(f), truth.storage_modulus_pa(f)));
            worst.1 = worst.1.max(rel(fit.loss_factor(f), truth.loss_factor(f)));
        }
        worst
    }

    #[test]
    fn a_table_from_a_known_series_is_fitted_back_to_its_curve() {
        let truth = known_rubber();
        // 10 points per decade over 3 Hz to 3 kHz, as a DMA master curve typically gives.
        let table = table_of(&truth, 3.0, 3.0e3, 31);
        let settings = TableFitSettings {
            relaxation_times: RelaxationTimes::PerDecade(4.0),
            ..TableFitSettings::default()
        };
        let fit = fit_table(&table, &settings, FitTolerance::uniform(1e-3)).expect("fit");
        assert!(fit.series.validate().is_ok());
        let (storage, eta) = errors_between_points(&fit.series, &truth, &table);
        eprintln!("table fit: {fit:#?}\nbetween points: E' {storage:.3e}, eta {eta:.3e}");
        assert!(storage < 1e-3, "{storage}");
        assert!(eta < 1e-3, "{eta}");

        // The same table given as loss moduli fits to the same series.
        let as_loss_modulus: Vec<DmaPoint> = table
            .iter()
            .map(|p| {
                DmaPoint::with_loss_modulus(
                    p.frequency_hz,
                    p.storage_modulus_pa,
                    p.loss_modulus_pa(),
                )
            })
            .collect();
        let again =
            fit_table(&as_loss_modulus, &settings, FitTolerance::uniform(1e-3)).expect("fit");
        for f in [5.0, 50.0, 2000.0] {
            assert!(rel(again.series.loss_factor(f), fit.series.loss_factor(f)) < 1e-9);
        }
    }

    /// A regression guard on a known limitation: a spectrum of a few isolated relaxation
    /// times that fall between grid points is matched only as well as the grid is dense,
    /// since NNLS must bracket each time with non-negative neighbours.
    #[test]
    fn isolated_relaxation_times_need_a_denser_grid() {
        let truth = PronySeries {
            relaxed_modulus_pa: 1.2e6,
            terms: [
                (4.0e5, 2.7e-2),
                (3.0e5, 3.1e-3),
                (2.5e5, 4.4e-4),
                (2.2e5, 5.3e-5),
                (2.0e5, 6.1e-6),
            ]
            .iter()
            .map(|&(modulus_pa, relaxation_time_s)| PronyTerm {
                modulus_pa,
                relaxation_time_s,
            })
            .collect(),
        };
        let table = table_of(&truth, 1.0, 1.0e4, 81);
        let mut previous_eta = f64::INFINITY;
        for (per_decade, bound) in [(2.0, 0.1), (4.0, 1e-2), (8.0, 5e-3)] {
            let settings = TableFitSettings {
                relaxation_times: RelaxationTimes::PerDecade(per_decade),
                ..TableFitSettings::default()
            };
            let fit = fit_table(&table, &settings, FitTolerance::uniform(1.0)).expect("fit");
            let (storage, eta) = errors_between_points(&fit.series, &truth, &table);
            eprintln!("isolated times, {per_decade}/decade: E' {storage:.2e}, eta {eta:.2e}");
            assert!(
                eta < bound && storage < bound,
                "{per_decade}: {storage}, {eta}"
            );
            assert!(eta < previous_eta);
            previous_eta = eta;
        }
    }

    #[test]
    fn a_table_whose_times_are_on_the_grid_is_recovered_exactly() {
        // Terms placed on the grid the fit will offer: NNLS must find them.
        let taus = relaxation_time_grid(1.0, 1.0e3, 1.0, RelaxationTimes::PerDecade(2.0));
        let truth = PronySeries {
            relaxed_modulus_pa: 1.0e6,
            terms: vec![
                PronyTerm {
                    modulus_pa: 5.0e5,
                    relaxation_time_s: taus[2],
                },
                PronyTerm {
                    modulus_pa: 3.0e5,
                    relaxation_time_s: taus[5],
                },
            ],
        };
        let table = table_of(&truth, 1.0, 1.0e3, 31);
        let fit = fit_table(
            &table,
            &TableFitSettings::default(),
            FitTolerance::uniform(1e-9),
        )
        .expect("fit");
        assert_eq!(fit.series.terms.len(), 2);
        assert!(rel(fit.series.relaxed_modulus_pa, 1.0e6) < 1e-9);
        for (got, want) in fit.series.terms.iter().zip(&truth.terms) {
            assert!(rel(got.modulus_pa, want.modulus_pa) < 1e-9);
            assert_eq!(got.relaxation_time_s, want.relaxation_time_s);
        }
    }

    #[test]
    fn a_bad_table_is_refused_with_the_row_and_the_reason() {
        let good = table_of(&known_rubber(), 1.0, 1.0e4, 41);
        let settings = TableFitSettings::default();
        let tol = FitTolerance::uniform(2e-2);
        let message = |table: &[DmaPoint], settings: &TableFitSettings| -> String {
            fit_table(table, settings, tol)
                .expect_err("bad table accepted")
                .to_string()
        };

        let mut unsorted = good.clone();
        unsorted.swap(4, 5);
        assert!(message(&unsorted, &settings).starts_with("points[5].frequency_hz"));
        assert!(matches!(
            fit_table(&unsorted, &settings, tol),
            Err(FitError::UnsortedTable { index: 5, .. })
        ));

        let mut duplicate = good.clone();
        duplicate[7].frequency_hz = duplicate[6].frequency_hz;
        assert!(matches!(
            fit_table(&duplicate, &settings, tol),
            Err(FitError::DuplicateFrequency { index: 7, .. })
        ));

        let mut negative = good.clone();
        negative[3].storage_modulus_pa = -1.0;
        assert_eq!(
            message(&negative, &settings),
            "points[3].storage_modulus_pa = -1: must be finite and greater than zero"
        );

        let mut infinite = good.clone();
        infinite[9].loss = DmaLoss::LossModulusPa(f64::INFINITY);
        assert_eq!(
            message(&infinite, &settings),
            "points[9].loss_modulus_pa = inf: must be finite and greater than zero"
        );

        let mut zero_loss = good.clone();
        zero_loss[0].loss = DmaLoss::LossFactor(0.0);
        assert!(message(&zero_loss, &settings).starts_with("points[0].loss_factor = 0"));

        // 1 Hz to 10 kHz with a 1-decade margin at 2 per decade is 13 relaxation times.
        let sparse = table_of(&known_rubber(), 1.0, 1.0e4, 12);
        assert!(matches!(
            fit_table(&sparse, &settings, tol),
            Err(FitError::TooFewPoints {
                points: 12,
                terms: 13
            })
        ));

        let outside = TableFitSettings {
            band_hz: Some([0.5, 100.0]),
            ..settings
        };
        assert_eq!(
            message(&good, &outside),
            "the fit band 0.5 Hz to 100 Hz is outside the table, which covers 1 Hz to 10000 Hz"
        );

        assert!(matches!(
            fit_table(&[], &settings, tol),
            Err(FitError::TooFewPoints { points: 0, .. })
        ));

        // A band inside the table fits only the points in it (the band edges are set just
        // outside table rows 10 and 30, which log spacing puts within rounding of 10 Hz and
        // 1 kHz).
        let inside = TableFitSettings {
            band_hz: Some([9.999, 1000.001]),
            ..settings
        };
        let fit = fit_table(&good, &inside, tol).expect("fit in band");
        assert_eq!(fit.report.points, 21);
        assert_eq!(fit.report.band_lo_hz, 9.999);
    }
}
