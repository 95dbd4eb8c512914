//! The band structure of a mount's cell: the propagation constant `mu = alpha + i beta` per
//! cell over a frequency grid and the stop bands with their edges (docs/physics.md, section
//! 1), for the continuum cell and, if asked, for the lumped chain's cell derived for an
//! `f_max` (section 3). `mountsim bands` prints it.

use std::path::Path;

use std::fmt;

use serde::Serialize;

use super::text::mount_description;

use crate::error::{Error, Result};
use crate::mount::{LumpedChain, LumpingRule, Mount, MountLumping, SegmentLumping};
use crate::plot::BandSeries;
use crate::tmm::{
    band_structure_into, stop_bands, Damping, PeriodicCell, PropagationConstant, StopBand,
};

/// One frequency of a band structure, as reported.
#[derive(Debug, Clone, Serialize)]
pub struct BandPoint {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Attenuation per cell, nepers.
    pub alpha: f64,
    /// Phase per cell, rad.
    pub beta: f64,
}

/// One stop band, as reported.
#[derive(Debug, Clone, Serialize)]
pub struct StopBandReport {
    /// Lower edge, Hz (undamped cell).
    pub lower_hz: f64,
    /// Upper edge, Hz (undamped cell).
    pub upper_hz: f64,
    /// Largest damped attenuation per cell over the band, nepers.
    pub max_alpha: f64,
    /// The band was already open at the range's lower end: `lower_hz` is not an edge.
    pub lower_open: bool,
    /// The band was still open at the range's upper end: `upper_hz` is not an edge.
    pub upper_open: bool,
}

/// The lumped chain's part of the report.
#[derive(Debug, Serialize)]
pub struct LumpedReport {
    /// The f_max the chain was derived for, Hz.
    pub f_max_hz: f64,
    /// Element counts per cell segment (a number, or "rigid").
    pub element_counts: Vec<String>,
    /// Node count of one cell's chain.
    pub nodes_per_cell: usize,
    /// The chain cell's propagation constant.
    pub points: Vec<BandPoint>,
    /// The chain cell's stop bands.
    pub stop_bands: Vec<StopBandReport>,
}

/// The whole report of `mountsim bands`.
#[derive(Debug, Serialize)]
pub struct BandsReport {
    /// The mount's name.
    pub mount: String,
    /// The file it was read from.
    pub file: String,
    /// The damping model of alpha and beta.
    pub damping: String,
    /// Length of one cell, m.
    pub cell_length_m: f64,
    /// The continuum cell's propagation constant.
    pub points: Vec<BandPoint>,
    /// The continuum cell's stop bands.
    pub stop_bands: Vec<StopBandReport>,
    /// The lumped chain, if asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lumped: Option<LumpedReport>,
    /// The mount's one-line description ([`mount_description`]), for the table.
    #[serde(skip)]
    pub description: String,
}

impl BandsReport {
    /// The band structure of `mount` (read from `path`) under `damping` at `frequencies_hz`,
    /// with its stop bands between `range_hz`, and the lumped chain's for `lumped_f_max_hz`
    /// (a chain that cannot be built is an error naming the file and the lumping field).
    pub fn compute(
        path: &Path,
        mount: &Mount,
        damping: Damping,
        frequencies_hz: &[f64],
        range_hz: (f64, f64),
        lumped_f_max_hz: Option<f64>,
    ) -> Result<BandsReport> {
        let (f_lo, f_hi) = range_hz;
        let continuum = mount.continuum_cell(damping);
        let (points, bands) = analyse(&continuum, frequencies_hz, f_lo, f_hi);
        let lumped = match lumped_f_max_hz {
            Some(f_max_hz) => {
                let lumping = MountLumping::automatic(mount, &LumpingRule::for_f_max(f_max_hz));
                let chain = LumpedChain::of_cell(mount, &lumping)
                    .map_err(|e| Error::field(path, e.field, e.reason))?;
                let (points, stop_bands) =
                    analyse(&chain.as_cell(damping), frequencies_hz, f_lo, f_hi);
                Some(LumpedReport {
                    f_max_hz,
                    element_counts: lumping.cell.iter().map(SegmentLumping::to_string).collect(),
                    nodes_per_cell: chain.node_masses_kg().len(),
                    points,
                    stop_bands,
                })
            }
            None => None,
        };
        Ok(BandsReport {
            mount: mount.name().to_string(),
            file: path.display().to_string(),
            damping: damping_description(mount, damping),
            cell_length_m: mount.cell().iter().map(|s| s.length_m).sum(),
            points,
            stop_bands: bands,
            lumped,
            description: mount_description(mount),
        })
    }

    /// The continuum's curve, then the lumped chain's, for the plot.
    pub fn series(&self) -> Vec<BandSeries> {
        let mut series = vec![band_series(
            format!("{} (continuum)", self.mount),
            &self.points,
            &self.stop_bands,
        )];
        if let Some(l) = &self.lumped {
            series.push(band_series(
                format!("lumped, f_max {} Hz", l.f_max_hz),
                &l.points,
                &l.stop_bands,
            ));
        }
        series
    }
}

/// The damping model of a report on `mount` ([`Damping::describe`]), saying that its
/// viscoelastic materials follow their own law whatever the model.
pub fn damping_description(mount: &Mount, damping: Damping) -> String {
    if mount.segments().any(|s| s.material.is_viscoelastic()) {
        format!(
            "{}; viscoelastic materials follow their own E*(omega) (E'(omega) without loss under none)",
            damping.describe()
        )
    } else {
        damping.describe()
    }
}

fn analyse(
    cell: &impl PeriodicCell,
    grid: &[f64],
    f_lo: f64,
    f_hi: f64,
) -> (Vec<BandPoint>, Vec<StopBandReport>) {
    let mut mu: Vec<PropagationConstant> = Vec::with_capacity(grid.len());
    band_structure_into(cell, grid, &mut mu);
    let points = grid
        .iter()
        .zip(&mu)
        .map(|(&frequency_hz, m)| BandPoint {
            frequency_hz,
            alpha: m.alpha_np,
            beta: m.beta_rad,
        })
        .collect();
    let bands = stop_bands(cell, f_lo, f_hi)
        .iter()
        .map(stop_band_report)
        .collect();
    (points, bands)
}

fn band_series(label: String, points: &[BandPoint], bands: &[StopBandReport]) -> BandSeries {
    BandSeries {
        label,
        points: points
            .iter()
            .map(|p| (p.frequency_hz, p.alpha, p.beta))
            .collect(),
        stop_bands: bands.iter().map(|b| (b.lower_hz, b.upper_hz)).collect(),
    }
}

fn stop_band_report(b: &StopBand) -> StopBandReport {
    StopBandReport {
        lower_hz: b.lower_hz,
        upper_hz: b.upper_hz,
        max_alpha: b.max_alpha_np,
        lower_open: b.lower_open,
        upper_open: b.upper_open,
    }
}

impl BandsReport {
    /// The table `mountsim bands` prints: the mount, the damping, the stop bands of the
    /// continuum cell (and of the lumped one), then alpha and beta per frequency.
    pub fn table(&self) -> impl fmt::Display + '_ {
        fmt::from_fn(move |f| {
            writeln!(f, "{}", self.description)?;
            writeln!(f, "damping: {}", self.damping)?;
            write_stop_bands(
                f,
                "stop bands of the continuum cell (undamped edges):",
                &self.stop_bands,
            )?;
            let Some(l) = &self.lumped else {
                writeln!(f, "{:>12} {:>12} {:>10}", "f Hz", "alpha Np", "beta rad")?;
                for p in &self.points {
                    writeln!(
                        f,
                        "{:>12.3} {:>12.6} {:>10.6}",
                        p.frequency_hz, p.alpha, p.beta
                    )?;
                }
                return Ok(());
            };
            write_stop_bands(
                f,
                &format!(
                    "stop bands of the lumped cell (f_max {} Hz, elements per segment [{}]):",
                    l.f_max_hz,
                    l.element_counts.join(", ")
                ),
                &l.stop_bands,
            )?;
            writeln!(
                f,
                "{:>12} {:>12} {:>10} {:>12} {:>10}",
                "f Hz", "alpha Np", "beta rad", "lumped alpha", "lumped beta"
            )?;
            for (p, q) in self.points.iter().zip(&l.points) {
                writeln!(
                    f,
                    "{:>12.3} {:>12.6} {:>10.6} {:>12.6} {:>10.6}",
                    p.frequency_hz, p.alpha, p.beta, q.alpha, q.beta
                )?;
            }
            Ok(())
        })
    }

    /// alpha and beta per frequency as CSV (the lumped chain's beside them).
    pub fn csv(&self) -> impl fmt::Display + '_ {
        fmt::from_fn(move |f| {
            let Some(l) = &self.lumped else {
                writeln!(f, "frequency_hz,alpha,beta")?;
                for p in &self.points {
                    writeln!(f, "{},{},{}", p.frequency_hz, p.alpha, p.beta)?;
                }
                return Ok(());
            };
            writeln!(f, "frequency_hz,alpha,beta,lumped_alpha,lumped_beta")?;
            for (p, q) in self.points.iter().zip(&l.points) {
                writeln!(
                    f,
                    "{},{},{},{},{}",
                    p.frequency_hz, p.alpha, p.beta, q.alpha, q.beta
                )?;
            }
            Ok(())
        })
    }
}

/// Stop bands under a title: edges (`<`/`>` where a band runs past the range) and the
/// largest attenuation.
fn write_stop_bands(
    f: &mut fmt::Formatter<'_>,
    title: &str,
    bands: &[StopBandReport],
) -> fmt::Result {
    writeln!(f, "{title}")?;
    if bands.is_empty() {
        return writeln!(f, "  none in the range");
    }
    writeln!(
        f,
        "  {:>14} {:>14} {:>14}",
        "lower Hz", "upper Hz", "max alpha Np"
    )?;
    for b in bands {
        let edge = |open: bool, mark: &str, hz: f64| match open {
            true => format!("{mark}{hz:.6}"),
            false => format!("{hz:.6}"),
        };
        let lower = edge(b.lower_open, "<", b.lower_hz);
        let upper = edge(b.upper_open, ">", b.upper_hz);
        writeln!(f, "  {lower:>14} {upper:>14} {:>14.6}", b.max_alpha)?;
    }
    Ok(())
}
