//! `mountsim frf`: the transmissibility or the dynamic stiffness of finite mounts
//! (docs/physics.md, section 2), several overlaid, continuum and optionally lumped.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use serde::Serialize;

use super::args::{check_lumped, DampingArg, EndArg, FrequencyArgs, OutputArgs};
use super::bands::describe_mount;
use super::output::{outln, print_json, OutputFile};
use crate::error::{Error, Result};
use crate::mount::{LumpedChain, LumpingRule, MountLumping, SegmentLumping};
use crate::plot::{self, FrfSeries, StiffnessSeries};
use crate::scene::read_mount;
use crate::tmm::{
    dynamic_stiffness, loss_angle_deg, omega_rad_s, transmissibility, TransferMatrix,
    TransmissibilityKind,
};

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

/// One frequency of a transmissibility curve.
#[derive(Debug, Clone, Serialize)]
pub struct FrfPoint {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// 20 log10 |TR|, dB.
    pub magnitude_db: f64,
    /// arg TR, degrees.
    pub phase_deg: f64,
    /// Re TR.
    pub real: f64,
    /// Im TR.
    pub imaginary: f64,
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
    pub points: CurvePoints,
}

/// One frequency of a dynamic stiffness curve (receiver end blocked).
#[derive(Debug, Clone, Serialize)]
pub struct StiffnessPoint {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// |k21|, the blocked transfer stiffness, N/m.
    pub transfer_stiffness_n_m: f64,
    /// arg k21, degrees.
    pub transfer_loss_angle_deg: f64,
    /// |k11|, the driving-point stiffness, N/m.
    pub driving_point_stiffness_n_m: f64,
    /// arg k11, degrees.
    pub driving_point_loss_angle_deg: f64,
}

/// The points of a curve: a transmissibility or a dynamic stiffness.
#[derive(Debug, Serialize)]
#[serde(untagged)]
pub enum CurvePoints {
    /// `--kind acceleration | force`.
    Transmissibility(Vec<FrfPoint>),
    /// `--kind stiffness`.
    Stiffness(Vec<StiffnessPoint>),
}

impl CurvePoints {
    fn len(&self) -> usize {
        match self {
            CurvePoints::Transmissibility(p) => p.len(),
            CurvePoints::Stiffness(p) => p.len(),
        }
    }
}

/// The whole report of `mountsim frf`.
#[derive(Debug, Serialize)]
pub struct FrfReport {
    /// "acceleration", "force" or "stiffness".
    pub kind: String,
    /// The end load, kg (0 for free; always 0 for stiffness, whose receiver end is blocked).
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
    let uff_file = match &args.uff {
        Some(p) => {
            if args.kind == KindArg::Stiffness {
                return Err(Error::argument(
                    "--uff",
                    "writes transmissibilities (--kind acceleration or force), not the dynamic stiffness",
                ));
            }
            if let Some(plot) = &args.output.plot {
                super::output::check_distinct(&[("--uff", p), ("--plot", plot)])?;
            }
            Some(OutputFile::prepare(p, args.output.force)?)
        }
        None => None,
    };
    let kind = match args.kind {
        KindArg::Acceleration => Some(TransmissibilityKind::Acceleration),
        KindArg::Force => Some(TransmissibilityKind::Force),
        KindArg::Stiffness => None,
    };
    let end = args.end.0;
    if kind.is_none() && end.mass_kg() != 0.0 {
        return Err(Error::argument(
            "--end",
            "the dynamic stiffness has the receiver end blocked and no end mass (leave --end free)",
        ));
    }
    let damping = args.damping.0;
    let curve_points = |t_of: &dyn Fn(f64) -> TransferMatrix| -> CurvePoints {
        match kind {
            Some(kind) => CurvePoints::Transmissibility(
                grid.iter()
                    .map(|&f| {
                        let w = omega_rad_s(f);
                        let tr = transmissibility(&t_of(w), kind, end, w);
                        FrfPoint {
                            frequency_hz: f,
                            magnitude_db: 20.0 * tr.norm().log10(),
                            phase_deg: tr.arg().to_degrees(),
                            real: tr.re,
                            imaginary: tr.im,
                        }
                    })
                    .collect(),
            ),
            None => CurvePoints::Stiffness(
                grid.iter()
                    .map(|&f| {
                        let k = dynamic_stiffness(&t_of(omega_rad_s(f)));
                        StiffnessPoint {
                            frequency_hz: f,
                            transfer_stiffness_n_m: k.transfer_n_m.norm(),
                            transfer_loss_angle_deg: loss_angle_deg(k.transfer_n_m),
                            driving_point_stiffness_n_m: k.driving_point_n_m.norm(),
                            driving_point_loss_angle_deg: loss_angle_deg(k.driving_point_n_m),
                        }
                    })
                    .collect(),
            ),
        }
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
            Some(TransmissibilityKind::Acceleration) => "acceleration".into(),
            Some(TransmissibilityKind::Force) => "force".into(),
            None => "stiffness".into(),
        },
        end_mass_kg: end.mass_kg(),
        damping: args.damping.describe(),
        curves,
    };

    if let Some(file) = plot_file {
        let drawn = match kind {
            Some(_) => {
                let series: Vec<FrfSeries> = report
                    .curves
                    .iter()
                    .filter_map(|c| match &c.points {
                        CurvePoints::Transmissibility(points) => Some(FrfSeries {
                            label: c.label.clone(),
                            points: points
                                .iter()
                                .map(|p| (p.frequency_hz, p.magnitude_db))
                                .collect(),
                            dashed: c.model == "lumped",
                        }),
                        CurvePoints::Stiffness(_) => None,
                    })
                    .collect();
                let title = format!("{} transmissibility", report.kind);
                plot::frf(file.partial_path(), &title, &series)
            }
            None => {
                let series: Vec<StiffnessSeries> = report
                    .curves
                    .iter()
                    .filter_map(|c| match &c.points {
                        CurvePoints::Stiffness(points) => Some(StiffnessSeries {
                            label: c.label.clone(),
                            points: points
                                .iter()
                                .map(|p| {
                                    [
                                        p.frequency_hz,
                                        p.transfer_stiffness_n_m,
                                        p.transfer_loss_angle_deg,
                                        p.driving_point_stiffness_n_m,
                                        p.driving_point_loss_angle_deg,
                                    ]
                                })
                                .collect(),
                            dashed: c.model == "lumped",
                        }),
                        CurvePoints::Transmissibility(_) => None,
                    })
                    .collect();
                plot::dynamic_stiffness(
                    file.partial_path(),
                    "dynamic stiffness, receiver end blocked",
                    &series,
                )
            }
        };
        drawn.map_err(|reason| file.error(reason))?;
        let path = file.commit()?;
        eprintln!("wrote {}", path.display());
    }

    if let Some(file) = uff_file {
        let text = frf_uff(&report, kind).map_err(|e| file.error(e))?;
        file.write_all(text.as_bytes())?;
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

/// The columns of one curve at point `i`: `(CSV name suffix, table heading, value, table
/// format)`.
fn columns(points: &CurvePoints, i: usize) -> Vec<(&'static str, &'static str, f64, Fmt)> {
    match points {
        CurvePoints::Transmissibility(p) => vec![
            ("magnitude_db", "dB", p[i].magnitude_db, Fmt::Fixed(3)),
            ("phase_deg", "phase", p[i].phase_deg, Fmt::Fixed(2)),
        ],
        CurvePoints::Stiffness(p) => vec![
            (
                "transfer_stiffness_n_m",
                "|k21| N/m",
                p[i].transfer_stiffness_n_m,
                Fmt::Exp,
            ),
            (
                "transfer_loss_angle_deg",
                "k21 deg",
                p[i].transfer_loss_angle_deg,
                Fmt::Fixed(2),
            ),
            (
                "driving_point_stiffness_n_m",
                "|k11| N/m",
                p[i].driving_point_stiffness_n_m,
                Fmt::Exp,
            ),
            (
                "driving_point_loss_angle_deg",
                "k11 deg",
                p[i].driving_point_loss_angle_deg,
                Fmt::Fixed(2),
            ),
        ],
    }
}

#[derive(Clone, Copy)]
enum Fmt {
    Fixed(usize),
    Exp,
}

fn frequency_at(points: &CurvePoints, i: usize) -> f64 {
    match points {
        CurvePoints::Transmissibility(p) => p[i].frequency_hz,
        CurvePoints::Stiffness(p) => p[i].frequency_hz,
    }
}

fn print_rows(report: &FrfReport, csv: bool) -> Result<()> {
    let Some(first) = report.curves.first() else {
        return Ok(());
    };
    let n = first.points.len();
    if n == 0 {
        return Ok(());
    }
    if csv {
        let mut header = vec!["frequency_hz".to_string()];
        for c in &report.curves {
            let tag = format!("{}_{}", c.mount, c.model);
            for (name, ..) in columns(&c.points, 0) {
                header.push(format!("{tag}_{name}"));
            }
        }
        outln!("{}", header.join(","));
    } else {
        if report.kind == "stiffness" {
            outln!(
                "dynamic stiffness (receiver end blocked), damping {}",
                report.damping
            );
        } else {
            outln!(
                "{} transmissibility, damping {}",
                report.kind,
                report.damping
            );
        }
        for (i, c) in report.curves.iter().enumerate() {
            outln!("  [{}] {}", i + 1, c.label);
        }
        let mut header = format!("{:>12}", "f Hz");
        for (i, c) in report.curves.iter().enumerate() {
            for (j, (_, heading, _, fmt)) in columns(&c.points, 0).into_iter().enumerate() {
                let text = if j == 0 {
                    format!("[{}] {heading}", i + 1)
                } else {
                    heading.to_string()
                };
                header.push_str(&format!(" {text:>width$}", width = width(fmt)));
            }
        }
        outln!("{header}");
    }
    for i in 0..n {
        let f = frequency_at(&first.points, i);
        if csv {
            let mut row = vec![f.to_string()];
            for c in &report.curves {
                for (_, _, v, _) in columns(&c.points, i) {
                    row.push(v.to_string());
                }
            }
            outln!("{}", row.join(","));
        } else {
            let mut row = format!("{f:>12.3}");
            for c in &report.curves {
                for (_, _, v, fmt) in columns(&c.points, i) {
                    let w = width(fmt);
                    match fmt {
                        Fmt::Fixed(d) => row.push_str(&format!(" {v:>w$.d$}")),
                        Fmt::Exp => row.push_str(&format!(" {v:>w$.4e}")),
                    }
                }
            }
            outln!("{row}");
        }
    }
    Ok(())
}

fn width(fmt: Fmt) -> usize {
    match fmt {
        Fmt::Fixed(2) => 9,
        Fmt::Fixed(_) => 10,
        Fmt::Exp => 12,
    }
}

/// The report's transmissibilities as UFF dataset 58: one dataset per curve, function type
/// 5, abscissa frequency in Hz, complex ordinates; the mount is the entity, node 1 its
/// engine end (driven: the reference) and node 2 its receiver end (the response).
fn frf_uff(
    report: &FrfReport,
    kind: Option<TransmissibilityKind>,
) -> std::result::Result<String, crate::export::uff::UffError> {
    use crate::export::uff::{self, AxisQuantity, Dataset58, Dof, FunctionType, Ordinates};
    let (ordinate, denominator, what) = match kind {
        Some(TransmissibilityKind::Force) => (
            AxisQuantity::ReactionForce,
            AxisQuantity::ExcitationForce,
            "force transmissibility F_base / F",
        ),
        _ => (
            AxisQuantity::Acceleration,
            AxisQuantity::Acceleration,
            "acceleration transmissibility a_N / a_0",
        ),
    };
    let datasets: Vec<Dataset58> = report
        .curves
        .iter()
        .filter_map(|c| match &c.points {
            CurvePoints::Transmissibility(points) => Some(Dataset58 {
                ids: vec![
                    format!("mountsim frf: {what}, {}", c.label),
                    format!(
                        "mount {} ({} model, {} cells), file {}",
                        c.mount, c.model, c.cells, c.file
                    ),
                    format!(
                        "response: node 2, receiver end of {}; reference: node 1, engine end",
                        c.mount
                    ),
                    format!(
                        "damping {}; end mass {} kg",
                        report.damping, report.end_mass_kg
                    ),
                    format!("mountsim {}", env!("CARGO_PKG_VERSION")),
                ],
                function: FunctionType::Transmissibility,
                response: Dof {
                    entity: c.mount.clone(),
                    node: 2,
                    direction: 0,
                },
                reference: Dof {
                    entity: c.mount.clone(),
                    node: 1,
                    direction: 0,
                },
                abscissa: AxisQuantity::Frequency,
                ordinate,
                denominator,
                x: points.iter().map(|p| p.frequency_hz).collect(),
                data: Ordinates::Complex(
                    points
                        .iter()
                        .map(|p| crate::tmm::C64::new(p.real, p.imaginary))
                        .collect(),
                ),
            }),
            CurvePoints::Stiffness(_) => None,
        })
        .collect();
    uff::uff58_text(&datasets)
}
