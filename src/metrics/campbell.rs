//! The Campbell map of a run: short-time spectra of each mount's transmitted acceleration,
//! and of all mounts together, against crank speed (docs/physics.md, "Campbell diagram").
//!
//! Frames of `frame_samples` samples, Hann-weighted ([`super::hann_window`]), start every
//! `hop_samples`; each is zero-padded to `padding` times its length before the FFT, which
//! interpolates the spectrum between the frame's own bins (so a tone's peak is read
//! without the Hann window's up to 1.4 dB scalloping loss) without changing its resolution,
//! a noise bandwidth of `1.5 / frame length`. A cell holds the RMS a tone at that frequency
//! would have, `sqrt 2 |X_k| / sum w`, as a level in dB re 1e-6 m/s^2; the "all mounts" map
//! is the RMS over the mounts of those RMS values ([`super::rms_over_mounts`]). A frame's
//! speed is the crank speed at its centre.

use num_complex::Complex64;
use rustfft::FftPlanner;
use serde::Serialize;

use super::{acceleration_level_db, hann_window, rms_over_mounts, MetricsRecorder};

/// How the spectra were taken.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct CampbellSettings {
    /// Samples per frame.
    pub frame_samples: usize,
    /// Samples between frame starts.
    pub hop_samples: usize,
    /// Zero-padding factor of the FFT.
    pub padding: usize,
    /// The highest frequency kept, Hz.
    pub f_max_hz: f64,
}

/// The map: levels per frame and frequency.
#[derive(Debug, Clone, Serialize)]
pub struct CampbellMap {
    /// The settings.
    pub settings: CampbellSettings,
    /// Frame length, s.
    pub frame_s: f64,
    /// Overlap of successive frames, fraction.
    pub overlap: f64,
    /// Spacing of the frequencies of the (zero-padded) spectrum, Hz.
    pub bin_spacing_hz: f64,
    /// Noise bandwidth of the Hann frame, Hz (the resolution).
    pub resolution_hz: f64,
    /// Frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Each frame's centre time, s.
    pub times_s: Vec<f64>,
    /// Each frame's crank speed, rpm.
    pub rpm: Vec<f64>,
    /// Mount names, then "all mounts".
    pub names: Vec<String>,
    /// Levels `[map][frame][frequency]`, dB re 1e-6 m/s^2, in the order of `names`.
    pub levels_db: Vec<Vec<Vec<f64>>>,
}

impl CampbellMap {
    /// The level of map `map` in frame `frame` at `frequency_hz` (the nearest frequency).
    pub fn level_at(&self, map: usize, frame: usize, frequency_hz: f64) -> Option<f64> {
        let k = (frequency_hz / self.bin_spacing_hz).round() as usize;
        self.levels_db.get(map)?.get(frame)?.get(k).copied()
    }
}

/// The Campbell map of the window's samples (`m` keeps them), with `names` the mounts'.
pub fn campbell(m: &MetricsRecorder, names: &[String], settings: CampbellSettings) -> CampbellMap {
    let n = settings.frame_samples.max(2);
    let hop = settings.hop_samples.max(1);
    let padded = n * settings.padding.max(1);
    let dt = if m.times_s.len() > 1 {
        m.times_s[1] - m.times_s[0]
    } else {
        1.0
    };
    let spacing = 1.0 / (padded as f64 * dt);
    let bins = ((settings.f_max_hz / spacing).floor() as usize + 1).min(padded / 2 + 1);
    let window = hann_window(n);
    let sum_w: f64 = window.iter().sum();
    let fft = FftPlanner::new().plan_fft_forward(padded);
    let mut buffer = vec![Complex64::new(0.0, 0.0); padded];
    let frames = if m.times_s.len() >= n {
        (m.times_s.len() - n) / hop + 1
    } else {
        0
    };
    let mounts = m.transmitted_m_s2.len();
    let mut rms: Vec<Vec<Vec<f64>>> = vec![Vec::with_capacity(frames); mounts];
    let (mut times, mut rpm) = (Vec::new(), Vec::new());
    for f in 0..frames {
        let start = f * hop;
        let centre = start + n / 2;
        times.push(m.times_s[centre]);
        rpm.push(m.rpm[centre]);
        for (i, a) in m.transmitted_m_s2.iter().enumerate() {
            for (j, b) in buffer.iter_mut().enumerate() {
                *b = if j < n {
                    Complex64::new(a[start + j] * window[j], 0.0)
                } else {
                    Complex64::new(0.0, 0.0)
                };
            }
            fft.process(&mut buffer);
            rms[i].push(
                buffer[..bins]
                    .iter()
                    .map(|x| std::f64::consts::SQRT_2 * x.norm() / sum_w)
                    .collect(),
            );
        }
    }
    let all: Vec<Vec<f64>> = (0..frames)
        .map(|f| {
            (0..bins)
                .map(|k| rms_over_mounts(rms.iter().map(|r| r[f][k] * r[f][k])))
                .collect()
        })
        .collect();
    let to_db = |r: &Vec<Vec<f64>>| -> Vec<Vec<f64>> {
        r.iter()
            .map(|row| row.iter().map(|v| acceleration_level_db(*v)).collect())
            .collect()
    };
    let mut levels: Vec<Vec<Vec<f64>>> = rms.iter().map(to_db).collect();
    levels.push(to_db(&all));
    let mut all_names = names.to_vec();
    all_names.push("all mounts".into());
    CampbellMap {
        settings,
        frame_s: n as f64 * dt,
        overlap: 1.0 - hop as f64 / n as f64,
        bin_spacing_hz: spacing,
        resolution_hz: 1.5 / (n as f64 * dt),
        frequencies_hz: (0..bins).map(|k| k as f64 * spacing).collect(),
        times_s: times,
        rpm,
        names: all_names,
        levels_db: levels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A steady tone reads its RMS at its frequency, between bins of the frame too.
    #[test]
    fn a_tone_reads_its_rms() {
        let mut m = MetricsRecorder {
            transmitted_m_s2: vec![Vec::new()],
            ..Default::default()
        };
        let f0 = 123.4;
        for k in 0..10_000 {
            let t = k as f64 * 1e-4;
            m.times_s.push(t);
            m.rpm.push(3000.0);
            m.crank_angle_rad.push(0.0);
            m.transmitted_m_s2[0].push(2.0 * (std::f64::consts::TAU * f0 * t).cos());
        }
        let settings = CampbellSettings {
            frame_samples: 1024,
            hop_samples: 256,
            padding: 8,
            f_max_hz: 500.0,
        };
        let map = campbell(&m, &["a".into()], settings);
        let want = acceleration_level_db(2.0 / std::f64::consts::SQRT_2);
        for frame in 0..map.times_s.len() {
            let got = map.level_at(0, frame, f0).expect("in range");
            assert!((got - want).abs() < 0.05, "{got} against {want}");
        }
    }
}
