//! The frequency response of finite mounts: the transmissibility (acceleration or force) or
//! the dynamic stiffness of each mount on a frequency grid, from its continuum transfer
//! matrix and optionally from its lumped chain (docs/physics.md, section 2). `mountsim frf`
//! prints it, several mounts overlaid.

use std::path::PathBuf;

use std::fmt;

use serde::Serialize;

use super::text::{columns, mount_description, Column, NumberFormat};
use crate::error::{Error, Result};
use crate::export::uff::{AxisQuantity, Dataset58, Dof, FunctionType, Ordinates};
use crate::mount::{LumpedChain, LumpingRule, Mount, MountLumping, SegmentLumping};
use crate::plot::{FrfSeries, StiffnessSeries};
use crate::tmm::{
    dynamic_stiffness, loss_angle_deg, omega_rad_s, transmissibility, Damping, EndCondition,
    TransferMatrix, TransmissibilityKind, C64,
};

/// What is computed at each frequency.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrfQuantity {
    /// A transmissibility: acceleration (the engine end driven in motion) or force (a force
    /// on a top mass, the mount on a rigid base).
    Transmissibility(TransmissibilityKind),
    /// The dynamic stiffness with the receiver end blocked (ISO 10846): the blocked transfer
    /// stiffness `k21` and the driving-point stiffness `k11`.
    DynamicStiffness,
}

impl FrfQuantity {
    /// `acceleration`, `force` or `stiffness`.
    pub fn name(&self) -> &'static str {
        match self {
            FrfQuantity::Transmissibility(TransmissibilityKind::Acceleration) => "acceleration",
            FrfQuantity::Transmissibility(TransmissibilityKind::Force) => "force",
            FrfQuantity::DynamicStiffness => "stiffness",
        }
    }
}

/// How the curves are computed.
#[derive(Debug, Clone, PartialEq)]
pub struct FrfSettings {
    /// The quantity.
    pub quantity: FrfQuantity,
    /// The end load of a transmissibility (free for the dynamic stiffness, whose receiver
    /// end is blocked).
    pub end: EndCondition,
    /// The damping model of the materials without a relaxation law.
    pub damping: Damping,
    /// Add each mount's lumped chain derived for this `f_max`, Hz.
    pub lumped_f_max_hz: Option<f64>,
    /// The frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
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
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum CurvePoints {
    /// A transmissibility.
    Transmissibility(Vec<FrfPoint>),
    /// A dynamic stiffness.
    Stiffness(Vec<StiffnessPoint>),
}

impl CurvePoints {
    /// The number of frequencies.
    pub fn len(&self) -> usize {
        match self {
            CurvePoints::Transmissibility(p) => p.len(),
            CurvePoints::Stiffness(p) => p.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The frequency of point `i`, Hz.
    pub fn frequency_hz(&self, i: usize) -> f64 {
        match self {
            CurvePoints::Transmissibility(p) => p[i].frequency_hz,
            CurvePoints::Stiffness(p) => p[i].frequency_hz,
        }
    }

    /// Each quantity of the curve as a column: its name (the JSON field's) and its values.
    pub fn columns(&self) -> Vec<(&'static str, Vec<f64>)> {
        fn column<P>(
            points: &[P],
            name: &'static str,
            f: fn(&P) -> f64,
        ) -> (&'static str, Vec<f64>) {
            (name, points.iter().map(f).collect())
        }
        match self {
            CurvePoints::Transmissibility(p) => vec![
                column(p, "magnitude_db", |p| p.magnitude_db),
                column(p, "phase_deg", |p| p.phase_deg),
            ],
            CurvePoints::Stiffness(p) => vec![
                column(p, "transfer_stiffness_n_m", |p| p.transfer_stiffness_n_m),
                column(p, "transfer_loss_angle_deg", |p| p.transfer_loss_angle_deg),
                column(p, "driving_point_stiffness_n_m", |p| {
                    p.driving_point_stiffness_n_m
                }),
                column(p, "driving_point_loss_angle_deg", |p| {
                    p.driving_point_loss_angle_deg
                }),
            ],
        }
    }

    /// The points of the transfer matrices `t_of(omega)` on `settings`' grid.
    fn compute(settings: &FrfSettings, t_of: &dyn Fn(f64) -> TransferMatrix) -> CurvePoints {
        let grid = &settings.frequencies_hz;
        match settings.quantity {
            FrfQuantity::Transmissibility(kind) => CurvePoints::Transmissibility(
                grid.iter()
                    .map(|&f| {
                        let w = omega_rad_s(f);
                        let tr = transmissibility(&t_of(w), kind, settings.end, w);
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
            FrfQuantity::DynamicStiffness => CurvePoints::Stiffness(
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
    }
}

/// One curve.
#[derive(Debug, Clone, Serialize)]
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

impl FrfCurve {
    /// Whether it is a lumped chain's curve (drawn dashed).
    pub fn is_lumped(&self) -> bool {
        self.model == "lumped"
    }
}

/// The frequency responses of several mounts.
#[derive(Debug, Clone, Serialize)]
pub struct FrfReport {
    /// "acceleration", "force" or "stiffness".
    pub kind: String,
    /// The end load, kg (0 for free; always 0 for stiffness, whose receiver end is blocked).
    pub end_mass_kg: f64,
    /// The damping model.
    pub damping: String,
    /// The curves, in the order of the mounts (each lumped curve after its continuum one).
    pub curves: Vec<FrfCurve>,
    /// The quantity computed.
    #[serde(skip)]
    pub quantity: FrfQuantity,
    /// Each mount's one-line description ([`mount_description`]), for the table.
    #[serde(skip)]
    pub mount_descriptions: Vec<String>,
}

impl FrfReport {
    /// The curves of `mounts`, each given with the file it was read from: the continuum
    /// curve, then the lumped chain's if `settings` ask for one (a chain that cannot be
    /// built is an error naming the file and the lumping field).
    pub fn compute(mounts: &[(PathBuf, Mount)], settings: &FrfSettings) -> Result<FrfReport> {
        let mut curves = Vec::new();
        for (path, mount) in mounts {
            let file = path.display().to_string();
            curves.push(FrfCurve {
                label: format!("{} ({} cells)", mount.name(), mount.cells()),
                mount: mount.name().to_string(),
                file: file.clone(),
                cells: mount.cells(),
                model: "continuum".into(),
                element_counts: None,
                points: CurvePoints::compute(settings, &|w| {
                    mount.transfer_matrix(w, settings.damping)
                }),
            });
            if let Some(f_max_hz) = settings.lumped_f_max_hz {
                let lumping = MountLumping::automatic(mount, &LumpingRule::for_f_max(f_max_hz));
                let chain = LumpedChain::of_mount(mount, &lumping)
                    .map_err(|e| Error::field(path, e.field, e.reason))?;
                curves.push(FrfCurve {
                    label: format!("{} lumped (f_max {} Hz)", mount.name(), f_max_hz),
                    mount: mount.name().to_string(),
                    file,
                    cells: mount.cells(),
                    model: "lumped".into(),
                    element_counts: Some(
                        lumping.cell.iter().map(SegmentLumping::to_string).collect(),
                    ),
                    points: CurvePoints::compute(settings, &|w| {
                        chain.transfer_matrix(w, settings.damping)
                    }),
                });
            }
        }
        Ok(FrfReport {
            kind: settings.quantity.name().into(),
            end_mass_kg: settings.end.mass_kg(),
            damping: settings.damping.describe(),
            curves,
            quantity: settings.quantity,
            mount_descriptions: mounts.iter().map(|(_, m)| mount_description(m)).collect(),
        })
    }

    /// The transmissibility curves as magnitudes in dB against frequency (lumped dashed).
    pub fn magnitude_series(&self) -> Vec<FrfSeries> {
        self.curves
            .iter()
            .filter_map(|c| match &c.points {
                CurvePoints::Transmissibility(points) => Some(FrfSeries {
                    label: c.label.clone(),
                    points: points
                        .iter()
                        .map(|p| (p.frequency_hz, p.magnitude_db))
                        .collect(),
                    dashed: c.is_lumped(),
                }),
                CurvePoints::Stiffness(_) => None,
            })
            .collect()
    }

    /// The dynamic stiffness curves (lumped dashed).
    pub fn stiffness_series(&self) -> Vec<StiffnessSeries> {
        self.curves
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
                    dashed: c.is_lumped(),
                }),
                CurvePoints::Transmissibility(_) => None,
            })
            .collect()
    }

    /// The transmissibilities as UFF dataset 58: one dataset per curve, function type 5,
    /// abscissa frequency in Hz, complex ordinates; the mount is the entity, node 1 its
    /// engine end (driven: the reference) and node 2 its receiver end (the response). Empty
    /// for the dynamic stiffness.
    pub fn transmissibility_datasets(&self) -> Vec<Dataset58> {
        let (ordinate, denominator, what) = match self.quantity {
            FrfQuantity::Transmissibility(TransmissibilityKind::Force) => (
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
        self.curves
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
                        format!("damping {}; end mass {} kg", self.damping, self.end_mass_kg),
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
                            .map(|p| C64::new(p.real, p.imaginary))
                            .collect(),
                    ),
                }),
                CurvePoints::Stiffness(_) => None,
            })
            .collect()
    }
}

impl FrfReport {
    /// The table `mountsim frf` prints: each mount's description, then the curves side by
    /// side, one row per frequency, under a title and the curves' labels.
    pub fn table(&self) -> impl fmt::Display + '_ {
        fmt::from_fn(move |f| {
            for d in &self.mount_descriptions {
                writeln!(f, "{d}")?;
            }
            let Some(curves) = self.curve_columns() else {
                return Ok(());
            };
            match self.quantity {
                FrfQuantity::DynamicStiffness => writeln!(
                    f,
                    "dynamic stiffness (receiver end blocked), damping {}",
                    self.damping
                )?,
                _ => writeln!(
                    f,
                    "{} transmissibility, damping {}",
                    self.kind, self.damping
                )?,
            }
            for (i, c) in self.curves.iter().enumerate() {
                writeln!(f, "  [{}] {}", i + 1, c.label)?;
            }
            write!(f, "{}", columns(&curves, false))?;
            Ok(())
        })
    }

    /// The curves side by side as CSV, one row per frequency.
    pub fn csv(&self) -> impl fmt::Display + '_ {
        fmt::from_fn(move |f| {
            if let Some(curves) = self.curve_columns() {
                write!(f, "{}", columns(&curves, true))?;
            }
            Ok(())
        })
    }

    /// The frequency, then each curve's columns (none without a curve or a point).
    fn curve_columns(&self) -> Option<Vec<Column>> {
        let first = self.curves.first().filter(|c| !c.points.is_empty())?;
        let mut all = vec![Column {
            csv_name: "frequency_hz".into(),
            heading: "f Hz".into(),
            format: fixed(12, 3),
            values: (0..first.points.len())
                .map(|i| first.points.frequency_hz(i))
                .collect(),
        }];
        for (i, c) in self.curves.iter().enumerate() {
            for (j, (name, values)) in c.points.columns().into_iter().enumerate() {
                let (heading, format) = heading_of(name);
                all.push(Column {
                    csv_name: format!("{}_{}_{name}", c.mount, c.model),
                    // The curve's number heads its first column.
                    heading: match j {
                        0 => format!("[{}] {heading}", i + 1),
                        _ => heading,
                    },
                    format,
                    values,
                });
            }
        }
        Some(all)
    }
}

const fn fixed(width: usize, decimals: usize) -> NumberFormat {
    NumberFormat::Fixed { width, decimals }
}

/// A curve column's table heading and format (a column not listed keeps its name).
fn heading_of(name: &str) -> (String, NumberFormat) {
    let exp = NumberFormat::Exp {
        width: 12,
        decimals: 4,
    };
    let (heading, format) = match name {
        "magnitude_db" => ("dB", fixed(10, 3)),
        "phase_deg" => ("phase", fixed(9, 2)),
        "transfer_stiffness_n_m" => ("|k21| N/m", exp),
        "transfer_loss_angle_deg" => ("k21 deg", fixed(9, 2)),
        "driving_point_stiffness_n_m" => ("|k11| N/m", exp),
        "driving_point_loss_angle_deg" => ("k11 deg", fixed(9, 2)),
        other => (other, exp),
    };
    (heading.to_string(), format)
}
