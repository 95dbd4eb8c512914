//! `mountsim orders`: order cuts of one or more runs (tracked on the crank angle) beside the
//! steady solve's at the same speeds: a table, JSON, CSV, UFF dataset 58, and one figure
//! that overlays the scenes order by order (level and phase) ([`OrderCuts::of_runs`]).

use std::path::PathBuf;

use clap::Args;

use super::args::OutputArgs;
use super::output::{check_distinct, print_json, print_text, OutputFile};
use crate::error::{Error, Result};
use crate::plot;
use crate::study::orders::{OrderCuts, OrderTracking, OrdersError};

/// Arguments of `mountsim orders`.
#[derive(Debug, Args)]
pub struct OrdersArgs {
    /// The scene files (run-ups, or any speed profile); several are run in parallel and
    /// overlaid in the plot.
    #[arg(required = true, value_name = "SCENE")]
    pub scenes: Vec<PathBuf>,
    /// The orders to cut (default: each scene's rotor orders), comma-separated.
    #[arg(long, value_name = "N,N,...", value_delimiter = ',')]
    pub orders: Option<Vec<f64>>,
    /// Spacing of the speeds the cuts are given at, rpm.
    #[arg(long, value_name = "RPM", default_value_t = 100.0)]
    pub rpm_step: f64,
    /// Crank revolutions the tracking window spans (order bandwidth 1.5 / N orders).
    #[arg(long, value_name = "N", default_value_t = 8.0)]
    pub revolutions: f64,
    /// Use the shortened duration the scenes declare for tests.
    #[arg(long)]
    pub test_duration: bool,
    /// The mount whose cuts --plot draws (default: the first scene's first mount); every
    /// scene must have it.
    #[arg(long, value_name = "MOUNT")]
    pub mount: Option<String>,
    /// Write the tracked cuts as UFF dataset 58 to this file: order functions (type 27)
    /// against rpm, one per scene, order and mount.
    #[arg(long, value_name = "FILE")]
    pub uff: Option<PathBuf>,
    // --csv: scene, order, mount, rpm, tracked and steady RMS, level and phase; --plot: the
    // cuts of --mount, every scene overlaid, order by order.
    #[command(flatten)]
    output: OutputArgs,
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
    if let Some(bad) = args
        .orders
        .iter()
        .flatten()
        .find(|n| !(n.is_finite() && **n > 0.0))
    {
        return Err(Error::argument(
            "--orders",
            format!("orders must be positive (got {bad})"),
        ));
    }
    let out = &args.output;
    let named: Vec<(&str, &std::path::Path)> = [("--plot", &out.plot), ("--uff", &args.uff)]
        .into_iter()
        .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
        .collect();
    check_distinct(&named)?;
    let plot_file = match &out.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, out.force, "--plot")?),
        None => None,
    };
    let uff_file = match &args.uff {
        Some(p) => Some(OutputFile::prepare(p, out.force)?),
        None => None,
    };
    let mut scenes = Vec::new();
    for path in &args.scenes {
        let scene = crate::load(path)?.with_test_window(args.test_duration);
        // The whole run is analysed (the metric window is for the summary).
        let d = scene.model.time.duration_s;
        scenes.push(scene.with_duration(d, 0.0));
    }
    let mount = match &args.mount {
        Some(name) => name.clone(),
        None => scenes[0]
            .model
            .mounts
            .first()
            .map(|m| m.name.clone())
            .unwrap_or_default(),
    };
    if args.mount.is_some() || plot_file.is_some() {
        for (path, scene) in args.scenes.iter().zip(&scenes) {
            scene
                .model
                .mount_index(&mount)
                .map_err(|e| Error::argument("--mount", format!("{}: {e}", path.display())))?;
        }
    }
    let tracking = OrderTracking {
        orders: args.orders.clone(),
        rpm_step: args.rpm_step,
        revolutions: args.revolutions,
    };
    let cuts = OrderCuts::of_runs(&args.scenes, &scenes, &tracking).map_err(|e| match e {
        OrdersError::Run(e) => e,
        e @ OrdersError::NoWholeWindow { .. } => Error::argument("--revolutions", e.to_string()),
    })?;
    if let Some(file) = plot_file {
        plot::order_cuts(
            file.partial_path(),
            &format!(
                "order cuts at {mount}, tracked (solid, {} rev window) and steady (dashed)",
                args.revolutions
            ),
            &cuts.panels(&args.scenes, &mount),
        )
        .map_err(|e| file.error(e))?;
        file.commit()?;
    }
    if let Some(file) = uff_file {
        let datasets = cuts.uff_datasets(&args.scenes, &scenes);
        let text = crate::export::uff::uff58_text(&datasets).map_err(|e| file.error(e))?;
        file.write_all(text.as_bytes())?;
        file.commit()?;
    }
    if out.json {
        print_json(&cuts)?;
    } else if out.csv {
        print_text(cuts.csv())?;
    } else {
        print_text(cuts.table())?;
    }
    Ok(cuts)
}
