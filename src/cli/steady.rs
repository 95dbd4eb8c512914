//! `mountsim steady`: the scene's steady state per rotor order at one speed or over a range
//! ([`crate::study::SteadySweep`]), as a table, JSON or CSV, with an optional plot and UFF.

use std::path::PathBuf;

use clap::Args;

use super::output::{check_distinct, outln, print_json, OutputFile};
use crate::error::{Error, Result};
use crate::metrics::acceleration_level_db;
use crate::model::Model;
use crate::plot::{self, FrfSeries};
use crate::study::{RpmRange, SteadySweep};

/// Arguments of `mountsim steady`.
#[derive(Debug, Args)]
pub struct SteadyArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// One speed, rpm.
    #[arg(long, value_name = "RPM", conflicts_with = "rpm_range")]
    pub rpm: Option<f64>,
    /// A sweep FROM:TO:STEP, rpm.
    #[arg(long, value_name = "FROM:TO:STEP")]
    pub rpm_range: Option<String>,
    /// Print one JSON object.
    #[arg(long, conflicts_with = "csv")]
    pub json: bool,
    /// Print CSV: one row per speed (overall, engine, per order and per mount).
    #[arg(long)]
    pub csv: bool,
    /// Also write each mount's transmitted acceleration per order against rpm as UFF
    /// dataset 58 (ASCII order functions, complex); needs --rpm-range.
    #[arg(long, value_name = "FILE")]
    pub uff: Option<PathBuf>,
    /// Plot the transmitted RMS against rpm (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

/// `--rpm-range FROM:TO:STEP` parsed, its errors naming the flag.
fn parse_rpm_range(s: &str) -> Result<RpmRange> {
    s.parse()
        .map_err(|e: crate::study::RpmRangeError| Error::argument("--rpm-range", e.to_string()))
}

/// The speeds of `--rpm` or `--rpm-range`, checked.
fn speeds_rpm(args: &SteadyArgs) -> Result<Vec<f64>> {
    match (&args.rpm, &args.rpm_range) {
        (Some(r), None) if r.is_finite() && *r >= 0.0 => Ok(vec![*r]),
        (Some(r), None) => Err(Error::argument(
            "--rpm",
            format!("must be finite and not negative (got {r})"),
        )),
        (None, Some(s)) => Ok(parse_rpm_range(s)?.speeds_rpm()),
        _ => Err(Error::argument(
            "--rpm",
            "give --rpm RPM or --rpm-range FROM:TO:STEP",
        )),
    }
}

/// Runs `mountsim steady`.
pub fn run(args: &SteadyArgs) -> Result<()> {
    let rpms = speeds_rpm(args)?;
    let plot_file = match &args.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.force, "--plot")?),
        None => None,
    };
    let uff_file = match &args.uff {
        Some(_) if rpms.len() < 2 => {
            return Err(Error::argument(
                "--uff",
                "an order function needs at least two speeds (give --rpm-range FROM:TO:STEP)",
            ))
        }
        Some(p) => {
            if let Some(plot) = &args.plot {
                check_distinct(&[("--uff", p), ("--plot", plot)])?;
            }
            Some(OutputFile::prepare(p, args.force)?)
        }
        None => None,
    };

    let crate::CheckedScene { model, linear, .. } = crate::load(&args.scene)?;
    let sweep = SteadySweep::run(&model, &linear, &rpms);
    for c in &sweep.closed_snubbers {
        eprintln!("warning: {}: {}", args.scene.display(), c.describe());
    }

    if let Some(file) = plot_file {
        file.draw(|path| {
            plot::curves(
                path,
                "transmitted acceleration level",
                "crank speed (rpm)",
                "level (dB re 1e-6 m/s^2)",
                &level_series(&model, &sweep),
            )
        })?;
    }
    if let Some(file) = uff_file {
        let datasets = sweep.order_functions(&args.scene, &model);
        let text = crate::export::uff::uff58_text(&datasets).map_err(|e| file.error(e))?;
        file.write_text(&text)?;
    }
    if args.json {
        // Through a JSON value, whose objects' keys are sorted: the form this output has.
        match sweep.closed_snubbers.as_slice() {
            [] => print_json(&serde_json::json!({ "points": sweep.points })),
            closed => print_json(
                &serde_json::json!({ "points": sweep.points, "closed_snubbers": closed }),
            ),
        }
    } else if args.csv {
        print_csv(&model, &sweep)
    } else {
        print_table(&model, &sweep)
    }
}

/// The levels against rpm: all orders (solid), then each order (dashed).
fn level_series(model: &Model, sweep: &SteadySweep) -> Vec<FrfSeries> {
    let curve = |label: String, dashed: bool, rms: &dyn Fn(usize) -> f64| FrfSeries {
        label,
        points: (0..sweep.points.len())
            .map(|i| (sweep.points[i].rpm, acceleration_level_db(rms(i))))
            .collect(),
        dashed,
    };
    let mut series = vec![curve("all orders".into(), false, &|i| {
        sweep.points[i].transmitted_rms_m_s2
    })];
    for (k, o) in model.orders().iter().enumerate() {
        series.push(curve(format!("order {o}"), true, &|i| {
            sweep.points[i].orders[k].transmitted_rms_m_s2
        }));
    }
    series
}

/// One row per speed: rpm, the overall RMS and each order's.
fn print_table(model: &Model, sweep: &SteadySweep) -> Result<()> {
    let mut header = format!("{:>8} {:>14}", "rpm", "RMS m/s^2");
    for o in model.orders() {
        header.push_str(&format!(" {:>14}", format!("order {o}")));
    }
    outln!("{header}");
    for r in &sweep.points {
        let mut row = format!("{:>8.1} {:>14.6e}", r.rpm, r.transmitted_rms_m_s2);
        for o in &r.orders {
            row.push_str(&format!(" {:>14.6e}", o.transmitted_rms_m_s2));
        }
        outln!("{row}");
    }
    Ok(())
}

/// CSV: one row per speed with the overall, engine and per-order RMS and each mount's
/// transmitted and bottom-force RMS.
fn print_csv(model: &Model, sweep: &SteadySweep) -> Result<()> {
    let mut header = vec![
        "rpm".to_string(),
        "transmitted_rms_m_s2".into(),
        "engine_rms_m_s2".into(),
    ];
    for o in model.orders() {
        header.push(format!("order_{o}_transmitted_rms_m_s2"));
    }
    for m in &model.mounts {
        header.push(format!("{}_transmitted_rms_m_s2", m.name));
        header.push(format!("{}_bottom_force_rms_n", m.name));
    }
    outln!("{}", header.join(","));
    for r in &sweep.points {
        let mut row = vec![
            r.rpm.to_string(),
            r.transmitted_rms_m_s2.to_string(),
            r.engine_rms_m_s2.to_string(),
        ];
        row.extend(r.orders.iter().map(|o| o.transmitted_rms_m_s2.to_string()));
        for m in &r.mounts {
            row.push(m.transmitted_rms_m_s2.to_string());
            row.push(m.bottom_force_rms_n.to_string());
        }
        outln!("{}", row.join(","));
    }
    Ok(())
}
