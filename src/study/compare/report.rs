//! What a comparison gives, for people: its figure ([`ComparisonReport::figure`]) and its
//! text tables (`Display`), next to the report types so that both can be checked against
//! the report's own numbers without the command line.

use std::fmt;
use std::path::Path;

use super::{ComparisonReport, SceneAnalysis, ScoredScene};
use crate::metrics::TransientSeries;
use crate::plot::{self, FrfSeries, PlotResult, TimePanel, TimeSeries};

impl SceneAnalysis {
    /// The scene's name in tables and legends: its file stem.
    pub fn label(&self) -> String {
        Path::new(&self.scene)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| self.scene.clone())
    }
}

/// A comparison's figure, every scene overlaid.
#[derive(Debug, Clone)]
pub enum ComparisonFigure {
    /// Transients (every scene declares an event window): time histories in stacked panels,
    /// the event window shaded.
    Transient {
        /// The panels ([`ComparisonReport::transient_panels`]).
        panels: Vec<TimePanel>,
        /// The reference's event window as sampled, s.
        event_window_s: Option<(f64, f64)>,
    },
    /// Transmitted acceleration levels by octave band (steady scenes) or rpm band (run-ups).
    Levels {
        /// The figure's title.
        title: &'static str,
        /// The x axis label.
        x_label: &'static str,
        /// One curve per scene: `(octave mid-band frequency in Hz, or band-centre rpm,
        /// level in dB re 1e-6 m/s^2)`.
        series: Vec<FrfSeries>,
    },
}

/// The title of a transient comparison's figure.
const TRANSIENT_TITLE: &str = "transient: plain against periodic";

/// The y axis of a comparison's levels.
const LEVEL_LABEL: &str = "transmitted acceleration level (dB re 1e-6 m/s^2)";

impl ComparisonFigure {
    /// Draws the figure into `path` (.svg or .png).
    pub fn draw(&self, path: &Path) -> PlotResult {
        match self {
            ComparisonFigure::Transient {
                panels,
                event_window_s,
            } => plot::time_panels(path, TRANSIENT_TITLE, panels, *event_window_s),
            ComparisonFigure::Levels {
                title,
                x_label,
                series,
            } => plot::curves(path, title, x_label, LEVEL_LABEL, series),
        }
    }
}

impl ComparisonReport {
    /// Whether every scene is a transient with its time series kept.
    pub fn is_transient(&self) -> bool {
        self.scenes
            .iter()
            .all(|s| s.analysis.transient_series.is_some())
    }

    /// The figure: the transients' time histories ([`ComparisonReport::transient_panels`])
    /// when every scene is one, else the levels by octave band (all steady) or by rpm band.
    pub fn figure(&self) -> ComparisonFigure {
        if self.is_transient() {
            return ComparisonFigure::Transient {
                panels: self.transient_panels(),
                event_window_s: self
                    .scenes
                    .first()
                    .and_then(|s| s.analysis.transient.as_ref())
                    .map(|t| (t.window_s[0], t.window_s[1])),
            };
        }
        let series = self
            .scenes
            .iter()
            .map(|s| FrfSeries {
                label: s.analysis.label(),
                points: if s.analysis.steady {
                    s.analysis
                        .octave_bands
                        .iter()
                        .map(|b| (b.band.mid_hz, b.level_db))
                        .collect()
                } else {
                    s.analysis
                        .rpm_bands
                        .iter()
                        .map(|b| (0.5 * (b.lower_rpm + b.upper_rpm), b.level_db))
                        .collect()
                },
                dashed: false,
            })
            .collect();
        let (title, x_label) = if self.scenes.iter().all(|s| s.analysis.steady) {
            (
                "transmitted acceleration by octave band",
                "octave band mid-band frequency (Hz, IEC 61260-1)",
            )
        } else {
            ("transmitted acceleration in rpm bands", "crank speed (rpm)")
        };
        ComparisonFigure::Levels {
            title,
            x_label,
            series,
        }
    }

    /// The panels of a transient comparison, one curve per scene that kept its series: the
    /// first mount's transmitted acceleration, the fast running RMS over all mounts
    /// ([`TransientSeries::fast_rms_over_mounts_m_s2`]), the engine's roll change from the
    /// first sample (mrad) and the crank speed.
    pub fn transient_panels(&self) -> Vec<TimePanel> {
        let runs: Vec<(String, &TransientSeries)> = self
            .scenes
            .iter()
            .filter_map(|s| {
                let series = s.analysis.transient_series.as_ref()?;
                Some((s.analysis.label(), series))
            })
            .collect();
        let first_mount = self
            .scenes
            .first()
            .and_then(|s| s.analysis.summary.mounts.first())
            .map(|m| m.name.clone())
            .unwrap_or_default();
        let curves = |f: &dyn Fn(&TransientSeries) -> Vec<f64>| {
            runs.iter()
                .map(|(label, t)| TimeSeries {
                    label: label.clone(),
                    points: t.times_s.iter().copied().zip(f(t)).collect(),
                })
                .collect::<Vec<_>>()
        };
        vec![
            TimePanel {
                y_label: format!("{first_mount} transmitted (m/s^2)"),
                series: curves(&|t| t.transmitted_m_s2.first().cloned().unwrap_or_default()),
            },
            TimePanel {
                y_label: "fast running RMS, all mounts (m/s^2)".into(),
                series: curves(&TransientSeries::fast_rms_over_mounts_m_s2),
            },
            TimePanel {
                y_label: "engine roll change (mrad)".into(),
                series: curves(&|t| {
                    let start = t.roll_rad.first().copied().unwrap_or(0.0);
                    t.roll_rad.iter().map(|r| 1e3 * (r - start)).collect()
                }),
            },
            TimePanel {
                y_label: "crank speed (rpm)".into(),
                series: curves(&|t| t.rpm.clone()),
            },
        ]
    }
}

/// The tables of a comparison, each scene a row: the overall and per-order insertion loss,
/// then (where the scenes have them) the insertion loss per rpm band (overall and per
/// order), the transient figures over the event window, and the insertion loss per octave
/// band.
impl fmt::Display for ComparisonReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let scored = &self.scenes;
        writeln!(f, "reference: {}", self.reference)?;
        let orders: Vec<f64> = scored
            .first()
            .map(|s| s.analysis.orders.iter().map(|o| o.order).collect())
            .unwrap_or_default();
        write!(
            f,
            "{:<38} {:<22} {:>5} {:>12} {:>8}",
            "scene", "mount", "cells", "RMS m/s^2", "IL dB"
        )?;
        for o in &orders {
            write!(f, " {:>11}", format!("order {o} IL"))?;
        }
        writeln!(f)?;
        for s in scored {
            write!(
                f,
                "{:<38} {:<22} {:>5} {:>12.4e} {:>8.2}",
                s.analysis.label(),
                s.analysis.mount,
                s.analysis.cells,
                s.analysis.summary.transmitted_rms_m_s2,
                s.insertion_loss_db
            )?;
            for il in &s.order_insertion_loss_db {
                write!(f, " {il:>11.2}")?;
            }
            writeln!(f)?;
        }
        if let Some(why) = scored.iter().find_map(|s| s.left_out.as_ref()) {
            writeln!(f, "{why}")?;
        }
        if scored.iter().any(|s| !s.analysis.rpm_bands.is_empty()) {
            rpm_band_tables(f, scored, &orders)?;
        }
        transient_table(f, scored)?;
        if scored
            .iter()
            .any(|s| s.analysis.steady && !s.analysis.octave_bands.is_empty())
        {
            writeln!(f, "insertion loss in octave bands (dB):")?;
            write!(f, "{:<38}", "scene")?;
            for b in &scored[0].analysis.octave_bands {
                write!(f, " {:>8}", format!("{} Hz", b.band.nominal_hz))?;
            }
            writeln!(f)?;
            for s in scored {
                write!(f, "{:<38}", s.analysis.label())?;
                for v in &s.octave_insertion_loss_db {
                    write!(f, " {v:>8.2}")?;
                }
                writeln!(f)?;
            }
        }
        Ok(())
    }
}

/// The insertion loss per rpm band (the reference's bands), over all orders and then order
/// by order.
fn rpm_band_tables(
    f: &mut fmt::Formatter<'_>,
    scored: &[ScoredScene],
    orders: &[f64],
) -> fmt::Result {
    let bands: Vec<(f64, f64)> = scored[0]
        .analysis
        .rpm_bands
        .iter()
        .map(|b| (b.lower_rpm, b.upper_rpm))
        .collect();
    let titles = std::iter::once((None, "all orders".to_string())).chain(
        orders
            .iter()
            .enumerate()
            .map(|(i, o)| (Some(i), format!("order {o}"))),
    );
    for (k, title) in titles {
        writeln!(f, "insertion loss in rpm bands, {title} (dB):")?;
        write!(f, "{:<38}", "scene")?;
        for (lo, hi) in &bands {
            write!(f, " {:>10}", format!("{lo:.0}-{hi:.0}"))?;
        }
        writeln!(f)?;
        for s in scored {
            write!(f, "{:<38}", s.analysis.label())?;
            match k {
                None => {
                    for v in &s.rpm_band_insertion_loss_db {
                        write!(f, " {v:>10.2}")?;
                    }
                }
                Some(i) => {
                    for v in &s.rpm_band_order_insertion_loss_db {
                        write!(f, " {:>10.2}", v[i])?;
                    }
                }
            }
            writeln!(f)?;
        }
    }
    Ok(())
}

/// The transient figures over the event window (when the reference is a transient), each
/// scene scored against the reference.
fn transient_table(f: &mut fmt::Formatter<'_>, scored: &[ScoredScene]) -> fmt::Result {
    let Some(window) = scored
        .first()
        .and_then(|s| s.analysis.transient.as_ref())
        .map(|t| t.window_s)
    else {
        return Ok(());
    };
    writeln!(
        f,
        "transient over the event window {:.3} s to {:.3} s, all mounts (IL against the reference, dB; roll and deflection as ratios):",
        window[0], window[1]
    )?;
    writeln!(
        f,
        "{:<38} {:>11} {:>11} {:>11} {:>11} {:>8} {:>8} {:>8} {:>8} {:>12} {:>12}",
        "scene",
        "peak m/s^2",
        "RMS m/s^2",
        "fast max",
        "MTVV m/s^2",
        "peak IL",
        "RMS IL",
        "fast IL",
        "MTVV IL",
        "roll mrad",
        "defl. mm"
    )?;
    for s in scored {
        let (Some(t), Some(sc)) = (&s.analysis.transient, &s.transient_score) else {
            continue;
        };
        let a = &t.all_mounts;
        writeln!(
            f,
            "{:<38} {:>11.4e} {:>11.4e} {:>11.4e} {:>11.4e} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>12.4} {:>12.4}",
            s.analysis.label(),
            a.transmitted_peak_m_s2,
            a.transmitted_rms_m_s2,
            a.max_fast_rms_m_s2,
            a.mtvv_m_s2,
            sc.peak_insertion_loss_db,
            sc.rms_insertion_loss_db,
            sc.fast_insertion_loss_db,
            sc.mtvv_insertion_loss_db,
            1e3 * t.engine_roll.peak_change_rad,
            1e3 * t.largest_deflection_change_m()
        )?;
    }
    Ok(())
}
