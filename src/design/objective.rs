//! The objectives: the transmitted RMS over an rpm range from the steady solve, on a grid
//! that resolves every resonance crossing of the candidate, and the stop-band coverage of
//! a frequency band from the cell's transfer matrix.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::spec::Objective;
use crate::linear::LinearModel;
use crate::linear::{MODE_MAX_ITERATIONS, MODE_TOLERANCE};
use crate::material::PronySeries;
use crate::model::Model;
use crate::mount::Mount;
use crate::tmm::{stop_bands, Damping};

/// The resonances the rpm grid must resolve: `(frequency_hz, damping_ratio)` of each mode
/// of the linear model.
///
/// Without viscoelastic springs these are every mode of [`LinearModel::modes`]. With them,
/// the relaxed model's modes lie below the response's peaks (the storage stiffness rises
/// with frequency: the fig10 mount's first surge mode is at about 116 Hz relaxed, 133 Hz at
/// its own frequency), so each mode up to `f_max_hz` is taken at its own frequency, the
/// fixed point `f = f_i(K(f))` that `modes` iterates ([`LinearModel::modes_below`]), with
/// its damping ratio from the loss there.
///
/// Iterating every mode with an eigen solve per step costs a minute for a design candidate
/// (48 modes below 3 kHz, some 270 coordinates), so when every viscoelastic spring follows
/// one law up to a scale (one material, [`single_law`]) the stiffness is a straight line in
/// one number: `K(f) = K0 + sigma(f) D`, `D = K(f_max) - K0`, `sigma = s(f) / s(f_max)`,
/// `s = E'(f) / E_inf - 1`, which rises from 0 to 1 up to `f_max`; and the damping is
/// `C(f) = C0 + l(f) / (omega s(f_max)) D` with `l = E''(f) / E_inf`. Each mode's `omega^2`
/// and its quadratic forms `phi^T C0 phi` and `phi^T D phi` (mass-normalised) are smooth in
/// `sigma`: they are evaluated at [`RESONANCE_NODES`] Chebyshev-Lobatto nodes on `[0, 1]`
/// and interpolated (barycentric Lagrange), and the fixed point is solved on the
/// interpolant. Against the per-mode iteration on the viscoelastic standard scene see
/// `tests/design.rs`. Otherwise (several laws) each mode is iterated.
pub fn resonances(linear: &LinearModel, f_max_hz: f64) -> Vec<(f64, f64)> {
    if linear.viscoelastic.is_empty() {
        return linear
            .modes_structured(&linear.stiffness, &linear.damping)
            .into_iter()
            .filter(|(f, _, _)| *f > 0.0)
            .map(|(f, z, _)| (f, z))
            .collect();
    }
    let Some(shape) = single_law(linear) else {
        return linear
            .modes_below(f_max_hz)
            .into_iter()
            .filter(|(f, _, _, _)| *f > 0.0)
            .map(|(f, z, _, _)| (f, z))
            .collect();
    };
    let tau = std::f64::consts::TAU;
    let storage_excess = |f: f64| shape.complex_modulus_pa(tau * f).re - 1.0;
    let s_max = storage_excess(f_max_hz);
    if s_max <= 0.0 {
        return Vec::new();
    }
    let k0 = &linear.stiffness;
    let c0 = &linear.damping;
    let d = linear.matrices_at(tau * f_max_hz).0 - k0;
    let n = RESONANCE_NODES;
    let nodes: Vec<f64> = (0..n)
        .map(|k| 0.5 * (1.0 - (std::f64::consts::PI * k as f64 / (n - 1) as f64).cos()))
        .collect();
    // Per node, per mode: (omega^2, phi^T C0 phi, phi^T D phi), phi mass-normalised. The
    // matrices are sparse (chains are tridiagonal), so the quadratic forms run over their
    // nonzeros.
    let (mass, damping, change) = (nonzeros(&linear.mass), nonzeros(c0), nonzeros(&d));
    let at_nodes: Vec<Vec<[f64; 3]>> = nodes
        .iter()
        .map(|&sigma| {
            let k = k0 + &d * sigma;
            linear
                .modes_structured(&k, c0)
                .into_iter()
                .map(|(f, _, phi)| {
                    let m = quadratic_form(&mass, &phi);
                    let w = tau * f;
                    [
                        w * w,
                        quadratic_form(&damping, &phi) / m,
                        quadratic_form(&change, &phi) / m,
                    ]
                })
                .collect()
        })
        .collect();
    let modes = at_nodes.iter().map(Vec::len).min().unwrap_or(0);
    let mut out = Vec::new();
    for (i, at_zero) in at_nodes[0].iter().enumerate().take(modes) {
        let relaxed = at_zero[0].max(0.0).sqrt() / tau;
        if !(relaxed > 0.0 && relaxed <= f_max_hz) {
            continue;
        }
        let value = |sigma: f64, q: usize| barycentric(&nodes, |k| at_nodes[k][i][q], sigma);
        let mut f = relaxed;
        for _ in 0..MODE_MAX_ITERATIONS {
            let sigma = (storage_excess(f) / s_max).clamp(0.0, 1.0);
            let next = value(sigma, 0).max(0.0).sqrt() / tau;
            let change = (next - f).abs() / f.max(f64::MIN_POSITIVE);
            f = next;
            if change < MODE_TOLERANCE {
                break;
            }
        }
        if !(f > 0.0 && f <= f_max_hz) {
            continue;
        }
        let w = tau * f;
        let sigma = (storage_excess(f) / s_max).clamp(0.0, 1.0);
        let loss = shape.complex_modulus_pa(w).im;
        let zeta = (value(sigma, 1) + loss / (w * s_max) * value(sigma, 2)) / (2.0 * w);
        out.push((f, zeta));
    }
    out
}

/// The nonzero entries `(row, column, value)` of `a`.
fn nonzeros(a: &DMatrix<f64>) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if a[(i, j)] != 0.0 {
                out.push((i, j, a[(i, j)]));
            }
        }
    }
    out
}

/// `x^T A x` over the nonzeros of `A`.
fn quadratic_form(a: &[(usize, usize, f64)], x: &DVector<f64>) -> f64 {
    a.iter().map(|&(i, j, v)| x[i] * v * x[j]).sum()
}

/// The Chebyshev-Lobatto nodes of [`resonances`]' interpolation in the stiffness parameter:
/// six eigen solves in all (the first is the relaxed model's).
pub const RESONANCE_NODES: usize = 6;

/// The law every viscoelastic spring of the model follows up to a scale, normalised to a
/// relaxed modulus of 1, or `None` if they follow different laws (moduli relative to the
/// relaxed one and relaxation times equal to 1e-12 relative).
pub fn single_law(linear: &LinearModel) -> Option<PronySeries> {
    let first = linear.viscoelastic.first()?;
    let shape = first.law.scaled(1.0 / first.law.relaxed_modulus_pa);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
    linear
        .viscoelastic
        .iter()
        .all(|v| {
            v.law.terms.len() == shape.terms.len()
                && v.law.terms.iter().zip(&shape.terms).all(|(t, u)| {
                    close(t.modulus_pa / v.law.relaxed_modulus_pa, u.modulus_pa)
                        && close(t.relaxation_time_s, u.relaxation_time_s)
                })
        })
        .then_some(shape)
}

/// The barycentric Lagrange interpolant through `values(k)` at the Chebyshev-Lobatto
/// `nodes`, at `x` (weights `(-1)^k`, halved at the ends; Berrut and Trefethen, SIAM Review
/// 46, 2004).
fn barycentric(nodes: &[f64], values: impl Fn(usize) -> f64, x: f64) -> f64 {
    let last = nodes.len() - 1;
    let (mut numerator, mut denominator) = (0.0, 0.0);
    for (k, &node) in nodes.iter().enumerate() {
        if x == node {
            return values(k);
        }
        let mut weight = if k % 2 == 0 { 1.0 } else { -1.0 };
        if k == 0 || k == last {
            weight *= 0.5;
        }
        let term = weight / (x - node);
        numerator += term * values(k);
        denominator += term;
    }
    numerator / denominator
}

/// The highest mode frequency that can add points to [`adaptive_rpm_grid`] over speeds up to
/// `rpm_max` and the given orders, for damping ratios below 0.2 (a crossing adds points
/// when `rpm_r (1 - 4 zeta) <= rpm_max`): five times the highest excited frequency, Hz.
pub fn grid_reach_hz(rpm_max: f64, orders: &[f64]) -> f64 {
    let highest_order = orders.iter().copied().fold(0.0, f64::max);
    5.0 * highest_order * rpm_max / 60.0
}

/// The rpm grid of the objective: uniform at `base_step_rpm`, plus, around every speed at
/// which an order `n` meets a mode `(f, zeta)` (`rpm_r = 60 f / n`), points at a spacing of
/// `w / points_per_half_width` over `rpm_r +- 4 w`, where `w = zeta rpm_r` is the
/// half-power half-width of the crossing in rpm. A lightly damped resonance between two
/// uniform samples is then never missed: the response is resolved to a few percent at its
/// peak and the trapezoid integral of its square far better.
pub fn adaptive_rpm_grid(
    rpm_min: f64,
    rpm_max: f64,
    orders: &[f64],
    resonances: &[(f64, f64)],
    base_step_rpm: f64,
    points_per_half_width: usize,
) -> Vec<f64> {
    let mut grid = uniform_rpm_grid(rpm_min, rpm_max, base_step_rpm);
    let k = points_per_half_width as i64;
    for &(f, zeta) in resonances {
        for &n in orders {
            let rpm_r = 60.0 * f / n;
            let w = (zeta.abs().max(1e-5)) * rpm_r;
            if rpm_r + 4.0 * w < rpm_min || rpm_r - 4.0 * w > rpm_max {
                continue;
            }
            for j in -4 * k..=4 * k {
                let r = rpm_r + w * j as f64 / k as f64;
                if r > rpm_min && r < rpm_max {
                    grid.push(r);
                }
            }
        }
    }
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
    grid
}

/// A uniform grid from `rpm_min` to `rpm_max` (both included) of at most `step_rpm`.
pub fn uniform_rpm_grid(rpm_min: f64, rpm_max: f64, step_rpm: f64) -> Vec<f64> {
    let n = ((rpm_max - rpm_min) / step_rpm).ceil().max(1.0) as usize;
    (0..=n)
        .map(|i| rpm_min + (rpm_max - rpm_min) * i as f64 / n as f64)
        .collect()
}

/// The transmitted RMS at one speed over the given orders: `sqrt(mean over mounts of
/// sum over orders |a|^2 / 2)`, m/s^2, from the steady solve.
pub fn transmitted_rms_at(linear: &LinearModel, model: &Model, rpm: f64, orders: &[f64]) -> f64 {
    let point = linear.steady(model, rpm);
    let counted = || point.orders.iter().filter(|o| orders.contains(&o.order));
    crate::metrics::rms_over_mounts((0..model.mounts.len()).map(|i| {
        counted()
            .map(|o| 0.5 * o.transmitted_m_s2[i].norm_sqr())
            .sum::<f64>()
    }))
}

/// The transmitted RMS of a model against rpm, and its RMS over the range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RpmCurve {
    /// The speeds, rpm, ascending.
    pub rpm: Vec<f64>,
    /// The transmitted RMS at each, m/s^2.
    pub rms_m_s2: Vec<f64>,
}

impl RpmCurve {
    /// Evaluates the curve on `grid`.
    pub fn new(linear: &LinearModel, model: &Model, grid: Vec<f64>, orders: &[f64]) -> RpmCurve {
        let rms_m_s2 = grid
            .iter()
            .map(|&r| transmitted_rms_at(linear, model, r, orders))
            .collect();
        RpmCurve {
            rpm: grid,
            rms_m_s2,
        }
    }

    /// `sqrt(integral of rms^2 d rpm / range)` by the trapezoid rule: the RMS a linear
    /// run-up over the range would show (each speed weighted by the time spent at it).
    pub fn overall_rms_m_s2(&self) -> f64 {
        let range =
            self.rpm.last().copied().unwrap_or(0.0) - self.rpm.first().copied().unwrap_or(0.0);
        if range <= 0.0 {
            return self.rms_m_s2.first().copied().unwrap_or(0.0);
        }
        let mut integral = 0.0;
        for i in 1..self.rpm.len() {
            let h = self.rpm[i] - self.rpm[i - 1];
            integral += 0.5 * h * (self.rms_m_s2[i].powi(2) + self.rms_m_s2[i - 1].powi(2));
        }
        (integral / range).sqrt()
    }

    /// The speed of the largest RMS, rpm, and that RMS, m/s^2.
    pub fn peak(&self) -> (f64, f64) {
        self.rpm.iter().zip(&self.rms_m_s2).fold(
            (0.0, 0.0),
            |acc, (&r, &v)| if v > acc.1 { (r, v) } else { acc },
        )
    }
}

/// The fraction of `[f_min_hz, f_max_hz]` covered by the undamped cell's stop bands.
/// A single cell is no lattice and covers nothing.
pub fn stop_band_coverage(mount: &Mount, f_min_hz: f64, f_max_hz: f64) -> f64 {
    if mount.cells() < 2 {
        return 0.0;
    }
    let cell = mount.continuum_cell(Damping::None);
    let covered: f64 = stop_bands(&cell, f_min_hz, f_max_hz)
        .iter()
        .map(|b| (b.upper_hz.min(f_max_hz) - b.lower_hz.max(f_min_hz)).max(0.0))
        .sum();
    covered / (f_max_hz - f_min_hz)
}

/// The value to minimise: the transmitted RMS (m/s^2) on the adaptive grid, or one minus
/// the stop-band coverage.
pub fn objective_value(
    objective: &Objective,
    mount: &Mount,
    model: &Model,
    linear: &LinearModel,
    base_step_rpm: f64,
    points_per_half_width: usize,
) -> f64 {
    match objective {
        Objective::TransmittedRms {
            rpm_min,
            rpm_max,
            orders,
        } => adaptive_rms_m_s2(
            (*rpm_min, *rpm_max),
            orders,
            orders,
            model,
            linear,
            base_step_rpm,
            points_per_half_width,
        ),
        Objective::StopBandCoverage { f_min_hz, f_max_hz } => {
            1.0 - stop_band_coverage(mount, *f_min_hz, *f_max_hz)
        }
    }
}

/// The transmitted RMS over `rpm_range` of `counted` orders, on the adaptive grid of
/// `grid_orders` (every excited order, so that the grid is the same whatever is counted).
pub fn adaptive_rms_m_s2(
    (rpm_min, rpm_max): (f64, f64),
    grid_orders: &[f64],
    counted: &[f64],
    model: &Model,
    linear: &LinearModel,
    base_step_rpm: f64,
    points_per_half_width: usize,
) -> f64 {
    let grid = adaptive_rpm_grid(
        rpm_min,
        rpm_max,
        grid_orders,
        &resonances(linear, grid_reach_hz(rpm_max, grid_orders)),
        base_step_rpm,
        points_per_half_width,
    );
    RpmCurve::new(linear, model, grid, counted).overall_rms_m_s2()
}
