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

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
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
    /// The checked mount named `name`. Field paths in errors are relative to this mount.
    pub fn to_mount(&self, name: &str) -> Result<Mount, MountError> {
        let materials = self.resolve_materials()?;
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

    fn resolve_materials(&self) -> Result<BTreeMap<String, Material>, MountError> {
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
            let material = Material {
                name: name.clone(),
                density_kg_m3: value(
                    "density_kg_m3",
                    spec.density_kg_m3,
                    base.as_ref().map(|b| b.density_kg_m3),
                )?,
                youngs_modulus_pa: value(
                    "youngs_modulus_pa",
                    spec.youngs_modulus_pa,
                    base.as_ref().map(|b| b.youngs_modulus_pa),
                )?,
                loss_factor: value(
                    "loss_factor",
                    spec.loss_factor,
                    base.as_ref().map(|b| b.loss_factor),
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
            if !(material.loss_factor.is_finite() && material.loss_factor >= 0.0) {
                return Err(MountError::new(
                    field("loss_factor"),
                    format!(
                        "must be finite and not negative (got {})",
                        material.loss_factor
                    ),
                ));
            }
            out.insert(name.clone(), material);
        }
        Ok(out)
    }
}

/// Reads the mount file at `path`; the mount is named after the file's stem.
pub fn read_mount(path: &Path) -> Result<Mount> {
    let file: MountFile = super::read_json(path)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mount".to_string());
    file.to_mount(&name)
        .map_err(|e| Error::field(path, e.field, e.reason))
}
