//! The design spec: the scene to design for, the design variables and their bounds, the
//! constraints, the objective and the search settings, as written ([`DesignSpecFile`]) and
//! checked ([`DesignProblem`]).
//!
//! ```json
//! {
//!   "scene": "standard-plain-runup.json",
//!   "baselines": { "plain rubber": "mounts/plain-rubber.json" },
//!   "cells": [1, 6],
//!   "cell": [
//!     { "materials": ["aluminium", "steel"], "diameter_m": [0.02, 0.06], "length_m": [0.002, 0.04] },
//!     { "materials": ["rubber"], "diameter_m": [0.03, 0.06], "length_m": [0.003, 0.2],
//!       "length_from_static_stiffness": true }
//!   ],
//!   "lumping_f_max_hz": 2000,
//!   "constraints": { "static_stiffness": { "of_mount": "mounts/plain-rubber.json", "rtol": 0.05 },
//!                    "max_static_strain": 0.10, "max_length_m": 0.2 },
//!   "objective": { "transmitted_rms": { "rpm": [1000, 6000] } },
//!   "search": { "samples": 256, "seed": 1 }
//! }
//! ```
//!
//! Paths are relative to the spec's folder.
//!
//! A spec may define materials of its own under `"materials"`, exactly as a mount file does
//! (for example a viscoelastic rubber, `based_on: "rubber"` with a relaxation law); the
//! segments' `materials` lists then name them beside the built-in ones, and every candidate's
//! mount file carries the definitions.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::material::Material;
use crate::mount::MAX_CELLS;
use crate::scene::{read_json, read_mount, MaterialSpec, MountFile, SceneFile};

/// A design spec as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSpecFile {
    /// What the study is for.
    #[serde(default)]
    pub description: String,
    /// The scene to design for (its mounts are replaced by each candidate).
    pub scene: String,
    /// Mount files evaluated as candidates beside the search, by label.
    #[serde(default)]
    pub baselines: BTreeMap<String, String>,
    /// Materials defined by the spec, by name, as in a mount file's `materials`; the
    /// segments may choose them beside the built-in ones.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub materials: BTreeMap<String, MaterialSpec>,
    /// The number of cells, `[min, max]`.
    pub cells: [usize; 2],
    /// The segments of the cell, engine side first, each with its own variables.
    pub cell: Vec<SegmentVariableSpec>,
    /// Every candidate is lumped automatically for this f_max, Hz (the baselines too).
    pub lumping_f_max_hz: f64,
    /// The constraints.
    pub constraints: ConstraintsSpec,
    /// What to minimise.
    pub objective: ObjectiveSpec,
    /// How to search.
    #[serde(default)]
    pub search: SearchSpec,
}

/// One segment's variables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentVariableSpec {
    /// The materials it may be made of (built-in names, or the spec's own).
    pub materials: Vec<String>,
    /// Diameter bounds `[min, max]`, m.
    pub diameter_m: [f64; 2],
    /// Length bounds `[min, max]`, m.
    pub length_m: [f64; 2],
    /// The length is not searched but solved so that the mount has exactly the static
    /// stiffness of `constraints.static_stiffness` (at most one segment; a candidate whose
    /// solved length falls outside `length_m` violates those bounds).
    #[serde(default)]
    pub length_from_static_stiffness: bool,
}

/// The constraints as written; absent ones do not apply.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsSpec {
    /// The static stiffness to hold.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub static_stiffness: Option<StiffnessSpec>,
    /// The largest static deflection of a mount under the engine's weight, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_static_deflection_m: Option<f64>,
    /// The largest static compressive strain of any segment (beyond about 10 % a linear
    /// rubber model is a fiction). Default 0.10.
    #[serde(default = "default_strain")]
    pub max_static_strain: f64,
    /// The largest total length of a mount, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_length_m: Option<f64>,
    /// The largest mass of a mount, kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_mass_kg: Option<f64>,
    /// The largest diameter of any segment, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_diameter_m: Option<f64>,
    /// The lowest first surge frequency (the mount's first natural frequency with both
    /// ends held), Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_first_surge_hz: Option<f64>,
}

fn default_strain() -> f64 {
    0.10
}

/// A static stiffness target: a value, or that of a mount file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StiffnessSpec {
    /// The target, N/m. Give this or `of_mount`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_m: Option<f64>,
    /// A mount file whose static stiffness is the target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub of_mount: Option<String>,
    /// The allowed relative deviation.
    pub rtol: f64,
}

/// The objective as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum ObjectiveSpec {
    /// The transmitted acceleration RMS over an rpm range (uniform in rpm, as a linear
    /// run-up weighs it), from the steady solve.
    TransmittedRms {
        /// `[min, max]`, rpm.
        rpm: [f64; 2],
        /// The orders counted (default: every order of the scene).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        orders: Option<Vec<f64>>,
    },
    /// The fraction of a frequency band covered by the cell's stop bands (maximised).
    StopBandCoverage {
        /// Lower end, Hz.
        f_min_hz: f64,
        /// Upper end, Hz.
        f_max_hz: f64,
    },
}

/// Search settings as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SearchSpec {
    /// Latin-hypercube start samples.
    pub samples: usize,
    /// Seed of the sampling.
    pub seed: u64,
    /// How many of the best distinct starts are refined by Nelder-Mead.
    pub refine: usize,
    /// Nelder-Mead iterations per refinement.
    pub iterations: u64,
    /// Spacing of the uniform part of the rpm grid, rpm.
    pub base_step_rpm: f64,
    /// rpm samples per half-power half-width of each resonance crossing.
    pub points_per_half_width: usize,
    /// Spacing of the uniform grid the winner is confirmed on, rpm.
    pub confirm_step_rpm: f64,
}

impl Default for SearchSpec {
    fn default() -> Self {
        SearchSpec {
            samples: 256,
            seed: 1,
            refine: 4,
            iterations: 80,
            base_step_rpm: 25.0,
            points_per_half_width: 4,
            confirm_step_rpm: 0.5,
        }
    }
}

/// One segment's checked variables.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentVariable {
    /// The candidate materials.
    pub materials: Vec<Material>,
    /// Diameter bounds, m.
    pub diameter_m: (f64, f64),
    /// Length bounds, m.
    pub length_m: (f64, f64),
    /// The length is solved from the static stiffness.
    pub length_from_static_stiffness: bool,
}

/// The checked constraints.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraints {
    /// Target static stiffness, N/m, and its relative tolerance.
    pub static_stiffness: Option<(f64, f64)>,
    /// Largest static deflection, m.
    pub max_static_deflection_m: Option<f64>,
    /// Largest static strain.
    pub max_static_strain: f64,
    /// Largest length, m.
    pub max_length_m: Option<f64>,
    /// Largest mass, kg.
    pub max_mass_kg: Option<f64>,
    /// Largest diameter, m.
    pub max_diameter_m: Option<f64>,
    /// Lowest first surge frequency, Hz.
    pub min_first_surge_hz: Option<f64>,
}

/// The checked objective.
#[derive(Debug, Clone, PartialEq)]
pub enum Objective {
    /// Transmitted RMS over `[rpm_min, rpm_max]` of the given orders.
    TransmittedRms {
        /// Lower speed, rpm.
        rpm_min: f64,
        /// Upper speed, rpm.
        rpm_max: f64,
        /// The orders counted.
        orders: Vec<f64>,
    },
    /// One minus the stop-band coverage of `[f_min_hz, f_max_hz]`.
    StopBandCoverage {
        /// Lower end, Hz.
        f_min_hz: f64,
        /// Upper end, Hz.
        f_max_hz: f64,
    },
}

/// A baseline mount evaluated beside the search.
#[derive(Debug, Clone, PartialEq)]
pub struct Baseline {
    /// Its label.
    pub label: String,
    /// Its file.
    pub path: PathBuf,
    /// Its contents.
    pub mount: MountFile,
}

/// A checked design problem.
#[derive(Debug, Clone)]
pub struct DesignProblem {
    /// The spec file.
    pub spec_path: PathBuf,
    /// The spec as written (shard outputs carry it, so that merge can refuse a mix).
    pub spec: DesignSpecFile,
    /// The scene file.
    pub scene_path: PathBuf,
    /// The scene as written.
    pub scene: SceneFile,
    /// The baselines.
    pub baselines: Vec<Baseline>,
    /// Cell count bounds.
    pub cells: (usize, usize),
    /// The cell's segments.
    pub cell: Vec<SegmentVariable>,
    /// The automatic lumping's f_max, Hz.
    pub lumping_f_max_hz: f64,
    /// The constraints.
    pub constraints: Constraints,
    /// The objective.
    pub objective: Objective,
    /// The search settings.
    pub search: SearchSpec,
}

/// The most Latin-hypercube samples a spec may ask for.
pub const MAX_SAMPLES: usize = 100_000;

/// The checks both kinds of spec (a cell design's, a placement's) make, each error naming
/// the spec file and the field.
pub(crate) struct SpecChecks<'a> {
    path: &'a Path,
}

impl<'a> SpecChecks<'a> {
    /// The checks of the spec read from `path`.
    pub(crate) fn new(path: &'a Path) -> Self {
        SpecChecks { path }
    }

    /// The error of `field`.
    pub(crate) fn error(&self, field: &str, reason: String) -> Error {
        Error::field(self.path, field, reason)
    }

    /// A number that must be positive and finite.
    pub(crate) fn positive(&self, field: &str, v: f64) -> Result<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.error(field, format!("must be positive and finite (got {v})")))
        }
    }

    /// An optional limit `constraints.NAME`, positive and finite where given.
    pub(crate) fn optional_limit(&self, name: &str, v: Option<f64>) -> Result<Option<f64>> {
        v.map(|x| self.positive(&format!("constraints.{name}"), x))
            .transpose()
    }

    /// The search's numbers of start samples, Nelder-Mead iterations and refinements.
    pub(crate) fn search_counts(
        &self,
        samples: usize,
        iterations: u64,
        refine: usize,
    ) -> Result<()> {
        if samples == 0 || samples > MAX_SAMPLES {
            return Err(self.error(
                "search.samples",
                format!("must lie in 1..={MAX_SAMPLES} (got {samples})"),
            ));
        }
        if iterations > 10_000 {
            return Err(self.error(
                "search.iterations",
                format!("at most 10000 (got {iterations})"),
            ));
        }
        if refine > 64 {
            return Err(self.error("search.refine", format!("at most 64 (got {refine})")));
        }
        Ok(())
    }

    /// The spec's scene `file` (beside the spec), loaded and checked, and as written.
    pub(crate) fn scene(&self, file: &str) -> Result<(PathBuf, crate::CheckedScene, SceneFile)> {
        let scene_path = crate::scene::resolve_beside(self.path, file);
        let checked = crate::load(&scene_path).map_err(|e| e.read_as("scene", self.path))?;
        let scene: SceneFile = crate::scene::parse_json(&scene_path, &checked.text)?;
        Ok((scene_path, checked, scene))
    }
}

/// Reads and checks a design spec. Every error names the spec file and the field.
pub fn read_design_spec(path: &Path) -> Result<DesignProblem> {
    let spec: DesignSpecFile = read_json(path)?;
    DesignProblem::from_spec(path, spec)
}

impl DesignProblem {
    /// Checks a parsed spec read from `path`.
    pub fn from_spec(path: &Path, spec: DesignSpecFile) -> Result<DesignProblem> {
        let checks = SpecChecks::new(path);
        let err = |field: &str, reason: String| checks.error(field, reason);
        let positive = |field: &str, v: f64| checks.positive(field, v);
        let bounds = |field: &str, b: [f64; 2]| -> Result<(f64, f64)> {
            positive(&format!("{field}[0]"), b[0])?;
            positive(&format!("{field}[1]"), b[1])?;
            if field.ends_with("length_m") || field.ends_with("diameter_m") {
                for (k, v) in b.iter().enumerate() {
                    if !(1e-6..=10.0).contains(v) {
                        return Err(err(
                            &format!("{field}[{k}]"),
                            format!("{v} m is outside the physical range [1e-6, 10] m of a mount segment"),
                        ));
                    }
                }
            }
            if b[0] > b[1] {
                return Err(err(
                    field,
                    format!("the lower bound {} is above the upper {}", b[0], b[1]),
                ));
            }
            Ok((b[0], b[1]))
        };

        let (
            scene_path,
            crate::CheckedScene {
                model: scene_model, ..
            },
            scene,
        ) = checks.scene(&spec.scene)?;
        check_mounts_in_line(path, &scene_path, &scene)?;

        let mut baselines = Vec::new();
        for (label, file) in &spec.baselines {
            let field = format!("baselines.{label}");
            let p = crate::scene::resolve_beside(path, file);
            read_mount(&p).map_err(|e| e.read_as(&field, path))?;
            let mount: MountFile = read_json(&p).map_err(|e| e.read_as(&field, path))?;
            baselines.push(Baseline {
                label: label.clone(),
                path: p,
                mount,
            });
        }

        let [c_min, c_max] = spec.cells;
        if c_min == 0 || c_min > c_max || c_max > MAX_CELLS {
            return Err(err(
                "cells",
                format!("must be [min, max] with 1 <= min <= max <= {MAX_CELLS} (got [{c_min}, {c_max}])"),
            ));
        }
        if spec.cell.is_empty() {
            return Err(err("cell", "a cell needs at least one segment".into()));
        }
        // The spec's own materials, checked as a mount file's are (CSV tables relative to
        // the spec's folder).
        let own_materials: BTreeMap<String, Material> = MountFile {
            description: String::new(),
            materials: spec.materials.clone(),
            engine_end: Vec::new(),
            cell: Vec::new(),
            cells: 0,
            receiver_end: Vec::new(),
        }
        .resolve_materials(path.parent())
        .map_err(|e| err(&e.field, e.reason))?
        .into_iter()
        .map(|(name, r)| (name, r.material))
        .collect();
        let mut cell = Vec::new();
        for (i, s) in spec.cell.iter().enumerate() {
            let field = |f: &str| format!("cell[{i}].{f}");
            if s.materials.is_empty() {
                return Err(err(&field("materials"), "lists no material".into()));
            }
            let mut materials = Vec::new();
            for (j, name) in s.materials.iter().enumerate() {
                let m = own_materials
                    .get(name)
                    .cloned()
                    .or_else(|| Material::builtin(name))
                    .ok_or_else(|| {
                        err(
                            &format!("cell[{i}].materials[{j}]"),
                            format!(
                                "unknown material \"{name}\" (built-in: {}{})",
                                Material::BUILTIN_NAMES.join(", "),
                                if own_materials.is_empty() {
                                    String::new()
                                } else {
                                    let names: Vec<&str> =
                                        own_materials.keys().map(String::as_str).collect();
                                    format!("; the spec's own: {}", names.join(", "))
                                }
                            ),
                        )
                    })?;
                materials.push(m);
            }
            cell.push(SegmentVariable {
                materials,
                diameter_m: bounds(&field("diameter_m"), s.diameter_m)?,
                length_m: bounds(&field("length_m"), s.length_m)?,
                length_from_static_stiffness: s.length_from_static_stiffness,
            });
        }
        let derived: Vec<usize> = (0..cell.len())
            .filter(|&i| cell[i].length_from_static_stiffness)
            .collect();
        if derived.len() > 1 {
            return Err(err(
                &format!("cell[{}].length_from_static_stiffness", derived[1]),
                "only one segment's length can be solved from the static stiffness".into(),
            ));
        }

        let c = &spec.constraints;
        let static_stiffness = match &c.static_stiffness {
            None => None,
            Some(s) => {
                let target = match (s.n_m, &s.of_mount) {
                    (Some(k), None) => positive("constraints.static_stiffness.n_m", k)?,
                    (None, Some(file)) => {
                        let field = "constraints.static_stiffness.of_mount";
                        read_mount(&crate::scene::resolve_beside(path, file))
                            .map_err(|e| e.read_as(field, path))?
                            .static_stiffness_n_m()
                    }
                    _ => {
                        return Err(err(
                            "constraints.static_stiffness",
                            "give exactly one of n_m and of_mount".into(),
                        ))
                    }
                };
                if !(s.rtol.is_finite() && s.rtol >= 0.0 && s.rtol < 1.0) {
                    return Err(err(
                        "constraints.static_stiffness.rtol",
                        format!("must lie in [0, 1) (got {})", s.rtol),
                    ));
                }
                Some((target, s.rtol))
            }
        };
        if let Some(&i) = derived.first() {
            if static_stiffness.is_none() {
                return Err(err(
                    &format!("cell[{i}].length_from_static_stiffness"),
                    "needs constraints.static_stiffness to solve for".into(),
                ));
            }
        }
        let optional = |field: &str, v: Option<f64>| checks.optional_limit(field, v);
        let constraints = Constraints {
            static_stiffness,
            max_static_deflection_m: optional(
                "max_static_deflection_m",
                c.max_static_deflection_m,
            )?,
            max_static_strain: positive("constraints.max_static_strain", c.max_static_strain)?,
            max_length_m: optional("max_length_m", c.max_length_m)?,
            max_mass_kg: optional("max_mass_kg", c.max_mass_kg)?,
            max_diameter_m: optional("max_diameter_m", c.max_diameter_m)?,
            min_first_surge_hz: optional("min_first_surge_hz", c.min_first_surge_hz)?,
        };

        let scene_orders = scene_model.orders();
        let objective = match &spec.objective {
            ObjectiveSpec::TransmittedRms { rpm, orders } => {
                let (rpm_min, rpm_max) = bounds("objective.transmitted_rms.rpm", *rpm)?;
                if rpm_min == rpm_max {
                    return Err(err(
                        "objective.transmitted_rms.rpm",
                        "the rpm range is empty".into(),
                    ));
                }
                let orders = match orders {
                    None => scene_orders.clone(),
                    Some(list) => {
                        if list.is_empty() {
                            return Err(err(
                                "objective.transmitted_rms.orders",
                                "lists no order".into(),
                            ));
                        }
                        for (j, o) in list.iter().enumerate() {
                            if !scene_orders.contains(o) {
                                return Err(err(
                                    &format!("objective.transmitted_rms.orders[{j}]"),
                                    format!(
                                        "the scene has no rotor of order {o} (its orders: {scene_orders:?})"
                                    ),
                                ));
                            }
                        }
                        list.clone()
                    }
                };
                if orders.is_empty() {
                    return Err(err(
                        "scene",
                        "the scene has no rotor, so nothing is transmitted".into(),
                    ));
                }
                if matches!(scene.receiver, crate::scene::ReceiverSpec::Fixed { .. }) {
                    return Err(err(
                        "objective.transmitted_rms",
                        format!(
                            "{}: the receiver is fixed, so its transmitted acceleration is zero for every design; give the scene a receiver body",
                            scene_path.display()
                        ),
                    ));
                }
                Objective::TransmittedRms {
                    rpm_min,
                    rpm_max,
                    orders,
                }
            }
            ObjectiveSpec::StopBandCoverage { f_min_hz, f_max_hz } => {
                let f_min = positive("objective.stop_band_coverage.f_min_hz", *f_min_hz)?;
                let f_max = positive("objective.stop_band_coverage.f_max_hz", *f_max_hz)?;
                if f_min >= f_max {
                    return Err(err(
                        "objective.stop_band_coverage",
                        format!("f_min_hz {f_min} must be below f_max_hz {f_max}"),
                    ));
                }
                Objective::StopBandCoverage {
                    f_min_hz: f_min,
                    f_max_hz: f_max,
                }
            }
        };
        let s = &spec.search;
        checks.search_counts(s.samples, s.iterations, s.refine)?;
        positive("search.base_step_rpm", s.base_step_rpm)?;
        positive("search.confirm_step_rpm", s.confirm_step_rpm)?;
        if s.points_per_half_width == 0 || s.points_per_half_width > 64 {
            return Err(err(
                "search.points_per_half_width",
                format!("must lie in 1..=64 (got {})", s.points_per_half_width),
            ));
        }
        if let Objective::TransmittedRms {
            rpm_min, rpm_max, ..
        } = objective
        {
            for (field, step) in [
                ("search.base_step_rpm", s.base_step_rpm),
                ("search.confirm_step_rpm", s.confirm_step_rpm),
            ] {
                if (rpm_max - rpm_min) / step > 1e6 {
                    return Err(err(
                        field,
                        format!("{step} rpm makes more than 1e6 points over the rpm range"),
                    ));
                }
            }
        }
        let lumping_f_max_hz = positive("lumping_f_max_hz", spec.lumping_f_max_hz)?;

        Ok(DesignProblem {
            spec_path: path.to_path_buf(),
            scene_path,
            scene,
            baselines,
            cells: (c_min, c_max),
            cell,
            lumping_f_max_hz,
            constraints,
            objective,
            search: spec.search.clone(),
            spec,
        })
    }
}

/// A design changes the mounts' length, so the engine is moved along the mounts' common
/// axis to keep every attachment on its mount: the scene's mounts must be parallel and of
/// equal length.
fn check_mounts_in_line(spec_path: &Path, scene_path: &Path, scene: &SceneFile) -> Result<()> {
    let spans = mount_spans(scene);
    let Some(first) = spans.first().copied().flatten() else {
        return Err(Error::field(
            spec_path,
            "scene",
            format!("{}: the scene has no mount to design", scene_path.display()),
        ));
    };
    for (i, s) in spans.iter().enumerate() {
        let same = s.is_some_and(|v| (v - first).norm() <= 1e-9 * first.norm());
        if !same {
            return Err(Error::field(
                spec_path,
                "scene",
                format!(
                    "{}: mounts[{i}] is not parallel to mounts[0] with the same length; a design moves the engine along one common mount axis",
                    scene_path.display()
                ),
            ));
        }
    }
    Ok(())
}

/// For each mount of the scene, the vector from its receiver point to its engine point,
/// world, m (None if a point is missing; the scene's own check reports that).
pub(crate) fn mount_spans(scene: &SceneFile) -> Vec<Option<nalgebra::Vector3<f64>>> {
    use crate::scene::ReceiverSpec;
    let v = |a: [f64; 3]| nalgebra::Vector3::new(a[0], a[1], a[2]);
    scene
        .mounts
        .iter()
        .map(|m| {
            let top =
                v(scene.engine.position_m) + v(*scene.engine.points_m.get(&m.engine_point)?);
            let bottom = match &scene.receiver {
                ReceiverSpec::Fixed { points_m } => v(*points_m.get(&m.receiver_point)?),
                ReceiverSpec::Body(b) => v(b.position_m) + v(*b.points_m.get(&m.receiver_point)?),
            };
            Some(top - bottom)
        })
        .collect()
}
