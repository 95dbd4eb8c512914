//! `mountsim frf`: the transmissibility or the dynamic stiffness of finite mounts, several
//! overlaid, continuum and optionally lumped ([`crate::study::FrfReport`]), as a table,
//! JSON or CSV, with an optional plot and UFF.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::args::{check_lumped, DampingArg, EndArg, FrequencyArgs, OutputArgs};
use super::output::{check_distinct, print_json, print_text, OutputFile};
use crate::error::{Error, Result};
use crate::plot;
use crate::scene::read_mount;
use crate::study::{FrfQuantity, FrfReport, FrfSettings};
use crate::tmm::TransmissibilityKind;

/// Which transmissibility (`--kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum KindArg {
    /// a_N / a_0: the engine end driven in motion, the other end free or carrying --end.
    Acceleration,
    /// F_base / F: a force on the top mass given by --end (free: none), the other end on a
    /// rigid base.
    Force,
    /// The dynamic stiffness with the receiver end blocked: the blocked transfer stiffness
    /// k21 and the driving-point stiffness k11, N/m and loss angle (ISO 10846).
    Stiffness,
}

/// Arguments of `mountsim frf`.
#[derive(Debug, Args)]
pub struct FrfArgs {
    /// Mount files; their curves are overlaid.
    #[arg(required = true)]
    pub mounts: Vec<PathBuf>,
    /// Use this many cells instead of each file's count.
    #[arg(long, value_name = "N")]
    cells: Option<usize>,
    /// The end load: free, or mass:KG (for --kind acceleration, the mass on the free end;
    /// for --kind force, the top mass the force drives).
    #[arg(long, default_value = "free", value_name = "END")]
    end: EndArg,
    /// Acceleration or force transmissibility, or dynamic stiffness.
    #[arg(long, value_enum, default_value_t = KindArg::Acceleration)]
    kind: KindArg,
    /// Add each mount's lumped chain derived for this f_max, Hz.
    #[arg(long, value_name = "F_MAX_HZ")]
    lumped: Option<f64>,
    /// Damping model: none, hysteretic, or viscous:REF_HZ.
    #[arg(long, default_value = "hysteretic", value_name = "MODEL")]
    damping: DampingArg,
    /// Also write the transmissibilities (complex) as UFF dataset 58 (ASCII), one dataset
    /// per curve, abscissa in Hz.
    #[arg(long, value_name = "FILE")]
    uff: Option<PathBuf>,
    #[command(flatten)]
    frequencies: FrequencyArgs,
    #[command(flatten)]
    output: OutputArgs,
}

/// The arguments checked into the library's settings, before any work.
fn settings(args: &FrfArgs) -> Result<FrfSettings> {
    let frequencies_hz = args.frequencies.grid()?;
    let lumped_f_max_hz = check_lumped(args.lumped)?;
    if args.cells == Some(0) {
        return Err(Error::argument(
            "--cells",
            "a mount needs at least one cell (got 0)",
        ));
    }
    let quantity = match args.kind {
        KindArg::Acceleration => FrfQuantity::Transmissibility(TransmissibilityKind::Acceleration),
        KindArg::Force => FrfQuantity::Transmissibility(TransmissibilityKind::Force),
        KindArg::Stiffness => FrfQuantity::DynamicStiffness,
    };
    Ok(FrfSettings {
        quantity,
        end: args.end.0,
        damping: args.damping.0,
        lumped_f_max_hz,
        frequencies_hz,
    })
}

/// Runs `mountsim frf`.
pub fn run(args: &FrfArgs) -> Result<()> {
    let settings = settings(args)?;
    let plot_file = match &args.output.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.output.force, "--plot")?),
        None => None,
    };
    let stiffness = settings.quantity == FrfQuantity::DynamicStiffness;
    let uff_file = match &args.uff {
        Some(_) if stiffness => return Err(Error::argument(
            "--uff",
            "writes transmissibilities (--kind acceleration or force), not the dynamic stiffness",
        )),
        Some(p) => {
            if let Some(plot) = &args.output.plot {
                check_distinct(&[("--uff", p), ("--plot", plot)])?;
            }
            Some(OutputFile::prepare(p, args.output.force)?)
        }
        None => None,
    };
    if stiffness && settings.end.mass_kg() != 0.0 {
        return Err(Error::argument(
            "--end",
            "the dynamic stiffness has the receiver end blocked and no end mass (leave --end free)",
        ));
    }
    let mut mounts = Vec::new();
    for path in &args.mounts {
        let mut mount = read_mount(path)?;
        if let Some(n) = args.cells {
            mount = mount
                .with_cells(n)
                .map_err(|e| Error::argument("--cells", e.reason))?;
        }
        mounts.push((path.clone(), mount));
    }

    let report = FrfReport::compute(&mounts, &settings)?;

    if let Some(file) = plot_file {
        file.draw(|path| match stiffness {
            false => plot::frf(
                path,
                &format!("{} transmissibility", report.kind),
                &report.magnitude_series(),
            ),
            true => plot::dynamic_stiffness(
                path,
                "dynamic stiffness, receiver end blocked",
                &report.stiffness_series(),
            ),
        })?;
    }
    if let Some(file) = uff_file {
        let text = crate::export::uff::uff58_text(&report.transmissibility_datasets())
            .map_err(|e| file.error(e))?;
        file.write_text(&text)?;
    }
    if args.output.json {
        print_json(&report)
    } else if args.output.csv {
        print_text(report.csv())
    } else {
        print_text(report.table())
    }
}
