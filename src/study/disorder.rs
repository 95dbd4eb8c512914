//! An ensemble of randomly perturbed mounts, the workflow behind `mountsim disorder`: per
//! frequency the percentiles and means of the samples' transmissibility and the localisation
//! factor, beside the periodic mount's transmissibility and attenuation ([`crate::disorder`]
//! holds the physics), with what it cost to compute.

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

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

/// The stop bands of `mount`'s undamped cell between `f_lo_hz` and `f_hi_hz`, shaded in the
/// figure, Hz.
pub fn stop_bands_hz(mount: &Mount, f_lo_hz: f64, f_hi_hz: f64) -> Vec<(f64, f64)> {
    stop_bands(&mount.continuum_cell(Damping::None), f_lo_hz, f_hi_hz)
        .iter()
        .map(|b| (b.lower_hz, b.upper_hz))
        .collect()
}
