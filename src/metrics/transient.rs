//! Metrics of a transient (docs/physics.md, section 13): what a key-on, a key-off or a
//! torque step does to the receiver, the engine and the mounts, over the scene's event
//! window `[t_a, t_b]` rather than the steady metric window.
//!
//! Per mount, with `a(t)` the transmitted acceleration (section 5):
//! - the **peak** `max |a|` and the **event RMS** `sqrt(mean a^2)` over the event window;
//! - the largest **running RMS** of two integration times, both run from the start of the
//!   run (so the vibration before the event counts, as it would on a test rig) and read at
//!   their maximum inside the window:
//!   - *fast*: exponential time weighting with `tau_F = 0.125 s` (the "fast" weighting of
//!     sound level meters, IEC 61672-1), `ms(t) = (1/tau_F) int_0^t a^2(s) exp(-(t - s)/tau_F) ds`;
//!   - *MTVV*: the maximum transient vibration value of ISO 2631-1 (its eq. (2), linear
//!     integration over `tau = 1 s`), `ms(t) = (1/tau) int_(t - tau)^t a^2(s) ds`, with
//!     `a = 0` before the run starts. The accelerations are not frequency-weighted (no
//!     `W_k`): these are the mount designer's unweighted figures, not comfort ratings.
//!
//!   The exponential average is advanced exactly for a signal held over each sample interval
//!   (`ms += (a^2 - ms)(1 - exp(-dt / tau_F))`); the linear one is a running sum over the
//!   last `round(tau / dt)` samples.
//! - the **deflection** `delta = ((p_e - p_e0) - (p_r - p_r0)) . d`: the engine point's
//!   displacement towards the receiver relative to the receiver point's, along the mount's
//!   axis `d` (engine to receiver), from the unloaded reference, so compression is positive
//!   and the static preload is included. Reported at the window's start, its least and
//!   largest values, and its largest change from the start.
//!
//! Over all mounts the RMS figures are `sqrt(mean_i ms_i)` (section 5), and the peak is the
//! largest over the mounts.
//!
//! The **engine roll** is the component along the crank axis `a` (the first torque entry's
//! axis, else the engine's x axis) of the engine's rotation vector from the unloaded
//! reference: at the window's start (the working point), its least and largest values, and
//! its largest change from the start.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::error::Result;
use crate::model::{Model, Receiver};
use crate::record::{Recorder, RunInfo, RunOutcome, Sample};

/// The time constant of the "fast" exponential time weighting, s (IEC 61672-1).
pub const FAST_TIME_CONSTANT_S: f64 = 0.125;

/// The integration time of the MTVV's running RMS, s (ISO 2631-1).
pub const MTVV_INTEGRATION_S: f64 = 1.0;

/// A small tolerance so that a window edge on a sample instant includes it, s.
const EDGE_S: f64 = 1e-12;

/// One mount's transient metrics over the event window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MountTransient {
    /// The mount's name.
    pub name: String,
    /// Largest |transmitted acceleration|, m/s^2.
    pub transmitted_peak_m_s2: f64,
    /// Transmitted acceleration RMS over the window, m/s^2.
    pub transmitted_rms_m_s2: f64,
    /// Largest running RMS with the fast exponential weighting (0.125 s), m/s^2.
    pub max_fast_rms_m_s2: f64,
    /// Largest running RMS over 1 s (the unweighted MTVV of ISO 2631-1), m/s^2.
    pub mtvv_m_s2: f64,
    /// Deflection (compression positive, preload included) at the window's start, m.
    pub deflection_start_m: f64,
    /// Least deflection in the window, m.
    pub deflection_min_m: f64,
    /// Largest deflection in the window, m.
    pub deflection_max_m: f64,
    /// Largest |deflection - deflection at the start|, m.
    pub deflection_peak_change_m: f64,
}

/// The transmitted acceleration over all mounts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AllMountsTransient {
    /// Largest |transmitted acceleration| of any mount, m/s^2.
    pub transmitted_peak_m_s2: f64,
    /// `sqrt(mean_i ms_i)` over the window, m/s^2.
    pub transmitted_rms_m_s2: f64,
    /// Largest `sqrt(mean_i ms_fast_i(t))`, m/s^2.
    pub max_fast_rms_m_s2: f64,
    /// Largest `sqrt(mean_i ms_1s_i(t))`, m/s^2.
    pub mtvv_m_s2: f64,
}

/// The engine's roll about the crank axis over the window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EngineRoll {
    /// The crank axis (engine frame, unit).
    pub axis: [f64; 3],
    /// Roll at the window's start (the working point), rad.
    pub start_rad: f64,
    /// Least roll, rad.
    pub min_rad: f64,
    /// Largest roll, rad.
    pub max_rad: f64,
    /// Largest |roll - roll at the start|, rad.
    pub peak_change_rad: f64,
}

/// What a transient did over its event window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransientSummary {
    /// The event window `[from, to]` as sampled, s.
    pub window_s: [f64; 2],
    /// Samples in the window.
    pub samples: usize,
    /// The fast weighting's time constant, s.
    pub fast_time_constant_s: f64,
    /// The MTVV's integration time, s.
    pub mtvv_integration_s: f64,
    /// Per mount.
    pub mounts: Vec<MountTransient>,
    /// Over all mounts.
    pub all_mounts: AllMountsTransient,
    /// The engine's roll.
    pub engine_roll: EngineRoll,
}

/// The two running mean squares of one signal sampled every `dt`: the fast exponential
/// one and the linear one over the MTVV's integration time.
#[derive(Debug, Clone)]
pub struct RunningMeanSquares {
    decay: f64,
    fast: f64,
    /// The last samples' squares (a ring of `round(tau / dt)`) and their running sum.
    ring: Vec<f64>,
    at: usize,
    sum: f64,
}

impl RunningMeanSquares {
    /// Both averages at zero, for samples every `dt_s`.
    pub fn new(dt_s: f64) -> Self {
        let n = ((MTVV_INTEGRATION_S / dt_s).round() as usize).max(1);
        RunningMeanSquares {
            decay: (-dt_s / FAST_TIME_CONSTANT_S).exp(),
            fast: 0.0,
            ring: vec![0.0; n],
            at: 0,
            sum: 0.0,
        }
    }

    /// Takes the next sample `a` and returns `(fast, linear)` mean squares, (m/s^2)^2.
    pub fn push(&mut self, a: f64) -> (f64, f64) {
        let a2 = a * a;
        self.fast = a2 + (self.fast - a2) * self.decay;
        self.sum += a2 - self.ring[self.at];
        self.ring[self.at] = a2;
        self.at = (self.at + 1) % self.ring.len();
        // The running sum drifts by rounding only; it cannot go below zero.
        (self.fast, (self.sum / self.ring.len() as f64).max(0.0))
    }
}

/// One mount's geometry, running averages and extremes.
#[derive(Debug, Clone)]
struct MountState {
    engine_point_m: Vector3<f64>,
    receiver_point_m: Vector3<f64>,
    top_ref_m: Vector3<f64>,
    bottom_ref_m: Vector3<f64>,
    direction: Vector3<f64>,
    running: RunningMeanSquares,
    peak: f64,
    squares: f64,
    max_fast_ms: f64,
    max_mtvv_ms: f64,
    deflection_start: Option<f64>,
    deflection_min: f64,
    deflection_max: f64,
    deflection_change: f64,
}

/// The time series a transient figure draws (kept on request).
#[derive(Debug, Clone, Default)]
pub struct TransientSeries {
    /// Sample times, s (the whole run).
    pub times_s: Vec<f64>,
    /// Crank speed, rpm.
    pub rpm: Vec<f64>,
    /// Transmitted acceleration per mount, m/s^2.
    pub transmitted_m_s2: Vec<Vec<f64>>,
    /// Engine roll about the crank axis, rad.
    pub roll_rad: Vec<f64>,
    /// Deflection per mount, m.
    pub deflection_m: Vec<Vec<f64>>,
}

/// The transient metrics as a recorder: running sums and extremes (flat memory), and the
/// series on request.
#[derive(Debug, Clone)]
pub struct TransientRecorder {
    window_s: (f64, f64),
    names: Vec<String>,
    mounts: Vec<MountState>,
    receiver_fixed: bool,
    axis: Vector3<f64>,
    count: usize,
    first_s: Option<f64>,
    last_s: Option<f64>,
    all_max_fast_ms: f64,
    all_max_mtvv_ms: f64,
    roll_start: Option<f64>,
    roll_min: f64,
    roll_max: f64,
    roll_change: f64,
    /// The series, if kept.
    pub series: Option<TransientSeries>,
}

impl TransientRecorder {
    /// The metrics of `model`'s run over the event window `window_s`, keeping the series if
    /// `keep_series`.
    pub fn new(model: &Model, window_s: (f64, f64), keep_series: bool) -> Self {
        let dt = 1.0 / model.time.record_rate_hz;
        let mounts = model
            .mounts
            .iter()
            .map(|m| MountState {
                engine_point_m: m.engine_point_m,
                receiver_point_m: m.receiver_point_m,
                top_ref_m: model.engine.world_point(&m.engine_point_m),
                bottom_ref_m: model.receiver_world_point(m),
                direction: m.direction.into_inner(),
                running: RunningMeanSquares::new(dt),
                peak: 0.0,
                squares: 0.0,
                max_fast_ms: 0.0,
                max_mtvv_ms: 0.0,
                deflection_start: None,
                deflection_min: f64::INFINITY,
                deflection_max: f64::NEG_INFINITY,
                deflection_change: 0.0,
            })
            .collect();
        let axis = model
            .torques
            .first()
            .map_or(Vector3::x(), |t| t.axis.into_inner());
        TransientRecorder {
            window_s,
            names: model.mounts.iter().map(|m| m.name.clone()).collect(),
            mounts,
            receiver_fixed: matches!(model.receiver, Receiver::Fixed),
            axis,
            count: 0,
            first_s: None,
            last_s: None,
            all_max_fast_ms: 0.0,
            all_max_mtvv_ms: 0.0,
            roll_start: None,
            roll_min: f64::INFINITY,
            roll_max: f64::NEG_INFINITY,
            roll_change: 0.0,
            series: keep_series.then(|| TransientSeries {
                transmitted_m_s2: vec![Vec::new(); model.mounts.len()],
                deflection_m: vec![Vec::new(); model.mounts.len()],
                ..Default::default()
            }),
        }
    }

    /// The summary of what was recorded.
    pub fn summary(&self) -> TransientSummary {
        let n = self.count.max(1) as f64;
        let mounts: Vec<MountTransient> = self
            .names
            .iter()
            .zip(&self.mounts)
            .map(|(name, m)| MountTransient {
                name: name.clone(),
                transmitted_peak_m_s2: m.peak,
                transmitted_rms_m_s2: (m.squares / n).sqrt(),
                max_fast_rms_m_s2: m.max_fast_ms.sqrt(),
                mtvv_m_s2: m.max_mtvv_ms.sqrt(),
                deflection_start_m: m.deflection_start.unwrap_or(0.0),
                deflection_min_m: finite_or_zero(m.deflection_min),
                deflection_max_m: finite_or_zero(m.deflection_max),
                deflection_peak_change_m: m.deflection_change,
            })
            .collect();
        let all_mounts = AllMountsTransient {
            transmitted_peak_m_s2: mounts
                .iter()
                .map(|m| m.transmitted_peak_m_s2)
                .fold(0.0, f64::max),
            transmitted_rms_m_s2: super::rms_over_mounts(
                mounts.iter().map(|m| m.transmitted_rms_m_s2.powi(2)),
            ),
            max_fast_rms_m_s2: self.all_max_fast_ms.sqrt(),
            mtvv_m_s2: self.all_max_mtvv_ms.sqrt(),
        };
        TransientSummary {
            window_s: [
                self.first_s.unwrap_or(self.window_s.0),
                self.last_s.unwrap_or(self.window_s.0),
            ],
            samples: self.count,
            fast_time_constant_s: FAST_TIME_CONSTANT_S,
            mtvv_integration_s: MTVV_INTEGRATION_S,
            mounts,
            all_mounts,
            engine_roll: EngineRoll {
                axis: [self.axis.x, self.axis.y, self.axis.z],
                start_rad: self.roll_start.unwrap_or(0.0),
                min_rad: finite_or_zero(self.roll_min),
                max_rad: finite_or_zero(self.roll_max),
                peak_change_rad: self.roll_change,
            },
        }
    }
}

impl TransientSummary {
    /// The largest deflection change of any mount from the window's start, m (0 without
    /// mounts).
    pub fn largest_deflection_change_m(&self) -> f64 {
        self.mounts
            .iter()
            .map(|m| m.deflection_peak_change_m)
            .fold(0.0, f64::max)
    }
}

impl TransientSeries {
    /// The fast running RMS over all mounts at every sample, `sqrt(mean_i ms_fast_i(t))`,
    /// m/s^2: the exponential weighting of [`RunningMeanSquares`] run from the first sample,
    /// with the step between the first two samples (1 s if there are fewer).
    pub fn fast_rms_over_mounts_m_s2(&self) -> Vec<f64> {
        let dt_s = match self.times_s.as_slice() {
            [a, b, ..] => b - a,
            _ => 1.0,
        };
        let mut running: Vec<_> = self
            .transmitted_m_s2
            .iter()
            .map(|_| RunningMeanSquares::new(dt_s))
            .collect();
        (0..self.times_s.len())
            .map(|k| {
                let mean_squares: Vec<f64> = running
                    .iter_mut()
                    .zip(&self.transmitted_m_s2)
                    .map(|(r, a)| r.push(a[k]).0)
                    .collect();
                super::rms_over_mounts(mean_squares)
            })
            .collect()
    }
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// A body's rotation from a sample's quaternion `[x, y, z, w]`.
fn rotation_of(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]))
}

impl Recorder for TransientRecorder {
    fn start(&mut self, _info: &RunInfo) -> Result<()> {
        Ok(())
    }

    fn record(&mut self, s: &Sample<'_>) -> Result<()> {
        let in_window =
            s.time_s + EDGE_S >= self.window_s.0 && s.time_s <= self.window_s.1 + EDGE_S;
        let engine_rotation = rotation_of(s.engine.orientation_xyzw);
        let engine_origin = Vector3::from(s.engine.position_m);
        let receiver = s
            .receiver
            .map(|r| (rotation_of(r.orientation_xyzw), Vector3::from(r.position_m)));
        let roll = engine_rotation.scaled_axis().dot(&self.axis);
        let (mut fast_sum, mut mtvv_sum) = (0.0, 0.0);
        for (i, (m, sample)) in self.mounts.iter_mut().zip(s.mounts).enumerate() {
            let a = sample.transmitted_acceleration_m_s2;
            let a2 = a * a;
            let (fast_ms, mtvv_ms) = m.running.push(a);
            let pe = engine_origin + engine_rotation * m.engine_point_m;
            let pr = match (&receiver, self.receiver_fixed) {
                (Some((r, origin)), false) => origin + r * m.receiver_point_m,
                _ => m.bottom_ref_m,
            };
            let deflection = ((pe - m.top_ref_m) - (pr - m.bottom_ref_m)).dot(&m.direction);
            if let Some(series) = self.series.as_mut() {
                series.transmitted_m_s2[i].push(a);
                series.deflection_m[i].push(deflection);
            }
            if !in_window {
                continue;
            }
            m.peak = m.peak.max(a.abs());
            m.squares += a2;
            m.max_fast_ms = m.max_fast_ms.max(fast_ms);
            m.max_mtvv_ms = m.max_mtvv_ms.max(mtvv_ms);
            fast_sum += fast_ms;
            mtvv_sum += mtvv_ms;
            let start = *m.deflection_start.get_or_insert(deflection);
            m.deflection_min = m.deflection_min.min(deflection);
            m.deflection_max = m.deflection_max.max(deflection);
            m.deflection_change = m.deflection_change.max((deflection - start).abs());
        }
        if let Some(series) = self.series.as_mut() {
            series.times_s.push(s.time_s);
            series.rpm.push(s.rpm);
            series.roll_rad.push(roll);
        }
        if in_window {
            let n = self.mounts.len().max(1) as f64;
            self.all_max_fast_ms = self.all_max_fast_ms.max(fast_sum / n);
            self.all_max_mtvv_ms = self.all_max_mtvv_ms.max(mtvv_sum / n);
            self.count += 1;
            self.first_s.get_or_insert(s.time_s);
            self.last_s = Some(s.time_s);
            let start = *self.roll_start.get_or_insert(roll);
            self.roll_min = self.roll_min.min(roll);
            self.roll_max = self.roll_max.max(roll);
            self.roll_change = self.roll_change.max((roll - start).abs());
        }
        Ok(())
    }

    fn finish(&mut self, _outcome: &RunOutcome) -> Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The running averages against their closed forms for a tone `a = A sin(w t)` switched
    /// on at `t = 0`: the exponential mean square is
    /// `(A^2 / 2) (1 - e^(-t/tau)) - (A^2 / 2) (cos(2 w t) + 2 w tau sin(2 w t) - e^(-t/tau)) / (1 + (2 w tau)^2)`
    /// (to the order of the sample step), and the linear one over 1 s is `A^2 / 2` to
    /// rounding once a whole number of periods fills it.
    #[test]
    fn running_averages_of_a_switched_on_tone() {
        let dt = 1e-5;
        let (amp, f) = (0.3, 7.0);
        let w = std::f64::consts::TAU * f;
        let tau = FAST_TIME_CONSTANT_S;
        let mut r = RunningMeanSquares::new(dt);
        let half = amp * amp / 2.0;
        for k in 1..=150_000 {
            let t = k as f64 * dt;
            let (fast, linear) = r.push(amp * (w * t).sin());
            if k % 10_000 == 0 {
                let c = 2.0 * w * tau;
                let closed = half * (1.0 - (-t / tau).exp())
                    - half * ((2.0 * w * t).cos() + c * (2.0 * w * t).sin() - (-t / tau).exp())
                        / (1.0 + c * c);
                assert!(
                    (fast - closed).abs() < 1e-3 * half,
                    "t {t}: {fast} vs {closed}"
                );
            }
            if k == 150_000 {
                // The last second holds 7 whole periods.
                assert!((linear / half - 1.0).abs() < 1e-9, "{linear} vs {half}");
            }
        }
    }

    /// Two mounts with constant accelerations `A` and `B` from the first sample: the fast
    /// mean square of each after `k + 1` samples is `a^2 (1 - exp(-(k + 1) dt / tau_F))`,
    /// so the running RMS over both is `sqrt((A^2 + B^2) / 2 (1 - exp(-(k + 1) dt / tau_F)))`.
    #[test]
    fn fast_rms_over_mounts_of_two_steps() {
        let (dt, n) = (1e-3, 600);
        let (amp_a, amp_b) = (0.4, 1.5);
        let series = TransientSeries {
            times_s: (0..n).map(|k| k as f64 * dt).collect(),
            transmitted_m_s2: vec![vec![amp_a; n], vec![amp_b; n]],
            ..Default::default()
        };
        let rms = series.fast_rms_over_mounts_m_s2();
        assert_eq!(rms.len(), n);
        for (k, r) in rms.iter().enumerate() {
            let weight = 1.0 - (-((k + 1) as f64) * dt / FAST_TIME_CONSTANT_S).exp();
            let closed = ((amp_a * amp_a + amp_b * amp_b) / 2.0 * weight).sqrt();
            assert!(
                (r - closed).abs() <= 1e-12 * closed,
                "{k}: {r} against {closed}"
            );
        }
    }
}
