//! How a design wins: its surge modes and stop bands against the frequency ranges of the
//! orders, beside the baselines'. The answer is not always a stop band over the orders;
//! it may be surge modes pushed above the excitation, or a softer chain.

use serde::{Deserialize, Serialize};

use super::candidate::{first_surge_hz, linear_about_rest, model_with_mount};
use super::objective::adaptive_rms_m_s2;
use super::spec::{DesignProblem, Objective};
use crate::error::Result;
use crate::linear::LinearModel;
use crate::scene::MountFile;
use crate::tmm::{stop_bands, Damping};

/// The frequency range one order sweeps over the objective's rpm range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OrderRange {
    /// The order.
    pub order: f64,
    /// Lowest frequency, Hz.
    pub f_min_hz: f64,
    /// Highest frequency, Hz.
    pub f_max_hz: f64,
}

/// A mode of the scene with the mount in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneMode {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Modal damping ratio.
    pub damping_ratio: f64,
    /// The share of its kinetic energy in the mounts' chains: near 1 for a surge mode, near
    /// 0 for a rigid-body mode of the engine and receiver.
    pub chain_energy_fraction: f64,
    /// The orders whose frequency range holds it.
    pub excited_by_orders: Vec<f64>,
}

/// The dynamics of one mount that decide the objective.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MountDynamics {
    /// Label.
    pub label: String,
    /// First surge frequency with both ends held, Hz.
    pub first_surge_hz: Option<f64>,
    /// The undamped cell's stop bands up to twice the highest order frequency, `(lower,
    /// upper)` Hz.
    pub stop_bands_hz: Vec<(f64, f64)>,
    /// For each order, the fraction of its frequency range inside a stop band.
    pub order_coverage: Vec<f64>,
    /// The scene's modes inside the orders' frequency ranges.
    pub modes_in_range: Vec<SceneMode>,
    /// For the transmitted-RMS objective, each order's own RMS over the rpm range, m/s^2.
    pub order_rms_m_s2: Vec<f64>,
}

/// The orders' frequency ranges (for the stop-band objective, the band itself as order 0).
pub fn order_ranges(problem: &DesignProblem) -> Vec<OrderRange> {
    match &problem.objective {
        Objective::TransmittedRms {
            rpm_min,
            rpm_max,
            orders,
        } => orders
            .iter()
            .map(|&n| OrderRange {
                order: n,
                f_min_hz: n * rpm_min / 60.0,
                f_max_hz: n * rpm_max / 60.0,
            })
            .collect(),
        Objective::StopBandCoverage { f_min_hz, f_max_hz } => vec![OrderRange {
            order: 0.0,
            f_min_hz: *f_min_hz,
            f_max_hz: *f_max_hz,
        }],
    }
}

/// The dynamics of `mount` in the problem's scene.
pub fn dynamics(problem: &DesignProblem, label: &str, mount: &MountFile) -> Result<MountDynamics> {
    let (checked, model) = model_with_mount(problem, mount)?;
    let ranges = order_ranges(problem);
    let top = ranges.iter().map(|r| r.f_max_hz).fold(0.0, f64::max);
    // A single cell is no lattice: its "stop bands" attenuate nothing.
    let bands: Vec<(f64, f64)> = if checked.cells() < 2 {
        Vec::new()
    } else {
        stop_bands(&checked.continuum_cell(Damping::None), 1.0, 2.0 * top)
            .iter()
            .map(|b| (b.lower_hz, b.upper_hz))
            .collect()
    };
    let order_coverage = ranges
        .iter()
        .map(|r| {
            // (An empty f64 sum is -0.0; adding 0.0 makes it +0.)
            let covered: f64 = bands
                .iter()
                .map(|(lo, hi)| (hi.min(r.f_max_hz) - lo.max(r.f_min_hz)).max(0.0))
                .sum::<f64>()
                + 0.0;
            covered / (r.f_max_hz - r.f_min_hz)
        })
        .collect();
    let linear = linear_about_rest(&model, &LinearModel::assemble(&model))?;
    let bodies = linear.dofs.bodies();
    // Each viscoelastic spring at the mode's own frequency (the relaxed model would put the
    // surge modes about 15 % low, undamped).
    let f_top_hz = ranges.iter().map(|r| r.f_max_hz).fold(0.0, f64::max);
    let modes_in_range = linear
        .modes_below(f_top_hz)
        .into_iter()
        .filter_map(|(f, zeta, phi, _)| {
            let excited: Vec<f64> = ranges
                .iter()
                .filter(|r| f >= r.f_min_hz && f <= r.f_max_hz)
                .map(|r| r.order)
                .collect();
            if excited.is_empty() {
                return None;
            }
            let m_phi = &linear.mass * &phi;
            let total = phi.dot(&m_phi);
            let chain: f64 = (bodies..phi.len()).map(|i| phi[i] * m_phi[i]).sum();
            Some(SceneMode {
                frequency_hz: f,
                damping_ratio: zeta,
                chain_energy_fraction: if total > 0.0 { chain / total } else { 0.0 },
                excited_by_orders: excited,
            })
        })
        .collect();
    let order_rms_m_s2 = match &problem.objective {
        Objective::TransmittedRms {
            rpm_min,
            rpm_max,
            orders,
        } => orders
            .iter()
            .map(|&n| {
                adaptive_rms_m_s2(
                    (*rpm_min, *rpm_max),
                    orders,
                    &[n],
                    &model,
                    &linear,
                    problem.search.base_step_rpm,
                    problem.search.points_per_half_width,
                )
            })
            .collect(),
        Objective::StopBandCoverage { .. } => Vec::new(),
    };
    Ok(MountDynamics {
        label: label.to_string(),
        order_rms_m_s2,
        first_surge_hz: first_surge_hz(&checked),
        stop_bands_hz: bands,
        order_coverage,
        modes_in_range,
    })
}

/// Surge modes (more than half their energy in the chains) of a mount's dynamics.
pub fn surge_modes(d: &MountDynamics) -> impl Iterator<Item = &SceneMode> {
    d.modes_in_range
        .iter()
        .filter(|m| m.chain_energy_fraction > 0.5)
}

/// Sentences that say how `best` differs from `other` where the orders are.
pub fn comparison(
    ranges: &[OrderRange],
    best: &MountDynamics,
    other: &MountDynamics,
) -> Vec<String> {
    let mut out = Vec::new();
    let top = ranges.iter().map(|r| r.f_max_hz).fold(0.0, f64::max);
    let surge = |d: &MountDynamics| match d.first_surge_hz {
        Some(f) if f > top => format!("{f:.0} Hz, above every order (up to {top:.0} Hz)"),
        Some(f) => {
            let list = |keep: &dyn Fn(&OrderRange) -> bool| -> String {
                let v: Vec<String> = ranges
                    .iter()
                    .filter(|r| keep(r))
                    .map(|r| format!("{}", r.order))
                    .collect();
                v.join(", ")
            };
            let below = list(&|r| r.f_max_hz < f);
            let inside = list(&|r| f >= r.f_min_hz && f <= r.f_max_hz);
            let mut parts = Vec::new();
            if ranges.iter().all(|r| f < r.f_min_hz) {
                parts.push("below every order".to_string());
            } else if below.is_empty() && inside.is_empty() {
                parts.push("between the orders' ranges".to_string());
            }
            if !below.is_empty() {
                parts.push(format!("above all of order(s) {below}"));
            }
            if !inside.is_empty() {
                parts.push(format!("inside order(s) {inside}"));
            }
            format!("{f:.0} Hz ({})", parts.join("; "))
        }
        None => "none below 50 kHz".to_string(),
    };
    out.push(format!(
        "first surge mode (ends held): {} {}; {} {}",
        best.label,
        surge(best),
        other.label,
        surge(other)
    ));
    let count = |d: &MountDynamics| surge_modes(d).count();
    out.push(format!(
        "surge modes of the scene (every mount's) inside the orders' ranges: {} {}, {} {}",
        best.label,
        count(best),
        other.label,
        count(other)
    ));
    if !best.order_rms_m_s2.is_empty() && best.order_rms_m_s2.len() == other.order_rms_m_s2.len() {
        let per: Vec<String> = ranges
            .iter()
            .zip(best.order_rms_m_s2.iter().zip(&other.order_rms_m_s2))
            .map(|(r, (a, b))| format!("order {} {:+.2} dB", r.order, 20.0 * (b / a).log10()))
            .collect();
        out.push(format!(
            "gain per order (positive: {} transmits less): {}",
            best.label,
            per.join(", ")
        ));
    }
    for (i, r) in ranges.iter().enumerate() {
        let (a, b) = (best.order_coverage[i], other.order_coverage[i]);
        if a > 0.0 || b > 0.0 {
            let what = if r.order == 0.0 {
                "the band".to_string()
            } else {
                format!("order {}", r.order)
            };
            out.push(format!(
                "{what} ({:.0}-{:.0} Hz) inside a stop band: {} {:.0} %, {} {:.0} %",
                r.f_min_hz,
                r.f_max_hz,
                best.label,
                100.0 * a,
                other.label,
                100.0 * b
            ));
        }
    }
    out
}
