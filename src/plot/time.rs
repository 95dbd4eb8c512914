//! Time histories in stacked panels sharing the time axis: the figure of a transient
//! (transmitted acceleration, its running RMS, the engine's roll, the crank speed), one
//! curve per scene in each panel.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{err, render, PlotError, PlotResult, COLORS};

/// One curve of a panel.
#[derive(Debug, Clone)]
pub struct TimeSeries {
    /// Legend label.
    pub label: String,
    /// `(time_s, value)` per sample.
    pub points: Vec<(f64, f64)>,
}

/// One panel: its quantity and its curves (the same colour for the same index in every
/// panel).
#[derive(Debug, Clone)]
pub struct TimePanel {
    /// The y axis label, with its unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<TimeSeries>,
}

/// Stacked panels against time, each curve coloured by its index, the legend in the first
/// panel; `shade_s` shades an interval (the event window) in every panel.
pub fn time_panels(
    path: &Path,
    title: &str,
    panels: &[TimePanel],
    shade_s: Option<(f64, f64)>,
) -> PlotResult {
    let height = 60 + 260 * panels.len() as u32;
    render(
        path,
        (1100, height),
        |root| draw(root, title, panels, shade_s),
        |root| draw(root, title, panels, shade_s),
    )
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[TimePanel],
    shade_s: Option<(f64, f64)>,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    if panels.is_empty()
        || panels
            .iter()
            .all(|p| p.series.iter().all(|s| s.points.is_empty()))
    {
        return Err(PlotError::Empty);
    }
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 24)).map_err(err)?;
    let areas = root.split_evenly((panels.len(), 1));
    let all_times = || {
        panels
            .iter()
            .flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)))
    };
    let t_lo = all_times().fold(f64::INFINITY, f64::min);
    let t_hi = all_times()
        .fold(f64::NEG_INFINITY, f64::max)
        .max(t_lo + 1e-9);
    for (k, (panel, area)) in panels.iter().zip(&areas).enumerate() {
        let values = || {
            panel
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|q| q.1))
                .filter(|v| v.is_finite())
        };
        let lo = values().fold(f64::INFINITY, f64::min);
        let hi = values().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() && hi > lo {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        } else if lo.is_finite() {
            (lo - 1.0, lo + 1.0)
        } else {
            (-1.0, 1.0)
        };
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(if k + 1 == panels.len() { 40 } else { 25 })
            .y_label_area_size(80)
            .build_cartesian_2d(t_lo..t_hi, lo..hi)
            .map_err(err)?;
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(panel.y_label.as_str());
        if k + 1 == panels.len() {
            mesh.x_desc("time (s)");
        }
        mesh.draw().map_err(err)?;
        if let Some((a, b)) = shade_s {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(a.max(t_lo), lo), (b.min(t_hi), hi)],
                    RGBColor(220, 220, 220).mix(0.4).filled(),
                )))
                .map_err(err)?;
        }
        for (i, s) in panel.series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let drawn = chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    color.stroke_width(if panel.series.len() > 1 && i == 0 {
                        2
                    } else {
                        1
                    }),
                ))
                .map_err(err)?;
            if k == 0 {
                drawn.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
        }
        if k == 0 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(err)?;
        }
    }
    root.present().map_err(err)
}
