//! What a run reports (PHYSICS.md section 5): the transmitted acceleration at each mount's
//! bottom point along its axis, its RMS over the metric window per mount and over all
//! mounts (`sqrt(mean_i rms_i^2)`), its peak, the dynamic bottom-force RMS, the engine's
//! acceleration RMS, and harmonic amplitudes by DFT over a whole number of periods.

mod analysis;

pub use analysis::{octave_bands, order_rms, rpm_bands, OctaveBand, RpmBand};

use num_complex::Complex64;
use serde::Serialize;

use crate::error::Result;
use crate::record::{Recorder, RunInfo, RunOutcome, Sample};

/// One mount's metrics.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct MountMetrics {
    /// The mount's name.
    pub name: String,
    /// Transmitted acceleration RMS over the window, m/s^2.
    pub transmitted_rms_m_s2: f64,
    /// Largest |transmitted acceleration| in the window, m/s^2.
    pub transmitted_peak_m_s2: f64,
    /// RMS of the bottom force about its mean (the dynamic force) in the window, N.
    pub bottom_force_rms_n: f64,
}

/// A run's summary.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RunSummary {
    /// Transmitted acceleration RMS over all mounts, m/s^2.
    pub transmitted_rms_m_s2: f64,
    /// Per mount.
    pub mounts: Vec<MountMetrics>,
    /// Engine centre-of-mass acceleration RMS (vector magnitude), m/s^2.
    pub engine_rms_m_s2: f64,
    /// The metric window `[from, to]`, s.
    pub window_s: [f64; 2],
    /// Samples in the window.
    pub samples: usize,
    /// Warnings about the inputs.
    pub warnings: Vec<String>,
}

/// The metrics as a recorder: it keeps the window's samples.
#[derive(Debug, Clone, Default)]
pub struct MetricsRecorder {
    from_s: f64,
    names: Vec<String>,
    /// Sample times in the window, s.
    pub times_s: Vec<f64>,
    /// Crank speed per sample, rpm.
    pub rpm: Vec<f64>,
    /// Crank angle per sample, rad.
    pub crank_angle_rad: Vec<f64>,
    /// Transmitted acceleration per mount per sample, m/s^2.
    pub transmitted_m_s2: Vec<Vec<f64>>,
    /// Bottom force per mount per sample, N.
    pub bottom_force_n: Vec<Vec<f64>>,
    /// Engine acceleration magnitude per sample, m/s^2.
    pub engine_m_s2: Vec<f64>,
    warnings: Vec<String>,
}

/// `sqrt(mean(x^2))`.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// The complex amplitude of the harmonic at `frequency_hz` in uniformly sampled `values`,
/// over the last whole number of periods of `period_s` that fit, Hann-windowed:
/// `2 sum w_k x_k e^(-i 2 pi f t_k) / sum w_k`. Over whole periods the window leaves a
/// steady harmonic's amplitude exact, and it keeps the leakage of a ringing transient at
/// another frequency (the bodies' lightly damped modes) far below the rectangular window's.
pub fn harmonic(times_s: &[f64], values: &[f64], frequency_hz: f64, period_s: f64) -> Complex64 {
    if times_s.len() < 2 {
        return Complex64::new(0.0, 0.0);
    }
    let dt = times_s[1] - times_s[0];
    let span = dt * times_s.len() as f64;
    let periods = (span / period_s + 1e-9).floor();
    let n = ((periods * period_s) / dt).round() as usize;
    if n == 0 || n > values.len() {
        return Complex64::new(0.0, 0.0);
    }
    let start = values.len() - n;
    let w = std::f64::consts::TAU * frequency_hz;
    let window =
        |k: usize| 0.5 * (1.0 - (std::f64::consts::TAU * (k - start) as f64 / n as f64).cos());
    let weight: f64 = (start..values.len()).map(window).sum();
    let sum: Complex64 = (start..values.len())
        .map(|k| Complex64::from_polar(values[k] * window(k), -w * times_s[k]))
        .sum();
    sum * (2.0 / weight)
}

impl MetricsRecorder {
    /// Metrics over the window from `from_s` to the end of the run.
    pub fn new(from_s: f64, warnings: Vec<String>) -> Self {
        MetricsRecorder {
            from_s,
            warnings,
            ..Default::default()
        }
    }

    /// The summary of what was recorded.
    pub fn summary(&self) -> RunSummary {
        let mounts: Vec<MountMetrics> = self
            .names
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let a = &self.transmitted_m_s2[i];
                let f = &self.bottom_force_n[i];
                let mean = if f.is_empty() {
                    0.0
                } else {
                    f.iter().sum::<f64>() / f.len() as f64
                };
                let dynamic: Vec<f64> = f.iter().map(|x| x - mean).collect();
                MountMetrics {
                    name: name.clone(),
                    transmitted_rms_m_s2: rms(a),
                    transmitted_peak_m_s2: a.iter().fold(0.0, |m, x| m.max(x.abs())),
                    bottom_force_rms_n: rms(&dynamic),
                }
            })
            .collect();
        let overall = if mounts.is_empty() {
            0.0
        } else {
            (mounts
                .iter()
                .map(|m| m.transmitted_rms_m_s2.powi(2))
                .sum::<f64>()
                / mounts.len() as f64)
                .sqrt()
        };
        RunSummary {
            transmitted_rms_m_s2: overall,
            mounts,
            engine_rms_m_s2: rms(&self.engine_m_s2),
            window_s: [
                self.times_s.first().copied().unwrap_or(self.from_s),
                self.times_s.last().copied().unwrap_or(self.from_s),
            ],
            samples: self.times_s.len(),
            warnings: self.warnings.clone(),
        }
    }
}

impl Recorder for MetricsRecorder {
    fn start(&mut self, info: &RunInfo) -> Result<()> {
        self.names = info.mount_names.clone();
        self.transmitted_m_s2 = vec![Vec::new(); self.names.len()];
        self.bottom_force_n = vec![Vec::new(); self.names.len()];
        Ok(())
    }

    fn record(&mut self, s: &Sample<'_>) -> Result<()> {
        // A small tolerance so that a window starting on a sample instant includes it.
        if s.time_s + 1e-12 < self.from_s {
            return Ok(());
        }
        self.times_s.push(s.time_s);
        self.rpm.push(s.rpm);
        self.crank_angle_rad.push(s.crank_angle_rad);
        for (i, m) in s.mounts.iter().enumerate() {
            self.transmitted_m_s2[i].push(m.transmitted_acceleration_m_s2);
            self.bottom_force_n[i].push(m.bottom_force_n);
        }
        let a = s.engine.linear_acceleration_m_s2;
        self.engine_m_s2
            .push((a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt());
        Ok(())
    }

    fn finish(&mut self, _outcome: &RunOutcome) -> Result<()> {
        Ok(())
    }
}

/// A [`MetricsRecorder`] that can be read while a run still holds it as a recorder (the
/// summary goes into the other recorders' `finish`).
#[derive(Debug, Clone, Default)]
pub struct SharedMetrics(pub std::rc::Rc<std::cell::RefCell<MetricsRecorder>>);

impl SharedMetrics {
    /// Wraps `metrics`.
    pub fn new(metrics: MetricsRecorder) -> Self {
        SharedMetrics(std::rc::Rc::new(std::cell::RefCell::new(metrics)))
    }

    /// The current summary.
    pub fn summary(&self) -> RunSummary {
        self.0.borrow().summary()
    }
}

impl Recorder for SharedMetrics {
    fn start(&mut self, info: &RunInfo) -> Result<()> {
        self.0.borrow_mut().start(info)
    }

    fn record(&mut self, s: &Sample<'_>) -> Result<()> {
        self.0.borrow_mut().record(s)
    }

    fn finish(&mut self, outcome: &RunOutcome) -> Result<()> {
        self.0.borrow_mut().finish(outcome)
    }
}
