//! The propagation constant of a periodic cell and its stop bands.

use super::{omega_rad_s, PeriodicCell, TransferMatrix, C64};

/// The propagation constant `mu = alpha + i beta` of a cell at one frequency, from
/// `cosh mu = tr T / 2`, on the branch `alpha >= 0`, `0 <= beta <= pi`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PropagationConstant {
    /// Attenuation per cell, nepers (`alpha >= 0`).
    pub alpha_np: f64,
    /// Phase per cell, rad, in `[0, pi]`.
    pub beta_rad: f64,
}

/// The propagation constant of a cell with transfer matrix `t`.
#[inline]
pub fn propagation_constant(t: &TransferMatrix) -> PropagationConstant {
    let half_trace = (t[(0, 0)] + t[(1, 1)]) * 0.5;
    let mu = acosh(half_trace);
    PropagationConstant {
        alpha_np: mu.re.abs(),
        beta_rad: mu.im.abs(),
    }
}

/// `acosh z = ln(z + sqrt(z + 1) sqrt(z - 1))`, the principal branch (`Re >= 0`).
#[inline]
fn acosh(z: C64) -> C64 {
    let one = C64::new(1.0, 0.0);
    (z + (z + one).sqrt() * (z - one).sqrt()).ln()
}

/// The propagation constant of `cell` at each frequency of `frequencies_hz`, written into
/// `out` (cleared first; no allocation once `out` has the capacity).
pub fn band_structure_into(
    cell: &impl PeriodicCell,
    frequencies_hz: &[f64],
    out: &mut Vec<PropagationConstant>,
) {
    out.clear();
    out.extend(
        frequencies_hz
            .iter()
            .map(|&f| propagation_constant(&cell.transfer_matrix(omega_rad_s(f)))),
    );
}

/// One stop band of a cell: where the undamped cell has `|tr T / 2| > 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopBand {
    /// Lower edge, Hz (the search's lower limit if the band was already open there).
    pub lower_hz: f64,
    /// Upper edge, Hz (the search's upper limit if the band was still open there).
    pub upper_hz: f64,
    /// True if the band extends below the searched range, so `lower_hz` is not an edge.
    pub lower_open: bool,
    /// True if the band extends above the searched range, so `upper_hz` is not an edge.
    pub upper_open: bool,
    /// The largest attenuation per cell of the cell *as damped*, over the band, nepers.
    pub max_alpha_np: f64,
}

/// `|tr T / 2| - 1` of the undamped cell: positive in a stop band, zero at its edges.
fn band_function(cell: &impl PeriodicCell, frequency_hz: f64) -> f64 {
    let t = cell.undamped_transfer_matrix(omega_rad_s(frequency_hz));
    ((t[(0, 0)] + t[(1, 1)]).re * 0.5).abs() - 1.0
}

/// Excess of `|tr T / 2|` over 1 below which a band is taken as a touching of two pass bands
/// (rounding of a degenerate edge, as in a uniform rod), not a stop band: it corresponds to
/// an attenuation below 2e-5 nepers per cell.
const DEGENERATE_EXCESS: f64 = 2e-10;

/// The stop bands of `cell` in `[f_min_hz, f_max_hz]`.
///
/// The sign of `|tr T / 2| - 1` (undamped) is bracketed on a grid fine enough that no phase
/// in the cell advances by more than `pi / 64` between points, and each sign change is
/// refined by bisection to a relative width of 1e-13, so edges are located far better than
/// the 1e-6 the analysis needs. Bands narrower than the grid step can be missed; for a
/// passive rod cell the grid is many times finer than the narrowest band of interest.
pub fn stop_bands(cell: &impl PeriodicCell, f_min_hz: f64, f_max_hz: f64) -> Vec<StopBand> {
    let phase_per_hz = std::f64::consts::TAU * cell.travel_time_s();
    let steps = ((f_max_hz - f_min_hz) * phase_per_hz / (std::f64::consts::PI / 64.0))
        .ceil()
        .clamp(256.0, 4.0e6) as usize;
    let df = (f_max_hz - f_min_hz) / steps as f64;

    let mut bands = Vec::new();
    let mut open_lower: Option<(f64, bool)> = None;
    let mut f_prev = f_min_hz;
    let mut g_prev = band_function(cell, f_prev);
    if g_prev > 0.0 {
        open_lower = Some((f_min_hz, true));
    }
    for i in 1..=steps {
        let f = if i == steps {
            f_max_hz
        } else {
            f_min_hz + df * i as f64
        };
        let g = band_function(cell, f);
        if g_prev <= 0.0 && g > 0.0 {
            open_lower = Some((bisect(cell, f_prev, f), false));
        } else if g_prev > 0.0 && g <= 0.0 {
            if let Some((lower, lower_open)) = open_lower.take() {
                let upper = bisect(cell, f_prev, f);
                bands.push((lower, upper, lower_open, false));
            }
        }
        f_prev = f;
        g_prev = g;
    }
    if let Some((lower, lower_open)) = open_lower {
        bands.push((lower, f_max_hz, lower_open, true));
    }

    bands
        .into_iter()
        .filter_map(|(lower_hz, upper_hz, lower_open, upper_open)| {
            let (max_alpha_np, max_excess) = band_maxima(cell, lower_hz, upper_hz);
            (max_excess > DEGENERATE_EXCESS).then_some(StopBand {
                lower_hz,
                upper_hz,
                lower_open,
                upper_open,
                max_alpha_np,
            })
        })
        .collect()
}

/// The root of the band function between a point of one sign and a point of the other.
fn bisect(cell: &impl PeriodicCell, mut a: f64, mut b: f64) -> f64 {
    let positive_at_a = band_function(cell, a) > 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (a + b);
        if (b - a) <= 1e-13 * mid.abs().max(f64::MIN_POSITIVE) {
            break;
        }
        if (band_function(cell, mid) > 0.0) == positive_at_a {
            a = mid;
        } else {
            b = mid;
        }
    }
    0.5 * (a + b)
}

/// The largest damped `alpha` and the largest undamped excess `|tr T/2| - 1` over a band,
/// sampled at 129 points.
fn band_maxima(cell: &impl PeriodicCell, lower_hz: f64, upper_hz: f64) -> (f64, f64) {
    const SAMPLES: usize = 129;
    let mut max_alpha = 0.0f64;
    let mut max_excess = f64::NEG_INFINITY;
    for i in 0..SAMPLES {
        let f = lower_hz + (upper_hz - lower_hz) * i as f64 / (SAMPLES - 1) as f64;
        let omega = omega_rad_s(f);
        max_alpha = max_alpha.max(propagation_constant(&cell.transfer_matrix(omega)).alpha_np);
        max_excess = max_excess.max(band_function(cell, f));
    }
    (max_alpha, max_excess)
}
