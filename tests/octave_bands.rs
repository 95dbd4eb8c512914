//! Octave and one-third-octave bands (docs/physics.md, section 5) against the formulas and
//! the tabulated values of IEC 61260-1 (base 10), and the band mean squares of a record
//! against its time-domain mean square (Parseval: each bin counted once).

use mountsim::metrics::bands::{
    band_mean_squares, bands_within, mean_square_spectrum, octave_ratio, spectrum_top_hz,
};
use mountsim::metrics::{BandFraction, FrequencyBand};
use rand::{Rng, SeedableRng};

/// `value` rounded to 5 significant digits, as the standard's tables give them.
fn five_digits(value: f64) -> f64 {
    let scale = 10f64.powf(value.log10().floor() - 4.0);
    (value / scale).round() * scale
}

#[test]
fn mid_band_frequencies_and_edges_follow_the_standard() {
    let g = 10f64.powf(3.0 / 10.0);
    assert_eq!(octave_ratio(), g);
    // The exact mid-band frequencies of IEC 61260-1 Annex E (5 significant digits), with the
    // nominal frequencies that label them.
    let octaves = [
        (-6, 16.0, 15.849),
        (-5, 31.5, 31.623),
        (-4, 63.0, 63.096),
        (-3, 125.0, 125.89),
        (-2, 250.0, 251.19),
        (-1, 500.0, 501.19),
        (0, 1000.0, 1000.0),
        (1, 2000.0, 1995.3),
        (2, 4000.0, 3981.1),
        (3, 8000.0, 7943.3),
        (4, 16000.0, 15849.0),
    ];
    for (x, nominal, exact) in octaves {
        let band = FrequencyBand::new(BandFraction::Octave, x);
        assert_eq!(band.nominal_hz, nominal, "octave {x}");
        assert!(
            (five_digits(band.mid_hz) - exact).abs() < 1e-9 * exact,
            "octave {x}: {band:?}"
        );
        // f_m = 1000 G^(x/b), edges f_m G^(-+1/(2b)).
        let mid = 1000.0 * g.powf(f64::from(x));
        assert!((band.mid_hz - mid).abs() < 1e-12 * mid);
        assert!((band.lower_hz - mid * g.powf(-0.5)).abs() < 1e-12 * mid);
        assert!((band.upper_hz - mid * g.powf(0.5)).abs() < 1e-12 * mid);
    }
    let thirds = [
        (-19, 12.5, 12.589),
        (-18, 16.0, 15.849),
        (-17, 20.0, 19.953),
        (-16, 25.0, 25.119),
        (-15, 31.5, 31.623),
        (-14, 40.0, 39.811),
        (-13, 50.0, 50.119),
        (-12, 63.0, 63.096),
        (-11, 80.0, 79.433),
        (-10, 100.0, 100.0),
        (-9, 125.0, 125.89),
        (-8, 160.0, 158.49),
        (-7, 200.0, 199.53),
        (-6, 250.0, 251.19),
        (-5, 315.0, 316.23),
        (-4, 400.0, 398.11),
        (-3, 500.0, 501.19),
        (-2, 630.0, 630.96),
        (-1, 800.0, 794.33),
        (0, 1000.0, 1000.0),
        (1, 1250.0, 1258.9),
        (2, 1600.0, 1584.9),
        (3, 2000.0, 1995.3),
        (4, 2500.0, 2511.9),
        (5, 3150.0, 3162.3),
        (6, 4000.0, 3981.1),
        (10, 10000.0, 10000.0),
    ];
    for (x, nominal, exact) in thirds {
        let band = FrequencyBand::new(BandFraction::ThirdOctave, x);
        assert_eq!(band.nominal_hz, nominal, "third octave {x}");
        assert!(
            (five_digits(band.mid_hz) - exact).abs() < 1e-9 * exact,
            "third {x}: {band:?}"
        );
        let mid = 1000.0 * g.powf(f64::from(x) / 3.0);
        assert!((band.lower_hz - mid * g.powf(-1.0 / 6.0)).abs() < 1e-12 * mid);
        assert!((band.upper_hz - mid * g.powf(1.0 / 6.0)).abs() < 1e-12 * mid);
    }
    // The 1 kHz bands' edges as usually quoted: 707.95 - 1412.5 Hz and 891.25 - 1122.0 Hz.
    let octave = FrequencyBand::new(BandFraction::Octave, 0);
    assert_eq!(
        (five_digits(octave.lower_hz), five_digits(octave.upper_hz)),
        (707.95, 1412.5)
    );
    let third = FrequencyBand::new(BandFraction::ThirdOctave, 0);
    assert_eq!(
        (five_digits(third.lower_hz), five_digits(third.upper_hz)),
        (891.25, 1122.0)
    );
    // Contiguous: each band's upper edge is the next one's lower edge, the same number; three
    // one-third octaves make one octave.
    for fraction in [BandFraction::Octave, BandFraction::ThirdOctave] {
        let bands = bands_within(fraction, 11.0, 20_000.0);
        assert_eq!(
            bands[0].lower_hz,
            FrequencyBand::new(fraction, bands[0].index).lower_hz
        );
        assert!(
            bands[0].lower_hz >= 11.0 && bands[0].lower_hz < 11.3,
            "{:?}",
            bands[0]
        );
        for pair in bands.windows(2) {
            assert_eq!(pair[0].upper_hz, pair[1].lower_hz);
            assert_eq!(pair[1].index, pair[0].index + 1);
        }
        assert!(bands.last().expect("bands").upper_hz <= 20_000.0);
    }
    let octave = FrequencyBand::new(BandFraction::Octave, -2);
    assert_eq!(
        octave.lower_hz,
        FrequencyBand::new(BandFraction::ThirdOctave, -7).lower_hz
    );
    assert_eq!(
        octave.upper_hz,
        FrequencyBand::new(BandFraction::ThirdOctave, -5).upper_hz
    );
}

/// A record of harmonics on every bin between the outer band edges, with random amplitudes
/// and phases: its time-domain mean square `sum A_k^2 / 2` must equal the sum of the band
/// mean squares (each bin counted once, including those that straddle an inner edge), and
/// each band must hold the bins inside it plus its share of the two it straddles.
#[test]
fn band_mean_squares_add_up_to_the_record_mean_square() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(61260);
    let n = 4000;
    let dt = 1.0 / 4000.0; // 1 s: bins 1 Hz apart, up to 2000 Hz
    let bin_width_hz = 1.0 / (n as f64 * dt);
    for fraction in [BandFraction::Octave, BandFraction::ThirdOctave] {
        let top = spectrum_top_hz(n / 2 + 1, bin_width_hz);
        let bands = bands_within(fraction, 11.0, top);
        let lowest = bands[0].lower_hz;
        let highest = bands.last().expect("bands").upper_hz;
        // Every bin whose interval [k - 1/2, k + 1/2) Hz lies inside [lowest, highest).
        let bins: Vec<usize> = (1..n / 2)
            .filter(|&k| k as f64 - 0.5 >= lowest && k as f64 + 0.5 <= highest)
            .collect();
        let amplitudes: Vec<(usize, f64, f64)> = bins
            .iter()
            .map(|&k| {
                (
                    k,
                    rng.random_range(0.1..2.0),
                    rng.random_range(0.0..std::f64::consts::TAU),
                )
            })
            .collect();
        let values: Vec<f64> = (0..n)
            .map(|j| {
                let t = j as f64 * dt;
                amplitudes
                    .iter()
                    .map(|&(k, a, phi)| a * (std::f64::consts::TAU * k as f64 * t + phi).cos())
                    .sum()
            })
            .collect();
        let time_mean_square = values.iter().map(|v| v * v).sum::<f64>() / n as f64;
        let harmonic_sum: f64 = amplitudes.iter().map(|&(_, a, _)| 0.5 * a * a).sum();
        assert!((time_mean_square / harmonic_sum - 1.0).abs() < 1e-12);

        let spectrum = mean_square_spectrum(&values);
        assert!((spectrum.iter().sum::<f64>() / time_mean_square - 1.0).abs() < 1e-12);
        let per_band = band_mean_squares(&spectrum, bin_width_hz, &bands);
        let total: f64 = per_band.iter().sum();
        let parseval_error = (total / time_mean_square - 1.0).abs();
        assert!(parseval_error < 1e-12, "{fraction:?}: {parseval_error:e}");
        eprintln!(
            "{fraction:?}: {} bands, {} bins, sum of bands against the record's mean square: {parseval_error:.1e}",
            bands.len(),
            bins.len()
        );

        // Each band: the harmonics inside, and the straddling ones in proportion.
        for (band, got) in bands.iter().zip(&per_band) {
            let want: f64 = amplitudes
                .iter()
                .map(|&(k, a, _)| {
                    let lo = k as f64 - 0.5;
                    let hi = k as f64 + 0.5;
                    let share = (hi.min(band.upper_hz) - lo.max(band.lower_hz)).clamp(0.0, 1.0);
                    0.5 * a * a * share
                })
                .sum();
            assert!(
                (got - want).abs() < 1e-12 * harmonic_sum,
                "{band:?}: {got} against {want}"
            );
        }
    }
}
