//! The mount file: a cell of segments repeated `cells` times, with optional end segments,
//! and materials named from the built-in table or defined in the file.
//!
//! ```json
//! {
//!   "description": "the paper's Fig. 10 material-periodic mount",
//!   "cell": [
//!     { "material": "aluminium", "diameter_m": 0.050, "length_m": 0.020 },
//!     { "material": "rubber",    "diameter_m": 0.043, "length_m": 0.015 }
//!   ],
//!   "cells": 5
//! }
//! ```
//!
//! `materials` defines or overrides materials by name; an entry with `based_on` takes the
//! fields it does not give from that built-in material (for example, to change the rubber's
//! loss factor: `"materials": {"soft": {"based_on": "rubber", "loss_factor": 0.2}}`).
//!
//! An entry may carry a `viscoelastic` relaxation law (see [`crate::material::viscoelastic`]),
//! written in exactly one of three ways:
//!
//! ```json
//! "viscoelastic": { "relaxed_modulus_pa": 1.6e6,
//!                   "terms": [ { "modulus_pa": 2.0e5, "relaxation_time_s": 1.0e-3 } ] }
//! "viscoelastic": { "constant_loss_factor": { "band_hz": [10, 2000] } }
//! "viscoelastic": { "table": { "csv": "rubber-dma.csv", "band_hz": [10, 2000] } }
//! ```
//!
//! A constant-loss-factor fit takes `loss_factor` (default: the material's), `band_hz`,
//! `storage_modulus_pa` (default: the material's `youngs_modulus_pa`) held at
//! `at_frequency_hz` (default: the band's logarithmic centre), `tolerance` (largest relative
//! error in `E'` against the constant-Q target and in the loss factor, default 0.05) and
//! `terms_per_decade` (default 1). A table gives `points` inline
//! (`{"frequency_hz", "storage_modulus_pa", "loss_factor" | "loss_modulus_pa"}`) or a `csv`
//! file (resolved relative to the mount file; a header row naming the same columns, `#`
//! comments), with optional `band_hz` (default: the whole table), `tolerance` (default 0.05)
//! and `terms_per_decade` (default 2). With a law, the material's `youngs_modulus_pa` becomes
//! the law's relaxed modulus and its `loss_factor` only a nominal value.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::material::viscoelastic::{
    self, ConstantLossFactorSettings, ConstantLossFactorTarget, DmaPoint, Fit, FitError, FitReport,
    FitTolerance, PronySeries, PronyTerm, RelaxationTimes, TableFitSettings,
};
use crate::material::Material;
use crate::mount::{Mount, MountError};
use crate::tmm::Segment;

/// A mount as written in a file (or inline in a scene).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountFile {
    /// Free text: what the mount is and where it comes from.
    #[serde(default)]
    pub description: String,
    /// Materials defined or overridden by this file, by name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub materials: BTreeMap<String, MaterialSpec>,
    /// Segments before the first cell, at the engine side.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub engine_end: Vec<SegmentSpec>,
    /// The repeating cell, engine side first.
    pub cell: Vec<SegmentSpec>,
    /// The number of cells.
    pub cells: usize,
    /// Segments after the last cell, at the receiver side.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub receiver_end: Vec<SegmentSpec>,
}

/// A material defined in a file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// A built-in material whose values fill the fields not given here.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub based_on: Option<String>,
    /// Density, kg/m^3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_kg_m3: Option<f64>,
    /// Young's modulus, Pa.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub youngs_modulus_pa: Option<f64>,
    /// Loss factor (dimensionless).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss_factor: Option<f64>,
    /// A relaxation law: the material is then viscoelastic.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscoelastic: Option<ViscoelasticSpec>,
}

/// A relaxation law as written: explicit Prony terms, a constant-loss-factor fit, or a fit
/// to a table. Exactly one of the three.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViscoelasticSpec {
    /// The relaxed modulus `E_inf` of explicit terms, Pa.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relaxed_modulus_pa: Option<f64>,
    /// Explicit Maxwell branches `(E_j, tau_j)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terms: Option<Vec<PronyTerm>>,
    /// A fit to a constant loss factor over a band.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub constant_loss_factor: Option<ConstantLossFactorSpec>,
    /// A fit to a DMA table.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<TableSpec>,
}

/// The default tolerance of a fit: 5 % relative in `E'` and in the loss factor.
pub const DEFAULT_FIT_TOLERANCE: f64 = 0.05;
/// The default relaxation times per decade of a constant-loss-factor fit (five branches over
/// 10 Hz to 2 kHz; see [`crate::material`]).
pub const DEFAULT_CONSTANT_LOSS_TERMS_PER_DECADE: f64 = 1.0;
/// The default relaxation times per decade of a table fit.
pub const DEFAULT_TABLE_TERMS_PER_DECADE: f64 = 2.0;

/// A constant-loss-factor fit as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantLossFactorSpec {
    /// The loss factor; default the material's `loss_factor`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss_factor: Option<f64>,
    /// The band `[lo, hi]`, Hz.
    pub band_hz: [f64; 2],
    /// The storage modulus held, Pa; default the material's `youngs_modulus_pa`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub storage_modulus_pa: Option<f64>,
    /// Where it is held, Hz; default the band's logarithmic centre `sqrt(lo hi)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at_frequency_hz: Option<f64>,
    /// Largest relative error allowed in `E'` and in the loss factor; default 0.05.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// Relaxation times offered per decade; default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terms_per_decade: Option<f64>,
}

/// A table fit as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSpec {
    /// Inline rows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<TableRow>>,
    /// A CSV file, relative to the mount file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub csv: Option<String>,
    /// The band fitted `[lo, hi]`, Hz, inside the table; default the whole table.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub band_hz: Option<[f64; 2]>,
    /// Largest relative error allowed in `E'` and in the loss factor; default 0.05.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// Relaxation times offered per decade; default 2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terms_per_decade: Option<f64>,
}

/// One row of a DMA table: frequency, storage modulus, and the loss factor or the loss
/// modulus.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableRow {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Storage modulus `E'`, Pa.
    pub storage_modulus_pa: f64,
    /// Loss factor `E'' / E'`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss_factor: Option<f64>,
    /// Loss modulus `E''`, Pa.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss_modulus_pa: Option<f64>,
}

/// Where a material's relaxation law came from, with what its fit reached.
#[derive(Debug, Clone, PartialEq)]
pub enum LawSource {
    /// Explicit terms.
    Terms,
    /// A constant-loss-factor fit, its target and what it reached.
    ConstantLossFactor {
        /// The target fitted.
        target: ConstantLossFactorTarget,
        /// What the fit reached.
        report: FitReport,
    },
    /// A table fit, the table and what it reached.
    Table {
        /// The table's rows.
        points: Vec<DmaPoint>,
        /// What the fit reached.
        report: FitReport,
    },
}

/// A material of a mount file with the origin of its law (`None` for a hysteretic one).
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedMaterial {
    /// The checked material.
    pub material: Material,
    /// Where its law came from.
    pub source: Option<LawSource>,
}

/// One segment as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentSpec {
    /// A material name: built-in (`aluminium`, `steel`, `rubber`) or from `materials`.
    pub material: String,
    /// Diameter, m.
    pub diameter_m: f64,
    /// Length, m.
    pub length_m: f64,
}

impl MountFile {
    /// The checked mount named `name`. Field paths in errors are relative to this mount. A
    /// table's CSV file is resolved against the current directory; see
    /// [`MountFile::to_mount_in`].
    pub fn to_mount(&self, name: &str) -> Result<Mount, MountError> {
        self.to_mount_in(name, None)
    }

    /// The checked mount named `name`, with CSV files resolved relative to `folder` (the
    /// mount file's folder).
    pub fn to_mount_in(&self, name: &str, folder: Option<&Path>) -> Result<Mount, MountError> {
        let materials: BTreeMap<String, Material> = self
            .resolve_materials(folder)?
            .into_iter()
            .map(|(k, v)| (k, v.material))
            .collect();
        let segments = |group: &str, specs: &[SegmentSpec]| -> Result<Vec<Segment>, MountError> {
            specs
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let material = match materials.get(&s.material) {
                        Some(m) => m.clone(),
                        None => Material::builtin(&s.material).ok_or_else(|| {
                            MountError::new(
                                format!("{group}[{i}].material"),
                                format!(
                                    "unknown material \"{}\" (built-in: {}; others can be defined under \"materials\")",
                                    s.material,
                                    Material::BUILTIN_NAMES.join(", ")
                                ),
                            )
                        })?,
                    };
                    Ok(Segment {
                        material,
                        diameter_m: s.diameter_m,
                        length_m: s.length_m,
                    })
                })
                .collect()
        };
        Mount::new(
            name,
            segments("engine_end", &self.engine_end)?,
            segments("cell", &self.cell)?,
            self.cells,
            segments("receiver_end", &self.receiver_end)?,
        )
    }

    /// The materials the file defines, checked, with the origin of each relaxation law; CSV
    /// files resolved relative to `folder`.
    pub fn resolve_materials(
        &self,
        folder: Option<&Path>,
    ) -> Result<BTreeMap<String, ResolvedMaterial>, MountError> {
        let mut out = BTreeMap::new();
        for (name, spec) in &self.materials {
            let field = |f: &str| format!("materials.{name}.{f}");
            let base = match &spec.based_on {
                Some(b) => Some(Material::builtin(b).ok_or_else(|| {
                    MountError::new(
                        field("based_on"),
                        format!(
                            "unknown built-in material \"{b}\" (built-in: {})",
                            Material::BUILTIN_NAMES.join(", ")
                        ),
                    )
                })?),
                None => None,
            };
            let value = |f: &str, given: Option<f64>, from_base: Option<f64>| {
                given.or(from_base).ok_or_else(|| {
                    MountError::new(
                        field(f),
                        "missing (give it, or \"based_on\" a built-in material)",
                    )
                })
            };
            // A law written as terms or as a table brings its own moduli (and, unless one
            // is given, its own nominal loss factor).
            let law_has_moduli = spec
                .viscoelastic
                .as_ref()
                .is_some_and(|v| v.constant_loss_factor.is_none());
            let optional = |given: Option<f64>, from_base: Option<f64>| {
                given.or(from_base).or(law_has_moduli.then_some(1.0))
            };
            let mut material = Material {
                relaxation: None,
                name: name.clone(),
                density_kg_m3: value(
                    "density_kg_m3",
                    spec.density_kg_m3,
                    base.as_ref().map(|b| b.density_kg_m3),
                )?,
                youngs_modulus_pa: value(
                    "youngs_modulus_pa",
                    optional(
                        spec.youngs_modulus_pa,
                        base.as_ref().map(|b| b.youngs_modulus_pa),
                    ),
                    None,
                )?,
                loss_factor: value(
                    "loss_factor",
                    spec.loss_factor
                        .or(base.as_ref().map(|b| b.loss_factor))
                        .or(law_has_moduli.then_some(f64::NAN)),
                    None,
                )?,
            };
            for (f, v) in [
                ("density_kg_m3", material.density_kg_m3),
                ("youngs_modulus_pa", material.youngs_modulus_pa),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(MountError::new(
                        field(f),
                        format!("must be positive and finite (got {v})"),
                    ));
                }
            }
            if !(material.loss_factor.is_nan() && law_has_moduli
                || material.loss_factor.is_finite() && material.loss_factor >= 0.0)
            {
                return Err(MountError::new(
                    field("loss_factor"),
                    format!(
                        "must be finite and not negative (got {})",
                        material.loss_factor
                    ),
                ));
            }
            let mut source = None;
            if let Some(ve) = &spec.viscoelastic {
                let path = format!("materials.{name}.viscoelastic");
                let (law, origin) = resolve_law(ve, &path, spec, &material, folder)?;
                let nominal = match &origin {
                    LawSource::ConstantLossFactor { target, .. } => target.loss_factor,
                    _ if material.loss_factor.is_nan() => nominal_loss_factor(&law),
                    _ => material.loss_factor,
                };
                material =
                    Material::viscoelastic(name.clone(), material.density_kg_m3, law, nominal);
                source = Some(origin);
            }
            out.insert(name.clone(), ResolvedMaterial { material, source });
        }
        Ok(out)
    }
}

fn resolve_law(
    ve: &ViscoelasticSpec,
    path: &str,
    spec: &MaterialSpec,
    material: &Material,
    folder: Option<&Path>,
) -> Result<(PronySeries, LawSource), MountError> {
    let given = [
        ve.terms.is_some() || ve.relaxed_modulus_pa.is_some(),
        ve.constant_loss_factor.is_some(),
        ve.table.is_some(),
    ];
    if given.iter().filter(|&&g| g).count() != 1 {
        return Err(MountError::new(
            path,
            "give exactly one of: relaxed_modulus_pa with terms, constant_loss_factor, table",
        ));
    }
    let at = |f: &str| format!("{path}.{f}");
    if let Some(c) = &ve.constant_loss_factor {
        let group = at("constant_loss_factor");
        let field = |f: &str| format!("{group}.{f}");
        let [lo, hi] = c.band_hz;
        let target = ConstantLossFactorTarget {
            loss_factor: c.loss_factor.unwrap_or(material.loss_factor),
            band_lo_hz: lo,
            band_hi_hz: hi,
            storage_modulus_pa: c.storage_modulus_pa.unwrap_or(material.youngs_modulus_pa),
            at_frequency_hz: c.at_frequency_hz.unwrap_or_else(|| (lo * hi).sqrt()),
        };
        let settings = ConstantLossFactorSettings {
            relaxation_times: RelaxationTimes::PerDecade(
                c.terms_per_decade
                    .unwrap_or(DEFAULT_CONSTANT_LOSS_TERMS_PER_DECADE),
            ),
            ..Default::default()
        };
        let tolerance = FitTolerance::uniform(c.tolerance.unwrap_or(DEFAULT_FIT_TOLERANCE));
        let fit = viscoelastic::fit_constant_loss_factor_with(&target, &settings, tolerance)
            .map_err(|e| fit_error(&group, e, false))?;
        check_fit(&fit, &field("band_hz"))?;
        return Ok((
            fit.series,
            LawSource::ConstantLossFactor {
                target,
                report: fit.report,
            },
        ));
    }
    if let Some(t) = &ve.table {
        let group = at("table");
        if spec.youngs_modulus_pa.is_some() {
            return Err(MountError::new(
                format!(
                    "{}.youngs_modulus_pa",
                    path.trim_end_matches(".viscoelastic")
                ),
                "a material fitted to a table takes its moduli from the table: remove it",
            ));
        }
        let (points, csv_lines) = match (&t.points, &t.csv) {
            (Some(rows), None) => (table_points(rows, &format!("{group}.points"))?, None),
            (None, Some(csv)) => {
                let file = match folder {
                    Some(d) => d.join(csv),
                    None => std::path::PathBuf::from(csv),
                };
                let (points, lines) = read_table_csv(&file)
                    .map_err(|r| MountError::new(format!("{group}.csv"), r))?;
                (points, Some((file, lines)))
            }
            _ => return Err(MountError::new(group, "give exactly one of points and csv")),
        };
        let settings = TableFitSettings {
            relaxation_times: RelaxationTimes::PerDecade(
                t.terms_per_decade.unwrap_or(DEFAULT_TABLE_TERMS_PER_DECADE),
            ),
            band_hz: t.band_hz,
            ..Default::default()
        };
        let tolerance = FitTolerance::uniform(t.tolerance.unwrap_or(DEFAULT_FIT_TOLERANCE));
        let fit =
            viscoelastic::fit_table(&points, &settings, tolerance).map_err(
                |e| match &csv_lines {
                    None => fit_error(&group, e, false),
                    Some((file, lines)) => {
                        let row = match &e {
                            FitError::InvalidTableEntry { index, .. }
                            | FitError::UnsortedTable { index, .. }
                            | FitError::DuplicateFrequency { index, .. } => lines.get(*index),
                            _ => None,
                        };
                        let mut err = fit_error(&group, e, true);
                        err.reason = match row {
                            Some(line) => format!("{}:{line}: {}", file.display(), err.reason),
                            None => format!("{}: {}", file.display(), err.reason),
                        };
                        err
                    }
                },
            )?;
        check_fit(&fit, &group)?;
        return Ok((
            fit.series,
            LawSource::Table {
                points,
                report: fit.report,
            },
        ));
    }
    // Explicit terms.
    if spec.youngs_modulus_pa.is_some() {
        return Err(MountError::new(
            format!("{}.youngs_modulus_pa", path.trim_end_matches(".viscoelastic")),
            "a viscoelastic material's static modulus is viscoelastic.relaxed_modulus_pa: remove it",
        ));
    }
    let relaxed = ve.relaxed_modulus_pa.ok_or_else(|| {
        MountError::new(
            at("relaxed_modulus_pa"),
            "missing (the relaxed modulus E_inf, Pa)",
        )
    })?;
    let law = PronySeries {
        relaxed_modulus_pa: relaxed,
        terms: ve.terms.clone().unwrap_or_default(),
    };
    law.validate().map_err(|e| {
        MountError::new(
            at(&e.field.to_string()),
            format!("{} (got {})", e.requirement, e.value),
        )
    })?;
    Ok((law, LawSource::Terms))
}

/// The loss factor of `law` at the logarithmic centre of its relaxation times (zero without
/// a branch): the nominal loss factor of a material written as terms or a table.
fn nominal_loss_factor(law: &PronySeries) -> f64 {
    let taus = law.terms.iter().map(|t| t.relaxation_time_s);
    let (lo, hi) = taus.fold((f64::INFINITY, 0.0f64), |(lo, hi), t| {
        (lo.min(t), hi.max(t))
    });
    if law.terms.is_empty() {
        return 0.0;
    }
    let centre_hz = 1.0 / (std::f64::consts::TAU * (lo * hi).sqrt());
    law.loss_factor(centre_hz)
}

/// A fitted law whose moduli leave the physical range of a segment is refused here, where
/// the field is known.
fn check_fit(fit: &Fit, field: &str) -> Result<(), MountError> {
    let law = &fit.series;
    if !(law.relaxed_modulus_pa.is_finite()
        && law.relaxed_modulus_pa > 0.0
        && law.glassy_modulus_pa().is_finite())
    {
        return Err(MountError::new(
            field,
            format!(
                "the fit gave a relaxed modulus of {} Pa and a glassy one of {} Pa",
                law.relaxed_modulus_pa,
                law.glassy_modulus_pa()
            ),
        ));
    }
    Ok(())
}

/// A fit's error under the field path `group` of its spec. Table rows are `points[i]` of the
/// inline table, or data row `i` (from 0) of the CSV file.
fn fit_error(group: &str, e: FitError, from_csv: bool) -> MountError {
    let rows = if from_csv { "csv" } else { "points" };
    let reason = e.to_string();
    let field = match &e {
        FitError::InvalidArgument { field, .. } => match *field {
            "band_lo_hz" | "band_hi_hz" => format!("{group}.band_hz"),
            "relaxation_times" | "terms" => format!("{group}.terms_per_decade"),
            "tolerance" | "storage_modulus_rel" | "loss_factor_rel" => format!("{group}.tolerance"),
            other => format!("{group}.{other}"),
        },
        FitError::InvalidTableEntry { index, field, .. } if !from_csv => {
            format!("{group}.points[{index}].{field}")
        }
        FitError::UnsortedTable { index, .. } | FitError::DuplicateFrequency { index, .. }
            if !from_csv =>
        {
            format!("{group}.points[{index}].frequency_hz")
        }
        FitError::InvalidTableEntry { .. }
        | FitError::UnsortedTable { .. }
        | FitError::DuplicateFrequency { .. } => format!("{group}.{rows}"),
        FitError::TooFewPoints { .. } => format!("{group}.{rows}"),
        FitError::BandOutsideTable { .. } => format!("{group}.band_hz"),
        FitError::ToleranceMissed { .. } => format!("{group}.tolerance"),
        FitError::NoRelaxedModulus | FitError::Nnls(_) => group.to_string(),
    };
    MountError::new(field, reason)
}

fn table_points(rows: &[TableRow], field: &str) -> Result<Vec<DmaPoint>, MountError> {
    rows.iter()
        .enumerate()
        .map(|(i, r)| match (r.loss_factor, r.loss_modulus_pa) {
            (Some(eta), None) => Ok(DmaPoint::with_loss_factor(
                r.frequency_hz,
                r.storage_modulus_pa,
                eta,
            )),
            (None, Some(loss)) => Ok(DmaPoint::with_loss_modulus(
                r.frequency_hz,
                r.storage_modulus_pa,
                loss,
            )),
            _ => Err(MountError::new(
                format!("{field}[{i}]"),
                "give exactly one of loss_factor and loss_modulus_pa",
            )),
        })
        .collect()
}

/// Reads a DMA table: a header row `frequency_hz,storage_modulus_pa,loss_factor` (or
/// `loss_modulus_pa` last), then one row per frequency; blank lines and lines starting with
/// `#` are skipped. Returns the rows and the 1-based line of each; the error is a reason
/// naming the file and its line.
fn read_table_csv(path: &Path) -> std::result::Result<(Vec<DmaPoint>, Vec<usize>), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (header_line, header) = lines.next().ok_or_else(|| {
        format!(
            "{}: empty: it needs a header row and data rows",
            path.display()
        )
    })?;
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let loss_is_modulus = match columns.as_slice() {
        ["frequency_hz", "storage_modulus_pa", "loss_factor"] => false,
        ["frequency_hz", "storage_modulus_pa", "loss_modulus_pa"] => true,
        _ => {
            return Err(format!(
                "{}:{header_line}: the header must be frequency_hz,storage_modulus_pa,loss_factor \
                 or frequency_hz,storage_modulus_pa,loss_modulus_pa (got \"{header}\")",
                path.display()
            ))
        }
    };
    let mut points = Vec::new();
    let mut line_numbers = Vec::new();
    for (line, row) in lines {
        line_numbers.push(line);
        let values: Vec<&str> = row.split(',').map(str::trim).collect();
        if values.len() != 3 {
            return Err(format!(
                "{}:{line}: {} values, the header names 3",
                path.display(),
                values.len()
            ));
        }
        let mut v = [0.0; 3];
        for (k, text) in values.iter().enumerate() {
            v[k] = text.parse::<f64>().map_err(|_| {
                format!(
                    "{}:{line}: {}: \"{text}\" is not a number",
                    path.display(),
                    columns[k]
                )
            })?;
        }
        points.push(if loss_is_modulus {
            DmaPoint::with_loss_modulus(v[0], v[1], v[2])
        } else {
            DmaPoint::with_loss_factor(v[0], v[1], v[2])
        });
    }
    Ok((points, line_numbers))
}

/// Reads the mount file at `path`; the mount is named after the file's stem.
pub fn read_mount(path: &Path) -> Result<Mount> {
    let file: MountFile = super::read_json(path)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mount".to_string());
    file.to_mount_in(&name, path.parent())
        .map_err(|e| Error::field(path, e.field, e.reason))
}
