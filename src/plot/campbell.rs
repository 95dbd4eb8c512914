//! The Campbell diagram: a short-time spectrum's level as a colour map against crank speed
//! and frequency, with the engine orders and the natural frequencies drawn over it.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

use super::{err, render, PlotError, PlotResult};
use std::path::Path;

/// The dynamic range of the colour scale below the map's largest level, dB.
pub const CAMPBELL_RANGE_DB: f64 = 70.0;

/// What the Campbell figure draws.
#[derive(Debug, Clone, Copy)]
pub struct CampbellFigure<'a> {
    /// Title.
    pub title: &'a str,
    /// Each frame's speed, rpm (increasing for a run-up).
    pub rpm: &'a [f64],
    /// The frequencies, Hz.
    pub frequencies_hz: &'a [f64],
    /// Levels `[frame][frequency]`, dB.
    pub levels_db: &'a [Vec<f64>],
    /// Engine orders drawn as lines `f = n rpm / 60`.
    pub orders: &'a [f64],
    /// Natural frequencies drawn as horizontal lines, Hz.
    pub natural_hz: &'a [f64],
}

/// Draws the figure into `path` (.png or .svg).
pub fn campbell(path: &Path, figure: &CampbellFigure<'_>) -> PlotResult {
    render(
        path,
        (1200, 750),
        |root| draw(root, figure),
        |root| draw(root, figure),
    )
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &CampbellFigure<'_>) -> PlotResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let (Some(&r_lo), Some(&r_hi), Some(&f_hi)) =
        (fig.rpm.first(), fig.rpm.last(), fig.frequencies_hz.last())
    else {
        return Err(PlotError::Empty);
    };
    let top = fig
        .levels_db
        .iter()
        .flatten()
        .cloned()
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    let bottom = top - CAMPBELL_RANGE_DB;
    let (main, bar) = root.split_horizontally(1080);
    let mut chart = ChartBuilder::on(&main)
        .caption(fig.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(r_lo..r_hi, 0.0..f_hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("crank speed (rpm)")
        .y_desc("frequency (Hz)")
        .draw()
        .map_err(err)?;
    let edge = |i: usize| -> f64 {
        if i == 0 {
            r_lo
        } else if i >= fig.rpm.len() {
            r_hi
        } else {
            0.5 * (fig.rpm[i - 1] + fig.rpm[i])
        }
    };
    let df = fig.frequencies_hz.get(1).map_or(1.0, |f| *f);
    let colour = |v: f64| ViridisRGB::get_color_normalized(v.clamp(bottom, top), bottom, top);
    for (i, row) in fig.levels_db.iter().enumerate() {
        let (x0, x1) = (edge(i), edge(i + 1));
        chart
            .draw_series(row.iter().enumerate().map(|(k, v)| {
                let f = k as f64 * df;
                Rectangle::new(
                    [
                        (x0, (f - 0.5 * df).max(0.0)),
                        (x1, (f + 0.5 * df).min(f_hi)),
                    ],
                    colour(*v).filled(),
                )
            }))
            .map_err(err)?;
    }
    for &n in fig.orders {
        let end = r_hi.min(60.0 * f_hi / n);
        if end <= r_lo {
            continue;
        }
        chart
            .draw_series(LineSeries::new(
                [(r_lo, n * r_lo / 60.0), (end, n * end / 60.0)],
                WHITE.stroke_width(1),
            ))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("order {n}"),
                (
                    r_lo + 0.93 * (end - r_lo),
                    n * (r_lo + 0.93 * (end - r_lo)) / 60.0 + 0.015 * f_hi,
                ),
                ("sans-serif", 14).into_font().color(&WHITE),
            )))
            .map_err(err)?;
    }
    for &f in fig.natural_hz.iter().filter(|f| **f <= f_hi) {
        chart
            .draw_series(DashedLineSeries::new(
                [(r_lo, f), (r_hi, f)],
                6,
                4,
                RGBColor(255, 80, 80).stroke_width(1),
            ))
            .map_err(err)?;
    }
    // The colour scale.
    let mut scale = ChartBuilder::on(&bar)
        .margin_top(50)
        .margin_bottom(52)
        .margin_right(8)
        .y_label_area_size(62)
        .build_cartesian_2d(0.0..1.0, bottom..top)
        .map_err(err)?;
    scale
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 14))
        .y_desc("dB re 1e-6 m/s^2")
        .draw()
        .map_err(err)?;
    let steps = 200;
    scale
        .draw_series((0..steps).map(|j| {
            let a = bottom + (top - bottom) * j as f64 / steps as f64;
            let b = bottom + (top - bottom) * (j + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], colour(0.5 * (a + b)).filled())
        }))
        .map_err(err)?;
    root.present().map_err(err)
}
