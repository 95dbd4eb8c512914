//! `mountsim frf`: the transmissibility of finite mounts (docs/physics.md, section 2), several
//! overlaid, continuum and optionally lumped.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use serde::Serialize;

use super::args::{check_lumped, DampingArg, EndArg, FrequencyArgs, OutputArgs};
use super::bands::describe_mount;
use super::output::{outln, print_json, OutputFile};
use crate::error::{Error, Result};
use crate::mount::{LumpedChain, LumpingRule, MountLumping, SegmentLumping};
use crate::plot::{self, FrfSeries};
use crate::scene::read_mount;
use crate::tmm::{omega_rad_s, transmissibility, TransferMatrix, TransmissibilityKind};

/// Which transmissibility (`--kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum KindArg {
    /// a_N / a_0: the engine end driven in motion, the other end free or carrying --end.
    Acceleration,
    /// F_base / F: a force on the top mass given by --end (free: none), the other end on a
    /// rigid base.
    Force,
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
    /// Acceleration or force transmissibility.
    #[arg(long, value_enum, default_value_t = KindArg::Acceleration)]
    kind: KindArg,
    /// Add each mount's lumped chain derived for this f_max, Hz.
    #[arg(long, value_name = "F_MAX_HZ")]
    lumped: Option<f64>,
    /// Damping model: none, hysteretic, or viscous:REF_HZ.
    #[arg(long, default_value = "hysteretic", value_name = "MODEL")]
    damping: DampingArg,
    #[command(flatten)]
    frequencies: FrequencyArgs,
    #[command(flatten)]
    output: OutputArgs,
}

/// One frequency of a transmissibility curve.
#[derive(Debug, Clone, Serialize)]
pub struct FrfPoint {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// 20 log10 |TR|, dB.
    pub magnitude_db: f64,
    /// arg TR, degrees.
    pub phase_deg: f64,
}

/// One curve.
#[derive(Debug, Serialize)]
pub struct FrfCurve {
    /// The curve's label.
    pub label: String,
    /// The mount's name.
    pub mount: String,
    /// The file it was read from.
    pub file: String,
    /// Cells used.
    pub cells: usize,
    /// "continuum" or "lumped".
    pub model: String,
    /// For a lumped curve, the element counts per cell segment.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub element_counts: Option<Vec<String>>,
    /// The points.
    pub points: Vec<FrfPoint>,
}

/// The whole report of `mountsim frf`.
#[derive(Debug, Serialize)]
pub struct FrfReport {
    /// "acceleration" or "force".
    pub kind: String,
    /// The end load, kg (0 for free).
    pub end_mass_kg: f64,
    /// The damping model.
    pub damping: String,
    /// The curves, in the order of the files (each lumped curve after its continuum one).
    pub curves: Vec<FrfCurve>,
}

/// Runs `mountsim frf`.
pub fn run(args: &FrfArgs) -> Result<()> {
    let grid = args.frequencies.grid()?;
    let lumped_f_max = check_lumped(args.lumped)?;
    if args.cells == Some(0) {
        return Err(Error::argument(
            "--cells",
            "a mount needs at least one cell (got 0)",
        ));
    }
    let plot_file = match &args.output.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.output.force, "--plot")?),
        None => None,
    };
    let kind = match args.kind {
        KindArg::Acceleration => TransmissibilityKind::Acceleration,
        KindArg::Force => TransmissibilityKind::Force,
    };
    let end = args.end.0;
    let damping = args.damping.0;
    let curve_points = |t_of: &dyn Fn(f64) -> TransferMatrix| -> Vec<FrfPoint> {
        grid.iter()
            .map(|&f| {
                let w = omega_rad_s(f);
                let tr = transmissibility(&t_of(w), kind, end, w);
                FrfPoint {
                    frequency_hz: f,
                    magnitude_db: 20.0 * tr.norm().log10(),
                    phase_deg: tr.arg().to_degrees(),
                }
            })
            .collect()
    };

    let mut curves = Vec::new();
    for path in &args.mounts {
        let mut mount = read_mount(path)?;
        if let Some(n) = args.cells {
            mount = mount
                .with_cells(n)
                .map_err(|e| Error::argument("--cells", e.reason))?;
        }
        if !args.output.json && !args.output.csv {
            outln!("{}", describe_mount(&mount));
        }
        curves.push(FrfCurve {
            label: format!("{} ({} cells)", mount.name(), mount.cells()),
            mount: mount.name().to_string(),
            file: path.display().to_string(),
            cells: mount.cells(),
            model: "continuum".into(),
            element_counts: None,
            points: curve_points(&|w| mount.transfer_matrix(w, damping)),
        });
        if let Some(f_max_hz) = lumped_f_max {
            let lumping = MountLumping::automatic(&mount, &LumpingRule::for_f_max(f_max_hz));
            let chain = LumpedChain::of_mount(&mount, &lumping)
                .map_err(|e| Error::field(path, e.field, e.reason))?;
            curves.push(FrfCurve {
                label: format!("{} lumped (f_max {} Hz)", mount.name(), f_max_hz),
                mount: mount.name().to_string(),
                file: path.display().to_string(),
                cells: mount.cells(),
                model: "lumped".into(),
                element_counts: Some(lumping.cell.iter().map(SegmentLumping::to_string).collect()),
                points: curve_points(&|w| chain.transfer_matrix(w, damping)),
            });
        }
    }

    let report = FrfReport {
        kind: match kind {
            TransmissibilityKind::Acceleration => "acceleration".into(),
            TransmissibilityKind::Force => "force".into(),
        },
        end_mass_kg: end.mass_kg(),
        damping: args.damping.describe(),
        curves,
    };

    if let Some(file) = plot_file {
        let series: Vec<FrfSeries> = report
            .curves
            .iter()
            .map(|c| FrfSeries {
                label: c.label.clone(),
                points: c
                    .points
                    .iter()
                    .map(|p| (p.frequency_hz, p.magnitude_db))
                    .collect(),
                dashed: c.model == "lumped",
            })
            .collect();
        let title = format!("{} transmissibility", report.kind);
        plot::frf(file.partial_path(), &title, &series).map_err(|reason| Error::Write {
            path: file.target().to_path_buf(),
            reason,
        })?;
        let path = file.commit()?;
        eprintln!("wrote {}", path.display());
    }

    if args.output.json {
        print_json(&report)?;
    } else {
        print_rows(&report, args.output.csv)?;
    }
    Ok(())
}

fn print_rows(report: &FrfReport, csv: bool) -> Result<()> {
    if csv {
        let mut header = vec!["frequency_hz".to_string()];
        for c in &report.curves {
            let tag = format!("{}_{}", c.mount, c.model);
            header.push(format!("{tag}_magnitude_db"));
            header.push(format!("{tag}_phase_deg"));
        }
        outln!("{}", header.join(","));
    } else {
        outln!(
            "{} transmissibility, damping {}",
            report.kind,
            report.damping
        );
        for (i, c) in report.curves.iter().enumerate() {
            outln!("  [{}] {}", i + 1, c.label);
        }
        let mut header = format!("{:>12}", "f Hz");
        for i in 0..report.curves.len() {
            header.push_str(&format!(
                " {:>10} {:>9}",
                format!("[{}] dB", i + 1),
                "phase"
            ));
        }
        outln!("{header}");
    }
    let n = report.curves.first().map_or(0, |c| c.points.len());
    for i in 0..n {
        let f = report.curves[0].points[i].frequency_hz;
        if csv {
            let mut row = vec![f.to_string()];
            for c in &report.curves {
                row.push(c.points[i].magnitude_db.to_string());
                row.push(c.points[i].phase_deg.to_string());
            }
            outln!("{}", row.join(","));
        } else {
            let mut row = format!("{f:>12.3}");
            for c in &report.curves {
                row.push_str(&format!(
                    " {:>10.3} {:>9.2}",
                    c.points[i].magnitude_db, c.points[i].phase_deg
                ));
            }
            outln!("{row}");
        }
    }
    Ok(())
}
