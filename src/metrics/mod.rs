//! What a run reports (docs/physics.md, section 5): the transmitted acceleration at each mount's
//! bottom point along its axis, its RMS over the metric window per mount and over all
//! mounts (`sqrt(mean_i rms_i^2)`), its peak, the dynamic bottom-force RMS, the engine's
//! acceleration RMS, and harmonic amplitudes by DFT over a whole number of periods.
//!
//! A transient's metrics (peaks, running RMS, roll, mount deflections over its event
//! window) are in [`transient`].
//!
//! One meaning, one function: every RMS over mounts is [`rms_over_mounts`], every Hann
//! window [`hann_window`], every acceleration level [`acceleration_level_db`].

mod analysis;
pub mod bands;
pub mod campbell;
pub mod orders;
mod text;
pub mod transient;

pub use analysis::{band_levels, order_rms, rpm_bands, BandLevel, RpmBand, LOWEST_BAND_EDGE_HZ};
pub use bands::{BandFraction, FrequencyBand};
pub use transient::{TransientRecorder, TransientSeries, TransientSummary};

use num_complex::Complex64;
use serde::Serialize;

use crate::error::Result;
use crate::mount::ContactSide;
use crate::record::{
    ContactEvent, ContactPhase, EnergyBalance, Recorder, RunInfo, RunOutcome, Sample,
};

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
    /// The transient metrics over the scene's event window, if it declares one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transient: Option<TransientSummary>,
    /// The snubbers' contacts over the whole run, one entry per mount with a snubber (absent
    /// when no mount has one).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub snubbers: Vec<SnubberMetrics>,
    /// The run's energy balance over the whole run (docs/physics.md, section 14), once it
    /// completed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy: Option<EnergyBalance>,
}

/// One mount's snubber contacts over the whole run (not only the metric window).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SnubberMetrics {
    /// The mount's name.
    pub mount: String,
    /// The compression stop's contacts.
    pub compression: SideContacts,
    /// The rebound stop's contacts.
    pub rebound: SideContacts,
}

/// The contacts of one stop over a run.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct SideContacts {
    /// Engagements.
    pub contacts: u64,
    /// Engagements that had not been released when the run ended.
    pub open_at_end: u64,
    /// The largest contact force of a released contact, N (0 if none).
    pub peak_force_n: f64,
    /// The largest closing speed at engagement, m/s (0 if none).
    pub peak_closing_speed_m_s: f64,
    /// The total time closed of the released contacts, s.
    pub closed_s: f64,
}

impl SideContacts {
    fn add(&mut self, e: &ContactEvent) {
        match e.phase {
            ContactPhase::Engage => {
                self.contacts += 1;
                self.open_at_end += 1;
                self.peak_closing_speed_m_s =
                    self.peak_closing_speed_m_s.max(e.penetration_rate_m_s);
            }
            ContactPhase::Release => {
                self.open_at_end = self.open_at_end.saturating_sub(1);
                self.peak_force_n = self.peak_force_n.max(e.peak_force_n.unwrap_or(0.0));
                self.closed_s += e.duration_s.unwrap_or(0.0);
            }
        }
    }
}

/// Running sums of one mount's summary metrics over the window.
#[derive(Debug, Clone, Copy, Default)]
struct MountSums {
    /// `sum a^2`, in sample order (so the RMS equals the two-pass one bit for bit).
    accel_squares: f64,
    /// `max |a|`.
    accel_peak: f64,
    /// The first force in the window: the shift that keeps the one-pass variance exact
    /// (the static preload is much larger than the dynamic force).
    force_shift: Option<f64>,
    /// `sum (f - shift)`.
    force_deviation: f64,
    /// `sum (f - shift)^2`.
    force_deviation_squares: f64,
}

/// The metrics as a recorder. It always keeps running sums for the summary, so its memory
/// stays flat however long the run ([`MetricsRecorder::summary_only`]); with
/// [`MetricsRecorder::new`] it also keeps the window's samples for the order, band and
/// spectrum analyses.
#[derive(Debug, Clone, Default)]
pub struct MetricsRecorder {
    from_s: f64,
    /// Whether the window's samples are kept.
    keep_series: bool,
    names: Vec<String>,
    sums: Vec<MountSums>,
    engine_squares: f64,
    count: usize,
    first_time_s: Option<f64>,
    last_time_s: Option<f64>,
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
    /// The mounts with a snubber and their contacts so far: `(mount index, metrics)`.
    snubbers: Vec<(usize, SnubberMetrics)>,
    /// The transient metrics over the scene's event window, if asked for and declared.
    transient: Option<Box<TransientRecorder>>,
    /// The run's energy balance, once given.
    energy: Option<EnergyBalance>,
}

/// The reference of acceleration levels, m/s^2 (ISO 1683).
pub const ACCELERATION_REFERENCE_M_S2: f64 = 1e-6;

/// The level of an acceleration RMS, dB re 1e-6 m/s^2 (ISO 1683): `20 log10(a / 1e-6)`.
pub fn acceleration_level_db(rms_m_s2: f64) -> f64 {
    20.0 * (rms_m_s2 / ACCELERATION_REFERENCE_M_S2).log10()
}

/// The RMS over all mounts of quantities whose per-mount mean squares are given:
/// `sqrt(mean_i ms_i)` (docs/physics.md, section 5); 0 without mounts.
pub fn rms_over_mounts(mean_squares: impl IntoIterator<Item = f64>) -> f64 {
    let (sum, count) = mean_squares
        .into_iter()
        .fold((0.0, 0usize), |(s, c), ms| (s + ms, c + 1));
    if count == 0 {
        0.0
    } else {
        (sum / count as f64).sqrt()
    }
}

/// The Hann weights of `n` samples, `w_j = (1 - cos(2 pi (j + 1/2) / n)) / 2`: symmetric about
/// the middle of the samples (`w_j = w_(n-1-j)`), and periodic in `n`, so that over a whole
/// number of periods of a harmonic the weighted DFT keeps its amplitude exact.
pub fn hann_window(n: usize) -> Vec<f64> {
    (0..n)
        .map(|j| 0.5 * (1.0 - (std::f64::consts::TAU * (j as f64 + 0.5) / n as f64).cos()))
        .collect()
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
    let window = hann_window(n);
    let weight: f64 = window.iter().sum();
    let sum: Complex64 = (start..values.len())
        .zip(&window)
        .map(|(k, wk)| Complex64::from_polar(values[k] * wk, -w * times_s[k]))
        .sum();
    sum * (2.0 / weight)
}

impl MetricsRecorder {
    /// Metrics over the window from `from_s` to the end of the run, keeping the window's
    /// samples.
    pub fn new(from_s: f64, warnings: Vec<String>) -> Self {
        MetricsRecorder {
            from_s,
            keep_series: true,
            warnings,
            ..Default::default()
        }
    }

    /// Only the summary's running sums: the series stay empty and memory flat.
    pub fn summary_only(from_s: f64, warnings: Vec<String>) -> Self {
        MetricsRecorder {
            keep_series: false,
            ..Self::new(from_s, warnings)
        }
    }

    /// Also counts the snubber contacts of `model`'s mounts that have a snubber.
    pub fn with_snubbers(mut self, model: &crate::model::Model) -> Self {
        self.snubbers = model
            .mounts
            .iter()
            .enumerate()
            .filter(|(_, m)| m.snubber.is_some())
            .map(|(i, m)| {
                (
                    i,
                    SnubberMetrics {
                        mount: m.name.clone(),
                        compression: SideContacts::default(),
                        rebound: SideContacts::default(),
                    },
                )
            })
            .collect();
        self
    }

    /// Also the transient metrics over `model`'s event window (cut to the run's duration),
    /// if it declares one (docs/physics.md, section 13): the summary then carries them under
    /// `transient`, so the summary every recorder's `finish` is given has them too.
    pub fn with_transient(mut self, model: &crate::model::Model) -> Self {
        self.transient = model.time.event_window_s.map(|(a, b)| {
            let d = model.time.duration_s;
            Box::new(TransientRecorder::new(model, (a.min(d), b.min(d)), false))
        });
        self
    }

    /// The summary of what was recorded.
    pub fn summary(&self) -> RunSummary {
        let n = self.count.max(1) as f64;
        let mounts: Vec<MountMetrics> = self
            .names
            .iter()
            .zip(&self.sums)
            .map(|(name, m)| {
                let mean_deviation = m.force_deviation / n;
                let variance =
                    (m.force_deviation_squares / n - mean_deviation * mean_deviation).max(0.0);
                MountMetrics {
                    name: name.clone(),
                    transmitted_rms_m_s2: (m.accel_squares / n).sqrt(),
                    transmitted_peak_m_s2: m.accel_peak,
                    bottom_force_rms_n: variance.sqrt(),
                }
            })
            .collect();
        let overall = rms_over_mounts(mounts.iter().map(|m| m.transmitted_rms_m_s2.powi(2)));
        RunSummary {
            transmitted_rms_m_s2: overall,
            mounts,
            engine_rms_m_s2: (self.engine_squares / n).sqrt(),
            window_s: [
                self.first_time_s.unwrap_or(self.from_s),
                self.last_time_s.unwrap_or(self.from_s),
            ],
            samples: self.count,
            warnings: self.warnings.clone(),
            snubbers: self.snubbers.iter().map(|(_, m)| m.clone()).collect(),
            transient: self.transient.as_ref().map(|t| t.summary()),
            energy: self.energy,
        }
    }
}

impl Recorder for MetricsRecorder {
    fn start(&mut self, info: &RunInfo) -> Result<()> {
        self.names = info.mount_names.clone();
        self.sums = vec![MountSums::default(); self.names.len()];
        self.transmitted_m_s2 = vec![Vec::new(); self.names.len()];
        self.bottom_force_n = vec![Vec::new(); self.names.len()];
        if let Some(t) = self.transient.as_mut() {
            t.start(info)?;
        }
        Ok(())
    }

    fn record(&mut self, s: &Sample<'_>) -> Result<()> {
        // Over its own event window, which may begin before the metric window.
        if let Some(t) = self.transient.as_mut() {
            t.record(s)?;
        }
        // A small tolerance so that a window starting on a sample instant includes it.
        if s.time_s + 1e-12 < self.from_s {
            return Ok(());
        }
        let a = s.engine.linear_acceleration_m_s2;
        let engine = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        self.count += 1;
        self.first_time_s.get_or_insert(s.time_s);
        self.last_time_s = Some(s.time_s);
        self.engine_squares += engine * engine;
        for (sums, m) in self.sums.iter_mut().zip(s.mounts) {
            let acc = m.transmitted_acceleration_m_s2;
            sums.accel_squares += acc * acc;
            sums.accel_peak = sums.accel_peak.max(acc.abs());
            let shift = *sums.force_shift.get_or_insert(m.bottom_force_n);
            let d = m.bottom_force_n - shift;
            sums.force_deviation += d;
            sums.force_deviation_squares += d * d;
        }
        if self.keep_series {
            self.times_s.push(s.time_s);
            self.rpm.push(s.rpm);
            self.crank_angle_rad.push(s.crank_angle_rad);
            // Zipped, not indexed: a sample before `start` (no series yet) is not kept
            // rather than a panic.
            let series = self
                .transmitted_m_s2
                .iter_mut()
                .zip(&mut self.bottom_force_n);
            for ((a, f), m) in series.zip(s.mounts) {
                a.push(m.transmitted_acceleration_m_s2);
                f.push(m.bottom_force_n);
            }
            self.engine_m_s2.push(engine);
        }
        Ok(())
    }

    fn contact(&mut self, e: &ContactEvent) -> Result<()> {
        if let Some((_, m)) = self.snubbers.iter_mut().find(|(i, _)| *i == e.mount) {
            match e.side {
                ContactSide::Compression => m.compression.add(e),
                ContactSide::Rebound => m.rebound.add(e),
            }
        }
        Ok(())
    }

    fn energy(&mut self, balance: &EnergyBalance) -> Result<()> {
        self.energy = Some(*balance);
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

    fn contact(&mut self, e: &ContactEvent) -> Result<()> {
        self.0.borrow_mut().contact(e)
    }

    fn energy(&mut self, balance: &EnergyBalance) -> Result<()> {
        self.0.borrow_mut().energy(balance)
    }

    fn finish(&mut self, outcome: &RunOutcome) -> Result<()> {
        self.0.borrow_mut().finish(outcome)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::{BodySample, MountSample};

    /// The running sums give the two-pass statistics of the kept series: the RMS and the
    /// peak bit for bit (same additions in the same order), the dynamic force RMS about the
    /// mean to rounding, with a preload 10^6 times the dynamic force.
    #[test]
    fn running_sums_equal_the_two_pass_statistics() {
        let info = RunInfo {
            scene_path: String::new(),
            scene_text: String::new(),
            mount_names: vec!["a".into(), "b".into()],
            rotor_names: vec![],
            receiver_is_body: false,
            mount_snubbers: vec![false; 2],
            chains: vec![],
            record_rate_hz: 1e4,
            duration_s: 1.0,
            version: String::new(),
        };
        let mut kept = MetricsRecorder::new(0.2, vec![]);
        let mut flat = MetricsRecorder::summary_only(0.2, vec![]);
        kept.start(&info).expect("start");
        flat.start(&info).expect("start");
        for k in 0..10_000 {
            let t = k as f64 * 1e-4;
            let w = std::f64::consts::TAU * 50.0;
            let mounts = [
                MountSample {
                    transmitted_acceleration_m_s2: 0.3 * (w * t).sin() + 0.01 * (7.0 * w * t).cos(),
                    bottom_force_n: 2.0e6 + 1.5 * (w * t).cos(),
                    snubber_force_n: None,
                },
                MountSample {
                    transmitted_acceleration_m_s2: -0.2 * (3.0 * w * t).sin(),
                    bottom_force_n: 900.0 - 0.25 * (2.0 * w * t).sin(),
                    snubber_force_n: None,
                },
            ];
            let engine = BodySample {
                linear_acceleration_m_s2: [(w * t).sin(), 0.5, -(w * t).cos()],
                ..Default::default()
            };
            let sample = Sample {
                time_s: t,
                crank_angle_rad: 0.0,
                rpm: 3000.0,
                engine,
                receiver: None,
                mounts: &mounts,
                rotor_forces_n: &[],
                node_displacements_m: &[],
            };
            kept.record(&sample).expect("record");
            flat.record(&sample).expect("record");
        }
        assert!(flat.times_s.is_empty() && flat.transmitted_m_s2.iter().all(Vec::is_empty));
        let a = flat.summary();
        assert_eq!(a, kept.summary());
        // 0.2 s to the end: 8000 samples, 40 periods of 50 Hz.
        assert_eq!(a.samples, 8_000);
        assert_eq!(a.window_s, [kept.times_s[0], kept.times_s[7_999]]);
        for (i, m) in a.mounts.iter().enumerate() {
            let x = &kept.transmitted_m_s2[i];
            assert_eq!(m.transmitted_rms_m_s2, rms(x));
            assert_eq!(
                m.transmitted_peak_m_s2,
                x.iter().fold(0.0_f64, |p, v| p.max(v.abs()))
            );
            let f = &kept.bottom_force_n[i];
            let mean = f.iter().sum::<f64>() / f.len() as f64;
            let two_pass = rms(&f.iter().map(|v| v - mean).collect::<Vec<_>>());
            assert!(
                (m.bottom_force_rms_n / two_pass - 1.0).abs() < 1e-9,
                "{} against {two_pass}",
                m.bottom_force_rms_n
            );
        }
        assert_eq!(a.engine_rms_m_s2, rms(&kept.engine_m_s2));
        // The closed forms over whole periods: 1.5 / sqrt 2 and 0.25 / sqrt 2.
        assert!((a.mounts[0].bottom_force_rms_n - 1.5 / 2f64.sqrt()).abs() < 1e-9);
        assert!((a.mounts[1].bottom_force_rms_n - 0.25 / 2f64.sqrt()).abs() < 1e-9);
    }
}
