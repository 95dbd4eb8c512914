//! The localisation factor: the growth rate of a state carried through a long chain of
//! random cells, its batch-means standard error, and the weak-disorder formula it is
//! checked against.

use super::sampling::{CellDraws, Disorder, DisorderError, RelativeDeviation};
use crate::tmm::{Damping, Segment, TransferMatrix, C64};

/// The number of batches of the batch-means standard error of [`localisation_factor`].
pub const LOCALISATION_BATCHES: usize = 20;

/// A localisation factor estimated from one chain of random cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Localisation {
    /// `gamma`: the mean growth of `ln |v|` per cell, nepers per cell.
    pub factor_np: f64,
    /// The standard error of `factor_np` from batch means (consecutive batches of cells,
    /// each batch's growth rate taken as one observation), nepers per cell; NaN when the
    /// chain has fewer than 2 cells.
    pub standard_error_np: f64,
    /// Cells in the chain.
    pub cells: u64,
    /// Batches of the standard error.
    pub batches: usize,
}

/// How the cells of a chain are split into batches: batch `b` holds the cells from
/// `ceil(b M / B)` up to `ceil((b + 1) M / B)`, so batch sizes differ by at most one.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BatchPlan {
    cells: u64,
    batches: usize,
}

impl BatchPlan {
    /// `batches` batches over `cells` cells (fewer batches if there are fewer cells).
    pub(crate) fn new(cells: u64, batches: usize) -> Self {
        BatchPlan {
            cells,
            batches: (batches as u64).min(cells).max(1) as usize,
        }
    }

    pub(crate) fn cells(&self) -> u64 {
        self.cells
    }

    pub(crate) fn batches(&self) -> usize {
        self.batches
    }

    /// The first cell of batch `b` (`b = batches` gives the chain's length).
    pub(crate) fn start(&self, b: usize) -> u64 {
        let b = b as u128;
        ((b * self.cells as u128).div_ceil(self.batches as u128)) as u64
    }

    /// The estimate and its standard error from each batch's summed `ln` growth.
    pub(crate) fn finish(&self, batch_logs: impl Iterator<Item = f64> + Clone) -> Localisation {
        let total: f64 = batch_logs.clone().sum();
        let means: Vec<f64> = batch_logs
            .enumerate()
            .map(|(b, log)| log / (self.start(b + 1) - self.start(b)) as f64)
            .collect();
        let n = means.len() as f64;
        let standard_error_np = if means.len() < 2 {
            f64::NAN
        } else {
            let mean = means.iter().sum::<f64>() / n;
            let ss: f64 = means.iter().map(|g| (g - mean) * (g - mean)).sum();
            (ss / (n * (n - 1.0))).sqrt()
        };
        Localisation {
            factor_np: total / self.cells as f64,
            standard_error_np,
            cells: self.cells,
            batches: self.batches,
        }
    }
}

/// Scales the state `(re u, im u, re F, im F)` by the power of two that brings `|v|` into
/// `[1, 2)`, and returns that power's exponent `h` (`v` was divided by `2^h`). A power of two
/// scales exactly, so the chain's `ln |v|` is the sum of `h ln 2` plus the final `ln |v|`
/// with no rounding added by the renormalisation.
#[inline(always)]
pub(crate) fn rescale_by_power_of_two(v: &mut [f64; 4]) -> i64 {
    let n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3];
    // floor(log2 |v|^2) from the biased exponent e: h = floor((e - 1023) / 2) =
    // floor((e + 1) / 2) - 512, then 2^-h has the biased exponent 1023 - h.
    let biased = (n2.to_bits() >> 52) & 0x7ff;
    let half = (biased + 1) >> 1;
    let scale = f64::from_bits((1535 - half) << 52);
    for x in v.iter_mut() {
        *x *= scale;
    }
    half as i64 - 512
}

/// `ln |v|` of a state as `(re u, im u, re F, im F)`.
#[inline]
pub(crate) fn ln_norm(v: &[f64; 4]) -> f64 {
    0.5 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).ln()
}

/// A cell matrix in the scaled variables `(u, G)`, `G = F / omega`, in which the chains are
/// carried: `S T S^-1` with `S = diag(1, 1 / omega)` (the identity at `omega = 0`). A fixed
/// change of variables changes no growth rate; it spares the ensemble a factor `omega` per
/// segment (see the ensemble's `States`).
pub(crate) fn scaled(t: &TransferMatrix, omega_rad_s: f64) -> TransferMatrix {
    if omega_rad_s == 0.0 {
        return *t;
    }
    TransferMatrix::new(
        t[(0, 0)],
        t[(0, 1)] * omega_rad_s,
        t[(1, 0)] / omega_rad_s,
        t[(1, 1)],
    )
}

/// How a chain of cells starts and how its growth is measured, from its first cell's matrix
/// (scaled variables).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ChainStart {
    /// The unit eigenvector of the first cell for its eigenvalue of larger modulus, as
    /// `(re u, im u, re G, im G)`.
    pub(crate) state: [f64; 4],
    /// `W = Q^-1`, `Q` the first cell's unit eigenvectors as columns: the growth between
    /// batch boundaries is measured as `ln |W v|`, the norm in the eigenbasis, in which the
    /// state's norm does not oscillate with its phase as the Euclidean norm of `(u, G)`
    /// does (that oscillation, up to `ln cond Q`, would only add noise to the batch means).
    /// The identity when the eigenvectors are nearly parallel (near a band edge).
    pub(crate) measure: TransferMatrix,
}

impl ChainStart {
    /// The start of a chain whose first cell has the (scaled) matrix `t`.
    pub(crate) fn new(t: &TransferMatrix) -> Self {
        let half_trace = (t[(0, 0)] + t[(1, 1)]) * 0.5;
        let det = t[(0, 0)] * t[(1, 1)] - t[(0, 1)] * t[(1, 0)];
        let root = (half_trace * half_trace - det).sqrt();
        let (l1, l2) = (half_trace + root, half_trace - root);
        let (dominant, other) = if l1.norm() >= l2.norm() {
            (l1, l2)
        } else {
            (l2, l1)
        };
        let state = eigenvector(t, dominant);
        let second = eigenvector(t, other);
        let q = TransferMatrix::new(
            C64::new(state[0], state[1]),
            C64::new(second[0], second[1]),
            C64::new(state[2], state[3]),
            C64::new(second[2], second[3]),
        );
        // Unit columns: |det Q| is the sine of the angle between them, cond Q ~ 2 / |det Q|.
        let det_q = (q[(0, 0)] * q[(1, 1)] - q[(0, 1)] * q[(1, 0)]).norm();
        let measure = if det_q > 1e-6 {
            q.try_inverse().unwrap_or_else(TransferMatrix::identity)
        } else {
            TransferMatrix::identity()
        };
        ChainStart { state, measure }
    }

    /// `ln |W v|` of a state `(re u, im u, re G, im G)`.
    #[inline]
    pub(crate) fn ln_measure(&self, v: &[f64; 4]) -> f64 {
        let mut w = *v;
        apply(&self.measure, &mut w);
        ln_norm(&w)
    }
}

/// The unit eigenvector of `t` for its eigenvalue `lambda`, as `(re u, im u, re F, im F)`.
/// Of the two forms `(T12, lambda - T11)` and `(lambda - T22, T21)` the larger is taken;
/// `(1, 0)` if both vanish (`t` a multiple of the identity, where every vector is an
/// eigenvector).
fn eigenvector(t: &TransferMatrix, lambda: C64) -> [f64; 4] {
    let a = (t[(0, 1)], lambda - t[(0, 0)]);
    let b = (lambda - t[(1, 1)], t[(1, 0)]);
    let size = |v: &(C64, C64)| v.0.norm_sqr() + v.1.norm_sqr();
    let v = if size(&a) >= size(&b) { a } else { b };
    let n = size(&v).sqrt();
    if n == 0.0 || !n.is_finite() {
        return [1.0, 0.0, 0.0, 0.0];
    }
    [v.0.re / n, v.0.im / n, v.1.re / n, v.1.im / n]
}

/// `v <- t v` for a state `(re u, im u, re F, im F)`.
#[inline]
pub(crate) fn apply(t: &TransferMatrix, v: &mut [f64; 4]) {
    let u = C64::new(v[0], v[1]);
    let f = C64::new(v[2], v[3]);
    let u2 = t[(0, 0)] * u + t[(0, 1)] * f;
    let f2 = t[(1, 0)] * u + t[(1, 1)] * f;
    *v = [u2.re, u2.im, f2.re, f2.im];
}

/// The localisation factor of a chain of `cells` random cells at `omega_rad_s`: the cells of
/// sample 0 of `disorder` (the chain's cell `k` is the same whatever `cells` is), each the
/// product of `cell`'s segments perturbed as [`Disorder`] says, under `damping`.
///
/// The state starts at the dominant eigenvector of the first cell's matrix, is multiplied by
/// each cell's matrix in turn and renormalised after every cell; the factor is the summed
/// `ln` of the renormalisations divided by `cells` (see the module documentation). Its
/// standard error comes from [`LOCALISATION_BATCHES`] batch means. Every cell matrix is
/// evaluated directly ([`Segment::transfer_matrix`]); the chain is carried and measured
/// exactly as in [`crate::disorder::ensemble`] (scaled variables `(u, F / omega)`, growth
/// in the first cell's eigenbasis), so that one sample's chain there is this chain.
pub fn localisation_factor(
    cell: &[Segment],
    disorder: &Disorder,
    omega_rad_s: f64,
    cells: usize,
    damping: Damping,
) -> Result<Localisation, DisorderError> {
    if cell.is_empty() {
        return Err(DisorderError::new(
            "cell",
            "a cell needs at least one segment",
        ));
    }
    if cells == 0 {
        return Err(DisorderError::new(
            "cells",
            "the chain needs at least one cell (got 0)",
        ));
    }
    if !(omega_rad_s.is_finite() && omega_rad_s >= 0.0) {
        return Err(DisorderError::new(
            "omega_rad_s",
            format!("must be finite and not negative (got {omega_rad_s})"),
        ));
    }
    let plan = BatchPlan::new(cells as u64, LOCALISATION_BATCHES);
    let mut draws = CellDraws::new(cell, disorder, 0);
    let mut segments = cell.to_vec();
    let mut batch_logs = vec![0.0; plan.batches()];
    let mut v = [0.0; 4];
    let mut start: Option<ChainStart> = None;
    let mut exponent: i64 = 0;
    let mut log_at_batch_start = 0.0;
    let mut batch = 0;
    let mut next_boundary = plan.start(1);
    for g in 0..cells as u64 {
        draws.next_into(&mut segments);
        let t = scaled(
            &segments.iter().fold(TransferMatrix::identity(), |t, s| {
                s.transfer_matrix(omega_rad_s, damping) * t
            }),
            omega_rad_s,
        );
        let chain = *start.get_or_insert_with(|| {
            let chain = ChainStart::new(&t);
            v = chain.state;
            log_at_batch_start = chain.ln_measure(&v);
            chain
        });
        apply(&t, &mut v);
        exponent += rescale_by_power_of_two(&mut v);
        if g + 1 == next_boundary {
            let log = exponent as f64 * std::f64::consts::LN_2 + chain.ln_measure(&v);
            batch_logs[batch] = log - log_at_batch_start;
            log_at_batch_start = log;
            batch += 1;
            next_boundary = plan.start(batch + 1);
        }
    }
    Ok(plan.finish(batch_logs.into_iter()))
}

/// The weak-disorder (second-order) localisation factor of a real cell matrix `t0` in a
/// pass band, for independent first-order perturbations `t0 + sum_j d_j dT_j` with
/// `<d_j> = 0` and `<d_j d_k> = variance delta_jk`, nepers per cell:
///
/// `gamma = (variance / 2) sum_j |(P_j)_12|^2`, `P_j = D^-1 Q^-1 dT_j Q`,
///
/// with `Q = [v, conj v]` (the eigenvector `v` of `e^{i beta}` and its conjugate) and
/// `D = diag(e^{i beta}, e^{-i beta})`. See the module documentation for the derivation and
/// where it fails. `None` outside a pass band (`|tr t0 / 2| >= 1`).
pub fn weak_disorder_factor(
    t0: &TransferMatrix,
    derivatives: &[TransferMatrix],
    variance: f64,
) -> Option<f64> {
    let half_trace = ((t0[(0, 0)] + t0[(1, 1)]) * 0.5).re;
    if half_trace.is_nan() || half_trace.abs() >= 1.0 {
        return None;
    }
    let beta = half_trace.acos();
    let lambda = C64::from_polar(1.0, beta);
    let e = eigenvector(t0, lambda);
    let v = (C64::new(e[0], e[1]), C64::new(e[2], e[3]));
    let q = TransferMatrix::new(v.0, v.0.conj(), v.1, v.1.conj());
    let q_inv = q.try_inverse()?;
    let sum: f64 = derivatives
        .iter()
        .map(|dt| {
            let m = q_inv * dt * q;
            (m[(0, 1)] / lambda).norm_sqr()
        })
        .sum();
    Some(0.5 * variance * sum)
}

/// The weak-disorder localisation factor of `cell` (undamped) at `omega_rad_s` under a
/// disorder of standard deviation `sigma` ([`weak_disorder_factor`] with `variance =
/// sigma^2`), nepers per cell. The derivatives `dT/d(ln p)` for the length, diameter and
/// modulus of every segment are central differences of the cell matrix in `d`, with the
/// relative step `1e-5` (truncation error about 1e-10, rounding about 1e-11, relative).
/// `None` outside a pass band of the undamped cell.
pub fn weak_disorder_localisation(cell: &[Segment], sigma: f64, omega_rad_s: f64) -> Option<f64> {
    const STEP: f64 = 1e-5;
    let matrix = |segments: &[Segment]| {
        segments.iter().fold(TransferMatrix::identity(), |t, s| {
            s.transfer_matrix(omega_rad_s, Damping::None) * t
        })
    };
    let t0 = matrix(cell);
    let mut derivatives = Vec::with_capacity(3 * cell.len());
    for j in 0..cell.len() {
        for parameter in 0..3 {
            let perturbed = |d: f64| {
                let mut deviation = RelativeDeviation::default();
                match parameter {
                    0 => deviation.length = d,
                    1 => deviation.diameter = d,
                    _ => deviation.modulus = d,
                }
                let mut segments = cell.to_vec();
                segments[j] = deviation.apply(&cell[j]);
                matrix(&segments)
            };
            derivatives.push((perturbed(STEP) - perturbed(-STEP)) / C64::new(2.0 * STEP, 0.0));
        }
    }
    weak_disorder_factor(&t0, &derivatives, sigma * sigma)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Anderson tight-binding model `psi_{n+1} = (E - eps_n) psi_n - psi_{n-1}`, state
    /// `(psi_n, psi_{n-1})`: `T = [[E - eps, -1], [1, 0]]`, `dT/d eps = [[-1, 0], [0, 0]]`.
    /// Thouless (J. Phys. C 5, 77 (1972)): `gamma = <eps^2> / (8 sin^2 beta)` with
    /// `E = 2 cos beta`. The formula must give it to rounding.
    #[test]
    fn weak_disorder_formula_is_thouless_on_the_anderson_model() {
        let one = C64::new(1.0, 0.0);
        let zero = C64::new(0.0, 0.0);
        for &beta in &[0.2, 0.7, 1.2, 1.5, 2.0, 2.9] {
            let energy = 2.0 * f64::cos(beta);
            let t0 = TransferMatrix::new(C64::new(energy, 0.0), -one, one, zero);
            let dt = TransferMatrix::new(-one, zero, zero, zero);
            let variance = 0.01;
            let gamma = weak_disorder_factor(&t0, &[dt], variance).expect("pass band");
            let thouless = variance / (8.0 * beta.sin().powi(2));
            assert!(
                (gamma - thouless).abs() <= 1e-13 * thouless,
                "beta {beta}: {gamma} against {thouless}"
            );
        }
        let stop = TransferMatrix::new(C64::new(2.5, 0.0), -one, one, zero);
        assert_eq!(weak_disorder_factor(&stop, &[], 1.0), None);
    }

    #[test]
    fn rescaling_brings_the_norm_into_one_to_two_exactly() {
        for &x in &[3.0e-40, 1.0, 1.9e150, 0.7] {
            let mut v = [x, -0.3 * x, 0.2 * x, x];
            let before = ln_norm(&v);
            let h = rescale_by_power_of_two(&mut v);
            let after = ln_norm(&v);
            assert!(
                (0.0..std::f64::consts::LN_2).contains(&after),
                "{x}: {after}"
            );
            assert!((after + h as f64 * std::f64::consts::LN_2 - before).abs() < 1e-12);
        }
    }

    #[test]
    fn batches_cover_the_chain() {
        for &(cells, batches) in &[(100_000u64, 20usize), (7, 20), (1, 20), (41, 20)] {
            let plan = BatchPlan::new(cells, batches);
            assert_eq!(plan.start(0), 0);
            assert_eq!(plan.start(plan.batches()), cells);
            for b in 0..plan.batches() {
                let size = plan.start(b + 1) - plan.start(b);
                assert!(size >= cells / plan.batches() as u64 && size >= 1);
            }
        }
    }
}
