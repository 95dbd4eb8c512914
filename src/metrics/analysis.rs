//! Where a mount wins and loses: the transmitted acceleration split by engine order (order
//! tracking), by octave band, and by rpm band.
//!
//! - **Orders.** The order-`n` content of a signal `a(t)` is found by demodulating with the
//!   crank angle, `A_n = 2 sum w_k a_k e^(-i n theta_k) / sum w_k` (Hann weights `w` over the
//!   samples considered): at constant speed this is the DFT at `n` times the crank frequency,
//!   in a run-up it follows the order as the speed changes. Its RMS is `|A_n| / sqrt 2`.
//! - **Octave bands.** The mean square of the window's spectrum (FFT, Parseval) summed over
//!   each octave `[f_c / sqrt 2, f_c sqrt 2)`, as an RMS per band.
//! - **rpm bands.** Samples grouped by the crank speed into bands of a chosen width; in each,
//!   the RMS and the order RMS.
//!
//! Every figure is an RMS over all mounts, `sqrt(mean_i x_i^2)`.

use num_complex::Complex64;
use rustfft::FftPlanner;
use serde::Serialize;

use super::MetricsRecorder;

/// The RMS of order `order` in samples `indices` of every mount, over all mounts, m/s^2.
pub fn order_rms(m: &MetricsRecorder, order: f64, indices: &[usize]) -> f64 {
    if indices.is_empty() {
        return 0.0;
    }
    let n = indices.len();
    let weights: Vec<f64> = (0..n)
        .map(|j| 0.5 * (1.0 - (std::f64::consts::TAU * (j as f64 + 0.5) / n as f64).cos()))
        .collect();
    let total: f64 = weights.iter().sum();
    let mounts = m.transmitted_m_s2.len().max(1);
    let mean_square: f64 = m
        .transmitted_m_s2
        .iter()
        .map(|a| {
            let amplitude: Complex64 = indices
                .iter()
                .zip(&weights)
                .map(|(&k, w)| Complex64::from_polar(a[k] * w, -order * m.crank_angle_rad[k]))
                .sum::<Complex64>()
                * (2.0 / total);
            0.5 * amplitude.norm_sqr()
        })
        .sum::<f64>()
        / mounts as f64;
    mean_square.sqrt()
}

/// One octave band.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct OctaveBand {
    /// Centre frequency, Hz.
    pub center_hz: f64,
    /// RMS over all mounts of the transmitted acceleration in the band, m/s^2.
    pub rms_m_s2: f64,
}

/// The octave-band RMS of the window (centres 16 Hz to 4 kHz, those below the Nyquist
/// frequency).
pub fn octave_bands(m: &MetricsRecorder) -> Vec<OctaveBand> {
    let n = m.times_s.len();
    if n < 4 {
        return Vec::new();
    }
    let dt = m.times_s[1] - m.times_s[0];
    let nyquist = 0.5 / dt;
    let mut planner = FftPlanner::new();
    let fft = planner.plan_fft_forward(n);
    let centers: Vec<f64> = [
        16.0, 31.5, 63.0, 125.0, 250.0, 500.0, 1000.0, 2000.0, 4000.0,
    ]
    .into_iter()
    .filter(|c| c * std::f64::consts::SQRT_2 <= nyquist)
    .collect();
    let mut band_ms = vec![0.0; centers.len()];
    let mounts = m.transmitted_m_s2.len().max(1);
    let mut buffer: Vec<Complex64> = Vec::with_capacity(n);
    for a in &m.transmitted_m_s2 {
        buffer.clear();
        buffer.extend(a.iter().map(|x| Complex64::new(*x, 0.0)));
        fft.process(&mut buffer);
        // Parseval: mean(x^2) = sum_k |X_k|^2 / N^2; positive frequencies count twice.
        for (k, x) in buffer.iter().enumerate().take(n.div_ceil(2)).skip(1) {
            let f = k as f64 / (n as f64 * dt);
            let ms = 2.0 * x.norm_sqr() / (n as f64 * n as f64);
            for (c, b) in centers.iter().zip(band_ms.iter_mut()) {
                if f >= c / std::f64::consts::SQRT_2 && f < c * std::f64::consts::SQRT_2 {
                    *b += ms / mounts as f64;
                }
            }
        }
    }
    centers
        .into_iter()
        .zip(band_ms)
        .map(|(center_hz, ms)| OctaveBand {
            center_hz,
            rms_m_s2: ms.sqrt(),
        })
        .collect()
}

/// One rpm band of a run-up.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RpmBand {
    /// Lower edge, rpm.
    pub lower_rpm: f64,
    /// Upper edge, rpm.
    pub upper_rpm: f64,
    /// Samples in the band.
    pub samples: usize,
    /// RMS over all mounts, m/s^2.
    pub rms_m_s2: f64,
    /// The RMS of each order, in the order of `orders`.
    pub order_rms_m_s2: Vec<f64>,
}

/// The window's samples grouped into rpm bands of `width_rpm`, from a multiple of the width
/// below the lowest speed; bands with fewer than 100 samples are left out.
pub fn rpm_bands(m: &MetricsRecorder, width_rpm: f64, orders: &[f64]) -> Vec<RpmBand> {
    let lowest = m.rpm.iter().cloned().fold(f64::INFINITY, f64::min);
    let highest = m.rpm.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if !(lowest.is_finite() && highest.is_finite() && width_rpm > 0.0) {
        return Vec::new();
    }
    let first = (lowest / width_rpm).floor() as i64;
    let last = (highest / width_rpm).floor() as i64;
    let mounts = m.transmitted_m_s2.len().max(1);
    (first..=last)
        .filter_map(|b| {
            let lo = b as f64 * width_rpm;
            let hi = lo + width_rpm;
            let idx: Vec<usize> = (0..m.rpm.len())
                .filter(|&k| m.rpm[k] >= lo && m.rpm[k] < hi)
                .collect();
            if idx.len() < 100 {
                return None;
            }
            let ms: f64 = m
                .transmitted_m_s2
                .iter()
                .map(|a| idx.iter().map(|&k| a[k] * a[k]).sum::<f64>() / idx.len() as f64)
                .sum::<f64>()
                / mounts as f64;
            Some(RpmBand {
                lower_rpm: lo,
                upper_rpm: hi,
                samples: idx.len(),
                rms_m_s2: ms.sqrt(),
                order_rms_m_s2: orders.iter().map(|&o| order_rms(m, o, &idx)).collect(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Synthetic records with known content: a sine of amplitude A has RMS A / sqrt 2 in its
    /// octave band and nothing elsewhere; an order of a run-up is tracked at its amplitude.
    fn record(signal: impl Fn(f64, f64) -> f64, rpm: impl Fn(f64) -> f64) -> MetricsRecorder {
        let dt = 1e-4;
        let mut m = MetricsRecorder {
            transmitted_m_s2: vec![Vec::new(), Vec::new()],
            ..Default::default()
        };
        let mut theta = 0.0;
        for k in 0..20_000 {
            let t = k as f64 * dt;
            m.times_s.push(t);
            m.rpm.push(rpm(t));
            m.crank_angle_rad.push(theta);
            for a in m.transmitted_m_s2.iter_mut() {
                a.push(signal(t, theta));
            }
            theta += rpm(t + 0.5 * dt) * std::f64::consts::TAU / 60.0 * dt;
        }
        m
    }

    #[test]
    fn octave_band_of_a_sine() {
        let m = record(
            |t, _| 3.0 * (std::f64::consts::TAU * 100.0 * t).sin(),
            |_| 3000.0,
        );
        let bands = octave_bands(&m);
        let b125 = bands.iter().find(|b| b.center_hz == 125.0).expect("band");
        assert!(
            (b125.rms_m_s2 - 3.0 / 2f64.sqrt()).abs() < 1e-9,
            "{}",
            b125.rms_m_s2
        );
        let others: f64 = bands
            .iter()
            .filter(|b| b.center_hz != 125.0)
            .map(|b| b.rms_m_s2)
            .sum();
        assert!(others < 1e-9, "{others}");
    }

    #[test]
    fn order_tracking_follows_a_run_up() {
        // Order 6 of amplitude 2 and order 2 of amplitude 5, speed rising 1000 -> 3000 rpm.
        let m = record(
            |_, th| 2.0 * (6.0 * th + 0.3).cos() + 5.0 * (2.0 * th).sin(),
            |t| 1000.0 + 1000.0 * t,
        );
        let all: Vec<usize> = (0..m.times_s.len()).collect();
        let o6 = order_rms(&m, 6.0, &all);
        let o2 = order_rms(&m, 2.0, &all);
        assert!((o6 - 2.0 / 2f64.sqrt()).abs() < 1e-3, "{o6}");
        assert!((o2 - 5.0 / 2f64.sqrt()).abs() < 1e-3, "{o2}");
        let bands = rpm_bands(&m, 500.0, &[2.0, 6.0]);
        assert_eq!(bands.len(), 4);
        for b in &bands {
            assert!(
                (b.order_rms_m_s2[1] - 2.0 / 2f64.sqrt()).abs() < 1e-2,
                "{b:?}"
            );
        }
    }
}
