//! The objectives: the transmitted RMS over an rpm range from the steady solve, on a grid
//! that resolves every resonance crossing of the candidate, and the stop-band coverage of
//! a frequency band from the cell's transfer matrix.

use serde::{Deserialize, Serialize};

use super::spec::Objective;
use crate::linear::LinearModel;
use crate::model::Model;
use crate::mount::Mount;
use crate::tmm::{stop_bands, Damping};

/// The resonances the rpm grid must resolve: `(frequency_hz, damping_ratio)` of each mode
/// of the linear model.
pub fn resonances(linear: &LinearModel) -> Vec<(f64, f64)> {
    linear
        .modes()
        .into_iter()
        .filter(|(f, _, _)| *f > 0.0)
        .map(|(f, z, _)| (f, z))
        .collect()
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
        &resonances(linear),
        base_step_rpm,
        points_per_half_width,
    );
    RpmCurve::new(linear, model, grid, counted).overall_rms_m_s2()
}
