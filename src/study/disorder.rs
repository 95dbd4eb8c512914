//! An ensemble of randomly perturbed mounts, the workflow behind `mountsim disorder`: per
//! frequency the percentiles and means of the samples' transmissibility and the localisation
//! factor, beside the periodic mount's transmissibility and attenuation ([`crate::disorder`]
//! holds the physics), with what it cost to compute.

use std::fmt;
use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use super::text::mount_description;
use crate::disorder::{
    ensemble, Disorder, DisorderError, Ensemble, EnsembleParameters, EnsemblePoint, FrequencyGrid,
};
use crate::mount::Mount;
use crate::tmm::{stop_bands, Damping};

/// An ensemble's report.
#[derive(Debug, Serialize)]
pub struct DisorderReport {
    /// The mount's name.
    pub mount: String,
    /// The file it was read from.
    pub file: String,
    /// Cells per sample.
    pub cells: usize,
    /// Standard deviation of the relative deviations.
    pub sigma: f64,
    /// "normal" or "uniform".
    pub distribution: String,
    /// The generator's seed.
    pub seed: u64,
    /// Samples.
    pub samples: usize,
    /// The damping model.
    pub damping: String,
    /// Cells in the localisation chain (samples times cells).
    pub chain_cells: u64,
    /// Batches of the localisation factor's standard error.
    pub batches: usize,
    /// Wall time of the ensemble, s.
    pub wall_time_s: f64,
    /// Threads it ran on.
    pub threads: usize,
    /// One point per frequency.
    pub points: Vec<EnsemblePoint>,
    /// The mount's one-line description ([`mount_description`]), for the table.
    #[serde(skip)]
    pub description: String,
}

impl DisorderReport {
    /// The ensemble of `mount` (read from `path`) under `disorder` over `grid`, its wall time
    /// measured; `progress` is called with the frequencies done since its last call.
    pub fn compute(
        path: &Path,
        mount: &Mount,
        disorder: &Disorder,
        grid: &FrequencyGrid,
        parameters: &EnsembleParameters,
        progress: Option<&(dyn Fn(usize) + Sync)>,
    ) -> Result<DisorderReport, DisorderError> {
        let started = Instant::now();
        let result = ensemble(mount, disorder, grid, parameters, progress);
        let wall_time_s = started.elapsed().as_secs_f64();
        let Ensemble {
            points,
            samples,
            cells,
            chain_cells,
            batches,
        } = result?;
        Ok(DisorderReport {
            mount: mount.name().to_string(),
            file: path.display().to_string(),
            cells,
            sigma: disorder.sigma(),
            distribution: disorder.distribution().name().to_string(),
            seed: disorder.seed(),
            samples,
            damping: crate::study::damping_description(mount, parameters.damping),
            chain_cells,
            batches,
            wall_time_s,
            threads: rayon::current_num_threads(),
            points,
            description: mount_description(mount),
        })
    }

    /// The figure's title.
    pub fn title(&self) -> String {
        format!(
            "{}: {} cells, sigma {} ({}), {} samples",
            self.mount, self.cells, self.sigma, self.distribution, self.samples
        )
    }
}

impl DisorderReport {
    /// The table `mountsim disorder` prints: the mount, the ensemble, then about 40 rows of
    /// the percentiles, the localisation factor and the periodic mount's attenuation.
    pub fn table(&self) -> impl fmt::Display + '_ {
        fmt::from_fn(move |f| {
            writeln!(f, "{}", self.description)?;
            writeln!(
                f,
                "disorder: sigma {} ({}), seed {}, {} samples of {} cells; every cell segment's length, diameter and modulus perturbed",
                self.sigma,
                match self.distribution.as_str() {
                    "normal" => "normal, truncated at +-3 sigma",
                    _ => "uniform on +-sqrt(3) sigma",
                },
                self.seed,
                self.samples,
                self.cells
            )?;
            writeln!(f, "damping: {}", self.damping)?;
            writeln!(
                f,
                "localisation chain: {} cells, standard error from {} batch means; wall time {:.2} s on {} threads",
                self.chain_cells, self.batches, self.wall_time_s, self.threads
            )?;
            writeln!(
                f,
                "{:>10} {:>11} {:>9} {:>9} {:>9} {:>9} {:>11} {:>11} {:>9} {:>11}",
                "f Hz",
                "periodic dB",
                "mean dB",
                "p5 dB",
                "median dB",
                "p95 dB",
                "mean|TR| dB",
                "gamma Np",
                "+- Np",
                "alpha Np"
            )?;
            for i in decimated(self.points.len()) {
                let p = &self.points[i];
                writeln!(
                    f,
                    "{:>10.2} {:>11.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>11.3} {:>11.4e} {:>9.1e} {:>11.4e}",
                    p.frequency_hz,
                    p.periodic_db,
                    p.mean_db,
                    p.p5_db,
                    p.median_db,
                    p.p95_db,
                    p.mean_magnitude_db,
                    p.localisation_np,
                    p.localisation_error_np,
                    p.periodic_alpha_np
                )?;
            }
            Ok(())
        })
    }

    /// Every point as CSV.
    pub fn csv(&self) -> impl fmt::Display + '_ {
        fmt::from_fn(move |f| {
            writeln!(
                f,
                "frequency_hz,periodic_db,mean_db,mean_magnitude_db,p5_db,median_db,p95_db,min_db,max_db,localisation_np,localisation_error_np,periodic_alpha_np,periodic_beta_rad"
            )?;
            for p in &self.points {
                writeln!(
                    f,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    p.frequency_hz,
                    p.periodic_db,
                    p.mean_db,
                    p.mean_magnitude_db,
                    p.p5_db,
                    p.median_db,
                    p.p95_db,
                    p.min_db,
                    p.max_db,
                    p.localisation_np,
                    p.localisation_error_np,
                    p.periodic_alpha_np,
                    p.periodic_beta_rad
                )?;
            }
            Ok(())
        })
    }
}

/// The table rows printed: about 40, evenly spaced, the last frequency included.
fn decimated(n: usize) -> Vec<usize> {
    let step = n.div_ceil(40).max(1);
    let mut rows: Vec<usize> = (0..n).step_by(step).collect();
    if rows.last() != Some(&(n - 1)) {
        rows.push(n - 1);
    }
    rows
}

/// The stop bands of `mount`'s undamped cell between `f_lo_hz` and `f_hi_hz`, shaded in the
/// figure, Hz.
pub fn stop_bands_hz(mount: &Mount, f_lo_hz: f64, f_hi_hz: f64) -> Vec<(f64, f64)> {
    stop_bands(&mount.continuum_cell(Damping::None), f_lo_hz, f_hi_hz)
        .iter()
        .map(|b| (b.lower_hz, b.upper_hz))
        .collect()
}
