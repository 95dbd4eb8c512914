//! A run to listen to: one mount's transmitted acceleration as a mono WAV file.
//!
//! The signal is the whole run's transmitted acceleration of the chosen mount (along its
//! axis, as recorded), scaled so that its largest magnitude is full scale, and written as
//! 16-bit PCM (readable by every player and by Python's `wave` module). The rate is the
//! recording rate when that is a standard audio rate (8, 11.025, 16, 22.05, 32, 44.1, 48,
//! 96 kHz), else 48 kHz, reached by linear interpolation between the recorded samples. The
//! interpolator's response is `sinc^2(f / f_rec)`: at a 10 kHz recording rate it attenuates
//! the engine orders (up to 600 Hz, order 6 at 6000 rpm) by at most 1.2 %, and leaves their
//! images beside the multiples of 10 kHz more than 45 dB down.
//!
//! The scale is in the file: a `LIST`/`INFO` chunk after the samples whose `ICMT` comment
//! reads `full_scale_m_s2=G; mount=NAME; ...`, so that a sample value `s` (of 32767) is
//! `s / 32767 * G` m/s^2, and `ISFT` names mountsim. Readers that do not know the chunk
//! skip it.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use super::{Recorder, RunInfo, RunOutcome, Sample};
use crate::error::{Error, Result};

/// Audio rates a WAV file is usually written at, Hz.
pub const STANDARD_RATES_HZ: [u32; 8] = [8000, 11025, 16000, 22050, 32000, 44100, 48000, 96000];

/// The rate used when the recording rate is not a standard one, Hz.
pub const DEFAULT_RATE_HZ: u32 = 48000;

/// Full scale of 16-bit PCM.
const FULL_SCALE: f64 = i16::MAX as f64;

/// Collects one mount's transmitted acceleration and writes it as WAV at the end.
#[derive(Debug)]
pub struct WavRecorder {
    write_path: PathBuf,
    name: PathBuf,
    mount: usize,
    mount_name: String,
    record_rate_hz: f64,
    samples_m_s2: Vec<f64>,
    complete: bool,
    gain: Option<WavGain>,
}

/// What a written WAV file holds, for the report.
#[derive(Debug, Clone, PartialEq)]
pub struct WavGain {
    /// The acceleration at full scale (sample 32767), m/s^2.
    pub full_scale_m_s2: f64,
    /// The file's sample rate, Hz.
    pub rate_hz: u32,
    /// Samples written.
    pub frames: usize,
}

impl WavRecorder {
    /// A recorder of mount number `mount` (named `mount_name`) writing to `write_path`,
    /// named `name` in messages.
    pub fn create_named(write_path: &Path, name: &Path, mount: usize, mount_name: &str) -> Self {
        WavRecorder {
            write_path: write_path.to_path_buf(),
            name: name.to_path_buf(),
            mount,
            mount_name: mount_name.to_string(),
            record_rate_hz: 0.0,
            samples_m_s2: Vec::new(),
            complete: false,
            gain: None,
        }
    }

    /// Whether the file holds the whole run (written only when the run completed).
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    /// The scale and rate of the file written, once complete.
    pub fn gain(&self) -> Option<&WavGain> {
        self.gain.as_ref()
    }

    fn error(&self, reason: impl std::fmt::Display) -> Error {
        Error::Write {
            path: self.name.clone(),
            reason: reason.to_string(),
        }
    }
}

impl Recorder for WavRecorder {
    fn start(&mut self, info: &RunInfo) -> Result<()> {
        if self.mount >= info.mount_names.len() {
            return Err(self.error(format!(
                "the scene has no mount number {} (it has {})",
                self.mount + 1,
                info.mount_names.len()
            )));
        }
        self.record_rate_hz = info.record_rate_hz;
        self.samples_m_s2
            .reserve((info.duration_s * info.record_rate_hz).ceil() as usize + 1);
        Ok(())
    }

    fn record(&mut self, sample: &Sample<'_>) -> Result<()> {
        if let Some(m) = sample.mounts.get(self.mount) {
            self.samples_m_s2.push(m.transmitted_acceleration_m_s2);
        }
        Ok(())
    }

    fn finish(&mut self, outcome: &RunOutcome) -> Result<()> {
        if !matches!(outcome, RunOutcome::Completed { .. }) {
            return Ok(());
        }
        let rate_hz = audio_rate_hz(self.record_rate_hz);
        let audio = resample_linear(&self.samples_m_s2, self.record_rate_hz, rate_hz as f64);
        let peak = audio.iter().fold(0.0f64, |p, a| p.max(a.abs()));
        if !peak.is_finite() {
            return Err(self.error("the transmitted acceleration is not finite"));
        }
        // A silent run keeps a unit scale (all samples zero).
        let full_scale_m_s2 = if peak > 0.0 { peak } else { 1.0 };
        let comment = format!(
            "full_scale_m_s2={full_scale_m_s2:e}; mount={}; quantity=transmitted acceleration along the mount axis; sample s of {} is s / {} * full_scale_m_s2 m/s^2; recorded at {} Hz{}",
            self.mount_name,
            i16::MAX,
            i16::MAX,
            self.record_rate_hz,
            if (rate_hz as f64 - self.record_rate_hz).abs() > 1e-9 {
                format!(", resampled to {rate_hz} Hz by linear interpolation")
            } else {
                String::new()
            }
        );
        let bytes =
            wav_bytes(&audio, full_scale_m_s2, rate_hz, &comment).map_err(|e| self.error(e))?;
        std::fs::write(&self.write_path, bytes).map_err(|e| self.error(e.to_string()))?;
        self.gain = Some(WavGain {
            full_scale_m_s2,
            rate_hz,
            frames: audio.len(),
        });
        self.complete = true;
        Ok(())
    }
}

/// The estimated size of the WAV file of a run of `duration_s` recorded at
/// `record_rate_hz`, bytes: 2 per frame at [`audio_rate_hz`], the 44-byte header and the
/// INFO chunk (its comment is about 300 bytes). Within 1 % of the real size for runs of a
/// tenth of a second and more (tests/columnar.rs).
pub fn estimated_wav_bytes(duration_s: f64, record_rate_hz: f64) -> f64 {
    let frames = duration_s * audio_rate_hz(record_rate_hz) as f64;
    44.0 + 2.0 * frames + 400.0
}

/// The WAV rate for a recording rate: itself when standard, else [`DEFAULT_RATE_HZ`].
pub fn audio_rate_hz(record_rate_hz: f64) -> u32 {
    STANDARD_RATES_HZ
        .iter()
        .copied()
        .find(|r| (*r as f64 - record_rate_hz).abs() < 1e-9)
        .unwrap_or(DEFAULT_RATE_HZ)
}

/// `x` sampled at `from_hz`, linearly interpolated at `to_hz` over the same span (the last
/// output sample at or before the last input sample).
pub fn resample_linear(x: &[f64], from_hz: f64, to_hz: f64) -> Vec<f64> {
    if x.len() < 2 || (from_hz - to_hz).abs() < 1e-9 {
        return x.to_vec();
    }
    let span_s = (x.len() - 1) as f64 / from_hz;
    let n = (span_s * to_hz).floor() as usize + 1;
    (0..n)
        .map(|j| {
            let pos = j as f64 * from_hz / to_hz;
            let k = (pos.floor() as usize).min(x.len() - 2);
            let frac = pos - k as f64;
            x[k] + frac * (x[k + 1] - x[k])
        })
        .collect()
}

/// The file's bytes: mono 16-bit PCM of `audio / full_scale`, then a `LIST`/`INFO` chunk
/// with `comment` and the software's name, the RIFF size covering both.
fn wav_bytes(
    audio: &[f64],
    full_scale: f64,
    rate_hz: u32,
    comment: &str,
) -> std::result::Result<Vec<u8>, hound::Error> {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: rate_hz,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut bytes = Vec::new();
    {
        let mut writer = hound::WavWriter::new(Cursor::new(&mut bytes), spec)?;
        let mut samples = writer.get_i16_writer(audio.len() as u32);
        for a in audio {
            samples.write_sample((a / full_scale * FULL_SCALE).round() as i16);
        }
        samples.flush()?;
        writer.finalize()?;
    }
    append_info_chunk(
        &mut bytes,
        &[
            (*b"ICMT", comment),
            (*b"ISFT", &format!("mountsim {}", env!("CARGO_PKG_VERSION"))),
        ],
    );
    Ok(bytes)
}

/// Appends a RIFF `LIST` chunk of type `INFO` with the given text entries (each
/// NUL-terminated, padded to an even size) and updates the RIFF size in bytes 4..8.
fn append_info_chunk(bytes: &mut Vec<u8>, entries: &[([u8; 4], &str)]) {
    let mut list = b"INFO".to_vec();
    for (id, text) in entries {
        let mut data = text.as_bytes().to_vec();
        data.push(0);
        list.extend_from_slice(id);
        list.extend_from_slice(&(data.len() as u32).to_le_bytes());
        list.extend_from_slice(&data);
        if data.len() % 2 == 1 {
            list.push(0);
        }
    }
    if bytes.len() % 2 == 1 {
        bytes.push(0);
    }
    bytes.extend_from_slice(b"LIST");
    bytes.extend_from_slice(&(list.len() as u32).to_le_bytes());
    bytes.extend_from_slice(&list);
    let riff_size = (bytes.len() - 8) as u32;
    bytes[4..8].copy_from_slice(&riff_size.to_le_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Linear interpolation reproduces a straight line exactly, and keeps the span.
    #[test]
    fn resampling_a_line_is_exact() {
        let x: Vec<f64> = (0..101).map(|k| 0.5 + 2.0 * k as f64 / 10_000.0).collect();
        let y = resample_linear(&x, 10_000.0, 48_000.0);
        assert_eq!(y.len(), 481);
        for (j, v) in y.iter().enumerate() {
            let t = j as f64 / 48_000.0;
            assert!((v - (0.5 + 2.0 * t)).abs() < 1e-12, "{j}: {v}");
        }
    }

    /// The bytes are a valid RIFF file for hound's own reader, with the samples scaled to
    /// full scale and the INFO chunk accounted for in the RIFF size.
    #[test]
    fn the_file_reads_back() {
        let audio = [0.0, 0.5, -1.0, 0.25];
        let bytes = wav_bytes(&audio, 1.0, 48_000, "full_scale_m_s2=1e0").expect("wav");
        let riff = u32::from_le_bytes(bytes[4..8].try_into().expect("4 bytes")) as usize;
        assert_eq!(riff + 8, bytes.len());
        let mut reader = hound::WavReader::new(Cursor::new(&bytes)).expect("reader");
        let read: Vec<i16> = reader
            .samples::<i16>()
            .map(|s| s.expect("sample"))
            .collect();
        assert_eq!(read, vec![0, 16384, -32767, 8192]);
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("LIST"), "{text}");
        assert!(text.contains("INFOICMT"), "{text}");
        assert!(text.contains("full_scale_m_s2=1e0\0"), "{text}");
    }
}
