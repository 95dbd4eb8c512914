//! Order cuts: each mount's transmitted acceleration at one engine order, magnitude and
//! phase against rpm (docs/physics.md, "Order tracking").
//!
//! - **Tracked, from a run.** At each chosen speed the order-`n` phasor is the
//!   angle-domain Hann-weighted demodulation over `revolutions` crank revolutions centred on
//!   the instant the crank passes that speed:
//!   `A_n = 2 sum_k w(theta_k) a_k e^(-i n theta_k) dtheta_k / sum_k w(theta_k) dtheta_k`,
//!   `w` a Hann window in crank angle. Weighting by `dtheta` makes the sum an integral over
//!   the angle, as if the signal had been resampled at equal angle steps, so a signal that
//!   is periodic in the angle is measured exactly whatever the speed does. The order
//!   bandwidth is that of a Hann window of `revolutions` revolutions: noise bandwidth
//!   `1.5 / revolutions` orders, first zero at `2 / revolutions` orders away.
//! - **Direct, from the steady solve.** The linear model's phasor at the order and speed,
//!   referred to the crank angle (`x(t) = Re(X e^(i n theta))`).
//!
//! Both give the RMS `|A| / sqrt 2` in m/s^2, its level in dB re 1e-6 m/s^2 and the phase
//! in degrees against `n theta`.

use num_complex::Complex64;
use serde::Serialize;

use super::{acceleration_level_db, MetricsRecorder};

/// One point of an order cut.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct OrderPoint {
    /// Crank speed, rpm.
    pub rpm: f64,
    /// The order's frequency, Hz.
    pub frequency_hz: f64,
    /// RMS of the order, m/s^2.
    pub rms_m_s2: f64,
    /// Its level, dB re 1e-6 m/s^2.
    pub level_db: f64,
    /// Phase against `n theta`, degrees in (-180, 180].
    pub phase_deg: f64,
    /// The phasor `A` (amplitude, m/s^2) with `a(t) = Re(A e^(i n theta(t)))`: real part.
    pub re_m_s2: f64,
    /// Its imaginary part, m/s^2.
    pub im_m_s2: f64,
}

impl OrderPoint {
    /// The point of phasor `a` (amplitude, m/s^2) of order `order` at `rpm`.
    pub fn of(order: f64, rpm: f64, a: Complex64) -> Self {
        let rms = a.norm() / std::f64::consts::SQRT_2;
        OrderPoint {
            rpm,
            frequency_hz: order * rpm / 60.0,
            rms_m_s2: rms,
            level_db: acceleration_level_db(rms),
            phase_deg: a.arg().to_degrees(),
            re_m_s2: a.re,
            im_m_s2: a.im,
        }
    }
}

/// The order-`order` phasor of `values` around sample `center`, tracked over `revolutions`
/// crank revolutions (module docs); None when the run does not cover the whole window.
pub fn tracked_phasor(
    crank_angle_rad: &[f64],
    values: &[f64],
    order: f64,
    center: usize,
    revolutions: f64,
) -> Option<Complex64> {
    let half = revolutions * std::f64::consts::PI;
    let theta0 = *crank_angle_rad.get(center)?;
    let mut lo = center;
    while lo > 0 && theta0 - crank_angle_rad[lo] < half {
        lo -= 1;
    }
    let mut hi = center;
    while hi + 1 < crank_angle_rad.len() && crank_angle_rad[hi] - theta0 < half {
        hi += 1;
    }
    if theta0 - crank_angle_rad[lo] < half || crank_angle_rad[hi] - theta0 < half {
        return None;
    }
    let mut sum = Complex64::new(0.0, 0.0);
    let mut weight = 0.0;
    for k in lo..=hi {
        let x = (crank_angle_rad[k] - theta0) / half;
        if x.abs() > 1.0 {
            continue;
        }
        // The angle step a sample stands for (half-way to each neighbour).
        let prev = crank_angle_rad[k.saturating_sub(1)];
        let next = crank_angle_rad[(k + 1).min(crank_angle_rad.len() - 1)];
        let dtheta = 0.5 * (next - prev);
        let w = 0.5 * (1.0 + (std::f64::consts::PI * x).cos()) * dtheta;
        sum += Complex64::from_polar(values[k] * w, -order * crank_angle_rad[k]);
        weight += w;
    }
    (weight > 0.0).then(|| sum * (2.0 / weight))
}

/// The sample at which the run first reaches `rpm` (the nearest sample where the speed
/// crosses it), if it does.
pub fn crossing(rpm: &[f64], target: f64) -> Option<usize> {
    (1..rpm.len())
        .find(|&k| (rpm[k - 1] - target) * (rpm[k] - target) <= 0.0)
        .map(|k| {
            if (rpm[k - 1] - target).abs() < (rpm[k] - target).abs() {
                k - 1
            } else {
                k
            }
        })
}

/// Each mount's tracked order cut (`[mount][speed]`) of `order` at `speeds_rpm` from the
/// window's samples; speeds the run does not reach with a whole tracking window are left
/// out (the same for every mount).
pub fn tracked_cuts(
    m: &MetricsRecorder,
    order: f64,
    speeds_rpm: &[f64],
    revolutions: f64,
) -> Vec<Vec<OrderPoint>> {
    let mut cuts = vec![Vec::new(); m.transmitted_m_s2.len()];
    for &rpm in speeds_rpm {
        let Some(k) = crossing(&m.rpm, rpm) else {
            continue;
        };
        let phasors: Option<Vec<Complex64>> = m
            .transmitted_m_s2
            .iter()
            .map(|a| tracked_phasor(&m.crank_angle_rad, a, order, k, revolutions))
            .collect();
        if let Some(p) = phasors {
            for (cut, a) in cuts.iter_mut().zip(p) {
                cut.push(OrderPoint::of(order, rpm, a));
            }
        }
    }
    cuts
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A signal periodic in the crank angle is tracked at its amplitude and phase while the
    /// speed sweeps, and its neighbour orders do not leak in.
    #[test]
    fn tracking_a_sweep_recovers_the_order() {
        let dt = 1e-4;
        let (mut theta, mut th, mut rpm, mut a) = (0.0f64, Vec::new(), Vec::new(), Vec::new());
        for k in 0..40_000 {
            let t = k as f64 * dt;
            let r = 1000.0 + 1000.0 * t;
            th.push(theta);
            rpm.push(r);
            a.push(
                3.0 * (2.0 * theta + 0.7).cos() + 40.0 * theta.cos() + 5.0 * (6.0 * theta).sin(),
            );
            theta += (1000.0 + 1000.0 * (t + 0.5 * dt)) * std::f64::consts::TAU / 60.0 * dt;
        }
        for target in [1500.0, 3000.0, 4500.0] {
            let k = crossing(&rpm, target).expect("reached");
            let p = tracked_phasor(&th, &a, 2.0, k, 8.0).expect("window");
            assert!(
                (p.norm() - 3.0).abs() < 1e-4 * 3.0,
                "{target}: {}",
                p.norm()
            );
            assert!((p.arg() - 0.7).abs() < 1e-4, "{target}: {}", p.arg());
            let p6 = tracked_phasor(&th, &a, 6.0, k, 8.0).expect("window");
            assert!((p6.norm() - 5.0).abs() < 1e-4 * 5.0, "{}", p6.norm());
            assert!((p6.arg() + std::f64::consts::FRAC_PI_2).abs() < 1e-4);
        }
    }
}
