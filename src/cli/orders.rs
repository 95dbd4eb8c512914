//! `mountsim orders`: order cuts of a run (tracked on the crank angle) beside the steady
//! solve's at the same speeds.

use std::path::PathBuf;

use clap::Args;

use super::output::{outln, print_json, OutputFile};
use crate::error::{Error, Result};
use crate::plot::{self, FrfSeries};
use crate::study::orders::{order_cuts, OrderCuts};

/// Arguments of `mountsim orders`.
#[derive(Debug, Args)]
pub struct OrdersArgs {
    /// The scene file (a run-up, or any speed profile).
    pub scene: PathBuf,
    /// The orders to cut (default: the scene's rotor orders), comma-separated.
    #[arg(long, value_name = "N,N,...", value_delimiter = ',')]
    pub orders: Option<Vec<f64>>,
    /// Spacing of the speeds the cuts are given at, rpm.
    #[arg(long, value_name = "RPM", default_value_t = 100.0)]
    pub rpm_step: f64,
    /// Crank revolutions the tracking window spans (order bandwidth 1.5 / N orders).
    #[arg(long, value_name = "N", default_value_t = 8.0)]
    pub revolutions: f64,
    /// Use the shortened duration the scene declares for tests.
    #[arg(long)]
    pub test_duration: bool,
    /// Print one JSON object.
    #[arg(long, conflicts_with = "csv")]
    pub json: bool,
    /// Print CSV: order, mount, rpm, tracked and steady RMS, level and phase.
    #[arg(long)]
    pub csv: bool,
    /// Plot the order cuts' levels against rpm (first mount; tracked solid, steady dashed).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

/// Runs `mountsim orders`.
pub fn run(args: &OrdersArgs) -> Result<OrderCuts> {
    for (flag, v) in [
        ("--rpm-step", args.rpm_step),
        ("--revolutions", args.revolutions),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::argument(
                flag,
                format!("must be positive and finite (got {v})"),
            ));
        }
    }
    let plot_file = match &args.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.force, "--plot")?),
        None => None,
    };
    let scene = crate::load(&args.scene)?.with_test_window(args.test_duration);
    let orders = match &args.orders {
        Some(o) => {
            if let Some(bad) = o.iter().find(|n| !(n.is_finite() && **n > 0.0)) {
                return Err(Error::argument(
                    "--orders",
                    format!("orders must be positive (got {bad})"),
                ));
            }
            o.clone()
        }
        None => scene.model.orders(),
    };
    // The whole run is analysed (the metric window is for the summary).
    let scene = {
        let d = scene.model.time.duration_s;
        scene.with_duration(d, 0.0)
    };
    let run = crate::study::run_model(&args.scene, scene.clone())?;
    let m = &run.metrics;
    let lo = m.rpm.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = m.rpm.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let first = (lo / args.rpm_step).ceil() as i64;
    let last = (hi / args.rpm_step).floor() as i64;
    let speeds: Vec<f64> = (first..=last).map(|k| k as f64 * args.rpm_step).collect();
    let cuts = order_cuts(&scene, m, &orders, &speeds, args.revolutions);
    if cuts.cuts.iter().all(|c| c.tracked.is_empty()) {
        return Err(Error::argument(
            "--revolutions",
            format!(
                "{}: the run ({lo:.0} to {hi:.0} rpm) has no speed on the {} rpm grid with {} whole revolutions around it",
                args.scene.display(),
                args.rpm_step,
                args.revolutions
            ),
        ));
    }
    if let Some(file) = plot_file {
        let first_mount = cuts
            .cuts
            .first()
            .map(|c| c.mount.clone())
            .unwrap_or_default();
        let mut series = Vec::new();
        for c in cuts.cuts.iter().filter(|c| c.mount == first_mount) {
            series.push(FrfSeries {
                label: format!("order {} tracked", c.order),
                points: c.tracked.iter().map(|p| (p.rpm, p.level_db)).collect(),
                dashed: false,
            });
            series.push(FrfSeries {
                label: format!("order {} steady", c.order),
                points: c.steady.iter().map(|p| (p.rpm, p.level_db)).collect(),
                dashed: true,
            });
        }
        plot::curves(
            file.partial_path(),
            &format!(
                "{}: order cuts at {first_mount} ({} rev tracking window)",
                args.scene.display(),
                args.revolutions
            ),
            "crank speed (rpm)",
            "transmitted acceleration level (dB re 1e-6 m/s^2)",
            &series,
        )
        .map_err(|e| file.error(e))?;
        file.commit()?;
    }
    if args.json {
        print_json(&cuts)?;
    } else if args.csv {
        outln!("order,mount,rpm,frequency_hz,tracked_rms_m_s2,tracked_level_db,tracked_phase_deg,steady_rms_m_s2,steady_level_db,steady_phase_deg");
        for c in &cuts.cuts {
            for (t, s) in c.tracked.iter().zip(&c.steady) {
                outln!(
                    "{},{},{},{},{},{},{},{},{},{}",
                    c.order,
                    c.mount,
                    t.rpm,
                    t.frequency_hz,
                    t.rms_m_s2,
                    t.level_db,
                    t.phase_deg,
                    s.rms_m_s2,
                    s.level_db,
                    s.phase_deg
                );
            }
        }
    } else {
        outln!(
            "{}: order tracking over {} crank revolutions (bandwidth {:.3} orders)",
            args.scene.display(),
            cuts.revolutions,
            cuts.bandwidth_orders
        );
        outln!(
            "{:>6} {:<14} {:>8} {:>11} {:>11} {:>10} {:>10}",
            "order",
            "mount",
            "rpm",
            "tracked dB",
            "steady dB",
            "tracked °",
            "steady °"
        );
        for c in &cuts.cuts {
            for (t, s) in c.tracked.iter().zip(&c.steady) {
                outln!(
                    "{:>6} {:<14} {:>8.0} {:>11.2} {:>11.2} {:>10.1} {:>10.1}",
                    c.order,
                    c.mount,
                    t.rpm,
                    t.level_db,
                    s.level_db,
                    t.phase_deg,
                    s.phase_deg
                );
            }
        }
    }
    Ok(cuts)
}
