//! The disorder figure: the transmissibility of randomly perturbed mounts against the
//! periodic mount's, and the localisation factor against the periodic attenuation.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{err, legend, render, titled_page, Frame, PlotError, PlotResult};
use crate::disorder::EnsemblePoint;
use std::path::Path;

/// The figure: the samples' transmissibility (5-95 % band, median, means) against the
/// periodic mount's (top), and the localisation factor against the periodic attenuation on
/// a logarithmic axis (bottom); `stop_bands` (Hz) of the undamped cell shaded.
pub fn disorder(
    path: &Path,
    title: &str,
    points: &[EnsemblePoint],
    stop_bands: &[(f64, f64)],
) -> PlotResult {
    render(
        path,
        (1100, 900),
        |root| draw(root, title, points, stop_bands),
        |root| draw(root, title, points, stop_bands),
    )
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    points: &[EnsemblePoint],
    stop_bands: &[(f64, f64)],
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    let (Some(first), Some(last)) = (points.first(), points.last()) else {
        return Err(PlotError::Empty);
    };
    let (f_lo, f_hi) = (first.frequency_hz, last.frequency_hz);
    let root = titled_page(root, title)?;
    let (upper, lower) = root.split_vertically(root.dim_in_pixel().1 * 55 / 100);
    let blue = RGBColor(31, 119, 180);
    let red = RGBColor(214, 39, 40);
    let green = RGBColor(44, 160, 44);
    let grey = RGBColor(200, 200, 200).mix(0.5);

    // Transmissibility, dB.
    let finite = |v: f64| v.is_finite().then_some(v);
    let values = || {
        points
            .iter()
            .flat_map(|p| [p.p5_db, p.p95_db, p.periodic_db, p.mean_magnitude_db])
            .filter_map(finite)
    };
    let y_max = values().fold(f64::NEG_INFINITY, f64::max).max(0.0) + 5.0;
    let y_min = values().fold(f64::INFINITY, f64::min).max(y_max - 300.0) - 5.0;
    let clip = |v: f64| v.clamp(y_min, y_max);
    let mut chart = Frame::new("frequency (Hz)", "transmissibility (dB)", 70).chart(
        &upper,
        f_lo..f_hi,
        y_min..y_max,
    )?;
    chart
        .draw_series(
            stop_bands
                .iter()
                .map(|b| Rectangle::new([(b.0, y_min), (b.1, y_max)], grey.filled())),
        )
        .map_err(err)?;
    let band: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.frequency_hz, clip(p.p95_db)))
        .chain(points.iter().rev().map(|p| (p.frequency_hz, clip(p.p5_db))))
        .collect();
    chart
        .draw_series(std::iter::once(Polygon::new(band, blue.mix(0.25).filled())))
        .map_err(err)?
        .label("samples, 5-95 %")
        .legend(move |(x, y)| {
            Rectangle::new([(x, y - 5), (x + 20, y + 5)], blue.mix(0.25).filled())
        });
    let line = |f: fn(&EnsemblePoint) -> f64| -> Vec<(f64, f64)> {
        points
            .iter()
            .map(|p| (p.frequency_hz, clip(f(p))))
            .collect()
    };
    chart
        .draw_series(LineSeries::new(line(|p| p.median_db), blue.stroke_width(2)))
        .map_err(err)?
        .label("median")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(2)));
    chart
        .draw_series(DashedLineSeries::new(
            line(|p| p.mean_db),
            6,
            4,
            green.stroke_width(2),
        ))
        .map_err(err)?
        .label("mean of dB")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], green.stroke_width(2)));
    chart
        .draw_series(DashedLineSeries::new(
            line(|p| p.mean_magnitude_db),
            2,
            3,
            red.stroke_width(2),
        ))
        .map_err(err)?
        .label("mean of |TR|")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(
            line(|p| p.periodic_db),
            BLACK.stroke_width(2),
        ))
        .map_err(err)?
        .label("periodic")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    legend(&mut chart, SeriesLabelPosition::LowerLeft)?;

    // Localisation factor and attenuation, Np per cell, logarithmic.
    let positive = || {
        points
            .iter()
            .flat_map(|p| [p.localisation_np, p.periodic_alpha_np])
            .filter(|v| v.is_finite() && *v > 0.0)
    };
    let hi = positive().fold(1e-12, f64::max) * 2.0;
    let lo = positive()
        .fold(f64::INFINITY, f64::min)
        .max(hi * 1e-6)
        .min(hi / 10.0)
        * 0.5;
    let floor = |v: f64| if v.is_finite() { v.clamp(lo, hi) } else { lo };
    let mut chart = Frame::new("frequency (Hz)", "Np per cell", 70)
        .exponent_y_labels()
        .chart(&lower, f_lo..f_hi, (lo..hi).log_scale())?;
    chart
        .draw_series(
            stop_bands
                .iter()
                .map(|b| Rectangle::new([(b.0, lo), (b.1, hi)], grey.filled())),
        )
        .map_err(err)?;
    chart
        .draw_series(LineSeries::new(
            points
                .iter()
                .map(|p| (p.frequency_hz, floor(p.periodic_alpha_np))),
            BLACK.stroke_width(2),
        ))
        .map_err(err)?
        .label("periodic alpha")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(
            points
                .iter()
                .map(|p| (p.frequency_hz, floor(p.localisation_np))),
            red.stroke_width(2),
        ))
        .map_err(err)?
        .label("localisation factor gamma")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(2)));
    legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    root.present().map_err(err)
}
