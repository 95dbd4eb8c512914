//! The text form of a design study's report, as `mountsim design` prints it: the header, the
//! candidate table, the winner, the dynamics and the verdict for a cell design ([`Study`]),
//! the header, the table and the explanation for a placement ([`PlacementStudy`]); and the
//! cell design's figure of the transmitted RMS against rpm.
//!
//! It sits beside the report types rather than in the command line so that the text can be
//! tested without the binary, and so that both studies share one header and one status
//! column.

use std::io::{self, Write};

use super::candidate::Violation;
use super::placement::{PlacementEvaluation, PlacementStudy};
use super::search::Evaluation;
use super::spec::{DesignProblem, Objective};
use super::study::Study;
use crate::plot::{self, FrfSeries, PlotResult};

/// The first line of either report: the study's kind, its spec and scene, and its counts of
/// starts, feasible starts and refinements.
fn write_header(
    out: &mut dyn Write,
    kind: &str,
    (spec, scene): (&str, &str),
    (starts, feasible, refinements): (usize, usize, usize),
    wall_s: f64,
) -> io::Result<()> {
    writeln!(
        out,
        "{kind} study {spec} on {scene}: {starts} starts ({feasible} feasible) and {refinements} refinements in {wall_s:.1} s"
    )
}

/// The status column: why it could not be evaluated, `feasible`, or `verb` and the names of
/// what it breaks (each shortened by `name`).
fn status(
    error: Option<&str>,
    violations: &[Violation],
    verb: &str,
    name: impl Fn(&str) -> &str,
) -> String {
    if let Some(err) = error {
        format!("error: {err}")
    } else if violations.is_empty() {
        "feasible".to_string()
    } else {
        let names: Vec<&str> = violations.iter().map(|v| name(&v.constraint)).collect();
        format!("{verb} {}", names.join(", "))
    }
}

/// A value, or `-` where there is none.
fn cell<T>(v: Option<T>, text: impl Fn(T) -> String) -> String {
    v.map_or("-".into(), text)
}

impl Study {
    /// The report as text: `top` rows of the candidate table and the baselines under them;
    /// `wall_s` is the study's wall time.
    pub fn write_text(
        &self,
        problem: &DesignProblem,
        top: usize,
        wall_s: f64,
        out: &mut dyn Write,
    ) -> io::Result<()> {
        let counts = (self.starts, self.feasible_starts, self.refinements());
        write_header(out, "design", (&self.spec, &self.scene), counts, wall_s)?;
        writeln!(out, "objective: {}", self.objective)?;
        let order_text: Vec<String> = self
            .orders
            .iter()
            .map(|r| format!("order {}: {:.0}-{:.0} Hz", r.order, r.f_min_hz, r.f_max_hz))
            .collect();
        writeln!(out, "excitation: {}", order_text.join(", "))?;
        writeln!(out)?;
        let mut rows: Vec<&Evaluation> = self.candidates.iter().take(top).collect();
        rows.extend(self.baselines.iter().map(|b| &b.evaluation));
        write_table(problem, &rows, out)?;
        writeln!(out)?;
        let best = &self.best.evaluation;
        writeln!(out, "best: {} ({})", best.design.summary(), best.origin)?;
        if let (Some(a), Some(c)) = (best.objective, self.best.confirmed_objective) {
            writeln!(
                out,
                "  objective {a:.5e} on the adaptive grid, {c:.5e} on the {} rpm grid ({:+.3} %)",
                problem.search.confirm_step_rpm,
                100.0 * (a / c - 1.0)
            )?;
        }
        if !self.binding.is_empty() {
            writeln!(out, "  binding: {}", self.binding.join(", "))?;
        }
        for d in &self.dynamics {
            let modes: Vec<String> = d
                .modes_in_range
                .iter()
                .take(12)
                .map(|m| {
                    let kind = if m.chain_energy_fraction > 0.5 {
                        "surge"
                    } else {
                        "body"
                    };
                    format!(
                        "{:.1} Hz ({kind}, zeta {:.3})",
                        m.frequency_hz, m.damping_ratio
                    )
                })
                .collect();
            let bands: Vec<String> = d
                .stop_bands_hz
                .iter()
                .map(|(a, b)| format!("{a:.0}-{b:.0} Hz"))
                .collect();
            writeln!(
                out,
                "{}: first surge {}; stop bands {}; modes in the orders' ranges: {}",
                d.label,
                d.first_surge_hz
                    .map_or("none".into(), |f| format!("{f:.1} Hz")),
                if bands.is_empty() {
                    "none (fewer than 2 cells, or none below twice the top order)".into()
                } else {
                    bands.join(", ")
                },
                if modes.is_empty() {
                    "none".into()
                } else {
                    modes.join(", ")
                }
            )?;
        }
        writeln!(out)?;
        for line in &self.explanation {
            writeln!(out, "{line}")?;
        }
        Ok(())
    }

    /// Draws the transmitted RMS against rpm of the baselines and the winner, in dB, into
    /// `path` (transmitted-RMS objective; a coverage study has no curves to draw).
    pub fn plot_curves(&self, problem: &DesignProblem, path: &std::path::Path) -> PlotResult {
        let series: Vec<FrfSeries> = self
            .curves
            .iter()
            .map(|(label, c)| FrfSeries {
                label: format!("{label}: {:.3e} m/s^2 overall", c.overall_rms_m_s2()),
                points: c
                    .rpm
                    .iter()
                    .zip(&c.rms_m_s2)
                    .map(|(&r, &v)| (r, crate::metrics::acceleration_level_db(v.max(1e-300))))
                    .collect(),
                dashed: false,
            })
            .collect();
        let title = match &problem.objective {
            Objective::TransmittedRms { orders, .. } => {
                format!("Transmitted acceleration RMS (steady solve), orders {orders:?}")
            }
            Objective::StopBandCoverage { .. } => {
                "Transmitted acceleration RMS (steady solve)".to_string()
            }
        };
        plot::curves(
            path,
            &title,
            "crank speed (rpm)",
            "transmitted acceleration level (dB re 1e-6 m/s^2)",
            &series,
        )
    }
}

/// The objective column: m/s^2, or the coverage in percent.
fn objective_cell(problem: &DesignProblem, v: Option<f64>) -> String {
    match (v, &problem.objective) {
        (None, _) => "-".into(),
        (Some(v), Objective::TransmittedRms { .. }) => format!("{v:.5e}"),
        (Some(v), Objective::StopBandCoverage { .. }) => format!("{:.1} %", 100.0 * (1.0 - v)),
    }
}

fn write_table(
    problem: &DesignProblem,
    rows: &[&Evaluation],
    out: &mut dyn Write,
) -> io::Result<()> {
    writeln!(
        out,
        "{:<26} {:<54} {:>9} {:>7} {:>7} {:>7} {:>8} {:>12}  status",
        "origin", "design", "k (N/m)", "m (kg)", "L (mm)", "strain", "surge Hz", "objective"
    )?;
    for e in rows {
        let p = e.properties.as_ref();
        let status = status(e.error.as_deref(), &e.violations, "breaks", |c| {
            c.trim_start_matches("constraints.")
        });
        writeln!(
            out,
            "{:<26} {:<54} {:>9} {:>7} {:>7} {:>7} {:>8} {:>12}  {status}",
            e.origin,
            e.design.summary(),
            cell(p, |p| format!("{:.0}", p.static_stiffness_n_m)),
            cell(p, |p| format!("{:.3}", p.mass_kg)),
            cell(p, |p| format!("{:.1}", p.length_m * 1e3)),
            cell(p, |p| format!("{:.1}%", 100.0 * p.max_static_strain)),
            cell(p.and_then(|p| p.first_surge_hz), |f| format!("{f:.0}")),
            objective_cell(problem, e.objective)
        )?;
    }
    Ok(())
}

impl PlacementStudy {
    /// The report as text: `top` rows of the candidate table and the scene's own placement
    /// under them; `wall_s` is the study's wall time.
    pub fn write_text(&self, top: usize, wall_s: f64, out: &mut dyn Write) -> io::Result<()> {
        let counts = (self.starts, self.feasible_starts, self.refinements());
        write_header(out, "placement", (&self.spec, &self.scene), counts, wall_s)?;
        writeln!(out, "objective: {}", self.objective)?;
        writeln!(out)?;
        writeln!(
            out,
            "{:<24} {:>8} {:>9}  {:<35} {:>12}  status",
            "origin", "TRA %", "roll Hz", "modes x y z roll pitch yaw (Hz)", "objective"
        )?;
        for e in self.candidates.iter().take(top).chain([&self.before]) {
            write_placement_row(e, out)?;
        }
        writeln!(out)?;
        for line in &self.explanation {
            writeln!(out, "{line}")?;
        }
        Ok(())
    }
}

fn write_placement_row(e: &PlacementEvaluation, out: &mut dyn Write) -> io::Result<()> {
    let status = status(e.error.as_deref(), &e.violations, "misses", |c| c);
    let p = e.properties.as_ref();
    let modes = cell(p, |p| {
        let f: Vec<String> = p
            .modes
            .iter()
            .map(|m| format!("{:5.2}", m.frequency_hz))
            .collect();
        f.join(" ")
    });
    writeln!(
        out,
        "{:<24} {:>8} {:>9}  {:<35} {:>12}  {status}",
        e.origin,
        cell(p, |p| format!("{:.2}", 100.0 * p.roll.tra_roll_share)),
        cell(p, |p| format!("{:.2}", p.roll.frequency_hz)),
        modes,
        cell(e.objective, |v| format!("{v:.4e}"))
    )
}
