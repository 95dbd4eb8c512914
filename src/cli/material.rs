//! `mountsim material`: the material law of every material a mount file uses
//! ([`crate::study::MaterialsReport`]), as a table, JSON or CSV, with an optional plot of
//! `E'(f)` and `eta(f)` against the fit's target.

use std::path::PathBuf;

use clap::Args;

use super::args::OutputArgs;
use super::output::{outln, print_json, OutputFile};
use crate::error::{Error, Result};
use crate::plot;
use crate::study::MaterialsReport;

/// Arguments of `mountsim material`.
#[derive(Debug, Args)]
pub struct MaterialArgs {
    /// The mount file (JSON, see scenes/mounts/).
    pub mount: PathBuf,
    /// Frequencies per decade of the printed curve.
    #[arg(long, default_value_t = 10, value_name = "N")]
    per_decade: usize,
    #[command(flatten)]
    output: OutputArgs,
}

/// Runs `mountsim material`.
pub fn run(args: &MaterialArgs) -> Result<()> {
    if args.per_decade == 0 || args.per_decade > 1000 {
        return Err(Error::argument(
            "--per-decade",
            format!("must be between 1 and 1000 (got {})", args.per_decade),
        ));
    }
    let plot_file = match &args.output.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.output.force, "--plot")?),
        None => None,
    };
    let report = MaterialsReport::read(&args.mount, args.per_decade)?;
    if let Some(file) = plot_file {
        file.draw(|path| {
            plot::curves(
                path,
                &report.file,
                "log10 frequency (Hz)",
                "loss factor (%), storage modulus (MPa)",
                &report.series(),
            )
        })?;
    }
    if args.output.json {
        print_json(&report)?;
    } else if args.output.csv {
        print_csv(&report)?;
    } else {
        print_table(&report)?;
    }
    Ok(())
}

fn print_csv(report: &MaterialsReport) -> Result<()> {
    outln!("material,frequency_hz,storage_modulus_pa,loss_factor,target_storage_modulus_pa,target_loss_factor");
    for m in &report.materials {
        for p in &m.points {
            outln!(
                "{},{},{},{},{},{}",
                m.name,
                p.frequency_hz,
                p.storage_modulus_pa,
                p.loss_factor,
                p.target_storage_modulus_pa
                    .map_or(String::new(), |v| v.to_string()),
                p.target_loss_factor
                    .map_or(String::new(), |v| v.to_string())
            );
        }
    }
    Ok(())
}

fn print_table(report: &MaterialsReport) -> Result<()> {
    for m in &report.materials {
        outln!("{}: {}, density {} kg/m^3", m.name, m.law, m.density_kg_m3);
        if m.terms.is_empty() && m.fit.is_none() && m.law == "hysteretic" {
            outln!(
                "  E {:.6e} Pa, loss factor {} (E* = E (1 + i eta) in the frequency domain, dashpots c = eta k / omega_ref in the time domain)",
                m.relaxed_modulus_pa,
                m.loss_factor
            );
            continue;
        }
        outln!(
            "  relaxed (static) modulus {:.6e} Pa, glassy modulus {:.6e} Pa, nominal loss factor {}",
            m.relaxed_modulus_pa,
            m.glassy_modulus_pa,
            m.loss_factor
        );
        outln!("  {} Maxwell term(s):", m.terms.len());
        outln!("  {:>14} {:>14} {:>14}", "E_j Pa", "tau_j s", "corner Hz");
        for t in &m.terms {
            outln!(
                "  {:>14.6e} {:>14.6e} {:>14.4}",
                t.modulus_pa,
                t.relaxation_time_s,
                1.0 / (std::f64::consts::TAU * t.relaxation_time_s)
            );
        }
        if let Some(fit) = &m.fit {
            outln!(
                "  fit over {} to {} Hz: largest E' error {:.3} % at {:.1} Hz, largest loss-factor error {:.3} % at {:.1} Hz ({} check points); E' rises {:.4}x over the band (target {:.4}x)",
                fit.band_lo_hz,
                fit.band_hi_hz,
                100.0 * fit.max_storage_error_rel,
                fit.max_storage_error_at_hz,
                100.0 * fit.max_loss_factor_error_rel,
                fit.max_loss_factor_error_at_hz,
                fit.points,
                fit.storage_rise,
                fit.target_storage_rise
            );
        }
        outln!(
            "  {:>12} {:>14} {:>10} {:>14} {:>10}",
            "f Hz",
            "E' Pa",
            "eta",
            "target E' Pa",
            "target eta"
        );
        for p in &m.points {
            outln!(
                "  {:>12.3} {:>14.6e} {:>10.5} {:>14} {:>10}",
                p.frequency_hz,
                p.storage_modulus_pa,
                p.loss_factor,
                p.target_storage_modulus_pa
                    .map_or("-".to_string(), |v| format!("{v:.6e}")),
                p.target_loss_factor
                    .map_or("-".to_string(), |v| format!("{v:.5}"))
            );
        }
    }
    Ok(())
}
