//! Where a mount wins and loses: the transmitted acceleration split by engine order (order
//! tracking), by octave band, and by rpm band.
//!
//! - **Orders.** The order-`n` content of a signal `a(t)` is found by demodulating with the
//!   crank angle, `A_n = 2 sum w_k a_k e^(-i n theta_k) / sum w_k` (Hann weights `w` over the
//!   samples considered): at constant speed this is the DFT at `n` times the crank frequency,
//!   in a run-up it follows the order as the speed changes. Its RMS is `|A_n| / sqrt 2`.
//! - **Octave and one-third-octave bands** (IEC 61260-1, see [`super::bands`]): the mean
//!   square of the window's spectrum (FFT, Parseval) in each band, the bins that straddle an
//!   edge shared in proportion, as an RMS and a level in dB re 1e-6 m/s^2 per band.
//! - **rpm bands.** Samples grouped by the crank speed into bands of a chosen width; in each,
//!   the RMS and the order RMS.
//!
//! Every figure is an RMS over all mounts, `sqrt(mean_i x_i^2)` ([`rms_over_mounts`]).

use num_complex::Complex64;
use serde::Serialize;

use super::bands::{
    band_mean_squares, bands_within, mean_square_spectrum, spectrum_top_hz, BandFraction,
    FrequencyBand,
};
use super::{acceleration_level_db, hann_window, rms_over_mounts, MetricsRecorder};

/// The RMS of order `order` in samples `indices` of every mount, over all mounts, m/s^2.
pub fn order_rms(m: &MetricsRecorder, order: f64, indices: &[usize]) -> f64 {
    if indices.is_empty() {
        return 0.0;
    }
    let weights = hann_window(indices.len());
    let total: f64 = weights.iter().sum();
    rms_over_mounts(m.transmitted_m_s2.iter().map(|a| {
        let amplitude: Complex64 = indices
            .iter()
            .zip(&weights)
            .map(|(&k, w)| Complex64::from_polar(a[k] * w, -order * m.crank_angle_rad[k]))
            .sum::<Complex64>()
            * (2.0 / total);
        0.5 * amplitude.norm_sqr()
    }))
}

/// The transmitted acceleration in one band: its RMS over all mounts and its level.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BandLevel {
    /// The band: number, nominal and exact mid-band frequency, edges.
    #[serde(flatten)]
    pub band: FrequencyBand,
    /// RMS over all mounts of the transmitted acceleration in the band, m/s^2.
    pub rms_m_s2: f64,
    /// Its level, dB re 1e-6 m/s^2.
    pub level_db: f64,
}

/// The lowest band edge reported, Hz: the bands start with the 16 Hz octave (11.2 to
/// 22.4 Hz) and the 12.5 Hz one-third octave (11.2 to 14.1 Hz), just below the lowest
/// engine order of the standard scene (order 1 at 1000 rpm, 16.7 Hz).
pub const LOWEST_BAND_EDGE_HZ: f64 = 11.0;

/// The band RMS of the window's transmitted acceleration, over all mounts, in the bands of
/// `fraction` from [`LOWEST_BAND_EDGE_HZ`] up to the top of the spectrum (bins shared at the
/// edges as [`band_mean_squares`] states).
pub fn band_levels(m: &MetricsRecorder, fraction: BandFraction) -> Vec<BandLevel> {
    let n = m.times_s.len();
    if n < 4 {
        return Vec::new();
    }
    let dt = m.times_s[1] - m.times_s[0];
    let bin_width_hz = 1.0 / (n as f64 * dt);
    let bins = n / 2 + 1;
    let bands = bands_within(
        fraction,
        LOWEST_BAND_EDGE_HZ.max(0.5 * bin_width_hz),
        spectrum_top_hz(bins, bin_width_hz),
    );
    let per_mount: Vec<Vec<f64>> = m
        .transmitted_m_s2
        .iter()
        .map(|a| band_mean_squares(&mean_square_spectrum(a), bin_width_hz, &bands))
        .collect();
    bands
        .iter()
        .enumerate()
        .map(|(i, band)| {
            let rms = rms_over_mounts(per_mount.iter().map(|ms| ms[i]));
            BandLevel {
                band: *band,
                rms_m_s2: rms,
                level_db: acceleration_level_db(rms),
            }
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
    /// Its level, dB re 1e-6 m/s^2.
    pub level_db: f64,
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
            let rms = rms_over_mounts(
                m.transmitted_m_s2
                    .iter()
                    .map(|a| idx.iter().map(|&k| a[k] * a[k]).sum::<f64>() / idx.len() as f64),
            );
            Some(RpmBand {
                lower_rpm: lo,
                upper_rpm: hi,
                samples: idx.len(),
                rms_m_s2: rms,
                level_db: acceleration_level_db(rms),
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

    /// A sine on a bin inside the 125 Hz octave has RMS A / sqrt 2 there and nothing in the
    /// other bands; a sine on the bin that straddles the 88.4 Hz edge (between the 63 and
    /// 125 Hz octaves) is shared between them in proportion, counted once in all.
    #[test]
    fn octave_band_of_a_sine() {
        let m = record(
            |t, _| 3.0 * (std::f64::consts::TAU * 100.0 * t).sin(),
            |_| 3000.0,
        );
        let bands = band_levels(&m, BandFraction::Octave);
        assert_eq!(bands[0].band.nominal_hz, 16.0);
        let b125 = bands
            .iter()
            .find(|b| b.band.nominal_hz == 125.0)
            .expect("band");
        assert!(
            (b125.rms_m_s2 - 3.0 / 2f64.sqrt()).abs() < 1e-9,
            "{}",
            b125.rms_m_s2
        );
        assert!((b125.level_db - 20.0 * (3.0 / 2f64.sqrt() / 1e-6).log10()).abs() < 1e-9);
        let others: f64 = bands
            .iter()
            .filter(|b| b.band.nominal_hz != 125.0)
            .map(|b| b.rms_m_s2)
            .sum();
        assert!(others < 1e-9, "{others}");

        // 2 s at 10 kHz: bins 0.5 Hz apart; the edge 1000 G^(-3.5) = 89.125 Hz lies in the
        // bin at 89.0 Hz, [88.75, 89.25): 0.75 of it below the edge, 0.25 above.
        let edge = FrequencyBand::new(BandFraction::Octave, -3).lower_hz;
        let bin_hz = (edge * 2.0).round() / 2.0;
        let below = (edge - (bin_hz - 0.25)) / 0.5;
        let m = record(
            |t, _| 2.0 * (std::f64::consts::TAU * bin_hz * t).cos(),
            |_| 3000.0,
        );
        let bands = band_levels(&m, BandFraction::Octave);
        let ms = |nominal: f64| {
            bands
                .iter()
                .find(|b| b.band.nominal_hz == nominal)
                .expect("band")
                .rms_m_s2
                .powi(2)
        };
        assert!((ms(63.0) - 2.0 * below).abs() < 1e-12, "{}", ms(63.0));
        assert!((ms(125.0) - 2.0 * (1.0 - below)).abs() < 1e-12);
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
