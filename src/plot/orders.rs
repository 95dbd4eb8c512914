//! Order cuts overlaid: one column per engine order, the level in dB re 1e-6 m/s^2 against
//! crank speed on top and the phase against `n theta` in degrees below, every scene's cut
//! in one colour (tracked solid, steady dashed).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    draw_curve, err, legend, render, titled_page, unwrapped_runs, Frame, Legend, PlotError,
    PlotResult, COLORS,
};
use std::path::Path;

/// One curve of an order cut.
#[derive(Debug, Clone)]
pub struct OrderSeries {
    /// Legend label.
    pub label: String,
    /// The colour's index (one per scene).
    pub color: usize,
    /// Draw dashed (the steady solve's cut).
    pub dashed: bool,
    /// `(rpm, level_db, phase_deg)` per speed.
    pub points: Vec<(f64, f64, f64)>,
}

/// The curves of one order.
#[derive(Debug, Clone)]
pub struct OrderPanel {
    /// The order.
    pub order: f64,
    /// Its curves.
    pub series: Vec<OrderSeries>,
}

/// Draws the order cuts into `path` (.png or .svg), one column per panel.
pub fn order_cuts(path: &Path, title: &str, panels: &[OrderPanel]) -> PlotResult {
    let width = 200 + 560 * panels.len().max(1) as u32;
    render(
        path,
        (width, 900),
        |root| draw(root, title, panels),
        |root| draw(root, title, panels),
    )
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[OrderPanel],
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    let root = titled_page(root, title)?;
    if panels.is_empty() || panels.iter().all(|p| p.series.is_empty()) {
        return Err(PlotError::Empty);
    }
    let areas = root.split_evenly((2, panels.len()));
    for (col, panel) in panels.iter().enumerate() {
        let points = || panel.series.iter().flat_map(|s| s.points.iter());
        let r_lo = points().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let r_hi = points().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        if !(r_lo.is_finite() && r_hi > r_lo) {
            return Err(PlotError::Empty);
        }
        let levels = || points().map(|p| p.1).filter(|v| v.is_finite());
        let y_max = levels().fold(f64::NEG_INFINITY, f64::max) + 5.0;
        // Far below the top there is nothing to read (a cut deep in a stop band).
        let y_min = levels().fold(f64::INFINITY, f64::min).max(y_max - 120.0) - 5.0;
        let caption = format!("order {}", panel.order);
        let mut chart = Frame::new("crank speed (rpm)", "level (dB re 1e-6 m/s^2)", 60)
            .caption(&caption, 20)
            .chart(&areas[col], r_lo..r_hi, y_min..y_max)?;
        for s in &panel.series {
            let color = COLORS[s.color % COLORS.len()];
            let data: Vec<(f64, f64)> = s.points.iter().map(|p| (p.0, p.1.max(y_min))).collect();
            draw_curve(&mut chart, data, color, s.dashed, Legend::Dashing(&s.label))?;
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight)?;

        let mut chart = Frame::new("crank speed (rpm)", "phase against n theta (deg)", 60).chart(
            &areas[panels.len() + col],
            r_lo..r_hi,
            -185.0..185.0,
        )?;
        for s in &panel.series {
            let color = COLORS[s.color % COLORS.len()];
            for run in unwrapped_runs(s.points.iter().map(|p| (p.0, p.2))) {
                draw_curve(&mut chart, run, color, s.dashed, Legend::None)?;
            }
        }
    }
    root.present().map_err(err)
}
