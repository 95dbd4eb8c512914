//! Octave and one-third-octave bands as IEC 61260-1 defines them (base 10), and the band
//! mean squares of a sampled record (docs/physics.md, section 5).
//!
//! # Bands
//!
//! With the octave ratio `G = 10^(3/10)` and the bandwidth designator `b` (1 for octaves, 3
//! for one-third octaves, both odd), band `x` has the exact mid-band frequency
//! `f_m = 1000 Hz * G^(x / b)` and the edges `f_1 = f_m G^(-1 / (2b))`,
//! `f_2 = f_m G^(+1 / (2b))`. So the upper edge of band `x` is the lower edge of band `x + 1`;
//! both are computed from one expression, `1000 G^((x + 1/2) / b)`, so that neighbouring bands
//! share the same floating-point edge. The nominal frequency that labels a band (16, 31.5,
//! 63 ... Hz) is the ISO 266 preferred number of the R10 series closest to `f_m`.
//!
//! # Each bin counts once
//!
//! The one-sided mean-square spectrum of `N` samples at step `dt` has bins `k = 0 ... N/2`
//! at `k df`, `df = 1 / (N dt)`, whose values add up to the record's mean square (Parseval,
//! rectangular window). Bin `k >= 1` stands for the frequencies `[(k - 1/2) df, (k + 1/2) df)`,
//! its mean square spread evenly over them; the bins tile `[df / 2, (k_last + 1/2) df)`.
//! A band receives from each bin the fraction of that interval which lies between its edges.
//! A bin that straddles an edge is thus shared in proportion, and over contiguous bands
//! every bin's mean square is counted exactly once. The DC bin (the record's mean) belongs
//! to no band.

use serde::Serialize;

/// The octave ratio of IEC 61260-1 in base 10, `G = 10^(3/10)`.
pub fn octave_ratio() -> f64 {
    10f64.powf(0.3)
}

/// The reference frequency of the band series, Hz.
pub const REFERENCE_FREQUENCY_HZ: f64 = 1000.0;

/// The bandwidth of a band series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BandFraction {
    /// Octave bands, `b = 1`.
    Octave,
    /// One-third-octave bands, `b = 3`.
    ThirdOctave,
}

impl BandFraction {
    /// The bandwidth designator `b`.
    pub fn designator(self) -> i32 {
        match self {
            BandFraction::Octave => 1,
            BandFraction::ThirdOctave => 3,
        }
    }
}

/// One band of a series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FrequencyBand {
    /// The band number `x` (0 is the 1 kHz band).
    pub index: i32,
    /// The nominal mid-band frequency that labels it, Hz (ISO 266, R10 series).
    pub nominal_hz: f64,
    /// The exact mid-band frequency `1000 G^(x / b)`, Hz.
    pub mid_hz: f64,
    /// The lower edge `f_m G^(-1 / (2b))`, Hz.
    pub lower_hz: f64,
    /// The upper edge `f_m G^(1 / (2b))`, Hz.
    pub upper_hz: f64,
}

/// The R10 preferred numbers of ISO 266 in one decade, times 100 (so that scaling them by a
/// power of ten is one correctly rounded operation).
const R10_CENTI: [f64; 10] = [
    100.0, 125.0, 160.0, 200.0, 250.0, 315.0, 400.0, 500.0, 630.0, 800.0,
];

impl FrequencyBand {
    /// Band `index` of the series `fraction`.
    pub fn new(fraction: BandFraction, index: i32) -> Self {
        let b = f64::from(fraction.designator());
        let g = octave_ratio();
        let x = f64::from(index);
        let edge = |half_steps: f64| REFERENCE_FREQUENCY_HZ * g.powf((x + half_steps) / b);
        // One third of an octave is a tenth of a decade: band x of the one-third-octave
        // series is R10 number (x mod 10) of its decade; an octave is three of them.
        let tenth = index * (3 / fraction.designator());
        let decade = tenth.div_euclid(10);
        let centi = R10_CENTI[tenth.rem_euclid(10) as usize];
        let power = decade + 1; // 1000 Hz is 100 (centi) times 10^1
        let nominal = if power >= 0 {
            centi * 10f64.powi(power)
        } else {
            centi / 10f64.powi(-power)
        };
        FrequencyBand {
            index,
            nominal_hz: nominal,
            mid_hz: edge(0.0),
            lower_hz: edge(-0.5),
            upper_hz: edge(0.5),
        }
    }
}

/// Every band of the series that lies whole between `lowest_hz` and `highest_hz`, ascending.
pub fn bands_within(fraction: BandFraction, lowest_hz: f64, highest_hz: f64) -> Vec<FrequencyBand> {
    if !(lowest_hz > 0.0 && highest_hz > lowest_hz) {
        return Vec::new();
    }
    let b = f64::from(fraction.designator());
    let g = octave_ratio();
    // The first band whose lower edge is at or above lowest_hz, give or take rounding; the
    // check below settles it.
    let first = ((lowest_hz / REFERENCE_FREQUENCY_HZ).log(g) * b + 0.5).floor() as i32 - 1;
    (first..)
        .map(|x| FrequencyBand::new(fraction, x))
        .skip_while(|band| band.lower_hz < lowest_hz)
        .take_while(|band| band.upper_hz <= highest_hz)
        .collect()
}

/// The one-sided mean-square spectrum of `values` (rectangular window): bin `k` at
/// `k / (N dt)` Hz holds `|X_k|^2 / N^2` for `k = 0` and, for an even `N`, `k = N / 2`, and
/// `2 |X_k|^2 / N^2` in between, so that the bins add up to `mean(x^2)` (Parseval).
pub fn mean_square_spectrum(values: &[f64]) -> Vec<f64> {
    let n = values.len();
    if n == 0 {
        return Vec::new();
    }
    let mut buffer: Vec<num_complex::Complex64> = values
        .iter()
        .map(|&x| num_complex::Complex64::new(x, 0.0))
        .collect();
    rustfft::FftPlanner::new()
        .plan_fft_forward(n)
        .process(&mut buffer);
    let scale = 1.0 / (n as f64 * n as f64);
    (0..=n / 2)
        .map(|k| {
            let both_sides = k != 0 && 2 * k != n;
            buffer[k].norm_sqr() * scale * if both_sides { 2.0 } else { 1.0 }
        })
        .collect()
}

/// The highest frequency the bins of a spectrum with `bins` bins of `bin_width_hz` cover,
/// `(bins - 1/2) df` (see the module documentation).
pub fn spectrum_top_hz(bins: usize, bin_width_hz: f64) -> f64 {
    (bins as f64 - 0.5) * bin_width_hz
}

/// The mean square in each band of the one-sided mean-square `spectrum` with bins
/// `bin_width_hz` apart, each bin shared between bands in proportion to the overlap of its
/// interval with theirs (see the module documentation). A band beyond the bins gets only
/// the part they cover.
pub fn band_mean_squares(spectrum: &[f64], bin_width_hz: f64, bands: &[FrequencyBand]) -> Vec<f64> {
    bands
        .iter()
        .map(|band| {
            // Bins whose interval [(k - 1/2) df, (k + 1/2) df) meets [lower, upper).
            let first = ((band.lower_hz / bin_width_hz + 0.5).floor() as usize).max(1);
            let last = ((band.upper_hz / bin_width_hz + 0.5).floor() as usize)
                .min(spectrum.len().saturating_sub(1));
            (first..=last)
                .map(|k| {
                    let lo = (k as f64 - 0.5) * bin_width_hz;
                    let hi = (k as f64 + 0.5) * bin_width_hz;
                    let overlap = hi.min(band.upper_hz) - lo.max(band.lower_hz);
                    spectrum[k] * (overlap / bin_width_hz).clamp(0.0, 1.0)
                })
                .sum()
        })
        .collect()
}
